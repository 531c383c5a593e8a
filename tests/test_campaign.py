"""drillproc collect: one table of many analysed or simulated runs."""

import json
import re

import pandas as pd
import pytest
from click.testing import CliRunner

import pipeline
from pipeline._output import SYNTHETIC_CSV_LINE
from pipeline.analysis import analyse
from pipeline.analysis.synthetic import constructed_recording
from pipeline.analysis.velocity import PistonModel
from pipeline.campaign import COLUMNS, MIXED_NOTE, collect
from pipeline.cli import main
from pipeline.errors import FormatError
from pipeline.sim import simulate


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """Two analyses of constructed recordings (different supply pressures) and one short simulation."""
    root = tmp_path_factory.mktemp("campaign")
    model = PistonModel.from_params(pipeline.load_params())
    for name, supply in (("run_16MPa", 16e6), ("run_22MPa", 22e6)):
        cr = constructed_recording(model, n_cycles=6, seed=2, supply_pa=supply, noise_pa=2e5)
        analyse(cr.recording, sensitivity=False).write(root / name, figures=False)
        if name == "run_22MPa":                     # and a part of it (analyse --start/--stop)
            analyse(cr.recording, sensitivity=False, window=(0.03, 0.12)).write(root / "run_22MPa_part",
                                                                                 figures=False)
    sim = simulate(duration=0.3)
    sim.write(root / "sim")
    return root


def test_rows_follow_the_summaries(results):
    dirs = [results / "run_16MPa", results / "run_22MPa", results / "sim"]
    table = collect(dirs)
    assert list(table.columns) == list(COLUMNS)
    assert list(table["run"]) == ["run_16MPa", "run_22MPa", "sim"]
    assert list(table["kind"]) == ["analysis", "analysis", "simulation"]
    for d, row in zip(dirs, table.itertuples()):
        s = json.loads((d / "summary.json").read_text())
        assert row.impact_velocity_m_s == s["impact_velocity_m_s"]["mean"]
        assert (row.impact_velocity_ci95_low_m_s, row.impact_velocity_ci95_high_m_s) == tuple(
            s["impact_velocity_m_s"]["ci95"])
        assert row.impact_energy_j == s["impact_energy_j"]["mean"]
        assert row.impact_frequency_hz == s["impact_frequency_hz"] and row.n_cycles == s["n_cycles"]
        assert (row.impact_frequency_ci95_low_hz, row.impact_frequency_ci95_high_hz) == tuple(
            s["impact_frequency_ci95_hz"])
        assert (row.impact_power_ci95_low_w, row.impact_power_ci95_high_w) == tuple(s["impact_power_ci95_w"])
        assert row.impact_frequency_ci95_low_hz <= row.impact_frequency_hz <= row.impact_frequency_ci95_high_hz
        assert row.rear_cavitation_ms_per_cycle == s["cavitation"]["rear_ms_per_cycle"]["mean"]
        assert row.directory == str(d.resolve())
        assert row.parameter_sources == "; ".join(s["parameter_sources"][1:])
    assert table["window_start_s"].isna().all() and table["window_stop_s"].isna().all()
    part = collect([results / "run_22MPa_part"]).iloc[0]
    assert (part.window_start_s, part.window_stop_s) == (pytest.approx(0.03), pytest.approx(0.12))
    assert part.n_cycles < table["n_cycles"][1]
    # the higher supply pressure strikes harder
    assert table["impact_velocity_m_s"][1] > table["impact_velocity_m_s"][0]
    assert table["source_file"][2].startswith("pipeline.sim.simulate")
    assert table["parameter_sources"][2] == "run: duration=0.3"          # the simulation's run setting


def test_a_simulation_and_its_analysis_share_the_recordings_sha256(results, tmp_path):
    # the simulation's row had an empty source_sha256, so it could not be linked to the analysis of its
    # simulation.h5 (session 18's review)
    with pipeline.read(results / "sim" / "simulation.h5") as rec:
        analyse(rec, sensitivity=False, source_path=results / "sim" / "simulation.h5").write(tmp_path / "an",
                                                                                            figures=False)
    table = collect([results / "sim", tmp_path / "an"])
    from pipeline.recording import file_sha256

    assert list(table["source_sha256"]) == [file_sha256(results / "sim" / "simulation.h5")] * 2


