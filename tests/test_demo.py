"""drillproc demo: its output-directory rules, the missing-sample message, and a smoke run on a short cut."""

from __future__ import annotations

import csv
import json
import re

import numpy as np
import pytest
from click.testing import CliRunner

from pipeline import read
from pipeline.cli import main
from pipeline.demo import MARKER, SAMPLE_TEXT, DemoError, find_sample, prepare_output, sample_dir
from pipeline.errors import UnsafeOutputError

SHORT_S = 0.35          # ~14 cycles at ~42 Hz


@pytest.fixture(scope="module")
def short_sample(tmp_path_factory):
    """The first SHORT_S seconds of the bundled sample, written back in the Testlab text format."""
    from pipeline import Recording
    from pipeline.io.writers import write_testlab_text

    src = find_sample()
    with read(src) as rec:
        n = int(SHORT_S * rec.fs)
        names = ["P1", "P2", "P3", "P4"]
        cut = Recording({k: rec.get(k, 0, n) for k in names}, rec.fs, [rec.info[k] for k in names],
                        header=rec.header, synthetic=rec.synthetic)
    path = tmp_path_factory.mktemp("demo_sample") / "short.txt.gz"
    write_testlab_text(cut, path, unit="bar", precision=8)
    return path


def test_the_sample_is_found_from_the_package_location():
    import pipeline
    from pathlib import Path

    assert sample_dir() == Path(pipeline.__file__).resolve().parents[1] / "sample_data"
    assert find_sample() == sample_dir() / SAMPLE_TEXT
    assert find_sample().is_file()


def test_missing_sample_is_one_clear_line(tmp_path, monkeypatch):
    import pipeline.demo

    monkeypatch.setattr(pipeline.demo, "sample_dir", lambda: tmp_path / "nowhere")
    with pytest.raises(DemoError, match="sample recording .* is missing.*pip install -e"):
        find_sample()
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(main, ["demo"])
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("drillproc: error: ") and "sample_data" in lines[0]
    assert not (tmp_path / "reports").exists()
    with pytest.raises(DemoError, match="does not exist"):
        find_sample(tmp_path / "nope.txt")


def test_output_rules(tmp_path):
    # absent: fine, nothing moved aside
    assert prepare_output(tmp_path / "new", force=False) is None
    # the demo's own output (marker) is moved aside, to be deleted when the new run completes
    own = tmp_path / "own"
    own.mkdir()
    (own / MARKER).write_text("{}")
    (own / "old.txt").write_text("old")
    aside = prepare_output(own, force=False)
    assert not own.exists() and (aside / "old.txt").read_text() == "old"
    # an empty directory holds nothing to lose
    empty = tmp_path / "empty"
    empty.mkdir()
    assert prepare_output(empty, force=False) is not None and not empty.exists()
    # somebody else's directory is never replaced: --force replaced it (session 19)
    other = tmp_path / "other"
    other.mkdir()
    (other / "precious.txt").write_text("keep")
    for force in (False, True):
        with pytest.raises(DemoError, match="not written by drillproc demo.*nor by any drillproc command"):
            prepare_output(other, force=force)
    assert (other / "precious.txt").read_text() == "keep"
    # another command's output needs --force, and is not replaced while the user's files are beside it
    (other / "summary.json").write_text("{}")
    with pytest.raises(DemoError, match="not written by drillproc demo.*pass force=True to replace it, or choose "
                                        "another directory as out_dir") as caught:      # run_demo's own arguments
        prepare_output(other, force=False)
    assert caught.value.cli_message.endswith("pass --force to replace it, or choose another directory with --output.")
    with pytest.raises(UnsafeOutputError, match=r"holding files drillproc did not write \(precious\.txt\)"):
        prepare_output(other, force=True)
    (other / "precious.txt").unlink()
    prepare_output(other, force=True)
    assert not other.exists()
    # a file in the way is never replaced, not even with force (it was, on force: session 25's audit)
    f = tmp_path / "file"
    f.write_text("x")
    for force in (False, True):
        with pytest.raises(UnsafeOutputError, match="it is a file, and this output is a directory") as caught:
            prepare_output(f, force=force)
        assert "(--force replaces an earlier output directory, never a file)" in caught.value.cli_message
    assert f.read_text() == "x"


def test_failed_demo_puts_the_previous_output_back(tmp_path, monkeypatch, short_sample):
    import pipeline.demo

    monkeypatch.chdir(tmp_path)
    out = tmp_path / "reports" / "demo"
    out.mkdir(parents=True)
    (out / MARKER).write_text('{"status": "complete"}')
    (out / "previous.txt").write_text("from the last good run")

    def broken(*args, **kwargs):
        raise pipeline.demo.DemoError("simulated failure in a step")

    monkeypatch.setattr(pipeline.demo, "_run_steps", lambda out_dir, *a: (out_dir.mkdir(parents=True),
                                                                          (out_dir / "half.txt").write_text("x"),
                                                                          broken()))
    result = CliRunner().invoke(main, ["demo", "--sample", str(short_sample), "--no-pdf"])
    assert result.exit_code != 0 and "simulated failure" in result.output
    assert (out / "previous.txt").read_text() == "from the last good run"
    assert not (out / "half.txt").exists()
    assert sorted(p.name for p in out.parent.iterdir()) == ["demo"]     # nothing left aside


