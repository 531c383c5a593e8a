"""``simulate()``: run the percussion model and turn its output into a Recording and a summary.

The model (:mod:`pipeline.sim.model`), the integrator (:mod:`pipeline.sim.integrator`)
and the output (this module) are separate, as in :func:`scipy.integrate.solve_ivp`.
A numerical failure does not raise: :attr:`SimulationResult.success` is False and
:attr:`SimulationResult.message` says why.
"""

from __future__ import annotations

import copy
import json
import logging
import math
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import __version__
from .._commit import source_commit
from .._words import count
from ..params import parameter_files
from .._output import atomic_dir, write_csv_table
from .._resources import validate
from ..errors import (WORDS, ArgumentError, DrillprocError, DrillprocWarning, ParameterError, caller_stacklevel,
                      check_path, cli_text, worded)
from ..params import DrillParams, implausible_scale, load_params, units_of
from ..recording import ChannelInfo, Recording, file_sha256, now_iso, recording_start_s
from . import cycles as cyc
from . import model as m
from .integrator import TABLEAUS, integrate_rosenbrock, integrate_scipy

logger = logging.getLogger("drillproc")

#: recording channels: name -> (state index, unit, description)
CHANNELS = {
    "P1": (m.S1, "Pa", "piston front chamber pressure (simulated)"),
    "P2": (m.S2, "Pa", "piston rear chamber pressure (simulated)"),
    "P3": (m.S3, "Pa", "valve left chamber pressure (simulated)"),
    "P4": (m.S4, "Pa", "valve right chamber pressure (simulated)"),
    "x_p": (m.X_P, "m", "piston position, + = return direction, strike at 0 (model truth)"),
    "v_p": (m.V_P, "m/s", "piston velocity (model truth)"),
    "x_v": (m.X_V, "m", "spool position, 0 = position A (supply -> pipeline 1) (model truth)"),
    "v_v": (m.V_V, "m/s", "spool velocity (model truth)"),
    "P5": (m.S5, "Pa", "valve damping chamber C_v5 pressure (model truth)"),
    "P6": (m.S6, "Pa", "valve damping chamber C_v6 pressure (model truth)"),
    "P_h": (m.PH, "Pa", "impact accumulator / supply node pressure (model truth)"),
    "Q_1": (m.Q1, "m^3/s", "pipeline 1 flow, valve -> front chamber (model truth)"),
    "Q_2": (m.Q2, "m^3/s", "pipeline 2 flow, rear chamber -> valve (model truth)"),
}
FLOORED_CHANNELS = ("P1", "P2", "P3", "P4", "P5", "P6")


class SimulationError(DrillprocError):
    """A simulation result cannot be written (the integration failed)."""


def coerce_value(params: DrillParams, name: str, text, *, argument: str = "overrides"):
    """Convert a ``--set`` value (text) to the type of parameter ``name``; one-line error if unknown.

    ``argument`` is the library's argument the value came in (``"overrides"``, a sweep's ``"sets"``), which
    the error names; its CLI form names ``--set``.
    """
    if name not in params:
        from ..params import unknown_parameter

        raise worded(ParameterError, lambda w: unknown_parameter(name, params.as_dict(), where=f" in {w[argument]}",
                                                                 words=w))
    if not isinstance(text, str):
        return text
    try:
        return params.coerce(name, text)
    except ParameterError as exc:
        raise ParameterError(f"{argument}: {exc}", cli=f"--set: {cli_text(exc)}") from None


def resolve_params(params=None, overrides: dict | None = None) -> DrillParams:
    """A DrillParams from ``params`` (None, a path, or DrillParams) plus ``overrides``."""
    check_overrides(overrides, "simulate")
    if params is None or isinstance(params, (str, os.PathLike)):     # (any path, as load_params takes)
        base = load_params(params)
    elif isinstance(params, DrillParams):
        base = params
    else:
        raise ArgumentError(f"params must be None, a TOML file name or a DrillParams (pipeline.load_params(...)), "
                            f"not {type(params).__name__}; give single values with overrides={{name: value}}.")
    if overrides:
        typed = {k: coerce_value(base, k, v) for k, v in overrides.items()}
        base = base.replace(_source="--set", **typed)
    return base


def rebound_ratios(params: DrillParams, n_strikes: int) -> tuple[np.ndarray, np.ndarray]:
    """Rebound velocity / impact velocity for each strike (stress-wave model, eqs. 1-10).

    With ``rock_variation`` > 0 the bit-rock stiffness of every strike is drawn
    from a lognormal distribution with mean ``K_rock`` and that coefficient of
    variation (seeded by ``seed``); otherwise every strike uses ``K_rock``.

    Returns
    -------
    ratios : ndarray, shape (n,)
    K : ndarray, shape (n,)
        Stiffness of each strike, N/m.
    """
    from .stress_wave import rebound_coefficient, wave_model

    if params.rock_variation <= 0:
        return np.array([rebound_coefficient(params)]), np.array([params.K_rock])
    cv = params.rock_variation
    sigma = math.sqrt(math.log1p(cv * cv))
    rng = np.random.default_rng(params.seed)
    K = params.K_rock * rng.lognormal(-0.5 * sigma * sigma, sigma, n_strikes)
    wm = wave_model(params)
    lam = wm.Z ** 2 / (params.m_p * K)
    return np.array([rebound_coefficient(lam=float(l), gamma=params.gamma) for l in lam]), K


