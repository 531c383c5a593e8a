"""UFF dataset 58: the real third-party files from pyuff's test data, and our own writer."""

import numpy as np
import pytest

from pipeline import read
from pipeline.errors import FormatError
from pipeline.ingest import ingest
from pipeline.io import detect_format, writers

from io_samples import THIRD_PARTY, make_recording

pytestmark = pytest.mark.skipif(not THIRD_PARTY.is_dir(),
                                reason=f"third-party UFF files not present at {THIRD_PARTY}")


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


def test_binary_58b_is_the_same_signal():
    a = read(THIRD_PARTY / "Sample_UFF58_ascii.uff")
    b = read(THIRD_PARTY / "Sample_UFF58b_bin.uff")
    assert b.fs == a.fs and b.n_samples == a.n_samples
    np.testing.assert_allclose(b["Mic 01"], a["Mic 01"], rtol=5e-6, atol=1e-7)  # ASCII prints 6 digits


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


def test_binary_8_byte_floats():
    rec = read(THIRD_PARTY / "binary8byte.uff")
    assert rec.fs == 100.0 and rec.n_samples == 250
    assert rec.info[rec.channel_names[0]].unit == "g"


def test_not_all_columns_filled():
    rec = read(THIRD_PARTY / "time-history-not-all-columns-filled.uff")
    assert rec.n_samples == 13 and rec.fs == 20000.0
    values = rec[rec.channel_names[0]]
    assert values[0] == pytest.approx(-3.81956) and values[-1] == pytest.approx(-5.84096)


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
