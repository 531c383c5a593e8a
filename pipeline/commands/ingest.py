"""``drillproc ingest SOURCE -o OUT.h5``: convert an export into a canonical recording."""

from __future__ import annotations

import click

from .._cli import common_options


@click.command("ingest")
@click.argument("source", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "output", required=True, type=click.Path(dir_okay=False),
              help="Canonical recording to write (.h5).")
@click.option("--format", "fmt", default=None,
              help="Reader to use (drillproc-h5, mat, hdf5-export, uff, testlab-text, csv); detected from the "
                   "content if omitted.")
@click.option("--channel", "channels", multiple=True, metavar="NAME=SOURCE",
              help="Map a source channel, e.g. --channel P2=p_rear (repeatable; wins over the automatic mapping).")
@click.option("--unit", "units", multiple=True, metavar="NAME=UNIT",
              help="Unit of a channel, e.g. --unit P2=bar (repeatable; wins over the source's units).")
@click.option("--fs", type=float, default=None, help="Sample rate in Hz (overrides header, attributes, time column).")
@click.option("--ambient", default=None, metavar="PRESSURE",
              help="Barometric pressure at the test, e.g. 101.3kPa or 1013mbar: channels in an absolute unit "
                   "(bar(a), psia) are stored as gauge, value minus PRESSURE.")
@click.option("--allow-gaps", is_flag=True, help="Keep NaN runs (recorded in the metadata) instead of refusing them.")
@click.option("--require", default=None, metavar="P1,P2,...",
              help="Channels that must be found, comma-separated (default: none; analyse needs P1 and P2).")
@click.option("--drop", "drop", multiple=True, metavar="COLUMN",
              help="Leave a source column out entirely, by its name as in the file (e.g. --drop Marker; case is "
                   "ignored where that names one column) or its number among the data columns (--drop '#5', the "
                   "time column not counted); repeatable. A text export's column is skipped as it is read, so "
                   "words, empty cells or clock times in it refuse nothing; the time column may be dropped (the "
                   "rate then comes from the header or --fs). P1-P4 found by name and the channels --require names "
                   "cannot be dropped. Recorded in the output's metadata.")
@click.option("--force", is_flag=True, help="Overwrite OUTPUT if it exists.")
@common_options
def command(source, output, fmt, channels, units, fs, ambient, allow_gaps, require, drop, force):
    """Convert SOURCE (text, CSV, HDF5, UFF 58, Testlab .mat; .gz/.bz2/.xz/.zip text) to OUTPUT."""
    from ..ingest import describe, ingest, parse_assignments
    from ..units import parse_ambient

    channel_map = parse_assignments(channels, "--channel")
    unit_map = parse_assignments(units, "--unit")
    required = [r.strip() for r in require.split(",") if r.strip()] if require else None
    ambient_pa = parse_ambient(ambient) if ambient is not None else None
    rec = ingest(source, output, format=fmt, channel_map=channel_map or None, units=unit_map or None, fs=fs,
                 allow_gaps=allow_gaps, force=force, require=required, ambient=ambient_pa, drop=list(drop) or None)
    try:
        click.echo(describe(rec))
        click.echo(f"wrote {output}")
    finally:
        rec.close()
