"""The simulator as a drill designer uses it away from the calibrated point ("what if" questions).

Off-nominal points must close the loop with ``analyse``; a drill that does not work, or works
abnormally, must say so; inconsistent parameters are refused naming the parameter.
"""

import csv
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from pipeline.analysis import analyse
from pipeline.cli import main
from pipeline.errors import DrillprocWarning, ParameterError
from pipeline.params import load_params
from pipeline.recording import Recording
from pipeline.sim import cycles
from pipeline.sim.simulate import simulate

M_P = load_params().m_p
SAMPLE = Path(__file__).resolve().parents[1] / "sample_data" / "field_test_synthetic.h5"


# --- closed loop at off-nominal points -----------------------------------------------------------

@pytest.mark.parametrize("overrides", [{"P_in": 15e6}, {"P_in": 23e6}, {"m_p": 0.8 * M_P}, {"m_p": 1.2 * M_P}],
                         ids=["P_in=15MPa", "P_in=23MPa", "m_p*0.8", "m_p*1.2"])
def test_closed_loop_at_off_nominal_points(overrides):
    """analyse of the simulator's own output, given the same parameters, recovers its truth. Measured:
    impact velocity -0.17 / -0.09 / -0.22 / -0.16e-3, frequency within 1e-5, every strike within 1 sample."""
    sim = simulate(duration=0.5, overrides=overrides)
    assert sim.success, sim.message
    res = analyse(sim.recording, sim.params, sensitivity=False)
    truth = sim.recording.events["strikes"]
    assert res.summary["n_strikes"] == truth.size
    assert np.max(np.abs(res.strikes - truth)) <= 2
    s, a = sim.summary, res.summary
    assert a["n_cycles"] == s["n_cycles"]
    assert a["impact_velocity_m_s"]["mean"] == pytest.approx(s["impact_velocity_m_s"]["mean"], rel=1e-3)
    assert a["impact_energy_j"]["mean"] == pytest.approx(s["impact_energy_j"]["mean"], rel=2e-3)
    assert a["impact_frequency_hz"] == pytest.approx(s["impact_frequency_hz"], rel=1e-4)
    # the simulation's own figures are consistent: E = m v^2 / 2 per cycle, P = E f
    frame = sim.cycles_frame()
    np.testing.assert_allclose(frame.impact_energy_j, 0.5 * sim.params.m_p * frame.impact_velocity_m_s ** 2, rtol=1e-12)
    assert s["impact_power_w"] == pytest.approx(s["impact_energy_j"]["mean"] * s["impact_frequency_hz"], rel=1e-12)
    assert s["impact_frequency_hz"] == pytest.approx(1.0 / frame.period_s.mean(), rel=1e-12)


def _noisy(src, noise_pa, seed):
    rng = np.random.default_rng(seed)
    return Recording({n: src[n] + rng.normal(0.0, noise_pa, src.n_samples) for n in ("P1", "P2", "P3", "P4")},
                     src.fs, synthetic=True)


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_closed_loop_when_the_front_chamber_empties_at_the_strike(noise_pa):
    """Supply 8 MPa, below the 8.5 MPa precharge: P1 sits near the return pressure before the strike and
    falls to the floor within 4 samples of it. The parameter-free hinge statistic cancelled that kink
    against the floor's and took the crest of a P1 spike 0.78 ms later: every strike ~160 samples late,
    impact velocity -3.8 % (also with 0.2 MPa noise). On the round-6 model this noise draw had a strike 15
    samples early and one 4 early (+6.0e-4), rightly warned of as "barely stands out of the noise" and by their
    timing σ: a long slope window's trough placed on a noise kink 13 samples before the drop. The knees within
    each trough's windows are now judged for the cut-off: within 1 / 2 samples, +9e-5 / +2.0e-4, no warning."""
    with pytest.warns(DrillprocWarning, match="accumulator takes no oil"):
        sim = simulate(duration=0.5, overrides={"P_in": 8e6})
    rec = sim.recording if noise_pa == 0 else _noisy(sim.recording, noise_pa, 1)
    with pytest.warns(DrillprocWarning, match=r"within 10 % above the accumulator precharge P_h0 = 8\.5 MPa"):
        res = analyse(rec, sim.params, sensitivity=False)
    truth = sim.recording.events["strikes"]
    assert res.summary["n_strikes"] == truth.size
    assert np.max(np.abs(res.strikes - truth)) <= (1 if noise_pa == 0 else 3)
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(sim.summary["impact_velocity_m_s"]["mean"],
                                                                       rel=1e-3)


