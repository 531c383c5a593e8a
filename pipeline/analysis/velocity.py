"""Piston velocity from the chamber pressures: eq. 11 integrated per cycle, closed by eq. 27.

Per cycle, from one strike (sample ``s_i``, t = 0) to the next (``s_{i+1}``, t = T)::

    m_p·ẍ + K_p·ẋ + F_f·sgn(ẋ) = A1·P1 − A2·P2        (eq. 11, F_f and K_p from eq. 12)
    x(0) = 0,  ẋ(0) = v0 (the rebound velocity, unknown),  ∫₀ᵀ ẋ dt = 0   (eq. 27)

Method
------
Between velocity sign changes eq. 11 is linear, so with the integrating factor
``e^{κt}`` (κ = K_p/m_p) the velocity on a slip segment is, exactly,

    v(t) = e^{−κt} · (c + G(t)),   G(t) = ∫₀ᵗ e^{κs} (F(s) ∓ F_f(s)) / m_p ds,

with F = A1·P1 − A2·P2 (the sign of the friction term opposite to the motion) and
c fixed by the state at the segment start. The integrals are cumulative
trapezoids on the samples (pressures linear between samples), so one pass of
``cumsum`` per cycle gives the trajectory for *every* initial velocity at once.
The Coulomb term is handled exactly as a sequence of segments: slip in +x, stick
(v = 0 while |F| ≤ F_f, the piston held by the seals, no chatter), slip in −x.
Zero crossings are located to a fraction of a sample by linear interpolation.

The closed-period residual g(v0) = x(T; v0) = ∫₀ᵀ ẋ dt is monotone increasing in
v0 (trajectories of a first-order ODE whose right-hand side is non-increasing in
v cannot cross), so a bracketing root-finder (Illinois regula falsi with a
bisection safeguard) finds v0 for all cycles of a batch together as arrays.
It is never a smooth-function method (Newton, secant without bracket): g has
kinks where the friction switches sign.

Everything is vectorised across cycles: cycles are gathered into 2-D batches
(cycles × samples), all cumulative integrals are computed along the rows, the
segment queries use a running minimum/maximum (binary search) and, only for
cycles whose velocity changes sign more than the usual once, a masked scan.
There is no per-cycle Python loop.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

logger = logging.getLogger("drillproc")

SLIP_POS, STICK, SLIP_NEG = 1, 0, -1
_RUNNING, _DONE, _FAILED = 0, 1, 2


@dataclass
class PistonModel:
    """The coefficients of eq. 11 (SI).

    Attributes
    ----------
    m_p : float
        Piston mass, kg.
    A1, A2 : float
        Front- and rear-chamber effective areas, m² (eq. 12).
    K_p : float
        Viscous friction coefficient, kg/s (eq. 12).
    seal : tuple of float
        ``(c1, c2, c0)`` of the seal friction F_f = c1·max(P1, 0) + c2·max(P2, 0) + c0,
        in m², m², N (eq. 12).
    p_offset : tuple of float
        ``(dP1, dP2)`` added to the measured pressures before eq. 11, Pa: a sensor zero error, used
        by the sensitivity analysis (0 for the analysis itself).
    """

    m_p: float
    A1: float
    A2: float
    K_p: float
    seal: tuple = (0.0, 0.0, 0.0)
    p_offset: tuple = (0.0, 0.0)

    @classmethod
    def from_params(cls, params) -> "PistonModel":
        """The coefficients of a :class:`pipeline.DrillParams`."""
        return cls(m_p=float(params.m_p), A1=float(params.A1), A2=float(params.A2),
                   K_p=float(params.K_p), seal=tuple(float(c) for c in params.seal_coefficients))

    def scaled(self, **factors) -> "PistonModel":
        """A copy with coefficients multiplied: ``scaled(m_p=1.01, seal=0.5)``."""
        values = {"m_p": self.m_p, "A1": self.A1, "A2": self.A2, "K_p": self.K_p, "seal": self.seal,
                  "p_offset": self.p_offset}
        for name, factor in factors.items():
            if name == "seal":
                values["seal"] = tuple(c * factor for c in self.seal)
            else:
                values[name] = values[name] * factor
        return PistonModel(**values)

    def seal_friction(self, p1, p2):
        """F_f in N (eq. 12); sub-atmospheric gauge pressures do not press the seal."""
        c1, c2, c0 = self.seal
        return c1 * np.maximum(p1, 0.0) + c2 * np.maximum(p2, 0.0) + c0


@dataclass
class VelocityResult:
    """Per-cycle result of :func:`reconstruct_velocity`.

    Attributes
    ----------
    rebound_velocity : ndarray, shape (n_cycles,)
        ẋ(0+) solving the closed-period condition, m/s (NaN if the cycle failed).
    impact_velocity : ndarray, shape (n_cycles,)
        |ẋ| just before the closing strike, m/s (NaN if the cycle failed).
    end_velocity : ndarray, shape (n_cycles,)
        Signed ẋ(T−), m/s (negative for a proper strike).
    stroke : ndarray, shape (n_cycles,)
        Maximum displacement within the cycle, m (NaN unless traces were computed).
    closure_residual : ndarray, shape (n_cycles,)
        x(T) at the solution, m (should be ~0).
    n_segments : ndarray of int, shape (n_cycles,)
        Slip/stick segments of the trajectory: 2 for the usual cycle (slip in +x on the return, slip
        in −x on the forward stroke, the turn at the top of the stroke passing without a stick), more
        where the piston sticks (friction holds it at zero velocity) or reverses again.
    reason : list of str or None
        Why a cycle failed; None for a good cycle.
    velocity, displacement : ndarray, shape (n_samples,) or None
        ẋ and x aligned with the recording (NaN outside the analysed cycles) if requested.
    """

    rebound_velocity: np.ndarray
    impact_velocity: np.ndarray
    end_velocity: np.ndarray
    stroke: np.ndarray
    closure_residual: np.ndarray
    n_segments: np.ndarray
    reason: list = field(default_factory=list)
    velocity: np.ndarray | None = None
    displacement: np.ndarray | None = None

    @property
    def ok(self) -> np.ndarray:
        return np.array([r is None for r in self.reason], dtype=bool)


# --------------------------------------------------------------------------------------------------
def _cumtrapz(y: np.ndarray, h: float, out: np.ndarray | None = None, tmp: np.ndarray | None = None):
    """Cumulative trapezoid along axis 1 (first column 0): h·(Σ_{j<=k} y_j − (y_0 + y_k)/2).

    Written into ``out``; ``tmp`` is scratch of the same shape (if omitted, ``y`` itself is
    overwritten with y/2).
    """
    out = np.cumsum(y, axis=1, out=out)
    half = np.multiply(y, 0.5, out=y if tmp is None else tmp)
    out -= half
    out -= half[:, :1]
    out *= h
    return out


class Workspace:
    """Reusable scratch buffers for the batches (fresh memory is slow to touch; reuse it).

    ``take(name, shape, dtype)`` returns a C-contiguous view of the first prod(shape) elements of
    the named buffer, growing it when too small. Contents are undefined.
    """

    def __init__(self):
        self._bufs = {}

    def take(self, name, shape, dtype=np.float64):
        size = int(np.prod(shape))
        buf = self._bufs.get(name)
        if buf is None or buf.size < size or buf.dtype != np.dtype(dtype):
            buf = np.empty(size, dtype=dtype)
            self._bufs[name] = buf
        return buf[:size].reshape(shape)


class _Batch:
    """Cycles of one batch laid out as rows; every cumulative quantity of the closed form."""

    def __init__(self, p1: np.ndarray, p2: np.ndarray, n: np.ndarray, h: float, model: PistonModel,
                 work: "Workspace | None" = None, consume: bool = False):
        # With ``consume`` the buffers of p1, p2 (shape (B, L)) are reused for Fp and qG.
        B, L = p1.shape
        work = work if work is not None else Workspace()
        if not consume:
            p1, p2 = np.array(p1, dtype=np.float64), np.array(p2, dtype=np.float64)
        if model.p_offset[0]:
            p1 += model.p_offset[0]
        if model.p_offset[1]:
            p2 += model.p_offset[1]
        self.B, self.L, self.h, self.n = B, L, h, n
        self.rows = np.arange(B)
        k = np.arange(L)
        self.kappa = kappa = model.K_p / model.m_p
        t = k * h
        e = np.exp(kappa * t)
        self.ei = 1.0 / e                                   # e^{-κt}, shape (L,)
        self.valid = valid = np.less_equal(k[None, :], n[:, None], out=work.take("valid", (B, L), bool))
        tmp = work.take("tmp", (B, L))
        force = np.multiply(p1, model.A1, out=work.take("Fm", (B, L)))
        force -= np.multiply(p2, model.A2, out=tmp)         # eq. 11 right-hand side, N
        c1, c2, c0 = model.seal
        friction = np.maximum(p1, 0.0, out=tmp)             # eq. 12, N
        friction *= c1
        friction += np.multiply(np.maximum(p2, 0.0, out=p2), c2, out=p2)
        friction += c0
        self.Fp = np.subtract(force, friction, out=p1)      # net force if moving in +x (v > 0)
        force += friction
        self.Fm = force                                     # net force if moving in −x (v < 0)
        scale = e / model.m_p
        self.qG = np.multiply(self.Fp, scale, out=p2)
        self.qH = np.multiply(self.Fm, scale, out=work.take("qH", (B, L)))
        self.G = _cumtrapz(self.qG, h, work.take("G", (B, L)), tmp)        # slip in +x
        self.H = _cumtrapz(self.qH, h, work.take("H", (B, L)), tmp)        # slip in −x
        self.JG = _cumtrapz(np.multiply(self.G, self.ei, out=tmp), h, work.take("JG", (B, L)))
        self.JH = _cumtrapz(np.multiply(self.H, self.ei, out=tmp), h, work.take("JH", (B, L)))
        # Running minimum of G over k >= 1 (first +x reversal from t = 0, any v0), as sortable keys.
        gm = tmp
        gm.fill(np.inf)
        np.copyto(gm, self.G, where=valid)
        gm[:, 0] = np.inf
        run_min = np.minimum.accumulate(gm, axis=1, out=work.take("keys", (B, L)))
        # run_min is +inf in column 0 only (every cycle has n >= 1 and G is finite): the keys are
        # −run_min there, −(span + 1) in column 0, shifted by row so that one sorted array holds all
        tail = run_min[:, 1:]
        span = max(abs(float(tail.min())), abs(float(tail.max()))) if L > 1 else 1.0
        self.offset = 2.0 * span + 3.0
        self.run_min_end = run_min[self.rows, n]
        keys = np.negative(run_min, out=run_min)
        keys[:, 0] = -(span + 1.0)
        keys += (self.rows * self.offset)[:, None]
        self.keys = keys.ravel()
        # Reverse running max of H (does a −x slip from rest reach the end of the cycle?).
        hm = tmp
        hm.fill(-np.inf)
        np.copyto(hm, self.H, where=valid)
        rev = work.take("rev_max_H", (B, L))
        np.maximum.accumulate(hm[:, ::-1], axis=1, out=rev[:, ::-1])
        self.rev_max_H = rev
        self._work = work
        self._lazy = {}

    # Needed only when the piston comes to rest or slips in +x a second time (rare): built on demand.
    @property
    def rev_min_G(self):
        if "rev_min_G" not in self._lazy:
            gm = self._work.take("tmp", (self.B, self.L))        # free once the batch is built
            gm.fill(np.inf)
            np.copyto(gm, self.G, where=self.valid)
            rev = self._work.take("rev_min_G", (self.B, self.L))
            np.minimum.accumulate(gm[:, ::-1], axis=1, out=rev[:, ::-1])
            self._lazy["rev_min_G"] = rev
        return self._lazy["rev_min_G"]

    def _next(self, cond):
        big = np.iinfo(np.int64).max // 4
        kk = np.broadcast_to(np.arange(self.L), (self.B, self.L))
        return np.minimum.accumulate(np.where(self.valid & cond, kk, big)[:, ::-1], axis=1)[:, ::-1]

    @property
    def next_pos(self):
        """Next sample (>= k) where a resting piston starts to slip in +x (F − F_f > 0)."""
        if "next_pos" not in self._lazy:
            self._lazy["next_pos"] = self._next(self.Fp > 0)
        return self._lazy["next_pos"]

    @property
    def next_neg(self):
        """Next sample (>= k) where a resting piston starts to slip in −x (F + F_f < 0)."""
        if "next_neg" not in self._lazy:
            self._lazy["next_neg"] = self._next(self.Fm < 0)
        return self._lazy["next_neg"]

    # --- helpers --------------------------------------------------------------------------------
    def at(self, A, rows, tau):
        """Linear interpolation of A[rows, ·] at fractional sample index ``tau``."""
        j = np.clip(np.floor(tau).astype(np.int64), 0, self.L - 2)
        f = tau - j
        return A[rows, j] * (1.0 - f) + A[rows, j + 1] * f

    def at_cum(self, A, rows, tau):
        """G or H at fractional index ``tau``: the exact integral of the linearly interpolated integrand.

        Quadratic within a sample interval and equal to the trapezoid sums on the samples, so a
        partial interval (a zero crossing, a stick release) is integrated as exactly as whole ones.
        """
        q = self.qG if A is self.G else self.qH
        j = np.clip(np.floor(tau).astype(np.int64), 0, self.L - 2)
        f = tau - j
        q0, q1 = q[rows, j], q[rows, j + 1]
        return A[rows, j] + self.h * (f * q0 + 0.5 * f * f * (q1 - q0))

    def ei_at(self, tau):
        return np.exp(-self.kappa * tau * self.h)

    def E_at(self, tau):
        """∫₀ᵗ e^{−κs} ds at t = tau·h."""
        t = tau * self.h
        return -np.expm1(-self.kappa * t) / self.kappa if self.kappa > 0 else t

    def first_crossing(self, rows, k0, A, c, sign):
        """First k >= k0 (k <= n) with sign·(c + A[k]) <= 0, by a masked scan; n+1 if none."""
        L = self.L
        k = np.arange(L)
        cond = (sign * (A[rows] + c[:, None]) <= 0.0) & (k[None, :] >= k0[:, None]) & self.valid[rows]
        hit = cond.any(axis=1)
        first = np.argmax(cond, axis=1)
        return np.where(hit, first, self.n[rows] + 1)


def _first_root(c0, b1, a2):
    """Smallest θ in [0, 1] with c0 + b1·θ + a2·θ² <= 0, given c0 >= 0 (else 0)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = np.sqrt(np.maximum(b1 * b1 - 4.0 * a2 * c0, 0.0))
        qq = -0.5 * (b1 + np.where(b1 >= 0, disc, -disc))
        r1 = np.where(a2 != 0, qq / a2, np.inf)
        r2 = np.where(qq != 0, c0 / qq, np.inf)
        lin = np.where(b1 < 0, -c0 / b1, np.inf)
    cand = np.stack([r1, r2])
    cand = np.where((cand >= 0) & (cand <= 1.0 + 1e-12), cand, np.inf)
    theta = np.where(np.abs(a2) > 1e-14 * (np.abs(b1) + np.abs(c0)), cand.min(axis=0), lin)
    theta = np.where(np.isfinite(theta), theta, 1.0)
    return np.clip(np.where(c0 <= 0, 0.0, theta), 0.0, 1.0)


