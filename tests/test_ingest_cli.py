"""``drillproc ingest`` and ``drillproc info`` from the command line (click's CliRunner)."""

import gzip
import json
import re
import warnings

import h5py
import numpy as np
import pytest

from pipeline import read, supported_formats
from pipeline.errors import DataError, DrillprocWarning
from pipeline.ingest import ingest
from pipeline.io import writers

from io_samples import THIRD_PARTY, make_recording, one_line_error, run, write_sample

HEADER = "Project\tRig A\nSampling frequency\t204800 Hz\nTime\tp_front [bar]\tp_rear [bar]\n"


def text_export(path, n=30, body=None):
    body = body or "".join(f"{i / 204800:.10g}\t{100 + i}\t{150 + i}\n" for i in range(n))
    path.write_text(HEADER + body)
    return path


def test_ingest_writes_canonical_file_and_prints_the_mapping(tmp_path):
    src = text_export(tmp_path / "run.txt")
    before = src.read_bytes()
    out = tmp_path / "run.h5"
    result = run("ingest", src, "-o", out)
    assert result.exit_code == 0, result.output
    assert "P1       <- 'p_front [bar]' [bar -> Pa] by name" in result.output
    assert "pressure channels found: P1, P2; not found: P3, P4" in result.output
    assert src.read_bytes() == before
    with h5py.File(out, "r") as h5:
        assert h5.attrs["drillproc_format"] == "drillproc-recording"
        meta = json.loads(h5.attrs["metadata"])
        assert h5["channels/P2"].chunks is not None and h5["channels/P2"].attrs["original_unit"] == "bar"
        # the root's copies of the flag and the rate, as Recording.write gives them (ingest did not: session 25)
        assert bool(h5.attrs["synthetic"]) is meta["synthetic"]
        assert float(h5.attrs["sample_rate_hz"]) == meta["sample_rate_hz"]
    assert meta["provenance"]["source_file"] == "run.txt"
    assert meta["provenance"]["channel_mapping"] == {"P1": "p_front [bar]", "P2": "p_rear [bar]"}
    assert meta["history"][-1]["function"] == "ingest"
    assert meta["header"]["Project"] == "Rig A"
    with read(out) as rec:
        np.testing.assert_allclose(rec["P2"], (150 + np.arange(30)) * 1e5)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")], "temporary file left behind"


def test_existing_output_is_refused_without_force(tmp_path):
    src = text_export(tmp_path / "run.txt")
    out = tmp_path / "run.h5"
    out.write_bytes(b"keep me")
    line = one_line_error(run("ingest", src, "-o", out))
    assert "already exists" in line and "--force" in line
    assert out.read_bytes() == b"keep me"
    assert run("ingest", src, "-o", out, "--force").exit_code == 0
    with read(out) as rec:
        assert rec.n_samples == 30


def test_failed_ingest_leaves_no_output(tmp_path):
    body = "".join(f"{i / 204800:.10g}\t{100 + i}\t{'abc' if i == 7 else 150}\n" for i in range(20))
    src = text_export(tmp_path / "bad.txt", body=body)
    line = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5"))
    assert "line 11, column 3 ('p_rear [bar]'): 'abc' is not a number" in line
    assert list(tmp_path.iterdir()) == [src]


def test_debug_shows_the_traceback(tmp_path):
    src = text_export(tmp_path / "bad.txt", body="0\t1\t2\n0\t1\t2\n0\t1\t2\n")
    result = run("ingest", src, "-o", tmp_path / "o.h5", "--debug")
    assert result.exit_code != 0 and result.exception is not None
    assert "time not increasing at line 5 (0 s after 0 s; a repeated row)" in str(result.exception)


