"""``drillproc demo``: the bundled synthetic sample through ingest, analyse, simulate and report."""

from __future__ import annotations

import json
import time

import click

from .._cli import common_options


@click.command("demo")
@click.option("-o", "--output", "out_dir", default="reports/demo", show_default=True, type=click.Path(),
              help="Output directory (relative to the current directory).")
@click.option("--force", is_flag=True,
              help="Replace the output directory when another drillproc command wrote it. (The demo's own "
                   "previous output, marked by .drillproc-demo, is always replaced; a directory of other files "
                   "never.)")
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
    # the measured side's own flag: a --sample that is a field recording was called SYNTHETIC here while the
    # report said "a field measurement" (session 19's verification review)
    summary = json.loads((html.parent.parent / "analysis" / "summary.json").read_text(encoding="utf-8"))
    said = ("The sample is SYNTHETIC (simulated, not a field test)." if summary.get("synthetic")
            else "The sample is not marked synthetic (a measurement); the simulation is synthetic.")
    click.echo(f"done in {time.perf_counter() - t0:.0f} s. {said}")
    click.echo(f"report: {html}")
    click.echo(f"Table 2: {html.parent / 'table2.md'}")
