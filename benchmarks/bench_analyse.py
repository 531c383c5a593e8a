"""Benchmark of drillproc analyse on a 60 s constructed recording (synthetic, 204.8 kHz, P1-P4).

Builds the recording by tiling constructed cycles (pipeline.analysis.synthetic) with 0.2 MPa RMS
noise and 50 Hz hum, writes it to /tmp, then measures

* the library: read + analyse() (detection, reconstruction, sensitivity) + write(), wall time and
  peak resident memory (in a fresh subprocess, ru_maxrss);
* the command line: ``drillproc analyse REC -o DIR`` as a subprocess, start-up included;
* the naive reference (per-cycle scipy solve_ivp + brentq) on a subset of cycles, extrapolated to
  all cycles, side by side.

Each timed case runs ``--repeat`` times (the machine is shared: the best run is the least
disturbed one; the median is printed too). ``--baseline DIR`` also times the command line of another
drillproc tree (e.g. ``git archive <commit> pipeline schemas | tar -x -C DIR``) on the same file,
side by side.

Usage: python benchmarks/bench_analyse.py [--seconds 60] [--reference-cycles 3] [--repeat 3]
       [--baseline DIR]
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

LIB_SNIPPET = r"""
import json, sys, time
t0 = time.perf_counter()
import pipeline
from pipeline.analysis import analyse
rec = pipeline.read(sys.argv[1])
t1 = time.perf_counter()
res = analyse(rec, source_path=sys.argv[1])
t2 = time.perf_counter()
res.write(sys.argv[2], force=True)
t3 = time.perf_counter()
# VmHWM, not ru_maxrss: Linux carries ru_maxrss over exec from the forking (benchmark) process
hwm = next(int(ln.split()[1]) for ln in open("/proc/self/status") if ln.startswith("VmHWM"))
print(json.dumps({"import_read_s": t1 - t0, "analyse_s": t2 - t1, "write_s": t3 - t2,
                  "n_cycles": res.summary["n_cycles"], "n_strikes": res.summary["n_strikes"],
                  "peak_rss_mb": hwm / 1024}))
"""


def build(path: Path, seconds: float):
    import pipeline
    from pipeline.analysis.synthetic import constructed_recording
    from pipeline.analysis.velocity import PistonModel

    model = PistonModel.from_params(pipeline.load_params())
    # an odd number of distinct cycles: with an even one, the even and the odd cycles of the tiled
    # recording are two fixed sets of draws, and analyse rightly warns that the cycles alternate
    n_distinct = 25
    tile = int(np.ceil(seconds / (n_distinct * 0.0235))) + 1
    cr = constructed_recording(model, n_cycles=n_distinct, variation=0.05, seed=60, tile=tile,
                               noise_pa=2e5, hum_pa=1e5, start_fraction=0.3)
    rec = cr.recording
    n = int(seconds * rec.fs)
    from pipeline.recording import Recording

    cut = Recording({k: rec[k][:n] for k in ("P1", "P2", "P3", "P4")}, rec.fs,
                    [rec.info[k] for k in ("P1", "P2", "P3", "P4")], synthetic=True,
                    provenance=rec.provenance)
    cut.write(path, force=True)
    strikes = cr.strikes[cr.strikes < n]
    return rec["P1"][:n], rec["P2"][:n], strikes, rec.fs, model, cr


CLI_SNIPPET = r"""
import sys, time
t0 = time.perf_counter()
from pipeline.cli import main
try:
    main(["analyse", sys.argv[1], "-o", sys.argv[2], "--force"], standalone_mode=False)
finally:
    hwm = next(int(ln.split()[1]) for ln in open("/proc/self/status") if ln.startswith("VmHWM"))
    print("CLI_RESULT", time.perf_counter() - t0, hwm / 1024, file=sys.stderr)
