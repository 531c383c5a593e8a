#!/usr/bin/env python
"""Does entrained air give the diameter study's rear-cavitation contrast anywhere? (README, "Simulator")

A scrambled Sobol sample (seed 0) of the air fraction and the calibrated parameters that set the
rebound water hammer and the refill: air_fraction (0.1-1 %, log), P_out, V_20, L_2, K_rock (log),
overlap_return, L_1, within calibrate.py's BOUNDS; the rest at the shipped values. Each point runs
d_1 = d_2 = 17 / 18 / 19 mm at delta = 0.1 mm (0.5 s, one process) and counts the contrast
(rear chamber at the floor > 1 ms of the return acceleration at 17 mm, 18 and 19 mm below half
of it). Prints the points that show it (with v, f and front cavitation at 18 mm) and a summary.

``--no-air`` runs the same points with air_fraction = 0 (the control). ``--set NAME=VALUE``
fixes a parameter that is not scanned for every run (e.g. ``air_volumes=rear_chamber``;
``--air-volumes WHERE`` is the same for that one). ``--delta-study`` also runs delta = 0.08 and
0.12 mm at 18 mm for each point that shows the contrast and prints its delta-study figures
(front cavitation, f, valve impact velocity, reversal time, braking P2 peak) and
calibrate.py's cost on them. ``--bounds JSON`` narrows scanned axes, e.g.
``'{"L_2": [0.10, 0.12]}'`` (within the ranges above); the Sobol points then span the narrowed range.

Usage:
  python scripts/scan_air_contrast.py [--n 256] [--no-air] [--set NAME=VALUE ...]
                                      [--air-volumes WHERE] [--delta-study] [--bounds JSON]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from scipy.stats import qmc

sys.path.insert(0, str(Path(__file__).resolve().parent))
import calibrate as C  # noqa: E402

AXES = {"air_fraction": (1e-3, 1e-2), "P_out": C.BOUNDS["P_out"], "V_20": C.BOUNDS["V_20"],
        "L_2": C.BOUNDS["L_2"], "K_rock": C.BOUNDS["K_rock"], "overlap_return": C.BOUNDS["overlap_return"],
        "L_1": C.BOUNDS["L_1"]}
LOG = {"air_fraction", "K_rock"}


def point(u) -> dict:
    out = {}
    for (k, (lo, hi)), x in zip(AXES.items(), u):
        out[k] = lo * (hi / lo) ** x if k in LOG else lo + x * (hi - lo)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=256, help="sample size (a power of 2)")
    ap.add_argument("--no-air", action="store_true", help="the same points without air (control)")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="fixed override for every run (not a scanned axis)")
    ap.add_argument("--air-volumes", default=None, help="oil volumes that carry the air (air_volumes)")
    ap.add_argument("--delta-study", action="store_true",
                    help="also run delta = 0.08 / 0.12 mm at 18 mm for the points that show the contrast")
    ap.add_argument("--bounds", default=None, metavar="JSON",
                    help='narrower ranges for scanned axes, e.g. \'{"L_2": [0.10, 0.12]}\'')
    a = ap.parse_args(argv)
    if a.bounds:
        from search_contrast import parse_bounds

        AXES.update(parse_bounds(a.bounds, dict(AXES)))
    fixed = C.parse_sets(a.set)
    if a.air_volumes:
        fixed["air_volumes"] = a.air_volumes
    if set(fixed) & set(AXES):
        raise SystemExit(f"--set {sorted(set(fixed) & set(AXES))}: scanned axes")
    C.BASE.update(fixed)
    sample = qmc.Sobol(len(AXES), scramble=True, seed=0).random(a.n)
    shown, ok, best = [], 0, None
    for u in sample:
        vals = point(u)
        if a.no_air:
            vals["air_fraction"] = 0.0
        runs = [C.run_metrics({**C.BASE, **vals, "d_1": d, "d_2": d}) for d in C.DIAMETERS]
        if any(r is None for r in runs):
            continue
        ok += 1
        r17, r18, r19 = (r["rear_ret"] for r in runs)
        margin = min(r17 - 1.0, 0.5 * r17 - max(r18, r19))      # > 0: the contrast
        if best is None or margin > best[0]:
            best = (margin, vals, (r17, r18, r19), runs[1])
        if margin > 0:
            shown.append(vals)
            print(f"contrast: {r17:.2f} / {r18:.2f} / {r19:.2f} ms; at 18 mm v {runs[1]['v']:.2f} m/s, "
                  f"f {runs[1]['f']:.2f} Hz, front {runs[1]['front']:.2f} ms;",
                  {k: float(f"{v:.4g}") for k, v in vals.items()}, flush=True)
            if a.delta_study:
                study = [C.run_metrics({**C.BASE, **vals, "delta": d}) if d != 1.0e-4 else runs[1]
                         for d in C.DELTAS]
                if any(r is None for r in study):
                    print("  delta study: a run failed", flush=True)
                    continue
                fig = lambda key, fmt: " / ".join(format(r[key], fmt) for r in study)  # noqa: E731
                print(f"  delta 0.08 / 0.10 / 0.12 mm: front {fig('front', '.2f')} ms, f {fig('f', '.2f')} Hz, "
                      f"valve impact {fig('vimp', '.2f')} m/s, reversal {fig('trev', '.2f')} ms, "
                      f"P2 peak {fig('p2pk', '.1f')} MPa, v {fig('v', '.2f')} m/s, E {fig('E', '.1f')} J; "
                      f"calibrate cost {float(np.sum(C.residuals(study) ** 2)):.2f}", flush=True)
    m, vals, rr, r18 = best
    print(f"{len(shown)} of {ok} completed points show the contrast ({a.n} drawn). Closest "
          f"(min(r17 - 1 ms, r17/2 - max(r18, r19)) = {m:.2f} ms): {rr[0]:.2f} / {rr[1]:.2f} / {rr[2]:.2f} ms, "
          f"at 18 mm v {r18['v']:.2f} m/s, f {r18['f']:.2f} Hz, front {r18['front']:.2f} ms;",
          {k: float(f"{v:.4g}") for k, v in vals.items()})


if __name__ == "__main__":
    main()
