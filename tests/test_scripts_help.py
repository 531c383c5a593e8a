"""Every script and benchmark the README points to answers ``--help`` without running.

A benchmark that read ``--help`` as a segment count (a ValueError) or ignored it and ran for 35 s
was found by a README review; this pins the behaviour for all of them.
"""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted([*ROOT.glob("scripts/*.py"), *ROOT.glob("scripts/fixed_step/*.py"), *ROOT.glob("benchmarks/*.py")])


def test_scripts_found():
    assert len(SCRIPTS) >= 10


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_help_exits_zero_without_running(script):
    out = subprocess.run([sys.executable, str(script), "--help"], cwd=ROOT, capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr[-400:]
    assert out.stdout.startswith("usage:")
    assert "Traceback" not in out.stderr
