"""The percussion-unit model of Ma et al. 2019: state, right-hand side, events (no integrator here).

The model is a hybrid ODE. Its continuous part is ``dy/dt = rhs(t, y, mode, p)``;
its discrete part is a set of event functions (strike, end stops, release from a
stop) and the state resets they trigger. :mod:`pipeline.sim.integrator` integrates
it; :mod:`pipeline.sim.simulate` turns the result into a recording and a summary.

State vector ``y`` (SI), see :data:`STATE_NAMES`::

    0 x_p   piston position, m (grows in the return direction; strike at 0)
    1 v_p   piston velocity, m/s
    2 x_v   spool position, m (0: position A, supply -> pipeline 1; s_v: position B)
    3 v_v   spool velocity, m/s
    4 P1    front chamber C_v1          } "pressure-like" states: the pressure is
    5 P2    rear chamber C_v2           } max(y, p_cav); a value below p_cav
    6 P3    valve left chamber C_v3     } measures the vapour void,
    7 P4    valve right chamber C_v4    } void volume = (p_cav - y) V / K_e
    8 P5    valve damping chamber C_v5  } (cavitation floor, see void_rate)
    9 P6    valve damping chamber C_v6  } (with entrained air: V / K_eff(p_cav))
    10 P1v  pipeline 1 pressure at the valve end (P'_1 of eq. 25), Pa
    11 Q_1  pipeline 1 flow, valve -> front chamber (Q_p1 of eq. 13), m^3/s
    12 P2v  pipeline 2 pressure at the valve end (P'_2), Pa
    13 Q_2  pipeline 2 flow, rear chamber -> valve (Q_p2 of eq. 14), m^3/s
    14 P_h  supply node = impact accumulator oil pressure, Pa

With ``n_segments`` = N > 1 (``[pipelines]``) each pipeline is a ladder of N
segments (:func:`state_names`), and 4·(N−1) states follow the 15 above::

    15 ...          pipeline 1 interior node pressures P1v_1 .. P1v_{N-1} (valve end first), Pa
    15 + (N-1) ...  pipeline 1 flows Q_1_0 .. Q_1_{N-2} (valve-side segments), m^3/s
    15 + 2(N-1) ... pipeline 2 interior node pressures P2v_1 .. P2v_{N-1}, Pa
    15 + 3(N-1) ... pipeline 2 flows Q_2_0 .. Q_2_{N-2}, m^3/s

P1v / P2v stay the valve-end nodes and Q_1 / Q_2 the chamber-end flows (the
flows of eqs. 13-14), so N = 1 is the 15-state model.

Discrete mode ``mode = [piston_mode, valve_mode]``: 0 free, 1 resting at the lower
stop (piston on the shank, x_p = 0; spool at x_v = 0), 2 resting at the upper stop
(piston at its rear buffer x_p = s_p; spool at x_v = s_v). A body at rest stays
there while the net force presses it on the stop and is released by an event
when the force changes sign.

Topology (chosen where the paper is silent; each choice is documented in
``pipeline/data/drill_default.toml`` and the README "Simulator"):

* Supply: pump flow ``Q_in`` into the supply node (accumulator, eqs. 23-24, in the
  integrated isentropic form P·V^1.4 = const) with a relief valve cracking at
  ``P_in`` (linear, full pump flow at ``P_in + relief_override``).
* Four-way spool (eq. 22): position A (x_v = 0) connects supply -> pipeline 1 and
  pipeline 2 -> return; position B (x_v = s_v) the reverse. Each metering edge
  opens by (x - s_v/2 - overlap) on the circumference pi·d_v4 (A_t = pi·d_v4·l).
* Pipelines (eqs. 25-26, errata-corrected C and I): a capacitive node at the valve
  end and an R-I branch to the chamber, the same structure for both lines. With
  ``n_segments`` = N the line is N such cells in series (an L-ladder): nodes of
  C/N at the valve end and at N−1 interior points, each followed by an R/N-I/N
  branch, the last one ending on the chamber. N = 1 is eq. 25; N -> inf is the
  distributed (telegrapher) line of total R, I, C.
* Signal ports C3/C4 (eqs. 13-14, 22): three-way, piston-controlled. The valve right
  chamber C_v4 sees the front chamber once x_p >= x_3 (C3 = 1) and the return
  once x_p <= x_3 - land_3; the left chamber C_v3 sees the rear chamber once
  x_p <= x_4 (C4 = 1) and the return once x_p >= x_4 + land_4. (With the printed
  two-way C3/C4 the control chambers would be sealed while the spool moves: a
  hydraulic lock.)
* Entrained air (optional, ``air_fraction`` > 0; not in the paper): every oil volume
  (chambers, pipeline nodes, supply node) has the pressure-dependent bulk modulus
  K_eff(P) of oil with undissolved air (:func:`stiffness_ratio`); 0 is the paper's K_e.
  ``air_volumes`` (diagnostic) restricts the air to one group of volumes (:func:`stiffness_ratio_in`).
* Damping chambers C_v5/C_v6 (eqs. 20-21): area A_v3 in both the force (eq. 16)
  and the volume equations (eq. 20-21 print A_v2, which would not conserve energy),
  draining to the return through the clearance delta (eq. 22).
* Spool faces A_v2 (eq. 16): the faces on which P1v and P2v push the spool displace
  oil at the pipelines' valve ends, +A_v2·v_v into pipeline 1 and −A_v2·v_v from
  pipeline 2 (not printed; without it the force A_v2·(P2v − P1v) does unpaid work).
* Below the cavitation floor a chamber's rate adds (p_cav − y)·(dV/dt)/V
  (:func:`void_rate`), so the void grows by exactly the oil a moving chamber misses.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

STATE_NAMES = ("x_p", "v_p", "x_v", "v_v", "P1", "P2", "P3", "P4", "P5", "P6",
               "P1v", "Q_1", "P2v", "Q_2", "P_h")
N_STATE = len(STATE_NAMES)
(X_P, V_P, X_V, V_V, S1, S2, S3, S4, S5, S6, P1V, Q1, P2V, Q2, PH) = range(N_STATE)
#: states whose pressure is floored at p_cav (index -> chamber name)
FLOORED = (S1, S2, S3, S4, S5, S6, P1V, P2V)
#: first state of the segmented pipelines' extra states (n_segments > 1)
EXTRA = N_STATE


def n_state(n_segments: int) -> int:
    """Length of the state vector for pipelines of ``n_segments`` segments each."""
    return N_STATE + 4 * (int(n_segments) - 1)


def segments_of(n_states: int) -> int:
    """Segments per pipeline of a state vector of length ``n_states`` (inverse of :func:`n_state`)."""
    n = (int(n_states) - N_STATE) // 4 + 1
    if n < 1 or n_state(n) != n_states:
        raise ValueError(f"a state vector of length {n_states} is not 15 + 4·(n_segments − 1)")
    return n


def state_names(n_segments: int = 1) -> tuple:
    """Names of the states for pipelines of ``n_segments`` segments (see the module docstring)."""
    n = int(n_segments)
    extra = ([f"P1v_{j}" for j in range(1, n)] + [f"Q_1_{k}" for k in range(n - 1)]
             + [f"P2v_{j}" for j in range(1, n)] + [f"Q_2_{k}" for k in range(n - 1)])
    return STATE_NAMES + tuple(extra)


def segment_state_kinds(n_segments: int = 1) -> tuple:
    """For each state of :func:`state_names`: "pressure" or "flow" for pipeline states, else the name."""
    kinds = []
    for name in state_names(n_segments):
        if name.startswith(("P1v", "P2v")):
            kinds.append("pressure")
        elif name.startswith(("Q_1", "Q_2")):
            kinds.append("flow")
        else:
            kinds.append(name)
    return tuple(kinds)

# --- packed parameter vector (indices) -------------------------------------------------------
_PARAM_NAMES = (
    "m_p", "A1", "A2", "K_p", "c_f1", "c_f2", "c_f0", "v_friction", "V_10", "V_20", "s_p",
    "g_l1", "g_l2", "g_l3", "g_l4", "K_e", "rho", "C_q", "p_transition", "p_cav",
    "m_v", "A_v1", "A_v2", "A_v3", "K_v", "V_30", "V_40", "V_50", "V_60", "g_d5", "g_d6",
    "s_v", "overlap_supply", "overlap_return", "edge_smoothing", "port_circumference",
    "x_3", "land_3", "r_3", "x_4", "land_4", "r_4",
    "R_1", "I_1", "C_1", "R_2", "I_2", "C_2",
    "Q_in", "P_in", "relief_override", "ripple_amplitude", "ripple_frequency",
    "P_h0_abs", "V_H0", "V_supply", "P_out", "p_atm", "v_rest", "valve_restitution", "n_segments",
    "air_fraction", "p_air_ref_abs", "air_polytropic_index", "air_volumes",
)
NP = len(_PARAM_NAMES)
(M_P, A1, A2, K_P, CF1, CF2, CF0, V_FRIC, V10, V20, S_P,
 GL1, GL2, GL3, GL4, K_E, RHO, C_Q, P_T, P_CAV,
 M_V, AV1, AV2, AV3, K_V, V30, V40, V50, V60, GD5, GD6,
 S_V, OV_S, OV_R, EDGE_EPS, PORT_CIRC,
 X_3, LAND_3, R_3, X_4, LAND_4, R_4,
 R_1, I_1, C_1, R_2, I_2, C_2,
 Q_IN, P_IN, RELIEF_DP, RIP_A, RIP_F,
 PH0_ABS, VH0, V_SUP, P_OUT, P_ATM, V_REST, E_V, N_SEG,
 AIR, P_AIR0, N_AIR, AIR_WHERE) = range(NP)

#: oil-volume groups that carry the entrained air (``air_volumes``), bits of the packed AIR_WHERE
AIR_FRONT, AIR_LINE_1, AIR_LINE_2, AIR_SUPPLY, AIR_REAR, AIR_VALVE = 1, 2, 4, 8, 16, 32
AIR_VOLUME_GROUPS = {"all": 63, "chambers": AIR_FRONT | AIR_REAR | AIR_VALVE, "front_chamber": AIR_FRONT,
                     "rear_chamber": AIR_REAR, "piston_chambers": AIR_FRONT | AIR_REAR,
                     "valve_chambers": AIR_VALVE, "pipeline_1": AIR_LINE_1, "pipeline_2": AIR_LINE_2,
                     "pipelines": AIR_LINE_1 | AIR_LINE_2, "rear_side": AIR_REAR | AIR_LINE_2,
                     "supply": AIR_SUPPLY}

#: a stop event this soon (s) after the same one is a graze (:func:`apply_event`): far below any
#: physical contact time here (the spool's stop-to-stop time is ~2 ms, a step is >= ~1e-9 s)
GRAZE_TIME = 1e-9

# event indices
EV_STRIKE, EV_PISTON_REAR, EV_VALVE_LOW, EV_VALVE_HIGH, EV_PISTON_RELEASE, EV_VALVE_RELEASE = range(6)
N_EVENTS = 6
EVENT_NAMES = ("strike", "piston_rear_stop", "valve_stop_A", "valve_stop_B", "piston_release",
               "valve_release")
FREE, AT_LOW, AT_HIGH = 0, 1, 2


def pack_parameters(params) -> np.ndarray:
    """Flatten a :class:`~pipeline.params.DrillParams` into the model's parameter vector.

    Derived quantities are computed here (eq. 12, 15, 17, 22, 26), so the
    right-hand side does only arithmetic.

    Parameters
    ----------
    params : DrillParams

    Returns
    -------
    ndarray, shape (NP,)
    """
    from ..errors import ParameterError

    p = params
    mu = p.mu
    c_f1, c_f2, c_f0 = p.seal_coefficients                                   # eq. 12
    leak = lambda d, h, L: math.pi * d * h ** 3 / (12.0 * mu * L)            # eq. 15, m^3/(s Pa)
    A_v1 = math.pi / 4 * p.d_v1 ** 2                                          # eq. 17
    A_v2 = math.pi / 4 * (p.d_v2 ** 2 - p.d_v1 ** 2)
    A_v3 = math.pi / 4 * (p.d_v4 ** 2 - p.d_v2 ** 2)
    # annular areas must be positive and the return below the supply, or the model has no meaning
    # (it ran without a strike and reported "no steady state ... simulate longer")
    # (the piston's A1 and A2 are checked by DrillParams itself: the analysis needs them too)
    for small, large, area in (("d_v1", "d_v2", "the spool's holding area A_v2 (eq. 17)"),
                               ("d_v2", "d_v4", "the spool's damping area A_v3 (eq. 20-21)")):
        if p[small] >= p[large]:
            raise ParameterError(f"{small} = {p[small]:g} m must be smaller than {large} = {p[large]:g} m: "
                                 f"{area} = pi/4 ({large}^2 - {small}^2) is not positive.")
    if p.P_out >= p.P_in:
        raise ParameterError(f"P_out = {p.P_out:g} Pa (return back pressure) must be below the supply pressure "
                             f"P_in = {p.P_in:g} Pa, or no oil drives the piston.")
    K_v = (math.pi * mu / math.sqrt(1.0 - p.epsilon ** 2)
           * (p.d_v1 * (p.l_v1 + p.l_v10) / p.h_5 + p.d_v2 * (p.l_v2 + p.l_v9) / p.h_6))
    g_d5 = math.pi * p.d_v4 * p.delta ** 3 / (12.0 * mu * p.l_v3)           # eq. 22, Q_l5
    g_d6 = math.pi * p.d_v4 * p.delta ** 3 / (12.0 * mu * p.l_v8)           # eq. 22, Q_l6

    def line(d, L):                                                            # eq. 26 (errata)
        R = 128.0 * mu * L / (math.pi * d ** 4)
        C = math.pi * d ** 2 * L / (4.0 * p.K_e)
        I = 4.0 * p.rho * L / (math.pi * d ** 2)
        return R, C, I

    n_seg = p.n_segments
    if isinstance(n_seg, bool) or not isinstance(n_seg, int) or n_seg < 1:
        raise ParameterError(f"n_segments = {n_seg!r}: give a whole number of pipeline segments >= 1 "
                             "(1 = the lumped line of eq. 25).")
    R_1, C_1, I_1 = line(p.d_1, p.L_1)
    R_2, C_2, I_2 = line(p.d_2, p.L_2)
    if p.V_20 - p.A2 * p.s_p <= 0:
        raise ParameterError(f"Rear chamber volume V_20 = {p.V_20:g} m^3 is used up before the piston reaches "
                             f"its rear stop s_p = {p.s_p:g} m (A2·s_p = {p.A2 * p.s_p:g} m^3); "
                             "increase V_20 or reduce s_p.")
    if p.x_4 + p.land_4 >= p.x_3 + 0.5 * p.s_p:
        pass  # allowed: ports may overlap in travel; only geometry below is required
    if p.air_fraction > 0 and p.p_cav + p.p_atm <= 0:
        raise ParameterError(f"With entrained air (air_fraction = {p.air_fraction:g}) the cavitation floor must "
                             f"be above absolute zero: p_cav + p_atm = {p.p_cav + p.p_atm:g} Pa; raise p_cav.")
    if p.air_fraction > 0 and p.air_reference_pressure + p.p_atm <= 0:
        raise ParameterError(f"air_reference_pressure = {p.air_reference_pressure:g} Pa gauge is at or below "
                             "absolute zero; give the gauge pressure at which air_fraction is measured.")
    air_where = AIR_VOLUME_GROUPS.get(getattr(p, "air_volumes", "all"))
    if air_where is None:
        raise ParameterError(f"air_volumes = {p.air_volumes!r}: give one of {', '.join(AIR_VOLUME_GROUPS)}.")
    half = 0.5 * p.s_v
    if p.overlap_supply >= half or p.overlap_return >= half:
        raise ParameterError(f"Valve overlaps ({p.overlap_supply:g}, {p.overlap_return:g} m) must be smaller "
                             f"than half the spool stroke s_v/2 = {half:g} m, or a port never opens.")
    values = dict(
        m_p=p.m_p, A1=p.A1, A2=p.A2, K_p=p.K_p, c_f1=c_f1, c_f2=c_f2, c_f0=c_f0,
        v_friction=p.v_friction, V_10=p.V_10, V_20=p.V_20, s_p=p.s_p,
        g_l1=leak(p.d_p1, p.h_1, p.L_p1), g_l2=leak(p.d_p2, p.h_2, p.L_p2),
        g_l3=leak(p.d_p3, p.h_3, p.L_p3), g_l4=leak(p.d_p4, p.h_4, p.L_p4),
        K_e=p.K_e, rho=p.rho, C_q=p.C_q, p_transition=p.p_transition, p_cav=p.p_cav,
        m_v=p.m_v, A_v1=A_v1, A_v2=A_v2, A_v3=A_v3, K_v=K_v,
        V_30=p.V_3_dead + A_v1 * p.s_v, V_40=p.V_4_dead,
        V_50=p.V_5_dead + A_v3 * p.s_v, V_60=p.V_6_dead, g_d5=g_d5, g_d6=g_d6,
        s_v=p.s_v, overlap_supply=p.overlap_supply, overlap_return=p.overlap_return,
        edge_smoothing=p.edge_smoothing, port_circumference=math.pi * p.d_v4,
        x_3=p.x_3, land_3=p.land_3, r_3=0.5 * p.d_port3, x_4=p.x_4, land_4=p.land_4, r_4=0.5 * p.d_port4,
        R_1=R_1, I_1=I_1, C_1=C_1, R_2=R_2, I_2=I_2, C_2=C_2,
        Q_in=p.Q_in, P_in=p.P_in, relief_override=p.relief_override,
        ripple_amplitude=p.ripple_amplitude, ripple_frequency=p.ripple_frequency,
        P_h0_abs=p.P_h0 + p.p_atm, V_H0=p.V_H0, V_supply=p.V_supply, P_out=p.P_out, p_atm=p.p_atm,
        v_rest=p.v_rest, valve_restitution=p.valve_restitution, n_segments=n_seg,
        air_fraction=p.air_fraction, p_air_ref_abs=p.air_reference_pressure + p.p_atm,
        air_polytropic_index=p.air_polytropic_index, air_volumes=air_where,
    )
    return np.array([float(values[n]) for n in _PARAM_NAMES])


def parameter_index(name: str) -> int:
    """Index of ``name`` in the packed parameter vector."""
    return _PARAM_NAMES.index(name)


# --- elementary laws --------------------------------------------------------------------------
@njit(cache=True, inline="always")
def orifice(area, dp, p):
    """Orifice flow of eq. 22, Q = C_q·A·sqrt(2|Δp|/rho)·sgn(Δp), m^3/s.

    Regularised below ``p_transition`` (laminar region: Q linear in Δp) so that
    the flow is smooth through Δp = 0: Q = C_q·A·sqrt(2/rho)·Δp/(Δp² + p_t²)^(1/4).
    """
    return p[C_Q] * area * math.sqrt(2.0 / p[RHO]) * dp / (dp * dp + p[P_T] * p[P_T]) ** 0.25


@njit(cache=True, inline="always")
def smooth_pos(u, eps):
    """max(u, 0) rounded over ``eps`` (a closed land keeps a leakage opening ~eps²/4|u|)."""
    return 0.5 * (u + math.sqrt(u * u + eps * eps))


@njit(cache=True, inline="always")
def hole_area(depth, r):
    """Uncovered area of a round port of radius ``r`` whose edge is passed by ``depth``, m²."""
    if depth <= 0.0:
        return 0.0
    if depth >= 2.0 * r:
        return math.pi * r * r
    a = r - depth
    return r * r * math.acos(a / r) - a * math.sqrt(2.0 * r * depth - depth * depth)


@njit(cache=True, inline="always")
def floored(s, p):
    """Pressure of a chamber state: the cavitation floor p_cav bounds it from below."""
    return s if s > p[P_CAV] else p[P_CAV]


@njit(cache=True, inline="always")
def stiffness_ratio(P, p):
    """K_eff(P) / K_e of oil carrying entrained (undissolved) air; exactly 1.0 without air.

    A parcel of oil of unit volume at the reference pressure p_0 (absolute) holds a volume
    fraction ``air_fraction`` = α of free air, the rest liquid of constant bulk modulus K_e.
    At absolute pressure p_a = P + p_atm the liquid occupies φ_l = (1 − α)·exp(−(p_a − p_0)/K_e)
    (constant K_e, the model without air) and the air, compressed polytropically with index n
    (1 isothermal, 1.4 adiabatic) and neither dissolving nor coming out of solution,
    φ_a = α·(p_0/p_a)^(1/n). The mixture's tangent bulk modulus is

        K_eff = −φ·dp/dφ = (φ_l + φ_a) / (φ_l/K_e + φ_a/(n·p_a)),   φ = φ_l + φ_a,

    the no-dissolution form of the air-in-oil models reviewed by Gholizadeh, Burton &
    Schoenau, "Fluid bulk modulus: comparison of low pressure models", Int. J. Fluid Power
    13(1), 2012; with φ_l ≈ 1 − α it is Merritt's gas-in-liquid form), as in the
    entrained-air fluids of lumped hydraulic simulators (Amesim, Simscape).
    Every oil volume of the model, of mixture with the same α at p_0, then obeys
    dP/dt = K_eff(P)/V·(ΣQ − dV/dt). ``P`` is the floored pressure: below the cavitation floor
    the vapour void is accounted at K_eff(p_cav), so the right-hand side stays continuous there.
    """
    a = p[AIR]
    if a == 0.0:
        return 1.0
    n = p[N_AIR]
    pa = P + p[P_ATM]
    p0 = p[P_AIR0]
    ke = p[K_E]
    phi_l = (1.0 - a) * math.exp(-(pa - p0) / ke)
    phi_a = a * p0 / pa if n == 1.0 else a * (p0 / pa) ** (1.0 / n)    # isothermal: no pow
    return (phi_l + phi_a) / (phi_l + phi_a * ke / (n * pa))


@njit(cache=True, inline="always")
def stiffness_ratio_in(P, p, group):
    """:func:`stiffness_ratio` for an oil volume of ``group`` (AIR_FRONT, AIR_LINE_1, ...):
    1.0 if ``air_volumes`` puts no air there (a diagnostic switch; "all" is the mixture everywhere)."""
    if p[AIR] == 0.0 or (int(p[AIR_WHERE]) & group) == 0:
        return 1.0
    return stiffness_ratio(P, p)


@njit(cache=True, inline="always")
def void_rate(s, dV, V, p):
    """Extra state rate of a chamber below the floor, Pa/s: (p_cav − s)·(dV/dt)/V.

    Below p_cav the state ``s`` keeps the vapour void V_void = (p_cav − s)·V/K (K the
    oil's stiffness at the floor), and dV_void/dt = dV/dt − ΣQ. With dV/dt = ``dV`` and
    the chamber volume ``V`` changing, K/V·(ΣQ − dV/dt) alone holds V_void exact only at
    constant volume; this term makes it exact. Zero at and above the floor, so the
    right-hand side stays continuous there.
    """
    if s >= p[P_CAV]:
        return 0.0
    return (p[P_CAV] - s) * dV / V


@njit(cache=True, inline="always")
def line_flow_rate(p_from, p_to, q, R, I):
    """dQ/dt of a pipeline's R-I branch (eq. 25): I·dQ/dt = p_from - p_to - R·Q, m^3/s²."""
    return (p_from - p_to - R * q) / I


@njit(cache=True, inline="always")
def line_node(line, j, n_seg):
    """State index of node ``j`` (0 = valve end) of pipeline ``line`` (1 or 2) of ``n_seg`` segments."""
    if j == 0:
        return P1V if line == 1 else P2V
    return EXTRA + (line - 1) * 2 * (n_seg - 1) + j - 1


@njit(cache=True, inline="always")
def line_branch(line, k, n_seg):
    """State index of the flow of segment ``k`` (0 = valve side, n_seg − 1 = chamber side) of ``line``."""
    if k == n_seg - 1:
        return Q1 if line == 1 else Q2
    return EXTRA + (line - 1) * 2 * (n_seg - 1) + (n_seg - 1) + k


@njit(cache=True)
def ladder(y, dy, p, line, q_valve, p_chamber, n_seg):
    """Derivatives of a pipeline discretised into ``n_seg`` R-C-I cells (eqs. 25-26 per cell).

    Cell k has a node of capacitance C/n at its valve side and an R/n-I/n branch
    towards the chamber; node 0 is the valve end (inflow ``q_valve`` from the
    spool, m^3/s), the last branch ends on the chamber pressure ``p_chamber``.
    Pipeline 1's flows are positive towards the front chamber, pipeline 2's
    towards the valve (out of the rear chamber), as Q_1 and Q_2.
    """
    if line == 1:
        R, I, C = p[R_1] / n_seg, p[I_1] / n_seg, p[C_1] / n_seg
        sgn = 1.0
        group = AIR_LINE_1
    else:
        R, I, C = p[R_2] / n_seg, p[I_2] / n_seg, p[C_2] / n_seg
        sgn = -1.0
        group = AIR_LINE_2
    q_prev = q_valve                # flow into node k from its valve side, towards the chamber
    for k in range(n_seg):
        i_node = line_node(line, k, n_seg)
        i_q = line_branch(line, k, n_seg)
        p_k = floored(y[i_node], p)
        p_next = p_chamber if k == n_seg - 1 else floored(y[line_node(line, k + 1, n_seg)], p)
        q_k = sgn * y[i_q]              # towards the chamber
        dy[i_node] = (q_prev - q_k) / C * stiffness_ratio_in(p_k, p, group)
        dy[i_q] = sgn * line_flow_rate(p_k, p_next, q_k, R, I)
        q_prev = q_k


@njit(cache=True)
def valve_areas(x_v, p):
    """Metering areas of the four-way spool (eq. 22: A_t = pi·d_v4·l), m².

    Returns (A_S1, A_1R, A_S2, A_2R): supply->pipeline 1, pipeline 1->return,
    supply->pipeline 2, pipeline 2->return.
    """
    half = 0.5 * p[S_V]
    eps = p[EDGE_EPS]
    circ = p[PORT_CIRC]
    a_s1 = circ * smooth_pos(half - p[OV_S] - x_v, eps)
    a_2r = circ * smooth_pos(half - p[OV_R] - x_v, eps)
    a_s2 = circ * smooth_pos(x_v - half - p[OV_S], eps)
    a_1r = circ * smooth_pos(x_v - half - p[OV_R], eps)
    return a_s1, a_1r, a_s2, a_2r


@njit(cache=True)
def supply_setting(t, p):
    """Relief setting with the optional supply ripple, Pa."""
    if p[RIP_A] != 0.0:
        return p[P_IN] + p[RIP_A] * math.sin(2.0 * math.pi * p[RIP_F] * t)
    return p[P_IN]


@njit(cache=True)
def supply_compliance(ph, p):
    """Compliance of the supply node dV/dP, m^3/Pa: oil volume plus accumulator gas (eqs. 23-24).

    The gas follows the isentrope from the precharge (P_h0, V_H0): V = V_H0·(P_h0/P)^(1/1.4),
    whose compliance V/(1.4·P) is eq. 23. Below the precharge the bladder lies on its
    seat and only the oil is compliant.
    """
    c = p[V_SUP] / p[K_E] / stiffness_ratio_in(ph, p, AIR_SUPPLY)
    pabs = ph + p[P_ATM]
    if pabs > p[PH0_ABS]:
        v_gas = p[VH0] * (p[PH0_ABS] / pabs) ** (1.0 / 1.4)
        c += v_gas / (1.4 * pabs)
    return c


@njit(cache=True)
def seal_friction_at(P1, P2, p):
    """Seal friction F_f of eq. 12 at chamber pressures P1, P2 (Pa, floored), N (its magnitude)."""
    return p[CF1] * max(P1, 0.0) + p[CF2] * max(P2, 0.0) + p[CF0]


@njit(cache=True)
def seal_friction(y, p):
    """Seal friction F_f of eq. 12 at the chamber pressures of state ``y``, N (its magnitude)."""
    return seal_friction_at(floored(y[S1], p), floored(y[S2], p), p)


@njit(cache=True)
def piston_force(y, p):
    """Net hydraulic force on the piston A1·P1 − A2·P2 (eq. 11 right side), N."""
    return p[A1] * floored(y[S1], p) - p[A2] * floored(y[S2], p)


@njit(cache=True)
def valve_force(y, p):
    """Net pressure force on the spool (eq. 16 right side), N; positive towards position B."""
    return (p[AV1] * (floored(y[S4], p) - floored(y[S3], p))
            + p[AV2] * (floored(y[P2V], p) - floored(y[P1V], p))
            + p[AV3] * (floored(y[S6], p) - floored(y[S5], p)))


@njit(cache=True)
def rhs(t, y, mode, p, dy):
    """Right-hand side dy/dt of the percussion model, written into ``dy`` (shape (n,)).

    Parameters
    ----------
    t : float
        Time, s.
    y : ndarray, shape (n,)
        State (see the module docstring); n = 15 + 4·(n_segments − 1).
    mode : ndarray of int64, shape (2,)
        Piston and spool modes (FREE, AT_LOW, AT_HIGH).
    p : ndarray, shape (NP,)
        Packed parameters (:func:`pack_parameters`).
    dy : ndarray, shape (n,)
        Output.
    """
    x_p, v_p, x_v, v_v = y[X_P], y[V_P], y[X_V], y[V_V]
    P1 = floored(y[S1], p)
    P2 = floored(y[S2], p)
    P3 = floored(y[S3], p)
    P4 = floored(y[S4], p)
    P5 = floored(y[S5], p)
    P6 = floored(y[S6], p)
    P1v = floored(y[P1V], p)
    P2v = floored(y[P2V], p)
    Ph = y[PH]
    Q_1 = y[Q1]
    Q_2 = y[Q2]
    Pout = p[P_OUT]
    Ke = p[K_E]

    # --- piston, eq. 11-12 ---
    if mode[0] == FREE:
        f_seal = seal_friction_at(P1, P2, p)                                        # eq. 12
        sgn = v_p / math.sqrt(v_p * v_p + p[V_FRIC] * p[V_FRIC])                   # sgn(v), regularised
        dy[X_P] = v_p
        dy[V_P] = (p[A1] * P1 - p[A2] * P2 - p[K_P] * v_p - f_seal * sgn) / p[M_P]  # eq. 11
    else:
        dy[X_P] = 0.0
        dy[V_P] = 0.0
        v_p = 0.0

    # --- spool, eq. 16-17 ---
    if mode[1] == FREE:
        f_v = (p[AV1] * (P4 - P3) + p[AV2] * (P2v - P1v) + p[AV3] * (P6 - P5))
        dy[X_V] = v_v
        dy[V_V] = (f_v - p[K_V] * v_v) / p[M_V]                                     # eq. 16
    else:
        dy[X_V] = 0.0
        dy[V_V] = 0.0
        v_v = 0.0

    # --- signal ports C3 / C4 (eq. 13, 14, 22: Q_u1, Q_u2), three-way ---
    a_31 = hole_area(x_p - p[X_3], p[R_3])                    # front chamber -> C_v4
    a_4d = hole_area(p[X_3] - p[LAND_3] - x_p, p[R_3])        # C_v4 -> return groove
    a_42 = hole_area(p[X_4] - x_p, p[R_4])                    # rear chamber -> C_v3
    a_3d = hole_area(x_p - p[X_4] - p[LAND_4], p[R_4])        # C_v3 -> return groove
    q_u1 = orifice(a_31, P1 - P4, p)
    q_4d = orifice(a_4d, P4 - Pout, p)
    q_u2 = orifice(a_42, P2 - P3, p)
    q_3d = orifice(a_3d, P3 - Pout, p)

    # --- piston chambers, eq. 13-15 ---
    V1 = p[V10] + p[A1] * x_p
    V2 = p[V20] - p[A2] * x_p
    q_l12 = (p[GL1] + p[GL2]) * P1                                                   # eq. 15
    q_l34 = (p[GL3] + p[GL4]) * P2
    dy[S1] = (Ke / V1 * (Q_1 - p[A1] * v_p - q_u1 - q_l12) * stiffness_ratio_in(P1, p, AIR_FRONT)  # eq. 13
              + void_rate(y[S1], p[A1] * v_p, V1, p))
    dy[S2] = (Ke / V2 * (p[A2] * v_p - Q_2 - q_u2 - q_l34) * stiffness_ratio_in(P2, p, AIR_REAR)  # eq. 14
              - void_rate(y[S2], p[A2] * v_p, V2, p))

    # --- valve chambers, eq. 18-22 ---
    V3 = p[V30] - p[AV1] * x_v
    V4 = p[V40] + p[AV1] * x_v
    V5 = p[V50] - p[AV3] * x_v
    V6 = p[V60] + p[AV3] * x_v
    dy[S3] = (Ke / V3 * (p[AV1] * v_v + q_u2 - q_3d) * stiffness_ratio_in(P3, p, AIR_VALVE)  # eq. 18
              - void_rate(y[S3], p[AV1] * v_v, V3, p))
    dy[S4] = (Ke / V4 * (q_u1 - q_4d - p[AV1] * v_v) * stiffness_ratio_in(P4, p, AIR_VALVE)  # eq. 19
              + void_rate(y[S4], p[AV1] * v_v, V4, p))
    dy[S5] = (Ke / V5 * (p[AV3] * v_v - p[GD5] * (P5 - Pout)) * stiffness_ratio_in(P5, p, AIR_VALVE)  # eq. 20, 22
              - void_rate(y[S5], p[AV3] * v_v, V5, p))
    dy[S6] = (Ke / V6 * (p[GD6] * (Pout - P6) - p[AV3] * v_v) * stiffness_ratio_in(P6, p, AIR_VALVE)  # eq. 21, 22
              + void_rate(y[S6], p[AV3] * v_v, V6, p))

    # --- spool metering (eq. 22) ---
    a_s1, a_1r, a_s2, a_2r = valve_areas(x_v, p)
    q_s1 = orifice(a_s1, Ph - P1v, p)
    q_1r = orifice(a_1r, P1v - Pout, p)
    q_s2 = orifice(a_s2, Ph - P2v, p)
    q_2r = orifice(a_2r, P2v - Pout, p)

    # --- pipelines, eq. 25-26 ---
    # The spool's A_v2 faces (eq. 16) bound the pipelines' valve ends: moving towards B
    # (v_v > 0) the pipeline-1 face pushes A_v2·v_v into pipeline 1 and the pipeline-2 face
    # draws as much from pipeline 2, so the work of A_v2·(P2v − P1v) is paid by the oil.
    q_f = p[AV2] * v_v
    n_seg = int(p[N_SEG])
    if n_seg == 1:
        dy[Q1] = line_flow_rate(P1v, P1, Q_1, p[R_1], p[I_1])
        dy[P1V] = (q_s1 - q_1r + q_f - Q_1) / p[C_1] * stiffness_ratio_in(P1v, p, AIR_LINE_1)
        dy[Q2] = line_flow_rate(P2, P2v, Q_2, p[R_2], p[I_2])
        dy[P2V] = (Q_2 + q_s2 - q_2r - q_f) / p[C_2] * stiffness_ratio_in(P2v, p, AIR_LINE_2)
    else:
        ladder(y, dy, p, 1, q_s1 - q_1r + q_f, P1, n_seg)
        ladder(y, dy, p, 2, q_s2 - q_2r - q_f, P2, n_seg)

    # --- supply: pump, relief, accumulator (eqs. 23-24) ---
    p_set = supply_setting(t, p)
    q_relief = p[Q_IN] * smooth_pos((Ph - p_set) / p[RELIEF_DP], 1e-3)
    dy[PH] = (p[Q_IN] - q_relief - q_s1 - q_s2) / supply_compliance(Ph, p)


@njit(cache=True)
def event_values(t, y, mode, p, g):
    """Event functions; an event fires when its value crosses from >= 0 to < 0.

    Only the events of the current mode are armed; disarmed ones are +1.
    """
    for k in range(N_EVENTS):
        g[k] = 1.0
    if mode[0] == FREE:
        g[EV_STRIKE] = y[X_P]
        g[EV_PISTON_REAR] = p[S_P] - y[X_P]
    elif mode[0] == AT_LOW:
        g[EV_PISTON_RELEASE] = seal_friction(y, p) - piston_force(y, p)
    else:
        g[EV_PISTON_RELEASE] = piston_force(y, p) + seal_friction(y, p)
    if mode[1] == FREE:
        g[EV_VALVE_LOW] = y[X_V]
        g[EV_VALVE_HIGH] = p[S_V] - y[X_V]
    elif mode[1] == AT_LOW:
        g[EV_VALVE_RELEASE] = -valve_force(y, p)
    else:
        g[EV_VALVE_RELEASE] = valve_force(y, p)


@njit(cache=True)
def apply_event(k, t, y, mode, p, rebound_ratio, graze=False):
    """Apply the reset of event ``k`` to ``y`` and ``mode`` in place.

    Returns the velocity of the moving body just before the event (m/s), 0 for releases.
    ``graze`` (set by the integrator when the same stop event fired less than
    :data:`GRAZE_TIME` s before) means the body is being pressed onto its stop while the
    force on it passes through zero: it rests there, whatever the sign of the force at
    this instant, and the release event frees it once the force pulls it away. Decided
    by the sign at the instant, it was freed, pressed back within ~1e-13 s, and freed
    again, with no time advancing (segmented pipelines, delta = 0.08 mm, t = 0.433 s).

    * strike: x_p = 0, v_p(0+) = -e·v_p(0-) with e = ``rebound_ratio`` from the
      stress-wave model (eqs. 1-10); a rebound slower than ``v_rest`` leaves the
      piston resting on the shank.
    * piston rear stop, spool stops: plastic (spool: restitution ``valve_restitution``);
      the body rests on the stop while the force presses it there.
    * releases: the body becomes free with zero velocity.
    """
    if k == EV_STRIKE:
        v = y[V_P]
        y[X_P] = 0.0
        y[V_P] = -rebound_ratio * v
        if y[V_P] < p[V_REST]:
            y[V_P] = 0.0
            mode[0] = AT_LOW if graze or piston_force(y, p) <= seal_friction(y, p) else FREE
        return v
    if k == EV_PISTON_REAR:
        v = y[V_P]
        y[X_P] = p[S_P]
        y[V_P] = 0.0
        mode[0] = AT_HIGH if graze or piston_force(y, p) >= -seal_friction(y, p) else FREE
        return v
    if k == EV_VALVE_LOW or k == EV_VALVE_HIGH:
        v = y[V_V]
        y[X_V] = 0.0 if k == EV_VALVE_LOW else p[S_V]
        y[V_V] = -p[E_V] * v
        if abs(y[V_V]) < 1e-3:
            y[V_V] = 0.0
            f = valve_force(y, p)
            if k == EV_VALVE_LOW:
                mode[1] = AT_LOW if graze or f <= 0.0 else FREE
            else:
                mode[1] = AT_HIGH if graze or f >= 0.0 else FREE
        return v
    if k == EV_PISTON_RELEASE:
        mode[0] = FREE
        y[V_P] = 0.0
        return 0.0
    if k == EV_VALVE_RELEASE:
        mode[1] = FREE
        y[V_V] = 0.0
        return 0.0
    return 0.0


def initial_state(params) -> tuple[np.ndarray, np.ndarray]:
    """Start-up state: piston on the shank, spool in position A, accumulator charged to P_in.

    Every chamber and pipeline starts at the return pressure P_out; the pump has
    charged the accumulator to the relief setting. The start-up transient that
    follows is measured and discarded (:func:`pipeline.sim.cycles.steady_start`).

    Returns
    -------
    y0 : ndarray, shape (15 + 4·(n_segments − 1),)
    mode0 : ndarray of int64, shape (2,)
    """
    n_seg = int(params.n_segments)
    y0 = np.zeros(n_state(n_seg))
    for i in (S1, S2, S3, S4, S5, S6, P1V, P2V):
        y0[i] = params.P_out
    for i, kind in enumerate(segment_state_kinds(n_seg)):
        if kind == "pressure":
            y0[i] = params.P_out
    y0[PH] = params.P_in
    return y0, np.array([AT_LOW, AT_LOW], dtype=np.int64)


def pressure(y, p_cav):
    """Chamber pressure(s) from pressure-like states: max(y, p_cav) (array-friendly)."""
    return np.maximum(y, p_cav)
