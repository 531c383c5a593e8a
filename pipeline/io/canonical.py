"""Reader for drillproc's own HDF5 recording (the canonical format)."""

from __future__ import annotations

import json

from .._resources import validate
from ..errors import FormatError
from ..recording import FORMAT_NAME, ChannelInfo, Recording

NAME = "drillproc-h5"
DESCRIPTION = "drillproc canonical HDF5 recording"


def sniff(path) -> bool:
    try:
        import h5py

        if not h5py.is_hdf5(path):
            return False
        with h5py.File(path, "r") as h5:
            return h5.attrs.get("drillproc_format") == FORMAT_NAME
    except (OSError, ValueError):
        return False


def read(path, **options) -> Recording:
    """Open a canonical recording; channels are read lazily by slice until ``close()``."""
    import h5py

    h5 = h5py.File(path, "r")
    try:
        raw = h5.attrs.get("metadata")
        if raw is None:
            raise FormatError(f"{path}: drillproc recording without a 'metadata' attribute; "
                              "the file is damaged. Re-run drillproc ingest on the source.")
        meta = json.loads(raw)
        validate(meta, "recording", what=str(path))
        info = [ChannelInfo(**ch) for ch in meta["channels"]]
        channels = {}
        for ch in info:
            if f"channels/{ch.name}" not in h5:
                raise FormatError(f"{path}: channel '{ch.name}' is listed in the metadata but "
                                  f"/channels/{ch.name} is missing; the file is damaged. "
                                  "Re-run drillproc ingest on the source.")
            channels[ch.name] = h5["channels"][ch.name]
        events = {name: ds[()] for name, ds in h5["events"].items()} if "events" in h5 else {}
        return Recording(channels, meta["sample_rate_hz"], info, start_time=meta.get("start_time"),
                         header=meta["header"], provenance=meta["provenance"], history=meta["history"],
                         synthetic=meta["synthetic"], events=events, _h5file=h5)
    except BaseException:
        h5.close()
        raise
