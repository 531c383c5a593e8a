"""The simulator's summary states the 95 % interval of the mean impact power as analyse does."""

import numpy as np
import pytest

from pipeline.sim import simulate
from pipeline.stats import describe


def test_power_interval_is_that_of_the_mean_per_cycle_power():
    # It was [E_lo * f_lo, E_hi * f_hi], the ends of two 95 % intervals multiplied: on 14 seeds with
    # rock_variation 0.03 its half-width was 1.47x the spread of the power over the seeds (times
    # t), the analysis's interval of E/T 0.93x.
    res = simulate(duration=0.4, overrides={"rock_variation": 0.05, "seed": 4})
    assert res.success, res.message
    c = res.cycles_frame()
    s = res.summary
    per_cycle = describe(c["impact_energy_j"].to_numpy() / c["period_s"].to_numpy())
    assert s["impact_power_ci95_w"] == pytest.approx(per_cycle["ci95"], rel=1e-12)
    lo, hi = s["impact_power_ci95_w"]
    assert lo < s["impact_power_w"] < hi
    # narrower than the product of the energy and frequency intervals' ends
    e, f = s["impact_energy_j"]["ci95"], s["impact_frequency_ci95_hz"]
    assert hi - lo < e[1] * f[1] - e[0] * f[0]
    assert np.isfinite(per_cycle["n_effective"])
