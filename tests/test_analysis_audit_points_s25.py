"""What-if audit point of session 25 (scripts/whatif_audit.py; synthetic, simulated 0.5 s).

Held out until session 25: seed 35. Point 84 (x_4 6.3 mm, δ 0.068 mm, spool at 0.55 of its stroke at the
strikes): a double-striking drill, 9.54 and 2.92 m/s in turn. The strong strike's rebound is braked by the
rear chamber (P2 to 49 MPa) and sent back onto the bit, where the front chamber (15-19 MPa) slows it from
3.6 to 2.8 m/s before the weak strike, 6.6 ms after the strong one; the detector takes the strong strikes
only (one a half period). Eq. 27 closed over the 34.8-ms cycle lifts the reconstruction, which dips to
0.02-0.09 m/s at the piston's fastest forward motion, 1.28-1.34 ms before each weak strike. Step 8's dip
search looked within 1 ms of the dip, so nothing was split: every strike found 10.38 m/s against the true
9.54 (+8.8 %), with no warning. Now the search runs to 2 ms after the dip, the best score elsewhere is
taken over kinks of a strike's signs (the rear chamber reaching its floor at the dip is a kink of P2 alone,
111 σ against the strike's 160 σ), and the rear chamber at its floor up to the knee (the rebound closes the
void first, P2 rises 10 samples later) lets P1's kink alone confirm it, as a chamber flat across the hinge
did (seed 13 point 127). (analysis.SECONDARY_LOW_AFTER_S.)

The wider span is a second pass, where the first finds no strike's kink within 1 ms of the dip, and its
kinks are held to the slope-jump band of a high turn's candidates: a braked rebound without a second strike
(held-out seed 30 point 56, 12 single strikes of 9.60 m/s) had four cycles split at a valve kink, "1.85 m/s"
strikes, the mean −1.3 % noise-free, with the lower bound alone; seed 27 point 47 one at 0.2 MPa. Below the
audited 102.4 kHz the second pass is not made: at 51.2 kHz with 0.2 MPa of noise it split one of seed 2 point
115's single-strike cycles (a braked rebound, the spool late: −2.6e-3).
"""

import numpy as np
import pytest

from audit_points import analyse_point, simulate_point

SEED, POINT = 35, 84


@pytest.fixture(scope="module")
def point_84(audit):
    return simulate_point(audit, SEED, POINT)


def test_regime(point_84):
    frame = point_84.cycles_frame()
    v = frame["impact_velocity_m_s"].to_numpy()
    strong, weak = v[1::2], v[0::2]                 # the recording opens with a weak strike's cycle
    assert strong.min() > 9.4 and weak.max() < 3.0   # a double-striking drill, strikes in turn
    period = np.diff(frame["start_time_s"].to_numpy())
    assert period[0::2].max() < 0.008 < 0.028 < period[1::2].min()    # the weak strike 6.6 ms after the strong


def test_every_cycle_is_split_at_its_weak_strike_noise_free(audit, point_84):
    res, messages = analyse_point(audit, point_84, SEED, POINT, 0.0)
    rec = point_84.recording
    truth = rec.events["strikes"] / rec.fs
    frame = point_84.cycles_frame()
    # the simulator's impact velocity of each strike (a cycle's is that of the strike that closes it)
    ends, v_end = frame["end_time_s"].to_numpy(), frame["impact_velocity_m_s"].to_numpy()

    def true_v(t):
        assert np.min(np.abs(truth - t)) <= 3 / rec.fs     # a true strike within 3 samples
        j = int(np.argmin(np.abs(ends - t)))
        assert abs(ends[j] - t) <= 3 / rec.fs
        return v_end[j]

    cycles = res.cycles
    assert len(cycles) == 12
    found = res.strikes / rec.fs
    assert all(true_v(t) > 9.4 for t in found)            # the strikes found are the strong ones, on time
    # each strong strike's velocity, split from the weak one before it (9.53-9.54 m/s; unsplit 10.38, +8.8 %)
    expected = np.array([true_v(t) for t in cycles["end_time_s"]])
    assert cycles["impact_velocity_m_s"].to_numpy() == pytest.approx(expected, rel=1e-3)
    # the weak strike inside every cycle, at its time and speed (2.81-2.92 m/s)
    second = cycles["secondary_strike_time_s"].to_numpy()
    assert np.all(np.isfinite(second))
    weak = np.array([true_v(t) for t in second])
    assert weak.max() < 3.0
    assert cycles["secondary_impact_velocity_m_s"].to_numpy() == pytest.approx(weak, rel=1e-2)
    assert any("12 of 12 cycles hold a second strike that the detector does not take" in m for m in messages)


def test_with_noise_the_rear_chambers_braking_peak_is_refused(audit, point_84):
    # at 0.2 MPa P2's braking peak (36 MPa) outranks P1's supply level: refused, as before (a warned row)
    from pipeline.errors import AnalysisError

    with pytest.raises(AnalysisError, match=r"the high level of P2 .* is 2\.\d+x that of P1"):
        analyse_point(audit, point_84, SEED, POINT, 2e5)


@pytest.mark.parametrize("seed, point, noise_pa", [(30, 56, 0.0), (27, 47, 2e5)])
def test_a_braked_rebound_without_a_second_strike_is_not_split(audit, seed, point, noise_pa):
    sim = simulate_point(audit, seed, point)
    truth = sim.recording.events["strikes"]
    res, messages = analyse_point(audit, sim, seed, point, noise_pa)
    assert res.strikes.size == truth.size                       # single strikes, every one found
    assert np.abs(res.strikes - truth).max() <= 2
    assert not np.isfinite(res.cycles["secondary_strike_time_s"].to_numpy()).any()
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(
        sim.summary["impact_velocity_m_s"]["mean"], rel=1e-3)
    assert not any("hold a second strike" in m for m in messages)


def test_no_second_pass_below_the_audited_rate(audit):
    sim = simulate_point(audit, 2, 115)
    truth = np.ceil(sim.recording.events["strikes"] / 4 - 1e-9).astype(np.int64)
    res, messages = analyse_point(audit, sim, 2, 115, 2e5, decimate=4)
    assert res.strikes.size == truth.size and np.abs(res.strikes - truth).max() <= 2
    assert not np.isfinite(res.cycles["secondary_strike_time_s"].to_numpy()).any()
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(
        sim.summary["impact_velocity_m_s"]["mean"], rel=1e-3)
