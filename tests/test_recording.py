"""The canonical recording: round trip, laziness, metadata schema, safe output."""

import json

import h5py
import numpy as np
import pytest

import pipeline
from pipeline import ChannelInfo, Recording
from pipeline._output import atomic_dir, atomic_file
from pipeline.errors import ChannelError, FormatError, OutputExistsError


def _rec(n=1000, fs=204800.0):
    t = np.arange(n) / fs
    chans = {f"P{i}": 1e6 * np.sin(2 * np.pi * 42.5 * t + i) for i in range(1, 5)}
    chans["accel"] = np.cos(t)
    info = [ChannelInfo(f"P{i}", "Pa", "bar", f"p{i} [bar]") for i in range(1, 5)]
    info.append(ChannelInfo("accel", "m/s^2", "m/s^2", "accel"))
    return Recording(chans, fs, info, header={"project": "rig 3", "oil temperature": "45 degC"},
                     provenance={"source_file": "x.txt"}, events={"strikes": [10, 500]})


def test_round_trip_preserves_values_and_metadata(tmp_path):
    rec = _rec()
    rec.add_history("test", {"a": 1})
    path = rec.write(tmp_path / "r.h5")
    back = pipeline.read(path)
    assert back.channel_names == rec.channel_names
    assert back.fs == rec.fs and back.n_samples == rec.n_samples
    for name in rec.channel_names:
        np.testing.assert_array_equal(back[name], rec[name])
    assert back.info["P2"].original_unit == "bar" and back.info["P2"].source_name == "p2 [bar]"
    assert back.header == rec.header
    assert back.history[-1]["function"] == "test"
    np.testing.assert_array_equal(back.events["strikes"], [10, 500])
    back.close()


def test_channels_are_read_lazily_by_slice(tmp_path):
    path = _rec(n=200_000).write(tmp_path / "r.h5")
    with pipeline.read(path) as rec:
        assert isinstance(rec._data["P1"], h5py.Dataset)
        np.testing.assert_array_equal(rec.get("P1", 1000, 1010), _rec(n=200_000)["P1"][1000:1010])
        with h5py.File(path, "r") as h5:
            assert h5["channels/P1"].chunks is not None


def test_metadata_is_schema_valid_json(tmp_path):
    path = _rec().write(tmp_path / "r.h5")
    with h5py.File(path, "r") as h5:
        meta = json.loads(h5.attrs["metadata"])
    assert meta["format"] == "drillproc-recording" and meta["sample_rate_hz"] == 204800.0
    assert [c["name"] for c in meta["channels"]][:4] == ["P1", "P2", "P3", "P4"]


def test_file_says_its_units_and_origin_without_the_metadata(tmp_path):
    # /events/strikes had no attributes, and the synthetic flag lived only inside the metadata JSON
    # (session 25's output audit): an HDF viewer shows both now, copies of what the metadata says
    rec = _rec()
    rec.synthetic = True
    path = rec.write(tmp_path / "r.h5")
    with h5py.File(path, "r") as h5:
        meta = json.loads(h5.attrs["metadata"])
        assert bool(h5.attrs["synthetic"]) is meta["synthetic"] is True
        assert float(h5.attrs["sample_rate_hz"]) == meta["sample_rate_hz"] == 204800.0
        assert h5["events/strikes"].attrs["unit"] == "sample"
        assert "sample_rate_hz" in h5["events/strikes"].attrs["description"]
    with h5py.File(_rec().write(tmp_path / "m.h5"), "r") as h5:
        assert bool(h5.attrs["synthetic"]) is False


def test_damaged_metadata_is_refused(tmp_path):
    path = _rec().write(tmp_path / "r.h5")
    with h5py.File(path, "r+") as h5:
        meta = json.loads(h5.attrs["metadata"])
        meta["sample_rate_hz"] = -1
        h5.attrs["metadata"] = json.dumps(meta)
    with pytest.raises(FormatError, match="sample_rate_hz"):
        pipeline.read(path)


def test_missing_channel_dataset_is_named(tmp_path):
    path = _rec().write(tmp_path / "r.h5")
    with h5py.File(path, "r+") as h5:
        del h5["channels/P2"]
    with pytest.raises(FormatError, match=r"channel 'P2' .* /channels/P2 is missing"):
        pipeline.read(path)


def test_refuses_overwrite_without_force(tmp_path):
    path = _rec().write(tmp_path / "r.h5")
    before = path.read_bytes()
    with pytest.raises(OutputExistsError, match=r"pass force=True to overwrite it\.$"):    # Recording.write's argument
        _rec(n=10).write(path)
    assert path.read_bytes() == before
    _rec(n=10).write(path, force=True)
    with pipeline.read(path) as rec:
        assert rec.n_samples == 10


def test_failed_write_leaves_nothing(tmp_path):
    target = tmp_path / "out.bin"
    with pytest.raises(RuntimeError):
        with atomic_file(target) as tmp:
            tmp.write_bytes(b"half")
            raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(RuntimeError):
        with atomic_dir(tmp_path / "dir") as tmp:
            (tmp / "a.txt").write_text("x")
            raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []


def test_missing_channel_names_those_present():
    rec = Recording({"P1": np.zeros(3), "P3": np.zeros(3)}, 1000.0)
    with pytest.raises(ChannelError, match=r"P2, P4 missing; channels present: P1, P3"):
        rec.require()
    with pytest.raises(ChannelError, match="No channel 'P9'"):
        rec.get("P9")


def test_channels_must_have_equal_length():
    with pytest.raises(ChannelError, match="differ in length"):
        Recording({"P1": np.zeros(3), "P2": np.zeros(4)}, 1000.0)


def test_outputs_get_ordinary_permissions(tmp_path):
    import os
    import stat

    mask = os.umask(0o022)
    try:
        path = _rec().write(tmp_path / "r.h5")
        with atomic_dir(tmp_path / "d") as tmp:
            (tmp / "a").write_text("x")
    finally:
        os.umask(mask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644
    assert stat.S_IMODE((tmp_path / "d").stat().st_mode) == 0o755


def test_numpy_booleans_in_history_options_are_json_booleans(tmp_path):
    """np.bool_ (a numpy comparison's result) was written into the history as the text "True"."""
    rec = Recording({"P1": np.zeros(10), "P2": np.zeros(10)}, fs=1000.0)
    rec.add_history("test", {"flag": np.bool_(True), "flags": np.array([True, False]), "n": np.int64(3)})
    out = rec.write(tmp_path / "b.h5")
    with pipeline.read(out) as back:
        entry = back.history[-1]
    assert entry["options"] == {"flag": True, "flags": [True, False], "n": 3}
    assert entry["options"]["flag"] is True