@dataclass
class SimulationResult:
    """Result of :func:`simulate`.

    Attributes
    ----------
    success : bool
        False if the integration failed (``message`` says why); nothing raised.
    message : str
        The solver's message, or why the run failed, in the library's words (``duration=``).
    stats : dict
        Solver statistics: steps, rejections, rhs/Jacobian evaluations, wall time.
    params : DrillParams
        The parameters simulated (with the run settings that ran).
    recording : Recording or None
        P1-P4 and the model's truth channels at ``fs_out`` (synthetic), trimmed to the
        steady cycles unless ``include_transient``.
    summary : dict or None
        summary.json content (schemas/summary.schema.json, kind "simulation").
    cycles : dict
        Per-cycle table of the whole run (:func:`pipeline.sim.cycles.cycle_table`).
    steady_index : int
        First steady cycle, -1 if none.
    integration : IntegrationResult
        Raw solver output on the full grid.
    cli : str or None
        :attr:`message` in the command line's words (``--duration``) where they differ, else None; what
        ``drillproc simulate`` prints and a sweep's ``sweep.csv`` keeps (:attr:`cli_message`).
    """

    success: bool
    message: str
    stats: dict
    params: DrillParams
    recording: Recording | None = None
    summary: dict | None = None
    cycles: dict = field(default_factory=dict)
    steady_index: int = -1
    integration: object = None
    cli: str | None = field(default=None, repr=False)

    @property
    def cli_message(self) -> str:
        """:attr:`message` as the command line words it: :attr:`cli` where given, else :attr:`message`.

        A failed run's advice named ``--duration`` to a library caller of :func:`simulate` too (session 23's
        API audit); the library's message names ``duration=``, and the CLI prints this.
        """
        return self.message if self.cli is None else self.cli

    def _failed(self, text: str) -> SimulationError:
        """A :class:`SimulationError` of this failed run: ``text`` with ``{}`` for its message, in both words."""
        return SimulationError(text.format(self.message), cli=text.format(self.cli_message))

    def __repr__(self) -> str:
        if not self.success:
            return f"<SimulationResult SYNTHETIC, failed: {self.message}>"
        rec = self.recording
        summary = self.summary or {}
        n = summary.get("n_cycles", max(0, np.asarray(self.cycles.get("period_s", [])).size - max(self.steady_index, 0)))
        v = summary.get("impact_velocity_m_s") or {}
        figures = f"; impact velocity {v['mean']:.4g} m/s" if v.get("mean") is not None else ""
        return (f"<SimulationResult SYNTHETIC, success: {count(n, 'steady cycle')}{figures}; recording "
                f"{rec.duration:.4g} s at {rec.fs:g} Hz, {count(len(rec.channel_names), 'channel')}; "
                f"{self.stats.get('integrator', '')}, {self.stats.get('n_steps', '?')} steps>")

    def cycles_frame(self):
        """The steady cycles as a table named like ``drillproc analyse``'s ``cycles.csv``.

        Times are from the first sample of :attr:`recording` (the start-up transient cut off),
        so they line up with the recording as the analysis's do with a measured one. ``cycle``
        counts from the run's first cycle, like ``summary.rejected``: the start-up cycles are
        0 … ``steady_index`` − 1 there, so the first steady cycle is ``steady_index`` here (as
        ``drillproc analyse`` numbers a cycle by its opening strike in both).

        Returns
        -------
        pandas.DataFrame
            One row per steady cycle; units in the column names.

        Raises
        ------
        SimulationError
            The simulation failed (:attr:`success` False): it has no steady cycles; :attr:`cycles` keeps
            the cycles of the whole run, if any.
        """
        import pandas as pd

        if not self.success or self.recording is None:
            # (was "AttributeError: 'NoneType' object has no attribute 'header'": session 23's API audit)
            text = "The simulation failed ({}); it has no steady cycles to tabulate" + (
                "; .cycles holds the per-cycle arrays of the whole run." if self.cycles else ".")
            raise self._failed(text)
        k = self.steady_index
        offset = recording_start_s(self.recording.header)
        n = np.asarray(self.cycles["period_s"]).size
        t = {name: np.asarray(col)[k:] for name, col in self.cycles.items() if np.ndim(col) == 1 and len(col) == n}
        frame = pd.DataFrame({
            "cycle": k + np.arange(t["period_s"].size),
            "start_time_s": t["start_s"] - offset,
            "end_time_s": t["end_s"] - offset,
            "period_s": t["period_s"],
            "rebound_velocity_m_s": t["rebound_velocity_m_s"],
            "impact_velocity_m_s": t["impact_velocity_m_s"],
            "impact_energy_j": t["impact_energy_j"],
            "impact_power_w": t["impact_energy_j"] / t["period_s"],
            "stroke_m": t["stroke_m"],
            "valve_impact_velocity_m_s": t["valve_impact_velocity_m_s"],
            "valve_reversal_time_ms": t["valve_reversal_time_ms"],
            "valve_impact_velocity_to_a_m_s": t["valve_impact_velocity_to_a_m_s"],
            "valve_reversal_time_to_a_ms": t["valve_reversal_time_to_a_ms"],
            "valve_impact_velocity_to_b_m_s": t["valve_impact_velocity_to_b_m_s"],
            "valve_reversal_time_to_b_ms": t["valve_reversal_time_to_b_ms"],
            "p2_peak_braking_pa": t["p2_peak_braking_pa"],
            "p2_fluctuation_braking_pa": t["p2_fluctuation_braking_pa"],
            "cavitation_front_ms": t["front_cavitation_ms"],
            "cavitation_rear_ms": t["rear_cavitation_ms"],
            "cavitation_rear_return_ms": t["rear_cavitation_return_ms"],
            "cavitation_valve_left_ms": t["valve_left_cavitation_ms"],
            "cavitation_valve_right_ms": t["valve_right_cavitation_ms"],
        })
        return frame

    def write(self, out_dir, force: bool = False) -> Path:
        """Write ``out_dir/simulation.h5``, ``summary.json`` and ``cycles.csv`` atomically.

        Parameters
        ----------
        out_dir : str or Path
            Directory to create; refused if it exists unless ``force``.
        force : bool
            Replace an existing ``out_dir``.

        Returns
        -------
        Path
            ``out_dir``.

        Raises
        ------
        SimulationError
            The simulation failed (nothing is written).
        """
        check_path(out_dir, "SimulationResult.write", "out_dir", "a directory name")
        if not self.success or self.recording is None:
            raise self._failed("The simulation failed ({}); nothing was written.")
        out_dir = Path(out_dir)
        with atomic_dir(out_dir, force=force) as tmp:
            self.recording.write(tmp / "simulation.h5")
            # 9 significant digits, as analyse's cycles.csv (was 17: 31204721.48664446 Pa)
            write_csv_table(self.cycles_frame(), tmp / "cycles.csv", synthetic=True, float_format="%.9g")
            # the summary describes the recording written beside it: its checksum
            summary = {**self.summary, "source": {**self.summary["source"],
                                                  "sha256": file_sha256(tmp / "simulation.h5")}}
            validate(summary, "summary", what="Simulation summary")
            with open(tmp / "summary.json", "w", encoding="utf-8") as fh:
                json.dump(summary, fh, indent=2, allow_nan=False)
                fh.write("\n")
        return out_dir


