"""Constructed recordings, one sample file per registered format, and the CLI runner (shared by the
test_io_* and ingest modules)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from click.testing import CliRunner

from pipeline import Recording
from pipeline.cli import main
from pipeline.io import writers

FS = 204800.0
THIRD_PARTY = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "third_party" / "pyuff"


def run(*args):
    """``drillproc ARGS`` in-process; the click result."""
    return CliRunner().invoke(main, [str(a) for a in args])


def one_line_error(result, code=2):
    """The single ``drillproc: error:`` line of a failed command (asserted: exit code, one line, no traceback)."""
    assert result.exit_code == code, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("drillproc: error:"), result.output
    assert "Traceback" not in result.output
    return lines[0]


def make_recording(n: int = 1500, fs: float = FS, extra: bool = True) -> Recording:
    """Four pressures (8-12 MPa sines of different frequencies) and an optional flow channel [l/min]."""
    t = np.arange(n) / fs
    channels = {f"P{i}": 1.0e7 + 2.0e6 * np.sin(2 * np.pi * 700.0 * i * t + i) for i in range(1, 5)}
    infos = None
    if extra:
        from pipeline import ChannelInfo

        channels["flow"] = 120.0 + 5.0 * np.cos(2 * np.pi * 50.0 * t)
        infos = [ChannelInfo(n_, "Pa") for n_ in ("P1", "P2", "P3", "P4")] + [ChannelInfo("flow", "l/min")]
    return Recording(channels, fs, infos, header={"Project": "rig A", "Run": "7", "Oil temperature": "50 degC"},
                     synthetic=True)


#: samples of a registered format in a second layout the reader must also take: sample name -> format
VARIANTS = {"mat-v7.3": "mat"}


def sample_format(name: str) -> str:
    """The registered format of the sample ``name`` (a format, or a key of :data:`VARIANTS`)."""
    return VARIANTS.get(name, name)


def write_sample(fmt: str, rec: Recording, folder: Path) -> Path:
    """Write ``rec`` in format ``fmt`` (or the layout named in :data:`VARIANTS`) into ``folder``; return the path."""
    folder = Path(folder)
    if fmt == "drillproc-h5":
        return rec.write(folder / "sample.h5")
    if fmt == "testlab-text":
        return writers.write_testlab_text(rec, folder / "sample.txt")
    if fmt == "csv":
        return writers.write_csv(rec, folder / "sample.csv")
    if fmt == "hdf5-export":
        return writers.write_h5_export(rec, folder / "sample_export.h5")
    if fmt == "uff":
        return writers.write_uff58(rec, folder / "sample.uff")
    if fmt == "mat":
        return writers.write_mat(rec, folder / "sample.mat", grouped=False)
    if fmt == "mat-v7.3":
        return writers.write_mat(rec, folder / "sample_v73.mat", grouped=False, version="7.3")
    raise KeyError(fmt)
