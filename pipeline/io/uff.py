"""Reader for Universal File Format (UFF/UNV) dataset 58 time histories, ASCII and binary (58b).

The universal export of Testlab. Each dataset 58 with function type 1 (time response)
or an abscissa in seconds is one channel; its name is the response entity name
(``rsp_ent_name``, else ID line 1), its unit the ordinate units label, the rate
``1 / abscissa_inc`` snapped to the nominal rate (an increment printed as 4.88281E-06 s
is 204800 Hz). A file with no time history (geometry, units, FRFs only) is refused.

The data are streamed: the datasets are found by their ``'    -1'`` delimiters, read
from the file in pieces as pyuff finds them; the 11 header records of each dataset 58
are parsed by pyuff's own dataset-58 parser; the data (record 12 on) are read block by
block, each channel from its own place in the file, so memory stays bounded whatever the
file's size. The values are those pyuff returns, bit for bit (its field widths and its
handling of a partly filled last line, byte order and word size are mirrored). Layouts
that stream (record 7's ordinate data type and abscissa spacing):

* ASCII 58, real single (type 2): 6E13.5 per line, even or uneven abscissa (x, y pairs);
* ASCII 58, real double (type 4): 4E20.12 per line (even), 2(E13.5, E20.12) (uneven);
* binary 58b, real single or double (types 2, 4), either byte order, even or uneven.

Fixed-width fields are cut at their columns, so values written without a space between
them read. Everything else (complex data, types other than 2 and 4, an abscissa spacing
other than 0 or 1, a header that pyuff cannot parse, a dataset without data lines, a
binary dataset whose size disagrees with record 7, functions of different lengths) is
read as before, whole, by ``pyuff.UFF(path).read_sets()`` - which also gives those
files their errors; ``provenance["reader"]["data"]`` says which path read the file.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import DataError, DrillprocWarning, FormatError
from . import _common
from ._common import Block, Column, Source

NAME = "uff"
DESCRIPTION = "Universal File Format dataset 58/58b time histories (Testlab universal export)"

BLOCK = 1 << 18

#: Dataset 58 record 6 field 1, the function type (the UFF dataset 58 table, as in pyuff's dataset-58 docs).
FUNCTION_TYPES = {
    0: "general or unknown", 1: "time response", 2: "auto spectrum", 3: "cross spectrum",
    4: "frequency response function", 5: "transmissibility", 6: "coherence", 7: "auto correlation",
    8: "cross correlation", 9: "power spectral density", 10: "energy spectral density",
    11: "probability density function", 12: "spectrum", 13: "cumulative frequency distribution",
    14: "peaks valley", 15: "stress/cycles", 16: "strain/cycles", 17: "orbit", 18: "mode indicator function",
    19: "force pattern", 20: "partial power", 21: "partial coherence", 22: "eigenvalue", 23: "eigenvector",
    24: "shock response spectrum", 25: "finite impulse response filter", 26: "multiple coherence",
    27: "order function",
}


def sniff(path) -> bool:
    """A '-1' delimiter line followed by a dataset number (e.g. '58', '58b', '151').

    Only the first 512 bytes are read (a compressed UFF file is not recognised).

    Parameters
    ----------
    path : str or Path
        The file to probe.

    Returns
    -------
    bool
        False also for a file that cannot be read.
    """
    try:
        with open(path, "rb") as fh:
            head = fh.read(512)
    except OSError:
        return False
    lines = [ln.strip() for ln in head.split(b"\n") if ln.strip()]
    if len(lines) < 2 or lines[0] != b"-1":
        return False
    first = lines[1].split()[0] if lines[1].split() else b""
    return first.rstrip(b"bB").isdigit()


def _clean(text) -> str:
    s = str(text or "").strip()
    return "" if s.upper() == "NONE" else s


_MARK = b"    -1"
#: Bytes read at a time when the file is scanned for delimiters (and when a dataset's data are read).
SCAN_BYTES = 1 << 22
#: Bytes of ASCII data parsed at a time per channel (cut at a line end).
CHUNK_BYTES = 1 << 20


def _is_mark(data, ind: int, size: int) -> bool:
    """pyuff's test of a ``'    -1'`` at ``ind`` of ``data`` (``size``: length of the whole file)."""
    end = ind + len(_MARK)
    return (end == size or (end < size and data[end] in (10, 13))
            or (ind + 80 < size and data[end:ind + 80] == b" " * (80 - len(_MARK))))


