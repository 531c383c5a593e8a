"""Text and CSV exports: layouts, encodings, compression, mapping, units, rates and every bad input."""

import bz2
import gzip
import lzma
import re
import zipfile
from pathlib import Path

import numpy as np
import pytest

from pipeline import read
from pipeline.errors import ChannelError, DataError, DrillprocWarning, FormatError, UnitError
from pipeline.io import detect_format, text, writers
from pipeline.units import PRESSURE_UNITS, factor_to_pa

from io_samples import make_recording, one_line_error, run

FS = 204800.0


def rows(n=20, fs=FS, cols=4, time=True, sep="\t", dec=".", start=0, scale=1.0):
    """Data lines: time (optional) then ``cols`` channels, channel c sample i = 100*c + i/1000 (bar)."""
    out = []
    for i in range(start, start + n):
        vals = ([f"{i / fs:.10g}"] if time else []) + [f"{(100 * (c + 1) + i / 1000) * scale:.10g}"
                                                        for c in range(cols)]
        out.append(sep.join(v.replace(".", dec) for v in vals))
    return out


def expected(n=20, c=0, start=0):
    return (100 * (c + 1) + np.arange(start, start + n) / 1000) * 1e5


def write(path, lines, encoding="utf-8", newline="\n"):
    path.write_bytes((newline.join(lines) + newline).encode(encoding))
    return path


HEADER = ["Project\tRig A", "Run\t7", "Sampling frequency\t204800 Hz", "Oil temperature\t50 °C"]
NAMES = "Time\tP1\tP2\tP3\tP4"
UNITS = "s\tbar\tbar\tbar\tbar"


def test_key_value_header_names_units_rows(tmp_path):
    p = write(tmp_path / "a.txt", HEADER + [NAMES, UNITS] + rows())
    assert detect_format(p) == "testlab-text"
    rec = read(p)
    assert rec.fs == FS and rec.n_samples == 20
    assert rec.header["Project"] == "Rig A" and rec.header["Run"] == "7"
    assert rec.header["Oil temperature"] == "50 °C"
    np.testing.assert_allclose(rec["P1"], expected(), rtol=1e-12)
    np.testing.assert_allclose(rec["P4"], expected(c=3), rtol=1e-12)
    assert rec.info["P3"].original_unit == "bar" and rec.info["P3"].unit == "Pa"
    assert rec.provenance["reader"]["delimiter"] == "tab"


@pytest.mark.parametrize("sep", [":", "=", ";", ","])
def test_header_separators(tmp_path, sep):
    head = [f"Project{sep} Rig A", f"Sample rate{sep} 204.8 kHz", f"Operator{sep} J. Doe"]
    p = write(tmp_path / "a.txt", head + [NAMES, UNITS] + rows())
    rec = read(p)
    assert rec.fs == FS
    assert rec.header["Project"] == "Rig A" and rec.header["Operator"] == "J. Doe"


def test_begin_end_block_without_names_row_or_time(tmp_path):
    head = ["BEGIN", "RATE = 204800", "DELTA = 4.88281E-06", "CHANNELNAME = [P1, P2, P3, P4]",
            "UNIT = [bar, bar, bar, bar]", "PROJECT = rig A", "END"]
    p = write(tmp_path / "a.txt", head + rows(time=False, sep="\t"))
    rec = read(p)
    assert rec.fs == FS
    assert rec.header["PROJECT"] == "rig A"
    np.testing.assert_allclose(rec["P2"], expected(c=1), rtol=1e-12)


def test_begin_end_delta_only_is_snapped_and_recorded(tmp_path):
    head = ["BEGIN", "DELTA = 4.88281E-06", "CHANNELNAME = ['P1' 'P2']", "UNIT = [MPa, MPa]", "END"]
    p = write(tmp_path / "a.txt", head + rows(time=False, cols=2))
    rec = read(p)
    assert rec.fs == 204800.0
    rate = rec.provenance["sample_rate"]
    assert rate["snapped_from_hz"] == pytest.approx(1 / 4.88281e-06)
    np.testing.assert_allclose(rec["P1"], expected() * 10, rtol=1e-12)  # MPa, not bar


@pytest.mark.parametrize("encoding,newline", [("utf-8", "\n"), ("utf-8-sig", "\r\n"), ("latin-1", "\r\n")])
def test_encodings_and_line_endings(tmp_path, encoding, newline):
    lines = [ln.replace("\t", ";") for ln in HEADER + [NAMES, UNITS]] + rows(sep=";", dec=",")
    p = write(tmp_path / "a.txt", lines, encoding=encoding, newline=newline)
    rec = read(p)
    assert rec.header["Oil temperature"] == "50 °C"
    assert rec.header["Project"] == "Rig A"  # no BOM left on the first key
    np.testing.assert_allclose(rec["P1"], expected(), rtol=1e-12)
    assert rec.provenance["reader"]["decimal"] == ","


def test_whitespace_delimited(tmp_path):
    lines = ["Sampling frequency: 204800 Hz", "Time   P1   P2", "s  bar  bar"] + \
        ["   ".join(r.split("\t")) for r in rows(cols=2)]
    rec = read(write(tmp_path / "a.txt", lines))
    assert rec.provenance["reader"]["delimiter"] == "whitespace"
    np.testing.assert_allclose(rec["P2"], expected(c=1), rtol=1e-12)


def test_trailing_delimiter(tmp_path):
    lines = [ln + ";" for ln in ["Sampling frequency;204800 Hz", "Time;P1 [bar];P2 [bar]"] + rows(cols=2, sep=";")]
    rec = read(write(tmp_path / "a.txt", lines))
    assert rec.channel_names == ["P1", "P2"]
    np.testing.assert_allclose(rec["P2"], expected(c=1), rtol=1e-12)


@pytest.mark.parametrize("newline", ["\n", "\r\n"])
@pytest.mark.parametrize("head", [["Sampling frequency\t204800 Hz"], []], ids=["header", "no-header"])
def test_trailing_tab_delimiter(tmp_path, head, newline):
    # a TAB at the end of every row is a trailing delimiter like ',' or ';' (it was taken for an empty column)
    lines = [ln + "\t" for ln in head + [NAMES, UNITS] + rows(30)]
    p = write(tmp_path / "a.txt", lines, newline=newline)
    rec = read(p)
    assert rec.channel_names == ["P1", "P2", "P3", "P4"] and rec.fs == FS and rec.n_samples == 30
    np.testing.assert_allclose(rec["P4"], expected(30, c=3), rtol=1e-12)
    assert rec.provenance["reader"]["time_column"] == "Time"


@pytest.mark.parametrize("kind", ["gz", "bz2", "xz", "zip"])
def test_compressed_text_is_read_transparently(tmp_path, kind):
    raw = ("\n".join(HEADER + [NAMES, UNITS] + rows()) + "\n").encode()
    p = tmp_path / f"a.txt.{kind}"
    if kind == "gz":
        p.write_bytes(gzip.compress(raw))
    elif kind == "bz2":
        p.write_bytes(bz2.compress(raw))
    elif kind == "xz":
        p.write_bytes(lzma.compress(raw))
    else:
        with zipfile.ZipFile(p, "w") as zf:
            zf.writestr("export.txt", raw)
    assert detect_format(p) == "testlab-text"
    rec = read(p)
    np.testing.assert_allclose(rec["P3"], expected(c=2), rtol=1e-12)
    assert rec.provenance["reader"]["compression"] == kind.replace("gz", "gzip")


def test_zip_with_two_members_is_refused(tmp_path):
    p = tmp_path / "a.zip"
    with zipfile.ZipFile(p, "w") as zf:
        zf.writestr("a.txt", "x")
        zf.writestr("b.txt", "y")
    with pytest.raises(FormatError, match="zip archive with 2 members"):
        text.open_source(p)


@pytest.mark.parametrize("first", ["# SYNTHETIC DATA: simulated or constructed; not a field measurement",
                                   "# SYNTHETIC DATA: the measured input is constructed"])
def test_drillprocs_own_synthetic_line_marks_the_recording_synthetic(tmp_path, first):
    """A CSV starting with the line drillproc writes first in every CSV table was read as a measurement."""
    p = write(tmp_path / "s.csv", [first, "Time [s],P1 [bar],P2 [bar],P3 [bar],P4 [bar]"] + rows(sep=","))
    back = read(p)
    assert back.synthetic
    np.testing.assert_allclose(back["P1"], expected(), rtol=1e-12)
    plain = write(tmp_path / "m.csv", ["# Test: run 7", "Time [s],P1 [bar],P2 [bar],P3 [bar],P4 [bar]"]
                  + rows(sep=","))
    assert not read(plain).synthetic


def test_writer_gzip_round_trip(tmp_path):
    rec = make_recording(n=500)
    p = writers.write_testlab_text(rec, tmp_path / "s.txt.gz")
    assert p.read_bytes()[:2] == b"\x1f\x8b"
    back = read(p)
    np.testing.assert_allclose(back["P2"], rec["P2"], rtol=1e-9)
    assert back.synthetic
    # reproducible bytes: the gzip header carries no time stamp
    assert p.read_bytes()[4:8] == b"\x00\x00\x00\x00"
    again = writers.write_testlab_text(rec, tmp_path / "t.txt.gz")
    assert again.read_bytes() == p.read_bytes()


def test_plain_csv_units_from_names(tmp_path):
    lines = ["time [s],p_front [bar],p_rear [bar],valve left (MPa),Valve_Right (kPa),T_oil [°C]"]
    for i in range(10):
        lines.append(f"{i / FS:.10g},{100 + i},{150 + i},{1.5},{2500},{50}")
    p = write(tmp_path / "a.csv", lines)
    assert detect_format(p) == "csv"
    rec = read(p)
    assert rec.channel_names == ["P1", "P2", "P3", "P4", "T_oil"]
    np.testing.assert_allclose(rec["P1"], (100 + np.arange(10)) * 1e5)
    np.testing.assert_allclose(rec["P3"], 1.5e6)
    np.testing.assert_allclose(rec["P4"], 2.5e6)
    assert rec.info["P3"].original_unit == "MPa" and rec.info["P3"].source_name == "valve left (MPa)"
    assert rec.info["T_oil"].unit == "°C" and rec["T_oil"][0] == 50
    assert rec.provenance["mapped_by"]["P1"] == "name"


def test_csv_units_row(tmp_path):
    lines = ["time;P1;P2", "s;psi;MPa"] + rows(cols=2, sep=";")
    rec = read(write(tmp_path / "a.csv", lines))
    np.testing.assert_allclose(rec["P1"], expected() / 1e5 * 6894.757293168361, rtol=1e-12)
    np.testing.assert_allclose(rec["P2"], expected(c=1) * 10, rtol=1e-12)


# --- channel mapping ------------------------------------------------------------------------------------
def _csv(tmp_path, names, n=10):
    lines = [",".join(names)]
    for i in range(n):
        lines.append(",".join([f"{i / FS:.10g}"] + [str(100 + k + i) for k in range(len(names) - 1)]))
    return write(tmp_path / "m.csv", lines)


def test_explicit_mapping_wins_and_matches_without_decoration(tmp_path):
    p = _csv(tmp_path, ["time [s]", "p_rear [bar]", "P2 [bar]", "front [bar]"])
    rec = read(p, channel_map={"P2": "P_REAR"})
    assert rec.info["P2"].source_name == "p_rear [bar]"
    assert rec.provenance["mapped_by"]["P2"] == "--channel"
    # the column literally called P2 is kept under its own name, renamed so names stay unique
    assert "P2_2" in rec.channel_names and rec.info["P2_2"].source_name == "P2 [bar]"
    assert rec.info["P1"].source_name == "front [bar]"