@pytest.fixture(scope="module")
def supply_8mpa():
    with pytest.warns(DrillprocWarning, match="accumulator takes no oil"):
        return simulate(duration=0.5, overrides={"P_in": 8e6})


@pytest.mark.parametrize("seed", range(8))
def test_a_kink_cut_off_by_the_floor_wins_over_a_sharper_crest(supply_8mpa, seed):
    """P_in 8 MPa with 0.2 MPa noise, eight noise draws: the crest of the P1 spike 0.78 ms after the strike
    out-sharpened the kink cut off by the floor on 6-8 of 12 strikes, and the third pass took their delay for
    the recording's (163-165 samples late, impact velocity -1.7 to -2.6 %, silently); a significant trough cut
    off by the floor is taken since. On the round-6 model draws 1 and 5 still had a strike 15 / 8 samples early
    (a long slope window's trough placed on a noise kink before the drop, which the knees within its windows
    now find): warned of, as was draw 3 with all strikes within 3 samples. Then every strike of every draw was
    within 3 samples, +0.8e-4 to +5.3e-4 (-1.0e-4 on draw 6). With the piston held by seal friction at
    start-up (session 12, which moves the run slightly) draw 0 has one strike 5 samples early, the others
    within 3; the draws' means +1.4e-4 to +5.7e-4 (-0.7e-4 on draw 6). The property: a timing warning if and
    only if a strike is more than 5 samples off."""
    import warnings

    sim = supply_8mpa
    rec = _noisy(sim.recording, 2e5, seed)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = analyse(rec, sim.params, sensitivity=False)
    truth = sim.recording.events["strikes"]
    assert res.summary["n_strikes"] == truth.size
    off = np.abs(res.strikes - truth)
    timing = [str(w.message) for w in caught if issubclass(w.category, DrillprocWarning)
              and ("timing σ" in str(w.message) or "barely stands out" in str(w.message))]
    assert bool(timing) == bool(np.max(off) > 5), (off.tolist(), timing)
    assert np.max(off) <= 5 and np.sum(off > 3) <= 1
    # besides the supply near the precharge (a regime in which the detector is less sure), nothing
    regime = [str(w.message) for w in caught if "accumulator precharge" in str(w.message)]
    assert len(regime) == 1
    assert not [w for w in caught if issubclass(w.category, DrillprocWarning) and str(w.message) not in timing + regime]
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(sim.summary["impact_velocity_m_s"]["mean"],
                                                                       rel=1e-3)


def test_a_supply_near_or_below_the_precharge_is_warned_of(supply_8mpa):
    """P_in 8 MPa (supply level 8.5 MPa, the precharge's) with 0.3 MPa of noise: most strikes ~165 samples
    late, impact velocity -0.3 to -2.3 % over 8 noise draws, without a word. The detector cannot tell there
    (the strike's 1.5 MPa P1 drop is not significant in any slope window), so the regime is named."""
    sim = supply_8mpa
    with pytest.warns(DrillprocWarning, match=r"within 10 % above the accumulator precharge") as w:
        res = analyse(_noisy(sim.recording, 3e5, 1), sim.params, sensitivity=False)
    assert any("accumulator precharge" in t for t in res.summary["warnings"])
    assert "overrides={'P_h0': <Pa>}" in str([x.message for x in w])
    assert any("--set P_h0=" in t for t in res.summary["warnings"])     # (the CLI's words there)
    # at 10 MPa (level 10.4 MPa, 1.23 x the precharge) the detector is sure: no warning
    ok = simulate(duration=0.3, overrides={"P_in": 10e6})
    analyse(ok.recording, ok.params, sensitivity=False)         # warnings are errors in this suite
    # the same recording read with a drill whose precharge is 12 MPa: warned of, below it
    with pytest.warns(DrillprocWarning, match=r"below the accumulator precharge P_h0 = 12 MPa"):
        analyse(ok.recording, ok.params.replace(P_h0=12e6), sensitivity=False)


