"""What a test engineer meets after analysing single runs: collect, report, simulate, sweep.

Each test reproduces a defect found in session 9's audit of the campaign commands (collect, report,
simulate) on the bundled sample, short simulations and constructed recordings.
"""

from __future__ import annotations

import json
import shutil
import warnings

import pandas as pd
import pytest

import pipeline
from pipeline.analysis import analyse
from pipeline.analysis.synthetic import constructed_recording
from pipeline.analysis.velocity import PistonModel
from pipeline.errors import DrillprocWarning

from io_samples import one_line_error, run


@pytest.fixture(scope="module")
def analysed(tmp_path_factory):
    """An analysis of a constructed recording (8 cycles) and one of a window of it (analyse --start/--stop)."""
    root = tmp_path_factory.mktemp("s9")
    model = PistonModel.from_params(pipeline.load_params())
    cr = constructed_recording(model, n_cycles=8, seed=3, noise_pa=1e5)
    analyse(cr.recording, sensitivity=False).write(root / "run_a", figures=False)
    period = 1.0 / json.loads((root / "run_a" / "summary.json").read_text())["impact_frequency_hz"]
    # a window from mid-way in one cycle to mid-way in a later one: its last cycle is cut by the window
    first = cr.strikes[1] / cr.recording.fs
    window = (first - 0.5 * period, first + 3.5 * period)
    analyse(cr.recording, sensitivity=False, window=window).write(root / "run_window", figures=False)
    src = root / "rec.h5"
    cr.recording.write(src)
    for name in ("run_a", "run_window"):     # the report reads the analysed recording through the summary
        p = root / name / "summary.json"
        s = json.loads(p.read_text())
        s["source"]["file"], s["source"]["sha256"] = str(src), None
        p.write_text(json.dumps(s))
    return root


def _one_cycle(analysed, tmp_path):
    """A copy of an analysed run's summary as drillproc analyse writes it for a single cycle."""
    d = tmp_path / "one_cycle"
    d.mkdir()
    s = json.loads((analysed / "run_a" / "summary.json").read_text())
    s["n_cycles"] = 1
    for key in ("impact_velocity_m_s", "impact_energy_j", "rebound_velocity_m_s"):
        s[key].update(std=0.0, ci95=None, n=1, min=s[key]["mean"], max=s[key]["mean"])
    (d / "summary.json").write_text(json.dumps(s))
    return d


# --- collect -------------------------------------------------------------------------------------------
def test_collect_leaves_the_spread_of_a_single_cycle_empty(analysed, tmp_path):
    """One cycle has no spread: collect wrote impact_velocity_std_m_s = 0 (a perfectly steady drill to a
    reader) and printed '95 % CI of the mean nan-nan'."""
    d = _one_cycle(analysed, tmp_path)
    out = tmp_path / "runs.csv"
    r = run("collect", d, analysed / "run_a", "-o", out)
    assert r.exit_code == 0, r.output
    line = next(ln for ln in r.output.splitlines() if ln.startswith("one_cycle:"))
    assert "nan" not in line and "no interval from one cycle" in line, line
    table = pd.read_csv(out, comment="#")
    assert pd.isna(table["impact_velocity_std_m_s"][0]) and pd.isna(table["impact_velocity_ci95_low_m_s"][0])
    assert table["impact_velocity_std_m_s"][1] > 0          # a run of several cycles keeps its spread


def test_collect_warns_of_the_same_run_given_twice_in_two_directories(analysed, tmp_path):
    """A copy of an analysis directory (same source file, window and results) was tabulated twice
    without a word, while the same directory given twice is refused."""
    copy = tmp_path / "copy of run_a"
    shutil.copytree(analysed / "run_a", copy)
    out = tmp_path / "runs.csv"
    with warnings.catch_warnings():
        warnings.simplefilter("always", DrillprocWarning)   # as outside pytest: shown, not raised
        r = run("collect", analysed / "run_a", copy, analysed / "run_window", "-o", out)
    assert r.exit_code == 0, r.output
    said = [ln for ln in r.output.splitlines() if ln.startswith("drillproc: warning:")]
    assert len(said) == 1 and "run_a" in said[0] and "copy of run_a" in said[0] and "twice" in said[0], said
    assert "run_window" not in said[0]           # a window of the same recording is another result
    assert len(pd.read_csv(out, comment="#")) == 3


