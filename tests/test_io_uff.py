"""UFF dataset 58: the real third-party files from pyuff's test data, our own writer, damaged files."""

from pathlib import Path

import numpy as np
import pytest

from pipeline import read
from pipeline.errors import DataError, DrillprocWarning, FormatError
from pipeline.ingest import ingest
from pipeline.io import detect_format, uff, writers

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
    with pytest.warns(DrillprocWarning, match=r"gives 100 Hz, below 1 kHz"):      # a vibration record, not a drill's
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


def test_a_cut_dataset_is_named_in_the_file_s_utf8_as_pyuff_reads_it(tmp_path):
    """'1x : m/s²' (UTF-8) was named '1x : m/sÂ²' (decoded as latin-1) in the truncation error, while the intact
    file's channel reads 'm/s²' (session 25's audit)."""
    path, whole = _five_channel_uff(tmp_path, n=200)
    lines = whole.split("\n")
    lines[2] = "1x : m/s²".ljust(80)                           # ID line 1 of P1
    lines[7] = lines[7].replace(" P1 ", "    ", 1)               # no response entity name: ID line 1 names it
    path.write_bytes("\n".join(lines).encode("utf-8")[:1200])
    with pytest.raises(DataError, match=r"ends inside dataset 1 \(type 58, function '1x : m/s²', 200 values declared, "
                                        r"from line 1\)"):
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


# --- streamed data: bit-identical to pyuff -----------------------------------------------------------------
def _pyuff_channels(path):
    """(values (n, k), x of the first function, [ordinate units]) of the time histories, as pyuff reads them."""
    import pyuff

    f = pyuff.UFF(str(path))
    sets = f.read_sets([i for i, t in enumerate(np.atleast_1d(f.get_set_types())) if int(t) == 58])
    sets = [sets] if isinstance(sets, dict) else sets
    sets = [s for s in sets if s["func_type"] == 1 or s["abscissa_axis_units_lab"].strip().lower() == "s"]
    return (np.column_stack([s["data"] for s in sets]), np.asarray(sets[0]["x"]),
            [s["ordinate_axis_units_lab"] for s in sets])


def _streamed(path):
    """The Source's blocks joined: (values, time or None, source); fails unless the data were streamed."""
    src = uff.open_source(path)
    assert src.notes["data"] == "streamed"
    blocks = list(src.blocks())
    values = np.concatenate([b.values for b in blocks])
    time = np.concatenate([b.time for b in blocks]) if src.has_time else None
    return values, time, src, len(blocks)


def _assert_same_as_pyuff(path, monkeypatch=None):
    values, time, src, _ = _streamed(path)
    expected, x, units = _pyuff_channels(path)
    assert values.dtype == np.float64 and values.shape == expected.shape
    assert np.array_equal(values, expected)
    if time is not None:
        assert np.array_equal(time, x)
    assert [c.unit for c in src.columns] == [u or None for u in units]
    # names, units and rates as the whole-file pyuff path gives them
    old = uff._pyuff_source(Path(path), uff._load_sets(path))
    assert [(c.label, c.name, c.unit) for c in src.columns] == [(c.label, c.name, c.unit) for c in old.columns]
    assert src.rates == old.rates and src.header == old.header and src.has_time == old.has_time
    assert src.start_time == old.start_time and src.synthetic == old.synthetic
    return values, src


THIRD_PARTY_TIME = ["Sample_UFF58_ascii.uff", "Sample_UFF58b_bin.uff", "MPSTD_Set001_2024_10_08_10_27_07.uff",
                    "binary8byte.uff", "time-history-not-all-columns-filled.uff"]


@third_party
@pytest.mark.parametrize("name", THIRD_PARTY_TIME)
def test_third_party_files_stream_bit_identical_to_pyuff(name, monkeypatch):
    monkeypatch.setattr(uff, "BLOCK", 5000)
    monkeypatch.setattr(uff, "CHUNK_BYTES", 7000)
    _assert_same_as_pyuff(THIRD_PARTY / name)


@third_party
@pytest.mark.parametrize("scan", [97, 4096, 1 << 22])
def test_delimiters_found_in_pieces_as_pyuff_finds_them(scan, monkeypatch):
    import pyuff

    monkeypatch.setattr(uff, "SCAN_BYTES", scan)
    for path in sorted(THIRD_PARTY.glob("*.uff")):
        blocks = pyuff.UFF(str(path))._block_ind
        marks = uff._delimiters(path)
        assert marks == [int(v) for a, b in blocks for v in (a, b + 1)], path.name


