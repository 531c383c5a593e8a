"""analyse at what-if points where scripts/whatif_audit.py (seed 1, n 128) found silent errors.

Each point is reproduced with the audit's own draw (:func:`whatif_audit.sample`) and noise
(:func:`whatif_audit._noisy`, seeded by ``(1, point)``), simulated for 0.5 s; the found strikes are
compared with the simulator's truth (``events["strikes"]``) and the mean impact velocity with its
summary's.
"""

import numpy as np
import pytest

from audit_points import check_point, simulate_point

SEED = 1


def _assert_timed(audit, sim, point, noise_pa, spool_range):
    """The regime (the spool's median position at the strikes, as a fraction of its stroke, within
    ``spool_range``), then every strike found within 2 samples, none spurious, and the mean impact
    velocity within 1e-3 of the simulator's. Returns the analysis."""
    return check_point(audit, sim, SEED, point, noise_pa, spool_range)[0]


@pytest.fixture(scope="module")
def point_89(audit):
    # spool at 0.93 of its stroke at the strike (x_4 9.0 mm): the rear chamber still on supply, ringing
    # by ±14 MPa around ~16 MPa, its lowest level before the strike (10.1-10.8 MPa) under the
    # two-state split (17.4 MPa). The old detector took the refill spike from the floor 6 ms later:
    # every strike ~240 samples late plus a spurious strike per two cycles, impact velocity -13 %
    # (-34 % with 0.2 MPa noise), without a warning.
    return simulate_point(audit, SEED, 89)


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_late_switch_with_a_ringing_supply_is_timed_at_the_rebound_knee(audit, point_89, noise_pa):
    _assert_timed(audit, point_89, 89, noise_pa, (0.9, np.inf))          # a late switch; no spurious strike


@pytest.fixture(scope="module", params=[61, 98, 102])
def spool_mid_travel(request, audit):
    # spool at 0.53-0.55 of its stroke at the strike: P2 falls from the supply into a V at the strike
    # (its rebound spike peaks at 15-25 MPa 0.1-0.2 ms later) and P1 rises into a cusp there. The old
    # detector took the rear chamber's refill hump from the floor 1.4 ms later and timed it at a crest
    # of P1's ringing 0.8 ms after the strike: every strike 163-213 samples late, impact velocity
    # -6.8 to -9.3 %, noise-free without a warning
    return request.param, simulate_point(audit, SEED, request.param)


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_spool_mid_travel_strikes_are_timed_at_the_p2_v_knee(audit, spool_mid_travel, noise_pa):
    point, sim = spool_mid_travel
    res = _assert_timed(audit, sim, point, noise_pa, (0.4, 0.7))
    assert set(res.cycles.strike_criterion) == {"p2_onset"}


@pytest.fixture(scope="module", params=[3, 81])
def spool_early_travel(request, audit):
    # spool at 0.29-0.34 of its stroke at the strike: P2 falls from a hump to the floor 0.12-0.19 ms before
    # the strike, less than the 0.26 ms judged as "at the floor", and P1 empties 0.12-0.14 ms after it as
    # the piston rebounds. The short floor stretch was left to the P2 onset because P1 reached its floor
    # anywhere in the span searched (the guard for P_in 7.5 MPa, where it does so 0.07-0.16 ms into the
    # stretch, 0.7 ms after the strike); the P2 onset, its knee inside the floor, sat on P1's crest: point
    # 81 every strike 13-18 samples early, +0.89 / +1.01 %; point 3 with 0.2 MPa noise 5 of 15 strikes
    # 22-28 early, +0.74 %, without a warning
    return request.param, simulate_point(audit, SEED, request.param)


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_a_strike_on_a_short_floor_stretch_is_timed_at_p1s_kink(audit, spool_early_travel, noise_pa):
    point, sim = spool_early_travel
    _assert_timed(audit, sim, point, noise_pa, (0.25, 0.4))
