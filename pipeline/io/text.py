"""Reader for delimited text exports (Testlab / SCADAS style, and plain CSV).

Layout understood, top to bottom:

* an optional header block: key/value lines (``Sampling frequency<TAB>204800 Hz``,
  ``Project: X``, ``Run = 3``, separated by tab, ``=``, ``:``, ``;`` or ``,``)
  and/or a ``BEGIN`` ... ``END`` block with ``RATE =``, ``DELTA =``,
  ``CHANNELNAME = [...]``, ``UNIT = [...]``;
* a channel-name row (optional when the header names the channels), an optional units row;
* numeric rows: delimiter comma, semicolon, tab or whitespace; decimal point or comma.

UTF-8, UTF-8 with BOM or latin-1; CRLF, LF or CR alone (classic Mac OS: read through
a stream that turns each CR into LF, so LF files take no extra step); gzip/bz2/xz/zip-compressed
files are decompressed while streaming. Numeric rows are parsed in blocks by pandas'
C parser; a bad cell is located by re-scanning only the failing block.

This module is the ``testlab-text`` format (a header block precedes the data);
:mod:`pipeline.io.csv_plain` registers the same parser as ``csv`` (the file
starts with the column-name row).
"""

from __future__ import annotations

import functools
import io
import math
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import WORDS, ChannelError, DataError, DrillprocWarning, FormatError, UnitError, worded
from ..units import OTHER_UNITS, PRESSURE_UNITS, is_pressure_unit, normalize_unit, split_name_unit, strip_brackets
from . import _common
from ._common import Block, Column, Source

NAME = "testlab-text"
DESCRIPTION = "Testlab/SCADAS-style text export (header block, channel-name row, numeric rows)"

HEAD_BYTES = 1 << 20
#: Bytes of text parsed per block. Blocks are cut at line ends and each is parsed whole by pandas'
#: C parser (its one-shot path is ~25 % faster than its chunked iterator), two at a time in threads
#: (the tokenizer releases the GIL for part of its work), so memory stays at a few blocks.
CHUNK_BYTES = 16 << 20
NAN_TOKENS = ["NaN", "nan", "NAN", "-nan", "-NaN", "+nan", "1.#QNAN", "-1.#IND", "#N/A", "N/A", "n/a", "#NV", "NA",
              "null", "NULL"]
_WS = "whitespace"
# (comma and decimal comma only where every cell is quoted, '"0","18,211298"': :func:`_all_quoted`)
_CANDIDATES = [("\t", "."), ("\t", ","), (";", "."), (";", ","), (",", "."), (_WS, "."), (_WS, ","), (",", ",")]
#: a line of quoted cells only, separated by commas (one trailing comma allowed)
_QUOTED_ROW = re.compile(r'^\s*"[^"]*"(?:\s*,\s*"[^"]*")*\s*,?\s*$')
#: a quoted number with a decimal comma, between commas ('0,"18,211298",...')
_QUOTED_COMMA = re.compile(r'(?:^|,)\s*"[-+]?\d*,\d+(?:[eE][-+]?\d+)?"\s*(?:,|$)')
_NUM = {".": re.compile(r"^[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?$"),
        ",": re.compile(r"^[-+]?(?:\d+,?\d*|,\d+)(?:[eE][-+]?\d+)?$")}
_NAN_SET = {t.lower() for t in NAN_TOKENS} | {"inf", "-inf", "+inf", "infinity", "-infinity"}
_DELIM_NAMES = {"\t": "tab", ";": "semicolon", ",": "comma", _WS: "whitespace"}


def _split(line: str, delim: str) -> list[str]:
    """The fields of ``line``, blanks and enclosing quotes stripped; a quoted field may hold the delimiter."""
    if delim == _WS:
        return line.split()
    return [f.strip().strip('"').strip() for f in _raw_fields(line, delim)]


def _raw_fields(line: str, delim: str) -> list[str]:
    """The fields of a delimited line as CSV quotes them: ``0,"start, run 7",1.5`` has three.

    A comment cell with the delimiter in it ('"start, run 7"' in a comma CSV) split into two fields: the
    first data row was then no row of numbers of the data's width, so it was taken for the names row and the
    column named 'column 4' (session 21's review). The parser (pandas) reads such fields whole already.
    """
    if '"' not in line:
        return line.split(delim)
    import csv

    return next(csv.reader([line], delimiter=delim, skipinitialspace=True), [""])


def _join_fields(parts: list[str], delim: str) -> str:
    """A delimited line of ``parts`` (:func:`_raw_fields`), a field with the delimiter or a quote in it quoted."""
    return delim.join('"' + p.replace('"', '""') + '"' if delim in p or '"' in p else p for p in parts)


def _is_number(field: str, decimal: str) -> bool:
    return bool(_NUM[decimal].match(field)) or field.lower() in _NAN_SET


def _number_in_either(field: str) -> bool:
    """A number with either decimal mark (where the file's is not known yet)."""
    return _is_number(field, ".") or _is_number(field, ",")


def _mostly_numbers(fields: list[str]) -> bool:
    """At least half of ``fields`` numbers (either decimal mark): a data row, which names no column."""
    return 2 * sum(map(_number_in_either, fields)) >= len(fields)


def _all_quoted(line: str, delim: str, decimal: str) -> bool:
    """Whether ``line`` can be read with ``delim`` and ``decimal``: any pair but comma and decimal comma, which a
    line reads as only where every cell is quoted ('"0","18,211298"', as Excel writes a decimal-comma CSV with
    commas between its cells)."""
    return delim != decimal or bool(_QUOTED_ROW.match(line))


def _numeric_fields(line: str, delim: str, decimal: str) -> int:
    """Number of fields if every field of ``line`` is a number, else 0 (a trailing empty field is allowed)."""
    if not _all_quoted(line, delim, decimal):
        return 0
    fields = _split(line, delim)
    if len(fields) > 1 and fields[-1] == "" and delim != _WS:
        fields = fields[:-1]
    if not fields or not all(_is_number(f, decimal) for f in fields):
        return 0
    return len(fields)


def _numeric_or_empty_fields(line: str, delim: str, decimal: str) -> int:
    """Number of fields if every field of ``line`` that is not empty is a number (and more than half are
    not empty), else 0: a data row with empty cells (a mostly empty 'Marker' column)."""
    if not _all_quoted(line, delim, decimal):
        return 0
    fields = _split(line, delim)
    present = [f for f in fields if f != ""]
    if 2 * len(present) <= len(fields) or not all(_is_number(f, decimal) for f in present):
        return 0                               # (a header line of empty cells and one number is no row)
    return len(fields)


def _unit_like(field: str) -> bool:
    f = strip_brackets(field)
    if f == "":
        return True
    return _common.is_known_unit(f)


def _header_fields(line: str, delim: str, n_cols: int) -> list[str]:
    """The fields of a names or units row (a trailing delimiter tolerated; an empty last field is kept when
    the data have as many columns: a column without a name or unit)."""
    fields = _split(line, delim)
    if len(fields) > 1 and fields[-1] == "" and delim != _WS and len(fields) != n_cols:
        fields = fields[:-1]
    return fields


def _strict_unit(field: str) -> bool:
    """A non-empty field that is a known unit (pressure, time or another physical unit)."""
    return bool(strip_brackets(field)) and _unit_like(field)


def _name_like(field: str) -> bool:
    """A field that reads as a column name: a time name, a P1-P4 name or a label with a unit (``p [bar]``)."""
    if not field.strip() or _unit_like(field):
        return False
    col = Column.from_label(field)
    key = _common.norm_key(col.name)
    return (key in _common.TIME_NAMES or key.startswith("time") or _common.auto_target(col.name) is not None
            or col.unit is not None)


def _pressure_units_row(fields: list[str]) -> bool:
    """Every non-empty field a known unit (at least two, one of them a pressure unit): a units row."""
    units = [f for f in fields if f.strip()]
    return len(units) >= 2 and all(_strict_unit(f) for f in units) and any(is_pressure_unit(f) for f in units)


#: Data rows :func:`_numberless_column` looks at.
NUMBERLESS_ROWS = 200


def _numberless_column(lines: list[str], start: int, delim: str, names: list[str] | None = None):
    """Name a column that holds no number in the data rows from ``start`` (text such as 'OK', or nothing), or None.

    A status or marker column beside the samples: the data block then reads as fewer columns than
    its names row names, or as no block of numbers at all. ``names``: the names row's fields.

    Parameters
    ----------
    lines : list of str
        The file's first lines.
    start : int
        Index of the first data line.
    delim : str
        The delimiter.
    names : list of str, optional
        The names row's fields, to name the column by.

    Returns
    -------
    callable or None
        ``build(words) -> str`` (``words`` one of :data:`pipeline.errors.WORDS`): ``"column 4 ('Status') holds no
        number in the first 200 data rows (e.g. 'OK' at line 7)"``, then what to do (:func:`_numbers_only`); or None.
    """
    rows = [(i, _split(lines[i], delim)) for i in range(start, min(len(lines), start + NUMBERLESS_ROWS))
            if lines[i].strip()]
    if len(rows) < 3:
        return None
    width = max(len(f) for _, f in rows)
    if names is not None:
        width = max(width, len(names))

    numeric = [j for j in range(width) if any(j < len(f) and _number_in_either(f[j]) for _, f in rows)]
    if len(numeric) < 2:
        return None                    # no block of numbers beside it: not a text column's doing
    for j in range(width):
        if j in numeric or 2 * sum(j < len(f) for _, f in rows) < len(rows):
            continue                   # (a column the rows do not have is an extra name, not this)
        cell = next(((i, f[j]) for i, f in rows if j < len(f) and f[j].strip()), None)
        name = names[j] if names is not None and j < len(names) and names[j] else None
        label = f" ('{name}')" if name else ""
        example = f" (e.g. '{cell[1][:20]}' at line {cell[0] + 1})" if cell else " (empty there)"
        droppable = name if name and _drop_finds(lines, name, j) else None
        return lambda w: (f"column {j + 1}{label} holds no number in the first {len(rows)} data rows{example}. "
                          f"{_numbers_only(droppable, w)}")
    return None


def _drop_finds(lines: list[str], label: str, j: int) -> bool:
    """``--drop 'label'`` leaves out field ``j`` (0-based) of the file whose first lines are ``lines``.

    The advice of a refusal is checked against the search that ``--drop`` makes (:func:`_drop_by_names_row`)
    before it is given: a column was offered by its unit ('mm:ss.ffffff') or by a number of a data row
    ('inf'), which ``--drop`` then did not take or which left out another column (session 21's review).
    """
    found = _drop_by_names_row(lines, (label,))
    return found is not None and [k for k, _ in found[1]] == [j]


def _numbers_only(label: str | None, words: dict) -> str:
    """What to do with a column that is not samples: leave it out with ``--drop`` (``drop=``, by ``words``, one of
    :data:`pipeline.errors.WORDS`) where it has a name to give (and is none of P1-P4 by its name, which --drop does
    not leave out)."""
    if label and _common.auto_target(Column.from_label(label).name) is None:
        return (f"drillproc reads columns of numbers only: leave it out with {words['given']('drop', label)} (or "
                "export the recording without it).")
    return "drillproc reads columns of numbers only: export the recording without it."


def _names_and_units_rows(path, lines, pre, delim, n_cols, start, block_names_fit):
    """Find the names and units rows among the non-blank lines ``pre`` above the data.

    Returns ``(names_row, units_row, problem)``: 0-based line indices (or None), and a
    :class:`DataError` describing a names or units row whose field count does not match
    the data (raised when the file is read, not while formats are probed).
    """
    if not pre:
        return None, None, None
    last = _header_fields(lines[pre[-1]], delim, n_cols)
    above = _header_fields(lines[pre[-2]], delim, n_cols) if len(pre) >= 2 else None
    data_line = f"line {start + 1}"

    def fits(fields):
        """True if a row's fields (all, or the non-empty ones) are as many as the data columns.

        Parameters
        ----------
        fields : list of str or None
            The row's fields; None (no such row) does not fit.

        Returns
        -------
        bool
        """
        return fields is not None and (len(fields) == n_cols or len([f for f in fields if f != ""]) == n_cols)

    def count_error(row, fields, what, note="", also=""):
        """The :class:`DataError` for a names or units row whose field count does not match the data.

        Parameters
        ----------
        row : int
            The row's line index, 0-based.
        fields : list of str
            Its fields.
        what : str
            What the row is (``"names row"``), for the message.
        note, also : str, default ""
            Text added after the line number and after the field count.

        Returns
        -------
        DataError
            Returned, not raised.
        """
        names = above if what == "units row" and above is not None and len(above) == len(fields) else fields
        column = _numberless_column(lines, start, delim, names) if len(fields) > n_cols else None
        if column is not None:
            # a 'Marker' column, empty in most rows: was only "... must have one field per data column"
            return worded(DataError, lambda w: f"{path}: the {what} (line {row + 1}{note}) has {len(fields)} "
                          f"fields{also} but the data rows have {n_cols} (like {data_line}): {column(w)}")
        return DataError(f"{path}: the {what} (line {row + 1}{note}) has {len(fields)} fields{also} but the data "
                         f"rows have {n_cols} (like {data_line}); it must have one field per data column. Repair "
                         "the export.")

    if len(last) == n_cols:
        n_unit_like = sum(_unit_like(f) for f in last)
        # a units row: every field a known unit, or (3+ columns) most of them, so that one unknown
        # unit ('furlong') is reported as such instead of turning the units row into the names row
        units_like = n_unit_like == len(last) or (n_cols >= 3 and 2 * n_unit_like >= n_cols)
        # ... or a row of unknown units ('s furlong furlong ...') under a row that reads as names
        # ('Time P1 P2 ...'): names are told by their words, units by having none
        under_names = (fits(above) and any(_name_like(f) for f in above) and not any(_name_like(f) for f in last)
                       and (n_cols >= 3 or any(_strict_unit(f) for f in last)))
        if fits(above) and any(f.strip() for f in last) and (units_like or under_names):
            return pre[-2], pre[-1], None
        if _pressure_units_row(last):
            if block_names_fit:                 # the BEGIN block names the channels
                return None, pre[-1], None
            if above is not None and (len(above) >= 3 or sum(_name_like(f) for f in above) >= 1):
                return pre[-2], pre[-1], count_error(pre[-2], above, "names row", ", above the units row")
            return None, pre[-1], DataError(
                f"{path}: line {pre[-1] + 1} is a units row but no names row precedes it; add a row with one "
                f"name per data column ({n_cols}) above it. Repair the export.")
        return pre[-1], None, None
    # the row above the data does not fit the data: a header line, or a damaged names or units row
    if _pressure_units_row(last):
        names = pre[-2] if above is not None and (fits(above) or sum(_name_like(f) for f in above) >= 2) else None
        also = f", like the names row (line {names + 1}),"
        also = also if names is not None and len(above) == len(last) else ""
        return names, pre[-1], count_error(pre[-1], last, "units row", also=also)
    if len(last) >= 3 and sum(_name_like(f) for f in last) >= 2:
        return pre[-1], None, count_error(pre[-1], last, "names row")
    return None, None, None