@pytest.mark.parametrize("binary", [False, True])
def test_our_multichannel_files_stream_in_several_blocks(tmp_path, monkeypatch, binary):
    rec = make_recording(n=5003)
    path = writers.write_uff58(rec, tmp_path / "r.uff", binary=binary)
    monkeypatch.setattr(uff, "BLOCK", 1000)
    monkeypatch.setattr(uff, "CHUNK_BYTES", 3000)     # ASCII: ~37 lines per piece, pieces end mid-block
    values, src = _assert_same_as_pyuff(path)
    assert values.shape == (5003, 5) and _streamed(path)[3] == 6
    assert [c.name for c in src.columns] == ["P1", "P2", "P3", "P4", "flow"]
    # the whole recording (names, units, rate, values) equals the one read whole by pyuff
    streamed = read(path)
    monkeypatch.setattr(uff, "_plan", lambda path, marks: None)
    whole = read(path)
    assert streamed.provenance["reader"]["data"] == "streamed"
    assert whole.provenance["reader"]["data"] == "pyuff (whole file)"
    assert streamed.channel_names == whole.channel_names and streamed.fs == whole.fs
    for nm in whole.channel_names:
        assert np.array_equal(streamed[nm], whole[nm])
        assert streamed.info[nm] == whole.info[nm]


@pytest.mark.parametrize("binary", [False, True])
def test_the_streaming_path_does_not_load_the_file_with_pyuff(tmp_path, monkeypatch, binary):
    import pyuff

    path = writers.write_uff58(make_recording(n=700), tmp_path / "r.uff", binary=binary)
    expected = read(path)

    def refuse(*args, **kwargs):
        raise AssertionError("pyuff read the whole file")

    monkeypatch.setattr(pyuff, "UFF", refuse)
    monkeypatch.setattr(uff, "_load_sets", refuse)
    rec = read(path)
    assert rec.channel_names == expected.channel_names
    assert all(np.array_equal(rec[n], expected[n]) for n in rec.channel_names)


# hand-written files for the layouts our writer does not produce
def _header(name, ord_type, n, spacing, inc, binary_bytes=None):
    first = "%6i%74s" % (58, " ") if binary_bytes is None else \
        "%6ib%6i%6i%12i%12i%6i%6i%12i%12i" % (58, binary_bytes[0], 2, 11, binary_bytes[1], 0, 0, 0, 0)
    return ["    -1", first, f"{name} test", "NONE", "18-Apr-16 13:49:58", "NONE", "NONE",
            "%5i%10i%5i%10i %10s%10i%4i %10s%10i%4i" % (1, 0, 0, 0, name, 1, 1, "NONE", 0, 0),
            "%10i%10i%10i%13.5e%13.5e%13.5e" % (ord_type, n, spacing, 0.0, inc if spacing else 0.0, 0.0),
            "%10i%5i%5i%5i %-20s %-20s" % (17, 0, 0, 0, "Time", "s"),
            "%10i%5i%5i%5i %-20s %-20s" % (15, 0, 0, 0, "Pressure", "Pa"),
            "%10i%5i%5i%5i %-20s %-20s" % (0, 0, 0, 0, "NONE", "NONE"),
            "%10i%5i%5i%5i %-20s %-20s" % (0, 0, 0, 0, "NONE", "NONE")]


def _signal(n, k):
    t = np.arange(n) / 20000.0
    return t, 1.5e7 * np.sin(2 * np.pi * 42 * t + k) + np.random.default_rng(k).normal(0, 2e4, n)


def _ascii_uff(path, n, kind, channels=3, newline="\n", ragged=False):
    """``kind``: 'E13' (6 fields of 13, touching: %13.6E), 'E20' (4 of 20, touching: %20.13E),
    'E13-uneven' (x, y pairs in 6E13.5), 'pair' (2(E13.5,E20.12))."""
    lines = []
    for k in range(channels):
        t, y = _signal(n, k)
        if kind == "E13":
            fields, per, ord_type, spacing = ["%13.6E" % v for v in y], 6, 2, 1
        elif kind == "E20":
            fields, per, ord_type, spacing = ["%20.13E" % v for v in y], 4, 4, 1
        elif kind == "E13-uneven":
            fields = [f % v for a, b in zip(t, y) for f, v in (("%13.5E", a), ("%13.5E", b))]
            per, ord_type, spacing = 6, 2, 0
        else:
            fields = [f % v for a, b in zip(t, y) for f, v in (("%13.5E", a), ("%20.12E", b))]
            per, ord_type, spacing = 4, 4, 0
        lines += _header(f"C{k}", ord_type, n, spacing, 5e-5)
        data = ["".join(fields[i:i + per]) for i in range(0, len(fields), per)]
        if ragged:                                  # some lines padded with blanks (pieces of mixed widths)
            data = [ln + " " * (j % 4) if j % 7 == 3 else ln for j, ln in enumerate(data)]
        lines += data
        lines.append("    -1")
    path.write_bytes((newline.join(lines) + newline).encode())
    return path


