"""Decode a MATLAB v7.3 MAT-file (HDF5-based) into what ``scipy.io.loadmat`` gives for a v5 file.

MATLAB v7.3 is HDF5 behind a 512-byte userblock: 116 bytes of text (``MATLAB 7.3 MAT-file,
Platform: ...``; MATLAB R2007a wrote ``MATLAB 7.0 MAT-file, ... HDF5 schema 0.05``), then the
version 0x0200 and the endian indicator at bytes 124-127, where a v5 file has 0x0100. Every
variable is a root dataset or group carrying a ``MATLAB_class`` attribute:

* numeric arrays (``double``, ``single``, integers, ``logical``) are datasets stored in
  reversed dimension order (MATLAB is column-major): an n-by-1 column is an HDF5 dataset of
  shape (1, n), an n-by-k matrix one of shape (k, n);
* ``char`` arrays are ``uint16`` datasets of UTF-16 code units (``MATLAB_int_decode`` = 2),
  a 1-by-n string being of shape (n, 1);
* a scalar ``struct`` is a group whose members are its fields (their order in the
  ``MATLAB_fields`` attribute); a 1-by-N struct array is a group whose fields are datasets of
  object references without a ``MATLAB_class`` attribute, one per element;
* a ``cell`` array is a dataset of object references into the ``/#refs#`` group;
* an empty array has ``MATLAB_empty`` = 1 and holds its dimensions as its data.

:func:`load` returns ``{name: value}`` with the same shapes and Python types as
``loadmat(squeeze_me=True, struct_as_record=False, chars_as_strings=True)``: structs as
:class:`Struct` (``_fieldnames`` and one attribute per field), strings as ``str``, scalars as
Python numbers, cells as object arrays. The one exception is the sample data: a numeric
``values`` field (or any numeric array of more than :data:`LAZY_MIN` elements) becomes a
:class:`LazyArray` that is read by slices later, so a recording larger than memory streams.
Parts drillproc cannot read (struct arrays, MATLAB objects, sparse matrices) become
:class:`Refused` placeholders, which raise a one-line :class:`~pipeline.errors.FormatError`
naming the file and the field only if the reader uses them.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..errors import FormatError

#: the start of the userblock text of a v7.3 MAT-file written by current MATLAB (R2007a wrote "MATLAB 7.0")
MAGIC = b"MATLAB 7.3 MAT-file"
#: the HDF5 superblock signature, which MATLAB puts after the 512-byte userblock
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
#: numeric arrays with more elements than this are read by slices, not at open
LAZY_MIN = 1 << 16
_MAX_DEPTH = 32
_NUMERIC = {"double", "single", "int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64",
            "logical"}
_SKIP = {"#refs#", "#subsystem#"}


#: what h5py raises on a damaged file (bad object headers, symbol tables, B-trees, filters)
H5_ERRORS = (OSError, RuntimeError, KeyError, ValueError)


def damaged(path, where: str | None, exc) -> FormatError:
    """The one-line error for HDF5 damage met while reading ``where`` (a field) of ``path``.

    Parameters
    ----------
    path : str or Path
        The file, named in the message.
    where : str or None
        The variable or field (``"Signal.y_values.values"``); None for the file's structure.
    exc : Exception
        The h5py error, quoted.

    Returns
    -------
    FormatError
        Returned, not raised.
    """
    part = f"{where} cannot be read" if where else "its HDF5 structure cannot be read"
    return FormatError(f"{path}: {part} ({type(exc).__name__}: {exc}); the MATLAB v7.3 file is damaged "
                       "(a truncated or corrupted copy?). Copy or export it again.")


def is_v73(path) -> bool:
    """True when ``path`` is a MATLAB MAT-file of the HDF5-based version (v7.3).

    The header text is not enough: MATLAB R2007a saves v7.3 files under a ``MATLAB 7.0 MAT-file``
    text. What marks the version is the one MATLAB and scipy read, the version word at bytes 124-127
    (major version 2 beside the ``IM``/``MI`` endian indicator; v5 has 1), or an HDF5 superblock
    signature at byte 512 after a MATLAB header.

    Parameters
    ----------
    path : str or Path
        The file; its first 520 bytes are read.

    Returns
    -------
    bool
        False also for a file that cannot be read.
    """
    try:
        with open(path, "rb") as fh:
            head = fh.read(512 + len(HDF5_SIGNATURE))
    except OSError:
        return False
    if not head.startswith(b"MATLAB"):
        return False
    if head[:len(MAGIC)] == MAGIC or head[512:] == HDF5_SIGNATURE:
        return True
    flag = head[124:128]
    if len(flag) < 4:
        return False
    if flag[2:4] == b"IM":                    # little-endian writer: version bytes 00 02
        return flag[1] == 2 and flag[0] == 0
    if flag[2:4] == b"MI":                    # big-endian writer: 02 00
        return flag[0] == 2 and flag[1] == 0
    return False


class Struct:
    """A scalar MATLAB struct, shaped like scipy's ``mat_struct`` (``_fieldnames`` + attributes)."""

    def __init__(self, fields: dict):
        self._fieldnames = list(fields)
        self.__dict__.update(fields)


