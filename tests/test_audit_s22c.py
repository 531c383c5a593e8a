"""Defects found by the session-22 audit (B) of messages and warnings: each test failed before its fix."""

import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import pipeline
from pipeline.analysis import analyse
from pipeline.cli import main
from pipeline.errors import AnalysisError, DrillprocWarning
from pipeline.recording import Recording
from pipeline.sim import simulate
from report_cli import assert_one_line_error


def _analyse_quietly(rec, params, **options):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = analyse(rec, params, sensitivity=False, **options)
    return res, [str(w.message) for w in caught if issubclass(w.category, DrillprocWarning)]


def test_low_rate_kink_warning_names_no_bias_direction():
    """At 10 kHz the kink-timed strikes came 8 samples early and the velocity +10.8 % high, while the
    warning said the strikes 'may be up to ~0.4 ms late and the impact velocity several % low'."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = simulate(duration=0.25, fs=10000)
    res, texts = _analyse_quietly(sim.recording, sim.params)
    truth = sim.summary["impact_velocity_m_s"]["mean"]
    assert res.summary["impact_velocity_m_s"]["mean"] > 1.05 * truth     # high, not low
    kink = [t for t in texts if "P1's expansion kink" in t and "at 10 kHz" in t]
    assert len(kink) == 1, texts
    assert "several % low" not in kink[0] and "late and the impact" not in kink[0]
    assert "either way" in kink[0] and "+10.8 % at 10 kHz" in kink[0] and "-4.4 % at 25.6 kHz" in kink[0]
    assert kink[0] in res.summary["warnings"]


def test_report_groups_rejections_keeping_channel_names():
    """The report's grouping turned 'non-finite P1/P2 samples in the cycle' into 'non-finite P…/P… samples',
    and 'P1 holds one reading' and 'P2 holds one reading' into one kind."""
    from pipeline.analysis import _reason_summary
    from pipeline.report.html import _rejections, reason_kind

    assert reason_kind("non-finite P1/P2 samples in the cycle") == "non-finite P1/P2 samples in the cycle"
    assert reason_kind("eq. 27 failed for d_1 = 3e-3 m (Table 2)") == "eq. 27 failed for d_1 = … m (Table 2)"
    assert reason_kind("P2 holds one reading (-0.090 MPa) for 2.50 ms") == "P2 holds one reading (… MPa) for … ms"
    summary = {"rejected": [{"reason": "non-finite P1/P2 samples in the cycle"}] * 2
               + [{"reason": "P1 holds one reading (1.000 MPa) for 3.10 ms"},
                  {"reason": "P2 holds one reading (0.500 MPa) for 2.00 ms"}]}
    assert _rejections(summary) == ("2 × non-finite P1/P2 samples in the cycle; 1 × P1 holds one reading (… MPa) "
                                    "for … ms; 1 × P2 holds one reading (… MPa) for … ms")
    assert _reason_summary([r["reason"] for r in summary["rejected"][2:]]) == (
        "P1 holds one reading (1.000 MPa) for 3.10 ms (1 cycle); "
        "P2 holds one reading (0.500 MPa) for 2.00 ms (1 cycle)")


# --- drillproc's own results given where a recording is expected ----------------------------------------
@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """A short simulation, its analysis (measured: the recording), a report with and without the
    simulation, a two-point sweep and a campaign table, all written by the commands themselves."""
    root = tmp_path_factory.mktemp("own_results")
    for args in (["simulate", "--duration", "0.2", "-o", root / "sim"],
                 ["analyse", root / "sim" / "simulation.h5", "-o", root / "an", "--no-figures", "--no-sensitivity"],
                 ["report", "--measured", root / "an", "--simulated", root / "sim", "-o", root / "rep"],
                 ["report", "--measured", root / "an", "-o", root / "rep_m", "--no-pdf"],
                 ["sweep", "--set", "P_in=16e6,18e6", "--duration", "0.2", "--workers", "1", "-o", root / "sw"],
                 ["collect", root / "an", root / "sim", "-o", root / "campaign.csv"]):
        result = CliRunner().invoke(main, [str(a) for a in args])
        assert result.exit_code == 0, (args, result.output)
    return root


OWN_RESULTS = [("an/summary.json", "drillproc's analysis summary"), ("sim/summary.json", "simulation summary"),
               ("an/cycles.csv", "drillproc analyse's per-cycle table"),
               ("sim/cycles.csv", "drillproc simulate's per-cycle table"),
               ("sw/sweep.csv", "drillproc sweep's table"), ("campaign.csv", "drillproc collect's campaign table"),
               ("rep/table2.csv", "Table 2"), ("rep/table2.md", "Table 2"), ("rep/report.json", "metadata"),
               ("rep/report.html", "HTML page"), ("rep/report.pdf", "PDF"), ("rep_m/results.csv", "results table"),
               ("rep_m/results.md", "results table")]


@pytest.mark.parametrize("command", ["info", "ingest", "analyse"])
@pytest.mark.parametrize("name, what", OWN_RESULTS)
def test_own_result_files_are_named_for_what_they_are(results, tmp_path, command, name, what):
    """'info DIR/summary.json' said 'Name one with --format' (no format reads it), 'info DIR/cycles.csv'
    'export the recording without' its column of strike criteria, 'info report.html' an internal error."""
    path = results / name
    args = {"info": [path], "ingest": [path, "-o", tmp_path / "x.h5"], "analyse": [path, "-o", tmp_path / "x"]}
    result = CliRunner().invoke(main, [command, *map(str, args[command])])
    assert_one_line_error(result, re.escape(f"'{path}' is "), re.escape(what), "a result, not a recording: ")
    assert "--format" not in result.output and "export" not in result.output
    if name.startswith("an/"):
        assert f"give drillproc the recording that was analysed, '{results / 'sim' / 'simulation.h5'}'" \
            in result.output
    assert not (tmp_path / "x.h5").exists() and not (tmp_path / "x").exists()


def test_sweep_signature_follows_the_sweep_table():
    from pipeline.io.own_results import _SWEEP_COLUMNS
    from pipeline.sim.sweep import METRIC_COLUMNS

    assert set(_SWEEP_COLUMNS) <= set(METRIC_COLUMNS)


def test_forced_format_on_an_own_result(results):
    result = CliRunner().invoke(main, ["info", "--format", "csv", str(results / "an" / "cycles.csv")])
    assert_one_line_error(result, "drillproc analyse's per-cycle table .cycles.csv., a result, not a recording")


def test_analysis_h5_is_refused_as_an_analysis_output(results, tmp_path):
    """'analyse DIR/analysis.h5' said 'required channels P1, P2 missing ... Map them at ingest with --channel'."""
    result = CliRunner().invoke(main, ["analyse", str(results / "an" / "analysis.h5"), "-o", str(tmp_path / "x")])
    assert_one_line_error(result, "is drillproc analyse's output .analysis.h5: the piston velocity",
                          re.escape(f"give drillproc the recording that was analysed, '{results / 'sim'}"))
    assert "--channel" not in result.output and not (tmp_path / "x").exists()
    info = CliRunner().invoke(main, ["info", str(results / "an" / "analysis.h5")])    # still shown as stored
    assert info.exit_code == 0 and "v_p" in info.output


def test_a_recording_like_a_table_is_still_read(tmp_path):
    """A CSV recording whose columns are not one of drillproc's tables, with drillproc's synthetic line first,
    is read as before."""
    from io_samples import make_recording
    from pipeline.io import writers

    rec = make_recording(n=2000)
    path = writers.write_csv(rec, tmp_path / "rec.csv")
    text = path.read_text()
    path.write_text("# SYNTHETIC DATA: simulated or constructed; not a field measurement\n" + text)
    result = CliRunner().invoke(main, ["info", str(path)])
    assert result.exit_code == 0, result.output


# --- misleading messages ----------------------------------------------------------------------------------
SAMPLE = Path(__file__).resolve().parents[1] / "sample_data" / "field_test_synthetic.h5"


@pytest.fixture(scope="module")
def sample_start():
    """The first 0.2 s of the bundled sample, in memory: {channel: Pa}, fs."""
    rec = pipeline.read(SAMPLE).to_memory()
    n = int(0.2 * rec.fs)
    return {c: np.array(rec[c][:n], dtype=np.float64) for c in rec.channel_names}, rec.fs


@pytest.mark.parametrize("channel", ["P1", "P2"])
def test_a_flat_chamber_channel_is_named_flat(sample_start, channel):
    """A constant P1 over 0.2 s with its strikes was 'less than a whole cycle ... too short to show a
    period twice'; a constant P2 'too short to show a period twice' too."""
    channels, fs = sample_start
    channels = dict(channels, **{channel: np.full(channels[channel].size, 1e6)})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(AnalysisError) as err:
            analyse(Recording(channels, fs, synthetic=True), sensitivity=False)
    text = str(err.value)
    assert f"{channel} is flat" in text and "too short" not in text and "less than a whole cycle" not in text
    if channel == "P1":
        assert "P1 is flat: it holds 1 MPa" in text and "strikes were found in P2" in text
        assert "channel_map={'P1': '<source name>'}" in text
        assert "--channel P1=<source name>" in err.value.cli_message