def test_demo_refuses_a_sample_inside_its_output(tmp_path, monkeypatch, short_sample):
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "reports" / "demo"
    out.mkdir(parents=True)
    (out / MARKER).write_text("{}")
    inside = out / "recording.txt.gz"
    inside.write_bytes(short_sample.read_bytes())
    result = CliRunner().invoke(main, ["demo", "--sample", str(inside), "--no-pdf"])
    assert result.exit_code != 0 and "holds the input" in result.output
    assert inside.read_bytes() == short_sample.read_bytes()


def test_demo_refuses_a_foreign_directory_from_the_cli(tmp_path, monkeypatch, short_sample):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "reports" / "demo").mkdir(parents=True)
    (tmp_path / "reports" / "demo" / "notes.txt").write_text("mine")
    result = CliRunner().invoke(main, ["demo", "--sample", str(short_sample)])
    assert result.exit_code == 2
    assert "not written by drillproc demo" in result.output and "move those files out" in result.output
    assert (tmp_path / "reports" / "demo" / "notes.txt").read_text() == "mine"
    result = CliRunner().invoke(main, ["demo", "--sample", str(short_sample), "--force"])
    assert result.exit_code == 2 and "nor by any drillproc command" in result.output
    assert (tmp_path / "reports" / "demo" / "notes.txt").read_text() == "mine"


def _variant(short_sample, path, channels):
    """The short sample with its channels renamed or exchanged: ``channels`` {new name: old name}."""
    from pipeline import ChannelInfo, Recording
    from pipeline.io.writers import write_testlab_text

    with read(short_sample) as rec:
        cut = Recording({new: rec[old] for new, old in channels.items()}, rec.fs,
                        [ChannelInfo(new, "Pa") for new in channels], header=rec.header, synthetic=rec.synthetic)
    write_testlab_text(cut, path, unit="bar", precision=8)
    return path


def _one_line_error(result) -> str:
    assert result.exit_code == 2, result.output
    last = result.output.strip().splitlines()[-1]
    assert last.startswith("drillproc: error: ") and "Traceback" not in result.output
    return last


@pytest.mark.parametrize("case, channels, step", [
    ("unmapped", {"ch1": "P1", "ch2": "P2", "ch3": "P3", "ch4": "P4"}, "ingest"),
    ("swapped", {"P1": "P2", "P2": "P1", "P3": "P3", "P4": "P4"}, "analyse"),
])
def test_a_failed_step_names_the_sample_and_the_commands_that_have_the_options(
        tmp_path, monkeypatch, short_sample, case, channels, step):
    """A step's message named the demo's recording.h5 (removed with the failed run) and advised
    --channel / --params, options drillproc demo does not have."""
    monkeypatch.chdir(tmp_path)
    sample = _variant(short_sample, tmp_path / f"{case}.txt", channels)
    result = CliRunner().invoke(main, ["demo", "--sample", f"{case}.txt", "-o", "d", "--no-pdf"])
    line = _one_line_error(result)
    assert f"the demo stopped at its {step} step" in line
    assert "recording.h5" not in line
    assert re.search(rf"step(?: on the sample)?: '?{case}\.txt'?: ", line), line     # the file the user gave
    assert f"'drillproc ingest {case}.txt --channel P1=<source name> ... -o REC.h5'" in line
    assert "'drillproc demo --sample REC.h5'" in line and "has none of their options (--format, --channel" in line
    assert not (tmp_path / "d").exists() and sample.is_file()


