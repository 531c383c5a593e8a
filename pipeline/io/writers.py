"""Writers for the export formats drillproc reads (for tests, benchmarks and the sample data).

Each writer takes a :class:`~pipeline.recording.Recording` (SI) and writes it the
way the corresponding measurement software would: pressures converted to
``unit`` (bar by default), other channels in their stored unit. Synthetic
recordings are labelled synthetic in the file's header or attributes, and the
readers carry the label back. Output is written atomically and an existing file
is refused unless ``force``.
"""

from __future__ import annotations

import gc
import gzip as _gzip
import warnings
import os
from pathlib import Path

import numpy as np

from .._output import SYNTHETIC_CSV_LINE, atomic_file
from ..units import factor_to_pa

_CHUNK = 1 << 16
SYNTHETIC_NOTE = "yes (simulated or constructed data, not a measurement)"


def _columns(rec, unit: str, channels=None):
    """[(name, unit_written, factor_from_stored)] for the channels to write."""
    out = []
    for name in channels or rec.channel_names:
        ch = rec.info[name]
        if ch.unit == "Pa":
            out.append((name, unit, 1.0 / factor_to_pa(unit)))
        else:
            out.append((name, ch.unit, 1.0))
    return out


def _fmt_rate(fs: float) -> str:
    return f"{fs:.12g}"


def _open_text_out(tmp: Path, compress: bool):
    raw = open(tmp, "wb")
    if compress:
        # mtime=0: the same recording gives the same bytes (reproducible sample and exports)
        return _gzip.GzipFile(filename="", mode="wb", fileobj=raw, compresslevel=6, mtime=0), raw
    return raw, raw


def _write_numeric(fh, rec, cols, *, delimiter, decimal, time_column, precision, newline, encoding):
    import pandas as pd

    fmt = f"%.{precision}g"
    sep = delimiter
    for start in range(0, rec.n_samples, _CHUNK):
        stop = min(start + _CHUNK, rec.n_samples)
        data = {}
        if time_column:
            data["t"] = np.arange(start, stop, dtype=np.float64) / rec.fs
        for name, _, factor in cols:
            data[name] = rec.get(name, start, stop) * factor
        text = pd.DataFrame(data).to_csv(sep=sep, decimal=decimal, header=False, index=False, float_format=fmt,
                                         lineterminator=newline, na_rep="NaN")
        fh.write(text.encode(encoding))


def _compress_flag(path: Path, gzip) -> bool:
    return path.suffix.lower() == ".gz" if gzip is None else bool(gzip)