def _delimiters(path) -> list[int]:
    """Offsets of the dataset delimiter lines (``'    -1'``), found as pyuff finds them.

    A dataset starts and ends with one; pyuff pairs them and silently leaves out an
    unpaired last one, i.e. the dataset a truncated file ends inside. The file is read
    in pieces of :data:`SCAN_BYTES` (pyuff reads it whole).
    """
    found = []
    size = Path(path).stat().st_size
    with open(path, "rb") as fh:
        base, buf = 0, b""
        while True:
            new = fh.read(SCAN_BYTES)
            buf = buf + new if buf else new
            done = not new or base + len(buf) >= size
            # a mark is judged once the 80 bytes after it are in the buffer (or the file ends)
            limit = len(buf) if done else max(len(buf) - 81, 0)
            ind = buf.find(_MARK)
            while ind != -1 and ind < limit:
                if _is_mark(buf, ind, size - base):
                    found.append(base + ind)
                ind = buf.find(_MARK, ind + 1)
            if done:
                return found
            base += limit
            buf = buf[limit:]


def _read_at(path, offset: int, size: int) -> bytes:
    with open(path, "rb") as fh:
        fh.seek(offset)
        return fh.read(size)


def _line_at(path, offset: int) -> int:
    """1-based number of the line holding byte ``offset``."""
    count, left = 0, offset
    with open(path, "rb") as fh:
        while left > 0:
            piece = fh.read(min(left, SCAN_BYTES))
            if not piece:
                break
            count += piece.count(b"\n")
            left -= len(piece)
    return count + 1


def _check_complete(path) -> list[int]:
    """Refuse a file that ends inside a time-history dataset (a truncated copy or export).

    pyuff reads such a file without complaint and returns the datasets before the cut,
    so the cut channel and every later one would be missing without notice. Raises
    :class:`DataError` naming the dataset, its function and the line it starts at; an
    incomplete last dataset of another type (no time data) is a :class:`DrillprocWarning`.
    Returns the delimiter offsets (:func:`_delimiters`).
    """
    marks = _delimiters(path)
    if len(marks) % 2 == 0:
        return marks
    start = marks[-1]
    line = _line_at(path, start)
    head = _read_at(path, start, 1200).split(b"\n")
    number = len(marks) // 2 + 1
    # UTF-8 as pyuff decodes the intact file's records ('m/s²', not 'm/sÂ²'; session 25's audit)
    records = [r.decode("utf-8", errors="replace").rstrip("\r") for r in head[1:]]
    kind = records[0].strip().split()[0] if records and records[0].strip() else ""
    if kind and kind.rstrip("bB").isdigit() and kind.rstrip("bB") != "58":
        warnings.warn(f"{path}: the file ends inside dataset {number} (type {kind}, from line {line}): it was cut "
                      "short; that dataset holds no time data and is ignored. Copy or export the file again.",
                      DrillprocWarning, stacklevel=3)
        return marks
    what = f"type {kind}" if kind else "type unknown"
    if kind:
        # record 1 is ID line 1; record 6 holds the response entity name (columns 32-41); record 7 the count
        name = _clean(records[6][31:41]) if len(records) > 6 else ""
        name = name or (_clean(records[1]) if len(records) > 1 else "")
        count = records[7].split()[1] if len(records) > 7 and len(records[7].split()) > 1 else ""
        what += (f", function '{name}'" if name else "") + (f", {count} values declared" if count.isdigit() else "")
    raise DataError(f"{path}: the file ends inside dataset {number} ({what}, from line {line}): it has no closing "
                    f"'    -1' line, so the file was cut short and this channel (and any after it) is missing. "
                    "Copy or export the file again.")


# --- streaming: where each dataset's data are and how they are laid out -------------------------------
_HEAD_BYTES = 1 << 16          # enough for the 13 lines before the data of any dataset 58


@dataclass
class _Layout:
    """Where a dataset 58's data are in the file and how they are written.

    ``kind``: ``"E13"`` (6E13.5 lines), ``"E20"`` (4E20.12), ``"pair"`` (2(E13.5,E20.12)),
    ``"bin"`` (58b words of ``dtype``); ``start``/``stop``: byte range of record 12 on (the
    closing delimiter excluded); ``step``: values per sample (2 for uneven x, y pairs).
    """

    header: dict
    kind: str
    start: int
    stop: int
    step: int
    dtype: str | None = None
    count: int | None = None    # samples the data hold (binary: from the byte count)


