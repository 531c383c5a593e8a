"""``drillproc demo``: ingest the bundled synthetic sample, analyse it, simulate, report.

The sample lives in the repository's ``sample_data/`` (found from the package
location, so ``pip install -e .`` in a clone works from any directory). The
output goes to ``reports/demo/`` under the current directory::

    reports/demo/
        .drillproc-demo        marker: written by the demo (JSON: version, status, timings)
        recording.h5           the sample ingested into the canonical HDF5
        analysis/              drillproc analyse (summary.json, cycles.csv, analysis.h5, PNGs)
        simulation/            drillproc simulate with the default parameters
        report/                drillproc report (table2.csv, table2.md, report.html, report.pdf)

Re-running: a directory that carries the demo's marker is the demo's own and
is replaced; any other existing path is refused unless ``force``. The previous
output is moved aside first and deleted only when the new run is complete; if
a step fails, the new run's directory is removed and the previous output put
back. The marker records ``"status": "running"`` until the last step finishes,
so a demo killed outright (no chance to clean up) is recognisable, and replaced
by the next run.
"""

from __future__ import annotations

import json
import logging
import os
import tempfile
import time
from pathlib import Path

from ._words import count
from ._output import OUTPUT_MARKS, TEMP_NAME_CHARS, check_output, check_replaceable, remove_path
from .errors import DrillprocError, FormatError, check_path, worded

logger = logging.getLogger("drillproc")

MARKER = ".drillproc-demo"
DEFAULT_OUTPUT = Path("reports") / "demo"
SAMPLE_TEXT = "field_test_synthetic.txt.gz"


class DemoError(DrillprocError):
    """The demo cannot run (sample data missing, output exists and is not the demo's)."""


class DemoStepError(DemoError):
    """A step of the demo (ingest, analyse, simulate, report) failed on the user's input.

    The step's own message names the demo's ``recording.h5``, which the failed run removes, and
    may advise options of ``drillproc ingest`` or ``analyse`` that ``drillproc demo`` does not
    have; this error says it once: the message with the recording named by the sample the user
    gave, then how to run the steps by hand. ``exit_code`` is the step error's.

    Attributes
    ----------
    step : str
        ``"ingest"``, ``"analyse"``, ``"simulate"`` or ``"report"``.
    cause : DrillprocError
        The step's error.
    """

    def __init__(self, step: str, cause: DrillprocError, sample: Path, recording: Path):
        def text(message):
            for name in sorted({str(recording), str(recording.resolve())}, key=len, reverse=True):   # longest first
                message = message.replace(name, str(sample))
            where = "" if str(sample) in message else f" on the sample '{sample}'"
            advice = (" drillproc demo runs every step with its defaults and has none of their options (--format, "
                      "--channel, --unit, --ambient, --fs, --params, --set, ...): run the steps yourself, 'drillproc "
                      f"ingest {sample} --channel P1=<source name> ... -o REC.h5', then 'drillproc analyse REC.h5 -o "
                      "DIR' and 'drillproc report --measured DIR -o REPORT', or give the ingested recording back to "
                      "'drillproc demo --sample REC.h5'.")
            if isinstance(cause, FormatError) and "--format" not in cause.cli_message:   # (format= in the library's)
                advice = ""     # a missing, empty or cut file: no option of the steps helps (session 18's review)
            return f"the demo stopped at its {step} step{where}: {message.rstrip()}{advice}"

        super().__init__(text(str(cause)), cli=text(cause.cli_message) if cause.cli is not None else None)
        self.step = step
        self.cause = cause
        self.exit_code = getattr(cause, "exit_code", DrillprocError.exit_code)


def sample_dir() -> Path:
    """The repository's ``sample_data/`` directory, located from the installed package."""
    import pipeline

    return Path(pipeline.__file__).resolve().parents[1] / "sample_data"


def find_sample(path=None) -> Path:
    """The sample recording to demo on (``sample_data/field_test_synthetic.txt.gz`` by default)."""
    if path is not None:
        path = Path(path)
        if not path.is_file():
            raise DemoError(f"Sample '{path}' does not exist.")
        return path
    path = sample_dir() / SAMPLE_TEXT
    if not path.is_file():
        raise DemoError(f"The demo's sample recording '{path}' is missing. drillproc demo needs the repository's "
                        "sample_data/ next to the pipeline package: install from a git clone with "
                        "'pip install -e .', or regenerate it with 'python scripts/make_sample.py'.")
    return path


def _is_demo_output(path: Path) -> bool:
    return (path / MARKER).is_file()


def prepare_output(out_dir, force: bool, sample=None) -> Path | None:
    """Check ``out_dir`` and move an existing one aside; return where it went (None if absent).

    The demo's own previous output (marker) and an empty directory are replaced; anything else
    needs ``force``. The previous output is only moved to a hidden sibling: :func:`run_demo`
    deletes it once the new run is complete and puts it back if the run fails.
    """
    out_dir = Path(out_dir)
    # not the cwd, not holding the sample, not a file
    check_output(out_dir, force=True, inputs=(sample,), foreign_ok=True, directory=True)
    if not (out_dir.exists() or out_dir.is_symlink()):
        return None
    if out_dir.is_dir() and not out_dir.is_symlink():
        empty = not any(out_dir.iterdir())
        if not (empty or _is_demo_output(out_dir)):
            if not any((out_dir / name).exists() for name in OUTPUT_MARKS):
                # --force replaced any directory (session 19): a drillproc output is the most it replaces
                raise worded(DemoError, lambda w: f"'{out_dir}' exists and was not written by drillproc demo (no "
                             f"{MARKER} marker), nor by any drillproc command: it holds other files, which the demo "
                             f"does not replace. Choose another directory {w['with_demo_output']}, or move those "
                             "files out.")
            if not force:
                raise worded(DemoError, lambda w: f"'{out_dir}' exists and was not written by drillproc demo (no "
                             f"{MARKER} marker); pass {w['force']} to replace it, or choose another directory "
                             f"{w['with_demo_output']}.")
            # another command's output with the user's own files beside it is not deleted (the demo's own,
            # marked by MARKER, is the demo's whole: a stale file of an older run goes with it)
            check_replaceable(out_dir)
    elif not force:
        raise worded(DemoError, lambda w: f"'{out_dir}' exists and is not a directory; pass {w['force']} to replace "
                     f"it, or choose another directory {w['with_demo_output']}.")
    aside = Path(tempfile.mkdtemp(prefix=f".{out_dir.name[:TEMP_NAME_CHARS]}.previous.", dir=out_dir.parent))
    os.rmdir(aside)
    os.replace(out_dir, aside)
    return aside