def test_ambiguous_automatic_mapping_names_the_candidates(tmp_path):
    p = _csv(tmp_path, ["time [s]", "P2 [bar]", "p_rear [bar]"])
    with pytest.raises(ChannelError, match=r"P2 is ambiguous: columns 'P2 \[bar\]' and 'p_rear \[bar\]'"):
        read(p)
    rec = read(p, channel_map={"P2": "p_rear"})
    assert rec.info["P2"].source_name == "p_rear [bar]"


def test_mapping_to_a_missing_column_lists_the_columns(tmp_path):
    p = _csv(tmp_path, ["time [s]", "a [bar]", "b [bar]"])
    with pytest.raises(ChannelError, match=r"no column 'rear' .*columns there: 'a \[bar\]', 'b \[bar\]'"):
        read(p, channel_map={"P2": "rear"})


def test_unit_override_and_missing_unit(tmp_path):
    p = _csv(tmp_path, ["time [s]", "P1", "P2 [bar]"])
    with pytest.raises(UnitError, match=r"no unit for P1 .*units=\{'P1': 'bar'\}"):
        read(p)
    rec = read(p, units={"P1": "MPa", "P2": "psi"})
    assert rec["P1"][0] == 100e6 and rec.info["P1"].original_unit == "MPa"
    assert rec["P2"][0] == pytest.approx(101 * 6894.757293168361)


def test_unknown_unit_lists_the_known_ones(tmp_path):
    p = _csv(tmp_path, ["time [s]", "P1 [furlong]"])
    with pytest.raises(UnitError, match=r"Unknown pressure unit 'furlong'.*Known units: Pa, kPa, MPa.*bar, mbar, psi"):
        read(p)
    with pytest.raises(UnitError, match="Unknown pressure unit 'bra'"):
        read(_csv(tmp_path, ["time [s]", "P1 [bar]"]), units={"P1": "bra"})


@pytest.mark.parametrize("unit, meant", [("mPa", "MPa"), ("[mPa(g)]", "MPa"), ("Mbar", "mbar"), ("mPA", "MPa"),
                                         ("MBar", "mbar")])
def test_a_unit_whose_case_names_another_unit_is_refused(tmp_path, unit, meant):
    """'mPa' was read as MPa and 'Mbar' as mbar, case being ignored (session 19's ingest review): the
    letter says millipascal and megabar, 1e9 and 1e10 away. The file's and the option's spellings are
    refused, --unit settles it; the same letters in one case keep their usual reading."""
    p = write(tmp_path / "a.txt", HEADER + [NAMES, f"s\t{unit}\tbar\tbar\tbar"] + rows(10))
    shown = re.escape(unit.strip("[]"))
    with pytest.raises(UnitError, match=rf"a\.txt: Unit '{shown}' for P1 .*units row at line 6\) reads as the .*"
                                        rf"units=\{{'P1': '{meant}'\}}\."):
        read(p)
    assert read(p, units={"P1": meant}).info["P1"].original_unit == meant
    with pytest.raises(UnitError, match=rf"Unit '{re.escape(unit)}' for units\['P2'\] reads as the .*"
                                        rf"units=\{{'P2': '{meant}'\}}\.$"):
        read(p, units={"P1": meant, "P2": unit})
    same_case = unit.upper() if meant == "MPa" else unit.lower()
    assert factor_to_pa(same_case) == PRESSURE_UNITS[meant]


@pytest.mark.parametrize("unit, meant", [("mPa(a)", "MPa(a)"), ("Mbara", "mbar(a)")])
def test_an_absolute_unit_whose_case_names_another_unit_is_refused_with_ambient(tmp_path, unit, meant):
    """With --ambient, 'mPa(a)' was read as MPa absolute and 'Mbara' as mbar (session 20's verification
    review): the case clash is judged before the absolute path, and the advice keeps the mark."""
    p = write(tmp_path / "a.txt", HEADER + [NAMES, f"s\t{unit}\tbar\tbar\tbar"] + rows(10))
    with pytest.raises(UnitError, match=rf"Unit '{re.escape(unit)}' for P1 .* reads as the .*units="
                                        rf"\{{'P1': '{re.escape(meant)}'\}}\."):
        read(p, ambient=101.3e3)
    assert read(p, ambient=101.3e3, units={"P1": meant}).info["P1"].original_unit == meant


def test_unknown_unit_in_a_units_row_is_named_not_taken_for_names(tmp_path):
    p = write(tmp_path / "a.txt", HEADER + [NAMES, "s\tfurlong\tbar\tbar\tbar"] + rows(10))
    with pytest.raises(UnitError, match=r"Unknown pressure unit 'furlong' for P1.*Known units: Pa"):
        read(p)


@pytest.mark.parametrize("sep", ["\t", ","])
def test_a_units_row_of_unknown_units_under_a_names_row_is_named(tmp_path, sep):
    # every pressure unit unknown: the row still is the units row (it was taken for the names row, the names
    # row for a header field 'Time', and the channels became 's', 'furlong', 'furlong_2' ... without units)
    head = ["Sampling frequency\t204800 Hz"] if sep == "\t" else []
    units = sep.join(["s"] + ["furlong"] * 4)
    p = write(tmp_path / "a.txt", head + [NAMES.replace("\t", sep), units] + rows(10, sep=sep))
    line = len(head) + 2
    with pytest.raises(UnitError, match=rf"a.txt: Unknown pressure unit 'furlong' for P1 \(column 2 'P1', units row "
                                        rf"at line {line}\)\. Known units: Pa.*units=\{{'P1': 'bar'\}}"):
        read(p)
    rec = read(p, units={f"P{i}": "bar" for i in range(1, 5)})     # the names row gives the names
    assert rec.channel_names == ["P1", "P2", "P3", "P4"] and "Time" not in rec.header
    np.testing.assert_allclose(rec["P3"], expected(10, c=2), rtol=1e-12)


def test_a_two_column_units_row_of_an_unknown_unit_is_named(tmp_path):
    p = write(tmp_path / "a.txt", ["Sampling frequency\t204800 Hz", "Time\tP1", "s\tfurlong"] + rows(10, cols=1))
    with pytest.raises(UnitError, match=r"Unknown pressure unit 'furlong' for P1 \(column 2 'P1', units row at "
                                        r"line 3\)"):
        read(p)


def test_an_all_unknown_units_row_names_the_time_unit(tmp_path):
    # was "no sample rate found (... no time column)": the time column's unit is what is wrong
    lines = ["Time,P1,P2,P3,P4", ",".join(["furlong"] * 5)] + rows(10, sep=",")
    with pytest.raises(UnitError, match=r"a.csv: the time column \(column 1 'Time', units row at line 2\) has the "
                                        r"unit 'furlong', which is not a time unit \(known: s, ms"):
        read(write(tmp_path / "a.csv", lines))


def test_a_time_label_with_an_unknown_unit_is_named(tmp_path):
    lines = ["Time [fortnight],P1 [bar]"] + [f"{i},{100 + i}" for i in range(10)]
    with pytest.raises(UnitError, match=r"the time column \(column 1 'Time \[fortnight\]' at line 1\) has the unit "
                                        r"'fortnight', which is not a time unit"):
        read(write(tmp_path / "a.csv", lines))
    # a known unit that is not a time unit: a data column that happens to be called 't' (temperature)
    rec = read(write(tmp_path / "b.csv", ["t [°C],P1 [bar]"] + [f"{50 + i},{100 + i}" for i in range(10)]), fs=FS)
    assert rec.channel_names == ["P1", "t"] and rec.info["t"].unit == "°C"


@pytest.mark.parametrize("names,units,bad", [
    (NAMES + "\tP5", "s\tbar\tbar\tbar\tbar\tbar",
     r"units row \(line 3\) has 6 fields, like the names row \(line 2\),"),
    (NAMES + "\tP5", UNITS, r"names row \(line 2, above the units row\) has 6 fields"),
    (NAMES, "s\tbar\tbar", r"units row \(line 3\) has 3 fields"),
    (NAMES, UNITS + "\tbar", r"units row \(line 3\) has 6 fields"),
    (NAMES + "\tP5", None, r"names row \(line 2\) has 6 fields"),
], ids=["extra-name-and-unit", "extra-name", "short-units", "extra-unit", "extra-name-no-units"])
def test_names_or_units_row_with_the_wrong_field_count_names_the_line(tmp_path, names, units, bad):
    # these were taken for header fields: the channels became 'column 1..5' and the time column a channel
    lines = ["Sampling frequency\t204800 Hz", names] + ([units] if units else []) + rows(10)
    with pytest.raises(DataError, match=rf"a.txt: the {bad} but the data rows have 5 \(like line "
                                        rf"{4 if units else 3}\); it must have one field per data column"):
        read(write(tmp_path / "a.txt", lines))


def test_empty_last_unit_and_header_rows_with_a_trailing_delimiter(tmp_path):
    data = [r + "\t7" for r in rows(10)]                       # a sixth column, 'flow', without a unit
    rec = read(write(tmp_path / "a.txt", ["Sampling frequency\t204800 Hz", NAMES + "\tflow", UNITS + "\t"] + data))
    assert rec.channel_names == ["P1", "P2", "P3", "P4", "flow"] and rec.info["flow"].original_unit is None
    # a trailing delimiter on the names and units rows only (they were taken for header fields)
    rec = read(write(tmp_path / "b.txt", ["Sampling frequency\t204800 Hz", NAMES + "\t", UNITS + "\t"] + rows(10)))
    assert rec.channel_names == ["P1", "P2", "P3", "P4"] and rec.info["P1"].original_unit == "bar"


def test_a_units_row_needs_a_names_row(tmp_path):
    p = write(tmp_path / "a.txt", ["Sampling frequency\t204800 Hz", UNITS] + rows(10))
    with pytest.raises(DataError, match=r"line 2 is a units row but no names row precedes it"):
        read(p)


def test_a_units_row_under_a_begin_block_naming_the_channels(tmp_path):
    head = ["BEGIN", "RATE = 204800", "CHANNELNAME = [P1, P2, P3, P4]", "END", "bar\tbar\tbar\tMPa"]
    rec = read(write(tmp_path / "a.txt", head + rows(10, time=False)))
    assert rec.channel_names == ["P1", "P2", "P3", "P4"]
    assert rec.info["P4"].original_unit == "MPa"
    np.testing.assert_allclose(rec["P4"], expected(10, c=3) * 10, rtol=1e-12)


def test_unit_override_for_unknown_channel(tmp_path):
    with pytest.raises(ChannelError, match=r"units=\{'P7': 'bar'\}: no channel 'P7'"):
        read(_csv(tmp_path, ["time [s]", "P1 [bar]"]), units={"P7": "bar"})


# --- sample rate ------------------------------------------------------------------------------------------
def test_no_rate_anywhere_suggests_fs(tmp_path):
    lines = ["P1 [bar],P2 [bar]"] + rows(time=False, cols=2, sep=",")
    p = write(tmp_path / "a.csv", lines)
    with pytest.raises(DataError, match="no sample rate found.*fs=, e.g. fs=204800"):
        read(p)
    rec = read(p, fs=102400)
    assert rec.fs == 102400 and rec.provenance["sample_rate"]["from"] == "--fs"


