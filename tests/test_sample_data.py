"""The bundled SYNTHETIC sample (sample_data/) and the measurement-chain model that made it."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from pipeline import read
from pipeline.recording import file_sha256

REPO = Path(__file__).resolve().parents[1]
SAMPLE = REPO / "sample_data"
MAX_TOTAL_MB = 20.0


def _load_script():
    spec = importlib.util.spec_from_file_location("make_sample", REPO / "scripts" / "make_sample.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


make_sample = _load_script()
TEXT = SAMPLE / make_sample.TEXT_NAME
H5 = SAMPLE / make_sample.H5_NAME
INFO = SAMPLE / make_sample.INFO_NAME


@pytest.fixture(scope="module")
def info():
    return json.loads(INFO.read_text())


# --- the files --------------------------------------------------------------------------------------------------
def test_sample_files_are_present_and_light():
    for p in (TEXT, H5, INFO, SAMPLE / "README.md"):
        assert p.is_file(), p
    total = sum(p.stat().st_size for p in SAMPLE.rglob("*") if p.is_file()) / 1e6
    assert total < MAX_TOTAL_MB
    assert TEXT.read_bytes()[:2] == b"\x1f\x8b"                   # gzip


def test_text_sample_reads_as_a_synthetic_testlab_export():
    with read(TEXT) as rec:
        assert rec.synthetic is True
        assert rec.fs == 204800.0
        assert rec.duration >= 1.1
        for name in ("P1", "P2", "P3", "P4"):
            assert rec.info[name].unit == "Pa"
            assert rec.info[name].original_unit == "bar"
        note = str(rec.header["SYNTHETIC"])
        assert "drillproc" in note and "simulator" in note and "NOT a field measurement" in note
        header = {k.lower() for k in rec.header}
        assert {"oil temperature", "project", "run", "sensors"} <= header
        p2 = rec.get("P2")
        # pressures of a running drill: tens of MPa peaks, not stuck, not bar-as-Pa
        assert 10e6 < np.percentile(p2, 99.9) < 80e6
        assert np.isfinite(p2).all()


def test_hdf5_sample_is_the_same_recording():
    with read(TEXT) as text, read(H5) as h5:
        assert h5.synthetic and h5.fs == text.fs and h5.n_samples == text.n_samples
        for name in ("P1", "P2", "P3", "P4"):
            np.testing.assert_array_equal(h5.get(name), text.get(name))
        assert h5.provenance["format"] == "testlab-text"


def test_info_records_the_files_and_the_generation(info):
    for p in (TEXT, H5):
        assert info["files"][p.name]["sha256"] == file_sha256(p)
        assert info["files"][p.name]["bytes"] == p.stat().st_size
    assert "make_sample.py" in info["command"] and f"--seed {info['options']['seed']}" in info["command"]
    assert info["options"]["P_out"] > 0 and info["options"]["rock_variation"] > 0
    assert info["options"]["ripple_amplitude"] > 0


@pytest.fixture(scope="module")
def analysed():
    from pipeline.analysis import analyse

    with read(H5) as rec:
        summary = analyse(rec, source_path=H5, sensitivity=False).summary
    return make_sample.analysed_figures(summary)


def test_analysing_the_sample_reproduces_the_recorded_figures(info, analysed):
    """sample_data/README.md quotes sample_info.json; re-analysing the file must give the same figures."""
    for key in ("impact_velocity_m_s", "impact_energy_j", "impact_frequency_hz", "impact_power_w"):
        assert analysed[key] == pytest.approx(info["analysed"][key], rel=5e-4), key      # the quoted digits
    assert analysed["n_cycles"] >= 40


def test_analysed_sample_is_near_the_papers_measured_column(analysed):
    """The perturbation was tuned so that drillproc analyse finds about the paper's measured values."""
    got = analysed
    paper = make_sample.PAPER_MEASURED
    assert got["impact_velocity_m_s"] == pytest.approx(paper["impact_velocity_m_s"], rel=0.02)
    assert got["impact_energy_j"] == pytest.approx(paper["impact_energy_j"], rel=0.05)
    assert got["impact_frequency_hz"] == pytest.approx(paper["impact_frequency_hz"], rel=0.03)


# --- the measurement-chain model ---------------------------------------------------------------------------------
def _gain(y, x):
    return np.std(y) / np.std(x)


def test_sensor_lowpass_is_unity_at_dc_and_minus_3_db_at_100_khz():
    fs = 409600.0
    t = np.arange(1 << 15) / fs
    step = np.full(t.size, 7.0e6)
    np.testing.assert_allclose(make_sample.sensor_lowpass(step, fs), 7.0e6, rtol=1e-12)   # starts settled
    for f, expected in ((1e3, 1.0), (100e3, 1 / np.sqrt(2))):
        x = np.sin(2 * np.pi * f * t)
        y = make_sample.sensor_lowpass(x, fs, 100e3)
        assert _gain(y[2000:], x[2000:]) == pytest.approx(expected, rel=2e-3), f
    x = np.sin(2 * np.pi * 180e3 * t)                               # well above the cut-off: attenuated
    assert _gain(make_sample.sensor_lowpass(x, fs)[2000:], x[2000:]) < 0.35


def test_decimation_keeps_the_band_and_removes_aliases():
    fs = 409600.0
    t = np.arange(1 << 15) / fs
    low = np.sin(2 * np.pi * 5e3 * t)
    y = make_sample.acquisition_decimate(low, 2)
    assert y.size == low.size // 2
    np.testing.assert_allclose(y[200:-200], low[::2][200:-200], atol=2e-3)      # no delay, no gain change
    high = np.sin(2 * np.pi * 150e3 * t)                                       # would alias to 54.8 kHz
    assert np.std(make_sample.acquisition_decimate(high, 2)[200:-200]) < 0.02


def test_measurement_chain_noise_and_offset():
    rng = np.random.default_rng(5)
    y = make_sample.measurement_chain(np.zeros(200_000), 409600.0, 2, rng, cutoff_hz=100e3, noise_rms=0.2e6,
                                      offset=0.03e6)
    assert y.size == 100_000
    assert y.mean() == pytest.approx(0.03e6, abs=0.005e6)
    assert y.std() == pytest.approx(0.2e6, rel=0.02)