def _bad_time_unit(path, col: Column):
    """A :class:`UnitError` if the first column is named as time but has a unit that is no known unit."""
    problem = _common.time_unit_problem(col)
    if problem is None:
        return None
    return UnitError(f"{path}: the time column ({col.where or f'column 1 {col.label!r}'}) {problem}. Repair the "
                     "export's units.")


@dataclass
class TextLayout:
    """Where things are in a text export (found from its first megabyte)."""

    path: Path
    encoding: str
    compression: str | None
    delimiter: str
    decimal: str
    n_fields: int
    data_start: int            # 0-based index of the first numeric line
    names_row: int | None
    units_row: int | None
    header: dict = field(default_factory=dict)
    rates: list = field(default_factory=list)
    columns: list = field(default_factory=list)     # all columns incl. time, as Column
    time_index: int | None = None
    time_scale: float = 1.0
    has_header_block: bool = False
    trailing_delimiter: bool = False
    problem: Exception | None = None   # a damaged names/units row, raised when the file is read
    bad_rates: list = field(default_factory=list)   # rate fields that give no usable rate (Source.bad_rates)
    cr_lines: bool = False     # lines end with CR alone (classic Mac OS): read through _CRToLF
    # UTF-16: its decoder ('utf-16' with a byte-order mark, else its byte order), read through _UTF16ToUTF8
    utf16: str | None = None
    time_from_block: bool = False   # column 1 taken for time: a BEGIN block names one channel fewer
    # columns left out with --drop (0-based, among all fields), and what named each; the layout was found with
    # their cells blanked (_blank_fields), and the parser reads them as text that nothing looks at
    dropped: tuple = ()
    drop_given: tuple = ()


_CR_TO_LF = bytes.maketrans(b"\r", b"\n")


class _CRToLF(io.RawIOBase):
    """A byte stream with every CR turned into LF: a file whose lines end with CR alone reads as LF lines."""

    def __init__(self, raw):
        self._raw = raw

    def readable(self):
        return True

    def readinto(self, buffer):
        """Fill ``buffer`` with the next bytes of the stream (:meth:`io.RawIOBase.readinto`).

        Parameters
        ----------
        buffer : writable bytes-like
            Filled from its start.

        Returns
        -------
        int
            Number of bytes written; 0 at the end of the stream.
        """
        data = self._raw.read(len(buffer))
        buffer[:len(data)] = data.translate(_CR_TO_LF)
        return len(data)

    def close(self):
        try:
            self._raw.close()
        finally:
            super().close()


class _UTF16ToUTF8(io.RawIOBase):
    """The UTF-8 bytes of a UTF-16 byte stream that starts with its byte-order mark (which is dropped).

    Excel's "Unicode Text" and other Windows tools save tab-separated text as UTF-16 (little-endian,
    with a BOM); read as UTF-8 the parser and the line walk need no second code path.
    """

    def __init__(self, raw, codec="utf-16"):
        import codecs

        self._raw = raw
        # 'utf-16' reads and drops the BOM; 'utf-16-le' / 'utf-16-be' for a file without one
        self._decoder = codecs.getincrementaldecoder(codec)(errors="replace")
        self._out = bytearray()
        self._done = False

    def readable(self):
        return True

    def readinto(self, buffer):
        """Fill ``buffer`` with the next bytes of the stream (:meth:`io.RawIOBase.readinto`).

        Parameters
        ----------
        buffer : writable bytes-like
            Filled from its start.

        Returns
        -------
        int
            Number of bytes written; 0 at the end of the stream.
        """
        while len(self._out) < len(buffer) and not self._done:
            data = self._raw.read(1 << 20)
            self._out += self._decoder.decode(data, final=not data).encode("utf-8")
            self._done = not data
        n = min(len(buffer), len(self._out))
        buffer[:n] = self._out[:n]
        del self._out[:n]
        return n

    def close(self):
        try:
            self._raw.close()
        finally:
            super().close()


def _open(lay: "TextLayout"):
    """The file's (decompressed) bytes without a BOM, UTF-16 as UTF-8, CR line ends turned into LF where the file uses
    CR alone."""
    fh = _common.open_binary(lay.path)
    if lay.utf16:
        fh = io.BufferedReader(_UTF16ToUTF8(fh, lay.utf16), 1 << 20)
    elif lay.encoding == "utf-8-sig":
        fh.read(3)                       # the BOM: part of the first data row where no header precedes it
    return io.BufferedReader(_CRToLF(fh), 1 << 20) if lay.cr_lines else fh


def _decode_lines(head: bytes, encoding: str, complete: bool) -> list[str]:
    raw = head.split(b"\n")
    if not complete and len(raw) > 1:
        raw = raw[:-1]
    lines = [r.rstrip(b"\r").decode(encoding, errors="replace") for r in raw]
    if lines and lines[0].startswith("\ufeff"):
        lines[0] = lines[0][1:]
    return lines


def _find_data(lines: list[str], complete: bool = True):
    """(start, delimiter, decimal, n_fields) of the numeric block, or None.

    ``complete``: ``lines`` are the whole file, not its first megabyte only. A row is the start where most
    of the next rows look alike (:func:`_alike_rows`); a row with too few rows after it to judge is the
    start only where the file ends there, not where its first megabyte does.
    """
    best = None
    for rank, (delim, decimal) in enumerate(_CANDIDATES):
        for i, line in enumerate(lines):
            if best is not None and i > best[0]:
                break
            if not line.strip():
                continue
            # the row's fields as numbers (a trailing empty one dropped), else with its empty cells
            shapes = [k for k in dict.fromkeys((_numeric_fields(line, delim, decimal),
                                                _numeric_or_empty_fields(line, delim, decimal))) if k]
            if not shapes:
                continue
            # most of the next rows must look alike (one bad row near the top must not move the start)
            following = [ln for ln in lines[i + 1:i + 40] if ln.strip()][:5]
            if len(following) < 3 and not complete and i + 40 >= len(lines):
                # the end of the first megabyte, not of the file: a Testlab export with a word in every other
                # row of its 'Marker' column had no row that the rows below looked alike to but those of the
                # last lines read, so the data were taken to start at line 19215 of 20,011, the lines above
                # filed as header lines and the columns named after a data row (session 21's review)
                continue

            # (judged only where there are enough rows to judge: a short file's one bad row is named
            # by the parser, not mistaken for the end of a header)
            # (a row of the same fields with empty cells looks alike: a 'Marker' column with a value in the
            # first row only, or in every other row, made a later row the start, the names row and the
            # first samples then lost, silently; session 20's verification review)
            n = next((k for k in shapes
                      if len(following) < 3 or 2 * _alike_rows(line, following, k, delim, decimal) >= len(following)),
                     None)
            if n is None:
                continue
            i, n = _marked_rows_above(lines, i, delim, decimal, n)
            prev = next((lines[j] for j in range(i - 1, -1, -1) if lines[j].strip()), None)
            prev_match = prev is not None and len(_split(prev, delim)) in (n, n + 1)
            key = (i, not prev_match, -n, rank)
            if best is None or key < best[4]:
                best = (i, delim, decimal, n, key)
            break
    return None if best is None else best[:4]


def _alike_rows(line: str, following: list[str], k: int, delim: str, decimal: str) -> int:
    """How many of the rows ``following`` data row ``line`` (``k`` fields) look like it: rows of ``k`` numbers
    or empty cells, or rows of ``k`` fields whose cells that are no number all lie in marker columns.

    A marker column (a word such as 'hit', a clock time, 'x y' or nothing in most rows) holds no number in
    at least half of ``line`` and the rows after it; a row with a word there is a data row of the block. A
    row one field short of ``k`` (the trailing empty field of a marker column stripped) is a data row too
    where that last column is such a column. Words in a column of numbers make no row alike (a header).
    """
    def plain(ln):
        return _numeric_fields(ln, delim, decimal) == k or _numeric_or_empty_fields(ln, delim, decimal) == k

    def cells(ln):
        fields = _split(ln, delim)
        if len(fields) == k + 1 and fields[-1] == "" and delim != _WS:
            fields = fields[:-1]
        return fields + [""] if len(fields) == k - 1 and k >= 3 else fields

    window = [cells(ln) for ln in [line] + following]
    marker = {j for j in range(k)
              if 2 * sum(len(f) != k or not _is_number(f[j], decimal) for f in window) >= len(window)}

    def marked(fields):
        if len(fields) != k or not marker or len(marker) * 2 > k:
            return False
        words = [j for j, f in enumerate(fields) if not _is_number(f, decimal)]
        return 2 * (k - len(words)) >= k and all(j in marker for j in words)

    return sum(plain(ln) or marked(cells(ln)) for ln in following)


def _marked_rows_above(lines: list[str], i: int, delim: str, decimal: str, n: int) -> tuple[int, int]:
    """``(first data line, fields)``: the first of the rows of numbers just above line ``i`` that have words in a
    marker column, else ``(i, n)``.

    A 'Marker' column with a word in the first data row ('x', 'start') made that row no numeric row, so the
    data were taken to start below it and the row was taken for the names row: its numbers named the
    channels, the real names row was filed as a header line and the advice named the column 'x' (session
    21). A row whose every cell that is no number lies in a column that holds no number in most of the rows
    below (a marker column), at least half of its cells numbers, is a data row; of ``n`` fields, or of one
    more where that column is the last, which the rows below leave empty (their trailing empty field was
    not counted in ``n``).
    """
    below = [_split(ln, delim) for ln in lines[i:i + 20] if ln.strip()]

    def marker_column(j):
        return 2 * sum(j >= len(f) or not _is_number(f[j], decimal) for f in below) >= len(below)

    start = i
    for k in range(i - 1, -1, -1):
        if not lines[k].strip():
            continue
        fields = _split(lines[k], delim)
        if len(fields) == n + 1 and fields[-1] == "" and delim != _WS:
            fields = fields[:-1]
        # (a row one field short, where the last column is a marker column: its empty last field stripped)
        short = len(fields) == n - 1 and n >= 3 and marker_column(n - 1)
        if short:
            fields = fields + [""]
        words = [j for j, f in enumerate(fields) if f != "" and not _is_number(f, decimal)]
        numbers = sum(f != "" for f in fields) - len(words)
        wider = len(fields) == n + 1 and words[-1:] == [n] and start == i
        if ((len(fields) != n and not wider) or not (words or short) or 2 * numbers < len(fields)
                or not all(marker_column(j) for j in words)):
            break
        start, n = k, len(fields)
    return start, n


def _parse_list(value: str) -> list[str]:
    v = value.strip().strip("[]{}()")
    parts = re.split(r"\s*[,;\t]\s*", v) if re.search(r"[,;\t]", v) else re.findall(r"'[^']*'|\"[^\"]*\"|\S+", v)
    return [p.strip().strip("'\"").strip() for p in parts if p.strip()]


#: a header line with no tab, '=', ':' or ';' whose label and value are set apart by spaces only: a run of
#: two or more spaces, or one space before a number in digit groups ('Number of samples 20,000'), which a
#: split at the comma would cut into 'Number of samples 20' and '000'
_SPACED_KV = re.compile(r"(?P<key>\S*[^\W\d_]\S*(?:\s\S+)*?)(?:\s{2,}|\s+(?=[-+]?\d{1,3}(?:,\d{3})+(?:\.\d+)?"
                        r"(?:\s+\S+)?$))(?P<value>\S.*)")


def _is_synthetic_line(line: str) -> bool:
    """drillproc's own label line of a synthetic CSV table or recording (``# SYNTHETIC DATA: ...``)."""
    item = _kv(line)
    return item is not None and line.lstrip().startswith("#") and _common.norm_key(item[0]).lstrip("#") == "syntheticdata"