def write_testlab_text(rec, path, *, delimiter="\t", decimal=".", encoding="utf-8", header=None, unit="bar",
                       gzip=None, style="keyvalue", time_column=True, names_row=True, units_row=True,
                       precision=10, newline="\n", force=False, channels=None) -> Path:
    """Write a Testlab/SCADAS-style text export.

    Parameters
    ----------
    rec : Recording
    path : str or Path
        ``.gz`` suffix (or ``gzip=True``) writes gzip-compressed text.
    delimiter : str
        ``"\\t"``, ``";"``, ``","`` or ``" "``.
    decimal : str
        ``"."`` or ``","`` (not with a comma delimiter).
    encoding : str
        ``"utf-8"``, ``"utf-8-sig"`` (with BOM) or ``"latin-1"``.
    header : dict, optional
        Extra key/value header fields (project, run, oil temperature ...), after the recording's own header.
    unit : str
        Pressure unit written for channels stored in Pa.
    style : {"keyvalue", "begin-end", "none"}
        ``keyvalue``: ``Key<delimiter>value`` lines (``Sampling frequency<TAB>204800 Hz``);
        ``begin-end``: a ``BEGIN``/``END`` block with ``RATE =``, ``DELTA =``, ``CHANNELNAME = [...]``,
        ``UNIT = [...]``; ``none``: no header (the rate then comes from the time column), but a synthetic
        recording's first line is :data:`~pipeline._output.SYNTHETIC_CSV_LINE`, as in :func:`write_csv`.
    time_column, names_row, units_row : bool
    precision : int
        Significant digits of the numbers.
    newline : str
        ``"\\n"`` or ``"\\r\\n"``.
    gzip : bool, optional
        Compress; by default from the ``.gz`` suffix.
    force : bool, default False
        Overwrite an existing ``path``; without it an existing file is refused.
    channels : list of str, optional
        The channels to write, in order; all of ``rec.channel_names`` by default.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OutputExistsError, UnsafeOutputError
        ``path`` exists and ``force`` is False, or is a path no output may replace.
    ValueError
        A comma delimiter with a decimal comma, or an unknown ``style``.
    """
    if delimiter == "," and decimal == ",":
        raise ValueError("a comma delimiter needs a decimal point")
    path = Path(path)
    cols = _columns(rec, unit, channels)
    fields = dict(rec.header)
    fields.update(header or {})
    if rec.synthetic:
        fields["Synthetic"] = SYNTHETIC_NOTE
    if rec.start_time and "Start time" not in fields:
        fields["Start time"] = rec.start_time
    kv_sep = delimiter if delimiter in ("\t", ";", ",") else ": "
    lines = []
    if style == "keyvalue":
        lines.append(f"Sampling frequency{kv_sep}{_fmt_rate(rec.fs)} Hz")
        lines.append(f"Number of samples{kv_sep}{rec.n_samples}")
        lines += [f"{k}{kv_sep}{v}" for k, v in fields.items()]
    elif style == "begin-end":
        lines.append("BEGIN")
        lines.append(f"RATE = {_fmt_rate(rec.fs)}")
        lines.append(f"DELTA = {1.0 / rec.fs:.12g}")
        lines.append("CHANNELNAME = [" + ", ".join(n for n, _, _ in cols) + "]")
        lines.append("UNIT = [" + ", ".join(u for _, u, _ in cols) + "]")
        lines += [f"{k} = {v}" for k, v in fields.items()]
        lines.append("END")
    elif style != "none":
        raise ValueError(f"unknown header style {style!r}")
    elif rec.synthetic:     # no header block: the label line of write_csv, which the reader takes as the label
        lines.append(SYNTHETIC_CSV_LINE)
    names = (["Time"] if time_column else []) + [n for n, _, _ in cols]
    units = (["s"] if time_column else []) + [u for _, u, _ in cols]
    if names_row:
        lines.append(delimiter.join(names))
        if units_row:
            lines.append(delimiter.join(units))
    with atomic_file(path, force=force, suffix=".txt.tmp") as tmp:
        fh, raw = _open_text_out(tmp, _compress_flag(path, gzip))
        try:
            if lines:
                fh.write((newline.join(lines) + newline).encode(encoding))
            elif encoding == "utf-8-sig":
                fh.write(b"\xef\xbb\xbf")
            body_encoding = "ascii" if encoding == "utf-8-sig" else encoding
            _write_numeric(fh, rec, cols, delimiter=delimiter, decimal=decimal, time_column=time_column,
                           precision=precision, newline=newline, encoding=body_encoding)
        finally:
            fh.close()
            raw.close()
    return path


