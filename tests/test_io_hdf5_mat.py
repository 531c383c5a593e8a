"""HDF5 exports (per-channel and matrix layouts) and Testlab MATLAB exports."""

import h5py
import numpy as np
import pytest
from scipy.io import savemat

from pipeline import read
from pipeline.errors import DataError, DrillprocWarning, FormatError, UnitError
from pipeline.io import detect_format, writers

from io_samples import FS, make_recording


@pytest.mark.parametrize("attr,where", [("sample_rate", "group"), ("sampling_frequency", "dataset"),
                                        ("fs", "root"), ("increment", "group"), ("dt", "dataset")])
def test_h5_rate_attributes(tmp_path, attr, where):
    p = tmp_path / "a.h5"
    with h5py.File(p, "w") as h5:
        g = h5.create_group("data")
        for i in range(1, 3):
            ds = g.create_dataset(f"P{i}", data=np.arange(10.0) + i)
            ds.attrs["unit"] = "MPa"
        value = 1 / FS if attr in ("increment", "dt") else FS
        {"group": g, "root": h5, "dataset": g["P1"]}[where].attrs[attr] = value
        h5.attrs["project"] = "rig A"
    assert detect_format(p) == "hdf5-export"
    rec = read(p)
    assert rec.fs == FS
    np.testing.assert_allclose(rec["P2"], (np.arange(10.0) + 2) * 1e6)
    assert rec.header["project"] == "rig A"


def test_h5_matrix_channels_by_rows_with_string_attrs(tmp_path):
    p = tmp_path / "m.h5"
    data = np.vstack([np.arange(8.0), 2 * np.arange(8.0) + 1])
    with h5py.File(p, "w") as h5:
        ds = h5.create_dataset("signals", data=data)   # channels x samples
        ds.attrs["channel_names"] = "p_front, p_rear"
        ds.attrs["units"] = "bar, bar"
        ds.attrs["sampling_rate"] = "102400 Hz"
    rec = read(p)
    assert rec.fs == 102400.0 and rec.channel_names == ["P1", "P2"]
    np.testing.assert_allclose(rec["P2"], data[1] * 1e5)


def test_h5_time_dataset_gives_and_checks_the_rate(tmp_path):
    rec0 = make_recording(n=300, extra=False)
    p = writers.write_h5_export(rec0, tmp_path / "t.h5", rate_attr=None, time_dataset=True)
    assert read(p).fs == FS
    with h5py.File(p, "a") as h5:
        h5["measurement"].attrs["sample_rate"] = 100000.0
    with pytest.raises(DataError, match=r"attribute 'sample_rate' = 100000.0 on /measurement gives 100000 Hz but "
                                        r"time dataset /measurement/time gives 204800 Hz"):
        read(p)


def test_h5_channels_of_different_length(tmp_path):
    p = tmp_path / "bad.h5"
    with h5py.File(p, "w") as h5:
        h5["a"] = np.zeros(10)
        h5["b"] = np.zeros(12)
    with pytest.raises(FormatError, match="differ in length"):
        read(p, fs=1000)


def _h5(path, **datasets):
    """An HDF5 export at ``path`` of ``datasets`` (name -> array) at 1 kHz (root attribute)."""
    with h5py.File(path, "w") as h5:
        h5.attrs["sample_rate"] = 1000.0
        for name, data in datasets.items():
            h5.create_dataset(name, data=data)
    return path


@pytest.mark.parametrize("shape", ["column", "row", "mixed"])
def test_h5_channel_datasets_of_one_column_or_row_are_channels(tmp_path, shape):
    """(N, 1) and (1, N) datasets were no channels ("no channel datasets (only /P1, /P2)", no reason), and
    beside a 1-D P2 a (N, 1) P1 was left out without a word (session 25's audit); squeezed as in .mat files."""
    p1, p2 = np.arange(50.0) + 1, 2 * np.arange(50.0) + 3
    p1_ds = {"column": p1[:, None], "row": p1[None, :], "mixed": p1[:, None]}[shape]
    p2_ds = {"column": p2[:, None], "row": p2[None, :], "mixed": p2}[shape]
    p = _h5(tmp_path / "c.h5", P1=p1_ds, P2=p2_ds, time=(np.arange(50) / 1000.0)[:, None])
    with h5py.File(p, "a") as h5:
        h5["time"].attrs["unit"] = "s"
        for name in ("P1", "P2"):
            h5[name].attrs["unit"] = "bar"
    rec = read(p)
    assert rec.channel_names == ["P1", "P2"] and rec.n_samples == 50 and rec.fs == 1000.0
    np.testing.assert_allclose(rec["P1"], p1 * 1e5)
    np.testing.assert_allclose(rec["P2"], p2 * 1e5)


