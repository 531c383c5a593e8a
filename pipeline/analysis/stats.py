"""Per-cycle statistics: mean, sample standard deviation, Student-t 95 % interval of the mean."""

from __future__ import annotations

import math

import numpy as np
from scipy.special import stdtrit


def describe(values) -> dict:
    """``{mean, std, ci95: [lo, hi], n, min, max}`` of the finite values (schema ``stat``).

    The interval is mean ± t(0.975, n−1)·std/√n. With one value the standard
    deviation is 0 and the interval collapses to the value (there is no spread
    to estimate from); ``n`` says so.
    """
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    n = int(v.size)
    if n == 0:
        return {"mean": 0.0, "std": 0.0, "ci95": [0.0, 0.0], "n": 0, "min": 0.0, "max": 0.0}
    mean = float(v.mean())
    std = float(v.std(ddof=1)) if n > 1 else 0.0
    half = float(stdtrit(n - 1, 0.975) * std / math.sqrt(n)) if n > 1 else 0.0
    return {"mean": mean, "std": std, "ci95": [mean - half, mean + half], "n": n,
            "min": float(v.min()), "max": float(v.max())}


def standard_error(values) -> float:
    """std/√n of the finite values (0 for fewer than two)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else 0.0
