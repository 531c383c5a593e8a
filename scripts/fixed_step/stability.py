"""Fixed-step stability limits of explicit Runge-Kutta schemes on the shipped model's Jacobian spectrum.

For each of d_1 = d_2 = 17/18/19 mm, :func:`eigen.analyse` gives the eigenvalues and participation
factors at every 204.8 kHz grid sample of the last steady cycle. For a scheme with stability polynomial
R(z), the largest stable step for an eigenvalue lambda is r_b(arg lambda)/|lambda|, r_b(theta) the
first exit of |R(r e^{i theta})| = 1 along the ray; the scheme's step limit at an instant is the
smallest over the modes (modes with Re(lambda) > 0, physically growing, are left out and counted).

    python scripts/fixed_step/stability.py
"""
from __future__ import annotations

import argparse
import math
import sys
from math import factorial

import numpy as np

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from eigen import NAMES, analyse  # noqa: E402

# stability polynomials: ode1 forward Euler, ode2 Heun, ode3 Bogacki-Shampine (3 stages, order 3),
# ode4 classic RK4, ode5 Dormand-Prince 5th-order solution (R = sum z^k/k!, k <= 5, + z^6/600)
POLY = {
    "ode1 (Euler)": [1 / factorial(k) for k in range(2)],
    "ode2 (Heun)": [1 / factorial(k) for k in range(3)],
    "ode3 (Bogacki-Shampine)": [1 / factorial(k) for k in range(4)],
    "ode4 (RK4)": [1 / factorial(k) for k in range(5)],
    "ode5 (Dormand-Prince)": [1 / factorial(k) for k in range(6)] + [1 / 600],
}
GROUPS = {"valve chambers P3-P6": ("P3", "P4", "P5", "P6"), "pipeline 1 (P1v, Q_1)": ("P1v", "Q_1"),
          "pipeline 2 (P2v, Q_2)": ("P2v", "Q_2"), "front chamber P1": ("P1",), "rear chamber P2": ("P2",),
          "supply P_h": ("P_h",), "mechanics (x, v)": ("x_p", "v_p", "x_v", "v_v")}


def boundary(coef, n_theta=20001, r_max=8.0, n_r=80001):
    """r_b(theta) for theta in [pi/2, pi]: the first r where |R(r e^{i theta})| > 1."""
    th = np.linspace(0.5 * np.pi, np.pi, n_theta)
    r = np.linspace(0.0, r_max, n_r)[1:]
    rb = np.empty(n_theta)
    for i, t in enumerate(th):
        z = r * np.exp(1j * t)
        R = np.polyval(coef[::-1], z)
        bad = np.nonzero(np.abs(R) > 1.0 + 1e-12)[0]
        rb[i] = r[bad[0] - 1] if bad.size and bad[0] > 0 else (0.0 if bad.size else r_max)
    return th, rb


def h_limit(lam, th, rb, euler=False):
    lam = np.asarray(lam)
    a = np.abs(lam)
    out = np.full(lam.shape, np.inf)
    ok = (lam.real < 0) & (a > 0)
    if euler:
        out[ok] = -2.0 * lam.real[ok] / a[ok] ** 2
    else:
        theta = np.abs(np.angle(lam[ok]))
        out[ok] = np.interp(theta, th, rb) / a[ok]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=0.5, help="simulated time per diameter, s")
    a = ap.parse_args()
    res = {d: analyse(d, a.duration) for d in (0.017, 0.018, 0.019)}
    print("# largest |lambda| (1/s) of the modes whose largest participation is in each group, over the last cycle")
    for g, names in GROUPS.items():
        idx = [NAMES.index(n) for n in names]
        row = []
        for d, r in res.items():
            lam, ds = r["lam_all"], r["dom_state"]
            mask = np.isin(ds, idx)
            a = np.where(mask, np.abs(lam), 0.0)
            i, k = np.unravel_index(np.argmax(a), a.shape)
            row.append((a[i, k], lam[i, k], 1e3 * r["t"][i], r["phase"][i]))
        rat = (row[0][0] / row[1][0], row[1][0] / row[2][0])
        print(f"{g:26s} " + " | ".join(f"{int(1e3 * d)} mm {x[0]:.4g} ({x[1].real:.3g}{x[1].imag:+.3g}j) at "
                                       f"{x[2]:.2f} ms {x[3]}" for d, x in zip(res, row))
              + f" | ratio 17/18 {rat[0]:.4f}, 18/19 {rat[1]:.4f}")
    print()
    print("# rear chamber + pipeline 2 subsystem (J restricted to P2, P2v, Q_2): eigenvalues, by phase")
    for d, r in res.items():
        for ph in ("return acceleration", "braking", "forward stroke"):
            s = r["phase"] == ph
            ev = r["rear"][s]
            real = ev[np.abs(ev.imag) < 1e-6]
            cplx = ev[ev.imag > 1e-6]
            print(f"{int(1e3 * d)} mm {ph:20s} real: |lam| {np.abs(real).min():.3g}-{np.abs(real).max():.3g} "
                  f"(median {np.median(np.abs(real)):.3g}); oscillatory: {np.abs(cplx.imag).min():.4g}-"
                  f"{np.abs(cplx.imag).max():.4g} rad/s (median {np.median(cplx.imag):.4g}), damping "
                  f"{(-cplx.real).min():.3g}-{(-cplx.real).max():.3g} 1/s; n_growing {np.count_nonzero(ev.real > 0)}")
    print()
    print("# largest stable fixed step h (s) over the cycle: min over instants and modes (Re lambda < 0)")
    print("# columns: all modes | without the valve-chamber modes (P3-P6) | without valve chambers and P1v/P_h")
    excl1 = [NAMES.index(n) for n in ("P3", "P4", "P5", "P6")]
    excl2 = excl1 + [NAMES.index(n) for n in ("P1v", "Q_1", "P_h")]
    for meth, coef in POLY.items():
        th, rb = boundary(np.array(coef))
        real_r = np.interp(np.pi, th, rb)
        imag_r = np.interp(0.5 * np.pi, th, rb)
        line = f"{meth:24s} (|z| real {real_r:.3f}, imag {imag_r:.3f}) "
        for d, r in res.items():
            hl = h_limit(r["lam_all"], th, rb, euler=meth.startswith("ode1"))
            cols = []
            for excl in (None, excl1, excl2):
                h = hl if excl is None else np.where(np.isin(r["dom_state"], excl), np.inf, hl)
                i, k = np.unravel_index(np.argmin(h), h.shape)
                cols.append(f"{h[i, k]:.3e} [{NAMES[r['dom_state'][i, k]]}, "
                            f"{r['phase'][i][:6]} {1e3 * r['t'][i]:.2f} ms]")
            line += f"\n    {int(1e3 * d)} mm: " + " | ".join(cols)
        print(line)
    n_grow = {int(1e3 * d): int(np.count_nonzero(r["lam_all"].real > 1.0)) for d, r in res.items()}
    print("\n# eigenvalues with Re > 1 1/s (physically growing, left out), count over the cycle:", n_grow)
    for d, r in res.items():
        lam = r["lam_all"]
        g = lam.real > 1.0
        if g.any():
            a = np.where(g, lam.real, 0)
            i, k = np.unravel_index(np.argmax(a), a.shape)
            print(f"  {int(1e3 * d)} mm: largest Re {lam[i, k]:.4g} ({NAMES[r['dom_state'][i, k]]}, {r['phase'][i]} "
                  f"{1e3 * r['t'][i]:.2f} ms)")


if __name__ == "__main__":
    main()
