"""``drillproc demo``: the bundled synthetic sample through ingest, analyse, simulate and report."""

from __future__ import annotations

import time

import click

from ..cli import common_options


@click.command("demo")
@click.option("-o", "--output", "out_dir", default="reports/demo", show_default=True, type=click.Path(),
              help="Output directory (relative to the current directory).")
@click.option("--force", is_flag=True,
              help="Replace the output directory even if it was not written by drillproc demo. "
                   "(The demo's own previous output, marked by .drillproc-demo, is always replaced.)")
@click.option("--sample", type=click.Path(dir_okay=False), default=None,
              help="Use this recording instead of sample_data/field_test_synthetic.txt.gz.")
@click.option("--no-pdf", is_flag=True, help="Do not write report.pdf.")
@common_options
def command(out_dir, force, sample, no_pdf):
    """Run the whole pipeline on the bundled SYNTHETIC sample and write a validation report.

    Ingests sample_data/field_test_synthetic.txt.gz, analyses it, simulates the drill with the
    default parameters and compares the two (Table 2, Figures 7-8) in reports/demo/report/.
    """
    from ..demo import run_demo

    t0 = time.perf_counter()
    html = run_demo(out_dir, force=force, sample=sample, pdf=not no_pdf, progress=click.echo)
    click.echo(f"done in {time.perf_counter() - t0:.0f} s. The sample is SYNTHETIC (simulated, not a field test).")
    click.echo(f"report: {html}")
    click.echo(f"Table 2: {html.parent / 'table2.md'}")
