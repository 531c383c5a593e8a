"""P1 that is not the front chamber (session 22's audit).

With a valve chamber's channel mapped as P1 (P1 swapped with P3 or P4 at the export or at ingest) the
analysis ran as usual: strikes timed, every cycle closed under eq. 27, a tight interval, exit 0 and no
warning, at impact velocities 2-12 % high (simulator +12.0 % / +10.2 %, bundled sample +1.9 % / +6.5 %).
The front and rear chambers alternate: the spool connects the supply to one of them at almost every
moment, and a valve chamber only around the spool's reversals, so no channel alternates with P2 as
closely as the front chamber does. Where P3 or P4 does so more closely than P1, it is named as the
probable front chamber.
"""

import warnings
from pathlib import Path

import numpy as np
import pytest

import pipeline
import pipeline.analysis as analysis
from pipeline.analysis import analyse
from pipeline.errors import DrillprocWarning
from pipeline.recording import ChannelInfo, Recording
from pipeline.sim import simulate

SAMPLE = Path(__file__).resolve().parents[1] / "sample_data" / "field_test_synthetic.h5"
MESSAGE = "so P1 is probably not the front chamber"


def _swapped(rec, a, b, keep=("P1", "P2", "P3", "P4")):
    """``rec``'s P1-P4 in memory with channels ``a`` and ``b`` exchanged (only those in ``keep``)."""
    chans = {k: np.array(rec[k]) for k in ("P1", "P2", "P3", "P4")}
    if a:
        chans[a], chans[b] = chans[b], chans[a]
    chans = {k: v for k, v in chans.items() if k in keep}
    return Recording(chans, rec.fs, [ChannelInfo(k, "Pa") for k in chans], synthetic=True)


def _analyse(rec, params=None):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = analyse(rec, params, sensitivity=False)
    texts = [str(w.message) for w in caught if issubclass(w.category, DrillprocWarning)]
    return res, [t for t in texts if MESSAGE in t]


@pytest.fixture(scope="module")
def run():
    r = simulate(duration=0.3)
    assert r.success, r.message
    return r


@pytest.mark.parametrize("other", ["P3", "P4"])
def test_a_valve_chamber_as_p1_is_warned_of_and_the_front_chamber_named(run, other):
    v_true = run.summary["impact_velocity_m_s"]["mean"]
    res, found = _analyse(_swapped(run.recording, "P1", other), run.params)
    # the failure this guards against: a wrong velocity that looks precise
    assert res.summary["impact_velocity_m_s"]["mean"] > 1.05 * v_true
    assert len(found) == 1, found
    assert f"P1 and {other} are probably swapped" in found[0]
    assert found[0].split(": ", 1)[1].startswith(f"{other} alternates with P2 more closely than P1 does")
    # (summary.warnings in the CLI's words, as summary.json keeps them)
    assert found[0].replace("channel_map={'P1': '<source name>'}", "--channel P1=<source name>") \
        in res.summary["warnings"]


def test_without_valve_chambers_p1_is_not_judged(run):
    """The front chamber's own fraction ranges too widely (0-30 % over the what-if points) to judge P1
    alone: a valve chamber as P1 with no P3/P4 recorded passes, as documented."""
    rec = _swapped(run.recording, "P1", "P3", keep=("P1", "P2"))
    _, found = _analyse(rec, run.params)
    assert found == []


def test_a_front_chamber_often_low_with_p2_is_not_taken_for_a_valve_chamber(monkeypatch):
    """What-if point 4 of seed 14 (P_out 2.5 MPa, precharge 4.2 MPa): P1 and P2 are both low for 17 % of
    the time, which an absolute limit of 10 % took for a swap; P3 and P4 are both low with P2 for 32-34 %,
    so P1 is the channel that alternates with P2 most closely, and nothing is warned of."""
    overrides = {"P_in": 14970397.371798754, "Q_in": 0.0015193328726105391, "m_p": 6.8838341099172835,
                 "K_rock": 640626309.703634, "delta": 0.0001231360255740583, "P_out": 2508917.413186282,
                 "P_h0": 4161117.970943451, "V_H0": 0.0009257012302987278, "s_v": 0.005284612994641066,
                 "x_4": 0.017724699812009928, "d_1": 0.015306139454245568, "d_2": 0.015306139454245568}
    r = simulate(duration=0.4, overrides=overrides)
    assert r.success, r.message
    seen = {}
    original = analysis._check_front_chamber

    def spy(*args, **kwargs):
        seen["found"] = original(*args, **kwargs)
        return seen["found"]

    monkeypatch.setattr(analysis, "_check_front_chamber", spy)
    _, found = _analyse(r.recording, r.params)
    f = seen["found"]
    assert f["P1"] > 0.10 and min(f["P3"], f["P4"]) > analysis.FRONT_SWAP_RATIO * f["P1"]
    assert found == []


@pytest.mark.parametrize("other", ["P3", "P4"])
def test_the_bundled_sample_with_a_valve_chamber_as_p1_is_warned_of(other):
    rec = pipeline.read(SAMPLE)
    _, found = _analyse(_swapped(rec, "P1", other))
    assert len(found) == 1 and f"P1 and {other} are probably swapped" in found[0]


@pytest.mark.parametrize("overrides", [{}, {"delta": 0.08e-3}, {"delta": 0.12e-3}, {"d_1": 0.017, "d_2": 0.017},
                                       {"P_in": 24e6}, {"P_out": 2.5e6}, {"K_rock": 1e9}])
def test_the_front_chamber_itself_is_not_warned_of(overrides):
    """The simulator across the δ and diameter studies and the supply, return and rock ranges (both low
    0.4-3.9 % of the time): no warning."""
    r = simulate(duration=0.3, overrides=overrides)
    assert r.success, r.message
    _, found = _analyse(r.recording, r.params)
    assert found == []


def test_the_fraction_is_that_of_a_known_pattern():
    """Two square waves, one low for 30 % of the period and one low for 80 % with 10 % of overlap in
    phase: both low for exactly 10 % of the time, by construction."""
    from pipeline.analysis import _both_low

    fs, n = 100_000.0, 200_000
    phase = (np.arange(n) % 1000) / 1000.0
    a = np.where(phase < 0.3, 0.0, 20e6)                      # low over [0, 0.3)
    b = np.where((phase >= 0.2) & (phase < 1.0), 0.0, 20e6)  # low over [0.2, 1.0): overlap [0.2, 0.3)
    assert _both_low(a, b, fs) == pytest.approx(0.10, abs=0.006)     # ± the smoothing's edges
    assert _both_low(a, 20e6 - a, fs) == pytest.approx(0.0, abs=0.006)
    assert np.isnan(_both_low(np.full(n, 1e6), b, fs))
