"""The central object: a multichannel recording with its metadata and provenance.

A :class:`Recording` is what every stage reads and returns, whether it came
from a field export (through :func:`pipeline.read`) or from the simulator.
Channel values are SI (pressures gauge, Pa). Channels may be in-memory arrays
or h5py datasets read lazily by slice.

The canonical on-disk form is HDF5 (see the README, "Recording file layout")::

    /                       attrs: drillproc_format = "drillproc-recording",
                                   format_version = 1,
                                   metadata = <JSON, schemas/recording.schema.json>,
                                   synthetic, sample_rate_hz (copies of the metadata's, for HDF viewers)
    /channels/<name>        float64, shape (n_samples,), chunked;
                            attrs: unit, original_unit, source_name
    /events/<name>          int64 sample indices (optional), e.g. /events/strikes;
                            attrs: unit = "sample", description
"""

from __future__ import annotations

import copy
import datetime as _dt
import hashlib
import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ._output import atomic_file
from ._resources import validate
from .errors import ArgumentError, ChannelError, ClosedRecordingError, DataError, check_path, worded

FORMAT_NAME = "drillproc-recording"
FORMAT_VERSION = 1
#: Channels of the percussion test, in order, with their meaning.
PRESSURE_CHANNELS = {
    "P1": "piston front chamber pressure",
    "P2": "piston rear chamber pressure",
    "P3": "valve left chamber pressure",
    "P4": "valve right chamber pressure",
}
CHUNK_SAMPLES = 1 << 16
#: A part of a recording that starts and stops within this many samples of its ends is the whole recording
#: (``analyse --start 0 --stop <the end>`` writes no window, and the report says none).
WHOLE_WINDOW_SAMPLES = 1


@dataclass
class ChannelInfo:
    """Description of one channel.

    Attributes
    ----------
    name : str
        Canonical name (``P1``..``P4``) or the source name for extra channels.
    unit : str
        Unit of the stored values (SI: ``Pa`` for pressures).
    original_unit : str or None
        Unit in the source file before conversion.
    source_name : str or None
        Column / channel name in the source file.
    description : str
        Free text.
    """

    name: str
    unit: str
    original_unit: str | None = None
    source_name: str | None = None
    description: str = ""


def now_iso() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def file_sha256(path, chunk: int = 1 << 22, cancel=None) -> str | None:
    """Hex sha256 of a file, read in chunks into one reused buffer.

    With ``cancel`` (a :class:`threading.Event`) the read stops once it is set and None is returned.

    Parameters
    ----------
    path : str or Path
        The file.
    chunk : int, default 4194304
        Bytes read at a time.
    cancel : threading.Event, optional
        Stops the read when set.

    Returns
    -------
    str or None
        64 hex digits; None when cancelled.

    Raises
    ------
    OSError
        The file cannot be read.
    """
    h = hashlib.sha256()
    buf = bytearray(chunk)
    view = memoryview(buf)
    with open(path, "rb", buffering=0) as fh:
        while True:
            if cancel is not None and cancel.is_set():
                return None
            n = fh.readinto(buf)
            if not n:
                break
            h.update(view[:n])
    return h.hexdigest()


def write_root_attributes(h5, meta: dict) -> None:
    """The root attributes of a canonical recording file: format, version, the metadata JSON, and copies of the
    metadata's ``synthetic`` and ``sample_rate_hz``, which a reader in an HDF viewer sees without parsing it (the
    metadata rules). :meth:`Recording.write` and ``drillproc ingest`` both write them (ingest did not: session 25).

    Parameters
    ----------
    h5 : h5py.File
        The file, open for writing.
    meta : dict
        :meth:`Recording.metadata`, already validated.
    """
    h5.attrs["drillproc_format"] = FORMAT_NAME
    h5.attrs["format_version"] = FORMAT_VERSION
    h5.attrs["metadata"] = json.dumps(meta)
    h5.attrs["synthetic"] = bool(meta["synthetic"])
    h5.attrs["sample_rate_hz"] = float(meta["sample_rate_hz"])