class Refused:
    """A part of the file drillproc does not read; :meth:`error` says which and why."""

    def __init__(self, message: str, fields=()):
        self.message = message
        self.fields = tuple(fields)

    def error(self) -> FormatError:
        """The :class:`~pipeline.errors.FormatError` to raise where the refused part is used.

        Returns
        -------
        FormatError
        """
        return FormatError(self.message)


class LazyArray:
    """A numeric MATLAB array left in the file, read by row slices (rows = MATLAB's first dimension).

    ``dims`` are its MATLAB dimensions without those of length 1, as ``loadmat(squeeze_me=True)``
    gives them for a v5 file (an n-by-1-by-k array is n-by-k). ``shape`` is (rows, columns) of
    those: a vector of either orientation is one column. An array with more than two ``dims``
    is not read (the reader refuses it; ``shape`` then folds the trailing ones into columns).
    """

    def __init__(self, ds, where: str, path=None):
        self.name = ds.name
        self.where = where
        self.path = path
        self.hshape = tuple(int(s) for s in ds.shape)
        self.is_complex = ds.dtype.names is not None
        self.dtype = ds.dtype
        self.ndim = len(self.hshape)
        mshape = self.hshape[::-1]                        # MATLAB's order (HDF5 holds them reversed)
        big = [i for i, d in enumerate(mshape) if d != 1]
        self.dims = tuple(mshape[i] for i in big)
        # the HDF5 axes of the rows and (for a matrix) the columns
        self._row_axis = self.ndim - 1 - big[0] if big else None
        self._col_axis = self.ndim - 1 - big[1] if len(big) == 2 else None
        if len(big) <= 1:
            self.shape = (int(np.prod(self.hshape)), 1)
        else:
            self.shape = (mshape[big[0]], int(np.prod(self.dims[1:])))

    def read(self, h5, start: int, stop: int) -> np.ndarray:
        """Rows ``start:stop`` as a float64 (rows, columns) array, read from the open file ``h5``.

        Parameters
        ----------
        h5 : h5py.File
            The MAT-file, open (:func:`open_file`).
        start, stop : int
            Row (sample) range, ``stop`` exclusive.

        Returns
        -------
        ndarray, shape (stop - start, n_columns)
            float64, in the file's units.

        Raises
        ------
        FormatError
            The HDF5 data of these rows is damaged (a corrupted chunk or filter failure).
        """
        try:
            return self._read(h5, start, stop)
        except H5_ERRORS as exc:
            raise damaged(self.path, f"{self.where} (samples {start} to {stop - 1})", exc) from None

    def _read(self, h5, start: int, stop: int) -> np.ndarray:
        ds = h5[self.name]
        if self._row_axis is None:                        # one element
            return np.asarray(ds[()], dtype=np.float64).reshape(1, 1)[start:stop]
        if len(self.dims) > 2:
            raise ValueError(f"{self.where} has {len(self.dims)} dimensions longer than 1")
        key = [0] * self.ndim                             # the length-1 axes
        key[self._row_axis] = slice(start, stop)
        if self._col_axis is None:                        # a vector, of either orientation
            return np.asarray(ds[tuple(key)], dtype=np.float64)[:, None]
        key[self._col_axis] = slice(None)                 # n-by-k: HDF5 (k, n), columns first
        return np.asarray(ds[tuple(key)], dtype=np.float64).T


def _attr_text(obj, name: str) -> str | None:
    value = obj.attrs.get(name)
    if value is None:
        return None
    if isinstance(value, np.ndarray):
        value = value.reshape(-1)[0] if value.size else b""
    if isinstance(value, bytes):
        return value.decode("ascii", errors="replace")
    return str(value)


def _field_order(group) -> list[str]:
    """The struct's field names: MATLAB's order (``MATLAB_fields``) where given, else the group's."""
    present = [k for k in group.keys() if k not in _SKIP]
    raw = group.attrs.get("MATLAB_fields")
    if raw is not None:
        try:
            names = [b"".join(np.asarray(f, dtype="S1").tolist()).decode("ascii") for f in raw]
        except (TypeError, ValueError, UnicodeDecodeError):
            names = []
        ordered = [n for n in names if n in group]
        return ordered + [n for n in present if n not in ordered]
    return present


def _natural_key(name: str):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", name)]


def _squeeze(arr: np.ndarray):
    arr = np.squeeze(arr)
    return arr.item() if arr.ndim == 0 and arr.dtype != object else (arr[()] if arr.ndim == 0 else arr)


