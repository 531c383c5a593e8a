"""Fresh-eyes audit of the Python API (session 9): typical mistakes a test engineer makes in a
notebook get a DrillprocError with a one-line message, not a TypeError / OSError / AttributeError
from deep inside; documented names work as the README shows them."""

from __future__ import annotations

import numpy as np
import pytest

import pipeline
from pipeline.errors import ArgumentError, ChannelError, ClosedRecordingError, DrillprocError


def _memory_recording(n=1000, fs=204800.0):
    return pipeline.Recording({"P1": np.zeros(n), "P2": np.arange(n, dtype=np.float64)}, fs)


@pytest.fixture
def canonical(tmp_path):
    path = tmp_path / "rec.h5"
    _memory_recording().write(path)
    return path


# --- Recording ----------------------------------------------------------------------------------
def test_closed_recording_raises_closed_error_naming_file(canonical):
    rec = pipeline.read(canonical)
    rec.close()
    with pytest.raises(ClosedRecordingError, match=r"rec\.h5' was closed; channel 'P2'"):
        rec.get("P2", 0, 5)
    with pytest.raises(ClosedRecordingError):
        rec["P1"]
    with pytest.raises(ClosedRecordingError):
        rec.to_memory()
    assert isinstance(ClosedRecordingError("x"), ValueError)
    assert rec.n_samples == 1000 and rec.fs == 204800.0      # the metadata stay


def test_closed_by_with_block(canonical):
    with pipeline.read(canonical) as rec:
        assert rec.get("P2", 3, 5).tolist() == [3.0, 4.0]
    with pytest.raises(ClosedRecordingError):
        rec["P2"]


def test_with_block_closes_file_on_exception(canonical):
    with pytest.raises(RuntimeError):
        with pipeline.read(canonical) as rec:
            raise RuntimeError("inside")
    assert rec._h5file is None
    with open(canonical, "r+b"):      # not held open by h5py
        pass


@pytest.mark.parametrize("start, stop", [(1.5, 2.5), (0, 2.0), (np.float64(1.0), None), (True, 3)])
def test_get_with_times_instead_of_samples(start, stop):
    rec = _memory_recording()
    with pytest.raises(ArgumentError, match=r"is not a sample index \(int\); for a time t in s give "
                                            r"int\(round\(t \* rec\.fs\)\)"):
        rec.get("P2", start, stop)


def test_get_accepts_numpy_integers():
    rec = _memory_recording()
    assert rec.get("P2", np.int64(3), np.int32(5)).tolist() == [3.0, 4.0]


@pytest.mark.parametrize("key", [0, slice(0, 10), ("P1", "P2")])
def test_getitem_not_a_channel_name(key):
    rec = _memory_recording()
    with pytest.raises(ArgumentError, match=r"Channels are named by strings \('P1', 'P2'\)"):
        rec[key]


def test_getitem_wrong_channel_name_lists_channels():
    with pytest.raises(ChannelError, match=r"No channel 'p2' in the recording; channels present: P1, P2\."):
        _memory_recording()["p2"]


def test_to_memory_shares_nothing_with_the_original():
    rec = _memory_recording()
    rec.events["strikes"] = np.array([1, 2])
    rec.header["Run"] = "1"
    copy = rec.to_memory()
    copy["P2"][0] = 99.0
    copy.events["strikes"][0] = 7
    copy.header["Run"] = "2"
    copy.info["P2"].unit = "bar"
    assert rec["P2"][0] == 0.0
    assert rec.events["strikes"].tolist() == [1, 2]
    assert rec.header["Run"] == "1"
    assert rec.info["P2"].unit == "Pa"


def test_to_memory_of_file_recording_survives_close(canonical):
    with pipeline.read(canonical) as rec:
        mem = rec.to_memory()
    assert mem.get("P2", 10, 12).tolist() == [10.0, 11.0]


