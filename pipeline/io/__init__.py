"""Reader registry: one module per format, each with ``sniff(path)`` and ``read(path, **options)``.

Adding a format is one new module and one line in :data:`READERS`.
:func:`read` probes the readers in order unless ``format`` is given; a reader given by name
that refuses the file says which format the file looks like (:func:`forced_format`).
"""

from __future__ import annotations

import importlib
import warnings
from contextlib import contextmanager, nullcontext
from pathlib import Path

from ..errors import WORDS, ArgumentError, DataError, DrillprocWarning, FormatError, cli_text, reissue, worded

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


#: readers whose ``sniff`` takes ``drop`` (the columns to leave out)
DROPPING_SNIFFERS = ("testlab-text", "csv")


def _module(name: str):
    return importlib.import_module(READERS[name], __name__)


def supported_formats() -> list[str]:
    """The readers' names, in the order :func:`read` probes them.

    Returns
    -------
    list of str
        E.g. ``["drillproc-h5", "mat", "hdf5-export", "uff", "testlab-text", "csv"]``; each is a
        ``format=`` of :func:`read` and :func:`pipeline.ingest.ingest`.
    """
    return list(READERS)


def detect_format(path, drop=None) -> str:
    """Return the name of the first reader whose ``sniff`` accepts ``path``.

    Parameters
    ----------
    path : str or Path
        The file to probe.
    drop : iterable of str, optional
        Columns to leave out: a text export that reads only without them (a column of words or
        clock times beside the numbers) is taken by the text readers.

    Returns
    -------
    str
        A key of :data:`READERS` (e.g. ``"testlab-text"``).

    Raises
    ------
    FormatError
        The file is missing, a directory, empty, a damaged or signal-less HDF5 file, or in no
        supported format (the message names the supported ones and suggests ``format=``; the CLI's
        ``--format``).
    """
    path = Path(path)
    if not path.exists():
        raise FormatError(f"File '{path}' does not exist.")
    if path.is_dir():
        raise FormatError(f"'{path}' is a directory, not a recording file.")
    if path.stat().st_size == 0:
        raise FormatError(f"File '{path}' is empty (0 bytes). Check the export.")
    _refuse_own_result(path)
    for name in READERS:
        # the text readers find the layout without the columns to drop (a placeholder '---' there, which
        # their plain sniff refuses, or a column of words, which no reader took)
        if (_module(name).sniff(path, drop=tuple(drop)) if drop and name in DROPPING_SNIFFERS
                else _module(name).sniff(path)):
            return name
    from ._common import compressed_refusal

    damaged = compressed_refusal(path)     # a cut zip or gzip, an empty one (session 25's audit)
    if damaged is not None:
        raise damaged
    _refuse_unread_hdf5(path)
    from .text import explain_unread

    refusal = explain_unread(path)        # (in both vocabularies: --drop 'Status' / drop=['Status'])
    if refusal is not None:
        raise refusal
    raise worded(FormatError, lambda w: f"'{path}' is not in a recognised format. Supported formats: "
                 f"{', '.join(READERS)}. Name one with {'--format' if w is WORDS['cli'] else 'format='}.")


def _refuse_own_result(path: Path) -> None:
    """A :class:`FormatError` naming a file drillproc wrote as a result (summary.json, cycles.csv,
    sweep.csv, a campaign table, a report's files) for what it is: the readers refused it with advice
    meant for an export ("Name one with --format", "export the recording without" a column)."""
    from .own_results import refusal

    why = refusal(path)
    if why is not None:
        raise FormatError(why)


def _refuse_unread_hdf5(path: Path) -> None:
    """Say what is wrong with an HDF5 file that no reader took (damaged, or holding no signals).

    A truncated canonical recording, analysis.h5 or export is no unknown format: naming
    ``--format`` would send the engineer the wrong way.
    """
    from ._mat73 import HDF5_SIGNATURE     # at byte 0, or after a MATLAB-style 512-byte userblock

    with open(path, "rb") as fh:
        head = fh.read(8)
        fh.seek(512)
        after_userblock = fh.read(8)
    if HDF5_SIGNATURE not in (head, after_userblock):
        return
    import h5py

    try:
        with h5py.File(path, "r"):
            pass
    except OSError as exc:
        raise FormatError(f"'{path}' is an HDF5 file that cannot be opened ({exc}): it is probably truncated or "
                          "damaged. Copy it again, or re-run the command that wrote it.") from exc
    from .hdf5_export import CHANNEL_IS, explain_unread

    found = explain_unread(path)             # complex, boolean or text datasets (session 25's audit)
    if found:
        raise FormatError(f"'{path}' is an HDF5 file but holds neither a drillproc recording nor numeric datasets of "
                          f"an export: {found}. {CHANNEL_IS}.")
    raise FormatError(f"'{path}' is an HDF5 file but holds neither a drillproc recording nor numeric datasets of "
                      "an export. Check that it is the right file.")


