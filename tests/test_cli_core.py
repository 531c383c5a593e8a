"""CLI behaviour shared by every command: one-line errors, --debug, info."""

import numpy as np
import pytest
from click.testing import CliRunner

from pipeline import Recording
from pipeline.cli import main
from terminal_signals import as_from_a_terminal


def test_info_summarises_a_recording(tmp_path):
    rec = Recording({"P1": np.array([0.0, 2e6, 1e6]), "P2": np.array([1.0, 2.0, 3.0])}, 204800.0,
                    header={"run": "7"}, synthetic=True)
    path = rec.write(tmp_path / "r.h5")
    result = CliRunner().invoke(main, ["info", str(path)])
    assert result.exit_code == 0, result.output
    assert "204800 Hz" in result.output
    assert "P1" in result.output and "max 2e+06" in result.output
    assert "run: 7" in result.output and "synthetic:   yes" in result.output


def test_user_error_is_one_line_without_traceback(tmp_path):
    missing = tmp_path / "nope.h5"
    result = CliRunner().invoke(main, ["info", str(missing)])
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and "does not exist" in lines[0] and "nope.h5" in lines[0]
    assert "Traceback" not in result.output


def test_debug_shows_the_exception(tmp_path):
    empty = tmp_path / "empty.txt"
    empty.write_bytes(b"")
    result = CliRunner().invoke(main, ["info", str(empty), "--debug"])
    assert result.exit_code != 0
    assert result.exception is not None and "empty" in str(result.exception)


def test_usage_errors_are_one_line_naming_the_help(tmp_path):
    for args, fragment in ((["analyse"], "Missing argument 'RECORDING'"),
                           (["nosuch"], "No such command"),
                           (["analyse", str(tmp_path), "-o", str(tmp_path / "x")], "is a directory"),
                           (["simulate", "--duration", "abc", "-o", str(tmp_path / "x")], "not a valid float")):
        result = CliRunner().invoke(main, args)
        lines = result.output.strip().splitlines()
        assert result.exit_code == 2 and len(lines) == 1, result.output
        assert fragment in lines[0] and "--help" in lines[0]


def test_a_duration_shorter_than_one_sample_is_explained(tmp_path):
    result = CliRunner().invoke(main, ["simulate", "--duration", "1e-9", "-o", str(tmp_path / "s")])
    assert result.exit_code == 2 and "holds fewer than two output samples; simulate at least 0.3 s" in result.output
    # a duration long enough at an output rate too low names the rate, not the duration ("simulate at least
    # 0.3 s" for a 0.3 s run at fs_out = 1 Hz: session 25's bad-input audit)
    result = CliRunner().invoke(main, ["simulate", "--duration", "0.3", "--set", "fs_out=1", "-o", str(tmp_path / "s")])
    assert result.exit_code == 2 and "0.3 s at fs_out 1 Hz holds fewer than two output samples" in result.output
    assert "--set fs_out=204800" in result.output and "--duration" not in result.output


def test_counts_on_the_console_agree_in_number():
    from pipeline.commands import count

    assert count(1, "cycle") == "1 cycle"
    assert count(0, "cycle") == "0 cycles" and count(26, "strike") == "26 strikes"


def test_an_os_error_without_errno_is_one_line_not_a_traceback(tmp_path, monkeypatch):
    """h5py raises OSError without an errno for a file it cannot read; that once escaped as a traceback."""
    import pipeline.commands.info as info

    def unreadable(*args, **kwargs):
        raise OSError("Unable to synchronously read data (bad object header)")

    monkeypatch.setattr(info, "read_export", unreadable)
    path = Recording({"P1": np.zeros(4)}, 204800.0, synthetic=True).write(tmp_path / "r.h5")
    result = CliRunner().invoke(main, ["info", str(path)])
    assert result.exit_code == 3
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("drillproc: internal error: OSError: Unable to synchronously")
    assert "--debug" in lines[0] and "Traceback" not in result.output
    debug = CliRunner().invoke(main, ["info", str(path), "--debug"])
    assert isinstance(debug.exception, OSError)


