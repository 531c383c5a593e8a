"""Per-cycle statistics: mean, sample standard deviation, Student-t 95 % interval of the mean.

The one implementation of the summary schema's ``stat`` object, used by ``drillproc analyse``
and by the simulator's summary alike.

The values are successive cycles of one recording, and successive cycles are not independent: the
accumulator, the supply and the rock carry a slow variation from one cycle into the next (the
bundled sample's periods have a lag-1 autocorrelation of about 0.5). The plain t-interval assumes
independent values and is then too narrow. The interval here uses the effective number of
independent cycles of a first-order autoregressive series,
n_eff = n (1 − r) / (1 + r) (Bayley & Hammersley 1946; Wilks, *Statistical Methods in the
Atmospheric Sciences*, 3rd ed., eq. 5.12), with r the lag-1 autocorrelation r₁ estimated from the
values and corrected for its small-sample bias, r = r₁ + (1 + 4 r₁)/n (:func:`bias_corrected_lag1`).
Uncorrected, the estimate undercounts the correlation of short series and the interval is too
narrow: on AR(1) series with ρ = 0.5 it covered the true mean 0.88 of the time at n = 12 and 0.92 at
n = 40, corrected 0.91 and 0.94 (``scripts/ci_coverage.py``; the README has the whole grid). A
negative r is not used to narrow the interval.
"""

from __future__ import annotations

import functools
import math

import numpy as np

#: Fewest values for which the lag-1 autocorrelation is estimated and used. Its sampling spread is
#: about 1/√n, so with fewer values it is as large as the effect it would correct; the interval is
#: then the plain t-interval.
SERIAL_MIN_N = 10


def lag1_autocorrelation(values) -> float | None:
    """Lag-1 autocorrelation r₁ = Σ (x_i − x̄)(x_{i+1} − x̄) / Σ (x_i − x̄)² of the finite values, in order.

    None with fewer than :data:`SERIAL_MIN_N` values or no spread.

    Parameters
    ----------
    values : array_like, shape (n,)
        One value per cycle, in cycle order; non-finite values are left out.

    Returns
    -------
    float or None
        r₁, dimensionless.
    """
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size < SERIAL_MIN_N:
        return None
    if not np.ptp(v) > 0.0:            # equal values: the mean's rounding error is no correlation
        return None
    d = v - v.mean()
    ss = float(np.dot(d, d))
    if not ss > 0.0:
        return None
    return float(np.dot(d[1:], d[:-1]) / ss)


def bias_corrected_lag1(r1: float | None, n: int) -> float | None:
    """The lag-1 autocorrelation corrected for its small-sample bias, r₁ + (1 + 4 r₁)/n.

    On a first-order autoregressive series of ``n`` values with coefficient ρ and unknown mean, the
    least-squares estimate of ρ (sums over the n − 1 pairs) has E ≈ ρ − (1 + 3ρ)/n (Kendall 1954,
    *Biometrika* 41, 403–404; Marriott & Pope 1954, *Biometrika* 41, 390–402).
    :func:`lag1_autocorrelation` divides by the sum of squares over all n values, about (1 − 1/n)
    times the least-squares denominator, so E[r₁] ≈ ρ − (1 + 4ρ)/n, and r₁ + (1 + 4 r₁)/n inverts
    that to first order. Monte Carlo agrees (``scripts/ci_coverage.py --bias``, 20,000 series per
    cell): for ρ = 0.5, n = 60 the mean r₁ is 0.449, against 0.450 from (1 + 4ρ)/n and 0.458 from
    (1 + 3ρ)/n; for ρ = 0, n = 12, −0.083 against −1/n. None when ``r1`` is None. Not clipped: 1 or
    more (a strong trend) gives the floor of :func:`effective_n`.

    Parameters
    ----------
    r1 : float or None
        Lag-1 autocorrelation from :func:`lag1_autocorrelation`.
    n : int
        Number of values it was estimated from.

    Returns
    -------
    float or None
        The corrected r, dimensionless (may exceed 1).
    """
    if r1 is None:
        return None
    return float(r1 + (1.0 + 4.0 * r1) / n)


