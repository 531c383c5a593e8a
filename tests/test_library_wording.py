"""A library call's messages name the library's arguments; the command line prints its own text, as before.

Session 21 converted most reader errors (``drop=``, ``channel_map=``, ``units=``, ``fs=``, ``allow_gaps=True``);
these are the ones it left (session 22): the text reader's ``--drop`` advice, ``--fs`` in the refusal of a
clock-time column, the unit-case advice of a ``units=`` override, ``Recording.require``'s ``--channel``, and the
readers' warnings. Each test gives the library's message and the CLI's line, which is the text before.
"""

import json
import re
import warnings

import h5py
import numpy as np
import pytest

from pipeline import Recording, read
from pipeline.analysis import analyse
from pipeline.errors import ChannelError, DrillprocError, DrillprocWarning, UnitError
from pipeline.ingest import ingest

from io_samples import one_line_error, run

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


HEADER = ["Project\tRig A", f"Sampling frequency\t{FS} Hz"]


def export(path, extra=None, at=5, name="Marker", time=None, n=300, time_name="Time", time_unit="s"):
    """A Testlab-style text export (header, names row, units row, time and P1-P4 in bar); ``extra(i)`` the cell of
    an added column at field ``at``, ``time(i)`` the time cells."""
    names, units = [time_name, "P1", "P2", "P3", "P4"], [time_unit, "bar", "bar", "bar", "bar"]
    rows = [[time(i) if time else f"{i / FS:.10g}", f"{100 + i % 7}.25", f"{50 + i % 5}.5", f"{20 + i % 3}",
             f"{30 + i % 4}.125"] for i in range(n)]
    if extra is not None:
        names.insert(at, name)
        units.insert(at, "-")
        for i, r in enumerate(rows):
            r.insert(at, extra(i))
    path.write_text("\n".join(HEADER + ["\t".join(names), "\t".join(units)] + ["\t".join(r) for r in rows]) + "\n")
    return path


def with_row_spoilt(path, count):
    """``path`` with a word in a pressure of its first ``count`` data rows."""
    lines = path.read_text().splitlines()
    top = len(HEADER) + 2
    for i in range(count):
        fields = lines[top + i].split("\t")
        fields[1 + i % 4] = "err"
        lines[top + i] = "\t".join(fields)
    path.write_text("\n".join(lines) + "\n")
    return path


def two_markers(path):
    """An export with a 'Marker' column (empty in every other row) and a 'MARKER' column after it."""
    lines = export(path, lambda i: "1" if i % 2 else "").read_text().splitlines()
    top = len(HEADER)
    lines[top] += "\tMARKER"
    lines[top + 1] += "\t-"
    for k in range(top + 2, len(lines)):
        lines[k] += "\t" + ("x" if k % 3 else "")
    path.write_text("\n".join(lines) + "\n")
    return path


def marker_csv(path):
    """A CSV whose last column ('Marker') holds one word: its names row has a field more than the data rows."""
    path.write_text("\n".join(["Time [s],P1 [bar],P2 [bar],Marker"] + [
        f"{i / 1000:.6f},{100 + i % 7},{50 + i % 5}," + ("start" if i == 5 else "") for i in range(300)]) + "\n")
    return path


def two_channels(path):
    path.write_text("Time [s],Flow [l/min],Temp [degC]\n" + "".join(f"{i / FS:.10g},{12 + i % 3},{40 + i % 2}\n"
                                                                    for i in range(50)))
    return path


