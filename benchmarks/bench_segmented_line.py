#!/usr/bin/env python
"""Benchmark segmented pipelines: wall time of one 1 s simulation per ``n_segments``.

Run from the repository root:  python benchmarks/bench_segmented_line.py [N ...]   (default 1 2 4 8 16)
The numbers quoted in the README "Benchmarks" section come from this script (one core per run).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    def segments(text):
        n = int(text)
        if n < 1:
            raise argparse.ArgumentTypeError(f"{n}: a pipeline has at least 1 segment")
        return n

    ap.add_argument("counts", nargs="*", type=segments, metavar="N", default=[1, 2, 4, 8, 16],
                    help="segment counts to time (default 1 2 4 8 16; about 2 min in all here)")
    counts = ap.parse_args().counts

    from pipeline.sim import model as m
    from pipeline.sim.simulate import simulate

    print(f"machine: {os.cpu_count()} cores, python {sys.version.split()[0]}")
    for n in counts:                                   # compile / load the cached code first
        simulate(duration=0.01, overrides={"n_segments": n})
        break
    print("| n_segments | states | wall s (integration) | wall s (simulate, end to end) | steps | rejected |")
    print("|---|---|---|---|---|---|")
    for n in counts:
        t = time.perf_counter()
        res = simulate(duration=1.0, overrides={"n_segments": n})
        wall = time.perf_counter() - t
        s = res.stats
        print(f"| {n} | {m.n_state(n)} | {s['wall_time_s']:.2f} | {wall:.2f} | {s['n_steps']} | {s['n_rejected']} |")


if __name__ == "__main__":
    main()