def test_a_recording_shorter_than_two_shortest_periods_says_so(sample_start):
    """500 samples at 204.8 kHz: 'no periodic pattern between 2.5 ms and 1.22 ms', an empty range."""
    channels, fs = sample_start
    with pytest.raises(AnalysisError) as err:
        analyse(Recording({c: x[:500] for c, x in channels.items()}, fs, synthetic=True), sensitivity=False)
    text = str(err.value)
    assert "between 2.5 ms and" not in text
    assert "the 2.44 ms recorded are shorter than twice the shortest period searched (5 ms)" in text


def _export_from(tmp_path, t0):
    """A CSV export of 2000 samples whose time column starts at ``t0`` s."""
    from io_samples import make_recording
    from pipeline.io import writers

    path = writers.write_csv(make_recording(n=2000), tmp_path / f"clock_{t0:g}.csv")
    lines = path.read_text().splitlines()
    k = 2 if lines[0].startswith("#") else 1          # the synthetic label line, then the names row
    body = [f"{float(ln.split(',', 1)[0]) + t0:.9f},{ln.split(',', 1)[1]}" for ln in lines[k:]]
    path.write_text("\n".join(lines[:k] + body) + "\n")
    return path


@pytest.mark.parametrize("option, value, hint", [("--start", "3.005", "--start 0.005"),
                                                 ("--stop", "3.009", "--stop 0.009")])
