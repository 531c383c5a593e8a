"""Pieces shared by the export readers: transparent decompression, encodings,
channel mapping, unit handling, sample-rate resolution, time and gap checks.

Every reader describes its file as a :class:`Source` (columns with their
source names and units, rate evidence, header fields, and a generator of
numeric blocks). :func:`process` turns a Source into canonical channels block
by block, so the same code serves ``pipeline.read`` (in memory) and
``drillproc ingest`` (streamed into HDF5 in bounded memory).
"""

from __future__ import annotations

import bz2
import functools
import gzip
import logging
import lzma
import math
import re
import warnings
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

from .._words import count
from ..errors import WORDS, ChannelError, DataError, DrillprocError, DrillprocWarning, FormatError, UnitError, worded
from ..recording import PRESSURE_CHANNELS, ChannelInfo, Recording, file_sha256, now_iso
from ..units import (OTHER_UNITS, PRESSURE_UNITS, absolute_base, absolute_message, case_clash_message,
                     is_pressure_unit, known_units_text, normalize_unit, split_name_unit, strip_brackets)

logger = logging.getLogger("drillproc")

CANONICAL = tuple(PRESSURE_CHANNELS)
#: Relative disagreement between two sample-rate sources that is an error (0.1 %).
RATE_TOLERANCE = 1e-3
#: Sample rates a recording may have, Hz (a rate outside is a damaged header or a wrong --fs).
RATE_RANGE_HZ = (1.0, 1.0e8)


def plausible_rate(fs) -> bool:
    """True for a finite sample rate within :data:`RATE_RANGE_HZ`.

    Parameters
    ----------
    fs : float
        Sample rate, Hz.

    Returns
    -------
    bool
    """
    return math.isfinite(fs) and RATE_RANGE_HZ[0] <= fs <= RATE_RANGE_HZ[1]

#: A rate from a time column without a unit (read as seconds) below this is warned of (Hz): times
#: in ms read as s give 1000 times too low a rate (204.8 Hz for 204.8 kHz), and the strike
#: detection needs tens of kHz.
UNITLESS_TIME_MIN_FS = 10.0e3
#: A rate from a header, attribute or time column below this is warned of (Hz): a kHz figure written
#: as Hz (204.800 Hz for 204.8 kHz) lands below it for any rate under 1 MHz, while vibration exports of
#: a few kHz (the third-party UFF files) stay quiet.
KHZ_AS_HZ_FS = 1.0e3

#: Relative distance within which a derived rate snaps to a nominal rate (printed-increment rounding).
SNAP_TOLERANCE = 5e-5
_STANDARD_RATES = sorted(
    {2.0 ** k for k in range(8, 21)}
    | {100.0 * 2 ** k for k in range(0, 14)}
    | {10.0 * 2 ** k for k in range(8, 18)}
    | {1000.0 * m for m in (1, 2, 2.5, 4, 5, 8, 10, 12.5, 16, 20, 25, 40, 48, 50, 80, 96, 100, 125,
                            160, 192, 200, 250, 400, 500, 800, 1000)}
    | {11025.0, 22050.0, 44100.0, 88200.0, 176400.0, 6400.0 * 3, 3200.0 * 3}
)
STANDARD_RATES = tuple(_STANDARD_RATES)


# --- compressed and encoded text ----------------------------------------------------------------
# (an empty zip archive is its end record alone: 'PK\x05\x06')
_MAGIC = ((b"\x1f\x8b", "gzip"), (b"BZh", "bz2"), (b"\xfd7zXZ\x00", "xz"), (b"PK\x03\x04", "zip"),
          (b"PK\x05\x06", "zip"))


def compression_of(path) -> str | None:
    """'gzip', 'bz2', 'xz', 'zip' (single member) or None, from the file's first bytes.

    Parameters
    ----------
    path : str or Path
        The file; its first 6 bytes are read.

    Returns
    -------
    str or None
        The compression, or None for an uncompressed file.
    """
    with open(path, "rb") as fh:
        head = fh.read(6)
    for magic, name in _MAGIC:
        if head.startswith(magic):
            return name
    return None