@pytest.mark.parametrize("value", ["0", "-204800", "nan", "fast", "0 Hz", "204800 furlongs"])
def test_an_invalid_header_rate_is_named(tmp_path, value):
    # was "no sample rate found (no rate in the header ... and no time column)"
    lines = [f"Sampling frequency\t{value}", "P1\tP2", "bar\tbar"] + rows(10, time=False, cols=2)
    p = write(tmp_path / "a.txt", lines)
    with pytest.raises(DataError, match=rf"a.txt: the sample rate is invalid: header 'Sampling frequency' "
                                        rf"\({value}\) is not a positive number of Hz, and there is no time column\. "
                                        r".*fs=, e.g. fs=204800"):
        read(p)
    assert read(p, fs=FS).fs == FS          # --fs overrides it (quietly: the user gave the rate)


def test_an_invalid_header_increment_is_named(tmp_path):
    lines = ["BEGIN", "DELTA = 0", "CHANNELNAME = [P1, P2]", "UNIT = [bar, bar]", "END"] + rows(10, time=False, cols=2)
    with pytest.raises(DataError, match=r"header 'DELTA' \(0\) is not a positive time increment"):
        read(write(tmp_path / "a.txt", lines))


def test_an_invalid_header_rate_beside_a_time_column_warns(tmp_path):
    p = write(tmp_path / "a.txt", ["Sampling frequency\t0"] + [NAMES, UNITS] + rows())
    with pytest.warns(DrillprocWarning, match=r"ignored an invalid sample rate \(header 'Sampling frequency' \(0\) "
                                              r"is not a positive number of Hz\); the rate 204800 Hz comes from the "
                                              r"time column 'Time'"):
        rec = read(p)
    assert rec.fs == FS


def test_header_rate_contradicting_time_column(tmp_path):
    head = ["Sampling frequency\t102400 Hz"]
    p = write(tmp_path / "a.txt", head + [NAMES, UNITS] + rows())
    with pytest.raises(DataError, match=r"102400 Hz but the time column 'Time' gives 204800 Hz.*fs="):
        read(p)
    with pytest.warns(DrillprocWarning, match=r"fs=204800 Hz overrides header 'Sampling frequency'"):
        assert read(p, fs=FS).fs == FS  # --fs overrides both, with a warning where they disagree


def test_small_disagreement_within_tolerance_passes(tmp_path):
    head = ["Sampling frequency\t204900 Hz"]  # 0.05 % off the time column
    rec = read(write(tmp_path / "a.txt", head + [NAMES, UNITS] + rows()))
    assert rec.fs == 204900.0


def test_time_column_alone_gives_the_rate(tmp_path):
    rec = read(write(tmp_path / "a.csv", ["Time [ms],P1 [bar]"] +
                     [f"{i / FS * 1e3:.12g},{100 + i}" for i in range(50)]))
    assert rec.fs == FS
    assert rec.provenance["sample_rate"]["from"] == "the time column 'Time [ms]'"


def test_time_not_increasing_names_the_line(tmp_path):
    data = rows(8)
    data[5], data[6] = data[6], data[5]
    p = write(tmp_path / "a.txt", HEADER + [NAMES, UNITS] + data)
    with pytest.raises(DataError, match=r"time not increasing at line 13 "):
        read(p)


def test_time_jump_is_missing_samples(tmp_path):
    data = rows(8)
    del data[4:6]
    p = write(tmp_path / "a.txt", HEADER + [NAMES, UNITS] + data)
    with pytest.raises(DataError, match=r"time jumps .* at line 11: samples are missing"):
        read(p)


@pytest.mark.parametrize("sep", ["\t", ",", " "])
def test_blank_lines_in_place_of_data_rows_are_named(tmp_path, sep):
    # two data rows exported as blank lines: the samples are missing on those lines, not on the
    # next data line (the message named line 13 before)
    data = rows(12, sep=sep)
    data[4:6] = ["", "  " if sep != " " else ""]
    p = write(tmp_path / "a.txt", [h.replace("\t", sep) for h in HEADER[2:3] + [NAMES, UNITS]] + data)
    with pytest.raises(DataError, match=r"time jumps .* at lines 8-9, blank \(the data resume on line 10\): "
                                        r"samples are missing"):
        read(p)


@pytest.mark.parametrize("chunk", [None, 300])
def test_one_blank_line_in_place_of_a_row_is_refused(tmp_path, monkeypatch, chunk):
    # times exact to the printed digits: the step over the lost sample is 2.0 intervals, which the
    # time-jump test (> 2 intervals) let through, so the sample was lost without a word
    if chunk:
        monkeypatch.setattr(text, "CHUNK_BYTES", chunk)      # blank lines on and near block boundaries
    data = [f"{i / 256000:.10g},{100 + i % 7}" for i in range(200)]
    for k in (37, 38, 90, 121):
        lost = list(data)
        lost[k] = ""
        p = write(tmp_path / f"lost{k}.csv", ["Sampling frequency,256000 Hz", "Time,P1", "s,bar"] + lost)
        with pytest.raises(DataError, match=rf"at line {k + 4}, blank \(the data resume on line {k + 5}\): "
                                            "samples are missing"):
            read(p)
        # a blank line between intact rows loses nothing and reads as before
        kept = list(data)
        kept.insert(k, " ")
        rec = read(write(tmp_path / f"kept{k}.csv", ["Sampling frequency,256000 Hz", "Time,P1", "s,bar"] + kept))
        np.testing.assert_array_equal(rec["P1"], (100 + np.arange(200) % 7) * 1e5)


def test_steps_of_two_intervals_without_a_blank_line_pass(tmp_path):
    # a time column printed coarsely (1 µs at 204.8 kHz: steps of 4-6 µs) and a real 2-interval step
    # with no blank line are judged as before (only a step beyond 2 intervals is refused there)
    coarse = [f"{i / FS:.6f},{100 + i % 7}" for i in range(3000)]
    assert read(write(tmp_path / "coarse.csv", ["Sampling frequency,204800 Hz", "Time,P1", "s,bar"] + coarse)).n_samples == 3000
    exact = [f"{i / 256000:.10g},{100 + i % 7}" for i in range(3000)]
    del exact[1234]
    rec = read(write(tmp_path / "deleted.csv", ["Time,P1", "s,bar"] + exact))
    assert rec.n_samples == 2999


def test_blank_line_without_a_time_column_is_warned_of(tmp_path):
    data = rows(12, time=False)
    data[4] = ""
    p = write(tmp_path / "a.txt", HEADER + ["P1\tP2\tP3\tP4", "bar\tbar\tbar\tbar"] + data)
    with pytest.warns(DrillprocWarning, match=r"blank data lines, the first at line 11, blank \(the data resume "
                                              r"on line 12\); with no time column"):
        rec = read(p)
    assert rec.n_samples == 11


def test_delimiters_only_line_is_named_in_a_tab_export(tmp_path):
    # a tab-delimited line of tabs only is a row of empty cells for the parser, not a blank line:
    # the message said "cannot parse the data rows from line 7 on"
    data = rows(12)
    data[4] = "\t" * 4
    p = write(tmp_path / "a.txt", HEADER + [NAMES, UNITS] + data)
    with pytest.raises(DataError, match=r"line 11, column 1 \('Time'\): empty cell"):
        read(p)


# --- bad cells, truncation, gaps ----------------------------------------------------------------------------
def test_empty_file(tmp_path):
    p = tmp_path / "e.txt"
    p.write_bytes(b"")
    with pytest.raises(FormatError, match="is empty"):
        read(p)
    g = tmp_path / "e.txt.gz"
    g.write_bytes(gzip.compress(b""))
    with pytest.raises(FormatError, match="empty after decompression"):
        text.open_source(g)


def test_not_a_recognised_format_lists_the_supported_ones(tmp_path):
    p = tmp_path / "n.txt"
    p.write_text("Dear colleague,\nplease find the results attached.\n")
    with pytest.raises(FormatError, match=r"not in a recognised format. Supported formats: drillproc-h5, mat, "
                                          r"hdf5-export, uff, testlab-text, csv. Name one with format="):
        read(p)


def test_non_numeric_cell_names_line_and_column(tmp_path):
    data = rows(10)
    data[6] = data[6].replace("\t", "\tabc\t", 1).split("\t")
    data[6] = "\t".join(data[6][:2] + data[6][3:])
    p = write(tmp_path / "a.txt", HEADER + [NAMES, UNITS] + data)
    with pytest.raises(DataError, match=r"line 13, column 2 \('P1'\): 'abc' is not a number"):
        read(p)


def test_bad_cell_in_a_two_row_file_is_named(tmp_path):
    # too few rows to judge the data block by its neighbours: the parser names the cell
    data = rows(2)
    data[1] = data[1].replace("200.001", "x")
    p = write(tmp_path / "a.txt", HEADER + [NAMES, UNITS] + data)
    with pytest.raises(DataError, match=r"line 8, column 3 \('P2'\): 'x' is not a number"):
        read(p)


def test_empty_cell_names_line_and_column(tmp_path):
    data = rows(10)
    parts = data[3].split("\t")
    parts[3] = ""
    data[3] = "\t".join(parts)
    p = write(tmp_path / "a.txt", HEADER + [NAMES, UNITS] + data)
    with pytest.raises(DataError, match=r"line 10, column 4 \('P3'\): empty cell"):
        read(p)


def test_short_row_in_the_middle_is_an_error(tmp_path):
    data = rows(10)
    data[4] = "\t".join(data[4].split("\t")[:3])
    p = write(tmp_path / "a.txt", HEADER + [NAMES, UNITS] + data)
    with pytest.raises(DataError, match=r"line 11, column 4 \('P3'\): empty cell \(the row has 3 of 5 fields"):
        read(p)


def test_truncated_last_row_warns_and_keeps_complete_rows(tmp_path):
    data = rows(10)
    data[-1] = "\t".join(data[-1].split("\t")[:2])
    p = tmp_path / "a.txt"
    p.write_bytes(("\n".join(HEADER + [NAMES, UNITS] + data)).encode())  # cut: no final newline
    with pytest.warns(DrillprocWarning, match=r"last row \(line 16\) is truncated \(2 of 5 fields\): kept 9 "
                                              r"complete rows, dropped 1"):
        rec = read(p)
    assert rec.n_samples == 9
    np.testing.assert_allclose(rec["P1"], expected(9), rtol=1e-12)


@pytest.mark.parametrize("newline, packed, chunk", [("\n", None, None), ("\n", None, 200), ("\r\n", None, None),
                                                    ("\r", None, None), ("\n", "gz", None), ("\n", "zip", 300)])