def _set_type(lines) -> int:
    """The dataset type as pyuff's ``refresh`` reads it (0 where it cannot)."""
    try:
        return int(lines[1][0:6])
    except (IndexError, ValueError):
        return 0


def _plan(path, marks) -> tuple[list, list] | None:
    """(all dataset-58 headers, layouts of the time histories), or None where pyuff must read the file."""
    try:
        from pyuff.datasets.dataset_58 import _extract58
    except ImportError:         # (a pyuff without it: read as before)
        return None
    headers, layouts = [], []
    with open(path, "rb") as fh:
        for number, (si, nxt) in enumerate(zip(marks[0::2], marks[1::2]), 1):
            stop = nxt                       # pyuff's block is [si, nxt - 1] inclusive
            fh.seek(si)
            head = fh.read(min(stop - si, _HEAD_BYTES))
            if _set_type(head.splitlines()) != 58:
                continue
            lines = head.splitlines(True)
            if len(lines) < 14:              # no data line (or a header longer than _HEAD_BYTES)
                return None
            head13 = b"".join(lines[:13])
            try:
                header = _extract58(head13, header_only=True)
            except Exception:  # noqa: BLE001 - pyuff raises bare Exceptions: let it give its error
                return None
            header.pop("x", None)
            header.pop("data", None)
            header["_dataset"] = number
            headers.append(header)
            if not _is_time(header):
                continue
            layout = _layout_of(header, head13, si + len(head13), stop)
            if layout is None:
                return None
            layouts.append(layout)
    if not layouts:
        return None
    counts = {lay.count if lay.count is not None else int(lay.header["num_pts"]) for lay in layouts}
    if len(counts) != 1 or any(lay.count is not None and lay.count != int(lay.header["num_pts"])
                               for lay in layouts):
        return None                          # pyuff's path reports the lengths
    return headers, layouts


