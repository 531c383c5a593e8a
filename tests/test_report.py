"""drillproc report: Table 2, the self-contained HTML, the PDF and the input checks, on constructed inputs."""

from __future__ import annotations

import base64
import csv
import html
import io
import json
import math
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from pipeline import ChannelInfo, Recording, __version__
from pipeline._resources import validate
from pipeline.errors import DrillprocWarning, FormatError, OutputExistsError, UnsafeOutputError
from pipeline.recording import file_sha256
from pipeline.report import build_report
from pipeline.report.figures import percentile_band, stack_windows, strike_windows
from pipeline.report.table2 import error_rate_pct, table2, table2_csv
from report_cli import assert_one_line_error, run_report

FS = 20_000.0
PERIOD_SAMPLES = 472                     # 23.6 ms
N_CYCLES = 30
PAPER = {"measured": (10.47, 434.76, 42.35), "simulated": (10.77, 460.03, 42.55)}


# --- constructed inputs ------------------------------------------------------------------------------
def _stat(mean, std=0.05, n=N_CYCLES, ci=None):
    half = 2.045 * std / math.sqrt(n)
    lo, hi = ci if ci is not None else (mean - half, mean + half)
    return {"mean": mean, "std": std, "ci95": [lo, hi], "n": n, "min": mean - 3 * std, "max": mean + 3 * std}


def make_summary(kind, velocity, energy, frequency, *, synthetic=True, source="/nowhere/rec.h5",
                 source_sha256="0" * 64, parameters=None, velocity_ci=None):
    cav = {"threshold_pa": -9.0e4, "front_ms_per_cycle": _stat(0.4, 0.1), "rear_ms_per_cycle": _stat(0.1, 0.05),
           "valve_left_ms_per_cycle": _stat(0.0, 0.0), "valve_right_ms_per_cycle": _stat(0.02, 0.01)}
    summary = {
        "kind": kind, "synthetic": synthetic, "drillproc_version": __version__,
        "created": "2024-01-01T00:00:00+00:00", "source": {"file": source, "sha256": source_sha256},
        "n_strikes": N_CYCLES + 1, "n_cycles": N_CYCLES, "n_cycles_rejected": 1 if kind == "analysis" else 0,
        "rejected": ([{"cycle": 7, "start_time_s": 0.17, "end_time_s": 0.19, "reason": "no closing strike"}]
                     if kind == "analysis" else []),
        "impact_velocity_m_s": _stat(velocity, ci=velocity_ci), "rebound_velocity_m_s": _stat(2.1),
        "impact_energy_j": _stat(energy, 4.0), "impact_frequency_hz": frequency,
        "impact_frequency_ci95_hz": [frequency - 0.1, frequency + 0.1],
        "impact_power_w": energy * frequency, "impact_power_ci95_w": [energy * frequency * 0.99,
                                                                       energy * frequency * 1.01],
        "period_s": _stat(1.0 / frequency if frequency else 0.0236, 1e-4), "cavitation": cav,
        "parameters": parameters or {"m_p": 7.93, "delta": 1.0e-4, "p_return": 1.0e6},
        "parameter_sources": ["drill_default.toml"],
        "history": [{"tool": "drillproc", "version": __version__, "function": f"pipeline.{kind}",
                     "options": {"x": 1}, "time": "2024-01-01T00:00:00+00:00"}],
    }
    validate(summary, "summary", what="constructed summary")
    return summary


def make_recording(*, n_cycles=N_CYCLES, synthetic=True, pressures=True, truth=True, offset=0.0, noise=0.0,
                   seed=0, strikes=True, chambers=("P1", "P2", "P3", "P4")):
    """A periodic constructed recording with strikes every PERIOD_SAMPLES samples."""
    rng = np.random.default_rng(seed)
    n = PERIOD_SAMPLES * (n_cycles + 1) + 200
    t = np.arange(n) / FS
    strike_idx = 100 + PERIOD_SAMPLES * np.arange(n_cycles + 1)
    phase = ((np.arange(n) - 100) % PERIOD_SAMPLES) / PERIOD_SAMPLES        # 0 at each strike
    channels, info = {}, []
    if pressures:
        for k, name in enumerate(("P1", "P2", "P3", "P4")):
            if name not in chambers:
                continue
            channels[name] = (10e6 + 8e6 * np.sin(2 * np.pi * (phase + 0.25 * k)) + offset
                              + noise * rng.standard_normal(n))
            info.append(ChannelInfo(name, "Pa", "bar", f"ch{k + 1}"))
    if truth:
        channels["v_p"] = 2.0 - 12.47 * phase + noise * 1e-7 * rng.standard_normal(n)   # -10.47 at the strike
        channels["x_p"] = 0.05 * np.sin(np.pi * phase)
        info += [ChannelInfo("v_p", "m/s"), ChannelInfo("x_p", "m")]
    assert t.size == n
    return Recording(channels, FS, info, synthetic=synthetic, events={"strikes": strike_idx} if strikes else {},
                     history=[{"tool": "drillproc", "version": __version__, "function": "constructed",
                               "options": {}, "time": "2024-01-01T00:00:00+00:00"}])


