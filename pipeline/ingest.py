"""``ingest``: any supported export -> the canonical HDF5 recording, streamed in bounded memory.

The source is described by its reader (:mod:`pipeline.io`) as a Source, then
converted block by block (:func:`pipeline.io._common.process`: channel mapping,
units to Pa, rate cross-checks, time and gap checks) straight into chunked
HDF5 datasets, so a multi-GB export never sits in memory. The file is written
under a temporary name and renamed on success; the source is only read.
"""

from __future__ import annotations

import contextlib
import logging
import warnings
from pathlib import Path


from ._output import atomic_file, check_output
from ._words import count
from ._resources import validate
from .errors import ChannelError, DrillprocError, DrillprocWarning, FormatError, check_path, cli_text, reissue, worded
from .params import parse_assignment
from .io import READERS, _module, check_reader_options, detect_format, forced_format
from .io import _common
from .recording import CHUNK_SAMPLES, Recording, write_root_attributes

logger = logging.getLogger("drillproc")


class H5StreamWriter:
    """Append channel blocks to ``/channels/<name>`` of an open h5py file (canonical layout)."""

    def __init__(self, h5, compression: str | None = None):
        self.h5 = h5
        self.compression = compression
        self.n = 0
        self.datasets = {}

    def begin(self, plans) -> None:
        """Start the ``/channels`` group; the datasets are created with the first block (:meth:`append`).

        Parameters
        ----------
        plans : list of ChannelPlan
            The stored channels, in order (:func:`pipeline.io._common.plan_channels`).
        """
        self.plans = list(plans)
        self.group = self.h5.create_group("channels")

    def _create(self, first_rows: int) -> None:
        # chunk = min(CHUNK_SAMPLES, first block): a small file is not padded to a 64 k-sample chunk
        chunks = (max(1, min(CHUNK_SAMPLES, first_rows)),)
        for p in self.plans:
            ds = self.group.create_dataset(p.name, shape=(0,), maxshape=(None,), dtype="f8", chunks=chunks,
                                           compression=self.compression)
            ds.attrs["unit"] = p.unit
            ds.attrs["original_unit"] = p.original_unit or ""
            ds.attrs["source_name"] = p.source_label or ""
            self.datasets[p.name] = ds

    def append(self, block: dict) -> None:
        """Append one block of every channel to its dataset.

        Parameters
        ----------
        block : dict of str to ndarray, shape (n_rows,)
            Channel name -> values of this block, in the stored unit (pressures gauge Pa).
        """
        rows = len(next(iter(block.values())))
        if not self.datasets:
            self._create(rows)
        for name, arr in block.items():
            ds = self.datasets[name]
            ds.resize((self.n + rows,))
            ds[self.n:self.n + rows] = arr
        self.n += rows

    def finish(self, rec: Recording, path) -> None:
        """Validate the recording's metadata and store it, with the format attributes, on the file's root.

        Parameters
        ----------
        rec : Recording
            The recording over the written datasets (its metadata are stored).
        path : str or Path
            The final output file, named in a validation error.

        Raises
        ------
        FormatError
            The metadata do not match ``schemas/recording.schema.json``.
        """
        meta = rec.metadata()
        validate(meta, "recording", what=f"Recording metadata for '{path}'")
        write_root_attributes(self.h5, meta)


def parse_assignments(items, option: str) -> dict:
    """``["P1=p front", "P2=bar"]`` -> ``{"P1": "p front", ...}``; one-line error if malformed.

    A channel given twice (names compared without case, as channels are matched) is refused: the last
    one used to win without a word.

    Parameters
    ----------
    items : iterable of str or None
        ``CHANNEL=VALUE`` texts (repeated ``--channel`` or ``--unit``).
    option : str
        The option named in errors (``"--channel"`` or ``"--unit"``).

    Returns
    -------
    dict of str to str
        Channel -> source name or unit text.

    Raises
    ------
    ParameterError
        A malformed item (no ``=``, empty name or value).
    ChannelError
        A channel given twice.
    """
    example = "P2=bar" if option == "--unit" else "P2=p_rear"
    out, given = {}, {}
    for item in items or ():
        name, value = parse_assignment(item, option, example=example)
        if name.lower() in given:
            raise ChannelError(f"{option} {given[name.lower()]!r} and {option} {item!r} both name channel '{name}'; "
                               "give each channel once.")
        given[name.lower()] = item
        out[name] = value
    return out


