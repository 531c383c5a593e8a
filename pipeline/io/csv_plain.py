"""Reader for plain delimited text (CSV): the first line is the column-name row.

Units come from a units row under the names or from the names themselves
(``p_rear [bar]``, ``P2 (MPa)``). The parser is the one of :mod:`pipeline.io.text`;
this module only registers it under the name ``csv`` with its own detector.
"""

from __future__ import annotations

from ..errors import FormatError
from . import _common, text

NAME = "csv"
DESCRIPTION = "plain CSV / delimited text starting with a column-name row"


def sniff(path, drop=()) -> bool:
    """Delimited numeric text without a header block (the names row, if any, comes first).

    Parameters
    ----------
    path : str or Path
        The file to probe.
    drop : iterable of str, optional
        Columns left out (:func:`pipeline.io.text.analyse`): a file that reads only without them.

    Returns
    -------
    bool
        True for delimited text that :mod:`pipeline.io.text` parses without a header block and
        that is not a UFF file; False otherwise (also for an unreadable file).
    """
    try:
        return not text._is_uff(path) and not text.analyse(path, drop).has_header_block
    except (FormatError, OSError, ValueError):
        return False


def open_source(path, **options):
    """Describe a plain CSV as a :class:`~pipeline.io._common.Source` (see :func:`pipeline.io.text.open_source`).

    Parameters
    ----------
    path : str or Path
        The CSV file.
    **options
        Passed to :func:`pipeline.io.text.open_source`.

    Returns
    -------
    Source
        Columns, rate evidence, header and a block generator, with format name ``"csv"``.
    """
    return text.open_source(path, format_name=NAME, **options)


def read(path, **options):
    """Read a plain CSV into a :class:`~pipeline.recording.Recording`.

    Parameters
    ----------
    path : str or Path
        The CSV file (gzip/bz2/xz/zip compressed is read transparently).
    **options
        ``channel_map``, ``units``, ``fs`` (Hz), ``allow_gaps``, ``ambiguous``, ``ambient``
        (Pa absolute): see :func:`pipeline.io._common.read_source`.

    Returns
    -------
    Recording
        In memory, pressures in gauge Pa.

    Raises
    ------
    FormatError, DataError, ChannelError, UnitError
        The file cannot be parsed, has no usable rate, gaps, or an ambiguous channel or unknown unit.
    """
    return _common.read_source(open_source(path, drop=options.get("drop")), **options)