def history_entry(function: str, options: dict | None = None, **extra) -> dict:
    """A processing-history entry: tool version, function, options, time.

    Parameters
    ----------
    function : str
        What ran (``"pipeline.ingest.ingest"``).
    options : dict, optional
        Its options; converted to JSON-compatible values (arrays to lists, paths and other
        objects to text).
    **extra
        Further fields of the entry (e.g. ``input_sha256``), converted likewise.

    Returns
    -------
    dict
        ``{"tool", "version", "function", "options", "time"}`` plus ``extra``; ``time`` in ISO
        8601 UTC.
    """
    from . import __version__

    entry = {"tool": "drillproc", "version": __version__, "function": function,
             "options": _jsonable(options or {}), "time": now_iso()}
    entry.update(_jsonable(extra))
    return entry


def recording_start_s(header) -> float:
    """Time of a simulated recording's first sample from the start of its run, s (0 if none).

    simulation.h5 names it ``recording_start_s``; files written before that name (drillproc 0.x,
    up to session 20) called it ``transient_discarded_s``, a name the summary uses for where the
    steady cycles start. A measured recording has neither, and its clock starts at 0.
    """
    header = header or {}
    for key in ("recording_start_s", "transient_discarded_s"):
        try:
            return float(header[key])
        except (KeyError, TypeError, ValueError):
            continue
    return 0.0


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.bool_):              # before np.integer: was recorded as the text "True"
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating,)):
        return float(obj)
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    if obj is None or isinstance(obj, (str, int, float, bool)):
        return obj
    return str(obj)


def _sample_indices(name: str, values) -> np.ndarray:
    """``values`` as int64 sample indices; :class:`DataError` for fractional ones (they would be truncated)."""
    x = np.asarray(values)
    if x.dtype.kind == "f" and not np.all(np.isfinite(x) & (x == np.round(x))):
        raise DataError(f"events['{name}'] holds values that are not whole sample indices (e.g. "
                        f"{float(x[~(np.isfinite(x) & (x == np.round(x)))][0])!r}); give sample numbers, "
                        "e.g. np.round(t_s * fs).astype(int) for times t_s in s.")
    return np.asarray(x, dtype=np.int64)