def test_a_last_row_cut_inside_its_last_value_is_dropped_with_a_warning(tmp_path, monkeypatch, newline, packed,
                                                                         chunk):
    """A file cut inside its last field ('...,16.084068' -> '...,1', no final line end) was read silently with
    the wrong last value (session 25's audit); with its line end the same row is kept without a word."""
    if chunk:
        monkeypatch.setattr(text, "CHUNK_BYTES", chunk)
    data = rows(10)
    data[-1] = data[-1][:-4]                               # '400.009' -> '400'
    raw = newline.join(HEADER + [NAMES, UNITS] + data).encode()
    p = tmp_path / "a.txt"
    if packed == "gz":
        p = tmp_path / "a.txt.gz"
        p.write_bytes(gzip.compress(raw, mtime=0))
    elif packed == "zip":
        p = tmp_path / "a.zip"
        with zipfile.ZipFile(p, "w") as zf:
            zf.writestr("a.txt", raw)
    else:
        p.write_bytes(raw)
    with pytest.warns(DrillprocWarning, match=r"a\.(txt|txt\.gz|zip): the last row \(line 16, '.*\t300\.009\t400'\) "
                                              r"has no line end, so the file may have been cut inside its last value: "
                                              r"kept 9 complete rows, dropped 1\. If the export is complete, end the "
                                              r"file with a line end to keep the row\.") as caught:
        rec = read(p)
    assert len(caught) == 1
    assert rec.n_samples == 9
    np.testing.assert_allclose(rec["P4"], expected(9, c=3), rtol=1e-12)
    ended = tmp_path / "ended.txt"
    ended.write_bytes(raw + newline.encode())
    assert read(ended).n_samples == 10                     # (warnings are errors here)


def test_fewer_rows_than_the_header_declares_warns(tmp_path):
    header = HEADER + ["Number of samples\t20"]
    cut = write(tmp_path / "cut.txt", header + [NAMES, UNITS] + rows(12))     # cut at a line boundary
    with pytest.warns(DrillprocWarning, match=r"cut.txt: the header says 20 samples \('Number of samples'\) "
                                              r"but the file holds 12 data rows: the export is incomplete"):
        rec = read(cut)
    assert rec.n_samples == 12
    np.testing.assert_allclose(rec["P1"], expected(12), rtol=1e-12)
    whole = write(tmp_path / "whole.txt", header + [NAMES, UNITS] + rows(20))
    assert read(whole).n_samples == 20                     # no warning (warnings are errors here)
    # a count labelled as points (session 21), and a number under another label, which is none
    points = write(tmp_path / "points.txt", HEADER + ["No. of points\t20"] + [NAMES, UNITS] + rows(12))
    with pytest.warns(DrillprocWarning, match=r"the header says 20 samples \('No\. of points'\) but the file holds 12"):
        read(points)
    assert read(write(tmp_path / "values.txt", HEADER + ["Number of values\t20"] + [NAMES, UNITS] + rows(12)))


@pytest.mark.parametrize("written, decimal", [("20,000", "."), ("20 000", "."), ("20'000", "."), ("20.000", ","),
                                              ("20\u202f000", ","), ("20.400", ".")])
def test_a_header_sample_count_in_digit_groups_is_read_whole(tmp_path, written, decimal):
    """'Number of samples  20,000' warned "the header says 20 samples", '19 000' 19 (session 21): the groups
    are read as a header's sample rate reads them, and a count that is 20 or 20000 is no count."""
    want = int(written.replace(",", "").replace(".", "").replace(" ", "").replace("'", "").replace("\u202f", ""))
    p = write(tmp_path / "a.txt", HEADER + [f"Number of samples\t{written}", NAMES, UNITS] + rows(12, dec=decimal))
    with pytest.warns(DrillprocWarning, match=rf"the header says {want} samples \('Number of samples'\) but the "
                                              r"file holds 12 data rows"):
        assert read(p).n_samples == 12
    # one that may be 20 (the decimal mark) or 20000 is no count, and a count that is right is no warning
    ambiguous = "20.000" if decimal == "." else "20,000"
    assert read(write(tmp_path / "b.txt", HEADER + [f"Number of samples\t{ambiguous}", NAMES, UNITS]
                      + rows(12, dec=decimal))).n_samples == 12
    assert read(write(tmp_path / "c.txt", HEADER + [f"Number of samples\t{written}", NAMES, UNITS]
                      + rows(want, dec=decimal))).n_samples == want


@pytest.mark.parametrize("line", ["Number of samples  20,000", "Number of samples 20,000", "Number of samples   20000"])
def test_a_header_count_set_apart_by_spaces_only_is_read(tmp_path, line):
    """'Number of samples  20,000' with spaces and no tab was split at its comma into the label 'Number of
    samples  20' and the value '000' (session 21's review): no count, so a file cut short went unwarned."""
    p = write(tmp_path / "a.txt", HEADER + [line, NAMES, UNITS] + rows(12))
    with pytest.warns(DrillprocWarning, match=r"the header says 20000 samples \('Number of samples'\) but the "
                                              r"file holds 12 data rows"):
        rec = read(p)
    assert rec.n_samples == 12
    assert rec.header["Number of samples"] == line.split(maxsplit=3)[-1].strip()


def test_a_spaced_header_value_keeps_its_commas(tmp_path):
    """A label and a value set apart by two spaces are split there, not at a comma inside the value; a line
    with a tab, '=', ':' or ';' is split as before."""
    p = write(tmp_path / "a.txt", HEADER + ["Comment  run 7, rock B", "Operator = A. Smith, B. Jones", NAMES, UNITS]
              + rows(12))
    rec = read(p)
    assert rec.header["Comment"] == "run 7, rock B"
    assert rec.header["Operator"] == "A. Smith, B. Jones"
    assert rec.header["Run"] == "7"


def test_nan_run_names_channel_and_samples(tmp_path):
    data = rows(12)
    for i in (4, 5, 6):
        parts = data[i].split("\t")
        parts[2] = "NaN"
        data[i] = "\t".join(parts)
    p = write(tmp_path / "a.txt", HEADER + [NAMES, UNITS] + data)
    with pytest.raises(DataError, match=r"channel P2 has 3 missing \(NaN\) samples at samples 4\.\.6 .*line 11.*"
                                        r"allow_gaps=True"):
        read(p)
    rec = read(p, allow_gaps=True)
    assert np.isnan(rec["P2"][4:7]).all() and np.isfinite(rec["P2"][7:]).all()
    assert rec.provenance["gaps"] == {"P2": [[4, 7]]}


def _with_nan(data, channel, samples):
    """``data`` with NaN in column ``channel`` (1 = P1) at the given samples."""
    data = list(data)
    for i in samples:
        parts = data[i].split("\t")
        parts[channel] = "NaN"
        data[i] = "\t".join(parts)
    return data


@pytest.mark.parametrize("chunk", [None, 300])
def test_a_gap_refusal_counts_the_channels_runs_and_samples_in_all(tmp_path, monkeypatch, chunk):
    """Only the first run of missing samples was named: a file with more was repaired and refused again, one
    run at a time. The message now gives the channel's runs and missing samples in all (other channels not
    counted), across blocks and up to a run open at the end of the file."""
    if chunk:
        monkeypatch.setattr(text, "CHUNK_BYTES", chunk)           # ~5 rows a block: runs across boundaries
    data = _with_nan(rows(60), 2, [4, 5, 6, 20, 21, 22, 23, 24, 25, 26, 27, 58, 59])
    data = _with_nan(data, 3, [30, 31])                            # P3's run is not P2's
    p = write(tmp_path / "a.txt", HEADER + [NAMES, UNITS] + data)
    with pytest.raises(DataError, match=r"channel P2 has 3 missing \(NaN\) samples at samples 4\.\.6 .*starting at "
                                        r"line 11 \(the first of 3 runs of missing samples in P2, 13 samples in "
                                        r"all\)\. Repair the export, or pass allow_gaps=True"):
        read(p)
    one = write(tmp_path / "one.txt", HEADER + [NAMES, UNITS] + _with_nan(rows(60), 2, [4, 5, 6]))
    with pytest.raises(DataError, match=r"starting at line 11 \(the only run of missing samples in P2\)\. Repair"):
        read(one)
    if not chunk:
        return                # (in one block, a bad cell further down is named first: the block does not parse)
    # a fault in a later block ends the count: what was counted is said to be a lower bound
    bad = _with_nan(rows(60), 2, [4, 5, 6, 20, 21])
    bad[40] = bad[40].replace("\t", "\tx", 1)
    with pytest.raises(DataError, match=r"\(the first of at least 2 runs of missing samples in P2, at least 5 samples "
                                        r"in all, counted up to a later fault in the file\)"):
        read(write(tmp_path / "bad.txt", HEADER + [NAMES, UNITS] + bad))


def test_chunk_boundaries(tmp_path, monkeypatch):
    """Errors and gaps are located exactly when they fall in later blocks or across a block boundary."""
    monkeypatch.setattr(text, "CHUNK_BYTES", 300)           # ~5 rows a block
    data = rows(40)
    p = write(tmp_path / "ok.txt", HEADER + [NAMES, UNITS] + data)
    rec = read(p)
    np.testing.assert_allclose(rec["P4"], expected(40, c=3), rtol=1e-12)

    bad = list(data)
    parts = bad[30].split("\t")
    parts[4] = "x1"
    bad[30] = "\t".join(parts)
    with pytest.raises(DataError, match=r"line 37, column 5 \('P4'\): 'x1' is not a number"):
        read(write(tmp_path / "bad.txt", HEADER + [NAMES, UNITS] + bad))

    gap = list(data)
    for i in range(12, 16):   # crosses the block boundary at row 14
        parts = gap[i].split("\t")
        parts[1] = "nan"
        gap[i] = "\t".join(parts)
    with pytest.raises(DataError, match=r"channel P1 has 4 missing \(NaN\) samples at samples 12\.\.15"):
        read(write(tmp_path / "gap.txt", HEADER + [NAMES, UNITS] + gap))

    back = list(data)
    back[21], back[20] = back[20], back[21]   # row 21 starts the 4th block: compared across blocks
    with pytest.raises(DataError, match=r"time not increasing at line 28 "):
        read(write(tmp_path / "back.txt", HEADER + [NAMES, UNITS] + back))

    trunc = list(data)
    trunc[-1] = trunc[-1][:5]
    with pytest.warns(DrillprocWarning, match="kept 39 complete rows, dropped 1"):
        rec = read(write(tmp_path / "trunc.txt", HEADER + [NAMES, UNITS] + trunc))
    assert rec.n_samples == 39


def test_extra_field_is_an_error(tmp_path):
    data = rows(10)
    data[2] += "\t5"
    p = write(tmp_path / "a.txt", HEADER + [NAMES, UNITS] + data)
    with pytest.raises(DataError, match=r"line 9 has 6 fields, expected 5"):
        read(p)


@pytest.mark.parametrize("name,compress", [("a.txt", None), ("a.txt.gz", gzip.compress), ("a.txt.xz", lzma.compress),
                                           ("a.txt.bz2", bz2.compress)])
def test_checksum_computed_beside_the_parse_is_the_file_sha256(tmp_path, monkeypatch, name, compress):
    import threading

    from pipeline.io import _common
    from pipeline.recording import file_sha256

    raw = ("\n".join(HEADER + [NAMES, UNITS] + rows(50)) + "\n").encode()
    p = tmp_path / name
    p.write_bytes(compress(raw) if compress else raw)
    expected_sha = file_sha256(p)
    threads = []

    def spy(path, **kw):
        threads.append(threading.current_thread().name)
        return file_sha256(path, **kw)

    monkeypatch.setattr(_common, "file_sha256", spy)
    assert read(p).provenance["source_sha256"] == expected_sha
    # one pass, in the worker thread (not a second sequential pass after the parse)
    assert len(threads) == 1 and threads[0].startswith("drillproc-sha256")


