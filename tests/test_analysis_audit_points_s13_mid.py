"""analyse at what-if points where scripts/whatif_audit.py (seed 5, n 128) found strikes mistimed
without a warning with the spool mid-travel at the strike on soft rock (session 13).

Each point is reproduced with the audit's own draw (:func:`whatif_audit.sample`) and noise
(:func:`whatif_audit._noisy`, seeded by ``(seed, point)``), simulated for 0.5 s; every found strike
must lie within 2 samples of the simulator's (``events["strikes"]``), none spurious, and the mean
impact velocity within 1e-3 of the simulator's summary.
"""

import pytest

from audit_points import check_point, simulate_point


@pytest.fixture(scope="module", params=[91, 108])
def low_v_knee(request, audit):
    # seed 5, spool at 0.44-0.47 of its stroke at the strike, K_rock 2.1-2.2e8 N/m (soft rock): P2,
    # vented for longer than at 0.53-0.55, falls at 64-86 MPa/ms into a V at 3.7-4.4 MPa, below the rebound
    # base level (5.7-7.2 MPa, half way to the two-state split), and the slow rebound (6.0-6.1 m/s) lifts
    # it by only 4.3-4.5 MPa before the venting pulls it down again. The V-knee spike was never tried as
    # a rebound and lost to the rear chamber's refill humps or ringing after it: every strike 128-162
    # samples late, impact velocity -6.1 / -8.2 %, without a warning (point 91 at both noise levels,
    # 108 noise-free; with 0.2 MPa noise 108 was warned of weak P1 kinks and two off-level cycles, not of
    # every strike being late)
    point = request.param
    return point, simulate_point(audit, 5, point)


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_a_v_knee_below_the_rebound_base_level_is_the_strike(audit, low_v_knee, noise_pa):
    point, sim = low_v_knee
    res, _ = check_point(audit, sim, 5, point, noise_pa, (0.4, 0.5))      # spool mid-travel
    assert set(res.cycles.strike_criterion) == {"p2_onset"}              # timed at the P2 V knee
