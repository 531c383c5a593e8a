"""Checks of the analysis against silent errors: mistimed strikes in mid-recording, P2-onset strikes
at a low sample rate, a positive zero offset on P1, a recording too short for the period estimate."""

import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.signal import resample_poly

import pipeline
from pipeline import load_params
from pipeline.analysis import analyse
from pipeline.analysis.synthetic import constructed_recording
from pipeline.analysis.velocity import PistonModel
from pipeline.errors import AnalysisError, DrillprocWarning
from pipeline.recording import ChannelInfo, Recording
from pipeline.sim import simulate

CHANNELS = ("P1", "P2", "P3", "P4")


def _rec(chans, fs):
    return Recording(dict(chans), fs, [ChannelInfo(k, "Pa") for k in chans], synthetic=True)


def _quiet(chans, fs, params, **kw):
    """analyse() with every warning caught: (result, the DrillprocWarning texts)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = analyse(_rec(chans, fs), params, sensitivity=False, **kw)
    return res, [str(w.message) for w in caught if issubclass(w.category, DrillprocWarning)]


@pytest.fixture(scope="module")
def run():
    r = simulate(duration=0.5)
    assert r.success, r.message
    return r


@pytest.fixture(scope="module")
def model():
    return PistonModel.from_params(load_params())


# --- A: interior cycles off the level -------------------------------------------------------------------

def test_interior_outliers_flag_an_interior_cycle_not_the_scatter_or_the_start_up():
    from pipeline.analysis.metrics import interior_outliers

    rng = np.random.default_rng(5)
    v = 10.0 * (1.0 + 5e-4 * rng.standard_normal(30))           # simulator-like 0.05 % scatter
    period = 0.0235 * (1.0 + 5e-4 * rng.standard_normal(30))
    idx, _ = interior_outliers([v, period])
    assert idx.size == 0                                         # 5 robust SD of 0.05 % is no outlier
    v[:2] *= 0.95                                                # a start-up: warned of on its own
    v[14] *= 0.84                                                # a mistimed strike: -16 %, +9 %
    period[14] *= 1.09
    period[15] *= 0.91
    idx, dev = interior_outliers([v, period])
    assert idx.tolist() == [14, 15]
    assert dev[0, 14] == pytest.approx(-0.16, abs=0.01) and dev[1, 15] == pytest.approx(-0.09, abs=0.01)
    # beyond 5 robust SD but within the 1 % floor: not called out
    period[20] *= 1.005
    assert interior_outliers([v, period])[0].tolist() == [14, 15]


def test_a_mistimed_strike_in_mid_recording_is_warned_of(run):
    """Simulator output with one strike's P1 and P2 signature moved 2.2 ms later: the strike is found
    there, its two cycles read -17 % and -6 % (before: accepted without a word). (With the spike only
    suppressed, a bump 2.2 ms later was taken for it until the after-spike level was judged against
    P2's two-state split; the strike is now missed and its double cycle rejected.)"""
    rec = run.recording
    st = rec.events["strikes"]
    ch = {c: rec[c].copy() for c in CHANNELS}
    s = st[5]
    p = ch["P2"]
    p[s - 200:s + 400] = np.linspace(p[s - 200], p[s + 400], 600)
    for c in ("P1", "P2"):
        ch[c][s + 250:s + 850] = rec[c][s - 200:s + 400]
    res, texts = _quiet(ch, rec.fs, run.params)
    late = res.strikes[np.argmin(np.abs(res.strikes - s))]
    assert 300 < late - s < 600                                  # the defect itself is still there
    found = [t for t in texts if "in the middle of the recording" in t]
    assert len(found) == 1, texts
    k = int(np.flatnonzero(res.strikes == late)[0])              # the cycles it closes and opens
    assert re.search(rf"cycles {k - 1} \([\d.]+-[\d.]+ s: impact velocity -1[5-7]\.\d %, period \+9\.\d %\), "
                     rf"{k} \([\d.]+-[\d.]+ s: impact velocity -[5-7]\.\d %", found[0]), found[0]
    assert f"at the strike at {late / rec.fs:.4f} s" in found[0]
    assert "window=(start_s, stop_s)" in found[0]
    # (summary.warnings in the CLI's words, as summary.json keeps them)
    assert res.summary["warnings"] == [t.replace("window=(start_s, stop_s)", "--stop / --start") for t in texts]


def test_a_doubled_spike_is_timed_on_its_first_rise(model):
    """A second spike 0.47 ms after a constructed strike: its dip below 40 % of the doubled height put the
    edge's 40 % mark on the second rise, and the onset fit came out 56 samples early (σ 30 samples, warned
    of). The 40 % mark is now taken on the rise out of the floor: timed to the sample, no warning."""
    cr = constructed_recording(model, n_cycles=12, variation=0.05, seed=2)
    ch = {c: cr.recording[c].copy() for c in CHANNELS}
    s, T = cr.strikes[5], cr.strikes[6] - cr.strikes[5]
    k = s + int(0.02 * T)
    p = ch["P2"]
    p[k:k + 600] += p[s:s + 600] - p[s]
    res, texts = _quiet(ch, cr.recording.fs, load_params())
    assert not [t for t in texts if "reports a timing σ" in t], texts
    assert np.min(np.abs(res.strikes - s)) <= 1


def test_an_onset_fit_that_is_off_is_warned_of(model):
    """P2 creeping up by 30 % of the spike's height over the 0.6 ms before one constructed strike: the
    onset fit is 107 samples early and says so (σ 0.156 ms against the strikes' median)."""
    cr = constructed_recording(model, n_cycles=12, variation=0.05, seed=2)
    ch = {c: cr.recording[c].copy() for c in CHANNELS}
    s = cr.strikes[5]
    p = ch["P2"]
    n = int(0.6e-3 * cr.recording.fs)
    h = p[s + 60] - p[s]
    p[s - n:s] += np.linspace(0.0, 0.3 * h, n)
    p[s:s + 60] += 0.3 * h * (1.0 - np.arange(60) / 60)
    res, texts = _quiet(ch, cr.recording.fs, load_params())
    found = [t for t in texts if "reports a timing σ" in t]
    assert len(found) == 1, texts
    bad = res.strikes[np.argmin(np.abs(res.strikes - s))]
    assert abs(bad - s) > 50
    assert f"strike at {bad / cr.recording.fs:.4f} s" in found[0]


@pytest.mark.parametrize("seed", [0, 3, 5])
def test_variable_simulator_runs_do_not_warn(seed):
    """rock_variation 0.08: cycles scatter by up to 2.5 % in impact velocity; no warning (seed 3 has one
    cycle +2.5 % off that is logged only: it moves the mean by 0.13 %, within the interval)."""
    r = simulate(duration=0.5, overrides={"rock_variation": 0.08, "seed": seed})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = analyse(r.recording, r.params, sensitivity=False)
    assert res.summary["warnings"] == []


def test_the_bundled_sample_does_not_warn():
    rec = pipeline.read(Path(__file__).resolve().parents[1] / "sample_data" / "field_test_synthetic.h5")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = analyse(rec, sensitivity=False)
    assert res.summary["warnings"] == [] and res.cycles.shape[0] == 50


# --- B: P2-onset strikes at a low sample rate -----------------------------------------------------------

def test_p2_onset_strikes_below_32_khz_are_warned_of(model):
    cr = constructed_recording(model, n_cycles=16, variation=0.05, seed=4, start_fraction=0.3, end_fraction=0.3)
    rec = cr.recording
    for q, warns in ((8, True), (4, False)):                      # 51.2 kHz: +0.06 %; 25.6 kHz: +0.86 %
        ch = {c: resample_poly(rec[c], 1, q) for c in CHANNELS}
        res, texts = _quiet(ch, rec.fs / q, load_params())
        assert res.summary["detector"]["strike_criteria"]["p1_expansion_kink"] == 0
        found = [t for t in texts if "timed from the onset of P2's rebound spike" in t]
        assert len(found) == int(warns), (q, texts)
        if warns:
            assert "at 25.6 kHz" in found[0] and "Record at 102.4 kHz or more" in found[0]
        assert res.summary["detector"].get("p2_onset_min_fs_hz") == 32000.0


# --- C: a positive zero offset on P1 --------------------------------------------------------------------

@pytest.mark.parametrize("offset, warns", [(0.0, False), (0.5e6, True)])
def test_a_positive_p1_offset_is_warned_of(run, offset, warns):
    """The front chamber sits at the floor ~0.67 ms per cycle; +0.5 MPa moved the velocity by -2.1 %."""
    rec = run.recording
    ch = {c: rec[c] + (offset if c == "P1" else 0.0) for c in CHANNELS}
    _, texts = _quiet(ch, rec.fs, run.params)
    found = [t for t in texts if t.startswith("<in-memory recording>: P1 reads")]
    assert len(found) == int(warns), texts
    if warns:
        assert "offset by about +0.50 MPa" in found[0] and "A1·ΔP" in found[0]


def test_a_p1_offset_is_found_in_noise_and_a_vented_plateau_is_not_one(run, model):
    rng = np.random.default_rng(1)
    rec = run.recording
    ch = {c: rec[c] + rng.normal(0.0, 2e5, rec.n_samples) + (0.5e6 if c == "P1" else 0.0) for c in CHANNELS}
    _, texts = _quiet(ch, rec.fs, run.params)
    found = [t for t in texts if "P1 reads" in t]
    assert len(found) == 1
    offset = float(re.search(r"offset by about \+([\d.]+) MPa", found[0]).group(1))
    assert 0.40 <= offset <= 0.55
    # the constructed recordings hold P1 flat at 1 MPa through the forward stroke: a vented level (its
    # 10th percentile is that level), also in 0.2 MPa noise and 0.1 MPa hum
    cr = constructed_recording(model, n_cycles=12, variation=0.05, seed=2, noise_pa=2e5, hum_pa=1e5)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        analyse(cr.recording, sensitivity=False)


# --- D: too short for the period estimate ---------------------------------------------------------------

def test_a_recording_too_short_for_the_period_says_so(run):
    rec = run.recording
    st = rec.events["strikes"]
    a, b = st[3] - 1000, st[4] + 1000                               # two strikes, 1.4 periods
    ch = {c: rec[c][a:b].copy() for c in CHANNELS}
    with pytest.raises(AnalysisError, match=r"0 strikes found in channel P2: the recording lasts 0\.033\d* s") as e:
        analyse(_rec(ch, rec.fs), run.params, sensitivity=False)
    assert "longer than two periods" in str(e.value) and "2 strikes one cycle needs" in str(e.value)
    assert "No strike found" not in str(e.value)


def test_a_failed_analysis_raises_its_error_without_the_warnings_it_caused(run):
    # P1 and P2 swapped: the weak-kink warning (a symptom) came before the "swapped" error and, under
    # warnings-as-errors, turned the error into an internal one (demo test, session 7)
    sample = Path(pipeline.__file__).resolve().parents[1] / "sample_data" / "field_test_synthetic.h5"
    with pipeline.read(sample) as rec:
        n = int(0.35 * rec.fs)                    # the demo test's short sample
        chans = {"P1": rec.get("P2", 0, n), "P2": rec.get("P1", 0, n), "P3": rec.get("P3", 0, n),
                 "P4": rec.get("P4", 0, n)}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(AnalysisError, match="swapped"):
            analyse(_rec(chans, rec.fs), load_params(), sensitivity=False)
    assert [str(w.message) for w in caught if issubclass(w.category, DrillprocWarning)] == []
    # a successful analysis still issues its warnings, once each, and keeps them in the summary
    rec = run.recording
    noisy = {k: rec[k] + (0.5e6 if k == "P1" else 0.0) for k in CHANNELS}
    res, said = _quiet(noisy, rec.fs, load_params())
    assert said and said == res.summary["warnings"][:len(said)]


def test_the_floor_plateau_quantile_is_numpys():
    # floor_plateau's partial-sort quantile must give numpy's linear-interpolation value
    from pipeline.analysis.metrics import _quantile

    rng = np.random.default_rng(3)
    for n in (1, 2, 3, 8, 41, 4800, 4801):
        v = rng.standard_normal(n)
        for q in (0.0, 0.1, 0.5, 0.9, 1.0):
            assert _quantile(v, q) == pytest.approx(float(np.quantile(v, q)), rel=1e-15, abs=1e-15)


def test_a_chamber_channel_mapped_twice_is_refused_and_the_valve_pair_warned_of(run, tmp_path):
    # P2's column mapped to P1 too gave 4.66 m/s for 10.43 m/s strikes, exit 0, with only a weak-kink
    # warning and "P1 and P4 are probably swapped" (session 25's bad-input audit)
    from click.testing import CliRunner

    from pipeline.cli import main
    from pipeline.errors import ChannelError

    rec, params = run.recording, run.params
    chans = {ch: np.asarray(rec[ch]) for ch in CHANNELS}
    for a, b in (("P1", "P2"), ("P2", "P1"), ("P1", "P3"), ("P2", "P4")):
        copied = dict(chans, **{a: chans[b].copy()})
        with pytest.raises(ChannelError, match=rf"'<in-memory recording>': {min(a, b)} and {max(a, b)} hold the "
                                               r"same samples, bit for bit.* re-ingest with channel_map="):
            _quiet(copied, rec.fs, params)
    # a difference in one late sample is two channels (the whole channel is compared, not its start)
    almost = dict(chans, P1=chans["P2"].copy())
    almost["P1"][-1] += 1.0
    with pytest.raises(ChannelError, match=r"P1 and P2 rise and fall together \(correlation 1\.0000\)") as caught:
        _quiet(almost, rec.fs, params)
    assert "bit for bit" not in str(caught.value)
    # one sensor on two inputs: its own noise on each, and one of them in another unit's scale
    rng = np.random.default_rng(7)
    split = dict(chans, P1=0.1 * (chans["P2"] + rng.normal(0, 2e5, chans["P2"].size)),
                 P2=chans["P2"] + rng.normal(0, 2e5, chans["P2"].size))
    with pytest.raises(ChannelError, match=r"P1 and P2 rise and fall together \(correlation 0\.99"):
        _quiet(split, rec.fs, params)
    # the valve chambers alike: a warning, the figures stand
    res, said = _quiet(dict(chans, P4=chans["P3"].copy()), rec.fs, params)
    assert any("P3 and P4 hold the same samples, bit for bit" in s for s in said)
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(run.summary["impact_velocity_m_s"]["mean"],
                                                                       rel=1e-3)
    # the command line: one line, exit 2, its own option named
    path = _rec(dict(chans, P1=chans["P2"].copy()), rec.fs).write(tmp_path / "twice.h5")
    r = CliRunner().invoke(main, ["analyse", str(path), "-o", str(tmp_path / "out"), "--no-figures"])
    assert r.exit_code == 2 and len(r.output.strip().splitlines()) == 1, r.output
    assert "P1 and P2 hold the same samples, bit for bit" in r.output and "--channel P1=<source name>" in r.output
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("label, scale, said", [
    ("mbar", 1e-3, r"P1 and P2 reach .* the pressures are probably in the wrong unit \(values in bar labelled mbar"),
    ("Pa", 1e-5, r"P1 and P2 swing like chamber pressures \(\d+ strikes found in P2\) but reach only .* Pa, .* "
                 r"the pressures are probably in the wrong unit \(values in bar labelled Pa\)")])
def test_a_unit_slip_is_named_from_the_channels_own_label(run, label, scale, said):
    # bar values labelled mbar were "values in MPa labelled kPa" (the table's pair for that factor), and bar
    # values labelled Pa "P1 is flat ... check the P1 sensor" although P2 showed every strike (session 25's
    # bad-input audit): the hint reads the unit the source gave the channel
    rec, params = run.recording, run.params
    chans = {ch: np.asarray(rec[ch]) * scale for ch in CHANNELS}
    read = Recording(chans, rec.fs, [ChannelInfo(ch, "Pa", label, f"{ch} [{label}]") for ch in CHANNELS],
                     synthetic=True)
    with pytest.raises(AnalysisError, match=said):
        analyse(read, params, sensitivity=False)


def test_a_supply_pressure_in_the_wrong_unit_is_named_and_not_the_pressures(run):
    # P_in = 200 (bar typed as Pa) was said to put the pressures in the wrong unit, 9.45e4x, "impact velocity off
    # by about that factor", which it is not (session 25's bad-input audit)
    rec, params = run.recording, run.params
    wrong = load_params(overrides={**{k: v for k, v in params.as_dict().items() if k == "P_in"}, "P_in": 200.0})
    res, said = _quiet({ch: np.asarray(rec[ch]) for ch in CHANNELS}, rec.fs, wrong)
    blamed = [s for s in said if "supply pressure P_in = 200 Pa (0.0002 MPa) lies outside" in s]
    assert len(blamed) == 1 and "P_in is probably in the wrong unit (values in bar labelled Pa" in blamed[0]
    assert not any("the pressures are probably in the wrong unit" in s for s in said)
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(run.summary["impact_velocity_m_s"]["mean"],
                                                                       rel=1e-3)
