"""analyse's figures drawn in a helper process beside the HDF5 write (pipeline._analysis_figures.FigureWorker).

The command line starts the helper before it reads the recording; the helper imports matplotlib meanwhile
and draws both PNGs while the main process writes analysis.h5. The PNGs must be the bytes the main process
draws, and every way the helper can fail (not started, died, refused the job) must leave the figures to the
main process, as before.
"""

from __future__ import annotations

import os
import signal
import time

import pytest

from pipeline import _analysis_figures as af
from pipeline.analysis import analyse, plots

from io_samples import run


@pytest.fixture(scope="module")
def result(constructed):
    return analyse(constructed.recording, sensitivity=False)


def _drawn_here(result, directory):
    directory.mkdir()
    plots.velocity_figure(result, directory / "velocity.png")
    plots.distributions_figure(result, directory / "distributions.png")
    return directory


def test_the_helper_draws_the_same_bytes(result, tmp_path):
    here = _drawn_here(result, tmp_path / "here")
    (tmp_path / "helper").mkdir()
    with af.FigureWorker() as worker:
        assert worker.submit(af.figure_data(result), tmp_path / "helper")
        assert worker.wait()
    for name in ("velocity.png", "distributions.png"):
        assert (tmp_path / "helper" / name).read_bytes() == (here / name).read_bytes()


def test_the_command_line_uses_the_helper_and_writes_the_same_figures(constructed, tmp_path, caplog):
    rec_path = tmp_path / "rec.h5"
    constructed.recording.write(rec_path)
    with caplog.at_level("DEBUG", logger="drillproc"):
        out = run("analyse", rec_path, "-o", tmp_path / "out", "--no-sensitivity")
    assert out.exit_code == 0, out.output
    assert "figures drawn by the helper process" in caplog.text
    res = analyse(pipeline_read(rec_path), sensitivity=False)
    here = _drawn_here(res, tmp_path / "here")
    for name in ("velocity.png", "distributions.png"):
        assert (tmp_path / "out" / name).read_bytes() == (here / name).read_bytes()


def pipeline_read(path):
    import pipeline

    return pipeline.read(path)


def _broken_start(monkeypatch):
    monkeypatch.setattr(af.sys, "executable", "/nonexistent/python")


def _died(worker):
    worker._proc.kill()
    worker._proc.wait()


def _bad_job(worker):
    real = worker.submit
    worker.submit = lambda data, directory: real({"not": "the figures' data"}, directory)


@pytest.mark.parametrize("breakage", ["not started", "died", "bad job"])
def test_a_helper_that_does_not_draw_leaves_the_figures_to_the_main_process(result, tmp_path, monkeypatch,
                                                                            breakage):
    if breakage == "not started":
        _broken_start(monkeypatch)
    worker = af.FigureWorker()
    if breakage == "not started":
        assert worker._proc is None
    elif breakage == "died":
        _died(worker)
    else:
        _bad_job(worker)
    with worker:
        result.write(tmp_path / "out", _worker=worker)
    here = _drawn_here(result, tmp_path / "here")
    for name in ("velocity.png", "distributions.png"):
        assert (tmp_path / "out" / name).read_bytes() == (here / name).read_bytes()


def test_a_helper_that_does_not_answer_in_time_is_stopped(result, tmp_path, monkeypatch):
    monkeypatch.setattr(af, "WORKER_TIMEOUT_S", 0.01)
    worker = af.FigureWorker()
    proc = worker._proc
    (tmp_path / "d").mkdir()
    assert worker.submit(af.figure_data(result), tmp_path / "d")
    assert not worker.wait()                  # not in 10 ms: matplotlib is not even imported yet
    assert proc.returncode is not None        # killed, not left running
    worker.close()


def test_close_stops_an_idle_helper_and_a_ctrl_c_is_not_its_to_handle(tmp_path):
    worker = af.FigureWorker()
    proc = worker._proc
    status = f"/proc/{proc.pid}/status"
    if not os.path.exists(status):
        worker.close()
        pytest.skip("no /proc to see the helper's signal mask")

    def ignores_sigint():
        with open(status) as fh:
            mask = next(int(ln.split()[1], 16) for ln in fh if ln.startswith("SigIgn:"))
        return bool(mask & (1 << (signal.SIGINT - 1)))

    deadline = time.monotonic() + 30.0
    while not ignores_sigint() and time.monotonic() < deadline:      # the interpreter starting up
        time.sleep(0.01)
    assert ignores_sigint()
    os.kill(proc.pid, signal.SIGINT)
    time.sleep(0.2)
    assert proc.poll() is None                # a Ctrl-C reaches the whole process group: the helper stays
    worker.close()
    assert proc.returncode is not None
    assert not worker.submit({}, tmp_path)    # closed: nothing to hand over to
    assert not worker.wait()


def test_no_figures_starts_no_helper(constructed, tmp_path, monkeypatch):
    started = []
    monkeypatch.setattr(af.FigureWorker, "__init__", lambda self: started.append(self) or None)
    rec_path = tmp_path / "rec.h5"
    constructed.recording.write(rec_path)
    out = run("analyse", rec_path, "-o", tmp_path / "out", "--no-sensitivity", "--no-figures")
    assert out.exit_code == 0, out.output
    assert started == [] and not (tmp_path / "out" / "velocity.png").exists()


def test_distribution_ticks_stay_apart_on_a_narrow_spread(tmp_path, monkeypatch):
    # seven labels "10.7550 10.7575 ... 10.7700" ran into each other on a simulation's 7 cycles (session 25's
    # output audit): at most 5 value ticks a panel, and their labels do not overlap
    import numpy as np

    from pipeline import _analysis_figures as figs

    drawn = []
    real = figs._figure
    monkeypatch.setattr(figs, "_figure", lambda **kw: drawn.append(real(**kw)) or drawn[-1])
    rng = np.random.default_rng(0)
    columns = {"impact_velocity_m_s": 10.768 + 0.004 * rng.standard_normal(7),
               "rebound_velocity_m_s": 6.34 + 0.01 * rng.standard_normal(7),
               "impact_energy_j": 459.7 + 0.4 * rng.standard_normal(7),
               "period_s": 0.0235 + 1e-5 * rng.standard_normal(7)}
    figs.draw_distributions({"columns": columns, "n_cycles": 7, "synthetic": True}, tmp_path / "d.png")
    fig, = drawn
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        lo, hi = ax.get_xlim()
        labels = [t for t in ax.get_xticklabels() if lo <= t.get_position()[0] <= hi and t.get_text()]
        assert 2 <= len(labels) <= 5
        boxes = sorted((t.get_window_extent(renderer) for t in labels), key=lambda b: b.x0)
        assert all(a.x1 < b.x0 for a, b in zip(boxes, boxes[1:])), [t.get_text() for t in labels]