# --- simulate ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("command", ["simulate", "analyse"])
def test_a_parameter_set_twice_is_refused(analysed, tmp_path, command):
    """simulate --set delta=1e-4 --set delta=2e-4 simulated delta = 2e-4 without a word (sweep refuses a
    parameter varied twice)."""
    head = ["simulate", "--duration", "0.15"] if command == "simulate" else \
        ["analyse", analysed / "rec.h5"]
    out = tmp_path / "out"
    r = run(*head, "--set", "delta=1e-4", "--set", "delta=2e-4", "-o", out)
    line = one_line_error(r)
    assert "delta" in line and "delta=1e-4" in line and "delta=2e-4" in line and "once" in line, line
    assert not out.exists()


@pytest.mark.parametrize("value", ["0.1mm", "1e-4 m"])
def test_a_value_with_a_unit_says_to_give_si(tmp_path, value):
    """--set delta=0.1mm said only "'0.1mm' is not a number": not which option, nor that the values
    are SI numbers without a unit."""
    line = one_line_error(run("simulate", "--set", f"delta={value}", "-o", tmp_path / "s"))
    assert "--set" in line and "SI" in line and "(m)" in line and "delta=0.0001" in line, line


# --- report --------------------------------------------------------------------------------------------
def test_report_timeline_stays_inside_the_analysed_window(analysed):
    """The report's recording figure of a window analysis (analyse --start/--stop) ran past the window's
    end and counted the cut cycle after its last strike: 'the first 4 cycles' of a 3-cycle analysis."""
    from pipeline.report import figures
    from pipeline.report.inputs import load_results

    measured = load_results(analysed / "run_window", "analysis")
    s = measured.summary
    fig = figures.timeline(measured, synthetic="SYNTHETIC DATA")
    lo, hi = fig.figure.axes[-1].lines[0].get_xdata()[[0, -1]]
    assert lo >= s["window"]["start_s"] * 1e3 - 1e-9 and hi <= s["window"]["stop_s"] * 1e3 + 1e-9, (lo, hi)
    held = int(fig.title.split("first ")[1].split(" ")[0]) if "cycles" in fig.title else 1
    assert held <= s["n_cycles"], (fig.title, s["n_cycles"])
    import matplotlib.pyplot as plt
    plt.close(fig.figure)


def test_collect_names_the_result_directories_inside_a_campaign_folder(analysed, tmp_path):
    """'drillproc collect campaign/' (the folder holding the runs) said "has no summary.json ... Re-run it":
    nothing to re-run; the runs are its subdirectories."""
    camp = tmp_path / "campaign"
    camp.mkdir()
    for name in ("run_a", "run_window"):
        shutil.copytree(analysed / name, camp / name)
    (camp / "notes").mkdir()
    line = one_line_error(run("collect", camp, "-o", tmp_path / "t.csv"))
    assert "holds 2 result directories (run_a, run_window)" in line and "campaign/*" in line, line
    assert "Re-run" not in line and not (tmp_path / "t.csv").exists()


def test_collect_says_what_a_sweep_or_report_directory_is(analysed, tmp_path):
    """A sweep's or a report's output given to collect was told to be re-run."""
    sweep_dir, report_dir = tmp_path / "sweep", tmp_path / "report"
    sweep_dir.mkdir()
    (sweep_dir / "sweep.csv").write_text("delta,impact_velocity_m_s\n0.0001,10.7\n")
    report_dir.mkdir()
    (report_dir / "report.json").write_text("{}")
    line = one_line_error(run("collect", sweep_dir, "-o", tmp_path / "t.csv"))
    assert "drillproc sweep" in line and "sweep.csv" in line and "Re-run" not in line, line
    line = one_line_error(run("collect", report_dir, "-o", tmp_path / "t.csv"))
    assert "drillproc report" in line and "--measured" in line and "Re-run" not in line, line


