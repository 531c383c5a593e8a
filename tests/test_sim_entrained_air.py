"""Entrained (undissolved) air in the oil (``air_fraction``), an optional model extension.

Checks: with no air the model is the shipped one (its right-hand side bit for bit, and a run
against figures of the model before the extension); the mixture law against the closed form
of a sealed chamber compressed from atmospheric pressure; the law applied to every oil volume
(chambers, pipeline nodes, supply node) and continuous through the cavitation floor; bad
values refused; and the measured effect on a run (less time at the floor).
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pipeline.errors import DrillprocError, ParameterError
from pipeline.sim import model as m
from pipeline.sim.integrator import integrate_rosenbrock
from pipeline.sim.simulate import simulate

#: oil-volume states whose pressure derivative carries K_eff(P)/K_e
OIL_STATES = (m.S1, m.S2, m.S3, m.S4, m.S5, m.S6, m.P1V, m.P2V)


def mixture_volume(P, alpha, n, params, p_ref=0.0):
    """Volume of a parcel of oil with entrained air, per unit volume at p_ref (closed form)."""
    pa, p0 = P + params.p_atm, p_ref + params.p_atm
    return (1 - alpha) * math.exp(-(pa - p0) / params.K_e) + alpha * (p0 / pa) ** (1 / n)


@pytest.mark.parametrize("alpha, n", [(0.0, 1.0), (0.01, 1.0), (0.02, 1.4)])
def test_sealed_chamber_follows_the_mixture_law(params, alpha, n):
    """dP/dt = K_eff(P)/V·(−dV/dt) of a sealed chamber integrates to V/V0 = φ(P)/φ(P0)."""
    p = m.pack_parameters(params.replace(air_fraction=alpha, air_polytropic_index=n))
    V0, P0, rate = 1.0e-4, 0.0, 0.03                         # m^3, Pa gauge, 1/s: 3 % in 1 s

    def f(t, y):
        V = V0 * (1 - rate * t)
        return [params.K_e * m.stiffness_ratio(y[0], p) / V * (rate * V0)]

    sol = solve_ivp(f, (0.0, 1.0), [P0], rtol=1e-11, atol=1e-6, dense_output=True)
    for t in np.linspace(0.1, 1.0, 10):
        P = float(sol.sol(t)[0])
        ratio = mixture_volume(P, alpha, n, params) / mixture_volume(P0, alpha, n, params)
        assert ratio == pytest.approx(1 - rate * t, rel=1e-8)
    P_end = float(sol.y[0, -1])
    if alpha == 0.0:   # pure oil: P − P0 = −K_e ln(V/V0) ≈ K_e ΔV/V
        assert P_end == pytest.approx(-params.K_e * math.log(1 - rate), rel=1e-8)
        assert P_end == pytest.approx(params.K_e * rate, rel=0.02)
    else:              # bracket: the air gave up at most all of its volume α, and at least all but
        # what is left of it at the lower bound's pressure
        lo = -params.K_e * math.log((1 - rate) / (1 - alpha))
        left = alpha * (params.p_atm / (lo + params.p_atm)) ** (1 / n)
        hi = -params.K_e * math.log((1 - rate - left) / (1 - alpha))
        assert lo < P_end < hi < -params.K_e * math.log(1 - rate)


def test_stiffness_ratio_limits(params):
    p0 = m.pack_parameters(params)
    assert all(m.stiffness_ratio(P, p0) == 1.0 for P in (params.p_cav, 0.0, 1e6, 2e7))
    p = m.pack_parameters(params.replace(air_fraction=0.01))
    # at the reference pressure: 1/K_eff = (0.99/K_e + 0.01/p_atm) exactly (isothermal, φ = 1)
    assert m.stiffness_ratio(0.0, p) * params.K_e == pytest.approx(1 / (0.99 / params.K_e + 0.01 / params.p_atm),
                                                                   rel=1e-12)
    # at 20 MPa the air is compressed 200-fold: K_eff within 1 % of K_e; near the floor it collapses
    assert 0.99 < m.stiffness_ratio(2e7, p) < 1.0
    assert m.stiffness_ratio(params.p_cav, p) < 1e-4
    ratios = [m.stiffness_ratio(P, p) for P in np.linspace(params.p_cav, 2e7, 200)]
    assert np.all(np.diff(ratios) > 0)                      # stiffer as the air is compressed


def _random_states(params, rng, n_seg=1, k=20):
    y0, _ = m.initial_state(params.replace(n_segments=n_seg))
    ys = []
    for _ in range(k):
        y = y0.copy()
        y[m.X_P] = rng.uniform(0.0, 0.07)
        y[m.V_P] = rng.uniform(-10, 6)
        y[m.X_V] = rng.uniform(0.0, params.s_v)
        y[m.V_V] = rng.uniform(-3, 3)
        for i, kind in enumerate(m.segment_state_kinds(n_seg)):
            if kind in ("P1", "P2", "P3", "P4", "P5", "P6", "pressure"):
                y[i] = rng.uniform(-2e5, 3e7)               # some below the floor (vapour void)
            elif kind in ("Q_1", "Q_2", "flow"):
                y[i] = rng.uniform(-5e-3, 5e-3)
        y[m.PH] = rng.uniform(1.5e7, 2.1e7)
        ys.append(y)
    return ys


def _void_rates(y, p):
    """(p_cav − y)·(dV/dt)/V of each moving chamber below the floor, from the chambers' own volumes."""
    x_p, v_p, x_v, v_v = y[m.X_P], y[m.V_P], y[m.X_V], y[m.V_V]
    chambers = {m.S1: (p[m.V10] + p[m.A1] * x_p, p[m.A1] * v_p), m.S2: (p[m.V20] - p[m.A2] * x_p, -p[m.A2] * v_p),
                m.S3: (p[m.V30] - p[m.AV1] * x_v, -p[m.AV1] * v_v), m.S4: (p[m.V40] + p[m.AV1] * x_v, p[m.AV1] * v_v),
                m.S5: (p[m.V50] - p[m.AV3] * x_v, -p[m.AV3] * v_v), m.S6: (p[m.V60] + p[m.AV3] * x_v, p[m.AV3] * v_v)}
    out = np.zeros_like(y)
    for i, (V, dV) in chambers.items():
        if y[i] < p[m.P_CAV]:
            out[i] = (p[m.P_CAV] - y[i]) * dV / V
    return out


