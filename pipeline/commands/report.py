"""``drillproc report --measured RESULTS_DIR [--simulated SIM_DIR] -o DIR``: Table 2, or a measurement report."""

from __future__ import annotations

import json

import click

from .._cli import common_options


@click.command("report")
@click.option("--measured", "measured_dir", required=True, type=click.Path(),
              help="Directory written by 'drillproc analyse' (summary.json, cycles.csv, analysis.h5).")
@click.option("--simulated", "simulated_dir", default=None, type=click.Path(),
              help="Directory written by 'drillproc simulate' (summary.json, simulation.h5). Leave it out "
                   "for a measurement report of the analysis alone.")
@click.option("-o", "--output", "out_dir", required=True, type=click.Path(),
              help="Report directory to create: table2.csv, table2.md with --simulated, else results.csv, "
                   "results.md; then report.json, report.html, report.pdf and figures/.")
@click.option("--force", is_flag=True, help="Replace an existing output directory.")
@click.option("--no-pdf", is_flag=True, help="Do not write report.pdf.")
@common_options
def command(measured_dir, simulated_dir, out_dir, force, no_pdf):
    """Compare a measured analysis with a simulation: Table 2 (error rates), figures, provenance.

    Without --simulated, a measurement report of the analysis alone (a test campaign with no
    simulation): each quantity's measured mean, 95 % CI of the mean, 95 % range of the cycles,
    cycles and effective cycles (results.csv, results.md), the measured figures, the warnings and
    the provenance, with no Table 2.
    """
    from ..report import build_report

    out = build_report(measured_dir, simulated_dir, out_dir, force=force, pdf=not no_pdf)
    if simulated_dir is not None:
        click.echo(f"Table 2: {out / 'table2.csv'}")
    else:
        click.echo(f"results: {out / 'results.csv'}")
    click.echo(f"report:  {out / 'report.html'}")
    # what the report's banner says, from the inputs' own flags (as analyse, simulate and collect say it)
    note = json.loads((out / "report.json").read_text(encoding="utf-8")).get("synthetic_note")
    if note:
        click.echo(f"SYNTHETIC DATA: {note}.")
