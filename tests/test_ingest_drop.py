"""``--drop COLUMN`` (ingest, info) and ``drop=`` (pipeline.read, pipeline.ingest.ingest): a source column left out.

A marker, status or comment column (empty cells, words) beside the samples refused the whole text export;
the test engineer had to export the recording again without it (session 21).
"""

import json

import h5py
import numpy as np
import pytest

from pipeline import read
from pipeline.errors import ArgumentError, ChannelError, DataError
from pipeline.ingest import ingest
from pipeline.io import _common

from io_samples import make_recording, one_line_error, run, write_sample

FS = 204800
HEADER = ["Project\tRig A", f"Sampling frequency\t{FS} Hz"]


def export(path, extra=None, at=4, name="Marker", unit="-", time=None, n=300):
    """A Testlab-style text export: header, names row, units row, Time and P1-P4 (bar), and an ``extra`` column
    (``extra(i)`` -> its cell in row ``i``) inserted at field ``at`` (0-based); ``time(i)`` the time cells."""
    names, units = ["Time", "P1", "P2", "P3", "P4"], ["s", "bar", "bar", "bar", "bar"]
    rows = [[time(i) if time else f"{i / FS:.10g}", f"{100 + i % 7}.25", f"{50 + i % 5}.5", f"{20 + i % 3}",
             f"{30 + i % 4}.125"] for i in range(n)]
    if extra is not None:
        names.insert(at, name)
        units.insert(at, unit)
        for i, r in enumerate(rows):
            r.insert(at, extra(i))
    path.write_text("\n".join(HEADER + ["\t".join(names), "\t".join(units)] + ["\t".join(r) for r in rows]) + "\n")
    return path


def half_marked(i):
    return "1" if i % 2 else ""


def channels(path):
    with h5py.File(path, "r") as h5:
        return {k: h5["channels"][k][()] for k in h5["channels"]}, json.loads(h5.attrs["metadata"])


def test_a_half_filled_marker_column_is_left_out_and_the_pressures_are_bit_identical(tmp_path):
    src = export(tmp_path / "run.txt", half_marked, at=5)
    refused = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5"))
    assert "line 5, column 6 ('Marker'): empty cell" in refused
    assert "leave it out with --drop 'Marker' (or export the recording without it)." in refused
    result = run("ingest", src, "-o", tmp_path / "o.h5", "--drop", "Marker")
    assert result.exit_code == 0, result.output
    assert "left out (--drop): 'Marker'" in result.output
    assert run("ingest", export(tmp_path / "plain.txt"), "-o", tmp_path / "plain.h5").exit_code == 0
    got, meta = channels(tmp_path / "o.h5")
    want, _ = channels(tmp_path / "plain.h5")
    assert sorted(got) == ["P1", "P2", "P3", "P4"]
    for name in want:
        assert got[name].tobytes() == want[name].tobytes(), name
    assert meta["sample_rate_hz"] == FS


def test_the_drop_is_recorded_in_the_metadata_and_history(tmp_path):
    src = export(tmp_path / "run.txt", half_marked, at=3)
    rec = ingest(src, tmp_path / "o.h5", drop=("marker",))
    rec.close()
    _, meta = channels(tmp_path / "o.h5")
    prov = meta["provenance"]
    assert prov["dropped_columns"] == [{"source_name": "Marker", "given": "marker", "column": 3, "file_column": 4}]
    assert prov["options"]["drop"] == ["marker"]
    assert meta["history"][-1]["function"] == "ingest" and meta["history"][-1]["options"]["drop"] == ["marker"]
    assert [c["name"] for c in meta["channels"]] == ["P1", "P2", "P3", "P4"]


