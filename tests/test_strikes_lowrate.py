"""P1-kink strike timing on the simulator resampled to 51.2 / 102.4 kHz with sensor noise, and with
a negative P2 zero offset (README, Analysis step 6). Truth: the simulator's own strike events."""

import numpy as np
import pytest
from scipy.signal import resample_poly

from pipeline.analysis import analyse
from pipeline.analysis.strikes import P1_KINK, detect_strikes, noise_std, remove_outliers
from pipeline.errors import DrillprocWarning
from pipeline.recording import Recording


@pytest.fixture(scope="module")
def simulated():
    from pipeline.sim import simulate

    res = simulate(duration=0.3)             # 9 strikes at 204.8 kHz, the rear chamber cavitated at each
    assert res.success, res.message
    return res


def _resampled(src, q, noise_pa, seed):
    """P1, P2 decimated by ``q`` (resample_poly's anti-alias filter), white noise added at the new rate."""
    rng = np.random.default_rng(seed)
    out = {}
    for name in ("P1", "P2"):
        x = resample_poly(src[name], 1, q) if q > 1 else src[name].copy()
        out[name] = x + rng.normal(0.0, noise_pa, x.size)
    return out, src.fs / q


def _detect(chans, fs):
    p1, _ = remove_outliers(chans["P1"], noise_std(chans["P1"]))
    return detect_strikes(chans["P2"], fs, p1=p1)


@pytest.mark.parametrize("q, noise_pa, seed", [(4, 4e5, 0), (4, 4e5, 1), (4, 5e5, 3), (2, 6e5, 0), (2, 8e5, 1)])
def test_resampled_noisy_strikes_timed_at_the_kink_not_the_ringing_crest(simulated, q, noise_pa, seed):
    """At 51.2 kHz the 3-sample slope windows (59 µs) made the crest of P1's ringing ~0.3 ms after the
    strike as sharp as the kink; the old delay re-pick compared each pick with the median of the picks,
    most of them wrong: 51.2 kHz + 0.4 MPa, 14-18 of 18 strikes 16-18 samples late; 102.4 kHz + 0.6 /
    0.8 MPa, up to 36 / 80 samples late. The curvature-free slope jump times every one within 2."""
    src = simulated.recording
    chans, fs = _resampled(src, q, noise_pa, seed)
    det = _detect(chans, fs)
    truth = src.events["strikes"] / q
    assert det.strikes.size == truth.size
    assert set(det.criterion) == {P1_KINK}
    assert np.max(np.abs(det.strikes - truth)) <= 2
    assert det.thresholds["p1_kink_reselected"] >= 1           # the first pass took the crest somewhere
    assert det.thresholds["p1_kink_ambiguous"] <= 1


def test_resampled_analysis_velocity_and_timing_sigma(simulated):
    """Full analyse() at 51.2 kHz + 0.4 MPa on P1-P4: impact velocity within 0.5 % of the simulator's
    (it was 3.3 % low), no warning, and the reported timing σ is of the order of the real scatter."""
    src = simulated.recording
    rng = np.random.default_rng(0)
    chans = {n: resample_poly(src[n], 1, 4) for n in ("P1", "P2", "P3", "P4")}
    chans = {n: x + rng.normal(0.0, 4e5, x.size) for n, x in chans.items()}
    with pytest.warns(DrillprocWarning, match="51.2 kHz, below the 102.4 kHz"):
        res = analyse(Recording(chans, src.fs / 4, synthetic=True), simulated.params, sensitivity=False)
    assert len(res.summary["warnings"]) == 1           # the rate (below the audited 102.4 kHz) only
    truth = src.events["strikes"] / 4
    err = res.detection.strikes + res.detection.onset_fraction - truth
    assert np.max(np.abs(err)) <= 2
    rms, sig = float(np.sqrt(np.mean(err ** 2))), float(np.median(res.detection.timing_std_samples))
    assert 0.2 * rms <= sig <= 5.0 * rms + 0.5
    mean = simulated.summary["impact_velocity_m_s"]["mean"]
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(mean, rel=0.005)


