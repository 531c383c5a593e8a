"""Reader for Testlab MATLAB exports (``.mat`` v5/v7 with ``scipy.io.loadmat``, v7.3 with h5py).

Testlab writes one struct per exported signal (``Signal``, ``Signal_0``, ``C17_A01`` ...)::

    Signal.x_values.start_value        first abscissa value, s
    Signal.x_values.increment          sample interval, s
    Signal.x_values.number_of_values   samples
    Signal.x_values.quantity.label     abscissa quantity / unit (optional)
    Signal.y_values.values             (n_samples,) or (n_samples, n_channels)
    Signal.y_values.quantity.label     the ordinate quantity or unit
    Signal.y_values.quantity.quantity_terms.unit.label   unit, when present
    Signal.function_record.name        channel name, or a cell of names for grouped channels
    Signal.function_record.type        e.g. 'Time'

Several such structs in one file are channels of one recording (they must share
length and increment). A top-level ``File_Header`` struct, if present, gives
header fields.

v5/v7 files are loaded whole by scipy. MATLAB v7.3 files (HDF5 behind a 512-byte
``MATLAB 7.3 MAT-file`` userblock, needed for variables over 2 GB) are decoded by
:mod:`pipeline.io._mat73` into the same structures, and ``y_values.values`` is read
from its HDF5 dataset in blocks of :data:`BLOCK` samples, so memory stays bounded.
Both give the same channels, units, rate and header for the same signals. Struct
arrays (``Signal(1..N)``), MATLAB objects, sparse matrices and ``values`` arrays of more
than two dimensions (not counting those of length 1) are refused, in either version, with
a message naming the file and the field.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np

from ..errors import FormatError
from ..units import OTHER_UNITS, is_pressure_unit
from . import _common, _mat73
from ._common import Block, Column, Source
from ._mat73 import LazyArray, Refused

NAME = "mat"
DESCRIPTION = ("Testlab MATLAB export (.mat v5/v7 and v7.3 with Signal structs: x_values, y_values, "
               "function_record)")

BLOCK = 1 << 18


def sniff(path) -> bool:
    """True for a file starting with ``MATLAB`` (the header text of a v5, v7 or v7.3 MAT-file).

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
            return fh.read(10).startswith(b"MATLAB")
    except OSError:
        return False


def _check(obj):
    if isinstance(obj, Refused):
        raise obj.error()
    return obj


def _get(obj, *names):
    """Nested attribute/field access on loadmat structs (mat_struct or dict); None if missing."""
    _check(obj)
    for name in names:
        if obj is None:
            return None
        if isinstance(obj, dict):
            obj = obj.get(name)
        elif isinstance(obj, np.ndarray) and obj.dtype.names:
            obj = obj[name] if name in obj.dtype.names else None
            if isinstance(obj, np.ndarray) and obj.size == 1:
                obj = obj.reshape(-1)[0]
        else:
            obj = getattr(obj, name, None)
        if isinstance(obj, np.ndarray) and obj.dtype == object and obj.size == 1:
            obj = obj.reshape(-1)[0]
        _check(obj)
    return obj


def _text(value) -> str | None:
    _check(value)
    if value is None:
        return None
    if isinstance(value, str):
        return value.strip()
    if isinstance(value, np.ndarray):
        if value.size == 0:
            return None
        if value.dtype.kind in "US":
            return " ".join(str(v).strip() for v in value.reshape(-1))
        if value.size == 1:
            return _text(value.reshape(-1)[0])
    return str(value).strip()


def _names(value) -> list[str]:
    _check(value)
    if value is None:
        return []
    if isinstance(value, str):
        return [value.strip()]
    arr = np.asarray(value, dtype=object).reshape(-1)
    return [_text(v) or "" for v in arr]


def _number(path, where: str, value) -> float:
    """The first element of a numeric field as a float; a FormatError naming the field if it is none."""
    _check(value)
    try:
        arr = np.asarray(value)
        if arr.dtype.kind not in "fiubUS" or arr.size == 0:
            raise ValueError
        return float(arr.reshape(-1)[0])     # a numeric string ('1e-05') reads as before
    except (TypeError, ValueError):
        shown = repr(value) if isinstance(value, str) else f"of type {type(value).__name__}"
        raise FormatError(f"{path}: {where} is {shown}, not a number. Re-export the signals from Testlab.") from None


_TIME_TYPES = ("time", "signal", "time signal", "time data", "throughput")


