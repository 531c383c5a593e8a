"""The MATLAB reader and writer against MAT-files written by MATLAB itself.

SciPy's MATLAB-written v7.3 (HDF5) file ``testhdf5_7.4_GLNX86.mat`` (MATLAB R2007a: one 1x9
double) is copied into ``tests/data/matlab`` with its licence (structs, cells and strings saved by
a current MATLAB: tests/test_io_mat_matlab73_layout.py). The
MATLAB-written v5 files of the same SciPy directory (structs, cells, strings, a 3-D array) are
used where SciPy installed them (located through ``scipy.__file__``; skipped otherwise). No file
here was written by Testlab: these check MATLAB's container layout, not Testlab's struct layout.
"""

from pathlib import Path

import h5py
import numpy as np
import pytest
import scipy
from scipy.io import loadmat, savemat

from pipeline import read
from pipeline.errors import FormatError
from pipeline.io import _mat73, detect_format, writers

from io_samples import FS, make_recording

REAL_V73 = Path(__file__).parent / "data" / "matlab" / "testhdf5_7.4_GLNX86.mat"
SCIPY_DATA = Path(scipy.__file__).parent / "io" / "matlab" / "tests" / "data"
LOADMAT = dict(squeeze_me=True, struct_as_record=False, chars_as_strings=True)   # as pipeline.io.mat loads v5


def _scipy_file(name: str) -> Path:
    p = SCIPY_DATA / name
    if not p.is_file():
        pytest.skip(f"SciPy was installed without its MATLAB test data ({p} is absent)")
    return p


def _message(exc_info, path) -> str:
    text = str(exc_info.value)
    assert "\n" not in text and str(path) in text
    return text.replace(str(path), "<file>")


# --- the MATLAB-written v7.3 file ------------------------------------------------------------

def test_the_matlab_v73_file_is_detected_and_opened_as_v73():
    # its header says "MATLAB 7.0 MAT-file ... HDF5 schema 0.05": the version word marks it, not the text
    assert REAL_V73.read_bytes()[:20] == b"MATLAB 7.0 MAT-file,"
    assert detect_format(REAL_V73) == "mat"
    assert _mat73.is_v73(REAL_V73)
    content = _mat73.load(REAL_V73)
    assert list(content) == ["testdouble"]
    np.testing.assert_array_equal(content["testdouble"], np.arange(9) * np.pi / 4)   # MATLAB's 0:pi/4:2*pi


def test_the_matlab_v73_file_and_its_v5_counterpart_give_the_same_result():
    """A plain numeric variable is not a Testlab export in v5, so it is not one in v7.3 either."""
    v5 = _scipy_file("testdouble_7.4_GLNX86.mat")
    assert not _mat73.is_v73(v5)
    a, b = loadmat(v5, **LOADMAT)["testdouble"], _mat73.load(REAL_V73)["testdouble"]
    assert a.shape == b.shape == (9,) and np.array_equal(a, b)
    messages = []
    for p in (v5, REAL_V73):
        with pytest.raises(FormatError) as err:
            read(p)
        messages.append(_message(err, p))
    assert messages[0] == messages[1]
    assert messages[1] == ("<file>: no Testlab signal struct (with x_values and y_values) found; the file holds "
                           "testdouble. Export a time signal from Testlab to MATLAB.")


def test_the_row_vector_is_stored_transposed_and_read_as_one_column():
    # MATLAB's 1x9 row is an HDF5 (9, 1) dataset: the reversed dimension order the reader assumes
    with h5py.File(REAL_V73, "r") as h5:
        ds = h5["testdouble"]
        assert ds.shape == (9, 1) and ds.dtype == np.float64
        lazy = _mat73.LazyArray(ds, "testdouble")
        assert lazy.dims == (9,) and lazy.shape == (9, 1)
        np.testing.assert_array_equal(lazy.read(h5, 2, 7)[:, 0], np.arange(2, 7) * np.pi / 4)