def open_source(path, format: str | None = None, drop=None) -> _common.Source:
    """The Source of ``path`` from its reader (detected from the content unless ``format``).

    A canonical recording (no ``open_source`` in its reader) is read into memory and described
    by :func:`pipeline.io._common.source_from_recording`, its history kept in
    ``notes["history"]``.

    Parameters
    ----------
    path : str or Path
        The export or recording.
    format : str, optional
        Reader name (a key of :data:`pipeline.io.READERS`).
    drop : iterable of str, optional
        Columns to leave out: a text reader skips them as it parses, another's are read and not
        handed on (:func:`pipeline.io._common.apply_drop`).

    Returns
    -------
    Source

    Raises
    ------
    FormatError
        Missing file, unknown ``format``, or a file no reader takes (and the reader's own errors).
    ChannelError
        A ``drop`` that names no column, or several.
    """
    path = Path(path)
    if format is None:
        format = detect_format(path, drop=drop)
    elif format not in READERS:
        raise FormatError(f"Unknown format '{format}'. Supported formats: {', '.join(READERS)}.")
    elif not path.exists():
        raise FormatError(f"File '{path}' does not exist.")
    module = _module(format)
    if hasattr(module, "open_source"):
        return _common.apply_drop(module.open_source(path, drop=drop), drop)
    rec = module.read(path)
    try:
        src = _common.source_from_recording(rec.to_memory(), path, format)
        src.notes["history"] = list(rec.history)
        return _common.apply_drop(src, drop)
    finally:
        rec.close()


#: Suffixes of the canonical recording (HDF5), lower case.
OUTPUT_SUFFIXES = (".h5", ".hdf5", ".hdf", ".he5")


