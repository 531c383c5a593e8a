"""The simulator's model against closed-form cases (eqs. 13-15, 22, 25-26)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from pipeline import load_params
from pipeline.sim import model as m


@pytest.fixture(scope="module")
def params():
    return load_params()


def _state(P, **values):
    y, _ = m.initial_state(P)
    names = {n: i for i, n in enumerate(m.STATE_NAMES)}
    for k, v in values.items():
        y[names[k]] = v
    return y


def _rear_chamber_rhs(y, p, v):
    """d(x_p, P2)/dt of the model's right-hand side for the piston moving at ``v`` (m/s), every
    other state held at ``y`` (spool at its stop), for solve_ivp."""
    def fun(t, yy):
        z = y.copy()
        z[m.X_P], z[m.S2] = yy
        out = np.zeros(m.N_STATE)
        m.rhs(t, z, np.array([m.FREE, m.AT_HIGH]), p, out)
        return [v, out[m.S2]]
    return fun


def test_sealed_chamber_compression_follows_bulk_modulus(params):
    # Rear chamber sealed: no line flow, signal port C4 covered (x_p > x_4 + land_4),
    # leakage fits closed (h -> 0). eq. 14: dP2/dt = K_e/V2 · A2·v_p, i.e. dP = K_e·dV/V.
    P = params.replace(h_3=1e-12, h_4=1e-12)
    p = m.pack_parameters(P)
    x = P.x_4 + P.land_4 + 2 * P.d_port4 + 0.005
    v = 3.0
    y = _state(P, x_p=x, v_p=v, P2=1.0e7, Q_2=0.0, x_v=P.s_v)
    dy = np.zeros(m.N_STATE)
    m.rhs(0.0, y, np.array([m.FREE, m.AT_HIGH]), p, dy)
    V2 = P.V_20 - P.A2 * x
    assert dy[m.S2] == pytest.approx(P.K_e * P.A2 * v / V2, rel=1e-9)
    # integrated over a finite compression: P(t) = P0 + K_e·ln(V0/V) for eq. 14 with constant K_e,
    # i.e. K_e·ΔV/V to first order
    fun = _rear_chamber_rhs(y, p, v)
    dt = 2e-4
    sol = solve_ivp(fun, (0, dt), [x, 1.0e7], method="Radau", rtol=1e-10, atol=[1e-12, 1e-2])
    V0, V1 = V2, P.V_20 - P.A2 * (x + v * dt)
    expected = 1.0e7 + P.K_e * math.log(V0 / V1)
    assert sol.y[1, -1] == pytest.approx(expected, rel=1e-6)
    assert sol.y[1, -1] - 1.0e7 == pytest.approx(P.K_e * (V0 - V1) / V0, rel=0.02)


def test_cavitation_floor_bounds_the_pressure(params):
    p = m.pack_parameters(params)
    y = _state(params, x_p=0.02, v_p=5.0, P1=-5.0e6)   # a vapour void: state below the floor
    assert m.floored(y[m.S1], p) == params.p_cav
    assert m.piston_force(y, p) == pytest.approx(params.A1 * params.p_cav - params.A2 * y[m.S2])


def test_orifice_law_eq22(params):
    p = m.pack_parameters(params)
    A, dp = 1e-5, 4.0e6
    q = m.orifice(A, dp, p)
    exact = params.C_q * A * math.sqrt(2 * dp / params.rho)
    assert q == pytest.approx(exact, rel=1e-4)          # turbulent region: the square-root law
    assert m.orifice(A, -dp, p) == pytest.approx(-q)
    # laminar region below p_transition: linear in dp
    small = m.orifice(A, 10.0, p) / m.orifice(A, 5.0, p)
    assert small == pytest.approx(2.0, rel=1e-3)


def test_pipeline_coefficients_are_the_errata_corrected_eq26(params):
    p = m.pack_parameters(params)
    d, L = params.d_1, params.L_1
    assert p[m.C_1] == pytest.approx(math.pi * d ** 2 * L / (4 * params.K_e))
    assert p[m.I_1] == pytest.approx(4 * params.rho * L / (math.pi * d ** 2))
    assert p[m.R_1] == pytest.approx(128 * params.mu * L / (math.pi * d ** 4))


def test_pipeline_step_response_matches_the_analytic_rlc(params):
    # A constant pressure step P_s drives the line's R-I branch (eq. 25) into a closed
    # capacitance C: the underdamped second-order step response.
    p = m.pack_parameters(params)
    R, I, C = p[m.R_2], p[m.I_2], p[m.C_2]
    Ps = 1.0e7

    def fun(t, yy):
        P, Q = yy
        return [Q / C, m.line_flow_rate(Ps, P, Q, R, I)]

    w0 = 1 / math.sqrt(I * C)
    z = R / 2 * math.sqrt(C / I)
    wd = w0 * math.sqrt(1 - z * z)
    t = np.linspace(0, 6 * 2 * math.pi / w0, 400)
    sol = solve_ivp(fun, (0, t[-1]), [0.0, 0.0], t_eval=t, method="DOP853", rtol=1e-10, atol=[1e-3, 1e-12])
    exact = Ps * (1 - np.exp(-z * w0 * t) * (np.cos(wd * t) + z * w0 / wd * np.sin(wd * t)))
    assert np.max(np.abs(sol.y[0] - exact)) < 1e-6 * Ps
    assert sol.y[0].max() > 1.9 * Ps          # lightly damped: overshoot close to 2x


def test_valve_held_fixed_chamber_settles_at_orifice_leakage_balance(params):
    # Spool held just open in position A, piston held on the shank, wide piston fits: supply ->
    # pipeline 1 -> front chamber. The steady state is where the metering flow of eq. 22 equals
    # the fit leakage of eq. 15 (plus the closed return land's leakage); the supply sits where
    # pump = relief + demand.
    P = params.replace(h_1=1e-4, h_2=1e-4)
    p = m.pack_parameters(P)
    x_v = 0.5 * P.s_v - P.overlap_supply - 5e-5          # metering edge open by 0.05 mm
    mode = np.array([m.AT_LOW, m.AT_LOW])
    y0 = _state(P, x_p=0.0, x_v=x_v)                       # x_p = 0: port C3 covered
    idx = [m.S1, m.P1V, m.Q1, m.PH]

    def fun(t, yy):
        z = y0.copy()
        z[idx] = yy
        out = np.zeros(m.N_STATE)
        m.rhs(t, z, mode, p, out)
        return out[idx]

    sol = solve_ivp(fun, (0, 0.1), y0[idx], method="LSODA", rtol=1e-10, atol=[1, 1, 1e-13, 1])
    P1, P1v, Q1, Ph = sol.y[:, -1]
    a_s1, a_1r, a_s2, _ = m.valve_areas(x_v, p)
    g_leak = p[m.GL1] + p[m.GL2]
    Pout = P.P_out

    def node(P1v_):            # pipeline-1 node and chamber balance, given the supply pressure
        q_in = m.orifice(a_s1, Ph - P1v_, p) - m.orifice(a_1r, P1v_ - Pout, p)
        return q_in - g_leak * (P1v_ - p[m.R_1] * q_in)

    P1v_exact = brentq(node, Pout, Ph, xtol=1e-6)
    assert Ph - P1v_exact > 1e6                       # a real pressure drop across the metering edge
    assert P1v == pytest.approx(P1v_exact, abs=2e3)
    assert Q1 == pytest.approx(g_leak * P1, rel=1e-3)
    demand = m.orifice(a_s1, Ph - P1v, p) + m.orifice(a_s2, Ph - y0[m.P2V], p)
    q_relief = P.Q_in * m.smooth_pos((Ph - P.P_in) / P.relief_override, 1e-3)
    assert P.Q_in == pytest.approx(q_relief + demand, rel=1e-4)


@pytest.mark.parametrize("n_segments", [1, 3])
def test_spool_faces_displace_the_pipelines_valve_end_oil(params, n_segments):
    # Eq. 16's A_v2·(P2v − P1v) pushes the spool; the faces that carry it bound the pipelines'
    # valve ends, so moving the spool towards B at v_v pushes A_v2·v_v into pipeline 1's valve-end
    # node and draws as much from pipeline 2's. Without this the force does work no oil pays for
    # (1.79 J per cycle at the shipped values, about a valve stop's impact energy).
    P = params.replace(n_segments=n_segments)
    p = m.pack_parameters(P)
    mode = np.array([m.FREE, m.FREE])
    A_v2 = math.pi / 4 * (P.d_v2 ** 2 - P.d_v1 ** 2)
    C_node_1, C_node_2 = p[m.C_1] / n_segments, p[m.C_2] / n_segments
    rates = {}
    for v_v in (0.0, 2.5, -1.5):
        y, _ = m.initial_state(P)
        y[m.X_V], y[m.V_V] = 0.4 * P.s_v, v_v
        y[m.P1V], y[m.P2V] = 1.2e7, 3.0e6
        dy = np.zeros(len(y))
        m.rhs(0.0, y, mode, p, dy)
        rates[v_v] = dy
    for v_v in (2.5, -1.5):
        assert rates[v_v][m.P1V] - rates[0.0][m.P1V] == pytest.approx(A_v2 * v_v / C_node_1, rel=1e-9)
        assert rates[v_v][m.P2V] - rates[0.0][m.P2V] == pytest.approx(-A_v2 * v_v / C_node_2, rel=1e-9)


def test_void_of_an_expanding_sealed_chamber_grows_by_the_volume_change(params):
    # Rear chamber sealed (line flow 0, port C4 covered, fits closed) and below the floor, so
    # its state holds a vapour void V_void = (p_cav − y)·V2/K_e. The piston moving forward
    # (v_p < 0) enlarges V2 and no oil comes in: the void must grow by exactly the volume change,
    # V_void(t) = V_void(0) + V2(t) − V2(0), i.e. y(t) = p_cav − (V_void(0) + ΔV)·K_e/V2(t).
    P = params.replace(h_3=1e-12, h_4=1e-12)
    p = m.pack_parameters(P)
    x0 = P.x_4 + P.land_4 + 2 * P.d_port4 + 0.010
    v = -4.0
    y0_state = P.p_cav - 2.0e6                        # a void of 2 MPa·V/K_e
    y = _state(P, x_p=x0, v_p=v, P2=y0_state, Q_2=0.0, x_v=P.s_v)
    fun = _rear_chamber_rhs(y, p, v)
    dt = 1.5e-3                                       # 6 mm of travel: V2 grows by ~4 %
    sol = solve_ivp(fun, (0, dt), [x0, y0_state], method="Radau", rtol=1e-11, atol=[1e-12, 1e-3])
    V0 = P.V_20 - P.A2 * x0
    V1 = P.V_20 - P.A2 * (x0 + v * dt)
    void0 = (P.p_cav - y0_state) * V0 / P.K_e
    expected = P.p_cav - (void0 + (V1 - V0)) * P.K_e / V1
    assert V1 / V0 > 1.035
    assert sol.y[1, -1] == pytest.approx(expected, rel=1e-8)
    # above the floor the term is absent: the state follows K_e/V·(ΣQ − dV/dt) alone
    assert m.void_rate(P.p_cav + 1.0, -P.A2 * v, V0, p) == 0.0


def _resting_piston(params, force):
    """State with the piston on the shank (x_p = 0) and P1 set so that A1·P1 − A2·P2 = ``force`` N."""
    P2 = 5.0e6
    return _state(params, x_p=0.0, v_p=0.0, P2=P2, P1=(force + params.A2 * P2) / params.A1)


@pytest.mark.parametrize("fraction, released", [(0.5, False), (1.5, True), (-3.0, False)])
def test_a_resting_piston_is_held_by_seal_friction_until_the_force_exceeds_it(params, fraction, released):
    """Coulomb stiction (eq. 12's F_f): a piston on the shank is freed when the force pulling it off
    exceeds F_f, not as soon as it is positive. Freed at 0+, it was pushed back by the full F_f at
    once when sgn(v) is sharp (v_friction = 1e-9: strikes 6e-14 s apart until the run failed)."""
    p = m.pack_parameters(params)
    y0 = _resting_piston(params, 0.0)
    f_f = m.seal_friction(y0, p)
    assert f_f == pytest.approx(p[m.CF1] * y0[m.S1] + p[m.CF2] * 5.0e6 + p[m.CF0], rel=1e-12) and f_f > 100.0
    y = _resting_piston(params, fraction * f_f)
    f_f = m.seal_friction(y, p)
    g = np.zeros(m.N_EVENTS)
    m.event_values(0.0, y, np.array([m.AT_LOW, m.AT_LOW]), p, g)
    assert (g[m.EV_PISTON_RELEASE] < 0) == released
    assert g[m.EV_PISTON_RELEASE] == pytest.approx(f_f - m.piston_force(y, p), rel=1e-12)
    # at the rear stop the mirror image: held while the force pushing it forward is below F_f
    yr = y.copy()
    yr[m.X_P] = params.s_p
    m.event_values(0.0, yr, np.array([m.AT_HIGH, m.AT_LOW]), p, g)
    assert (g[m.EV_PISTON_RELEASE] < 0) == (fraction * f_f < -f_f)
    # a strike too slow to rebound leaves the piston resting unless the force exceeds F_f
    ys = y.copy()
    ys[m.V_P] = -1e-6
    mode = np.array([m.FREE, m.AT_LOW])
    m.apply_event(m.EV_STRIKE, 0.0, ys, mode, p, 0.5)
    assert mode[0] == (m.FREE if released else m.AT_LOW)


def test_a_sharp_friction_sign_runs_like_the_regularised_one():
    """v_friction = 1e-9 m/s (sgn(v) nearly a step) failed before (the piston chattered on the shank
    at start-up); now the steady cycles agree with the shipped 1e-3 m/s."""
    import warnings

    from pipeline.sim.simulate import simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = simulate(duration=0.3).summary
        sharp = simulate(duration=0.3, overrides={"v_friction": 1e-9}).summary
    assert sharp["impact_velocity_m_s"]["mean"] == pytest.approx(ref["impact_velocity_m_s"]["mean"], rel=1e-5)
    assert sharp["impact_frequency_hz"] == pytest.approx(ref["impact_frequency_hz"], rel=1e-5)
