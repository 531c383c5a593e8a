"""The report's errors name build_report's arguments to a library caller; ``drillproc report`` prints its own text.

:func:`pipeline.report.build_report` (``measured_dir``, ``simulated_dir``, ``out_dir``, ``force``) refused its
inputs in the CLI's words: "--measured directory ... does not exist. Create it with drillproc analyse RECORDING -o
DIR", "(were --measured and --simulated swapped?)", "re-running drillproc analyse -o A --force ... e.g. -o B"
(session 23's API audit). The library's text names the arguments and the library's calls
(``pipeline.analysis.analyse(rec).write(DIR)``, ``pipeline.sim.simulate().write(DIR)``); the CLI's form travels with
each error (``cli_message``) and is what ``drillproc report`` prints, byte for byte as before.
"""

from __future__ import annotations

import json
import re
import shutil
import warnings
from pathlib import Path

import pytest

from pipeline.errors import DrillprocError, DrillprocWarning
from pipeline.report import build_report

from io_samples import run

SAMPLE = Path(__file__).resolve().parents[1] / "sample_data" / "field_test_synthetic.h5"
#: a ``--`` option of the command line in a message
OPTION = re.compile(r"(?<![\w-])--[a-z]")

#: the CLI's words -> the library's
SWAPS = {
    # "--measured directory 'X'" on the command line, "measured_dir 'X'" (not "measured_dir directory") here
    "measured directory": ("--measured directory", "measured_dir"),
    "simulated directory": ("--simulated directory", "simulated_dir"),
    "measured": ("--measured", "measured_dir"),
    "simulated": ("--simulated", "simulated_dir"),
    "analyse": ("drillproc analyse RECORDING -o DIR", "pipeline.analysis.analyse(rec).write(DIR)"),
    "simulate": ("drillproc simulate -o DIR", "pipeline.sim.simulate().write(DIR)"),
    "setting": ("drillproc simulate --set NAME=VALUE -o DIR",
                "pipeline.sim.simulate(overrides={NAME: VALUE}).write(DIR)"),
}


def in_both_words(message, swaps) -> None:
    """``str(message)`` is its ``cli_message`` with each swap of ``swaps`` (keys of :data:`SWAPS`, or pairs) made,
    and names no option."""
    library, cli = str(message), message.cli_message
    expected = cli
    for swap in swaps:
        option, argument = SWAPS.get(swap, swap)
        assert option in cli, (option, cli)
        expected = expected.replace(option, argument)
    assert library == expected
    assert not OPTION.search(library), library


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """An analysis of the sample's first 0.15 s, a 0.3-s simulation, and broken copies of them."""
    from pipeline.analysis import analyse
    from pipeline.sim.simulate import simulate

    import pipeline

    root = tmp_path_factory.mktemp("wording_report")
    with pipeline.read(SAMPLE) as rec:
        analyse(rec, window=(0.0, 0.15), sensitivity=False, source_path=str(SAMPLE)).write(root / "an",
                                                                                              figures=False)
    simulate(duration=0.3).write(root / "sim")
    (root / "empty").mkdir()
    (root / "afile").write_text("x\n")
    (root / "sw" / "runs").mkdir(parents=True)
    (root / "sw" / "sweep.csv").write_text("x\n")
    for name in ("an_noh5", "an_trunc", "an_badjson", "an_nocycles", "an_gone"):
        shutil.copytree(root / "an", root / name)
    (root / "an_noh5" / "analysis.h5").unlink()
    lines = (root / "an" / "cycles.csv").read_text().splitlines(keepends=True)
    (root / "an_trunc" / "cycles.csv").write_text("".join(lines[:-2]))
    (root / "an_badjson" / "summary.json").write_text("{\n")
    (root / "an_nocycles" / "cycles.csv").unlink()
    summary = json.loads((root / "an_gone" / "summary.json").read_text())
    summary["source"]["file"] = str(root / "gone.h5")          # the analysed recording, not there
    (root / "an_gone" / "summary.json").write_text(json.dumps(summary))
    return root


