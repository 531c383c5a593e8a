"""Start-up and shut-down cycles: found, counted, and the window that leaves them out proposed."""

import re
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from pipeline.analysis import _check_transient
from pipeline.analysis.metrics import TRANSIENT_MIN_CYCLES, transient_runs
from pipeline.errors import DrillprocWarning


def _steady(rng, n, level, rel_sd):
    return level * (1.0 + rel_sd * rng.standard_normal(n))


def test_leading_and_trailing_runs_are_counted():
    rng = np.random.default_rng(3)
    v = _steady(rng, 40, 10.5, 2e-3)
    v[:3] = [9.6, 10.1, 10.35]               # a start-up: 8.6 %, 3.8 %, 1.4 % low
    v[-2:] = [10.2, 9.1]                     # a shut-down
    period = _steady(rng, 40, 0.0235, 1e-3)
    assert transient_runs([v, period]) == (3, 2)
    # the period alone can mark a cycle off
    v2 = _steady(rng, 40, 10.5, 2e-3)
    period[0] = 0.0250
    assert transient_runs([v2, period]) == (1, 0)
    # a cycle off in the middle is not a start-up or a shut-down
    v3 = _steady(rng, 40, 10.5, 2e-3)
    v3[20] = 9.0
    assert transient_runs([v3]) == (0, 0)


def test_no_judgement_without_a_steady_state_or_enough_cycles():
    assert transient_runs([np.array([1.0, 2.0, 3.0, 9.0, 9.0, 9.0, 9.0])]) == (0, 0)   # 7 < 8 cycles
    assert TRANSIENT_MIN_CYCLES == 8
    # a ramp: the middle half spreads as much as the ends, nothing is off the level
    assert transient_runs([np.linspace(10.0, 11.0, 40)]) == (0, 0)
    # no finite value: nothing to judge
    assert transient_runs([np.full(12, np.nan)]) == (0, 0)


def test_independent_scatter_is_not_called_a_transient():
    # 2,000 steady recordings of 50 cycles with 1 % normal scatter: a false start-up in ~0.1 % (K = 5)
    rng = np.random.default_rng(11)
    calls = sum(transient_runs([_steady(rng, 50, 10.5, 1e-2), _steady(rng, 50, 0.0235, 5e-3)]) != (0, 0)
                for _ in range(2000))
    assert calls <= 8


def _fake_result(v, period, t0=0.05):
    ends = t0 + np.cumsum(period)
    starts = np.concatenate([[t0], ends[:-1]])
    cycles = pd.DataFrame({"start_time_s": starts, "end_time_s": ends, "period_s": period,
                           "impact_velocity_m_s": v})
    return SimpleNamespace(cycles=cycles, summary={"source": {"file": "run7.h5"}, "warnings": []})


def test_shut_down_warning_proposes_a_stop():
    rng = np.random.default_rng(5)
    v = _steady(rng, 30, 10.5, 1e-3)
    period = np.full(30, 0.0235)
    v[-3:] = [10.0, 9.5, 8.0]
    res = _fake_result(v, period)
    with pytest.warns(DrillprocWarning, match=r"^run7\.h5: the last 3 cycles .* a shut-down of percussion") as w:
        _check_transient(res)
    message = str(w[0].message)
    assert res.summary["warnings"] == [message]
    stop = float(re.search(r"re-run with --stop (\d+\.\d+)\.$", message).group(1))
    last_steady_end = res.cycles.end_time_s.iloc[-4]
    # the window ends a quarter period past the last steady strike: that cycle closes, the next does not
    assert last_steady_end < stop < last_steady_end + 0.0235
    share = 100.0 * (v.mean() / v[:-3].mean() - 1.0)
    assert f"mean impact velocity is {share:+.2f} %" in message


def test_steady_cycles_give_no_warning():
    rng = np.random.default_rng(8)
    res = _fake_result(_steady(rng, 30, 10.5, 5e-3), _steady(rng, 30, 0.0235, 2e-3))
    _check_transient(res)                    # warnings are errors under pytest: none may be issued
    assert res.summary["warnings"] == []


def test_an_off_level_cycle_that_does_not_move_the_means_is_not_warned_of(caplog):
    # The simulator's steady runs with rock variation keep one slightly short first cycle (period
    # -0.1 to -0.5 %, 2.5-8 robust SD) in 15 of 30 seeds; it moved the means by 0.1-0.4 half-widths
    # of their 95 % intervals, yet every such run was told to re-run with --start.
    rng = np.random.default_rng(21)
    v = _steady(rng, 40, 10.5, 1e-3)
    period = _steady(rng, 40, 0.0235, 1e-3)
    v[0], period[0] = 10.5 * (1 - 7e-3), 0.0235 * (1 - 7e-3)          # off: 7 SD and > 0.2 %
    assert transient_runs([v, period]) == (1, 0)
    res = _fake_result(v, period)
    with caplog.at_level("INFO", logger="drillproc"):
        _check_transient(res)                # warnings are errors under pytest: none may be issued
    assert res.summary["warnings"] == []
    assert "the first cycle" in caplog.text and "not warned of" in caplog.text


def test_one_off_level_cycle_is_named_in_the_singular():
    rng = np.random.default_rng(22)
    v = _steady(rng, 30, 10.5, 1e-3)
    period = np.full(30, 0.0235)
    v[0] = 9.0
    res = _fake_result(v, period)
    with pytest.warns(DrillprocWarning) as w:
        _check_transient(res)
    message = str(w[0].message)
    assert ": the first cycle (0.050-0.074 s; impact velocity 9.000 m/s, period 23.50 ms) lies off" in message
    assert "It counts in the results: with it the mean" in message
    assert "If it is not part of the test, re-run with --start 0.067." in message
