"""Reader for drillproc's own HDF5 recording (the canonical format)."""

from __future__ import annotations

import json

from .._resources import validate
from ..errors import WORDS, FormatError, worded
from ..recording import FORMAT_NAME, ChannelInfo, Recording
from ._common import RATE_RANGE_HZ, plausible_rate

NAME = "drillproc-h5"
DESCRIPTION = "drillproc canonical HDF5 recording"


def sniff(path) -> bool:
    """True for an HDF5 file whose ``drillproc_format`` attribute names the canonical format.

    Parameters
    ----------
    path : str or Path
        The file to probe.

    Returns
    -------
    bool
        False also for a file that cannot be opened.
    """
    try:
        import h5py

        if not h5py.is_hdf5(path):
            return False
        with h5py.File(path, "r") as h5:
            return h5.attrs.get("drillproc_format") == FORMAT_NAME
    except (OSError, ValueError):
        return False


def read(path, **options) -> Recording:
    """Open a canonical recording; channels are read lazily by slice until ``close()``.

    Parameters
    ----------
    path : str or Path
        A canonical drillproc ``.h5`` recording.
    **options
        Accepted for the registry's common signature and ignored (:func:`pipeline.io.read` refuses
        options that would change a canonical recording).

    Returns
    -------
    Recording
        Backed by the open HDF5 file (channels are h5py datasets); close it with ``rec.close()``
        or use it as a context manager.

    Raises
    ------
    FormatError
        Not readable HDF5, not a drillproc recording, damaged metadata (invalid JSON, schema
        violation, implausible sample rate) or a channel missing or of the wrong length.
    """
    import h5py

    try:
        h5 = h5py.File(path, "r")
    except OSError as exc:
        raise FormatError(f"{path}: not a readable HDF5 file ({exc}); it may be truncated or not HDF5 at all. "
                          "Check the file (or re-run drillproc ingest on the source).") from None
    try:
        raw = h5.attrs.get("metadata")
        if raw is None and h5.attrs.get("drillproc_format") != FORMAT_NAME:
            raise FormatError(f"{path}: an HDF5 file but not a drillproc recording (no drillproc_format = "
                              f"'{FORMAT_NAME}' attribute). Convert it with drillproc ingest.")
        if raw is None:
            raise FormatError(f"{path}: drillproc recording without a 'metadata' attribute; "
                              "the file is damaged. Re-run drillproc ingest on the source.")
        try:
            meta = json.loads(raw)
        except ValueError as exc:
            raise FormatError(f"{path}: the 'metadata' attribute is not valid JSON ({exc}); the file is damaged. "
                              "Re-run drillproc ingest on the source.") from None
        validate(meta, "recording", what=str(path))
        fs = meta["sample_rate_hz"]
        if not plausible_rate(fs):
            raise worded(FormatError, lambda w: f"{path}: sample_rate_hz = {fs:g} in the metadata is outside "
                         f"{RATE_RANGE_HZ[0]:g}-{RATE_RANGE_HZ[1]:g} Hz; the file is damaged. "
                         + ("Re-run drillproc ingest on the source (with --fs if its rate is wrong)."
                            if w is WORDS["cli"] else
                            "Ingest the source again (pipeline.ingest.ingest, with fs= if its rate is wrong)."))
        info = [ChannelInfo(**ch) for ch in meta["channels"]]
        channels = {}
        for ch in info:
            if f"channels/{ch.name}" not in h5:
                raise FormatError(f"{path}: channel '{ch.name}' is listed in the metadata but "
                                  f"/channels/{ch.name} is missing; the file is damaged. "
                                  "Re-run drillproc ingest on the source.")
            ds = h5["channels"][ch.name]
            if ds.ndim != 1 or ds.shape[0] != meta["n_samples"]:
                raise FormatError(f"{path}: channel '{ch.name}' holds {ds.shape} samples but the metadata says "
                                  f"n_samples = {meta['n_samples']}; the file is damaged. "
                                  "Re-run drillproc ingest on the source.")
            channels[ch.name] = ds
        events = {name: ds[()] for name, ds in h5["events"].items()} if "events" in h5 else {}
        return Recording(channels, meta["sample_rate_hz"], info, start_time=meta.get("start_time"),
                         header=meta["header"], provenance=meta["provenance"], history=meta["history"],
                         synthetic=meta["synthetic"], events=events, _h5file=h5)
    except BaseException:
        h5.close()
        raise