def _binary_uff(path, n, ord_type, order, uneven=False, channels=2):
    raw = b""
    for k in range(channels):
        t, y = _signal(n, k)
        vals = np.column_stack([t, y]).ravel() if uneven else y
        data = vals.astype((">" if order == 2 else "<") + ("f4" if ord_type == 2 else "f8")).tobytes()
        head = _header(f"C{k}", ord_type, n, 0 if uneven else 1, 5e-5, binary_bytes=(order, len(data)))
        raw += ("\n".join(head) + "\n").encode() + data + b"\n    -1\n"
    path.write_bytes(raw)
    return path


@pytest.mark.parametrize("kind", ["E13", "E20", "E13-uneven", "pair"])
@pytest.mark.parametrize("newline,ragged", [("\n", False), ("\r\n", False), ("\n", True)])
def test_ascii_layouts_stream_bit_identical_to_pyuff(tmp_path, monkeypatch, kind, newline, ragged):
    path = _ascii_uff(tmp_path / "a.uff", 1001, kind, newline=newline, ragged=ragged)   # last line partly filled
    if kind == "E13":
        assert "E+07-" in path.read_text()          # values that touch (no space between them)
    monkeypatch.setattr(uff, "BLOCK", 300)
    monkeypatch.setattr(uff, "CHUNK_BYTES", 1000)
    values, src = _assert_same_as_pyuff(path)
    assert values.shape == (1001, 3) and src.has_time == (kind in ("E13-uneven", "pair"))


@pytest.mark.parametrize("ord_type", [2, 4])
@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("uneven", [False, True])
def test_binary_layouts_stream_bit_identical_to_pyuff(tmp_path, monkeypatch, ord_type, order, uneven):
    path = _binary_uff(tmp_path / "b.uff", 1001, ord_type, order, uneven)
    monkeypatch.setattr(uff, "BLOCK", 300)
    values, src = _assert_same_as_pyuff(path)
    assert values.shape == (1001, 2) and src.has_time == uneven


def test_a_complex_function_falls_back_to_pyuff_and_is_refused_as_before(tmp_path, monkeypatch):
    path = tmp_path / "c.uff"
    lines = _header("C0", 6, 3, 1, 5e-5) + ["%20.11e" * 4 % (1.0, 2.0, 3.0, 4.0), "%20.11e" * 2 % (5.0, 6.0), "    -1"]
    path.write_text("\n".join(lines) + "\n")
    assert uff._plan(path, uff._check_complete(path)) is None
    calls = []
    load = uff._load_sets
    monkeypatch.setattr(uff, "_load_sets", lambda *a, **k: calls.append(a) or load(*a, **k))
    with pytest.raises(FormatError, match=r"function 'C0 test' is complex; time histories are real"):
        read(path)
    assert calls


def test_a_damaged_value_names_its_line(tmp_path):
    path, whole = _five_channel_uff(tmp_path)
    lines = whole.split("\n")
    at = _line_of(whole, "P2") + 15                # a data line of P2 (1-based number at + 1)
    lines[at] = lines[at][:25] + "x" + lines[at][26:]
    path.write_text("\n".join(lines))
    with pytest.raises(FormatError, match=rf"sample.uff: line {at + 1} \(dataset 58 function 'P2'\): '.*x.*' is not "
                                          r"a number"):
        read(path)


def test_a_dataset_with_more_values_than_declared_is_refused(tmp_path):
    path, whole = _five_channel_uff(tmp_path)
    lines = whole.split("\n")
    p3 = _line_of(whole, "P3")
    lines[p3 + 20:p3 + 20] = lines[p3 + 20:p3 + 25]   # five data lines (20 values) twice
    path.write_text("\n".join(lines))
    with pytest.raises(DataError, match=r"dataset 58 function 'P3' declares 2000 values \(record 7\) but holds "
                                        r"2020: the file is damaged"):
        read(path)


