"""The analysis's messages name the library's arguments to a library call; the command line prints its own text.

Session 22 converted the readers' messages (tests/test_library_wording.py); the analysis still advised
``--channel P1=<source name>``, ``--unit``, ``--fs``, ``--set P_in=<Pa>``, ``--start/--stop`` and ``--params`` to a
caller of :func:`pipeline.analysis.analyse`, as did a few messages of the readers and the report (at the end).
Each case gives the CLI's text (the text before, which the CLI still prints and ``summary.warnings`` keeps) and
the pairs ``(option, argument)`` that the library's text has instead: ``channel_map={'P1': '<source name>'}``,
``units=``, ``fs=``, ``params=pipeline.load_params(overrides={...})``, ``window=(start_s, stop_s)``.

:data:`CASES` builds each input and says what to run; scripts outside the suite (the byte-for-byte comparison of
the CLI's output before and after) run them too.
"""

from __future__ import annotations

import json
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace

import h5py
import numpy as np
import pandas as pd
import pytest

from pipeline import ChannelInfo, Recording, load_params, read
from pipeline.analysis import analyse
from pipeline.errors import WORDS, DrillprocError, DrillprocWarning

from io_samples import run

SAMPLE = Path(__file__).resolve().parents[1] / "sample_data" / "field_test_synthetic.h5"
#: a ``--`` option of the command line in a message
OPTION = re.compile(r"(?<![\w-])--[a-z]")


@dataclass
class Case:
    """A message of ``drillproc analyse`` (or another command): the input, how to run it, what it says."""

    kind: str                       # "error" or "warning"
    find: str                       # a part of the message that tells it from the others
    swaps: list                     # (the CLI's option, the library's argument) in the message, in order
    path: Path
    sets: dict = field(default_factory=dict)        # --set NAME=VALUE / load_params(overrides=...)
    window: tuple | None = None                      # --start/--stop / window=
    command: str = "analyse"


_CONSTRUCTED = {}


def constructed():
    """Ten constructed cycles (eq. 11 moves the piston along a known path), 3 % spread, 0.2 MPa noise."""
    if not _CONSTRUCTED:
        from pipeline.analysis.synthetic import constructed_recording
        from pipeline.analysis.velocity import PistonModel

        _CONSTRUCTED["rec"] = constructed_recording(PistonModel.from_params(load_params()), n_cycles=10,
                                                    variation=0.03, seed=5, noise_pa=2e5).recording
    return _CONSTRUCTED["rec"]


_SIMULATED = {}


def simulated():
    if not _SIMULATED:
        from pipeline.sim.simulate import simulate

        sim = simulate(duration=0.3)
        assert sim.success, sim.message
        _SIMULATED["rec"] = sim.recording
    return _SIMULATED["rec"]


def written(tmp, name, source, change=lambda ch, x: x, fs=None, keep_provenance=False):
    """``source``'s P1-P4, each through ``change(channel, samples)``, written as the canonical ``tmp/name.h5``."""
    chans = {c: np.asarray(change(c, np.array(source[c], dtype=float)), dtype=float) for c in ("P1", "P2", "P3", "P4")}
    rec = Recording(chans, fs or source.fs, [ChannelInfo(c, "Pa") for c in chans], synthetic=True,
                    provenance=dict(source.provenance) if keep_provenance else None)
    return rec.write(Path(tmp) / f"{name}.h5")


def swapped(a, b):
    def change(ch, x, source):
        return np.array(source[b if ch == a else a if ch == b else ch], dtype=float)
    return change


def noise(ch_of, start=0, stop=None):
    def change(ch, x):
        if ch == ch_of:
            x[start:stop] = np.random.default_rng(1).normal(0.0, 1e4, x[start:stop].size)
        return x
    return change


def scaled(factors):
    return lambda ch, x: x * factors.get(ch, 1.0)


