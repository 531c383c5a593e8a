"""Plausibility of the pressure levels: a sign-inverted chamber channel, and data holding less than a
whole cycle (told from a unit mix-up)."""

import warnings
from pathlib import Path

import numpy as np
import pytest

import pipeline
from pipeline import load_params
from pipeline.analysis import _check_cycle, analyse
from pipeline.analysis.synthetic import constructed_recording
from pipeline.analysis.velocity import PistonModel
from pipeline.errors import AnalysisError, DrillprocWarning
from pipeline.recording import ChannelInfo, Recording

SAMPLE = Path(__file__).resolve().parents[1] / "sample_data" / "field_test_synthetic.h5"
SAMPLE_TEXT = SAMPLE.with_name("field_test_synthetic.txt.gz")


@pytest.fixture(scope="module")
def constructed():
    params = load_params()
    cr = constructed_recording(PistonModel.from_params(params), n_cycles=10, variation=0.03, seed=5,
                               noise_pa=2e5)
    return cr.recording, params


def _with(rec, scale: dict):
    """``rec``'s P1..P4 with the channels in ``scale`` multiplied by their factors."""
    chans = {c: rec[c] * scale.get(c, 1.0) for c in ("P1", "P2", "P3", "P4")}
    return Recording(chans, rec.fs, [ChannelInfo(c, "Pa") for c in chans], synthetic=True)


def test_the_constructed_recording_is_analysed(constructed):
    rec, params = constructed
    res = analyse(_with(rec, {}), params, sensitivity=False)
    assert res.summary["n_cycles"] >= 8


@pytest.mark.parametrize("negated", [("P2",), ("P1",), ("P1", "P2"), ("P1", "P2", "P3", "P4")])
def test_a_sign_inverted_piston_chamber_is_named(constructed, negated):
    rec, params = constructed
    with pytest.raises(AnalysisError) as e:
        analyse(_with(rec, {c: -1.0 for c in negated}), params, sensitivity=False)
    msg = str(e.value)
    assert "sign is probably inverted" in msg and "swapped" not in msg and "wrong unit" not in msg
    named = [c for c in ("P1", "P2") if f"{c} reads down to -" in msg]
    assert named == [c for c in ("P1", "P2") if c in negated]
    # the reading quoted is the channel's: about minus the supply pressure
    lo = float(msg.split(f"{named[0]} reads down to ")[1].split(" MPa")[0])
    assert -30 < lo < -15
    assert "correct the sign of " + " and ".join(named) in msg and "\n" not in msg


def test_a_sign_inverted_valve_chamber_is_named(constructed):
    rec, params = constructed
    with pytest.raises(AnalysisError, match=r"P4 reads down to -\d.*sign is probably inverted.*correct the sign of P4"):
        analyse(_with(rec, {"P4": -1.0}), params, sensitivity=False)


def test_a_negative_zero_offset_is_not_an_inverted_sign(constructed):
    """A chamber offset by −1.5 MPa reads far below vacuum too, but still rises to the supply."""
    rec, params = constructed
    chans = {c: rec[c] - (1.5e6 if c == "P2" else 0.0) for c in ("P1", "P2", "P3", "P4")}
    shifted = Recording(chans, rec.fs, [ChannelInfo(c, "Pa") for c in chans], synthetic=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DrillprocWarning)          # the offset is warned of (floor checks)
        res = analyse(shifted, params, sensitivity=False)
    assert res.summary["n_cycles"] >= 8


def test_less_than_a_cycle_is_too_short_not_a_unit_mix_up():
    rec = pipeline.read(SAMPLE)
    with pytest.raises(AnalysisError) as e:
        analyse(rec, window=(0.2, 0.21), sensitivity=False)        # inside P2's high phase: 3 spurious strikes
    msg = str(e.value)
    assert "too short to show a period twice" in msg and "less than a whole cycle" in msg
    assert "wrong unit" not in msg and "over the 0.01 s analysed" in msg


# windows of the bundled sample (period 23.6 ms) of 0.5-1.5 cycles where the detector, with no period to
# find, timed a strike's rebound spike and the bumps 2-4 ms after it: what each said before
@pytest.mark.parametrize("start_s, cycles, before", [
    (0.2126, 1.0, "eq. 27 failed: P1 and P2 probably swapped or the parameter file wrong"),
    (0.8630, 1.5, "eq. 27 failed: P1 and P2 probably swapped or the parameter file wrong"),
    (0.1975, 0.5, "P1 probably in the wrong unit"),
    (0.4389, 0.5, "one spurious 1.8 ms cycle analysed, 1 warning"),
])
def test_a_window_too_short_for_the_period_says_so(start_s, cycles, before):
    rec = pipeline.read(SAMPLE)
    with pytest.raises(AnalysisError) as e:
        analyse(rec, window=(start_s, start_s + cycles * 0.0236), sensitivity=False)
    msg = str(e.value)
    assert "the strikes are not one per cycle" in msg and "too short for the detector" in msg
    assert "analyse at least three cycles" in msg and "lack" in msg
    assert "swapped" not in msg and "wrong unit" not in msg and "eq. 27" not in msg


