"""Table 2 of Ma et al. 2019: measured against simulated percussion performance.

The paper's error rate is ``(simulated - measured) / measured × 100`` (errata:
10.47 m/s measured, 10.77 m/s simulated gives +2.87 %). Each row also carries
the measurement's 95 % intervals, so the reader sees whether the simulation
falls inside them:

* ``ci95`` — the 95 % confidence interval of the measured mean over cycles
  (Student t, from ``summary.json``): does the model reproduce the *mean*?
* ``cycles95`` — the 2.5–97.5 % percentile range of the measured per-cycle
  values (from ``cycles.csv``, where the quantity is per cycle): is the model
  inside the cycle-to-cycle scatter?

Functions here are pure: they take the two summary dicts (and optionally the
per-cycle table) and return plain rows.
"""

from __future__ import annotations

import csv
import io
import math

import numpy as np

from ..stats import stat_mean
from .inputs import notes_csv_lines, synthetic_csv_line

#: (quantity, unit, summary key, summary key of the 95 % CI when the value is a plain number,
#:  cycles.csv column of the per-cycle value or None)
QUANTITIES = [
    ("impact_velocity", "m/s", "impact_velocity_m_s", None, "impact_velocity_m_s"),
    ("impact_energy", "J", "impact_energy_j", None, "impact_energy_j"),
    ("impact_frequency", "Hz", "impact_frequency_hz", "impact_frequency_ci95_hz", "frequency_hz"),
    ("impact_power", "W", "impact_power_w", "impact_power_ci95_w", "impact_power_w"),
]

#: Columns of ``table2.csv``: the issue's contract first, then the 95 % intervals of the means and
#: whether the simulated value lies inside the measured one (as table2.md shows them; empty where a
#: side has none, e.g. one cycle).
CSV_COLUMNS = ["quantity", "unit", "measured", "simulated", "error_rate_pct", "measured_ci95_low",
               "measured_ci95_high", "simulated_ci95_low", "simulated_ci95_high", "simulated_in_measured_ci95",
               "measured_cycles95_low", "measured_cycles95_high", "simulated_in_measured_cycles95"]

#: What each quantity of Table 2 and of the results table is, and what the power's interval is
#: (Markdown, HTML and PDF): the paper defines the impact energy as ½·m_p·v² without an equation
#: number (errata: 0.5 · 7.93 · 10.47² = 434.6 J) and the power as energy × frequency.
METHOD_NOTE = ("Quantities: impact velocity = −v_p just before each strike, v_p reconstructed from P1 and P2 "
               "by eq. 11 (with eq. 12) integrated between two strikes under the closed-period condition "
               "eq. 27 (the simulation: the model's piston at x_p = 0); impact energy = ½·m_p·v² per cycle; "
               "impact frequency = 1 / mean period of the accepted cycles, its interval that of the mean "
               "period; impact power = mean energy × frequency, its interval that of the mean per-cycle "
               "power (energy / period), its range of the cycles that of the per-cycle power.")

#: Decimals shown in table2.md / the HTML per unit (the CSV keeps full precision).
DECIMALS = {"m/s": 2, "J": 2, "Hz": 2, "W": 0}   # W: a 95 % half-width of tens of W (was 1: "18443.3 W")


def error_rate_pct(measured: float, simulated: float) -> float:
    """Relative deviation of the simulation, % : (simulated − measured) / measured × 100.

    NaN when the measured value is zero or not finite.

    Parameters
    ----------
    measured, simulated : float
        The two values, in one unit.

    Returns
    -------
    float
        %.
    """
    if not (math.isfinite(measured) and math.isfinite(simulated)) or measured == 0:
        return math.nan
    return (simulated - measured) / measured * 100.0


def summary_value(summary: dict, key: str, ci_key: str | None = None) -> tuple[float, tuple | None]:
    """Value and 95 % CI of one quantity of a summary (a stat dict or a plain number).

    Parameters
    ----------
    summary : dict
        A ``summary.json`` document.
    key : str
        The quantity's key (``"impact_velocity_m_s"``); a stat dict or a plain number.
    ci_key : str, optional
        Key of the interval of a plain number (``"impact_frequency_ci95_hz"``).

    Returns
    -------
    tuple of (float, tuple of (float, float) or None)
        The mean (NaN when missing or n = 0) and the 95 % CI, in the quantity's SI unit.
    """
    entry = summary.get(key)
    if isinstance(entry, dict):
        ci = entry.get("ci95")
        return stat_mean(entry), (tuple(float(c) for c in ci) if ci and entry.get("n", 1) else None)
    value = math.nan if entry is None else float(entry)
    ci = summary.get(ci_key) if ci_key else None
    return value, (tuple(float(c) for c in ci) if ci else None)