def _kv(line: str):
    s = line.strip().lstrip("#%").strip()
    if not s:
        return None
    spaced = None if any(c in s for c in "\t=:;") else _SPACED_KV.fullmatch(s)
    if spaced and not spaced["key"].endswith((",", ";")):
        return spaced["key"], spaced["value"].strip()
    for sep in ("\t", "=", ":", ";", ","):
        if sep in s:
            key, value = s.split(sep, 1)
            key = key.strip().strip('"')
            value = value.strip().strip(sep + " ").strip().strip('"')
            if sep in ("\t", ";", ","):
                value = re.sub(r"[\t;,]+$", "", value).strip()
            if key:
                return key, value
    return None


@functools.lru_cache(maxsize=32)
def _analyse_cached(path: str, mtime_ns: int, size: int, drop: tuple = ()) -> TextLayout:
    return _analyse(Path(path), drop)


def analyse(path, drop=()) -> TextLayout:
    """Find the layout of a text export; raise :class:`FormatError` if it is not one.

    The result is cached by path, modification time, size and ``drop`` (do not modify it).

    Parameters
    ----------
    path : str or Path
        The text file, plain or compressed.
    drop : iterable of str, optional
        Columns to leave out, by name or ``#N`` (:func:`_analyse_dropping`): the layout is found as if
        their cells held numbers, so that text, empty cells or clock times there refuse nothing.

    Returns
    -------
    TextLayout
        Encoding, compression, delimiter, decimal mark, field count, first data line, names and
        units rows, header fields, rate evidence, columns (time column included) and the time
        column's index and factor to seconds.

    Raises
    ------
    FormatError
        An empty or binary file, or no numeric data rows in its first megabyte.
    ChannelError
        A ``drop`` that names no column, or several.
    OSError
        The file cannot be read.
    """
    p = Path(path)
    st = p.stat()
    return _analyse_cached(str(p), st.st_mtime_ns, st.st_size, tuple(str(d) for d in drop or ()))


def _read_head(path) -> tuple[bytes, bool, str | None]:
    """``(head, complete, utf16)``: the first :data:`HEAD_BYTES` of the (decompressed) content, UTF-16
    transcoded to UTF-8 (the data are then read through _UTF16ToUTF8, see _open); whether that is the
    whole file; the UTF-16 codec (its byte order) of a file with its byte-order mark or of one that reads
    as UTF-16 without it, else None."""
    head = _common.read_head(path, HEAD_BYTES)
    complete = len(head) < HEAD_BYTES
    utf16 = _common.utf16_bom(head)
    if utf16 is None:
        # UTF-16 without its BOM (some Windows tools) read as 8-bit text was "binary content"
        utf16 = _common.utf16_without_bom(head)
    if utf16:
        import codecs

        head = codecs.getincrementaldecoder(_utf16_decoder(utf16, head))(errors="replace").decode(
            head, final=complete).encode("utf-8")
    return head, complete, utf16


def _utf16_decoder(codec: str, raw_head: bytes) -> str:
    """The decoder of a UTF-16 file: 'utf-16' where it starts with its BOM (which it reads and drops), else
    its byte order (``codec``)."""
    return "utf-16" if _common.utf16_bom(raw_head) else codec


def _head_lines(head: bytes, complete: bool, utf16: str | None) -> tuple[list[str], str, bool]:
    """``(lines, encoding, cr_lines)`` of a text file's head (:func:`_read_head`)."""
    cr_lines = b"\n" not in head and b"\r" in head       # classic Mac OS line ends (CR alone)
    if cr_lines:
        head = head.translate(_CR_TO_LF)
    encoding = utf16 or _common.detect_encoding(head)
    return _decode_lines(head, "utf-8" if encoding in ("utf-8-sig", utf16) else encoding, complete), encoding, cr_lines


def _units_disagree(a: str | None, b: str | None) -> bool:
    """Two spellings of a column's unit that name different units (bar against kgf/cm2, s against ms).

    False where either is missing or not a unit drillproc knows (nothing to compare).
    """
    if not a or not b:
        return False
    try:
        ca, cb = normalize_unit(a), normalize_unit(b)
    except UnitError:
        ca = cb = None
    if ca is not None and cb is not None:
        return ca != cb and PRESSURE_UNITS[ca] != PRESSURE_UNITS[cb]
    ta, tb = _common.time_unit_factor(a), _common.time_unit_factor(b)
    if ta is not None and tb is not None:
        return ta != tb
    # other units drillproc knows by name ('Flow [l/min]' over a units row of m3/s was kept silently:
    # session 19's verification review); spellings of one unit agree, a dimensionless mark says nothing
    oa, ob = _other_unit_key(a), _other_unit_key(b)
    return oa is not None and ob is not None and oa != ob


#: Spellings of one non-pressure unit (keys of :data:`OTHER_UNITS`), and the marks of no unit.
_OTHER_SPELLINGS = {"m/s2": "m/s^2", "m/s²": "m/s^2", "m3/s": "m^3/s", "degc": "°c", "c": "°c"}
_NO_UNIT = ("-", "1", "none", "")


def _other_unit_key(unit: str) -> str | None:
    """A non-pressure unit of :data:`OTHER_UNITS` in one spelling, or None (unknown, or no unit at all)."""
    key = strip_brackets(re.sub(r"\s+", "", unit)).lower()
    if key not in OTHER_UNITS or key in _NO_UNIT:
        return None
    return _OTHER_SPELLINGS.get(key, key)


def _unit_conflict(path, j: int, label: str, said: str, where_said: str, other: str, where_other: str) -> DataError:
    """The :class:`DataError` for a column whose unit is given twice, differently."""
    return DataError(f"{path}: column {j + 1} '{label}' is in {said} by {where_said}, but {where_other} says "
                     f"{other}: drillproc does not guess which is right (the values differ by their ratio). "
                     "Correct one of them in a copy of the export.")


#: cells a numeric-row test does not take for numbers, which are broken numbers of a data row, not names:
#: a Fortran double-precision exponent, or a placeholder written for a missing value
_FORTRAN = re.compile(r"^[-+]?(?:\d+[.,]?\d*|[.,]\d+)[dD][-+]?\d+$")
_PLACEHOLDER = re.compile(r"^(?:-{2,}|\*{2,}|#{2,}|\?+)$")


def _refuse_broken_numbers(path, lines: list[str], start: int, delim: str, decimal: str) -> None:
    """:class:`DataError` for a row of numbers with Fortran exponents or placeholders at the top of the data.

    Such rows are not numeric rows, so the data were taken to start below them, the names row above them
    was filed as a header line and the last of them named the channels: 21 rows of '9.765625D-05' times
    (or 5 pre-trigger rows of '---') lost and channels named '19.726523' with --fs, "no sample rate found"
    without (session 19's ingest review). The first such cell is named.
    """
    width = len(_split(lines[start], delim))
    names = None
    for i, line in enumerate(lines[:start + 5]):
        if not line.strip():
            continue
        fields = _split(line, delim)
        if len(fields) < 2 or len(fields) != width:
            continue
        broken = [j for j, f in enumerate(fields) if _broken_number(f)]
        if not broken or not all(j in broken or _is_number(f, decimal) for j, f in enumerate(fields)):
            # the names row, not a units row under it (the cell was named 'bar')
            if not any(_is_number(f, decimal) for f in fields) and not _pressure_units_row(fields):
                names = fields
            continue
        j = broken[0]
        label = f" ('{names[j]}')" if names and len(names) == len(fields) and names[j] else ""
        raise DataError(f"{path}: line {i + 1}, column {j + 1}{label}: '{fields[j][:40]}' is "
                        f"{_broken_number(fields[j])}.")


#: lines above the data start beyond which they are no header: a Testlab or SCADAS header runs to tens of lines, a
#: BEGIN ... END block with the channel lists of a 100-channel front end to a few hundred
MAX_HEADER_LINES = 1000
#: rows of numbers above the data start from which on they are data rows left unread, not header lines: a header
#: line starts with its label ('Sampling frequency', 'Sensitivity<TAB>1<TAB>1 ...'), a data row with its time
MAX_ROWS_ABOVE_DATA = 5


def _row_of_numbers(line: str, delim: str, decimal: str, n: int) -> bool:
    """A line that reads as a data row of an ``n``-field block (a field more or fewer): it starts with a number,
    and two or more of its cells, at least half of them, are numbers."""
    fields = _split(line, delim)
    if abs(len(fields) - n) > 1 or not fields or not _is_number(fields[0], decimal):
        return False
    numbers = sum(_is_number(f, decimal) for f in fields)
    return numbers >= 2 and 2 * numbers >= len(fields)


def _refuse_deep_start(path, lines: list[str], start: int, delim: str, decimal: str, n: int) -> None:
    """:class:`DataError` where the data were found to start so deep in the file that the lines above are no header.

    Everything above the data start is read as header lines and never as samples: a layout found at line 19215
    of a 20,011-line export (a marker column spoiled the rows above it) wrote 803 of its 20,000 samples without
    a word (session 21's review). Refused where more than :data:`MAX_HEADER_LINES` lines, or
    :data:`MAX_ROWS_ABOVE_DATA` or more rows of numbers (:func:`_row_of_numbers`), lie above the start; the
    first such row, which looks like the real start, is named.
    """
    if start <= MAX_HEADER_LINES and start < MAX_ROWS_ABOVE_DATA:
        return
    above = [i for i in range(start) if lines[i].strip() and _row_of_numbers(lines[i], delim, decimal, n)]
    if start <= MAX_HEADER_LINES and len(above) < MAX_ROWS_ABOVE_DATA:
        return
    first = lines[above[0]] if above else None
    shown = (f"; line {above[0] + 1} ('{' '.join(first.split())[:50]}') and {len(above) - 1} more rows of "
             f"numbers above it look like the start of the data" if above else "")
    raise worded(DataError, lambda w: f"{path}: the rows of numbers were found only from line {start + 1}, below "
                 f"{start} lines that would be read as the header{shown}: refused rather than read without them. A "
                 "column that is not numbers in some rows (a marker, status or comment column) or damaged rows can "
                 f"cause this: leave such a column out with {_drop_by_name(w)}, or repair the export.")


def _drop_by_name(words: dict) -> str:
    """``--drop NAME`` (``drop=['NAME']``): the option that leaves a column out, its name to be filled in."""
    return "--drop NAME" if words is WORDS["cli"] else words["given"]("drop", "NAME")


def _broken_number(cell: str) -> str | None:
    """What a Fortran-exponent or placeholder cell is, as a clause with its fix; None for any other cell."""
    if _FORTRAN.match(cell):
        return ("a Fortran exponent (D), which is no number here: export the numbers with E "
                f"('{re.sub('[dD]', 'E', cell)}')")
    if _PLACEHOLDER.match(cell):
        # (not --allow-gaps, which takes NaN cells, not this: session 19's verification review)
        return "a placeholder for a missing value: export the recording without it, or with NaN in its place"
    return None


def _analyse(path: Path, drop: tuple = ()) -> TextLayout:
    compression = _common.compression_of(path)
    head, complete, utf16 = _read_head(path)
    if not head.strip():
        # (a zip or gzip cut before its first data gives no head: truncated, not empty)
        raise ((_common.compressed_refusal(path) if compression else None)
               or FormatError(f"'{path}' is empty{' after decompression' if compression else ''}. Check the export."))
    if _common.looks_binary(head):
        raise (_binary_inside(path, head, compression, utf16)
               or FormatError(f"'{path}' is not a text export (binary content)."))
    lines, encoding, cr_lines = _head_lines(head, complete, utf16)

    def layout(lines):
        return _layout(path, lines, compression, encoding, cr_lines, utf16, complete)

    return _analyse_dropping(path, lines, drop, layout, complete) if drop else layout(lines)


def _binary_inside(path, head: bytes, compression, utf16) -> FormatError | None:
    """The refusal of a text file with NUL bytes after lines of text (a run of them mid-file: a failed copy or a
    disk error), naming the byte and line where they start; None for a file binary from its start.

    It was "not a text export (binary content)", naming neither (session 25's audit).
    """
    at = head.find(b"\x00")
    if utf16 or at <= 0:
        return None
    text = head[:at]
    ends = text.count(b"\n") or text.count(b"\r")
    if ends < 2 or _common.looks_binary(text):
        return None
    of = " of its decompressed content" if compression else ""
    run = len(head[at:]) - len(head[at:].lstrip(b"\x00"))
    return FormatError(f"'{path}': binary content ({run} NUL byte{'s' if run != 1 else ''}) at byte {at}{of}, line "
                       f"{ends + 1}, after {ends} lines of text: the file is damaged there (a failed copy or a disk "
                       "error). Copy or export it again.")


