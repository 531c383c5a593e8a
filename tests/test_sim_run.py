"""Simulator runs: Table 2 targets, convergence, an independent integrator, output contracts."""

import numpy as np
import pytest

from pipeline import load_params
from pipeline._resources import validate
from pipeline.sim import cycles
from pipeline.sim import model as m
from pipeline.sim.integrator import integrate_rosenbrock, integrate_scipy
from pipeline.sim.simulate import rebound_ratios, simulate


@pytest.fixture(scope="module")
def default_run():
    return simulate(duration=0.5)


@pytest.fixture(scope="module")
def delta_study():
    """The delta study of Figure 10: one parameter set, only the damping clearance changes."""
    return [simulate(duration=0.5, overrides={"delta": d}) for d in (0.8e-4, 1.0e-4, 1.2e-4)]


def test_table2_simulation_column_is_reproduced(default_run):
    res = default_run
    assert res.success, res.message
    s = res.summary
    assert s["impact_velocity_m_s"]["mean"] == pytest.approx(10.77, rel=0.01)
    assert s["impact_energy_j"]["mean"] == pytest.approx(460.03, rel=0.02)
    assert s["impact_frequency_hz"] == pytest.approx(42.55, rel=0.005)
    # energy is 1/2 m v^2 of the model's own impact velocity; power = energy x frequency
    v = res.cycles["impact_velocity_m_s"][res.steady_index:]
    assert s["impact_energy_j"]["mean"] == pytest.approx(np.mean(0.5 * 7.93 * v ** 2), rel=1e-12)
    assert s["impact_power_w"] == pytest.approx(s["impact_energy_j"]["mean"] * s["impact_frequency_hz"])


def test_delta_study_frequency_valve_speed_and_reversal_follow_the_paper(delta_study):
    assert all(r.success for r in delta_study), [r.message for r in delta_study]
    s = [r.summary for r in delta_study]
    f = [x["impact_frequency_hz"] for x in s]
    # piston period 24.1 / 23.5 / 23.0 ms: the frequency rises with delta
    assert f[0] < f[1] < f[2]
    assert f[0] == pytest.approx(41.49, rel=0.01) and f[2] == pytest.approx(43.48, rel=0.01)
    vv = [x["valve_impact_velocity_m_s"]["mean"] for x in s]
    for a, target in zip(vv, (1.499, 2.475, 3.915)):
        assert a == pytest.approx(target, rel=0.20)
    rev = [x["valve_reversal_time_ms"]["mean"] for x in s]
    assert rev[0] > rev[1] > rev[2]
    for a, target in zip(rev, (2.8, 2.1, 1.8)):
        assert a == pytest.approx(target, rel=0.15)
    # the front chamber sits at -0.09 MPa for ~0.8 ms at 0.08 mm, longer than at 0.10 and 0.12 mm
    cav = [x["cavitation"]["front_ms_per_cycle"]["mean"] for x in s]
    assert cav[0] == pytest.approx(0.8, rel=0.5)
    assert cav[0] > cav[1] and cav[0] > cav[2]
    # the rear-chamber peak while braking reaches ~40 MPa at 0.08 mm, above those at 0.10 and 0.12 mm:
    # the slower spool keeps pipeline 2 sealed longer while it crosses centre
    peak = [x["p2_peak_braking_pa"]["mean"] for x in s]
    assert peak[0] == pytest.approx(40e6, rel=0.15)
    assert peak[0] > peak[1] and peak[0] > peak[2]


def test_diameter_study_frequency_and_braking_fluctuation(default_run):
    """Figure 11 (d_1 = d_2 = 17 / 18 / 19 mm): the frequency hardly changes; the rear chamber
    fluctuates strongly while braking at 17 mm and much less at 18 and 19 mm. (The rear cavitation
    contrast of the return acceleration is not reproduced by this model: README "Simulator".)"""
    runs = [simulate(duration=0.5, overrides={"d_1": d, "d_2": d}) for d in (0.017, 0.019)]
    assert all(r.success for r in runs), [r.message for r in runs]
    s17, s18, s19 = runs[0].summary, default_run.summary, runs[1].summary
    for s in (s17, s19):
        assert s["impact_frequency_hz"] == pytest.approx(s18["impact_frequency_hz"], rel=0.01)
    fl = [s["p2_fluctuation_braking_pa"]["mean"] for s in (s17, s18, s19)]
    assert fl[0] > 1.4 * fl[1] and fl[0] > 1.4 * fl[2]


