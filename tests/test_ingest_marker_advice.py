"""A marker, status, comment or clock-time column beside the samples of a long text export: the refusal names the
column by the name ``--drop`` takes, and following its advice reads the whole recording, bit-identical to the
export without that column.

Session 21's review: a Testlab export of 20,000 rows with a word in every other row of its last column
('Marker') was refused at line 19215 as "column 6 ('column 6')", and ``--drop 'column 6'`` then wrote 803 of
the 20,000 samples, channels named after the numbers of a data row, exit 0 and no warning.
"""

import json
import re

import h5py
import pytest

from pipeline.io import text

from io_samples import one_line_error, run

FS = 204800
N = 25000          # rows: more than the first megabyte that the layout is found from
HEADER = [f"Sampling frequency\t{FS} Hz", "Project\tdrillproc test - hydraulic rock drill percussion test",
          "Run\trun_2019", "Oil temperature\t48.0 degC"]
NAMES = ["Time", "P1 front chamber", "P2 rear chamber", "P3 valve left chamber", "P4 valve right chamber"]
UNITS = ["s", "bar", "bar", "bar", "bar"]


def rows(n=N):
    """Time (s) and P1-P4 (bar) cells, about 55 bytes a row."""
    return [[f"{i / FS:.8g}", f"{18 + (i * 7919 % 1000) / 250:.6f}", f"{170 + (i * 104729 % 1000) / 170:.5f}",
             f"{10 + (i * 1299709 % 1000) / 90:.6f}", f"{17 + (i * 15485863 % 1000) / 300:.6f}"] for i in range(n)]


def export(path, extra=None, at=5, name="Marker", unit="-", delim="\t", time=None, header=HEADER, names=NAMES,
           strip=False, time_name="Time", time_unit="s"):
    """A Testlab-style export; ``extra(i)`` the cell of an added column at field ``at``; ``time(i)`` the time
    cells; ``strip``: no trailing delimiter where the added last column is empty."""
    names, units, body = [time_name] + list(names[1:]), [time_unit] + UNITS[1:], rows()
    if time is not None:
        for i, r in enumerate(body):
            r[0] = time(i)
    if extra is not None:
        names.insert(at, name)
        units.insert(at, unit)
        for i, r in enumerate(body):
            r.insert(at, extra(i))
    sep = "  " if delim == "ws" else delim
    lines = [sep.join(r).rstrip(delim) if strip and r[-1] == "" else sep.join(r) for r in [names, units] + body]
    path.write_text("\n".join([h.replace("\t", delim) if delim != "ws" else h for h in header] + lines) + "\n")
    return path


def channels(path):
    with h5py.File(path, "r") as h5:
        return {k: h5["channels"][k][()] for k in h5["channels"]}, json.loads(h5.attrs["metadata"])


def advice(message):
    """The ``--drop`` argument a refusal offers."""
    found = re.findall(r"--drop '((?:[^']|'\\'')*)'", message)
    assert found, message
    return found[0].replace("'\\''", "'")


@pytest.fixture(scope="module")
def plain(tmp_path_factory):
    """The recording without the extra column, ingested."""
    folder = tmp_path_factory.mktemp("plain")
    assert run("ingest", export(folder / "plain.txt"), "-o", folder / "plain.h5").exit_code == 0
    return channels(folder / "plain.h5")[0]


def follows(tmp_path, src, plain, *options, ws=False):
    """The refusal of ``src``, then ingest with its ``--drop`` advice: the full recording, bit-identical, its
    channels named by the names row (``ws``: with underscores for spaces)."""
    refused = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5", *options))
    given = advice(refused)
    result = run("ingest", src, "-o", tmp_path / "o.h5", "--drop", given, *options)
    assert result.exit_code == 0, (refused, result.output)
    got, meta = channels(tmp_path / "o.h5")
    assert sorted(got) == ["P1", "P2", "P3", "P4"], meta
    for k in plain:
        assert got[k].shape == (N,) and got[k].tobytes() == plain[k].tobytes(), k
    assert [c["source_name"] for c in meta["channels"]] == [n.replace(" ", "_") if ws else n for n in NAMES[1:]]
    return refused, given


def alternate(word):
    return lambda i: word if i % 2 else ""


def test_a_word_in_every_other_row_of_a_last_marker_column_is_named_at_the_top(tmp_path, plain):
    refused, given = follows(tmp_path, export(tmp_path / "alt_last.txt", alternate("hit")), plain)
    assert given == "Marker"
    assert "line 7, column 6 ('Marker')" in refused


def test_a_channel_given_by_number_is_not_the_time_column(tmp_path, plain):
    src = export(tmp_path / "mx.txt", alternate("start"))
    refused, given = follows(tmp_path, src, plain, "--channel", "P1=#1")
    assert given == "Marker"
    _, meta = channels(tmp_path / "o.h5")
    assert meta["channels"][0]["source_name"] == "P1 front chamber"


def test_a_column_of_mixed_junk_is_named_by_its_name(tmp_path, plain):
    junk = ["NaN", "inf", "12:00:01.5", "1,234,567", "", "x y"]
    refused, given = follows(tmp_path, export(tmp_path / "junk.txt", lambda i: junk[i % 6]), plain)
    assert given == "Marker"
    assert "line 9, column 6 ('Marker'): '12:00:01.5'" in refused