def test_a_column_is_dropped_by_its_number_among_the_data_columns(tmp_path):
    src = export(tmp_path / "run.txt", half_marked, at=3)          # data columns: P1 P2 Marker P3 P4
    result = run("ingest", src, "-o", tmp_path / "o.h5", "--drop", "#3")
    assert result.exit_code == 0, result.output
    got, meta = channels(tmp_path / "o.h5")
    assert sorted(got) == ["P1", "P2", "P3", "P4"] and meta["provenance"]["dropped_columns"][0]["given"] == "#3"
    line = one_line_error(run("ingest", src, "-o", tmp_path / "p.h5", "--drop", "#9"))
    assert line == (f"drillproc: error: --drop '#9': {src} has 5 data columns (the time column not counted), so #N "
                    "runs from #1 to #5; columns there: 'Time', 'P1', 'P2', 'Marker', 'P3', 'P4'.")
    # a column left out keeps the numbers of the others: --channel P3=#4 still names 'P3'
    with read(src, drop=["#3"], channel_map={"P3": "#4"}) as rec:
        assert rec.provenance["mapped_by"]["P3"] == "--channel" and rec.info["P3"].source_name == "P3"


def test_an_unknown_column_is_refused_with_the_close_names(tmp_path):
    src = export(tmp_path / "run.txt", half_marked)
    line = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5", "--drop", "Makrer"))
    assert line == (f"drillproc: error: --drop 'Makrer': no column 'Makrer' in {src}; did you mean 'Marker'? Columns "
                    "there: 'Time', 'P1', 'P2', 'P3', 'Marker', 'P4'.")
    assert not (tmp_path / "o.h5").exists()
    with pytest.raises(ChannelError, match=r"drop=\['Flow'\]: no column 'Flow' in .*run\.txt\. Columns there: 'Time'"):
        read(src, drop=["Flow"])


def test_a_chamber_pressure_or_a_required_channel_is_not_dropped(tmp_path):
    src = export(tmp_path / "run.txt", half_marked)
    line = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5", "--drop", "Marker", "--drop", "P2"))
    assert line == (f"drillproc: error: --drop 'P2': column 'P2' of {src} is P2 (the piston rear chamber pressure) by "
                    "its name, which drillproc analyses: a chamber pressure is not left out. If another column holds "
                    "P2, map that one with --channel P2=<source name>, and 'P2' may be dropped.")
    assert not (tmp_path / "o.h5").exists()
    flow = export(tmp_path / "flow.txt", lambda i: f"{12 + i % 3}", name="Flow", unit="l/min")
    line = one_line_error(run("ingest", flow, "-o", tmp_path / "o.h5", "--drop", "flow", "--require", "P1,Flow"))
    assert "--drop 'flow': column 'Flow' of" in line and "is channel 'Flow', which --require names" in line
    line = one_line_error(run("ingest", flow, "-o", tmp_path / "o.h5", "--drop", "Flow", "--channel", "P1=Flow"))
    assert "--channel P1=Flow names column 'Flow' of" in line and "which --drop 'Flow' leaves out" in line
    assert not (tmp_path / "o.h5").exists()


def test_a_column_of_words_or_clock_times_is_skipped_as_the_file_is_read(tmp_path):
    status = export(tmp_path / "status.txt", lambda i: "OK", at=3, name="Status")
    line = one_line_error(run("ingest", status, "-o", tmp_path / "o.h5"))
    assert "column 4 ('Status') holds no number" in line and "leave it out with --drop 'Status'" in line
    comment = export(tmp_path / "comment.txt", lambda i: "hit drill" if i % 40 == 7 else "", name="Comment")
    clock = export(tmp_path / "clock.txt", time=lambda i: f"15:44:00.{i:06d}")
    line = one_line_error(run("ingest", clock, "-o", tmp_path / "o.h5"))
    assert "'15:44:00.000000' is a clock time" in line and "leave the column out with --drop 'Time'" in line
    want, _ = (run("ingest", export(tmp_path / "plain.txt"), "-o", tmp_path / "plain.h5"),
               channels(tmp_path / "plain.h5"))[1]
    for src, column in ((status, "Status"), (comment, "Comment"), (clock, "Time")):
        result = run("ingest", src, "-o", tmp_path / f"{column}.h5", "--drop", column)
        assert result.exit_code == 0, result.output
        got, meta = channels(tmp_path / f"{column}.h5")
        assert all(got[k].tobytes() == want[k].tobytes() for k in want), column
    # the time column left out: the header's rate times the samples, and the metadata says so
    assert meta["sample_rate_hz"] == FS and meta["provenance"]["dropped_columns"][0]["time_column"] is True
    assert "first_sample_time_s" not in meta["provenance"]


