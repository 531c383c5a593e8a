"""The per-cycle statistic: the 95 % interval of the mean of serially correlated cycles."""

import math

import numpy as np
import pytest

from pipeline.stats import (SERIAL_MIN_N, bias_corrected_lag1, describe, effective_n, lag1_autocorrelation,
                            standard_error, t_quantile_975, t_quantile_975_fractional)


def _ar1(rng, n, phi, reps):
    """``reps`` stationary AR(1) series of length ``n`` with unit innovations and mean 0."""
    x = np.empty((reps, n))
    x[:, 0] = rng.standard_normal(reps) / math.sqrt(1.0 - phi ** 2)
    e = rng.standard_normal((reps, n))
    for i in range(1, n):
        x[:, i] = phi * x[:, i - 1] + e[:, i]
    return x


def _covers(stat, truth=0.0):
    lo, hi = stat["ci95"]
    return lo <= truth <= hi


def test_pairs_pattern_closed_form():
    # +1 +1 -1 -1 ... (12 values): mean 0, sum of squares 12, lag-1 products 1 -1 1 ... (six +1, five -1)
    x = np.array([1.0, 1.0, -1.0, -1.0] * 3)
    assert lag1_autocorrelation(x) == pytest.approx(1.0 / 12.0, rel=1e-15)
    # bias-corrected r = r1 + (1 + 4 r1)/n = 1/12 + (16/12)/12 = 7/36
    assert bias_corrected_lag1(1.0 / 12.0, 12) == pytest.approx(7.0 / 36.0, rel=1e-15)
    n_eff = 12.0 * (29.0 / 36.0) / (43.0 / 36.0)                   # 348/43 = 8.09
    d = describe(x)
    assert d["lag1_autocorrelation"] == pytest.approx(1.0 / 12.0, rel=1e-15)      # reported raw
    assert d["n_effective"] == pytest.approx(n_eff, rel=1e-14)
    std = math.sqrt(12.0 / 11.0)
    nu = n_eff - 1.0                                                 # 305/43 = 7.09, between 7 and 8
    t = t_quantile_975(7) + (t_quantile_975(8) - t_quantile_975(7)) * (1 / 7 - 1 / nu) / (1 / 7 - 1 / 8)
    half = t * std / math.sqrt(n_eff)
    assert d["ci95"] == pytest.approx([-half, half], rel=1e-13)
    assert standard_error(x) == pytest.approx(std / math.sqrt(n_eff), rel=1e-14)
    # the plain t-interval would have been narrower
    assert half > t_quantile_975(11) * std / math.sqrt(12.0)


def test_negative_autocorrelation_does_not_narrow_the_interval():
    x = np.array([1.0, -1.0] * 6)                                    # r1 = -11/12
    assert lag1_autocorrelation(x) == pytest.approx(-11.0 / 12.0)
    d = describe(x)
    assert d["n_effective"] == 12.0
    std = math.sqrt(12.0 / 11.0)
    assert d["ci95"][1] == pytest.approx(t_quantile_975(11) * std / math.sqrt(12.0), rel=1e-14)


def test_too_few_values_or_no_spread_give_the_plain_interval():
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0])        # a trend, but only 9 values
    assert x.size < SERIAL_MIN_N
    d = describe(x)
    assert d["lag1_autocorrelation"] is None and d["n_effective"] == 9.0
    assert d["ci95"][1] - 5.0 == pytest.approx(t_quantile_975(8) * d["std"] / 3.0, rel=1e-14)
    flat = describe(np.full(20, 3.0))
    assert flat["lag1_autocorrelation"] is None and flat["ci95"] == [3.0, 3.0]
    # a strong trend over enough cycles: far fewer independent cycles, never below 2
    trend = describe(np.arange(40.0))
    assert trend["lag1_autocorrelation"] > 0.9 and 2.0 <= trend["n_effective"] < 2.5
    assert effective_n(40, 0.999) == 2.0 and effective_n(40, None) == 40.0 and effective_n(40, -0.3) == 40.0


def test_coverage_of_correlated_cycles():
    # AR(1) with phi = 0.5: the variance of the mean is (1 + phi)/(1 - phi) = 3 times the iid value, so
    # the plain t-interval covers the true mean only ~74 % of the time
    rng = np.random.default_rng(20261213)
    series = _ar1(rng, 60, 0.5, 2000)
    plain = np.mean([abs(x.mean()) <= t_quantile_975(59) * x.std(ddof=1) / math.sqrt(60) for x in series])
    corrected = np.mean([_covers(describe(x)) for x in series])
    assert plain < 0.82
    assert 0.90 <= corrected <= 0.98


def test_coverage_of_independent_cycles_stays_at_95_percent():
    rng = np.random.default_rng(7)
    series = rng.standard_normal((2000, 50))
    corrected = np.mean([_covers(describe(x)) for x in series])
    assert 0.93 <= corrected <= 0.975
    # on independent cycles the correction widens the interval only where r1 comes out positive by chance
    widen = np.mean([describe(x)["n_effective"] for x in series]) / 50.0
    assert widen > 0.85


