"""A reader forced with --format on a file of another format says which format the file looks like."""

import re
from pathlib import Path

import pytest
from click.testing import CliRunner

from pipeline import read, supported_formats
from pipeline.cli import main
from pipeline.errors import DataError, FormatError
from pipeline.ingest import ingest

from io_samples import VARIANTS, make_recording, sample_format, write_sample

SAMPLE_DATA = Path(__file__).resolve().parents[1] / "sample_data"
FORMATS = supported_formats()
SAMPLES = FORMATS + list(VARIANTS)
#: forced readers that refuse another format's sample with a DataError, not a FormatError: the text
#: readers take a UFF file's numbers for data and find no sample rate (they name the format too, below)
NOT_FORMAT_ERRORS = {("uff", "testlab-text"), ("uff", "csv")}
#: one parser reads both text layouts, so either name reads the other's file
READ_EACH_OTHER = {("testlab-text", "csv"), ("csv", "testlab-text")}
MISMATCHES = [(s, f) for s in SAMPLES for f in FORMATS if f != sample_format(s)
              and (sample_format(s), f) not in NOT_FORMAT_ERRORS | READ_EACH_OTHER]


def hint(fmt):
    """The advice as the CLI prints it."""
    return f" It looks like a {fmt} file: omit --format, or use --format {fmt}."


def library_hint(fmt):
    """... and as a library call words it (``format=`` for ``--format``: session 23)."""
    return f" It looks like a {fmt} file: omit format=, or use format={fmt!r}."


@pytest.fixture(scope="module")
def samples(tmp_path_factory):
    rec = make_recording(n=300)
    return {name: write_sample(name, rec, tmp_path_factory.mktemp(name)) for name in SAMPLES}


@pytest.mark.parametrize("sample, forced", MISMATCHES)
def test_a_forced_reader_names_the_format_the_file_looks_like(samples, sample, forced):
    path = samples[sample]
    with pytest.raises(FormatError) as info:
        read(path, format=forced)
    message = str(info.value)
    actual = sample_format(sample)
    assert message.endswith(library_hint(actual)), message
    assert info.value.cli_message.endswith(hint(actual)), info.value.cli_message
    assert "\n" not in message
    # the reader's own message comes first, and its error is the cause (the --debug traceback shows both)
    cause = info.value.__cause__
    assert type(cause) is type(info.value) and message == str(cause) + library_hint(actual)
    assert path.name in str(cause)


@pytest.mark.parametrize("sample, forced", [("uff", "mat"), ("mat", "testlab-text"), ("testlab-text", "hdf5-export"),
                                            ("hdf5-export", "drillproc-h5")])
def test_ingest_with_a_forced_reader_names_the_format_too(samples, tmp_path, sample, forced):
    with pytest.raises(FormatError, match=re.escape(library_hint(sample)) + "$"):
        ingest(samples[sample], tmp_path / "out.h5", format=forced)
    assert not (tmp_path / "out.h5").exists()


@pytest.mark.parametrize("source, forced, reader_says, actual", [
    ("field_test_synthetic.h5", "testlab-text", "is not a text export (binary content).", "drillproc-h5"),
    ("field_test_synthetic.h5", "uff", "no UFF dataset found (no '    -1' delimiter lines): this is not a UFF file.",
     "drillproc-h5"),
    ("field_test_synthetic.h5", "mat", "not a readable MATLAB file (Unknown mat file type, version 0, 0): it is "
     "damaged or truncated, or not a MAT-file. Copy or export it again.", "drillproc-h5"),
    ("field_test_synthetic.txt.gz", "hdf5-export", "is not an HDF5 export with numeric datasets.", "testlab-text"),
    ("field_test_synthetic.txt.gz", "mat", "not a readable MATLAB file", "testlab-text"),
])
def test_the_cli_says_it_in_one_line(tmp_path, source, forced, reader_says, actual):
    out = tmp_path / "x.h5"
    result = CliRunner().invoke(main, ["ingest", str(SAMPLE_DATA / source), "--format", forced, "-o", str(out)])
    lines = result.output.strip().splitlines()
    assert result.exit_code == 2, result.output
    assert len(lines) == 1 and lines[0].startswith("drillproc: error: "), result.output
    assert source in lines[0] and reader_says in lines[0] and lines[0].endswith(hint(actual)), lines[0]
    assert not out.exists()


def test_a_damaged_file_of_the_forced_format_keeps_the_readers_message(tmp_path):
    mat = tmp_path / "bad.mat"
    mat.write_bytes(b"MATLAB 5.0 MAT-file garbage")        # the mat reader's sniff accepts it: no other format
    with pytest.raises(FormatError) as info:
        read(mat, format="mat")
    assert str(info.value).startswith(f"{mat}: not a readable MATLAB file") and "It looks like" not in str(info.value)


def test_a_file_no_reader_recognises_keeps_the_readers_message(tmp_path):
    prose = tmp_path / "notes.txt"
    prose.write_text("# Notes\n\nNothing numeric here, just prose.\n")
    for fmt in FORMATS:
        with pytest.raises(FormatError) as info:
            read(prose, format=fmt)
        assert "It looks like" not in str(info.value), (fmt, str(info.value))


def test_a_data_error_of_a_forced_text_reader_names_the_format_too(samples):
    # a text reader takes a UFF file's numbers for data: its "empty cell ... Repair the export" or
    # "no sample rate" would send the engineer the wrong way, so it names the format too
    for forced in ("testlab-text", "csv"):
        with pytest.raises(DataError) as info:
            read(samples["uff"], format=forced)
        message = str(info.value)
        assert message.endswith(library_hint("uff")) and "\n" not in message, message
        assert type(info.value.__cause__) is DataError and message == str(info.value.__cause__) + library_hint("uff")


def test_ingest_of_a_uff_file_forced_as_text_names_the_format(samples, tmp_path):
    # the text reader refuses a UFF file only while streaming its values, after the source opened
    for forced in ("testlab-text", "csv"):
        with pytest.raises(DataError, match=re.escape(library_hint("uff")) + "$"):
            ingest(samples["uff"], tmp_path / "out.h5", format=forced, fs=1000.0)
        assert not (tmp_path / "out.h5").exists()


def test_a_data_error_of_the_right_reader_is_not_reworded(samples, tmp_path):
    # a CSV export with a bad cell, read by the reader named for it: the error is the export's
    lines = samples["csv"].read_text().splitlines()
    row = next(i for i, line in enumerate(lines) if line[:1].isdigit()) + 2
    cells = lines[row].split(",")
    lines[row] = ",".join(cells[:1] + ["x"] + cells[2:])
    path = tmp_path / "bad.csv"
    path.write_text("\n".join(lines) + "\n")
    for forced in ("csv", None):
        with pytest.raises(DataError) as info:
            read(path, format=forced)
        assert "It looks like" not in str(info.value) and f"line {row + 1}" in str(info.value), str(info.value)


@pytest.mark.parametrize("sample, forced", sorted(READ_EACH_OTHER))
def test_the_text_readers_read_each_others_files(samples, sample, forced):
    with read(samples[sample], format=forced) as rec:
        assert rec.n_samples == 300 and rec.channel_names[:4] == ["P1", "P2", "P3", "P4"]
