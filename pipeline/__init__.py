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
