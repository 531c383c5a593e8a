"""analyse(): summary, cycles table, uncertainty, history and the written directory."""

import dataclasses
import json
import math
import warnings

import numpy as np
import pandas as pd
import pytest

import pipeline
from pipeline._output import SYNTHETIC_CSV_LINE
from pipeline._resources import validate
from pipeline.analysis import SENSITIVITY, analyse
from pipeline.analysis.metrics import TopRail, segment_extrema
from pipeline.stats import describe
from pipeline.analysis.synthetic import constructed_recording
from pipeline.analysis.velocity import PistonModel
from pipeline.errors import DrillprocWarning, OutputExistsError
from pipeline.recording import Recording, file_sha256


@pytest.fixture(scope="module")
def analysed(tmp_path_factory):
    model = PistonModel.from_params(pipeline.load_params())
    cr = constructed_recording(model, n_cycles=10, variation=0.05, seed=21, start_fraction=0.3,
                               end_fraction=0.4, noise_pa=2e5, hum_pa=1e5)
    path = tmp_path_factory.mktemp("rec") / "constructed.h5"
    cr.recording.write(path)
    rec = pipeline.read(path)
    res = analyse(rec, options={"test": True})
    rec.close()
    return cr, path, res


def test_summary_contents(analysed):
    cr, path, res = analysed
    s = res.summary
    validate(s, "summary", what="test")
    assert s["kind"] == "analysis" and s["synthetic"] is True
    assert s["source"]["file"] == str(path.resolve())
    assert s["source"]["sha256"] == file_sha256(path)
    assert s["source"]["original_source"]["seed"] == 21
    assert s["n_strikes"] == len(cr.strikes) and s["n_cycles"] == len(cr.strikes) - 1
    v = s["impact_velocity_m_s"]
    assert v["n"] == s["n_cycles"] and v["ci95"][0] < v["mean"] < v["ci95"][1]
    assert v["mean"] == pytest.approx(np.mean(cr.impact_velocity), rel=2e-3)
    assert s["impact_energy_j"]["mean"] == pytest.approx(np.mean(0.5 * 7.93 * res.cycles.impact_velocity_m_s ** 2))
    span = (cr.strikes[-1] - cr.strikes[0]) / cr.recording.fs
    assert s["impact_frequency_hz"] == pytest.approx((len(cr.strikes) - 1) / span)
    assert s["impact_power_w"] == pytest.approx(s["impact_energy_j"]["mean"] * s["impact_frequency_hz"])
    assert s["cavitation"]["threshold_pa"] == -9.0e4
    assert set(k for k in s["cavitation"] if k.endswith("_ms_per_cycle")) == {
        "front_ms_per_cycle", "rear_ms_per_cycle", "valve_left_ms_per_cycle", "valve_right_ms_per_cycle"}
    assert s["parameters"]["m_p"] == 7.93 and s["parameter_sources"]
    assert s["history"][-1]["function"] == "pipeline.analysis.analyse"
    assert s["history"][-1]["input_sha256"] == file_sha256(path)
    assert s["history"][-1]["options"] == {"test": True}


def test_uncertainty(analysed):
    _, _, res = analysed
    u = res.summary["uncertainty"]
    names = [it["parameter"] for it in u["impact_velocity_sensitivity"]]
    assert names == [p[0] for p in SENSITIVITY]
    d = {it["parameter"]: it["delta_impact_velocity_pct"] for it in u["impact_velocity_sensitivity"]}
    # physics signs: a heavier piston is slower; a larger rear area drives it harder; friction slows it
    assert d["m_p"] < 0 and d["A2"] > 0 and d["K_p"] < 0 and d["seal_friction"] < 0
    assert abs(d["strike_timing"]) < 0.5
    assert u["combined_std_m_s"] >= u["standard_error_m_s"]
    total = np.sqrt(u["standard_error_m_s"] ** 2 + sum(it["delta_impact_velocity_m_s"] ** 2
                                                      for it in u["impact_velocity_sensitivity"]))
    assert u["combined_std_m_s"] == pytest.approx(total)


