"""``drillproc sweep``: run the simulator over parameter values (Figures 10-11 of the paper)."""

from __future__ import annotations

import click

from .._cli import common_options


@click.command("sweep")
@click.option("--params", "params_file", type=click.Path(dir_okay=False), default=None,
              help="TOML parameter file used as the base of every run.")
@click.option("--set", "assignments", multiple=True, required=True, metavar="NAME=V1,V2,...",
              help="Values of one parameter (SI); join names with + to vary them together, "
                   "e.g. d_1+d_2=0.017,0.018,0.019. Several --set form their product.")
@click.option("--duration", type=float, default=None, help="Simulated time per run in s (default 1.0).")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Processes (default: 2, fewer on a one-core machine or for fewer runs).")
@click.option("-o", "--output", "out_dir", required=True, type=click.Path(file_okay=False),
              help="Output directory (must not exist unless --force).")
@click.option("--force", is_flag=True, help="Overwrite an existing output directory.")
@common_options
def command(params_file, assignments, duration, workers, out_dir, force):
    """Simulate each parameter combination; write DIR/sweep.csv, DIR/runs/run_NN/summary.json and overlay figures."""
    from .._output import check_output
    from ..sim.simulate import check_given_once
    from ..sim.sweep import parse_sweep_sets, sweep

    check_output(out_dir, force, inputs=(params_file,), directory=True)
    sets = parse_sweep_sets(assignments)
    check_given_once({"duration": duration}, sets, cli="sweep")
    res = sweep(sets, params_file, duration, workers=workers)
    res.write(out_dir, force=force)
    for i, (row, label, ok) in enumerate(zip(res.rows, res.labels(), res.success)):
        if ok:
            click.echo(f"{label}: v {row['impact_velocity_m_s']:.3f} m/s, f {row['impact_frequency_hz']:.2f} Hz, "
                       f"valve {row['valve_impact_velocity_m_s']:.3f} m/s, reversal {row['valve_reversal_time_ms']:.2f} ms")
            for note in res.warnings(i):
                click.echo(f"drillproc: warning: {label}: {note}", err=True)
        else:
            click.echo(f"{label}: FAILED: {res.cli_message(i)}")
    click.echo(f"wrote {out_dir}/sweep.csv (synthetic, simulated)")
    n_failed = res.success.count(False)
    if n_failed:          # the results are written, but a script must not take them as complete
        click.echo(f"drillproc: error: {n_failed} of {len(res.success)} sweep runs failed; their rows in "
                   f"{out_dir}/sweep.csv have empty metrics and the reason in run_status.", err=True)
        raise SystemExit(1)
