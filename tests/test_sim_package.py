"""The lazy public names of pipeline.sim."""

import subprocess
import sys


def test_public_names_import_without_recursion():
    code = ("from pipeline.sim import simulate, sweep, SimulationResult; "
            "import inspect; assert inspect.isfunction(simulate) and inspect.isfunction(sweep); "
            "from pipeline.sim.simulate import simulate as f; assert f is simulate")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_stress_wave_does_not_import_numba():
    code = "import sys, pipeline.sim.stress_wave; assert 'numba' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_public_names_are_the_functions_whatever_was_imported_first():
    # the submodules first (as pipeline.sim.sweep and the tests import them), then the package names
    code = ("import inspect, pipeline.sim.simulate, pipeline.sim.sweep; "
            "from pipeline.sim import simulate, sweep; "
            "assert inspect.isfunction(simulate) and inspect.isfunction(sweep), (simulate, sweep); "
            "import pipeline.sim as ps; assert ps.simulate is simulate; "
            "from pipeline.sim.simulate import SimulationResult, resolve_params")
    subprocess.run([sys.executable, "-c", code], check=True)
