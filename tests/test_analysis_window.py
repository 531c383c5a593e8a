"""``analyse(..., window=(start_s, stop_s))`` and ``drillproc analyse --start/--stop``: a part of the
recording, reported in the whole recording's samples and times."""

import json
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


@pytest.fixture(scope="module")
def with_transient():
    from pipeline.sim.simulate import simulate

    sim = simulate(duration=0.4, include_transient=True)
    assert sim.success, sim.message
    return sim


def test_window_leaves_out_the_start_up_transient(with_transient):
    """The whole run mixes the start-up cycles into the mean; the window past them gives the steady
    value, with the strikes and cycle times of the whole recording."""
    sim = with_transient
    rec = sim.recording
    steady_s = float(rec.header["steady_from_s"]) - 2e-3     # 2 ms before the first steady strike
    truth = rec.events["strikes"]
    with pytest.warns(DrillprocWarning, match="start-up of percussion") as caught:
        whole = analyse(rec, sim.params, sensitivity=False)
    part = analyse(rec, sim.params, sensitivity=False, window=(steady_s, None))      # (no warning: steady)
    a = int(round(steady_s * rec.fs))
    # the window's strikes are the whole recording's strikes after its start, same sample indices
    assert np.array_equal(part.strikes, whole.strikes[whole.strikes >= a])
    assert np.max(np.abs(part.strikes - truth[truth >= a])) <= 2
    assert part.cycles.start_sample.min() >= a
    np.testing.assert_allclose(part.cycles.start_time_s, part.cycles.start_sample / rec.fs)
    # the same cycles give the same velocities as in the whole analysis
    same = whole.cycles.set_index("start_sample").loc[part.cycles.start_sample]
    np.testing.assert_allclose(part.cycles.impact_velocity_m_s.to_numpy(), same.impact_velocity_m_s.to_numpy(),
                               rtol=1e-9)
    # and the mean is the steady one (the simulator's own summary is of steady cycles)
    steady = sim.summary["impact_velocity_m_s"]["mean"]
    assert part.summary["impact_velocity_m_s"]["mean"] == pytest.approx(steady, rel=2e-3)
    assert whole.summary["n_cycles"] > part.summary["n_cycles"]
    # traces stay aligned with the whole recording, NaN before the window
    assert part.velocity.size == rec.n_samples and np.all(np.isnan(part.velocity[:a]))
    k = int(part.cycles.start_sample.iloc[1]) + 100
    assert part.velocity[k] == pytest.approx(whole.velocity[k], rel=1e-9)
    w = part.summary["window"]
    assert w["start_sample"] == a and w["stop_sample"] == rec.n_samples
    first = part.summary["rejected"][0]
    assert first["start_time_s"] == pytest.approx(a / rec.fs) and "window starts mid-cycle" in first["reason"]
    # the whole analysis named the start-up, and the --start it proposed gives the steady cycles
    message = caught[0].message.cli_message
    assert message in whole.summary["warnings"]         # (in the CLI's words, as summary.json keeps them)
    suggested = float(re.search(r"re-run with --start (\d+\.\d+)", message).group(1))
    assert f"re-run with window=({suggested:.3f}, None)" in str(caught[0].message)
    proposed = analyse(rec, sim.params, sensitivity=False, window=(suggested, None))
    share = 100.0 * (whole.summary["impact_velocity_m_s"]["mean"] / proposed.summary["impact_velocity_m_s"]["mean"] - 1)
    assert share < -0.2 and f"mean impact velocity is {share:+.2f} %" in message
    assert abs(proposed.cycles.start_time_s.iloc[0] - float(rec.header["steady_from_s"])) <= 2 / rec.fs
    assert proposed.summary["impact_velocity_m_s"]["mean"] == pytest.approx(steady, rel=2e-3)
    assert proposed.summary["warnings"] == []


