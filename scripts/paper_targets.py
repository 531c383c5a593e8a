#!/usr/bin/env python
"""The reference simulator against the paper's published simulation results (issue #4's targets), as a report.

Runs the damping-clearance study (delta = 0.08 / 0.10 / 0.12 mm) and the pipeline-diameter study
(d_1 = d_2 = 17 / 18 / 19 mm) with the shipped parameters (``pipeline/data/drill_default.toml``, one
parameter set for every case), evaluates every target of the issue against its tolerance or stated
criterion, and writes

- ``OUT/README.md``: the table (paper, criterion, simulated, met or not), how it was made, and the
  figures;
- ``OUT/targets.json``: the same rows, machine-readable (``tests/test_paper_targets_report.py`` checks
  that the committed report is what the current model gives);
- ``OUT/delta_study/``, ``OUT/diameter_study/``: the two sweeps as ``drillproc sweep`` writes them
  (``sweep.csv``, the Figure 10/11-style overlays, each run's ``summary.json``).

Every number is simulated (synthetic): the paper's field recordings are not public, and its simulation
column is the reference. The diameter study's rear-chamber cavitation contrast is evaluated like the
rest and reported as not met (README, "Simulator").

Usage: python scripts/paper_targets.py [--out reports/paper_targets] [--duration 0.5] [--force]
(about 10 s here).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DELTAS = (0.8e-4, 1.0e-4, 1.2e-4)
DIAMETERS = (0.017, 0.018, 0.019)
DURATION = 0.5
#: the paper's valve impact velocity [m/s] and reversal time [ms] at delta = 0.08 / 0.10 / 0.12 mm
PAPER_VALVE_VELOCITY = (1.499, 2.475, 3.915)
PAPER_VALVE_REVERSAL = (2.8, 2.1, 1.8)


def run_studies(duration: float = DURATION, workers: int | None = None):
    """The two sweeps (:func:`pipeline.sim.sweep`), ``(delta_study, diameter_study)``; every run must succeed."""
    from pipeline.sim import sweep

    delta = sweep({"delta": list(DELTAS)}, duration=duration, workers=workers)
    diameter = sweep({"d_1+d_2": list(DIAMETERS)}, duration=duration, workers=workers)
    for label, study in (("delta", delta), ("diameter", diameter)):
        failed = [m for ok, m in zip(study.success, study.messages) if not ok]
        if failed:
            raise RuntimeError(f"the {label} study has failed runs: {failed}")
    return delta, diameter


def _mean(summary, key):
    value = summary[key]
    return float(value["mean"] if isinstance(value, dict) else value)


def _fmt(values, digits=4):
    return " / ".join(f"{v:.{digits}g}" for v in values)


def _within(value, target, rel):
    return abs(value / target - 1.0) <= rel


def evaluate(delta, diameter) -> list[dict]:
    """One row per target: ``target``, ``case``, ``paper``, ``criterion``, ``values`` (the simulated
    numbers), ``simulated`` (as text) and ``met``."""
    sd, sq = delta.summaries, diameter.summaries
    s = sd[1]                                   # delta = 0.10 mm, d = 18 mm: the default run
    rows = []

    def row(target, case, paper, criterion, values, met, digits=4, unit=""):
        rows.append({"target": target, "case": case, "paper": paper, "criterion": criterion,
                     "values": [float(v) for v in values],
                     "simulated": _fmt(values, digits) + (f" {unit}" if unit else ""), "met": bool(met)})

    v, e, f = _mean(s, "impact_velocity_m_s"), _mean(s, "impact_energy_j"), s["impact_frequency_hz"]
    row("Table 2: impact velocity", "δ 0.10 mm", "10.77 m/s", "±1 %", [v], _within(v, 10.77, 0.01), unit="m/s")
    row("Table 2: impact energy", "δ 0.10 mm", "460.03 J", "±2 %", [e], _within(e, 460.03, 0.02), unit="J")
    row("Table 2: impact frequency", "δ 0.10 mm", "42.55 Hz", "±0.5 %", [f], _within(f, 42.55, 0.005), unit="Hz")

    # Figure 5, from the default run's steady cycle (the sweep's traces)
    tr = delta.traces[1]
    p1, p2, vp, xp = (np.asarray(tr[k]) for k in ("P1", "P2", "v_p", "x_p"))
    # (the last 20 mm before the strike are left out: the spool has switched for the return stroke there)
    ret, imp = (xp < 0.02) & (vp > 2.0), (xp > 0.02) & (vp < -2.0)
    alt = [np.median(p1[ret]) / 1e6, np.median(p2[ret]) / 1e6, np.median(p1[imp]) / 1e6, np.median(p2[imp]) / 1e6]
    row("Figure 5: high pressure alternates between the chambers", "δ 0.10 mm",
        "front high on the return stroke, rear high on the impact stroke",
        "median P1 / P2 over the return stroke's first 20 mm > 10 / < 2 MPa, over the impact stroke "
        "but its last 20 mm < 2 / > 10 MPa", alt, alt[0] > 10 and alt[1] < 2 and alt[2] < 2 and alt[3] > 10,
        digits=3, unit="MPa")
    peak = _mean(s, "p2_peak_braking_pa") / 1e6
    row("Figure 5: rear-chamber peak while braking", "δ 0.10 mm", "about 30 MPa", "±15 %", [peak],
        _within(peak, 30.0, 0.15), digits=3, unit="MPa")
    vv, xv = np.abs(np.asarray(tr["v_v"])), np.asarray(tr["x_v"])
    impact_v = _mean(s, "valve_impact_velocity_m_s")
    row("Figure 5: the valve decelerates before its stop", "δ 0.10 mm", "it does",
        "the spool's fastest speed in the cycle at least 5 % above its speed at the stop", [vv.max(), impact_v],
        vv.max() > 1.05 * impact_v, digits=3, unit="m/s")
    trev = _mean(s, "valve_reversal_time_ms")
    row("Figure 5: the valve reverses in about 2 ms", "δ 0.10 mm", "about 2 ms (2.1 ms in the δ study)",
        "±15 % of 2.1", [trev], _within(trev, 2.1, 0.15), digits=3, unit="ms")

    # the delta study (Figure 10)
    fs = [x["impact_frequency_hz"] for x in sd]
    row("δ study: impact frequency", "δ 0.08 / 0.10 / 0.12 mm", "41.49 / 42.55 / 43.48 Hz", "±1 % each",
        fs, all(_within(a, b, 0.01) for a, b in zip(fs, (41.49, 42.55, 43.48))), unit="Hz")
    vimp = [_mean(x, "valve_impact_velocity_m_s") for x in sd]
    row("δ study: valve impact velocity", "δ 0.08 / 0.10 / 0.12 mm", "1.499 / 2.475 / 3.915 m/s",
        "±20 % each, the mean of the spool's two arrivals per cycle (each direction below the table)",
        vimp, all(_within(a, b, 0.20) for a, b in zip(vimp, PAPER_VALVE_VELOCITY)), digits=3, unit="m/s")
    rev = [_mean(x, "valve_reversal_time_ms") for x in sd]
    row("δ study: valve reversal time", "δ 0.08 / 0.10 / 0.12 mm", "2.8 / 2.1 / 1.8 ms",
        "±15 % each, the mean of the spool's two reversals per cycle",
        rev, all(_within(a, b, 0.15) for a, b in zip(rev, PAPER_VALVE_REVERSAL)), digits=3, unit="ms")
    pk = [_mean(x, "p2_peak_braking_pa") / 1e6 for x in sd]
    row("δ study: rear-chamber peak while braking", "δ 0.08 / 0.10 / 0.12 mm", "near 40 MPa at 0.08 mm",
        "±15 % of 40 at 0.08 mm, and the largest of the three", pk,
        _within(pk[0], 40.0, 0.15) and pk[0] > max(pk[1:]), digits=3, unit="MPa")
    front = [x["cavitation"]["front_ms_per_cycle"]["mean"] for x in sd]
    row("δ study: front chamber at −0.09 MPa", "δ 0.08 / 0.10 / 0.12 mm",
        "about 0.8 ms per cycle at 0.08 mm, longer than at 0.10 and 0.12 mm",
        "±50 % of 0.8 at 0.08 mm, and the longest of the three", front,
        _within(front[0], 0.8, 0.5) and front[0] > max(front[1:]), digits=3, unit="ms per cycle")

    # the pipeline-diameter study (Figure 11)
    fq = [x["impact_frequency_hz"] for x in sq]
    row("diameter study: frequency almost unchanged", "d 17 / 18 / 19 mm", "almost unchanged",
        "17 and 19 mm within 1 % of 18 mm", fq, all(_within(a, fq[1], 0.01) for a in (fq[0], fq[2])), unit="Hz")
    fl = [_mean(x, "p2_fluctuation_braking_pa") / 1e6 for x in sq]
    row("diameter study: rear-chamber fluctuation while braking", "d 17 / 18 / 19 mm",
        "very severe at 17 mm, stationary at 18 and 19 mm",
        "RMS of P2 about its trend while braking at 17 mm above 1.4 × those at 18 and 19 mm", fl,
        fl[0] > 1.4 * max(fl[1:]), digits=3, unit="MPa")
    rear = [x["cavitation"]["rear_return_acceleration_ms_per_cycle"]["mean"] for x in sq]
    row("diameter study: rear chamber at −0.09 MPa in the return acceleration", "d 17 / 18 / 19 mm",
        "continuously at 17 mm; much less at 18 and 19 mm",
        "more than 1 ms per cycle at 17 mm, below half of that at 18 and 19 mm", rear,
        rear[0] > 1.0 and max(rear[1:]) < 0.5 * rear[0], digits=3, unit="ms per cycle")
    return rows


def valve_directions_text(summaries) -> list[str]:
    """The δ study's valve figures for each direction of the spool, as lines of the report.

    The paper gives one valve impact velocity and one reversal time per δ without saying which of the
    spool's two arrivals per cycle it quotes; the table's figures are the mean of both.
    """
    def cells(key, paper, digits):
        vals = [_mean(x, key) for x in summaries]
        return " / ".join(f"{v:.{digits}f} ({100 * (v / p - 1):+.0f} %)".replace("-", "−")
                          for v, p in zip(vals, paper))

    return [
        "The valve figures of the δ study are, per cycle, the mean of the spool's two arrivals: the paper gives",
        "one figure per δ and does not say which arrival it quotes. Each direction on its own (δ 0.08 / 0.10 /",
        "0.12 mm; against the paper's figure):",
        "",
        "| direction | valve impact velocity [m/s] | valve reversal time [ms] |",
        "|---|---|---|",
        "| into position A (x_v = 0, the switch to the return stroke, just before the strike) | "
        f"{cells('valve_impact_velocity_to_a_m_s', PAPER_VALVE_VELOCITY, 3)} | "
        f"{cells('valve_reversal_time_to_a_ms', PAPER_VALVE_REVERSAL, 2)} |",
        "| into position B (x_v = s_v, the switch to the impact stroke, during the return stroke) | "
        f"{cells('valve_impact_velocity_to_b_m_s', PAPER_VALVE_VELOCITY, 3)} | "
        f"{cells('valve_reversal_time_to_b_ms', PAPER_VALVE_REVERSAL, 2)} |",
        "",
        *_direction_verdicts(summaries),
    ]


def _direction_verdicts(summaries) -> list[str]:
    """Which of the δ study's valve targets each direction alone meets, as lines of the report."""
    deltas = ("0.08", "0.10", "0.12")
    out = []
    targets = (("impact velocity", "valve_impact_velocity_to_{}_m_s", PAPER_VALVE_VELOCITY, 0.20),
               ("reversal time", "valve_reversal_time_to_{}_ms", PAPER_VALVE_REVERSAL, 0.15))
    for quantity, key, paper, tol in targets:
        missed = {to: [d for d, x, p in zip(deltas, summaries, paper)
                       if not _within(_mean(x, key.format(to)), p, tol)] for to in ("a", "b")}
        target = f"the valve {quantity} target (±{100 * tol:.0f} %)"
        if not missed["a"] and not missed["b"]:
            out.append(f"Either direction alone meets {target} at every δ.")
            continue
        parts = [f"into position {to.upper()} " + (f"at δ = {' and '.join(m)} mm" if m else "nowhere")
                 for to, m in missed.items()]
        which = "either direction" if missed["a"] and missed["b"] else "one direction"
        out.append(f"Against {which} alone, {target} is missed: {parts[0]}, {parts[1]}.")
    return out