def make_measured(directory: Path, *, synthetic=True, pressures_in_analysis=False, velocity_ci=None,
                  chambers=("P1", "P2", "P3", "P4")):
    directory.mkdir(parents=True)
    source = directory.parent / f"{directory.name}_source.h5"
    make_recording(synthetic=synthetic, truth=False, noise=2e5, seed=1, strikes=False, chambers=chambers).write(source)
    v, e, f = PAPER["measured"]
    summary = make_summary("analysis", v, e, f, synthetic=synthetic, source=str(source.resolve()),
                           source_sha256=file_sha256(source), velocity_ci=velocity_ci)
    (directory / "summary.json").write_text(json.dumps(summary))
    make_recording(synthetic=synthetic, pressures=pressures_in_analysis, seed=2).write(directory / "analysis.h5")
    rng = np.random.default_rng(3)
    draws = rng.standard_normal((N_CYCLES + 1, 3))
    accepted = np.arange(N_CYCLES + 1) != 7
    # the accepted cycles' mean is the summary's, as in a real analysis (the report checks it)
    velocity = v + 0.1 * (draws[:, 0] - draws[accepted, 0].mean())
    rows = ["cycle,start_time_s,impact_velocity_m_s,rebound_velocity_m_s,impact_energy_j,period_s,impact_power_w,"
            "accepted"]
    for i in range(N_CYCLES + 1):
        vi = velocity[i]
        period = 1 / f + 1e-4 * draws[i, 2]
        rows.append(f"{i},{i * PERIOD_SAMPLES / FS:.6f},{vi if accepted[i] else float('nan')},"
                    f"{2.1 + 0.05 * draws[i, 1]},{0.5 * 7.93 * vi ** 2},"
                    f"{period},{0.5 * 7.93 * vi ** 2 / period},{accepted[i]}")
    (directory / "cycles.csv").write_text("\n".join(rows) + "\n")
    return summary


def make_simulated(directory: Path, *, synthetic=True):
    directory.mkdir(parents=True)
    v, e, f = PAPER["simulated"]
    summary = make_summary("simulation", v, e, f, synthetic=synthetic, source="simulate (drill_default.toml)",
                           parameters={"m_p": 7.93, "delta": 1.0e-4, "p_return": 0.5e6, "t_end": 0.5,
                                       "duration": 0.5})
    (directory / "summary.json").write_text(json.dumps(summary))
    make_recording(synthetic=synthetic, seed=4).write(directory / "simulation.h5")
    return summary


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    root = tmp_path_factory.mktemp("report_inputs")
    make_measured(root / "measured")
    make_simulated(root / "simulated")
    return root


@pytest.fixture(scope="module")
def report(inputs, tmp_path_factory):
    out = tmp_path_factory.mktemp("report_out") / "report"
    build_report(inputs / "measured", inputs / "simulated", out)
    return out


# --- Table 2 --------------------------------------------------------------------------------------------
def test_error_rate_is_relative_to_the_measurement():
    assert error_rate_pct(10.47, 10.77) == pytest.approx((10.77 - 10.47) / 10.47 * 100, rel=1e-12)
    assert round(error_rate_pct(10.47, 10.77), 2) == 2.87          # the paper's Table 2
    assert round(error_rate_pct(434.76, 460.03), 2) == 5.81
    assert round(error_rate_pct(42.35, 42.55), 2) == 0.47
    assert error_rate_pct(10.0, 9.0) == pytest.approx(-10.0)
    assert math.isnan(error_rate_pct(0.0, 1.0))
    assert math.isnan(error_rate_pct(float("nan"), 1.0))


def test_table2_csv_values(report, inputs):
    with open(report / "table2.csv", newline="") as fh:
        assert fh.readline().startswith("# SYNTHETIC DATA: the measured input is ")   # the inputs are synthetic
        rows = list(csv.DictReader(line for line in fh if not line.startswith("# NOTE: ")))   # the caveats
    assert list(rows[0]) == ["quantity", "unit", "measured", "simulated", "error_rate_pct", "measured_ci95_low",
                             "measured_ci95_high", "simulated_ci95_low", "simulated_ci95_high",
                             "simulated_in_measured_ci95", "measured_cycles95_low", "measured_cycles95_high",
                             "simulated_in_measured_cycles95"]
    assert [r["quantity"] for r in rows] == ["impact_velocity", "impact_energy", "impact_frequency",
                                              "impact_power"]
    # the intervals table2.md shows (the CSV had none: session 18's review)
    from pipeline.report.table2 import table2 as rows_of

    for row, r in zip(rows, rows_of(*[json.loads((inputs / d / "summary.json").read_text())
                                      for d in ("measured", "simulated")])):
        for side in ("measured", "simulated"):
            ci = r[f"{side}_ci95"]
            got = (row[f"{side}_ci95_low"], row[f"{side}_ci95_high"])
            assert got == ("", "") if ci is None else tuple(map(float, got)) == pytest.approx(ci, rel=1e-9)
        if r["simulated_in_ci95"] is not None:
            lo, hi = float(row["measured_ci95_low"]), float(row["measured_ci95_high"])
            assert row["simulated_in_measured_ci95"] == str(lo <= float(row["simulated"]) <= hi).lower()
    assert any(row["measured_ci95_low"] for row in rows)
    # the measured cycles' 95 % range, as table2.md shows it (the CSV had none: session 25's output audit)
    import pandas as pd

    cycles = pd.read_csv(inputs / "measured" / "cycles.csv")
    for row, r in zip(rows, rows_of(*[json.loads((inputs / d / "summary.json").read_text())
                                      for d in ("measured", "simulated")], cycles)):
        assert r["measured_cycles95"] is not None
        got = (float(row["measured_cycles95_low"]), float(row["measured_cycles95_high"]))
        assert got == pytest.approx(r["measured_cycles95"], rel=1e-9)
        assert row["simulated_in_measured_cycles95"] == str(got[0] <= float(row["simulated"]) <= got[1]).lower()
    assert [r["unit"] for r in rows] == ["m/s", "J", "Hz", "W"]
    (vm, em, fm), (vs, es, fs_) = PAPER["measured"], PAPER["simulated"]
    expected = [(vm, vs), (em, es), (fm, fs_), (em * fm, es * fs_)]
    for row, (m, s) in zip(rows, expected):
        assert float(row["measured"]) == pytest.approx(m, rel=1e-9)
        assert float(row["simulated"]) == pytest.approx(s, rel=1e-9)
        assert float(row["error_rate_pct"]) == pytest.approx((s - m) / m * 100, rel=1e-9)
    # impact power error = (1 + e_E)(1 + e_f) - 1
    assert float(rows[3]["error_rate_pct"]) == pytest.approx(((es / em) * (fs_ / fm) - 1) * 100, rel=1e-9)


