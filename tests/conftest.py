import numpy as np
import pytest


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(scope="module")
def params():
    """The shipped drill parameters (Table 1 and the calibrated values)."""
    from pipeline import load_params

    return load_params()


@pytest.fixture(scope="module")
def constructed(params):
    """Six constructed cycles (eq. 11 moves the piston along a known path), 5 % spread, 0.1 MPa noise."""
    from pipeline.analysis.synthetic import constructed_recording
    from pipeline.analysis.velocity import PistonModel

    return constructed_recording(PistonModel.from_params(params), n_cycles=6, variation=0.05, noise_pa=1e5, seed=2)


@pytest.fixture(scope="module")
def audit():
    """scripts/whatif_audit.py loaded as a module (a script, not part of the package)."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "scripts" / "whatif_audit.py"
    spec = importlib.util.spec_from_file_location("whatif_audit", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod
