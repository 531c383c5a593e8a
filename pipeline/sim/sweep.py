"""Parameter sweeps of the simulator on a process pool (Figures 10 and 11 of the paper).

``sweep({"delta": [8e-5, 1e-4, 1.2e-4]})`` runs one simulation per value;
several keys form their Cartesian product, and a key joining names with ``+``
(``"d_1+d_2"``) varies those parameters together.
"""

from __future__ import annotations

import csv
import itertools
import logging
import os
import warnings
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._output import atomic_dir, csv_preamble
from .._words import count
from ..errors import ArgumentError, DrillprocError, DrillprocWarning, ParameterError, check_path, cli_text
from ..stats import stat_mean

logger = logging.getLogger("drillproc")

METRIC_COLUMNS = ("impact_velocity_m_s", "impact_energy_j", "impact_frequency_hz", "valve_impact_velocity_m_s",
                  "valve_reversal_time_ms", "p2_peak_mpa", "front_cavitation_ms_per_cycle",
                  "rear_cavitation_ms_per_cycle", "rear_cavitation_return_ms_per_cycle",
                  "p2_fluctuation_braking_mpa")


def parse_sweep_sets(assignments) -> dict:
    """Parse ``NAME=V1,V2,...`` (NAME may join names with ``+``) into {key: [text values]}."""
    from ..params import parse_assignment

    out = {}
    owner = {}                                   # parameter name -> the --set that varies it
    for text in assignments:
        key, values = parse_assignment(text)
        vals = [v.strip() for v in values.split(",")]
        if not any(vals):
            raise ParameterError(f"Invalid --set '{text}': expected NAME=V1,V2,...")
        if not all(vals):
            # ('delta=1e-4,,2e-4' ran two values where three were typed; which one was lost is unknown)
            raise ParameterError(f"--set '{text}' has an empty value (two commas together, or one at an end); "
                                 "give every value, e.g. delta=8e-5,1e-4,1.2e-4.")
        seen = {}
        for v in vals:
            try:
                number = float(v)
            except ValueError:
                number = v
            if number in seen:
                again = "" if v == seen[number] else f" (as {v})"
                raise ParameterError(f"--set '{text}' gives the value {seen[number]}{again} twice: the run would "
                                     "be simulated twice. Give each value once.")
            seen[number] = v
        names = [n.strip() for n in key.split("+")]
        for name in names:
            if names.count(name) > 1:
                raise ParameterError(f"--set '{text}' names '{name}' twice in its key; join different "
                                     "parameters with '+', e.g. d_1+d_2=0.017,0.018.")
            if name in owner:
                raise ParameterError(f"Parameter '{name}' is varied twice (--set '{owner[name]}' and --set "
                                     f"'{text}'); give each parameter in one --set only.")
            owner[name] = text
        out[key] = vals
    return out


def expand_runs(sets: dict) -> list[dict]:
    """Cartesian product of the sweep keys; each run is {parameter name: value}."""
    keys = list(sets)
    runs = []
    for combo in itertools.product(*[sets[k] for k in keys]):
        run = {}
        for key, value in zip(keys, combo):
            for name in key.split("+"):
                name = name.strip()
                if not name:
                    raise ParameterError(f"Invalid sweep key '{key}': empty parameter name; join parameter "
                                         "names with a single '+', e.g. d_1+d_2=0.017,0.018.")
                run[name] = value
        runs.append(run)
    return runs


