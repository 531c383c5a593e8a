"""Velocity reconstruction (eq. 11 closed by eq. 27) against cases with known answers."""

import numpy as np
import pytest
from scipy import integrate, optimize

import pipeline
from pipeline.analysis.reference import reference_reconstruct
from pipeline.analysis.synthetic import constructed_recording
from pipeline.analysis.velocity import PistonModel, reconstruct_velocity


@pytest.fixture(scope="module")
def model():
    return PistonModel.from_params(pipeline.load_params())


def test_constructed_cycles_recovered_exactly(model):
    cr = constructed_recording(model, n_cycles=8, variation=0.08, seed=4)
    rec = cr.recording
    res = reconstruct_velocity(rec["P1"], rec["P2"], cr.strikes, rec.fs, model)
    assert all(r is None for r in res.reason)
    np.testing.assert_allclose(res.impact_velocity, cr.impact_velocity, rtol=2e-4)
    np.testing.assert_allclose(res.rebound_velocity, cr.rebound_velocity, rtol=2e-4)
    # traces aligned with the recording match the constructed truth
    inside = slice(cr.strikes[0], cr.strikes[-1])
    np.testing.assert_allclose(res.velocity[inside], rec["v_p"][inside], atol=5e-3)
    np.testing.assert_allclose(res.displacement[inside], rec["x_p"][inside], atol=1e-5)
    assert np.all(np.abs(res.closure_residual) < 1e-9)
    np.testing.assert_allclose(res.stroke, [np.max(c.x) for c in cr.cycles[:len(res.stroke)]], rtol=1e-4)


def test_matches_naive_reference(model):
    cr = constructed_recording(model, n_cycles=3, seed=2, supply_pa=16e6)
    rec = cr.recording
    res = reconstruct_velocity(rec["P1"], rec["P2"], cr.strikes, rec.fs, model, traces=False)
    reb, imp = reference_reconstruct(rec["P1"], rec["P2"], cr.strikes, rec.fs, model)
    np.testing.assert_allclose(res.impact_velocity, imp, rtol=1e-4)
    np.testing.assert_allclose(res.rebound_velocity, reb, rtol=1e-4)


# --- convergence under step refinement on a smooth problem with an accurate continuous answer ----
T_CYCLE = 0.02


def _smooth_pressures(t):
    w = 2 * np.pi * t / T_CYCLE
    p1 = 1e6 + 10e6 * 0.5 * (1 + np.cos(w))
    p2 = 1e6 + 10e6 * 0.5 * (1 - np.cos(w)) + 0.5e6 * np.sin(3 * w)
    return p1, p2


def _continuous_answer(model):
    """v0 and |v(T)| of the continuous problem: slip in +x until v = 0, then slip in −x (no stick)."""
    def acc(t, v, sign):
        p1, p2 = _smooth_pressures(t)
        f = model.A1 * p1 - model.A2 * p2
        return (f - model.K_p * v - sign * model.seal_friction(p1, p2)) / model.m_p

    def run(v0):
        def stop(t, y):
            return y[1]
        stop.terminal, stop.direction = True, -1
        a = integrate.solve_ivp(lambda t, y: [y[1], acc(t, y[1], 1.0)], (0, T_CYCLE), [0.0, v0],
                                method="DOP853", rtol=1e-13, atol=1e-15, events=stop)
        if a.status != 1:
            return a.y[0, -1], a.y[1, -1]
        t1, x1 = a.t_events[0][0], a.y_events[0][0][0]
        p1, p2 = _smooth_pressures(t1)
        assert model.A1 * p1 - model.A2 * p2 < -model.seal_friction(p1, p2)   # slips on, no stick
        b = integrate.solve_ivp(lambda t, y: [y[1], acc(t, y[1], -1.0)], (t1, T_CYCLE), [x1, 0.0],
                                method="DOP853", rtol=1e-13, atol=1e-15)
        return b.y[0, -1], b.y[1, -1]

    v0 = optimize.brentq(lambda v: run(v)[0], 0.0, 20.0, xtol=1e-14, rtol=1e-15)
    return v0, -run(v0)[1]


def test_integrator_converges_at_second_order(model):
    v0_true, vi_true = _continuous_answer(model)
    assert 0 < v0_true and vi_true > 1.0
    errors = []
    for fs in (10000.0, 20000.0, 40000.0, 80000.0):        # T_CYCLE·fs whole samples
        n = int(round(T_CYCLE * fs))
        t = np.arange(n + 1) / fs
        p1, p2 = _smooth_pressures(t)
        r = reconstruct_velocity(p1, p2, [0, n], fs, model, traces=False)
        errors.append((abs(r.rebound_velocity[0] - v0_true), abs(r.impact_velocity[0] - vi_true)))
    errors = np.array(errors)
    ratios = errors[:-1] / errors[1:]
    # halving the step divides the error by ~4 (second order), for both quantities
    assert np.all(ratios > 3.0) and np.all(ratios < 5.5), (errors, ratios)
    assert errors[-1, 1] / vi_true < 1e-5