@pytest.mark.parametrize("data, what", [(np.ones(50) * (1 + 2j), r"holds complex numbers \(complex128\)"),
                                        (np.arange(50) % 2 == 0, r"holds true/false values \(bool\)"),
                                        (np.array([b"x"] * 50), r"holds text \(\|S1\)")])
def test_h5_datasets_that_cannot_be_channels_are_named(tmp_path, data, what):
    """A complex, boolean or text P1 was left out without a word, and --channel P1=P1 said "no column 'P1'"
    (session 25's audit)."""
    from pipeline.errors import ChannelError

    p = _h5(tmp_path / "x.h5", P1=data, P2=np.arange(50.0) + 1)
    with h5py.File(p, "a") as h5:
        h5["P2"].attrs["unit"] = "bar"
    with pytest.warns(DrillprocWarning, match=r"x\.h5: not read: dataset /P1 " + what + r"\. A channel is a dataset "
                                              r"of real numbers along one axis: export the signal so to read it\.$"):
        rec = read(p)
    assert rec.channel_names == ["P2"]
    with pytest.raises(ChannelError, match=r"channel_map=\{'P1': 'P1'\}: in .*x\.h5, dataset /P1 " + what + r", and a "
                                           r"channel is a dataset of real numbers along one axis: export it so, or "
                                           r"map another column; columns there: 'P2'\.$"):
        read(p, channel_map={"P1": "P1"})
    alone = _h5(tmp_path / "alone.h5", P1=data, time=np.arange(50) / 1000.0)
    with pytest.raises(FormatError, match=r"alone\.h5: no channel datasets: dataset /time is the time axis; "
                                          r"dataset /P1 " + what + r"\. A channel is a dataset of two or more real "
                                          r"numbers along one axis: export the signals so\.$"):
        read(alone)
    only = _h5(tmp_path / "only.h5", P1=data)
    with pytest.raises(FormatError, match=r"only\.h5' is an HDF5 file but holds neither a drillproc recording nor "
                                          r"numeric datasets of an export: dataset /P1 " + what):
        read(only)
    with pytest.raises(FormatError, match=r"only\.h5' is not an HDF5 export with numeric datasets: dataset /P1 "
                                          + what):
        read(only, format="hdf5-export")


def test_h5_channel_asked_for_on_the_command_line_names_why_it_cannot_be_read(tmp_path):
    from io_samples import one_line_error, run

    p = _h5(tmp_path / "x.h5", P1=np.ones(50) * 1j, P2=np.arange(50.0) + 1)
    line = one_line_error(run("ingest", p, "-o", tmp_path / "o.h5", "--channel", "P1=P1", "--unit", "P2=bar"))
    assert "--channel P1=P1: in " in line and "dataset /P1 holds complex numbers (complex128)" in line
    assert not (tmp_path / "o.h5").exists()


def test_h5_without_rate(tmp_path):
    p = tmp_path / "norate.h5"
    with h5py.File(p, "w") as h5:
        h5["P1"] = np.zeros(10)
        h5["P1"].attrs["unit"] = "bar"
    with pytest.raises(DataError, match="no sample rate found.*fs=, e.g. fs=204800"):
        read(p)


@pytest.mark.parametrize("value,shown", [(0, "0"), (-1, "-1"), ("fast", "'fast'"), (0.0, "0")])
def test_h5_invalid_rate_attribute_is_named(tmp_path, value, shown):
    # was "no sample rate found (no rate in the header or attributes and no time column)"
    p = tmp_path / "bad_rate.h5"
    with h5py.File(p, "w") as h5:
        h5["P1"] = np.zeros(10)
        h5["P1"].attrs["unit"] = "bar"
        h5.attrs["fs"] = value
    with pytest.raises(DataError, match=rf"the sample rate is invalid: attribute 'fs' = {shown} on the root group is "
                                        r"not a positive number of Hz, and there is no time column.*fs=, e.g. fs=204800"):
        read(p)
    assert read(p, fs=FS).fs == FS


