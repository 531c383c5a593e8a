"""MATLAB-style adaptive explicit Runge-Kutta (ode45: Dormand-Prince 5(4); ode23: Bogacki-Shampine 3(2)).

Not part of the package: the other reading of the paper's "MATLAB software" (ode45 is MATLAB's default
solver). The error control follows MATLAB's ode45/ode23: err = h·||E·K ./ max(max(|y|, |y_new|),
AbsTol/RelTol)||_inf, accepted when err <= RelTol; on failure h *= max(0.1, 0.8 (RelTol/err)^(1/(p+1)));
on success h /= max(0.2, 1.25 (err/RelTol)^(1/(p+1))). Events as in :mod:`rk_fixed` (located on the
step's Hermite interpolant, reset by ``apply_event``, restart from the event time).

    python scripts/fixed_step/rk_adaptive.py --scheme ode45 --rtol 1e-3 --atol 1e-6
"""
from __future__ import annotations

import argparse
import importlib
import json
import math
import time
import warnings

import numpy as np
from numba import njit

from pipeline.sim import integrator as integ
from pipeline.sim import model as m

DP_A = np.array([[0, 0, 0, 0, 0, 0, 0],
                 [1 / 5, 0, 0, 0, 0, 0, 0],
                 [3 / 40, 9 / 40, 0, 0, 0, 0, 0],
                 [44 / 45, -56 / 15, 32 / 9, 0, 0, 0, 0],
                 [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0, 0, 0],
                 [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0, 0],
                 [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0]], dtype=float)
DP_B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0])
DP_B4 = np.array([5179 / 57600, 0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40])
DP_C = np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1, 1])
BS_A = np.array([[0, 0, 0, 0], [1 / 2, 0, 0, 0], [0, 3 / 4, 0, 0], [2 / 9, 1 / 3, 4 / 9, 0]], dtype=float)
BS_B = np.array([2 / 9, 1 / 3, 4 / 9, 0])
BS_B2 = np.array([7 / 24, 1 / 4, 1 / 3, 1 / 8])
BS_C = np.array([0, 1 / 2, 3 / 4, 1])
SCHEMES = {"ode45": (DP_A, DP_B, DP_B - DP_B4, DP_C, 5.0), "ode23": (BS_A, BS_B, BS_B - BS_B2, BS_C, 3.0)}


@njit(cache=True)
def _adaptive(y, mode, p, t_end, rtol, atol, h_max, fs, A, b, e, c, order, rebound_ratios, graze_time,
              max_steps, out, ev_t, ev_k, ev_v, ev_m, stats):
    n = y.shape[0]
    s = b.shape[0]
    K = np.empty((s, n))
    ytmp = np.empty(n)
    ynew = np.empty(n)
    f0 = np.empty(n)
    f1 = np.empty(n)
    ytmp2 = np.empty(n)
    g_old = np.empty(m.N_EVENTS)
    g_new = np.empty(m.N_EVENTS)
    gtmp = np.empty(m.N_EVENTS)
    n_out = out.shape[0]
    dt_out = 1.0 / fs
    thr = atol / rtol
    pw = 1.0 / order
    for i in range(n):
        out[0, i] = y[i]
    j_out = 1
    t = 0.0
    h = 1e-7
    m.rhs(t, y, mode, p, f0)
    m.event_values(t, y, mode, p, g_old)
    n_ev = 0
    n_strike = 0
    k_last = -1
    t_last_event = -1.0
    stall = 0
    steps = 0
    n_rej = 0
    status = 0
    h_sum = 0.0
    while t < t_end:
        if steps >= max_steps:
            status = 2
            break
        if h > h_max:
            h = h_max
        if t + h > t_end:
            h = t_end - t
        while True:
            steps += 1
            for st in range(s):
                if st == 0:
                    for i in range(n):
                        K[0, i] = f0[i]
                    continue
                for i in range(n):
                    acc = y[i]
                    for jj in range(st):
                        acc += h * A[st, jj] * K[jj, i]
                    ytmp[i] = acc
                m.rhs(t + c[st] * h, ytmp, mode, p, f1)
                for i in range(n):
                    K[st, i] = f1[i]
            err = 0.0
            finite = True
            for i in range(n):
                acc = y[i]
                ee = 0.0
                for st in range(s):
                    acc += h * b[st] * K[st, i]
                    ee += e[st] * K[st, i]
                ynew[i] = acc
                if not math.isfinite(acc):
                    finite = False
                sc = max(max(abs(y[i]), abs(acc)), thr)
                r = h * abs(ee) / sc
                if r > err:
                    err = r
            if not finite:
                err = 1e10
            if err <= rtol:
                break
            n_rej += 1
            h = h * max(0.1, 0.8 * (rtol / err) ** pw)
            if h < 1e-15:
                status = 1
                break
        if status != 0:
            break
        m.rhs(t + h, ynew, mode, p, f1)
        m.event_values(t + h, ynew, mode, p, g_new)
        k_ev = -1
        t_ev = t + h
        for k in range(m.N_EVENTS):
            if g_old[k] >= 0.0 and g_new[k] < 0.0:
                tk = integ._locate(k, t, h, y, f0, ynew, f1, mode, p, g_old[k], g_new[k], ytmp, gtmp)
                if tk < t_ev or k_ev < 0:
                    t_ev = tk
                    k_ev = k
        t_seg = t_ev if k_ev >= 0 else t + h
        while j_out < n_out and j_out * dt_out < t_seg:
            integ._hermite(t, h, y, f0, ynew, f1, j_out * dt_out, ytmp2)
            for i in range(n):
                out[j_out, i] = ytmp2[i]
            j_out += 1
        h_sum += t_seg - t
        if k_ev >= 0:
            if t_ev > t:
                integ._hermite(t, h, y, f0, ynew, f1, t_ev, ytmp2)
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
            h = min(h, 1e-6)
        else:
            t = t + h
            for i in range(n):
                y[i] = ynew[i]
                f0[i] = f1[i]
            for k in range(m.N_EVENTS):
                g_old[k] = g_new[k]
            h = h / max(0.2, 1.25 * (max(err, 1e-300) / rtol) ** pw)
    while status == 0 and j_out < n_out:
        for i in range(n):
            out[j_out, i] = y[i]
        j_out += 1
    stats[0] = steps
    stats[1] = n_rej
    stats[2] = n_ev
    stats[3] = j_out
    return status, n_ev