def test_table2_markdown_matches_csv(report):
    md = (report / "table2.md").read_text()
    assert "SYNTHETIC" in md
    # three decimals: the CI's half-width (0.019 m/s) shown to two significant digits (table2.row_decimals)
    assert "| impact velocity | m/s | 10.470 | 10.770 | +2.87 % |" in md
    assert "| impact energy | J | 434.76 | 460.03 | +5.81 % |" in md
    assert "| impact frequency | Hz | 42.35 | 42.55 | +0.47 % |" in md


def test_interval_flags():
    v, e, f = PAPER["measured"]
    measured = make_summary("analysis", v, e, f, velocity_ci=(10.40, 10.54))
    outside = make_summary("simulation", 10.77, 460.03, 42.55)
    inside = make_summary("simulation", 10.50, 436.0, 42.40)
    rows = {r["quantity"]: r for r in table2(measured, outside)}
    assert rows["impact_velocity"]["measured_ci95"] == (10.40, 10.54)
    assert rows["impact_velocity"]["simulated_in_ci95"] is False
    assert rows["impact_frequency"]["measured_ci95"] == pytest.approx((42.25, 42.45))
    assert rows["impact_frequency"]["simulated_in_ci95"] is False
    assert rows["impact_velocity"]["measured_cycles95"] is None       # no cycles table given
    rows = {r["quantity"]: r for r in table2(measured, inside)}
    assert rows["impact_velocity"]["simulated_in_ci95"] is True
    assert rows["impact_frequency"]["simulated_in_ci95"] is True


def test_cycle_range_uses_accepted_cycles_only(inputs):
    import pandas as pd

    cycles = pd.read_csv(inputs / "measured" / "cycles.csv")
    cycles.loc[7, "impact_velocity_m_s"] = 99.0          # a rejected cycle must not count
    measured = json.loads((inputs / "measured" / "summary.json").read_text())
    simulated = json.loads((inputs / "simulated" / "summary.json").read_text())
    rows = {r["quantity"]: r for r in table2(measured, simulated, cycles)}
    good = cycles["impact_velocity_m_s"][cycles["accepted"]].to_numpy()
    assert good.size == N_CYCLES
    lo, hi = rows["impact_velocity"]["measured_cycles95"]
    assert (lo, hi) == pytest.approx(tuple(np.percentile(good, [2.5, 97.5])))
    assert rows["impact_velocity"]["simulated_in_cycles95"] == bool(lo <= 10.77 <= hi)
    freq = 1.0 / cycles["period_s"][cycles["accepted"]].to_numpy()
    assert rows["impact_frequency"]["measured_cycles95"] == pytest.approx(tuple(np.percentile(freq, [2.5, 97.5])))
    # the power's range is that of the per-cycle power (energy / period), as its interval is (it was left out)
    power = cycles["impact_power_w"][cycles["accepted"]].to_numpy()
    assert rows["impact_power"]["measured_cycles95"] == pytest.approx(tuple(np.percentile(power, [2.5, 97.5])))


def test_csv_leaves_undefined_error_rate_empty():
    v, e, f = PAPER["measured"]
    measured = make_summary("analysis", v, e, 0.0)
    measured["impact_power_w"] = 0.0
    text = table2_csv(table2(measured, make_summary("simulation", 10.77, 460.03, 42.55)))
    assert text.startswith("quantity,")           # measured data: no synthetic comment line
    freq = [ln for ln in text.splitlines() if ln.startswith("impact_frequency")][0]
    assert freq.split(",")[4] == ""                # the error rate, after quantity, unit, measured, simulated


# --- pure array helpers -------------------------------------------------------------------------------------
def test_strike_windows_keep_only_complete_windows():
    starts = strike_windows([5, 50, 100, 195], n_samples=200, pre=10, post=20)
    assert starts.tolist() == [40, 90]
    assert strike_windows([50, 100, 150], 200, 10, 20, first=60).tolist() == [90, 140]
    many = strike_windows(np.arange(20, 1000, 10), 2000, 10, 10, max_windows=5)
    assert many.size == 5 and many[0] == 10 and many[-1] == 980


def test_simulated_transient_is_skipped_only_when_kept():
    from pipeline.report.figures import steady_start_s

    rec = make_recording()
    assert steady_start_s(rec, 0.0236) == 0.0                      # no header: a measurement
    rec.header = {"steady_from_s": 0.0925, "recording_start_s": 0.0813}       # trimmed recording
    assert steady_start_s(rec, 0.0236) == pytest.approx(0.0925 - 0.0813 - 0.00236)
    rec.header = {"steady_from_s": 0.0925, "transient_discarded_s": 0.0813}   # a file from before
    assert steady_start_s(rec, 0.0236) == pytest.approx(0.0925 - 0.0813 - 0.00236)   # the rename
    rec.header = {"steady_from_s": 0.0925, "transient_discarded_s": 0.0}      # transient kept
    assert steady_start_s(rec, 0.0236) == pytest.approx(0.0925 - 0.00236)


