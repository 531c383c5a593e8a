"""What-if audit points at 51.2 kHz (scripts/whatif_audit.py --decimate 4; all synthetic, 0.5 s runs
resampled with resample_poly), seed 1, found in session 17. At 204.8 kHz each is timed within a sample;
at 51.2 kHz every strike was off by the same few samples, with no warning but the rate's own note:

- points 65 and 104, a calibrated drill (the spool switched before the strike): P1's ringing crest taken
  for the kink, 14 samples late, −3.4 % / −2.8 % (strikes.py, the second pass's weaker of two hinge
  half-widths where both came out as 3 slope windows);
- point 10 (spool at 0.38): P2 at its floor for ~7 samples before the strike, shorter than the 8-sample
  minimum of a short floor stretch, so the strike was timed at P2's fall onto the floor, 5 samples
  early, +1.6 % (FLOOR_MIN_S's sample minimum held to 78 µs below 102.4 kHz);
- point 89 (spool at 0.93, the rebound on a ringing supply): P2's noise read 0.79 MPa from first
  differences on the clean channel, the rebound knee's slope jump missed its 6-σ test, and the strike
  was taken at the floor 63 samples late, +10.6 % (noise_std's slope term held at its 102.4 kHz level);
- point 1 with 0.2 MPa of noise (spool at 0.87, the rebound on supply): P1's drop at the knee, 0.85-1.1
  MPa, failed the 6-σ test of a 3-sample median, and every strike fell back to the P2 onset fit, 8
  samples late, +1.5 % (the drop judged on 6-sample medians below ~92 kHz).
"""

import numpy as np
import pytest

from audit_points import analyse_point, simulate_point, spool_at_strikes
from pipeline.analysis import strikes
from pipeline.analysis.strikes import P1_KINK, noise_std

SEED, Q = 1, 4


def _truth(sim):
    return np.ceil(sim.recording.events["strikes"] / Q - 1e-9).astype(np.int64)


def _timed(res, sim, samples=1, rel=1e-3):
    truth = _truth(sim)
    assert res.strikes.size == truth.size
    off = res.strikes - truth
    assert np.max(np.abs(off)) <= samples, off
    v_sim = sim.summary["impact_velocity_m_s"]["mean"]
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(v_sim, rel=rel)


def _only_rate_note(messages):
    assert len(messages) == 1 and "51.2 kHz, below the 102.4 kHz" in messages[0], messages


@pytest.mark.parametrize("point, spool", [(65, (-0.01, 0.2)), (104, (-0.01, 0.01))])
def test_ringing_crest_not_taken_for_the_kink(audit, point, spool):
    sim = simulate_point(audit, SEED, point)
    assert spool[0] < spool_at_strikes(sim) < spool[1]
    res, messages = analyse_point(audit, sim, SEED, point, 0.0, decimate=Q)
    assert set(res.detection.criterion) == {P1_KINK}
    _timed(res, sim)
    _only_rate_note(messages)
    assert res.detection.thresholds["p1_hinge_weaker_of_two"] is True
    assert res.detection.thresholds["p1_hinge_short_half_window_s"] == pytest.approx(6 / 51200.0)


def test_short_floor_before_the_strike_at_51k2(audit):
    sim = simulate_point(audit, SEED, 10)
    assert 0.3 < spool_at_strikes(sim) < 0.45
    for noise in (0.0, 2e5):
        res, messages = analyse_point(audit, sim, SEED, 10, noise, decimate=Q)
        assert set(res.detection.criterion) == {P1_KINK}               # not the P2 fall onto the floor
        _timed(res, sim)
        _only_rate_note(messages)


def test_rebound_on_a_ringing_supply_at_51k2(audit):
    sim = simulate_point(audit, SEED, 89)
    assert spool_at_strikes(sim) > 0.9
    res, messages = analyse_point(audit, sim, SEED, 89, 0.0, decimate=Q)
    # the clean channel's noise as it reads at 102.4 kHz (the lowest rate audited), not twice it
    at_102k4 = noise_std(sim.recording["P2"][::2])
    assert res.detection.noise_pa == pytest.approx(at_102k4, rel=0.05)
    _timed(res, sim)
    _only_rate_note(messages)


def test_noise_std_below_the_reference_rate():
    """At and above 102.4 kHz the first-difference estimate as it was; below it, white noise reads its σ
    (second differences), and a clean ramp's slope term is scaled back to the reference rate."""
    rng = np.random.default_rng(3)
    white = rng.normal(0.0, 2e5, 200_000)
    for fs in (51200.0, 102400.0, 204800.0):
        assert noise_std(white, fs=fs) == pytest.approx(2e5, rel=0.02)
    t = np.arange(100_000) / 51200.0
    clean = 1e6 * np.sin(2 * np.pi * 40.0 * t) + 3e9 * t          # slopes up to 3.3 GPa/s, no noise
    first = noise_std(clean)
    assert noise_std(clean, fs=102400.0) == first == noise_std(clean, fs=204800.0)
    assert noise_std(clean, fs=51200.0) == pytest.approx(first / 2, rel=1e-12)
    assert noise_std(clean, fs=25600.0) == pytest.approx(first / 4, rel=1e-12)
    assert strikes.NOISE_REFERENCE_FS == 102400.0


def test_rebound_on_supply_with_noise_at_51k2(audit):
    sim = simulate_point(audit, SEED, 1)
    assert spool_at_strikes(sim) > 0.8
    res, messages = analyse_point(audit, sim, SEED, 1, 2e5, decimate=Q)
    assert set(res.detection.criterion) == {strikes.P2_ONSET}      # the rebound knee, not step 5's fit
    assert np.max(res.detection.timing_std_samples) < 1.0
    _timed(res, sim)
    _only_rate_note(messages)


def test_low_return_keeps_the_floor_interval_searched_for_the_kink(audit):
    """Seed 1 point 16 (P_out 0.65 MPa) with 0.2 MPa of noise, found in session 19: capping the floor
    tolerance at half the way to P_out (a vented rear chamber is not the floor) cut the floor interval
    searched for P1's kink too, and one strike was timed 35 samples late (−0.7 %, silent). Only a
    recording whose floor windows mostly read nearer P_out is now judged vented."""
    sim = simulate_point(audit, SEED, 16)
    assert sim.params.P_out == pytest.approx(0.652e6, rel=1e-3)
    res, messages = analyse_point(audit, sim, SEED, 16, 2e5, decimate=Q)
    th = res.detection.thresholds
    assert th["p2_floor_vented_windows"] == 0 and th["p2_floor_windows"] == res.strikes.size
    assert set(res.detection.criterion) == {P1_KINK}
    _timed(res, sim)
    _only_rate_note(messages)
