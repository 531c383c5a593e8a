#!/usr/bin/env python
"""Calibrate the simulator's unstated quantities against the paper's published results.

Reproducible: deterministic model, fixed start point, Nelder-Mead with a fixed evaluation
budget per stage. Round 6 (the default) starts from the round-5 result (ROUND5) and runs
one stage of the plain objective plus penalties that keep the diameter study's frequency
and braking-fluctuation findings (STAGES_ROUND6); it exists because round 6 added two
terms to the model (the spool's A_v2 faces move oil; the floor's void is exact in a moving
chamber). ``--round 5`` is round 5 itself: three stages from START, the round-4
calibration plus a 0.2 mm return-edge overlap (with the current model it ends in a worse
optimum than ROUND5; see STAGES_ROUND6). One parameter set serves every case: the delta study (the same parameters at
delta = 0.08 / 0.10 / 0.12 mm) is the objective, never a per-case adjustment. The
pipeline-diameter study is evaluated (``--check``); round 6 keeps its frequency and
braking-fluctuation findings by one-sided penalties, never its cavitation contrast, which
this model cannot show (README, "Simulator").

Free parameters (each "calibrated" in pipeline/data/drill_default.toml, within BOUNDS,
which keep it physically sensible):
  x_3, x_4           signal-port positions (return-stroke / pre-strike reversal points) -> v, f
  d_port3, d_port4   signal-port diameters (pilot flow, spool speed)
  land_3, land_4     lands between the signal ports and their drain grooves
  l_v3 (= l_v8)      damping land length                                  -> valve impact velocity
  s_v                spool stroke                                         -> reversal time
  overlap_supply, overlap_return  metering-edge overlaps (how long a pipeline is sealed while the
                     spool crosses centre)                                -> braking peak, delta ordering
  K_rock             bit-rock stiffness (2e8-1e9 N/m)                     -> rebound (eqs. 1-10)
  P_out              return back pressure (0.5-1.5 MPa, model-notes)      -> refill of the vented chambers
  L_1, L_2           pipeline lengths (0.05 / 0.10 - 0.30 m)              -> refill, line resonance
  V_20, V_3_dead     rear-chamber and valve-left-chamber dead volumes

Objective: the sum of squared, tolerance-normalised, weighted errors of TARGETS
(Table 2 at delta = 0.1 mm; frequency, valve impact velocity and valve reversal time
of the delta study; the ~30 MPa rear peak while braking of Figure 5 and the 40 MPa at
0.08 mm; the front cavitation of ~0.8 ms at 0.08 mm) plus the one-sided penalties of
LIMITS (P1 peak <= 35 MPa and stroke <= 60 mm at 0.10 mm; front cavitation at 0.10
and 0.12 mm below the 0.8 ms of 0.08 mm; the braking peak at 0.10 and 0.12 mm below
that at 0.08 mm). Each case is a 0.5 s run from start-up; the metrics are means over
its steady cycles. The three stages differ only in the weights of the braking-peak
terms (STAGES); each starts from the previous stage's best. The result is written
with 4 significant digits.

Round 6 takes 4-6 minutes on two cores, round 5 about 14 (the three delta cases of an
evaluation run in parallel).

Usage:
  python scripts/calibrate.py              # round 6 from ROUND5, print the table
  python scripts/calibrate.py --round 5    # round 5 from START
  python scripts/calibrate.py --check      # evaluate the shipped values only (delta and diameter studies)
  python scripts/calibrate.py --write      # calibrate and write the result into the TOML
  python scripts/calibrate.py --check --set air_fraction=0.003   # any of these with fixed overrides
  python scripts/calibrate.py --check --start '{"x_4": 0.006}'    # evaluate other values of the free ones
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import time
import warnings
from multiprocessing import Pool
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline import load_params  # noqa: E402
from pipeline.sim.simulate import simulate  # noqa: E402

TOML = ROOT / "pipeline" / "data" / "drill_default.toml"
FREE = ("x_3", "x_4", "l_v3", "s_v", "K_rock", "P_out", "L_1", "d_port3", "d_port4", "overlap_return",
        "overlap_supply", "V_20", "L_2", "land_4", "land_3", "V_3_dead")
#: the round-4 calibration (git history: 9 free parameters, no overlaps) plus a 0.2 mm return-edge overlap
START = {"x_3": 0.03123, "x_4": 0.02555, "l_v3": 8.38e-05, "s_v": 0.005522, "K_rock": 3.322e8, "P_out": 1.168e6,
         "L_1": 0.05, "d_port3": 0.005992, "d_port4": 0.007425, "overlap_return": 2.0e-4, "overlap_supply": 2.0e-4,
         "V_20": 1.0e-4, "L_2": 0.10, "land_4": 0.004, "land_3": 0.004, "V_3_dead": 2.0e-6}
#: the round-5 result (START through STAGES, with the model before round 6's two terms; git f61a650)
ROUND5 = {"x_3": 0.03124, "x_4": 0.02608, "l_v3": 9.144e-05, "s_v": 0.0054, "K_rock": 4.236e8, "P_out": 1.246e6,
          "L_1": 0.05164, "d_port3": 0.00495, "d_port4": 0.008088, "overlap_return": 0.0003053,
          "overlap_supply": 7.399e-05, "V_20": 0.0001094, "L_2": 0.1025, "land_4": 0.003579, "land_3": 0.003763,
          "V_3_dead": 2.329e-06}
BOUNDS = {"x_3": (0.010, 0.045), "x_4": (0.001, 0.040), "l_v3": (3e-5, 1e-3), "s_v": (0.003, 0.006),
          "K_rock": (2e8, 1e9), "P_out": (5e5, 1.5e6), "L_1": (0.05, 0.30), "d_port3": (0.004, 0.010),
          "d_port4": (0.004, 0.010), "overlap_return": (0.0, 5e-4), "overlap_supply": (0.0, 5e-4),
          "V_20": (6.5e-5, 2e-4), "L_2": (0.10, 0.30), "land_4": (0.002, 0.012), "land_3": (0.002, 0.012),
          "V_3_dead": (1e-6, 2e-5)}
LOG_SCALED = {"l_v3", "K_rock"}
STEPS = {"x_3": 0.002, "x_4": 0.001, "l_v3": 0.3, "s_v": 0.0004, "K_rock": 0.3, "P_out": 2e5, "L_1": 0.015,
         "d_port3": 0.001, "d_port4": 0.001, "overlap_return": 1e-4, "overlap_supply": 1e-4, "V_20": 1.5e-5,
         "L_2": 0.03, "land_4": 0.002, "land_3": 0.002, "V_3_dead": 2e-6}
DELTAS = (0.8e-4, 1.0e-4, 1.2e-4)
DIAMETERS = (0.017, 0.018, 0.019)
DURATION = 0.5
#: fixed overrides applied to every run (--set NAME=VALUE), e.g. an optional model extension's parameter
BASE: dict = {}
# (quantity, delta index, target, tolerance (relative), weight)
TARGETS = [
    ("v", 1, 10.77, 0.01, 3.0), ("f", 1, 42.55, 0.005, 3.0), ("f", 0, 41.49, 0.01, 1.0), ("f", 2, 43.48, 0.01, 1.0),
    ("vimp", 0, 1.499, 0.20, 1.0), ("vimp", 1, 2.475, 0.20, 1.0), ("vimp", 2, 3.915, 0.20, 1.0),
    ("trev", 0, 2.8, 0.15, 1.0), ("trev", 1, 2.1, 0.15, 1.0), ("trev", 2, 1.8, 0.15, 0.5),
    ("p2pk", 1, 30.0, 0.15, 0.5), ("p2pk", 0, 40.0, 0.15, 1.0), ("front", 0, 0.8, 0.5, 0.5),
]
# (quantity, delta index, upper limit, tolerance (relative), weight): penalised only above the limit
LIMITS = [
    ("p1max", 1, 35.0, 0.15, 0.5), ("stroke", 1, 60.0, 0.10, 0.2),
    ("front", 1, 0.6, 0.5, 0.4), ("front", 2, 0.6, 0.5, 0.4),
    ("p2pk", 1, 34.0, 0.15, 0.5), ("p2pk", 2, 34.0, 0.15, 0.5),
]
#: per stage: (limit and target overrides {(quantity, delta index): (limit or target, weight)}, evaluations)
STAGES = [
    ({}, 700),
    ({("p2pk", 1, "limit"): (33.0, 2.0), ("p2pk", 2, "limit"): (33.0, 2.0)}, 500),
    ({("p2pk", 1, "limit"): (33.0, 2.0), ("p2pk", 2, "limit"): (33.0, 2.0), ("p2pk", 0, "target"): (40.0, 2.5)}, 500),
]
#: The diameter study's two reproduced findings as one-sided penalties (round 6): the frequency at
#: 17 and at 19 mm within F_BAND of that at 18 mm ("almost unchanged"; tested within 1 %), and the
#: rear fluctuation while braking at 17 mm at least FLUCT_RATIO times that at 18 and at 19 mm
#: ("strong at 17 mm, much less at 18 and 19"; tested > 1.4x). Each as (bound, tolerance, weight).
F_BAND = (0.008, 0.002, 1.0)
FLUCT_RATIO = (1.5, 0.1, 1.0)
DIAMETER_CASES = [{"d_1": d, "d_2": d} for d in (0.017, 0.019)]     # 18 mm is delta case 1
#: round 6 (the model with the spool's A_v2 oil and the exact floor void): one stage of the plain
#: objective plus the diameter penalties, from ROUND5. Without the diameter penalties that stage
#: (cost 1.84) loses the diameter study: 17 mm fluctuates only 1.15x as much as 18 mm and 19 mm
#: runs 1.06 % below 18 mm in frequency. Recalibrating from START instead (round 5's three stages,
#: 811 s here) ends in a worse optimum of the new model: cost 3.82 against ROUND5's 2.73, the
#: delta = 0.08 mm frequency +1.04 % (tolerance 1 %); a stage of round 5's last objective (braking
#: peaks weighted) from ROUND5 gives 2.88 and +1.09 %.
STAGES_ROUND6 = [({"diameters": True}, 400)]
NAMES = {"v": "impact velocity, m/s", "E": "impact energy, J", "f": "impact frequency, Hz", "vimp": "valve impact velocity, m/s",
         "trev": "valve reversal time, ms", "p2pk": "rear peak while braking, MPa",
         "p2fl": "rear fluctuation while braking (RMS), MPa", "front": "front cavitation, ms/cycle",
         "rear_ret": "rear cavitation in the return acceleration, ms/cycle", "p1max": "P1 max, MPa",
         "stroke": "stroke, mm"}


def run_metrics(overrides: dict) -> dict | None:
    """Means over the steady cycles of one 0.5 s run, or None if it failed."""
    try:
        res = simulate(duration=DURATION, overrides=overrides, rtol=1e-5)
    except Exception:                                   # a parameter set the model rejects
        return None
    if not res.success:
        return None
    c, k = res.cycles, res.steady_index

    def mean(key):
        with warnings.catch_warnings():          # a quantity with no value in any cycle is NaN
            warnings.simplefilter("ignore", RuntimeWarning)
            return float(np.nanmean(c[key][k:]))

    return {"v": mean("impact_velocity_m_s"), "E": mean("impact_energy_j"), "f": 1.0 / mean("period_s"),
            "vimp": mean("valve_impact_velocity_m_s"), "trev": mean("valve_reversal_time_ms"),
            "p2pk": mean("p2_peak_braking_pa") / 1e6, "p2fl": mean("p2_fluctuation_braking_pa") / 1e6,
            "front": mean("front_cavitation_ms"), "rear_ret": mean("rear_cavitation_return_ms"),
            "p1max": float(np.max(res.recording["P1"])) / 1e6, "stroke": 1e3 * mean("stroke_m")}


def evaluate(values: dict, pool, cases=None) -> list:
    """Metrics of the delta cases (or ``cases``, a list of override dicts) for ``values``."""
    cases = cases or [{"delta": d} for d in DELTAS]
    return pool.map(run_metrics, [{**BASE, **values, "l_v8": values["l_v3"], **c} for c in cases])


def residuals(runs, overrides=None) -> np.ndarray:
    """Weighted, tolerance-normalised errors (``overrides`` from STAGES)."""
    overrides = overrides or {}
    value = lambda key, i: runs[i][key] if runs[i] is not None else float("nan")
    r = []
    for key, i, target, tol, w in TARGETS:
        target, w = overrides.get((key, i, "target"), (target, w))
        a = value(key, i)
        r.append(w * (a - target) / (target * tol) if np.isfinite(a) else 100.0)
    for key, i, limit, tol, w in LIMITS:
        limit, w = overrides.get((key, i, "limit"), (limit, w))
        a = value(key, i)
        r.append(w * max(a - limit, 0.0) / (limit * tol) if np.isfinite(a) else 100.0)
    if overrides.get("diameters"):               # runs 3 and 4: d_1 = d_2 = 17 and 19 mm (DIAMETER_CASES)
        band, tol, w = F_BAND
        for i in (3, 4):
            dev = abs(value("f", i) / value("f", 1) - 1.0)
            r.append(w * max(dev - band, 0.0) / tol if np.isfinite(dev) else 100.0)
        ratio, tol, w = FLUCT_RATIO
        for i in (1, 4):
            q = value("p2fl", 3) / value("p2fl", i)
            r.append(w * max(ratio - q, 0.0) / tol if np.isfinite(q) else 100.0)
    return np.array(r)


def to_x(values, free=FREE):
    return np.array([math.log(values[k]) if k in LOG_SCALED else values[k] for k in free])


def from_x(x, base, free=FREE):
    out = dict(base)
    for k, xi in zip(free, x):
        v = math.exp(xi) if k in LOG_SCALED else float(xi)
        lo, hi = BOUNDS[k]
        out[k] = min(max(v, lo), hi)
    return out


def nelder_mead(start: dict, overrides: dict, maxfev: int, label: str, pool) -> dict:
    """One calibration stage: Nelder-Mead on FREE from ``start``."""
    from scipy.optimize import minimize

    history = []

    def cost(x):
        vals = from_x(x, start)
        cases = [{"delta": d} for d in DELTAS] + DIAMETER_CASES if overrides.get("diameters") else None
        c = float(np.sum(residuals(evaluate(vals, pool, cases), overrides) ** 2))
        history.append((c, vals))
        print(f"{label}[{len(history):3d}] cost {c:9.3f} (best {min(h[0] for h in history):.3f})", flush=True)
        return c

    x0 = to_x(start)
    simplex = [x0] + [x0 + np.eye(len(x0))[i] * STEPS[k] for i, k in enumerate(FREE)]
    minimize(cost, x0, method="Nelder-Mead",
             options={"maxfev": maxfev, "initial_simplex": np.array(simplex), "xatol": 1e-6, "fatol": 1e-3})
    return min(history, key=lambda h: h[0])[1]


def table(delta_runs, diameter_runs=None) -> str:
    lines = ["| quantity | delta, mm | target | achieved | error | tolerance |", "|---|---|---|---|---|---|"]
    for key, i, target, tol, w in TARGETS:
        a = delta_runs[i][key] if delta_runs[i] else float("nan")
        err = (a - target) / target
        ok = "met" if abs(err) <= tol else "NOT met"
        lines.append(f"| {NAMES[key]} | {DELTAS[i] * 1e3:.2f} | {target:g} | {a:.4g} | {100 * err:+.2f} % | "
                     f"±{100 * tol:g} % ({ok}) |")
    for key, i, limit, tol, w in LIMITS:
        a = delta_runs[i][key] if delta_runs[i] else float("nan")
        lines.append(f"| {NAMES[key]} | {DELTAS[i] * 1e3:.2f} | <= {limit:g} | {a:.4g} | | "
                     f"({'met' if a <= limit else 'NOT met'}) |")
    lines.append("")
    for label, runs, cases in (("delta 0.08 / 0.10 / 0.12 mm", delta_runs, DELTAS),
                               ("d_1 = d_2 = 17 / 18 / 19 mm", diameter_runs, DIAMETERS)):
        if not runs:
            continue
        lines.append(f"{label}:")
        for key, name in NAMES.items():
            lines.append(f"  {name}: " + " / ".join("failed" if r is None else f"{r[key]:.4g}" for r in runs))
    return "\n".join(lines)


def round4(values: dict) -> dict:
    """Values as written into the TOML (4 significant digits)."""
    return {k: float(f"{v:.4g}") for k, v in values.items()}


def write_toml(values: dict) -> None:
    text = TOML.read_text()
    for k, v in {**values, "l_v8": values["l_v3"]}.items():
        pattern = re.compile(r"^(" + re.escape(k) + r"\s*=\s*)([^#\n]+?)(\s*#.*)?$", re.M)
        new, n = pattern.subn(lambda mm: f"{mm.group(1)}{v:.4g}" + (mm.group(3) or ""), text)
        if n != 1:
            raise SystemExit(f"could not find '{k} =' in {TOML}")
        text = new
    TOML.write_text(text)


def parse_sets(items) -> dict:
    """NAME=VALUE strings -> {NAME: float} (text kept for a non-number, e.g. air_volumes=rear_chamber);
    a free parameter cannot also be fixed."""
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep:
            raise SystemExit(f"--set {item!r}: give NAME=VALUE")
        if name in FREE:
            raise SystemExit(f"--set {name}: it is a calibrated (free) parameter")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            out[name.strip()] = value.strip()
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="only evaluate the shipped parameters")
    ap.add_argument("--write", action="store_true", help="write the calibrated values into the TOML")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="fixed override for every run (not calibrated; not written by --write)")
    ap.add_argument("--workers", type=int, default=2, help="simulation processes (default 2)")
    ap.add_argument("--start", default=None, metavar="JSON",
                    help="with --check: JSON object of free-parameter values replacing the shipped ones "
                         "(e.g. search_contrast.py's result); other keys go to --set")
    ap.add_argument("--round", type=int, choices=(5, 6), default=6,
                    help="6 (default): one stage from the round-5 result; 5: three stages from START")
    args = ap.parse_args(argv)
    if args.start and not args.check:
        raise SystemExit("--start: only with --check")
    BASE.update(parse_sets(args.set))
    t0 = time.time()
    with Pool(args.workers) as pool:
        if args.check:
            p = load_params()
            shipped = {k: float(p[k]) for k in FREE}
            if args.start:
                given = json.loads(args.start)
                shipped.update({k: float(v) for k, v in given.items() if k in FREE})
                BASE.update({k: v for k, v in given.items() if k not in FREE})
            runs = evaluate(shipped, pool)
            diam = evaluate(shipped, pool, [{"d_1": d, "d_2": d} for d in DIAMETERS])
            print(table(runs, diam))
            print(f"cost {np.sum(residuals(runs) ** 2):.3f} ({time.time() - t0:.1f} s)")
            return 0
        best, stages = (dict(START), STAGES) if args.round == 5 else (dict(ROUND5), STAGES_ROUND6)
        for n, (overrides, maxfev) in enumerate(stages, 1):
            best = nelder_mead(best, overrides, maxfev, f"stage {n} ", pool)
            print(f"stage {n} best:", {k: f"{v:.6g}" for k, v in best.items()}, flush=True)
        best = round4(best)
        runs = evaluate(best, pool)
        diam = evaluate(best, pool, [{"d_1": d, "d_2": d} for d in DIAMETERS])
    print(f"\nbest: {best} cost {np.sum(residuals(runs) ** 2):.3f}")
    print(table(runs, diam))
    print(f"({time.time() - t0:.0f} s)")
    if args.write:
        write_toml(best)
        print(f"wrote {TOML}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
