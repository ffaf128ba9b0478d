"""Settings of the one-view fingertip tracker (paper §3.1-3.2), validated at load time.

``method="paper"`` is the paper's variant: five 20x20 templates (a circle and
four semicircles, right/up/left/down) without margin, the candidate placed on
the line through the group centroid along the score-weighted semicircle
direction, one tip radius for all fingers (the set-up phase's), an isotropic
constant-velocity Kalman filter (eq. 1-5). ``method="refined"`` (the default)
keeps that pipeline and adds what the measurements asked for: a dark margin
around each template, the candidate centred across the finger with its axis
and radius measured on the spot (:meth:`Extractor.refine`), and a plant noise
stretched along the axes of index..little (their tips move along them as they
flex). Eight orientations were tried and measured no better than four.
``refined`` also follows a finger folding over the palm (``fold_search``):
the tip, curled down below the PIP knuckle, is looked for as a dark rounded
end pointing toward the wrist on the finger's axis (the paper's direction
vector flipped), and a folded finger that stretches out again is picked up
where the open hand had it. On the paper's dark background it also follows
the thumb folding across the palm (``thumb_rim``): there its tip cap is as
bright as the palm and found by the dark rim of its outline (half-ring
templates on the rims' black-hat).

On the dark background ``refined`` further (see the fields for what each
measured): measures the palm centre by matching the set-up silhouette of the
lower palm and wrist (``palm_match``), looks for a folding tip as the lowest
dark end along the finger's body (``fold_band``) and for a lost one along its
whole axis line over the palm (``fold_lost_band``), tests such ends against
the on-hand contrast (``fold_min_contrast_frac``) and rejects those the open
hand showed already (``fold_static_r``), lets a tip found mid-fold move on
down (``fold_settle_r``), and keeps a tip passed by a fast one where it is
(``pass_check``); ``wall_refine`` turns these on for a wall too, and so
does ``wall_refine_sat`` for a wall in colour frames segmented by saturation
(``wall_skin: sat``, the default).

Loss handling (per-tip loss, re-acquisition, the open-hand re-check) is the
same for both.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


from handmimic.config import dataclass_from_dict, read_yaml
from handmimic.errors import HandmimicError

METHODS = ("paper", "refined")
BACKGROUNDS = ("auto", "dark", "wall")
WALL_SKINS = ("chroma", "sat")  # segment.SKIN_MODES


@dataclass
class TrackerConfig:
    """All knobs of :class:`~handmimic.vision.tracker.FingertipTracker`.

    Lengths written ``*_r`` are in units of the fingertip radius measured at
    initialisation (so the same config works at 640x480 and 1280x720);
    ``*_px`` are pixels.
    """

    method: str = "refined"  # "paper" | "refined" (see the module docstring)
    background: str = "auto"  # "auto" | "dark" | "wall": chosen from the first frame when "auto"
    dt: float = 1.0  # eq. 3 sampling interval T, in frames (velocities are px/frame)
    q_pos: float = 1.0  # eq. 2 plant noise std on position, px per frame
    q_vel: float = 4.0  # eq. 2 plant noise std on velocity, px/frame per frame
    r_meas: float = 1.0  # eq. 4 measurement noise std, px
    motion_model: str = "cv"  # "cv": the paper's constant velocity (eq. 1-3); "ca": constant acceleration
    q_acc: float = 1.0  # "ca": plant noise std on acceleration, px/frame^2 per frame
    # beyond the paper: index..little flex in a plane nearly perpendicular to the image, so their
    # tips move along the finger's axis; Q is this many times larger along it (1 = the paper's)
    axis_noise_gain: float = 0.0  # 0 = the method's default: 1 for "paper", 2 for "refined"
    direction_weight: float = 1.0  # association cost per unit (1 - cos) between tip directions
    # search window (§3.1): half-size = window_sigma * sqrt(max eig S) + window_margin_r * r
    window_sigma: float = 3.0
    window_margin_r: float = 2.0
    window_min_r: float = 2.5
    window_max_r: float = 6.0
    # templates (§3.2): 20x20 px, radius 10 at the reference scale, scaled to the finger width
    template_radius_px: float = 10.0  # radius at the reference scale
    reference_finger_width_px: float = 20.0  # finger width at which the radius is template_radius_px
    work_radius_px: float = 6.0  # windows are resampled so the radius is this (speed); 0 = no resampling
    # session 14 (offdef): the resampling above anchored to the image's pixel grid. cv2.resize of a
    # window by a non-integer factor samples it at a phase set by the window's own origin, which
    # follows the Kalman prediction: a still tip's candidate then moved with the window (vary-look
    # M s8, the right thumb 2.5 px off on every 4th frame of a held hand, a 4-frame limit cycle of
    # prediction, window and candidate: 24 mm of depth). True: the factor 1 / scale rounded to a half,
    # k / 2, and the window trimmed (< k px) to start and end on multiples of k, so the same image
    # gives the same work pixels whatever the window (tests/test_extract_work_grid.py: a side-lit
    # finger's candidate 4.7 px apart over window origins 0-4 px before, 0.0 after). False: the earlier
    # resampling. Off-default tuning pool_off2 OH..TM seeds 3-9 (49): +3 (M s3, T s3, TM s5) -7 (I s3
    # OH s3 T s7 TI s8 TM s4 s7 s8); an integer factor instead (k = round(1 / scale), the work radius
    # up to ~9 px): +2 -6 of 42. The tracker's scores and thresholds were tuned on the phase-varying
    # resampling; off.
    work_grid: bool = False
    # speed ("refined"): a folded tip's settle search (fold_settle_r) that found no lower end on
    # fold_idle_after frames in a row runs on every fold_idle_every-th frame only until it finds one
    # again (then on every frame: the fold_confirm frames in a row are all searched); a skipped frame
    # is a search that found nothing. 1 = off. Measured with 2: TIMR s0 settle searches 0.75 -> 0.49
    # a view-frame (0.82 -> 0.52 ms of the tracker's ~10.3); bench movements --sequences 3 no row
    # changes success (CH median 2.01 -> 1.64 px), --vary-look --noise 8 (I, M, R, IM, MR, IMR, TIMR,
    # CH x 2) the same, the real video the same (70.4 %); 20 of 8800 points of I, TIMR, CH, T, IMR,
    # TI, MR x seeds 0-1 x both views move (IMR s1 left index). fold_idle_settle_only False: the
    # folding and lost fingers' searches too: the real video 70.4 -> 67.5 % (lost 13 -> 39 frames)
    fold_idle_every: int = 2
    fold_idle_after: int = 3
    fold_idle_settle_only: bool = True
    # speed ("refined", dark background only: the wall path is unchanged): the fold_idle rule above
    # also for the search of a finger folding down (in its fold zone, not folded, not lost), the
    # lost fingers' searches still on every frame (fold_idle_settle_only False lost the real
    # video's lost fingers). Measured (session 8, both views of the 131 rendered sequences of
    # seeds 0-9 in /tmp/s6, lockstep in one process): tracker CPU 5.01 -> 4.85 ms a view-frame
    # (-3.1 %), 313 of 64640 tip points moved, the last frame's tips the same (median 1.41 px,
    # 244 of 1056 > 8 px either way). Off: too little gain for an unchecked verdict table.
    fold_idle_folding: bool = False
    # speed ("refined"): the windows a fold search tiles along its band (fold_band, fold_lost_band,
    # the settle search) lie at most this many tip radii apart (2.0: the earlier tiling; each
    # window is 5 radii wide). Measured with 3.0 (session 8): tracker CPU -8.1 % (lockstep, both
    # views of the 131 sequences of seeds 0-9 in /tmp/s6; 14 % of the tip points moved, last-frame
    # tips median 1.41 -> 1.40 px, > 8 px 244 -> 237 of 1056), but the verdicts churn: the 245
    # rendered tuning sequences (seeds 0-19 of 16 movements) pass 145 -> 146 (18 won, 17 lost; CH
    # 3 -> 0 of 20, IMR 15 -> 12, TMR 6 -> 10), the 25 held-out (CH IMR TIMR TMR IM, 20-25) 12 -> 11.
    # Off (2.0): no speed-up that loses held-out sequences
    fold_tile_step_r: float = 2.0
    # speed ("refined", dark background): no rim search (thumb_rim) in the thumb's Kalman window on
    # the frames thumb.follow runs its own cap search, which then decides the thumb's candidate.
    # Off: TIMR s0 -1.0 ms a view-frame of 10.3, but bench movements --sequences 3 TIR 33 -> 0 %
    # (seed 0's ring, already 11 px off in the right view, went to 15 px), the other 16 rows the same
    thumb_rim_follow_skip: bool = False
    n_orientations: int = 0  # semicircle orientations; 0 = 4 (the paper's)
    # "refined" (Extractor.refine): the finger's axis is taken from a second cross-section 1.5 tip
    # radii behind the first; with a template direction far off the finger (the four semicircles'
    # weighted sum, e.g. 'up' plus a 'left' half-circle on the finger's side: 42 deg off, seed 11's
    # open index in both views) that point lies off the finger, the axis is never corrected, the
    # slanted chord's half-width becomes the radius and the tip goes 4 px (0.37 radii) down the
    # finger. > 0: where that section finds no finger (or a width unlike the first), it is tried
    # again this many radii back (inside the finger for a direction up to ~55 deg off). 0 = off.
    # Measured 0.75 with refine_back_retry_open (session 13): open tips' median error unchanged
    # (0.45 px), seed 11's index 4.1 -> 0.1-0.5 px, its calibrated index length -2.4 -> +0.4 mm; but
    # tuning (ALLFOLD 0-19, CH TIMR TIM TMR TIR 40-59, OH T I M R 0-19; 440) 366 -> 366, won TIM s52,
    # TIMR s40 s46, TMR s0 s11 s58, lost CH s18, IMR s11, TIM s10, TIMR s12 s59, TMR s52 (it acts in
    # 272 of them). Without refine_back_retry_open (every refine) partial runs lost more. Off.
    refine_back_retry_r: float = 0.0
    # ... and its axis is taken only if it turns the direction by at least this much (deg)
    refine_back_retry_deg: float = 30.0
    # ... and only in the open hand's set-up (handinit) and for a tracked tip still extended (its
    # proposal at >= fold_zone of its open reach from the palm centre, not folded): the premise, a
    # straight finger, is an open one's
    refine_back_retry_open: bool = False
    template_margin_r: float = -1.0  # dark margin around templates; <0 = 0 for "paper", 0.5 for "refined"
    # adaptive threshold of the responses, peaks, groups (§3.2)
    min_score: float = 0.35  # absolute floor of a correlation peak
    rel_threshold: float = 0.75  # a response is thresholded at rel_threshold * its maximum
    peaks_per_response: int = 3  # "the best 2-3" peaks in unconnected regions
    group_dist_r: float = 0.8  # responses nearer than this are grouped
    max_candidates: int = 3  # groups kept per window, ranked by their number of points
    min_group_size: int = 2
    min_contrast_frac: float = 0.25  # a candidate's edge must fall by this fraction of the set-up contrast
    # beyond the paper: in a window mostly on the hand, also look for a dark tip (folded over the palm)
    folded_search: bool = False  # off: on the real footage palm creases passed for dark tips
    folded_fill: float = 0.6  # fraction of the window on the hand that turns the folded search on
    # beyond the paper ("refined"): a finger folding over the palm. Once a tip has come down its
    # axis below fold_zone of its open-hand reach from the palm centre (it stopped on the PIP
    # knuckle), its tip is looked for as a dark rounded end pointing back toward the wrist (the
    # semicircle direction flipped) on the finger's axis, about fold_expect_r tip radii below the
    # tracked point (the middle and distal phalanges), within fold_span_r along and
    # fold_lateral_r across; a lost finger's, fold_palm_r radii above the palm centre
    # measured (bench_tracker, seeds 0-2): I p95 57 -> 2.5 px, M 35-55 -> 4-12, MR 35-60 -> 5-28;
    # the real video 77.3 -> 78.7 % with all four tips. "paper": never.
    fold_search: bool = True
    fold_zone: float = 0.85
    fold_expect_r: float = 4.5
    fold_palm_r: float = 4.5
    # ... or (fold_lost_band, the default) anywhere on its axis line from fold_lost_bottom to
    # fold_lost_top palm radii above the palm centre, the lowest end found there winning: where a
    # folded tip ends varies (R seed 0: 2 tip radii above the palm centre, 32 px below the
    # fold_palm_r place, so the lost ring was never found again)
    fold_band: bool = True  # a folding (not lost) finger: its lowest end from 0.5 r to fold_expect_r + fold_span_r below the point
    # a folded-tip candidate is no tip when the same search finds a dark end within this many tip
    # radii of it in the open hand (the set-up frame, at the same place relative to the palm
    # centre): a palm crease or shading line (R seed 0: the lost band had taken one 16 px below
    # the tip); 0 = no test
    fold_static_r: float = 0.7
    # ... and across the finger's axis within fold_static_lateral_r (used as >= fold_static_r): a
    # shading line runs across the palm, and where on it the search puts its "end" shifts along
    # it with the window and the finger's turn (IM seeds 0-1 at 1280x720: the lower palm's
    # shading line 1.1-1.8 tip radii across from where the set-up frame's end was, taken as the
    # folded index tip, 31-99 px off). Measured (I, R, IM, MR, IMR, TIMR x seeds 0-1 x both
    # views, final tips within 6 px x width/640): 1280x720 thumb/index/middle/ring 20/19/17/19 ->
    # 20/20/19/20 of 24, frames with all four 0.678 -> 0.687; 640x480 20/21/18/18 -> 20/20/17/20,
    # 0.640 -> 0.638. (A circle of 0.7, the previous test: 0.7 here does not restore it exactly.)
    fold_static_lateral_r: float = 1.5
    # (refined, dark background) a dark (bright) end that _was_there finds in the set-up frame is kept all the same
    # when the disc of 0.8 tip radii around it is now darker (brighter) than that place was, by more
    # than fold_static_change x the hand's tip contrast (TrackerConfig: `_static_change`): a crease
    # or shading line of the palm is as dark as it was, a folded tip's shaded cap lying on it is
    # new. R seed 4: the ring's cap came to rest on the lower palm's shading line and was refused
    # on every frame in both views (31.7 mm; its discs 34-82 grey levels darker than the set-up's,
    # the line's own -6..0, with a contrast of 180-188). Only while no other long finger is folded
    # or below its fold zone: a neighbour folding darkens the creases too (IMR seed 14, left view:
    # a crease darkened by the folding middle taken for the ring mid-fold, 15 px off).
    # 0: off (the earlier behaviour).
    fold_static_change: float = 0.15
    # a folded tip found too early (while the finger still curls) moves on to a lower end of the
    # same finger found within this many tip radii below it (confirmed as a fold); 0 = never
    # (R seed 0, right view: held 42 px above the final tip). Session 19 (fist): in CH TMR TIMR 0-19 its
    # 105 distinct moves were 42 nearer the true tip, 48 farther, 15 neither (eval/oracle.py "settle");
    # 2.2: tuning 39 -> 39 of 60 (+CH s1 s9 TIMR s1 s16, -CH s4 s18 TMR s15 s16), held-out 20-39 39 -> 40
    # (+CH s35 s37 TMR s27, -TIMR s37 TMR s34)
    fold_settle_r: float = 3.0
    # ... only within this many frames of being found folded (0 = any time; measured: 10 -> I..IMR
    # final middle tips <=6 px 35 -> 33 of 42, 20 -> 34: later moves helped more than they hurt)
    fold_settle_frames: int = 0
    fold_lost_band: bool = True
    fold_lost_bottom: float = 0.0
    fold_lost_top: float = 2.0
    fold_span_r: float = 1.8
    fold_lateral_r: float = 1.0
    fold_r_meas: float = 1.0  # eq. 4 measurement noise std of a folded tip at (re)start, px
    fold_smooth: float = 0.3  # weight of a new measurement in a folded tip's running mean, (0, 1]
    fold_gate_r: float = 1.5  # a folded tip's candidate must lie within this of its prediction
    fold_direction_deg: float = 50.0  # the found end must point within this of "toward the wrist"
    fold_confirm: int = 3  # frames in a row the folded tip must be found before the filter goes there
    fold_still_r: float = 0.5  # ... within this of one place relative to the tracked knuckle (the fold is over)
    # beyond the paper (vision/fold_still.py; session 16): where the test above has just restarted its count (this
    # end not within fold_still_r of the last one), the plain fold search's end is also at rest (the fold confirmed)
    # when at least fold_still_k of its last fold_still_n frames' ends, this frame's among them, lie within
    # fold_still_med_r tip radii of their median (relative to the tracked point): single outliers and misses no
    # longer keep a side-lit view from confirming (off-default). Only an addition to the test above. 0: off.
    # Measured (n 8, k 5, med_r 0.4, against 81c1203's verdicts, /tmp/s16/offdef/reval.py, which logs each
    # changed decision; a sequence where it never acts keeps the base's run): off-default tuning pool_off2 3-9
    # (119) 89 -> 91, +2 (IMR s6: the right view folds the middle, 50.8 -> <15 mm; TIMR s5) -0, acted in 10; dark
    # tuning 0-19 of the 12 fold movements + I M R and 40-59 of CH TIMR TIM TMR TIR (400) 329 -> 329, +3 (CH s15,
    # TI s4, TMR s56) -3 (CH s49 middle 16.6 mm, TIM s44 middle_pip 17.3 deg, TIMR s49 middle 16.7 mm), acted in
    # 23; held-out pool_off 0-2 (45 fold + I M R) 37 -> 39 (+CH s0, TIMR s2), acted in 3; held-out dark 20-39
    # (the same 15 movements, 300) 249 -> 249, +1 (CH s30) -1 (CH s32 index_mcp 18.6 deg), acted in 18; walloff
    # 3-9 (105) 18 -> 17 (-CH s8), acted in 18; OH and T: never (off2, 14: no plain fold search ends). med_r 0.5:
    # off2 +2 -1 (TIMR s6: the right ring taken at an end 9 px off that alternates with another 7 px across it; the
    # base solved it on the left ray), dark +5 -4, acted in 24 / 53.
    # Asked on every frame with 3 of 5: off2 89 -> 80 (acts 1-2 frames before the old test in 83 of 119). Off:
    # it loses tuning cases on the dark renders (criterion's edge).
    fold_still_n: int = 0
    fold_still_k: int = 5
    fold_still_med_r: float = 0.4  # (with fold_still_n 8 the measured setting above)
    # the edge test of a folded (dark, on-hand) tip: its fall to the palm around it must be at
    # least this fraction of the set-up contrast (hand vs background); 0 = the plain extraction's
    # min_contrast_frac (measured: the shaded cap is ~15 % of the set-up contrast darker than the
    # palm, so the plain 25 % test rejected every folded tip once the finger was lost)
    fold_min_contrast_frac: float = 0.05
    fold_coast: int = 40  # a folded tip without a candidate this many frames is lost (looked for again)
    # an open hand found while tracking (open_check_every) is none when any of index..little has
    # its tip below fold_zone of its reach, whether or not that finger is tracked as folded yet
    # (without it: IR and MR seed 0, right view, frame 30 restarted mid-fold on an "open hand"
    # whose index/middle/ring tips were 31-45 px off, the ends of the middle phalanges, and
    # the new set-up's finger directions turned 40 deg; the tips stayed on the knuckles). A
    # dark-background refinement: on the real video (a wall) it kept the restarts the tracker
    # needs there, all four tips 78.7 -> 62.2 % of the frames; it stays off on a colour wall
    # segmented by saturation too (order-swapped frames 25 -> 40 there), where fold_bright runs
    fold_open_guard: bool = True
    # a folded tip is also looked for as a rounded end brighter than the hand around it (the
    # plain polarity, inside the hand mask): a folded finger lit from the cameras' side shows its
    # end in front of the shaded thumb or palm, not as a dark cap (CH seed 2: the index and
    # middle were never found folded and stayed on their knuckles, 55-66 px off); only where no
    # dark end passed the tests (as equals the two flip-flopped and a fold went unconfirmed, TIR
    # seed 0). Measured (I, M, IM, IR, MR, IMR, TIMR, CH x seeds 0-2, both views, final
    # index/middle/ring tips): <= 8 px 108 -> 108 of 144, <= 15 px 112 -> 116, mean error
    # (capped at 60) 11.4 -> 9.1 px; bench movements (17 x 3) 12 -> 14 successes with
    # fold_open_guard; --vary-look --noise 8 on those 8 movements 9 -> 11 of 24; it also keeps
    # the demo's held fist tracked (the left view went lost at frame 462). On the real video
    # (wall_skin: sat, which runs the dark refinements) all four tips 66.3 -> 70.4 %, all four and
    # no swap flagged 60.7 -> 65.4 %, lost frames 38 -> 13 (bench_tracker --real, session 3 merge)
    fold_bright: bool = True
    # beyond the paper ("refined"; issue #3/#6 "the lowest end wins"): a bright end found in a
    # fold search whose tip disc is cut by a dark seam -- between its centre and one tip radius
    # up the finger's axis, the median of three lines' (on the axis, 0.3 r either side) darkest
    # level below fold_bright_seam times the centre's -- is another surface's end (the thumb's
    # body or the palm's edge below the folded tip, whose own shaded end is that seam), not the
    # folded tip: skipped (FingertipTracker._seam_above). Measured on the renders: the seam
    # under the thumb candidate was 0.30-0.56 of its centre's level (TI s0/s1 right, TIM s1
    # right); tracker only, final index tip: TI s1 right 10.0 -> 2.4 px, TIM s1 right
    # 12.3 -> 6.2, TI s0 right 16.3 -> 9.3 (the bright end above the tip wins then).
    # 0 = off (see fold_settle_stay for the bench numbers)
    fold_bright_seam: float = 0.0
    # ... and a folded tip's settle search (fold_settle_r) takes no lower bright end while a
    # dark end is still found within 0.7 tip radii of the folded tip, pointing down (its own
    # shaded cap, still there): IMR s1 left, the index folded correctly at frame 38 (0.9 px) was
    # moved 18 px down onto a bright end of the palm at frame 49; with it 0.9 px at the end.
    # Both on (fold_bright_seam 0.65; 0.6 measured the same on 6 fold movements): bench
    # movements (17 x seeds 0-2) 29 -> 32 of 51 (TI 0 -> 33 %, TMR 0 -> 33, TIMR 0 -> 67) but TIM
    # 67 -> 33 (seed 1: the index's two views now differ, the left 4 px, the right 6 px above
    # its shaded cap, where both were 10 px low before: index_mcp_fe 15.1 deg off); held-out
    # seeds 3-5 (TI TM IM IR MR TIM TIR IMR TMR TIMR CH) 5 -> 5 of 33; --vary-look --noise 8
    # (same 11, 2 seeds) 5 -> 5 of 22 (TM 0 -> 50 %, TI 50 -> 0); the real video unchanged (79.1 %
    # all four, 71.7 % no flag). Off by default: a row lost either way. With fold_settle_stay
    # alone no bench row changed (TI, IMR, M, IM x seeds 0-2). Tried and dropped: the found
    # dark end near the folded tip taken as its running-mean measurement (IM 33 -> 67, IMR
    # 0 -> 33, but TIM, TMR 33 -> 0, TIMR 67 -> 33 with the seam on)
    fold_settle_stay: bool = False
    # beyond the paper ("refined", dark background; issue #3/#6 "the lowest end wins"): the bright
    # end that wins a fold search with a dark seam above it (within 0.25..fold_seam_reach_r tip
    # radii up the finger's axis, below fold_seam_frac of the end's level) is the surface below
    # the folded tip (the thumb across the palm), and the seam is the folded cap's shaded
    # underside: the tip is placed fold_seam_place tip radii above the seam's lower edge instead
    # (FingertipTracker._seam_place; the numbers there). 0 = off. With fold_seam_centre and
    # fold_seam_hold, measured (bench movements, 640x480): seeds 0-2, 17 movements 29 -> 31 of 51
    # (TI 0 -> 67 %, TIMR 0 -> 33, TIM 67 -> 33: seed 2's index 14.4 -> 20.0 mm although its right
    # view went 13.8 -> 5.0 px, its lateral 4.7 px left, the cap's sides not found); held-out
    # seeds 3-5 (TI TM IM IR MR TIM TIR IMR) 5 -> 7 of 24 (TI 0 -> 67), no row lost;
    # --vary-look --noise 8 (same 8, 2 seeds) 5 -> 6 of 16 (TM 0 -> 50), none lost. The tracker's
    # final index on TI seeds 0-2: right view 16.3 / 10.0 / 15.8 -> 1.1 / 1.4 / 2.8 px, left
    # 5.9 / 10.8 / 5.3 -> 5.9 / 0.7 / 5.3 (the left's two: the cap's own end, its true centre
    # hidden by the thumb in front, 4.5-5.5 px across). Not on a wall (dark background only)
    fold_seam_place: float = 0.8
    fold_seam_frac: float = 0.65
    fold_seam_reach_r: float = 1.6
    # ... and then centred across the axis between the cap's side edges, measured
    # fold_seam_centre_up tip radii above it (FingertipTracker._seam_centre)
    fold_seam_centre: bool = True
    fold_seam_centre_up: float = 0.3
    # ... and a folded tip so placed has no settle search (fold_settle_r) until it is found folded
    # again: it lies on the surface below, and the lowest end found below it is that surface's
    fold_seam_hold: bool = True
    # beyond the paper ("refined", off): a folded tip's dark rounded end found on the upper edge of
    # its shaded cap (the seam where the lit middle phalanx above meets it) is put at the cap's
    # centre along the finger's axis: the mid-point of the cap's two ends (where the level rises
    # half way back to the lit surface above and below), when the cap is 1.2-3 tip radii long;
    # a point already at the centre does not move (FingertipTracker._cap_centre). Measured over
    # the fold movements x seeds 0-9, the last 5 frames: folded tips 4-8 px off lean toward the
    # knuckle (36 up / 12 down, median +3.8 px), the renders showing the point on the cap's top
    # (TIMR s4 right index +7.3 px -> 0.2). On: that bias goes (median +0.35 px, 24 up / 19
    # down) but more tips go wrong toward the palm (|e| >= 8 px along it 23 -> 32, tips within
    # 15 px 315 -> 299 of ~358, median |e| 2.55 -> 2.86 px): off. Moving only a point found on the
    # cap's upper edge (-0.2..0.4 radii) changed almost nothing (313 of 358 within 15 px).
    fold_cap_centre: bool = False
    # beyond the paper ("refined"): the thumb folding across the palm. Over the palm its tip cap
    # is as bright as the palm around it and marked only by the dark rim of its silhouette: in a
    # thumb window more than thumb_rim_fill on the hand, tips are also looked for as half-rings
    # of the tip radius in the rims' black-hat (Extractor.rim_tips), for the thumb only, on the
    # dark background only (the wall's skin map has no shading rims). Measured (bench_tracker
    # --noise 0,8 --seeds 0,1), thumb p95 px: T 68/68/129/131 -> 9/83/89/35, TIMR s1 tracked
    # 51-53 -> 100 %, but TI s0 noise 8 tracked 98 -> 77 %: not yet reliable (other rims of the
    # palm lure it once it misses a frame); the real video unchanged (78.7 %)
    thumb_rim: bool = True
    # speed (session 24, "refined"): > 0: the thumb's rim searches (Extractor.rim_tips: the thumb_rim
    # step and every thumb cap search, thumb.cap_tips) run on the window shrunk so that the tip radius
    # is this many px (INTER_AREA), half-rings of that radius; the peaks mapped back, not refined at
    # full scale. 0 = off: full resolution (the rim search is the costliest piece of the thumb's
    # tracking: 4.5 ms of a 25 ms frame). Measured (session 24): 5 px (the radius ~9 px at 640x480)
    # 0.882 of the pipeline's CPU (lockstep, six sequences), dark seeds 0-4 63 -> 55 of 66 (lost TIM
    # s0 s2 s3 s4, TM s0 s3 s4, T s3, TI s1; won TI s4); 4 px 0.853. The half-ring is 0.15 radii
    # thin, under a pixel at 5 px: on TM s0 / s3 the coarse best candidate lies > 2 px from the
    # full-scale one in 167 of 275 searches. Off.
    thumb_rim_work_radius_px: float = 0.0
    thumb_rim_fill: float = 0.5
    thumb_rim_score: float = 0.4  # a half-ring's least normalized correlation
    thumb_rim_mask: bool = False  # the background filled bright first (measured: T better at noise 8, worse elsewhere)
    thumb_rim_reach: float = 1.3  # ... and at most this many palm radii above the palm centre
    thumb_rim_gate_r: float = 3.0  # a rim candidate must lie within this of the thumb's prediction
    # ... and must have an outline of the thumb's body behind it: the stronger side outline's mean
    # black-hat at least this fraction of the set-up contrast (0 = no test). Measured on T seed 0:
    # the true caps 5-16 grey levels, the palm's rims that lured the thumb 0-3; but at 0.02 the
    # T* rows lost more (thumb final tips <=6 px 6 -> 1 of 54): off until the plain candidates it
    # leaves are handled
    thumb_rim_side_frac: float = 0.0
    # beyond the paper ("refined", dark background): the thumb's own search while its window lies
    # on the hand (handmimic.vision.thumb.follow): cap outlines on a black-hat with the background
    # filled bright and clipped at thumb_follow_clip of the set-up contrast, in a window of
    # thumb_follow_window_r tip radii around the predictions of up to thumb_follow_tracks tracks
    # of the tip; a candidate extends a track within thumb_follow_gate_r radii of its prediction,
    # a miss of thumb_follow_sigma_r radii costs 1, each 0.1 of half-ring score 0.1 x
    # thumb_follow_score_w; the cheapest track on the hand is the thumb. Measured (bench movements
    # --sequences 3, 640x480): T 0 -> 100 %, TM 0 -> 67 %, TIR 0 -> 33 %, TMR 0 -> 33 %, all 17
    # 23.5 -> 37.3 %, the rows without the thumb unchanged; the thumb's final 2-D point within
    # 3 px in 0 -> 13 of the 54 views of the 9 thumb movements x seeds 0-2 (gate 1.2/2.0: 13,
    # tracks 3/10: 10/11, clip 0.03/0.1: 12/9); --vary-look --noise 8 (8 movements x 2): 25 ->
    # 37.5 %; 1280x720 T/TM/TIM x 2: 0 -> 67 %; the real video (a wall) unchanged (78.7 %)
    thumb_follow: bool = True
    thumb_follow_clip: float = 0.05
    thumb_follow_window_r: float = 3.5
    thumb_follow_tracks: int = 6
    thumb_follow_gate_r: float = 1.5
    thumb_follow_sigma_r: float = 0.5
    thumb_follow_score_w: float = 5.0
    # beyond the paper ("refined", dark background, both views): the two views' thumb tracks made
    # to agree along the epipolar line where their winners disagree (handmimic.vision.thumb.
    # stereo_pick, run by the Pipeline). Off: measured (bench movements x seeds 0-19) TM 65 -> 25 %,
    # TI 55 -> 60, TIM 15 -> 10, TIMR 15 -> 10 (both views then agree on the occluder's outline)
    thumb_follow_stereo: bool = False
    # beyond the paper ("refined", dark background; vision/fold_cross.py, run by the Pipeline before
    # stereo): a long finger both views hold folded, its two points on each other's epipolar line
    # within fold_cross_r tip radii last frame, keeps that agreement: a point that jumps in one view
    # only (the settle search's lower end of another surface) goes back. 0: off. Measured (bench movements
    # --sequences 20, 640x480, against ad6162c): MR 65 -> 80 (s7 s10 s12), TMR 25 -> 30 (s8), IMR 65 -> 75
    # (s11 s17), M 85, R 85 -> 90 (s12), TIR 50: 75 -> 82 of 120, none lost. Without fold_cross.py's
    # pending rule 81 (IMR s1 lost: the two views' settle searches found the further curl 4 frames
    # apart); that variant on held-out seeds 20-25: 29 -> 30 of 36 (MR s20), off-default (--noise 8
    # --vary-look --distortion --principal-offset, seeds 0-2): 13 -> 13 of 18, the same rows. The
    # colour wall (the real video) never runs it (fold_cross.active: dark background only). The other
    # folding movements, seeds 0-9: TI 6, TM 5, IM 7, IR 10, TIM 4, TIMR 1 of 10 unchanged, CH 2 -> 1
    # (s2 lost: the middle 22.9 mm off, not examined). Held-out seeds 20-25 with the pending rule:
    # 29 -> 30 of 36, none lost.
    fold_cross_r: float = 0.6
    # (with fold_cross_r) such a pair off the line with no agreed pair to go back to: the view whose
    # point has no dark rounded end on its epipolar line in the other view takes the other's partner.
    # Off: on the failing seeds it fixed 2-D picks (TMR s13 ring right 20.7 -> 1.1 px, TMR s14 middle
    # left 16.3 -> 1.4, TMR s0 ring right 10.3 -> 2.5) but only IMR s19 passed (TMR s0 then failed
    # on the thumb, the others on joints); MR s5's true left tip is no dark end the search finds.
    fold_cross_repick: bool = False
    # (with fold_cross_r) a pair on the epipolar line counts as agreed only where it triangulates inside the
    # hand's depth band (the matcher's reference depth -60/+30 mm, repick's band): a folded tip on the line
    # at the wrong disparity (CH s2: the left middle 41 px along the row, 230 mm deep against the hand's
    # 345) is no agreement for hold to keep, and is re-picked like an off-line pair (fold_cross_repick).
    # With fold_cross_repick, CH TIMR TMR MR IMR seeds 0-13: 29 -> 28 of 68 (4 won, 5 lost; numbers in
    # vision/fold_cross.py); off by default
    fold_cross_band: bool = False
    # (with fold_cross_r) a jump that fold_cross.hold puts back is no pending proposal (the point both views
    # take once the other view jumps onto its line) when that view's settle search took a bright end on this
    # frame: the lower end of the palm below the folded cap, which the other view's own settle search then
    # also finds on the same line (R s10: the right view's bright end put back on frames 41-45, the left
    # view's dark end on the same row at frame 46, both 20 px below the ring tip, which never came back up:
    # the settle search only looks lower). Such a bright end cannot complete another view's proposal, and
    # when both views jump onto it at once both go back. Measured (evaluate_sequence on the benchmark's
    # renders, key off/on, same tree d767f0a+): I M R TI TM TR IM IR MR TIM TIR IMR TMR TIMR CH x seeds
    # 0-19: it acted in 23 of 300, won R s10 (ring 26.0 mm -> pass), lost none (221 -> 221+1; IMR s10
    # middle 18.2 -> 15.8 mm, still failing); held-out seeds 20-25 (the same 15, 90 sequences): acted in
    # 9, won IM s24 (index 18.0 mm -> pass), lost none. Off-default (the same 15 x seeds 0-2, --noise 8
    # --vary-look --distortion --principal-offset, bench movements): 62.2 -> 62.2 %, no row changed. The
    # wall (the real video) never runs fold_cross (dark background only). On by default
    fold_cross_pend_dark: bool = True
    # beyond the paper ("refined", dark background; vision/fold_id.py, run by the Pipeline after fold_cross,
    # before stereo): a long finger folded in one view only, whose other view's (unfolded) point lies within
    # fold_id_r tip radii of the epipolar line of an open neighbour's point while that neighbour's own point
    # there is off the line, and whose fold that view shows on the folded view's line: the other view's
    # filters are relabelled (the neighbour takes the point, the folded finger that dark end). 0: off.
    # Measured against 0 (the benchmark's renders): seeds 0-19 of the 14 folding movements won M s0 s18,
    # IM s3, TIR s4, TMR s18, lost none (70.6 -> 72.1 % overall); held-out 20-25 won IM s25, MR s21, lost
    # none; off-default (--noise 8 --vary-look --distortion --principal-offset, seeds 0-2) unchanged
    fold_id_r: float = 0.6
    # beyond the paper ("refined", dark background; vision/fold_agree.py, run by the Pipeline after fold_id,
    # before stereo; session 15): a long finger folded in one view only, whose fold end the other view's
    # fold search found this frame but has not confirmed (fold_confirm frames in a row at rest), is taken
    # as folded there when that end lies within fold_agree_r tip radii of the epipolar line of the folded
    # view's point and the pair triangulates inside the hand's depth band. 0: off. Measured (0.6, after 3,
    # against ad8eab6's verdicts, /tmp/s15/render_eval.py): off-default tuning pool_off2 seeds 3-9 (119) 89 -> 91,
    # +4 (TIMR s5 s7, TM s6, TMR s9) -2 (TIMR s6 ring 18.7 mm, TM s8 middle 15.2 mm: lucky passes lost, the other
    # view's point 40 px off before, 3-14 px now, where the one-ray solve from the good view had passed); held-out
    # pool_off seeds 0-2 (51) 37 -> 38 (+IM s0, none lost); dark seeds 0-19 of the 12 fold movements + I M R (300)
    # 262 -> 262, +1 (TIM s5) -1 (TI s19: the left index found folded mid-curl, 16-23 px above its tip; the right
    # view took an end on that wrong point's line and fold_cross then held the wrong pair); dark seeds 40-59 of
    # CH TIMR TIM TMR TIR (100) 67 -> 62, +1 (TIM s49) -6 (CH s50 s55, TIMR s50 s55 s57, TMR s48: mostly the fist,
    # where folded tips lie side by side along the epipolar lines); held-out 20-39 (same 15 movements, 300) 249 -> 250,
    # +3 (CH s37, TIMR s39, TMR s26) -2 (MR s27, TIR s34). It acts
    # on 30-55 % of folding sequences (OH, T: never). 0.4: off2 +3 -2 (TIMR s5 lost too). Off: losses on tuning
    fold_agree_r: float = 0.0
    # beyond the paper ("refined", dark background; vision/fold_taken.py, called in the fold search's candidate
    # loop, first find and settle; session 16): a fold end within fold_taken_r tip radii of another long finger's
    # point (index, middle, ring, little) that this view tracks as folded is that finger's: refused. 0: off.
    # Measured against 81c1203 (with fold_taken_column; numbers in the module docstring): tuning CH TMR TIMR
    # 0-19 + 40-59 77 -> 82 (+9 -4; 1.5 without the column test 79, +9 -7; 1.0 76), held-out 20-39 of the
    # same three 39 -> 37 (+1 -3), pool_off2 10 = 10, pool_off 3 -> 5; TIM TIR 40-59 + IMR TIM TIR MR IM IR 0-19
    # 140 -> 137 (-IMR s7 s16, MR s18). Off: losses on tuning and held-out
    fold_taken_r: float = 0.0
    # (with fold_taken_r) the end is refused only where it lies no nearer its own finger's column (the open-hand
    # axis line turned with the hand, moved with the palm centre) than the holder's: on its own column the holder
    # is the intruder. False: any end near a holder is refused
    fold_taken_column: bool = False
    # beyond the paper ("refined", dark background; vision/fold_rank.py, hook before the fold searches of
    # _track_points; session 17, foldrank): the fold searches of a view's long fingers (index..little) are gathered
    # first (every end each one passes, no state changed); where one finger's best end lies within fold_rank_r tip
    # radii of another finger's choice (its best end, or the point it keeps: every tracked long finger, folded or
    # folding), the ends of the fingers in that clash are assigned jointly (an exact search over their ends, a
    # folded finger's "stay", the others fixed; costs below). 0: off. Off: measured at 1.5 with the defaults below
    # against fd5e14f's verdicts (/tmp/s17/foldrank/reval.py, render_eval plus a count of the frames it acts on):
    # tuning CH TMR TIMR 0-19 + 40-59 78 -> 78 (+CH s59, TIMR s9 s48; -CH s19, TIMR s50, TMR s16; acts in 49 of
    # 120), TI TM TR IM IR MR TIM TIR IMR 0-19 + TIM TIR 40-59 193 = 193 (acts in 18 of 220: IM MR TIM IMR only);
    # held-out 20-39 of CH TMR TIMR IM MR TIM IMR 103 -> 104 (+2 -1), pool_off 12 -> 13, pool_off2 29 -> 28 (-TIM s3),
    # wall CH TMR TIMR 0-9 17 = 17 (module docstring). fold_rank_exempt true: tuning 78 -> 78 (+2 -2).
    fold_rank_r: float = 0.0
    # (with fold_rank_r) cost weights, in tip radii: an end's distance across from the finger's own open-hand
    # column times fold_rank_col, its own ranking's regret (how much worse its search ranks it than its best end)
    # times fold_rank_regret; a clash left in place costs fold_rank_clash (0: none may be left); for a first find
    # no end this frame costs fold_rank_none (0: not an option; 1.5 with regret 0.5 acted on 20-34 frames of most
    # CH sequences and lost CH 0-19 10 -> 7, +3 -6: a first find refused keeps the finger from folding at all,
    # CH s10's middle, where later fold_column parts the two folded neighbours)
    fold_rank_col: float = 1.0
    fold_rank_regret: float = 1.5
    fold_rank_none: float = 0.0
    fold_rank_clash: float = 1.5
    # (with fold_rank_r) a folded finger whose settle search is in a clash may stay where it is: its column there
    # plus this
    fold_rank_stay: float = 2.0
    # (with fold_rank_r) an end and a point kept by another finger do not clash where the end lies nearer its own
    # finger's column than the keeper's (fold_taken_column's test; the open-hand columns sit 1-1.5 radii off the
    # folded tips in many views, CH s59, TMR s16)
    fold_rank_exempt: bool = False
    # (with fold_rank_r) an end other than a finger's own best, within fold_rank_r radii of the thumb's point, counts
    # as a clash (alternatives on the thumb lying across the palm, CH s4's left ring); 45 of the 120 fist sequences
    # run: equal to false
    fold_rank_thumb: bool = False
    # (with fold_rank_r) the ends each finger brings to the joint search (its best by its own ranking)
    fold_rank_options: int = 5
    # (with fold_agree_r) the folded view must have held the fold at least this many frames (a view that finds
    # the end on the same frames confirms it itself within fold_confirm frames: only a lagging view is helped)
    fold_agree_after: int = 3
    # beyond the paper ("refined", dark background; vision/fold_line.py, run by the Pipeline after fold_id,
    # before stereo, with a stereo solver): a finger both views hold folded whose point in ONE view lies
    # nearer another finger's projected fold line (calibrated chain, held palm) than its own by more than
    # fold_line_r tip radii is re-found in that view on the good view's epipolar line (a dark rounded end
    # nearest its own fold line). 0: off. Numbers in the module docstring
    fold_line_r: float = 0.0
    # (with fold_line_r) where the captured view shows no dark rounded end there: the good view's patch
    # correlated along its epipolar line where the finger's own fold line is the nearest; the best place at
    # NCC >= fold_line_ncc is taken. 0: off
    fold_line_ncc: float = 0.0
    # beyond the paper ("refined", dark background, with fold_cross_r; vision/fold_column.py, run by the
    # Pipeline after fold_id, before stereo): two neighbouring long fingers folded in one view whose points
    # lie within fold_column_r tip radii of each other across the hand (one finger's column): the one
    # farther from its own open-hand axis line moves to a dark rounded end across from the other by the
    # open hand's column spacing, on the epipolar line of its point in the other view (if that end is
    # where it already is, the other finger is tried). 0: off. Measured (1.0 against 0, the benchmark's
    # renders): TMR MR IMR TIM IM TIMR CH x seeds 0-19 (124 rendered) acted on 23, won TMR s6, MR s18,
    # IMR s19, TIM s4, lost none; held-out 20-25 of the same 7 (42) acted on 5, no verdict changed;
    # off-default (--noise 8 --vary-look --distortion --principal-offset, seeds 0-2, the same 7): MR s1
    # won, IM s1 lost (a lucky pass: without the check the left index and middle are 32.5 / 34.8 px off;
    # with it 5.3 / 0.1 px, the tips 12.5 / 8.1 -> 9.8 / 4.5 mm, but index_pip_fe 11.3 -> 16.2 deg).
    # The colour wall (the real video) never runs it (dark background only). On by default
    fold_column_r: float = 1.0
    # (with fold_column_r; session 12) the ring and the folded little finger (tracked, not reported) are
    # checked as a third neighbour pair: in the fist the ring's settle search ends on the little's cap
    # (CH s11's left view: both points on the little's tip). When the little is judged the intruder its
    # tracked point moves (it lures the ring's filter otherwise). false: the two pairs of session 9.
    # Measured (true against the start tree 5e2447b's verdicts, evaluate_sequence on /tmp/pool): CH + TIMR
    # seeds 0-19 and 40-59 (61 of 80 run), acted on 10 (CH s2 s10 s12 s43 s45 s49 s53 s57 s59, TIMR s4),
    # won CH s59, lost CH s49 (ring 19 mm) and TIMR s4: off. CH s11 itself is not fixed: its right ring
    # is 79 px off and unfolded, so the epipolar search from it finds nothing
    fold_column_little: bool = False
    # beyond the paper ("refined", dark background; vision/fold_distal.py, run by the Pipeline after
    # fold_column; session 12): in the fist (index, middle and ring folded in a view) a folded tip held on
    # the middle phalanx's end, above the DIP crease, moves down onto the distal phalanx when the grey
    # profile down its axis shows crease, darker segment and end line (within fold_distal_r tip radii
    # past the crease; steps of fold_distal_dip grey levels), to fold_distal_inset radii above the end
    # line. 0: off. Measured (3.0 against the start tree 5e2447b's verdicts, evaluate_sequence on the
    # renders; every move it made on a tuning seed, checked against the truth, took the point from 10-26 px
    # to 1-4 px): tuning CH TIMR 0-19 + 40-59, IMR 0-19 (100) acted on 13, won CH s1 s45, TIMR s9, lost
    # CH s6 (the ring, moved 18.1 -> 3.3 px at frame 36, is dropped in both views on the last frame) and
    # TIMR s51 (the middle 17.4 -> 1.7 px; the index's right point then 8.7 px off instead of 7.5: 16.9 mm);
    # held-out 20-39 of the same three (60) acted on 12, won CH s26, TIMR s39, IMR s33, lost TIMR s22
    # (the middle), IMR s37 (middle PIP); off-default CH TIMR IMR 0-2 acted on IMR s0, no verdict changed.
    # fold_distal_after 4 (later moves only) lost the wins (CH s1, TIMR s9 then never act). With
    # fold_one_view "both" as well: CH + TIMR 0-19 and 40-59 52 -> 55 of 80 (+7 -4, the union of the two
    # keys' wins and losses). Session 13 (fist helper, on dea14ef + fold_distal_clear_r 0.6 and
    # fold_distal_end_dip 20, /tmp/s13/fist/ev.py = evaluate_sequence with the moves logged, against
    # /tmp/s13/base_*.jsonl): tuning CH TIMR 0-19 + 40-59 (80) 52 -> 55 (acted on 13; won CH s1 s45 s59,
    # TIMR s9; lost TIMR s51: its index, never moved, 14.9 -> 16.9 mm, the right view's index drifting
    # 7.5 -> 8.7 px off after the right middle moved (its 3-D 10.0 -> 1.6 mm); how the middle's point
    # reaches the index's fold search was not found), IMR 0-19 20 -> 20 (acted
    # on s0 s1 s3); held-out CH TIMR IMR 20-39 (60) +2 -2 (won CH s26, TIMR s39; lost TIMR s22, IMR s37:
    # not looked at, held-out); off-default CH TIMR IMR 0-2 equal (acted on IMR s0). Still off
    fold_distal_r: float = 0.0
    fold_distal_dip: float = 25.0
    fold_distal_inset: float = 0.85
    # ... only once the finger has been folded (the tracker's fold found) for this many frames (0: at once)
    fold_distal_after: int = 0
    # ... and not onto a spot where another tip of that view (its reported point; the little: its filter)
    # lies within this many tip radii (0: no check). Why (session 13): CH s6's left ring, held one phalanx
    # high, moved at frame 36 onto its distal phalanx (18.1 -> 3.3 px), where the left middle's filter
    # already sat (1.5 px away; the middle 19.7 px off its own tip): the two merged, the middle was
    # dropped, re-found there at frame 45, and the merge then dropped the ring (no 3-D ring at the end)
    fold_distal_clear_r: float = 0.6
    # the end line's depth below the distal segment (grey levels; 0: fold_distal_dip). Session 13: the
    # profiles of every fist frame of CH TIMR 0-19 + 40-59 (6386 tips, /tmp/s13/fist/collect.py, ana.py):
    # of 121 tips held 1.3-3 radii high, 52 moved at 25 and 84 at 20 (18 px -> 3.3 px median), one point
    # already right moved off (TIMR s58's left middle 2.2 -> 15 px, the verdict still passes); with
    # fold_distal_r 3: tuning CH TIMR 80 +1 (CH s59; acts added on CH s58 s59, TIMR s6 s42 s58), none lost
    fold_distal_end_dip: float = 0.0
    # beyond the paper ("refined", dark background; vision/fold_end.py, run by the Pipeline after
    # fold_distal; session 13): outside the fist (a view where index, middle and ring are not all
    # folded), a folded tip whose grey profile down its axis shows the end line on the palm (its darkest
    # level over 0.2-2 r, fold_end_dip grey levels below the point's, a rise of fold_end_rise after it)
    # fold_end_min_r to fold_end_r tip radii below it is reported fold_end_inset radii above that line
    # (reported points only; the filter keeps the cap). 0: off. Measured (2.0 against the start tree
    # dea14ef's verdicts; /tmp/s13/pairs2d/ev.py = evaluate_sequence with the config, acts logged): on the
    # last frames of IM IR MR TIM TIR seeds 0-19 and TMR s0-2 (402 folded tips outside the fist) the
    # 94 it moves go from 0.49 to 0.24 tip radii off (mean), none 0.15 r worse; every verdict loss below
    # still had its 2-D better in the moved views but one (TIM s58: the middle already 14 px off on
    # another surface, moved to 20). Tuning (0-19 of the 15 fold and single
    # movements, 40-59 of CH TIMR TIM TMR TIR; 400, acted on 344): won CH s59, IR s17, TI s6, TIR s0 s44
    # s57, TMR s14 s42 s56, lost IM s12 and TIM s11 (the index's 2-D 1 px off in both views, its two-ray
    # fold solve 9.5 mm deep, PIP 97.6 against 81: the fold prior, not the point), TIM s58, TIR s11 (the
    # right ring 21.6 px off; the left one moved onto its epipolar line, the wrong pair accepted). Held-out
    # 20-39 of the same 15 (300, acted on 246): won IM s21, IR s35, R s35, TI s32 s38, TMR s28, lost IM
    # s25 (the open ring 79 mm off). Off-default (51, acted on 33): equal. Off
    fold_end_r: float = 0.0
    fold_end_min_r: float = 1.0
    fold_end_dip: float = 30.0
    fold_end_rise: float = 25.0
    fold_end_inset: float = 0.9
    # ... only for a finger both views move (a one-view move can bring a wrong other view onto its line).
    # Measured on fold_end's 9 tuning wins and 4 losses only: keeps the wins IR s17, TIR s57, TMR s14 s56,
    # loses CH s59, TI s6, TIR s0 s44, TMR s42; of the losses wins back TIM s11, TIR s11: off
    fold_end_both: bool = False
    # ... and no one-view move (the other view's point not moved) of a finger whose two points before the
    # move lie more than this many (left) tip radii off each other's epipolar line (0: no check). Aimed at
    # fold_end's TIR s11 loss; measured (session 13, helper combo, /tmp/s13/combo/ev.py, full runs with
    # fold_end_r 2.0, the blocked moves logged) at 1.0 on fold_end's 13 wins/losses + IM 0-15: it acts on
    # 22 of 29 (the one-view moves' pairs lie 2-13 radii apart: the other view is mostly the wrong one
    # there), wins back nothing (TIR s11's ring moves that make the wrong pair agree start < 1 r off; it
    # blocks only 2 frames) and loses fold_end's TI s6 win (index moves 12 r apart): off
    fold_end_epi_r: float = 0.0
    # beyond the paper ("refined", dark background): the thumb's cap re-found after a folding
    # finger passed over it (handmimic.vision.thumb_refind: a thumb over the palm whose held point
    # is a cap facing back or up moves to the best cap nearby facing across, inside the hand,
    # newly arrived, seen two frames running). Off: measured (bench movements x seeds 0-19) TI 70
    # -> 80 %, TM 55 -> 70, TIR 50 -> 45; held-out 20-25 TI/TM/TIR 67/50/67 -> 67/67/67;
    # off-default TI/TM/TIR 67/67/33 -> 67/33/67; TR 100 -> 95 (numbers in the module docstring)
    thumb_refind: bool = False
    thumb_refind_palm_r: float = 2.0
    thumb_refind_window_r: float = 8.0
    thumb_refind_face: float = 0.5
    thumb_refind_own_face: float = 0.0
    thumb_refind_score: float = 0.45
    thumb_refind_dist_w: float = 0.03
    thumb_refind_inner_r: float = 0.8
    thumb_refind_arrive: float = 0.1
    thumb_refind_arrive_frames: int = 10
    # thumb_refind's occluder gate (0 = none): the re-find acts only while a long finger's tracked
    # point (not lost) lies on a line through the thumb's held point (within this many tip radii
    # across the hand, thumb_refind_occluder_up along it), and takes only a cap at least a tip
    # radius past that finger on its little-finger side, no other finger between (the thumb come
    # out from under it). Off: with it (1.5) seeds 0-19 TI 70 -> 80, TM 60 -> 75, TIR 60 -> 65,
    # TIM 30 -> 30, TR 100 -> 95 (s3); held-out TI 83 -> 67 (s20), TIM 50 -> 67 (module docstring).
    thumb_refind_occluder_r: float = 0.0
    thumb_refind_occluder_up: float = 6.0
    # beyond the paper ("refined", dark background; session 9): the thumb re-found while both views'
    # held thumb points triangulate to a point the calibrated thumb chain does not reach (IK residual
    # > thumb_unreach_mm; handmimic.vision.thumb_unreach, Pipeline hook after thumb_refind_stereo): a
    # pair of caps over the palm (thumb_unreach_window_r palm radii around its centre) facing across,
    # on each other's epipolar line, reached within thumb_unreach_reach_mm and thumb_refind_stereo_lift_mm
    # above the palm, seen two frames running, becomes both views' points; thumb_unreach_lost: a view
    # whose thumb is lost takes part (its caps alone; a re-found pair restarts its filter).
    # Off by default: measured (evaluate_sequence on the benchmark's renders, the same tree with the
    # keys off = the 20-seed table) with thumb_unreach and thumb_unreach_lost on: seeds 0-19 of T TI TM
    # TR TIR TIM TMR TIMR CH IMR won TI s16, TM s11, TIM s3 s9 s10 s19 (TIM 40 -> 60 %, TI 80 -> 85,
    # TM 75 -> 80), lost none; held-out 20-25 (no T/TR renders) won TI s22, TIM s20, lost none;
    # off-default (--noise 8 --vary-look --distortion --principal-offset) TI TM TIR TIM x 0-2 won TIM
    # s2, lost TM s1 (the case thumb_refind_stereo_partner lost: the right view re-found, the left
    # cap +4.8/+4.3 px off, the IK's two-ray solve takes the left ray, 38.1 mm). Without
    # thumb_unreach_lost the same but TIM s10 (its right view's thumb lost from frame 37). On the merged
    # session-9 tree (fold_column, still_coast_grey on), TI TM TIM TIR x 0-19: 53 -> 59 of 80, the same
    # six won, none lost. With both on by default, `bench movements --seed 20 --sequences 6` lost TR s21,
    # s23, s24 (won TI s22, TR s22, TIM s20): the thumb opposing the ring is 40 px off in both views
    # anyway (a lucky 14.5 mm pass), and the re-find picks another wrong cap pair that the chain reaches
    # (TR s21: 43 px, 30.6 mm). Held-out net -1, off-default net 0: off in session 9.
    # Session 10: on, with thumb_unreach_ring_deg (below; the TR losses came with the ring folded).
    # evaluate_sequence on the /tmp/s6 renders, this tree with both keys off vs on: seeds 0-19 of TI TM
    # TR TIM TIR TMR TIMR CH won TI s16, TM s11, TIM s3 s9 s10 s19, lost none (it acts in 25 of 160
    # sequences, none with the ring folded); held-out seeds 20-39 of the same eight won TI s22 s34,
    # TM s33, TIM s20 s27 s35 s39, lost none (acts in 22 of 160: TI TM TIM only; TR s21 s23 s24 kept);
    # off-default TI TM TIM TIR TR TMR TIMR CH x 0-2 won TIM s2, lost TM s1, where the re-find is right
    # (frame 42: the right view 20.4 -> 1.6 px, the pair 3.7 mm from the truth) and the thumb fails
    # downstream (from frame 47 the left view's noisy point 6.5 px off, +4.8 px along the epipolar
    # line: the stereo tip is unreachable and the ray solve ends 38.6 mm off, where the baseline's
    # right point, 14.6 px off across the epipolar line, happened to give 10.4 mm). T 0-29, IM IR MR
    # IMR 0-39: verdicts unchanged (acts in T s6 s13 s26 only)
    thumb_unreach: bool = True
    thumb_unreach_mm: float = 12.0
    thumb_unreach_reach_mm: float = 5.0
    thumb_unreach_window_r: float = 1.6
    thumb_unreach_inner_r: float = 0.0
    thumb_unreach_lost: bool = True
    # session 10 (thumb_unreach's guard): no re-find while the previous frame's solve has the ring folded
    # (its MCP + PIP flexion above this many degrees; 0 = no gate; 40 = thumb_hidden's fold angle): the
    # thumb crossing the palm then ends under the folded ring (hand/thumb_hidden.py), so no cap over
    # the palm is its tip. Held-out TR s21 s23 s24 were re-found on a wrong cap pair the chain reaches
    # (30.5-38.6 mm off in 3-D) with the ring folded (measured numbers: thumb_unreach.py)
    thumb_unreach_ring_deg: float = 40.0
    # session 22 (thumb_unreach's second trigger; frames, 0 = off; 3 by default, the lead: held-out
    # 20-39 +2 (T s34, TM s25) -0, dark 0-19, off-default and fresh TM/TIM 40-59 +0 -0): the re-find also runs
    # while a view's thumb.follow winner has coasted (no cap measured on it) for this many frames
    # running, whether or not the held pair is reachable (the thumb's tip lost in that view, its track
    # drifting over the palm); the same candidates, pair tests and ring gate. Measured numbers:
    # thumb_unreach.py's "Session 22" paragraph.
    thumb_unreach_coast: int = 3
    # session 22 (off): thumb_unreach's options also hold each view's thumb.follow candidates (not
    # only its caps facing across), each paired only with the other view's cap (never a held point nor
    # another follow candidate). Measured numbers: thumb_unreach.py's "Session 22" paragraph.
    thumb_unreach_follow: bool = False
    # session 23 (thumb_unreach's third trigger; tip radii, 0 = off): the re-find also runs while the two
    # views' held thumb points lie farther than this many tip radii off each other's epipolar line (the
    # two views hold different surfaces), whether or not their triangulated midpoint is a point the chain
    # reaches (held-out TIM s37 frames 49-69: the held pair 17.9 px = 2.3 radii off its line, its midpoint
    # 0-3.5 mm from a thumb posture, both views' true caps listed facing across). The candidates, pair
    # tests and ring gate are the plain trigger's. Measured numbers: thumb_unreach.py's "Session 23".
    thumb_unreach_epi_r: float = 0.0
    # beyond the paper ("refined", dark background; session 8): thumb_refind's search run in both
    # views at once by the Pipeline (handmimic.vision.thumb_refind_stereo): a re-find is a pair, a
    # triggered view's candidate with the other view's candidate or held point, on each other's
    # epipolar line (within thumb_refind_stereo_tol tip radii) and inside the hand's depth band, seen
    # two frames running; a one-view pick with no partner is no thumb. Uses the thumb_refind_* keys
    # (thumb_refind itself may stay off). On by default WITHOUT partners (reach 8 mm): seeds 0-19
    # 84 -> 90 of 120 on TI TM TIR TIM TR T (won TI s1 s18, TM s3 s12 s17, TIM s17 s18; lost TIR
    # s18), held-out and off-default unchanged. With partners (reach 5 mm): 84 -> 92, held-out TI/TR
    # 83 -> 100, but off-default TM 67 -> 33 (s1: good 2-D, the IK's one-ray solve takes the worse
    # view), so partners stay off; numbers in the module docstring.
    thumb_refind_stereo: bool = True
    thumb_refind_stereo_tol: float = 1.0
    # (thumb_refind_stereo) a re-found pair must triangulate within this many mm of a point the calibrated
    # thumb chain reaches (0 = no test); and the re-find runs only while the held pair lies farther than
    # thumb_refind_stereo_held_mm from every thumb posture (0 = no test)
    thumb_refind_stereo_reach_mm: float = 8.0
    thumb_refind_stereo_held_mm: float = 0.0
    # (thumb_refind_stereo) ... and lie at least this many mm above the palm's plane (wrist, index and ring
    # roots of the calibrated hand; 0 = no test): a thumb over the palm stands a thumb's thickness off it
    thumb_refind_stereo_lift_mm: float = 15.0
    # (thumb_refind_stereo) a triggered view's cap may also be found on the other view's candidates' or
    # held point's epipolar line (thumb_refind_stereo_partner), not only by its own search; off by
    # default (it lost off-default TM s1; with it on, reach 5 mm keeps out a pick on the thumb's body)
    thumb_refind_stereo_partner: bool = False
    # (thumb_refind_stereo; session 23, mm, 0 = off) while the held pair triangulates farther than this
    # from every thumb posture (one of the two held points is wrong, and which one is unknown), a re-found
    # pair must not keep either view's held point: a triggered view's cap paired with the other view's
    # held point may move the view that was right (TM s6 frame 45: the left view 1.1 -> 28.0 px, paired
    # with the right view's held point 24.8 px off; the held pair 18.5 px off its epipolar line, 33.8 mm
    # from every thumb posture). The held pair's repair is thumb_unreach's: only while it can run (on, its
    # ring gate open; without that gate TIMR s14 was lost). Measured at 12 on 440 sequences (T TI TM TIM TIR
    # TR TMR TIMR CH x 0-39, fresh TM TIM 40-59, off-default T TI TM TIM 0-9): +1 (TM s6) -0; module docstring.
    # On (session 23, the lead: no loss where it ran)
    thumb_refind_stereo_unreach_mm: float = 12.0
    # speed (session 9): thumb_refind's trigger (thumb_refind.trigger_caps, run by thumb_refind_stereo in
    # both views every frame) first decided on a small crop around the held point, the whole window's
    # half-rings computed only when the crop's own peak picking says it fires (thumb_refind._cannot_fire;
    # False: only the crop's exact test, no local peak picking). The same trigger decisions in every call
    # measured (docstring of _cannot_fire); the pipeline's records the same
    thumb_refind_trigger_local: bool = True
    # beyond the paper ("refined", dark background; session 14, vision/thumb_column.py): thumb.follow
    # drops the cap candidates lying on a long finger's own column -- within thumb_follow_column_r
    # tip radii across the line through its predicted tip along its open direction, from _down radii
    # below the tip to _up radii above it (a folding finger's knuckle, seen end-on, is a half-ring as
    # good as the thumb's cap: TM s5 left, TM s16 right, knuckles 0.01-0.25 radii across the folded
    # middle's line, 1.7-4.9 above its tip). 0 = off. OFF: 1.0 dropped TIM s45's true cap (it rests on
    # the folded middle, 0.37-0.47 radii across, 3.9 above). thumb_follow_keep: thumb.follow keeps last
    # frame's winning track (its extension by a candidate) unless another is cheaper by more than this
    # (cost units; 0 = off): two tracks at rest on caps converge to 25 x their score difference apart,
    # so a still palm mark 0.02-0.05 above the resting cap takes the thumb (TM s16 right f45, TIM s6
    # left f57). OFF. Measured (render_eval, tuning: seeds 0-19 of T TI TM TR TIM TIR TMR TIMR CH and
    # 40-59 of CH TIMR TIM TMR TIR, 280) with column 0.3 + keep 1.5: 214 -> 213, +10 (CH s58, TIM s42,
    # TIMR s43 s48, TM s16, TMR s0 s1 s45 s50 s56) -11 (CH s0 s43 s47 s49 s55, TIM s53, TIMR s10 s41
    # s57, TIR s51, TM s3). On those 21 cases alone: keep alone +5 -4 (CH s0 s55, TIM s53, TM s3 lost),
    # column alone +6 -7 (CH s43 s47 s49, TIMR s10 s41 s57, TIR s51 lost); both only while the view's
    # ring is not folded +4 -6. Held-out (20-39 of the nine, 180) 139 -> 139, +5 (CH s30 s35, TI s38,
    # TM s25, TR s37) -5 (CH s22, TIM s35, TIMR s30 s33 s38); off-default (0-2) +1 (CH s0) -1 (TIMR s1).
    # The losses are mostly other fingers (the thumb's winner takes a folded finger's proposal in the
    # fist), not the thumb.
    # beyond the paper ("refined", dark background, two views; session 21, vision/thumb_knuckle.py, Pipeline
    # hook after thumb_unreach): a view's thumb within thumb_knuckle_r tip radii of a folded index's or
    # middle's PIP knuckle (the previous solve's PIP joint projected; the finger's MCP + PIP above
    # thumb_knuckle_fold_deg, the ring's under thumb_unreach_ring_deg) is moved to a thumb cap within
    # thumb_knuckle_window_r radii of the knuckle, off it, that pairs with the other view (epipolar line,
    # depth band; thumb_refind_stereo's _tol). 0 = off. The sub-keys' reasons are in the module docstring.
    # Measured with 1.0 (session 21, full runs of the kept pools, against main aacd20f's verdicts):
    # dark 0-19 of T I M IM MR IMR IR TI TM TIM TIR TMR TIMR CH 244 -> 244 of 280 (+0 -0; it acts in TM s5
    # only: thumb 45.4 -> 18.2 mm, still a failure); held-out 20-39 of the same 14: 231 -> 234 of 280 (+3
    # -0: TM s20 s22 s26, thumb 28.1 / 29.1 / 23.7 mm -> under 15; it acts nowhere else); the noise-free
    # wall 0-9 of the 14: 109 -> 109 of 140 (it never acts); fresh TM and TIM seeds 40-59 (rendered for
    # this check) 26 -> 26 of 40 (+0 -0). The held-out wins were among the cases its sub-keys were chosen
    # on (the brief's failure list), so that pool is no longer blind for it. Not run: OH R TR, walloff,
    # off pools; the real video is a colour wall (the dark-background gate, as thumb_refind_stereo's).
    # On by default since session 21 (the lead's call: no loss on any of the 740 sequences run, +3, and
    # confined to dark two-view folds of the index or middle with the ring open).
    thumb_knuckle_r: float = 1.0
    thumb_knuckle_fold_deg: float = 50.0
    thumb_knuckle_window_r: float = 4.5
    thumb_knuckle_away_r: float = 2.0
    thumb_knuckle_frames: int = 6
    thumb_knuckle_hold: bool = True
    thumb_knuckle_both: bool = True
    thumb_knuckle_reach: bool = False
    thumb_knuckle_beyond: bool = False
    thumb_knuckle_body: bool = True
    thumb_knuckle_on_hand: bool = True
    thumb_knuckle_tip: bool = False
    thumb_follow_column_r: float = 0.0
    thumb_follow_column_up: float = 6.0
    thumb_follow_column_down: float = 1.0
    thumb_follow_keep: float = 0.0
    # thumb_follow_birth (session 7, None = off): a cap over the palm (a window of
    # thumb_follow_birth_r palm radii around the palm centre) far from every track starts a
    # new track costing this much (thumb.follow, thumb._births; its tests in its docstring),
    # while the index or middle is folded in this view and the ring is not (_both: the index
    # AND the middle). Off: measured with 6.0 (bench movements, 640x480, against ad6162c),
    # seeds 0-19: TIM 30 -> 45 % (the thumb fixed in seeds 3/8/9/10/17/18/19, broken in 7),
    # T 100 -> 100, TI 70 -> 60 (seeds 14, 19: the thumb 26-31 mm), TM 55 -> 55, TIMR 20 ->
    # 15 (seed 19), CH 15 -> 10 (births before the ring folds); held-out seeds 20-25: TIM 50 ->
    # 50, TI 67 -> 83, TM 50 -> 33 (seed 23), T 100, TIMR 0, CH 33 unchanged; off-default
    # (seeds 0-2, noise 8, other look and lens): TIM 0, TIMR 0, CH 0, T 100, TI 67, TM 67, all
    # unchanged; _both: TIM 30 -> 35, TI 70 -> 70. The births that win wrongly are caps of the
    # palm's own outline (TI/TM) where a track was right; the remaining TIM thumbs are right in
    # one view and wrong in the other (s11, s13) or lost in both (s5).
    thumb_follow_birth: float | None = None
    thumb_follow_birth_r: float = 1.5
    thumb_follow_birth_frames: int = 6
    thumb_follow_birth_arrive: float = 15.0
    thumb_follow_birth_reach: float = 0.75
    thumb_follow_birth_side: float | None = 0.0
    thumb_follow_birth_inside: float = 1.0
    thumb_follow_birth_both: bool = False  # births only while the index AND the middle are folded
    # beyond the paper ("refined"): the palm centre (and so the wrist point, §3.1's fifth point)
    # measured by matching the set-up silhouette of the lower palm and wrist (the hand mask,
    # normalized correlation, translation only) within palm_search_r palm radii of its prediction,
    # instead of the centre of the mask's distance-transform plateau, which is flat along a palm
    # running into the wrist and wandered by up to 0.5 palm radii as fingers folded over the
    # palm (R seed 0: +-15 px on a still hand); a match below palm_match_score falls back to it
    palm_match: bool = True
    palm_search_r: float = 0.5
    palm_match_score: float = 0.6
    # session 10, off (measured below: it loses): the palm match on a pixel grid that does not move with
    # the prediction. The silhouette is resampled by 16 / palm radius (0.29 in TIMR seed 0's right
    # view, 3.4 px a sample) over a box that starts at the prediction's floor, so the measured
    # centre depends on where the box starts: on a still image the right view's palm cycles
    # between y 280.6 and 282.5 px every frame (prediction 283.7 -> box from 234 -> 280.6 ->
    # prediction 279.4 -> box from 229 -> 282.5) and everything following the palm with it. On:
    # the resampling step is a whole k = ceil(palm radius / 16) px (block means), the search box
    # starts on a multiple of k, so a still image gives the same samples and the same centre.
    # Measured (render_eval.py against the start tree's defaults): session 10 CH TIM TIMR TMR seeds
    # 0-9 +4 -5; session 11 CH + TIMR s40-59 22 -> 15 of 40: +4 (CH s50, TIMR s43 s48 s57) -11 (CH
    # s44 s47 s49 s55 s57, TIMR s49 s50 s51 s52 s55 s56). With k = floor(palm radius / 16) instead
    # (finer than the off-grid match) CH s40-50 +0 -3 (s42 s43 s49). A null perturbation on the
    # same 40 (every fastmatch.match_stack correlation on its window grown by 8 px, reflected, and
    # cut back: the same pixels, other FFT blocks) flipped no verdict (7 of 40 with some decision
    # changed), so the losses are the palm's, not noise. Lockstep thread CPU (TIMR, CH, TMR s40,
    # load 8): with still_skip_grey 8 -3.0 % (the skip alone -0.2 %, the grid alone -1.6 %), the
    # still last 13 frames CH 41.3 -> 33.0, TMR 40.9 -> 36.7 ms. Off; held-out not run
    palm_match_grid: bool = False
    # beyond the paper ("refined"): a tip passed by a fast one (a finger folding past its
    # neighbour's tip, in front of it in an oblique view) stays where it is (see
    # FingertipTracker._passers_by): within pass_dist_r of a tip moving >= pass_speed_r radii per
    # frame, a tip at most half as fast takes no candidate beyond pass_keep_r of its prediction
    pass_check: bool = True
    pass_dist_r: float = 2.5
    pass_speed_r: float = 0.3
    pass_keep_r: float = 0.4
    # beyond the paper ("refined", dark background): a finger's own axis line. A proposal of
    # index..little (not folded) more than axis_check_r tip radii across from its finger's axis
    # line (the open hand's, moved with the palm and turned with the hand) and within
    # axis_near_r of a neighbour's line is that neighbour's: it is dropped (the filter coasts,
    # its fold search goes on). Judged only for a finger last seen coming down its axis at
    # >= pass_speed_r radii/frame (folding) and while the hand's turn estimate is within
    # axis_check_max_turn deg (with the thumb and two fingers folded it came from the two tips
    # left and read 38-69 deg: the lines were no guide). Without it, in the oblique right view the
    # folding middle's filter climbed the ring finger onto the ring's tip (M, IM, TM seed 0:
    # 131-152 px off; TM seed 0 then took the ring's filter for the folded middle, the ring
    # 104.6 mm off). Measured (tracker only, I, M, R, TI, TM, IM, IR, MR, TIM, TIR, IMR, TMR,
    # TIMR, CH x seeds 0-2 x both views, final tips, errors capped at 60 px): index/middle/ring
    # <= 8 px 55/65/70 -> 56/65/73 of 84, mean 9.1/10.1/7.3 -> 7.9/9.2/5.6 px (worse: IMR seed 0
    # ring right 25 -> 45, TIMR seed 0 middle right 6 -> 17, CH seed 0 index right 35 -> 41);
    # bench movements (17 x seeds 0-2) 25 -> 26 of 51 (TM 67 -> 100 %, no row lost; CH p95
    # 42 -> 54 mm), held-out seeds 3-5 (14 fold movements) 11 -> 11 of 42, --vary-look --noise 8
    # (2 seeds) 10 -> 11 of 28 (IM 50 -> 100 %); the real video (a wall) unchanged. The drops seen were 2.0-3.4 r from the own line and
    # 0.0-0.6 r from the neighbour's; those that hurt (a bad turn estimate, before
    # axis_check_max_turn and axis_near_r) 1.5-1.8 r and 0.8-1.1 r. Off by default: in M seed 0
    # rendered without anti-aliasing (tests/test_track_fold_fast.py, right view) the folding
    # middle's own tip crosses the ring's line as it passes in front of the ring's tip, its
    # proposals were dropped and it coasted 118 px above its folded tip (6 px without the
    # check); an opt-in until the own tip can be told from the neighbour's. 0 = off
    axis_check_r: float = 0.0
    axis_near_r: float = 0.7
    axis_check_max_turn: float = 20.0
    # beyond the paper ("refined", dark background): a finger of index..little coasting (no
    # candidate) this many frames in a row is looked for folded as a lost one is, anywhere on its
    # axis line over the palm (fold_lost_band), not only below its point: a tip curling toward
    # the camera fast (the oblique right view, 20 px/frame) is no tip to the extraction and its
    # filter coasted where the fold began, above the fold zone, until max_coast (M, IM, TM seed
    # 0: the middle 116-146 px off to the end). Only a finger last seen coming down its axis at
    # >= pass_speed_r radii/frame: a still tip coasting under pass_check found a folded
    # neighbour's end on its line (IM, TIM seed 0 right view: the ring 1 -> 60 px off). Off by
    # default: with axis_check_r it brought the right view's middle back (TM, IM, TIM seed 0:
    # 60+ -> 5.5-7.4 px; index/middle/ring final tips <= 8 px 56/65/73 -> 56/67/73 of 84 on the
    # 14 fold movements x seeds 0-2 x both views), but there the lost band's lowest bright end
    # lay on the palm below the shaded tip (M seed 0: 29.5 px) where the middle had sat on the
    # ring's tip, unflagged, and the stereo matcher had re-found it from the left view: bench
    # movements M 100 -> 67 % (seeds 0-2). 0 = off
    fold_coast_band: int = 0
    # beyond the paper ("refined"): a finger (not folded, not lost) that had no candidate last
    # frame is also looked for in a small window of coast_rescan_r tip radii (half-size) around
    # its prediction, extracted at full resolution. Its Kalman window grows while it coasts, is
    # resampled (work_scale 0.3 at ~8 radii) and holds another finger's brighter tip, whose peak
    # sets the relative threshold: a ring tip starting to fold (R seed 0, frame 30: score 0.52
    # against the middle's 0.68 x rel_threshold 0.75) was no candidate in its own window, the
    # filter coasted off the hand and the finger was lost for 3-9 frames mid-fold. Measured
    # (bench_tracker.py, 17 movements x seeds 0-1 x noise 0,4,8, 640x480): frames with all four
    # tips 96.0 -> 98.6 %, rows >= 99 % tracked 83 -> 94 of 102 (IR s0 noise 4: 83.6 -> 77.0 %:
    # a middle/ring merge later), rows meeting issue 3's three targets 27 -> 28 (the p95 <= 4 px
    # binds: folded and mid-fold tips 15-75 px off); 1280x720 seed 0 x noise 0,8: 97.5 -> 99.9 %,
    # rows >= 99 % 28 -> 33 of 34 (R noise 0 p95 5.5 -> 110 px). Dark background only (on the
    # real video, a wall, order-swapped frames 19 -> 41). Off by default: bench movements seeds
    # 0-2 58.8 -> 54.9 % (TM 67 -> 33, TIR 33 -> 0, TMR 100 -> 67, IM 33 -> 67: final ring and
    # thumb points; frames tracked TI 85 -> 100, TIMR 83 -> 100, MR 92 -> 100 %), held-out seeds
    # 3-5 41.2 -> 45.1 % (TMR, CH 0 -> 33), --vary-look --noise 8 (1 seed) 58.8 -> 47.1 % (MR, IMR
    # 100 -> 0). 0 = off
    coast_rescan_r: float = 0.0
    # beyond the paper ("refined"): two of index..ring merged (merge_dist_r, merge_frames): when
    # one lies more than merge_axis_r tip radii farther across from its own finger's axis line
    # (the open hand's tip place relative to the palm centre, along its direction, both turned
    # with the hand) than the other from its own, that one is the filter that slid and is dropped,
    # whatever their coasting counts (MR seed 0, noise 8: the folded middle placed on the ring's
    # folded tip, 28 px off, and the ring, coasting under it, was dropped). Measured with
    # coast_rescan_r 2.5 (bench_tracker.py, 17 x seeds 0-1 x noise 0,4,8): frames with all four
    # tips 98.64 -> 98.66 % (IR s0 noise 4 77.0 -> 78.7 %, no row worse); not measured on bench
    # movements or the real video: off by default. 0 = off
    merge_axis_r: float = 0.0
    # palm_match, fold_band, fold_lost_band, fold_min_contrast_frac, fold_static_r, fold_settle_r
    # and pass_check were built and measured on the paper's dark background (a lit hand, its
    # shading); on a wall (skin-chroma segmentation) they are used only with wall_refine.
    # Measured on the real video (a wall): all four tips on 78.7 % of frames without them,
    # 73.9 % with them (wall_refine: true)
    wall_refine: bool = False
    # the hand's segmentation on a wall in colour frames (segment.py): "chroma" (Cr - Cb against
    # the wall's) or "sat" (HSV saturation against the wall's, after a 1 px blur: the sharp
    # outline at full resolution that video's half-resolution, blocky chroma blurs, fingertips
    # fading out); with "sat" the refinements above run on that wall too (wall_refine_sat; it is
    # their palm_match that counts: without it the order flags went back up, 20 -> 57).
    # Measured on the real video (bench_tracker --real; means of runs started at frames 0, 3, 7;
    # "unflagged": all four tips and no swap check flagged; flagged: order + flex frames): the
    # previous default (chroma, no wall_keep_sense) all four 77.9 %, unflagged 65.3 %, flagged
    # 48 + 39 -> sat with wall_keep_sense 68.5 %, 63.7 %, 19 + 11; the video at 640x360: 68.8 / 59.7 % (32 + 47) -> 69.2 / 63.3 % (40 + 8);
    # with Gaussian noise sigma 8 added: 69.2 / 54.1 % (115 + 30) -> 79.7 / 68.8 % (47 + 32).
    # (Before the blur, without wall_keep_sense: sat without the refinements 68.8 / 59.3 %
    # (56 + 20), chroma with them 57.5 / 52.7 % (28 + 12).) "paper": always chroma
    wall_skin: str = "sat"
    wall_refine_sat: bool = True
    # on a wall ("refined"): an open hand found again must have the first one's chirality (which
    # end of the five fingers is the thumb, handinit.find_open_hand's sense) instead of the
    # larger-gap rule: on the real video a restart after the side view (frame 528) took the
    # little finger for the thumb, every tip one finger off until frame 542. Measured
    # (bench_tracker --real, the means of runs started at frames 0, 3, 7): all four and no swap
    # flagged 62.1 -> 63.7 %, flagged frames 40 -> 30; with Gaussian noise sigma 8 added 65.5 ->
    # 68.8 %. (Tried and dropped: a candidate tip must lie on the hand mask, as the off-hand test
    # asks of a tracked tip; it kept an index found on the wall panel's edge from coming back,
    # but with noise sigma 8 it fell 68.8 -> 43.3 % (and the same with 10 % of the box on the
    # mask instead of 30 %: its candidates off the mask there are not a fraction question))
    wall_keep_sense: bool = True
    # beyond the paper ("refined", a colour wall segmented by saturation): the lost thumb folded
    # across the palm (thumb.wall_fold, measured numbers there): its cap's half-rings (score >=
    # wall_thumb_fold_score) within wall_thumb_fold_reach_min..max of the open hand's thumb
    # reach around the middle of wrist and palm centre, wall_thumb_fold_low..high palm radii above
    # the palm centre, the one farthest across the palm; held, moved by caps within
    # wall_thumb_fold_gate_r radii, dropped after wall_thumb_fold_keep frames without one or when
    # its patch changes by > wall_thumb_fold_change grey levels; acquired only for a cap facing
    # across the palm (wall_thumb_fold_face), no other finger lost or folded
    # (wall_thumb_fold_others), the patch changed by >= wall_thumb_fold_arrive over
    # wall_thumb_fold_arrive_frames frames (the thumb came). Measured on the real video: all four
    # 79.1 -> 81.6 %, unflagged 71.7 -> 74.2 %, swaps 19 -> 19 (8 start/size/noise variants: 73.4
    # -> 74.4 %, swaps 26.9 -> 26.9); the synthetic renders (grey) never run it
    wall_thumb_fold: bool = True
    wall_thumb_fold_score: float = 0.44
    wall_thumb_fold_reach_min: float = 0.35
    wall_thumb_fold_reach_max: float = 1.1
    wall_thumb_fold_low: float = 0.2
    wall_thumb_fold_high: float = 0.9
    wall_thumb_fold_gate_r: float = 1.5
    wall_thumb_fold_keep: int = 8
    wall_thumb_fold_change: float = 30.0
    wall_thumb_fold_face: float = 0.2
    wall_thumb_fold_others: bool = True
    wall_thumb_fold_arrive_frames: int = 6
    wall_thumb_fold_arrive: float = 30.0
    # beyond the paper ("refined", a colour wall segmented by saturation): a lost folded finger
    # (index..ring) reported at its knuckle, the farthest reach of the hand mask from the palm
    # centre across its sector (vision/wall_fold.py, measured numbers there); its filter stays
    # lost, so the tracker's own path is unchanged. Real video from frame 0: all four 81.6 ->
    # 88.2 %, all_four_no_flag_pairs 64.7 -> 68.3 %, order swaps 19 -> 19; 8 variants: better
    # all four and pairs in each, swaps the same in each. wall_finger_fold_valley (off): also
    # the gap's low point where no rounded end shows (90.7 / 70.2 / 19; variants' swaps 26.9 -> 27.4)
    wall_finger_fold: bool = True
    wall_finger_fold_half: float = 0.75
    wall_finger_fold_side: float = 0.6
    wall_finger_fold_clear: float = 0.35
    wall_finger_fold_lo: float = 0.3
    wall_finger_fold_hi: float = 0.8
    wall_finger_fold_bump: float = 0.1
    wall_finger_fold_inset: float = 0.6
    wall_finger_fold_apart: float = 1.5
    wall_finger_fold_valley: bool = False
    wall_finger_fold_between: bool = True
    wall_finger_fold_gap: float = 0.6
    # beyond the paper ("refined", a colour wall segmented by saturation): when the hand mask's
    # outline shows exactly five extended fingertips in order around the palm centre, thumb..ring
    # are reported at their own tips (a held point near the tip, any label's, else the tip);
    # the filters keep what they hold (vision/wall_open_labels.py, measured numbers there).
    # Real video from frame 0: order swaps 19 -> 12, all_four_no_flag_pairs 68.3 -> 69.6 %; over
    # the 8 variants swaps fall and pairs rise in every one (mean 27.6 -> 21.1, 62.0 -> 63.4 %),
    # flex-wrong frames equal in every one; +3.3 ms CPU a frame (15.5 -> 18.8, lockstep). The
    # synthetic renders are grey: it never runs there
    wall_open_labels: bool = True
    wall_open_labels_span: float = 120.0
    wall_open_labels_bump: float = 2.5
    wall_open_labels_reach: float = 0.75
    wall_open_labels_gap: float = 0.5
    wall_open_labels_near: float = 1.5
    # wall_open_labels_reach_little: the little finger's climbed tip must lie this far out of its
    # open-hand reach instead (0 = wall_open_labels_reach). The little is never reported (it only
    # names the others by the order); on the real video's opening hand (527-528) its tip stands at
    # 0.72-0.74 of the open reach while thumb..ring stand at 0.80-1.04 (vision/wall_open_labels.py).
    # 8 variants (bench_tracker --variants), 0 -> 0.6: s0 lost 19 -> 18, pairs 75.8 -> 76.2 %;
    # r360 lost 77 -> 75; s7 527-528 index and middle back on their own tips; the other columns
    # and variants equal; 0 calls on 2455 grey-wall / dark pool frames
    wall_open_labels_reach_little: float = 0.6
    # wall_open_labels_opposed_bump: where no five-finger outline is seen, four peaks of this
    # prominence (tip radii) with the thumb's reported point across the palm (under
    # wall_open_labels_opposed_reach of the outline's reach on its ray, at least
    # wall_open_labels_opposed_clear tip radii from every tip; the index-middle gap at most
    # wall_open_labels_opposed_first_gap open spacings) name index..little, and index..ring
    # are reported there (real video 16-31 and 428-431: the thumb folded or low across the palm;
    # 0 = off; vision/wall_open_four.py). 8 variants (bench_tracker --variants) on top of
    # wall_open_labels_reach_little 0.6, 0 -> 1.5: n8s0 pairs 66.8 -> 67.3 % (coincide 27 -> 24),
    # every other column and variant equal; the points moved onto their own tips, looked at (s0 20-24
    # 429-430, s7 21 428, r360 428); 0 calls on 2455 grey-wall / dark pool frames
    wall_open_labels_opposed_bump: float = 1.5
    wall_open_labels_opposed_reach: float = 0.8
    wall_open_labels_opposed_clear: float = 3.5
    wall_open_labels_opposed_first_gap: float = 1.6
    # beyond the paper ("refined", a colour wall segmented by saturation): the thumb reported at
    # the hand outline's outermost bump on the thumb's side when that bump lies beyond every other
    # reported point by wall_thumb_peak_margin deg, reaches at most wall_thumb_peak_ratio of the
    # tallest other bump and at least wall_thumb_peak_min_reach of the thumb's open reach, and the
    # thumb's own point is elsewhere (an edge-on hand's thumb filter on the stacked fingers, real
    # video 556-577; vision/wall_thumb_peak.py). Reported point only, before wall_model_place.
    # Real video's 8 variants (bench_tracker --variants, lockstep), all four / pairs / swaps /
    # flex-wrong / lost, mean 87.8 / 69.1 / 13.75 / 46.4 / 75.0 -> 88.7 / 69.5 / 13.1 / 46.4 / 69.5;
    # no variant worse in any column (s0 94.5 -> 94.8 %, lost 34 -> 32; n8s0 82.3 -> 86.0 %; swaps
    # s11 10 -> 9, n8s0 10 -> 9, r360 10 -> 7); no added CPU (it reads wall_open_labels' rays).
    # The synthetic renders are grey (the stereo pipeline's frames): it never runs there
    wall_thumb_peak: bool = True
    wall_thumb_peak_margin: float = 10.0
    wall_thumb_peak_ratio: float = 0.8
    wall_thumb_peak_min_reach: float = 0.3
    # wall_thumb_peak_thin (vision/wall_thumb_peak.py thin_to_index; 0 = off): a thumb's bump
    # narrower than this many tip radii near its end is the index covering the thumb (edge-on):
    # the thumb is withheld and the index, where it has no point, reported there. On since
    # session 20 (colour walls only; 0 calls on grey / dark frames): on the real video it withholds
    # 11 thumb points that were WRONG (on the index's tip or the stacked fingers, 558-568; overlays),
    # at the price of 6 more lost frames on s0 (18 -> 24) and 1-5 on four other variants: a lost
    # frame holds the robot's posture, a wrong thumb drives it (numbers: wall_thumb_peak.thin_to_index)
    wall_thumb_peak_thin: float = 1.7
    # wall_thumb_peak_thin_hold: frames after such a bump the thumb stays withheld unless the
    # outline shows its own (wide) bump (0 = only the frame itself)
    wall_thumb_peak_thin_hold: int = 2
    # wall_thumb_peak_far_r (vision/wall_thumb_peak.py far_from_filter; palm radii, 0 = off): the
    # thumb reported at its own bump (wall_thumb_peak) that far or farther from the thumb's filter,
    # the filter farther out than the bump and not on the reported index, the bump at least
    # wall_thumb_peak_far_wide tip radii wide (the thumb's, not a long finger's): the filter sits on
    # a long finger and index..ring's labels are a finger off or on the wall (the real video's exit
    # from the edge-on view, 569-577, the 575 swap): index..ring withheld that frame, no model
    # placement; with wall_thumb_peak_far_reseat the thumb's filter is moved onto its bump and the
    # open hand looked for every frame until the tracker restarts. On since session 21 (colour
    # walls only; 0 calls on 40 grey-wall / dark pool sequences): s0 swaps 3 -> 2 (575), lost 24 =,
    # 570-577 tracked on their own tips instead of a finger off; the other seven variants equal
    # (numbers: far_from_filter)
    wall_thumb_peak_far_r: float = 1.2
    wall_thumb_peak_far_wide: float = 2.0
    wall_thumb_peak_far_reseat: bool = True
    # wall_thumb_peak_hide (vision/wall_thumb_hide.py; frames, 0 = off): on a wall_thumb_peak_thin
    # frame (the edge-on index covering the thumb) the thumb reported held at its hide point (its
    # last smoothly reached point before it slid up the index), the middle at the thumb's filter
    # (on the middle's tip) and the ring at the outline's outermost far-side peak, all three or
    # none, for at most this many frames of the episode. The held thumb is an estimate
    # (extra["thumb_hidden_hold"]). 8 variants (bench_tracker --variants), 0 -> 12: s0 lost
    # 24 -> 16 (558-564, 566), swaps 2 -> 4 (561-562: the truth-based check; MediaPipe is wrong
    # there), r360 lost 76 -> 75, the other six equal; 0 calls on 2455 grey-wall / dark frames. On
    # (session 22, the lead: colour walls only; the overlays show no exchange at 561-562)
    wall_thumb_peak_hide: int = 12
    # wall_thumb_peak_hide_follow: on a _thin_hold frame (no thin bump, so no index point) right
    # after such a frame, the index at the mask's end nearest its last point (wall_thumb_hide.py;
    # with 12: s0 lost 16 -> 14, 565 and 567; the other variants equal). On (session 22)
    wall_thumb_peak_hide_follow: bool = True
    # wall_ring_bump (vision/wall_ring_bump.py; tip radii, 0 = off): the ring reported at the
    # outline's first bump this prominent on the little side of the index column's peak, where
    # its reported point lies elsewhere, and the middle re-placed between the index and it where
    # the middle's point is missing, on that bump or beyond it (the index and middle stacked in
    # one mask piece while the thumb crosses the palm: the real video's 505-526). Colour walls only
    # (0 calls on 40 grey-wall / dark pool sequences). 8 variants (bench_tracker --variants), 0 ->
    # 0.4: s0 lost 14 -> 7 (509 512 513 517 518 523 524), the ring's and middle's wrong points at
    # 510-511, 514-516, 519-520 moved onto their own fingers (overlays), s3 lost 81 -> 75, n8s0
    # 84 -> 78, swaps and flex-wrong equal on all eight, the other five equal in lost. On (session 23)
    wall_ring_bump: float = 0.4
    # wall_thumb_peak_low_r (vision/wall_thumb_low.py): where wall_thumb_peak finds no thumb's
    # bump and one of index..ring goes unreported, it looks again from the palm centre moved this
    # many palm radii toward the wrist point (the wrist with it), and wall_model_place then places
    # from that centre too: an edge-on hand's palm centre slides up to the thumb's base (real
    # video 563-574), where the thumb's bump is short or no bump at all (0 = off). Real video's 8
    # variants (bench_tracker --variants), all four / pairs / swaps / flex-wrong / lost, 0 -> 1.0:
    # s0 94.8 / 74.1 / 12 / 50 / 32 -> 95.2 / 74.4 / 12 / 50 / 30, the other seven equal in every
    # column (it moves the thumb a few px along itself on 1-3 frames each); mean lost 69.5 -> 69.25.
    # 0.5 / 0.75 / 1.5 / 2.0 act on 9 / 10 / 6 / 0 frames of s0 (1.0: 9). Grey frames never run it
    wall_thumb_peak_low_r: float = 1.0
    # beyond the paper ("refined", colour wall; vision/wall_report_drop.py; reported points only):
    # wall_report_off_hand_r: index..ring whose filter coasts unmeasured off the hand mask with no
    # skin within this many tip radii are reported as None (wall_model_place may place them; 0 =
    # off). Real video from frame 0, wall_thumb_peak_low_r 1.0, r 0 -> 0.5: all four 95.2 -> 93.9 %,
    # pairs 74.4 -> 74.6 %, swaps 12 -> 10 (558, 571), flex-wrong 50 -> 45, lost 30 -> 38 (103 409
    # 410 507 508 527 557 558 605: coasting tips just off their fingers' ends in fast moves). Without
    # the skin box and the unmeasured condition (any filter off the hand): swaps 12 -> 7, flex-wrong
    # 50 -> 33, pairs 74.1 -> 76.2 %, lost 32 -> 42. Off: it trades lost frames for swaps
    wall_report_off_hand_r: float = 0.0
    # wall_report_meas_off_hand_r (session 19, vision/wall_report_drop.drop_measured_off_hand):
    # index..ring measured this frame with no skin within this many tip radii are reported as None
    # (the real video's ring on the wall panel's edge at 510-511 and 526; 0 = off). Numbers: the
    # module's docstring. On (1.0, with _keep) since session 19: the 8 real-video variants' pairs up on 7,
    # flex-wrong down on 6, no column worse; 0 calls on 40 grey-wall / dark pool sequences
    wall_report_meas_off_hand_r: float = 1.0
    # wall_report_meas_off_hand_keep: a point wall_report_meas_off_hand_r withheld that the hand
    # model does not place is reported as before (only the model's replacements remain)
    wall_report_meas_off_hand_keep: bool = True
    # wall_report_coincide: of two of index..ring on one tip (merge_dist_r), "recent" withholds the
    # one re-acquired later (within 30 frames), "settled" does so only where the other was not
    # re-acquired within those 30 frames itself, "angle" withholds the one whose turned open
    # direction lies farther from the point; "off". Session 11, from frame 0: recent swaps 12 -> 9
    # (313-316 the index re-acquired on the middle's tip, placed at the pinch), but at 124-125 it
    # withholds the ring on its own tip and keeps the middle's filter that slid there (the middle
    # re-acquired at 107 on the ring's tip: "settled" keeps both there); angle: swaps 12 -> 11.
    # wall_report_coincide_keep: a withheld point wall_model_place does not place is reported at its
    # filter's point as before. Session 18, the 8 variants (/tmp/s18/real/run.py, bench_tracker's
    # track_real + real_swap_checks), all four / pairs / swaps / flex / lost, 02103f2 (off) ->
    # settled + keep (default): s0 96.9 / 75.2 / 6 / 50 / 19 -> 96.9 / 75.8 / 3 / 50 / 19, s3
    # swaps 14 -> 11 (pairs 71.2 -> 71.8), s7 15 -> 14 but pairs 78.5 -> 78.0 (video 511-513: the
    # middle back on the index's tip where the two touch in truth, placed 80 px off: pinch flags),
    # s15 flex 50 -> 46, n8s5 swaps 23 -> 21, r360 7 -> 5 (flex 46 -> 41); s11 n8s0 equal; lost
    # and all four equal in every variant; mean swaps 11.5 -> 10.1, pairs 70.5 -> 70.9 %. Without
    # keep: mean swaps 9.6 but lost s7 24 -> 25, n8s5 31 -> 35, r360 77 -> 79 (the pinch's index
    # withheld and not placed). Grey frames never run it (/tmp/s18/real/scan.py: 20 pool_wall,
    # 2 dark, 3 walloff sequences' left views, 1501 frames, 0 calls)
    wall_report_coincide: str = "settled"
    wall_report_coincide_keep: bool = True
    # wall_report_off_order_r (vision/wall_report_order.py; "refined", colour wall; reported points
    # only): index..ring reported at their filter's own point with no skin within this many tip
    # radii (a box, < 5 % on the mask) AND out of the open hand's order with the other reported
    # points on the mask (in order among themselves) around the palm centre or, with
    # wall_report_off_order_wrist, the wrist point, are withheld for wall_model_place; with
    # wall_report_off_order_keep a withheld point the model does not place is reported as before
    # (0 = off). Real video's 8 variants (bench_tracker --variants), all four / pairs / swaps /
    # flex-wrong / lost, off -> 0.5 with keep (default): s0 95.2 / 74.4 / 12 / 50 / 30 -> 95.8 /
    # 74.9 / 8 / 50 / 26 (558 570 571 574: the index's filter on the wall beyond the ring), s3 swaps
    # 16 -> 15, s7 18 -> 15, s11 9 -> 8, lost s3 82 -> 81, s15 127 -> 126, n8s0 87 -> 86; no
    # variant worse in any column; mean swaps 13.1 -> 12.0, lost 69.25 -> 68.4. Without keep: mean
    # swaps 11.6 (s0 7, s7 14, s15 10) but s7 lost 34 -> 35 (video 568: index and ring withheld,
    # nothing placed). Grey frames (every synthetic render) never run it
    wall_report_off_order_r: float = 0.5
    wall_report_off_order_wrist: bool = True
    wall_report_off_order_keep: bool = True
    # wall_report_wrist_side_r (vision/wall_report_wrist.py; "refined", colour wall; reported points
    # only): index..ring reported more than this many palm radii from the palm centre toward the
    # wrist point are withheld for wall_model_place; with wall_report_wrist_side_keep a withheld
    # point the model does not place is reported as before (0 = off). Real video's 8 variants
    # (/tmp/s16/real/multi.py, lockstep), swaps / lost, off -> 0.75 (default): s0 8 / 26 -> 7 / 26
    # (282: the opening fist's index left on the palm's lower part), s3 15 -> 14 (video 282), s15
    # 11 / 126 -> 10 / 123 (video 555: the edge-on turn), n8s0 lost 86 -> 85; s7 s11 n8s5 r360
    # never act; flex-wrong equal everywhere, no variant worse in any column. 0.5: s15 swaps 11 ->
    # 12 (the index placed out of order at video 551-552), otherwise as 0.75. Without keep (0.5):
    # s0 lost 26 -> 35 (270-280, the fist's index not placed). Grey frames never run it
    wall_report_wrist_side_r: float = 0.75
    wall_report_wrist_side_keep: bool = True
    # wall_report_on_thumb_r (vision/wall_report_thumb.py; "refined", colour wall; reported points
    # only): index..ring reported within this many tip radii of the reported thumb, where the thumb
    # breaks the other long fingers' order (opposed), are withheld for wall_model_place (meant with
    # wall_model_place_opposed) and reported as before where it places nothing (0 = off);
    # wall_model_place_opposed_side: with the thumb free (wall_model_place_opposed), a long finger the
    # model places on the other side of the thumb than the reported index, seen from the wrist
    # point, is not placed (vision/wall_report_thumb.thumb_side). Real video (512-522: the middle's
    # filter on the opposed thumb's tip, the ring lost). 8 variants (/tmp/s17/real/multi.py,
    # lockstep), all four / pairs / swaps / flex / lost, fd5e14f -> these two on with
    # wall_model_place_opposed and _wrist (the defaults): s0 95.8 / 74.9 / 7 / 50 / 26 -> 96.9 /
    # 75.2 / 6 / 50 / 19, s3 86.9 / 71.0 / 14 / 50 / 81 -> 87.7 / 71.2 / 14 / 50 / 76, s7 lost
    # 34 -> 24, s11 64 -> 52, s15 123 -> 120, n8s0 85 -> 84, n8s5 53 -> 31 (pairs 58.9 -> 62.0),
    # r360 equal; no variant worse in any column; mean lost 67.9 -> 60.4, swaps 11.6 -> 11.5. The
    # opposed pair alone (no on_thumb, no side): mean lost 56.9 but swaps s0 7 -> 11 (515-519), s3
    # 14 -> 17 (video 518-520), all the truth's thumb-ring pair (the ring placed from the middle's
    # point on the thumb, or beyond the thumb seen from the wrist); with on_thumb but no side s0 8, s3 17.
    wall_report_on_thumb_r: float = 2.0
    wall_model_place_opposed_side: bool = True
    # beyond the paper ("refined", a colour wall segmented by saturation): a long finger (index..
    # ring; the thumb too with wall_model_place_thumb) still lost at reporting time is reported
    # where the hand model puts it from the held tips on the hand mask: between its nearest held
    # neighbours by the open hand's angles, at its open distance from the palm centre times the
    # held long neighbours' ratio now to open (at most wall_model_place_max_ratio), pulled inside
    # the mask's outline by wall_model_place_inset tip radii; at least wall_model_place_min_held
    # held points, and the placed point keeps the fingers' order around the palm centre
    # (wall_model_place_order) and the wrist (wall_model_place_wrist_order) with the reported
    # ones (vision/wall_model_place.py). Its filter stays lost: the tracker's own path is
    # unchanged; the view's extra["placed"] lists it, its `measured` is false. Real video
    # (bench_tracker --real, 8 variants), all four / all_four_no_flag_pairs / swaps / flex-wrong:
    # frame 0 88.4 / 69.6 / 12 / 50 -> 94.5 / 73.8 / 12 / 50; mean 80.2 / 63.7 / 13.8 / 46.1 ->
    # 87.8 / 69.1 / 13.8 / 46.4: all four and pairs up in every variant, the same swap frames in
    # every one, flex-wrong equal but start 15 (+2: a placed ring/index on the curled fingers
    # above 0.7 of the open reach from the wrist, video 254/258). With the thumb (and the wrist
    # guard over the on-mask points only): mean 91.6 / 70.4 / 14.2 / 46.4, start 3 swaps 16 -> 18
    # (video 451-455: the thumb across the palm on the ring's tip, placed at its open angle).
    # Lockstep thread CPU: see vision/wall_model_place.py.
    # The synthetic renders are grey (the stereo pipeline's frames are grey): it never runs there
    wall_model_place: bool = True
    wall_model_place_min_held: int = 2
    wall_model_place_max_ratio: float = 1.1
    wall_model_place_inset: float = 0.6
    wall_model_place_order: bool = True
    wall_model_place_wrist_order: bool = True
    wall_model_place_thumb: bool = False
    # wall_model_place_opposed (vision/wall_place_opposed.py; "refined", colour wall; reported
    # points only): the thumb's reported point left out of wall_model_place's neighbours and order
    # checks where it breaks the open hand's order of the held long fingers (and the little's
    # filter; on the mask, in order among themselves) around the palm centre or the wrist: the
    # thumb across the palm in opposition (real video 509-528, the ring lost and not placed); with
    # wall_model_place_opposed_wrist out of the wrist's order check too. Real video's 8 variants
    # (/tmp/s16/real/multi.py, lockstep), all four / pairs / swaps / lost, off -> on with _wrist:
    # s0 95.8 / 74.9 / 8 / 26 -> 97.3 / 75.2 / 12 / 17, s3 86.9 / 71.0 / 15 / 81 -> 89.3 / 71.7 / 18
    # / 66, s7 lost 34 -> 19, s11 64 -> 51, s15 126 -> 119, n8s0 86 -> 80, n8s5 53 -> 30, r360 equal;
    # swaps equal but s0 (+515-518) and s3 (+video 518-520); flex-wrong equal everywhere; mean lost
    # 68.4 -> 57.4, swaps 12.0 -> 12.9. The new swaps: the ring placed on the thumb's own tip (the
    # thumb's filter lies on its body, s3) or beyond it seen from the wrist (s0, thumb-ring pair).
    # Without _wrist it never acts on s0 s3 s15 n8s0 n8s5 r360 (the thumb breaks the wrist's order
    # too) and once on s11 (no check changes). Off in session 16 (it added swap frames); on since
    # session 17 with wall_report_on_thumb_r and wall_model_place_opposed_side, which take those swap
    # frames away (numbers at wall_report_on_thumb_r)
    wall_model_place_opposed: bool = True
    wall_model_place_opposed_wrist: bool = True
    # on a colour wall segmented by saturation ("refined"): look for the open hand this often
    # while tracking (instead of open_check_every) and while a tip is lost (instead of
    # reinit_check_every); 0 = those keys'. A wrong tip (a filter slid onto a neighbour, the
    # thumb left on the palm) is put right only by the open hand found again, and on the real
    # video the hand opens between gestures for a few frames only (the hand open again at frame
    # 576, the thumb's filter left on the palm until the restart at 588; with 8 / 2 at 578).
    # Measured (bench_tracker --real and 7 variants: runs started at frames 3, 7, 11, 15, noise
    # sigma 8 from frames 0 and 5, the video at 640x360): all four tips and no swap flagged
    # better in 7 of 8 runs, mean 62.7 -> 67.8 % (all four 69.4 -> 73.9 %, order-swapped frames
    # 38.9 -> 31.6, flex-wrong 12.8 -> 15.8); from frame 0: 70.4 -> 79.1 %, 65.4 -> 74.7 %,
    # swaps 25 -> 19, flex 10 -> 13. (10 / 3: mean unflagged 66.9 % over 7 of those runs.) With
    # the flex check's flex_far at 0.7 (bench_tracker): unflagged from frame 0 62.0 -> 71.7 %,
    # better in 7 of the 8 runs, mean 60.3 -> 65.1 %. CPU of the timed thread 13.2 -> 15.2 ms a
    # frame (mean over the video; the open-hand search on every 8th frame)
    wall_open_check_every: int = 8
    wall_reinit_check_every: int = 2
    # on a colour wall segmented by saturation ("refined"): an open hand whose palm centre lies
    # within this many palm radii of the image's border is not taken (handinit.find_open_hand
    # goes on to the next component); 0 = off. A dark strip at the real video's left edge (a door
    # frame, V about 38, S about 100) passes the saturation mask in every frame; with noise
    # sigma 8 the open-hand check found a "hand" there (palm centre at x = 0) and the tracker
    # jumped 10 palm radii onto it (variants n8s0 at frames 16, 59, 158, 469, 569; n8s5 at 8,
    # 16, 109, 258, 420, 572). Measured (/tmp/s11/real/variants.py: starts 0, 3, 7, 11, 15,
    # noise 8 from 0 and 5, 640x360): the six noise-free runs identical (it never refuses there);
    # n8s0 all four / pairs / swaps / flex 90.3 / 55.7 / 94 / 53 -> 77.0 / 61.8 / 10 / 32 (the old
    # all-four counted the frames on the door frame), n8s5 76.5 / 52.0 / 104 / 53 -> 86.9 / 57.0 /
    # 23 / 56; 8-variant mean pairs 62.3 -> 63.7 %, swaps 34.4 -> 13.8. Synthetic renders are grey:
    # it never acts there (6 pool sequences scanned, 28 calls, none on a colour frame)
    wall_open_border_r: float = 1.0
    # on a colour wall segmented by saturation ("refined"): the tracker is lost (and starts again
    # from an open hand) when its wrist filter lies more than this many palm radii outside the
    # image; 0 = off. In the real video's edge-on side view (559-577) the wrist filter of four
    # of the 8 variants drifted off the image (y up to 1635 px) with every tip still reported.
    # Off: measured (/tmp/s11/real/variants.py, any r > 0, against wall_open_border_r on) only
    # where it acts: s0 s7 s11 r360 never; s3 equal; s15 coincide 10 -> 8; n8s0 pairs 61.8 ->
    # 62.0 %, swaps 10 -> 10, pinch 72 -> 63; n8s5 swaps 23 -> 16 but all four 86.9 -> 85.4 %,
    # pairs 57.0 -> 56.5 % (a restart later than the one it replaces)
    wall_lose_off_image_r: float = 0.0
    # on a colour wall segmented by saturation ("refined", wall_identity.py; all off: no gain
    # over variants of the real video): a lost finger may not be re-acquired on a candidate
    # within wall_reacquire_clear_r tip radii of another tracked finger's prediction (the
    # little's included; 0 = off) and, with wall_reacquire_on_hand, on one off the hand mask;
    # wall_little_merge: a reported tip on the little's filter for merge_frames frames is lost;
    # wall_merge_recent: of two merged tips the one re-acquired more recently is lost.
    # Measured (bench_tracker --real, and 8 variants: starts 0, 3, 7, 11, 15, noise 8 from 0
    # and 5, 640x360; "pairs" = all four with no order, flex, pinch or coincide flag):
    # clear_r 1.0 from frame 0: all four 81.6 -> 74.7 %, unflagged 74.2 -> 70.5 %, swaps
    # 19 -> 12, flex 49 -> 34, pairs 64.7 -> 64.7 % (the tips it kept off were wrong: 159-173
    # the ring on the little's tip, 313-333 the pinch's shift, now null); mean of the 8:
    # pairs 60.4 -> 58.8 % (better in 1 of 8), swaps 26.9 -> 27.2. With on_hand: from frame 0
    # pairs 61.4 %, mean 58.1 %. wall_little_merge and wall_merge_recent alone, frame 0: pairs
    # 64.7 % either (coincide 47 -> 36; pinch 78 -> 50)
    wall_reacquire_clear_r: float = 0.0
    wall_reacquire_on_hand: bool = False
    wall_little_merge: bool = False
    wall_merge_recent: bool = False
    # on a colour wall segmented by saturation ("refined", outline_identity.py): the valleys
    # between neighbouring fingers (convexity defects of the hand's outline deeper than
    # wall_outline_depth_r tip radii, matched to the open hand's four) bound each finger's
    # sector seen from the palm centre; wall_outline_reacquire: a lost finger is not re-acquired
    # on a candidate outside its sector; wall_outline_every: every N frames a held finger
    # (index..little) outside its sector is lost (0 = off); a tip is outside only where it lies
    # more than wall_outline_margin_r tip radii across the valley's ray from the palm centre
    wall_outline_reacquire: bool = False
    wall_outline_every: int = 0
    wall_outline_depth_r: float = 0.8
    wall_outline_margin_r: float = 1.0
    # wall_outline_axis: judge a tip by its finger's axis (the candidate's / filter's direction)
    # passing each valley on its own side, instead of by the valleys' bisector lines
    wall_outline_axis: bool = False
    # wall_outline_present: judge by a valley only where both its fingers are held, unfolded.
    # All off: no gain measured (bench_tracker --real and the 8 variants above; start: frame 0
    # pairs 64.7 %, mean 60.4 %, swaps 26.9): reacquire alone frame 0 64.7 %, mean 58.2 %, swaps
    # 36.2; with every 4 frame 0 59.3 %, mean 53.1 %; every 4 alone frame 0 60.7 % (drops a
    # correct middle at frame 220, the ring and little folded); axis: frame 0 58.0 / 51.2 %.
    # reacquire + present: frame 0 64.7 % (swaps 19), mean 58.4 %, swaps 32.6 (s3, 640x360 worse).
    # outline_identity.py's docstring has the rest
    wall_outline_present: bool = False
    # wall_strip_reacquire (strip_identity.py): a lost finger (index..little) is not re-acquired
    # on a candidate whose strip of skin, traced from the tip down to the palm, meets the palm
    # nearer another finger's open-hand base (or leads to no palm: a tip on the wall)
    wall_strip_reacquire: bool = False
    # the tests it makes (with wall_strip_reacquire): the candidate's base strictly between the
    # bases of the held fingers either side (wall_strip_order), nearest its own open-hand base
    # (wall_strip_owner); neither: only a strip down to the palm is asked for
    wall_strip_order: bool = True
    wall_strip_owner: bool = False
    # wall_strip_need: a candidate from which no strip of skin leads to the palm is refused.
    # Off: no gain over the 8 real-video variants (mean pairs 60.4 -> 57.1 % need + order,
    # 58.4 % order alone, 56.9 % need alone; strip_identity.py has the rest)
    wall_strip_need: bool = True
    # wall_strip_same_deg: a candidate whose base is within this many degrees (from the palm
    # centre) of a held finger's base is refused (0 = off; 6 alone: mean pairs 56.9 %, swaps
    # 26.9 -> 21.5)
    wall_strip_same_deg: float = 0.0
    # wall_strip_relabel (strip_relabel.py): the held long fingers re-labelled by their strips'
    # bases instead of refusing candidates: a held finger whose base is a lost neighbour's hands
    # it its filter (wall_strip_relabel_lost), two held neighbours whose bases fit each other's
    # swap (wall_strip_relabel_swap), two filters on one strip (bases within wall_strip_same_deg,
    # tips within 1.5 r) keep only the one whose open-hand base is nearer (wall_strip_relabel_same);
    # by a margin of wall_strip_relabel_deg, seen wall_strip_relabel_frames frames in a row.
    # All off: no gain on the real video (frame 0 pairs 64.7 -> 54.8-58.9 % for every rule;
    # lost alone 8-variant mean 60.4 -> 57.9 %, merge 59.9 %; strip_relabel.py has the rest)
    # wall_strip_merge (strip_relabel.merge_drop): two long fingers merged on one tip: the one
    # dropped is the finger whose open-hand base is farther from the strip's base under them
    wall_strip_merge: bool = False
    wall_strip_relabel: bool = False
    wall_strip_relabel_lost: bool = True
    wall_strip_relabel_swap: bool = True
    wall_strip_relabel_same: bool = False
    wall_strip_relabel_deg: float = 6.0
    wall_strip_relabel_frames: int = 2
    # wall_strip_relabel_assign: the held filters' names re-assigned at once to the names whose
    # open-hand bases fit theirs best (a shift by one); wall_strip_relabel_arm: the bases turned
    # back by the forearm's turn (strip_relabel._arm_angle), not the tracker's from its own tips
    wall_strip_relabel_assign: bool = False
    wall_strip_relabel_arm: bool = False
    wall_strip_relabel_reach: float = 0.8  # (lost) the tip this far out of the receiving finger's open reach
    # data association (§3.2): gate on the innovation covariance
    gate_chi2: float = 13.8  # chi-square, 2 dof, 99.9 %
    gate_max_r: float = 4.0  # and never farther than this from the prediction
    gate_direction_deg: float = 110.0  # a clear candidate must point within this of the finger's direction
    direction_gain: float = 0.6  # weight of a new measurement in the finger's direction estimate
    spin_gain: float = 0.0  # ... and in its rate of turn (0: no turn is predicted)
    # a finger without a gated candidate coasts: it follows the palm's motion, its velocity decays
    coast_velocity_decay: float = 0.5
    order_check: bool = True  # drop a measurement that breaks the fingers' angular order (a swap)
    # (refined, dark background; see order_skip_folds for the real video) a measurement within
    # this many tip radii of its finger's open-hand place (turned
    # with the hand) and pointing the open hand's way is no swap: the order check does not drop it,
    # its out-of-order neighbour alone is dropped. Without it a thumb folded across the palm that
    # crosses the index's angle took the index down with it every frame: TMR seed 3's left index
    # (2 px from the truth) coasted from frame 31 on, and with the thumb, middle and ring folded
    # (coasting) the view was `lost` at frame 47. 1.5: the palm centre drifts as a finger folds
    # over the palm (M seed 18 right view: a still ring 0.15 -> 1.07 tip radii from its place
    # while the middle folded), and neighbouring open tips are about 3 radii apart. Off by default
    # (0.0; 1.5 is the measured value): it breaks a rendered test case (tests/test_track_fold_fast.py,
    # M seed 0 right view without anti-aliasing: the folding middle ends 139 px off, 2.8 px without).
    # Measured with 1.5 (and order_home_clear, fold_static_change, order_skip_folds on), bench
    # movements seeds 0-19: R 85 -> 90, M 90 -> 90, MR 80 -> 80, IMR 65 -> 60, TMR 35 -> 45 %
    # (71 -> 73 of 100); held-out seeds 20-25 25 -> 26 of 30; off-default (--noise 8 --vary-look
    # --distortion --principal-offset, seeds 0-2) 11 -> 11 of 15; all 17 x seeds 0-2 38 -> 36 of 51
    # (M s0, IMR s0, TIMR s1 lost, TIM s0 won). With it off (the defaults: fold_static_change and
    # order_skip_folds on), seeds 0-19: R 85 -> 90 (s4), M 90, MR 80, IMR 65, TMR 35 (s0 won, s5
    # lost: the thumb only): 71 -> 72 of 100. 0: off.
    order_home_r: float = 0.0
    # (refined, dark background, with order_home_r) a lost finger takes no candidate within order_home_r of the
    # prediction of another finger that was measured last frame at its own open-hand place: that
    # tip is the holder's. M seed 6, right view: with the ring kept at home by order_home_r, the
    # middle lost mid-fold took the ring's tip (its wide search window made it the cheaper pair)
    # and the ring slid 40 px down onto the middle's knuckle. False: off.
    order_home_clear: bool = True
    # (refined, dark background) a tip folded over the palm (found by this frame's fold search, or already folded)
    # is neither judged by the order check nor judged against: over the palm the fingers' angles
    # around the palm centre cross (as for a thumb lying on it). TMR seed 19, left view: the
    # middle's fold, found and confirmed 7 px from the truth, was dropped on every frame against
    # the folded thumb beside it and the middle stayed on its knuckle 30 px above. False: off.
    # These four keys (order_home_r, order_home_clear, order_skip_folds, fold_static_change) run on
    # the dark background only: on the real video's colour wall, all four on gave all four tips
    # 81.6 -> 70.7 %, no-flag pairs 64.7 -> 59.9 %, order swaps 19 -> 39 (bench_tracker --real).
    order_skip_folds: bool = True
    # loss detection and re-initialisation (§5)
    max_missed: int = 12  # frames without a gated candidate for every tip (or the palm) before `lost`
    max_coast: int = 45  # frames one tip may coast (no candidate) before it is lost (its point null)
    # beyond the paper: frames on which the hand's part of the image has not changed do not count
    # toward max_coast, fold_coast or max_missed. A tip that coasts on a still image cannot have
    # gone anywhere, so dropping it there only makes the tracker look for it elsewhere: on a
    # fist held still (the demo's grasp holds it 3.3 s) the folded tips coast (a folded tip shows
    # no tip-like candidate), were dropped after 45 frames and re-found 20-30 px off, and the
    # tracked hand reopened on the glass (`demo --quick`: the glass fell). Still: the frame's
    # 1/8 INTER_AREA grey reduction over the tracked points' box (+3 tip radii) differs from the
    # reduction at the start of the stillness by at most this many grey levels anywhere (a
    # 1 px move of a 150-grey edge changes a cell by ~19; noise sigma 8 gives a max of ~6 over
    # 900 cells). 0 = off (the earlier rule).
    still_coast_grey: float = 8.0
    # speed ("refined", dark background; vision/still_skip.py): a fold search (the tracker's, and
    # fold_column's) that found nothing is not run again while the finger's state is the same, its
    # anchors (point, palm centre; fold_column: the points it starts from) moved at most
    # still_skip_move_r tip radii, the turn estimate at most still_skip_turn_deg, and the 1/8 grey
    # reduction over the box the search reads differs from the one it ran on by at most
    # still_skip_grey levels anywhere (a still hand: a held fist or pinch). 0 = off.
    still_skip_grey: float = 0.0
    still_skip_move_r: float = 0.03
    still_skip_turn_deg: float = 0.1
    # speed ("refined", dark background; still_skip.caps, still_skip.window_tips): thumb.follow's cap
    # search and a folded tip's dark-end search in its own window give the candidates they found
    # before again while the window is the same (and the fold's direction within
    # still_skip_turn_deg) and the 1/8 grey reduction over it differs from the one they were found
    # on by at most still_reuse_grey levels. 0 = off.
    still_reuse_grey: float = 0.0
    off_hand_frames: int = 3  # frames a tip may sit off the hand mask before it is lost
    max_lost_tips: int = 3  # this many tips lost at once: the view is `lost` (re-init from the open hand)
    merge_dist_r: float = 0.6  # two tips nearer than this ...
    merge_frames: int = 5  # ... for this many frames: `lost`
    init_confirm: int = 1  # consecutive open-hand detections needed to (re)start
    init_every: int = 1  # while init/lost, look for the open hand every N frames
    reinit_check_every: int = 5  # while a tip is lost, look for the open hand every N frames
    open_check_every: int = 15  # and every N frames anyway (0 = never): restart if its tips disagree
    extra: dict[str, Any] = field(default_factory=dict)  # free-form, ignored

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise HandmimicError(f"tracker config: method must be one of {METHODS}, not {self.method!r}")
        if self.motion_model not in ("cv", "ca"):
            raise HandmimicError(f"tracker config: motion_model must be 'cv' or 'ca', not {self.motion_model!r}")
        if self.wall_skin not in WALL_SKINS:
            raise HandmimicError(f"tracker config: wall_skin must be one of {WALL_SKINS}, not {self.wall_skin!r}")
        if self.background not in BACKGROUNDS:
            raise HandmimicError(
                f"tracker config: background must be one of {BACKGROUNDS}, not {self.background!r}"
            )
        positive = ("dt", "r_meas", "window_sigma", "window_min_r", "window_max_r", "template_radius_px",
                    "reference_finger_width_px", "group_dist_r", "gate_chi2", "gate_max_r", "merge_dist_r")
        for name in positive:
            if not float(getattr(self, name)) > 0:
                raise HandmimicError(f"tracker config: {name} must be > 0, got {getattr(self, name)!r}")
        for name in ("q_pos", "q_vel", "q_acc", "window_margin_r", "work_radius_px"):
            if float(getattr(self, name)) < 0:
                raise HandmimicError(f"tracker config: {name} must be >= 0, got {getattr(self, name)!r}")
        if self.window_min_r > self.window_max_r:
            raise HandmimicError("tracker config: window_min_r must not exceed window_max_r")
        if not (self.axis_noise_gain == 0.0 or self.axis_noise_gain >= 1.0):
            raise HandmimicError("tracker config: axis_noise_gain must be 0 (method default) or >= 1 (1 = isotropic)")
        if self.wall_lose_off_image_r < 0:
            raise HandmimicError("tracker config: wall_lose_off_image_r must be >= 0 (palm radii; 0 = off)")
        if self.wall_open_border_r < 0:
            raise HandmimicError("tracker config: wall_open_border_r must be >= 0 (palm radii; 0 = off)")
        if self.wall_open_check_every < 0 or self.wall_reinit_check_every < 0:
            raise HandmimicError("tracker config: wall_open_check_every and wall_reinit_check_every must be >= 0 "
                                 "(0 = open_check_every / reinit_check_every)")
        if self.wall_report_coincide not in ("off", "recent", "settled", "angle"):
            raise HandmimicError("tracker config: wall_report_coincide must be off, recent, settled or angle, "
                                 f"got {self.wall_report_coincide!r}")
        if int(self.wall_thumb_peak_thin_hold) != self.wall_thumb_peak_thin_hold or self.wall_thumb_peak_thin_hold < 0:
            raise HandmimicError("tracker config: wall_thumb_peak_thin_hold must be an integer >= 0")
        if not self.wall_ring_bump >= 0:
            raise HandmimicError("tracker config: wall_ring_bump must be >= 0 (tip radii; 0 = off)")
        if int(self.wall_thumb_peak_hide) != self.wall_thumb_peak_hide or self.wall_thumb_peak_hide < 0:
            raise HandmimicError("tracker config: wall_thumb_peak_hide must be an integer >= 0 (frames; 0 = off)")
        if self.wall_thumb_peak_far_r < 0 or self.wall_thumb_peak_far_wide < 0:
            raise HandmimicError("tracker config: wall_thumb_peak_far_r and wall_thumb_peak_far_wide must be >= 0 "
                                 "(palm radii, 0 = off; tip radii)")
        if (self.wall_thumb_peak_low_r < 0 or self.wall_thumb_peak_thin < 0 or self.wall_report_off_hand_r < 0
                or self.wall_report_off_order_r < 0 or self.wall_report_meas_off_hand_r < 0):
            raise HandmimicError("tracker config: wall_thumb_peak_low_r, wall_thumb_peak_thin, wall_report_off_hand_r, "
                                 "wall_report_meas_off_hand_r and wall_report_off_order_r must be >= 0 "
                                 "(0 = off)")
        if self.wall_reacquire_clear_r < 0:
            raise HandmimicError("tracker config: wall_reacquire_clear_r must be >= 0 (0 = off)")
        if self.open_check_every < 0:
            raise HandmimicError("tracker config: open_check_every must be >= 0 (0 = never)")
        if not 0.0 < self.fold_smooth <= 1.0:
            raise HandmimicError("tracker config: fold_smooth must be in (0, 1]")
        if not 0.0 < self.fold_zone <= 1.0:
            raise HandmimicError("tracker config: fold_zone must be in (0, 1]")
        for name in ("fold_expect_r", "fold_span_r", "fold_lateral_r", "fold_gate_r", "fold_r_meas",
                     "thumb_rim_gate_r", "thumb_rim_reach", "palm_search_r",
                     "pass_dist_r", "pass_speed_r", "pass_keep_r"):
            if not float(getattr(self, name)) > 0:
                raise HandmimicError(f"tracker config: {name} must be > 0, got {getattr(self, name)!r}")
        for name in ("fold_idle_every", "fold_idle_after"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise HandmimicError(f"tracker config: {name} must be an integer >= 1, got {v!r}")
        if self.wall_strip_relabel_deg < 0 or int(self.wall_strip_relabel_frames) < 1:
            raise HandmimicError("tracker config: wall_strip_relabel_deg must be >= 0 and "
                                 "wall_strip_relabel_frames an integer >= 1")
        if self.merge_axis_r < 0:
            raise HandmimicError("tracker config: merge_axis_r must be >= 0 (0 = off)")
        if self.still_coast_grey < 0:
            raise HandmimicError("tracker config: still_coast_grey must be >= 0 (0 = off)")
        if self.still_skip_grey < 0 or self.still_skip_move_r < 0 or self.still_skip_turn_deg < 0 or self.still_reuse_grey < 0:
            raise HandmimicError("tracker config: still_skip_grey, still_skip_move_r, still_skip_turn_deg and still_reuse_grey must be >= 0 (the greys: 0 = off)")
        if self.coast_rescan_r < 0:
            raise HandmimicError("tracker config: coast_rescan_r must be >= 0 (0 = off)")
        if self.fold_coast_band < 0:
            raise HandmimicError("tracker config: fold_coast_band must be >= 0 (0 = off)")
        if not 0.0 <= self.fold_static_change < 1.0:
            raise HandmimicError("tracker config: fold_static_change must be in [0, 1) (0 = off)")
        if self.order_home_r < 0:
            raise HandmimicError("tracker config: order_home_r must be >= 0 (0 = off)")
        if self.axis_check_r < 0 or self.axis_near_r < 0 or self.axis_check_max_turn < 0:
            raise HandmimicError("tracker config: axis_check_r, axis_near_r and axis_check_max_turn must be >= 0")
        if self.fold_settle_frames < 0:
            raise HandmimicError("tracker config: fold_settle_frames must be >= 0 (0 = any time)")
        if self.fold_static_lateral_r < 0:
            raise HandmimicError("tracker config: fold_static_lateral_r must be >= 0")
        if self.fold_settle_r < 0:
            raise HandmimicError("tracker config: fold_settle_r must be >= 0 (0 = off)")
        if not self.fold_lost_bottom < self.fold_lost_top:
            raise HandmimicError("tracker config: fold_lost_bottom must be below fold_lost_top")
        if not 0.0 <= self.fold_min_contrast_frac < 1.0:
            raise HandmimicError("tracker config: fold_min_contrast_frac must be in [0, 1)")
        if self.fold_seam_place < 0 or not 0.0 < self.fold_seam_frac < 1.0 or self.fold_seam_reach_r <= 0.25:
            raise HandmimicError("tracker config: fold_seam_place must be >= 0 (0 = off), fold_seam_frac in (0, 1) "
                                 "and fold_seam_reach_r > 0.25")
        if not 0.0 <= self.fold_line_ncc <= 1.0:
            raise HandmimicError("tracker config: fold_line_ncc must be in [0, 1] (0 = off)")
        if self.fold_line_r < 0:
            raise HandmimicError("tracker config: fold_line_r must be >= 0 (tip radii; 0 = off)")
        if self.fold_id_r < 0:
            raise HandmimicError("tracker config: fold_id_r must be >= 0 (tip radii; 0 = off)")
        if self.fold_agree_r < 0:
            raise HandmimicError("tracker config: fold_agree_r must be >= 0 (tip radii; 0 = off)")
        if self.fold_agree_after < 0:
            raise HandmimicError("tracker config: fold_agree_after must be >= 0 (frames)")
        if self.fold_distal_after < 0:
            raise HandmimicError("tracker config: fold_distal_after must be >= 0 (frames)")
        if self.fold_distal_clear_r < 0 or self.fold_distal_end_dip < 0:
            raise HandmimicError("tracker config: fold_distal_clear_r (tip radii; 0 = no check) and "
                                 "fold_distal_end_dip (grey levels; 0 = fold_distal_dip) must be >= 0")
        if (self.fold_end_r < 0 or self.fold_end_epi_r < 0 or self.fold_end_dip <= 0 or self.fold_end_rise < 0
                or not 0 <= self.fold_end_inset < self.fold_end_min_r or self.fold_end_r and self.fold_end_r < self.fold_end_min_r):
            raise HandmimicError("tracker config: fold_end_r must be >= fold_end_min_r (tip radii; 0 = off), "
                                 "fold_end_dip > 0 and fold_end_rise >= 0 (grey levels), fold_end_inset in "
                                 "[0, fold_end_min_r) (tip radii), fold_end_epi_r >= 0 (tip radii; 0 = no check)")
        if self.fold_distal_r < 0 or self.fold_distal_dip <= 0 or not 0 <= self.fold_distal_inset < 2:
            raise HandmimicError("tracker config: fold_distal_r must be >= 0 (tip radii; 0 = off), "
                                 "fold_distal_dip > 0 (grey levels), fold_distal_inset in [0, 2) (tip radii)")
        if self.fold_column_r < 0:
            raise HandmimicError("tracker config: fold_column_r must be >= 0 (tip radii; 0 = off)")
        if self.fold_cross_r < 0:
            raise HandmimicError("tracker config: fold_cross_r must be >= 0 (tip radii; 0 = off)")
        if not 0.0 <= self.fold_bright_seam < 1.0:
            raise HandmimicError("tracker config: fold_bright_seam must be in [0, 1)")
        for name in ("thumb_follow_window_r", "thumb_follow_gate_r", "thumb_follow_sigma_r"):
            if not getattr(self, name) > 0:
                raise HandmimicError(f"tracker config: {name} must be > 0 (tip radii)")
        if not 0.0 <= self.thumb_follow_clip < 1.0:
            raise HandmimicError("tracker config: thumb_follow_clip must be in [0, 1) (0 = no clip)")
        if self.thumb_follow_score_w < 0:
            raise HandmimicError("tracker config: thumb_follow_score_w must be >= 0")
        if int(self.thumb_follow_tracks) != self.thumb_follow_tracks or self.thumb_follow_tracks < 1:
            raise HandmimicError("tracker config: thumb_follow_tracks must be an integer >= 1")
        for name in ("thumb_refind_palm_r", "thumb_refind_window_r"):
            if getattr(self, name) <= 0:
                raise HandmimicError(f"tracker config: {name} must be > 0")
        for name in ("thumb_refind_dist_w", "thumb_refind_inner_r", "thumb_refind_arrive"):
            if getattr(self, name) < 0:
                raise HandmimicError(f"tracker config: {name} must be >= 0")
        for name in ("thumb_refind_face", "thumb_refind_own_face"):
            if not -1.0 <= getattr(self, name) <= 1.0:
                raise HandmimicError(f"tracker config: {name} must be in [-1, 1] (a cosine)")
        if not 0.0 <= self.thumb_refind_score < 1.0:
            raise HandmimicError("tracker config: thumb_refind_score must be in [0, 1)")
        if int(self.thumb_refind_arrive_frames) != self.thumb_refind_arrive_frames or self.thumb_refind_arrive_frames < 1:
            raise HandmimicError("tracker config: thumb_refind_arrive_frames must be an integer >= 1")
        if self.thumb_refind_occluder_r < 0:
            raise HandmimicError("tracker config: thumb_refind_occluder_r must be >= 0 (0 = no gate)")
        if self.thumb_refind_stereo_reach_mm < 0 or self.thumb_refind_stereo_held_mm < 0 or \
                self.thumb_refind_stereo_lift_mm < 0 or not self.thumb_refind_stereo_unreach_mm >= 0:
            raise HandmimicError("tracker config: thumb_refind_stereo_reach_mm / _held_mm / _lift_mm / _unreach_mm must be >= 0 "
                                 "(0 = no test)")
        if not self.thumb_refind_stereo_tol > 0:
            raise HandmimicError("tracker config: thumb_refind_stereo_tol must be > 0 (tip radii)")
        if not (self.thumb_unreach_mm > 0 and self.thumb_unreach_reach_mm > 0 and self.thumb_unreach_window_r > 0):
            raise HandmimicError("tracker config: thumb_unreach_mm, thumb_unreach_reach_mm and thumb_unreach_window_r "
                                 "must be > 0 (mm, mm, palm radii)")
        if int(self.thumb_unreach_coast) != self.thumb_unreach_coast or self.thumb_unreach_coast < 0:
            raise HandmimicError("tracker config: thumb_unreach_coast must be an integer >= 0 (frames; 0 = off)")
        if not self.thumb_unreach_epi_r >= 0:
            raise HandmimicError("tracker config: thumb_unreach_epi_r must be >= 0 (tip radii; 0 = off)")
        if self.thumb_unreach_ring_deg < 0:
            raise HandmimicError("tracker config: thumb_unreach_ring_deg must be >= 0 (deg; 0 = no gate)")
        if self.thumb_refind_occluder_up <= 0:
            raise HandmimicError("tracker config: thumb_refind_occluder_up must be > 0 (tip radii)")
        if self.thumb_follow_column_r < 0 or self.thumb_follow_column_up < 0 or self.thumb_follow_column_down < 0:
            raise HandmimicError("tracker config: thumb_follow_column_r, _up and _down must be >= 0 (tip radii)")
        if self.thumb_knuckle_frames < 1:
            raise HandmimicError("tracker config: thumb_knuckle_frames must be >= 1 (frames)")
        if self.thumb_knuckle_r < 0 or self.thumb_knuckle_window_r <= 0 or self.thumb_knuckle_away_r < 0:
            raise HandmimicError("tracker config: thumb_knuckle_r and _away_r must be >= 0, thumb_knuckle_window_r > 0 (tip radii)")
        if not 0 <= self.thumb_knuckle_fold_deg <= 200:
            raise HandmimicError("tracker config: thumb_knuckle_fold_deg must be in [0, 200] (deg, MCP + PIP flexion)")
        if self.thumb_follow_keep < 0:
            raise HandmimicError("tracker config: thumb_follow_keep must be >= 0 (cost units)")
        if self.thumb_follow_birth is not None and self.thumb_follow_birth < 0:
            raise HandmimicError("tracker config: thumb_follow_birth must be >= 0 or null (off)")
        if not (self.thumb_follow_birth_r > 0 and self.thumb_follow_birth_reach > 0
                and self.thumb_follow_birth_inside >= 0 and self.thumb_follow_birth_arrive >= 0):
            raise HandmimicError("tracker config: thumb_follow_birth_r and thumb_follow_birth_reach must be > 0, "
                                 "thumb_follow_birth_inside and thumb_follow_birth_arrive >= 0")
        if int(self.thumb_follow_birth_frames) != self.thumb_follow_birth_frames or self.thumb_follow_birth_frames < 1:
            raise HandmimicError("tracker config: thumb_follow_birth_frames must be an integer >= 1")
        if not 0.0 <= self.wall_thumb_fold_reach_min < self.wall_thumb_fold_reach_max:
            raise HandmimicError("tracker config: wall_thumb_fold_reach_min must be >= 0 and < wall_thumb_fold_reach_max")
        if self.wall_thumb_fold_low >= self.wall_thumb_fold_high:
            raise HandmimicError("tracker config: wall_thumb_fold_low must be < wall_thumb_fold_high")
        for name, least in (("wall_thumb_fold_keep", 0), ("wall_thumb_fold_arrive_frames", 1)):
            v = getattr(self, name)
            if int(v) != v or v < least:
                raise HandmimicError(f"tracker config: {name} must be an integer >= {least}")
        if self.wall_thumb_fold_gate_r <= 0 or self.wall_thumb_fold_change <= 0:
            raise HandmimicError("tracker config: wall_thumb_fold_gate_r and wall_thumb_fold_change must be > 0")
        if not (0.0 <= self.wall_finger_fold_lo < self.wall_finger_fold_hi and self.wall_finger_fold_half > 0
                and self.wall_finger_fold_clear >= 0 and self.wall_finger_fold_inset >= 0):
            raise HandmimicError("tracker config: wall_finger_fold_lo must be >= 0 and < wall_finger_fold_hi, "
                                 "wall_finger_fold_half > 0, wall_finger_fold_clear and wall_finger_fold_inset >= 0")
        if not (0.0 < self.wall_open_labels_span <= 170.0 and self.wall_open_labels_bump >= 0
                and self.wall_open_labels_reach > 0 and self.wall_open_labels_gap >= 0
                and self.wall_open_labels_near >= 0 and self.wall_open_labels_reach_little >= 0
                and self.wall_open_labels_opposed_bump >= 0 and self.wall_open_labels_opposed_reach > 0
                and self.wall_open_labels_opposed_clear >= 0 and self.wall_open_labels_opposed_first_gap > 0):
            raise HandmimicError("tracker config: wall_open_labels_span must be in (0, 170] deg, "
                                 "wall_open_labels_reach > 0, wall_open_labels_bump, _gap, _near and "
                                 "_reach_little, _opposed_bump and _opposed_clear >= 0, _opposed_reach and "
                                 "_opposed_first_gap > 0")
        if not (self.wall_model_place_min_held >= 1 and self.wall_model_place_max_ratio > 0
                and self.wall_model_place_inset >= 0 and self.wall_report_wrist_side_r >= 0
                and self.wall_report_on_thumb_r >= 0):
            raise HandmimicError("tracker config: wall_model_place_min_held must be >= 1, "
                                 "wall_model_place_max_ratio > 0, wall_model_place_inset, wall_report_wrist_side_r and "
                                 "wall_report_on_thumb_r >= 0")
        if not 0.0 < self.thumb_rim_fill <= 1.0:
            raise HandmimicError("tracker config: thumb_rim_fill must be in (0, 1]")
        if not -1.0 < self.thumb_rim_score < 1.0:
            raise HandmimicError("tracker config: thumb_rim_score must be in (-1, 1)")
        if not 0.5 <= self.fold_tile_step_r <= 4.5:
            raise HandmimicError("tracker config: fold_tile_step_r must be in [0.5, 4.5] (tip radii; windows are 5 wide)")
        if not 0.0 < self.folded_fill <= 1.0:
            raise HandmimicError("tracker config: folded_fill must be in (0, 1]")
        if not 0.0 <= self.coast_velocity_decay <= 1.0:
            raise HandmimicError("tracker config: coast_velocity_decay must be in [0, 1]")
        if not (0.0 <= self.min_score < 1.0 and 0.0 < self.rel_threshold <= 1.0):
            raise HandmimicError("tracker config: min_score must be in [0, 1) and rel_threshold in (0, 1]")
        for name in ("peaks_per_response", "max_candidates", "min_group_size", "max_missed",
                     "merge_frames", "fold_coast", "fold_confirm", "init_confirm", "init_every", "max_coast", "off_hand_frames", "max_lost_tips", "reinit_check_every"):
            if int(getattr(self, name)) < 1:
                raise HandmimicError(f"tracker config: {name} must be an integer >= 1")
        if self.fold_still_n and not (self.fold_confirm <= self.fold_still_k <= self.fold_still_n
                                      and self.fold_still_med_r > 0):
            raise HandmimicError("tracker config: fold_still_n must be 0 or >= fold_still_k >= fold_confirm, "
                                 "fold_still_med_r > 0")
        if not self.thumb_rim_work_radius_px >= 0:
            raise HandmimicError("tracker config: thumb_rim_work_radius_px must be >= 0 (px; 0 = full resolution)")
        if self.n_orientations not in (0, 4, 8, 16):
            raise HandmimicError("tracker config: n_orientations must be 0 (method default), 4, 8 or 16")

    # resolved per-method defaults
    @property
    def thumb_rim_on(self) -> bool:
        """Is the thumb's rim search used (``refined`` with ``thumb_rim``)?"""
        return self.thumb_rim and self.method == "refined"

    @property
    def thumb_follow_on(self) -> bool:
        """Is the thumb's own search over the palm used (``refined`` with ``thumb_rim`` and ``thumb_follow``)?"""
        return self.thumb_follow and self.thumb_rim_on

    @property
    def palm_match_on(self) -> bool:
        """Is the palm centre measured by the silhouette match (``refined`` with ``palm_match``)?"""
        return self.palm_match and self.method == "refined"

    @property
    def pass_check_on(self) -> bool:
        """Is the passer-by rule used (``refined`` with ``pass_check``)?"""
        return self.pass_check and self.method == "refined"

    @property
    def fold_on(self) -> bool:
        """Is the folded-finger search used (``refined`` with ``fold_search``)?"""
        return self.fold_search and self.method == "refined"

    @property
    def orientations(self) -> int:
        """Number of semicircle templates (4 in the paper: right, up, left, down; 8 measured no
        better once the refinement sets the axis, and cost 80 % more correlations)."""
        return self.n_orientations or 4

    @property
    def axis_gain(self) -> float:
        """Anisotropy of Q along index..little's axes (1 = the paper's isotropic Q)."""
        if self.axis_noise_gain:
            return self.axis_noise_gain
        return 1.0 if self.method == "paper" else 2.0

    @property
    def margin_r(self) -> float:
        """Dark margin around each template, in tip radii (0 = the paper's bare 20x20 square)."""
        if self.template_margin_r >= 0:
            return self.template_margin_r
        return 0.0 if self.method == "paper" else 0.5

    @classmethod
    def from_dict(cls, d: dict[str, Any] | None) -> "TrackerConfig":
        """Build from a mapping (e.g. the ``tracker:`` section of a YAML file); unknown keys are an error."""
        return dataclass_from_dict(cls, d, "tracker")

    @classmethod
    def from_yaml(cls, path: str | Path) -> "TrackerConfig":
        """Load from a YAML file holding the keys at top level or under ``tracker:``."""
        p = Path(path)
        data = read_yaml(p, "tracker config") or {}
        if not isinstance(data, dict):
            raise HandmimicError(f"tracker config {p} must hold a mapping of keys")
        if "tracker" in data and isinstance(data["tracker"], dict):
            data = data["tracker"]
        return cls.from_dict(data)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)
