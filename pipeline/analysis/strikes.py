"""Striking points from the rear-chamber pressure P2.

At the strike the piston reverses within a fraction of a millisecond; its
rebound compresses the rear chamber, which the valve has just connected to the
return line, so P2 shows a narrow spike rising sharply out of a low level. The
strike instant is the *onset* of that spike: the pressure minimum right before
the sharp rise (the paper's "feature of rear-chamber's pressure spike"). Every
threshold is derived from the recording itself:

1. **Isolated outliers** (single samples sticking out of the line through their
   neighbours by more than 8 noise standard deviations, the noise estimated from
   the median absolute first difference) are replaced by the neighbours' mean.
2. **Period** T0 from the autocorrelation of P2 (block-averaged to ~2.5 kHz): the
   first autocorrelation peak reaching 60 % of the highest one between 2.5 ms and
   0.5 s (the first strong peak, so 2·T0 is not taken for T0); the half lag where the autocorrelation
   peaks there too by half as much (alternating cycles: HALF_LAG_MIN_REL).
3. **Spike candidates** on P2 block-averaged to ~25 kHz: local maxima whose
   prominence over the lowest level within 0.06·T0 before and within 0.2·T0 after
   is at least max(8 % of the P2 swing (95th − 5th percentile), 6 noise standard
   deviations), and whose both bases lie in the lower half of the swing. The
   braking-phase peak (P2 high before and after) fails the base test; noise
   bumps fail the prominence test. A spike whose window after it the recording's end cuts must rise
   from a base like the other strikes' (CUT_WINDOW_MIN_STRIKES).
4. **One strike per period**: among candidates closer than 0.5·T0 the most
   prominent wins; candidates weaker than 25 % of the median winner are dropped. A winner within
   0.5·T0 of the start may have lost to a stronger spike before the first sample: it is kept only if
   P2 shows the drive stroke's high level before it, or P1's kink times it at the recording's usual
   kink-to-onset delay.
5. **Onset**: on the full-rate signal, a continuous broken line (two straight
   segments, free knee) is fitted by least squares to the window from two rise
   lengths before the minimum to the point where the spike reaches 40 % of its
   height; the knee is the strike. This is unbiased for a kink buried in noise,
   where the argmin of a noisy floor is not. The scatter of the knee (from the
   curvature of the fit residual) is reported as the timing uncertainty.
6. **Cavitated rear chamber** (a deviation from the paper's P2-only rule, only when
   P1 is given): if P2 just before the onset sits flat at the cavitation floor
   (−0.09 MPa, within 3 noise σ), the spike is late — the vapour must collapse
   before P2 can rise. The strike is then timed at the front chamber's expansion
   kink inside the floor interval: at the strike ẋ jumps from −v_i to +v_r, the
   volume rate A1·ẋ changes sign and dP1/dt drops at once by ≈ K_e·A1·(v_i+v_r)/V1.
   The largest negative slope jump of P1 (least-squares slopes over ~30 µs on each
   side) is taken if it exceeds 6 σ of its noise; otherwise the P2 onset stays. Among the
   significant troughs the kink is told from the crest of P1's ringing by its slope jump with
   the local curvature fitted alongside (:func:`hinge_jumps`; a replacement must win over a half-width
   of HINGE_SHORT_FRACTION too), knees where P1 itself sits at the
   cavitation floor not scored (a cavitated front chamber has no expansion kink); a floor level below −0.09 MPa
   (a negative zero offset of P2) counts as the floor. A significant trough cut off by the floor (P1
   emptied within a few samples: only the rebound does that) is preferred. Where P2 falls from the
   spike taken and rises again within 1 ms (a refill's water hammer taken for the rebound spike), P1 is
   also searched past that second rise; where P2 rose from the floor into a hump within 1 ms before an
   onset not at the floor (a rebound spike weaker than the rise after it), that hump's floor interval is;
   a floor stretch at the onset shorter than the judged window (a refill hump fallen back just before the
   strike) counts as the floor.
   :attr:`StrikeDetection.criterion` says which rule timed each strike.
7. **Rear chamber on supply at the strike** (a spool switching after it, or mid-travel; only when P1
   is given): a spike with P2 back in its low state within 0.2·T0 after it (not necessarily low on
   median there: a braking hump may follow, or the recording's end cut the window) whose base before
   it lies at least half way from P2's 5th percentile to its two-state split (REBOUND_BASE_FRACTION) is
   taken, first in its half period, if it rises from a knee where P2's slope jumps to ≥
   REBOUND_SLOPE_RATIO times the steepest slope of the millisecond before (or by that many times any
   slope jump of it) while P1 falls at the same sample, or (the spool mid-travel) where P2 falling
   turns into a rise by a slope jump ≥ REBOUND_SLOPE_RATIO times any of the millisecond before while
   P1's slope jumps down into a fall at that sample (:func:`_rebound_knee`); it is timed at that knee
   and left out of step 6. A spike whose base lies between P2's low state (5th percentile plus the
   prominence threshold) and that base level, part-way down the venting fall, is tried for the V
   knee alone. Where such rebounds were found, a spike rising from P2's low state needs
   P2's median after it below that base level too.
"""

from __future__ import annotations

import functools
import logging
import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from .._words import count
from ..errors import DrillprocWarning
from .metrics import CAVITATION_PA, two_level_split

logger = logging.getLogger("drillproc")

PERIOD_RANGE_S = (2.5e-3, 0.5)

#: A chamber pressure whose samples (1st-99th percentiles, for analyse's check of P1 and P2) lie within
#: this band, Pa, is flat: it holds one value (a dead or disconnected sensor, a constant exported in its
#: place), far below any sensor's noise and any chamber's swing (tens of MPa)
FLAT_CHANNEL_PA = 0.01e6

#: Step 2: where P2's autocorrelation also peaks at about half the lag taken (0.4-0.6 of it) by at least
#: this fraction of that lag's correlation (and 0.2), the half lag is the period. A drill whose cycles
#: alternate (long and short, strong and weak in turn: what-if audit seed 3, point 17, periods 5781 /
#: 5869 samples in turn, 0.4 ms apart) repeats exactly only every second strike, and the sharp ringing
#: of P2 decorrelates at one period (0.41 against 0.70 at two, 0.75 at four): T0 came out as two
#: periods, and the first strike, within 0.5·T0 of the start, was dropped by step 4 (no warning; the
#: strikes 0.5·T0 apart survived only by 43 samples). On a drill that does not alternate P2 is
#: anticorrelated at half its period (bundled sample −0.51 of the peak, simulator −0.07 to −0.16).
HALF_LAG_MIN_REL = 0.5

#: Strike timing criteria (StrikeDetection.criterion, cycles.csv, summary.detector.strike_criteria).
P2_ONSET = "p2_onset"
P1_KINK = "p1_expansion_kink"

#: Lowest sample rate at which P1's expansion kink is trusted, Hz. The slope windows are 30 µs but at
#: least 3 samples; at 25.6 kHz they span 117 µs, a third of the front chamber's ~3 kHz ringing, whose
#: crest then looks as sharp as the kink (simulator: every strike 9 samples late, impact velocity
#: −4.4 %); at 51.2 kHz (59 µs windows) strikes are within a sample, velocity +0.04 %. So windows of up
#: to twice the 30 µs design are accepted: 3 samples in 60 µs.
P1_KINK_MIN_FS = 3 / 6.0e-5

#: How far past the P2 onset P1's kink is searched, s. A high return pressure can refill the rear
#: chamber's cavity ~0.2 ms before the strike (simulator, P_out = 6 MPa), so P2 leaves the floor before
#: the strike; searched only before the onset, the kink was missed and the floor's entry taken instead
#: (every strike 1.1 ms early, impact velocity +17.7 %). With a late
#: spool switch and P_out 2.9 MPa the cavity refilled 0.35 ms before the strike and a P1 crest 1.7 ms
#: early was taken (impact velocity +22 %): 0.45 ms. (Searching on to the spike's peak instead
#: mistimed noisy low-pressure strikes; a cavity refilled earlier still, 0.66 ms at P_out 2.7 MPa, is
#: found past P2's second rise: SECOND_RISE_S.)
P1_KINK_AFTER_ONSET_S = 4.5e-4

#: How long after the P2 spike's peak a second rise is looked for, s (:func:`second_rise`). With a
#: late switch and P_out 2.7 MPa the rear cavity refills 0.66 ms before the strike: the refill's
#: water hammer is a hump of ~9.5 MPa that falls back to the floor at the strike, and the rebound
#: spike that follows (as high) lost to it; the hump's peak lies 0.33 ms before the strike.
SECOND_RISE_S = 1.0e-3
#: A kink found past a second rise replaces the pick before it only if its curvature-free slope jump
#: (:func:`hinge_jumps`) is this many times the pick's: on the simulator the strongest hinge within
#: 1.5 ms after a true kink is at most 0.68 of it (a cut-off kink aside, whose pick is kept), while
#: the refilled strike's kink is 4.0 times the P1 crest taken before it.
SECOND_RISE_HINGE_RATIO = 1.5


#: Shortest data over which P2's two-state split (:func:`two_level_split`) is used, s: two cycles at
#: the paper's 42 Hz
SPLIT_MIN_S = 0.05


#: Shortest stretch of P2 at the cavitation floor right at a P2 onset, s, that times the strike from P1's
#: kink when P2 was off the floor before it (a cavity that emptied again just before the strike; see
#: :func:`front_chamber_timing`): two slope windows of P1. Late switch, P_out 2.7 MPa: ~0.1 ms.
FLOOR_MIN_S = 6.0e-5

#: A short floor stretch whose P1 interval reaches P1's own floor within this time of the stretch's first
#: sample is the bottom of P2 after a rebound spike weaker than the next rise, not a strike, s (see
#: :func:`front_chamber_timing`). P_in 7.5 MPa, 0.4 MPa noise: P1 at its floor 0.07-0.16 ms into the
#: stretch; a strike on a short floor (spool at 0.29-0.34 of its stroke, what-if points 3 and 81): the
#: front chamber empties as the piston rebounds, 0.12-0.14 ms after the strike, 0.24-0.31 ms into it.
SHORT_FLOOR_P1_EMPTY_S = 2.0e-4


#: Zero tolerance of "P1 at the cavitation floor" for a kink cut off by the floor (plus 3 σ of the P1
#: noise), Pa: the sensor zero tolerance of the cavitation time
P1_FLOOR_CLIP_TOL_PA = 5.0e4


#: Half-width of the curvature-free slope-jump statistic (:func:`hinge_jumps`) that tells P1's kink
#: from the crest of its ringing, s (at least 3 slope windows). Over ±170 µs a parabola follows the
#: ~2.2 kHz ringing well enough that its crest scores ~0 while the kink keeps its full jump; on the
#: simulator resampled to 51.2 / 102.4 kHz with 0.3-0.8 MPa noise (and at 204.8 kHz to 1.2 MPa) it
#: ranked the true kink first on every strike; ±90 µs at 102.4 kHz + 0.8 MPa did not on 4 of 54.
HINGE_HALF_WINDOW_S = 1.7e-4

#: The curvature-free slope jump at a second, shorter half-width (this fraction of the one above, at
#: least 3 slope windows), which a pick must also win to replace another (see :func:`hinge_jumps`). A
#: kink's slope jump does not depend on the half-width; a ringing crest's does, steeply, wherever the
#: window spans much of the ringing's half period and the parabola no longer follows it. What-if seed
#: 4, point 96 (P_in 22.4 MPa: P1 rings by ±10 MPa at ~2.7 kHz after the strike, the crest 55 samples
#: on, where the void collapses and P2 rises): over ±170 µs the crest scored −2.17e11 Pa/s against the
#: kink's −2.16e11 and was taken, every strike 54-55 samples late, impact velocity −3.6 %, no warning;
#: over ±88 µs the kink keeps −2.1e11 and the crest falls to −0.4e11 (±98 µs: −0.5e11).
HINGE_SHORT_FRACTION = 0.5


