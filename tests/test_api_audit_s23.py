"""Fresh-eyes audit of the Python API (session 23), as a test engineer in a notebook meets it: read the
bundled sample, analyse it, plot, simulate and sweep, report, collect. Each test names what such a user met."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import pipeline
from pipeline.errors import ArgumentError

SAMPLE = Path(__file__).resolve().parents[1] / "sample_data" / "field_test_synthetic.h5"


@pytest.fixture(scope="module")
def analysed(tmp_path_factory):
    """The sample's first 0.15 s analysed: the result and the directory it was written to."""
    from pipeline.analysis import analyse

    with pipeline.read(SAMPLE) as rec:
        res = analyse(rec, window=(0.0, 0.15), sensitivity=False)
    out = res.write(tmp_path_factory.mktemp("s23") / "analysed", figures=False)
    return res, out


def _sweep_result(n_runs=2):
    from pipeline.sim.sweep import METRIC_COLUMNS, SweepResult

    t = np.linspace(-2.0, 25.0, 200)
    traces = [{"t_ms": t, **{k: np.sin(t + 0.1 * i) for k in ("v_p", "v_v", "x_p", "x_v")},
               "P1": 1e7 + 1e6 * np.sin(t + i), "P2": 1e7 + 1e6 * np.cos(t + i)} for i in range(n_runs)]
    rows = [{"delta": 8e-5 + 1e-5 * i, **dict.fromkeys(METRIC_COLUMNS, 1.0)} for i in range(n_runs)]
    return SweepResult(names=["delta"], rows=rows, success=[True] * n_runs, messages=[""] * n_runs, traces=traces)


# --- matplotlib's global state -------------------------------------------------------------------------
@pytest.fixture
def notebook_backend():
    """A backend other than Agg, as a notebook's inline or a Qt session has; restored afterwards."""
    import matplotlib

    before = matplotlib.get_backend()
    matplotlib.use("svg")
    try:
        yield "svg"
    finally:
        matplotlib.use(before)


def test_a_report_leaves_the_notebooks_matplotlib_backend_alone(analysed, tmp_path, notebook_backend):
    """build_report called matplotlib.use("Agg"): after a report, a notebook's inline (or Qt) plots no
    longer showed for the rest of the session."""
    import matplotlib

    from pipeline.report import build_report

    build_report(analysed[1], None, tmp_path / "report")
    assert (tmp_path / "report" / "report.pdf").is_file() and (tmp_path / "report" / "figures").is_dir()
    assert matplotlib.get_backend().lower() == notebook_backend


def test_sweep_figures_leave_the_backend_and_pyplot_alone(tmp_path, notebook_backend):
    """SweepResult.figures() (and .write(), through .plot()) called matplotlib.use("Agg") too, and left its
    figures open in pyplot's list when a notebook only looked at them."""
    import matplotlib
    import matplotlib.pyplot as plt

    before = set(plt.get_fignums())
    res = _sweep_result()
    figures = res.figures()
    assert [name for name, _ in figures] == ["sweep_velocities.png", "sweep_pressures.png"]
    assert all(isinstance(fig, matplotlib.figure.Figure) for _, fig in figures)
    assert set(plt.get_fignums()) == before
    res.write(tmp_path / "sweep")
    assert (tmp_path / "sweep" / "sweep_pressures.png").stat().st_size > 1000
    assert matplotlib.get_backend().lower() == notebook_backend


# --- paths: str and Path alike; anything else named ------------------------------------------------------
def test_str_and_path_are_accepted_alike(analysed, tmp_path):
    """Guard: every path argument takes a str or a pathlib.Path (the README's examples use both)."""
    from pipeline.campaign import collect
    from pipeline.report import build_report

    res, out = analysed
    for kind in (str, Path):
        frame = collect([kind(out)])
        assert frame["run"].tolist() == ["analysed"]
        assert build_report(kind(out), None, kind(tmp_path / f"rep_{kind.__name__}"), pdf=False).is_dir()
        assert res.write(kind(tmp_path / f"res_{kind.__name__}"), figures=False).is_dir()


