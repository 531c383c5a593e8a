"""A text summary of a recording: what ``drillproc info`` prints, and :meth:`pipeline.Recording.describe`.

The summary advises how to read the file otherwise (an absolute pressure, an ambiguous or twice-given unit, a
column left out, NaN runs). On the command line that advice names ``drillproc ingest``'s options; from Python,
:func:`pipeline.ingest.ingest`'s arguments (:data:`pipeline.errors.WORDS`).
"""

from __future__ import annotations

import numpy as np

from ._words import count
from .errors import WORDS


def describe(rec, fmt: str | None = None, words: dict | None = None) -> str:
    """Text summary of a recording: format, channels, units, rate, duration, min/max, unit conflicts, NaN runs,
    header, history.

    Parameters
    ----------
    rec : Recording
    fmt : str, optional
        The reader's name for the ``format:`` line (default: ``drillproc-h5`` for an open canonical file, else
        the format the recording was read from, ``provenance.format``).
    words : dict, optional
        :data:`pipeline.errors.WORDS` ``["api"]`` (default) or ``["cli"]``: the advice in the library's or the
        command line's words.

    Returns
    -------
    str
    """
    w = WORDS["api"] if words is None else words
    cli = w is WORDS["cli"]
    if fmt is None:
        fmt = ("drillproc-h5" if getattr(rec, "_h5file", None) is not None
               else (rec.provenance or {}).get("format") or "in memory")
    ingest = "drillproc ingest" if cli else "pipeline.ingest.ingest"
    lines = [f"format:      {fmt}",
             f"synthetic:   {'yes (simulated or constructed data, not a measurement)' if rec.synthetic else 'no'}",
             f"sample rate: {rec.fs:g} Hz",
             f"samples:     {rec.n_samples}",
             f"duration:    {rec.duration:.6g} s"]
    if rec.start_time:
        lines.append(f"start time:  {rec.start_time}")
    lines.append("channels:")
    for name, ch in rec.info.items():
        lo, hi = np.inf, -np.inf
        for _, block in rec.iter_chunks([name]):
            v = block[name]
            v = v[np.isfinite(v)]
            if v.size:
                lo = min(lo, float(v.min()))
                hi = max(hi, float(v.max()))
        if ch.source_name is None and ch.original_unit is None:
            # a channel drillproc computed (analysis.h5's v_p, x_p) has no source column: was shown as
            # "v_p [m/s] ... (source: v_p, no unit)"
            orig = f" ({ch.description})" if ch.description else ""
        else:
            orig = f" (source: {ch.source_name or name}, {ch.original_unit or 'no unit'})"
        span = f"min {lo:.6g}  max {hi:.6g}" if lo <= hi else "no finite sample (all NaN or infinite)"
        lines.append(f"  {name:<8} [{ch.unit}]  {span}{orig}")
    reader = (rec.provenance or {}).get("reader") or {}
    ambient = ("drillproc ingest --ambient (e.g. --ambient 101.3kPa)" if cli
               else "pipeline.ingest.ingest(..., ambient=101300.0) (Pa)")
    for target, unit in (reader.get("absolute") or {}).items():
        lines.append(f"  {target:<8} is in {unit}, an absolute pressure (shown as read); drillproc stores gauge: "
                     f"give the barometric pressure with {ambient}")
    ambiguous = reader.get("ambiguous") or {}
    for target, labels in ambiguous.items():
        lines.append(f"  {target:<8} not mapped: {' and '.join(repr(lab) for lab in labels)} both match; choose one "
                     f"with {ingest} {w['given']('channel_map', target, '<source name>')}")
    for name, said in (reader.get("unit_conflicts") or {}).items():
        # the file was refused as a whole (session 21): info describes, ingest refuses
        unit = rec.info[name].original_unit or rec.info[name].unit
        lines.append(f"  {name:<8} read as {unit}, but its unit is given twice: {said.rstrip('.')}; {ingest} "
                     f"refuses the file until then, or until {w['given']('units', name, '<unit>')} settles it.")
    for d in (rec.provenance or {}).get("dropped_columns") or ():
        where = "the time column" if d.get("time_column") else f"#{d.get('column')}"
        lines.append(f"  left out: '{d['source_name']}' ({where}, {_given_drop(d['given'], cli)})")
    gaps = (rec.provenance or {}).get("gaps") or {}
    if gaps:
        lines.append(f"gaps (NaN runs; {ingest} refuses them without {w['given']('allow_gaps')}):")
        for name, runs in gaps.items():
            shown = (", ".join(f"{a}..{b - 1}" if b - a > 1 else f"{a}" for a, b in runs[:5])
                     + (", ..." if len(runs) > 5 else ""))
            missing = sum(b - a for a, b in runs)
            lines.append(f"  {name:<8} {count(len(runs), 'run')}, {count(missing, 'sample')} "
                         f"({'sample' if missing == 1 else 'samples'} {shown})")
    said = (rec.provenance or {}).get("warnings") or []
    if said:
        lines.append("warnings at ingest:")
        lines += [f"  {x}" for x in said]
    if rec.header:
        lines.append("header:")
        for k, v in rec.header.items():
            lines.append(f"  {k}: {v}")
    if rec.history:
        lines.append("history:")
        for h in rec.history:
            lines.append(f"  {h.get('time')} {h.get('function')} (drillproc {h.get('version')})")
    return "\n".join(lines)


def _given_drop(given, cli: bool) -> str:
    """How the column was left out: ``--drop 'Marker'`` (as it was given, repr-quoted) or ``drop=['Marker']``."""
    return f"--drop {given!r}" if cli else f"drop=[{given!r}]"
