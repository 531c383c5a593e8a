"""Export variants seen in real files (Testlab / SCADAS, Excel, other acquisition tools): unit spellings
with gauge and absolute marks, UTF-16 text, more than one run in one text file, UFF unit locations."""

import codecs

import numpy as np
import pytest

from pipeline import read
from pipeline.errors import DataError, UnitError
from pipeline.units import PRESSURE_UNITS, normalize_unit

from io_samples import one_line_error, run

FS = 204800.0


def csv_with_units(path, unit1, unit2, n=40):
    rows = "".join(f"{i / FS:.10g},{10 + i},{20 + i}\n" for i in range(n))
    path.write_text(f"Time [s],P1 [{unit1}],P2 [{unit2}]\n" + rows, encoding="utf-8")
    return path


# --- units: gauge marks on every pressure unit, absolute marks refused, other spellings --------------------
@pytest.mark.parametrize("unit, canonical", [
    ("kPa(g)", "kPa"), ("kPa g", "kPa"), ("kPag", "kPa"), ("MPa(g)", "MPa"), ("MPag", "MPa"),
    ("psi(g)", "psi"), ("psig", "psi"), ("bar (g)", "bar"), ("bar gauge", "bar"), ("barg", "bar"),
    ("Pa(g)", "Pa"), ("mbar(g)", "mbar"),
])
def test_a_gauge_mark_is_accepted_on_every_pressure_unit(unit, canonical):
    # 'bar(g)' and 'psig' were accepted, 'kPa(g)', 'MPa(g)', 'psi(g)', 'MPag' were unknown units
    assert normalize_unit(unit) == canonical


@pytest.mark.parametrize("unit, factor", [
    ("kN/m^2", 1e3), ("kN/m2", 1e3), ("kN/m²", 1e3), ("MN/m^2", 1e6), ("MN/m2", 1e6), ("hPa", 1e2),
    ("kgf/cm^2", 98066.5), ("kgf/cm2", 98066.5), ("kg/cm²", 98066.5), ("N/m^2", 1.0), ("N/m2", 1.0),
])
def test_other_pressure_spellings_convert_to_pa(tmp_path, unit, factor):
    src = csv_with_units(tmp_path / "run.csv", unit, "bar")
    rec = read(src)
    np.testing.assert_allclose(rec["P1"], (10 + np.arange(40)) * factor, rtol=1e-12)
    np.testing.assert_allclose(rec["P2"], (20 + np.arange(40)) * 1e5, rtol=1e-12)
    assert rec.info["P1"].original_unit == unit and rec.info["P1"].unit == "Pa"
    assert PRESSURE_UNITS[normalize_unit(unit)] == factor


@pytest.mark.parametrize("unit, base", [
    ("bar(a)", "bar"), ("bara", "bar"), ("psia", "psi"), ("kPa(a)", "kPa"), ("MPa abs", "MPa"),
    ("bar (abs)", "bar"), ("kPaA", "kPa"),
])
def test_an_absolute_pressure_on_p1_p4_is_refused_as_such(tmp_path, unit, base):
    src = csv_with_units(tmp_path / "run.csv", unit, "bar")
    out = tmp_path / "run.h5"
    line = one_line_error(run("ingest", src, "-o", out))
    assert not out.exists()
    assert f"'{unit}' for P1 (column 2 'P1 [{unit}]' at line 1) is an absolute pressure" in line
    assert "drillproc stores gauge pressure" in line and f"--unit P1={base}" in line
    assert "--ambient 101.3kPa" in line and "Unknown pressure unit" not in line
    # info describes the file (it has no --ambient or --unit to offer), and says what ingest needs
    result = run("info", src)
    assert result.exit_code == 0, result.output
    assert f"P1       is in {unit}, an absolute pressure" in result.output and "ingest --ambient" in result.output