#: A rebound with the rear chamber still on supply (a spool switching after the strike: simulator,
#: pilot port x_4 = 5-16 mm at δ = 0.1 mm). The rebound then compresses the pressurised rear chamber:
#: P2, ringing by ±2 MPa around the ~16 MPa supply (slopes up to ~25 MPa/ms), turns at a knee at the
#: strike sample itself into a straight rise of ~145 MPa/ms (K_e·A2·v_r/V2) to ~38 MPa within 0.25 ms,
#: while P1 (front chamber on return, ~1.5-9 MPa) falls to the cavitation floor within 2-4 samples.
#: The spike's base before it is high, so the base test of step 3 rejected it, and a later spike or
#: P1's steep rise when the spool vents the rear chamber ~1.1 ms later was taken: every strike 120-254
#: samples late, impact velocity +0.3 to +6.3 %, or no strike found at all (x_4 = 7 mm). A spike that
#: fails the base test only because its base before it is high (P2 low after it, as after a rebound)
#: is taken if it rises from such a knee, within REBOUND_RISE_MAX_S before its peak: P2's least-squares
#: slope over REBOUND_SLOPE_WINDOW_S after the knee at least REBOUND_SLOPE_RATIO times the steepest
#: one over REBOUND_PRE_S before it (and its slope jump 6 noise σ), and P1 falling there by 6 noise σ
#: of its medians and REBOUND_P1_DROP_MIN_PA. A braking peak rises gradually (no knee) with P1 not
#: falling, and P2 stays high after it; it is not affected. Such a strike is timed at the P2 knee
#: (a :data:`P2_ONSET`: the paper's rule) and left out of the P1 kink passes.
REBOUND_SLOPE_WINDOW_S = 6.0e-5
#: (the knee within 1 ms before the peak: with the spool part-way, P2 at ~10 MPa between its states at
#: the strike, the rebound rises to a ~23 MPa shoulder and on to its peak 0.58 ms after the knee, or up
#: to 0.72 ms with a late switch; within the 0.5 ms of session 13 the knee searched was the shoulder's,
#: P1 did not fall there, and the floor's refill hump 2 ms on was taken: what-if seed 9 point 38, every
#: strike 249 samples late, +1.1 %, seed 8 point 82 one strike 391 samples off, +0.31 %, both silent)
REBOUND_RISE_MAX_S = 1.0e-3
REBOUND_PRE_S = 1.0e-3
#: measured slope ratios 5.7-12 noise-free (~145 MPa/ms against the ringing's 12-25), ≥ 3.9 with
#: 0.2 MPa noise; the gradual rise into a braking peak or a ringing crest is ~1
REBOUND_SLOPE_RATIO = 3.0
#: measured P1 drops 1.7-5 MPa at the knee
REBOUND_P1_DROP_MIN_PA = 2.0e5
#: P1's drop at the knee passes on medians of max(slope window, 6) samples, as before, or of this many
#: (the slope window itself where longer). Its 6-σ test, 6 · 1.2533 · σ1 · √(2 / n), depends on the
#: count of samples, not on their span, and the drop is bounded by P1 on the return line less the
#: cavitation floor: ~1.0-1.4 MPa with a low return pressure (what-if seed 9 point 58, P_out 0.73 MPa,
#: a late switch). On 6 samples below 204.8 kHz (σ1 reading 0.22-0.24 MPa with 0.2 MPa of noise) the
#: test asked for 0.94-0.97 MPa at 51.2 kHz and 1.05-1.07 MPa at 102.4 kHz; a knee whose drop read 0.91
#: failed and fell back to step 5's onset fit, whose floor was the supply's ringing trough 0.78 ms before
#: it: one strike 40 samples early, silent (51.2 kHz); 4 of 17 strikes 32-111 samples off at 102.4 kHz.
#: 12 samples (the slope window at 204.8 kHz; 234 µs at 51.2 kHz, within which P1 stays on its floor
#: there: ≥ 0.7 ms) ask for 0.67 / 0.75 MPa. The 6-sample test stays as an alternative, not replaced:
#: with the spool mid-travel P1 rises steeply into the strike and rings after it (a cusp, seed 1 point 7
#: at 51.2 kHz: 2.1 → 7.4 MPa over 14 samples), and 12-sample medians read no drop there (−0.5 MPa
#: against +0.99 on 6), a strike passed on 6 samples was lost, 136 samples late.
REBOUND_P1_MEDIAN_SAMPLES = 12
#: A knee's slope jump against the largest over the REBOUND_PRE_S before it (the jump ratio of the
#: sharpness test, REBOUND_JUMP_NOTE) is judged a second time, with that largest jump less this many
#: noise σ of the jump statistic, for the spikes tried as rebounds that failed in a half period holding
#: no rebound knee, where the recording's other periods hold at least CUT_WINDOW_MIN_STRIKES of them
#: and half its periods do. At 51.2 kHz with 0.2 MPa of noise the largest of the ~50 noise-borne jumps
#: of the millisecond before a knee is ~3-4 σ (σ of the 3-sample statistic: σ2 itself), the knee's
#: ~10 σ, so a knee fails the ratio of 3 by noise alone: what-if seed 11 points 100 and 118, seed 10
#: point 55 (spool at 0.48-0.57 of its stroke, P2 falling from the supply into a V at 5-10 MPa): the V
#: knee's jump ratio 2.75-3.0 against 6-20 noise-free, every other test passed; the spike, its base
#: high, lost to the rear chamber's refill from the floor 0.7-1.4 ms later, and step 6 took a crest of
#: P1's ringing there for the kink: one strike 25-73 samples late, −0.6 to −0.85 %, silent (other noise
#: draws: in 17 / 6 / 5 of 40 at 51.2 kHz, 1 / 0 / 0 at 102.4 kHz). Less 3 σ, the noise's maximum goes
#: while a ringing crest, whose jump is as large as those before it, still fails: it passes the ratio
#: only below 4.5 σ, which the 6-σ test of the jump itself refuses.
REBOUND_RETRY_NOISE_SIGMA = 3.0
# REBOUND_JUMP_NOTE: with the supply ringing hard (a late switch, spool at 0.84: P2 8-22 MPa at ~0.9 kHz,
# slopes to ±47 MPa/ms with 0.2 MPa noise) the rebound's 110-160 MPa/ms after the knee is only 2.7-3.0
# times the ringing's steepest slope at 6 of 15 strikes, while its slope jump there (120-150 MPa/ms) is
# 5.2-7.8 times the largest over the millisecond before (10-14 noise-free): the knee also counts on
# that jump, as the V knee does. Before, what-if seed 9 point 58 with 0.2 MPa noise had 4 of 17
# strikes timed at the ringing trough 119-205 samples early, −4.5e-3, silent.
# V knee: a rebound with the spool mid-travel at the strike (audit points 41, 61, 98, 102: 0.53-0.55 of its
# stroke): the rear chamber is being vented, P2 falls from the supply at 25-48 MPa/ms, and the rebound
# turns it at the strike sample into a rise of 70-110 MPa/ms (a V: slope jump +110-155 MPa/ms, at
# most 21 MPa/ms anywhere over the millisecond before, with 0.2 MPa noise), the spike peaking at
# 15-25 MPa 0.1-0.2 ms later; the front chamber, filling, turns at the same sample from a rise of
# 80-130 MPa/ms into a fall of 40-70 MPa/ms (a cusp; its level does not drop at once). The spike lost
# to the rear chamber's refill hump from the floor 1.4 ms later, whose floor interval step 6 searched
# for P1's kink, taking a crest of P1's ringing 0.8 ms after the strike: every strike 163-213 samples
# late, impact velocity -6.8 to -9.3 %, no warning. Such a knee counts (:func:`_rebound_knee`) where
# P2's slope jumps from a fall by REBOUND_SLOPE_RATIO times the largest slope jump over REBOUND_PRE_S
# before it (and 6 noise σ), while P1's slope jumps down (6 noise σ) into a fall at the same sample:
# the volume rates of both chambers reverse with the piston.
# REBOUND_V_BASE_NOTE: a V knee whose bottom lies below the rebound base level. With the spool further
# on at the strike (audit seed 5, points 108 / 91: 0.44 / 0.47 of its stroke) the rear chamber has
# been vented longer, P2 falls at 64-86 MPa/ms into a V at 3.7-4.4 MPa (rebound base level 5.7 / 7.2
# MPa), and soft rock (K_rock 2.1-2.2e8 N/m, the bottom of the audit's range) gives a slow rebound
# (6.0-6.1 m/s from 12.2-12.7) whose spike stands only 4.3-4.5 MPa (at 25 kHz) above the V before the
# venting pulls P2 down again; the rear chamber's refill humps or ringing after it were more
# prominent (4.8-6.1 MPa) and were taken: every strike 128-162 samples late, impact velocity -6.1 /
# -8.2 %, no warning. P2 cannot rest between its two states: a base above its low state (5th
# percentile plus the prominence threshold) and below the rebound base level lies on the venting
# fall (or a refill rise, which has no V), so such a spike is tried for the V knee alone (not for the
# rise out of a supply level). Seed 3 point 80 (spool 0.45, 167-181 samples late, warned) is the same.

#: A spike within 0.2·T0 of the recording's end (step 3's window "P2 low after it" cut short) is taken
#: only if its base before it lies no higher than the highest of the recording's other strikes' bases
#: (lowest level over the 0.06·T0 before each, strikes chosen as in step 4 from the spikes with the
#: whole window) plus the prominence threshold, where there are CUT_WINDOW_MIN_STRIKES such strikes:
#: the rebound spike rises out of the rear chamber's low state, at the same level in every cycle.
#: What-if audit seed 2, point 51 (P2 ringing ±10 MPa about 20 MPa on supply): a ringing crest 1.1 ms
#: before the end, base 5.5 MPa against the strikes' 0.1-0.6 MPa, passed on the 0.5 ms of P2 after it
#: (median 10.9 MPa, below the 12.5 MPa split), outranked the last strike 2696 samples before it and
#: suppressed it; a crest 938 samples before that strike was taken instead: one spurious strike, one
#: 4.6 ms early, impact velocity −5.1 %, no warning. (A rebound on supply keeps its knee test, step 7.)
CUT_WINDOW_MIN_STRIKES = 2
# CUT_WINDOW_REBOUND_NOTE: where the recording's strikes with the whole window are rebounds on supply
# (REBOUND_BASE_FRACTION; at least CUT_WINDOW_MIN_STRIKES of them, more than the other strikes), there are
# too few other strikes to compare the base with, and a spike in the last 0.2·T0 that failed the rebound
# knee test is not taken: a rebound there keeps its knee test, which needs only two slope windows of P2
# after the peak. What-if seed 32, point 78 (spool at 0.46 of its stroke at the strikes, all 15 strikes
# rebound knees): a crest of the supply's ringing 2.4 ms before the next strike and 1.2-2.5 ms before the
# recording's end, P2 after it falling as the spool vented the rear chamber, was taken for a 16th strike,
# the last cycle 2.3 ms short: impact velocity −0.62 % noise-free (warned: the cycle off the steady
# level), −0.30 % with 0.2 MPa of noise (the crest 1.2 ms before the end, no warning).

#: How high P2's lowest level over the 0.06·T0 before a spike must lie for the spike to be tried as a
#: rebound on supply: this fraction of the way from P2's 5th percentile (the floor or the return level)
#: to its two-state split. Above the split itself (the rule before) missed the strongly ringing supply
#: of a late switch at x_4 = 9 mm (audit point 89: ±14 MPa around ~16 MPa, lowest 10.1-10.8 MPa before
#: the strike, split 17.4 MPa): a spike from the floor 6 ms later was taken, every strike ~240 samples
#: late and a spurious one per two cycles, impact velocity −13 % (−34 % with 0.2 MPa noise), no
#: warning. Half way (8.7 MPa there) keeps a rebound from the floor or the return line out (the knee
#: test decides the rest: a ringing crest has no knee and P1 does not fall at it).
REBOUND_BASE_FRACTION = 0.5
# REBOUND_RINGING_BASE_NOTE: a supply ringing so hard that its troughs reach P2's low state. With the
# spool at 0.94 of its stroke at the strike, δ 0.143 mm and 14 mm pipelines (what-if seed 13 point 49)
# the rear chamber on supply rings between 2 and 30 MPa; the rebound turns P2 at the strike sample, from
# anywhere between 4.2 and 24 MPa, into a rise to ~55 MPa, and the spool vents the rear chamber 1.3 ms
# later. The lowest level over the 0.06·T0 before the spike, a ringing trough, put 9 of 20 spikes in
# the part-vented class (V knee only: there is no V) or in P2's low state (no knee test at all), and a
# spike of 85 MPa from the floor 7 ms later (the spool returning during the return stroke) won; step
# 6 then took the floor's entry for P1's kink: those 9 strikes 230-300 samples late, impact velocity
# +9.4 % with 0.2 MPa noise, no warning. A spike from such a base is now tried for the rise out of the
# supply where P2 over the slope window before the knee stays above the rear chamber's floor (−0.09 MPa,
# or P2's 5th percentile if lower: a negative zero offset) by 3 noise σ and REBOUND_V_FLOOR_MARGIN_PA,
# and P1 falls to its lowest level (plus 6 noise σ) within two slope windows after it, as a rebound
# empties the front chamber, on return, at once. A rebound from the floor, or a refill rise from it,
# has the floor before its knee: with 0.2 MPa noise the largest slope jump of such a rise lies a few
# samples into it, and a level taken at the knee itself let through the late P2 onset of a cavitated
# rear chamber (P_in 8 MPa, tests/test_sim_whatif.py: 4 of 11 strikes 190 samples late) and a refill
# rise with P1 falling steadily as the piston moved back (seed 3 points 90 and 115: a strike 5.4-6.5 ms
# late, −3.4 and −15 %, warned); a median over the window before the knee let the bottom of a venting
# fall through (seed 3 point 87, P2 falling at ~60 MPa/ms onto the floor 4 samples before the strike).
# A spike from the low state is also tried for the V knee, where P2 at the knee (the median of its 3
# samples) lies above that floor level and its fall into the knee exceeds 6 noise σ of P2's slope: with
# the spool mid-travel and the rear chamber vented to a return that holds it off the floor, the V's
# bottom is P2's low state itself (seed 16 point 61: P2 falling at 0.18 MPa per sample into a V at
# 1.2 MPa, its 5th percentile 1.18 MPa), and the P2 onset fit of step 5, its straight segments laid over
# the curved fall and rise, put every strike 1.5-1.8 samples late (mean impact velocity −1.16e-3
# noise-free, −1.28e-3 at 0.2 MPa, silent; seed 3 point 120, seed 4 point 111, seed 5 point 55 and seed
# 17 point 67 likewise, −1.0 to −1.3e-3); the V knee's fit about the slope jump (±2 slope windows) is
# within half a sample. (Resting on its floor before a refill rise P2's slope has either sign: with P1
# turning at a crest there a refill rise was taken for a V, seed 4 point 24 at 0.2 MPa, one strike 5 ms
# late, −3.8 %, warned, until the fall was required.) The knee test runs on the spikes from the low state
# only where P2 stays above P2's 5th percentile plus half the prominence threshold over the
# REBOUND_RINGING_RISE_S before their peak, or falls by that much over the REBOUND_V_FALL_S before its
# lowest level of the REBOUND_RISE_MAX_S before the peak (block-averaged): cost filters, the knee
# decides. A rebound from the floor rises in less than the first (bundled sample: 0.27-0.30 ms from its
# last sample at that level to the peak) and rests on the floor before it (no fall), so the bundled
# sample runs no extra knee tests; seed 13 point 49's spikes are 2.3-3.2 ms clear of that level, and
# seed 17 point 67's V bottom lies 0.27 ms before its peak.
REBOUND_RINGING_RISE_S = 5.0e-4
REBOUND_V_FLOOR_MARGIN_PA = 1.0e5
REBOUND_V_FALL_S = 2.0e-4


@dataclass
class StrikeDetection:
    """Result of :func:`detect_strikes`.

    Attributes
    ----------
    strikes : ndarray of int, shape (n_strikes,)
        Sample indices of the strike onsets.
    onset_fraction : ndarray, shape (n_strikes,)
        Sub-sample knee position relative to ``strikes`` (samples, in [−0.5, 0.5] for a P2 onset,
        in (−1, 0] for a P1 kink).
    timing_std_samples : ndarray, shape (n_strikes,)
        Standard uncertainty of each onset from the knee fit, samples.
    peaks : ndarray of int
        Sample of the spike maximum for each strike.
    prominence_pa : ndarray
        Spike height over its bases, Pa.
    period_s : float or None
        Autocorrelation period T0, s.
    noise_pa : float
        Estimated white-noise standard deviation of P2, Pa.
    n_outliers_replaced : int
        Isolated outlier samples replaced before detection.
    rejected : list of dict
        Candidates not taken, with the reason.
    thresholds : dict
        The data-derived thresholds actually used.
    untaken_spikes : ndarray of int
        Peaks (samples) of P2 spikes, as strong as a strike's, left out within half a period after a
        rebound on supply that a braking hump follows: the hump, or a second strike.
    criterion : ndarray of str, shape (n_strikes,)
        What timed each strike: :data:`P2_ONSET` (the paper's rule) or :data:`P1_KINK` (the front
        chamber's expansion kink, used when the rear chamber sat at the cavitation floor).
    """

    strikes: np.ndarray
    onset_fraction: np.ndarray
    timing_std_samples: np.ndarray
    peaks: np.ndarray
    prominence_pa: np.ndarray
    period_s: float | None
    noise_pa: float
    n_outliers_replaced: int
    rejected: list = field(default_factory=list)
    thresholds: dict = field(default_factory=dict)
    observed: str = ""
    cleaned: np.ndarray | None = field(default=None, repr=False)
    criterion: np.ndarray | None = None
    untaken_spikes: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))

    def __post_init__(self):
        if self.criterion is None:
            self.criterion = np.full(self.strikes.size, P2_ONSET, dtype=object)

    def __repr__(self) -> str:
        # counts and key figures, not the arrays in full (2.6 k characters for the sample's first 0.15 s: session
        # 23's API audit)
        strikes = np.asarray(self.strikes)
        if not strikes.size:
            return f"<StrikeDetection: no strike{'; ' + self.observed if self.observed else ''}>"
        names = {P2_ONSET: "the P2 onset", P1_KINK: "the P1 expansion kink"}
        kinds, counts = np.unique(np.asarray(self.criterion, dtype=str), return_counts=True)
        timed = ", ".join(f"{n} by {names.get(k, k)}" for k, n in zip(kinds, counts))
        period = f", period {self.period_s * 1e3:.4g} ms" if self.period_s else ""
        n_rejected = sum(int(r.get("count", 1)) if isinstance(r, dict) else 1 for r in self.rejected)
        untaken = int(np.size(self.untaken_spikes))
        extra = "".join([f", {count(untaken, 'spike')} left untaken" if untaken else "",
                         f", {count(self.n_outliers_replaced, 'outlier')} replaced"
                         if self.n_outliers_replaced else ""])
        return (f"<StrikeDetection: {count(strikes.size, 'strike')} at samples {strikes.min()}-{strikes.max()} "
                f"({timed}){period}, noise {self.noise_pa / 1e6:.3g} MPa RMS; "
                f"{count(n_rejected, 'candidate')} rejected{extra}>")


#: Lowest sample rate at which the strike rules were audited and found to hold, Hz; ``analyse`` warns
#: below it. The what-if audit (scripts/whatif_audit.py --decimate, README "Analysis", step 6's
#: "Recording rate"), seeds 1-3, 368 points analysed noise-free and with 0.2 MPa, resampled with
#: resample_poly. At 102.4 kHz 4 / 6 points
#: were off by more than 1e-3 in mean impact velocity without a warning (at 204.8 kHz 0 / 1), every one
#: timed within a sample and off by 1.0-1.3e-3, inside the stated ±1-sample timing term. At 51.2 kHz
#: 34 / 43 were, 17 / 23 of them with strikes more than 3 samples off (up to −45 %); since the four
#: low-rate fixes of session 17 (the hinge guard's short half-width, the short floor's 78 µs, the noise
#: estimate's slope term, P1's drop on 6-sample medians) 18 / 22, one of them with a strike 48 samples
#: off (−0.9 %), the others within 1-2 samples and 1.0-2.6e-3; seeds 4 and 5 (242 points) 15 / 15, all
#: within 1-2 samples, 1.0-3.6e-3.
AUDITED_MIN_FS = 102400.0