def per_cycle_values(cycles, quantity: str, column: str | None = None) -> np.ndarray | None:
    """Accepted per-cycle values of ``quantity`` from a cycles table, or None if not per cycle.

    ``cycles`` is a :class:`pandas.DataFrame` (``cycles.csv``) or None. The
    impact frequency per cycle is ``1 / period_s`` when only the period is given.
    ``column`` names the cycles.csv column of a quantity not in :data:`QUANTITIES`.

    Parameters
    ----------
    cycles : pandas.DataFrame or None
        The cycles table.
    quantity : str
        A quantity of :data:`QUANTITIES` (``"impact_velocity"``), or another with ``column``.
    column : str, optional
        Its cycles.csv column.

    Returns
    -------
    ndarray, shape (n,) or None
        The finite values of the accepted cycles (:func:`accepted_mask`), SI; None when there are none.
    """
    if cycles is None:
        return None
    if column is None:
        column = {q: c for q, _, _, _, c in QUANTITIES}[quantity]
    if column is None:
        return None
    if column in cycles:
        values = cycles[column].to_numpy(dtype=float)
    elif quantity == "impact_frequency" and "period_s" in cycles:
        with np.errstate(divide="ignore", invalid="ignore"):
            values = 1.0 / cycles["period_s"].to_numpy(dtype=float)
    else:
        return None
    values = values[accepted_mask(cycles)]
    values = values[np.isfinite(values)]
    return values if values.size else None


def accepted_mask(cycles) -> np.ndarray:
    """Boolean mask of the accepted cycles of a cycles table (all rows if it has no status).

    The status is read from an ``accepted`` column (bool, or ``true``/``1``/``yes``), else a
    ``status`` column (``ok``/``accepted``), else a ``reason`` column (empty: accepted).

    Parameters
    ----------
    cycles : pandas.DataFrame
        The cycles table.

    Returns
    -------
    ndarray of bool, shape (n_rows,)
    """
    n = len(cycles)
    mask = np.ones(n, dtype=bool)
    if "accepted" in cycles:
        col = cycles["accepted"]
        if col.dtype == bool:
            mask &= col.to_numpy()
        else:
            mask &= col.astype(str).str.strip().str.lower().isin(["true", "1", "yes"]).to_numpy()
    elif "status" in cycles:
        mask &= cycles["status"].astype(str).str.strip().str.lower().isin(["ok", "accepted"]).to_numpy()
    elif "reason" in cycles:
        reason = cycles["reason"]
        mask &= (reason.isna() | (reason.astype(str).str.strip() == "")).to_numpy()
    return mask


def cycle_range95(values) -> tuple | None:
    """The 2.5–97.5 % percentile range of per-cycle values (None for fewer than two).

    Parameters
    ----------
    values : ndarray, shape (n,) or None
        Per-cycle values (:func:`per_cycle_values`).

    Returns
    -------
    tuple of (float, float) or None
        (2.5 %, 97.5 %) percentiles, in the unit of ``values``.
    """
    if values is None or values.size < 2:
        return None
    return tuple(float(v) for v in np.percentile(values, [2.5, 97.5]))


def _inside(value: float, interval) -> bool | None:
    if interval is None or not math.isfinite(value):
        return None
    lo, hi = min(interval), max(interval)
    return bool(lo <= value <= hi)


def table2(measured: dict, simulated: dict, measured_cycles=None) -> list[dict]:
    """Rows of Table 2 with the measured 95 % intervals.

    Parameters
    ----------
    measured, simulated : dict
        ``summary.json`` of ``drillproc analyse`` and of ``drillproc simulate``.
    measured_cycles : pandas.DataFrame, optional
        ``cycles.csv`` of the analysis, for the per-cycle 2.5–97.5 % range.

    Returns
    -------
    list of dict
        One per quantity: ``quantity, unit, measured, simulated, error_rate_pct,
        measured_ci95 (lo, hi) or None, simulated_in_ci95 (bool or None),
        measured_cycles95 (lo, hi) or None, simulated_in_cycles95``.
    """
    rows = []
    for quantity, unit, key, ci_key, _ in QUANTITIES:
        m_value, m_ci = summary_value(measured, key, ci_key)
        s_value, s_ci = summary_value(simulated, key, ci_key)
        cycles95 = cycle_range95(per_cycle_values(measured_cycles, quantity))
        rows.append({
            "quantity": quantity, "unit": unit, "measured": m_value, "simulated": s_value,
            "error_rate_pct": error_rate_pct(m_value, s_value),
            "measured_ci95": m_ci, "simulated_ci95": s_ci,
            "simulated_in_ci95": _inside(s_value, m_ci),
            "measured_cycles95": cycles95, "simulated_in_cycles95": _inside(s_value, cycles95),
        })
    return rows


