"""Eigen-analysis of the shipped model's Jacobian through one steady cycle at d_1 = d_2 = 17/18/19 mm.

Not part of the package: a numerical hypothesis test (session 23h). The reference Rodas4 run gives the
states on the 204.8 kHz grid; at every grid sample of the last complete steady cycle the Jacobian of
``model.rhs`` is formed by forward differences exactly as ``integrator._rosenbrock`` does
(dj = 1e-7·max(|y_j|, state_scale_j)), in the mode the event log says holds there, and its eigenvalues
and participation factors (|left_i · right_i|, unit-free) are taken.

    python scripts/fixed_step/eigen.py [--duration 0.5] [--out eigen.npz]
"""
from __future__ import annotations

import argparse
import json

import numpy as np
import scipy.linalg as sla

from pipeline.sim import model as m
from pipeline.sim.integrator import state_scale
from pipeline.sim.simulate import simulate

NAMES = m.STATE_NAMES
REAR_SUB = (m.S2, m.P2V, m.Q2)          # rear chamber + pipeline 2


def jacobian(t, y, mode, p, scale):
    n = y.size
    f0 = np.empty(n)
    ft = np.empty(n)
    m.rhs(t, y, mode, p, f0)
    J = np.empty((n, n))
    yy = y.copy()
    for j in range(n):
        dj = 1e-7 * max(abs(y[j]), scale[j])
        yy[j] = y[j] + dj
        m.rhs(t, yy, mode, p, ft)
        yy[j] = y[j]
        J[:, j] = (ft - f0) / dj
    return J


def modes_on_grid(t, events, mode0=(m.AT_LOW, m.AT_LOW)):
    """Mode (piston, valve) holding at each grid time from the event log's mode_after."""
    et, em = events["time"], events["mode_after"]
    idx = np.searchsorted(et, t, side="right") - 1        # last event at or before t
    pm = np.where(idx >= 0, em[np.maximum(idx, 0)] // 3, mode0[0])
    vm = np.where(idx >= 0, em[np.maximum(idx, 0)] % 3, mode0[1])
    return np.stack([pm, vm], axis=1).astype(np.int64)


def participation(J):
    w, vl, vr = sla.eig(J, left=True, right=True)
    P = np.abs(vl.conj() * vr)
    P /= P.sum(axis=0, keepdims=True)
    return w, P                                              # P[i, k]: state i in mode k


def analyse(d, duration):
    res = simulate(duration=duration, overrides={"d_1": d, "d_2": d})
    assert res.success, res.message
    integ = res.integration
    P = res.params
    p = m.pack_parameters(P)
    tab = res.cycles
    k_last = len(tab["start_s"]) - 1
    t0, t1 = tab["start_s"][k_last], tab["end_s"][k_last]
    sel = np.nonzero((integ.t > t0 + 1e-7) & (integ.t < t1 - 1e-7))[0]
    t = integ.t[sel]
    Y = integ.y[sel]
    modes = modes_on_grid(t, integ.events)
    scale = state_scale(Y.shape[1])
    # phases: return acceleration (strike -> peak v_p), braking (peak v_p -> v_p = 0), stroke (rest)
    vp = Y[:, m.V_P]
    j_peak = int(np.argmax(vp))
    turn = np.nonzero((vp[j_peak:-1] > 0) & (vp[j_peak + 1:] <= 0))[0]
    j_turn = j_peak + int(turn[0]) + 1 if turn.size else len(vp) - 1
    phase = np.full(len(t), "forward stroke", dtype=object)
    phase[:j_peak] = "return acceleration"
    phase[j_peak:j_turn + 1] = "braking"
    lam_max = np.empty(len(t))
    lam_arg = np.empty(len(t), dtype=complex)
    dom = []
    rear = np.empty((len(t), 3), dtype=complex)
    lam_all = np.empty((len(t), Y.shape[1]), dtype=complex)
    dom_state = np.empty((len(t), Y.shape[1]), dtype=np.int64)
    part = np.empty((len(t), Y.shape[1], Y.shape[1]))
    for i in range(len(t)):
        J = jacobian(t[i], Y[i].copy(), modes[i], p, scale)
        w, Pp = participation(J)
        kk = int(np.argmax(np.abs(w)))
        lam_max[i] = abs(w[kk])
        lam_arg[i] = w[kk]
        order = np.argsort(-Pp[:, kk])[:3]
        dom.append(tuple((NAMES[o], round(float(Pp[o, kk]), 3)) for o in order))
        lam_all[i] = w
        dom_state[i] = np.argmax(Pp, axis=0)
        part[i] = Pp
        ws = np.linalg.eigvals(J[np.ix_(REAR_SUB, REAR_SUB)])
        rear[i] = ws[np.argsort(-np.abs(ws))]
    return dict(d=d, t=t - t0, period=t1 - t0, lam_max=lam_max, lam_arg=lam_arg, dom=dom, rear=rear,
                lam_all=lam_all, dom_state=dom_state, part=part, phase=phase, Y=Y, modes=modes, j_peak=j_peak,
                j_turn=j_turn,
                summary=res.summary)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=0.5)
    ap.add_argument("--out", default=None, help="also save the arrays to this .npz")
    a = ap.parse_args()
    out = {}
    report = {}
    for d in (0.017, 0.018, 0.019):
        r = analyse(d, a.duration)
        out[d] = r
        lm = r["lam_max"]
        i = int(np.argmax(lm))
        # dominant-mode statistics by phase
        ph = {}
        for name in ("return acceleration", "braking", "forward stroke"):
            s = r["phase"] == name
            j = np.nonzero(s)[0][np.argmax(lm[s])]
            ph[name] = dict(max_abs=float(lm[j]), lam=str(np.round(r["lam_arg"][j], 0)), t_ms=float(1e3 * r["t"][j]),
                            median_abs=float(np.median(lm[s])), dominant=r["dom"][j])
        from collections import Counter
        cnt = Counter(tuple(n for n, _ in dd[:2]) for dd in r["dom"])
        rr = np.abs(r["rear"][:, 0])
        jr = int(np.argmax(rr))
        report[d] = dict(period_ms=1e3 * r["period"], max_abs=float(lm[i]), lam=str(np.round(r["lam_arg"][i], 0)),
                         t_ms=float(1e3 * r["t"][i]), phase=r["phase"][i], dominant=r["dom"][i],
                         median_abs=float(np.median(lm)), by_phase=ph,
                         dominant_pairs=[(list(k), v) for k, v in cnt.most_common(6)],
                         rear_sub_max=float(rr[jr]), rear_sub_eigs_at_max=[str(np.round(x, 0)) for x in r["rear"][jr]],
                         rear_sub_median=float(np.median(rr)), rear_sub_t_ms=float(1e3 * r["t"][jr]),
                         rear_sub_phase=r["phase"][jr],
                         v=r["summary"]["impact_velocity_m_s"]["mean"], f=r["summary"]["impact_frequency_hz"],
                         rear_ret=r["summary"]["cavitation"]["rear_return_acceleration_ms_per_cycle"]["mean"])
    if a.out:
        np.savez(a.out, **{f"{k}_{int(1e3 * d)}": (v if not isinstance(v, list) else np.array(v, dtype=object))
                           for d, r in out.items() for k, v in r.items() if k not in ("summary",)}, allow_pickle=True)
    print(json.dumps(report, indent=1, default=str))


if __name__ == "__main__":
    main()
