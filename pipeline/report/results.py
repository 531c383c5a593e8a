"""The results table of a measurement report: the measured percussion performance on its own.

Without a simulation there is no Table 2 (no error rate); what a design review needs
from a test campaign is each quantity's measured mean with its uncertainty:

* ``ci95`` — the 95 % confidence interval of the mean over the accepted cycles
  (Student t on the effective number of cycles, from ``summary.json``);
* ``cycles95`` — the 2.5–97.5 % percentile range of the per-cycle values
  (from ``cycles.csv``, where the quantity is per cycle), as in Table 2;
* ``n`` and ``n_effective`` — the accepted cycles behind the mean and their effective
  number n (1 − r)/(1 + r), r the bias-corrected lag-1 autocorrelation, behind the interval
  (the stat's ``n_effective``; for the impact frequency, 1 / mean period, those of ``period_s``);
* ``combined_std_uncertainty`` — for the impact velocity, energy and power, the combined standard
  uncertainty (``summary.uncertainty.combined_std_m_s``, ``combined_std_energy_j``,
  ``combined_std_power_w``): the parameter and sensor perturbations of the sensitivity and the
  standard error of the mean, in quadrature; the CI leaves the former out. For the frequency, its
  standard error alone (``combined_std_frequency_hz``): no perturbation moves the strikes' spacing.

Functions here are pure: they take the summary dict (and optionally the per-cycle
table) and return plain rows.
"""

from __future__ import annotations

import math

from .inputs import notes_csv_lines, synthetic_csv_line
from .table2 import (METHOD_NOTE, QUANTITIES, csv_number, csv_text, cycle_range95, fmt, fmt_interval, markdown_table,
                     per_cycle_values, read_first_markdown, row_decimals, summary_value)

#: The key of each quantity's combined standard uncertainty in ``summary.uncertainty`` (the energy's, power's and
#: frequency's since session 25; the rebound velocity has none)
UNCERTAINTY_KEYS = {"impact_velocity": "combined_std_m_s", "impact_energy": "combined_std_energy_j",
                    "impact_power": "combined_std_power_w", "impact_frequency": "combined_std_frequency_hz"}

#: (quantity, unit, summary key, summary key of the 95 % CI of a plain number, cycles.csv column,
#:  summary stat that gives n and n_effective of a plain number)
RESULT_QUANTITIES = [q + ({"impact_frequency": "period_s"}.get(q[0]),) for q in QUANTITIES] + [
    ("rebound_velocity", "m/s", "rebound_velocity_m_s", None, "rebound_velocity_m_s", None)]

#: Columns of ``results.csv`` (every value column in the row's ``unit``; n and n_effective are cycles).
CSV_COLUMNS = ["quantity", "unit", "mean", "ci95_low", "ci95_high", "cycles95_low", "cycles95_high", "n",
               "n_effective", "combined_std_uncertainty"]

#: Header of the display table (Markdown, HTML, PDF).
DISPLAY_HEADER = ["quantity", "unit", "mean", "95 % CI of the mean", "95 % of cycles", "cycles",
                  "effective cycles", "combined uncertainty (1 σ)"]


def _count(stat, key):
    value = stat.get(key) if isinstance(stat, dict) else None
    return None if value is None else float(value) if key == "n_effective" else int(value)


def results(summary: dict, cycles=None) -> list[dict]:
    """Rows of the measurement's results table.

    Parameters
    ----------
    summary : dict
        ``summary.json`` of ``drillproc analyse``.
    cycles : pandas.DataFrame, optional
        ``cycles.csv`` of the analysis, for the per-cycle 2.5–97.5 % range.

    Returns
    -------
    list of dict
        One per quantity (the rebound velocity only where the summary has cycles of it):
        ``quantity, unit, mean, ci95 (lo, hi) or None, cycles95 (lo, hi) or None,
        n (int or None), n_effective (float or None), combined_std_uncertainty (float or None)``,
        values in ``unit`` (SI).
    """
    rows = []
    unc = summary.get("uncertainty") or {}
    for quantity, unit, key, ci_key, _, basis in RESULT_QUANTITIES:
        entry = summary.get(key)
        if entry is None or (quantity == "rebound_velocity" and not (isinstance(entry, dict) and entry.get("n"))):
            continue
        mean, ci = summary_value(summary, key, ci_key)
        counted = entry if isinstance(entry, dict) else summary.get(basis)
        n = _count(counted, "n")
        if n is None:
            n = int(summary["n_cycles"])
        column = None if quantity in {q for q, *_ in QUANTITIES} else key
        rows.append({
            "quantity": quantity, "unit": unit, "mean": mean, "ci95": ci,
            "cycles95": cycle_range95(per_cycle_values(cycles, quantity, column)),
            "n": n, "n_effective": _count(counted, "n_effective"),
            "combined_std_uncertainty": (float(unc[UNCERTAINTY_KEYS[quantity]])
                                         if UNCERTAINTY_KEYS.get(quantity) in unc else None),
        })
    return rows


