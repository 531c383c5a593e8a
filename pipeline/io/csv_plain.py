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


def sniff(path) -> bool:
    """Delimited numeric text without a header block (the names row, if any, comes first)."""
    try:
        return not text._is_uff(path) and not text.analyse(path).has_header_block
    except (FormatError, OSError, ValueError):
        return False


def open_source(path, **options):
    return text.open_source(path, format_name=NAME, **options)


def read(path, **options):
    """Read a plain CSV into a :class:`~pipeline.recording.Recording`."""
    return _common.read_source(open_source(path), **options)