class Recording:
    """Channels × samples at one sample rate, with metadata and provenance.

    Parameters
    ----------
    channels : dict of str -> array-like, shape (n_samples,)
        Channel values in the unit given by ``info``. h5py datasets are kept
        and read lazily.
    fs : float
        Sample rate, Hz.
    info : list of ChannelInfo, optional
        One per channel, in order; defaults to unit ``Pa`` for every channel.
    start_time : str, optional
        ISO 8601 time of the first sample, if known.
    header : dict, optional
        Key/value header fields of the source (project, run, oil temperature, ...).
    provenance : dict, optional
        Where the data came from (source file, size, sha256, format, options,
        drillproc version, ingest time).
    history : list of dict, optional
        Processing history; each stage appends with :meth:`add_history`.
    synthetic : bool
        True when the data are simulated or constructed, not measured.
    events : dict of str -> ndarray of int, optional
        Named sample indices, e.g. ``{"strikes": ...}`` (stored in /events/<name>).

    Attributes
    ----------
    channel_names : list of str
        The channels in order; read one with ``rec["P2"]`` or ``rec.get("P2", start, stop)``.
    info : dict of str -> ChannelInfo
        Each channel's unit (SI: ``Pa``, gauge, for pressures), original unit and source name.
    fs : float
        Sample rate, Hz.
    n_samples : int
        Samples per channel.
    duration : float
        ``n_samples / fs``, s; :meth:`times` gives the time axis.
    start_time, header, provenance, history, synthetic, events
        As given (see Parameters); ``provenance["first_sample_time_s"]`` is sample 0 on an export's
        own clock, where it has a time column.
    """

    def __init__(self, channels: dict, fs: float, info=None, *, start_time=None, header=None,
                 provenance=None, history=None, synthetic: bool = False, events=None, _h5file=None):
        from collections.abc import Mapping

        if not isinstance(channels, Mapping):
            raise ArgumentError(f"Recording: channels must be a dict of name -> 1-D array, e.g. "
                                f"{{'P1': p1, 'P2': p2}}, not {type(channels).__name__}.")
        if not channels:
            raise ChannelError("A recording needs at least one channel.")
        self._data = {name: (v if hasattr(v, "ndim") else np.asarray(v)) for name, v in channels.items()}
        for name, v in self._data.items():
            if v.ndim != 1:
                raise ChannelError(f"Channel '{name}' has shape {tuple(v.shape)}; a channel is one 1-D array of "
                                   "samples (give each column of a 2-D array as its own channel).")
        lengths = {name: len(v) for name, v in self._data.items()}
        if len(set(lengths.values())) != 1:
            raise ChannelError(f"Channels differ in length: {lengths}.")
        self.n_samples = next(iter(lengths.values()))
        try:
            self.fs = float(fs)
        except (TypeError, ValueError):
            raise ArgumentError(f"Recording: fs must be the sample rate in Hz (a number), not {fs!r}.") from None
        if not (np.isfinite(self.fs) and self.fs > 0):
            raise DataError(f"Recording: sample rate fs = {fs!r} Hz; it must be a positive, finite number of Hz.")
        if info is None:
            info = [ChannelInfo(name, "Pa") for name in self._data]
        info = list(info)
        if not all(isinstance(ch, ChannelInfo) for ch in info):
            raise ArgumentError("Recording: info must be a list of pipeline.ChannelInfo(name, unit, ...), one per "
                                "channel in order (or None: unit Pa for every channel).")
        self.info = {ch.name: ch for ch in info}
        if list(self.info) != list(self._data):
            raise ChannelError("Channel info does not match the channels: "
                               f"{list(self.info)} vs {list(self._data)}.")
        self.start_time = start_time
        self.header = dict(header or {})
        self.provenance = dict(provenance or {})
        self.history = list(history or [])
        self.synthetic = bool(synthetic)
        self.events = {k: _sample_indices(k, v) for k, v in (events or {}).items()}
        self._h5file = _h5file
        self._filename = getattr(_h5file, "filename", None)

    # --- access -------------------------------------------------------------------------
    @property
    def channel_names(self) -> list[str]:
        """The channels' names in order (``["P1", "P2", "P3", "P4"]``); their units are in :attr:`info`."""
        return list(self._data)

    @property
    def duration(self) -> float:
        """Duration in s (n_samples / fs)."""
        return self.n_samples / self.fs

    def __contains__(self, name) -> bool:
        return name in self._data

    def _ipython_key_completions_(self) -> list[str]:
        """The channel names, for IPython's completion of ``rec["<Tab>``."""
        return list(self._data)

    def __getitem__(self, name) -> np.ndarray:
        """The whole channel ``name`` as a float64 array (see :meth:`get`)."""
        return self.get(name)

    def get(self, name: str, start: int | None = None, stop: int | None = None) -> np.ndarray:
        """Samples ``start:stop`` of channel ``name`` as float64 (read lazily from disk).

        Parameters
        ----------
        name : str
            Channel name, e.g. ``"P2"`` (:attr:`channel_names`).
        start, stop : int, optional
            Sample indices, as in a Python slice (negative from the end, clipped to the
            recording). For times in s use ``int(round(t * rec.fs))``.

        Returns
        -------
        ndarray, shape (n,)
            Values in the channel's unit (``info[name].unit``; pressures gauge Pa). An
            in-memory float64 channel comes back as a view, not a copy.

        Raises
        ------
        ChannelError
            No channel ``name``.
        ArgumentError
            ``name`` not a string, or ``start`` / ``stop`` not integers.
        ClosedRecordingError
            The file of a lazily read recording was closed (:meth:`close`, or the end of
            a ``with`` block).
        """
        if not isinstance(name, str):
            raise ArgumentError(f"Channels are named by strings ({', '.join(map(repr, self._data))}), not "
                                f"{name!r}; for samples use rec.get('P2', start, stop).")
        if name not in self._data:
            raise ChannelError(f"No channel '{name}' in the recording; channels present: "
                               f"{', '.join(self._data)}.")
        self._check_indices("Recording.get", start, stop)
        data = self._data[name]
        if not getattr(getattr(data, "id", None), "valid", True):
            raise ClosedRecordingError(f"The recording's file{self._file_name()} was closed; channel '{name}' "
                                       "can no longer be read. Read it inside the 'with' block, or keep "
                                       "rec.to_memory() before closing.")
        return np.asarray(data[slice(start, stop)], dtype=np.float64)

    def _check_indices(self, where: str, start, stop) -> None:
        """:class:`ArgumentError` unless ``start`` and ``stop`` are None or sample indices (int)."""
        for what, value in (("start", start), ("stop", stop)):
            if value is not None and (isinstance(value, bool) or not isinstance(value, (int, np.integer))):
                raise ArgumentError(f"{where}: {what} = {value!r} is not a sample index (int); for a time "
                                    f"t in s give int(round(t * rec.fs)) (fs = {self.fs:g} Hz).")

    def _file_name(self) -> str:
        return f" '{self._filename}'" if getattr(self, "_filename", None) else ""

    def require(self, names=("P1", "P2", "P3", "P4"), where=None) -> None:
        """Raise :class:`ChannelError` listing the channels present if any of ``names`` is missing.

        Its advice names ``channel_map=`` of :func:`pipeline.ingest.ingest` (its ``cli_message`` the CLI's
        ``--channel``).

        Parameters
        ----------
        names : iterable of str
            Channels that must be present.
        where : str, optional
            The file, if known; it starts the message.
        """
        missing = [n for n in names if n not in self._data]
        if missing:
            from .io.own_results import derived_recording_refusal

            own = derived_recording_refusal(self, where)      # analysis.h5: no mapping would help
            if own is not None:
                raise ChannelError(own)
            # (channel_map= of pipeline.ingest.ingest, --channel of drillproc ingest: session 22)
            raise worded(ChannelError, lambda w: (
                (f"{where}: r" if where else "R")
                + f"equired channel{'s' if len(missing) > 1 else ''} {', '.join(missing)} missing; "
                f"channels present: {', '.join(self._data)}. Map them at ingest with "
                f"{w['given']('channel_map', missing[0], '<source name>')}."))

    def times(self, start: int | None = None, stop: int | None = None) -> np.ndarray:
        """Sample times from the first sample, the time axis of :meth:`get`'s samples ``start:stop``.

        Parameters
        ----------
        start, stop : int, optional
            Sample indices as in :meth:`get` (a Python slice: negative from the end, clipped to the
            recording), not times: ``rec.times(0.5, 1.0)`` gave one sample's time without a word. For
            times in s use ``int(round(t * rec.fs))``.

        Returns
        -------
        ndarray, shape (n,)
            Times, s, from sample 0 (``k / fs``; an export's own clock adds
            ``provenance["first_sample_time_s"]``).

        Raises
        ------
        ArgumentError
            ``start`` / ``stop`` not integers.
        """
        self._check_indices("Recording.times", start, stop)
        start, stop, _ = slice(start, stop).indices(self.n_samples)
        return np.arange(start, stop, dtype=np.float64) / self.fs

    def iter_chunks(self, names=None, chunk: int = CHUNK_SAMPLES * 8):
        """Read the recording block by block.

        Parameters
        ----------
        names : list of str or str, optional
            Channels (default: all); one name alone is that channel.
        chunk : int
            Largest block, samples.

        Yields
        ------
        start : int
            First sample of the block.
        block : dict of str -> ndarray, shape (n,)
            The channels' samples ``start:start + n``, in their units.
        """
        names = [names] if isinstance(names, str) else list(names or self._data)
        for start in range(0, self.n_samples, chunk):
            stop = min(start + chunk, self.n_samples)
            yield start, {n: self.get(n, start, stop) for n in names}

    def add_history(self, function: str, options: dict | None = None, **extra) -> dict:
        """Append a processing-history entry (tool version, ``function``, ``options``, time) and return it.

        Parameters
        ----------
        function : str
            What ran.
        options : dict, optional
            Its options (made JSON-compatible).
        **extra
            Further fields of the entry.

        Returns
        -------
        dict
            The entry appended to :attr:`history` (see :func:`history_entry`).
        """
        entry = history_entry(function, options, **extra)
        self.history.append(entry)
        return entry

    def __repr__(self):
        chans = ", ".join(f"{n} [{i.unit}]" for n, i in self.info.items())
        return (f"<Recording {self.n_samples} samples at {self.fs:g} Hz ({self.duration:.3f} s)"
                f"{' SYNTHETIC' if self.synthetic else ''}: {chans}>")

    # --- metadata --------------------------------------------------------------------------
    def metadata(self) -> dict:
        """The metadata document stored in the file (validated by recording.schema.json).

        Returns
        -------
        dict
            JSON-compatible: ``format``, ``sample_rate_hz``, ``n_samples``, ``start_time``, ``synthetic``,
            ``channels``, ``header``, ``provenance``, ``history`` (README, "Recording file layout").
        """
        return _jsonable({
            "format": FORMAT_NAME,
            "format_version": FORMAT_VERSION,
            "sample_rate_hz": self.fs,
            "n_samples": self.n_samples,
            "start_time": self.start_time,
            "synthetic": self.synthetic,
            "channels": [asdict(ch) for ch in self.info.values()],
            "header": self.header,
            "provenance": self.provenance,
            "history": self.history,
        })

    # --- file I/O ----------------------------------------------------------------------------
    def write(self, path, *, force: bool = False, compression: str | None = None) -> Path:
        """Write the canonical HDF5 file atomically.

        Parameters
        ----------
        path : str or Path
            Output ``.h5``; refused (:class:`~pipeline.errors.OutputExistsError`) if it exists,
            unless ``force``.
        force : bool
            Replace an existing ``path``.
        compression : str, optional
            h5py compression of the channels, e.g. ``"gzip"``.

        Returns
        -------
        Path
            ``path``.

        Raises
        ------
        OutputExistsError, UnsafeOutputError
            ``path`` exists and ``force`` is False, or is a path no output may replace.
        FormatError
            The metadata do not match ``schemas/recording.schema.json`` (e.g. no samples).
        """
        import h5py

        check_path(path, "Recording.write", "path")
        meta = self.metadata()
        validate(meta, "recording", what=f"Recording metadata for '{path}'")
        with atomic_file(path, force=force, suffix=".h5.tmp") as tmp:
            with h5py.File(tmp, "w") as h5:
                write_root_attributes(h5, meta)
                grp = h5.create_group("channels")
                chunks = (min(CHUNK_SAMPLES, self.n_samples),)
                for name, ch in self.info.items():
                    ds = grp.create_dataset(name, shape=(self.n_samples,), dtype="f8", chunks=chunks,
                                            compression=compression)
                    for start, block in self.iter_chunks([name]):
                        ds[start:start + len(block[name])] = block[name]
                    ds.attrs["unit"] = ch.unit
                    ds.attrs["original_unit"] = ch.original_unit or ""
                    ds.attrs["source_name"] = ch.source_name or ""
                for name, idx in self.events.items():
                    ds = h5.create_dataset(f"events/{name}", data=np.asarray(idx, dtype=np.int64))
                    ds.attrs["unit"] = "sample"
                    ds.attrs["description"] = (f"{name}: sample indices into /channels/*, sample k at k / "
                                               "sample_rate_hz s after the first sample")
        return Path(path)

    def describe(self, format: str | None = None) -> str:
        """A text summary, as ``drillproc info`` prints it: format, channels with units and min/max, rate,
        duration, what the reader could not settle (an absolute pressure, an ambiguous channel, a unit given
        twice), columns left out, NaN runs, header and history.

        Parameters
        ----------
        format : str, optional
            The reader's name shown on the ``format:`` line (default: ``drillproc-h5`` for an open canonical
            file, else the format it was read from).

        Returns
        -------
        str
            Its advice names :func:`pipeline.ingest.ingest`'s arguments (``channel_map=``, ``units=``,
            ``ambient=``, ``drop=``, ``allow_gaps=True``), where ``drillproc info`` names the options.
        """
        from ._describe import describe

        return describe(self, format)

    def close(self) -> None:
        """Close the file of a lazily read recording (nothing for one in memory).

        Reading a channel afterwards raises :class:`~pipeline.errors.ClosedRecordingError`;
        the metadata (``fs``, ``info``, ``events`` ...) stay available.
        """
        if self._h5file is not None:
            self._h5file.close()
            self._h5file = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def to_memory(self) -> "Recording":
        """A copy with every channel loaded into memory (the file can then be closed).

        The copy shares no array or metadata with this recording: changing one leaves the other.

        Returns
        -------
        Recording
            In memory, float64 channels.
        """
        channels = {}
        for n, src in self._data.items():
            x = self.get(n)
            channels[n] = x.copy() if isinstance(src, np.ndarray) and np.shares_memory(x, src) else x
        return Recording(channels, self.fs, copy.deepcopy(list(self.info.values())),
                         start_time=self.start_time, header=copy.deepcopy(self.header),
                         provenance=copy.deepcopy(self.provenance), history=copy.deepcopy(self.history),
                         synthetic=self.synthetic, events={k: np.array(v) for k, v in self.events.items()})
