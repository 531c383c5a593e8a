"""Per-cycle quantities of a simulated run and the start-up transient (pure array functions).

A cycle runs from one strike to the next. Its impact velocity is that of the
strike that closes it, its rebound velocity that of the strike that opens it.
"""

from __future__ import annotations

import math

import numpy as np

from ..stats import describe as stat  # noqa: F401  (the summary-schema statistic, shared with analyse)
from . import model as m


def steady_start(periods, impact_velocities, tolerance=0.002, min_cycles=3) -> int:
    """Index of the first cycle from which period and impact velocity stay settled.

    The reference is the mean of the last quarter of the cycles. Cycle k starts the
    steady state when it and the ``min_cycles`` − 1 cycles after it lie within the band of
    the reference in both period and impact velocity, and no earlier cycle does (a random
    excursion later in the run, e.g. one hard rock, does not discard the cycles before it);
    the band of each is ``tolerance``, widened to four
    of its own coefficients of variation over the last half when the cycles scatter by
    design (``rock_variation``) or by a multi-periodic limit cycle. (One band for both, from
    the larger scatter, which is the velocity's, let a still-settling first cycle in: its
    period 2.5-7 robust SD short under rock_variation = 0.03.)

    Parameters
    ----------
    periods, impact_velocities : ndarray, shape (n_cycles,)
        s and m/s.
    tolerance : float
        Relative band.
    min_cycles : int
        Fewest steady cycles that must remain.

    Returns
    -------
    int
        Cycle index, or -1 if fewer than ``min_cycles`` settled cycles are found.
    """
    T = np.asarray(periods, float)
    v = np.asarray(impact_velocities, float)
    n = T.size
    if n < min_cycles:
        return -1
    # scatter by design (rock variation) or a multi-periodic cycle: measured on the last half, with
    # the slow drift of the start-up removed (differences of successive cycles), for each quantity
    # on its own (the velocity scatters about three times as much as the period)
    tail = slice(n // 2, n)
    last = slice(max(n - max(min_cycles, n // 4), 0), n)      # reference: the last cycles
    ok = np.ones(n, dtype=bool)
    for x in (T, v):
        cv = np.std(np.diff(x[tail])) / np.mean(x[tail]) / math.sqrt(2.0) if n - n // 2 > 2 else 0.0
        ref = np.mean(x[last])
        ok &= np.abs(x - ref) <= max(tolerance, 4.0 * cv) * ref
    runs = np.convolve(ok.astype(int), np.ones(min_cycles, dtype=int), mode="valid")  # ok cycles in k..k+m-1
    # the cycles from k on must also have stopped drifting: a start-up still converging at the end of
    # a short run passes the band of its own last cycles (m_p = 40 kg, 0.5 s: 3 "steady" cycles at
    # 5.75-5.88 m/s, the settled value 5.95 m/s)
    for k in np.flatnonzero(runs == min_cycles):
        if not (_drifts(T[k:], tolerance) or _drifts(v[k:], tolerance)):
            return int(k)
    return -1


#: |slope| / its standard error above which a trend over the steady cycles is not scatter
DRIFT_T = 4.0


def _drifts(x, tolerance) -> bool:
    """Whether ``x`` (one quantity per cycle) has a trend that is significant (t > :data:`DRIFT_T`)
    and changes it by more than ``tolerance`` (relative) over its cycles."""
    n = x.size
    if n < 3:
        return False
    i = np.arange(n, dtype=float) - 0.5 * (n - 1)
    slope = float(np.dot(i, x - x.mean()) / np.dot(i, i))
    if abs(slope) * (n - 1) <= tolerance * abs(x.mean()):
        return False
    resid = x - x.mean() - slope * i
    se = math.sqrt(float(np.dot(resid, resid)) / (n - 2) / float(np.dot(i, i)))
    return abs(slope) > DRIFT_T * se


def _crossings_down(x):
    """Indices i where x[i] > 0 >= x[i+1]."""
    return np.nonzero((x[:-1] > 0) & (x[1:] <= 0))[0]


def cycle_table(t, y, events, params, p_cav, rebound_ratios=None) -> dict:
    """Per-cycle quantities from the model's own state and event log.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Grid times, s.
    y : ndarray, shape (n, 15)
        States on the grid.
    events : dict
        ``time``, ``kind``, ``velocity`` arrays of the integrator's event log.
    params : DrillParams
    p_cav : float
        Cavitation floor, Pa.
    rebound_ratios : ndarray, optional
        The integrator's rebound velocity / impact velocity of each strike (the last one repeats).
        Given, a cycle's rebound velocity is the one the strike sets, at the event; without them it is
        v_p at the first output sample after the strike (up to one sample of acceleration later).

    Returns
    -------
    dict of ndarray, one entry per cycle
        ``start_s``, ``end_s``, ``period_s``, ``impact_velocity_m_s``, ``rebound_velocity_m_s``,
        ``impact_energy_j``, ``stroke_m``, ``valve_impact_velocity_m_s`` (mean of the cycle's
        spool arrivals), ``valve_reversal_time_ms`` (mean of the cycle's reversals), the same for each
        direction, ``valve_impact_velocity_to_a_m_s`` / ``valve_reversal_time_to_a_ms`` (the arrival in
        position A, x_v = 0: the switch to the return stroke, just before the strike) and ``..._to_b_...``
        (position B, x_v = s_v: the switch to the impact stroke, during the return stroke),
        ``p2_peak_braking_pa``, ``p2_fluctuation_braking_pa`` (RMS of P2 about its straight-line
        trend while braking), ``<chamber>_cavitation_ms`` for P1..P4 and
        ``rear_cavitation_return_ms`` (the rear chamber at the floor from the strike to the peak
        return velocity: the return acceleration of the paper's Figure 11).
    """
    fs = 1.0 / (t[1] - t[0]) if t.size > 1 else 1.0
    ev_t, ev_k, ev_v = events["time"], events["kind"], events["velocity"]
    strike = ev_k == m.EV_STRIKE
    t_strike = ev_t[strike]
    v_strike = -ev_v[strike]                      # impact velocity = |v_p| just before (v_p < 0)
    # valve reversals: from leaving one stop (a release, or an arrival the spool bounced off)
    # to the arrival at the other stop
    ev_mode = events.get("mode_after", np.zeros(ev_k.size, dtype=np.int64))
    rev_start, rev_time, rev_speed, rev_to = [], [], [], []
    depart_t, depart_stop = None, None
    for tk, kk, vk, mk in zip(ev_t, ev_k, ev_v, ev_mode):
        if kk == m.EV_VALVE_RELEASE:
            depart_t = tk
        elif kk in (m.EV_VALVE_LOW, m.EV_VALVE_HIGH):
            if depart_t is not None and depart_stop is not None and kk != depart_stop:
                rev_start.append(depart_t)
                rev_time.append(tk - depart_t)
                rev_speed.append(abs(vk))
                rev_to.append("A" if kk == m.EV_VALVE_LOW else "B")
            depart_stop = kk
            depart_t = tk if (mk % 3) == m.FREE else None
    rev_start = np.asarray(rev_start)
    rev_time = np.asarray(rev_time)
    rev_speed = np.asarray(rev_speed)
    rev_to = np.asarray(rev_to, dtype="<U1")
    n_cyc = max(t_strike.size - 1, 0)
    out = {k: np.full(n_cyc, np.nan) for k in (
        "start_s", "end_s", "period_s", "impact_velocity_m_s", "rebound_velocity_m_s", "impact_energy_j",
        "stroke_m", "valve_impact_velocity_m_s", "valve_reversal_time_ms", "valve_impact_velocity_to_a_m_s",
        "valve_reversal_time_to_a_ms", "valve_impact_velocity_to_b_m_s", "valve_reversal_time_to_b_ms", "p2_peak_braking_pa",
        "p2_fluctuation_braking_pa", "rear_cavitation_return_ms", "front_cavitation_ms", "rear_cavitation_ms",
        "valve_left_cavitation_ms", "valve_right_cavitation_ms")}
    x_p, v_p = y[:, m.X_P], y[:, m.V_P]
    P = {name: np.maximum(y[:, idx], p_cav) for name, idx in
         (("front", m.S1), ("rear", m.S2), ("valve_left", m.S3), ("valve_right", m.S4))}
    for i in range(n_cyc):
        t0, t1 = t_strike[i], t_strike[i + 1]
        out["start_s"][i], out["end_s"][i] = t0, t1
        out["period_s"][i] = t1 - t0
        out["impact_velocity_m_s"][i] = v_strike[i + 1]
        out["impact_energy_j"][i] = 0.5 * params.m_p * v_strike[i + 1] ** 2
        i0 = int(math.ceil(t0 * fs - 1e-9))
        i1 = min(int(math.floor(t1 * fs + 1e-9)) + 1, t.size)
        if i1 - i0 < 3:
            continue
        if rebound_ratios is not None:
            # as the strike event sets it (model.apply_event): a rebound slower than v_rest rests
            v_r = float(rebound_ratios[min(i, len(rebound_ratios) - 1)]) * v_strike[i]
            out["rebound_velocity_m_s"][i] = v_r if v_r >= params.v_rest else 0.0
        else:
            out["rebound_velocity_m_s"][i] = max(v_p[i0], 0.0) if i0 < t.size else np.nan
        out["stroke_m"][i] = x_p[i0:i1].max()
        sel = (rev_start >= t0) & (rev_start < t1)
        if sel.any():
            out["valve_reversal_time_ms"][i] = 1e3 * rev_time[sel].mean()
            out["valve_impact_velocity_m_s"][i] = rev_speed[sel].mean()
        for to in ("A", "B"):
            one = sel & (rev_to == to)
            if one.any():
                out[f"valve_reversal_time_to_{to.lower()}_ms"][i] = 1e3 * rev_time[one].mean()
                out[f"valve_impact_velocity_to_{to.lower()}_m_s"][i] = rev_speed[one].mean()
        # braking phase: from the peak return velocity to the turnaround (v_p falls through 0)
        seg_v = v_p[i0:i1]
        j_peak = int(np.argmax(seg_v))
        turn = _crossings_down(seg_v[j_peak:])
        j_turn = j_peak + (int(turn[0]) + 1 if turn.size else seg_v.size - 1 - j_peak)
        braking = P["rear"][i0 + j_peak:i0 + j_turn + 1]
        out["p2_peak_braking_pa"][i] = braking.max()
        if braking.size > 2:
            tb = np.arange(braking.size, dtype=float)
            trend = np.polyval(np.polyfit(tb, braking, 1), tb)
            out["p2_fluctuation_braking_pa"][i] = float(np.sqrt(np.mean((braking - trend) ** 2)))
        out["rear_cavitation_return_ms"][i] = 1e3 * np.count_nonzero(
            P["rear"][i0:i0 + j_peak] <= p_cav + 1.0) / fs
        for name, pres in P.items():
            out[f"{name}_cavitation_ms"][i] = 1e3 * np.count_nonzero(pres[i0:i1] <= p_cav + 1.0) / fs
    out["valve_reversals"] = {"start_s": rev_start, "time_ms": 1e3 * rev_time, "impact_velocity_m_s": rev_speed,
                              "to": rev_to}
    return out
