"""analyse at what-if points where scripts/whatif_audit.py (seed 1, n 128) found silent errors.

Each point is reproduced with the audit's own draw (:func:`whatif_audit.sample`) and noise
(:func:`whatif_audit._noisy`, seeded by ``(1, point)``), simulated for 0.5 s; the found strikes are
compared with the simulator's truth (``events["strikes"]``) and the mean impact velocity with its
summary's.
"""

import warnings

import numpy as np
import pytest

from pipeline.analysis import analyse
from pipeline.sim.simulate import simulate

@pytest.fixture(scope="module")
def draws(audit):
    return audit.sample(128, seed=1)


def _simulate(draws, point):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = simulate(duration=0.5, overrides=draws[point])
    assert sim.success, sim.message
    return sim


def _analyse(audit, sim, point, noise_pa):
    rec = sim.recording if noise_pa == 0 else audit._noisy(sim.recording, noise_pa,
                                                           np.random.SeedSequence([1, point]))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = analyse(rec, sim.params, sensitivity=False)
    return res, caught


def _offsets(found, truth):
    """Distance of every found strike to its nearest true one, and of every true one to its nearest found one."""
    d = np.abs(np.asarray(found)[:, None] - np.asarray(truth)[None, :])
    return d.min(axis=1), d.min(axis=0)


def _assert_timed(audit, sim, point, noise_pa, spool_range):
    """The regime (the spool's median position at the strikes, as a fraction of its stroke, within
    ``spool_range``), then every strike found within 2 samples, none spurious, and the mean impact
    velocity within 1e-3 of the simulator's. Returns the analysis."""
    truth = sim.recording.events["strikes"]
    lo, hi = spool_range
    assert lo < np.median(sim.recording["x_v"][truth]) / sim.params.s_v < hi
    res, _ = _analyse(audit, sim, point, noise_pa)
    to_truth, to_found = _offsets(res.strikes, truth)
    assert res.strikes.size == truth.size                   # no spurious strike
    assert to_truth.max() <= 2 and to_found.max() <= 2
    v_sim = sim.summary["impact_velocity_m_s"]["mean"]
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(v_sim, rel=1e-3)
    return res


@pytest.fixture(scope="module")
def point_89(draws):
    # spool at 0.93 of its stroke at the strike (x_4 9.0 mm): the rear chamber still on supply, ringing
    # by ±14 MPa around ~16 MPa, its lowest level before the strike (10.1-10.8 MPa) under the
    # two-state split (17.4 MPa). The old detector took the refill spike from the floor 6 ms later:
    # every strike ~240 samples late plus a spurious strike per two cycles, impact velocity -13 %
    # (-34 % with 0.2 MPa noise), without a warning.
    return _simulate(draws, 89)


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_late_switch_with_a_ringing_supply_is_timed_at_the_rebound_knee(audit, point_89, noise_pa):
    _assert_timed(audit, point_89, 89, noise_pa, (0.9, np.inf))          # a late switch; no spurious strike


@pytest.fixture(scope="module", params=[61, 98, 102])
def spool_mid_travel(request, draws):
    # spool at 0.53-0.55 of its stroke at the strike: P2 falls from the supply into a V at the strike
    # (its rebound spike peaks at 15-25 MPa 0.1-0.2 ms later) and P1 rises into a cusp there. The old
    # detector took the rear chamber's refill hump from the floor 1.4 ms later and timed it at a crest
    # of P1's ringing 0.8 ms after the strike: every strike 163-213 samples late, impact velocity
    # -6.8 to -9.3 %, noise-free without a warning
    return request.param, _simulate(draws, request.param)


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_spool_mid_travel_strikes_are_timed_at_the_p2_v_knee(audit, spool_mid_travel, noise_pa):
    point, sim = spool_mid_travel
    res = _assert_timed(audit, sim, point, noise_pa, (0.4, 0.7))
    assert set(res.cycles.strike_criterion) == {"p2_onset"}


@pytest.fixture(scope="module", params=[3, 81])
def spool_early_travel(request, draws):
    # spool at 0.29-0.34 of its stroke at the strike: P2 falls from a hump to the floor 0.12-0.19 ms before
    # the strike, less than the 0.26 ms judged as "at the floor", and P1 empties 0.12-0.14 ms after it as
    # the piston rebounds. The short floor stretch was left to the P2 onset because P1 reached its floor
    # anywhere in the span searched (the guard for P_in 7.5 MPa, where it does so 0.07-0.16 ms into the
    # stretch, 0.7 ms after the strike); the P2 onset, its knee inside the floor, sat on P1's crest: point
    # 81 every strike 13-18 samples early, +0.89 / +1.01 %; point 3 with 0.2 MPa noise 5 of 15 strikes
    # 22-28 early, +0.74 %, without a warning
    return request.param, _simulate(draws, request.param)


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_a_strike_on_a_short_floor_stretch_is_timed_at_p1s_kink(audit, spool_early_travel, noise_pa):
    point, sim = spool_early_travel
    _assert_timed(audit, sim, point, noise_pa, (0.25, 0.4))
