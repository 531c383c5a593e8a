"""drillproc: percussion testing of hydraulic rock drills.

Ingest LMS/Simcenter SCADAS exports into one canonical recording, find the
striking points, reconstruct the piston velocity (Ma et al. 2019, eq. 11 and
eq. 27), and compare with a reference simulator of the percussion unit.
"""

from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("drillproc")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0+unknown"

from .params import DrillParams, load_params  # noqa: E402
from .recording import ChannelInfo, Recording  # noqa: E402
from .io import read, supported_formats  # noqa: E402

__all__ = ["__version__", "ChannelInfo", "DrillParams", "Recording", "load_params", "read",
           "supported_formats"]

#: Subpackages reachable as attributes after ``import pipeline`` (``pipeline.analysis.analyse``, as the
#: README writes them), imported on first use so that ``import pipeline`` stays light (PEP 562).
_SUBMODULES = ("analysis", "campaign", "demo", "errors", "ingest", "io", "params", "recording", "report", "sim",
               "stats", "units")


def __getattr__(name):
    if name in _SUBMODULES:
        import importlib

        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'pipeline' has no attribute '{name}'")


def __dir__():
    return sorted(set(globals()) | set(_SUBMODULES))
