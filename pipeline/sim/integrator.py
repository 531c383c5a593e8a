"""Integrators for the hybrid percussion model (:mod:`pipeline.sim.model`).

Two independent integrators share the model's ``rhs``, ``event_values`` and
``apply_event``:

* :func:`integrate_rosenbrock` (default): an adaptive, linearly implicit
  Rosenbrock method (Rodas4 or Rodas3 of Hairer & Wanner, *Solving ODEs II*,
  1996, §VI.4) compiled with numba. The Jacobian is formed by forward
  differences at every step (15 states; 15 + 4·(N−1) with N-segment
  pipelines), the step size follows the embedded error estimate, events
  are located on the cubic Hermite interpolant of each accepted step
  (Illinois root finding) and the state is reset there; the same
  interpolant fills the uniform output grid.
* :func:`integrate_scipy`: :func:`scipy.integrate.solve_ivp` (LSODA, BDF or
  Radau) with terminal events and restarts, for cross-checks and the
  integrator comparison in ``benchmarks/bench_simulate.py``.

Both return an :class:`IntegrationResult` and never raise on a numerical
failure: ``success`` is False and ``message`` says why.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from numba import njit


def _invalidate_stale_cache() -> None:
    """Drop the integrator's numba cache when ``model.py`` has changed since it was compiled.

    numba keys a cached function on its own source file only; the integrator's compiled
    functions inline the model's right-hand side, so after an edit of ``model.py`` the cache
    would keep running the old model. A stamp of both sources beside the cache detects that.
    """
    import contextlib
    import hashlib
    from pathlib import Path

    here = Path(__file__).resolve().parent
    cache_dir = here / "__pycache__"
    digest = hashlib.sha256((here / "model.py").read_bytes() + (here / "integrator.py").read_bytes()).hexdigest()
    stamp = cache_dir / "drillproc_integrator_stamp.txt"
    with contextlib.suppress(OSError):
        if stamp.read_text() == digest:
            return
    with contextlib.suppress(OSError):
        for stale in cache_dir.glob("integrator*.nb[ic]"):
            stale.unlink()
        cache_dir.mkdir(exist_ok=True)
        stamp.write_text(digest)


_invalidate_stale_cache()

from . import model as m  # noqa: E402

# --- Rosenbrock tableaus (Hairer & Wanner 1996; the form G·K_i = f(t + alpha_i h, y + sum A_ij K_j)
#     + sum C_ij K_j / h + h·gamma_i·df/dt, G = I/(h·gamma) - J, y_new = y + sum M_j K_j,
#     error = sum E_j K_j) -------------------------------------------------------------------


def _lower(n, values):
    a = np.zeros((n, n))
    k = 0
    for i in range(1, n):
        for j in range(i):
            a[i, j] = values[k]
            k += 1
    return a


RODAS4 = dict(
    name="rodas4", order=4, gamma=0.25,
    A=_lower(6, [1.544, 0.9466785280815826, 0.2557011698983284, 3.314825187068521, 2.896124015972201,
                 0.9986419139977817, 1.221224509226641, 6.019134481288629, 12.53708332932087,
                 -0.6878860361058950, 1.221224509226641, 6.019134481288629, 12.53708332932087,
                 -0.6878860361058950, 1.0]),
    C=_lower(6, [-5.6688, -2.430093356833875, -0.2063599157091915, -0.1073529058151375, -9.594562251023355,
                 -20.47028614809616, 7.496443313967647, -10.24680431464352, -33.99990352819905,
                 11.70890893206160, 8.083246795921522, -7.981132988064893, -31.52159432874371,
                 16.31930543123136, -6.058818238834054]),
    M=np.array([1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 1.0, 1.0]),
    E=np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0]),
    alpha=np.array([0.0, 0.386, 0.210, 0.630, 1.0, 1.0]),
    gamma_i=np.array([0.25, -0.1043, 0.1035, -0.3620000000000023e-01, 0.0, 0.0]),
    new_f=np.array([1, 1, 1, 1, 1, 1], dtype=np.int64),
)
RODAS3 = dict(
    name="rodas3", order=3, gamma=0.5,
    A=_lower(4, [0.0, 2.0, 0.0, 2.0, 0.0, 1.0]),
    C=_lower(4, [4.0, 1.0, -1.0, 1.0, -1.0, -8.0 / 3.0]),
    M=np.array([2.0, 0.0, 1.0, 1.0]),
    E=np.array([0.0, 0.0, 0.0, 1.0]),
    alpha=np.array([0.0, 0.0, 1.0, 1.0]),
    gamma_i=np.array([0.5, 1.5, 0.0, 0.0]),
    new_f=np.array([1, 0, 1, 1], dtype=np.int64),
)
TABLEAUS = {"rodas4": RODAS4, "rodas3": RODAS3}

#: typical magnitude of each state; absolute tolerance = rtol * scale
STATE_SCALE = np.array([0.05, 10.0, 0.005, 5.0] + [2.0e7] * 6 + [2.0e7, 5.0e-3, 2.0e7, 5.0e-3, 2.0e7])
_KIND_SCALE = {"pressure": 2.0e7, "flow": 5.0e-3}


def state_scale(n_states: int) -> np.ndarray:
    """Typical magnitude of each of ``n_states`` states (:data:`STATE_SCALE`, extended to the
    interior nodes (2e7 Pa) and flows (5e-3 m^3/s) of segmented pipelines)."""
    n_seg = m.segments_of(n_states)
    extra = [_KIND_SCALE[k] for k in m.segment_state_kinds(n_seg)[m.N_STATE:]]
    return np.concatenate([STATE_SCALE, np.array(extra, dtype=np.float64)])

#: Status of :func:`_rosenbrock` between two chunks of steps (not an end of the integration).
PAUSED = -1
#: Steps per call of :func:`_rosenbrock` (~0.1 s here): how soon a Ctrl-C or SIGTERM is taken.
CHUNK_STEPS = 2000

STATUS_MESSAGES = {
    0: "The solver successfully reached the end of the integration interval.",
    1: "Step size fell below the minimum (the problem may be discontinuous or the tolerance too tight).",
    2: "Maximum number of steps exceeded.",
    3: "The state became non-finite (NaN or inf).",
    4: "Event log is full (too many events: chattering at a stop?).",
    5: "Singular iteration matrix.",
    6: "Events repeat without time advancing (chattering).",
}


@dataclass
class IntegrationResult:
    """Output of an integrator on the uniform grid.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Grid times, s.
    y : ndarray, shape (n, n_states)
        State on the grid (pressure-like states not yet floored).
    events : dict
        ``time`` (s), ``kind`` (int, model.EVENT_NAMES index), ``velocity`` (m/s just before the event),
        ``mode_after`` (3 x piston mode + spool mode after the reset).
    success : bool
    message : str
    stats : dict
        Solver statistics (steps, rejections, rhs and Jacobian evaluations, wall time).
    """

    t: np.ndarray
    y: np.ndarray
    events: dict
    success: bool
    message: str
    stats: dict = field(default_factory=dict)

    def __repr__(self) -> str:
        # counts and key figures, not the arrays in full (5.1 k characters for a 0.3-s run: session 23's API audit)
        from .._words import count
        from .model import EVENT_NAMES

        t, y = np.asarray(self.t), np.asarray(self.y)
        span = f" over {t[0]:.6g}-{t[-1]:.6g} s" if t.size else ""
        kinds = np.asarray(self.events.get("kind", []) if isinstance(self.events, dict) else [], dtype=int)
        by_kind = ", ".join(f"{int(np.count_nonzero(kinds == k))} {name}" for k, name in enumerate(EVENT_NAMES)
                            if np.any(kinds == k))
        events = count(kinds.size, "event") + (f" ({by_kind})" if by_kind else "")
        stats = self.stats or {}
        steps = (f", {stats['n_steps']} steps ({stats.get('n_rejected', '?')} rejected)" if "n_steps" in stats
                 else "")
        outcome = "success" if self.success else f"failed ({str(self.message).rstrip('.')})"
        return (f"<IntegrationResult {outcome}: {count(t.size, 'sample')} of {y.shape[1] if y.ndim == 2 else '?'} "
                f"states{span}, {events}; "
                f"{stats.get('integrator', 'integrator ?')}{steps}>")


# --- small dense linear algebra (numba) -------------------------------------------------------
@njit(cache=True)
def _lu_factor(a, piv):
    n = a.shape[0]
    for k in range(n):
        imax = k
        vmax = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > vmax:
                vmax = abs(a[i, k])
                imax = i
        if vmax == 0.0:
            return False
        piv[k] = imax
        if imax != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[imax, j]
                a[imax, j] = tmp
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            a[i, k] *= inv
            lik = a[i, k]
            if lik != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= lik * a[k, j]
    return True


@njit(cache=True)
def _lu_solve(a, piv, b):
    n = a.shape[0]
    for k in range(n):
        ip = piv[k]
        if ip != k:
            tmp = b[k]
            b[k] = b[ip]
            b[ip] = tmp
    for i in range(1, n):
        s = b[i]
        for j in range(i):
            s -= a[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= a[i, j] * b[j]
        b[i] = s / a[i, i]


@njit(cache=True)
def _hermite(t0, h, y0, f0, y1, f1, tau, out):
    th = (tau - t0) / h
    th2 = th * th
    th3 = th2 * th
    h00 = 2.0 * th3 - 3.0 * th2 + 1.0
    h10 = th3 - 2.0 * th2 + th
    h01 = -2.0 * th3 + 3.0 * th2
    h11 = th3 - th2
    for i in range(y0.shape[0]):
        out[i] = h00 * y0[i] + h10 * h * f0[i] + h01 * y1[i] + h11 * h * f1[i]


@njit(cache=True)
def _locate(k, t0, h, y0, f0, y1, f1, mode, p, g_lo, g_hi, ytmp, gtmp):
    """Root of event k's function on the step's Hermite interpolant (Illinois method)."""
    a, b = t0, t0 + h
    ga, gb = g_lo, g_hi
    side = 0
    tol = 1e-13 + 1e-12 * abs(b)
    for _ in range(100):
        if b - a <= tol:
            break
        if ga != gb:
            c = b - gb * (b - a) / (gb - ga)
        else:
            c = 0.5 * (a + b)
        if not (a < c < b):
            c = 0.5 * (a + b)
        _hermite(t0, h, y0, f0, y1, f1, c, ytmp)
        m.event_values(c, ytmp, mode, p, gtmp)
        gc = gtmp[k]
        if gc < 0.0:
            b, gb = c, gc
            if side == -1:
                ga *= 0.5
            side = -1
        else:
            a, ga = c, gc
            if side == 1:
                gb *= 0.5
            side = 1
    return b


@njit(cache=True)
def _rosenbrock(y, mode, f0, g_old, carry_f, carry_i, p, t_end, fs, rtol, scale, A, C, M, E, alpha, gamma_i,
                gamma, new_f, elo, rebound_ratios, h_max, max_steps, chunk_steps, out, ev_t, ev_k, ev_v, ev_m, stats):
    """Integrate from the state held in ``y``, ``mode``, ``f0``, ``g_old``, ``carry_f``, ``carry_i`` (updated
    in place) for at most ``chunk_steps`` steps; status :data:`PAUSED` then, so that the caller, back in
    Python, can take a Ctrl-C or SIGTERM before it calls again. The steps taken do not depend on the
    chunks: every quantity that carries from one step to the next is in the carried state."""
    n = y.shape[0]
    s = M.shape[0]
    n_out = out.shape[0]
    f1 = np.empty(n)
    ynew = np.empty(n)
    ytmp = np.empty(n)
    ftmp = np.empty(n)
    dfdt = np.empty(n)
    jac = np.empty((n, n))
    G = np.empty((n, n))
    piv = np.zeros(n, dtype=np.int64)
    K = np.empty((s, n))
    rhs_b = np.empty(n)
    g_new = np.empty(m.N_EVENTS)
    gtmp = np.empty(m.N_EVENTS)
    atol = rtol * scale
    status = 0
    dt_out = 1.0 / fs
    if carry_i[11] == 0:                  # the first call: the state at t = 0
        for i in range(n):
            out[0, i] = y[i]
        m.rhs(0.0, y, mode, p, f0)
        m.event_values(0.0, y, mode, p, g_old)
        carry_f[0] = 0.0                  # t
        carry_f[1] = 1e-7                 # h
        carry_f[2] = -1.0                 # t_last_event
        carry_i[:] = 0
        carry_i[1] = -1                   # k_last
        carry_i[3] = 1                    # n_rhs
        carry_i[9] = 1                    # j_out
        carry_i[11] = 1
    t, h, t_last_event = carry_f[0], carry_f[1], carry_f[2]
    stall, k_last, step, n_rhs, n_jac = carry_i[0], carry_i[1], carry_i[2], carry_i[3], carry_i[4]
    n_acc, n_rej, n_ev, n_strike, j_out = carry_i[5], carry_i[6], carry_i[7], carry_i[8], carry_i[9]
    budget = step + chunk_steps
    while t < t_end:
        if step >= max_steps:
            status = 2
            break
        if step >= budget:
            status = PAUSED
            break
        step += 1
        if t + h > t_end:
            h = t_end - t
        # Jacobian by forward differences, and df/dt (supply ripple makes the model non-autonomous)
        for j in range(n):
            dj = 1e-7 * max(abs(y[j]), scale[j])
            yj = y[j]
            y[j] = yj + dj
            m.rhs(t, y, mode, p, ftmp)
            y[j] = yj
            for i in range(n):
                jac[i, j] = (ftmp[i] - f0[i]) / dj
        dtt = 1e-9
        m.rhs(t + dtt, y, mode, p, ftmp)
        for i in range(n):
            dfdt[i] = (ftmp[i] - f0[i]) / dtt
        n_rhs += n + 1
        n_jac += 1
        while True:  # try steps of size h until one is accepted
            for i in range(n):
                for j in range(n):
                    G[i, j] = -jac[i, j]
                G[i, i] += 1.0 / (h * gamma)
            if not _lu_factor(G, piv):
                status = 5
                break
            for st in range(s):
                for i in range(n):
                    acc = y[i]
                    for jj in range(st):
                        acc += A[st, jj] * K[jj, i]
                    ytmp[i] = acc
                if new_f[st] == 1:
                    if st == 0:
                        for i in range(n):
                            ftmp[i] = f0[i]
                    else:
                        m.rhs(t + alpha[st] * h, ytmp, mode, p, ftmp)
                        n_rhs += 1
                for i in range(n):
                    acc = ftmp[i] + h * gamma_i[st] * dfdt[i]
                    for jj in range(st):
                        acc += C[st, jj] * K[jj, i] / h
                    rhs_b[i] = acc
                _lu_solve(G, piv, rhs_b)
                for i in range(n):
                    K[st, i] = rhs_b[i]
            err = 0.0
            finite = True
            for i in range(n):
                acc = y[i]
                e = 0.0
                for st in range(s):
                    acc += M[st] * K[st, i]
                    e += E[st] * K[st, i]
                ynew[i] = acc
                if not math.isfinite(acc):
                    finite = False
                sc = atol[i] + rtol * max(abs(y[i]), abs(acc))
                err += (e / sc) ** 2
            err = math.sqrt(err / n) if finite else 1e10
            if err <= 1.0:
                break
            n_rej += 1
            h *= max(0.1, 0.9 * err ** (-1.0 / elo))
            if h < 1e-14:
                status = 1
                break
        if status != 0:
            break
        # accepted step [t, t + h]
        n_acc += 1
        m.rhs(t + h, ynew, mode, p, f1)
        n_rhs += 1
        m.event_values(t + h, ynew, mode, p, g_new)
        k_ev = -1
        t_ev = t + h
        for k in range(m.N_EVENTS):
            if g_old[k] >= 0.0 and g_new[k] < 0.0:
                tk = _locate(k, t, h, y, f0, ynew, f1, mode, p, g_old[k], g_new[k], ytmp, gtmp)
                if tk < t_ev or k_ev < 0:
                    t_ev = tk
                    k_ev = k
        t_seg = t_ev if k_ev >= 0 else t + h
        while j_out < n_out and j_out * dt_out < t_seg:
            _hermite(t, h, y, f0, ynew, f1, j_out * dt_out, ytmp)
            for i in range(n):
                out[j_out, i] = ytmp[i]
            j_out += 1
        if k_ev >= 0:
            if t_ev > t:
                _hermite(t, h, y, f0, ynew, f1, t_ev, ytmp)
                for i in range(n):
                    y[i] = ytmp[i]
            if n_ev >= ev_t.shape[0]:
                status = 4
                break
            ratio = 0.0
            if k_ev == m.EV_STRIKE:
                ratio = rebound_ratios[min(n_strike, rebound_ratios.shape[0] - 1)]
                n_strike += 1
            graze = k_ev == k_last and t_ev - t_last_event < m.GRAZE_TIME
            v_before = m.apply_event(k_ev, t_ev, y, mode, p, ratio, graze)
            k_last = k_ev
            ev_t[n_ev] = t_ev
            ev_k[n_ev] = k_ev
            ev_v[n_ev] = v_before
            ev_m[n_ev] = mode[0] * 3 + mode[1]
            n_ev += 1
            if t_ev - t_last_event < 1e-12:
                stall += 1
                if stall > 50:
                    status = 6
                    break
            else:
                stall = 0
            t_last_event = t_ev
            t = t_ev
            m.rhs(t, y, mode, p, f0)
            n_rhs += 1
            m.event_values(t, y, mode, p, g_old)
            h = min(h, 1e-6)
        else:
            t = t + h
            for i in range(n):
                y[i] = ynew[i]
                f0[i] = f1[i]
            for k in range(m.N_EVENTS):
                g_old[k] = g_new[k]
            if not math.isfinite(t):
                status = 3
                break
            fac = 0.9 * max(err, 1e-10) ** (-1.0 / elo)
            h = h * min(5.0, max(0.2, fac))
        if h > h_max:
            h = h_max
    carry_f[0], carry_f[1], carry_f[2] = t, h, t_last_event
    carry_i[0], carry_i[1], carry_i[2], carry_i[3], carry_i[4] = stall, k_last, step, n_rhs, n_jac
    carry_i[5], carry_i[6], carry_i[7], carry_i[8], carry_i[9] = n_acc, n_rej, n_ev, n_strike, j_out
    if status == PAUSED:
        return status, n_ev
    while status == 0 and j_out < n_out:   # the last grid point(s) at t_end
        for i in range(n):
            out[j_out, i] = y[i]
        j_out += 1
    stats[0] = step
    stats[1] = n_acc
    stats[2] = n_rej
    stats[3] = n_rhs
    stats[4] = n_jac
    stats[5] = n_ev
    stats[6] = j_out
    return status, n_ev


def _grid(t_end: float, fs: float) -> int:
    return int(math.floor(t_end * fs + 1e-9)) + 1


def integrate_rosenbrock(y0, mode0, p, t_end, *, fs=204800.0, rtol=1e-6, method="rodas4",
                         rebound_ratios=(0.0,), h_max=5e-5, max_steps=50_000_000,
                         chunk_steps=CHUNK_STEPS) -> IntegrationResult:
    """Integrate the model from t = 0 to ``t_end`` with a compiled Rosenbrock method.

    Parameters
    ----------
    y0 : ndarray, shape (n,)
        Initial state (n = 15 + 4·(n_segments − 1), :func:`pipeline.sim.model.n_state`).
    mode0 : ndarray of int64, shape (2,)
        Initial piston and spool modes.
    p : ndarray
        Packed parameters (:func:`pipeline.sim.model.pack_parameters`).
    t_end : float
        End time, s.
    fs : float
        Output grid rate, Hz.
    rtol : float
        Relative tolerance; the absolute tolerance of each state is rtol × its typical scale
        (:func:`state_scale`).
    method : {"rodas4", "rodas3"}
    rebound_ratios : sequence of float
        Rebound velocity / impact velocity for strike 0, 1, ...; the last value repeats.
    h_max : float
        Largest step, s.
    max_steps : int
    chunk_steps : int
        Steps per call of the compiled kernel; the result does not depend on it (a Ctrl-C or
        SIGTERM is taken between two calls).

    Returns
    -------
    IntegrationResult
    """
    tab = TABLEAUS[method]
    y0 = np.asarray(y0, float)
    scale = state_scale(y0.size)
    n_out = _grid(t_end, fs)
    out = np.zeros((n_out, y0.size))
    n_ev_max = int(t_end * 2000) + 1000
    ev_t = np.zeros(n_ev_max)
    ev_k = np.zeros(n_ev_max, dtype=np.int64)
    ev_v = np.zeros(n_ev_max)
    ev_m = np.zeros(n_ev_max, dtype=np.int64)
    stats = np.zeros(8, dtype=np.int64)
    ratios = np.asarray(rebound_ratios, dtype=np.float64).ravel()
    if ratios.size == 0:
        ratios = np.zeros(1)
    y = y0.copy()
    mode = np.array(mode0, dtype=np.int64)
    f0 = np.empty(y.size)
    g_old = np.empty(m.N_EVENTS)
    carry_f = np.zeros(3)
    carry_i = np.zeros(12, dtype=np.int64)
    p = np.asarray(p, float)
    t0 = time.perf_counter()
    status = PAUSED
    while status == PAUSED:       # chunks of CHUNK_STEPS steps: Python takes a Ctrl-C between two
        status, n_ev = _rosenbrock(y, mode, f0, g_old, carry_f, carry_i, p, float(t_end), float(fs),
                                   float(rtol), scale, tab["A"], tab["C"], tab["M"], tab["E"], tab["alpha"],
                                   tab["gamma_i"], tab["gamma"], tab["new_f"], float(tab["order"]), ratios,
                                   float(h_max), int(max_steps), int(chunk_steps), out, ev_t, ev_k, ev_v, ev_m,
                                   stats)
    wall = time.perf_counter() - t0
    n_written = int(stats[6])
    t = np.arange(n_out) / fs
    if status != 0:
        out = out[:n_written]
        t = t[:n_written]
    return IntegrationResult(
        t=t, y=out,
        events={"time": ev_t[:n_ev].copy(), "kind": ev_k[:n_ev].copy(), "velocity": ev_v[:n_ev].copy(),
                "mode_after": ev_m[:n_ev].copy()},
        success=status == 0, message=STATUS_MESSAGES.get(int(status), f"status {status}"),
        stats={"integrator": f"{method} (numba Rosenbrock)", "rtol": rtol, "h_max_s": h_max,
               "n_steps": int(stats[0]), "n_accepted": int(stats[1]), "n_rejected": int(stats[2]),
               "n_rhs": int(stats[3]), "n_jacobian": int(stats[4]), "n_events": int(stats[5]),
               "wall_time_s": wall, "status": int(status)})


def integrate_scipy(y0, mode0, p, t_end, *, fs=204800.0, rtol=1e-6, method="LSODA",
                    rebound_ratios=(0.0,), max_restarts=100000) -> IntegrationResult:
    """Integrate the model with :func:`scipy.integrate.solve_ivp` (terminal events, restarts).

    Same arguments as :func:`integrate_rosenbrock`; ``method`` is a solve_ivp method
    ("LSODA", "BDF", "Radau"). The numba right-hand side is called from Python, so this
    path is much slower; it exists to cross-check the compiled integrator.
    """
    from scipy.integrate import solve_ivp

    p = np.asarray(p, float)
    ratios = np.asarray(rebound_ratios, dtype=np.float64).ravel()
    y = np.asarray(y0, float).copy()
    atol = rtol * state_scale(y.size)
    n_out = _grid(t_end, fs)
    t_grid = np.arange(n_out) / fs
    out = np.zeros((n_out, y.size))
    mode = np.asarray(mode0, np.int64).copy()
    dy = np.zeros(y.size)
    g = np.zeros(m.N_EVENTS)
    ev_t, ev_k, ev_v, ev_m = [], [], [], []
    stats = {"nfev": 0, "njev": 0, "nlu": 0}

    def fun(t, yy):
        m.rhs(t, yy, mode, p, dy)
        return dy.copy()

    def make_event(k):
        def ev(t, yy):
            m.event_values(t, yy, mode, p, g)
            return g[k]
        ev.terminal = True
        ev.direction = -1
        return ev

    events = [make_event(k) for k in range(m.N_EVENTS)]
    t = 0.0
    n_strike = 0
    success, message = True, STATUS_MESSAGES[0]
    t0 = time.perf_counter()
    j = 0
    restarts = 0
    while t < t_end and restarts < max_restarts:
        restarts += 1
        sol = solve_ivp(fun, (t, t_end), y, method=method, rtol=rtol, atol=atol, events=events,
                        dense_output=True, max_step=5e-5, first_step=1e-7)
        for key in stats:
            stats[key] += int(getattr(sol, key, 0) or 0)
        if sol.status == -1:
            success, message = False, f"solve_ivp ({method}) failed: {sol.message}"
            break
        t_stop = sol.t[-1]
        sel = (t_grid >= t) & (t_grid < t_stop) if sol.status == 1 else (t_grid >= t) & (t_grid <= t_stop)
        idx = np.nonzero(sel)[0]
        if idx.size:
            out[idx] = sol.sol(t_grid[idx]).T
            j = idx[-1] + 1
        y = sol.y[:, -1].copy()
        t = t_stop
        if sol.status == 1:
            fired = [k for k in range(m.N_EVENTS) if sol.t_events[k].size]
            k = min(fired, key=lambda kk: sol.t_events[kk][0])
            ratio = 0.0
            if k == m.EV_STRIKE:
                ratio = ratios[min(n_strike, ratios.size - 1)]
                n_strike += 1
            graze = bool(ev_k) and k == ev_k[-1] and t - ev_t[-1] < m.GRAZE_TIME
            v = m.apply_event(k, t, y, mode, p, ratio, graze)
            ev_t.append(t)
            ev_k.append(k)
            ev_v.append(v)
            ev_m.append(int(mode[0] * 3 + mode[1]))
    wall = time.perf_counter() - t0
    if not success:
        out, t_grid = out[:j], t_grid[:j]
    return IntegrationResult(
        t=t_grid, y=out,
        events={"time": np.array(ev_t), "kind": np.array(ev_k, dtype=np.int64), "velocity": np.array(ev_v),
                "mode_after": np.array(ev_m, dtype=np.int64)},
        success=success, message=message,
        stats={"integrator": f"scipy solve_ivp {method}", "rtol": rtol, "n_rhs": stats["nfev"],
               "n_jacobian": stats["njev"], "n_lu": stats["nlu"], "n_events": len(ev_t),
               "n_restarts": restarts, "wall_time_s": wall, "status": 0 if success else -1})