def test_cycles_table(analysed):
    cr, _, res = analysed
    c = res.cycles
    for col in ("start_time_s", "end_time_s", "period_s", "rebound_velocity_m_s", "impact_velocity_m_s",
                "impact_energy_j", "impact_power_w", "p1_min_pa", "p2_max_pa", "stroke_m"):
        assert col in c
    assert np.all(c.impact_velocity_m_s > 0)
    np.testing.assert_allclose(c.period_s, c.end_time_s - c.start_time_s)
    np.testing.assert_allclose(c.impact_power_w, c.impact_energy_j / c.period_s)
    assert np.all(c.p2_max_pa > 15e6) and np.all(c.p1_min_pa < 2e6)
    assert np.all((c.stroke_m > 0.03) & (c.stroke_m < 0.1))


def test_write_directory(analysed, tmp_path):
    _, path, res = analysed
    out = tmp_path / "out"
    res.write(out)
    names = sorted(p.name for p in out.iterdir())
    assert names == ["analysis.h5", "cycles.csv", "distributions.png", "summary.json", "velocity.png"]
    s = json.loads((out / "summary.json").read_text())
    validate(s, "summary", what="written")
    # the recording is synthetic, so the table says so on its first line
    assert (out / "cycles.csv").read_text().splitlines()[0] == SYNTHETIC_CSV_LINE
    table = pd.read_csv(out / "cycles.csv", comment="#")
    assert len(table) == s["n_cycles"]
    # a measured recording's table starts with its column names
    dataclasses.replace(res, synthetic=False).write(tmp_path / "measured", figures=False)
    assert (tmp_path / "measured" / "cycles.csv").read_text().startswith("cycle,")
    with pipeline.read(out / "analysis.h5") as rec:
        assert rec.synthetic and rec.fs == res.fs
        assert rec.info["v_p"].unit == "m/s" and rec.info["x_p"].unit == "m"
        np.testing.assert_array_equal(rec.events["strikes"], res.strikes)
        v = rec["v_p"]
        assert rec.n_samples == len(res.velocity) and np.isnan(v[0])
        s0 = res.strikes[0]
        assert v[s0] == pytest.approx(table.rebound_velocity_m_s[0])
        assert v[res.strikes[1] - 1] == pytest.approx(-table.impact_velocity_m_s[0], rel=1e-3)
        assert rec.history[-1]["function"] == "pipeline.analysis.analyse"
    with pytest.raises(OutputExistsError):
        res.write(out)
    res.write(out, force=True, figures=False)
    assert not (out / "velocity.png").exists()


def test_stats_and_metrics():
    d = describe([1.0, 2.0, 3.0, 4.0])
    assert d["mean"] == 2.5 and d["n"] == 4
    assert d["ci95"][1] - 2.5 == pytest.approx(3.182446305 * d["std"] / 2)      # t(0.975, 3)
    assert describe([5.0])["ci95"] is None          # one value: no spread, no interval (not [5, 5])
    lo, hi = segment_extrema(np.arange(10.0), np.array([0, 4]), np.array([4, 10]))
    np.testing.assert_array_equal(lo, [0, 4])
    np.testing.assert_array_equal(hi, [3, 9])


def test_t_quantile_matches_scipy():
    import math

    from scipy.special import stdtrit

    from pipeline.stats import t_quantile_975

    # closed forms (nu = 1: tan(pi (p - 1/2)); nu = 2: (2p - 1) / sqrt(2 p (1 - p)))
    assert t_quantile_975(1) == pytest.approx(math.tan(0.475 * math.pi), rel=1e-14)
    assert t_quantile_975(2) == pytest.approx(0.95 / math.sqrt(2 * 0.975 * 0.025), rel=1e-14)
    # scipy's stdtrit: 1e-12 with scipy 1.17, ~2e-11 at nu = 1 with scipy 1.15 (the last for Python 3.10)
    for nu in (1, 2, 3, 4, 7, 30, 49, 50, 333, 2548):
        assert t_quantile_975(nu) == pytest.approx(stdtrit(nu, 0.975), rel=1e-10)


def test_one_statistic_for_analysis_and_simulation_and_empty_is_json_safe():
    import json
    import math

    from pipeline.sim import cycles
    from pipeline.stats import stat_mean

    assert cycles.stat is describe                     # the simulator's summary uses the same one
    empty = describe([np.nan])
    assert empty["n"] == 0
    json.dumps(empty, allow_nan=False)                 # summary.json is written with allow_nan=False
    assert math.isnan(stat_mean(empty)) and math.isnan(stat_mean(None))
    assert stat_mean(describe([1.0, 3.0])) == 2.0


