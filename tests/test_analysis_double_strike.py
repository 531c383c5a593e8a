"""analyse on a double-striking drill (the reference simulator driven into the regime; it warns itself).

The detector looks for P2's rebound spike rising from the rear chamber's low state. On a double-striking
drill the rear chamber is still on supply at the strikes, so it finds one P2 spike per valve cycle (after
the valve's switch), which is no strike: every strike missed and the cycles' figures meaningless, or every
strike found but late. Neither may be reported as a normal drill's results.
"""

import re
import warnings

import numpy as np
import pytest

from pipeline.analysis import analyse
from pipeline.errors import DrillprocWarning
from pipeline.recording import Recording
from pipeline.sim.simulate import simulate


def _noisy(src, noise_pa, seed):
    rng = np.random.default_rng(seed)
    return Recording({n: src[n] + rng.normal(0.0, noise_pa, src.n_samples) for n in ("P1", "P2", "P3", "P4")},
                     src.fs, synthetic=True)


def _simulate(overrides):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sim = simulate(duration=0.3, overrides=overrides)
    assert sim.success, sim.message
    assert any(str(w.message).startswith("Double strike") for w in caught)      # the simulator says so itself
    return sim


def _analyse(rec, params):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = analyse(rec, params, sensitivity=False)
    issued = [str(w.message) for w in caught if issubclass(w.category, DrillprocWarning)]
    assert res.summary["warnings"] == issued
    return res, issued


@pytest.fixture(scope="module")
def strong_weak():
    """x_4 = 4 mm, delta = 0.08 mm: strikes of 11.5 and 5.9 m/s in turn, 9.6 and 24.6 ms apart."""
    return _simulate({"x_4": 0.004, "delta": 8e-5})


@pytest.fixture(scope="module")
def alternating():
    """x_4 = 5.8 mm, delta = 0.08 mm: strikes of 11.46 and 11.82 m/s in turn, 23.18 and 22.81 ms apart."""
    return _simulate({"x_4": 0.0058, "delta": 8e-5})


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_missed_strikes_of_a_double_striking_drill_are_warned_of(strong_weak, noise_pa):
    """One P2 spike per valve cycle, 330 samples after the weak strike, was taken for the strike: 8 of the
    17 strikes "found", none within 300 samples of a true one, and 7 cycles of 18.5 m/s (the truth: 11.5 and
    5.9 m/s) reported without a word (with 0.2 MPa noise only a timing-σ note on one strike). The
    reconstructed stroke, 158 mm, exceeded the piston's travel s_p = 120 mm, and that was warned of.
    Since the rebound on supply is tried with P2's braking hump after it (strikes.py, high_left; session
    13), the strong strikes are found, each within a sample; the weak ones, within half a period, are
    not, and eq. 27 closed over cycles that hold one read 14.0 m/s (stroke 87 mm, within s_p), the
    reconstructed piston turning back 64 mm from the bit inside every cycle, warned of as "do not use".
    Since step 8 searches a turn that high from the reconstruction's top (session 15) the weak strikes are
    found there and every cycle is split: the strong strikes' figures, the weak ones in cycles.csv."""
    sim = strong_weak
    truth = sim.recording.events["strikes"]
    v_true = -sim.recording["v_p"][truth - 1]
    assert v_true.max() > 11.4 and v_true.min() < 6.0                  # the regime the test is about
    rec = sim.recording if noise_pa == 0 else _noisy(sim.recording, noise_pa, 1)
    res, issued = _analyse(rec, sim.params)
    is_strong = v_true > 10.0
    strong = truth[is_strong]
    # (the last strong strike, 0.48 ms before the recording's end, is not found: Known limitations)
    assert res.strikes.size == strong.size - 1 and np.abs(res.strikes - strong[:-1]).max() <= 2
    c = res.cycles
    closing = np.array([np.argmin(np.abs(truth - e)) for e in c.end_sample])
    assert is_strong[closing].all() and not is_strong[closing - 1].any()
    assert c.impact_velocity_m_s.to_numpy() == pytest.approx(v_true[closing], rel=1e-3)
    at = np.rint(c.secondary_strike_time_s.to_numpy() * rec.fs)
    assert np.abs(at - truth[closing - 1]).max() <= 8          # weak strikes: within 7 samples at 0.2 MPa
    assert c.secondary_impact_velocity_m_s.to_numpy() == pytest.approx(v_true[closing - 1], rel=0.01)
    n = res.summary["n_cycles"]
    found = [w for w in issued if "hold a second strike" in w]
    assert len(found) == 1 and f"{n} of {n} cycles" in found[0] and "\n" not in found[0]
    assert not any("Do not use these figures" in w for w in issued)


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_alternating_cycles_of_a_double_striking_drill_are_warned_of(alternating, noise_pa):
    """Every strike was found but 121 samples (0.59 ms) late, the impact velocity +5.0 % (12.22 against
    11.64 m/s), silently. The rear chamber is on supply at the strikes; the rebound spike rising from the
    supply level is now taken and timed at its knee (strikes.REBOUND_SLOPE_RATIO): every strike within a
    sample. The cycles do alternate (11.82 / 11.46 m/s, 23.17 / 22.81 ms), which is warned of."""
    sim = alternating
    truth = sim.recording.events["strikes"]
    rec = sim.recording if noise_pa == 0 else _noisy(sim.recording, noise_pa, 1)
    res, issued = _analyse(rec, sim.params)
    assert res.summary["n_strikes"] == truth.size
    assert np.max(np.abs(res.strikes - truth)) <= 2
    v_true = -sim.recording["v_p"][truth - 1][1:]
    assert res.summary["impact_velocity_m_s"]["mean"] == pytest.approx(v_true.mean(), rel=1e-3)
    # the detector's per-cycle alternation follows the truth's: the even cycles (strikes at odd indices
    # close them) are the slow ones in both
    v_true = -sim.recording["v_p"][truth - 1][1:]
    v = res.cycles.impact_velocity_m_s.to_numpy()
    cyc = res.cycles.cycle.to_numpy()
    assert np.sign(v[cyc % 2 == 0].mean() - v[cyc % 2 == 1].mean()) == np.sign(
        v_true[cyc[cyc % 2 == 0]].mean() - v_true[cyc[cyc % 2 == 1]].mean())
    alt = [w for w in issued if "alternates" in w]
    assert len(alt) == 1 and "\n" not in alt[0]
    assert "impact velocity alternates between 11.82 and 11.46 m/s" in alt[0]
    assert re.search(r"period alternates between 23\.1[78] and 22\.81 ms", alt[0])
    assert "double-striking" in alt[0]