@pytest.mark.parametrize("call, match", [
    (lambda res, d, tmp: pipeline.report.build_report(res, None, tmp / "r"),
     r"build_report: measured_dir must be a directory name \(str or Path\), not AnalysisResult\. Write the "
     r"AnalysisResult first \(res\.write\(out_dir\)\) and give that directory\."),
    (lambda res, d, tmp: pipeline.report.build_report(d, res, tmp / "r"),
     r"build_report: simulated_dir must be a directory name \(str or Path or None\), not AnalysisResult"),
    (lambda res, d, tmp: pipeline.report.build_report(d, None, None),
     r"build_report: out_dir must be a directory name \(str or Path\), not None\."),
    (lambda res, d, tmp: pipeline.campaign.collect([d, res]),
     r"collect: directories\[1\] must be a directory name \(str or Path\), not AnalysisResult\. Write"),
    (lambda res, d, tmp: res.write(None),
     r"AnalysisResult\.write: out_dir must be a directory name \(str or Path\), not None\."),
    (lambda res, d, tmp: res.to_recording().write(3),
     r"Recording\.write: path must be a file name \(str or Path\), not int 3\."),
    (lambda res, d, tmp: pipeline.ingest.ingest(SAMPLE, 3),
     r"ingest: out must be a file name \(str or Path\), not int 3\."),
    (lambda res, d, tmp: pipeline.ingest.ingest(res.to_recording(), tmp / "x.h5"),
     r"ingest: source must be a file name \(str or Path\), not Recording\. Give the file it was read from"),
    (lambda res, d, tmp: _sweep_result().write(None),
     r"SweepResult\.write: out_dir must be a directory name \(str or Path\), not None\."),
    (lambda res, d, tmp: pipeline.campaign.write_table(pipeline.campaign.collect([d]), None),
     r"write_table: path must be a file name \(str or Path\), not None\."),
], ids=["report-result", "report-simulated", "report-out-none", "collect-result", "write-none", "recording-write",
        "ingest-out", "ingest-source", "sweep-write", "write-table"])
def test_a_path_argument_of_the_wrong_type_is_named(analysed, tmp_path, call, match):
    """build_report(res, ...) (the AnalysisResult in hand, not its directory), collect([res]), res.write(None)
    raised pathlib's 'TypeError: expected str, bytes or os.PathLike object, not AnalysisResult' from inside
    pathlib, naming no argument."""
    res, out = analysed
    with pytest.raises(ArgumentError, match=match):
        call(res, out, tmp_path)
    assert not (tmp_path / "r").exists()


# --- the simulator's arguments ---------------------------------------------------------------------------
@pytest.mark.parametrize("call, match", [
    (lambda: pipeline.sim.simulate(duration=0.3, overrides=["m_p=8"]),
     r"simulate: overrides must be a dict of parameter name -> value, e\.g\. \{'delta': 1e-4\}, not list; for "
     r"'NAME=VALUE' texts give pipeline\.params\.parse_overrides\(texts\)\."),
    (lambda: pipeline.sim.simulate(duration=0.3, fs="high"), r"simulate: fs must be a number \(Hz\), not str 'high'\."),
    (lambda: pipeline.sim.simulate(duration="long"), r"simulate: duration must be a number \(s\), not str 'long'\."),
    (lambda: pipeline.sim.simulate(duration=0.3, rtol=[1e-5]),
     r"simulate: rtol must be a number \(relative tolerance\), not list \[1e-05\]\."),
    (lambda: pipeline.sim.sweep({"delta": [8e-5, 1e-4]}, duration="abc"),
     r"sweep: duration must be a number \(s\), not str 'abc'\."),
], ids=["overrides-list", "fs-text", "duration-text", "rtol-list", "sweep-duration"])
def test_simulator_arguments_of_the_wrong_type_are_named(call, match):
    """simulate(overrides=["m_p=8"]) was "AttributeError: 'list' object has no attribute 'items'",
    simulate(fs="high") "ValueError: could not convert string to float", and sweep(duration="abc") raised
    that ValueError from inside a worker process; now each is an ArgumentError before any work."""
    with pytest.raises(ArgumentError, match=match):
        call()


def test_simulate_still_takes_a_number_given_as_text():
    """Guard: the check refuses what cannot be a number, not the text of one (simulate took "0.05" before)."""
    sim = pipeline.sim.simulate(duration="0.05")
    assert not sim.success and sim.message.startswith("No steady state within 0.05 s")


# --- Recording's time axis ---------------------------------------------------------------------------------
def test_recording_times_refuses_times_in_seconds():
    """rec.times(0.5, 1.0) (seconds, where sample indices are meant) returned one sample's time,
    array([2.44e-06]), without a word; rec.get refused the same arguments."""
    with pipeline.read(SAMPLE) as rec:
        with pytest.raises(ArgumentError, match=r"Recording\.times: start = 0\.5 is not a sample index \(int\); "
                                                r"for a time t in s give int\(round\(t \* rec\.fs\)\)"):
            rec.times(0.5, 1.0)
        t = rec.times(-3)
        assert t.shape == rec.get("P2", -3).shape == (3,)       # the time axis of get's samples, also from the end
        assert t[-1] == pytest.approx((rec.n_samples - 1) / rec.fs)
        assert rec.times(10, 10 * rec.n_samples).size == rec.n_samples - 10
        assert rec.times().size == rec.n_samples and rec.times()[1] == 1 / rec.fs