def _layout(path: Path, lines: list[str], compression, encoding: str, cr_lines: bool, utf16,
            complete: bool = True) -> TextLayout:
    """The layout of a text export from its first lines (:func:`_analyse`); ``complete``: they are all its lines."""
    found = _find_data(lines, complete)
    if found is None:
        raise (explain_unread(path, lines)
               or FormatError(f"'{path}': no numeric data rows found in the first {len(lines)} lines."))
    start, delim, decimal, n = found
    _refuse_broken_numbers(path, lines, start, delim, decimal)
    _refuse_deep_start(path, lines, start, delim, decimal, n)
    sample = [ln for ln in lines[start:start + 50] if ln.strip()]
    # (strip line-end blanks but not the delimiter itself: a trailing TAB is a trailing delimiter)
    trailing = delim != _WS and all(ln.rstrip(" \r\n\t".replace(delim, "")).endswith(delim) for ln in sample)

    # BEGIN ... END block
    header: dict = {}
    rates: list = []
    block_names = block_units = None
    names_at = units_at = None          # their lines, 1-based
    begin = end = None
    for i, line in enumerate(lines[:start]):
        s = line.strip().upper()
        if s == "BEGIN" and begin is None:
            begin = i
        elif s == "END" and begin is not None and end is None:
            end = i
    has_block = begin is not None and end is not None
    if has_block:
        for i, line in enumerate(lines[begin + 1:end], begin + 2):
            if "=" not in line:
                continue
            key, value = (x.strip() for x in line.split("=", 1))
            if key.upper() in ("CHANNELNAME", "CHANNELNAMES", "CHANNEL", "NAMES"):
                block_names, names_at = _parse_list(value), i
            elif key.upper() in ("UNIT", "UNITS"):
                block_units, units_at = _parse_list(value), i
            header[key] = value.strip().strip("'\"")
    # names / units rows just above the data (outside the BEGIN block)
    after_block = end + 1 if has_block else 0
    pre = [i for i in range(after_block, start) if lines[i].strip()]
    n_cols = n
    block_names_fit = bool(block_names) and len(block_names) in (n_cols, n_cols - 1)
    names_row, units_row, problem = _names_and_units_rows(path, lines, pre, delim, n_cols, start, block_names_fit)
    if problem is None and names_row is None and has_block:
        problem = _block_lists_problem(path, lines, start, delim, decimal, n_cols, block_names, names_at,
                                       block_units, units_at, units_row)
    if names_row is not None and _row_of_numbers(lines[names_row], delim, decimal, n_cols):
        # its numbers would name the channels, and the row be lost from the samples
        raise worded(DataError, lambda w: f"{path}: line {names_row + 1} ('{' '.join(lines[names_row].split())[:50]}') "
                     f"is a row of numbers, but the data were found to start below it (line {start + 1}), so it would "
                     "name the columns: refused rather than read so. A column that is not numbers in some rows (a "
                     "marker, status or comment column) or a damaged row can cause this: leave such a column out "
                     f"with {_drop_by_name(w)}, or repair the export.")
    kv_lines = [i for i in pre if i not in (names_row, units_row)]
    if has_block:
        kv_lines = [i for i in range(0, begin) if lines[i].strip()] + kv_lines
    # drillproc's own first line of a synthetic CSV ('# SYNTHETIC DATA: ...', writers.write_csv) labels the
    # file; alone it is no header block, so such a file is still a plain CSV
    has_header_block = has_block or any(not _is_synthetic_line(lines[i]) for i in kv_lines)
    for i in kv_lines:
        item = _kv(lines[i])
        if item is None:
            continue
        key, value = item
        base, k = key, 2
        while key in header:
            key, k = f"{base} ({k})", k + 1
        header[key] = value
    bad_rates = []
    for key, value in header.items():
        rate = _common.rate_from_header(key, value, decimal)
        if rate is not None:
            rates.append({"fs": rate[0], "where": f"header '{key}' ({value})", "derived": rate[1]})
        elif _common.bad_rate_field(key, value, decimal):
            bad_rates.append(f"header '{key}' ({value}) is {_common.bad_rate_field(key, value, decimal)}")

    # columns
    conflicts = {}        # column index -> the DataError of a unit given twice, differently
    row_units = _split(lines[units_row], delim)[:n_cols] if units_row is not None else [None] * n_cols
    if names_row is not None:
        labels = _split(lines[names_row], delim)[:n_cols]
        # a units row's mark of no unit ('-') under a name that gives one ('P1 [bar]') does not undo it
        row_units = [None if u and strip_brackets(u).strip().lower() in ("-", "none") and lab
                     and split_name_unit(lab)[1] else u for lab, u in zip(labels, row_units)]
        columns = [Column.from_label(lab or f"column {j + 1}", (strip_brackets(u) if u else None))
                   for j, (lab, u) in enumerate(zip(labels, row_units))]
        for j, col in enumerate(columns):
            from_units_row = units_row is not None and row_units[j] and strip_brackets(row_units[j])
            col.where = (f"column {j + 1} '{col.label}', units row at line {units_row + 1}" if from_units_row
                         else f"column {j + 1} '{col.label}' at line {names_row + 1}")
            # the label's [bar] over a units row of kgf/cm2: the units row won without a word (−1.9 %)
            deco = split_name_unit(col.label)[1]
            if from_units_row and j not in conflicts and _units_disagree(deco, from_units_row):
                conflicts[j] = _unit_conflict(path, j, col.label, deco, f"its name at line {names_row + 1}",
                                              from_units_row, f"the units row at line {units_row + 1}")
    elif block_names_fit:
        offset = n_cols - len(block_names)
        labels = (["time"] if offset else []) + block_names
        units = [None] * n_cols
        if block_units and len(block_units) in (len(block_names), n_cols):
            u_off = n_cols - len(block_units)
            for j, u in enumerate(block_units):
                units[j + u_off] = u
        if units_row is not None:       # a units row under a BEGIN block that names the channels
            for j, u in enumerate(row_units):
                if j not in conflicts and _units_disagree(units[j], strip_brackets(u)):
                    conflicts[j] = _unit_conflict(path, j, labels[j], units[j], "the header's UNIT list",
                                                  strip_brackets(u), f"the units row at line {units_row + 1}")
            units = [strip_brackets(u) or units[j] for j, u in enumerate(row_units)]
        if offset and units[0] is None:
            units[0] = "s"
        columns = [Column.from_label(lab, u) for lab, u in zip(labels, units)]
        if units_row is not None:
            for j, col in enumerate(columns):
                col.where = f"column {j + 1} '{col.label}', units row at line {units_row + 1}"
    else:
        columns = [Column(f"column {j + 1}", f"column {j + 1}") for j in range(n_cols)]
    if block_units and names_row is not None and len(block_units) in (n_cols, n_cols - 1):
        u_off = n_cols - len(block_units)
        for j, u in enumerate(block_units):
            if columns[j + u_off].unit is None:
                columns[j + u_off].unit = u
            elif j + u_off not in conflicts and _units_disagree(u, columns[j + u_off].unit):
                where = (f"the units row at line {units_row + 1}" if units_row is not None
                         else f"its name at line {names_row + 1}")
                conflicts[j + u_off] = _unit_conflict(path, j + u_off, columns[j + u_off].label, u,
                                                      "the header's UNIT list", columns[j + u_off].unit, where)
    time_index = None
    time_scale = 1.0
    for j, col in enumerate(columns):
        if _common.is_time_column(col, j):
            time_index = j
            time_scale = _common.time_unit_factor(col.unit) or 1.0
            break
    if time_index in conflicts and problem is None:          # no --unit settles the time column's
        problem = conflicts.pop(time_index)
    for j, exc in conflicts.items():
        columns[j].conflict = str(exc)
    if time_index is None and problem is None and columns:
        problem = _bad_time_unit(path, columns[0])
    return TextLayout(path, encoding, compression, delim, decimal, n_cols, start, names_row, units_row,
                      header, rates, columns, time_index, time_scale, has_header_block, trailing, problem,
                      bad_rates, cr_lines, _utf16_decoder(utf16, _common.read_head(path, 4)) if utf16 else None,
                      time_from_block=bool(names_row is None and block_names_fit and len(block_names) == n_cols - 1
                                           and time_index == 0))


def _not_increasing(lines: list[str], start: int, delim: str, decimal: str, rows: int = 50):
    """``(line, value, previous)`` where column 1 of the first ``rows`` data rows in ``lines`` from ``start`` first
    fails to increase (1-based line), or None where it increases there (as a time column does; a time column
    that restarts further down is a second run, named as such when the file is read)."""
    prev = None
    for i in range(start, min(len(lines), start + rows)):
        fields = _split(lines[i], delim)
        if not fields or not _is_number(fields[0], decimal) or fields[0].lower() in _NAN_SET:
            continue
        value = float(fields[0].replace(",", ".")) if decimal == "," else float(fields[0])
        if prev is not None and not value > prev:
            return i + 1, value, prev
        prev = value
    return None


def _block_lists_problem(path, lines: list[str], start: int, delim: str, decimal: str, n_cols: int, names,
                         names_at, units, units_at, units_row) -> DataError | None:
    """The :class:`DataError` for a BEGIN block's CHANNELNAME / UNIT lists that do not fit the data columns, where
    no names row below the block names them; None where they fit.

    Five names over four columns gave channels 'column 1'..'column 4' without a word, four names and three
    units "no unit for P1", and three names over four columns of pressures took P1's for times and said
    "time jumps by 1.5 s" (session 25's audit).
    """
    names_line = f"the header's CHANNELNAME list (line {names_at})"
    if names and len(names) not in (n_cols, n_cols - 1):
        return DataError(f"{path}: {names_line} names {len(names)} channels but the data rows have {n_cols} columns "
                         f"(like line {start + 1}). Name one channel per data column in it (a time column first may "
                         "go unnamed), or repair the export.")
    if names and len(names) == n_cols - 1:
        fault = _not_increasing(lines, start, delim, decimal)
        if fault is not None:
            at, value, prev = fault
            return DataError(f"{path}: {names_line} names {len(names)} channels for {n_cols} data columns, so column "
                             f"1 would be the time column, but it holds no times ({value:.9g} after {prev:.9g} at line "
                             f"{at}). Name all {n_cols} columns in the CHANNELNAME list (and UNIT), or export the "
                             "time column first.")
    if units and units_row is None and len(units) != n_cols and (not names or len(units) != len(names)):
        names_too = f", its CHANNELNAME list (line {names_at}) {len(names)} names," if names else ""
        return DataError(f"{path}: the header's UNIT list (line {units_at}) has {len(units)} units{names_too} for "
                         f"{n_cols} data columns (like line {start + 1}): the lists do not match. Give one unit per "
                         f"channel in the UNIT list, in the order of the {'names' if names else 'columns'}.")
    return None


def _data_numbers(lay: TextLayout) -> list:
    """The number ``#N`` of each of the layout's columns among its data columns (None for the time column)."""
    numbers, k = [], 0
    for j in range(len(lay.columns)):
        if j == lay.time_index:
            numbers.append(None)
        else:
            k += 1
            numbers.append(k)
    return numbers


#: lines searched for a names row that names the columns to leave out (:func:`_drop_by_names_row`)
DROP_SCAN_LINES = 400


def _analyse_dropping(path: Path, lines: list[str], drop: tuple, layout, complete: bool = True) -> TextLayout:
    """The layout of a text export with the columns ``drop`` names left out (``layout(lines)`` finds one).

    The columns are looked up in the layout of the file as it is (by label or name, or by ``#N`` among
    its data columns, as ``--channel`` finds them); where that layout cannot be found or names no such
    column (a column of words or clock times beside the numbers spoils it), in the first row that names
    them all above a block of numbers (by name only). Their cells below the names row are then blanked
    (:func:`_blank_fields`) and the layout found again, so that the rest reads as the file would without
    them. Their fields stay counted: messages number lines and columns as in the file.

    Parameters
    ----------
    path : Path
        The file, named in messages.
    lines : list of str
        Its first lines, decoded.
    drop : tuple of str
        Column names or ``#N``.
    layout : callable
        ``layout(lines)`` -> :class:`TextLayout` (:func:`_layout` with the file's encoding).
    complete : bool, default True
        ``lines`` are the whole file (not its first megabyte only).

    Returns
    -------
    TextLayout
        With :attr:`TextLayout.dropped` and :attr:`TextLayout.drop_given` set.

    Raises
    ------
    ChannelError
        A name that matches no column (the close ones listed) or several.
    FormatError, DataError, UnitError
        The file's own error where the columns cannot be found without its layout.
    """
    try:
        plain, failure = layout(lines), None
    except (FormatError, DataError, UnitError) as exc:
        plain, failure = None, exc
    found = None
    if plain is not None:
        try:
            hits = _common.resolve_drop(path, plain.columns, drop, _data_numbers(plain))
        except ChannelError:
            found = _drop_by_names_row(lines, drop, complete=complete)
            if found is None:
                raise
        else:
            start = plain.names_row + 1 if plain.names_row is not None else plain.data_start
            found = plain.delimiter, hits, start, [c.label for c in plain.columns]
    else:
        found = _drop_by_names_row(lines, drop, complete=complete)
        if found is None:
            near = _drop_by_names_row(lines, drop, near=True, complete=complete)
            if near is None:
                raise failure
            # a misspelt name of the column that spoils the layout: was the file's own refusal again
            columns = [Column.from_label(lab) for lab in near[3]]
            given = next(g for g in drop if not _common.match_column(columns, g, [None] * len(columns)))
            _common.resolve_drop(path, columns, [given], [None] * len(columns))     # raises, naming the close ones
            raise failure
    delim, hits, start, labels = found
    idx = sorted({j for j, _ in hits})
    lay = layout(_blank_fields(lines, delim, idx, start))
    if lay.delimiter != delim or any(j >= len(lay.columns) or lay.columns[j].label != labels[j] for j in idx):
        _refuse_units_entry(path, lines, lay, start - 1, hits, plain)
        j, given = hits[0]
        raise worded(DataError, lambda w: f"{path}: {w['given']('drop', given)}: without column {j + 1} "
                     f"('{labels[j]}') the rows do not read as the file's columns. Export the recording without the "
                     "column.")
    given = dict(hits)
    lay.dropped = tuple(idx)
    lay.drop_given = tuple(given[j] for j in idx)
    return lay


