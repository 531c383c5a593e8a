"""``drillproc info FILE``: summarise any readable file."""

from __future__ import annotations

import click

from .._cli import common_options
from . import read_export


def summarise(rec, fmt: str) -> str:
    """The summary :func:`pipeline._describe.describe` makes, its advice in the command line's words."""
    from .._describe import describe
    from ..errors import WORDS

    return describe(rec, fmt, WORDS["cli"])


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
