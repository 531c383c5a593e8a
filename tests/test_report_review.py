"""What a design review needs from drillproc's outputs (session-8 audit of the reports, CLI lines and tables).

Each test reproduces a defect found by reading the demo's, an analysis's and a simulation's outputs
as a reviewer would, and fails on the code before the fix.
"""

from __future__ import annotations

import html as html_mod
import json
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import pipeline
from pipeline._resources import validate
from pipeline.analysis import analyse
from pipeline.cli import main
from pipeline.report import build_report

from report_cli import pdf_pages
from test_report import N_CYCLES, make_measured, make_simulated


def _text(path) -> str:
    """report.html as plain text (tags dropped, entities decoded, spaces collapsed)."""
    raw = Path(path).read_text(encoding="utf-8")
    raw = re.sub(r'src="data:[^"]*"', "", raw)
    return re.sub(r"\s+", " ", html_mod.unescape(re.sub(r"<[^>]+>", " ", raw)))


@pytest.fixture(scope="module")
def analysed(constructed, params, tmp_path_factory):
    """The constructed recording written as a file and analysed once (no figures, no sensitivity)."""
    root = tmp_path_factory.mktemp("review")
    constructed.recording.write(root / "rec.h5")
    rec = pipeline.read(root / "rec.h5")
    try:
        analyse(rec, params, source_path=root / "rec.h5", sensitivity=False).write(root / "an", figures=False)
    finally:
        rec.close()
    return root


@pytest.fixture
def inputs(tmp_path):
    """Constructed measured and simulated directories (tests/test_report.py) whose summary records
    the analysis's warnings, as drillproc analyse writes it (an empty list)."""
    make_measured(tmp_path / "measured")
    make_simulated(tmp_path / "simulated")
    path = tmp_path / "measured" / "summary.json"
    summary = json.loads(path.read_text())
    summary["warnings"] = []
    path.write_text(json.dumps(summary))
    return tmp_path


# --- the command lines: an interval says what it is ---------------------------------------------------------
def test_analyse_and_collect_lines_say_what_the_interval_is(analysed, tmp_path):
    """`drillproc analyse` printed 'impact velocity 10.495 m/s [10.467, 10.523]' and `collect`
    'v 10.471 m/s [10.447, 10.496]': a bracket a reviewer cannot tell from a min-max range or a
    95 % range of the cycles."""
    r = CliRunner().invoke(main, ["analyse", str(analysed / "rec.h5"), "-o", str(tmp_path / "an"),
                                  "--no-figures", "--no-sensitivity"])
    assert r.exit_code == 0, r.output
    ci = json.loads((tmp_path / "an" / "summary.json").read_text())["impact_velocity_m_s"]["ci95"]
    assert f"(95 % CI of the mean {ci[0]:.3f}-{ci[1]:.3f})" in r.output
    assert not re.search(r"m/s \[", r.output)
    r = CliRunner().invoke(main, ["collect", str(analysed / "an"), "-o", str(tmp_path / "runs.csv")])
    assert r.exit_code == 0, r.output
    ci = json.loads((analysed / "an" / "summary.json").read_text())["impact_velocity_m_s"]["ci95"]
    assert f"(95 % CI of the mean {ci[0]:.3f}-{ci[1]:.3f})" in r.output
    assert not re.search(r"m/s \[", r.output)


def test_analyse_line_sets_the_standard_uncertainty_beside_the_interval(analysed, tmp_path):
    """The interval is the cycles' scatter alone; a numerical reviewer found it held the truth in 9 of 43
    constructed cases, the combined standard uncertainty at 1.96 u in 42 (session 19): the line gives both."""
    r = CliRunner().invoke(main, ["analyse", str(analysed / "rec.h5"), "-o", str(tmp_path / "an"), "--no-figures"])
    assert r.exit_code == 0, r.output
    s = json.loads((tmp_path / "an" / "summary.json").read_text())
    ci, u = s["impact_velocity_m_s"]["ci95"], s["uncertainty"]["combined_std_m_s"]
    assert (f"(95 % CI of the mean {ci[0]:.3f}-{ci[1]:.3f}, from the cycles' scatter; standard uncertainty "
            f"{u:.2g} m/s with the parameters' and sensors')") in r.output