@pytest.mark.parametrize("make, drop, cli, library", [
    # a column of words beside the numbers: no reader takes the file (pipeline.io.detect_format)
    (lambda p: export(p, lambda i: "OK", at=3, name="Status"), (),
     "'{src}': column 4 ('Status') holds no number in the first 200 data rows (e.g. 'OK' at line 5). drillproc reads "
     "columns of numbers only: leave it out with --drop 'Status' (or export the recording without it).",
     ("--drop 'Status'", "drop=['Status']")),
    # a marker column, empty in every other row
    (lambda p: export(p, lambda i: "1" if i % 2 else ""), (),
     "{src}: line 5, column 6 ('Marker'): empty cell, and the column is empty in 100 of the 200 rows from there: a "
     "marker or status column, not samples. drillproc reads columns of numbers only: leave it out with --drop "
     "'Marker' (or export the recording without it).", ("--drop 'Marker'", "drop=['Marker']")),
    # ... beside another, in another case: by its number
    (two_markers, (),
     "{src}: line 5, column 6 ('Marker'): empty cell, and the column is empty in 100 of the 200 rows from there: a "
     "marker or status column, not samples. drillproc reads columns of numbers only: leave it out with --drop '#5' "
     "(or export the recording without it).", ("--drop '#5'", "drop=['#5']")),
    # a word in a comment column
    (lambda p: export(p, lambda i: "hit drill" if i % 40 == 7 else "1", at=4, name="Comment"), (),
     "{src}: line 12, column 5 ('Comment'): 'hit drill' is not a number. Repair the export, or leave the column out "
     "with --drop 'Comment'.", ("--drop 'Comment'", "drop=['Comment']")),
    # a names row of a field more than the data rows (refused as the file is read: the layout keeps it)
    (marker_csv, (),
     "{src}: the names row (line 1) has 4 fields but the data rows have 3 (like line 2): column 4 ('Marker') holds "
     "no number in the first 200 data rows (e.g. 'start' at line 7). drillproc reads columns of numbers only: leave "
     "it out with --drop 'Marker' (or export the recording without it).", ("--drop 'Marker'", "drop=['Marker']")),
    # a clock-time column
    (lambda p: export(p, time=lambda i: f"01:01.{i * 5:06d}"[-12:], time_name="Abs Time", time_unit="mm:ss.ffffff"),
     (), "'{src}': line 5, column 1 ('Abs Time'): '01:01.000000' is a clock time, and drillproc needs the time axis in "
     "seconds from the start of the run. Export relative time in seconds, or leave the column out with --drop 'Abs "
     "Time' (the rate then comes from the header, or give it with --fs).",
     ("--drop 'Abs Time'", "drop=['Abs Time']", "give it with --fs", "give it with fs=")),
    # the data found far below the top, or below a row of numbers
    (lambda p: with_row_spoilt(export(p, n=3000), 1500), (),
     "{src}: the rows of numbers were found only from line 1505, below 1504 lines that would be read as the header; "
     "line 5 ('0 err 50.5 20 30.125') and 1499 more rows of numbers above it look like the start of the data: refused "
     "rather than read without them. A column that is not numbers in some rows (a marker, status or comment column) "
     "or damaged rows can cause this: leave such a column out with --drop NAME, or repair the export.",
     ("--drop NAME", "drop=['NAME']")),
    (lambda p: with_row_spoilt(export(p), 1), (),
     "{src}: line 5 ('0 err 50.5 20 30.125') is a row of numbers, but the data were found to start below it (line "
     "6), so it would name the columns: refused rather than read so. A column that is not numbers in some rows (a "
     "marker, status or comment column) or a damaged row can cause this: leave such a column out with --drop NAME, "
     "or repair the export.", ("--drop NAME", "drop=['NAME']")),
    # every channel left out
    (two_channels, ("Flow", "Temp"),
     "--drop leaves none of the channels of {src} ('Flow [l/min]', 'Temp [degC]'): leave one or more of them in.",
     ("--drop leaves", "drop leaves")),
])
def test_the_text_readers_drop_advice_names_drop_and_the_cli_prints_drop_option(tmp_path, make, drop, cli, library):
    """The text reader's advice to leave a column out said --drop (and --fs) to pipeline.read and
    pipeline.ingest.ingest too: it names drop=['Marker'] (fs=) there, and the CLI's text is the one before."""
    src = tmp_path / ("run.csv" if make in (marker_csv, two_channels) else "run.txt")
    make(src)
    options = [a for d in drop for a in ("--drop", d)]
    for command in (("ingest", src, "-o", tmp_path / "o.h5", *options), ("info", src, *options)):
        line = one_line_error(run(*command)).removeprefix("drillproc: error: ")
        assert line == cli.format(src=src)
    with pytest.raises(DrillprocError) as caught:
        read(src, drop=list(drop))
    assert caught.value.cli_message == line
    said = line
    for option, argument in zip(library[::2], library[1::2]):
        assert option in said
        said = said.replace(option, argument)
    assert str(caught.value) == said
    with pytest.raises(DrillprocError, match=f"^{re.escape(said)}$"):
        ingest(src, tmp_path / "o.h5", drop=list(drop))
    assert not (tmp_path / "o.h5").exists()