def write_csv(rec, path, *, delimiter=",", decimal=".", unit="bar", units_row=False, decoration="[]",
              time_column=True, encoding="utf-8", gzip=None, precision=10, newline="\n", force=False,
              channels=None) -> Path:
    """Write a plain CSV: a header row (``time [s],P1 [bar],...``), optionally a units row, numbers.

    A synthetic recording's file starts with :data:`~pipeline._output.SYNTHETIC_CSV_LINE`, which the
    reader takes as its label (alone it is no header block: the file is still read as plain CSV).

    ``decoration`` is ``"[]"`` (``p [bar]``) or ``"()"`` (``p (bar)``); with
    ``units_row=True`` the names are undecorated and the units follow in a row.

    Parameters
    ----------
    rec : Recording
        The recording (SI).
    path : str or Path
        Output file; a ``.gz`` suffix (or ``gzip=True``) writes gzip-compressed text.
    delimiter : str, default ","
        Field delimiter.
    decimal : str, default "."
        Decimal mark, ``"."`` or ``","`` (a comma needs another delimiter).
    unit : str, default "bar"
        Pressure unit written for channels stored in Pa.
    units_row : bool, default False
        Undecorated names and a units row under them.
    decoration : {"[]", "()"}, default "[]"
        Brackets around the unit in the names row.
    time_column : bool, default True
        A first column ``time`` in s (``k / fs``).
    encoding : str, default "utf-8"
        Encoding of the names and units rows (the numbers are ASCII).
    gzip : bool, optional
        Compress; by default from the ``.gz`` suffix.
    precision : int, default 10
        Significant digits of the numbers.
    newline : str, default "\\n"
        Line end.
    force : bool, default False
        Overwrite an existing ``path``; without it an existing file is refused.
    channels : list of str, optional
        The channels to write, in order; all of ``rec.channel_names`` by default.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        A comma delimiter with a decimal comma (every number would split into two fields).
    OutputExistsError, UnsafeOutputError
        ``path`` exists and ``force`` is False, or is a path no output may replace
        (:func:`pipeline._output.check_output`).
    """
    if delimiter == "," and decimal == ",":
        raise ValueError("a comma delimiter needs a decimal point")
    path = Path(path)
    cols = _columns(rec, unit, channels)
    names = (["time"] if time_column else []) + [n for n, _, _ in cols]
    units = (["s"] if time_column else []) + [u for _, u, _ in cols]
    if units_row:
        head = [delimiter.join(names), delimiter.join(units)]
    else:
        lo, hi = decoration[0], decoration[1]
        head = [delimiter.join(f"{n} {lo}{u}{hi}" if u else n for n, u in zip(names, units))]
    if rec.synthetic:       # the reader takes this line as the label (a CSV has no other place for it)
        head.insert(0, SYNTHETIC_CSV_LINE)
    with atomic_file(path, force=force, suffix=".csv.tmp") as tmp:
        fh, raw = _open_text_out(tmp, _compress_flag(path, gzip))
        try:
            fh.write((newline.join(head) + newline).encode(encoding))
            _write_numeric(fh, rec, cols, delimiter=delimiter, decimal=decimal, time_column=time_column,
                           precision=precision, newline=newline, encoding="ascii")
        finally:
            fh.close()
            raw.close()
    return path