def test_coverage_of_short_correlated_series():
    # The lag-1 autocorrelation of a short series is biased low, E[r1] ≈ φ − (1 + 4φ)/n (the Kendall /
    # Marriott & Pope least-squares bias (1 + 3φ)/n with this estimator's full-n denominator;
    # scripts/ci_coverage.py --bias checks it).
    # Uncorrected, it undercounts the correlation and the interval covers only ~0.88 (φ = 0.5, 12 cycles)
    # and ~0.90 (φ = 0.7, 40 cycles) of the time; with the correction ~0.91 and ~0.93 (4,000-series grid
    # in the README); on these seeds 0.869 / 0.894 before, 0.908 / 0.927 after, the thresholds halfway.
    # Independent cycles must not be pushed into gross over-coverage by it.
    rng = np.random.default_rng(20260412)
    short = _ar1(rng, 12, 0.5, 2000)
    assert np.mean([_covers(describe(x)) for x in short]) >= 0.89
    longer = _ar1(rng, 40, 0.7, 2000)
    assert np.mean([_covers(describe(x)) for x in longer]) >= 0.91
    iid = rng.standard_normal((2000, 12))
    assert 0.94 <= np.mean([_covers(describe(x)) for x in iid]) <= 0.985


def test_the_fractional_t_quantile_is_exact_at_integers_and_conservative_between():
    # scipy.stats.t.ppf(0.975, nu) for these fractional nu (scipy 1.16): 6.0167, 3.5747, 2.3451, 2.0827
    exact = {1.5: 6.016689, 2.5: 3.574722, 7.3: 2.345097, 20.5: 2.082700}
    for nu, t in exact.items():
        q = t_quantile_975_fractional(nu)
        assert t <= q <= 1.2 * t, (nu, q)
    for nu in (1, 2, 3, 10, 50):
        assert t_quantile_975_fractional(float(nu)) == t_quantile_975(nu)
    grid = np.linspace(1.0, 30.0, 2901)
    q = np.array([t_quantile_975_fractional(nu) for nu in grid])
    assert np.all(np.diff(q) < 0)                                            # decreasing
    for k in range(2, 30):                                                   # continuous at the integers
        assert t_quantile_975_fractional(k - 1e-9) == pytest.approx(t_quantile_975(k), rel=1e-6)
    # the docstring's figures: at most 19 % above the exact quantile (18.7 % near nu = 1.41; it said 18 %)
    from scipy.stats import t as student

    fine = np.linspace(1.0, 3.0, 2001)
    over = np.array([t_quantile_975_fractional(nu) for nu in fine]) / student.ppf(0.975, fine) - 1.0
    assert 0.185 < over.max() < 0.19 and abs(fine[over.argmax()] - 1.41) < 0.01 and over.min() >= -1e-9
    assert t_quantile_975_fractional(7.3) / student.ppf(0.975, 7.3) - 1.0 < 2e-4


def test_the_interval_does_not_jump_when_n_eff_crosses_an_integer():
    # with nu = floor(n_eff) - 1 the half-width jumped x3 as n_eff fell from 3.0002 to 2.9999 (audit):
    # two series of one spread whose n_eff lie either side of 3 now get nearly the same interval
    x = np.array([0.0, 1.0, 2.0, 1.0, 2.0, 3.0, 2.0, 1.0, 0.0, 1.0, 0.0, 1.0])
    d = describe(x)
    assert 3.0 < d["n_effective"] < 4.0                                      # 3.36: nu = 2.36, not 2
    half = (d["ci95"][1] - d["ci95"][0]) / 2.0
    factor = half * math.sqrt(d["n_effective"]) / d["std"]
    assert factor == pytest.approx(t_quantile_975_fractional(d["n_effective"] - 1.0), rel=1e-14)
    below = t_quantile_975_fractional(2.9999 - 1.0) / math.sqrt(2.9999)
    above = t_quantile_975_fractional(3.0002 - 1.0) / math.sqrt(3.0002)
    assert below / above == pytest.approx(1.0, abs=1e-3)


def test_equal_values_have_no_autocorrelation():
    # the mean of [0.1] * 50 differs from 0.1 by rounding: r1 was 0.98 and n_eff 2 (audit)
    d = describe([0.1] * 50)
    assert d["lag1_autocorrelation"] is None and d["n_effective"] == 50.0
    assert d["ci95"][1] - d["ci95"][0] == pytest.approx(0.0, abs=1e-15)


@pytest.mark.parametrize("values", [[], [math.nan, math.inf]])
def test_no_values_give_null_not_zero(values):
    """A simulation whose spool never reached a stop read "valve_impact_velocity_m_s": {"mean": 0.0,
    "n": 0} in summary.json, a plausible value to a script (session 18's review)."""
    import jsonschema

    from pipeline._resources import load_schema
    from pipeline.stats import stat_mean

    s = describe(values)
    assert s["n"] == 0 and s["ci95"] is None
    assert s["mean"] is None and s["std"] is None and s["min"] is None and s["max"] is None
    assert math.isnan(stat_mean(s))
    schema = load_schema("summary")
    jsonschema.validate(s, {"$defs": schema["$defs"], "$ref": "#/$defs/stat"})


def test_a_chamber_without_cavitation_values_draws_no_bar():
    """A null mean (no values) in the cavitation summary must not break the report's figure."""
    from types import SimpleNamespace

    from pipeline.report.figures import cavitation

    cav = {"threshold_pa": -9e4, "front_ms_per_cycle": describe([0.5, 0.7, 0.6]), "rear_ms_per_cycle": describe([])}
    fig = cavitation(SimpleNamespace(summary={"cavitation": cav}), None, synthetic="")
    heights = [b.get_height() for b in fig.figure.axes[0].patches]
    assert heights[0] == pytest.approx(0.6) and math.isnan(heights[1])
