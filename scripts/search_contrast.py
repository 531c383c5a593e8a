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

``--bounds JSON`` narrows the bounds of named free parameters, e.g. ``'{"L_1": [0.05, 0.08]}'``
(each within calibrate.py's BOUNDS, or within ``--free-air`` for ``air_fraction``); the start
point is clipped into them, and the unit cube (and so the initial simplex) spans the narrowed range.
``--front-weight W`` (default 1) multiplies the weights of calibrate.py's front-cavitation terms
(TARGETS and LIMITS, quantity "front") by W and, for W != 1 only, adds two one-sided penalties,
weight W each, for the front chamber at the floor longer than 1.0 ms per cycle at d_1 = d_2 = 17
and 19 mm (W * max(front - 1.0, 0) / 0.5 ms, squared like the others). W = 1 is the objective
above, unchanged. ``--weight KEY=W`` (repeatable) multiplies the weights of every calibrate.py
term of quantity KEY (v, f, vimp, trev, p2pk, front, p1max, stroke) by W, e.g. ``--weight p2pk=5``
for the braking peaks; with ``--front-weight`` both apply to "front". ``--log FILE`` writes every evaluation as one JSON line (objective, rear and front
figures, the free values, every case's metrics; NaN as null); an existing FILE is refused
unless ``--force``.

Usage:
  python scripts/search_contrast.py [--start JSON] [--evals 300] [--set NAME=VALUE ...] [--workers N]
                                     [--free-air LO,HI] [--bounds JSON] [--front-weight W]
                                     [--log FILE [--force]]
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


#: front chamber at the floor allowed at d_1 = d_2 = 17 and 19 mm with --front-weight, ms per cycle
FRONT_DIAMETER_LIMIT = 1.0


def weight_overrides(weights: dict) -> dict:
    """calibrate.residuals overrides multiplying the weights of its terms of quantity KEY by ``weights[KEY]``."""
    out = {}
    for kind, terms in (("target", C.TARGETS), ("limit", C.LIMITS)):
        for key, i, level, _tol, w in terms:
            if key in weights:
                out[(key, i, kind)] = (level, weights[key] * w)
    return out


def front_overrides(weight: float) -> dict:
    """calibrate.residuals overrides multiplying the weights of its front-cavitation terms by ``weight``."""
    return weight_overrides({"front": weight})


#: quantities of calibrate.py's TARGETS and LIMITS (the keys --weight takes)
WEIGHT_KEYS = tuple(dict.fromkeys(key for key, *_ in C.TARGETS + C.LIMITS))


def parse_weights(items) -> dict:
    """``["p2pk=5", "vimp=2"]`` -> ``{"p2pk": 5.0, "vimp": 2.0}``; SystemExit naming a bad item."""
    out = {}
    for item in items or ():
        key, sep, value = item.partition("=")
        key = key.strip()
        try:
            w = float(value)
        except ValueError:
            w = float("nan")
        if not sep or key not in WEIGHT_KEYS or not (math.isfinite(w) and w >= 0.0) or key in out:
            raise SystemExit(f"--weight {item}: give KEY=W once per KEY, KEY one of {', '.join(WEIGHT_KEYS)}, "
                             "W a finite number >= 0")
        out[key] = w
    return out


def case_value(run, key) -> float:
    return run[key] if run is not None else float("nan")


def objective_value(runs, front_weight: float = 1.0, weights: dict | None = None) -> float:
    """The search objective from the metrics of the five CASES (run_metrics dicts or None); ``weights``:
    see :func:`parse_weights`."""
    rear = lambda run: case_value(run, "rear_ret")   # noqa: E731
    r17, r18, r19 = rear(runs[3]), rear(runs[1]), rear(runs[4])
    penalties = [max(1.5 - r17, 0.0) / 0.5, max(r18 - 0.5, 0.0) / 0.5, max(r19 - 0.5, 0.0) / 0.5]
    penalties = [3.0 * p if np.isfinite(p) else 100.0 for p in penalties]
    if front_weight == 1.0 and not weights:
        return float(np.sum(np.square(C.residuals(runs[:3]))) + np.sum(np.square(penalties)))
    overrides = weight_overrides(weights or {})
    if front_weight != 1.0:
        for run in (runs[3], runs[4]):
            p = max(case_value(run, "front") - FRONT_DIAMETER_LIMIT, 0.0) / 0.5
            penalties.append(front_weight * p if np.isfinite(p) else 100.0)
        for k, (level, w) in front_overrides(front_weight).items():
            overrides[k] = (level, w * (weights or {}).get("front", 1.0))
    return float(np.sum(np.square(C.residuals(runs[:3], overrides))) + np.sum(np.square(penalties)))


def _json_safe(x):
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def objective(u, pool, log, front_weight: float = 1.0, log_file=None, weights=None) -> float:
    values = from_unit(u)
    runs = pool.map(C.run_metrics, [{**C.BASE, **values, "l_v8": values["l_v3"], **c} for c in CASES])
    rear = lambda run: case_value(run, "rear_ret")   # noqa: E731
    r17, r18, r19 = rear(runs[3]), rear(runs[1]), rear(runs[4])
    value = objective_value(runs, front_weight, weights)
    log.append({"objective": value, "rear_return_ms": (r17, r18, r19), "values": values, "runs": runs})
    if log_file is not None:
        entry = {"evaluation": len(log), "objective": value, "rear_return_ms_17_18_19": [r17, r18, r19],
                 "front_ms_delta_008_010_012": [case_value(r, "front") for r in runs[:3]],
                 "front_ms_17_19": [case_value(runs[3], "front"), case_value(runs[4], "front")],
                 "values": values, "cases": CASES, "runs": runs}
        log_file.write(json.dumps(_json_safe(entry)) + "\n")
        log_file.flush()
    return value


def parse_bounds(text: str, outer: dict) -> dict:
    """``--bounds`` JSON -> {name: (lo, hi)}, each a free parameter within its ``outer`` bounds."""
    try:
        given = json.loads(text)
    except json.JSONDecodeError as exc:
        raise SystemExit(f"--bounds: not valid JSON ({exc.msg} at column {exc.colno})") from None
    if not isinstance(given, dict):
        raise SystemExit('--bounds: give a JSON object, e.g. \'{"L_1": [0.05, 0.08]}\'')
    out = {}
    for name, pair in given.items():
        if name not in outer:
            raise SystemExit(f"--bounds: {name!r} is not a free parameter (free: {', '.join(outer)})")
        if (not isinstance(pair, (list, tuple)) or len(pair) != 2
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in pair)):
            raise SystemExit(f"--bounds: {name}: give [LO, HI] as two numbers")
        lo, hi = float(pair[0]), float(pair[1])
        olo, ohi = outer[name]
        if not (olo <= lo < hi <= ohi):
            raise SystemExit(f"--bounds: {name}: [{lo:g}, {hi:g}] must satisfy {olo:g} <= LO < HI <= {ohi:g} "
                             f"(calibrate.py's BOUNDS or --free-air)")
        out[name] = (lo, hi)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--start", default="{}", help="JSON object of parameters replacing the shipped values")
    ap.add_argument("--evals", type=int, default=300)
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="fixed override for every run (not a calibrated parameter)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--free-air", default=None, metavar="LO,HI", help="also calibrate air_fraction within [LO, HI]")
    ap.add_argument("--bounds", default=None, metavar="JSON",
                    help='narrower bounds for named free parameters, e.g. \'{"L_1": [0.05, 0.08]}\'')
    ap.add_argument("--front-weight", type=float, default=1.0, metavar="W",
                    help="multiply the front-cavitation weights by W; W != 1 adds 17/19-mm front penalties")
    ap.add_argument("--weight", action="append", default=[], metavar="KEY=W",
                    help="multiply the weights of calibrate.py's terms of quantity KEY (e.g. p2pk) by W")
    ap.add_argument("--log", default=None, metavar="FILE", help="write every evaluation as a JSON line")
    ap.add_argument("--force", action="store_true", help="overwrite an existing --log FILE")
    args = ap.parse_args(argv)
    C.BASE.update(C.parse_sets(args.set))
    if args.free_air:
        lo, hi = (float(x) for x in args.free_air.split(","))
        FREE.append("air_fraction")
        BOUNDS["air_fraction"] = (lo, hi)
    narrowed = parse_bounds(args.bounds, {k: BOUNDS[k] for k in FREE}) if args.bounds else {}
    weights = parse_weights(args.weight)
    if not (math.isfinite(args.front_weight) and args.front_weight >= 0.0):
        raise SystemExit(f"--front-weight: {args.front_weight:g} must be a finite number >= 0")
    if args.log and Path(args.log).exists() and not args.force:
        raise SystemExit(f"--log: {args.log} exists (use --force to overwrite it)")
    BOUNDS.update(narrowed)
    p = load_params()
    values = {k: getattr(p, k) for k in FREE}
    values.update(json.loads(args.start))
    for k, (lo, hi) in narrowed.items():
        values[k] = min(max(values[k], lo), hi)
    u0 = to_unit(values)
    simplex = np.array([u0] + [np.clip(u0 + 0.08 * e, 0.0, 1.0) for e in np.eye(u0.size)])
    log = []
    t0 = time.time()
    log_file = open(args.log, "w") if args.log else None
    try:
        with Pool(args.workers) as pool:
            minimize(objective, u0, args=(pool, log, args.front_weight, log_file, weights), method="Nelder-Mead",
                     options={"maxfev": args.evals, "initial_simplex": simplex, "xatol": 1e-4, "fatol": 1e-4})
    finally:
        if log_file is not None:
            log_file.close()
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
