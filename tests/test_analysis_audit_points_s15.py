"""What-if audit points of session 15 (scripts/whatif_audit.py: seeds 11 and 12 drawn, held out until then).

A double-striking drill whose weak strikes the reconstruction does not turn at: seed 11, point 124.

Spool at 0.66 of its stroke at the strikes (x_4 5.3 mm, delta 0.070 mm, d 16.8 mm, P_in 15.7 MPa): the
rebound (5.3 m/s) is braked by the rear chamber, still on supply, the piston turns ~10 mm from the bit and
strikes again at 3.6 m/s, 1,700 samples after the 10.1 m/s strike; the detector takes the strong strikes
(one per half period). Eq. 27 closed over a cycle holding the weak strike lifted the reconstruction by
~4 m/s: it slowed to 0.4 m/s there and sped up again, no turn, and the strikes found came out at 11.3 m/s
(+11.5 %) without a warning (the audit's only silent row of seeds 11 and 12).
"""

import numpy as np
import pytest

from audit_points import analyse_point, simulate_point

SEED, POINT = 11, 124


@pytest.fixture(scope="module")
def point_124(audit):
    return simulate_point(audit, SEED, POINT)


def _truth(sim):
    t = sim.recording.events["strikes"]
    v = -sim.recording["v_p"][t - 1]                          # impact velocity, m/s
    return t, v, v > 0.5 * v.max()


def test_regime(point_124):
    t, v, main = _truth(point_124)
    assert main[::2].all() and not main[1::2].any()           # strong and weak strikes in turn
    assert 3.0 < v[~main].min() and v[~main].max() < 3.7 < 9.9 < v[main].min()
    d = np.diff(t)[:2 * ((t.size - 1) // 2)]
    assert np.all(d[::2] < 0.3 * d[1::2])                      # the weak one soon after the strong one


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_weak_strikes_found_at_the_dip_and_the_cycles_split(audit, point_124, noise_pa):
    t, v, main = _truth(point_124)
    res, messages = analyse_point(audit, point_124, SEED, POINT, noise_pa)
    c = res.cycles
    assert np.abs(res.strikes - t[main][1:res.strikes.size + 1]).max() <= 2        # the strong ones found
    at = np.rint(c.secondary_strike_time_s.to_numpy() * point_124.recording.fs)
    split = np.isfinite(at)
    assert split.sum() >= c.shape[0] - 1                       # all but the first (P2 at its floor there)
    weak = t[~main][1:c.shape[0] + 1]
    assert np.abs(at[split] - weak[split]).max() <= 3
    assert c.secondary_impact_velocity_m_s.to_numpy()[split] == pytest.approx(
        v[~main][1:c.shape[0] + 1][split], rel=0.01)
    strong = v[main][2:c.shape[0] + 2]                         # each cycle's closing strike
    assert c.impact_velocity_m_s.to_numpy()[split] == pytest.approx(strong[split], rel=2e-3)
    assert any("hold a second strike" in m for m in messages)
    # the cycle left whole is named, with the figure a split at its dip would give
    if not split.all():
        low = [m for m in messages if "slows to" in m and "speeds up again" in m]
        assert len(low) == 1 and "are biased" in low[0]


def test_interior_lows():
    from pipeline.analysis.velocity import interior_lows

    v = np.full(130, np.nan)
    # a return motion that slows to 0.3 m/s and speeds up again before its top (no turn), then forward
    v[10:60] = np.r_[np.linspace(9, 0.3, 15), np.linspace(0.5, 5, 15), np.linspace(4.5, -8, 20)]
    v[60:90] = np.linspace(5, -8, 30)                          # an ordinary cycle: no dip
    # a dip to 3 m/s of a 9 m/s return is not "nearly to rest" (above 0.2 of it)
    v[90:130] = np.r_[np.linspace(9, 3, 10), np.linspace(3.5, 6, 10), np.linspace(5, -8, 20)]
    low, v_low = interior_lows(v, np.array([10, 60, 90]), np.array([59, 89, 129]))
    assert low.tolist() == [10 + 14, -1, -1]
    assert v_low[0] == pytest.approx(0.3) and np.isnan(v_low[1:]).all()
    # a cycle that turns short of the bit is interior_turns', not a dip
    w = v.copy()
    w[30:35] = -0.5
    assert interior_lows(w, np.array([10]), np.array([59]))[0].tolist() == [-1]


# Double strikers whose reconstruction turns high in the stroke (step 8's search from the top to the turn).
# Before: no cycle split, the strikes found 11-25 % high, warned "do not use these figures".
# Seed 1 point 27: a valve event's kink 1.7 ms after the weak strike is strike-sized in P1 but not in P2
# (0.38 of the predicted jump); seed 6 point 7: one 0.4 ms after it, sharper than the strike (the
# earliest candidate is taken); seed 6 point 23: the front chamber falls to its floor within 0.1 ms of the
# weak strike (P1 0.28 of its jump, judged on P2); seed 4 point 113 at 0.2 MPa: the weak strike's kink is
# the fourth sharpest of the span.
HIGH_TURN = [(1, 27, 0.0), (6, 7, 0.0), (6, 23, 0.0), (4, 113, 2e5), (6, 45, 2e5)]


@pytest.mark.parametrize("seed,point,noise_pa", HIGH_TURN)
def test_double_striker_split_at_its_weak_strikes(audit, seed, point, noise_pa):
    sim = simulate_point(audit, seed, point)
    t = sim.recording.events["strikes"]
    v = -sim.recording["v_p"][t - 1]
    res, messages = analyse_point(audit, sim, seed, point, noise_pa)
    c = res.cycles
    closing = np.array([np.argmin(np.abs(t - e)) for e in c.end_sample])
    assert np.abs(t[closing] - c.end_sample.to_numpy()).max() <= 2
    at = np.rint(c.secondary_strike_time_s.to_numpy() * sim.recording.fs)
    assert np.isfinite(at).all()                                     # every cycle split ...
    inside = closing - 1                                             # ... at the strike before its closing one
    assert np.abs(at - t[inside]).max() <= 6
    assert c.secondary_impact_velocity_m_s.to_numpy() == pytest.approx(v[inside], rel=0.01)
    assert c.impact_velocity_m_s.to_numpy() == pytest.approx(v[closing], rel=1e-3)
    assert any("hold a second strike" in m for m in messages)
    assert not any("Do not use these figures" in m for m in messages)


def test_kink_candidates_with_the_front_chamber_at_its_floor():
    # a strike's kink in P2 alone where P1 is flat at the cavitation floor: P1's slope jump is rounding
    # there, of either sign, so the joint score's sign test would take or drop the strike by chance
    # (the x_4 = 4 mm, δ = 0.08 mm drill of test_analysis_double_strike: found on one Python, not on another)
    from pipeline.analysis import _kink_candidates
    from pipeline.analysis.metrics import CAVITATION_PA

    n, k, L = 800, 400, 35
    i = np.arange(n, dtype=float)
    p2 = 18e6 - 2e4 * i + 6e4 * np.maximum(i - k, 0.0)          # falling, then rising: a knee at k
    for sign in (+1, -1):
        p1 = CAVITATION_PA + sign * 1e-9 * np.maximum(i - k, 0.0)   # flat at the floor, a rounding kink
        plain = _kink_candidates(p1, p2, 100, 700, L, 1e4, 1e4)
        floor = _kink_candidates(p1, p2, 100, 700, L, 1e4, 1e4, floor1=CAVITATION_PA + 5e4)
        assert floor and abs(floor[0] - k) <= 1
        assert bool(plain) == (sign < 0)                          # without the floor: the rounding's sign
