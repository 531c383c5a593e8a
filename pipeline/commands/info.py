"""``drillproc info FILE``: summarise any readable file."""

from __future__ import annotations

import click
import numpy as np

from .._cli import common_options
from . import count, read_export


def summarise(rec, fmt: str) -> str:
    """Text summary of a recording: format, channels, units, rate, duration, min/max, unit conflicts, NaN runs,
    header, history."""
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
    for target, unit in (reader.get("absolute") or {}).items():
        lines.append(f"  {target:<8} is in {unit}, an absolute pressure (shown as read); drillproc stores gauge: "
                     f"give the barometric pressure with drillproc ingest --ambient (e.g. --ambient 101.3kPa)")
    ambiguous = reader.get("ambiguous") or {}
    for target, labels in ambiguous.items():
        lines.append(f"  {target:<8} not mapped: {' and '.join(repr(lab) for lab in labels)} both match; choose one "
                     f"with drillproc ingest --channel {target}=<source name>")
    for name, said in (reader.get("unit_conflicts") or {}).items():
        # the file was refused as a whole (session 21): info describes, ingest refuses
        unit = rec.info[name].original_unit or rec.info[name].unit
        lines.append(f"  {name:<8} read as {unit}, but its unit is given twice: {said.rstrip('.')}; drillproc "
                     f"ingest refuses the file until then, or until --unit {name}=<unit> settles it.")
    for d in (rec.provenance or {}).get("dropped_columns") or ():
        where = "the time column" if d.get("time_column") else f"#{d.get('column')}"
        lines.append(f"  left out: '{d['source_name']}' ({where}, --drop {d['given']!r})")
    gaps = (rec.provenance or {}).get("gaps") or {}
    if gaps:
        lines.append("gaps (NaN runs; drillproc ingest refuses them without --allow-gaps):")
        for name, runs in gaps.items():
            shown = (", ".join(f"{a}..{b - 1}" if b - a > 1 else f"{a}" for a, b in runs[:5])
                     + (", ..." if len(runs) > 5 else ""))
            missing = sum(b - a for a, b in runs)
            lines.append(f"  {name:<8} {count(len(runs), 'run')}, {count(missing, 'sample')} "
                         f"({'sample' if missing == 1 else 'samples'} {shown})")
    said = (rec.provenance or {}).get("warnings") or []
    if said:
        lines.append("warnings at ingest:")
        lines += [f"  {w}" for w in said]
    if rec.header:
        lines.append("header:")
        for k, v in rec.header.items():
            lines.append(f"  {k}: {v}")
    if rec.history:
        lines.append("history:")
        for h in rec.history:
            lines.append(f"  {h.get('time')} {h.get('function')} (drillproc {h.get('version')})")
    return "\n".join(lines)


@click.command("info")
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("--format", "fmt", default=None, help="Reader to use; detected from the content if omitted.")
@click.option("--drop", "drop", multiple=True, metavar="COLUMN",
              help="Leave a source column out, as drillproc ingest --drop does (by name, or '#N' among the data "
                   "columns; repeatable): preview the ingest of an export with a marker or comment column.")
@common_options
def command(file, fmt, drop):
    """Summarise FILE: format, channels, units, rate, duration, min/max, NaN runs, header, history."""
    from ..io import detect_format

    fmt = fmt or detect_format(file, drop=list(drop) or None)
    # describe a file with NaN runs, or with two channels that match one of P1-P4, not refuse it
    rec = read_export("info", file, format=fmt, allow_gaps=True, ambiguous="keep", ambient="keep",
                      unit_conflict="keep", **({"drop": list(drop)} if drop else {}))
    try:
        click.echo(summarise(rec, fmt))
    finally:
        rec.close()