@pytest.mark.parametrize("before", [0, 5, 10, 20, 60])
def test_recording_starting_at_a_strike(with_transient, before):
    """A window (or recording) that starts within a few samples of a strike, its rear chamber at the
    floor: the kink lies before the slope windows can see it. Timed from the late P2 onset (or the
    first knee the windows reach) that cycle's impact velocity was 0.8-1.2 % low; now the strike is
    dropped, or timed from the kink once 20 samples (~3 slope windows) precede it."""
    sim = with_transient
    rec = sim.recording
    truth = rec.events["strikes"]
    s0 = int(truth[3])
    res = analyse(rec, sim.params, sensitivity=False, window=((s0 - before) / rec.fs, None))
    true_impact = -rec["v_p"][res.cycles.end_sample.to_numpy() - 1]
    np.testing.assert_allclose(res.cycles.impact_velocity_m_s, true_impact, rtol=1e-3)
    assert np.max(np.abs(res.strikes - truth[truth >= s0][-res.strikes.size:])) <= 2
    dropped = [r for r in res.summary["detector"]["rejected_candidates"] if "from the start of the recording" in r["reason"]]
    assert (res.strikes[0] == s0) == (not dropped)


@pytest.mark.parametrize("window, match", [((2.0, None), r"starts at 2 s, but the recording lasts 0\.4"),
                                           # was cut to the recording's end without a word
                                           ((0.1, 5.0), r"stops at 5 s, but the recording lasts 0\.4\d* s\. "
                                                        r"Choose stop_s of window=\(start_s, stop_s\) at most "
                                                        r"that, or None"),
                                           ((0.3, 0.2), r"not an interval"),
                                           ((-0.1, 0.2), r"not an interval"),
                                           # was "P1 holds no finite sample ... check the export"
                                           ((0.2, 0.2000001), r"the window 0\.2 to 0\.2000001 s holds 0 samples at "
                                                              r"204800 Hz; give a window of at least three cycles")])
def test_window_outside_the_recording_is_refused(with_transient, window, match):
    with pytest.raises(AnalysisError, match=match):
        analyse(with_transient.recording, with_transient.params, sensitivity=False, window=window)


def test_cli_start_stop(with_transient, tmp_path):
    path = tmp_path / "rec.h5"
    with_transient.recording.write(path)
    out = tmp_path / "res"
    r = CliRunner().invoke(main, ["analyse", str(path), "-o", str(out), "--no-sensitivity", "--no-figures",
                                  "--start", "0.1", "--stop", "0.35"])
    assert r.exit_code == 0, r.output
    assert "in 0.1-0.35 s" in r.output
    s = json.loads((out / "summary.json").read_text())
    assert s["window"]["start_s"] == pytest.approx(0.1) and s["window"]["stop_s"] == pytest.approx(0.35)
    assert s["history"][-1]["options"]["window_s"] == pytest.approx([0.1, 0.35])
    r = CliRunner().invoke(main, ["analyse", str(path), "-o", str(tmp_path / "r2"), "--start", "5"])
    assert r.exit_code == 2 and r.output.count("\n") == 1 and "--start" in r.output


def test_report_names_the_analysed_window(with_transient):
    from pipeline.report.provenance import source_lines

    res = analyse(with_transient.recording, with_transient.params, sensitivity=False, window=(0.1, 0.35))
    lines = source_lines(res.summary)
    assert any(ln.startswith("analysed window: 0.1 to 0.35 s of the recording (0.4") for ln in lines)
    with pytest.warns(DrillprocWarning, match="start-up"):
        whole = analyse(with_transient.recording, with_transient.params, sensitivity=False)
    # the whole recording is said too (session 8: a reviewer could not tell it from 'not recorded')
    assert [ln for ln in source_lines(whole.summary) if "window" in ln] == ["analysed window: the whole recording"]


