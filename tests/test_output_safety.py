"""Output paths that --force must never replace: the current directory and its parents, an input.

Each case would have deleted user files: ``-o .`` / ``-o ""`` / ``-o ..`` with ``--force`` emptied
the working directory, and ``--force`` onto a directory holding the input deleted the input.
"""

import shutil

import numpy as np
import pytest
from click.testing import CliRunner

from pipeline import Recording
from pipeline._output import atomic_dir, atomic_file, check_output
from pipeline.cli import main
from pipeline.errors import OutputExistsError, UnsafeOutputError

from io_samples import one_line_error, run


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    work = tmp_path / "parent" / "work"
    work.mkdir(parents=True)
    (work / "canary.txt").write_text("keep")
    (tmp_path / "parent" / "canary.txt").write_text("keep")
    monkeypatch.chdir(work)
    return work


@pytest.mark.parametrize("out", ["", ".", "..", "./", "../work"])
def test_current_directory_and_its_parents_are_refused(workdir, out):
    with pytest.raises(UnsafeOutputError):
        check_output(out, force=True)
    result = CliRunner().invoke(main, ["simulate", "--duration", "0.01", "-o", out, "--force"])
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and "-o" in lines[0] and "Traceback" not in result.output
    assert (workdir / "canary.txt").read_text() == "keep"
    assert (workdir.parent / "canary.txt").read_text() == "keep"


def _recording(path):
    rng = np.random.default_rng(0)
    Recording({"P1": rng.normal(5e6, 1e5, 4000), "P2": rng.normal(5e6, 1e5, 4000)}, 204800.0,
              synthetic=True).write(path)
    return path


def test_output_holding_the_input_is_refused(tmp_path):
    d = tmp_path / "dd"
    d.mkdir()
    rec = _recording(d / "rec.h5")
    before = rec.read_bytes()
    for args in (["analyse", str(rec), "-o", str(d), "--force"],
                 ["analyse", str(rec), "-o", str(rec), "--force"],
                 ["ingest", str(rec), "-o", str(tmp_path), "--force"]):
        result = CliRunner().invoke(main, args)
        assert result.exit_code == 2, (args, result.output)
        assert "input" in result.output or "source" in result.output
    assert rec.read_bytes() == before


def test_report_onto_its_own_input_is_refused(tmp_path):
    m, s = tmp_path / "an", tmp_path / "sim"
    for p in (m, s):
        p.mkdir()
        (p / "summary.json").write_text("{}")
    result = CliRunner().invoke(main, ["report", "--measured", str(m), "--simulated", str(s), "-o", str(m),
                                       "--force", "--no-pdf"])
    assert result.exit_code == 2 and "holds the input" in result.output
    assert (m / "summary.json").read_text() == "{}"


def test_params_file_inside_the_output_is_refused(tmp_path):
    d = tmp_path / "pdir"
    d.mkdir()
    (d / "p.toml").write_text("[valve]\ndelta = 1.0e-4\n")
    result = CliRunner().invoke(main, ["simulate", "--params", str(d / "p.toml"), "--duration", "0.01",
                                       "-o", str(d), "--force"])
    assert result.exit_code == 2 and "holds the input" in result.output
    assert (d / "p.toml").exists()


def test_output_that_appears_during_the_run_is_not_replaced(tmp_path):
    out = tmp_path / "race"
    # the message says the work is lost (after a whole sweep it read like the refusal at the start)
    with pytest.raises(OutputExistsError, match=r"race' appeared while this command ran .* its results were not "
                                                r"written: nothing of it is kept\. Run again with another path"):
        with atomic_dir(out) as tmp:
            (tmp / "result.txt").write_text("new")
            out.mkdir()                                  # somebody else's, created meanwhile
            (out / "precious.txt").write_text("keep")
    assert (out / "precious.txt").read_text() == "keep"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["race"]      # temporary removed
    f = tmp_path / "f.h5"
    with pytest.raises(OutputExistsError, match="appeared while this command ran"):
        with atomic_file(f) as tmp:
            tmp.write_text("new")
            f.write_text("theirs")
    assert f.read_text() == "theirs"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.h5", "race"]


