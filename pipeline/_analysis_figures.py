"""The two figures of ``drillproc analyse``, drawn here or in a helper process beside the analysis.

:mod:`pipeline.analysis.plots` is the public face (``velocity_figure(result, path)``,
``distributions_figure(result, path)``). The drawing itself lives here, on plain data (numpy arrays, numbers),
in a module that imports nothing of drillproc but :mod:`pipeline._words`, so that a helper process can draw
without importing the analysis.

:class:`FigureWorker` is that helper, for the command line: started before the recording is read, it
imports matplotlib and loads its fonts while the analysis runs on the other core (about 0.5 s here), then
draws both PNGs while the main process writes ``analysis.h5`` (about 0.6 s); the figures are byte-identical
to those drawn in the main process. It is a fresh interpreter (``subprocess``), not a fork, so it holds no
copy of the main process's threads or locks. If it cannot start, fails, or takes longer than
:data:`WORKER_TIMEOUT_S`, the main process draws the figures itself, as it always did before.
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np

from ._words import count

#: The longest the main process waits for the helper's figures before drawing them itself, s.
WORKER_TIMEOUT_S = 60.0

#: The columns of the per-cycle table drawn as histograms: (column, scale, axis label).
DISTRIBUTION_PANELS = (("impact_velocity_m_s", 1.0, "impact velocity [m/s]"),
                       ("rebound_velocity_m_s", 1.0, "rebound velocity [m/s]"),
                       ("impact_energy_j", 1.0, "impact energy [J]"),
                       ("period_s", 1e3, "period [ms]"))


def figure_data(result) -> dict:
    """What the two figures draw from an :class:`~pipeline.analysis.AnalysisResult`, as plain data."""
    v = result.summary["impact_velocity_m_s"]
    return {"excerpt": {k: np.asarray(x) if not np.isscalar(x) else x for k, x in result.excerpt.items()},
            "v_mean": float(v["mean"]), "v_n": int(v["n"]), "synthetic": bool(result.synthetic),
            "n_cycles": len(result.cycles),
            "columns": {col: result.cycles[col].to_numpy(dtype=float) for col, _, _ in DISTRIBUTION_PANELS}}


def _figure(**kwargs):
    """A Figure on the Agg canvas, without pyplot (no global state, no GUI, ~0.5 s less import)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


def _title(text: str, synthetic: bool) -> str:
    return f"{text} (synthetic data)" if synthetic else text


def draw_velocity(data: dict, path) -> None:
    """P1, P2 and the reconstructed piston velocity over the first few analysed cycles (:func:`figure_data`)."""
    ex = data["excerpt"]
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
    ax_v.set_xlabel(f"time [ms] after t = {ex['t'][0]:.4f} s of the recording")
    for ts in ex["strikes_s"]:
        for ax in (ax_p, ax_v):
            ax.axvline((ts - ex["t"][0]) * 1e3, color="tab:red", lw=0.6, ls=":")
    ax_v.legend(loc="upper right", fontsize=8)
    fig.suptitle(_title(f"Chamber pressures and reconstructed piston velocity; dotted: strikes "
                        f"(impact {data['v_mean']:.2f} m/s mean of {count(data['v_n'], 'cycle')})",
                        data["synthetic"]), fontsize=10)
    fig.savefig(path, dpi=110)


def draw_distributions(data: dict, path) -> None:
    """Histograms of impact velocity, rebound velocity, impact energy and period over the cycles."""
    from matplotlib.ticker import MaxNLocator

    fig = _figure(figsize=(9, 6))
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.09, top=0.92, hspace=0.32, wspace=0.22)
    axes = fig.subplots(2, 2)
    for ax, (col, scale, label) in zip(axes.ravel(), DISTRIBUTION_PANELS):
        values = data["columns"][col] * scale
        ax.hist(values, bins=min(40, max(5, int(np.sqrt(values.size)) + 1)), color="tab:blue", alpha=0.8)
        ax.axvline(np.mean(values), color="k", lw=1.0)
        ax.set_xlabel(label)
        ax.set_ylabel("cycles")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))      # counts: no fractional ticks
        # at most 5 value ticks (4 bins): seven labels of a narrow spread ("10.7550 … 10.7700") ran into each other
        ax.xaxis.set_major_locator(MaxNLocator(nbins=4))
    fig.suptitle(_title(f"Per-cycle distributions ({count(data['n_cycles'], 'cycle')}; line: mean)",
                        data["synthetic"]), fontsize=10)
    fig.savefig(path, dpi=110)


