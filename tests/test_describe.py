"""Recording.describe(): the summary drillproc info prints, its advice in the library's words.

``drillproc info`` had no library form (sessions 22-23 noted it): its summary advised ``drillproc ingest
--channel P1=<source name>``, ``--allow-gaps``, ``--drop 'Marker'``. ``rec.describe()`` is the same text with
:func:`pipeline.ingest.ingest`'s arguments there; ``drillproc info`` prints what it printed before.
"""

from __future__ import annotations

import re
from pathlib import Path

import pipeline

from io_samples import run

SAMPLE = Path(__file__).resolve().parents[1] / "sample_data" / "field_test_synthetic.h5"
#: a drillproc command or a ``--`` option
CLI_WORDS = re.compile(r"drillproc ingest|(?<![\w-])--[a-z]")
FS = 204800.0


def _csv(path, header, rows):
    path.write_text(header + "\n" + "".join(rows))
    return path


def test_a_plain_recording_is_described_as_info_prints_it():
    with pipeline.read(SAMPLE) as rec:
        text = rec.describe()
    result = run("info", SAMPLE)
    assert result.exit_code == 0, result.output
    assert text == result.output.rstrip("\n")
    assert text.startswith("format:      drillproc-h5\nsynthetic:   yes")
    assert "P2       [Pa]" in text


def test_the_advice_names_the_library_arguments(tmp_path):
    gaps = _csv(tmp_path / "nan.csv", "Time [s],P1 [bar],P2 [bar]",
                [f"{i / FS:.9f},{'NaN' if 100 <= i < 150 else 100 + i % 7},{50 + i % 5}\n" for i in range(400)])
    twice = _csv(tmp_path / "two.csv", "Time [s],P1 [bar],P1 filtered [bar],P2 [bar]",
                 [f"{i / FS:.10g},{10 + i},{11 + i},{20 + i}\n" for i in range(20)])
    marked = _csv(tmp_path / "marked.csv", "Time [s],P1 [bar],P2 [bar],Marker [-]",
                  [f"{i / FS:.10g},{10 + i % 3},{20 + i % 5},{i % 2}\n" for i in range(50)])
    cases = [
        (gaps, {"allow_gaps": True}, [],
         "gaps (NaN runs; pipeline.ingest.ingest refuses them without allow_gaps=True):",
         "gaps (NaN runs; drillproc ingest refuses them without --allow-gaps):"),
        (twice, {"ambiguous": "keep"}, [],
         "choose one with pipeline.ingest.ingest channel_map={'P1': '<source name>'}",
         "choose one with drillproc ingest --channel P1=<source name>"),
        (marked, {"drop": ["Marker"]}, ["--drop", "Marker"],
         "left out: 'Marker [-]' (#3, drop=['Marker'])", "left out: 'Marker [-]' (#3, --drop 'Marker')"),
    ]
    for path, options, cli_args, library_says, cli_says in cases:
        text = pipeline.read(path, **options).describe()
        assert library_says in text, text
        assert not CLI_WORDS.search(text), text
        result = run("info", path, *cli_args)
        assert result.exit_code == 0, result.output
        assert cli_says in result.output
        # the rest of the summary is the same text
        assert text.replace(library_says, cli_says).splitlines()[1:] == result.output.rstrip("\n").splitlines()[1:]


def test_a_recording_in_memory_says_what_it_was_read_from():
    rec = pipeline.Recording({"P1": [1.0, 2.0], "P2": [3.0, 4.0]}, FS)
    assert rec.describe().startswith("format:      in memory\n")
    assert rec.describe(format="testlab-text").startswith("format:      testlab-text\n")