def test_h5_time_dataset_with_an_unknown_unit_is_named(tmp_path):
    # was "no sample rate found (... no time column)", the time dataset kept as a channel
    p = tmp_path / "t.h5"
    with h5py.File(p, "w") as h5:
        h5["time"] = np.arange(10) / FS
        h5["time"].attrs["unit"] = "fortnight"
        h5["P1"] = np.zeros(10)
        h5["P1"].attrs["unit"] = "bar"
    with pytest.raises(UnitError, match=r"dataset /time is named as the time axis but has the unit 'fortnight', "
                                        r"which is not a time unit \(known: s, ms"):
        read(p)
    m = tmp_path / "m.h5"
    with h5py.File(m, "w") as h5:
        ds = h5.create_dataset("signals", data=np.column_stack([np.arange(10) / FS, np.zeros(10)]))
        ds.attrs["channel_names"] = "Time, P1"
        ds.attrs["units"] = "fortnight, bar"
    with pytest.raises(UnitError, match=r"channel 'Time' of dataset /signals is named as the time axis but has the "
                                        r"unit 'fortnight'"):
        read(m)


def _testlab_struct(values, names, unit, inc=1 / FS, quantity_style="terms"):
    cell = np.empty(len(names), dtype=object)
    cell[:] = names
    q = {"label": "Pressure", "quantity_terms": {"unit": {"label": unit}}} if quantity_style == "terms" \
        else {"label": unit}
    return {"x_values": {"start_value": 0.0, "increment": inc, "number_of_values": values.shape[0]},
            "y_values": {"values": values, "quantity": q},
            "function_record": {"name": cell if len(names) > 1 else names[0], "type": "Time"}}


def test_mat_grouped_signal_struct(tmp_path):
    values = np.column_stack([np.arange(6.0), np.arange(6.0) * 2])
    p = tmp_path / "s.mat"
    savemat(p, {"Signal": _testlab_struct(values, ["Point1", "p rear"], "bar", inc=4.88281e-06),
                "File_Header": {"Project": "rig A", "Date": "2024-03-01 10:00:00"}})
    assert detect_format(p) == "mat"
    rec = read(p)
    assert rec.fs == FS and rec.provenance["sample_rate"]["snapped_from_hz"] == pytest.approx(1 / 4.88281e-06)
    assert rec.channel_names == ["P2", "Point1"]
    np.testing.assert_allclose(rec["P2"], values[:, 1] * 1e5)
    assert rec.info["Point1"].unit == "Pa"   # a pressure unit converts on any channel
    assert rec.header["Project"] == "rig A" and rec.start_time == "2024-03-01T10:00:00"


def test_mat_unit_in_quantity_label_and_several_structs(tmp_path):
    p = tmp_path / "two.mat"
    savemat(p, {"Signal_0": _testlab_struct(np.arange(5.0), ["P1"], "MPa", quantity_style="label"),
                "Signal_1": _testlab_struct(np.arange(5.0) + 1, ["P2"], "MPa", quantity_style="label")})
    rec = read(p)
    np.testing.assert_allclose(rec["P2"], (np.arange(5.0) + 1) * 1e6)


