"""``drillproc analyse REC -o DIR``: strikes, piston velocity, impact energy, frequency and power."""

from __future__ import annotations

import contextlib
import math

import click

from .._cli import common_options
from . import count, read_export


@click.command("analyse")
@click.argument("recording", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "out_dir", required=True, type=click.Path(file_okay=False),
              help="Output directory (must not exist unless --force).")
@click.option("--force", is_flag=True, help="Overwrite an existing output directory.")
@click.option("--params", "params_file", type=click.Path(dir_okay=False), default=None,
              help="TOML drill-parameter file (schemas/drill.schema.json); defaults: Table 1.")
@click.option("--set", "assignments", multiple=True, metavar="NAME=VALUE",
              help="Override one drill parameter by name, SI units (repeatable).")
@click.option("--format", "fmt", default=None, help="Reader to use; detected from the content if omitted.")
@click.option("--no-figures", is_flag=True, help="Do not draw the PNG figures.")
@click.option("--no-sensitivity", is_flag=True, help="Skip the parameter-sensitivity runs.")
@click.option("--start", "start_s", type=float, default=None, metavar="S",
              help="Analyse from S seconds after the recording's first sample (e.g. past the start-up).")
@click.option("--stop", "stop_s", type=float, default=None, metavar="S",
              help="Analyse up to S seconds after the recording's first sample (default: the end).")
@common_options
def command(recording, out_dir, force, params_file, assignments, fmt, no_figures, no_sensitivity, start_s, stop_s):
    """Analyse RECORDING (P1, P2 needed) and write DIR/summary.json, cycles.csv, analysis.h5, figures."""
    from .._analysis_figures import FigureWorker
    from .._output import check_output

    check_output(out_dir, force, inputs=(recording, params_file), directory=True)
    with FigureWorker() if not no_figures else contextlib.nullcontext() as worker:
        _run(recording, out_dir, force, params_file, assignments, fmt, no_figures, no_sensitivity, start_s, stop_s,
             worker)


def _run(recording, out_dir, force, params_file, assignments, fmt, no_figures, no_sensitivity, start_s, stop_s,
         worker):
    """The command, with ``worker`` (a FigureWorker, or None) drawing the figures beside it."""
    from ..analysis import analyse
    from ..params import load_params, parse_overrides

    overrides = parse_overrides(assignments)
    params = load_params(params_file, overrides=overrides or None)
    options = {"recording": recording, "output": out_dir, "force": force, "params": params_file,
               "set": list(assignments), "format": fmt, "figures": not no_figures,
               "sensitivity": not no_sensitivity, "start_s": start_s, "stop_s": stop_s}
    window = None if start_s is None and stop_s is None else (start_s or 0.0, stop_s)
    rec = read_export("analyse", recording, format=fmt)
    if getattr(rec, "_h5file", None) is not None:       # a canonical recording (an export warns as it is read)
        # an ingested recording's own warnings (a cut export, an overriding --fs) were shown at ingest
        # only; the report repeats them, the terminal said nothing (session 18's verification review)
        for said in (rec.provenance or {}).get("warnings") or []:
            click.echo(f"drillproc: note: {recording} was ingested with a warning: {said}", err=True)
    try:
        result = analyse(rec, params, source_path=recording, sensitivity=not no_sensitivity, options=options,
                         window=window)
    finally:
        rec.close()
    result.write(out_dir, force=force, figures=not no_figures, _worker=worker)
    s = result.summary
    v, e = s["impact_velocity_m_s"], s["impact_energy_j"]
    ci = ("95 %% CI of the mean %.3f-%.3f" % tuple(v["ci95"]) if v["ci95"] else "no interval from one cycle")
    u = (s.get("uncertainty") or {}).get("combined_std_m_s")
    if isinstance(u, (int, float)) and math.isfinite(u):
        # the interval is the cycles' scatter only; a reviewer took it for the whole uncertainty (it held
        # the truth in 9 of 43 constructed cases, 1.96 u in 42: session 19's numerical review)
        ci += f", from the cycles' scatter; standard uncertainty {u:.2g} m/s with the parameters' and sensors'"
    ci = f"({ci})"
    tag = " (SYNTHETIC data)" if s["synthetic"] else ""
    click.echo(f"analysed{tag} {count(s['n_cycles'], 'cycle')} ({count(s['n_strikes'], 'strike')}, "
               f"{count(s['n_cycles_rejected'], 'cycle')} rejected): impact velocity {v['mean']:.3f} m/s "
               f"{ci}, energy {e['mean']:.1f} J, frequency "
               f"{s['impact_frequency_hz']:.2f} Hz, power {s['impact_power_w'] / 1e3:.2f} kW"
               + (f" in {s['window']['start_s']:g}-{s['window']['stop_s']:g} s" if "window" in s else "")
               + f" -> {out_dir}")
