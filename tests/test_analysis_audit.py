"""Inputs a test engineer feeds ``analyse`` by mistake or by necessity: wrong units, swapped channels,
other sample rates. Each case has a known answer (constructed cycles or the simulator's truth)."""

import re
import warnings

import numpy as np
import pytest

from pipeline.analysis import analyse
from pipeline.analysis.synthetic import constructed_recording
from pipeline.analysis.velocity import PistonModel
from pipeline.errors import AnalysisError, DrillprocWarning
from pipeline.recording import Recording

PRESSURES = ("P1", "P2", "P3", "P4")


def _with(rec, **channels):
    chans = {k: rec[k] for k in PRESSURES}
    chans.update(channels)
    return Recording(chans, rec.fs, synthetic=True)


@pytest.mark.parametrize("channel, factor", [("P2", 10.0), ("P1", 0.1), ("P1", 10.0), ("P2", 1 / 14.5038)])
def test_one_chamber_in_the_wrong_unit_is_refused_naming_it(constructed, params, channel, factor):
    """P2 in bar labelled MPa gave 123.9 m/s against 10.6 (no warning); P1 in MPa labelled bar +15 %."""
    rec = constructed.recording
    bad = _with(rec, **{channel: rec[channel] * factor})
    with pytest.raises(AnalysisError, match=rf"{channel}.*supply pressure.*unit.*units=") as err:
        analyse(bad, params, sensitivity=False)
    assert "\n" not in str(err.value)


def test_all_chambers_in_the_wrong_unit_are_refused_against_the_supply_pressure(constructed, params):
    """All pressures 10x (bar labelled MPa) gave 106 m/s without a word, then with a warning: the high
    level, 9.5x the parameter file's P_in and above any drill's supply, is now refused."""
    rec = constructed.recording
    bad = _with(rec, **{k: rec[k] * 10.0 for k in PRESSURES})
    with pytest.raises(AnalysisError, match=r"P1 and P2.*P_in.*wrong unit \(values in bar labelled MPa"):
        analyse(bad, params, sensitivity=False)


@pytest.mark.parametrize("supply", [12e6, 25e6])
def test_other_supply_pressures_pass_the_level_check(params, supply):
    """A test at 12 or 25 MPa analysed with the default parameter file (P_in = 20 MPa) is plausible."""
    c = constructed_recording(PistonModel.from_params(params), n_cycles=4, supply_pa=supply)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DrillprocWarning)
        res = analyse(c.recording, params, sensitivity=False)
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(np.mean(c.impact_velocity), rel=0.01)


@pytest.fixture(scope="module")
def simulated():
    from pipeline.sim.simulate import simulate

    res = simulate(duration=0.5)
    assert res.success, res.message
    return res


def test_swapped_p1_p2_is_one_short_line_suggesting_the_mapping(simulated):
    """P1 and P2 swapped: every cycle fails eq. 27. The message listed the reason of each of 15
    cycles (1,700 characters, each with its own millimetres) and did not mention the mapping."""
    rec = simulated.recording
    swapped = _with(rec, P1=rec["P2"], P2=rec["P1"])
    with pytest.raises(AnalysisError, match=r"no cycle could be analysed.*\(first of \d+ cycles\).*swapped.*"
                                            r"channel_map=") as err:
        analyse(swapped, simulated.params, sensitivity=False)
    msg = str(err.value)
    assert len(msg) < 700 and "\n" not in msg
    assert msg.count("closed-period condition") == 1


@pytest.mark.parametrize("fs", [51200.0, 25600.0])
def test_p1_kink_timing_at_lower_scadas_rates(fs):
    """The simulator output at a lower rate (its rear chamber cavitates, so P1's kink times the strikes).
    At 51.2 kHz the strikes are within a sample and the velocity within 0.2 %. At 25.6 kHz the 3-sample
    slope windows (117 µs) cannot tell the kink from the front chamber's ringing: every strike was
    9 samples (0.35 ms) late and the impact velocity 4.4 % low against a stated 2.0 %, silently."""
    from pipeline.sim.simulate import simulate

    if fs >= 51200.0:
        sim = simulate(duration=0.5, fs=fs)
    else:                                   # the simulator says its grid-counted figures are coarse
        with pytest.warns(DrillprocWarning, match=r"fs_out 25600 Hz: the cavitation times"):
            sim = simulate(duration=0.5, fs=fs)
    rec, truth = sim.recording, sim.recording.events["strikes"]
    if fs >= 5e4:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            res = analyse(rec, sim.params, sensitivity=False)
        # below the audited 102.4 kHz the rate itself is warned of, and nothing else here
        texts = [str(w.message) for w in caught if issubclass(w.category, DrillprocWarning)]
        assert len(texts) == 1 and "51.2 kHz, below the 102.4 kHz" in texts[0], texts
        assert res.summary["warnings"] == texts
        assert np.array_equal(res.strikes.size, truth.size)
        assert np.max(np.abs(res.strikes - truth)) <= 1
        assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(
            sim.summary["impact_velocity_m_s"]["mean"], rel=0.002)
    else:
        with pytest.warns(DrillprocWarning) as caught:
            res = analyse(rec, sim.params, sensitivity=False)
        texts = [str(w.message) for w in caught]
        assert any(re.search(r"(\d+) of \1 strikes.*P1's expansion kink.*25\.6 kHz.*off either way", t) for t in texts)
        assert sum("25.6 kHz, below the 102.4 kHz" in t for t in texts) == 1
        assert res.summary["detector"]["p1_kink_min_fs_hz"] > fs
        assert res.summary["detector"]["audited_min_fs_hz"] == 102400.0