def write_h5_export(rec, path, *, layout="channels", unit="bar", rate_attr="sample_rate", time_dataset=False,
                    group="measurement", force=False, channels=None) -> Path:
    """Write an HDF5 export as other tools do (not drillproc's canonical layout).

    ``layout="channels"``: one 1-D dataset per channel in ``/<group>/``, ``unit``
    attribute on each, the rate attribute ``rate_attr`` on the group
    (``sample_rate``/``sampling_frequency``/``fs`` in Hz, or ``increment``/``dt`` in s).
    ``layout="matrix"``: one 2-D dataset ``/<group>/signals`` (samples x channels)
    with ``channel_names`` and ``units`` attributes and the rate on the dataset.
    ``time_dataset=True`` adds ``/<group>/time`` in s (and, with ``rate_attr=None``, no rate attribute).

    Parameters
    ----------
    rec : Recording
        The recording (SI).
    path : str or Path
        Output file.
    layout : {"channels", "matrix"}, default "channels"
        One dataset per channel, or one 2-D dataset.
    unit : str, default "bar"
        Pressure unit written for channels stored in Pa.
    rate_attr : str or None, default "sample_rate"
        Name of the rate attribute; an increment name (``increment``, ``dt``, ``delta_t``,
        ``wf_increment``) holds ``1 / fs`` in s, any other ``fs`` in Hz; None writes none.
    time_dataset : bool, default False
        Add a ``time`` dataset, s.
    group : str, default "measurement"
        The group holding the datasets.
    force : bool, default False
        Overwrite an existing ``path``; without it an existing file is refused.
    channels : list of str, optional
        The channels to write, in order; all of ``rec.channel_names`` by default.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OutputExistsError, UnsafeOutputError
        ``path`` exists and ``force`` is False, or is a path no output may replace
        (:func:`pipeline._output.check_output`).
    ValueError
        An unknown ``layout``.
    """
    import h5py

    path = Path(path)
    cols = _columns(rec, unit, channels)
    rate_value = None
    if rate_attr:
        rate_value = 1.0 / rec.fs if rate_attr.lower() in ("increment", "dt", "delta_t", "wf_increment") else rec.fs
    with atomic_file(path, force=force, suffix=".h5.tmp") as tmp:
        with h5py.File(tmp, "w") as h5:
            for k, v in rec.header.items():
                h5.attrs[str(k)] = str(v)
            if rec.synthetic:
                h5.attrs["synthetic"] = SYNTHETIC_NOTE
            grp = h5.create_group(group)
            if layout == "channels":
                for name, u, factor in cols:
                    ds = grp.create_dataset(name, shape=(rec.n_samples,), dtype="f8",
                                            chunks=(min(_CHUNK, rec.n_samples),))
                    for start in range(0, rec.n_samples, _CHUNK):
                        stop = min(start + _CHUNK, rec.n_samples)
                        ds[start:stop] = rec.get(name, start, stop) * factor
                    ds.attrs["unit"] = u
                if rate_attr:
                    grp.attrs[rate_attr] = rate_value
            elif layout == "matrix":
                ds = grp.create_dataset("signals", shape=(rec.n_samples, len(cols)), dtype="f8",
                                        chunks=(min(_CHUNK, rec.n_samples), len(cols)))
                for start in range(0, rec.n_samples, _CHUNK):
                    stop = min(start + _CHUNK, rec.n_samples)
                    ds[start:stop, :] = np.column_stack([rec.get(n, start, stop) * f for n, _, f in cols])
                ds.attrs["channel_names"] = [n for n, _, _ in cols]
                ds.attrs["units"] = [u for _, u, _ in cols]
                if rate_attr:
                    ds.attrs[rate_attr] = rate_value
            else:
                raise ValueError(f"unknown layout {layout!r}")
            if time_dataset:
                t = grp.create_dataset("time", data=np.arange(rec.n_samples, dtype=np.float64) / rec.fs)
                t.attrs["unit"] = "s"
    return path


def write_uff58(rec, path, *, binary=False, unit="bar", force=False, channels=None) -> Path:
    """Write one UFF dataset 58 (``binary=True``: 58b) per channel with pyuff, as Testlab's universal export.

    The abscissa increment is printed with 6 significant digits (``%13.5e``) as in
    real files, so the reader has to snap it to the nominal rate.

    Parameters
    ----------
    rec : Recording
        The recording (SI).
    path : str or Path
        Output file.
    binary : bool, default False
        Write binary 58b datasets instead of ASCII 58.
    unit : str, default "bar"
        Pressure unit written for channels stored in Pa.
    force : bool, default False
        Overwrite an existing ``path``; without it an existing file is refused.
    channels : list of str, optional
        The channels to write, in order; all of ``rec.channel_names`` by default.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OutputExistsError, UnsafeOutputError
        ``path`` exists and ``force`` is False, or is a path no output may replace
        (:func:`pipeline._output.check_output`).
    """
    import pyuff

    path = Path(path)
    cols = _columns(rec, unit, channels)
    x = np.arange(rec.n_samples, dtype=np.float64) / rec.fs
    sets = []
    for i, (name, u, factor) in enumerate(cols):
        sets.append(pyuff.prepare_58(
            binary=1 if binary else 0, id1=name, id2="drillproc export",
            id3=rec.start_time or "NONE", id4="SYNTHETIC" if rec.synthetic else "NONE", id5="NONE",
            func_type=1, rsp_ent_name=name, rsp_node=i + 1, rsp_dir=1, ref_ent_name="NONE", ref_node=0, ref_dir=0,
            abscissa_spacing=1, abscissa_spec_data_type=17, abscissa_axis_units_lab="s",
            ordinate_spec_data_type=15 if u == unit else 0, ordinate_axis_units_lab=u,
            orddenom_spec_data_type=0, orddenom_axis_units_lab="NONE", z_axis_spec_data_type=0,
            z_axis_axis_units_lab="NONE",
            data=rec.get(name) * factor, x=x))
    with atomic_file(path, force=force, suffix=".uff.tmp") as tmp:
        os.unlink(tmp)
        # pyuff truncates a binary (58b) file written in 'overwrite' mode after its header and leaves
        # handles to the garbage collector: append to a fresh file and collect inside the filter.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ResourceWarning)
            pyuff.UFF(str(tmp)).write_sets(sets, mode="add")
            gc.collect()
    return path