# --- the simulation's cycles.csv and summary.rejected number the same cycles alike -----------------------
def test_simulated_cycles_are_numbered_like_its_rejected_start_up_cycles(tmp_path):
    """summary.rejected numbered the start-up cycles 0, 1, 2 and cycles.csv numbered the steady
    cycles 0, 1, 2 … again: the report's 'rejected simulated cycle 0' (-0.058 s) and cycles.csv's
    cycle 0 (+0.012 s) were two different cycles under one number."""
    import pandas as pd

    from pipeline.sim import simulate

    res = simulate(duration=0.3)
    assert res.success, res.message
    res.write(tmp_path / "sim")
    summary = json.loads((tmp_path / "sim" / "summary.json").read_text())
    cycles = pd.read_csv(tmp_path / "sim" / "cycles.csv", comment="#")
    rejected = [r["cycle"] for r in summary["rejected"]]
    assert rejected, "the run should have start-up cycles"
    assert not set(rejected) & set(cycles["cycle"])
    assert list(cycles["cycle"]) == list(range(len(rejected), len(rejected) + len(cycles)))
    # the cycle after the last rejected one starts where it ends
    assert cycles["start_time_s"].iloc[0] == pytest.approx(summary["rejected"][-1]["end_time_s"], abs=1e-9)


# --- figures: the band's caption and legend count the same cycles ------------------------------------------
def test_overlay_captions_say_which_accepted_cycles_the_band_holds(inputs):
    """The demo's Figures 7-8 legends read '(49 cycles)' while the caption said 'band of the
    accepted measured cycles' and the report 50 accepted cycles: the first strike's window starts
    before the recording and is left out, and nothing said so."""
    rec_path = inputs / "measured" / "analysis.h5"
    rec = pipeline.read(rec_path).to_memory()
    rec.events = {"strikes": rec.events["strikes"] - 60}        # the first strike at sample 40 < the 94 before it
    rec.write(rec_path, force=True)
    build_report(inputs / "measured", inputs / "simulated", inputs / "r", pdf=False)
    text = _text(inputs / "r" / "report.html")
    n_accepted = N_CYCLES - 1                    # 30 cycles, cycle 7 rejected
    for fig in ("Figure 1.", "Figure 2.", "Figure 3."):
        caption = text[text.index(fig):text.index(fig) + 900]
        assert (f"band of {n_accepted - 1} of the {n_accepted} accepted measured cycles (1 whose window runs "
                "past an end of the recording left out)") in caption, caption
    import matplotlib.pyplot as plt

    from pipeline.report import figures
    from pipeline.report.inputs import load_results

    measured = load_results(inputs / "measured", "analysis")
    try:
        fig = figures.velocity_overlay(measured, None, synthetic="")
        labels = [t for ax in fig.figure.axes for t in ax.get_legend_handles_labels()[1]]
        assert f"reconstructed 5–95 % band ({n_accepted - 1} cycles)" in labels
        assert f"band of {n_accepted - 1} of the {n_accepted} accepted" in fig.caption
    finally:
        measured.close()
        plt.close("all")


def test_band_caption_names_all_cycles_when_every_window_fits():
    from pipeline.report.figures import Aligned, band_cycles_text

    strikes = np.array([100, 572, 1044])
    aligned = Aligned(np.zeros(3), {}, 3)
    assert band_cycles_text(aligned, strikes, 2000, 0.0236, 20000.0) == "the 3 accepted measured cycles"
    thinned = Aligned(np.zeros(3), {}, 2)
    assert band_cycles_text(thinned, strikes, 2000, 0.0236, 20000.0) == (
        "2 of the 3 accepted measured cycles (2 evenly spaced of the 3 whose window fits)")


