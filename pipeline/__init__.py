"""drillproc: percussion testing of hydraulic rock drills.

Ingest LMS/Simcenter SCADAS exports into one canonical recording, find the
striking points, reconstruct the piston velocity (Ma et al. 2019, eq. 11 and
eq. 27), and compare with a reference simulator of the percussion unit.

Everything the ``drillproc`` command does is a function here (SI units inside: Pa gauge, m, s)::

    rec = pipeline.read(path)                          # any supported export or .h5 -> Recording
    pipeline.ingest.ingest(source, "run07.h5")         # an export -> canonical recording file
    res = pipeline.analysis.analyse(rec)               # -> AnalysisResult: .summary, .cycles, .velocity
    res.write("run07_analysis")                        # summary.json, cycles.csv, analysis.h5, figures
    sim = pipeline.sim.simulate(duration=0.5)          # -> SimulationResult (.recording, .summary)
    sw = pipeline.sim.sweep({"delta": [8e-5, 1e-4]})   # -> SweepResult (.rows, .figures())
    pipeline.report.build_report("run07_analysis", None, "run07_report")
    table = pipeline.campaign.collect(["run07_analysis", "run08_analysis"])   # -> DataFrame
    params = pipeline.load_params(overrides={"P_in": 16e6})

Errors are :class:`pipeline.errors.DrillprocError` (catch it, or its subclasses); recoverable
problems are :class:`pipeline.errors.DrillprocWarning` warnings.
"""

#: Public names and the submodule each comes from, imported on first use (PEP 562): ``import pipeline``
#: imports nothing, so that the ``drillproc`` console script (:mod:`pipeline.cli`) reaches its Ctrl-C
#: handler before numpy and scipy are imported (a Ctrl-C while they were printed a traceback).
_PUBLIC = {"DrillParams": "params", "load_params": "params", "ChannelInfo": "recording", "Recording": "recording",
           "read": "io", "supported_formats": "io"}

__all__ = ["__version__", "ChannelInfo", "DrillParams", "Recording", "load_params", "read",
           "supported_formats"]

#: Subpackages reachable as attributes after ``import pipeline`` (``pipeline.analysis.analyse``, as the
#: README writes them), imported on first use so that ``import pipeline`` stays light (PEP 562).
_SUBMODULES = ("analysis", "campaign", "demo", "errors", "ingest", "io", "params", "recording", "report", "sim",
               "stats", "units")


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("drillproc")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        return "0.0.0+unknown"


def __getattr__(name):
    import importlib

    if name == "__version__":
        value = _version()
    elif name in _PUBLIC:
        value = getattr(importlib.import_module(f".{_PUBLIC[name]}", __name__), name)
    elif name in _SUBMODULES:
        return importlib.import_module(f".{name}", __name__)
    else:
        raise AttributeError(f"module 'pipeline' has no attribute '{name}'")
    globals()[name] = value            # (once: later lookups find it without this hook)
    return value


def __dir__():
    return sorted(set(globals()) | set(_SUBMODULES) | set(_PUBLIC) | {"__version__"})
