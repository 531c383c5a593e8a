"""drillproc report without --simulated: the measurement report of a test campaign with no simulation."""

from __future__ import annotations

import csv
import json
import re
import shutil
from html import escape
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from pipeline import read
from pipeline._resources import validate
from pipeline.analysis import analyse
from pipeline.cli import main
from pipeline.recording import file_sha256
from pipeline.report import MEASUREMENT_REPORT_FILES, build_report

from test_report import make_measured, make_simulated
from report_cli import assert_one_line_error, pdf_pages, run_report, synthetic_labels

FIGURES = ["pressures_piston", "pressures_valve", "velocity", "timeline", "distributions", "cavitation"]
#: words of a comparison with a simulation that a measurement report must not use
FORBIDDEN = re.compile(r"simulat|error rate|table 2", re.IGNORECASE)


# --- inputs --------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def analysed(tmp_path_factory, constructed, params):
    """A real ``drillproc analyse`` output of a constructed (synthetic) recording, with the sensitivity."""
    root = tmp_path_factory.mktemp("measured_inputs")
    constructed.recording.write(root / "rec.h5")
    rec = read(root / "rec.h5")
    try:
        res = analyse(rec, params, sensitivity=True)
    finally:
        rec.close()
    assert res.summary["source"]["file"] == str(root / "rec.h5")
    assert "combined_std_m_s" in res.summary["uncertainty"]
    res.write(root / "analysis", figures=False)
    return root / "analysis"