def test_a_dropped_time_column_leaves_the_rate_to_the_header_or_fs(tmp_path):
    src = tmp_path / "run.csv"
    src.write_text("Time [s],P1 [bar],P2 [bar]\n" + "".join(f"{i / FS:.10g},{100 + i % 7},{50 + i % 5}\n"
                                                            for i in range(50)))
    line = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5", "--drop", "time [s]"))
    assert line == (f"drillproc: error: {src}: no sample rate found (no rate in the header or attributes, and the "
                    "time column 'Time [s]' is left out with --drop 'time [s]'). Give it with --fs, e.g. --fs 204800.")
    result = run("ingest", src, "-o", tmp_path / "o.h5", "--drop", "Time", "--fs", FS)
    assert result.exit_code == 0, result.output
    assert "samples missing from the export cannot be found" in result.output


def test_info_previews_the_drop(tmp_path):
    src = export(tmp_path / "run.txt", half_marked)
    assert "--drop 'Marker'" in one_line_error(run("info", src))
    result = run("info", src, "--drop", "Marker")
    assert result.exit_code == 0, result.output
    assert "  left out: 'Marker' (#4, --drop 'Marker')" in result.output
    assert "  P4       [Pa]" in result.output and "Marker " not in result.output.replace("'Marker'", "")


def test_other_formats_drop_a_channel_by_name(tmp_path):
    rec = make_recording(n=600)
    for fmt in ("hdf5-export", "uff", "mat", "drillproc-h5"):
        folder = tmp_path / fmt
        folder.mkdir()
        path = write_sample(fmt, rec, folder)
        out = folder / "o.h5"
        result = run("ingest", path, "-o", out, "--drop", "flow")
        assert result.exit_code == 0, (fmt, result.output)
        got, meta = channels(out)
        assert sorted(got) == ["P1", "P2", "P3", "P4"], fmt
        assert meta["provenance"]["dropped_columns"] == [{"source_name": "flow", "given": "flow", "column": 5}]
        np.testing.assert_allclose(got["P2"], rec["P2"], rtol=1e-6)
        line = one_line_error(run("ingest", path, "-o", folder / "p.h5", "--drop", "flwo"))
        assert "--drop 'flwo': no column 'flwo' in" in line and "did you mean 'flow'?" in line
    # a canonical recording too, as ingest leaves the channel out of it: pipeline.read refused drop= and
    # drillproc info --drop said "drop apply to exports only. Re-ingest it with pipeline.ingest.ingest(...)"
    canonical = tmp_path / "drillproc-h5" / "sample.h5"
    preview = read(canonical, drop=["flow"])
    assert sorted(preview.channel_names) == ["P1", "P2", "P3", "P4"]
    assert preview.provenance["dropped_columns"] == [{"source_name": "flow", "given": "flow", "column": 5}]
    np.testing.assert_allclose(preview["P2"], rec["P2"], rtol=1e-6)
    result = run("info", canonical, "--drop", "flow")
    assert result.exit_code == 0, result.output
    assert "  left out: 'flow' (#5, --drop 'flow')" in result.output and "\n  flow " not in result.output
    line = one_line_error(run("info", canonical, "--drop", "flwo"))
    assert line.startswith("drillproc: error: --drop 'flwo': no column 'flwo' in") and "did you mean 'flow'?" in line
    with pytest.raises(ArgumentError, match=r"is a drillproc recording, read as stored: fs applies to exports only"):
        read(canonical, fs=1000.0, drop=["flow"])