def test_a_clock_time_column_is_named_by_its_names_row_not_by_its_units_row(tmp_path, plain):
    src = export(tmp_path / "clock.txt", time=lambda i: f"01:01.{i * 5:06d}"[-12:], time_name="Abs Time",
                 time_unit="mm:ss.ffffff")
    refused, given = follows(tmp_path, src, plain)
    assert given == "Abs Time"
    assert "line 7, column 1 ('Abs Time'): '01:01.000000' is a clock time" in refused


def test_no_drop_is_offered_by_a_name_that_drop_does_not_take(tmp_path):
    """A clock-time column under a row that names nothing: no name to give (was the units row's or a data row's)."""
    src = export(tmp_path / "clock.txt", time=lambda i: f"01:01.{i * 5:06d}"[-12:], time_unit="mm:ss.ffffff")
    lines = src.read_text().splitlines()
    del lines[len(HEADER)]                             # the names row
    src.write_text("\n".join(lines) + "\n")
    refused = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5"))
    assert "--drop" not in refused and "mm:ss" not in refused.split("'01:01")[0], refused
    assert "Export relative time in seconds, or export the recording without it." in refused


def test_a_quoted_comment_with_the_delimiter_in_the_first_data_row_of_a_comma_csv(tmp_path, plain):
    """'"start, run 7"' split at its comma made the first data row the names row: 'column 4', and --drop 'column 4'
    wrote 19,999 samples with unnamed, unit-less channels and the time column as one of them."""
    src = export(tmp_path / "q_comment.csv", lambda i: '"start, run 7"' if i == 0 else "", at=3, name="Comment",
                 delim=",", header=[h.replace(",", " ") for h in HEADER])
    refused, given = follows(tmp_path, src, plain)
    assert given == "Comment"
    assert "line 7, column 4 ('Comment'): 'start, run 7' is not a number" in refused


def test_quoted_fields_are_one_field_each():
    assert text._split('0,"start, run 7",1.5,""', ",") == ["0", "start, run 7", "1.5", ""]
    assert text._split('"Time","P1 [bar]"', ",") == ["Time", "P1 [bar]"]
    assert text._blank_fields(['a,b,c', '0,"x, y",2'], ",", [1], 1) == ['a,b,c', '0,0,2']
    assert text._blank_fields(['a;b;c', '"1;5";x;2'], ";", [1], 1) == ['a;b;c', '"1;5";;2']


@pytest.mark.parametrize("marked", [lambda i: "1" if i in (0, 100) else "", alternate("1")])
def test_a_last_marker_column_with_its_trailing_tab_stripped_where_it_is_empty(tmp_path, plain, marked):
    """Rows one field short: was "line 113 has 6 fields, expected 5 ... Repair the export", or (every other row
    marked) the first data row filed as a header line."""
    refused, given = follows(tmp_path, export(tmp_path / "stripped.txt", marked, strip=True), plain)
    assert given == "Marker"
    assert "column 6 ('Marker'): no field (the row ends before it), and the column is empty in" in refused


def test_a_status_column_between_whitespace(tmp_path, plain):
    """Was "not in a recognised format ... Name one with --format"."""
    names = [n.replace(" ", "_") for n in NAMES]
    src = export(tmp_path / "ws_status.txt", lambda i: "OK", at=3, name="Status", delim="ws", names=names)
    refused, given = follows(tmp_path, src, plain, ws=True)
    assert given == "Status"
    assert "column 4 ('Status') holds no number in the first 200 data rows (e.g. 'OK' at line 7)" in refused


def test_the_layout_is_not_found_at_the_end_of_the_first_megabyte():
    """Two rows of numbers at the end of the lines read, too few to judge: no data start where the file goes on."""
    lines = ["Comment\tnone"] * 300 + ["1\t2", "3\t4"]
    assert text._find_data(lines, complete=False) is None
    assert text._find_data(lines, complete=True)[0] == 300




@pytest.mark.parametrize("count, first", [(1500, 1), (12, 7)])
def test_a_data_start_deep_below_rows_of_numbers_is_refused_not_read_without_them(tmp_path, count, first):
    src = tmp_path / "deep.txt"
    export(src)
    lines = src.read_text().splitlines()
    top = len(HEADER) + 2
    for i in range(count):
        fields = lines[top + i].split("\t")
        fields[1 + i % 4] = "err"
        lines[top + i] = "\t".join(fields)
    src.write_text("\n".join(lines) + "\n")
    refused = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5"))
    assert f"the rows of numbers were found only from line {top + count + 1}, below {top + count} lines" in refused
    assert f"line {top + 1} ('0 err " in refused and "look like the start of the data" in refused
    assert "leave such a column out with --drop NAME, or repair the export." in refused
    assert not (tmp_path / "o.h5").exists()


def test_a_row_of_numbers_never_names_the_columns(tmp_path):
    """A word in a pressure of the first data row: that row was taken for the names row, its numbers naming the
    channels ('0', 'err', '170.00000', ...), the real names and units rows filed as header lines, exit 0."""
    src = export(tmp_path / "first.txt")
    lines = src.read_text().splitlines()
    top = len(HEADER) + 2
    lines[top] = lines[top].replace("\t18.000000\t", "\terr\t")
    src.write_text("\n".join(lines) + "\n")
    refused = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5"))
    assert f"line {top + 1} ('0 err 170.00000 10.000000 17.000000') is a row of numbers" in refused
    assert f"start below it (line {top + 2}), so it would name the columns" in refused
    assert not (tmp_path / "o.h5").exists()
