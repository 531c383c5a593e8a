"""A late switch whose rebound drifts back onto the bit: what-if seed 2, point 27 (scripts/whatif_audit.py).

Spool at 0.92 of its stroke at the strike (x_4 7.3 mm, delta 0.062 mm, P_out 2.75 MPa): the rear chamber
is still on supply, the rebound compresses it (a knee out of ~14 MPa into a 29 MPa spike), the spool closes
it as the piston rebounds, which brakes the piston in a ~35 MPa hump 3.4 ms later and the front chamber
pushes it back onto the bit: a second, weak strike (0.47-1.15 m/s) 9 ms after the main one (8.86 m/s).
The old detector rejected the rebound spike (P2's median over 0.2·T0 after it, the braking hump, above the
split) and took the hump, timed at the trough before it: every main strike 133 samples late, and eq. 27
closed over the whole cycle (the secondary strike inside it) gave 9.58 m/s, without a warning.
"""

import warnings

import numpy as np
import pytest

from audit_points import analyse_point, simulate_point
from pipeline.analysis import analyse

SEED, POINT = 2, 27


@pytest.fixture(scope="module")
def point_27(audit):
    return simulate_point(audit, SEED, POINT)


@pytest.fixture(scope="module", params=[0.0, 2e5])
def analysed(request, audit, point_27):
    noise = request.param
    return (noise, *analyse_point(audit, point_27, SEED, POINT, noise))


def _truth(sim):
    t = sim.recording.events["strikes"]
    v = -sim.recording["v_p"][t - 1]                          # impact velocity, m/s
    main = v > 0.5 * v.max()
    return t, v, main


def test_regime(point_27):
    t, v, main = _truth(point_27)
    assert np.median(point_27.recording["x_v"][t]) / point_27.params.s_v > 0.9      # a late switch
    assert main[::2].all() and not main[1::2].any()           # main and secondary strikes in turn
    assert v[~main].max() < 1.2 < 8.8 < v[main].min()


def test_main_strikes_timed_at_the_rebound_knee(analysed, point_27):
    _, res, _ = analysed
    t, _, main = _truth(point_27)
    assert res.strikes.size == main.sum()                     # one per main strike, none spurious
    assert np.abs(res.strikes - t[main]).max() <= 2


def test_secondary_strike_warned_and_the_cycles_split(analysed, point_27):
    noise, res, warned = analysed
    t, v, main = _truth(point_27)
    msg = [w for w in warned if "hold a second strike that the detector does not take" in w]
    assert len(msg) == 1
    weak = [w for w in warned if "struck a second, weak time" in w]
    c = res.cycles
    found = np.isfinite(c.secondary_strike_time_s.to_numpy())
    # noise-free every secondary strike is found; at 0.2 MPa the weakest (0.47 m/s, the first) is not
    assert found.all() if noise == 0 else found[1:].all()
    sec_t, sec_v = t[~main], v[~main]
    at = np.rint(c.secondary_strike_time_s.to_numpy()[found] * point_27.recording.fs).astype(int)
    assert np.abs(at - sec_t[:c.shape[0]][found]).max() <= 3
    assert c.secondary_impact_velocity_m_s.to_numpy()[found] == pytest.approx(sec_v[:c.shape[0]][found], rel=0.02)
    # a split cycle's impact velocity is its closing main strike's (eq. 27 closed on each part)
    v_close = v[main][1:c.shape[0] + 1]
    v_found = c.impact_velocity_m_s.to_numpy()
    assert v_found[found] == pytest.approx(v_close[found], rel=1e-3)
    if noise == 0:
        assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(v_close.mean(), rel=1e-3)
        assert msg[0].count("11 of 11 cycles hold a second strike") == 1 and not weak
    else:                                        # the first cycle's secondary strike: named, not split
        assert len(weak) == 1 and "in 1 of 11 cycles" in weak[0] and "0.0206 s" in weak[0]
    # the stroke is the main strikes' cycle's: the top of the return stroke, 57 mm in the simulator
    assert c.stroke_m.to_numpy() == pytest.approx(0.0572, abs=0.003)


