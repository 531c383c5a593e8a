"""Reference simulator of the percussion unit (Ma et al. 2019, eqs. 1-26).

``simulate(params, duration, ...) -> SimulationResult`` runs the model;
``sweep(...)`` runs several parameter sets on a process pool. The model
(:mod:`.model`), the integrators (:mod:`.integrator`), the per-cycle analysis
(:mod:`.cycles`) and the strike's stress-wave model (:mod:`.stress_wave`) are
separate modules. Imports are lazy so that ``pipeline.sim.stress_wave`` does
not pull in numba.
"""

from __future__ import annotations

__all__ = ["simulate", "SimulationResult", "sweep", "SweepResult"]


def __getattr__(name):
    if name in ("simulate", "SimulationResult"):
        from . import simulate as _s
        return getattr(_s, name)
    if name in ("sweep", "SweepResult"):
        from . import sweep as _w
        return getattr(_w, name)
    raise AttributeError(name)