@pytest.mark.parametrize("start_s, cycles", [(0.1691, 2.0), (0.1549, 2.5), (0.6945, 3.0)])
def test_a_few_cycles_floor_readings_are_not_called_an_offset(start_s, cycles):
    """On 2-3 cycles the median of P1's ~15-30 floor readings fell to -0.17 MPa (the sample's P1
    offset is -0.006 MPa), which was warned of as a zero offset below vacuum; its standard error is
    now part of the test."""
    rec = pipeline.read(SAMPLE)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = analyse(rec, window=(start_s, start_s + cycles * 0.0236), sensitivity=False)
    assert res.summary["cavitation"]["floor_level_pa"]["P1"] < -0.151e6          # the reading itself
    assert not [w for w in caught if "below absolute vacuum" in str(w.message)]


def test_half_a_simulated_cycle_without_a_strike_is_too_short():
    """Half a cycle of the simulator (12 ms, P2 2.4-31 MPa) in which the detector found a period but no
    strike said "check that P2 is the rear-chamber pressure and that the drill was striking"."""
    from pipeline.sim import simulate

    rec = simulate(duration=0.6).recording
    strikes = rec.events["strikes"] / rec.fs
    start = float(strikes[strikes > 0.1][0]) + 0.002           # 2 ms after a strike: half a cycle, no strike
    assert not np.any((strikes >= start) & (strikes <= start + 0.01175))
    with pytest.raises(AnalysisError) as e:
        analyse(rec, window=(start, start + 0.01175), sensitivity=False)
    msg = str(e.value)
    assert "0 strikes found in channel P2: the window analysed (" in msg and ") lasts 0.0117" in msg and "too short" in msg
    assert "check that P2" not in msg


def test_the_swing_check_passes_whole_cycles(constructed):
    from pipeline.analysis import _check_cycle_swings

    rec, params = constructed
    whole = analyse(_with(rec, {}), params, sensitivity=False)
    _check_cycle_swings(rec["P1"], rec["P2"], whole.strikes, rec.fs, params.P_out, params.P_in, "x")
    # a doubled strike in one cycle of ten is left to the period limits
    s = np.sort(np.append(whole.strikes, whole.strikes[3] + 400))
    _check_cycle_swings(rec["P1"], rec["P2"], s, rec.fs, params.P_out, params.P_in, "x")
    # strikes 2 ms apart throughout are refused
    fake = np.arange(whole.strikes[0], whole.strikes[-1], int(0.002 * rec.fs))
    with pytest.raises(AnalysisError, match=r"'x': \d+ of the \d+ cycles between .* not one per cycle"):
        _check_cycle_swings(rec["P1"], rec["P2"], fake, rec.fs, params.P_out, params.P_in, "x")


def test_the_cycle_check_keeps_whole_cycles_in_any_unit(constructed):
    rec, params = constructed
    p1, p2 = rec["P1"], rec["P2"]
    for f1, f2 in ((1.0, 1.0), (0.1, 1.0), (1.0, 1e-3)):            # ratios of one channel's own levels
        _check_cycle(p1 * f1, p2 * f2, 11, 0.2, params.P_out, params.P_in, "x")
    # one stroke of it: P2 high throughout (its forward stroke), P1 low
    hi = p2 > 0.5 * np.percentile(p2, 99)
    runs = np.flatnonzero(np.diff(hi.astype(int)) != 0)
    a, b = runs[0] + 1, runs[1]
    assert hi[a:b].all() and b - a > 100
    a, b = a + (b - a) // 10, b - (b - a) // 10
    with pytest.raises(AnalysisError, match=r"'x': over the .* s analysed .*P2 stays between .* less than a whole cycle"):
        _check_cycle(p1[a:b], p2[a:b], 3, (b - a) / rec.fs, params.P_out, params.P_in, "x")


def test_a_unit_mix_up_is_still_called_one(constructed):
    rec, params = constructed
    with pytest.raises(AnalysisError, match=r"P1 is probably in the wrong unit \(values in bar labelled MPa"):
        analyse(_with(rec, {"P1": 10.0}), params, sensitivity=False)


# every chamber in one wrong unit: the high levels agree, so only the supply level can tell. Before,
# bar labelled MPa (x10) gave 104.7 m/s and MPa labelled bar (x0.1) 0.98 m/s, each with a warning only.
@pytest.mark.parametrize("factor, hint", [(10.0, "values in bar labelled MPa"),
                                          (0.1, "values in MPa labelled bar"),
                                          (1e-3, "values in MPa labelled kPa"),
                                          (145.038, "values in psi labelled MPa")])
