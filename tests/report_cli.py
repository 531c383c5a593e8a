"""``drillproc report`` from the tests: run it, and check a one-line error."""

import re

from click.testing import CliRunner

from pipeline.cli import main


def run_report(*args):
    """``drillproc report ARGS`` through click's runner."""
    return CliRunner().invoke(main, ["report", *map(str, args)])


def assert_one_line_error(result, *patterns):
    """Exit code 2, one line starting ``drillproc: error:``, matching every regex in ``patterns``."""
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1, result.output
    assert lines[0].startswith("drillproc: error: ")
    for p in patterns:
        assert re.search(p, lines[0]), lines[0]
    assert "Traceback" not in result.output