def test_output_onto_a_file_an_input_directory_holds_is_refused(tmp_path):
    d = tmp_path / "c1"
    d.mkdir()
    (d / "summary.json").write_text("{}")
    for args in (["collect", str(d), "-o", str(d / "summary.json"), "--force"],
                 ["report", "--measured", str(d), "--simulated", str(tmp_path), "-o", str(d / "summary.json"),
                  "--force", "--no-pdf"]):
        result = CliRunner().invoke(main, args)
        assert result.exit_code == 2 and "holds the input" in result.output, (args, result.output)
    assert (d / "summary.json").read_text() == "{}"


def test_failed_write_removes_the_directories_it_created(tmp_path):
    out = tmp_path / "a" / "b" / "out.h5"
    with pytest.raises(RuntimeError):
        with atomic_file(out) as tmp:
            tmp.write_text("half")
            raise RuntimeError("the write failed")
    assert not (tmp_path / "a").exists()
    (tmp_path / "keep").mkdir()
    with pytest.raises(RuntimeError):
        with atomic_dir(tmp_path / "keep" / "new" / "dir"):
            raise RuntimeError("the write failed")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep"] and not any((tmp_path / "keep").iterdir())


def test_a_fifo_or_device_is_never_replaced_even_with_force(tmp_path):
    # --force turned a FIFO (or, as root, a device such as /dev/null) into a regular file (audit)
    import os
    import stat

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    for force in (False, True):
        with pytest.raises(UnsafeOutputError, match=r"it is a device, FIFO or socket"):
            check_output(fifo, force=force)
        with pytest.raises(UnsafeOutputError):
            with atomic_file(fifo, force=force) as tmp:
                tmp.write_text("x")
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe"]
    run = tmp_path / "run"                             # a result directory collect accepts
    run.mkdir()
    (run / "summary.json").write_text("{}")
    r = CliRunner().invoke(main, ["collect", str(run), "-o", str(fifo), "--force"])
    assert r.exit_code == 2 and "device, FIFO or socket" in r.output, r.output
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_a_file_is_never_replaced_by_a_directory_output_even_with_force(tmp_path):
    # 'report --measured res -o notes.txt --force' (and the demo) deleted the user's notes.txt and wrote a
    # report directory in its place; analyse, simulate and sweep refused it only through click's option
    # check (session 25's bad-input audit). The check is the writers' own now, so the library refuses too
    from pipeline.report import build_report

    notes = tmp_path / "notes.txt"
    notes.write_text("my notes")
    for force in (False, True):
        with pytest.raises(UnsafeOutputError, match=r"it is a file, and this output is a directory"):
            check_output(notes, force=force, directory=True)
        with pytest.raises(UnsafeOutputError, match=r"it is a file, and this output is a directory"):
            with atomic_dir(notes, force=force) as tmp:
                (tmp / "f").write_text("x")
    assert check_output(notes, force=True) == notes                    # a file output may replace a file
    measured = tmp_path / "res"
    measured.mkdir()
    with pytest.raises(UnsafeOutputError, match=r"Refusing to replace '.*notes\.txt': it is a file.*force=True"):
        build_report(measured, None, notes, force=True)
    for args in (["report", "--measured", str(measured), "-o", str(notes), "--force", "--no-pdf"],
                 ["demo", "-o", str(notes), "--force"]):
        r = CliRunner().invoke(main, args)
        assert r.exit_code == 2, r.output
        assert r.output.strip().splitlines() == [f"drillproc: error: Refusing to replace '{notes}': it is a file, "
                                                 "and this output is a directory (--force replaces an earlier output "
                                                 "directory, never a file). Give a new directory name with -o, or "
                                                 "move the file away."]
    assert notes.read_text() == "my notes"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "res"]


@pytest.mark.parametrize("name", ["a" * 250 + ".h5", "測" * 84])
def test_a_long_output_name_that_fits_is_written(tmp_path, name):
    # the temporary name added 14 bytes to the output's: names over 241 bytes failed (audit)
    assert len(name.encode()) <= 255
    with atomic_file(tmp_path / name) as tmp:
        tmp.write_text("x")
    assert (tmp_path / name).read_text() == "x"
    with atomic_dir(tmp_path / (name[:-3] + "dir" if name.endswith(".h5") else name[:-1] + "d")) as tmp:
        (tmp / "f").write_text("y")
    assert sorted(len(p.name.encode()) <= 255 for p in tmp_path.iterdir()) == [True, True]