# --- the strike criterion reads as a sentence ------------------------------------------------------------------
def test_strike_criterion_reads_as_a_sentence_in_caption_and_pdf(inputs, monkeypatch):
    """The timeline's caption and the PDF's cycle line read 'strikes timed by 51 by the
    front-chamber (P1) expansion kink'."""
    path = inputs / "measured" / "summary.json"
    summary = json.loads(path.read_text())
    summary["detector"] = {"strike_criteria": {"p2_onset": 3, "p1_expansion_kink": N_CYCLES - 2}}
    path.write_text(json.dumps(summary))
    pages = pdf_pages(monkeypatch, inputs / "measured", inputs / "simulated", inputs / "r")
    text = _text(inputs / "r" / "report.html")
    pdf = re.sub(r"\s+", " ", "\n".join(p["text"] for p in pages))
    for where in (text, pdf):
        assert not re.search(r"timed by \d+ by", where)
        assert "strikes timed: 3 by the onset of the rear-chamber (P2) rebound spike" in where


# --- what was analysed, what was warned, what the numbers are ----------------------------------------------
def test_report_says_what_was_analysed_and_that_nothing_was_warned(inputs, monkeypatch):
    """A report of an analysis without warnings said nothing about warnings (a reviewer cannot tell
    'none' from 'not shown'), and only the provenance at the end named the analysed file; the
    whole-recording case named no window at all, and the validation report.json had no window."""
    pages = pdf_pages(monkeypatch, inputs / "measured", inputs / "simulated", inputs / "r")
    text = _text(inputs / "r" / "report.html")
    source = json.loads((inputs / "measured" / "summary.json").read_text())["source"]["file"]
    top = text[:text.index("Table 2: error rate")]
    assert f"Analysed: {source}, the whole recording (0–" in top
    assert "Warnings: none." in top
    page1 = re.sub(r"\s+", " ", pages[0]["text"])
    assert f"Analysed: {source}, the whole recording" in page1 and "Warnings: none" in page1
    assert "WARNINGS: none" in pages[1]["text"]
    assert "analysed window: the whole recording" in text
    # an analysis of a window says it at the top too, and report.json carries it
    path = inputs / "measured" / "summary.json"
    summary = json.loads(path.read_text())
    summary["window"] = {"start_s": 0.2, "stop_s": 0.6, "start_sample": 4000, "stop_sample": 12000,
                         "recording_duration_s": 0.75}
    validate(summary, "summary", what="constructed")
    path.write_text(json.dumps(summary))
    build_report(inputs / "measured", inputs / "simulated", inputs / "r2", pdf=False)
    top = _text(inputs / "r2" / "report.html")
    top = top[:top.index("Table 2: error rate")]
    assert f"Analysed: {source}, window 0.2–0.6 s of the 0.75 s recording" in top
    meta = json.loads((inputs / "r2" / "report.json").read_text())
    assert meta["inputs"]["measured"]["window"]["start_s"] == 0.2


def test_reports_say_what_each_quantity_and_the_power_interval_are(inputs):
    """Table 2 and the results table gave the impact power a 95 % interval without saying what it
    is (it is the mean per-cycle power's, not the product of the energy's and frequency's), and
    nowhere said that the energy is ½·m_p·v² or the frequency 1 / mean period."""
    build_report(inputs / "measured", inputs / "simulated", inputs / "r", pdf=False)
    build_report(inputs / "measured", None, inputs / "m", pdf=False)
    for where in (_text(inputs / "r" / "report.html"), (inputs / "r" / "table2.md").read_text(),
                  _text(inputs / "m" / "report.html"), (inputs / "m" / "results.md").read_text()):
        assert "impact energy = ½·m_p·v² per cycle" in where
        assert "impact power = mean energy × frequency, its interval that of the mean per-cycle power" in where
        assert "eq. 11" in where and "eq. 27" in where


