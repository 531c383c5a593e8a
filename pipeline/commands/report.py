"""``drillproc report --measured RESULTS_DIR --simulated SIM_DIR -o DIR``: Table 2 and the validation report."""

from __future__ import annotations

import click

from ..cli import common_options


@click.command("report")
@click.option("--measured", "measured_dir", required=True, type=click.Path(),
              help="Directory written by 'drillproc analyse' (summary.json, cycles.csv, analysis.h5).")
@click.option("--simulated", "simulated_dir", required=True, type=click.Path(),
              help="Directory written by 'drillproc simulate' (summary.json, simulation.h5).")
@click.option("-o", "--output", "out_dir", required=True, type=click.Path(),
              help="Report directory to create (table2.csv, table2.md, report.json, report.html, report.pdf).")
@click.option("--force", is_flag=True, help="Replace an existing output directory.")
@click.option("--no-pdf", is_flag=True, help="Do not write report.pdf.")
@common_options
def command(measured_dir, simulated_dir, out_dir, force, no_pdf):
    """Compare a measured analysis with a simulation: Table 2 (error rates), figures, provenance."""
    from ..report import build_report

    out = build_report(measured_dir, simulated_dir, out_dir, force=force, pdf=not no_pdf)
    click.echo(f"Table 2: {out / 'table2.csv'}")
    click.echo(f"report:  {out / 'report.html'}")