@pytest.mark.parametrize("ambient, pa", [("101.3kPa", 101300.0), ("1013 mbar", 101300.0), ("0.1013MPa", 101300.0),
                                         ("14.7psi", 14.7 * 6894.757293168361), ("95000", 95000.0),
                                         ("1.013 bar(a)", 101300.0)])
def test_ambient_converts_an_absolute_channel_to_gauge(tmp_path, ambient, pa):
    src = csv_with_units(tmp_path / "run.csv", "bar(a)", "psia")
    out = tmp_path / "run.h5"
    result = run("ingest", src, "-o", out, "--ambient", ambient)
    assert result.exit_code == 0, result.output
    assert "bar(a) -> Pa gauge, less the ambient" in result.output
    with read(out) as rec:
        np.testing.assert_allclose(rec["P1"], (10 + np.arange(40)) * 1e5 - pa, rtol=0, atol=1e-6)
        np.testing.assert_allclose(rec["P2"], (20 + np.arange(40)) * 6894.757293168361 - pa, rtol=0, atol=1e-6)
        assert rec.info["P1"].original_unit == "bar(a)" and rec.info["P1"].unit == "Pa"
        assert "ambient" in rec.info["P1"].description
        assert rec.provenance["ambient_pa"] == pytest.approx(pa)
        assert rec.provenance["absolute_channels"] == {"P1": "bar(a)", "P2": "psia"}


def test_ambient_leaves_gauge_channels_alone_and_converts_an_absolute_extra_channel(tmp_path):
    rows = "".join(f"{i / FS:.10g},{10 + i},{20 + i},{1.013 + i}\n" for i in range(40))
    src = tmp_path / "run.csv"
    src.write_text("Time [s],P1 [bar],P2 [bar(g)],p_supply [bar(a)]\n" + rows)
    rec = read(src, ambient=101300.0)
    np.testing.assert_allclose(rec["P1"], (10 + np.arange(40)) * 1e5)
    np.testing.assert_allclose(rec["P2"], (20 + np.arange(40)) * 1e5)
    np.testing.assert_allclose(rec["p_supply"], np.arange(40) * 1e5, atol=1e-6)
    assert rec.provenance["absolute_channels"] == {"p_supply": "bar(a)"}
    # an absolute --unit override is taken with --ambient too
    rec = read(src, units={"P1": "bar(a)"}, ambient=100000.0)
    np.testing.assert_allclose(rec["P1"], (10 + np.arange(40)) * 1e5 - 1e5, atol=1e-6)


@pytest.mark.parametrize("given, message", [
    ("1.013", "1.013 Pa is no ambient pressure (40-150 kPa absolute); give its unit"),
    ("1013", "1013 Pa is no ambient pressure"),
    ("2 bar", "200000 Pa is no ambient pressure"),
    ("101.3 kPa(g)", "the ambient pressure is absolute; give it without a gauge mark"),
    ("101.3 furlong", "unknown pressure unit 'furlong'"),
    ("ambient", "give a pressure with its unit"),
])
def test_a_bad_ambient_is_one_line(tmp_path, given, message):
    src = csv_with_units(tmp_path / "run.csv", "bar(a)", "bar(a)")
    out = tmp_path / "run.h5"
    line = one_line_error(run("ingest", src, "-o", out, "--ambient", given))
    assert f"--ambient {given}: " in line and message in line, line
    assert not out.exists()


def test_an_absolute_unit_given_with_unit_is_refused_too(tmp_path):
    src = csv_with_units(tmp_path / "run.csv", "bar", "bar")
    with pytest.raises(UnitError, match=r"'psia' for units\['P1'\] is an absolute pressure.*units=\{'P1': 'psi'\}\.$"):
        read(src, units={"P1": "psia"})


def test_an_absolute_extra_channel_is_kept_unconverted(tmp_path):
    rows = "".join(f"{i / FS:.10g},{10 + i},{20 + i},{1.013 + i}\n" for i in range(40))
    src = tmp_path / "run.csv"
    src.write_text("Time [s],P1 [bar],P2 [bar],p_supply [bar(a)]\n" + rows)
    rec = read(src)
    np.testing.assert_allclose(rec["p_supply"], 1.013 + np.arange(40))
    assert rec.info["p_supply"].unit == "bar(a)"


