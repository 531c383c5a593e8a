"""The reader contract, run against every registered format (ObsPy-style ``test_is_format``)."""

import numpy as np
import pytest

from pipeline import read, supported_formats
from pipeline.io import READERS, _module, detect_format
from pipeline.io import writers
from pipeline.recording import Recording, file_sha256

from io_samples import FS, VARIANTS, make_recording, sample_format, write_sample

FORMATS = supported_formats()
#: every registered format's sample, and the second layouts of some (MATLAB v7.3 beside v5)
SAMPLES = FORMATS + list(VARIANTS)


@pytest.fixture(scope="module")
def samples(tmp_path_factory):
    rec = make_recording()
    out = {}
    for name in SAMPLES:
        folder = tmp_path_factory.mktemp(name)
        out[name] = write_sample(name, rec, folder)
    return rec, out


def test_every_registered_format_has_a_sample():
    assert list(READERS)[0] == "drillproc-h5"
    assert set(FORMATS) == {"drillproc-h5", "testlab-text", "csv", "hdf5-export", "uff", "mat"}


@pytest.mark.parametrize("sample", SAMPLES)
def test_reader_contract(sample, samples):
    ref, paths = samples
    path = paths[sample]
    fmt = sample_format(sample)
    assert _module(fmt).sniff(path)
    assert detect_format(path) == fmt
    with read(path) as rec:
        assert rec.fs == FS
        assert rec.n_samples == ref.n_samples
        assert rec.channel_names == ["P1", "P2", "P3", "P4", "flow"]
        for name in ("P1", "P2", "P3", "P4"):
            assert rec.info[name].unit == "Pa"
            np.testing.assert_allclose(rec[name], ref[name], rtol=1e-9)
        assert rec.info["flow"].unit == "l/min"
        np.testing.assert_allclose(rec["flow"], ref["flow"], rtol=1e-9)
        # every format carries the synthetic label back (plain CSV on its '# SYNTHETIC DATA' first line)
        assert rec.synthetic
        if fmt != "drillproc-h5":
            assert rec.info["P2"].original_unit == "bar"
            assert rec.info["P2"].source_name in ("P2", "P2 [bar]")
            prov = rec.provenance
            assert prov["format"] == fmt
            assert prov["source_file"] == path.name
            assert prov["source_size_bytes"] == path.stat().st_size
            assert prov["source_sha256"] == file_sha256(path)
            assert prov["channel_mapping"]["P1"] == rec.info["P1"].source_name
            assert prov["sample_rate"]["sample_rate_hz"] == FS


@pytest.mark.parametrize("sample", [f for f in SAMPLES if f != "drillproc-h5"])
def test_checksum_is_one_pass_in_a_worker_thread(sample, samples, monkeypatch):
    import threading

    from pipeline.io import _common

    path = samples[1][sample]
    threads = []

    def spy(p, **kw):
        threads.append(threading.current_thread().name)
        return file_sha256(p, **kw)

    monkeypatch.setattr(_common, "file_sha256", spy)
    with read(path) as rec:
        assert rec.provenance["source_sha256"] == file_sha256(path)
    assert len(threads) == 1 and threads[0].startswith("drillproc-sha256")


@pytest.mark.parametrize("detector", FORMATS)
def test_no_detector_claims_another_formats_sample(detector, samples):
    _, paths = samples
    sniff = _module(detector).sniff
    for name, path in paths.items():
        assert sniff(path) == (sample_format(name) == detector), f"{detector}.sniff on the {name} sample"


def test_detectors_refuse_foreign_files(tmp_path):
    (tmp_path / "notes.md").write_text("# Notes\n\nNothing numeric here, just prose.\n")
    (tmp_path / "blob.bin").write_bytes(bytes(range(256)) * 8)
    for f in ("notes.md", "blob.bin"):
        for fmt in FORMATS:
            assert not _module(fmt).sniff(tmp_path / f)


