"""MATLAB v7.3 (HDF5-based) Testlab exports: same result as v5, the layout, refusals, streaming."""

import h5py
import numpy as np
import pytest

from pipeline import ChannelInfo, Recording, read
from pipeline.errors import FormatError
from pipeline.io import _mat73, detect_format, mat, writers

from io_samples import FS, make_recording

_USERBLOCK = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan  1 00:00:00 2024 HDF5 schema 1.00 ."


def _same_recording(a, b):
    assert a.channel_names == b.channel_names
    assert a.fs == b.fs and a.n_samples == b.n_samples
    assert a.info == b.info
    assert a.header == b.header and list(a.header) == list(b.header)
    assert a.start_time == b.start_time and a.synthetic == b.synthetic
    assert a.provenance["sample_rate"] == b.provenance["sample_rate"]
    for name in a.channel_names:
        assert np.array_equal(a[name], b[name]), name


@pytest.mark.parametrize("grouped", [True, False])
@pytest.mark.parametrize("unit", ["bar", "MPa", "psi"])
def test_v5_and_v73_of_the_same_signals_read_identically(tmp_path, grouped, unit):
    rec = make_recording(n=2000, extra=not grouped)
    v5 = writers.write_mat(rec, tmp_path / "a.mat", unit=unit, grouped=grouped)
    v73 = writers.write_mat(rec, tmp_path / "b.mat", unit=unit, grouped=grouped, version="7.3")
    assert detect_format(v73) == "mat"
    with read(v5) as a, read(v73) as b:
        _same_recording(a, b)
        assert b.provenance["reader"]["mat_version"] == "7.3" and a.provenance["reader"]["mat_version"] == "5"
        for name in ("P1", "P2", "P3", "P4"):
            assert b.info[name].unit == "Pa" and b.info[name].original_unit == unit
            np.testing.assert_allclose(b[name], rec[name], rtol=1e-12)   # converted back to Pa
        assert b.header["Project"] == "rig A" and b.synthetic


def test_v73_ingest_equals_v5_ingest(tmp_path):
    from pipeline.ingest import ingest

    rec = make_recording(n=3000)
    v5 = writers.write_mat(rec, tmp_path / "a.mat", grouped=False)
    v73 = writers.write_mat(rec, tmp_path / "b.mat", grouped=False, version="7.3", compression="gzip")
    with ingest(v5, tmp_path / "a.h5") as a, ingest(v73, tmp_path / "b.h5") as b:
        _same_recording(a, b)


def test_more_than_ten_signal_structs_keep_their_order(tmp_path):
    # HDF5 lists links by name (Signal_10 before Signal_2); the reader orders them as v5 does
    n = 400
    t = np.arange(n) / FS
    chans = {f"x{i}": 1e5 * (i + 1) + 1e3 * np.sin(2e3 * t * (i + 1)) for i in range(12)}
    rec = Recording(chans, FS, [ChannelInfo(k, "Pa") for k in chans], synthetic=True)
    a = read(writers.write_mat(rec, tmp_path / "a.mat", grouped=False))
    b = read(writers.write_mat(rec, tmp_path / "b.mat", grouped=False, version="7.3"))
    assert b.channel_names == a.channel_names == list(chans)
    _same_recording(a, b)


def test_the_writer_lays_the_file_out_as_matlab_does(tmp_path):
    rec = make_recording(n=700, extra=False)
    p = writers.write_mat(rec, tmp_path / "g.mat", version="7.3")
    head = p.read_bytes()[:512]
    assert head.startswith(b"MATLAB 7.3 MAT-file, Platform: ") and len(head[:116].rstrip(b" ")) <= 116
    assert head[116:124] == bytes(8) and head[124:128] == b"\x00\x02IM" and head[128:] == bytes(384)
    with h5py.File(p, "r") as h5:
        assert h5.userblock_size == 512
        sig = h5["Signal"]
        assert sig.attrs["MATLAB_class"] == b"struct"
        assert [b"".join(f).decode() for f in sig.attrs["MATLAB_fields"]] == ["x_values", "y_values",
                                                                              "function_record"]
        values = sig["y_values/values"]
        assert values.attrs["MATLAB_class"] == b"double"
        assert values.shape == (4, 700)                   # MATLAB 700x4, stored transposed
        np.testing.assert_allclose(values[1] * 1e5, rec["P2"], rtol=1e-12)
        assert sig["x_values/increment"].shape == (1, 1) and sig["x_values/increment"][0, 0] == 1 / FS
        ftype = sig["function_record/type"]
        assert ftype.dtype == np.uint16 and ftype.shape == (4, 1) and ftype.attrs["MATLAB_class"] == b"char"
        assert ftype.attrs["MATLAB_int_decode"] == 2 and bytes(ftype[:, 0].astype(np.uint8)) == b"Time"
        names = sig["function_record/name"]
        assert names.attrs["MATLAB_class"] == b"cell" and h5py.check_ref_dtype(names.dtype) is not None
        decoded = ["".join(map(chr, h5[r][:, 0])) for r in names[0]]
        assert decoded == ["P1", "P2", "P3", "P4"]
        assert all(h5[r].name.startswith("/#refs#/") for r in names[0])