def export_from(tmp, t0):
    """A CSV export of 2000 samples whose time column starts at ``t0`` s."""
    from io_samples import make_recording
    from pipeline.io import writers

    path = writers.write_csv(make_recording(n=2000), Path(tmp) / f"clock_{t0:g}.csv")
    lines = path.read_text().splitlines()
    k = 2 if lines[0].startswith("#") else 1          # the synthetic label line, then the names row
    body = [f"{float(ln.split(',', 1)[0]) + t0:.9f},{ln.split(',', 1)[1]}" for ln in lines[k:]]
    path.write_text("\n".join(lines[:k] + body) + "\n")
    return path


CHANNEL_P1 = ("--channel P1=<source name>", "channel_map={'P1': '<source name>'}")


def _held(ch, x):
    if ch == "P1":
        x[20000:20600] = x[20000]
    return x


#: name -> build(tmp) -> Case
CASES = {
    "flat P1": lambda tmp: Case("error", "P1 is flat", [CHANNEL_P1], written(
        tmp, "flat", constructed(), lambda ch, x: np.full_like(x, 5e6) if ch == "P1" else x)),
    "narrow band": lambda tmp: Case("error", "a narrow band", [("re-ingest with --channel.)",
                                                                "re-ingest with channel_map=.)")],
                                    SAMPLE, window=(0.2, 0.21)),
    "cycles lack the swing": lambda tmp: Case("error", "lack the swing", [
        ("re-ingest with --channel,", "re-ingest with channel_map=,"), ("the right --fs", "the right fs=")],
        written(tmp, "still", constructed(), noise("P1", 15000, 40000))),
    "P1 in another unit": lambda tmp: Case("error", "the high level of P1", [
        ("--unit P1=<unit>", "units={'P1': '<unit>'}"), CHANNEL_P1],
        written(tmp, "p1x10", constructed(), scaled({"P1": 10.0}))),
    "P1 and P2 in another unit": lambda tmp: Case("error", "that bound the supply", [
        ("--unit P1=<unit>", "units={'P1': '<unit>'}"),
        ("--set P_in=<Pa>", "params=pipeline.load_params(overrides={'P_in': <Pa>})")],
        written(tmp, "allx10", constructed(), scaled({c: 10.0 for c in ("P1", "P2", "P3", "P4")}))),
    "P1 and P2 off P_in": lambda tmp: Case("warning", "the supply pressure P_in", [
        ("(--set P_in=<Pa>)", "(params=pipeline.load_params(overrides={'P_in': <Pa>}))"),
        ("re-ingest with --unit.", "re-ingest with units=.")],
        written(tmp, "allx25", constructed(), scaled({c: 2.5 for c in ("P1", "P2", "P3", "P4")}))),
    "near the precharge": lambda tmp: Case("warning", "accumulator precharge", [
        ("(--set P_h0=<Pa>)", "(params=pipeline.load_params(overrides={'P_h0': <Pa>}))")],
        written(tmp, "plain", constructed()), sets={"P_h0": 2e7}),
    "a valve chamber as P1": lambda tmp: Case("warning", "probably not the front chamber", [CHANNEL_P1], written(
        tmp, "front", read(SAMPLE), lambda ch, x: swapped("P1", "P3")(ch, x, read(SAMPLE)))),
    "a simulation analysed with other parameters": lambda tmp: Case("warning", "this drillproc simulation", [
        ("(--set m_p=7.93, or its --params file)",
         "(params=pipeline.load_params(overrides={'m_p': 7.93}), or pipeline.load_params(path) of its parameter "
         "file)")], simulated().write(Path(tmp) / "sim.h5"), sets={"m_p": 9.0}),
    "no strike": lambda tmp: Case("error", "No strike found", [
        ("(drillproc ingest --channel P2=<source name>)", "(channel_map={'P2': '<source name>'} at ingest)")],
        written(tmp, "p2noise", constructed(), noise("P2"))),
    "one strike in a window": lambda tmp: Case("error", "Only one strike", [
        ("(--start / --stop)", "(window=(start_s, stop_s))")], SAMPLE, window=(0.5, 0.545)),
    "one strike in a long recording": lambda tmp: Case("error", "Only one strike", [
        ("re-ingest with --channel,", "re-ingest with channel_map=,"), ("the right --fs", "the right fs=")],
        written(tmp, "fs50k", read(SAMPLE), fs=50000.0)),
    "a held reading": lambda tmp: Case("warning", "holds one reading", [
        ("with --start/--stop.", "with window=(start_s, stop_s).")], written(tmp, "held", constructed(), _held)),
    "no cycle analysed": lambda tmp: Case("error", "no cycle could be analysed", [
        ("--channel P1=<source name> --channel P2=<source name>, or pass --params",
         "channel_map={'P1': '<source name>', 'P2': '<source name>'}, or pass params=pipeline.load_params(path) of "
         "this drill's parameter file")],
        written(tmp, "p1p2", simulated(), lambda ch, x: swapped("P1", "P2")(ch, x, simulated()))),
    "P3 in another unit": lambda tmp: Case("warning", "P3 (valve left chamber) reaches", [
        ("--unit P3=<unit>", "units={'P3': '<unit>'}")], written(tmp, "p3x10", constructed(), scaled({"P3": 10.0}))),
    "P3 does not swing": lambda tmp: Case("warning", "swings only", [
        ("(--channel P3=<source name>)", "(channel_map={'P3': '<source name>'})")],
        written(tmp, "p3dead", constructed(), noise("P3"))),
    "a window past the end": lambda tmp: Case("error", "the window starts at", [
        ("Choose --start below", "Choose start_s of window=(start_s, stop_s) below")], SAMPLE, window=(100.0, None)),
    "a window stopping past the end": lambda tmp: Case("error", "the window stops at", [
        ("Choose --stop at most that, or leave it out to analyse",
         "Choose stop_s of window=(start_s, stop_s) at most that, or None to analyse")], SAMPLE, window=(0.0, 100.0)),
    "a window backwards": lambda tmp: Case("error", "is not an interval", [
        ("give --start and --stop in s", "give window=(start_s, stop_s) in s")], SAMPLE, window=(0.3, 0.2)),
    "a window on the export's clock": lambda tmp: Case("error", "export's clock", [
        ("Choose --start below", "Choose start_s of window=(start_s, stop_s) below"),
        ("(--start counts", "(window counts"), ("give --start 0.005.)", "give start_s = 0.005.)")],
        export_from(tmp, 3.0), window=(3.005, None)),
    "a still stretch": lambda tmp: Case("warning", "does not swing for", [
        ("with --start/--stop to", "with window=(start_s, stop_s) to")],
        written(tmp, "still_part", read(SAMPLE), noise("P1", 100000, 140000))),
    "start-up cycles": lambda tmp: Case("warning", "as in a start-up", [
        ("re-run with --start 0.113.", "re-run with window=(0.113, None).")], _transient(tmp)),
    "a stroke beyond the travel": lambda tmp: Case("warning", "reconstructed piston stroke", [
        ("--set s_p=<m>", "params=pipeline.load_params(overrides={'s_p': <m>})")],
        written(tmp, "plain", constructed()), sets={"s_p": 0.02}),
}