def looks_like(path) -> str | None:
    """The first format (in probing order) whose ``sniff`` accepts ``path``, or None.

    Unlike :func:`detect_format` it never raises: it names what a file looks like in an error
    message about another reader.

    Parameters
    ----------
    path : str or Path
        The file to probe.

    Returns
    -------
    str or None
        A key of :data:`READERS`, or None for a missing, empty or unreadable file or one no
        reader accepts.
    """
    try:
        path = Path(path)
        if not path.is_file() or path.stat().st_size == 0:
            return None
        return next((name for name in READERS if _module(name).sniff(path)), None)
    except OSError:
        return None


@contextmanager
def forced_format(path, format: str):
    """Add what ``path`` looks like to an error of the reader ``format`` forced on it.

    A reader named by ``--format`` refuses a file of another format in its own terms ("not a text
    export (binary content)"), or, for a text reader given another text format (a UFF file), in
    terms of its values ("empty cell ... Repair the export"). When another reader's ``sniff``
    accepts the file, the error (a :class:`FormatError` or :class:`DataError`, same class,
    chained to the reader's) also names that format and what to do. Other errors, and a file
    that looks like ``format`` itself or like nothing known, pass unchanged.

    Parameters
    ----------
    path : str or Path
        The file the forced reader is reading.
    format : str
        The reader's name (a key of :data:`READERS`), as given with ``--format``.

    Yields
    ------
    None

    Raises
    ------
    FormatError, DataError
        The reader's error, re-raised with the format ``path`` looks like appended when that is
        another known format.
    """
    try:
        yield
    except (FormatError, DataError) as exc:
        from .own_results import refusal

        own = refusal(path) if Path(path).is_file() else None
        if own is not None:             # a result of drillproc's own, refused by the reader forced on it
            raise type(exc)(own) from exc
        other = looks_like(path)
        if other is None or other == format:
            raise
        advice = f" It looks like a {other} file: omit format=, or use format={other!r}."
        cli_advice = f" It looks like a {other} file: omit --format, or use --format {other}."
        raise type(exc)(f"{exc}{advice}", cli=cli_text(exc) + cli_advice) from exc


#: Options of :func:`read` (the export readers' :func:`~pipeline.io._common.read_source`), with the value
#: that means "not given".
READ_OPTIONS = {"channel_map": None, "units": None, "fs": None, "allow_gaps": False, "ambiguous": "refuse",
                "ambient": None, "unit_conflict": "refuse", "drop": None}


def _check_read_arguments(path, options) -> None:
    import os

    if not isinstance(path, (str, os.PathLike)):
        raise ArgumentError(f"pipeline.read: path must be a file name (str or Path), not {type(path).__name__} "
                            f"{path!r}.")
    unknown = [k for k in options if k not in READ_OPTIONS]
    if unknown:
        raise ArgumentError(f"pipeline.read: unknown option{'s' if len(unknown) > 1 else ''} "
                            f"{', '.join(unknown)}. Known options: {', '.join(READ_OPTIONS)}.")


def check_reader_options(where: str, channel_map=None, units=None, fs=None, ambient=None, require=None,
                         drop=None, **_others) -> None:
    """:class:`ArgumentError` for reader options of the wrong type (``where`` names the function).

    ``channel_map`` and ``units`` are dicts of str; ``fs`` a number of Hz; ``ambient`` a number of
    Pa (or "keep"); ``require`` a list of channel names, not one string (whose characters would
    be taken for names).

    Parameters
    ----------
    where : str
        The function named in the message (``"pipeline.read"``).
    channel_map : dict of str to str, optional
        Stored channel name -> source column name.
    units : dict of str to str, optional
        Channel name -> unit text.
    fs : float, optional
        Sample rate, Hz.
    ambient : float or "keep", optional
        Barometric pressure, Pa absolute.
    require : list of str, optional
        Channel names that must be present.
    drop : list of str, optional
        Columns to leave out, by name or ``#N``.
    **_others
        Other reader options, not checked here.

    Raises
    ------
    ArgumentError
        An option of the wrong type.
    """
    import numbers
    from collections.abc import Mapping

    for name, value, example in (("channel_map", channel_map, "{'P2': 'p_rear'}"), ("units", units, "{'P2': 'bar'}")):
        if value is not None and not (isinstance(value, Mapping)
                                      and all(isinstance(k, str) and isinstance(v, str) for k, v in value.items())):
            raise ArgumentError(f"{where}: {name} must be a dict of channel name -> text, e.g. {example}, "
                                f"not {value!r}.")
    for name, value, unit in (("fs", fs, "Hz"), ("ambient", ambient, "Pa absolute")):
        if value is None or (name == "ambient" and value == "keep"):
            continue
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ArgumentError(f"{where}: {name} must be a number of {unit}, not {value!r}.")
    if require is not None and (isinstance(require, (str, bytes)) or not isinstance(require, (list, tuple, set))
                                or not all(isinstance(r, str) for r in require)):
        raise ArgumentError(f"{where}: require must be a list of channel names, e.g. ['P1', 'P2', 'P3', 'P4'], "
                            f"not {require!r}.")
    if drop is not None and (isinstance(drop, (str, bytes)) or not isinstance(drop, (list, tuple))
                             or not all(isinstance(d, str) for d in drop)):
        # (one string would be taken for a list of one-letter names)
        raise ArgumentError(f"{where}: drop must be a list of column names (or '#N'), e.g. ['Marker'], "
                            f"not {drop!r}.")


