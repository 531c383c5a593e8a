"""The stress-wave strike model (eqs. 1-10) against its closed forms."""

import math

import numpy as np
import pytest

from pipeline import load_params
from pipeline.sim.stress_wave import (WaveModel, eq9_as_printed, numeric_rebound_coefficient,
                                      rebound_coefficient, rebound_velocity, reflected_wave,
                                      solve_interface, wave_model)


@pytest.fixture
def model():
    # Table 1 piston with the model-notes' rock stiffness of 1e9 N/m (the shipped K_rock may be
    # calibrated to another value; these checks are about the formulas, not the calibration).
    return wave_model(load_params(overrides={"K_rock": 1.0e9}))


def test_derived_quantities_match_model_notes(model):
    # model-notes: L_h about 0.5 m, c about 5170 m/s, t_h about 0.2 ms, Z about 8e4 N s/m,
    # lambda about 0.8 for K = 1e9 N/m
    assert model.L_h == pytest.approx(0.514, rel=1e-2)
    assert model.c == pytest.approx(5172, rel=1e-3)
    assert model.t_h == pytest.approx(1.99e-4, rel=1e-2)
    assert model.Z == pytest.approx(7.97e4, rel=1e-2)
    assert model.lam == pytest.approx(0.80, rel=1e-2)
    # Z t_h = 2 m_p: the incident pulse carries exactly the piston's momentum
    assert model.Z * model.t_h == pytest.approx(2 * model.m_p, rel=1e-12)


def test_numeric_interface_matches_eq8(model):
    v = 10.0
    t, u, force, q_r = solve_interface(v, model, n_steps=4000)
    exact = reflected_wave(t, v, model)
    # away from the jump of P_r at t_h, Q_r agrees with the closed form of eq. 8
    mask = np.abs(t - model.t_h) > 2 * (t[1] - t[0])
    err = np.max(np.abs(q_r[mask] - exact[mask])) / (model.Z * v)
    assert err < 1e-8
    # F = K u while loading; u_max at t_h
    i_h = np.searchsorted(t, model.t_h)
    assert np.argmax(u) == pytest.approx(i_h, abs=1)


@pytest.mark.parametrize("lam,gamma", [(0.8, 1.5), (0.5, 1.0), (2.0, 1.5), (1.2, 6.0)])
def test_rebound_closed_form_matches_numeric(lam, gamma):
    m_p, area, E, rho = 7.93, math.pi / 4 * 0.05**2, 2.1e11, 7850.0
    Z = area * math.sqrt(E * rho)
    K = Z**2 / (m_p * lam)
    model = WaveModel(m_p, area, E, rho, K, gamma)
    assert model.lam == pytest.approx(lam)
    closed = rebound_coefficient(lam=lam, gamma=gamma)
    numeric = numeric_rebound_coefficient(model, n_steps=2000)
    assert numeric == pytest.approx(closed, rel=1e-5)


def test_elastic_rock_returns_everything():
    # gamma = 1: unloading retraces loading, no energy lost, full rebound
    assert rebound_coefficient(lam=0.8, gamma=1.0) == pytest.approx(1.0)


def test_rebound_convergence_under_step_refinement(model):
    exact = rebound_coefficient(lam=model.lam, gamma=model.gamma)
    errors = [abs(numeric_rebound_coefficient(model, n_steps=n) - exact) for n in (100, 200, 400)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-5


def test_rebound_velocity_is_positive_and_linear():
    p = load_params(overrides={"K_rock": 1.0e9})
    e = rebound_coefficient(p)
    assert 0 < e < 1
    assert rebound_velocity(-10.0, p) == pytest.approx(10.0 * e)
    assert rebound_velocity(5.0, p) == pytest.approx(5.0 * e)


def test_softer_rock_rebounds_less():
    values = [rebound_coefficient(lam=lam, gamma=1.5) for lam in (0.5, 1.0, 2.0, 4.0)]
    assert all(a > b for a, b in zip(values, values[1:]))


def test_eq9_as_printed_is_only_a_cross_check():
    # The printed eq. 9 is garbled (errata); it lands in the same range but is not the model.
    lam, gamma = 0.8, 1.5
    printed = eq9_as_printed(lam, gamma)
    ours = rebound_coefficient(lam=lam, gamma=gamma)
    assert 0.0 < printed < 1.0
    assert abs(printed - ours) / ours < 0.25