def test_an_absolute_units_row_is_still_a_units_row(tmp_path):
    rows = "".join(f"{i / FS:.10g};{10 + i};{20 + i}\n" for i in range(40))
    src = tmp_path / "run.csv"
    src.write_text("Time;P1;P2\ns;psia;bar\n" + rows)
    line = one_line_error(run("ingest", src, "-o", tmp_path / "run.h5"))
    assert "'psia' for P1 (column 2 'P1', units row at line 2) is an absolute pressure" in line


# --- UTF-16 text (Excel "Unicode Text", Windows tools) ------------------------------------------------------
def utf16_export(path, n=300, codec="utf-16-le", bad_line=None, newline="\r\n", gz=False, bom=True):
    lines = ["Sampling frequency\t204800 Hz", "Comment\tÖl 40 °C, µ-Sensor", "Time\tP1\tP2\tT_oil", "s\tbar\tkPa\t°C"]
    for i in range(n):
        lines.append(f"{i / FS:.10g}\t{10 + 0.5 * i:.4f}\t{200 + i}\t{40 + i % 7}")
    if bad_line is not None:
        lines[bad_line - 1] = lines[bad_line - 1].replace("\t", "\tx", 1)
    text = newline.join(lines) + newline
    mark = codecs.BOM_UTF16_LE if codec == "utf-16-le" else codecs.BOM_UTF16_BE
    data = (mark if bom else b"") + text.encode(codec)
    if gz:
        import gzip

        data = gzip.compress(data)
    path.write_bytes(data)
    return path


@pytest.mark.parametrize("codec, newline, gz", [("utf-16-le", "\r\n", False), ("utf-16-be", "\n", False),
                                                ("utf-16-le", "\r", False), ("utf-16-le", "\r\n", True)])
def test_utf16_text_with_a_bom_is_read(tmp_path, codec, newline, gz):
    # was refused: "'run.txt' is not in a recognised format" (its NUL bytes read as binary content)
    src = utf16_export(tmp_path / "run.txt", codec=codec, newline=newline, gz=gz)
    rec = read(src)
    assert rec.fs == FS and rec.n_samples == 300
    np.testing.assert_allclose(rec["P1"], (10 + 0.5 * np.arange(300)) * 1e5)
    np.testing.assert_allclose(rec["P2"], (200 + np.arange(300)) * 1e3)
    assert rec.info["T_oil"].unit == "°C"
    assert rec.header["Comment"] == "Öl 40 °C, µ-Sensor"
    assert rec.provenance["reader"]["encoding"] == codec


@pytest.mark.parametrize("codec, gz", [("utf-16-le", False), ("utf-16-be", False), ("utf-16-le", True)])
def test_utf16_text_without_a_bom_is_read(tmp_path, codec, gz):
    """UTF-16 written without its byte-order mark was "not a text export (binary content)" (session 19's
    ingest review); every second byte zero tells it and its byte order."""
    src = utf16_export(tmp_path / "run.txt", codec=codec, gz=gz, bom=False)
    rec = read(src)
    assert rec.fs == FS and rec.n_samples == 300
    np.testing.assert_allclose(rec["P1"], (10 + 0.5 * np.arange(300)) * 1e5)
    assert rec.header["Comment"] == "Öl 40 °C, µ-Sensor" and rec.info["T_oil"].unit == "°C"
    assert rec.provenance["reader"]["encoding"] == codec
    bad = utf16_export(tmp_path / "bad.txt", codec=codec, bad_line=150, bom=False)
    assert "bad.txt: line 150, column 2 ('P1'): 'x" in one_line_error(run("info", bad))