def _refuse_units_entry(path, lines: list[str], lay: TextLayout, row: int, hits: list, plain) -> None:
    """:class:`ChannelError` where ``drop`` named a column by its units-row entry, not by its name.

    ``--drop 'mm:ss.ffffff'`` (a Testlab clock-time column's format) was found in row ``row`` (0-based), which the
    layout ``lay`` found without the column reads as the units row under the names row: the refusal said that
    the rows did not read without "column 1 ('mm:ss.ffffff')", and never named the column's name (session 22).
    It names the column's name, and offers it where ``--drop`` takes it for that column (by the names row
    search, :func:`_drop_finds`, or in the file's own layout ``plain``, if any). Returns where ``row`` is no
    units row.
    """
    if lay.units_row != row or lay.names_row is None:
        return
    for j, given in hits:
        if j >= len(lay.columns) or lay.columns[j].label.strip().lower() == str(given).strip().lower():
            continue
        entry, name = _split(lines[row], lay.delimiter)[j], lay.columns[j].label
        takes = _drop_finds(lines, name, j) or (
            plain is not None and _common.match_column(plain.columns, name, _data_numbers(plain)) == [j])

        def advice(w, name=name, takes=takes):
            return (f"leave the column out with {w['given']('drop', name)}" if takes
                    else "export the recording without the column")
        raise worded(ChannelError, lambda w: f"{w['given']('drop', given)}: '{entry}' is the units-row entry (line "
                     f"{row + 1}) of column {j + 1} of {path}, not its name; the column's name is '{name}' (line "
                     f"{lay.names_row + 1}): {advice(w)}.")


def _drop_by_names_row(lines: list[str], drop: tuple, near: bool = False, complete: bool = True):
    """``(delimiter, hits, first line to blank, labels)`` from the first row that names every column ``drop``
    names and stands above a block of numbers as wide as it once their cells are blanked; None where none does.

    ``hits`` as :func:`pipeline.io._common.resolve_drop` gives them (indices among the row's fields). With
    ``near``, a name that no field of a row matches is taken for the closest one, if any (a misspelling).
    """
    for delim in ("\t", ";", ",", _WS):
        for i, line in enumerate(lines[:DROP_SCAN_LINES]):
            fields = _split(line, delim)
            if len(fields) < 2 or _mostly_numbers(fields):
                continue                 # (a data row names no column: its empty cell was 'column 6')
            columns = [Column.from_label(f or f"column {j + 1}") for j, f in enumerate(fields)]
            wanted = list(drop)
            if near:
                for k, given in enumerate(wanted):
                    close = (None if _common.match_column(columns, given, [None] * len(columns))
                             else _common.close_labels(columns, given))
                    wanted[k] = close[0] if close else given
            try:
                hits = _common.resolve_drop("", columns, wanted, [None] * len(columns))
            except ChannelError:
                continue
            found = _find_data(_blank_fields(lines, delim, sorted({j for j, _ in hits}), i + 1), complete)
            width = len(fields) - (1 if fields[-1] == "" and delim != _WS else 0)
            if found is not None and found[0] > i and found[1] == delim and found[3] in (len(fields), width):
                return delim, hits, i + 1, [c.label for c in columns]
    return None


def _blank_fields(lines: list[str], delim: str, idx: list[int], start: int) -> list[str]:
    """``lines`` with the cells of fields ``idx`` (0-based) replaced from line ``start`` (0-based) on.

    A row whose other cells are numbers (or empty) gets ``0`` there, and the fields are added where
    only they are missing at its end; any other row (a units row) gets nothing (``-`` between
    whitespace, where an empty field would vanish). Lines of fewer than two fields are kept.
    """
    out = list(lines[:start])
    last = max(idx)
    ws = delim == _WS
    for line in lines[start:]:
        parts = line.split() if ws else _raw_fields(line, delim)
        if len(parts) < 2:
            out.append(line)
            continue
        present = [f for f in (p.strip().strip('"').strip() for j, p in enumerate(parts) if j not in idx) if f]
        numeric = bool(present) and all(map(_number_in_either, present))
        if len(parts) <= last:
            if not numeric or any(j not in idx for j in range(len(parts), last + 1)):
                out.append(line)
                continue
            parts += [""] * (last + 1 - len(parts))
        for j in idx:
            parts[j] = "0" if numeric else ("-" if ws else "")
        out.append(" ".join(parts) if ws else _join_fields(parts, delim))
    return out


#: a clock time (``15:44:00.000012``) or a calendar date with one (``2026-12-13 15:44:00``, ``13.12.2026 15:44``)
_CLOCK_TIME = re.compile(r"^(?:\d{4}-\d{2}-\d{2}[ T]|\d{1,2}[./]\d{1,2}[./]\d{2,4}[ T])?"   # a date, then
                         r"\d{1,2}:\d{2}(?::\d{2})?(?:[.,]\d+)?$")      # hh:mm, hh:mm:ss or mm:ss, a fraction
#: a number with thousands marks, by the decimal mark it comes with: ``1,234.5`` / ``1.234,5``
_GROUPED = {".": re.compile(r"^[-+]?\d{1,3}(?:,\d{3})+(?:\.\d*)?$"),
            ",": re.compile(r"^[-+]?\d{1,3}(?:\.\d{3})+(?:,\d*)?$")}


def explain_unread(path, lines: list[str] | None = None) -> FormatError | None:
    """The refusal of a text file that no reader takes, saying why it is no export drillproc reads, or None where
    nothing specific is seen.

    Looks at the first lines for the two layouts a numeric-row parser cannot take and which
    otherwise end in the generic "not in a recognised format": a time column of clock or calendar
    times (an absolute time axis) and numbers written with thousands marks. A grouped number is
    named only where it cannot be a decimal-comma number (``1,234.5``, ``1,234,567``, or a row
    whose other cells use the decimal point). ``lines``: the file's first lines, if already decoded.

    Parameters
    ----------
    path : str or Path
        The file, named in the message.
    lines : list of str, optional
        Its first lines, decoded; read from the file when omitted.

    Returns
    -------
    FormatError or None
        Its message one line naming the line, column (and its name) and what to export instead, in the library's
        words (``drop=``, ``fs=``) and, as its ``cli_message``, the command line's (``--drop``, ``--fs``).
    """
    whole = False
    if lines is None:
        head, complete, utf16 = _read_head(path)
        if not head.strip():
            return None
        if _common.looks_binary(head):
            return _binary_inside(path, head, _common.compression_of(path), utf16)
        lines = _head_lines(head, complete, utf16)[0]
        whole = bool(complete)
    for i, line in enumerate(lines[:400]):
        if '"' in line and _QUOTED_COMMA.search(line) and not _QUOTED_ROW.match(line):
            # quoted decimal-comma cells beside unquoted ones between commas: "no numeric data rows found in the
            # first 16875 lines" gave no reason (session 25's audit); a file of quoted cells only is read
            shown = line.strip()[:50]
            return FormatError(f"'{path}': line {i + 1} ('{shown}') has quoted decimal-comma numbers beside unquoted "
                               "cells, between commas: an unquoted number with a decimal comma cannot be told from two "
                               "cells. Export with every cell quoted, or with a semicolon or tab between the cells.")
    rows = 0
    for i, line in enumerate(lines[:400]):
        for delim in ("\t", ";", ","):
            fields = _split(line, delim)
            numeric = sum(bool(re.match(r"^[-+]?[\d.,]", f)) for f in fields)
            if numeric < 2 or numeric * 2 < len(fields):      # (a header line 'Date<TAB>13.12.2026 15:44' is no row)
                continue
            # a row has two cells that are numbers as a whole (a Testlab header line 'Acquisition<TAB>SCADAS
            # (modelled), 204.8 kHz, 4 channels' splits at its commas into cells that only begin with digits)
            rows += sum(bool(_CLOCK_TIME.match(f) or any(g.match(f) for g in _GROUPED.values())
                             or any(n.match(f) for n in _NUM.values())) for f in fields) >= 2
            for j, cell in enumerate(fields):
                if _CLOCK_TIME.match(cell):
                    names = _names_above(lines, i, delim, len(fields))
                    droppable = names and names[j] and _drop_finds(lines, names[j], j)

                    def why(w, cell=cell, name=names[j] if droppable else None):
                        leave = (f"leave the column out with {w['given']('drop', name)} (the rate then comes from "
                                 f"the header, or give it with {w['given']('fs')})" if name
                                 else "export the recording without it")
                        return (f"'{cell}' is a clock time, and drillproc needs the time axis in seconds from the "
                                f"start of the run. Export relative time in seconds, or {leave}.")
                elif any(g.match(cell) and (cell.count(",") + cell.count(".") > 1 or any(
                        _NUM[dec].match(f) and ("," if dec == "." else ".") not in f and dec in f
                        for f in fields[:j] + fields[j + 1:])) for dec, g in _GROUPED.items()):
                    def why(w, cell=cell):
                        return (f"'{cell}' is written with thousands marks, which a parser cannot tell from decimal "
                                "marks. Export the numbers without digit grouping.")
                else:
                    continue
                names = _names_above(lines, i, delim, len(fields))
                label = f" ('{names[j]}')" if names and names[j] else ""
                return worded(FormatError, lambda w: f"'{path}': line {i + 1}, column {j + 1}{label}: {why(w)}")
    def numbers(fields):
        return sum(bool(_NUM["."].match(f) or _NUM[","].match(f)) for f in fields)

    for delim in ("\t", ";", ",", _WS):
        # a status column ('OK' in every row) beside the numbers: no line is a row of numbers alone (between
        # whitespace too, where a header line's words are fields: at least half of a row's fields numbers;
        # was "not in a recognised format", session 21's review)
        start = next((i for i, ln in enumerate(lines[:400]) if numbers(_split(ln, delim)) >= 2
                      and (delim != _WS or 2 * numbers(_split(ln, delim)) >= len(_split(ln, delim)))), None)
        if start is None or start == 0:
            continue
        width = len(_split(lines[start], delim))
        above = [_split(lines[k], delim) for k in (start - 1, start - 2) if k >= 0]
        above = [f for f in above if len(f) == width][:2] if above and len(above[0]) == width else []
        if len(above) == 2 and _units_row(above[0]):
            above = above[1:]                                  # a units row under the names row
        column = _numberless_column(lines, start, delim, above[0] if above else None)
        if column is not None:
            return worded(FormatError, lambda w: f"'{path}': {column(w)}")
    text = [ln for ln in lines if ln.strip()]
    names = max((_split(text[-1], d) for d in ("\t", ";", ",")), key=len) if text else []
    if (whole and rows == 0 and 0 < len(text) <= 400 and len(names) >= 3
            and not any(re.match(r"^[-+]?[\d.,]", f) for f in names)):
        # the last line names three or more columns, and no line is a row of numbers: column names and no
        # samples; was "not in a recognised format ... Name one with --format", and
        # the real reason came only with --format csv (session 18's review)
        return FormatError(f"'{path}': no numeric data rows: its {len(text)} line{'s' if len(text) > 1 else ''} "
                           f"hold{'' if len(text) > 1 else 's'} text only (line 1: '{text[0].strip()[:60]}'). The "
                           "export holds no samples: export the recording again.")
    return None


def _names_above(lines: list[str], i: int, delim: str, width: int) -> list[str] | None:
    """The fields of the names row above data line ``i`` (0-based), or None.

    The nearest non-blank line above, or, where that is a units row (``s<TAB>bar<TAB>bar``, a Testlab
    export's), the line above it: the clock-time column of a Testlab export was named by its unit, "column 1
    ('s')" (session 21). None where that row has not ``width`` fields.
    """
    above = [k for k in range(i - 1, -1, -1) if lines[k].strip()][:2]
    rows = [_split(lines[k], delim) for k in above]
    if rows and _units_row(rows[0]):
        rows = rows[1:]                                   # a units row under the names row
    if rows and _mostly_numbers(rows[0]):
        return None                                       # a row of numbers names no column
    return rows[0] if rows and len(rows[0]) == width else None


#: a clock-time format in a units row: ``mm:ss.ffffff``, ``hh:mm:ss``, ``HH:MM:SS.fff``
_TIME_FORMAT = re.compile(r"^(?:[hmsfdy]+[:.])+[hmsfdy]+$", re.IGNORECASE)


def _units_row(fields: list[str]) -> bool:
    """A units row (``s<TAB>bar<TAB>...``, or a clock time's format ``mm:ss.ffffff`` over bar ...), not names:
    every non-empty field a unit or a time format, or (3 fields or more) at least half of them with no field
    that reads as a name. A Testlab clock-time column was named by its units row's 'mm:ss.ffffff', which
    ``--drop`` did not take (session 21's review)."""
    present = [f for f in fields if f.strip()]
    marks = [f for f in present if _strict_unit(f) or _TIME_FORMAT.match(strip_brackets(f))]
    if not marks:
        return False
    if all(_unit_like(f) or _TIME_FORMAT.match(strip_brackets(f)) for f in present):
        return True
    return len(fields) >= 3 and 2 * len(marks) >= len(present) and not any(_name_like(f) for f in present)


