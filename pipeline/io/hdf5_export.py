"""Reader for HDF5 exports of other tools (not drillproc's own canonical file).

Two layouts are understood:

* one 1-D dataset per channel (any group depth), unit in a ``unit``/``units``
  attribute, the rate as an attribute of the dataset, its group or the root
  (``sample_rate``, ``sampling_frequency``, ``fs``, ``rate`` in Hz, or
  ``increment``/``dt``/``delta_t`` in s), or a time dataset (``time``, ``t``);
* one 2-D dataset (samples x channels, or channels x samples) with channel-name
  (``channel_names``/``names``/``channels``) and unit (``units``) attributes.

Channels are read by slices, so a file larger than memory streams.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..errors import FormatError, UnitError
from ..recording import FORMAT_NAME
from . import _common
from ._common import Block, Column, Source

NAME = "hdf5-export"
DESCRIPTION = "HDF5 export: one dataset per channel, or one 2-D dataset with channel-name attributes"

BLOCK = 1 << 18
_UNIT_ATTRS = ("unit", "units", "unit_string", "unitstring", "unit_name", "physical_unit", "eng_unit", "y_unit",
               "nidatatype_unit", "ni_unitdescription")
_NAME_ATTRS = ("channel_names", "channelnames", "names", "channels", "columns", "labels", "channel_labels")
_TIME_NAMES = {"time", "t", "times", "time_s", "timestamps", "x", "abscissa"}
#: units a rate attribute's companion ``<name>_unit`` may give, to Hz
_FREQUENCY_UNITS = {"hz": 1.0, "1/s": 1.0, "s^-1": 1.0, "sps": 1.0, "s/s": 1.0, "khz": 1e3, "ks/s": 1e3,
                    "ksps": 1e3, "mhz": 1e6, "ms/s": 1e6, "msps": 1e6}


def _s(value) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8", errors="replace")
    if isinstance(value, np.ndarray) and value.shape == ():
        return _s(value[()])
    if isinstance(value, np.ndarray) and value.size == 1:
        return _s(value.reshape(-1)[0])
    return str(value)


def _list(value) -> list[str]:
    if isinstance(value, (bytes, str)):
        s = _s(value)
        return [p.strip().strip("'\"") for p in re.split(r"[,;\t]", s.strip("[]"))] if re.search(r"[,;\t]", s) \
            else [s]
    return [_s(v) for v in np.asarray(value).reshape(-1)]


def _attr(obj, names):
    keys = {_common.norm_key(k): k for k in obj.attrs.keys()}
    for n in names:
        k = keys.get(_common.norm_key(n))
        if k is not None:
            return obj.attrs[k]
    return None


def sniff(path) -> bool:
    """True for an HDF5 file with numeric 1-D or 2-D datasets that is neither a drillproc recording nor a MATLAB v7.3 file.

    Parameters
    ----------
    path : str or Path
        The file to probe.

    Returns
    -------
    bool
        False also for a file that cannot be opened.
    """
    try:
        import h5py

        with open(path, "rb") as fh:
            if fh.read(10).startswith(b"MATLAB"):
                return False  # MATLAB v7.3 (HDF5-based): read by the mat reader
        if not h5py.is_hdf5(path):
            return False
        with h5py.File(path, "r") as h5:
            if h5.attrs.get("drillproc_format") == FORMAT_NAME:
                return False
            return bool(_numeric_datasets(h5))
    except (OSError, ValueError):
        return False


def _long_axis(ds) -> int | None:
    """The axis of a dataset that holds its samples when every other axis has length 1 (``(N,)``, ``(N, 1)``,
    ``(1, N)``: a channel, squeezed as the .mat reader squeezes ``values``), else None."""
    long = [a for a, n in enumerate(ds.shape) if n != 1]
    return long[0] if len(long) == 1 else None


def _length(ds) -> int:
    """The number of samples of a channel dataset (:func:`_long_axis`)."""
    return ds.shape[_long_axis(ds)]


def _samples(ds, start: int, stop: int):
    """Samples ``start:stop`` of a channel dataset, 1-D, whatever its length-1 axes."""
    axis = _long_axis(ds)
    return ds[tuple(slice(start, stop) if a == axis else 0 for a in range(ds.ndim))]


def _is_channel(ds) -> bool:
    """A numeric dataset of more than one sample along one axis (:func:`_long_axis`)."""
    return ds.dtype.kind in "fiu" and ds.size > 1 and _long_axis(ds) is not None


def _is_matrix(ds) -> bool:
    """A numeric 2-D dataset of samples x channels (or channels x samples), both axes longer than 1."""
    return ds.dtype.kind in "fiu" and ds.ndim == 2 and min(ds.shape) > 1


def _numeric_datasets(h5) -> list:
    import h5py

    found = []

    def visit(name, obj):
        """:meth:`h5py.Group.visititems` callback: keep a channel or a 2-D dataset (:func:`_is_channel`,
        :func:`_is_matrix`).

        Parameters
        ----------
        name : str
            The object's path in the file.
        obj : h5py.Group or h5py.Dataset
            The object.
        """
        if isinstance(obj, h5py.Dataset) and (_is_channel(obj) or _is_matrix(obj)):
            found.append(obj)

    h5.visititems(visit)
    return found


def _why_not_numbers(ds) -> str | None:
    """Why dataset ``ds`` of more than one element cannot be a channel, for its type or shape (``"holds complex
    numbers (complex128)"``), or None where it can (or is a scalar or a single value: no signal)."""
    if ds.shape == () or ds.size == 1:
        return None
    kind = ds.dtype.kind
    if kind == "c":
        return f"holds complex numbers ({ds.dtype})"
    if kind == "b":
        return "holds true/false values (bool)"
    if kind in "SUO":
        return f"holds text ({ds.dtype})"
    if kind == "V":
        return f"holds {'records of several fields' if ds.dtype.names else 'raw bytes'} ({ds.dtype})"
    if kind not in "fiu":
        return f"holds {ds.dtype} values, not numbers"
    if ds.size == 0:
        return f"is empty (shape {ds.shape})"
    if ds.ndim > 2 and _long_axis(ds) is None:
        return f"has {ds.ndim} dimensions {ds.shape}, more than one longer than 1"
    return None


#: what a channel dataset is, and what to do, for the messages about those that are not
CHANNEL_IS = "A channel is a dataset of two or more real numbers along one axis: export the signals so"


def unusable_datasets(h5) -> list:
    """``(name, reason)`` of each dataset of more than one element that cannot be a channel, for its type
    (complex, true/false, text, records) or shape (empty, or more than two axes longer than 1).

    Complex, boolean and string datasets were left out without a word: ``--channel P1=P1`` of a complex P1
    said "no column 'P1'", and a file of them "no channel datasets" with no reason (session 25's audit).

    Parameters
    ----------
    h5 : h5py.File
        The open file.

    Returns
    -------
    list of tuple of (str, str)
        Dataset path and the reason (``"holds complex numbers (complex128); ..."``), in file order.
    """
    import h5py

    found = []

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset):
            why = _why_not_numbers(obj)
            if why:
                found.append((obj.name, why))

    h5.visititems(visit)
    return found


