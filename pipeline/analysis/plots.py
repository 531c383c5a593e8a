"""Figures of ``drillproc analyse``: velocity with the pressures (after the paper's Figure 8) and
per-cycle distributions. Headless (Agg); every axis has its unit; synthetic data say so.

The drawing is in :mod:`pipeline._analysis_figures`, on plain data, so that the command line can draw
them in a helper process while it writes the rest (the figures are the same either way).
"""

from __future__ import annotations

from .._analysis_figures import draw_distributions, draw_velocity, figure_data


def velocity_figure(result, path) -> None:
    """P1, P2 and the reconstructed piston velocity over the first few analysed cycles."""
    draw_velocity(figure_data(result), path)


def distributions_figure(result, path) -> None:
    """Histograms of impact velocity, rebound velocity, impact energy and period over the cycles."""
    draw_distributions(figure_data(result), path)