def write_mat(rec, path, *, unit="bar", grouped=True, var="Signal", force=False, channels=None, version="5",
              compression=None) -> Path:
    """Write a Testlab-style MATLAB export: v5 with ``scipy.io.savemat``, or v7.3 (HDF5) with h5py.

    ``grouped=True``: one struct ``Signal`` whose ``y_values.values`` is
    (n_samples, n_channels) and ``function_record.name`` a cell of names (all
    channels must share a unit); ``grouped=False``: ``Signal_0``, ``Signal_1`` ...
    one per channel. A ``File_Header`` struct carries the header fields.

    ``version="7.3"`` writes the same variables the way MATLAB's ``save -v7.3`` lays them out
    (see :func:`_write_mat73`), the sample data chunk by chunk (memory stays bounded);
    ``compression="gzip"`` deflates the values as MATLAB does by default.

    Parameters
    ----------
    rec : Recording
        The recording (SI).
    path : str or Path
        Output file.
    unit : str, default "bar"
        Pressure unit written for channels stored in Pa.
    grouped : bool, default True
        One struct for all channels (they must share a unit), else one struct per channel.
    var : str, default "Signal"
        Name of the struct (``Signal``), or prefix of the per-channel structs (``Signal_0`` ...).
    version : {"5", "7.3"}, default "5"
        MAT-file version.
    compression : str, optional
        HDF5 filter of the v7.3 values (``"gzip"``); ignored for v5.
    force : bool, default False
        Overwrite an existing ``path``; without it an existing file is refused.
    channels : list of str, optional
        The channels to write, in order; all of ``rec.channel_names`` by default.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OutputExistsError, UnsafeOutputError
        ``path`` exists and ``force`` is False, or is a path no output may replace
        (:func:`pipeline._output.check_output`).
    ValueError
        ``grouped`` with channels of several units, or an unknown ``version``.
    """
    path = Path(path)
    cols = _columns(rec, unit, channels)
    if grouped and len({u for _, u, _ in cols}) != 1:
        raise ValueError(f"grouped .mat export needs one unit for all channels, got {sorted({u for _, u, _ in cols})}")
    if version not in ("5", "7.3"):
        raise ValueError(f"unknown MATLAB file version {version!r} (5 or 7.3)")

    def struct(names, units, values):
        """The Testlab signal struct (``x_values``, ``y_values``, ``function_record``) of some channels.

        Parameters
        ----------
        names : list of str
            The channel names (a cell of names when several).
        units : list of str
            Their written units (the first is used).
        values : list of tuple of (str, float)
            ``(channel, factor from stored unit)``: the sample data, read from ``rec`` when written.

        Returns
        -------
        dict
        """
        names_cell = np.empty(len(names), dtype=object)
        names_cell[:] = names
        return {
            "x_values": {"start_value": 0.0, "increment": 1.0 / rec.fs, "number_of_values": rec.n_samples,
                         "quantity": {"label": "s", "quantity_terms": {"unit": {"label": "s"}}}},
            "y_values": {"values": values,
                         "quantity": {"label": "Pressure" if units[0] == unit else units[0],
                                      "quantity_terms": {"unit": {"label": units[0]}},
                                      "unit_transformation": {"factor": 1.0, "offset": 0.0}}},
            "function_record": {"name": names_cell if len(names) > 1 else names[0], "type": "Time"},
        }

    # the sample data as (channels it holds, [(name, factor)]) - read from rec when written
    content = {}
    if grouped:
        content[var] = struct([n for n, _, _ in cols], [u for _, u, _ in cols], [(n, f) for n, _, f in cols])
    else:
        for i, (name, u, f) in enumerate(cols):
            content[f"{var}_{i}"] = struct([name], [u], [(name, f)])
    file_header = {str(k).replace(" ", "_"): str(v) for k, v in rec.header.items()}
    if rec.synthetic:
        file_header["Synthetic"] = SYNTHETIC_NOTE
    if file_header:
        content["File_Header"] = file_header
    if version == "7.3":
        with atomic_file(path, force=force, suffix=".mat.tmp") as tmp:
            _write_mat73(rec, tmp, content, compression=compression)
        return path
    from scipy.io import savemat

    for sig in content.values():
        if "y_values" in sig:
            chans = sig["y_values"]["values"]
            sig["y_values"]["values"] = np.column_stack([rec.get(n) * f for n, f in chans]) if len(chans) > 1 \
                else rec.get(chans[0][0]) * chans[0][1]
    with atomic_file(path, force=force, suffix=".mat.tmp") as tmp:
        with open(tmp, "wb") as fh:
            savemat(fh, content, do_compression=False, oned_as="column")
    return path