def _transient(tmp):
    from pipeline.sim.simulate import simulate

    sim = simulate(duration=0.4, include_transient=True)
    assert sim.success, sim.message
    return sim.recording.write(Path(tmp) / "transient.h5")


def cli_run(*args):
    """``drillproc ARGS`` with its warnings shown, as outside pytest (not raised)."""
    with warnings.catch_warnings():
        warnings.simplefilter("always", DrillprocWarning)
        return run(*args)


def cli_args(case: Case, out: Path) -> list:
    """The ``drillproc`` command line of ``case``, writing into ``out``."""
    args = ["analyse", case.path, "-o", out, "--no-figures", "--no-sensitivity"]
    for name, value in case.sets.items():
        args += ["--set", f"{name}={value:g}"]
    if case.window is not None:
        start, stop = case.window
        args += (["--start", f"{start:g}"] if start else []) + (["--stop", f"{stop:g}"] if stop is not None else [])
    return args


def library_message(case: Case):
    """``analyse`` of ``case`` as a library call: (its error or its warning, the result or None)."""
    params = load_params(overrides=case.sets or None)
    rec = read(case.path)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                res = analyse(rec, params, source_path=str(case.path), sensitivity=False, window=case.window)
            except DrillprocError as exc:
                assert case.kind == "error", exc
                return exc, None
    finally:
        rec.close()
    assert case.kind == "warning", f"no error: {res!r}"
    said = [w.message for w in caught if issubclass(w.category, DrillprocWarning) and case.find in str(w.message)]
    assert len(said) == 1, [str(w.message) for w in caught]
    return said[0], res


