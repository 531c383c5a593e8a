"""What-if audit points of session 14 (scripts/whatif_audit.py: seeds 7-9 drawn, seed 1 re-run).

A piston turned back short of the bit without striking: seed 7, point 4.

Spool at 0.93 of its stroke at the strike (x_4 7.6 mm, delta 0.052 mm, P_out 2.77 MPa): the rebound is
braked by the rear chamber, still on supply, and the front chamber pushes the piston forward again, but it
turns back ~2.5 mm short of the bit, one strike per cycle (11.9 m/s). eq. 27 closed over the whole cycle
gets it right; the reconstruction's turn is warned of. With 0.2 MPa noise a sharp P1 kink near the turn
(P2's slope jump 0.004 of a strike's) was taken for a second strike at "0.93 m/s" rebounding at 3.9 m/s,
the cycle split there, the mean 1.05e-3 low and a second strike reported that the drill never struck.
"""

import numpy as np
import pytest

from audit_points import analyse_point, check_point, simulate_point
from pipeline.analysis.strikes import P2_ONSET

SEED, POINT = 7, 4


@pytest.fixture(scope="module")
def point_4(audit):
    return simulate_point(audit, SEED, POINT)


def test_regime(point_4):
    rec = point_4.recording
    t = rec.events["strikes"]
    x, v = rec["x_p"], rec["v_p"]
    near = []
    for a, b in zip(t[:-1], t[1:]):
        s = a + np.flatnonzero(np.diff(np.sign(v[a:b])) != 0)        # the true piston's turns
        near.append(np.min(np.abs(x[s] - x[b])))
    assert 1.5e-3 < min(near) and max(near) < 4e-3                 # a turn 1.5-4 mm short of the bit
    assert t.size == 15                                              # and no strike there


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_no_second_strike_taken_at_the_turn(audit, point_4, noise_pa):
    res, messages = check_point(audit, point_4, SEED, POINT, noise_pa, spool_range=(0.9, 0.95))
    assert not np.isfinite(res.cycles.secondary_strike_time_s.to_numpy()).any()
    assert not any("hold a second strike" in m for m in messages)
    turn = [m for m in messages if "turns back" in m]
    assert len(turn) == 1
    # both readings named: the whole-cycle figures stand if the chambers turned the piston back, as here
    assert "the chambers turned it back short of the bit" in turn[0] and "are right" in turn[0]


@pytest.fixture(scope="module")
def point_9_38(audit):
    # seed 9: spool at 0.62 of its stroke at the strike (x_4 14.3 mm, delta 0.074 mm, P_out 2.65 MPa): P2 at
    # ~9.7 MPa between its states, the rebound spike peaking 0.58 ms after its knee
    return simulate_point(audit, 9, 38)


@pytest.fixture(scope="module")
def point_8_82(audit):
    # seed 8: a late switch (0.85 of the stroke, x_4 8.7 mm, d 14.1 mm): peaks 0.28-0.72 ms after the knee
    return simulate_point(audit, 8, 82)


def _peak_delays(sim):
    p2, t, fs = sim.recording["P2"], sim.recording.events["strikes"], sim.recording.fs
    return np.array([np.argmax(p2[s:s + int(1.5e-3 * fs)]) for s in t[:-1]]) / fs


def test_late_peaking_rebound_regime(point_9_38, point_8_82):
    assert _peak_delays(point_9_38).min() > 5.5e-4                # every peak beyond the old 0.5 ms
    assert _peak_delays(point_8_82).max() > 7e-4


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_late_peaking_rebound_timed_at_its_knee(audit, point_9_38, noise_pa):
    res, _ = check_point(audit, point_9_38, 9, 38, noise_pa, spool_range=(0.55, 0.7))
    assert (res.detection.criterion == P2_ONSET).all()             # the rebound knee, not P1's kink


def test_late_switch_rebound_peaking_late_timed(audit, point_8_82):
    check_point(audit, point_8_82, 8, 82, 0.0, spool_range=(0.8, 0.9))


@pytest.fixture(scope="module")
def point_1_18(audit):
    # seed 1: a double-striking drill, the rear chamber on supply at both strikes (x_4 and delta as drawn:
    # strong 11.6-11.8 m/s and weak 4.7-5.9 m/s strikes in turn, 8.8 ms apart, within half a period)
    return simulate_point(audit, 1, 18)


def test_double_striker_on_supply_has_its_weak_strikes_split(audit, point_1_18):
    t = point_1_18.recording.events["strikes"]
    v = -point_1_18.recording["v_p"][t - 1]
    strong = v > 0.7 * v.max()
    assert strong[::2].all() and not strong[1::2].any()
    res, messages = analyse_point(audit, point_1_18, 1, 18, 0.0)
    assert np.abs(res.strikes - t[strong]).max() <= 2             # the strong strikes, timed
    c = res.cycles
    split = np.isfinite(c.secondary_strike_time_s.to_numpy())
    assert split.sum() >= 0.8 * c.shape[0]                          # was 2 of 13
    at = np.rint(c.secondary_strike_time_s.to_numpy()[split] * point_1_18.recording.fs)
    weak = t[~strong]
    assert np.abs(at[:, None] - weak[None, :]).min(axis=1).max() <= 3
    # each split cycle's figure is its closing (strong) strike's
    closing = v[strong][1:c.shape[0] + 1]
    assert c.impact_velocity_m_s.to_numpy()[split] == pytest.approx(closing[split], rel=2e-3)
    assert any("hold a second strike" in m for m in messages)


@pytest.fixture(scope="module")
def point_9_58(audit):
    # seed 9: a late switch (spool at 0.84, x_4 7.8 mm, d 14.7 mm) whose rear chamber rings hard on supply
    return simulate_point(audit, 9, 58)


def test_ringing_supply_regime(point_9_58):
    rec = point_9_58.recording
    p2, t, fs = rec["P2"], rec.events["strikes"], rec.fs
    before = [p2[s - int(1e-3 * fs):s] for s in t[1:]]
    assert min(np.ptp(b) for b in before) > 8e6                    # ringing by > 8 MPa before every strike
    assert min(np.min(b) for b in before) > 5e6                     # on supply, never vented


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_rebound_out_of_a_ringing_supply_timed(audit, point_9_58, noise_pa):
    # with 0.2 MPa noise 4 of 17 strikes were timed at the ringing trough before the knee, 119-205
    # samples early: the rebound's slope only 2.7-3.0 times the ringing's, its slope jump 5-8 times
    res, _ = check_point(audit, point_9_58, 9, 58, noise_pa, spool_range=(0.8, 0.9))
    assert (res.detection.criterion == P2_ONSET).all()


def test_start_up_rebound_out_of_a_ringing_supply_timed(audit):
    # seed 4 point 22 (spool at 0.82), 0.2 MPa: the first strike's knee rises out of the start-up's
    # stronger supply ringing at 2.2 times its steepest slope, and was timed 149 samples early (+0.15 %)
    sim = simulate_point(audit, 4, 22)
    res, _ = check_point(audit, sim, 4, 22, 2e5, spool_range=(0.78, 0.86))
    assert (res.detection.criterion == P2_ONSET).all()