@pytest.fixture(scope="module")
def report(analysed, tmp_path_factory):
    out = tmp_path_factory.mktemp("measured_report") / "report"
    result = CliRunner().invoke(main, ["report", "--measured", str(analysed), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert f"results: {out / 'results.csv'}" in result.output
    return out


def _annotated(directory: Path, **extra) -> dict:
    """Add ``extra`` keys to a measured summary.json, validated."""
    path = directory / "summary.json"
    summary = {**json.loads(path.read_text()), **extra}
    validate(summary, "summary", what=str(path))
    path.write_text(json.dumps(summary))
    return summary


def _pdf_pages(monkeypatch, measured_dir, out) -> list[str]:
    return [page["text"] for page in pdf_pages(monkeypatch, measured_dir, None, out)]


def _read_results(path: Path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(line for line in fh if not line.startswith("#")))


# --- the files ----------------------------------------------------------------------------------------
def test_cli_without_simulated_writes_the_measurement_report_files(report):
    names = sorted(p.name for p in report.iterdir())
    assert names == sorted(MEASUREMENT_REPORT_FILES)
    assert not list(report.glob("table2*"))
    meta = json.loads((report / "report.json").read_text())
    assert meta["kind"] == "measurement_report"
    assert meta["figures"] == FIGURES
    assert sorted(p.name for p in (report / "figures").iterdir()) == sorted(f"{k}.png" for k in FIGURES)
    pdf = (report / "report.pdf").read_bytes()
    assert pdf.startswith(b"%PDF")
    n_pages = len(re.findall(rb"/Type\s*/Page\b(?!s)", pdf))
    assert n_pages >= 1 + 1 + len(FIGURES) + 1       # results table, results text, figures, inputs


def test_results_table_holds_the_summary_values(report, analysed):
    summary = json.loads((analysed / "summary.json").read_text())
    cycles = pd.read_csv(analysed / "cycles.csv", comment="#")
    rows = {r["quantity"]: r for r in _read_results(report / "results.csv")}
    assert list(rows) == ["impact_velocity", "impact_energy", "impact_frequency", "impact_power",
                          "rebound_velocity"]
    assert [rows[q]["unit"] for q in rows] == ["m/s", "J", "Hz", "W", "m/s"]
    for quantity, key, column in (("impact_velocity", "impact_velocity_m_s", "impact_velocity_m_s"),
                                  ("impact_energy", "impact_energy_j", "impact_energy_j"),
                                  ("rebound_velocity", "rebound_velocity_m_s", "rebound_velocity_m_s")):
        stat, row = summary[key], rows[quantity]
        assert float(row["mean"]) == pytest.approx(stat["mean"], rel=1e-9)
        assert (float(row["ci95_low"]), float(row["ci95_high"])) == pytest.approx(tuple(stat["ci95"]), rel=1e-9)
        assert int(row["n"]) == stat["n"] == summary["n_cycles"]
        assert float(row["n_effective"]) == pytest.approx(stat["n_effective"], rel=1e-9)
        accepted = cycles[column].to_numpy(dtype=float)      # analyse lists the accepted cycles only
        assert accepted.size == summary["n_cycles"]
        lo, hi = np.percentile(accepted, [2.5, 97.5])
        assert (float(row["cycles95_low"]), float(row["cycles95_high"])) == pytest.approx((lo, hi), rel=1e-9)
    # the impact frequency is 1 / mean period: its interval and counts are the period's
    row, period = rows["impact_frequency"], summary["period_s"]
    assert float(row["mean"]) == pytest.approx(summary["impact_frequency_hz"], rel=1e-9)
    assert (float(row["ci95_low"]), float(row["ci95_high"])) == pytest.approx(
        tuple(summary["impact_frequency_ci95_hz"]), rel=1e-9)
    assert (float(row["ci95_low"]), float(row["ci95_high"])) == pytest.approx(
        (1 / period["ci95"][1], 1 / period["ci95"][0]), rel=1e-9)
    assert int(row["n"]) == period["n"] and float(row["n_effective"]) == pytest.approx(period["n_effective"])
    row = rows["impact_power"]
    assert float(row["mean"]) == pytest.approx(summary["impact_power_w"], rel=1e-9)
    assert (float(row["ci95_low"]), float(row["ci95_high"])) == pytest.approx(tuple(summary["impact_power_ci95_w"]),
                                                                            rel=1e-9)
    assert row["n_effective"] == ""                                       # not recorded
    # the range of the per-cycle power (energy / period), whose mean's interval the CI is (it was left out)
    lo, hi = np.percentile(cycles["impact_power_w"].to_numpy(dtype=float), [2.5, 97.5])
    assert (float(row["cycles95_low"]), float(row["cycles95_high"])) == pytest.approx((lo, hi), rel=1e-9)
    # the parameter uncertainty of the impact velocity, energy and power, the frequency's standard error
    # (the energy's and power's were "–": session 25), none for the rebound velocity
    for quantity, key in (("impact_velocity", "combined_std_m_s"), ("impact_energy", "combined_std_energy_j"),
                          ("impact_power", "combined_std_power_w"), ("impact_frequency", "combined_std_frequency_hz")):
        assert float(rows[quantity]["combined_std_uncertainty"]) == pytest.approx(summary["uncertainty"][key],
                                                                                rel=1e-9)
    assert rows["rebound_velocity"]["combined_std_uncertainty"] == ""
    # report.json holds the same rows
    meta = {r["quantity"]: r for r in json.loads((report / "report.json").read_text())["results"]}
    assert meta["impact_velocity"]["ci95"] == pytest.approx(summary["impact_velocity_m_s"]["ci95"], rel=1e-12)
    assert meta["impact_power"]["n_effective"] is None
    # and results.md the rounded ones
    md = (report / "results.md").read_text()
    v = summary["impact_velocity_m_s"]
    from pipeline.report.table2 import row_decimals

    d = row_decimals("m/s", v["ci95"])          # the CI's half-width to two significant digits
    assert (f"| impact velocity | m/s | {v['mean']:.{d}f} | [{v['ci95'][0]:.{d}f}, {v['ci95'][1]:.{d}f}] |" in md)
    assert f"± {summary['uncertainty']['combined_std_m_s']:.3f} |" in md


def test_results_carry_the_effective_number_of_cycles_of_correlated_cycles(tmp_path):
    """n_effective < n where successive cycles correlate: the table shows the summary's, not n."""
    make_measured(tmp_path / "m")
    summary = json.loads((tmp_path / "m" / "summary.json").read_text())
    velocity = {**summary["impact_velocity_m_s"], "lag1_autocorrelation": 0.27, "n_effective": 17.3}
    period = {**summary["period_s"], "n_effective": 21.5}
    _annotated(tmp_path / "m", impact_velocity_m_s=velocity, period_s=period)
    build_report(tmp_path / "m", None, tmp_path / "r", pdf=False)
    rows = {r["quantity"]: r for r in _read_results(tmp_path / "r" / "results.csv")}
    assert (rows["impact_velocity"]["n"], rows["impact_velocity"]["n_effective"]) == ("30", "17.3")
    assert rows["impact_frequency"]["n_effective"] == "21.5"
    assert rows["impact_energy"]["n_effective"] == ""            # this summary's energy stat has none
    assert rows["impact_velocity"]["combined_std_uncertainty"] == ""        # no sensitivity in this summary
    assert "| 30 | 17.3 | – |" in (tmp_path / "r" / "results.md").read_text()


def _table_rows(text: str, label: str) -> int:
    """How many table rows or text lines of ``text`` start with ``label`` (HTML cells or PDF lines)."""
    return (text.count(f"<td>{label}</td>")
            + sum(1 for line in text.splitlines() if line.strip().startswith(label)))


def test_the_rebound_velocity_is_shown_once(report, analysed, tmp_path, monkeypatch):
    """The rebound velocity stood in the results table and again under 'Other per-cycle quantities'
    (HTML, and the PDF's results page), two values of one quantity in two formats."""
    html = (report / "report.html").read_text()
    assert _table_rows(html, "rebound velocity") == 1
    assert "<td>period</td>" in html                 # the other quantities are still there
    assert _table_rows((report / "results.md").read_text(), "| rebound velocity |") == 1
    assert [r["quantity"] for r in _read_results(report / "results.csv")].count("rebound_velocity") == 1
    pages = _pdf_pages(monkeypatch, analysed, tmp_path / "r")
    text_pages = "\n".join(pages[:2] + pages[-1:])   # the first page, the results page, the inputs page
    assert _table_rows(text_pages, "rebound velocity") == 1
    assert _table_rows(text_pages, "period") == 1


def test_the_comparison_shows_the_rebound_velocity_once(tmp_path, monkeypatch):
    """Table 2 has no rebound velocity: the comparison lists it once, under the other quantities."""
    make_measured(tmp_path / "m")
    make_simulated(tmp_path / "s")
    pages = [p["text"] for p in pdf_pages(monkeypatch, tmp_path / "m", tmp_path / "s", tmp_path / "r")]
    assert _table_rows((tmp_path / "r" / "report.html").read_text(), "rebound velocity") == 1
    assert _table_rows("\n".join(pages[:2] + pages[-1:]), "rebound velocity") == 1


# --- nothing of a comparison ------------------------------------------------------------------------------
def test_nothing_speaks_of_a_simulation_table2_or_error_rates(report, analysed, tmp_path, monkeypatch):
    html = (report / "report.html").read_text()
    for name in ("report.html", "report.json", "results.md"):
        text = (report / name).read_text()
        assert not FORBIDDEN.search(text), (name, FORBIDDEN.search(text))
    assert "<title>drillproc measurement report" in html
    assert "<h1>Percussion performance: measurement report</h1>" in html
    pages = _pdf_pages(monkeypatch, analysed, tmp_path / "r")
    text = "\n".join(pages)
    assert not FORBIDDEN.search(text), FORBIDDEN.search(text)
    assert "Percussion performance: measurement report" in pages[0]
    assert rb"/Title (drillproc measurement report \(SYNTHETIC DATA\))" in (report / "report.pdf").read_bytes()


def test_synthetic_input_is_labelled_everywhere(report, analysed, tmp_path, monkeypatch):
    html = (report / "report.html").read_text()
    assert 'id="synthetic-banner"' in html and "SYNTHETIC DATA — the measured input is" in html
    assert (report / "results.csv").read_text().startswith("# SYNTHETIC DATA: the measured input is ")
    assert (report / "results.md").read_text().startswith("**SYNTHETIC DATA**")
    assert json.loads((report / "report.json").read_text())["synthetic"] is True
    pages = _pdf_pages(monkeypatch, analysed, tmp_path / "r")
    assert len(pages) >= 2 + len(FIGURES) + 1
    assert all("SYNTHETIC DATA" in page for page in pages)     # text pages and every figure


def test_every_output_says_the_same_of_the_synthetic_input(analysed, tmp_path, monkeypatch):
    """results.csv began with the comment line every drillproc CSV shares, 'simulated or constructed;
    not a field measurement', in a report that has no simulation, while its Markdown, HTML and PDF
    said 'the measured input is model-generated or constructed'; report.json said only true."""
    labels = synthetic_labels(tmp_path / "r", pdf_pages(monkeypatch, analysed, None, tmp_path / "r"))
    assert None not in labels.values() and len(set(labels.values())) == 1, labels
    note = labels["csv"]
    assert note.startswith("the measured input is ") and note.endswith("not a field measurement")
    assert not FORBIDDEN.search(note), note                  # a measurement report names no simulation
    assert "," not in note                                   # one cell of the CSV's first row


def test_measured_input_carries_no_synthetic_label(tmp_path, monkeypatch):
    make_measured(tmp_path / "m", synthetic=False)
    pages = _pdf_pages(monkeypatch, tmp_path / "m", tmp_path / "r")
    assert pages and not any("SYNTHETIC" in page for page in pages)
    for name in ("report.html", "results.csv", "results.md"):
        assert "SYNTHETIC" not in (tmp_path / "r" / name).read_text(), name
    text = (tmp_path / "r" / "results.csv").read_text()        # (its notes first: # NOTE: lines)
    assert [line for line in text.splitlines() if not line.startswith("# NOTE: ")][0].startswith("quantity,unit,mean,")
    assert json.loads((tmp_path / "r" / "report.json").read_text())["synthetic"] is False
    assert not FORBIDDEN.search((tmp_path / "r" / "report.html").read_text())


# --- warnings, provenance, cavitation, clipping ------------------------------------------------------------------
def test_warnings_provenance_cavitation_and_clipping(tmp_path):
    make_measured(tmp_path / "m")
    warning = "rec.h5: P2 reads -0.360 MPa where it sits at its floor <below vacuum>"
    _annotated(tmp_path / "m", warnings=[warning],
               clipping={"min_run_samples": 8, "channels": {
                   "P1": {"rail_pa": 25e6, "total_ms": 40.56, "cycles_affected": 5, "cycles": 30}}},
               window={"start_s": 0.1, "stop_s": 0.6, "start_sample": 2000, "stop_sample": 12000,
                       "recording_duration_s": 0.8},
               uncertainty={"impact_velocity_sensitivity": [
                   {"parameter": "m_p", "perturbation": "±1 % (piston mass)", "delta_impact_velocity_m_s": -0.103,
                    "delta_impact_velocity_pct": -0.98}], "combined_std_m_s": 0.2066})
    build_report(tmp_path / "m", None, tmp_path / "r", pdf=False)
    html = (tmp_path / "r" / "report.html").read_text()
    assert not FORBIDDEN.search(html)
    # the warnings, above the results
    assert escape(warning) in html
    assert html.index('id="warnings"') < html.index("<h2>Measured percussion performance</h2>")
    assert "Measured P1 is held at 25.000 MPa, its maximum, in 5 of 30 cycles" in html
    assert "measured velocities and energies are biased" in html
    meta = json.loads((tmp_path / "r" / "report.json").read_text())
    assert meta["warnings"]["analysis"] == [warning]
    assert any("held at 25.000 MPa" in n for n in meta["warnings"]["report"])
    # provenance: files and hashes, the source, the window, parameters with units, history
    source = Path(json.loads((tmp_path / "m" / "summary.json").read_text())["source"]["file"])
    assert file_sha256(tmp_path / "m" / "summary.json") in html
    assert file_sha256(source) in html and str(source) in html
    assert "analysed window: 0.1 to 0.6 s of the recording (0.8 s long)" in html
    assert re.search(r"<td>m_p</td><td>kg</td><td class=\"num\">7\.93</td>", html)
    assert "2024-01-01T00:00:00+00:00  pipeline.analysis" in html
    assert meta["inputs"]["measured"]["window"]["start_s"] == 0.1
    assert {"name": "m_p", "unit": "kg", "value": 7.93} in meta["parameters"]
    # cavitation and the sensitivity
    assert "<h2>Cavitation summary</h2>" in html and "<th>measured [ms per cycle]</th>" in html
    assert "0.4000 ± 0.1 (n = 30)" in html
    assert "of the mean, in quadrature): 0.207 m/s" in html
    assert "1 × no closing strike" in html


def test_pressure_overlays_left_out_without_the_source_recording(tmp_path):
    make_measured(tmp_path / "m")
    Path(json.loads((tmp_path / "m" / "summary.json").read_text())["source"]["file"]).unlink()
    from pipeline.errors import DrillprocWarning

    with pytest.warns(DrillprocWarning, match="is not available: the report leaves out the pressure overlays"):
        build_report(tmp_path / "m", None, tmp_path / "r", pdf=False)
    meta = json.loads((tmp_path / "r" / "report.json").read_text())
    assert "pressures_piston" not in meta["figures"] and "velocity" in meta["figures"]
    notes = meta["warnings"]["report"]
    for title in ("Piston chambers: measured pressures", "Valve chambers: measured pressures"):
        assert any(n.startswith(f"Figure left out: {title}") and "no measured pressures (analysis.h5 holds no P1..P4"
                   in n and "is not available" in n for n in notes), notes


def test_every_figure_left_out_is_named_with_its_reason(tmp_path, monkeypatch):
    """No strike-aligned window fits (here: the one cycle of analysis.h5 opens 2.5 ms into the
    recording, less than 0.2 periods): Figures 7a, 7b and 8 were dropped from the measurement
    report without a word (as ``drillproc analyse --stop 0.05`` of the sample did)."""
    make_measured(tmp_path / "an")
    rec = read(tmp_path / "an" / "analysis.h5").to_memory()
    rec.events = {"strikes": np.array([50, 50 + 472])}
    rec.write(tmp_path / "an" / "analysis.h5", force=True)
    pages = _pdf_pages(monkeypatch, tmp_path / "an", tmp_path / "r")
    meta = json.loads((tmp_path / "r" / "report.json").read_text())
    drawn = set(meta["figures"])
    left_out = [f for f in FIGURES if f not in drawn]
    assert left_out == ["pressures_piston", "pressures_valve", "velocity"]
    notes = [n for n in meta["warnings"]["report"] if n.startswith("Figure left out: ")]
    assert len(notes) == len(left_out)
    for note, title in zip(notes, ("Piston chambers", "Valve chambers", "Piston velocity")):
        assert note.startswith(f"Figure left out: {title}")
        assert "around the one strike that opens an accepted cycle (t = 0.0025 s) does not fit" in note
    html = (tmp_path / "r" / "report.html").read_text()
    pdf_text = re.sub(r"\s+", " ", "\n".join(pages))
    for note in notes:
        assert escape(note, quote=True) in html
        assert note in pdf_text


# --- output safety and bad input ---------------------------------------------------------------------------
def test_existing_output_is_refused_and_force_replaces_it(tmp_path):
    make_measured(tmp_path / "m")
    out = tmp_path / "r"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    assert_one_line_error(run_report("--measured", tmp_path / "m", "-o", out, "--no-pdf"), "already exists", "--force")
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]
    # --force replaces only a drillproc output: it deleted a directory of the user's own files (session 19)
    assert_one_line_error(run_report("--measured", tmp_path / "m", "-o", out, "--no-pdf", "--force"),
                          r"holding files drillproc did not write \(keep\.txt\)", "--force replaces only")
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]
    (out / "report.json").write_text("{}")             # an earlier report, still with the user's file beside it
    assert_one_line_error(run_report("--measured", tmp_path / "m", "-o", out, "--no-pdf", "--force"),
                          r"holding files drillproc did not write \(keep\.txt\)")
    (out / "keep.txt").unlink()
    result = run_report("--measured", tmp_path / "m", "-o", out, "--no-pdf", "--force")
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir()) == sorted(set(MEASUREMENT_REPORT_FILES) - {"report.pdf"})
    assert not any(p.name.startswith(".r.") for p in tmp_path.iterdir())     # no temporary left behind