def in_both_words(message, swaps, kept=""):
    """Assert that ``message`` names the library's arguments of ``swaps`` and its CLI form their options, and that
    the two are one text but for them (and that no other option is left in the library's but ``kept``)."""
    library, cli = str(message), message.cli_message
    expected = cli
    for option, argument in swaps:
        assert option in cli, (option, cli)
        assert argument in library, (argument, library)
        expected = expected.replace(option, argument)
    assert library == expected
    assert not OPTION.search(library.replace(kept, "")), library


@pytest.mark.parametrize("name", list(CASES))
def test_the_analysis_names_the_librarys_arguments_and_the_cli_prints_its_options(tmp_path, name):
    case = CASES[name](tmp_path)
    message, res = library_message(case)
    assert case.find in str(message)
    in_both_words(message, case.swaps)
    out = tmp_path / "out"
    result = cli_run(*cli_args(case, out))
    lines = result.output.splitlines()
    if case.kind == "error":
        assert result.exit_code == 2 and lines == [f"drillproc: error: {message.cli_message}"], result.output
        assert not out.exists()
        return
    assert result.exit_code == 0, result.output
    assert f"drillproc: warning: {message.cli_message}" in lines
    # summary.json keeps the CLI's words, whichever interface wrote it (as provenance.warnings does)
    assert message.cli_message in json.loads((out / "summary.json").read_text())["warnings"]
    assert message.cli_message in res.summary["warnings"] and str(message) not in res.summary["warnings"]


# --- messages of checks that no constructed recording reaches cheaply: the functions themselves ---------------

def _caught(call):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        call()
    return [w.message for w in caught if issubclass(w.category, DrillprocWarning)]


def test_too_short_for_the_detector_names_channel_map():
    """_check_cycle_swings over less than 0.1 s: 're-ingest with --channel.' -> channel_map=."""
    from pipeline.analysis import AnalysisError, _check_cycle_swings

    fs = 10000.0
    t = np.arange(600) / fs
    p2 = 1e7 * (1.0 + np.sin(2 * np.pi * 50.0 * t))
    p1 = np.full(t.size, 2e7) + 1e5 * np.sin(2 * np.pi * 300.0 * t)
    with pytest.raises(AnalysisError) as caught:
        _check_cycle_swings(p1, p2, np.array([50, 250, 450]), fs, 1e6, 2e7, "run.h5")
    assert "too short for the detector" in str(caught.value)
    in_both_words(caught.value, [("re-ingest with --channel.)", "re-ingest with channel_map=.)")])