@pytest.mark.parametrize("supply", [7e6, 7.5e6])
def test_a_rebound_spike_weaker_than_the_next_rise(supply):
    """P_in 7-7.5 MPa (below the precharge): a 6.6 MPa rebound spike back at the floor 0.72 ms after the
    strike, then a higher rise that won the spike search and, its onset not at the floor, timed every
    strike 156-165 samples late (impact velocity -0.33 / -0.53 %). The floor interval before a hump that
    precedes the onset is searched for P1's kink cut off by the floor: -3e-6 / +3.7e-5, within a sample."""
    with pytest.warns(DrillprocWarning, match="accumulator takes no oil"):
        sim = simulate(duration=0.5, overrides={"P_in": supply})
    with pytest.warns(DrillprocWarning, match=r"below the accumulator precharge P_h0 = 8\.5 MPa"):
        res = analyse(sim.recording, sim.params, sensitivity=False)
    truth = sim.recording.events["strikes"]
    assert res.summary["n_strikes"] == truth.size
    assert np.max(np.abs(res.strikes - truth)) <= 2
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(sim.summary["impact_velocity_m_s"]["mean"],
                                                                       rel=1e-3)


LATE_SWITCH = {"P_in": 16.21e6, "Q_in": 2.032e-3, "m_p": 7.015, "K_rock": 7.622e8, "delta": 5.627e-5, "d_1": 0.01928,
               "d_2": 0.01928, "P_out": 2.564e6, "P_h0": 5.316e6, "V_H0": 4.376e-4, "s_v": 4.633e-3}


def test_closed_loop_with_the_rear_chamber_on_supply_at_the_strike():
    """A late spool switch (P_out 2.6 MPa, delta 0.056 mm; a random what-if point): braking peaks of 48 MPa on
    a 16 MPa supply lifted the middle of P2's 5-95 % range above the supply, the braking peak passed as a
    rebound spike and, more prominent, was taken for every strike: 7.9 ms late, impact velocity -62 %."""
    sim = simulate(duration=0.5, overrides=LATE_SWITCH)
    assert sim.success, sim.message
    res = analyse(sim.recording, sim.params, sensitivity=False)
    truth = sim.recording.events["strikes"]
    assert res.summary["n_strikes"] == truth.size
    assert np.max(np.abs(res.strikes - truth)) <= 2
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(sim.summary["impact_velocity_m_s"]["mean"],
                                                                       rel=1e-3)


@pytest.fixture(scope="module")
def braking_at_twice_the_supply():
    """delta 0.051 mm, P_out 2.5 MPa: the rear chamber brakes the return stroke at up to 46 MPa on a 16.2 MPa
    supply, and the median of P2 above the middle of its 5-95 % range is 31.5 MPa, twice P1's."""
    with pytest.warns(DrillprocWarning, match="spool never travels from one end stop to the other"):
        sim = simulate(duration=0.5, overrides={**LATE_SWITCH, "delta": 5.1e-5, "P_out": 2.5e6})
    assert sim.success, sim.message
    return sim


def test_braking_at_twice_the_supply_is_not_a_unit_error(braking_at_twice_the_supply):
    """analyse refused this as "P2 (31.5 MPa) is 2.08x that of P1 (15.1 MPa) ... probably in the wrong unit";
    the high level is now the median above P2's two-state split where that is lower (16.2 MPa, the supply). Its rebound
    spike runs on into the braking peak, whose dip below 40 % of the whole height then put the strikes 35
    samples early (+0.30 %); the 40 % mark is taken on the rise itself: +3.6e-5."""
    from pipeline.analysis.metrics import high_level

    sim = braking_at_twice_the_supply
    rec = sim.recording
    assert high_level(rec["P2"]) == pytest.approx(sim.params.P_in, rel=0.1)
    assert np.percentile(rec["P2"], 99) > 2.5 * sim.params.P_in           # the braking peaks are there
    res = analyse(rec, sim.params, sensitivity=False)
    truth = rec.events["strikes"]
    assert res.summary["n_strikes"] == truth.size
    assert np.max(np.abs(res.strikes - truth)) <= 2
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(sim.summary["impact_velocity_m_s"]["mean"],
                                                                       rel=1e-3)


@pytest.mark.parametrize("channel, factor", [("P2", 1e3), ("P2", 1e6), ("P2", 0.1), ("P2", 1 / 6.89476),
                                             ("P2", 6894.76), ("P1", 10.0), ("P1", 1 / 6.89476)])