def _check_function_type(path, var: str, value, names: list[str]):
    """Refuse a signal whose ``function_record.type`` is not a time history.

    The type is text (``'Time'``) or a UFF 58 function type code (1 = time response; one per
    channel in a grouped struct), named by number and name when it is another.
    """
    _check(value)
    if value is None:
        return
    arr = None if isinstance(value, str) else np.asarray(value)
    if arr is not None and arr.dtype == object:
        parts = [np.asarray(v).reshape(-1) for v in arr.reshape(-1)]
        arr = np.concatenate(parts) if parts and all(p.dtype.kind in "fiub" for p in parts) else None
    if arr is None or arr.dtype.kind not in "fiub":
        ftype = _text(value)
        if ftype and ftype.lower() not in _TIME_TYPES:
            raise FormatError(f"{path}: {var} is a '{ftype}' function, not a time signal. Export the time data "
                              "from Testlab.")
        return
    codes = arr.reshape(-1).astype(np.float64)
    if codes.size == 0 or (codes == 1).all():
        return
    from .uff import function_type

    kinds: dict[str, list[str]] = {}
    for j, code in enumerate(codes):
        if code != 1:
            kinds.setdefault(function_type(code), []).append(names[j] if len(names) == len(codes) else "")
    described = []
    for kind, which in kinds.items():
        named = [f"'{nm}'" for nm in which if nm]
        shown = named if len(named) <= 4 else named[:3] + [f"{len(named) - 3} more"]
        described.append(kind + (f" for channel{'s' if len(named) > 1 else ''} {', '.join(shown)}" if named else ""))
    raise FormatError(f"{path}: {var}.function_record.type is {'; '.join(described)}: not a time history. drillproc "
                      "reads time histories (function type 1, time response): export the time data from Testlab.")


def _unit_of(quantity) -> str | None:
    """The unit of a Testlab quantity struct."""
    for path in (("quantity_terms", "unit", "label"), ("unit", "label"), ("unit",), ("units",), ("unit_label",)):
        u = _text(_get(quantity, *path)) if quantity is not None else None
        if u:
            return u
    label = _text(_get(quantity, "label")) if quantity is not None else None
    if label and (is_pressure_unit(label) or label.lower() in OTHER_UNITS or _common.time_unit_factor(label)):
        return label
    return None


def _load(path):
    from scipy.io import loadmat
    from scipy.io.matlab import MatReadError

    if _mat73.is_v73(path):
        return _mat73.load(path)
    try:
        with warnings.catch_warnings():
            # SciPy 1.18 warns that sparse variables will load as sparse arrays from 1.20; drillproc
            # refuses sparse variables whichever type they come as (the warning would be an error
            # under the tests' filterwarnings, and is noise to a user)
            warnings.filterwarnings("ignore", message=r"The default value for `spmatrix`", category=DeprecationWarning)
            return loadmat(str(path), squeeze_me=True, struct_as_record=False, chars_as_strings=True)
    except NotImplementedError as exc:
        raise FormatError(f"{path}: scipy.io.loadmat cannot read this MATLAB file ({exc}). Re-export it from "
                          "Testlab as MATLAB v7 or v7.3, or as UFF 58.") from exc
    except (MatReadError, ValueError, OSError, IndexError, TypeError, EOFError, KeyError) as exc:
        raise FormatError(f"{path}: not a readable MATLAB file ({exc}): it is damaged or truncated, or not a "
                          "MAT-file. Copy or export it again.") from exc


def open_source(path, **options) -> Source:
    """Describe a Testlab .mat export as a :class:`~pipeline.io._common.Source`.

    Parameters
    ----------
    path : str or Path
        The ``.mat`` file (v5/v7, loaded whole by scipy; v7.3, values read by blocks).
    **options
        Accepted and ignored (applied by :func:`~pipeline.io._common.read_source`).

    Returns
    -------
    Source
        One column per signal (or per column of a grouped values matrix), rate evidence from
        ``x_values.increment``, header fields from ``File_Header``.

    Raises
    ------
    FormatError
        Not a readable MAT-file, no Testlab signal struct, a malformed or refused field (struct
        array, object, sparse matrix, values of more than two dimensions, channels in rows),
        signals of different lengths or start times.
    """
    path = Path(path)
    content = _load(path)
    try:
        return _describe(path, content)
    except (ValueError, TypeError, IndexError, AttributeError) as exc:
        raise FormatError(f"{path}: a Testlab signal struct has a malformed field ({type(exc).__name__}: {exc}). "
                          "Re-export the signals from Testlab.") from exc