# --- clipped sensors ----------------------------------------------------------------------------------------

def test_top_rail_finds_held_runs_and_times_them_per_cycle():
    rng = np.random.default_rng(3)
    fs = 1000.0
    x = rng.normal(0.0, 1e5, 3000)
    x[100:130] = x[2000:2010] = 2e6                   # 30 and 10 samples at the rail
    x[2500:2505] = 2e6                                # 5 samples: too short to count
    starts, stops = np.array([0, 1000, 2000]), np.array([1000, 2000, 3000])
    rail = TopRail()
    rail.add(0, x)
    held, per_cycle, total = rail.result(starts, stops, fs)
    assert held == 2e6
    np.testing.assert_allclose(per_cycle, [0.030, 0.0, 0.010])
    assert total == pytest.approx(0.040)
    # fed block by block (blocks split a run, later blocks raise the maximum) the answer is the same
    chunked = TopRail()
    for a in range(0, 3000, 7):
        chunked.add(a, x[a:a + 7])
    assert chunked.result(starts, stops, fs)[0] == 2e6
    np.testing.assert_allclose(chunked.result(starts, stops, fs)[1], per_cycle)


def test_top_rail_leaves_true_peaks_alone():
    fs = 204800.0
    t = np.arange(int(0.05 * fs)) / fs
    ring = 20e6 + 5e6 * np.sin(2 * np.pi * 1000.0 * t)
    rail = TopRail()
    rail.add(0, np.round(ring / 1e4) * 1e4)         # noise-free, quantised to 0.1 bar
    assert rail.result([0], [t.size], fs)[0] is None
    noisy = TopRail()
    noisy.add(0, ring + np.random.default_rng(1).normal(0, 2e5, t.size))
    assert noisy.result([0], [t.size], fs)[0] is None
    nan = TopRail()
    nan.add(0, np.full(10, np.nan))
    assert nan.result([0], [10], fs)[0] is None


def test_top_rail_does_not_judge_noise_free_plateaus():
    """A noise-free signal that holds values elsewhere too (a model's flat supply level) may have a
    real flat top: it is not judged, not flagged."""
    fs = 1000.0
    x = np.concatenate([np.full(300, 2e7), np.linspace(2e7, 1e6, 200), np.full(400, 1e6), np.full(100, 5e6)])
    rail = TopRail()
    rail.add(0, x)
    assert rail.result([0], [x.size], fs)[0] is None and rail.judged is False
    noisy = TopRail()
    noisy.add(0, np.minimum(x + np.random.default_rng(0).normal(0, 1e5, x.size), 1.9e7))
    assert noisy.result([0], [x.size], fs)[0] == 1.9e7 and noisy.judged


def test_clipped_p2_is_reported_in_summary_cycles_and_a_warning():
    model = PistonModel.from_params(pipeline.load_params())
    cr = constructed_recording(model, n_cycles=8, variation=0.05, seed=5, noise_pa=2e5)
    rec = cr.recording
    s = cr.strikes
    peaks = np.array([rec["P2"][a:b].max() for a, b in zip(s[:-1], s[1:])])
    rail = 0.9 * float(np.median(peaks))
    clipped = {n: (np.minimum(rec[n], rail) if n == "P2" else rec[n]) for n in rec.channel_names}
    rec2 = Recording(clipped, rec.fs, list(rec.info.values()), header=rec.header, synthetic=True)
    clean = analyse(rec, sensitivity=False)
    assert clean.summary["clipping"]["channels"] == {} and clean.summary["clipping"]["not_judged"] == []
    assert (clean.cycles["clipped_rear_ms"] == 0).all()
    with pytest.warns(DrillprocWarning, match=rf"P2 is held at {rail / 1e6:.3f} MPa, its maximum.*sensor") as rec_w:
        res = analyse(rec2, sensitivity=False)
    info = res.summary["clipping"]["channels"]
    assert set(info) == {"P2"} and info["P2"]["rail_pa"] == pytest.approx(rail)
    expected = int(np.count_nonzero(peaks[res.cycles["cycle"]] > rail + 3e5))   # well above the rail
    assert info["P2"]["cycles_affected"] >= expected > 0
    assert (res.cycles["clipped_rear_ms"] > 0).sum() == info["P2"]["cycles_affected"]
    assert (res.cycles["clipped_front_ms"] == 0).all()
    validate(res.summary, "summary", what="clipped")
    assert len([w for w in rec_w if issubclass(w.category, DrillprocWarning)]) == 1


