#!/usr/bin/env python
"""Calibrate the simulator's unstated quantities against the paper's published results.

Reproducible: deterministic model, fixed start point, Nelder-Mead with a fixed
iteration budget. One parameter set serves every case; the delta study is part
of the objective (the same parameters at delta = 0.08 / 0.10 / 0.12 mm), never a
per-case adjustment.

Free parameters (all "chosen, calibrated" in pipeline/data/drill_default.toml):
  x_3    signal port C3 position (return-stroke reversal point) -> stroke, v, f
  x_4    signal port C4 position (pre-strike reversal point)    -> v, f
  l_v3   damping land length (= l_v8)                           -> spool impact velocity
  s_v    spool stroke                                           -> reversal time

Targets (issue #4): Table 2 simulation column and the delta study of Figure 10.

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
FREE = ("x_3", "x_4", "l_v3", "s_v")
BOUNDS = {"x_3": (0.010, 0.045), "x_4": (0.010, 0.045), "l_v3": (3e-5, 1e-3), "s_v": (0.003, 0.006)}
LOG_SCALED = {"l_v3"}
DELTAS = (0.8e-4, 1.0e-4, 1.2e-4)
# (quantity, delta index, target, tolerance (relative), weight)
TARGETS = [
    ("impact_velocity_m_s", 1, 10.77, 0.01, 3.0),
    ("impact_energy_j", 1, 460.03, 0.02, 0.0),
    ("impact_frequency_hz", 1, 42.55, 0.005, 3.0),
    ("impact_frequency_hz", 0, 41.49, 0.01, 1.0),
    ("impact_frequency_hz", 2, 43.48, 0.01, 1.0),
    ("valve_impact_velocity_m_s", 0, 1.499, 0.20, 0.5),
    ("valve_impact_velocity_m_s", 1, 2.475, 0.20, 0.5),
    ("valve_impact_velocity_m_s", 2, 3.915, 0.20, 0.5),
    ("valve_reversal_time_ms", 0, 2.8, 0.15, 0.5),
    ("valve_reversal_time_ms", 1, 2.1, 0.15, 0.5),
    ("valve_reversal_time_ms", 2, 1.8, 0.15, 0.5),
]
DURATION = 0.45


def evaluate(values: dict, duration=DURATION, rtol=1e-5) -> list[dict]:
    """Summaries of the three delta cases for free-parameter ``values``."""
    out = []
    for d in DELTAS:
        over = dict(values)
        over["l_v8"] = values["l_v3"]
        over["delta"] = d
        res = simulate(duration=duration, overrides=over, rtol=rtol)
        out.append(res.summary if res.success else None)
    return out


def _value(summary, key):
    if summary is None:
        return float("nan")
    v = summary[key]
    return v["mean"] if isinstance(v, dict) else v


def residuals(summaries) -> np.ndarray:
    r = []
    for key, i, target, tol, w in TARGETS:
        a = _value(summaries[i], key)
        r.append(w * (a - target) / (target * tol) if np.isfinite(a) else 100.0)
    return np.array(r)


def to_x(values):
    return np.array([np.log(values[k]) if k in LOG_SCALED else values[k] for k in FREE])


def from_x(x):
    out = {}
    for k, xi in zip(FREE, x):
        v = float(np.exp(xi)) if k in LOG_SCALED else float(xi)
        lo, hi = BOUNDS[k]
        out[k] = min(max(v, lo), hi)
    return out


def table(summaries) -> str:
    lines = [f"| quantity | delta, mm | target | achieved | error | tolerance |", "|---|---|---|---|---|---|"]
    for key, i, target, tol, w in TARGETS:
        a = _value(summaries[i], key)
        err = (a - target) / target
        ok = "met" if abs(err) <= tol else "NOT met"
        lines.append(f"| {key} | {DELTAS[i] * 1e3:.2f} | {target:g} | {a:.4g} | {100 * err:+.2f} % | "
                     f"±{100 * tol:g} % ({ok}) |")
    return "\n".join(lines)


def write_toml(values: dict) -> None:
    text = TOML.read_text()
    for k, v in {**values, "l_v8": values["l_v3"]}.items():
        pattern = re.compile(r"^(" + re.escape(k) + r"\s*=\s*)([^#\n]+?)(\s*#.*)?$", re.M)
        new, n = pattern.subn(lambda mm: f"{mm.group(1)}{v:.4g}" + (mm.group(3) or ""), text)
        if n != 1:
            raise SystemExit(f"could not find '{k} =' in {TOML}")
        text = new
    TOML.write_text(text)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="only evaluate the shipped parameters")
    ap.add_argument("--write", action="store_true", help="write the calibrated values into the TOML")
    ap.add_argument("--maxfev", type=int, default=80, help="objective evaluations (3 simulations each)")
    args = ap.parse_args(argv)
    p = load_params()
    start = {k: float(p[k]) for k in FREE}
    t0 = time.time()
    if args.check:
        summaries = evaluate(start)
        print(table(summaries))
        print(f"cost {np.sum(residuals(summaries) ** 2):.3f} ({time.time() - t0:.1f} s)")
        return 0
    from scipy.optimize import minimize

    history = []

    def cost(x):
        vals = from_x(x)
        c = float(np.sum(residuals(evaluate(vals)) ** 2))
        history.append((c, vals))
        print(f"[{len(history):3d}] cost {c:10.3f}  " + "  ".join(f"{k}={v:.5g}" for k, v in vals.items()),
              flush=True)
        return c

    x0 = to_x(start)
    steps = np.array([0.003, 0.003, 0.4, 0.0005])
    simplex = [x0] + [x0 + np.eye(len(x0))[i] * steps[i] for i in range(len(x0))]
    minimize(cost, x0, method="Nelder-Mead",
             options={"maxfev": args.maxfev, "initial_simplex": np.array(simplex), "xatol": 1e-5, "fatol": 1e-3})
    best_c, best = min(history, key=lambda h: h[0])
    summaries = evaluate(best)
    print("\nbest:", {k: f"{v:.5g}" for k, v in best.items()}, f"cost {best_c:.3f}")
    print(table(summaries))
    print(f"({time.time() - t0:.0f} s)")
    if args.write:
        write_toml(best)
        print(f"wrote {TOML}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