#: name -> (measured, simulated, out inside an input, the swaps)
CASES = {
    "no such directory": ("nosuch", None, None, ["measured directory", "measured", "analyse"]),
    "a file": ("afile", None, None, ["measured", "analyse"]),
    "no summary.json": ("empty", None, None, ["measured directory", "measured", "analyse"]),
    "a sweep's output as the simulation": ("an", "sw", None, [
        ("drillproc collect {sw}/runs/*",
         "pipeline.campaign.collect(sorted(p.parent for p in Path('{sw}/runs').glob('*/summary.json')))"),
        ("drillproc sweep", "pipeline.sim.sweep(...).write(DIR)"), "simulated", "simulate", "setting"]),
    "no such simulation": ("an", "nosuch", None, ["simulated directory", "simulated", "simulate"]),
    "swapped": ("sim", "an", None, ["measured", "simulated"]),
    "a simulation alone": ("sim", None, None, ["measured", "simulated", "simulate", "analyse"]),
    "no analysis.h5": ("an_noh5", None, None, ["measured directory", "measured", "analyse"]),
    "a truncated cycles.csv": ("an_trunc", None, None, ["analyse"]),
    "summary.json not JSON": ("an_badjson", None, None, ["analyse"]),
    "the report inside its analysis": ("an", None, "an", [
        ("re-running drillproc analyse -o {an} --force replaces", "writing an analysis there again with force=True "
                                                                  "replaces"),
        ("e.g. -o {an}_report.", "e.g. out_dir='{an}_report'.")]),
    "the report inside its simulation": ("an", "sim", "sim", [
        ("re-running drillproc simulate -o {sim} --force replaces", "writing a simulation there again with "
                                                                    "force=True replaces"),
        ("e.g. -o {sim}_report.", "e.g. out_dir='{sim}_report'.")]),
}


@pytest.mark.parametrize("name", list(CASES))
def test_build_report_names_its_arguments_and_the_cli_prints_its_options(inputs, tmp_path, name):
    measured, simulated, inside, swaps = CASES[name]
    swaps = [s if isinstance(s, str) else tuple(x.format(an=inputs / "an", sim=inputs / "sim", sw=inputs / "sw") for x in s)
             for s in swaps]
    out = inputs / inside / "rep" if inside else tmp_path / "rep"
    with pytest.raises(DrillprocError) as caught:
        build_report(inputs / measured, simulated and inputs / simulated, out, pdf=False)
    in_both_words(caught.value, swaps)
    args = ["report", "--measured", inputs / measured] + (["--simulated", inputs / simulated] if simulated else [])
    result = run(*args, "-o", out, "--no-pdf")
    assert result.exit_code == 2 and result.output.strip() == f"drillproc: error: {caught.value.cli_message}"
    assert not out.exists()


def test_a_missing_cycles_table_warns_in_both_words(inputs, tmp_path):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        build_report(inputs / "an_nocycles", None, tmp_path / "rep", pdf=False)
    said = [w.message for w in caught if issubclass(w.category, DrillprocWarning) and "cycles.csv" in str(w.message)]
    assert len(said) == 1
    in_both_words(said[0], ["measured", "analyse"])
    with warnings.catch_warnings():           # shown, as outside pytest (not raised)
        warnings.simplefilter("always", DrillprocWarning)
        result = run("report", "--measured", inputs / "an_nocycles", "-o", tmp_path / "cli", "--no-pdf")
    assert result.exit_code == 0 and f"drillproc: warning: {said[0].cli_message}" in result.output.splitlines()


def test_collect_of_a_damaged_summary_names_the_librarys_writers(inputs):
    """load_summary without a kind (pipeline.campaign.collect): 'Re-run drillproc analyse or drillproc simulate'."""
    from pipeline.campaign import collect

    with pytest.raises(DrillprocError) as caught:
        collect([inputs / "an_badjson"])
    assert str(caught.value).endswith("Re-run pipeline.analysis.analyse(rec).write(DIR) or "
                                      "pipeline.sim.simulate().write(DIR).")
    assert caught.value.cli_message.endswith("Re-run drillproc analyse or drillproc simulate.")
    assert json.loads((inputs / "an" / "summary.json").read_text())["kind"] == "analysis"


def test_pressure_overlays_left_out_is_a_drillproc_warning(inputs, tmp_path):
    """Without the analysed recording the report leaves out the measured pressures: a logger.warning printed that
    bare, through logging's last-resort handler ("report: analysis.h5 holds no P1..P4 ...; the pressure overlays
    are left out"), not as the CLI's other warnings ("drillproc: warning: ..."), and a library caller could not
    catch or filter it as a DrillprocWarning."""
    with pytest.warns(DrillprocWarning, match="the report leaves out the pressure overlays") as caught:
        build_report(inputs / "an_gone", None, tmp_path / "rep", pdf=False)
    said = [w.message for w in caught if "pressure overlays" in str(w.message)]
    assert len(said) == 1
    assert said[0].cli_message == (f"--measured: analysis.h5 holds no P1..P4 and the analysed recording "
                                   f"'{inputs / 'gone.h5'}' is not available: the report leaves out the pressure "
                                   "overlays.")
    in_both_words(said[0], ["measured"])
    with warnings.catch_warnings():           # shown, as outside pytest (not raised)
        warnings.simplefilter("always", DrillprocWarning)
        result = run("report", "--measured", inputs / "an_gone", "-o", tmp_path / "cli", "--no-pdf")
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert f"drillproc: warning: {said[0].cli_message}" in lines
    assert not any(line.startswith("report: analysis.h5") for line in lines), lines
