#!/usr/bin/env python
"""Diameter and delta studies with entrained air in the oil (optional model extension).

For each air fraction (``air_fraction``, volume fraction of free air at atmospheric
pressure) runs the diameter study (d_1 = d_2 = 17 / 18 / 19 mm, delta = 0.1 mm) and the
delta study (0.08 / 0.12 mm at 18 mm), everything else at the shipped values, 0.5 s runs
from start-up, one process. Prints one row per run: impact velocity, energy, frequency,
the rear chamber at the floor during the return acceleration (the sweep's
``rear_cavitation_return_ms_per_cycle``) and within 10 kPa of it, the rear and front
chambers at the floor over the whole cycle, the braking P2 peak and fluctuation, and the
valve figures. Synthetic (model) results.

Usage:
  python scripts/scan_entrained_air.py [--alpha 0,0.001,0.005] [--index 1.0] [--duration 0.5]
                                       [--rtol R] [--diameters-only] [--set NAME=VALUE ...]
                                       [--air-volumes all|chambers|rear_chamber|pipeline_2|rear_side|...]

``--air-volumes`` (diagnostic) puts the air only in that group of oil volumes (``air_volumes``,
drill_default.toml lists them).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline.sim import model as m  # noqa: E402
from pipeline.sim import simulate  # noqa: E402

CASES = [(0.017, 1e-4), (0.018, 1e-4), (0.019, 1e-4), (0.018, 8e-5), (0.018, 1.2e-4)]
NEAR_PA = 1.0e4     # "near the floor": within 10 kPa of p_cav


def near_floor_return_ms(res, k, p_cav, margin):
    """Mean over steady cycles of the time P2 <= p_cav + margin from the strike to the peak return velocity, ms."""
    t, y = res.integration.t, res.integration.y
    fs = 1.0 / (t[1] - t[0])
    tab = res.cycles
    out = []
    for i in range(k, tab["start_s"].size):
        i0 = int(math.ceil(tab["start_s"][i] * fs - 1e-9))
        i1 = min(int(math.floor(tab["end_s"][i] * fs + 1e-9)) + 1, t.size)
        if i1 - i0 < 3:
            continue
        j_peak = int(np.argmax(y[i0:i1, m.V_P]))
        out.append(1e3 * np.count_nonzero(y[i0:i0 + j_peak, m.S2] <= p_cav + margin) / fs)
    return float(np.mean(out)) if out else float("nan")


def run(alpha, d, delta, index, duration, extra, rtol=None, where="all"):
    ov = dict(extra, air_fraction=alpha, air_polytropic_index=index, d_1=d, d_2=d, delta=delta, air_volumes=where)
    t0 = time.time()
    res = simulate(None, duration, overrides=ov, rtol=rtol)
    wall = time.time() - t0
    if not res.success:
        return dict(alpha=alpha, d=d, delta=delta, status="failed: " + res.message[:60], wall=wall)
    s, tab, k = res.summary, res.cycles, res.steady_index
    mean = lambda name: float(np.nanmean(tab[name][k:]))
    return dict(alpha=alpha, d=d, delta=delta, status="ok", wall=wall,
                v=s["impact_velocity_m_s"]["mean"], E=s["impact_energy_j"]["mean"], f=s["impact_frequency_hz"],
                rear_ret=mean("rear_cavitation_return_ms"),
                rear_ret_near=near_floor_return_ms(res, k, res.params.p_cav, NEAR_PA),
                rear=mean("rear_cavitation_ms"), front=mean("front_cavitation_ms"),
                p2peak=mean("p2_peak_braking_pa") / 1e6, p2rms=mean("p2_fluctuation_braking_pa") / 1e6,
                vv=mean("valve_impact_velocity_m_s"), rev=mean("valve_reversal_time_ms"),
                p1max=float(np.max(res.recording["P1"])) / 1e6, steps=res.stats.get("n_steps"))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--alpha", default="0,0.0002,0.0005,0.001,0.002,0.005,0.01,0.02")
    ap.add_argument("--index", type=float, default=1.0, help="air polytropic index (1 isothermal, 1.4 adiabatic)")
    ap.add_argument("--duration", type=float, default=0.5)
    ap.add_argument("--rtol", type=float, default=None, help="relative tolerance (default: the shipped 1e-5)")
    ap.add_argument("--diameters-only", action="store_true", help="only the diameter study (delta = 0.1 mm)")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--air-volumes", default="all", help="oil volumes that carry the air (default all)")
    a = ap.parse_args(argv)
    extra = {}
    for item in a.set:
        name, _, value = item.partition("=")
        try:
            extra[name] = float(value)
        except ValueError:
            extra[name] = value
    warnings.simplefilter("ignore")
    cols = ("alpha", "d", "delta", "v", "E", "f", "rear_ret", "rear_ret_near", "rear", "front", "p2peak", "p2rms",
            "vv", "rev", "p1max", "steps", "wall", "status")
    print("\t".join(cols))
    for alpha in (float(x) for x in a.alpha.split(",")):
        for d, delta in (CASES[:3] if a.diameters_only else CASES):
            row = run(alpha, d, delta, a.index, a.duration, extra, a.rtol, a.air_volumes)
            print("\t".join(f"{row[c]:.4g}" if isinstance(row.get(c), float) else str(row.get(c, ""))
                            for c in cols), flush=True)


if __name__ == "__main__":
    main()
