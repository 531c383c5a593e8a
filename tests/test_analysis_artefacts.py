"""Field artefacts on the bundled sample (a simulator run with 0.2 MPa noise): each must give the
clean answer with an honest warning, or a rejection with a reason, never a silently wrong number.
The corrupted copies are built in memory (the sample is never modified)."""
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

import pipeline
from pipeline.analysis import analyse
from pipeline.errors import DrillprocWarning
from pipeline.recording import Recording

SAMPLE = Path(__file__).resolve().parents[1] / "sample_data" / "field_test_synthetic.h5"


@pytest.fixture(scope="module")
def sample():
    rec = pipeline.read(SAMPLE).to_memory()
    return {n: np.array(rec[n], dtype=np.float64) for n in rec.channel_names}, rec.fs


def _run(channels, fs):
    """(result, warnings as text) of analyse on an in-memory copy."""
    rec = Recording(channels, fs, synthetic=True)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = analyse(rec, sensitivity=False)
    return res, [str(w.message) for w in caught if issubclass(w.category, DrillprocWarning)]


def _v(res):
    return res.summary["impact_velocity_m_s"]["mean"]


@pytest.mark.parametrize("part", ["first", "second"])
def test_p2_missing_over_half_the_recording_leaves_the_other_half_exact(sample, part):
    """P2 NaN over one half: the other half's cycles are analysed as if the recording were cut there.
    Before, the gap's median fill narrowed the noise estimate (0.07 instead of 0.2 MPa), the floor
    test failed and every strike fell to the late P2 onset: impact velocity -5.9 % / -6.2 %, silent."""
    ch, fs = sample
    half = int(0.6 * fs)
    gap = {n: x.copy() for n, x in ch.items()}
    if part == "first":
        gap["P2"][:half] = np.nan
        cut = {n: x[half:] for n, x in ch.items()}
    else:
        gap["P2"][half:] = np.nan
        cut = {n: x[:half] for n, x in ch.items()}
    res, texts = _run(gap, fs)
    ref, _ = _run(cut, fs)
    assert any("P2 has 122880 missing samples" in t and "50.00 %" in t for t in texts)
    assert res.summary["n_cycles"] == ref.summary["n_cycles"]
    assert _v(res) == pytest.approx(_v(ref), rel=2e-4)


def _halves(ch, fs):
    half = int(0.6 * fs)
    return half, {n: x[:half] for n, x in ch.items()}


@pytest.mark.parametrize("channel, fill", [("P2", "held"), ("P1", "zero")])
def test_a_channel_dead_from_mid_recording_is_left_out_and_named(sample, channel, fill):
    """A channel that holds its last reading (or reads 0) from 0.6 s on: before, P2 held gave -5.9 %
    with no warning and P1 at zero +7.4 % (its 25 dead cycles were integrated)."""
    ch, fs = sample
    half, cut = _halves(ch, fs)
    dead = {n: x.copy() for n, x in ch.items()}
    dead[channel][half:] = dead[channel][half - 1] if fill == "held" else 0.0
    res, texts = _run(dead, fs)
    ref, _ = _run(cut, fs)
    assert _v(res) == pytest.approx(_v(ref), rel=2e-4)
    assert res.summary["n_cycles"] == ref.summary["n_cycles"]
    said = [t for t in texts if f"{channel} holds one reading for 600.00 ms" in t]
    assert len(said) == 1 and "dropout" in said[0] and "50.00 % of the samples" in said[0]
    assert res.summary["dropouts"][channel]["held_runs"] == 1
    assert not any("does not swing" in t for t in texts)        # one fault, one warning
    # the strikes over P1's missing half have no kink to find: not "record with less P1 noise"
    assert not any("expansion kink barely stands out" in t for t in texts)


