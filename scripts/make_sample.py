#!/usr/bin/env python
"""Generate drillproc's bundled SYNTHETIC field-test recording (``sample_data/``).

The paper's field recordings are not public, so the sample is made with the
reference simulator from a *perturbed* parameter set, then passed through a
model of the measurement chain, to look like a field test:

* drill: a higher return-line back pressure than the simulator's default (the
  paper blames its simulation's higher impact velocity on the return-oil
  pressure), a sinusoidal supply-pressure ripple, and cycle-to-cycle variation
  of the rock stiffness (lognormal per strike);
* sensors (Titanium PPM-S114A, response 100 kHz): a 2nd-order Butterworth
  low-pass at 100 kHz, applied at ``oversample`` × 204.8 kHz; then the
  acquisition's linear-phase anti-alias decimation to 204.8 kHz (LMS SCADAS
  Mobile); white noise of 0.2 MPa RMS and a small constant offset per channel;
* file: the Testlab text export (tab-separated, pressures in bar, a realistic
  header with project, run, sampling frequency, channel names and units, oil
  temperature, and a ``SYNTHETIC`` line), gzip-compressed; and the same
  recording as drillproc's canonical HDF5 (written by ``drillproc ingest`` from
  the text, gzip-compressed datasets).

Deterministic: the same seed and options give the same files. ``--tune`` first
searches the return pressure and the mean rock stiffness (Broyden's method) so
that the *analysed* mean impact velocity and frequency (``drillproc analyse`` on
the generated file) come to the paper's measured column; it prints the values
found, and ``sample_info.json`` records the command that regenerates the files. The analysed figures are written to
``sample_data/sample_info.json`` (computed, never typed in).

Usage::

    python scripts/make_sample.py                      # regenerate sample_data/ (refuses to overwrite)
    python scripts/make_sample.py --force
    python scripts/make_sample.py --tune --force       # search P_out and K_rock first
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:  # run from a source checkout without installing
    sys.path.insert(0, str(REPO))

class SampleError(RuntimeError):
    """A parameter set that gives no usable sample (the simulation failed or did not settle in time)."""


#: Output rate of the LMS SCADAS Mobile in the paper, Hz.
FS = 204800.0
#: File names in sample_data/.
TEXT_NAME = "field_test_synthetic.txt.gz"
H5_NAME = "field_test_synthetic.h5"
INFO_NAME = "sample_info.json"
#: Column names written to the text export (mapped to P1..P4 by name at ingest).
EXPORT_NAMES = {"P1": "P1 front chamber", "P2": "P2 rear chamber",
                "P3": "P3 valve left chamber", "P4": "P4 valve right chamber"}
#: Paper's measured column of Table 2 (the tuning target and the comparison in the README).
PAPER_MEASURED = {"impact_velocity_m_s": 10.47, "impact_energy_j": 434.76, "impact_frequency_hz": 42.35}

DEFAULTS = {
    "seed": 2019,
    "duration_s": 1.2,
    # Perturbations of the drill (names are the simulator's parameters, pipeline/data/drill_default.toml).
    "P_out": 1.500e6,             # Pa, return-line back pressure; found with --tune (sample_data/README.md)
    "K_rock": 3.30e8,             # N/m, mean bit-rock stiffness of the field rock; found with --tune (idem)
    "ripple_amplitude": 2.5e5,    # Pa, supply-pressure ripple amplitude
    "ripple_frequency": 300.0,    # Hz, supply-pressure ripple frequency (pump)
    "rock_variation": 0.08,       # -, coefficient of variation of the rock stiffness per strike
    # Measurement chain.
    "sensor_cutoff_hz": 100e3,    # PPM-S114A response frequency
    "noise_rms_pa": 0.2e6,        # white noise per channel
    "offset_max_pa": 0.05e6,      # |constant offset| per channel drawn uniformly up to this
    "oversample": 2,              # simulate at oversample x FS, filter, decimate
    "oil_temperature_c": 48.0,
}


# --- measurement chain (pure array functions) ------------------------------------------------------------
def sensor_lowpass(x, fs: float, cutoff_hz: float = 100e3):
    """The pressure sensor's response: a causal 2nd-order Butterworth low-pass.

    Parameters
    ----------
    x : ndarray, shape (n,)
        True pressure, Pa, sampled at ``fs``.
    fs : float
        Sample rate, Hz (well above ``2 * cutoff_hz`` for a faithful analog response).
    cutoff_hz : float
        −3 dB frequency, Hz (the PPM-S114A's 100 kHz).

    Returns
    -------
    ndarray, shape (n,)
        Sensor output, Pa; started in steady state at ``x[0]`` (no start-up step).
    """
    from scipy import signal

    sos = signal.butter(2, cutoff_hz, btype="low", fs=fs, output="sos")
    zi = signal.sosfilt_zi(sos) * x[0]
    y, _ = signal.sosfilt(sos, x, zi=zi)
    return y


def acquisition_decimate(x, factor: int):
    """The acquisition's anti-alias filter and decimation by ``factor`` (linear-phase FIR, no delay)."""
    from scipy import signal

    if factor == 1:
        return np.asarray(x, dtype=np.float64)
    return signal.resample_poly(x, 1, factor)


def measurement_chain(true_pressure, fs_true: float, factor: int, rng, *, cutoff_hz, noise_rms, offset):
    """Sensor low-pass at ``fs_true``, decimation by ``factor``, then offset and white noise (Pa)."""
    y = acquisition_decimate(sensor_lowpass(true_pressure, fs_true, cutoff_hz), factor)
    return y + offset + noise_rms * rng.standard_normal(y.size)


# --- generation ---------------------------------------------------------------------------------------------
def generate(options: dict, progress=print):
    """Simulate the perturbed drill and pass it through the measurement chain.

    Returns
    -------
    Recording
        ``P1 front chamber`` … ``P4 valve right chamber`` in Pa at 204.8 kHz, synthetic, with
        the Testlab-style header fields.
    dict
        The simulation's own summary (model truth), for the record.
    """
    from pipeline import ChannelInfo, Recording, __version__
    from pipeline.sim.simulate import simulate

    o = dict(DEFAULTS, **options)
    rng = np.random.default_rng(o["seed"])
    q = int(o["oversample"])
    fs_true = FS * q
    margin_s = 0.005                      # discarded at both ends (filter and decimation edges)
    overrides = {"P_out": o["P_out"], "K_rock": o["K_rock"], "ripple_amplitude": o["ripple_amplitude"],
                 "ripple_frequency": o["ripple_frequency"], "rock_variation": o["rock_variation"],
                 "seed": int(o["seed"])}
    # The simulator trims its start-up transient; simulate long enough for duration + margins + a
    # random start phase (a field recording starts anywhere in a cycle).
    start_phase = float(rng.uniform(0.0, 0.024))
    n_out = int(round(o["duration_s"] * FS))
    i0 = int(round(start_phase * fs_true))
    n_true = (n_out + 2 * int(round(margin_s * FS))) * q
    for startup_s in (0.3, 0.8, 1.5):               # longer start-ups for slowly settling perturbations
        sim_duration = startup_s + o["duration_s"] + 2 * margin_s + 0.03
        t0 = time.perf_counter()
        result = simulate(duration=sim_duration, overrides=overrides, fs=fs_true)
        if not result.success:
            raise SampleError(f"the simulation failed: {result.message}")
        rec = result.recording
        progress(f"  simulated {sim_duration:.2f} s at {fs_true:g} Hz in {time.perf_counter() - t0:.1f} s "
                 f"(steady part {rec.duration:.3f} s)")
        if i0 + n_true <= rec.n_samples:
            break
    else:
        raise SampleError("the simulation did not settle early enough for the requested duration")
    cut = int(round(margin_s * FS))
    channels, info = {}, []
    offsets = {}
    for name, label in EXPORT_NAMES.items():
        offset = float(rng.uniform(-o["offset_max_pa"], o["offset_max_pa"]))
        offsets[name] = offset
        measured = measurement_chain(rec.get(name, i0, i0 + n_true), fs_true, q, rng,
                                     cutoff_hz=o["sensor_cutoff_hz"], noise_rms=o["noise_rms_pa"],
                                     offset=offset)
        channels[label] = measured[cut:cut + n_out]
        info.append(ChannelInfo(label, "Pa"))
    header = {
        "Project": "drillproc sample - hydraulic rock drill percussion test (SYNTHETIC)",
        "Run": f"run_{o['seed']:04d}",
        "Test": "Percussion unit, impacting on rock, 4 chamber pressures",
        "Acquisition": "LMS SCADAS Mobile (modelled), 204.8 kHz, 4 channels",
        "Sensors": "Titanium PPM-S114A pressure sensors, 100 kHz response (modelled as 2nd-order low-pass)",
        "Oil temperature": f"{o['oil_temperature_c']:.1f} degC",
        "SYNTHETIC": (f"generated by drillproc {__version__}'s reference simulator (scripts/make_sample.py, "
                      f"seed {o['seed']}), NOT a field measurement: return pressure {o['P_out'] / 1e6:.3f} MPa, "
                      f"rock stiffness {o['K_rock'] / 1e9:.3f} GN/m, "
                      f"supply ripple {o['ripple_amplitude'] / 1e6:.3f} MPa at {o['ripple_frequency']:g} Hz, "
                      f"rock stiffness variation {o['rock_variation']:.3f}, sensor noise "
                      f"{o['noise_rms_pa'] / 1e6:.2f} MPa RMS"),
    }
    out = Recording(channels, FS, info, header=header, synthetic=True)
    truth = {k: result.summary[k] for k in ("impact_velocity_m_s", "impact_energy_j", "impact_frequency_hz",
                                             "impact_power_w")}
    return out, {"options": o, "offsets_pa": offsets, "start_phase_s": start_phase,
                 "simulation_truth": truth, "simulated_s": sim_duration}


def write_files(rec, out_dir: Path, force: bool) -> tuple[Path, Path]:
    """Write the gzip Testlab text and ingest it into the compressed canonical HDF5."""
    from pipeline.ingest import ingest
    from pipeline.io.writers import write_testlab_text

    out_dir.mkdir(parents=True, exist_ok=True)
    text = write_testlab_text(rec, out_dir / TEXT_NAME, unit="bar", precision=8, force=force)
    text.chmod(0o644)
    h5 = out_dir / H5_NAME
    ingested = ingest(text, h5, force=force, require=("P1", "P2", "P3", "P4"), compression="gzip")
    ingested.close()
    return text, h5


def analyse_file(path: Path, work: Path) -> dict:
    """``drillproc analyse`` on ``path`` with the defaults; returns its summary."""
    from pipeline import read
    from pipeline.analysis import analyse

    out = work / "analysis"
    if out.exists():
        shutil.rmtree(out)
    with read(path) as rec:
        analyse(rec, source_path=path).write(out, figures=False)
    with open(out / "summary.json", encoding="utf-8") as fh:
        return json.load(fh)


def analysed_figures(summary: dict) -> dict:
    return {"impact_velocity_m_s": summary["impact_velocity_m_s"]["mean"],
            "impact_energy_j": summary["impact_energy_j"]["mean"],
            "impact_frequency_hz": summary["impact_frequency_hz"],
            "impact_power_w": summary["impact_power_w"],
            "n_cycles": summary["n_cycles"], "n_cycles_rejected": summary["n_cycles_rejected"]}


def tune_perturbation(target_velocity: float, target_frequency: float, options: dict, work: Path,
                      progress=print, rounds: int = 2, on: str = "analysis") -> dict:
    """Search the return pressure and the mean rock stiffness so the sample hits the targets.

    Two knobs for two targets: a higher return pressure ``P_out`` lowers the impact velocity (the
    paper's explanation of its simulation's +2.87 %), a stiffer rock ``K_rock`` raises the velocity and
    lowers the frequency. ``P_out`` is kept at or above the simulator's default (the field's return
    line is the *higher* one). The values are those ``drillproc analyse`` finds in the generated file
    (``on="analysis"``) or the perturbed simulation's own (``on="simulation"``, the model truth).

    The response is slightly noisy (the rock draws move with the cycle timing), so each round fits a
    plane to a 3 × 3 grid by least squares and takes the bounded least-squares solution of the
    relative residuals; the next round's grid is three times finer around it.

    Returns
    -------
    dict
        ``{"P_out": Pa, "K_rock": N/m}``, rounded to 1 kPa and 1 MN/m.
    """
    from scipy.optimize import lsq_linear

    from pipeline import load_params

    def residual(x):
        p_out, k_rock = float(x[0]), float(x[1])
        try:
            rec, record = generate(dict(options, P_out=p_out, K_rock=k_rock), progress=lambda *_: None)
        except SampleError as exc:
            progress(f"  tune: P_out = {p_out / 1e6:.4f} MPa, K_rock = {k_rock / 1e9:.4f} GN/m -> no sample ({exc})")
            return np.array([np.nan, np.nan])
        if on == "simulation":
            s = record["simulation_truth"]
        else:
            d = work / "tune"
            if d.exists():
                shutil.rmtree(d)
            write_files(rec, d, force=True)
            s = analyse_file(d / H5_NAME, d)
            shutil.rmtree(d)
        v, f = s["impact_velocity_m_s"]["mean"], s["impact_frequency_hz"]
        progress(f"  tune: P_out = {p_out / 1e6:.4f} MPa, K_rock = {k_rock / 1e9:.4f} GN/m -> {on} "
                 f"{v:.3f} m/s, {f:.3f} Hz")
        return np.array([v - target_velocity, f - target_frequency])

    default = load_params()
    # P_out from the simulator's default up to 1.5 MPa, the top of the usual 0.5-1.5 MPa (model-notes)
    lo, hi = np.array([default.P_out, 0.1e9]), np.array([max(1.5e6, default.P_out), 5.0e9])
    x = np.clip([options.get("P_out", default.P_out), options.get("K_rock", default.K_rock)], lo, hi)
    span = np.array([0.3e6, 0.4 * x[1]])
    scale = np.array([target_velocity, target_frequency])
    for _ in range(rounds):
        grid = np.array([np.clip(x + span * (i, j), lo, hi) for i in (-1, 0, 1) for j in (-1, 0, 1)])
        res = np.array([residual(g) for g in grid]) / scale
        # a point where the analysis lost strikes (frequency off by > 10 %) says nothing about the slope
        ok = np.isfinite(res).all(axis=1) & (np.abs(res[:, 1]) < 0.10)
        if ok.sum() < 4:
            raise SystemExit("make_sample: the analysis found implausible frequencies on most of the tuning grid; "
                             "start from other --return-pressure / --rock-stiffness values.")
        if not ok.all():
            progress(f"  tune: {int((~ok).sum())} grid point(s) left out (no sample, or frequency off by > 10 %)")
        grid, res = grid[ok], res[ok]
        design = np.column_stack([np.ones(len(grid)), grid - x])
        coef, *_ = np.linalg.lstsq(design, res, rcond=None)          # res ~ a + J (g - x)
        a, J = coef[0], coef[1:].T
        sol = lsq_linear(J, -a, bounds=(lo - x, hi - x))
        x = x + sol.x
        span = span / 3.0
    x = np.array([round(x[0], -3), round(x[1], -6)])
    final = residual(x)
    progress(f"  tune: result {final[0] + target_velocity:.3f} m/s, {final[1] + target_frequency:.3f} Hz "
             f"(targets {target_velocity}, {target_frequency})")
    return {"P_out": float(x[0]), "K_rock": float(x[1])}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=REPO / "sample_data", help="output directory (sample_data/)")
    ap.add_argument("--seed", type=int, default=DEFAULTS["seed"])
    ap.add_argument("--duration", type=float, default=DEFAULTS["duration_s"], help="recording length, s")
    ap.add_argument("--return-pressure", type=float, default=DEFAULTS["P_out"], help="P_out, Pa")
    ap.add_argument("--ripple", type=float, default=DEFAULTS["ripple_amplitude"], help="supply ripple, Pa")
    ap.add_argument("--rock-stiffness", type=float, default=DEFAULTS["K_rock"], help="mean K_rock, N/m")
    ap.add_argument("--rock-variation", type=float, default=DEFAULTS["rock_variation"])
    ap.add_argument("--tune", action="store_true",
                    help="first search --return-pressure and --rock-stiffness so that the analysed impact "
                         "velocity and frequency match the paper's measured column (10.47 m/s, 42.35 Hz)")
    ap.add_argument("--tune-on", choices=("analysis", "simulation"), default="analysis",
                    help="tune on what drillproc analyse finds in the generated file (default) or on the "
                         "perturbed simulation's own values")
    ap.add_argument("--no-analyse", action="store_true", help="skip analysing the result")
    ap.add_argument("--force", action="store_true", help="overwrite existing files")
    args = ap.parse_args(argv)

    options = {"seed": args.seed, "duration_s": args.duration, "P_out": args.return_pressure,
               "K_rock": args.rock_stiffness, "ripple_amplitude": args.ripple, "rock_variation": args.rock_variation}
    out = args.out
    existing = [out / n for n in (TEXT_NAME, H5_NAME, INFO_NAME) if (out / n).exists()]
    if existing and not args.force:
        print(f"make_sample: {existing[0]} exists; pass --force to regenerate.", file=sys.stderr)
        return 2
    t_start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="drillproc-sample-") as tmp:
        work = Path(tmp)
        if args.tune:
            tv, tf = PAPER_MEASURED["impact_velocity_m_s"], PAPER_MEASURED["impact_frequency_hz"]
            print(f"tuning the return pressure and rock stiffness for {tv} m/s and {tf} Hz "
                  f"({args.tune_on}) ...")
            options.update(tune_perturbation(tv, tf, options, work, on=args.tune_on))
            record_tuning = {"tuned_on": args.tune_on, "targets": {"impact_velocity_m_s": tv,
                                                                  "impact_frequency_hz": tf}}
            print(f"  found P_out = {options['P_out']:.0f} Pa, K_rock = {options['K_rock']:.0f} N/m")
        print(f"generating the synthetic sample (seed {args.seed}) ...")
        try:
            rec, record = generate(options)
        except SampleError as exc:
            print(f"make_sample: {exc}", file=sys.stderr)
            return 1
        if args.tune:
            record["tuning"] = record_tuning
        text, h5 = write_files(rec, out, force=args.force)
        record["files"] = {}
        from pipeline.recording import file_sha256

        for p in (text, h5):
            record["files"][p.name] = {"bytes": p.stat().st_size, "sha256": file_sha256(p)}
            print(f"  wrote {p} ({p.stat().st_size / 1e6:.2f} MB)")
        if not args.no_analyse:
            record["analysed"] = analysed_figures(analyse_file(h5, work))
            print("  analysed: " + ", ".join(f"{k} = {v:.4g}" for k, v in record["analysed"].items()))
            record["paper_measured"] = PAPER_MEASURED
    record["command"] = ("python scripts/make_sample.py --force --seed {seed} --return-pressure {P_out:.0f} "
                         "--rock-stiffness {K_rock:.0f} --ripple {ripple_amplitude:.0f} "
                         "--rock-variation {rock_variation:g} "
                         "--duration {duration_s:g}").format(**record["options"])
    record["generated_in_s"] = round(time.perf_counter() - t_start, 1)
    from pipeline._commit import source_commit

    record["source_commit"] = source_commit()      # the simulator that made the files (the model changes)
    record["synthetic"] = "generated by drillproc's reference simulator, NOT a field measurement"
    info_path = out / INFO_NAME
    info_path.write_text(json.dumps(record, indent=2, default=float) + "\n", encoding="utf-8")
    print(f"  wrote {info_path}")
    readme = out / "README.md"
    readme.write_text(readme_text(record), encoding="utf-8")
    print(f"  wrote {readme}")
    return 0