def test_drop_must_be_a_list_of_names(tmp_path):
    src = export(tmp_path / "run.txt", half_marked)
    with pytest.raises(ArgumentError, match=r"drop must be a list of column names \(or '#N'\), e\.g\. \['Marker'\], "
                                            r"not 'Marker'"):
        read(src, drop="Marker")
    with read(src, drop=["Marker"]) as rec:
        assert rec.channel_names == ["P1", "P2", "P3", "P4"]
        assert rec.provenance["dropped_columns"][0]["source_name"] == "Marker"
    with pytest.raises(DataError, match=r"column 5 \('Marker'\): empty cell"):
        read(src)


def test_a_row_of_extra_fields_is_still_refused_beside_a_dropped_column(tmp_path):
    """The dropped column is parsed as text, not left out with pandas' usecols, with which a row of one field
    more (a shifted row) passed without a word."""
    src = export(tmp_path / "run.txt", half_marked)
    lines = src.read_text().splitlines()
    lines[100] += "\t7"
    src.write_text("\n".join(lines) + "\n")
    line = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5", "--drop", "Marker"))
    assert line == f"drillproc: error: {src}: line 101 has 7 fields, expected 6 (like line 5). Repair the export."


def test_the_librarys_errors_name_its_arguments_and_the_cli_message_its_options(tmp_path):
    """ingest(drop=['P1 front chamber']) said "--drop 'P1 front chamber' ... map that one with --channel P1=", options
    a Python caller never saw (session 21): the library's message names drop=, channel_map=, fs=, allow_gaps=True,
    units=, and the error's cli_message, which the CLI prints, is the old text."""
    src = export(tmp_path / "run.txt", half_marked)
    src.write_text(src.read_text().replace("\tP1\t", "\tP1 front chamber\t"))
    with pytest.raises(ChannelError) as caught:
        ingest(src, tmp_path / "o.h5", drop=["P1 front chamber", "Marker"])
    assert str(caught.value) == (
        f"drop=['P1 front chamber']: column 'P1 front chamber' of {src} is P1 (the piston front chamber pressure) by "
        "its name, which drillproc analyses: a chamber pressure is not left out. If another column holds P1, map "
        "that one with channel_map={'P1': '<source name>'}, and 'P1 front chamber' may be dropped.")
    assert caught.value.cli_message == (
        f"--drop 'P1 front chamber': column 'P1 front chamber' of {src} is P1 (the piston front chamber pressure) by "
        "its name, which drillproc analyses: a chamber pressure is not left out. If another column holds P1, map "
        "that one with --channel P1=<source name>, and 'P1 front chamber' may be dropped.")
    with pytest.raises(ChannelError, match=r"^drop=\['Markr'\]: no column 'Markr' in .*; did you mean 'Marker'\?") \
            as caught:
        read(src, drop=["Markr"])
    assert caught.value.cli_message.startswith("--drop 'Markr': no column 'Markr' in ")
    with pytest.raises(ChannelError, match=r"required channel P5 not found; .* Map them with "
                                           r"channel_map=\{'P5': '<source name>'\}\.$") as caught:
        ingest(src, tmp_path / "o.h5", drop=["Marker"], require=["P5"])
    assert caught.value.cli_message.endswith("Map them with --channel P5=<source name>.")

    timeless = tmp_path / "run.csv"
    timeless.write_text("P1 [bar],P2 [bar]\n" + "".join(f"{100 + i % 7},{50 + i % 5}\n" for i in range(50)))
    with pytest.raises(DataError, match=r"no sample rate found .* Give it with fs=, e.g\. fs=204800\.$") as caught:
        read(timeless)
    assert caught.value.cli_message.endswith("Give it with --fs, e.g. --fs 204800.")

    gap = tmp_path / "gap.csv"
    gap.write_text("Time [s],P1 [bar],P2 [bar]\n" + "".join(f"{i / FS:.10g},{'nan' if i == 20 else 100},50\n"
                                                            for i in range(50)))
    with pytest.raises(DataError, match=r"Repair the export, or pass allow_gaps=True to keep them as NaN\.$") as caught:
        ingest(gap, tmp_path / "o.h5")
    assert caught.value.cli_message.endswith("Repair the export, or pass --allow-gaps to keep them as NaN.")

    twice = tmp_path / "twice.txt"
    twice.write_text("\n".join(HEADER + ["Time\tP1 [bar]\tP2", "s\tMPa\tbar"]
                               + [f"{i / FS:.10g}\t100\t50" for i in range(50)]) + "\n")
    with pytest.raises(DataError, match=r"Or give the unit with units=\{'P1': '<unit>'\}\.$") as caught:
        read(twice)
    assert caught.value.cli_message.endswith("Or give the unit with --unit P1=<unit>.")
    line = one_line_error(run("ingest", twice, "-o", tmp_path / "o.h5"))
    assert line == f"drillproc: error: {caught.value.cli_message}"


