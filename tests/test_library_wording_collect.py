"""collect's refusals name the library's calls to a library caller; ``drillproc collect`` prints its own text.

:func:`pipeline.campaign.collect` refused a directory in the CLI's words ("give them: drillproc collect
DIR/* -o FILE.csv", "written by drillproc analyse or drillproc simulate", "its --measured and --simulated"),
which session 23's audit left. The library's text names ``pipeline.analysis.analyse(rec).write(DIR)``,
``pipeline.sim.sweep(...).write(DIR)``, ``measured_dir``, and a ``pipeline.campaign.collect(...)`` call that
works as written; the CLI's form (``cli_message``) is what ``drillproc collect`` prints, as before.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import pipeline
from pipeline.analysis import analyse
from pipeline.campaign import collect
from pipeline.errors import FormatError

from io_samples import run

#: a drillproc command or a ``--`` option in a message
CLI_WORDS = re.compile(r"drillproc |(?<![\w-])--[a-z]")


@pytest.fixture(scope="module")
def dirs(tmp_path_factory, constructed):
    root = tmp_path_factory.mktemp("wording_collect")
    campaign = root / "campaign"
    for name, window in (("a", None), ("b", (0.03, 0.12))):
        analyse(constructed.recording, sensitivity=False, window=window).write(campaign / name, figures=False)
    (campaign / "notes.txt").write_text("not a result\n")
    (root / "afile").write_text("x\n")
    (root / "empty").mkdir()
    (root / "sw" / "runs").mkdir(parents=True)
    (root / "sw" / "sweep.csv").write_text("x\n")
    (root / "sw_flat").mkdir()
    (root / "sw_flat" / "sweep.csv").write_text("x\n")
    (root / "rep").mkdir()
    (root / "rep" / "report.json").write_text("{}\n")
    return root


#: name -> (directory, a phrase of the CLI's message, the library's)
CASES = {
    "a file": ("afile", "written by drillproc analyse or drillproc simulate.",
               "written by pipeline.analysis.analyse(rec).write(DIR) or pipeline.sim.simulate().write(DIR)."),
    "no summary.json": ("empty", "it was not written by drillproc analyse or drillproc simulate (or the run failed)",
                        "it was not written by pipeline.analysis.analyse(rec).write(DIR) or "
                        "pipeline.sim.simulate().write(DIR) (or the run failed)"),
    "result directories inside": ("campaign", "give them: drillproc collect {d}/* -o FILE.csv.",
                                  "give them: pipeline.campaign.collect(sorted(p.parent for p in "
                                  "Path('{d}').glob('*/summary.json')))."),
    "a sweep": ("sw", "is the output of drillproc sweep: its runs' summaries are in {d}/runs (drillproc collect "
                      "{d}/runs/*)", "is the output of pipeline.sim.sweep(...).write(DIR): its runs' summaries are "
                                     "in {d}/runs (pipeline.campaign.collect(sorted(p.parent for p in "
                                     "Path('{d}/runs').glob('*/summary.json'))))"),
    "a sweep without runs": ("sw_flat", "is the output of drillproc sweep (its runs",
                             "is the output of pipeline.sim.sweep(...).write(DIR) (its runs"),
    "a report": ("rep", "is the output of drillproc report. Give collect the directories the report was made "
                        "from (its --measured and --simulated).",
                 "is the output of pipeline.report.build_report(...). Give collect the directories the report "
                 "was made from (its measured_dir and simulated_dir)."),
}


@pytest.mark.parametrize("name", list(CASES))
def test_collect_names_the_library_and_the_cli_prints_its_commands(dirs, tmp_path, name):
    where, cli_phrase, library_phrase = CASES[name]
    d = dirs / where
    with pytest.raises(FormatError) as caught:
        collect([d])
    library, cli = str(caught.value), caught.value.cli_message
    assert library_phrase.format(d=d) in library, library
    assert cli_phrase.format(d=d) in cli, cli
    assert not CLI_WORDS.search(library), library
    result = run("collect", d, "-o", tmp_path / "t.csv")
    assert result.exit_code == 2 and result.output.strip() == f"drillproc: error: {cli}"
    assert not (tmp_path / "t.csv").exists()


def test_the_suggested_call_works_as_written(dirs):
    d = dirs / "campaign"
    with pytest.raises(FormatError) as caught:
        collect([d])
    call = re.search(r"give them: (pipeline\.campaign\.collect\(.*\))\.$", str(caught.value)).group(1)
    table = eval(call, {"pipeline": pipeline, "Path": Path})          # the message's own text
    assert list(table["run"]) == ["a", "b"]