#: The longest run accepted, s: ~25,000 cycles, far more than the steady statistics need (the start-up
#: settles in ~0.2 s), ~3 min on the README's benchmark machine (0.3 s of wall time per simulated second).
#: 'simulate --duration 1e5 --set fs_out=100' passed the output limit below and would have run ~8 h,
#: deaf to Ctrl-C (session 20's simulation review).
MAX_DURATION_S = 600.0

#: output samples per channel one run may hold in memory (~16 truth and pressure channels in float64:
#: 6.1e7 samples is ~7.8 GB, a third of this machine's RAM)
MAX_OUTPUT_SAMPLES = 6.1e7


#: Integration methods by their lower-case names (the scipy ones are spelt in capitals).
METHOD_NAMES = {name.lower(): name for name in (*TABLEAUS, "LSODA", "BDF", "Radau")}


def run_setting(value, where: str, argument: str, unit: str):
    """``value`` (a number, or text of one) as a float; :class:`ArgumentError` naming ``argument`` otherwise.

    ``simulate(fs="high")`` was "ValueError: could not convert string to float", and ``sweep(duration="abc")``
    raised it from inside a worker process (session 23's API audit).
    """
    if not isinstance(value, bool):          # (True is no duration)
        try:
            return float(value)
        except (TypeError, ValueError):
            pass
    raise ArgumentError(f"{where}: {argument} must be a number ({unit}), not {type(value).__name__} {value!r}.")


def check_overrides(overrides, where: str) -> None:
    """:class:`ArgumentError` unless ``overrides`` is None or a dict (a mapping) of parameter name -> value.

    A list of ``'NAME=VALUE'`` texts was "AttributeError: 'list' object has no attribute 'items'".
    """
    from collections.abc import Mapping

    if overrides is not None and not isinstance(overrides, Mapping):
        raise ArgumentError(f"{where}: overrides must be a dict of parameter name -> value, e.g. {{'delta': 1e-4}}, "
                            f"not {type(overrides).__name__}; for 'NAME=VALUE' texts give "
                            "pipeline.params.parse_overrides(texts).")


def _cli_or(w: dict, cli: str, api: str) -> str:
    """``cli`` in the command line's words (``w`` is ``WORDS["cli"]``), else ``api``."""
    return cli if w is WORDS["cli"] else api


def check_given_once(options: dict, assigned, *, cli=False) -> None:
    """Refuse a run setting given both by its own argument and as a parameter assignment.

    ``--duration 0.3 --set duration=0.5`` ran 0.3 s, and a sweep over ``duration`` with ``--duration``
    ran every row at ``--duration`` while labelling it with its swept value (session 20's simulation
    review): the argument won without a word.

    Parameters
    ----------
    options : dict
        Run setting -> the value of its own argument (``{"duration": 0.3, "rtol": None}``); None: not given.
    assigned : iterable of str
        The names assigned as parameters (``--set`` keys; a sweep key ``d_1+d_2`` names both).
    cli : {False, "simulate", "sweep"}, default False
        Word the message for that command's line (``--duration``, ``--set``).

    Raises
    ------
    ArgumentError
        A setting given both ways.
    """
    names = {n.strip() for key in assigned for n in str(key).split("+")}
    for name, value in options.items():
        if value is None or name not in names:
            continue
        if cli:
            vary = " (to vary it, --set alone)" if cli == "sweep" else ""
            raise ArgumentError(f"{name} is given twice, by --{name} and by --set {name}=...: give it once{vary}.")
        raise ArgumentError(f"{name} is given twice, as the {name} argument ({value!r}) and among the parameters "
                            "set: give it once.")