def test_same_signal_in_every_format_ingests_to_the_same_recording(tmp_path):
    from pipeline.ingest import ingest

    rec = make_recording(n=1200, extra=False)
    variants = {
        "text-tab": lambda p: writers.write_testlab_text(rec, p / "a.txt"),
        "text-semicolon-comma-latin1": lambda p: writers.write_testlab_text(
            rec, p / "b.txt", delimiter=";", decimal=",", encoding="latin-1", unit="MPa"),
        "text-begin-end-gz": lambda p: writers.write_testlab_text(
            rec, p / "c.txt.gz", style="begin-end", names_row=False, time_column=False, newline="\r\n"),
        "text-whitespace-bom": lambda p: writers.write_testlab_text(rec, p / "d.txt", delimiter=" ",
                                                                    encoding="utf-8-sig", unit="psi"),
        "csv": lambda p: writers.write_csv(rec, p / "e.csv", unit="kPa"),
        "csv-units-row": lambda p: writers.write_csv(rec, p / "f.csv", units_row=True, delimiter=";"),
        "h5-channels": lambda p: writers.write_h5_export(rec, p / "g.h5", rate_attr="sampling_frequency"),
        "h5-matrix": lambda p: writers.write_h5_export(rec, p / "h.h5", layout="matrix", rate_attr="increment"),
        "h5-time": lambda p: writers.write_h5_export(rec, p / "i.h5", rate_attr=None, time_dataset=True),
        "uff-ascii": lambda p: writers.write_uff58(rec, p / "j.uff"),
        "uff-binary": lambda p: writers.write_uff58(rec, p / "k.uff", binary=True),
        "mat-grouped": lambda p: writers.write_mat(rec, p / "l.mat", unit="MPa"),
        "mat-single": lambda p: writers.write_mat(rec, p / "m.mat", grouped=False),
        "mat73-grouped": lambda p: writers.write_mat(rec, p / "n.mat", unit="psi", version="7.3"),
        "mat73-single-gzip": lambda p: writers.write_mat(rec, p / "o.mat", grouped=False, version="7.3",
                                                         compression="gzip"),
    }
    results = {}
    for name, write in variants.items():
        folder = tmp_path / name
        folder.mkdir()
        src = write(folder)
        with ingest(src, folder / "out.h5") as out:
            results[name] = ({n: out[n] for n in out.channel_names}, out.fs, out.n_samples)
    for name, (channels, fs, n) in results.items():
        assert fs == FS, name
        assert n == rec.n_samples, name
        assert list(channels) == ["P1", "P2", "P3", "P4"], name
        for ch in channels:
            np.testing.assert_allclose(channels[ch], rec[ch], rtol=1e-6, err_msg=f"{name} {ch}")


def test_the_csv_writer_refuses_a_decimal_comma_with_a_comma_delimiter(tmp_path):
    """As write_testlab_text does: '1,5,2,5' cannot be read back (it wrote such a file)."""
    with pytest.raises(ValueError, match="a comma delimiter needs a decimal point"):
        writers.write_csv(make_recording(n=20), tmp_path / "c.csv", delimiter=",", decimal=",")
    assert not (tmp_path / "c.csv").exists()
    writers.write_csv(make_recording(n=20), tmp_path / "s.csv", delimiter=";", decimal=",")
    assert "," in (tmp_path / "s.csv").read_text().splitlines()[2]        # the label line, the names, data


@pytest.mark.parametrize("write", ["csv", "text-no-header"])
def test_a_synthetic_recording_written_as_plain_text_reads_back_synthetic(tmp_path, write):
    """writers.write_csv and write_testlab_text(style="none") wrote a synthetic recording with no label, so
    that it read back as a measurement (sessions 10-21 listed it as left alone): they now start with
    drillproc's '# SYNTHETIC DATA' line, which alone is no header block, so the file is still a plain CSV."""
    from pipeline._output import SYNTHETIC_CSV_LINE

    rec = make_recording(n=200, extra=False)
    measured = Recording({k: rec[k] for k in rec.channel_names}, rec.fs, [rec.info[k] for k in rec.channel_names],
                         synthetic=False)
    paths = {}
    for tag, r in (("syn", rec), ("meas", measured)):
        p = tmp_path / f"{tag}.csv"
        if write == "csv":
            writers.write_csv(r, p)
        else:
            writers.write_testlab_text(r, p, style="none", delimiter=",")
        paths[tag] = p
    first = paths["syn"].read_text().splitlines()[0]
    assert first == SYNTHETIC_CSV_LINE
    assert not paths["meas"].read_text().startswith("#")
    for tag, want in (("syn", True), ("meas", False)):
        assert detect_format(paths[tag]) == "csv"
        with read(paths[tag]) as back:
            assert back.synthetic is want
            assert back.n_samples == 200
            np.testing.assert_allclose(back["P2"], rec["P2"], rtol=1e-9)