def _matio_read_class(obj, name="MATLAB_class") -> bytes:
    """Read a string attribute as matio does: into a C string (null-terminated) of the stored size."""
    aid = h5py.h5a.open(obj.id, name.encode())
    size = aid.get_type().get_size()
    mtype = h5py.h5t.C_S1.copy()
    mtype.set_size(size)
    buf = np.zeros((), dtype=f"S{size}")
    aid.read(buf, mtype=mtype)
    return buf.tobytes().rstrip(b"\0")


def _string_attr_type(obj, name):
    t = obj.attrs.get_id(name).get_type()
    return (t.get_class(), t.is_variable_str(), t.get_strpad(), t.get_cset(), t.get_size(),
            obj.attrs.get_id(name).shape)


def test_our_header_and_class_attributes_are_laid_out_as_matlabs(tmp_path):
    ours = writers.write_mat(make_recording(n=50, extra=False), tmp_path / "u.mat", version="7.3")
    real_head, our_head = REAL_V73.read_bytes()[:520], ours.read_bytes()[:520]
    assert our_head[116:] == real_head[116:]             # subsystem offset, version 0x0200, 'IM', zeros, HDF5
    for head in (real_head, our_head):
        text = head[:116].rstrip(b" ").decode("ascii")
        assert text.startswith(("MATLAB 7.0 MAT-file, Platform: ", "MATLAB 7.3 MAT-file, Platform: "))
        assert ", Created on: " in text and " HDF5 schema " in text and text.endswith(" .")
    with h5py.File(REAL_V73, "r") as h5:
        real_ds = h5["testdouble"]
        expected = _string_attr_type(real_ds, "MATLAB_class")
        assert expected == (h5py.h5t.STRING, False, h5py.h5t.STR_NULLTERM, h5py.h5t.CSET_ASCII, 6, ())
        assert _matio_read_class(real_ds) == b"double"
    with h5py.File(ours, "r") as h5:
        for path in ("Signal", "Signal/x_values/increment", "Signal/function_record/name",
                     "Signal/function_record/type"):
            obj = h5[path]
            cls = obj.attrs["MATLAB_class"]
            assert _string_attr_type(obj, "MATLAB_class") == expected[:4] + (len(cls), ())
            assert _matio_read_class(obj) == cls             # a null-padded 'double' would read as 'doubl'
        assert h5["Signal/x_values/increment"][()].shape == (1, 1)


def test_struct_fields_carry_h5path_and_matlab_fields_are_one_byte_strings(tmp_path):
    ours = writers.write_mat(make_recording(n=50, extra=False), tmp_path / "p.mat", version="7.3")
    with h5py.File(ours, "r") as h5:
        assert "H5PATH" not in h5["Signal"].attrs            # a variable at the root has none
        for parent, field in (("/Signal", "x_values"), ("/Signal/x_values", "increment"),
                              ("/Signal/y_values", "values"), ("/Signal/function_record", "name"),
                              ("/Signal/x_values/quantity/quantity_terms/unit", "label"),
                              ("/File_Header", "Project")):
            obj = h5[f"{parent}/{field}"]
            assert obj.attrs["H5PATH"] == parent.encode()
            assert _string_attr_type(obj, "H5PATH")[:4] == (h5py.h5t.STRING, False, h5py.h5t.STR_NULLTERM,
                                                            h5py.h5t.CSET_ASCII)
        fields = h5["Signal"].attrs.get_id("MATLAB_fields").get_type()
        assert fields.get_class() == h5py.h5t.VLEN
        base = fields.get_super()
        assert (base.get_size(), base.get_strpad()) == (1, h5py.h5t.STR_NULLTERM)
        names = [b"".join(f).decode() for f in h5["Signal"].attrs["MATLAB_fields"]]
        assert names == ["x_values", "y_values", "function_record"]


# --- MATLAB-written v5 files and their v7.3 counterparts -------------------------------------

_CLASSES = {"f8": "double", "f4": "single", "u1": "uint8", "i1": "int8", "u2": "uint16", "i2": "int16",
            "u4": "uint32", "i4": "int32", "u8": "uint64", "i8": "int64", "b1": "logical"}