def integrate_adaptive(y0, mode0, p, t_end, *, scheme="ode45", rtol=1e-3, atol=1e-6, h_max=5e-5, fs=204800.0,
                       rebound_ratios=(0.0,), graze_time=m.GRAZE_TIME, max_steps=50_000_000, **_ignored):
    A, b, e, c, order = SCHEMES[scheme]
    y = np.asarray(y0, float).copy()
    mode = np.array(mode0, dtype=np.int64)
    n_out = integ._grid(t_end, fs)
    out = np.zeros((n_out, y.size))
    n_ev_max = int(t_end * 2000) + 1000
    ev_t, ev_k = np.zeros(n_ev_max), np.zeros(n_ev_max, dtype=np.int64)
    ev_v, ev_m = np.zeros(n_ev_max), np.zeros(n_ev_max, dtype=np.int64)
    stats = np.zeros(4, dtype=np.int64)
    ratios = np.asarray(rebound_ratios, dtype=np.float64).ravel()
    t0 = time.perf_counter()
    status, n_ev = _adaptive(y, mode, np.asarray(p, float), float(t_end), float(rtol), float(atol), float(h_max),
                             float(fs), A, b, e, c, float(order), ratios, float(graze_time), int(max_steps), out,
                             ev_t, ev_k, ev_v, ev_m, stats)
    wall = time.perf_counter() - t0
    t = np.arange(n_out) / fs
    if status != 0:
        out, t = out[:int(stats[3])], t[:int(stats[3])]
    return integ.IntegrationResult(
        t=t, y=out, events={"time": ev_t[:n_ev].copy(), "kind": ev_k[:n_ev].copy(), "velocity": ev_v[:n_ev].copy(),
                            "mode_after": ev_m[:n_ev].copy()},
        success=status == 0, message=integ.STATUS_MESSAGES.get(int(status), f"status {status}"),
        stats={"integrator": f"adaptive {scheme}", "rtol": rtol, "atol": atol, "n_steps": int(stats[0]),
               "n_rejected": int(stats[1]), "n_events": int(stats[2]), "wall_time_s": wall, "status": int(status)})


def run(d, scheme, rtol, atol, duration=0.5):
    sim = importlib.import_module("pipeline.sim.simulate")
    orig = sim.integrate_rosenbrock
    sim.integrate_rosenbrock = lambda *a, **k: integrate_adaptive(
        *a, scheme=scheme, atol=atol, **{kk: vv for kk, vv in k.items() if kk not in ("rtol", "method")}, rtol=rtol)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = sim.simulate(duration=duration, overrides={"d_1": d, "d_2": d})
    finally:
        sim.integrate_rosenbrock = orig
    ir = res.integration
    row = {"d_mm": round(1e3 * d, 3), "scheme": scheme, "rtol": rtol, "atol": atol, "success": bool(res.success),
           "n_steps": ir.stats.get("n_steps"), "n_rejected": ir.stats.get("n_rejected"),
           "mean_h_s": duration / max(ir.stats.get("n_steps", 1) - ir.stats.get("n_rejected", 0), 1),
           "wall_s": round(ir.stats.get("wall_time_s", float("nan")), 2)}
    if res.success:
        s = res.summary
        row.update(v=s["impact_velocity_m_s"]["mean"], f=s["impact_frequency_hz"],
                   rear_return_ms=s["cavitation"]["rear_return_acceleration_ms_per_cycle"]["mean"],
                   p2_fluct_braking_mpa=s["p2_fluctuation_braking_pa"]["mean"] / 1e6,
                   p2_peak_braking_mpa=s["p2_peak_braking_pa"]["mean"] / 1e6,
                   front_ms=s["cavitation"]["front_ms_per_cycle"]["mean"])
    else:
        row["message"] = res.message[:200]
    if ir.y.shape[0] > 10:
        half = ir.y[ir.y.shape[0] // 2:]
        for name, idx in (("P2", m.S2), ("P2v", m.P2V), ("P1v", m.P1V), ("P3", m.S3), ("P6", m.S6)):
            row[f"rough_{name}_mpa"] = float(np.sqrt(np.mean(np.diff(half[:, idx], 2) ** 2)) / 1e6)
    return row


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scheme", default="ode45", choices=sorted(SCHEMES))
    ap.add_argument("--rtol", type=float, nargs="+", default=[1e-3])
    ap.add_argument("--atol", type=float, default=1e-6)
    ap.add_argument("--d", type=float, nargs="+", default=[0.017, 0.018, 0.019])
    ap.add_argument("--duration", type=float, default=0.5)
    a = ap.parse_args()
    for rt in a.rtol:
        for d in a.d:
            print(json.dumps(run(d, a.scheme, rt, a.atol, a.duration)), flush=True)


if __name__ == "__main__":
    main()