def simulate(params=None, duration: float | None = None, *, overrides: dict | None = None,
             method: str | None = None, rtol: float | None = None, include_transient: bool = False,
             fs: float | None = None) -> SimulationResult:
    """Simulate the percussion unit.

    Parameters
    ----------
    params : DrillParams, str or Path, optional
        Parameters or a TOML parameter file; defaults to the shipped file.
    duration : float, optional
        Simulated time from start-up, s (default: the ``duration`` parameter).
    overrides : dict, optional
        name -> value (the CLI's ``--set``), applied last.
    method : str, optional
        "rodas4" (default), "rodas3", or a scipy solve_ivp method ("LSODA", "BDF", "Radau").
    rtol : float, optional
        Relative tolerance (default: the ``rtol`` parameter).
    include_transient : bool
        Keep the start-up transient in the recording (the summary always uses steady cycles).
    fs : float, optional
        Output rate, Hz (default: the ``fs_out`` parameter, 204.8 kHz).

    Returns
    -------
    SimulationResult
        ``success`` False, with the reason in ``message``, for a run that failed or found no steady cycles
        (nothing raised, as :func:`scipy.integrate.solve_ivp`).

    Raises
    ------
    ArgumentError
        An argument of the wrong type (``overrides`` not a dict, ``fs`` not a number, ...), or a run setting
        given both as its argument and in ``overrides``.
    ParameterError
        An unknown parameter or a value refused; a ``duration`` or output size beyond what one run may hold.

    Warns
    -----
    DrillprocWarning
        A parameter far (30 ×) from its shipped value, a likely unit slip; steady cycles unlike a working
        drill's (kept in ``summary["warnings"]``).
    """
    for argument, value, unit in (("duration", duration, "s"), ("rtol", rtol, "relative tolerance"), ("fs", fs, "Hz")):
        if value is not None:
            run_setting(value, "simulate", argument, unit)
    check_overrides(overrides, "simulate")
    check_given_once({"duration": duration, "method": method, "rtol": rtol, "fs_out": fs}, overrides or {})
    P = resolve_params(params, overrides)
    scale_notes = implausible_scale(P)        # a likely unit slip, warned of before the run
    for note in scale_notes:
        warnings.warn(note, DrillprocWarning, stacklevel=caller_stacklevel())
    duration = float(P.duration if duration is None else duration)
    if not (math.isfinite(duration) and duration > 0):
        raise ParameterError(f"Invalid duration {duration!r} s: it must be a positive number of seconds.")
    if duration > MAX_DURATION_S:
        raise ParameterError(f"duration {duration:g} s is longer than the {MAX_DURATION_S:g} s one run may last "
                             f"(~{MAX_DURATION_S * 42.5:,.0f} cycles at the shipped 42.5 Hz; at 0.3-1 s of wall time "
                             f"per simulated second, this run would take {0.3 * duration / 3600:.2g}-"
                             f"{duration / 3600:.2g} h). Run several shorter simulations (with different seeds where "
                             "the rock varies).")
    method = method or P.method
    method = METHOD_NAMES.get(str(method).lower(), method)          # '--method lsoda'
    rtol = float(P.rtol if rtol is None else rtol)
    if not (math.isfinite(rtol) and 1e-12 <= rtol <= 1e-2):
        raise ParameterError(f"Invalid rtol {rtol!r}: give a relative tolerance between 1e-12 and 1e-2 "
                             f"(the parameter file's rtol is {P.rtol:g}).")
    fs = float(P.fs_out if fs is None else fs)
    n_out = duration * fs
    if not (math.isfinite(n_out) and n_out <= MAX_OUTPUT_SAMPLES):
        # (the library's words name its arguments, duration= and fs=: session 23's API audit)
        raise worded(ParameterError, lambda w: (
            f"duration {duration:g} s at fs_out {fs:g} Hz is {n_out:.3g} output samples per channel, more than the "
            f"{MAX_OUTPUT_SAMPLES:.3g} (~{MAX_OUTPUT_SAMPLES / 204800:.0f} s at 204.8 kHz) a run holds in memory. "
            + _cli_or(w, "Shorten --duration, lower fs_out,", "Shorten duration=, lower fs=,")
            + " or run several shorter simulations."))
    # the run settings that ran, not the parameter file's defaults, go into the summary's parameters
    ran = {k: v for k, v in (("duration", duration), ("method", method), ("rtol", rtol), ("fs_out", fs))
           if getattr(P, k) != v}
    if ran:
        P = P.replace("run", **ran)
    p = m.pack_parameters(P)
    y0, mode0 = m.initial_state(P)
    ratios, K = rebound_ratios(P, int(duration * 200) + 10)
    if method in TABLEAUS:
        res = integrate_rosenbrock(y0, mode0, p, duration, fs=fs, rtol=rtol, method=method,
                                   rebound_ratios=ratios)
    elif method in ("LSODA", "BDF", "Radau"):
        res = integrate_scipy(y0, mode0, p, duration, fs=fs, rtol=rtol, method=method, rebound_ratios=ratios)
    else:
        raise ParameterError(f"Unknown integration method '{method}'. Known: rodas4, rodas3, LSODA, BDF, Radau.")
    stats = dict(res.stats)
    stats["rebound_coefficient"] = float(ratios[0]) if ratios.size == 1 else "per strike (rock_variation)"
    logger.info("simulated %.3f s in %.2f s wall (%s, %d steps)", duration, stats.get("wall_time_s", 0),
                stats.get("integrator"), stats.get("n_steps", 0))
    result = SimulationResult(success=res.success, message=res.message, stats=stats, params=P, integration=res)
    if res.success and res.t.size < 2:
        result.success = False
        # the duration, or the output rate: "0.3 s is shorter than one output sample ...; simulate at least
        # 0.3 s" at fs_out = 1 Hz named the wrong one (session 25's bad-input audit)
        short = duration < 0.3
        result.message, result.cli = (
            f"{duration:g} s at fs_out {fs:g} Hz holds fewer than two output samples; "
            + (f"simulate at least 0.3 s (several percussion cycles) with {w['duration']}." if short else
               f"record at the SCADAS rate ({w['setting'](('fs_out', '204800'))}; the strikes need at least "
               "102400 Hz).") for w in (WORDS["api"], WORDS["cli"]))
    if not res.success or res.t.size < 2:
        return result
    table = cyc.cycle_table(res.t, res.y, res.events, P, P.p_cav, rebound_ratios=ratios)
    result.cycles = table
    k = cyc.steady_start(table["period_s"], table["impact_velocity_m_s"], P.steady_tolerance)
    result.steady_index = k
    if k < 0:
        result.success = False
        result.message, cli = (no_steady_message(res, P, table, duration, words=w)
                               for w in (WORDS["api"], WORDS["cli"]))
        result.cli = None if cli == result.message else cli        # (a message without advice: one wording)
        return result
    dither = dither_message(P, table, k, res, duration)
    if dither is not None:
        result.success = False
        result.message = dither
        return result
    result.recording = _recording(res, P, table, k, include_transient, ratios, K)
    result.summary = _summary(P, table, k, stats, res, duration, method, rtol,
                              float(result.recording.header["recording_start_s"]),
                              n_strikes=int(np.asarray(result.recording.events["strikes"]).size))
    # one run, one history entry: the recording's and the summary's said it with different options, and a
    # report listed them as two runs (session 25's output audit); the summary's is the recording's, as
    # an analysis's summary carries its recording's history
    result.recording.history[-1]["options"].update(method=method, rtol=rtol)
    result.summary["history"] = copy.deepcopy(result.recording.history)
    notes = regime_warnings(P, table, k, res)
    for note in notes:
        warnings.warn(note, DrillprocWarning, stacklevel=caller_stacklevel())
    # always a list, as in an analysis's summary: a clean run has [] (was no key at all)
    result.summary["warnings"] = scale_notes + notes
    return result