# --- pipeline.read ------------------------------------------------------------------------------
def test_read_unknown_option_is_refused_not_ignored(canonical, tmp_path):
    csv = tmp_path / "scope.csv"
    csv.write_text("time [s],P1 [bar],P2 [bar]\n" + "".join(f"{i / 1e5:.6f},{i % 7},{i % 5}\n" for i in range(200)))
    assert pipeline.read(csv).n_samples == 200
    for path in (csv, canonical):
        with pytest.raises(ArgumentError, match=r"unknown option chanel_map\. Known options: channel_map, units"):
            pipeline.read(path, chanel_map={"P1": "a"})


def test_read_options_on_a_canonical_recording_are_refused(canonical):
    with pytest.raises(ArgumentError, match=r"rec\.h5' is a drillproc recording, read as stored: fs applies to "
                                            r"exports only"):
        pipeline.read(canonical, fs=1000.0)
    with pytest.raises(ArgumentError, match=r"read as stored: channel_map, ambient apply"):
        pipeline.read(canonical, channel_map={"P1": "P2"}, ambient=1.0e5)
    # the defaults and the tolerance flags (drillproc info passes them for any file) are no options
    with pipeline.read(canonical, fs=None, allow_gaps=True, ambiguous="keep", ambient="keep") as rec:
        assert rec.fs == 204800.0


@pytest.mark.parametrize("bad", [5, None, ["a.h5"]])
def test_read_path_of_wrong_type(bad):
    with pytest.raises(ArgumentError, match=r"pipeline\.read: path must be a file name \(str or Path\)"):
        pipeline.read(bad)


# --- parameters ------------------------------------------------------------------------------------
def test_load_params_wrong_types():
    with pytest.raises(ArgumentError, match=r"load_params: path must be a TOML file name"):
        pipeline.load_params({"m_p": 20.0})
    with pytest.raises(ArgumentError, match=r"overrides must be a dict"):
        pipeline.load_params(overrides=[("m_p", 20.0)])
    assert pipeline.load_params(overrides={"m_p": 20.0}).m_p == 20.0


def test_simulate_params_dict_is_an_argument_error_before_any_work():
    from pipeline.sim import simulate

    with pytest.raises(ArgumentError, match=r"params must be None, a TOML file name or a DrillParams .*"
                                            r"overrides=\{name: value\}"):
        simulate({"m_p": 20.0}, duration=0.01)


@pytest.mark.parametrize("sets, match", [
    ("delta=1e-4,2e-4", r"sets must be a dict of parameter name -> list of values"),
    ({"delta": 1e-4}, r"the values of 'delta' must be a list, e.g. \{'delta': \[0\.0001\]\}"),
    ({"delta": "1e-4,2e-4"}, r"the values of 'delta' must be a list"),
])
def test_sweep_sets_of_wrong_shape(sets, match):
    from pipeline.sim import sweep

    with pytest.raises(ArgumentError, match=match):
        sweep(sets, duration=0.01)


@pytest.mark.parametrize("workers", [0, -1, 1.5])
def test_sweep_workers(workers):
    from pipeline.sim import sweep

    with pytest.raises(ArgumentError, match=r"workers must be a whole number >= 1"):
        sweep({"delta": [1e-4]}, duration=0.01, workers=workers)


# --- analyse ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, match", [
    (dict(rec="rec.h5"), r"rec must be a pipeline\.Recording, not str\. Read the file first"),
    (dict(rec=np.zeros(10)), r"rec must be a pipeline\.Recording, not ndarray\. Wrap arrays"),
    (dict(params={"m_p": 7.9}), r"params must be a DrillParams or a TOML file name, not dict: use "
                                r"pipeline\.load_params\(path\)"),
    (dict(window=0.2), r"window must be a pair \(start_s, stop_s\) in s"),
    (dict(window=(0.1, 0.2, 0.3)), r"window must be a pair"),
    (dict(window=("0.1", None)), r"must hold numbers of seconds"),
])
def test_analyse_argument_errors(kwargs, match):
    from pipeline.analysis import analyse

    rec = kwargs.pop("rec", _memory_recording())
    with pytest.raises(ArgumentError, match=match):
        analyse(rec, **kwargs)