def read(path, format: str | None = None, **options):
    """Read ``path`` into a :class:`~pipeline.recording.Recording`.

    Parameters
    ----------
    path : str or Path
    format : str, optional
        One of :func:`supported_formats`; detected from the content if omitted.
    **options
        Passed to an export's reader: ``channel_map`` ({"P1": source name}), ``units``
        ({"P2": "bar"}), ``fs`` (Hz), ``allow_gaps``, ``ambiguous``, ``ambient`` (Pa absolute), ``drop``
        (columns to leave out, ``["Marker"]``), as for :func:`pipeline.ingest.ingest`;
        ``unit_conflict="keep"`` (as ``drillproc info`` passes it) reads a column whose unit is given
        twice, differently, in the units row's unit instead of refusing it
        (:func:`pipeline.io._common.plan_channels`).

    Returns
    -------
    Recording
        In memory for an export; a canonical drillproc ``.h5`` is read lazily, its file open until
        ``rec.close()`` or the end of ``with pipeline.read(path) as rec:`` (``rec.to_memory()``
        keeps a copy).

    Raises
    ------
    FormatError
        The file is missing or in no supported format.
    ArgumentError
        ``path`` not a file name, an unknown option, or options for a canonical recording, which
        is read as stored (re-ingest it with :func:`pipeline.ingest.ingest` to change it); only
        ``drop`` applies to one, which reads it into memory without those channels, as ingest would
        write it.
    """
    _check_read_arguments(path, options)
    check_reader_options("pipeline.read", **options)
    name = detect_format(path, drop=options.get("drop")) if format is None else format
    if name not in READERS:
        raise FormatError(f"Unknown format '{format}'. Supported formats: {', '.join(READERS)}.")
    if name == "drillproc-h5":
        # a mapping, units, rate or ambient would change the data; the tolerance flags (allow_gaps,
        # ambiguous, ambient="keep", unit_conflict, as drillproc info passes them for any file) do not apply
        given = [k for k in ("channel_map", "units", "fs", "ambient")
                 if options.get(k) is not None and not (k == "ambient" and options[k] == "keep")]
        if given:
            raise ArgumentError(f"'{path}' is a drillproc recording, read as stored: {', '.join(given)} "
                                f"appl{'ies' if len(given) == 1 else 'y'} to exports only. Re-ingest it with "
                                "pipeline.ingest.ingest(path, out, ...) to change its mapping, units or rate.")
    if format is not None and not Path(path).exists():
        raise FormatError(f"File '{path}' does not exist.")
    with forced_format(path, format) if format is not None else nullcontext():
        if name == "drillproc-h5" and options.get("drop"):
            return _read_canonical_dropping(path, options)
        if name == "drillproc-h5":
            return _module(name).read(path, **options)  # its ingest's warnings are in its provenance
        return _read_export(path, name, options)


def _read_canonical_dropping(path, options: dict):
    """A canonical recording without the channels ``options["drop"]`` names, in memory, as
    :func:`pipeline.ingest.ingest` would write it with that ``drop`` (its history kept).

    ``drillproc info REC.h5 --drop flow`` refused with a message naming a library call, while ``drillproc
    ingest REC.h5 --drop flow`` left the channel out (session 21).
    """
    from . import _common

    rec = _module("drillproc-h5").read(path)
    try:
        source = _common.source_from_recording(rec.to_memory(), path, "drillproc-h5")
        history = list(rec.history)
    finally:
        rec.close()
    out = _common.read_source(source, **options)
    out.history = history + out.history
    return out


def _read_export(path, name: str, options: dict):
    """An export read with its reader's :class:`DrillprocWarning` s kept in ``provenance.warnings``.

    As :func:`pipeline.ingest.ingest` keeps them: an export cut short (fewer rows than its header
    says, a truncated last row) read straight by ``drillproc analyse`` was warned of on the terminal
    only, and its summary and report said no warning was issued. Every warning is still issued, in
    order, once the read is over (a failed one's too).
    """
    issued = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                rec = _module(name).read(path, **options)
            finally:
                issued = list(caught)
        kept = [cli_text(w.message) for w in issued if issubclass(w.category, DrillprocWarning)]   # (as ingest)
        if kept:
            rec.provenance["warnings"] = list(rec.provenance.get("warnings") or []) + kept
        return rec
    finally:
        reissue(issued)      # at the caller's line, not inside the reader