def test_a_gap_of_one_sample_is_worded_in_the_singular(tmp_path):
    """'1 missing (NaN) sample at samples 50..50' and 'gaps kept as NaN (--allow-gaps): 1 samples in Aux'
    (session 21)."""
    src = tmp_path / "gap.csv"
    src.write_text("Time [s],P1 [bar],P2 [bar],Aux\n" + "".join(
        f"{i / FS:.10g},100,50,{'nan' if i == 20 else 1}\n" for i in range(50)))
    line = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5"))
    assert line == (f"drillproc: error: {src}: channel Aux has 1 missing (NaN) sample at sample 20, "
                    "starting at line 22 (the only run of missing samples in Aux). Repair the export, or pass "
                    "--allow-gaps to keep them as NaN.")
    result = run("ingest", src, "-o", tmp_path / "o.h5", "--allow-gaps")
    assert result.exit_code == 0, result.output
    assert "gaps kept as NaN (--allow-gaps): 1 sample in Aux" in result.output
    result = run("info", tmp_path / "o.h5")
    assert "  Aux      1 run, 1 sample (sample 20)" in result.output


def test_a_short_name_of_a_long_label_is_suggested(tmp_path):
    """'--drop P1' for a column 'P1 front chamber' was refused with no suggestion (difflib finds 'P1' 0.22 from it,
    below its 0.6): the labels that begin with the words given are suggested, as the file writes them, before the
    close spellings; a name like none of the columns gets the list of them only."""
    src = export(tmp_path / "run.txt", half_marked)
    src.write_text(src.read_text().replace("\tP1\tP2\t", "\tP1 front chamber\tP2 rear chamber\t", 1))
    columns = "Columns there: 'Time', 'P1 front chamber', 'P2 rear chamber', 'P3', 'Marker', 'P4'."
    line = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5", "--drop", "P1"))
    assert line == f"drillproc: error: --drop 'P1': no column 'P1' in {src}; did you mean 'P1 front chamber'? {columns}"
    line = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5", "--drop", "p2_rear"))
    assert line == (f"drillproc: error: --drop 'p2_rear': no column 'p2_rear' in {src}; did you mean 'P2 rear "
                    f"chamber'? {columns}")
    with pytest.raises(ChannelError, match=r"^drop=\['P1'\]: no column 'P1' in .*; did you mean 'P1 front chamber'\?"):
        read(src, drop=["P1"])
    line = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5", "--drop", "Nozzle"))
    assert line == f"drillproc: error: --drop 'Nozzle': no column 'Nozzle' in {src}. {columns}"
    assert not (tmp_path / "o.h5").exists()
    labels = [_common.Column.from_label(label) for label in ("Time", "P10 spare", "P1 front chamber", "P1")]
    assert _common.close_labels(labels, "P1") == ["P1 front chamber", "P1"]          # (not 'P10 spare')
    assert _common.close_labels(labels, "Tmie") == ["Time"]


