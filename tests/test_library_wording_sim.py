"""A failed simulation's reason names the library's arguments to a library caller; the CLI prints its own text.

"Simulate longer (--duration)" and "simulate at least 0.3 s ... with --duration" reached a caller of
:func:`pipeline.sim.simulate.simulate` and :func:`pipeline.sim.sweep.sweep` in the CLI's words (through
:attr:`SimulationResult.message`, the :class:`SimulationError` of ``cycles_frame``/``write``, a sweep's
``messages`` and the error of a sweep whose every run failed). The library's text names ``duration=``; the CLI's
form travels alongside (:attr:`SimulationResult.cli_message`, :meth:`SweepResult.cli_message`) and is what
``drillproc simulate``/``sweep`` print and ``sweep.csv`` keeps, whichever interface wrote it (session 23).
"""

from __future__ import annotations

import re

import pandas as pd
import pytest

from pipeline.sim.simulate import SimulationError, simulate
from pipeline.sim.sweep import sweep

from io_samples import run

#: a ``--`` option of the command line in a message
OPTION = re.compile(r"(?<![\w-])--[a-z]")

#: (overrides, duration, a part of the message, the CLI's words -> the library's)
FAILED = {
    "too short for one sample": ({}, 1e-9, "holds fewer than two output samples; simulate at least 0.3 s",
                                 ("with --duration.", "with duration=.")),
    "too few strikes": ({"P_in": 2e6}, 0.25, "the piston struck only 3 times",
                        ("Simulate longer (--duration) if", "Simulate longer (duration=) if")),
    "not settled": ({}, 0.12, "did not settle within 0.002",
                    ("Simulate longer (--duration) or", "Simulate longer (duration=) or")),
}


def in_both_words(library: str, cli: str, swaps) -> None:
    """``library`` is ``cli`` with each ``(option, argument)`` of ``swaps`` swapped, and names no option."""
    expected = cli
    for option, argument in swaps:
        assert option in cli, (option, cli)
        expected = expected.replace(option, argument)
    assert library == expected
    assert not OPTION.search(library), library


@pytest.fixture(scope="module")
def failed():
    return {name: simulate(duration=duration, overrides=overrides)
            for name, (overrides, duration, _, _) in FAILED.items()}


@pytest.mark.parametrize("name", list(FAILED))
def test_a_failed_runs_message_names_duration(failed, name):
    res = failed[name]
    _, _, find, swap = FAILED[name]
    assert not res.success and find in res.message
    in_both_words(res.message, res.cli_message, [swap])
    assert f"failed: {res.message}" in repr(res)


@pytest.mark.parametrize("name", list(FAILED))
def test_cycles_frame_and_write_of_a_failed_run_name_duration(failed, tmp_path, name):
    res = failed[name]
    swap = FAILED[name][3]
    for call in (res.cycles_frame, lambda: res.write(tmp_path / "out")):
        with pytest.raises(SimulationError) as caught:
            call()
        assert res.message in str(caught.value) and res.cli_message in caught.value.cli_message
        in_both_words(str(caught.value), caught.value.cli_message, [swap])
    assert not (tmp_path / "out").exists()


def test_a_run_that_succeeds_or_fails_without_advice_has_one_wording():
    never = simulate(duration=0.2, overrides={"delta": 1e-5})
    assert not never.success and never.cli is None and never.cli_message == never.message
    assert "--" not in never.message


@pytest.mark.parametrize("name, args", [
    ("too short for one sample", ["--duration", "1e-9"]),
    ("not settled", ["--duration", "0.12"])])
def test_drillproc_simulate_prints_the_cli_words(failed, tmp_path, name, args):
    res = failed[name]
    result = run("simulate", *args, "-o", tmp_path / "s")
    assert result.exit_code == 2 and not (tmp_path / "s").exists()
    assert result.output.strip() == f"drillproc: error: Simulation failed: {res.cli_message} Nothing was written."
    assert "--duration" in res.cli_message


def test_a_sweeps_failed_row_names_fs_out_and_sweep_csv_keeps_the_cli_words(tmp_path):
    """fs_out = 1 Hz over 0.3 s is no output sample: its row fails, the other runs. The message names the rate
    (it said "simulate at least 0.3 s ... with --duration" for a 0.3 s run: session 25's bad-input audit)."""
    res = sweep({"fs_out": [1.0, 204800.0]}, duration=0.3, workers=1)
    assert res.success == [False, True]
    in_both_words(res.messages[0], res.cli_message(0),
                  [("(--set fs_out=204800;", "(params=pipeline.load_params(overrides={'fs_out': 204800});")])
    assert res.cli_message(1) == res.messages[1]
    res.write(tmp_path / "sw")
    status = pd.read_csv(tmp_path / "sw" / "sweep.csv", comment="#").run_status
    assert status[0] == f"failed: {res.cli_message(0)}" and status[1] == "ok"
    # the CLI's line for the row: its words
    result = run("sweep", "--set", "fs_out=1,204800", "--duration", "0.3", "--workers", "1", "-o", tmp_path / "cli")
    assert result.exit_code == 1
    assert f"fs_out=1.0 Hz: FAILED: {res.cli_message(0)}" in result.output.splitlines()
    assert (tmp_path / "cli" / "sweep.csv").read_text() == (tmp_path / "sw" / "sweep.csv").read_text()


def test_a_sweep_whose_every_run_failed_names_duration_in_its_first_message(tmp_path):
    res = sweep({"delta": [1e-4, 1.1e-4]}, duration=1e-9, workers=1)
    assert res.success == [False, False]
    with pytest.raises(SimulationError) as caught:
        res.write(tmp_path / "sw")
    library, cli = str(caught.value), caught.value.cli_message
    assert res.messages[0] in library and res.cli_message(0) in cli
    in_both_words(library, cli, [("with --duration.)", "with duration=.)"),
                                 ("simulate longer with --duration.", "simulate longer with duration= of sweep.")])
    assert not (tmp_path / "sw").exists()


def test_a_sweep_result_built_without_cli_messages_keeps_its_messages():
    """A SweepResult made by hand (no ``cli_messages``) words its rows as ``messages``."""
    from pipeline.sim.sweep import SweepResult

    res = SweepResult(names=["delta"], rows=[{}, {}], success=[True, False], messages=["", "x"])
    assert res.cli_messages == [] and res.cli_message(1) == "x"