"""


def time_cli(rec_path: Path, out: Path, pythonpath: str | None = None) -> tuple[float, float]:
    """Wall time of a fresh ``drillproc analyse`` process (start-up included) and its peak RSS, MB."""
    import os

    shutil.rmtree(out, ignore_errors=True)
    env = dict(os.environ)
    if pythonpath:
        env["PYTHONPATH"] = pythonpath
    t = time.perf_counter()
    # run outside the source tree: ``python -c`` puts the working directory first on sys.path
    r = subprocess.run([sys.executable, "-c", CLI_SNIPPET, str(rec_path), str(out)], check=True,
                       capture_output=True, text=True, env=env, cwd=str(rec_path.parent))
    wall = time.perf_counter() - t
    peak = float(next(ln for ln in r.stderr.splitlines() if ln.startswith("CLI_RESULT")).split()[2])
    return wall, peak


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--reference-cycles", type=int, default=3)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--baseline", default=None, help="another drillproc tree to time side by side")
    args = ap.parse_args()
    rec_path = Path("/tmp/drillproc_bench_analyse.h5")
    out_lib = Path("/tmp/drillproc_bench_analyse_lib")
    out_cli = Path("/tmp/drillproc_bench_analyse_cli")
    t = time.perf_counter()
    p1, p2, strikes, fs, model, cr = build(rec_path, args.seconds)
    print(f"built {args.seconds:g} s recording ({len(strikes)} strikes) in {time.perf_counter() - t:.1f} s "
          f"-> {rec_path} ({rec_path.stat().st_size / 1e6:.0f} MB)")

    libs = [json.loads(subprocess.run([sys.executable, "-c", LIB_SNIPPET, str(rec_path), str(out_lib)],
                                      check=True, capture_output=True, text=True,
                                      cwd=str(rec_path.parent)).stdout)
            for _ in range(args.repeat)]
    totals = [d["import_read_s"] + d["analyse_s"] + d["write_s"] for d in libs]
    lib = libs[int(np.argmin(totals))]
    print(f"library (best of {args.repeat}; median total {np.median(totals):.2f} s): import+open "
          f"{lib['import_read_s']:.2f} s, analyse {lib['analyse_s']:.2f} s, write {lib['write_s']:.2f} s, "
          f"total {min(totals):.2f} s; peak RSS {lib['peak_rss_mb']:.0f} MB; {lib['n_cycles']} cycles")

    trees = [("this tree", None)] + ([("baseline " + args.baseline, args.baseline)] if args.baseline else [])
    for name, path in trees:
        runs = [time_cli(rec_path, out_cli, path) for _ in range(args.repeat)]
        walls = [r[0] for r in runs]
        print(f"CLI ({name}): drillproc analyse subprocess, start-up included: best {min(walls):.2f} s, "
              f"median {np.median(walls):.2f} s of {args.repeat} ({min(walls) / args.seconds * 1e3:.0f} ms "
              f"per recorded second); peak RSS {max(r[1] for r in runs):.0f} MB")

    # fast solver alone vs the naive reference on the same cycles
    from pipeline.analysis.reference import reference_reconstruct
    from pipeline.analysis.velocity import reconstruct_velocity

    t = time.perf_counter()
    fast = reconstruct_velocity(p1, p2, strikes, fs, model, traces=True)
    t_fast = time.perf_counter() - t
    sub = np.linspace(0, len(strikes) - 2, args.reference_cycles).astype(int)
    t = time.perf_counter()
    _, ref_imp = reference_reconstruct(p1, p2, strikes, fs, model, cycles=sub)
    t_ref = (time.perf_counter() - t) / len(sub)
    n_cyc = len(strikes) - 1
    diff = np.max(np.abs(fast.impact_velocity[sub] / ref_imp - 1))
    print(f"velocity reconstruction of {n_cyc} cycles: vectorised {t_fast:.2f} s "
          f"({t_fast / n_cyc * 1e6:.0f} us/cycle); naive solve_ivp+brentq {t_ref * 1e3:.0f} ms/cycle "
          f"-> {t_ref * n_cyc:.0f} s extrapolated; max relative difference {diff:.1e}")


if __name__ == "__main__":
    main()
