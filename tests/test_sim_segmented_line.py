"""Segmented pipelines (``n_segments``): an N-cell R-C-I ladder per line against closed forms.

Each cell is a node of C/N followed by an R/N-I/N branch (eqs. 25-26 per cell); N = 1 is the
lumped line. The checks: the state layout, volume conservation, the steady (Hagen-Poiseuille)
pressure drop, the ladder's exact eigenfrequencies and their convergence to the distributed
(telegrapher) line, the lossy line's modal decay rate R/(2I), and a short full run.
"""

import math

import numpy as np
import pytest

from pipeline.sim import model as m
from pipeline.sim.integrator import state_scale
from pipeline.sim.simulate import simulate


@pytest.fixture(scope="module")
def packed(params):
    return {n: m.pack_parameters(params.replace(n_segments=n)) for n in (1, 2, 4, 8, 16, 32)}


def _line_indices(line, n):
    nodes = [m.line_node(line, j, n) for j in range(n)]
    flows = [m.line_branch(line, k, n) for k in range(n)]
    return nodes, flows


def _ladder_matrix(p, line, n, p_chamber=1.0e7):
    """System matrix of one line's ladder: valve end closed (q_valve = 0), chamber end held at
    ``p_chamber`` (pressures well above the cavitation floor, so the ladder is linear)."""
    nodes, flows = _line_indices(line, n)
    idx = nodes + flows
    base = np.zeros(m.n_state(n))
    base[nodes] = p_chamber
    dy0 = np.zeros_like(base)
    m.ladder(base, dy0, p, line, 0.0, p_chamber, n)
    assert np.all(dy0[idx] == 0.0)                       # at rest: no flow, uniform pressure
    A = np.zeros((len(idx), len(idx)))
    for c, i in enumerate(idx):
        y = base.copy()
        y[i] += 1.0e5 if i in nodes else 1.0e-4
        dy = np.zeros_like(base)
        m.ladder(y, dy, p, line, 0.0, p_chamber, n)
        A[:, c] = (dy[idx] - dy0[idx]) / (y[i] - base[i])
    return A


def test_state_layout_and_scales(params):
    for n in (1, 2, 5):
        names = m.state_names(n)
        assert len(names) == m.n_state(n) == 15 + 4 * (n - 1) and len(set(names)) == len(names)
        assert m.segments_of(len(names)) == n
        assert state_scale(len(names)).shape == (len(names),)
        y0, _ = m.initial_state(params.replace(n_segments=n))
        assert y0.shape == (len(names),)
        kinds = m.segment_state_kinds(n)
        assert all(y0[i] == params.P_out for i, k in enumerate(kinds) if k == "pressure")
        # every line state has its own index; the ends are the 15-state model's P1v/P2v and Q_1/Q_2
        all_idx = sum((sum(_line_indices(line, n), []) for line in (1, 2)), [])
        assert sorted(all_idx) == sorted({m.P1V, m.Q1, m.P2V, m.Q2, *range(15, len(names))})
        assert m.line_node(1, 0, n) == m.P1V and m.line_branch(2, n - 1, n) == m.Q2
    assert m.state_names(1) == m.STATE_NAMES
    with pytest.raises(ValueError):
        m.segments_of(17)