def test_stack_windows_and_band_known_values():
    signal = np.arange(100.0)
    w = stack_windows(lambda a, b: signal[a:b], [0, 10, 20], 4)
    assert w.tolist() == [[0, 1, 2, 3], [10, 11, 12, 13], [20, 21, 22, 23]]
    band = percentile_band(w, (0, 50, 100))
    assert band[1].tolist() == [10, 11, 12, 13]
    assert band[0].tolist() == [0, 1, 2, 3] and band[2].tolist() == [20, 21, 22, 23]
    w[1, 0] = np.nan
    assert percentile_band(w, (50,))[0, 0] == 10.0
    assert np.isnan(percentile_band(np.empty((0, 3)))).all()


# --- the HTML report ---------------------------------------------------------------------------------------
IMG = re.compile(r'<img\s[^>]*src="([^"]*)"')


def _images(html_text):
    return IMG.findall(html_text)


def test_report_files(report):
    names = sorted(p.name for p in report.iterdir())
    assert names == ["figures", "report.html", "report.json", "report.pdf", "table2.csv", "table2.md"]
    meta = json.loads((report / "report.json").read_text())
    assert sorted(p.name for p in (report / "figures").iterdir()) == sorted(f"{k}.png" for k in meta["figures"])
    html_images = [base64.b64decode(src.split(",", 1)[1]) for src in _images((report / "report.html").read_text())]
    assert html_images == [(report / "figures" / f"{k}.png").read_bytes() for k in meta["figures"]]
    pdf = (report / "report.pdf").read_bytes()
    assert pdf.startswith(b"%PDF")
    n_pages = len(re.findall(rb"/Type\s*/Page\b(?!s)", pdf))
    meta = json.loads((report / "report.json").read_text())
    assert n_pages >= 1 + len(meta["figures"]) + 1       # table page, figures, inputs page


def test_html_is_self_contained_with_decodable_images(report):
    from PIL import Image

    text = (report / "report.html").read_text()
    meta = json.loads((report / "report.json").read_text())
    assert meta["figures"] == ["pressures_piston", "pressures_valve", "velocity", "timeline",
                               "distributions", "cavitation"]
    srcs = _images(text)
    assert len(srcs) == len(meta["figures"]) == 6
    for src in srcs:
        assert src.startswith("data:image/png;base64,")
        img = Image.open(io.BytesIO(base64.b64decode(src.split(",", 1)[1], validate=True)))
        img.load()
        assert img.format == "PNG" and img.width > 300 and img.height > 150
    # nothing is fetched from outside the file
    assert "<script" not in text and "<link" not in text
    assert not re.search(r'(src|href)="(?!data:)', text)
    assert "url(" not in text


def test_html_content(report, inputs):
    text = (report / "report.html").read_text()
    assert 'id="synthetic-banner"' in text
    assert "+2.87 %" in text and "+5.81 %" in text and "+0.47 %" in text
    # provenance: file hashes, the source, the parameters that differ, versions
    assert file_sha256(inputs / "measured" / "summary.json") in text
    assert file_sha256(inputs / "simulated" / "simulation.h5") in text
    assert "p_return" in text and "t_end" in text
    assert '<tr class="differs"><td>p_return</td>' in text
    # the simulator's run settings are shown, not compared (the count said "0 of 87" beside a duration of 1
    # against 0.3: session 25's output audit)
    assert "2 of 4 drill parameters differ" in text
    assert "run settings (duration) are listed but not compared" in text
    assert f"drillproc {__version__}" in text
    assert "no closing strike" in text
    assert text.count("2024-01-01T00:00:00+00:00  pipeline.analysis") == 1
    assert "Cavitation summary" in text
    meta = json.loads((report / "report.json").read_text())
    assert {r["name"] for r in meta["parameters_differing"]} == {"p_return", "t_end"}
    assert meta["synthetic"] is True


def test_no_banner_when_both_inputs_are_measured_and_simulated_flag_false(tmp_path):
    make_measured(tmp_path / "m", synthetic=False)
    make_simulated(tmp_path / "s", synthetic=False)
    build_report(tmp_path / "m", tmp_path / "s", tmp_path / "r", pdf=False)
    text = (tmp_path / "r" / "report.html").read_text()
    assert "synthetic-banner" not in text
    assert not (tmp_path / "r" / "report.pdf").exists()
    assert "SYNTHETIC" not in (tmp_path / "r" / "table2.md").read_text()
    result = run_report("--measured", tmp_path / "m", "--simulated", tmp_path / "s", "-o", tmp_path / "r2", "--no-pdf")
    assert result.exit_code == 0 and "SYNTHETIC" not in result.output


def test_banner_when_only_the_recording_is_synthetic(tmp_path):
    make_measured(tmp_path / "m", synthetic=False)
    make_simulated(tmp_path / "s", synthetic=False)
    rec = make_recording(synthetic=True)
    rec.write(tmp_path / "s" / "simulation.h5", force=True)
    build_report(tmp_path / "m", tmp_path / "s", tmp_path / "r", pdf=False)
    text = (tmp_path / "r" / "report.html").read_text()
    assert "SYNTHETIC DATA — the simulated input is model output; the measured input is a field measurement." in text
    assert "not a real drill" not in text                    # the measured input is one