class _Decoder:
    def __init__(self, path: Path, h5):
        self.path = path
        self.h5 = h5

    def refused(self, where: str, what: str, fields=()) -> Refused:
        """A :class:`Refused` placeholder for the part at ``where``.

        Parameters
        ----------
        where : str
            The field (``"Signal.y_values"``).
        what : str
            What it is, worded to follow ``where`` (``"is a sparse matrix"``).
        fields : sequence of str, optional
            The field names of a refused struct array.

        Returns
        -------
        Refused
        """
        return Refused(f"{self.path}: {where} {what}; drillproc reads Testlab signal structs (one struct per "
                       "signal, or one grouped struct with a values matrix and a cell of names). Re-export the "
                       "signals from Testlab.", fields)

    def decode(self, obj, where: str, depth: int = 0, lazy: bool = False):
        """The loadmat-like value of an HDF5 group or dataset (see the module docstring).

        Parameters
        ----------
        obj : h5py.Group or h5py.Dataset
            The variable or field.
        where : str
            Its MATLAB name, for messages.
        depth : int, default 0
            Nesting depth; beyond 32 the part is refused.
        lazy : bool, default False
            Leave a numeric array in the file as a :class:`LazyArray` (a ``values`` field).

        Returns
        -------
        object
            :class:`Struct`, str, number, ndarray, :class:`LazyArray` or :class:`Refused`.

        Raises
        ------
        FormatError
            HDF5 damage while reading it.
        """
        import h5py

        if depth > _MAX_DEPTH:
            return self.refused(where, f"nests deeper than {_MAX_DEPTH} levels")
        try:
            if isinstance(obj, h5py.Group):
                return self.group(obj, where, depth)
            return self.dataset(obj, where, depth, lazy)
        except FormatError:
            raise
        except H5_ERRORS as exc:
            raise damaged(self.path, where, exc) from None

    def group(self, g, where: str, depth: int):
        """A struct group as :class:`Struct`; a sparse matrix, object or struct array as :class:`Refused`.

        Parameters
        ----------
        g : h5py.Group
            The group.
        where : str
            Its MATLAB name.
        depth : int
            Nesting depth.

        Returns
        -------
        Struct or Refused
        """
        import h5py

        cls = _attr_text(g, "MATLAB_class")
        if "MATLAB_sparse" in g.attrs:
            return self.refused(where, "is a sparse matrix")
        if cls not in ("struct", None):
            return self.refused(where, f"is a MATLAB '{cls}' object")
        names = _field_order(g)
        fields = {}
        for name in names:
            member = g[name]
            if (isinstance(member, h5py.Dataset) and h5py.check_ref_dtype(member.dtype) is not None
                    and "MATLAB_class" not in member.attrs):
                # a field of references without a class: the group is a struct array (matio's rule)
                dims = "x".join(str(d) for d in reversed(member.shape))
                return self.refused(where, f"is a {dims} struct array (its field {where}.{name} holds one "
                                           "reference per element)", fields=names)
            fields[name] = self.decode(member, f"{where}.{name}", depth + 1, lazy=name == "values")
        return Struct(fields)

    def dataset(self, ds, where: str, depth: int, lazy: bool):
        """A dataset as a number, string, array, cell, :class:`LazyArray` or :class:`Refused`.

        Parameters
        ----------
        ds : h5py.Dataset
            The dataset.
        where : str
            Its MATLAB name.
        depth : int
            Nesting depth.
        lazy : bool
            Leave numeric data in the file (:class:`LazyArray`).

        Returns
        -------
        object
        """
        import h5py

        cls = _attr_text(ds, "MATLAB_class")
        if int(np.asarray(ds.attrs.get("MATLAB_empty", 0)).reshape(-1)[0]):
            return self.empty(ds, cls, where)
        if h5py.check_ref_dtype(ds.dtype) is not None:
            if cls not in ("cell", None):
                return self.refused(where, f"holds references but has the MATLAB class '{cls}'")
            return self.cell(ds, where, depth)
        if cls == "char":
            return self.chars(ds, where)
        if cls is not None and cls not in _NUMERIC:
            return self.refused(where, f"has the MATLAB class '{cls}', which drillproc does not read")
        if ds.dtype.kind not in "fiub" and ds.dtype.names is None:
            return self.refused(where, f"holds {ds.dtype} data, not numbers")
        if ds.dtype.names is not None and not {"real", "imag"} <= set(ds.dtype.names):
            return self.refused(where, f"holds a compound type ({', '.join(ds.dtype.names)}), not numbers")
        if lazy or ds.size > LAZY_MIN:
            return LazyArray(ds, where, self.path)
        arr = ds[()]
        if ds.dtype.names is not None:
            arr = arr["real"] + 1j * arr["imag"]
        arr = np.asarray(arr).T
        if cls == "logical":
            arr = arr.astype(bool)
        return _squeeze(arr)

    def empty(self, ds, cls, where):
        """An empty array (``MATLAB_empty`` = 1) of the class's type and MATLAB dimensions, squeezed.

        Parameters
        ----------
        ds : h5py.Dataset
            Holds the dimensions as its data.
        cls : str or None
            The ``MATLAB_class``.
        where : str
            Its MATLAB name.

        Returns
        -------
        ndarray or Refused
            A :class:`Refused` placeholder for a class drillproc does not read.
        """
        try:
            dims = tuple(int(d) for d in np.asarray(ds[()]).reshape(-1))[::-1]
        except (TypeError, ValueError):
            dims = (0, 0)
        if cls == "char":
            return np.array([], dtype="<U1")
        if cls in ("cell", "struct"):
            return np.empty(dims, dtype=object).squeeze()
        if cls is not None and cls not in _NUMERIC:        # an empty function_handle, string, object...
            return self.refused(where, f"is an empty value of the MATLAB class '{cls}', which drillproc does not read")
        dtype = np.float64 if cls in (None, "double") else (bool if cls == "logical" else np.dtype(cls))
        return np.empty(dims, dtype=dtype).squeeze()

    def chars(self, ds, where):
        """A char array (UTF-16 code units) as str, or an array of str for several rows.

        Parameters
        ----------
        ds : h5py.Dataset
            The char dataset.
        where : str
            Its MATLAB name.

        Returns
        -------
        str, ndarray of str, or Refused
        """
        codes = np.asarray(ds[()])
        if codes.dtype.kind not in "iu":
            return self.refused(where, f"is a char array stored as {codes.dtype}, not UTF-16 code units")
        codes = np.atleast_2d(codes.astype(np.uint16)).T  # (rows, columns) as MATLAB
        rows = [row.tobytes().decode("utf-16-le", errors="replace") for row in codes]
        return rows[0] if len(rows) == 1 else np.array(rows)

    def cell(self, ds, where, depth):
        """A cell array: an object array of the decoded elements (a null reference as :class:`Refused`).

        Parameters
        ----------
        ds : h5py.Dataset
            Of object references.
        where : str
            Its MATLAB name; element ``k`` is named ``where{k}`` (1-based).
        depth : int
            Nesting depth.

        Returns
        -------
        object
            Squeezed object array, or the element itself for a 1-element cell.
        """
        refs = np.asarray(ds[()], dtype=object).T
        out = np.empty(refs.shape, dtype=object)
        for k, (idx, ref) in enumerate(np.ndenumerate(refs)):
            elem_where = f"{where}{{{k + 1}}}"
            if not ref:
                out[idx] = self.refused(elem_where, "is a null reference (the file is damaged)")
                continue
            out[idx] = self.decode(self.h5[ref], elem_where, depth + 1)
        return _squeeze(out)


