"""The simulator's rebound velocity is the one its strike sets, at the event (synthetic).

Its impact velocity was taken at the strike event, its rebound velocity at the first output sample after
it, up to a sample (4.9 µs) of the front chamber's push later: +3e-4 on the default drill, a truth of two
definitions (session 26's independent re-check). Now both are at the event: rebound = e · impact with e
from the stress-wave model, and a rebound below ``v_rest`` rests on the shank (0), as the model sets it.
"""

import numpy as np
import pytest

from pipeline.sim.simulate import rebound_ratios, simulate


def test_rebound_is_the_stress_wave_ratio_times_the_impact_at_the_event():
    s = simulate(duration=0.5)
    table = s.cycles
    rb = np.asarray(table["rebound_velocity_m_s"])
    impact = np.asarray(table["impact_velocity_m_s"])
    # cycle i opens on the strike that closes cycle i - 1
    ratio = rb[1:] / impact[:-1]
    assert ratio == pytest.approx(s.stats["rebound_coefficient"], rel=1e-12)
    # within one sample's push of the truth channel just after the strike
    rec = s.recording
    after = rec["v_p"][rec.events["strikes"][:-1]]
    k = s.steady_index
    n = min(after.size, rb.size - k)
    assert np.abs(rb[k:k + n] / after[:n] - 1).max() < 2e-3


def test_each_strikes_own_ratio_with_rock_variation():
    s = simulate(duration=0.4, overrides={"rock_variation": 0.2, "seed": 3})
    table = s.cycles
    ratios, _ = rebound_ratios(s.params, 100)
    rb = np.asarray(table["rebound_velocity_m_s"])
    impact = np.asarray(table["impact_velocity_m_s"])
    n = rb.size
    assert rb[1:] == pytest.approx(ratios[1:n] * impact[:-1], rel=1e-12)
    assert np.ptp(rb[1:] / impact[:-1]) > 0.01           # the ratios do differ from strike to strike