# --- functions that are no time history; impossible abscissae ---------------------------------------------
def _function_uff(path, func_types=(1,), abscissa="s", start=0.0, inc=5e-5, spacing=1, n=12):
    """One ASCII dataset 58 per entry of ``func_types`` (channels C0, C1 ...), record 6/7/8 as given."""
    lines = []
    for k, func_type in enumerate(func_types):
        head = _header(f"C{k}", 2, n, spacing, inc)
        head[7] = "%5i" % func_type + head[7][5:]                                  # record 6, field 1
        head[8] = "%10i%10i%10i%13.5e%13.5e%13.5e" % (2, n, spacing, start, inc, 0.0)   # record 7
        head[9] = "%10i%5i%5i%5i %-20s %-20s" % ((17, 0, 0, 0, "Time", "s") if abscissa == "s" else
                                                 (18, 0, 0, 0, "Frequency", abscissa))
        values = [float(i) for i in range(n)] if spacing else [v for i in range(n) for v in (i * inc, float(i))]
        lines += head + ["".join("%13.5e" % v for v in values[i:i + 6]) for i in range(0, len(values), 6)]
        lines.append("    -1")
    path.write_text("\n".join(lines) + "\n")
    return path


def test_frequency_functions_written_by_pyuff_are_refused_naming_their_function_types(tmp_path):
    import pyuff

    f = np.linspace(0.0, 1000.0, 101)
    common = dict(binary=0, id2="NONE", id3="NONE", id4="NONE", id5="NONE", ref_ent_name="F", ref_node=9,
                  ref_dir=3, abscissa_spacing=1, abscissa_spec_data_type=18, abscissa_axis_units_lab="Hz",
                  orddenom_spec_data_type=13, orddenom_axis_units_lab="N", z_axis_spec_data_type=0,
                  z_axis_axis_units_lab="NONE", x=f)
    sets = [pyuff.prepare_58(id1="H P1/F", func_type=4, rsp_ent_name="P1", rsp_node=1, rsp_dir=1,
                             ordinate_spec_data_type=15, ordinate_axis_units_lab="Pa/N",
                             data=(1.0 + 0.5j) / (1.0 + 1j * f / 300.0), **common),
            pyuff.prepare_58(id1="H P2/F", func_type=4, rsp_ent_name="P2", rsp_node=2, rsp_dir=1,
                             ordinate_spec_data_type=15, ordinate_axis_units_lab="Pa/N",
                             data=(2.0 - 0.5j) / (1.0 + 1j * f / 300.0), **common),
            pyuff.prepare_58(id1="G P1", func_type=2, rsp_ent_name="P1 auto", rsp_node=1, rsp_dir=1,
                             ordinate_spec_data_type=15, ordinate_axis_units_lab="Pa^2",
                             data=1.0 / (1.0 + (f / 300.0) ** 2), **common)]
    path = tmp_path / "frf.uff"
    pyuff.UFF(str(path)).write_sets(sets, mode="add")
    with pytest.raises(FormatError) as info:
        read(path)
    assert str(info.value) == (
        f"{path}: no time history in this UFF file: datasets 1 (channel 'P1') and 2 (channel 'P2') are function "
        "type 4 (frequency response function); dataset 3 (channel 'P1 auto') is function type 2 (auto spectrum). "
        "drillproc reads time histories (function type 1, time response): export the time data from Testlab as "
        "UFF 58 time histories.")


@pytest.mark.parametrize("code, name", [(0, "general or unknown"), (9, "power spectral density"),
                                        (18, "mode indicator function"), (27, "order function"),
                                        (31, "not in the UFF 58 table")])
def test_the_function_type_is_named_by_number_and_name(tmp_path, code, name):
    path = _function_uff(tmp_path / "f.uff", func_types=(code,), abscissa="Hz")
    with pytest.raises(FormatError, match=rf"f\.uff: no time history in this UFF file: dataset 1 \(channel 'C0'\) "
                                          rf"is function type {code} \({name}\)\. drillproc reads time histories "
                                          r"\(function type 1, time response\): export the time data"):
        read(path)