#: steady cycles whose impact velocity or period spans more than this fraction of its mean, without
#: a perturbation input that scatters them by design, are not one repeating cycle
CYCLE_SPREAD_MAX = 0.05


#: An output rate below this, Hz, makes the summary's grid-counted figures coarse (warned of)
FS_OUT_COARSE = 51200.0


def regime_warnings(P, table, k: int, res) -> list[str]:
    """One line for each way the steady cycles differ from a working drill's.

    A working drill's spool travels stop to stop twice per cycle (one reversal each way), and
    its steady cycles repeat. Flagged: an output rate below :data:`FS_OUT_COARSE`, no stop-to-stop reversal (valve figures undefined), about
    one reversal per cycle (the piston strikes twice per valve cycle: a double strike), more than
    two (the spool flutters), an accumulator precharged at or above the supply (it takes no oil),
    and steady cycles that are not alike (a multi-periodic cycle; the means mix its kinds), unless
    ``rock_variation`` or ``ripple_amplitude`` scatter them by design.
    """
    notes = []
    if P.fs_out < FS_OUT_COARSE:
        notes.append(f"fs_out {P.fs_out:g} Hz: the cavitation times, braking peaks and cycle times of the summary "
                     f"and cycles.csv are read on the output grid (a sample every {1e6 / P.fs_out:.3g} us), and "
                     f"drillproc analyse times strikes within a sample only from {FS_OUT_COARSE / 1e3:g} kHz on; "
                     "give fs_out of 51200 Hz or more (default 204800, the paper's SCADAS rate).")
    start, end = table["start_s"][k:], table["end_s"][k:]
    rev = np.asarray(table["valve_reversals"]["start_s"])
    per_cycle = np.array([np.count_nonzero((rev >= a) & (rev < b)) for a, b in zip(start, end)])
    mean_rev = float(per_cycle.mean()) if per_cycle.size else 0.0
    n = int(per_cycle.size)
    if per_cycle.size and mean_rev == 0:
        x_v = np.clip(res.y[res.t >= start[0], m.X_V], 0.0, P.s_v)
        notes.append(f"The spool never travels from one end stop to the other in the {n} steady cycles (x_v within "
                     f"{1e3 * x_v.min():.3g}-{1e3 * x_v.max():.3g} mm of its {1e3 * P.s_v:g} mm stroke): the valve "
                     "impact velocity and reversal time have no values (n = 0).")
    elif mean_rev < 1.5:
        notes.append(f"Double strike: the spool reverses {int(per_cycle.sum())} times in {n} steady cycles (a working "
                     "drill reverses twice per cycle), so the piston strikes about twice per valve cycle.")
    elif mean_rev > 2.5:
        notes.append(f"The spool flutters: it reverses {int(per_cycle.sum())} times in {n} steady cycles (a working "
                     "drill reverses twice per cycle).")
    if P.P_h0 >= P.P_in:
        p_h = res.y[res.t >= start[0], m.PH]
        notes.append(f"The accumulator precharge P_h0 = {P.P_h0 / 1e6:.4g} MPa is not below the supply pressure "
                     f"P_in = {P.P_in / 1e6:.4g} MPa: the accumulator takes no oil, and the supply pressure falls to "
                     f"{p_h.min() / 1e6:.3g} MPa in the steady cycles. Precharge it below the supply pressure.")
    if P.rock_variation <= 0 and P.ripple_amplitude <= 0:
        v, T = table["impact_velocity_m_s"][k:], table["period_s"][k:]
        if max(np.ptp(v) / np.mean(v), np.ptp(T) / np.mean(T)) > CYCLE_SPREAD_MAX:
            notes.append(f"The steady cycles are not alike (impact velocity {v.min():.4g}-{v.max():.4g} m/s, period "
                         f"{1e3 * T.min():.4g}-{1e3 * T.max():.4g} ms): a multi-periodic cycle, e.g. strong and weak "
                         "strikes in turn; the summary's means mix them.")
    return notes