def _slip(b: _Batch, rows, tau, c, sign, first: bool):
    """Advance slip segments; returns (tau_end, ended, dx, v_end).

    ``sign`` = +1: v = e^{−κt}(c + G), moving in +x; −1: v = e^{−κt}(c + H), moving in −x.
    """
    A, J = (b.G, b.JG) if sign > 0 else (b.H, b.JH)
    n = b.n[rows]
    k0 = np.floor(tau).astype(np.int64) + 1
    k1 = np.full(len(rows), 0, dtype=np.int64)
    if first:  # from t = 0 with v0 = c > 0: binary search on the running minimum of G
        pos = np.searchsorted(b.keys, c + rows * b.offset, side="left")
        k1 = pos - rows * b.L
        k1 = np.where((k1 >= 1) & (k1 <= n), k1, n + 1)
    else:
        k0c = np.minimum(k0, b.L - 1)
        if sign > 0:
            reaches_end = (b.rev_min_G[rows, k0c] + c > 0.0) | (k0 > n)
        else:
            reaches_end = (b.rev_max_H[rows, k0c] + c < 0.0) | (k0 > n)
        k1[:] = n + 1
        scan = np.flatnonzero(~reaches_end)
        if scan.size:
            k1[scan] = b.first_crossing(rows[scan], k0[scan], A, c[scan], sign)
    ended = k1 <= n
    # crossing between k1-1 (or tau) and k1, linear in the sample values
    kc = np.clip(k1, 1, b.L - 1)
    q = b.qG if sign > 0 else b.qH
    theta = _first_root(sign * (c + A[rows, kc - 1]), sign * b.h * q[rows, kc - 1],
                        sign * 0.5 * b.h * (q[rows, kc] - q[rows, kc - 1]))
    tau_end = np.where(ended, np.maximum(kc - 1 + theta, tau), n.astype(float))
    dx = c * (b.E_at(tau_end) - b.E_at(tau)) + b.at(J, rows, tau_end) - b.at(J, rows, tau)
    v_end = np.where(ended, 0.0, b.ei_at(tau_end) * (c + A[rows, np.minimum(n, b.L - 1)]))
    return tau_end, ended, dx, v_end