def explain_unread(path) -> str | None:
    """What an HDF5 file without channel datasets holds instead (:func:`unusable_datasets`), for the refusal
    that it holds none; None where it holds nothing that looks like one."""
    import h5py

    try:
        with h5py.File(path, "r") as h5:
            found = unusable_datasets(h5)
    except (OSError, ValueError):
        return None
    if not found:
        return None
    return "; ".join(f"dataset {name} {why}" for name, why in found[:4]) + (
        f"; and {len(found) - 4} more" if len(found) > 4 else "")


def _rates_of(objs, scope_names) -> tuple[list, list]:
    """Rate evidence from the attributes of ``objs``, and the rate attributes that give no usable rate."""
    rates, bad = [], []
    for obj, where in zip(objs, scope_names):
        for key in obj.attrs.keys():
            value = obj.attrs[key]
            if isinstance(value, np.ndarray) and value.size == 1:
                value = value.reshape(-1)[0]
            if isinstance(value, bytes):
                value = value.decode("utf-8", errors="replace")
            if not isinstance(value, (str, int, float, np.integer, np.floating)):
                continue
            rate = _common.rate_from_header(key, value)
            if rate is not None:
                fs, shown = rate[0], f"{value}"
                unit = next((_s(obj.attrs[k]).strip() for k in (f"{key}_unit", f"{key}_units", f"{key}unit")
                             if k in obj.attrs), None)
                if unit:
                    # 'sample_rate' = 204.8 with 'sample_rate_unit' = 'kHz' was read as 204.8 Hz (session 19)
                    scale = (_FREQUENCY_UNITS.get(unit.lower().replace(" ", "")) if not rate[1]
                             else _common.time_unit_factor(unit))
                    if scale is None:
                        bad.append(f"attribute '{key}' = {value} on {where} has the unit '{unit}', which is no "
                                   f"{'time' if rate[1] else 'frequency'} unit")
                        continue
                    fs = fs * scale if not rate[1] else fs / scale
                    shown = f"{value} {unit}"
                rates.append({"fs": fs, "where": f"attribute '{key}' = {shown} on {where}", "derived": rate[1]})
            elif _common.bad_rate_field(key, value):
                shown = repr(value) if isinstance(value, str) else f"{float(value):g}"
                bad.append(f"attribute '{key}' = {shown} on {where} is {_common.bad_rate_field(key, value)}")
    return rates, bad