def test_a_unit_error_beside_braking_peaks_is_still_refused(braking_at_twice_the_supply, channel, factor):
    """kPa labelled psi (1/6.89) on the braking P2 would give a ratio of 3.3 against the old high level's
    2.08 x 1/6.89: a unit check that only widened its limit beyond 2.08 would have passed it."""
    from pipeline.errors import AnalysisError

    sim = braking_at_twice_the_supply
    rec = sim.recording
    chans = {c: rec[c] * (factor if c == channel else 1.0) for c in ("P1", "P2", "P3", "P4")}
    with pytest.raises(AnalysisError, match=rf"the high level of {channel} .* {channel} is probably in the wrong unit"):
        analyse(Recording(chans, rec.fs, synthetic=True), sim.params, sensitivity=False)


def test_closed_loop_when_the_rear_chamber_refills_before_the_strike():
    """P_out 2.9 MPa with a late switch (a random what-if point): the rear chamber's cavity refills 0.35 ms
    before the strike, beyond the 0.3 ms searched past the P2 onset, and a P1 crest 1.7 ms earlier was
    taken for every strike (impact velocity +22 %)."""
    ov = {"P_in": 15.35e6, "Q_in": 1.679e-3, "m_p": 8.467, "K_rock": 3.95e8, "delta": 1.133e-4, "d_1": 0.0185,
          "d_2": 0.0185, "P_out": 2.919e6, "P_h0": 9.465e6, "V_H0": 4.525e-4, "s_v": 4.375e-3}
    sim = simulate(duration=0.5, overrides=ov)
    res = analyse(sim.recording, sim.params, sensitivity=False)
    truth = sim.recording.events["strikes"]
    assert res.summary["n_strikes"] == truth.size and np.max(np.abs(res.strikes - truth)) <= 2
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(sim.summary["impact_velocity_m_s"]["mean"],
                                                                       rel=1e-3)


REFILLED_EARLY = {"P_in": 14e6, "Q_in": 1.679e-3, "m_p": 8.467, "K_rock": 2.5e8, "delta": 1.133e-4, "d_1": 0.0185,
                  "d_2": 0.0185, "P_out": 2.7e6, "P_h0": 9.465e6, "V_H0": 4.525e-4, "s_v": 4.375e-3}


@pytest.mark.parametrize("overrides, noise_pa", [(REFILLED_EARLY, 0.0), (REFILLED_EARLY, 4e5),
                                                ({**REFILLED_EARLY, "K_rock": 3.95e8, "P_out": 2.9e6}, 0.0)],
                         ids=["P_out=2.7MPa", "P_out=2.7MPa,0.4MPa-noise", "P_out=2.9MPa,P_in=14MPa"])
def test_closed_loop_when_the_refill_hump_outranks_the_rebound_spike(overrides, noise_pa):
    """P_out 2.7 MPa, late switch: the rear cavity refills 0.66 ms before the strike, and the refill's
    water-hammer hump (9.5 MPa, back at the floor at the strike) outranked the rebound spike after it; the
    strike lay beyond the 0.45 ms searched past the hump's onset and a P1 crest 1.96 ms early was taken
    (every strike 402 samples early, impact velocity +23.6 %, silently; 380 samples, +22.2 % at 2.9 MPa).
    P1 is now also searched past P2's second rise. On the round-6 model at 2.7 MPa the hump falls back to the
    floor 12 samples before the strike and the rebound spike, now the higher, rises 9 samples after it: P2 sat
    at the floor for ~0.1 ms, less than the 0.3 ms judged, so the P2 onset was kept, and the broken line over
    the fall, the floor and the rise put its knee inside the floor: every strike 4-6 samples early, +0.27 %
    (7 samples, +0.24 % with 0.4 MPa noise). A short floor stretch at the onset counts now: within 1 / 2
    samples, -0.5e-4 / -1.5e-4; 2.9 MPa (second-rise pass) -1.5e-4, unchanged."""
    sim = simulate(duration=0.5, overrides=overrides)
    assert sim.success, sim.message
    rec = sim.recording if noise_pa == 0 else _noisy(sim.recording, noise_pa, 1)
    if noise_pa:     # P1's own floor reads above -0.09 MPa in this noise (not a timing matter)
        with pytest.warns(DrillprocWarning, match="where the front chamber sits flat at its floor"):
            res = analyse(rec, sim.params, sensitivity=False)
    else:
        res = analyse(rec, sim.params, sensitivity=False)
    truth = sim.recording.events["strikes"]
    assert res.summary["n_strikes"] == truth.size
    assert np.max(np.abs(res.strikes - truth)) <= 2
    assert np.all(res.detection.criterion == "p1_expansion_kink")
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(sim.summary["impact_velocity_m_s"]["mean"],
                                                                       rel=1e-3)


