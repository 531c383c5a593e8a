"""A fixed-step explicit Runge-Kutta driver for the shipped model (numba), for a numerical hypothesis test.

Not part of the package and not to be shipped: it asks whether a fixed-step explicit integrator (as the
paper's "MATLAB software" may have used: ode1-ode5) near its stability limit makes the rear-chamber
contrast of Figure 11 (17 mm vs 18/19 mm) appear. It calls ``model.rhs``, ``event_values`` and
``apply_event`` unchanged and mimics ``integrator._rosenbrock``'s event handling: after every step the
armed events are checked for a sign change (>= 0 to < 0), the earliest is located on the step's cubic
Hermite interpolant (the integrator's own ``_locate``), the state is reset there (``apply_event``, with
the same graze rule) and fixed stepping restarts from the event time. Output: the same uniform grid
(Hermite interpolant) and event log as :func:`pipeline.sim.integrator.integrate_rosenbrock`, so
``simulate()``'s cycle table and summary apply to it unchanged (:func:`run` patches it in).

    python scripts/fixed_step/rk_fixed.py --h 3.6e-7 --d 0.017 0.018 0.019
"""
from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np
from numba import njit

from pipeline.sim import integrator as integ
from pipeline.sim import model as m

# explicit Butcher tableaus (A strictly lower, b, c)
TABLEAUS = {
    "ode1": (np.zeros((1, 1)), np.array([1.0]), np.array([0.0])),
    "ode2": (np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([0.5, 0.5]), np.array([0.0, 1.0])),
    # MATLAB ode3: Bogacki-Shampine, the third-order solution
    "ode3": (np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.75, 0.0]]),
             np.array([2 / 9, 1 / 3, 4 / 9]), np.array([0.0, 0.5, 0.75])),
    "ode4": (np.array([[0.0, 0, 0, 0], [0.5, 0, 0, 0], [0.0, 0.5, 0, 0], [0.0, 0.0, 1.0, 0]]),
             np.array([1 / 6, 1 / 3, 1 / 3, 1 / 6]), np.array([0.0, 0.5, 0.5, 1.0])),
    # MATLAB ode5: Dormand-Prince, the fifth-order solution (6 stages)
    "ode5": (np.array([[0, 0, 0, 0, 0, 0],
                       [1 / 5, 0, 0, 0, 0, 0],
                       [3 / 40, 9 / 40, 0, 0, 0, 0],
                       [44 / 45, -56 / 15, 32 / 9, 0, 0, 0],
                       [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0, 0],
                       [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0]], dtype=float),
             np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]),
             np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])),
}