def test_many_functions_of_one_type_are_counted_not_all_listed(tmp_path):
    path = _function_uff(tmp_path / "f.uff", func_types=(12,) * 6, abscissa="Hz")
    with pytest.raises(FormatError, match=r"datasets 1 \(channel 'C0'\), 2 \(channel 'C1'\), 3 \(channel 'C2'\) and "
                                          r"3 more are function type 12 \(spectrum\)\. "):
        read(path)


@pytest.mark.parametrize("start", [float("nan"), float("inf"), float("-inf")])
@pytest.mark.parametrize("spacing", [1, 0])
@pytest.mark.parametrize("streamed", [True, False])
def test_a_non_finite_abscissa_start_is_refused(tmp_path, monkeypatch, start, spacing, streamed):
    path = _function_uff(tmp_path / "s.uff", func_types=(1, 1), start=start, spacing=spacing)
    if not streamed:
        monkeypatch.setattr(uff, "_plan", lambda *a: None)          # the whole-file pyuff path
    with pytest.raises(FormatError, match=rf"s\.uff: dataset 1 \(channel 'C0'\): the abscissa start \(record 7, the "
                                          rf"time of the first sample\) is {start}: the file is corrupted\. Copy or "
                                          "export it again\\."):
        read(path)


@pytest.mark.parametrize("inc, shown", [(float("nan"), "nan"), (float("inf"), "inf"), (0.0, "0"), (-5e-5, "-5e-05")])
def test_an_impossible_abscissa_increment_is_named(tmp_path, inc, shown):
    path = _function_uff(tmp_path / "i.uff", func_types=(1,), inc=inc)
    with pytest.raises(DataError, match=rf"i\.uff: the sample rate is invalid: the abscissa increment \(record 7\) of "
                                        rf"dataset 1 \(channel 'C0'\) is {shown} s, not a positive time increment, "
                                        r"and there is no time column\. Fix the export or give the rate with fs=, e.g. fs=204800"):
        read(path)
    rec = read(path, fs=20000.0)                 # the rate given by hand is taken
    assert rec.fs == 20000.0 and rec.n_samples == 12


@pytest.mark.parametrize("streamed", [True, False])
def test_functions_beside_the_time_histories_are_named_not_dropped_silently(tmp_path, monkeypatch, streamed):
    # a file of two time histories and an FRF: the FRF is not read, and the engineer is told so
    times = _function_uff(tmp_path / "t.uff", func_types=(1, 1)).read_text()
    frf = _function_uff(tmp_path / "f.uff", func_types=(4,), abscissa="Hz").read_text()
    path = tmp_path / "mixed.uff"
    path.write_text(times + frf)
    if not streamed:
        monkeypatch.setattr(uff, "_plan", lambda *a: None)          # the whole-file pyuff path
    with pytest.warns(DrillprocWarning, match=r"mixed\.uff: dataset 3 \(channel 'C0'\) is function type 4 \(frequency "
                                              r"response function\): not a time history, so not read") as record:
        src = uff.open_source(path)
    assert len(record) == 1
    assert len(src.columns) == 2 and src.notes["not_read"] == [
        "dataset 3 (channel 'C0') is function type 4 (frequency response function)"]
    assert "not_read" not in uff.open_source(tmp_path / "t.uff").notes


@pytest.mark.parametrize("streamed", [True, False])
@pytest.mark.parametrize("second_start, refused", [(0.0, False), (1e-5, False), (4e-5, True), (0.5, True)])
def test_time_histories_that_do_not_start_together_are_refused(tmp_path, monkeypatch, streamed, second_start,
                                                               refused):
    # 5e-5 s increments: 1e-5 s apart is a fifth of a sample (one instant), 4e-5 s is not
    one = _function_uff(tmp_path / "a.uff", func_types=(1,), start=0.0).read_text()
    two = _function_uff(tmp_path / "b.uff", func_types=(1,), start=second_start).read_text()
    path = tmp_path / "starts.uff"
    path.write_text(one + two.replace("C0", "C1"))
    if not streamed:
        monkeypatch.setattr(uff, "_plan", lambda *a: None)          # the whole-file pyuff path
    if not refused:
        assert len(uff.open_source(path).columns) == 2
        return
    with pytest.raises(FormatError) as info:
        uff.open_source(path)
    assert str(info.value) == (
        f"{path}: the channels do not start at one time: dataset 1 (channel 'C0') at 0 s, dataset 2 (channel 'C1') "
        f"at {second_start:.9g} s ({second_start:.6g} s apart, more than half a sample), so their samples are not "
        "simultaneous. Export all channels over one time range.")