def csv_number(value) -> str:
    """A CSV cell at full precision: an int as is, a float to 10 significant digits, "" if None or not finite.

    Parameters
    ----------
    value : int, float or None
        The value.

    Returns
    -------
    str
    """
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return ""
    return str(value) if isinstance(value, int) else format(value, ".10g")


def csv_text(header: list[str], cells, *, preamble: str = "") -> str:
    """A report CSV: ``preamble`` (the synthetic comment line or ""), the header, one line per row of ``cells``.

    Parameters
    ----------
    header : list of str
        Column names.
    cells : iterable of list
        Rows of cell values (written with :func:`csv.writer`).
    preamble : str, default ""
        Text written before the header (keyword only).

    Returns
    -------
    str
        CSV text with ``\n`` line ends.
    """
    buf = io.StringIO()
    buf.write(preamble)
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(cells)
    return buf.getvalue()


def table2_csv(rows: list[dict], *, synthetic: str = "", notes=()) -> str:
    """``table2.csv`` text: ``quantity,unit,measured,simulated,error_rate_pct``, then the 95 % intervals
    and ``simulated_in_measured_ci95``, then the measured cycles' 95 % range and
    ``simulated_in_measured_cycles95``, as table2.md shows them (:data:`CSV_COLUMNS`; full precision).

    ``synthetic`` is :func:`pipeline.report.inputs.synthetic_note` of the inputs: where it is not
    empty, the ``# SYNTHETIC DATA: <note>`` comment line comes first.

    Parameters
    ----------
    rows : list of dict
        :func:`table2` rows.
    synthetic : str, default ""
        The synthetic note (keyword only).
    notes : iterable of str, default ()
        :func:`pipeline.report.read_first`: ``# NOTE:`` lines after the synthetic one.

    Returns
    -------
    str
        CSV text; values in each row's SI ``unit``, the error rate in %.
    """
    def ends(ci):
        return (ci[0], ci[1]) if ci else (None, None)

    def flag(inside):
        return "" if inside is None else str(bool(inside)).lower()

    return csv_text(CSV_COLUMNS, ([r["quantity"], r["unit"],
                                   *map(csv_number, (r["measured"], r["simulated"], r["error_rate_pct"],
                                                     *ends(r["measured_ci95"]), *ends(r["simulated_ci95"]))),
                                   flag(r["simulated_in_ci95"]),
                                   *map(csv_number, ends(r.get("measured_cycles95"))),
                                   flag(r.get("simulated_in_cycles95"))]
                                  for r in rows), preamble=synthetic_csv_line(synthetic) + notes_csv_lines(notes))


#: At most this many decimals more than :data:`DECIMALS` when the interval asks for them.
MAX_EXTRA_DECIMALS = 2


def row_decimals(unit: str, interval=None) -> int:
    """Decimals of one table row: the unit's :data:`DECIMALS`, or more, so that the 95 % CI's
    half-width shows two significant digits (at most :data:`MAX_EXTRA_DECIMALS` more).

    Rounded to the unit's decimals, a mean of 10.4952 m/s with its interval [10.4671, 10.5233]
    read "10.50 [10.47, 10.52]": a mean that looked to sit near the top of a symmetric interval,
    and a value the analysis printed as 10.495. With three decimals: "10.495 [10.467, 10.523]".

    Parameters
    ----------
    unit : str
        The row's unit (``"m/s"``, ``"J"``, ``"Hz"``, ``"W"``; others get 3 decimals).
    interval : tuple of (float, float), optional
        The row's 95 % CI, in ``unit``.

    Returns
    -------
    int
        Number of decimals.
    """
    base = DECIMALS.get(unit, 3)
    if interval is None:
        return base
    half = (float(interval[1]) - float(interval[0])) / 2.0
    if not (math.isfinite(half) and half > 0):
        return base
    wanted = 1 - math.floor(math.log10(half))          # two significant digits of the half-width
    return int(min(max(base, wanted), base + MAX_EXTRA_DECIMALS))


