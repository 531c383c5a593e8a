"""The ``drillproc`` command line's entry point (``drillproc = "pipeline.cli:main"``), light to import.

This module imports nothing but :mod:`sys`, and ``import pipeline`` nothing at all, so that a Ctrl-C
while the interpreter is still importing click, numpy and scipy ends as a Ctrl-C later does: the
one line :data:`INTERRUPTED` and exit 130, not a Python traceback (session 21). :data:`main` imports
the click group of :mod:`pipeline._cli` when it is called, inside that handler; the commands and the
group's other names (``common_options``, ``DrillprocGroup``, ...) live there and are reachable here.
"""

from __future__ import annotations

import sys

#: The line a Ctrl-C ends ``drillproc`` with, wherever it arrives, and the exit status (128 + SIGINT).
INTERRUPTED = "drillproc: interrupted (Ctrl-C); nothing half-written was left"
INTERRUPTED_EXIT = 130


def _group():
    """The click group :data:`pipeline._cli.main` (imports click; the commands import the rest when run)."""
    from ._cli import main as group

    return group


class _Main:
    """``drillproc``: calling it runs the click group :data:`pipeline._cli.main`, imported first.

    The console script and ``python -m pipeline.cli`` call it: the group is imported and run inside a
    handler of KeyboardInterrupt. Its other attributes are the group's (``main.main`` and ``main.name``
    for click's ``CliRunner``), so ``CliRunner().invoke(main, [...])`` runs the group as before.
    """

    def __call__(self, *args, **kwargs):
        try:
            return _group()(*args, **kwargs)
        except KeyboardInterrupt:
            try:
                sys.stderr.write(INTERRUPTED + "\n")
                sys.stderr.flush()
            finally:
                raise SystemExit(INTERRUPTED_EXIT) from None
        finally:
            # the command has ended (its outputs whole or absent): a Ctrl-C during the interpreter's
            # shutdown would only turn its exit status into -2, or print a traceback from an exit handler
            # (session 21's verification)
            _ignore_interrupts()

    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        return getattr(_group(), name)

    def __repr__(self):
        return "<drillproc command line (pipeline._cli.main, imported when called)>"


def _ignore_interrupts() -> None:
    import signal

    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:                     # not the main thread (an embedding application)
        pass


#: The ``drillproc`` command (see :class:`_Main`).
main = _Main()


def __getattr__(name):
    """Names of :mod:`pipeline._cli` (``common_options``, ``DrillprocGroup``, ...) as ``pipeline.cli.<name>``."""
    if name.startswith("__"):
        raise AttributeError(name)
    from . import _cli

    try:
        return getattr(_cli, name)
    except AttributeError:
        raise AttributeError(f"module 'pipeline.cli' has no attribute '{name}'") from None


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