def _encode(h5, parent, name, value):
    """Write one loadmat(squeeze_me=False, chars_as_strings=False, struct_as_record=False) value in the
    v7.3 layout (dimensions reversed, UTF-16 char, struct groups, cells of references into /#refs#)."""
    from scipy.io.matlab import mat_struct

    def cls(obj, text):
        obj.attrs["MATLAB_class"] = np.bytes_(text)

    if isinstance(value, np.ndarray) and value.dtype == object and value.size == 1 \
            and isinstance(value.reshape(-1)[0], mat_struct):
        s = value.reshape(-1)[0]
        g = parent.create_group(name)
        cls(g, "struct")
        fields = np.empty(len(s._fieldnames), dtype=object)         # h5py's null-padded 1-byte strings
        fields[:] = [np.array([c.encode() for c in f], dtype="S1") for f in s._fieldnames]
        g.attrs.create("MATLAB_fields", fields, dtype=h5py.vlen_dtype(np.dtype("S1")))
        for field in s._fieldnames:
            _encode(h5, g, field, getattr(s, field))
        return g
    if value.dtype == object:                                     # a cell
        refs = h5.require_group("#refs#")
        out = np.empty(value.shape, dtype=h5py.ref_dtype)
        for k, idx in enumerate(np.ndindex(value.shape)):
            out[idx] = _encode(h5, refs, f"{name}{k}", value[idx]).ref
        ds = parent.create_dataset(name, data=out.T)
        cls(ds, "cell")
        return ds
    if value.dtype.kind == "U":                                   # char, one code unit per element
        codes = np.vectorize(ord, otypes=[np.uint16])(value)
        ds = parent.create_dataset(name, data=codes.T)
        cls(ds, "char")
        ds.attrs["MATLAB_int_decode"] = np.int32(2)
        return ds
    if np.iscomplexobj(value):
        comp = np.empty(value.T.shape, dtype=[("real", value.real.dtype), ("imag", value.real.dtype)])
        comp["real"], comp["imag"] = value.T.real, value.T.imag
        ds = parent.create_dataset(name, data=comp)
        cls(ds, _CLASSES[value.real.dtype.str[1:]])
        return ds
    ds = parent.create_dataset(name, data=value.T)
    cls(ds, _CLASSES[value.dtype.str[1:]])
    return ds


def _as_v73(v5: Path, out: Path) -> Path:
    raw = loadmat(v5, squeeze_me=False, chars_as_strings=False, struct_as_record=False)
    with h5py.File(out, "w", userblock_size=512) as h5:
        for name, value in raw.items():
            if not name.startswith("__"):
                _encode(h5, h5, name, value)
    with open(out, "r+b") as fh:
        fh.write(REAL_V73.read_bytes()[:512])                    # MATLAB's own header
    return out


def _same(a, b, where):
    """loadmat's value ``a`` and the v7.3 decoder's ``b`` hold the same thing."""
    if hasattr(a, "_fieldnames"):
        assert isinstance(b, _mat73.Struct) and b._fieldnames == a._fieldnames, where
        for f in a._fieldnames:
            _same(getattr(a, f), getattr(b, f), f"{where}.{f}")
    elif isinstance(a, str):
        assert b == a, where
    elif isinstance(a, np.ndarray) and a.dtype == object:
        assert isinstance(b, np.ndarray) and b.shape == a.shape, where
        for idx in np.ndindex(a.shape):
            _same(a[idx], b[idx], f"{where}{{{idx}}}")
    else:
        a, b = np.asarray(a), np.asarray(b)
        assert a.shape == b.shape and a.dtype.kind == b.dtype.kind, (where, a.shape, b.shape, a.dtype, b.dtype)
        assert np.array_equal(a, b), where


@pytest.mark.parametrize("name", ["teststruct_7.4_GLNX86.mat", "teststructnest_7.4_GLNX86.mat",
                                  "testcell_7.4_GLNX86.mat", "test3dmatrix_7.4_GLNX86.mat",
                                  "teststring_7.4_GLNX86.mat", "testmatrix_7.4_GLNX86.mat"])
