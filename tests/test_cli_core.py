"""CLI behaviour shared by every command: one-line errors, --debug, info."""

import numpy as np
from click.testing import CliRunner

from pipeline import Recording
from pipeline.cli import main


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
    assert result.exit_code == 2 and "shorter than one output sample" in result.output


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