def readme_text(record: dict) -> str:
    """sample_data/README.md, written from the generation record (every number is computed)."""
    o = record["options"]
    files = record["files"]
    lines = [
        "# Sample data — SYNTHETIC",
        "",
        "**These files are synthetic.** They were generated by drillproc's reference simulator",
        "(`pipeline.sim`) and a model of the measurement chain, by `scripts/make_sample.py`. They are **not a",
        "field measurement**: the paper's field recordings are not public. The file header says so too",
        "(a `SYNTHETIC` line), drillproc reads them as `synthetic`, and every report made from them carries",
        "a SYNTHETIC banner.",
        "",
        "| file | what | size |",
        "|---|---|---|",
        f"| `{TEXT_NAME}` | the recording as a Testlab/SCADAS text export (tab-separated, header block, "
        f"time column, P1–P4 in bar), gzip-compressed; `drillproc ingest` reads it as is | "
        f"{files[TEXT_NAME]['bytes'] / 1e6:.2f} MB |",
        f"| `{H5_NAME}` | the same recording in drillproc's **canonical HDF5** layout (README \"Recording file "
        f"layout\"; float64, gzip-compressed datasets), written from the text file by "
        f"`pipeline.ingest.ingest(..., compression=\"gzip\")`, the library call behind `drillproc ingest` "
        f"(the CLI writes uncompressed datasets, 8.4 MB) | "
        f"{files[H5_NAME]['bytes'] / 1e6:.2f} MB |",
        f"| `{INFO_NAME}` | the generation record: options, offsets, sha256 of both files, the analysed "
        "figures | |",
        "",
        f"{o['duration_s']:g} s at {FS:g} Hz, four channels: `P1 front chamber`, `P2 rear chamber`, "
        "`P3 valve left chamber`, `P4 valve right chamber` (mapped to P1–P4 by name at ingest).",
        "",
        "## How it was made",
        "",
        "```",
        record["command"],
        "```",
        "",
        f"Seed {o['seed']} (the script is deterministic: the same command gives the same files). "
        "The drill is the simulator's default parameter set (`pipeline/data/drill_default.toml`) with",
        "these perturbations, to look like a field test rather than the model:",
        "",
        f"- return-line back pressure `P_out` = {o['P_out'] / 1e6:.3f} MPa (the paper blames its simulation's "
        "higher impact velocity on the return-oil pressure);",
        f"- mean bit-rock stiffness `K_rock` = {o['K_rock'] / 1e9:.3f} GN/m (the field rock is not the model's);",
        f"- cycle-to-cycle rock variation `rock_variation` = {o['rock_variation']:g} (lognormal coefficient of "
        "variation of K_rock, drawn per strike);",
        f"- supply-pressure ripple `ripple_amplitude` = {o['ripple_amplitude'] / 1e6:.3f} MPa at "
        f"{o['ripple_frequency']:g} Hz.",
        "",
        "Measurement chain (PPM-S114A sensors, LMS SCADAS Mobile):",
        "",
        f"- simulated at {o['oversample']} × {FS:g} Hz; sensor response: 2nd-order Butterworth low-pass at "
        f"{o['sensor_cutoff_hz'] / 1e3:g} kHz;",
        "- the acquisition's linear-phase anti-alias filter and decimation to 204.8 kHz;",
        f"- white noise {o['noise_rms_pa'] / 1e6:.2f} MPa RMS and a constant offset per channel (uniform within "
        f"±{o['offset_max_pa'] / 1e6:.2f} MPa; the values drawn are in `{INFO_NAME}`);",
        "- written in bar with 8 significant digits.",
        "",
    ]
    tuning = record.get("tuning") or {"tuned_on": "analysis", "earlier": True,
                                       "targets": {"impact_velocity_m_s": PAPER_MEASURED["impact_velocity_m_s"],
                                                   "impact_frequency_hz": PAPER_MEASURED["impact_frequency_hz"]}}
    if tuning.get("earlier"):
        lines += ["These `P_out` and `K_rock` are the script's defaults, found earlier with `--tune` (below); "
                  "this run used them as they are.", ""]
    if tuning:
        lines += [f"`P_out` and `K_rock` were found with `--tune --tune-on {tuning['tuned_on']}`: two rounds of "
                  "a least-squares plane through a 3 × 3 grid of generated samples and the bounded least-squares "
                  f"solution, on the {'analysed' if tuning['tuned_on'] == 'analysis' else 'simulated (model truth)'} "
                  "mean impact velocity and frequency, aiming at the paper's measured column "
                  f"({tuning['targets']['impact_velocity_m_s']} m/s, {tuning['targets']['impact_frequency_hz']} Hz), "
                  "with `P_out` kept at or above the simulator's default (the field's return line is the higher "
                  "one). The tuning only chooses these two inputs; the figures below are computed from the files.",
                  ""]
    truth = record["simulation_truth"]
    lines += ["## What it gives", "",
              "| | impact velocity [m/s] | impact energy [J] | impact frequency [Hz] | impact power [W] |",
              "|---|---|---|---|---|",
              "| paper, measured column (Table 2) | 10.47 | 434.76 | 42.35 | – |",
              f"| perturbed simulation (model truth, before the sensors) | "
              f"{truth['impact_velocity_m_s']['mean']:.2f} | {truth['impact_energy_j']['mean']:.2f} | "
              f"{truth['impact_frequency_hz']:.2f} | {truth['impact_power_w']:.0f} |"]
    a = record.get("analysed")
    if a:
        lines.append(f"| `drillproc analyse` on `{H5_NAME}` ({a['n_cycles']} cycles, {a['n_cycles_rejected']} "
                     f"rejected) | {a['impact_velocity_m_s']:.2f} | {a['impact_energy_j']:.2f} | "
                     f"{a['impact_frequency_hz']:.2f} | {a['impact_power_w']:.0f} |")
    lines += ["", "`tests/test_sample_data.py` re-analyses the file and checks these figures.", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