def draw(data: dict, directory) -> None:
    """Both figures into ``directory``: ``velocity.png`` and ``distributions.png``."""
    directory = Path(directory)
    draw_velocity(data, directory / "velocity.png")
    draw_distributions(data, directory / "distributions.png")


#: The helper's program: a Ctrl-C in the terminal reaches it too, and is the main process's to handle
_HELPER = ("import signal; signal.signal(signal.SIGINT, signal.SIG_IGN); "
           "from pipeline._analysis_figures import serve; serve()")


class FigureWorker:
    """A helper process that draws analyse's figures while the main process writes the rest.

    ``FigureWorker()`` starts it (nothing happens where it cannot start); :meth:`submit` hands it the
    figures' data and the directory; :meth:`wait` says whether it drew them; :meth:`close` stops it (also
    as a context manager). A worker that did not draw them leaves them to the caller (:func:`draw`).
    """

    def __init__(self):
        self._proc = None
        # the helper imports the same drillproc as this process, whatever put it on sys.path
        root = str(Path(__file__).resolve().parents[1])
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([root] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
        try:
            self._proc = subprocess.Popen(
                [sys.executable, "-c", _HELPER],
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=env)
        except OSError:
            self._proc = None
        self._submitted = False

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def submit(self, data: dict, directory) -> bool:
        """Hand over the figures' data (:func:`figure_data`) and the directory to draw into; False if the
        helper is not there to take them."""
        if self._proc is None or self._proc.poll() is not None:
            return False
        try:
            pickle.dump({"data": data, "directory": str(directory)}, self._proc.stdin,
                        protocol=pickle.HIGHEST_PROTOCOL)
            self._proc.stdin.flush()          # (the helper reads one pickle; communicate() closes stdin)
        except (OSError, ValueError, pickle.PicklingError):
            self.close()
            return False
        self._submitted = True
        return True

    def wait(self) -> bool:
        """Whether the helper drew both figures (waiting up to :data:`WORKER_TIMEOUT_S`)."""
        if self._proc is None or not self._submitted:
            return False
        try:
            out, _ = self._proc.communicate(timeout=WORKER_TIMEOUT_S)
        except (subprocess.TimeoutExpired, OSError, ValueError):
            self.close()
            return False
        finally:
            self._submitted = False
        return self._proc.returncode == 0 and out.strip() == b"ok"

    def close(self) -> None:
        """Stop the helper if it still runs."""
        proc, self._proc = self._proc, None
        if proc is None:
            return
        if proc.poll() is None:
            proc.kill()
        for pipe in (proc.stdin, proc.stdout):
            try:
                pipe.close()
            except (OSError, ValueError):      # a broken pipe's buffered bytes
                pass
        try:
            proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            pass


def serve() -> None:
    """The helper's side of :class:`FigureWorker`: get matplotlib ready, then draw the one job sent on stdin.

    Prints ``ok`` when both figures are written and exits 0; exits 1 on anything else (an empty stdin:
    the main process gave up). A Ctrl-C in the terminal is the main process's to handle.
    """
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)       # (already, by _HELPER)
    try:
        import io

        warm = _figure(figsize=(1, 1))               # matplotlib imported and its font loaded meanwhile
        warm.subplots().set_title("0.1 [ms]")
        warm.savefig(io.BytesIO(), format="png", dpi=20)
        from matplotlib.ticker import MaxNLocator  # noqa: F401 - imported ahead of the job
        job = pickle.load(sys.stdin.buffer)
        draw(job["data"], job["directory"])
    except BaseException:  # noqa: BLE001 - any failure: the main process draws them itself
        sys.exit(1)
    sys.stdout.write("ok\n")
    sys.stdout.flush()
