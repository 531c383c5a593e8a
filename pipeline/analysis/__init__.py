"""``drillproc analyse``: strikes, piston velocity, impact energy, frequency and power.

:func:`analyse` runs the whole analysis of one :class:`~pipeline.Recording` and
returns an :class:`AnalysisResult`; :meth:`AnalysisResult.write` writes the
output directory atomically. The numerics live in plain array functions:
:func:`~pipeline.analysis.strikes.detect_strikes` and
:func:`~pipeline.analysis.velocity.reconstruct_velocity`.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.ndimage import maximum_filter1d

from .._commit import source_commit
from .._words import count
from .._output import atomic_dir, check_output, write_csv_table
from .._resources import validate
from ..errors import (WORDS, AnalysisError, ArgumentError, ChannelError, DrillprocWarning, ParameterError,
                      caller_stacklevel, check_path, cli_text, reissue, worded)
from ..params import implausible_scale, parameter_files, parse_assignment, units_of
from ..recording import (ChannelInfo, Recording, file_sha256, history_entry, now_iso, _jsonable,
                         WHOLE_WINDOW_SAMPLES)
from .metrics import (TRANSIENT_MIN_CYCLES, CAVITATION_BAND_MAX_PA, CAVITATION_NOISE_K, CAVITATION_OFFSET_PA, CAVITATION_PA, CHAMBERS, CLIP_MIN_RUN, VACUUM_PA, VALVE_SWING_MIN_REL,
                      OUTLIER_MIN_REL, OUTLIER_PERIOD_REL, OUTLIER_TIMING_S, TRANSIENT_K, TRANSIENT_MATERIAL, TRANSIENT_MATERIAL_MIN_REL,
                      HELD_MIN_RUN, FloorTime, HeldScan, TopRail, flat_runs, floor_plateau, high_level, impact_energy,
                      interior_outliers, level_shift, linear_trend, off_level, segment_extrema, transient_runs,
                      SHIFT_K, SHIFT_MIN_REL, SHIFT_MIN_SEGMENT, HUM_MIN_PA, line_amplitudes, two_level_split)
from ..stats import describe, standard_error
from .strikes import (AUDITED_MIN_FS, HINGE_HALF_WINDOW_S, P1_KINK, P1_KINK_MIN_FS, P2_ONSET, PERIOD_RANGE_S,
                      StrikeDetection, detect_strikes, hinge_jumps, joint_kink, kink_scores, noise_std,
                      remove_outliers)
from .velocity import (PistonModel, VelocityResult, Workspace, interior_lows, interior_turns,
                       reconstruct_velocity)

logger = logging.getLogger("drillproc")

__all__ = ["AnalysisResult", "PistonModel", "StrikeDetection", "VelocityResult", "analyse",
           "detect_strikes", "reconstruct_velocity", "SENSITIVITY"]

#: Parameter perturbations for the sensitivity of the mean impact velocity, each taken as one
#: standard uncertainty: (name, PistonModel.scaled factor name or "timing", relative size, text).
SENSITIVITY = [
    ("m_p", "m_p", 0.01, "±1 % (piston mass: manufacturing and wear)"),
    ("A1", "A1", 0.01, "±1 % (front area: diameter tolerance ±0.05 mm, sensor gain ±0.5 %)"),
    ("A2", "A2", 0.01, "±1 % (rear area: diameter tolerance ±0.05 mm, sensor gain ±0.5 %)"),
    ("K_p", "K_p", 0.5, "±50 % (viscous friction: oil viscosity with temperature, fit clearances)"),
    ("seal_friction", "seal", 0.5, "±50 % (seal friction coefficient f and O-ring term)"),
    ("strike_timing", "timing", 1, "±1 sample (strike onset resolution of the detector)"),
    ("P1_offset", "offset_p1", 5.0e4, "±0.05 MPa (P1 sensor zero offset: ~0.1 % of a 50 MPa range)"),
    ("P2_offset", "offset_p2", 5.0e4, "±0.05 MPa (P2 sensor zero offset: ~0.1 % of a 50 MPa range)"),
    ("P2_skew", "skew_p2", 10.0e-6, "±10 µs (P2 delayed against P1: transducers, tap passages, cabling, filters)"),
]
SENSITIVITY_MAX_CYCLES = 50
# The inter-channel skew term (P2_skew, s). A SCADAS frame samples all its channels on one clock, and
# its decimation filters are linear-phase and identical for channels set to the same rate and
# bandwidth, so the acquisition's own skew is far below a sample: Siemens states ±0.2° at 20 kHz
# (28 ns) between channels of two separate SCADAS XS frames synchronised by IEEE 1588 (KB000032106);
# no figure for channels of one frame was found, which can only be better. What differs between P1 and
# P2 is outside it: the transducers (a 100 kHz-bandwidth sensor delays by ~1.6 µs, 1/(2π·100 kHz);
# two sensors or a mixed analogue filter setting differ by about that), the cables (ns) and the
# tap passages from chamber to diaphragm (oil, c ≈ √(K_e/ρ) ≈ 1.4 km/s: 7 µs per cm of length
# difference). ±10 µs (2 samples at 204.8 kHz) bounds these with room; a P2 channel set to a
# different anti-alias filter or rate than P1 is a setup error beyond it (50 µs moves the bundled
# sample's mean impact velocity by +0.44 %). Strikes timed from the P2 onset move with P2, strikes
# timed from P1's kink stay (:func:`_skewed_cycles`).

#: Lowest sample rate at which strikes timed from the P2 onset are trusted, Hz. Measured on a
#: constructed recording (16 cycles, ±5 % variation, P2 above the floor at every strike: P2 onset
#: criterion throughout) down-sampled with resample_poly: mean per-cycle impact-velocity error
#: −0.00 / +0.02 / +0.06 / +0.15 / +0.20 / +0.86 / +4.3 % at 204.8 / 102.4 / 51.2 / 38.4 / 32 / 25.6
#: / 12.8 kHz (strikes up to 5 / 20 / 29 / 31 / 566 / 410 µs early). The uncertainty budget's
#: ±1-sample timing term is ~0.07 % × 204.8 kHz / fs (0.45 % at 32 kHz, 0.56 % at 25.6 kHz): down to
#: 32 kHz the bias stays within it, at 25.6 kHz it exceeds it (one cycle +6.1 %).
P2_ONSET_MIN_FS = 3.2e4

#: P1's lowest flat stretch is taken for the front chamber's cavitation floor (and judged for a zero
#: offset) when it lies within this fraction of the way from the floor to the return pressure
#: P_out: nearer the floor than a vented chamber's level. 0.66 MPa at the default P_out (1.237 MPa).
P1_FLOOR_TOLERANCE = 0.5

#: Accepted cycle periods relative to the median period.
PERIOD_LIMITS = (0.5, 1.5)

#: Plausibility of the pressure levels (:func:`_check_levels`): the high levels of P1 and P2 (both
#: the supply pressure, within ±10 % on every validated case) may differ by at most this factor,
#: and their mean may differ from the parameter file's supply pressure P_in by at most this one.
LEVEL_RATIO_MAX = 2.0
SUPPLY_RATIO_MAX = 2.5

#: Supply levels no hydraulic percussion unit runs at, Pa: drills are rated for about 10-25 MPa
#: (Table 1: 20 MPa; collaring at about half of it) and their accumulators are precharged to 8-9 MPa
#: (model-notes), so a P1/P2 high level below 4 MPa or above 60 MPa (the top of the usual 0-50/60 MPa
#: transducers) is a unit mix-up: a 20 MPa supply in bar labelled MPa reads 200 MPa, in MPa labelled
#: bar 2 MPa. :func:`_check_levels` refuses such a level when it is also more than
#: :data:`SUPPLY_RATIO_MAX` from the parameter file's ``P_in``; a rig that really runs there passes once
#: ``P_in`` says so.
PLAUSIBLE_SUPPLY_PA = (4.0e6, 60.0e6)

#: A chamber pressure whose sign is inverted (:func:`_check_signs`): its 1st percentile lies below
#: SIGN_LOW_PA, ten times absolute vacuum and far beyond any sensor zero offset (the offsets the
#: floor checks warn of are tenths of a MPa), while its 99th percentile stays below SIGN_HIGH_PA,
#: though every piston and valve chamber of a striking drill reaches the supply pressure (MPa to
#: tens of MPa) in every cycle; and the channel swings by more than SIGN_HIGH_PA (not a dead channel).
SIGN_LOW_PA = -1.0e6
SIGN_HIGH_PA = 1.0e6

#: Data shorter than this, s (two periods at the paper's 42 Hz), in which no strike is found while P2
#: swings, are called too short for the detector even where it found a period: that period is then
#: the spacing of the bumps after a strike, not the drill's.
SHORT_RECORDING_S = 0.05
#: ... and data at least this long, s (three cycles at 40 Hz, what the messages ask for), whose cycles
#: lack a chamber's swing are not called too short: a channel or the sample rate is wrong.
LONG_ENOUGH_S = 0.1

#: A chamber leaves its high state in every cycle (P1 in the forward stroke, P2 in the return
#: stroke) for its low state, the return pressure P_out or the cavitation floor (:func:`_check_cycle`).
#: Data whose 1st percentile of a chamber lies above this fraction of that chamber's high level (or
#: twice P_out / P_in, if more) never show that low state: less than a whole cycle. (Bundled sample:
#: −0.006 for P1, −0.02 for P2; a 10 ms window inside P2's high phase: 0.38 and 0.67.)
CYCLE_LOW_FRACTION = 0.25

#: Pressure-unit mix-ups: (unit of the values, unit they were labelled with, factor of the error).
UNIT_MIXUPS = [("bar", "MPa", 10.0), ("kPa", "bar", 100.0), ("kPa", "MPa", 1000.0), ("psi", "bar", 14.5038),
               ("psi", "MPa", 145.038), ("kPa", "psi", 6.89476), ("Pa", "kPa", 1000.0)]


def _warn(notices: list, message, stacklevel: int = 3) -> None:
    """Issue ``message`` as a DrillprocWarning and keep it for ``summary.warnings``.

    The report shows these to the reader of the results, who never sees the console of
    ``drillproc analyse``. The warning names the first caller outside drillproc
    (:func:`pipeline.errors.caller_stacklevel`; ``stacklevel`` is no longer used). ``message`` is the text, or
    ``build(words)`` (:func:`pipeline.errors.worded`) for one that says what to pass: the warning is then in the
    library's words (``window=``, ``params=``), the CLI prints it in its own (``--start``, ``--set``), and
    ``summary.warnings`` keeps the CLI's, so that a summary.json reads the same whichever interface wrote it
    (as ``provenance.warnings`` does for the readers' warnings).
    """
    warning = worded(DrillprocWarning, message) if callable(message) else DrillprocWarning(message)
    notices.append(cli_text(warning))
    warnings.warn(warning, stacklevel=caller_stacklevel())


def _cli_or(w: dict, cli: str, api: str) -> str:
    """``cli`` in the command line's words (``w`` is ``WORDS["cli"]``), else ``api``: for advice whose two
    wordings differ in more than an option's name."""
    return cli if w is WORDS["cli"] else api


@dataclass
class AnalysisResult:
    """Everything :func:`analyse` found.

    Attributes
    ----------
    summary : dict
        ``summary.json`` content (schemas/summary.schema.json, kind "analysis"): means with their
        95 % intervals (``summary["impact_velocity_m_s"]["mean"]``), counts, cavitation, clipping,
        ``warnings`` (as the CLI prints them), parameters and history; units in the keys.
    cycles : pandas.DataFrame
        One row per analysed (accepted) cycle; units in the column names (``impact_energy_j``,
        ``start_time_s``: s from the recording's first sample).
    velocity, displacement : ndarray, shape (n_samples,)
        Reconstructed ẋ_p [m/s] and x_p [m] aligned with the recording (NaN outside
        accepted cycles); their time axis is ``np.arange(n_samples) / fs``, s.
    strikes : ndarray of int
        Strike sample indices found in P2 (times: ``strikes / fs``, s).
    rejected : list of dict
        Rejected cycles and detector candidates with their reasons.
    detection : StrikeDetection
        The detector's output and its thresholds (:func:`~pipeline.analysis.strikes.detect_strikes`).
    fs : float
        Sample rate, Hz.
    synthetic : bool
        The recording was simulated or constructed (figures and tables say so).
    source_header, source_provenance : dict
        The analysed recording's header and provenance, kept for ``analysis.h5``.
    excerpt : dict
        The first few analysed cycles for ``velocity.png``: ``t`` (s), ``P1``, ``P2`` (Pa), ``v_p``
        (m/s), ``strikes_s`` (s).
    """

    summary: dict
    cycles: object
    velocity: np.ndarray
    displacement: np.ndarray
    strikes: np.ndarray
    rejected: list
    detection: StrikeDetection
    fs: float
    synthetic: bool = False
    source_header: dict = field(default_factory=dict)
    source_provenance: dict = field(default_factory=dict)
    excerpt: dict = field(default_factory=dict)

    def __repr__(self) -> str:
        s = self.summary
        v = s.get("impact_velocity_m_s") or {}
        e = s.get("impact_energy_j") or {}
        f = s.get("impact_frequency_hz")
        figures = "".join([f"; impact velocity {v['mean']:.4g} m/s" if v.get("mean") is not None else "",
                           f", energy {e['mean']:.4g} J" if e.get("mean") is not None else "",
                           f", {f:.4g} Hz" if isinstance(f, (int, float)) else ""])
        window = s.get("window")
        part = f" in {window['start_s']:.6g}-{window['stop_s']:.6g} s" if window else ""
        # (counted in the singular for one: '1 warnings' before, session 23's API audit)
        return (f"<AnalysisResult{' SYNTHETIC' if self.synthetic else ''}: {count(s.get('n_cycles'), 'cycle')} "
                f"({s.get('n_cycles_rejected')} rejected) from {count(s.get('n_strikes'), 'strike')}{part}{figures}; "
                f"{count(len(s.get('warnings') or []), 'warning')}; source {s.get('source', {}).get('file')}>")

    def to_recording(self) -> Recording:
        """The reconstructed traces as a canonical Recording (what ``analysis.h5`` holds).

        Returns
        -------
        Recording
            Channels ``v_p`` (m/s) and ``x_p`` (m) at :attr:`fs`, events ``strikes``, in memory.
        """
        info = [ChannelInfo("v_p", "m/s", description="piston velocity reconstructed from P1, P2 (eq. 11, 27)"),
                ChannelInfo("x_p", "m", description="piston displacement from the strike position")]
        prov = {"derived_from": self.summary["source"], "by": "drillproc analyse"}
        return Recording({"v_p": self.velocity, "x_p": self.displacement}, self.fs, info,
                         header=self.source_header, provenance=prov, history=self.summary["history"],
                         synthetic=self.synthetic, events={"strikes": self.strikes})

    def write(self, out_dir, force: bool = False, figures: bool = True, *, _worker=None) -> Path:
        """Write summary.json, cycles.csv, analysis.h5 and the figures into ``out_dir`` atomically.

        Builds everything in a temporary directory beside it and renames it into place only on
        success.

        Parameters
        ----------
        out_dir : str or Path
            Directory to create; refused (:class:`~pipeline.errors.OutputExistsError`) if it
            exists, unless ``force``, and always if it is or holds the analysed recording.
        force : bool
            Replace an existing ``out_dir``.
        figures : bool
            Also draw ``velocity.png`` and ``distributions.png``.

        Returns
        -------
        Path
            ``out_dir``.

        Notes
        -----
        ``_worker`` (the command line's): a :class:`pipeline._analysis_figures.FigureWorker` that draws the
        figures while this writes the rest; if it does not, they are drawn here.
        """
        check_path(out_dir, "AnalysisResult.write", "out_dir", "a directory name")
        validate(self.summary, "summary", what="summary.json")
        out_dir = Path(out_dir)
        check_output(out_dir, force, inputs=(self.summary["source"].get("file"),), directory=True)
        with atomic_dir(out_dir, force=force) as tmp:
            if figures:
                from .._analysis_figures import draw, figure_data

                data = figure_data(self)
                drawing = _worker is not None and _worker.submit(data, tmp)    # meanwhile, the rest
            with open(tmp / "summary.json", "w", encoding="utf-8") as fh:
                json.dump(self.summary, fh, indent=2)
                fh.write("\n")
            write_csv_table(self.cycles, tmp / "cycles.csv", synthetic=self.synthetic, float_format="%.9g")
            self.to_recording().write(tmp / "analysis.h5")
            if figures:
                if drawing and _worker.wait():
                    logger.debug("analyse: figures drawn by the helper process")
                else:
                    draw(data, tmp)
        logger.info("analyse: wrote %s", out_dir)
        return out_dir


def _source_path(rec: Recording, source_path):
    """``source_path``, else the file of an open canonical recording, else None (in memory)."""
    if source_path is None and getattr(rec, "_h5file", None) is not None:
        return rec._h5file.filename
    return source_path


def _source_info(rec: Recording, source_path):
    """``summary.source`` without its sha256, and a future computing the sha256 (or None).

    The checksum runs in a thread while the analysis works: hashlib releases the GIL on large
    updates, so reading and hashing the source costs almost no wall time.
    """
    source_path = _source_path(rec, source_path)
    # each channel's unit as analysed and as the source gave it (bar, say), and its source label: the summary
    # kept neither, only recording.h5 did (session 25's output audit)
    channels = [{"name": ch.name, "unit": ch.unit, "original_unit": ch.original_unit, "source_name": ch.source_name}
                for ch in rec.info.values()]
    if source_path is None:
        return {"file": "<in-memory recording>", "sha256": None, "channels": channels,
                "original_source": _jsonable(rec.provenance)}, None
    from concurrent.futures import ThreadPoolExecutor

    path = Path(source_path).resolve()
    pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="drillproc-sha256")
    future = pool.submit(file_sha256, path)
    pool.shutdown(wait=False)
    return {"file": str(path), "sha256": None, "channels": channels,
            "original_source": _jsonable(rec.provenance)}, future


