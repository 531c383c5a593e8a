"""A library call's messages name the library's arguments; the command line prints its own text, as before.

Session 21 converted most reader errors (``drop=``, ``channel_map=``, ``units=``, ``fs=``, ``allow_gaps=True``);
these are the ones it left (session 22): the text reader's ``--drop`` advice, ``--fs`` in the refusal of a
clock-time column, the unit-case advice of a ``units=`` override, ``Recording.require``'s ``--channel``, and the
readers' warnings. Each test gives the library's message and the CLI's line, which is the text before.
"""

import json
import warnings

import h5py
import pytest

from pipeline import read
from pipeline.errors import DrillprocWarning

from io_samples import run

FS = 204800


def warned(result):
    """The ``drillproc: warning:`` lines of a CLI run."""
    return [ln for ln in result.output.splitlines() if ln.startswith("drillproc: warning:")]


def cli_run(*args):
    """``drillproc ARGS`` with its warnings shown, as outside pytest (not raised)."""
    with warnings.catch_warnings():
        warnings.simplefilter("always", DrillprocWarning)
        return run(*args)


def provenance_warnings(path):
    with h5py.File(path, "r") as h5:
        return json.loads(h5.attrs["metadata"])["provenance"].get("warnings")


def test_the_readers_rate_warnings_name_fs_and_the_cli_and_the_files_keep_fs_option(tmp_path):
    """'the samples are timed at --fs', 'give the rate with --fs', 'give it with --fs' in a warning of
    pipeline.read(..., fs=...): the library's warning names fs; the CLI prints the text before, and the provenance
    of the file written, whichever interface wrote it, keeps that text."""
    coarse = tmp_path / "coarse.csv"
    coarse.write_text("\n".join(["Time [s],P1 [bar],P2 [bar]"]
                                + [f"{i / 10000:.3f},{100 + i % 7},{50 + i % 5}" for i in range(400)]) + "\n")
    unitless = tmp_path / "unitless.csv"
    unitless.write_text("time,P1 [bar],P2 [bar]\n" + "".join(f"{i * 1000 / FS:.9f},{100 + i % 7},{50 + i % 5}\n"
                                                             for i in range(400)))
    slow = tmp_path / "slow.txt"
    slow.write_text("\n".join(["Sampling frequency\t204.800 Hz", "P1 [bar]\tP2 [bar]"]
                              + [f"{100 + i % 7}\t{50 + i % 5}" for i in range(300)]) + "\n")
    repeats = ("the time column 'Time [s]' repeats times (0 s at line 3, 359 times in 399 rows: printed with too few "
               "digits to tell the samples apart); the samples are timed at {}, and lost rows cannot be found from "
               "that column.")
    no_unit = ("the time column 'time' has no unit, so it was read as seconds, which gives 204.8 Hz; a percussion "
               "recording is sampled at tens of kHz. If the times are in ms or µs, name the unit in the header (e.g. "
               "'Time [ms]') or give the rate with {}.")
    below = ("header 'Sampling frequency' (204.800 Hz) gives 204.8 Hz, below 1 kHz; a percussion recording is sampled "
             "at tens of kHz (the paper's SCADAS at 204.8 kHz). If the export writes the rate in another unit "
             "(204.800 Hz for 204.8 kHz), give it with {}.")
    for src, options, said, api, cli in ((coarse, {"fs": 10000}, repeats, "fs", "--fs"),
                                         (unitless, {}, no_unit, "fs=", "--fs"),
                                         (slow, {}, below, "fs=", "--fs")):
        with pytest.warns(DrillprocWarning) as record:
            rec = read(src, **options)
        first = record[0].message
        assert str(first) == f"{src}: {said.format(api)}"
        assert first.cli_message == f"{src}: {said.format(cli)}"
        assert rec.provenance["warnings"][0] == first.cli_message      # (as a file written from it keeps it)
        args = [f"--{k}={v}" for k, v in options.items()]
        result = cli_run("ingest", src, "-o", tmp_path / f"{src.stem}.h5", *args)
        assert result.exit_code == 0, result.output
        assert warned(result)[0] == f"drillproc: warning: {src}: {said.format(cli)}"
        assert provenance_warnings(tmp_path / f"{src.stem}.h5")[0] == f"{src}: {said.format(cli)}"