def test_report_says_what_a_sweep_or_campaign_directory_is(analysed, tmp_path):
    """report --simulated SWEEP_DIR (or --measured CAMPAIGN_DIR) was told to be re-run."""
    sweep_dir, camp = tmp_path / "sweep", tmp_path / "campaign"
    sweep_dir.mkdir()
    (sweep_dir / "sweep.csv").write_text("delta,impact_velocity_m_s\n0.0001,10.7\n")
    camp.mkdir()
    shutil.copytree(analysed / "run_a", camp / "run_a")
    line = one_line_error(run("report", "--measured", analysed / "run_a", "--simulated", sweep_dir,
                              "-o", tmp_path / "r", "--no-pdf"))
    assert "drillproc sweep" in line and "drillproc simulate --set" in line and "Re-run" not in line, line
    line = one_line_error(run("report", "--measured", camp, "-o", tmp_path / "r", "--no-pdf"))
    assert "holds 1 result directory (run_a)" in line and "Re-run" not in line, line
    assert not (tmp_path / "r").exists()


def test_a_simulation_records_the_run_settings_that_ran_and_the_report_does_not_flag_them(tmp_path):
    # simulate --duration 0.3 recorded the parameter file's duration (1 s) in summary.parameters, and the
    # report's parameter table showed "duration 1" for a 0.3 s run
    from pipeline.report.provenance import parameter_table

    out = tmp_path / "sim"
    result = run("simulate", "--duration", "0.3", "--rtol", "2e-5", "-o", out)
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["parameters"]["duration"] == 0.3 and summary["parameters"]["rtol"] == 2e-5
    assert any(s.startswith("run: ") and "duration=0.3" in s for s in summary["parameter_sources"])
    measured = pipeline.load_params().as_dict()                      # an analysis reads the file's values
    rows = {r["name"]: r for r in parameter_table(measured, summary["parameters"])}
    assert rows["duration"]["analysis"] == 1.0 and rows["duration"]["simulation"] == 0.3
    assert not any(r["differs"] for r in rows.values())
    # a drill parameter set differently still differs
    rows = {r["name"]: r for r in parameter_table(measured, {**summary["parameters"], "delta": 8e-5})}
    assert [name for name, r in rows.items() if r["differs"]] == ["delta"]


@pytest.mark.parametrize("name", ["runs.xlsx", "runs.xls", "runs"])
def test_collect_refuses_an_output_name_that_is_not_a_csv(analysed, tmp_path, name):
    # 'collect -o runs.xlsx' wrote CSV text into runs.xlsx, which Excel then refuses as damaged
    out = tmp_path / name
    line = one_line_error(run("collect", analysed / "run_a", "-o", out))
    assert f"-o {out}: collect writes a CSV table; give a .csv file name" in line
    assert not out.exists()


def test_a_one_cycle_analysis_is_counted_in_the_singular(tmp_path):
    # the report said "(1 cycles analysed, 0 rejected)"
    from pipeline.report import build_report

    model = PistonModel.from_params(pipeline.load_params())
    cr = constructed_recording(model, n_cycles=6, seed=5, noise_pa=1e5)
    fs = cr.recording.fs
    period = (cr.strikes[2] - cr.strikes[1]) / fs
    with pytest.warns(DrillprocWarning, match="only one cycle"):
        res = analyse(cr.recording, sensitivity=False,
                      window=(cr.strikes[1] / fs - 0.6 * period, cr.strikes[1] / fs + 1.5 * period))
    assert res.summary["n_cycles"] == 1
    res.write(tmp_path / "one", figures=False)
    with pytest.warns(DrillprocWarning, match="a recording in memory.*: the report leaves out the pressure overlays"):
        out = build_report(tmp_path / "one", None, tmp_path / "rep", pdf=False)
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "(1 cycle analysed, 0 rejected)" in html and "1 cycles" not in html