def _v73(path, build):
    """A v7.3 file built by hand with h5py (independently of writers.write_mat)."""
    with h5py.File(path, "w", userblock_size=512) as h5:
        build(h5)
    with open(path, "r+b") as fh:
        fh.write(_USERBLOCK)
    return path


def _struct(parent, name):
    g = parent.create_group(name)
    g.attrs["MATLAB_class"] = np.bytes_("struct")
    return g


def _num(parent, name, value, cls="double"):
    arr = np.asarray(value, dtype={"double": "f8", "single": "f4", "int32": "i4"}[cls])
    ds = parent.create_dataset(name, data=arr.reshape(1, 1) if arr.ndim == 0 else arr.T)
    ds.attrs["MATLAB_class"] = np.bytes_(cls)
    return ds


def _char(parent, name, text):
    ds = parent.create_dataset(name, data=np.array([[ord(c)] for c in text], dtype=np.uint16))
    ds.attrs["MATLAB_class"] = np.bytes_("char")
    ds.attrs["MATLAB_int_decode"] = np.int32(2)
    return ds


def _cell_of_chars(h5, parent, name, texts):
    refs = h5.require_group("#refs#")
    out = np.empty((len(texts), 1), dtype=h5py.ref_dtype)
    for i, t in enumerate(texts):
        out[i, 0] = _char(refs, f"n{name}{i}", t).ref
    ds = parent.create_dataset(name, data=out)
    ds.attrs["MATLAB_class"] = np.bytes_("cell")
    return ds


def _signal(h5, name, values, names, unit, *, cls="double", inc=1 / FS):
    s = _struct(h5, name)
    xv = _struct(s, "x_values")
    _num(xv, "start_value", 0.0)
    _num(xv, "increment", inc)
    _num(xv, "number_of_values", values.shape[0], cls="int32")
    yv = _struct(s, "y_values")
    _num(yv, "values", values, cls=cls)
    q = _struct(yv, "quantity")
    _char(q, "label", "Pressure")
    _char(_struct(_struct(q, "quantity_terms"), "unit"), "label", unit)
    fr = _struct(s, "function_record")
    if len(names) > 1:
        _cell_of_chars(h5, fr, "name", names)
    else:
        _char(fr, "name", names[0])
    _char(fr, "type", "Time")
    return s


def test_hand_built_grouped_single_precision_file(tmp_path):
    n = 1000
    values = np.column_stack([np.full(n, 100.0), np.linspace(0, 200, n), np.full(n, 50.0)]).astype(np.float32)

    def build(h5):
        _signal(h5, "Signal", values, ["p_front", "p_rear", "Valve left"], "bar", cls="single")
        hdr = _struct(h5, "File_Header")
        _char(hdr, "Project", "rig B")
        _num(hdr, "Run", 12.0)
        e = hdr.create_dataset("Empty", data=np.array([0, 0], dtype=np.uint64))
        e.attrs["MATLAB_class"] = np.bytes_("char")
        e.attrs["MATLAB_empty"] = np.uint8(1)

    rec = read(_v73(tmp_path / "h.mat", build))
    assert rec.fs == FS and rec.n_samples == n
    assert rec.channel_names == ["P1", "P2", "P3"]
    np.testing.assert_allclose(rec["P2"], values[:, 1].astype(np.float64) * 1e5)
    assert rec.info["P3"].source_name == "Valve left" and rec.info["P3"].original_unit == "bar"
    # as loadmat gives them: a number as its str, an empty char as None
    assert rec.header == {"Project": "rig B", "Run": "12.0", "Empty": None}


