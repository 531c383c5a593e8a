"""The runs of a test campaign side by side: one row per result directory (``drillproc collect``).

A campaign is many recordings (supply pressures, feed forces, drills) analysed one by one,
and perhaps simulations of the same settings. :func:`collect` reads the ``summary.json``
that ``drillproc analyse`` or ``drillproc simulate`` wrote in each directory and returns one
table: the Table 2 quantities with their 95 % intervals, the cycle counts, cavitation and
clipping, and where each row came from (file and sha256).
"""

from __future__ import annotations

from pathlib import Path

from ._output import atomic_file, write_csv_table
from .errors import WORDS, ArgumentError, FormatError, check_path, worded
from .report import ingest_warnings

#: table columns in order (units in the names)
COLUMNS = (
    "run", "kind", "synthetic", "source_file", "source_sha256", "n_strikes", "n_cycles", "n_cycles_rejected",
    "impact_velocity_m_s", "impact_velocity_std_m_s", "impact_velocity_ci95_low_m_s",
    "impact_velocity_ci95_high_m_s", "rebound_velocity_m_s", "impact_energy_j", "impact_energy_ci95_low_j",
    "impact_energy_ci95_high_j", "impact_frequency_hz", "impact_frequency_ci95_low_hz",
    "impact_frequency_ci95_high_hz", "impact_power_w", "impact_power_ci95_low_w", "impact_power_ci95_high_w",
    "front_cavitation_ms_per_cycle",
    "rear_cavitation_ms_per_cycle", "clipped_channels", "n_warnings", "window_start_s", "window_stop_s",
    "parameter_sources", "directory",
)


def _ci(stat, end: int) -> float:
    """One end of a stat's 95 % interval (a stat dict, or the interval itself); NaN where it has none
    (fewer than two cycles, or a summary written before the interval was)."""
    ci = stat.get("ci95") if isinstance(stat, dict) else stat
    return float(ci[end]) if ci else float("nan")


def _source(summary: dict) -> tuple[str, str]:
    """(file name, sha256) of what the row was computed from: the original export if known."""
    src = summary.get("source", {})
    orig = src.get("original_source") or {}
    if orig.get("source_file"):
        return str(orig["source_file"]), str(orig.get("source_sha256") or "")
    # a simulation's row carries its simulation.h5's sha256, as the analysis of that file does: the two
    # rows are linked by it (the simulation's was empty)
    if orig.get("generator"):
        return str(orig["generator"]), str(src.get("sha256") or "")
    return Path(str(src.get("file", ""))).name, str(src.get("sha256") or "")