def test_a_window_on_the_exports_clock_is_explained(tmp_path, option, value, hint):
    """An export whose clock starts at 3.0 s: '--start 3.005' was refused as past the 0.0098 s recording
    without saying that --start counts from the first sample."""
    path = _export_from(tmp_path, 3.0)
    args = ["analyse", str(path), "-o", str(tmp_path / "a"), option, value]
    result = CliRunner().invoke(main, args + (["--start", "0"] if option == "--stop" else []))
    assert_one_line_error(result, "but the recording lasts 0.0097656",
                          re.escape(f"counts from the recording's first sample, while the export's time column "
                                    f"starts at 3 s: for {value} s on the export's clock give {hint}."))
    far = CliRunner().invoke(main, ["analyse", str(path), "-o", str(tmp_path / "a"), "--start", "5"])
    assert_one_line_error(far, "but the recording lasts")
    assert "export's clock" not in far.output                     # not within the export's span: no hint
    plain = CliRunner().invoke(main, ["analyse", str(_export_from(tmp_path, 0.0)), "-o", str(tmp_path / "a"),
                                      "--start", "0.005", "--stop", "0.001"])
    assert "export's clock" not in plain.output


def test_a_report_inside_its_input_directory_is_refused(results, tmp_path):
    """'report --measured A -o A/rep' was accepted; 'analyse REC -o A --force' then refused A as 'holding
    files drillproc did not write (rep)', and replacing A would have deleted the report."""
    for flag, d in (("--measured", "an"), ("--simulated", "sim")):
        out = results / d / "rep"
        result = CliRunner().invoke(main, ["report", "--measured", str(results / "an"), "--simulated",
                                           str(results / "sim"), "-o", str(out), "--no-pdf"])
        kind = "analysis" if d == "an" else "simulation"
        assert_one_line_error(result, f"Refusing to write the report to '{re.escape(str(out))}': it lies inside the "
                              f"{kind} directory", "Give a directory outside it, e.g. -o .*_report")
        assert not out.exists()


# --- P3/P4 units ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("channel, key", [("P3", "valve_left"), ("P4", "valve_right")])
def test_a_valve_chamber_in_the_wrong_unit_is_warned_of(sample_start, channel, key):
    """P3 in bar labelled MPa (10x: 185 MPa) drew only 'P3 reads -0.900 MPa ... its zero is probably offset by
    about -0.81 MPa': P1 and P2 had a unit check, P3 and P4 none."""
    channels, fs = sample_start
    channels = dict(channels, **{channel: channels[channel] * 10.0})
    res, texts = _analyse_quietly(Recording(channels, fs, synthetic=True), None)
    unit = [t for t in texts if f"{channel} ({key.replace('_', ' ')} chamber) reaches" in t]
    assert len(unit) == 1, texts
    assert "probably in the wrong unit (values in bar labelled MPa:" in unit[0]
    assert f"re-ingest with units={{'{channel}': '<unit>'}}" in unit[0]
    # (summary.warnings in the CLI's words, as summary.json keeps them)
    assert unit[0].replace(f"units={{'{channel}': '<unit>'}}", f"--unit {channel}=<unit>") in res.summary["warnings"]
    assert not any(f"{channel} reads" in t and "zero is probably offset" in t for t in texts), texts
    assert np.isnan(res.cycles[f"cavitation_{key}_ms"]).all()
    assert f"{key}_ms_per_cycle" not in res.summary["cavitation"]
    plain, plain_texts = _analyse_quietly(Recording(sample_start[0], fs, synthetic=True), None)
    assert not any("wrong unit" in t for t in plain_texts)
    assert res.summary["impact_velocity_m_s"]["mean"] == plain.summary["impact_velocity_m_s"]["mean"]
