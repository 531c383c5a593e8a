"""The ``drillproc`` command line: thin click commands over library functions.

Every command module in :mod:`pipeline.commands` defines one click command;
:data:`COMMANDS` lists them. User errors (:class:`~pipeline.errors.DrillprocError`)
print one line and exit non-zero; ``--debug`` shows the traceback instead.

The console script's entry point is :data:`pipeline.cli.main`, a light module that
imports this one (click, and through the commands numpy and scipy) inside its
Ctrl-C handler; :data:`main` here is the click group itself.
"""

from __future__ import annotations

import contextlib
import importlib
import logging
import os
import signal
import sys
import warnings

import click

from . import __version__
from .cli import INTERRUPTED, INTERRUPTED_EXIT
from .errors import DrillprocError, DrillprocWarning, cli_text

COMMANDS = ["info", "ingest", "analyse", "report", "collect", "simulate", "sweep", "demo"]

logger = logging.getLogger("drillproc")


def _debug_requested(ctx) -> bool:
    return bool(ctx.find_root().meta.get("drillproc.debug"))


def _set_debug(ctx, param, value):
    if value:
        ctx.find_root().meta["drillproc.debug"] = True
    return value


def _set_verbose(ctx, param, value):
    if value:
        level = logging.INFO if value == 1 else logging.DEBUG
        logging.basicConfig(format="drillproc: %(message)s", level=level)
        logger.setLevel(level)
    return value


def common_options(func):
    """Add ``--debug`` and ``-v`` to a command (they are also accepted before the command)."""
    func = click.option("--debug", is_flag=True, expose_value=False, is_eager=True, callback=_set_debug,
                        help="Show the full traceback on error.")(func)
    func = click.option("-v", "--verbose", count=True, expose_value=False, callback=_set_verbose,
                        help="More log output (-vv for debug).")(func)
    return func


def _showwarning(message, category, filename, lineno, file=None, line=None):
    prefix = "warning" if issubclass(category, DrillprocWarning) else category.__name__
    click.echo(f"drillproc: {prefix}: {cli_text(message)}", err=True)     # (--fs, where the library says fs=)


def _internal_error(exc: Exception) -> None:
    click.echo(f"drillproc: internal error: {type(exc).__name__}: {exc} "
               "(run again with --debug for the traceback and report it)", err=True)


def _os_error_text(exc: OSError) -> str:
    """One line for an operating-system error, naming the path (a temporary output as its directory)."""
    import errno
    from pathlib import Path

    name = exc.filename
    if name is not None:
        p = Path(str(name))
        if p.name.startswith(".") and p.name.endswith(".tmp"):    # drillproc's temporary output
            name = f"{p.parent} (writing the output)"
    hint = {errno.EACCES: "check the permissions of the path, or write elsewhere with -o",
            errno.EPERM: "check the permissions of the path, or write elsewhere with -o",
            errno.EROFS: "the file system is read-only; write elsewhere with -o",
            errno.ENOSPC: "the disk is full; free space or write elsewhere with -o",
            errno.ENAMETOOLONG: "use a shorter file name",
            errno.EEXIST: "a file is in the way of a directory on the path; choose another path",
            errno.ENOTDIR: "a file is in the way of a directory on the path; choose another path",
            errno.EISDIR: "give a file, not a directory"}.get(exc.errno, "check the path")
    where = f"{name}: " if name is not None else ""
    return f"{where}{exc.strerror or exc}; {hint}."


class DrillprocGroup(click.Group):
    def list_commands(self, ctx):
        return list(COMMANDS)

    def get_command(self, ctx, name):
        if name not in COMMANDS:
            return None
        module = importlib.import_module(f".commands.{name}", __package__)
        return module.command

    def make_context(self, info_name, args, parent=None, **extra):
        # 'drillproc --help | true' is printed while the arguments are parsed, before invoke: click itself
        # ended a closed pipe there with exit 1 (session 19's verification review)
        try:
            return super().make_context(info_name, args, parent=parent, **extra)
        except BrokenPipeError:
            _quiet_stdout()
            raise click.exceptions.Exit(141) from None
        except KeyboardInterrupt:       # (click's own handling said "Aborted!" and exited 1)
            click.echo(INTERRUPTED, err=True)
            raise click.exceptions.Exit(INTERRUPTED_EXIT) from None

    def invoke(self, ctx):
        warnings.showwarning = _showwarning
        # SIGTERM (timeout, a scheduler, kill) ended the process at once and left the temporary output
        # (.k1.8.h5.eefe9cu_.h5.tmp, 31 MB) behind; as an exception it unwinds through the writers'
        # clean-up like Ctrl-C does (session 19's ingest review)
        with contextlib.suppress(ValueError):     # not the main thread (an embedding application)
            signal.signal(signal.SIGTERM, _terminated)
        try:
            return super().invoke(ctx)
        except DrillprocError as exc:
            if _debug_requested(ctx):
                raise
            click.echo(f"drillproc: error: {exc.cli_message}", err=True)     # (--set, where the library says overrides)
            ctx.exit(getattr(exc, "exit_code", 2))
        except click.UsageError as exc:     # a bad option or argument: one line, like every other error
            if _debug_requested(ctx):
                raise
            where = exc.ctx.command_path if exc.ctx is not None else ctx.command_path
            click.echo(f"drillproc: error: {exc.format_message()} (see '{where} --help')", err=True)
            ctx.exit(exc.exit_code)
        except (click.exceptions.Exit, click.ClickException, click.exceptions.Abort):
            raise
        except KeyboardInterrupt:
            click.echo(INTERRUPTED, err=True)
            ctx.exit(INTERRUPTED_EXIT)
        except Terminated:
            click.echo("drillproc: terminated (SIGTERM); nothing half-written was left", err=True)
            ctx.exit(143)
        except BrokenPipeError:
            # the reader of stdout went away ('| head -1'): not a file-system error of the user's; the
            # outputs are whole or absent (written under a temporary name), so end quietly as SIGPIPE would
            _quiet_stdout()
            ctx.exit(141)
        except OSError as exc:          # the file system refused (permissions, full disk, bad path)
            if _debug_requested(ctx):
                raise
            if exc.errno is None:       # not the file system (e.g. h5py's "Unable to read ..."): unexpected
                _internal_error(exc)
                ctx.exit(3)
            click.echo(f"drillproc: error: {_os_error_text(exc)}", err=True)
            ctx.exit(2)
        except Exception as exc:  # an unexpected failure: one line unless --debug
            if _debug_requested(ctx):
                raise
            _internal_error(exc)
            ctx.exit(3)


def _quiet_stdout() -> None:
    """Point stdout at the null device, so that the interpreter's last flush to a closed pipe is silent."""
    with contextlib.suppress(OSError):
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that outputs under a temporary name are removed."""


def _terminated(signum, frame):
    raise Terminated()


@click.group(cls=DrillprocGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="drillproc")
@common_options
def main():
    """drillproc: percussion testing of hydraulic rock drills (Ma et al. 2019)."""