def test_a_short_dropout_rejects_its_cycle_with_the_channel_named(sample):
    """P1 holding one reading for 10 ms (a loose connector) was accepted silently (-0.17 %)."""
    ch, fs = sample
    a = int(0.5 * fs)
    drop = {n: x.copy() for n, x in ch.items()}
    drop["P1"][a:a + int(0.01 * fs)] = drop["P1"][a - 1]
    res, texts = _run(drop, fs)
    reasons = [r["reason"] for r in res.summary["rejected"] if "cycle" in r]
    assert len(reasons) == 1 and reasons[0].startswith("P1 holds one reading") and "dropout" in reasons[0]
    assert res.summary["n_cycles"] == 49
    assert any("P1 holds one reading" in t for t in texts)


def test_a_sensor_that_goes_dead_to_noise_is_named_and_its_cycles_rejected(sample):
    """P1 replaced by its noise alone from 0.6 s (a dead sensor, amplifier still on): before, the 25
    cycles there were analysed, impact velocity +7.4 %, with a warning only about P1's kink."""
    ch, fs = sample
    half, cut = _halves(ch, fs)
    dead = {n: x.copy() for n, x in ch.items()}
    dead["P1"][half:] = np.random.default_rng(1).normal(0.0, 2e5, dead["P1"].size - half)
    res, texts = _run(dead, fs)
    ref, _ = _run(cut, fs)
    assert _v(res) == pytest.approx(_v(ref), rel=2e-4)
    said = [t for t in texts if t.startswith("<in-memory recording>: P1 does not swing")]
    assert len(said) == 1 and "P2 keeps swinging" in said[0]
    assert not any("expansion kink barely stands out" in t for t in texts)


def test_percussion_stopping_mid_recording_is_said_and_the_running_part_kept(sample):
    """The pressures settle to 0 from 0.6 s (pump off): the numbers were right but nothing said that
    half the recording held no strike."""
    ch, fs = sample
    half, cut = _halves(ch, fs)
    rng = np.random.default_rng(3)
    t = np.arange(ch["P1"].size - half) / fs
    stop = {n: np.concatenate([x[:half], x[half - 1] * np.exp(-t / 0.01) + rng.normal(0, 2e5, t.size)])
            for n, x in ch.items()}
    res, texts = _run(stop, fs)
    ref, _ = _run(cut, fs)
    assert abs(res.summary["n_cycles"] - ref.summary["n_cycles"]) <= 1
    assert _v(res) == pytest.approx(_v(ref), rel=1e-3)
    assert any("does not swing" in t and "the drill stopped striking" in t for t in texts)


def test_a_sensor_clipped_at_both_ends_is_reported_at_both(sample):
    """P2 from a 0-25 MPa sensor: cut at 25 MPa and at 0 (it cannot read the floor, −0.09 MPa).
    Before, the bottom's repeated zeros (15 % of the samples equal to the one before) made the
    channel 'not judged', so the top clip went unreported, and the floor reading 0 was called a
    zero offset of +0.09 MPa. Both rails are named with the fraction of samples held."""
    ch, fs = sample
    cut = {n: (np.clip(x, 0.0, 25e6) if n == "P2" else x) for n, x in ch.items()}
    res, texts = _run(cut, fs)
    top = [t for t in texts if "P2 is held at 25.000 MPa, its maximum" in t]
    bottom = [t for t in texts if "P2 is held at 0.000 MPa, its minimum" in t]
    assert len(top) == 1 and len(bottom) == 1, texts
    held_top = int(np.count_nonzero(cut["P2"] == 25e6))
    clip = res.summary["clipping"]
    # runs of 8 or more samples at the rail: most of the samples that read 25 MPa
    assert 0.7 * held_top / ch["P2"].size < clip["channels"]["P2"]["fraction_of_samples"] <= held_top / ch["P2"].size
    assert f"{100 * clip['channels']['P2']['fraction_of_samples']:.2f} % of the samples" in top[0]
    assert clip["bottom"]["P2"]["fraction_of_samples"] > 0.01 and "−0.1 MPa" in bottom[0]
    assert not any("zero is probably offset" in t for t in texts)
    assert "P2" not in clip["not_judged"]
    assert (res.cycles["clipped_low_rear_ms"] > 0).sum() == clip["bottom"]["P2"]["cycles_affected"]
    from pipeline.campaign import summary_row

    assert summary_row(res.summary, "run")["clipped_channels"] == "P2 P2(bottom)"