def summary_row(summary: dict, directory) -> dict:
    """One table row (:data:`COLUMNS`) from a validated ``summary.json``.

    Parameters
    ----------
    summary : dict
        A ``summary.json`` document (kind ``"analysis"`` or ``"simulation"``) validated against
        ``schemas/summary.schema.json``.
    directory : str or Path
        The result directory it was read from; its resolved name is the row's ``run``.

    Returns
    -------
    dict
        Column name -> value, SI units as the names say (m/s, J, Hz, W, ms per cycle); NaN
        where a summary has no interval, None where it has no cavitation figure.
    """
    v, e = summary["impact_velocity_m_s"], summary["impact_energy_j"]
    cav = summary.get("cavitation", {})
    source_file, sha256 = _source(summary)

    def cav_mean(key):
        """The mean of cavitation figure ``key`` (ms per cycle), None where the summary has none.

        Parameters
        ----------
        key : str
            ``"front_ms_per_cycle"`` or ``"rear_ms_per_cycle"``.

        Returns
        -------
        float or None
        """
        stat = cav.get(key)
        return stat["mean"] if isinstance(stat, dict) else None

    clipped = sorted(summary.get("clipping", {}).get("channels", {}))
    # a sensor that cannot read below a level (0 gauge: the cavitation floor reads 0)
    clipped += [f"{ch}(bottom)" for ch in sorted(summary.get("clipping", {}).get("bottom", {}))]
    directory = Path(directory)
    return {
        "run": directory.resolve().name, "kind": summary["kind"], "synthetic": bool(summary["synthetic"]),
        "source_file": source_file, "source_sha256": sha256,
        "n_strikes": summary["n_strikes"], "n_cycles": summary["n_cycles"],
        "n_cycles_rejected": summary["n_cycles_rejected"],
        # one cycle has no spread: the summary's std 0 would read as a perfectly steady drill
        "impact_velocity_m_s": v["mean"], "impact_velocity_std_m_s": v["std"] if v.get("n", 0) >= 2 else float("nan"),
        "impact_velocity_ci95_low_m_s": _ci(v, 0), "impact_velocity_ci95_high_m_s": _ci(v, 1),
        "rebound_velocity_m_s": summary["rebound_velocity_m_s"]["mean"],
        "impact_energy_j": e["mean"], "impact_energy_ci95_low_j": _ci(e, 0),
        "impact_energy_ci95_high_j": _ci(e, 1),
        "impact_frequency_hz": summary["impact_frequency_hz"],
        "impact_frequency_ci95_low_hz": _ci(summary.get("impact_frequency_ci95_hz"), 0),
        "impact_frequency_ci95_high_hz": _ci(summary.get("impact_frequency_ci95_hz"), 1),
        "impact_power_w": summary["impact_power_w"],
        "impact_power_ci95_low_w": _ci(summary.get("impact_power_ci95_w"), 0),
        "impact_power_ci95_high_w": _ci(summary.get("impact_power_ci95_w"), 1),
        "front_cavitation_ms_per_cycle": cav_mean("front_ms_per_cycle"),
        "rear_cavitation_ms_per_cycle": cav_mean("rear_ms_per_cycle"),
        "clipped_channels": " ".join(clipped),
        # warnings analyse issued (summary.warnings: start-up cycles, offsets, unit mix-ups, ...) and
        # those of reading the export (source.original_source.warnings: a file cut short, ...); empty
        # where the summary does not record them (a simulation)
        "n_warnings": (len(summary["warnings"]) + len(ingest_warnings(summary))
                       if isinstance(summary.get("warnings"), list) else None),
        # the part of the recording analysed (analyse --start/--stop); empty: all of it
        "window_start_s": summary.get("window", {}).get("start_s"),
        "window_stop_s": summary.get("window", {}).get("stop_s"),
        # what the run's parameters came from beyond the shipped defaults (a --params file, --set values,
        # a simulation's run settings): simulated rows of a sweep's settings are told apart by it
        "parameter_sources": "; ".join(str(x) for x in (summary.get("parameter_sources") or [])[1:]),
        "directory": str(directory.resolve()),
    }


def _not_a_result(directory: Path, w: dict) -> str:
    """Why ``directory`` (without a summary.json) is no result directory, and what to give instead, in the
    words ``w`` (:data:`pipeline.errors.WORDS`)."""
    from .report.inputs import collect_call, kind_words, other_output

    cli = w is WORDS["cli"]
    writers, _ = kind_words(w, None)
    what = other_output(directory, w)
    if what is None:
        return (f"'{directory}' has no summary.json; it was not written by {writers} (or the run failed). "
                "Re-run it.")
    if what.startswith("holds"):
        return f"'{directory}' {what}; give them: {collect_call(directory, w)}{' -o FILE.csv' if cli else ''}."
    if (Path(directory) / "report.json").is_file() and not (Path(directory) / "sweep.csv").is_file():
        made_from = "its --measured and --simulated" if cli else "its measured_dir and simulated_dir"
        return f"'{directory}' {what}. Give collect the directories the report was made from ({made_from})."
    return f"'{directory}' {what}. Give collect the directories of {writers}."