#: Steady "cycles" whose stroke stays short of signal port C3 (x_3), which reverses the valve, are the
#: piston bouncing on the shank, no percussion cycle; more than this fraction of them and the drill does
#: not run (:func:`dither_message`). delta = 0.01 mm: 9 "steady cycles" of 0.02-0.58 mm, 0.33 m/s and
#: 465.9 Hz in 0.5 s, 42 of 43 (all but one 67-mm stroke) in 1 s, reported as a run (session 19's
#: review); a working drill's stroke is 52-73 mm (delta = 0.04-0.12 mm) against x_3 = 31 mm. A double
#: striker runs: its weak strikes (5-6 m/s after 15-16 mm) alternate with strong ones past C3, so half
#: its cycles are short (14 of 27 on what-if audit seed 1 point 18; a first limit of one half failed it).
DITHER_MAX_FRACTION = 0.8


def dither_message(P, table, k: int, res, duration: float) -> str | None:
    """One line saying the drill does not run, where most steady cycles never reach signal port C3.

    The piston's return stroke opens C3 at ``x_3``, which pilots the spool's reversal; a "cycle" whose
    stroke stays short of it did not take part in the valve's cycle, and its "strike" (the piston
    bouncing on the shank) is no impact of the percussion unit. None when at most
    :data:`DITHER_MAX_FRACTION` of the steady cycles are such.
    """
    stroke = np.asarray(table["stroke_m"][k:], dtype=float)
    short = np.isfinite(stroke) & (stroke < P.x_3)
    if not stroke.size or np.count_nonzero(short) <= DITHER_MAX_FRACTION * stroke.size:
        return None
    v = np.asarray(table["impact_velocity_m_s"][k:], dtype=float)[short]
    T = np.asarray(table["period_s"][k:], dtype=float)[short]
    x_v = np.clip(res.y[res.t >= table["start_s"][k], m.X_V], 0.0, P.s_v)
    n_rev = int(np.count_nonzero(np.asarray(table["valve_reversals"]["start_s"]) >= table["start_s"][k]))
    valve = (f"the spool never travelled from one end stop to the other (x_v within {1e3 * x_v.min():.3g}-"
             f"{1e3 * x_v.max():.3g} mm of its {1e3 * P.s_v:g} mm stroke)" if n_rev == 0
             else f"the spool travelled stop to stop {n_rev} times")
    return (f"The drill does not run with these parameters: in {np.count_nonzero(short)} of the {stroke.size} "
            f"cycles after {table['start_s'][k]:.3g} s the piston travels only {1e3 * stroke[short].min():.3g}-"
            f"{1e3 * stroke[short].max():.3g} mm back, short of signal port C3 (x_3 = {1e3 * P.x_3:.4g} mm) that "
            f"reverses the valve, so its strikes ({v.min():.3g}-{v.max():.3g} m/s, {1e3 * T.min():.3g}-"
            f"{1e3 * T.max():.3g} ms apart) are the piston bouncing on the shank, not percussion, and {valve}.")


#: no strike and no spool stop for this long after the last strike, s (four calibrated cycles), and the
#: valve cycle has stalled: the drill does not run, whatever the duration (:func:`no_steady_message`)
STALL_S = 0.1


#: a run shorter than this, s, is called too short before the drill is judged (the calibrated
#: start-up takes ~0.1 s and a cycle ~23 ms)
SHORT_RUN_S = 0.15