@pytest.mark.parametrize("content, advice", [(b"", False), (b"hello\nworld\n", True)])
def test_an_unreadable_sample_gets_the_options_advice_only_where_an_option_helps(tmp_path, monkeypatch, content,
                                                                                 advice):
    """An empty sample drew the --channel advice, which no option of the steps could act on (session 18)."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.txt").write_bytes(content)
    line = _one_line_error(CliRunner().invoke(main, ["demo", "--sample", "s.txt", "-o", "d", "--no-pdf"]))
    assert "the demo stopped at its ingest step" in line
    assert ("is empty (0 bytes)" in line) != advice and ("Name one with --format" in line) == advice
    assert ("has none of their options" in line) == advice, line
    assert not (tmp_path / "d").exists()


def test_demo_smoke_on_a_short_cut(tmp_path, monkeypatch, short_sample):
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    result = runner.invoke(main, ["demo", "--sample", str(short_sample), "--no-pdf"])
    assert result.exit_code == 0, result.output
    for step in ("[1/4] ingest", "[2/4] analyse", "[3/4] simulate", "[4/4] report"):
        assert step in result.output
    assert "report: reports/demo/report/report.html" in result.output
    demo = tmp_path / "reports" / "demo"
    marker = json.loads((demo / MARKER).read_text())
    assert marker["status"] == "complete" and set(marker["steps"]) == {"ingest", "analyse", "simulate", "report"}
    for path in ("recording.h5", "analysis/summary.json", "analysis/cycles.csv", "analysis/analysis.h5",
                 "simulation/summary.json", "simulation/simulation.h5", "report/table2.csv", "report/table2.md",
                 "report/report.html"):
        assert (demo / path).is_file(), path
    with open(demo / "report" / "table2.csv", newline="") as fh:
        assert fh.readline().startswith("# SYNTHETIC DATA: the measured input is model-generated or constructed and "
                                        "the simulated input is model output")
        rows = list(csv.DictReader(fh))
    measured = json.loads((demo / "analysis" / "summary.json").read_text())
    simulated = json.loads((demo / "simulation" / "summary.json").read_text())
    assert measured["synthetic"] is True and simulated["synthetic"] is True
    assert float(rows[0]["measured"]) == pytest.approx(measured["impact_velocity_m_s"]["mean"], rel=1e-9)
    assert float(rows[0]["simulated"]) == pytest.approx(simulated["impact_velocity_m_s"]["mean"], rel=1e-9)
    assert measured["n_cycles"] >= 8
    # the export's units and labels, which only recording.h5 kept (session 25's output audit)
    channels = {c["name"]: c for c in measured["source"]["channels"]}
    assert {k: channels["P2"][k] for k in ("unit", "original_unit")} == {"unit": "Pa", "original_unit": "bar"}
    assert set(channels) == {"P1", "P2", "P3", "P4"} and all(c["source_name"] for c in channels.values())
    html = (demo / "report" / "report.html").read_text()
    assert "channels: P1 [Pa] from bar" in html and "; P2 [Pa] from bar" in html
    assert 'id="synthetic-banner"' in html
    # what the "measured" recording is, in its own words, and what the comparison can show (session 18:
    # a reviewer read the demo's error rates as a validation of the model)
    banner = html[html.index('id="synthetic-banner"'):html.index("</div>", html.index('id="synthetic-banner"'))]
    assert "The measured recording says of itself: &quot;generated by drillproc" in banner, banner
    assert "return pressure 1.500 MPa, rock stiffness 0.330 GN/m" in banner
    assert "validate neither the model nor its parameters" in banner
    report = json.loads((demo / "report" / "report.json").read_text())
    assert report["synthetic_detail"].startswith("The measured recording says of itself:")
    assert "Measured pressures not shown" not in html
    # re-running replaces the demo's own output without --force; an ingested recording is a sample too
    # (what a failed step's message advises: drillproc ingest SAMPLE --channel ... -o REC.h5, then demo)
    import shutil

    shutil.copy(demo / "recording.h5", tmp_path / "REC.h5")
    (demo / "stale.txt").write_text("from an older run")
    again = runner.invoke(main, ["demo", "--sample", "REC.h5", "--no-pdf"])
    assert again.exit_code == 0, again.output
    assert not (demo / "stale.txt").exists()
    again_measured = json.loads((demo / "analysis" / "summary.json").read_text())
    assert again_measured["impact_velocity_m_s"]["mean"] == pytest.approx(measured["impact_velocity_m_s"]["mean"],
                                                                          rel=1e-12)


def test_demo_of_a_two_channel_unmarked_recording(tmp_path, monkeypatch, short_sample):
    """A --sample with P1 and P2 only was refused at ingest (P3, P4 required), and the closing line called
    any sample SYNTHETIC while the report said "a field measurement" (session 19's reviews)."""
    monkeypatch.chdir(tmp_path)
    with read(short_sample) as rec:
        t = np.arange(rec.n_samples) / rec.fs
        rows = ["Time [s],P1 [bar],P2 [bar]"] + [f"{a:.9f},{b / 1e5:.6f},{c / 1e5:.6f}"
                                                 for a, b, c in zip(t, rec["P1"], rec["P2"])]
    (tmp_path / "p12.csv").write_text("\n".join(rows) + "\n")
    result = CliRunner().invoke(main, ["demo", "--sample", "p12.csv", "-o", "d", "--no-pdf"])
    assert result.exit_code == 0, result.output
    assert "The sample is not marked synthetic (a measurement); the simulation is synthetic." in result.output
    html = (tmp_path / "d" / "report" / "report.html").read_text()
    assert "Measured pressures not shown: the measured recording holds none of P3, P4." in html