def test_bad_measured_inputs_are_one_line_errors(tmp_path):
    make_simulated(tmp_path / "sim")
    make_measured(tmp_path / "m")
    out = tmp_path / "r"
    # a simulation directory given as the measurement: the wrong input, not swapped options
    result = run_report("--measured", tmp_path / "sim", "-o", out)
    assert_one_line_error(result, r"'.*sim/summary\.json' is a simulation summary", "--measured needs the analysis summary",
                    "drillproc analyse", "--simulated")
    assert "swapped" not in result.output
    # a directory that drillproc analyse did not write (here: one holding a recording)
    (tmp_path / "recordings").mkdir()
    shutil.copy(tmp_path / "m_source.h5", tmp_path / "recordings" / "rec.h5")
    assert_one_line_error(run_report("--measured", tmp_path / "recordings", "-o", out),
                    r"--measured directory '.*recordings' has no summary\.json", "drillproc analyse")
    assert_one_line_error(run_report("--measured", tmp_path / "recordings" / "rec.h5", "-o", out),
                    "is a file, not a directory", "drillproc analyse")
    assert_one_line_error(run_report("--measured", tmp_path / "nope", "-o", out), "does not exist", "drillproc analyse")
    # an analysis directory that lost its analysis.h5
    (tmp_path / "m" / "analysis.h5").unlink()
    assert_one_line_error(run_report("--measured", tmp_path / "m", "-o", out), "has no analysis.h5", "drillproc analyse")
    assert not out.exists()


