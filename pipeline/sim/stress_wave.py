"""Stress-wave model of the strike: the rebound velocity of the piston (eqs. 1-10).

The piston (length L_h, wave impedance Z) strikes a shank of equal impedance
(Z_h = Z_q = Z), so the incident wave is a rectangular pulse of force
P_r = Z·v_pp/2 lasting t_h = 2·L_h/c (eqs. 2-3). At the bit-rock interface the
incident and reflected waves superpose (eq. 5), F = P_r + Q_r and
du/dt = (P_r - Q_r)/Z, with the bilinear force-penetration law of eq. 4:
F = K·u while loading and F = F_max - gamma·K·(u_max - u) while unloading.
Eliminating Q_r gives the interface equation

    Z·du/dt = 2·P_r(t) - F(u)                                          (eqs. 5-7)

whose solution for the linear law is eq. 8, with the exponent -(K/Z)·t (the
errata: the printed -(K/2)·t is dimensionally wrong).

Rebound by momentum balance
---------------------------
The rock's force is the only external force on the piston-shank system. The
incident wave carries the impulse ∫P_r dt = Z·v_pp·t_h/2 = m_p·v_pp (because
Z·t_h = 2·A·rho·L_h = 2·m_p), which is exactly the piston's momentum: the
piston stops when the incident wave has left it. The reflected wave then passes
back into the piston (equal impedances, no reflection at the interface) and
gives it the rebound momentum

    m_p · xdot_p(0) = ∫ Q_r dt.

For the linear law this integral has the closed form

    xdot_p(0) / v_pp = 1 - lambda·(1 - exp(-2/lambda))·(1 - 1/gamma),   lambda = Z²/(m_p·K)   (eq. 10)

which :func:`rebound_coefficient` returns. A tensile net reflection (a
negative value) cannot pull the piston forward through the contact, so the
coefficient is clipped at 0. The printed eq. 9 is garbled (errata); it is
evaluated as printed by :func:`eq9_as_printed` for comparison only.

Sign convention: the strike is at x_p = 0 with xdot_p = -v_pp < 0; the
rebound velocity xdot_p(0) is positive (return direction).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["WaveModel", "wave_model", "reflected_wave", "solve_interface", "rebound_coefficient",
           "rebound_velocity", "numeric_rebound_coefficient", "eq9_as_printed"]


class WaveModel:
    """Derived quantities of the strike (eq. 3 and eq. 10).

    Parameters
    ----------
    m_p : float
        Piston mass, kg.
    area : float
        Piston cross-section used for the wave impedance, m².
    E : float
        Young's modulus of the steel, Pa.
    rho : float
        Density of the steel, kg/m³.
    K : float
        Bit-rock load stiffness, N/m.
    gamma : float
        Unload coefficient (>= 1).
    """

    def __init__(self, m_p, area, E, rho, K, gamma):
        self.m_p, self.area, self.E, self.rho, self.K, self.gamma = m_p, area, E, rho, K, gamma
        self.c = math.sqrt(E / rho)                      # eq. 3, wave speed, m/s
        self.Z = area * math.sqrt(E * rho)               # eq. 3, wave impedance, N s/m
        self.L_h = m_p / (rho * area)                    # piston length from its mass, m
        self.t_h = 2.0 * self.L_h / self.c               # eq. 3, incident-wave duration, s
        self.lam = self.Z ** 2 / (m_p * K)               # eq. 10

    def __repr__(self):
        return (f"<WaveModel Z={self.Z:.4g} N s/m, c={self.c:.5g} m/s, L_h={self.L_h:.4g} m, "
                f"t_h={self.t_h * 1e3:.4g} ms, lambda={self.lam:.4g}>")


def wave_model(params) -> WaveModel:
    """:class:`WaveModel` for a :class:`~pipeline.params.DrillParams` (area π/4·d_p2²)."""
    area = math.pi / 4.0 * params.d_p2 ** 2
    return WaveModel(params.m_p, area, params.E_s, params.rho_s, params.K_rock, params.gamma)


def reflected_wave(t, v_pp, model: WaveModel):
    """Reflected wave Q_r(t) at the bit-rock interface for the linear law (eq. 8, corrected).

    Parameters
    ----------
    t : array_like
        Time since the incident wave reached the interface, s.
    v_pp : float
        Impact velocity (magnitude), m/s.
    model : WaveModel

    Returns
    -------
    ndarray
        Q_r in N (positive = compressive, pushes the piston back).
    """
    t = np.asarray(t, dtype=float)
    Z, K, g, th = model.Z, model.K, model.gamma, model.t_h
    loading = 0.5 * Z * v_pp - Z * v_pp * np.exp(-K / Z * t)
    f_max = Z * v_pp * (1.0 - math.exp(-K / Z * th))
    unloading = f_max * np.exp(-g * K / Z * (t - th))
    return np.where(t <= th, loading, unloading)


def solve_interface(v_pp, model: WaveModel, force_law=None, n_steps: int = 4000, t_end=None):
    """Integrate the bit-rock interface equation Z·du/dt = 2·P_r − F(u) numerically.

    The loading branch holds while du/dt > 0; unloading starts at the maximum
    penetration (for the rectangular incident wave, at t = t_h, as eq. 7
    assumes). The scheme is classical RK4 on a uniform grid with the grid
    point placed on t_h, where the incident wave ends.

    Parameters
    ----------
    v_pp : float
        Impact velocity (magnitude), m/s.
    model : WaveModel
    force_law : callable, optional
        ``force_law(u, u_max, f_max, loading) -> F``; defaults to the bilinear law of eq. 4.
    n_steps : int
        Steps over the loading phase; the unloading phase uses the same step.
    t_end : float, optional
        End of integration, s; default t_h + 30·Z/(gamma·K), long after the unloading decays.

    Returns
    -------
    t, u, F, Q_r : ndarray
        Time (s), penetration (m), interface force (N), reflected wave (N).
    """
    Z, K, g, th = model.Z, model.K, model.gamma, model.t_h
    if force_law is None:
        def force_law(u, u_max, f_max, loading):
            return K * u if loading else max(f_max - g * K * (u_max - u), 0.0)   # eq. 4
    if t_end is None:
        t_end = th + 30.0 * Z / (g * K)
    dt = th / n_steps
    n_total = int(math.ceil(t_end / dt))
    t = np.arange(n_total + 1) * dt
    u = np.zeros(n_total + 1)
    force = np.zeros(n_total + 1)
    p_inc = 0.5 * Z * v_pp                                                     # eq. 2

    state = {"loading": True, "u_max": 0.0, "f_max": 0.0}

    def rhs(ti, ui, incident_on):
        p_r = p_inc if incident_on else 0.0
        return (2.0 * p_r - force_law(ui, state["u_max"], state["f_max"], state["loading"])) / Z

    for i in range(n_total):
        incident_on = i < n_steps                      # the pulse covers [0, t_h)
        ti, ui = t[i], u[i]
        k1 = rhs(ti, ui, incident_on)
        k2 = rhs(ti + dt / 2, ui + dt / 2 * k1, incident_on)
        k3 = rhs(ti + dt / 2, ui + dt / 2 * k2, incident_on)
        k4 = rhs(ti + dt, ui + dt * k3, incident_on)
        u_next = ui + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if state["loading"] and u_next < ui:           # maximum penetration passed: unload
            state["loading"] = False
            state["u_max"] = ui
            state["f_max"] = force_law(ui, ui, 0.0, True)
            k1 = rhs(ti, ui, incident_on)
            k2 = rhs(ti + dt / 2, ui + dt / 2 * k1, incident_on)
            k3 = rhs(ti + dt / 2, ui + dt / 2 * k2, incident_on)
            k4 = rhs(ti + dt, ui + dt * k3, incident_on)
            u_next = ui + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        u[i + 1] = u_next
        force[i + 1] = force_law(u_next, state["u_max"], state["f_max"], state["loading"])
    incident = np.where(t < th, p_inc, 0.0)
    # At t = 0 the wave has just arrived: F = 0, Q_r = -P_r (eq. 6's initial condition).
    q_r = force - incident
    return t, u, force, q_r


def numeric_rebound_coefficient(model: WaveModel, n_steps: int = 4000, force_law=None) -> float:
    """Rebound coefficient from the numerical solution of the interface equation.

    The reflected impulse is ∫Q_r dt = ∫F dt − ∫P_r dt; F is continuous (trapezoid rule)
    and ∫P_r dt = Z·v·t_h/2 exactly, so the jump of P_r at t_h costs no accuracy.
    """
    v = 1.0
    t, u, force, _ = solve_interface(v, model, force_law=force_law, n_steps=n_steps)
    impulse = np.trapezoid(force, t) - 0.5 * model.Z * v * model.t_h
    return max(impulse / (model.m_p * v), 0.0)


def rebound_coefficient(params=None, *, lam=None, gamma=None) -> float:
    """Rebound velocity over impact velocity for the linear bit-rock law (closed form).

    Either ``params`` (a DrillParams) or both ``lam`` and ``gamma``.

    Returns
    -------
    float
        xdot_p(0) / v_pp, clipped at 0 (dimensionless).
    """
    if params is not None:
        model = wave_model(params)
        lam, gamma = model.lam, model.gamma
    e = 1.0 - lam * (1.0 - math.exp(-2.0 / lam)) * (1.0 - 1.0 / gamma)
    return max(e, 0.0)


def rebound_velocity(v_impact, params):
    """Rebound velocity xdot_p(0) > 0 in m/s for an impact at ``v_impact`` (magnitude, m/s)."""
    return rebound_coefficient(params) * np.abs(v_impact)


def eq9_as_printed(lam: float, gamma: float) -> float:
    """Eq. 9 evaluated exactly as printed (garbled by extraction, errata): xdot_p(0)/v_pp.

    Kept only as a cross-check of :func:`rebound_coefficient`; see the README for the comparison.
    """
    if lam <= 1.25:
        return (lam / (2 * gamma)) * ((2 / lam - 1.6) * gamma + 4 * gamma * (math.exp(-2 / lam) - math.exp(-1.6))
                                      + 2 * (1 - math.exp(-2 / lam)) * (1 - math.exp(-1.6 * gamma)))
    return (lam / (2 * gamma)) * (math.exp(-2 * gamma / lam) - 1) * (2 * (math.exp(-2 / lam) - 1) * (1 - gamma)
                                                                    - 2 * gamma / lam)
