"""Closed loop with the reference simulator: analysing its output recovers its own piston motion."""

import numpy as np
import pytest

from pipeline.analysis import analyse
from pipeline.analysis.strikes import P1_KINK
from pipeline.analysis.velocity import PistonModel, reconstruct_velocity
from pipeline.recording import Recording


@pytest.fixture(scope="module")
def simulated():
    from pipeline.sim.simulate import simulate

    res = simulate(duration=0.5)            # ~0.4 s of steady cycles at 204.8 kHz
    assert res.success, res.message
    return res


def test_reconstruction_from_simulated_pressures_and_strikes(simulated):
    """eq. 11 + eq. 27 on the simulator's P1, P2 between its own strikes give its impact velocity."""
    rec = simulated.recording
    strikes = rec.events["strikes"]
    # events mark the first sample after the impact, as the detector does (rounding put some on the
    # last sample before it, v_p still the impact velocity)
    assert np.all(rec["v_p"][strikes] > 0) and np.all(rec["v_p"][strikes - 1] < 0)
    model = PistonModel.from_params(simulated.params)
    r = reconstruct_velocity(rec["P1"], rec["P2"], strikes, rec.fs, model, traces=False)
    assert all(x is None for x in r.reason)
    true_impact = -rec["v_p"][strikes[1:] - 1]            # the truth just before each closing strike
    true_rebound = rec["v_p"][strikes[:-1] + 1]
    # (README "Simulator closed loop": within 0.06 % per cycle, the rebound 0.03 %, the mean −3.6e-4; the
    # whole sample after the impact taken as its instant biases the impact velocity low)
    np.testing.assert_allclose(r.impact_velocity, true_impact, rtol=1e-3)
    np.testing.assert_allclose(r.rebound_velocity, true_rebound, rtol=5e-4)
    mean = simulated.summary["impact_velocity_m_s"]["mean"]
    assert -6e-4 < np.mean(r.impact_velocity) / mean - 1.0 < 0


def _noisy(src, noise_pa, hum_pa, seed):
    """``src``'s P1-P4 plus white noise (RMS ``noise_pa``) and a 50 Hz hum (amplitude ``hum_pa``)."""
    rng = np.random.default_rng(seed)
    t = src.times()
    chans = {name: src[name] + rng.normal(0.0, noise_pa, src.n_samples) + hum_pa * np.sin(2 * np.pi * 50 * t + i)
             for i, name in enumerate(("P1", "P2", "P3", "P4"))}
    return Recording(chans, src.fs, synthetic=True)


def _check_full_loop(simulated, rec):
    res = analyse(rec, simulated.params, sensitivity=False)
    truth = simulated.recording.events["strikes"]
    # every strike is found (one per simulated cycle), timed within 2 samples of the truth
    assert res.summary["n_strikes"] == len(truth)
    assert np.max(np.abs(res.strikes - truth)) <= 2
    mean = simulated.summary["impact_velocity_m_s"]["mean"]
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(mean, rel=0.01)
    return res


def test_full_analysis_of_simulated_recording(simulated):
    """Detect + reconstruct on the simulator's output recovers its impact velocity within 1 %."""
    res = _check_full_loop(simulated, simulated.recording)
    # its rear chamber cavitates before the strike, so the front-chamber kink times the strikes
    assert res.summary["detector"]["strike_criteria"][P1_KINK] == res.summary["n_strikes"]
    assert set(res.cycles.strike_criterion) == {P1_KINK}


def test_full_analysis_of_simulated_recording_with_noise_and_hum(simulated):
    """The same with 0.2 MPa RMS sensor noise and 0.1 MPa 50 Hz hum on every pressure."""
    _check_full_loop(simulated, _noisy(simulated.recording, 2e5, 1e5, 7))


@pytest.mark.parametrize("seed", [0, 3])
def test_full_analysis_with_0_4_mpa_noise_keeps_the_front_chamber_timing(simulated, seed):
    """0.4 MPa RMS noise and 0.2 MPa hum: the 30 µs slope windows no longer see the P1 kink, longer
    ones do (README, Analysis step 6). A single window fell back to the late P2 onset on 9-17 of 17
    strikes (velocity 3-5 % low); the longest window alone took the ringing drop ~70 samples after
    some strikes (−0.4 to −1.2 %)."""
    src = simulated.recording
    res = analyse(_noisy(src, 4e5, 2e5, seed), simulated.params, sensitivity=False)
    truth = src.events["strikes"]
    assert res.summary["n_strikes"] == len(truth)
    assert set(res.cycles.strike_criterion) == {P1_KINK}
    assert np.max(np.abs(res.strikes - truth)) <= 5
    mean = simulated.summary["impact_velocity_m_s"]["mean"]
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(mean, rel=0.003)


@pytest.mark.parametrize("seed", [0, 1])
def test_full_analysis_with_0_8_mpa_noise_rejects_the_ringing_drop(simulated, seed):
    """0.8 MPa RMS noise and 0.4 MPa hum: the ringing drop ~0.3 ms after the strike is at times the
    sharper P1 trough. Such a pick disagrees with the recording's median delay from the strike to the
    P2 onset and is replaced by the earlier trough that agrees (README, Analysis step 6). Before, 2-6
    of 17 strikes came ~70 samples late and the velocity was 0.9-1.3 % low."""
    src = simulated.recording
    res = analyse(_noisy(src, 8e5, 4e5, seed), simulated.params, sensitivity=False)
    truth = src.events["strikes"]
    assert res.summary["n_strikes"] == len(truth)
    assert np.max(np.abs(res.strikes - truth)) <= 5
    assert res.summary["detector"]["thresholds"]["p1_kink_reselected"] >= 1
    mean = simulated.summary["impact_velocity_m_s"]["mean"]
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(mean, rel=0.003)
