"""UFF dataset 58: the real third-party files from pyuff's test data, our own writer, damaged files."""

import numpy as np
import pytest

from pipeline import read
from pipeline.errors import DataError, DrillprocWarning, FormatError
from pipeline.ingest import ingest
from pipeline.io import detect_format, writers

from io_samples import THIRD_PARTY, make_recording, write_sample

third_party = pytest.mark.skipif(not THIRD_PARTY.is_dir(),
                                 reason=f"third-party UFF files not present at {THIRD_PARTY}")


@third_party
def test_ascii_58_pressure_at_rounded_65536_hz():
    path = THIRD_PARTY / "Sample_UFF58_ascii.uff"
    assert detect_format(path) == "uff"
    rec = read(path)
    assert rec.n_samples == 79292
    assert rec.fs == 65536.0
    rate = rec.provenance["sample_rate"]
    assert rate["snapped_from_hz"] == pytest.approx(1 / 1.52588e-05)
    assert rec.channel_names == ["Mic 01"]
    assert rec.info["Mic 01"].unit == "Pa" and rec.info["Mic 01"].original_unit == "Pa"
    assert rec["Mic 01"][0] == pytest.approx(-1.47553e-02)   # first value printed in the file
    assert rec.start_time == "2016-04-18T13:49:58"


@third_party
def test_binary_58b_is_the_same_signal():
    a = read(THIRD_PARTY / "Sample_UFF58_ascii.uff")
    b = read(THIRD_PARTY / "Sample_UFF58b_bin.uff")
    assert b.fs == a.fs and b.n_samples == a.n_samples
    np.testing.assert_allclose(b["Mic 01"], a["Mic 01"], rtol=5e-6, atol=1e-7)  # ASCII prints 6 digits


@third_party
def test_four_acceleration_channels_kept_under_their_names(tmp_path):
    path = THIRD_PARTY / "MPSTD_Set001_2024_10_08_10_27_07.uff"
    with ingest(path, tmp_path / "mpstd.h5") as rec:
        assert rec.fs == 3200.0 and rec.n_samples == 222400
        assert len(rec.channel_names) == 4 and len(set(rec.channel_names)) == 4
        # two functions share the response name 1+Z; they are told apart by their ID line
        assert rec.channel_names == ["MPS set1 Dof1", "2+Z", "3+Z", "MPS set1 Dof4"]
        assert all(rec.info[n].unit == "m/s2" for n in rec.channel_names)
        assert not any(n in rec for n in ("P1", "P2", "P3", "P4"))
        assert rec.history[-1]["function"] == "ingest"


@third_party
def test_binary_8_byte_floats():
    rec = read(THIRD_PARTY / "binary8byte.uff")
    assert rec.fs == 100.0 and rec.n_samples == 250
    assert rec.info[rec.channel_names[0]].unit == "g"


@third_party
def test_not_all_columns_filled():
    rec = read(THIRD_PARTY / "time-history-not-all-columns-filled.uff")
    assert rec.n_samples == 13 and rec.fs == 20000.0
    values = rec[rec.channel_names[0]]
    assert values[0] == pytest.approx(-3.81956) and values[-1] == pytest.approx(-5.84096)


@third_party
def test_testlab_file_without_time_data_is_refused():
    path = THIRD_PARTY / "TestLab_161_164_18_15_82.uff"
    assert detect_format(path) == "uff"
    with pytest.raises(FormatError, match=r"holds no time history \(no dataset 58; it has dataset types 151, 164, "
                                          r"18, 15, 82\)"):
        read(path)


def test_our_writer_prints_a_rounded_increment_that_snaps(tmp_path):
    rec = make_recording(n=400, extra=False)
    path = writers.write_uff58(rec, tmp_path / "r.uff")
    assert "4.88281e-06" in path.read_text()[:2000]
    back = read(path)
    assert back.fs == 204800.0 and back.provenance["sample_rate"]["snapped_from_hz"] != 204800.0
    assert back.synthetic


# --- damaged files ---------------------------------------------------------------------------------------------
def _line_of(text, id_line):
    """1-based number of the line that reads ``id_line`` (padded to 80 columns in the file)."""
    return [ln.strip() for ln in text.split("\n")].index(id_line) + 1


def _five_channel_uff(folder, n=2000):
    path = write_sample("uff", make_recording(n=n), folder)
    return path, path.read_text()


@pytest.mark.parametrize("at_line_boundary", [False, True])
def test_a_truncated_file_is_refused_naming_the_cut_dataset(tmp_path, at_line_boundary):
    # pyuff drops the unterminated last dataset: this read as P1 and P2 only, exit 0, no warning
    path, whole = _five_channel_uff(tmp_path)
    cut = whole[:len(whole) // 2]
    if at_line_boundary:
        cut = cut[:cut.rfind("\n") + 1]
    path.write_text(cut)
    start = _line_of(whole, "P3") - 2          # the '    -1' line that opens P3's dataset
    with pytest.raises(DataError, match=rf"sample.uff: the file ends inside dataset 3 \(type 58, function 'P3', 2000 "
                                        rf"values declared, from line {start}\): it has no closing '    -1' line, "
                                        r"so the file was cut short .*Copy or export the file again"):
        read(path)
    # the whole file still reads (the check counts the delimiters as pyuff does)
    path.write_text(whole)
    assert read(path).channel_names == ["P1", "P2", "P3", "P4", "flow"]


def test_a_file_cut_inside_the_first_dataset_is_refused(tmp_path):
    path, whole = _five_channel_uff(tmp_path, n=200)
    path.write_text(whole[:300])               # inside the header records of P1
    with pytest.raises(DataError, match=r"ends inside dataset 1 \(type 58, function 'P1', from line 1\)"):
        read(path)


def test_a_dataset_with_fewer_values_than_declared_is_refused(tmp_path):
    path, whole = _five_channel_uff(tmp_path)
    lines = whole.split("\n")
    p4 = _line_of(whole, "P4")                  # ID line 1 of the fourth dataset
    del lines[p4 + 20:p4 + 30]                  # ten data lines (40 values), both delimiters kept
    path.write_text("\n".join(lines))
    with pytest.raises(DataError, match=r"dataset 58 function 'P4' declares 2000 values \(record 7\) but holds "
                                        r"1960: the file is damaged"):
        read(path)


def test_a_cut_in_a_last_dataset_without_time_data_warns(tmp_path):
    path, whole = _five_channel_uff(tmp_path, n=200)
    n_lines = whole.count("\n")
    path.write_text(whole + "    -1\n   151\nmodel file name\n")     # a header dataset cut short
    with pytest.warns(DrillprocWarning, match=rf"ends inside dataset 6 \(type 151, from line {n_lines + 1}\): it was "
                                              r"cut short; that dataset holds no time data and is ignored"):
        rec = read(path)
    assert rec.channel_names == ["P1", "P2", "P3", "P4", "flow"]


@third_party
def test_a_truncated_binary_58b_is_refused(tmp_path):
    raw = (THIRD_PARTY / "Sample_UFF58b_bin.uff").read_bytes()
    path = tmp_path / "cut.uff"
    path.write_bytes(raw[:len(raw) // 2])
    with pytest.raises(DataError, match=r"ends inside dataset 1 \(type 58b, function 'Mic 01', 79292 values declared"):
        read(path)
