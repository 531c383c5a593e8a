"""``drillproc collect``: one table of many analysed or simulated runs (a test campaign)."""

from __future__ import annotations

import click

from .._cli import common_options
from . import count


@click.command("collect")
@click.argument("directories", nargs=-1, required=True, type=click.Path())
@click.option("-o", "--output", "out_path", required=True, type=click.Path(dir_okay=False),
              help="CSV file to write (must not exist unless --force).")
@click.option("--force", is_flag=True, help="Overwrite an existing output file.")
@common_options
def command(directories, out_path, force):
    """Tabulate the summary.json of each DIRECTORY (written by analyse or simulate) into one CSV."""
    from pathlib import Path

    from .._output import check_output, input_dirs
    from ..campaign import collect, write_table
    from ..errors import DrillprocError

    check_output(out_path, force, inputs=input_dirs(*directories))
    if Path(out_path).suffix.lower() not in (".csv", ".txt"):
        # (a spreadsheet name for a CSV text: Excel then refuses 'runs.xlsx' as damaged)
        raise DrillprocError(f"-o {out_path}: collect writes a CSV table; give a .csv file name "
                             f"(e.g. -o {Path(out_path).with_suffix('.csv').name}), which Excel opens too.")
    frame = collect(directories)
    write_table(frame, out_path, force=force)
    for row in frame.itertuples():
        click.echo(f"{row.run}: {row.kind}{' (SYNTHETIC)' if row.synthetic else ''}, {count(row.n_cycles, 'cycle')}, "
                   f"v {row.impact_velocity_m_s:.3f} m/s ({_interval(row)}), E {row.impact_energy_j:.1f} J, "
                   f"f {row.impact_frequency_hz:.2f} Hz"
                   + (f", clipped: {row.clipped_channels}" if row.clipped_channels else "")
                   + (f", {count(int(row.n_warnings), 'warning')} in its summary.json"
                      if row.n_warnings == row.n_warnings and row.n_warnings else ""))
    click.echo(f"wrote {out_path} ({len(frame)} runs)")


def _interval(row) -> str:
    """The velocity's 95 % CI of the mean as printed, or why there is none (NaN in the table)."""
    lo, hi = row.impact_velocity_ci95_low_m_s, row.impact_velocity_ci95_high_m_s
    if lo == lo and hi == hi:
        return f"95 % CI of the mean {lo:.3f}-{hi:.3f}"
    return "no interval from one cycle" if row.n_cycles < 2 else "no 95 % interval in its summary.json"
