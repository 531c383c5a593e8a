"""Defects found by the session-22 audit (B) of messages and warnings: each test failed before its fix."""

import warnings

import numpy as np
import pytest

from pipeline.analysis import analyse
from pipeline.errors import DrillprocWarning
from pipeline.sim import simulate


def _analyse_quietly(rec, params, **options):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = analyse(rec, params, sensitivity=False, **options)
    return res, [str(w.message) for w in caught if issubclass(w.category, DrillprocWarning)]


def test_low_rate_kink_warning_names_no_bias_direction():
    """At 10 kHz the kink-timed strikes came 8 samples early and the velocity +10.8 % high, while the
    warning said the strikes 'may be up to ~0.4 ms late and the impact velocity several % low'."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = simulate(duration=0.25, fs=10000)
    res, texts = _analyse_quietly(sim.recording, sim.params)
    truth = sim.summary["impact_velocity_m_s"]["mean"]
    assert res.summary["impact_velocity_m_s"]["mean"] > 1.05 * truth     # high, not low
    kink = [t for t in texts if "P1's expansion kink" in t and "at 10 kHz" in t]
    assert len(kink) == 1, texts
    assert "several % low" not in kink[0] and "late and the impact" not in kink[0]
    assert "either way" in kink[0] and "+10.8 % at 10 kHz" in kink[0] and "-4.4 % at 25.6 kHz" in kink[0]
    assert kink[0] in res.summary["warnings"]