def test_a_suppressed_rebound_spike_is_a_missed_strike_not_a_bump():
    """The simulator's P2 spike of one strike removed: a bump 2.2 ms later was taken for it (two cycles at
    -16 % and -6 % in the means); now the strike is missed and its double cycle rejected, and warned of
    (the strike-to-strike guard)."""
    sim = simulate(duration=0.5)
    rec = sim.recording
    ch = {c: rec[c].copy() for c in ("P1", "P2", "P3", "P4")}
    s = rec.events["strikes"][5]
    ch["P2"][s - 200:s + 400] = np.linspace(ch["P2"][s - 200], ch["P2"][s + 400], 600)
    with pytest.warns(DrillprocWarning, match=r"near-constant period: cycle 4 \(.*\) is 2.00x .*rejected; a strike missed"):
        res = analyse(Recording(ch, rec.fs, synthetic=True), sim.params, sensitivity=False)
    assert np.min(np.abs(res.strikes - s)) > 4000
    assert any("2.00x the median period" in r["reason"] for r in res.summary["rejected"])
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(sim.summary["impact_velocity_m_s"]["mean"],
                                                                       rel=1e-3)


def test_analysing_a_simulation_with_other_piston_parameters_warns():
    """simulate --set m_p=9.516 analysed with the default 7.93 kg gave +19.6 % impact velocity, silently."""
    sim = simulate(duration=0.3, overrides={"m_p": 1.2 * M_P})
    assert sim.success, sim.message
    with pytest.warns(DrillprocWarning, match=r"simulated with m_p = 9\.516 \(analysed with 7\.93\).*"
                                              r"overrides=\{'m_p': 9\.516\}"):
        res = analyse(sim.recording, load_params(), sensitivity=False)
    assert any("m_p = 9.516" in w for w in res.summary["warnings"])
    assert res.summary["impact_velocity_m_s"]["mean"] > 1.1 * sim.summary["impact_velocity_m_s"]["mean"]
    # with the simulation's parameters: no warning (warnings are errors in this suite)
    analyse(sim.recording, sim.params, sensitivity=False)


# --- steady state ---------------------------------------------------------------------------------

def test_steady_start_refuses_cycles_still_drifting():
    """m_p = 40 kg, 0.5 s: the last 3 of 8 cycles (5.75-5.88 m/s, still rising) were reported as steady,
    2.2 % below the settled 5.95 m/s."""
    T = np.array([49.97, 51.97, 54.0, 55.34, 56.36, 57.08, 57.49, 57.87]) * 1e-3
    v = np.array([4.128, 4.741, 5.175, 5.442, 5.626, 5.753, 5.824, 5.879])
    assert cycles.steady_start(T, v, 0.002) == -1
    # settled after the same start-up: found where it settles
    T2 = np.concatenate([T, np.full(12, 58.35e-3)])
    v2 = np.concatenate([v, 5.952 + 1e-4 * np.sin(np.arange(12.0))])
    assert cycles.steady_start(T2, v2, 0.002) == 8
    # a slow drift within the tolerance is not refused (the calibrated run drifts ~1e-4)
    v3 = 10.77 * (1 + 1e-5 * np.arange(20.0))
    assert cycles.steady_start(np.full(20, 0.0235), v3, 0.002) == 0


def test_a_slowly_settling_heavy_piston_is_not_summarised_too_early():
    short = simulate(duration=0.5, overrides={"m_p": 40.0})
    assert not short.success and "No steady state within 0.5 s" in short.message
    long = simulate(duration=1.2, overrides={"m_p": 40.0})
    assert long.success, long.message
    # the steady cycles are settled: their mean and every one of them sit at the run's last cycles
    v = long.cycles["impact_velocity_m_s"]
    settled = float(np.mean(v[-3:]))
    assert long.summary["impact_velocity_m_s"]["mean"] == pytest.approx(settled, rel=2e-3)
    assert np.all(np.abs(v[long.steady_index:] / settled - 1.0) < 2e-3)


# --- drills that do not work, or work abnormally -------------------------------------------------

