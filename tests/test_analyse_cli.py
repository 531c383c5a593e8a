"""drillproc analyse on the command line: outputs, --force, --params, error wording."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

import pipeline
from pipeline.analysis.synthetic import constructed_recording
from pipeline.analysis.velocity import PistonModel
from pipeline.cli import main
from pipeline.recording import ChannelInfo, Recording


@pytest.fixture(scope="module")
def rec_path(tmp_path_factory):
    model = PistonModel.from_params(pipeline.load_params())
    cr = constructed_recording(model, n_cycles=6, seed=3, start_fraction=0.3, end_fraction=0.3, noise_pa=2e5)
    path = tmp_path_factory.mktemp("cli") / "rec.h5"
    cr.recording.write(path)
    return path


def test_analyse_writes_outputs_and_refuses_existing(rec_path, tmp_path):
    out = tmp_path / "res"
    r = CliRunner().invoke(main, ["analyse", str(rec_path), "-o", str(out), "--no-sensitivity"])
    assert r.exit_code == 0, r.output
    assert "SYNTHETIC" in r.output and "impact velocity" in r.output
    s = json.loads((out / "summary.json").read_text())
    assert s["history"][-1]["options"]["recording"] == str(rec_path)
    r = CliRunner().invoke(main, ["analyse", str(rec_path), "-o", str(out)])
    assert r.exit_code == 2 and "already exists" in r.output and "--force" in r.output
    r = CliRunner().invoke(main, ["analyse", str(rec_path), "-o", str(out), "--force", "--no-figures",
                                  "--no-sensitivity", "--set", "m_p=8.5"])
    assert r.exit_code == 0, r.output
    s2 = json.loads((out / "summary.json").read_text())
    assert s2["parameters"]["m_p"] == 8.5
    assert s2["impact_velocity_m_s"]["mean"] < s["impact_velocity_m_s"]["mean"]


def test_params_file(rec_path, tmp_path):
    toml = tmp_path / "drill.toml"
    toml.write_text("[piston]\nm_p = 7.0\n")
    out = tmp_path / "res"
    r = CliRunner().invoke(main, ["analyse", str(rec_path), "-o", str(out), "--params", str(toml),
                                  "--no-figures", "--no-sensitivity"])
    assert r.exit_code == 0, r.output
    s = json.loads((out / "summary.json").read_text())
    assert s["parameters"]["m_p"] == 7.0 and str(toml) in s["parameter_sources"]


def test_missing_p2_message(tmp_path):
    path = tmp_path / "nop2.h5"
    Recording({"P1": np.zeros(100), "P3": np.zeros(100)}, 1000.0,
              [ChannelInfo("P1", "Pa"), ChannelInfo("P3", "Pa")]).write(path)
    out = tmp_path / "res"
    r = CliRunner().invoke(main, ["analyse", str(path), "-o", str(out)])
    assert r.exit_code == 2
    assert "P2 missing; channels present: P1, P3" in r.output and "Traceback" not in r.output
    assert f"{path}: required channel P2 missing" in r.output          # the file is named (audit)
    assert not out.exists()


def test_no_strike_writes_nothing(tmp_path):
    path = tmp_path / "flat.h5"
    rng = np.random.default_rng(1)
    Recording({"P1": rng.normal(5e6, 1e5, 50000), "P2": rng.normal(2e6, 1e5, 50000)}, 204800.0).write(path)
    out = tmp_path / "res"
    r = CliRunner().invoke(main, ["analyse", str(path), "-o", str(out)])
    assert r.exit_code == 2
    assert "No strike found in channel P2" in r.output and "No results were written" in r.output
    assert not out.exists() and not any(p.name.startswith(".res") for p in tmp_path.iterdir())


@pytest.mark.parametrize("command", ["analyse", "info"])
def test_advice_naming_an_ingest_option_says_to_ingest_first(tmp_path, command):
    """analyse and info on a raw export passed on the reader's "Give it with --unit P1=bar", which they then
    refused as "No such option '--unit'" (session 19's ingest review)."""
    p = tmp_path / "raw.csv"
    p.write_text("Time [s],P1,P2\n" + "".join(f"{i / 1000:.6f},{100 + i % 7},{50 + i % 5}\n" for i in range(300)))
    args = [command, str(p)] + (["-o", str(tmp_path / "an")] if command == "analyse" else [])
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 2 and len(r.output.strip().splitlines()) == 1, r.output
    assert "--unit P1=bar" in r.output
    assert (f"(--unit is an option of drillproc ingest: 'drillproc ingest {p} ... -o REC.h5' first, then "
            f"'drillproc {command} REC.h5'.)") in r.output