def test_every_chamber_in_one_wrong_unit_is_refused(constructed, factor, hint):
    rec, params = constructed
    scale = {c: factor for c in ("P1", "P2", "P3", "P4")}
    with pytest.raises(AnalysisError) as e:
        analyse(_with(rec, scale), params, sensitivity=False)
    msg = str(e.value)
    assert "in their high state" in msg and "probably in the wrong unit" in msg and "No results were written" in msg
    assert "params=pipeline.load_params(overrides={'P_in': <Pa>})" in msg and "\n" not in msg
    assert "--set P_in=<Pa>" in e.value.cli_message
    assert hint in msg


@pytest.mark.parametrize("factor", [0.3, 2.6])
def test_a_supply_off_the_parameter_file_but_plausible_is_a_warning(constructed, factor):
    """About 6 and 52 MPa against the file's 20 MPa: a drill may run there, so it is analysed and warned of."""
    rec, params = constructed
    scale = {c: factor for c in ("P1", "P2", "P3", "P4")}
    with pytest.warns(DrillprocWarning, match=r"the supply pressure P_in = 20 MPa of the parameter file"):
        res = analyse(_with(rec, scale), params, sensitivity=False)
    assert res.summary["n_cycles"] >= 8


def test_a_rig_that_really_runs_off_the_bounds_passes_once_p_in_says_so(constructed):
    rec, params = constructed
    scale = {c: 0.1 for c in ("P1", "P2", "P3", "P4")}
    res = analyse(_with(rec, scale), load_params(overrides={"P_in": 2e6, "P_h0": 0.8e6}), sensitivity=False)
    assert res.summary["n_cycles"] >= 8


def test_a_long_recording_at_the_wrong_rate_is_not_called_too_short():
    """The bundled sample ingested with --fs 100000 (it is 204.8 kHz) was refused as "the 2.458 s
    analysed are too short for the detector … analyse at least three cycles (0.1 s at 40 Hz)"
    (session 18's user review): the message now names the sample rate."""
    with pytest.warns(DrillprocWarning, match=r"fs=100000 Hz overrides (the time column|header)"):
        rec = pipeline.read(SAMPLE_TEXT, fs=100000.0)
    with pytest.raises(AnalysisError) as e:
        analyse(rec, sensitivity=False)
    msg = str(e.value)
    assert "the strikes are not one per cycle" in msg and "too short" not in msg
    assert "the sample rate (100000 Hz) is not the recording's" in msg and "fs=" in msg
    assert "--fs" in e.value.cli_message


def test_one_strike_in_a_long_recording_names_the_sample_rate():
    """The bundled sample ingested with --fs 50000 (4.9 s at the wrong rate) was refused as "Only one
    strike found … analyse a longer recording" (session 18's verification review): a recording that
    long holds two cycles of any drill, so the message names the rate and the channel instead."""
    with pytest.warns(DrillprocWarning, match=r"fs=50000 Hz overrides"):
        rec = pipeline.read(SAMPLE_TEXT, fs=50000.0)
    with pytest.raises(AnalysisError) as e:
        analyse(rec, sensitivity=False)
    msg = str(e.value)
    assert msg.startswith("Only one strike found in channel P2") and "longer recording" not in msg
    assert "the sample rate (50000 Hz) is not the recording's" in msg and "fs=" in msg
    assert "--fs" in e.value.cli_message


def test_no_strike_at_a_sub_khz_rate_names_the_rate():
    """The bundled sample read at 204.8 Hz (a header's kHz figure labelled Hz): "No strike found ... check
    that P2 is the rear-chamber pressure", the rate not named (session 19's ingest review)."""
    rec = pipeline.read(SAMPLE)
    wrong = Recording({c: rec[c] for c in ("P1", "P2")}, 204.8, synthetic=True)
    with pytest.raises(AnalysisError, match=r"No strike found in channel P2.*the sample rate, 204\.8 Hz, is far "
                                            r"below the tens of kHz a strike needs"):
        analyse(wrong, sensitivity=False)


@pytest.mark.parametrize("fs", [500.0, 1000.0, 2000.0])
def test_the_sample_at_a_rate_of_a_few_khz_is_refused_not_a_crash(fs):
    """The bundled sample read at 1 kHz crashed the rebound-knee fit, "internal error: ValueError: attempt to
    get argmax of an empty sequence" (session 19's verification review); it is refused naming the rate."""
    rec = pipeline.read(SAMPLE)
    wrong = Recording({c: rec[c] for c in ("P1", "P2")}, fs, synthetic=True)
    with pytest.raises(AnalysisError, match=rf"the sample rate, {fs:g} Hz, is far below the tens of kHz"):
        analyse(wrong, sensitivity=False)
