"""What-if audit points of session 16 (scripts/whatif_audit.py; all synthetic, simulated 0.5 s).

Held out until session 16: seed 13 (drawn in session 15), seeds 16 and 17 (drawn in session 16).

- Seed 13, point 49: a rear chamber on a supply that rings down to its low state (step 7's rise out of
  the supply from a low base). Spool at 0.94 of its stroke at the strikes (delta 0.143 mm, d 14.1 mm):
  the rear chamber rings between 2 and 30 MPa; the rebound turns P2, from anywhere between 4 and 24 MPa,
  into a rise to ~55 MPa, and the spool vents the rear chamber 1.3 ms later. Where a ringing trough lay
  within 0.06·T0 before the spike (9 of the 20 strikes), the spike was classed as rising from the venting
  fall (V knee only) or from P2's low state (no knee test), and a spike of 85 MPa from the floor 7 ms
  later won; step 6 then took the floor's entry for P1's kink. Those strikes came out 230-300 samples
  late and the mean impact velocity +9.4 % with 0.2 MPa noise, without a warning.
- Seed 13, point 127: a double striker whose rear chamber sits at its floor at the weak strikes (step
  8's joint-kink test on P1 alone there).
- Seed 16 point 61, seed 3 point 120, seed 4 point 111, seed 17 point 67: V knees whose bottom is P2's
  low state (step 7's V knee from a low base), the audit's near-threshold rows.

(strikes.REBOUND_RINGING_BASE_NOTE; README, Analysis steps 7 and 8.)
"""

import numpy as np
import pytest

from audit_points import analyse_point, offsets, simulate_point, spool_at_strikes
from pipeline.analysis import strikes

SEED, POINT = 13, 49


@pytest.fixture(scope="module")
def point_49(audit):
    return simulate_point(audit, SEED, POINT)


def test_regime(point_49):
    rec = point_49.recording
    t = rec.events["strikes"]
    assert spool_at_strikes(point_49) > 0.9                  # the spool has not left its stop
    w = 12
    at_knee = np.array([np.median(rec["P2"][k - w:k]) for k in t])
    trough = np.array([rec["P2"][k - 287:k].min() for k in t])
    assert at_knee.min() > 4e6 and at_knee.max() > 20e6      # on supply at the strike, at any level
    assert (trough < 4e6).sum() >= 10                         # with troughs near the low state before


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_every_strike_timed_at_the_rebound_knee(audit, point_49, noise_pa):
    res, messages = analyse_point(audit, point_49, SEED, POINT, noise_pa)
    rec = point_49.recording
    truth = rec.events["strikes"]
    truth = truth[truth < rec.n_samples - 5e-4 * rec.fs]      # the last one is 2 samples before the end
    to_truth, to_found = offsets(res.strikes, truth)
    assert res.strikes.size == truth.size and to_truth.max() <= 2 and to_found.max() <= 2
    v_sim = point_49.summary["impact_velocity_m_s"]["mean"]
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(v_sim, rel=1e-3)
    assert set(res.detection.criterion) == {strikes.P2_ONSET}
    assert not any("timing σ" in m for m in messages)


def _rebound(level, p1_to_floor=True):
    """P2 flat at ``level`` (Pa), then the rebound's straight rise of 140 MPa/ms from sample 6000 to a peak
    0.3 ms on; P1 falls from 2 MPa to the floor within 3 samples there (or, ``p1_to_floor`` False, goes
    on falling steadily from 15 MPa at 50 kPa per sample, as when the piston moves back), fs 204.8 kHz."""
    fs = 204800.0
    n = 8000
    k = 6000
    rise = int(3e-4 * fs)
    p2 = np.full(n, float(level))
    p2[k:k + rise] = level + 140e9 / fs * np.arange(rise)
    p2[k + rise:] = p2[k + rise - 1]
    if p1_to_floor:
        p1 = np.full(n, 2e6)
        p1[k:k + 4] = np.linspace(2e6, -0.09e6, 4)
        p1[k + 4:] = -0.09e6
    else:
        p1 = 15e6 - 5e4 * (np.arange(n) - k)
    return p2, p1, fs, k, k + rise - 1


@pytest.mark.parametrize("level, to_floor, found", [(6e6, True, True), (-0.09e6, True, False),
                                                    (6e6, False, False)])
