"""Short reprs of the results' parts: ``AnalysisResult.detection`` and ``SimulationResult.integration``.

In a notebook ``res.detection`` (a :class:`~pipeline.analysis.strikes.StrikeDetection`) printed 2.6 k characters
for the sample's first 0.15 s, and ``sim.integration`` (an :class:`~pipeline.sim.integrator.IntegrationResult`)
5.1 k for a 0.3-s run: the dataclass reprs listed every array in full (session 23's API audit). They now say
what the other result reprs say (counts and key figures, one line), with their fields as they were.
"""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

import pipeline

SAMPLE = Path(__file__).resolve().parents[1] / "sample_data" / "field_test_synthetic.h5"


@pytest.fixture(scope="module")
def detection():
    from pipeline.analysis import analyse

    with pipeline.read(SAMPLE) as rec:
        return analyse(rec, window=(0.0, 0.15), sensitivity=False).detection


@pytest.fixture(scope="module")
def integration():
    from pipeline.sim.simulate import simulate

    sim = simulate(duration=0.3)
    assert sim.success
    return sim.integration


def test_a_strike_detection_prints_its_counts_not_its_arrays(detection):
    text = repr(detection)
    assert len(text) < 250 and "\n" not in text and "array" not in text, text
    n = detection.strikes.size
    rejected = sum(r["count"] for r in detection.rejected)
    assert text == (f"<StrikeDetection: {n} strikes at samples {detection.strikes.min()}-{detection.strikes.max()} "
                    f"({n} by the P1 expansion kink), period {detection.period_s * 1e3:.4g} ms, noise "
                    f"{detection.noise_pa / 1e6:.3g} MPa RMS; {rejected} candidates rejected>")


def test_a_detection_without_strikes_says_what_the_signal_was():
    from pipeline.analysis.strikes import detect_strikes

    fs = 204800.0
    flat = np.full(int(0.2 * fs), 1.2e7)
    found = detect_strikes(flat, fs)
    assert found.strikes.size == 0
    assert repr(found) == f"<StrikeDetection: no strike; {found.observed}>"
    assert "flat" in found.observed


def test_an_integration_result_prints_its_counts_not_its_arrays(integration):
    text = repr(integration)
    assert len(text) < 300 and "\n" not in text and "array" not in text, text
    kinds = integration.events["kind"]
    stats = integration.stats
    assert text.startswith(f"<IntegrationResult success: {integration.t.size} samples of 15 states over 0-0.3 s, "
                           f"{kinds.size} events ({np.count_nonzero(kinds == 0)} strike, ")
    assert text.endswith(f"; rodas4 (numba Rosenbrock), {stats['n_steps']} steps ({stats['n_rejected']} rejected)>")


def test_a_failed_integration_says_why():
    from pipeline.sim.integrator import IntegrationResult

    failed = IntegrationResult(t=np.linspace(0.0, 0.01, 5), y=np.zeros((5, 15)), events={"kind": np.zeros(0)},
                               success=False, message="Maximum number of steps exceeded.", stats={})
    assert repr(failed) == ("<IntegrationResult failed (Maximum number of steps exceeded): 5 samples of 15 states "
                            "over 0-0.01 s, 0 events; integrator ?>")


def test_their_fields_are_as_they_were():
    from pipeline.analysis.strikes import StrikeDetection
    from pipeline.sim.integrator import IntegrationResult

    assert [f.name for f in fields(StrikeDetection)] == [
        "strikes", "onset_fraction", "timing_std_samples", "peaks", "prominence_pa", "period_s", "noise_pa",
        "n_outliers_replaced", "rejected", "thresholds", "observed", "cleaned", "criterion", "untaken_spikes"]
    assert [f.name for f in fields(IntegrationResult)] == ["t", "y", "events", "success", "message", "stats"]
