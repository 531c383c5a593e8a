"""drillproc's own result files, recognised where a recording was expected.

``drillproc info DIR/summary.json`` said "Name one with --format" (no format reads it), ``info
DIR/cycles.csv`` "export the recording without" its column of strike criteria, and ``analyse
DIR/analysis.h5`` "Map them at ingest with --channel P1=<source name>" (session 22's audit): advice
that cannot work for a file drillproc wrote itself. :func:`refusal` names such a file for what it
is instead. Not a reader: nothing here is registered in :data:`pipeline.io.READERS`.

The markers are the ones the writers put there: a JSON object's ``kind`` (with
``drillproc_version`` or ``versions``), a CSV table's header row (its fixed column names, since a
measured table has no ``# SYNTHETIC DATA`` line, and that line alone also starts CSV recordings
written from a synthetic one), a Markdown report's heading, the HTML report's title, the PDF
report's Creator, and, in a canonical recording, the provenance of ``analysis.h5``.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

#: bytes read from the start of a file to recognise it
HEAD_BYTES = 16384

NOT_A_RECORDING = "a result, not a recording"

#: header-row signatures: (leading columns, further columns that must be present, what, advice)
_TABLES = (
    (("cycle", "start_sample", "end_sample"), ("impact_velocity_m_s", "strike_criterion"),
     "drillproc analyse's per-cycle table (cycles.csv)", "analyse"),
    (("cycle", "start_time_s", "end_time_s", "period_s"), ("impact_velocity_m_s", "valve_reversal_time_ms"),
     "drillproc simulate's per-cycle table (cycles.csv)", "simulate"),
    (("run", "kind", "synthetic", "source_file", "source_sha256"), ("impact_velocity_m_s",),
     "drillproc collect's campaign table", "collect"),
    (("quantity", "unit", "measured", "simulated", "error_rate_pct"), (),
     "drillproc report's Table 2 (table2.csv)", "report"),
    (("quantity", "unit", "mean", "ci95_low", "ci95_high"), (),
     "drillproc report's results table (results.csv)", "report"),
)

#: columns every sweep.csv holds (a subset of pipeline.sim.sweep.METRIC_COLUMNS; tests check that)
_SWEEP_COLUMNS = ("impact_velocity_m_s", "impact_energy_j", "impact_frequency_hz", "valve_impact_velocity_m_s")

_ADVICE = {
    "analyse": "give drillproc the recording that was analysed{source}",
    "simulate": "the simulated recording is simulation.h5 in the same directory",
    "sweep": "each run's summary is in runs/run_NN/ beside it (drillproc collect DIR/runs/* tabulates them)",
    "collect": "give drillproc a recording; the runs' directories are in the table's 'directory' column",
    "report": "give drillproc a recording, or an analysis directory to drillproc report --measured DIR",
}


def _head(path: Path) -> bytes:
    with open(path, "rb") as fh:
        return fh.read(HEAD_BYTES)


def _source_clause(summary) -> str:
    """``", 'FILE'"`` naming the analysed recording of an analysis summary (a parsed summary.json), or ""
    (no summary, another kind, or an in-memory recording, ``<...>``)."""
    source = summary.get("source") if isinstance(summary, dict) and summary.get("kind") == "analysis" else None
    file = source.get("file") if isinstance(source, dict) else None
    return f", '{file}'" if isinstance(file, str) and not file.startswith("<") else ""


def _analysed_source(directory: Path) -> str:
    """:func:`_source_clause` of the analysis whose summary.json is in ``directory``, or ""."""
    try:
        summary = json.loads((directory / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return ""
    return _source_clause(summary)


def _json_kind(path: Path, head: bytes) -> tuple[str, str] | None:
    if not head.lstrip()[:1] == b"{":
        return None
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(doc, dict):
        return None
    kind = doc.get("kind")
    if kind in ("analysis", "simulation") and "drillproc_version" in doc:
        if kind == "analysis":
            return ("drillproc's analysis summary (summary.json of drillproc analyse)",
                    _ADVICE["analyse"].format(source=_source_clause(doc)))
        return "drillproc's simulation summary (summary.json of drillproc simulate)", _ADVICE["simulate"]
    if kind in ("report", "measurement_report") and "versions" in doc:
        return "drillproc report's metadata (report.json)", _ADVICE["report"]
    return None


def _table_kind(path: Path, head: bytes) -> tuple[str, str] | None:
    try:
        text = head.decode("utf-8")
    except UnicodeDecodeError:
        text = head[: head.rfind(b"\n") + 1].decode("utf-8", errors="replace")
    lines = text.splitlines()
    heading = next((ln.strip() for ln in lines if ln.strip().startswith("# ")), "")
    if heading == "# Table 2: measured against simulated percussion performance":
        return "drillproc report's Table 2 (table2.md)", _ADVICE["report"]
    if heading == "# Measured percussion performance":
        return "drillproc report's results table (results.md)", _ADVICE["report"]
    if "<title>drillproc " in text[:4096] and text.lstrip()[:15].lower() == "<!doctype html>":
        return "drillproc report's HTML page (report.html)", _ADVICE["report"]
    header = next((ln for ln in lines if ln.strip() and not ln.startswith("#")), None)
    if header is None or "," not in header:
        return None
    columns = next(csv.reader([header]))
    for leading, present, what, advice in _TABLES:
        if tuple(columns[:len(leading)]) == leading and set(present) <= set(columns):
            source = _analysed_source(path.parent) if advice == "analyse" else ""
            return what, _ADVICE[advice].format(source=source)
    # (sweep.csv's first columns are the varied parameters' names: its metric columns and last one mark it;
    # pipeline.sim.sweep.METRIC_COLUMNS is not imported, which would load the simulator for every CSV)
    if columns and columns[-1] == "run_status" and set(_SWEEP_COLUMNS) <= set(columns):
        return "drillproc sweep's table (sweep.csv)", _ADVICE["sweep"]
    return None


def describe(path) -> tuple[str, str] | None:
    """What drillproc result ``path`` is, and what to do instead, or None for any other file.

    Parameters
    ----------
    path : str or Path
        An existing file.

    Returns
    -------
    tuple of str or None
        ``(what, advice)``: ``("drillproc's analysis summary (summary.json of drillproc analyse)",
        "give drillproc the recording that was analysed, '/data/run7.h5'")``.
    """
    path = Path(path)
    try:
        head = _head(path)
    except OSError:
        return None
    if head.startswith(b"%PDF"):
        return (("drillproc report's PDF (report.pdf)", _ADVICE["report"])
                if b"(drillproc " in _tail(path) else None)
    if b"\x00" in head[:1024]:          # binary: an HDF5 or MAT file is judged by its reader
        return None
    return _json_kind(path, head) or _table_kind(path, head)


def _tail(path: Path) -> bytes:
    """The last bytes of a file (a PDF's Info dictionary, with its Creator, is written last)."""
    with open(path, "rb") as fh:
        fh.seek(0, 2)
        fh.seek(max(0, fh.tell() - HEAD_BYTES))
        return fh.read()


def refusal(path) -> str | None:
    """The one-line message for a drillproc result given where a recording was expected, else None.

    Parameters
    ----------
    path : str or Path
        An existing file.

    Returns
    -------
    str or None
        ``"'DIR/summary.json' is drillproc's analysis summary (...), a result, not a recording: give
        drillproc the recording that was analysed, '/data/run7.h5'."``
    """
    found = describe(path)
    if found is None:
        return None
    what, advice = found
    return f"'{path}' is {what}, {NOT_A_RECORDING}: {advice}."


def derived_recording_refusal(rec, where) -> str | None:
    """The message for a canonical recording that is an analysis's output (``analysis.h5``), else None.

    ``analysis.h5`` holds the reconstructed ``v_p`` and ``x_p`` (provenance ``by: drillproc analyse``),
    no pressures; asking for P1 and P2 to be mapped at ingest would not help.

    Parameters
    ----------
    rec : Recording
    where : str or None
        The file, if known.
    """
    prov = getattr(rec, "provenance", None) or {}
    if prov.get("by") != "drillproc analyse":
        return None
    source = prov.get("derived_from") if isinstance(prov.get("derived_from"), dict) else {}
    file = source.get("file")
    named = f", '{file}'" if isinstance(file, str) and not file.startswith("<") else ""
    return (f"'{where or 'the recording'}' is drillproc analyse's output (analysis.h5: the piston velocity and "
            f"displacement it reconstructed), {NOT_A_RECORDING}: {_ADVICE['analyse'].format(source=named)}.")
