"""Every error a user can act on, worded in one place.

All user-facing failures raise a subclass of :class:`DrillprocError`. The CLI
prints the error's :attr:`~DrillprocError.cli_message` as one line and exits
non-zero; ``--debug`` shows the traceback instead. Library callers can catch the
specific classes.

A message that says what to pass names the library's own arguments
(``force=True``, ``overrides``); the same message in the command line's words
(``--force``, ``--set``) travels with the error as ``cli``, and that is what the
CLI prints. :data:`WORDS` holds both vocabularies. A :class:`DrillprocWarning` carries both
the same way: the CLI prints its ``cli`` form, and the provenance of a file keeps that form,
whichever interface wrote the file.
"""

from __future__ import annotations

#: The command line's option for each reader argument of ``pipeline.ingest.ingest`` and ``pipeline.read``.
READER_OPTIONS = {"channel_map": "--channel", "units": "--unit", "fs": "--fs", "allow_gaps": "--allow-gaps",
                  "drop": "--drop", "require": "--require", "ambient": "--ambient"}


def _cli_given(argument: str, *value) -> str:
    """A reader argument as the command line gives it: ``--unit P2=bar`` for ``("units", "P2", "bar")``,
    ``--drop 'Marker'`` (quoted as a shell takes it), ``--fs 204800``, ``--allow-gaps``."""
    option = READER_OPTIONS[argument]
    if len(value) == 2:
        return f"{option} {value[0]}={value[1]}"
    if value and argument == "drop":
        return "--drop '" + str(value[0]).replace("'", "'\\''") + "'"
    return f"{option} {value[0]}" if value else option


def _api_given(argument: str, *value) -> str:
    """A reader argument as a Python call gives it: ``units={'P2': 'bar'}``, ``drop=['Marker']``,
    ``fs=204800``, ``allow_gaps=True``; ``fs=`` with no value."""
    if len(value) == 2:
        return f"{argument}={{{str(value[0])!r}: {str(value[1])!r}}}"
    if value and argument == "drop":
        return f"drop=[{str(value[0])!r}]"
    if value:
        return f"{argument}={value[0]}"
    return "allow_gaps=True" if argument == "allow_gaps" else f"{argument}="


def _cli_setting(*pairs) -> str:
    """Drill parameters as the command line sets them: ``--set P_in=<Pa>`` for ``("P_in", "<Pa>")``, each pair
    ``(name, value as written)`` its own ``--set``."""
    return " ".join(f"--set {name}={value}" for name, value in pairs)


def _api_setting(*pairs) -> str:
    """Drill parameters as a Python call sets them for :func:`pipeline.analysis.analyse`:
    ``params=pipeline.load_params(overrides={'P_in': <Pa>})`` for ``("P_in", "<Pa>")``."""
    return "params=pipeline.load_params(overrides={" + ", ".join(f"{name!r}: {value}" for name, value in pairs) + "})"


def _cli_window(start=None, stop=None) -> str:
    """An analysis window as the command line gives it: ``--start 0.12 --stop 4.5``, ``--start 0.12``; with
    neither, the two options (``--start/--stop``)."""
    if start is None and stop is None:
        return "--start/--stop"
    return " ".join(f"--{option} {value}" for option, value in (("start", start), ("stop", stop)) if value is not None)


def _api_window(start=None, stop=None) -> str:
    """An analysis window as :func:`pipeline.analysis.analyse` takes it: ``window=(0.12, 4.5)``, ``window=(0.12,
    None)`` (to the end), ``window=(0, 4.5)``; with neither, ``window=(start_s, stop_s)``."""
    if start is None and stop is None:
        return "window=(start_s, stop_s)"
    return f"window=({0 if start is None else start}, {stop})"