# --- the Coulomb staircase: piecewise-constant forces with an exact event-driven answer -------------
def _exact_piecewise(v0, phases, m, ff):
    """x(T), v(T) for piecewise-constant force with Coulomb friction ff (stick when |F| <= ff)."""
    x, v = 0.0, v0
    for dur, f in phases:
        t_left = dur
        while t_left > 1e-15:
            if v == 0.0:
                if abs(f) <= ff:
                    break                                      # stuck for the rest of the phase
                s = np.sign(f)
            else:
                s = np.sign(v)
            a = (f - s * ff) / m
            if v != 0.0 and a * v < 0 and -v / a < t_left:     # reaches v = 0 within the phase
                tz = -v / a
                x += v * tz + 0.5 * a * tz ** 2
                v, t_left = 0.0, t_left - tz
                continue
            x += v * t_left + 0.5 * a * t_left ** 2
            v += a * t_left
            t_left = 0.0
    return x, v


def test_coulomb_staircase_with_stick():
    fs = 100000.0
    m, ff = 2.0, 600.0
    model = PistonModel(m_p=m, A1=1e-4, A2=1e-4, K_p=0.0, seal=(0.0, 0.0, ff))
    # return push, a dwell with no pressure force (the seal brakes the piston to rest and holds
    # it: |F| = 0 < F_f), then the forward push
    phases = [(0.002, 1400.0), (0.010, 0.0), (0.006, -2000.0)]
    edges = np.cumsum([0.0] + [p[0] for p in phases])
    n = int(round(edges[-1] * fs))
    t = np.arange(n + 1) / fs
    # force steps at half samples, so the trapezoid integrals of the sampled force are exact
    force = np.select([t < edges[1] + 0.5 / fs, t < edges[2] + 0.5 / fs], [1400.0, 0.0], -2000.0)
    p1 = np.where(force > 0, force / 1e-4, 0.0)
    p2 = np.where(force < 0, -force / 1e-4, 0.0)
    # The recording only knows the samples: the answer to match is that of the force interpolated
    # linearly between them (a step becomes a one-sample ramp, resolved here by 400 sub-phases).
    sampled = []
    for k in range(n):
        if force[k] == force[k + 1]:
            sampled.append((1 / fs, force[k]))
        else:
            sub = 400
            frac = (np.arange(sub) + 0.5) / sub
            sampled += [(1 / fs / sub, force[k] + (force[k + 1] - force[k]) * f) for f in frac]
    v0_true = optimize.brentq(lambda v0: _exact_piecewise(v0, sampled, m, ff)[0], 0.0, 50.0, xtol=1e-13)
    vT_true = _exact_piecewise(v0_true, sampled, m, ff)[1]
    # and it is close to the answer for the ideal steps
    v0_steps = optimize.brentq(lambda v0: _exact_piecewise(v0, phases, m, ff)[0], 0.0, 50.0, xtol=1e-13)
    assert v0_true == pytest.approx(v0_steps, rel=1e-2)
    # the exact trajectory really sticks: it comes to rest during the dwell
    t_rest = edges[1] + (v0_true + (1400.0 - ff) / m * 0.002) / (ff / m)
    assert edges[1] < t_rest < edges[2] - 1e-3
    res = reconstruct_velocity(p1, p2, [0, n], fs, model)
    assert res.reason[0] is None
    assert res.n_segments[0] >= 3                           # slip, stick, slip
    assert res.rebound_velocity[0] == pytest.approx(v0_true, rel=1e-4)
    assert res.impact_velocity[0] == pytest.approx(-vT_true, rel=1e-4)
    # while stuck the reconstructed velocity is exactly zero (no chatter) and x does not move
    stuck = (t > t_rest + 1e-4) & (t < edges[2] - 1e-4)
    assert np.all(res.velocity[:n + 1][stuck] == 0.0)
    assert np.ptp(res.displacement[:n + 1][stuck]) == 0.0


def test_closed_period_root_is_monotone_and_unique(model):
    """g(v0) = x(T; v0) increases with v0: the root is bracketed and unique."""
    from pipeline.analysis.velocity import _Batch, _solve

    cr = constructed_recording(model, n_cycles=1, seed=7)
    rec = cr.recording
    n = cr.strikes[1] - cr.strikes[0] if len(cr.strikes) > 1 else rec.n_samples - 1
    p1 = rec["P1"][None, : n + 1]
    p2 = rec["P2"][None, : n + 1]
    b = _Batch(p1, p2, np.array([n]), 1 / rec.fs, model)
    v = np.linspace(0.0, 6.0, 121)
    g = np.array([_solve(b, np.array([vi]))[0][0] for vi in v])
    assert np.all(np.diff(g) > 0)
    assert g[0] < 0 < g[-1]


def test_cycle_that_never_returns_is_rejected(model):
    fs = 50000.0
    n = 1000
    p1 = np.full(n + 1, 20e6)        # only the return force: the piston never comes back
    p2 = np.zeros(n + 1)
    res = reconstruct_velocity(p1, p2, [0, n], fs, model)
    assert res.reason[0] is not None and "negative rebound velocity" in res.reason[0]
    assert np.isnan(res.impact_velocity[0])
    assert np.all(np.isnan(res.velocity))
