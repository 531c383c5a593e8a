"""Session 22's held-out audit: what-if seed 14, point 76, at 51.2 kHz (synthetic, the simulator).

Noise-free, 4 of the 16 strikes inside the recording were timed 5.2 ms early on P2's onset, each
shortening one period by 21.6 % and lengthening the next by as much; the cycles' impact velocities
were -12.9 / +9.8 % off, the mean -1.9 %, and nothing but the low-rate note was said. The outlier
check judges cycles against the robust SD of all of them, and with half the cycles off that SD is
itself ±10 %. A strike off the midpoint of its neighbours (adjacent periods off by more than 5 % in
opposite directions, their sum near zero) is now warned of on its own.
"""

import numpy as np
import pytest

from audit_points import analyse_point, simulate_point

MESSAGE = "lie off the midpoint of their neighbours"


@pytest.fixture(scope="module")
def point76(audit):
    return simulate_point(audit, 14, 76)


def test_strikes_shifted_off_the_midpoint_are_warned_of_noise_free(audit, point76):
    res, messages = analyse_point(audit, point76, 14, 76, 0.0, decimate=4)
    v_sim = point76.summary["impact_velocity_m_s"]["mean"]
    # the case itself: a mean off by more than 1 %, cycles off in complementary pairs
    assert abs(res.summary["impact_velocity_m_s"]["mean"] / v_sim - 1.0) > 0.01
    period = res.cycles.period_s.to_numpy()
    rel = period / np.median(period) - 1.0
    assert (np.abs(rel[:-1] + rel[1:]) < 0.01).any() and (np.abs(rel) > 0.2).sum() >= 6
    found = [m for m in messages if MESSAGE in m]
    assert len(found) == 1, messages
    # it names the strikes to look at, the first of them 5 ms before the true one at 0.1077 s
    assert "0.1025 s (cycles 3, 4: periods -21.6 / +21.6 %" in found[0]
    assert "Check the P2 trace (and P1) at the strikes at 0.1025" in found[0]
    # (summary.warnings in the CLI's words, as summary.json keeps them)
    assert found[0].replace("window=(start_s, stop_s)", "--stop / --start") in res.summary["warnings"]


def test_the_same_point_at_full_rate_is_not_warned_of(audit, point76):
    """At 204.8 kHz every strike is timed (within 2 samples): no complementary pair, no warning."""
    res, messages = analyse_point(audit, point76, 14, 76, 0.0)
    assert not [m for m in messages if MESSAGE in m]
    truth = point76.recording.events["strikes"]
    d = np.abs(res.strikes[:, None] - truth[None, :]).min(axis=1)
    assert d.max() <= 2


def _cycles_result(period_s, velocity):
    """The parts of an AnalysisResult that _check_outliers reads, for cycles of the given periods."""
    from types import SimpleNamespace

    import pandas as pd

    fs = 204800.0
    strikes = np.concatenate([[0], np.cumsum(np.round(np.asarray(period_s) * fs))]).astype(np.int64)
    n = len(period_s)
    cycles = pd.DataFrame({"cycle": np.arange(n), "start_time_s": strikes[:-1] / fs, "end_time_s": strikes[1:] / fs,
                           "period_s": np.diff(strikes) / fs, "impact_velocity_m_s": velocity})
    detection = SimpleNamespace(timing_std_samples=np.full(n + 1, 0.3))
    return SimpleNamespace(cycles=cycles, strikes=strikes, fs=fs, detection=detection,
                           summary={"source": {"file": "constructed"}, "warnings": []})


@pytest.mark.parametrize("scatter", [0.01, 0.03, 0.05])
def test_random_period_scatter_makes_no_pair(scatter):
    """Independent period scatter of 1-5 % over 2,500 cycles: a fixed 5 % limit found complementary pairs
    in 99 of 100 such runs at 3 %; the limit of 5 times the cycles' own scatter finds none."""
    from pipeline.analysis import _check_outliers

    rng = np.random.default_rng(22)
    period = 0.0235 * (1.0 + scatter * rng.standard_normal(2500))
    res = _cycles_result(period, 10.5 * (1.0 + 0.005 * rng.standard_normal(2500)))
    _check_outliers(res)
    assert not [w for w in res.summary["warnings"] if MESSAGE in w]


def test_strikes_shifted_in_half_the_cycles_are_found():
    """40 cycles of 23.5 ms with 0.5 % scatter; the strikes ending cycles 1, 5, 9, ... 37 moved 4 ms early:
    periods -17 / +17 % in those pairs, half the cycles off, which blinds the robust SD of the outlier
    check (as at point 76); the pairs are named at the moved strikes' times."""
    from pipeline.analysis import _check_outliers

    rng = np.random.default_rng(7)
    period = 0.0235 * (1.0 + 0.005 * rng.standard_normal(40))
    moved = list(range(1, 38, 4))
    for i in moved:
        period[i] -= 0.004
        period[i + 1] += 0.004
    res = _cycles_result(period, np.full(40, 10.5))
    with pytest.warns(Warning):
        _check_outliers(res)
    found = [w for w in res.summary["warnings"] if MESSAGE in w]
    assert len(found) == 1 and f"{len(moved)} strikes lie off" in found[0]
    for i in moved[:5]:                                    # the first five named, then "and 5 more"
        assert f"{res.strikes[i + 1] / res.fs:.4f} s (cycles {i}, {i + 1}: periods -1" in found[0]
    assert "and 5 more" in found[0]