def ingest(source, out, *, format=None, channel_map=None, units=None, fs=None, allow_gaps=False, force=False,
           require=None, compression=None, ambient=None, drop=None) -> Recording:
    """Convert an export to a canonical drillproc recording at ``out``.

    Parameters
    ----------
    source : str or Path
        The export file (text, CSV, HDF5, UFF 58, Testlab .mat, optionally compressed text).
    out : str or Path
        Output ``.h5`` (or ``.hdf5``, ``.hdf``, ``.he5``: :data:`OUTPUT_SUFFIXES`; another suffix is
        refused); refused if it exists unless ``force``.
    format : str, optional
        Reader name (see :func:`pipeline.supported_formats`); detected from the content if omitted.
    channel_map : dict, optional
        ``{"P1": "source name", ...}``; wins over the automatic mapping by name.
    units : dict, optional
        ``{"P2": "bar", ...}``: unit overrides, keyed by stored or source channel name.
    fs : float, optional
        Sample rate in Hz; overrides the header, attributes and time column.
    allow_gaps : bool
        Keep NaN runs (recorded in the provenance) instead of refusing them.
    force : bool
        Replace an existing ``out``.
    require : iterable of str, optional
        Channels that must be present (e.g. ``("P1", "P2", "P3", "P4")``); default none.
    compression : str, optional
        h5py compression of the channel datasets (e.g. ``"gzip"``); none by default (fastest).
    ambient : float, optional
        Barometric pressure at the test, Pa absolute: channels in an absolute unit (``bar(a)``,
        ``psia``) are stored as gauge, value − ``ambient`` (recorded in ``provenance.ambient_pa``).
        Without it P1-P4 in an absolute unit are refused.
    drop : iterable of str, optional
        Source columns to leave out entirely, by name as in the file (``("Marker",)``; case ignored
        where that names one column) or by number among the data columns (``"#5"``). A text export's
        are skipped as it is parsed, so that words, empty cells or clock times there refuse nothing;
        its time column may be dropped (the rate then comes from the header or ``fs``). P1-P4 found
        by name, a channel ``require`` names and a column ``channel_map`` or ``units`` names cannot
        be dropped. Recorded in ``provenance.dropped_columns`` and the history's options.

    Returns
    -------
    Recording
        The written recording, opened lazily from ``out`` (close it when done).

    Raises
    ------
    ArgumentError
        An option of the wrong type.
    OutputExistsError, UnsafeOutputError, DrillprocError
        ``out`` exists without ``force``, may not be replaced, is the source itself or is not named
        as an HDF5 file.
    FormatError, DataError, ChannelError, UnitError
        The source cannot be read, a ``require`` d channel is missing, a ``drop`` names no column or
        one that cannot be dropped, or its values, rate or units are refused (see
        :func:`pipeline.io._common.process`); nothing is left at ``out``.
    """
    if require is not None and not isinstance(require, (str, bytes)) and hasattr(require, "__iter__"):
        require = list(require)             # a generator is checked and then used
    if drop is not None and not isinstance(drop, (str, bytes)) and hasattr(drop, "__iter__"):
        drop = list(drop)
    check_reader_options("ingest", channel_map=channel_map, units=units, fs=fs, ambient=ambient, require=require,
                         drop=drop)
    check_path(source, "ingest", "source")
    check_path(out, "ingest", "out")
    src_path = Path(source)
    if str(out).strip() == "":
        # refused as every command refuses it: the suffix test below met Path('.') and raised ValueError
        check_output(out, force, inputs=(source,))
    out = Path(out)
    if out.exists() and src_path.exists() and out.resolve() == src_path.resolve():
        raise DrillprocError(f"Output '{out}' is the source file; drillproc never modifies the source. "
                             "Choose another output path.")
    if out.suffix.lower() not in OUTPUT_SUFFIXES:
        # '-o run7.csv' wrote HDF5 under that name without a word (session 19's ingest review)
        named = f"'{out.suffix}'" if out.suffix else "no suffix"
        stem = Path(out.stem)              # 'out.h5.tmp' -> out.h5 (with_suffix gave 'out.h5.h5')
        better = stem.name if stem.suffix.lower() in OUTPUT_SUFFIXES else out.with_suffix(".h5").name
        if better in ("", ".h5") or better.startswith("."):
            better = "recording.h5"
        raise DrillprocError(f"Output '{out}' has {named}; ingest writes drillproc's canonical HDF5 recording. "
                             f"Name it {better} (or .hdf5).")
    check_output(out, force, inputs=(source,))
    # a reader forced with --format may refuse the file only once it reads the values (a UFF file
    # read as text): the whole read names the format the file looks like
    with forced_format(src_path, format) if format is not None else contextlib.nullcontext():
        return _ingest(src_path, out, format=format, channel_map=channel_map, units=units, fs=fs,
                       allow_gaps=allow_gaps, force=force, require=require, compression=compression,
                       ambient=ambient, drop=drop or None)


def _ingest(src_path, out, **kw):
    """:func:`ingest`'s work, keeping the readers' :class:`DrillprocWarning` s in ``provenance.warnings``.

    A truncated last row, fewer rows than the header says, an ignored invalid rate or a time
    column read as seconds was printed at ingest and then lost: neither the analysis's summary
    nor the report could say that the export was cut. Every warning is still issued, in order,
    once the ingest is over (a failed one's too).
    """
    issued = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                return _ingest_recorded(src_path, out, caught=caught, **kw)
            finally:
                issued = list(caught)
    finally:
        reissue(issued)      # at the caller's line, not inside the reader