# --- rounding: a mean sits where its interval says -------------------------------------------------------
def test_table_rounding_keeps_the_mean_in_the_middle_of_its_interval():
    """Rounded to two decimals, the measurement report read '10.50 [10.47, 10.52]' for 10.4952 m/s
    in [10.4671, 10.5233] (the analysis printed 10.495), and Table 2 '10.47 [10.45, 10.50]' for
    10.4714 in [10.4469, 10.4959]: the mean looked off-centre in a symmetric interval."""
    from pipeline.report import results as results_mod
    from pipeline.report import table2 as table2_mod
    from test_report import make_summary

    measured = make_summary("analysis", 10.4952, 436.76, 42.39, velocity_ci=(10.4671, 10.5233))
    row = results_mod.display_rows(results_mod.results(measured))[0]
    assert row[2:4] == ["10.495", "[10.467, 10.523]"]
    measured = make_summary("analysis", 10.4714, 434.79, 42.42, velocity_ci=(10.4469, 10.4959))
    simulated = make_summary("simulation", 10.7677, 459.72, 42.53)
    rows = table2_mod.display_rows(table2_mod.table2(measured, simulated))
    assert rows[0][2:4] == ["10.471", "10.768"] and rows[0][5] == "[10.447, 10.496]"
    assert rows[1][2] == "434.79"                  # ±1.5 J: the unit's two decimals are enough
    for cells in rows[:3]:
        mean = float(cells[2])
        lo, hi = (float(x) for x in cells[5].strip("[]").split(","))
        assert abs(mean - (lo + hi) / 2) <= 0.1 * (hi - lo) / 2, cells


# --- the code that made the numbers -----------------------------------------------------------------------------
def test_source_commit_is_the_checkout_head():
    from pipeline._commit import source_commit

    root = Path(pipeline.__file__).resolve().parent.parent
    commit = source_commit()
    if not (root / ".git").exists():
        assert commit is None
        return
    head = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True,
                          check=True).stdout.strip()
    assert commit in (head, head + "+dirty")


def test_summaries_and_report_name_the_commit(analysed, inputs, monkeypatch):
    """The outputs named drillproc 0.1.0 only, which an editable install keeps across every commit:
    a reviewer could not tell which code made the numbers."""
    from pipeline._commit import source_commit

    summary = json.loads((analysed / "an" / "summary.json").read_text())
    assert "drillproc_commit" in summary and summary["drillproc_commit"] == source_commit()
    validate(summary, "summary", what="analysis summary")
    fake = "0123456789abcdef0123456789abcdef01234567"
    path = inputs / "measured" / "summary.json"
    measured = json.loads(path.read_text())
    measured["drillproc_commit"] = fake
    validate(measured, "summary", what="constructed")
    path.write_text(json.dumps(measured))
    monkeypatch.setattr("pipeline._commit.source_commit", lambda: "feedfacefeedfacefeedfacefeedfacefeedface")
    pages = pdf_pages(monkeypatch, inputs / "measured", inputs / "simulated", inputs / "r")
    text = _text(inputs / "r" / "report.html")
    versions = text[text.index("Versions"):]
    assert f"measured analysis drillproc {measured['drillproc_version']}, commit {fake}" in versions
    assert "simulation drillproc" in versions and "commit not recorded (an older drillproc)" in versions
    assert "drillproc commit feedfacefeedfacefeedfacefeedfacefeedface" in versions
    pdf = "\n".join(p["text"] for p in pages)
    assert f"commit {fake}" in pdf and "drillproc commit: feedface" in pdf
    meta = json.loads((inputs / "r" / "report.json").read_text())
    assert meta["versions"]["drillproc commit"] == "feedfacefeedfacefeedfacefeedfacefeedface"


# --- the parameter file: where it is and what it held -------------------------------------------------------
def test_summary_and_report_identify_the_parameter_file(analysed, tmp_path, monkeypatch):
    """`analyse --params my_drill.toml` recorded the file as 'my_drill.toml' only: relative to a
    directory nobody noted, and with nothing to check that the file read then is the one at hand."""
    from pipeline.recording import file_sha256

    monkeypatch.chdir(tmp_path)
    Path("my_drill.toml").write_text("[piston]\nm_p = 8.1\n")
    r = CliRunner().invoke(main, ["analyse", str(analysed / "rec.h5"), "-o", "an", "--params", "my_drill.toml",
                                  "--no-figures", "--no-sensitivity"])
    assert r.exit_code == 0, r.output
    summary = json.loads(Path("an/summary.json").read_text())
    expected = {"source": "my_drill.toml", "path": str((tmp_path / "my_drill.toml").resolve()),
                "sha256": file_sha256(tmp_path / "my_drill.toml")}
    assert summary["parameter_files"] == [expected]
    build_report("an", None, "rep", pdf=False)
    text = _text("rep/report.html")
    assert f"Parameter file: {expected['path']} (given as my_drill.toml, sha256 {expected['sha256']})" in text
    # the defaults and --set are no files
    from pipeline.params import load_params, parameter_files

    assert parameter_files(load_params(overrides={"m_p": 8.0})) == []
    # nor are the changes of DrillParams.replace (the Python API's "override", the sweep's runs),
    # which were listed as files "<cwd>/override: m_p=8.0" with sha256 None
    params = load_params("my_drill.toml").replace(m_p=8.0).replace(_source="sweep", delta=1.2e-4)
    assert parameter_files(params) == [expected]