def open_source(path, **options) -> Source:
    """Describe an HDF5 export as a :class:`~pipeline.io._common.Source` (read by slices).

    Parameters
    ----------
    path : str or Path
        The HDF5 export.
    **options
        Accepted and ignored (applied by :func:`~pipeline.io._common.read_source`).

    Returns
    -------
    Source
        One column per channel dataset (or per channel of a 2-D dataset), units from their
        attributes, rate evidence from rate or increment attributes, a time dataset as time
        column; the blocks re-open the file and read it by slices of :data:`BLOCK` samples.

    Raises
    ------
    FormatError
        No numeric datasets, no channel datasets, datasets of different lengths, or channel
        names or units that do not match a 2-D dataset.
    UnitError
        A dataset named as the time axis with a unit that is no time unit.
    """
    import h5py

    path = Path(path)
    if not sniff(path):
        found = explain_unread(path) if h5py.is_hdf5(path) else None
        raise FormatError(f"'{path}' is not an HDF5 export with numeric datasets"
                          + (f": {found}. {CHANNEL_IS}." if found else "."))
    h5 = h5py.File(path, "r")
    try:
        datasets = _numeric_datasets(h5)
        unusable = unusable_datasets(h5)
        header = {}
        for k, v in h5.attrs.items():
            try:
                header[k] = _s(v) if not isinstance(v, (int, float, np.integer, np.floating)) else v.item() \
                    if hasattr(v, "item") else v
            except Exception:  # noqa: BLE001 - an odd attribute is not worth failing for
                continue
        two_d = [d for d in datasets if _is_matrix(d)]
        one_d = [d for d in datasets if _is_channel(d)]       # (N,), (N, 1), (1, N): squeezed
        time_ds = None
        for d in one_d:
            base = d.name.rsplit("/", 1)[-1]
            unit = _attr(d, _UNIT_ATTRS)
            if base.lower() in _TIME_NAMES and _common.time_unit_factor(_s(unit) if unit is not None else None):
                time_ds = d
                break
        for d in one_d if time_ds is None else []:
            base = d.name.rsplit("/", 1)[-1]
            unit = _attr(d, _UNIT_ATTRS)
            problem = _common.time_unit_problem(Column(base, base, _s(unit) if unit is not None else None))
            if problem:
                raise UnitError(f"{path}: dataset {d.name} is named as the time axis but {problem}. Fix its unit "
                                "attribute.")
        if two_d and (len(two_d) == 1 and (not one_d or all(d is time_ds for d in one_d)
                                           or _attr(two_d[0], _NAME_ATTRS) is not None)):
            layout = "matrix"
            mat = two_d[0]
            names = _attr(mat, _NAME_ATTRS)
            names = _list(names) if names is not None else None
            units = _attr(mat, _UNIT_ATTRS)
            units = _list(units) if units is not None else None
            rows, cols = mat.shape
            n_ch = len(names) if names else None
            if n_ch is not None and n_ch == rows and n_ch != cols:
                by_row = True
            elif n_ch is not None and n_ch == cols:
                by_row = False
            elif n_ch is None:
                by_row = rows < cols
                n_ch = rows if by_row else cols
                names = [f"{mat.name.rsplit('/', 1)[-1]}_{j + 1}" for j in range(n_ch)]
            else:
                raise FormatError(f"{path}: dataset {mat.name} has shape {mat.shape} but {n_ch} channel names.")
            if units is not None and len(units) == 1 and n_ch > 1:
                units = units * n_ch
            if units is not None and len(units) != n_ch:
                raise FormatError(f"{path}: dataset {mat.name} has {n_ch} channels but {len(units)} units.")
            columns = [Column.from_label(nm, units[j] if units else None) for j, nm in enumerate(names)]
            for j, col in enumerate(columns):
                col.where = f"channel {j + 1} '{col.label}' of dataset {mat.name}, its units attribute"
            n_samples = cols if by_row else rows
            time_index = None
            for j, c in enumerate(columns):
                if _common.is_time_column(c, j):
                    time_index = j
                    break
            problem = _common.time_unit_problem(columns[0]) if time_index is None and columns else None
            if problem:
                raise UnitError(f"{path}: channel '{columns[0].label}' of dataset {mat.name} is named as the time "
                                f"axis but {problem}. Fix the units attribute.")
            data_idx = [j for j in range(n_ch) if j != time_index]
            scopes = [mat, mat.parent, h5]
            unusable += [(d.name, f"is 1-D beside the 2-D dataset {mat.name}, whose channels are read")
                         for d in one_d if d is not time_ds]

            mat_name = mat.name

            def blocks():
                with h5py.File(path, "r") as f:
                    m = f[mat_name]
                    for start in range(0, n_samples, BLOCK):
                        stop = min(start + BLOCK, n_samples)
                        raw = m[:, start:stop].T if by_row else m[start:stop, :]
                        yield _matrix_block(np.asarray(raw, dtype=np.float64))

            def _matrix_block(raw):
                if time_index is None:
                    return Block(raw)
                t = raw[:, time_index] * (_common.time_unit_factor(columns[time_index].unit) or 1.0)
                return Block(raw[:, data_idx], t)

            data_cols = [columns[j] for j in data_idx]
            has_time = time_index is not None
            time_where = f"channel '{columns[time_index].label}' of {mat.name}" if has_time else ""
            notes = {"layout": layout, "dataset": mat.name, "orientation": "channels x samples" if by_row
                     else "samples x channels"}
        else:
            layout = "channels"
            chans = [d for d in one_d if d is not time_ds]
            # a 2-D dataset beside 1-D channels (or beside another 2-D one) is not read: say so
            unusable += [(d.name, f"is 2-D {d.shape}, read as channels only as the file's one 2-D dataset (with "
                                  "a channel_names attribute where 1-D datasets are beside it)") for d in two_d]
            if not chans:
                others = [f"dataset {d.name} is the time axis" for d in datasets if d is time_ds]
                others += [f"dataset {name} {why}" for name, why in unusable]
                raise FormatError(f"{path}: no channel datasets: {'; '.join(others)}. {CHANNEL_IS}.")
            lengths = {d.name: _length(d) for d in chans}
            if len(set(lengths.values())) != 1:
                raise FormatError(f"{path}: channel datasets differ in length ({lengths}); drillproc needs one "
                                  "sample rate and equal lengths.")
            n_samples = _length(chans[0])
            if time_ds is not None and _length(time_ds) != n_samples:
                raise FormatError(f"{path}: time dataset {time_ds.name} has {_length(time_ds)} samples, the "
                                  f"channels {n_samples}.")
            data_cols = []
            for d in chans:
                unit = _attr(d, _UNIT_ATTRS)
                label = _attr(d, ("name", "channel_name", "label"))
                label = _s(label) if label is not None else d.name.rsplit("/", 1)[-1]
                data_cols.append(Column.from_label(label, _s(unit) if unit is not None else None))
                data_cols[-1].where = f"dataset {d.name}, its unit attribute"
            scopes = []
            for d in chans[:1]:
                scopes += [d, d.parent]
            scopes.append(h5)
            # rates on any channel dataset or its group (checked for agreement)
            for d in chans[1:]:
                scopes += [d, d.parent]
            time_scale = 1.0
            if time_ds is not None:
                u = _attr(time_ds, _UNIT_ATTRS)
                time_scale = _common.time_unit_factor(_s(u) if u is not None else None) or 1.0

            chan_names = [d.name for d in chans]
            time_name = time_ds.name if time_ds is not None else None

            def blocks():
                with h5py.File(path, "r") as f:
                    ds = [f[nm] for nm in chan_names]
                    for start in range(0, n_samples, BLOCK):
                        stop = min(start + BLOCK, n_samples)
                        raw = np.column_stack([np.asarray(_samples(d, start, stop), dtype=np.float64) for d in ds])
                        t = np.asarray(_samples(f[time_name], start, stop), dtype=np.float64) * time_scale \
                            if time_name is not None else None
                        yield Block(raw, t)

            has_time = time_ds is not None
            time_where = f"time dataset {time_ds.name}" if has_time else ""
            notes = {"layout": layout, "datasets": [d.name for d in chans],
                     "time_dataset": time_ds.name if has_time else None}
        seen = set()
        uniq_scopes, uniq_names = [], []
        for obj in scopes:
            if obj.id in seen:
                continue
            seen.add(obj.id)
            uniq_scopes.append(obj)
            uniq_names.append("the root group" if obj.name == "/" else obj.name)
        rates, bad_rates = _rates_of(uniq_scopes, uniq_names)
        header = {k: v for k, v in header.items() if _common.rate_from_header(k, v) is None}
        synthetic = _common.truthy(h5.attrs["synthetic"]) if "synthetic" in h5.attrs else False
        start_time = _common.start_time_from_header(header)
        # a dataset of the channels' length that cannot be one (a complex P1, a boolean trigger) was left out
        # without a word (session 25's audit): warned of when the file is read (Source.unread); shorter ones
        # (text notes, tables) are only recorded
        unread = [(name, f"dataset {name} {why}", n_samples in h5[name].shape) for name, why in unusable]
        if unusable:
            notes["not_read"] = {name: why for name, why in unusable}
    finally:
        h5.close()
    return Source(path, NAME, data_cols, blocks, rates=rates, has_time=has_time, header=header,
                  start_time=start_time, synthetic=synthetic, notes=notes, time_where=time_where,
                  bad_rates=bad_rates, unread=unread)


def read(path, **options):
    """Read an HDF5 export into an in-memory :class:`~pipeline.recording.Recording`.

    Parameters
    ----------
    path : str or Path
        The HDF5 export.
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