def _mat73_userblock() -> bytes:
    """MATLAB's 512-byte v7.3 header: 116 bytes of text (space-padded), 8 zero bytes (no subsystem
    offset), version 0x0200 and the endian indicator 'IM', then zeros up to the HDF5 superblock."""
    import time

    text = (f"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: {time.strftime('%a %b %d %H:%M:%S %Y')} "
            "HDF5 schema 1.00 .").encode("ascii")
    head = bytearray(512)
    head[:116] = (text + b" " * 116)[:116]
    head[124:128] = b"\x00\x02IM"
    return bytes(head)


def _mat73_text_attr(obj, name: str, text: str) -> None:
    """A scalar ASCII string attribute as MATLAB writes ``MATLAB_class``: fixed length, no padding
    byte, null-terminated string type (``H5T_STR_NULLTERM``; h5py's default is null-padded). A
    reader that reads it as a C string of the stored size (matio does) would get ``doubl`` from a
    null-padded ``double``."""
    import h5py

    data = text.encode("ascii")
    tid = h5py.h5t.C_S1.copy()                    # H5T_C_S1: null-terminated
    tid.set_size(max(len(data), 1))
    aid = h5py.h5a.create(obj.id, name.encode("ascii"), tid, h5py.h5s.create(h5py.h5s.SCALAR))
    aid.write(np.array(data, dtype=f"S{max(len(data), 1)}"), mtype=tid)


def _mat73_fields_attr(group, names) -> None:
    """The ``MATLAB_fields`` attribute as MATLAB writes it: one variable-length sequence of 1-byte
    null-terminated strings per field name. h5py would write null-padded 1-byte strings, and
    converting those to MATLAB's type empties them, so the sequences are written in the file's
    own type from a buffer of ``hvl_t`` records (length, pointer) over the encoded names."""
    import h5py

    base = h5py.h5t.C_S1.copy()
    base.set_size(1)
    vlen = h5py.h5t.vlen_create(base)
    chars = [np.frombuffer(n.encode("ascii"), dtype="S1").copy() for n in names]    # kept alive while written
    hvl = np.array([(c.size, c.ctypes.data) for c in chars], dtype=[("len", np.uintp), ("p", np.uintp)])
    aid = h5py.h5a.create(group.id, b"MATLAB_fields", vlen, h5py.h5s.create_simple((len(names),)))
    aid.write(hvl, mtype=vlen)
    del chars