# --- campaign ------------------------------------------------------------------------------------
def test_collect_one_path_instead_of_a_list(tmp_path):
    from pipeline.campaign import collect

    with pytest.raises(ArgumentError, match=r"give a list of result directories, e\.g\. collect\(\["):
        collect(str(tmp_path))
    with pytest.raises(ArgumentError, match=r"give a list of result directories"):
        collect(tmp_path)
    with pytest.raises(ArgumentError, match=r"not int"):
        collect(5)


# --- documented names and result objects -------------------------------------------------------------
def test_readme_dotted_names_work_after_import_pipeline():
    """The README writes pipeline.analysis.analyse, pipeline.sim.simulate ... after ``import pipeline``."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(pipeline.__file__).resolve().parents[1]
    code = ("import pipeline; pipeline.ingest.ingest; pipeline.analysis.analyse; pipeline.sim.simulate; "
            "pipeline.sim.sweep; pipeline.report.build_report; pipeline.campaign.collect; print('ok')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": str(root)}, cwd=root)
    assert out.returncode == 0, out.stderr.strip().splitlines()[-1]
    assert out.stdout.strip() == "ok"
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        pipeline.nonexistent


SAMPLE = __import__("pathlib").Path(__file__).resolve().parents[1] / "sample_data" / "field_test_synthetic.h5"


@pytest.fixture(scope="module")
def analysed():
    from pipeline.analysis import analyse

    with pipeline.read(SAMPLE) as rec:
        on_disk = analyse(rec, window=(0.0, 0.15), sensitivity=False)
        in_memory = analyse(rec.to_memory(), window=(0.0, 0.15), sensitivity=False)
    return on_disk, in_memory


def test_analysis_result_repr_is_short_and_says_synthetic(analysed):
    res = analysed[0]
    text = repr(res)
    assert text.startswith("<AnalysisResult SYNTHETIC: ") and len(text) < 400, text
    v = res.summary["impact_velocity_m_s"]["mean"]
    assert f"{res.summary['n_cycles']} cycles" in text and f"impact velocity {v:.4g} m/s" in text
    assert "in 0-0.15 s" in text and str(SAMPLE) in text


def test_analysis_in_memory_and_on_disk_give_identical_numbers(analysed):
    on_disk, in_memory = analysed
    assert on_disk.cycles.equals(in_memory.cycles)
    np.testing.assert_array_equal(on_disk.velocity, in_memory.velocity)
    np.testing.assert_array_equal(on_disk.strikes, in_memory.strikes)
    for key in ("impact_velocity_m_s", "impact_energy_j", "impact_power_w", "period_s", "cavitation"):
        assert on_disk.summary[key] == in_memory.summary[key]
    assert in_memory.summary["source"]["file"] == "<in-memory recording>"


def test_simulation_and_sweep_result_reprs_are_short_and_say_synthetic():
    from pipeline.sim import SimulationResult, SweepResult

    failed = SimulationResult(success=False, message="step size underflow at t = 0.1 s", stats={},
                              params=pipeline.load_params())
    assert repr(failed) == "<SimulationResult SYNTHETIC, failed: step size underflow at t = 0.1 s>"
    rec = pipeline.Recording({"P2": np.zeros(2048)}, 204800.0, synthetic=True)
    ok = SimulationResult(success=True, message="", stats={"integrator": "rodas4", "n_steps": 12},
                          params=pipeline.load_params(), recording=rec,
                          summary={"n_cycles": 7, "impact_velocity_m_s": {"mean": 10.5}}, steady_index=2)
    assert repr(ok) == ("<SimulationResult SYNTHETIC, success: 7 steady cycles; impact velocity 10.5 m/s; "
                        "recording 0.01 s at 204800 Hz, 1 channel; rodas4, 12 steps>")
    sw = SweepResult(names=["delta"], rows=[{}, {}], success=[True, False], messages=["", "x"])
    assert repr(sw) == "<SweepResult SYNTHETIC: 2 runs of delta (1 ok, 1 failed)>"


# --- building a Recording from arrays in a notebook -------------------------------------------------
@pytest.mark.parametrize("channels, fs, error, match", [
    ({"P2": np.zeros((3, 10))}, 1000.0, ChannelError, r"Channel 'P2' has shape \(3, 10\); a channel is one 1-D"),
    ({"P2": 5.0}, 1000.0, ChannelError, r"Channel 'P2' has shape \(\)"),
    (np.zeros((2, 10)), 1000.0, ArgumentError, r"channels must be a dict of name -> 1-D array"),
    ({"P2": np.zeros(10)}, 0.0, DrillprocError, r"sample rate fs = 0\.0 Hz; it must be a positive, finite"),
    ({"P2": np.zeros(10)}, -204800.0, DrillprocError, r"sample rate fs = -204800\.0 Hz"),
    ({"P2": np.zeros(10)}, float("nan"), DrillprocError, r"sample rate fs = nan Hz"),
    ({"P2": np.zeros(10)}, "fast", ArgumentError, r"fs must be the sample rate in Hz \(a number\), not 'fast'"),
])
def test_recording_constructor_refuses_unusable_channels_and_rates(channels, fs, error, match):
    with pytest.raises(error, match=match):
        pipeline.Recording(channels, fs)


def test_recording_constructor_info_and_events():
    with pytest.raises(ArgumentError, match=r"info must be a list of pipeline\.ChannelInfo"):
        pipeline.Recording({"P2": np.zeros(10)}, 1000.0, ["P2"])
    with pytest.raises(DrillprocError, match=r"events\['strikes'\] holds values that are not whole sample "
                                             r"indices \(e\.g\. 2\.5\)"):
        pipeline.Recording({"P2": np.zeros(10)}, 1000.0, events={"strikes": [1.0, 2.5]})
    rec = pipeline.Recording({"P2": [0.0, 1.0, 2.0]}, 1000.0, events={"strikes": [1.0, 2.0], "none": []})
    assert rec.events["strikes"].tolist() == [1, 2] and rec.events["strikes"].dtype == np.int64
    assert rec.get("P2").tolist() == [0.0, 1.0, 2.0] and rec.duration == 0.003


# --- reader and ingest options ------------------------------------------------------------------------
@pytest.fixture
def scope_csv(tmp_path):
    path = tmp_path / "scope.csv"
    path.write_text("p_front [bar],p_rear [bar]\n" + "".join(f"{i % 7},{i % 5}\n" for i in range(300)))
    return path


@pytest.mark.parametrize("options, match", [
    (dict(channel_map=["P2"]), r"channel_map must be a dict of channel name -> text, e\.g\. \{'P2': 'p_rear'\}"),
    (dict(channel_map="P2=p_rear"), r"channel_map must be a dict"),
    (dict(units="bar"), r"units must be a dict of channel name -> text, e\.g\. \{'P2': 'bar'\}, not 'bar'"),
    (dict(fs="204.8 kHz"), r"fs must be a number of Hz, not '204\.8 kHz'"),
    (dict(ambient="1 atm"), r"ambient must be a number of Pa absolute"),
])
def test_read_and_ingest_option_types(scope_csv, tmp_path, options, match):
    from pipeline.ingest import ingest

    with pytest.raises(ArgumentError, match=r"pipeline\.read: " + match):
        pipeline.read(scope_csv, **({"fs": 1e5} | options))
    with pytest.raises(ArgumentError, match=r"ingest: " + match):
        ingest(scope_csv, tmp_path / "out.h5", **({"fs": 1e5} | options))
    assert not (tmp_path / "out.h5").exists()


def test_ingest_require_one_string_and_a_generator(scope_csv, tmp_path):
    from pipeline.ingest import ingest

    with pytest.raises(ArgumentError, match=r"require must be a list of channel names, e\.g\. \['P1', 'P2', "
                                            r"'P3', 'P4'\], not 'P1,P2'"):
        ingest(scope_csv, tmp_path / "out.h5", fs=1e5, require="P1,P2")
    with pytest.raises(ChannelError, match=r"required channel P3 not found"):
        ingest(scope_csv, tmp_path / "out.h5", fs=1e5, require=(c for c in ("P1", "P3")))
    with ingest(scope_csv, tmp_path / "out.h5", fs=1e5, require=(c for c in ("P1", "P2"))) as rec:
        assert rec.provenance["options"]["require"] == ["P1", "P2"]


def test_numpy_sample_rate_is_accepted(scope_csv, tmp_path):
    """fs computed with numpy (np.float64) crashed the provenance: np.float64(1e5) in ((), []) raised."""
    from pipeline.ingest import ingest

    rec = pipeline.read(scope_csv, fs=np.float64(1e5))
    assert rec.fs == 1e5 and rec.provenance["options"]["fs"] == 1e5
    with ingest(scope_csv, tmp_path / "out.h5", fs=np.float64(1e5)) as written:
        assert written.fs == 1e5 and written.provenance["options"]["fs"] == 1e5


def test_unknown_parameter_name_suggests_the_right_one():
    from pipeline.errors import ParameterError

    params = pipeline.load_params()
    for read in (lambda: params.mp, lambda: params["mp"]):
        with pytest.raises(ParameterError, match=r"^No drill parameter 'mp'\. Did you mean m_p\? \(Every name is in the shipped parameter file"):
            read()
    with pytest.raises(AttributeError):        # still what hasattr / getattr(..., default) rely on
        params.mp
    with pytest.raises(KeyError):
        params["mp"]
    assert not hasattr(params, "mp") and getattr(params, "mp", 3.0) == 3.0 and params.m_p == params["m_p"]


def test_analyse_in_memory_recording_in_bar_says_how_to_convert():
    from pipeline.analysis import analyse

    info = [pipeline.ChannelInfo("P1", "bar"), pipeline.ChannelInfo("P2", "bar")]
    rec = pipeline.Recording({"P1": np.zeros(1000), "P2": np.zeros(1000)}, 204800.0, info)
    with pytest.raises(ChannelError, match=r"'<in-memory recording>': P1 is stored in 'bar', not in gauge Pa as "
                                           r"the analysis takes: build the Recording from P1 \* pipeline\.units\.factor_to_pa\('bar'\)"):
        analyse(rec)
    assert pipeline.units.factor_to_pa("bar") == 1.0e5


def test_analyse_takes_a_parameter_file_as_simulate_and_sweep_do(tmp_path, constructed):
    """``analyse(rec, "drill.toml")`` loads the file (it was refused, while simulate and sweep took a path)."""
    import pipeline
    from pipeline.analysis import analyse
    from pipeline.errors import ParameterError

    rec = constructed.recording
    path = tmp_path / "heavier.toml"
    path.write_text("[piston]\nm_p = 8.5\n", encoding="utf-8")
    by_path = analyse(rec, path, sensitivity=False)
    by_params = analyse(rec, pipeline.load_params(path), sensitivity=False)
    default = analyse(rec, sensitivity=False)
    v = by_path.summary["impact_velocity_m_s"]["mean"]
    assert v == by_params.summary["impact_velocity_m_s"]["mean"]
    assert v != default.summary["impact_velocity_m_s"]["mean"]       # the file's mass was used
    assert by_path.summary["parameters"]["m_p"] == 8.5
    assert any(str(path) in s for s in by_path.summary["parameter_sources"])
    assert analyse(rec, str(path), sensitivity=False).summary["parameters"]["m_p"] == 8.5
    with pytest.raises(ParameterError, match=r"missing\.toml"):
        analyse(rec, tmp_path / "missing.toml", sensitivity=False)
