"""Reader registry: one module per format, each with ``sniff(path)`` and ``read(path, **options)``.

Adding a format is one new module and one line in :data:`READERS`.
:func:`read` probes the readers in order unless ``format`` is given.
"""

from __future__ import annotations

import importlib
from pathlib import Path

from ..errors import FormatError

#: format name -> module (relative to this package). Order is the probing order:
#: the most specific content signatures first.
READERS = {
    "drillproc-h5": ".canonical",
    "mat": ".mat",
    "hdf5-export": ".hdf5_export",
    "uff": ".uff",
    "testlab-text": ".text",
    "csv": ".csv_plain",
}


def _module(name: str):
    return importlib.import_module(READERS[name], __name__)


def supported_formats() -> list[str]:
    return list(READERS)


def detect_format(path) -> str:
    """Return the name of the first reader whose ``sniff`` accepts ``path``."""
    path = Path(path)
    if not path.exists():
        raise FormatError(f"File '{path}' does not exist.")
    if path.is_dir():
        raise FormatError(f"'{path}' is a directory, not a recording file.")
    if path.stat().st_size == 0:
        raise FormatError(f"File '{path}' is empty (0 bytes). Check the export.")
    for name in READERS:
        if _module(name).sniff(path):
            return name
    raise FormatError(f"'{path}' is not in a recognised format. Supported formats: "
                      f"{', '.join(READERS)}. Name one with --format.")


def read(path, format: str | None = None, **options):
    """Read ``path`` into a :class:`~pipeline.recording.Recording`.

    Parameters
    ----------
    path : str or Path
    format : str, optional
        One of :func:`supported_formats`; detected from the content if omitted.
    **options
        Passed to the reader (channel mapping, unit overrides, ``fs`` ...).
    """
    if format is None:
        format = detect_format(path)
    elif format not in READERS:
        raise FormatError(f"Unknown format '{format}'. Supported formats: {', '.join(READERS)}.")
    elif not Path(path).exists():
        raise FormatError(f"File '{path}' does not exist.")
    return _module(format).read(path, **options)
