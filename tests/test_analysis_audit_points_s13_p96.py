"""analyse at the held-out what-if point (scripts/whatif_audit.py, seed 4, n 128) where every strike was
found late without a warning (session 13): the crest of P1's fast ringing taken for its expansion kink.

Reproduced with the audit's own draw (:func:`whatif_audit.sample`) and noise (:func:`whatif_audit._noisy`,
seeded by ``(seed, point)``), simulated for 0.5 s; every found strike must lie within 2 samples of the
simulator's (``events["strikes"]``), none spurious, and the mean impact velocity within 1e-3 of the
simulator's summary.
"""

import numpy as np
import pytest

from audit_points import check_point, simulate_point, spool_at_strikes
from pipeline.analysis.strikes import hinge_jumps


@pytest.fixture(scope="module")
def seed4_point96(audit):
    # seed 4 point 96 (P_in 22.4 MPa, spool at 0.00 of its stroke: the calibrated regime): P1 rings by
    # ±10 MPa at ~2.7 kHz after the strike, its crest 55 samples on, where the void collapses and P2
    # rises. Over the ±170 µs of the curvature-free hinge statistic the crest scored -2.17e11 Pa/s
    # against the kink's -2.16e11 and the pass of kink against curvature took it: every strike 54-55
    # samples late, impact velocity -3.6 %, noise-free without a warning (57 late, -2.8 %, with 0.2 MPa)
    return simulate_point(audit, 4, 96)


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_a_crest_of_fast_ringing_is_not_taken_for_p1s_kink(audit, seed4_point96, noise_pa):
    sim = seed4_point96
    assert spool_at_strikes(sim) < 0.1                      # switched before the strike
    res, messages = check_point(audit, sim, 4, 96, noise_pa)
    assert set(res.cycles.strike_criterion) == {"p1_expansion_kink"}
    # the kink stands out once the crest is judged over the short half-width as well: no ambiguity
    assert res.detection.thresholds["p1_kink_ambiguous"] == 0
    assert not [m for m in messages if "barely stands out" in m]


def test_a_kinks_hinge_jump_does_not_depend_on_the_half_width_a_crests_does():
    # the physics of the rule: a slope jump of -1 per sample scores -1 at any half-width; a cosine crest
    # of period 76 samples (P1's ringing above, 2.7 kHz at 204.8 kHz) scores far more over ±35 samples
    # (nearly its half period) than over ±18
    t = np.arange(-200, 201, dtype=float)
    kink = -np.maximum(t, 0.0) + 0.001 * t * t
    crest = 1e1 * np.cos(2 * np.pi * t / 76.0)
    for L in (18, 35):
        assert hinge_jumps(kink[200 - L:200 + L + 1], L)[0] == pytest.approx(-1.0, abs=1e-9)
    c35 = hinge_jumps(crest[200 - 35:200 + 36], 35)[0]
    c18 = hinge_jumps(crest[200 - 18:200 + 19], 18)[0]
    assert c35 < 4.0 * c18 < 0.0