def _ingest_recorded(src_path, out, *, caught, format, channel_map, units, fs, allow_gaps, force, require,
                     compression, ambient, drop):
    src = open_source(src_path, format, drop=drop)
    options = {"format": format, "channel_map": channel_map, "units": units, "fs": fs, "allow_gaps": allow_gaps,
               "require": list(require) if require else None, "ambient_pa": ambient,
               "drop": list(drop) if drop else None}
    _common.check_drop(src, channel_map, units, require)
    plans = _common.plan_channels(src, channel_map, units, ambient=ambient)
    if require:
        names = [p.name for p in plans]
        found = {n.lower() for n in names}              # as channel names match: case-insensitively
        missing = [r for r in require if r.lower() not in found]
        if missing:
            raise worded(ChannelError, lambda w: (
                f"{src_path}: required channel{'s' if len(missing) > 1 else ''} {', '.join(missing)} not found; "
                f"channels there: {', '.join(repr(p.source_label) for p in plans)}. Map them with "
                f"{w['given']('channel_map', missing[0], '<source name>')}."))
    with atomic_file(out, force=force, suffix=".h5.tmp") as tmp:
        import h5py

        with h5py.File(tmp, "w") as h5:
            writer = H5StreamWriter(h5, compression)
            result = _common.process(src, writer, channel_map=channel_map, units=units, fs=fs,
                                     allow_gaps=allow_gaps, ambient=ambient)
            prov = _common.provenance(src, result, options)
            # (in the command line's words, as before: the file reads the same whichever interface wrote it)
            kept = [cli_text(w.message) for w in caught if issubclass(w.category, DrillprocWarning)]
            if kept:
                prov["warnings"] = kept
            history = list(src.notes.pop("history", []) if isinstance(src.notes, dict) else [])
            prov["reader"] = dict(src.notes)
            rec = Recording(dict(writer.datasets), result.fs, _common.channel_infos(result.plans),
                            start_time=src.start_time, header=src.header, provenance=prov, history=history,
                            synthetic=src.synthetic)
            rec.add_history("ingest", options, input_sha256=prov["source_sha256"], source=prov["source_file"],
                            format=src.format)
            writer.finish(rec, out)
    from .io import canonical

    return canonical.read(out)


def describe(rec: Recording) -> str:
    """Human-readable summary of an ingest: mapping, units, rate, which of P1-P4 were found.

    Parameters
    ----------
    rec : Recording
        A recording written by :func:`ingest` (its provenance is read).

    Returns
    -------
    str
        Several lines, without a final newline.
    """
    prov = rec.provenance
    lines = [f"{prov.get('source_file')} ({prov.get('format')}): {rec.n_samples} samples at {rec.fs:g} Hz "
             f"({rec.duration:.6g} s){', SYNTHETIC' if rec.synthetic else ''}"]
    rate = prov.get("sample_rate", {})
    note = f"sample rate from {rate.get('from')}"
    if rate.get("snapped_from_hz") is not None:
        note += f" (snapped from {rate['snapped_from_hz']:.9g} Hz to the nominal rate)"
    lines.append(note)
    lines.append("channel mapping:")
    by = prov.get("mapped_by", {})
    absolute = prov.get("absolute_channels") or {}
    for name, ch in rec.info.items():
        conv = f"{ch.original_unit} -> {ch.unit}" if ch.original_unit and ch.original_unit != ch.unit \
            else (ch.unit or "no unit")
        if name in absolute:
            conv += f" gauge, less the ambient {prov['ambient_pa']:g} Pa"
        how = {"--channel": "by --channel", "name": "by name", "kept": "kept under its own name"}.get(
            by.get(name, ""), "")
        lines.append(f"  {name:<8} <- '{ch.source_name}' [{conv}] {how}".rstrip())
    found = [n for n in _common.CANONICAL if n in rec]
    missing = [n for n in _common.CANONICAL if n not in rec]
    lines.append(f"pressure channels found: {', '.join(found) or 'none'}"
                 + (f"; not found: {', '.join(missing)} (drillproc analyse needs P1 and P2, P3 and P4 "
                    f"only feed its cavitation summary; map {'it' if len(missing) == 1 else 'them'} with "
                    f"--channel {missing[0]}=<source name>)" if missing else ""))
    dropped = prov.get("dropped_columns")
    if dropped:
        lines.append(f"left out (--drop): {', '.join(repr(d['source_name']) for d in dropped)}"
                     + ("; without the time column the samples are timed at the rate alone, and samples missing "
                        "from the export cannot be found" if any(d.get("time_column") for d in dropped) else ""))
    gaps = prov.get("gaps")
    if gaps:
        total = sum(stop - start for runs in gaps.values() for start, stop in runs)
        lines.append(f"gaps kept as NaN (--allow-gaps): {count(total, 'sample')} in {', '.join(gaps)}")
    return "\n".join(lines)


__all__ = ["ingest", "describe", "open_source", "parse_assignments", "H5StreamWriter"]
