"""Per-cycle quantities derived from the pressures and the reconstructed velocity."""

from __future__ import annotations

import numpy as np

#: Cavitation floor, Pa gauge (the paper's −0.09 MPa).
CAVITATION_PA = -9.0e4

#: summary key -> channel
CHAMBERS = {"front": "P1", "rear": "P2", "valve_left": "P3", "valve_right": "P4"}


def impact_energy(m_p: float, velocity):
    """Kinetic energy ½·m_p·v², J."""
    v = np.asarray(velocity, dtype=float)
    return 0.5 * m_p * v * v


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


def time_below(x: np.ndarray, starts, stops, fs: float, threshold: float = CAVITATION_PA) -> np.ndarray:
    """Time in s at or below ``threshold`` within ``[start, stop)`` of each cycle."""
    idx = np.flatnonzero(np.asarray(x) <= threshold)
    counts = np.searchsorted(idx, np.asarray(stops)) - np.searchsorted(idx, np.asarray(starts))
    return counts / float(fs)
