"""Benchmark of drillproc analyse on a 60 s constructed recording (synthetic, 204.8 kHz, P1-P4).

Builds the recording by tiling constructed cycles (pipeline.analysis.synthetic) with 0.2 MPa RMS
noise and 50 Hz hum, writes it to /tmp, then measures

* the library: read + analyse() (detection, reconstruction, sensitivity) + write(), wall time and
  peak resident memory (in a fresh subprocess, ru_maxrss);
* the command line: ``drillproc analyse REC -o DIR`` as a subprocess, start-up included;
* the naive reference (per-cycle scipy solve_ivp + brentq) on a subset of cycles, extrapolated to
  all cycles, side by side.

Usage: python benchmarks/bench_analyse.py [--seconds 60] [--reference-cycles 10]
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
import json, resource, sys, time
t0 = time.perf_counter()
import pipeline
from pipeline.analysis import analyse
rec = pipeline.read(sys.argv[1])
t1 = time.perf_counter()
res = analyse(rec, source_path=sys.argv[1])
t2 = time.perf_counter()
res.write(sys.argv[2], force=True)
t3 = time.perf_counter()
print(json.dumps({"import_read_s": t1 - t0, "analyse_s": t2 - t1, "write_s": t3 - t2,
                  "n_cycles": res.summary["n_cycles"], "n_strikes": res.summary["n_strikes"],
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def build(path: Path, seconds: float):
    import pipeline
    from pipeline.analysis.synthetic import constructed_recording
    from pipeline.analysis.velocity import PistonModel

    model = PistonModel.from_params(pipeline.load_params())
    n_distinct = 24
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


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--reference-cycles", type=int, default=10)
    args = ap.parse_args()
    rec_path = Path("/tmp/drillproc_bench_analyse.h5")
    out_lib = Path("/tmp/drillproc_bench_analyse_lib")
    out_cli = Path("/tmp/drillproc_bench_analyse_cli")
    t = time.perf_counter()
    p1, p2, strikes, fs, model, cr = build(rec_path, args.seconds)
    print(f"built {args.seconds:g} s recording ({len(strikes)} strikes) in {time.perf_counter() - t:.1f} s "
          f"-> {rec_path} ({rec_path.stat().st_size / 1e6:.0f} MB)")

    lib = json.loads(subprocess.run([sys.executable, "-c", LIB_SNIPPET, str(rec_path), str(out_lib)],
                                    check=True, capture_output=True, text=True).stdout)
    lib_total = lib["import_read_s"] + lib["analyse_s"] + lib["write_s"]
    print(f"library: import+open {lib['import_read_s']:.2f} s, analyse {lib['analyse_s']:.2f} s, "
          f"write {lib['write_s']:.2f} s, total {lib_total:.2f} s; peak RSS {lib['peak_rss_mb']:.0f} MB; "
          f"{lib['n_cycles']} cycles")

    shutil.rmtree(out_cli, ignore_errors=True)
    exe = Path(sys.executable).with_name("drillproc")
    t = time.perf_counter()
    subprocess.run([str(exe), "analyse", str(rec_path), "-o", str(out_cli)], check=True, capture_output=True)
    cli = time.perf_counter() - t
    print(f"CLI: drillproc analyse subprocess wall time {cli:.2f} s "
          f"({cli / args.seconds * 1e3:.0f} ms per recorded second)")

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