def test_iter_chunks_takes_one_channel_name():
    """rec.iter_chunks("P2") took the name for a list of names: "No channel 'P' in the recording"."""
    with pipeline.read(SAMPLE) as rec:
        start, block = next(rec.iter_chunks("P2", chunk=100))
        assert start == 0 and list(block) == ["P2"] and np.array_equal(block["P2"], rec.get("P2", 0, 100))


# --- a report of an analysis done in memory ------------------------------------------------------------------
def test_report_of_an_in_memory_analysis_says_how_to_get_the_pressure_overlays(tmp_path):
    """The README's way, pipeline.read of the export (in memory) then analyse, wrote a summary whose source is
    '<in-memory recording>'; its report left out the pressure figures saying only that "the analysed recording
    '<in-memory recording>' is not available". It now says to give analyse the file as source_path=, and
    with it (a guard) the figures are drawn."""
    import json
    import warnings

    from pipeline.analysis import analyse
    from pipeline.report import build_report

    with pipeline.read(SAMPLE) as rec:
        memory = rec.to_memory()
    for name, source_path in (("memory", None), ("file", SAMPLE)):
        analyse(memory, window=(0.0, 0.15), sensitivity=False, source_path=source_path).write(
            tmp_path / name, figures=False)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            build_report(tmp_path / name, None, tmp_path / f"report_{name}", pdf=False)
        # the one warning, of the analysis in memory, is a DrillprocWarning saying what to give (it was a bare
        # logger.warning: session 23's later commits); the report of the file warns of nothing
        said = [str(w.message) for w in caught]
        assert said == ([] if source_path else [
            "measured_dir: analysis.h5 holds no P1..P4 and the analysis was of a recording in memory, with no file "
            "to read them from: give pipeline.analysis.analyse the file it was read from as source_path= for the "
            "overlays: the report leaves out the pressure overlays."]), said
        assert all(issubclass(w.category, pipeline.errors.DrillprocWarning) for w in caught)
    meta = json.loads((tmp_path / "report_memory" / "report.json").read_text())
    assert "pressures_piston" not in meta["figures"]
    notes = [n for n in meta["warnings"]["report"] if n.startswith("Figure left out: Piston chambers")]
    assert len(notes) == 1 and ("the analysis was of a recording in memory, with no file to read them from: give "
                                "pipeline.analysis.analyse the file it was read from as source_path= for the "
                                "overlays") in notes[0], notes
    assert "pressures_piston" in json.loads((tmp_path / "report_file" / "report.json").read_text())["figures"]


# --- docstrings: what help() shows ------------------------------------------------------------------------
def test_help_of_the_package_names_the_entry_points():
    """help(pipeline), where a notebook user starts, listed the submodules and said nothing of how to read,
    analyse, simulate, report or collect."""
    for call in ("pipeline.read(", "pipeline.ingest.ingest(", "pipeline.analysis.analyse(", "pipeline.sim.simulate(",
                 "pipeline.sim.sweep(", "pipeline.report.build_report(", "pipeline.campaign.collect(",
                 "pipeline.load_params(", "DrillprocError", "DrillprocWarning"):
        assert call in pipeline.__doc__, call


@pytest.mark.parametrize("obj, sections", [
    ("pipeline.analysis.analyse", ["Returns\n-------\nAnalysisResult"]),
    ("pipeline.supported_formats", ["Returns\n-------\nlist of str"]),
    ("pipeline.sim.SweepResult", ["Attributes\n----------", "names : ", "rows : ", "success : ", "messages : ",
                                  "traces : ", "summaries : "]),
    ("pipeline.sim.SweepResult.write", ["Parameters\n----------\nout_dir : str or Path", "force : bool"]),
    ("pipeline.sim.sweep", ["Raises\n------\nArgumentError"]),
    ("pipeline.sim.simulate", ["Raises\n------\nArgumentError", "Warns\n-----\nDrillprocWarning"]),
    ("pipeline.Recording", ["Attributes\n----------", "channel_names : ", "n_samples : ", "duration : "]),
    ("pipeline.analysis.AnalysisResult", ["synthetic : bool", "excerpt : dict", "source_header, source_provenance"]),
])
def test_numpydoc_sections_a_notebook_user_looks_for(obj, sections):
    """analyse had no Returns section, supported_formats no docstring at all, SweepResult listed none of its
    attributes and its write() none of its parameters; Recording documented its constructor's parameters but
    not the attributes a user reads (channel_names, n_samples, duration)."""
    import importlib
    import inspect

    module, _, name = obj.rpartition(".")
    try:
        target = getattr(importlib.import_module(module), name)
    except ModuleNotFoundError:
        owner, _, cls = module.rpartition(".")
        target = getattr(getattr(importlib.import_module(owner), cls), name)
    doc = inspect.getdoc(target) or ""
    for section in sections:
        assert section in doc, (obj, section)
    assert inspect.getdoc(pipeline.Recording.channel_names)