def test_a_cycles_table_that_contradicts_the_summary_is_refused(analysed, tmp_path):
    """A truncated cycles.csv (cut mid-line) gave the 95 %-of-cycles ranges of its few rows, silently."""
    text = (analysed / "cycles.csv").read_bytes()
    summary = json.loads((analysed / "summary.json").read_text())
    bad = tmp_path / "an_badcsv"
    shutil.copytree(analysed, bad)
    (bad / "cycles.csv").write_bytes(text[:len(text) * 2 // 3])           # cut mid-line
    n_rows = len(pd.read_csv(bad / "cycles.csv", comment="#"))
    assert 0 < n_rows < summary["n_cycles"]
    assert_one_line_error(run_report("--measured", bad, "-o", tmp_path / "r", "--no-pdf"),
                          re.escape(f"'{bad / 'cycles.csv'}' holds {n_rows} accepted cycles but its summary.json "
                                    f"counts {summary['n_cycles']}"), "Re-run drillproc analyse")
    # every row there, one velocity changed by 0.1 %: the table is not this summary's
    cycles = pd.read_csv(analysed / "cycles.csv", comment="#")
    cycles.loc[2, "impact_velocity_m_s"] *= 1.001
    (bad / "cycles.csv").write_text(cycles.to_csv(index=False))
    assert_one_line_error(run_report("--measured", bad, "-o", tmp_path / "r", "--no-pdf"),
                          re.escape(str(bad / "cycles.csv")), "mean impact velocity of its "
                          f"{summary['n_cycles']} accepted cycles", "Re-run drillproc analyse")
    assert not (tmp_path / "r").exists()
    # the table as drillproc analyse wrote it (9 significant digits) passes
    result = run_report("--measured", analysed, "-o", tmp_path / "ok", "--no-pdf")
    assert result.exit_code == 0, result.output


def test_force_never_replaces_the_directory_of_the_analysed_recording(tmp_path):
    """The report reads the recording summary.json names (pressure overlays): -o on its directory
    with --force would delete the measurement itself."""
    make_measured(tmp_path / "m")
    raw = tmp_path / "raw"
    raw.mkdir()
    source = raw / "rec.h5"
    shutil.move(tmp_path / "m_source.h5", source)
    summary = json.loads((tmp_path / "m" / "summary.json").read_text())
    _annotated(tmp_path / "m", source={**summary["source"], "file": str(source)})
    digest = file_sha256(source)
    for args in (["--measured", tmp_path / "m"], ["--measured", tmp_path / "m", "--no-pdf"]):
        assert_one_line_error(run_report(*args, "-o", raw, "--force"), "Refusing to write the output",
                              re.escape(str(source)), "Choose another output path")
    assert source.is_file() and file_sha256(source) == digest
    assert sorted(p.name for p in raw.iterdir()) == ["rec.h5"]


def test_a_refused_cycles_table_leaves_no_recording_open(analysed, tmp_path):
    """The table was checked after analysis.h5 had been opened, and the refusal never closed it."""
    import h5py

    from pipeline.errors import FormatError
    from pipeline.report.inputs import load_results

    bad = tmp_path / "an_cut"
    shutil.copytree(analysed, bad)
    text = (bad / "cycles.csv").read_bytes()
    (bad / "cycles.csv").write_bytes(text[:len(text) // 2])
    before = len(h5py.h5f.get_obj_ids(types=h5py.h5f.OBJ_FILE))
    with pytest.raises(FormatError, match="accepted cycles? but its summary.json counts") as err:
        load_results(bad, "analysis", alone=True)
    # while the caller holds the error (its traceback holds load_results' frame), no file stays open
    assert err.value.__traceback__ is not None
    assert len(h5py.h5f.get_obj_ids(types=h5py.h5f.OBJ_FILE)) == before


def test_combined_uncertainties_are_shown_to_two_significant_digits():
    # the energy's and power's (session 25) in their own units; the velocity's three decimals as before
    from pipeline.report.results import fmt_uncertainty

    assert fmt_uncertainty(0.20674, "m/s") == "± 0.207"
    assert fmt_uncertainty(15.468, "J") == "± 15" and fmt_uncertainty(655.83, "W") == "± 656"
    assert fmt_uncertainty(0.015999, "Hz") == "± 0.016" and fmt_uncertainty(None, "J") == "–"