def test_a_struct_array_is_refused_naming_the_field(tmp_path):
    def build(h5):
        refs = h5.create_group("#refs#")
        s = _struct(h5, "Signal")
        for field in ("x_values", "y_values", "function_record"):
            elems = np.empty((2, 1), dtype=h5py.ref_dtype)
            for i in range(2):
                elems[i, 0] = _struct(refs, f"{field}{i}").ref
            s.create_dataset(field, data=elems)     # no MATLAB_class: one reference per element

    with pytest.raises(FormatError, match=r"sa\.mat: Signal is a 1x2 struct array \(its field "
                                          r"Signal\.function_record holds one reference per element\); drillproc "
                                          r"reads .* Re-export the signals from Testlab\.") as err:
        read(_v73(tmp_path / "sa.mat", build))
    assert "\n" not in str(err.value)


def _per_signal_file(path, n=50):
    rec = make_recording(n=n, extra=False)
    return writers.write_mat(rec, path, grouped=False, version="7.3")


def _damage_field(field, how):
    def damage(h5):
        parent, name = field.rsplit("/", 1)
        del h5[field]
        if how == "text":
            _char(h5[parent], name, "abc")
        elif how == "class":
            ds = h5[parent].create_dataset(name, data=np.zeros((1, 50)))
            ds.attrs["MATLAB_class"] = np.bytes_("function_handle")
        elif how == "null-cell":
            ds = h5[parent].create_dataset(name, data=np.empty((2, 1), dtype=h5py.ref_dtype))
            ds.attrs["MATLAB_class"] = np.bytes_("cell")
    return damage


@pytest.mark.parametrize("field,how,message", [
    ("Signal_1/y_values/values", "missing", r"Signal_1\.y_values has no 'values' field"),
    ("Signal_0/x_values/increment", "text", r"Signal_0\.x_values\.increment is 'abc', not a number"),
    ("Signal_2/x_values/number_of_values", "text", r"Signal_2\.x_values\.number_of_values is 'abc', not a number"),
    ("Signal_0/y_values/values", "text", r"Signal_0\.y_values\.values holds <U3 data, not numbers"),
    ("Signal_3/y_values/values", "class", r"Signal_3\.y_values\.values has the MATLAB class 'function_handle'"),
    ("Signal_1/function_record/name", "null-cell", r"Signal_1\.function_record\.name\{1\} is a null reference"),
])
def test_a_missing_or_garbled_field_is_named(tmp_path, field, how, message):
    p = _per_signal_file(tmp_path / "d.mat")
    with h5py.File(p, "r+") as h5:
        if how == "missing":
            del h5[field]
        else:
            _damage_field(field, how)(h5)
    with pytest.raises(FormatError, match=message) as err:
        read(p)
    assert "\n" not in str(err.value) and str(p) in str(err.value)