def _check_orientation(path, var: str, shape, names, nval) -> None:
    """Refuse a values matrix that holds the channels in rows (channels x samples, not samples x channels).

    The evidence is the struct's own: the names cell counts the rows, not the columns, or
    ``x_values.number_of_values`` is the number of columns. Read as it stands, each sample would
    become a channel.
    """
    rows, cols = shape
    if rows == cols:
        return
    declared = None
    if nval is not None:
        try:
            declared = int(np.asarray(nval, dtype=float).reshape(-1)[0])
        except (TypeError, ValueError, OverflowError):
            declared = None
    if declared == cols and declared != rows:
        why = f"x_values.number_of_values ({declared}) counts its columns"
    elif len(names) > 1 and len(names) == rows and len(names) != cols:
        why = f"function_record.name names {len(names)} channels, as many as its rows"
    else:
        return
    raise FormatError(f"{path}: {var}.y_values.values is {rows}x{cols} (rows x columns) but {why}: it holds the "
                      f"channels in rows. Testlab writes samples x channels; transpose it in MATLAB ({var}.y_values."
                      f"values = {var}.y_values.values.') and save the file again, or re-export it from Testlab.")


def _too_many_dims(path, var: str, dims) -> FormatError:
    """The refusal of a values array with more than two dimensions longer than 1 (v5 and v7.3 alike).

    A Testlab time signal is samples x channels. A 3-D array (samples x channels x runs, or
    blocks of a throughput) has no channel order drillproc could know, and flattening it would
    invent channels silently, so it is not read; whoever knows what the third dimension is can
    reshape it in MATLAB. Dimensions of length 1 do not count (an n-by-1-by-k array is n-by-k),
    as in ``loadmat(squeeze_me=True)`` and MATLAB's ``squeeze``.
    """
    shown = "x".join(str(int(d)) for d in dims)
    return FormatError(f"{path}: {var}.y_values.values is a {shown} array ({len(dims)} dimensions longer than 1), "
                       "but a Testlab time signal is samples x channels. Export each run or block as its own signal, "
                       "or, if its trailing dimensions are channels, reshape it in MATLAB to samples x channels "
                       "(reshape(values, size(values, 1), [])) and save the file again.")


def _variable_name(key: str, value) -> str:
    """The MATLAB name of variable ``key`` of a loaded file, for messages.

    ``loadmat`` files a MATLAB object of a v5 file (a ``string``, a class instance: MCOS) under the
    key ``'None'``, its name being inside the object (field ``s0``); v7.3 keeps the name, so both
    versions of one workspace are described alike (tests/test_io_mat_matlab73_layout.py).
    """
    from scipy.io.matlab import MatlabOpaque

    if key == "None" and isinstance(value, MatlabOpaque) and value.dtype.names and "s0" in value.dtype.names:
        name = np.asarray(value["s0"]).reshape(-1)
        if name.size and isinstance(name[0], bytes):
            return name[0].decode("utf-8", errors="replace")
    return key


def _is_signal(value) -> bool:
    if isinstance(value, Refused):    # a struct array (or other unread part): refused if it is a signal
        return {"x_values", "y_values"} <= set(value.fields)
    return _get(value, "x_values") is not None and _get(value, "y_values") is not None