def test_channel_unit_fs_options(tmp_path):
    src = tmp_path / "x.csv"
    src.write_text("a,b,c [MPa]\n" + "".join(f"{i},{2 * i},{3 * i}\n" for i in range(10)))
    out = tmp_path / "x.h5"
    result = run("ingest", src, "-o", out, "--channel", "P1=A", "--channel", "P3=c", "--unit", "P1=bar",
                 "--fs", "51200")
    assert result.exit_code == 0, result.output
    assert "P1       <- 'a' [bar -> Pa] by --channel" in result.output
    assert "b        <- 'b' [no unit] kept under its own name" in result.output
    with read(out) as rec:
        assert rec.fs == 51200.0
        np.testing.assert_allclose(rec["P1"], np.arange(10) * 1e5)
        np.testing.assert_allclose(rec["P3"], 3 * np.arange(10) * 1e6)
        assert rec.provenance["options"]["channel_map"] == {"P1": "A", "P3": "c"}


def test_malformed_assignment(tmp_path):
    src = text_export(tmp_path / "run.txt")
    line = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5", "--channel", "P1"))
    assert "expected NAME=VALUE" in line


@pytest.mark.parametrize("option, first, second", [("--unit", "P1=bar", "p1=psi"),
                                                   ("--channel", "P1=p_front", "P1=p_rear")])
def test_a_channel_given_twice_is_refused(tmp_path, option, first, second):
    # the last one won without a word (P1 stored in psi, or the rear chamber's column as P1)
    src = text_export(tmp_path / "run.txt")
    out = tmp_path / "o.h5"
    line = one_line_error(run("ingest", src, "-o", out, option, first, option, second))
    assert f"{option} '{first}' and {option} '{second}' both name channel" in line and "once" in line
    assert not out.exists()


def test_require(tmp_path):
    src = text_export(tmp_path / "run.txt")
    line = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5", "--require", "P1,P2,P3"))
    assert "required channel P3 not found; channels there: 'p_front [bar]', 'p_rear [bar]'" in line
    assert run("ingest", src, "-o", tmp_path / "o.h5", "--require", "P1,P2").exit_code == 0
    # as channel names match, case-insensitively ('--require p1,p2' found nothing: audit)
    assert run("ingest", src, "-o", tmp_path / "o2.h5", "--require", "p1,p2").exit_code == 0


@pytest.mark.parametrize("case,content,message", [
    ("empty", b"", "is empty (0 bytes)"),
    ("unknown", b"hello world\nthis is prose\n", "not in a recognised format. Supported formats: drillproc-h5, mat"),
    ("no-rate", b"P1 [bar],P2 [bar]\n1,2\n3,4\n", "no sample rate found"),
    ("unit", b"time [s],P1 [furlong]\n0,1\n0.1,2\n", "Known units: Pa, kPa, MPa, GPa, bar, mbar, psi"),
    ("rate", b"Sampling frequency\t1000 Hz\nTime\tP1 [bar]\n0\t1\n0.002\t2\n0.004\t3\n", "more than 0.1 % apart"),
    ("time", b"Time [s],P1 [bar]\n0,1\n0.1,2\n0.05,3\n0.3,4\n", "time not increasing at line 4"),
    ("empty-cell", b"Time [s],P1 [bar]\n0,1\n0.1,\n0.2,3\n", "line 3, column 2 ('P1 [bar]'): empty cell"),
    ("nan", b"Time [s],P1 [bar]\n0,1\n0.1,NaN\n0.2,3\n", "channel P1 has 1 missing (NaN) sample at sample 1"),
    ("ambiguous", b"Time [s],P1 [bar],front [bar]\n0,1,1\n0.1,2,2\n", "P1 is ambiguous"),
    ("missing-map", b"Time [s],P1 [bar]\n0,1\n0.1,2\n", "no column 'rear'"),
    ("units-row", b"Sampling frequency\t10 Hz\nTime\tP1\tP2\ns\tfurlong\tfurlong\n0\t1\t2\n0.1\t2\t3\n0.2\t3\t4\n",
     "Unknown pressure unit 'furlong' for P1 (column 2 'P1', units row at line 3)"),
    ("units-count", b"Sampling frequency\t10 Hz\nTime\tP1\tP2\ns\tbar\n0\t1\t2\n0.1\t2\t3\n0.2\t3\t4\n",
     "the units row (line 3) has 2 fields but the data rows have 3 (like line 4)"),
])
def test_bad_input_exit_code_and_message(tmp_path, case, content, message):
    src = tmp_path / f"{case}.csv"
    src.write_bytes(content)
    args = ["ingest", src, "-o", tmp_path / "o.h5"] + (["--channel", "P2=rear"] if case == "missing-map" else [])
    assert message in one_line_error(run(*args))
    assert not (tmp_path / "o.h5").exists()