@pytest.mark.parametrize("measured_synthetic", [True, False])
def test_every_output_says_which_input_is_synthetic(tmp_path, monkeypatch, measured_synthetic):
    """table2.csv began with 'simulated or constructed; not a field measurement' and table2.md with
    'at least one input is simulated or constructed' whatever the inputs were: beside a field
    measurement that called the measured column synthetic too."""
    from report_cli import pdf_pages, synthetic_labels

    make_measured(tmp_path / "m", synthetic=measured_synthetic)
    make_simulated(tmp_path / "s")
    pages = pdf_pages(monkeypatch, tmp_path / "m", tmp_path / "s", tmp_path / "r")
    labels = synthetic_labels(tmp_path / "r", pages)
    assert None not in labels.values() and len(set(labels.values())) == 1, labels
    note = labels["csv"]
    assert "the simulated input is model output" in note and "," not in note
    html = (tmp_path / "r" / "report.html").read_text()
    figure_pages = [p["text"] for p in pages[2:-1]]
    if measured_synthetic:
        assert "the measured input is model-generated or constructed" in note
        assert note.endswith("neither is a field measurement")
        assert "not a real drill" in html
        assert all("neither input is a field measurement" in p for p in figure_pages)
    else:
        assert note.endswith("the measured input is a field measurement")
        assert "not a field measurement" not in note and "not a real drill" not in html
        assert all("simulated: model output; measured: a field measurement" in p for p in figure_pages)
    assert len(figure_pages) >= 5


def test_pressures_come_from_analysis_h5_or_the_analysed_source(tmp_path):
    make_measured(tmp_path / "with", pressures_in_analysis=True)
    make_simulated(tmp_path / "s")
    build_report(tmp_path / "with", tmp_path / "s", tmp_path / "r0", pdf=False)
    meta = json.loads((tmp_path / "r0" / "report.json").read_text())
    assert len(meta["inputs"]["measured"]["files"]) == 3           # the source is not needed
    make_measured(tmp_path / "m", pressures_in_analysis=False)
    build_report(tmp_path / "m", tmp_path / "s", tmp_path / "r", pdf=False)
    meta = json.loads((tmp_path / "r" / "report.json").read_text())
    assert "pressures_piston" in meta["figures"]
    assert "Measured pressures not shown" not in (tmp_path / "r" / "report.html").read_text()
    source = Path(json.loads((tmp_path / "m" / "summary.json").read_text())["source"]["file"])
    assert str(source) in {f["path"] for f in meta["inputs"]["measured"]["files"]}
    # a source that changed since the analysis is not used
    rec = make_recording(truth=False, noise=3e5, seed=9)
    rec.write(source, force=True)
    with pytest.warns(DrillprocWarning, match="has changed since the analysis"):
        build_report(tmp_path / "m", tmp_path / "s", tmp_path / "r1", pdf=False)
    assert "has changed since the analysis" in (tmp_path / "r1" / "report.html").read_text()
    # without the source the overlays still show the simulation, with a note
    Path(json.loads((tmp_path / "m" / "summary.json").read_text())["source"]["file"]).unlink()
    # (a bare log line before session 23)
    with pytest.warns(DrillprocWarning, match=r"the report leaves out the pressure overlays\.$") as caught:
        build_report(tmp_path / "m", tmp_path / "s", tmp_path / "r2", pdf=False)
    assert str(caught[0].message).startswith("measured_dir: analysis.h5 holds no P1..P4 and the analysed recording")
    text = (tmp_path / "r2" / "report.html").read_text()
    assert "Measured pressures not shown" in text
    assert len(_images(text)) == 6


def test_a_source_without_the_valve_chambers_keeps_the_piston_chambers_overlay(tmp_path):
    """An analysis needs P1 and P2 only; the report of one whose recording held no P3, P4 left out both
    pressure overlays ("lacks some of P1, P2, P3, P4"), and the demo refused such a sample (session 19)."""
    make_measured(tmp_path / "m", chambers=("P1", "P2"))
    make_simulated(tmp_path / "s")
    build_report(tmp_path / "m", tmp_path / "s", tmp_path / "r", pdf=False)
    meta = json.loads((tmp_path / "r" / "report.json").read_text())
    text = (tmp_path / "r" / "report.html").read_text()
    assert "pressures_piston" in meta["figures"] and "lacks" not in text
    assert "Measured pressures not shown: the measured recording holds none of P3, P4." in text


def test_rejection_reasons_group_by_kind():
    from pipeline.report.html import _rejections, reason_kind

    assert reason_kind("period 30.1 ms is 1.27x the median 23.6 ms") == "period … ms is …x the median … ms"
    summary = {"rejected": [{"reason": "closing strike (v = 0.8 m/s)"}, {"reason": "closing strike (v = 3.1 m/s)"},
                            {"reason": "partial cycle"}]}
    assert _rejections(summary) == "2 × closing strike (v = … m/s); 1 × partial cycle"
    assert _rejections({"rejected": []}) == "none"


# --- refusing and bad input -------------------------------------------------------------------------------
def test_refuses_existing_output(inputs, tmp_path):
    out = tmp_path / "r"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    with pytest.raises(OutputExistsError, match="already exists.*pass force=True"):     # the library's own argument
        build_report(inputs / "measured", inputs / "simulated", out, pdf=False)
    assert (out / "keep.txt").read_text() == "mine"
    with pytest.raises(UnsafeOutputError, match="holding files drillproc did not write \\(keep.txt\\)"):
        build_report(inputs / "measured", inputs / "simulated", out, force=True, pdf=False)
    (out / "report.json").write_text("{}")              # an earlier report, the user's file beside it
    with pytest.raises(UnsafeOutputError, match="holding files drillproc did not write \\(keep.txt\\)"):
        build_report(inputs / "measured", inputs / "simulated", out, force=True, pdf=False)
    (out / "keep.txt").unlink()                         # an earlier report alone: --force replaces it
    build_report(inputs / "measured", inputs / "simulated", out, force=True, pdf=False)
    assert (out / "table2.csv").is_file()


