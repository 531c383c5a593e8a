"""What-if audit point of session 24 (scripts/whatif_audit.py; synthetic, simulated 1 s, the steady part kept).

Held out until session 24: seed 32. Point 78 (spool at 0.46 of its stroke at the strikes, x_4 17.5 mm,
d 14.2 mm): the rear chamber is on supply at every strike, and every strike is a rebound knee (step 7).
The recording ends 40 µs before a 16th strike; a crest of the supply's ringing in its last 0.2·T0, P2
after it falling as the spool vents the rear chamber, was taken for a strike (the existing cut-window
test compares bases with the other strikes that are not rebounds, and there were none): the last cycle
2.3 ms short, impact velocity −0.62 % noise-free, −0.30 % with 0.2 MPa of noise, where no warning
was given. (strikes.CUT_WINDOW_REBOUND_NOTE.)
"""

import numpy as np
import pytest

from audit_points import analyse_point, assert_timed, simulate_point, spool_at_strikes

SEED, POINT = 32, 78


@pytest.fixture(scope="module")
def point_78(audit):
    return simulate_point(audit, SEED, POINT)


def test_regime(point_78):
    rec = point_78.recording
    truth = rec.events["strikes"]
    period = float(np.median(np.diff(truth)))
    assert 0.3 < spool_at_strikes(point_78) < 0.6          # spool mid-travel at the strikes
    # the last strike more than 0.2·T0 before the end, the next one past it
    assert rec.n_samples - truth[-1] > 0.9 * period
    assert rec["x_p"][-1] > 0 and rec["v_p"][-1] < -10.0     # the piston still on its way to the bit


@pytest.mark.parametrize("noise_pa", [0.0, 2e5])
def test_no_strike_is_invented_before_the_recordings_end(audit, point_78, noise_pa):
    res, messages = analyse_point(audit, point_78, SEED, POINT, noise_pa)
    n = res.detection.thresholds["rebound_knee_strikes"]
    assert n == point_78.recording.events["strikes"].size   # every strike a rebound knee
    assert_timed(res, point_78)                             # and none spurious at the end
    reasons = [r["reason"] for r in res.detection.rejected]
    assert any("without the rebound knee of the other strikes" in r for r in reasons)
    assert not any("off the steady level" in m for m in messages)