def test_truncated_uff_is_a_one_line_error(tmp_path):
    src = write_sample("uff", make_recording(n=2000), tmp_path)
    whole = src.read_text()
    src.write_text(whole[:len(whole) // 2])
    line = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5"))
    assert "sample.uff: the file ends inside dataset 3 (type 58, function 'P3'" in line
    assert not (tmp_path / "o.h5").exists()


def test_allow_gaps(tmp_path):
    src = tmp_path / "g.csv"
    src.write_text("Time [s],P1 [bar]\n" + "".join(f"{i * 1e-3:.3f},{'nan' if 3 <= i < 5 else i}\n" for i in range(8)))
    result = run("ingest", src, "-o", tmp_path / "o.h5", "--allow-gaps")
    assert result.exit_code == 0, result.output
    assert "gaps kept as NaN (--allow-gaps): 2 samples in P1" in result.output


def test_truncated_last_row_warns_on_the_cli(tmp_path):
    src = tmp_path / "t.csv"
    src.write_text("Time [s],P1 [bar],P2 [bar]\n0,1,2\n0.1,2,3\n0.2,3")
    with warnings.catch_warnings():
        warnings.simplefilter("always", DrillprocWarning)  # as outside pytest: shown, not raised
        result = run("ingest", src, "-o", tmp_path / "o.h5")
    assert result.exit_code == 0, result.output
    assert "drillproc: warning:" in result.output and "kept 2 complete rows, dropped 1" in result.output


def test_gzip_sample_round_trip(tmp_path):
    rec = make_recording(n=800)
    src = writers.write_testlab_text(rec, tmp_path / "sample.txt.gz")
    with gzip.open(src, "rt") as fh:
        assert "Synthetic" in fh.read(500)
    with ingest(src, tmp_path / "s.h5") as out:
        assert out.synthetic and out.channel_names == ["P1", "P2", "P3", "P4", "flow"]
        np.testing.assert_allclose(out["P3"], rec["P3"], rtol=1e-9)


def test_reingest_canonical_keeps_history(tmp_path):
    src = text_export(tmp_path / "run.txt")
    with ingest(src, tmp_path / "a.h5"):
        pass
    with ingest(tmp_path / "a.h5", tmp_path / "b.h5") as rec:
        assert [h["function"] for h in rec.history] == ["ingest", "ingest"]
        assert rec.provenance["format"] == "drillproc-h5"


def test_output_equal_to_source_is_refused(tmp_path):
    src = text_export(tmp_path / "run.txt")
    with pytest.raises(Exception, match="never modifies the source"):
        ingest(src, src, force=True)
    assert src.read_text().startswith("Project")


@pytest.mark.parametrize("fmt", supported_formats())
def test_info_reads_every_format(tmp_path, fmt):
    path = write_sample(fmt, make_recording(n=300), tmp_path)
    result = run("info", path)
    assert result.exit_code == 0, result.output
    assert f"format:      {fmt}" in result.output
    assert "sample rate: 204800 Hz" in result.output and "samples:     300" in result.output
    assert "P4" in result.output and "flow" in result.output


@pytest.mark.skipif(not THIRD_PARTY.is_dir(), reason=f"third-party UFF files not present at {THIRD_PARTY}")
def test_info_and_ingest_on_third_party_uff(tmp_path):
    result = run("info", THIRD_PARTY / "MPSTD_Set001_2024_10_08_10_27_07.uff")
    assert result.exit_code == 0 and "sample rate: 3200 Hz" in result.output and "[m/s2]" in result.output
    line = one_line_error(run("ingest", THIRD_PARTY / "TestLab_161_164_18_15_82.uff", "-o", tmp_path / "t.h5"))
    assert "holds no time history" in line


def test_a_truncated_or_empty_hdf5_file_is_named_as_such(tmp_path):
    # a truncated analysis.h5 or recording was 'not in a recognised format ... Name one with --format' (audit)
    rec = make_recording(n=20000)
    full = tmp_path / "full.h5"
    rec.write(full)
    cut = tmp_path / "cut.h5"
    cut.write_bytes(full.read_bytes()[: full.stat().st_size // 2])
    for command in (("info", cut), ("analyse", cut, "-o", tmp_path / "an"), ("ingest", cut, "-o", tmp_path / "o.h5")):
        line = one_line_error(run(*command))
        assert "'" + str(cut) + "' is an HDF5 file that cannot be opened (" in line, line
        assert "truncated or damaged" in line and "--format" not in line
    empty = tmp_path / "empty.h5"
    h5py.File(empty, "w").close()
    line = one_line_error(run("info", empty))
    assert "is an HDF5 file but holds neither a drillproc recording nor numeric datasets" in line
    assert not (tmp_path / "an").exists() and not (tmp_path / "o.h5").exists()


def test_an_overriding_fs_names_each_overridden_rate_once(tmp_path):
    # "--fs 51200 Hz overrides header 'Sampling frequency' (204800 Hz) (204800 Hz)" (audit); a warning
    # kept in the provenance since session 18 (a log line only, and a wrong --fs then failed the
    # analysis with a message that never named the rate)
    src = tmp_path / "r.txt"
    src.write_text("Sampling frequency\t1000 Hz\nTime [s]\tP1 [bar]\n" + "".join(f"{i / 1000:.3f}\t{i}\n"
                                                                               for i in range(20)))
    with pytest.warns(DrillprocWarning, match="overrides") as record:
        rec = ingest(src, tmp_path / "o.h5", fs=250.0)
    said = [w.message for w in record if "overrides" in str(w.message)]
    assert len(said) == 2 and all(str(m).count("1000 Hz") == 1 for m in said), said
    # the library's warning names fs= (session 22); the CLI's text, which the provenance keeps, --fs as before
    assert all(str(m).startswith(f"{src}: fs=250 Hz overrides ") for m in said)
    assert all(str(m).endswith("the samples are timed at fs. Leave fs out if the export's rate is right.")
               for m in said)
    cli = [m.cli_message for m in said]
    assert all(m.startswith(f"{src}: --fs 250 Hz overrides ") for m in cli)
    assert all(m.endswith("the samples are timed at --fs. Leave --fs out if the export's rate is right.") for m in cli)
    assert rec.provenance["warnings"] == cli and rec.fs == 250.0
    rec.close()
    with warnings.catch_warnings():
        warnings.simplefilter("always", DrillprocWarning)  # as outside pytest: shown, not raised
        result = run("ingest", src, "-o", tmp_path / "p.h5", "--fs", "250")
    assert result.exit_code == 0, result.output
    assert [ln for ln in result.output.splitlines() if ln.startswith("drillproc: warning:")] == [
        f"drillproc: warning: {m}" for m in cli]
    with h5py.File(tmp_path / "p.h5", "r") as h5:
        assert json.loads(h5.attrs["metadata"])["provenance"]["warnings"] == cli


def test_a_unitless_time_column_read_as_seconds_warns_when_the_rate_is_implausible(tmp_path):
    # times in ms under a bare 'time' header ingested as 204.8 Hz without a word (audit)
    rows = lambda scale: "time,P1 [bar],P2 [bar]\n" + "".join(      # noqa: E731
        f"{i * scale / 204800:.9f},{100 + i % 7},{50 + i % 5}\n" for i in range(400))
    ms, s = tmp_path / "ms.csv", tmp_path / "s.csv"
    ms.write_text(rows(1000.0))
    s.write_text(rows(1.0))
    with pytest.warns(DrillprocWarning, match=r"ms\.csv: the time column 'time' has no unit, so it was read as "
                                              r"seconds, which gives 204\.8 Hz"):
        rec = ingest(ms, tmp_path / "ms.h5")
    assert rec.fs == pytest.approx(204.8)
    rec.close()
    with warnings.catch_warnings():
        warnings.simplefilter("error")                    # seconds, and a plausible rate: no warning
        rec = ingest(s, tmp_path / "s.h5")
    assert rec.fs == 204800.0
    rec.close()


def test_info_describes_a_file_with_nan_runs_instead_of_refusing_it(tmp_path):
    # info exited 2 with the ingest error on a file with a NaN run (audit); it shows the runs now
    src = tmp_path / "nan.csv"
    src.write_text("Time [s],P1 [bar],P2 [bar]\n" + "".join(
        f"{i / 204800:.9f},{'NaN' if 100 <= i < 150 else 100 + i % 7},{50 + i % 5}\n" for i in range(400)))
    r = run("info", src)
    assert r.exit_code == 0, r.output
    assert "gaps (NaN runs; drillproc ingest refuses them without --allow-gaps):" in r.output
    assert "P1       1 run, 50 samples (samples 100..149)" in r.output
    assert "P2" in r.output and "P2       1 run" not in r.output
    # ingest still refuses the file (info only describes it)
    assert "channel P1 has 50 missing (NaN) samples" in one_line_error(run("ingest", src, "-o", tmp_path / "o.h5"))


@pytest.mark.parametrize("label, units, read_as", [("Flow [l/min]", "m3/s", "m3/s"),
                                                   ("P2 [bar]", "kgf/cm2", "kgf/cm2")])
def test_info_describes_a_unit_given_twice_instead_of_refusing_the_file(tmp_path, label, units, read_as):
    """'Flow [l/min]' over a units row of m3/s made info exit 2 with ingest's refusal, as it runs the same
    reader (session 21): info shows the channels, the conflict as a note; ingest still refuses."""
    src = tmp_path / "run.txt"
    src.write_text(f"Sampling frequency\t204800 Hz\nTime [s]\tP1 [bar]\t{label}\ns\tbar\t{units}\n"
                   + "".join(f"{i / 204800:.10g}\t{100 + i % 7}\t{5 + i % 3}\n" for i in range(300)))
    before = src.read_bytes()
    r = run("info", src)
    assert r.exit_code == 0, r.output
    name = label.split()[0]
    assert "P1       [Pa]  min 1e+07  max 1.06e+07 (source: P1 [bar], bar)" in r.output
    said = [ln for ln in r.output.splitlines() if ln.startswith(f"  {name:<8} read as")]
    assert said == [f"  {name:<8} read as {read_as}, but its unit is given twice: column 3 '{label}' is in "
                    f"{label.split('[')[1][:-1]} by its name at line 2, but the units row at line 3 says {units}: "
                    "drillproc does not guess which is right (the values differ by their ratio). Correct one of them "
                    f"in a copy of the export; drillproc ingest refuses the file until then, or until --unit "
                    f"{name}=<unit> settles it."], r.output
    line = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5"))
    assert f"column 3 '{label}' is in" in line and f"Or give the unit with --unit {name}=<unit>." in line
    assert not (tmp_path / "o.h5").exists() and src.read_bytes() == before
    with pytest.raises(DataError, match="does not guess which is right"):
        read(src)                                                # the library refuses it by default
    rec = read(src, unit_conflict="keep")
    assert rec.info[name].original_unit == read_as and name in rec.provenance["reader"]["unit_conflicts"]


def test_ingest_refuses_a_footer_stating_another_sample_count(tmp_path):
    """A footer's 'Number of samples' was not checked against the rows read (session 21)."""
    src = text_export(tmp_path / "run.txt", n=30)
    src.write_text(src.read_text() + "Number of samples\t40\n")
    before = src.read_bytes()
    line = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5"))
    assert line == (f"drillproc: error: {src}: line 34 ('Number of samples') states 40 samples, but the file holds 30 "
                    "data rows (from line 4): the export may be truncated or damaged. Export the recording again.")
    assert not (tmp_path / "o.h5").exists() and src.read_bytes() == before


def test_ingest_refusing_gaps_counts_them_all_on_one_line(tmp_path):
    """The refusal named the first run of missing samples only; it counts the channel's runs and samples."""
    src = tmp_path / "nan.csv"
    gaps = set(range(100, 150)) | {200} | set(range(300, 310))
    src.write_text("Time [s],P1 [bar],P2 [bar]\n" + "".join(
        f"{i / 204800:.9f},{'NaN' if i in gaps else 100 + i % 7},{50 + i % 5}\n" for i in range(400)))
    before = src.read_bytes()
    line = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5"))
    assert ("channel P1 has 50 missing (NaN) samples at samples 100..149, starting at line 102 "
            "(the first of 3 runs of missing samples in P1, 61 samples in all). Repair the export, or pass "
            "--allow-gaps") in line, line
    assert not (tmp_path / "o.h5").exists() and src.read_bytes() == before


def test_two_columns_of_one_label_are_told_apart_by_number(tmp_path):
    """Two columns named 'P1 [bar]' were a dead end: --channel "P1=P1 [bar]" was "ambiguous ... Use the
    full label" (session 18's review). '#N' picks the N-th data column, as the messages number them."""
    src = tmp_path / "dup.csv"
    src.write_text("Time [s],P1 [bar],P1 [bar],P2 [bar]\n"
                   + "".join(f"{i / 204800:.9f},{100 + i % 7},{200 + i % 5},{50 + i % 3}\n" for i in range(400)))
    line = one_line_error(run("ingest", src, "-o", tmp_path / "a.h5"))
    assert "'P1 [bar]' (#1) and 'P1 [bar]' (#2) both match" in line and "--channel P1=#1" in line, line
    line = one_line_error(run("ingest", src, "-o", tmp_path / "a.h5", "--channel", "P1=P1 [bar]"))
    assert "They share the label: choose one by its number, e.g. --channel P1=#1." in line, line
    for n, level, m in ((1, 100, 7), (2, 200, 5)):
        result = run("ingest", src, "-o", tmp_path / f"p{n}.h5", "--channel", f"P1=#{n}")
        assert result.exit_code == 0, result.output
        # the hint names a channel that is missing (it said --channel P1=... with P1 mapped)
        assert "not found: P3, P4" in result.output and "map them with --channel P3=<source name>" in result.output
        with read(tmp_path / f"p{n}.h5") as rec:
            assert rec["P1"][:9].tolist() == [(level + k % m) * 1e5 for k in range(9)]
            assert rec.provenance["mapped_by"]["P1"] == "--channel"
    line = one_line_error(run("ingest", src, "-o", tmp_path / "b.h5", "--channel", "P1=#4"))
    # it said "no column '#4'" (session 19's ingest review)
    assert "dup.csv has 3 data columns (the time column not counted), so #N runs from #1 to #3" in line, line
    assert not (tmp_path / "b.h5").exists()


@pytest.mark.parametrize("fs, shown", [("1e12", "1e+12"), ("0.5", "0.5")])
def test_an_implausible_fs_is_named_as_the_fault_in_one_line(tmp_path, fs, shown):
    """--fs 1e12 printed the warning that it overrides the export's rate and then "... outside 1-1e+08 Hz. Fix
    the export or give the rate with --fs" (session 25's audit): the bad value was --fs."""
    src = text_export(tmp_path / "run.txt")
    line = one_line_error(run("ingest", src, "-o", tmp_path / "o.h5", "--fs", fs))
    assert line == (f"drillproc: error: --fs {shown}: the sample rate must be within 1-1e+08 Hz (a percussion "
                    "recording is sampled at tens of kHz, e.g. --fs 204800); leave --fs out to use the export's rate.")
    assert not (tmp_path / "o.h5").exists()
    with pytest.raises(DataError, match=rf"^fs={re.escape(shown)}: the sample rate must be within 1-1e\+08 Hz .*e\.g\. "
                                        r"fs=204800\); leave fs out to use the export's rate\.$"):
        ingest(src, tmp_path / "o.h5", fs=float(fs))