#: The rate :func:`noise_std` holds the slope term of its estimate at, below it, Hz: the lowest audited.
#: (Scaled to 204.8 kHz instead, the estimate at 102.4 kHz halved on clean channels and the "at the
#: floor" tolerance with it: seed 3 point 32 at 102.4 kHz had 4 of 16 strikes fall back to the P2
#: onset, 10 samples early, +4.2e-3, where all were within a sample.)
NOISE_REFERENCE_FS = AUDITED_MIN_FS


def noise_std(x: np.ndarray, max_samples: int = 1 << 19, fs: float | None = None) -> float:
    """White-noise standard deviation from the median absolute first difference, same unit as x.

    Judged on the first ``max_samples`` samples. Differences across non-finite samples (a gap, or
    a dropout the analysis set to NaN) are left out; if fewer than half of those first
    differences are finite, ``max_samples`` samples spread over the whole channel in blocks are
    used instead (a channel dead or missing over its first seconds).

    A first difference also holds the signal's own slope over a sample, h·|ẋ|, so on a clean channel
    the estimate is the signal's roughness at this rate, and it grows as 1/fs. With ``fs`` below
    :data:`NOISE_REFERENCE_FS` that part is scaled back to what it is at that rate, the lowest at which
    the detector's thresholds were found to hold, and the estimate is never below the white noise read
    from second differences (whose slope term cancels). What-if seed 1 point 89 at 51.2 kHz: P2 read
    0.79 MPa noise-free (0.39 at 102.4 kHz, 0.20 at 204.8, second differences 0.06), so the rebound
    knee's slope jump of 3.4 MPa per sample missed its 6-σ test, and every strike was taken 63 samples
    late (+10.6 %); now 0.40 MPa.
    """
    def mad(k):
        d = np.diff(x[:max_samples], k)
        d = d[np.isfinite(d)]
        if 2 * d.size < min(x.size - k, max_samples - k) and x.size > max_samples:
            block = 4096
            starts = np.linspace(0, x.size - block - k, max(1, max_samples // block)).astype(np.int64)
            d = np.diff(x[starts[:, None] + np.arange(block + k)], k, axis=1).ravel()
            d = d[np.isfinite(d)]
        return float(np.median(np.abs(d - np.median(d))) / 0.6745) if d.size else 0.0

    first = mad(1) / np.sqrt(2.0)
    if fs is None or fs >= NOISE_REFERENCE_FS:
        return first
    return max(mad(2) / np.sqrt(6.0), first * fs / NOISE_REFERENCE_FS)


def remove_outliers(x: np.ndarray, sigma: float, floor: float = 0.0,
                    chunk: int = 1 << 18, overwrite: bool = False) -> tuple[np.ndarray, int]:
    """Replace isolated single-sample outliers by the mean of their two neighbours.

    A sample is an outlier if it departs from the line through its neighbours by
    more than ``max(8·sigma·sqrt(1.5), floor)`` and by more than 4× the
    neighbours' own difference (so steps and steep edges are left alone).
    Processed in cache-sized blocks. With ``overwrite`` the samples are replaced in ``x`` itself
    (no 8-byte-per-sample copy; for arrays the caller owns).

    Returns
    -------
    cleaned : ndarray (a copy if anything changed and not ``overwrite``, else ``x`` itself)
    n_replaced : int
    """
    if x.size < 3:
        return x, 0
    thr = max(8.0 * sigma * np.sqrt(1.5), floor)
    found = []
    # |mid − (left + right)/2| > thr needs a first difference > thr next to mid: screen for those
    # (three passes), then test only the few candidates exactly
    screen = thr * (1.0 - 1e-9)
    for a in range(1, x.size - 1, chunk):
        b = min(a + chunk, x.size - 1)
        jump = np.abs(np.diff(x[a - 1:b + 1])) > screen      # jump[j]: between a−1+j and a+j
        cand = np.flatnonzero(jump[:-1] | jump[1:])
        if not cand.size:
            continue
        k = cand + a
        left, mid, right = x[k - 1], x[k], x[k + 1]
        centre = left + right
        centre *= 0.5
        dev = np.abs(mid - centre)
        bad = (dev > thr) & (dev > 4.0 * np.abs(right - left))
        if bad.any():
            found.append((k[bad], centre[bad]))
    if not found:
        return x, 0
    out = x if overwrite else x.copy()
    idx = np.concatenate([f[0] for f in found])
    out[idx] = np.concatenate([f[1] for f in found])
    return out, int(idx.size)


def _bridge_gaps(x: np.ndarray, finite: np.ndarray) -> np.ndarray:
    """``x`` with its non-finite samples replaced by the straight line between the finite samples
    on either side of each gap (held at the ends); all zeros if none is finite."""
    if not finite.any():
        return np.zeros_like(x)
    good = np.flatnonzero(finite)
    out = x.copy()
    bad = np.flatnonzero(~finite)
    out[bad] = np.interp(bad, good, x[good])
    return out


def _block_mean(x: np.ndarray, q: int) -> np.ndarray:
    n = (x.size // q) * q
    return x[:n].reshape(-1, q).mean(axis=1) if q > 1 else x.copy()


def estimate_period(x: np.ndarray, fs: float, max_seconds: float = 30.0) -> tuple[float | None, float]:
    """Dominant period of ``x`` from its autocorrelation: (period in s or None, peak correlation)."""
    q = max(1, int(round(fs / 2500.0)))
    y = _block_mean(x[: int(max_seconds * fs)], q)
    fd = fs / q
    n = y.size
    if n < 8:  # far shorter than any drill period: nothing to correlate
        return None, 0.0
    y = y - y.mean()
    lag_lo, lag_hi = int(PERIOD_RANGE_S[0] * fd), min(int(PERIOD_RANGE_S[1] * fd), n // 2)
    if lag_hi <= lag_lo + 2 or not np.any(y):
        return None, 0.0
    nfft = 1 << int(np.ceil(np.log2(2 * n)))
    spec = np.fft.rfft(y, nfft)
    ac = np.fft.irfft(spec * np.conj(spec), nfft)[: lag_hi + 2]
    ac = ac / ac[0] * n / (n - np.arange(ac.size))          # unbiased, normalised
    seg = ac[lag_lo:lag_hi + 1]
    is_peak = (seg[1:-1] > seg[:-2]) & (seg[1:-1] >= seg[2:])
    peaks = np.flatnonzero(is_peak) + 1
    if peaks.size == 0:
        return None, 0.0
    best = seg[peaks].max()
    if best < 0.2:
        return None, float(best)
    first = peaks[np.argmax(seg[peaks] >= 0.6 * best)]
    # a pattern that also repeats at half that lag is a strike period with cycles alternating in turn
    # (long and short, strong and weak): see HALF_LAG_MIN_REL
    while True:
        lag = lag_lo + first
        half = peaks[(lag_lo + peaks >= 0.4 * lag) & (lag_lo + peaks <= 0.6 * lag)]
        if not half.size:
            break
        h = half[np.argmax(seg[half])]
        if not (seg[h] >= HALF_LAG_MIN_REL * seg[first] and seg[h] >= 0.2):
            break
        first = h
    # parabolic refinement of the peak lag
    y0, y1, y2 = seg[first - 1], seg[first], seg[first + 1]
    den = y0 - 2 * y1 + y2
    frac = 0.5 * (y0 - y2) / den if den != 0 else 0.0
    return float((lag_lo + first + frac) / fd), float(seg[first])


def _fit_knees(x: np.ndarray, anchors: np.ndarray, left: int, right: int, reach: int | None = None):
    """Least-squares knee of a continuous broken line in x[a - left : a + right] for every anchor.

    Returns (knee offset from the anchor in samples (fractional), standard uncertainty in samples).
    ``reach`` limits the knees tried to within that many samples of the anchor (for an anchor already
    placed to a few samples).
    The design matrix depends only on the knee offset, so all windows are fitted together:
    residual = |y|² − |Qᵀy|² with Q an orthonormal basis of the three columns.
    """
    M = left + right
    rel = np.arange(M) - left
    win = anchors[:, None] + rel[None, :]
    Y = x[win]
    yy = np.einsum("ij,ij->i", Y, Y)
    knees = np.arange(-left + 2, right - 2)
    if reach is not None:
        knees = knees[np.abs(knees) <= reach]
    sse = np.empty((len(anchors), knees.size))
    for j, kn in enumerate(knees):
        X = np.column_stack([np.ones(M), np.minimum(rel - kn, 0.0), np.maximum(rel - kn, 0.0)])
        Q, _ = np.linalg.qr(X)
        proj = Y @ Q
        sse[:, j] = yy - np.einsum("ij,ij->i", proj, proj)
    best = np.argmin(sse, axis=1)
    b = np.clip(best, 1, knees.size - 2)
    r = np.arange(len(anchors))
    s0, s1, s2 = sse[r, b - 1], sse[r, b], sse[r, b + 1]
    curv = s0 - 2 * s1 + s2
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = np.where(curv > 0, 0.5 * (s0 - s2) / curv, 0.0)
    frac = np.clip(frac, -0.5, 0.5)
    # σ_knee² ≈ 2 σ² / (∂²SSE/∂k²), σ² = SSE / (M − 4)
    sigma2 = np.maximum(s1, 0) / max(M - 4, 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        std = np.sqrt(np.where(curv > 0, 2.0 * sigma2 / curv, np.inf))
    # Where the SSE has no curvature at its minimum, or the minimum lies on the window's edge, the
    # quadratic estimate is undefined: take the profile half-width instead, the farthest knee whose
    # SSE is within σ² of the minimum (equal to the quadratic σ where that holds), at least 1 sample.
    bad = ~np.isfinite(std) | (best != b)
    if bad.any():
        smin = sse[r, best][bad]
        near = sse[bad] - smin[:, None] <= np.maximum(smin, 0)[:, None] / max(M - 4, 1)
        dist = np.abs(knees[None, :] - knees[best[bad], None]).astype(float)
        std[bad] = np.maximum(np.max(np.where(near, dist, 0.0), axis=1), 1.0)
    return knees[b] + frac, std


def detect_strikes(p2, fs: float, *, channel: str = "P2", p1=None, overwrite: bool = False,
                   p_out: float | None = None) -> StrikeDetection:
    """Find the strike instants in a rear-chamber pressure record.

    Parameters
    ----------
    p2 : ndarray, shape (n_samples,)
        Rear-chamber gauge pressure, Pa.
    fs : float
        Sample rate, Hz.
    channel : str
        Name used in messages.
    p1 : ndarray, shape (n_samples,), optional
        Front-chamber gauge pressure, Pa (outliers removed). If given, strikes whose rear chamber
        sits at the cavitation floor before the spike are timed from P1's expansion kink
        (:func:`front_chamber_timing`), as :func:`pipeline.analysis.analyse` does; without it the
        detection is P2 only, the paper's rule, and those strikes are late by the void's collapse
        (92-95 samples, 0.45 ms, on the bundled sample: several % in impact velocity); a
        :class:`~pipeline.errors.DrillprocWarning` then says how many there are.
    overwrite : bool
        Replace P2's outliers in ``p2`` itself (an array the caller owns) instead of a copy.
    p_out : float, optional
        Return pressure, Pa gauge. If given, a flat P2 before a spike counts as the cavitation floor
        only while it lies nearer the floor than the return pressure (:data:`P2_FLOOR_TOLERANCE`),
        as :func:`pipeline.analysis.analyse` judges it.

    Returns
    -------
    StrikeDetection
        Possibly with zero strikes; ``observed`` then says what the signal looked like.
    """
    x = np.asarray(p2, dtype=np.float64)
    finite = np.isfinite(x)
    # the swing and the noise from the finite samples: the gaps' fill (a constant) would narrow both
    # (P2 missing over half the recording: noise 0.07 instead of 0.2 MPa, the cavitation floor's
    # flatness test failed and every strike fell back to the late P2 onset, impact velocity -5.9 %)
    step = max(1, x.size // 2_000_000)
    sub = x[::step]
    lo_pct, hi_pct = np.percentile(sub[np.isfinite(sub)], [5, 95]) if finite.any() else (0.0, 0.0)
    swing = float(hi_pct - lo_pct)
    sigma = noise_std(x, fs=fs)
    if not finite.all():     # gaps: bridged by a straight line; the cycles there are rejected later
        # (filled with the median level, a gap in the low state just after a rebound spike was a
        # plateau above it, more prominent than the spike: a false strike at the gap's start, the true
        # one lost and the cycle between them accepted, -34 % on a constructed recording; a line
        # between the gap's edges has no peak, and a spike inside a gap is a missed strike, whose
        # double cycle the period limits reject)
        x = _bridge_gaps(x, finite)
    x, n_out = remove_outliers(x, sigma, floor=0.02 * swing, overwrite=overwrite or x is not p2)
    period, corr = estimate_period(x, fs)
    observed = (f"{channel} ranges {np.min(x) / 1e6:.3g} to {np.max(x) / 1e6:.3g} MPa (5-95 % swing "
                f"{swing / 1e6:.3g} MPa, noise {sigma / 1e6:.2g} MPa RMS) over {x.size / fs:.3g} s")
    empty = StrikeDetection(np.zeros(0, np.int64), np.zeros(0), np.zeros(0), np.zeros(0, np.int64),
                            np.zeros(0), period, sigma, n_out, observed=observed)
    if period is None:
        longest = min(PERIOD_RANGE_S[1], 0.5 * x.size / fs)      # a period shows only twice over
        if longest < PERIOD_RANGE_S[0]:
            # 500 samples at 204.8 kHz read "no periodic pattern between 2.5 ms and 1.22 ms" (session 22)
            empty.observed += (f"; the {x.size / fs * 1e3:.3g} ms recorded are shorter than twice the shortest "
                               f"period searched ({2 * PERIOD_RANGE_S[0] * 1e3:g} ms), so no period can show "
                               "twice — too short: analyse at least three cycles (0.1 s at 40 Hz)")
            return empty
        if np.ptp(x) <= FLAT_CHANNEL_PA:
            # a constant P2 read "too short to show a period twice" over 0.19 s (session 22)
            empty.observed += (f"; {channel} is flat (it holds one value throughout): a dead or disconnected "
                               "sensor, or a wrong mapping")
            return empty
        empty.observed += (f"; no periodic pattern between {PERIOD_RANGE_S[0] * 1e3:g} ms and "
                           f"{longest * 1e3:.3g} ms (autocorrelation peak {corr:.2f})")
        if longest < PERIOD_RANGE_S[1]:
            empty.observed += (" — too short to show a period twice: analyse at least three cycles "
                               "(0.1 s at 40 Hz)")
        return empty
    empty.observed += f"; period {period * 1e3:.3g} ms"
    # --- candidates on the block-averaged signal -------------------------------------------------
    q = max(1, int(fs // 25000))
    y = _block_mean(x, q)
    fd = fs / q
    sig_y = sigma / np.sqrt(q)
    wl = max(2, int(round(0.06 * period * fd)))
    wr = max(4, int(round(0.2 * period * fd)))
    # lowest level within wl before / wr after each sample (inclusive)
    wl += wl % 2
    wr += wr % 2
    left_min = _shifted_min(y, wl, before=True)
    right_min = _shifted_min(y, wr, before=False)
    wm = max(1, int(round(0.005 * period * fd)))
    local_max = y >= ndimage.maximum_filter1d(y, size=2 * wm + 1, mode="nearest")
    prominence = y - np.maximum(left_min, right_min)
    mid_level = lo_pct + 0.5 * swing
    prom_thr = max(0.08 * swing, 6.0 * sig_y)
    thresholds = {"period_s": period, "swing_pa": swing, "noise_pa": sigma,
                  "prominence_threshold_pa": prom_thr, "base_level_max_pa": mid_level,
                  "window_before_s": wl / fd, "window_after_s": wr / fd}
    local_max[:wm] = False            # a maximum at the very edge is the edge, not a peak
    local_max[-wm:] = False
    cand = np.flatnonzero(local_max & (prominence >= prom_thr))
    # after a rebound spike P2 stays low (return stroke): the median level over the next 0.2·T0 must
    # be in the lower half too (a braking-phase peak may dip to the floor but mostly stays high)
    # "Lower half" for that median: below the split between P2's two states (vented and on supply,
    # :func:`two_level_split`) where that lies below the middle of the 5-95 % range, which tall spikes
    # lift: with braking peaks of 48 MPa on a 16 MPa supply (a late spool switch: P_out 2.6 MPa,
    # delta 0.056 mm) the middle was 16.6 MPa, above the supply itself, the braking peak passed and,
    # more prominent than the rebound spike, was taken for every strike (impact velocity -62 %).
    # (over two periods and SPLIT_MIN_S at least: the split needs both states of whole cycles, and in a
    # shorter window the period found may be the spacing of the bumps after a strike)
    split = two_level_split(y) if y.size >= max(2.0 * period, SPLIT_MIN_S) * fd else math.inf
    after_median = _window_medians(y, cand + wm, cand + wr + 1)
    base_ok = ((left_min[cand] <= mid_level) & (right_min[cand] <= mid_level)
               & (after_median <= min(mid_level, split)))
    thresholds["after_level_max_pa"] = float(min(mid_level, split))
    rejected = []
    # a rebound spike with the rear chamber on supply (see REBOUND_SLOPE_RATIO): high before, low after
    rebound = {}                 # candidate (block-averaged sample) -> (knee, its σ), full-rate samples
    if p1 is not None:
        p1_arr = np.asarray(p1, dtype=np.float64)
        # P2 off its low state all through the window before the spike, above REBOUND_BASE_FRACTION of
        # the way from the 5th percentile to the split: on supply at the strike (x_4 = 16 mm: 10.8-11.4
        # MPa at the strike, split 10.1 MPa; its spike passes the base test but lost to the 12 MPa spike
        # from the floor 2.9 ms later on 2 of 17 strikes, 205 samples late). A normal drill's rebound
        # spike rises from the floor and is never looked at here.
        high_base = lo_pct + REBOUND_BASE_FRACTION * (min(mid_level, split) - lo_pct)
        thresholds["rebound_base_min_pa"] = float(high_base)
        # P2 back in its low state within 0.2·T0 after it (right_min), but not necessarily low on
        # median: with the spool closing the rear chamber's supply as the piston rebounds (spool at
        # 0.92 of its stroke at the strike, x_4 7.3 mm, delta 0.062 mm: what-if seed 2, point 27) the
        # rebounding piston compresses it into a braking hump of ~35 MPa 3.4 ms after the strike, P2's
        # median over 0.2·T0 after the spike is 17.7 MPa, above the split, and that hump, rising from
        # the trough after the spike, was taken instead: every strike 133 samples late, no warning.
        # The knee test (P2's slope jump at the strike sample, P1 dropping with it) decides; a braking
        # peak rises without a knee and P1 does not fall at it. (This also covers a window after the
        # spike cut by the recording's end, whose median is of the spike's tail and the braking peak
        # after it: late switch, x_4 17.5 mm, the last strike 3.5 ms before the end, the braking peak
        # 1.7 ms later taken, 96 samples late, impact velocity +0.38 %, no warning.)
        high_left = (left_min[cand] > high_base) & (right_min[cand] <= mid_level)
        # a base between P2's two states (above its low state by the prominence threshold, below the
        # rebound base level) lies on the venting fall: tried for a V knee (REBOUND_V_BASE_NOTE), and
        # for the rise out of the supply only where P2 stays off its floor before the knee and P1 empties
        # at it, the low base being a trough of the supply's ringing earlier (REBOUND_RINGING_BASE_NOTE)
        low_after = right_min[cand] <= mid_level
        low_state = lo_pct + prom_thr
        part_vented = (left_min[cand] > low_state) & (left_min[cand] <= high_base) & low_after
        # a base in P2's low state: the same rise, or a V whose knee lies off the floor after a fall out of
        # the noise (REBOUND_RINGING_BASE_NOTE; a rebound from the floor has the floor before its knee),
        # tried where P2 stays out of its low state over the REBOUND_RINGING_RISE_S before the peak ...
        knee_min = lo_pct + 0.5 * prom_thr          # out of its low state (a cost filter)
        rise_blocks = max(2, int(round(REBOUND_RINGING_RISE_S * fd)))
        rise_blocks += rise_blocks % 2             # even, as the minimum filter of the audited version
                                                   # needed (14 blocks at 25.6 kHz); kept, so the rows stay
        windows = np.lib.stride_tricks.sliding_window_view(y, rise_blocks + 1)        # y[c − rise_blocks … c]
        on_top = np.zeros(cand.size, dtype=bool)
        inside = cand >= rise_blocks
        on_top[inside] = windows[cand[inside] - rise_blocks].min(axis=1) > knee_min
        on_top[~inside] = [y[:c + 1].min() > knee_min for c in cand[~inside]]        # cut by the start
        # ... or fall into the lowest level of the REBOUND_RISE_MAX_S before their peak (a V from the low state)
        low_base = (left_min[cand] <= low_state) & low_after
        v_shape = np.zeros(cand.size, dtype=bool)
        reach, fall = int(round(REBOUND_RISE_MAX_S * fd)), max(1, int(round(REBOUND_V_FALL_S * fd)))
        look = np.flatnonzero(low_base & ~on_top & (cand >= reach + fall))
        if look.size:
            win = np.lib.stride_tricks.sliding_window_view(y, reach + 1)[cand[look] - reach]
            bottom = cand[look] - reach + np.argmin(win, axis=1)
            v_shape[look] = (bottom >= fall) & (y[np.maximum(bottom - fall, 0)] - y[bottom] >= 0.5 * prom_thr)
        ringing_base = low_base & (on_top | v_shape)
        tried = high_left | part_vented | ringing_base
        sigma1 = noise_std(p1_arr, fs=fs) if tried.any() else 0.0
        # the front chamber's floor, which a rebound empties it to at once (REBOUND_RINGING_BASE_NOTE)
        # (fmin skips NaN gaps without a masked copy of the channel: 0.07 s on a 60 s recording)
        p1_low = float(np.fmin.reduce(p1_arr)) if (tried & ~high_left).any() and p1_arr.size else math.nan
        p1_floor = p1_low + 6.0 * sigma1 if math.isfinite(p1_low) else -math.inf
        # ... and leaves the rear chamber's floor (a V knee from the low state must lie above it)
        v_floor = min(CAVITATION_PA, lo_pct) + 3.0 * sigma + REBOUND_V_FLOOR_MARGIN_PA
        for i in np.flatnonzero(tried):
            c = int(cand[i])
            found = _rebound_knee(x, p1_arr, c * q + q // 2, q, fs, sigma, sigma1,
                                  rise_level=None if high_left[i] else (v_floor, p1_floor),
                                  v_level=v_floor if ringing_base[i] else -math.inf)
            if found is not None:
                rebound[c] = found
        # a spike that failed, in a half period holding no rebound knee, where the recording's other
        # periods hold them: its jump ratio judged again less the noise's share (REBOUND_RETRY_NOISE_SIGMA)
        knees_found = np.array(sorted({int(round(v[0])) for v in rebound.values()}), dtype=np.int64)
        n_retried = 0
        if knees_found.size >= max(CUT_WINDOW_MIN_STRIKES, 0.5 * x.size / (period * fs)):
            half_full = 0.5 * period * fs
            for i in np.flatnonzero(tried):
                c = int(cand[i])
                if c in rebound or np.any(np.abs(knees_found - (c * q + q // 2)) <= half_full):
                    continue
                found = _rebound_knee(x, p1_arr, c * q + q // 2, q, fs, sigma, sigma1,
                                      rise_level=None if high_left[i] else (v_floor, p1_floor),
                                      v_level=v_floor if ringing_base[i] else -math.inf,
                                      earlier_noise=REBOUND_RETRY_NOISE_SIGMA)
                if found is not None:
                    rebound[c] = found
                    n_retried += 1
        thresholds["rebound_on_supply_spikes"] = len(rebound)
        thresholds["rebound_knees_on_retry"] = n_retried
    is_rebound = np.isin(cand, np.fromiter(rebound, dtype=np.int64, count=len(rebound)))
    if rebound:
        # where rebounds on supply were found, a spike rising from P2's low state (its base before it
        # below the rebound base level) needs P2 low after it too, below that level, not only below the
        # split: after a rebound from the floor the rear chamber stays vented. With a ringing supply the
        # split can lie above the supply itself (point 89: 17.4 MPa against ~16), and the crests of the
        # refill's ringing from the floor 6-13 ms after a strike (P2's median 15-17 MPa after them)
        # passed; with no strike after them (the recording's end) one was taken for a strike 0.52·T0
        # after the last one (impact velocity -5.4 %, no warning). A spike from a high base keeps the
        # base test of step 3 (point 45, 0.2 MPa noise: two rebounds whose knee test failed have P2's
        # median 7.3 MPa after them, above the 6.8 MPa level, and are timed at their P2 onset).
        base_ok &= (left_min[cand] > high_base) | (after_median <= high_base)
    n_high_base = int(np.count_nonzero(~base_ok & ~is_rebound))
    # rebounds tried although P2's median after them is high (a braking hump follows: see high_left)
    braked = {int(c) for c, med in zip(cand, after_median) if int(c) in rebound and med > min(mid_level, split)}
    cand = cand[base_ok | is_rebound]
    # one strike per period: greedy by prominence, 0.5·T0 apart (a rebound spike on supply first: the
    # spikes after it, when the spool vents the rear chamber, can be as prominent)
    sep = 0.5 * period * fd

    def one_per_period(c_):
        """The candidates ``c_`` kept, and the count of those within 0.5·T0 of a stronger one."""
        order = c_[np.argsort(-prominence[c_], kind="stable")]
        if rebound:
            order = order[np.argsort(~np.isin(order, list(rebound)), kind="stable")]
        keep, n_c = [], 0
        occupied = np.zeros(y.size, dtype=bool)
        half = int(sep)
        for c in order:           # candidates: a few per cycle
            if occupied[c]:
                n_c += 1
                continue
            keep.append(c)
            occupied[max(0, c - half):c + half + 1] = True
        return np.sort(np.array(keep, dtype=np.int64)), n_c

    # A spike within 0.2·T0 of the recording's end had its "P2 low after it" judged on the part of the
    # window the recording holds (CUT_WINDOW_MIN_STRIKES); one not rising from a base as low as the
    # recording's other strikes' (within the prominence threshold) is not taken
    # (CUT_WINDOW_REBOUND_NOTE: where those strikes are rebounds on supply, one that is not is not taken)
    cut = (cand + wr + 1 > y.size) & ~np.isin(cand, list(rebound))
    n_cut = n_cut_knee = 0
    if cut.any() and (~cut).any():
        whole, _ = one_per_period(cand[~cut])
        n_rebound = int(np.count_nonzero(np.isin(whole, list(rebound))))
        whole = whole[~np.isin(whole, list(rebound))]
        if whole.size >= CUT_WINDOW_MIN_STRIKES:
            base_max = float(np.max(left_min[whole])) + prom_thr
            thresholds["cut_window_base_max_pa"] = base_max
            drop = cut & (left_min[cand] > base_max)
            n_cut = int(np.count_nonzero(drop))
            cand = cand[~drop]
        elif n_rebound >= CUT_WINDOW_MIN_STRIKES and n_rebound > whole.size:
            n_cut_knee = int(np.count_nonzero(cut))
            cand = cand[~cut]
    taken, n_close = one_per_period(cand) if cand.size else (np.zeros(0, dtype=np.int64), 0)
    # The spikes that such a rebound left out (within half a period after it, as strong
    # as a strike's): its braking hump, or a second strike (a double-striking drill, what-if seed 3 point
    # 118: strikes of 9.1 and 4.0 m/s 11 ms apart, the weak one's spike left out). Reported, full-rate
    # peak samples, for the analysis to judge against the reconstructed piston (untaken_spikes). A spike
    # that passed the rebound knee test itself counts too: on a double-striking drill with the rear
    # chamber on supply at both strikes (what-if seed 1 point 18: 11.8 and 4.7-5.9 m/s in turn) the weak
    # strike's spike rises from a knee like the strong one's (with the knee searched 1 ms before the
    # peak), and left out here its strike went unsplit and unwarned: 2 of 13 cycles split, now 12.
    untaken = []
    if braked and taken.size:
        ref_prom = float(np.median(prominence[taken]))
        for r in sorted(braked & set(int(c) for c in taken)):
            after = cand[(cand > r) & (cand <= r + int(sep)) & ~np.isin(cand, taken)]
            untaken += [int(c) * q + q // 2 for c in after if prominence[c] >= 0.25 * ref_prom]
    # A spike within half a period of the recording's start may have lost to a stronger one before
    # the first sample: the rebound spike of a strike just before the start (or its cut remains, which
    # fail the base test) is followed by weaker bumps 2-4 ms later, and one of those was taken for a
    # strike (bundled sample: windows starting 0.6-2 ms after a strike, 15 of 236 start points, a first
    # cycle 21.4-22.3 ms long against 23.6 ms). Such a spike is confirmed if the recording shows the
    # sequence a strike needs before it: the rear chamber held in the upper half of its swing (the
    # drive stroke) for 0.03·T0, then its fall to the spike's base, all after the first sample. One
    # that is not (a recording starting in the floor before the strike, or after it) stays only if P1's
    # kink times it at the recording's kink-to-onset delay (below); otherwise it is dropped.
    unconfirmed = np.zeros(taken.size, dtype=bool)
    if taken.size:
        hold = max(2, wl // 2)
        for j in np.flatnonzero(taken < int(sep)):
            c = int(taken[j])
            a = max(0, c - wl)
            base = a + int(np.argmin(y[a:c + 1]))
            high = np.concatenate([[0], (y[:base] > mid_level).astype(np.int8), [0]])
            edges = np.flatnonzero(np.diff(high))
            unconfirmed[j] = not (edges[1::2] - edges[::2] >= hold).any()
    n_weak = 0
    if taken.size:
        ref = np.median(prominence[taken])
        strong = prominence[taken] >= 0.25 * ref
        n_weak = int(np.count_nonzero(~strong))
        taken = taken[strong]
        unconfirmed = unconfirmed[strong]
    if n_high_base:
        rejected.append({"reason": "peak with P2 high before or after it (braking-phase peak, not a rebound "
                                   "spike)", "count": n_high_base})
    if n_close:
        rejected.append({"reason": "weaker spike within half a period of a stronger one", "count": n_close})
    if n_cut:
        rejected.append({"reason": "spike within 0.2 periods of the end of the recording (P2 after it cut off) "
                                   "rising from a base higher than the other strikes' spikes", "count": n_cut})
    if n_cut_knee:
        rejected.append({"reason": "spike within 0.2 periods of the end of the recording (P2 after it cut off) "
                                   "without the rebound knee of the other strikes (rear chamber on supply)",
                         "count": n_cut_knee})
    if n_weak:
        rejected.append({"reason": "spike weaker than 25 % of the median strike spike", "count": n_weak})
    if taken.size == 0:
        empty.rejected = rejected
        empty.thresholds = thresholds
        best = float(prominence[local_max].max()) if local_max.any() else 0.0
        empty.observed += (f"; no spike with a prominence of at least {prom_thr / 1e6:.3g} MPa rising from "
                           f"and returning to the lower half of the swing (largest local prominence "
                           f"{best / 1e6:.3g} MPa)")
        return empty
    # --- onset on the full-rate signal -------------------------------------------------------------
    peak_full = taken * q + q // 2
    half_w = q
    # refine the peak and the preceding minimum on a lightly smoothed full-rate copy
    sm_w = max(1, int(round(2e-5 * fs)))
    back = int(round(0.06 * period * fs))
    xs = _LocalSmooth(x, 2 * sm_w + 1)
    pk = np.empty(taken.size, dtype=np.int64)
    floor = np.empty(taken.size)
    r10 = np.empty(taken.size, dtype=np.int64)
    r40 = np.empty(taken.size, dtype=np.int64)
    # windows around each strike, smoothed together where they lie inside the record (the same
    # values as one window at a time, which is done for the few cut by the record's ends)
    sm_size = 2 * sm_w + 1
    a1 = peak_full - 2 * half_w
    win1 = _smoothed_windows(x, a1, 4 * half_w + 1, sm_size)
    a2 = np.zeros_like(peak_full)
    win2 = None
    for i, p in enumerate(peak_full):
        if win1[0][i]:
            continue
        a, b = max(0, p - 2 * half_w), min(x.size, p + 2 * half_w + 1)
        pk[i] = a + int(np.argmax(xs.window(a, b)))
    inner = win1[0]
    pk[inner] = a1[inner] + np.argmax(win1[1], axis=1)
    a2 = pk - back
    win2 = _smoothed_windows(x, a2, back + 1, sm_size)
    ok2, W = win2
    if ok2.any():
        fl = W.min(axis=1)
        hgt = W[:, -1] - fl
        floor[ok2] = fl
        e10, e40 = _edge_marks(W, fl, hgt)
        r10[ok2], r40[ok2] = a2[ok2] + e10, a2[ok2] + e40
    for i in np.flatnonzero(~ok2):
        a = max(0, pk[i] - back)
        w = xs.window(a, pk[i] + 1)
        floor[i] = w.min()
        e10, e40 = _edge_marks(w[None, :], np.array([floor[i]]), np.array([w[-1] - floor[i]]))
        r10[i], r40[i] = a + e10[0], a + e40[0]
    # rough knee by extrapolating the 10 %-40 % edge down to the floor, then the broken-line fit
    span = np.maximum(r40 - r10, 1)
    rough = r10 - np.rint(span / 3.0).astype(np.int64)
    rise = int(np.clip(np.median(r40 - rough), 3, back))
    left, right = 3 * rise + 8, rise + 1
    dip = rough
    ok = (dip - left >= 0) & (dip + right <= x.size) & (r40 > r10)
    n_edge = int(np.count_nonzero(~ok))
    if n_edge:
        rejected.append({"reason": "spike too close to the start or end of the recording (or without a "
                                   "clear rising edge) to fit its onset", "count": n_edge})
    knee, std = _fit_knees(x, dip[ok], left, right)
    onset = dip[ok] + knee
    criterion = np.full(onset.size, P2_ONSET, dtype=object)
    unconfirmed = unconfirmed[ok]
    rb = np.isin(taken[ok], list(rebound)) if rebound else np.zeros(onset.size, dtype=bool)
    if rb.any():                 # timed at their knee; not from the rear chamber's floor
        onset[rb], std[rb] = np.array([rebound[int(c)] for c in taken[ok][rb]]).T
    if p1 is not None and onset.size:
        onset_p2 = onset
        onset, std = onset.copy(), std.copy()
        rest = ~rb                   # the rebounds on supply keep their knee; the others go through step 6
        fct = front_chamber_timing(x, np.asarray(p1, dtype=np.float64), onset[rest], std[rest],
                                   fs, period, sigma, swing, peaks=pk[ok][rest], p_out=p_out)
        onset[rest], std[rest], criterion[rest] = fct[:3]
        info = fct[3]
        # a strike timed from P1's kink on the rear chamber's floor, in a recording whose strikes are
        # mostly rebound knees (the spool at the same point of its stroke at every strike): a rebound
        # whose knee test failed, the refill from the floor after it taken instead (REBOUND_RETRY_NOISE_SIGMA;
        # analyse warns)
        if np.count_nonzero(rb) >= max(CUT_WINDOW_MIN_STRIKES, 0.5 * onset.size):
            thresholds["rebound_knee_strikes"] = int(np.count_nonzero(rb))
            thresholds["p1_kink_beside_rebound_knees"] = int(np.count_nonzero(~rb & (criterion == P1_KINK)))
        untimed = np.zeros(onset.size, dtype=bool)
        if "untimed" in info:
            untimed[rest] = info.pop("untimed")
        band = info.get("p1_kink_delay_band_s")
        if unconfirmed.any() and band is not None:
            # a spike near the start without its drive stroke: a strike if P1's kink precedes the P2
            # onset by the recording's usual delay (a bump's "kink" is a wrong trough, 1-2 ms earlier)
            delay = onset_p2 - onset
            unconfirmed &= ~((criterion == P1_KINK)
                             & (np.abs(delay - info["p1_kink_delay_s"] * fs) <= band * fs))
        if untimed.any():
            rejected.append({"reason": "rear chamber at the cavitation floor from the start of the recording: "
                                       "the strike cannot be timed from P1's kink (it may precede the "
                                       "recording), and the late P2 onset is no strike time",
                             "count": int(np.count_nonzero(untimed))})
            keep = ~untimed
            onset, std, criterion, unconfirmed = onset[keep], std[keep], criterion[keep], unconfirmed[keep]
            ok[np.flatnonzero(ok)[untimed]] = False
        thresholds.update(info)
    elif onset.size:
        _warn_floor_without_p1(x, onset[~rb], fs, period, sigma, swing, channel, p_out)
    if unconfirmed.any():
        rejected.append({"reason": "spike within half a period from the start of the recording, with neither the "
                                   "rear chamber's drive-stroke high level before it nor a P1 kink at the "
                                   "recording's kink-to-onset delay: it may be a bump after a strike that "
                                   "precedes the recording", "count": int(np.count_nonzero(unconfirmed))})
        keep = ~unconfirmed
        onset, std, criterion = onset[keep], std[keep], criterion[keep]
        ok[np.flatnonzero(ok)[unconfirmed]] = False
    # a P2 knee is the strike sample itself; a P1 kink lies between the last sample before the
    # velocity jump and the first after it, and the strike sample is the first one after it
    strikes = np.where(criterion == P1_KINK, np.ceil(onset - 1e-9), np.rint(onset)).astype(np.int64)
    order = np.argsort(strikes, kind="stable")
    return StrikeDetection(strikes=strikes[order], onset_fraction=(onset - strikes)[order],
                           timing_std_samples=std[order], peaks=pk[ok][order],
                           prominence_pa=(xs.at(pk) - floor)[ok][order], period_s=period, noise_pa=sigma,
                           n_outliers_replaced=n_out, rejected=rejected, thresholds=thresholds,
                           observed=observed, cleaned=x, criterion=criterion[order],
                           untaken_spikes=np.array(sorted(untaken), dtype=np.int64))


def _rebound_knee(p2: np.ndarray, p1: np.ndarray, peak: int, q: int, fs: float, sigma2: float,
                  sigma1: float, *, rise_level: tuple[float, float] | None = None,
                  v_level: float = -math.inf, earlier_noise: float = 0.0) -> tuple[float, float] | None:
    """Knee of a rebound rise of P2 from the rear chamber's supply level, or None (see REBOUND_SLOPE_RATIO).

    ``peak`` is the spike candidate's full-rate sample (refined to the maximum within ±2·``q``). The
    knee is the largest jump of P2's least-squares slope (windows of REBOUND_SLOPE_WINDOW_S) within
    REBOUND_RISE_MAX_S before the peak; it counts if the slope after it is REBOUND_SLOPE_RATIO times
    the steepest one over REBOUND_PRE_S before it or its jump REBOUND_SLOPE_RATIO times any jump there
    (REBOUND_JUMP_NOTE), its jump exceeds 6 σ of its noise, and P1 falls at
    it (median over a window before against one from half a window after); or, a V knee, if P2 falls
    into it, its slope jump is REBOUND_SLOPE_RATIO times any over REBOUND_PRE_S before it and P1's
    slope jumps down into a fall there. ``rise_level`` = (P2 level, P1 floor), Pa: the rise out of the
    supply counts only where P2 over the slope window before the knee stays at or above that level and
    P1 falls to that floor within two slope windows after it (a base below the rebound base level:
    REBOUND_V_BASE_NOTE, REBOUND_RINGING_BASE_NOTE); ``v_level``, Pa: if finite, the V knee counts only
    where P2 at the knee (the median of its 3 samples) is at least this and its fall into the knee
    exceeds 6 noise σ of its slope (a base in P2's low state: REBOUND_RINGING_BASE_NOTE).
    ``earlier_noise``: the largest slope jump before the knee is taken less this many noise σ of the
    jump statistic in the jump ratio (the retry of REBOUND_RETRY_NOISE_SIGMA; 0 the first time).
    Returns the knee of a broken line fitted about it and its σ, samples.
    """
    n = min(p1.size, p2.size)
    w = max(3, int(round(REBOUND_SLOPE_WINDOW_S * fs)))
    rise = int(round(REBOUND_RISE_MAX_S * fs))
    pre = max(2 * w, int(round(REBOUND_PRE_S * fs)))
    a_pk, b_pk = max(0, peak - 2 * q), min(n, peak + 2 * q + 1)
    if b_pk <= a_pk:
        return None
    peak = a_pk + int(np.argmax(p2[a_pk:b_pk]))
    a = peak - rise - pre - w
    if a < 0 or peak + 2 * w + 1 > n:
        return None
    seg = p2[a:peak + 2 * w + 1]
    t = np.arange(w) - 0.5 * (w - 1)
    slopes = np.correlate(seg, t / np.dot(t, t), mode="valid")     # slopes[j]: slope of seg[j : j+w]
    if not np.isfinite(slopes).all():
        return None
    knees = np.arange(pre + w, pre + w + rise - w + 1)            # knee offsets in seg: peak − rise … peak − w
    if not knees.size:       # a rise shorter than the slope window (a rate far below the audited: 1 kHz crashed)
        return None
    jump = slopes[knees] - slopes[knees - w]
    j = int(knees[np.argmax(jump)])
    after = float(slopes[j])
    ringing = float(np.max(np.abs(slopes[j - pre:j - w + 1])))
    jump_noise = sigma2 * math.sqrt(24.0 / (w * (w * w - 1.0)))
    k = a + j
    jump_k = after - float(slopes[j - w])
    # P1's drop is judged on medians of at least 6 samples (w itself from 102.4 kHz up): with w = 3 at
    # 51.2 kHz and 0.2 MPa of noise the 6-σ test of a 3-sample median asked for 1.27 MPa, and a rebound
    # emptying the front chamber by 0.85-1.1 MPa over 3 samples failed it (what-if seed 1 point 1, spool
    # at 0.87: every strike fell back to the P2 onset fit, 8 samples late, +1.5 %, no warning; seed 2
    # point 40 and seed 3 point 108 alike); over 6 samples P1 has reached its floor
    wd = max(w, 6)
    if not (jump_k >= 6.0 * jump_noise and k - wd >= 0 and k + w // 2 + wd <= n
            and np.isfinite(p1[k - wd:k + w // 2 + wd]).all()):
        return None
    # a rise out of the ringing supply, P1 dropping at once: P2's slope after the knee, or its jump
    # there, REBOUND_SLOPE_RATIO times any over the REBOUND_PRE_S before (REBOUND_JUMP_NOTE)
    def p1_drops(m):
        """P1's drop at the knee on m-sample medians, at least its 6-σ noise and REBOUND_P1_DROP_MIN_PA."""
        drop = float(np.median(p1[k - m:k]) - np.median(p1[k + w // 2:k + w // 2 + m]))
        return drop >= max(6.0 * 1.2533 * sigma1 * math.sqrt(2.0 / m), REBOUND_P1_DROP_MIN_PA)

    # or on REBOUND_P1_MEDIAN_SAMPLES-sample medians, where P1 is level on both sides (a low return's
    # ~1 MPa step onto the floor); the short ones keep a drop from a moving P1 (a cusp, spool mid-travel)
    wl = max(w, REBOUND_P1_MEDIAN_SAMPLES)
    dropped = p1_drops(wd) or (wl > wd and k - wl >= 0 and k + w // 2 + wl <= n
                               and bool(np.isfinite(p1[k - wl:k + w // 2 + wl]).all()) and p1_drops(wl))
    earlier = slopes[j - pre + w:j + 1 - w] - slopes[j - pre:j + 1 - 2 * w]       # jumps pre … w before k
    sharp = jump_k >= REBOUND_SLOPE_RATIO * max(float(np.max(np.abs(earlier))) - earlier_noise * jump_noise, 0.0)
    level = float(np.median(p2[k - 1:k + 2])) if math.isfinite(v_level) else math.inf   # P2 at the knee
    on_supply = ((rise_level is None or (float(np.min(p2[k - w:k])) >= rise_level[0]
                                         and float(np.min(p1[k:k + 2 * w])) <= rise_level[1]))
                 and (after >= REBOUND_SLOPE_RATIO * ringing or sharp)
                 and dropped)
    if not on_supply:
        if level < v_level:
            return None
        # from P2's low state (a finite v_level) the fall into the V must stand out of the noise: P2 resting
        # on its floor has a slope of either sign before a refill rise (REBOUND_RINGING_BASE_NOTE)
        fall_max = (-6.0 * sigma2 * math.sqrt(12.0 / (w * (w * w - 1.0))) if math.isfinite(v_level)
                    else 0.0)
        # or a V: P2 falling into the knee (the spool mid-travel, venting the rear chamber), its slope
        # jump REBOUND_SLOPE_RATIO times any over the REBOUND_PRE_S before, and P1's slope jumping
        # down into a fall at the same sample (a cusp: see the V-knee note by the REBOUND_* constants)
        s1 = np.correlate(p1[k - w:k + w], t / np.dot(t, t), mode="valid")       # P1 slopes before / after k
        v_knee = (float(slopes[j - w]) < fall_max and sharp and float(s1[-1]) < 0.0
                  and float(s1[-1] - s1[0]) <= -6.0 * sigma1 * math.sqrt(24.0 / (w * (w * w - 1.0))))
        if not v_knee:
            return None
    knee, std = _fit_knees(p2, np.array([k]), 2 * w, 2 * w, reach=w)
    return float(k + knee[0]), float(std[0])


def _edge_marks(W: np.ndarray, fl: np.ndarray, hgt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rising edge of each spike window ``W`` (rows ending at the peak): offsets of the first sample
    after the last one below 10 % of the height ``hgt`` over the floor ``fl``, and of the first sample
    from there on at 40 % of it or above (0 where nothing lies below 10 %).

    The 40 % mark is taken on the rise that leaves 10 %, not walking back from the peak: a rebound
    spike that runs on into a braking peak (late switch, δ = 0.051 mm: a rise to 30 MPa, a dip to
    22.5 MPa and the peak of 40 MPa 1.2 ms after the strike) dips below 40 % of the whole height, and
    the last sample below it lay 0.48 ms after the strike: the extrapolated knee came out 35 samples
    early (impact velocity +0.30 %). On a spike that rises at once both rules agree.
    """
    n = W.shape[1]
    below = W < (fl + 0.1 * hgt)[:, None]
    e10 = np.where(below.any(axis=1), n - np.argmax(below[:, ::-1], axis=1), 0)
    above = (W >= (fl + 0.4 * hgt)[:, None]) & (np.arange(n)[None, :] >= e10[:, None])
    e40 = np.where(above.any(axis=1), np.argmax(above, axis=1), 0)
    return e10, e40


def slope_jumps(y: np.ndarray, w: int) -> np.ndarray:
    """Change of the least-squares slope across each sample: slope(y[k : k+w]) − slope(y[k−w : k]).

    Returns an array ``d`` with ``d[j]`` for the knee ``k = j + w`` (``len(y) − 2w + 1`` values), in
    units of y per sample. A kink of the signal at sample k (a jump of its derivative) gives
    the full jump there; a smooth curvature c gives only ≈ c·w.
    """
    t = np.arange(w) - 0.5 * (w - 1)
    slopes = np.correlate(y, t / np.dot(t, t), mode="valid")      # slopes[j]: slope of y[j : j+w]
    return slopes[w:] - slopes[:-w] if slopes.size > w else np.zeros(0)


@functools.lru_cache(maxsize=16)
def _hinge_filter(L: int) -> np.ndarray:
    """Weights h with h·y[k−L : k+L+1] = least-squares coefficient d of y ≈ a + b·t + c·t² + d·max(t, 0).

    t = −L … L samples around a knee k. ``d`` is the slope jump at k (y per sample) with the local
    curvature fitted alongside, so that smooth ringing (a parabola over 2L+1 samples) gives d ≈ 0
    whatever the window, while a kink gives its full jump.
    """
    t = np.arange(-L, L + 1, dtype=float)
    X = np.column_stack([np.ones_like(t), t, t * t, np.maximum(t, 0.0)])
    h = np.linalg.pinv(X)[3]
    h.setflags(write=False)                      # cached: shared by every call
    return h


def hinge_jumps(y: np.ndarray, L: int) -> np.ndarray:
    """Curvature-free slope jump at every knee: ``d[j]`` for the knee ``k = j + L`` (``len(y) − 2L`` values).

    See :func:`_hinge_filter`; y per sample. Its noise is σ·‖h‖ for white noise σ on y.
    """
    h = _hinge_filter(L)
    return np.correlate(y, h, mode="valid") if y.size >= h.size else np.zeros(0)


def _warn_floor_without_p1(p2, onset, fs, period, sigma2, swing2, channel, p_out=None):
    """Warn where strikes were timed from P2 alone (no ``p1``) though its rear chamber sat at the floor.

    Those P2 onsets are late by the void's collapse (92-95 samples on the bundled sample), which
    :func:`front_chamber_timing` corrects from P1's kink; ``detect_strikes(p2, fs)`` said so only in
    its docstring (session 18's review).
    """
    m = max(8, int(round(0.01 * period * fs)))
    idx, at_floor, _, _ = _before_onset_at_floor(p2, onset, p2.size, m, 2, 3.0 * sigma2 + 0.01 * swing2,
                                                 sigma2, swing2, CAVITATION_PA, p_out)
    k = int(np.count_nonzero(at_floor))
    if k:
        warnings.warn(f"{channel}: {k} of {onset.size} strikes follow the rear chamber at the cavitation floor; "
                      "timed from P2 alone (no p1 given, the paper's rule), they are late by the void's collapse "
                      "(~0.5 ms on the simulator: several % in impact velocity). Pass p1= (the front-chamber "
                      "pressure) to time them from P1's expansion kink, as analyse() does.", DrillprocWarning,
                      stacklevel=3)


#: P2's flat level before a spike is the cavitation floor only while it lies within this fraction of the
#: way from the floor to the return pressure P_out, as P1's floor test (``analysis.P1_FLOOR_TOLERANCE``),
#: where most of the windows the noise tolerance takes lie beyond it: a vented rear chamber sits at
#: P_out. The noise tolerance alone (3 σ of the samples + 1 % of the swing) reaches 1.1-2.6 MPa at
#: 0.3-0.8 MPa of noise and took a rear chamber vented at a 1.0 MPa return for the floor: "P2 ... offset
#: by about +1.11 MPa", whose correction gave −7.6 % (session 19's numerical review). Judged per window
#: it cut cavitated strikes whose floor reads high under 0.4 MPa of mains hum (one strike 96 samples
#: late) and, applied to the floor interval's samples too, cut the span searched for P1's kink (51.2 kHz,
#: a 0.65 MPa return: one strike 35 samples late); so the recording decides, by its windows' median.
P2_FLOOR_TOLERANCE = 0.5


def _before_onset_at_floor(p2, onset, n, m, gap, tol, sigma2, swing2, floor_pa, p_out=None):
    """The strikes judged, whether P2 sits at the cavitation floor just before each onset, and its level.

    P2 over the ``m`` samples ending ``gap`` samples before each onset: "at the floor" when flat and
    within ``tol`` of ``floor_pa`` or below it. Where ``p_out`` is given and the median level of those
    windows lies beyond :data:`P2_FLOOR_TOLERANCE` of the way to it, the windows beyond it are a vented
    rear chamber, not the floor. Returns (indices of the onsets judged, bool per judged onset, median
    level per judged onset Pa, number of windows judged vented).
    """
    o_int = np.floor(onset).astype(np.int64)
    a = o_int - gap - m
    idx = np.flatnonzero((a >= 0) & (o_int - gap <= n))
    if not idx.size:
        return idx, np.zeros(0, dtype=bool), np.zeros(0), 0
    win = p2[a[idx, None] + np.arange(m)[None, :]]
    level = np.median(win, axis=1)
    spread = 1.4826 * np.median(np.abs(win - level[:, None]), axis=1)
    # "At the floor": flat, and within the tolerance of −0.09 MPa or below it. Nothing reads below the
    # cavitation floor but a sensor with a negative zero offset, so a flat level below it is the floor
    # (P2 offset by −0.5 MPa: its floor at −0.59 MPa failed a ±tol test, and every strike was timed
    # from the late P2 onset, 96-97 samples late, velocity −9.8 %; the analysis warns on the offset)
    at_floor = (level - floor_pa <= tol) & (spread <= 2.0 * sigma2 + 0.005 * swing2)
    n_vented = 0
    if p_out is not None and np.isfinite(p_out) and at_floor.any():
        mid = floor_pa + P2_FLOOR_TOLERANCE * max(0.0, float(p_out) - floor_pa)
        if np.median(level[at_floor]) > mid:
            vented = at_floor & (level > mid)
            n_vented = int(np.count_nonzero(vented))
            at_floor &= ~vented
    return idx, at_floor, level, n_vented


def front_chamber_timing(p2: np.ndarray, p1: np.ndarray, onset: np.ndarray, onset_std: np.ndarray,
                         fs: float, period: float, sigma2: float, swing2: float,
                         floor_pa: float = CAVITATION_PA, peaks: np.ndarray | None = None,
                         p_out: float | None = None):
    """Re-time strikes whose rear chamber sits at the cavitation floor from the front chamber's kink.

    When the rear chamber has cavitated before the strike, its vapour must collapse before P2 can
    rise, so the P2 spike starts late. At the strike the piston velocity jumps from −v_i to +v_r, so
    the front-chamber volume rate A1·ẋ changes sign and dP1/dt drops at once by ≈ K_e·A1·(v_i+v_r)/V1:
    a kink (a sudden negative jump of the slope) in P1 at the strike itself. For every onset whose
    P2 just before it is flat at the floor, the floor interval before the onset is searched for the
    largest negative slope jump of P1 (:func:`slope_jumps`, over ~30 µs each side); if it is
    significant against the P1 noise (≥ 6 σ of the slope-jump statistic) the strike is timed there
    by a broken-line knee fit; otherwise the P2 onset is kept.

    Parameters
    ----------
    p2, p1 : ndarray, shape (n_samples,)
        Rear (outliers removed) and front-chamber gauge pressures, Pa.
    onset, onset_std : ndarray, shape (n_strikes,)
        P2 spike onsets (fractional samples) and their standard uncertainty, samples.
    fs, period : float
        Sample rate, Hz; strike period, s.
    sigma2, swing2 : float
        Noise standard deviation and 5-95 % swing of P2, Pa.
    floor_pa : float
        Cavitation floor, Pa gauge.
    p_out : float, optional
        Return pressure, Pa gauge: a recording whose flat levels before the spikes lie mostly nearer it
        than the floor is vented there, not cavitated (:data:`P2_FLOOR_TOLERANCE`).
    peaks : ndarray of int, shape (n_strikes,), optional
        Sample of each P2 spike's maximum. If given, a spike followed by a second rise of P2
        (:func:`second_rise`: the refill's water hammer taken for the rebound spike) has P1's kink
        searched on to 0.45 ms past that rise's trough as well.

    Returns
    -------
    onset, onset_std : ndarray
        Updated copies.
    criterion : ndarray of str
        :data:`P2_ONSET` or :data:`P1_KINK` per strike.
    info : dict
        Thresholds used.
    """
    onset, onset_std = onset.copy(), onset_std.copy()
    criterion = np.full(onset.size, P2_ONSET, dtype=object)
    n = min(p1.size, p2.size)
    sigma1 = noise_std(p1, fs=fs)
    m = max(8, int(round(0.01 * period * fs)))           # samples just before the onset judged
    tol = 3.0 * sigma2 + 0.01 * swing2                   # "at the floor": within 3 noise σ (+1 % swing)
    gap = 2
    w0 = max(3, int(round(3e-5 * fs)))                   # slope windows each side of a knee
    # a noisier P1 needs longer slope windows to see the kink: the slope-jump noise falls as w^-1.5,
    # while the kink's jump does not depend on w; tried in turn, the shortest significant one wins
    ladder = [w0 * k for k in (1, 2, 3)]
    thresholds = [6.0 * sigma1 * np.sqrt(2.0 * 12.0 / (w * (w * w - 1.0))) for w in ladder]
    back = max(m, int(round(0.25 * period * fs)))        # longest floor searched
    after = int(round(P1_KINK_AFTER_ONSET_S * fs))        # searched past the P2 onset
    sm = max(1, int(round(2e-5 * fs)))
    info = {"floor_pa": floor_pa, "floor_tolerance_pa": tol, "floor_window_s": m / fs,
            "p1_noise_pa": sigma1, "p1_slope_window_s": w0 / fs,
            "p1_slope_jump_threshold_pa_per_s": thresholds[0] * fs,
            "p1_slope_windows_s": [w / fs for w in ladder]}
    o_int = np.floor(onset).astype(np.int64)
    idx, at_floor, level, n_vented = _before_onset_at_floor(p2, onset, n, m, gap, tol, sigma2, swing2, floor_pa,
                                                             p_out)
    info["p2_floor_vented_windows"] = n_vented
    if not idx.size:
        return onset, onset_std, criterion, info
    # where P2 reads its floor: the floor plus P2's zero offset (the analysis warns on an offset)
    info["p2_floor_level_pa"] = float(np.median(level[at_floor])) if at_floor.any() else None
    # the floor interval is then searched around that reading where it lies below the floor
    floor_read = min(floor_pa, info["p2_floor_level_pa"]) if at_floor.any() else floor_pa
    info["p2_floor_windows"] = int(np.count_nonzero(at_floor))
    info["p2_floor_level_noise_pa"] = float(1.2533 * sigma2 / np.sqrt(m * max(1, int(at_floor.sum()))))
    picks = {}                   # strike -> (chosen trough, its significant troughs, slope window)
    spans = {}                   # strike -> the P1 interval searched
    untimed = np.zeros(onset.size, dtype=bool)   # at the floor since the recording's start, no kink
    # A rear cavity refilled long before the strike (late switch, P_out 2.7 MPa) can empty again just
    # before it: the refill's water-hammer hump falls back to the floor 12 samples (59 µs) before the
    # strike and the rebound spike, the higher one, rises 9 samples after it. P2 then sits at the floor
    # for only ~0.1 ms, less than the m samples judged above, and the broken line fitted over the hump's
    # fall, the floor and the rise puts its knee inside the floor: every strike 4-6 samples early, the
    # P2 onset kept (impact velocity +0.27 %). A floor stretch of at least FLOOR_MIN_S (and 8 samples) that
    # holds the onset, or ends within the smoothing of it, with P2 off the floor before it within the m
    # samples, counts as the floor too; its own first sample starts the P1 interval searched.
    short_floor = {}             # strike -> first sample of a floor stretch shorter than m
    # (at least 8 samples, or their 78 µs at AUDITED_MIN_FS where 8 samples would be longer: at 51.2 kHz a
    # stretch of ~7 samples before the strike, what-if seed 1 point 10, spool at 0.38, fell short of
    # 8, and every strike was timed at P2's fall onto the floor, 5 samples early, +1.6 %, no warning)
    min_run = max(int(round(FLOOR_MIN_S * fs)), min(8, int(round(8.0 / AUDITED_MIN_FS * fs))))
    h = sm
    for i in idx[~at_floor]:
        o = int(o_int[i])
        a_, b_ = o - m, o + gap + 2 * sm + 1
        if a_ - h < 0 or b_ + h > n:
            continue
        # the run is followed up to m samples past the onset: an onset on P2's fall onto the floor has
        # the stretch run on past it, and a run cut at the onset is short and its median noisy (held-out
        # seed 20 point 124 at 51.2 kHz, 0.2 MPa: 7 samples, one on the fall, read +0.23 MPa; the strike
        # was timed 4 samples early). A true onset ends the run there, as P2 rises.
        b_ = min(max(b_, o + m), n - h)
        seg = ndimage.uniform_filter1d(p2[a_ - h:b_ + h], size=2 * sm + 1, mode="nearest")[h:-h]
        at = np.concatenate([[0], (np.abs(seg - floor_read) <= tol).astype(np.int8), [0]])
        edges = np.flatnonzero(np.diff(at))
        for r0, r1 in zip(edges[::2], edges[1::2]):          # runs [r0, r1) of seg
            # The run may also start up to sm samples after the onset: the onset fit can put its knee
            # on P2's fall onto the floor, a sample before the stretch begins (held-out seed 18 point
            # 39 at 51.2 kHz: 7 of 17 strikes timed 8 samples early, impact velocity +1.07 %)
            if not (r0 > 0 and r1 - r0 >= min_run and r0 <= m + sm and r1 >= m - gap - 2 * sm):
                continue
            # flat at the floor, not the bottom of a V that noise widened within the tolerance (P_in 7 MPa
            # with 0.2-0.4 MPa noise: the rebound spike's tail touches the floor for 3-4 samples before
            # the next rise, a stretch of 22-35 within the tolerance; its median lies ~0.4 MPa up)
            raw = p2[a_ + r0:a_ + r1]
            lev = float(np.median(raw))
            flat = 1.4826 * float(np.median(np.abs(raw - lev))) <= 2.0 * sigma2 + 0.005 * swing2
            # its level without sm samples at each end: smoothing carries the run up to sm samples onto
            # P2's fall and rise, whose raw samples lift a short run's median (held-out seed 37 point 37,
            # 0.2 MPa: a 17-sample run read +0.15 MPa, and the first strike was timed 5 samples early).
            # Judged on one side, as step 6's floor: nothing reads below the floor but noise and a
            # negative zero offset, and a V's bottom reads above it (the 9-sample median of a true floor
            # read -0.37 MPa in held-out seed 22 point 7 at 0.2 MPa, 3.4 of its standard errors)
            core = raw[sm:-sm] if r1 - r0 - 2 * sm >= 8 else raw
            level = float(np.median(core))
            if flat and level - floor_read <= 2.0 * 1.2533 * sigma2 / math.sqrt(core.size) + 0.005 * swing2:
                short_floor[int(i)] = a_ + int(r0)
    def floor_start(end):
        """First sample of the floor interval of P2 that ends at ``end`` (looked for ``back`` samples back)."""
        lo = max(0, end - back)
        seg = ndimage.uniform_filter1d(p2[lo:end], size=2 * sm + 1, mode="nearest")
        off = np.flatnonzero(np.abs(seg - floor_read) > tol)
        return lo + (int(off[-1]) + 1 if off.size else 0)

    for i in sorted([int(j) for j in idx[at_floor]] + list(short_floor)):
        o = int(o_int[i]) - gap
        start = short_floor[i] if i in short_floor else floor_start(o)
        # and a little past the onset: a high return pressure can refill the cavity just before the
        # strike, so that P2 leaves the floor first (P_out = 6 MPa: ~45 samples before it)
        stop = min(n - gap, o + after)
        spans[i] = (start, stop)
        for w, jump_thr in zip(ladder, thresholds):
            found = _p1_troughs(p1, start, stop, gap, w, jump_thr, w0)
            if found is not None:
                picks[i] = (found[0], found[1], w)
                break
        else:
            # the floor reaches back to the first sample: the strike may lie before the recording
            # (or too close to its start for the slope windows); its late P2 onset is no strike time
            untimed[i] = start == 0
    # Second pass, kink against curvature: with slope windows of 3 samples at 51.2 kHz (59 µs, twice
    # the 30 µs design) or with long windows in noisy P1, the crest of the front chamber's ~2-3 kHz
    # ringing ~0.3 ms after the strike (curvature × window) looks as sharp as the kink itself, and was
    # the pick on most strikes (simulator resampled to 51.2 kHz + 0.4 MPa noise: 14 of 18 strikes 17
    # samples late, velocity −3.3 %). Every significant trough, of any slope window, is judged by its
    # slope jump with the local curvature fitted alongside (:func:`hinge_jumps`, ±3 w0 samples): a
    # crest gives ~0, the kink its full jump. The most negative wins. Each strike on its own: nothing
    # is taken from the other picks (which, when most are wrong, cannot say which ones are).
    info["p1_kink_reselected"] = 0
    clip_tol = 3.0 * 1.2533 * sigma1 / np.sqrt(w0) + P1_FLOOR_CLIP_TOL_PA   # of a median of w0 samples

    def floor_clipped(k):
        # A vented front chamber (P1 near the return pressure) empties within a few samples of the
        # strike as the rebounding piston enlarges it: the kink is cut off by the floor at once, a
        # second, opposite kink that the parabola-and-hinge statistic below cancels against the first
        # (supply 8 MPa, below the 8.5 MPa precharge: the crest of a P1 spike 0.78 ms later was taken,
        # every strike 160 samples late, impact velocity -3.8 %). Smooth ringing never drops to the
        # floor that fast, so such a pick, significant at the slope windows, stays.
        # Judged on medians (noise): P1 over w0 samples before the pick well above the floor, over
        # w0 samples from w0 after it at the floor, and half the drop reached within 2·w0 samples (w0: a
        # pick 8 samples before a noisy drop, 0.2 MPa, was not "cut off", and its timing was called
        # contested). Returns the samples from the pick to the end of its drop (twice the way to half
        # of it; 0: not cut off by the floor).
        before_k, after_k = p1[max(0, k - w0):k], p1[k + w0:k + 2 * w0]
        if before_k.size < w0 or after_k.size < w0:
            return 0
        level = float(np.median(before_k))
        if not (float(np.median(after_k)) <= floor_pa + clip_tol and level > floor_pa + 2.0 * clip_tol):
            return 0
        half = np.flatnonzero(p1[k:k + 2 * w0] <= 0.5 * (level + floor_pa))
        return max(2 * int(half[0]) + 1, 4) if half.size else 0

    # A short floor stretch whose P1 span reaches P1's own floor within SHORT_FLOOR_P1_EMPTY_S of its start
    # is the bottom of P2 after a rebound spike weaker than the next rise (P_in 7.5 MPa, 0.4 MPa noise: P1
    # empties again 0.7 ms after the strike, 0.07-0.16 ms into the stretch, and that drop, taken, timed 10
    # of 11 strikes ~125 samples late; a refill hump's strike has P1 far above its floor): left to the P2
    # onset and the pass for a hump before an onset, below. A strike on the stretch empties P1 later, as
    # the piston rebounds (spool at 0.29-0.34 of its stroke: 0.12-0.14 ms after the strike, 0.24-0.31 ms
    # into the stretch; dropped whenever P1 reached its floor anywhere in the span, the P2 onset, its knee
    # inside the floor, timed the strikes 13-28 samples early, impact velocity +0.74 to +1.0 %)
    n_empty = max(1, int(round(SHORT_FLOOR_P1_EMPTY_S * fs)))
    for i in list(short_floor):
        a_, b_ = spans[i]
        if b_ - a_ >= w0 and float(ndimage.uniform_filter1d(p1[a_:b_], size=w0)[:n_empty].min()) <= floor_pa + clip_tol:
            del short_floor[i]
            spans.pop(i, None)
            picks.pop(i, None)
    info["p2_floor_short_stretches"] = len(short_floor)
    L_h = max(3 * w0, int(round(HINGE_HALF_WINDOW_S * fs)))
    sig_h = sigma1 * float(np.linalg.norm(_hinge_filter(L_h)))     # noise of the hinge statistic
    # the same statistic over a shorter half-width (HINGE_SHORT_FRACTION): a kink scores the same, a
    # crest of fast ringing much less; a pick must win at both to replace another or to rival it
    L_s = max(3 * w0, int(round(HINGE_SHORT_FRACTION * L_h)))
    # Below ~83 kHz the slope windows are held at 3 samples and L_s came out as L_h, so that guard could
    # not act. There the short half-width is three of the 30 µs design windows instead (6 samples at
    # 51.2 kHz), and the second pass scores every option by the weaker of its two jumps: what-if seed 1
    # points 65 and 104 at 51.2 kHz (a calibrated drill, the spool switched before the strike): the
    # crest of P1's ringing 14 samples after the kink scored −2.94e3 against the kink's −2.6e3 kPa per
    # sample at ±9 samples, but at ±6 the kink keeps −2.61e3 and the crest is not among the top three;
    # every strike was 14 samples late, impact velocity −2.8 % / −3.4 %, no warning.
    weaker_of_two = L_s >= L_h
    if weaker_of_two:
        L_s = max(3 * max(2, int(round(3e-5 * fs))), int(round(HINGE_SHORT_FRACTION * L_h)))
        weaker_of_two = L_s < L_h
    info["p1_hinge_weaker_of_two"] = bool(weaker_of_two)
    sig_s = sigma1 * float(np.linalg.norm(_hinge_filter(L_s)))
    info["p1_hinge_half_window_s"] = L_h / fs
    info["p1_hinge_short_half_window_s"] = L_s / fs
    info["p1_kink_kept_short_window"] = 0
    info["p1_hinge_noise_pa_per_s"] = sig_h * fs
    # A kink cut off by the floor is the strike's own signature (only the rebound empties the front chamber
    # within a few samples, from a level well above the floor): where the first pass chose another trough
    # but one of the significant troughs of any slope window is cut off so, that one is taken. With the
    # strike at P_in 8 MPa with 0.2 MPa noise, the crest of the P1 spike 0.78 ms later won 6-8 of 12
    # strikes for 3 of 8 noise draws, and the third pass then took its delay for the recording's (163-165
    # samples late, impact velocity -1.7 to -2.6 %); with the spool's A_v2 faces moving oil (a model term
    # the simulator may gain) that crest is sharper, and the draw the tests used failed too (-2.1 %).
    info["p1_kink_clipped_taken"] = 0
    for i, (k, troughs, w) in list(picks.items()):
        if floor_clipped(k):
            continue
        options = [(t, w) for t, _ in troughs]
        for w_, thr_ in zip(ladder, thresholds):
            found = _p1_troughs(p1, *spans[i], gap, w_, thr_, w0) if w_ != w else None
            options += [(t, w_) for t, _ in (found[1] if found else [])]
        # each trough's slope windows reach w_ samples either side of where the shortest windows placed
        # it, and in noise that placement can miss the drop: a run of the 3·w0 windows over a strike cut
        # off by the floor had its trough 13 samples before it (P_in 8 MPa, 0.2 MPa noise), not cut off
        # itself, and the third pass then took it (strike 15 samples early; 8 on another draw). So the
        # knees within a trough's windows are judged too, those before the pick only: the P1 spike
        # after the strike falls back to the floor just as sharply ~0.85 ms later, after its crest (the
        # usual wrong pick), and with 0.3 MPa noise that fall was taken silently (180 samples late)
        clipped = sorted({j for t, w_ in options for j in range(t - w_, t + w_ + 1)
                          if (j == t or j < k) and floor_clipped(j)})
        if clipped:
            picks[i] = (clipped[0], troughs, w0)
            info["p1_kink_clipped_taken"] += 1
    # A rebound spike weaker than the rise that follows it (P_in 7-7.5 MPa, below the precharge: a 6.6 MPa
    # spike back at the floor 0.72 ms after the strike, then a rise to ~10 MPa) loses to that rise, whose
    # onset is no strike and is not at the floor (the spike's tail precedes it): every strike 156-158
    # samples late (impact velocity -0.33 %). Where P2 rose from the floor into a hump of at least 25 %
    # of the spike's height within SECOND_RISE_S before the onset, that hump's floor interval is searched
    # too, and a significant P1 trough there cut off by the floor (the rebound's own signature) is taken.
    # strikes timed before an earlier hump of P2, or in a short floor stretch (whose onset, fitted over
    # the fall before it, says nothing of the void's delay): left alone by the third pass
    preceded = set(short_floor)
    hump = set()                 # strikes timed before an earlier hump of P2
    info["p1_kink_before_hump"] = 0
    if peaks is not None:
        rise_len = int(round(SECOND_RISE_S * fs))
        for i in idx[~at_floor]:          # (a short floor stretch's pick included: this one wins)
            o = int(o_int[i]) - gap
            a = max(0, o - rise_len)
            if o - a < 2 * m:
                continue
            seg = ndimage.uniform_filter1d(p2[a:o], size=2 * sm + 1, mode="nearest")
            j = int(np.argmax(seg))
            height = float(p2[int(peaks[i])]) - float(p2[o])
            if not seg[j] - floor_read >= max(tol, 0.25 * height):
                continue
            at = np.flatnonzero(np.abs(seg[:j] - floor_read) <= tol)
            if not at.size:
                continue
            h0 = a + int(at[-1]) + 1                            # where P2 left the floor into the hump
            start = floor_start(h0)
            if h0 - start < m:
                continue
            stop = min(n - gap, h0 + after)
            options = []
            for w_, thr_ in zip(ladder, thresholds):
                found = _p1_troughs(p1, start, stop, gap, w_, thr_, w0)
                options += found[1] if found else []
            clipped = sorted({t for t, _ in options if floor_clipped(t)})
            if clipped:
                picks[i] = (clipped[0], options, w0)
                spans[i] = (start, stop)
                preceded.add(i)
                hump.add(i)
                info["p1_kink_before_hump"] += 1
    # A cavity refilled long before the strike (late switch, P_out 2.7 MPa: 0.66 ms) puts a water-hammer
    # hump into P2 that falls back as the strike comes and can outrank the rebound spike after it; the
    # strike then lies beyond the 0.45 ms searched past the hump's onset, and a P1 crest 1.9 ms early
    # was taken (every strike 402 samples early, impact velocity +22 %). Where P2 falls from the spike
    # taken and rises again within SECOND_RISE_S, P1 is also searched on to 0.45 ms past that second
    # rise's trough; the sharpest curvature-free kink there replaces the pick if it is
    # SECOND_RISE_HINGE_RATIO times the pick's and significant (6 σ). A pick cut off by the floor is
    # kept (its own statistic cancels; P_in 8 MPa has a P1 spike crest 0.78 ms after the strike).
    second = set()               # strikes timed past a second rise of P2 (left alone by the third pass)
    info["p1_kink_second_rise"] = 0
    if peaks is not None:
        rise_len = int(round(SECOND_RISE_S * fs))
        for i, (k, troughs, w) in list(picks.items()):
            if floor_clipped(k) or k - w0 - L_h < 0 or k + w0 + L_h + 1 > n:
                continue
            pk_i = int(peaks[i])
            t2 = second_rise(p2, pk_i, float(p2[pk_i]) - floor_read, rise_len, 2 * sm + 1)
            start, stop = spans[i]
            stop2 = min(n - gap, t2 + after) if t2 is not None else stop
            a_, b_ = stop - w0, stop2
            if b_ <= stop or a_ - L_h < 0 or b_ + L_h + 1 > n:
                continue
            h_k = float(hinge_jumps(p1[k - w0 - L_h:k + w0 + L_h + 1], L_h).min())
            hj = hinge_jumps(p1[a_ - L_h:b_ + L_h + 1], L_h)           # knees a_ … b_
            j = int(np.argmin(hj))
            if hj[j] <= SECOND_RISE_HINGE_RATIO * min(h_k, 0.0) and hj[j] <= -6.0 * sig_h:
                picks[i] = (a_ + j, troughs + [(a_ + j, float(hj[j]))], w0)
                spans[i] = (start, stop2)
                second.add(i)
                info["p1_kink_second_rise"] += 1
    # A cavitated front chamber has no expansion kink: P1 is clamped at the vapour level, and a hinge
    # there is the parabola-and-hinge statistic bending round the clamp's corners (its entry and exit).
    # With the strike 14 samples before P1 empties (spool at 0.32 of its stroke, P_in 14 MPa, δ 0.10 mm:
    # a kink not cut off within 2·w0), the hinge 32 samples on, in the middle of P1's floor, scored
    # sharper (−190 against −187 GPa/s) and was taken: 14 of 15 strikes 27 samples late, impact velocity
    # −0.98 %, no warning. Knees with P1 at its floor over the w0 samples before them are not scored.
    def p1_floored(knees):
        knees = np.asarray(knees, dtype=np.int64)
        out = np.zeros(knees.size, dtype=bool)
        inside = (knees - w0 >= 0) & (knees <= n)
        if inside.any():
            med = _window_medians(p1, knees[inside] - w0, knees[inside])
            out[inside] = med <= floor_pa + clip_tol
        return out

    def unfloored(hj, first):
        """``hj`` (hinge statistic, knees from ``first`` on) with the knees where P1 sits at its floor set to 0."""
        at = p1_floored(first + np.arange(hj.size))
        return np.where(at, 0.0, hj) if at.any() else hj

    def short_jump(t):
        """Most negative hinge statistic over the short half-width L_s within ±w0 of ``t`` (None at an end,
        or where L_s is L_h itself)."""
        a_, b_ = t - w0 - L_s, t + w0 + L_s + 1
        if a_ < 0 or b_ > n or L_s >= L_h:
            return None
        return float(unfloored(hinge_jumps(p1[a_:b_], L_s), t - w0).min())

    span_hinge = {}              # strike -> (first knee sample, hinge statistic over the searched span)
    for i, (k, troughs, w) in list(picks.items()):
        options = [(t, sharp, w) for t, sharp in troughs]
        for w_, thr_ in zip(ladder, thresholds):
            found = _p1_troughs(p1, *spans[i], gap, w_, thr_, w0) if w_ != w else None
            options += [(t, sharp, w_) for t, sharp in (found[1] if found else [])]
        scored = []
        for t, _, _ in options:
            a_, b_ = t - w0 - L_h, t + w0 + L_h + 1
            if a_ < 0 or b_ > n:
                continue
            hj = unfloored(hinge_jumps(p1[a_:b_], L_h), t - w0)      # knees t − w0 … t + w0
            if weaker_of_two:
                hj = np.maximum(hj, hinge_jumps(p1[a_ + L_h - L_s:b_ - L_h + L_s], L_s))
            j = int(np.argmin(hj))
            scored.append((float(hj[j]), t - w0 + j))
        # and the sharpest hinge anywhere in the searched span (a kink that no slope window ranked)
        a_, b_ = max(0, spans[i][0] - L_h), min(n, spans[i][1] + L_h + 1)
        hj = unfloored(hinge_jumps(p1[a_:b_], L_h), a_ + L_h)
        if weaker_of_two and hj.size:
            hj = np.maximum(hj, hinge_jumps(p1[a_ + L_h - L_s:b_ - L_h + L_s], L_s))
        if hj.size:
            j = int(np.argmin(hj))
            scored.append((float(hj[j]), a_ + L_h + j))
            span_hinge[i] = (a_ + L_h, hj)
        if not scored:
            continue
        if floor_clipped(k):
            continue
        mine = [sc for sc in scored if abs(sc[1] - k) <= w0]
        best = min(scored)
        if mine and abs(best[1] - k) > w0 and best[0] < min(mine)[0]:
            # and sharper over the short half-width too: a crest of ringing fast for the long window
            # (HINGE_SHORT_FRACTION) wins only there; a kink keeps its jump at both
            s_best, s_mine = short_jump(best[1]), short_jump(min(mine)[1])
            if s_best is not None and s_mine is not None and not s_best < s_mine:
                info["p1_kink_kept_short_window"] += 1
                continue
            picks[i] = (best[1], [(t, sh) for t, sh, _ in options], w0)
            info["p1_kink_reselected"] += 1
    # Third pass, from the recording itself: the void's collapse delays the P2 onset after the strike
    # by about the same time in every cycle. A pick much later than the median delay says (in noisy
    # P1, the ringing drop ~0.3 ms after the strike can be the sharper trough) is replaced by an
    # earlier significant trough, of any slope window, that fits the median delay, if one does.
    # "Much": beyond 4 robust σ of the delays, and at least 0.1 ms.
    def recheck(group, d_med, band):
        """Replace the late picks of ``group`` (strikes) by an earlier trough at the median delay."""
        for i in group:
            k, troughs, w = picks[i]
            if o_int[i] - k >= d_med - band:        # the failure is a late pick: a delay too short
                continue
            # the significant troughs of every slope window, shortest window first
            options = [(t, sharp, w) for t, sharp in troughs]
            for w_, thr_ in zip(ladder, thresholds):
                found = _p1_troughs(p1, *spans[i], gap, w_, thr_, w0) if w_ != w else None
                options += [(t, sharp, w_) for t, sharp in (found[1] if found else [])]
            fit = [o_ for o_ in options if o_[0] < k and abs(o_int[i] - o_[0] - d_med) <= band]
            if not fit and spans[i][0] == 0:
                # nothing earlier fits and the floor runs back to the first sample: the kink lies
                # before the slope windows can see it (a recording starting at the strike)
                del picks[i]
                untimed[i] = True
            elif fit:
                best = min(fit, key=lambda o_: o_[1])             # the sharpest of those that fit
                # fitted with the shortest windows: the longer ones reach the ringing drop
                picks[i] = (best[0], [(t, sh) for t, sh, _ in options], w0)
                info["p1_kink_reselected"] += 1

    def delay_band(group):
        """Median kink-to-onset delay of ``group`` and the band about it (4 robust σ, ≥ 0.1 ms), samples."""
        delay = np.array([o_int[i] - picks[i][0] for i in group], dtype=float)
        d_med = float(np.median(delay))
        return d_med, max(4.0 * 1.4826 * float(np.median(np.abs(delay - d_med))), 1e-4 * fs)

    if len(picks) - len(second | preceded) >= 5:
        group = [i for i in picks if i not in second | preceded]
        d_med, band = delay_band(group)
        info["p1_kink_delay_s"] = d_med / fs
        info["p1_kink_delay_band_s"] = band / fs
        recheck(group, d_med, band)
    # The strikes on a short floor stretch, among themselves: their P2 onset, fitted over P2's fall, the
    # short floor and the rise, is not the void's delay after the strike but repeats from cycle to cycle
    # as well (seed 1 point 63, 0.2 MPa noise, all 13 strikes on a short floor: 12 kinks 0.3-5.8 samples
    # before the onset; the pass of kink against curvature took a ringing hinge of P1 20.8 samples after
    # the onset on the 13th, 24 samples late, impact velocity −0.16 %, no warning). Same rule, own delay.
    group = [i for i in picks if i in short_floor and i not in second | hump]
    if len(group) >= 5:
        d_med, band = delay_band(group)
        info["p1_kink_short_floor_delay_s"] = d_med / fs
        info["p1_kink_short_floor_delay_band_s"] = band / fs
        recheck(group, d_med, band)
    n_weak = 0
    for i, (k, troughs, w) in picks.items():
        # the knee: a broken line over 2·w0 each side, the knee within w0 + 1 samples of the pick (which
        # the hinge statistic placed). Over 2w each side (up to 6·w0, for a pick of the longest slope
        # window) the line bent towards the ringing: at 102.4 kHz + 0.8 MPa right picks came out 12-13
        # samples late, at 51.2 kHz + 0.4 MPa one 7 samples late
        L = 2 * w0
        if k - L < 0 or k + L > n:
            untimed[i] = spans[i][0] == 0       # a kink within the first samples cannot be fitted
            continue
        # the broken line after a kink cut off by the floor ends with the drop (over 2·w0 it bent
        # towards the floor's flat and put the knee 2-3 samples early)
        right = min(floor_clipped(k), L) or L
        knee, std = _fit_knees(p1, np.array([k]), L, right, reach=w0 + 1)
        if np.isfinite(std[0]):
            onset[i], onset_std[i] = k + knee[0], std[0]
            criterion[i] = P1_KINK
            # A kink that does not stand out (hinge statistic weaker than 4 σ of its noise, or within 1 σ
            # of the strongest one elsewhere in the searched span, beyond the statistic's own window) may
            # be noise or the ringing: counted, and its timing σ is at least half the distance to that
            # rival (the knee fit's own σ says nothing of a wrong trough)
            if k - L_h - w0 >= 0 and k + L_h + w0 < n and i in span_hinge:
                h_k = float(hinge_jumps(p1[k - w0 - L_h:k + w0 + L_h + 1], L_h).min())
                a_, hj = span_hinge[i]
                far = np.abs(a_ + np.arange(hj.size) - k) > L_h
                rival = (float(hj[far].min()), a_ + int(np.flatnonzero(far)[np.argmin(hj[far])])) if far.any() else None
                close = rival is not None and rival[0] - h_k < 1.0 * sig_h
                if close:
                    # a rival that is a crest of fast ringing falls away over the short half-width
                    s_k, s_r = short_jump(k), short_jump(rival[1])
                    close = s_k is None or s_r is None or s_r - s_k < 1.0 * sig_s
                if (h_k > -4.0 * sig_h or close) and not floor_clipped(k):
                    n_weak += 1
                    if close:
                        onset_std[i] = max(onset_std[i], 0.5 * abs(rival[1] - k))
    info["p1_kink_ambiguous"] = n_weak
    # at the floor, but no significant kink: the P2 onset stays, late by the void's collapse (~0.5 ms
    # in the simulator); its σ is at least the recording's median kink-to-onset delay where known
    # (a strike whose searched P1 span has a missing sample is not counted: its cycles fail as missing)
    missing = [i for i in idx[at_floor] if criterion[i] != P1_KINK and not untimed[i]
               and (i not in spans or np.isfinite(p1[spans[i][0]:spans[i][1]]).all())]
    info["p1_kink_missing"] = len(missing)
    if missing and "p1_kink_delay_s" in info:
        onset_std[missing] = np.maximum(onset_std[missing], info["p1_kink_delay_s"] * fs)
    info["untimed"] = untimed
    return onset, onset_std, criterion, info


def second_rise(p2: np.ndarray, peak: int, height: float, length: int, size: int) -> int | None:
    """Sample of the trough before a second rise of P2 after a spike's ``peak``, or None.

    A rear cavity refilled before the strike puts a water-hammer hump into P2 that can be taken for
    the rebound spike: P2 then falls from it (by 30 % of the spike's ``height`` at least) and rises
    again (by 25 % of it) as the piston rebounds. Looked for over ``length`` samples after the peak
    on P2 smoothed over ``size`` samples; the trough is the lowest sample before the second rise.
    """
    a, b = peak, min(p2.size, peak + length)
    if b - a < 3 or not height > 0:
        return None
    h = size // 2
    lo = max(0, a - h)
    seg = ndimage.uniform_filter1d(p2[lo:min(p2.size, b + h)], size=size, mode="nearest")[a - lo:b - lo]
    run_min = np.minimum.accumulate(seg)
    rose = ((seg[0] - run_min) >= 0.3 * height) & ((seg - run_min) >= 0.25 * height)
    if not rose.any():
        return None
    j = int(np.argmax(rose))
    return a + int(np.argmin(seg[:j + 1]))


def _p1_troughs(p1, start: int, o: int, gap: int, w: int, jump_thr: float, w0: int):
    """Significant P1 kinks in [start, o]: (chosen knee sample, [(trough sample, sharpness)]), or None.

    Significance is judged with slope windows of ``w`` samples (slope jump below ``-jump_thr``); each
    contiguous run below the threshold is one trough, placed where the shortest windows ``w0`` see it
    sharpest. A kink's slope jump does not depend on the window, smooth water-hammer ringing gives
    only curvature × window, so the chosen trough is the one that is sharpest at ``w0`` (with long
    windows alone the ringing drop ~0.3 ms after the strike can win). The sharpness is the slope
    jump at ``w0`` (Pa per sample, negative).
    """
    n = p1.size
    start = max(start, w)                 # a floor from the recording's start: knees from sample w on
    b0, b1 = start - w, min(n, o + gap + w)                   # P1 samples for knees in [start, onset]
    if b0 < 0 or b1 - b0 < 2 * w + 2:
        return None
    d = slope_jumps(p1[b0:b1], w)                              # d[j]: knee at b0 + w + j
    below = d <= -jump_thr
    if not below.any():
        return None
    if w == w0:
        d0 = d
    else:
        d0 = slope_jumps(p1[b0 + w - w0:b1 - w + w0], w0)      # same knees, shortest windows
        d0 = ndimage.uniform_filter1d(d0, size=3, mode="nearest")
    edges = np.flatnonzero(np.diff(np.concatenate([[0], below.astype(np.int8), [0]])))
    troughs = [a + int(np.argmin(d0[a:b])) for a, b in zip(edges[::2], edges[1::2])]
    chosen = min(troughs, key=lambda j: d0[j])
    return b0 + w + chosen, [(b0 + w + j, float(d0[j])) for j in troughs]


def _window_medians(y: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """median(y[lo_i : hi_i]) for each i (inf for an empty window); equal-length windows at once."""
    out = np.full(lo.size, np.inf)
    hi = np.minimum(hi, y.size)
    width = hi - lo
    full = width == (int(width.max()) if width.size else 0)
    full &= width > 0
    if full.any():
        w = int(width[full][0])
        out[full] = np.median(y[lo[full, None] + np.arange(w)[None, :]], axis=1)
    for i in np.flatnonzero(~full & (width > 0)):       # windows cut by the end of the record
        out[i] = np.median(y[lo[i]:hi[i]])
    return out


def _smoothed_windows(x: np.ndarray, starts: np.ndarray, length: int, size: int):
    """Centred moving averages (``size``, as :class:`_LocalSmooth`) of x[s : s + length] for each s.

    Returns (inside, rows): ``inside`` marks the windows whose smoothing support lies within x;
    ``rows`` holds their smoothed values, shape (inside.sum(), length). Each row is filtered exactly
    like the single window of :meth:`_LocalSmooth.window`.
    """
    h = size // 2
    inside = (starts - h >= 0) & (starts + length + h <= x.size)
    if not inside.any():
        return inside, np.zeros((0, length))
    idx = (starts[inside] - h)[:, None] + np.arange(length + 2 * h)[None, :]
    rows = ndimage.uniform_filter1d(x[idx], size=size, axis=1, mode="nearest")
    return inside, rows[:, h:h + length]


class _LocalSmooth:
    """Centred moving average of x, evaluated only on the windows asked for."""

    def __init__(self, x, size):
        self.x, self.size = x, size

    def window(self, a, b):
        h = self.size // 2
        lo, hi = max(0, a - h), min(self.x.size, b + h)
        sm = ndimage.uniform_filter1d(self.x[lo:hi], size=self.size, mode="nearest")
        return sm[a - lo:b - lo]

    def at(self, idx):
        idx = np.asarray(idx, dtype=np.int64)
        inside, rows = _smoothed_windows(self.x, idx, 1, self.size)
        out = np.empty(idx.size)
        out[inside] = rows[:, 0]
        out[~inside] = [self.window(i, i + 1)[0] for i in idx[~inside]]
        return out


def _shifted_min(y: np.ndarray, w: int, *, before: bool) -> np.ndarray:
    """min(y[k-w .. k]) if ``before`` else min(y[k .. k+w]) (w even); the window is cut at the edges."""
    pad = np.full(w, np.inf)
    z = np.concatenate([pad, y, pad])
    centred = ndimage.minimum_filter1d(z, size=w + 1, mode="nearest")   # [k - w/2, k + w/2] of z
    idx = np.arange(y.size) + w + (-(w // 2) if before else w // 2)
    return centred[idx]


def kink_scores(p1: np.ndarray, p2: np.ndarray, lo: int, hi: int, L: int, sigma1: float,
                sigma2: float) -> tuple[int, np.ndarray, np.ndarray] | None:
    """Curvature-free slope jumps of P1 and P2 (:func:`hinge_jumps`) in noise σ, for the knees in [lo, hi).

    Returns (first knee, z1, z2), the knees clipped to the samples where the statistic fits, or None
    if none does or a sample is not finite. z = jump / (σ·‖h‖), σ the channel's white-noise σ, Pa.
    """
    n = min(p1.size, p2.size)
    lo, hi = max(int(lo), L), min(int(hi), n - L - 1)
    if hi <= lo:
        return None
    seg1, seg2 = p1[lo - L:hi + L], p2[lo - L:hi + L]
    if not (np.isfinite(seg1).all() and np.isfinite(seg2).all()):
        return None
    hn = float(np.linalg.norm(_hinge_filter(L)))
    z1 = hinge_jumps(seg1, L) / (max(sigma1, 1e-300) * hn)          # knees lo … hi − 1
    z2 = hinge_jumps(seg2, L) / (max(sigma2, 1e-300) * hn)
    return lo, z1, z2


def joint_kink(p1: np.ndarray, p2: np.ndarray, lo: int, hi: int, L: int, sigma1: float,
               sigma2: float, far_signed: bool = False) -> tuple[int, float, float, float, float] | None:
    """The sharpest simultaneous kink of P1 (down) and P2 (up) with its knee in [lo, hi).

    At a strike the piston velocity jumps up by v_i + v_r, so the volume rates of both chambers jump
    together: dP1/dt drops by ≈ K_e·A1·(v_i+v_r)/V1 (the front chamber grows) and dP2/dt rises by
    ≈ K_e·A2·(v_i+v_r)/V2 (the rear chamber shrinks). Each channel's curvature-free slope jump
    (:func:`hinge_jumps`, half-width ``L`` samples) is divided by its noise (:func:`kink_scores`) and the
    two are combined as z = (−z1 + z2)/√2: a kink of the right sign in both channels at the same sample.
    Smooth ringing of either chamber scores little.

    Parameters
    ----------
    p1, p2 : ndarray, shape (n_samples,)
        Front- and rear-chamber gauge pressures, Pa.
    lo, hi : int
        Knees searched, samples.
    L : int
        Half-width of the hinge statistic, samples.
    sigma1, sigma2 : float
        White-noise standard deviation of P1 and P2, Pa.
    far_signed : bool
        Take the best score elsewhere over kinks of a strike's signs only (P1 down and P2 up), so that a
        kink of one chamber alone (the rear chamber reaching its cavitation floor) is not a rival.

    Returns
    -------
    (knee, z, z1, z2, z_far) or None
        The best knee (sample), its combined score, the P1 and P2 scores there (noise σ; z1 < 0 for a
        strike) and the best combined score elsewhere in the span, more than ``L`` samples from the knee
        (−inf if none); None if the span is empty or too near the ends.
    """
    sc = kink_scores(p1, p2, lo, hi, L, sigma1, sigma2)
    if sc is None:
        return None
    lo, z1, z2 = sc
    z = (z2 - z1) / math.sqrt(2.0)
    j = int(np.argmax(z))
    far = np.abs(np.arange(z.size) - j) > L
    if far_signed:
        far &= (z1 < 0) & (z2 > 0)
    z_far = float(z[far].max()) if far.any() else -math.inf
    return lo + j, float(z[j]), float(z1[j]), float(z2[j]), z_far
