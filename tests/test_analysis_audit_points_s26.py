"""What-if audit points of session 26 (scripts/whatif_audit.py; synthetic, simulated 0.5 s).

Both are strikes on a short stretch of the rear chamber's cavitation floor: P2 falls onto the floor a few
samples before the strike and rises again, with the void's collapse, a few samples after it. P2's onset
fit then lands on the fall onto the floor, before the strike, and the front chamber's expansion kink has to
time the strike (strikes.py, the short floor stretches of ``front_chamber_timing``).

- Held-out seed 37, point 37, with 0.2 MPa of noise: P2 at the floor for 17 samples around each strike.
  The stretch's level, the median of the run that the smoothed P2 keeps within the floor tolerance, took in
  two or three samples of P2's fall, since smoothing carries the run up to its half-width onto the slopes.
  On the first strike that median read +0.15 MPa (the floor is −0.09), so the stretch was not taken as the
  floor, and the P2 onset timed the strike 5 samples early (its σ said 0.7 samples), silently. The level is
  now read without the smoothing's half-width at each end, and judged on one side only, as step 6 judges the
  floor: the comparison of that first version with the old code over the whole audit found seed 22 point 7
  at 0.2 MPa, whose 9-sample core read −0.37 MPa, 3.4 standard errors below the floor, and lost it (one
  strike 4 samples early). Only a V's bottom, which reads above the floor, is to be kept out.
- Held-out seed 18, point 39, at 51.2 kHz noise-free: the P2 onset fit put its knee one sample before the
  floor stretch began, and a stretch had to hold the onset. 7 of the 17 strikes were timed 8 samples
  (0.16 ms) early, the mean impact velocity +1.07 %, beyond what the low-rate note says (0.1-0.4 %). A
  stretch that starts within the smoothing's half-width after the onset now counts.
"""

import numpy as np
import pytest

from audit_points import analyse_point, assert_timed, offsets, simulate_point
from pipeline.analysis.strikes import P1_KINK


@pytest.fixture(scope="module")
def seed37_point37(audit):
    return simulate_point(audit, 37, 37)


@pytest.fixture(scope="module")
def seed18_point39(audit):
    return simulate_point(audit, 18, 39)


def test_the_first_strike_on_a_short_floor_is_timed_by_p1_with_noise(audit, seed37_point37):
    sim = seed37_point37
    rec = sim.recording
    first = int(rec.events["strikes"][0])
    # the regime: P2 at the floor for about 17 samples around the strike, rising again ~9 samples after it
    p2 = rec["P2"][first - 12:first + 12]
    at_floor = np.flatnonzero(np.abs(p2 + 0.09e6) < 1e3)
    assert 14 <= at_floor.size <= 20 and at_floor[0] < 12 < at_floor[-1]
    res, messages = analyse_point(audit, sim, 37, 37, 2e5)
    assert_timed(res, sim, samples=2, rel=1e-3)      # before: the first strike 5 samples early, no warning
    assert res.detection.criterion[0] == P1_KINK
    assert res.detection.thresholds["p2_floor_short_stretches"] == rec.events["strikes"].size
    assert not messages


def test_short_floors_starting_after_the_p2_onset_at_51k2(audit, seed18_point39):
    sim = seed18_point39
    res, messages = analyse_point(audit, sim, 18, 39, 0.0, decimate=4)
    truth = np.ceil(sim.recording.events["strikes"] / 4).astype(np.int64)
    to_truth, to_found = offsets(res.strikes, truth)
    assert res.strikes.size == truth.size
    assert max(to_truth.max(), to_found.max()) <= 1  # before: 7 of 17 strikes 8 samples early
    assert (res.detection.criterion == P1_KINK).all()
    v_sim = sim.summary["impact_velocity_m_s"]["mean"]
    # within the low-rate term (+1.6e-3 here); before +1.07e-2
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(v_sim, rel=2.5e-3)
    assert all("below the 102.4 kHz" in m for m in messages)     # the rate's own note, nothing else


def test_the_same_drill_at_full_rate_is_unchanged(audit, seed18_point39):
    """At 204.8 kHz the onset lies inside the stretch and the rule did not need the half-width."""
    res, _ = analyse_point(audit, seed18_point39, 18, 39, 0.0)
    assert_timed(res, seed18_point39, samples=2, rel=1e-3)


def test_a_short_floor_read_below_the_floor_by_noise_still_counts(audit):
    """Seed 22 point 7 at 0.2 MPa: every strike within a sample (the first version: one 4 samples early)."""
    sim = simulate_point(audit, 22, 7)
    res, messages = analyse_point(audit, sim, 22, 7, 2e5)
    assert_timed(res, sim, samples=1, rel=1e-3)
    assert res.detection.thresholds["p2_floor_short_stretches"] == sim.recording.events["strikes"].size


def test_a_short_floor_is_read_past_an_onset_on_p2s_fall_at_51k2(audit):
    """Held-out seed 20 point 124 at 51.2 kHz, 0.2 MPa: one strike's stretch was cut at the onset, 7 samples,
    one on P2's fall, and read +0.23 MPa; the strike was timed 4 samples early, its cycle ~1 % high. The run
    is now followed past the onset, as the floor goes on through the strike."""
    sim = simulate_point(audit, 20, 124)
    res, messages = analyse_point(audit, sim, 20, 124, 2e5, decimate=4)
    truth = np.ceil(sim.recording.events["strikes"] / 4).astype(np.int64)
    to_truth, to_found = offsets(res.strikes, truth)
    assert res.strikes.size == truth.size
    assert max(to_truth.max(), to_found.max()) <= 1
    assert (res.detection.criterion == P1_KINK).all()
    v = res.cycles["impact_velocity_m_s"].to_numpy()
    assert np.ptp(v) / np.median(v) < 5e-3          # before: one cycle 12.40 m/s against 12.26-12.31