def _write_marker(out_dir: Path, record: dict) -> None:
    tmp = out_dir / (MARKER + ".tmp")
    tmp.write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    tmp.replace(out_dir / MARKER)


def run_demo(out_dir=DEFAULT_OUTPUT, *, force: bool = False, sample=None, duration: float | None = None,
             pdf: bool = True, progress=None) -> Path:
    """Run ingest → analyse → simulate → report on the bundled sample.

    Parameters
    ----------
    out_dir : str or Path
        Output directory (``reports/demo`` relative to the current directory by default).
    force : bool
        Replace ``out_dir`` even if it was not written by the demo.
    sample : str or Path, optional
        Another recording to use instead of the bundled sample.
    duration : float, optional
        Simulated time, s (default: the simulator's ``duration`` parameter).
    pdf : bool
        Also write report.pdf.
    progress : callable, optional
        Called with one line per step (the CLI prints them).

    Returns
    -------
    Path
        The report's ``report.html``.
    """
    check_path(out_dir, "run_demo", "out_dir", "a directory name")
    check_path(sample, "run_demo", "sample", optional=True)
    say = progress or (lambda msg: logger.info("demo: %s", msg))
    sample = find_sample(sample)
    out_dir = Path(out_dir)
    previous = prepare_output(out_dir, force, sample=sample)
    try:
        html = _run_steps(out_dir, sample, duration, pdf, say)
    except BaseException:
        # no half-written demo: the failed run goes, the previous output (if any) comes back
        remove_path(out_dir)
        if previous is not None:
            os.replace(previous, out_dir)
        raise
    if previous is not None:
        remove_path(previous)
    return html


def _run_steps(out_dir: Path, sample: Path, duration, pdf: bool, say) -> Path:
    from . import __version__
    from .analysis import analyse
    from .ingest import ingest
    from .recording import file_sha256, now_iso
    from .report import build_report
    from .sim.simulate import simulate

    out_dir.mkdir(parents=True)
    record = {"written_by": "drillproc demo", "drillproc_version": __version__, "started": now_iso(),
              "status": "running", "sample": str(sample.resolve()), "sample_sha256": file_sha256(sample),
              "steps": {}}
    _write_marker(out_dir, record)
    t_all = time.perf_counter()

    def step(name, text, func):
        say(text)
        t0 = time.perf_counter()
        try:
            value = func()             # on failure run_demo removes this run and restores the previous
        except DemoError:
            raise
        except DrillprocError as exc:
            raise DemoStepError(name, exc, sample, recording_path) from exc
        record["steps"][name] = round(time.perf_counter() - t0, 2)
        _write_marker(out_dir, record)
        return value

    recording_path = out_dir / "recording.h5"
    rec = step("ingest", f"[1/4] ingest   {sample} -> {recording_path}",
               lambda: ingest(sample, recording_path, require=("P1", "P2")))
    say(f"      {rec.n_samples} samples at {rec.fs:g} Hz ({rec.duration:.3f} s)"
        f"{', SYNTHETIC' if rec.synthetic else ''}")

    def do_analyse():
        try:
            result = analyse(rec, source_path=recording_path, options={"via": "drillproc demo"})
        finally:
            rec.close()
        return result.write(out_dir / "analysis")

    step("analyse", f"[2/4] analyse  -> {out_dir / 'analysis'}", do_analyse)
    measured = json.loads((out_dir / "analysis" / "summary.json").read_text(encoding="utf-8"))
    say(f"      {count(measured['n_cycles'], 'cycle')}: impact velocity {measured['impact_velocity_m_s']['mean']:.2f} m/s, "
        f"energy {measured['impact_energy_j']['mean']:.1f} J, frequency {measured['impact_frequency_hz']:.2f} Hz")

    def do_simulate():
        result = simulate(duration=duration)
        return result.write(out_dir / "simulation")

    step("simulate", f"[3/4] simulate -> {out_dir / 'simulation'} (default parameters)", do_simulate)
    simulated = json.loads((out_dir / "simulation" / "summary.json").read_text(encoding="utf-8"))
    say(f"      {simulated['n_cycles']} steady cycles: impact velocity "
        f"{simulated['impact_velocity_m_s']['mean']:.2f} m/s, energy {simulated['impact_energy_j']['mean']:.1f} J, "
        f"frequency {simulated['impact_frequency_hz']:.2f} Hz")

    report_dir = out_dir / "report"
    step("report", f"[4/4] report   -> {report_dir}",
         lambda: build_report(out_dir / "analysis", out_dir / "simulation", report_dir, pdf=pdf,
                              progress=lambda m: None))
    record.update(status="complete", finished=now_iso(), wall_time_s=round(time.perf_counter() - t_all, 2))
    _write_marker(out_dir, record)
    return report_dir / "report.html"
