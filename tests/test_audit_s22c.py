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


def test_report_groups_rejections_keeping_channel_names():
    """The report's grouping turned 'non-finite P1/P2 samples in the cycle' into 'non-finite P…/P… samples',
    and 'P1 holds one reading' and 'P2 holds one reading' into one kind."""
    from pipeline.analysis import _reason_summary
    from pipeline.report.html import _rejections, reason_kind

    assert reason_kind("non-finite P1/P2 samples in the cycle") == "non-finite P1/P2 samples in the cycle"
    assert reason_kind("eq. 27 failed for d_1 = 3e-3 m (Table 2)") == "eq. 27 failed for d_1 = … m (Table 2)"
    assert reason_kind("P2 holds one reading (-0.090 MPa) for 2.50 ms") == "P2 holds one reading (… MPa) for … ms"
    summary = {"rejected": [{"reason": "non-finite P1/P2 samples in the cycle"}] * 2
               + [{"reason": "P1 holds one reading (1.000 MPa) for 3.10 ms"},
                  {"reason": "P2 holds one reading (0.500 MPa) for 2.00 ms"}]}
    assert _rejections(summary) == ("2 × non-finite P1/P2 samples in the cycle; 1 × P1 holds one reading (… MPa) "
                                    "for … ms; 1 × P2 holds one reading (… MPa) for … ms")
    assert _reason_summary([r["reason"] for r in summary["rejected"][2:]]) == (
        "P1 holds one reading (1.000 MPa) for 3.10 ms (1 cycle); "
        "P2 holds one reading (0.500 MPa) for 2.00 ms (1 cycle)")
