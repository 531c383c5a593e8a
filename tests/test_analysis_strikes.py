"""Strike detection on constructed rear-chamber pressures and analyse() accuracy on them."""

import warnings

import numpy as np
import pytest

import pipeline
from pipeline.analysis import analyse
from pipeline.analysis.strikes import detect_strikes, estimate_period, remove_outliers
from pipeline.analysis.synthetic import constructed_recording
from pipeline.analysis.velocity import PistonModel
from pipeline.errors import AnalysisError, ChannelError, DrillprocWarning
from pipeline.recording import ChannelInfo, Recording

FIELD = dict(noise_pa=2e5, hum_pa=1e5, n_outliers=30, outlier_channels=("P1", "P2", "P3", "P4"))


@pytest.fixture(scope="module")
def model():
    return PistonModel.from_params(pipeline.load_params())


def _match(found, true, tol):
    """Every true strike found within ``tol`` samples, none invented."""
    assert len(found) == len(true), (found, true)
    assert np.max(np.abs(np.asarray(found) - np.asarray(true))) <= tol


def _impact_errors(res, cr):
    c = res.cycles
    true_start = {int(s): i for i, s in enumerate(cr.strikes[:-1])}
    idx = [true_start[min(true_start, key=lambda s: abs(s - st))] for st in c.start_sample]
    return c.impact_velocity_m_s.to_numpy() / cr.impact_velocity[idx] - 1


def test_clean_strikes_exact_and_velocity_within_half_percent(model):
    cr = constructed_recording(model, n_cycles=10, variation=0.05, seed=11, start_fraction=0.3,
                               end_fraction=0.5)
    det = detect_strikes(cr.recording["P2"], cr.recording.fs)
    _match(det.strikes, cr.strikes, 0)
    assert det.period_s == pytest.approx(np.mean(np.diff(cr.strikes)) / cr.recording.fs, rel=0.03)
    res = analyse(cr.recording, sensitivity=False)
    assert res.summary["n_cycles"] == len(cr.strikes) - 1
    err = _impact_errors(res, cr)
    assert np.max(np.abs(err)) < 0.005
    assert np.max(np.abs(err)) < 1e-3          # in fact much better than required


