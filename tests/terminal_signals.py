"""Signal dispositions of a program started from a terminal, for the tests that Ctrl-C a subprocess.

A shell without job control starts a background command with SIGINT ignored (``cmd &`` in a script,
``nohup``-like runners), and a process that starts with SIGINT ignored never sees a Ctrl-C: Python then
installs no KeyboardInterrupt handler. A test suite run so (session 22: the quick start's pytest in the
background) failed the Ctrl-C tests although drillproc was right. The subprocesses of those tests are
started as from a terminal instead: SIGINT at its default.
"""

import signal


def as_from_a_terminal() -> None:
    """``preexec_fn`` for subprocess: SIGINT back to its default action in the child."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
