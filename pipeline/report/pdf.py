"""The report as a PDF drawn with matplotlib (PdfPages): a text page, the figures, the inputs.

The validation report's first page is Table 2; a measurement report's (no simulation) is
its results table.
"""

from __future__ import annotations

import textwrap

from .._words import count
from . import provenance
from .table2 import DISPLAY_HEADER, METHOD_NOTE, display_rows

A4_LANDSCAPE = (11.69, 8.27)


#: Characters per line of a text page (monospace 7.5 pt: ~4.5 pt a character, ~775 pt of A4
#: landscape between the margins) and lines per page (9 pt each, ~525 pt between the margins).
TEXT_WIDTH = 160
LINES_PER_PAGE = 56


def wrap_lines(lines: list[str], width: int = TEXT_WIDTH) -> list[str]:
    """Every line cut to ``width`` characters, continuations indented under the first (nothing is lost).

    Parameters
    ----------
    lines : list of str
        The text lines.
    width : int, default 160
        Characters per line (:data:`TEXT_WIDTH`).

    Returns
    -------
    list of str
    """
    out = []
    for line in lines:
        if len(line) <= width:
            out.append(line)
            continue
        indent = " " * min(len(line) - len(line.lstrip(" ")) + 4, width // 2)
        out += textwrap.wrap(line, width, subsequent_indent=indent, break_long_words=True,
                             break_on_hyphens=False, drop_whitespace=True) or [""]
    return out


def _text_page(pdf, plt, title: str, lines: list[str], *, label: str, fontsize: float = 7.5) -> None:
    """Pages of monospaced text, wrapped to the page width and split when they do not fit.

    ``label``: the inputs' synthetic tag (:func:`pipeline.report.inputs.synthetic_tag`) for the
    corner of every page, "" for measured data.
    """
    lines = wrap_lines(lines)
    chunks = [lines[i:i + LINES_PER_PAGE] for i in range(0, max(len(lines), 1), LINES_PER_PAGE)] or [[]]
    for k, chunk in enumerate(chunks):
        fig = plt.figure(figsize=A4_LANDSCAPE)
        fig.text(0.04, 0.95, title + (f" (continued {k + 1})" if k else ""), fontsize=13, weight="bold")
        if label:
            fig.text(0.96, 0.95, label, ha="right",
                     fontsize=9, color="white", weight="bold",
                     bbox={"boxstyle": "round,pad=0.3", "fc": "#b00020", "ec": "none"})
        fig.text(0.04, 0.91, "\n".join(chunk), va="top", family="monospace", fontsize=fontsize)
        pdf.savefig(fig)
        plt.close(fig)


def _wrap(text: str, width: int = 150) -> list[str]:
    return textwrap.wrap(text, width) or [""]


def _columns(cells) -> str:
    """Cells of one input each, padded to 28 characters but the last."""
    return " ".join([f"{c:<28s}" for c in cells[:-1]] + [cells[-1]])


def results_lines(context: dict) -> list[str]:
    """The HTML report's result tables as text: other quantities, cycles, sensitivity, cavitation.

    Parameters
    ----------
    context : dict
        The report context :func:`pipeline.report.build_report` assembles.

    Returns
    -------
    list of str
        Unwrapped lines (:func:`wrap_lines` cuts them to the page).
    """
    from .figures import CAVITATION_KEYS
    from .html import _inputs, _rejections, _stat_text, other_error_rate, other_quantities, strike_criteria_text

    inputs = [(label, r.summary) for label, r in _inputs(context)]
    labels = [label for label, _ in inputs]
    m = context["measured"].summary
    lines = []
    warned = ([f"ingest: {w}" for w in context.get("ingest_warnings", [])]
              + [f"analysis: {w}" for w in context.get("warnings", [])]
              + [f"report: {n}" for n in context.get("notes", [])])
    lines += (["WARNINGS"] + [f"  {w}" for w in warned] + [""]) if warned else ["WARNINGS: none", ""]
    if context.get("simulated") is not None:          # the measurement report's first page says it
        lines += ["QUANTITIES"] + [f"  {ln}" for ln in _wrap(METHOD_NOTE, TEXT_WIDTH - 2)] + [""]
    compared = len(inputs) == 2
    lines += ["OTHER PER-CYCLE QUANTITIES (mean ± std)", f"  {'quantity':<62s} {'unit':<5s} "
              + _columns(labels + (["error rate"] if compared else []))]
    for key, label, scale, unit in other_quantities(context):
        if any(key in x for _, x in inputs):
            cells = [_stat_text(x.get(key), scale) for _, x in inputs]
            cells += [other_error_rate(key, inputs)] if compared else []
            lines.append(f"  {label:<62s} {unit:<5s} " + _columns(cells))
    lines += ["", "CYCLES"]
    for label, summary in inputs:
        lines.append(f"  {label:<9s} {count(summary['n_strikes'], 'strike')}, {count(summary['n_cycles'], 'cycle')} accepted, "
                     f"{summary['n_cycles_rejected']} rejected; strikes timed: "
                     f"{strike_criteria_text(summary)}; {_rejections(summary)}")
    unc = m.get("uncertainty") or {}
    sens = unc.get("impact_velocity_sensitivity") or []
    if sens:
        lines += ["", "SENSITIVITY OF THE MEASURED IMPACT VELOCITY AND ENERGY TO THE PARAMETERS",
                  f"  {'parameter':<15s} {'Δ [m/s]':>8s} {'Δ [%]':>7s} {'ΔE [J]':>7s}  perturbation"]
        for e in sens:
            pct = f"{e['delta_impact_velocity_pct']:+.2f}" if "delta_impact_velocity_pct" in e else "–"
            d_e = f"{e['delta_impact_energy_j']:+.2f}" if "delta_impact_energy_j" in e else "–"
            lines.append(f"  {e['parameter']:<15s} {e['delta_impact_velocity_m_s']:>+8.3f} {pct:>7s} {d_e:>7s}  "
                         f"{e['perturbation']}")
        if "combined_std_m_s" in unc:
            lines.append(f"  combined standard uncertainty of the impact velocity: {unc['combined_std_m_s']:.3f} m/s")
        if "combined_std_energy_j" in unc:
            lines.append(f"  of the impact energy: {unc['combined_std_energy_j']:.3g} J"
                         + (f"; of the impact power: {unc['combined_std_power_w']:.3g} W"
                            if "combined_std_power_w" in unc else ""))
    lines += ["", f"CAVITATION: time per cycle at the {m['cavitation']['threshold_pa'] * 1e-6:.2f} MPa floor "
              "[ms per cycle, mean ± std]", f"  {'chamber':<16s} " + _columns(labels)]
    for k, label in CAVITATION_KEYS:
        lines.append(f"  {label:<16s} " + _columns([_stat_text(x["cavitation"].get(k)) for _, x in inputs]))
    return lines


def write_pdf(context: dict, path) -> None:
    """Write ``report.pdf``: Table 2 (or the measured results), every report figure, then the inputs and history.

    Parameters
    ----------
    context : dict
        The report context :func:`pipeline.report.build_report` assembles.
    path : str or Path
        The file to write (the temporary name inside :func:`~pipeline._output.atomic_dir`).
    """
    from matplotlib.backends.backend_pdf import PdfPages

    from .figures import _pyplot
    from .html import _inputs

    plt = _pyplot()        # figures on their own canvases: the caller's backend and pyplot stay as they were

    s = context["simulated"]
    inputs = _inputs(context)
    synthetic = context["synthetic"]
    label = context["synthetic_tag"]
    with PdfPages(path) as pdf:
        if s is None:
            _measurement_first_page(pdf, plt, context)
        else:
            _table2_page(pdf, plt, context)
        _text_page(pdf, plt, "Results", results_lines(context), label=label)
        for f in context["figures"]:
            pdf.savefig(f.figure)
        _text_page(pdf, plt, "Inputs and processing history", _input_lines(context, inputs), label=label)
        info = pdf.infodict()
        info["Title"] = ("drillproc validation report" if s is not None else "drillproc measurement report") \
            + (" (SYNTHETIC DATA)" if synthetic else "")
        info["Creator"] = f"drillproc {context['versions']['drillproc']}"


def _warning_notes(context) -> list[str]:
    """The first page's warnings: their count and the first eight, shortened (full text on the next page)."""
    warned = ([f"WARNING (ingest): {w}" for w in context.get("ingest_warnings", [])]
              + [f"WARNING (analysis): {w}" for w in context.get("warnings", [])]
              + [f"WARNING (report): {n}" for n in context.get("notes", [])])
    if not warned:
        return ["Warnings: none (neither the ingest nor the analysis raised a warning, and the report left "
                "nothing out)."]
    return ([f"{len(warned)} WARNING{'S' if len(warned) > 1 else ''} — read before the numbers "
             "(full text on the next page):"] + [textwrap.shorten(w, 150, placeholder=" …") for w in warned[:8]])


def _results_page(pdf, plt, context, *, title: str, header: list, cells: list, notes: list) -> None:
    """Page 1 of a report: ``title``, the SYNTHETIC DATA banner (``context["synthetic_note"]``) if so,
    the results table, ``notes`` and the warnings (their full text is on the results page; here only
    what fits)."""
    fig = plt.figure(figsize=A4_LANDSCAPE)
    fig.text(0.04, 0.94, title, fontsize=14, weight="bold")
    if context["synthetic_note"]:
        # two lines at the most (10 pt bold: ~125 characters across the page)
        banner = "\n".join(textwrap.wrap(f"SYNTHETIC DATA — {context['synthetic_note']}.", 125))
        if context.get("synthetic_detail"):
            notes = [context["synthetic_detail"]] + list(notes)
        fig.text(0.04, 0.895, banner, fontsize=10, color="white", weight="bold", va="center",
                 bbox={"boxstyle": "round,pad=0.4", "fc": "#b00020", "ec": "none"})
    ax = fig.add_axes([0.04, 0.45, 0.92, 0.38])
    ax.axis("off")
    table = ax.table(cellText=cells, colLabels=header, loc="upper center", cellLoc="center")
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    table.auto_set_column_width(list(range(len(header))))     # an interval in W is wider than a cell
    table.scale(1.0, 2.2)
    notes = list(notes) + [f"Created {context['created']} by drillproc {context['versions']['drillproc']}."]
    notes += _warning_notes(context)
    notes = [ln for n in notes for ln in (textwrap.wrap(n, 150, subsequent_indent="    ") or [""])]
    fig.text(0.04, 0.40, "\n".join(notes[:21]), va="top", fontsize=9)
    pdf.savefig(fig)
    plt.close(fig)


def _measurement_first_page(pdf, plt, context) -> None:
    """Page 1 of a measurement report: the results table, how to read it, the warnings."""
    from . import results as results_mod

    m = context["measured"]
    header = [h.replace(" of the mean", "\nof the mean").replace(" of cycles", "\nof cycles")
              .replace("effective ", "effective\n").replace(" uncertainty ", "\nuncertainty ")
              for h in results_mod.DISPLAY_HEADER]
    notes = [f"Measured: {m.directory.resolve()}  ({count(m.summary['n_cycles'], 'cycle')}, "
             f"{m.summary['n_cycles_rejected']} rejected)", f"Analysed: {provenance.analysed_text(m)}"] \
        + list(results_mod.NOTES)
    _results_page(pdf, plt, context, title="Percussion performance: measurement report",
                  header=header, cells=results_mod.display_rows(context["table"]), notes=notes)


def _table2_page(pdf, plt, context) -> None:
    """Page 1 of the validation report: Table 2 as a matplotlib table, its notes, the warnings."""
    m, s = context["measured"], context["simulated"]
    header = [h.replace(" of the mean", "\nof the mean").replace(" inside ", "\ninside ")
              .replace(" of cycles", "\nof cycles") for h in DISPLAY_HEADER]
    differing = provenance.differing_text(context["parameters"], limit=4)
    notes = [f"Measured: {m.directory.resolve()}  ({count(m.summary['n_cycles'], 'cycle')}, "
             f"{m.summary['n_cycles_rejected']} rejected)",
             f"Analysed: {provenance.analysed_text(m)}",
             f"Simulated: {s.directory.resolve()}  ({count(s.summary['n_cycles'], 'cycle')})"]
    notes += ([differing] if differing else []) + [
             "Error rate = (simulated − measured) / measured × 100, as in Ma et al. 2019, Table 2.",
             "95 % CI of the mean: Student-t interval of the measured mean, on the effective number of "
             "cycles n (1 − r)/(1 + r) where successive cycles correlate (r = r₁ + (1 + 4r₁)/n, r₁ the lag-1 "
             "autocorrelation); 95 % of cycles: 2.5–97.5 % "
             "range of the measured per-cycle values."]
    notes += [context["systematic_note"]] if context.get("systematic_note") else []
    _results_page(pdf, plt, context, title="Percussion performance: measurement against simulation (Table 2)",
                  header=header, cells=display_rows(context["table"]), notes=notes)


#: heading of each input's source on the inputs page
SOURCE_HEADINGS = {"measured": "ANALYSED RECORDING (measured)", "simulated": "SIMULATION SOURCE"}


def _input_lines(context, inputs) -> list[str]:
    """The inputs page: files and hashes, sources, drill parameters, versions, processing history."""
    m = context["measured"]
    compared = len(inputs) > 1
    lines = ["FILES"]
    for label, result in inputs:
        for rec in result.files:
            lines.append(f"  {label:9s} {rec['sha256']}  {rec['size_bytes']:>12d} B  {rec['path']}")
    for label, result in inputs:
        lines += ["", SOURCE_HEADINGS[label]] + ["  " + ln for ln in provenance.source_lines(result.summary)]
    for label, result in inputs:
        text = provenance.parameter_files_text(result.summary)
        if text:
            lines += ["", f"PARAMETER FILE ({label}): {text}"]
    if compared:
        lines += ["", "DRILL PARAMETERS, SI (* = differs between the analysis and the simulation)",
                  f"  {'':2s}{'parameter':<24s} {'unit':<8s} {'analysis':>16s} | simulation"]
        for r in context["parameters"]:
            lines.append(f"  {'*' if r['differs'] else ' ':2s}{r['name']:<24s} {r['unit']:<8s} "
                         f"{provenance.fmt_value(r['analysis']):>16s} | {provenance.fmt_value(r['simulation'])}")
    else:
        lines += ["", "DRILL PARAMETERS, SI (as the analysis used them)",
                  f"  {'':2s}{'parameter':<24s} {'unit':<8s} {'value':>16s}"]
        for r in context["parameters"]:
            lines.append(f"  {'':2s}{r['name']:<24s} {r['unit']:<8s} {provenance.fmt_value(r['analysis']):>16s}")
    lines += ["", "VERSIONS"] + [f"  {k}: {v}" for k, v in context["versions"].items()]
    lines += [f"  measured analysis: {provenance.made_by(m.summary)}"]
    if compared:
        s = context["simulated"]
        lines += [f"  simulation: {provenance.made_by(s.summary)}"]
    for label, result in inputs:
        lines += ["", f"PROCESSING HISTORY ({label})"]
        hist = provenance.history_lines(provenance.merged_history(result))
        for h in hist or ["(none recorded)"]:
            lines += ["  " + w for w in _wrap(h, TEXT_WIDTH - 2)]
    return lines