@pytest.mark.parametrize("noise_pa, offset_pa", [(0.0, 0.0), (0.1e6, 0.03e6), (0.05e6, -0.03e6)])
def test_cavitation_time_counts_a_noisy_floor(noise_pa, offset_pa):
    """The rear chamber sits at the floor for a known 1.3 ms per cycle; noise and a sensor zero
    offset must not halve that (a plain "at or below −0.09 MPa" count gives ~0.65 ms here). This
    constructed P2 vents to only ~0.1-0.4 MPa, so the noise is kept at 0.1 MPa or less: a band of
    0.05 MPa + 3 σ of the smoothed noise would reach that level at 0.2 MPa (README, Cavitation time)."""
    model = PistonModel.from_params(pipeline.load_params())
    cr = constructed_recording(model, n_cycles=6, seed=4, noise_pa=noise_pa, rear_cavitation=(0.8e-3, 0.5e-3),
                               start_fraction=0.5, end_fraction=0.5)
    rec = cr.recording
    p2 = rec["P2"] + offset_pa
    clean = constructed_recording(model, n_cycles=6, seed=4, rear_cavitation=(0.8e-3, 0.5e-3),
                                  start_fraction=0.5, end_fraction=0.5).recording["P2"]
    # (the construction moves P2's force onto P1, which then dips to -9.7 MPa gauge: warned of)
    with pytest.warns(DrillprocWarning, match="far below absolute vacuum"):
        res = analyse(Recording({"P1": rec["P1"], "P2": p2}, rec.fs, synthetic=True), sensitivity=False)
    c = res.cycles
    floor = clean <= -9.0e4                  # the clean P2 sits exactly at the floor
    truth = np.array([np.count_nonzero(floor[a:b]) for a, b in zip(c.start_sample, c.end_sample)]) / rec.fs * 1e3
    assert truth.mean() == pytest.approx(1.3, abs=0.05)
    np.testing.assert_allclose(c.cavitation_rear_ms, truth, atol=0.05)
    band = res.summary["cavitation"]["band_pa"]["P2"]
    assert band == pytest.approx(0.05e6 + 3 * noise_pa / 3, rel=0.25 if noise_pa else 1.0)


def test_one_cycle_has_no_interval_anywhere(tmp_path):
    model = PistonModel.from_params(pipeline.load_params())
    cr = constructed_recording(model, n_cycles=3, seed=1, noise_pa=2e5, variation=0.05,
                               start_fraction=0.5, end_fraction=0.5)
    with pytest.warns(DrillprocWarning, match="one cycle"):
        one = analyse(cr.recording, sensitivity=False)
    s = one.summary
    assert s["n_cycles"] == 1
    assert s["impact_velocity_m_s"]["ci95"] is None and s["impact_energy_j"]["ci95"] is None
    assert "impact_frequency_ci95_hz" not in s and s["impact_power_ci95_w"] is None
    validate(s, "summary", what="summary.json")
    out = one.write(tmp_path / "one", figures=False)
    from pipeline.campaign import collect

    row = collect([out]).iloc[0]
    assert math.isnan(row.impact_velocity_ci95_low_m_s) and row.n_cycles == 1


def test_offset_sensitivity_matches_an_offset_recording(analysed):
    """The P1/P2 zero-offset terms predict what a real +0.05 MPa offset on the data does."""
    cr, _, res = analysed
    d = {it["parameter"]: it["delta_impact_velocity_m_s"] for it in res.summary["uncertainty"]["impact_velocity_sensitivity"]}
    base = res.summary["impact_velocity_m_s"]["mean"]
    assert d["P2_offset"] > 0 > d["P1_offset"]        # rear pressure drives the stroke, front opposes it
    for ch in ("P1", "P2"):
        chans = {k: cr.recording[k] + (5e4 if k == ch else 0.0) for k in ("P1", "P2")}
        shifted = analyse(Recording(chans, cr.recording.fs, synthetic=True), sensitivity=False)
        change = shifted.summary["impact_velocity_m_s"]["mean"] - base
        assert change == pytest.approx(d[f"{ch}_offset"], rel=0.1)