def test_utf16_bad_cell_is_named_by_its_line(tmp_path):
    src = utf16_export(tmp_path / "run.txt", bad_line=150)
    line = one_line_error(run("info", src))
    assert "run.txt: line 150, column 2 ('P1'): 'x" in line and "is not a number" in line


@pytest.mark.parametrize("encoding, bom", [("utf-8", b""), ("utf-8", codecs.BOM_UTF8), ("latin-1", b""),
                                           ("utf-16-le", codecs.BOM_UTF16_LE)])
@pytest.mark.parametrize("cell", ["Drucküberlast", "°C", "—"])
def test_a_bad_cell_is_quoted_in_the_files_own_encoding(tmp_path, encoding, bom, cell):
    # was decoded as latin-1 whatever the file's encoding: 'DruckÃ¼berlast', and '—' printed as 'â'
    if encoding == "latin-1" and cell == "—":
        cell = "±"                                  # (no em dash in latin-1)
    rows = [f"{i / FS:.10g},{10 + i},{20 + i}" for i in range(40)]
    rows[30] = rows[30].rsplit(",", 1)[0] + "," + cell
    text = "Zeit [s],P1 [bar],P2 [bar]\r\n" + "\r\n".join(rows) + "\r\n"
    src = tmp_path / "run.csv"
    src.write_bytes(bom + text.encode(encoding))
    line = one_line_error(run("info", src))
    assert f"run.csv: line 32, column 3 ('P2 [bar]'): '{cell}' is not a number" in line, line


# --- layouts no reader takes, named instead of "not in a recognised format" ---------------------------------
def clock_rows(times, sep=",", decimal="."):
    return "".join(f"{t}{sep}{10 + i}{decimal}5{sep}{20 + i}\n" for i, t in enumerate(times))


@pytest.mark.parametrize("times, sep, decimal, shown", [
    ([f"15:44:00.{i * 5:06d}" for i in range(40)], "\t", ".", "15:44:00.000000"),
    ([f"2026-12-13 15:44:00.{i * 5:06d}" for i in range(40)], ",", ".", "2026-12-13 15:44:00.000000"),
    ([f"13.12.2026 15:44:{i:02d},5" for i in range(40)], ";", ",", "13.12.2026 15:44:00,5"),
    ([f"2026-12-13T15:44:{i:02d}" for i in range(40)], ";", ".", "2026-12-13T15:44:00"),
    # minutes and seconds with a fraction (session 19's ingest review: "not in a recognised format")
    ([f"00:{i / 1000:09.6f}" for i in range(40)], "\t", ".", "00:00.000000"),
])
def test_an_absolute_time_column_is_named(tmp_path, times, sep, decimal, shown):
    # was: "'run.csv' is not in a recognised format. ... Name one with --format" (no --format reads it)
    src = tmp_path / "run.csv"
    src.write_text(f"Time{sep}P1 [bar]{sep}P2 [bar]\n" + clock_rows(times, sep, decimal), encoding="utf-8")
    line = one_line_error(run("info", src))
    assert f"run.csv': line 2, column 1 ('Time'): '{shown}' is a clock time" in line, line
    assert "--fs" in line and "--format" not in line
    # the same with a text reader forced (was "no numeric data rows found in the first 42 lines")
    forced = one_line_error(run("info", src, "--format", "csv"))
    assert f"line 2, column 1 ('Time'): '{shown}' is a clock time" in forced, forced