def report_text(rows, delta, command: str, duration: float = DURATION) -> str:
    """The report's README.md."""
    s = delta.summaries[1]
    commit = s.get("drillproc_commit") or "unknown"
    met = sum(r["met"] for r in rows)
    lines = [
        "# SYNTHETIC: the reference simulator against the paper's simulation results",
        "",
        "All numbers here are **simulated** (synthetic data): drillproc's reference simulator of the coupled",
        "piston / spool valve / accumulator / pipeline model, with the shipped parameters",
        "(`pipeline/data/drill_default.toml`, one parameter set for every case; Table 1 as printed, the",
        "unstated quantities calibrated by `scripts/calibrate.py`), against the targets of issue #4, taken",
        "from Ma et al. 2019 (Table 2, Figures 5, 10 and 11; `../shared/reference/errata.md`).",
        "",
        f"Made by `{command}` with drillproc {s.get('drillproc_version', '?')} (commit {commit}); each run",
        f"{duration:g} s from start-up, the figures the means over its steady cycles. "
        f"**{met} of {len(rows)} targets met.**",
        "",
        "| target | case | paper | criterion | simulated | met? |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(f"| {r['target']} | {r['case']} | {r['paper']} | {r['criterion']} | {r['simulated']} | "
                     f"{'yes' if r['met'] else '**no**'} |")
    lines += ["", *valve_directions_text(delta.summaries), ""]
    lines += [
        "Not met: the diameter study's rear-chamber cavitation contrast. The model holds the rear chamber at the",
        "cavitation floor through part of the return acceleration at every diameter (the rebound's water",
        "hammer in pipeline 2), a little longer at 17 mm; no parameter set found gives the paper's threshold",
        "between 17 and 18 mm while keeping the other targets. The README's \"Simulator\" section lists the",
        "explanations measured and why each fails (in full: `docs/diameter-study.md`).",
        "",
        "## Figures",
        "",
        "The δ study (after the paper's Figure 10), one steady cycle per run from its strike:",
        "",
        "![piston and valve velocities, δ study (simulated)](delta_study/sweep_velocities.png)",
        "![chamber pressures, δ study (simulated)](delta_study/sweep_pressures.png)",
        "",
        "The pipeline-diameter study (after the paper's Figure 11):",
        "",
        "![piston and valve velocities, diameter study (simulated)](diameter_study/sweep_velocities.png)",
        "![chamber pressures, diameter study (simulated)](diameter_study/sweep_pressures.png)",
        "",
        "Each study's `sweep.csv` holds every metric of every run; `runs/run_NN/summary.json` the run's",
        "summary (the schema of `drillproc simulate`). `targets.json` holds the table's rows.",
        "",
    ]
    return "\n".join(lines)