@pytest.mark.parametrize("n_seg", [1, 3])
def test_air_scales_every_oil_volume_by_keff(params, rng, n_seg):
    """Only the pressure derivatives change, each by K_eff(P)/K_e of its own (floored) pressure."""
    base = params.replace(n_segments=n_seg)
    p_oil = m.pack_parameters(base)
    p_air = m.pack_parameters(base.replace(air_fraction=0.005))
    mode = np.array([m.FREE, m.FREE], dtype=np.int64)
    kinds = m.segment_state_kinds(n_seg)
    oil = list(OIL_STATES) + [i for i, k in enumerate(kinds) if k == "pressure" and i >= m.N_STATE]
    for y in _random_states(params, rng, n_seg):
        d0, d1 = np.zeros_like(y), np.zeros_like(y)
        m.rhs(0.0, y, mode, p_oil, d0)
        m.rhs(0.0, y, mode, p_air, d1)
        others = [i for i in range(y.size) if i not in oil and i != m.PH]
        assert np.array_equal(d0[others], d1[others])
        void = _void_rates(y, p_oil)
        for i in oil:
            # below the floor the void term (p_cav − y)·(dV/dt)/V is geometry, not stiffness
            r = m.stiffness_ratio(max(y[i], params.p_cav), p_air)
            assert d1[i] - void[i] == pytest.approx((d0[i] - void[i]) * r, rel=1e-12, abs=1e-300)
        # supply node: the oil part of its compliance grows by 1/r, the accumulator gas is unchanged
        c0, c1 = m.supply_compliance(y[m.PH], p_oil), m.supply_compliance(y[m.PH], p_air)
        r_h = m.stiffness_ratio(y[m.PH], p_air)
        assert c1 - c0 == pytest.approx(base.V_supply / base.K_e * (1 / r_h - 1), rel=1e-9)
        assert d1[m.PH] == pytest.approx(d0[m.PH] * c0 / c1, rel=1e-12)