def load(path) -> dict:
    """``{variable: value}`` of a v7.3 MAT-file (see the module docstring for the types).

    Parameters
    ----------
    path : str or Path
        The v7.3 MAT-file.

    Returns
    -------
    dict of str to object
        Variable name -> decoded value, in creation order where the file tracks it, else in
        natural name order (``Signal_2`` before ``Signal_10``).

    Raises
    ------
    FormatError
        Not readable HDF5, or HDF5 damage while decoding.
    """
    import h5py

    path = Path(path)
    try:
        h5 = h5py.File(path, "r")
    except OSError as exc:
        raise FormatError(f"{path}: starts like a MATLAB v7.3 file but is not readable HDF5 ({exc}); it may be "
                          "truncated. Copy or export it again.") from None
    with h5:
        dec = _Decoder(path, h5)
        try:
            names = [k for k in h5.keys() if k not in _SKIP]
            if not _tracks_order(h5):
                names.sort(key=_natural_key)   # HDF5 lists by name: put Signal_2 before Signal_10
        except H5_ERRORS as exc:
            raise damaged(path, None, exc) from None
        out = {}
        for name in names:
            try:
                obj = h5[name]
            except H5_ERRORS as exc:
                raise damaged(path, name, exc) from None
            out[name] = dec.decode(obj, name)
        return out


def _tracks_order(h5) -> bool:
    import h5py

    try:
        return bool(h5["/"].id.get_create_plist().get_link_creation_order() & h5py.h5p.CRT_ORDER_TRACKED)
    except (AttributeError, ValueError):
        return False


def open_file(path):
    """The file opened for the block reads of :class:`LazyArray` (a context manager).

    Parameters
    ----------
    path : str or Path
        The v7.3 MAT-file.

    Returns
    -------
    h5py.File
        Open for reading; close it (or use ``with``).
    """
    import h5py

    return h5py.File(path, "r")