@pytest.mark.parametrize("channel, unit, ambient, cli, library", [
    ("P2", "mPa", None,
     "{src}: Unit 'mPa' for --unit P2 reads as the millipascal, which no chamber pressure is given in; if the channel "
     "is in MPa, say so with --unit P2=MPa.",
     "{src}: Unit 'mPa' for units['P2'] reads as the millipascal, which no chamber pressure is given in; if the "
     "channel is in MPa, say so with units={{'P2': 'MPa'}}."),
    ("P2", "Mbar", None,
     "{src}: Unit 'Mbar' for --unit P2 reads as the megabar, which no chamber pressure is given in; if the channel is "
     "in mbar, say so with --unit P2=mbar.",
     "{src}: Unit 'Mbar' for units['P2'] reads as the megabar, which no chamber pressure is given in; if the channel "
     "is in mbar, say so with units={{'P2': 'mbar'}}."),
    ("P1", "mPa(a)", "101.3kPa",
     "{src}: Unit 'mPa(a)' for --unit P1 reads as the millipascal, which no chamber pressure is given in; if the "
     "channel is in MPa(a), say so with --unit P1=MPa(a).",
     "{src}: Unit 'mPa(a)' for units['P1'] reads as the millipascal, which no chamber pressure is given in; if the "
     "channel is in MPa(a), say so with units={{'P1': 'MPa(a)'}}."),
    ("P1", "furlong", None,
     "Unknown pressure unit 'furlong' for --unit P1. Known units: Pa, kPa, MPa, GPa, bar, mbar, psi, hPa, kgf/cm^2. "
     "Override it with --unit CHANNEL=UNIT.",
     "Unknown pressure unit 'furlong' for units['P1']. Known units: Pa, kPa, MPa, GPa, bar, mbar, psi, hPa, kgf/cm^2. "
     "Override it with units={{'CHANNEL': 'UNIT'}}."),
    ("P1", "bar(a)", None,
     "'bar(a)' for --unit P1 is an absolute pressure; drillproc stores gauge pressure (the cavitation floor is -0.09 "
     "MPa gauge), and the ambient pressure to subtract is not in the file. Ingest it with the barometric pressure at "
     "the test (drillproc ingest --ambient 101.3kPa), export the channel as gauge pressure, or, if the sensor reads "
     "gauge after all, ingest it with --unit P1=bar.",
     "'bar(a)' for units['P1'] is an absolute pressure; drillproc stores gauge pressure (the cavitation floor is "
     "-0.09 MPa gauge), and the ambient pressure to subtract is not in the file. Ingest it with the barometric "
     "pressure at the test (ambient=101300, in Pa absolute), export the channel as gauge pressure, or, if the sensor "
     "reads gauge after all, ingest it with units={{'P1': 'bar'}}."),
])
def test_a_refused_unit_override_names_units_and_the_cli_unit_option(tmp_path, channel, unit, ambient, cli, library):
    """A unit given with units= in a case that names another unit ('mPa', the millipascal), an unknown one or an
    absolute one without ambient= was refused "for --unit P2 ... say so with --unit P2=MPa" (session 21 kept the
    CLI's words there): the library's message names units['P2'] and units={'P2': 'MPa'}, the CLI's is as before."""
    src = export(tmp_path / "run.txt")
    line = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5", "--unit", f"{channel}={unit}",
                              *(("--ambient", ambient) if ambient else ())))
    assert line == f"drillproc: error: {cli.format(src=src)}"
    kw = {"ambient": 101.3e3} if ambient else {}
    with pytest.raises(UnitError) as caught:
        read(src, units={channel: unit}, **kw)
    assert str(caught.value) == library.format(src=src)
    assert caught.value.cli_message == cli.format(src=src)


def test_a_missing_chamber_pressure_names_channel_map_and_the_cli_channel_option(tmp_path):
    """Recording.require (analyse's check for P1 and P2) advised 'Map them at ingest with --channel P2=<source
    name>' to pipeline.analysis.analyse too: it names channel_map= there; drillproc analyse prints the text before,
    for an ingested recording and for an export read straight."""
    src = tmp_path / "run.csv"
    src.write_text("Time [s],P1 [bar],P3 [bar]\n" + "".join(f"{i / FS:.10g},{100 + i % 7},{40 + i % 2}\n"
                                                            for i in range(500)))
    rec = tmp_path / "rec.h5"
    assert run("ingest", src, "-o", rec).exit_code == 0
    for path in (rec, src):
        line = one_line_error(run("analyse", path, "-o", tmp_path / "an"))
        assert line == (f"drillproc: error: {path}: required channel P2 missing; channels present: P1, P3. Map them "
                        "at ingest with --channel P2=<source name>.")
        with read(path) as recording, pytest.raises(ChannelError) as caught:
            analyse(recording, source_path=path)
        assert str(caught.value) == (f"{path}: required channel P2 missing; channels present: P1, P3. Map them at "
                                     "ingest with channel_map={'P2': '<source name>'}.")
        assert f"drillproc: error: {caught.value.cli_message}" == line
    assert not (tmp_path / "an").exists()
    with pytest.raises(ChannelError, match=r"^Required channels P2, P4 missing; channels present: P1, P3\. Map them at "
                                           r"ingest with channel_map=\{'P2': '<source name>'\}\.$"):
        Recording({"P1": np.zeros(3), "P3": np.zeros(3)}, 1000.0).require()