def test_force_replaces_only_a_drillproc_output_and_an_empty_directory_is_used(tmp_path):
    """'analyse rec.h5 -o res --force' deleted res/notes.txt and res/sub/photo.jpg without a word, and an
    empty res/ was refused without --force (session 19's ingest review)."""
    rec = _recording(tmp_path / "rec.h5")
    res = tmp_path / "res"
    (res / "sub").mkdir(parents=True)
    (res / "notes.txt").write_text("mine")
    (res / "sub" / "photo.jpg").write_text("x")
    r = CliRunner().invoke(main, ["analyse", str(rec), "-o", str(res), "--force", "--no-figures"])
    assert r.exit_code == 2 and "holding files drillproc did not write (notes.txt, sub)" in r.output, r.output
    assert (res / "notes.txt").read_text() == "mine" and (res / "sub" / "photo.jpg").exists()
    empty = tmp_path / "empty"
    empty.mkdir()
    assert check_output(empty, force=False) == empty
    (res / "summary.json").write_text("{}")          # an earlier analysis, but the user's files beside it
    with pytest.raises(UnsafeOutputError, match=r"holding files drillproc did not write \(notes\.txt, sub\)"):
        check_output(res, force=True)
    (res / "notes.txt").unlink()
    shutil.rmtree(res / "sub")
    (res / "velocity.png").write_text("x")           # an analysis alone: --force replaces it
    check_output(res, force=True)
    with pytest.raises(OutputExistsError):
        check_output(res, force=False)


def test_output_errors_of_the_library_name_its_arguments_and_the_cli_its_options(tmp_path, monkeypatch):
    """A library write onto an existing output said "pass --force" (session 21): the library names its argument
    force=True; the CLI form of the same error (cli_message) keeps --force and -o, and is what drillproc prints."""
    out = tmp_path / "res"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    with pytest.raises(OutputExistsError) as caught:
        check_output(out, force=False)
    assert str(caught.value) == f"Output '{out}' already exists. Choose another path or pass force=True to overwrite it."
    assert caught.value.cli_message == f"Output '{out}' already exists. Choose another path or pass --force to overwrite it."
    (out / "notes.txt").write_text("mine")
    with pytest.raises(UnsafeOutputError, match=r"\(notes\.txt\); force=True replaces only a drillproc output directory "
                                                r".*Choose another output path, or move") as caught:
        check_output(out, force=True)
    assert "; --force replaces only" in caught.value.cli_message and "Choose another -o," in caught.value.cli_message
    with pytest.raises(UnsafeOutputError, match=r"give a new file or directory name as the output path\.$") as caught:
        check_output("", force=False)
    assert caught.value.cli_message.endswith("give a new file or directory name with -o.")
    r = CliRunner().invoke(main, ["simulate", "--duration", "0.25", "-o", str(out)])
    assert r.exit_code == 2 and r.output == (f"drillproc: error: Output '{out}' already exists. Choose another path or "
                                             "pass --force to overwrite it.\n"), r.output
    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(main, ["simulate", "--duration", "0.25", "-o", ""])
    assert r.exit_code == 2 and r.output.endswith("give a new file or directory name with -o.\n"), r.output


def test_sigterm_mid_write_leaves_no_temporary_output(tmp_path, monkeypatch):
    """SIGTERM (timeout, a scheduler) ended ingest at once and left '.k1.8.h5.eefe9cu_.h5.tmp' (31 MB)
    behind; an analysis left its '.an_k.*.tmp' directory (session 19's ingest review). It now unwinds
    through the writers' clean-up, says so in one line and exits 143."""
    import os
    import signal

    from pipeline.io import _common

    rec = _recording(tmp_path / "rec.h5")
    real = _common.process

    def killed(*args, **kwargs):
        result = real(*args, **kwargs)
        os.kill(os.getpid(), signal.SIGTERM)          # arrives while the temporary file is open
        return result

    monkeypatch.setattr(_common, "process", killed)
    before = signal.getsignal(signal.SIGTERM)
    try:
        r = CliRunner().invoke(main, ["ingest", str(rec), "-o", str(tmp_path / "out.h5")])
    finally:
        signal.signal(signal.SIGTERM, before)
    assert r.exit_code == 143, r.output
    assert r.output.strip().splitlines()[-1] == "drillproc: terminated (SIGTERM); nothing half-written was left"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rec.h5"]


