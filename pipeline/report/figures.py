"""Figures of the reports (after Ma et al. 2019, Figures 7 and 8).

The validation report draws the measurement against a simulation; a measurement
report (no simulation) draws the same figures with the measured curves only:
every builder takes ``simulated=None`` for that.

The array work is in small pure functions (:func:`strike_windows`,
:func:`stack_windows`, :func:`percentile_band`); the figure builders only
pick channels, convert to display units (MPa, ms, mm) and draw. Every figure
is returned as a :class:`Figure` record holding the matplotlib figure, so the
HTML (PNG data URIs) and the PDF pages are drawn from the same objects. A figure
that cannot be drawn is returned as a :class:`LeftOut` record saying why, which
the report lists among its notes: no figure disappears silently.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from .._words import count
from ..recording import recording_start_s
from ..stats import stat_mean

logger = logging.getLogger("drillproc")

#: Percentiles of the measured band across cycles (lower, median, upper).
BAND_PERCENTILES = (5.0, 50.0, 95.0)
#: Window around each strike, as fractions of the measured mean period: [-PRE, +POST].
PRE_FRACTION = 0.2
POST_FRACTION = 1.0
#: At most this many cycles go into a band (evenly spaced through the recording).
MAX_CYCLES = 400
MEASURED_COLOR = "#1f5fa8"
SIMULATED_COLOR = "#d1495b"
CHAMBER_LABELS = {"P1": "P1 piston front chamber", "P2": "P2 piston rear chamber",
                  "P3": "P3 valve left chamber", "P4": "P4 valve right chamber"}


@dataclass
class Figure:
    """One report figure: an identifier, a title, a caption and the matplotlib figure."""

    key: str
    title: str
    caption: str
    figure: object


@dataclass
class LeftOut:
    """A report figure that could not be drawn: its identifier, its title and why.

    ``reason`` is a clause without a final full stop (``note`` wraps it into the report's note).
    """

    key: str
    title: str
    reason: str

    @property
    def note(self) -> str:
        return f"Figure left out: {self.title}: {self.reason}."


# --- pure array functions ------------------------------------------------------------------------
def strike_windows(strikes, n_samples: int, pre: int, post: int, *, first: int = 0,
                   max_windows: int | None = None) -> np.ndarray:
    """Start indices of the windows ``[s - pre, s + post)`` that fit inside the recording.

    Parameters
    ----------
    strikes : array of int, shape (n_strikes,)
        Strike sample indices.
    n_samples : int
        Length of the recording.
    pre, post : int
        Samples before and after each strike.
    first : int
        Ignore strikes before this sample (a simulator's start-up transient).
    max_windows : int, optional
        Keep at most this many windows, evenly spaced.

    Returns
    -------
    ndarray of int64, shape (n_windows,)
        ``strike - pre`` for every usable strike, ascending.
    """
    strikes = np.sort(np.asarray(strikes, dtype=np.int64))
    ok = (strikes >= first) & (strikes - pre >= 0) & (strikes + post <= n_samples)
    starts = strikes[ok] - pre
    if max_windows is not None and starts.size > max_windows:
        keep = np.unique(np.linspace(0, starts.size - 1, max_windows).round().astype(int))
        starts = starts[keep]
    return starts


def stack_windows(get, starts, length: int) -> np.ndarray:
    """Stack ``get(start, start + length)`` for each start into shape (n_windows, length).

    Parameters
    ----------
    get : callable
        ``get(start, stop)`` -> ndarray of shape (stop - start,) (e.g. a channel's
        :meth:`~pipeline.recording.Recording.get`).
    starts : array of int, shape (n_windows,)
        Window start indices (:func:`strike_windows`).
    length : int
        Samples per window.

    Returns
    -------
    ndarray, shape (n_windows, length)
        float64, in the unit ``get`` returns.
    """
    out = np.empty((len(starts), length), dtype=np.float64)
    for i, start in enumerate(starts):
        out[i] = get(int(start), int(start) + length)
    return out


def accepted_strikes(strikes, rejected) -> np.ndarray:
    """The strikes that open an accepted cycle of an analysis.

    Cycle ``i`` of ``drillproc analyse`` runs from ``strikes[i]`` to ``strikes[i + 1]``; a rejected
    one is listed in ``summary.rejected`` with its ``cycle`` index (a missed or spurious strike, a
    pause, a failed reconstruction). The last strike opens no complete cycle.

    Parameters
    ----------
    strikes : array of int, shape (n_strikes,)
        Strike sample indices (``analysis.h5`` events), ascending.
    rejected : list of dict
        ``summary.rejected``; entries without ``cycle`` (the partial ends) are ignored.

    Returns
    -------
    ndarray of int64
        ``strikes[i]`` for every accepted cycle ``i``.
    """
    strikes = np.sort(np.asarray(strikes, dtype=np.int64))
    ok = np.zeros(strikes.size, dtype=bool)
    ok[:-1] = True
    for r in rejected or []:
        i = r.get("cycle")
        if isinstance(i, int) and 0 <= i < ok.size:
            ok[i] = False
    return strikes[ok]


def percentile_band(windows, percentiles=BAND_PERCENTILES) -> np.ndarray:
    """Percentiles across cycles at each sample: shape (len(percentiles), length); NaN-tolerant.

    Parameters
    ----------
    windows : array_like, shape (n_windows, length)
        Strike-aligned windows (:func:`stack_windows`).
    percentiles : sequence of float, default (5, 50, 95)
        Percentiles, %.

    Returns
    -------
    ndarray, shape (len(percentiles), length)
        In the unit of ``windows``; NaN at samples with no finite value (and everywhere for no
        windows).
    """
    windows = np.asarray(windows, dtype=np.float64)
    if windows.shape[0] == 0:
        return np.full((len(percentiles), windows.shape[1]), np.nan)
    with np.errstate(all="ignore"):
        finite = np.isfinite(windows).any(axis=0)
        band = np.full((len(percentiles), windows.shape[1]), np.nan)
        if finite.any():
            band[:, finite] = np.nanpercentile(windows[:, finite], percentiles, axis=0)
    return band


# --- aligned cycles from the result sets ----------------------------------------------------------
@dataclass
class Aligned:
    """Channels of one recording cut into windows aligned at the strikes."""

    time_ms: np.ndarray          # shape (length,), time from the strike
    windows: dict                # name -> ndarray (n_windows, length), SI
    n_windows: int

    def band(self, name):
        """The :data:`BAND_PERCENTILES` of channel ``name`` across the windows (:func:`percentile_band`).

        Parameters
        ----------
        name : str
            A channel of :attr:`windows`.

        Returns
        -------
        ndarray, shape (3, length)
            SI.
        """
        return percentile_band(self.windows[name])


def align(rec, names, period_s: float, *, first_s: float = 0.0, max_windows: int = MAX_CYCLES, strikes=None):
    """Cut ``names`` of ``rec`` into strike-aligned windows of ``[-PRE, +POST] × period_s``.

    ``strikes`` (sample indices) default to ``rec.events["strikes"]``; a measured
    recording's strikes are in ``analysis.h5``, not in the ingested recording.
    Returns None when there are no strikes or none of ``names``.

    Parameters
    ----------
    rec : Recording
        The recording.
    names : list of str
        Channels wanted; those not in ``rec`` are skipped.
    period_s : float
        The mean period, s (sets the window).
    first_s : float, default 0.0
        Ignore strikes before this time, s.
    max_windows : int, default 400
        Most windows kept, evenly spaced (:data:`MAX_CYCLES`).
    strikes : array of int, optional
        Strike sample indices.

    Returns
    -------
    Aligned or None
        ``time_ms`` shape (length,) in ms from the strike; ``windows`` name -> ndarray of shape
        (n_windows, length), SI. None also when the period is not positive or no window fits.
    """
    names = [n for n in names if n in rec]
    if strikes is None:
        strikes = rec.events.get("strikes")
    if not names or strikes is None or len(strikes) == 0 or not np.isfinite(period_s) or period_s <= 0:
        return None
    pre = int(round(PRE_FRACTION * period_s * rec.fs))
    post = int(round(POST_FRACTION * period_s * rec.fs))
    starts = strike_windows(strikes, rec.n_samples, pre, post, first=int(round(first_s * rec.fs)),
                            max_windows=max_windows)
    if starts.size == 0:
        return None
    length = pre + post
    windows = {n: stack_windows(lambda a, b, n=n: rec.get(n, a, b), starts, length) for n in names}
    time_ms = (np.arange(length) - pre) / rec.fs * 1e3
    return Aligned(time_ms, windows, int(starts.size))


def align_problem(rec, names, period_s: float, *, first_s: float = 0.0, strikes=None,
                  what: str = "the recording", opening: str = "a cycle") -> str:
    """Why :func:`align` returns None for these arguments, as a clause for the report's notes.

    Mirrors :func:`align`'s conditions; ``what`` names the recording and ``opening`` the
    cycles the strikes open ("an accepted cycle") in the clause.

    Parameters
    ----------
    rec : Recording
        The recording.
    names : list of str
        Channels wanted.
    period_s : float
        The mean period, s.
    first_s : float, default 0.0
        Ignore strikes before this time, s.
    strikes : array of int, optional
        Strike sample indices (default ``rec.events["strikes"]``).
    what : str, default "the recording"
        Name of the recording in the clause.
    opening : str, default "a cycle"
        What the strikes open, in the clause.

    Returns
    -------
    str
        A clause without a final full stop.
    """
    if not any(n in rec for n in names):
        return f"{what} holds none of {', '.join(names)}"
    if strikes is None:
        strikes = rec.events.get("strikes")
    strikes = np.sort(np.asarray([] if strikes is None else strikes, dtype=np.int64))
    strikes = strikes[strikes >= int(round(first_s * rec.fs))]
    if strikes.size == 0:
        return f"{what} holds no strike that opens {opening}"
    if not np.isfinite(period_s) or period_s <= 0:
        return "the summary gives no mean period to set the window"
    times = (f"t = {strikes[0] / rec.fs:.4f} s" if strikes.size == 1 else
             f"t = {strikes[0] / rec.fs:.4f} … {strikes[-1] / rec.fs:.4f} s")
    around = ("the one strike" if strikes.size == 1 else f"each of the {strikes.size} strikes")
    return (f"the window −{PRE_FRACTION * period_s * 1e3:.2f}…+{POST_FRACTION * period_s * 1e3:.2f} ms "
            f"(−{PRE_FRACTION:g}…+{POST_FRACTION:g} × the mean period) around {around} that open{'s' * (strikes.size == 1)} "
            f"{opening} ({times}) does not fit inside {what} (0…{rec.duration:.3f} s): analyse a longer "
            "stretch of the recording")


def steady_start_s(rec, period_s: float) -> float:
    """Recording time from which the cycles are steady (0 unless the start-up transient is kept).

    The simulator's recording header gives ``steady_from_s`` (time of the first
    steady cycle in the full run) and ``recording_start_s`` (time trimmed off the
    front of the recording; ``transient_discarded_s`` in older files); a measured
    recording has neither.

    Parameters
    ----------
    rec : Recording
        A recording; its ``header`` is read.
    period_s : float
        The mean period, s; the steady time is moved 0.1 period earlier.

    Returns
    -------
    float
        Time from the start of ``rec``, s (>= 0).
    """
    header = getattr(rec, "header", {}) or {}
    try:
        steady = float(header["steady_from_s"]) - recording_start_s(header)
    except (KeyError, TypeError, ValueError):
        return 0.0
    margin = 0.1 * period_s if np.isfinite(period_s) else 0.0
    return max(0.0, steady - margin)


def _measured_strikes(measured):
    """Strikes of the measured overlays: those that open an accepted cycle (None without strikes)."""
    strikes = measured.recording.events.get("strikes")
    if strikes is None:
        return None
    return accepted_strikes(strikes, measured.summary.get("rejected"))


def _period(summary) -> float:
    period = summary.get("period_s", {}).get("mean", np.nan)
    if not np.isfinite(period) or period <= 0:
        freq = summary.get("impact_frequency_hz", np.nan)
        period = 1.0 / freq if np.isfinite(freq) and freq > 0 else np.nan
    return float(period)


def band_cycles_text(aligned, strikes, n_samples: int, period_s: float, fs: float) -> str:
    """Which accepted measured cycles a band holds, for the caption: "the 50 accepted measured cycles",
    or, when the legend counts fewer, how many and why the others are not in it.

    ``strikes`` open the accepted cycles (:func:`accepted_strikes`); a cycle is left out when its
    window ``[-PRE, +POST] × period_s`` runs past an end of the recording (:func:`strike_windows`),
    or when the band holds at most :data:`MAX_CYCLES` evenly spaced cycles.

    Parameters
    ----------
    aligned : Aligned
        The measured windows.
    strikes : array of int or None
        Strikes of the accepted cycles.
    n_samples : int
        Length of the recording.
    period_s : float
        The mean period, s.
    fs : float
        Sample rate, Hz.

    Returns
    -------
    str
    """
    n_accepted = 0 if strikes is None else int(np.size(strikes))
    n = aligned.n_windows
    if n == n_accepted:
        return f"the {n} accepted measured cycles"
    pre = int(round(PRE_FRACTION * period_s * fs))
    post = int(round(POST_FRACTION * period_s * fs))
    n_fit = int(strike_windows(strikes, n_samples, pre, post).size)
    parts = []
    if n_fit < n_accepted:
        parts.append(f"{n_accepted - n_fit} whose window runs past an end of the recording left out")
    if n < n_fit:
        parts.append(f"{n} evenly spaced of the {n_fit} whose window fits")
    return f"{n} of the {n_accepted} accepted measured cycles ({'; '.join(parts)})"


# --- drawing helpers ------------------------------------------------------------------------------
class _Canvas:
    """What the drawing code takes from pyplot (``figure``, ``subplots``, ``close``), without pyplot.

    Each figure gets its own Agg canvas, so that building a report leaves matplotlib's backend and
    pyplot's figures alone: ``matplotlib.use("Agg")`` here switched a notebook's inline (or a Qt) backend
    for the rest of the session, after which its own plots no longer showed (session 23's API audit).
    """

    @staticmethod
    def figure(**kwargs):
        from .._analysis_figures import _figure

        return _figure(**kwargs)

    @classmethod
    def subplots(cls, nrows: int = 1, ncols: int = 1, *, figsize=None, **kwargs):
        fig = cls.figure(figsize=figsize)
        return fig, fig.subplots(nrows, ncols, **kwargs)

    @staticmethod
    def close(fig) -> None:
        """Nothing to do: no pyplot figure manager holds the figure."""


def _pyplot():
    return _Canvas


def _label_synthetic(fig, synthetic: str) -> None:
    """Draw the inputs' synthetic tag (:func:`pipeline.report.inputs.synthetic_tag`) in the top right corner."""
    if synthetic:
        fig.text(0.995, 0.995, synthetic, ha="right",
                 va="top", fontsize=8, color="white", weight="bold",
                 bbox={"boxstyle": "round,pad=0.3", "fc": "#b00020", "ec": "none"})


def _draw_band(ax, aligned: Aligned, name: str, scale: float, label: str):
    lo, med, hi = aligned.band(name) * scale
    ax.fill_between(aligned.time_ms, lo, hi, color=MEASURED_COLOR, alpha=0.25, lw=0,
                    label=f"{label} {BAND_PERCENTILES[0]:g}–{BAND_PERCENTILES[2]:g} % band "
                          f"({count(aligned.n_windows, 'cycle')})")
    ax.plot(aligned.time_ms, med, color=MEASURED_COLOR, lw=1.2, label=f"{label} median")


def _draw_simulated(ax, aligned: Aligned, name: str, scale: float):
    med = aligned.band(name)[1] * scale
    ax.plot(aligned.time_ms, med, color=SIMULATED_COLOR, lw=1.2, ls="--",
            label=f"simulated ({count(aligned.n_windows, 'cycle')}, median)")


def _finish_axes(ax, ylabel):
    ax.axvline(0.0, color="0.3", lw=0.8, ls=":")
    ax.set_ylabel(ylabel)
    ax.grid(True, lw=0.3, alpha=0.6)
    ax.legend(fontsize=7, loc="best", framealpha=0.85)


# --- the figures ------------------------------------------------------------------------------------
def pressure_overlay(measured, simulated, channels, *, key, title, synthetic):
    """Figure 7 (a)/(b): measured band across cycles against the simulated curve, aligned at the strike.

    Without ``simulated`` (None) the measured band alone.
    A :class:`LeftOut` (why) if neither side
    has a whole strike-aligned window.

    Parameters
    ----------
    measured : ResultSet
        The measured analysis (:func:`pipeline.report.inputs.load_results`).
    simulated : ResultSet or None
        The simulation; None for a measurement report.
    channels : list of str
        The chambers drawn (``["P1", "P2"]`` or ``["P3", "P4"]``), in MPa.
    key : str
        The figure's identifier (keyword only; its PNG name).
    title : str
        The figure's title (keyword only).
    synthetic : str
        The inputs' synthetic tag drawn in the corner (:func:`pipeline.report.inputs.synthetic_tag`),
        ``""`` for measured data (keyword only).

    Returns
    -------
    Figure or LeftOut
    """
    plt = _pyplot()
    period = _period(measured.summary)
    meas = None
    if measured.pressures is not None:
        meas = align(measured.pressures, channels, period, strikes=_measured_strikes(measured))
    sim_first = None if simulated is None else steady_start_s(simulated.recording, period)
    sim = None if simulated is None else align(simulated.recording, channels, period, first_s=sim_first)
    if meas is None:
        why = (f"no measured pressures ({measured.pressures_note})" if measured.pressures is None
               else align_problem(measured.pressures, channels, period, strikes=_measured_strikes(measured),
                                  what="the measured recording", opening="an accepted cycle"))
    if meas is None and sim is None:
        if simulated is not None:
            why += "; and " + align_problem(simulated.recording, channels, period, first_s=sim_first,
                                            what="the simulation", opening="a steady cycle")
        return LeftOut(key, title, why)
    fig, axes = plt.subplots(len(channels), 1, figsize=(9, 2.6 * len(channels) + 0.6), sharex=True,
                             squeeze=False)
    for ax, name in zip(axes[:, 0], channels):
        if meas is not None and name in meas.windows:
            _draw_band(ax, meas, name, 1e-6, "measured")
        if sim is not None and name in sim.windows:
            _draw_simulated(ax, sim, name, 1e-6)
        ax.axhline(-0.09, color="0.5", lw=0.6, ls="-.")
        ax.set_title(CHAMBER_LABELS.get(name, name), fontsize=9, loc="left")
        _finish_axes(ax, f"{name} [MPa]")
    axes[-1, 0].set_xlabel("time from strike [ms]")
    fig.suptitle(title, fontsize=10, x=0.01, ha="left")
    _label_synthetic(fig, synthetic)
    fig.tight_layout()
    notes = [] if meas is not None else [f"Measured pressures not shown: {why}."]
    held = ("the accepted measured cycles" if meas is None else
            band_cycles_text(meas, _measured_strikes(measured), measured.pressures.n_samples, period,
                             measured.pressures.fs))
    caption = (f"Pressures over one cycle, aligned at the strike (t = 0, dotted), window "
               f"{-PRE_FRACTION:g}…{POST_FRACTION:g} × the measured mean period ({period * 1e3:.2f} ms). "
               f"Blue: median and {BAND_PERCENTILES[0]:g}–{BAND_PERCENTILES[2]:g} % band of {held}, "
               "windows opened by their strikes; "
               + ("" if simulated is None else "red dashed: simulated steady cycles. ")
               + ("Dash-dot: cavitation floor −0.09 MPa. " if simulated is not None
                  else "dash-dot: cavitation floor −0.09 MPa. ")
               + "After the paper's Figure 7. " + " ".join(notes))
    return Figure(key, title, caption, fig)


def velocity_overlay(measured, simulated, *, synthetic):
    """Figure 8: reconstructed piston velocity (and position) against the simulator's, aligned at the strike.

    Without ``simulated`` (None) the reconstructed band alone.
    A :class:`LeftOut` (why) if neither side
    has a whole strike-aligned window.

    Parameters
    ----------
    measured : ResultSet
        The measured analysis (:func:`pipeline.report.inputs.load_results`).
    simulated : ResultSet or None
        The simulation; None for a measurement report.
    synthetic : str
        The inputs' synthetic tag drawn in the corner (:func:`pipeline.report.inputs.synthetic_tag`),
        ``""`` for measured data (keyword only).

    Returns
    -------
    Figure or LeftOut
    """
    plt = _pyplot()
    period = _period(measured.summary)
    title = ("Piston velocity: reconstructed against simulated (Figure 8)" if simulated is not None
             else "Piston velocity reconstructed from the pressures (after Figure 8)")
    meas = align(measured.recording, ["v_p", "x_p"], period, strikes=_measured_strikes(measured))
    sim_first = None if simulated is None else steady_start_s(simulated.recording, period)
    sim = None if simulated is None else align(simulated.recording, ["v_p", "x_p"], period, first_s=sim_first)
    why = (None if meas is not None else
           align_problem(measured.recording, ["v_p", "x_p"], period, strikes=_measured_strikes(measured),
                         what="analysis.h5", opening="an accepted cycle"))
    if meas is None and sim is None:
        if simulated is not None:
            why += "; and " + align_problem(simulated.recording, ["v_p", "x_p"], period, first_s=sim_first,
                                            what="the simulation", opening="a steady cycle")
        return LeftOut("velocity", title, why)
    names = [n for n in ("v_p", "x_p")
             if (meas is not None and n in meas.windows) or (sim is not None and n in sim.windows)]
    fig, axes = plt.subplots(len(names), 1, figsize=(9, 2.9 * len(names) + 0.6), sharex=True,
                             squeeze=False)
    units = {"v_p": (1.0, "piston velocity v_p [m/s]"), "x_p": (1e3, "piston position x_p [mm]")}
    for ax, name in zip(axes[:, 0], names):
        scale, ylabel = units[name]
        if meas is not None and name in meas.windows:
            _draw_band(ax, meas, name, scale, "reconstructed")
        if sim is not None and name in sim.windows:
            _draw_simulated(ax, sim, name, scale)
        ax.axhline(0.0, color="0.5", lw=0.5)
        _finish_axes(ax, ylabel)
    axes[-1, 0].set_xlabel("time from strike [ms]")
    fig.suptitle(title, fontsize=10, x=0.01, ha="left")
    _label_synthetic(fig, synthetic)
    fig.tight_layout()
    caption = ("Piston velocity and position reconstructed from P1 and P2 (eqs. 11, 12, 27) over one cycle, "
               "aligned at the strike "
               "(x_p grows in the return direction; the strike is at x_p = 0 with v_p < 0, so the impact "
               "velocity is −v_p just before t = 0 and the rebound velocity v_p just after). Blue: "
               f"median and {BAND_PERCENTILES[0]:g}–{BAND_PERCENTILES[2]:g} % band of "
               + ("the accepted measured cycles" if meas is None else
                  band_cycles_text(meas, _measured_strikes(measured), measured.recording.n_samples, period,
                                   measured.recording.fs))
               + ("" if simulated is None else "; red dashed: the simulator's piston")
               + ". After the paper's Figure 8."
               + ("" if meas is not None else f" Reconstructed velocity not shown: {why}."))
    return Figure("velocity", title, caption, fig)


def timeline(measured, *, synthetic, n_cycles: int = 4):
    """The first few measured cycles as recorded: P1, P2 and the reconstructed v_p (Figure 8's layout).

    Parameters
    ----------
    measured : ResultSet
        The measured analysis (:func:`pipeline.report.inputs.load_results`).
    synthetic : str
        The inputs' synthetic tag drawn in the corner (:func:`pipeline.report.inputs.synthetic_tag`),
        ``""`` for measured data (keyword only).
    n_cycles : int, default 4
        Cycles shown (fewer where the recording or analysed window holds fewer).

    Returns
    -------
    Figure or LeftOut
    """
    plt = _pyplot()
    rec = measured.recording
    strikes = np.sort(rec.events.get("strikes", np.empty(0, dtype=np.int64)))
    period = _period(measured.summary)
    title = "Measured recording: the first cycles with the detected strikes"
    if strikes.size == 0:
        return LeftOut("timeline", title, "analysis.h5 holds no strikes")
    if not np.isfinite(period):
        return LeftOut("timeline", title, "the summary gives no mean period")
    # an analysis of a window (analyse --start/--stop) shows that window only: past its end lie cycles
    # the analysis did not take (the strike after its last one is not detected)
    analysed = measured.summary.get("window") or {}
    first = int(analysed.get("start_sample") or 0)
    last = min(rec.n_samples, int(analysed.get("stop_sample") or rec.n_samples))
    start = max(first, int(strikes[0] - PRE_FRACTION * period * rec.fs))
    window_stop = int(start + (n_cycles + PRE_FRACTION) * period * rec.fs)
    stop = min(last, window_stop)
    t_ms = rec.times(start, stop) * 1e3
    rows = []
    if measured.pressures is not None and measured.pressures.fs == rec.fs:
        rows.append(("pressure [MPa]", [(measured.pressures.get(n, start, stop) * 1e-6, n)
                                        for n in ("P1", "P2")]))
    if "v_p" in rec:
        rows.append(("v_p [m/s]", [(rec.get("v_p", start, stop), "v_p reconstructed")]))
    if not rows:
        return LeftOut("timeline", title, f"no measured pressures ({measured.pressures_note}) and no v_p "
                                          "in analysis.h5")
    fig, axes = plt.subplots(len(rows), 1, figsize=(9, 2.6 * len(rows) + 0.6), sharex=True, squeeze=False)
    colors = {"P1": "#2a9d8f", "P2": "#e76f51", "v_p reconstructed": MEASURED_COLOR}
    shown = strikes[(strikes >= start) & (strikes < stop)]
    # the title counts the cycles the window holds (strike to strike; the last one's closing strike may
    # fall just past the window's end): a short recording holds fewer than n_cycles
    held = max(shown.size - 1, 0)
    if shown.size and stop == window_stop and shown[-1] + 0.95 * period * rec.fs <= stop:
        held += 1
    held = min(n_cycles, held)
    title = ("Measured recording: the first strike" if held == 0 else
             f"Measured recording: the first {'cycle' if held == 1 else f'{held} cycles'}") \
        + " with the detected strikes"
    for ax, (ylabel, traces) in zip(axes[:, 0], rows):
        for values, label in traces:
            ax.plot(t_ms, values, lw=0.8, label=label, color=colors.get(label))
        for s in shown:
            ax.axvline(s / rec.fs * 1e3, color="0.3", lw=0.6, ls=":")
        ax.set_ylabel(ylabel)
        ax.grid(True, lw=0.3, alpha=0.6)
        ax.legend(fontsize=7, loc="upper right", framealpha=0.85)
    axes[-1, 0].set_xlabel("time in the recording [ms]")
    fig.suptitle(title, fontsize=10, x=0.01, ha="left")
    _label_synthetic(fig, synthetic)
    fig.tight_layout()
    from .html import strike_criteria_text

    caption = ("Front- and rear-chamber pressures as recorded and the piston velocity reconstructed from them; "
               f"dotted lines mark the detected strikes (strikes timed: {strike_criteria_text(measured.summary)}). "
               "After the paper's Figure 8.")
    return Figure("timeline", title, caption, fig)


#: cycles.csv column -> (display scale, axis label)
DISTRIBUTIONS = [
    ("impact_velocity_m_s", 1.0, "impact velocity [m/s]"),
    ("impact_energy_j", 1.0, "impact energy [J]"),
    ("period_s", 1e3, "period [ms]"),
    ("rebound_velocity_m_s", 1.0, "rebound velocity [m/s]"),
]


def distributions(measured, simulated, *, synthetic):
    """Per-cycle histograms of the measurement with the measured and (``simulated`` not None) simulated means.

    Parameters
    ----------
    measured : ResultSet
        The measured analysis (:func:`pipeline.report.inputs.load_results`).
    simulated : ResultSet or None
        The simulation; None for a measurement report.
    synthetic : str
        The inputs' synthetic tag drawn in the corner (:func:`pipeline.report.inputs.synthetic_tag`),
        ``""`` for measured data (keyword only).

    Returns
    -------
    Figure or LeftOut
    """
    from matplotlib.ticker import MaxNLocator

    from .table2 import accepted_mask

    plt = _pyplot()
    cycles = measured.cycles
    title = ("Per-cycle distributions of the measurement" if simulated is None
             else "Per-cycle distributions of the measurement, with the simulation's cycles")
    panels = [d for d in DISTRIBUTIONS if cycles is not None and d[0] in cycles]
    if cycles is None:
        return LeftOut("distributions", title, "the measurement's cycles.csv is missing (re-run drillproc analyse)")
    if not panels:
        return LeftOut("distributions", title, "cycles.csv has none of the columns "
                                               + ", ".join(d[0] for d in DISTRIBUTIONS))
    mask = accepted_mask(cycles)
    sim_cycles = None if simulated is None else simulated.cycles
    sim_mask = accepted_mask(sim_cycles) if sim_cycles is not None else None
    ncols = 2
    nrows = (len(panels) + 1) // 2
    fig, axes = plt.subplots(nrows, ncols, figsize=(9, 2.7 * nrows + 0.6), squeeze=False)
    for ax, (column, scale, label) in zip(axes.ravel(), panels):
        values = cycles[column].to_numpy(dtype=float)[mask] * scale
        values = values[np.isfinite(values)]
        if values.size:
            ax.hist(values, bins=min(30, max(5, values.size // 3)), color=MEASURED_COLOR, alpha=0.55,
                    label=f"measured cycles (n = {values.size})")
            ax.axvline(values.mean(), color=MEASURED_COLOR, lw=1.5, label="measured mean")
        if sim_cycles is not None and column in sim_cycles:
            sv = sim_cycles[column].to_numpy(dtype=float)[sim_mask] * scale
            sv = sv[np.isfinite(sv)]
            if sv.size:
                # a rug, not a histogram: the model's steady cycles barely scatter, and a bar of all
                # of them in one bin would flatten the measured histogram
                ax.plot(sv, np.zeros_like(sv), "|", color=SIMULATED_COLOR, markersize=14, mew=1.2,
                        clip_on=False, label=f"simulated cycles (n = {sv.size})")
        stat = None if simulated is None else simulated.summary.get(column)
        if stat is not None and np.isfinite(stat_mean(stat)):
            ax.axvline(stat["mean"] * scale, color=SIMULATED_COLOR, lw=1.5, ls="--", label="simulated mean")
        ax.set_xlabel(label)
        ax.set_ylabel("cycles")
        ax.xaxis.set_major_locator(MaxNLocator(nbins=4))       # narrow spreads: labels ran into each other
        ax.grid(True, lw=0.3, alpha=0.6)
        ax.legend(fontsize=7, framealpha=0.85)
    for ax in axes.ravel()[len(panels):]:
        ax.set_visible(False)
    fig.suptitle(title, fontsize=10, x=0.01, ha="left")
    _label_synthetic(fig, synthetic)
    fig.tight_layout()
    caption = ("Histograms of the accepted measured cycles (cycles.csv); solid line: measured mean"
               + ("." if simulated is None else
                  "; red ticks: the simulation's steady cycles; red dashed: the simulation's mean."))
    return Figure("distributions", title, caption, fig)


#: summary cavitation key -> display label
CAVITATION_KEYS = [
    ("front_ms_per_cycle", "P1 front"),
    ("rear_ms_per_cycle", "P2 rear"),
    ("valve_left_ms_per_cycle", "P3 valve left"),
    ("valve_right_ms_per_cycle", "P4 valve right"),
]


def cavitation(measured, simulated, *, synthetic):
    """Time per cycle at the cavitation floor, per chamber: measured against simulated (bars ± std).

    Without ``simulated`` (None) the measured bars alone.

    Parameters
    ----------
    measured : ResultSet
        The measured analysis (:func:`pipeline.report.inputs.load_results`).
    simulated : ResultSet or None
        The simulation; None for a measurement report.
    synthetic : str
        The inputs' synthetic tag drawn in the corner (:func:`pipeline.report.inputs.synthetic_tag`),
        ``""`` for measured data (keyword only).

    Returns
    -------
    Figure or LeftOut
    """
    plt = _pyplot()
    results = [measured] + ([] if simulated is None else [simulated])
    keys = [(k, label) for k, label in CAVITATION_KEYS if any(k in r.summary["cavitation"] for r in results)]
    title = "Cavitation: time per cycle at the cavitation floor"
    if not keys:
        return LeftOut("cavitation", title, "the summaries record no time at the cavitation floor per chamber")
    fig, ax = plt.subplots(figsize=(9, 4.0))
    x = np.arange(len(keys))
    width = 0.38
    bars = (((-width / 2, measured, MEASURED_COLOR, "measured"), (width / 2, simulated, SIMULATED_COLOR, "simulated"))
            if simulated is not None else ((0.0, measured, MEASURED_COLOR, "measured"),))
    for offset, result, color, label in bars:
        cav = result.summary["cavitation"]
        # a chamber without values has a null mean and std (stats.describe): no bar
        means = [stat_mean(cav.get(k)) for k, _ in keys]
        stds = [np.nan if cav.get(k, {}).get("std") is None else cav[k]["std"] for k, _ in keys]
        ax.bar(x + offset, means, width, yerr=stds, color=color, alpha=0.75, capsize=3, label=label)
    ax.set_xticks(x, [label for _, label in keys])
    threshold = measured.summary["cavitation"]["threshold_pa"]
    # (on two lines: in one the label ran past the axes' height into the title; session 20's review)
    ax.set_ylabel(f"time at the {threshold * 1e-6:.2f} MPa\ngauge floor [ms per cycle]")
    ax.grid(True, axis="y", lw=0.3, alpha=0.6)
    ax.legend(fontsize=8)
    fig.suptitle(title, fontsize=10, x=0.01, ha="left")
    _label_synthetic(fig, synthetic)
    fig.tight_layout()
    caption = ("Mean time per cycle each chamber spends at the cavitation floor "
               f"({threshold * 1e-6:.2f} MPa gauge; measured: within the noise-and-offset band above it, "
               "summary.cavitation.band_pa"
               + ("; simulated: the model's chamber at the floor itself, so a measured chamber held within "
                  "that band counts where the model's may not" if simulated is not None else "")
               + "), error bars ± one standard deviation over cycles.")
    return Figure("cavitation", title, caption, fig)


def build_figures(measured, simulated, *, synthetic: str) -> tuple[list[Figure], list[LeftOut]]:
    """All report figures, in report order, and those that have no data to draw, with the reason.

    ``simulated`` None: the measurement report's figures, the measured curves alone.
    Returns ``(figures, left_out)``: the drawn :class:`Figure` records and a :class:`LeftOut`
    for each figure that has nothing to draw (the report names them in its notes).
    ``synthetic``: the tag every figure carries in its corner (:func:`pipeline.report.inputs.synthetic_tag`
    of the inputs), "" for measured data.

    Parameters
    ----------
    measured : ResultSet
        The measured analysis (:func:`pipeline.report.inputs.load_results`).
    simulated : ResultSet or None
        The simulation; None for a measurement report.
    synthetic : str
        See above (keyword only).

    Returns
    -------
    tuple of (list of Figure, list of LeftOut)
    """
    if simulated is None:
        titles = ("Piston chambers: measured pressures over the cycle (after Figure 7a)",
                  "Valve chambers: measured pressures over the cycle (after Figure 7b)")
    else:
        titles = ("Piston chambers: measured against simulated (Figure 7a)",
                  "Valve chambers: measured against simulated (Figure 7b)")
    figures = [
        pressure_overlay(measured, simulated, ["P1", "P2"], key="pressures_piston", title=titles[0],
                         synthetic=synthetic),
        pressure_overlay(measured, simulated, ["P3", "P4"], key="pressures_valve", title=titles[1],
                         synthetic=synthetic),
        velocity_overlay(measured, simulated, synthetic=synthetic),
        timeline(measured, synthetic=synthetic),
        distributions(measured, simulated, synthetic=synthetic),
        cavitation(measured, simulated, synthetic=synthetic),
    ]
    return ([f for f in figures if isinstance(f, Figure)], [f for f in figures if isinstance(f, LeftOut)])