def test_cli_writes_the_report(inputs, tmp_path):
    result = run_report("--measured", inputs / "measured", "--simulated", inputs / "simulated", "-o", tmp_path / "r",
                  "--no-pdf")
    assert result.exit_code == 0, result.output
    assert "report.html" in result.output
    assert (tmp_path / "r" / "table2.csv").is_file()
    # the banner's words on the terminal too, as analyse, simulate and collect say it (session 25's audit)
    note = json.loads((tmp_path / "r" / "report.json").read_text())["synthetic_note"]
    assert note and result.output.splitlines()[-1] == f"SYNTHETIC DATA: {note}."
    again = run_report("--measured", inputs / "measured", "--simulated", inputs / "simulated", "-o", tmp_path / "r")
    assert_one_line_error(again, "already exists", "--force")


def test_cli_missing_directories(inputs, tmp_path):
    assert_one_line_error(run_report("--measured", tmp_path / "nope", "--simulated", inputs / "simulated", "-o", tmp_path / "r"),
                    r"--measured directory '.*nope' does not exist", "drillproc analyse")
    assert_one_line_error(run_report("--measured", inputs / "measured", "--simulated", tmp_path / "nope", "-o", tmp_path / "r"),
                    r"--simulated directory '.*nope' does not exist", "drillproc simulate")
    (tmp_path / "empty").mkdir()
    assert_one_line_error(run_report("--measured", tmp_path / "empty", "--simulated", inputs / "simulated", "-o", tmp_path / "r"),
                    "has no summary.json")
    (tmp_path / "file.txt").write_text("x")
    assert_one_line_error(run_report("--measured", tmp_path / "file.txt", "--simulated", inputs / "simulated",
                         "-o", tmp_path / "r"), "is a file, not a directory")
    assert not (tmp_path / "r").exists()


def test_cli_swapped_inputs(inputs, tmp_path):
    assert_one_line_error(run_report("--measured", inputs / "simulated", "--simulated", inputs / "measured", "-o", tmp_path / "r"),
                    "is a simulation summary", "swapped")


def test_cli_two_analyses_name_the_kind_with_its_article(inputs, tmp_path):
    result = run_report("--measured", inputs / "measured", "--simulated", inputs / "measured", "-o", tmp_path / "r")
    assert_one_line_error(result, r"summary\.json' is an analysis summary but --simulated needs a simulation summary",
                          "--measured instead")
    assert "is a analysis" not in result.output


def test_a_simulation_cycles_table_that_contradicts_its_summary_is_refused(inputs, tmp_path):
    sim = tmp_path / "sim"
    shutil.copytree(inputs / "simulated", sim)
    v = PAPER["simulated"][0]
    rows = ["cycle,impact_velocity_m_s,impact_energy_j,period_s"] + [
        f"{i},{v},{0.5 * 7.93 * v ** 2},{1 / 42.55}" for i in range(N_CYCLES)]
    (sim / "cycles.csv").write_text("\n".join(rows) + "\n")
    build_report(inputs / "measured", sim, tmp_path / "ok", pdf=False)             # the same run: accepted
    rows[5] = f"4,{v + 0.05},0,{1 / 42.55}"                                          # one cycle edited
    (sim / "cycles.csv").write_text("\n".join(rows) + "\n")
    assert_one_line_error(run_report("--measured", inputs / "measured", "--simulated", sim, "-o", tmp_path / "r"),
                          re.escape(str(sim / "cycles.csv")), "mean impact velocity", "10.7717 m/s",
                          "10.77 m/s", "Re-run drillproc simulate")
    (sim / "cycles.csv").write_text("\n".join(rows[:-3]) + "\n")                    # rows missing
    assert_one_line_error(run_report("--measured", inputs / "measured", "--simulated", sim, "-o", tmp_path / "r"),
                          f"holds {N_CYCLES - 3} accepted cycles but its summary.json counts {N_CYCLES}",
                          "Re-run drillproc simulate")
    assert not (tmp_path / "r").exists()


def test_cli_invalid_summaries(inputs, tmp_path):
    bad = tmp_path / "bad"
    shutil.copytree(inputs / "measured", bad)
    (bad / "summary.json").write_text('{"kind": "analysis",\n  "synthetic": tru}')
    assert_one_line_error(run_report("--measured", bad, "--simulated", inputs / "simulated", "-o", tmp_path / "r"),
                    r"not valid JSON \(line 2, column \d+")
    summary = json.loads((inputs / "measured" / "summary.json").read_text())
    del summary["impact_energy_j"]
    (bad / "summary.json").write_text(json.dumps(summary))
    assert_one_line_error(run_report("--measured", bad, "--simulated", inputs / "simulated", "-o", tmp_path / "r"),
                    "summary.json: does not match schemas/summary.schema.json", "impact_energy_j")
    summary = json.loads((inputs / "measured" / "summary.json").read_text())
    (bad / "summary.json").write_text(json.dumps(summary))
    (bad / "analysis.h5").unlink()
    assert_one_line_error(run_report("--measured", bad, "--simulated", inputs / "simulated", "-o", tmp_path / "r"),
                    "has no analysis.h5", "drillproc analyse")
    (bad / "analysis.h5").write_text("not hdf5")
    assert_one_line_error(run_report("--measured", bad, "--simulated", inputs / "simulated", "-o", tmp_path / "r"),
                    "analysis.h5")
    assert not (tmp_path / "r").exists()