@pytest.mark.parametrize("overrides, duration, expected", [
    ({"delta": 1e-5}, 0.2, "The piston never struck in 0.2 s: it ran back to its rear buffer"),
    ({"P_in": 1.5e6}, 0.2, "The piston never struck in 0.2 s"),
    ({}, 0.01, "0.01 s may also be too short"),
    ({"P_in": 2e6}, 0.25, "the piston struck only 3 times"),
    # 9 "steady cycles" of 0.005-0.58 mm (0.33 m/s, 465.9 Hz) were a successful run (session 19's review)
    ({"delta": 1e-5}, 0.5, "The drill does not run with these parameters: in 9 of the 9 cycles after 0.417 s the "
                           "piston travels only 0.00486-0.583 mm back, short of signal port C3 (x_3 = 31.24 mm)"),
    # one strike, then no spool stop for 0.43 s: it said "Simulate longer (--duration)" (verification review)
    ({"delta": 2e-5}, 0.5, "The drill does not run with these parameters: it struck 1 time (the last at 0.0692 s) "
                           "and then, over the 0.431 s left, the spool never reached an end stop"),
])
def test_a_drill_that_does_not_run_says_why(overrides, duration, expected):
    res = simulate(duration=duration, overrides=overrides)
    assert not res.success and expected in res.message and "\n" not in res.message
    assert res.recording is None and res.summary is None


def test_cli_simulate_of_a_drill_that_never_strikes(tmp_path):
    out = tmp_path / "s"
    r = CliRunner().invoke(main, ["simulate", "--set", "delta=1e-5", "--duration", "0.2", "-o", str(out)])
    assert r.exit_code == 2 and not out.exists()
    lines = r.output.strip().splitlines()
    assert len(lines) == 1 and "The piston never struck" in lines[0] and "Nothing was written" in lines[0]


def test_sweep_marks_a_bouncing_piston_failed(tmp_path):
    """sweep --set delta=1e-4,1e-5 gave the 0.01-mm row 'ok; warning: ...' and 0.62 m/s, exit 0."""
    out = tmp_path / "sw"
    r = CliRunner().invoke(main, ["sweep", "--set", "delta=1e-4,1e-5", "--duration", "0.5", "--workers", "1",
                                  "-o", str(out)])
    assert r.exit_code == 1, r.output
    rows = pd.read_csv(out / "sweep.csv", comment="#")
    assert rows.run_status[0].startswith("ok") and rows.run_status[1].startswith("failed: The drill does not run")
    assert np.isnan(rows.impact_velocity_m_s[1]) and rows.impact_velocity_m_s[0] == pytest.approx(10.77, rel=0.01)


def test_double_strike_is_reported():
    """A late pilot (x_4 = 4 mm) at delta = 0.08 mm: strikes of 5.9 and 11.5 m/s in turn, one spool
    reversal per strike; the summary (8.6 m/s, 59.6 Hz) mixed them silently."""
    with pytest.warns(DrillprocWarning) as caught:
        res = simulate(duration=0.3, overrides={"x_4": 0.004, "delta": 8e-5})
    assert res.success
    text = [str(w.message) for w in caught]
    assert any(t.startswith("Double strike") for t in text)
    assert any("not alike" in t for t in text)
    assert res.summary["warnings"] == text


def test_accumulator_precharged_above_the_supply_is_reported():
    """P_h0 = 30 MPa on a 20 MPa supply: 4.9 m/s at 35 Hz, the supply falling to ~0 each cycle, silently."""
    with pytest.warns(DrillprocWarning, match=r"precharge P_h0 = 30 MPa is not below the supply pressure P_in = 20 MPa"):
        res = simulate(duration=0.3, overrides={"P_h0": 3e7})
    assert res.success and len(res.summary["warnings"]) == 1


def test_spool_that_never_reaches_a_stop_is_reported():
    """delta = 0.05 mm: the spool turns back 0.76 mm short of stop A; the summary's valve figures are n = 0."""
    with pytest.warns(DrillprocWarning, match="never travels from one end stop to the other"):
        res = simulate(duration=0.3, overrides={"delta": 5e-5})
    assert res.summary["valve_reversal_time_ms"]["n"] == 0


# --- invalid parameter values -----------------------------------------------------------------------

@pytest.mark.parametrize("overrides, name", [
    ({"d_p1": 0.06}, "d_p1"), ({"d_p4": 0.05}, "d_p4"), ({"d_v1": 0.015}, "d_v1"), ({"d_v2": 0.031}, "d_v2"),
    ({"P_out": 2.5e7}, "P_out"), ({"P_out": 2e7}, "P_out")])