# --- the simulator's errors in the library's words --------------------------------------------------------
def test_simulate_output_limit_names_the_arguments():
    """simulate(duration=500, fs=1e6) said "Shorten --duration, lower fs_out": options of the command line,
    not the arguments the notebook user gave; the CLI keeps its words."""
    from pipeline.errors import ParameterError

    with pytest.raises(ParameterError) as caught:
        pipeline.sim.simulate(duration=500, fs=1e6)
    assert "a run holds in memory. Shorten duration=, lower fs=, or run several shorter simulations." in \
        str(caught.value)
    assert caught.value.cli_message.endswith("Shorten --duration, lower fs_out, or run several shorter simulations.")
    assert "--" not in str(caught.value)


def test_sweep_errors_name_the_arguments(tmp_path, monkeypatch):
    """A sweep whose every run failed said "simulate longer with --duration", and one whose worker was
    killed "with fewer --workers"; sweep's arguments are duration= and workers=. The CLI keeps its words."""
    import sys
    from concurrent.futures.process import BrokenProcessPool

    from pipeline.sim.simulate import SimulationError
    from pipeline.sim.sweep import SweepError

    failed = _sweep_result()
    failed.success = [False, False]
    failed.messages = ["no steady cycles", "no steady cycles"]
    with pytest.raises(SimulationError) as caught:
        failed.write(tmp_path / "sweep")
    assert str(caught.value).endswith("Check the values, or simulate longer with duration= of sweep.")
    assert caught.value.cli_message.endswith("Check the values, or simulate longer with --duration.")

    class KilledPool:
        _processes = {}

        def __init__(self, max_workers):
            pass

        def map(self, fn, jobs):
            raise BrokenProcessPool("killed")

        def shutdown(self, wait=True, cancel_futures=False):
            pass

    monkeypatch.setattr(sys.modules["pipeline.sim.sweep"], "ProcessPoolExecutor", KilledPool)
    with pytest.raises(SweepError) as caught:
        pipeline.sim.sweep({"delta": [8e-5, 1e-4]}, duration=0.3, workers=2)
    assert str(caught.value).endswith("Run the sweep again, with fewer workers= where memory is short.")
    assert caught.value.cli_message.endswith("Run the sweep again, with fewer --workers where memory is short.")


# --- parameters in a notebook -----------------------------------------------------------------------------
def test_drill_parameters_complete_in_a_notebook():
    """params.<Tab> offered as_dict, coerce, replace ... but no parameter: dir(params) left out m_p, P_in
    and the other 85, which attribute access reads."""
    params = pipeline.load_params()
    names = dir(params)
    assert {"m_p", "P_in", "delta", "replace", "as_dict", "A1"} <= set(names)
    assert set(params.as_dict()) <= set(names)
    assert params._ipython_key_completions_() == list(params.as_dict())
    assert all(getattr(params, n) == params[n] for n in params.as_dict())


def test_channel_names_complete_in_a_notebook():
    """rec["<Tab> completed nothing: IPython asks _ipython_key_completions_ for a mapping's keys."""
    with pipeline.read(SAMPLE) as rec:
        assert rec._ipython_key_completions_() == rec.channel_names == ["P1", "P2", "P3", "P4"]