@pytest.mark.parametrize("time_unit", ["s", ""])
def test_an_absolute_time_column_under_a_units_row_is_named_by_its_name(tmp_path, time_unit):
    """In a Testlab export (header, names row, units row) the clock-time column was named by its units-row
    entry, "column 1 ('s')" (session 21): it is named by its name, and so is a column of grouped numbers."""
    src = tmp_path / "run.txt"
    head = f"Sampling frequency\t204800 Hz\nTime\tP1\tP2\n{time_unit}\tbar\tbar\n"
    src.write_text(head + clock_rows([f"00:{i / 204800:09.6f}" for i in range(40)], "\t"), encoding="utf-8")
    before = src.read_bytes()
    for command in (["info", src], ["ingest", src, "-o", tmp_path / "o.h5"]):
        line = one_line_error(run(*command))
        assert line == (f"drillproc: error: '{src}': line 4, column 1 ('Time'): '00:00.000000' is a clock time, and "
                        "drillproc needs the time axis in seconds from the start of the run. Export relative time in "
                        "seconds, or leave the column out with --drop 'Time' (the rate then comes from the header, or "
                        "give it with --fs)."), line
    assert not (tmp_path / "o.h5").exists() and src.read_bytes() == before
    src.write_text(head + "".join(f"{i / 204800:.10g}\t10,037.5\t5,000.25\n" for i in range(40)), encoding="utf-8")
    assert "line 4, column 2 ('P1'): '10,037.5' is written with thousands marks" in one_line_error(run("info", src))


@pytest.mark.parametrize("sep, cells, shown", [
    ("\t", ["0.0000048828", "10,037.5", "5,000.25"], "10,037.5"),        # decimal point, comma groups
    ("\t", ["0.0000048828", "10,037", "5,000"], "10,037"),               # the time column's point tells
    (";", ["0,0000048828", "10.037,5", "5.000,25"], "10.037,5"),          # decimal comma, point groups
    ("\t", ["0", "1,005,000", "2,000,000"], "1,005,000"),                # two marks: no decimal comma
])
def test_numbers_with_thousands_marks_are_named(tmp_path, sep, cells, shown):
    src = tmp_path / "run.txt"
    rows = "".join(sep.join(cells) + "\n" for _ in range(40))
    src.write_text(sep.join(["Time (s)", "P1 (kPa)", "P2 (kPa)"]) + "\n" + rows, encoding="utf-8")
    line = one_line_error(run("info", src))
    assert f"line 2, column 2 ('P1 (kPa)'): '{shown}' is written with thousands marks" in line, line


def test_a_file_no_reader_takes_for_other_reasons_keeps_the_generic_message(tmp_path):
    # a dated header line is no data row; a decimal-comma number is no grouped one
    src = tmp_path / "notes.txt"
    src.write_text("Date\t13.12.2026 15:44\nOperator\tA. N. Other\nresult\t10,037 kPa\tok\n", encoding="utf-8")
    line = one_line_error(run("info", src))
    assert "is not in a recognised format" in line and "clock time" not in line and "thousands" not in line


def test_utf16_ingest_writes_the_recording(tmp_path):
    src = utf16_export(tmp_path / "run.txt")
    out = tmp_path / "run.h5"
    result = run("ingest", src, "-o", out)
    assert result.exit_code == 0, result.output
    with read(out) as rec:
        np.testing.assert_allclose(rec["P2"], (200 + np.arange(300)) * 1e3)


# --- more than one run in one text file ---------------------------------------------------------------------
RUN_HEADER = ["Sampling frequency\t204800 Hz", "Time\tP1\tP2", "s\tbar\tbar"]


def run_rows(n=200):
    return [f"{i / FS:.10g}\t{10 + i % 9}\t{20 + i % 5}" for i in range(n)]


@pytest.mark.parametrize("between, line", [
    (RUN_HEADER, "'Sampling frequency 204800 Hz'"),          # the whole header again
    (["", "Time\tP1\tP2", "s\tbar\tbar"], "'Time P1 P2'"),   # a blank line and the names row again
    (["Run 2"], "'Run 2'"),                                   # a run title
])
def test_a_second_run_after_the_first_is_named(tmp_path, between, line):
    # was "line 204, column 3 ('P2'): empty cell (the row has 2 of 3 fields, 1 missing)" for the header
    src = tmp_path / "runs.txt"
    src.write_text("\n".join(RUN_HEADER + run_rows() + between + run_rows()) + "\n")
    first_text = 4 + 200 + (1 if between[0] == "" else 0)
    message = one_line_error(run("info", src))
    assert f"runs.txt: line {first_text} is text, not a data row ({line}), after 200 data rows" in message
    assert "export each run to its own file" in message
    out = tmp_path / "runs.h5"
    one_line_error(run("ingest", src, "-o", out))
    assert not out.exists()