def test_inconsistent_parameters_are_refused_naming_them(overrides, name):
    """These ran without a strike and read "No steady state ... Simulate longer"."""
    with pytest.raises(ParameterError, match=rf"^{name} = "):
        simulate(duration=0.05, overrides=overrides)


def test_analyse_refuses_a_piston_without_a_positive_area(tmp_path):
    """d_p1 = 0.06 m > d_p2 gave A1 < 0, and analyse read 18.0 m/s for the sample's 10.5 without a word."""
    out = tmp_path / "a"
    r = CliRunner().invoke(main, ["analyse", str(SAMPLE), "--set", "d_p1=0.06",
                                  "--no-figures", "--no-sensitivity", "-o", str(out)])
    assert r.exit_code == 2 and not out.exists()
    assert "d_p1 = 0.06 m must be smaller than the collar d_p2 = 0.05 m" in r.output


def test_sweep_refuses_an_inconsistent_combination_before_any_run(tmp_path):
    out = tmp_path / "w"
    r = CliRunner().invoke(main, ["sweep", "--set", "P_in=2e7,1e6", "--duration", "0.25", "-o", str(out)])
    assert r.exit_code == 2 and not out.exists()
    assert "Sweep run P_in=1e+06: P_out = " in r.output and "No run was started" in r.output


def test_sweep_keeps_the_row_of_a_drill_that_never_strikes(tmp_path):
    out = tmp_path / "w"
    r = CliRunner().invoke(main, ["sweep", "--set", "delta=1e-4,1e-5", "--duration", "0.25", "-o", str(out)])
    assert r.exit_code == 1
    with open(out / "sweep.csv", newline="") as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    assert rows[0]["run_status"] == "ok"
    assert rows[1]["run_status"].startswith("failed: The piston never struck")
    assert math.isnan(float(rows[1]["impact_velocity_m_s"]))


def test_sweep_row_of_a_double_strike_carries_the_warning(tmp_path):
    """The warning was printed by the worker without the run's name, and the row read plain "ok"."""
    out = tmp_path / "w"
    r = CliRunner().invoke(main, ["sweep", "--set", "x_4=0.026,0.004", "--set", "delta=8e-5", "--duration", "0.3",
                                  "--workers", "1", "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert "drillproc: warning: x_4=0.004 m, delta=8e-05 m: Double strike" in r.output
    with open(out / "sweep.csv", newline="") as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    assert rows[0]["run_status"] == "ok"
    assert rows[1]["run_status"].startswith("ok; warning: Double strike")


def test_a_coarse_output_rate_is_warned_of():
    """fs_out = 1 kHz was accepted silently, and the summary's cavitation times and braking peaks,
    counted on the output grid, came out in whole milliseconds (audit)."""
    from pipeline.errors import DrillprocWarning
    from pipeline.sim import simulate

    with pytest.warns(DrillprocWarning, match=r"fs_out 20000 Hz: the cavitation times, braking peaks and cycle "
                                              r"times .*\(a sample every 50 us\)"):
        res = simulate(None, 0.3, fs=20000.0)
    assert res.success and any(w.startswith("fs_out 20000 Hz") for w in res.summary["warnings"])


def test_a_double_striker_whose_weak_strokes_miss_c3_still_runs():
    """What-if audit seed 1 point 18: weak strikes of 4.7-5.9 m/s after 15-16 mm strokes (short of C3 at
    31 mm) alternate with strong ones of 11.8 m/s after 66-67 mm, 14 of 27 cycles short: a drill that
    runs (double-striking), which a first "does not run" limit of half the cycles refused."""
    ov = dict(P_in=20.133e6, Q_in=1.95992e-3, m_p=8.5176, K_rock=5.76747e8, delta=5.56558e-05, d_1=0.0174103,
              d_2=0.0174103, P_out=1.272479e6, P_h0=7.591397e6, V_H0=3.573575e-4, s_v=5.89062e-3, x_4=9.25504e-3)
    with pytest.warns(DrillprocWarning) as caught:
        res = simulate(duration=0.5, overrides=ov)
    assert res.success, res.message
    assert any("not alike" in str(w.message) for w in caught)
    stroke = res.cycles["stroke_m"][res.steady_index:]
    short = stroke < res.params.x_3
    assert 0.4 < short.mean() < 0.6 and stroke[~short].min() > 0.06
