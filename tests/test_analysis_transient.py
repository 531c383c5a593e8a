"""Start-up and shut-down cycles: found, counted, and the window that leaves them out proposed."""

import re
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from pipeline.analysis import _check_transient
from pipeline.analysis.metrics import TRANSIENT_K, TRANSIENT_MIN_CYCLES, mad_factor, off_level, transient_runs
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
    assert TRANSIENT_MIN_CYCLES == 15
    startup = np.array([1.0, 2.0, 3.0] + [9.0] * 12)
    assert transient_runs([startup[1:]]) == (0, 0)                                  # 14 < 15 cycles
    assert transient_runs([startup]) == (3, 0)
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
    message = w[0].message.cli_message
    assert res.summary["warnings"] == [message]        # (in the CLI's words, as summary.json keeps them)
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


def test_a_noise_free_start_up_residue_below_0_05_percent_of_the_means_is_not_warned_of(caplog):
    # A noise-free simulation (P_out 5 MPa) kept a first cycle 0.06 % / 0.2 % off in velocity / period:
    # the steady cycles' 95 % intervals are ~0 wide, so it was "material" and warned of as moving
    # the means by "-0.00 %" and "-0.01 %".
    v = np.full(20, 8.670)
    period = np.full(20, 0.02367)
    v[0], period[0] = 8.665, 0.02372
    res = _fake_result(v, period)
    with caplog.at_level("INFO", logger="drillproc"):
        _check_transient(res)                # warnings are errors under pytest: none may be issued
    assert res.summary["warnings"] == []
    assert "not warned of" in caplog.text
    # the same first cycle 3 % off moves the period's mean by 0.15 %: warned of
    period[0] = 0.02367 * 1.03
    res = _fake_result(v, period)
    with pytest.warns(DrillprocWarning, match="the first cycle"):
        _check_transient(res)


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
    assert "If it is not part of the test, re-run with window=(0.067, None)." in message
    assert "If it is not part of the test, re-run with --start 0.067." in w[0].message.cli_message


def test_the_mad_of_few_values_is_corrected_to_an_unbiased_sd():
    rng = np.random.default_rng(5)
    for m in (4, 6, 8, 13, 25):
        x = rng.standard_normal((40_000, m))
        mad = np.median(np.abs(x - np.median(x, axis=1, keepdims=True)), axis=1)
        assert abs(float(np.mean(1.4826 * mad_factor(m) * mad)) - 1.0) < 0.01
    assert mad_factor(4) > 1.3 and abs(mad_factor(100) - 1.008) < 1e-3


def test_the_level_limit_uses_the_corrected_spread():
    """A last cycle 5.5 raw robust SD off the level of 16 cycles is within 5 corrected ones (factor
    8/7.2 for the 8 middle values): not a shut-down."""
    middle = np.array([-4.0, -3.0, -2.0, -1.0, 1.0, 2.0, 3.0, 4.0])          # median 0, MAD 2.5
    x = np.concatenate([[0.5, -0.5, 1.5, -1.5], middle, [0.0, 0.5, -0.5, 0.0]])
    raw_sd = 1.4826 * 2.5
    x[-1] = 5.5 * raw_sd
    off, _ = off_level([100.0 + x], TRANSIENT_K, 0.0)
    assert not off[-1] and transient_runs([100.0 + x], min_rel=0.0) == (0, 0)
    x[-1] = 5.2 * raw_sd * mad_factor(8)
    assert transient_runs([100.0 + x], min_rel=0.0) == (0, 1)


def test_short_windows_of_the_steady_sample_raise_no_start_up():
    """8 and 10 cycles of the bundled (steady) sample: false start-up / shut-down calls before."""
    from pathlib import Path

    import warnings as _w

    import pipeline
    from pipeline.analysis import analyse

    rec = pipeline.read(Path(__file__).resolve().parents[1] / "sample_data" / "field_test_synthetic.h5")
    for window in ((0.0, 0.2), (0.14, 0.34), (0.83, 1.078), (0.84, 1.088)):
        with _w.catch_warnings():
            _w.simplefilter("ignore", DrillprocWarning)
            res = analyse(rec, window=window, sensitivity=False)
        assert 7 <= res.summary["n_cycles"] <= 10
        assert not [w for w in res.summary["warnings"] if "start-up" in w or "shut-down" in w], window