def sniff(path, drop=()) -> bool:
    """A text export with a header block before the data (key/value lines or BEGIN...END).

    Parameters
    ----------
    path : str or Path
        The file to probe.
    drop : iterable of str, optional
        Columns left out (:func:`analyse`): a file that reads only without them.

    Returns
    -------
    bool
        False also for a UFF file, a file in no text layout, or one that cannot be read.
    """
    try:
        return not _is_uff(path) and analyse(path, drop).has_header_block
    except (FormatError, OSError, ValueError):
        return False


def _is_uff(path) -> bool:
    """UFF 58 ASCII is numeric text too; its '-1' / dataset-number start marks it as UFF."""
    from . import uff

    return uff.sniff(path)


# --- reading --------------------------------------------------------------------------------------------
class _Lines:
    """Re-open the file and walk its data rows (used only on error paths)."""

    def __init__(self, layout: TextLayout):
        self.layout = layout
        # the bytes _open yields: UTF-16 re-encoded as UTF-8, a UTF-8 BOM stripped
        self.encoding = "utf-8" if layout.utf16 or layout.encoding == "utf-8-sig" else layout.encoding

    def _blank(self, raw: bytes) -> bool:
        """A line the block parser skips as blank: nothing but spaces and tabs, the delimiter excepted
        (pandas' C tokenizer: a tab-delimited line holding a tab is a row of empty cells, not blank)."""
        delim = self.layout.delimiter
        return not raw.strip(b" \t\r\n" if delim == _WS else b" \t\r\n".replace(delim.encode("latin-1"), b""))

    def rows(self, start_row: int = 0, byte_offset: int | None = None, blank_lines: list | None = None):
        """Yield (row, line_number_1based, text) for data rows from ``start_row`` (blank lines skipped).

        With ``byte_offset`` (bytes after the header lines where data row ``start_row`` begins, as
        the block parser cut the text) the walk starts there, counting lines on the way, so that it
        lands on the same row whatever pandas counted as a row before it (a lone CR, a quoted newline).
        With ``blank_lines`` (a list), it holds, at each yield, the numbers of the blank lines skipped
        since the previous data row.

        Parameters
        ----------
        start_row : int, default 0
            First data row to yield, 0-based.
        byte_offset : int, optional
            Byte position (after the header lines) where data row ``start_row`` begins.
        blank_lines : list, optional
            Filled with the 1-based numbers of the blank lines skipped before each yielded row.

        Yields
        ------
        tuple of (int, int, str)
            Data row (0-based), line number (1-based), the line's text without its line end.
        """
        lay = self.layout
        with _open(lay) as fh:
            for _ in range(lay.data_start):
                fh.readline()
            row = 0
            lineno = lay.data_start
            if byte_offset is not None:
                left = byte_offset
                while left > 0:
                    piece = fh.read(min(left, 1 << 20))
                    if not piece:
                        break
                    lineno += piece.count(b"\n")
                    left -= len(piece)
                row = start_row
            for raw in fh:
                lineno += 1
                if self._blank(raw):
                    if blank_lines is not None:
                        blank_lines.append(lineno)
                    continue
                if row >= start_row:
                    yield row, lineno, raw.rstrip(b"\r\n").decode(self.encoding, errors="replace")
                if blank_lines is not None:
                    blank_lines.clear()
                row += 1

    def line_of(self, row: int) -> str:
        """Where data row ``row`` is: ``"line N"`` (1-based), or ``"data row N"`` past the end of the file.

        Parameters
        ----------
        row : int
            Data row, 0-based.

        Returns
        -------
        str
        """
        for r, lineno, _ in self.rows(row):
            return f"line {lineno}"
        return f"data row {row + 1}"

    def blank_before(self, row: int, starts: list) -> bool:
        """Whether blank lines lie just before data row ``row``; ``starts`` holds ``(first row, byte
        offset)`` of each parsed block (the walk starts at the block holding the row).

        Parameters
        ----------
        row : int
            Data row, 0-based.
        starts : list of tuple of (int, int)
            ``(first row, byte offset)`` of each block parsed so far.

        Returns
        -------
        bool
        """
        import bisect

        k = bisect.bisect_right([r for r, _ in starts], row) - 1
        if k < 0 or row == 0:
            return False
        first, offset = starts[k]
        if row == first:                 # the block's first row: walk from the previous block
            if k == 0:
                return False
            first, offset = starts[k - 1]
        blanks: list = []
        for r, _, _ in self.rows(first, offset, blank_lines=blanks):
            if r >= row:
                return bool(blanks)
        return False

    def gap_before(self, row: int) -> str:
        """Where the samples missing just before data row ``row`` were: the blank line(s) the parser
        skipped between rows ``row - 1`` and ``row`` when there are any (a data line exported empty),
        else the line of row ``row``.

        Parameters
        ----------
        row : int
            Data row, 0-based.

        Returns
        -------
        str
            E.g. ``"line 104, blank (the data resume on line 105)"`` or ``"line 105"``.
        """
        blanks: list = []
        for r, lineno, _ in self.rows(max(row - 1, 0), blank_lines=blanks):
            if r < row:
                continue
            if not blanks:
                return f"line {lineno}"
            lines = f"line {blanks[0]}" if len(blanks) == 1 else f"lines {blanks[0]}-{blanks[-1]}"
            return f"{lines}, blank (the data resume on line {lineno})"
        return f"data row {row + 1}"


def _text_only(fields, decimal: str) -> bool:
    """A row of text (a header line, a names or units row), not a damaged data row: no field is a number."""
    present = [f for f in fields if f != ""]
    return bool(present) and not any(_is_number(f, decimal) for f in present)


def _labelled(fields, decimal: str) -> bool:
    """A line of a label and its value ('Number of samples 245760', 'Samples: 245760'): the first field
    is a word of two letters or more, not a number (a data row's damaged time cell has at most one)."""
    present = [f for f in fields if f != ""]
    return (bool(present) and not _is_number(present[0], decimal)
            and len(re.findall(r"[^\W\d_]", present[0])) >= 2)


#: words of a column name that mark it as markers or states beside the samples, not a signal
_MARKER_WORDS = {"marker", "markers", "mark", "marks", "bookmark", "status", "state", "event", "events", "trigger",
                 "trig", "flag", "flags", "comment", "comments", "note", "notes", "remark", "annotation", "tag",
                 "tags", "label"}


def _marker_name(name: str) -> bool:
    """A column name that says markers or states (``'Marker'``, ``'Event no.'``, ``'trigger_flag'``)."""
    return any(word in _MARKER_WORDS for word in re.findall(r"[a-z]+", name.lower()))


def _footer_like(fields, decimal: str) -> bool:
    """A line that may end an export after its data: text only, or a label with its value."""
    return _text_only(fields, decimal) or _labelled(fields, decimal)


def _samples_column(lay: TextLayout, columns: list, j: int) -> bool:
    """Column ``j`` holds samples drillproc needs: the time column, P1-P4 by name, or a column in a pressure unit."""
    return (j == lay.time_index or _common.auto_target(columns[j].name) is not None
            or is_pressure_unit(columns[j].unit))


def _drop_advice(lay: TextLayout, columns: list, j: int, words: dict) -> str:
    """``--drop 'Marker'`` (``drop=['Marker']``, by ``words``, one of :data:`pipeline.errors.WORDS`) for column ``j``
    (0-based, among all fields), by its number where its label is shared."""
    label = columns[j].label
    number = _data_numbers(lay)[j]
    shared = sum(c.label.strip().lower() == label.strip().lower() for c in columns) > 1
    # (a column that no row names is 'column 6' only in drillproc's messages: its number is what the file holds)
    if number is not None and (shared or (lay.names_row is None and label == f"column {j + 1}")):
        return words["given"]("drop", f"#{number}")
    return words["given"]("drop", label)


def _leave_out(lay: TextLayout, columns: list, j: int, words: dict) -> str:
    """What to do with column ``j``, which holds no samples: leave it out with --drop (P1-P4 by name cannot be)."""
    if _common.auto_target(columns[j].name) is not None:
        return "export the recording without it"
    return f"leave it out with {_drop_advice(lay, columns, j, words)} (or export the recording without it)"


def _parse_row(fields, lay: TextLayout, lineno: int, columns: list) -> list[float]:
    out = []
    for j, f in enumerate(fields):
        if j in lay.dropped:             # left out with --drop: whatever it holds
            out.append(0.0)
            continue
        label = columns[j].label
        if f == "":
            raise DataError(f"{lay.path}: line {lineno}, column {j + 1} ('{label}'): empty cell. "
                            "Repair the export (or remove the row).")
        if not _is_number(f, lay.decimal):
            broken = _broken_number(f)

            def what(w, broken=broken, j=j):
                return broken or (
                    "not a number. Repair the export" if _samples_column(lay, columns, j) else
                    # a word in a marker or comment column (session 21): it may be left out
                    f"not a number. Repair the export, or leave the column out with {_drop_advice(lay, columns, j, w)}")
            raise worded(DataError, lambda w: f"{lay.path}: line {lineno}, column {j + 1} ('{label}'): '{f[:40]}' is "
                         f"{what(w)}.")
        try:
            out.append(float(f.replace(",", ".")) if lay.decimal == "," else float(f))
        except ValueError:                   # a missing-value token float() does not know ('n/a', '#NV')
            out.append(math.nan)
    return out


class _View(io.RawIOBase):
    """A read-only stream over a memoryview: pandas parses a piece of the file without a copy of it."""

    def __init__(self, view):
        self._view = view
        self._pos = 0

    def readable(self):
        return True

    def readinto(self, buffer):
        """Fill ``buffer`` with the next bytes of the stream (:meth:`io.RawIOBase.readinto`).

        Parameters
        ----------
        buffer : writable bytes-like
            Filled from its start.

        Returns
        -------
        int
            Number of bytes written; 0 at the end of the stream.
        """
        n = min(len(buffer), len(self._view) - self._pos)
        buffer[:n] = self._view[self._pos:self._pos + n]
        self._pos += n
        return n

    def read(self, size=-1):
        """The next ``size`` bytes (all that are left when ``size`` is None or negative).

        Parameters
        ----------
        size : int, default -1
            Number of bytes wanted.

        Returns
        -------
        bytes
        """
        stop = len(self._view) if size is None or size < 0 else min(self._pos + size, len(self._view))
        out = self._view[self._pos:stop].tobytes()
        self._pos = stop
        return out


def _blank_runs(buf, size: int, n_rows: int, delimiter: str):
    """Where the parser skipped blank lines in ``buf[:size]`` (bytes it parsed into ``n_rows`` rows).

    Returns ``(after, ends_blank)``: int array of the rows (0-based in the piece) that follow one or
    more blank lines, and whether the piece ends with blank lines (so that the next piece's first row
    follows them). A blank line holds nothing but spaces, tabs and CR, the delimiter excepted, as for
    pandas' C tokenizer. Costs a count of the line ends (~5 % of the parse; done only for exports without
    a time column) when there are none; ``(None, False)`` where the lines
    do not add up to the rows (a lone CR or a quoted line end), so that nothing is claimed.
    """
    codes = np.frombuffer(buf, dtype=np.uint8, count=size)
    n_lines = int(np.count_nonzero(codes == 10)) + (1 if size and buf[size - 1] != 10 else 0)
    if n_lines <= n_rows:
        return None, False
    chars = b" \t\r" if delimiter == _WS else b" \t\r".replace(delimiter.encode("latin-1"), b"")
    blank = re.compile(rb"(?m)^[" + re.escape(chars) + rb"]*$")
    starts = np.array([m.start() for m in blank.finditer(buf, 0, size) if m.start() < size], dtype=np.int64)
    if n_lines - starts.size != n_rows:
        return None, False
    ends = np.flatnonzero(codes == 10)
    line = np.searchsorted(ends, starts)            # 0-based line number of each blank line
    last_of_run = np.ones(line.size, dtype=bool)
    last_of_run[:-1] = line[1:] != line[:-1] + 1
    line = line[last_of_run] + 1                    # the line after each run of blank lines ...
    rows_before = np.flatnonzero(last_of_run) + 1   # ... after this many blank lines in all
    after = line - rows_before                      # its row: lines before it less the blank ones
    ends_blank = bool(after.size) and after[-1] >= n_rows
    return after[after < n_rows], ends_blank


