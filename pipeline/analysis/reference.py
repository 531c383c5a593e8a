"""A naive reference for the velocity reconstruction: one ``solve_ivp`` + ``brentq`` per cycle.

This is the textbook implementation of eq. 11 with eq. 27 that
:func:`~pipeline.analysis.velocity.reconstruct_velocity` replaces. It is kept
for cross-checking (tests) and as the baseline of ``benchmarks/bench_analyse.py``;
it is far too slow for long recordings (a Python ODE solve per trial rebound
velocity per cycle) and its Coulomb term is a plain ``sign`` (no stick), which
an adaptive step-size control tolerates only because the piston passes through
v = 0 quickly in a normal cycle.
"""

from __future__ import annotations

import numpy as np
from scipy import integrate, optimize

from .velocity import PistonModel


def reference_cycle(p1, p2, fs: float, model: PistonModel, rtol: float = 1e-9):
    """(rebound velocity, impact velocity) of one cycle ``p1[0..n]``, ``p2[0..n]`` (strike to strike)."""
    p1 = np.asarray(p1, dtype=float)
    p2 = np.asarray(p2, dtype=float)
    n = p1.size - 1
    T = n / fs
    t_grid = np.arange(n + 1) / fs
    force = model.A1 * p1 - model.A2 * p2
    friction = model.seal_friction(p1, p2)

    def rhs(t, y):
        f = np.interp(t, t_grid, force)
        ff = np.interp(t, t_grid, friction)
        return [y[1], (f - model.K_p * y[1] - ff * np.sign(y[1])) / model.m_p]   # eq. 11

    def run(v0):
        return integrate.solve_ivp(rhs, (0.0, T), [0.0, v0], method="RK45", rtol=rtol, atol=1e-12,
                                   max_step=50.0 / fs)

    def closure(v0):                                                              # eq. 27
        return run(v0).y[0, -1]

    v0 = optimize.brentq(closure, 0.0, 30.0, xtol=1e-10)
    return v0, -run(v0).y[1, -1]


def reference_reconstruct(p1, p2, strikes, fs: float, model: PistonModel, cycles=None):
    """Per-cycle reference solution; arrays of rebound and impact velocity, m/s."""
    strikes = np.asarray(strikes, dtype=np.int64)
    cycles = np.arange(len(strikes) - 1) if cycles is None else np.asarray(cycles)
    reb, imp = np.full(len(cycles), np.nan), np.full(len(cycles), np.nan)
    for j, i in enumerate(cycles):
        a, b = strikes[i], strikes[i + 1] + 1
        try:
            reb[j], imp[j] = reference_cycle(p1[a:b], p2[a:b], fs, model)
        except ValueError:          # brentq: no sign change in the bracket
            pass
    return reb, imp