def write_report(out: Path, rows, delta, diameter, command: str, duration: float = DURATION,
                 force: bool = False) -> Path:
    """Write the report into ``out`` (atomically: all of it or nothing).

    ``force`` replaces an existing report (a directory holding ``targets.json``), nothing else.
    """
    import shutil

    from pipeline._output import atomic_dir

    out = Path(out)
    if force and (out / "targets.json").is_file():          # an earlier report: built anew beside it, then swapped
        new, old = out.with_name(out.name + ".new"), out.with_name(out.name + ".old")
        for stale in (new, old):
            shutil.rmtree(stale, ignore_errors=True)
        write_report(new, rows, delta, diameter, command, duration)
        out.rename(old)
        new.rename(out)
        shutil.rmtree(old)
        return out
    with atomic_dir(out, force=force) as tmp:
        delta.write(tmp / "delta_study")
        diameter.write(tmp / "diameter_study")
        doc = {"synthetic": True, "note": "simulated by drillproc's reference simulator; not a measurement",
               "duration_s": duration, "drillproc_commit": delta.summaries[1].get("drillproc_commit"),
               "targets": rows}
        (tmp / "targets.json").write_text(json.dumps(doc, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
        (tmp / "README.md").write_text(report_text(rows, delta, command, duration), encoding="utf-8")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=ROOT / "reports" / "paper_targets", help="report directory")
    ap.add_argument("--duration", type=float, default=DURATION, help="simulated time per run, s (default 0.5)")
    ap.add_argument("--workers", type=int, default=1,
                    help="processes (default 1: six short runs gain less from a pool than it costs to start)")
    ap.add_argument("--force", action="store_true", help="replace an existing report")
    args = ap.parse_args(argv)
    from pipeline.errors import DrillprocError

    try:
        delta, diameter = run_studies(args.duration, args.workers)
        rows = evaluate(delta, diameter)
        command = "python scripts/paper_targets.py" + (f" --duration {args.duration:g}" if args.duration != 0.5
                                                       else "")
        write_report(args.out, rows, delta, diameter, command, args.duration, force=args.force)
    except (DrillprocError, RuntimeError) as exc:
        print(f"paper_targets: error: {exc}", file=sys.stderr)
        return 2
    for r in rows:
        print(f"{'met ' if r['met'] else 'NOT '} {r['target']} ({r['case']}): {r['simulated']}")
    print(f"wrote {args.out} ({sum(r['met'] for r in rows)} of {len(rows)} targets met; SYNTHETIC, simulated)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