def test_a_vented_rear_chamber_names_params():
    """_check_p2_floor: 'give it with --set P_out=1.1e+06' -> params=pipeline.load_params(overrides=...)."""
    from pipeline.analysis import _check_p2_floor

    notices = []
    thresholds = {"p2_floor_level_pa": 1.1e6, "p2_floor_windows": 40, "p2_floor_level_noise_pa": 1e4,
                  "p1_kink_missing": 30}
    said = _caught(lambda: _check_p2_floor(thresholds, "run.h5", notices, 1.237e6))
    assert len(said) == 1
    assert said[0].cli_message.endswith("give it with --set P_out=1.1e+06 and leave the zero as it is.")
    in_both_words(said[0], [("--set P_out=1.1e+06", "params=pipeline.load_params(overrides={'P_out': 1.1e+06})")])
    assert notices == [said[0].cli_message]


def _cycles(v, period, t0=0.05):
    ends = t0 + np.cumsum(period)
    return pd.DataFrame({"cycle": np.arange(len(v)), "start_time_s": np.concatenate([[t0], ends[:-1]]),
                         "end_time_s": ends, "period_s": period, "impact_velocity_m_s": v})


@pytest.mark.parametrize("step, swaps", [
    (True, [("(--stop 0.5500 / --start 0.5500)", "(window=(0, 0.5500) / window=(0.5500, None))")]),
    (False, [("(--start / --stop)", "(window=(start_s, stop_s))")])])