def fmt(value, unit: str, decimals: int | None = None) -> str:
    """A value rounded for display in ``unit`` (``decimals``: :func:`row_decimals`, default the unit's).

    Parameters
    ----------
    value : float or None
        The value, in ``unit``.
    unit : str
        Its unit (chooses the default decimals, :data:`DECIMALS`).
    decimals : int, optional
        Decimals to show.

    Returns
    -------
    str
        ``–`` for None or a non-finite value.
    """
    if value is None or not math.isfinite(value):
        return "–"
    return f"{value:.{DECIMALS.get(unit, 3) if decimals is None else decimals}f}"


def fmt_interval(interval, unit: str, decimals: int | None = None) -> str:
    """An interval as ``[lo, hi]`` with :func:`fmt`, ``–`` for None.

    Parameters
    ----------
    interval : tuple of (float, float) or None
        The interval, in ``unit``.
    unit : str
        Its unit.
    decimals : int, optional
        Decimals to show.

    Returns
    -------
    str
    """
    if interval is None:
        return "–"
    return f"[{fmt(interval[0], unit, decimals)}, {fmt(interval[1], unit, decimals)}]"


def fmt_inside(flag) -> str:
    """``yes``, ``no`` or ``–`` for an inside-the-interval flag (True, False, None).

    Parameters
    ----------
    flag : bool or None

    Returns
    -------
    str
    """
    return {True: "yes", False: "no", None: "–"}[flag]


def fmt_pct(value) -> str:
    """A percentage with sign and two decimals (``+2.87 %``), ``–`` for None or a non-finite value.

    A value that rounds to zero is ``0.00 %``, without a sign (``-0.00 %`` would claim a direction the
    printed digits do not show).

    Parameters
    ----------
    value : float or None
        The percentage.

    Returns
    -------
    str
    """
    if value is None or not math.isfinite(value):
        return "–"
    text = f"{value:+.2f}"
    return ("0.00" if text in ("+0.00", "-0.00") else text) + " %"


#: Header of the display table (Markdown and HTML).
DISPLAY_HEADER = ["quantity", "unit", "measured", "simulated", "error rate",
                  "measured 95 % CI of the mean", "simulated inside CI",
                  "measured 95 % of cycles", "simulated inside cycle range"]


def display_rows(rows: list[dict]) -> list[list[str]]:
    """Rows of strings for Markdown / HTML, in :data:`DISPLAY_HEADER` order.

    Parameters
    ----------
    rows : list of dict
        :func:`table2` rows.

    Returns
    -------
    list of list of str
        Values rounded for display (:func:`row_decimals`), ``–`` where undefined.
    """
    out = []
    for r in rows:
        u = r["unit"]
        d = row_decimals(u, r["measured_ci95"])
        out.append([r["quantity"].replace("_", " "), u, fmt(r["measured"], u, d), fmt(r["simulated"], u, d),
                    fmt_pct(r["error_rate_pct"]), fmt_interval(r["measured_ci95"], u, d),
                    fmt_inside(r["simulated_in_ci95"]), fmt_interval(r["measured_cycles95"], u, d),
                    fmt_inside(r["simulated_in_cycles95"])])
    return out