def test_rhs_fills_every_state_and_one_cell_is_eq25(params, packed):
    rng = np.random.default_rng(3)
    mode = np.array([m.FREE, m.FREE])
    for n in (1, 3):
        p = packed[n] if n in packed else m.pack_parameters(params.replace(n_segments=n))
        y, _ = m.initial_state(params.replace(n_segments=n))
        y[m.X_P], y[m.V_P], y[m.X_V], y[m.V_V] = 0.03, 4.0, 0.5 * params.s_v, 0.5
        y[4:10] = rng.uniform(2e6, 2e7, 6)
        for i, kind in enumerate(m.segment_state_kinds(n)):
            y[i] = rng.uniform(2e6, 2e7) if kind == "pressure" else (rng.uniform(-3e-3, 3e-3) if kind == "flow" else y[i])
        dy = np.full(y.size, np.nan)
        m.rhs(0.0, y, mode, p, dy)
        assert np.all(np.isfinite(dy))
        if n == 1:   # the ladder of one cell is the lumped line of eq. 25 (same numbers as rhs)
            dy1 = np.zeros_like(dy)
            a_s1, a_1r, a_s2, a_2r = m.valve_areas(y[m.X_V], p)
            q1 = m.orifice(a_s1, y[m.PH] - y[m.P1V], p) - m.orifice(a_1r, y[m.P1V] - params.P_out, p)
            q2 = m.orifice(a_s2, y[m.PH] - y[m.P2V], p) - m.orifice(a_2r, y[m.P2V] - params.P_out, p)
            q_face = p[m.AV2] * y[m.V_V]           # the spool's A_v2 faces (eq. 16) move oil at both valve ends
            m.ladder(y, dy1, p, 1, q1 + q_face, y[m.S1], 1)
            m.ladder(y, dy1, p, 2, q2 - q_face, y[m.S2], 1)
            for i in (m.P1V, m.Q1, m.P2V, m.Q2):
                assert dy1[i] == pytest.approx(dy[i], rel=1e-12)


@pytest.mark.parametrize("line", [1, 2])
def test_ladder_conserves_volume_and_steady_drop_is_hagen_poiseuille(params, packed, line):
    n = 8
    p = packed[n]
    R, C = (p[m.R_1], p[m.C_1]) if line == 1 else (p[m.R_2], p[m.C_2])
    nodes, flows = _line_indices(line, n)
    rng = np.random.default_rng(line)
    y = np.zeros(m.n_state(n))
    y[nodes] = rng.uniform(1e6, 2e7, n)
    y[flows] = rng.uniform(-5e-3, 5e-3, n)
    q_valve = 2.0e-3
    dy = np.zeros_like(y)
    m.ladder(y, dy, p, line, q_valve, 5.0e6, n)
    q_chamber_end = y[flows[-1]] * (1.0 if line == 1 else -1.0)    # towards the chamber
    # the line's stored volume changes by inflow at the valve minus outflow into the chamber
    assert C / n * dy[nodes].sum() == pytest.approx(q_valve - q_chamber_end, rel=1e-12)
    # steady laminar flow Q: the pressure falls linearly, by R·Q in all, whatever N
    Q = 3.0e-3
    sgn = 1.0 if line == 1 else -1.0
    p_valve = 1.5e7
    y = np.zeros(m.n_state(n))
    y[nodes] = p_valve - R * Q * np.arange(n) / n
    y[flows] = sgn * Q
    dy = np.zeros_like(y)
    m.ladder(y, dy, p, line, Q, p_valve - R * Q, n)
    assert R * Q > 1.0e3                                    # a drop well above rounding
    assert np.all(dy[nodes] == 0.0)
    I_cell = (p[m.I_1] if line == 1 else p[m.I_2]) / n
    assert np.max(np.abs(dy[flows])) * I_cell < 1e-8 * p_valve   # the branch balance, to rounding


def test_lossless_eigenfrequencies_are_the_ladders_and_converge_to_the_quarter_wave(params, packed):
    # Lossless line (R = 0) closed at the valve, open on a fixed pressure: the telegrapher line's
    # modes are omega_k = (2k - 1)·pi/(2T), T = sqrt(I·C) = L/c. The N-cell ladder's are exactly
    # omega_k = (2N/T)·sin((2k - 1)·pi/(2(2N + 1))); N = 1 gives the lumped 1/T.
    errors = []
    for n in (1, 2, 4, 8, 16, 32):
        p = packed[n].copy()
        p[m.R_2] = 0.0
        T = math.sqrt(p[m.I_2] * p[m.C_2])
        assert T == pytest.approx(params.L_2 / math.sqrt(params.K_e / params.rho), rel=1e-12)
        lam = np.linalg.eigvals(_ladder_matrix(p, 2, n))
        assert np.max(np.abs(lam.real)) < 1e-6 * np.max(np.abs(lam.imag))
        omega = np.sort(lam.imag[lam.imag > 0])
        k = np.arange(1, n + 1)
        exact_ladder = 2 * n / T * np.sin((2 * k - 1) * math.pi / (2 * (2 * n + 1)))
        np.testing.assert_allclose(omega, exact_ladder, rtol=1e-7)
        errors.append(abs(omega[0] * T - math.pi / 2) / (math.pi / 2))
        if n >= 4:   # the first three modes follow the distributed line
            np.testing.assert_allclose(omega[:3] * T, (2 * k[:3] - 1) * math.pi / 2, rtol=2.5 / n)
    assert errors[0] == pytest.approx(1 - 2 / math.pi, rel=1e-6)     # lumped: 1/T against pi/(2T)
    errors = np.array(errors)
    assert np.all(np.diff(errors) < 0)
    # first order in 1/N (the C/N nodes sit at the valve side of their cells): halving per doubling
    np.testing.assert_allclose(errors[2:-1] / errors[3:], 2.0, rtol=0.1)
    assert errors[-1] < 0.02