class BackgroundSha256:
    """The sha256 of a file, computed in a worker thread while the caller parses the file.

    A second sequential read of the file (from the page cache, a few per cent of the parse's cost),
    so the checksum costs no wall time on a machine with a core to spare. :meth:`hexdigest` also
    refuses a file whose size or modification time changed meanwhile (the export was still being
    written): the checksum would not describe the data that was read. Use as a context manager so an
    early error stops the read.
    """

    def __init__(self, path):
        from concurrent.futures import ThreadPoolExecutor
        import threading

        self.path = Path(path)
        self._stat = self.path.stat()
        self._cancel = threading.Event()
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="drillproc-sha256")
        self._future = self._pool.submit(file_sha256, self.path, cancel=self._cancel)

    def hexdigest(self) -> str:
        digest = self._future.result()
        now = self.path.stat()
        if (now.st_size, now.st_mtime_ns) != (self._stat.st_size, self._stat.st_mtime_ns):
            raise DataError(f"{self.path}: the file changed while it was read ({self._stat.st_size} -> "
                            f"{now.st_size} bytes). Read it again once the export is complete.")
        return digest

    def close(self) -> None:
        self._cancel.set()
        self._pool.shutdown(wait=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def open_binary(path):
    """Open ``path`` for reading bytes, decompressing gzip/bz2/xz/zip transparently (streamed).

    Parameters
    ----------
    path : str or Path
        The file, plain or gzip/bz2/xz/zip compressed (a zip must hold exactly one file).

    Returns
    -------
    file object
        A binary file object of the decompressed content; close it after use.

    Raises
    ------
    FormatError
        A zip archive with other than one member.
    """
    kind = compression_of(path)
    if kind is None:
        return open(path, "rb")
    if kind in ("gzip", "bz2", "xz"):
        return {"gzip": gzip.open, "bz2": bz2.open, "xz": lzma.open}[kind](path, "rb")
    zf = zipfile.ZipFile(path)
    members = [m for m in zf.infolist() if not m.is_dir()]
    if not members:
        zf.close()
        raise FormatError(f"'{path}' is an empty zip archive (no file in it); drillproc reads a zip holding "
                          "exactly one export file. Zip the export again.")
    if len(members) != 1:
        zf.close()
        raise FormatError(f"'{path}' is a zip archive with {len(members)} members; drillproc reads a "
                          "zip holding exactly one export file. Unpack it first.")
    member = zf.open(members[0])
    member._drillproc_zip = zf  # keep the archive open while the member is read
    return member


#: what a truncated or corrupt gzip / bz2 / xz / zip stream raises while it is read
DECOMPRESSION_ERRORS = (EOFError, OSError, zlib.error, lzma.LZMAError, zipfile.BadZipFile)


def damaged_compression(path, kind, exc) -> "DataError":
    """The one-line error for a compressed export that cannot be read to its end.

    Parameters
    ----------
    path : str or Path
        The compressed export, named in the message.
    kind : str
        The compression (``"gzip"``, ``"bz2"``, ``"xz"``, ``"zip"``).
    exc : Exception
        The decompressor's error, quoted in the message.

    Returns
    -------
    DataError
        The error to raise (it is returned, not raised).
    """
    return DataError(f"{path}: the {kind} data is truncated or corrupt ({exc}); the file was probably cut "
                     "short while copying. Copy or export it again.")


def compressed_refusal(path, size: int = 1 << 16):
    """The error for a compressed file whose first ``size`` bytes of content cannot be read, or that holds none;
    None for an uncompressed file or one whose start decompresses.

    A zip archive cut short (its directory is at the end) and a gzip file cut within its first block yield no
    content: they were "not in a recognised format ... Name one with --format" and, with ``--format``, "empty
    after decompression" (session 25's audit); only a longer cut was named as one.

    Parameters
    ----------
    path : str or Path
        The file.
    size : int, default 65536
        Number of bytes of content read.

    Returns
    -------
    DrillprocError or None
        The :func:`damaged_compression` error, the :class:`FormatError` of an empty file or of a zip archive
        of other than one member, or None.
    """
    kind = compression_of(path)
    if kind is None:
        return None
    got = 0
    try:
        with open_binary(path) as fh:
            while got < size:
                piece = fh.read(min(4096, size - got))
                if not piece:
                    break
                got += len(piece)
    except FormatError as exc:
        return exc
    except DECOMPRESSION_ERRORS as exc:
        if isinstance(exc, zipfile.BadZipFile) and str(exc) == "File is not a zip file":
            exc = "no zip directory at its end"          # (zipfile's words for a cut archive)
        return damaged_compression(path, kind, exc)
    if not got:
        return FormatError(f"'{path}' is empty after decompression ({kind}, no content). Check the export.")
    return None


def read_head(path, size: int = 1 << 16) -> bytes:
    """The first ``size`` bytes of the (decompressed) content, or as many as can be read.

    A compressed file cut short yields what precedes the damage (b'' if nothing can be read), so
    that the format is still recognised and the damage reported when the data are read.

    Parameters
    ----------
    path : str or Path
        The file, plain or compressed.
    size : int, default 65536
        Number of bytes wanted.

    Returns
    -------
    bytes
        At most ``size`` bytes.

    Raises
    ------
    FormatError
        A zip archive with other than one member (from :func:`open_binary`).
    """
    out = bytearray()
    try:
        with open_binary(path) as fh:
            while len(out) < size:
                piece = fh.read(min(4096, size - len(out)))
                if not piece:
                    break
                out += piece
    except DECOMPRESSION_ERRORS:
        pass
    return bytes(out)


def detect_encoding(sample: bytes) -> str:
    """'utf-8-sig' (BOM), 'utf-8' or 'latin-1' for a sample of a text file (UTF-16: :func:`utf16_bom`).

    Parameters
    ----------
    sample : bytes
        The first bytes of the file (e.g. from :func:`read_head`); a multi-byte character cut at
        its end is not taken for invalid UTF-8.

    Returns
    -------
    str
        A codec name for :func:`open` / :func:`codecs.decode`.
    """
    if sample.startswith(b"\xef\xbb\xbf"):
        return "utf-8-sig"
    decoder = __import__("codecs").getincrementaldecoder("utf-8")()
    try:
        decoder.decode(sample, final=False)
        return "utf-8"
    except UnicodeDecodeError:
        return "latin-1"


def utf16_bom(sample: bytes) -> str | None:
    """'utf-16-le' or 'utf-16-be' for a sample that starts with a UTF-16 byte-order mark, else None.

    (A UTF-32 little-endian BOM starts like UTF-16's: it is no UTF-16 file.)

    Parameters
    ----------
    sample : bytes
        The first bytes of the file.

    Returns
    -------
    str or None
        A codec name, or None.
    """
    if sample.startswith(b"\xff\xfe\x00\x00"):
        return None
    if sample.startswith(b"\xff\xfe"):
        return "utf-16-le"
    if sample.startswith(b"\xfe\xff"):
        return "utf-16-be"
    return None


def utf16_without_bom(sample: bytes) -> str | None:
    """'utf-16-le' or 'utf-16-be' for a sample of UTF-16 text written without a byte-order mark, else None.

    Text in Latin letters, digits and delimiters has one zero byte per character in UTF-16: every
    second byte. Told by 90 % of the bytes in one parity being zero and none in the other (a
    character beyond U+00FF makes its high byte non-zero; a binary file has zeros at both).

    Parameters
    ----------
    sample : bytes
        The first bytes of the file; the first 4096 are looked at, at least 32 needed.

    Returns
    -------
    str or None
        A codec name, or None.
    """
    head = sample[:4096]
    head = head[:len(head) - len(head) % 2]
    if len(head) < 32 or utf16_bom(head):
        return None
    even, odd = head[0::2], head[1::2]
    if odd.count(0) >= 0.9 * len(odd) and even.count(0) == 0:
        return "utf-16-le"
    if even.count(0) >= 0.9 * len(even) and odd.count(0) == 0:
        return "utf-16-be"
    return None


def looks_binary(sample: bytes) -> bool:
    """True if a sample has NUL bytes or many control characters (not a text export).

    Parameters
    ----------
    sample : bytes
        The first bytes of the file; the first 4096 are counted. An empty sample counts as binary.

    Returns
    -------
    bool
        True when there is a NUL byte or more than 1 % control characters (other than tab,
        newline, vertical tab, form feed, carriage return).
    """
    if not sample:
        return True
    if b"\x00" in sample:
        return True
    ctrl = sum(1 for b in sample[:4096] if b < 9 or 13 < b < 32)
    return ctrl > 0.01 * min(len(sample), 4096)


# --- source description ---------------------------------------------------------------------------
@dataclass
class Column:
    """One data column of a source file.

    Attributes
    ----------
    label : str
        The column label as written in the source (e.g. ``'p_rear [bar]'``).
    name : str
        The label without its unit decoration (``'p_rear'``).
    unit : str or None
        Unit given by the source (units row, decoration, attribute), if any.
    where : str or None
        Where the column and its unit are in the source, for messages
        (``"column 2 'P1', units row at line 3"``); None: named by its label.
    """

    label: str
    name: str
    unit: str | None = None
    where: str | None = None
    conflict: str | None = None     # the unit given twice, differently: refused unless --unit settles it

    @classmethod
    def from_label(cls, label: str, unit: str | None = None) -> "Column":
        """A column from its source label, the unit taken from the label's decoration unless given.

        Parameters
        ----------
        label : str
            The column label as written (``'p_rear [bar]'``); surrounding space is stripped.
        unit : str, optional
            A unit given elsewhere (units row, attribute); None or ``""`` uses the label's
            decoration (``bar``), if any.

        Returns
        -------
        Column
        """
        label = str(label).strip()
        name, deco_unit = split_name_unit(label)
        return cls(label, name or label, unit if unit not in (None, "") else deco_unit)


@dataclass
class Block:
    """A block of consecutive rows: ``values`` shape (n_rows, n_columns) in source units.

    ``after_blank`` (int array or None): rows of the block that follow one or more blank lines in the
    file, which the reader skipped, given by a reader of an export without a time column (a data row
    exported empty loses its sample there, which only the time column could show: they are warned of).
    """

    values: np.ndarray
    time: np.ndarray | None = None
    after_blank: np.ndarray | None = None


@dataclass
class Source:
    """What a reader found in a file, before mapping and conversion.

    Attributes
    ----------
    path : Path
    format : str
        Registry name of the reader.
    columns : list of Column
        Data columns in block order (the time column is not among them).
    blocks : callable
        ``blocks()`` yields :class:`Block` objects in file order.
    rates : list of dict
        Sample-rate evidence: ``{"fs": Hz, "where": text, "derived": bool}``;
        ``derived`` marks rates computed from a printed increment (snapped).
    has_time : bool
        Blocks carry a time column (seconds).
    header : dict
        Key/value header fields.
    start_time : str or None
    synthetic : bool
    notes : dict
        Reader-specific facts recorded in the provenance (delimiter, encoding ...).
    locate : callable
        ``locate(row)`` -> text naming where data row ``row`` (0-based) is, e.g. ``"line 12"``.
    locate_gap : callable or None
        ``locate_gap(row)`` -> text naming where the samples missing just before data row ``row``
        were, e.g. a blank line the parser skipped (``"line 104, blank (the data resume on line
        105)"``); :meth:`where` of ``row`` when None.
    blank_before : callable or None
        ``blank_before(row)`` -> whether blank lines the parser skipped lie just before data row
        ``row`` (text exports; rows of blocks already yielded).
    bad_rates : list of str
        Header fields or attributes that name a sample rate but give no usable one
        (``"header 'Sampling frequency' (0) is not a positive number of Hz"``): the error when no
        other rate is found, a warning when one is.
    """

    path: Path
    format: str
    columns: list
    blocks: Callable[[], Iterator[Block]]
    rates: list = field(default_factory=list)
    has_time: bool = False
    header: dict = field(default_factory=dict)
    start_time: str | None = None
    synthetic: bool = False
    notes: dict = field(default_factory=dict)
    locate: Callable[[int], str] | None = None
    locate_gap: Callable[[int], str] | None = None
    blank_before: Callable[[int], bool] | None = None
    time_where: str = "the time column"
    bad_rates: list = field(default_factory=list)
    #: the time column carries no unit (read as seconds)
    time_unitless: bool = False
    #: the first column was taken for time because a header names one channel fewer than the columns
    time_inferred: bool = False
    #: the columns left out with ``drop`` (:func:`apply_drop`), one dict each (``source_name``, ``given``,
    #: ``column``: its number ``#N`` among the data columns, ...); None where no drop was asked for
    dropped: list | None = None
    #: the number ``#N`` of each of :attr:`columns` as the file's data columns count (a column left out
    #: keeps its number, so ``--channel P2=#4`` names what it named without the drop); None: 1, 2, ...
    column_numbers: list | None = None
    #: ``(name, what, alongside)`` of what the file holds that is not offered as a column (an HDF5 export's
    #: complex, boolean or text datasets): its name as ``channel_map`` may give it (a path's last part matches
    #: too), what it is and why it is not read (``"dataset /P1 holds complex numbers ..."``), named when asked
    #: for, and whether it is as long as the channels (then warned of when the file is read)
    unread: list = field(default_factory=list)

    def where(self, row: int) -> str:
        """Where data row ``row`` is in the file, for messages (``"line 12"``, or ``"sample 12"``).

        Parameters
        ----------
        row : int
            Data row (sample) index, 0-based.

        Returns
        -------
        str
        """
        return self.locate(row) if self.locate else f"sample {row}"

    def where_gap(self, row: int) -> str:
        """Where samples are missing just before data row ``row`` (a time jump into it).

        Parameters
        ----------
        row : int
            Data row (sample) index, 0-based, of the first sample after the gap.

        Returns
        -------
        str
            From :attr:`locate_gap`, else :meth:`where`.
        """
        return self.locate_gap(row) if self.locate_gap else self.where(row)


def source_from_recording(rec: Recording, path, fmt: str) -> Source:
    """Describe an already-read Recording as a Source (used to re-ingest canonical files).

    Parameters
    ----------
    rec : Recording
        The recording to describe; its channels are read chunk by chunk when the blocks are
        iterated.
    path : str or Path
        The recording's file.
    fmt : str
        Registry name recorded as the Source's format.

    Returns
    -------
    Source
        One column per channel in the recording's units, its sample rate as the only rate
        evidence, its header, start time and synthetic flag.
    """
    names = rec.channel_names
    cols = [Column(n, n, rec.info[n].unit) for n in names]

    def blocks():
        for _, chunk in rec.iter_chunks(names):
            yield Block(np.column_stack([chunk[n] for n in names]))

    return Source(Path(path), fmt, cols, blocks, rates=[{"fs": rec.fs, "where": "the recording's sample_rate_hz",
                                                          "derived": False}],
                  header=dict(rec.header), start_time=rec.start_time, synthetic=rec.synthetic)


# --- header values -----------------------------------------------------------------------------------
_NUMBER = re.compile(r"[-+]?(?:\d+(?:[.,]\d*)?|[.,]\d+)(?:[eE][-+]?\d+)?")
_RATE_KEYS = {"samplingfrequency", "samplefrequency", "samplingrate", "samplerate", "rate", "fs",
              "samplingfreq", "abtastrate", "abtastfrequenz", "scanrate", "frequency", "sr",
              "samplespersecond", "samplingfrequencyhz", "samplerate(hz)"}
_DELTA_KEYS = {"delta", "deltat", "dt", "increment", "timeincrement", "sampleinterval", "samplinginterval",
               "timestep", "xincrement", "wfincrement", "abscissaincrement", "samplingperiod", "sampleperiod"}
_START_KEYS = {"starttime", "start", "date", "datetime", "measurementdate", "recordingdate", "time",
               "triggertime", "starttimestamp", "timestamp", "measurementtime"}


def check_simultaneous(path, starts: dict, interval: float | None) -> float | None:
    """Refuse channels whose first samples are not at one time; the common start time in s (or None).

    ``starts`` maps a channel (or signal) label to the time of its first sample in s, as the file
    gives it (UFF record 7 abscissa start, ``.mat`` ``x_values.start_value``). Read side by side,
    channels that start more than half a sample ``interval`` (s) apart would pair a P1 sample with
    a P2 sample of another instant, and eq. 11 would mix the two: a one-line FormatError says
    which channels and how far apart. Without a usable interval any difference above 1e-9 s counts.

    Parameters
    ----------
    path : str or Path
        The file, named in the message.
    starts : dict of str to float
        Channel label -> time of its first sample, s.
    interval : float or None
        Sample interval, s.

    Returns
    -------
    float or None
        The earliest start time, s; None when ``starts`` is empty.

    Raises
    ------
    FormatError
        The start times differ by more than the tolerance.
    """
    if not starts:
        return None
    first = min(starts, key=starts.get)
    last = max(starts, key=starts.get)
    lo, hi = starts[first], starts[last]
    tol = 0.5 * interval if interval is not None and math.isfinite(interval) and interval > 0 else 1e-9
    if hi - lo > tol:
        raise FormatError(f"{path}: the channels do not start at one time: {first} at {lo:.9g} s, {last} at "
                          f"{hi:.9g} s ({hi - lo:.6g} s apart, more than half a sample), so their samples are not "
                          "simultaneous. Export all channels over one time range.")
    return lo


def norm_key(key: str) -> str:
    """``key`` lower-cased without spaces, underscores, hyphens and dots (``'Sample Rate'`` -> ``'samplerate'``).

    Parameters
    ----------
    key : str
        A header key or column name (anything else is converted with ``str``).

    Returns
    -------
    str
    """
    return re.sub(r"[\s_\-.]+", "", str(key)).lower()


def parse_number(text) -> float | None:
    """The first number in ``text`` (decimal point or comma), or None.

    Parameters
    ----------
    text : str or number
        A header value; an int or float (not bool) is returned as a float.

    Returns
    -------
    float or None
    """
    if isinstance(text, (int, float, np.integer, np.floating)) and not isinstance(text, bool):
        return float(text)
    m = _NUMBER.search(str(text))
    if not m:
        return None
    return float(m.group(0).replace(",", "."))


_TIME_FACTORS = {"s": 1.0, "sec": 1.0, "second": 1.0, "seconds": 1.0, "ms": 1e-3, "msec": 1e-3,
                 "us": 1e-6, "µs": 1e-6, "μs": 1e-6, "usec": 1e-6, "ns": 1e-9, "min": 60.0}
#: time units of a time column, as listed in messages
TIME_UNITS_TEXT = ("s", "ms", "us", "ns", "min")
_FREQ_FACTORS = {"hz": 1.0, "khz": 1e3, "mhz": 1e6, "s/s": 1.0, "sps": 1.0, "samples/s": 1.0, "1/s": 1.0,
                 "ks/s": 1e3}


def time_unit_factor(unit: str | None) -> float | None:
    """Factor to seconds for a time unit (None unit -> 1.0); None if not a time unit.

    Parameters
    ----------
    unit : str or None
        A time unit (``s``, ``ms``, ``us``, ``µs``, ``ns``, ``min`` ...), brackets and spaces
        ignored; None, ``""`` or ``"none"`` mean seconds.

    Returns
    -------
    float or None
        Seconds per unit.
    """
    if unit is None or str(unit).strip() in ("", "none", "NONE"):
        return 1.0
    return _TIME_FACTORS.get(re.sub(r"\s+", "", str(unit)).strip("[]()").lower())


#: a digit-group mark that is no decimal mark in any locale: space, no-break and narrow no-break space, apostrophe
_GROUP_ANY = re.compile(r"(?<=\d)[ \u00a0\u202f'\u2019](?=\d{3}(?![\d]))")


def ungroup(text: str, decimal: str | None) -> str:
    """``text`` without the digit-group marks of a number: ``'204 800 Hz'`` -> ``'204800 Hz'``; with the file's
    ``decimal`` mark known, the other of ``.``/``,`` before a group of three digits is a group mark too
    (``'204,800 Hz'`` in a file whose decimal mark is ``.`` is 204800 Hz, not 204.8 Hz).

    Parameters
    ----------
    text : str
        A number as written, possibly with a unit.
    decimal : str or None
        The file's decimal mark, ``"."`` or ``","``; None removes only the marks that are never
        decimal marks.

    Returns
    -------
    str
        The text with group marks removed (and a decimal comma turned into a point when
        ``decimal`` is ``","``).
    """
    text = _GROUP_ANY.sub("", str(text))
    if decimal in (".", ","):
        other = re.escape("," if decimal == "." else ".")
        # whole groups only: '1,024,000.5' (decimal '.'), never a mantissa ('2,048E+05')
        grouped = re.compile(rf"(?<![\d.,])\d{{1,3}}(?:{other}\d{{3}})+(?={re.escape(decimal)}\d|[^\d.,eE]|$)")
        text = grouped.sub(lambda m: m.group(0).replace(other.replace("\\", ""), ""), text)
        if decimal == ",":
            text = text.replace(",", ".")
    return text


def rate_from_header(key: str, value, decimal: str | None = None) -> tuple[float, bool] | None:
    """Interpret a header field as a sample rate: returns (Hz, derived_from_increment) or None.

    ``decimal``: the decimal mark of the file's numbers (``"."`` or ``","``), which tells a digit-group
    mark from a decimal mark in a text value (:func:`ungroup`).

    Parameters
    ----------
    key : str
        Header key; a rate key (``Sampling frequency``, ``fs`` ...) or an increment key (``dt``,
        ``Increment`` ...), spelling normalised by :func:`norm_key`.
    value : str or number
        Header value, with an optional unit (``"204.8 kHz"``, ``"4.88281E-06 s"``).
    decimal : str, optional
        The file's decimal mark, ``"."`` or ``","``.

    Returns
    -------
    tuple of (float, bool) or None
        The rate in Hz, and whether it was derived from an increment (to be snapped by
        :func:`snap_rate`); None when the field is no rate field or not a positive number in a
        known unit.
    """
    k = norm_key(key)
    k = re.sub(r"\((hz|s)\)$|\[(hz|s)\]$", "", k)
    if isinstance(value, str):
        value = ungroup(value, decimal)
    number = parse_number(value)
    if number is None or number <= 0:
        return None
    unit = str(value)[_NUMBER.search(str(value)).end():].strip().lower() if not isinstance(
        value, (int, float, np.integer, np.floating)) else ""
    unit = strip_brackets(unit)
    if k in _RATE_KEYS:
        factor = _FREQ_FACTORS.get(unit.replace(" ", ""), 1.0 if unit == "" else None)
        if factor is None:
            if time_unit_factor(unit) not in (None,) and unit:
                return 1.0 / (number * time_unit_factor(unit)), True
            return None
        return number * factor, False
    if k in _DELTA_KEYS:
        factor = time_unit_factor(unit or None)
        if factor is None:
            return None
        return 1.0 / (number * factor), True
    return None


def bad_rate_field(key: str, value, decimal: str | None = None) -> str | None:
    """What is wrong with a header field that names a sample rate or increment but gives no usable one.

    Returns None when the field is no rate field, is empty, or :func:`rate_from_header`
    reads it; else a description (``"not a positive number of Hz"``) for a message.

    Parameters
    ----------
    key : str
        Header key.
    value : str or number
        Header value.
    decimal : str, optional
        The file's decimal mark, ``"."`` or ``","``.

    Returns
    -------
    str or None
    """
    k = re.sub(r"\((hz|s)\)$|\[(hz|s)\]$", "", norm_key(key))
    if k not in _RATE_KEYS and k not in _DELTA_KEYS:
        return None
    if value is None or isinstance(value, bool) or (isinstance(value, str) and value.strip() == ""):
        return None
    if rate_from_header(key, value, decimal) is not None:
        return None
    return "not a positive number of Hz" if k in _RATE_KEYS else "not a positive time increment (s)"


def is_start_key(key: str) -> bool:
    """True for a header key that names the start date/time (``Start time``, ``Date`` ...).

    Parameters
    ----------
    key : str
        Header key, spelling normalised by :func:`norm_key`.

    Returns
    -------
    bool
    """
    return norm_key(key) in _START_KEYS


def iso_time(text) -> str | None:
    """ISO 8601 form of a header date/time string in a few common layouts, else None.

    Parameters
    ----------
    text : str
        A date/time as written in a header.

    Returns
    -------
    str or None
        ``datetime.isoformat()`` of the parsed time (with an offset only if the text gave one).
    """
    import datetime as dt

    s = str(text).strip()
    for fmt in ("%Y-%m-%dT%H:%M:%S.%f%z", "%Y-%m-%dT%H:%M:%S%z", "%Y-%m-%dT%H:%M:%S.%f", "%Y-%m-%dT%H:%M:%S",
                "%Y-%m-%d %H:%M:%S.%f", "%Y-%m-%d %H:%M:%S", "%d.%m.%Y %H:%M:%S", "%d/%m/%Y %H:%M:%S",
                "%d-%b-%y %H:%M:%S", "%d-%b-%Y %H:%M:%S", "%m/%d/%Y %I:%M:%S %p"):
        try:
            return dt.datetime.strptime(s, fmt).isoformat()
        except ValueError:
            continue
    return None



def start_time_from_header(header: dict):
    """ISO 8601 start time from the first header field that names one and parses, else None.

    Parameters
    ----------
    header : dict
        Header key -> value.

    Returns
    -------
    str or None
    """
    for key, value in header.items():
        if is_start_key(key):
            start_time = iso_time(value)
            if start_time:
                return start_time
    return None

def truthy(value) -> bool:
    """True for a header value that reads as yes (``yes``, ``true``, ``1``, ``y``, case-insensitive, by prefix).

    Parameters
    ----------
    value : object
        Converted with ``str``.

    Returns
    -------
    bool
    """
    return str(value).strip().lower().startswith(("yes", "true", "1", "y"))


# --- sample rate ---------------------------------------------------------------------------------------
def snap_rate(fs: float) -> float:
    """Snap a rate derived from a rounded increment to the nominal rate it stands for.

    ``1 / 4.88281E-06 s`` is 204800.08 Hz: within :data:`SNAP_TOLERANCE` of the
    standard rate 204800 Hz, so 204800 is returned. Rates near no standard value
    snap to the nearest integer Hz under the same tolerance, else are returned unchanged.

    Parameters
    ----------
    fs : float
        A derived sample rate, Hz; a non-finite or non-positive value is returned unchanged.

    Returns
    -------
    float
        The snapped rate, Hz.
    """
    if not math.isfinite(fs) or fs <= 0:
        return fs
    nearest = min(STANDARD_RATES, key=lambda r: abs(r - fs))
    if abs(nearest - fs) <= SNAP_TOLERANCE * nearest:
        return float(nearest)
    if fs >= 1.0 and abs(round(fs) - fs) <= SNAP_TOLERANCE * fs:
        return float(round(fs))
    return fs


def disagree(a: float, b: float) -> bool:
    """True if two sample rates differ by more than :data:`RATE_TOLERANCE` (relative to the larger).

    Parameters
    ----------
    a, b : float
        Sample rates, Hz.

    Returns
    -------
    bool
    """
    return abs(a - b) > RATE_TOLERANCE * max(a, b)


@dataclass
class RateDecision:
    fs: float
    where: str
    snapped_from: float | None = None
    evidence: list = field(default_factory=list)

    def as_dict(self) -> dict:
        d = {"sample_rate_hz": self.fs, "from": self.where, "evidence": self.evidence}
        if self.snapped_from is not None:
            d["snapped_from_hz"] = self.snapped_from
        return d


def resolve_declared_rate(source: Source) -> RateDecision | None:
    """The rate declared by headers/attributes, cross-checked among themselves (None if none).

    Parameters
    ----------
    source : Source
        Its ``rates`` evidence is read; derived rates are snapped (:func:`snap_rate`).

    Returns
    -------
    RateDecision or None
        The first declared rate, with all evidence listed.

    Raises
    ------
    DataError
        Two declared rates more than 0.1 % apart.
    """
    decided = None
    evidence = []
    for ev in source.rates:
        fs_raw = float(ev["fs"])
        fs = snap_rate(fs_raw) if ev.get("derived") else fs_raw
        evidence.append({"where": ev["where"], "fs_hz": fs_raw})
        if decided is None:
            decided = RateDecision(fs, ev["where"], fs_raw if fs != fs_raw else None)
        elif disagree(decided.fs, fs):
            raise worded(DataError, lambda w: f"{source.path}: sample rates disagree: {decided.where} gives "
                         f"{decided.fs:g} Hz but {ev['where']} gives {fs:g} Hz (more than 0.1 % apart). Fix the "
                         f"export or give the rate with {w['given']('fs')}.")
    if decided is not None:
        decided.evidence = evidence
    return decided


# --- channel mapping ---------------------------------------------------------------------------------
_TIME_NAMES = {"time", "t", "zeit", "times", "timestamp", "sec", "seconds", "abscissa", "x", "tempo", "temps",
               "timesec"}
#: column names (normalised, see :func:`norm_key`) that mark a time column
TIME_NAMES = frozenset(_TIME_NAMES)


def is_time_column(col: Column, index: int) -> bool:
    """True for a column that is the time axis: named as one with a time unit (or none), or the first column with a seconds-like unit.

    Parameters
    ----------
    col : Column
        The column.
    index : int
        Its position among the columns, 0-based.

    Returns
    -------
    bool
    """
    n = norm_key(col.name)
    if n in _TIME_NAMES or n.startswith("time"):
        return time_unit_factor(col.unit) is not None
    # every time unit time_unit_factor converts, the Greek mu (U+03BC) and ns included ("μs" made
    # the first column a channel and the file had no rate), except minutes, which no export's
    # sample clock counts in
    return index == 0 and col.unit is not None and norm_key(col.unit) in set(_TIME_FACTORS) - {"min"}


def is_known_unit(unit: str | None) -> bool:
    """True for an empty unit, a time unit, a pressure unit or another unit an extra channel may have.

    Parameters
    ----------
    unit : str or None
        Unit text, brackets ignored.

    Returns
    -------
    bool
    """
    u = strip_brackets(str(unit or ""))
    return (u == "" or time_unit_factor(u) is not None or is_pressure_unit(u) or absolute_base(u) is not None
            or u.lower() in OTHER_UNITS or u.lower() in ("%", "deg", "°"))


def time_unit_problem(col: Column) -> str | None:
    """What is wrong when ``col`` is named as a time axis (``Time``, ``t``) but its unit is no known unit.

    A known unit that is not a time unit (``t [°C]``) is a data column, not a problem.

    Parameters
    ----------
    col : Column
        The column.

    Returns
    -------
    str or None
        The problem, worded to follow the column's name in a message; None when there is none.
    """
    key = norm_key(col.name)
    if col.unit is None or not (key in _TIME_NAMES or key.startswith("time")) or is_known_unit(col.unit):
        return None
    return f"has the unit '{col.unit}', which is not a time unit (known: {', '.join(TIME_UNITS_TEXT)})"


def _simple(name: str) -> str:
    return re.sub(r"[\s_\-.:]+", " ", str(name)).strip().lower()


def auto_target(name: str) -> str | None:
    """Canonical name suggested by a source column name, or None.

    ``P1``..``P4`` (``p_2``, ``P3 valve``), ``front``/``rear``/``back``,
    ``valve left``/``valve right`` (case-insensitive).

    Parameters
    ----------
    name : str
        Source column name (without its unit decoration).

    Returns
    -------
    str or None
        ``"P1"`` .. ``"P4"``.
    """
    s = _simple(name)
    m = re.match(r"^p ?([1-4])(?![0-9])", s)
    if m:
        return f"P{m.group(1)}"
    words = set(re.split(r"[^a-z0-9]+", s))
    if "valve" in words or "val" in words or any(w.startswith("valve") for w in words):
        if "left" in words or "l" in words:
            return "P3"
        if "right" in words or "r" in words:
            return "P4"
        return None
    if "front" in words or any(w.startswith("front") for w in words):
        return "P1"
    # "back pressure" is the hydraulic name of the return line's pressure, not the rear chamber's: it was
    # mapped to P2 by name, and analyse then found no strike (session 19's ingest review)
    back = "back" in words and not re.search(r"\bback ?(?:pressure|press|pres|pr|p)\b", s)
    if "rear" in words or back or any(w.startswith("rear") for w in words):
        return "P2"
    return None


def match_column(columns: list, wanted: str, numbers: list | None = None) -> list[int]:
    """Indices of columns whose label or undecorated name equals ``wanted`` (case-insensitive).

    Parameters
    ----------
    columns : list of Column
        The source's columns.
    wanted : str
        Label or name given by the user (``--channel P2=<wanted>``), or ``#N``.
    numbers : list of int or None, optional
        The number ``#N`` names of each column (None: a column no number names, the time column);
        by default 1, 2, ... in order.

    Returns
    -------
    list of int
        Indices into ``columns``; exact label matches win over name matches, and ``#N`` is a number
        only where no column is so named.
    """
    w_label = str(wanted).strip().lower()
    w_name = split_name_unit(str(wanted))[0].strip().lower()
    hits = [i for i, c in enumerate(columns) if c.label.strip().lower() == w_label]
    if hits:
        return hits
    hits = [i for i, c in enumerate(columns) if c.name.strip().lower() in (w_label, w_name)]
    position = _POSITION.fullmatch(w_label)
    if not hits and position:
        # '#N': the N-th of the data columns, as the errors number them; the only way to tell apart
        # two columns of one label (the user review's 'P1 [bar]' twice)
        numbers = numbers if numbers is not None else list(range(1, len(columns) + 1))
        return [i for i, k in enumerate(numbers) if k == int(position.group(1))]
    return hits


#: ``#N``, a column by its number
_POSITION = re.compile(r"#\s*(\d+)")


def _shared_label(columns: list, hits: list[int]) -> bool:
    """Whether two of the columns ``hits`` have one label (told apart only by ``--channel X=#N``)."""
    labels = [columns[i].label.strip().lower() for i in hits]
    return len(set(labels)) < len(labels)


def _numbered(columns: list, hits: list[int], numbers: list | None = None) -> list[str]:
    """The columns' labels quoted, each with its number ``(#N)`` where labels are shared."""
    shared = _shared_label(columns, hits)
    numbers = numbers if numbers is not None else list(range(1, len(columns) + 1))
    return [f"{columns[i].label!r}" + (f" (#{numbers[i]})" if shared and numbers[i] is not None else "")
            for i in hits]


def _words(text) -> list[str]:
    """The words of ``text`` in lower case (runs of letters and digits): ``'P1_front chamber [bar]'`` ->
    ``['p1', 'front', 'chamber', 'bar']``."""
    return re.findall(r"[^\W_]+", str(text).lower())


def close_labels(columns: list, wanted: str) -> list[str]:
    """The labels of the columns that ``wanted`` may mean, as the file writes them (at most 3).

    First those whose label begins with the words of ``wanted`` (``'P1'`` -> ``'P1 front chamber'``, not
    ``'P10'``): a short name of a long label, which no spelling distance finds (``'P1'`` is 0.22 from it); then
    those whose label or name is within :func:`difflib.get_close_matches`' 0.6 of it (``'Makrer'`` ->
    ``'Marker'``); case ignored.
    """
    import difflib

    given = _words(wanted)
    found = [c.label for c in columns if given and _words(c.label)[:len(given)] == given]
    keys = {}
    for c in columns:
        keys.setdefault(c.label.strip().lower(), c.label)
        keys.setdefault(c.name.strip().lower(), c.label)
    found += [keys[k] for k in difflib.get_close_matches(str(wanted).strip().lower(), list(keys), n=3, cutoff=0.6)]
    return list(dict.fromkeys(found))[:3]


def _tell_apart(columns: list, hits: list[int], numbered: list[int], words: dict) -> str:
    """How to choose one of the columns ``hits`` that one ``drop`` matched (``numbered``: their ``#N``), in the
    ``words`` of :data:`pipeline.errors.WORDS` (``--drop 'Marker'``, ``drop=['Marker']``).

    Labels spelled alike (``'P1 [bar]'`` twice) are told apart only by number; labels that differ only in
    letter case (``'Marker'`` and ``'MARKER'``: "they share the label" said the message, session 22) also by
    their spelling, which takes the one spelled so (:func:`resolve_drop`).
    """
    if not _shared_label(columns, hits) or not numbered:
        return "Use the full label."
    labels = [columns[i].label.strip() for i in hits]
    drop = functools.partial(words["given"], "drop")
    if len(set(labels)) < len(labels):
        return f"They share the label: choose one by its number, e.g. {drop(f'#{numbered[0]}')}."
    return (f"Their labels differ only in letter case: give one as the file spells it ({drop(labels[0])}), or by "
            f"its number among the data columns, as {words['option']('channel_map')} counts them "
            f"({drop(f'#{numbered[0]}')}).")


def _tell_apart_mapped(columns: list, hits: list[int], target: str, numbers: list, words: dict) -> str:
    """How to choose one of the columns ``hits`` that one ``channel_map`` entry for ``target`` matched, in the
    ``words`` of :data:`pipeline.errors.WORDS` (``--channel P1=#5``, ``channel_map={'P1': '#5'}``).

    Labels spelled alike are told apart only by number; so are labels that differ only in letter case
    (``'Marker'`` and ``'MARKER'``), which the message said "share the label" (session 23): a mapping matches
    without regard to case (:func:`match_column`), so the spelling of one matches both.
    """
    if not _shared_label(columns, hits):
        return "Use the full label."
    by_number = words["given"]("channel_map", target, f"#{numbers[hits[0]]}")
    labels = [columns[i].label.strip() for i in hits]
    if len(set(labels)) < len(labels):
        return f"They share the label: choose one by its number, e.g. {by_number}."
    return (f"Their labels differ only in letter case, which {words['option']('channel_map')} does not tell apart: "
            f"choose one by its number, e.g. {by_number}.")


def resolve_drop(path, columns: list, drop, numbers: list | None = None) -> list[tuple[int, str]]:
    """The columns that ``drop`` names, as ``--channel`` names them: by label or name, else by ``#N``.

    A name matches a label or undecorated name without regard to case (:func:`match_column`); where
    several do, the one spelled exactly as given is taken, if only one is.

    Parameters
    ----------
    path : str or Path
        The file, named in messages.
    columns : list of Column
        The columns that may be left out (a text export's time column among them).
    drop : iterable of str
        What the user gave (``--drop Marker``, ``--drop '#5'``).
    numbers : list of int or None, optional
        The ``#N`` of each column (None for the time column); by default 1, 2, ...

    Returns
    -------
    list of tuple of (int, str)
        Index into ``columns`` and the text given, in the order given, each column once.

    Raises
    ------
    ChannelError
        An empty name, a name or number that matches no column (the close names listed), or a name
        that matches several.
    """
    numbers = numbers if numbers is not None else list(range(1, len(columns) + 1))
    available = ", ".join(f"'{c.label}'" for c in columns) or "(none)"
    out, seen = [], set()
    for given in drop:
        spec = str(given).strip()
        if not spec:
            raise worded(ChannelError, lambda w: f"{w['given']('drop', '')}: give the column's name as in the file, "
                         f"or its number ({w['given']('drop', '#5')}).")
        hits = match_column(columns, spec, numbers)
        if len(hits) > 1:
            exact = [i for i in hits if spec in (columns[i].label.strip(), columns[i].name.strip())]
            hits = exact if len(exact) == 1 else hits
        if not hits:
            if _POSITION.fullmatch(spec):
                last = max((k for k in numbers if k is not None), default=0)
                raise worded(ChannelError, lambda w: f"{w['given']('drop', spec)}: {path} has {last} data "
                             f"column{'s' if last != 1 else ''} (the time column not counted), so #N runs from #1 "
                             f"to #{last}; columns there: {available}.")
            close = close_labels(columns, spec)
            raise worded(ChannelError, lambda w: f"{w['given']('drop', spec)}: no column '{spec}' in {path}"
                         + (f"; did you mean {' or '.join(map(repr, close))}?" if close else ".")
                         + f" Columns there: {available}.")
        if len(hits) > 1:
            numbered = [numbers[i] for i in hits if numbers[i] is not None]
            raise worded(ChannelError, lambda w: f"{w['given']('drop', spec)}: ambiguous, matches "
                         f"{', '.join(_numbered(columns, hits, numbers))}. "
                         + _tell_apart(columns, hits, numbered, w))
        if hits[0] not in seen:
            seen.add(hits[0])
            out.append((hits[0], spec))
    return out


def apply_drop(source: Source, drop) -> Source:
    """``source`` without the columns ``drop`` names: their values are read but not handed on.

    The readers of HDF5, MATLAB and UFF exports describe every channel; this leaves the named ones
    out of the columns and of every block. A text export leaves them out as it parses
    (:func:`pipeline.io.text.open_source`), and a Source whose :attr:`Source.dropped` is set is
    returned unchanged.

    Parameters
    ----------
    source : Source
        The described file.
    drop : iterable of str or None
        Column names or ``#N`` (:func:`resolve_drop`).

    Returns
    -------
    Source
        A new Source (``dropped`` and ``column_numbers`` set), or ``source`` itself.

    Raises
    ------
    ChannelError
        A name that matches no or several columns, the time axis (which is no column of these
        formats), or every column named.
    """
    if not drop or source.dropped is not None:
        return source
    import dataclasses

    columns = source.columns
    for given in drop:
        key = norm_key(str(given))
        if (source.has_time and not match_column(columns, given)
                and (key in _TIME_NAMES or key.startswith("time"))):
            raise worded(ChannelError, lambda w: f"{w['given']('drop', str(given).strip())}: {source.path} "
                         f"({source.format}) has its time axis in {source.time_where}, not in a data column, so it "
                         f"is no column to leave out; {w['option']('drop')} leaves out channels: "
                         f"{', '.join(repr(c.label) for c in columns)}.")
    hits = resolve_drop(source.path, columns, drop)
    gone = {i for i, _ in hits}
    kept = [i for i in range(len(columns)) if i not in gone]
    if not kept:
        raise worded(ChannelError, lambda w: f"{w['option']('drop')} leaves none of the channels of {source.path} "
                     f"({', '.join(repr(c.label) for c in columns)}): leave one or more of them in.")
    numbers = source.column_numbers or list(range(1, len(columns) + 1))
    records = [{"source_name": columns[i].label, "given": given, "column": numbers[i]} for i, given in hits]
    blocks = source.blocks
    select = kept if kept != list(range(kept[0], kept[-1] + 1)) else slice(kept[0], kept[-1] + 1)

    def kept_blocks():
        for block in blocks():
            yield Block(block.values[:, select], block.time, block.after_blank)

    return dataclasses.replace(source, columns=[columns[i] for i in kept], blocks=kept_blocks, dropped=records,
                               column_numbers=[numbers[i] for i in kept])


def check_drop(source: Source, channel_map: dict | None = None, units: dict | None = None,
               require=None) -> None:
    """Refuse a ``drop`` that leaves out a channel the other options or drillproc need.

    A column named by ``--channel`` or ``--unit``, a chamber pressure P1-P4 found by its name (unless
    ``--channel`` maps that one to another column, or another column is found for it by name), or a
    channel that ``require`` names.

    Parameters
    ----------
    source : Source
        The described file, its :attr:`Source.dropped` set (:func:`apply_drop`).
    channel_map, units : dict of str to str, optional
        As for :func:`plan_channels`.
    require : iterable of str, optional
        Channel names that must be present.

    Raises
    ------
    ChannelError
        Naming the column, the options at odds and what to do.
    """
    if not source.dropped:
        return
    remaining = source.columns
    mapped = {}
    for target, value in (channel_map or {}).items():
        target = str(target).strip()
        mapped[target.upper() if target.upper() in CANONICAL else target] = str(value)
    for d in source.dropped:
        col = Column.from_label(d["source_name"])
        given = d["given"]
        for target, value in mapped.items():
            if match_column([col], value, [d.get("column")]) and not match_column(remaining, value,
                                                                                   source.column_numbers):
                raise worded(ChannelError, lambda w: f"{w['given']('channel_map', target, value)} names column "
                             f"'{col.label}' of {source.path}, which {w['given']('drop', given)} leaves out: give one "
                             "or the other.")
        for key in (units or {}):
            stored = str(key).strip().upper() in CANONICAL or str(key).strip() in mapped    # a stored channel's name
            if (not stored and match_column([col], str(key), [None])
                    and not match_column(remaining, str(key), [None] * len(remaining))):
                raise worded(ChannelError, lambda w: f"{w['given']('units', key, units[key])} names column "
                             f"'{col.label}' of {source.path}, which {w['given']('drop', given)} leaves out: give one "
                             "or the other.")
        if d.get("time_column"):
            continue
        target = auto_target(col.name)
        if (target in CANONICAL and target not in mapped
                and not any(auto_target(c.name) == target for c in remaining)):
            raise worded(ChannelError, lambda w: f"{w['given']('drop', given)}: column '{col.label}' of "
                         f"{source.path} is {target} (the {PRESSURE_CHANNELS[target]}) by its name, which drillproc "
                         f"analyses: a chamber pressure is not left out. If another column holds {target}, map that "
                         f"one with {w['given']('channel_map', target, '<source name>')}, and '{col.label}' may be "
                         "dropped.")
        for name in require or ():
            name = str(name).strip()
            if name.upper() in CANONICAL:
                continue                 # (P1-P4: found by name above, or mapped to another column)
            if match_column([col], name, [None]) or _safe_name(col.name).lower() == name.lower():
                raise worded(ChannelError, lambda w: f"{w['given']('drop', given)}: column '{col.label}' of "
                             f"{source.path} is channel '{name}', which {w['option']('require')} names: leave out one "
                             "or the other.")


def _safe_name(name: str) -> str:
    name = str(name).strip().replace("/", "_") or "channel"
    return "_" + name if name.startswith(".") else name


@dataclass
class ChannelPlan:
    """How one source column becomes one stored channel."""

    name: str
    column: int
    source_label: str
    original_unit: str | None
    unit: str
    factor: float
    description: str = ""
    mapped_by: str = ""
    offset: float = 0.0        # Pa added after the factor (−ambient for an absolute channel, see plan_channels)


def plan_channels(source: Source, channel_map: dict | None = None, units: dict | None = None,
                  ambiguous: str = "refuse", ambient=None, unit_conflict: str = "refuse") -> list:
    """Map source columns to stored channels and choose their units.

    Explicit ``channel_map`` entries (``{"P1": "source name"}``) win; the
    remaining P1..P4 are found by name (:func:`auto_target`); every other column
    is kept under its own name. ``units`` (``{"P2": "bar"}``, keyed by stored or
    source name) override the source's units. Two columns that match one of P1..P4 are
    refused (``ambiguous="refuse"``), or (``"keep"``, for ``drillproc info``, which describes a
    file without choosing) both kept unmapped under their own names and listed in
    ``source.notes["ambiguous"]`` (``{"P1": [label, label]}``).

    A channel in an absolute-pressure unit (``bar(a)``, ``psia``, ``kPa abs``) is converted to gauge
    pressure when ``ambient`` gives the barometric pressure at the test (Pa absolute): stored
    = value·factor − ambient, the original unit kept. Without it, P1-P4 in such a unit are refused
    (other channels are kept in their source unit); ``ambient="keep"`` (``drillproc info``) keeps P1-P4
    in their source unit too and lists them in ``source.notes["absolute"]`` (``{"P1": "bar(a)"}``).

    A column whose unit the source gives twice, differently (``Flow [l/min]`` over a units row of
    ``m3/s``), is refused unless ``units`` settles it; ``unit_conflict="keep"`` (``drillproc info``) keeps
    it in the unit the reader took (the units row's) and lists it in ``source.notes["unit_conflicts"]``
    (``{"Flow": message}``).

    Parameters
    ----------
    source : Source
        The described file; ``source.notes`` gains ``"ambiguous"`` / ``"absolute"`` /
        ``"unit_conflicts"`` entries in the ``"keep"`` modes.
    channel_map : dict of str to str, optional
        Stored name -> source label or name.
    units : dict of str to str, optional
        Stored or source name -> unit text.
    ambiguous : {"refuse", "keep"}, default "refuse"
        What to do with two columns that match one of P1..P4.
    ambient : float or "keep", optional
        Barometric pressure at the test, Pa absolute.
    unit_conflict : {"refuse", "keep"}, default "refuse"
        What to do with a column whose unit is given twice, differently.

    Returns
    -------
    list of ChannelPlan
        P1..P4 first (in order), then other mapped names, then the kept columns.

    Raises
    ------
    ChannelError
        A ``channel_map`` entry that matches no, several or an already mapped column; an
        ambiguous P1..P4 under ``"refuse"``; a ``units`` key naming no channel.
    UnitError
        P1..P4 without a unit, in an unknown unit, or in an absolute unit without ``ambient``;
        an unknown unit given in ``units``.
    """
    columns = source.columns
    check_drop(source, channel_map, units)
    numbers = source.column_numbers or list(range(1, len(columns) + 1))
    available = ", ".join(f"'{c.label}'" for c in columns) or "(none)"
    assigned: dict[str, tuple[int, str]] = {}
    used: dict[int, str] = {}
    for target, wanted in (channel_map or {}).items():
        target = str(target).strip()
        if not target:
            raise worded(ChannelError, lambda w: (f"--channel '={wanted}'" if w is WORDS["cli"] else
                                                  f"channel_map={{'': {str(wanted)!r}}}")
                         + ": the channel name before '=' is empty.")
        canon = target.upper() if target.upper() in CANONICAL else target
        hits = match_column(columns, wanted, numbers)
        if not hits:
            number = _POSITION.fullmatch(str(wanted).strip())
            if number:          # was "no column '#9'" for a file of 4 data columns
                last = max(numbers, default=0) if source.dropped else len(columns)
                raise worded(ChannelError, lambda w: f"{w['given']('channel_map', canon, wanted)}: {source.path} "
                             f"has {last} data column{'s' if last != 1 else ''} (the time column not counted), so #N "
                             f"runs from #1 to #{last}; columns there: {available}.")
            key = str(wanted).strip().lower()
            why = next((what for name, what, _ in source.unread
                        if key in (name.lower(), name.rsplit("/", 1)[-1].lower())), None)
            if why is not None:
                # a complex P1 was "no column 'P1'", which it is in the file (session 25's audit)
                raise worded(ChannelError, lambda w: f"{w['given']('channel_map', canon, wanted)}: in {source.path}, "
                             f"{why}, and a channel is a dataset of real numbers along one axis: export it so, or "
                             f"map another column; columns there: {available}.")
            raise worded(ChannelError, lambda w: f"{w['given']('channel_map', canon, wanted)}: no column '{wanted}' "
                         f"in {source.path}; columns there: {available}.")
        if len(hits) > 1:
            raise worded(ChannelError, lambda w: f"{w['given']('channel_map', canon, wanted)}: ambiguous, matches "
                         f"{', '.join(_numbered(columns, hits, numbers))}. "
                         + _tell_apart_mapped(columns, hits, canon, numbers, w))
        if hits[0] in used:
            raise worded(ChannelError, lambda w: f"{w['option']('channel_map')}: column '{columns[hits[0]].label}' "
                         f"is mapped twice ({used[hits[0]]} and {canon}).")
        assigned[canon] = (hits[0], "--channel")
        used[hits[0]] = canon
    candidates: dict[str, list[int]] = {}
    for i, col in enumerate(columns):
        if i in used:
            continue
        target = auto_target(col.name)
        if target and target not in assigned:
            candidates.setdefault(target, []).append(i)
    for target in CANONICAL:
        hits = candidates.get(target, [])
        if len(hits) > 1 and ambiguous == "keep":
            source.notes.setdefault("ambiguous", {})[target] = [columns[i].label for i in hits]
            continue
        if len(hits) > 1:
            raise worded(ChannelError, lambda w: (
                f"{source.path}: channel {target} is ambiguous: columns "
                f"{' and '.join(_numbered(columns, hits, numbers))} both match. Choose one with "
                f"{w['given']('channel_map', target, '<source name>')}"
                + (f", or by its number ({w['given']('channel_map', target, f'#{numbers[hits[0]]}')})."
                   if _shared_label(columns, hits) else ".")))
        if hits:
            assigned[target] = (hits[0], "name")
            used[hits[0]] = target
    names_taken = set(assigned) | set(source.notes.get("ambiguous", {}))
    order = [t for t in CANONICAL if t in assigned] + [t for t in assigned if t not in CANONICAL]
    plan_targets = [(t, assigned[t][0], assigned[t][1]) for t in order]
    for i, col in enumerate(columns):
        if i in used:
            continue
        base = _safe_name(col.name)
        name, k = base, 2
        while name in names_taken or name.upper() in CANONICAL and name.upper() in names_taken:
            name, k = f"{base}_{k}", k + 1
        names_taken.add(name)
        plan_targets.append((name, i, "kept"))

    overrides = {}
    for key, unit in (units or {}).items():
        key_s = str(key).strip()
        target = None
        for name, i, _ in plan_targets:
            if key_s.upper() == name.upper() or i in match_column(columns, key_s, numbers):
                target = name
                break
        if target is None:
            raise worded(ChannelError, lambda w: f"{w['given']('units', key, unit)}: no channel '{key}'; channels: "
                         f"{', '.join(n for n, _, _ in plan_targets)}.")
        overrides[target] = str(unit)

    plans = []
    for name, i, how in plan_targets:
        col = columns[i]
        if col.conflict and name not in overrides:
            if unit_conflict != "keep":
                # refused at read time, where --unit could not settle it (session 19's verification review)
                raise worded(DataError, lambda w: f"{col.conflict} Or give the unit with "
                             f"{w['given']('units', name, '<unit>')}.")
            # described, not refused, by drillproc info, which refused the whole file (session 21)
            said = col.conflict.removeprefix(f"{source.path}: ")
            source.notes.setdefault("unit_conflicts", {})[name] = said
        given = overrides.get(name, col.unit)
        located = col.where or f"column '{col.label}'"

        def where_in(w, name=name, located=located):
            """What the unit belongs to, in the words ``w``: ``--unit P2`` (``units['P2']``) for an override."""
            if name not in overrides:
                return f"{name} ({located})"
            return f"{w['option']('units')} {name}" if w is WORDS["cli"] else f"units[{name!r}]"

        where = where_in(WORDS["cli"])
        clash = case_clash_message(given, where) if name in CANONICAL and given else None
        if clash is not None:             # (before the absolute path: 'mPa(a)' with --ambient read as MPa)
            raise worded(UnitError, lambda w: f"{source.path}: "
                         f"{case_clash_message(given, where_in(w), words=w, channel=name)}")
        base = absolute_base(given)
        if base is not None and ambient is not None and ambient != "keep":
            description = (PRESSURE_CHANNELS.get(name, "") + f"; gauge = absolute {given} - ambient "
                           f"{float(ambient):g} Pa (--ambient)").lstrip("; ")
            plans.append(ChannelPlan(name, i, col.label, given, "Pa", PRESSURE_UNITS[base], description, how,
                                     offset=-float(ambient)))
            continue
        if base is not None and ambient == "keep" and name in CANONICAL:
            source.notes.setdefault("absolute", {})[name] = given
            plans.append(ChannelPlan(name, i, col.label, given, str(given), 1.0, PRESSURE_CHANNELS[name], how))
            continue
        if name in CANONICAL:
            try:
                canon_unit = normalize_unit(given, context=where) if given not in (None, "") else None
            except UnitError:
                if name in overrides:
                    raise _unit_refusal(given, name, where_in) from None
                if base is not None:
                    raise worded(UnitError, lambda w: f"{source.path}: "
                                 f"{absolute_message(given, f'{name} ({located})', base, words=w)}") from None
                raise worded(UnitError, lambda w: f"{source.path}: Unknown pressure unit '{given}' for {name} "
                             f"({located}). Known units: {known_units_text()}. Override it with "
                             f"{w['given']('units', name, 'bar')} (or Pa, kPa, MPa, ...).") from None
            if canon_unit is None:
                raise worded(UnitError, lambda w: f"{source.path}: no unit for {name} ({located}). Known units: "
                             f"{known_units_text()}. Give it with {w['given']('units', name, 'bar')} (or Pa, kPa, "
                             "MPa, ...).")
            plans.append(ChannelPlan(name, i, col.label, given, "Pa", PRESSURE_UNITS[canon_unit],
                                     PRESSURE_CHANNELS[name], how))
            continue
        canon_unit = None
        if given not in (None, ""):
            try:
                canon_unit = normalize_unit(given, context=where)
            except UnitError:
                # an override of another channel may name a unit drillproc knows but does not convert
                # ('--unit Flow=m3/s', which settles a unit given twice)
                if name in overrides and not is_known_unit(given):
                    raise _unit_refusal(given, name, where_in) from None
                canon_unit = None
        if canon_unit is not None:
            plans.append(ChannelPlan(name, i, col.label, given, "Pa", PRESSURE_UNITS[canon_unit], "", how))
        else:
            plans.append(ChannelPlan(name, i, col.label, given, str(given or ""), 1.0, "", how))
    return plans


def _unit_refusal(unit, name: str, where_in) -> UnitError:
    """:func:`~pipeline.units.normalize_unit`'s refusal of ``unit``, given for channel ``name`` in ``units``, in
    both vocabularies: ``for units['P2'] ... units={'P2': 'MPa'}`` and ``for --unit P2 ... --unit P2=MPa``
    (``where_in(words)`` names what the unit belongs to)."""
    def build(w):
        try:
            normalize_unit(unit, context=where_in(w), words=w, channel=name)
        except UnitError as exc:
            return str(exc)
        raise AssertionError(f"unit {unit!r} was refused, then taken")   # (normalize_unit is deterministic)

    return worded(UnitError, build)


# --- block processing ------------------------------------------------------------------------------------
class _GapTracker:
    """Finds runs of non-finite samples in one channel across blocks."""

    def __init__(self, name):
        self.name = name
        self.runs: list[list[int]] = []
        self.open_start: int | None = None
        self.infinite: set[int] = set()       # starts of the runs that hold an infinite value

    def feed(self, values: np.ndarray, offset: int) -> list | None:
        """Track block ``values`` starting at sample ``offset``; return the first run that ended here.

        Parameters
        ----------
        values : ndarray, shape (n_rows,)
            One channel's values in this block.
        offset : int
            Sample index of ``values[0]`` in the whole recording.

        Returns
        -------
        list of int or None
            ``[start, stop)`` sample indices of the first run of non-finite samples that ended in
            this block, or None.
        """
        bad = ~np.isfinite(values)
        finished = []
        if not bad.any():
            if self.open_start is not None:
                finished.append([self.open_start, offset])
                self.open_start = None
        else:
            edges = np.flatnonzero(np.diff(np.concatenate(([0], bad.view(np.int8), [0]))))
            infinite = np.isinf(values)
            for s, e in zip(edges[0::2], edges[1::2]):
                start = offset + int(s)
                if self.open_start is not None:
                    if s == 0:
                        start = self.open_start
                    else:
                        finished.append([self.open_start, offset])
                    self.open_start = None
                if infinite[s:e].any():
                    self.infinite.add(start)
                if e == len(values):
                    self.open_start = start
                else:
                    finished.append([start, offset + int(e)])
        self.runs.extend(finished)
        return finished[0] if finished else None

    def close(self, n_total: int) -> list | None:
        """End the tracking; return the run still open at the end of the data, or None.

        Parameters
        ----------
        n_total : int
            Number of samples in the recording (the end of an open run).

        Returns
        -------
        list of int or None
            ``[start, n_total)``, or None when no run was open.
        """
        if self.open_start is not None:
            run = [self.open_start, n_total]
            self.runs.append(run)
            self.open_start = None
            return run
        return None


#: Steps of 1.5-2 sample intervals checked for a blank line before them (each a walk through the text
#: of its block); more than this many in a file mean a coarsely printed time column, left unjudged.
BLANK_CHECKS = 3
#: A time column that repeats a time this often in one block is printed too coarsely (one or two repeats
#: are repeated rows)
COARSE_MIN_REPEATS = 3


def _gap_error(source: Source, tracker: _GapTracker, run: list, fs_hint: float | None,
               complete: bool = True) -> DataError:
    """The :class:`DataError` for the first run of missing samples ``run`` of a channel, with the channel's
    runs and missing samples in all (``tracker.runs``; ``complete``: whether the whole file was scanned)."""
    start, stop = run
    t = f" (t = {start / fs_hint:.6g} s)" if fs_hint else ""
    what = "missing (NaN or infinite)" if start in tracker.infinite else "missing (NaN)"
    n_runs, n_missing = len(tracker.runs), sum(b - a for a, b in tracker.runs)
    # only the first run was named: a file with many more was repaired and refused again, one run at a
    # time (session 21)
    if n_runs == 1 and complete:
        total = f" (the only run of missing samples in {tracker.name})"
    else:
        least = "" if complete else "at least "
        total = (f" (the first of {least}{count(n_runs, 'run')} of missing samples in {tracker.name}, {least}"
                 f"{count(n_missing, 'sample')} in all"
                 f"{'' if complete else ', counted up to a later fault in the file'})")
    # ('1 ... sample at samples 50..50': session 21)
    at = f"sample {start}" if stop - start == 1 else f"samples {start}..{stop - 1}"
    return worded(DataError, lambda w: f"{source.path}: channel {tracker.name} has {stop - start} {what} sample"
                  f"{'s' if stop - start > 1 else ''} at {at}{t}, starting at {source.where(start)}{total}. Repair "
                  f"the export, or pass {w['given']('allow_gaps')} to keep them as "
                  "NaN.")


def _count_remaining_gaps(blocks, plan, tracker: _GapTracker, n: int) -> bool:
    """Feed channel ``plan``'s values in the rest of ``blocks`` (from sample ``n``) to ``tracker``, to count its
    runs of missing samples in all; True if the whole file was read (a later fault or warning is not raised:
    the gap is refused whatever follows)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for block in blocks:
                col = block.values[:, plan.column]
                with np.errstate(over="ignore", invalid="ignore"):
                    arr = col * plan.factor if plan.factor != 1.0 else col
                tracker.feed(arr, n)
                n += col.shape[0]
        tracker.close(n)
        return True
    except (DrillprocError, OSError, ValueError):
        return False


#: No chamber pressure comes near this, Pa (1000 MPa); a finite reading beyond it is a wrong unit or a
#: damaged value (also one that overflows in the unit conversion), not a missing sample.
PRESSURE_LIMIT_PA = 1.0e9


def _check_pressure_range(source: Source, plan, col: np.ndarray, arr: np.ndarray, n: int) -> None:
    """Refuse a pressure block holding a finite reading beyond :data:`PRESSURE_LIMIT_PA` (NaN and
    infinite source values are missing samples, handled by the gap rules)."""
    if arr.size == 0:
        return
    if np.fmax.reduce(arr) <= PRESSURE_LIMIT_PA and np.fmin.reduce(arr) >= -PRESSURE_LIMIT_PA:
        return
    bad = np.flatnonzero((np.abs(arr) > PRESSURE_LIMIT_PA) & np.isfinite(col))
    if bad.size == 0:
        return                            # infinite in the source itself: a missing sample (gap rules)
    k = int(bad[0])
    unit = plan.original_unit or plan.unit
    raise worded(DataError, lambda w: f"{source.path}: channel {plan.name} reads {col[k]:.6g} {unit} at "
                 f"{source.where(n + k)}, beyond any chamber pressure ({PRESSURE_LIMIT_PA / 1e6:g} MPa). Check its "
                 f"unit ({w['given']('units', plan.name, '<unit>')}) or repair the export.")


@dataclass
class Result:
    """Outcome of :func:`process`: the rate, sample count and what was found."""

    fs: float
    n_samples: int
    plans: list
    rate: RateDecision
    gaps: dict
    first_time_s: float | None = None


def process(source: Source, sink, *, channel_map=None, units=None, fs=None, allow_gaps=False,
            ambiguous="refuse", ambient=None, unit_conflict="refuse") -> Result:
    """Convert ``source`` block by block and hand the channels to ``sink``.

    ``sink.begin(plans)`` is called once, then ``sink.append({name: array})``
    per block. Checks: time increasing and without jumps, the time-column rate
    against the declared rate (0.1 %), NaN runs (unless ``allow_gaps``). The
    source file's sha256 is computed meanwhile in a worker thread and left in
    ``source.notes["_sha256"]`` for :func:`provenance`.

    Parameters
    ----------
    source : Source
        The described file.
    sink : object
        With ``begin(plans)`` and ``append(dict of str to ndarray)`` (:class:`MemorySink`, the
        HDF5 writer of :mod:`pipeline.ingest`).
    channel_map, units, ambiguous, ambient, unit_conflict
        See :func:`plan_channels`.
    fs : float, optional
        Sample rate, Hz; overrides the declared and time-column rates (a disagreement is warned of).
    allow_gaps : bool, default False
        Keep runs of NaN samples instead of refusing them.

    Returns
    -------
    Result
        The rate decision, sample count, channel plans and gaps found.

    Raises
    ------
    DataError
        Non-increasing or jumping time, disagreeing rates, no rate, an implausible rate, NaN
        gaps (unless ``allow_gaps``), pressure beyond 1000 MPa, no data rows, or the file changed
        while read.
    ChannelError, UnitError
        From :func:`plan_channels`.
    """
    with BackgroundSha256(source.path) as checksum:
        result = _convert(source, sink, channel_map=channel_map, units=units, fs=fs, allow_gaps=allow_gaps,
                          ambiguous=ambiguous, ambient=ambient, unit_conflict=unit_conflict)
        source.notes["_sha256"] = checksum.hexdigest()
    return result


def _convert(source: Source, sink, *, channel_map, units, fs, allow_gaps, ambiguous="refuse", ambient=None,
             unit_conflict="refuse") -> Result:
    plans = plan_channels(source, channel_map, units, ambiguous, ambient, unit_conflict)
    alongside = [what for _, what, beside in source.unread if beside]
    if alongside:
        # a complex P1 or a boolean trigger beside the channels was left out without a word (session 25's audit)
        warnings.warn(f"{source.path}: not read: {'; '.join(alongside)}. A channel is a dataset of real numbers "
                      "along one axis: export the signal so to read it.", DrillprocWarning, stacklevel=2)
    declared = resolve_declared_rate(source)
    if fs is not None:
        fs = float(fs)
        if not math.isfinite(fs) or fs <= 0:
            raise worded(DataError, lambda w: f"{w['given']('fs', f'{fs:g}')}: the sample rate must be a positive "
                         "number of Hz.")
        if not plausible_rate(fs):
            # it was warned of as overriding the export's rate, and then "... outside 1-1e+08 Hz. Fix the export or
            # give the rate with --fs" blamed the export (session 25's audit)
            raise worded(DataError, lambda w: f"{w['given']('fs', f'{fs:g}')}: the sample rate must be within "
                         f"{RATE_RANGE_HZ[0]:g}-{RATE_RANGE_HZ[1]:g} Hz (a percussion recording is sampled at tens of "
                         f"kHz, e.g. {w['given']('fs', 204800)}); leave {w['option']('fs')} out to use the export's "
                         "rate.")
    # a time column left out with --drop leaves the rate to the header or --fs
    def timeless(w):
        return next((f"the time column '{d['source_name']}' is left out with {w['given']('drop', d['given'])}"
                     for d in source.dropped or () if d.get("time_column")), "there is no time column")
    if fs is None and declared is None and not source.has_time and source.bad_rates:
        raise worded(DataError, lambda w: f"{source.path}: the sample rate is invalid: {source.bad_rates[0]}, and "
                     f"{timeless(w)}. Fix the export or give the rate with {w['given']('fs')}, e.g. "
                     f"{w['given']('fs', 204800)}.")
    if fs is None and declared is None and not source.has_time:
        raise worded(DataError, lambda w: f"{source.path}: no sample rate found (no rate in the header or "
                     f"attributes, and {timeless(w)}). Give it with {w['given']('fs')}, e.g. "
                     f"{w['given']('fs', 204800)}.")
    fs_hint = fs or (declared.fs if declared else None)
    sink.begin(plans)
    trackers = {p.name: _GapTracker(p.name) for p in plans}
    n = 0
    t_first = t_prev = None
    coarse_time = False              # times printed too coarsely to tell samples apart (--fs given)
    dt_nominal = None
    blank_warned = False
    blank_checks = BLANK_CHECKS
    blocks = iter(source.blocks())
    for block in blocks:
        values = block.values
        rows = values.shape[0]
        if rows == 0:
            continue
        if source.has_time and block.time is not None:
            t = block.time
            if not np.all(np.isfinite(t)):
                k = int(np.flatnonzero(~np.isfinite(t))[0])
                raise DataError(f"{source.path}: {source.time_where} has no value at {source.where(n + k)}.")
            seq = t if t_prev is None else np.concatenate(([t_prev], t))
            base = n if t_prev is None else n - 1   # row of seq[0]
            d = np.diff(seq)
            repeats = np.flatnonzero(d == 0)
            if not coarse_time and repeats.size >= COARSE_MIN_REPEATS:
                # 'time not increasing at line 204803 (1 s after 1 s)' of times printed with %.6g; with --fs
                # as well (session 19's ingest review): the column cannot tell the samples apart. (One or
                # two repeats are repeated rows, refused below: as coarse times they let lost rows through.)
                at = source.where(base + int(repeats[0]) + 1)
                shown = f"{seq[repeats[0]]:.9g}"
                if fs is None:
                    raise worded(DataError, lambda w: f"{source.path}: {source.time_where} repeats times ({shown} s "
                                 f"at {at}, {repeats.size} times in {d.size} rows): they are printed with too few "
                                 "digits to tell consecutive samples apart. Export the time with more digits, or give "
                                 f"the rate with {w['given']('fs')} (the time column is then not used to time the "
                                 "samples).")
                warnings.warn(worded(DrillprocWarning, lambda w: f"{source.path}: {source.time_where} repeats times "
                                     f"({shown} s at {at}, {repeats.size} times in {d.size} rows: printed with too few "
                                     "digits to tell the samples apart); the samples are timed at "
                                     f"{w['option']('fs')}, and lost rows cannot be found from that column."),
                              stacklevel=2)
                coarse_time = True
            if t_first is None:
                t_first = float(t[0])
            bad = np.flatnonzero(d < 0) if coarse_time else np.flatnonzero(d <= 0)
            jumps = d[:0].astype(np.int64)
            if not coarse_time:
                if dt_nominal is None and d.size:
                    dt_nominal = float(np.median(d))
                if dt_nominal is not None and dt_nominal > 0 and d.size:
                    longest = float(d.max())
                    jumps = (np.flatnonzero(d > 2.0 * dt_nominal) if longest > 2.0 * dt_nominal
                             else d[:0].astype(np.int64))
                    if source.blank_before is not None and blank_checks and longest > 1.5 * dt_nominal:
                        # one lost sample doubles the step, which the 2-interval test (kept for coarsely
                        # printed times) lets through: a step beyond 1.5 over a blank line is one (a data
                        # row exported empty); a few such steps are checked in the text, more mean coarse times
                        near = np.flatnonzero((d > 1.5 * dt_nominal) & (d <= 2.0 * dt_nominal))
                        if near.size > blank_checks:
                            blank_checks = 0
                        elif near.size:
                            blank_checks -= near.size
                            lost = [k for k in near if source.blank_before(base + int(k) + 1)]
                            jumps = np.union1d(jumps, np.asarray(lost, dtype=np.int64))
            # the first fault in the block, whichever it is (a lost row before a repeated one was named as
            # the repeat)
            if jumps.size and (not bad.size or jumps[0] < bad[0]):
                k = int(jumps[0])
                if source.time_inferred:
                    # P1's values read as time jumped before they fell: "time jumps by 1.5 s" (session 25's audit)
                    raise DataError(f"{source.path}: {source.time_where} jumps by {d[k]:.6g} (interval "
                                    f"{dt_nominal:.6g}) at {source.where_gap(base + k + 1)}: it may hold no times. "
                                    f"Name all {len(source.columns) + 1} columns in the header's CHANNELNAME list "
                                    "(or add a time column), or repair the export.")
                raise DataError(
                    f"{source.path}: time jumps by {d[k]:.6g} s (sample interval {dt_nominal:.6g} s) "
                    f"at {source.where_gap(base + k + 1)}: samples are missing. Repair the export.")
            if bad.size:
                k = int(bad[0])
                at = source.where(base + k + 1)
                if source.time_inferred:
                    # 'CHANNELNAME = [P1, P2, P3]' over 4 columns: P1's values were read as time (session 19)
                    raise DataError(f"{source.path}: {source.time_where} is not increasing at {at} ({seq[k + 1]:.9g} "
                                    f"after {seq[k]:.9g}): it holds no times. Name all {len(source.columns) + 1} "
                                    "columns in the header's CHANNELNAME list (or add a time column).")
                if base + k + 1 > 1 and seq[k + 1] <= t_first:
                    raise DataError(f"{source.path}: time restarts at {at} ({seq[k + 1]:.9g} s after {seq[k]:.9g} s, "
                                    f"back to the first sample's {t_first:.9g} s): a second run in the same file. "
                                    "drillproc reads one run per file: export each run to its own file, or split "
                                    f"this one before {at}.")
                repeated = "; a repeated row" if seq[k + 1] == seq[k] else ""
                raise DataError(f"{source.path}: time not increasing at {at} "
                                f"({seq[k + 1]:.9g} s after {seq[k]:.9g} s{repeated}). Sort or repair the export.")
            t_prev = float(t[-1])
        elif block.after_blank is not None and block.after_blank.size and not blank_warned:
            blank_warned = True
            k = int(block.after_blank[0])
            warnings.warn(f"{source.path}: skipped blank data lines, the first at {source.where_gap(n + k)}; with "
                          "no time column it cannot be told whether samples are missing there (if so, every time "
                          "after it is early by as many samples). Check the export, or give it a time column.",
                          DrillprocWarning, stacklevel=2)
        out = {}
        for p in plans:
            col = values[:, p.column]
            with np.errstate(over="ignore"):             # an overflow is caught as out of range below
                arr = col * p.factor if p.factor != 1.0 else np.array(col, dtype=np.float64, copy=True)
            if p.offset:
                arr += p.offset
            if p.unit == "Pa":
                _check_pressure_range(source, p, col, arr, n)
            finished = trackers[p.name].feed(arr, n)
            if finished and not allow_gaps:
                complete = _count_remaining_gaps(blocks, p, trackers[p.name], n + rows)
                raise _gap_error(source, trackers[p.name], finished, fs_hint, complete)
            if allow_gaps and trackers[p.name].infinite:
                # kept as NaN, as --allow-gaps says: an 'inf' cell stayed +inf (session 20's verification review)
                arr[np.isinf(arr)] = np.nan
            out[p.name] = arr
        sink.append(out)
        n += rows
    if n == 0:
        raise DataError(f"{source.path}: no data rows found. Check the export.")
    for p in plans:
        run = trackers[p.name].close(n)
        if run and not allow_gaps:
            raise _gap_error(source, trackers[p.name], run, fs_hint)

    time_rate = None
    if source.has_time and t_first is not None and n > 1 and t_prev > t_first:
        raw = (n - 1) / (t_prev - t_first)
        time_rate = RateDecision(snap_rate(raw), source.time_where, None)
        if time_rate.fs != raw:
            time_rate.snapped_from = raw
        time_rate.evidence = [{"where": source.time_where, "fs_hz": raw}]
    if fs is not None:
        rate = RateDecision(fs, "--fs")
        for other in (declared, time_rate):
            if other is not None:
                rate.evidence += other.evidence
                if disagree(fs, other.fs):
                    # a warning, kept in the provenance and the report: was a log line only, and a wrong
                    # --fs then surfaced as an analysis failure that never named the rate
                    said = f"{other.fs:g} Hz" in other.where         # a header's where names its rate
                    warnings.warn(worded(DrillprocWarning, lambda w: (
                        f"{source.path}: {w['given']('fs', f'{fs:g}')} Hz overrides {other.where}"
                        f"{'' if said else f' ({other.fs:g} Hz)'}; the samples are timed at {w['option']('fs')}. "
                        f"Leave {w['option']('fs')} out if the export's rate is right.")), stacklevel=2)
    elif declared is not None:
        rate = declared
        if time_rate is not None:
            rate.evidence += time_rate.evidence
            if disagree(declared.fs, time_rate.fs):
                raise worded(DataError, lambda w: (
                    f"{source.path}: {declared.where} gives {declared.fs:g} Hz but {source.time_where} gives "
                    f"{time_rate.fs:.6g} Hz (more than 0.1 % apart). Fix the export or give the rate with "
                    f"{w['given']('fs')}."))
    elif time_rate is not None:
        rate = time_rate
        if source.time_unitless and rate.fs < UNITLESS_TIME_MIN_FS:
            warnings.warn(worded(DrillprocWarning, lambda w: f"{source.path}: {source.time_where} has no unit, so it "
                                 f"was read as seconds, which gives {rate.fs:g} Hz; a percussion recording is sampled "
                                 "at tens of kHz. If the times are in ms or µs, name the unit in the header (e.g. "
                                 f"'Time [ms]') or give the rate with {w['given']('fs')}."), stacklevel=2)
    else:
        raise worded(DataError, lambda w: f"{source.path}: the sample rate cannot be found (a single sample and no "
                     f"rate in the header). Give it with {w['given']('fs')}.")
    if fs is None and source.bad_rates:
        warnings.warn(f"{source.path}: ignored an invalid sample rate ({'; '.join(source.bad_rates)}); the rate "
                      f"{rate.fs:g} Hz comes from {rate.where}.", DrillprocWarning, stacklevel=2)
    if not plausible_rate(rate.fs):
        raise worded(DataError, lambda w: f"{source.path}: {rate.where} gives a sample rate of {rate.fs:g} Hz, "
                     f"outside {RATE_RANGE_HZ[0]:g}-{RATE_RANGE_HZ[1]:g} Hz. Fix the export or give the rate with "
                     f"{w['given']('fs')}.")
    if (fs is None and rate.fs < KHZ_AS_HZ_FS
            and not (source.time_unitless and rate is time_rate)):      # (that one is warned of above)
        # 'Sampling frequency 204.800 Hz' (a kHz figure labelled Hz) read as 204.8 Hz without a word, and
        # analyse then blamed P2 (session 19's ingest review)
        warnings.warn(worded(DrillprocWarning, lambda w: f"{source.path}: {rate.where} gives {rate.fs:g} Hz, below "
                             f"{KHZ_AS_HZ_FS / 1e3:g} kHz; a percussion recording is sampled at tens of kHz (the "
                             "paper's SCADAS at 204.8 kHz). If the export writes the rate in another unit (204.800 Hz "
                             f"for 204.8 kHz), give it with {w['given']('fs')}."), stacklevel=2)
    if rate.snapped_from is not None:
        logger.info("%s: sample rate %.9g Hz from %s snapped to the nominal %g Hz",
                    source.path.name, rate.snapped_from, rate.where, rate.fs)
    gaps = {name: tr.runs[:100] for name, tr in trackers.items() if tr.runs}
    return Result(rate.fs, n, plans, rate, gaps, t_first if source.has_time else None)


class MemorySink:
    """Collect channels in memory (for :func:`pipeline.read`)."""

    def begin(self, plans):
        """Start one list of blocks per planned channel.

        Parameters
        ----------
        plans : list of ChannelPlan
        """
        self.parts = {p.name: [] for p in plans}

    def append(self, block: dict):
        """Keep one block of each channel.

        Parameters
        ----------
        block : dict of str to ndarray
            Channel name -> values of this block, SI.
        """
        for name, arr in block.items():
            self.parts[name].append(arr)

    def arrays(self) -> dict:
        return {name: (np.concatenate(parts) if len(parts) != 1 else parts[0])
                for name, parts in self.parts.items()}


def channel_infos(plans) -> list:
    """The :class:`~pipeline.recording.ChannelInfo` of each planned channel, in plan order.

    Parameters
    ----------
    plans : list of ChannelPlan

    Returns
    -------
    list of ChannelInfo
    """
    return [ChannelInfo(p.name, p.unit, p.original_unit, p.source_label, p.description) for p in plans]


def provenance(source: Source, result: Result, options: dict) -> dict:
    """The provenance document of a recording made from ``source``.

    Parameters
    ----------
    source : Source
        The read file; its sha256 left by :func:`process` in ``notes["_sha256"]`` is taken (and
        removed), else computed.
    result : Result
        What :func:`process` found.
    options : dict
        The reader options; those left at their defaults are omitted.

    Returns
    -------
    dict
        Source file name, path, size and sha256, format, options, versions, channel mapping,
        sample-rate decision, reader notes, and (when present) first sample time, gaps and
        ambient pressure.
    """
    from .. import __version__

    path = Path(source.path)
    prov = {
        "source_file": path.name,
        "source_path": str(path.resolve()),
        "source_size_bytes": path.stat().st_size,
        "source_sha256": source.notes.pop("_sha256", None) or file_sha256(path),
        "format": source.format,
        "options": {k: v for k, v in options.items() if not _unset(v)},
        "drillproc_version": __version__,
        "ingest_time": now_iso(),
        "channel_mapping": {p.name: p.source_label for p in result.plans},
        "mapped_by": {p.name: p.mapped_by for p in result.plans},
        "sample_rate": result.rate.as_dict(),
        "reader": dict(source.notes),
    }
    if source.dropped:
        # the columns left out with --drop: the canonical file says what it does not hold
        prov["dropped_columns"] = [dict(d) for d in source.dropped]
    if result.first_time_s is not None:
        # sample k of the recording is at first_time_s + k / fs on the export's own clock
        prov["first_sample_time_s"] = result.first_time_s
    if result.gaps:
        prov["gaps"] = {k: v for k, v in result.gaps.items()}
    absolute = {p.name: p.original_unit for p in result.plans if p.offset}
    if absolute:
        # gauge = absolute - ambient: the ambient pressure given for the test, and the channels it was taken from
        prov["ambient_pa"] = -next(p.offset for p in result.plans if p.offset)
        prov["absolute_channels"] = absolute
    return prov


def _unset(value) -> bool:
    """An option left at its default (None, False, an empty container), judged without ``==``: a
    numpy scalar compared with ``()`` is an empty array, whose truth value raises."""
    return value is None or value is False or (isinstance(value, (dict, tuple, list)) and not value)


def read_source(source: Source, *, channel_map=None, units=None, fs=None, allow_gaps=False, ambiguous="refuse",
                ambient=None, unit_conflict="refuse", drop=None, **ignored) -> Recording:
    """Read a whole Source into an in-memory :class:`Recording` (SI, with provenance); ``ambiguous``,
    ``ambient`` (Pa absolute, or "keep"), ``unit_conflict``: see :func:`plan_channels`.

    Parameters
    ----------
    source : Source
        The described file.
    drop : iterable of str, optional
        Columns to leave out (:func:`apply_drop`; a text reader has left them out already).
    channel_map, units, ambiguous, ambient, unit_conflict
        See :func:`plan_channels`.
    fs : float, optional
        Sample rate, Hz.
    allow_gaps : bool, default False
        Keep NaN runs.
    **ignored
        Other options (e.g. ``require``), accepted and ignored.

    Returns
    -------
    Recording
        In memory, pressures in gauge Pa.

    Raises
    ------
    DataError, ChannelError, UnitError
        See :func:`process`.
    """
    sink = MemorySink()
    source = apply_drop(source, drop)
    options = {"channel_map": channel_map, "units": units, "fs": fs, "allow_gaps": allow_gaps,
               "ambient_pa": ambient if ambient != "keep" else None, "drop": list(drop) if drop else None}
    result = process(source, sink, channel_map=channel_map, units=units, fs=fs, allow_gaps=allow_gaps,
                     ambiguous=ambiguous, ambient=ambient, unit_conflict=unit_conflict)
    return Recording(sink.arrays(), result.fs, channel_infos(result.plans), start_time=source.start_time,
                     header=source.header, provenance=provenance(source, result, options),
                     synthetic=source.synthetic)