def test_figure5_pressures_braking_peak_and_no_trapped_volume_spikes(default_run):
    s = default_run.summary
    # rear-chamber peak while braking about 30 MPa (Figure 5)
    assert s["p2_peak_braking_pa"]["mean"] == pytest.approx(30e6, rel=0.15)
    # the front chamber is never sealed while the piston pumps it: P1 stays near the supply level
    assert default_run.recording["P1"].max() < 36e6
    # high pressure alternates between the chambers (no constant-pressure chamber)
    rec = default_run.recording
    x = rec["x_p"]
    ret = rec["v_p"] > 2.0                    # return stroke, piston moving back fast
    assert np.median(rec["P1"][ret & (x < 0.02)]) > 10e6 and np.median(rec["P2"][ret & (x < 0.02)]) < 2e6


def test_a_kept_transient_starts_the_recording_at_zero_and_counts_its_strikes():
    res = simulate(duration=0.3, include_transient=True)
    s, rec = res.summary, res.recording
    assert s["recording_start_s"] == rec.header["recording_start_s"] == 0.0
    strikes = np.asarray(rec.events["strikes"])
    assert s["n_strikes"] == strikes.size > s["n_cycles"] + 1           # the start-up's strikes too
    first = res.cycles_frame()["start_time_s"].iloc[0]
    assert first == pytest.approx(s["transient_discarded_s"], abs=1e-9)    # one clock, no offset


def test_summary_and_recording_contracts(default_run):
    res = default_run
    s = res.summary
    validate(s, "summary", what="simulation summary")
    assert s["kind"] == "simulation" and s["synthetic"] is True
    assert s["n_cycles"] >= 10 and s["n_cycles_rejected"] == len(s["rejected"])
    assert s["transient_discarded_s"] > 0
    assert all(r["reason"].startswith("start-up transient") for r in s["rejected"])
    rec = res.recording
    # the rejected cycles are on the recording's clock, like cycles.csv (they were on the run's, 0.08 s off):
    # the last transient cycle ends where the first steady one starts
    offset = float(rec.header["recording_start_s"])
    assert s["rejected"][-1]["end_time_s"] == pytest.approx(s["transient_discarded_s"] - offset, abs=1e-9)
    # the recording's clock offset has its own name in both files (the summary's transient_discarded_s,
    # where the steady cycles start, was taken for it: 11.8 ms off; session 20's simulation review), and
    # n_strikes counts the strikes in simulation.h5, as an analysis does
    assert s["recording_start_s"] == rec.header["recording_start_s"] == offset > 0
    # and the header no longer carries transient_discarded_s with the clock-offset meaning (the
    # summary's is where the steady cycles start: one key, one meaning across the two files)
    assert "transient_discarded_s" not in rec.header
    assert s["n_strikes"] == np.asarray(rec.events["strikes"]).size
    assert s["rejected"][-1]["end_time_s"] == pytest.approx(res.cycles_frame()["start_time_s"].iloc[0], abs=1e-9)
    cut = [r for r in s["rejected"] if r["start_time_s"] < 0]
    assert cut and all("cut off" in r["reason"] for r in cut)
    assert rec.synthetic and rec.fs == 204800.0
    for name in ("P1", "P2", "P3", "P4", "x_p", "v_p", "x_v", "v_v", "P5", "P6", "P_h", "Q_1", "Q_2"):
        assert name in rec
    assert rec.info["Q_1"].unit == "m^3/s" and rec.info["x_p"].unit == "m" and rec.info["P1"].unit == "Pa"
    assert "SYNTHETIC" in rec.header["data"]
    # cavitation floor, and the strikes are where the piston is at the shank, moving forward
    for ch in ("P1", "P2", "P3", "P4"):
        assert rec[ch].min() >= load_params().p_cav
    strikes = rec.events["strikes"]
    assert strikes.size == s["n_strikes"] or strikes.size == s["n_strikes"] + 1
    x, v = rec["x_p"], rec["v_p"]
    assert np.all(x[strikes - 1] < 2e-4) and np.all(v[strikes - 1] < -5.0)
    # the recording's strikes are one period apart
    period = np.diff(strikes) / rec.fs
    assert period.mean() == pytest.approx(s["period_s"]["mean"], rel=1e-3)
    # one run, one history entry, the same in both files with every option (they differed, and a report
    # listed the run twice: session 25's output audit)
    assert s["history"] == rec.history and len(s["history"]) == 1
    assert s["history"][0]["function"] == "pipeline.sim.simulate"
    assert s["parameter_units"]["delta"] == "m" and s["parameter_units"]["Q_in"] == "m^3/s"
    assert {"duration_s", "include_transient", "overrides", "method", "rtol"} <= set(s["history"][0]["options"])