def no_steady_message(res, P, table, duration: float, *, words: dict = WORDS["api"]) -> str:
    """One line saying why a run has no steady cycles: no strike, too few, or still settling.

    Parameters
    ----------
    res : IntegrationResult
        The run (grid states and event log).
    P : DrillParams
    table : dict
        :func:`pipeline.sim.cycles.cycle_table` of the run.
    duration : float
        Simulated time, s.
    words : dict, default ``WORDS["api"]``
        The words of the advice (:data:`pipeline.errors.WORDS`): ``duration=``, or ``--duration`` for the CLI.
    """
    kinds = res.events["kind"]
    n_strikes = int(np.count_nonzero(kinds == m.EV_STRIKE))
    n_stops = int(np.count_nonzero((kinds == m.EV_VALVE_LOW) | (kinds == m.EV_VALVE_HIGH)))
    x_p = res.y[:, m.X_P]
    short = (f" ({duration:g} s may also be too short: the start-up takes ~0.1 s; simulate at least 0.3 s)"
             if duration < SHORT_RUN_S else "")
    if n_strikes == 0:
        if x_p.max() >= P.s_p * (1 - 1e-6):
            where = f"it ran back to its rear buffer (x_p = s_p = {1e3 * P.s_p:g} mm)"
        elif x_p.max() < 1e-5:
            where = "it never left the shank (x_p below 0.01 mm)"
        else:
            where = f"x_p stayed within 0-{1e3 * x_p.max():.3g} mm"
        x_v = np.clip(res.y[:, m.X_V], 0.0, P.s_v)
        valve = (f"the spool never reached an end stop (x_v within {1e3 * x_v.min():.3g}-{1e3 * x_v.max():.3g} mm of "
                 f"its {1e3 * P.s_v:g} mm stroke)" if n_stops == 0 else f"the spool reached its end stops {n_stops} times")
        return (f"The piston never struck in {duration:g} s: {where} and {valve}. The drill does not run "
                f"with these parameters{short}.")
    period = np.asarray(table["period_s"])
    v = np.asarray(table["impact_velocity_m_s"])
    n = period.size
    last = slice(max(n - 4, 0), n)
    figures = (f"; the last cycles: period {1e3 * period[last].min():.4g}-{1e3 * period[last].max():.4g} ms, "
               f"impact velocity {v[last].min():.4g}-{v[last].max():.4g} m/s" if n else "")
    t_last = float(res.events["time"][kinds == m.EV_STRIKE][-1])
    stops_after = int(np.count_nonzero(((kinds == m.EV_VALVE_LOW) | (kinds == m.EV_VALVE_HIGH))
                                       & (res.events["time"] > t_last)))
    if n < 3 and stops_after == 0 and duration - t_last > STALL_S:
        # delta = 0.02 mm: one strike at 0.07 s, then nothing for the rest of the second (the spool never
        # reached a stop again), and the message said "Simulate longer" (session 19's verification review)
        after = x_p[res.t > t_last]
        x_v = np.clip(res.y[res.t > t_last, m.X_V], 0.0, P.s_v)
        return (f"The drill does not run with these parameters: it struck {n_strikes} time"
                f"{'s' if n_strikes != 1 else ''} (the last at {t_last:.3g} s) and then, over the "
                f"{duration - t_last:.3g} s left, the spool never reached an end stop (x_v within "
                f"{1e3 * x_v.min():.3g}-{1e3 * x_v.max():.3g} mm of its {1e3 * P.s_v:g} mm stroke) and the piston "
                f"stayed within {1e3 * after.min():.3g}-{1e3 * after.max():.3g} mm: the valve cycle stalled{short}.")
    if n < 3:
        return (f"No steady state within {duration:g} s: the piston struck only {n_strikes} time"
                f"{'s' if n_strikes != 1 else ''} ({n} cycle{'s' if n != 1 else ''}{figures}), fewer than the 3 "
                f"steady cycles a summary needs. Simulate longer ({words['duration']}) if the cycles are slow, or "
                f"check the parameters{short}.")
    return (f"No steady state within {duration:g} s ({n} cycles{figures}): period and impact velocity "
            f"did not settle within {P.steady_tolerance:g}. Simulate longer ({words['duration']}) or check the "
            "parameters.")


def _recording(res, P, table, k, include_transient, ratios, K) -> Recording:
    t_first = table["start_s"][k]
    i_start = 0
    if not include_transient:
        i_start = max(int(round((t_first - 0.5 * np.nanmean(table["period_s"][k:])) * (1.0 / (res.t[1] - res.t[0])))), 0)
    fs = 1.0 / (res.t[1] - res.t[0])
    channels, info = {}, []
    for name, (idx, unit, desc) in CHANNELS.items():
        v = res.y[i_start:, idx].copy()
        if name in FLOORED_CHANNELS:
            np.maximum(v, P.p_cav, out=v)
        channels[name] = v
        info.append(ChannelInfo(name, unit, original_unit=unit, source_name=f"model state {m.STATE_NAMES[idx]}",
                                description=desc))
    ev_t, ev_k = res.events["time"], res.events["kind"]
    def idx_of(mask):
        # the first output sample at or after the event, as the strike detector marks a strike (the
        # first sample after the impact); rounding put 3 of 9 strikes of a 0.3 s run on the last
        # sample before it, where v_p is still the impact velocity
        s = np.ceil(ev_t[mask] * fs).astype(np.int64) - i_start
        return s[(s >= 0) & (s < res.t.size - i_start)]
    events = {"strikes": idx_of(ev_k == m.EV_STRIKE),
              "valve_stops": idx_of((ev_k == m.EV_VALVE_LOW) | (ev_k == m.EV_VALVE_HIGH))}
    header = {
        "data": "SYNTHETIC - simulated by the drillproc reference simulator (Ma et al. 2019 model), not measured",
        "generator": f"drillproc {__version__} pipeline.sim.simulate",
        "recording_start_s": float(i_start / fs),       # one name: the summary's transient_discarded_s
        "steady_from_s": float(t_first),
        "rebound_coefficient": float(ratios[0]) if ratios.size == 1 else None,
        "rock_variation": P.rock_variation, "seed": P.seed,
        "integrator": res.stats.get("integrator"), "rtol": res.stats.get("rtol"),
        "parameter_sources": P.sources,
    }
    rec = Recording(channels, fs, info, header=header, synthetic=True, events=events,
                    provenance={"format": "drillproc-simulation", "drillproc_version": __version__,
                                "options": {"parameters": P.as_dict()}, "ingest_time": now_iso()})
    rec.add_history("pipeline.sim.simulate", {"duration_s": float(res.t[-1]), "include_transient": include_transient,
                                              "overrides": P.sources[1:]})
    return rec