# --- the ingest's warnings reach the report ----------------------------------------------------------------
def test_ingest_keeps_its_warnings_in_the_provenance(tmp_path):
    """A truncated export was warned of at ingest, then forgotten: the recording, the analysis's
    summary and the report said nothing of the dropped row."""
    from pipeline.errors import DrillprocWarning
    from pipeline.ingest import ingest

    lines = ["Sampling frequency\t204800 Hz", "Time\tP1\tP2", "s\tbar\tbar"]
    lines += [f"{i / 204800:.10g}\t{1 + i / 1000:.6g}\t{2 + i / 1000:.6g}" for i in range(10)] + ["0.0001\t1.5"]
    src = tmp_path / "cut.txt"
    src.write_text("\n".join(lines))                                  # the last row cut, no final newline
    with pytest.warns(DrillprocWarning, match="truncated") as record:
        rec = ingest(src, tmp_path / "cut.h5")
    try:
        said = [str(w.message) for w in record if issubclass(w.category, DrillprocWarning)]
        assert len(said) == 1 and rec.provenance["warnings"] == said
        assert rec.n_samples == 10
    finally:
        rec.close()
    r = CliRunner().invoke(main, ["info", str(tmp_path / "cut.h5")])
    assert r.exit_code == 0 and f"warnings at ingest:\n  {said[0]}\n" in r.output, r.output
    # analyse reminds of them on the terminal (they were shown at ingest only; session 18)
    r = CliRunner().invoke(main, ["analyse", str(tmp_path / "cut.h5"), "-o", str(tmp_path / "an")])
    assert f"drillproc: note: {tmp_path / 'cut.h5'} was ingested with a warning: {said[0]}" in r.output, r.output
    # and an export read without a warning records none
    src.write_text("\n".join(lines[:-1]) + "\n")
    rec = ingest(src, tmp_path / "whole.h5")
    try:
        assert "warnings" not in rec.provenance
    finally:
        rec.close()


def test_an_export_read_directly_keeps_its_warnings(tmp_path):
    """``drillproc analyse`` on a cut export (not ingested first) warned on the terminal only: its
    summary, report and campaign row said that no warning was issued (session 18's user review)."""
    from pipeline.errors import DrillprocWarning

    lines = ["Sampling frequency\t204800 Hz", "Time\tP1\tP2", "s\tbar\tbar"]
    lines += [f"{i / 204800:.10g}\t{1 + i / 1000:.6g}\t{2 + i / 1000:.6g}" for i in range(10)] + ["0.0001\t1.5"]
    src = tmp_path / "cut.txt"
    src.write_text("\n".join(lines))
    before = src.read_bytes()
    with pytest.warns(DrillprocWarning, match="truncated") as record:
        rec = pipeline.read(src)
    said = [str(w.message) for w in record if issubclass(w.category, DrillprocWarning)]
    assert len(said) == 1 and rec.provenance["warnings"] == said and rec.n_samples == 10
    assert src.read_bytes() == before
    src.write_text("\n".join(lines[:-1]) + "\n")
    assert "warnings" not in pipeline.read(src).provenance


