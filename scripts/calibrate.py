#!/usr/bin/env python
"""Calibrate the simulator's unstated quantities against the paper's published results.

Reproducible: deterministic model, fixed start point (the shipped TOML), Nelder-Mead
with a fixed evaluation budget. One parameter set serves every case: the delta study
(the same parameters at delta = 0.08 / 0.10 / 0.12 mm) is part of the objective,
never a per-case adjustment.

Free parameters (each "calibrated" in pipeline/data/drill_default.toml, within bounds
that keep it physically sensible; see BOUNDS):
  x_3      signal port C3 position (return-stroke reversal point)   -> stroke, v, f
  x_4      signal port C4 position (pre-strike reversal point)      -> v, f, front cushion
  l_v3     damping land length (= l_v8)                             -> spool impact velocity
  s_v      spool stroke                                             -> reversal time
  K_rock   bit-rock stiffness (2e8-1e9 N/m)                         -> rebound (eqs. 1-10)
  P_out    return back pressure (0.5-1.5 MPa, model-notes)          -> refill of the vented chambers
  L_1      pipeline 1 length (0.05-0.3 m)                           -> front-chamber refill (cavitation)
  d_port3, d_port4  signal-port diameters (4-10 mm)                 -> pilot flow, spool speed

Objective: the sum of squared, tolerance-normalised, weighted errors of TARGETS
(Table 2 at delta = 0.1 mm; frequency, valve impact velocity and valve reversal
time of the delta study; the ~30 MPa rear peak while braking of Figure 5; the
front-chamber cavitation of ~0.8 ms at delta = 0.08 mm) plus one-sided penalties
(LIMITS): P1 peak <= 35 MPa (Figure 5 pressures stay near 0-30 MPa) and a piston
stroke <= 60 mm (model-notes 45-60 mm). Each case is a 0.5 s run from start-up;
the metrics are means over its steady cycles.

Procedure (STAGES, run in order, each Nelder-Mead from the previous stage's best
rounded to the 4 significant digits written into the TOML):
  1. from START (the round-1 calibration with K_rock = 3e8 N/m, P_out = 1 MPa,
     L_1 = 60 mm, l_v3 = 0.1 mm, 6-mm ports): the seven parameters without the
     ports, valve targets weighted 0.5, 160 evaluations;
  2. all nine parameters, valve targets weighted 1.0 (the 0.12-mm reversal time
     0.5), 220 evaluations;
  3. all nine parameters, as stage 2 plus the cavitation ordering (front
     cavitation at 0.10 and 0.12 mm <= 0.6 ms, i.e. shorter than the 0.8 ms at
     0.08 mm; the 0.08-mm front target itself weighted 0), 150 evaluations.
Stages 1-2 leave the ordering limits out (weight 0).
The parameters not listed (e.g. the valve overlaps, chosen) come from the TOML.
About 6-7 minutes on one core.

Usage:
  python scripts/calibrate.py              # calibrate from the shipped values, print the table
  python scripts/calibrate.py --check      # evaluate the shipped values only
  python scripts/calibrate.py --write      # calibrate and write the result into the TOML
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline import load_params  # noqa: E402
from pipeline.sim.simulate import simulate  # noqa: E402

TOML = ROOT / "pipeline" / "data" / "drill_default.toml"
FREE = ("x_3", "x_4", "l_v3", "s_v", "K_rock", "P_out", "L_1", "d_port3", "d_port4")
#: start of stage 1 (round-1 calibration plus the round-2 physical choices)
START = {"x_3": 0.03198, "x_4": 0.02591, "l_v3": 1.0e-4, "s_v": 0.004841, "K_rock": 3.0e8, "P_out": 1.0e6,
         "L_1": 0.06, "d_port3": 0.006, "d_port4": 0.006}
#: (free parameters, weight overrides {(quantity, delta index): weight}, evaluations)
_VALVE = [(q, i) for q in ("valve_impact_velocity_m_s", "valve_reversal_time_ms") for i in range(3)]
_NO_ORDER = {("front_cavitation_ms", 1): 0.0, ("front_cavitation_ms", 2): 0.0}
STAGES = [
    (FREE[:7], {**{k: 0.5 for k in _VALVE}, **_NO_ORDER}, 160),
    (FREE, {**{k: 1.0 for k in _VALVE}, ("valve_reversal_time_ms", 2): 0.5, **_NO_ORDER}, 220),
    (FREE, {**{k: 1.0 for k in _VALVE}, ("valve_reversal_time_ms", 2): 0.5, ("front_cavitation_ms", 0): 0.0}, 150),
]
BOUNDS = {"x_3": (0.010, 0.045), "x_4": (0.005, 0.040), "l_v3": (3e-5, 1e-3), "s_v": (0.003, 0.006),
          "K_rock": (2e8, 1e9), "P_out": (5e5, 1.5e6), "L_1": (0.05, 0.30),
          "d_port3": (0.004, 0.010), "d_port4": (0.004, 0.010)}
LOG_SCALED = {"l_v3", "K_rock"}
STEPS = {"x_3": 0.002, "x_4": 0.002, "l_v3": 0.3, "s_v": 0.0004, "K_rock": 0.3, "P_out": 2e5, "L_1": 0.015,
         "d_port3": 0.001, "d_port4": 0.001}
DELTAS = (0.8e-4, 1.0e-4, 1.2e-4)
# (quantity, delta index, target, tolerance (relative), weight)
TARGETS = [
    ("impact_velocity_m_s", 1, 10.77, 0.01, 3.0),
    ("impact_energy_j", 1, 460.03, 0.02, 0.0),
    ("impact_frequency_hz", 1, 42.55, 0.005, 3.0),
    ("impact_frequency_hz", 0, 41.49, 0.01, 1.0),
    ("impact_frequency_hz", 2, 43.48, 0.01, 1.0),
    ("valve_impact_velocity_m_s", 0, 1.499, 0.20, 1.0),      # valve weights: per stage (STAGES)
    ("valve_impact_velocity_m_s", 1, 2.475, 0.20, 1.0),
    ("valve_impact_velocity_m_s", 2, 3.915, 0.20, 1.0),
    ("valve_reversal_time_ms", 0, 2.8, 0.15, 1.0),
    ("valve_reversal_time_ms", 1, 2.1, 0.15, 1.0),
    ("valve_reversal_time_ms", 2, 1.8, 0.15, 0.5),
    ("p2_peak_braking_mpa", 1, 30.0, 0.15, 0.5),
    ("front_cavitation_ms", 0, 0.8, 1.0, 0.2),
]
# (quantity, delta index, upper limit, tolerance (relative), weight): penalised only above the limit
LIMITS = [
    ("p1_max_mpa", 1, 35.0, 0.15, 0.5),
    ("stroke_mm", 1, 60.0, 0.10, 0.3),
    # the front chamber cavitates longer at delta = 0.08 mm (0.8 ms) than at 0.10 and 0.12
    ("front_cavitation_ms", 1, 0.6, 0.5, 0.4),
    ("front_cavitation_ms", 2, 0.6, 0.5, 0.4),
]
DURATION = 0.5


def metrics(res) -> dict | None:
    """The calibrated quantities of one run (steady cycles), or None if it failed."""
    if not res.success:
        return None
    s = res.summary
    mean = lambda k: s[k]["mean"]
    return {
        "impact_velocity_m_s": mean("impact_velocity_m_s"),
        "impact_energy_j": mean("impact_energy_j"),
        "impact_frequency_hz": s["impact_frequency_hz"],
        "valve_impact_velocity_m_s": mean("valve_impact_velocity_m_s"),
        "valve_reversal_time_ms": mean("valve_reversal_time_ms"),
        "p2_peak_braking_mpa": mean("p2_peak_braking_pa") / 1e6,
        "front_cavitation_ms": s["cavitation"]["front_ms_per_cycle"]["mean"],
        "rear_cavitation_ms": s["cavitation"]["rear_ms_per_cycle"]["mean"],
        "p1_max_mpa": float(np.max(res.recording["P1"])) / 1e6,
        "stroke_mm": 1e3 * mean("stroke_m"),
    }


def evaluate(values: dict, duration=DURATION, rtol=1e-5) -> list:
    """Metrics of the three delta cases for free-parameter ``values``."""
    out = []
    for d in DELTAS:
        over = dict(values)
        over["l_v8"] = values["l_v3"]
        over["delta"] = d
        out.append(metrics(simulate(duration=duration, overrides=over, rtol=rtol)))
    return out


def _value(mets, key):
    if mets is None:
        return float("nan")
    return mets[key]


def residuals(runs, weights=None) -> np.ndarray:
    """Weighted, tolerance-normalised errors; ``weights`` overrides {(quantity, delta index): weight}."""
    weights = weights or {}
    r = []
    for key, i, target, tol, w in TARGETS:
        w = weights.get((key, i), w)
        a = _value(runs[i], key)
        r.append(w * (a - target) / (target * tol) if np.isfinite(a) else 100.0)
    for key, i, limit, tol, w in LIMITS:
        w = weights.get((key, i), w)
        a = _value(runs[i], key)
        r.append(w * max(a - limit, 0.0) / (limit * tol) if np.isfinite(a) else 100.0)
    return np.array(r)


def to_x(values, free=FREE):
    return np.array([np.log(values[k]) if k in LOG_SCALED else values[k] for k in free])


def from_x(x, free=FREE):
    out = {}
    for k, xi in zip(free, x):
        v = float(np.exp(xi)) if k in LOG_SCALED else float(xi)
        lo, hi = BOUNDS[k]
        out[k] = min(max(v, lo), hi)
    return out


def table(runs) -> str:
    lines = ["| quantity | delta, mm | target | achieved | error | tolerance |", "|---|---|---|---|---|---|"]
    for key, i, target, tol, w in TARGETS:
        a = _value(runs[i], key)
        err = (a - target) / target
        ok = "met" if abs(err) <= tol else "NOT met"
        lines.append(f"| {key} | {DELTAS[i] * 1e3:.2f} | {target:g} | {a:.4g} | {100 * err:+.2f} % | "
                     f"±{100 * tol:g} % ({ok}) |")
    for key, i, limit, tol, w in LIMITS:
        a = _value(runs[i], key)
        lines.append(f"| {key} | {DELTAS[i] * 1e3:.2f} | <= {limit:g} | {a:.4g} | | "
                     f"({'met' if a <= limit else 'NOT met'}) |")
    for key in ("impact_velocity_m_s", "stroke_mm", "front_cavitation_ms", "rear_cavitation_ms", "p1_max_mpa",
                "p2_peak_braking_mpa"):
        lines.append(f"| {key} (all) | 0.08 / 0.10 / 0.12 | | "
                     + " / ".join(f"{_value(r, key):.4g}" for r in runs) + " | | |")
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


def nelder_mead(start: dict, free, weights, maxfev: int, label: str) -> dict:
    """One calibration stage: Nelder-Mead on ``free`` from ``start`` (other START values fixed)."""
    from scipy.optimize import minimize

    history = []

    def cost(x):
        vals = {**start, **from_x(x, free)}
        c = float(np.sum(residuals(evaluate(vals), weights) ** 2))
        history.append((c, vals))
        print(f"{label}[{len(history):3d}] cost {c:10.3f}  " + "  ".join(f"{k}={vals[k]:.5g}" for k in free),
              flush=True)
        return c

    x0 = to_x(start, free)
    steps = np.array([STEPS[k] for k in free])
    simplex = [x0] + [x0 + np.eye(len(x0))[i] * steps[i] for i in range(len(x0))]
    minimize(cost, x0, method="Nelder-Mead",
             options={"maxfev": maxfev, "initial_simplex": np.array(simplex), "xatol": 1e-5, "fatol": 1e-3})
    return min(history, key=lambda h: h[0])[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="only evaluate the shipped parameters")
    ap.add_argument("--write", action="store_true", help="write the calibrated values into the TOML")
    args = ap.parse_args(argv)
    t0 = time.time()
    if args.check:
        p = load_params()
        runs = evaluate({k: float(p[k]) for k in FREE})
        print(table(runs))
        print(f"cost {np.sum(residuals(runs) ** 2):.3f} ({time.time() - t0:.1f} s)")
        return 0
    best = dict(START)
    for n, (free, weights, maxfev) in enumerate(STAGES, 1):
        best = round4(nelder_mead(best, free, weights, maxfev, f"stage {n} "))
        print(f"stage {n} best:", best, flush=True)
    runs = evaluate(best)
    print(f"\nbest: {best} cost {np.sum(residuals(runs) ** 2):.3f}")
    print(table(runs))
    print(f"({time.time() - t0:.0f} s)")
    if args.write:
        write_toml(best)
        print(f"wrote {TOML}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