def test_lossy_modes_decay_at_the_distributed_lines_rate(packed):
    # With the laminar resistance only, every mode of the telegrapher line decays as exp(-R t/(2I));
    # every cell has the same R/I, so every ladder mode does too, for any N.
    for n in (1, 4, 16):
        p = packed[n]
        lam = np.linalg.eigvals(_ladder_matrix(p, 1, n))
        np.testing.assert_allclose(-lam.real, p[m.R_1] / (2 * p[m.I_1]), rtol=1e-6)


def test_segmented_run_stays_close_to_the_lumped_line():
    # measured (README "Simulator"): v and f move by < 1 % from N = 1 to N = 16
    lumped = simulate(duration=0.5)
    seg = simulate(duration=0.5, overrides={"n_segments": 2})
    assert lumped.success and seg.success, seg.message
    assert seg.integration.y.shape[1] == m.n_state(2)
    a, b = lumped.summary, seg.summary
    assert b["impact_velocity_m_s"]["mean"] == pytest.approx(a["impact_velocity_m_s"]["mean"], rel=0.015)
    assert b["impact_frequency_hz"] == pytest.approx(a["impact_frequency_hz"], rel=0.01)
    assert b["impact_velocity_m_s"]["mean"] != a["impact_velocity_m_s"]["mean"]    # the line did change
    assert set(seg.recording.channel_names) == set(lumped.recording.channel_names)


def test_bad_segment_count_is_refused(params):
    from pipeline.errors import ParameterError

    with pytest.raises(ParameterError, match="n_segments"):
        params.replace(n_segments=0)
    with pytest.raises(ParameterError, match="n_segments"):
        params.replace(n_segments="2.5")


def test_a_spool_grazing_its_stop_rests_there(params):
    """The spool pressed onto stop A while the force on it passes through zero. Decided by the
    sign of the force at the instant, it was freed, pressed back ~1e-13 s later and freed again
    until the integrator gave up (status 6, chattering) at t = 0.433 s of this run."""
    run = simulate(duration=0.45, overrides={"n_segments": 4, "delta": 8e-5})
    assert run.success, run.message
    # the graze ends in rest after at most two repeats, not in a burst of 50 at one instant
    events = run.integration.events
    times = events["time"][events["kind"] == m.EV_VALVE_LOW]
    assert times.size > 10 and np.all(times[3:] - times[:-3] > 1e-6)
    # at rest on stop A with the force pulling it off: freed, unless the stop event is repeating
    y, mode = m.initial_state(params)
    p = m.pack_parameters(params)
    y[m.X_V], y[m.V_V] = 0.0, -1e-9
    y[m.S4], y[m.S3] = y[m.S3] + 1.0e3, y[m.S3]          # 1 kPa across the end areas: towards B
    assert m.valve_force(y, p) > 0.0
    for graze, expected in ((False, m.FREE), (True, m.AT_LOW)):
        yy, mm = y.copy(), mode.copy()
        mm[1] = m.FREE
        m.apply_event(m.EV_VALVE_LOW, 0.0, yy, mm, p, 0.0, graze)
        assert mm[1] == expected and yy[m.X_V] == 0.0 and yy[m.V_V] == 0.0