def test_two_columns_whose_labels_differ_only_in_case_are_told_apart_by_spelling_or_number(tmp_path):
    """Columns 'Marker' and 'MARKER': '--drop marker' said "They share the label", which they do not; the message
    says that they differ only in letter case, and that the spelling of one, or its number (#N, counted as
    --channel counts), picks it. Labels spelled alike still share the label."""
    src = export(tmp_path / "run.txt", half_marked)
    lines = src.read_text().splitlines()
    top = len(HEADER)
    lines[top] += "\tMARKER"
    lines[top + 1] += "\t-"
    lines[top + 2:] = [ln + f"\t{k % 2}" for k, ln in enumerate(lines[top + 2:])]
    src.write_text("\n".join(lines) + "\n")
    line = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5", "--drop", "marker"))
    assert line == ("drillproc: error: --drop 'marker': ambiguous, matches 'Marker' (#4), 'MARKER' (#6). Their labels "
                    "differ only in letter case: give one as the file spells it (--drop 'Marker'), or by its number "
                    "among the data columns, as --channel counts them (--drop '#4').")
    with pytest.raises(ChannelError, match=r"\(drop=\['Marker'\]\), or by its number among the data columns, as "
                                           r"channel_map counts them \(drop=\['#4'\]\)\.$"):
        read(src, drop=["marker"])
    for given in ("Marker", "#4"):                  # either advice leaves out 'Marker' alone
        result = run("ingest", src, "-o", tmp_path / "o.h5", "--force", "--drop", given)
        assert result.exit_code == 0, result.output
        got, meta = channels(tmp_path / "o.h5")
        assert meta["provenance"]["dropped_columns"] == [{"source_name": "Marker", "given": given, "column": 4,
                                                          "file_column": 5}]
        assert sorted(got) == ["MARKER", "P1", "P2", "P3", "P4"]
    src.write_text(src.read_text().replace("\tMARKER", "\tMarker", 1))
    line = one_line_error(run("ingest", src, "-o", tmp_path / "p.h5", "--drop", "marker"))
    assert line.endswith("matches 'Marker' (#4), 'Marker' (#6). They share the label: choose one by its number, "
                         "e.g. --drop '#4'.")


def test_a_units_row_entry_is_refused_naming_the_columns_name(tmp_path):
    """'--drop mm:ss.ffffff', the units-row entry of a Testlab clock-time column, was refused as "without column 1
    ('mm:ss.ffffff') the rows do not read as the file's columns. Export the recording without the column.": the
    refusal says whose units-row entry it is and offers the column's name, with which the file reads."""
    src = export(tmp_path / "clock.txt", time=lambda i: f"01:01.{i * 5:06d}"[-12:])
    src.write_text(src.read_text().replace("Time\tP1", "Abs Time\tP1", 1).replace("\ns\tbar", "\nmm:ss.ffffff\tbar", 1))
    line = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5", "--drop", "mm:ss.ffffff"))
    assert line == (f"drillproc: error: --drop 'mm:ss.ffffff': 'mm:ss.ffffff' is the units-row entry (line 4) of "
                    f"column 1 of {src}, not its name; the column's name is 'Abs Time' (line 3): leave the column out "
                    "with --drop 'Abs Time'.")
    with pytest.raises(ChannelError, match=r"^drop=\['mm:ss\.ffffff'\]: 'mm:ss\.ffffff' is the units-row entry .* "
                                           r"leave the column out with drop=\['Abs Time'\]\.$"):
        read(src, drop=["mm:ss.ffffff"])
    result = run("ingest", src, "-o", tmp_path / "o.h5", "--drop", "Abs Time")
    assert result.exit_code == 0, result.output
    # the units-row entry of a column of a file that reads as it is, too ('-' under 'Marker')
    marked = export(tmp_path / "marked.txt", half_marked)
    line = one_line_error(run("ingest", marked, "-o", tmp_path / "p.h5", "--drop", "-"))
    assert line == (f"drillproc: error: --drop '-': '-' is the units-row entry (line 4) of column 5 of {marked}, not "
                    "its name; the column's name is 'Marker' (line 3): leave the column out with --drop 'Marker'.")
