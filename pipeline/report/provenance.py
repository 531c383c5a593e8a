"""Inputs and processing history of a report: files, hashes, parameters and versions."""

from __future__ import annotations

import json
import math
import platform
import sys


def versions() -> dict:
    """Versions of drillproc, Python and the numerical libraries that drew this report."""
    from importlib.metadata import PackageNotFoundError, version

    from .. import __version__

    from .._commit import source_commit

    out = {"drillproc": __version__, "drillproc commit": source_commit() or "(not a git checkout)",
           "python": platform.python_version() + f" ({sys.platform})"}
    for pkg in ("numpy", "scipy", "pandas", "h5py", "matplotlib"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:  # pragma: no cover
            out[pkg] = "not installed"
    return out


def made_by(summary: dict) -> str:
    """``drillproc 0.1.0, commit <hash>, created <time>`` of a summary (the commit where it records one).

    Parameters
    ----------
    summary : dict
        A ``summary.json`` document.

    Returns
    -------
    str
        Missing fields are shown as ``?``; a summary without ``drillproc_commit`` says so.
    """
    commit = summary.get("drillproc_commit")
    if "drillproc_commit" not in summary:
        commit_text = "commit not recorded (an older drillproc)"
    else:
        commit_text = f"commit {commit}" if commit else "not from a git checkout"
    return f"drillproc {summary.get('drillproc_version', '?')}, {commit_text}, created {summary.get('created', '?')}"


def parameter_files_text(summary: dict) -> str:
    """The parameter files a summary's run read, with absolute path and sha256 ("" if none or not recorded).

    Parameters
    ----------
    summary : dict
        A ``summary.json`` document; its ``parameter_files`` list
        (:func:`pipeline.params.parameter_files`) is read.

    Returns
    -------
    str
        ``"<path> (given as <source>, sha256 <hex>)"`` per file, joined by ``"; "``.
    """
    files = summary.get("parameter_files") or []
    return "; ".join(f"{f['path']} (given as {f['source']}, sha256 {f['sha256'] or 'unreadable'})" for f in files)


def _same(a, b) -> bool:
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool) \
            and not isinstance(b, bool):
        return math.isclose(float(a), float(b), rel_tol=1e-12, abs_tol=0.0) or (a == b)
    return a == b


def parameter_table(measured: dict, simulated: dict | None) -> list[dict]:
    """Every drill parameter of either summary: ``{name, unit, analysis, simulation, differs}``.

    ``unit`` is the SI unit the shipped parameter file documents (``-`` for a pure number, ``""``
    where it gives none). The differing ones come first (in name order), then the rest.
    Without a simulation (``simulated`` None, a measurement report) the analysis's parameters in
    name order, ``simulation`` None and ``differs`` False. The simulation's run settings
    (:data:`~pipeline.params.RUN_SETTINGS`: duration, integrator, tolerance, output rate) are shown
    but never differ: the analysis reads none of them.

    Parameters
    ----------
    measured : dict
        The analysis summary's ``parameters`` (name -> SI value).
    simulated : dict or None
        The simulation summary's ``parameters``, or None.

    Returns
    -------
    list of dict
        ``analysis`` / ``simulation`` None where a summary lacks the parameter (which then differs).
    """
    from ..params import RUN_SETTINGS, parameter_units

    units = parameter_units()
    if simulated is None:
        return [{"name": name, "unit": units.get(name, ""), "analysis": measured[name], "simulation": None,
                 "differs": False} for name in sorted(measured)]
    names = sorted(set(measured) | set(simulated))
    rows = []
    for name in names:
        a = measured.get(name)
        b = simulated.get(name)
        rows.append({"name": name, "unit": units.get(name, ""), "analysis": a, "simulation": b,
                     "differs": name not in RUN_SETTINGS and ((name not in measured) or (name not in simulated)
                                                              or not _same(a, b))})
    return sorted(rows, key=lambda r: (not r["differs"], r["name"]))


def differing_text(rows: list[dict], limit: int = 8) -> str:
    """One sentence naming the parameters that differ between analysis and simulation ("" if none).

    Parameters
    ----------
    rows : list of dict
        :func:`parameter_table` rows.
    limit : int, default 8
        Most parameters named; the rest are counted.

    Returns
    -------
    str
    """
    diff = [r for r in rows if r["differs"]]
    if not diff:
        return ""
    def pair(a, b):
        """The two values, with every digit where 6 significant ones read alike ('8.2 against 8.2')."""
        fa, fb = fmt_value(a), fmt_value(b)
        return (repr(a), repr(b)) if fa == fb and isinstance(a, float) and isinstance(b, float) else (fa, fb)

    items = ["{} {} against {}".format(r["name"], *pair(r["analysis"], r["simulation"]))
             + (f" {r['unit']}" if r.get("unit") not in ("", "-", None) else "") for r in diff[:limit]]
    more = f" and {len(diff) - limit} more" if len(diff) > limit else ""
    return (f"The simulation was run with {len(diff)} drill parameter{'s' if len(diff) > 1 else ''} other than "
            f"the analysis used (analysis against simulation): {'; '.join(items)}{more}. Check that this is "
            "intended: the error rates then compare the measurement with a model of another setting.")


def fmt_value(value) -> str:
    """A parameter value as report text: floats to 6 significant digits, dicts and lists as JSON, None as ``(not set)``.

    Parameters
    ----------
    value : object
        A parameter value.

    Returns
    -------
    str
    """
    if value is None:
        return "(not set)"
    if isinstance(value, float):
        return format(value, ".6g")
    if isinstance(value, (dict, list)):
        return json.dumps(value, sort_keys=True)
    return str(value)


