"""drillproc simulate / sweep on the command line."""

import csv
import json

import pytest
from click.testing import CliRunner

from pipeline import read
from pipeline._output import SYNTHETIC_CSV_LINE
from pipeline.cli import main
from terminal_signals import as_from_a_terminal


def test_simulate_writes_recording_and_summary(tmp_path):
    out = tmp_path / "run"
    r = CliRunner().invoke(main, ["simulate", "--duration", "0.25", "--set", "delta=1.1e-4", "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert (out / "simulation.h5").exists() and (out / "summary.json").exists()
    s = json.loads((out / "summary.json").read_text())
    assert s["kind"] == "simulation" and s["parameters"]["delta"] == 1.1e-4
    for key in ("valve_impact_velocity_m_s", "valve_reversal_time_ms", "p2_peak_braking_pa", "transient_discarded_s"):
        assert key in s
    assert "front_ms_per_cycle" in s["cavitation"] and "rear_ms_per_cycle" in s["cavitation"]
    from pipeline.recording import file_sha256

    assert s["source"]["sha256"] == file_sha256(out / "simulation.h5")     # was null: the report said "(none)"
    with read(out / "simulation.h5") as rec:
        assert rec.synthetic and "strikes" in rec.events and rec.fs == 204800.0
        strike_times = rec.events["strikes"] / rec.fs
    # cycles.csv: the steady cycles, named like analyse's, times on the recording's clock
    import numpy as np
    import pandas as pd

    assert (out / "cycles.csv").read_text().splitlines()[0] == SYNTHETIC_CSV_LINE
    cycles = pd.read_csv(out / "cycles.csv", comment="#")
    assert len(cycles) == s["n_cycles"]
    # 9 significant digits, as analyse's cycles.csv
    assert np.mean(cycles["impact_velocity_m_s"]) == pytest.approx(s["impact_velocity_m_s"]["mean"], rel=1e-8)
    assert all(len(c.lstrip("-").replace(".", "").lstrip("0").split("e")[0]) <= 9
               for c in (out / "cycles.csv").read_text().splitlines()[2].split(","))
    np.testing.assert_allclose(cycles["impact_power_w"], cycles["impact_energy_j"] / cycles["period_s"])
    # every cycle starts and ends on a strike of the recording (to one sample)
    for t in np.concatenate([cycles["start_time_s"], cycles["end_time_s"]]):
        assert np.min(np.abs(strike_times - t)) <= 1.0 / 204800.0
    # existing output refused without --force, accepted with it
    r = CliRunner().invoke(main, ["simulate", "--duration", "0.25", "-o", str(out)])
    assert r.exit_code != 0 and "already exists" in r.output and "--force" in r.output
    r = CliRunner().invoke(main, ["simulate", "--duration", "0.25", "-o", str(out), "--force"])
    assert r.exit_code == 0, r.output


def test_unknown_parameter_is_a_one_line_error(tmp_path):
    r = CliRunner().invoke(main, ["simulate", "--set", "deltaa=1e-4", "-o", str(tmp_path / "x")])
    assert r.exit_code == 2
    lines = [line for line in r.output.splitlines() if line.strip()]
    assert len(lines) == 1 and "Unknown parameter 'deltaa'" in lines[0] and "Traceback" not in r.output
    r = CliRunner().invoke(main, ["simulate", "--set", "delta=abc", "-o", str(tmp_path / "x")])
    assert r.exit_code == 2 and "delta" in r.output
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("args, said", [
    (["--set", "d_1+d_2=0.017"], "'d_1+d_2' in --set: names joined with + vary together in drillproc sweep only; "
                                 "give each its own value (--set d_1=... --set d_2=...)."),
    (["--set", "δ=1e-4"], "'δ' in --set. Did you mean delta? (Every name is in the shipped parameter file"),
])
def test_a_joined_key_or_a_symbol_in_simulate_is_explained(tmp_path, args, said):
    """'simulate --set d_1+d_2=0.017' suggested 'd_2 or d_1', 'δ' (the README's symbol) nothing, and
    every hint came with ~90 names (session 20's simulation review)."""
    r = CliRunner().invoke(main, ["simulate", *args, "-o", str(tmp_path / "x")])
    lines = [line for line in r.output.splitlines() if line.strip()]
    assert r.exit_code == 2 and len(lines) == 1 and said in lines[0], r.output
    assert "Known parameters:" not in lines[0]


def test_a_parameter_file_typo_is_named_by_its_line(tmp_path):
    toml = tmp_path / "drill.toml"
    toml.write_text("[piston]\nm_p = 7.93\n\n'm_pp' = 8\n", encoding="utf-8")
    r = CliRunner().invoke(main, ["simulate", "--params", str(toml), "-o", str(tmp_path / "x")])
    assert r.exit_code == 2 and "unknown parameter 'm_pp' in [piston] (line 4). Did you mean m_p?" in r.output


@pytest.mark.parametrize("sets", [["d_1+d_2=0.017,0.018", "d_1=0.02"], ["delta=8e-5", "delta=1e-4"]])
def test_sweep_refuses_a_parameter_varied_twice(tmp_path, sets):
    args = ["sweep", "--duration", "0.1", "-o", str(tmp_path / "x")]
    for text in sets:
        args += ["--set", text]
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 2 and "Traceback" not in r.output
    lines = [line for line in r.output.splitlines() if line.strip()]
    assert len(lines) == 1 and "varied twice" in lines[0] and sets[0] in lines[0] and sets[1] in lines[0]
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("args, name", [
    (["simulate", "--duration", "0.3", "--set", "duration=0.5"], "duration"),
    (["simulate", "--rtol", "4e-5", "--set", "rtol=1e-5"], "rtol"),
    (["simulate", "--method", "rodas3", "--set", "method=rodas4"], "method"),
    (["sweep", "--duration", "0.3", "--set", "duration=0.3,0.4"], "duration"),
    (["sweep", "--duration", "0.3", "--set", "delta+duration=1e-4,1.2e-4"], "duration"),
])
def test_a_run_setting_given_twice_is_refused(tmp_path, args, name):
    """'sweep --duration 0.3 --set duration=0.3,0.4' ran both rows for 0.3 s and labelled the second 0.4;
    'simulate --duration 0.3 --set duration=0.5' ran 0.3 s (session 20's simulation review)."""
    r = CliRunner().invoke(main, args + ["-o", str(tmp_path / "x")])
    lines = [line for line in r.output.splitlines() if line.strip()]
    assert r.exit_code == 2 and len(lines) == 1, r.output
    assert f"{name} is given twice, by --{name} and by --set {name}=..." in lines[0]
    assert ("--set alone" in lines[0]) == (args[0] == "sweep")
    assert not (tmp_path / "x").exists()


def test_a_run_setting_given_twice_is_refused_by_the_library():
    from pipeline.errors import ArgumentError
    from pipeline.sim import simulate, sweep

    with pytest.raises(ArgumentError, match=r"duration is given twice, as the duration argument \(0\.3\)"):
        simulate(duration=0.3, overrides={"duration": 0.5})
    with pytest.raises(ArgumentError, match=r"duration is given twice"):
        sweep({"d_1+duration": [0.017, 0.018]}, None, 0.3)


def test_method_names_are_read_in_any_case():
    from pipeline import load_params
    from pipeline.sim import simulate
    from pipeline.sim.simulate import coerce_value

    a = simulate(duration=0.3, method="lsoda")
    assert a.success and a.summary["parameters"]["method"] == "LSODA"
    # as --set too ('--set method=lsoda' was refused by the schema: session 20's verification review)
    assert coerce_value(load_params(), "method", "lsoda") == "LSODA"
    assert coerce_value(load_params(), "method", "RODAS3") == "rodas3"


def test_a_name_in_the_wrong_case_is_suggested_first(tmp_path):
    r = CliRunner().invoke(main, ["simulate", "--set", "M_p=9", "-o", str(tmp_path / "x")])
    assert r.exit_code == 2 and "Did you mean m_p or s_p?" in r.output, r.output


def test_sweep_with_joined_keys_writes_csv(tmp_path):
    out = tmp_path / "sweep"
    r = CliRunner().invoke(main, ["sweep", "--set", "d_1+d_2=0.017,0.019", "--duration", "0.25", "-o", str(out)])
    assert r.exit_code == 0, r.output
    with open(out / "sweep.csv", newline="") as fh:
        assert fh.readline().rstrip("\n") == SYNTHETIC_CSV_LINE
        # the varied parameters' columns are named as --set names them; their units are in the preamble
        assert fh.readline().rstrip("\n") == "# varied parameters, SI: d_1 [m], d_2 [m]"
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["d_1", "d_2", "impact_velocity_m_s", "impact_energy_j", "impact_frequency_hz",
                             "valve_impact_velocity_m_s", "valve_reversal_time_ms", "p2_peak_mpa",
                             "front_cavitation_ms_per_cycle", "rear_cavitation_ms_per_cycle",
                             "rear_cavitation_return_ms_per_cycle", "p2_fluctuation_braking_mpa", "run_status"]
    for r_ in rows:   # the return-acceleration part is a part of the cycle's rear cavitation
        assert 0 <= float(r_["rear_cavitation_return_ms_per_cycle"]) <= float(r_["rear_cavitation_ms_per_cycle"])
        assert float(r_["p2_fluctuation_braking_mpa"]) > 0
    assert [(r_["d_1"], r_["d_2"]) for r_ in rows] == [("0.017", "0.017"), ("0.019", "0.019")]
    assert all(35 < float(r_["impact_frequency_hz"]) < 50 for r_ in rows)
    assert (out / "sweep_velocities.png").exists() and (out / "sweep_pressures.png").exists()
    assert "d_1=0.017 m, d_2=0.017 m: v " in r.output       # labels (and legends) name the SI unit
    # each run's summary is kept, so the sweep can be tabulated with its intervals (session 18's review:
    # a sweep kept no per-run record, and drillproc collect refused it)
    runs = sorted((out / "runs").iterdir())
    assert [d.name for d in runs] == ["run_01", "run_02"]
    from pipeline.campaign import collect

    table = collect(runs)
    assert list(table["kind"]) == ["simulation"] * 2 and table["impact_velocity_ci95_low_m_s"].notna().all()
    for r_, t in zip(rows, table.itertuples()):
        assert float(r_["impact_velocity_m_s"]) == pytest.approx(t.impact_velocity_m_s, rel=1e-5)   # 6 digits
        assert float(r_["impact_frequency_hz"]) == pytest.approx(t.impact_frequency_hz, rel=1e-5)
    assert [json.loads((d / "summary.json").read_text())["parameters"]["d_2"] for d in runs] == [0.017, 0.019]
    r = CliRunner().invoke(main, ["collect", str(out), "-o", str(tmp_path / "t.csv")])
    assert r.exit_code == 2 and f"drillproc collect {out / 'runs'}/*" in r.output, r.output


def test_sweep_where_every_run_fails_writes_nothing(tmp_path):
    out = tmp_path / "w"
    r = CliRunner().invoke(main, ["sweep", "--set", "delta=1e-4", "--duration", "0.05", "-o", str(out)])
    assert r.exit_code == 2 and "Every run of the sweep failed" in r.output and "Nothing was written" in r.output
    assert not out.exists()


def test_sweep_with_a_failed_run_keeps_its_row_and_exits_non_zero(tmp_path):
    out = tmp_path / "w"
    # 1.5 MPa, just above the return back pressure P_out = 1.25 MPa: the piston never strikes (1 MPa, below
    # P_out, is now refused as invalid parameters before any run)
    r = CliRunner().invoke(main, ["sweep", "--set", "P_in=2e7,1.5e6", "--duration", "0.25", "-o", str(out)])
    assert r.exit_code == 1 and "1 of 2 sweep runs failed" in r.output
    with open(out / "sweep.csv", newline="") as fh:
        fh.readline()
        assert fh.readline().rstrip("\n") == "# varied parameters, SI: P_in [Pa]"
        rows = list(csv.DictReader(fh))
    assert rows[0]["run_status"] == "ok" and 40 < float(rows[0]["impact_frequency_hz"]) < 45
    assert rows[1]["run_status"].startswith("failed: The piston never struck") and rows[1]["impact_velocity_m_s"] == "nan"
    assert [d.name for d in (out / "runs").iterdir()] == ["run_01"]      # a failed run has no summary


@pytest.mark.parametrize("workers", ["0", "-3"])
def test_sweep_refuses_fewer_than_one_worker(tmp_path, workers):
    # --workers 0 and -3 were accepted silently (audit)
    out = tmp_path / "sw"
    r = CliRunner().invoke(main, ["sweep", "--set", "delta=1e-4", "--duration", "0.05", "--workers", workers,
                                  "-o", str(out)])
    assert r.exit_code == 2 and "--workers" in r.output and ">=1" in r.output.replace(" ", ""), r.output
    assert not out.exists()


@pytest.mark.parametrize("values, shown", [("1e-4,1e-4", "1e-4"), ("1e-4,0.0001", "1e-4 (as 0.0001)")])
def test_sweep_refuses_a_value_given_twice(tmp_path, values, shown):
    # --set delta=1e-4,1e-4 simulated the same run twice (audit)
    out = tmp_path / "sw"
    r = CliRunner().invoke(main, ["sweep", "--set", f"delta={values}", "--duration", "0.05", "-o", str(out)])
    assert r.exit_code == 2, r.output
    assert f"gives the value {shown} twice" in r.output and len(r.output.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize("text, shown", [("delta=1e-4,,2e-4", "has an empty value"), ("delta=1e-4,2e-4,", "has an empty value"),
                                         ("delta+delta=1e-4,2e-4", "names 'delta' twice in its key")])
def test_sweep_refuses_an_empty_value_or_a_name_twice_in_one_key(tmp_path, text, shown):
    # 'delta=1e-4,,2e-4' ran two of the three values typed without a word; 'delta+delta' said
    # "varied twice (--set X and --set X)"
    out = tmp_path / "sw"
    r = CliRunner().invoke(main, ["sweep", "--set", text, "--duration", "0.05", "-o", str(out)])
    assert r.exit_code == 2, r.output
    lines = r.output.strip().splitlines()
    assert len(lines) == 1 and f"--set '{text}' {shown}" in lines[0], r.output
    assert not out.exists()


def test_sweep_an_empty_name_in_a_joined_key_says_how_to_join(tmp_path):
    # 'd_1++d_2' said only "empty parameter name" (session 26's review of issue #4)
    out = tmp_path / "sw"
    r = CliRunner().invoke(main, ["sweep", "--set", "d_1++d_2=0.017,0.018", "--duration", "0.05", "-o", str(out)])
    assert r.exit_code == 2, r.output
    lines = r.output.strip().splitlines()
    assert len(lines) == 1 and "'d_1++d_2'" in lines[0] and "with a single '+', e.g. d_1+d_2=" in lines[0], r.output
    assert not out.exists()


def test_start_up_cycles_cut_off_the_recording_are_named_by_how_much():
    """A start-up cycle from −11.7 to +11.8 ms was called "before the recording's first sample" (session 18)."""
    from pipeline.sim import simulate

    sim = simulate(duration=0.3)
    rejected = sim.summary["rejected"]
    assert rejected and all(r["start_time_s"] < 0 for r in rejected)
    for r in rejected:
        if r["end_time_s"] <= 0:
            assert r["reason"].endswith("; before the recording's first sample (cut off)"), r
        else:
            assert r["reason"].endswith("; begins before the recording's first sample (cut off there)"), r
    assert any(r["end_time_s"] > 0 for r in rejected)          # the case: the last start-up cycle straddles 0


def _sweep_with_two_workers(out):
    """A two-process sweep of ~90 s runs, once both worker processes exist: (process, worker pids)."""
    import subprocess
    import sys
    import time
    from pathlib import Path

    proc = subprocess.Popen([sys.executable, "-m", "pipeline.cli", "sweep", "--workers", "2", "--duration", "300",
                             "--set", "fs_out=1000", "--set", "delta=1e-4,1.2e-4", "-o", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=as_from_a_terminal)
    workers, deadline = set(), time.monotonic() + 120
    while len(workers) < 2 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
        workers = set()
        for task in Path(f"/proc/{proc.pid}/task").glob("*"):
            with open(task / "children") as fh:
                workers.update(int(c) for c in fh.read().split())
    time.sleep(1.0)                                   # into the runs
    return proc, workers


def _running(pids):
    alive = []
    for pid in pids:
        try:
            with open(f"/proc/{pid}/stat") as fh:
                if fh.read().split()[2] != "Z":
                    alive.append(pid)
        except FileNotFoundError:
            pass
    return alive


def _kill_all(proc, workers):
    import contextlib
    import os
    import signal

    for pid in [proc.pid] * (proc.poll() is None) + _running(workers):
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)


@pytest.mark.parametrize("sig, code", [("SIGTERM", 143), ("SIGINT", 130)])
def test_an_interrupted_sweep_ends_its_workers_at_once(tmp_path, sig, code):
    """Ctrl-C or SIGTERM during a two-process sweep waited for the running simulations to end (14 s for two
    runs of 6 s; session 20's simulation review): the workers are now ended with the sweep. Runs of ~90 s
    each; the sweep is signalled once both workers exist and must be gone, with them, within 30 s."""
    import signal

    out = tmp_path / "sw"
    proc, workers = _sweep_with_two_workers(out)
    try:
        assert len(workers) >= 2, proc.communicate(timeout=5)
        proc.send_signal(getattr(signal, sig))
        _, err = proc.communicate(timeout=30)
        assert proc.returncode == code, err
        assert not out.exists() and not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
        assert not _running(workers)
    finally:                                          # a failed run leaves nothing running
        _kill_all(proc, workers)


def test_a_killed_sweep_worker_is_no_internal_error(tmp_path):
    """kill -9 of a worker (the out-of-memory killer) gave "internal error: BrokenProcessPool ... report it",
    exit 3 (session 20's verification review): one line saying what happened, exit 2, the other worker
    ended, nothing written."""
    import os
    import signal

    out = tmp_path / "sw"
    proc, workers = _sweep_with_two_workers(out)
    try:
        assert len(workers) >= 2, proc.communicate(timeout=5)
        os.kill(min(workers), signal.SIGKILL)
        _, err = proc.communicate(timeout=30)
        lines = err.decode().strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1, err
        assert "A sweep worker process ended without its result (killed from outside" in lines[0]
        assert not out.exists() and not _running(workers)
    finally:
        _kill_all(proc, workers)

def test_a_parameter_file_method_in_any_case_runs_that_method(tmp_path):
    # method = "lsoda" in --params was refused by the schema (session 21); now it runs LSODA, as --method lsoda
    f = tmp_path / "drill.toml"
    f.write_text('[simulation]\nmethod = "lsoda"\n')
    r = CliRunner().invoke(main, ["simulate", "--params", str(f), "--duration", "0.3", "-o", str(tmp_path / "x")])
    assert r.exit_code == 0, r.output
    summary = json.loads((tmp_path / "x" / "summary.json").read_text())
    assert summary["parameters"]["method"] == "LSODA"


def test_a_misspelt_table_is_refused_with_its_line(tmp_path):
    f = tmp_path / "drill.toml"
    f.write_text("[simulation]\nduration = 0.3\n\n[pistn]\nm_p = 8.0\n")
    r = CliRunner().invoke(main, ["simulate", "--params", str(f), "-o", str(tmp_path / "x")])
    assert r.exit_code == 2 and r.output == (f"drillproc: error: Parameter file '{f}': unknown table [pistn] (line 4). "
                                             "Did you mean [piston]? (Every table is in the shipped parameter file, "
                                             "pipeline/data/drill_default.toml.)\n"), r.output
    assert not (tmp_path / "x").exists()


def test_library_errors_name_the_library_arguments_and_the_cli_its_options(tmp_path):
    # pipeline.sim.simulate(overrides=...) said "in --set", an option the caller never gave (session 21); the
    # error carries the command line's wording as cli_message, which drillproc prints unchanged
    from pipeline.errors import ParameterError
    from pipeline.sim import simulate, sweep

    with pytest.raises(ParameterError) as caught:
        simulate(duration=0.3, overrides={"deltaa": 1e-4})
    assert str(caught.value).startswith("Unknown parameter 'deltaa' in overrides. Did you mean delta or zeta?")
    assert caught.value.cli_message.startswith("Unknown parameter 'deltaa' in --set. Did you mean delta or zeta?")
    with pytest.raises(ParameterError, match=r"^overrides: Invalid value for parameter delta: 'abc' is not a number"):
        simulate(duration=0.3, overrides={"delta": "abc"})
    with pytest.raises(ParameterError, match=r"^Unknown parameter 'deltaa' in sets\. Did you mean delta or zeta\?"):
        sweep({"deltaa": [1e-4, 2e-4]}, None, 0.3)
    with pytest.raises(ParameterError, match=r"vary together in pipeline\.sim\.sweep only; give each its own value "
                                             r"\(overrides=\{'d_1': \.\.\., 'd_2': \.\.\.\}\)\.$"):
        simulate(duration=0.3, overrides={"d_1+d_2": 0.017})
    for args, said in ((["--set", "deltaa=1e-4"], "Unknown parameter 'deltaa' in --set. Did you mean delta or zeta?"),
                       (["--set", "delta=abc"], "--set: Invalid value for parameter delta: 'abc' is not a number")):
        r = CliRunner().invoke(main, ["simulate", *args, "-o", str(tmp_path / "x")])
        assert r.exit_code == 2 and r.output.startswith(f"drillproc: error: {said}"), r.output
    r = CliRunner().invoke(main, ["sweep", "--set", "deltaa=1e-4,2e-4", "-o", str(tmp_path / "x")])
    assert r.exit_code == 2 and "Unknown parameter 'deltaa' in --set." in r.output, r.output