NEW_LEVEL_WARNINGS = ("lowest flat level", "two parts of different level", "drift, not scatter")


def test_the_clean_sample_draws_none_of_the_level_warnings(sample):
    ch, fs = sample
    res, texts = _run(ch, fs)
    assert not [t for t in texts if any(k in t for k in NEW_LEVEL_WARNINGS)]
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(10.4714, abs=1e-4)


def test_a_step_in_the_period_between_two_halves_is_warned_of_as_not_ar1(params):
    """Two parts at 20 and 18 MPa supply (a rock or feed change: the period +9.9 %). Before, no
    warning: the step drove n_eff down and the mean mixed the parts as if one AR(1) level."""
    from pipeline.analysis.synthetic import constructed_recording
    from pipeline.analysis.velocity import PistonModel

    model = PistonModel.from_params(params)
    a = constructed_recording(model, n_cycles=20, supply_pa=20e6, noise_pa=2e5, variation=0.03, seed=1).recording
    b = constructed_recording(model, n_cycles=20, supply_pa=18e6, noise_pa=2e5, variation=0.03, seed=2).recording
    ch = {c: np.concatenate([np.asarray(a[c]), np.asarray(b[c])]) for c in ("P1", "P2", "P3", "P4")}
    res, texts = _run(ch, a.fs)
    said = [t for t in texts if "two parts of different level" in t]
    assert len(said) == 1 and "the period changes by +9" in said[0] and "AR(1)" in said[0]
    t_change = a.n_samples / a.fs
    start = re.search(r"/ window=\((\d+\.\d+), None\)", said[0])       # (the CLI's --start)
    assert float(start.group(1)) == pytest.approx(t_change, abs=0.03)