def trace_window(i0: int, i1: int, n_samples: int, fs: float, pad_s: float = 0.002,
                 max_rate_hz: float = 50000.0) -> tuple[int, int, int]:
    """Samples ``[a, b)`` with stride ``step`` of the cycle from strike ``i0`` to strike ``i1``, ±pad.

    The stride thins the trace to about ``max_rate_hz``; ``a`` lies on the same grid as ``i0``, so the
    strike itself is a plotted sample (t = 0) and the runs' strikes line up exactly.
    """
    step = max(int(fs // max_rate_hz), 1)
    pad = step * (int(pad_s * fs) // step)
    a = i0 - pad
    while a < 0:
        a += step
    return a, min(i1 + pad + 1, n_samples), step


def _run_one(job):
    """Worker: one simulation; returns the CSV row, the summary and one steady cycle of traces."""
    from ..params import DrillParams
    from .simulate import simulate

    (values, section_of, sources), overrides, duration, index = job
    params = DrillParams(values, section_of, sources)   # DrillParams itself does not pickle
    with warnings.catch_warnings():       # kept in the summary and the row's run_status, named by run
        warnings.simplefilter("ignore", DrillprocWarning)
        res = simulate(params, duration, overrides=overrides)
    row = dict(overrides)
    trace = None
    if res.success and res.summary:
        s = res.summary
        row.update({
            "impact_velocity_m_s": stat_mean(s["impact_velocity_m_s"]),
            "impact_energy_j": stat_mean(s["impact_energy_j"]),
            "impact_frequency_hz": s["impact_frequency_hz"],
            "valve_impact_velocity_m_s": stat_mean(s["valve_impact_velocity_m_s"]),
            "valve_reversal_time_ms": stat_mean(s["valve_reversal_time_ms"]),
            "p2_peak_mpa": stat_mean(s["p2_peak_braking_pa"]) / 1e6,
            "front_cavitation_ms_per_cycle": stat_mean(s["cavitation"]["front_ms_per_cycle"]),
            "rear_cavitation_ms_per_cycle": stat_mean(s["cavitation"]["rear_ms_per_cycle"]),
            "rear_cavitation_return_ms_per_cycle":
                stat_mean(s["cavitation"]["rear_return_acceleration_ms_per_cycle"]),
            "p2_fluctuation_braking_mpa": stat_mean(s["p2_fluctuation_braking_pa"]) / 1e6,
        })
        rec = res.recording
        strikes = rec.events["strikes"]
        if strikes.size >= 2:
            i0 = int(strikes[-2])
            a, b, step = trace_window(i0, int(strikes[-1]), rec.n_samples, rec.fs)
            sl = slice(a, b, step)
            trace = {"t_ms": (np.arange(a, b, step) - i0) / rec.fs * 1e3,
                     **{n: rec.get(n)[sl] for n in ("v_p", "v_v", "P1", "P2", "x_p", "x_v")}}
    else:
        row.update({c: float("nan") for c in METRIC_COLUMNS})
    return index, row, res.success, res.message, trace, (res.summary if res.success else None), res.cli_message


@dataclass
class SweepResult:
    """Result of :func:`sweep`: one row per run, plus one steady cycle of traces per run.

    Attributes
    ----------
    names : list of str
        The varied parameters (each name of a key ``"d_1+d_2"`` apart), SI as in the parameter file.
    rows : list of dict
        Per run, in the order of the Cartesian product of ``sets``: the varied parameters' values and
        :data:`METRIC_COLUMNS` (units in the names; NaN for a failed run), as ``sweep.csv`` holds them;
        ``pandas.DataFrame(result.rows)`` is that table.
    success : list of bool
        Per run: the simulation succeeded.
    messages : list of str
        Per run: the solver's message, or why the run failed, in the library's words (``duration=``).
    traces : list of dict or None
        Per run: one steady cycle from a strike, ``t_ms`` (ms from the strike), ``v_p``, ``v_v`` (m/s),
        ``x_p``, ``x_v`` (m), ``P1``, ``P2`` (Pa); None for a failed run.
    summaries : list of dict or None
        Per run: the summary of :func:`simulate` (summary.json), None for a failed run.
    cli_messages : list of str
        Per run: its message in the command line's words (``--duration``;
        :attr:`~pipeline.sim.simulate.SimulationResult.cli_message`), what ``drillproc sweep`` prints and
        ``sweep.csv`` keeps (:meth:`cli_message`); empty: as :attr:`messages`.
    """

    names: list
    rows: list
    success: list
    messages: list
    traces: list = field(default_factory=list)
    summaries: list = field(default_factory=list)
    cli_messages: list = field(default_factory=list)

    def cli_message(self, i: int) -> str:
        """The message of run ``i`` as the command line words it (:attr:`cli_messages`, else :attr:`messages`).

        A failed run's reason said "Simulate longer (--duration)" in :attr:`messages` too (session 23's API
        audit); ``sweep.csv`` keeps this form, whichever interface wrote it.
        """
        if i < len(self.cli_messages) and self.cli_messages[i] is not None:
            return self.cli_messages[i]
        return self.messages[i]

    def __repr__(self) -> str:
        ok = sum(bool(x) for x in self.success)
        varied = ", ".join(self.names) or "the base parameters"
        return (f"<SweepResult SYNTHETIC: {count(len(self.rows), 'run')} of {varied}"
                f" ({ok} ok, {len(self.rows) - ok} failed)>")

    def write(self, out_dir, force: bool = False) -> Path:
        """Write ``sweep.csv``, the figures ``sweep_velocities.png``, ``sweep_pressures.png``, and
        ``runs/run_NN/summary.json`` for each successful run (NN its row in ``sweep.csv``, from 01).

        Refuses (nothing written) when every run failed. A failed run keeps its row, with empty
        metrics and the reason in ``run_status``, and has no run directory. Each run's summary is
        that of ``drillproc simulate`` (parameters, their sources, drillproc version and commit,
        per-cycle statistics and intervals, warnings), so ``drillproc collect DIR/runs/*`` tabulates
        the sweep with its intervals; its recording is not kept (``source.file`` says so).

        Parameters
        ----------
        out_dir : str or Path
            Directory to create; refused if it exists unless ``force``.
        force : bool, default False
            Replace an existing ``out_dir``.

        Returns
        -------
        Path
            ``out_dir``.

        Raises
        ------
        SimulationError
            Every run failed (nothing is written).
        OutputExistsError, UnsafeOutputError
            ``out_dir`` exists without ``force``, or may not be replaced.
        """
        check_path(out_dir, "SweepResult.write", "out_dir", "a directory name")
        if not any(self.success):
            from .simulate import SimulationError

            message = (f"Every run of the sweep failed ({len(self.rows)} of {len(self.rows)}; the first: "
                       "{}). Nothing was written. Check the values, or simulate longer with ")
            raise SimulationError(message.format(self.messages[0]) + "duration= of sweep.",
                                  cli=message.format(self.cli_message(0)) + "--duration.")
        with atomic_dir(Path(out_dir), force=force) as tmp:
            with open(tmp / "sweep.csv", "w", newline="", encoding="utf-8") as fh:
                fh.write(csv_preamble(True))
                # the varied parameters' columns carry their --set names (issue #4), so their SI units go here
                from ..params import parameter_units

                units = parameter_units()
                fh.write("# varied parameters, SI: " + ", ".join(f"{n} [{units.get(n) or '-'}]" for n in self.names)
                         + "\n")
                w = csv.writer(fh)
                w.writerow(list(self.names) + list(METRIC_COLUMNS) + ["run_status"])
                for i, (row, ok) in enumerate(zip(self.rows, self.success)):
                    # the CLI's words (--duration), whichever interface wrote the file
                    w.writerow([row[n] for n in self.names] + [_fmt(row[c]) for c in METRIC_COLUMNS]
                               + [self.status(i) if ok else f"failed: {self.cli_message(i)}"])
            self._write_runs(tmp)
            self.plot(tmp)
        return Path(out_dir)

    def _write_runs(self, tmp: Path) -> None:
        """``runs/run_NN/summary.json`` of each successful run (the sweep kept no per-run record, and
        ``drillproc collect`` could not read a sweep: session 18's review)."""
        import json

        from .._resources import validate

        width = max(2, len(str(len(self.rows))))
        for i, summary in enumerate(self.summaries):
            if not (i < len(self.success) and self.success[i]) or not summary:
                continue
            name = f"run_{i + 1:0{width}d}"
            summary = {**summary, "source": {**summary["source"], "sha256": None,
                                             "file": f"not kept (drillproc sweep, row {i + 1} of sweep.csv)"}}
            validate(summary, "summary", what=f"Sweep run {name} summary")
            run_dir = tmp / "runs" / name
            run_dir.mkdir(parents=True)
            with open(run_dir / "summary.json", "w", encoding="utf-8") as fh:
                json.dump(summary, fh, indent=2, allow_nan=False)
                fh.write("\n")

    def warnings(self, i: int) -> list[str]:
        """The warnings of run ``i`` (a double strike, a fluttering spool, ...: its summary's)."""
        summary = self.summaries[i] if i < len(self.summaries) else None
        return list((summary or {}).get("warnings") or [])

    def status(self, i: int) -> str:
        """``run_status`` of a successful run: ``ok``, or ``ok; warning: ...`` for each of its warnings."""
        return "; ".join(["ok"] + [f"warning: {w}" for w in self.warnings(i)])

    def labels(self) -> list[str]:
        """One legend label per run: ``d_1=0.017 m, d_2=0.017 m`` (SI, the unit of the parameter file)."""
        from ..params import parameter_units

        units = parameter_units()

        def unit(name):
            u = units.get(name, "-")
            return "" if u == "-" else f" {u}"

        return [", ".join(f"{n}={row[n]}{unit(n)}" for n in self.names) for row in self.rows]

    def plot(self, out_dir) -> list[Path]:
        """Write the figures of :meth:`figures` as PNG files; returns their paths."""
        out_dir = Path(out_dir)
        files = []
        for filename, fig in self.figures():
            files.append(out_dir / filename)
            fig.savefig(files[-1], dpi=110)
        return files

    def figures(self) -> list:
        """Figures like the paper's 10 and 11: velocities and chamber pressures, one line per run.

        Returns ``[(file name, matplotlib figure), ...]``. Every run has its own colour and line
        style (colours repeat after ten runs, the styles then tell them apart); the pressure panels
        mark the −0.09 MPa cavitation floor. Each figure has its own Agg canvas, outside pyplot: the
        backend stays the caller's (it was switched to Agg, which ended a notebook's inline plots), and a
        notebook shows a figure that it displays (``display(fig)``, or ``fig`` as a cell's last line).
        """
        import matplotlib

        from ..analysis.metrics import CAVITATION_PA as CAVITATION_FLOOR_PA
        from .._analysis_figures import _figure

        labels = self.labels()
        colors = matplotlib.rcParams["axes.prop_cycle"].by_key().get("color", ["C0"])
        styles = ["-", "--", "-.", ":"]
        varied = ", ".join(self.names)
        out = []
        figures = [  # (file, title, [(trace key, scale, y label), ...])
            ("sweep_velocities.png", "piston and spool velocity",
             [("v_p", 1.0, "piston velocity v_p [m/s]"), ("v_v", 1.0, "spool velocity v_v [m/s]")]),
            ("sweep_pressures.png", "chamber pressures",
             [("P1", 1e-6, "front chamber P1 [MPa]"), ("P2", 1e-6, "rear chamber P2 [MPa]")]),
        ]
        for filename, what, panels in figures:
            fig = _figure(figsize=(9, 7))
            ax = fig.subplots(2, 1, sharex=True)
            for k, (tr, lab) in enumerate(zip(self.traces, labels)):
                if tr is None:
                    continue
                # each run its own colour and line style (the style changed only after 10 runs, so a study
                # of 2-3 runs was all solid lines: session 20's review); pairs repeat after 20 runs
                style = {"color": colors[k % len(colors)], "ls": styles[k % len(styles)]}
                for a, (key, scale, _) in zip(ax, panels):
                    a.plot(tr["t_ms"], tr[key] * scale, label=lab, lw=1.2, **style)
            for a, (key, _, ylabel) in zip(ax, panels):
                if key.startswith("P"):
                    a.axhline(CAVITATION_FLOOR_PA * 1e-6, color="0.4", lw=0.7, ls=(0, (6, 2, 1, 2)),
                              label=f"cavitation floor {CAVITATION_FLOOR_PA * 1e-6:g} MPa")
                a.set_ylabel(ylabel)
                a.grid(alpha=0.3)
                a.legend(fontsize=8, ncol=2 if len(labels) > 6 else 1)
            ax[1].set_xlabel("time from strike [ms]")
            ax[0].set_title(f"Simulated (synthetic): {what} for each {varied}, one steady cycle per run",
                            fontsize=10)
            fig.tight_layout()
            out.append((filename, fig))
        return out


def _fmt(v):
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "nan"
    return f"{v:.6g}"


def _check_sets(sets) -> None:
    """:class:`ArgumentError` unless ``sets`` maps names to lists of values (not one value, not text)."""
    if not isinstance(sets, dict):
        raise ArgumentError(f"sweep: sets must be a dict of parameter name -> list of values, e.g. "
                            f"{{'delta': [8e-5, 1e-4]}}, not {type(sets).__name__} {sets!r}.")
    for key, values in sets.items():
        if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
            example = "[8e-5, 1e-4]" if isinstance(values, (str, bytes)) else f"[{values!r}]"
            raise ArgumentError(f"sweep: the values of '{key}' must be a list, e.g. {{{key!r}: {example}}}, "
                                f"not {type(values).__name__} {values!r}.")


class SweepError(DrillprocError):
    """A sweep that could not finish for a reason outside its runs (a worker process killed)."""


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """End a process pool's workers at once, dropping their runs (the pool has no public way to)."""
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        if proc.is_alive():
            proc.kill()            # (SIGTERM would be taken as a job's exception, the worker kept)
    pool.shutdown(wait=True, cancel_futures=True)


def sweep(sets: dict, params=None, duration: float | None = None, *, workers: int | None = None) -> SweepResult:
    """Run one simulation per combination of ``sets`` on a process pool.

    Parameters
    ----------
    sets : dict of str -> list
        Parameter name (or names joined by ``+``) -> values (numbers or text).
    params : DrillParams, str or Path, optional
        Base parameters (default: the shipped file).
    duration : float, optional
        Simulated time per run, s.
    workers : int, optional
        Processes (default: min(runs, CPU count, 2)).

    Returns
    -------
    SweepResult
        A run that fails keeps its row, with NaN metrics and the reason in ``messages``; nothing raised.

    Raises
    ------
    ArgumentError
        ``sets``, ``params``, ``duration`` or ``workers`` of the wrong type, or ``duration`` also among ``sets``.
    ParameterError
        An unknown parameter, a value refused, or a run given twice (before any run starts).
    SweepError
        A worker process ended without its result (killed from outside).
    """
    from .simulate import check_given_once, coerce_value, resolve_params, run_setting

    _check_sets(sets)
    if duration is not None:            # (checked here: a worker process raised its ValueError mid-sweep)
        run_setting(duration, "sweep", "duration", "s")
    check_given_once({"duration": duration}, sets)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ArgumentError(f"sweep: workers must be a whole number >= 1 (or None: up to 2), not {workers!r}.")
    base = resolve_params(params)
    runs = expand_runs(sets)
    names = list(runs[0]) if runs else []
    typed = [{k: coerce_value(base, k, v, argument="sets") for k, v in run.items()} for run in runs]
    seen = {}
    for i, run in enumerate(typed):        # the CLI refused a value given twice; the API ran it twice
        key = tuple(sorted((k, repr(v)) for k, v in run.items()))
        if key in seen:
            label = ", ".join(f"{k}={v:g}" if isinstance(v, (int, float)) else f"{k}={v}" for k, v in run.items())
            raise ParameterError(f"Sweep run {label} is given twice (runs {seen[key] + 1} and {i + 1}): it would "
                                 "be simulated twice. Give each value once.")
        seen[key] = i
    from .model import pack_parameters

    for run in typed:                       # validate every combination before starting the pool
        try:                                # the model's own checks too (P_out < P_in, positive areas, ...),
            pack_parameters(base.replace(_source="sweep", **run))   # which a worker raised mid-sweep
        except ParameterError as exc:
            label = ", ".join(f"{k}={v:g}" if isinstance(v, (int, float)) else f"{k}={v}" for k, v in run.items())
            raise ParameterError(f"Sweep run {label}: {exc} No run was started.",
                                 cli=f"Sweep run {label}: {cli_text(exc)} No run was started.") from None
    state = (base.as_dict(), dict(base._section_of), list(base.sources))
    jobs = [(state, run, duration, i) for i, run in enumerate(typed)]
    n_workers = workers or min(len(jobs), os.cpu_count() or 1, 2)
    results = [None] * len(jobs)
    if n_workers <= 1 or len(jobs) == 1:
        for job in jobs:
            out = _run_one(job)
            results[out[0]] = out
    else:
        pool = ProcessPoolExecutor(max_workers=n_workers)
        try:
            for out in pool.map(_run_one, jobs):
                results[out[0]] = out
        except BrokenProcessPool:
            # a worker killed from outside (the out-of-memory killer, kill -9) was "internal error: ...
            # report it" (session 20's verification review): nothing of drillproc's own went wrong
            _stop_pool(pool)
            message = ("A sweep worker process ended without its result (killed from outside: the out-of-memory "
                       "killer, a signal); nothing was written. Run the sweep again, with fewer ")
            raise SweepError(message + "workers= where memory is short.",
                             cli=message + "--workers where memory is short.") from None
        except BaseException:
            # Ctrl-C or SIGTERM (or a failure) in this process: the pool's exit waited for the running
            # simulations to end (14 s for two of 6 s; session 20's simulation review); end them now
            _stop_pool(pool)
            raise
        pool.shutdown()
    return SweepResult(names=names, rows=[r[1] for r in results], success=[r[2] for r in results],
                       messages=[r[3] for r in results], traces=[r[4] for r in results],
                       summaries=[r[5] for r in results], cli_messages=[r[6] for r in results])