def test_matlab_v5_content_decodes_the_same_from_v73(tmp_path, name):
    """The decoder gives for the v7.3 layout of MATLAB-written content what loadmat gives for the v5 file
    (the v7.3 copy is laid out here from the v5 content; MATLAB did not write it), and the reader refuses
    both the same way."""
    v5 = _scipy_file(name)
    v73 = _as_v73(v5, tmp_path / name)
    assert _mat73.is_v73(v73) and not _mat73.is_v73(v5)
    a = {k: v for k, v in loadmat(v5, **LOADMAT).items() if not k.startswith("__")}
    b = _mat73.load(v73)
    assert list(a) == list(b)
    for k in a:
        _same(a[k], b[k], k)
    messages = []
    for p in (v5, v73):
        with pytest.raises(FormatError) as err:
            read(p)
        messages.append(_message(err, p))
    assert messages[0] == messages[1] and "no Testlab signal struct" in messages[0]


# --- arrays of three dimensions ----------------------------------------------------------------

def _signal_v5(path, values, names):
    cell = np.empty(len(names), dtype=object)
    cell[:] = names
    savemat(path, {"Signal": {"x_values": {"start_value": 0.0, "increment": 1 / FS,
                                           "number_of_values": values.shape[0]},
                              "y_values": {"values": values, "quantity": {"label": "bar"}},
                              "function_record": {"name": cell if len(names) > 1 else names[0], "type": "Time"}}})
    return path


def _signal_v73(path, values, names):
    from scipy.io.matlab import mat_struct

    def struct(**fields):
        s = mat_struct()
        s._fieldnames = list(fields)
        s.__dict__.update(fields)
        box = np.empty((1, 1), dtype=object)
        box[0, 0] = s
        return box

    def text(t):
        return np.array([list(t)])

    cell = np.empty((len(names), 1), dtype=object)
    for i, n in enumerate(names):
        cell[i, 0] = text(n)
    sig = struct(x_values=struct(start_value=np.array([[0.0]]), increment=np.array([[1 / FS]]),
                                 number_of_values=np.array([[float(values.shape[0])]])),
                 y_values=struct(values=values, quantity=struct(label=text("bar"))),
                 function_record=struct(name=cell if len(names) > 1 else text(names[0]), type=text("Time")))
    with h5py.File(path, "w", userblock_size=512) as h5:
        _encode(h5, h5, "Signal", sig)
    with open(path, "r+b") as fh:
        fh.write(REAL_V73.read_bytes()[:512])
    return path


def _real_3d():
    return loadmat(_scipy_file("test3dmatrix_7.4_GLNX86.mat"))["test3dmatrix"].astype(np.float64)


@pytest.mark.parametrize("source", ["real", "constructed"])
def test_a_3d_values_array_is_refused_alike_in_v5_and_v73(tmp_path, source):
    values = _real_3d() if source == "real" else np.arange(500 * 2 * 3, dtype=np.float64).reshape(500, 2, 3)
    shown = "x".join(map(str, values.shape))
    messages = []
    for p in (_signal_v5(tmp_path / "a.mat", values, ["p1", "p2"]),
              _signal_v73(tmp_path / "b.mat", values, ["p1", "p2"])):
        with pytest.raises(FormatError) as err:
            read(p)
        messages.append(_message(err, p))
    assert messages[0] == messages[1]
    assert messages[0].startswith(f"<file>: Signal.y_values.values is a {shown} array (3 dimensions longer than "
                                  "1), but a Testlab time signal is samples x channels.")


def test_length_one_dimensions_do_not_count_in_either_version(tmp_path):
    # an n-by-1-by-3 array is n-by-3 (as MATLAB's squeeze and loadmat(squeeze_me=True) have it): three channels
    n = 400
    t = np.arange(n) / FS
    flat = np.column_stack([1.0 + np.sin(2e3 * t), 2.0 + t, np.full(n, 3.0)])
    values = flat.reshape(n, 1, 3)
    a = read(_signal_v5(tmp_path / "a.mat", values, ["p_front", "p_rear", "Valve left"]))
    b = read(_signal_v73(tmp_path / "b.mat", values, ["p_front", "p_rear", "Valve left"]))
    assert a.channel_names == b.channel_names == ["P1", "P2", "P3"]
    for j, name in enumerate(a.channel_names):
        np.testing.assert_array_equal(a[name], flat[:, j] * 1e5)
        np.testing.assert_array_equal(b[name], flat[:, j] * 1e5)
