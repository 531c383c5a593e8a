#!/usr/bin/env python
"""Benchmark the reference simulator: wall time per simulated second, JIT cost, integrator choice.

Run from the repository root:  python benchmarks/bench_simulate.py
The numbers quoted in the README "Benchmarks" section come from this script.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

FIRST_CALL = ("import time; t=time.perf_counter(); from pipeline.sim.simulate import simulate; "
              "r=simulate(duration=0.01); print(time.perf_counter()-t)")


def first_call(cache_dir=None) -> float:
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    out = subprocess.run([sys.executable, "-c", FIRST_CALL], env=env, capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.parse_args()                  # no options: --help describes the run (about 35 s here)

    from pipeline import load_params
    from pipeline.sim import model as m
    from pipeline.sim.integrator import integrate_rosenbrock, integrate_scipy
    from pipeline.sim.simulate import rebound_ratios, simulate
    from pipeline.sim.sweep import sweep

    print(f"machine: {os.cpu_count()} cores, python {sys.version.split()[0]}")
    with tempfile.TemporaryDirectory() as cold:
        t_cold = first_call(cold)
        t_warm = first_call(cold)
    print(f"first call, import + 0.01 s run: cold JIT compile {t_cold:.1f} s, cached {t_warm:.1f} s")

    P = load_params()
    p = m.pack_parameters(P)
    y0, mode0 = m.initial_state(P)
    ratios, _ = rebound_ratios(P, 1)
    integrate_rosenbrock(y0, mode0, p, 0.01, rebound_ratios=ratios)          # load the compiled code
    rows = []
    for method, rtol in (("rodas4", 1e-5), ("rodas4", 1e-6), ("rodas3", 1e-5), ("rodas3", 1e-6)):
        r = integrate_rosenbrock(y0, mode0, p, 1.0, rtol=rtol, method=method, rebound_ratios=ratios)
        s = r.stats
        rows.append((method, rtol, 1.0, s["wall_time_s"], s["n_steps"], s["n_rejected"], s["n_rhs"]))
    for method in ("LSODA", "BDF"):
        r = integrate_scipy(y0, mode0, p, 0.03, rtol=1e-6, method=method, rebound_ratios=ratios)
        s = r.stats
        rows.append((f"scipy {method}", 1e-6, 0.03, s["wall_time_s"], None, None, s["n_rhs"]))
    print("| integrator | rtol | simulated s | wall s | wall s per simulated s | steps | rejected | rhs calls |")
    print("|---|---|---|---|---|---|---|---|")
    for name, rtol, dur, wall, steps, rej, nrhs in rows:
        print(f"| {name} | {rtol:g} | {dur:g} | {wall:.3f} | {wall / dur:.2f} | {steps or '-'} | {rej or '-'} | {nrhs} |")

    t = time.perf_counter()
    res = simulate(duration=1.0)
    print(f"simulate(duration=1.0) end to end (integration, cycles, recording, summary): "
          f"{time.perf_counter() - t:.2f} s; {res.summary['n_cycles']} steady cycles")
    t = time.perf_counter()
    sweep({"delta": [8e-5, 1e-4, 1.2e-4]}, duration=0.5)
    print(f"sweep of three 0.5 s runs on 2 processes: {time.perf_counter() - t:.2f} s wall")


if __name__ == "__main__":
    main()
