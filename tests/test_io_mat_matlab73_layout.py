"""The v7.3 decoder against structs, cells and strings saved by MATLAB itself.

The files in ``tests/data/matlab/pymatreader`` were saved by MATLAB on 64-bit Linux (header
``Platform: GLNXA64``) with ``save(..., '-v7.3')`` and ``'-v7'`` from one workspace each, by the
script ``generate_testdata.m`` beside them; they are pymatreader's test data (BSD-2-Clause, its
LICENSE copied with them), unchanged. Each v7.3 file is decoded by :func:`pipeline.io._mat73.load`
and compared with what ``scipy.io.loadmat`` gives for the v7 file of the same workspace, so the
struct groups, ``MATLAB_fields``, ``H5PATH``, cells in ``/#refs#``, UTF-16 ``char``,
``MATLAB_empty``, gzip-compressed datasets and complex compounds are checked against MATLAB's own
layout, not against drillproc's writer. None is a Testlab export.
"""

import warnings
from pathlib import Path

import h5py
import numpy as np
import pytest
from scipy.io import loadmat
from scipy.io.matlab import mat_struct

from pipeline import read
from pipeline.errors import FormatError
from pipeline.io import _mat73, detect_format

DATA = Path(__file__).parent / "data" / "matlab" / "pymatreader"
LOADMAT = dict(squeeze_me=True, struct_as_record=False, chars_as_strings=True)   # as pipeline.io.mat loads v5


def _differences(ref, ours, where: str) -> list[str]:
    """Where ``ours`` (the v7.3 decoding) differs from ``ref`` (scipy's v7 one); [] if nowhere.

    One difference is expected and allowed: in a v5/v7 file MATLAB stores an integer-valued
    ``double`` in the smallest integer type that holds it, and loadmat returns that storage type
    (``randi(255)`` comes back as an int), while v7.3 keeps the double, which :func:`_mat73.load`
    returns. The values must still be equal.
    """
    if isinstance(ref, mat_struct):
        if not isinstance(ours, _mat73.Struct):
            return [f"{where}: a struct in v7, {type(ours).__name__} in v7.3"]
        if list(ref._fieldnames) != list(ours._fieldnames):
            return [f"{where}: fields {ref._fieldnames} against {ours._fieldnames}"]
        return [d for f in ref._fieldnames for d in _differences(getattr(ref, f), getattr(ours, f), f"{where}.{f}")]
    if isinstance(ref, np.ndarray) and ref.dtype == object:
        if not (isinstance(ours, np.ndarray) and ours.dtype == object and ours.shape == ref.shape):
            return [f"{where}: a cell {ref.shape} in v7, {type(ours).__name__} {getattr(ours, 'shape', '')} in v7.3"]
        return [d for idx in np.ndindex(ref.shape) for d in _differences(ref[idx], ours[idx], f"{where}{list(idx)}")]
    if isinstance(ref, str) or isinstance(ours, str):
        return [] if ref == ours else [f"{where}: {ref!r} against {ours!r}"]
    a, b = np.asarray(ref), np.asarray(ours)
    if a.shape != b.shape:
        return [f"{where}: shape {a.shape} against {b.shape}"]
    if a.dtype != b.dtype and not (a.dtype.kind in "iu" and b.dtype == np.float64):
        return [f"{where}: dtype {a.dtype} against {b.dtype}"]
    return [] if np.array_equal(a, b) else [f"{where}: values differ"]


def _variables(path) -> dict:
    with warnings.catch_warnings():         # SciPy >= 1.18 on a sparse variable: its default type will change
        warnings.filterwarnings("ignore", message=r"The default value for `spmatrix`", category=DeprecationWarning)
        return {k: v for k, v in loadmat(path, **LOADMAT).items() if not k.startswith("__")}


@pytest.mark.parametrize("stem", ["v", "struct_in_cell_v"])
def test_matlab_v73_workspace_decodes_as_its_v7_save(stem):
    v7, v73 = DATA / f"{stem}7.mat", DATA / f"{stem}73.mat"
    assert v73.read_bytes()[:42] == b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Cr"
    assert _mat73.is_v73(v73) and not _mat73.is_v73(v7)
    assert detect_format(v73) == detect_format(v7) == "mat"
    ref, ours = _variables(v7), _mat73.load(v73)
    assert sorted(ours) == sorted(ref)
    assert [d for name in ref for d in _differences(ref[name], ours[name], name)] == []


