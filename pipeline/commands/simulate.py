"""``drillproc simulate``: run the reference simulator and write simulation.h5, summary.json and cycles.csv."""

from __future__ import annotations

import click

from .._cli import common_options


@click.command("simulate")
@click.option("--params", "params_file", type=click.Path(dir_okay=False), default=None,
              help="TOML parameter file (partial files allowed; defaults fill the rest).")
@click.option("--set", "assignments", multiple=True, metavar="NAME=VALUE",
              help="Override one parameter by its name in the parameter file, SI units (repeatable).")
@click.option("--duration", type=float, default=None, help="Simulated time in s, start-up included (default 1.0).")
@click.option("--method", default=None, help="Integrator: rodas4 (default), rodas3, LSODA, BDF, Radau.")
@click.option("--rtol", type=float, default=None, help="Relative tolerance (default: the parameter file's rtol, 1e-5).")
@click.option("--keep-transient", is_flag=True, help="Keep the start-up transient in simulation.h5.")
@click.option("-o", "--output", "out_dir", required=True, type=click.Path(file_okay=False),
              help="Output directory (must not exist unless --force).")
@click.option("--force", is_flag=True, help="Overwrite an existing output directory.")
@common_options
def command(params_file, assignments, duration, method, rtol, keep_transient, out_dir, force):
    """Simulate the percussion unit (synthetic data) and write DIR/simulation.h5, summary.json, cycles.csv."""
    from .._output import check_output
    from ..params import parse_overrides
    from ..sim.simulate import SimulationError, check_given_once, resolve_params, simulate

    check_output(out_dir, force, inputs=(params_file,), directory=True)
    overrides = parse_overrides(assignments)
    check_given_once({"duration": duration, "method": method, "rtol": rtol}, overrides, cli="simulate")
    params = resolve_params(params_file, overrides)
    res = simulate(params, duration, method=method, rtol=rtol, include_transient=keep_transient)
    if not res.success:
        raise SimulationError(f"Simulation failed: {res.message} Nothing was written.",
                              cli=f"Simulation failed: {res.cli_message} Nothing was written.")
    res.write(out_dir, force=force)
    s = res.summary
    click.echo(f"simulated (synthetic) {s['n_cycles']} steady cycles after {s['transient_discarded_s']:.3f} s "
               f"of start-up: impact velocity {s['impact_velocity_m_s']['mean']:.3f} m/s, "
               f"energy {s['impact_energy_j']['mean']:.1f} J, frequency {s['impact_frequency_hz']:.2f} Hz "
               f"({res.stats['wall_time_s']:.2f} s wall) -> {out_dir}")
