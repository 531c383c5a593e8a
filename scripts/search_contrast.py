#!/usr/bin/env python
"""Search for the diameter study's rear-cavitation contrast with the calibration objective (README, "Simulator").

Nelder-Mead over calibrate.py's 16 free parameters (its BOUNDS, on the unit cube) from the
shipped values, optionally with some of them replaced (``--start '{"x_4": 0.006}'``).
Objective: calibrate.py's residuals on the delta study (delta = 0.08 / 0.10 / 0.12 mm at
18 mm) plus three penalties, weight 3 each, for the contrast the paper reports: the rear
chamber at the floor for at least 1.5 ms of the return acceleration at d_1 = d_2 = 17 mm,
and for at most 0.5 ms at 18 and 19 mm. Five 0.5 s runs per evaluation on two cores.
Deterministic; about 3 minutes for 300 evaluations here. Prints the best set and how
many evaluations showed the contrast (17 mm > 1 ms, 18 and 19 mm below half of it).
Nothing is written.

``--free-air LO,HI`` adds the optional ``air_fraction`` (entrained air) to the free
parameters, within [LO, HI] (start: ``--start`` or the shipped value). ``--set NAME=VALUE`` fixes a parameter that is not calibrated for every run (e.g. the
optional ``air_fraction``); ``--workers`` sets the processes (2 by default).

Usage:
  python scripts/search_contrast.py [--start JSON] [--evals 300] [--set NAME=VALUE ...] [--workers N]
                                     [--free-air LO,HI]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from multiprocessing import Pool
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

sys.path.insert(0, str(Path(__file__).resolve().parent))
import calibrate as C  # noqa: E402
from pipeline import load_params  # noqa: E402

#: the free parameters and their bounds: calibrate.py's, plus air_fraction with --free-air
FREE = list(C.FREE)
BOUNDS = dict(C.BOUNDS)
CASES = [{"delta": 0.8e-4}, {"delta": 1.0e-4}, {"delta": 1.2e-4},
         {"delta": 1.0e-4, "d_1": 0.017, "d_2": 0.017}, {"delta": 1.0e-4, "d_1": 0.019, "d_2": 0.019}]


def to_unit(values: dict) -> np.ndarray:
    out = []
    for k in FREE:
        lo, hi = BOUNDS[k]
        v = values[k]
        out.append((math.log(v / lo) / math.log(hi / lo)) if k in C.LOG_SCALED else (v - lo) / (hi - lo))
    return np.array(out)


def from_unit(u) -> dict:
    out = {}
    for k, x in zip(FREE, np.clip(u, 0.0, 1.0)):
        lo, hi = BOUNDS[k]
        out[k] = lo * (hi / lo) ** x if k in C.LOG_SCALED else lo + x * (hi - lo)
    return out


def objective(u, pool, log) -> float:
    values = from_unit(u)
    runs = pool.map(C.run_metrics, [{**C.BASE, **values, "l_v8": values["l_v3"], **c} for c in CASES])
    rear = lambda run: run["rear_ret"] if run is not None else float("nan")   # noqa: E731
    r17, r18, r19 = rear(runs[3]), rear(runs[1]), rear(runs[4])
    penalties = [max(1.5 - r17, 0.0) / 0.5, max(r18 - 0.5, 0.0) / 0.5, max(r19 - 0.5, 0.0) / 0.5]
    penalties = [3.0 * p if np.isfinite(p) else 100.0 for p in penalties]
    value = float(np.sum(np.square(C.residuals(runs[:3]))) + np.sum(np.square(penalties)))
    log.append({"objective": value, "rear_return_ms": (r17, r18, r19), "values": values, "runs": runs})
    return value


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--start", default="{}", help="JSON object of parameters replacing the shipped values")
    ap.add_argument("--evals", type=int, default=300)
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="fixed override for every run (not a calibrated parameter)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--free-air", default=None, metavar="LO,HI", help="also calibrate air_fraction within [LO, HI]")
    args = ap.parse_args(argv)
    C.BASE.update(C.parse_sets(args.set))
    if args.free_air:
        lo, hi = (float(x) for x in args.free_air.split(","))
        FREE.append("air_fraction")
        BOUNDS["air_fraction"] = (lo, hi)
    p = load_params()
    values = {k: getattr(p, k) for k in FREE}
    values.update(json.loads(args.start))
    u0 = to_unit(values)
    simplex = np.array([u0] + [np.clip(u0 + 0.08 * e, 0.0, 1.0) for e in np.eye(u0.size)])
    log = []
    t0 = time.time()
    with Pool(args.workers) as pool:
        minimize(objective, u0, args=(pool, log), method="Nelder-Mead",
                 options={"maxfev": args.evals, "initial_simplex": simplex, "xatol": 1e-4, "fatol": 1e-4})
    best = min(log, key=lambda e: e["objective"])
    r17, r18, r19 = best["rear_return_ms"]
    print(f"{time.time() - t0:.0f} s, {len(log)} evaluations; best objective {best['objective']:.2f}; "
          f"rear at the floor in the return acceleration at 17 / 18 / 19 mm: {r17:.2f} / {r18:.2f} / {r19:.2f} ms")
    print(json.dumps({k: float(f"{v:.4g}") for k, v in best["values"].items()}))
    for case, run in zip(CASES, best["runs"]):
        print(" ", case, {k: round(v, 3) for k, v in run.items()} if run else "failed")
    shown = [e for e in log if e["rear_return_ms"][0] > 1.0
             and max(e["rear_return_ms"][1:]) < 0.5 * e["rear_return_ms"][0]]
    print(f"{len(shown)} of {len(log)} evaluations show the contrast")


if __name__ == "__main__":
    main()