#: The names a message gives an input, by interface: the library's arguments and the command line's options.
#: ``given(argument, *value)`` words a reader argument with its value (:func:`_api_given`, :func:`_cli_given`),
#: ``option(argument)`` names it alone (``drop``, ``--drop``); ``setting(*(name, value))`` sets drill parameters
#: (:func:`_api_setting`, :func:`_cli_setting`), ``window(start, stop)`` gives an analysis window
#: (:func:`_api_window`, :func:`_cli_window`).
WORDS = {
    "api": {"force": "force=True", "overrides": "overrides", "sets": "sets", "with_output": "as the output path",
            "another_output": "another output path", "with_demo_output": "as out_dir",
            "given": _api_given, "option": lambda argument: argument, "setting": _api_setting,
            "window": _api_window, "duration": "duration="},
    "cli": {"force": "--force", "overrides": "--set", "sets": "--set", "with_output": "with -o",
            "another_output": "another -o", "with_demo_output": "with --output",
            "given": _cli_given, "option": READER_OPTIONS.__getitem__, "setting": _cli_setting,
            "window": _cli_window, "duration": "--duration"},
}


def worded(cls, build, **kwargs):
    """An error (or warning) of class ``cls`` whose message ``build(words)`` is made in both vocabularies of
    :data:`WORDS`.

    Parameters
    ----------
    cls : type
        A :class:`DrillprocError` or :class:`DrillprocWarning` subclass.
    build : callable
        ``build(words) -> str``, ``words`` one of the dicts of :data:`WORDS`.
    **kwargs
        Passed to ``cls``.

    Returns
    -------
    DrillprocError or DrillprocWarning
        ``str()`` of it is the library's message; its :attr:`~DrillprocError.cli_message` the command line's.
    """
    return cls(build(WORDS["api"]), cli=build(WORDS["cli"]), **kwargs)


def cli_text(exc: BaseException) -> str:
    """The message of ``exc`` (an error or a warning) as the command line words it (``str(exc)`` for one
    without a CLI form)."""
    return exc.cli_message if isinstance(exc, _Worded) else str(exc)


def caller_stacklevel() -> int:
    """The ``stacklevel`` for :func:`warnings.warn` that names the first caller outside drillproc.

    Call it in the ``warnings.warn`` of the function that warns: a notebook user then sees the warning at
    the line of theirs that called drillproc (``rec = pipeline.read(path)``), as numpy's and pandas's
    warnings are shown, not at a line deep inside the package (``pipeline/io/_common.py:1798: ...
    for block in blocks:``), where the analysis's, the readers' and ingest's warnings pointed before
    (session 23's API audit).

    Returns
    -------
    int
        1 for the function calling this, one more for each of its callers in the package.
    """
    import os
    import sys

    package = os.path.dirname(os.path.abspath(__file__)) + os.sep
    frame, level = sys._getframe(1), 1
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(package):
        frame, level = frame.f_back, level + 1
    return level


def reissue(caught) -> None:
    """Issue the warnings ``caught`` (``warnings.catch_warnings(record=True)``) again, in order, each at the
    first caller outside drillproc (:func:`caller_stacklevel`)."""
    import warnings

    for w in caught:
        warnings.warn(w.message, w.category, stacklevel=caller_stacklevel())


def check_path(value, where: str, argument: str, what: str = "a file name", *, optional: bool = False) -> None:
    """:class:`ArgumentError` unless ``value`` is a path (``str`` or :class:`os.PathLike`).

    ``build_report(res, ...)`` of an :class:`~pipeline.analysis.AnalysisResult`, or ``res.write(None)``,
    raised pathlib's ``TypeError: expected str, bytes or os.PathLike object`` from deep inside, naming no
    argument (session 23's API audit).

    Parameters
    ----------
    value : object
        The argument as given.
    where : str
        The function, as the message names it (``"build_report"``, ``"AnalysisResult.write"``).
    argument : str
        The argument's name (``"measured_dir"``).
    what : str, default "a file name"
        What the argument names (``"a directory"``).
    optional : bool, default False
        None is accepted too (and named in the message).

    Raises
    ------
    ArgumentError
        ``value`` is not a path; for a result object, the message says to write it first.
    """
    import os

    if isinstance(value, (str, os.PathLike)) or (optional and value is None):
        return
    kind = "None" if value is None else type(value).__name__
    hint = ""
    if kind in ("AnalysisResult", "SimulationResult", "SweepResult"):
        hint = f" Write the {kind} first (res.write(out_dir)) and give that directory."
    elif kind == "Recording":
        hint = " Give the file it was read from, or write it first (rec.write(path))."
    shown = "" if value is None or hint or len(repr(value)) > 60 else f" {value!r}"
    raise ArgumentError(f"{where}: {argument} must be {what} (str or Path{' or None' if optional else ''}), "
                        f"not {kind}{shown}.{hint}")


