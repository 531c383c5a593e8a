"""Per-cycle statistics: mean, sample standard deviation, Student-t 95 % interval of the mean.

The one implementation of the summary schema's ``stat`` object, used by ``drillproc analyse``
and by the simulator's summary alike.
"""

from __future__ import annotations

import math

import numpy as np


def describe(values) -> dict:
    """``{mean, std, ci95: [lo, hi], n, min, max}`` of the finite values (schema ``stat``).

    The interval is mean ± t(0.975, n−1)·std/√n. With one value there is no spread
    to estimate from: the standard deviation is reported as 0 and the interval as
    None (JSON null), not as a zero-width interval that would claim certainty.
    """
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    n = int(v.size)
    if n == 0:
        return {"mean": 0.0, "std": 0.0, "ci95": None, "n": 0, "min": 0.0, "max": 0.0}
    mean = float(v.mean())
    std = float(v.std(ddof=1)) if n > 1 else 0.0
    if n > 1:
        half = float(t_quantile_975(n - 1) * std / math.sqrt(n))
        ci = [mean - half, mean + half]
    else:
        ci = None
    return {"mean": mean, "std": std, "ci95": ci, "n": n,
            "min": float(v.min()), "max": float(v.max())}


def standard_error(values) -> float:
    """std/√n of the finite values (0 for fewer than two)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else 0.0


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


def t_quantile_975(nu: int) -> float:
    """97.5 % quantile of Student's t with ``nu`` >= 1 degrees of freedom (two-sided 95 %).

    Bisection on the closed-form distribution (:func:`_t_two_sided`) to full double precision:
    12.7062047 for ν = 1, 3.18244631 for ν = 3, → 1.95996398 for large ν. (scipy.special.stdtrit
    gives the same; this avoids its ~0.15 s import on the command line.)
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
    """The mean of a schema ``stat`` object, NaN when it is missing or has no values (n = 0)."""
    if not isinstance(stat, dict) or stat.get("n", 1) == 0:
        return math.nan
    return float(stat.get("mean", math.nan))