def effective_n(n: int, r1: float | None) -> float:
    """Effective number of independent values of ``n`` serially correlated ones, n (1 − r₁)/(1 + r₁).

    ``n`` itself when r₁ is None or not positive; never below 2 (one degree of freedom). The formula
    alone: :func:`describe` passes the bias-corrected r₁ (:func:`bias_corrected_lag1`).

    Parameters
    ----------
    n : int
        Number of values.
    r1 : float or None
        Their lag-1 autocorrelation (bias-corrected, as :func:`describe` passes it).

    Returns
    -------
    float
        n_eff, at most ``n``; at least 2 when ``n`` >= 2 and r₁ > 0.
    """
    if r1 is None or r1 <= 0.0 or n < 2:
        return float(n)
    return float(min(n, max(2.0, n * (1.0 - r1) / (1.0 + r1))))


def describe(values) -> dict:
    """``{mean, std, ci95: [lo, hi], n, min, max, lag1_autocorrelation, n_effective}`` of the finite values.

    ``values`` are in cycle order (the schema's ``stat``). The interval is
    mean ± t(0.975, ν)·std/√n_eff with n_eff = :func:`effective_n` of the bias-corrected lag-1
    autocorrelation r = r₁ + (1 + 4 r₁)/n (:func:`bias_corrected_lag1`) and ν = n_eff − 1 (a
    fractional ν through :func:`t_quantile_975_fractional`, so the interval does not jump when n_eff
    crosses an integer); for independent values (r ≤ 0, or fewer than :data:`SERIAL_MIN_N` values)
    that is the Student-t interval mean ± t(0.975, n−1)·std/√n. With one value there is no spread to
    estimate from: the standard deviation is reported as 0 and the interval as None (JSON null), not
    as a zero-width interval that would claim certainty. Values all equal (a deterministic
    simulation can give them) have a spread, 0, and a zero-width interval; no autocorrelation.

    Parameters
    ----------
    values : array_like, shape (n,)
        One value per cycle, in cycle order, in SI units; non-finite values are left out.

    Returns
    -------
    dict
        ``mean``, ``std`` (sample, ddof = 1), ``ci95`` ([lo, hi] or None), ``n``, ``min``, ``max``
        in the unit of ``values``; ``lag1_autocorrelation`` (the raw estimate r₁, not bias-corrected,
        or None) and ``n_effective`` (from the corrected r).
    """
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    n = int(v.size)
    if n == 0:
        # null, not 0.0: a simulation whose spool never reached a stop reported a valve impact velocity
        # of "mean": 0.0 m/s, which a script reads as a measured value (sweep.csv had NaN)
        return {"mean": None, "std": None, "ci95": None, "n": 0, "min": None, "max": None,
                "lag1_autocorrelation": None, "n_effective": 0.0}
    mean = float(v.mean())
    std = float(v.std(ddof=1)) if n > 1 else 0.0
    r1 = lag1_autocorrelation(v)
    n_eff = effective_n(n, bias_corrected_lag1(r1, n))
    if n > 1:
        half = float(t_quantile_975_fractional(n_eff - 1.0) * std / math.sqrt(n_eff))
        ci = [mean - half, mean + half]
    else:
        ci = None
    return {"mean": mean, "std": std, "ci95": ci, "n": n,
            "min": float(v.min()), "max": float(v.max()),
            "lag1_autocorrelation": r1, "n_effective": n_eff}


def standard_error(values) -> float:
    """Standard error of the mean of the finite values in cycle order, std/√n_eff (0 for fewer than two).

    n_eff is :func:`effective_n` of their bias-corrected lag-1 autocorrelation, as in :func:`describe`.

    Parameters
    ----------
    values : array_like, shape (n,)
        One value per cycle, in cycle order; non-finite values are left out.

    Returns
    -------
    float
        In the unit of ``values``.
    """
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size < 2:
        return 0.0
    r = bias_corrected_lag1(lag1_autocorrelation(v), v.size)
    return float(v.std(ddof=1) / math.sqrt(effective_n(v.size, r)))