def test_file_changed_while_read_is_refused(tmp_path, monkeypatch):
    from pipeline.io import _common
    from pipeline.recording import file_sha256

    p = write(tmp_path / "a.txt", HEADER + [NAMES, UNITS] + rows(50))

    def still_being_written(path, **kw):
        digest = file_sha256(path, **kw)
        with open(path, "a") as fh:                 # the exporter appends a row meanwhile
            fh.write(rows(51)[-1] + "\n")
        return digest

    monkeypatch.setattr(_common, "file_sha256", still_being_written)
    with pytest.raises(DataError, match=r"a\.txt: the file changed while it was read"):
        read(p)


@pytest.mark.parametrize("spelling, factor", [("bar(g)", 1e5), ("[bar(g)]", 1e5), ("(MPa)", 1e6),
                                              ("[N/mm^2]", 1e6), ("psig", 6894.757293168361)])
def test_unit_spellings_with_brackets(spelling, factor):
    assert factor_to_pa(spelling) == pytest.approx(factor, rel=1e-12)


def test_csv_column_unit_bar_g(tmp_path):
    lines = ["time [s],P1 [bar(g)],P2 [bar(g)]"] + [f"{i / FS:.10g},{100 + i},{150 + i}" for i in range(10)]
    rec = read(write(tmp_path / "a.csv", lines))
    np.testing.assert_allclose(rec["P2"], (150 + np.arange(10)) * 1e5)
    assert rec.info["P2"].original_unit == "bar(g)"


def test_time_column_origin_is_kept(tmp_path):
    lines = ["time [s],P1 [bar],P2 [bar]"] + [f"{5.0 + i / FS:.10g},{100 + i},{150 + i}" for i in range(10)]
    rec = read(write(tmp_path / "a.csv", lines))
    assert rec.provenance["first_sample_time_s"] == pytest.approx(5.0)
    no_time = ["P1 [bar],P2 [bar]"] + [f"{100 + i},{150 + i}" for i in range(10)]
    rec2 = read(write(tmp_path / "b.csv", no_time), fs=FS)
    assert "first_sample_time_s" not in rec2.provenance


def test_units_row_with_bracketed_units(tmp_path):
    from pipeline.units import strip_brackets

    assert [strip_brackets(u) for u in ("[bar]", "(MPa)", "bar(g)", "[bar(g)]", "(bar", " [ kPa ] ")] == \
        ["bar", "MPa", "bar(g)", "bar(g)", "bar", "kPa"]
    lines = ["Sampling frequency\t204800 Hz", "Time\tP1\tP2", "s\tbar(g)\t[bar(g)]"] + \
        [f"{i / FS:.10g}\t{100 + i}\t{150 + i}" for i in range(10)]
    rec = read(write(tmp_path / "u.txt", lines))
    assert rec.channel_names[:2] == ["P1", "P2"]
    np.testing.assert_allclose(rec["P2"], (150 + np.arange(10)) * 1e5)
    assert rec.info["P1"].original_unit == "bar(g)"


@pytest.mark.parametrize("block", [50, 97, 1000])
def test_recovery_after_a_failed_block_restarts_at_its_first_byte(tmp_path, monkeypatch, block):
    """pandas ends a row at a lone CR, the line walker does not: a truncated last row in a later
    block must not lose or repeat a good row (it counted rows, and lost the row at 58 ms)."""
    monkeypatch.setattr(text, "CHUNK_BYTES", block)
    head = "Sampling frequency\t1000 Hz\nProject: X\ntime,P1 [bar],P2 [bar]\n"
    body = [f"{i / 1000:.6f},{i}.5,{i}.25" for i in range(60)]
    p = tmp_path / "cr.csv"
    p.write_text(head + "\n".join(body[:20]) + "\r" + "\n".join(body[20:]) + "\n0.060000,1.5\n")
    try:
        with pytest.warns(DrillprocWarning, match="truncated"):
            rec = read(p)
    except DataError as exc:                 # the lone CR in the failing block itself is named
        assert "line 23 has 5 fields" in str(exc)
        return
    np.testing.assert_allclose(rec["P1"], (np.arange(60) + 0.5) * 1e5)


def test_extra_empty_fields_are_named_whatever_the_block(tmp_path, monkeypatch):
    body = [f"{i / 1000:.6f},{i}.5,{i}.25" for i in range(60)]
    body[40] += ",,"
    p = tmp_path / "x.csv"
    p.write_text("Sampling frequency\t1000 Hz\nProject: X\ntime,P1 [bar],P2 [bar]\n" + "\n".join(body) + "\n")
    for block in (50, 97, 1000, 1 << 24):
        monkeypatch.setattr(text, "CHUNK_BYTES", block)
        with pytest.raises(DataError, match=r"line 44 has 5 fields \(extra empty ones\), expected 3"):
            read(p)


# --- lines ended by CR alone (classic Mac OS) ----------------------------------------------------------------
SAMPLE_TXT = Path(__file__).resolve().parents[1] / "sample_data" / "field_test_synthetic.txt.gz"


def _sample_head(rows_kept=3000):
    """The first data rows of the sample export, its header's sample count made to match (LF line ends)."""
    with gzip.open(SAMPLE_TXT, "rt", encoding="utf-8") as fh:
        lines = [next(fh).rstrip("\n") for _ in range(12 + rows_kept)]
    assert lines[1].startswith("Number of samples\t") and lines[11] == "s\tbar\tbar\tbar\tbar"
    lines[1] = f"Number of samples\t{rows_kept}"
    return lines


@pytest.mark.parametrize("fmt", ["testlab-text", "csv"])
@pytest.mark.parametrize("chunk", [None, 4096])
def test_cr_line_ends_read_as_the_same_export_with_lf(tmp_path, monkeypatch, fmt, chunk):
    """It was refused: "no numeric data rows found in the first 1 lines"."""
    lines = _sample_head()
    lf = write(tmp_path / "lf.txt", lines)
    cr = write(tmp_path / "cr.txt", lines, newline="\r")
    assert b"\n" not in cr.read_bytes()
    if chunk:
        monkeypatch.setattr(text, "CHUNK_BYTES", chunk)          # many blocks, each cut at a line end
    assert detect_format(cr) == "testlab-text"
    a, b = read(lf, format=fmt), read(cr, format=fmt)
    assert b.n_samples == a.n_samples == 3000 and b.fs == a.fs == FS and b.synthetic
    assert b.channel_names == a.channel_names == ["P1", "P2", "P3", "P4"]
    for name in a.channel_names:
        np.testing.assert_array_equal(b[name], a[name])
    assert b.header == a.header and b.start_time == a.start_time
    assert b.provenance["reader"]["line_ends"] == "CR (classic Mac OS)"
    assert "line_ends" not in a.provenance["reader"]


def test_cr_line_ends_in_a_gzip_file(tmp_path):
    raw = ("\r".join(HEADER + [NAMES, UNITS] + rows()) + "\r").encode()
    p = tmp_path / "cr.txt.gz"
    p.write_bytes(gzip.compress(raw, mtime=0))
    rec = read(p)
    assert rec.fs == FS and rec.n_samples == 20
    np.testing.assert_allclose(rec["P3"], expected(c=2), rtol=1e-12)


def test_a_bad_cell_in_a_cr_file_names_its_line(tmp_path):
    data = rows(10)
    data[6] = data[6].replace("300.006", "3O0.006")
    p = write(tmp_path / "a.txt", HEADER + [NAMES, UNITS] + data, newline="\r")
    with pytest.raises(DataError, match=r"line 13, column 4 \('P3'\): '3O0.006' is not a number"):
        read(p)


def test_a_truncated_last_row_of_a_cr_file_is_named(tmp_path):
    data = rows(10)
    data[-1] = "\t".join(data[-1].split("\t")[:2])
    p = tmp_path / "a.txt"
    p.write_bytes("\r".join(HEADER + [NAMES, UNITS] + data).encode())
    with pytest.warns(DrillprocWarning, match=r"last row \(line 16\) is truncated \(2 of 5 fields\)"):
        rec = read(p)
    assert rec.n_samples == 9


@pytest.mark.parametrize("unit, scale", [("s", 1.0), ("ms", 1e3), ("µs", 1e6), ("μs", 1e6), ("us", 1e6),
                                         ("ns", 1e9)])
def test_a_first_column_in_a_time_unit_is_the_time_axis_whatever_its_name(tmp_path, unit, scale):
    """'Stamp [μs]' (Greek mu, U+03BC) or '[ns]' made the first column a channel, and the file had no rate."""
    fs = 20480.0
    rows = [f"Stamp [{unit}],P1 [bar],P2 [bar]"] + [f"{i / fs * scale:.12g},{100 + i % 7},{50 + i % 5}"
                                                     for i in range(2000)]
    path = tmp_path / "t.csv"
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    rec = read(path)
    assert rec.fs == pytest.approx(fs, rel=1e-9) and rec.channel_names == ["P1", "P2"]
    np.testing.assert_allclose(rec["P2"][:5], (50 + np.arange(5) % 5) * 1e5)


def test_testlab_header_without_samples_is_named_as_such(tmp_path):
    """The bundled sample's 12 header lines alone were "not in a recognised format ... Name one with
    --format": its 'Acquisition' line splits at its commas into cells beginning with digits ('204.8 kHz',
    '4 channels') and counted as a row of numbers (session 19)."""
    with gzip.open(SAMPLE_TXT, "rt", encoding="utf-8") as fh:
        header = [next(fh).rstrip("\n") for _ in range(12)]
    assert header[-1].startswith("s\tbar")
    p = write(tmp_path / "h.txt", header)
    with pytest.raises(FormatError, match=r"h\.txt': no numeric data rows: its 12 lines hold text only "
                                          r"\(line 1: 'Sampling frequency.*holds no samples"):
        read(p)


@pytest.mark.parametrize("lines", [["Time [s],P1 [bar],P2 [bar]"], ["Time;P1;P2;P3", "s;bar;bar;bar"]])
def test_column_names_without_rows_are_named_as_such(tmp_path, lines):
    """A header-only CSV was "not in a recognised format ... Name one with --format"; --format csv then
    gave the real reason (session 18's review)."""
    p = write(tmp_path / "h.csv", lines)
    with pytest.raises(FormatError, match=rf"h\.csv': no numeric data rows: its {len(lines)} lines? holds? text only "
                                          r"\(line 1: 'Time.*The export holds no samples"):
        read(p)


@pytest.mark.parametrize("token", ["n/a", "N/A", "#NV", "NA", "null", "NaN"])
def test_missing_value_tokens_are_gaps_not_a_crash(tmp_path, token):
    """'n/a' in a cell passed the number test (case-blind) but not pandas' case-sensitive list, and float()
    raised: "internal error: ValueError: could not convert string to float: 'n/a'", exit 3 (session 19's
    ingest review). Every spelling now reads as a missing sample, refused unless gaps are allowed."""
    fs = 1000.0
    rows = ["Time [s],P1 [bar],P2 [bar]"] + [f"{i / fs:.6f},{100 + i % 7},{50 + i % 5}" for i in range(200)]
    rows[51] = f"{50 / fs:.6f},{token},{50}"
    p = write(tmp_path / "na.csv", rows)
    with pytest.raises(DataError, match=r"na\.csv: channel P1 has 1 missing \(NaN\) sample at sample 50, "
                                        r"starting at line 52 \(the only run of missing samples in P1\)\..*allow_gaps=True"):
        read(p)
    rec = read(p, allow_gaps=True)
    assert np.isnan(rec["P1"][50]) and np.isfinite(rec["P1"][49]) and rec["P2"][50] == pytest.approx(50e5)