def test_load_results_error_type(tmp_path):
    from pipeline.report.inputs import load_results

    with pytest.raises(FormatError, match="does not exist"):
        load_results(tmp_path / "missing", "analysis")


# --- rendering in a real browser -----------------------------------------------------------------------------
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--disable-dev-shm-usage", "--virtual-time-budget=15000"]
CHECK_SCRIPT = """<script>
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0 && i.naturalHeight > 0; });
  var el = document.createElement('pre');
  el.id = 'image-check';
  el.textContent = 'IMAGES-DECODED ' + ok.length + '/' + imgs.length;
  document.body.appendChild(el);
});
</script>"""


def chromium_binary():
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        path = shutil.which(name)
        if path:
            return path
    return None


def test_report_renders_in_headless_chromium(report, tmp_path):
    browser = chromium_binary()
    if browser is None:
        pytest.skip("Chromium is not installed (Debian package 'chromium'; .ci/run installs it with apt-get "
                    "where apt is available), so the browser render check cannot run here.")
    page = tmp_path / "check.html"
    page.write_text((report / "report.html").read_text().replace("</body>", CHECK_SCRIPT + "</body>"))
    profile = tmp_path / "profile"
    profile.mkdir()
    proc = subprocess.run([browser, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "--dump-dom", page.as_uri()],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    match = re.search(r"IMAGES-DECODED (\d+)/(\d+)", proc.stdout)
    assert match, f"the check script did not run; chromium stderr: {proc.stderr[-2000:]}"
    n_ok, n_all = int(match.group(1)), int(match.group(2))
    assert n_all == 6
    assert n_ok == n_all
    assert "synthetic-banner" in proc.stdout


def test_clipped_measured_channel_is_noted_in_the_report(tmp_path):
    make_measured(tmp_path / "measured")
    make_simulated(tmp_path / "simulated")
    path = tmp_path / "measured" / "summary.json"
    summary = json.loads(path.read_text())
    summary["clipping"] = {"min_run_samples": 8, "channels": {
        "P2": {"rail_pa": 25e6, "total_ms": 40.56, "cycles_affected": 50, "cycles": 50}}}
    validate(summary, "summary", what="clipped")
    path.write_text(json.dumps(summary))
    build_report(tmp_path / "measured", tmp_path / "simulated", tmp_path / "r")
    html = (tmp_path / "r" / "report.html").read_text()
    assert "Measured P2 is held at 25.000 MPa, its maximum, in 50 of 50 cycles" in html
    assert "measured column is biased" in html


def test_unclipped_measurement_has_no_clipping_note(report):
    assert "is held at" not in (report / "report.html").read_text()


def test_missing_or_foreign_cycles_table(inputs, tmp_path):
    bad = tmp_path / "m"
    shutil.copytree(inputs / "measured", bad)
    (bad / "cycles.csv").write_text("garbage,,,\n1,2,3,4\n")
    assert_one_line_error(run_report("--measured", bad, "--simulated", inputs / "simulated", "-o", tmp_path / "r"),
                    "cycles.csv", "impact_velocity_m_s")
    assert not (tmp_path / "r").exists()
    (bad / "cycles.csv").unlink()
    with pytest.warns(DrillprocWarning, match="cycles.csv' is missing"):
        build_report(bad, inputs / "simulated", tmp_path / "r2", pdf=False)
    assert (tmp_path / "r2" / "report.html").is_file()


def test_the_systematic_uncertainty_is_set_beside_the_error(tmp_path, monkeypatch):
    # Table 2's CI is the cycles' scatter; a reviewer needs the velocity's combined uncertainty too
    from report_cli import pdf_pages

    summary = make_measured(tmp_path / "measured")
    make_simulated(tmp_path / "simulated")
    summary["uncertainty"] = {"combined_std_m_s": 0.2}
    (tmp_path / "measured" / "summary.json").write_text(json.dumps(summary))
    pages = pdf_pages(monkeypatch, tmp_path / "measured", tmp_path / "simulated", tmp_path / "out")
    (vm, _, _), (vs, _, _) = PAPER["measured"], PAPER["simulated"]
    ci = summary["impact_velocity_m_s"]["ci95"]
    note = (f"Systematic: the combined standard uncertainty of the measured impact velocity from the drill "
            f"parameters and sensors (Sensitivity, each tolerance taken as one standard uncertainty) is 0.200 m/s "
            f"({100 * 0.2 / vm:.1f} %) (the CI's half-width: {(ci[1] - ci[0]) / 2:.3f} m/s); the simulated velocity "
            f"differs from the measured one by {abs(vs - vm):.3f} m/s, {abs(vs - vm) / 0.2:.2f} times that "
            "uncertainty: within the expanded uncertainty at k = 2 (about 95 %). The impact energy's relative "
            f"uncertainty from the same terms is about twice the velocity's ({200 * 0.2 / vm:.1f} %); the simulated "
            "model's own parameters are taken as exact.")
    assert f"{abs(vs - vm) / 0.2:.2f}" == "1.50"                      # (10.77 - 10.47) / 0.2
    from pipeline.report.table2 import systematic_note

    far = {**summary, "uncertainty": {"combined_std_m_s": 0.1}}               # 3.0 times: beyond
    assert "3.00 times that uncertainty: beyond the expanded uncertainty at k = 2" in systematic_note(
        far, json.loads((tmp_path / "simulated" / "summary.json").read_text()))
    out = tmp_path / "out"
    assert note in (out / "table2.md").read_text()
    assert html.escape(note) in (out / "report.html").read_text()
    assert json.loads((out / "report.json").read_text())["systematic_note"] == note
    # an analysis that gives the energy's own combined uncertainty is quoted (the note said "twice the
    # velocity's", 3.9 % on the bundled sample, whose energy's is 3.6 %: the mass term nearly cancels; session 25)
    own = {**summary, "uncertainty": {"combined_std_m_s": 0.2, "combined_std_energy_j": 15.5}}
    e = summary["impact_energy_j"]["mean"]
    assert (f"The impact energy's combined standard uncertainty from the same terms is 15.5 J ({100 * 15.5 / e:.1f} %, "
            "less than twice the velocity's relative one") in systematic_note(
        own, json.loads((tmp_path / "simulated" / "summary.json").read_text()))
    assert note in " ".join(pages[0]["text"].split())
    # without a combined uncertainty in the summary nothing is claimed
    del summary["uncertainty"]
    (tmp_path / "measured" / "summary.json").write_text(json.dumps(summary))
    build_report(tmp_path / "measured", tmp_path / "simulated", tmp_path / "out2", pdf=False)
    assert "Systematic" not in (tmp_path / "out2" / "table2.md").read_text()
    assert json.loads((tmp_path / "out2" / "report.json").read_text())["systematic_note"] == ""


def test_power_is_shown_to_the_watt_its_interval_supports():
    # "18443.3 W" beside a 95 % half-width of 76 W (session 18's review)
    from pipeline.report.table2 import fmt, row_decimals

    assert row_decimals("W", (18367.0, 18519.0)) == 0
    assert fmt(18443.31, "W", row_decimals("W", (18367.0, 18519.0))).replace(",", "").startswith("18443")
    assert "." not in fmt(18443.31, "W", row_decimals("W", (18367.0, 18519.0)))
    assert row_decimals("W", (18443.0, 18444.0)) == 2                  # a narrow interval still adds them (±0.5 W)


def test_figure_titles_say_what_they_show(report):
    # "Per-cycle distributions of the measurement" over the simulation's cycles too; "the reconstructed
    # piston velocity as recorded" (session 18's review)
    html = (report / "report.html").read_text()
    assert "Per-cycle distributions of the measurement, with the simulation&#x27;s cycles" in html
    assert "pressures as recorded and the piston velocity reconstructed from them" in html
    assert "velocity as recorded" not in html
    assert "simulated: the model&#x27;s chamber at the floor itself" in html     # the cavitation bars' definitions


def test_other_quantities_carry_their_error_rate(report, inputs):
    # the demo's rebound velocity, +11 % simulated against measured, stood without an error rate (session 18's review)
    from pipeline.report.html import other_error_rate
    from pipeline.stats import stat_mean

    m, s = (json.loads((inputs / d / "summary.json").read_text()) for d in ("measured", "simulated"))
    key = "rebound_velocity_m_s"
    assert key in m and key in s
    expected = (stat_mean(s[key]) - stat_mean(m[key])) / stat_mean(m[key]) * 100
    text = other_error_rate(key, [("measured", m), ("simulated", s)])
    digits = f"{expected:+.2f}"
    assert text == ("0.00" if digits in ("+0.00", "-0.00") else digits) + " %"
    html_text = (report / "report.html").read_text()
    table = html_text[html_text.index("<h3>Other per-cycle quantities"):]
    table = table[:table.index("</table>")]
    assert "<th>error rate</th>" in table and text in table
    assert other_error_rate(key, [("measured", m)]) == "–"


def test_error_rate_that_rounds_to_zero_has_no_sign():
    # "-0.00 %" in table2.md and the HTML claimed a direction the digits do not show (session 25's output audit)
    from pipeline.report.table2 import fmt_pct

    assert fmt_pct(-0.004) == "0.00 %" and fmt_pct(0.0049) == "0.00 %" and fmt_pct(-0.0) == "0.00 %"
    assert fmt_pct(-0.006) == "-0.01 %" and fmt_pct(2.871) == "+2.87 %"
    assert fmt_pct(None) == "–" and fmt_pct(float("nan")) == "–"


@pytest.mark.parametrize("key, field, value", [("impact_velocity_m_s", "mean", None),
                                               ("impact_velocity_m_s", "mean", float("nan")),
                                               ("impact_energy_j", "mean", None),
                                               ("impact_frequency_hz", None, float("inf"))])
def test_a_summary_whose_figures_are_not_numbers_is_refused(tmp_path, key, field, value):
    # a hand-edited "mean": null went into Table 2 as an empty cell, and collect printed "v nan m/s", both
    # with exit 0 (session 25's bad-input audit)
    from pipeline.campaign import collect

    make_measured(tmp_path / "m")
    make_simulated(tmp_path / "s")
    path = tmp_path / "m" / "summary.json"
    summary = json.loads(path.read_text())
    if field:
        summary[key][field] = value
    else:
        summary[key] = value
    path.write_text(json.dumps(summary))
    name = f"{key}.{field}" if field else key
    shown = "null" if value is None else "NaN" if value != value else "Infinity"
    said = rf"'.*summary\.json': {re.escape(name)} is {re.escape(shown)} although the summary counts \d+ cycles"
    with pytest.raises(FormatError, match=said):
        build_report(tmp_path / "m", tmp_path / "s", tmp_path / "r", pdf=False)
    with pytest.raises(FormatError, match=said):
        collect([tmp_path / "m"])
    assert not (tmp_path / "r").exists()