def _describe(path: Path, content: dict) -> Source:
    signals = [(k, v) for k, v in content.items() if not k.startswith("__") and _is_signal(v)]
    if not signals:
        present = ", ".join(_variable_name(k, v) for k, v in content.items() if not k.startswith("__")) or "nothing"
        raise FormatError(f"{path}: no Testlab signal struct (with x_values and y_values) found; the file holds "
                          f"{present}. Export a time signal from Testlab to MATLAB.")
    columns, parts, rates, notes = [], [], [], {"structs": [], "mat_version": "7.3" if _mat73.is_v73(path) else "5"}
    bad_rates = []
    starts = {}
    for var, sig in signals:
        xv, yv, fr = _get(sig, "x_values"), _get(sig, "y_values"), _get(sig, "function_record")
        _check_function_type(path, var, _get(fr, "type"), _names(_get(fr, "name")))
        values = _get(yv, "values")
        if values is None:
            raise FormatError(f"{path}: {var}.y_values has no 'values' field.")
        if isinstance(values, LazyArray):
            if values.is_complex:
                raise FormatError(f"{path}: {var}.y_values.values is complex; a time history is real.")
            if len(values.dims) > 2:
                raise _too_many_dims(path, var, values.dims)
        else:
            values = np.asarray(values)
            if np.iscomplexobj(values):
                raise FormatError(f"{path}: {var}.y_values.values is complex; a time history is real.")
            if values.dtype.kind not in "fiub":
                raise FormatError(f"{path}: {var}.y_values.values holds {values.dtype} data, not numbers. "
                                  "Re-export the signals from Testlab.")
            if values.size == 0:
                raise FormatError(f"{path}: {var}.y_values.values is empty (shape {values.shape}): the signal holds "
                                  "no samples. Re-export the signals from Testlab.")
            if values.ndim > 2:                      # loadmat(squeeze_me=True) has dropped the length-1 ones
                raise _too_many_dims(path, var, values.shape)
            values = values.astype(np.float64).reshape(values.shape[0], -1) if values.ndim else values.reshape(1, 1)
        n_ch = values.shape[1]
        names = _names(_get(fr, "name"))
        _check_orientation(path, var, values.shape, names, _get(xv, "number_of_values"))
        if len(names) != n_ch:
            names = [var] if n_ch == 1 else [f"{var}_{j + 1}" for j in range(n_ch)]
        unit = _unit_of(_get(yv, "quantity"))
        units = [unit] * n_ch
        inc = _get(xv, "increment")
        nval = _get(xv, "number_of_values")
        if nval is not None:
            declared = _number(path, f"{var}.x_values.number_of_values", nval)
            if not (np.isfinite(declared) and declared >= 0):
                raise FormatError(f"{path}: {var}.x_values.number_of_values is {declared:g}, not a number of "
                                  "samples. Re-export the signals from Testlab.")
            n_declared = int(declared)
            if n_declared != values.shape[0]:
                raise FormatError(f"{path}: {var}.x_values.number_of_values is {n_declared} but y_values has "
                                  f"{values.shape[0]} samples.")
        x_unit = _unit_of(_get(xv, "quantity"))
        factor = _common.time_unit_factor(x_unit) or 1.0
        if inc is not None:
            inc_value = _number(path, f"{var}.x_values.increment", inc)
            if math.isfinite(inc_value) and inc_value > 0:
                inc = inc_value * factor
                if not any(abs(r["fs"] * inc - 1.0) < 1e-12 for r in rates):
                    rates.append({"fs": 1.0 / inc, "where": f"{var}.x_values.increment ({inc:.6g} s)",
                                  "derived": True})
            else:
                bad_rates.append(f"{var}.x_values.increment ({inc_value:g}) is not a positive time increment (s)")
        else:
            bad_rates.append(f"{var}.x_values.increment, the sample interval, is missing")
        start = _get(xv, "start_value")
        if start is not None:
            start_value = _number(path, f"{var}.x_values.start_value", start)
            if not math.isfinite(start_value):
                which = f" (channel{'s' if len(names) > 1 else ''} {', '.join(repr(nm) for nm in names)})"
                raise FormatError(f"{path}: {var}.x_values.start_value{which}, the time of the first sample, is "
                                  f"{start_value}: the file is corrupted. Re-export the signals from Testlab.")
            starts[f"{var} ({', '.join(repr(nm) for nm in names)})"] = start_value * factor
        for j in range(n_ch):
            col = Column.from_label(names[j], units[j])
            col.where = f"{var}.y_values.quantity" + (f" of channel {j + 1} '{names[j]}'" if n_ch > 1 else
                                                      f" of '{names[j]}'")
            columns.append(col)
        parts.append(values)
        notes["structs"].append(var)
    lengths = {a.shape[0] for a in parts}
    if len(lengths) != 1:
        raise FormatError(f"{path}: the signals differ in length ({sorted(lengths)}); drillproc needs one rate "
                          "and length. Export them separately.")
    n = parts[0].shape[0]
    header = {}
    fh_struct = _check(content.get("File_Header"))
    if fh_struct is not None:
        for field in getattr(fh_struct, "_fieldnames", []) or []:
            header[field] = _text(getattr(fh_struct, field))
    start_s = _common.check_simultaneous(path, starts, min((1.0 / r["fs"] for r in rates), default=None))
    if start_s is not None:
        notes["x_start_value_s"] = start_s
    synthetic = any(_common.norm_key(k) == "synthetic" and _common.truthy(v) for k, v in header.items())
    start_time = _common.start_time_from_header(header)

    if any(isinstance(p, LazyArray) for p in parts):
        notes["data"] = "streamed"

        def blocks():
            with _mat73.open_file(path) as h5:
                for s in range(0, n, BLOCK):
                    e = min(s + BLOCK, n)
                    cols = [p.read(h5, s, e) if isinstance(p, LazyArray) else p[s:e] for p in parts]
                    yield Block(np.concatenate(cols, axis=1) if len(cols) > 1 else cols[0])
    else:
        notes["data"] = "whole"
        data = np.concatenate(parts, axis=1) if len(parts) > 1 else parts[0]

        def blocks():
            for s in range(0, n, BLOCK):
                yield Block(data[s:s + BLOCK])

    return Source(path, NAME, columns, blocks, rates=rates, has_time=False, header=header, start_time=start_time,
                  synthetic=synthetic, notes=notes, bad_rates=bad_rates)


def read(path, **options):
    """Read a Testlab .mat export into a :class:`~pipeline.recording.Recording`.

    Parameters
    ----------
    path : str or Path
        The ``.mat`` file.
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