def test_rise_counts_only_out_of_the_low_state_with_p1_emptied(level, to_floor, found):
    p2, p1, fs, knee, peak = _rebound(level, to_floor)
    rise_level = (4e6, -0.09e6 + 6e4)           # P2 out of its low state; P1 at its floor (+6 σ)
    got = strikes._rebound_knee(p2, p1, peak, 8, fs, 1e4, 1e4, rise_level=rise_level)
    assert (got is not None) == found
    if found:
        assert abs(got[0] - knee) <= 1.0
    # without the conditions (a base on supply) the same knee counts from any level, P1 falling enough
    assert strikes._rebound_knee(p2, p1, peak, 8, fs, 1e4, 1e4) is not None


def _v_knee(bottom, flat=0):
    """P2 falling at 0.18 MPa per sample into a V whose bottom is ``bottom`` (Pa) at sample 6000 (held there
    for ``flat`` samples), then rising at 0.35 MPa per sample for 0.6 ms; P1 rising at 0.3 MPa per sample
    into a cusp at the rise, falling after it."""
    fs = 204800.0
    n = 8000
    k = 6000
    rel = np.arange(n) - k
    rise = int(6e-4 * fs)
    up = np.clip(rel - flat, 0, rise)
    p2 = np.where(rel < 0, bottom - 0.18e6 * np.maximum(rel, -200), bottom + 0.35e6 * up)
    r1 = np.clip(rel - flat, -60, 60)
    p1 = np.where(r1 < 0, 25e6 + 0.3e6 * r1, 25e6 - 0.4e6 * r1)
    return p2, p1, fs, k + flat, k + flat + rise


@pytest.mark.parametrize("bottom, flat, found", [(1.2e6, 0, True), (-0.09e6, 10, False)])
def test_v_knee_from_the_low_state_only_above_the_floor(bottom, flat, found):
    """A V whose bottom is P2's low state above the floor counts; P2 falling onto the floor and resting
    there before it rises (seed 3 point 87) does not."""
    p2, p1, fs, knee, peak = _v_knee(bottom, flat)
    v_floor = -0.09e6 + 3 * 1e4 + strikes.REBOUND_V_FLOOR_MARGIN_PA
    got = strikes._rebound_knee(p2, p1, peak, 8, fs, 1e4, 1e4, rise_level=(4e6, -0.09e6 + 6e4),
                                v_level=v_floor)
    assert (got is not None) == found
    if found:
        assert abs(got[0] - knee) <= 0.5
        # the V counts with no level condition too (a part-vented base), at the same knee
        same = strikes._rebound_knee(p2, p1, peak, 8, fs, 1e4, 1e4, rise_level=(4e6, -0.09e6 + 6e4))
        assert same is not None and same[0] == got[0]


def test_v_from_the_low_state_needs_a_fall_out_of_the_noise():
    """With 0.2 MPa noise: P2 resting on its floor and rising as the spool opens (a refill), P1 turning at a
    crest there (seed 4 point 24), is no V; the V into P2's low state of seed 16 point 61 is, every time."""
    fs, k, n, sigma = 204800.0, 6000, 8000, 2e5
    rel = np.arange(n) - k
    refill_p2 = -0.09e6 + 0.26e6 * np.clip(rel, 0, 150)
    crest_p1 = 19.4e6 - 1.2e3 * np.clip(rel, -150, 150) ** 2
    v_p2, v_p1, _, _, v_peak = _v_knee(1.2e6)
    v_floor = -0.09e6 + 3 * sigma + strikes.REBOUND_V_FLOOR_MARGIN_PA       # as detect_strikes sets it
    level = (4e6, -0.09e6 + 6 * sigma)
    rng = np.random.default_rng(24)
    refills, vees = 0, 0
    for _ in range(20):
        a, b = refill_p2 + rng.normal(0, sigma, n), crest_p1 + rng.normal(0, sigma, n)
        refills += strikes._rebound_knee(a, b, k + 150, 8, fs, sigma, sigma, rise_level=level,
                                         v_level=v_floor) is not None
        a, b = v_p2 + rng.normal(0, sigma, n), v_p1 + rng.normal(0, sigma, n)
        vees += strikes._rebound_knee(a, b, v_peak, 8, fs, sigma, sigma, rise_level=level,
                                      v_level=v_floor) is not None
    assert refills == 0 and vees == 20


# --- seed 13, point 127: a double striker whose rear chamber sits at its floor at the weak strike ---------
# Strikes of 10.8 and 4.1 m/s in turn, 1,957 samples apart. At each weak strike P2 is flat at the
# cavitation floor (0.5 ms before to 0.25 ms after) and P1 alone kinks (−700 σ, the next sharpest −227 σ):
# the joint-kink test's "P2 up" failed on P2's rounding (z2 −0.0), nothing was split and nothing warned
# of, and the strikes found came out at 12.67 m/s (+17 %).

