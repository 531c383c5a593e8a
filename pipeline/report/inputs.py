"""Loading and checking the result directories a report reads (an analysis, and a simulation to compare).

``drillproc analyse`` writes ``summary.json`` (kind ``analysis``), ``cycles.csv``
and ``analysis.h5``; ``drillproc simulate`` writes ``summary.json`` (kind
``simulation``) and ``simulation.h5``. Every problem is one line naming the
directory or file and what to do.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from .._resources import validate
from ..errors import WORDS, DrillprocWarning, FormatError, caller_stacklevel, cli_text, worded
from ..recording import file_sha256

#: the chambers a recording must hold for the report to draw its pressures: those the analysis needs
#: (P3 and P4, the valve chambers, only feed the cavitation summary; their overlay is left out, saying so)
ANALYSED = ("P1", "P2")

#: kind -> (recording file name, command that writes the directory, option of drillproc report)
KINDS = {
    "analysis": ("analysis.h5", "drillproc analyse RECORDING -o DIR", "--measured"),
    "simulation": ("simulation.h5", "drillproc simulate -o DIR", "--simulated"),
}

#: kind -> (what writes the directory, argument of :func:`pipeline.report.build_report`): :data:`KINDS` in the
#: library's words. The report's errors said ``--measured`` and "drillproc analyse RECORDING -o DIR" to a caller
#: of build_report too (session 23's API audit); the CLI's form travels with each (``cli``).
LIBRARY_KINDS = {
    "analysis": ("pipeline.analysis.analyse(rec).write(DIR)", "measured_dir"),
    "simulation": ("pipeline.sim.simulate().write(DIR)", "simulated_dir"),
}


def kind_words(w: dict, kind: str | None) -> tuple[str, str | None]:
    """``(writer, option)`` of a result directory of ``kind`` in the words ``w`` (:data:`pipeline.errors.WORDS`).

    ``("drillproc analyse RECORDING -o DIR", "--measured")`` for the command line,
    ``("pipeline.analysis.analyse(rec).write(DIR)", "measured_dir")`` for the library; ``kind`` None: either
    writer, and no option.
    """
    cli = w is WORDS["cli"]
    if kind is None:
        return ("drillproc analyse or drillproc simulate" if cli
                else " or ".join(writer for writer, _ in LIBRARY_KINDS.values())), None
    return KINDS[kind][1:] if cli else LIBRARY_KINDS[kind]


def _dir(option: str) -> str:
    """``--measured directory`` on the command line, ``measured_dir`` (the argument names it) in the library."""
    return f"{option} directory" if option.startswith("-") else option


@dataclass
class ResultSet:
    """One input of the report: a summary, its recording and (for analyses) the cycle table.

    Attributes
    ----------
    directory : Path
    kind : str
        ``"analysis"`` or ``"simulation"``.
    summary : dict
        The validated ``summary.json``.
    recording : Recording
        ``analysis.h5`` / ``simulation.h5`` (read lazily; close with :meth:`close`).
    pressures : Recording or None
        Where P1..P4 are read from: the same recording if it holds them, else the
        analysed source recording named by ``summary.source.file``; None if neither.
    pressures_note : str
        Why the pressures are missing, or where they came from.
    cycles : pandas.DataFrame or None
        ``cycles.csv`` if present.
    files : list of dict
        ``{"path", "size_bytes", "sha256"}`` of every input file read.
    """

    directory: Path
    kind: str
    summary: dict
    recording: object
    pressures: object = None
    pressures_note: str = ""
    cycles: object = None
    files: list = field(default_factory=list)

    @property
    def synthetic(self) -> bool:
        return bool(self.summary.get("synthetic")) or bool(getattr(self.recording, "synthetic", False))

    def close(self) -> None:
        for rec in {id(r): r for r in (self.recording, self.pressures) if r is not None}.values():
            rec.close()


#: What a synthetic input of each kind is (summary.json ``kind``; its ``synthetic`` flag says whether it is).
SYNTHETIC_KINDS = {"analysis": "model-generated or constructed", "simulation": "model output"}


def _labelled_inputs(measured, simulated):
    """``[(label, input)]`` of a report, the measurement first; inputs have ``kind`` and ``synthetic``."""
    return [("measured", measured)] + ([("simulated", simulated)] if simulated is not None else [])


def synthetic_detail(measured, simulated=None) -> str:
    """What a synthetic measured input is, in full, and what a comparison with it can show.

    The banner said only "model-generated or constructed". A design reviewer read the demo's error
    rates (+2.87 %, +5.81 %, as the paper's) as a validation of the model, while its "measured"
    recording is the simulator's own output with a tuned return pressure and rock (session 18's
    review). This quotes the recording's own ``SYNTHETIC`` header line, where it has one, and says
    that such error rates compare two runs of a model.

    Parameters
    ----------
    measured, simulated : ResultSet or None
        The report's inputs.

    Returns
    -------
    str
        ``""`` when the measured input is not synthetic.
    """
    if not getattr(measured, "synthetic", False):
        return ""
    header = getattr(getattr(measured, "recording", None), "header", None) or {}
    said = str(header.get("SYNTHETIC", "")).strip()
    parts = [f"The measured recording says of itself: \"{said}\"."] if said else []
    if simulated is not None:
        parts.append("With a synthetic measured input the error rates compare two runs of a model (or a "
                     "construction with its piston), not the model with a drill: they show how the method behaves "
                     "and validate neither the model nor its parameters.")
    return " ".join(parts)


def synthetic_note(measured, simulated=None) -> str:
    """What in a report's inputs is synthetic, as the one clause every label of the report says.

    Derived from each input's own flag (:attr:`ResultSet.synthetic`: the summary's ``synthetic``
    or its recording's) and its ``kind``: a synthetic analysis is of a model-generated or
    constructed recording, a simulation is model output, and an analysis not flagged synthetic
    is a field measurement (said only beside a synthetic simulation). ``""`` when no input is
    synthetic: the report then carries no synthetic label at all.

    Parameters
    ----------
    measured, simulated : ResultSet or None
        The report's inputs (anything with ``kind`` and ``synthetic``); ``simulated`` None for a
        measurement report.

    Returns
    -------
    str
        No commas (the CSV comment line stays one spreadsheet cell), e.g. "the measured input is
        model-generated or constructed; not a field measurement".
    """
    inputs = _labelled_inputs(measured, simulated)
    synthetic = [f"the {label} input is {SYNTHETIC_KINDS[r.kind]}" for label, r in inputs if r.synthetic]
    if not synthetic:
        return ""
    clause = " and ".join(synthetic)
    if any(r.kind == "analysis" and not r.synthetic for _, r in inputs):
        return f"{clause}; the measured input is a field measurement"
    return f"{clause}; {'neither is' if len(synthetic) > 1 else 'not'} a field measurement"


def synthetic_tag(measured, simulated=None) -> str:
    """The short form of :func:`synthetic_note` for the corner of a figure or a PDF page ("" if none).

    Parameters
    ----------
    measured, simulated : ResultSet or None
        The report's inputs (anything with ``kind`` and ``synthetic``); ``simulated`` None for a
        measurement report.

    Returns
    -------
    str
        E.g. ``"SYNTHETIC DATA (not a field measurement)"``.
    """
    inputs = _labelled_inputs(measured, simulated)
    synthetic = [label for label, r in inputs if r.synthetic]
    if not synthetic:
        return ""
    if len(synthetic) > 1:
        return "SYNTHETIC DATA (neither input is a field measurement)"
    if any(r.kind == "analysis" and not r.synthetic for _, r in inputs):
        return "SYNTHETIC DATA (simulated: model output; measured: a field measurement)"
    if simulated is None:
        return "SYNTHETIC DATA (not a field measurement)"
    return f"SYNTHETIC DATA ({synthetic[0]} input: not a field measurement)"


def synthetic_csv_line(note: str) -> str:
    """The comment line that starts a report CSV whose inputs are synthetic (``""`` for measured data).

    The ``# SYNTHETIC DATA`` prefix of every drillproc CSV, then :func:`synthetic_note`; readers
    skip it with ``pandas.read_csv(path, comment="#")``.

    Parameters
    ----------
    note : str
        :func:`synthetic_note` of the inputs (``""`` for measured data).

    Returns
    -------
    str
        One line ending in a newline, or ``""``.
    """
    return f"# SYNTHETIC DATA: {note}\n" if note else ""


def notes_csv_lines(notes) -> str:
    """``# NOTE: ...`` comment lines, one per note (:func:`pipeline.report.read_first`), for a report CSV.

    Parameters
    ----------
    notes : iterable of str
        One-line notes.

    Returns
    -------
    str
        Lines ending in a newline, or ``""``.
    """
    return "".join(f"# NOTE: {' '.join(str(n).split())}\n" for n in notes or ())


def recorded_source(directory) -> Path | None:
    """The analysed recording a result directory's ``summary.json`` names, if that file exists.

    A best-effort peek for the output check before any work (the report reads this file for
    the pressure overlays, so replacing a directory that holds it would delete the measurement);
    an unreadable summary gives None here and its one-line error later, from :func:`load_results`.

    Parameters
    ----------
    directory : str or Path
        A result directory.

    Returns
    -------
    Path or None
        ``summary.source.file`` as written there (a relative name is taken from the current
        directory), when it is an existing file.
    """
    try:
        with open(Path(directory) / "summary.json", encoding="utf-8") as fh:
            name = json.load(fh)["source"]["file"]
        path = Path(str(name))
        return path if path.is_file() else None
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _file_record(path: Path) -> dict:
    return {"path": str(path.resolve()), "size_bytes": path.stat().st_size, "sha256": file_sha256(path)}


def _article(word: str) -> str:
    """"an" before a vowel ("an analysis"), else "a" ("a simulation")."""
    return "an" if word[:1].lower() in "aeiou" else "a"


#: Relative tolerance of cycles.csv's mean impact velocity against summary.json's (the table is
#: written with 9 significant digits, so a table of the same run agrees to ~1e-9).
CYCLES_MEAN_RTOL = 1e-6


def check_cycles_match(cycles, summary: dict, path: Path, writer: str, *, cli_writer: str | None = None) -> None:
    """Refuse a ``cycles.csv`` that is not the table of the run ``summary.json`` summarises.

    The report's 95 %-of-cycles ranges and the distribution figure come from this table,
    the means and intervals from the summary; a truncated, edited or foreign table would
    contradict them silently. Two checks: the number of accepted rows
    (:func:`pipeline.report.table2.accepted_mask`) against ``summary.n_cycles``, and their
    mean impact velocity against ``summary.impact_velocity_m_s.mean`` to
    :data:`CYCLES_MEAN_RTOL` (skipped when the summary has no mean).

    Parameters
    ----------
    cycles : pandas.DataFrame
        The ``cycles.csv`` table (an ``impact_velocity_m_s`` column, m/s).
    summary : dict
        The directory's validated ``summary.json``.
    path : Path
        The table's file, named in the message.
    writer : str
        What writes the directory (``"pipeline.analysis.analyse(rec).write(DIR)"``).
    cli_writer : str, optional
        The command that writes it, for the error's CLI form (``"drillproc analyse RECORDING -o DIR"``;
        default ``writer``).

    Raises
    ------
    FormatError
        One line naming ``path`` and saying to re-run ``writer`` (``cli_writer`` in its CLI form).
    """
    import math

    import numpy as np
    import pandas as pd

    from .table2 import accepted_mask

    velocity = pd.to_numeric(cycles["impact_velocity_m_s"], errors="coerce").to_numpy(dtype=float)
    accepted = velocity[accepted_mask(cycles)]
    expected = summary.get("n_cycles")
    def redo(what):
        return FormatError(what + f" Re-run {writer} to write the two together.",
                           cli=what + f" Re-run {cli_writer or writer} to write the two together.")

    if isinstance(expected, int) and accepted.size != expected:
        raise redo(f"'{path}' holds {accepted.size} accepted cycle{'s' if accepted.size != 1 else ''} "
                   f"but its summary.json counts {expected}: the table is truncated or from another run.")
    mean = (summary.get("impact_velocity_m_s") or {}).get("mean")
    if accepted.size and isinstance(mean, (int, float)) and math.isfinite(mean):
        table_mean = float(np.mean(accepted))
        if not (math.isfinite(table_mean) and math.isclose(table_mean, mean, rel_tol=CYCLES_MEAN_RTOL)):
            raise redo(f"'{path}': the mean impact velocity of its {accepted.size} accepted cycles is "
                       f"{table_mean:.6g} m/s but its summary.json says {mean:.6g} m/s: the table was "
                       "edited, damaged or is from another run.")


def load_summary(path: Path, expected_kind: str | None, *, alone: bool = False) -> dict:
    """Read and validate ``summary.json``; check its kind unless ``expected_kind`` is None (one-line errors).

    ``alone``: the report has no other input (a measurement report), so a summary of the wrong
    kind is not a swapped pair of options.

    Parameters
    ----------
    path : Path
        The ``summary.json`` file.
    expected_kind : {"analysis", "simulation"} or None
        The kind the option needs; None accepts either.
    alone : bool, default False
        See above (keyword only).

    Returns
    -------
    dict
        The summary, valid against ``schemas/summary.schema.json``.

    Raises
    ------
    FormatError
        Invalid JSON or UTF-8, a schema violation, or a summary of the other kind.
    OSError
        The file cannot be opened.
    """
    def refuse(build, cls=FormatError):          # build(writer, option, words): the message in both words
        return worded(cls, lambda w: build(*kind_words(w, expected_kind), w))

    try:
        with open(path, encoding="utf-8") as fh:
            summary = json.load(fh)
    except json.JSONDecodeError as exc:
        raise refuse(lambda writer, option, w: f"'{path}' is not valid JSON (line {exc.lineno}, column {exc.colno}: "
                                               f"{exc.msg}). Re-run {writer}.") from None
    except UnicodeDecodeError:
        raise refuse(lambda writer, option, w: f"'{path}' is not a UTF-8 JSON file. Re-run {writer}.") from None
    validate(summary, "summary", what=str(path))
    kind = summary["kind"]
    _check_headline_figures(summary, path, refuse)
    if expected_kind is None:
        return summary
    if kind != expected_kind and alone:
        raise refuse(lambda writer, option, w: (
            f"'{path}' is {_article(kind)} {kind} summary (written by {kind_words(w, kind)[0]}), but {option} needs "
            f"the {expected_kind} summary that {writer} writes. Give {option} the directory of "
            f"an analysis; to compare it with this {kind}, pass this directory as {kind_words(w, kind)[1]}."))
    if kind != expected_kind:
        raise refuse(lambda writer, option, w: (
            f"'{path}' is {_article(kind)} {kind} summary but {option} needs {_article(expected_kind)} "
            f"{expected_kind} summary; pass this directory as {kind_words(w, kind)[1]} instead (were "
            f"{kind_words(w, 'analysis')[1]} and {kind_words(w, 'simulation')[1]} swapped?)."))
    return summary


#: The figures every summary with a cycle holds (analyse and simulate write them finite): key, its number
HEADLINE_FIGURES = (("impact_velocity_m_s", "mean"), ("impact_energy_j", "mean"), ("impact_frequency_hz", None),
                    ("impact_power_w", None))


def _check_headline_figures(summary: dict, path: Path, refuse) -> None:
    """Refuse a summary that counts cycles but whose impact velocity, energy, frequency or power is not a
    finite number: a hand-edited ``"mean": null`` (or NaN) went into Table 2 as an empty cell and into
    ``collect`` as "v nan m/s" without a word (session 25's bad-input audit)."""
    import math

    n = summary.get("n_cycles")
    if not (isinstance(n, int) and n > 0):
        return
    for key, field in HEADLINE_FIGURES:
        if key not in summary:
            continue
        value = summary[key].get(field) if field and isinstance(summary[key], dict) else summary[key]
        if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value)):
            name = f"{key}.{field}" if field else key
            raise refuse(lambda writer, option, w: f"'{path}': {name} is {json.dumps(value)} although the summary "
                                                   f"counts {n} cycle{'s' if n != 1 else ''}: the file was edited "
                                                   f"or damaged. Re-run {writer}.")