def test_the_v73_workspace_holds_the_layout_features_the_comparison_covers():
    """Guards the test above: the MATLAB file does use each layout feature the decoder handles."""
    with h5py.File(DATA / "v73.mat", "r") as h5:
        assert h5["a_matrix"].compression == "gzip"
        assert h5["an_empty_string"].attrs["MATLAB_empty"] == 1
        assert h5["a_string"].attrs["MATLAB_int_decode"] == 2 and h5["a_string"].dtype == np.uint16
        assert h5["a_struct/second_level"].attrs["H5PATH"] == b"/a_struct"
        assert h5["a_struct"].attrs["MATLAB_class"] == b"struct"
        assert h5["a_struct/a_cell_struct_array"].attrs["MATLAB_class"] == b"cell"
        assert h5["a_complex_matrix"].dtype.names == ("real", "imag")
    ours = _mat73.load(DATA / "v73.mat")
    empty = ours["an_empty_string"]                                # loadmat gives ''  as array([], dtype='<U1')
    assert empty.dtype.kind == "U" and empty.shape == (0,)
    assert isinstance(ours["a_string"], str) and len(ours["a_string"]) == 10
    assert ours["a_struct"]._fieldnames[-1] == "second_level"
    assert ours["a_matrix"].shape == (100, 100) and ours["a_complex_matrix"].dtype == np.complex128
    assert ours["a_unit64"] == 6273309986953                       # MATLAB's uint64(6273309986953)
    cells = ours["a_struct"].a_cell_struct_array
    assert cells.shape == (5,) and all(isinstance(c, _mat73.Struct) for c in cells)


def test_matlab_struct_array_is_refused_naming_it():
    """MATLAB's 1x5 struct array: a group whose fields are reference datasets without MATLAB_class."""
    path = DATA / "cell_struct_v73.mat"
    with h5py.File(path, "r") as h5:
        g = h5["a_struct_array"]
        assert g.attrs["MATLAB_class"] == b"struct"
        assert all(g[f].dtype == h5py.ref_dtype and g[f].shape == (5, 1) and "MATLAB_class" not in g[f].attrs
                   for f in g)
    content = _mat73.load(path)
    refused = content["a_struct_array"]
    assert isinstance(refused, _mat73.Refused)
    assert refused.fields == ("string", "int", "float", "matrix")
    assert "a_struct_array is a 1x5 struct array" in refused.message and "\n" not in refused.message
    cells = content["a_cell_array"]                                # the same structs as a cell: read
    assert cells.shape == (5,) and [c._fieldnames for c in cells] == [["string", "int", "float", "matrix"]] * 5


@pytest.mark.parametrize("stem", ["string_v", "sparse_v"])
def test_matlab_objects_and_sparse_matrices_are_refused_by_name(stem):
    content = _mat73.load(DATA / f"{stem}73.mat")
    refused = {k: v for k, v in content.items() if isinstance(v, _mat73.Refused)}
    if stem == "string_v":
        assert content["my_char"] == "hello char"
        assert list(refused) == ["my_string"] and "MATLAB class 'string'" in refused["my_string"].message
    else:
        assert sorted(refused) == sorted(k for k in content if k.startswith("A_"))
        assert all("sparse" in r.message for r in refused.values())
        np.testing.assert_array_equal(content["v"], _variables(DATA / "sparse_v7.mat")["v"])


@pytest.mark.parametrize("name", ["v", "struct_in_cell_v", "string_v", "sparse_v"])
def test_a_matlab_workspace_is_not_taken_for_a_testlab_export(name):
    for version in ("7", "73"):
        path = DATA / f"{name}{version}.mat"
        with pytest.raises(FormatError) as err:
            read(path)
        text = str(err.value)
        assert "\n" not in text and str(path) in text and "no Testlab signal struct" in text


def test_a_matlab_object_is_named_alike_in_v7_and_v73():
    """loadmat files the v7 file's string object under 'None'; the message names it my_string, as v7.3 does."""
    texts = []
    for version in ("7", "73"):
        path = DATA / f"string_v{version}.mat"
        with pytest.raises(FormatError) as err:
            read(path)
        texts.append(str(err.value).replace(str(path), "<file>"))
    assert texts[0] == texts[1]
    assert "the file holds my_char, my_string." in texts[1]