def _solve(b: _Batch, v0: np.ndarray, record: bool = False, max_segments: int = 40, rows=None):
    """Integrate every row of the batch from x = 0, ẋ = v0 to the end of its cycle.

    Returns x(T), ẋ(T−), n_segments, status and (if ``record``) the list of segments
    ``(rows, kind, tau_start, tau_end, c, x_start)``. With ``rows`` (indices) only those rows are
    integrated.
    """
    B = b.B
    x = np.zeros(B)
    v_end = np.zeros(B)
    tau = np.zeros(B)
    c = np.array(v0, dtype=float)
    mode = np.where(c > 0, SLIP_POS, STICK)          # STICK here means "at rest, decide"
    first = c > 0
    status = np.full(B, _RUNNING)
    if rows is not None:                 # integrate only these rows; the others stay at x = 0
        status[:] = _DONE
        status[rows] = _RUNNING
    n_seg = np.zeros(B, dtype=np.int64)
    segments = []
    for _ in range(max_segments):
        running = status == _RUNNING
        if not running.any():
            break
        # --- slips -----------------------------------------------------------------------------
        for sign in (SLIP_POS, SLIP_NEG):
            for is_first in ((True, False) if sign > 0 else (False,)):
                sel = np.flatnonzero(running & (mode == sign) & (first == is_first))
                if not sel.size:
                    continue
                t_end, ended, dx, v_fin = _slip(b, sel, tau[sel], c[sel], sign, is_first)
                if record:
                    segments.append((sel, sign, tau[sel].copy(), t_end, c[sel].copy(), x[sel].copy()))
                x[sel] += dx
                tau[sel] = t_end
                n_seg[sel] += 1
                first[sel] = False
                done = sel[~ended]
                status[done] = _DONE
                v_end[done] = v_fin[~ended]
                mode[sel[ended]] = STICK
        # --- at rest: slip at once, or stick until |F| > F_f ------------------------------------------
        running = status == _RUNNING
        sel = np.flatnonzero(running & (mode == STICK))
        if not sel.size:
            continue
        t0 = tau[sel]
        n = b.n[sel]
        k0 = np.floor(t0).astype(np.int64) + 1
        at_end = k0 > n
        k0 = np.minimum(k0, b.L - 1)
        # Decide on the sample grid the queries use, so every slip makes progress: slip in +x if
        # the +x trajectory from rest rises by the next sample, in −x if the −x one falls.
        go_pos = (b.G[sel, k0] > b.at_cum(b.G, sel, t0)) & ~at_end
        go_neg = (b.H[sel, k0] < b.at_cum(b.H, sel, t0)) & ~go_pos & ~at_end
        # stick (held by the seals, |F| <= F_f): from the next sample on, wait for |F| > F_f
        stick = ~(go_pos | go_neg)
        t_start = t0.copy()
        if stick.any():
            s = np.flatnonzero(stick)
            jp = b.next_pos[sel[s], k0[s]]
            jn = b.next_neg[sel[s], k0[s]]
            j = np.minimum(jp, jn)
            never = (j > n[s]) | at_end[s]
            # release where the (linearly interpolated) net force crosses the friction limit
            jc = np.clip(j, 1, b.L - 1)
            rs = sel[s]
            f_a = np.where(jp < jn, b.Fp[rs, jc - 1], -b.Fm[rs, jc - 1])   # <= 0 before release
            f_b = np.where(jp < jn, b.Fp[rs, jc], -b.Fm[rs, jc])           # > 0 at release
            with np.errstate(divide="ignore", invalid="ignore"):
                theta = np.clip(np.where(f_b > f_a, -f_a / (f_b - f_a), 1.0), 0.0, 1.0)
            t_release = np.where(never, n[s].astype(float), np.maximum(jc - 1 + theta, t0[s]))
            if record:
                segments.append((sel[s], STICK, t0[s].copy(), t_release, np.zeros(s.size), x[sel[s]].copy()))
            n_seg[sel[s]] += 1
            go_pos[s] = ~never & (jp < jn)
            go_neg[s] = ~never & (jn <= jp)
            t_start[s] = t_release
            ended_stuck = sel[s[never]]
            status[ended_stuck] = _DONE
            v_end[ended_stuck] = 0.0
            tau[sel[s]] = t_release
        p = sel[go_pos]
        mode[p] = SLIP_POS
        c[p] = -b.at_cum(b.G, p, t_start[go_pos])
        q = sel[go_neg]
        mode[q] = SLIP_NEG
        c[q] = -b.at_cum(b.H, q, t_start[go_neg])
    status[status == _RUNNING] = _FAILED
    return x, v_end, n_seg, status, segments


