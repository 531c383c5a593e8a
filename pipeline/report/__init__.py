"""Reports of a measured analysis: against a simulation (Ma et al. 2019, Table 2, Figures 7–8), or alone.

:func:`build_report` reads the directory written by ``drillproc analyse`` and
the one written by ``drillproc simulate`` and writes, atomically, into a new
directory::

    table2.csv     quantity,unit,measured,simulated,error_rate_pct, then the 95 % intervals
    table2.md      the same table with the measured 95 % intervals
    report.json    the table, the intervals, the inputs (sha256) and the versions
    report.html    self-contained: every figure a base64 PNG data URI, no scripts
    report.pdf     the same content drawn with matplotlib (optional)
    figures/       the report's figures as PNG files (the same images the HTML embeds)

Without a simulation (``simulated_dir=None``) it writes a *measurement report*, for a
test campaign that has no model run to compare with: ``results.csv`` and
``results.md`` (each quantity's measured mean, 95 % CI of the mean, 95 % range of
the cycles, cycles and effective cycles, the combined uncertainty of the impact
velocity; see :mod:`pipeline.report.results`) in place of Table 2, and the same
report.json / report.html / report.pdf / figures with the measured curves alone.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

from .._output import atomic_dir, check_output, input_dirs
from ..errors import WORDS, check_path
from ..recording import _jsonable, now_iso

logger = logging.getLogger("drillproc")

__all__ = ["build_report", "REPORT_FILES", "MEASUREMENT_REPORT_FILES"]

REPORT_FILES = ("table2.csv", "table2.md", "report.json", "report.html", "report.pdf", "figures")
#: What a measurement report (no simulation) writes.
MEASUREMENT_REPORT_FILES = ("results.csv", "results.md", "report.json", "report.html", "report.pdf", "figures")


def _refuse_inside_an_input(out_dir: Path, measured_dir, simulated_dir) -> None:
    """Refuse a report directory inside the analysis or simulation directory it reads.

    ``report --measured A -o A/rep`` was accepted, after which ``analyse REC -o A --force`` refused A
    as "holding files drillproc did not write (rep)", and a re-analysis allowed to replace A would
    have deleted the report with it (session 22's audit).
    """
    from .._output import _inside
    from ..errors import UnsafeOutputError, worded
    from .inputs import _article

    target = out_dir.resolve()
    if target.is_file():        # an input file itself, or another file: check_output names it
        return
    for kind, d in (("analysis", measured_dir), ("simulation", simulated_dir)):
        if d is None or not Path(d).is_dir():
            continue
        src = Path(d).resolve()
        if _inside(target, src) and target != src:
            command = "analyse" if kind == "analysis" else "simulate"
            other = src.parent / (src.name + "_report")
            # (the library's words name build_report's out_dir and force=: session 23's API audit)
            replaced = {"cli": (f"re-running drillproc {command} -o {d} --force replaces", f"-o {other}"),
                        "api": (f"writing {_article(kind)} {kind} there again with force=True replaces",
                                f"out_dir={str(other)!r}")}
            raise worded(UnsafeOutputError, lambda w: (
                f"Refusing to write the report to '{out_dir}': it lies inside the {kind} directory '{d}' it reads, "
                f"which {replaced['cli' if w is WORDS['cli'] else 'api'][0]} (the report would be lost with it). "
                f"Give a directory outside it, e.g. {replaced['cli' if w is WORDS['cli'] else 'api'][1]}."))


def build_report(measured_dir, simulated_dir, out_dir, force: bool = False, pdf: bool = True,
                 progress=None) -> Path:
    """Compare a measured analysis with a simulation, or report it alone, and write the report directory.

    Parameters
    ----------
    measured_dir : str or Path
        Directory written by ``drillproc analyse`` (summary.json, cycles.csv, analysis.h5).
    simulated_dir : str or Path or None
        Directory written by ``drillproc simulate`` (summary.json, simulation.h5); None for a
        measurement report (:data:`MEASUREMENT_REPORT_FILES`, no Table 2).
    out_dir : str or Path
        Report directory to create; refused if it exists unless ``force``.
    force : bool
        Replace an existing ``out_dir``.
    pdf : bool
        Also write ``report.pdf``.
    progress : callable, optional
        Called with a short message at each step.

    Returns
    -------
    Path
        ``out_dir``.

    Raises
    ------
    OutputExistsError, UnsafeOutputError
        ``out_dir`` exists without ``force``, or replacing it would delete an input (checked
        before any work).
    FormatError
        A result directory, its summary, recording or cycle table is missing, of the wrong
        kind or invalid (:func:`pipeline.report.inputs.load_results`).
    """
    from . import figures as figures_mod
    from . import html, provenance, results as results_mod, table2 as table2_mod

    check_path(measured_dir, "build_report", "measured_dir", "a directory name")
    check_path(simulated_dir, "build_report", "simulated_dir", "a directory name", optional=True)
    check_path(out_dir, "build_report", "out_dir", "a directory name")
    say = progress or (lambda msg: logger.info("report: %s", msg))
    out_dir = Path(out_dir)
    from .inputs import load_results, recorded_source, synthetic_detail, synthetic_note, synthetic_tag

    # fail before any work; the analysed recording a summary names is read too (pressure overlays)
    sources = [recorded_source(d) for d in (measured_dir, simulated_dir) if d is not None]
    _refuse_inside_an_input(out_dir, measured_dir, simulated_dir)
    check_output(out_dir, force, inputs=input_dirs(measured_dir, simulated_dir) + sources, directory=True)
    measured = simulated = None
    figs = []

    compared = simulated_dir is not None
    try:
        say(f"reading {measured_dir} and {simulated_dir}" if compared else f"reading {measured_dir}")
        measured = load_results(measured_dir, "analysis", alone=not compared)
        if compared:
            simulated = load_results(simulated_dir, "simulation")
            rows = table2_mod.table2(measured.summary, simulated.summary, measured.cycles)
        else:
            rows = results_mod.results(measured.summary, measured.cycles)
        # what is synthetic, from the inputs' own flags: every label of the report says this ("" if none)
        note = synthetic_note(measured, simulated)
        synthetic = bool(note)
        say("drawing figures")
        figs, left_out = figures_mod.build_figures(measured, simulated, synthetic=synthetic_tag(measured, simulated))
        for fig in figs:
            fig.png = html.png_bytes(fig.figure)
        notes = [f.note for f in left_out]          # every figure the report could not draw, and why
        drawn = {f.key for f in figs}
        if measured.pressures is None and drawn & {"pressures_piston", "pressures_valve"}:
            notes.append(f"Measured pressure overlays left out: {measured.pressures_note}.")
        for ch, c in sorted(measured.summary.get("clipping", {}).get("channels", {}).items()):
            notes.append(f"Measured {ch} is held at {c['rail_pa'] / 1e6:.3f} MPa, its maximum, in "
                         f"{c['cycles_affected']} of {c['cycles']} cycles ({c['total_ms']:.2f} ms in all): the "
                         "sensor's range was probably exceeded"
                         + ((", so eq. 11 saw less force than acted and the measured column is biased."
                             if compared else ", so eq. 11 saw less force than acted and the measured "
                             "velocities and energies are biased.")
                            if ch in ("P1", "P2") else "; only the cavitation times use it."))
        for ch, c in sorted(measured.summary.get("clipping", {}).get("bottom", {}).items()):
            notes.append(f"Measured {ch} is held at {c['rail_pa'] / 1e6:.3f} MPa, its minimum, in "
                         f"{c['cycles_affected']} of {c['cycles']} cycles ({c['total_ms']:.2f} ms in all): the "
                         "sensor cannot read below that, so the chamber's floor (−0.09 MPa) reads as that level "
                         "and eq. 11 saw more force than acted there.")
        context = {
            "created": now_iso(), "measured": measured, "simulated": simulated, "synthetic": synthetic,
            "synthetic_note": note, "synthetic_tag": synthetic_tag(measured, simulated),
            "synthetic_detail": synthetic_detail(measured, simulated),
            "systematic_note": (table2_mod.systematic_note(measured.summary, simulated.summary)
                                if compared else ""),
            "table": rows, "figures": figs, "notes": notes, "warnings": analysis_warnings(measured.summary),
            "ingest_warnings": ingest_warnings(measured.summary),
            "versions": provenance.versions(),
            "parameters": provenance.parameter_table(measured.summary.get("parameters", {}),
                                                     simulated.summary.get("parameters", {}) if compared
                                                     else None),
        }
        caveats = read_first(context, compared)
        with atomic_dir(out_dir, force=force) as tmp:
            _chmod_like_mkdir(tmp)
            (tmp / "figures").mkdir()
            for fig in figs:
                (tmp / "figures" / f"{fig.key}.png").write_bytes(fig.png)
            if compared:
                (tmp / "table2.csv").write_text(table2_mod.table2_csv(rows, synthetic=note, notes=caveats),
                                                encoding="utf-8")
                (tmp / "table2.md").write_text(table2_mod.table2_markdown(rows, synthetic=note,
                                                                          systematic=context["systematic_note"],
                                                                          notes=caveats),
                                               encoding="utf-8")
            else:
                (tmp / "results.csv").write_text(results_mod.results_csv(rows, synthetic=note, notes=caveats),
                                                 encoding="utf-8")
                (tmp / "results.md").write_text(results_mod.results_markdown(rows, synthetic=note, notes=caveats),
                                                encoding="utf-8")
            meta = _report_json(context) if compared else _measurement_report_json(context)
            (tmp / "report.json").write_text(json.dumps(meta, indent=2, allow_nan=False) + "\n", encoding="utf-8")
            say("writing report.html")
            (tmp / "report.html").write_text(html.render(context), encoding="utf-8")
            if pdf:
                say("writing report.pdf")
                from .pdf import write_pdf

                write_pdf(context, tmp / "report.pdf")
    finally:
        for result in (measured, simulated):
            if result is not None:
                result.close()
    say(f"report written to {out_dir}")
    return out_dir


def read_first(context: dict, compared: bool) -> list[str]:
    """What the report's tables must carry with them: the window analysed (analyse --start/--stop),
    every warning of the ingest, the analysis and the report, and the drill parameters the simulation
    ran with other than the analysis (as the HTML and PDF say them above and below the table).

    ``table2.md`` and ``table2.csv`` showed the error rates without them (session 20's simulation
    review): a comparison with a simulation of another piston mass, or of results the analysis
    warned do not describe the drill, read like any other.

    Parameters
    ----------
    context : dict
        The report context (:func:`build_report`).
    compared : bool
        A Table 2 report (measured against simulated), not a measurement report.

    Returns
    -------
    list of str
        One line each, in the order the HTML gives them; none for a clean run of the whole recording.
    """
    from . import provenance

    window = provenance.analysed_window(context["measured"].summary)     # (the whole recording is said elsewhere)
    lines = [f"Analysed: {provenance.analysed_text(context['measured'])}."] if window else []
    lines += [f"Ingest warning: {w}" for w in context.get("ingest_warnings", [])]
    lines += [f"Analysis warning: {w}" for w in context.get("warnings", [])]
    lines += [f"Report note: {n}" for n in context.get("notes", [])]
    if compared:
        differing = provenance.differing_text(context["parameters"])
        if differing:
            lines.append(f"Parameters: {differing}")
    return [" ".join(str(line).split()) for line in lines]


def analysis_warnings(summary: dict) -> list[str]:
    """The warnings ``drillproc analyse`` issued (``summary.warnings``), for the top of the report.

    A summary written before drillproc kept them has no such list; that is said instead of
    showing none.

    Parameters
    ----------
    summary : dict
        The measured ``summary.json``.

    Returns
    -------
    list of str
    """
    if "warnings" not in summary:
        return ["This summary.json does not record the warnings its analysis issued (it was written by an "
                "older drillproc); re-run drillproc analyse to list them here."]
    return [str(w) for w in summary["warnings"]]


def ingest_warnings(summary: dict) -> list[str]:
    """The warnings ``drillproc ingest`` issued reading the analysed recording's export
    (``summary.source.original_source.warnings``, from the recording's provenance).

    Parameters
    ----------
    summary : dict
        The measured ``summary.json``.

    Returns
    -------
    list of str
        Empty when the ingest issued none or did not record them.
    """
    original = (summary.get("source") or {}).get("original_source") or {}
    return [str(w) for w in original.get("warnings") or []]


def _chmod_like_mkdir(path) -> None:
    """Give the directory the permissions of a plain mkdir (mkdtemp makes it 0700)."""
    import os

    umask = os.umask(0)
    os.umask(umask)
    os.chmod(path, 0o777 & ~umask)


def _finite_or_none(value):
    import math

    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, (list, tuple)):
        return [_finite_or_none(v) for v in value]
    return value


def _report_json(context) -> dict:
    m, s = context["measured"], context["simulated"]
    rows = [{k: _finite_or_none(v) for k, v in r.items()} for r in context["table"]]
    return _jsonable({
        "kind": "report", "created": context["created"], "synthetic": context["synthetic"],
        "synthetic_note": context["synthetic_note"], "synthetic_detail": context["synthetic_detail"],
        "systematic_note": context["systematic_note"],
        "versions": context["versions"], "table2": rows,
        "inputs": {"measured": {"directory": str(m.directory.resolve()), "files": m.files,
                                "source": m.summary["source"], "window": m.summary.get("window"),
                                "synthetic": m.synthetic},
                   "simulated": {"directory": str(s.directory.resolve()), "files": s.files,
                                 "source": s.summary["source"], "synthetic": s.synthetic}},
        "warnings": {"ingest": context["ingest_warnings"], "analysis": context["warnings"],
                     "report": context["notes"]},
        "parameters_differing": [r for r in context["parameters"] if r["differs"]],
        "figures": [f.key for f in context["figures"]],
    })


def _measurement_report_json(context) -> dict:
    """``report.json`` of a measurement report: the results table, the input, warnings, parameters."""
    m = context["measured"]
    rows = [{k: _finite_or_none(v) for k, v in r.items()} for r in context["table"]]
    return _jsonable({
        "kind": "measurement_report", "created": context["created"], "synthetic": context["synthetic"],
        "synthetic_note": context["synthetic_note"], "synthetic_detail": context["synthetic_detail"],
        "versions": context["versions"], "results": rows,
        "inputs": {"measured": {"directory": str(m.directory.resolve()), "files": m.files,
                                "source": m.summary["source"], "window": m.summary.get("window"),
                                "synthetic": m.synthetic}},
        "warnings": {"ingest": context["ingest_warnings"], "analysis": context["warnings"],
                     "report": context["notes"]},
        "parameters": [{"name": r["name"], "unit": r["unit"], "value": r["analysis"]}
                       for r in context["parameters"]],
        "figures": [f.key for f in context["figures"]],
    })
