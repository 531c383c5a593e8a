"""Closed loop with the reference simulator: analysing its output recovers its own piston motion."""

import numpy as np
import pytest

import pipeline
from pipeline.analysis import analyse
from pipeline.analysis.velocity import PistonModel, reconstruct_velocity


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
    model = PistonModel.from_params(simulated.params)
    r = reconstruct_velocity(rec["P1"], rec["P2"], strikes, rec.fs, model, traces=False)
    assert all(x is None for x in r.reason)
    true_impact = -rec["v_p"][strikes[1:] - 1]            # the truth just before each closing strike
    true_rebound = rec["v_p"][strikes[:-1] + 1]
    np.testing.assert_allclose(r.impact_velocity, true_impact, rtol=0.01)
    np.testing.assert_allclose(r.rebound_velocity, true_rebound, rtol=0.01)
    mean = simulated.summary["impact_velocity_m_s"]["mean"]
    assert np.mean(r.impact_velocity) == pytest.approx(mean, rel=0.01)


@pytest.mark.xfail(strict=True, reason=(
    "the simulator's rear chamber sits at the cavitation floor at the strike, so its P2 rebound spike "
    "starts ~0.5 ms (100 samples) after the strike; timed from the spike onset the impact velocity "
    "comes out ~6 % low (see README, Analysis)"))
def test_full_analysis_of_simulated_recording(simulated):
    res = analyse(simulated.recording, simulated.params, sensitivity=False)
    # every strike is found (one per simulated cycle), so only the timing is at stake
    assert res.summary["n_strikes"] == len(simulated.recording.events["strikes"])
    mean = simulated.summary["impact_velocity_m_s"]["mean"]
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(mean, rel=0.01)