def _p2_shifted(rec, samples):
    """P1..P4 of ``rec`` with P2 delayed by a whole number of samples (ends held): no interpolation."""
    chans = {k: np.asarray(rec[k], dtype=np.float64) for k in ("P1", "P2", "P3", "P4")}
    x, y = chans["P2"], np.empty_like(chans["P2"])
    if samples > 0:
        y[samples:], y[:samples] = x[:-samples], x[0]
    else:
        y[:samples], y[samples:] = x[-samples:], x[-1]
    chans["P2"] = y
    return Recording(chans, rec.fs, synthetic=True)


@pytest.mark.parametrize("cavitated", [False, True])
def test_skew_sensitivity_matches_a_skewed_recording(analysed, params, cavitated):
    """The P2-skew term predicts what delaying P2 against P1 in the data does, both where the strikes
    are timed from the P2 onset (they move with P2, which partly cancels the force's shift) and where
    the rear chamber has cavitated and P1's kink times them (they stay)."""
    if cavitated:
        cr = constructed_recording(PistonModel.from_params(params), n_cycles=8, variation=0.05, seed=3,
                                   start_fraction=0.3, end_fraction=0.4, noise_pa=1e5,
                                   rear_cavitation=(0.8e-3, 0.5e-3))
        with pytest.warns(DrillprocWarning, match="far below absolute vacuum"):                       # the construction's P1 dips below vacuum
            res = analyse(cr.recording)
    else:
        cr, _, res = analysed
    criteria = res.summary["detector"]["strike_criteria"]
    assert criteria["p1_expansion_kink" if cavitated else "p2_onset"] == res.summary["n_strikes"]
    skew = SENSITIVITY[[p[0] for p in SENSITIVITY].index("P2_skew")][2]
    d = {it["parameter"]: it["delta_impact_velocity_m_s"] for it in res.summary["uncertainty"]["impact_velocity_sensitivity"]}
    assert (d["P2_skew"] > 0) == cavitated        # measured: +0.076 % and -0.046 % per 10 µs
    base = res.summary["impact_velocity_m_s"]["mean"]
    for samples in (2, -2):
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*far below absolute vacuum", category=DrillprocWarning)
            shifted = analyse(_p2_shifted(cr.recording, samples), sensitivity=False)
        change = shifted.summary["impact_velocity_m_s"]["mean"] - base
        assert change == pytest.approx(d["P2_skew"] * samples / (skew * cr.recording.fs), rel=0.05)


def test_delayed_interpolates_between_samples():
    from pipeline.analysis import _delayed

    x = np.arange(10.0) ** 2
    np.testing.assert_allclose(_delayed(x, 2.0)[2:], x[:-2])
    y = _delayed(x, 1.25)
    np.testing.assert_allclose(y[3:], 0.75 * x[2:-1] + 0.25 * x[1:-2])
    assert y[0] == x[0]                               # the start is held
    np.testing.assert_allclose(_delayed(x, -1.5)[:7], 0.5 * (x[1:8] + x[2:9]))


@pytest.mark.parametrize("block", [5, 9, 1000, 1 << 16])
def test_floor_time_matches_a_plain_moving_average_at_any_block_size(block):
    from pipeline.analysis.metrics import CAVITATION_PA, FloorTime

    rng = np.random.default_rng(block)
    fs = 204800.0
    t = np.arange(200_000) / fs
    x = 1.2e6 + 8e6 * np.sin(2 * np.pi * 42 * t) + rng.normal(0, 2e5, t.size)
    x = np.maximum(x, CAVITATION_PA + rng.normal(0, 2e5, t.size))       # a noisy floor each cycle
    f = FloorTime(fs)
    for a in range(0, x.size, block):
        f.add(a, x[a:a + block])
    n = f.n
    c = np.concatenate([[0.0], np.cumsum(x)])
    sums = c[n:] - c[:-n]
    expected = np.flatnonzero(sums <= (CAVITATION_PA + f.wide_band_pa) * n) + n // 2    # the floor readings
    got = np.concatenate(f._idx)
    np.testing.assert_array_equal(got, expected)
    # the time: within the band (0.2 MPa, the cap, where 0.05 MPa + 3 σ/3 is more), over its coverage
    # of the floor's noise
    counted = np.count_nonzero(sums <= (CAVITATION_PA + f.band_pa) * n)
    assert f.per_cycle([0], [x.size])[0] == pytest.approx(counted / fs / f.coverage())
    if f.capped:                               # (the noise of the first block decides)
        assert f.band_pa == 2.0e5 < f.wide_band_pa
        # the floor's noise, 0.2 MPa, averaged over 9 samples: 0.067 MPa; the band takes in 99.9 %
        assert f.coverage() == pytest.approx(0.99865, abs=1e-3)
    else:
        assert f.coverage() == 1.0
    assert block < 1000 or f.capped