def _solve_closed_period(b: _Batch, tol_v: float = 1e-10, max_iter: int = 100):
    """v0 >= 0 with x(T; v0) = 0 for every row (eq. 27), by Illinois regula falsi in a bracket."""
    B = b.B
    lo = np.zeros(B)
    g_lo, _, _, st_lo, _ = _solve(b, lo)
    hi = np.maximum(-b.run_min_end, 0.0) + 1.0      # beyond this the piston never reverses: x(T) > 0
    g_hi, _, _, st_hi, _ = _solve(b, hi)
    bad = (g_lo > 0) | (g_hi <= 0) | (st_lo == _FAILED) | (st_hi == _FAILED)
    side = np.zeros(B, dtype=np.int64)
    active = ~bad & (g_lo < 0)
    root = np.where(g_lo == 0, 0.0, np.nan)
    ref_width = hi - lo
    for it in range(max_iter):
        if not active.any():
            break
        idx = np.flatnonzero(active)
        width = hi[idx] - lo[idx]
        # Illinois regula falsi point (superlinear, always inside the bracket); safeguard: a
        # bisection for rows whose bracket has not halved over the last four steps
        with np.errstate(divide="ignore", invalid="ignore"):
            s = lo[idx] - g_lo[idx] * width / (g_hi[idx] - g_lo[idx])
        frac = (s - lo[idx]) / width
        use_mid = ~np.isfinite(frac) | (frac <= 0.0) | (frac >= 1.0)
        if it % 4 == 3:
            use_mid |= width > 0.5 * ref_width[idx]
            ref_width[idx] = width
        s = np.where(use_mid, lo[idx] + 0.5 * width, s)
        # rows are independent: only the unconverged ones are integrated
        v_try = lo.copy()
        v_try[idx] = s
        g_all, _, _, _, _ = _solve(b, v_try, rows=idx)
        g = g_all[idx]
        below = g < 0
        # Illinois: halve the retained end's residual when the same end is kept twice
        i_b, i_a = idx[below], idx[~below]
        lo[i_b], g_lo[i_b] = s[below], g[below]
        g_hi[i_b] = np.where(side[i_b] == -1, 0.5 * g_hi[i_b], g_hi[i_b])
        side[i_b] = -1
        hi[i_a], g_hi[i_a] = s[~below], g[~below]
        g_lo[i_a] = np.where(side[i_a] == 1, 0.5 * g_lo[i_a], g_lo[i_a])
        side[i_a] = 1
        conv = (hi[idx] - lo[idx] < tol_v) | (np.abs(g) < 1e-13)
        root[idx[conv]] = np.where(np.abs(g[conv]) < 1e-13, s[conv], 0.5 * (lo[idx[conv]] + hi[idx[conv]]))
        active[idx[conv]] = False
    root[active] = 0.5 * (lo[active] + hi[active])
    return root, bad, g_lo