@pytest.mark.parametrize("overrides, noise_pa", [({"P_out": 6e6}, 0.0), ({"P_out": 5e6}, 0.0), ({"P_out": 6e6}, 2e5)])
def test_rear_cavity_collapsing_before_the_strike(overrides, noise_pa):
    """A high return pressure refills the rear chamber's cavity ~0.2 ms *before* the strike, so P2 leaves
    the floor before the strike and its onset precedes it. The P1 kink was searched only before that
    onset and found the floor's entry ~1.1 ms early: every strike 232 samples early, impact velocity
    +17.7 % (P_out = 6 MPa; 2 of 24 strikes at 5 MPa) against a stated 2.1 %, without a warning. It is
    now searched up to 0.3 ms past the onset too."""
    from pipeline.sim.simulate import simulate

    sim = simulate(duration=0.5, overrides=overrides)
    assert sim.success, sim.message
    rec, truth = sim.recording, sim.recording.events["strikes"]
    v = rec["v_p"]
    if noise_pa:
        rng = np.random.default_rng(3)
        rec = _with(rec, **{k: rec[k] + rng.normal(0.0, noise_pa, rec.n_samples) for k in PRESSURES})
    res = analyse(rec, sim.params, sensitivity=False)
    assert np.array_equal(res.strikes.size, truth.size)
    assert np.max(np.abs(res.strikes - truth)) <= (2 if not noise_pa else 5)
    true_impact = -v[truth[res.cycles.cycle + 1] - 1]
    np.testing.assert_allclose(res.cycles.impact_velocity_m_s, true_impact, rtol=0.005 if not noise_pa else 0.01)


def _analyse_with_p2_offset(sim, offset_pa, noise_pa=2e5, seed=5):
    """The simulator's pressures with white noise, P2 shifted by ``offset_pa``: (result, warnings caught)."""
    rec = sim.recording
    rng = np.random.default_rng(seed)
    noisy = {k: rec[k] + rng.normal(0.0, noise_pa, rec.n_samples) for k in PRESSURES}
    bad = _with(rec, **{**noisy, "P2": noisy["P2"] + offset_pa})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = analyse(bad, sim.params, sensitivity=False)
    return res, caught


@pytest.mark.parametrize("offset_pa, warned", [(0.0, False), (-5e4, False), (-1e5, True), (-3e5, True)])
def test_a_chamber_reading_below_vacuum_is_reported_as_a_zero_offset(simulated, offset_pa, warned):
    """A P2 zero offset of -0.3 MPa moved the impact velocity by -2.1 % (stated uncertainty 1.9 %)
    without a word; a chamber cannot hold less than vacuum, so its floor reading tells the offset."""
    res, caught = _analyse_with_p2_offset(simulated, offset_pa)
    below = [str(w.message) for w in caught if "below absolute vacuum" in str(w.message)]
    level = res.summary["cavitation"]["floor_level_pa"]["P2"]
    # the floor plus the offset; with 0.2 MPa of noise the reading scatters by ~7 kPa between noise
    # draws (seeds 0-5, no offset: -82 to -103 kPa; noise-free -90.000 kPa)
    assert level == pytest.approx(-9.0e4 + offset_pa, abs=2e4)
    assert bool(below) == warned
    if warned:
        assert len(below) == 1 and below[0].startswith("<in-memory recording>: P2 reads")
        shown = float(below[0].split("offset, by about ")[1].split(" MPa")[0])
        assert shown == pytest.approx(offset_pa / 1e6, abs=0.02)


@pytest.mark.parametrize("offset_pa, warned", [(0.0, False), (3e4, False), (2e5, True), (5e5, True)])
def test_a_rear_floor_read_above_the_floor_is_reported_as_a_zero_offset(simulated, offset_pa, warned):
    """+0.5 MPa on P2 still passes the detector's floor test, the kink still times the strikes, and the
    impact velocity came out +3.4 % without a word; the floor's reading tells the offset."""
    res, caught = _analyse_with_p2_offset(simulated, offset_pa)
    found = [str(w.message) for w in caught if "where the rear chamber sits at the cavitation floor" in str(w.message)]
    assert bool(found) == warned
    level = res.summary["detector"]["thresholds"]["p2_floor_level_pa"]
    assert level == pytest.approx(-9.0e4 + offset_pa, abs=3e4)
    if warned:
        shown = float(found[0].split("offset by about ")[1].split(" MPa")[0])
        assert shown == pytest.approx(offset_pa / 1e6, abs=0.03)
        assert found[0] in res.summary["warnings"]
