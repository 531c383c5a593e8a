"""Strike-count errors the what-if audit (scripts/whatif_audit.py, n 128) found silent on seeds 2 and 3,
and the strike-to-strike guard (``analysis._check_periods``).

Each point is reproduced with the audit's own draw and noise (seeded by ``(seed, point)``), simulated
for 0.5 s, and its strikes compared with the simulator's truth (``events["strikes"]``).
"""

import types
import warnings

import numpy as np
import pandas as pd
import pytest

from audit_points import check_point, simulate_point
from pipeline.analysis import _check_periods
from pipeline.errors import DrillprocWarning

GUARD = "near-constant period"


@pytest.fixture(scope="module")
def sims(audit):
    return {(seed, point): simulate_point(audit, seed, point) for seed, point in ((2, 51), (3, 17), (3, 66))}


def _check(audit, sim, seed, point, noise_pa):
    """Every true strike found within 2 samples, none spurious, the mean impact velocity within 1e-3,
    and no guard warning. Returns the analysis."""
    res, messages = check_point(audit, sim, seed, point, noise_pa)
    assert not [m for m in messages if GUARD in m]
    return res


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_a_ringing_crest_at_the_end_is_no_strike(audit, sims, noise_pa):
    """Seed 2, point 51: P2 rings ±10 MPa on supply; a crest 1.1 ms before the end, judged on the 0.5 ms
    of P2 after it, outranked the last strike, and a crest 938 samples before that was taken: 14 / 13
    strikes, impact velocity -5.1 %, no warning."""
    sim = sims[2, 51]
    assert 0.40 < np.median(sim.recording["x_v"][sim.recording.events["strikes"]]) / sim.params.s_v < 0.50
    res = _check(audit, sim, 2, 51, noise_pa)
    assert any("end of the recording" in r["reason"] for r in res.detection.rejected)


def test_alternating_cycles_give_the_strike_period_not_two(audit, sims):
    """Seed 3, point 17: periods alternate by 0.4 ms; P2's autocorrelation peaked higher at two periods,
    T0 came out 56 ms and the first strike (within 0.5·T0 of the start) was dropped: 9 / 10."""
    sim = sims[3, 17]
    truth = sim.recording.events["strikes"]
    res = _check(audit, sim, 3, 17, 0.0)
    assert res.detection.period_s * sim.recording.fs == pytest.approx(np.median(np.diff(truth)), rel=0.03)


def test_a_rebound_on_supply_near_the_end_is_found(audit, sims):
    """Seed 3, point 66: the last strike (a rebound on supply, 2.47 ms before the end) failed "P2 low
    after it" on the cut window, where P2 was still high: 13 / 14 strikes."""
    sim = sims[3, 66]
    truth = sim.recording.events["strikes"]
    assert (sim.recording.n_samples - truth[-1]) / sim.recording.fs > 2e-3
    _check(audit, sim, 3, 66, 2e5)


def _result(strikes, accepted, rejected=()):
    """A stand-in AnalysisResult with the fields the guard reads (strikes at 10 kHz)."""
    strikes = np.asarray(strikes)
    fs = 1.0e4
    period = np.diff(strikes) / fs
    cycles = pd.DataFrame({"cycle": accepted, "period_s": period[list(accepted)]})
    return types.SimpleNamespace(strikes=strikes, fs=fs, cycles=cycles, rejected=list(rejected),
                                 summary={"source": {"file": "rec.h5"}, "warnings": []})


def test_the_guard_names_a_strike_that_splits_a_period():
    s = list(np.arange(10) * 250)
    s.insert(6, 1400)                                    # 0.6 of the period after the strike at 1250
    res = _result(s, accepted=range(10))
    with pytest.warns(DrillprocWarning, match=GUARD) as w:
        _check_periods(res)
    text = str(w[0].message)
    assert "cycle 5 (0.1250-0.1400 s) is 0.60x" in text and "cycle 6 (0.1400-0.1500 s) is 0.40x" in text
    assert "0.1400" in text and res.summary["warnings"]


def test_the_guard_names_a_rejected_double_cycle_and_not_steady_cycles():
    s = np.concatenate([np.arange(6) * 250, 1750 + np.arange(6) * 250])      # the strike at 1500 missed
    res = _result(s, accepted=[i for i in range(11) if i != 5],
                  rejected=[{"cycle": 5, "start_time_s": 0.125, "end_time_s": 0.175,
                             "reason": "period 50.00 ms is 2.00x the median period 25.00 ms"}])
    with pytest.warns(DrillprocWarning, match=r"cycle 5 \(0.1250-0.1750 s\) is 2.00x .*rejected; a strike missed"):
        _check_periods(res)
    # ±5 % scatter (a working drill on varying rock) is no finding
    rng = np.random.default_rng(0)
    steady = np.concatenate([[0], np.cumsum(250 * (1 + rng.uniform(-0.05, 0.05, 12)))]).astype(int)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _check_periods(_result(steady, accepted=range(12)))