def test_distribution_histograms_count_in_whole_cycles(analysed, tmp_path, monkeypatch):
    """The histogram axes showed fractional cycle counts (0.5, 1.5, ...) for a few cycles."""
    from pipeline.analysis import plots

    made = []

    def keep(**kw):
        fig = figure(**kw)
        made.append(fig)
        return fig

    from pipeline import _analysis_figures        # where the drawing is (plots.py calls it)

    figure = _analysis_figures._figure
    monkeypatch.setattr(_analysis_figures, "_figure", keep)
    res = analysed[2]
    plots.distributions_figure(res, tmp_path / "d.png")
    ticks = np.concatenate([ax.get_yticks() for ax in made[0].axes])
    assert ticks.size and np.all(ticks == np.round(ticks))


def test_summary_names_the_unit_of_each_parameter(analysed):
    # parameters held 87 names without a unit (m_p, P_in, delta): the units lived only in the parameter file's
    # comments (session 25's output audit)
    from pipeline.params import parameter_units

    s = analysed[2].summary
    units = s["parameter_units"]
    assert units["m_p"] == "kg" and units["P_in"] == "Pa" and units["delta"] == "m"
    assert set(units) <= set(s["parameters"]) and len(units) >= 0.8 * len(s["parameters"])
    assert all(units[k] == parameter_units()[k] for k in units)


def test_energy_and_power_uncertainty_propagate_the_velocity_terms(analysed):
    # only the impact velocity had a combined uncertainty; the energy (½·m_p·v²) and power (E·f) had their
    # cycles' interval alone (session 25). To first order each term moves the energy by 2·Δv/v (and the mass
    # term by its own 1 % more), the power by the energy's change times the frequency
    from pipeline.stats import standard_error

    cr, path, res = analysed
    s, cycles = res.summary, res.cycles
    u = s["uncertainty"]
    v, e, f = s["impact_velocity_m_s"]["mean"], s["impact_energy_j"]["mean"], s["impact_frequency_hz"]
    for item in u["impact_velocity_sensitivity"]:
        first_order = e * (2 * item["delta_impact_velocity_m_s"] / v + (0.01 if item["parameter"] == "m_p" else 0))
        assert item["delta_impact_energy_j"] == pytest.approx(first_order, rel=0.02, abs=1e-3)
        assert item["delta_impact_power_w"] == pytest.approx(item["delta_impact_energy_j"] * f, rel=1e-3)
    mass = next(i for i in u["impact_velocity_sensitivity"] if i["parameter"] == "m_p")
    assert abs(mass["delta_impact_energy_pct"]) < abs(100 * 2 * mass["delta_impact_velocity_m_s"] / v)  # opposite signs
    sem_e = standard_error(cycles["impact_energy_j"])
    terms = [i["delta_impact_energy_j"] for i in u["impact_velocity_sensitivity"]]
    assert u["combined_std_energy_j"] == pytest.approx(np.sqrt(sem_e ** 2 + np.sum(np.square(terms))), rel=1e-9)
    # in relative terms about twice the velocity's, as E ∝ v²
    assert 1.5 < (u["combined_std_energy_j"] / e) / (u["combined_std_m_s"] / v) < 2.5
    sem_p = standard_error(cycles["impact_energy_j"] / cycles["period_s"])
    assert u["combined_std_power_w"] == pytest.approx(
        np.sqrt(sem_p ** 2 + np.sum(np.square([t * f for t in terms]))), rel=1e-3)
    assert u["combined_std_frequency_hz"] == pytest.approx(f ** 2 * standard_error(cycles["period_s"]), rel=1e-3)