def test_a_closed_stdout_pipe_is_no_user_error(tmp_path, monkeypatch):
    """'drillproc ingest ... | head -1' ended with "drillproc: error: Broken pipe; check the path." and
    exit 2, though the output was written whole (session 19's ingest review)."""
    import click

    from pipeline.commands import ingest as ingest_command

    rec = _recording(tmp_path / "rec.h5")
    real = click.echo

    def echo(message=None, *args, **kwargs):
        if not kwargs.get("err"):
            raise BrokenPipeError(32, "Broken pipe")
        real(message, *args, **kwargs)

    monkeypatch.setattr(ingest_command.click, "echo", echo)
    r = CliRunner().invoke(main, ["ingest", str(rec), "-o", str(tmp_path / "out.h5")])
    assert r.exit_code == 141 and "error" not in r.output, r.output
    assert (tmp_path / "out.h5").is_file()


@pytest.mark.parametrize("args", [["--help"], ["--version"], ["info", "--help"]])
def test_help_into_a_closed_pipe_ends_quietly(args):
    """'drillproc --help | true' exited 1 (click's own handling of the closed pipe while it parses the
    arguments); every closed stdout pipe now ends as SIGPIPE would, 141, with nothing on stderr."""
    import os
    import subprocess
    import sys

    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        p = subprocess.run([sys.executable, "-m", "pipeline.cli", *args], stdout=write_end,
                           stderr=subprocess.PIPE, timeout=60)
    finally:
        os.close(write_end)
    assert p.returncode == 141 and p.stderr == b"", (p.returncode, p.stderr)


def test_an_output_appearing_during_a_command_is_named_so_by_every_command(tmp_path, monkeypatch):
    """Only ingest said that an output which appeared mid-run left the results unwritten; simulate, sweep,
    analyse and report gave the start's "already exists" after all their work (session 20's verification
    review): the writers checked again at their start with the plain message."""
    import importlib

    sim_module = importlib.import_module("pipeline.sim.simulate")      # (pipeline.sim.simulate is also the function)

    out = tmp_path / "od"
    real = sim_module.simulate

    def simulate_then_someone_writes(*args, **kwargs):
        res = real(*args, **kwargs)
        out.mkdir()
        (out / "mine.txt").write_text("keep")
        return res

    monkeypatch.setattr(sim_module, "simulate", simulate_then_someone_writes)
    r = CliRunner().invoke(main, ["simulate", "--duration", "0.25", "-o", str(out)])
    assert r.exit_code == 2 and "appeared while this command ran" in r.output, r.output
    assert "results were not written" in r.output and (out / "mine.txt").read_text() == "keep"
    # a library write onto an existing output, with no start check of its own, keeps the plain message
    res = real(duration=0.25)
    with pytest.raises(OutputExistsError, match=r"already exists\. Choose another path"):
        res.write(out)
    res.write(tmp_path / "fresh")
    with pytest.raises(OutputExistsError, match=r"already exists\. Choose another path"):
        res.write(tmp_path / "fresh")


@pytest.mark.parametrize("out", ["", "  "])
def test_ingest_refuses_an_empty_output_path_in_one_line(tmp_path, out):
    """``ingest SRC -o ""`` was an internal error (``PosixPath('.') has an empty name``) from the suffix test."""
    src = tmp_path / "run.csv"
    src.write_text("time [s],P1 [bar],P2 [bar]\n" + "".join(f"{i / 1e5},{100 + i},{150 + i}\n" for i in range(50)))
    line = one_line_error(run("ingest", src, "-o", out))
    assert "The output path is empty" in line and "-o" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv"]