# --- warnings at the user's line --------------------------------------------------------------------------
def test_warnings_are_shown_at_the_callers_line(tmp_path, analysed):
    """The readers', ingest's and the analysis's warnings were re-issued at the line inside drillproc where
    they were first raised: a notebook showed "pipeline/io/_common.py:1798: DrillprocWarning: ... / for block
    in blocks:" instead of the user's own 'rec = pipeline.read(path)'. Each now names the caller's line."""
    import warnings

    from pipeline.analysis import analyse
    from pipeline.errors import DrillprocWarning

    csv = tmp_path / "cut.csv"
    csv.write_text("time [s],p_front [bar],p_rear [bar]\n"
                   + "".join(f"{i / 1000:.3f},{i % 7},{i % 5}\n" for i in range(300)) + "0.300,1\n")
    mapping = {"P1": "p_front", "P2": "p_rear"}
    with pipeline.read(SAMPLE) as rec:
        memory = rec.to_memory()
    (tmp_path / "copy").mkdir()
    for name in ("summary.json", "cycles.csv", "analysis.h5"):
        (tmp_path / "copy" / name).write_bytes((analysed[1] / name).read_bytes())
    calls = {
        "read": lambda: pipeline.read(csv, channel_map=mapping),
        "ingest": lambda: pipeline.ingest.ingest(csv, tmp_path / "cut.h5", channel_map=mapping).close(),
        "analyse": lambda: analyse(memory, pipeline.load_params(overrides={"P_in": 7e6}), window=(0.0, 0.15),
                                   sensitivity=False),
        "collect": lambda: pipeline.campaign.collect([analysed[1], tmp_path / "copy"]),
    }
    for what, call in calls.items():
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            call()
        ours = [w for w in caught if issubclass(w.category, DrillprocWarning)]
        assert ours, what
        assert {w.filename for w in ours} == {__file__}, (what, {(w.filename, w.lineno) for w in ours})


def test_run_demo_names_a_path_argument_of_the_wrong_type(tmp_path):
    """pipeline.demo.run_demo(None) raised pathlib's TypeError, as the other writers did (see above)."""
    from pipeline.demo import run_demo

    with pytest.raises(ArgumentError, match=r"run_demo: out_dir must be a directory name \(str or Path\), not None\."):
        run_demo(None)
    with pytest.raises(ArgumentError, match=r"run_demo: sample must be a file name \(str or Path or None\), not "
                                            r"Recording\. Give the file it was read from"):
        run_demo(tmp_path / "demo", sample=pipeline.Recording({"P2": np.zeros(10)}, 1000.0))
    assert not (tmp_path / "demo").exists()


class _PathLike:
    """A path that is not a pathlib.Path (as py.path.local or a project's own path class is)."""

    def __init__(self, path):
        self.path = str(path)

    def __fspath__(self):
        return self.path


def test_any_os_pathlike_is_a_parameter_file():
    """load_params took any os.PathLike, but simulate and sweep (resolve_params) only str and pathlib.Path:
    params=<py.path.local> was refused as "params must be None, a TOML file name or a DrillParams"."""
    from pipeline.params import DEFAULT_PARAMS
    from pipeline.sim.simulate import resolve_params

    assert resolve_params(_PathLike(DEFAULT_PARAMS)).as_dict() == pipeline.load_params(DEFAULT_PARAMS).as_dict()
    with pytest.raises(ArgumentError, match=r"analyse: rec must be a pipeline\.Recording, not _PathLike\. Read the "
                                            r"file first: rec = pipeline\.read\(path\)\."):
        pipeline.analysis.analyse(_PathLike(SAMPLE))


def test_cycles_frame_of_a_failed_simulation_says_it_failed():
    """simulate(duration=0.05) fails (too short for steady cycles, success False, as solve_ivp); its
    cycles_frame() then raised "AttributeError: 'NoneType' object has no attribute 'header'"."""
    from pipeline.sim.simulate import SimulationError

    sim = pipeline.sim.simulate(duration=0.05)
    assert not sim.success and sim.cycles
    with pytest.raises(SimulationError, match=r"^The simulation failed \(No steady state within 0\.05 s: .*\); it has "
                                              r"no steady cycles to tabulate; \.cycles holds the per-cycle arrays of "
                                              r"the whole run\.$"):
        sim.cycles_frame()


# --- reprs ------------------------------------------------------------------------------------------------
def test_result_reprs_count_one_in_the_singular(analysed):
    """repr(res) of an analysis with one warning said '1 warnings'; a one-channel simulation '1 channels',
    a sweep of one value '1 runs'."""
    from pipeline.sim import SimulationResult, SweepResult

    res = analysed[0]
    one = type(res)(**{**res.__dict__, "summary": {**res.summary, "warnings": ["w"]}})
    assert "; 1 warning; source " in repr(one) and f"{res.summary['n_cycles']} cycles (" in repr(one)
    rec = pipeline.Recording({"P2": np.zeros(2048)}, 204800.0, synthetic=True)
    sim = SimulationResult(success=True, message="", stats={"integrator": "rodas4", "n_steps": 12},
                           params=pipeline.load_params(), recording=rec, summary={"n_cycles": 7}, steady_index=2)
    assert "7 steady cycles; recording 0.01 s at 204800 Hz, 1 channel; " in repr(sim)
    assert repr(SweepResult(names=["delta"], rows=[{}], success=[True], messages=[""])) == \
        "<SweepResult SYNTHETIC: 1 run of delta (1 ok, 0 failed)>"