def collect(directories):
    """One row per result directory written by ``drillproc analyse`` or ``drillproc simulate``.

    Parameters
    ----------
    directories : iterable of str or Path

    Returns
    -------
    pandas.DataFrame
        Columns :data:`COLUMNS`, rows in the order given.

    Raises
    ------
    FormatError
        A directory is missing, has no ``summary.json``, or its summary is invalid (the
        message names it); or the same directory is given twice.
    """
    import pandas as pd

    from .report.inputs import kind_words, load_summary

    import os

    if isinstance(directories, (str, os.PathLike)):
        raise ArgumentError(f"collect: give a list of result directories, e.g. collect([{str(directories)!r}]), "
                            "not one path (its characters would be taken for directories).")
    try:
        directories = list(directories)
    except TypeError:
        raise ArgumentError(f"collect: give a list of result directories, not {type(directories).__name__}.") from None
    rows, seen = [], {}
    for i, directory in enumerate(directories):
        check_path(directory, "collect", f"directories[{i}]", "a directory name")
        directory = Path(directory)
        if not directory.is_dir():
            raise worded(FormatError, lambda w: f"'{directory}' is not a directory; give the directories written "
                                                f"by {kind_words(w, None)[0]}.")
        key = directory.resolve()
        if key in seen:
            also = f" (also as '{seen[key]}')" if str(seen[key]) != str(directory) else ""
            raise FormatError(f"'{directory}' is given twice{also}; give each result once.")
        seen[key] = directory
        path = directory / "summary.json"
        if not path.is_file():
            raise worded(FormatError, lambda w: _not_a_result(directory, w))
        rows.append(summary_row(load_summary(path, None), directory))
    if not rows:
        raise FormatError("No result directories given.")
    _warn_duplicates(rows)
    return pd.DataFrame(rows, columns=list(COLUMNS))


#: columns that together tell one result: the same source, window and figures is the same run twice
SAME_RUN = ("kind", "synthetic", "source_file", "source_sha256", "window_start_s", "window_stop_s", "n_cycles",
            "impact_velocity_m_s", "impact_energy_j", "impact_frequency_hz", "n_warnings")


def _warn_duplicates(rows) -> None:
    """A DrillprocWarning for each result found in two directories (a copy of a result directory)."""
    import warnings

    from .errors import DrillprocWarning, caller_stacklevel

    first = {}
    for row in rows:
        key = tuple(repr(row[c]) for c in SAME_RUN)
        if key in first:
            warnings.warn(f"'{first[key]['directory']}' and '{row['directory']}' hold the same result ({row['kind']} "
                          f"of {row['source_file'] or 'the same source'}, same window, figures and warnings): the table has "
                          "it twice. Leave one of them out unless that is intended.", DrillprocWarning,
                          stacklevel=caller_stacklevel())
        else:
            first[key] = row


#: the synthetic line of a campaign table that mixes synthetic runs with field measurements
MIXED_NOTE = "the rows with synthetic True are simulated or constructed; the others are field measurements"


def write_table(frame, path, *, force: bool = False) -> Path:
    """Write the campaign table as CSV atomically.

    ``# SYNTHETIC DATA`` comes first if any row is synthetic; when only some are, the line says
    that the ``synthetic`` column tells which (:data:`MIXED_NOTE`).

    Parameters
    ----------
    frame : pandas.DataFrame
        The table of :func:`collect` (it needs the ``synthetic`` column).
    path : str or Path
        Output ``.csv``.
    force : bool, default False
        Replace an existing ``path``.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OutputExistsError, UnsafeOutputError
        ``path`` exists and ``force`` is False, or is a path no output may replace.
    """
    check_path(path, "write_table", "path")
    path = Path(path)
    flags = frame["synthetic"].astype(bool)
    synthetic = bool(flags.all()) or (MIXED_NOTE if flags.any() else False)
    with atomic_file(path, force=force, suffix=".csv.tmp") as tmp:
        write_csv_table(frame, tmp, synthetic=synthetic, float_format="%.9g")
    return path
