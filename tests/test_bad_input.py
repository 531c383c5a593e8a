"""Damaged inputs and impossible options: one-line user errors (exit 2) instead of internal errors.

Each case here once ended in "internal error" (exit 3) or, worse, was accepted: a NaN sample rate
was written into the canonical file and crashed the analysis later.
"""

import gzip
import json

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from io_samples import make_recording, write_sample
from pipeline.cli import main


def run(args):
    result = CliRunner().invoke(main, args)
    lines = result.output.strip().splitlines()
    return result, lines


def assert_user_error(args, *fragments):
    result, lines = run(args)
    assert result.exit_code == 2, result.output
    assert len(lines) == 1 and lines[0].startswith("drillproc: error: "), result.output
    for f in fragments:
        assert f in lines[0], (f, lines[0])
    return lines[0]


@pytest.fixture
def text_gz(tmp_path):
    path = write_sample("testlab-text", make_recording(n=20000), tmp_path)
    gz = tmp_path / "rec.txt.gz"
    gz.write_bytes(gzip.compress(path.read_bytes(), mtime=0))
    return gz


def test_truncated_and_corrupt_gzip(tmp_path, text_gz):
    data = text_gz.read_bytes()
    cut = tmp_path / "cut.txt.gz"
    cut.write_bytes(data[: len(data) // 2])
    assert_user_error(["ingest", str(cut), "-o", str(tmp_path / "a.h5")], "cut.txt.gz", "truncated or corrupt")
    crc = tmp_path / "crc.txt.gz"
    crc.write_bytes(data[:-8] + b"\0\0\0\0" + data[-4:])
    assert_user_error(["ingest", str(crc), "-o", str(tmp_path / "b.h5")], "crc.txt.gz", "truncated or corrupt")
    assert not (tmp_path / "a.h5").exists() and not (tmp_path / "b.h5").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


@pytest.mark.parametrize("fmt", [None, "csv", "testlab-text"])
def test_a_cut_zip_or_a_gzip_cut_in_its_first_block_is_named_as_truncated(tmp_path, text_gz, fmt):
    """A zip cut short (its directory is at the end) and a gzip of 100 bytes were "not in a recognised format
    ... Name one with --format", and with --format "empty after decompression" (session 25's audit)."""
    import zipfile

    whole = tmp_path / "rec.zip"
    with zipfile.ZipFile(whole, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("rec.txt", gzip.decompress(text_gz.read_bytes()))
    cut_zip = tmp_path / "cut.zip"
    cut_zip.write_bytes(whole.read_bytes()[: whole.stat().st_size // 2])
    tiny = tmp_path / "tiny.txt.gz"
    tiny.write_bytes(text_gz.read_bytes()[:100])
    forced = ["--format", fmt] if fmt else []
    for src, kind, why in ((cut_zip, "zip", "no zip directory at its end"),
                           (tiny, "gzip", "Compressed file ended before the end-of-stream marker was reached")):
        line = assert_user_error(["ingest", str(src), "-o", str(tmp_path / "a.h5")] + forced)
        assert line == (f"drillproc: error: {src}: the {kind} data is truncated or corrupt ({why}); the file was "
                        "probably cut short while copying. Copy or export it again."), line
    assert not (tmp_path / "a.h5").exists()


@pytest.mark.parametrize("fmt", [None, "csv"])
def test_an_empty_gzip_or_zip_is_named_as_empty(tmp_path, fmt):
    """Both were "not in a recognised format" (session 25's audit); an empty zip is its end record alone."""
    import zipfile

    gz = tmp_path / "empty.csv.gz"
    gz.write_bytes(gzip.compress(b"", mtime=0))
    zp = tmp_path / "empty.zip"
    zipfile.ZipFile(zp, "w").close()
    forced = ["--format", fmt] if fmt else []
    assert_user_error(["ingest", str(gz), "-o", str(tmp_path / "a.h5")] + forced,
                      f"'{gz}' is empty after decompression (gzip, no content). Check the export.")
    assert_user_error(["ingest", str(zp), "-o", str(tmp_path / "a.h5")] + forced,
                      f"'{zp}' is an empty zip archive (no file in it); drillproc reads a zip holding exactly one "
                      "export file. Zip the export again.")


@pytest.mark.parametrize("value, unit, shown", [("1e308", "bar", "1e+308 bar"), ("20000", "MPa", "20000 MPa"),
                                                ("-5e4", "bar", "-50000 bar")])
def test_pressure_beyond_any_chamber_is_refused(tmp_path, value, unit, shown):
    """1e308 bar overflowed to inf in the conversion to Pa and was then reported as a missing sample
    after a RuntimeWarning; a reading of 20000 MPa (a unit mix-up) was stored as it was."""
    src = tmp_path / "big.txt"
    src.write_text(f"Sampling frequency\t1000 Hz\nTime\tP1\tP2\n s\t{unit}\t{unit}\n"
                   + "".join(f"{i / 1000:g}\t1\t2\n" for i in range(5)) + f"0.005\t1\t{value}\n")
    line = assert_user_error(["ingest", str(src), "-o", str(tmp_path / "o.h5")], "big.txt", "channel P2",
                             f"reads {shown} at line 9", "--unit P2=")
    assert "RuntimeWarning" not in line and not (tmp_path / "o.h5").exists()


def test_infinite_source_value_is_still_a_missing_sample(tmp_path):
    """An 'inf' cell is a missing sample, but the message said "missing (NaN)" of a file holding no NaN
    (session 19's ingest review); it names infinite values now, and a NaN run stays "missing (NaN)"."""
    src = tmp_path / "inf.txt"
    src.write_text("Sampling frequency\t1000 Hz\nTime\tP1\tP2\n s\tbar\tbar\n"
                   + "".join(f"{i / 1000:g}\t1\t2\n" for i in range(5)) + "0.005\t1\tinf\n")
    assert_user_error(["ingest", str(src), "-o", str(tmp_path / "o.h5")], "channel P2",
                      "1 missing (NaN or infinite) sample", "--allow-gaps")
    # kept with --allow-gaps, it is NaN, as the option says (it stayed +inf: session 20's verification review)
    result, _ = run(["ingest", str(src), "-o", str(tmp_path / "g.h5"), "--allow-gaps"])
    assert result.exit_code == 0, result.output
    with h5py.File(tmp_path / "g.h5") as f:
        p2 = f["channels/P2"][:]
    assert np.isnan(p2[5]) and not np.isinf(p2).any()
    src.write_text(src.read_text().replace("inf", "nan"))
    line = assert_user_error(["ingest", str(src), "-o", str(tmp_path / "o.h5")], "channel P2",
                             "1 missing (NaN) sample", "--allow-gaps")
    assert "NaN or infinite" not in line


@pytest.mark.parametrize("rate", [float("nan"), float("inf"), 1e-300])
def test_impossible_sample_rate_is_refused(tmp_path, rate):
    src = tmp_path / "export.h5"
    with h5py.File(src, "w") as f:
        for name in ("P1", "P2"):
            f.create_dataset(name, data=np.ones(1000)).attrs["unit"] = "bar"
        f.attrs["sample_rate"] = rate
    assert_user_error(["ingest", str(src), "-o", str(tmp_path / "o.h5")], "export.h5", "sample rate", "--fs")


def test_damaged_canonical_metadata(tmp_path):
    rec = make_recording(n=2000).write(tmp_path / "r.h5")
    meta = json.loads(h5py.File(rec, "r").attrs["metadata"])
    for name, change in (("json", lambda m: "{not json"),
                         ("nan", lambda m: json.dumps({**m, "sample_rate_hz": float("nan")})),
                         ("count", lambda m: json.dumps({**m, "n_samples": 10}))):
        bad = tmp_path / f"bad_{name}.h5"
        bad.write_bytes(rec.read_bytes())
        with h5py.File(bad, "r+") as f:
            f.attrs["metadata"] = change(meta)
        assert_user_error(["info", str(bad)], f"bad_{name}.h5", "damaged")


def test_unreadable_files_for_their_reader(tmp_path):
    mat = tmp_path / "bad.mat"
    mat.write_bytes(b"MATLAB 5.0 MAT-file garbage")
    assert_user_error(["ingest", str(mat), "-o", str(tmp_path / "x.h5")], "bad.mat")
    txt = tmp_path / "t.txt"
    txt.write_text("x\n")
    assert_user_error(["ingest", str(txt), "--format", "drillproc-h5", "-o", str(tmp_path / "y.h5")],
                      "t.txt", "not a readable HDF5 file")
    params = tmp_path / "p.toml"
    params.write_bytes(b"\xff\xfe[valve]\n")
    assert_user_error(["simulate", "--params", str(params), "-o", str(tmp_path / "s")], "p.toml", "UTF-8")


@pytest.mark.parametrize("option, fragment", [(["--duration", "inf"], "duration"),
                                              (["--duration", "500"], "output samples"),
                                              (["--duration", "1e5"], "longer than the 600 s one run may last"),
                                              (["--duration", "1e5", "--set", "fs_out=100"], "this run would take 8.3-28 h"),
                                              (["--rtol", "0"], "rtol"),
                                              (["--set", "fs_out=1e12"], "output samples")])
def test_impossible_simulation_options(tmp_path, option, fragment):
    assert_user_error(["simulate", *option, "-o", str(tmp_path / "s")], fragment)
    assert not (tmp_path / "s").exists()


def test_file_system_errors_name_the_path(tmp_path, text_gz):
    blocker = tmp_path / "plainfile"
    blocker.write_text("x")
    line = assert_user_error(["ingest", str(text_gz), "-o", str(blocker / "x.h5")], "plainfile")
    assert "internal error" not in line
    assert_user_error(["ingest", str(text_gz), "-o", str(tmp_path / ("a" * 300 + ".h5"))], "too long")


@pytest.mark.parametrize("name, suggested", [("out.csv", "out.h5"), ("run7", "run7.h5"), ("rec.mat", "rec.h5"),
                                             ("out.h5.tmp", "out.h5"), (".h5", "recording.h5")])
def test_an_output_not_named_as_hdf5_is_refused(tmp_path, name, suggested):
    """'-o out.csv' wrote the canonical HDF5 recording under that name without a word (session 19's
    ingest review): a user who asked for CSV got a file no CSV reader opens."""
    src = write_sample("testlab-text", make_recording(n=2000), tmp_path)
    assert_user_error(["ingest", str(src), "-o", str(tmp_path / name)], f"Output '{tmp_path / name}'",
                      "canonical HDF5 recording", f"Name it {suggested}")
    assert sorted(p.name for p in tmp_path.iterdir()) == [src.name]
    for ok in ("ok.h5", "ok.HDF5"):
        result, _ = run(["ingest", str(src), "-o", str(tmp_path / ok)])
        assert result.exit_code == 0 and (tmp_path / ok).is_file(), result.output