def test_halving_the_tolerance_changes_v_and_f_by_less_than_0_1_percent():
    a = simulate(duration=0.3, rtol=2e-5).summary
    b = simulate(duration=0.3, rtol=1e-5).summary
    c = simulate(duration=0.3, rtol=5e-6).summary
    for x, y in ((a, b), (b, c)):
        assert abs(x["impact_velocity_m_s"]["mean"] / y["impact_velocity_m_s"]["mean"] - 1) < 1e-3
        assert abs(x["impact_frequency_hz"] / y["impact_frequency_hz"] - 1) < 1e-3


def test_rosenbrock_agrees_with_an_independent_scipy_integrator():
    P = load_params()
    p = m.pack_parameters(P)
    y0, mode0 = m.initial_state(P)
    ratios, _ = rebound_ratios(P, 1)
    a = integrate_rosenbrock(y0, mode0, p, 0.03, rtol=1e-7, rebound_ratios=ratios)
    b = integrate_scipy(y0, mode0, p, 0.03, rtol=1e-7, method="LSODA", rebound_ratios=ratios)
    assert a.success and b.success
    sa, sb = a.events["kind"] == m.EV_STRIKE, b.events["kind"] == m.EV_STRIKE
    assert sa.sum() == sb.sum() == 1
    assert a.events["time"][sa][0] == pytest.approx(b.events["time"][sb][0], abs=1e-7)
    assert a.events["velocity"][sa][0] == pytest.approx(b.events["velocity"][sb][0], rel=1e-5)
    assert np.max(np.abs(a.y[:, m.X_P] - b.y[:, m.X_P])) < 1e-6


def test_failure_is_reported_not_raised():
    P = load_params()
    p = m.pack_parameters(P)
    y0, mode0 = m.initial_state(P)
    res = integrate_rosenbrock(y0, mode0, p, 0.05, rtol=1e-6, max_steps=50)
    assert not res.success and "Maximum number of steps" in res.message
    assert res.stats["n_steps"] == 50


def test_the_integration_is_the_same_in_any_chunks_of_steps():
    """The compiled kernel returns to Python every CHUNK_STEPS steps (so that a Ctrl-C or SIGTERM is
    taken: a run ignored both until it ended, session 20's simulation review). Every quantity a step
    hands to the next is carried across the calls: chunks of 7 or 333 steps give the one-call result
    bit for bit, events and step counts included."""
    P = load_params()
    p = m.pack_parameters(P)
    y0, mode0 = m.initial_state(P)
    ratios, _ = rebound_ratios(P, 5)
    one = integrate_rosenbrock(y0, mode0, p, 0.05, rtol=1e-5, rebound_ratios=ratios, chunk_steps=10**9)
    assert one.success and one.events["kind"].size > 5
    for chunk in (7, 333):
        res = integrate_rosenbrock(y0, mode0, p, 0.05, rtol=1e-5, rebound_ratios=ratios, chunk_steps=chunk)
        assert np.array_equal(res.y, one.y) and np.array_equal(res.t, one.t)
        for key in one.events:
            assert np.array_equal(res.events[key], one.events[key])
        for key in ("n_steps", "n_accepted", "n_rejected", "n_rhs", "n_jacobian", "n_events"):
            assert res.stats[key] == one.stats[key], key
    # a step limit inside a later chunk still ends the run as before
    res = integrate_rosenbrock(y0, mode0, p, 0.05, rtol=1e-6, max_steps=50, chunk_steps=7)
    assert not res.success and res.stats["n_steps"] == 50


def test_an_interrupt_is_taken_between_chunks(monkeypatch):
    """A KeyboardInterrupt (Ctrl-C, or SIGTERM through the CLI's handler) arriving while the kernel runs is
    raised when the chunk returns, not when the whole run does."""
    from pipeline.sim import integrator

    real, calls = integrator._rosenbrock, []

    def kernel(*args):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*args)

    monkeypatch.setattr(integrator, "_rosenbrock", kernel)
    P = load_params()
    y0, mode0 = m.initial_state(P)
    with pytest.raises(KeyboardInterrupt):
        integrator.integrate_rosenbrock(y0, mode0, m.pack_parameters(P), 1.0, rtol=1e-5, chunk_steps=100)
    assert len(calls) == 3


def test_rebound_uses_the_stress_wave_model_and_rock_variation_is_seeded():
    from pipeline.sim.stress_wave import rebound_coefficient

    P = load_params()
    e, K = rebound_ratios(P, 5)
    assert e.size == 1 and e[0] == pytest.approx(rebound_coefficient(P))
    Pv = P.replace(rock_variation=0.2, seed=3)
    e1, K1 = rebound_ratios(Pv, 400)
    e2, K2 = rebound_ratios(Pv, 400)
    assert np.array_equal(e1, e2)
    assert K1.mean() == pytest.approx(P.K_rock, rel=0.05)
    assert K1.std() / K1.mean() == pytest.approx(0.2, rel=0.15)
    assert np.all(np.diff(e1[np.argsort(K1)]) >= 0)        # stiffer rock, more rebound