def test_info_names_a_channel_without_finite_samples(tmp_path):
    """An all-NaN channel was listed as 'min inf  max -inf'; infinities leaked into min/max."""
    n = 100
    p1 = np.linspace(0.0, 1e6, n)
    p1[3] = np.inf
    rec = Recording({"P1": p1, "P2": np.zeros(n), "P3": np.full(n, np.nan)}, fs=1000.0)
    path = rec.write(tmp_path / "r.h5")
    r = CliRunner().invoke(main, ["info", str(path)])
    assert r.exit_code == 0, r.output
    lines = {ln.split()[0]: ln for ln in r.output.splitlines() if ln.startswith("  P")}
    assert "no finite sample (all NaN or infinite)" in lines["P3"] and "inf" not in lines["P3"].split("(")[0]
    assert "min 0  max 1e+06" in lines["P1"]


#: The console script (``drillproc = "pipeline.cli:main"``) with an import hook that sends this process a real
#: SIGINT when MODULE is first imported: a Ctrl-C at a chosen moment of the start-up, without timing.
_INTERRUPTED_AT_IMPORT = """
import os, signal, sys

class InterruptAt:
    def __init__(self, module):
        self.module = module
    def find_spec(self, name, path=None, target=None):
        if name == self.module:
            self.module = None
            os.kill(os.getpid(), signal.SIGINT)
        return None

sys.meta_path.insert(0, InterruptAt(sys.argv[1]))
sys.argv = ["drillproc", *sys.argv[2:]]
from pipeline.cli import main
sys.exit(main())
"""


def _drillproc_interrupted_at(module, *args):
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = str(Path(__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": root + os.pathsep + os.environ.get("PYTHONPATH", "")}
    return subprocess.run([sys.executable, "-c", _INTERRUPTED_AT_IMPORT, module, *args], cwd=root, env=env,
                          capture_output=True, text=True, timeout=120, preexec_fn=as_from_a_terminal)


@pytest.mark.parametrize("module, args", [
    ("click", ["info", "x.h5"]),                       # the first import of the entry point's call
    # imported by pipeline itself before (session 21); since session 24 info checks the file before it, so the
    # file is one that exists (numpy comes with its reader)
    ("numpy", ["info", "sample_data/field_test_synthetic.h5"]),
    ("pipeline._cli", ["info", "x.h5"]),               # the click group, imported by the entry point's call
    ("pipeline.commands.analyse", ["--help"]),         # while the arguments are parsed (click said "Aborted!")
])
def test_a_ctrl_c_while_drillproc_starts_is_one_line_and_exit_130(module, args):
    """A Ctrl-C while drillproc was still importing numpy/scipy, before the CLI's handler, printed a Python
    traceback (session 21): it ends like a Ctrl-C during a command, with the same line and exit 130."""
    said = "drillproc: interrupted (Ctrl-C); nothing half-written was left\n"      # as during a command
    p = _drillproc_interrupted_at(module, *args)
    assert (p.returncode, p.stderr, p.stdout) == (130, said, ""), (p.returncode, p.stderr)


_INTERRUPTED_AT_EXIT = """
import atexit, os, signal, sys

atexit.register(lambda: os.kill(os.getpid(), signal.SIGINT))        # a Ctrl-C as the interpreter ends
sys.argv = ["drillproc", *sys.argv[1:]]
from pipeline.cli import main
sys.exit(main())
"""


def test_a_ctrl_c_after_the_command_has_ended_keeps_its_exit_status(tmp_path):
    """A Ctrl-C once the command had ended (its output written) gave exit -2 or an exit handler's
    traceback (session 21's verification): the command's own status and output stand."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = str(Path(__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": root + os.pathsep + os.environ.get("PYTHONPATH", "")}
    p = subprocess.run([sys.executable, "-c", _INTERRUPTED_AT_EXIT, "--version"], cwd=root, env=env,
                       capture_output=True, text=True, timeout=120, preexec_fn=as_from_a_terminal)
    assert (p.returncode, p.stderr) == (0, "") and p.stdout.startswith("drillproc, version")


def test_the_entry_point_imports_nothing_heavy():
    """``import pipeline`` imported numpy (params) and the entry point click, before any handler of Ctrl-C."""
    import subprocess
    import sys

    code = ("import sys, pipeline, pipeline.cli; heavy = [m for m in ('click', 'numpy', 'scipy', 'h5py', 'pandas') "
            "if m in sys.modules]; assert not heavy, heavy; from pipeline import Recording, load_params, __version__; "
            "assert 'numpy' in sys.modules and __version__")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