@pytest.fixture(scope="module")
def point_127(audit):
    return simulate_point(audit, 13, 127)


def test_point_127_regime(point_127):
    rec = point_127.recording
    t = rec.events["strikes"]
    v = -rec["v_p"][t - 1]
    assert np.all(v[::2] > 10.5) and np.all((v[5::2] > 4.0) & (v[5::2] < 4.2))   # strong / weak in turn
    L = 35
    assert all(rec["P2"][k - L:k + L + 1].max() <= -0.09e6 + 1.0 for k in t[5::2])  # P2 at its floor


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_point_127_weak_strikes_found_on_p1_alone(audit, point_127, noise_pa):
    rec = point_127.recording
    t = rec.events["strikes"]
    v = -rec["v_p"][t - 1]
    res, messages = analyse_point(audit, point_127, 13, 127, noise_pa)
    c = res.cycles
    n = c.shape[0]
    assert np.abs(res.strikes - t[2::2][:res.strikes.size]).max() <= 2   # the strong ones, from the second
    at = np.rint(c.secondary_strike_time_s.to_numpy() * rec.fs)
    split = np.isfinite(at)
    # all but the first cycle (its weak strike 4.8 m/s, after the run's start-up), which is warned of
    assert split[1:].all()
    weak = t[3::2][:n]
    assert np.abs(at[split] - weak[split]).max() <= 2
    assert c.secondary_impact_velocity_m_s.to_numpy()[split] == pytest.approx(v[3::2][:n][split], rel=0.01)
    assert c.impact_velocity_m_s.to_numpy()[split] == pytest.approx(v[4::2][:n][split], rel=1e-3)
    assert any("hold a second strike" in m for m in messages)
    assert any("slows to" in m and "speeds up again" in m for m in messages)


# --- V knees whose bottom is P2's low state: seed 16 point 61, seed 3 point 120, seed 4 point 111 ---------
# The spool mid-travel at the strike, the rear chamber vented to a return that holds it off the floor:
# P2 falls into a V whose bottom is its own 5th percentile (point 61: at 1.2 MPa), so the spike counted as
# one from the low state and was timed by step 5's onset fit, whose straight segments over the curved
# fall and rise put every strike 1.5-1.8 samples late: the mean impact velocity 1.0-1.3e-3 low, silent
# (the audit's near-threshold rows). The V knee of step 7 times them within half a sample.

@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
@pytest.mark.parametrize("seed, point", [(16, 61), (3, 120), (4, 111)])
def test_v_knee_in_the_low_state_timed_at_the_knee(audit, seed, point, noise_pa):
    sim = simulate_point(audit, seed, point)
    assert 0.4 < spool_at_strikes(sim) < 0.6                  # mid-travel at the strike
    res, _ = analyse_point(audit, sim, seed, point, noise_pa)
    truth = sim.recording.events["strikes"]
    to_truth, to_found = offsets(res.strikes, truth)
    assert res.strikes.size == truth.size and to_truth.max() <= 2 and to_found.max() <= 2
    v_sim = sim.summary["impact_velocity_m_s"]["mean"]
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(v_sim, rel=5e-4)


def test_v_knee_peaking_soon_after_its_bottom(audit):
    """Seed 17 point 67 (held out until its row came out silent, −1.16e-3): a V at ~0 MPa, spool at 0.50,
    whose spike peaks 0.27 ms after the strike, so P2 is not out of its low state over the 0.5 ms before
    the peak and only the fall into the window's lowest level (REBOUND_V_FALL_S) puts the spike to the knee
    test. Noise-free: every strike within a sample, +1.8e-5. (With 0.2 MPa noise the bottom, 0.1 MPa above
    the floor, is within the floor's 3 σ and the row stays at −1.14e-3.)"""
    sim = simulate_point(audit, 17, 67)
    assert 0.45 < spool_at_strikes(sim) < 0.55
    res, _ = analyse_point(audit, sim, 17, 67, 0.0)
    truth = sim.recording.events["strikes"]
    to_truth, to_found = offsets(res.strikes, truth)
    assert res.strikes.size == truth.size and to_truth.max() <= 1 and to_found.max() <= 1
    v_sim = sim.summary["impact_velocity_m_s"]["mean"]
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(v_sim, rel=2e-4)
