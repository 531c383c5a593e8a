"""Fresh-eyes audit of the Python API (session 23), as a test engineer in a notebook meets it: read the
bundled sample, analyse it, plot, simulate and sweep, report, collect. Each test names what such a user met."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import pipeline
from pipeline.errors import ArgumentError

SAMPLE = Path(__file__).resolve().parents[1] / "sample_data" / "field_test_synthetic.h5"


@pytest.fixture(scope="module")
def analysed(tmp_path_factory):
    """The sample's first 0.15 s analysed: the result and the directory it was written to."""
    from pipeline.analysis import analyse

    with pipeline.read(SAMPLE) as rec:
        res = analyse(rec, window=(0.0, 0.15), sensitivity=False)
    out = res.write(tmp_path_factory.mktemp("s23") / "analysed", figures=False)
    return res, out


def _sweep_result(n_runs=2):
    from pipeline.sim.sweep import METRIC_COLUMNS, SweepResult

    t = np.linspace(-2.0, 25.0, 200)
    traces = [{"t_ms": t, **{k: np.sin(t + 0.1 * i) for k in ("v_p", "v_v", "x_p", "x_v")},
               "P1": 1e7 + 1e6 * np.sin(t + i), "P2": 1e7 + 1e6 * np.cos(t + i)} for i in range(n_runs)]
    rows = [{"delta": 8e-5 + 1e-5 * i, **dict.fromkeys(METRIC_COLUMNS, 1.0)} for i in range(n_runs)]
    return SweepResult(names=["delta"], rows=rows, success=[True] * n_runs, messages=[""] * n_runs, traces=traces)


# --- matplotlib's global state -------------------------------------------------------------------------
@pytest.fixture
def notebook_backend():
    """A backend other than Agg, as a notebook's inline or a Qt session has; restored afterwards."""
    import matplotlib

    before = matplotlib.get_backend()
    matplotlib.use("svg")
    try:
        yield "svg"
    finally:
        matplotlib.use(before)


def test_a_report_leaves_the_notebooks_matplotlib_backend_alone(analysed, tmp_path, notebook_backend):
    """build_report called matplotlib.use("Agg"): after a report, a notebook's inline (or Qt) plots no
    longer showed for the rest of the session."""
    import matplotlib

    from pipeline.report import build_report

    build_report(analysed[1], None, tmp_path / "report")
    assert (tmp_path / "report" / "report.pdf").is_file() and (tmp_path / "report" / "figures").is_dir()
    assert matplotlib.get_backend().lower() == notebook_backend


def test_sweep_figures_leave_the_backend_and_pyplot_alone(tmp_path, notebook_backend):
    """SweepResult.figures() (and .write(), through .plot()) called matplotlib.use("Agg") too, and left its
    figures open in pyplot's list when a notebook only looked at them."""
    import matplotlib
    import matplotlib.pyplot as plt

    before = set(plt.get_fignums())
    res = _sweep_result()
    figures = res.figures()
    assert [name for name, _ in figures] == ["sweep_velocities.png", "sweep_pressures.png"]
    assert all(isinstance(fig, matplotlib.figure.Figure) for _, fig in figures)
    assert set(plt.get_fignums()) == before
    res.write(tmp_path / "sweep")
    assert (tmp_path / "sweep" / "sweep_pressures.png").stat().st_size > 1000
    assert matplotlib.get_backend().lower() == notebook_backend
