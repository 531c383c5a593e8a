"""Reader for Testlab MATLAB exports (``.mat``, v4-v7; read with ``scipy.io.loadmat``).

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
header fields. MATLAB v7.3 files are HDF5-based and not readable by scipy:
they are refused with a message saying how to re-export.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import FormatError
from ..units import OTHER_UNITS, is_pressure_unit
from . import _common
from ._common import Block, Column, Source

NAME = "mat"
DESCRIPTION = "Testlab MATLAB export (.mat v5/v7 with Signal structs: x_values, y_values, function_record)"

BLOCK = 1 << 18


def sniff(path) -> bool:
    try:
        with open(path, "rb") as fh:
            return fh.read(10).startswith(b"MATLAB")
    except OSError:
        return False


def _get(obj, *names):
    """Nested attribute/field access on loadmat structs (mat_struct or dict); None if missing."""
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
    return obj


def _text(value) -> str | None:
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
    if value is None:
        return []
    if isinstance(value, str):
        return [value.strip()]
    arr = np.asarray(value, dtype=object).reshape(-1)
    return [_text(v) or "" for v in arr]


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

    with open(path, "rb") as fh:
        head = fh.read(128)
    if b"MATLAB 7.3" in head[:20]:
        raise FormatError(f"{path}: MATLAB v7.3 file (HDF5-based), which scipy.io.loadmat cannot read. "
                          "Re-export from Testlab as MATLAB v7 (or v6), or as UFF 58.")
    try:
        return loadmat(str(path), squeeze_me=True, struct_as_record=False, chars_as_strings=True)
    except NotImplementedError as exc:
        raise FormatError(f"{path}: MATLAB v7.3 file (HDF5-based), which scipy.io.loadmat cannot read. "
                          "Re-export from Testlab as MATLAB v7 (or v6), or as UFF 58.") from exc
    except (MatReadError, ValueError, OSError, IndexError, TypeError, EOFError, KeyError) as exc:
        raise FormatError(f"{path}: not a readable MATLAB file ({exc}).") from exc


def open_source(path, **options) -> Source:
    """Describe a Testlab .mat export as a :class:`~pipeline.io._common.Source`."""
    path = Path(path)
    content = _load(path)
    try:
        return _describe(path, content)
    except (ValueError, TypeError, IndexError, AttributeError) as exc:
        raise FormatError(f"{path}: a Testlab signal struct has a malformed field ({type(exc).__name__}: {exc}). "
                          "Re-export the signals from Testlab.") from exc


def _describe(path: Path, content: dict) -> Source:
    signals = [(k, v) for k, v in content.items() if not k.startswith("__")
               and _get(v, "x_values") is not None and _get(v, "y_values") is not None]
    if not signals:
        present = ", ".join(k for k in content if not k.startswith("__")) or "nothing"
        raise FormatError(f"{path}: no Testlab signal struct (with x_values and y_values) found; the file holds "
                          f"{present}. Export a time signal from Testlab to MATLAB.")
    columns, arrays, rates, notes = [], [], [], {"structs": []}
    bad_rates = []
    starts = set()
    for var, sig in signals:
        xv, yv, fr = _get(sig, "x_values"), _get(sig, "y_values"), _get(sig, "function_record")
        values = _get(yv, "values")
        if values is None:
            raise FormatError(f"{path}: {var}.y_values has no 'values' field.")
        values = np.asarray(values)
        if np.iscomplexobj(values):
            raise FormatError(f"{path}: {var}.y_values.values is complex; a time history is real.")
        values = values.astype(np.float64).reshape(values.shape[0], -1) if values.ndim else values.reshape(1, 1)
        n_ch = values.shape[1]
        names = _names(_get(fr, "name"))
        if len(names) != n_ch:
            names = [var] if n_ch == 1 else [f"{var}_{j + 1}" for j in range(n_ch)]
        unit = _unit_of(_get(yv, "quantity"))
        units = [unit] * n_ch
        ftype = _text(_get(fr, "type"))
        if ftype and ftype.lower() not in ("time", "signal", "time signal", "time data", "throughput"):
            raise FormatError(f"{path}: {var} is a '{ftype}' function, not a time signal.")
        inc = _get(xv, "increment")
        nval = _get(xv, "number_of_values")
        if nval is not None and int(np.asarray(nval).reshape(-1)[0]) != values.shape[0]:
            raise FormatError(f"{path}: {var}.x_values.number_of_values is {int(nval)} but y_values has "
                              f"{values.shape[0]} samples.")
        x_unit = _unit_of(_get(xv, "quantity"))
        factor = _common.time_unit_factor(x_unit) or 1.0
        if inc is not None and float(np.asarray(inc).reshape(-1)[0]) > 0:
            inc = float(np.asarray(inc).reshape(-1)[0]) * factor
            if not any(abs(r["fs"] * inc - 1.0) < 1e-12 for r in rates):
                rates.append({"fs": 1.0 / inc, "where": f"{var}.x_values.increment ({inc:.6g} s)", "derived": True})
        elif inc is not None:
            bad_rates.append(f"{var}.x_values.increment ({float(np.asarray(inc).reshape(-1)[0]):g}) is not a "
                             "positive time increment (s)")
        start = _get(xv, "start_value")
        if start is not None:
            starts.add(float(np.asarray(start).reshape(-1)[0]) * factor)
        for j in range(n_ch):
            columns.append(Column.from_label(names[j], units[j]))
        arrays.append(values)
        notes["structs"].append(var)
    lengths = {a.shape[0] for a in arrays}
    if len(lengths) != 1:
        raise FormatError(f"{path}: the signals differ in length ({sorted(lengths)}); drillproc needs one rate "
                          "and length. Export them separately.")
    data = np.concatenate(arrays, axis=1) if len(arrays) > 1 else arrays[0]
    n = data.shape[0]
    header = {}
    fh_struct = content.get("File_Header")
    if fh_struct is not None:
        for field in getattr(fh_struct, "_fieldnames", []) or []:
            header[field] = _text(getattr(fh_struct, field))
    if starts:
        notes["x_start_value_s"] = min(starts)
    synthetic = any(_common.norm_key(k) == "synthetic" and _common.truthy(v) for k, v in header.items())
    start_time = _common.start_time_from_header(header)

    def blocks():
        for s in range(0, n, BLOCK):
            yield Block(data[s:s + BLOCK])

    return Source(path, NAME, columns, blocks, rates=rates, has_time=False, header=header, start_time=start_time,
                  synthetic=synthetic, notes=notes, bad_rates=bad_rates)


def read(path, **options):
    """Read a Testlab .mat export into a :class:`~pipeline.recording.Recording`."""
    return _common.read_source(open_source(path), **options)