def test_noise_beyond_reach_is_warned_and_widens_the_timing_sigma(simulated):
    """51.2 kHz + 1.2 MPa: P1's kink no longer stands out on most strikes. analyse() says so, naming
    the count, and the contested strikes carry a timing σ wide enough to cover the rival trough."""
    src = simulated.recording
    rng = np.random.default_rng(1)
    chans = {n: resample_poly(src[n], 1, 4) for n in ("P1", "P2")}
    chans = {n: x + rng.normal(0.0, 1.2e6, x.size) for n, x in chans.items()}
    with pytest.warns(DrillprocWarning) as caught:        # also: the noisy cycles look like a transient
        res = analyse(Recording(chans, src.fs / 4, synthetic=True), simulated.params, sensitivity=False)
    n = res.detection.thresholds["p1_kink_ambiguous"]
    n += res.detection.thresholds["p1_kink_missing"]
    line = f"P1's expansion kink barely stands out of the noise on {n} of {res.detection.strikes.size} strikes"
    assert n >= 2 and sum(line in str(w.message) for w in caught) == 1
    assert sum(line in w for w in res.summary["warnings"]) == 1
    truth = src.events["strikes"] / 4
    err = np.abs(res.detection.strikes + res.detection.onset_fraction - truth)
    bad = err > 3
    # every strike off by more than 3 samples is covered by its stated σ within a factor of 3
    assert np.all(3.0 * res.detection.timing_std_samples[bad] >= err[bad])


@pytest.mark.parametrize("offset_pa", [-5e5, -1e6])
def test_negative_p2_offset_keeps_the_p1_kink(simulated, offset_pa):
    """P2 offset by −0.5 MPa reads its cavitation floor at −0.59 MPa. The floor test took only levels
    within 3 σ + 1 % swing of −0.09 MPa, so every strike fell back to the late P2 onset (96-97 samples,
    velocity −9.8 %); a flat level below the floor is the floor. The offset is still warned about."""
    src = simulated.recording
    chans = {n: src[n].copy() for n in ("P1", "P2", "P3", "P4")}
    chans["P2"] += offset_pa
    with pytest.warns(DrillprocWarning, match="below absolute vacuum"):
        res = analyse(Recording(chans, src.fs, synthetic=True), simulated.params, sensitivity=False)
    truth = src.events["strikes"]
    assert res.summary["detector"]["strike_criteria"][P1_KINK] == truth.size
    assert np.max(np.abs(res.strikes - truth)) <= 2
    # the offset's own effect on eq. 11 remains (A2·ΔP: ~−3.4 % per −0.5 MPa), no timing error on top
    mean = simulated.summary["impact_velocity_m_s"]["mean"]
    rel = res.summary["impact_velocity_m_s"]["mean"] / mean - 1
    assert rel == pytest.approx(offset_pa / 5e5 * 0.0344, abs=0.004)


@pytest.mark.parametrize("q, noise_pa, before_pct, tol_pct", [(4, 2e5, 48, 5), (4, 3e5, 140, 8), (4, 4e5, 310, 16),
                                                             (1, 4e5, 29, 5), (1, 0.0, -3, 4)])
def test_cavitation_time_at_low_rate_and_noise(simulated, q, noise_pa, before_pct, tol_pct):
    """The front chamber sits at the floor for the model's ~0.67 ms per cycle and spends ~2 ms more within
    1 MPa above it. At 51.2 kHz the 44 µs average is 3 samples, and 0.2 / 0.3 / 0.4 MPa of noise gave
    bands of 0.56-0.94 MPa: +48 / +140 / +310 % (204.8 kHz + 0.4 MPa: +29 %). The band is capped at
    0.2 MPa and the count divided by the floor readings' coverage."""
    src = simulated.recording
    rng = np.random.default_rng(7)
    chans = {}
    for n in ("P1", "P2", "P3", "P4"):
        x = resample_poly(src[n], 1, q) if q > 1 else np.array(src[n], dtype=np.float64)
        chans[n] = x + rng.normal(0.0, noise_pa, x.size)
    if q == 1:
        res = analyse(Recording(chans, src.fs, synthetic=True), sensitivity=False)
    else:
        with pytest.warns(DrillprocWarning, match="below the 102.4 kHz"):
            res = analyse(Recording(chans, src.fs / q, synthetic=True), sensitivity=False)
    cav = res.summary["cavitation"]
    truth = simulated.summary["cavitation"]
    for key in ("front_ms_per_cycle", "rear_ms_per_cycle"):
        err = 100.0 * (cav[key]["mean"] / truth[key]["mean"] - 1.0)
        assert abs(err) < (tol_pct if key.startswith("front") else 2.0), (key, err)
    assert cav["band_pa"]["P1"] <= 2.0e5
