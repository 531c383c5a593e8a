"""Figures of ``drillproc analyse``: velocity with the pressures (after the paper's Figure 8) and
per-cycle distributions. Headless (Agg); every axis has its unit; synthetic data say so."""

from __future__ import annotations

import numpy as np

from .._words import count


def _figure(**kwargs):
    """A Figure on the Agg canvas, without pyplot (no global state, no GUI, ~0.5 s less import)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


def _title(text: str, synthetic: bool) -> str:
    return f"{text} (synthetic data)" if synthetic else text


def velocity_figure(result, path) -> None:
    """P1, P2 and the reconstructed piston velocity over the first few analysed cycles."""
    ex = result.excerpt
    t_ms = (ex["t"] - ex["t"][0]) * 1e3
    fig = _figure(figsize=(9, 6))
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.09, top=0.92, hspace=0.08)   # fixed layout: cheap
    ax_p, ax_v = fig.subplots(2, 1, sharex=True)
    ax_p.plot(t_ms, ex["P1"] / 1e6, lw=0.8, label="P1 front chamber")
    ax_p.plot(t_ms, ex["P2"] / 1e6, lw=0.8, label="P2 rear chamber")
    ax_p.set_ylabel("pressure [MPa gauge]")
    ax_p.legend(loc="upper right", fontsize=8)
    ax_v.plot(t_ms, ex["v_p"], color="k", lw=1.0, label="piston velocity v_p (eq. 11, 27)")
    ax_v.axhline(0.0, color="0.6", lw=0.5)
    ax_v.set_ylabel("piston velocity [m/s]")
    ax_v.set_xlabel(f"time from {ex['t'][0]:.4f} s [ms]")
    for ts in ex["strikes_s"]:
        for ax in (ax_p, ax_v):
            ax.axvline((ts - ex["t"][0]) * 1e3, color="tab:red", lw=0.6, ls=":")
    ax_v.legend(loc="upper right", fontsize=8)
    v = result.summary["impact_velocity_m_s"]
    fig.suptitle(_title(f"Chamber pressures and reconstructed piston velocity; dotted: strikes "
                        f"(impact {v['mean']:.2f} m/s mean of {count(v['n'], 'cycle')})", result.synthetic),
                 fontsize=10)
    fig.savefig(path, dpi=110)


def distributions_figure(result, path) -> None:
    """Histograms of impact velocity, rebound velocity, impact energy and period over the cycles."""
    from matplotlib.ticker import MaxNLocator

    c = result.cycles
    panels = [("impact_velocity_m_s", 1.0, "impact velocity [m/s]"),
              ("rebound_velocity_m_s", 1.0, "rebound velocity [m/s]"),
              ("impact_energy_j", 1.0, "impact energy [J]"),
              ("period_s", 1e3, "period [ms]")]
    fig = _figure(figsize=(9, 6))
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.09, top=0.92, hspace=0.32, wspace=0.22)
    axes = fig.subplots(2, 2)
    for ax, (col, scale, label) in zip(axes.ravel(), panels):
        values = c[col].to_numpy(dtype=float) * scale
        ax.hist(values, bins=min(40, max(5, int(np.sqrt(values.size)) + 1)), color="tab:blue", alpha=0.8)
        ax.axvline(np.mean(values), color="k", lw=1.0)
        ax.set_xlabel(label)
        ax.set_ylabel("cycles")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))      # counts: no fractional ticks
    fig.suptitle(_title(f"Per-cycle distributions ({count(len(c), 'cycle')}; line: mean)", result.synthetic),
                 fontsize=10)
    fig.savefig(path, dpi=110)