class _Worded:
    """The two wordings of a message: ``str()`` in the library's words, :attr:`cli_message` in the CLI's."""

    cli: str | None = None

    def __init__(self, *args, cli: str | None = None):
        super().__init__(*args)
        self.cli = cli

    @property
    def cli_message(self) -> str:
        """The message as the CLI prints it: :attr:`cli` where given, else ``str(self)``."""
        return str(self) if self.cli is None else self.cli


class DrillprocError(_Worded, Exception):
    """Base class for errors caused by input, options or data.

    The message must name the file, line, column or channel concerned and
    say what to do next.

    Parameters
    ----------
    *args
        As for Exception; the first is the message (in the library's words).
    cli : str, optional
        The message in the command line's words, where they differ (``--set`` for ``overrides``).
    """

    exit_code = 2


class FormatError(DrillprocError):
    """The file is not in a format drillproc can read, or is malformed."""


class DataError(DrillprocError):
    """The values in a readable file are unusable (NaN, non-monotonic time ...)."""


class UnitError(DrillprocError):
    """An unknown or inconsistent unit."""


class ChannelError(DrillprocError):
    """A required channel is missing or a mapping is ambiguous."""


class ParameterError(DrillprocError):
    """An invalid drill-parameter file or override (``overrides``, ``--set``)."""


class UnknownParameterError(ParameterError, AttributeError, KeyError):
    """A drill parameter read by a name the parameter set does not have (``params.mp``, ``params["mp"]``).

    Also an AttributeError and a KeyError, so ``hasattr`` and ``getattr(params, name, default)`` work.
    """

    def __str__(self):          # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class AnalysisError(DrillprocError):
    """The analysis cannot produce results (for example no strike was found)."""


class OutputExistsError(DrillprocError):
    """The output path exists and ``force`` (``--force``) was not given."""

    def __init__(self, path, *, appeared: bool = False):
        if appeared:
            # (after a sweep's every run the plain message did not say that the results were dropped:
            # session 20's simulation review)
            def build(w):
                return (f"Output '{path}' appeared while this command ran (it was not there at the start), so its "
                        f"results were not written: nothing of it is kept. Run again with another path, or with "
                        f"{w['force']} to replace it.")
        else:
            def build(w):
                return f"Output '{path}' already exists. Choose another path or pass {w['force']} to overwrite it."
        super().__init__(build(WORDS["api"]), cli=build(WORDS["cli"]))


class UnsafeOutputError(DrillprocError):
    """The output path is one that replacing would destroy something else (an input, the current directory)."""


class ArgumentError(DrillprocError, TypeError):
    """A library function was called with an argument of the wrong type or an unknown option.

    Also a :class:`TypeError`, so code that caught the plain TypeError still does.
    """


class ClosedRecordingError(DrillprocError, ValueError):
    """A lazily read :class:`~pipeline.Recording` was used after its file was closed.

    Also a :class:`ValueError`, like reading a closed Python file.
    """


class DrillprocWarning(_Worded, UserWarning):
    """Recoverable damage in the input (a truncated last row, a snapped rate ...).

    Parameters
    ----------
    *args
        As for Warning; the first is the message (in the library's words).
    cli : str, optional
        The message in the command line's words, where they differ (``--fs`` for ``fs=``): what the CLI
        prints, and what a recording's ``provenance.warnings`` keeps (:func:`cli_text`), so that a file reads
        the same whichever interface wrote it.
    """