@njit(cache=True)
def _fixed(y, mode, p, t_end, h, fs, A, b, c, rebound_ratios, graze_time, out, ev_t, ev_k, ev_v, ev_m, stats):
    n = y.shape[0]
    s = b.shape[0]
    K = np.empty((s, n))
    ytmp = np.empty(n)
    ynew = np.empty(n)
    f0 = np.empty(n)
    f1 = np.empty(n)
    g_old = np.empty(m.N_EVENTS)
    g_new = np.empty(m.N_EVENTS)
    gtmp = np.empty(m.N_EVENTS)
    ytmp2 = np.empty(n)
    n_out = out.shape[0]
    dt_out = 1.0 / fs
    for i in range(n):
        out[0, i] = y[i]
    j_out = 1
    t = 0.0
    m.rhs(t, y, mode, p, f0)
    m.event_values(t, y, mode, p, g_old)
    n_ev = 0
    n_strike = 0
    k_last = -1
    t_last_event = -1.0
    stall = 0
    steps = 0
    status = 0
    while t < t_end:
        hh = h if t + h <= t_end else t_end - t
        steps += 1
        for st in range(s):
            if st == 0:
                for i in range(n):
                    K[0, i] = f0[i]
                continue
            for i in range(n):
                acc = y[i]
                for jj in range(st):
                    acc += hh * A[st, jj] * K[jj, i]
                ytmp[i] = acc
            m.rhs(t + c[st] * hh, ytmp, mode, p, f1)
            for i in range(n):
                K[st, i] = f1[i]
        finite = True
        for i in range(n):
            acc = y[i]
            for st in range(s):
                acc += hh * b[st] * K[st, i]
            ynew[i] = acc
            if not math.isfinite(acc):
                finite = False
        if not finite:
            status = 3
            break
        m.rhs(t + hh, ynew, mode, p, f1)
        m.event_values(t + hh, ynew, mode, p, g_new)
        k_ev = -1
        t_ev = t + hh
        for k in range(m.N_EVENTS):
            if g_old[k] >= 0.0 and g_new[k] < 0.0:
                tk = integ._locate(k, t, hh, y, f0, ynew, f1, mode, p, g_old[k], g_new[k], ytmp, gtmp)
                if tk < t_ev or k_ev < 0:
                    t_ev = tk
                    k_ev = k
        t_seg = t_ev if k_ev >= 0 else t + hh
        while j_out < n_out and j_out * dt_out < t_seg:
            integ._hermite(t, hh, y, f0, ynew, f1, j_out * dt_out, ytmp2)
            for i in range(n):
                out[j_out, i] = ytmp2[i]
            j_out += 1
        if k_ev >= 0:
            if t_ev > t:
                integ._hermite(t, hh, y, f0, ynew, f1, t_ev, ytmp2)
                for i in range(n):
                    y[i] = ytmp2[i]
            if n_ev >= ev_t.shape[0]:
                status = 4
                break
            ratio = 0.0
            if k_ev == m.EV_STRIKE:
                ratio = rebound_ratios[min(n_strike, rebound_ratios.shape[0] - 1)]
                n_strike += 1
            graze = k_ev == k_last and t_ev - t_last_event < graze_time
            v_before = m.apply_event(k_ev, t_ev, y, mode, p, ratio, graze)
            k_last = k_ev
            ev_t[n_ev] = t_ev
            ev_k[n_ev] = k_ev
            ev_v[n_ev] = v_before
            ev_m[n_ev] = mode[0] * 3 + mode[1]
            n_ev += 1
            if t_ev - t_last_event < 1e-12:
                stall += 1
                if stall > 50:
                    status = 6
                    break
            else:
                stall = 0
            t_last_event = t_ev
            t = t_ev
            m.rhs(t, y, mode, p, f0)
            m.event_values(t, y, mode, p, g_old)
        else:
            t = t + hh
            for i in range(n):
                y[i] = ynew[i]
                f0[i] = f1[i]
            for k in range(m.N_EVENTS):
                g_old[k] = g_new[k]
    while status == 0 and j_out < n_out:
        for i in range(n):
            out[j_out, i] = y[i]
        j_out += 1
    stats[0] = steps
    stats[1] = n_ev
    stats[2] = j_out
    return status, n_ev


def integrate_fixed(y0, mode0, p, t_end, *, h, scheme="ode4", fs=204800.0, rebound_ratios=(0.0,), graze_steps=0.0,
                    **_ignored):
    """Same output as :func:`integrate_rosenbrock` (an :class:`IntegrationResult`), fixed step ``h``.

    ``graze_steps``: the same stop event again within this many steps is a graze (the body rests on
    its stop, :func:`model.apply_event`); 0 keeps the model's GRAZE_TIME (1e-9 s), which a fixed step
    of ~1e-7 s never resolves: a spool pressed onto stop B while its cushion C_v5 relaxes (~0.13 us)
    then re-arrives every step (observed: ode1-ode5 at h >= 2.7-3e-7 s, the first stop-B arrival).
    """
    A, b, c = TABLEAUS[scheme]
    y = np.asarray(y0, float).copy()
    mode = np.array(mode0, dtype=np.int64)
    n_out = integ._grid(t_end, fs)
    out = np.zeros((n_out, y.size))
    n_ev_max = int(t_end * 2000) + 1000
    ev_t = np.zeros(n_ev_max)
    ev_k = np.zeros(n_ev_max, dtype=np.int64)
    ev_v = np.zeros(n_ev_max)
    ev_m = np.zeros(n_ev_max, dtype=np.int64)
    stats = np.zeros(4, dtype=np.int64)
    ratios = np.asarray(rebound_ratios, dtype=np.float64).ravel()
    t0 = time.perf_counter()
    graze_time = max(m.GRAZE_TIME, graze_steps * h)
    status, n_ev = _fixed(y, mode, np.asarray(p, float), float(t_end), float(h), float(fs), A, b, c, ratios,
                          graze_time, out,
                          ev_t, ev_k, ev_v, ev_m, stats)
    wall = time.perf_counter() - t0
    t = np.arange(n_out) / fs
    n_written = int(stats[2])
    if status != 0:
        out, t = out[:n_written], t[:n_written]
    return integ.IntegrationResult(
        t=t, y=out,
        events={"time": ev_t[:n_ev].copy(), "kind": ev_k[:n_ev].copy(), "velocity": ev_v[:n_ev].copy(),
                "mode_after": ev_m[:n_ev].copy()},
        success=status == 0, message=integ.STATUS_MESSAGES.get(int(status), f"status {status}"),
        stats={"integrator": f"fixed-step {scheme}", "h_s": h, "graze_time_s": graze_time, "n_steps": int(stats[0]),
               "n_events": int(stats[1]),
               "wall_time_s": wall, "status": int(status)})


