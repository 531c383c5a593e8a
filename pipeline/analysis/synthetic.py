"""Constructed recordings with a known answer, for tests and benchmarks (always synthetic).

A cycle is built backwards from the piston's motion: choose the piston
acceleration a(t) piecewise linear (return stroke, valve switch, forward
stroke, valve switch shortly before the strike) plus the deceleration pulse of
the rebound compression right after the strike; integrate it exactly (a
piecewise polynomial plus exponentials), so v(t) and x(t) are known in closed
form; choose the front-chamber pressure P1(t) and solve eq. 11 for the
rear-chamber pressure,

    A2·P2 = A1·P1 − m_p·a − K_p·v − F_f(P1, P2)·sgn(v),

which is linear in P2 (F_f = c1·P1 + c2·P2 + c0, eq. 12). Two free quantities
per cycle (the valve-switch time and the forward-stroke acceleration) are
solved so that the cycle closes: x(T) = 0 and v(T−) = −v_impact with T a whole
number of samples, so the strikes fall exactly on samples.

The resulting P2 looks like a measured rear-chamber pressure: near-constant
high during the forward stroke, a drop when the valve switches, the minimum at
the strike, then the sharp spike of the rebound; P1 is complementary.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import interpolate, optimize

from ..recording import ChannelInfo, Recording
from .velocity import PistonModel


@dataclass
class CycleSpec:
    """One constructed cycle (SI)."""

    rebound_velocity: float = 2.0       # m/s, ẋ(0+)
    impact_velocity: float = 10.5       # m/s, |ẋ(T−)|
    supply_pa: float = 20e6             # Pa, high pressure
    return_pa: float = 1.0e6            # Pa, return-line pressure
    spike_pa: float = 8e6               # Pa, height of the rebound spike on P2
    spike_rise_s: float = 8e-5          # s, rise time constant of the spike
    spike_decay_s: float = 4e-4         # s, decay time constant of the spike
    ramp_s: float = 4e-4                # s, duration of a valve switch
    pre_strike_switch_s: float = 1.0e-3  # s, valve switches back this long before the strike
    continuity_s: float = 3e-4          # s, decay of the term that keeps P2 continuous at the strike


@dataclass
class ConstructedCycle:
    n: int                 # samples from this strike to the next
    p1: np.ndarray         # (n + 1,) Pa, including the closing strike sample
    p2: np.ndarray
    v: np.ndarray          # m/s
    x: np.ndarray          # m
    a: np.ndarray          # m/s^2
    spec: CycleSpec


def _spike_terms(t, tr, td):
    """Unit-peak pulse s(t) = (e^{-t/td} - e^{-t/tr})/peak and its first and second integrals."""
    tp = np.log(td / tr) * tr * td / (td - tr)           # time of the peak
    peak = np.exp(-tp / td) - np.exp(-tp / tr)
    s = (np.exp(-t / td) - np.exp(-t / tr)) / peak
    s1 = (td * -np.expm1(-t / td) - tr * -np.expm1(-t / tr)) / peak
    s2 = (td * t - td ** 2 * -np.expm1(-t / td) - tr * t + tr ** 2 * -np.expm1(-t / tr)) / peak
    return s, s1, s2


def _decay_terms(t, tc):
    """e^{-t/tc} and its first and second integrals from 0."""
    return np.exp(-t / tc), tc * -np.expm1(-t / tc), tc * t - tc ** 2 * -np.expm1(-t / tc)


def _shape(t_sw, T, spec):
    """Piecewise-linear weight of the return-stroke state (1) versus the forward state (0)."""
    r, pre = spec.ramp_s, spec.pre_strike_switch_s
    bp = np.array([0.0, t_sw, t_sw + r, T - pre, T - pre + r, T])
    if np.any(np.diff(bp) <= 0):
        return None
    vals = np.array([1.0, 1.0, 0.0, 0.0, 1.0, 1.0])
    slopes = np.diff(vals) / np.diff(bp)
    return interpolate.PPoly(np.vstack([slopes, vals[:-1]]), bp)


class _Cycle:
    def __init__(self, spec: CycleSpec, model: PistonModel):
        self.spec, self.model = spec, model
        m = model.m_p
        self.a_return = (model.A1 * spec.supply_pa - model.A2 * spec.return_pa) / m
        self.a_forward = (model.A1 * spec.return_pa - model.A2 * spec.supply_pa) / m
        self.spike_acc = spec.spike_pa * model.A2 / m
        # At the strike ẋ jumps from −v_impact to +v_rebound, so K_p·ẋ and F_f·sgn(ẋ) jump. A
        # measured P2 does not jump there, so the acceleration takes the jump instead: a term
        # −D·e^{−t/τc} with D = (K_p·(v_reb + v_imp) + 2·F_f)/m_p keeps P2 continuous at the strike.
        ff = model.seal_friction(spec.supply_pa, spec.return_pa)
        self.continuity_acc = (model.K_p * (spec.rebound_velocity + spec.impact_velocity) + 2 * ff) / m

    def ends(self, t_sw, T, a_f):
        """(v(T), x(T)) of a(t) = a_r·φ + a_f·(1 − φ) − S·s(t), from v(0) = v0, x(0) = 0."""
        phi = _shape(t_sw, T, self.spec)
        if phi is None:
            return np.nan, np.nan
        I1 = phi.antiderivative(1)(T)
        I2 = phi.antiderivative(2)(T)
        _, s1, s2 = _spike_terms(np.array(T), self.spec.spike_rise_s, self.spec.spike_decay_s)
        _, c1, c2 = _decay_terms(np.array(T), self.spec.continuity_s)
        v = (self.spec.rebound_velocity + self.a_return * I1 + a_f * (T - I1) - self.spike_acc * s1
             - self.continuity_acc * c1)
        x = (self.spec.rebound_velocity * T + self.a_return * I2 + a_f * (0.5 * T ** 2 - I2)
             - self.spike_acc * s2 - self.continuity_acc * c2)
        return float(v), float(x)

    def a_f_for(self, t_sw, T):
        """The forward acceleration giving v(T) = −v_impact (v is linear in a_f)."""
        v0, _ = self.ends(t_sw, T, 0.0)
        v1, _ = self.ends(t_sw, T, 1.0)
        return (-self.spec.impact_velocity - v0) / (v1 - v0)

    def solve(self, fs):
        spec = self.spec

        def resid(z):
            t_sw, T = z
            v, x = self.ends(t_sw, T, self.a_forward)
            return [v + spec.impact_velocity, x]

        # rough kinematics for the starting point
        ar, af = self.a_return, self.a_forward
        t_sw0 = 0.3 * (spec.impact_velocity / -af + spec.impact_velocity / ar)
        sol, info, ier, _ = optimize.fsolve(resid, [t_sw0, 2.5 * t_sw0], full_output=True)
        if ier != 1:
            raise RuntimeError(f"constructed cycle does not close: {info}")
        n = int(round(sol[1] * fs))
        T = n / fs

        def close_x(t_sw):
            return self.ends(t_sw, T, self.a_f_for(t_sw, T))[1]

        lo, hi = 0.5 * sol[0], min(1.5 * sol[0], T - spec.pre_strike_switch_s - spec.ramp_s * 1.01)
        t_sw = optimize.brentq(close_x, lo, hi, xtol=1e-15, rtol=1e-15, maxiter=200)
        return t_sw, n, self.a_f_for(t_sw, T)


def construct_cycle(spec: CycleSpec, model: PistonModel, fs: float) -> ConstructedCycle:
    """Build one cycle whose exact answer is ``spec.rebound_velocity`` / ``spec.impact_velocity``."""
    cyc = _Cycle(spec, model)
    t_sw, n, a_f = cyc.solve(fs)
    T = n / fs
    t = np.arange(n + 1) / fs
    phi = _shape(t_sw, T, spec)
    w, w1, w2 = phi(t), phi.antiderivative(1)(t), phi.antiderivative(2)(t)
    s, s1, s2 = _spike_terms(t, spec.spike_rise_s, spec.spike_decay_s)
    d, d1, d2 = _decay_terms(t, spec.continuity_s)
    D = cyc.continuity_acc
    a = cyc.a_return * w + a_f * (1 - w) - cyc.spike_acc * s - D * d
    v = spec.rebound_velocity + cyc.a_return * w1 + a_f * (t - w1) - cyc.spike_acc * s1 - D * d1
    x = (spec.rebound_velocity * t + cyc.a_return * w2 + a_f * (0.5 * t ** 2 - w2) - cyc.spike_acc * s2
         - D * d2)
    p1 = spec.supply_pa * w + spec.return_pa * (1 - w)
    p2 = solve_p2(p1, a, v, model)
    return ConstructedCycle(n=n, p1=p1, p2=p2, v=v, x=x, a=a, spec=spec)


def solve_p2(p1, a, v, model: PistonModel):
    """P2 from eq. 11 given P1, a and v (F_f depends on P2 linearly; eq. 12)."""
    c1, c2, c0 = model.seal
    sgn = np.sign(v)
    rhs = model.A1 * p1 - model.m_p * a - model.K_p * v - sgn * (c1 * np.maximum(p1, 0) + c0)
    p2 = rhs / (model.A2 + sgn * c2)
    neg = p2 < 0                                     # the seal term is clipped at zero gauge
    p2[neg] = rhs[neg] / model.A2
    return p2


@dataclass
class ConstructedRecording:
    recording: Recording
    strikes: np.ndarray            # true strike samples inside the recording
    impact_velocity: np.ndarray    # per complete cycle between consecutive true strikes
    rebound_velocity: np.ndarray
    cycles: list


def constructed_recording(model: PistonModel, *, n_cycles: int = 12, fs: float = 204800.0,
                          supply_pa: float = 20e6, variation: float = 0.0, seed: int = 0,
                          start_fraction: float = 0.0, end_fraction: float = 0.0,
                          noise_pa: float = 0.0, hum_pa: float = 0.0, hum_hz: float = 50.0,
                          n_outliers: int = 0, outlier_channels=("P1", "P3", "P4"),
                          tile: int = 1, spec: CycleSpec | None = None,
                          rear_cavitation: tuple | None = None) -> ConstructedRecording:
    """A multi-cycle constructed recording (P1..P4 plus truth x_p, v_p), labelled synthetic.

    Parameters
    ----------
    model : PistonModel
        The eq. 11 coefficients the pressures are solved with.
    n_cycles : int
        Distinct constructed cycles.
    variation : float
        Relative cycle-to-cycle spread (uniform ±) of rebound, impact velocity, supply and spike.
    start_fraction, end_fraction : float
        Crop this fraction of the first / last cycle, so the recording starts / ends mid-cycle.
    noise_pa, hum_pa : float
        White sensor noise (RMS) and mains-hum amplitude added to P1..P4, Pa.
    n_outliers : int
        Isolated single-sample spikes (±5..20 MPa) added on ``outlier_channels``.
    tile : int
        Repeat the constructed cycles this many times (cheap long recordings for benchmarks).
    rear_cavitation : (float, float), optional
        ``(before_s, delay_s)``: the rear chamber sits at the cavitation floor from ``before_s``
        before each strike to ``delay_s`` after it, then P2 steps back to its constructed value
        (the late spike of a collapsing cavity). P1 takes over the force so that A1·P1 − A2·P2 −
        F_f·sgn(ẋ) of eq. 11 is unchanged (:func:`cavitate_rear`): the motion, hence the known
        answer, stays the same, and P1 drops at the strike as the rebound spike is moved off P2.
    """
    rng = np.random.default_rng(seed)
    base = spec or CycleSpec(supply_pa=supply_pa)
    cycles = []
    for _ in range(n_cycles):
        u = rng.uniform(-1, 1, 4) * variation
        s = CycleSpec(**{**base.__dict__})
        s.rebound_velocity = base.rebound_velocity * (1 + u[0])
        s.impact_velocity = base.impact_velocity * (1 + u[1])
        s.supply_pa = base.supply_pa * (1 + u[2])
        s.spike_pa = base.spike_pa * (1 + u[3])
        s.impact_velocity *= np.sqrt(s.supply_pa / base.supply_pa)     # faster at higher supply
        cycles.append(construct_cycle(s, model, fs))
    cycles = cycles * tile
    lengths = np.array([c.n for c in cycles])
    starts = np.concatenate([[0], np.cumsum(lengths)])
    total = int(starts[-1]) + 1
    chans = {name: np.empty(total) for name in ("P1", "P2", "P3", "P4", "x_p", "v_p")}
    for c, s0 in zip(cycles, starts[:-1]):
        sl = slice(s0, s0 + c.n + 1)
        chans["P1"][sl] = c.p1
        chans["P2"][sl] = c.p2
        chans["x_p"][sl] = c.x
        chans["v_p"][sl] = c.v
    if rear_cavitation is not None:
        cavitate_rear(chans["P1"], chans["P2"], chans["v_p"], starts, fs, model, *rear_cavitation)
    # valve chambers: the valve follows the piston's pressures with a short lag (illustrative only)
    lag = int(round(3e-4 * fs))
    chans["P3"][:] = np.roll(chans["P1"], lag)
    chans["P4"][:] = np.roll(chans["P2"], lag)
    for s0, c in zip(starts[:-1], cycles):       # rebound velocity at the strike samples
        chans["v_p"][s0] = c.spec.rebound_velocity
    first = int(round(start_fraction * lengths[0]))
    last = total - int(round(end_fraction * lengths[-1]))
    sl = slice(first, last)
    chans = {k: v[sl].copy() for k, v in chans.items()}
    n = last - first
    t = np.arange(n) / fs
    for i, name in enumerate(("P1", "P2", "P3", "P4")):
        if noise_pa:
            chans[name] += rng.normal(0.0, noise_pa, n)
        if hum_pa:
            chans[name] += hum_pa * np.sin(2 * np.pi * hum_hz * t + 0.7 * i)
    for name in outlier_channels:
        if n_outliers:
            where = rng.choice(n, n_outliers, replace=False)
            chans[name][where] += rng.choice([-1, 1], n_outliers) * rng.uniform(5e6, 20e6, n_outliers)
    strikes = starts - first
    inside = (strikes >= 0) & (strikes < n)
    true_strikes = strikes[inside]
    cyc_idx = np.flatnonzero(inside[:-1] & inside[1:])
    info = [ChannelInfo(k, "Pa" if k.startswith("P") else ("m" if k == "x_p" else "m/s"),
                        description="constructed (synthetic)") for k in chans]
    rec = Recording(chans, fs, info, synthetic=True, events={"strikes": true_strikes},
                    header={"constructed": "pipeline.analysis.synthetic"},
                    provenance={"source": "constructed by pipeline.analysis.synthetic (synthetic)",
                                "seed": seed, "supply_pa": supply_pa, "variation": variation,
                                "noise_pa": noise_pa, "hum_pa": hum_pa, "n_outliers": n_outliers})
    return ConstructedRecording(
        recording=rec, strikes=true_strikes,
        impact_velocity=np.array([cycles[i].spec.impact_velocity for i in cyc_idx]),
        rebound_velocity=np.array([cycles[i].spec.rebound_velocity for i in cyc_idx]),
        cycles=cycles)


def cavitate_rear(p1, p2, v, strikes, fs: float, model: PistonModel, before_s: float, delay_s: float,
                  floor_pa: float = -9.0e4, edge_s: float = 1.0e-4) -> None:
    """Put P2 at the cavitation floor around each strike, moving its force onto P1 (in place).

    In ``[s − before_s, s + delay_s)`` of every strike sample ``s``, P2 := ``floor_pa``, reached from
    and left for its constructed value by raised-cosine edges of ``edge_s`` outside that interval (a
    chamber empties and its cavity collapses in tens of µs, not in one sample). P1 is solved from
    A1·P1 − c1·max(P1, 0)·sgn(v) = A1·P1₀ − A2·P2₀ − F_f(P1₀, P2₀)·sgn(v) + A2·P2 +
    c2·max(P2, 0)·sgn(v) + ... (the eq. 11 force with eq. 12 friction unchanged), so the piston motion
    is exactly that of the original cycle. (With one-sample edges P1 would carry a step where P2
    leaves the floor, which a physical front chamber cannot: its slope follows the piston velocity.)

    Keeping the motion is what makes the answer known, and it is not physical: the force P2 loses is
    carried by P1, which falls by A2/A1 = 1.7 times P2's drop. The tests' window of 0.8 ms before to
    0.5 ms after the strike takes P1 to −9.7 MPa gauge (1.0 / 0.3 ms: −34 MPa), below vacuum, which
    ``analyse`` warns of; P1 also carries a corner where the window begins, which no drill's front
    chamber has (README, Known limitations). The physical check of the P1-kink timing is the
    simulator's closed loop.
    """
    c1, c2, c0 = model.seal
    nb, nd = int(round(before_s * fs)), int(round(delay_s * fs))
    ne = max(1, int(round(edge_s * fs)))
    ramp = 0.5 - 0.5 * np.cos(np.pi * (np.arange(ne) + 0.5) / ne)       # 0 -> 1
    weight = np.concatenate([ramp, np.ones(nb + nd), ramp[::-1]])
    for s in strikes:
        a, b = s - nb - ne, s + nd + ne
        sl = slice(max(0, a), min(p1.size, b))
        wgt = weight[sl.start - a:sl.stop - a]
        q1, q2, sg = p1[sl], p2[sl], np.sign(v[sl])
        force = model.A1 * q1 - model.A2 * q2 - sg * (c1 * np.maximum(q1, 0) + c2 * np.maximum(q2, 0) + c0)
        new2 = q2 + wgt * (floor_pa - q2)
        rhs = force + model.A2 * new2 + sg * (c2 * np.maximum(new2, 0) + c0)
        new1 = rhs / (model.A1 - sg * c1)
        neg = new1 < 0                                   # the seal term is clipped at zero gauge
        new1[neg] = rhs[neg] / model.A1
        p1[sl], p2[sl] = new1, new2