def _layout_of(header: dict, head13: bytes, start: int, stop: int) -> _Layout | None:
    ordinate = int(header.get("ord_data_type", -1))
    spacing = int(header.get("abscissa_spacing", -1))
    if ordinate not in (2, 4) or spacing not in (0, 1):
        return None
    step = 2 if spacing == 0 else 1
    if header.get("binary"):
        order = "<" if header.get("byte_ordering") == 1 else ">"
        dtype = order + ("f4" if ordinate == 2 else "f8")
        words = (stop - start) // np.dtype(dtype).itemsize
        return _Layout(header, "bin", start, stop, step, dtype, words // step)
    # pyuff splits the decoded text (str.splitlines: also at \f, \x1c, U+2028 ...); the data must
    # start where the 13 byte lines end
    if len(head13.decode("utf-8", errors="replace").splitlines(True)) != 13 or stop <= start:
        return None
    kind = "E13" if ordinate == 2 else ("E20" if spacing == 1 else "pair")
    return _Layout(header, kind, start, stop, step)


def _is_time(s: dict) -> bool:
    abscissa_unit = _clean(s.get("abscissa_axis_units_lab")).lower()
    return s.get("func_type") == 1 or abscissa_unit in ("s", "sec", "seconds")


# --- streaming: the data ------------------------------------------------------------------------------
_FIELD_CHARS = b"0123456789+-.Ee \r\n"
_BLANK13 = " " * 13


def _fast_values(body: bytes, kind: str) -> np.ndarray | None:
    """Values of ``body`` (whole lines of one length, plain number characters), or None.

    The fields are cut at pyuff's columns and converted by numpy's bytes-to-float cast,
    which parses each field as Python's ``float`` does. None: not such a piece, or a field
    that is not a number (the caller then parses it line by line as pyuff does).
    """
    if not body:
        return np.empty(0)
    width = body.find(b"\n") + 1
    if width == 0:
        return None
    n = len(body) // width
    if n * width != len(body) or body.count(b"\n") != n or body.translate(None, _FIELD_CHARS):
        return None
    rows = np.frombuffer(body, np.uint8).reshape(n, width)
    if not (rows[:, -1] == 10).all():
        return None
    cr = body.count(b"\r")
    if cr and not (cr == n and width >= 2 and (rows[:, -2] == 13).all()):
        return None
    try:
        if kind == "pair":
            cols = []
            for i in range(width // 33):
                cols.append(_fields(rows[:, 33 * i:33 * i + 13], 13))
                cols.append(_fields(rows[:, 33 * i + 13:33 * i + 33], 20))
            return np.column_stack(cols).ravel() if cols else np.empty(0)
        w = 13 if kind == "E13" else 20
        nf = width // w
        return _fields(rows[:, :nf * w], w).ravel()
    except ValueError:
        return None


def _fields(cols: np.ndarray, w: int) -> np.ndarray:
    """(n, k*w) bytes -> (n, k) float64: fields of ``w`` characters."""
    return np.ascontiguousarray(cols).view(f"S{w}").astype(np.float64)


def _line_values(text: bytes, kind: str, last: bool, where) -> np.ndarray:
    """pyuff's parse of data lines (decoded as it decodes them); ``last``: they end the dataset.

    In a 6E13.5 dataset pyuff skips blank fields of the last line only.
    """
    lines = text.decode("utf-8", errors="replace").splitlines(True)
    values = []
    for k, line in enumerate(lines):
        try:
            if kind == "E13":
                fields = [line[13 * i:13 * (i + 1)] for i in range(len(line) // 13)]
                if last and k == len(lines) - 1:
                    fields = [f for f in fields if f != _BLANK13]
            elif kind == "E20":
                fields = [line[20 * i:20 * (i + 1)] for i in range(len(line) // 20)]
            else:
                fields = [line[13 * (i + j) + 20 * i:13 * (i + 1) + 20 * (i + j)]
                          for i in range(len(line) // 33) for j in (0, 1)]
            values.extend(float(f) for f in fields)
        except ValueError:
            bad = next(f for f in fields if not _is_float(f))
            raise where(k, bad) from None
    return np.asarray(values, dtype=np.float64)


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


class _Channel:
    """The values of one dataset 58, read from the file in order, ``take(m)`` at a time."""

    def __init__(self, path, layout: _Layout, name: str):
        self.path, self.layout, self.name = path, layout, name
        self.pos = layout.start
        self.taken = 0                  # values handed out
        self._pending: list[np.ndarray] = []
        self._have = 0
        self._rest = b""
        self._done = False
        self._line = None               # line number of self.pos (counted when a message needs it)

    def _pieces(self, fh):
        """Next piece of ASCII data (whole lines), parsed; None at the end of the dataset."""
        lay = self.layout
        while not self._done:
            at = self.pos - len(self._rest)
            want = min(CHUNK_BYTES, lay.stop - self.pos)
            fh.seek(self.pos)
            data = fh.read(want)
            self.pos += len(data)
            buf = self._rest + data if self._rest else data
            if self.pos >= lay.stop or not data:
                self._done = True
                self._rest = b""
                # the last line (pyuff treats it on its own) is split off by bytes: its lines are
                # the last of the decoded text
                cut = buf.rfind(b"\n", 0, len(buf) - 1) + 1
                body, tail = buf[:cut], buf[cut:]
                out = self._parse(body, at, False)
                if tail:
                    out = np.concatenate([out, self._parse(tail, at + cut, True)])
                return out
            cut = buf.rfind(b"\n") + 1 or buf.rfind(b"\r", 0, len(buf) - 1) + 1
            if cut == 0:
                self._rest = buf
                continue
            self._rest = buf[cut:]
            return self._parse(buf[:cut], at, False)
        return None

    def _parse(self, piece: bytes, at: int, last: bool) -> np.ndarray:
        values = None if last else _fast_values(piece, self.layout.kind)
        if values is None:
            values = _line_values(piece, self.layout.kind, last, lambda k, bad: self._bad(at, k, bad))
        return values

    def _bad(self, at: int, k: int, field: str):
        line = _line_at(self.path, at) + k
        return FormatError(f"{self.path}: line {line} (dataset 58 function '{self.name}'): '{field.strip()}' is "
                           "not a number in its fixed-width field. The file is damaged; copy or export it again.")

    def take(self, fh, m: int) -> np.ndarray:
        """The next ``m`` values (fewer where the dataset ends first).

        Parameters
        ----------
        fh : binary file object
            The UFF file, open for reading (the channel seeks to its own place in it).
        m : int
            Number of values wanted (x and y counted separately for uneven spacing).

        Returns
        -------
        ndarray, shape (k,)
            float64, ``k <= m``, in the file's ordinate unit.
        """
        lay = self.layout
        if lay.kind == "bin":
            size = np.dtype(lay.dtype).itemsize
            m = max(0, min(m, (lay.stop - self.pos) // size))
            fh.seek(self.pos)
            raw = fh.read(m * size)
            self.pos += len(raw)
            out = np.frombuffer(raw, dtype=lay.dtype, count=len(raw) // size).astype(np.float64)
            self.taken += len(out)
            return out
        while self._have < m:
            more = self._pieces(fh)
            if more is None:
                break
            if len(more):
                self._pending.append(more)
                self._have += len(more)
        if not self._pending:
            return np.empty(0)
        joined = np.concatenate(self._pending) if len(self._pending) > 1 else self._pending[0]
        out, left = joined[:m], joined[m:]
        self._pending = [left] if len(left) else []
        self._have = len(left)
        self.taken += len(out)
        return out

    def remaining(self, fh) -> int:
        """Values not taken yet (reads the rest of the dataset).

        Parameters
        ----------
        fh : binary file object
            The UFF file, open for reading.

        Returns
        -------
        int
        """
        left = self._have
        if self.layout.kind == "bin":
            return left + (self.layout.stop - self.pos) // np.dtype(self.layout.dtype).itemsize
        while True:
            more = self._pieces(fh)
            if more is None:
                return left
            left += len(more)


def _stream_blocks(path, layouts: list[_Layout], names: list[str], n: int, uneven: bool, time_factor: float = 1.0):
    """Blocks of :data:`BLOCK` samples of every channel, read from each dataset in turn (uneven
    spacing: the abscissa, times ``time_factor`` to seconds, as the blocks' time column)."""

    def blocks():
        channels = [_Channel(path, lay, nm) for lay, nm in zip(layouts, names)]
        step = 2 if uneven else 1
        with open(path, "rb") as fh:
            for start in range(0, n, BLOCK):
                m = min(BLOCK, n - start)
                cols = [ch.take(fh, m * step) for ch in channels]
                if any(len(c) != m * step for c in cols):
                    _count_error(path, channels, fh, n)
                time = None
                if uneven:
                    time = _uneven_time(path, [c[0::2] for c in cols], names, time_factor, start)
                    cols = [c[1::2] for c in cols]
                yield Block(np.column_stack(cols), time)
            if any(ch.remaining(fh) for ch in channels):
                _count_error(path, channels, fh, n)

    return blocks


def _count_error(path, channels, fh, n: int):
    """The first channel whose values disagree with record 7 (as pyuff's path reports it)."""
    for ch in channels:
        held = (ch.taken + ch.remaining(fh)) // ch.layout.step
        if held != n:
            raise DataError(f"{path}: dataset 58 function '{ch.name}' declares {n} values (record 7) but "
                            f"holds {held}: the file is damaged. Copy or export it again.")
    raise DataError(f"{path}: the dataset 58 functions do not hold the {n} values their record 7 declares.")


def _load_sets(path, checked: bool = False):
    """Every dataset 58 of the file, data included, read whole by pyuff."""
    import pyuff

    if not checked:
        _check_complete(path)
    try:
        uff = pyuff.UFF(str(path))
        types = [int(t) for t in np.atleast_1d(uff.get_set_types())]
    except Exception as exc:  # noqa: BLE001 - pyuff raises bare Exceptions
        raise FormatError(f"{path}: not a readable UFF file ({exc}).") from exc
    if not types:
        raise FormatError(f"{path}: no UFF dataset found (no '    -1' delimiter lines): this is not a UFF file.")
    if 58 not in types:
        listed = ", ".join(str(t) for t in dict.fromkeys(types)) or "none"
        raise FormatError(f"{path}: this UFF file holds no time history (no dataset 58; it has dataset types "
                          f"{listed}). Export the time data from Testlab as UFF 58 (time histories).")
    indices = [i for i, t in enumerate(types) if t == 58]
    try:
        sets = uff.read_sets(indices)
    except Exception as exc:  # noqa: BLE001
        raise FormatError(f"{path}: dataset 58 cannot be read ({exc}).") from exc
    sets = [sets] if isinstance(sets, dict) else list(sets)
    for i, s in zip(indices, sets):
        s["_dataset"] = i + 1
    return sets


def open_source(path, **options) -> Source:
    """Describe a UFF 58 file as a :class:`~pipeline.io._common.Source` (data streamed where the layout allows).

    Parameters
    ----------
    path : str or Path
        The UFF file (ASCII 58 or binary 58b).
    **options
        Accepted and ignored (applied by :func:`~pipeline.io._common.read_source`).

    Returns
    -------
    Source
        One column per time history (name from ``rsp_ent_name`` or ID line 1, unit from the
        ordinate units label), rate evidence from the abscissa increment, and the abscissa as
        time column for uneven spacing.

    Raises
    ------
    FormatError
        A truncated file, no readable dataset 58, no time history, complex data, mixed abscissa
        spacing, functions of different lengths, channels not starting at one time, or a NaN
        abscissa start.
    DataError
        A function holding other than the values its record 7 declares.
    """
    path = Path(path)
    marks = _check_complete(path)
    plan = _plan(path, marks)
    if plan is None:
        return _pyuff_source(path, _load_sets(path, checked=True))
    headers, layouts = plan
    time_sets = [lay.header for lay in layouts]
    names = _names(time_sets)
    n = layouts[0].count if layouts[0].count is not None else int(layouts[0].header["num_pts"])
    uneven = _uneven(path, time_sets)
    blocks = _stream_blocks(path, layouts, names, n, uneven, _abscissa_factor(time_sets[0]))
    return _describe(path, time_sets, names, blocks, uneven, "streamed", functions=headers)


def _pyuff_source(path: Path, sets: list) -> Source:
    """The file as pyuff read it whole (the layouts the streaming parser leaves to pyuff)."""
    time_sets = [s for s in sets if _is_time(s)]
    if not time_sets:
        raise FormatError(_no_time_history(path, sets))
    for s in time_sets:
        if np.iscomplexobj(s["data"]):
            raise FormatError(f"{path}: function '{_clean(s.get('id1'))}' is complex; time histories are real.")
        declared = s.get("num_pts")
        if declared is not None and int(declared) != len(s["data"]):
            name = _clean(s.get("rsp_ent_name")) or _clean(s.get("id1"))
            raise DataError(f"{path}: dataset 58 function '{name}' declares {int(declared)} values (record 7) but "
                            f"holds {len(s['data'])}: the file is damaged. Copy or export it again.")
    lengths = {len(s["data"]) for s in time_sets}
    if len(lengths) != 1:
        raise FormatError(f"{path}: the time histories differ in length ({sorted(lengths)} samples); drillproc "
                          "needs channels of one length and rate.")
    names = _names(time_sets)
    uneven = _uneven(path, time_sets)
    n = lengths.pop()
    data = np.column_stack([np.asarray(s["data"], dtype=np.float64) for s in time_sets])
    time = None
    if uneven:
        time = _uneven_time(path, [np.asarray(s["x"], dtype=np.float64) for s in time_sets], names,
                            _abscissa_factor(time_sets[0]), 0)

    def blocks():
        for start in range(0, n, BLOCK):
            stop = min(start + BLOCK, n)
            yield Block(data[start:stop], None if time is None else time[start:stop])

    return _describe(path, time_sets, names, blocks, uneven, "pyuff (whole file)", functions=sets)


def function_type(code) -> str:
    """``"4 (frequency response function)"``: a UFF 58 function type code by number and name.

    Also used by the mat reader for a numeric ``function_record.type``.

    Parameters
    ----------
    code : int, float or str
        The function type code.

    Returns
    -------
    str
        E.g. ``"1 (time response)"``; a code that is no integer or not in :data:`FUNCTION_TYPES`
        is described as such.
    """
    try:
        number = float(code)
    except (TypeError, ValueError):
        return f"{code!r} (not a function type code)"
    if not number.is_integer():
        return f"{number:g} (not a function type code)"
    return f"{int(number)} ({FUNCTION_TYPES.get(int(number), 'not in the UFF 58 table')})"


def _function_type(code) -> str:
    """``"function type 4 (frequency response function)"`` for record 6's function type ``code``."""
    return f"function type {function_type(code)}"


def _dataset(s: dict, name: str) -> str:
    """``"dataset 3 (channel 'P2')"``: its place among the file's datasets (1-based) and its channel name."""
    return f"dataset {s.get('_dataset', '?')} (channel '{name}')"


def _kinds(sets: list) -> str:
    """``"dataset 3 is 4 (frequency response function); datasets 4 and 5 are 2 (auto spectrum)"``."""
    kinds: dict[str, list[str]] = {}
    for s, name in zip(sets, _names(sets)):
        kinds.setdefault(_function_type(s.get("func_type")), []).append(_dataset(s, name)[len("dataset "):])
    parts = []
    for kind, which in kinds.items():
        shown = which if len(which) <= 4 else which[:3] + [f"{len(which) - 3} more"]
        listed = shown[0] if len(shown) == 1 else ", ".join(shown[:-1]) + " and " + shown[-1]
        parts.append(f"dataset {listed} is {kind}" if len(which) == 1 else f"datasets {listed} are {kind}")
    return "; ".join(parts)


def _no_time_history(path, sets: list) -> str:
    """The refusal of a file whose dataset-58 functions are all something else than time histories."""
    return (f"{path}: no time history in this UFF file: {_kinds(sets)}. drillproc reads time histories "
            "(function type 1, time response): export the time data from Testlab as UFF 58 time histories.")


def _skipped(path, sets: list) -> list[str]:
    """Warn of the dataset-58 functions beside the time histories that are not read; their descriptions."""
    others = [s for s in sets if not _is_time(s)]
    if not others:
        return []
    warnings.warn(f"{path}: {_kinds(others)}: not a time history, so not read (drillproc reads the time "
                  "histories of the file only).", DrillprocWarning, stacklevel=3)
    return [_kinds([s]) for s in others]


def _check_abscissa_start(path, time_sets: list, names: list):
    """Refuse a time history whose abscissa start (record 7, the time of its first sample) is NaN or infinite."""
    for s, name in zip(time_sets, names):
        start = s.get("abscissa_min")
        if start is not None and not math.isfinite(float(start)):
            raise FormatError(f"{path}: {_dataset(s, name)}: the abscissa start (record 7, the time of the first "
                              f"sample) is {float(start)}: the file is corrupted. Copy or export it again.")


def _names(time_sets: list) -> list[str]:
    """Response entity name, else ID line 1; duplicates get the ID line, else the first other ID line
    that tells them apart (``'P1 (Run 2)'``: a file holding several runs of the same channels), then a number."""
    ids = [_clean(s.get("id1")) for s in time_sets]
    names = [_clean(s.get("rsp_ent_name")) or ids[i] or f"channel {i + 1}" for i, s in enumerate(time_sets)]
    # a response entity name that is ID line 1 cut to the field's 10 characters ('Pressure f' of 'Pressure
    # front chamber', as pyuff writes a long name) is no name of its own: the whole ID line is (session 19)
    names = [ids[i] if ids[i] and len(nm) == 10 and len(ids[i]) > 10 and ids[i].startswith(nm) else nm
             for i, nm in enumerate(names)]
    duplicated = [names.count(nm) > 1 for nm in names]
    for i, dup in enumerate(duplicated):
        if dup and ids[i] and ids.count(ids[i]) == 1:
            names[i] = ids[i]
    for base in dict.fromkeys(nm for nm in names if names.count(nm) > 1):
        same = [i for i, nm in enumerate(names) if nm == base]
        for key in ("id2", "id3", "id4", "id5"):
            tags = [_clean(time_sets[i].get(key)) for i in same]
            if all(tags) and len(set(tags)) == len(tags):
                for i, tag in zip(same, tags):
                    names[i] = f"{base} ({tag})"
                break
    seen: dict[str, int] = {}
    for i, nm in enumerate(names):
        if nm in seen:
            seen[nm] += 1
            names[i] = f"{nm} #{seen[nm]}"
        else:
            seen[nm] = 1
    return names


def _even(s: dict) -> bool:
    return int(s.get("abscissa_spacing", 1)) == 1


def _abscissa_factor(s: dict) -> float:
    """Factor from a function's abscissa unit (record 8 label) to seconds; 1 for none or ``NONE``."""
    return _common.time_unit_factor(_clean(s.get("abscissa_axis_units_lab")) or None) or 1.0


def _uneven_time(path, xs: list, names: list, factor: float, first: int) -> np.ndarray:
    """The time column, s, of unevenly spaced functions: the first one's abscissa ``xs[0]``.

    Every function's samples are paired by index with the first one's, so each must hold the same
    abscissa: one that is more than half a sample interval off (the median spacing of this stretch)
    pairs a P1 sample with a P2 sample of another instant. ``first`` is the index of the stretch's
    first sample, for the message. The even-spacing path converts its increment by the same unit.
    """
    x0 = np.asarray(xs[0], dtype=np.float64)
    if len(xs) > 1 and x0.size:
        steps = np.diff(x0)
        tol = 0.5 * float(np.median(np.abs(steps))) if steps.size else 0.0
        for x, name in zip(xs[1:], names[1:]):
            off = np.flatnonzero(np.abs(np.asarray(x, dtype=np.float64) - x0) > tol)
            if off.size:
                k = int(off[0])
                raise FormatError(f"{path}: dataset 58 function '{name}' has its sample {first + k + 1} at abscissa "
                                  f"{x[k]:.9g}, '{names[0]}' at {x0[k]:.9g}: the unevenly spaced functions do not "
                                  "share one abscissa, so their samples are not simultaneous. Export all channels "
                                  "on one time axis.")
    return x0 * factor


def _uneven(path, time_sets: list) -> bool:
    """True where the functions store their abscissa (x, y pairs); a mix of both is refused."""
    even = [_even(s) for s in time_sets]
    if not all(even) and any(even):
        raise FormatError(f"{path}: some functions have even and some uneven abscissa spacing; "
                          "export them separately.")
    return not all(even)


def _describe(path: Path, time_sets: list, names: list, blocks, uneven: bool, how: str,
              functions: list = ()) -> Source:
    """The Source of the time histories ``time_sets``; ``functions`` are all the file's dataset-58
    functions, of which those that are no time history are named in a warning (:func:`_skipped`)."""
    _check_abscissa_start(path, time_sets, names)
    columns = [Column(nm, nm, _clean(s.get("ordinate_axis_units_lab")) or None,
                      f"{_dataset(s, nm)}, record 9 ordinate units label") for nm, s in zip(names, time_sets)]
    rates, bad_rates = [], []
    seen_inc = set()
    for s, nm in zip(time_sets, names):
        if not _even(s):
            continue
        inc = float(s.get("abscissa_inc", 0.0))
        if not (math.isfinite(inc) and inc > 0):
            unit = _clean(s.get("abscissa_axis_units_lab")) or "s"
            bad_rates.append(f"the abscissa increment (record 7) of {_dataset(s, nm)} is {inc:g} {unit}, not a "
                             "positive time increment")
        elif inc not in seen_inc:
            seen_inc.add(inc)
            unit = _clean(s.get("abscissa_axis_units_lab"))
            factor = _common.time_unit_factor(unit or None) or 1.0
            rates.append({"fs": 1.0 / (inc * factor), "derived": True,
                          "where": f"the abscissa increment {inc:.6g} {unit if factor != 1.0 else 's'} of '{nm}'"})
    first = time_sets[0]
    header = {}
    for key in ("id1", "id2", "id3", "id4", "id5"):
        v = _clean(first.get(key))
        if v:
            header[f"UFF {key}"] = v
    header["UFF functions"] = len(time_sets)
    header["UFF binary"] = bool(first.get("binary"))
    synthetic = any("synthetic" in _clean(s.get(k)).lower() for s in time_sets for k in ("id1", "id2", "id4", "id5"))
    start_time = _common.iso_time(_clean(first.get("id3")))
    starts = {}
    for s, nm in zip(time_sets, names):
        factor = _common.time_unit_factor(_clean(s.get("abscissa_axis_units_lab")) or None) or 1.0
        starts[_dataset(s, nm)] = float(s.get("abscissa_min") or 0.0) * factor
    start_s = _common.check_simultaneous(path, starts, min((1.0 / r["fs"] for r in rates), default=None))
    notes = {"binary": bool(first.get("binary")), "functions": [_clean(s.get("id1")) for s in time_sets],
             "nodes": [f"{s.get('rsp_node')}:{s.get('rsp_dir')}" for s in time_sets], "data": how}
    if start_s:
        notes["x_start_value_s"] = start_s
    skipped = _skipped(path, list(functions))
    if skipped:
        notes["not_read"] = skipped
    return Source(path, NAME, columns, blocks, rates=rates, has_time=uneven, header=header,
                  start_time=start_time, synthetic=synthetic, notes=notes,
                  time_where="the UFF abscissa values", bad_rates=bad_rates)


def read(path, **options):
    """Read a UFF 58 file into a :class:`~pipeline.recording.Recording`.

    Parameters
    ----------
    path : str or Path
        The UFF file.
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
    return _common.read_source(open_source(path), **options)