def _fill_traces(b: _Batch, segments, starts, velocity, displacement, stroke):
    """Write ẋ and x at every sample of every row from the recorded segments.

    A few slices per cycle (one per slip/stick segment) evaluate the closed form directly into the
    output arrays (which may be float32); the closing strike sample belongs to the next cycle (its
    rebound) and is filled afterwards if that cycle is not analysed. ``stroke[r]`` (one per row,
    starting at 0 = x(0)) is raised to the largest displacement, computed in float64.
    """
    k = np.arange(b.L)
    E = (-np.expm1(-b.kappa * k * b.h) / b.kappa) if b.kappa > 0 else k * b.h
    for rows, kind, t0, t1, c, x0 in segments:
        lo = np.ceil(t0 - 1e-12).astype(np.int64)
        hi = np.minimum(np.floor(t1).astype(np.int64) + 1, b.n[rows])       # exclusive
        if kind != STICK:
            A, J = (b.G, b.JG) if kind == SLIP_POS else (b.H, b.JH)
            x_off = x0 - c * b.E_at(t0) - b.at(J, rows, t0)
        for j, r in enumerate(rows):
            a, e = lo[j], hi[j]
            if e <= a:
                continue
            dst = slice(starts[r] + a, starts[r] + e)
            if kind == STICK:
                velocity[dst] = 0.0
                displacement[dst] = x0[j]
                stroke[r] = max(stroke[r], x0[j])
            else:
                velocity[dst] = b.ei[a:e] * (c[j] + A[r, a:e])
                xs = x_off[j] + c[j] * E[a:e] + J[r, a:e]
                displacement[dst] = xs
                stroke[r] = max(stroke[r], float(xs.max()))


