"""Field artefacts on the bundled sample (a simulator run with 0.2 MPa noise): each must give the
clean answer with an honest warning, or a rejection with a reason, never a silently wrong number.
The corrupted copies are built in memory (the sample is never modified)."""
import warnings
from pathlib import Path

import numpy as np
import pytest

import pipeline
from pipeline.analysis import analyse
from pipeline.errors import DrillprocWarning
from pipeline.recording import Recording

SAMPLE = Path(__file__).resolve().parents[1] / "sample_data" / "field_test_synthetic.h5"


@pytest.fixture(scope="module")
def sample():
    rec = pipeline.read(SAMPLE).to_memory()
    return {n: np.array(rec[n], dtype=np.float64) for n in rec.channel_names}, rec.fs


def _run(channels, fs):
    """(result, warnings as text) of analyse on an in-memory copy."""
    rec = Recording(channels, fs, synthetic=True)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = analyse(rec, sensitivity=False)
    return res, [str(w.message) for w in caught if issubclass(w.category, DrillprocWarning)]


def _v(res):
    return res.summary["impact_velocity_m_s"]["mean"]


@pytest.mark.parametrize("part", ["first", "second"])
def test_p2_missing_over_half_the_recording_leaves_the_other_half_exact(sample, part):
    """P2 NaN over one half: the other half's cycles are analysed as if the recording were cut there.
    Before, the gap's median fill narrowed the noise estimate (0.07 instead of 0.2 MPa), the floor
    test failed and every strike fell to the late P2 onset: impact velocity -5.9 % / -6.2 %, silent."""
    ch, fs = sample
    half = int(0.6 * fs)
    gap = {n: x.copy() for n, x in ch.items()}
    if part == "first":
        gap["P2"][:half] = np.nan
        cut = {n: x[half:] for n, x in ch.items()}
    else:
        gap["P2"][half:] = np.nan
        cut = {n: x[:half] for n, x in ch.items()}
    res, _ = _run(gap, fs)
    ref, _ = _run(cut, fs)
    assert res.summary["n_cycles"] == ref.summary["n_cycles"]
    assert _v(res) == pytest.approx(_v(ref), rel=2e-4)
