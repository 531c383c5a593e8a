"""What a design review reads in the validation report: warnings, aligned overlays, the PDF, units.

Each test reproduces a defect found by reading the report of real and constructed inputs.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from pipeline import load_params
from pipeline._resources import validate
from pipeline.analysis import analyse
from pipeline.errors import DrillprocWarning, cli_text
from pipeline.recording import Recording
from pipeline.report import build_report

from test_report import make_measured, make_simulated
from report_cli import pdf_pages

PRESSURES = ("P1", "P2", "P3", "P4")


def _scaled(rec, factor):
    return Recording({k: rec[k] * factor for k in PRESSURES}, rec.fs, synthetic=True)


# --- the analysis's warnings reach the report ----------------------------------------------------------
def test_analysis_keeps_every_warning_it_issues_in_the_summary(constructed, params):
    """A warning of drillproc analyse (here: pressures 2.6x the parameter file's supply) was printed on
    the console only; summary.json, which the report reads, did not say it."""
    with pytest.warns(DrillprocWarning) as caught:
        res = analyse(_scaled(constructed.recording, 2.6), params, sensitivity=False)
    # (as the CLI prints them: summary.json reads the same whichever interface wrote it)
    issued = [cli_text(w.message) for w in caught if issubclass(w.category, DrillprocWarning)]
    assert issued and res.summary["warnings"] == issued
    assert "P_in" in res.summary["warnings"][0]
    validate(res.summary, "summary", what="summary with warnings")


def test_a_clean_analysis_records_no_warning(constructed, params):
    res = analyse(constructed.recording, params, sensitivity=False)
    assert res.summary["warnings"] == []


def test_report_shows_the_analysis_warnings_before_table2(constructed, params, tmp_path):
    with pytest.warns(DrillprocWarning):
        res = analyse(_scaled(constructed.recording, 2.6), params, sensitivity=False)
    src = tmp_path / "rec.h5"
    _scaled(constructed.recording, 2.6).write(src)
    res.summary["source"]["file"] = str(src)
    res.summary["source"]["sha256"] = None
    res.write(tmp_path / "measured", figures=False)
    make_simulated(tmp_path / "simulated")
    build_report(tmp_path / "measured", tmp_path / "simulated", tmp_path / "r", pdf=False)
    html = (tmp_path / "r" / "report.html").read_text()
    warning = res.summary["warnings"][0]
    from html import escape

    assert escape(warning, quote=True) in html
    assert html.index('id="warnings"') < html.index("<h2>Table 2")
    report = json.loads((tmp_path / "r" / "report.json").read_text())
    assert report["warnings"]["analysis"] == [warning]


def test_report_says_when_a_summary_predates_the_warnings_record(tmp_path):
    make_measured(tmp_path / "measured")           # a summary without "warnings"
    make_simulated(tmp_path / "simulated")
    build_report(tmp_path / "measured", tmp_path / "simulated", tmp_path / "r", pdf=False)
    html = (tmp_path / "r" / "report.html").read_text()
    assert "does not record the warnings its analysis issued" in html


# --- the overlays show the accepted cycles only ------------------------------------------------------------
def test_accepted_strikes_drop_rejected_cycles_and_the_last_strike():
    from pipeline.report.figures import accepted_strikes

    strikes = [100, 200, 290, 300, 400, 500]
    rejected = [{"start_time_s": 0.0, "end_time_s": 0.01, "reason": "partial"},
                {"cycle": 1, "reason": "spurious strike"}, {"cycle": 2, "reason": "spurious strike"}]
    assert accepted_strikes(strikes, rejected).tolist() == [100, 300, 400]
    assert accepted_strikes(strikes, []).tolist() == [100, 200, 290, 300, 400]


def _legend_labels(figure):
    return [t for ax in figure.figure.axes for t in ax.get_legend_handles_labels()[1]]


def test_overlay_bands_leave_out_the_windows_of_rejected_cycles(tmp_path):
    """Figure 7's measured band was cut at every detected strike: a spurious strike mid-cycle (whose
    two cycles the analysis rejected) put a window misaligned by half a period into the band, and the
    legend counted it as a cycle."""
    from test_report import N_CYCLES, PERIOD_SAMPLES

    from pipeline.report import figures
    from pipeline.report.inputs import load_results

    make_measured(tmp_path / "measured")
    make_simulated(tmp_path / "simulated")
    rec_path = tmp_path / "measured" / "analysis.h5"
    import pipeline

    rec = pipeline.read(rec_path).to_memory()
    regular = rec.events["strikes"]
    spurious = regular[[5, 10, 15, 20]] + PERIOD_SAMPLES // 2
    strikes = np.sort(np.append(regular, spurious))
    rec.events = {"strikes": strikes}
    rec.write(rec_path, force=True)
    summary_path = tmp_path / "measured" / "summary.json"
    summary = json.loads(summary_path.read_text())
    split = [int(i) for i in np.flatnonzero(np.isin(strikes, spurious))]     # each splits one cycle in two
    summary["rejected"] = [{"cycle": i, "start_time_s": 0.0, "end_time_s": 0.0,
                            "reason": "a spurious strike or a disturbed cycle"} for j in split for i in (j - 1, j)]
    summary["n_cycles_rejected"] = len(summary["rejected"])
    summary_path.write_text(json.dumps(summary))

    measured = load_results(tmp_path / "measured", "analysis")
    simulated = load_results(tmp_path / "simulated", "simulation")
    try:
        fig = figures.pressure_overlay(measured, simulated, ["P1", "P2"], key="k", title="t",
                                       synthetic="SYNTHETIC DATA")
        n_accepted = N_CYCLES - len(spurious)        # 30 regular cycles, 4 of them split in two and rejected
        assert f"measured 5–95 % band ({n_accepted} cycles)" in _legend_labels(fig)
        # every window the band holds starts at a regular strike: the band is as narrow as the noise
        period = figures._period(measured.summary)
        meas = figures.align(measured.pressures, ["P2"], period, strikes=figures._measured_strikes(measured))
        lo, med, hi = meas.band("P2")
        assert np.nanmax(hi - lo) < 1.0e6     # 0.2 MPa noise; 4 of 35 windows half a period off spanned ~16 MPa
        vel = figures.velocity_overlay(measured, simulated, synthetic="SYNTHETIC DATA")
        assert f"reconstructed 5–95 % band ({n_accepted} cycles)" in _legend_labels(vel)
    finally:
        measured.close()
        simulated.close()
        import matplotlib.pyplot as plt

        plt.close("all")


# --- the PDF: nothing cut off at the page edge, the HTML's result tables included ----------------------------
def test_pdf_pages_keep_their_text_on_the_page_and_carry_the_results(tmp_path, monkeypatch):
    """The PDF's text pages drew unwrapped lines (the original export's sample-rate evidence, long
    paths and history) past the right edge of the page, and the PDF left out the HTML's results:
    the uncertainty budget, the cycle counts and rejections, the cavitation table."""
    make_measured(tmp_path / "measured")
    make_simulated(tmp_path / "simulated")
    path = tmp_path / "measured" / "summary.json"
    summary = json.loads(path.read_text())
    summary["source"]["original_source"] = {
        "sample_rate": {"evidence": [{"fs_hz": 204800.0, "where": "header 'Sampling frequency' (204800 Hz)"},
                                     {"fs_hz": 204800.00293334533, "where": "the time column 'Time'"}],
                        "from": "header 'Sampling frequency' (204800 Hz)", "sample_rate_hz": 204800.0},
        "source_path": "/very/long/" + "directory/" * 25 + "export.txt.gz"}
    summary["uncertainty"] = {"impact_velocity_sensitivity": [
        {"parameter": "m_p", "perturbation": "±1 % (piston mass)", "delta_impact_velocity_m_s": -0.103,
         "delta_impact_velocity_pct": -0.98}], "standard_error_m_s": 0.011, "combined_std_m_s": 0.2066}
    summary["warnings"] = ["rec.h5: P2 reads -0.360 MPa where it sits at its floor " + "x" * 300]
    validate(summary, "summary", what="constructed")
    path.write_text(json.dumps(summary))
    pages = pdf_pages(monkeypatch, tmp_path / "measured", tmp_path / "simulated", tmp_path / "r")
    assert len(pages) >= 4
    assert all(not p["outside"] for p in pages), [p["outside"] for p in pages if p["outside"]]
    text = "\n".join(p["text"] for p in pages)
    assert "combined standard uncertainty of the impact velocity: 0.207 m/s" in text.replace("\n", " ")
    assert "SENSITIVITY OF THE MEASURED IMPACT VELOCITY" in text and "CAVITATION" in text
    assert "1 × no closing strike" in text                       # the rejections, grouped
    assert "P2 reads -0.360 MPa" in pages[0]["text"]              # the warning on the first page
    flat = text.replace("\n", "").replace(" ", "")
    assert "/very/long/" + "directory/" * 25 + "export.txt.gz" in flat     # wrapped, not cut


# --- parameters: units, and a different simulation said where Table 2 is ------------------------------------
def _inputs_simulated_at_another_p_out(tmp_path, measured=None):
    """tmp_path/measured and tmp_path/simulated with the shipped parameters, the simulation at P_out 1.5 MPa;
    ``measured``: more keys of the measured summary. Returns the shipped parameters."""
    params = dict(load_params().as_dict())
    make_measured(tmp_path / "measured")
    make_simulated(tmp_path / "simulated")
    for name, p_out in (("measured", params["P_out"]), ("simulated", 1.5e6)):
        path = tmp_path / name / "summary.json"
        summary = json.loads(path.read_text())
        summary["parameters"] = {**params, "P_out": p_out}
        if name == "measured":
            summary.update(measured or {})
        path.write_text(json.dumps(summary))
    return params


def test_parameter_tables_give_units_and_differing_parameters_are_named_by_table2(tmp_path):
    """The parameter tables listed 'P_out 1.246e+06 | 1.5e+06' without a unit, and a simulation run
    with other parameters than the analysis was only visible in the collapsed list at the bottom."""
    from html import escape

    params = _inputs_simulated_at_another_p_out(tmp_path)
    build_report(tmp_path / "measured", tmp_path / "simulated", tmp_path / "r", pdf=False)
    html = (tmp_path / "r" / "report.html").read_text()
    cells = re.findall(r"<tr class=\"differs\"><td>P_out</td><td>([^<]*)</td>", html)
    assert cells and set(cells) == {"Pa"}
    assert re.search(r"<td>m_p</td><td>kg</td><td class=\"num\">7\.93</td>", html)
    note = html[html.index('id="parameters-differ"'):]
    assert html.index('id="parameters-differ"') < html.index("<h2>Figures")
    assert escape(f"P_out {params['P_out']:.4g} against 1.5e+06 Pa") in note[:600]
    report = json.loads((tmp_path / "r" / "report.json").read_text())
    assert [(r["name"], r["unit"]) for r in report["parameters_differing"]] == [("P_out", "Pa")]


def test_table2_files_carry_the_caveats_of_the_html(tmp_path):
    """table2.md and table2.csv showed the error rates without the HTML's caveats: a simulation of another
    P_out, the analysis's warnings and the analysed window (session 20's simulation review)."""
    import pandas as pd

    params = _inputs_simulated_at_another_p_out(tmp_path, measured={
        "warnings": ["rec.h5: the results do not describe the simulated drill"],
        "window": {"start_s": 0.1, "stop_s": 0.6, "start_sample": 2000, "stop_sample": 12000,
                   "recording_duration_s": 0.8}})
    build_report(tmp_path / "measured", tmp_path / "simulated", tmp_path / "r", pdf=False)
    md = (tmp_path / "r" / "table2.md").read_text()
    head = md[:md.index("| quantity |")]
    assert "**Read before the numbers:**" in head
    assert "- Analysis warning: rec.h5: the results do not describe the simulated drill" in head
    assert f"P_out {params['P_out']:.4g} against 1.5e+06 Pa" in head
    assert "window 0.1–0.6 s of the 0.8 s recording (analyse --start/--stop)" in head
    csv_text = (tmp_path / "r" / "table2.csv").read_text()
    notes = [line for line in csv_text.splitlines() if line.startswith("# NOTE: ")]
    assert len(notes) == 3 and any("against 1.5e+06 Pa" in n for n in notes)
    table = pd.read_csv(tmp_path / "r" / "table2.csv", comment="#")
    assert list(table["quantity"])[:3] == ["impact_velocity", "impact_energy", "impact_frequency"]


def test_a_parameter_difference_below_six_digits_is_shown_in_full():
    """'m_p 8.2 against 8.2 kg' named a difference that its own figures did not show (session 20's
    verification review)."""
    from pipeline.report.provenance import differing_text

    text = differing_text([{"name": "m_p", "analysis": 8.2, "simulation": 8.2000001, "differs": True, "unit": "kg"},
                           {"name": "P_out", "analysis": 1.2e6, "simulation": 1.5e6, "differs": True, "unit": "Pa"}])
    assert "m_p 8.2 against 8.2000001 kg; P_out 1.2e+06 against 1.5e+06 Pa." in text


def test_no_parameter_note_when_the_parameters_agree(tmp_path):
    make_measured(tmp_path / "measured")
    make_simulated(tmp_path / "simulated")
    for name in ("measured", "simulated"):
        path = tmp_path / name / "summary.json"
        summary = json.loads(path.read_text())
        summary["parameters"] = {"m_p": 7.93}
        path.write_text(json.dumps(summary))
    build_report(tmp_path / "measured", tmp_path / "simulated", tmp_path / "r", pdf=False)
    assert 'id="parameters-differ"' not in (tmp_path / "r" / "report.html").read_text()
    assert "Parameters:" not in (tmp_path / "r" / "table2.md").read_text()


# --- the cycles: which criterion timed the strikes, partial cycles, enough digits ---------------------------------
def test_report_says_which_criterion_timed_the_strikes(tmp_path):
    """Nothing in the report said that every strike of the demo was timed from P1's expansion kink
    (a deviation from the paper's P2 rule), and the timeline's caption called the strikes 'the
    rear-chamber pressure spike'."""
    from test_report import N_CYCLES

    make_measured(tmp_path / "measured")
    make_simulated(tmp_path / "simulated")
    path = tmp_path / "measured" / "summary.json"
    summary = json.loads(path.read_text())
    summary["detector"] = {"strike_criteria": {"p2_onset": 3, "p1_expansion_kink": N_CYCLES - 2}}
    summary["n_partial_cycles"] = 2
    path.write_text(json.dumps(summary))
    build_report(tmp_path / "measured", tmp_path / "simulated", tmp_path / "r", pdf=False)
    html = (tmp_path / "r" / "report.html").read_text()
    cycles = html[html.index("<h3>Cycles</h3>"):html.index("<h3>Cycles</h3>") + 2500]
    assert f"3 by the onset of the rear-chamber (P2) rebound spike; {N_CYCLES - 2} by the front-chamber (P1) " \
           "expansion kink" in cycles
    assert "the model&#x27;s strike event" in cycles
    assert re.search(r"<td>measured</td><td>31</td><td>30</td><td>1</td><td>2</td>", cycles)
    figure = html[html.index('id="fig-timeline"'):]
    caption = figure[figure.index("<figcaption>"):figure.index("</figcaption>")]
    assert "rear-chamber pressure spike at the rebound" not in caption
    assert f"{N_CYCLES - 2} by the front-chamber (P1) expansion kink" in caption
    # and the departure from the paper's P2-only rule is said where it applies (session 18's review)
    assert "a deviation from the paper&#x27;s rule, which times every strike from the P2 spike" in cycles


def test_other_quantities_keep_four_significant_digits(tmp_path):
    """Measured 23.57 ms against simulated 23.51 ms read '23.6' and '23.5'; 5.70 m/s read '5.7'."""
    from pipeline.report.html import _stat_text

    assert _stat_text({"mean": 0.023574, "std": 3.5e-5, "n": 50}, 1e3) == "23.57 ± 0.035 (n = 50)"
    assert _stat_text({"mean": 5.70, "std": 0.145, "n": 50}) == "5.700 ± 0.14 (n = 50)"
    assert _stat_text(None) == "–"