def test_mat_v73_without_a_signal_struct_names_what_it_holds(tmp_path):
    # was refused outright ("MATLAB v7.3 file (HDF5-based) ... Re-export"); v7.3 is read now
    p = tmp_path / "v73.mat"
    with h5py.File(p, "w", userblock_size=512) as h5:
        h5["Signal"] = np.zeros(4)
        h5["Signal"].attrs["MATLAB_class"] = np.bytes_("double")
    with open(p, "r+b") as fh:
        fh.write(b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan  1 00:00:00 2024 HDF5 schema 1.00 .")
    assert detect_format(p) == "mat"
    with pytest.raises(FormatError, match=r"no Testlab signal struct .* the file holds Signal\. Export a time"):
        read(p)


def test_mat_v5_garbled_increment_is_named(tmp_path):
    # was "a Testlab signal struct has a malformed field (ValueError: could not convert string to float: 'abc')"
    p = tmp_path / "inc.mat"
    savemat(p, {"Signal": _testlab_struct(np.arange(5.0), ["P1"], "bar", inc="abc")})
    with pytest.raises(FormatError, match=r"Signal.x_values.increment is 'abc', not a number"):
        read(p)


def test_mat_without_signal_struct(tmp_path):
    p = tmp_path / "x.mat"
    savemat(p, {"a": np.arange(3.0)})
    with pytest.raises(FormatError, match=r"no Testlab signal struct .* the file holds a"):
        read(p)


def test_mat_invalid_increment_is_named(tmp_path):
    p = tmp_path / "inc0.mat"
    savemat(p, {"Signal": _testlab_struct(np.arange(5.0), ["P1"], "bar", inc=0.0)})
    with pytest.raises(DataError, match=r"Signal.x_values.increment \(0\) is not a positive time increment"):
        read(p)


def test_mat_missing_increment_is_named(tmp_path):
    """It said only 'no sample rate found (no rate in the header or attributes and no time column)'."""
    p = tmp_path / "noinc.mat"
    struct = _testlab_struct(np.arange(5.0), ["P1"], "bar")
    del struct["x_values"]["increment"]
    savemat(p, {"Signal": struct})
    with pytest.raises(DataError, match=r"Signal\.x_values\.increment, the sample interval, is missing.*fs=, e.g. fs=204800"):
        read(p)
    assert read(p, fs=FS).fs == FS          # given with --fs, the file reads


@pytest.mark.parametrize("code, shown", [(4, "4 (frequency response function)"), (2, "2 (auto spectrum)"),
                                         (0, "0 (general or unknown)"), (40, "40 (not in the UFF 58 table)")])
def test_mat_numeric_function_type_other_than_time_is_named(tmp_path, code, shown):
    """It said "Signal is a '4' function" (and "a '[4 4]' function" for a grouped struct)."""
    p = tmp_path / "frf.mat"
    struct = _testlab_struct(np.column_stack([np.arange(5.0)] * 2), ["P1", "P2"], "bar")
    struct["function_record"]["type"] = np.array([[code, code]], dtype=float)
    savemat(p, {"Signal": struct})
    with pytest.raises(FormatError) as info:
        read(p)
    assert str(info.value) == (f"{p}: Signal.function_record.type is {shown} for channels 'P1', 'P2': not a time "
                               "history. drillproc reads time histories (function type 1, time response): export "
                               "the time data from Testlab.")


def test_mat_numeric_function_types_differing_by_channel_are_each_named(tmp_path):
    p = tmp_path / "mixed.mat"
    struct = _testlab_struct(np.column_stack([np.arange(5.0)] * 3), ["P1", "P2", "F"], "bar")
    struct["function_record"]["type"] = np.array([[1, 9, 4]], dtype=float)
    savemat(p, {"Signal": struct})
    with pytest.raises(FormatError, match=r"Signal.function_record.type is 9 \(power spectral density\) for channel "
                                          r"'P2'; 4 \(frequency response function\) for channel 'F': not a time "
                                          r"history\."):
        read(p)


def test_mat_numeric_function_type_1_is_a_time_response(tmp_path):
    """It was refused as "Signal is a '1' function, not a time signal"."""
    p = tmp_path / "t.mat"
    struct = _testlab_struct(np.arange(5.0), ["P1"], "bar")
    struct["function_record"]["type"] = 1.0
    savemat(p, {"Signal": struct})
    rec = read(p)
    assert rec.fs == FS and rec.channel_names == ["P1"]
    np.testing.assert_allclose(rec["P1"], np.arange(5.0) * 1e5)


@pytest.mark.parametrize("start", [float("nan"), float("inf"), float("-inf")])
def test_mat_non_finite_start_value_is_refused(tmp_path, start):
    """A NaN start_value was accepted (and written as NaN into the recording's provenance)."""
    p = tmp_path / "start.mat"
    struct = _testlab_struct(np.column_stack([np.arange(5.0)] * 2), ["P1", "P2"], "bar")
    struct["x_values"]["start_value"] = start
    savemat(p, {"Signal": struct})
    with pytest.raises(FormatError) as info:
        read(p)
    assert str(info.value) == (f"{p}: Signal.x_values.start_value (channels 'P1', 'P2'), the time of the first "
                               f"sample, is {start}: the file is corrupted. Re-export the signals from Testlab.")


@pytest.mark.parametrize("inc", [float("nan"), float("inf")])
def test_mat_non_finite_increment_is_named(tmp_path, inc):
    p = tmp_path / "inc.mat"
    savemat(p, {"Signal": _testlab_struct(np.arange(5.0), ["P1"], "bar", inc=inc)})
    with pytest.raises(DataError, match=rf"the sample rate is invalid: Signal.x_values.increment \({inc}\) is not a "
                                        r"positive time increment \(s\), and there is no time column"):
        read(p)


@pytest.mark.parametrize("offset_samples, refused", [(0.0, False), (0.3, False), (0.7, True), (2000.0, True)])
def test_mat_signals_that_do_not_start_together_are_refused(tmp_path, offset_samples, refused):
    # two signals read side by side must be simultaneous: a P2 starting later pairs P1 with another instant
    p = tmp_path / "starts.mat"
    first = _testlab_struct(np.arange(6.0)[:, None], ["P1"], "bar")
    second = _testlab_struct(np.arange(6.0)[:, None] * 2, ["P2"], "bar")
    first["x_values"]["start_value"] = 1.5
    second["x_values"]["start_value"] = 1.5 + offset_samples / FS
    savemat(p, {"Signal_1": first, "Signal_2": second})
    if not refused:
        rec = read(p)
        assert rec.channel_names == ["P1", "P2"]
        assert rec.provenance["reader"]["x_start_value_s"] == pytest.approx(1.5)
        return
    with pytest.raises(FormatError) as info:
        read(p)
    assert str(info.value) == (
        f"{p}: the channels do not start at one time: Signal_1 ('P1') at 1.5 s, Signal_2 ('P2') at "
        f"{1.5 + offset_samples / FS:.9g} s ({offset_samples / FS:.6g} s apart, more than half a sample), so their "
        "samples are not simultaneous. Export all channels over one time range.")


def test_a_truncated_v5_mat_file_says_so(tmp_path):
    # "not a readable MATLAB file (could not read bytes)" did not say what was wrong (audit)
    p = tmp_path / "full.mat"
    savemat(p, {"Signal": _testlab_struct(np.column_stack([np.arange(4000.0)] * 2), ["P1", "P2"], "bar")})
    cut = tmp_path / "cut.mat"
    cut.write_bytes(p.read_bytes()[: p.stat().st_size // 2])
    with pytest.raises(FormatError, match=r"cut\.mat: not a readable MATLAB file \(.*\): it is damaged or "
                                          r"truncated, or not a MAT-file\. Copy or export it again\.$"):
        read(cut)


@pytest.mark.parametrize("attr, value, unit, ok", [("sample_rate", 204.8, "kHz", True), ("fs", 0.2048, "MHz", True),
                                                  ("dt", 4.8828125, "us", True), ("sample_rate", 204.8, "m", False)])
def test_h5_rate_attribute_with_its_unit(tmp_path, attr, value, unit, ok):
    """'sample_rate' = 204.8 with 'sample_rate_unit' = 'kHz' was read as 204.8 Hz, without a word (session 19's
    ingest review); the companion unit attribute now scales it, and one that is no unit is named."""
    p = tmp_path / "a.h5"
    with h5py.File(p, "w") as h5:
        for i in range(1, 3):
            h5.create_dataset(f"P{i}", data=np.arange(10.0) + i).attrs["unit"] = "MPa"
        h5.attrs[attr] = value
        h5.attrs[f"{attr}_unit"] = unit
    if ok:
        assert read(p).fs == pytest.approx(204800.0, rel=1e-9)
        return
    with pytest.raises(DataError, match=rf"attribute '{attr}' = {value} on the root group has the unit 'm', which is "
                                        r"no frequency unit"):
        read(p)


def test_a_header_rate_below_1_khz_is_warned_of(tmp_path):
    """'Sampling frequency 204.800 Hz' (kHz written as Hz) gave a 1200 s recording at 204.8 Hz silently."""
    p = tmp_path / "r.txt"
    rows = ["Sampling frequency\t204.800 Hz", "P1 [bar]\tP2 [bar]"] + [f"{100 + i % 7}\t{50 + i % 5}" for i in range(300)]
    p.write_text("\n".join(rows) + "\n", encoding="utf-8")
    with pytest.warns(DrillprocWarning, match=r"header 'Sampling frequency' \(204\.800 Hz\) gives 204\.8 Hz, below "
                                              r"1 kHz.*give it with fs=\.$"):
        assert read(p).fs == pytest.approx(204.8)
