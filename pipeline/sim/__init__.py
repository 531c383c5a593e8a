"""Reference simulator of the percussion unit (Ma et al. 2019, eqs. 1-26).

``simulate(params, duration, ...) -> SimulationResult`` runs the model;
``sweep(...)`` runs several parameter sets on a process pool. The model
(:mod:`.model`), the integrators (:mod:`.integrator`), the per-cycle analysis
(:mod:`.cycles`) and the strike's stress-wave model (:mod:`.stress_wave`) are
separate modules. Imports are lazy so that ``pipeline.sim.stress_wave`` does
not pull in numba.
"""

from __future__ import annotations

import sys
import types

__all__ = ["simulate", "SimulationResult", "sweep", "SweepResult"]


class _Package(types.ModuleType):
    """The package module: its ``simulate`` and ``sweep`` stay the functions.

    Importing the submodule ``pipeline.sim.simulate`` (or ``.sweep``) makes the import system set
    the package attribute of that name to the submodule. Had that happened before
    ``from pipeline.sim import simulate``, the caller got the module, and calling it failed
    ("'module' object is not callable"), depending only on what had been imported earlier.
    """

    def __setattr__(self, name, value):
        if name in ("simulate", "sweep") and isinstance(value, types.ModuleType):
            value = getattr(value, name)
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


def __getattr__(name):
    # The function ``simulate`` shares its name with the submodule ``simulate``: import the
    # submodule through importlib (``from . import simulate`` would recurse into this hook), then
    # bind the public names here so that the package attribute is the function, not the module.
    import importlib

    if name in ("simulate", "SimulationResult"):
        module = importlib.import_module(".simulate", __name__)
    elif name in ("sweep", "SweepResult"):
        module = importlib.import_module(".sweep", __name__)
    else:
        raise AttributeError(name)
    for public in ("simulate", "SimulationResult") if module.__name__.endswith(".simulate") else ("sweep", "SweepResult"):
        globals()[public] = getattr(module, public)
    return globals()[name]
