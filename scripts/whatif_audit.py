#!/usr/bin/env python
"""Closed-loop audit of ``analyse`` at random what-if points of the simulator (README "Known limitations").

Each point is a scrambled Sobol draw (seeded) over the ranges of the README's "What-if points still
mistimed" (P_in 14-23 MPa, Q_in and m_p about the default, K_rock 2e8-1e9 N/m log-uniform, delta,
d_1 = d_2, P_out, P_h0, V_H0, s_v) plus the pilot-port position x_4 over 5-26 mm. Each point is
simulated once (synthetic) and analysed noise-free and with ``--noise-pa`` RMS Gaussian noise on P1-P4
(one seeded draw per point); the found strikes and the mean impact velocity are compared with the
simulator's truth (``events["strikes"]``, its own summary). One CSV row per point and noise level:

- ``verdict`` ``ok``: every true strike found within 3 samples (a strike within 2 ms of the
  recording's end or start may be missing: Known limitations), no spurious strike, and the mean
  impact velocity within 1e-3 of the simulator's over the same cycles (``v_sim_m_s``: its mean over
  the true cycles whose two strikes were found, so a cycle cut off by an edge miss is left out of
  both sides); ``warned``: off, but the analysis issued a warning,
  or it refused with a DrillprocError; ``silent``: off without any warning (analyse's note on a rate
  below the audited one, which every point at that rate draws, does not count); ``crash``: the analysis
  raised something other than a DrillprocError; ``sim_failed``: the simulator did not run the point.
- a found strike is matched to the nearest true one; ``max_abs_offset`` / ``median_abs_offset``
  [samples] are over the found strikes; ``missed`` (true strikes with no found strike within a
  quarter of the median true period), ``spurious`` (found strikes with no true one as near).

With ``--decimate Q`` the recording is resampled to 204.8/Q kHz before the noise is added
(``scipy.signal.resample_poly``'s zero-phase anti-alias filter, as a SCADAS front end recording at the
lower rate), and the true strikes are taken to the new rate as the first sample at or after each
impact (``ceil(truth / Q)``); the tolerances stay in samples of the new rate.

Deterministic for a given ``--seed``. About 2.5 s of CPU per point (0.5 s runs), ``--workers`` processes.

Usage:
  python scripts/whatif_audit.py --n 64 --seed 1 --noise-pa 2e5 --workers 2 --out audit.csv
  python scripts/whatif_audit.py --n 64 --seed 1 --decimate 4 --out audit_51k2.csv     # 51.2 kHz
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import warnings
from multiprocessing import Pool
from pathlib import Path

import numpy as np

#: name -> (low, high) in SI; "Q_in" and "m_p" are factors of the default; d_1 = d_2 = "d"
RANGES = {"P_in": (14e6, 23e6), "Q_in": (0.7, 1.3), "m_p": (0.8, 1.2), "K_rock": (2e8, 1e9),
          "delta": (0.05e-3, 0.15e-3), "d": (14e-3, 22e-3), "P_out": (0.5e6, 3e6), "P_h0": (4e6, 12e6),
          "V_H0": (0.1e-3, 1e-3), "s_v": (4e-3, 6e-3), "x_4": (5e-3, 26e-3)}
LOG_SCALED = {"K_rock"}
RELATIVE = {"Q_in", "m_p"}
TIMING_OK = 3            # samples
VELOCITY_OK = 1e-3       # relative
EDGE_S = 2e-3            # a strike this near the recording's ends may be missing (Known limitations: ~0.5 ms;
                         # seed 1, n 128: 0.05-0.69 ms, and 0.79 / 1.62 ms for a rebound on supply)

#: The text of analyse's warning on a sample rate below the audited one (pipeline.analysis.strikes.AUDITED_MIN_FS),
#: which every point at that rate draws: not counted as a warning of the point's own fault
RATE_NOTE = "down to which the strike rules were audited"

FIELDS = (["point", "noise_pa"] + [f"{k}" for k in ("P_in", "Q_in", "m_p", "K_rock", "delta", "d_1", "P_out", "P_h0",
                                                    "V_H0", "s_v", "x_4")]
          + ["sim_success", "sim_duration_s", "spool_at_strike", "sim_warnings", "analysis_success", "analysis_error", "n_true", "n_found",
             "max_abs_offset", "median_abs_offset", "missed", "missed_at_edge", "spurious",
             "v_sim_m_s", "v_found_m_s", "velocity_error", "warned", "warnings", "verdict"])


def sample(n: int, seed: int = 1) -> list[dict]:
    """``n`` what-if points (overrides for :func:`simulate`), a scrambled Sobol sequence."""
    from scipy.stats import qmc

    from pipeline.params import load_params

    base = load_params()
    sob = qmc.Sobol(len(RANGES), scramble=True, seed=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # balance properties need n = 2^m; any n is allowed
        u = sob.random(n)
    out = []
    for row in u:
        vals = {}
        for k, x in zip(RANGES, row):
            lo, hi = RANGES[k]
            v = math.exp(math.log(lo) + x * math.log(hi / lo)) if k in LOG_SCALED else lo + x * (hi - lo)
            vals[k] = v * getattr(base, k) if k in RELATIVE else v
        d = vals.pop("d")
        vals["d_1"] = vals["d_2"] = d
        out.append(vals)
    return out


def _noisy(src, noise_pa: float, seed):
    """P1-P4 of ``src`` plus Gaussian noise (as tests/test_sim_whatif.py's ``_noisy``)."""
    from pipeline.recording import Recording

    rng = np.random.default_rng(seed)
    return Recording({n: src[n] + rng.normal(0.0, noise_pa, src.n_samples) for n in ("P1", "P2", "P3", "P4")},
                     src.fs, synthetic=True)


def decimated(src, q: int):
    """P1-P4 of ``src`` at ``src.fs / q`` (``resample_poly``'s anti-alias filter; ``src`` itself if q is 1)."""
    from scipy.signal import resample_poly

    from pipeline.recording import Recording

    if q == 1:
        return src
    return Recording({n: resample_poly(src[n], 1, q) for n in ("P1", "P2", "P3", "P4")}, src.fs / q,
                     synthetic=True)


def _short(messages, n: int = 100) -> str:
    return " | ".join(str(m)[:n].replace("\n", " ") for m in messages)


def compare(truth: np.ndarray, found: np.ndarray, n_samples: int, fs: float) -> dict:
    """Timing of ``found`` strikes against ``truth`` (sample indices)."""
    truth = np.sort(np.asarray(truth, dtype=np.int64))
    found = np.sort(np.asarray(found, dtype=np.int64))
    out = {"n_true": int(truth.size), "n_found": int(found.size), "max_abs_offset": "", "median_abs_offset": "",
           "missed": int(truth.size), "missed_at_edge": 0, "spurious": int(found.size)}
    if truth.size == 0:
        return out
    reach = 0.25 * float(np.median(np.diff(truth))) if truth.size > 1 else 0.25 * 0.02 * fs
    edge = EDGE_S * fs
    if found.size:
        off = found[:, None] - truth[None, :]
        nearest = np.min(np.abs(off), axis=1)
        out["max_abs_offset"] = int(np.max(nearest))
        out["median_abs_offset"] = float(np.median(nearest))
        out["spurious"] = int(np.sum(nearest > reach))
        to_found = np.min(np.abs(off), axis=0)
    else:
        to_found = np.full(truth.size, np.inf)
    missed = to_found > reach
    at_edge = missed & ((truth < edge) | (truth > n_samples - 1 - edge))
    out["missed"] = int(np.sum(missed & ~at_edge))
    out["missed_at_edge"] = int(np.sum(at_edge))
    return out


def _visible_mean(sim, truth, found, fs: float) -> float:
    """The simulator's mean impact velocity over the true cycles whose two strikes were found.

    That is the summary's mean unless a strike was missed. A strike within ``EDGE_S`` of an end may be
    (allowed): the analysis cannot see that cycle, and a drifting run (seed 22 point 113: 11.37, 11.35
    and a last 11.30 m/s, the strike 1.0 ms before the end) was judged against a mean it was never
    shown. A row with a strike missed inside the recording is not ``ok`` whatever its error, which is
    then over the true cycles between two found strikes (on a drill that strikes twice now and then,
    the single-strike cycles; the summary's mean where there are none). Falls back to the summary's
    mean too if a true cycle does not line up with the simulator's cycle table within a sample.
    """
    mean = sim.summary["impact_velocity_m_s"]["mean"]
    if truth.size < 2 or found.size == 0:
        return mean
    frame = sim.cycles_frame()
    ends = np.asarray(frame["end_time_s"]) * fs
    j = np.searchsorted(ends, truth[1:] - 1.5)
    j = np.minimum(j, ends.size - 1)
    if ends.size == 0 or np.any(np.abs(ends[j] - truth[1:]) > 1.5):
        return mean
    reach = 0.25 * float(np.median(np.diff(truth)))
    seen = np.min(np.abs(np.asarray(found)[:, None] - truth[None, :]), axis=0) <= reach
    visible = seen[:-1] & seen[1:]
    if visible.all() or not visible.any():
        return mean
    return float(np.mean(np.asarray(frame["impact_velocity_m_s"])[j[visible]]))


def _analyse_one(sim, rec, noise_pa: float, q: int = 1) -> dict:
    from pipeline.analysis import analyse
    from pipeline.errors import DrillprocError, DrillprocWarning

    row = {"noise_pa": noise_pa}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            res = analyse(rec, sim.params, sensitivity=False)
        except DrillprocError as exc:
            row.update(analysis_success=False, analysis_error=str(exc)[:120].replace("\n", " "), verdict="warned")
        except Exception as exc:  # noqa: BLE001 - a crash is a finding of the audit, not a stop
            row.update(analysis_success=False, analysis_error=f"{type(exc).__name__}: {exc}"[:120], verdict="crash")
        else:
            row["analysis_success"] = True
            row["analysis_error"] = ""
    notes = [w.message for w in caught if issubclass(w.category, DrillprocWarning)]
    # analyse's note on a rate below the audited one is issued for every point at that rate; it is kept
    # in ``warnings`` but does not make a row ``warned``, which says whether this point's fault was flagged
    row["warned"] = any(RATE_NOTE not in str(m) for m in notes)
    row["warnings"] = _short(notes)
    truth = np.ceil(sim.recording.events["strikes"] / q - 1e-9).astype(np.int64)
    if not row["analysis_success"]:
        row.update(compare(truth, np.array([], dtype=np.int64), rec.n_samples, rec.fs))
        row.update(v_sim_m_s=sim.summary["impact_velocity_m_s"]["mean"], v_found_m_s="", velocity_error="")
        return row
    row.update(compare(truth, res.strikes, rec.n_samples, rec.fs))
    v_sim = _visible_mean(sim, truth, res.strikes, rec.fs)
    v_found = (res.summary.get("impact_velocity_m_s") or {}).get("mean")
    err = (v_found / v_sim - 1.0) if (v_found is not None and v_sim) else float("nan")
    row.update(v_sim_m_s=v_sim, v_found_m_s="" if v_found is None else v_found, velocity_error=err)
    timed = (row["missed"] == 0 and row["spurious"] == 0 and row["max_abs_offset"] != ""
             and row["max_abs_offset"] <= TIMING_OK)
    if timed and math.isfinite(err) and abs(err) < VELOCITY_OK:
        row["verdict"] = "ok"
    else:
        row["verdict"] = "warned" if row["warned"] else "silent"
    return row


def audit_point(task) -> list[dict]:
    """Simulate one point and analyse it at each noise level; one row per level.

    ``task`` is ``(index, overrides, noise_levels, duration, seed[, q])``; the noise draw is seeded by
    ``(seed, index)``, so a row does not depend on the other points or on the number of workers. The
    recording is decimated by ``q`` (:func:`decimated`) before the noise is added.
    """
    from pipeline.errors import DrillprocError, DrillprocWarning
    from pipeline.sim.simulate import simulate

    index, overrides, levels, duration, seed, *rest = task
    q = rest[0] if rest else 1
    head = {"point": index, **{k: overrides[k] for k in FIELDS if k in overrides}}
    for run_s in (duration, 2 * duration):       # a slow drift to the steady state: once more, twice as long
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                sim = simulate(duration=run_s, overrides=overrides)
                message = sim.message
            except DrillprocError as exc:
                sim, message = None, str(exc)
        if sim is None or sim.success or "No steady state" not in message:
            break
    head["sim_duration_s"] = run_s
    sim_notes = [w.message for w in caught if issubclass(w.category, DrillprocWarning)]
    head["sim_warnings"] = _short(sim_notes)
    ok = sim is not None and sim.success and sim.summary is not None and sim.summary.get("n_cycles")
    head["sim_success"] = bool(ok)
    if not ok:
        return [{**head, "noise_pa": lv, "analysis_success": "", "analysis_error": "",
                 "verdict": "sim_failed", "warnings": str(message)[:100]} for lv in levels]
    # where the spool is at the strikes, as a fraction of its stroke: 0 switched before the strike (the
    # calibrated drill), 1 not yet left its stop (a late switch, README Analysis step 7), between: mid-travel
    x_v = sim.recording["x_v"][sim.recording.events["strikes"]]
    head["spool_at_strike"] = float(np.median(x_v) / sim.params.s_v) if x_v.size else ""
    rows = []
    base = decimated(sim.recording, q)
    for lv in levels:
        rec = base if lv == 0 else _noisy(base, lv, np.random.SeedSequence([seed, index]))
        rows.append({**head, **_analyse_one(sim, rec, lv, q)})
    return rows


def run(n: int, seed: int = 1, noise_pa: float = 2e5, duration: float = 0.5, workers: int = 2,
        points=None, decimate: int = 1) -> list[dict]:
    """Rows of the audit (see the module docstring), ordered by point and noise level.

    ``points`` (indices into the ``n`` drawn points) audits only those; ``decimate`` analyses the
    recordings at 204.8 / ``decimate`` kHz.
    """
    levels = (0.0,) if noise_pa == 0 else (0.0, float(noise_pa))
    draws = sample(n, seed)
    idx = range(n) if points is None else points
    tasks = [(i, draws[i], levels, duration, seed, int(decimate)) for i in idx]
    if workers > 1 and len(tasks) > 1:
        with Pool(workers) as pool:
            chunks = pool.map(audit_point, tasks, chunksize=1)
    else:
        chunks = [audit_point(t) for t in tasks]
    return [r for c in chunks for r in c]


def summarise(rows: list[dict], worst: int = 10) -> str:
    levels = sorted({r["noise_pa"] for r in rows})
    verdicts = ["ok", "warned", "silent", "crash", "sim_failed"]
    lines = ["noise_pa   " + "".join(f"{v:>11}" for v in verdicts)]
    for lv in levels:
        sub = [r for r in rows if r["noise_pa"] == lv]
        lines.append(f"{lv:<11g}" + "".join(f"{sum(r['verdict'] == v for r in sub):>11}" for v in verdicts))
    silent = [r for r in rows if r["verdict"] in ("silent", "crash")]

    def badness(r):
        e = r.get("velocity_error")
        return abs(e) if isinstance(e, float) and math.isfinite(e) else math.inf

    silent.sort(key=badness, reverse=True)
    if silent:
        lines.append(f"worst silent/crash cases ({min(worst, len(silent))} of {len(silent)}):")
    for r in silent[:worst]:
        p = (f"P_in {r['P_in'] / 1e6:.2f} MPa, Q_in {r['Q_in'] * 6e4:.1f} L/min, m_p {r['m_p']:.2f} kg, "
             f"K_rock {r['K_rock']:.3g}, delta {r['delta'] * 1e3:.3f} mm, d {r['d_1'] * 1e3:.1f} mm, "
             f"P_out {r['P_out'] / 1e6:.2f} MPa, P_h0 {r['P_h0'] / 1e6:.2f} MPa, V_H0 {r['V_H0'] * 1e3:.2f} L, "
             f"s_v {r['s_v'] * 1e3:.2f} mm, x_4 {r['x_4'] * 1e3:.1f} mm; spool at the strikes "
             f"{r['spool_at_strike']:.2f} of its stroke")
        err = r.get("velocity_error")
        lines.append(f"  point {r['point']} noise {r['noise_pa']:g} Pa: {r['verdict']}, strikes {r.get('n_found')}/"
                     f"{r.get('n_true')}, max|off| {r.get('max_abs_offset')} median {r.get('median_abs_offset')}, "
                     f"missed {r.get('missed')} spurious {r.get('spurious')}, error "
                     f"{err if isinstance(err, str) else f'{err:+.2e}'} {r.get('analysis_error', '')}")
        lines.append("    " + p)
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=64, help="number of points (default 64)")
    ap.add_argument("--seed", type=int, default=1, help="Sobol scramble and noise seed (default 1)")
    ap.add_argument("--noise-pa", type=float, default=2e5,
                    help="RMS noise [Pa]; each point is analysed noise-free and with it (0: noise-free only)")
    ap.add_argument("--duration", type=float, default=0.5, help="simulated time per point, s (default 0.5)")
    ap.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    ap.add_argument("--points", type=str, default=None, help="comma-separated point indices to audit only")
    ap.add_argument("--decimate", type=int, default=1,
                    help="analyse at 204.8 kHz / this factor (resample_poly, before the noise; default 1)")
    ap.add_argument("--out", type=Path, default=None, help="write the rows as CSV (refused if it exists)")
    ap.add_argument("--force", action="store_true", help="replace an existing --out")
    args = ap.parse_args(argv)
    if args.decimate < 1:
        ap.error(f"--decimate must be a whole number >= 1, not {args.decimate}")
    from pipeline._output import atomic_file, check_output, csv_preamble

    if args.out is not None:
        check_output(args.out, args.force)
    points = None if args.points is None else [int(p) for p in args.points.split(",")]
    rows = run(args.n, args.seed, args.noise_pa, args.duration, args.workers, points, args.decimate)
    if args.out is not None:
        with atomic_file(args.out, force=args.force) as tmp:
            with open(tmp, "w", newline="", encoding="utf-8") as fh:
                fh.write(csv_preamble(f"simulator what-if points, scripts/whatif_audit.py --n {args.n} "
                                      f"--seed {args.seed} --noise-pa {args.noise_pa:g} --duration {args.duration:g}"
                                      + (f" --decimate {args.decimate}" if args.decimate > 1 else "")))
                w = csv.DictWriter(fh, fieldnames=FIELDS, extrasaction="ignore")
                w.writeheader()
                w.writerows(rows)
    print(summarise(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