def _clean(x: np.ndarray, overwrite: bool = False) -> tuple[np.ndarray, int]:
    lo, hi = np.percentile(x[:: max(1, x.size // 2_000_000)], [5, 95])
    return remove_outliers(x, noise_std(x), floor=0.02 * float(hi - lo), overwrite=overwrite)


#: Samples of each pressure channel compared first (:func:`_check_duplicate_channels`); only pairs that agree
#: there are compared whole
DUPLICATE_PREFIX_SAMPLES = 4096


def _check_duplicate_channels(rec: Recording, where: str, notices: list) -> None:
    """Refuse a recording in which P1 or P2 holds the same samples as another chamber channel.

    One sensor's column mapped twice (or an export that copied a column) is not a pair of chambers: with
    P2's signal also as P1, eq. 11 integrated its own rear chamber against itself and gave 4.66 m/s for
    10.43 m/s strikes with only a weak-kink warning, and named "P1 and P4 probably swapped" (session 25's
    bad-input audit). Bit-identical samples (NaN matching NaN) are the test: two real sensors never agree
    to the last bit over 4096 samples. P3 equal to P4 is warned of (the analysis only checks with them).
    """
    names = [ch for ch in ("P1", "P2", "P3", "P4") if ch in rec]
    n = min(DUPLICATE_PREFIX_SAMPLES, rec.n_samples)
    heads = {ch: np.asarray(rec.get(ch, 0, n), dtype=np.float64) for ch in names}
    same = []
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            if np.array_equal(heads[a], heads[b], equal_nan=True) and np.array_equal(
                    np.asarray(rec.get(a), dtype=np.float64), np.asarray(rec.get(b), dtype=np.float64),
                    equal_nan=True):
                same.append((a, b))
    if not same:
        return
    said = ", ".join(f"{a} and {b}" for a, b in same)
    if any("P1" in pair or "P2" in pair for pair in same):
        raise worded(ChannelError, lambda w: f"'{where}': {said} hold the same samples, bit for bit: one sensor's "
                     "column is mapped to two chambers (or the export copied a column), and the piston's equation "
                     "of motion needs the front and rear chambers' own pressures. Check the mapping with drillproc "
                     f"info and re-ingest with {w['given']('channel_map', same[0][0], '<source name>')}. No results "
                     "were written.")
    _warn(notices, lambda w: f"{where}: {said} hold the same samples, bit for bit: one valve chamber's column is "
                             "mapped twice (or the export copied a column), so the valve checks that use them say "
                             "nothing. Check the mapping with drillproc info and re-ingest with "
                             f"{w['given']('channel_map', same[0][1], '<source name>')}.")


#: P1 and P2 correlated above this are one sensor's signal twice (two inputs wired to one sensor, or one
#: column in two units), not the two chambers, whose high pressure alternates: over 84 what-if points of the
#: simulator (seeds 1 and 5) their correlation is −0.94 to −0.38
CHAMBERS_CORRELATION_MAX = 0.9


def _check_chambers_move_apart(p1: np.ndarray, p2: np.ndarray, where: str) -> None:
    """Refuse P1 and P2 that rise and fall together (:data:`CHAMBERS_CORRELATION_MAX`; every 8th sample)."""
    a, b = p1[::8], p2[::8]
    ok = np.isfinite(a) & np.isfinite(b)
    if np.count_nonzero(ok) < 16 or np.std(a[ok]) == 0 or np.std(b[ok]) == 0:
        return                      # a flat channel has its own message
    r = float(np.corrcoef(a[ok], b[ok])[0, 1])
    if r > CHAMBERS_CORRELATION_MAX:
        raise worded(ChannelError, lambda w: f"'{where}': P1 and P2 rise and fall together (correlation {r:.4f}), "
                     "while the front and rear chambers take the high pressure in turn (simulator: −0.94 to "
                     "−0.38): they hold one sensor's signal twice (two inputs wired to one sensor, or one column "
                     "mapped twice). Check the wiring and the mapping with drillproc info and re-ingest with "
                     f"{w['given']('channel_map', 'P1', '<source name>')}. No results were written.")


def _read(rec: Recording, name: str) -> tuple[np.ndarray, bool]:
    """Channel ``name`` as float64 and whether the array is a private copy (read from disk or
    converted) that may be cleaned in place; an in-memory channel comes back as a view."""
    x = rec.get(name)
    return x, bool(x.flags.owndata)


def _reason_summary(reasons) -> str:
    """Rejection reasons grouped by their wording (numbers aside): the first of each with its count."""
    from .._words import mask_numbers

    groups = {}
    for r in reasons:     # "P1 holds one reading" and "P2 holds one reading" are two kinds
        groups.setdefault(mask_numbers(r, "#"), []).append(str(r))
    return "; ".join(f"{g[0]} ({'first of ' if len(set(g)) > 1 else ''}{len(g)} cycle{'s' if len(g) > 1 else ''})"
                     for g in sorted(groups.values(), key=len, reverse=True))


#: The units a pressure export is written in, for :func:`_unit_hint`'s reading of a channel's own label
HINT_UNITS = ("Pa", "kPa", "MPa", "bar", "mbar", "psi")
LOG_1_2 = math.log(1.2)


def _unit_match(factor: float, labelled: str | None = None) -> str | None:
    """'values in bar labelled MPa' when ``factor`` (too large by, within 20 %) is a unit mix-up, else None.

    ``labelled`` is the unit the source gave the channel (its ``original_unit``): the values are then in the
    unit of :data:`HINT_UNITS` that makes the factor (bar values labelled mbar were "values in MPa labelled kPa"
    by the table :data:`UNIT_MIXUPS`, which is used for a channel without a known pressure label).
    """
    from ..units import PRESSURE_UNITS

    if not (np.isfinite(factor) and factor > 0):
        return None
    if labelled in PRESSURE_UNITS and labelled in HINT_UNITS:
        for unit in HINT_UNITS:
            if unit != labelled and abs(np.log(factor * PRESSURE_UNITS[unit] / PRESSURE_UNITS[labelled])) < LOG_1_2:
                return f"values in {unit} labelled {labelled}"
        return None
    for values, label, f in UNIT_MIXUPS:
        for ff, a, b in ((f, values, label), (1.0 / f, label, values)):
            if abs(np.log(factor / ff)) < LOG_1_2:
                return f"values in {a} labelled {b}"
    return None


def _unit_hint(factor: float, labelled: str | None = None) -> str:
    """' (values in bar labelled MPa: 10x)' when ``factor`` (too large by) matches a unit mix-up
    (:func:`_unit_match`), else ' (10x)'."""
    match = _unit_match(factor, labelled)
    return f" ({match}: {factor:.3g}x)" if match else f" ({factor:.3g}x)"


def _percentiles(x: np.ndarray, q, max_samples: int = 250_000) -> np.ndarray:
    """Percentiles ``q`` of the finite samples of ``x`` (every k-th sample of a long channel), Pa."""
    y = np.asarray(x[:: max(1, x.size // max_samples)], dtype=np.float64)
    y = y[np.isfinite(y)]
    return np.percentile(y, q) if y.size else np.full(len(q), np.nan)


def _check_signs(channels: dict, supply_pa: float, where: str) -> None:
    """Refuse chamber pressures whose sign is inverted (a sensor wired or scaled negative).

    ``channels`` maps a channel name to its ``(1st, 99th)`` percentiles (:func:`_percentiles`), Pa. A
    chamber never reads below absolute vacuum (−0.101 MPa gauge) but for a zero offset, and every
    chamber of a striking drill rises to the supply pressure in every cycle: a channel reading below
    :data:`SIGN_LOW_PA` that never rises above :data:`SIGN_HIGH_PA` is the negated pressure. Eq. 11
    would turn its force around; the strikes, the cycles and every check after this one would be
    judged on a mirror image (the cycles then fail eq. 27, which reads like swapped channels).
    """
    bad = []
    for ch, x in channels.items():
        lo, hi = (float(v) for v in x)
        if lo < SIGN_LOW_PA and hi < SIGN_HIGH_PA and hi - lo > SIGN_HIGH_PA:
            bad.append(f"{ch} reads down to {lo / 1e6:.3g} MPa gauge and never above {hi / 1e6:+.2g} MPa "
                       "(1st and 99th percentiles)")
    if not bad:
        return
    names = [b.split()[0] for b in bad]
    one = len(bad) == 1
    raise AnalysisError(f"'{where}': {'; '.join(bad)}: far below absolute vacuum ({VACUUM_PA / 1e6:.3f} MPa "
                        f"gauge), which no chamber reaches, while a chamber of a striking drill rises to the supply "
                        f"pressure (P_in = {supply_pa / 1e6:.3g} MPa) in every cycle: {'its' if one else 'their'} "
                        f"sign is probably inverted (a sensor wired or scaled negative). drillproc ingest cannot "
                        f"flip a sign: correct the sign of {' and '.join(names)} in the acquisition or the export "
                        "and re-ingest. No results were written.")


#: A chamber reading this far below absolute vacuum (or 6 noise SDs, if more) in a cycle is no zero
#: offset the floor checks judge, Pa
FAR_BELOW_VACUUM_PA = 1.0e6


def _check_far_below_vacuum(ch: str, cycle_min_pa, noise_pa: float, where: str, notices: list) -> None:
    """Warn of a chamber that reads far below absolute vacuum in its cycles' lowest readings.

    No chamber holds less than vacuum (−0.101 MPa gauge). The floor checks judge a flat plateau near
    it (a zero offset of tenths of a MPa); a channel that dips to −10 or −30 MPa in its cycles
    (isolated outliers already replaced) has a wrong zero or gain, or is no chamber pressure, and
    eq. 11 takes its force as read: constructed P1 traces down to −34 MPa gauge were analysed
    without a word. ``cycle_min_pa`` holds each analysed cycle's minimum.
    """
    m = np.asarray(cycle_min_pa, dtype=float)
    m = m[np.isfinite(m)]
    limit = VACUUM_PA - max(FAR_BELOW_VACUUM_PA, 6.0 * float(noise_pa))
    n = int(np.count_nonzero(m < limit))
    if n == 0:
        return
    _warn(notices, f"{where}: {ch} reads down to {float(m.min()) / 1e6:.3g} MPa gauge in {n} of {m.size} cycles, far "
                   f"below absolute vacuum ({VACUUM_PA / 1e6:.3f} MPa gauge), which no chamber reaches: its zero or "
                   "gain is probably wrong, or it is not a chamber pressure, and eq. 11 takes its force as read. "
                   "Check the sensor and its scaling (drillproc info).", stacklevel=4)


def _check_cycle(p1: np.ndarray, p2: np.ndarray, n_strikes: int, duration_s: float, p_out: float,
                 supply_pa: float, where: str, labels: dict | None = None) -> None:
    """Refuse data in which P1 or P2 stays in one state: less than a whole cycle, or a flat channel.

    Each piston chamber drops from the supply pressure to its low state (the return pressure or the
    cavitation floor) in every cycle, so the 1st percentile of a chamber over a whole cycle lies near
    that low state, a small fraction of its high level (:data:`CYCLE_LOW_FRACTION`). A window
    inside one phase of the cycle shows one chamber high throughout and the other low throughout;
    the detector may then take ripple for strikes, and the level check (:func:`_check_levels`) would
    call the low chamber's ripple a unit mix-up. Ratios of one channel's own levels: a unit mix-up
    does not change them. P1 and P2 both within the flat band, but high at a unit mix-up's factor below the
    supply (``labels``: their units in the source), are values in a larger unit than their label.
    """
    from .strikes import FLAT_CHANNEL_PA

    labels = labels or {}
    spans = {ch: _percentiles(x, [1, 99]) for ch, x in (("P1", p1), ("P2", p2))}
    flat = all(hi - lo <= FLAT_CHANNEL_PA for lo, hi in spans.values())
    highs = [high_level(p1), high_level(p2)] if flat else []
    if flat and n_strikes >= 2 and all(np.isfinite(h) and h > 0 for h in highs):
        # bar values labelled Pa (185 "Pa") were "P1 is flat ... check the P1 sensor", with 9 strikes found in P2
        # at the same scale (session 25's bad-input audit)
        factor = float(np.sqrt(highs[0] * highs[1])) / supply_pa
        both = labels.get("P1") if labels.get("P1") == labels.get("P2") else None
        match = _unit_match(factor, both)
        if match:
            raise worded(AnalysisError, lambda w: f"'{where}': P1 and P2 swing like chamber pressures ({n_strikes} "
                         f"strikes found in P2) but reach only {highs[0]:.4g} and {highs[1]:.4g} Pa, {factor:.3g}x "
                         f"the supply pressure P_in = {supply_pa / 1e6:.3g} MPa: the pressures are probably in the "
                         f"wrong unit ({match}). Check them with drillproc info and re-ingest with "
                         f"{w['given']('units', 'P1', '<unit>')} (and P2-P4). No results were written.")
    for ch, x in (("P1", p1), ("P2", p2)):
        # a constant P1 over a 0.19 s recording with 8 strikes was called "less than a whole cycle ...
        # too short to show a period twice" (session 22's audit): the channel is dead, not the data short
        lo, hi = spans[ch]
        if hi - lo <= FLAT_CHANNEL_PA:
            raise worded(AnalysisError, lambda w: f"'{where}': {ch} is flat: it holds {0.5 * (lo + hi) / 1e6:.3g} MPa "
                         f"(1st-99th percentiles within {FLAT_CHANNEL_PA / 1e6:g} MPa) over the {duration_s:.4g} s "
                         "analysed, while a piston chamber swings between its low state and the supply "
                         f"pressure in every cycle ({n_strikes} strikes were found in P2), so it is not a "
                         f"working chamber pressure sensor: check the {ch} sensor and its mapping (drillproc "
                         f"info; re-ingest with {w['given']('channel_map', ch, '<source name>')}). No results were "
                         "written.")
    limit = max(CYCLE_LOW_FRACTION, 2.0 * p_out / supply_pa) if supply_pa > 0 else CYCLE_LOW_FRACTION
    stuck = []
    for ch, x in (("P1", p1), ("P2", p2)):
        h = high_level(x)
        lo, hi = _percentiles(x, [1, 99])
        if np.isfinite(h) and h > 0 and lo > limit * h:
            stuck.append(f"{ch} stays between {lo / 1e6:.3g} and {hi / 1e6:.3g} MPa (1st-99th percentiles)")
    if not stuck:
        return
    raise worded(AnalysisError, lambda w: f"'{where}': over the {duration_s:.4g} s analysed {' and '.join(stuck)}, a "
                 "narrow band instead of a swing between its low state (the return pressure or the cavitation floor) "
                 "and the supply pressure, which each piston chamber makes in every cycle: the data hold less "
                 f"than a whole cycle, so the {n_strikes} strikes found are spurious. The recording (or "
                 "window) is too short to show a period twice: analyse at least three cycles (0.1 s at "
                 "40 Hz). (A channel that stays in a narrow band over a long recording is not a piston "
                 f"chamber's pressure: check with drillproc info and re-ingest with {w['given']('channel_map')}.) No "
                 "results were written.")


#: A strike within this time of a missing P1 or P2 sample cannot be timed, s: the rebound spike, the
#: P2 onset and P1's kink are looked for up to ~0.9 ms before and 0.45 ms after it
GAP_STRIKE_S = 1.0e-3


def _gap_strike_reasons(p1: np.ndarray, p2: np.ndarray, strikes: np.ndarray, fs: float, t0: float) -> dict:
    """Cycles that begin or end at a strike found next to missing samples, with the reason.

    The detector bridges a gap by a straight line, so a strike found at a gap's edge is the edge, not
    the strike (a gap from 50 samples before a strike gave one at the gap's start, and the cycle ending
    there, which holds no missing sample, was accepted +0.6 % off with a short period). Both cycles of
    such a strike are rejected; cycles that contain missing samples are rejected by the reconstruction.
    """
    bad = ~(np.isfinite(p1) & np.isfinite(p2))
    if not bad.any() or strikes.size < 2:
        return {}
    w = max(1, int(round(GAP_STRIKE_S * fs)))
    near = np.concatenate([[0], np.cumsum(bad)])                # near[j]: missing samples before j
    lo, hi = np.clip(strikes - w, 0, bad.size), np.clip(strikes + w + 1, 0, bad.size)
    out = {}
    for k in np.flatnonzero(near[hi] - near[lo] > 0):
        why = (f"its strike at {t0 + strikes[k] / fs:.6f} s lies within {GAP_STRIKE_S * 1e3:g} ms of missing P1 or "
               "P2 samples, so it cannot be timed")
        for ci in (k - 1, k):
            if 0 <= ci < strikes.size - 1:
                out.setdefault(ci, why)
    return out


def _check_cycle_swings(p1: np.ndarray, p2: np.ndarray, strikes: np.ndarray, fs: float, p_out: float,
                        supply_pa: float, where: str) -> None:
    """Refuse strikes that are not one per cycle: most cycles between them lack a chamber's swing.

    Each piston chamber goes from its low state (below :data:`CYCLE_LOW_FRACTION` of its high level,
    or twice P_out / P_in) to its high state (above half of it) within every cycle (bundled sample,
    simulator, constructed recordings: P1's and P2's lowest reading in a cycle is −0.5 to +0.02 of
    the high level, the highest 0.98-1.6). Data shorter than two periods give the detector no period
    to find: it takes the 2-4 ms spacing of a strike's rebound spike and the bumps after it for the
    period and times strikes on them, between which P1 stays high (0.38-0.68 of its high level on
    the bundled sample's 1-2 cycle windows). The cycles then failed eq. 27, and the message called the
    channels swapped or the parameter file wrong; a half-cycle window's single spurious cycle was even
    analysed. A doubled strike in a long recording lacks the swing in one cycle of many, which the
    period limits reject: only a majority of such cycles is refused here.
    """
    if strikes.size < 2:
        return
    limit = max(CYCLE_LOW_FRACTION, 2.0 * p_out / supply_pa) if supply_pa > 0 else CYCLE_LOW_FRACTION
    seg = strikes[:-1]
    m = seg.size
    lacking = np.zeros(m, dtype=bool)
    what = []
    for ch, x in (("P1", p1), ("P2", p2)):
        h = high_level(x)
        if not (np.isfinite(h) and h > 0):
            return
        y = x[:strikes[-1]]
        lows = np.fmin.reduceat(y, seg) / h
        highs = np.fmax.reduceat(y, seg) / h
        no_low, no_high = lows > limit, highs < 0.5
        lacking |= no_low | no_high
        if no_low.any():
            what.append(f"{ch} does not drop to its low state in {int(no_low.sum())} of them (lowest reading "
                        f"{float(np.nanmin(lows)):.2f} of its high level {h / 1e6:.3g} MPa; a cycle goes below {limit:.2f})")
        if no_high.any():
            what.append(f"{ch} does not rise to its high state in {int(no_high.sum())} of them (highest reading "
                        f"{float(np.nanmax(highs)):.2f} of its high level {h / 1e6:.3g} MPa; a cycle goes above 0.5)")
    k = int(lacking.sum())
    if 2 * k < m or k == 0:
        return
    duration = p1.size / fs
    cycles = f"{k} of the {m} cycles" if m > 1 else "the one cycle"
    def cause(w):
        if duration < LONG_ENOUGH_S:
            return (f"the {duration:.4g} s analysed are too short for the detector, which needs the period to show "
                    "twice: analyse at least three cycles (0.1 s at 40 Hz). (Over a long recording, P1 or P2 is not "
                    f"a piston chamber's pressure: check with drillproc info and re-ingest with "
                    f"{w['given']('channel_map')}.)")
        # was "too short" over any length (0.6 s of a recording ingested with a wrong --fs)
        return (f"over the {duration:.4g} s analysed, enough for the detector, P1 or P2 is not a piston "
                f"chamber's pressure, or the sample rate ({fs:g} Hz) is not the recording's: check both with "
                f"drillproc info and re-ingest with {w['given']('channel_map')}, or with the right {w['given']('fs')} "
                "(or none).")

    raise worded(AnalysisError, lambda w: f"'{where}': {cycles} between the {strikes.size} strikes found in P2 (median "
                 f"{float(np.median(np.diff(strikes))) / fs * 1e3:.2f} ms long) lack{'' if m > 1 else 's'} the "
                 f"swing that each chamber makes in every cycle: {'; '.join(what)}. So the strikes are not one per "
                 "cycle (a strike's rebound spike and the weaker bumps 2-4 ms after it, or ripple, were taken for "
                 f"strikes): {cause(w)} No results were written.")


def _swing_reasons(p1: np.ndarray, p2: np.ndarray, strikes: np.ndarray, p_out: float, supply_pa: float) -> dict:
    """Cycles in which P1 or P2 lacks its swing: {cycle index: rejection reason}.

    Every piston chamber drops to its low state and rises to its high state in every cycle
    (:func:`_check_cycle_swings`, which refuses a recording where most cycles lack it). A cycle
    where one does not is not a cycle of that chamber's pressure: a sensor that went dead (its
    noise only) or a stuck channel. Eq. 11 would integrate a force the piston never felt: the
    bundled sample with P1 replaced by noise from 0.6 s gave its 25 cycles there and a mean impact
    velocity +7.4 % off, with a warning only about P1's kink. Those cycles are rejected, the
    channel named. Cycles with missing samples are left to the missing-data reason.
    """
    if strikes.size < 2:
        return {}
    limit = max(CYCLE_LOW_FRACTION, 2.0 * p_out / supply_pa) if supply_pa > 0 else CYCLE_LOW_FRACTION
    seg = strikes[:-1]
    out = {}
    for ch, x in (("P1", p1), ("P2", p2)):
        h = high_level(x)
        if not (np.isfinite(h) and h > 0):
            continue
        y = x[:strikes[-1]]
        with np.errstate(invalid="ignore"):
            lows = np.minimum.reduceat(y, seg) / h       # NaN where a sample is missing: not judged here
            highs = np.maximum.reduceat(y, seg) / h
        for i in np.flatnonzero((lows > limit) | (highs < 0.5)):
            if i in out:
                continue
            out[int(i)] = (f"{ch} does not swing in this cycle (lowest {lows[i] * h / 1e6:.3g}, highest "
                           f"{highs[i] * h / 1e6:.3g} MPa against its high level {h / 1e6:.3g} MPa; a chamber "
                           f"goes below {limit:.2f} and above 0.5 of it in every cycle): a dead or stuck {ch} "
                           "sensor, not the chamber's pressure")
    return out


def _still_stretches(x: np.ndarray, period: int) -> np.ndarray:
    """Stretches where channel ``x`` does not swing over a whole period: shape (k, 2), samples [a, b).

    Over any window one period long a piston chamber passes through its whole cycle, from its low
    state to its high state: its range there is at least 0.25 of its high level
    (:func:`_check_cycle_swings`). Windows of one period, every quarter period, whose range is
    below that are still: the sensor went dead (its noise only) or the drill stopped striking.
    Windows with a missing sample are not judged (they fail as missing data).
    """
    h = high_level(x)
    g = max(1, period // 4)
    nb = x.size // g
    if not (np.isfinite(h) and h > 0) or nb < 4:
        return np.zeros((0, 2), dtype=np.int64)
    y = x[:nb * g].reshape(nb, g)
    hi, lo = y.max(axis=1), y.min(axis=1)          # NaN in a block with a missing sample
    whi = np.lib.stride_tricks.sliding_window_view(hi, 4).max(axis=1)
    wlo = np.lib.stride_tricks.sliding_window_view(lo, 4).min(axis=1)
    with np.errstate(invalid="ignore"):
        dead = (whi - wlo) < 0.25 * h
    if not dead.any():
        return np.zeros((0, 2), dtype=np.int64)
    blocks = np.zeros(nb, dtype=bool)
    for k in range(4):                              # a still window makes its four blocks still
        blocks[k:k + dead.size] |= dead
    edges = np.flatnonzero(np.diff(np.concatenate([[0], blocks.astype(np.int8), [0]])))
    out = np.stack([edges[::2] * g, edges[1::2] * g], axis=1)
    out[out[:, 1] == nb * g, 1] = x.size             # still to the end of the channel
    return out


def _still_reasons(still: dict, strikes: np.ndarray, fs: float, period: int, t0: float = 0.0) -> dict:
    """{cycle index: reason} for the cycles that overlap a still stretch (or end within a quarter
    period, the grid of the windows, before one: its closing strike may be the step where the signal died)."""
    out = {}
    for ch, st in still.items():
        for a, b in st:
            hit = np.flatnonzero((strikes[1:] > a - period // 4) & (strikes[:-1] < b))
            for i in hit:
                out.setdefault(int(i), f"{ch} does not swing from {t0 + a / fs:.4f} to {t0 + b / fs:.4f} s (its range over a "
                                       "period stays below 0.25 of its high level): a dead sensor or the drill "
                                       "stopped striking")
    return out


def _warn_still(still: dict, strikes: np.ndarray, fs: float, where: str, notices: list, t0: float = 0.0) -> None:
    """One warning per channel that is still over part of the recording (:func:`_still_stretches`)."""
    if not any(st.size for st in still.values()):
        return
    both = still["P1"].size and still["P2"].size
    for ch, st in still.items():
        if not st.size:
            continue
        total = float(np.sum(st[:, 1] - st[:, 0]) / fs)
        other = "P2" if ch == "P1" else "P1"
        if both:
            why = (f"{other} is still over part of the recording too: the drill stopped striking there "
                   "(percussion off, or the pressures settle), or both sensors lost their signal")
        else:
            why = (f"{other} keeps swinging: {ch}'s sensor probably went dead or its cable came loose "
                   f"(check {ch}'s connector)")
        _warn(notices, lambda w: f"{where}: {ch} does not swing for {total:.3f} s in {len(st)} stretch"
                                 f"{'es' if len(st) > 1 else ''} (the first {t0 + st[0, 0] / fs:.4f}-"
                                 f"{t0 + st[0, 1] / fs:.4f} s; its range over a period stays below 0.25 of its high "
                                 f"level); {why}. The cycles there are rejected and the results are from the rest; "
                                 f"analyse the running part with {w['window']()} to leave it out explicitly.",
              stacklevel=4)


def _check_hum(channels: dict, fs: float, period_s, where: str, notices: list) -> None:
    """Warn of a 50 or 60 Hz line in P1 or P2 (:func:`~.metrics.line_amplitude`): mains hum.

    A ground loop in the sensor cables adds the mains frequency to every channel. It moves the
    readings at the cavitation floor by up to its amplitude, which the offset checks then report as
    a sensor zero offset (bundled sample with 0.3-0.5 MPa of 50 Hz on all channels: "zero offset by
    −0.08 to −0.29 MPa", the impact velocity unchanged), and beyond ~0.6 MPa it mistimes strikes
    (0.7 MPa: −1.3 %). A line above :data:`~.metrics.HUM_MIN_PA` and 3 times the spectrum beside it
    is warned of, naming its amplitude, so that the offset warnings are read for what they are. A
    mains frequency within 4 Hz of a harmonic of the drill's cycle (``period_s``) is not judged: the
    drill's own spectrum has a line there.
    """
    if fs < 1000.0 or not period_s:
        return
    f_drill = 1.0 / float(period_s)
    found = []
    mains = [f for f in (50.0, 60.0) if abs(f - f_drill * round(f / f_drill)) >= 4.0]
    for ch, x in channels.items():
        for f, (line, beside) in line_amplitudes(x, fs, mains).items():
            if line > HUM_MIN_PA and line > 3.0 * beside:
                found.append(f"{ch} {line / 1e6:.2f} MPa at {f:.0f} Hz")
    if found:
        _warn(notices, f"{where}: a mains-frequency line: {', '.join(found)} (the spectrum beside it is at most a third "
                       "of that): hum from a ground loop in the sensor cables (or a machine running at 3000/3600 "
                       "rpm). It moves the readings at the cavitation floor by up to its amplitude, so a zero-offset "
                       "or below-vacuum warning may be the hum rather than the sensor's zero, and beyond ~0.6 MPa it "
                       "can mistime strikes (the bundled sample with 0.7 MPa on all channels: impact velocity "
                       "−1.3 %). Check the cables' shielding and grounding (one ground point).", stacklevel=4)


#: Supply levels (the mean high level of P1 and P2) below this many times the accumulator precharge
#: are warned of: on the simulator (P_h0 8.5 MPa) P_in 7 / 7.5 / 8 / 8.5 / 9 MPa read 7.46 / 7.91 / 8.52 /
#: 9.17 / 9.62 MPa, and the strikes were mistimed with noise at 7-8 MPa.
PRECHARGE_MARGIN = 1.1


def _check_levels(p1: np.ndarray, p2: np.ndarray, supply_pa: float, where: str, notices: list,
                  precharge_pa: float | None = None, labels: dict | None = None) -> dict:
    """Refuse P1 and P2 whose high levels disagree, warn if both disagree with the supply pressure.

    Both chambers reach the supply pressure in every cycle, so a factor of more than
    :data:`LEVEL_RATIO_MAX` between their high levels (:func:`~.metrics.high_level`) means one is in
    the wrong unit (or is not a chamber pressure): eq. 11 would give a velocity off by about that
    factor, so it is an error. Both off from the parameter file's ``P_in`` by more than
    :data:`SUPPLY_RATIO_MAX` is a warning: the parameter file may not describe the test; but when their
    mean is also outside :data:`PLAUSIBLE_SUPPLY_PA`, where no drill runs, it is an error (both channels
    in one wrong unit: bar labelled MPa gave 104.7 m/s with a warning before). Their mean
    below :data:`PRECHARGE_MARGIN` times the accumulator precharge ``precharge_pa`` (the parameter
    file's ``P_h0``, Pa gauge) is a warning too: there the accumulator holds little or no oil, the
    rebound spike in P2 is weak, and with 0.2-0.4 MPa of noise the strike detector times some strikes
    ~0.8 ms late (simulator, P_in 7-8 MPa: impact velocity up to −3 %, README "What-if points still
    mistimed").
    ``labels`` gives each channel's unit in the source (``original_unit``), for the unit hints.
    Returns the levels for ``summary.detector``.
    """
    labels = labels or {}
    both = labels.get("P1") if labels.get("P1") == labels.get("P2") else None
    h = {"P1": high_level(p1), "P2": high_level(p2)}
    levels = {"P1_high_level_pa": h["P1"], "P2_high_level_pa": h["P2"], "supply_pa": float(supply_pa)}
    if not all(np.isfinite(v) and v > 0 for v in h.values()):
        return levels
    ratio = h["P1"] / h["P2"]
    if max(ratio, 1.0 / ratio) > LEVEL_RATIO_MAX:
        # the suspect is the channel farther from the supply pressure
        bad = max(h, key=lambda c: abs(np.log(h[c] / supply_pa)))
        other = "P2" if bad == "P1" else "P1"
        raise worded(AnalysisError, lambda w:
                     f"'{where}': the high level of {bad} ({h[bad] / 1e6:.3g} MPa) is {h[bad] / h[other]:.3g}x "
                     f"that of {other} ({h[other] / 1e6:.3g} MPa), but both chambers reach the supply pressure "
                     f"(P_in = {supply_pa / 1e6:.3g} MPa) in every cycle: {bad} is probably in the wrong unit"
                     f"{_unit_hint(h[bad] / h[other], labels.get(bad))} or not a chamber pressure. Check it with "
                     f"drillproc info and re-ingest with {w['given']('units', bad, '<unit>')} (or "
                     f"{w['given']('channel_map', bad, '<source name>')}). No results were written.")
    mean = float(np.sqrt(h["P1"] * h["P2"]))
    lo, hi = PLAUSIBLE_SUPPLY_PA
    off = max(mean / supply_pa, supply_pa / mean) > SUPPLY_RATIO_MAX
    if off and not lo <= mean <= hi:
        side = f"above the {hi / 1e6:.3g} MPa" if mean > hi else f"below the {lo / 1e6:.3g} MPa"
        raise worded(AnalysisError, lambda w:
                     f"'{where}': P1 and P2 reach {h['P1'] / 1e6:.3g} and {h['P2'] / 1e6:.3g} MPa in their high "
                     f"state, {mean / supply_pa:.3g}x the supply pressure P_in = {supply_pa / 1e6:.3g} MPa of the "
                     f"parameter file and {side} that bound the supply of hydraulic percussion units: the "
                     f"pressures are probably in the wrong unit{_unit_hint(mean / supply_pa, both)} (impact velocity "
                     "off by about that factor). Check them with drillproc info and re-ingest with "
                     f"{w['given']('units', 'P1', '<unit>')} (and P2-P4); if the drill really ran at that "
                     f"pressure, give it with {w['setting'](('P_in', '<Pa>'))}. No results were written.")
    if off and not lo <= supply_pa <= hi:
        # the chambers at a working supply and P_in where no drill runs: the parameter is in the wrong unit, not
        # the pressures (P_in = 200, bar typed as Pa, was said to put the pressures in the wrong unit, 9.45e4x,
        # "impact velocity off by about that factor", which it is not: session 25's bad-input audit)
        _warn(notices, lambda w: f"{where}: the parameter file's supply pressure P_in = {supply_pa:.4g} Pa "
                                 f"({supply_pa / 1e6:.3g} MPa) lies "
                                 f"outside the {lo / 1e6:.3g}-{hi / 1e6:.3g} MPa of hydraulic percussion units, while "
                                 f"P1 and P2 reach {h['P1'] / 1e6:.3g} and {h['P2'] / 1e6:.3g} MPa in their high "
                                 "state: P_in is probably in the wrong unit"
                                 f"{_unit_hint(supply_pa / mean, 'Pa')}. The "
                                 "impact figures come from P1 and P2, but the checks judged against P_in say "
                                 f"nothing: give the test's supply pressure in Pa ({w['setting'](('P_in', '<Pa>'))}).",
              stacklevel=4)
    elif off:
        _warn(notices, lambda w: f"{where}: P1 and P2 reach {h['P1'] / 1e6:.3g} and {h['P2'] / 1e6:.3g} MPa in their "
                                 f"high state, {mean / supply_pa:.3g}x the supply pressure P_in = "
                                 f"{supply_pa / 1e6:.3g} MPa of the parameter file: the pressures are probably in the "
                                 f"wrong unit{_unit_hint(mean / supply_pa, both)} (impact velocity off by about that "
                                 "factor), or set P_in to the test's supply pressure "
                                 f"({w['setting'](('P_in', '<Pa>'))}). Check with drillproc info and re-ingest with "
                                 f"{w['given']('units')}.", stacklevel=4)
    elif precharge_pa is not None and mean <= PRECHARGE_MARGIN * precharge_pa:
        near = "below" if mean < precharge_pa else f"within {100 * (PRECHARGE_MARGIN - 1):.0f} % above"
        _warn(notices, lambda w: f"{where}: P1 and P2 reach {h['P1'] / 1e6:.3g} and {h['P2'] / 1e6:.3g} MPa in their "
                       f"high state, {near} "
                       f"the accumulator precharge P_h0 = {precharge_pa / 1e6:.3g} MPa of the parameter file: "
                       "the accumulator holds little or no oil and the rebound spike in P2 is weak; with noise some "
                       "strikes may be timed ~0.8 ms late (on the simulator at 7-8 MPa with 0.2-0.4 MPa of noise: "
                       "impact velocity up to -3 %). Check the strikes against P1 and P2 (figures, cycles.csv), or set P_h0 "
                       f"to the drill's precharge ({w['setting'](('P_h0', '<Pa>'))}).", stacklevel=4)
    return levels


def _check_floor_offset(ch: str, level, n: int, level_noise_pa: float, where_floor: str, where: str,
                        notices: list, or_vented=None) -> None:
    """Warn when channel ``ch`` reads its cavitation floor well above −0.09 MPa: a positive zero offset.

    ``level`` is the channel's median reading where its chamber sits at the floor (P2: the detector's
    windows just before the strikes, ``thresholds["p2_floor_level_pa"]``; P1: the cycles' lowest flat
    stretch, :func:`_p1_floor`), judged over ``n`` windows or cycles. A reading more than the 0.05 MPa
    zero tolerance (+ 3 σ of that median, ``level_noise_pa``) above the floor is an offset, a constant
    force A·ΔP in eq. 11: on the simulator +0.5 MPa moved the impact velocity by +3.4 % on P2, −2.1 %
    on P1. (A negative offset shows as a floor below vacuum; see the cavitation summary.) ``or_vented(words)``,
    if given, is the text that follows (another cause, in the words of :data:`pipeline.errors.WORDS`).
    """
    if level is None or n < 3:
        return
    if level > CAVITATION_PA + CAVITATION_OFFSET_PA + 3.0 * float(level_noise_pa):
        area = "A1" if ch == "P1" else "A2"
        _warn(notices, lambda w: f"{where}: {ch} reads {level / 1e6:.3f} MPa where {where_floor} ({n} "
                                 f"{'strikes' if ch == 'P2' else 'cycles'}), not −0.09 MPa: its zero is probably "
                                 f"offset by about {(level - CAVITATION_PA) / 1e6:+.2f} MPa; eq. 11 sees that as a "
                                 f"constant force {area}·ΔP, so the impact velocity is biased beyond the uncertainty "
                                 "budget's ±0.05 MPa. Check the sensor's zero (with the drill stopped it reads 0 MPa "
                                 f"gauge).{or_vented(w) if or_vented else ''}", stacklevel=4)


def _check_p2_floor(thresholds: dict, where: str, notices: list, p_out: float) -> None:
    """:func:`_check_floor_offset` of P2 where the detector judged it at the floor before the strikes.

    Where P1 shows no expansion kink before most of those strikes (a cavitated rear chamber delays
    the P2 spike, so the kink precedes it), the flat level may as well be a rear chamber vented to a
    return lower than the parameter file's P_out: the warning says so, since correcting a zero that is
    right moves the impact velocity by several % (a 0.5 MPa return read as a +0.59 MPa offset).
    """
    level, n = thresholds.get("p2_floor_level_pa"), int(thresholds.get("p2_floor_windows", 0))

    def vented(w):
        if level is not None and n and int(thresholds.get("p1_kink_missing", 0)) >= 0.5 * n:
            return (f" P1 shows no expansion kink before {thresholds['p1_kink_missing']} of those {n} strikes, as it "
                    "would where a cavitated rear chamber delays the P2 spike: if the rear chamber is instead vented "
                    f"to a return of about {level / 1e6:.2f} MPa (the parameter file says P_out = {p_out / 1e6:.4g} "
                    f"MPa), give it with {w['setting'](('P_out', f'{level:.3g}'))} and leave the zero as it is.")
        return ""

    _check_floor_offset("P2", level, n, float(thresholds.get("p2_floor_level_noise_pa", 0.0)),
                        "the rear chamber sits at the cavitation floor before the strikes", where, notices,
                        or_vented=vented)


def _p1_floor(p1: np.ndarray, starts, stops, fs: float, noise_pa: float, p_out: float) -> tuple:
    """Where P1 sits at its floor: (median level Pa or None, cycles at the floor, noise of that median Pa).

    Each cycle's lowest flat stretch (:func:`~.metrics.floor_plateau`) counts as the front chamber's
    cavitation floor when it is a short stretch below the rest of the cycle's low phase (the cycle's
    10th percentile more than 3 σ + 0.05 MPa above it) and lies nearer the floor than the return
    pressure: within :data:`P1_FLOOR_TOLERANCE` × (P_out − (−0.09 MPa)) + 3 σ of −0.09 MPa. A vented
    chamber sits at the return pressure P_out, so a plateau farther up cannot be told from one (the
    limit P2's floor test has too).
    """
    tol = P1_FLOOR_TOLERANCE * max(0.0, p_out - CAVITATION_PA) + 3.0 * noise_pa
    level, depth, m = floor_plateau(p1, starts, stops, fs, noise_pa, max_level=CAVITATION_PA + tol + noise_pa)
    at = (np.isfinite(level) & (np.abs(level - CAVITATION_PA) <= tol)
          & (depth > 3.0 * noise_pa + CAVITATION_OFFSET_PA))
    n = int(np.count_nonzero(at))
    if n == 0:
        return None, 0, 0.0
    return float(np.median(level[at])), n, float(1.2533 * noise_pa / np.sqrt(m * n))


#: the zero-stability check judges at most this many cycles, spread over the recording
ZERO_MAX_CYCLES = 300


#: One of the piston's two chambers is on supply at almost every moment of a cycle: the spool connects
#: the supply to the front chamber in one position and to the rear in the other, while a valve chamber
#: is on supply only around the spool's reversals. So no channel alternates with P2 as closely as the
#: front chamber does. :func:`_both_low` is the fraction of the time that two channels are both low
#: (below FRONT_LOW_FRACTION of the way from their low to their high level, on a FRONT_SMOOTHING_S
#: moving average). Over 230 what-if points of the simulator (whatif_audit.py seeds 14 and 30: P_in
#: 14-23 MPa, δ, d, P_out, K_rock, m_p, x_4 ...) P3's or P4's fraction with P2 was at least 1.23 times P1's;
#: with P1 exchanged for P3 or P4 the true front chamber's was 0-0.81 times that of the channel named
#: P1, which gave impact velocities 2-12 % high with a tight interval and no warning (session 22's
#: audit). P1 is warned of where P3 or P4 alternates with P2 more closely than P1 does
#: (FRONT_SWAP_RATIO) and P1 and P2 are both low for at least FRONT_BOTH_LOW_MIN of the time (the
#: front chamber's own fraction is 0.3 % on the bundled sample and 0.0-30 % on the what-if points).
FRONT_LOW_FRACTION = 0.25
FRONT_SMOOTHING_S = 5.0e-5
FRONT_SWAP_RATIO = 1.0
FRONT_BOTH_LOW_MIN = 0.05
FRONT_CHECK_CYCLES = 50


def _both_low(a: np.ndarray, b: np.ndarray, fs: float) -> float:
    """Fraction of the samples with ``a`` and ``b`` both low (:data:`FRONT_LOW_FRACTION`); NaN for a flat one."""
    from scipy.ndimage import uniform_filter1d

    w = max(1, int(round(FRONT_SMOOTHING_S * fs)))
    low = []
    for x in (uniform_filter1d(a, w), uniform_filter1d(b, w)):
        split = two_level_split(x)
        if not math.isfinite(split):
            return math.nan
        lo, hi = float(np.median(x[x < split])), float(np.median(x[x >= split]))
        low.append(x < lo + FRONT_LOW_FRACTION * (hi - lo))
    return float(np.mean(low[0] & low[1]))


def _check_front_chamber(rec, p1: np.ndarray, p2: np.ndarray, starts, stops, fs: float, where: str,
                         notices: list) -> dict | None:
    """Warn where P3 or P4 alternates with P2 more closely than P1 does (:data:`FRONT_SWAP_RATIO`).

    Judged on at most :data:`FRONT_CHECK_CYCLES` evenly spaced analysed cycles, and only where P3 or P4
    is recorded: the front chamber's own fraction ranges too widely over the what-if points to judge P1
    alone. Returns the fractions found (``{"P1": f, "P3": f, "P4": f}``), or None where nothing was judged.
    """
    valve = [ch for ch in ("P3", "P4") if ch in rec]
    if not valve:
        return None
    starts, stops = np.asarray(starts), np.asarray(stops)
    if starts.size > FRONT_CHECK_CYCLES:
        pick = np.unique(np.linspace(0, starts.size - 1, FRONT_CHECK_CYCLES).astype(np.int64))
        starts, stops = starts[pick], stops[pick]

    def gather(x_of):
        return np.concatenate([np.asarray(x_of(int(a), int(b)), dtype=np.float64) for a, b in zip(starts, stops)])

    y2 = gather(lambda a, b: p2[a:b])
    y1 = gather(lambda a, b: p1[a:b])
    if y2.size < 10 * max(1, int(round(FRONT_SMOOTHING_S * fs))) or not (np.isfinite(y1).all()
                                                                         and np.isfinite(y2).all()):
        return None
    found = {"P1": _both_low(y1, y2, fs)}
    if not found["P1"] >= FRONT_BOTH_LOW_MIN:
        return found
    for ch in valve:
        y = gather(lambda a, b, ch=ch: rec.get(ch, a, b))
        found[ch] = _both_low(y, y2, fs) if np.isfinite(y).all() else math.nan
    alike = [ch for ch in valve if found[ch] < FRONT_SWAP_RATIO * found["P1"]]
    if alike:
        best = min(alike, key=lambda ch: found[ch])
        _warn(notices, lambda w: f"{where}: {best} alternates with P2 more closely than P1 does (both low "
                       f"{100 * found[best]:.1f} % of the analysed cycles' time, P1 and P2 {100 * found['P1']:.1f} %), "
                       "but the spool connects "
                       "the supply to one of the two piston chambers at almost every moment and to a valve chamber "
                       f"only around its reversals: P1 and {best} are probably swapped, so P1 is probably not the "
                       "front chamber (a valve chamber's channel as P1 gave impact velocities 2-12 % high with no "
                       f"other sign). Check the channel mapping (drillproc info) and re-ingest with "
                       f"{w['given']('channel_map', 'P1', '<source name>')}.", stacklevel=4)
    return found


def _check_zero_stability(ch: str, x: np.ndarray, starts, stops, fs: float, noise_pa: float, where: str,
                          notices: list, t0_s: float = 0.0) -> None:
    """Warn when channel ``ch``'s lowest flat level per cycle steps or drifts: its zero moves.

    Each cycle's lowest flat stretch (:func:`~.metrics.floor_plateau`) is where the chamber sits at
    the cavitation floor or at the return pressure: physically the same in every cycle of a steady
    test. A sensor's zero drifting with temperature, or stepping (a knock on the cable, an amplifier
    re-zeroed), moves it, and eq. 11 sees A·ΔP as a changing force. The offset checks judge the median
    level only (a drift of 0.3 MPa over the recording read as a constant offset of half of it), and a
    step beyond the floor test's tolerance was silent (P2 +1 MPa from mid-recording: the second half
    timed from the late P2 onset, +0.46 %). A step (:func:`~.metrics.level_shift`) or a drift
    (:func:`~.metrics.linear_trend`) of more than :data:`CAVITATION_OFFSET_PA` and
    :data:`~.metrics.SHIFT_K` standard errors is warned of.
    """
    starts, stops = np.asarray(starts), np.asarray(stops)
    if starts.size > ZERO_MAX_CYCLES:                    # a step or a drift shows on a sample of the cycles
        pick = np.unique(np.linspace(0, starts.size - 1, ZERO_MAX_CYCLES).astype(np.int64))
        starts, stops = starts[pick], stops[pick]
    level, _, _ = floor_plateau(x, starts, stops, fs, noise_pa)
    ok = np.isfinite(level)
    y = level[ok]
    if y.size < 2 * SHIFT_MIN_SEGMENT:
        return
    t0 = t0_s + starts[ok] / fs
    step, line = level_shift(y), linear_trend(y)
    if step is None or line is None:
        return
    k, z, _ = step
    zt, _ = line
    delta = float(np.mean(y[k:]) - np.mean(y[:k]))
    x_ = np.arange(y.size) - 0.5 * (y.size - 1)
    drift = float(np.sum(x_ * (y - y.mean())) / np.sum(x_ * x_)) * (y.size - 1)
    if zt > z and zt > SHIFT_K and abs(drift) > CAVITATION_OFFSET_PA:
        what = (f"drifts by {drift / 1e6:+.2f} MPa from the first to the last cycle ({t0[0]:.4f} to {t0[-1]:.4f} s; "
                f"{zt:.1f} standard errors)")
        cause = "its zero probably drifts (temperature)"
    elif z > SHIFT_K and abs(delta) > CAVITATION_OFFSET_PA:
        what = (f"steps by {delta / 1e6:+.2f} MPa at {t0[k]:.4f} s (from {float(np.mean(y[:k])) / 1e6:.3f} to "
                f"{float(np.mean(y[k:])) / 1e6:.3f} MPa; {z:.1f} standard errors)")
        cause = "its zero probably stepped (a knock on the cable, an amplifier re-zeroed)"
    else:
        return
    area = "A1" if ch == "P1" else "A2"
    _warn(notices, f"{where}: {ch}'s lowest flat level in each cycle (where the chamber sits at the cavitation floor "
                   f"or the return pressure, the same in every cycle of a steady test) {what}: {cause}. Eq. 11 sees "
                   f"{area}·ΔP as a force that changes over the recording, so the impact velocities move with it (on "
                   "the bundled sample +0.3 MPa on P2 moved them by +2.1 %, on P1 by −1.4 %). Check the sensor's zero "
                   "with the drill stopped before and after the test.", stacklevel=4)


def _samples_in_runs(ra: np.ndarray, rb: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Samples of the sorted, disjoint runs ``[ra, rb)`` that lie before each index ``t``."""
    cum = np.concatenate([[0], np.cumsum(rb - ra)])
    k = np.searchsorted(ra, t, side="right") - 1          # the last run starting at or before t
    inside = np.where(k >= 0, np.clip(t - ra[np.maximum(k, 0)], 0, (rb - ra)[np.maximum(k, 0)]), 0)
    return np.where(k >= 0, cum[np.maximum(k, 0)] + inside, 0)


def _mask_held(x: np.ndarray, own: bool, fs: float):
    """``x`` with its held runs (:func:`~.metrics.flat_runs`, kind "held") set to NaN, and the runs.

    A copy unless ``own`` (an array the caller owns). The NaN make the cycles that contain the
    dropout fail as missing data, and keep the held value out of the noise estimate and the swing.
    """
    runs = flat_runs(x, fs)
    held = runs.kind == "held"
    if held.any():
        x = x if own else x.copy()
        for a, b in zip(runs.starts[held], runs.stops[held]):
            x[a:b] = np.nan
        own = True
    return x, own, runs


def vel_nonfinite(reason) -> bool:
    """Whether a cycle's rejection reason is the velocity reconstruction's missing-data one."""
    return reason is not None and str(reason).startswith("non-finite P1/P2 samples")


def _held_summary(ch: str, runs, fs: float, n_missing: int, t0: float = 0.0) -> dict | None:
    """summary.dropouts entry of channel ``ch``: its held runs and its other missing samples."""
    held = runs.kind == "held"
    if not held.any() and not n_missing:
        return None
    a, b = runs.starts[held], runs.stops[held]
    return {"held_runs": int(held.sum()), "held_ms": float(np.sum(b - a) / fs * 1e3),
            "held_fraction": float(np.sum(b - a) / max(runs.n_samples, 1)),
            "missing_samples": int(n_missing),
            "held_intervals_s": [[t0 + float(u / fs), t0 + float(v / fs), float(w)] for u, v, w in
                                 zip(a[:20], b[:20], runs.values[held][:20])]}


def analyse(rec: Recording, params=None, *, source_path=None, sensitivity: bool = True,
            period_limits=PERIOD_LIMITS, options: dict | None = None, window=None) -> AnalysisResult:
    """Analyse a percussion recording: strikes, velocity per cycle, energy, frequency, power.

    Parameters
    ----------
    rec : Recording
        Needs P1 and P2 (gauge Pa); P3, P4 are used for the cavitation summary if present.
    params : DrillParams, str or Path, optional
        Drill parameters, or a TOML parameter file to load with :func:`pipeline.load_params` (default:
        Table 1).
    source_path : str or Path, optional
        The file ``rec`` was read from (for ``summary.source``); taken from an open
        canonical file if omitted. A recording in memory (an export read with :func:`pipeline.read`)
        without it is ``<in-memory recording>`` there, and a report of the analysis cannot draw its
        measured pressures.
    sensitivity : bool
        Compute the parameter sensitivity of the mean impact velocity.
    period_limits : (float, float)
        Cycles shorter / longer than these multiples of the median period are rejected.
    options : dict, optional
        Extra options recorded in the history entry (the CLI's).
    window : (float, float or None), optional
        Analyse only ``[start_s, stop_s)`` of the recording, in s from its first sample (``stop_s``
        None: to the end), e.g. to leave out the start-up transient, a pause or the shut-down.
        Sample indices and times in the result stay those of the whole recording, while cycle numbers
        (``cycles.cycle``, ``rejected[].cycle``, "cycle N" in warnings) count from the window's first
        strike; the velocity and displacement traces are NaN outside the window; ``summary.window``
        records it. A window of the whole recording (to within one sample at each end:
        :data:`pipeline.recording.WHOLE_WINDOW_SAMPLES`) is the whole recording, without ``summary.window``.

    Returns
    -------
    AnalysisResult
        ``summary`` (the summary.json document), ``cycles`` (one row per accepted cycle, units in the
        column names), the traces ``velocity`` and ``displacement`` (m/s, m; one value per sample of
        ``rec``), ``strikes`` and ``rejected``; :meth:`AnalysisResult.write` writes them to a directory.

    Raises
    ------
    ArgumentError
        ``rec`` not a Recording (a path: read it with :func:`pipeline.read`), ``params`` not a
        DrillParams or a file name, ``window`` not a pair of numbers.
    ParameterError
        A ``params`` file that is missing or invalid (:func:`pipeline.load_params`).
    ChannelError
        P1 or P2 missing (the message lists the channels present).
    AnalysisError
        No strike found in P2 (the message says what P2 looked like), no cycle could be analysed, or
        P1 and P2 disagree about the supply pressure by more than :data:`LEVEL_RATIO_MAX` (a unit
        mix-up), or both off from ``params.P_in`` by more than :data:`SUPPLY_RATIO_MAX` at a level
        outside :data:`PLAUSIBLE_SUPPLY_PA` (both in one wrong unit). Off from ``P_in`` inside
        that range is a DrillprocWarning. A window outside the recording, or too short for two strikes.

    Every DrillprocWarning issued is also kept in ``summary["warnings"]``, as the CLI prints it
    (:func:`pipeline.errors.cli_text`: ``--start`` where the warning says ``window=``), so that a summary.json
    reads the same whichever interface wrote it; they are issued once the analysis has succeeded (an error
    comes alone). Errors and warnings that say what to pass name this function's arguments (``params=``,
    ``window=``) and the readers' (``channel_map=``, ``units=``, ``fs=``); their ``cli`` the CLI's options. Among them:
    leading or trailing cycles off the steady level (a start-up or shut-down, which count in the
    means), with the ``window`` that leaves them out.
    """
    _check_arguments(rec, params, window)
    if params is None or isinstance(params, (str, os.PathLike)):     # as simulate and sweep take it
        from .. import load_params
        params = load_params(params)
    kw = dict(source_path=source_path, sensitivity=sensitivity, period_limits=period_limits, options=options)
    # warnings are issued once the analysis stands: an analysis that fails (swapped channels, too
    # short) raises its error alone, without the warnings that were only symptoms of it
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if window is not None:
            res = _analyse_window(rec, params, window, **kw)
        else:
            res = _analyse_recording(rec, params, **kw)
    reissue(caught)          # at the caller's line, not inside the analysis
    _check_unread_settings(res, (options or {}).get("set"))
    for note in implausible_scale(params, ANALYSIS_PARAMETERS):     # a likely unit slip in --set or --params
        _warn(res.summary["warnings"], f"{res.summary['source']['file']}: {note}", stacklevel=3)
    _check_transient(res)
    _check_outliers(res)
    _check_level_shift(res)
    _check_stroke(res, params)
    _check_alternation(res)
    _check_periods(res, period_limits)
    return res


def _check_arguments(rec, params, window) -> None:
    """:class:`ArgumentError` for arguments of the wrong type, before any work."""
    import numbers

    from ..params import DrillParams

    if not isinstance(rec, Recording):
        hint = (" Read the file first: rec = pipeline.read(path)." if isinstance(rec, (str, os.PathLike))
                else " Wrap arrays in pipeline.Recording({'P1': p1, 'P2': p2}, fs) (gauge Pa, Hz).")
        raise ArgumentError(f"analyse: rec must be a pipeline.Recording, not {type(rec).__name__}.{hint}")
    if params is not None and not isinstance(params, (DrillParams, str, os.PathLike)):
        raise ArgumentError(f"analyse: params must be a DrillParams or a TOML file name, not {type(params).__name__}: "
                            "use pipeline.load_params(path) or pipeline.load_params(overrides={name: value}).")
    if window is not None:
        try:
            start_s, stop_s = window
        except (TypeError, ValueError):
            raise ArgumentError(f"analyse: window must be a pair (start_s, stop_s) in s, stop_s None for the end; "
                                f"not {window!r}.") from None

        def number(x):
            return isinstance(x, numbers.Real) and not isinstance(x, bool)

        if not number(start_s) or not (stop_s is None or number(stop_s)):
            raise ArgumentError(f"analyse: window {window!r} must hold numbers of seconds (stop_s may be None).")


#: the parameters of eq. 11-12 (m_p, A1, A2, K_p, F_f) that the velocity reconstruction takes
PISTON_MODEL_PARAMETERS = ("m_p", "d_p1", "d_p2", "d_p3", "d_p4", "L_p1", "L_p2", "L_p3", "L_p4",
                           "h_1", "h_2", "h_3", "h_4", "epsilon", "mu", "b", "f", "zeta")


def _check_simulation_parameters(rec: Recording, params, where: str, notices: list) -> None:
    """Warn when a drillproc simulation is analysed with piston parameters other than it was simulated with.

    ``drillproc simulate`` keeps its parameters in the recording's provenance; eq. 11 with another
    piston mass or areas reconstructs another motion (``simulate --set m_p=9.516`` analysed with the
    default 7.93 kg: impact velocity +19.6 %, silently), so a what-if study must give ``analyse`` the
    same ``--params`` / ``--set``.
    """
    prov = rec.provenance if isinstance(rec.provenance, dict) else {}
    simulated = (prov.get("options") or {}).get("parameters") if prov.get("format") == "drillproc-simulation" else None
    if not isinstance(simulated, dict):
        return
    differ = []
    for name in PISTON_MODEL_PARAMETERS:
        value = simulated.get(name)
        if isinstance(value, (int, float)) and name in params and not math.isclose(
                float(value), float(params[name]), rel_tol=1e-9, abs_tol=0.0):
            differ.append((name, float(value), float(params[name])))
    if differ:
        listed = ", ".join(f"{n} = {sim:g} (analysed with {used:g})" for n, sim, used in differ)
        sets = [(n, repr(sim)) for n, sim, _ in differ]
        _warn(notices, lambda w: f"{where}: this drillproc simulation was simulated with {listed}: eq. 11 with other "
                                 "piston parameters reconstructs another motion, so the results do not describe the "
                                 "simulated drill. Analyse it with the simulation's parameters "
                                 f"({w['setting'](*sets)}, "
                                 + _cli_or(w, "or its --params file).", "or pipeline.load_params(path) of its "
                                           "parameter file)."), stacklevel=4)


def _analyse_recording(rec: Recording, params, *, source_path, sensitivity, period_limits,
                       options, time_offset_s: float = 0.0, windowed: bool = False) -> AnalysisResult:
    """:func:`analyse` of the whole of ``rec`` (times in messages offset by ``time_offset_s``, s:
    a window's start in the recording it was cut from)."""
    t0 = float(time_offset_s)
    from .. import load_params

    rec.require(("P1", "P2"), where=_source_path(rec, source_path))
    params = params if params is not None else load_params()
    model = PistonModel.from_params(params)
    fs = rec.fs
    source, sha256 = _source_info(rec, source_path)
    where = source["file"]
    notices = []                # every warning issued, for summary.warnings (the report shows them)
    _check_simulation_parameters(rec, params, where, notices)
    for ch in ("P1", "P2"):
        unit = rec.info[ch].unit if ch in rec.info else "Pa"
        if unit != "Pa" and sha256 is None:         # built in memory, e.g. from arrays in a notebook
            raise ChannelError(f"'{where}': {ch} is stored in '{unit}', not in gauge Pa as the analysis takes: build the "
                               f"Recording from {ch} * pipeline.units.factor_to_pa('{unit}') with "
                               f"ChannelInfo('{ch}', 'Pa'), or read the export with pipeline.read.")
        if unit != "Pa":
            raise ChannelError(f"'{where}': {ch} is stored in '{unit}', not in gauge Pa as a drillproc recording "
                               "must be; the file is damaged or was not written by drillproc ingest. Re-run "
                               "drillproc ingest on the source.")
    _check_duplicate_channels(rec, where, notices)
    p1, own = _read(rec, "P1")
    n_nan1 = int(p1.size - np.count_nonzero(np.isfinite(p1)))
    p1, own, runs1 = _mask_held(p1, own, fs)
    if not np.isfinite(p1).any():
        raise AnalysisError(f"'{where}': P1 holds no finite sample (all NaN or infinite); check the export and "
                            "the channel mapping (drillproc info). No results were written.")
    p1, n_out1 = _clean(p1, overwrite=own)
    p2_raw, own = _read(rec, "P2")
    n_nan2 = int(p2_raw.size - np.count_nonzero(np.isfinite(p2_raw)))
    p2_raw, own, runs2 = _mask_held(p2_raw, own, fs)
    nonfinite2 = not np.isfinite(p2_raw).all()
    if nonfinite2 and not np.isfinite(p2_raw).any():
        raise AnalysisError(f"'{where}': P2 holds no finite sample (all NaN or infinite); check the export and "
                            "the channel mapping (drillproc info). No results were written.")
    # before the strikes are looked for: an inverted P2 is a mirror image the detector may still time
    _check_signs({ch: _percentiles(x, [1, 99]) for ch, x in (("P1", p1), ("P2", p2_raw))}, float(params.P_in), where)
    _check_chambers_move_apart(p1, p2_raw, where)
    detection = detect_strikes(p2_raw, fs, channel="P2", p1=p1, overwrite=own and not nonfinite2,
                               p_out=float(params.P_out))
    strikes = detection.strikes
    duration = p2_raw.size / fs
    # a window's messages name it and give times on the recording's clock (they said "the recording lasts
    # 0.02 s" of --start 0.5 --stop 0.52, and a strike at 1.1975 s "at 0.0075 s": session 19's review)
    span = (f"the window analysed ({t0:.6g}-{t0 + duration:.6g} s of the recording) lasts" if windowed
            else "the recording lasts")
    if (strikes.size == 0 and (detection.period_s is None or duration < SHORT_RECORDING_S)
            and 0.5 * duration < PERIOD_RANGE_S[1]
            and np.ptp(np.nanpercentile(p2_raw, [5, 95])) > 20.0 * detection.noise_pa):
        # too short for the period estimate (and P2 swings far beyond its noise, as a striking drill's
        # does): the detector looked for no strike at all, or timed its period on the bumps after a
        # strike (half a cycle of the simulator said "check that P2 is the rear-chamber pressure")
        raise AnalysisError(f"'{where}': 0 strikes found in channel P2: {span} {duration:.4g} s, too "
                            "short for the detector, which finds strikes one per period and so needs the "
                            f"pattern to show twice: a {'window' if windowed else 'recording'} longer than two "
                            "periods, which holds at least "
                            f"the 2 strikes one cycle needs. P2: {detection.observed}. No results were written.")
    if strikes.size == 0:
        def rate(w):
            return (f"; the sample rate, {fs:g} Hz, is far below the tens of kHz a strike needs: check it (drillproc "
                    f"info) and re-ingest with the right {w['given']('fs')}" if fs < 10e3 else "")

        raise worded(AnalysisError, lambda w: f"No strike found in channel P2 of '{where}': {detection.observed}. A "
                     "strike shows as a sharp rear-chamber pressure spike at the piston's rebound; check that P2 is "
                     "the rear-chamber pressure ("
                     + _cli_or(w, "drillproc ingest --channel P2=<source name>",
                               f"{w['given']('channel_map', 'P2', '<source name>')} at ingest")
                     + f") and that the drill was striking{rate(w)}. No results were written.")
    if strikes.size == 1:
        def advice(w):
            if duration < 2.0 * PERIOD_RANGE_S[1]:
                return (f"{span} {duration:.4g} s: analyse a longer window "
                        f"({_cli_or(w, '--start / --stop', w['window']())})" if windowed
                        else "analyse a longer recording")
            # was "analyse a longer recording" for 4.9 s of the bundled sample ingested with --fs 50000
            return (f"the {duration:.4g} s analysed hold at least two cycles of any drill (periods of "
                    f"{PERIOD_RANGE_S[0] * 1e3:g}-{PERIOD_RANGE_S[1] * 1e3:g} ms), so P2 is not the rear-chamber "
                    f"pressure or the sample rate ({fs:g} Hz) is not the recording's: check both with drillproc "
                    f"info and re-ingest with {w['given']('channel_map')}, or with the right {w['given']('fs')} "
                    "(or none)")

        raise worded(AnalysisError, lambda w: f"Only one strike found in channel P2 of '{where}' (at "
                     f"{t0 + strikes[0] / fs:.4f} s): {detection.observed}. At least two strikes are needed to close "
                     f"a cycle; {advice(w)}. No results were written.")
    labels = {ch: rec.info[ch].original_unit for ch in ("P1", "P2") if ch in rec.info}   # units in the source
    _check_cycle(p1, detection.cleaned, int(strikes.size), duration, float(params.P_out), float(params.P_in), where,
                 labels=labels)
    _check_cycle_swings(p1, detection.cleaned, strikes, fs, float(params.P_out), float(params.P_in), where)
    n_kink = int(np.count_nonzero(detection.criterion == P1_KINK))
    if n_kink and fs < P1_KINK_MIN_FS:
        _warn(notices, f"{where}: {n_kink} of {strikes.size} strikes are timed from P1's expansion kink (the rear "
                       f"chamber sits at the cavitation floor), which needs at least {P1_KINK_MIN_FS / 1e3:.0f} kHz "
                       f"to be told from the front chamber's ringing; at {fs / 1e3:.3g} kHz they may be several "
                       "samples off either way and the impact velocity several % off, beyond the stated "
                       "uncertainty (on the simulator: 0.3 ms late and -4.4 % at 25.6 kHz, 0.8 ms early and "
                       "+10.8 % at 10 kHz). Record at 102.4 kHz or more.")
    if fs < AUDITED_MIN_FS:
        _warn(notices, f"{where}: recorded at {fs / 1e3:.4g} kHz, below the {AUDITED_MIN_FS / 1e3:.4g} kHz down to "
                       "which the strike rules were audited on the simulator's what-if points; at 51.2 kHz that "
                       "audit found 5-6 % of the points off by 0.1-0.4 % in impact velocity with no other "
                       "warning, every strike within 1-2 samples (1,710 rows). Check the strikes on the figures, "
                       "or record at 102.4 kHz or more (204.8 kHz, as the paper).")
    _check_hum({"P1": p1, "P2": p2_raw}, fs, detection.period_s, where, notices)
    n_amb, n_miss = (int(detection.thresholds.get(k, 0)) for k in ("p1_kink_ambiguous", "p1_kink_missing"))
    # strikes where P1 does not swing (a dead sensor, warned of below) have no kink to find
    period_n = int(round(detection.period_s * fs))
    # (P2 as the detector saw it, its missing samples, dropouts included, NaN again: not judged)
    p2_seen = np.where(np.isfinite(p2_raw), detection.cleaned, np.nan) if nonfinite2 else detection.cleaned
    still = {ch: _still_stretches(x, period_n) for ch, x in (("P1", p1), ("P2", p2_seen))}
    del p2_seen
    n_dead = sum(int(np.count_nonzero((strikes >= a) & (strikes < b))) for a, b in still["P1"])
    n_miss = max(0, n_miss - n_dead)
    if n_amb + n_miss >= max(2, 0.1 * strikes.size):   # weak, contested or missed P1 kinks (P2 at its floor)
        _warn(notices, f"{where}: P1's expansion kink barely stands out of the noise on {n_amb + n_miss} of "
                       f"{strikes.size} strikes ({n_miss} left at the late P2 onset); they may be timed up to ~0.5 ms "
                       "late (strike_timing_std_s says how far). Record with less P1 noise or at a higher sample rate.")
    n_beside = int(detection.thresholds.get("p1_kink_beside_rebound_knees", 0))
    if n_beside:                 # strikes.REBOUND_RETRY_NOISE_SIGMA
        _warn(notices, f"{where}: {n_beside} of {strikes.size} strikes are timed from P1's expansion kink on the rear "
                       f"chamber's cavitation floor, while {detection.thresholds['rebound_knee_strikes']} are timed at "
                       "the knee of P2's rebound spike (the rear chamber on supply or being vented at the strike); "
                       "the spool is at the same point of its stroke at every strike of a steady recording, so those "
                       "may be rebounds whose knee was not recognised, timed at the rear chamber's refill 0.5-1.5 ms "
                       "later (impact velocity up to several % low). Check them on the figures.")
    n_onset = int(np.count_nonzero(detection.criterion == P2_ONSET))
    if n_onset and fs < P2_ONSET_MIN_FS:
        _warn(notices, f"{where}: {n_onset} of {strikes.size} strikes are timed from the onset of P2's rebound spike, "
                       f"which needs at least {P2_ONSET_MIN_FS / 1e3:.0f} kHz to be timed within a sample; at "
                       f"{fs / 1e3:.3g} kHz the spike's rise spans too few samples and the onsets were found up to "
                       "~0.5 ms early on constructed recordings (impact velocity +0.9 % on average at 25.6 kHz, "
                       "+4.3 % at 12.8 kHz), beyond the stated uncertainty. Record at 102.4 kHz or more.")
    # only a striking drill has chambers that reach the supply pressure: checked once strikes are found
    levels = _check_levels(p1, detection.cleaned, float(params.P_in), where, notices, precharge_pa=float(params.P_h0),
                           labels=labels)
    if not (runs2.kind == "bottom").any():       # a bottom rail is warned of as such below
        _check_p2_floor(detection.thresholds, where, notices, float(params.P_out))
    # P2 with isolated outliers replaced (as the detector saw it); non-finite samples stay NaN so
    # that their cycles are rejected
    p2 = detection.cleaned
    detection.cleaned = None
    if nonfinite2:
        p2 = np.where(np.isfinite(p2_raw), p2, np.nan)
    n_out2 = detection.n_outliers_replaced
    del p2_raw

    # --- cycles: partial ends and abnormal periods ---------------------------------------------------
    rejected = []
    if strikes[0] > 0:
        rejected.append({"start_time_s": 0.0, "end_time_s": strikes[0] / fs,
                         "reason": "partial cycle before the first strike (the recording starts mid-cycle)"})
    intervals = np.diff(strikes)
    median = float(np.median(intervals))
    n_cycles_all = intervals.size
    cycle_ok = np.ones(n_cycles_all, dtype=bool)
    reasons = [None] * n_cycles_all
    for i in np.flatnonzero(_off_period(intervals, period_limits)):
        ratio = intervals[i] / median
        why = ("a strike was probably missed or the drill paused" if ratio > 1 else
               "a spurious strike or a disturbed cycle")
        reasons[i] = (f"period {intervals[i] / fs * 1e3:.2f} ms is {ratio:.2f}x the median period "
                      f"{median / fs * 1e3:.2f} ms ({why})")
        cycle_ok[i] = False
    for i, why in _gap_strike_reasons(p1, p2, strikes, fs, t0).items():
        if cycle_ok[i]:
            reasons[i] = why
            cycle_ok[i] = False
    for i, why in _swing_reasons(p1, p2, strikes, float(params.P_out), float(params.P_in)).items():
        if cycle_ok[i]:
            reasons[i] = why
            cycle_ok[i] = False
    for i, why in _still_reasons(still, strikes, fs, period_n, t0).items():
        if cycle_ok[i]:
            reasons[i] = why
            cycle_ok[i] = False
    _warn_still(still, strikes, fs, where, notices, t0)
    candidates = np.flatnonzero(cycle_ok)
    work = Workspace()          # scratch shared by every reconstruction of this recording
    vel = reconstruct_velocity(p1, p2, strikes, fs, model, traces=True, n_samples=rec.n_samples,
                               cycles=candidates, workspace=work)
    for j, ci in enumerate(candidates):
        if vel.reason[j] is not None:
            reasons[ci] = vel.reason[j]
            cycle_ok[ci] = False
    secondary = _secondary_strikes(p1, p2, strikes, candidates, vel, fs, model, detection,
                                   chambers=(float(params.K_e), float(params.V_10), float(params.V_20)))
    # a cycle that fails on a dropout (held runs set to NaN) says so, naming the channel and the reading
    dropouts = {}
    for ch, runs, n_nan in (("P1", runs1, n_nan1), ("P2", runs2, n_nan2)):
        entry = _held_summary(ch, runs, fs, n_nan, t0)
        if entry is None:
            continue
        dropouts[ch] = entry
        held = runs.kind == "held"
        a, b, val = runs.starts[held], runs.stops[held], runs.values[held]
        if n_nan:
            x_in = p1 if ch == "P1" else p2          # P2 with its missing samples NaN again
            gap = ~np.isfinite(x_in[:strikes[-1]])
            hit = set(np.flatnonzero(np.add.reduceat(gap, strikes[:-1])).tolist()) if gap.size else set()
            # and the cycles of a strike found at a gap's edge, rejected as well: a gap over a strike was
            # warned of as "1 of the 50 cycles" while 2 were rejected (session 19's ingest review)
            hit |= set(_gap_strike_reasons(x_in, x_in, strikes, fs, t0))
            n_hit = len(hit)
            _warn(notices, f"{where}: {ch} has {n_nan} missing samples (NaN or infinite; {100 * n_nan / x_in.size:.2f} % "
                           f"of the samples): {n_hit} of the {strikes.size - 1} cycles between the strikes found "
                           "contain missing samples or end at a strike next to them, and are rejected"
                           + (" (no strike can be found where P2 is missing)" if ch == "P2" else "")
                           + "; the results are from the rest.")
        if not held.any():
            continue
        first = np.searchsorted(b, strikes[:-1], side="right")     # the first run ending after a cycle's start
        hit_cycles = []
        for ci in range(n_cycles_all):
            k = first[ci]
            if k < a.size and a[k] < strikes[ci + 1]:
                hit_cycles.append(ci)
                if not cycle_ok[ci] or vel_nonfinite(reasons[ci]):
                    cycle_ok[ci] = False
                    reasons[ci] = (f"{ch} holds one reading ({val[k] / 1e6:.3f} MPa) for {(b[k] - a[k]) / fs * 1e3:.2f} ms "
                                   f"from {t0 + a[k] / fs:.4f} s: a dropout (loose connector or dead channel), "
                                   "treated as missing")
        entry["cycles_affected"] = len(hit_cycles)
        span = (f"{t0 + a[0] / fs:.4f}-{t0 + b[0] / fs:.4f} s" if a.size == 1 else
                f"the first {t0 + a[0] / fs:.4f}-{t0 + b[0] / fs:.4f} s, the longest {float(np.max(b - a)) / fs * 1e3:.2f} ms")
        _warn(notices, lambda w: f"{where}: {ch} holds one reading for {entry['held_ms']:.2f} ms in {a.size} run"
                       f"{'s' if a.size > 1 else ''} of {HELD_MIN_RUN} or more samples ({span}; "
                       f"{100 * entry['held_fraction']:.2f} % of the samples), off its maximum and minimum: a "
                       "sensor with noise never repeats a reading so long, so this is a dropout (a loose connector, "
                       "a dead channel, an acquisition holding its last value). Those samples are treated as "
                       f"missing and the {len(hit_cycles)} cycle{'s' if len(hit_cycles) != 1 else ''} that contain "
                       f"them {'are' if len(hit_cycles) != 1 else 'is'} rejected. Check {ch}'s cable and connector, "
                       f"or analyse the intact part with {w['window']()}.")
    for ci in np.flatnonzero(~cycle_ok):
        rejected.append({"cycle": int(ci), "start_time_s": strikes[ci] / fs, "end_time_s": strikes[ci + 1] / fs,
                         "reason": reasons[ci]})
    if strikes[-1] < rec.n_samples - 1:
        rejected.append({"start_time_s": strikes[-1] / fs, "end_time_s": rec.n_samples / fs,
                         "reason": "partial cycle after the last strike (the recording ends mid-cycle)"})
    good = np.flatnonzero(cycle_ok)
    if good.size == 0:
        said = _reason_summary([r["reason"] for r in rejected if "cycle" in r])
        raise worded(AnalysisError, lambda w: f"'{where}': {strikes.size} strikes found in P2 but no cycle could be "
                     f"analysed: {said}. If every cycle fails eq. 11/27, P1 and P2 are probably swapped or not the "
                     "piston's front and rear chambers, or the parameter file is not this drill's: check "
                     "with drillproc info and re-ingest with "
                     + _cli_or(w, "--channel P1=<source name> --channel P2=<source name>, or pass --params",
                               "channel_map={'P1': '<source name>', 'P2': '<source name>'}, or pass "
                               "params=pipeline.load_params(path) of this drill's parameter file")
                     + (f"; and the sample rate, {fs:g} Hz, is far below the tens of kHz a strike needs: "
                        f"check it (drillproc info) and re-ingest with the right {w['given']('fs')}" if fs < 10e3
                        else "")
                     + ". No results were written.")
    if good.size == 1:
        _warn(notices, f"{where}: only one cycle could be analysed: its values are reported without a spread "
                       "or a 95 % interval (ci95 null). Record more cycles for a statistic.")
    pos_in_vel = np.searchsorted(candidates, good)
    v_imp = vel.impact_velocity[pos_in_vel]
    v_reb = vel.rebound_velocity[pos_in_vel]

    # --- per-cycle table -----------------------------------------------------------------------------------
    import pandas as pd

    starts, stops = strikes[good], strikes[good + 1]
    period = (stops - starts) / fs
    energy = impact_energy(model.m_p, v_imp)
    table = {
        "cycle": good, "start_sample": starts, "end_sample": stops,
        "start_time_s": starts / fs, "end_time_s": stops / fs, "period_s": period,
        "rebound_velocity_m_s": v_reb, "impact_velocity_m_s": v_imp, "impact_energy_j": energy,
        "impact_power_w": energy / period, "stroke_m": vel.stroke[pos_in_vel],
    }
    table["p1_min_pa"], table["p1_max_pa"] = segment_extrema(p1, starts, stops)
    table["p2_min_pa"], table["p2_max_pa"] = segment_extrema(p2, starts, stops)
    p1_noise = detection.thresholds.get("p1_noise_pa")
    p1_noise = float(p1_noise) if p1_noise is not None else noise_std(p1)
    p1_level, p1_n, p1_level_noise = _p1_floor(p1, starts, stops, fs, p1_noise, float(params.P_out))
    if (runs1.kind == "bottom").any():
        p1_level = None
    for ch, x, sig in (("P1", p1, p1_noise), ("P2", p2, float(detection.noise_pa))):
        _check_zero_stability(ch, x, starts, stops, fs, sig, where, notices, t0)
    _check_front_chamber(rec, p1, p2, starts, stops, fs, where, notices)
    _check_floor_offset("P1", p1_level, p1_n, p1_level_noise,
                        "the front chamber sits flat at its floor, its lowest level in the cycle", where, notices)
    for ch, sig in (("P1", p1_noise), ("P2", float(detection.noise_pa))):
        _check_far_below_vacuum(ch, table[f"{ch.lower()}_min_pa"], sig, where, notices)
    cav = {"threshold_pa": CAVITATION_PA, "band_pa": {}, "coverage": {}, "floor_level_pa": {}, "smoothing_samples": None,
           "method": ("time per cycle where the moving average of the channel over smoothing_samples "
                      "lies at or below threshold_pa + band_pa, the band being the sensor zero "
                      f"tolerance {CAVITATION_OFFSET_PA / 1e6:g} MPa plus {CAVITATION_NOISE_K:g} standard "
                      f"deviations of the averaged noise, at most {CAVITATION_BAND_MAX_PA / 1e6:g} MPa; the count "
                      "is divided by coverage, the fraction of the floor's averaged readings within the band")}
    clipping = {"min_run_samples": CLIP_MIN_RUN, "channels": {}, "not_judged": []}
    # what a valve chamber's swing and level are judged against: the measured supply level, else the parameter
    # file's; a valve chamber's high level is 0.85-0.87 of it on the bundled sample and the simulator
    valve_level_ratio_max = 3.0
    supply_level = math.sqrt(levels["P1_high_level_pa"] * levels["P2_high_level_pa"])
    if not (np.isfinite(supply_level) and supply_level > 0):
        supply_level = float(params.P_in)
    block = 1 << 20
    for key, ch in CHAMBERS.items():
        rail = TopRail()
        if ch in ("P1", "P2"):
            x = p1 if ch == "P1" else p2
            floor = FloorTime(fs)
            for a in range(0, x.size, block):
                floor.add(a, x[a:a + block])
            rail.add_array(x)
        elif ch in rec:   # valve chambers: read in blocks
            floor = FloorTime(fs)
            step, every = max(1, rec.n_samples // 250_000), []
            scan = HeldScan()
            for a, b in rec.iter_chunks([ch]):
                floor.add(a, b[ch])
                rail.add(a, b[ch])
                scan.add(a, b[ch])
                # a copy: a view of the block would keep the whole block, so the channel, in memory
                every.append(np.array(b[ch][(-a) % step::step], dtype=np.float64))
            q1, q99 = _percentiles(np.concatenate(every), [1, 99], max_samples=np.inf)
            _check_signs({ch: np.array([q1, q99])}, float(params.P_in), where)
            held_runs = scan.held()
            if held_runs:
                total = sum(b_ - a_ for a_, b_, _ in held_runs)
                a0, b0, v0 = held_runs[0]
                dropouts[ch] = {"held_runs": len(held_runs), "held_ms": total / fs * 1e3,
                                "held_fraction": total / rec.n_samples, "missing_samples": 0,
                                "held_intervals_s": [[t0 + u / fs, t0 + v / fs, w] for u, v, w in held_runs[:20]]}
                _warn(notices, f"{where}: {ch} holds one reading for {total / fs * 1e3:.2f} ms in {len(held_runs)} run"
                               f"{'s' if len(held_runs) > 1 else ''} of {HELD_MIN_RUN} or more samples (the first "
                               f"{t0 + a0 / fs:.4f}-{t0 + b0 / fs:.4f} s at {v0 / 1e6:.3f} MPa; "
                               f"{100 * total / rec.n_samples:.2f} % of the samples): a dropout (a loose connector, a "
                               f"dead channel); only the cavitation summary uses {ch}, whose times per cycle count the "
                               f"held reading as the chamber's. Check {ch}'s cable and connector.")
            factor = high_level(np.concatenate(every)) / supply_level
            if np.isfinite(factor) and factor > valve_level_ratio_max:
                # P3 in bar labelled MPa (184 MPa) was warned of only as a zero offset of -0.81 MPa (its
                # floor, read 10x): P1 and P2 had a unit check, P3 and P4 none (session 22's audit). Only
                # above: a valve chamber far below the supply is a dead sensor as often (the swing check)
                _warn(notices, lambda w: f"{where}: {ch} ({key.replace('_', ' ')} chamber) reaches "
                               f"{factor * supply_level / 1e6:.3g} MPa in its high state, {factor:.3g}x the supply "
                               f"level of {supply_level / 1e6:.3g} MPa "
                               "(P1 and P2's high state), which a valve chamber does not exceed: it is probably in "
                               f"the wrong unit{_unit_hint(factor)}, so its cavitation time is not reported; only the "
                               f"cavitation summary uses {ch}. Check it with drillproc info and re-ingest with "
                               f"{w['given']('units', ch, '<unit>')}.")
                table[f"cavitation_{key}_ms"] = np.full(len(starts), np.nan)
                continue
            if q99 - q1 < VALVE_SWING_MIN_REL * supply_level:
                # a valve chamber that does not follow the cycle: a sensor reading ~0 with noise sits
                # inside the floor's band, and was reported at the floor for 95 % of every cycle
                _warn(notices, lambda w: f"{where}: {ch} ({key.replace('_', ' ')} chamber) swings only "
                               f"{(q99 - q1) / 1e6:.2f} "
                               f"MPa (1-99 %) against a supply level of {supply_level / 1e6:.3g} MPa (P1 and P2's high "
                               "state): it does not follow "
                               f"the valve's cycle (a dead, disconnected or wrongly mapped sensor), so its cavitation "
                               f"time is not reported; only the cavitation summary uses {ch}. Check {ch}'s sensor and "
                               f"the channel mapping ({w['given']('channel_map', ch, '<source name>')}).")
                table[f"cavitation_{key}_ms"] = np.full(len(starts), np.nan)
                continue
        else:
            continue
        ms = floor.per_cycle(starts, stops) * 1e3
        table[f"cavitation_{key}_ms"] = ms
        cav[f"{key}_ms_per_cycle"] = describe(ms)
        cav["band_pa"][ch] = float(floor.band_pa)
        cav["coverage"][ch] = floor.coverage()
        cav["smoothing_samples"] = floor.n
        level = floor.level_pa()
        if level is not None:
            cav["floor_level_pa"][ch] = level
        # an offset floor is a plateau: its readings spread by about the noise (a dip through the
        # band, such as a constructed P1 that carries P2's force, is not a floor)
        flat = level is not None and floor.level_spread_pa() <= 2.0 * floor.noise_pa + CAVITATION_OFFSET_PA
        # beyond 3 standard errors of the level too: on 2-3 cycles of the bundled sample (P1 offset
        # −0.006 MPa) the median of its ~15-30 floor readings fell to −0.17 MPa in 33 of ~480 windows
        if flat and level < VACUUM_PA - CAVITATION_OFFSET_PA - 3.0 * floor.level_noise_pa():
            effect = ("eq. 11 sees that offset as a constant force A·ΔP, so the impact velocity is biased "
                      "beyond the uncertainty budget's ±0.05 MPa" if ch in ("P1", "P2")
                      else "only the cavitation summary uses this channel")
            _warn(notices, f"{where}: {ch} reads {level / 1e6:.3f} MPa where it sits at its floor "
                           f"({float(np.mean(ms)):.2f} ms per cycle), below absolute vacuum "
                           f"({VACUUM_PA / 1e6:.3f} MPa gauge): its zero is probably offset, by about "
                           f"{(level - CAVITATION_PA) / 1e6:+.2f} MPa if that is the cavitation floor "
                           f"(−0.09 MPa); {effect}. Check the sensor's zero (with the drill stopped it "
                           "reads 0 MPa gauge).")
        runs = {"P1": runs1, "P2": runs2}.get(ch)
        # a noisy channel's repeats outside its rails and dropouts decide whether it is judged (a
        # bottom-clipped P2 repeats its floor reading in 15 % of its samples, which hid a top rail)
        held, per_cycle_s, total_s = rail.result(starts, stops, fs,
                                                 judged=runs.judged if runs is not None and runs.judged else None)
        table[f"clipped_{key}_ms"] = per_cycle_s * 1e3
        if not rail.judged:
            clipping["not_judged"].append(ch)
        if held is not None:
            n_hit = int(np.count_nonzero(per_cycle_s))
            n_total = rec.n_samples
            clipping["channels"][ch] = {"rail_pa": held, "total_ms": total_s * 1e3,
                                        "fraction_of_samples": total_s * fs / n_total,
                                        "cycles_affected": n_hit, "cycles": int(starts.size)}
            effect = ("eq. 11 sees less force than acted, so those cycles' velocities are biased"
                      if ch in ("P1", "P2") else "only the cavitation summary uses this channel")
            _warn(notices, f"{where}: {ch} is held at {held / 1e6:.3f} MPa, its maximum, for {total_s * 1e3:.2f} ms "
                           f"in runs of {CLIP_MIN_RUN} or more samples ({100 * total_s * fs / n_total:.2f} % of the "
                           f"samples; {n_hit} of {starts.size} analysed cycles): "
                           f"the sensor's range was probably exceeded; {effect} (cycles.csv: clipped_{key}_ms; "
                           "on the bundled sample P2 held for 3.4 / 18.6 / 30.5 % of the samples moved the impact "
                           "velocity by −0.15 / −2.4 / −6.0 %, P1 for 2.4 / 11.7 % by +0.15 / +0.88 %). "
                           "Use a sensor with a larger range.")
        if runs is not None and (runs.kind == "bottom").any():
            bottom = runs.kind == "bottom"
            ra, rb = runs.starts[bottom], runs.stops[bottom]
            low = float(runs.values[bottom][0])
            per_cycle = _samples_in_runs(ra, rb, stops) - _samples_in_runs(ra, rb, starts)
            table[f"clipped_low_{key}_ms"] = per_cycle / fs * 1e3
            n_low = int(np.sum(rb - ra))
            n_hit = int(np.count_nonzero(per_cycle))
            clipping.setdefault("bottom", {})[ch] = {"rail_pa": low, "total_ms": n_low / fs * 1e3,
                                                     "fraction_of_samples": n_low / rec.n_samples,
                                                     "cycles_affected": n_hit, "cycles": int(starts.size)}
            area = "A1" if ch == "P1" else "A2"
            _warn(notices, f"{where}: {ch} is held at {low / 1e6:.3f} MPa, its minimum, for {n_low / fs * 1e3:.2f} ms "
                           f"in runs of {CLIP_MIN_RUN} or more samples ({100 * n_low / rec.n_samples:.2f} % of the "
                           f"samples; {n_hit} of {starts.size} analysed cycles): the sensor cannot read below that "
                           f"(its range ends there), so the chamber's readings beneath it, such as the cavitation "
                           f"floor at −0.09 MPa, read as {low / 1e6:.3f} MPa; eq. 11 sees up to "
                           f"{area}·{(low - CAVITATION_PA) / 1e6:.2f} MPa more force there, so those cycles' "
                           f"velocities are biased (cycles.csv: clipped_low_{key}_ms). Use a sensor whose range "
                           "covers −0.1 MPa gauge (a compound or absolute sensor).")
    table["strike_timing_std_s"] = detection.timing_std_samples[good] / fs
    table["strike_criterion"] = detection.criterion[good]
    table["end_strike_criterion"] = detection.criterion[good + 1]
    table["solver_segments"] = vel.n_segments[pos_in_vel]
    # a secondary strike found inside the cycle (the cycle split there: :func:`_secondary_strikes`)
    sec_t, sec_v = np.full(good.size, np.nan), np.full(good.size, np.nan)
    row_of = {int(c): r for r, c in enumerate(good)}
    for f in secondary:
        if f["kind"] == "found" and f["cycle"] in row_of:
            sec_t[row_of[f["cycle"]]] = f["split_at"] / fs
            sec_v[row_of[f["cycle"]]] = f["v_secondary"]
    table["secondary_strike_time_s"], table["secondary_impact_velocity_m_s"] = sec_t, sec_v
    cycles = pd.DataFrame(table)
    _warn_secondary(secondary, set(int(c) for c in good), len(good), float(model.m_p), fs, t0, where, notices)

    # --- summary ---------------------------------------------------------------------------------------------
    # The frequency is that of the accepted cycles, 1 / mean period, so that it, the power and their
    # intervals describe the same cycles: a rejected interval (a missed strike, a pause in drilling)
    # would otherwise lengthen the time span without adding a cycle. The strike rate over the whole
    # recording is reported beside it.
    per = describe(period)
    frequency = 1.0 / per["mean"]
    strike_rate = (strikes.size - 1) / ((strikes[-1] - strikes[0]) / fs)
    freq_ci = [1.0 / per["ci95"][1], 1.0 / per["ci95"][0]] if per["ci95"] and per["ci95"][0] > 0 else None
    e_stat = describe(energy)
    power = e_stat["mean"] * frequency
    pw = describe(energy / period)
    summary = {
        "kind": "analysis", "synthetic": bool(rec.synthetic), "drillproc_version": _version(),
        "drillproc_commit": source_commit(), "created": now_iso(), "source": source,
        "n_strikes": int(strikes.size), "n_cycles": int(good.size),
        "n_cycles_rejected": int(sum(1 for r in rejected if "cycle" in r)),
        "n_partial_cycles": int(sum(1 for r in rejected if "cycle" not in r)),
        "rejected": _jsonable(rejected),
        "impact_velocity_m_s": describe(v_imp), "rebound_velocity_m_s": describe(v_reb),
        "impact_energy_j": e_stat, "period_s": per,
        "impact_frequency_hz": float(frequency), "strike_rate_hz": float(strike_rate),
        "impact_power_w": float(power), "impact_power_ci95_w": pw["ci95"],
        "cavitation": cav,
        "clipping": clipping,
        "dropouts": dropouts,
        "warnings": notices,
        "parameters": _jsonable(params.as_dict()),
        # the SI unit of each, as the parameter file documents it (the keys are the file's names, which
        # name no unit: session 25's output audit)
        "parameter_units": units_of(params),
        "parameter_sources": list(params.sources),
        "parameter_files": parameter_files(params),
        "derived_parameters": {"A1_m2": model.A1, "A2_m2": model.A2, "K_p_kg_s": model.K_p,
                               "seal_coefficients": {"c1_m2": model.seal[0], "c2_m2": model.seal[1],
                                                     "c0_n": model.seal[2]}},
        "detector": {"period_s": detection.period_s, "noise_pa": detection.noise_pa,
                     "thresholds": _jsonable(detection.thresholds),
                     "timing_std_s": describe(detection.timing_std_samples / fs),
                     "strike_criteria": {c: int(np.count_nonzero(detection.criterion == c))
                                         for c in (P2_ONSET, P1_KINK)},
                     "rejected_candidates": detection.rejected,
                     "outliers_replaced": {"P1": n_out1, "P2": n_out2},
                     "levels": levels, "p1_kink_min_fs_hz": P1_KINK_MIN_FS,
                     "p2_onset_min_fs_hz": P2_ONSET_MIN_FS, "audited_min_fs_hz": AUDITED_MIN_FS},
    }
    if freq_ci:
        summary["impact_frequency_ci95_hz"] = freq_ci
    if sensitivity:
        splits = {f["cycle"]: f["split_at"] for f in secondary if f["kind"] == "found"}
        summary["uncertainty"] = _sensitivity(p1, p2, strikes, good, fs, model, v_imp, rec.n_samples, work,
                                              criterion=detection.criterion, splits=splits, period=period)
    if sha256 is not None:
        source["sha256"] = sha256.result()
    entry = history_entry("pipeline.analysis.analyse", options or {}, input_sha256=source["sha256"],
                          input_file=source["file"], parameter_sources=list(params.sources))
    summary["history"] = list(_jsonable(rec.history)) + [entry]
    summary = _jsonable(summary)
    validate(summary, "summary", what="summary.json")
    excerpt = _excerpt(p1, p2, vel.velocity, strikes, good, fs)
    return AnalysisResult(summary=summary, cycles=cycles, velocity=vel.velocity, displacement=vel.displacement,
                          strikes=strikes, rejected=rejected, detection=detection, fs=fs,
                          synthetic=bool(rec.synthetic), source_header=dict(rec.header),
                          source_provenance=dict(rec.provenance), excerpt=excerpt)


def _analyse_window(rec: Recording, params, window, *, source_path, **kw) -> AnalysisResult:
    """:func:`analyse` of ``[start_s, stop_s)`` of ``rec``, its results in the whole recording's time base."""
    source_path = _source_path(rec, source_path)
    where = str(source_path) if source_path is not None else "<in-memory recording>"
    start_s, stop_s = window
    duration = rec.n_samples / rec.fs
    stop_s = duration if stop_s is None else stop_s
    first = (rec.provenance or {}).get("first_sample_time_s")

    def on_the_exports_clock(w: dict, end: str, t: float) -> str:
        # an export whose time column starts at 3.0 s: '--start 3.05' was refused as past the 0.192 s
        # recording without a word of the export's clock (session 22's audit); the window's times stay
        # counted from the first sample
        if not (isinstance(first, (int, float)) and first != 0 and first <= t <= first + duration):
            return ""
        option = _cli_or(w, f"--{end}", "window")
        given = _cli_or(w, f"--{end} {t - first:.6g}", f"{end}_s = {t - first:.6g}")
        return (f" ({option} counts from the recording's first sample, while the export's time column starts at "
                f"{first:g} s: for {t:g} s on the export's clock give {given}.)")

    if math.isfinite(start_s) and start_s >= duration:
        raise worded(AnalysisError, lambda w: f"'{where}': the window starts at {start_s:g} s, but the recording lasts "
                     f"{duration:.6g} s. Choose " + _cli_or(w, "--start", f"start_s of {w['window']()}")
                     + " below that." + on_the_exports_clock(w, "start", start_s))
    if math.isfinite(stop_s) and stop_s > duration + WHOLE_WINDOW_SAMPLES / rec.fs:
        # (within a sample past the end is the end, as a whole-recording window is within a sample of it:
        # '--stop 0.09766' on a 0.09765625 s recording was refused; session 21's verification)
        # was cut to the end without a word: a window assumed longer than the recording went unnoticed
        raise worded(AnalysisError, lambda w: f"'{where}': the window stops at {stop_s:g} s, but the recording lasts "
                     f"{duration:.6g} s. "
                     + _cli_or(w, "Choose --stop at most that, or leave it out to analyse to the end.",
                               f"Choose stop_s of {w['window']()} at most that, or None to analyse to the end.")
                     + on_the_exports_clock(w, "stop", stop_s))
    if not (math.isfinite(start_s) and math.isfinite(stop_s) and 0.0 <= start_s < stop_s):
        raise worded(AnalysisError, lambda w: f"'{where}': the window {start_s:g} to {stop_s:g} s is not an interval "
                     "from 0 s on; give " + _cli_or(w, "--start and --stop", w['window']())
                     + " in s from the recording's first sample, start before stop.")
    a = int(round(start_s * rec.fs))
    b = min(rec.n_samples, int(round(stop_s * rec.fs)))
    if b - a < 2:                   # was refused as "P1 holds no finite sample ... check the export"
        raise AnalysisError(f"'{where}': the window {start_s:.9g} to {stop_s:.9g} s holds {max(0, b - a)} sample"
                            f"{'' if b - a == 1 else 's'} at {rec.fs:g} Hz; give a window of at least three cycles "
                            "(0.1 s at 40 Hz).")
    if a <= WHOLE_WINDOW_SAMPLES and b >= rec.n_samples - WHOLE_WINDOW_SAMPLES:
        # '--start 0 --stop <the end>' is the whole recording: analysed as such, with no window note in the
        # summary and the report (they said "window 0-0.4 s of the 0.4 s recording": session 21)
        return _analyse_recording(rec, params, source_path=source_path, **kw)
    sub = Recording({name: rec.get(name, a, b) for name in rec.channel_names}, rec.fs, list(rec.info.values()),
                    start_time=rec.start_time, header=rec.header, provenance=rec.provenance,
                    history=rec.history, synthetic=rec.synthetic)
    res = _analyse_recording(sub, params, source_path=source_path, time_offset_s=a / rec.fs, windowed=True, **kw)
    # back to the whole recording's samples and times
    shift_s = a / rec.fs
    res.strikes = res.strikes + a
    for col in ("start_sample", "end_sample"):
        res.cycles[col] = res.cycles[col] + a
    for col in ("start_time_s", "end_time_s", "secondary_strike_time_s"):
        res.cycles[col] = res.cycles[col] + shift_s
    for r in res.rejected:
        for key in ("start_time_s", "end_time_s"):
            if key in r:
                r[key] = r[key] + shift_s
        if "reason" in r:
            r["reason"] = r["reason"].replace("the recording starts mid-cycle", "the window starts mid-cycle") \
                                     .replace("the recording ends mid-cycle", "the window ends mid-cycle")
    for name in ("velocity", "displacement"):
        full = np.full(rec.n_samples, np.nan, dtype=getattr(res, name).dtype)
        full[a:b] = getattr(res, name)
        setattr(res, name, full)
    res.excerpt["t"] = res.excerpt["t"] + shift_s
    res.excerpt["strikes_s"] = res.excerpt["strikes_s"] + shift_s
    summary = res.summary
    summary["rejected"] = _jsonable(res.rejected)
    summary["window"] = {"start_s": a / rec.fs, "stop_s": b / rec.fs, "start_sample": a, "stop_sample": b,
                         "recording_duration_s": duration}
    summary["history"][-1]["options"] = {**summary["history"][-1].get("options", {}),
                                         "window_s": [a / rec.fs, b / rec.fs]}
    validate(summary, "summary", what="summary.json")
    return res


#: The drill parameters the analysis reads (eq. 11-12's piston, the chambers' compliance of the
#: cavitation and stroke checks, the supply and return levels of the plausibility checks); the
#: others are the simulator's. tests/test_analysis_parameters.py checks that no other one is read.
ANALYSIS_PARAMETERS = frozenset({
    "m_p", "d_p1", "d_p2", "d_p3", "d_p4", "L_p1", "L_p2", "L_p3", "L_p4", "h_1", "h_2", "h_3", "h_4",
    "mu", "epsilon", "b", "f", "zeta", "s_p", "K_e", "V_10", "V_20", "P_in", "P_out", "P_h0"})


def _check_unread_settings(res: AnalysisResult, assignments) -> None:
    """Warn of ``--set NAME=VALUE`` of parameters the analysis does not read (:data:`ANALYSIS_PARAMETERS`).

    ``analyse --set duration=5 --set seed=3`` was taken without a word, and ``parameter_sources``
    listed them as if they had shaped the results.
    """
    names = []
    for item in assignments or ():
        try:
            name = parse_assignment(item)[0]
        except ParameterError:          # already refused by load_params if malformed
            continue
        names += [n for n in name.split("+") if n not in ANALYSIS_PARAMETERS and n not in names]
    if names:
        one = len(names) == 1
        _warn(res.summary["warnings"],
              f"{res.summary['source']['file']}: --set {', '.join(names)}: {'a parameter' if one else 'parameters'} "
              f"of the simulator that the analysis does not read; {'it changes' if one else 'they change'} "
              "nothing in these results (the analysis reads the piston's mass, diameters, fits, seals and travel, the "
              "chamber volumes, K_e, P_in, P_out and P_h0). Leave "
              f"{'it' if one else 'them'} out, or give {'it' if one else 'them'} to drillproc simulate.",
              stacklevel=4)


def _check_transient(res: AnalysisResult) -> None:
    """Warn of leading / trailing cycles off the steady level (:func:`~.metrics.transient_runs`).

    They are kept: the warning says how far they move the means and gives the ``--start`` /
    ``--stop`` that leaves them out, in s from the recording's first sample. Only cycles that move
    the mean impact velocity or period by more than :data:`~.metrics.TRANSIENT_MATERIAL` half-widths
    of the steady cycles' 95 % interval are warned of; smaller ones are logged (info).
    """
    c = res.cycles
    if c.empty:
        return
    v = c.impact_velocity_m_s.to_numpy()
    period = c.period_s.to_numpy()
    lead, trail = transient_runs([v, period])
    if not (lead or trail):
        return
    steady = np.zeros(c.shape[0], dtype=bool)
    steady[lead:c.shape[0] - trail] = True
    margin = 0.25 * float(np.median(period))
    where = res.summary["source"]["file"]
    shift = 100.0 * (v.mean() / v[steady].mean() - 1.0)
    f_shift = 100.0 * (period[steady].mean() / period.mean() - 1.0)

    def span(x, scale, unit, fmt):
        lo, hi = float(x.min()) * scale, float(x.max()) * scale
        return f"{lo:{fmt}} {unit}" if f"{lo:{fmt}}" == f"{hi:{fmt}}" else f"{lo:{fmt}}-{hi:{fmt}} {unit}"

    def cycles_text(which, k, sl, t0, t1):
        what = f"the {which} cycle" if k == 1 else f"the {which} {k} cycles"
        return (f"{what} ({t0:.3f}-{t1:.3f} s; impact velocity {span(v[sl], 1.0, 'm/s', '.3f')}, period "
                f"{span(period[sl], 1e3, 'ms', '.2f')})")

    parts, options = [], []
    if lead:
        t0, t1 = float(c.start_time_s.iloc[0]), float(c.end_time_s.iloc[lead - 1])
        parts.append(cycles_text("first", lead, slice(None, lead), t0, t1))
        options.append(("start", f"{math.floor((t1 - margin) * 1e3) / 1e3:.3f}"))
    if trail:
        t0, t1 = float(c.start_time_s.iloc[-trail]), float(c.end_time_s.iloc[-1])
        parts.append(cycles_text("last", trail, slice(-trail, None), t0, t1))
        options.append(("stop", f"{math.ceil((t0 + margin) * 1e3) / 1e3:.3f}"))

    ref = _reference_cycles(v, period)
    if not (_material(v, steady, ref) or _material(period, steady, ref)):
        logger.info("analyse: %s lie off the steady level, but move the mean impact velocity by %+.3f %% and the "
                    "frequency by %+.3f %%, within the steady cycles' 95 %% intervals; not warned of",
                    " and ".join(parts), shift, f_shift)
        return
    one = lead + trail == 1
    kind = " and ".join(k for k, n in (("a start-up", lead), ("a shut-down", trail)) if n)
    _warn(res.summary["warnings"], lambda w:
          f"{where}: {' and '.join(parts)} {'lies' if one else 'lie'} off the steady level of the other cycles "
          f"({v[steady].mean():.3f} m/s, {period[steady].mean() * 1e3:.2f} ms), as in {kind} of percussion. "
          f"{'It counts' if one else 'They count'} in the results: with {'it' if one else 'them'} the mean "
          f"impact velocity is {shift:+.2f} % and the frequency {f_shift:+.2f} % off the steady cycles' values. "
          f"If {'it is' if one else 'they are'} not part of the test, re-run with {w['window'](**dict(options))}.",
          stacklevel=4)


def _material(x: np.ndarray, keep: np.ndarray, ref: np.ndarray | None = None) -> bool:
    """Whether the cycles outside ``keep`` move the mean of ``x`` by more than
    :data:`~.metrics.TRANSIENT_MATERIAL` half-widths of the 95 % interval of the cycles in ``ref``
    (default ``keep``) and by more than :data:`~.metrics.TRANSIENT_MATERIAL_MIN_REL` of that mean."""
    mean = float(x[keep].mean())
    shift = abs(float(x.mean()) - mean)
    if shift <= TRANSIENT_MATERIAL_MIN_REL * abs(mean):
        return False
    s = describe(x[keep if ref is None else ref])
    if s["ci95"] is None:
        return True
    return shift > TRANSIENT_MATERIAL * 0.5 * (s["ci95"][1] - s["ci95"][0])


def _reference_cycles(v: np.ndarray, period: np.ndarray) -> np.ndarray | None:
    """The cycles whose 95 % interval judges a start-up, shut-down or interior outlier: those in none
    of the three (:func:`~.metrics.transient_runs`, :func:`~.metrics.interior_outliers`).

    Each check's cycles are judged against an interval that the other check's cycles do not widen:
    a mistimed strike near the end, taken for a shut-down, otherwise hid one in the middle and was
    hidden by it (the what-if audit's seed 6 point 56 at 51.2 kHz: four strikes 0.8-1.25 ms late, the
    mean impact velocity −1.7 % without a warning). None (each check's own cycles) where more than a
    quarter of the cycles are interior outliers or fewer than half remain: the cycles are then not one
    level with a few disturbed ones (a drill alternating between two impact velocities, which
    :func:`_check_alternation` names: seed 23 point 16, 9.68 / 9.82 m/s; seed 6 point 53 at 51.2 kHz,
    every second cycle −1.5 %), and the remaining ones' interval would be one of the levels' alone.
    """
    lead, trail = transient_runs([v, period])
    interior = interior_outliers([v, period])[0]
    ref = np.zeros(v.size, dtype=bool)
    ref[lead:v.size - trail] = True
    ref[interior] = False
    few = 4 * interior.size <= v.size and 2 * int(ref.sum()) >= v.size
    return ref if few and ref.sum() >= 3 else None


#: A strike off the midpoint of its neighbours: the sum of the two periods' deviations from the median
#: within this fraction of the smaller one (a shifted strike leaves the sum at zero).
PAIR_SUM_REL = 0.25
#: ... and both deviations beyond this many of the cycles' own period scatter (and OUTLIER_PERIOD_REL).
PAIR_K = 5.0


def _check_outliers(res: AnalysisResult) -> None:
    """Warn of cycles in the middle of the recording off the level, and of strikes timed unreliably.

    A strike timed late or early (a weak, absent or doubled P2 spike) lengthens one period and
    shortens the next, and moves both cycles' impact velocities by several % (a strike 2.2 ms late
    on the simulator: −16 % and −6 %), while :data:`PERIOD_LIMITS` only rejects a missed or a
    spurious strike. Two signs are judged (:func:`~.metrics.interior_outliers`,
    :func:`~.metrics.off_level`): interior cycles whose impact velocity or period lies off the level,
    warned of when a period is more than :data:`~.metrics.OUTLIER_PERIOD_REL` off or when leaving
    them out moves the mean impact velocity or period by more than
    :data:`~.metrics.TRANSIENT_MATERIAL` half-widths of the other cycles' 95 % interval (otherwise
    logged, info); and strikes whose onset fit reports a timing σ off the strikes' level by more
    than :data:`~.metrics.OUTLIER_TIMING_S`, always warned of. The cycles are kept, as start-up
    cycles are: whether a strike is wrong is decided on the P2 trace.
    """
    c = res.cycles
    if c.empty:
        return
    v = c.impact_velocity_m_s.to_numpy()
    period = c.period_s.to_numpy()
    numbers = c.cycle.to_numpy()
    t0, t1 = c.start_time_s.to_numpy(), c.end_time_s.to_numpy()
    where = res.summary["source"]["file"]
    parts, suspects = [], []
    keep = np.ones(v.size, dtype=bool)
    idx, dev = interior_outliers([v, period])
    if idx.size:
        keep[idx] = False
        items = [f"{int(numbers[i])} ({t0[i]:.4f}-{t1[i]:.4f} s: impact velocity {100 * dev[0, i]:+.1f} %, "
                 f"period {100 * dev[1, i]:+.1f} %)" for i in idx]
        text = ", ".join(items)
        shift = 100.0 * (v.mean() / v[keep].mean() - 1.0)
        f_shift = 100.0 * (period[keep].mean() / period.mean() - 1.0)
        big = bool(np.any(np.abs(dev[1, idx]) > OUTLIER_PERIOD_REL))
        ref = _reference_cycles(v, period)
        if big or _material(v, keep, ref) or _material(period, keep, ref):
            one = idx.size == 1
            parts.append(f"cycle{'' if one else 's'} {text} {'lies' if one else 'lie'} off the level of the other "
                         f"cycles ({float(np.median(v[keep])):.3f} m/s, {float(np.median(period[keep])) * 1e3:.2f} ms; "
                         f"beyond {TRANSIENT_K:g} robust SD and {100 * OUTLIER_MIN_REL:g} %) in the middle of the "
                         f"recording; {'it counts' if one else 'they count'} in the results: with "
                         f"{'it' if one else 'them'} the mean impact velocity is {shift:+.2f} % and the frequency "
                         f"{f_shift:+.2f} % off the other cycles' values")
            # the strikes to look at: those that flagged neighbours share, else both ends of a lone cycle
            for run in np.split(idx, np.flatnonzero(np.diff(numbers[idx]) != 1) + 1):
                suspects += [t0[run[0]], t1[run[0]]] if run.size == 1 else [t1[i] for i in run[:-1]]
        else:
            keep[:] = True
            logger.info("analyse: cycle(s) %s lie off the level of the other cycles, but move the mean impact "
                        "velocity by %+.3f %% and the frequency by %+.3f %%, within their 95 %% intervals; not "
                        "warned of", text, shift, f_shift)
    # a strike timed early or late shortens one period and lengthens the next by as much: adjacent
    # accepted cycles off the median period by more than OUTLIER_PERIOD_REL in opposite directions whose
    # sum is the median's twice. Judged apart from the robust SD, which such strikes blind when they are
    # many (what-if seed 14 point 76 at 51.2 kHz, noise-free: 4 of 16 strikes 5.2 ms early, periods
    # -21.6 / +21.6 %, impact velocities -12.9 / +9.8 %, the mean -1.9 %, and no warning)
    rel = period / float(np.median(period)) - 1.0
    # the cycles' own period scatter from the quietest quarter of them (|N(0, σ)| has its 25th percentile
    # at 0.3186 σ), which strikes shifted in up to three quarters of the cycles leave alone: random scatter
    # of 3 % made such pairs in 99 of 100 runs of 2,500 cycles at a fixed 5 %
    scatter = float(np.quantile(np.abs(rel), 0.25)) / 0.3186 if rel.size >= 8 else math.inf
    limit = max(OUTLIER_PERIOD_REL, PAIR_K * scatter)
    flagged = set(int(i) for i in idx)
    pairs = [i for i in range(v.size - 1) if numbers[i + 1] == numbers[i] + 1
             and abs(rel[i]) > limit and abs(rel[i + 1]) > limit
             and rel[i] * rel[i + 1] < 0
             and abs(rel[i] + rel[i + 1]) < PAIR_SUM_REL * min(abs(rel[i]), abs(rel[i + 1]))
             and not {i, i + 1} <= flagged]
    if pairs:
        ts = [t1[i] for i in pairs]
        items = [f"{t1[i]:.4f} s (cycles {int(numbers[i])}, {int(numbers[i + 1])}: periods {100 * rel[i]:+.1f} / "
                 f"{100 * rel[i + 1]:+.1f} %, impact velocities {100 * (v[i] / np.median(v) - 1):+.1f} / "
                 f"{100 * (v[i + 1] / np.median(v) - 1):+.1f} %)" for i in pairs[:5]]
        more = f" and {len(pairs) - 5} more" if len(pairs) > 5 else ""
        parts.append(f"{count(len(pairs), 'strike')} {'lies' if len(pairs) == 1 else 'lie'} off the midpoint of "
                     f"{'its' if len(pairs) == 1 else 'their'} neighbours: the cycle before is shorter and the one "
                     f"after longer than the median period ({float(np.median(period)) * 1e3:.2f} ms) by as much, or "
                     f"the other way round, at {'; '.join(items)}{more}")
        suspects += ts
    # strikes whose own onset fit is far less certain than the others' (those bounding accepted cycles)
    sigma = res.detection.timing_std_samples / res.fs
    if sigma.size >= 3 and np.isfinite(sigma).any():
        off, _ = off_level([np.where(np.isfinite(sigma), sigma, np.nanmedian(sigma))], TRANSIENT_K, 0.0,
                           OUTLIER_TIMING_S)
        bounding = np.zeros(sigma.size, dtype=bool)
        bounding[numbers] = bounding[numbers + 1] = True
        bad = np.flatnonzero(off & bounding & (sigma > np.nanmedian(sigma)))
        if bad.size:
            ts = res.strikes[bad] / res.fs
            cyc = sorted({int(n) for b in bad for n in (b - 1, b) if n in set(numbers.tolist())})
            one = bad.size == 1
            parts.append(f"the onset fit of the strike{'' if one else 's'} at "
                         f"{', '.join(f'{t:.4f}' for t in ts)} s reports a timing σ of "
                         f"{', '.join(f'{s_ * 1e3:.3f}' for s_ in sigma[bad])} ms against the strikes' median "
                         f"{float(np.nanmedian(sigma)) * 1e3:.4f} ms (beyond {TRANSIENT_K:g} robust SD and "
                         f"{OUTLIER_TIMING_S * 1e3:g} ms), which moves the impact velocity of cycle"
                         f"{'' if len(cyc) == 1 else 's'} {', '.join(map(str, cyc))} by about 1-1.5 % per 0.1 ms")
            suspects += list(ts)
    if not parts:
        return
    _warn(res.summary["warnings"], lambda w:
          f"{where}: {'; and '.join(parts)}. A strike timed late or early (a weak, missing or doubled P2 spike) "
          f"or a disturbed cycle. {_check_strikes_at(suspects, w)}", stacklevel=4)


def _check_strikes_at(times, words: dict) -> str:
    """'Check the P2 trace (and P1) at the strikes at … s; …': what to do about suspect strikes at ``times``, s,
    in ``words`` (:data:`pipeline.errors.WORDS`: ``--stop / --start`` or ``window=``)."""
    ts = sorted({round(float(t), 4) for t in times})
    return (f"Check the P2 trace (and P1) at the strike{'s' if len(ts) > 1 else ''} at "
            f"{', '.join(f'{t:.4f}' for t in ts)} s; if a strike is wrong, analyse the parts before and after "
            f"it with {_cli_or(words, '--stop / --start', words['window']())}.")


def _check_level_shift(res: AnalysisResult) -> None:
    """Warn when the cycles fall into two parts of different level: a step, not AR(1) scatter.

    The 95 % intervals treat the cycles as one level with first-order autoregressive scatter
    (Uncertainty). A change of conditions within the recording (the rock, the feed force, the
    supply pressure, or a step in a sensor's zero) is not that: the mean then mixes two levels, and
    the correlation it induces drives n_eff to its floor, so the interval is neither part's. The
    best split of the impact velocity and of the period (:func:`~.metrics.level_shift`, at least
    :data:`~.metrics.SHIFT_MIN_SEGMENT` cycles each side) is warned of beyond
    :data:`~.metrics.SHIFT_K` standard errors and :data:`~.metrics.SHIFT_MIN_REL` of the level. On
    the bundled sample, without a change, the largest is 1.9 (velocity) and 1.7 (period); with P1's
    zero stepping by +0.3 MPa at mid-recording the velocity's is 6.1 (−1.4 %).
    """
    c = res.cycles
    if len(c) < 2 * SHIFT_MIN_SEGMENT:
        return
    t0 = c.start_time_s.to_numpy()
    found = []
    trends = []
    for label, col in (("impact velocity", "impact_velocity_m_s"), ("period", "period_s")):
        y = c[col].to_numpy()
        step, line = level_shift(y), linear_trend(y)
        if step is None or line is None:
            continue
        k, z, rel = step
        zt, relt = line
        unit, f = ("m/s", 1.0) if col == "impact_velocity_m_s" else ("ms", 1e3)
        if zt > z and zt > SHIFT_K and abs(relt) > SHIFT_MIN_REL:     # a drift rather than a step
            trends.append(f"the {label} drifts by {100 * relt:+.1f} % from the first to the last cycle ({zt:.1f} "
                          "standard errors)")
        elif z > SHIFT_K and abs(rel) > SHIFT_MIN_REL:
            found.append((k, f"the {label} changes by {100 * rel:+.1f} % from {float(np.mean(y[:k])) * f:.3f} to "
                             f"{float(np.mean(y[k:])) * f:.3f} {unit} at cycle {int(c.cycle.iloc[k])} "
                             f"({float(t0[k]):.4f} s; {z:.1f} standard errors)"))
    if not found and not trends:
        return
    n = len(c)
    if found:
        t = float(t0[found[0][0]])
        what = (f"{'; '.join([p for _, p in found] + trends)}. The {n} cycles fall into two parts of different level, "
                "not one level with the slow cycle-to-cycle variation the 95 % intervals assume (AR(1))")
        def todo(w):
            return (f"Analyse the parts separately ({w['window'](stop=f'{t:.4f}')} / "
                    f"{w['window'](start=f'{t:.4f}')})")
    else:
        what = (f"{'; '.join(trends)}. The {n} cycles drift, not scatter about one level with the slow "
                "cycle-to-cycle variation the 95 % intervals assume (AR(1))")
        def todo(w):
            return f"Analyse shorter windows ({_cli_or(w, '--start / --stop', w['window']())}) to see the drift"
    _warn(res.summary["warnings"], lambda w:
          f"{res.summary['source']['file']}: {what}: the means mix the conditions of the recording (a change of rock, "
          "feed force or supply pressure, or a step or drift of a sensor's zero) and their intervals describe none of "
          f"them. {todo(w)}, and check the sensors' zero readings and the supply pressure.", stacklevel=4)


#: A reconstructed stroke beyond this multiple of the piston's travel to its rear buffer ``s_p`` is
#: impossible (:func:`_check_stroke`). On the simulator a working drill's stroke is 52-73 mm against
#: s_p = 120 mm; a double-striking drill, whose every analysed cycle holds a strike the detector did
#: not find, reads 135-184 mm (x_4 = 3-5 mm, delta = 0.06-0.1 mm). 5 % allows for the reconstruction's
#: error on a drill that does reach its buffer.
STROKE_MAX_REL = 1.05


def _check_stroke(res: AnalysisResult, params) -> None:
    """Warn when the reconstructed piston stroke exceeds the piston's travel to its rear buffer ``s_p``.

    The piston cannot travel further than ``s_p`` from the strike position, so a longer stroke says the
    cycle's motion is not that of one return and one forward stroke: a strike inside the cycle was not
    found. The period limits (:data:`PERIOD_LIMITS`) reject a cycle that misses one strike among many;
    when every cycle does (a double-striking drill: strong and weak strikes in turn, one valve cycle per
    two strikes, with the rear chamber still on supply at both, so that neither P2 spike rises from the
    low state the detector looks for), the median period is the valve cycle and nothing was rejected.
    The detector then takes one P2 spike per valve cycle (after the valve's switch), which is no strike,
    and the figures (simulator, x_4 = 4 mm, delta = 0.08 mm: 18.5 m/s for strikes of 5.9 and 11.5 m/s)
    are not the drill's.
    """
    c = res.cycles
    if c.empty or "stroke_m" not in c:
        return
    s_p = float(getattr(params, "s_p", math.nan))
    stroke = c.stroke_m.to_numpy(dtype=float)
    if not (np.isfinite(s_p) and s_p > 0):
        return
    over = np.isfinite(stroke) & (stroke > STROKE_MAX_REL * s_p)
    if not over.any():
        return
    # pressures off the parameter file's supply beyond SUPPLY_RATIO_MAX are warned of (a unit mix-up or a
    # wrong P_in): the forces, and with them the stroke, are off by about that factor (x2.6: 142-157 mm)
    lv = (res.summary.get("detector") or {}).get("levels") or {}
    h1, h2, p_in = lv.get("P1_high_level_pa"), lv.get("P2_high_level_pa"), lv.get("supply_pa")
    if all(isinstance(x, (int, float)) and x > 0 for x in (h1, h2, p_in)):
        level = math.sqrt(h1 * h2)
        if max(level / p_in, p_in / level) > SUPPLY_RATIO_MAX:
            return
    v = c.impact_velocity_m_s.to_numpy()[over]
    period = c.period_s.to_numpy()[over]
    n, m = int(over.sum()), int(over.size)

    def span(x, fmt):
        lo, hi = f"{float(x.min()):{fmt}}", f"{float(x.max()):{fmt}}"
        return lo if lo == hi else f"{lo}-{hi}"

    _warn(res.summary["warnings"], lambda w:
          f"{res.summary['source']['file']}: the reconstructed piston stroke is {span(stroke[over] * 1e3, '.0f')} mm in "
          f"{n} of {m} cycles, beyond the piston's travel to its rear buffer (s_p = {s_p * 1e3:.4g} mm): the piston "
          f"cannot travel that far, so {'this cycle holds' if n == 1 else 'these cycles hold'} a strike that was not "
          f"found, and {'its' if n == 1 else 'their'} impact velocity ({span(v, '.3g')} m/s), energy and period "
          f"({span(period * 1e3, '.3g')} ms) are not the drill's. If every cycle does, the drill is most likely "
          "double-striking (the piston strikes twice per valve cycle, strong and weak strikes in turn, with the "
          "rear chamber still on supply at the strikes, so that their P2 spikes do not rise from its low state): "
          "the strike times are then one P2 spike per valve cycle, not the strikes. Do not use these figures; "
          "check the valve timing (pilot ports, spool damping) and the P2 trace, and that the parameter file is "
          f"this drill's (m_p, the piston areas, and s_p, its piston travel: {w['setting'](('s_p', '<m>'))}).",
          stacklevel=4)


#: Alternation of the cycles (:func:`_check_alternation`): the even and the odd cycles' means of the
#: impact velocity or the period differ by more than this fraction of the mean and by more than
#: :data:`ALTERNATION_K` standard errors. Simulator: a double-striking drill whose every strike is
#: found (x_4 = 5.8 mm, delta = 0.08 mm) alternates by 2.9 % (velocity) and 1.6 % (period); a working
#: drill near that regime (x_4 = 4 mm, delta = 0.1 mm) by 0.7 % and 0.2 %.
ALTERNATION_MIN_REL = 0.015
ALTERNATION_K = 8.0


def _check_alternation(res: AnalysisResult) -> None:
    """Warn when the cycles alternate: strong and weak strikes, or long and short cycles, in turn.

    A drill that strikes twice per valve cycle (a double strike) repeats every second cycle, not every
    one; the means then mix two kinds of cycle. (Its rear chamber is still on supply at the strikes;
    simulator, x_4 = 5.8 mm, delta = 0.08 mm: every strike was 0.59 ms late, impact velocity +5.0 %, until
    the rebound's rise from the supply level was timed at its knee: now within a sample.) Judged on the
    accepted cycles, those of even cycle number against those of odd (a rejected cycle does not shift
    the parity), at least 3 of each.
    """
    c = res.cycles
    if len(c) < 6:
        return
    num = c.cycle.to_numpy()
    parity = num % 2 == 0
    if parity.sum() < 3 or (~parity).sum() < 3:
        return
    found = []
    for label, col, f, unit in (("impact velocity", "impact_velocity_m_s", 1.0, "m/s"),
                                ("period", "period_s", 1e3, "ms")):
        y = c[col].to_numpy(dtype=float)
        a, b = y[parity], y[~parity]
        d = float(a.mean() - b.mean())
        se = math.sqrt(float(a.var(ddof=1)) / a.size + float(b.var(ddof=1)) / b.size)
        rel = abs(d) / abs(float(y.mean()))
        if rel > ALTERNATION_MIN_REL and abs(d) > ALTERNATION_K * se:
            hi, lo = (a, b) if d > 0 else (b, a)
            found.append(f"the {label} alternates between {float(hi.mean()) * f:.4g} and {float(lo.mean()) * f:.4g} "
                         f"{unit} ({100 * rel:.1f} %, {abs(d) / se if se > 0 else math.inf:.0f} standard errors)")
    if not found:
        return
    _warn(res.summary["warnings"],
          f"{res.summary['source']['file']}: from cycle to cycle {' and '.join(found)}: strong and weak strikes or "
          "long and short cycles in turn, as on a double-striking drill (the piston strikes twice per valve cycle). "
          "The means mix the two kinds of cycle, and such strikes may be mistimed (or missed: a second strike "
          "within half a period of another is not taken). Check the P2 "
          "trace at the strikes, judge the even and odd cycles of cycles.csv separately, and check the valve "
          "timing (pilot ports, spool damping).", stacklevel=4)


#: Strike-to-strike guard (:func:`_check_periods`): an accepted cycle whose period lies off the median
#: period by more than this fraction, in a recording too short for the level tests
#: (:data:`~.metrics.TRANSIENT_MIN_CYCLES`), is warned of. Twice :data:`~.metrics.OUTLIER_PERIOD_REL`:
#: a working drill's periods scatter by ≤ 5.4 % (60 s benchmark, ±5 % rock variation), a strike 0.1 ms
#: off moves its periods by ~0.4 %; a spurious strike splitting a period, or one timed at a spike of the
#: wrong phase, moves them by 10-50 % (what-if audit seed 2, point 51: 0.84 and 0.61 of the median).
PERIOD_GUARD_REL = 0.10


def _off_period(intervals: np.ndarray, period_limits) -> np.ndarray:
    """Mask of the strike-to-strike intervals outside ``period_limits`` times their median."""
    median = np.median(intervals)
    return (intervals < period_limits[0] * median) | (intervals > period_limits[1] * median)


def _check_periods(res: AnalysisResult, period_limits=PERIOD_LIMITS) -> None:
    """Warn of strike-to-strike intervals that a working drill does not have: a missed or a spurious strike.

    The strikes of a working drill follow at a near-constant period, so a cycle of about twice the
    median period says a strike was missed, and two short cycles, or one, say a strike was taken where
    there is none or timed at the wrong spike. The period limits (:data:`PERIOD_LIMITS`) reject cycles
    outside 0.5-1.5 of the median without a warning; accepted cycles off the level are warned of by
    :func:`_check_transient` and :func:`_check_outliers` only from :data:`~.metrics.TRANSIENT_MIN_CYCLES`
    cycles. This guard names the rest: the cycles rejected by the period limits, and, in recordings
    with fewer accepted cycles than that, the accepted cycles off the median period by more than
    :data:`PERIOD_GUARD_REL`, with their times and the strike(s) to look at. ``period_limits`` are
    those the analysis rejected cycles by, so the cycles named as rejected are the ones it rejected.
    """
    strikes = np.asarray(res.strikes)
    if strikes.size < 4:
        return
    fs = res.fs
    intervals = np.diff(strikes).astype(float)
    median = float(np.median(intervals))
    items, suspects = [], []
    off_limits = {int(i) for i in np.flatnonzero(_off_period(intervals, period_limits))}
    c = res.cycles
    accepted = set() if c.empty else {int(n) for n in c.cycle.to_numpy()}
    judged = set()
    if 3 <= len(accepted) < TRANSIENT_MIN_CYCLES:
        ref = float(np.median(c.period_s.to_numpy())) * fs
        judged = {i for i in accepted if abs(intervals[i] / ref - 1.0) > PERIOD_GUARD_REL}
    for i in sorted(off_limits | judged):
        ratio = intervals[i] / median
        t0, t1 = strikes[i] / fs, strikes[i + 1] / fs
        what = ("a strike missed inside it, or a pause" if ratio > 1.0 + PERIOD_GUARD_REL else
                "a spurious strike, or one timed at the wrong spike, at either end")
        items.append(f"cycle {i} ({t0:.4f}-{t1:.4f} s) is {ratio:.2f}x the median period {median / fs * 1e3:.2f} ms "
                     f"({'rejected' if i in off_limits else 'accepted'}; {what})")
        suspects += [t0, t1]
    if not items:
        return
    _warn(res.summary["warnings"], lambda w:
          f"{res.summary['source']['file']}: the strikes do not follow at the drill's near-constant period: "
          f"{'; '.join(items)}. The strike count and the cycles next to these strikes may be wrong. "
          f"{_check_strikes_at(suspects, w)}", stacklevel=4)


def _version() -> str:
    from .. import __version__

    return __version__


def _delayed(x: np.ndarray, delay: float) -> np.ndarray:
    """``x`` delayed by ``delay`` samples (fractional; linear interpolation, ends held): y[i] = x(i − delay)."""
    k = int(np.floor(delay))
    f = delay - k
    n = x.size
    src = np.clip(np.arange(n) - k, 0, n - 1)
    y = x[src].astype(np.float64)
    if f:
        y *= 1.0 - f
        y += f * x[np.clip(src - 1, 0, n - 1)]
    return y


def _skewed_cycles(p1, p2, strikes, criterion, cycles, delay: float):
    """The samples of ``cycles`` laid end to end with P2 delayed by ``delay`` samples against P1, the
    strikes timed from the P2 onset moved with it, those timed from P1's kink kept.

    Returns ``(p1c, p2c, pairs, cycles_c)``: the channels of the pieces (each cycle with a margin of
    the delay either side), the strikes as pairs (cycle ``j`` of the result runs from ``pairs[2j]`` to
    ``pairs[2j + 1]``) and ``cycles_c`` = 0, 2, 4 ... A few cycles of a long recording are so perturbed
    without a copy of its whole channels. A cycle between two P1-kink strikes gets P2 delayed; one
    between two P2-onset strikes, whose strikes move with P2 by the fractional delay (the detector's
    knee fit is sub-sample), gets P1 advanced instead, the same skew seen from the strikes; a cycle
    with one of each gets P2 delayed and its P2-onset strike moved to the nearest sample.
    """
    margin = int(np.ceil(abs(delay))) + 2
    n = len(p1)
    p1_pieces, p2_pieces, pairs, at = [], [], [], 0
    for c in cycles:
        lo, hi = max(int(strikes[c]) - margin, 0), min(int(strikes[c + 1]) + margin + 1, n)
        a, b = np.asarray(p1[lo:hi], dtype=np.float64), np.asarray(p2[lo:hi], dtype=np.float64)
        ends = at - lo + np.array([strikes[c], strikes[c + 1]], dtype=np.int64)
        onset = (np.zeros(2, dtype=bool) if criterion is None
                 else np.array([criterion[c], criterion[c + 1]], dtype=object) == P2_ONSET)
        if onset.all():
            a = _delayed(a, -delay)
        else:
            b = _delayed(b, delay)
            ends += np.where(onset, int(np.rint(delay)), 0)
        p1_pieces.append(a)
        p2_pieces.append(b)
        pairs += ends.tolist()
        at += hi - lo
    return (np.concatenate(p1_pieces), np.concatenate(p2_pieces), np.array(pairs, dtype=np.int64),
            np.arange(0, 2 * len(cycles), 2))


#: A secondary strike (:func:`_secondary_strikes`): P1's and P2's simultaneous kink is searched this far, s,
#: either side of the reconstruction's forward-to-return turn. Simulator (what-if seed 2, point 27: a main
#: strike of 8.86 m/s, the rebound drifting back onto the bit at 0.47-1.15 m/s 9 ms later): the turn of
#: eq. 27 closed over the whole cycle lies 0.13-0.53 ms before the secondary strike.
SECONDARY_SEARCH_S = 1.0e-3
#: ... for a turn in the lower part of the stroke: at most this fraction of the cycle's stroke from the
#: strike position. Eq. 27's closure spreads the missed velocity jump over the cycle, so the turn lies
#: higher the stronger the missed strike: point 27 (secondary strikes of 6-13 % of the main one's
#: velocity) 0.10-0.20; a double-striking drill (strikes of 43-70 % of the other in turn, seed 2 points 18,
#: 49, 122) 0.72-0.90, where the kink within 1 ms of the turn was a valve event 2.4 ms after the missed
#: strike (point 18: split there, 10.55 against 10.81 m/s).
SECONDARY_TURN_MAX_REL = 0.4
#: ... or, in a cycle whose reconstruction does not turn, near its deepest dip of the return motion
#: (:func:`~.velocity.interior_lows`): ẋ down to at most this fraction of the return velocity before it.
#: Simulator, what-if seed 11 point 124 (a double-striking drill, strikes of 10.1 and 3.6 m/s in turn, the
#: weak ones missed): the closure lifts the reconstruction by ~4 m/s, so it dips to 0.39-0.43 m/s
#: (0.04 of its 9.6-9.8 m/s rebound) 60-76 samples before each weak strike instead of turning.
SECONDARY_LOW_MAX_REL = 0.2
#: ... searched within :data:`SECONDARY_SEARCH_S` of the dip, then, where no strike's kink is there, on to
#: this long after it, s. The dip is where
#: the true piston moves forward fastest, before the front chamber slows it onto the bit: point 124's weak
#: strikes 0.3-0.4 ms after it; held-out seed 35 point 84 (a double striker of 9.54 and 2.92 m/s in turn,
#: the front chamber at 15-19 MPa slowing the piston from 3.6 to 2.8 m/s) 1.28-1.34 ms after it. The
#: span then holds the rear chamber reaching its floor (a kink of P2 alone, up: 111 σ there against the
#: strike's 160 σ), so the best score elsewhere is taken over kinks of a strike's signs only.
SECONDARY_LOW_AFTER_S = 2.0e-3
#: ... or, for a turn higher in the stroke, from :data:`SECONDARY_SEARCH_S` before the reconstruction's
#: top to the turn: this many of the sharpest simultaneous kinks, earliest first, each tried for a strike's size.
SECONDARY_HIGH_CANDIDATES = 6
#: ... and each chamber's slope jump there within this band of the predicted one (measured / predicted
#: at every real split of seeds 2, 3, 5 and 11: 0.70-1.93)
SECONDARY_HIGH_JUMP_BAND = (0.5, 2.0)
#: The kink confirms a secondary strike if its combined score (:func:`~.strikes.joint_kink`) is at least
#: this many noise σ, with P1 down and P2 up there, and :data:`SECONDARY_Z_RATIO` times the best score
#: elsewhere in the searched span (the chambers' ringing). Point 27's first secondary strike (0.47 m/s):
#: 93 σ noise-free (the ringing's best elsewhere 56 σ), 7.9 σ with 0.1 MPa noise (3.7 σ elsewhere),
#: 4.5 σ with 0.2 MPa (3.2 σ): not confirmed there; the later ones (0.9-1.15 m/s) 5.9-10.5 σ at 0.2 MPa.
SECONDARY_Z_MIN = 5.0
SECONDARY_Z_RATIO = 1.5
#: a second strike's kink before a P2 spike left out (see _secondary_strikes): P1's slope jump at least
#: this fraction of P2's, as at a strike near the bit (simulator: 0.76-1.5; a rear-chamber event 1 ms
#: before a spike of a double-striking drill, seed 2 point 122, 0.05 noise-free; with 0.2 MPa noise one
#: cycle of 13 passed 0.3)
SECONDARY_P1_P2_MIN = 0.5
#: A split must have the size of a strike (:func:`_secondary_strikes`): the second strike's rebound no faster
#: than its impact (a bit on rock returns less than it gets: eq. 10's e is 0.33-0.6 over the admitted rock
#: stiffness), and each chamber's slope jump at the knee (:func:`~.strikes.hinge_jumps`) at least this
#: fraction of the jump K_e·A·(v_i + v_r)/V that the split's own velocities make in a chamber of the
#: parameter file's volume at the bit (V_10, V_20). Simulator, measured/predicted at the splits of seed 2
#: point 27 and seed 3 point 118 (0.47-4.1 m/s): P1 1.26-1.40 and 0.75-1.07 noise-free, 0.70-1.71 with
#: 0.2 MPa noise; P2 1.08-1.17 and 0.93-1.10, 0.84-1.93; e 0.50-0.54. A noise kink on P1 near a turn 2.5 mm
#: short of the bit (what-if seed 7, point 4, 0.2 MPa; no second strike there) split at "0.93 m/s"
#: rebounding at 3.9 m/s, P2's jump 0.004 of the predicted.
SECONDARY_JUMP_MIN_REL = 0.3


def _secondary_strikes(p1, p2, strikes, cycles, vel: VelocityResult, fs: float, model: PistonModel,
                       detection: StrikeDetection, chambers: tuple | None = None) -> list[dict]:
    """Strikes inside the cycles that the detector did not take: the rebound drifting back onto the bit.

    With the spool late, the rebounding piston can be braked by the rear chamber and pushed back onto
    the bit by the front chamber, striking a second, weak time within half a period of the main strike
    (whose P2 spike is taken, the weak one's not). eq. 27 closed over the whole cycle then misses the
    velocity jump inside it: the closure raises the rebound velocity, the reconstructed piston turns back
    short of the bit (:func:`~.velocity.interior_turns`) and the main strike's impact velocity comes out
    high (simulator, seed 2 point 27: 9.18 against 8.86 m/s, +3.6 %). A P2 spike from the low state that
    the detector left out after a braked rebound (:attr:`~.strikes.StrikeDetection.untaken_spikes`) is a
    second strike where the reconstructed piston does not top its rebound there (the braking hump) and
    P1 and P2 kink at one sample within :data:`SECONDARY_SEARCH_S` before its peak (P1's jump
    :data:`SECONDARY_P1_P2_MIN` of P2's at least): its cycle is split there (seed 3 point 118, strikes of
    9.08 and 4.04 m/s in turn). For every other cycle with such a turn in the lower
    :data:`SECONDARY_TURN_MAX_REL` of its stroke (a weak strike: a strong one missed, as on a
    double-striking drill, leaves the turn high: reported as a strike not found, nothing split), P1's
    and P2's simultaneous kink (:func:`~.strikes.joint_kink`) is searched within
    :data:`SECONDARY_SEARCH_S` of it, after the top of the rebound. Where it is significant
    (:data:`SECONDARY_Z_MIN`, :data:`SECONDARY_Z_RATIO`) the cycle is split there and eq. 27 closed on
    each part, if the split has a strike's size (:data:`SECONDARY_JUMP_MIN_REL`; ``chambers`` =
    ``(K_e, V_10, V_20)``, Pa and m³, for its slope-jump test, which None skips): the cycle's figures
    (its rebound velocity, the main strike's impact velocity, the stroke, the traces) are replaced in
    ``vel`` by the split ones. Otherwise ``vel`` is left as it is, and the
    split at the turn itself is only reported (the pressures cannot tell a strike from a piston turned
    back by them short of the bit).

    Returns
    -------
    list of dict
        One per cycle with a second strike found or a turn: ``cycle``, ``kind`` ("found", "weak_turn":
        a low turn without a kink, "strong_turn": a high one), ``turn`` (sample or None), ``x_turn_m``,
        ``stroke_m``, ``split_at`` (the strike found, else the turn; sample), ``v_secondary`` and
        ``v_main`` (split there, m/s; NaN if the split failed), ``v_whole`` (eq. 27 over the whole
        cycle, m/s).
    """
    cycles = np.asarray(cycles, dtype=np.int64)
    if cycles.size == 0 or vel.velocity is None:
        return []
    starts, stops = strikes[cycles], strikes[cycles + 1]
    turn, top = interior_turns(vel.velocity, starts, stops)
    low, v_low = interior_lows(vel.velocity, starts, stops, SECONDARY_LOW_MAX_REL)
    x_turn = np.where(turn >= 0, vel.displacement[np.maximum(turn, 0)], np.inf)
    w0 = max(3, int(round(3e-5 * fs)))
    L = max(3 * w0, int(round(HINGE_HALF_WINDOW_S * fs)))
    half = int(round(SECONDARY_SEARCH_S * fs))
    after = int(round(SECONDARY_LOW_AFTER_S * fs))
    sigma1 = detection.thresholds.get("p1_noise_pa")
    sigma1 = float(sigma1) if sigma1 is not None else noise_std(p1)
    sigma2 = float(detection.noise_pa)
    untaken = np.asarray(detection.untaken_spikes, dtype=np.int64)
    floor1 = CAVITATION_PA + CAVITATION_OFFSET_PA + 3.0 * sigma1       # a chamber at its cavitation floor
    floor2 = CAVITATION_PA + CAVITATION_OFFSET_PA + 3.0 * sigma2

    def split(a, b, at):
        part = reconstruct_velocity(p1[a:b + 1], p2[a:b + 1], np.array([0, at - a, b - a]), fs, model,
                                    traces=True, n_samples=b - a + 1)
        return part if part.ok.all() else None

    def strike_sized(knee, part, band=(SECONDARY_JUMP_MIN_REL, math.inf)):
        # the piston reaches the bit moving forward and leaves it moving back, no faster than it came,
        # and both chambers' slopes jump by about what that velocity jump makes (measured / predicted
        # within ``band``)
        v_i, v_r = float(part.impact_velocity[0]), float(part.rebound_velocity[1])
        if not (part.end_velocity[0] < 0 < v_r <= v_i):
            return False
        if chambers is None:
            return True
        if knee - L < 0 or knee + L + 1 > min(p1.size, p2.size):
            return False
        k_e, v1, v2 = chambers
        d1 = -float(hinge_jumps(p1[knee - L:knee + L + 1], L)[0]) * fs
        d2 = float(hinge_jumps(p2[knee - L:knee + L + 1], L)[0]) * fs
        dv = v_i + v_r
        r1, r2 = d1 / (k_e * model.A1 * dv / v1), d2 / (k_e * model.A2 * dv / v2)
        # a chamber at its floor within the hinge's half-width cannot show its jump whole (the front
        # chamber falls to its floor within 0.1 ms of seed 6 point 23's second strikes: P1 0.28 of the
        # jump): only its upper bound is judged, and the other chamber must be judged whole
        low1 = bool(np.min(p1[knee - L:knee + L + 1]) <= floor1)
        low2 = bool(np.min(p2[knee - L:knee + L + 1]) <= floor2)
        return (not (low1 and low2) and (low1 or band[0] <= r1) and r1 <= band[1]
                and (low2 or band[0] <= r2) and r2 <= band[1])

    def sharpest(k):
        # a joint kink that is a strike's: P1 down and P2 up, significant, and sharpest by far in its span.
        # The rear chamber at its floor up to the knee shows no kink (its z2 is rounding, of either sign;
        # seed 13 point 127's weak strikes, flat across the hinge, P1 alone at −700 σ; seed 35 point 84's,
        # where the rebound closes the void first and P2 rises 10 samples after the knee, z2 −10 σ): P1
        # down suffices there
        if k is None or not (k[2] < 0 and k[1] >= SECONDARY_Z_MIN and k[1] >= SECONDARY_Z_RATIO * k[4]):
            return False
        knee = int(k[0])
        return k[3] > 0 or bool(knee >= L and np.max(p2[knee - L:knee + 1]) <= floor2)

    # per cycle, the strike found inside it (a second strike of the detector's, else the kink near a low
    # turn); the cycle split there must have the piston reach the bit moving forward and leave it moving back
    trials = {}
    for j in np.flatnonzero(vel.ok):
        a, b = int(starts[j]), int(stops[j])
        knees = []          # (knee, near): near, the one sharpest kink near a turn, dip or spike (held to
                            # SECONDARY_JUMP_MIN_REL); else one of a high turn's candidates (the band)
        if turn[j] >= 0 and x_turn[j] <= SECONDARY_TURN_MAX_REL * vel.stroke[j]:
            t = int(turn[j])
            k = joint_kink(p1, p2, max(int(top[j]), t - half, a + L + 1), min(t + half, b - L - 1), L,
                           sigma1, sigma2)
            if sharpest(k):
                knees.append((int(k[0]), True))        # sharpest by far near the turn: a strike's kink
        elif turn[j] >= 0 and top[j] >= 0:
            # a turn high in the stroke: the missed strike lies between the reconstruction's top and its
            # turn (the closure lifts the piston by less than the strike's impact velocity, so it is still
            # moving forward there and after it). The valve events that the strike sets off kink there too,
            # after it (seed 2 point 18; seed 6 point 7, 0.4 ms later, sharper than the strike): the
            # sharpest simultaneous kinks, earliest first, until one has a strike's size
            for knee in _kink_candidates(p1, p2, max(int(top[j]) - half, a + L + 1), min(int(turn[j]), b - L - 1),
                                         L, sigma1, sigma2, floor1=floor1):
                knees.append((knee, False))
        elif low[j] >= 0:
            # no turn, but a dip of the return motion nearly to rest: a weak strike the closure lifted
            # above zero (seed 11 point 124), or a piston braked and pushed back; the same kink test
            t = int(low[j])
            k = joint_kink(p1, p2, max(t - half, a + L + 1), min(t + half, b - L - 1), L, sigma1, sigma2)
            if sharpest(k):
                knees.append((int(k[0]), True))
            elif fs >= AUDITED_MIN_FS:
                # then on to SECONDARY_LOW_AFTER_S after the dip, among kinks of a strike's signs (a second
                # pass only: in one wider span a valve event after seed 13 point 127's weak strikes outranked
                # them, 2 of 12 cycles split with 0.2 MPa of noise against 11), its slope jumps held to the
                # band of a high turn's candidates (with the lower bound alone a braked rebound's valve kink
                # 1.85 m/s "strikes" split held-out seed 30 point 56's cycles, −1.3 %), and at the audited
                # rates only (at 51.2 kHz with 0.2 MPa of noise it split one of seed 2 point 115's
                # single-strike cycles, a braked rebound: −2.6e-3)
                k = joint_kink(p1, p2, max(t - half, a + L + 1), min(t + after, b - L - 1), L, sigma1, sigma2,
                               far_signed=True)
                if sharpest(k):
                    knees.append((int(k[0]), False))
        # a P2 spike from the low state left out after a braked rebound (StrikeDetection.untaken_spikes) is
        # the braking hump where the piston tops its rebound there (ẋ from + to − within SECONDARY_SEARCH_S
        # of the peak: the rear chamber most compressed), else a second strike: its kink before the peak.
        # Only the first after the strike (after a hump, the reconstruction of a cycle holding a strong
        # strike is too far off to judge the next: seed 2 points 18 and 122, a valve event's kink was taken)
        inside = untaken[(untaken > a + L + half) & (untaken < b - L)]
        if inside.size:
            pk = int(inside[0])
            v_near = vel.velocity[pk - half:pk + half + 1]
            k = joint_kink(p1, p2, pk - half, pk, L, sigma1, sigma2)
            # and P1's jump comparable to P2's, as at a strike near the bit, where the front chamber is
            # smallest (simulator: P1's 0.76-1.5 times P2's; a rear-chamber event 0.05)
            if (not np.any((v_near[:-1] > 0) & (v_near[1:] <= 0)) and sharpest(k)
                    and -k[2] * sigma1 >= SECONDARY_P1_P2_MIN * k[3] * sigma2):
                knees.insert(0, (int(k[0]), True))
        for knee, near in knees:
            at = knee + 1          # the knee is the last sample before the jump, the strike the first after
            part = split(a, b, at) if a + 2 < at < b - 2 else None
            if part is not None and strike_sized(knee, part, (SECONDARY_JUMP_MIN_REL, math.inf) if near
                                                 else SECONDARY_HIGH_JUMP_BAND):
                trials[int(j)] = (at, part)
                break

    out = []
    for j in range(cycles.size):
        has_turn = bool(turn[j] >= 0 and vel.ok[j])
        has_low = bool(low[j] >= 0 and vel.ok[j])
        if j not in trials and not has_turn and not has_low:
            continue
        weak = bool(x_turn[j] <= SECONDARY_TURN_MAX_REL * vel.stroke[j]) if has_turn else False
        a, b = int(starts[j]), int(stops[j])
        entry = {"cycle": int(cycles[j]), "turn": int(turn[j]) if has_turn else None,
                 "x_turn_m": float(x_turn[j]) if has_turn else math.nan, "stroke_m": float(vel.stroke[j]),
                 "v_whole": float(vel.impact_velocity[j]), "v_secondary": math.nan, "v_main": math.nan,
                 "split_at": None, "kind": "weak_turn" if weak else "strong_turn"}
        if not has_turn:
            entry.update(kind="low", x_turn_m=float(vel.displacement[low[j]]), v_low=float(v_low[j]))
        part = None
        if j in trials:
            at, part = trials[j]
            entry["kind"] = "found"
        if entry["kind"] != "found":
            at = int(turn[j]) if has_turn else int(low[j])       # the turn's (the dip's) split, reported
            part = split(a, b, at) if a + 2 < at < b - 2 else None
        entry["split_at"] = at
        if part is not None:
            entry["v_secondary"], entry["v_main"] = (float(v) for v in part.impact_velocity)
        if entry["kind"] == "found":      # the cycle's figures from the split: eq. 27 on each part
            vel.impact_velocity[j] = part.impact_velocity[1]
            vel.end_velocity[j] = part.end_velocity[1]
            vel.rebound_velocity[j] = part.rebound_velocity[0]
            vel.stroke[j] = float(np.max(part.stroke))
            vel.closure_residual[j] = float(part.closure_residual[np.argmax(np.abs(part.closure_residual))])
            vel.n_segments[j] = int(part.n_segments.sum())
            vel.velocity[a:b + 1] = part.velocity
            vel.displacement[a:b + 1] = part.displacement
        out.append(entry)
    return out


def _kink_candidates(p1, p2, lo: int, hi: int, L: int, sigma1: float, sigma2: float,
                     n_max: int = SECONDARY_HIGH_CANDIDATES, floor1: float | None = None) -> list[int]:
    """Knees in [lo, hi) where P1 kinks down and P2 up at once (:func:`~.strikes.kink_scores`): the ``n_max``
    of highest combined score, each at least :data:`SECONDARY_Z_MIN` σ and more than ``L`` samples from a
    higher one, in time order. Where P1 sits at or below ``floor1`` (Pa) across the hinge, P2's score alone."""
    sc = kink_scores(p1, p2, lo, hi, L, sigma1, sigma2)
    if sc is None:
        return []
    first, z1, z2 = sc
    z = np.where((z1 < 0) & (z2 > 0), (z2 - z1) / math.sqrt(2.0), -np.inf)
    if floor1 is not None:
        # the front chamber flat at its floor across the hinge shows no kink (its z1 is rounding, of
        # either sign): P2's alone (x_4 = 4 mm, δ = 0.08 mm: P1 void at every weak strike)
        n = z.size
        flat = maximum_filter1d(p1[first - L:first + n + L], 2 * L + 1)[L:L + n] <= floor1
        z = np.where(flat & (z2 > 0), z2, z)
    out = []
    for j in np.argsort(z)[::-1]:
        if z[j] < SECONDARY_Z_MIN or len(out) == n_max:
            break
        if all(abs(int(j) - k) > L for k in out):
            out.append(int(j))
    return [first + k for k in sorted(out)]


def _warn_secondary(found: list, good: set, n_good: int, m_p: float, fs: float, t0: float, where: str,
                    notices: list) -> None:
    """Warn of the strikes inside cycles of :func:`_secondary_strikes` in the accepted cycles ``good``."""
    found = [f for f in found if f["cycle"] in good]
    yes = [f for f in found if f["kind"] == "found"]
    weak = [f for f in found if f["kind"] == "weak_turn"]
    strong = [f for f in found if f["kind"] == "strong_turn"]
    low = [f for f in found if f["kind"] == "low"]

    def span(x, fmt):
        x = np.asarray([v for v in x if np.isfinite(v)], dtype=float)
        if not x.size:
            return "?"
        lo, hi = f"{float(x.min()):{fmt}}", f"{float(x.max()):{fmt}}"
        return lo if lo == hi else f"{lo}-{hi}"

    def times(rows, key):
        ts = [f"{t0 + r[key] / fs:.4f}" for r in rows[:3]]
        return ", ".join(ts) + (f" … ({len(rows)} in all)" if len(rows) > 3 else "") + " s"

    todo = " Check P1 and P2 at those times, and the valve timing (pilot ports, spool damping)."
    if yes:
        v2 = [f["v_secondary"] for f in yes]
        _warn(notices,
              f"{where}: {len(yes)} of {n_good} cycles hold a second strike that the detector does not take (one "
              f"strike per half period): the piston struck again at {times(yes, 'split_at')}, where P1 falls and "
              f"P2 rises at the same sample (the velocity jump of a strike), at {span(v2, '.3g')} m/s "
              f"({span([0.5 * m_p * v * v for v in v2], '.3g')} J), "
              "against " + span([f['v_main'] for f in yes], '.4g') + " m/s for the strikes found (a rebound "
              "drifting back onto the bit, or a double-striking drill). Those cycles are split there, eq. 27 "
              "closed on each part: their impact velocity, energy and power are the strikes found's (closed over "
              "the whole cycle: " + span([f['v_whole'] for f in yes], '.4g') + " m/s), their rebound velocity "
              "too, and the period and frequency are those from strike found to strike found; the second strikes "
              "are in cycles.csv (secondary_strike_time_s, secondary_impact_velocity_m_s) and left out of the "
              "means. (A simulator's summary counts every strike as a cycle: its means mix both kinds.)" + todo)
    if low and yes:
        # a dip alone is what a braked rebound does too; beside cycles split at a strike found, it is a
        # strike of the same kind whose kink did not pass (the rear chamber at its floor, say)
        _warn(notices, lambda w:
              f"{where}: in {len(low)} more of the {n_good} cycles the reconstructed piston slows to "
              f"{span([f['v_low'] for f in low], '.2g')} m/s in its return motion (at {times(low, 'split_at')}) "
              "and speeds up again, as it does just before the second strikes found, but P1 and P2 show no "
              "strike's kink there above their noise: those cycles are not split, and if they hold a second "
              "strike their figures, eq. 27 closed over the whole cycle "
              f"({span([f['v_whole'] for f in low], '.4g')} m/s), are biased (split at the dip: "
              f"{span([f['v_main'] for f in low], '.4g')} m/s). They stay in the means; {w['window']()} can "
              "leave them out." + todo)
    if weak:
        _warn(notices,
              f"{where}: in {len(weak)} of {n_good} cycles the reconstructed piston, moving forward, turns back "
              f"{span([f['x_turn_m'] * 1e3 for f in weak], '.2g')} mm short of the strike position (at "
              f"{times(weak, 'turn')}) before the cycle's closing strike, where P1 and P2 show no strike's kink "
              "above their noise: either the chambers turned it back short of the bit (a braked rebound, as with "
              "a late spool switch), and the cycles' figures, eq. 27 closed over the whole cycle "
              f"({span([f['v_whole'] for f in weak], '.4g')} m/s), are right; or it came back onto the bit and "
              "struck a second, weak time below the noise, a strike the detector does not take, which biases "
              f"them: split at the turn, the strike found would be {span([f['v_main'] for f in weak], '.4g')} m/s "
              f"and the second one about {span([f['v_secondary'] for f in weak], '.2g')} m/s." + todo)
    if strong:
        _warn(notices,
              f"{where}: in {len(strong)} of {n_good} cycles the reconstructed piston, moving forward, turns back "
              f"{span([f['x_turn_m'] * 1e3 for f in strong], '.3g')} mm from the strike position "
              f"({span([f['x_turn_m'] / f['stroke_m'] for f in strong], '.2f')} of its stroke) at "
              f"{times(strong, 'turn')}, before the cycle's closing strike: eq. 27 closed over the cycle says "
              "the piston came back onto the bit inside it, a strike that was not found (a second strike within "
              "half a period of another is not taken): a double-striking drill (strong and weak strikes in "
              "turn), or strikes missed. The cycles' figures (impact velocity "
              f"{span([f['v_whole'] for f in strong], '.4g')} m/s, energy, rebound velocity, stroke, period) are "
              "not the drill's; split at the turn, the strikes would be roughly "
              f"{span([f['v_main'] for f in strong], '.3g')} and {span([f['v_secondary'] for f in strong], '.3g')} "
              "m/s. Do not use these figures." + todo)


def _split_cycles(strikes, criterion, splits: dict, cycles):
    """The strikes with the second strikes of ``splits`` (cycle -> sample) inserted, their criteria
    (:data:`~.strikes.P1_KINK` for the inserted ones) and the indices, among them, of the parts of
    ``cycles`` that end at the cycles' own end strikes."""
    cut = np.array(sorted(splits.items()), dtype=np.int64).reshape(-1, 2)
    strikes = np.insert(np.asarray(strikes), cut[:, 0] + 1, cut[:, 1])
    if criterion is not None:
        criterion = np.insert(np.asarray(criterion, dtype=object), cut[:, 0] + 1, P1_KINK)
    cycles = np.asarray(cycles)
    moved = np.searchsorted(cut[:, 0], cycles, side="left") + np.isin(cycles, cut[:, 0])
    return strikes, criterion, cycles + moved


def _sensitivity(p1, p2, strikes, good, fs, model, v_imp, n_samples, work=None, criterion=None,
                 splits=None, period=None) -> dict:
    """Change of the mean impact velocity, energy and power under each perturbation of :data:`SENSITIVITY`.

    Evaluated on at most :data:`SENSITIVITY_MAX_CYCLES` evenly spaced accepted cycles (the shift is
    systematic, nearly the same in every cycle); the reported change is half the difference between
    the + and − perturbations, treated as one standard uncertainty; combined in quadrature with the
    standard error of the mean. ``criterion`` (the detector's per strike) says which strikes move with
    a P2 skew. ``splits`` maps a cycle to the sample of the second strike found inside it
    (:func:`_secondary_strikes`): such a cycle is evaluated as the analysis reports it, eq. 27 closed
    from that strike to the cycle's end (the main strike), the second strike a strike like the others
    (moved by the timing term, kept under a P2 skew, as a kink is).

    The energy of each evaluated cycle is ½·m_p·v² with the perturbed velocity (and, for the piston mass,
    the perturbed mass: E moves by 1 % + 2·Δv/v there); the power's change is the energy's times the
    frequency, which no term moves (the timing term shifts every strike alike; a P2 skew moves only the
    strikes timed from the P2 onset, each by the same few µs, so the mean period by less than that over
    the cycles). Each is combined in quadrature with the standard error of its own mean (``period``, the
    accepted cycles' periods, s, gives the per-cycle power E/T whose mean's interval the power's is; the
    frequency's combined uncertainty is its standard error alone, f²·σ_T̄).
    """
    sub = good[np.unique(np.linspace(0, good.size - 1, min(good.size, SENSITIVITY_MAX_CYCLES)).astype(int))]
    if splits:
        strikes, criterion, sub = _split_cycles(strikes, criterion, splits, sub)
    base = reconstruct_velocity(p1, p2, strikes, fs, model, traces=False, cycles=sub,
                                workspace=work).impact_velocity
    base_mean = float(np.nanmean(base))
    m_p = float(model.m_p)
    e_base = 0.5 * m_p * base ** 2
    v_mean = float(np.mean(v_imp))
    period = np.asarray(period, dtype=float) if period is not None else None
    frequency = 1.0 / float(np.mean(period)) if period is not None and period.size else math.nan
    items = []
    for name, attr, size, text in SENSITIVITY:
        means, energies = [], []
        for sign in (+1, -1):
            if attr == "timing":
                shifted = np.clip(strikes + sign * int(size), 0, n_samples - 1)
                r = reconstruct_velocity(p1, p2, shifted, fs, model, traces=False, cycles=sub, workspace=work)
            elif attr == "skew_p2":
                p1c, p2c, pairs, cyc = _skewed_cycles(p1, p2, strikes, criterion, sub, sign * size * fs)
                r = reconstruct_velocity(p1c, p2c, pairs, fs, model, traces=False, cycles=cyc, workspace=work)
            elif attr.startswith("offset_"):
                offset = (sign * size, 0.0) if attr == "offset_p1" else (0.0, sign * size)
                r = reconstruct_velocity(p1, p2, strikes, fs, dataclasses.replace(model, p_offset=offset),
                                         traces=False, cycles=sub, workspace=work)
            else:
                r = reconstruct_velocity(p1, p2, strikes, fs, model.scaled(**{attr: 1 + sign * size}),
                                         traces=False, cycles=sub, workspace=work)
            ok = np.isfinite(r.impact_velocity) & np.isfinite(base)
            means.append(float(np.mean(r.impact_velocity[ok] - base[ok])) + base_mean if ok.any() else np.nan)
            mass = m_p * (1 + sign * size) if attr == "m_p" else m_p
            energies.append(float(np.mean(0.5 * mass * r.impact_velocity[ok] ** 2 - e_base[ok])) if ok.any()
                            else np.nan)
        delta = 0.5 * (means[0] - means[1])
        d_energy = 0.5 * (energies[0] - energies[1])
        items.append({"parameter": name, "perturbation": text, "delta_impact_velocity_m_s": delta,
                      "delta_impact_velocity_pct": 100.0 * delta / base_mean,
                      "delta_impact_energy_j": d_energy,
                      "delta_impact_energy_pct": 100.0 * d_energy / (0.5 * m_p * v_mean ** 2),
                      "delta_impact_power_w": d_energy * frequency})
    sem = standard_error(v_imp)
    combined = float(np.sqrt(sem ** 2 + sum(it["delta_impact_velocity_m_s"] ** 2 for it in items)))
    energy = 0.5 * m_p * np.asarray(v_imp, dtype=float) ** 2
    sem_e = standard_error(energy)
    out = {"impact_velocity_sensitivity": items, "standard_error_m_s": sem, "combined_std_m_s": combined,
           "standard_error_j": sem_e,
           "combined_std_energy_j": float(np.sqrt(sem_e ** 2
                                                  + sum(it["delta_impact_energy_j"] ** 2 for it in items)))}
    if period is not None and period.size == energy.size:
        sem_p = standard_error(energy / period)
        out.update(standard_error_w=sem_p,
                   combined_std_power_w=float(np.sqrt(sem_p ** 2
                                                      + sum(it["delta_impact_power_w"] ** 2 for it in items))),
                   combined_std_frequency_hz=frequency ** 2 * standard_error(period))
    return {**out,
            "n_cycles_evaluated": int(sub.size),
            "method": ("each perturbation applied + and −, change of the mean impact velocity (and energy, "
                       "½·m_p·v² per cycle with the perturbed mass for m_p; power, the energy's change times the "
                       "frequency) = half the difference, taken as one standard uncertainty; combined in "
                       "quadrature with the standard error of the mean; the frequency's is its standard error")}


def _excerpt(p1, p2, v, strikes, good, fs, n_cycles: int = 4) -> dict:
    """A few accepted cycles of P1, P2 and ẋ for the velocity figure."""
    first = good[0]
    last = good[min(good.size - 1, n_cycles - 1)]
    lo = max(0, strikes[first] - int(0.1 * (strikes[first + 1] - strikes[first])))
    hi = min(len(p1), strikes[last + 1] + int(0.1 * (strikes[last + 1] - strikes[last])) + 1)
    marks = strikes[(strikes >= lo) & (strikes < hi)]
    return {"t": np.arange(lo, hi) / fs, "P1": p1[lo:hi].copy(), "P2": p2[lo:hi].copy(),
            "v_p": v[lo:hi].copy(), "strikes_s": marks / fs}