def _write_mat73(rec, path, content, *, compression=None) -> None:
    """Write ``content`` ({variable: dict / str / number / 1-D object array / [(name, factor)]}) as
    MATLAB v7.3 does: a 512-byte userblock; structs as groups with ``MATLAB_class`` 'struct' and a
    ``MATLAB_fields`` attribute, each field with an ``H5PATH`` attribute naming the struct's group
    (as hdf5storage, which is checked against MATLAB, writes it); ``MATLAB_class`` and ``H5PATH``
    as fixed-length null-terminated strings, as in MATLAB's files; numbers as ``double`` datasets in reversed dimension order (a scalar
    (1, 1), an n-by-k matrix (k, n)); strings as ``uint16`` UTF-16 ``char`` datasets of shape (n, 1)
    (``MATLAB_int_decode`` 2, an empty one ``MATLAB_empty`` with its dimensions as data); cells as
    reference datasets into ``/#refs#``. A ``[(name, factor)]`` list is the sample data of those
    channels: an n_samples-by-n_channels double matrix, HDF5 shape (n_channels, n_samples), written
    chunk by chunk from ``rec``.
    """
    import h5py

    n = rec.n_samples
    with h5py.File(path, "w", userblock_size=512) as h5:
        counter = [0]

        def ref_name():
            k, name = counter[0], ""
            counter[0] += 1
            while True:                                  # a, b, ..., z, ba, bb ... as MATLAB names them
                name = chr(ord("a") + k % 26) + name
                k //= 26
                if k == 0:
                    return name

        def cls(obj, name):
            """Set the ``MATLAB_class`` attribute of ``obj`` to ``name``.

            Parameters
            ----------
            obj : h5py.Group or h5py.Dataset
            name : str
                The MATLAB class (``"struct"``, ``"double"``, ``"char"``, ``"cell"``).
            """
            _mat73_text_attr(obj, "MATLAB_class", name)

        def put(group, name, value):
            """Write ``value`` as the MATLAB variable or field ``name`` of ``group`` (see :func:`_write_mat73`).

            Parameters
            ----------
            group : h5py.Group
                The parent (the file, a struct's group or ``/#refs#``).
            name : str
                The variable or field name.
            value : dict, str, ndarray of object, list of tuple of (str, float), or number
                Struct, string, 1-D cell, sample data of channels, or a scalar.
            """
            if isinstance(value, dict):
                g = group.create_group(name)
                cls(g, "struct")
                _mat73_fields_attr(g, list(value))
                for key, v in value.items():
                    put(g, key, v)
                    _mat73_text_attr(g[key], "H5PATH", g.name)      # each field names its struct
            elif isinstance(value, str):
                if value == "":
                    ds = group.create_dataset(name, data=np.array([0, 0], dtype=np.uint64))
                    cls(ds, "char")
                    ds.attrs["MATLAB_empty"] = np.uint8(1)
                else:
                    codes = np.frombuffer(value.encode("utf-16-le"), dtype="<u2").reshape(-1, 1)
                    ds = group.create_dataset(name, data=codes)
                    cls(ds, "char")
                    ds.attrs["MATLAB_int_decode"] = np.int32(2)
            elif isinstance(value, np.ndarray) and value.dtype == object:      # a 1-D cell, n-by-1 as savemat
                refs_group = h5.require_group("#refs#")
                refs = np.empty((1, value.size), dtype=h5py.ref_dtype)
                for i, item in enumerate(value):
                    key = ref_name()
                    put(refs_group, key, item)
                    refs[0, i] = refs_group[key].ref
                ds = group.create_dataset(name, data=refs)
                cls(ds, "cell")
            elif isinstance(value, list):                                      # the sample data
                k = len(value)
                chunk = min(_CHUNK, n)
                ds = group.create_dataset(name, shape=(k, n), dtype="f8", chunks=(k, chunk),
                                          compression=compression)
                cls(ds, "double")
                for start in range(0, n, _CHUNK):
                    stop = min(start + _CHUNK, n)
                    ds[:, start:stop] = np.vstack([rec.get(ch, start, stop) * f for ch, f in value])
            else:
                ds = group.create_dataset(name, data=np.array([[float(value)]], dtype=np.float64))
                cls(ds, "double")

        for var, value in content.items():
            put(h5, var, value)
    with open(path, "r+b") as fh:
        fh.write(_mat73_userblock())


__all__ = ["write_testlab_text", "write_csv", "write_h5_export", "write_uff58", "write_mat", "SYNTHETIC_NOTE"]
