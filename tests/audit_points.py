"""What-if audit points reproduced in the tests (tests/test_analysis_audit_points*.py).

A point is the audit's own draw (``whatif_audit.sample(128, seed)[point]``, scripts/whatif_audit.py,
loaded by the ``audit`` fixture of conftest.py), simulated for 0.5 s (1 s without a steady state in
0.5 s; synthetic), and analysed noise-free or with the audit's own noise (``whatif_audit._noisy``, seeded by ``(seed, point)``); the
found strikes are compared with the simulator's truth (``events["strikes"]``) and the mean impact
velocity with its summary's.
"""

import warnings

import numpy as np
import pytest

from pipeline.analysis import analyse
from pipeline.errors import DrillprocWarning
from pipeline.sim.simulate import simulate


def simulate_point(audit, seed: int, point: int):
    """The simulator's 0.5 s run at audit point ``point`` of ``seed`` (n 128), or 1 s where 0.5 s reach
    no steady state (as the audit's ``audit_point``); it must succeed."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for duration in (0.5, 1.0):
            sim = simulate(duration=duration, overrides=audit.sample(128, seed=seed)[point])
            if sim.success or "No steady state" not in sim.message:
                break
    assert sim.success, sim.message
    return sim


def analyse_point(audit, sim, seed: int, point: int, noise_pa: float, decimate: int = 1):
    """``analyse`` (no sensitivity) of the run, with the audit's noise draw of ``noise_pa`` RMS Pa on
    P1-P4 (none at 0), at 204.8 / ``decimate`` kHz (``whatif_audit.decimated`` before the noise, as the
    audit's ``--decimate``). Returns the result and the messages of the DrillprocWarnings it issued."""
    base = audit.decimated(sim.recording, decimate)
    rec = base if noise_pa == 0 else audit._noisy(base, noise_pa, np.random.SeedSequence([seed, point]))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = analyse(rec, sim.params, sensitivity=False)
    return res, [str(w.message) for w in caught if issubclass(w.category, DrillprocWarning)]


def spool_at_strikes(sim) -> float:
    """The spool's median position at the true strikes, as a fraction of its stroke (0: switched
    before the strike, 1: not yet left its stop)."""
    return float(np.median(sim.recording["x_v"][sim.recording.events["strikes"]]) / sim.params.s_v)


def offsets(found, truth):
    """Distance of every found strike to its nearest true one, and of every true one to its nearest
    found one, samples."""
    d = np.abs(np.asarray(found)[:, None] - np.asarray(truth)[None, :])
    return d.min(axis=1), d.min(axis=0)


def assert_timed(res, sim, samples: int = 2, rel: float = 1e-3) -> None:
    """Every true strike found within ``samples``, none spurious, and the mean impact velocity within
    ``rel`` of the simulator's."""
    truth = sim.recording.events["strikes"]
    to_truth, to_found = offsets(res.strikes, truth)
    assert res.strikes.size == truth.size                   # no spurious strike
    assert to_truth.max() <= samples and to_found.max() <= samples
    v_sim = sim.summary["impact_velocity_m_s"]["mean"]
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(v_sim, rel=rel)


def check_point(audit, sim, seed: int, point: int, noise_pa: float, spool_range=None):
    """The regime (:func:`spool_at_strikes` strictly inside ``spool_range``, if given), then
    :func:`analyse_point` and :func:`assert_timed`. Returns the result and its warnings' messages."""
    if spool_range is not None:
        lo, hi = spool_range
        assert lo < spool_at_strikes(sim) < hi
    res, messages = analyse_point(audit, sim, seed, point, noise_pa)
    assert_timed(res, sim)
    return res, messages