@pytest.mark.parametrize("units, bad", [("kgf/cm2", "kgf/cm2"), ("MPa", "MPa"), ("bar", None), ("bar(g)", None),
                                        ("", None)])
def test_a_unit_given_twice_differently_is_refused(tmp_path, units, bad):
    """Names '[bar]' over a units row of kgf/cm2: the units row won without a word, the impact velocity
    −1.9 % (session 19's ingest review). Two units that agree, or one given once, are read."""
    fs = 1000.0
    rows = ["Sampling frequency\t1000 Hz", "Time [s]\tP1 front [bar]\tP2 rear [bar]",
            "\t".join(["s", units, units]) if units else None]
    rows = [r for r in rows if r is not None] + [f"{i / fs:.6f}\t{100 + i % 7}\t{50 + i % 5}" for i in range(300)]
    p = write(tmp_path / "u.txt", rows)
    if bad is None:
        assert read(p)["P1"][0] == pytest.approx(100e5)
        return
    with pytest.raises(DataError, match=rf"u\.txt: column 2 'P1 front \[bar\]' is in bar by its name at line 2, but "
                                        rf"the units row at line 3 says {re.escape(bad)}: drillproc does not guess.*"
                                        r"Or give the unit with units=\{'P1': '<unit>'\}\."):
        read(p)
    # --unit settles it (it could not: the refusal came before the overrides, session 19's verification review)
    rec = read(p, units={"P1": "bar", "P2": "bar"})
    assert rec["P1"][0] == pytest.approx(100e5) and rec.info["P1"].original_unit == "bar"


@pytest.mark.parametrize("units, bad", [("m3/s", "m3/s"), ("l/min", None), ("-", None), ("L/min", None)])
def test_a_non_pressure_unit_given_twice_differently_is_refused(tmp_path, units, bad):
    """'Flow [l/min]' over a units row of m3/s was kept in m3/s without a word (session 19's verification
    review): drillproc converts no flow, but it knows both units and that they differ. --unit settles it."""
    rows = ["Time [s]\tP1 [bar]\tP2 [bar]\tFlow [l/min]\tAcc [m/s2]", f"s\tbar\tbar\t{units}\tm/s^2"]
    rows += [f"{i / 1000:.6f}\t{100 + i % 7}\t{50 + i % 5}\t{i % 3}\t1" for i in range(300)]
    p = write(tmp_path / "f.txt", rows)
    if bad is None:
        rec = read(p)
        assert rec.n_samples == 300 and rec.info["Flow"].unit.lower() == "l/min"
        return
    with pytest.raises(DataError, match=rf"column 4 'Flow \[l/min\]' is in l/min by its name at line 1, but the units "
                                        rf"row at line 2 says {re.escape(bad)}.*units=\{{'Flow': '<unit>'\}}\."):
        read(p)
    assert read(p, units={"Flow": "m3/s"}).info["Flow"].unit == "m3/s"
    with pytest.raises(UnitError, match=r"'furlong' for units\['Flow'\]"):
        read(p, units={"Flow": "furlong"})


def test_a_units_row_mark_of_no_unit_leaves_the_names_unit(tmp_path):
    """'P1 [bar]' over a units-row cell '-' was "no unit for P1": the mark of no unit undid the name's."""
    rows = ["Time [s]\tP1 [bar]\tP2 [bar]\tCount", "s\t-\tbar\t-"]
    rows += [f"{i / 1000:.6f}\t{100 + i % 7}\t{50 + i % 5}\t{i}" for i in range(300)]
    rec = read(write(tmp_path / "n.txt", rows))
    assert rec["P1"][0] == pytest.approx(100e5) and rec.info["P1"].original_unit == "bar"
    assert rec.info["Count"].unit == "-"


def test_a_begin_block_unit_list_against_a_units_row_is_refused(tmp_path):
    fs = 1000.0
    rows = ["BEGIN", "RATE = 1000", "CHANNELNAME = [P1, P2]", "UNIT = [bar, bar]", "END", "P1\tP2", "MPa\tMPa"]
    rows += [f"{100 + i % 7}\t{50 + i % 5}" for i in range(300)]
    p = write(tmp_path / "b.txt", rows)
    with pytest.raises(DataError, match=r"b\.txt: column 1 'P1' is in bar by the header's UNIT list, but the units "
                                        r"row at line 7 says MPa"):
        read(p)


@pytest.mark.parametrize("kind", ["fortran", "placeholder"])
@pytest.mark.parametrize("fs", [None, 1000.0])
def test_broken_numbers_at_the_top_of_the_data_are_named(tmp_path, kind, fs):
    """Rows of Fortran-exponent times or '---' placeholders at the top were no numeric rows: the data were
    taken to start below them, the names row became a header line, the channels were named after data
    values and the rows were lost, with --fs; without it "no sample rate found" (session 19's ingest review)."""
    rows = ["Time [s],P1 [bar],P2 [bar]"]
    for i in range(300):
        row = f"{i / 1000:.6E},{100 + i % 7},{50 + i % 5}"
        if 0 < i <= 20 and kind == "fortran":
            row = row.replace("E", "D", 1)
        elif 0 < i <= 5:
            row = "---,---,---"
        rows.append(row)
    p = write(tmp_path / "b.csv", rows)
    why = (r"'1\.000000D-03' is a Fortran exponent \(D\), which is no number here: export the numbers with E "
           r"\('1\.000000E-03'\)" if kind == "fortran" else r"'---' is a placeholder for a missing value")
    with pytest.raises(DataError, match=rf"b\.csv: line 3, column 1 \('Time \[s\]'\): {why}"):
        read(p, fs=fs) if fs else read(p)


def test_broken_numbers_further_down_or_under_a_units_row_are_named_alike(tmp_path):
    """Past the first rows the same cells got "is not a number", and under a units row the column was named
    by its unit ('bar') (session 19's verification review)."""
    rows = ["Sampling frequency\t1000 Hz", "P1 front\tP2 rear", "bar\tbar"]
    rows += [f"{100 + i % 7}\t{50 + i % 5}" for i in range(300)]
    top, late = list(rows), list(rows)
    top[4] = "1.0D+02\t51"
    late[200] = "1.0D+02\t51"
    with pytest.raises(DataError, match=r"line 5, column 1 \('P1 front'\): '1\.0D\+02' is a Fortran exponent"):
        read(write(tmp_path / "t.txt", top))
    with pytest.raises(DataError, match=r"line 201, column 1 \('P1 front'\): '1\.0D\+02' is a Fortran exponent"):
        read(write(tmp_path / "l.txt", late))


@pytest.mark.parametrize("name, target", [("Back pressure", None), ("back-pressure", None), ("Backpressure", None),
                                          ("Back press.", None), ("Back pres", None), ("back p", None),
                                          ("back chamber", "P2"), ("Rear chamber", "P2"), ("P2 back pressure", "P2"),
                                          ("front", "P1"), ("valve left", "P3")])
def test_channel_names_a_mapping_takes(name, target):
    """"Back pressure" (the return line's pressure in hydraulics) was mapped to P2, the rear chamber, by name
    (session 19's ingest review); a name with P2 in it or "back chamber" still is."""
    from pipeline.io._common import auto_target

    assert auto_target(name) == target


@pytest.mark.parametrize("fs", [None, 10000.0])
def test_a_time_column_printed_too_coarsely(tmp_path, fs):
    """Times of a 10 kHz recording written with 3 decimals repeat: 'time not increasing at line 3 (0 s after
    0 s). Sort or repair the export.', even with --fs (session 19's ingest review). Without --fs the
    message says why; with it the samples are timed at --fs and the column is no longer checked."""
    rows = ["Time [s],P1 [bar],P2 [bar]"] + [f"{i / 10000:.3f},{100 + i % 7},{50 + i % 5}" for i in range(400)]
    p = write(tmp_path / "c.csv", rows)
    if fs is None:
        with pytest.raises(DataError, match=r"c\.csv: the time column 'Time \[s\]' repeats times \(0 s at line 3, 359 "
                                            r"times in 399 rows\): they are printed with too few digits.*give the "
                                            r"rate with fs= "):
            read(p)
        return
    with pytest.warns(DrillprocWarning) as caught:
        rec = read(p, fs=fs)
    assert rec.n_samples == 400 and rec.fs == fs
    assert any("repeats times (0 s at line 3, 359 times in 399 rows: printed with too few digits" in str(w.message)
               for w in caught)


def _plain_rows(n=3000):
    return ["Time [s],P1 [bar],P2 [bar]"] + [f"{i / 1000:.6f},{100 + i % 7},{50 + i % 5}" for i in range(n)]


@pytest.mark.parametrize("fs", [None, 1000.0])
def test_a_repeated_row_is_no_coarse_time_column(tmp_path, fs):
    """One repeated row was taken for coarse printing and, with --fs, switched the time checks off: a lost
    row or a second run after it then went through (session 19's verification review)."""
    rows = _plain_rows()
    dup = rows[:1001] + [rows[1000]] + rows[1001:]
    with pytest.raises(DataError, match=r"time not increasing at line 1002 \(0\.999 s after 0\.999 s; a repeated row\)"):
        read(write(tmp_path / "d.csv", dup), **({"fs": fs} if fs else {}))
    # a lost row before a repeated one is named first
    lost = rows[:501] + rows[503:1001] + [rows[1000]] + rows[1001:]       # two rows lost, then one repeated
    with pytest.raises(DataError, match=r"time jumps by 0\.003 s \(sample interval 0\.001 s\) at line 502"):
        read(write(tmp_path / "l.csv", lost), **({"fs": fs} if fs else {}))


def test_a_footer_of_several_text_lines_is_not_a_second_run(tmp_path):
    """'End of file' and 'Exported by Testlab' after the data were refused as "a second header (another run
    ...)", where a one-line footer was read with a warning (session 19's ingest review). Text followed by
    numbers is still a second run."""
    rows = ["Time [s],P1 [bar],P2 [bar]"] + [f"{i / 1000:.6f},{100 + i % 7},{50 + i % 5}" for i in range(300)]
    p = write(tmp_path / "f.csv", rows + ["End of file", "Exported by Testlab"])
    with pytest.warns(DrillprocWarning, match=r"the last 2 lines \(from line 302, 'End of file'\) are text after the "
                                              r"data, not data rows: kept the 300 data rows"):
        assert read(p).n_samples == 300
    p = write(tmp_path / "g.csv", rows + ["Run 2", "Time [s],P1 [bar],P2 [bar]", "0,1,2", "0.001,1,2"])
    with pytest.raises(DataError, match=r"line 302 is text.*a second header"):
        read(p)