@pytest.mark.parametrize("supply", [12e6, 20e6, 25e6])
def test_field_conditions_within_one_percent(model, supply):
    cr = constructed_recording(model, n_cycles=12, variation=0.06, seed=int(supply // 1e6),
                               supply_pa=supply, start_fraction=0.45, end_fraction=0.35, **FIELD)
    rec = cr.recording
    det = detect_strikes(rec["P2"], rec.fs)
    _match(det.strikes, cr.strikes, 2)
    assert det.n_outliers_replaced >= 25          # the isolated spikes on P2 were seen and removed
    res = analyse(rec, sensitivity=False)
    err = _impact_errors(res, cr)
    assert len(err) == len(cr.strikes) - 1
    assert np.max(np.abs(err)) < 0.01
    reb = res.cycles.rebound_velocity_m_s.to_numpy()
    assert np.allclose(reb, cr.rebound_velocity[: len(reb)], rtol=0.05)


def test_large_cycle_to_cycle_variation(model):
    cr = constructed_recording(model, n_cycles=14, variation=0.15, seed=5, start_fraction=0.2,
                               end_fraction=0.2, noise_pa=2e5)
    det = detect_strikes(cr.recording["P2"], cr.recording.fs)
    _match(det.strikes, cr.strikes, 2)


def test_partial_cycles_rejected_with_reason(model):
    cr = constructed_recording(model, n_cycles=6, seed=2, start_fraction=0.6, end_fraction=0.7, noise_pa=2e5)
    res = analyse(cr.recording, sensitivity=False)
    partial = [r for r in res.summary["rejected"] if "partial" in r["reason"]]
    assert len(partial) == 2
    assert "starts mid-cycle" in partial[0]["reason"] and partial[0]["start_time_s"] == 0.0
    assert "ends mid-cycle" in partial[1]["reason"]
    assert partial[1]["end_time_s"] == pytest.approx(cr.recording.duration)
    assert res.summary["n_cycles"] == len(cr.strikes) - 1


def test_missing_strike_rejects_the_long_cycle(model):
    cr = constructed_recording(model, n_cycles=10, variation=0.05, seed=8, start_fraction=0.5, end_fraction=0.5)
    rec = cr.recording
    p2 = rec["P2"].copy()
    s = cr.strikes[4]
    # flatten one rebound spike: the strike there cannot be seen
    p2[s - 50:s + 600] = np.minimum(p2[s - 50:s + 600], p2[s - 60])
    rec2 = Recording({"P1": rec["P1"], "P2": p2}, rec.fs, synthetic=True)
    with pytest.warns(DrillprocWarning, match=r"near-constant period: cycle 3 .*\(rejected; a strike missed"):
        res = analyse(rec2, sensitivity=False)
    assert res.summary["n_strikes"] == len(cr.strikes) - 1
    long = [r for r in res.summary["rejected"] if "median period" in r["reason"]]
    assert len(long) == 1 and "missed" in long[0]["reason"]
    assert long[0]["start_time_s"] == pytest.approx(cr.strikes[3] / rec.fs, abs=1e-4)
    # frequency and power are those of the accepted cycles, as their intervals are: the rejected
    # double period must not dilute them (the strike rate over the recording does include it)
    true_periods = np.diff(cr.strikes) / rec.fs
    kept = np.delete(true_periods, [3, 4])                  # the two periods merged by the missed strike
    s = res.summary
    assert s["impact_frequency_hz"] == pytest.approx(1.0 / kept.mean(), rel=1e-4)
    assert s["impact_frequency_ci95_hz"][0] < s["impact_frequency_hz"] < s["impact_frequency_ci95_hz"][1]
    assert s["strike_rate_hz"] == pytest.approx((len(cr.strikes) - 2) / (true_periods.sum()), rel=1e-4)
    assert s["impact_power_w"] == pytest.approx(s["impact_energy_j"]["mean"] * s["impact_frequency_hz"])
    assert s["impact_power_ci95_w"][0] < s["impact_power_w"] < s["impact_power_ci95_w"][1]


def test_no_strike_is_an_error_naming_p2(model):
    rng = np.random.default_rng(0)
    n = 40000
    flat = Recording({"P1": rng.normal(5e6, 2e5, n), "P2": rng.normal(1e6, 2e5, n)}, 204800.0)
    with pytest.raises(AnalysisError, match=r"No strike found in channel P2.*no periodic pattern"):
        analyse(flat)
    t = np.arange(n) / 204800.0
    smooth = Recording({"P1": 5e6 + 0 * t, "P2": 10e6 + 8e6 * np.sin(2 * np.pi * 40 * t)}, 204800.0)
    with pytest.raises(AnalysisError, match=r"No strike found in channel P2.*period 25 ms.*no spike"):
        analyse(smooth)


def test_too_short_a_recording_says_so(model):
    """Two thirds of a cycle said only "no periodic pattern between 2.5 ms and 500 ms"."""
    cr = constructed_recording(model, n_cycles=3, seed=1)
    rec = cr.recording
    short = Recording({k: rec[k][: int(0.016 * rec.fs)] for k in ("P1", "P2")}, rec.fs, synthetic=True)
    with pytest.raises(AnalysisError, match=r"over 0\.016 s; no periodic pattern between 2\.5 ms and 8 ms .*too short "
                                            r"to show a period twice: analyse at least three cycles"):
        analyse(short)


def test_a_few_samples_give_the_no_strike_error_without_numpy_warnings():
    # warnings are errors in the suite, so a "mean of empty slice" would fail here
    tiny = Recording({"P1": np.full(3, 2e6), "P2": np.full(3, 2e5)}, 204800.0)
    with pytest.raises(AnalysisError, match=r"No strike found in channel P2"):
        analyse(tiny)


def test_missing_channel_lists_channels_present():
    rec = Recording({"P1": np.zeros(10), "P3": np.zeros(10), "P4": np.zeros(10)}, 1000.0,
                    [ChannelInfo(n, "Pa") for n in ("P1", "P3", "P4")])
    with pytest.raises(ChannelError, match=r"P2 missing; channels present: P1, P3, P4"):
        analyse(rec)


def test_period_from_autocorrelation():
    fs = 51200.0
    t = np.arange(int(2 * fs)) / fs
    x = np.sign(np.sin(2 * np.pi * t / 0.0235)) + 0.3 * np.sin(2 * np.pi * 2 * t / 0.0235)
    period, corr = estimate_period(x, fs)
    assert period == pytest.approx(0.0235, rel=0.01) and corr > 0.8


def test_outlier_removal_keeps_edges():
    x = np.concatenate([np.zeros(50), np.full(50, 10.0)])    # a step is not an outlier
    x[20] = 7.0                                             # an isolated spike is
    y, n = remove_outliers(x, sigma=0.01)
    assert n == 1 and y[20] == 0.0 and np.array_equal(y[40:], x[40:])


@pytest.mark.parametrize("noise", [0.0, 2e5, 4e5, 6e5, 8e5])
def test_cavitated_rear_chamber_timed_from_front_chamber_kink(model, noise):
    """P2 at the cavitation floor from 0.8 ms before to 0.5 ms after each strike (late spike); the
    force moved onto P1 (eq. 11 unchanged, so the motion and the answer are known): P1 drops at the
    true strike. The P2 onset alone is ~0.4 ms late; the front-chamber kink times every strike. Above
    0.4 MPa of noise the kink is found with longer slope windows (a single 30 µs window fell back to
    the late P2 onset on 4 of 7 strikes at 0.6 MPa: 4 % low velocity), so timing is coarser."""
    from pipeline.analysis.strikes import P1_KINK, P2_ONSET

    cr = constructed_recording(model, n_cycles=8, variation=0.05, seed=4, start_fraction=0.3,
                               end_fraction=0.4, noise_pa=noise, hum_pa=noise / 2,
                               rear_cavitation=(0.8e-3, 0.5e-3))
    rec = cr.recording
    s = cr.strikes[2]
    assert np.all(np.abs(rec["P2"][s - 150:s + 100] + 9e4) < 5 * noise + 1.0)      # flat at the floor
    # without p1 the paper's P2-only rule; it now says that these strikes are late (session 19)
    with pytest.warns(DrillprocWarning, match=rf"P2: {len(cr.strikes)} of {len(cr.strikes)} strikes follow the "
                                              r"rear chamber at the cavitation floor.*Pass p1="):
        p2_only = detect_strikes(rec["P2"], rec.fs)
    assert len(p2_only.strikes) == len(cr.strikes)
    assert np.median(p2_only.strikes - cr.strikes) > 50         # the spike onset is late
    assert set(p2_only.criterion) == {P2_ONSET}
    det = detect_strikes(rec["P2"], rec.fs, p1=rec["P1"])
    _match(det.strikes, cr.strikes, 2 if noise <= 4e5 else 8)
    assert set(det.criterion) == {P1_KINK}
    with pytest.warns(DrillprocWarning, match="far below absolute vacuum"):    # the construction's P1 dips to -9.7 MPa gauge
        res = analyse(rec, sensitivity=False)
    assert res.summary["detector"]["strike_criteria"] == {P2_ONSET: 0, P1_KINK: len(cr.strikes)}
    assert set(res.cycles.strike_criterion) == {P1_KINK} and set(res.cycles.end_strike_criterion) == {P1_KINK}
    err = _impact_errors(res, cr)
    assert len(err) == len(cr.strikes) - 1
    assert np.max(np.abs(err)) < (0.005 if noise <= 4e5 else 0.01)


def test_no_floor_keeps_p2_onset(model):
    """Without a cavitated rear chamber the P1 path is not taken (the paper's P2-only rule)."""
    from pipeline.analysis.strikes import P2_ONSET

    cr = constructed_recording(model, n_cycles=6, seed=9, start_fraction=0.3, end_fraction=0.3, **FIELD)
    res = analyse(cr.recording, sensitivity=False)
    assert res.summary["detector"]["strike_criteria"][P2_ONSET] == len(cr.strikes)
    with warnings.catch_warnings():          # no floor before the spikes: P2 alone is right, and silent
        warnings.simplefilter("error")
        assert detect_strikes(cr.recording["P2"], cr.recording.fs).strikes.size == len(cr.strikes)


def test_knee_fit_uncertainty_matches_its_scatter_and_is_always_finite():
    from pipeline.analysis.strikes import _fit_knees

    rng = np.random.default_rng(3)
    rel = np.arange(100) - 50.3                          # true knee 0.3 samples after the anchor
    clean = np.maximum(rel, 0.0) * 0.8
    noisy = clean[None, :] + rng.normal(0.0, 1.0, (400, 100))
    knee, std = np.array([_fit_knees(y, np.array([50]), 20, 20) for y in noisy])[:, :, 0].T
    assert np.median(knee) == pytest.approx(0.3, abs=0.1)
    assert np.median(std) == pytest.approx(np.std(knee), rel=0.25)
    # no curvature at the minimum, or the minimum on the window's edge: finite, at least 1 sample
    ramp = np.arange(100) * 1.0 + rng.normal(0, 0.01, 100)
    _, s = _fit_knees(ramp, np.array([50]), 20, 20)
    assert np.isfinite(s).all() and s[0] >= 1.0


def test_channels_without_finite_samples_or_not_in_pa_are_refused(model, tmp_path):
    cr = constructed_recording(model, n_cycles=4, seed=1, start_fraction=0.5, end_fraction=0.5)
    rec = cr.recording
    nan = np.full(rec.n_samples, np.nan)
    with pytest.raises(AnalysisError, match="P2 holds no finite sample"):
        analyse(Recording({"P1": rec["P1"], "P2": nan}, rec.fs, synthetic=True), sensitivity=False)
    with pytest.raises(AnalysisError, match="P1 holds no finite sample"):
        analyse(Recording({"P1": nan, "P2": rec["P2"]}, rec.fs, synthetic=True), sensitivity=False)
    bar = Recording({"P1": rec["P1"] / 1e5, "P2": rec["P2"] / 1e5}, rec.fs,
                    [ChannelInfo("P1", "bar"), ChannelInfo("P2", "bar")], synthetic=True)
    with pytest.raises(ChannelError, match="P1 is stored in 'bar', not in gauge Pa"):
        analyse(bar, sensitivity=False)


def test_a_vented_rear_chamber_under_heavy_noise_is_not_taken_for_the_floor(model):
    """P2 vented to a 1.0 MPa return before each strike (no cavity) with 0.8 MPa of noise: the floor
    tolerance (3 σ + 1 % of the swing, 2.6 MPa) took that level for the cavitation floor, and the
    analysis warned "P2 ... offset by about +1.1 MPa", a correction of which gave −7.6 % (session 19's
    numerical review, on its own generator at 0.3-0.5 MPa). Where most such levels lie nearer P_out than
    the floor, the rear chamber is vented there."""
    from pipeline.analysis.strikes import P2_ONSET

    cr = constructed_recording(model, n_cycles=10, seed=5, start_fraction=0.3, end_fraction=0.3, noise_pa=8e5)
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # no offset warning, no P1-kink warning
        res = analyse(cr.recording, sensitivity=False)
    assert res.summary["detector"]["strike_criteria"][P2_ONSET] == len(cr.strikes)
    th = res.summary["detector"]["thresholds"]
    assert th["p2_floor_windows"] == 0 and th["p2_floor_vented_windows"] == len(cr.strikes)
    # the same recording judged without P_out (detect_strikes alone): the old rule took every window
    from pipeline.analysis.strikes import detect_strikes
    rec = cr.recording
    old = detect_strikes(rec["P2"], rec.fs, p1=rec["P1"])
    assert old.thresholds["p2_floor_windows"] == len(cr.strikes) and old.thresholds["p2_floor_vented_windows"] == 0


def test_an_offset_warning_without_p1_kinks_names_a_lower_return(recwarn):
    """Where P1 shows no kink before the "floor" strikes, the flat level may be a return below the
    parameter file's P_out: the offset warning says so, with the --set that would tell them apart."""
    from pipeline.analysis import _check_p2_floor

    notices = []
    th = {"p2_floor_level_pa": 5.04e5, "p2_floor_windows": 25, "p2_floor_level_noise_pa": 1e4, "p1_kink_missing": 25}
    _check_p2_floor(th, "rec.h5", notices, 1.237e6)
    assert len(notices) == 1 and "offset by about +0.59 MPa" in notices[0]
    assert "vented to a return of about 0.50 MPa (the parameter file says P_out = 1.237 MPa), give it with " \
           "--set P_out=5.04e+05 and leave the zero as it is." in notices[0]
    notices.clear()
    _check_p2_floor({**th, "p1_kink_missing": 0}, "rec.h5", notices, 1.237e6)    # kinks found: a real floor
    assert len(notices) == 1 and "vented" not in notices[0]