def test_a_level_shift_names_window(step, swaps):
    """_check_level_shift: 'Analyse the parts separately (--stop t / --start t)', 'shorter windows (--start /
    --stop)' -> window=(0, t) / window=(t, None), window=(start_s, stop_s)."""
    from pipeline.analysis import _check_level_shift

    rng = np.random.default_rng(4)
    n = 40
    v = 10.5 * (1.0 + 2e-3 * rng.standard_normal(n))
    v = v * np.where(np.arange(n) < n // 2, 1.0, 0.97) if step else v * np.linspace(1.0, 0.95, n)
    res = SimpleNamespace(cycles=_cycles(v, np.full(n, 0.025)), summary={"source": {"file": "run.h5"},
                                                                          "warnings": []})
    said = _caught(lambda: _check_level_shift(res))
    assert len(said) == 1
    in_both_words(said[0], swaps)
    assert res.summary["warnings"] == [said[0].cli_message]


def test_a_suspect_strike_names_window():
    """_check_strikes_at (the outlier and period warnings): 'analyse the parts before and after it with --stop /
    --start' -> window=(start_s, stop_s)."""
    from pipeline.analysis import _check_strikes_at

    cli, library = _check_strikes_at([1.23456], WORDS["cli"]), _check_strikes_at([1.23456], WORDS["api"])
    assert cli == ("Check the P2 trace (and P1) at the strike at 1.2346 s; if a strike is wrong, analyse the parts "
                   "before and after it with --stop / --start.")
    assert library == cli.replace("--stop / --start", "window=(start_s, stop_s)")


def test_a_slowing_piston_names_window():
    """_warn_secondary's dips: '--start/--stop can leave them out' -> window=(start_s, stop_s)."""
    from pipeline.analysis import _warn_secondary

    found = [{"kind": kind, "cycle": c, "split_at": 20000 + c * 5000, "v_secondary": 1.0, "v_main": 10.2,
              "v_whole": 10.0, "v_low": 0.5} for c, kind in ((1, "found"), (2, "low"))]
    notices = []
    said = _caught(lambda: _warn_secondary(found, {1, 2}, 10, 7.93, 204800.0, 0.0, "run.h5", notices))
    low = [m for m in said if "slows to" in str(m)]
    assert len(low) == 1, [str(m) for m in said]
    in_both_words(low[0], [("--start/--stop can", "window=(start_s, stop_s) can")])
    assert low[0].cli_message in notices


# --- the readers' and the report's messages that still said --fs, --format, --unit --------------------------

def _with_rate(path, fs):
    """``path``, a canonical recording (or analysis.h5), with ``sample_rate_hz`` set to ``fs`` in its metadata."""
    with h5py.File(path, "r+") as h5:
        meta = json.loads(h5.attrs["metadata"])
        meta["sample_rate_hz"] = fs
        h5.attrs["metadata"] = json.dumps(meta)
    return path


DAMAGED_RATE = ("Re-run drillproc ingest on the source (with --fs if its rate is wrong).",
                "Ingest the source again (pipeline.ingest.ingest, with fs= if its rate is wrong).")


def test_a_canonical_recordings_damaged_rate_names_fs(tmp_path):
    """canonical.read: 'Re-run drillproc ingest on the source (with --fs if its rate is wrong)' to pipeline.read
    too: there it names pipeline.ingest.ingest and fs=; drillproc ingest prints the text before."""
    bad = _with_rate(written(tmp_path, "bad", constructed()), 1e9)
    with pytest.raises(DrillprocError) as caught:
        read(bad)
    in_both_words(caught.value, [DAMAGED_RATE])
    assert caught.value.cli_message == (f"{bad}: sample_rate_hz = 1e+09 in the metadata is outside 1-1e+08 Hz; the "
                                        f"file is damaged. {DAMAGED_RATE[0]}")
    line = run("ingest", bad, "-o", tmp_path / "again.h5").output.strip()
    assert line == f"drillproc: error: {caught.value.cli_message}"


def test_the_report_keeps_the_cli_form_of_a_recordings_error(tmp_path):
    """load_results rebuilt the reader's FormatError as '--measured: ...' from str() alone, so the report printed
    the library's words once the reader had two (session 23): it keeps the reader's CLI form."""
    from pipeline.report.inputs import load_results

    rec = written(tmp_path, "rec", constructed())
    assert cli_run("analyse", rec, "-o", tmp_path / "an", "--no-figures", "--no-sensitivity").exit_code == 0
    h5 = _with_rate(tmp_path / "an" / "analysis.h5", 1e9)
    with pytest.raises(DrillprocError) as caught:
        load_results(tmp_path / "an", "analysis")
    # the report's own words too: measured_dir, the argument of build_report (--measured was left until session 23's
    # later commits: tests/test_library_wording_report.py)
    in_both_words(caught.value, [DAMAGED_RATE, ("--measured: ", "measured_dir: ")])
    assert caught.value.cli_message.startswith(f"--measured: {h5}: sample_rate_hz = 1e+09")
    line = run("report", "--measured", tmp_path / "an", "-o", tmp_path / "rep").output.strip()
    assert line == f"drillproc: error: {caught.value.cli_message}"


def test_the_report_notes_an_unreadable_source_in_the_cli_words(tmp_path):
    """The measured pressures come from the analysed recording when analysis.h5 has none; if that file cannot
    be read, the report's note quoted str() of the error, the library's words once the reader had two (session
    23): a note kept in the report's files reads as the CLI words it, whoever built the report."""
    from pipeline.recording import file_sha256
    from pipeline.report.inputs import load_results

    rec = written(tmp_path, "rec", constructed())
    assert cli_run("analyse", rec, "-o", tmp_path / "an", "--no-figures", "--no-sensitivity").exit_code == 0
    _with_rate(rec, 1e9)
    summary_path = tmp_path / "an" / "summary.json"
    summary = json.loads(summary_path.read_text())
    summary["source"]["sha256"] = file_sha256(rec)          # the same file, damaged: no "has changed" note
    summary_path.write_text(json.dumps(summary))
    with pytest.warns(DrillprocWarning, match="the report leaves out the pressure overlays") as caught:
        note = load_results(tmp_path / "an", "analysis").pressures_note
    assert note == f"source recording '{rec}' could not be read: " + (
        f"{rec}: sample_rate_hz = 1e+09 in the metadata is outside 1-1e+08 Hz; the file is damaged. "
        f"{DAMAGED_RATE[0]}")
    # the warning (a bare log line before session 23's later commits) words the note for its reader
    said = [w.message for w in caught if "pressure overlays" in str(w.message)]
    assert len(said) == 1
    assert said[0].cli_message == f"--measured: {note.rstrip('.')}: the report leaves out the pressure overlays."
    in_both_words(said[0], [("--measured: ", "measured_dir: "), (DAMAGED_RATE[0][:-1], DAMAGED_RATE[1][:-1])])


def test_an_unknown_format_names_format(tmp_path):
    """detect_format's 'Name one with --format.' -> format= (pipeline.read, pipeline.ingest.ingest)."""
    junk = tmp_path / "junk.dat"
    junk.write_bytes(bytes(range(256)) * 8)
    with pytest.raises(DrillprocError) as caught:
        read(junk)
    in_both_words(caught.value, [("Name one with --format.", "Name one with format=.")])
    for command in (("info", junk), ("ingest", junk, "-o", tmp_path / "o.h5")):
        assert run(*command).output.strip() == f"drillproc: error: {caught.value.cli_message}"


@pytest.mark.parametrize("unit, swaps", [
    ("furlong", [("--unit CHANNEL=UNIT", "units={'CHANNEL': 'UNIT'}")]),
    ("bar(a)", [("drillproc ingest --ambient 101.3kPa", "ambient=101300, in Pa absolute"),
                ("--unit CHANNEL=bar", "units={'CHANNEL': 'bar'}")]),
    ("mPa", [("--unit CHANNEL=MPa", "units={'CHANNEL': 'MPa'}")])])
def test_factor_to_pa_and_normalize_unit_name_units(unit, swaps):
    """pipeline.units.factor_to_pa / normalize_unit without words= refused in the CLI's words (--unit CHANNEL=UNIT):
    they name units= now, and carry the CLI's text as cli."""
    from pipeline.units import factor_to_pa, normalize_unit

    for call in (factor_to_pa, normalize_unit):
        with pytest.raises(DrillprocError) as caught:
            call(unit)
        in_both_words(caught.value, swaps)


def _labels(path, third, fourth):
    path.write_text(f"Time [s],P1 [bar],P2 [bar],{third} [bar],{fourth} [bar]\n" + "".join(
        f"{i / 204800:.10g},{100 + i % 7},{50 + i % 5},{20 + i % 3},{30 + i % 4}\n" for i in range(300)))
    return path


def test_a_channel_map_of_labels_that_differ_only_in_case_says_so(tmp_path):
    """'--channel P3=marker' of 'Marker [bar]' and 'MARKER [bar]' said "They share the label", which they do not
    (as --drop said, session 22): they differ only in letter case, which a mapping does not tell apart."""
    src = _labels(tmp_path / "case.csv", "Marker", "MARKER")
    said = ("{given}: ambiguous, matches 'Marker [bar]' (#3), 'MARKER [bar]' (#4). Their labels differ only in letter "
            "case, which {option} does not tell apart: choose one by its number, e.g. {number}.")
    with pytest.raises(DrillprocError) as caught:
        read(src, channel_map={"P3": "marker"})
    assert str(caught.value) == said.format(given="channel_map={'P3': 'marker'}", option="channel_map",
                                            number="channel_map={'P3': '#3'}")
    cli = said.format(given="--channel P3=marker", option="--channel", number="--channel P3=#3")
    assert caught.value.cli_message == cli
    assert run("ingest", src, "--channel", "P3=marker", "-o", tmp_path / "o.h5").output.strip() == \
        f"drillproc: error: {cli}"
    # labels spelled alike keep the advice before
    alike = _labels(tmp_path / "alike.csv", "Marker", "Marker")
    with pytest.raises(DrillprocError) as caught:
        read(alike, channel_map={"P3": "marker"})
    assert str(caught.value).endswith("They share the label: choose one by its number, e.g. "
                                      "channel_map={'P3': '#3'}.")