def reconstruct_velocity(p1, p2, strikes, fs: float, model: PistonModel, *, traces: bool = True,
                         n_samples: int | None = None, cycles=None, batch_samples: int = 1 << 20,
                         trace_dtype=np.float32, workspace: Workspace | None = None):
    """Piston velocity and displacement per cycle from the chamber pressures (eq. 11, eq. 27).

    Parameters
    ----------
    p1, p2 : ndarray, shape (n_samples,)
        Front- and rear-chamber gauge pressures, Pa.
    strikes : ndarray of int, shape (n_strikes,)
        Sample indices of the strikes (sorted). Cycle i runs from ``strikes[i]`` to ``strikes[i+1]``.
    fs : float
        Sample rate, Hz.
    model : PistonModel
        m_p, A1, A2, K_p and the seal-friction coefficients (eq. 12).
    traces : bool
        Also return ẋ and x at every sample (NaN outside the analysed cycles).
    cycles : array of int, optional
        Indices of the cycles to analyse (default: all ``len(strikes) − 1``).
    batch_samples : int
        Approximate number of samples per 2-D batch (memory ~ 20 × 8 bytes × this).
    trace_dtype : numpy dtype
        Storage type of the traces (float32 by default: 7 significant digits, ~1e-6 m/s and
        ~4e-9 m here; the integration itself is float64 throughout).
    workspace : Workspace, optional
        Scratch buffers reused between batches and between calls (pass the same one to repeated
        calls on the same recording, e.g. the sensitivity runs).

    Returns
    -------
    VelocityResult
        Arrays of shape (len(cycles),).
    """
    strikes = np.asarray(strikes, dtype=np.int64)
    h = 1.0 / float(fs)
    n_all = len(strikes) - 1
    cycles = np.arange(max(n_all, 0)) if cycles is None else np.asarray(cycles, dtype=np.int64)
    nc = len(cycles)
    out = VelocityResult(rebound_velocity=np.full(nc, np.nan), impact_velocity=np.full(nc, np.nan),
                         end_velocity=np.full(nc, np.nan), stroke=np.full(nc, np.nan),
                         closure_residual=np.full(nc, np.nan), n_segments=np.zeros(nc, dtype=np.int64),
                         reason=[None] * nc)
    if traces:
        size = int(n_samples if n_samples is not None else len(p1))
        out.velocity = np.full(size, np.nan, dtype=trace_dtype)
        out.displacement = np.full(size, np.nan, dtype=trace_dtype)
    if nc == 0:
        return out
    starts = strikes[cycles]
    lengths = strikes[cycles + 1] - starts            # samples from strike to strike
    order = np.argsort(lengths, kind="stable")       # similar lengths share a batch (less padding)
    work = workspace if workspace is not None else Workspace()
    pos = 0
    while pos < nc:
        L = int(lengths[order[pos]]) + 1
        count = max(1, batch_samples // max(L, 1))
        chunk = order[pos:pos + count]
        L = int(lengths[chunk].max()) + 1
        pos += len(chunk)
        _run_batch(p1, p2, starts[chunk], lengths[chunk], L, h, model, chunk, out, traces, work)
    if traces:
        good = out.ok
        ends = starts + lengths
        unset = good & np.isnan(out.velocity[ends])
        out.velocity[ends[unset]] = out.end_velocity[unset]
        out.displacement[ends[unset]] = out.closure_residual[unset]
        out.stroke[good] = np.maximum(out.stroke[good], out.closure_residual[good])
    return out


def _run_batch(p1, p2, starts, lengths, L, h, model, chunk, out, traces, work):
    P1 = _gather(p1, starts, lengths, L, work.take("P1", (len(starts), L)))
    P2 = _gather(p2, starts, lengths, L, work.take("P2", (len(starts), L)))
    finite = np.isfinite(P1).all(axis=1) & np.isfinite(P2).all(axis=1)
    if not finite.all():
        for P in (P1, P2):
            P[~np.isfinite(P)] = 0.0
    b = _Batch(P1, P2, lengths.astype(np.int64), h, model, work, consume=True)
    del P1, P2
    v0, bad, g0 = _solve_closed_period(b)
    v0 = np.where(bad, 0.0, v0)
    xT, vT, n_seg, status, segments = _solve(b, v0, record=traces)
    for j, ci in enumerate(chunk):
        reason = None
        if not finite[j]:
            reason = "non-finite P1/P2 samples in the cycle"
        elif bad[j]:
            if g0[j] > 0:
                reason = ("the closed-period condition (eq. 27) needs a negative rebound velocity: "
                          f"even from rest the piston ends {g0[j] * 1e3:.2f} mm behind the strike position")
            else:
                reason = "no closed-period solution: the piston never moves back towards the shank"
        elif status[j] == _FAILED:
            reason = "the velocity changes sign too often (stick-slip) for a closed-period solution"
        elif not vT[j] < 0:
            reason = f"the piston is not moving towards the shank at the closing strike (v = {vT[j]:.3g} m/s)"
        out.n_segments[ci] = n_seg[j]
        out.closure_residual[ci] = xT[j]
        out.end_velocity[ci] = vT[j]
        out.reason[ci] = reason
        if reason is None:
            out.rebound_velocity[ci] = v0[j]
            out.impact_velocity[ci] = -vT[j]
    if traces:
        good = np.array([out.reason[ci] is None for ci in chunk])
        segs = []
        for rows, kind, t0, t1, c, x0 in segments:
            keep = good[rows]
            if keep.any():
                segs.append((rows[keep], kind, t0[keep], t1[keep], c[keep], x0[keep]))
        stroke = np.zeros(len(chunk))
        _fill_traces(b, segs, starts, out.velocity, out.displacement, stroke)
        out.stroke[chunk[good]] = stroke[good]


def _gather(channel, starts, lengths, L, out=None):
    """Rows ``channel[start : start + length + 1]``, padded with the last value to width L."""
    lo, hi = int(starts.min()), int((starts + lengths).max()) + 1
    block = np.asarray(channel[lo:hi], dtype=np.float64)
    out = np.empty((len(starts), L)) if out is None else out
    for r, (s0, n) in enumerate(zip(starts - lo, lengths)):    # row copies, not a solver loop
        out[r, :n + 1] = block[s0:s0 + n + 1]
        out[r, n + 1:] = block[s0 + n]
    return out


def interior_turns(velocity: np.ndarray, starts: np.ndarray, stops: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The first forward-to-return turn of the reconstructed piston inside each cycle.

    A cycle of one return stroke and one forward stroke turns once, at the top of the stroke (ẋ from
    positive to negative). A second turn, from a forward motion (ẋ < 0) back into the return direction
    (ẋ > 0) before the cycle's closing strike, says that the piston came back towards the bit and left
    it again: a strike inside the cycle that was not found (or a piston turned back by the pressures
    short of the bit, which eq. 11 alone cannot tell apart; see :func:`pipeline.analysis.strikes.joint_kink`).

    Parameters
    ----------
    velocity : ndarray, shape (n_samples,)
        Reconstructed ẋ, m/s (NaN outside the analysed cycles).
    starts, stops : ndarray of int, shape (n_cycles,)
        First and last sample of each cycle (its strikes).

    Returns
    -------
    turn : ndarray of int, shape (n_cycles,)
        First sample with ẋ > 0 after a stretch with ẋ < 0 (a stick at ẋ = 0 between them allowed),
        before the cycle's last sample; −1 where there is none.
    top : ndarray of int, shape (n_cycles,)
        The sample of the return-to-forward turn before it (ẋ last positive), −1 where ``turn`` is.
    """
    turn = np.full(len(starts), -1, dtype=np.int64)
    top = np.full(len(starts), -1, dtype=np.int64)
    for i, (a, b) in enumerate(zip(np.asarray(starts), np.asarray(stops))):
        v = np.asarray(velocity[a + 1:b], dtype=np.float64)      # inside the cycle
        moving = np.flatnonzero(np.isfinite(v) & (v != 0.0))
        if moving.size < 2:
            continue
        sgn = np.sign(v[moving])
        back = np.flatnonzero((sgn[:-1] < 0) & (sgn[1:] > 0))
        if back.size:
            j = int(back[0])
            fwd = np.flatnonzero(sgn[:j + 1] > 0)
            turn[i] = a + 1 + int(moving[j + 1])
            top[i] = a + 1 + int(moving[fwd[-1]]) if fwd.size else a
    return turn, top


def interior_lows(velocity: np.ndarray, starts: np.ndarray, stops: np.ndarray,
                  low_max_rel: float = 0.2) -> tuple[np.ndarray, np.ndarray]:
    """The deepest dip of the reconstructed piston's return motion inside each cycle that does not turn.

    Eq. 27 closed over a cycle that holds a strike not found raises the whole reconstruction before
    that strike by about the same offset (the closure spreads the missed velocity jump over the
    cycle). When the offset exceeds the missed strike's impact velocity, the piston reconstructed does
    not turn short of the bit (:func:`interior_turns` finds nothing): it slows to a low positive
    velocity where the strike was and speeds up again in the return direction, before the top of its
    stroke. A piston braked and pushed back by the chambers alone can do the same, so a dip is only a
    place to look for a strike's kink.

    Parameters
    ----------
    velocity : ndarray, shape (n_samples,)
        Reconstructed ẋ, m/s (NaN outside the analysed cycles).
    starts, stops : ndarray of int, shape (n_cycles,)
        First and last sample of each cycle (its strikes).
    low_max_rel : float
        A dip counts if its velocity is at most this fraction of the fastest return motion before
        it, and the piston speeds up after it by at least as much as the dip's own velocity.

    Returns
    -------
    low : ndarray of int, shape (n_cycles,)
        Sample of the dip (the return motion slowest before its largest later rise, up to the top
        of the stroke); −1 where there is none or the cycle turns (:func:`interior_turns`).
    v_low : ndarray, shape (n_cycles,)
        ẋ at the dip, m/s (NaN where there is none).
    """
    low = np.full(len(starts), -1, dtype=np.int64)
    v_low = np.full(len(starts), np.nan)
    for i, (a, b) in enumerate(zip(np.asarray(starts), np.asarray(stops))):
        v = np.asarray(velocity[a + 1:b], dtype=np.float64)
        if v.size < 3 or not np.all(np.isfinite(v)) or v[0] <= 0:
            continue
        down = np.flatnonzero(v <= 0)
        if not down.size or np.any(v[down[0]:] > 0):
            continue                                   # no top, or a turn short of the bit
        ret = v[:down[0]]                              # the return motion, up to the top
        rise = np.maximum.accumulate(ret[::-1])[::-1] - ret
        j = int(np.argmax(rise))
        if 0 < j and rise[j] >= ret[j] and ret[j] <= low_max_rel * float(ret[:j].max()):
            low[i] = a + 1 + j
            v_low[i] = float(ret[j])
    return low, v_low