def _ends(interval):
    return (None, None) if interval is None else interval


def results_csv(rows: list[dict], *, synthetic: str = "", notes=()) -> str:
    """``results.csv`` text (full precision; empty cells where a value is not defined).

    ``synthetic`` is :func:`pipeline.report.inputs.synthetic_note` of the input: where it is not
    empty, the ``# SYNTHETIC DATA: <note>`` comment line comes first.

    Parameters
    ----------
    rows : list of dict
        :func:`results` rows.
    synthetic : str, default ""
        The synthetic note (keyword only).
    notes : iterable of str, default ()
        :func:`pipeline.report.read_first`: ``# NOTE:`` lines after the synthetic one.

    Returns
    -------
    str
        CSV text with the :data:`CSV_COLUMNS` header; values in each row's ``unit`` (SI).
    """
    cells = ([r["quantity"], r["unit"], *map(csv_number, (r["mean"], *_ends(r["ci95"]), *_ends(r["cycles95"]),
                                                         r["n"], r["n_effective"], r["combined_std_uncertainty"]))]
             for r in rows)
    return csv_text(CSV_COLUMNS, cells, preamble=synthetic_csv_line(synthetic) + notes_csv_lines(notes))


def display_rows(rows: list[dict]) -> list[list[str]]:
    """Rows of strings for Markdown / HTML / PDF, in :data:`DISPLAY_HEADER` order.

    Parameters
    ----------
    rows : list of dict
        :func:`results` rows.

    Returns
    -------
    list of list of str
        Values rounded for display (:func:`~pipeline.report.table2.row_decimals`), ``–`` where
        undefined.
    """
    out = []
    for r in rows:
        u = r["unit"]
        n_eff = r["n_effective"]
        d = row_decimals(u, r["ci95"])
        out.append([r["quantity"].replace("_", " "), u, fmt(r["mean"], u, d), fmt_interval(r["ci95"], u, d),
                    fmt_interval(r["cycles95"], u, d), "–" if r["n"] is None else str(r["n"]),
                    "–" if n_eff is None else f"{n_eff:.1f}",
                    fmt_uncertainty(r["combined_std_uncertainty"], u)])
    return out


def fmt_uncertainty(value, unit: str) -> str:
    """``± 0.207`` (m/s, three decimals as before), else two significant digits and no fewer than whole units
    (``± 15`` J, ``± 656`` W, ``± 0.016`` Hz); ``–`` for None or a non-finite value."""
    if value is None or not math.isfinite(value):
        return "–"
    if unit == "m/s" or value <= 0:
        return f"± {value:.3f}"
    return f"± {value:.{max(0, 1 - math.floor(math.log10(value)))}f}"


#: How to read the table (Markdown, HTML and PDF).
NOTES = [
    "95 % CI of the mean: Student-t interval of the mean over the accepted cycles, on their effective "
    "number n (1 − r)/(1 + r) where successive cycles are correlated (r = r₁ + (1 + 4r₁)/n > 0, the lag-1 "
    "autocorrelation r₁ corrected for its small-sample bias); "
    "the impact frequency is 1 / mean period, so its interval and cycle counts are those of the period.",
    "95 % of cycles: 2.5–97.5 % percentile range of the per-cycle values (cycles.csv).",
    "Combined uncertainty: standard uncertainty of the mean impact velocity, energy and power from the drill "
    "parameters and sensors (piston mass, areas, friction, strike timing, sensor offsets; the CI does not "
    "include them; the energy, ½·m_p·v², with the piston mass's own term) and the standard error of the "
    "mean, in quadrature; for the frequency its standard error alone, since no parameter or sensor term "
    "moves the strikes' spacing; – where the analysis did not estimate it.",
    METHOD_NOTE.replace(" (the simulation: the model's piston at x_p = 0)", ""),
]


def results_markdown(rows: list[dict], *, synthetic: str = "", notes=()) -> str:
    """``results.md``: the table as Markdown, with a note on how to read it.

    ``synthetic``: the input's :func:`~pipeline.report.inputs.synthetic_note`, said first if not empty.

    Parameters
    ----------
    rows : list of dict
        :func:`results` rows.
    synthetic : str, default ""
        The synthetic note (keyword only).
    notes : iterable of str, default ()
        :func:`pipeline.report.read_first`, listed above the table.

    Returns
    -------
    str
        Markdown text ending in a newline.
    """
    lines = [f"**SYNTHETIC DATA** — {synthetic}.", ""] if synthetic else []
    lines += ["# Measured percussion performance", ""]
    lines += read_first_markdown(notes)
    lines += markdown_table(DISPLAY_HEADER, display_rows(rows))
    lines += [""] + NOTES + [""]
    return "\n".join(lines)
