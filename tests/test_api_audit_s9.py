"""Fresh-eyes audit of the Python API (session 9): typical mistakes a test engineer makes in a
notebook get a DrillprocError with a one-line message, not a TypeError / OSError / AttributeError
from deep inside; documented names work as the README shows them."""

from __future__ import annotations

import numpy as np
import pytest

import pipeline
from pipeline.errors import ArgumentError, ChannelError, ClosedRecordingError, DrillprocError


def _memory_recording(n=1000, fs=204800.0):
    return pipeline.Recording({"P1": np.zeros(n), "P2": np.arange(n, dtype=np.float64)}, fs)


@pytest.fixture
def canonical(tmp_path):
    path = tmp_path / "rec.h5"
    _memory_recording().write(path)
    return path


# --- Recording ----------------------------------------------------------------------------------
def test_closed_recording_raises_closed_error_naming_file(canonical):
    rec = pipeline.read(canonical)
    rec.close()
    with pytest.raises(ClosedRecordingError, match=r"rec\.h5' was closed; channel 'P2'"):
        rec.get("P2", 0, 5)
    with pytest.raises(ClosedRecordingError):
        rec["P1"]
    with pytest.raises(ClosedRecordingError):
        rec.to_memory()
    assert isinstance(ClosedRecordingError("x"), ValueError)
    assert rec.n_samples == 1000 and rec.fs == 204800.0      # the metadata stay


def test_closed_by_with_block(canonical):
    with pipeline.read(canonical) as rec:
        assert rec.get("P2", 3, 5).tolist() == [3.0, 4.0]
    with pytest.raises(ClosedRecordingError):
        rec["P2"]


def test_with_block_closes_file_on_exception(canonical):
    with pytest.raises(RuntimeError):
        with pipeline.read(canonical) as rec:
            raise RuntimeError("inside")
    assert rec._h5file is None
    with open(canonical, "r+b"):      # not held open by h5py
        pass


@pytest.mark.parametrize("start, stop", [(1.5, 2.5), (0, 2.0), (np.float64(1.0), None), (True, 3)])
def test_get_with_times_instead_of_samples(start, stop):
    rec = _memory_recording()
    with pytest.raises(ArgumentError, match=r"is not a sample index \(int\); for a time t in s give "
                                            r"int\(round\(t \* rec\.fs\)\)"):
        rec.get("P2", start, stop)


def test_get_accepts_numpy_integers():
    rec = _memory_recording()
    assert rec.get("P2", np.int64(3), np.int32(5)).tolist() == [3.0, 4.0]


@pytest.mark.parametrize("key", [0, slice(0, 10), ("P1", "P2")])
def test_getitem_not_a_channel_name(key):
    rec = _memory_recording()
    with pytest.raises(ArgumentError, match=r"Channels are named by strings \('P1', 'P2'\)"):
        rec[key]


def test_getitem_wrong_channel_name_lists_channels():
    with pytest.raises(ChannelError, match=r"No channel 'p2' in the recording; channels present: P1, P2\."):
        _memory_recording()["p2"]


def test_to_memory_shares_nothing_with_the_original():
    rec = _memory_recording()
    rec.events["strikes"] = np.array([1, 2])
    rec.header["Run"] = "1"
    copy = rec.to_memory()
    copy["P2"][0] = 99.0
    copy.events["strikes"][0] = 7
    copy.header["Run"] = "2"
    copy.info["P2"].unit = "bar"
    assert rec["P2"][0] == 0.0
    assert rec.events["strikes"].tolist() == [1, 2]
    assert rec.header["Run"] == "1"
    assert rec.info["P2"].unit == "Pa"


def test_to_memory_of_file_recording_survives_close(canonical):
    with pipeline.read(canonical) as rec:
        mem = rec.to_memory()
    assert mem.get("P2", 10, 12).tolist() == [10.0, 11.0]