def test_a_second_run_without_a_header_is_named_by_its_time_restart(tmp_path):
    # was "time not increasing at line 204 (0 s after ... s). Sort or repair the export."
    src = tmp_path / "runs.txt"
    src.write_text("\n".join(RUN_HEADER + run_rows() + run_rows()) + "\n")
    with pytest.raises(DataError, match=r"time restarts at line 204 \(0 s after 0\.00097167968\d s, back to the first "
                                        r"sample's 0 s\): a second run in the same file\..*before line 204\."):
        read(src)


def test_a_text_line_after_the_data_is_a_footer_not_a_truncated_row(tmp_path):
    src = tmp_path / "run.txt"
    src.write_text("\n".join(RUN_HEADER + run_rows() + ["End of data"]) + "\n")
    with pytest.warns(Warning, match=r"the last line \(line 204, 'End of data'\) is text after the data, not a data "
                                     r"row: kept the 200 data rows above it"):
        rec = read(src)
    assert rec.n_samples == 200


def test_a_row_cut_inside_its_exponent_is_still_a_truncated_row(tmp_path):
    src = tmp_path / "run.txt"
    src.write_text("\n".join(RUN_HEADER + run_rows() + ["0.1\t1.2e"]) + "\n")
    with pytest.warns(Warning, match=r"the last row \(line 204\) is truncated \(2 of 3 fields\)"):
        assert read(src).n_samples == 200


# --- a unit error names where the unit is in a UFF, .mat or HDF5 export -----------------------------------
def _relabel_uff(path, old, new):
    """Replace the record 9 units label ``old`` by ``new`` (fixed-width field: padded to the same length)."""
    data = path.read_bytes()
    field_old = old.encode().ljust(20)
    assert field_old in data
    path.write_bytes(data.replace(field_old, new.encode().ljust(20)))
    return path


def test_uff_unit_errors_name_the_dataset_and_record(tmp_path):
    from io_samples import make_recording, write_sample

    src = write_sample("uff", make_recording(n=64, extra=False), tmp_path)
    _relabel_uff(src, "bar", "furlong")
    line = one_line_error(run("info", src))
    # was "(column 'P1')": a UFF file has no columns
    assert "Unknown pressure unit 'furlong' for P1 (dataset 1 (channel 'P1'), record 9 ordinate units label)" in line
    _relabel_uff(src, "furlong", "bar(a)")
    line = one_line_error(run("ingest", src, "-o", tmp_path / "run.h5"))
    assert "'bar(a)' for P1 (dataset 1 (channel 'P1'), record 9 ordinate units label) is an absolute pressure" in line


def test_uff_gauge_units_label_is_read(tmp_path):
    from io_samples import make_recording, write_sample

    rec = make_recording(n=64, extra=False)
    src = _relabel_uff(write_sample("uff", rec, tmp_path), "bar", "kPa(g)")
    got = read(src)
    np.testing.assert_allclose(got["P2"], rec["P2"] * 1e-5 * 1e3, rtol=1e-5)   # the bar values read as kPa
    assert got.info["P2"].original_unit == "kPa(g)"


def test_mat_unit_errors_name_the_struct_field(tmp_path):
    import scipy.io

    n = 64
    signal = {"x_values": {"start_value": 0.0, "increment": 1 / FS, "number_of_values": n},
              "y_values": {"values": np.ones(n), "quantity": {"label": "Pressure", "unit": {"label": "furlong"}}},
              "function_record": {"name": "P2", "type": "Time"}}
    src = tmp_path / "run.mat"
    scipy.io.savemat(src, {"Signal_0": signal})
    line = one_line_error(run("info", src))
    assert "Unknown pressure unit 'furlong' for P2 (Signal_0.y_values.quantity of 'P2')" in line