@pytest.mark.parametrize("n_seg", [1, 3])
@pytest.mark.parametrize("where", ["chambers", "front_chamber", "rear_chamber", "piston_chambers", "valve_chambers",
                                   "pipeline_1", "pipeline_2", "pipelines", "rear_side", "supply"])
def test_air_volumes_puts_the_air_in_one_group_only(params, rng, n_seg, where):
    """air_volumes (diagnostic switch): the derivatives of the named group are those of "all",
    every other one is that of pure oil, bit for bit."""
    base = params.replace(n_segments=n_seg)
    p_oil = m.pack_parameters(base)
    p_all = m.pack_parameters(base.replace(air_fraction=0.005))
    p_one = m.pack_parameters(base.replace(air_fraction=0.005, air_volumes=where))
    kinds = m.segment_state_kinds(n_seg)
    line_1 = [m.P1V] + [i for i, k in enumerate(kinds) if k == "pressure" and i >= m.N_STATE][:n_seg - 1]
    line_2 = [m.P2V] + [i for i, k in enumerate(kinds) if k == "pressure" and i >= m.N_STATE][n_seg - 1:]
    valve = [m.S3, m.S4, m.S5, m.S6]
    groups = {"chambers": [m.S1, m.S2] + valve, "front_chamber": [m.S1], "rear_chamber": [m.S2],
              "piston_chambers": [m.S1, m.S2], "valve_chambers": valve, "pipeline_1": line_1, "pipeline_2": line_2,
              "pipelines": line_1 + line_2, "rear_side": [m.S2] + line_2, "supply": [m.PH]}
    assert len(line_2) == n_seg and not set(line_1) & set(line_2)
    mode = np.array([m.FREE, m.FREE], dtype=np.int64)
    for y in _random_states(params, rng, n_seg):
        d_oil, d_all, d_one = np.zeros_like(y), np.zeros_like(y), np.zeros_like(y)
        m.rhs(0.0, y, mode, p_oil, d_oil)
        m.rhs(0.0, y, mode, p_all, d_all)
        m.rhs(0.0, y, mode, p_one, d_one)
        inside = groups[where]
        outside = [i for i in range(y.size) if i not in inside]
        assert d_one[inside].tobytes() == d_all[inside].tobytes()
        assert d_one[outside].tobytes() == d_oil[outside].tobytes()
        assert not np.array_equal(d_one[inside], d_oil[inside])
    assert m.pack_parameters(base.replace(air_fraction=0.005, air_volumes="all")).tobytes() == p_all.tobytes()
    with pytest.raises(DrillprocError, match="air_volumes"):
        base.replace(air_volumes="pipe_2")


def test_floor_is_continuous_with_air(params):
    """Below the floor the void is accounted at K_eff(p_cav): no jump in dP/dt at the floor."""
    p = m.pack_parameters(params.replace(air_fraction=0.01))
    r_floor = m.stiffness_ratio(params.p_cav, p)
    assert m.stiffness_ratio(params.p_cav + 1e-3, p) == pytest.approx(r_floor, rel=1e-6)
    assert m.stiffness_ratio(max(params.p_cav - 5e5, params.p_cav), p) == r_floor