def result_directories(directory: Path) -> list[str]:
    """Names of the subdirectories of ``directory`` that hold a summary.json (result directories).

    Parameters
    ----------
    directory : Path
        The directory to look in (one level).

    Returns
    -------
    list of str
        Sorted names.
    """
    return sorted(p.name for p in Path(directory).iterdir() if (p / "summary.json").is_file())


def collect_call(directory, w: dict) -> str:
    """How to tabulate the result directories inside ``directory``, in the words ``w``: ``drillproc collect
    DIR/*`` on the command line, a :func:`pipeline.campaign.collect` call in the library."""
    if w is WORDS["cli"]:
        return f"drillproc collect {directory}/*"
    return f"pipeline.campaign.collect(sorted(p.parent for p in Path('{directory}').glob('*/summary.json')))"


def other_output(directory: Path, w: dict | None = None) -> str | None:
    """What ``directory`` (which has no summary.json) holds instead, as a clause, if drillproc wrote it.

    ``"is the output of drillproc sweep ..."``, ``"is the output of drillproc report"``, ``"holds 2 result
    directories (a, b) but is not one itself"``; None for anything else.

    Parameters
    ----------
    directory : Path
        A directory without ``summary.json``.
    w : dict, optional
        The words (:data:`pipeline.errors.WORDS`; default the command line's): the library's name
        ``pipeline.sim.sweep(...).write(DIR)`` and ``pipeline.report.build_report(...)`` for the commands.

    Returns
    -------
    str or None
    """
    directory = Path(directory)
    cli = w is None or w is WORDS["cli"]
    sweep, report = (("drillproc sweep", "drillproc report") if cli
                     else ("pipeline.sim.sweep(...).write(DIR)", "pipeline.report.build_report(...)"))
    if (directory / "sweep.csv").is_file():
        if (directory / "runs").is_dir():
            return (f"is the output of {sweep}: its runs' summaries are in {directory / 'runs'} "
                    f"({collect_call(directory / 'runs', WORDS['cli'] if cli else w)})")
        return f"is the output of {sweep} (its runs are the rows of sweep.csv; it keeps no run directories)"
    if (directory / "report.json").is_file():
        return f"is the output of {report}"
    inside = result_directories(directory)
    if inside:
        shown = ", ".join(inside[:3]) + (", ..." if len(inside) > 3 else "")
        return (f"holds {len(inside)} result director{'y' if len(inside) == 1 else 'ies'} ({shown}) "
                "but is not one itself")
    return None