def markdown_table(header: list[str], cells: list[list[str]]) -> list[str]:
    """A Markdown table: the header row, the rule, one line per row of ``cells``.

    Parameters
    ----------
    header : list of str
        Column names.
    cells : list of list of str
        Rows.

    Returns
    -------
    list of str
        The table's lines.
    """
    return (["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
            + ["| " + " | ".join(row) + " |" for row in cells])


def systematic_note(measured_summary: dict, simulated_summary: dict) -> str:
    """How far the simulated impact velocity lies from the measured one in the measurement's combined uncertainty.

    The CI of Table 2 is the scatter of the cycles only (a few hundredths of a per cent on a steady
    run); the measured velocity's combined standard uncertainty from the drill parameters and
    sensors (``summary.uncertainty.combined_std_m_s``, the Sensitivity) is what a model can be
    expected to agree within. ``""`` when the summary has none.

    Parameters
    ----------
    measured_summary, simulated_summary : dict
        ``summary.json`` of the analysis and of the simulation.

    Returns
    -------
    str
        One paragraph; velocities in m/s.
    """
    sd = (measured_summary.get("uncertainty") or {}).get("combined_std_m_s")
    stat = measured_summary.get("impact_velocity_m_s")
    vm, vs = stat_mean(stat), stat_mean(simulated_summary.get("impact_velocity_m_s"))
    if sd is None or not all(math.isfinite(float(x)) for x in (sd, vm, vs)) or not sd > 0 or not vm:
        return ""
    ci = stat.get("ci95") if isinstance(stat, dict) else None
    against = f" (the CI's half-width: {(ci[1] - ci[0]) / 2.0:.3f} m/s)" if ci else ""
    ratio = abs(vs - vm) / sd
    # a verdict at the usual coverage factor, and the energy's share (E = ½·m_p·v²: twice the relative
    # uncertainty); the note gave the ratio alone, which a reviewer had to judge (session 18's review)
    verdict = ("within" if ratio <= 2.0 else "beyond") + " the expanded uncertainty at k = 2 (about 95 %)"
    return (f"Systematic: the combined standard uncertainty of the measured impact velocity from the drill "
            f"parameters and sensors (Sensitivity, each tolerance taken as one standard uncertainty) is "
            f"{sd:.3f} m/s ({100.0 * sd / abs(vm):.1f} %){against}; the simulated velocity differs from the "
            f"measured one by {abs(vs - vm):.3f} m/s, {ratio:.2f} times that uncertainty: {verdict}. "
            f"{energy_share(measured_summary, sd, vm)}; the simulated model's own parameters are taken as exact.")


def energy_share(measured_summary: dict, sd: float, vm: float) -> str:
    """The systematic note's sentence on the energy: its own combined uncertainty where the analysis gives one
    (the piston-mass term nearly cancels in ½·m_p·v², so it is less than twice the velocity's relative one: the
    note said "twice", 3.9 % on the bundled sample against its 3.6 %; session 25), else twice the velocity's."""
    unc = measured_summary.get("uncertainty") or {}
    e = stat_mean(measured_summary.get("impact_energy_j"))
    ue = unc.get("combined_std_energy_j")
    if isinstance(ue, (int, float)) and math.isfinite(ue) and e and math.isfinite(e):
        rel = (ue / abs(e)) / (sd / abs(vm))
        said = ("less than twice the velocity's relative one: the piston-mass term nearly cancels in ½·m_p·v²"
                if rel < 1.9 else "about twice the velocity's relative one")
        return (f"The impact energy's combined standard uncertainty from the same terms is {ue:.3g} J "
                f"({100.0 * ue / abs(e):.1f} %, {said})")
    return f"The impact energy's relative uncertainty from the same terms is about twice the velocity's " \
           f"({200.0 * sd / abs(vm):.1f} %)"


def read_first_markdown(notes) -> list[str]:
    """Markdown lines of :func:`pipeline.report.read_first` notes, under a heading ([] without notes)."""
    notes = list(notes or ())
    return (["**Read before the numbers:**", ""] + [f"- {n}" for n in notes] + [""]) if notes else []


def table2_markdown(rows: list[dict], *, synthetic: str = "", systematic: str = "", notes=()) -> str:
    """``table2.md``: the same table as Markdown, with the intervals and a note on how to read it.

    ``synthetic``: the inputs' :func:`~pipeline.report.inputs.synthetic_note`, said first if not empty;
    ``systematic``: :func:`systematic_note`, said last if not empty.

    Parameters
    ----------
    rows : list of dict
        :func:`table2` rows.
    synthetic : str, default ""
        The synthetic note (keyword only).
    systematic : str, default ""
        The systematic note (keyword only).
    notes : iterable of str, default ()
        :func:`pipeline.report.read_first`, listed above the table.

    Returns
    -------
    str
        Markdown text ending in a newline.
    """
    lines = [f"**SYNTHETIC DATA** — {synthetic}.", ""] if synthetic else []
    lines += ["# Table 2: measured against simulated percussion performance", ""]
    lines += read_first_markdown(notes)
    lines += markdown_table(DISPLAY_HEADER, display_rows(rows))
    lines += ["", "Error rate = (simulated − measured) / measured × 100, as in Ma et al. 2019, Table 2.",
              "95 % CI of the mean: Student-t interval of the measured mean over the accepted cycles, on their "
              "effective number n (1 − r)/(1 + r) where successive cycles are correlated "
              "(r = r₁ + (1 + 4r₁)/n > 0, the lag-1 autocorrelation r₁ corrected for its small-sample bias).",
              "95 % of cycles: 2.5–97.5 % percentile range of the measured per-cycle values.",
              METHOD_NOTE]
    lines += [systematic, ""] if systematic else [""]
    return "\n".join(lines)