def test_a_truncated_v73_file_is_refused(tmp_path):
    p = _per_signal_file(tmp_path / "t.mat", n=5000)
    raw = p.read_bytes()
    cut = tmp_path / "cut.mat"
    cut.write_bytes(raw[: len(raw) // 3])
    assert detect_format(cut) == "mat"
    with pytest.raises(FormatError, match=r"cut\.mat: starts like a MATLAB v7\.3 file but is not readable HDF5"):
        read(cut)


@pytest.mark.parametrize("grouped", [True, False])
def test_values_are_read_in_blocks(tmp_path, monkeypatch, grouped):
    rec = make_recording(n=5003, extra=False)
    p = writers.write_mat(rec, tmp_path / "s.mat", grouped=grouped, version="7.3")
    reads = []
    getitem = h5py.Dataset.__getitem__

    def spy(self, key, *args, **kw):
        out = getitem(self, key, *args, **kw)
        if self.name.endswith("/y_values/values"):
            reads.append((self.name, np.asarray(out).size))
        return out

    monkeypatch.setattr(h5py.Dataset, "__getitem__", spy)
    monkeypatch.setattr(mat, "BLOCK", 1000)
    src = mat.open_source(p)
    assert reads == []                                      # opening reads no sample
    assert src.notes["data"] == "streamed"
    blocks = [b.values for b in src.blocks()]
    assert [b.shape[0] for b in blocks] == [1000] * 5 + [3]
    per_read = 4 * 1000 if grouped else 1000
    datasets = 1 if grouped else 4
    assert len(reads) == 6 * datasets and max(size for _, size in reads) == per_read
    assert sum(size for _, size in reads) == 4 * 5003       # each sample read once
    monkeypatch.setattr(h5py.Dataset, "__getitem__", getitem)
    whole = np.concatenate(blocks)
    for j, name in enumerate(("P1", "P2", "P3", "P4")):
        np.testing.assert_allclose(whole[:, j] * 1e5, rec[name], rtol=1e-12)


def test_lazy_array_orientations(tmp_path):
    # MATLAB n-by-1 is HDF5 (1, n); 1-by-n is (n, 1); n-by-k is (k, n); all read as rows = samples
    data = np.arange(12.0)
    p = tmp_path / "o.h5"
    with h5py.File(p, "w") as h5:
        h5["col"] = data.reshape(1, 12)
        h5["row"] = data.reshape(12, 1)
        h5["mat"] = data.reshape(3, 4)                      # MATLAB 4x3: column j = data[4j:4j+4]
        h5["flat"] = data
        arrays = {k: _mat73.LazyArray(h5[k], k) for k in ("col", "row", "mat", "flat")}
        assert {k: a.shape for k, a in arrays.items()} == {"col": (12, 1), "row": (12, 1), "mat": (4, 3),
                                                           "flat": (12, 1)}
        for k in ("col", "row", "flat"):
            np.testing.assert_array_equal(arrays[k].read(h5, 2, 5)[:, 0], data[2:5])
        np.testing.assert_array_equal(arrays["mat"].read(h5, 1, 3), data.reshape(3, 4).T[1:3])


def _flip(path, offset, size):
    raw = bytearray(path.read_bytes())
    raw[offset:offset + size] = bytes(b ^ 0x5A for b in raw[offset:offset + size])
    path.write_bytes(bytes(raw))


def test_a_corrupted_data_chunk_is_a_one_line_error_naming_the_field(tmp_path):
    from click.testing import CliRunner

    from pipeline.cli import main

    rec = make_recording(n=3000, extra=False)
    p = writers.write_mat(rec, tmp_path / "z.mat", grouped=False, version="7.3", compression="gzip")
    with h5py.File(p, "r") as h5:
        chunk = h5["Signal_1/y_values/values"].id.get_chunk_info(0)
    _flip(p, chunk.byte_offset + 16, 64)               # deflated bytes: the filter fails on read
    with pytest.raises(FormatError, match=r"z\.mat: Signal_1\.y_values\.values \(samples 0 to 2999\) cannot be "
                                          r"read .*the MATLAB v7\.3 file is damaged .*Copy or export it again\.") as err:
        read(p)
    assert "\n" not in str(err.value)
    for args in (["info", str(p)], ["ingest", str(p), "-o", str(tmp_path / "z.h5")]):
        result = CliRunner().invoke(main, args)
        assert result.exit_code == 2, result.output
        lines = result.output.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("drillproc: error: ") and "Signal_1.y_values.values" in lines[0]
    assert not (tmp_path / "z.h5").exists()


def test_corrupted_hdf5_metadata_is_a_one_line_error(tmp_path):
    p = _per_signal_file(tmp_path / "m.mat", n=200)
    raw = p.read_bytes()
    nodes = [i for i in range(len(raw)) if raw.startswith(b"SNOD", i)]    # symbol-table nodes of the groups
    assert len(nodes) > 4
    for k, node in enumerate(nodes[1::3]):
        q = tmp_path / f"m{k}.mat"
        q.write_bytes(raw)
        _flip(q, node, 4)                                 # a bad symbol-table node signature
        with pytest.raises(FormatError, match=rf"m{k}\.mat: .*cannot be read .*the MATLAB v7\.3 file is damaged"):
            read(q)


@pytest.mark.parametrize("version", ["5", "7.3"])
@pytest.mark.parametrize("declared", [True, False])
def test_a_values_matrix_with_the_channels_in_rows_is_refused(tmp_path, version, declared):
    """A 3 x n matrix under three names is three channels stored the wrong way round, not n channels of 3 samples."""
    n = 500
    values = np.column_stack([np.full(n, 100.0), np.linspace(0, 200, n), np.full(n, 50.0)])
    names = ["p_front", "p_rear", "Valve left"]
    p = tmp_path / f"t{version}.mat"
    if version == "7.3":
        def build(h5):
            s = _signal(h5, "Signal", values.T, names, "bar")     # MATLAB 3 x n
            del s["x_values/number_of_values"]
            if declared:
                _num(s["x_values"], "number_of_values", n, cls="int32")
        _v73(p, build)
    else:
        from scipy.io import savemat

        cell = np.empty(3, dtype=object)
        cell[:] = names
        xv = {"start_value": 0.0, "increment": 1 / FS, **({"number_of_values": n} if declared else {})}
        savemat(p, {"Signal": {"x_values": xv, "y_values": {"values": values.T, "quantity": {"label": "bar"}},
                               "function_record": {"name": cell, "type": "Time"}}})
    why = r"x_values\.number_of_values \(500\) counts its columns" if declared else \
        r"function_record\.name names 3 channels, as many as its rows"
    with pytest.raises(FormatError, match=rf"t{version}\.mat: Signal\.y_values\.values is 3x500 \(rows x columns\) "
                                          rf"but {why}: it holds the channels in rows\. .*transpose it") as err:
        read(p)
    assert "\n" not in str(err.value)
    # the right way round it reads
    if version == "7.3":
        _v73(tmp_path / "ok.mat", lambda h5: _signal(h5, "Signal", values, names, "bar"))
        assert read(tmp_path / "ok.mat").n_samples == n


@pytest.mark.parametrize("damage,message", [
    ("nan_count", r"Signal\.x_values\.number_of_values is nan, not a number of samples\. Re-export"),
    ("empty_values", r"Signal\.y_values\.values is empty \(shape \(0, 0\)\): the signal holds no samples\. Re-export"),
])
def test_an_undefined_count_or_empty_values_name_the_field(tmp_path, damage, message):
    p = writers.write_mat(make_recording(n=300, extra=False), tmp_path / "e.mat", version="7.3")
    with h5py.File(p, "r+") as h5:
        if damage == "nan_count":
            h5["Signal/x_values/number_of_values"][...] = np.nan
        else:
            del h5["Signal/y_values/values"]
            ds = h5["Signal/y_values"].create_dataset("values", data=np.array([0, 0], dtype=np.uint64))
            ds.attrs["MATLAB_class"] = np.bytes_("double")
            ds.attrs["MATLAB_empty"] = np.uint8(1)
    with pytest.raises(FormatError, match=r"e\.mat: " + message) as err:
        read(p)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("field, value, message", [
    ("Signal_2/function_record/type", 6.0, r"Signal_2\.function_record\.type is 6 \(coherence\) for channel 'P3': "
                                           r"not a time history\."),
    ("Signal_1/x_values/start_value", float("nan"), r"Signal_1\.x_values\.start_value \(channel 'P2'\), the time of "
                                                     r"the first sample, is nan: the file is corrupted\."),
])
def test_a_v73_function_type_code_or_a_nan_start_is_refused_as_in_v5(tmp_path, field, value, message):
    p = _per_signal_file(tmp_path / "t.mat")
    with h5py.File(p, "r+") as h5:
        parent, name = field.rsplit("/", 1)
        del h5[field]
        _num(h5[parent], name, value)
    with pytest.raises(FormatError, match=message):
        read(p)


@pytest.mark.parametrize("where", ["top", "header"])
def test_an_empty_value_of_a_class_drillproc_does_not_read_is_no_crash(tmp_path, where):
    """An empty function_handle (MATLAB_empty = 1) beside the signals: numpy knew no dtype
    'function_handle' and read() raised a bare TypeError."""
    p = writers.write_mat(make_recording(n=300, extra=False), tmp_path / "f.mat", version="7.3")
    with h5py.File(p, "r+") as h5:
        parent = h5 if where == "top" else h5["File_Header"]
        ds = parent.create_dataset("callback", data=np.array([0, 0], dtype=np.uint64))
        ds.attrs["MATLAB_class"] = np.bytes_("function_handle")
        ds.attrs["MATLAB_empty"] = np.uint8(1)
    content = _mat73.load(p)
    value = content["callback"] if where == "top" else content["File_Header"].callback
    assert isinstance(value, _mat73.Refused) and "'function_handle'" in value.message
    if where == "top":
        rec = read(p)                               # the signals are read; the unread variable is not used
        assert rec.channel_names[:2] == ["P1", "P2"] and rec.n_samples == 300
    else:                                           # a header value is read, so it is refused, on one line
        with pytest.raises(FormatError, match=r"f\.mat: File_Header\.callback is an empty value of the MATLAB "
                                              r"class 'function_handle'") as err:
            read(p)
        assert "\n" not in str(err.value)