def test_zero_air_is_bit_identical_to_the_model_without_it(params, rng):
    """air_fraction = 0 multiplies each derivative by exactly 1.0: the right-hand side is unchanged,
    whatever the other air parameters."""
    mode = np.array([m.FREE, m.FREE], dtype=np.int64)
    p_a = m.pack_parameters(params)
    p_b = m.pack_parameters(params.replace(air_polytropic_index=1.4, air_reference_pressure=5e5))
    for y in _random_states(params, rng):
        da, db = np.zeros_like(y), np.zeros_like(y)
        m.rhs(0.0, y, mode, p_a, da)
        m.rhs(0.0, y, mode, p_b, db)
        assert da.tobytes() == db.tobytes()


#: the model without air, shipped values, 30 ms from start-up at rtol 1e-5 (Rodas4): the first
#: strike and the state at 30 ms. Taken at commit 8f32028, before the extension, and verified
#: bit-identical with it at alpha = 0; re-taken in round 6 (the spool's A_v2 oil, the exact floor
#: void, recalibrated values) and in session 12 (the piston leaves the shank at start-up only once
#: the force exceeds the seal friction: first strike 0.35 µs earlier, −4e-5 m/s), by the same code
#: path. The tolerance only allows for another CPU's last-bit rounding.
MAIN_FIRST_STRIKE = (0.02637424491508329, -8.79717074337663)
MAIN_STATE_30MS = [0.022151476967179687, 7.07620508457527, -1.047618113839796e-17, 0.0, 24231378.92157199,
                   10582275.43433777, 10603709.559198823, 1237000.0, 1237000.0, 1237000.0, 19770532.436460115,
                   0.002234511274954159, 2187239.6941967593, 0.006826296240553994, 19856567.045060724]


def test_zero_air_run_matches_the_model_before_the_extension(params):
    from pipeline.sim.simulate import rebound_ratios

    p = m.pack_parameters(params)
    y0, mode0 = m.initial_state(params)
    ratios, _ = rebound_ratios(params, 20)
    res = integrate_rosenbrock(y0, mode0, p, 0.03, fs=204800.0, rtol=1e-5, rebound_ratios=ratios)
    assert res.success
    strike = res.events["kind"] == m.EV_STRIKE
    t_s, v_s = res.events["time"][strike][0], res.events["velocity"][strike][0]
    assert (t_s, v_s) == pytest.approx(MAIN_FIRST_STRIKE, rel=1e-9)
    np.testing.assert_allclose(res.y[-1], MAIN_STATE_30MS, rtol=1e-8, atol=1e-9)


def test_bad_air_parameters_are_refused(params):
    with pytest.raises(ParameterError, match="absolute zero"):
        m.pack_parameters(params.replace(air_fraction=0.01, p_cav=-2e5))
    with pytest.raises(ParameterError, match="air_reference_pressure"):
        m.pack_parameters(params.replace(air_fraction=0.01, air_reference_pressure=-2e5))
    from pipeline import load_params
    with pytest.raises(DrillprocError, match="air_fraction"):
        load_params(overrides={"air_fraction": -0.01})


def test_air_shortens_the_time_at_the_floor():
    """Measured (README "Simulator"): 1 % of air (isothermal) keeps the rear chamber off the floor
    through the return acceleration (3.8 ms per cycle without air) and moves v and f by < 1 %."""
    oil = simulate(None, 0.5)
    air = simulate(None, 0.5, overrides={"air_fraction": 0.01})
    assert oil.success and air.success
    rear = lambda r: r.summary["cavitation"]["rear_return_acceleration_ms_per_cycle"]["mean"]  # noqa: E731
    assert rear(oil) > 3.0 and rear(air) == 0.0
    for key in ("impact_velocity_m_s",):
        assert air.summary[key]["mean"] == pytest.approx(oil.summary[key]["mean"], rel=0.01)
    assert air.summary["impact_frequency_hz"] == pytest.approx(oil.summary["impact_frequency_hz"], rel=0.01)