def test_a_window_too_short_is_named_and_its_strike_timed_on_the_recording_clock():
    """--start 0.5 --stop 0.52 was refused as "the recording lasts 0.02 s", and --start 1.19 as "Only one
    strike found ... (at 0.0075 s)" for a strike at 1.1975 s of the recording (session 19's ingest review)."""
    rec = pipeline.read(Path(__file__).resolve().parents[1] / "sample_data" / "field_test_synthetic.h5")
    with pytest.raises(AnalysisError, match=r"the window analysed \(0\.5-0\.52 s of the recording\) lasts 0\.02 s"):
        analyse(rec, sensitivity=False, window=(0.5, 0.52))
    with pytest.raises(AnalysisError, match=r"Only one strike found in channel P2 of .* \(at 1\.1975 s\)"):
        analyse(rec, sensitivity=False, window=(1.19, None))
    with pytest.raises(AnalysisError, match=r"the window analysed \(0\.5-0\.545 s of the recording\) lasts 0\.045 s: "
                                            r"analyse a longer window"):
        analyse(rec, sensitivity=False, window=(0.5, 0.545))


def test_a_window_of_the_whole_recording_is_no_window(with_transient, tmp_path):
    """'--start 0 --stop <the end>' gave the summary a window and the report "window 0–0.4 s of the 0.4 s
    recording" (session 21): to within one sample at each end it is the whole recording, analysed as such."""
    from pipeline.report.provenance import analysed_window, source_lines

    rec, params = with_transient.recording, with_transient.params
    end = rec.n_samples / rec.fs
    with pytest.warns(DrillprocWarning, match="start-up"):
        whole = analyse(rec, params, sensitivity=False)
    for window in ((0.0, None), (0.0, end), (1 / rec.fs, end - 1 / rec.fs), (0.0, end + 0.8 / rec.fs)):
        with pytest.warns(DrillprocWarning, match="start-up"):
            res = analyse(rec, params, sensitivity=False, window=window)
        assert "window" not in res.summary, window
        assert np.array_equal(res.strikes, whole.strikes)
        assert res.summary["impact_velocity_m_s"] == whole.summary["impact_velocity_m_s"]
        assert [ln for ln in source_lines(res.summary) if "window" in ln] == ["analysed window: the whole recording"]
    with pytest.raises(AnalysisError, match="but the recording lasts"):     # more than a sample past the end
        analyse(rec, params, sensitivity=False, window=(0.0, end + 1.2 / rec.fs))
    # two samples in is a window, as before
    with pytest.warns(DrillprocWarning, match="start-up"):
        part = analyse(rec, params, sensitivity=False, window=(2 / rec.fs, None))
    assert part.summary["window"]["start_sample"] == 2 and analysed_window(part.summary) == part.summary["window"]
    # a summary.json written before, with a window of the whole recording, is read as the whole recording
    legacy = {"window": {"start_s": 0.0, "stop_s": end, "start_sample": 0, "stop_sample": rec.n_samples,
                         "recording_duration_s": end}}
    assert analysed_window(legacy) is None
    assert [ln for ln in source_lines(legacy) if "window" in ln] == []
    from types import SimpleNamespace

    from pipeline.report import read_first
    from pipeline.report.provenance import analysed_text

    measured = SimpleNamespace(summary={**legacy, "source": {"file": "rec.h5"}}, recording=None)
    assert read_first({"measured": measured}, compared=False) == []              # no "Analysed: ... window" note
    assert analysed_text(measured) == "rec.h5, the whole recording"
    measured.summary["window"] = dict(part.summary["window"])
    assert read_first({"measured": measured}, compared=False)[0].startswith("Analysed: rec.h5, window 9.76563e-06–")
    # the CLI's line names no window either
    path = tmp_path / "rec.h5"
    rec.write(path)
    with warnings.catch_warnings():
        warnings.simplefilter("always", DrillprocWarning)          # (the start-up's, which the CLI prints)
        r = CliRunner().invoke(main, ["analyse", str(path), "-o", str(tmp_path / "res"), "--no-sensitivity",
                                      "--no-figures", "--start", "0", "--stop", f"{end:.9g}"])
    assert r.exit_code == 0, r.output
    assert re.search(r"kW -> ", r.output) and " in 0-" not in r.output, r.output
    assert "window" not in json.loads((tmp_path / "res" / "summary.json").read_text())