def _uneven_file(path, t_of_channel, unit="s"):
    """Two unevenly spaced functions (x, y pairs, 2(E13.5,E20.12)) with abscissae ``t_of_channel(k)``
    in ``unit`` (record 8's abscissa units label)."""
    lines = []
    for k in range(2):
        t, y = t_of_channel(k), _signal(400, k)[1]
        head = _header(f"C{k}", 4, t.size, 0, 0.0)
        head[9] = "%10i%5i%5i%5i %-20s %-20s" % (17, 0, 0, 0, "Time", unit)
        fields = [f % v for a, b in zip(t, y) for f, v in (("%13.5E", a), ("%20.12E", b))]
        lines += head + ["".join(fields[i:i + 4]) for i in range(0, len(fields), 4)] + ["    -1"]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("whole", [False, True])
def test_an_uneven_abscissa_in_ms_is_converted_to_seconds(tmp_path, monkeypatch, whole):
    """An even abscissa's increment was converted by its unit, an uneven abscissa was read as seconds
    whatever its unit: in ms, the rate came out 1000x too low."""
    if whole:                                        # the whole-file (pyuff) path
        monkeypatch.setattr(uff, "_plan", lambda *a, **k: None)
    rate = 20000.0
    path = _uneven_file(tmp_path / "ms.uff", lambda k: np.arange(400) / rate * 1e3, unit="ms")
    rec = read(path)
    assert rec.fs == pytest.approx(rate, rel=1e-9) and rec.n_samples == 400
    assert rec.duration == pytest.approx(400 / rate, rel=1e-9)


@pytest.mark.parametrize("whole", [False, True])
def test_uneven_functions_on_different_abscissae_are_refused(tmp_path, monkeypatch, whole):
    """Only the first function's abscissa was read: a second one a sample later was paired silently."""
    if whole:
        monkeypatch.setattr(uff, "_plan", lambda *a, **k: None)
    path = _uneven_file(tmp_path / "skew.uff", lambda k: (np.arange(400) + k) / 20000.0)
    with pytest.raises(FormatError, match=r"skew\.uff: dataset 58 function 'C1' has its sample 1 at abscissa "
                                          r"5e-05, 'C0' at 0: the unevenly spaced functions do not share one "
                                          r"abscissa") as err:
        read(path)
    assert "\n" not in str(err.value)


def test_a_response_entity_name_cut_to_ten_characters_gives_way_to_id_line_1(tmp_path):
    """pyuff writes a long rsp_ent_name cut to its 10-character field: 'Pressure front chamber' came out as
    'Pressure f', not mapped to P1, and --channel P1='Pressure front chamber' was refused (session 19)."""
    import pyuff

    p = tmp_path / "long.uff"
    u = pyuff.UFF(str(p))
    names = ["Pressure front chamber", "Pressure rear chamber"]
    for i, name in enumerate(names):
        y = np.linspace(1.0, 2.0, 64) * (i + 1)
        u.write_sets(pyuff.prepare_58(binary=0, id1=name, id2="test", func_type=1, rsp_node=i + 1, rsp_dir=1,
                                      ref_node=0, ref_dir=0, rsp_ent_name=name, ref_ent_name="NONE", data=y,
                                      x=np.arange(64) / 2048.0, abscissa_spacing=1, abscissa_min=0.0,
                                      abscissa_inc=1 / 2048.0, abscissa_spec_data_type=17,
                                      abscissa_axis_units_lab="s", ordinate_spec_data_type=15,
                                      ordinate_axis_units_lab="bar", orddenom_spec_data_type=0,
                                      orddenom_axis_units_lab="NONE", z_axis_spec_data_type=0,
                                      z_axis_axis_units_lab="NONE", abscissa_len_unit_exp=0,
                                      abscissa_force_unit_exp=0, abscissa_temp_unit_exp=0,
                                      ordinate_len_unit_exp=-2, ordinate_force_unit_exp=1,
                                      ordinate_temp_unit_exp=0, orddenom_len_unit_exp=0,
                                      orddenom_force_unit_exp=0, orddenom_temp_unit_exp=0, z_axis_len_unit_exp=0,
                                      z_axis_force_unit_exp=0, z_axis_temp_unit_exp=0, z_axis_value=0.0,
                                      ord_data_type=4), mode="add")
    rec = read(p)
    assert rec.channel_names == ["P1", "P2"]
    assert [rec.info[c].source_name for c in rec.channel_names] == names