@pytest.mark.parametrize("channel, kind, size, expect", [
    ("P2", "step", 1.0e6, "steps by +1.00 MPa"),      # beyond the floor test: was silent, +0.46 %
    ("P2", "drift", 0.3e6, "drifts by +0.2"),         # was a constant offset of +0.20 MPa
    ("P1", "step", 0.3e6, "steps by +0.29 MPa"),      # was silent, -0.64 %
])
def test_a_sensor_zero_that_steps_or_drifts_is_warned_of(sample, channel, kind, size, expect):
    ch, fs = sample
    n = ch[channel].size
    bad = {c: x.copy() for c, x in ch.items()}
    bad[channel] += (np.where(np.arange(n) >= n // 2, size, 0.0) if kind == "step" else size * np.arange(n) / (n - 1))
    _, texts = _run(bad, fs)
    said = [t for t in texts if f"{channel}'s lowest flat level" in t]
    assert len(said) == 1 and expect in said[0], texts


@pytest.mark.parametrize("f0", [50.0, 60.0])
def test_mains_hum_is_named_so_the_offset_warnings_are_not_taken_for_a_zero(sample, f0):
    """0.4 MPa of hum on every channel leaves the impact velocity (within 0.01 %) but made the floor
    read below vacuum, warned of as a sensor zero offset of about -0.2 MPa, with no word of hum."""
    ch, fs = sample
    t = np.arange(ch["P1"].size) / fs
    hum = 0.4e6 * np.sin(2 * np.pi * f0 * t + 0.3)
    res, texts = _run({n: x + hum for n, x in ch.items()}, fs)
    clean, _ = _run(ch, fs)
    assert _v(res) == pytest.approx(_v(clean), rel=1e-4)
    said = [t_ for t_ in texts if "mains-frequency line" in t_]
    assert len(said) == 1 and f"at {f0:.0f} Hz" in said[0]
    assert ("P2 0.3" in said[0] or "P2 0.4" in said[0]) and ("P1 0.3" in said[0] or "P1 0.4" in said[0])


def test_a_window_names_a_dropout_in_the_recording_s_time_base(sample):
    """--start/--stop: a dropout at 0.5 s of the recording is named at 0.5 s, not at 0.2 s of the window."""
    ch, fs = sample
    a = int(0.5 * fs)
    drop = {n: x.copy() for n, x in ch.items()}
    drop["P1"][a:a + int(0.01 * fs)] = drop["P1"][a - 1]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = analyse(Recording(drop, fs, synthetic=True), sensitivity=False, window=(0.3, 1.1))
    texts = [str(w.message) for w in caught if issubclass(w.category, DrillprocWarning)]
    reasons = [r["reason"] for r in res.summary["rejected"] if "cycle" in r]
    assert len(reasons) == 1 and "from 0.5000 s" in reasons[0]
    assert any("(0.5000-0.5100 s;" in t for t in texts)
    assert res.summary["dropouts"]["P1"]["held_intervals_s"][0][0] == pytest.approx(0.5, abs=1e-5)


def test_a_valve_chamber_dropout_is_named(sample):
    """P3 reading 0 from 0.6 s: it only feeds the cavitation summary, which counted the dead half as
    a chamber never at the floor, silently."""
    ch, fs = sample
    dead = {n: x.copy() for n, x in ch.items()}
    dead["P3"][int(0.6 * fs):] = 0.0
    res, texts = _run(dead, fs)
    said = [t for t in texts if "P3 holds one reading for 600.00 ms" in t]
    assert len(said) == 1 and "cavitation summary" in said[0]
    assert res.summary["dropouts"]["P3"]["held_fraction"] == pytest.approx(0.5, abs=1e-3)
    assert _v(res) == pytest.approx(10.4714, abs=1e-4)


@pytest.mark.parametrize("offset", [720, -50])
def test_a_short_p2_gap_next_to_a_strike_gives_no_false_strike(offset):
    """100 missing P2 samples 3.5 ms after a strike (its low state): filled with P2's median, the gap
    was a plateau more prominent than the rebound spike: a false strike at its start, the true one
    lost and the cycle between them accepted at 6.9 m/s (mean -6.9 %). A gap from 50 samples before a
    strike: the strike was found at the gap's edge and the cycle ending there accepted, +0.6 %."""
    from pipeline.analysis import PistonModel
    from pipeline.analysis.synthetic import constructed_recording

    cr = constructed_recording(PistonModel.from_params(pipeline.load_params()), n_cycles=8, noise_pa=5e4)
    ch = {n: np.array(cr.recording[n], dtype=np.float64) for n in ("P1", "P2")}
    true = int(cr.strikes[4])
    start = true + offset if offset > 0 else true - 50
    ch["P2"][start:start + 100] = np.nan
    res, texts = _run(ch, cr.recording.fs)
    assert any("P2 has 100 missing samples" in t for t in texts)
    assert _v(res) == pytest.approx(10.5, rel=5e-4)
    assert res.summary["impact_frequency_hz"] == pytest.approx(cr.recording.fs / np.diff(cr.strikes).mean(), rel=5e-4)
    found = set(int(s) for s in res.strikes)
    if offset > 0:                                   # the true strike, none at the gap's start
        assert any(abs(s - true) <= 1 for s in found) and all(abs(s - start) > 5 for s in found)
    else:                                            # a strike at the gap's edge: its two cycles rejected
        edge = [r for r in res.rejected if "cannot be timed" in r["reason"]]
        assert len(edge) == 2 and "within 1 ms of missing P1 or P2 samples" in edge[0]["reason"]
        # the warning counts both (it said "1 of the 6 cycles", the one holding the gap: session 19)
        said = next(t for t in texts if "P2 has 100 missing samples" in t)
        assert "2 of the 6 cycles between the strikes found contain missing samples or end at a strike next " \
               "to them, and are rejected" in said, said
        bounds = set(res.cycles["start_sample"]) | set(res.cycles["end_sample"])
        assert not any(abs(s - start) <= 5 for s in bounds)


def test_a_chamber_far_below_vacuum_is_warned_of():
    """A P1 dipping to -34 MPa gauge in every cycle (the constructed rear cavitation moves P2's force
    onto P1) was analysed without a word; the check before looked only for a flat offset floor."""
    from pipeline.analysis import PistonModel
    from pipeline.analysis.synthetic import constructed_recording

    model = PistonModel.from_params(pipeline.load_params())
    cr = constructed_recording(model, n_cycles=6, noise_pa=5e4, rear_cavitation=(1.0e-3, 0.3e-3))
    ch = {n: np.array(cr.recording[n], dtype=np.float64) for n in ("P1", "P2")}
    res, texts = _run(ch, cr.recording.fs)
    hits = [t for t in texts if "far below absolute vacuum" in t]
    assert len(hits) == 1 and hits[0].startswith("<in-memory recording>: P1 reads down to -34.")
    assert f"in {res.summary['n_cycles']} of {res.summary['n_cycles']} cycles" in hits[0]
    clean = constructed_recording(model, n_cycles=6, noise_pa=5e4)
    _, texts = _run({n: np.array(clean.recording[n], dtype=np.float64) for n in ("P1", "P2")}, clean.recording.fs)
    assert not any("far below absolute vacuum" in t for t in texts)


@pytest.mark.parametrize("channel, level_pa", [("P3", 0.0), ("P4", 1.2e6)])
def test_a_dead_valve_chamber_sensor_is_named_and_its_cavitation_not_reported(sample, channel, level_pa):
    """P3 reading 0 with 0.2 MPa of noise lies inside the floor's band: its chamber was reported at the
    cavitation floor for 22.4 of the 23.6 ms of every cycle, silently. (Only the cavitation summary
    uses P3 and P4; a valve chamber follows the spool between return and supply, 0.90-1.97 x P_in.)"""
    ch, fs = sample
    dead = {n: x.copy() for n, x in ch.items()}
    dead[channel] = level_pa + np.random.default_rng(4).normal(0.0, 2e5, dead[channel].size)
    res, texts = _run(dead, fs)
    named = [t for t in texts if f"{channel} (" in t and "does not follow the valve's cycle" in t]
    assert len(named) == 1 and "not reported" in named[0]
    key = "valve_left" if channel == "P3" else "valve_right"
    other = "valve_right" if channel == "P3" else "valve_left"
    assert f"{key}_ms_per_cycle" not in res.summary["cavitation"]
    assert f"{other}_ms_per_cycle" in res.summary["cavitation"]
    assert res.cycles[f"cavitation_{key}_ms"].isna().all()
    assert _v(res) == pytest.approx(10.4714, abs=1e-4)          # the velocity does not use P3/P4


def test_a_dead_valve_sensor_is_judged_against_the_measured_supply_not_the_parameter_file(sample):
    """With P_in set to 100 MPa (5 x the test's 20), the working P3 (19 MPa at 1-99 %) would fall below
    0.2 x 100 MPa if judged against the parameter file; it is judged against P1 and P2's high level."""
    from pipeline import load_params

    ch, fs = sample
    rec = Recording({n: x.copy() for n, x in ch.items()}, fs, synthetic=True)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = analyse(rec, load_params(overrides={"P_in": 1e8}), sensitivity=False)
    texts = [str(w.message) for w in caught]
    # the level check says so, and that P_in is where no drill runs (session 25)
    assert any("supply pressure P_in = 1e+08 Pa (100 MPa) lies outside the 4-60 MPa" in t for t in texts)
    assert not any("does not follow the valve's cycle" in t for t in texts)
    assert "valve_left_ms_per_cycle" in res.summary["cavitation"]
