"""scripts/whatif_audit.py: the closed-loop audit's rows are what they claim (its runs are not in the suite)."""

import math
import types

import numpy as np

from pipeline.recording import Recording

def test_compare_counts_offsets_missed_and_spurious(audit):
    truth = np.array([100, 1100, 2100, 3100, 4100, 5095])
    # 2100 missed, 5095 missed within 0.5 ms of the end (n = 5100 samples at 204.8 kHz), 2600 spurious
    found = np.array([102, 1099, 2600, 3100, 4104])
    c = audit.compare(truth, found, 5100, 204800.0)
    assert c["n_true"] == 6 and c["n_found"] == 5
    assert c["max_abs_offset"] == 500 and c["median_abs_offset"] == 2.0
    assert (c["missed"], c["missed_at_edge"], c["spurious"]) == (1, 1, 1)


def test_sample_is_deterministic_and_in_range(audit):
    a, b = audit.sample(8, seed=3), audit.sample(8, seed=3)
    assert a == b and a != audit.sample(8, seed=4)
    for p in a:
        assert p["d_1"] == p["d_2"] and 14e-3 <= p["d_1"] <= 22e-3
        assert 5e-3 <= p["x_4"] <= 26e-3 and 2e8 <= p["K_rock"] <= 1e9 and 14e6 <= p["P_in"] <= 23e6


def test_default_point_is_ok_and_shifted_truth_is_silent(audit):
    """The shipped parameters (no override) close the loop within a sample; the same analysis judged
    against a truth moved by 10 samples is off without a warning: ``silent``."""
    rows = audit.audit_point((0, {}, (0.0, 2e5), 0.3, 1))
    assert [r["noise_pa"] for r in rows] == [0.0, 2e5]
    for r in rows:
        assert r["sim_success"] and r["sim_duration_s"] == 0.3 and abs(r["spool_at_strike"]) < 0.01
        assert r["analysis_success"] and r["analysis_error"] == ""
        assert r["n_true"] == r["n_found"] >= 6 and r["missed"] == r["spurious"] == 0
        assert r["max_abs_offset"] <= 3 and r["median_abs_offset"] <= r["max_abs_offset"]
        assert abs(r["velocity_error"]) < 1e-3
        assert math.isclose(r["v_found_m_s"], r["v_sim_m_s"] * (1 + r["velocity_error"]), rel_tol=1e-12)
        assert r["warned"] is False and r["warnings"] == "" and r["verdict"] == "ok"

    from pipeline.sim.simulate import simulate

    sim = simulate(duration=0.3)
    src = sim.recording
    moved = Recording({n: src[n] for n in ("P1", "P2", "P3", "P4")}, src.fs, synthetic=True,
                      events={"strikes": src.events["strikes"] + 10})
    fake = types.SimpleNamespace(params=sim.params, recording=moved, summary=sim.summary, cycles_frame=sim.cycles_frame)
    row = audit._analyse_one(fake, moved, 0.0)
    assert row["max_abs_offset"] >= 9 and not row["warned"] and row["verdict"] == "silent"


def test_decimated_point_is_judged_at_the_new_rate(audit):
    """``--decimate 4``: the shipped point analysed at 51.2 kHz, its truth taken to the new rate (the
    first sample at or after each impact), is timed within the audit's 3 samples there; the recording
    handed to the analysis is the resampled one, at a quarter of the samples."""
    from pipeline.sim.simulate import simulate

    sim = simulate(duration=0.3)
    low = audit.decimated(sim.recording, 4)
    assert low.fs == sim.recording.fs / 4 and low.n_samples == -(-sim.recording.n_samples // 4)
    assert audit.decimated(sim.recording, 1) is sim.recording
    rows = audit.audit_point((0, {}, (0.0,), 0.3, 1, 4))
    r = rows[0]
    # analyse notes the rate below the audited 102.4 kHz; that note alone does not make the row warned
    assert "below the 102.4 kHz" in r["warnings"] and r["warned"] is False and r["verdict"] == "ok"
    assert r["analysis_success"] and r["n_true"] == r["n_found"] >= 6
    assert r["missed"] == r["spurious"] == 0 and r["max_abs_offset"] <= 3
    # the same analysis judged against the 204.8 kHz truth would be thousands of samples off
    fake = types.SimpleNamespace(params=sim.params, recording=sim.recording, summary=sim.summary,
                                 cycles_frame=sim.cycles_frame)
    wrong = audit._analyse_one(fake, low, 0.0)
    assert wrong["spurious"] > 0 or wrong["max_abs_offset"] > 100


def test_visible_mean_leaves_out_a_cycle_cut_off_by_an_edge_miss(audit):
    """The simulator's mean is taken over the true cycles whose two strikes were found: the summary's
    mean when every strike is found; without the last cycle when its closing strike (at an edge) is
    missed; the summary's mean again when the cycle table does not line up with the true strikes."""
    import pandas as pd

    fs = 204800.0
    truth = np.array([100, 1100, 2100, 3100])
    frame = pd.DataFrame({"end_time_s": (truth[1:] - 0.4) / fs, "impact_velocity_m_s": [10.0, 11.0, 12.0]})
    sim = types.SimpleNamespace(summary={"impact_velocity_m_s": {"mean": 11.0}}, cycles_frame=lambda: frame)
    assert audit._visible_mean(sim, truth, np.array([101, 1099, 2100, 3102]), fs) == 11.0
    assert audit._visible_mean(sim, truth, np.array([101, 1099, 2100]), fs) == 10.5
    assert audit._visible_mean(sim, truth, np.array([1099, 2100, 3100]), fs) == 11.5
    shifted = frame.assign(end_time_s=frame["end_time_s"] + 5 / fs)
    off = types.SimpleNamespace(summary=sim.summary, cycles_frame=lambda: shifted)
    assert audit._visible_mean(off, truth, np.array([101, 1099, 2100]), fs) == 11.0