def test_cli_writes_a_labelled_csv_and_refuses_to_overwrite(results, tmp_path):
    out = tmp_path / "campaign.csv"
    args = ["collect", str(results / "run_16MPa"), str(results / "sim"), "-o", str(out)]
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 0, r.output
    assert "run_16MPa: analysis (SYNTHETIC)" in r.output and "wrote" in r.output
    assert out.read_text().splitlines()[0] == SYNTHETIC_CSV_LINE
    table = pd.read_csv(out, comment="#")
    assert list(table["run"]) == ["run_16MPa", "sim"] and len(table.columns) == len(COLUMNS)
    before = out.read_bytes()
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 2 and "--force" in r.output and out.read_bytes() == before
    assert CliRunner().invoke(main, args + ["--force"]).exit_code == 0


def _field_run(results, tmp_path):
    """A copy of an analysed run's summary marked as a field measurement (not synthetic)."""
    d = tmp_path / "field"
    d.mkdir()
    s = json.loads((results / "run_16MPa" / "summary.json").read_text())
    s["synthetic"] = False
    (d / "summary.json").write_text(json.dumps(s))
    return d


def test_measured_rows_only_have_no_synthetic_line(results, tmp_path):
    d = _field_run(results, tmp_path)
    out = tmp_path / "t.csv"
    assert CliRunner().invoke(main, ["collect", str(d), "-o", str(out)]).exit_code == 0
    assert out.read_text().startswith("run,kind,synthetic,")


def test_a_mixed_campaign_says_which_rows_are_synthetic(results, tmp_path):
    # beside a field run, the generic line would call the field measurement synthetic too
    d = _field_run(results, tmp_path)
    out = tmp_path / "t.csv"
    r = CliRunner().invoke(main, ["collect", str(d), str(results / "sim"), "-o", str(out)])
    assert r.exit_code == 0, r.output
    first = out.read_text().splitlines()[0]
    assert first == "# SYNTHETIC DATA: " + MIXED_NOTE and first != SYNTHETIC_CSV_LINE and "," not in first
    table = pd.read_csv(out, comment="#")
    assert list(table["synthetic"]) == [False, True]


def test_bad_directories_are_one_line_errors(results, tmp_path):
    (tmp_path / "empty").mkdir()
    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "summary.json").write_text("{not json")
    cases = [([str(tmp_path / "nosuch")], "is not a directory"),
             ([str(tmp_path / "empty")], "has no summary.json"),
             ([str(tmp_path / "broken")], r"is not valid JSON \(line 1"),
             ([str(results / "sim"), str(results / "sim")], "is given twice; give each result once")]
    for dirs, message in cases:
        out = tmp_path / "t.csv"
        r = CliRunner().invoke(main, ["collect", *dirs, "-o", str(out)])
        lines = [ln for ln in r.output.splitlines() if ln.strip()]
        assert r.exit_code == 2 and len(lines) == 1 and "Traceback" not in r.output, r.output
        assert re.search(message, lines[0]), lines[0]
        assert not out.exists()
    with pytest.raises(FormatError, match="No result directories"):
        collect([])


def test_runs_with_warnings_are_counted(results, tmp_path):
    # a run whose analysis warned (here: of start-up cycles) looked like any other in the table
    d = tmp_path / "warned"
    d.mkdir()
    s = json.loads((results / "run_16MPa" / "summary.json").read_text())
    s["warnings"] = ["run.h5: the first 3 cycles ... lie off the steady level", "run.h5: P2 reads ..."]
    (d / "summary.json").write_text(json.dumps(s))
    table = collect([results / "run_16MPa", d, results / "sim"])
    # a clean simulation's summary records its warnings as [] since session 18 (the key was absent)
    assert list(table["n_warnings"]) == [0, 2, 0]
    out = tmp_path / "t.csv"
    r = CliRunner().invoke(main, ["collect", str(d), str(results / "run_16MPa"), "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert "warned: analysis (SYNTHETIC)" in r.output and "2 warnings in its summary.json" in r.output
    assert r.output.count("in its summary.json") == 1       # the run without warnings says nothing
