"""analyse at what-if points where scripts/whatif_audit.py (seeds 1-3, n 128) found strikes mistimed
without a warning (session 13).

Each point is reproduced with the audit's own draw (:func:`whatif_audit.sample`) and noise
(:func:`whatif_audit._noisy`, seeded by ``(seed, point)``), simulated for 0.5 s; every found strike
must lie within 2 samples of the simulator's (``events["strikes"]``), none spurious, and the mean
impact velocity within 1e-3 of the simulator's summary.
"""

import pytest

from audit_points import check_point, simulate_point as _simulate


def _assert_timed(audit, sim, seed, point, noise_pa, spool_range):
    """The regime (the spool's median position at the strikes, as a fraction of its stroke), then
    every strike within 2 samples, none spurious, the mean impact velocity within 1e-3. Returns the
    analysis."""
    return check_point(audit, sim, seed, point, noise_pa, spool_range)[0]


def test_a_hinge_inside_p1s_own_floor_is_not_taken_for_the_kink(audit):
    # seed 2 point 3 (P_in 14 MPa, spool at 0.32 of its stroke): P1 falls from its crest through the
    # strike and reaches the cavitation floor 14 samples after it. The curvature-free hinge statistic,
    # bending round P1's clamp at the floor, scored -190 GPa/s 32 samples on, inside the floor, against
    # -187 at the kink; the pass of kink against curvature took it: 14 of 15 strikes 26-27 samples
    # late, impact velocity -0.98 %, noise-free and without a warning
    sim = _simulate(audit, 2, 3)
    res = _assert_timed(audit, sim, 2, 3, 0.0, (0.25, 0.4))
    assert set(res.cycles.strike_criterion) == {"p1_expansion_kink"}


@pytest.fixture(scope="module")
def seed3_point57(audit):
    # seed 3 point 57: a late switch (spool at 0.76, x_4 17.5 mm), every rebound on supply timed at
    # its P2 knee, but the last strike lies 3.5 ms before the recording's end, inside the 5.3 ms over
    # which P2's median "low after the spike" is judged: the truncated median (the spike's tail and the
    # braking peak) failed, the rebound was not tried and the braking peak 1.7 ms later was taken:
    # 96 samples late, impact velocity +0.38 %, at both noise levels without a warning
    return _simulate(audit, 3, 57)


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_a_rebound_on_supply_near_the_recordings_end_is_tried(audit, seed3_point57, noise_pa):
    res = _assert_timed(audit, seed3_point57, 3, 57, noise_pa, (0.6, 0.9))
    assert res.detection.thresholds["rebound_on_supply_spikes"] == seed3_point57.recording.events["strikes"].size


def test_a_late_pick_on_a_short_floor_is_rechecked_against_the_short_floor_delay(audit):
    # seed 1 point 63 with 0.2 MPa noise (spool at 0.49): every strike on a short floor stretch of P2,
    # so the third pass (late picks against the recording's kink-to-onset delay), which leaves those
    # out, did not run; a ringing hinge of P1 23 samples after the kink, sharper in the noise, timed one
    # strike of 13 24 samples late (impact velocity -0.16 %, no warning). The short-floor strikes are
    # now rechecked among themselves (12 kinks 0.3-5.8 samples before their P2 onset).
    sim = _simulate(audit, 1, 63)
    res = _assert_timed(audit, sim, 1, 63, 2e5, (0.4, 0.6))
    assert "p1_kink_short_floor_delay_s" in res.detection.thresholds
