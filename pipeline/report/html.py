"""The self-contained HTML report: inline CSS, every figure a base64 PNG data URI, no scripts."""

from __future__ import annotations

import base64
import html
import io
import math

from ..params import RUN_SETTINGS
from ..stats import stat_mean
from .._words import count, mask_numbers
from . import provenance
from .table2 import DISPLAY_HEADER, METHOD_NOTE, display_rows, error_rate_pct, fmt, fmt_pct

PNG_DPI = 110

CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif;
       max-width: 1060px; margin: 0 auto; padding: 0 18px 40px; color: #1d1d1f; line-height: 1.45; }
h1 { font-size: 1.6em; margin: 18px 0 4px; }
h2 { font-size: 1.25em; margin-top: 30px; border-bottom: 1px solid #ddd; padding-bottom: 3px; }
h3 { font-size: 1.05em; margin-bottom: 4px; }
.banner { background: #b00020; color: #fff; padding: 10px 14px; font-weight: 600; margin: 0 -18px;
          border-radius: 0 0 6px 6px; }
.sub { color: #555; font-size: 0.92em; margin: 0 0 8px; }
table { border-collapse: collapse; margin: 8px 0 6px; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 4px 8px; text-align: left; vertical-align: top; }
th { background: #f1f3f6; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
tr.differs td { background: #fff4d6; }
td.yes { color: #1b7f3b; font-weight: 600; } td.no { color: #b00020; font-weight: 600; }
figure { margin: 18px 0; }
figure img { max-width: 100%; height: auto; border: 1px solid #e2e2e2; }
figcaption { font-size: 0.88em; color: #444; margin-top: 4px; }
.note { font-size: 0.88em; color: #444; }
.warnings { border: 1px solid #e0a800; background: #fff8e1; padding: 4px 14px; margin: 10px 0; }
.warnings h2 { border: none; margin-top: 6px; font-size: 1.1em; }
.warnings li { font-size: 0.9em; margin: 3px 0; }
code, .mono { font-family: "DejaVu Sans Mono", Menlo, Consolas, monospace; font-size: 0.85em; }
.mono { white-space: pre-wrap; word-break: break-all; background: #f7f7f9; padding: 6px 8px;
        border: 1px solid #eee; }
details { margin: 6px 0; } summary { cursor: pointer; }
"""


def png_bytes(figure, dpi: int = PNG_DPI) -> bytes:
    """PNG encoding of a matplotlib figure.

    Parameters
    ----------
    figure : matplotlib.figure.Figure
        The figure.
    dpi : int, default 110
        Resolution, dots per inch.

    Returns
    -------
    bytes
    """
    buf = io.BytesIO()
    figure.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def data_uri(png: bytes) -> str:
    """A ``data:image/png;base64,...`` URI of PNG bytes, for an ``<img src>`` in the self-contained HTML.

    Parameters
    ----------
    png : bytes
        PNG data (:func:`png_bytes`).

    Returns
    -------
    str
    """
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def esc(text) -> str:
    """``text`` (converted with ``str``) escaped for HTML text and attribute values, quotes included.

    Parameters
    ----------
    text : object

    Returns
    -------
    str
    """
    return html.escape(str(text), quote=True)


def _table(header, rows, *, numeric=(), row_class=None) -> str:
    out = ["<table>", "<tr>" + "".join(f"<th>{esc(h)}</th>" for h in header) + "</tr>"]
    for i, cells in enumerate(rows):
        cls = f' class="{row_class(i)}"' if row_class and row_class(i) else ""
        tds = []
        for j, cell in enumerate(cells):
            classes = []
            if j in numeric:
                classes.append("num")
            if cell in ("yes", "no"):
                classes.append(cell)
            attr = f' class="{" ".join(classes)}"' if classes else ""
            tds.append(f"<td{attr}>{esc(cell)}</td>")
        out.append(f"<tr{cls}>" + "".join(tds) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def _stat_text(stat, scale=1.0, digits=4) -> str:
    """``mean ± std (n = …)``; the mean to ``digits`` significant digits, trailing zeros kept, so that
    a measured 23.57 ms and a simulated 23.51 ms period do not both read 23.6 / 23.5."""
    if not math.isfinite(stat_mean(stat)):
        return "–"
    return f"{stat['mean'] * scale:#.{digits}g} ± {stat.get('std', math.nan) * scale:.2g} (n = {stat.get('n', '?')})"


#: further summary quantities shown beside Table 2: key, label, display scale, unit
OTHER_QUANTITIES = [
    ("rebound_velocity_m_s", "rebound velocity", 1.0, "m/s"),
    ("period_s", "period", 1e3, "ms"),
    ("valve_impact_velocity_m_s", "valve impact velocity", 1.0, "m/s"),
    ("valve_reversal_time_ms", "valve reversal time", 1.0, "ms"),
    ("p2_peak_braking_pa", "rear-chamber peak while braking", 1e-6, "MPa"),
    ("p2_fluctuation_braking_pa", "rear-chamber fluctuation while braking (RMS about the trend)", 1e-6, "MPa"),
]


def reason_kind(reason: str) -> str:
    """A rejection reason with its measured numbers replaced by '…', so like reasons group together.

    The numbers of identifiers stay (``"non-finite P1/P2 samples"`` is not ``"non-finite P…/P… samples"``).

    Parameters
    ----------
    reason : str
        A rejection reason (``"period 0.031 s is 1.4 times the median"``).

    Returns
    -------
    str
    """
    return mask_numbers(reason)


def _rejections(summary) -> str:
    rejected = summary.get("rejected") or []
    if not rejected:
        return "none"
    counts = {}
    for r in rejected:
        kind = reason_kind(r["reason"])
        counts[kind] = counts.get(kind, 0) + 1
    return "; ".join(f"{n} × {reason}" for reason, n in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))


#: summary.detector.strike_criteria key -> what timed the strike (README, Analysis, steps 5-6)
CRITERIA = {"p2_onset": "onset of the rear-chamber (P2) rebound spike",
            "p1_expansion_kink": "front-chamber (P1) expansion kink, the rear chamber being at the cavitation floor"}


def strike_criteria_text(summary) -> str:
    """Which criterion timed the strikes of a summary, with counts.

    Parameters
    ----------
    summary : dict
        A ``summary.json`` document (its ``detector.strike_criteria`` counts are read).

    Returns
    -------
    str
        ``"not recorded"`` for an analysis summary without the counts.
    """
    counts = (summary.get("detector") or {}).get("strike_criteria")
    if summary.get("kind") == "simulation":
        return "the model's strike event (x_p = 0)"
    if not counts:
        return "not recorded"
    text = "; ".join(f"{n} by the {CRITERIA.get(c, c)}" for c, n in counts.items() if n) or "none"
    if counts.get("p1_expansion_kink"):
        # the paper times every strike from the rear-chamber spike: say where this analysis does not
        text += (" (a deviation from the paper's rule, which times every strike from the P2 spike: after a "
                 "cavitated rear chamber that spike comes late by the void's collapse, ~0.5 ms, several % in "
                 "impact velocity; README, Analysis step 6)")
    return text


MAX_LISTED_REJECTIONS = 300


def _rejection_list(summary) -> list[list[str]]:
    rows = []
    for r in (summary.get("rejected") or [])[:MAX_LISTED_REJECTIONS]:
        t0, t1 = r.get("start_time_s"), r.get("end_time_s")
        span = f"{t0:.4f} to {t1:.4f}" if isinstance(t0, (int, float)) and isinstance(t1, (int, float)) else "–"
        rows.append([str(r.get("cycle", "–")), span, r["reason"]])
    return rows


def _inputs(context) -> list:
    """``[(label, ResultSet)]`` of the report: the measurement, then the simulation if there is one."""
    out = [("measured", context["measured"])]
    if context.get("simulated") is not None:
        out.append(("simulated", context["simulated"]))
    return out


def _warnings_block(context) -> list[str]:
    """What the analysis warned about and what the report had to leave out."""
    warned = ([("ingest", w) for w in context.get("ingest_warnings", [])]
              + [("analysis", w) for w in context.get("warnings", [])] + [("report", n) for n in context.get("notes", [])])
    if not warned:
        return ['<p class="note" id="warnings"><b>Warnings:</b> none. Neither the ingest nor the analysis '
                "raised a warning (summary.warnings is empty) and the report left nothing out.</p>"]
    return (['<div class="warnings" id="warnings"><h2>Warnings: read before the numbers</h2><ul>']
            + [f"<li><b>{esc(who)}:</b> {esc(text)}</li>" for who, text in warned] + ["</ul></div>"])


def other_quantities(context) -> list[tuple]:
    """The :data:`OTHER_QUANTITIES` the report's main table does not already hold, so each is shown once.

    The measurement report's results table holds the rebound velocity; Table 2 holds none of them.

    Parameters
    ----------
    context : dict
        The report context :func:`pipeline.report.build_report` assembles (``measured``,
        ``simulated``, ``table``, ``figures``, ``notes``, ``warnings``, ``versions``,
        ``parameters`` ...).

    Returns
    -------
    list of tuple of (str, str, float, str)
        ``(summary key, label, display scale, display unit)`` entries of :data:`OTHER_QUANTITIES`.
    """
    from .results import RESULT_QUANTITIES

    tabled = {row["quantity"] for row in context["table"]}
    keys = {key for quantity, _, key, *_ in RESULT_QUANTITIES if quantity in tabled}
    return [q for q in OTHER_QUANTITIES if q[0] not in keys]


def other_error_rate(key, inputs) -> str:
    """Table 2's error rate of another quantity (the rebound velocity, the period, ...), ``–`` without two
    inputs or a value on either side: the demo's rebound velocity, +11 % simulated against measured, stood
    without one (session 18's review)."""
    if len(inputs) != 2:
        return "–"
    (_, m), (_, s_) = inputs
    summaries = [getattr(r, "summary", r) for r in (m, s_)]
    return fmt_pct(error_rate_pct(*(stat_mean(x.get(key)) for x in summaries)))


def _other_quantities(context, inputs) -> list[str]:
    rows = []
    compared = len(inputs) == 2
    for key, label, scale, unit in other_quantities(context):
        if any(key in r.summary for _, r in inputs):
            rows.append([label, unit] + [_stat_text(r.summary.get(key), scale) for _, r in inputs]
                        + ([other_error_rate(key, inputs)] if compared else []))
    if not rows:
        return []
    return ["<h3>Other per-cycle quantities (mean ± std)</h3>",
            _table(["quantity", "unit"] + [label for label, _ in inputs] + (["error rate"] if compared else []),
                   rows)]


def _cycles(inputs) -> list[str]:
    parts = ["<h3>Cycles</h3>"]
    parts.append(_table(["", "strikes", "cycles accepted", "cycles rejected", "partial cycles at the ends",
                         "strikes timed", "rejections (partial cycles included)"],
                        [[label, str(x["n_strikes"]), str(x["n_cycles"]), str(x["n_cycles_rejected"]),
                          str(x.get("n_partial_cycles", sum(1 for r in x.get("rejected") or [] if "cycle" not in r))),
                          strike_criteria_text(x), _rejections(x)]
                         for label, x in ((label, r.summary) for label, r in inputs)]))
    for label, summary in ((label, r.summary) for label, r in inputs):
        rows = _rejection_list(summary)
        if rows:
            more = len(summary["rejected"]) - len(rows)
            # the measured list holds the partial cycles at the ends too, which the header does not count
            parts.append(f"<details><summary>Rejected and partial {esc(label)} cycles, one by one "
                         f"({len(summary['rejected'])})"
                         "</summary>")
            parts.append(_table(["cycle", "time [s]", "reason"], rows))
            if more > 0:
                parts.append(f'<p class="note">… and {more} more (summary.json lists them all).</p>')
            parts.append("</details>")
    return parts


def _sensitivity(ms) -> list[str]:
    unc = ms.get("uncertainty") or {}
    sens = unc.get("impact_velocity_sensitivity") or []
    if not sens:
        return []
    parts = ["<h3>Sensitivity of the measured impact velocity and energy to the parameters</h3>",
             _table(["parameter", "perturbation", "Δ impact velocity [m/s]", "Δ [%]", "Δ impact energy [J]"],
                    [[e["parameter"], e["perturbation"], f"{e['delta_impact_velocity_m_s']:+.3f}",
                      (f"{e['delta_impact_velocity_pct']:+.2f}" if "delta_impact_velocity_pct" in e
                       else "–"),
                      (f"{e['delta_impact_energy_j']:+.2f}" if "delta_impact_energy_j" in e else "–")]
                     for e in sens], numeric={2, 3, 4})]
    if "combined_std_m_s" in unc:
        more = ""
        if "combined_std_energy_j" in unc:
            more = (f"; of the mean impact energy {unc['combined_std_energy_j']:.3g} J (½·m_p·v² with the perturbed "
                    "velocity, and the perturbed mass for m_p)"
                    + (f", of the impact power {unc['combined_std_power_w']:.3g} W (the energy's change times the "
                       "frequency, which no term moves)" if "combined_std_power_w" in unc else ""))
        parts.append(f'<p class="note">Combined standard uncertainty of the mean impact velocity (these '
                     f"perturbations and the standard error of the mean, in quadrature): "
                     f"{unc['combined_std_m_s']:.3f} m/s{more}.</p>")
    return parts


def _figures(context) -> list[str]:
    parts = ["<h2>Figures</h2>"]
    for number, fig in enumerate(context["figures"], start=1):
        parts.append(f'<figure id="fig-{esc(fig.key)}">'
                     f'<img src="{data_uri(fig.png)}" alt="{esc(fig.title)}">'
                     f"<figcaption><b>Figure {number}. {esc(fig.title)}.</b> {esc(fig.caption)}</figcaption>"
                     "</figure>")
    return parts


def _cavitation(inputs) -> list[str]:
    from .figures import CAVITATION_KEYS

    compared = len(inputs) > 1
    cav_m = inputs[0][1].summary["cavitation"]
    band = cav_m.get("band_pa") or {}
    bands = ", ".join(f"{ch} {v * 1e-6:.2f} MPa" for ch, v in band.items())
    if not band:
        band_text = ""
    elif compared:
        band_text = (" Measured: a 44 µs moving average within a band above the floor that covers the sensor's "
                     "noise and zero offset (" + bands + "); simulated: the model's own pressure at the floor.")
    else:
        band_text = (" Counted on a 44 µs moving average within a band above the floor that covers the sensor's "
                     "noise and zero offset (" + bands + ").")
    return ["<h2>Cavitation summary</h2>",
            f'<p class="note">Time per cycle at or below the cavitation floor '
            f'{fmt(cav_m["threshold_pa"] * 1e-6, "MPa")} MPa gauge (paper: the chamber pressure cannot '
            f"fall below −0.09 MPa).{esc(band_text)}</p>",
            _table(["chamber"] + [f"{label} [ms per cycle]" for label, _ in inputs],
                   [[label] + [_stat_text(r.summary["cavitation"].get(k)) for _, r in inputs]
                    for k, label in CAVITATION_KEYS])]


#: heading of each input's source in the provenance section
SOURCE_HEADINGS = {"measured": "Analysed recording (measured)", "simulated": "Simulation source"}


def _provenance(context, inputs) -> list[str]:
    parts = ["<h2>Inputs and processing history</h2>", "<h3>Files</h3>"]
    file_rows = []
    for label, result in inputs:
        for f in result.files:
            file_rows.append([label, f["path"], str(f["size_bytes"]), f["sha256"]])
    parts.append(_table(["input", "file", "bytes", "sha256"], file_rows, numeric={2}))
    for label, result in inputs:
        parts.append(f"<h3>{esc(SOURCE_HEADINGS[label])}</h3>")
        parts.append('<div class="mono">' + esc("\n".join(provenance.source_lines(result.summary))) + "</div>")
    ms = inputs[0][1].summary
    params = context["parameters"]
    parts.append('<h3 id="drill-parameters">Drill parameters</h3>')
    if len(inputs) > 1:
        ss = inputs[1][1].summary
        n_diff = sum(r["differs"] for r in params)
        settings = [r["name"] for r in params if r["name"] in RUN_SETTINGS]
        files = [f"{label} {text}" for label, text in (("analysis", provenance.parameter_files_text(ms)),
                                                         ("simulation", provenance.parameter_files_text(ss))) if text]
        parts.append(f'<p class="note">{n_diff} of {len(params) - len(settings)} drill parameters differ between '
                     "the measured analysis and the simulation (highlighted, listed first)"
                     + (f"; the simulator's run settings ({esc(', '.join(settings))}) are listed but not compared, "
                        "since the analysis reads none of them" if settings else "")
                     + ". Sources: analysis "
                     f"{esc(', '.join(ms.get('parameter_sources', [])) or '(not recorded)')}; simulation "
                     f"{esc(', '.join(ss.get('parameter_sources', [])) or '(not recorded)')}."
                     + (f" Parameter files: {esc('; '.join(files))}." if files else "") + "</p>")
        differing = [r for r in params if r["differs"]]
        if differing:
            parts.append(_table(["parameter", "unit", "analysis", "simulation"],
                                [[r["name"], r["unit"], provenance.fmt_value(r["analysis"]),
                                  provenance.fmt_value(r["simulation"])] for r in differing],
                                numeric={2, 3}, row_class=lambda i: "differs"))
        parts.append("<details><summary>All parameters (SI units of the parameter file)</summary>")
        parts.append(_table(["parameter", "unit", "analysis", "simulation"],
                            [[r["name"], r["unit"], provenance.fmt_value(r["analysis"]),
                              provenance.fmt_value(r["simulation"])] for r in params], numeric={2, 3},
                            row_class=lambda i: "differs" if params[i]["differs"] else ""))
        parts.append("</details>")
    else:
        parts.append(f'<p class="note">The {len(params)} drill parameters the analysis used, in the SI units of '
                     "the parameter file. Sources: "
                     f"{esc(', '.join(ms.get('parameter_sources', [])) or '(not recorded)')}."
                     + (f" Parameter file: {esc(provenance.parameter_files_text(ms))}."
                        if provenance.parameter_files_text(ms) else "") + "</p>")
        parts.append(_table(["parameter", "unit", "value"],
                            [[r["name"], r["unit"], provenance.fmt_value(r["analysis"])] for r in params],
                            numeric={2}))
    parts.append("<h3>Versions</h3>")
    vrows = [["drew this report", ", ".join(f"{k} {v}" for k, v in context["versions"].items())],
             ["measured analysis", provenance.made_by(ms)]]
    if len(inputs) > 1:
        ss = inputs[1][1].summary
        vrows.append(["simulation", provenance.made_by(ss)])
        solver = ss.get("solver")
        if solver:
            vrows.append(["solver", provenance.fmt_value(solver)])
    parts.append(_table(["", "versions"], vrows))
    parts.append("<h3>Processing history</h3>")
    for label, result in inputs:
        lines = provenance.history_lines(provenance.merged_history(result))
        parts.append(f"<details open><summary>{esc(label)} ({len(lines)} entries)</summary>"
                     f'<div class="mono">{esc(chr(10).join(lines) or "(none recorded)")}</div></details>')
    return parts


def _synthetic_banner(context) -> list[str]:
    """The red banner saying what is synthetic (``context["synthetic_note"]``); none for measured data."""
    note = context.get("synthetic_note")
    if not note:
        return []
    drill = (" The paper's field recordings are not public; figures and numbers here show how the method "
             "behaves, not a real drill." if context["measured"].synthetic else "")
    detail = context.get("synthetic_detail") or ""
    return [f'<div class="banner" id="synthetic-banner">SYNTHETIC DATA — {esc(note)}.{drill}'
            + (f" {esc(detail)}" if detail else "") + "</div>"]


def _head(title: str) -> list[str]:
    return ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
            '<meta name="viewport" content="width=device-width, initial-scale=1">',
            f"<title>{esc(title)}</title>", f"<style>{CSS}</style>", "</head>", "<body>"]


def render(context: dict) -> str:
    """The report as one HTML document (see :func:`pipeline.report.build_report` for ``context``).

    ``context["simulated"]`` None: the measurement report (:func:`render_measurement`).

    Parameters
    ----------
    context : dict
        The report context :func:`pipeline.report.build_report` assembles (``measured``,
        ``simulated``, ``table``, ``figures``, ``notes``, ``warnings``, ``versions``,
        ``parameters`` ...).

    Returns
    -------
    str
        The HTML document, ending in a newline.
    """
    if context.get("simulated") is None:
        return render_measurement(context)
    m, s = context["measured"], context["simulated"]
    ms, ss = m.summary, s.summary
    inputs = _inputs(context)
    parts = _head(f"drillproc validation report — {context['created']}")
    parts += _synthetic_banner(context)
    parts.append("<h1>Percussion performance: measurement against simulation</h1>")
    parts.append(f'<p class="sub">drillproc {esc(context["versions"]["drillproc"])} · created '
                 f'{esc(context["created"])} · after Ma et al. 2019, Adv. Mech. Eng. 11(4), Table 2 and '
                 "Figures 7–8</p>")
    parts.append(f'<p class="sub">Measured: <code>{esc(m.directory.resolve())}</code> '
                 f'({count(ms["n_cycles"], "cycle")} analysed, {ms["n_cycles_rejected"]} rejected) · Simulated: '
                 f'<code>{esc(s.directory.resolve())}</code> ({count(ss["n_cycles"], "cycle")})</p>')
    parts.append(f'<p class="sub" id="analysed">Analysed: {esc(provenance.analysed_text(m))}</p>')
    parts += _warnings_block(context)

    # --- Table 2 ------------------------------------------------------------------------------
    parts.append("<h2>Table 2: error rate of the simulation</h2>")
    parts.append(_table(DISPLAY_HEADER, display_rows(context["table"]), numeric={2, 3, 4, 5, 7}))
    parts.append('<p class="note">Error rate = (simulated − measured) / measured × 100, as in the paper '
                 "(its values: 2.87 %, 5.81 %, 0.47 %). <b>95 % CI of the mean</b>: the Student-t interval "
                 "of the measured mean over the accepted cycles, on their effective number n (1 − r)/(1 + r) "
                 "where successive cycles are correlated (r = r₁ + (1 + 4r₁)/n > 0, the lag-1 autocorrelation "
                 "r₁ corrected for its small-sample bias) — a simulation outside "
                 "it differs from the "
                 "measured mean by more than the measurement's statistical uncertainty. <b>95 % of "
                 "cycles</b>: the 2.5–97.5 % range of the measured per-cycle values — a simulation outside "
                 "it lies outside the cycle-to-cycle scatter of the drill. Neither interval includes the "
                 "systematic uncertainty of the parameters (piston mass, areas, friction).</p>")
    parts.append(f'<p class="note" id="method">{esc(METHOD_NOTE)}</p>')
    if context.get("systematic_note"):
        parts.append(f'<p class="note" id="systematic">{esc(context["systematic_note"])}</p>')

    differing = provenance.differing_text(context["parameters"])
    if differing:
        parts.append(f'<p class="note" id="parameters-differ"><b>Parameters.</b> {esc(differing)} '
                     "(Drill parameters, below, lists them all.)</p>")
    parts += _other_quantities(context, inputs) + _cycles(inputs) + _sensitivity(ms)
    parts += _figures(context) + _cavitation(inputs) + _provenance(context, inputs)
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def render_measurement(context: dict) -> str:
    """The measurement report (no simulation): the results table in place of Table 2, measured figures.

    Parameters
    ----------
    context : dict
        The report context :func:`pipeline.report.build_report` assembles (``measured``,
        ``simulated``, ``table``, ``figures``, ``notes``, ``warnings``, ``versions``,
        ``parameters`` ...).

    Returns
    -------
    str
        The HTML document, ending in a newline.
    """
    from . import results as results_mod

    m = context["measured"]
    ms = m.summary
    inputs = _inputs(context)
    parts = _head(f"drillproc measurement report — {context['created']}")
    parts += _synthetic_banner(context)
    parts.append("<h1>Percussion performance: measurement report</h1>")
    parts.append(f'<p class="sub">drillproc {esc(context["versions"]["drillproc"])} · created '
                 f'{esc(context["created"])} · method after Ma et al. 2019, Adv. Mech. Eng. 11(4), '
                 "Figures 7–8</p>")
    parts.append(f'<p class="sub">Measured: <code>{esc(m.directory.resolve())}</code> '
                 f'({count(ms["n_cycles"], "cycle")} analysed, {ms["n_cycles_rejected"]} rejected)</p>')
    parts.append(f'<p class="sub" id="analysed">Analysed: {esc(provenance.analysed_text(m))}</p>')
    parts += _warnings_block(context)
    parts.append("<h2>Measured percussion performance</h2>")
    parts.append(_table(results_mod.DISPLAY_HEADER, results_mod.display_rows(context["table"]),
                        numeric={2, 3, 4, 5, 6, 7}))
    parts.append('<p class="note">' + " ".join(esc(n) for n in results_mod.NOTES) + "</p>")
    parts += _other_quantities(context, inputs) + _cycles(inputs) + _sensitivity(ms)
    parts += _figures(context) + _cavitation(inputs) + _provenance(context, inputs)
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"
