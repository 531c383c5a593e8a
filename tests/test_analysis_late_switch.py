"""analyse on a drill whose spool switches after the strike (the reference simulator with a late pilot port).

The rear chamber is then still on supply at the strike: the rebound compresses it, and P2 turns at the
strike sample from its ~16 MPa ringing into a straight rise of ~145 MPa/ms to ~38 MPa, while P1 (front
chamber, on return) falls to the cavitation floor. The detector took a later spike, or P1's steep rise
when the spool vents the rear chamber ~1.1 ms later, for the strike, silently; at x_4 = 7 mm it found
no strike at all. Simulator truth: ``events["strikes"]`` and ``v_p`` just before each strike.
"""

import warnings

import numpy as np
import pytest

from pipeline.analysis import analyse
from pipeline.recording import Recording
from pipeline.sim.simulate import simulate


def _noisy(src, noise_pa, seed):
    rng = np.random.default_rng(seed)
    return Recording({n: src[n] + rng.normal(0.0, noise_pa, src.n_samples) for n in ("P1", "P2", "P3", "P4")},
                     src.fs, synthetic=True)


_CASES = {
    # x_4 [m]: what the old detector did (0.5 s, noise-free)
    0.005: "every strike 120 samples late (a later spike's P2 onset), impact velocity +4.8 %",
    0.007: "no strike found (AnalysisError)",
    0.008: "every strike 218 samples late (P1's rise when the spool vents the rear chamber), +6.3 %",
    0.016: "2 of 17 strikes 205 samples late (a 12 MPa spike 2.9 ms later won), -0.5 %",
}


@pytest.fixture(scope="module", params=sorted(_CASES))
def late_switch(request):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # the simulator's own notes on the regime, if any
        sim = simulate(duration=0.3, overrides={"x_4": request.param})
    assert sim.success, sim.message
    return sim


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_strikes_with_the_rear_chamber_on_supply_are_timed_at_the_rebound_knee(late_switch, noise_pa):
    sim = late_switch
    truth = sim.recording.events["strikes"]
    at = truth[(truth > 0.002 * sim.recording.fs)]
    p2 = sim.recording["P2"][at]
    assert np.all(p2 > 1e7)                              # the regime: rear chamber on supply at the strike
    rec = sim.recording if noise_pa == 0 else _noisy(sim.recording, noise_pa, 1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = analyse(rec, sim.params, sensitivity=False)
    assert res.summary["n_strikes"] == truth.size
    assert np.max(np.abs(res.strikes - truth)) <= 2
    assert set(res.cycles.strike_criterion) == {"p2_onset"}
    v_true = -sim.recording["v_p"][truth - 1]
    v = res.cycles.impact_velocity_m_s.to_numpy()
    assert v.mean() == pytest.approx(v_true[res.cycles.cycle.to_numpy() + 1].mean(), rel=1e-3)
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(sim.summary["impact_velocity_m_s"]["mean"],
                                                                       rel=1e-3)