def _parsed_blocks(fh, read_kw: dict, size: int | None = None, delimiter: str | None = None, select=None,
                   hold=None, held: list | None = None):
    """``(rows, byte_offset, after_blank)`` for the rest of binary stream ``fh``, in pieces of about
    ``size`` bytes; ``select`` (``(n_fields, kept)``), the fields kept of rows of ``n_fields`` (a piece of
    another width yields a ValueError, as a piece that fails to parse). An unterminated last line (the
    stream does not end with a line end) for which ``hold(line_bytes)`` is true is not parsed: it is
    appended to ``held`` as ``(line_bytes, byte_offset)``.

    Each piece ends at a line end; ``rows`` is its data as a float array (pandas' C parser, columns
    contiguous), ``byte_offset`` where the piece starts in the stream, ``after_blank`` the rows that
    follow blank lines (see :func:`_blank_runs`; with ``delimiter`` given, else None).

    Two pieces are parsed at a time in worker threads while the next is read. The pieces are read
    into a few reused buffers (a fresh 16 MB buffer per piece costs more than parsing it on a machine
    where new memory is slow); a buffer is reused only once the parse of the piece in it has finished.
    A piece that fails to parse yields the exception instead (the caller locates the bad line); nothing
    after it is yielded. A piece of blank lines only yields nothing.
    """
    from collections import deque
    from concurrent.futures import ThreadPoolExecutor

    import pandas as pd

    size = size or CHUNK_BYTES

    def parse(piece, buf):
        """Parse one piece with pandas; return ``(values or exception or None, (after_blank, ends_blank))``.

        Parameters
        ----------
        piece : memoryview
            The bytes of the piece (``buf[:n]``), whole lines.
        buf : bytearray
            The buffer holding it (searched for blank lines).

        Returns
        -------
        tuple
            ``(values, (after, ends_blank))``: ``values`` an ndarray of shape (n_rows, n_fields), or the
            parser's exception, or None for a piece with no rows; ``after``/``ends_blank`` from
            :func:`_blank_runs` (``(None, False)`` without ``delimiter``).
        """
        if buf.find(b"\x00", 0, len(piece)) >= 0:
            # NUL bytes: pandas 2.3 ends a field (and the row) at one, so a damaged line parsed as a short
            # time value ("time restarts at line 225" on Python 3.10); pandas 3.1 refuses the piece. Either
            # way the piece fails here, and the line-by-line diagnosis names the line and the character
            return ValueError("NUL bytes in the piece"), (None, False)
        try:
            frame = pd.read_csv(_View(piece), **read_kw)
            if select is not None:
                if frame.shape[1] != select[0]:
                    return ValueError("field count"), (None, False)
                frame = frame.iloc[:, select[1]]
            values = frame.to_numpy(dtype=np.float64)
        except pd.errors.EmptyDataError:
            return None, (None, False)
        except (ValueError, pd.errors.ParserError) as exc:
            return exc, (None, False)
        if delimiter is None:
            return values, (None, False)
        return values, _blank_runs(buf, len(piece), values.shape[0], delimiter)   # (piece is buf[:n])

    free = []                                    # buffers whose piece has been parsed
    pending = deque()                            # (future, byte offset of its piece, its buffer)
    rest = b""                                   # the unfinished last line of the previous read
    offset = 0
    done = False
    carried_blank = False                        # the previous piece ended with blank lines
    with ThreadPoolExecutor(max_workers=2) as pool:
        try:
            while not done:
                need = len(rest) + size
                buf = free.pop() if free else None
                if buf is None or len(buf) < need:
                    buf = bytearray(need)
                view = memoryview(buf)
                view[:len(rest)] = rest
                filled = len(rest)
                while filled < need:
                    n = fh.readinto(view[filled:need])
                    if not n:
                        done = True
                        break
                    filled += n
                cut = filled if done else buf.rfind(b"\n", 0, filled) + 1
                if done and hold is not None and filled and buf[filled - 1] not in b"\r\n":
                    end = buf.rfind(b"\n", 0, filled) + 1
                    if hold(bytes(view[end:filled])):
                        held.append((bytes(view[end:filled]), offset + end))
                        cut = filled = end
                rest = bytes(view[cut:filled])
                if cut:                          # (no line end yet: a very long line, keep reading)
                    pending.append((pool.submit(parse, view[:cut], buf), offset, buf))
                    offset += cut
                while pending and (done or len(pending) >= 2):
                    future, at, used = pending.popleft()
                    result, (after, ends_blank) = future.result()
                    free.append(used)
                    if result is None:
                        carried_blank = carried_blank or delimiter is not None
                        continue
                    if carried_blank and not isinstance(result, Exception) and result.shape[0]:
                        after = np.union1d(np.zeros(1, np.int64), after if after is not None else np.zeros(0, np.int64))
                    carried_blank = ends_blank
                    yield result, at, after
                    if isinstance(result, Exception):
                        return
        finally:
            for future, _, _ in pending:
                future.cancel()


#: at most this many text lines after the data are a footer, not a second run's header
FOOTER_MAX_LINES = 10


def _diagnose(lay: TextLayout, start_row: int, columns: list, pandas_error: Exception,
              byte_offset: int | None = None):
    """Find the bad line in the block starting at ``start_row``.

    Returns (values_of_good_rows, truncated_info) when the only problem is a
    truncated last row; raises :class:`DataError` naming line and column otherwise.
    """
    good = []
    rows = _Lines(lay).rows(start_row, byte_offset)
    pending = None
    padded = None                     # the first row with extra empty fields (pandas refuses those)
    for row, lineno, text in rows:
        if "\x00" in text:
            # a run of NUL bytes past the first megabyte showed as "'0.3887451      ' is not a number", or as a
            # short row (session 25's audit; one in the first megabyte is named by _binary_inside)
            raise DataError(f"{lay.path}: line {lineno}: binary content (NUL bytes) from character "
                            f"{text.index(chr(0)) + 1} of the line: the file is damaged there (a failed copy or a "
                            "disk error). Copy or export it again.")
        fields = _split(text, lay.delimiter)
        if lay.trailing_delimiter and fields and fields[-1] == "":
            fields = fields[:-1]
        if len(fields) > lay.n_fields and not all(f == "" for f in fields[lay.n_fields:]):
            if _labelled(fields, lay.decimal):        # 'Number of samples 245760', split on its spaces
                pending = (row, lineno, fields)
                break
            raise DataError(f"{lay.path}: line {lineno} has {len(fields)} fields, expected {lay.n_fields} "
                            f"(like line {lay.data_start + 1}). Repair the export.")
        if len(fields) > lay.n_fields and padded is None:
            padded = (lineno, len(fields))
        fields = fields[:lay.n_fields]
        if lay.dropped and len(fields) > 1 and all(j in lay.dropped for j in range(len(fields), lay.n_fields)):
            fields = fields + [""] * (lay.n_fields - len(fields))      # only fields left out with --drop missing
        if len(fields) < lay.n_fields:
            pending = (row, lineno, fields)
            break
        try:
            good.append(_parse_row(fields, lay, lineno, columns))
        except DataError:
            # a bad cell in the last row may also be a truncation (cut inside the row)
            pending = (row, lineno, fields)
            break
    if pending is None:
        if padded is not None:
            raise DataError(f"{lay.path}: line {padded[0]} has {padded[1]} fields (extra empty ones), expected "
                            f"{lay.n_fields} (like line {lay.data_start + 1}). Repair the export.")
        first = next(_Lines(lay).rows(start_row, byte_offset), None)
        where = f"line {first[1]}" if first is not None else f"data row {start_row + 1}"
        raise DataError(f"{lay.path}: cannot parse the data rows from {where} on "
                        f"({pandas_error}). Check the export's delimiter and columns.")
    row, lineno, fields = pending
    more = next(rows, None)
    if more is not None and _footer_like(fields, lay.decimal):
        # text to the end (a footer of a few lines, 'End of file' / 'Exported by Testlab', also a label with
        # its value, 'Number of samples 245760') is no second run: refused as one, where a one-line footer was
        # read with a warning (session 19's ingest review and its verification)
        after = [more] + [r for _, r in zip(range(FOOTER_MAX_LINES), rows)]
        if len(after) < FOOTER_MAX_LINES and all(_footer_like(_split(t, lay.delimiter), lay.decimal)
                                                 or not t.strip() for _, _, t in after):
            text = [" ".join(f for f in fields if f)] + [t.strip() for _, _, t in after if t.strip()]
            stated = _stated_count([(lineno, fields)] + [(ln, _split(t, lay.delimiter)) for _, ln, t in after],
                                   lay.decimal)
            return (np.array(good, dtype=np.float64).reshape(-1, lay.n_fields),
                    (lineno, len(fields), (text[0][:60], len(text), stated)))
    if more is not None and (_text_only(fields, lay.decimal)
                             or (_labelled(fields, lay.decimal) and len(fields) != lay.n_fields)):
        shown = lay.delimiter.join(fields) if lay.delimiter != _WS else " ".join(fields)
        shown = shown.replace("\t", " ")
        raise DataError(f"{lay.path}: line {lineno} is text, not a data row ('{shown[:60]}'), after {row} data rows, "
                        "and more lines follow: a second header (another run or block in the same file) or text "
                        "inside the data. drillproc reads one run per file: export each run to its own file, or "
                        f"split this one before line {lineno}.")
    if (more is not None or len(fields) >= lay.n_fields) and not (more is None and _labelled(fields, lay.decimal)):
        short = len(fields) < lay.n_fields
        j = len(fields) if short else next((j for j, f in enumerate(fields) if f == "" and j not in lay.dropped),
                                           None)
        if j is not None and more is not None and (not short or j == lay.n_fields - 1):
            # a marker or status column, empty in most rows: "Repair the export (or remove the row)" was
            # no advice for it (session 20's verification review); nor, where the export strips the trailing
            # delimiter of a row whose last column ('Marker') is empty, "the row has 5 of 6 fields" (session 21)
            seen = [fields] + [_split(t, lay.delimiter) for _, _, t in
                               [more] + [r for _, r in zip(range(NUMBERLESS_ROWS - 2), rows)]]
            empty = sum(j >= len(f) or f[j] == "" for f in seen)
            # ... or half filled, or so named: not a pressure or the time column, empty in a quarter of the rows
            # or more, or named as markers ('Marker', 'Status', 'Event'), which were given the advice for a
            # damaged row (session 21)
            samples = _samples_column(lay, columns, j)
            often = 4 * empty >= len(seen)
            named = not samples and _marker_name(columns[j].name)
            if 2 * empty > len(seen) or (not samples and (often or named)):
                why = f": {'' if often else 'by its name '}a marker or status column, not samples"
                cell = "no field (the row ends before it)" if short else "empty cell"
                raise worded(DataError, lambda w: f"{lay.path}: line {lineno}, column {j + 1} "
                             f"('{columns[j].label}'): {cell}, and the column is empty in {empty} of the {len(seen)} "
                             f"rows from there{why}. drillproc reads columns of numbers only: "
                             f"{_leave_out(lay, columns, j, w)}.")
        if short:
            missing = lay.n_fields - len(fields)
            j = len(fields)
            raise DataError(f"{lay.path}: line {lineno}, column {j + 1} ('{columns[j].label}'): empty cell "
                            f"(the row has {len(fields)} of {lay.n_fields} fields, {missing} missing). "
                            "Repair the export.")
        _parse_row(fields, lay, lineno, columns)  # raises with the line and column
        raise DataError(f"{lay.path}: line {lineno} cannot be parsed: {pandas_error}")
    # (a word, not a number cut inside its exponent such as '1.2e'; or a label with its value)
    wordy = ((_text_only(fields, lay.decimal) and any(len(re.findall(r"[^\W\d_]", f)) >= 2 for f in fields))
             or _labelled(fields, lay.decimal))
    stated = _stated_count([(lineno, fields)], lay.decimal) if wordy else None
    footer = (" ".join(f for f in fields if f)[:60], 1, stated) if wordy else None
    return np.array(good, dtype=np.float64).reshape(-1, lay.n_fields), (lineno, len(fields), footer)


#: header and footer labels (normalised, :func:`~pipeline.io._common.norm_key`) that state the number of samples
#: per channel; a number under any other label ('Run 3', 'Channels 4', 'Number of values') is not taken for one
_SAMPLE_COUNT_KEYS = ("numberofsamples", "numsamples", "nsamples", "samples", "samplecount", "noofsamples",
                      "samplesperchannel", "numberofpoints", "numpoints", "npoints", "points", "noofpoints",
                      "pointcount", "totalsamples", "totalnumberofsamples")
#: a footer line of a label and a whole number: 'Number of samples 245760', 'Samples: 245760', 'No. of points = 10',
#: the number perhaps in digit groups ('Samples: 19 000', 'Number of samples = 20.400': :func:`_count_value`)
_LABELLED_COUNT = re.compile(r"^[#%]?\s*(?P<label>[^\W\d][^\d]*?)\s*[:=]?\s*"
                             r"(?P<count>\d{1,3}(?:[ \u00a0\u202f'\u2019.,]\d{3})+|\d+(?:[.,]\d+)?)$")
#: a whole number in digit groups of one mark (after the marks that are never decimal marks are gone)
_GROUPED_COUNT = re.compile(r"\d{1,3}(?P<mark>[.,])\d{3}(?:(?P=mark)\d{3})*")
#: a number at the start of a header value ('20 000', '245760 samples', '1,5')
_COUNT_NUMBER = re.compile(r"\+?(\d+(?:[.,]\d+)*)")