def history_lines(history) -> list[str]:
    """One line per history entry: time, function, drillproc version, options.

    Parameters
    ----------
    history : list of dict or None
        History entries (:func:`pipeline.recording.history_entry`); a non-dict entry is shown as
        text. Options are cut at 400 characters, other fields at 300.

    Returns
    -------
    list of str
    """
    lines = []
    for h in history or []:
        if not isinstance(h, dict):
            lines.append(str(h))
            continue
        opts = h.get("options") or {}
        opts_text = json.dumps(opts, sort_keys=True, default=str)
        if len(opts_text) > 400:
            opts_text = opts_text[:400] + " …"
        extra = {k: v for k, v in h.items() if k not in ("tool", "version", "function", "options", "time")}
        extra_text = (" " + json.dumps(extra, sort_keys=True, default=str)[:300]) if extra else ""
        lines.append(f"{h.get('time', '?')}  {h.get('function', '?')}  (drillproc {h.get('version', '?')})  "
                     f"options {opts_text}{extra_text}")
    return lines


def merged_history(result) -> list:
    """History of the recording, then of the summary, without the entries they share.

    Parameters
    ----------
    result : ResultSet
        A report input (its recording's ``history`` and its summary's ``history`` are read).

    Returns
    -------
    list of dict
        Recording entries first; an entry equal (as JSON) to an earlier one is left out.
    """
    seen, out = set(), []
    for h in list(getattr(result.recording, "history", []) or []) + list(result.summary.get("history") or []):
        key = json.dumps(h, sort_keys=True, default=str)
        if key not in seen:
            seen.add(key)
            out.append(h)
    return out


def analysed_window(summary: dict) -> dict | None:
    """The ``window`` of an analysis's ``summary``, or None for none or one spanning the whole recording.

    An analysis of ``--start 0 --stop <the end>`` writes no window; a summary.json of an earlier version
    did, and the report then said "window 0–0.4 s of the 0.4 s recording" (session 21). Within
    :data:`pipeline.recording.WHOLE_WINDOW_SAMPLES` sample of both ends is the whole recording.

    Parameters
    ----------
    summary : dict
        A ``summary.json`` document.

    Returns
    -------
    dict or None
    """
    from ..recording import WHOLE_WINDOW_SAMPLES

    window = summary.get("window")
    if not window:
        return None
    total, stop_s, stop = window.get("recording_duration_s"), window.get("stop_s"), window.get("stop_sample")
    try:
        n_samples = round(total * stop / stop_s)          # (the rate is stop_sample / stop_s)
    except (TypeError, ZeroDivisionError, ValueError, OverflowError):
        return window
    if window.get("start_sample", 0) <= WHOLE_WINDOW_SAMPLES and stop >= n_samples - WHOLE_WINDOW_SAMPLES:
        return None
    return window


def analysed_text(result) -> str:
    """Which recording and which part of it a measured analysis covered, for the top of the report.

    ``result`` is the measured :class:`~pipeline.report.inputs.ResultSet`: the file from its
    ``summary.source`` (and the export it was ingested from), the window from ``summary.window``
    or, for an analysis of the whole recording, its length from ``analysis.h5``.

    Parameters
    ----------
    result : ResultSet
        The measured input.

    Returns
    -------
    str
        E.g. ``"rec.h5 (ingested from run3.txt), window 1–3 s of the 10 s recording (analyse
        --start/--stop)"``; durations in s.
    """
    src = result.summary.get("source") or {}
    original = (src.get("original_source") or {}).get("source_file")
    text = f"{src.get('file', '(not recorded)')}" + (f" (ingested from {original})" if original else "")
    window = analysed_window(result.summary)
    if window:
        total = window.get("recording_duration_s")
        return (text + f", window {window['start_s']:.6g}–{window['stop_s']:.6g} s"
                + (f" of the {total:.6g} s recording" if total is not None else "") + " (analyse --start/--stop)")
    rec = getattr(result, "recording", None)
    duration = getattr(rec, "duration", None)
    return text + (f", the whole recording (0–{duration:.6g} s)" if duration else ", the whole recording")


def source_lines(summary: dict) -> list[str]:
    """The analysed / simulated source as recorded in a summary (file, sha256, original source).

    Parameters
    ----------
    summary : dict
        A ``summary.json`` document.

    Returns
    -------
    list of str
        File, sha256, the analysed window (for an analysis), the channels with their source units and
        labels, and every field of the original source.
    """
    src = summary.get("source", {})
    lines = [f"file: {src.get('file')}", f"sha256: {src.get('sha256') or '(none)'}"]
    window = analysed_window(summary)
    if window:
        total = window.get("recording_duration_s")
        lines.append(f"analysed window: {window['start_s']:.6g} to {window['stop_s']:.6g} s of the recording"
                     + (f" ({total:.6g} s long)" if total is not None else "")
                     + " (analyse --start/--stop); the results describe only the cycles in it")
    elif summary.get("kind") == "analysis":
        lines.append("analysed window: the whole recording")
    channels = src.get("channels")
    if channels:
        lines.append("channels: " + "; ".join(
            f"{c.get('name')} [{c.get('unit')}]"
            + (f" from {c['original_unit']}" if c.get("original_unit") and c["original_unit"] != c.get("unit") else "")
            + (f" ('{c['source_name']}')" if c.get("source_name") and c["source_name"] != c.get("name") else "")
            for c in channels))
    original = src.get("original_source")
    if original:
        for k, v in original.items():
            lines.append(f"original {k}: {fmt_value(v)}")
    return lines