@pytest.mark.parametrize("sep", [",", "\t", " "])
def test_a_footer_line_holding_a_number_is_a_footer(tmp_path, sep):
    """'Number of samples 245760' after the data was read as a truncated row, and after 'End of data' it
    was refused as a second run (session 19's verification review). A label line inside the data is still
    named, and a damaged time cell is still named by its line and column."""
    rows = [sep.join(["Time", "P1", "P2"]), sep.join(["s", "bar", "bar"])]
    rows += [sep.join([f"{i / 1000:.6f}", f"{100 + i % 7}", f"{50 + i % 5}"]) for i in range(300)]
    count = sep.join(["Number of samples", "300"]) if sep != " " else "Number of samples 300"
    p = write(tmp_path / "a.txt", rows + [count])
    with pytest.warns(DrillprocWarning, match=r"the last line \(line 303, 'Number of samples 300'\) is text after "
                                              r"the data, not a data row: kept the 300 data rows"):
        assert read(p).n_samples == 300
    p = write(tmp_path / "b.txt", rows + ["End of data", count, sep.join(["Operator", "J. Smith"])])
    with pytest.warns(DrillprocWarning, match=r"the last 3 lines \(from line 303, 'End of data'\) are text after "
                                              r"the data"):
        assert read(p).n_samples == 300
    p = write(tmp_path / "c.txt", rows[:150] + [count] + rows[150:])
    with pytest.raises(DataError, match=r"line 151 is text, not a data row \('Number of samples.300'\), after 148 "
                                        r"data rows, and more lines follow"):
        read(p)
    p = write(tmp_path / "d.txt", rows[:150] + [sep.join(["ERROR", "1", "2"])] + rows[150:])
    with pytest.raises(DataError, match=r"line 151, column 1 \('Time'\): 'ERROR' is not a number"):
        read(p)


@pytest.mark.parametrize("sep", [",", "\t", " "])
@pytest.mark.parametrize("label", ["Number of samples", "Samples:", "No. of points", "Points ="])
def test_a_footer_stating_another_sample_count_is_refused(tmp_path, sep, label):
    """'Number of samples 400' after 300 data rows was read as the 300, with a note of text after the data
    (session 21): the count a footer states is checked against the rows read. A number under another label
    is no sample count."""
    rows = [sep.join(["Time", "P1", "P2"]), sep.join(["s", "bar", "bar"])]
    rows += [sep.join([f"{i / 1000:.6f}", f"{100 + i % 7}", f"{50 + i % 5}"]) for i in range(300)]
    stated = f"{label} 400" if sep == " " else sep.join([label, "400"])
    p = write(tmp_path / "a.txt", rows + [stated])
    shown = re.escape(label.rstrip(":= "))
    with pytest.raises(DataError, match=rf"a\.txt: line 303 \('{shown}'\) states 400 samples, but the file holds 300 "
                                        r"data rows \(from line 3\): the export may be truncated or damaged\. Export "
                                        r"the recording again\.$"):
        read(p)
    # the count further down a footer of several lines
    p = write(tmp_path / "b.txt", rows + ["End of data", stated, sep.join(["Operator", "J. Smith"])])
    with pytest.raises(DataError, match=rf"line 304 \('{shown}'\) states 400 samples, but the file holds 300"):
        read(p)
    p = write(tmp_path / "c.txt", rows + ["End of data", stated.replace("400", "300")])
    with pytest.warns(DrillprocWarning, match=r"the last 2 lines \(from line 303, 'End of data'\) are text after"):
        assert read(p).n_samples == 300
    other = "Run 400" if sep == " " else sep.join(["Run", "400"])
    with pytest.warns(DrillprocWarning, match=r"the last line \(line 303, 'Run 400'\) is text after the data"):
        assert read(write(tmp_path / "d.txt", rows + [other])).n_samples == 300


@pytest.mark.parametrize("sep", [",", "\t"])
@pytest.mark.parametrize("stated, label, count", [("Samples: 19 000", "Samples", 19000), ("Samples: 2 900", "Samples", 2900),
                                                  ("Number of samples = 20.400", "Number of samples", 20400),
                                                  ("Total samples: 400", "Total samples", 400),
                                                  ("Total number of samples 400", "Total number of samples", 400)])
def test_a_footer_count_in_digit_groups_or_as_a_total_is_checked(tmp_path, sep, stated, label, count):
    """'Samples: 19 000', 'Number of samples = 20.400' and 'Total samples: 400' after 300 data rows were only
    "text after the data" (session 21): the count is read with its digit groups, and a total is a count."""
    rows = [sep.join(["Time", "P1", "P2"]), sep.join(["s", "bar", "bar"])]
    rows += [sep.join([f"{i / 1000:.6f}", f"{100 + i % 7}", f"{50 + i % 5}"]) for i in range(300)]
    p = write(tmp_path / "a.txt", rows + [stated])
    with pytest.raises(DataError, match=rf"a\.txt: line 303 \('{re.escape(label)}'\) states {count} samples, but "
                                        r"the file holds 300 data rows"):
        read(p)
    right = stated.replace("19 000", "300").replace("2 900", "300").replace("20.400", "300").replace("400", "300")
    with pytest.warns(DrillprocWarning, match=r"is text after the data"):
        assert read(write(tmp_path / "b.txt", rows + [right])).n_samples == 300


@pytest.mark.parametrize("decimal, stated", [(".", "Number of samples\t20,000"), (",", "Number of samples\t20.000")])
def test_a_footer_count_grouped_against_the_files_decimal_mark_is_checked(tmp_path, decimal, stated):
    """A footer's 'Number of samples 20,000' in a decimal-point file was taken as ambiguous (20 or 20000) and
    only warned of as text: the footer's count is read with the file's decimal mark, as the header's is."""
    rows = ["Time\tP1\tP2", "s\tbar\tbar"]
    rows += [f"{i / 1000:.6f}\t{100 + i % 7}.5\t{50 + i % 5}.25".replace(".", decimal) for i in range(300)]
    with pytest.raises(DataError, match=r"line 303 \('Number of samples'\) states 20000 samples, but the file holds "
                                        r"300 data rows"):
        read(write(tmp_path / "a.txt", rows + [stated]))


def test_a_column_without_numbers_is_named(tmp_path):
    """A 'Status' column ('OK' in every row) made the file "not in a recognised format", and a mostly empty
    'Marker' column gave "the names row has 4 fields but the data rows have 3" (session 19's ingest review):
    both now name the column and what to export instead."""
    rows = [f"{i / 1000:.6f}\t{100 + i % 7}\t{50 + i % 5}" for i in range(300)]
    p = write(tmp_path / "s.txt", ["Sampling frequency\t1000 Hz", "Time\tP1\tP2\tStatus", "s\tbar\tbar\t-"]
              + [r + "\tOK" for r in rows])
    with pytest.raises(FormatError, match=r"s\.txt'?: column 4 \('Status'\) holds no number in the first 200 data rows "
                                          r"\(e\.g\. 'OK' at line 4\)\. drillproc reads columns of numbers only"):
        read(p)
    marks = [r.replace("\t", ",") + ("," + ("start" if i == 5 else "")) for i, r in enumerate(rows)]
    p = write(tmp_path / "m.csv", ["Time [s],P1 [bar],P2 [bar],Marker"] + marks)
    with pytest.raises(DataError, match=r"names row \(line 1\) has 4 fields but the data rows have 3 \(like line "
                                        r"2\): column 4 \('Marker'\) holds no number in the first 200 data rows \(e\.g\. 'start' "
                                        r"at line 7\)"):
        read(p)
    # one text cell in a numeric column is still named by its line and column
    bad = rows[:100] + ["0.100000\tOK\t51"] + rows[101:]
    with pytest.raises(DataError, match=r"line 103, column 2 \('P1'\): 'OK' is not a number"):
        read(write(tmp_path / "b.txt", ["Time\tP1\tP2", "s\tbar\tbar"] + bad))


@pytest.mark.parametrize("marked, line, said", [
    ({0}, 5, "empty cell, and the column is empty in 200 of the 200 rows from there: a marker or status column"),
    # (was "empty cell. Repair the export (or remove the row)": session 21)
    # (and offers --drop, which leaves it out: session 21)
    (set(range(1, 300, 2)), 4, "empty cell, and the column is empty in 100 of the 200 rows from there: a marker or "
                               "status column, not samples. drillproc reads columns of numbers only: leave it out "
                               "with drop=['Marker'] (or export the recording without it)."),
])
def test_a_sparse_marker_column_loses_no_header_row(tmp_path, marked, line, said):
    """A 'Marker' value in the first data row only (or in every other row) made a later row the start of
    the data: the names and units rows and the first sample were lost and the channels read as 'column 1'
    ... without units, exit 0 (session 20's verification review). The rows are now one block, and the
    empty cell is named by its line and the column's name."""
    rows = [f"{i / 1000:.6f}\t{100 + i % 7}\t{50 + i % 5}\t" + ("1" if i in marked else "") for i in range(300)]
    p = write(tmp_path / "k.txt", ["Sampling frequency\t1000 Hz", "Time\tP1\tP2\tMarker", "s\tbar\tbar\tV"] + rows)
    with pytest.raises(DataError, match=rf"k\.txt: line {line}, column 4 \('Marker'\): {re.escape(said)}"):
        read(p)


@pytest.mark.parametrize("name, empty, said", [
    ("Status", {7, 90, 150}, "empty in 3 of the 200 rows from there: by its name a marker or status column"),
    ("Event no.", {7}, "empty in 1 of the 200 rows from there: by its name a marker or status column"),
    ("Flow [l/min]", set(range(7, 300, 3)), "empty in 67 of the 200 rows from there: a marker or status column"),
    ("Trigger", set(range(7, 300, 3)), "empty in 67 of the 200 rows from there: a marker or status column"),
])
def test_a_partly_filled_marker_column_is_named_as_one(tmp_path, name, empty, said):
    """A 'Marker' or 'Status' column empty in some rows only was given the advice for a damaged row, "Repair the
    export (or remove the row)" (session 21). A column that is no pressure or time column and is empty in a
    quarter of the rows or more, or is named as markers, is named as such; a pressure channel's empty cells, or
    a few in another column, stay a damaged row."""
    def export(column, empty, pressure=False):
        rows = [f"{i / 1000:.6f}\t{100 + i % 7}\t{50 + i % 5}\t"
                + ("" if i in empty else f"{(20 + i % 4) if pressure else i % 4}") for i in range(300)]
        return write(tmp_path / "k.txt", ["Sampling frequency\t1000 Hz", f"Time\tP1\tP2\t{column}",
                                          f"s\tbar\tbar\t{'bar' if pressure else '-'}"] + rows)

    message = rf"k\.txt: line 11, column 4 \('{{}}'\): empty cell"
    with pytest.raises(DataError, match=message.format(re.escape(name)) + rf", and the column is .*{re.escape(said)}, "
                                        r"not samples\. drillproc reads columns of numbers only: leave it out with "
                                        rf"drop=\[{re.escape(repr(name))}\] \(or export the recording without "
                                        r"it\)\.$"):
        read(export(name, empty))
    for column, pressure, cells in (("P3", True, empty), ("Pump [bar]", True, empty), ("Flow", False, {7, 150})):
        with pytest.raises(DataError, match=message.format(re.escape(column)) + r"\. Repair the export \(or remove "
                                                                               r"the row\)\.$"):
            read(export(column, cells, pressure))