def test_hdf5_unit_errors_name_the_dataset(tmp_path):
    import h5py

    src = tmp_path / "export.h5"
    with h5py.File(src, "w") as h5:
        h5.attrs["sample_rate"] = FS
        for name, unit in (("P1", "bar"), ("P2", "furlong")):
            h5.create_dataset(name, data=np.ones(64)).attrs["unit"] = unit
    line = one_line_error(run("info", src))
    assert "Unknown pressure unit 'furlong' for P2 (dataset /P2, its unit attribute)" in line


@pytest.mark.parametrize("encoding", ["utf-8-sig", "utf-16"])
def test_a_bom_before_the_first_data_row_is_not_part_of_it(tmp_path, encoding):
    # a values-only export (no header) saved as "CSV UTF-8" by Excel: was "line 1, column 1: 'ï»¿0' is not a number"
    src = tmp_path / "values.csv"
    src.write_text("".join(f"{10 + i % 5},{20 + i % 3}\n" for i in range(100)), encoding=encoding)
    rec = read(src, fs=FS, channel_map={"P1": "column 1", "P2": "column 2"}, units={"P1": "bar", "P2": "bar"})
    np.testing.assert_allclose(rec["P1"], (10 + np.arange(100) % 5) * 1e5)
    assert rec.n_samples == 100


# --- several runs of the same channels in one UFF file; info on a file with an ambiguous P1-P4 ----------------
def two_run_uff(path, n=64):
    import gc
    import warnings

    import pyuff

    t = np.arange(n) / FS
    sets = []
    for run_no in (1, 2):
        for k, name in enumerate(("P1", "P2")):
            sets.append(pyuff.prepare_58(
                binary=0, func_type=1, id1=name, id2=f"Run {run_no}", id3="11-Oct-17 09:34:21", id4="NONE",
                id5="NONE", rsp_ent_name=name, rsp_node=k + 1, rsp_dir=1, ref_ent_name="NONE", ref_node=0,
                ref_dir=0, abscissa_spacing=1, abscissa_spec_data_type=17, abscissa_axis_units_lab="s",
                ordinate_spec_data_type=15, ordinate_axis_units_lab="bar", orddenom_spec_data_type=0,
                orddenom_axis_units_lab="NONE", z_axis_spec_data_type=0, z_axis_axis_units_lab="NONE",
                data=100.0 * run_no + 10.0 * k + np.arange(n), x=t))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ResourceWarning)
        pyuff.UFF(str(path)).write_sets(sets, mode="add")
        gc.collect()
    return path


def test_runs_of_one_uff_file_are_named_by_their_id_line(tmp_path):
    src = two_run_uff(tmp_path / "runs.uff")
    # was 'P1' and 'P1 #2': which run is which was lost
    line = one_line_error(run("ingest", src, "-o", tmp_path / "r.h5"))
    assert "channel P1 is ambiguous: columns 'P1 (Run 1)' and 'P1 (Run 2)' both match" in line
    result = run("ingest", src, "-o", tmp_path / "r.h5", "--channel", "P1=P1 (Run 2)", "--channel", "P2=P2 (Run 2)")
    assert result.exit_code == 0, result.output
    with read(tmp_path / "r.h5") as rec:
        np.testing.assert_allclose(rec["P1"], (200.0 + np.arange(64)) * 1e5)
        np.testing.assert_allclose(rec["P2"], (210.0 + np.arange(64)) * 1e5)
        np.testing.assert_allclose(rec["P1 (Run 1)"], (100.0 + np.arange(64)) * 1e5)