@pytest.mark.filterwarnings("always::pipeline.errors.DrillprocWarning")   # as outside pytest: shown, not raised
def test_an_analysed_cut_export_is_warned_of_in_report_and_campaign(tmp_path):
    """The same through the CLI, on the bundled sample cut short: analyse, report, collect."""
    import gzip

    sample = Path(__file__).resolve().parents[1] / "sample_data" / "field_test_synthetic.txt.gz"
    text = gzip.decompress(sample.read_bytes()).decode()
    cut = tmp_path / "cut.txt"
    cut.write_text(text[:len(text) // 4].rsplit("\n", 1)[0] + "\n")   # whole rows, fewer than the header says
    r = CliRunner().invoke(main, ["analyse", str(cut), "-o", str(tmp_path / "an"), "--no-figures",
                                  "--no-sensitivity"])
    assert r.exit_code == 0, r.output
    summary = json.loads((tmp_path / "an" / "summary.json").read_text())
    said = summary["source"]["original_source"]["warnings"]
    assert len(said) == 1 and "rows" in said[0] and "cut.txt" in said[0], said
    r = CliRunner().invoke(main, ["report", "--measured", str(tmp_path / "an"), "-o", str(tmp_path / "rep"),
                                  "--no-pdf"])
    assert r.exit_code == 0, r.output
    html = _text(tmp_path / "rep" / "report.html")
    assert f"ingest: {said[0]}" in html and "Warnings: none" not in html
    r = CliRunner().invoke(main, ["collect", str(tmp_path / "an"), "-o", str(tmp_path / "runs.csv")])
    assert r.exit_code == 0, r.output
    import pandas as pd

    row = pd.read_csv(tmp_path / "runs.csv", comment="#").iloc[0]
    assert row.n_warnings == len(summary["warnings"]) + 1


def test_report_shows_the_ingest_warnings(inputs, monkeypatch):
    path = inputs / "measured" / "summary.json"
    summary = json.loads(path.read_text())
    said = "cut.txt: the last row (line 14) is truncated (2 of 3 fields): kept 10 complete rows, dropped 1."
    summary["source"]["original_source"] = {"source_file": "cut.txt", "warnings": [said]}
    path.write_text(json.dumps(summary))
    pages = pdf_pages(monkeypatch, inputs / "measured", inputs / "simulated", inputs / "r")
    text = _text(inputs / "r" / "report.html")
    assert f"ingest: {said}" in text[:text.index("Table 2: error rate")]
    assert "Warnings: none" not in text
    assert "WARNING (ingest): cut.txt: the last row" in pages[0]["text"]
    assert f"ingest: {said}" in re.sub(r"\s+", " ", pages[1]["text"])
    assert json.loads((inputs / "r" / "report.json").read_text())["warnings"]["ingest"] == [said]


def _timeline_input(n_strikes, period_s=0.0235, fs=20480.0):
    """A stand-in for a loaded analysis: a v_p trace with ``n_strikes`` strikes one period apart."""
    from types import SimpleNamespace

    n = int((n_strikes + 0.5) * period_s * fs)
    strikes = (np.arange(n_strikes) * period_s * fs + 0.25 * period_s * fs).astype(np.int64)
    rec = pipeline.Recording({"v_p": np.zeros(n)}, fs, synthetic=True, events={"strikes": strikes})
    summary = {"kind": "analysis", "period_s": {"mean": period_s}}
    return SimpleNamespace(recording=rec, summary=summary, pressures=None, pressures_note="not kept")


@pytest.mark.parametrize("n_strikes, words", [(1, "the first strike"), (2, "the first cycle "),
                                               (3, "the first 2 cycles"), (9, "the first 4 cycles")])
def test_timeline_title_counts_the_cycles_it_shows(n_strikes, words):
    """The timeline's title said 'the first 4 cycles' whatever the recording held."""
    from pipeline.report.figures import timeline

    figure = timeline(_timeline_input(n_strikes), synthetic="")
    try:
        assert words in figure.title
    finally:
        import matplotlib.pyplot as plt
        plt.close(figure.figure)


def test_rejected_cycles_before_time_zero_read_as_a_span():
    """A simulation's start-up cycles lie before t = 0; '-0.0581–-0.0350' read as a double dash."""
    from pipeline.report.html import _rejection_list

    rows = _rejection_list({"rejected": [{"cycle": 0, "start_time_s": -0.0581, "end_time_s": -0.035,
                                          "reason": "start-up"}]})
    assert rows == [["0", "-0.0581 to -0.0350", "start-up"]]