def test_joint_kink_finds_a_velocity_jump_under_ringing():
    from pipeline.analysis.strikes import joint_kink

    # constructed: at sample 500 dP1/dt drops and dP2/dt rises (a strike), under 1 kHz ringing of both
    fs, n, k = 204800.0, 1000, 500
    t = np.arange(n)
    ramp = np.maximum(t - k, 0) / fs
    ring = 2e5 * np.sin(2 * np.pi * 1.1e3 * t / fs)
    rng = np.random.default_rng(3)
    p1 = 16e6 + ring - 5e9 * ramp + 2e4 * rng.standard_normal(n)
    p2 = 3e6 + 1.3 * ring + 4e9 * ramp + 2e4 * rng.standard_normal(n)
    knee, z, z1, z2, z_far = joint_kink(p1, p2, 100, 900, 35, 2e4, 2e4)
    assert abs(knee - (k - 1)) <= 1                            # the last sample before the jump
    assert z1 < 0 < z2 and z > 1.5 * z_far and z > 5.0
    # the same jump with P2 falling too (a valve event, not a strike) scores nothing there
    knee2, z2_, *_ = joint_kink(p1, 2 * 3e6 - p2, 100, 900, 35, 2e4, 2e4)
    assert abs(knee2 - k) > 35 or z2_ < 5.0


def test_interior_turns():
    from pipeline.analysis.velocity import interior_turns

    v = np.full(100, np.nan)
    v[10:50] = np.r_[np.linspace(5, -2, 20), np.linspace(-1, -0.5, 5), np.zeros(3), np.linspace(0.2, -8, 12)]
    v[60:90] = np.linspace(5, -8, 30)                          # an ordinary cycle: one turn at its top
    turn, top = interior_turns(v, np.array([10, 60]), np.array([49, 89]))
    assert turn.tolist() == [38, -1]
    assert top.tolist()[0] == 10 + int(np.flatnonzero(np.linspace(5, -2, 20) > 0)[-1])


@pytest.fixture(scope="module")
def point_118(audit):
    # seed 3: a double-striking drill (x_4 7.4 mm, delta 0.054 mm, spool at 0.72 of its stroke): strikes of
    # 9.08 and 4.04 m/s in turn, 11 ms apart, the weak one's P2 spike within half a period of the strong
    # one's. Before: the weak strikes were taken (23 samples late), 13.9 m/s, warned of by the stroke check
    # alone; with the rebound knee of step 7 the strong ones are, and eq. 27 closed over cycles holding the
    # weak strike read 10.67 m/s, without a warning.
    return simulate_point(audit, 3, 118)


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_strong_second_strike_found_and_split(audit, point_118, noise_pa):
    t, v, main = _truth(point_118)
    assert main[::2].all() and not main[1::2].any()
    res, messages = analyse_point(audit, point_118, 3, 118, noise_pa)
    assert np.abs(res.strikes - t[main][:res.strikes.size]).max() <= 2
    c = res.cycles
    at = np.rint(c.secondary_strike_time_s.to_numpy() * point_118.recording.fs)
    assert np.isfinite(at).all() and np.abs(at - t[~main][:c.shape[0]]).max() <= 3
    assert c.secondary_impact_velocity_m_s.to_numpy() == pytest.approx(v[~main][:c.shape[0]], rel=0.01)
    v_close = v[main][1:c.shape[0] + 1]
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(v_close.mean(), rel=1e-3)
    assert any("hold a second strike" in m for m in messages)


def test_sensitivity_of_split_cycles_is_that_of_their_reported_figures(point_118):
    # the uncertainty budget's parameter terms must be those of the figures the analysis reports, eq. 27
    # closed from the second strike to the main one, not of the whole cycle: the m_p term against the
    # analysis re-run with m_p ±1 % (the budget's own perturbation), every cycle evaluated (< 50)
    rec, params = point_118.recording, point_118.params
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = analyse(rec, params)
        means = [analyse(rec, params.replace(m_p=params.m_p * (1 + sign * 0.01)), sensitivity=False)
                 .summary["impact_velocity_m_s"]["mean"] for sign in (+1, -1)]
    unc = res.summary["uncertainty"]
    assert unc["n_cycles_evaluated"] == res.cycles.shape[0]
    assert np.isfinite(res.cycles.secondary_strike_time_s.to_numpy()).all()       # every cycle split
    item = {it["parameter"]: it for it in unc["impact_velocity_sensitivity"]}["m_p"]
    assert item["delta_impact_velocity_m_s"] == pytest.approx(0.5 * (means[0] - means[1]), rel=1e-3)