def _summary(P, table, k, stats, res, duration, method, rtol, recording_start_s: float = 0.0, *,
             n_strikes: int | None = None) -> dict:
    """The simulation's summary.json; times of cycles on the recording's clock (its first sample is
    ``recording_start_s`` into the run), like cycles.csv and simulation.h5. ``n_strikes``: the strikes
    in simulation.h5, as an analysis counts those it finds (default: the steady cycles' n + 1)."""
    sl = slice(k, None)
    period = table["period_s"][sl]
    n_cyc = int(period.size)
    t_first, t_last = table["start_s"][k], table["end_s"][-1]
    freq = n_cyc / (t_last - t_first)
    ps = cyc.stat(period)
    energy = cyc.stat(table["impact_energy_j"][sl])
    ci_f = sorted([1.0 / ps["ci95"][1], 1.0 / ps["ci95"][0]]) if ps["ci95"] and ps["ci95"][0] > 0 else None
    # on the recording's clock like cycles.csv: a transient cut off the recording has negative times
    rejected = [{"cycle": int(i), "start_time_s": float(table["start_s"][i]) - recording_start_s,
                 "end_time_s": float(table["end_s"][i]) - recording_start_s,
                 "reason": "start-up transient (period and impact velocity not yet settled)"
                           + (("; before the recording's first sample (cut off)"
                               if table["end_s"][i] <= recording_start_s else
                               "; begins before the recording's first sample (cut off there)")
                              if table["start_s"][i] < recording_start_s else "")} for i in range(k)]
    cav = {"threshold_pa": float(P.p_cav)}
    for key, col in (("front_ms_per_cycle", "front_cavitation_ms"), ("rear_ms_per_cycle", "rear_cavitation_ms"),
                     ("valve_left_ms_per_cycle", "valve_left_cavitation_ms"),
                     ("valve_right_ms_per_cycle", "valve_right_cavitation_ms"),
                     ("rear_return_acceleration_ms_per_cycle", "rear_cavitation_return_ms")):
        cav[key] = cyc.stat(table[col][sl])
    summary = {
        "kind": "simulation",
        "synthetic": True,
        "drillproc_version": __version__,
        "drillproc_commit": source_commit(),
        "created": now_iso(),
        "source": {"file": "simulation.h5", "sha256": None,
                   "original_source": {"generator": "pipeline.sim.simulate (reference simulator, synthetic)",
                                       "parameter_sources": P.sources}},
        # the strikes of the recording, as an analysis counts them (was the steady cycles' n + 1, with the
        # transient kept 8 of 12: one collect column of two meanings; session 20's simulation review)
        "n_strikes": n_cyc + 1 if n_strikes is None else n_strikes,
        "n_cycles": n_cyc,
        "n_cycles_rejected": int(k),
        "rejected": rejected,
        "impact_velocity_m_s": cyc.stat(table["impact_velocity_m_s"][sl]),
        "rebound_velocity_m_s": cyc.stat(table["rebound_velocity_m_s"][sl]),
        "impact_energy_j": energy,
        "impact_frequency_hz": float(freq),
        "impact_frequency_ci95_hz": [float(x) for x in ci_f] if ci_f else None,
        "impact_power_w": float(energy["mean"] * freq),
        # the interval of the mean per-cycle power E/T, as drillproc analyse gives it (the product of
        # the energy and frequency intervals' ends is no 95 % interval: 1.3-1.5x too wide)
        "impact_power_ci95_w": cyc.stat(table["impact_energy_j"][sl] / period)["ci95"],
        "period_s": ps,
        "cavitation": cav,
        "parameters": P.as_dict(),
        "parameter_units": units_of(P),                    # (the names carry no unit)
        "parameter_sources": P.sources,
        "parameter_files": parameter_files(P),
        "history": [],                      # the recording's (simulate)
        "valve_impact_velocity_m_s": cyc.stat(table["valve_impact_velocity_m_s"][sl]),
        "valve_reversal_time_ms": cyc.stat(table["valve_reversal_time_ms"][sl]),
        # each direction on its own: the paper quotes one figure per delta without saying which arrival
        **{f"valve_{q}_to_{to}_{u}": cyc.stat(table[f"valve_{q}_to_{to}_{u}"][sl])
           for to in ("a", "b") for q, u in (("impact_velocity", "m_s"), ("reversal_time", "ms"))},
        "p2_peak_braking_pa": cyc.stat(table["p2_peak_braking_pa"][sl]),
        "p2_fluctuation_braking_pa": cyc.stat(table["p2_fluctuation_braking_pa"][sl]),
        "stroke_m": cyc.stat(table["stroke_m"][sl]),
        "solver": {k2: v for k2, v in stats.items()},
        "transient_discarded_s": float(t_first),
        # simulation.h5's first sample on the run's clock: what its times and cycles.csv's add up to the
        # run's (transient_discarded_s is where the steady cycles start, not this)
        "recording_start_s": float(recording_start_s),
    }
    return _finite(summary)


def _finite(obj):
    """Replace NaN/inf by None so the summary is strict JSON."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, (np.floating,)):
        return _finite(float(obj))
    if isinstance(obj, (np.integer,)):
        return int(obj)
    return obj