def load_results(directory, expected_kind: str, *, alone: bool = False) -> ResultSet:
    """Load one result directory written by ``drillproc analyse`` or ``drillproc simulate``.

    Parameters
    ----------
    directory : str or Path
        Written by ``drillproc analyse`` or ``drillproc simulate``.
    expected_kind : {"analysis", "simulation"}
        The kind of directory the option (``--measured``, ``--simulated``) needs.
    alone : bool
        The report reads only this directory (a measurement report): a summary of the other
        kind is reported as the wrong input, not as swapped options.

    Returns
    -------
    ResultSet
        The summary, the recording (open lazily; call ``close()``), ``cycles.csv`` if present,
        the pressures P1..P4 (Pa, from the recording or the analysed source, or None with
        ``pressures_note`` saying why) and the sha256 of every file read.

    Raises
    ------
    FormatError
        The directory, its summary or its recording is missing or invalid.
    """
    import pandas as pd

    from ..io import read

    rec_name = KINDS[expected_kind][0]
    writer, option = LIBRARY_KINDS[expected_kind]

    def refuse(build, cls=FormatError):          # build(writer, option, words): the message in both words
        return worded(cls, lambda w: build(*kind_words(w, expected_kind), w))

    directory = Path(directory)
    if not directory.exists():
        raise refuse(lambda writer, option, w: f"{_dir(option)} '{directory}' does not exist. Create it with "
                                               f"{writer}.")
    if not directory.is_dir():
        raise refuse(lambda writer, option, w: f"{option} '{directory}' is a file, not a directory; give the "
                                               f"directory written by {writer}.")
    summary_path = directory / "summary.json"
    if not summary_path.is_file():
        what = other_output(directory)
        if what is not None:
            setting = {"api": "pipeline.sim.simulate(overrides={NAME: VALUE}).write(DIR)",
                       "cli": "drillproc simulate --set NAME=VALUE -o DIR"}
            raise refuse(lambda writer, option, w: (
                f"{option} '{directory}' {other_output(directory, w)}; give {option} the directory written by "
                f"{writer}"
                + (f" (for a sweep's setting: {setting['cli' if w is WORDS['cli'] else 'api']})."
                   if expected_kind == "simulation" and "sweep" in what else ".")))
        raise refuse(lambda writer, option, w: f"{_dir(option)} '{directory}' has no summary.json; it was not "
                                               f"written by {writer} (or the run failed). Re-run it.")
    summary = load_summary(summary_path, expected_kind, alone=alone)
    files = [_file_record(summary_path)]

    rec_path = directory / rec_name
    if not rec_path.is_file():
        raise refuse(lambda writer, option, w: f"{_dir(option)} '{directory}' has no {rec_name}; "
                                               f"re-run {writer}.")
    # the per-cycle table is checked before the recording is opened: a refused table left it open
    cycles, cycles_path = None, directory / "cycles.csv"
    if cycles_path.is_file():
        try:
            cycles = pd.read_csv(cycles_path, comment="#")
        except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
            raise refuse(lambda writer, option, w: f"'{cycles_path}' is not a readable CSV table ({exc}). "
                                                   f"Re-run {writer}.") from None
        if "impact_velocity_m_s" not in cycles.columns:
            raise refuse(lambda writer, option, w: f"'{cycles_path}' has no impact_velocity_m_s column: it is not "
                                                   f"the per-cycle table {writer} writes. Re-run {writer}.")
        check_cycles_match(cycles, summary, cycles_path, writer, cli_writer=KINDS[expected_kind][1])
    try:
        recording = read(rec_path)
    except FormatError as exc:
        raise FormatError(f"{option}: {exc}", cli=f"{KINDS[expected_kind][2]}: {cli_text(exc)}") from None
    files.append(_file_record(rec_path))

    result = ResultSet(directory=directory, kind=expected_kind, summary=summary, recording=recording,
                       files=files)
    if cycles is not None:
        result.cycles = cycles
        files.append(_file_record(cycles_path))
    elif expected_kind == "analysis":
        warnings.warn(refuse(lambda writer, option, w: (
            f"{option}: '{cycles_path}' is missing: the report leaves out the measured 95 %-of-cycles ranges and "
            f"the distribution figure. Re-run {writer} to restore it."), DrillprocWarning),
            stacklevel=caller_stacklevel())

    library_note = None            # the note in the library's words, where it differs (a reader's error)
    if all(p in recording for p in ANALYSED):
        result.pressures = recording
        result.pressures_note = f"pressures from {rec_path.name}"
    else:
        source = Path(summary["source"]["file"])
        expected_sha = summary["source"].get("sha256")
        source_record = _file_record(source) if source.is_file() else None
        if source_record is not None and expected_sha and source_record["sha256"] != expected_sha:
            result.pressures_note = (f"the analysed recording '{source}' has changed since the analysis "
                                     "(sha256 differs from summary.json)")
        elif source_record is not None:
            try:
                pressures = read(source)
            except FormatError as exc:
                # a note kept in the report's files: the CLI's wording, as provenance.warnings and
                # summary.warnings keep it, whichever interface built the report
                result.pressures_note = f"source recording '{source}' could not be read: {cli_text(exc)}"
                library_note = f"source recording '{source}' could not be read: {exc}"
            else:
                result.files.append(source_record)
                if pressures.fs != recording.fs or pressures.n_samples != recording.n_samples:
                    pressures.close()
                    result.pressures_note = (f"'{source}' ({pressures.n_samples} samples at {pressures.fs:g} Hz) "
                                             f"does not match {rec_path.name} ({recording.n_samples} samples at "
                                             f"{recording.fs:g} Hz)")
                elif all(p in pressures for p in ANALYSED):
                    result.pressures = pressures
                    result.pressures_note = f"pressures from the analysed recording {source}"
                else:
                    pressures.close()
                    result.pressures_note = f"'{source}' lacks {' or '.join(ANALYSED)}"
        elif str(source).startswith("<") and expected_kind == "analysis":
            # pipeline.analysis.analyse of a Recording in memory (an export read with pipeline.read): no file
            # to read the pressures from, and the note did not say how to give one (session 23's API audit)
            result.pressures_note = (f"{rec_path.name} holds no P1..P4 and the analysis was of a recording in "
                                     "memory, with no file to read them from: give pipeline.analysis.analyse the "
                                     "file it was read from as source_path= for the overlays")
        else:
            result.pressures_note = (f"{rec_path.name} holds no P1..P4 and the analysed recording "
                                     f"'{source}' is not available")
        if result.pressures is None:
            # a DrillprocWarning like the others here (it was a logger.warning, which logging's last-resort handler
            # printed bare, as "report: ...", without "drillproc: warning:": session 23's API audit)
            def build(writer, option, w):
                note = result.pressures_note if w is WORDS["cli"] or library_note is None else library_note
                return f"{option}: {note.rstrip('.')}: the report leaves out the pressure overlays."

            warnings.warn(refuse(build, DrillprocWarning), stacklevel=caller_stacklevel())
    return result