def run(d, h, scheme="ode4", duration=0.5, overrides=None, graze_steps=0.0):
    """``simulate()`` at d_1 = d_2 = d with the fixed-step driver patched in; the sweep's figures."""
    import warnings

    import importlib

    sim = importlib.import_module("pipeline.sim.simulate")

    orig = sim.integrate_rosenbrock
    sim.integrate_rosenbrock = lambda *a, **k: integrate_fixed(*a, h=h, scheme=scheme, graze_steps=graze_steps, **k)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = sim.simulate(duration=duration, overrides={"d_1": d, "d_2": d, **(overrides or {})})
    finally:
        sim.integrate_rosenbrock = orig
    row = {"d_mm": round(1e3 * d, 3), "scheme": scheme, "h_s": h, "graze_steps": graze_steps,
           "success": bool(res.success)}
    ir = res.integration
    row["wall_s"] = round(ir.stats.get("wall_time_s", float("nan")), 2)
    if res.success:
        s = res.summary
        row.update(v=s["impact_velocity_m_s"]["mean"], f=s["impact_frequency_hz"],
                   rear_return_ms=s["cavitation"]["rear_return_acceleration_ms_per_cycle"]["mean"],
                   p2_fluct_braking_mpa=s["p2_fluctuation_braking_pa"]["mean"] / 1e6,
                   p2_peak_braking_mpa=s["p2_peak_braking_pa"]["mean"] / 1e6,
                   front_ms=s["cavitation"]["front_ms_per_cycle"]["mean"], n_cycles=s["n_cycles"])
    else:
        row["message"] = res.message[:200]
        if ir.success and res.cycles:                 # integrated, but no steady state: last cycles raw
            tab = res.cycles
            sl = slice(max(len(tab["period_s"]) // 2, 0), None)
            row.update(v_raw=float(np.nanmean(tab["impact_velocity_m_s"][sl])),
                       f_raw=float(1.0 / np.nanmean(tab["period_s"][sl])),
                       rear_return_ms_raw=float(np.nanmean(tab["rear_cavitation_return_ms"][sl])),
                       p2_fluct_braking_mpa_raw=float(np.nanmean(tab["p2_fluctuation_braking_pa"][sl])) / 1e6)
    # step-scale roughness of the grid signals over the second half: RMS of the second difference (MPa)
    if ir.y.shape[0] > 10:
        half = ir.y[ir.y.shape[0] // 2:]
        for name, idx in (("P2", m.S2), ("P2v", m.P2V), ("P1v", m.P1V), ("P3", m.S3), ("P6", m.S6)):
            row[f"rough_{name}_mpa"] = float(np.sqrt(np.mean(np.diff(half[:, idx], 2) ** 2)) / 1e6)
    return row


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--h", type=float, nargs="+", required=True)
    ap.add_argument("--d", type=float, nargs="+", default=[0.017, 0.018, 0.019])
    ap.add_argument("--scheme", default="ode4", choices=sorted(TABLEAUS))
    ap.add_argument("--duration", type=float, default=0.5)
    ap.add_argument("--set", nargs="*", default=[], help="NAME=VALUE overrides (floats)")
    ap.add_argument("--graze-steps", type=float, default=0.0, help="graze window in steps (0: model.GRAZE_TIME)")
    a = ap.parse_args()
    ov = {k: float(v) for k, v in (x.split("=") for x in a.set)}
    for h in a.h:
        for d in a.d:
            print(json.dumps(run(d, h, a.scheme, a.duration, ov, a.graze_steps)), flush=True)


if __name__ == "__main__":
    main()