def test_info_describes_a_file_whose_p1_is_ambiguous(tmp_path):
    # info has no --channel option, but refused such a file telling the user to choose one with --channel
    src = two_run_uff(tmp_path / "runs.uff")
    result = run("info", src)
    assert result.exit_code == 0, result.output
    assert "P1 (Run 2) [Pa]  min 2e+07  max 2.63e+07 (source: P1 (Run 2), bar)" in result.output
    assert ("P1       not mapped: 'P1 (Run 1)' and 'P1 (Run 2)' both match; choose one with drillproc ingest "
            "--channel P1=<source name>") in result.output
    csv = tmp_path / "two.csv"
    csv.write_text("Time [s],P1 [bar],P1 filtered [bar],P2 [bar]\n" + "".join(
        f"{i / FS:.10g},{10 + i},{11 + i},{20 + i}\n" for i in range(20)))
    result = run("info", csv)
    assert result.exit_code == 0, result.output
    assert "P2       [Pa]" in result.output and "P1_2     [Pa]  min 1e+06" in result.output
    assert "not mapped: 'P1 [bar]' and 'P1 filtered [bar]' both match" in result.output
    one_line_error(run("ingest", csv, "-o", tmp_path / "two.h5"))


# --- digit-group marks in a header's sample rate ---------------------------------------------------------------
@pytest.mark.parametrize("decimal, value, fs", [
    (".", "204,800 Hz", 204800.0),        # was 204.8 Hz: the thousands comma read as a decimal comma
    (".", "1,024,000 Hz", 1024000.0),     # was 1.024 Hz
    (",", "204.800 Hz", 204800.0),        # German thousands mark in a decimal-comma file: was 204.8 Hz
    (".", "204 800 Hz", 204800.0),        # SI digit groups: was refused as 'not a positive number of Hz'
    (",", "204 800 Hz", 204800.0),
    (".", "204'800 Hz", 204800.0),        # Swiss
    (",", "204,8 kHz", 204800.0), (".", "204.8 kHz", 204800.0),
    (",", "2,048E+05", 204800.0), (".", "2,048E+05", 204800.0),   # a mantissa, no digit groups
    (",", "51.200,5 Hz", 51200.5),
])
def test_a_header_rate_with_digit_groups_is_read_in_the_file_s_locale(tmp_path, decimal, value, fs):
    body = "".join(f"1{decimal}5\t2{decimal}25\n" for _ in range(50))
    src = tmp_path / "run.txt"
    src.write_text(f"Sampling frequency\t{value}\nP1\tP2\nbar\tbar\n" + body, encoding="utf-8")
    rec = read(src)
    assert rec.fs == fs
    np.testing.assert_allclose(rec["P2"], 2.25e5)


@pytest.mark.parametrize("decimal, value", [(",", "1,024,000 Hz"), (".", "1.024.000 Hz")])
def test_a_header_rate_grouped_against_the_file_s_decimal_mark_is_refused(tmp_path, decimal, value):
    body = "".join(f"1{decimal}5\t2{decimal}25\n" for _ in range(50))
    src = tmp_path / "run.txt"
    src.write_text(f"Sampling frequency\t{value}\nP1\tP2\nbar\tbar\n" + body, encoding="utf-8")
    with pytest.raises(DataError, match=rf"header 'Sampling frequency' \({value}\) is not a positive number of Hz"):
        read(src)


def test_a_uff_abscissa_in_ms_is_named_in_ms(tmp_path):
    from io_samples import make_recording, write_sample

    src = write_sample("uff", make_recording(n=64, extra=False), tmp_path)
    data = src.read_bytes()
    # record 7's increment 4.88281e-06 s -> 4.88281e-03 ms, record 8's units label s -> ms
    data = data.replace(b"4.88281e-06", b"4.88281e-03").replace(b" s                   \n", b" ms                  \n")
    src.write_bytes(data)
    rec = read(src)
    assert rec.fs == FS
    # was "the abscissa increment 0.00488281 s": the value is in ms
    assert rec.provenance["sample_rate"]["from"] == "the abscissa increment 0.00488281 ms of 'P1'"
