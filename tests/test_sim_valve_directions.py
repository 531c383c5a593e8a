"""The spool's two arrivals per cycle, each on its own (simulator; synthetic).

The paper gives one valve impact velocity and one reversal time per δ (1.499 / 2.475 / 3.915 m/s, 2.8 / 2.1
/ 1.8 ms) and does not say which of the spool's two arrivals per cycle it quotes. The summary's
``valve_impact_velocity_m_s`` and ``valve_reversal_time_ms`` are the mean of both; the ``..._to_a_...`` and
``..._to_b_...`` figures give each direction, and the paper-targets report shows them (at δ = 0.08 mm
neither arrival alone is within 20 % of the paper's figure; their mean is).
"""

import numpy as np
import pytest

from pipeline.sim.simulate import simulate


@pytest.fixture(scope="module")
def run():
    return simulate(duration=0.5)


def test_directions_alternate_and_their_mean_is_the_cycle_figure(run):
    table, k = run.cycles, run.steady_index
    to = run.cycles["valve_reversals"]["to"]
    assert set(to) == {"A", "B"} and (to[1:] != to[:-1]).all()       # a working drill: A, B, A, B, ...
    for q, u in (("impact_velocity", "m_s"), ("reversal_time", "ms")):
        both = np.asarray(table[f"valve_{q}_{u}"])[k:]
        a = np.asarray(table[f"valve_{q}_to_a_{u}"])[k:]
        b = np.asarray(table[f"valve_{q}_to_b_{u}"])[k:]
        assert np.isfinite(a).all() and np.isfinite(b).all()
        assert 0.5 * (a + b) == pytest.approx(both, rel=1e-12)
        assert np.ptp(a - b) < 0.1 * np.abs(a - b).mean()              # the two arrivals differ, cycle after cycle
        assert run.summary[f"valve_{q}_to_a_{u}"]["mean"] == pytest.approx(a.mean(), rel=1e-12)


def test_position_a_is_reached_just_before_the_strike(run):
    """Into A (x_v = 0, supply to pipeline 1) is the switch to the return stroke: the calibrated spool
    arrives there 0.04-0.06 ms before the strike; into B during the return stroke, ~6.5 ms after it."""
    rev = run.cycles["valve_reversals"]
    arrival = rev["start_s"] + rev["time_ms"] / 1e3
    strikes = np.asarray(run.cycles["end_s"])
    for t, to in zip(arrival, rev["to"]):
        later = strikes[strikes > t]
        if later.size == 0 or t < run.summary["transient_discarded_s"]:
            continue
        to_next = later.min() - t
        if to == "A":
            assert 0 < to_next < 2e-4
        else:
            assert to_next > 0.01
    x_v = run.recording["x_v"][run.recording.events["strikes"]]
    assert np.abs(x_v).max() < 1e-6                                   # the spool sits in A at every strike


def test_the_slower_arrival_differs_by_delta():
    """δ 0.08 mm: into A 2.09 m/s, into B 1.12 m/s (the paper 1.499); the mean 1.61 m/s."""
    s = simulate(duration=0.5, overrides={"delta": 8e-5}).summary
    a, b = s["valve_impact_velocity_to_a_m_s"]["mean"], s["valve_impact_velocity_to_b_m_s"]["mean"]
    assert a == pytest.approx(2.09, rel=0.02) and b == pytest.approx(1.12, rel=0.02)
    assert s["valve_impact_velocity_m_s"]["mean"] == pytest.approx(0.5 * (a + b), rel=1e-3)
    assert abs(a / 1.499 - 1) > 0.2 and abs(b / 1.499 - 1) > 0.2        # neither alone within the target's 20 %
