"""The git commit of the drillproc source that is running, for the provenance of its outputs.

A design review has to name the code that produced a number: the package version (0.1.0) stays
the same across many commits of an editable install. ``source_commit()`` asks git for the commit
of the checkout holding this package, marked ``+dirty`` when tracked files differ from it; None
when drillproc is not running from a git checkout (an installed wheel) or git is not available.
"""

from __future__ import annotations

import functools
import subprocess
from pathlib import Path


@functools.lru_cache(maxsize=None)
def source_commit() -> str | None:
    """``"<40-hex commit>"`` or ``"<commit>+dirty"`` of the checkout this package runs from, else None.

    Only a checkout whose top level is the directory holding the ``pipeline`` package counts, so a
    site-packages directory inside some other repository does not give that repository's commit.
    """
    root = Path(__file__).resolve().parent.parent
    if not (root / ".git").exists():
        return None
    try:
        def git(*args):
            return subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=10,
                                  check=True).stdout.strip()

        commit = git("rev-parse", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no", "--", "pipeline", "schemas")
    except (OSError, subprocess.SubprocessError):
        return None
    if len(commit) != 40:
        return None
    return commit + ("+dirty" if dirty else "")
