"""Per-cycle quantities derived from the pressures and the reconstructed velocity."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Cavitation floor, Pa gauge (the paper's −0.09 MPa).
CAVITATION_PA = -9.0e4

#: summary key -> channel
CHAMBERS = {"front": "P1", "rear": "P2", "valve_left": "P3", "valve_right": "P4"}
#: A valve chamber (P3, P4) follows the spool's cycle between the return and the supply: its 1-99 %
#: range spans 0.90-1.97 × P_in on the simulator (P_in 8-20 MPa, P_out 1.2-3 MPa, δ 0.05-0.15 mm) and
#: 0.95-1.01 × on the bundled sample. Below this fraction of the supply level (the mean high level
#: of P1 and P2, within ±10 % of P_in; P_in where that is not measured) it does not follow the
#: cycle (a dead or disconnected sensor reading 0 with 0.2 MPa RMS noise: 0.93 MPa), and its
#: cavitation time is not reported. (The 5-95 % range would miss the short high state: P3 dead over half the sample spans
#: 2.3 MPa there, 14 MPa at 1-99 %.)
VALVE_SWING_MIN_REL = 0.2


def impact_energy(m_p: float, velocity):
    """Kinetic energy ½·m_p·v², J."""
    v = np.asarray(velocity, dtype=float)
    return 0.5 * m_p * v * v


#: A start-up or shut-down cycle lies off the steady level of its quantity by more than
#: TRANSIENT_K robust standard deviations (1.4826 × the median absolute deviation, small-sample
#: corrected: :func:`mad_factor`) of the steady cycles, and by more than TRANSIENT_MIN_REL of the
#: level (the simulator's steady band is 0.2 %). With 5, 50 steady cycles of normal scatter raise a
#: false start-up or shut-down in ~0.1 % of recordings, of heavier-tailed (Student t, 5 degrees of
#: freedom) scatter in ~1.5 %.
TRANSIENT_K = 5.0
TRANSIENT_MIN_REL = 2e-3
#: Fewest accepted cycles for which a steady level is judged (start-up, shut-down and interior
#: outliers alike). The spread comes from the middle half of the cycles, so from 4 values at 8 cycles:
#: too few to place a 5-SD limit. Steady series with the bundled sample's scatter (impact velocity
#: 0.75 %, period 0.15 %; 4000 each) were warned of as a start-up or shut-down in 2.7 / 0.43 / 0.03 %
#: at 8 / 10 / 15 cycles (normal scatter; Student t5: 3.6 / 1.1 / 0.18 %) before the small-sample
#: correction; with it 1.6 / 0.57 / 0.10 % (t5: 2.5 / 1.0 / 0.20 %). From 15 cycles on the rate is
#: that quoted for 50.
TRANSIENT_MIN_CYCLES = 15

#: Small-sample consistency factors of the MAD of n normal values (Croux & Rousseeuw 1992, "Time-
#: efficient algorithms for two highly robust estimators of scale"); n/(n − 0.8) beyond. Checked by
#: Monte Carlo (200,000 samples): 1.360, 1.219, 1.190, 1.137, 1.102, 1.068 for n = 4, 5, 6, 7, 9, 13.
_MAD_FACTORS = {2: 1.196, 3: 1.495, 4: 1.363, 5: 1.206, 6: 1.200, 7: 1.140, 8: 1.129, 9: 1.107}


def mad_factor(n: int) -> float:
    """Factor that makes 1.4826 × the MAD of ``n`` normal values an unbiased standard deviation.

    The MAD of few values is too small on average (by 27 % for 4 values): a limit of k robust
    standard deviations set from it calls steady cycles off the level far more often than k says.
    """
    return _MAD_FACTORS.get(int(n), n / (n - 0.8) if n > 9 else 1.0)
#: Off-level leading / trailing cycles are warned of only when leaving them out moves the mean impact
#: velocity or the mean period by more than this many half-widths of the steady cycles' 95 % interval;
#: a smaller shift is within the statistical uncertainty of the result. (Measured on the simulator's
#: steady runs with rock_variation 0.03-0.08, which then kept one slightly short first cycle: 0.1-0.4
#: half-widths; its start-up kept: 7-13.)
TRANSIENT_MATERIAL = 1.0
#: ... and never when the shift is below this fraction of the mean (0.05 %): on a noise-free recording
#: (a simulation) the interval is ~0 wide, and a simulated start-up residue 0.2 % off the steady level
#: was warned of as moving the mean impact velocity by "-0.00 %" and the frequency by "-0.01 %". The
#: bundled sample's 95 % half-widths are 0.23 % (velocity) and 0.08 % (frequency), above it.
TRANSIENT_MATERIAL_MIN_REL = 5e-4


def off_level(series, k: float = TRANSIENT_K, min_rel: float = TRANSIENT_MIN_REL, min_abs: float = 0.0):
    """Which cycles lie off the level of their quantity, and by how much.

    Parameters
    ----------
    series : sequence of 1-D arrays
        Per-cycle quantities in cycle order, all of one length n (e.g. impact velocity and period).
    k, min_rel, min_abs : float
        A cycle is off when, in any series, it differs from the level by more than
        ``max(k · 1.4826 · c_m · MAD, min_rel · |level|, min_abs)`` (``min_abs`` in the series' unit;
        ``c_m`` = :func:`mad_factor` of the m values the MAD is taken over).

    Returns
    -------
    off : ndarray of bool, shape (n,)
        True where a cycle lies off the level in at least one series.
    deviation : ndarray, shape (len(series), n)
        Each cycle's relative deviation from the level, ``x / level − 1`` (NaN where a series has
        no level).

    The level and MAD are those of the middle half of the cycles (the median and the median absolute
    deviation, scaled by 1.4826 × :func:`mad_factor` to a standard deviation for normal scatter),
    so a start-up or shut-down of up to a quarter of the cycles each, or a few disturbed cycles
    anywhere, does not move them.
    """
    arrays = [np.asarray(x, dtype=float) for x in series]
    n = arrays[0].size if arrays else 0
    off = np.zeros(n, dtype=bool)
    deviation = np.full((len(arrays), n), np.nan)
    for j, x in enumerate(arrays):
        middle = x[n // 4:n - n // 4]
        middle = middle[np.isfinite(middle)]
        if middle.size == 0:
            continue
        level = float(np.median(middle))
        spread = 1.4826 * mad_factor(middle.size) * float(np.median(np.abs(middle - level)))
        off |= ~(np.abs(x - level) <= max(k * spread, min_rel * abs(level), min_abs))
        if level != 0.0:
            deviation[j] = x / level - 1.0
    return off, deviation


def transient_runs(series, k: float = TRANSIENT_K, min_rel: float = TRANSIENT_MIN_REL) -> tuple[int, int]:
    """Numbers of leading and trailing cycles that lie off the steady level, ``(n_lead, n_trail)``.

    Parameters
    ----------
    series : sequence of 1-D arrays
        Per-cycle quantities in cycle order, all of one length (e.g. impact velocity and period).
    k, min_rel : float
        A cycle is off when, in any series, it differs from the level by more than
        ``max(k · 1.4826 · c_m · MAD, min_rel · |level|)`` (:func:`off_level`).

    Returns
    -------
    (int, int)
        The runs of off cycles at the start and at the end (level and MAD of the middle half of the
        cycles, :func:`off_level`). ``(0, 0)`` with fewer than :data:`TRANSIENT_MIN_CYCLES` cycles,
        or when no cycle is on the level (no steady state to compare with).
    """
    n = np.asarray(series[0]).size if len(series) else 0
    if n < TRANSIENT_MIN_CYCLES:
        return 0, 0
    off, _ = off_level(series, k, min_rel)
    if off.all():
        return 0, 0
    return int(np.argmin(off)), int(np.argmin(off[::-1]))


#: An interior cycle (between the start-up and shut-down runs of :func:`transient_runs`) is an
#: outlier when its impact velocity or period lies off the level by more than TRANSIENT_K robust
#: standard deviations and by more than OUTLIER_MIN_REL of the level. The floor is wider than the
#: start-up check's 0.2 %: steady cycles of the simulator scatter by ~0.05 %, and a strike timed one
#: sample off moves a period by 0.02 %, neither of which should be called out one cycle at a time;
#: a strike mistimed by 0.1 ms moves its two periods by ~2 % and their velocities by 1-1.5 %.
OUTLIER_MIN_REL = 1e-2
#: Interior outliers are always warned of when a period is off by more than this fraction: no drill
#: runs one cycle that much off its neighbours' rhythm with steady velocities, while a strike timed
#: ~0.25 ms off does it (and moves its velocities by several %).
OUTLIER_PERIOD_REL = 5e-2
#: A strike whose onset fit reports a timing σ (``strike_timing_std_s``) beyond TRANSIENT_K robust
#: standard deviations of the strikes' and beyond this is warned of: half of the 0.1 ms that moves an
#: impact velocity by 1-1.5 %. (A doubled P2 spike 0.47 ms after a constructed strike: 30 samples,
#: 0.15 ms, against 0.05 samples for the others; at 0.4 MPa noise the σ is ~0.6 sample, 3 µs.)
OUTLIER_TIMING_S = 5e-5


def interior_outliers(series, k: float = TRANSIENT_K, min_rel: float = OUTLIER_MIN_REL):
    """Cycles off the level in the middle of a recording: a mistimed strike or a disturbed cycle.

    Parameters
    ----------
    series : sequence of 1-D arrays
        Per-cycle quantities in cycle order, all of one length n.
    k, min_rel : float
        As in :func:`off_level`; the defaults judge the cycles more loosely than the start-up check
        (:data:`OUTLIER_MIN_REL`).

    Returns
    -------
    index : ndarray of int
        Positions (0 … n−1) of the off cycles that are not part of the leading or trailing runs of
        :func:`transient_runs` (those are a start-up or shut-down, warned of on their own).
    deviation : ndarray, shape (len(series), n)
        Relative deviations from the level (:func:`off_level`).
    """
    n = np.asarray(series[0]).size if len(series) else 0
    if n < TRANSIENT_MIN_CYCLES:
        return np.zeros(0, dtype=np.int64), np.full((len(series), n), np.nan)
    off, deviation = off_level(series, k, min_rel)
    if off.all():
        return np.zeros(0, dtype=np.int64), deviation
    lead, trail = transient_runs(series)
    off[:lead] = False
    off[n - trail:] = False
    return np.flatnonzero(off), deviation


def segment_extrema(x: np.ndarray, starts: np.ndarray, stops: np.ndarray):
    """(min, max) of ``x[start:stop]`` for each cycle, vectorised with ``reduceat``."""
    starts = np.asarray(starts, dtype=np.int64)
    stops = np.asarray(stops, dtype=np.int64)
    if starts.size == 0:
        return np.zeros(0), np.zeros(0)
    # reduceat over consecutive [start_i, start_{i+1}) intervals, then only the wanted ones
    bounds = np.unique(np.concatenate([starts, stops]))
    bounds = bounds[bounds < x.size]
    mins = np.minimum.reduceat(x, bounds)
    maxs = np.maximum.reduceat(x, bounds)
    pos = np.searchsorted(bounds, starts)
    # cycles are contiguous [start, stop) with stop the next bound, so one interval per cycle
    return mins[pos], maxs[pos]


def high_level(x: np.ndarray, max_samples: int = 250_000) -> float:
    """Level of a chamber's high state: the median of the samples above the middle of its 5-95 % range
    or above the split between its two states (:func:`two_level_split`), whichever is lower, Pa.

    Both piston chambers are connected to the supply for part of every cycle (P1 in the return
    stroke, P2 in the forward stroke), so this is close to the supply pressure for either: within
    ±10 % of it on the simulator at 14-24 MPa supply and on the constructed cycles at 12-25 MPa.
    Tall braking peaks lift the middle of the range above the supply state itself: with a late
    spool switch (δ = 0.051 mm, P_out 2.5 MPa, P_in 16.2 MPa) P2 spends half the cycle at 14-18 MPa
    and peaks at 46 MPa, the middle was 18.4 MPa and the median above it 31.5 MPa, twice P1's 15.1,
    which the level check refused as a unit error; the two-state split lies below the supply state.
    NaN if ``x`` holds no finite sample.
    """
    y = np.asarray(x[:: max(1, x.size // max_samples)], dtype=np.float64)
    y = y[np.isfinite(y)]
    if y.size == 0:
        return float("nan")
    lo, hi = np.percentile(y, [5, 95])
    return float(np.median(y[y >= min(0.5 * (lo + hi), two_level_split(y))]))


def two_level_split(x: np.ndarray, bins: int = 256) -> float:
    """The level that splits ``x`` best into two states (Otsu's threshold on its 1-99 % histogram).

    A piston chamber spends most of each cycle either vented (near the return pressure or the
    cavitation floor) or on supply; the split lies between those states whatever the height of the
    short spikes. Returns +inf for a constant signal.
    """
    lo, hi = np.percentile(x, [1, 99])
    if not hi > lo:
        return math.inf
    counts, edges = np.histogram(x, bins=bins, range=(lo, hi))
    centres = 0.5 * (edges[1:] + edges[:-1])
    w0 = np.cumsum(counts)[:-1].astype(float)
    w1 = float(counts.sum()) - w0
    m0 = np.cumsum(counts * centres)[:-1]
    m1 = float((counts * centres).sum()) - m0
    with np.errstate(divide="ignore", invalid="ignore"):
        between = w0 * w1 * (m0 / w0 - m1 / w1) ** 2
    between = np.where((w0 > 0) & (w1 > 0), between, -1.0)
    return float(edges[1:-1][int(np.argmax(between))])


#: A measured chamber at the floor reads the floor plus the sensor's noise and zero offset, so about
#: half its samples would lie above the floor itself. Cavitation is counted where a short moving
#: average of the channel (this long) lies within a band above the floor: the sensor's zero
#: tolerance plus 3 standard deviations of the averaged noise.
CAVITATION_SMOOTHING_S = 4.4e-5
CAVITATION_OFFSET_PA = 5.0e4          # zero tolerance: ~0.1 % of a 50 MPa sensor's range
CAVITATION_NOISE_K = 3.0
#: Widest band, Pa. A chamber also passes through the band outside its floor: the simulator's front
#: chamber spends 0.008 / 0.05 / 0.22 / 2.2 ms per cycle between 0.05 and 0.2 / 0.3 / 0.5 / 1.0 MPa
#: above the floor, beside 0.67 ms at it. At 51.2 kHz the 44 µs average is 3 samples, so 0.2-0.4
#: MPa of noise gave bands of 0.56-0.94 MPa and a front cavitation time of 0.99 / 1.6 / 2.7 ms for
#: the model's 0.67 (+48 / +140 / +310 %; +29 % at 204.8 kHz with 0.4 MPa). Beyond this band the
#: count is made within it and divided by the fraction of floor readings it takes in, Φ(band / σ of
#: the averaged noise), σ measured on the floor itself (:meth:`FloorTime.coverage`).
CAVITATION_BAND_MAX_PA = 2.0e5


#: Absolute vacuum as a gauge pressure at standard atmosphere, Pa. A chamber reading more than the
#: sensor zero tolerance (:data:`CAVITATION_OFFSET_PA`) below it has a zero offset.
VACUUM_PA = -101325.0


class FloorTime:
    """Samples of one channel at the cavitation floor, counted block by block.

    A sample counts when the ``n``-sample moving average centred on it is at or below
    ``CAVITATION_PA + band`` (see :data:`CAVITATION_SMOOTHING_S`); where the band is capped at
    :data:`CAVITATION_BAND_MAX_PA`, the count is divided by :meth:`coverage`. The floor readings
    (:meth:`level_pa`) are those within the uncapped band. Feed the channel in order with
    :meth:`add` (offset, samples), then call :meth:`per_cycle`. The band comes from the noise of
    the first block unless ``noise_pa`` is given.

    Parameters
    ----------
    fs : float
        Sample rate, Hz.
    noise_pa : float or None
        White-noise standard deviation of the channel, Pa.
    """

    _SUB = 256                       # sub-block of the minimum pre-check, samples
    _DEVS_KEPT = 1 << 18             # floor readings kept for the noise of a capped band's coverage

    def __init__(self, fs: float, noise_pa: float | None = None):
        self.fs = float(fs)
        self.n = max(1, int(round(CAVITATION_SMOOTHING_S * self.fs))) | 1          # odd: centred
        self.noise_pa = noise_pa
        self.band_pa = None             # the band the time is counted in (at most the cap)
        self.wide_band_pa = None        # zero tolerance + 3 σ of the averaged noise: floor readings
        self._tail = np.zeros(0)
        self._idx = []
        self._values = []               # every 8th counted sample's reading, for level_pa
        self._joined = None             # (chunks joined, their readings): _floor_readings
        self._in = []                   # with a capped band: which centres of the wide band are in it ...
        self._devs = []                 # ... and their readings less their window's mean (the noise)
        self._n_devs = 0
        self._coverage = None

    def add(self, offset: int, x: np.ndarray) -> None:
        x = np.asarray(x, dtype=np.float64)
        if self.band_pa is None:
            if self.noise_pa is None:
                from .strikes import noise_std

                self.noise_pa = noise_std(x, max_samples=1 << 17)        # 0.64 s at 204.8 kHz
            self.wide_band_pa = CAVITATION_OFFSET_PA + CAVITATION_NOISE_K * self.noise_pa / math.sqrt(self.n)
            self.band_pa = min(self.wide_band_pa, CAVITATION_BAND_MAX_PA) if self.n > 1 else self.wide_band_pa
        n = self.n
        if self._tail.size:            # windows across the previous block's end: a short joint
            joint = np.concatenate([self._tail, x[:n - 1]])
            if joint.size >= n:
                centres, means = self._centres_below(joint)
                self._idx.append(centres + offset - self._tail.size)
                self._keep(joint, centres, means)
        if x.size >= n:
            centres, means = self._centres_below(x)
            self._idx.append(centres + offset)
            self._values.append(x[centres[::8]])
            self._keep(x, centres, means)
        y = np.concatenate([self._tail, x]) if x.size < n - 1 else x
        self._tail = y[y.size - (n - 1):].copy() if n > 1 else np.zeros(0)

    @property
    def capped(self) -> bool:
        """The band is narrower than zero tolerance + 3 σ of the averaged noise (see
        :data:`CAVITATION_BAND_MAX_PA`): the count is divided by :meth:`coverage`."""
        return self.band_pa is not None and self.band_pa < self.wide_band_pa

    def _keep(self, y, centres, means) -> None:
        if self.capped:
            inside = means <= CAVITATION_PA + self.band_pa
            self._in.append(inside)
            at = np.flatnonzero(inside)[:max(0, self._DEVS_KEPT - self._n_devs)]    # (the noise is steady)
            self._devs.append((y[centres[at]] - means[at]).astype(np.float32))
            self._n_devs += at.size

    def coverage(self) -> float:
        """Fraction of the floor's averaged readings that lie within the band, Φ(band / σ̄).

        1 when the band is not capped. σ̄ = σ/√n is the noise of the n-sample average, σ the robust
        spread (1.4826 · MAD) of the counted readings less their window's average, divided by
        √(1 − 1/n): for white noise that difference is independent of the average, so the selection
        by the average leaves it alone, and on a line (an edge into the floor) it is zero. The floor is
        taken at −0.09 MPa (a zero offset within the 0.05 MPa tolerance moves the coverage by up to
        ±0.06 at 51.2 kHz with 0.4 MPa of noise, ±0.01 at 0.2 MPa).
        """
        if not self.capped:
            return 1.0
        if self._coverage is None:
            devs = np.concatenate(self._devs) if self._devs else np.zeros(0)
            if devs.size < 8:
                self._coverage = 1.0
            else:
                sigma = 1.4826 * float(np.median(np.abs(devs - np.median(devs)))) / math.sqrt(1.0 - 1.0 / self.n)
                z = self.band_pa / (sigma / math.sqrt(self.n)) if sigma > 0 else np.inf
                self._coverage = float(0.5 * (1.0 + math.erf(z / math.sqrt(2.0))))
        return self._coverage

    def _centres_below(self, y: np.ndarray) -> tuple:
        """Indices ``c`` in ``[h, len(y) − h)`` whose window ``y[c − h : c + h + 1]`` averages below,
        and those averages.

        A window's mean can only be that low if its minimum is, so only the sub-blocks of
        :data:`_SUB` samples whose minimum (or a neighbour's) is at or below the threshold are
        evaluated: a chamber spends most of its cycle far above the floor.
        """
        n, h, sub = self.n, self.n // 2, self._SUB
        thr = CAVITATION_PA + self.wide_band_pa
        m = y.size // sub
        mins = np.empty(m + 1)
        mins[:m] = y[:m * sub].reshape(m, sub).min(axis=1) if m else mins[:0]
        mins[m] = y[m * sub:].min() if y.size > m * sub else np.inf
        hot = mins <= thr
        hot[:-1] |= hot[1:]                           # a window reaches h samples into the neighbours
        hot[1:] |= hot[:-1].copy()
        blocks = np.flatnonzero(hot)
        if blocks.size == 0:
            return np.zeros(0, dtype=np.int64), np.zeros(0)
        if blocks.size > 0.25 * hot.size:              # mostly near the floor: one pass over everything
            sums = np.convolve(y, np.ones(n), mode="valid")                # sums[j]: y[j : j + n]
            at = np.flatnonzero(sums <= thr * n)
            return at + h, sums[at] / n
        centres = (blocks * sub)[:, None] + np.arange(sub)[None, :]          # (K, sub)
        ok = (centres >= h) & (centres < y.size - h)
        rows = np.clip((blocks * sub - h)[:, None] + np.arange(sub + 2 * h)[None, :], 0, y.size - 1)
        c = np.zeros((blocks.size, sub + 2 * h + 1))
        np.cumsum(y[rows], axis=1, out=c[:, 1:])
        sums = c[:, n:] - c[:, :-n]                                 # sum of y[centre − h : centre + h + 1]
        below = (sums <= thr * n) & ok
        return centres[below], sums[below] / n

    def _floor_readings(self) -> np.ndarray:
        """The readings kept for :meth:`level_pa`, joined once per chunk added (the three level
        methods each joined them again, twice for :meth:`level_noise_pa`)."""
        if self._joined is None or self._joined[0] != len(self._values):
            values = np.concatenate(self._values) if self._values else np.zeros(0)
            self._joined = (len(self._values), values)
        return self._joined[1]

    def level_pa(self) -> float | None:
        """Median reading where the channel is counted at the floor, Pa (None if it never is).

        On a cavitating chamber this is where the sensor reads the floor: −0.09 MPa plus its zero
        offset. Below :data:`VACUUM_PA` it is an offset (no chamber holds less than vacuum).
        """
        values = self._floor_readings()
        return float(np.median(values)) if values.size else None

    def level_spread_pa(self) -> float | None:
        """Robust spread (1.4826 · MAD) of the readings behind :meth:`level_pa`, Pa: about the
        sensor noise where the chamber sits flat at its floor."""
        values = self._floor_readings()
        if not values.size:
            return None
        return float(1.4826 * np.median(np.abs(values - np.median(values))))

    def level_noise_pa(self) -> float | None:
        """Standard error of :meth:`level_pa`, Pa: 1.2533 · :meth:`level_spread_pa` / √(readings behind
        it) (the median of Gaussian noise). A few cycles give few readings: on 1-2 cycles of the bundled
        sample (~15-30 readings at 0.23 MPa of noise) it is ~0.05-0.07 MPa, as large as the offsets
        the level is judged for."""
        values = self._floor_readings()
        if not values.size:
            return None
        return float(1.2533 * self.level_spread_pa() / math.sqrt(values.size))

    def per_cycle(self, starts, stops) -> np.ndarray:
        """Time at the floor within ``[start, stop)`` of each cycle, s."""
        idx = np.concatenate(self._idx) if self._idx else np.zeros(0, dtype=np.int64)
        if self.capped:
            idx = idx[np.concatenate(self._in)] if self._in else idx[:0]
        counts = np.searchsorted(idx, np.asarray(stops)) - np.searchsorted(idx, np.asarray(starts))
        return counts / self.fs / self.coverage()


#: Shortest flat stretch taken for a chamber's floor plateau by :func:`floor_plateau`, s (at least
#: 8 samples). The simulator's front chamber sits at the floor ~0.67 ms per cycle.
FLOOR_PLATEAU_S = 2.0e-4


def floor_plateau(x: np.ndarray, starts, stops, fs: float, noise_pa: float, max_level: float = np.inf):
    """Level of each cycle's lowest flat stretch: where a chamber sits at its floor, Pa.

    Per cycle ``[start, stop)``, the window of ``m ≈ max(8, FLOOR_PLATEAU_S · fs)`` samples (a whole
    number of blocks of ``m // 4``, on whose boundaries it starts) with the lowest mean is taken; it is a plateau when its readings' robust spread (1.4826 · MAD) is within
    2 noise σ + :data:`CAVITATION_OFFSET_PA`, as in the below-vacuum check (a dip through a minimum
    spreads more).

    Parameters
    ----------
    x : ndarray, shape (n_samples,)
        Channel, Pa.
    starts, stops : array of int
        Cycle bounds, samples.
    fs : float
        Sample rate, Hz.
    noise_pa : float
        White-noise standard deviation of the channel, Pa.
    max_level : float
        Lowest windows whose mean lies above this are not judged (NaN), Pa.

    Returns
    -------
    level : ndarray, shape (n_cycles,)
        Median of the lowest window of each cycle, Pa; NaN where it is no plateau (or the cycle is
        shorter than a window).
    depth : ndarray, shape (n_cycles,)
        How far the cycle's 10th percentile lies above that level, Pa: a cavitating chamber's floor is
        a short stretch below the rest of its low phase, while a chamber vented at a steady pressure
        spends far more than a tenth of the cycle at its lowest level (depth about 0 or below).
    m : int
        Window length, samples.
    """
    x = np.asarray(x, dtype=np.float64)
    m = max(8, int(round(FLOOR_PLATEAU_S * fs)))
    level = np.full(len(starts), np.nan)
    depth = np.full(len(starts), np.nan)
    flat_max = 2.0 * noise_pa + CAVITATION_OFFSET_PA
    # window means on block averages of k samples (one pass over the channel; windows of mb blocks)
    k = max(1, m // 4)
    mb = m // k
    m = mb * k
    nb = x.size // k
    blocks = x[:nb * k].reshape(nb, k).mean(axis=1)
    ref = float(np.nanmedian(blocks[::max(1, nb // 100_000)])) if nb else 0.0
    c = np.concatenate([[0.0], np.cumsum(blocks - ref)])
    means = (c[mb:] - c[:-mb]) / mb + ref                   # means[q]: x[q·k : q·k + m]
    for i, (a, b) in enumerate(zip(np.asarray(starts), np.asarray(stops))):
        qa, qb = -(-int(a) // k), int(b) // k - mb + 1      # windows wholly inside [a, b)
        if qb <= qa:
            continue
        mw = means[qa:qb]
        if not np.isfinite(mw).all():
            continue
        q = qa + int(np.argmin(mw))
        if means[q] > max_level:
            continue
        w = x[q * k:q * k + m]
        med = _quantile(w, 0.5)
        if 1.4826 * _quantile(np.abs(w - med), 0.5) <= flat_max:
            level[i] = med
            depth[i] = _quantile(x[a:b], 0.1) - med
    return level, depth, m


def _quantile(v: np.ndarray, q: float) -> float:
    """``np.quantile(v, q)`` (linear interpolation) of a finite 1-D array, by one partial sort.

    The same value as numpy's, without its per-call overhead, which over a recording's thousands of
    cycles cost more than the sorting (:func:`floor_plateau`).
    """
    pos = q * (v.size - 1)
    lo = int(pos)
    if lo + 1 >= v.size:
        return float(np.partition(v, lo)[lo])
    part = np.partition(v, (lo, lo + 1))
    return float(part[lo] + (pos - lo) * (part[lo + 1] - part[lo]))


#: a sensor driven past its range holds its last code: this many consecutive samples at a
#: channel's maximum (39 µs at 204.8 kHz) mark it as clipped. Noise makes a true peak a single
#: sample; even noise-free data quantised to 0.1 bar holds a 1 kHz ring's crest for only ~5.
CLIP_MIN_RUN = 8


class TopRail:
    """Samples held at a channel's maximum: the flat top of a sensor driven past its range.

    Feed the channel block by block with :meth:`add` (offset, samples), then call
    :meth:`result`. Only the upper rail is checked: a chamber at the cavitation floor is
    physically flat at the bottom. A channel that repeats values in more than
    ``max_repeat_fraction`` of its samples outside the held runs (noise-free data) is not
    judged (:attr:`judged` is False): its flat top may be real.

    Parameters
    ----------
    min_run : int
        Fewest consecutive samples at the maximum that count as clipping.
    rel_tol : float
        Samples within ``rel_tol·max(|max|, 0.1 MPa)`` of the maximum count as at the rail.
    """

    def __init__(self, min_run: int = CLIP_MIN_RUN, rel_tol: float = 1e-6, max_repeat_fraction: float = 0.02):
        self.min_run = int(min_run)
        self.rel_tol = float(rel_tol)
        self.max_repeat_fraction = float(max_repeat_fraction)
        self.max = -np.inf
        self._idx = []
        self._n = 0
        self._repeats = 0          # samples equal to the one before (noise-free or coarse data)
        self._last = np.nan
        #: False after :meth:`result` if the channel repeats values too often to be judged
        self.judged = True

    def _tol(self, value: float) -> float:
        return self.rel_tol * max(abs(value), 1e5)

    def add(self, offset: int, x: np.ndarray) -> None:
        x = np.asarray(x)
        if not x.size:
            return
        self._repeats += int(np.count_nonzero(x[1:] == x[:-1])) + int(x[0] == self._last)
        self._n += x.size
        self._last = x[-1]
        m = float(np.max(x))
        if math.isnan(m):                        # gaps: the maximum of the finite samples
            finite = np.isfinite(x)
            if not finite.any():
                return
            m = float(np.max(x[finite]))
        if m > self.max + self._tol(m):
            self.max = m
            self._idx = []
        if m >= self.max - self._tol(self.max):
            self._idx.append(np.flatnonzero(x >= self.max - self._tol(self.max)) + int(offset))

    def add_array(self, x: np.ndarray, block: int = 1 << 20) -> None:
        """:meth:`add` a whole channel in blocks (small temporaries: fresh memory is slow)."""
        for a in range(0, x.size, block):
            self.add(a, x[a:a + block])

    def result(self, starts, stops, fs: float, judged: bool | None = None):
        """Where the channel sits at its maximum in runs of ``min_run`` or more samples.

        ``judged`` True overrides the repeat test (a channel :func:`flat_runs` found noisy, whose
        repeats lie at its rails or in dropouts).

        Returns
        -------
        rail : float or None
            The held value, Pa; None if the channel is not clipped.
        per_cycle_s : ndarray
            Time at the rail within ``[start, stop)`` of each cycle, s (zeros if not clipped).
        total_s : float
            Time at the rail over the whole channel, s.
        """
        starts, stops = np.asarray(starts), np.asarray(stops)
        none = (None, np.zeros(starts.size), 0.0)
        if not self._idx:
            return none
        idx = np.concatenate(self._idx)
        if idx.size < self.min_run:
            return none
        # runs of consecutive indices
        breaks = np.flatnonzero(np.diff(idx) != 1) + 1
        first = np.concatenate([[0], breaks])
        last = np.concatenate([breaks, [idx.size]])
        keep = (last - first) >= self.min_run
        if not keep.any():
            return none
        # A sensor with noise never repeats a value for long, except at its rail. If the channel repeats
        # values elsewhere too (noise-free simulated or constructed data, or very coarse quantisation),
        # a flat top may be real and cannot be told from clipping.
        at_rail_pairs = int(idx.size - first.size)          # consecutive pairs among the samples at the rail
        if not judged and self._repeats - at_rail_pairs > self.max_repeat_fraction * max(self._n, 1):
            self.judged = False
            return none
        held = np.concatenate([idx[a:b] for a, b in zip(first[keep], last[keep])])
        counts = np.searchsorted(held, stops) - np.searchsorted(held, starts)
        return self.max, counts / float(fs), held.size / float(fs)


#: a sensor that carries white noise never repeats a reading for this many samples (0.1 ms at
#: 204.8 kHz): such a run is a dropout (a loose connector, a dead channel, an acquisition that
#: holds its last value), unless it sits at the channel's maximum or minimum (a rail, below)
HELD_MIN_RUN = 20
#: a run at the channel's maximum or minimum longer than this is a dead channel, not clipping: a
#: chamber is clipped for a part of each cycle (the sample's P2 cut at 22 MPa: 1-6 ms per cycle), s
RAIL_MAX_RUN_S = 0.02
#: median |second difference| over median |first difference| (non-zero ones) above this: the
#: channel carries white noise (√3 for pure white noise; 1.5-1.7 on the bundled sample and the
#: constructed recordings with 2 kPa-0.2 MPa noise, below 0.06 on noise-free simulator output)
WHITE_NOISE_RATIO = 1.0


@dataclass
class FlatRuns:
    """Runs of identical consecutive readings in one channel (:func:`flat_runs`).

    ``starts``/``stops`` are sample indices (stop exclusive), ``values`` the held readings, Pa.
    ``kind`` of each run: ``"top"`` / ``"bottom"`` (at the channel's maximum / minimum, at least
    :data:`CLIP_MIN_RUN` samples and at most :data:`RAIL_MAX_RUN_S`: a clipped sensor) or
    ``"held"`` (elsewhere, or longer: a dropout). Only a channel with white noise (``noisy``) and
    few repeated readings outside the runs (``judged``) is judged; otherwise ``kind`` is empty.
    """
    starts: np.ndarray
    stops: np.ndarray
    values: np.ndarray
    kind: np.ndarray
    noisy: bool
    judged: bool
    n_samples: int
    short_repeats: int


def white_noise_ratio(x: np.ndarray, block: int = 4096, n_blocks: int = 64) -> float:
    """Median |Δ²x| / median |Δx| over the live blocks of ``x`` (0 if none is live).

    ≈ √3 for white noise; ≪ 1 for a smooth (noise-free) signal. ``n_blocks`` blocks spread over
    the channel; a block is live if at least half of its first differences exceed rounding
    (a noisy sensor's readings always change; noise-free simulated or constructed data, or a dead
    stretch, repeat, and the rare edges between their flat parts can ring like noise once resampled).
    """
    x = np.asarray(x)
    if x.size < 4:
        return 0.0
    block = min(block, x.size)
    firsts = np.unique(np.linspace(0, x.size - block, n_blocks).astype(np.int64))
    d1s, d2s = [], []
    for a in firsts:
        y = np.asarray(x[a:a + block], dtype=np.float64)
        if not np.isfinite(y).any():
            continue
        d1 = np.diff(y)
        d2 = np.diff(d1)
        # differences of rounding size are no sensor noise (a constant stretch filtered or resampled
        # in floating point varies in its last digits)
        tiny = 1e-6 * float(np.nanmax(np.abs(y)))
        live = np.isfinite(d1) & (np.abs(d1) > tiny)
        if 2 * np.count_nonzero(live) < d1.size:
            continue
        d1s.append(d1[live])
        d2s.append(d2[np.isfinite(d2) & (np.abs(d2) > tiny)])
    if not d1s:
        return 0.0
    d1, d2 = np.abs(np.concatenate(d1s)), np.abs(np.concatenate(d2s))
    if d1.size < 100 or d2.size < 100:
        return 0.0
    return float(np.median(d2) / np.median(d1))


def equal_runs(x: np.ndarray) -> tuple:
    """Runs of two or more identical consecutive readings of ``x``: (first sample, one past the last).

    NaN never equals NaN, so missing samples make no run. Shared by :func:`flat_runs` and
    :class:`HeldScan`.
    """
    n = x.size
    eq = np.zeros(n + 1, dtype=np.int8)
    eq[1:n] = x[1:] == x[:-1]
    edges = np.flatnonzero(np.diff(eq))         # eq[k] = 1: sample k equals sample k-1
    return edges[::2], edges[1::2] + 1


def flat_runs(x: np.ndarray, fs: float, min_run: int = CLIP_MIN_RUN, held_min_run: int = HELD_MIN_RUN,
              max_repeat_fraction: float = 0.02) -> FlatRuns:
    """Runs of ``min_run`` or more identical consecutive finite readings of a channel, classified.

    Parameters
    ----------
    x : ndarray, shape (n,)
        The channel, Pa (NaN for missing samples).
    fs : float
        Sample rate, Hz.
    min_run, held_min_run : int
        Fewest samples of a run at a rail / elsewhere that count.
    max_repeat_fraction : float
        A channel whose readings repeat (equal to the one before) outside the runs in more than this
        fraction of its samples (coarse quantisation) is not judged.
    """
    x = np.asarray(x, dtype=np.float64)
    n = x.size
    empty = np.zeros(0, dtype=np.int64)
    if n < 2:
        return FlatRuns(empty, empty, np.zeros(0), np.zeros(0, dtype=object), False, False, n, 0)
    run_first, run_stop = equal_runs(x)
    length = run_stop - run_first
    keep = length >= min_run
    starts, stops = run_first[keep], run_stop[keep]
    values = x[starts] if starts.size else np.zeros(0)
    hi, lo = float(np.fmax.reduce(x)), float(np.fmin.reduce(x))      # NaN ignored, no copy
    if not (math.isfinite(hi) and math.isfinite(lo)):
        hi = lo = 0.0
    tol = 1e-6 * max(abs(hi), abs(lo), 1e5)
    # repeated readings outside the runs and off the rails (a clipped sensor repeats its rail in
    # short runs too, where the noise dips back below it for a sample or two)
    short = ~keep & (x[run_first] < hi - tol) & (x[run_first] > lo + tol)
    short_repeats = int(np.sum(length[short] - 1))
    noisy = white_noise_ratio(x) > WHITE_NOISE_RATIO
    judged = noisy and short_repeats <= max_repeat_fraction * n
    kind = np.zeros(starts.size, dtype=object)
    if judged and starts.size:
        long = (stops - starts) > RAIL_MAX_RUN_S * fs
        top = (values >= hi - tol) & ~long
        bottom = (values <= lo + tol) & ~long & ~top
        kind[:] = "held"
        kind[top] = "top"
        kind[bottom] = "bottom"
        drop = (kind == "held") & ((stops - starts) < held_min_run)
        starts, stops, values, kind = starts[~drop], stops[~drop], values[~drop], kind[~drop]
    elif starts.size:
        starts, stops, values, kind = empty, empty, np.zeros(0), np.zeros(0, dtype=object)
    return FlatRuns(starts, stops, values, kind, noisy, judged, n, short_repeats)


#: a change of level between two parts of the cycles (rock, feed, supply, or a sensor zero step)
#: is judged only with this many cycles on either side
SHIFT_MIN_SEGMENT = 8
#: ... and warned of beyond this many standard errors of the difference (the within-part scatter,
#: with its lag-1 correlation) and this fraction of the level
SHIFT_K = 6.0
SHIFT_MIN_REL = 0.005


def level_shift(y, min_segment: int = SHIFT_MIN_SEGMENT):
    """The most significant split of a cycle series into two parts of different means.

    Parameters
    ----------
    y : array_like, shape (n,)
        A per-cycle quantity in cycle order (impact velocity, period).

    Returns
    -------
    (k, z, rel) or None
        The first cycle of the second part, the difference of the parts' means in standard errors
        (within-part standard deviation, the standard error widened by the residuals' lag-1
        correlation r as √((1 + r)/(1 − r)) when r > 0), and the difference relative to the first
        part's mean. None with fewer than ``2·min_segment`` finite values.
    """
    y = np.asarray(y, dtype=np.float64)
    y = y[np.isfinite(y)]
    n = y.size
    if n < 2 * min_segment:
        return None
    c = np.concatenate([[0.0], np.cumsum(y)])
    c2 = np.concatenate([[0.0], np.cumsum(y * y)])
    k = np.arange(min_segment, n - min_segment + 1)
    m1, m2 = c[k] / k, (c[n] - c[k]) / (n - k)
    ss = (c2[k] - k * m1 ** 2) + (c2[n] - c2[k] - (n - k) * m2 ** 2)
    s2 = np.maximum(ss, 0.0) / (n - 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.abs(m2 - m1) / np.sqrt(s2 * (1.0 / k + 1.0 / (n - k)))
    z = np.where(np.isfinite(z), z, 0.0)
    j = int(np.argmax(z))
    kk = int(k[j])
    resid = np.concatenate([y[:kk] - m1[j], y[kk:] - m2[j]])
    den = float(np.sum(resid ** 2))
    r = float(np.sum(resid[1:] * resid[:-1]) / den) if den > 0 else 0.0
    r = min(max(r, 0.0), 0.95)
    zz = float(z[j]) * math.sqrt((1.0 - r) / (1.0 + r))
    return kk, zz, float((m2[j] - m1[j]) / m1[j]) if m1[j] != 0 else 0.0


def linear_trend(y):
    """Least-squares straight line through a cycle series: (z, rel) or None.

    ``z`` is the slope in standard errors (residual scatter, widened by the residuals' lag-1
    correlation r as √((1 + r)/(1 − r)) when r > 0), ``rel`` the change along the line from the
    first to the last cycle relative to the mean. None with fewer than ``2·SHIFT_MIN_SEGMENT``
    finite values.
    """
    y = np.asarray(y, dtype=np.float64)
    y = y[np.isfinite(y)]
    n = y.size
    if n < 2 * SHIFT_MIN_SEGMENT:
        return None
    x = np.arange(n) - 0.5 * (n - 1)
    m = float(y.mean())
    sxx = float(np.sum(x * x))
    b = float(np.sum(x * (y - m)) / sxx)
    res = y - m - b * x
    den = float(np.sum(res ** 2))
    if den <= 0:
        return None
    r = min(max(float(np.sum(res[1:] * res[:-1]) / den), 0.0), 0.95)
    se = math.sqrt(den / (n - 2) / sxx)
    return abs(b) / se * math.sqrt((1.0 - r) / (1.0 + r)), (b * (n - 1) / m if m != 0 else 0.0)


#: a mains line (50 or 60 Hz) in a chamber pressure above this amplitude is warned of, Pa (0.1 MPa, as in
#: the constructed and simulated test recordings, moves nothing; 0.3 MPa draws offset warnings)
HUM_MIN_PA = 1.5e5


def line_amplitudes(x: np.ndarray, fs: float, freqs, rate: float = 1000.0, max_points: int = 16384) -> dict:
    """{f: (amplitude of a sinusoid at f Hz in x, the spectrum's level beside it)}, Pa.

    ``x`` is block-averaged to about ``rate`` Hz (a low-pass that keeps 99.6 % of 50 Hz and nulls
    the multiples of ``rate``), its mean removed and missing samples set to it, then Hann-windowed;
    the amplitude is the largest of the single-frequency transforms at f − 0.3, f, f + 0.3 Hz (a
    mains frequency off by 0.6 %), the level beside it the median of those at f ± 4, 6, 8 Hz (a
    cycling drill's harmonics and their spread).
    """
    q = max(1, int(fs // rate))
    nb = min(x.size // q, max_points)                    # hum is steady: the first ~16 s tell it
    out = {f: (0.0, 0.0) for f in freqs}
    if nb < 16:
        return out
    y = np.asarray(x[:nb * q], dtype=np.float64).reshape(nb, q).mean(axis=1)
    finite = np.isfinite(y)
    if finite.sum() < 16:
        return out
    y = np.where(finite, y - y[finite].mean(), 0.0)
    w = np.hanning(nb)
    yw = (y * w).astype(np.complex128)
    t = (np.arange(nb) + 0.5 * (q - 1) / q) * (q / fs)
    norm = 2.0 / float(w.sum())
    offsets = np.array([-0.3, 0.0, 0.3, -8.0, -6.0, -4.0, 4.0, 6.0, 8.0])
    for f in freqs:
        amps = np.abs(np.exp(-2j * np.pi * np.outer(f + offsets, t)) @ yw) * norm
        out[f] = (float(amps[:3].max()), float(np.median(amps[3:])))
    return out


class HeldScan:
    """:func:`flat_runs`' dropouts ("held" runs) of a channel read block by block (the valve chambers).

    Feed blocks with :meth:`add`; :meth:`held` then gives the runs of :data:`HELD_MIN_RUN` or more
    identical readings off the channel's maximum and minimum, if the channel carries white noise
    (median :func:`white_noise_ratio` of its live blocks) and repeats readings outside long runs in
    at most 2 % of its samples. A run across a block boundary is judged in its two parts.
    """

    def __init__(self, min_run: int = HELD_MIN_RUN):
        self.min_run = int(min_run)
        self.runs = []
        self.ratios = []
        self.short = 0
        self.n = 0
        self.hi, self.lo = -np.inf, np.inf

    def add(self, offset: int, x: np.ndarray) -> None:
        x = np.asarray(x, dtype=np.float64)
        if x.size < 2:
            return
        self.n += x.size
        self.hi, self.lo = max(self.hi, float(np.fmax.reduce(x))), min(self.lo, float(np.fmin.reduce(x)))
        first, stop = equal_runs(x)
        long = (stop - first) >= self.min_run
        self.short += int(np.sum(stop[~long] - first[~long] - 1))
        for a, b in zip(first[long], stop[long]):
            self.runs.append((int(a) + int(offset), int(b) + int(offset), float(x[a])))
        if len(self.ratios) < 16:                      # the noise is judged on the first live blocks
            r = white_noise_ratio(x, n_blocks=4)
            if r > 0:
                self.ratios.append(r)

    def held(self) -> list:
        """[(start, stop, value)] of the dropouts, samples and Pa; empty if the channel is not judged."""
        if not self.ratios or float(np.median(self.ratios)) <= WHITE_NOISE_RATIO or self.short > 0.02 * self.n:
            return []
        tol = 1e-6 * max(abs(self.hi), abs(self.lo), 1e5)
        return [r for r in self.runs if self.lo + tol < r[2] < self.hi - tol]