def _count_value(text, decimal: str | None = None) -> int | None:
    """The number of samples ``text`` states, read with its digit groups, or None where it states none for sure.

    'Number of samples 20,000' warned "the header says 20 samples", '19 000' 19 (session 21). A space,
    no-break space or apostrophe between digit groups is a group mark as in a header's sample rate
    (:func:`~pipeline.io._common.ungroup`); so is the one of ``.``/``,`` that is not the file's ``decimal``
    mark. Where that mark may be the decimal mark (it is the file's, or ``decimal`` is unknown), a count,
    which is whole, is read in groups only when the decimal reading is no whole number ('20.400' is 20400,
    never 20.4 samples); '20.000', 20 or 20000, is no count.

    Parameters
    ----------
    text : str or number
        A header value or a footer's count, as written.
    decimal : str, optional
        The file's decimal mark, ``"."`` or ``","``; None where it is not known.

    Returns
    -------
    int or None
        A positive count; None for no number, a fraction, zero or an ambiguous grouping.
    """
    if isinstance(text, (int, float, np.integer, np.floating)) and not isinstance(text, bool):
        return int(text) if text > 0 and float(text).is_integer() else None
    m = _COUNT_NUMBER.match(_common.ungroup(str(text).strip(), None))     # ('-20' is none)
    if m is None:
        return None
    number = m.group(1)
    grouped = _GROUPED_COUNT.fullmatch(number)
    if grouped is not None:
        whole = int(re.sub(r"[.,]", "", number))
        mark = grouped.group("mark")
        if decimal is not None and mark != decimal:
            return whole                               # the other mark than the decimal one: a group mark
        if number.count(mark) > 1:
            return whole                               # '1.234.567': no decimal number has two marks
        return None if float(number.replace(",", ".")).is_integer() else whole
    if number.count(".") + number.count(",") > 1:
        return None
    value = float(number.replace(",", "."))
    return int(value) if value > 0 and value.is_integer() else None


def _stated_count(footer: list, decimal: str | None = None):
    """``(line, label, count)`` of the first footer line that states the number of samples, or None.

    Parameters
    ----------
    footer : list of tuple of (int, list of str)
        Each footer line's number (1-based) and fields.
    decimal : str, optional
        The file's decimal mark, which tells a digit-group mark in the count (:func:`_count_value`).

    Returns
    -------
    tuple of (int, str, int) or None
    """
    for lineno, fields in footer:
        m = _LABELLED_COUNT.match(" ".join(f for f in fields if f).strip())
        if m and _common.norm_key(m.group("label")) in _SAMPLE_COUNT_KEYS:
            count = _count_value(m.group("count"), decimal)
            if count is not None:
                return lineno, m.group("label"), count
    return None


def _declared_samples(header: dict, decimal: str | None = None):
    """(key, count) of a header line that states the number of samples, or None; ``decimal``, the file's decimal
    mark, tells a digit-group mark in it (:func:`_count_value`)."""
    for key, value in header.items():
        if _common.norm_key(key) in _SAMPLE_COUNT_KEYS:
            count = _count_value(value, decimal)
            if count is not None:
                return key, count
    return None


def open_source(path, *, format_name: str = NAME, drop=None, **options) -> Source:
    """Describe a text export as a :class:`~pipeline.io._common.Source` (data streamed in blocks).

    Parameters
    ----------
    path : str or Path
        The text export, plain or compressed.
    format_name : str, default "testlab-text"
        Registry name recorded in the Source (``"csv"`` for :mod:`pipeline.io.csv_plain`).
    drop : iterable of str, optional
        Columns to leave out, by label or name (``"Marker"``) or number among the data columns
        (``"#5"``), the time column too: they are parsed as text that nothing reads, so that words,
        empty cells or clock times there refuse nothing (:func:`analyse`); listed in ``Source.dropped``.
    **options
        Accepted and ignored (the reader options are applied by
        :func:`~pipeline.io._common.read_source`).

    Returns
    -------
    Source
        Data columns (time column excluded), rate evidence from the header, a ``blocks()``
        generator parsing the numeric rows in pieces of :data:`CHUNK_BYTES` (time in s), and
        locators naming file lines for messages.

    Raises
    ------
    FormatError
        Not a text export (:func:`analyse`).
    ChannelError
        A ``drop`` that names no column or several, or every data column.
    DataError, UnitError
        A names or units row that does not match the data, or a time column with an unknown unit;
        a bad cell or row when the blocks are read.
    """
    lay = analyse(path, drop or ())
    if lay.problem is not None:
        # (a fresh one: the layout is cached; with its command-line form, where it has one)
        raise type(lay.problem)(str(lay.problem), cli=getattr(lay.problem, "cli", None))
    path = Path(path)
    all_cols = lay.columns
    ti = lay.time_index if lay.time_index not in lay.dropped else None
    used = [j for j in range(lay.n_fields) if j not in lay.dropped]      # the fields parsed as numbers
    data_idx = [j for j in used if j != ti]
    if lay.time_index is not None and lay.n_fields == 1:
        # it was "--drop leaves none of the channels of timeonly.csv ()", without a --drop (session 25's audit)
        where = f" (line {lay.names_row + 1})" if lay.names_row is not None else ""
        raise DataError(f"{path}: the file has no data column besides its time column '{all_cols[0].label}'{where}, "
                        "so there is no channel to read. Export the pressures together with the time.")
    if not data_idx:
        raise worded(ChannelError, lambda w: f"{w['option']('drop')} leaves none of the channels of {path} "
                     f"({', '.join(repr(all_cols[j].label) for j in range(lay.n_fields) if j != ti)}): leave one or "
                     "more of them in.")
    columns = [all_cols[j] for j in data_idx]
    t_pos = used.index(ti) if ti is not None else None       # positions among the parsed fields
    data_pos = [used.index(j) for j in data_idx]
    numbers = _data_numbers(lay)
    dropped = None
    if drop:
        dropped = [{"source_name": all_cols[j].label, "given": given, "column": numbers[j], "file_column": j + 1}
                   | ({"time_column": True} if j == lay.time_index else {})
                   for j, given in zip(lay.dropped, lay.drop_given)]
    lines = _Lines(lay)
    block_starts: list = []            # (first row, byte offset) of each block parsed, for blank_before

    def unended_row(raw: bytes) -> bool:
        """Whether ``raw``, the file's last line without a line end, is a whole row of numbers (else the
        parser and :func:`_diagnose` judge it as before: a short row, a footer, a bad cell)."""
        fields = _split(raw.decode(lines.encoding, errors="replace"), lay.delimiter)
        if lay.trailing_delimiter and fields and fields[-1] == "":
            fields = fields[:-1]
        return len(fields) == lay.n_fields and all(j in lay.dropped or (f != "" and _is_number(f, lay.decimal))
                                                   for j, f in enumerate(fields))

    def blocks():
        read_kw = dict(sep=r"\s+" if lay.delimiter == _WS else lay.delimiter, decimal=lay.decimal, header=None,
                       dtype=np.float64, engine="c", keep_default_na=False,
                       na_values=NAN_TOKENS, skip_blank_lines=True, encoding="latin-1", index_col=False)
        if lay.trailing_delimiter:
            read_kw["usecols"] = list(range(lay.n_fields))
        select = None
        if lay.dropped:
            # read as text and not kept: not usecols, with which a row of extra fields passed without a word
            read_kw["dtype"] = {j: object if j in lay.dropped else np.float64 for j in range(lay.n_fields)}
            select = (lay.n_fields, used)
            if lay.n_fields - 1 in lay.dropped:
                # the width, not that of the first row: an export that strips the trailing delimiter of rows
                # whose last column ('Marker') is empty starts with a row one field short (session 21)
                read_kw["names"] = list(range(lay.n_fields))
        n_done = 0
        truncated = None
        held = []                      # an unterminated last row of numbers, held back (unended_row)
        block_starts.clear()
        # columns as a slice where they are consecutive: the block's columns stay views (no copy)
        if data_pos == list(range(len(used))):
            keep = slice(None)
        elif data_pos == list(range(data_pos[0], data_pos[-1] + 1)):
            keep = slice(data_pos[0], data_pos[-1] + 1)
        else:
            keep = data_pos
        with _open(lay) as fh:
            for _ in range(lay.data_start):
                fh.readline()
            # blank lines are looked for in every block only without a time column (~5 % of the parse);
            # with one, only where a time step of 1.5-2 intervals asks (Source.blank_before)
            for chunk, at, after_blank in _parsed_blocks(fh, read_kw, delimiter=lay.delimiter if ti is None else None,
                                                         select=select, hold=unended_row, held=held):
                block_starts.append((n_done, at))
                if isinstance(chunk, Exception) or chunk.shape[1] != len(used):
                    values, truncated = _diagnose(lay, n_done, all_cols,
                                                  chunk if isinstance(chunk, Exception) else ValueError("field count"),
                                                  at)
                    if lay.dropped:
                        values = values[:, used]
                else:
                    values = chunk
                if values.shape[0]:
                    t = None
                    if t_pos is not None:
                        t = values[:, t_pos] * lay.time_scale if lay.time_scale != 1.0 else values[:, t_pos]
                    if after_blank is not None and values is not chunk:
                        after_blank = after_blank[after_blank < values.shape[0]]
                    yield Block(values[:, keep], t, after_blank if after_blank is not None and after_blank.size
                                else None)
                n_done += values.shape[0]
                if truncated:
                    break
        if truncated:
            lineno, nf, footer = truncated
            stated = footer[2] if footer is not None else None
            if stated is not None and stated[2] != n_done:
                # 'Number of samples 400' after 300 data rows was read as the 300 with a note of text after
                # the data (session 21): rows lost inside the export, or another run's footer
                at, label, count = stated
                raise DataError(f"{path}: line {at} ('{label}') states {count} samples, but the file holds "
                                f"{n_done} data rows (from line {lay.data_start + 1}): the export may be truncated "
                                "or damaged. Export the recording again.")
            if footer is not None:
                what = (f"the last line (line {lineno}, '{footer[0]}') is" if footer[1] == 1 else
                        f"the last {footer[1]} lines (from line {lineno}, '{footer[0]}') are")
                warnings.warn(f"{path}: {what} text after the data, not "
                              f"{'a data row' if footer[1] == 1 else 'data rows'}: kept the {n_done} data rows above "
                              "it.", DrillprocWarning, stacklevel=2)
            else:
                warnings.warn(f"{path}: the last row (line {lineno}) is truncated ({nf} of {lay.n_fields} fields): "
                              f"kept {n_done} complete rows, dropped 1.", DrillprocWarning, stacklevel=2)
        elif held:
            # the file ends inside a row: a copy cut inside the last value ('16.084068' -> '1') was read as a
            # wrong sample without a word (session 25's audit); every exporter ends its rows with a line end
            tail, at = held[0]
            lineno = next((ln for _, ln, _ in lines.rows(n_done, at)), None)
            shown = tail.decode(lines.encoding, errors="replace").strip()
            shown = shown if len(shown) <= 40 else "..." + shown[-37:]
            warnings.warn(f"{path}: the last row (line {lineno}, '{shown}') has no line end, so the file may have "
                          f"been cut inside its last value: kept {n_done} complete rows, dropped 1. If the export is "
                          "complete, end the file with a line end to keep the row.", DrillprocWarning, stacklevel=2)
        declared = _declared_samples(lay.header, lay.decimal)
        if declared is not None and declared[1] != n_done:
            key, count = declared
            warnings.warn(f"{path}: the header says {count} samples ('{key}') but the file holds {n_done} "
                          f"data rows: the export is {'incomplete or was cut' if n_done < count else 'longer'}"
                          "; kept the rows that are there. Re-export if the recording should be complete.",
                          DrillprocWarning, stacklevel=2)

    header = dict(lay.header)
    # "Synthetic: yes", or drillproc's own first line of a CSV table ("# SYNTHETIC DATA: ...")
    synthetic = any((_common.norm_key(k) == "synthetic" and _common.truthy(v))
                    or _common.norm_key(k).lstrip("#") == "syntheticdata" for k, v in header.items())
    start_time = _common.start_time_from_header(header)
    notes = {"delimiter": _DELIM_NAMES[lay.delimiter], "decimal": lay.decimal, "encoding": lay.encoding,
             "compression": lay.compression, "data_start_line": lay.data_start + 1,
             "time_column": all_cols[ti].label if ti is not None else None}
    if lay.cr_lines:
        notes["line_ends"] = "CR (classic Mac OS)"
    def guarded_blocks():
        try:
            yield from blocks()
        except _common.DECOMPRESSION_ERRORS as exc:
            raise _common.damaged_compression(path, lay.compression, exc) from None

    source = Source(path, format_name, columns, guarded_blocks if lay.compression else blocks, rates=lay.rates, has_time=ti is not None, header=header,
                  start_time=start_time, synthetic=synthetic, notes=notes, locate=lines.line_of,
                    locate_gap=lines.gap_before,
                    blank_before=(lambda row: lines.blank_before(row, block_starts)) if ti is not None else None,
                    time_where=(f"the time column '{all_cols[ti].label}'" if ti is not None else "the time column")
                    + (f" (column 1, taken for time: the header's CHANNELNAME names {lay.n_fields - 1} channels for "
                       f"{lay.n_fields} columns)" if ti is not None and lay.time_from_block else ""),
                    time_inferred=ti is not None and lay.time_from_block,
                    bad_rates=list(lay.bad_rates), time_unitless=ti is not None and not all_cols[ti].unit,
                    dropped=dropped, column_numbers=[numbers[j] for j in data_idx] if lay.dropped else None)
    return source


def read(path, **options):
    """Read a text export into a :class:`~pipeline.recording.Recording` (see :func:`pipeline.io._common.read_source`).

    Parameters
    ----------
    path : str or Path
        The text export, plain or compressed.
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
        See :func:`open_source` and :func:`pipeline.io._common.process`.
    """
    return _common.read_source(open_source(path, drop=options.get("drop")), **options)
