"""Reader for Universal File Format (UFF/UNV) dataset 58 time histories, ASCII and binary (58b).

The universal export of Testlab. Parsed with pyuff (``pyuff.UFF(path).read_sets()``):
each dataset 58 with function type 1 (time response) or an abscissa in seconds is
one channel; its name is the response entity name (``rsp_ent_name``, else ID line 1),
its unit the ordinate units label, the rate ``1 / abscissa_inc`` snapped to the
nominal rate (an increment printed as 4.88281E-06 s is 204800 Hz). A file with no
time history (geometry, units, FRFs only) is refused.

pyuff reads the whole file into memory; UFF exports of percussion tests are
normally split per run, so this is not a limit in practice.
"""

from __future__ import annotations

import mmap
import warnings
from pathlib import Path

import numpy as np

from ..errors import DataError, DrillprocWarning, FormatError
from . import _common
from ._common import Block, Column, Source

NAME = "uff"
DESCRIPTION = "Universal File Format dataset 58/58b time histories (Testlab universal export)"

BLOCK = 1 << 18


def sniff(path) -> bool:
    """A '-1' delimiter line followed by a dataset number (e.g. '58', '58b', '151')."""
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


def _delimiters(data) -> list[int]:
    """Offsets of the dataset delimiter lines (``'    -1'``), found as pyuff finds them.

    A dataset starts and ends with one; pyuff pairs them and silently leaves out an
    unpaired last one, i.e. the dataset a truncated file ends inside.
    """
    found, ind, size = [], -1, len(data)
    while True:
        ind = data.find(_MARK, ind + 1)
        if ind == -1:
            return found
        end = ind + len(_MARK)
        if end == size or data[end] in (10, 13) or (ind + 80 < size and data[end:ind + 80] == b" " * (80 - len(_MARK))):
            found.append(ind)


def _check_complete(path) -> None:
    """Refuse a file that ends inside a time-history dataset (a truncated copy or export).

    pyuff reads such a file without complaint and returns the datasets before the cut,
    so the cut channel and every later one would be missing without notice. Raises
    :class:`DataError` naming the dataset, its function and the line it starts at; an
    incomplete last dataset of another type (no time data) is a :class:`DrillprocWarning`.
    """
    with open(path, "rb") as fh:
        try:
            data = mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ)
        except ValueError:      # an empty file
            return
        try:
            marks = _delimiters(data)
            if len(marks) % 2 == 0:
                return
            start = marks[-1]
            line = data[:start].count(b"\n") + 1
            head = data[start:start + 1200].split(b"\n")
        finally:
            data.close()
    number = len(marks) // 2 + 1
    records = [r.decode("latin-1", errors="replace").rstrip("\r") for r in head[1:]]
    kind = records[0].strip().split()[0] if records and records[0].strip() else ""
    if kind and kind.rstrip("bB").isdigit() and kind.rstrip("bB") != "58":
        warnings.warn(f"{path}: the file ends inside dataset {number} (type {kind}, from line {line}): it was cut "
                      "short; that dataset holds no time data and is ignored. Copy or export the file again.",
                      DrillprocWarning, stacklevel=3)
        return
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


def _load_sets(path):
    import pyuff

    _check_complete(path)
    try:
        uff = pyuff.UFF(str(path))
        types = [int(t) for t in np.atleast_1d(uff.get_set_types())]
    except Exception as exc:  # noqa: BLE001 - pyuff raises bare Exceptions
        raise FormatError(f"{path}: not a readable UFF file ({exc}).") from exc
    if 58 not in types:
        listed = ", ".join(str(t) for t in dict.fromkeys(types)) or "none"
        raise FormatError(f"{path}: this UFF file holds no time history (no dataset 58; it has dataset types "
                          f"{listed}). Export the time data from Testlab as UFF 58 (time histories).")
    try:
        sets = uff.read_sets([i for i, t in enumerate(types) if t == 58])
    except Exception as exc:  # noqa: BLE001
        raise FormatError(f"{path}: dataset 58 cannot be read ({exc}).") from exc
    return [sets] if isinstance(sets, dict) else list(sets)


def open_source(path, **options) -> Source:
    """Describe a UFF 58 file as a :class:`~pipeline.io._common.Source`."""
    path = Path(path)
    sets = _load_sets(path)
    time_sets = []
    for s in sets:
        abscissa_unit = _clean(s.get("abscissa_axis_units_lab")).lower()
        if s.get("func_type") == 1 or abscissa_unit in ("s", "sec", "seconds"):
            time_sets.append(s)
    if not time_sets:
        kinds = sorted({int(s.get("func_type", -1)) for s in sets})
        raise FormatError(f"{path}: no time history among the {len(sets)} dataset-58 functions (function types "
                          f"{kinds}; 1 is a time response). drillproc needs time data.")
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
    # names: response entity name, else ID line 1; duplicates get the ID line, then a number
    names = [_clean(s.get("rsp_ent_name")) or _clean(s.get("id1")) or f"channel {i + 1}"
             for i, s in enumerate(time_sets)]
    ids = [_clean(s.get("id1")) for s in time_sets]
    duplicated = [names.count(nm) > 1 for nm in names]
    for i, dup in enumerate(duplicated):
        if dup and ids[i] and ids.count(ids[i]) == 1:
            names[i] = ids[i]
    seen: dict[str, int] = {}
    for i, nm in enumerate(names):
        if nm in seen:
            seen[nm] += 1
            names[i] = f"{nm} #{seen[nm]}"
        else:
            seen[nm] = 1
    columns = [Column(nm, nm, _clean(s.get("ordinate_axis_units_lab")) or None) for nm, s in zip(names, time_sets)]

    rates = []
    even = [s for s in time_sets if int(s.get("abscissa_spacing", 1)) == 1]
    seen_inc = set()
    for s, nm in zip(time_sets, names):
        if s in even and s.get("abscissa_inc", 0) > 0 and float(s["abscissa_inc"]) not in seen_inc:
            seen_inc.add(float(s["abscissa_inc"]))
            factor = _common.time_unit_factor(_clean(s.get("abscissa_axis_units_lab")) or None) or 1.0
            inc = float(s["abscissa_inc"]) * factor
            rates.append({"fs": 1.0 / inc, "where": f"the abscissa increment {s['abscissa_inc']:.6g} s of '{nm}'",
                          "derived": True})
    uneven = len(even) < len(time_sets)
    if uneven and even:
        raise FormatError(f"{path}: some functions have even and some uneven abscissa spacing; "
                          "export them separately.")
    n = lengths.pop()
    data = np.column_stack([np.asarray(s["data"], dtype=np.float64) for s in time_sets])
    time = None
    if uneven:
        xs = [s for s in time_sets if s not in even][0]
        time = np.asarray(xs["x"], dtype=np.float64)

    def blocks():
        for start in range(0, n, BLOCK):
            stop = min(start + BLOCK, n)
            yield Block(data[start:stop], None if time is None else time[start:stop])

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
    notes = {"binary": bool(first.get("binary")), "functions": [_clean(s.get("id1")) for s in time_sets],
             "nodes": [f"{s.get('rsp_node')}:{s.get('rsp_dir')}" for s in time_sets]}
    return Source(path, NAME, columns, blocks, rates=rates, has_time=time is not None, header=header,
                  start_time=start_time, synthetic=synthetic, notes=notes,
                  time_where="the UFF abscissa values")


def read(path, **options):
    """Read a UFF 58 file into a :class:`~pipeline.recording.Recording`."""
    return _common.read_source(open_source(path), **options)