def test_a_begin_block_naming_one_channel_fewer_than_the_columns_without_times(tmp_path):
    """CHANNELNAME = [P1, P2] over 3 columns of pressures: column 1 is taken for time, and P1's values gave
    "time restarts at line 8 ... a second run in the same file" (session 19's ingest review)."""
    rows = ["BEGIN", "RATE = 1000", "CHANNELNAME = [P1, P2]", "UNIT = [bar, bar]", "END"]
    rows += [f"{100 + (i * 7) % 13}\t{50 + i % 5}\t{20 + i % 3}" for i in range(300)]
    p = write(tmp_path / "b.txt", rows)
    with pytest.raises(DataError, match=r"b\.txt: the header's CHANNELNAME list \(line 3\) names 2 channels for 3 data "
                                        r"columns, so column 1 would be the time column, but it holds no times \(101 "
                                        r"after 107 at line 8\)\. Name all 3 columns in the CHANNELNAME list"):
        read(p)
    # a column 1 that rises through the first rows is judged when the file is read
    rising = rows[:5] + [f"{100 + i}\t{50 + i % 5}\t{20 + i % 3}" for i in range(60)] + rows[5:]
    with pytest.raises(DataError, match=r"r\.txt: the time column 'time' \(column 1, taken for time: the header's "
                                        r"CHANNELNAME names 2 channels for 3 columns\) is not increasing at line \d+ "
                                        r".*Name all 3 columns in the header's CHANNELNAME list"):
        read(write(tmp_path / "r.txt", rising))
    # with a real time column first, the same header reads
    rows = rows[:5] + [f"{i / 1000:.6f}\t{100 + i % 7}\t{50 + i % 5}" for i in range(300)]
    assert read(write(tmp_path / "t.txt", rows)).n_samples == 300


BLOCK_DATA = [f"{18 + (i * 7) % 5}.25\t{170 + i % 3}\t{14 + i % 4}\t{19 - i % 2}" for i in range(40)]


@pytest.mark.parametrize("names, units, message", [
    # three names over four columns of pressures: P1's were taken for times, "time jumps by 1.5471 s"
    ("P1, P2, P3", "bar, bar, bar", r"the header's CHANNELNAME list \(line 3\) names 3 channels for 4 data columns, "
     r"so column 1 would be the time column, but it holds no times \(19\.25 after 22\.25 at line 9\)\. Name all 4 "
     r"columns in the CHANNELNAME list \(and UNIT\), or export the time column first\.$"),
    # four names, three units: "no unit for P1"
    ("P1, P2, P3, P4", "bar, bar, bar", r"the header's UNIT list \(line 4\) has 3 units, its CHANNELNAME list "
     r"\(line 3\) 4 names, for 4 data columns \(like line 6\): the lists do not match\. Give one unit per channel in "
     r"the UNIT list, in the order of the names\.$"),
    # five names and units over four columns: read as 'column 1'..'column 4' without a word
    ("P1, P2, P3, P4, P5", "bar, bar, bar, bar, bar", r"the header's CHANNELNAME list \(line 3\) names 5 channels "
     r"but the data rows have 4 columns \(like line 6\)\. Name one channel per data column in it \(a time column "
     r"first may go unnamed\), or repair the export\.$"),
    (None, "bar, bar, bar", r"the header's UNIT list \(line 3\) has 3 units for 4 data columns \(like line 5\): the "
     r"lists do not match\. Give one unit per channel in the UNIT list, in the order of the columns\.$"),
])
def test_begin_block_lists_that_do_not_fit_the_data_columns_are_named(tmp_path, names, units, message):
    """BEGIN ... END CHANNELNAME / UNIT lists of another length than the data's columns (session 25's audit)."""
    head = ["BEGIN", "RATE = 204800"] + ([f"CHANNELNAME = [{names}]"] if names else []) + [f"UNIT = [{units}]", "END"]
    p = write(tmp_path / "b.txt", head + BLOCK_DATA)
    with pytest.raises(DataError, match=r"b\.txt: " + message):
        read(p)
    result = run("ingest", p, "-o", tmp_path / "b.h5")
    line = one_line_error(result)
    assert re.search(message, line), line
    assert not (tmp_path / "b.h5").exists()


def test_a_begin_block_naming_one_channel_fewer_with_a_time_column_reads(tmp_path):
    """The lists fit a time column first and the channels: column 1 is the time (and no unit list error)."""
    head = ["BEGIN", "RATE = 204800", "CHANNELNAME = [P1, P2, P3, P4]", "UNIT = [bar, bar, bar, bar]", "END"]
    rec = read(write(tmp_path / "t.txt", head + rows(40)))
    assert rec.channel_names == ["P1", "P2", "P3", "P4"] and rec.n_samples == 40
    np.testing.assert_allclose(rec["P4"], expected(40, c=3), rtol=1e-12)


def test_a_column_taken_for_time_that_jumps_names_the_channelname_list(tmp_path):
    """Three names over four columns whose first rises through the first rows and then jumps: "time jumps by ...
    samples are missing" did not say that the column was only taken for time (session 25's audit)."""
    head = ["BEGIN", "RATE = 1000", "CHANNELNAME = [P1, P2, P3]", "UNIT = [bar, bar, bar]", "END"]
    body = [f"{100 + i + (30 if i >= 60 else 0)}\t{50 + i % 5}\t{20 + i % 3}\t{7 + i % 2}" for i in range(100)]
    with pytest.raises(DataError, match=r"j\.txt: the time column 'time' \(column 1, taken for time: the header's "
                                        r"CHANNELNAME names 3 channels for 4 columns\) jumps by 31 \(interval 1\) at "
                                        r"line 66: it may hold no times\. Name all 4 columns in the header's "
                                        r"CHANNELNAME list \(or add a time column\), or repair the export\.$"):
        read(write(tmp_path / "j.txt", head + body))


@pytest.mark.parametrize("last", [True, False])
def test_a_word_in_the_first_data_row_of_a_marker_column_does_not_make_it_the_names_row(tmp_path, last):
    """'x' in the first data row of a 'Marker' column made that row no numeric row: it was taken for the
    names row, the real one for a header line, and the refusal named the column 'x' (session 21); as the
    last column, the file read as 3 unnamed columns. The row is the first data row, and the word is named
    in the column's name."""
    def row(i):
        cells = [f"{i / FS:.10g}", f"{100 + i % 7}", f"{50 + i % 5}"]
        cells.insert(3 if last else 2, "x" if i % 3 == 0 else "")
        return "\t".join(cells)

    names = ["Time", "P1 [bar]", "P2 [bar]"]
    names.insert(3 if last else 2, "Marker")
    p = write(tmp_path / "m.txt", ["\t".join(names)] + [row(i) for i in range(300)])
    column = 4 if last else 3
    with pytest.raises(DataError, match=rf"m\.txt: line 2, column {column} \('Marker'\): 'x' is not a number\. "
                                        r"Repair the export, or leave the column out with drop=\['Marker'\]\.$"):
        read(p)
    rec = read(p, drop=["Marker"])
    assert rec.n_samples == 300 and rec.channel_names == ["P1", "P2"]
    np.testing.assert_allclose(rec["P1"], (100 + np.arange(300) % 7) * 1e5)


@pytest.mark.parametrize("fmt", [None, "csv"])
def test_a_file_of_a_time_column_alone_says_so(tmp_path, fmt):
    """It was "--drop leaves none of the channels of timeonly.csv (): leave one or more of them in." without
    any --drop (session 25's audit)."""
    p = write(tmp_path / "timeonly.csv", ["Time [s]"] + [f"{i / FS:.10g}" for i in range(50)])
    with pytest.raises(DataError, match=r"timeonly\.csv: the file has no data column besides its time column "
                                        r"'Time \[s\]' \(line 1\), so there is no channel to read\. Export the "
                                        r"pressures together with the time\.$"):
        read(p, format=fmt)
    line = one_line_error(run("ingest", p, "-o", tmp_path / "t.h5"))
    assert "no data column besides its time column" in line and "--drop" not in line


@pytest.mark.parametrize("fmt", [None, "csv"])
def test_a_csv_of_quoted_decimal_comma_cells_between_commas_is_read(tmp_path, fmt):
    """'"0","18,211298",...' (every cell quoted, as Excel writes a decimal-comma CSV with commas between the
    cells) was "no numeric data rows found in the first 16875 lines", with no reason (session 25's audit)."""
    body = ['"' + '","'.join(v.replace(".", ",") for v in row.split("\t")) + '"' for row in rows(30)]
    p = write(tmp_path / "quoted.csv", ["Time [s],P1 [bar],P2 [bar],P3 [bar],P4 [bar]"] + body)
    rec = read(p, format=fmt)
    assert rec.fs == FS and rec.n_samples == 30 and rec.channel_names == ["P1", "P2", "P3", "P4"]
    np.testing.assert_allclose(rec["P3"], expected(30, c=2), rtol=1e-12)
    assert rec.provenance["reader"]["delimiter"] == "comma" and rec.provenance["reader"]["decimal"] == ","


@pytest.mark.parametrize("fmt", [None, "csv"])
def test_quoted_decimal_comma_cells_beside_unquoted_ones_are_named(tmp_path, fmt):
    body = [",".join([f"{i / 1000:g}".replace(".", ","), f'"{100 + i / 7:.4f}"'.replace(".", ","),
                      f'"{50 + i / 3:.4f}"'.replace(".", ",")]) for i in range(30)]
    p = write(tmp_path / "mixed.csv", ["Time [s],P1 [bar],P2 [bar]"] + body)
    with pytest.raises(FormatError, match=r"mixed\.csv': line 2 \('0,\"100,0000\",\"50,0000\"'\) has quoted "
                                          r"decimal-comma numbers beside unquoted cells, between commas: an unquoted "
                                          r"number with a decimal comma cannot be told from two cells\. Export with "
                                          r"every cell quoted, or with a semicolon or tab between the cells\.$"):
        read(p, format=fmt)


@pytest.mark.parametrize("fmt", [None, "csv"])
def test_a_run_of_nul_bytes_inside_a_text_export_names_its_byte_and_line(tmp_path, fmt):
    """A 4 KB run of NUL bytes mid-file (a failed copy) was "not a text export (binary content)" or "not in a
    recognised format", naming neither where nor why (session 25's audit)."""
    lines = ["Time [s],P1 [bar],P2 [bar]"] + [f"{i / FS:.10g},{100 + i % 7}.5,{50 + i % 5}.25" for i in range(200)]
    raw = ("\n".join(lines) + "\n").encode()
    at = raw.index(b"\n", 3000) + 8                       # inside line 'n' below
    line = raw[:at].count(b"\n") + 1
    p = tmp_path / "nul.csv"
    p.write_bytes(raw[:at] + b"\0" * 4096 + raw[at + 4096:])
    with pytest.raises(FormatError, match=rf"nul\.csv': binary content \(4096 NUL bytes\) at byte {at}, line {line}, "
                                          rf"after {line - 1} lines of text: the file is damaged there \(a failed copy "
                                          r"or a disk error\)\. Copy or export it again\.$"):
        read(p, format=fmt)


def test_a_run_of_nul_bytes_past_the_first_megabyte_names_its_line(tmp_path, monkeypatch):
    """Past the part read to find the layout the parser met it: "'0.3887451      ' is not a number"."""
    monkeypatch.setattr(text, "HEAD_BYTES", 2048)
    lines = ["Time [s],P1 [bar],P2 [bar]"] + [f"{i / FS:.10g},{100 + i % 7}.5,{50 + i % 5}.25" for i in range(400)]
    raw = ("\n".join(lines) + "\n").encode()
    at = raw.index(b"\n", 6000) + 5
    line = raw[:at].count(b"\n") + 1
    p = tmp_path / "nul.csv"
    p.write_bytes(raw[:at] + b"\0" * 100 + raw[at + 100:])
    with pytest.raises(DataError, match=rf"nul\.csv: line {line}: binary content \(NUL bytes\) from character 5 of "
                                        r"the line: the file is damaged there \(a failed copy or a disk error\)\. Copy "
                                        r"or export it again\.$"):
        read(p)