def test_perturbation_inputs_change_the_cycle():
    res = simulate(duration=0.3, overrides={"rock_variation": 0.15, "seed": 1, "P_out": 1.0e6,
                                             "ripple_amplitude": 5e5})
    assert res.success, res.message
    v = res.summary["impact_velocity_m_s"]
    assert v["std"] > 0.02                              # strikes differ from cycle to cycle
    ph = res.recording["P_h"]
    assert ph.max() - ph.min() > 5e5


def test_steady_start_on_constructed_sequences():
    T = np.r_[np.linspace(20e-3, 23e-3, 6), np.full(10, 23.5e-3)]
    v = np.r_[np.linspace(9.0, 10.5, 6), np.full(10, 10.77)]
    assert cycles.steady_start(T, v, 0.002) == 6
    assert cycles.steady_start(T[:7], v[:7], 0.002) == -1          # too few settled cycles
    rng = np.random.default_rng(0)
    noisy = 10.77 * (1 + 0.02 * rng.standard_normal(40))
    assert 0 <= cycles.steady_start(np.full(40, 0.0235), noisy, 0.002) <= 3
    st = cycles.stat([1.0, 2.0, 3.0])
    assert st["mean"] == 2.0 and st["n"] == 3 and st["ci95"][0] < 2.0 < st["ci95"][1]


def test_steady_start_bands_each_quantity_by_its_own_scatter_and_ignores_later_excursions():
    """Rock variation scatters the velocity (here 1.5 %) far more than the period (0.07 %). One band
    from the larger scatter let a settling cycle in whose period is 0.5 % (7 SD) short; and one hard
    rock late in the run (velocity +8 %) made every cycle before it count as start-up."""
    rng = np.random.default_rng(4)
    n = 40
    T = 23.5e-3 * (1 + 7e-4 * rng.standard_normal(n))
    v = 10.77 * (1 + 0.015 * rng.standard_normal(n))
    T[:3] = 23.5e-3 * np.array([0.97, 0.985, 0.995])       # the start-up: periods settling
    assert cycles.steady_start(T, v, 0.002) == 3
    v[25] = 10.77 * 1.08                                   # a hard rock, well inside the run
    assert cycles.steady_start(T, v, 0.002) == 3


def test_cycle_table_resolves_the_rear_cavitation_by_phase_and_the_braking_fluctuation():
    """A constructed cycle: rear void 2.5 ms in the return acceleration and 1 ms in the stroke; a
    2 MPa, 1 kHz ripple on a ramp while braking (RMS about the trend 2/sqrt(2) MPa)."""
    params = load_params()
    fs = 100e3
    t = np.arange(0, 20e-3 + 0.5 / fs, 1 / fs)
    v = np.where(t <= 6e-3, 5.0 + 0.5e3 * t, 8.0 - (t - 6e-3) * 18.0 / 14e-3)
    y = np.zeros((t.size, m.N_STATE))
    y[:, m.V_P] = v
    y[:, m.X_P] = np.cumsum(v) / fs
    y[:, m.S1] = 1e6
    p2 = np.full(t.size, 1e6)
    braking = (t >= 6e-3) & (v > -0.5)          # a little past the turn-around (v = 0)
    p2[braking] = 20e6 + 1e8 * t[braking] + 2e6 * np.sin(2 * np.pi * 1e3 * t[braking])
    p2[(t >= 1e-3) & (t < 3.5e-3)] = params.p_cav - 1e4          # a void (state below the floor)
    p2[(t >= 18e-3) & (t < 19e-3)] = params.p_cav
    y[:, m.S2] = p2
    events = {"time": np.array([0.0, 20e-3]), "kind": np.array([m.EV_STRIKE, m.EV_STRIKE]),
              "velocity": np.array([-10.0, -10.0]), "mode_after": np.zeros(2, dtype=np.int64)}
    tab = cycles.cycle_table(t, y, events, params, params.p_cav)
    assert tab["rear_cavitation_return_ms"][0] == pytest.approx(2.5, abs=0.02)
    assert tab["rear_cavitation_ms"][0] == pytest.approx(3.5, abs=0.03)
    assert tab["p2_fluctuation_braking_pa"][0] == pytest.approx(2e6 / np.sqrt(2), rel=0.03)
    assert tab["p2_peak_braking_pa"][0] == pytest.approx(p2[braking & (v >= 0)].max(), rel=1e-3)