def _t_two_sided(t: float, nu: int) -> float:
    """P(|T| < t) for Student's t with integer ``nu`` degrees of freedom, in closed form.

    With θ = atan(t/√ν) (Abramowitz & Stegun 26.7.3-4): for odd ν,
    (2/π)(θ + sinθ·cosθ·(1 + 2/3·cos²θ + 2·4/(3·5)·cos⁴θ + … + cos^{ν−3}θ term)), for even ν,
    sinθ·(1 + 1/2·cos²θ + 1·3/(2·4)·cos⁴θ + … + cos^{ν−2}θ term).
    """
    theta = math.atan(t / math.sqrt(nu))
    c2 = math.cos(theta) ** 2
    if nu % 2:
        if nu == 1:
            return 2.0 * theta / math.pi
        k = np.arange(1, (nu - 1) // 2)                     # terms 2·4…(2k) / (3·5…(2k+1))
        series = 1.0 + float(np.sum(np.cumprod(2.0 * k / (2.0 * k + 1.0) * c2))) if k.size else 1.0
        return 2.0 / math.pi * (theta + math.sin(theta) * math.cos(theta) * series)
    k = np.arange(1, nu // 2)                                # terms 1·3…(2k−1) / (2·4…(2k))
    series = 1.0 + float(np.sum(np.cumprod((2.0 * k - 1.0) / (2.0 * k) * c2))) if k.size else 1.0
    return math.sin(theta) * series


def t_quantile_975_fractional(nu: float) -> float:
    """97.5 % quantile of Student's t for a real ``nu`` >= 1, interpolated in 1/ν between integers.

    Exact at integer ν (:func:`t_quantile_975`); between them linear in 1/ν, the variable in which
    the quantile is nearly linear (t ≈ z + (z³ + z)/(4ν)): continuous, decreasing, and above the
    exact value of the fractional ν by at most 19 % (18.7 % near ν = 1.41; at ν = 1.5: 7.10 against
    6.02; 0.012 % at ν = 7.3), i.e. on the conservative side.

    Parameters
    ----------
    nu : float
        Degrees of freedom; values below 1 are taken as 1.

    Returns
    -------
    float
    """
    nu = max(1.0, float(nu))
    k = math.floor(nu)
    if nu == k:
        return t_quantile_975(int(k))
    lo, hi = t_quantile_975(int(k)), t_quantile_975(int(k) + 1)
    return lo + (hi - lo) * (1.0 / k - 1.0 / nu) / (1.0 / k - 1.0 / (k + 1))


@functools.lru_cache(maxsize=None)
def t_quantile_975(nu: int) -> float:
    """97.5 % quantile of Student's t with ``nu`` >= 1 degrees of freedom (two-sided 95 %).

    Bisection on the closed-form distribution (:func:`_t_two_sided`) to full double precision:
    12.7062047 for ν = 1, 3.18244631 for ν = 3, → 1.95996398 for large ν. (scipy.special.stdtrit
    gives the same; this avoids its ~0.15 s import on the command line.) Cached: a recording's
    statistics ask for the same few ν again and again.

    Parameters
    ----------
    nu : int
        Degrees of freedom (converted with ``int``).

    Returns
    -------
    float

    Raises
    ------
    ValueError
        ``nu`` < 1.
    """
    nu = int(nu)
    if nu < 1:
        raise ValueError("degrees of freedom must be >= 1")
    lo, hi = 1.959963984540054, 12.706204736174707        # the ν → ∞ and ν = 1 quantiles
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if _t_two_sided(mid, nu) < 0.95:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def stat_mean(stat) -> float:
    """The mean of a schema ``stat`` object, NaN when it is missing or has no values (n = 0).

    Parameters
    ----------
    stat : dict
        A ``stat`` object (:func:`describe`); anything else gives NaN.

    Returns
    -------
    float
        Its ``mean``, in its unit.
    """
    if not isinstance(stat, dict) or stat.get("n", 1) == 0 or stat.get("mean") is None:
        return math.nan
    return float(stat.get("mean", math.nan))
