"""The pipeline: wires the stages of DESIGN.md's data flow. No algorithm lives here.

    frames -> Tracker (left, right) -> Stereo -> HandSolver (or MonoSolver)
           -> RobotMapper -> sinks (robot link, track.jsonl, annotated video, preview)

:class:`Pipeline` turns one :class:`~handmimic.io.sequence.StereoFrame` into one
:class:`FrameResult` (a contract-3 record plus what the sinks draw);
:func:`run` drives a frame source through it into sinks, with a progress bar,
Ctrl-C handling and a summary. Failure handling (issue 6, paper §5): while
tracking is lost the state is ``lost`` and the human and robot joints hold their
last values, so the robot holds its posture; showing the open hand again
re-initialises the trackers, which resumes.
"""

from __future__ import annotations

import dataclasses

import math
import logging
import time
from dataclasses import MISSING, dataclass, field, fields
from typing import Any, Iterable, Protocol

import numpy as np

from handmimic.errors import HandmimicError
from handmimic.hand.model import HUMAN_JOINTS, POINTS

log = logging.getLogger(__name__)

_RAYS_CACHE = [True]  # Pipeline._rays through _rays_cached (vision/speed21.py ``rays_cache``)

STAGES = ("track_left", "track_right", "stereo", "ik", "mapping", "send")


@dataclass
class PipelineConfig:
    """Settings of the whole run; each stage's own dataclass sits inside.

    mono : use the left view only (§5 length-ratio mode).
    mono_method : the monocular solver (hand/mono.py, ``MonoConfig.method``): "paper"
        (§5's length ratios, the default) or "ray" (every finger on its camera ray;
        its solved tips are recorded as ``xyz`` with ``"source": "ray"`` when ``ray_xyz``).
    calib_frames : open-hand frames, once tracking starts, from which the hand
        is calibrated automatically when no hand file is given (§4.1).
    calib_origin : that calibration's ``origin`` (hand/calibration.py ``calibrate_hand``):
        "tips" (the default: the scale from the fingertips, the roots moved along the hand to
        where the tips put the wrist; measured with ``IKConfig.fold_stereo_mm_per_rad`` there)
        or "wrist" (the scale and the roots' place from the tracked wrist point, as before).
    calib_epi_px : while the hand is not yet calibrated, a tip the stereo matcher refused only for the
        epipolar check (the right tracker's point within this many px of the line; the matcher's own
        limit is ``StereoConfig.max_epipolar_px``, 4) gives the calibration frame its triangulated
        point, so that frame counts as an open-hand frame (None: off, every point must be reliable).
        The open hand's tips were just confirmed by both trackers' starts, so the refusal guards
        against no identity mistake there. Without it a hand whose one tip the right tracker places
        a few px off the line (a big hand near the cameras: held-out seed 32, the right index 4.4-4.8
        px below the left's line on every open-hand frame but two) is never calibrated, and nothing
        is solved for the whole sequence ("no 3-D point / not solved"), or it is calibrated late, from
        frames of the movement (when the refused tip happens to pass). On at 8.0 (the lead, session 12:
        the losses below are both TI passing by luck with a worse, late calibration; a hand never
        calibrated is the worst failure a user can meet). Its numbers (edge helper, session 12,
        8.0; every admitted distance was 4.05-4.75 px, so 6 and 8 act alike there): it acts (admits a
        calibration frame) only in seeds 11 and 32 of /tmp/pool (0-59, the 12 fold movements) and in
        none of the 51 off-default renders (a calibration-only scan of all 631); seed 11 (17 movements)
        equal verdicts; held-out seed 32 (17 movements) 11 -> 14, won TM TR IMR TIMR, lost TI (index_pip
        15.7 deg off); new renders of seed 32's hand and framing jittered (seeds 70-84; it acts in
        71 74 75 77 78 80 81 83 84): MR TM TR TIM s71 s74 2 -> 7 of 8, won MR s71 s74 TM s74 TR s71 s74; TI (9 that act) 7 -> 6,
        lost TI s71: both runs have the folded index 11 px off in both views, the late calibration's
        index MCP 14.5 deg off (a pass by 0.5) against 20.2 with the open-hand one (whose lengths are
        within 1.4 mm of the truth; the late one's up to 7 mm, TI s84). TI loses where the index is the
        refused tip and folds.
    palm_tracking : the palm's pose per frame from the open fingers
        (hand/palm.py); False: the paper's fixed hand orientation (§4.1).
    palm_translation : "fit" (the palm's origin from the open fingertips, held
        while the fingers are closed: the tracked wrist point moves when fingers
        fold over the palm) or "wrist" (the tracked wrist point every frame).
    palm_strict : a finger counts as open for the palm's fit ("fit" only) when it
        passes both tests of ``PalmTracker`` (its wrist distance and its place),
        not either (False, the earlier behaviour). With either test a finger that
        folds slowly stays "near" its last place and pulls the palm along: on
        e58416e the last frame's palm was 18-26 deg off the truth in IMR seeds 2,
        5, 6, 9, 12, 13, 14 and TIM 8, 12 (median 3.7 deg over the 37 sequences
        that fail on joints only); strict fixes IMR 2, 5, 14 and TIM 12.
    palm_max_residual_mm : the palm's rigid fit ("fit" only) must put every open
        tip it uses and the wrist point within this many mm of where they are seen;
        otherwise the finger whose absence fits the rest best is left out, and so
        on (fewer than two left: the last pose is kept). Fingers closing together
        look like a palm turn to the fit (exact synthetic I+M+R closing over 30
        frames with a still palm: 24 deg of palm turn with either test, 17 strict,
        8 with 3 mm). None (default): off, the earlier behaviour. Measured with
        3 mm (17 movements x seeds 0-2, e58416e): 22 of 51 as without (IMR 0 -> 1,
        TIR 1 -> 0: seed 0's index/ring ray tips 20-29 mm off); median deg TIM 1.37
        -> 0.79, TIR 3.13 -> 0.95, IMR 9.55 -> 5.81, TMR 3.61 -> 2.33, CH 6.91 ->
        7.88; of the 37 sequences failing on joints only it passes TI 4, IMR 2,
        13, 14. ``palm_strict``: 22 of 51 too (IMR +1, TIR -1), passes TIM 12,
        IMR 2, 5, 14.
    palm_method : "map" (the default unless a "fit"-only setting below is given,
        :class:`~handmimic.hand.palm.MapPalm`: the rigid fit regularised toward the calibrated
        orientation, fingers gated by their flexion offset against it and by the trackers' fold
        flags, so fingers that close together are not read as a palm tilt) or "fit"
        (:class:`~handmimic.hand.palm.PalmTracker`, the earlier behaviour; ``palm_translation:
        wrist``, ``palm_strict`` and ``palm_max_residual_mm`` apply to it only and select it when
        ``palm_method`` is not given; with "map" they are an error). Measured (session 5, on
        the same tracker outputs; last-frame palm error against the
        truth, median over the 3-4-finger movements TIM TIR IMR TMR TIMR CH): seeds 0-2 x 17:
        29 -> 30 of 51 pass, palm 13.2 -> 4.3 deg; held-out seeds 3-5: 19 -> 21 (no sequence
        lost), 11.9 -> 3.5 deg; ``--vary-look --noise 8`` seeds 0-1: 16 -> 18 of 34 (none lost),
        13.8 -> 4.3 deg. The other movements' palm: median 1.2 -> 1.5 deg (the prior's pull and a
        forward-pitched hand's fingers gated out). For reference ``palm_tracking: False``: 25,
        19 and 16 pass; the true palm pose swapped in (TIM TIR IMR TMR TIMR CH, seeds 0-2): 5 of
        18 against 3 (fit), 6 (fixed) and 7 (map): the rest fail on the fingers' own points.
    palm_gate_mm, palm_prior_mm2 : MapPalm's ``gate_mm`` and ``prior_mm2`` ("map" only).
    palm_min_tips, palm_single, palm_reach_mm, palm_hold : MapPalm's ``min_tips`` (1), ``single``
        ("full"; "fit" is session 5's MapPalm), ``reach_mm`` (8; null: off) and ``hold`` ("last")
        ("map" only; see :class:`~handmimic.hand.palm.MapPalm`, the fist, session 6). Measured
        (session 6, seeds 0-19, CH/TIMR/IMR/TMR): "fit"+null 1/4/13/7 of 20, "full"+8 3/4/13/7 (CH
        median largest joint error 21.9 -> 18.2 deg); held-out seeds 20-25 1/0/5/4 of 6 both (CH
        20.2 -> 15.0 deg); off-default seeds 0-2 the same success (CH median 8.1 -> 6.4 deg, TIMR
        11.0 -> 7.6). ``palm_hold: prior`` 2/4/13/7 (TMR's palm 4.2 -> 4.7 deg), ``palm_min_tips: 2``
        3/5/8/4: off.
    palm_fist_roll, palm_fist_min : while MapPalm holds (no tip in its fit) and at least
        ``palm_fist_min`` (2) long fingers are folded, the held palm turns about the viewing ray
        through the wrist by the folded tips' in-plane angle against the model's, at most
        ``palm_fist_roll`` deg a frame (hand/fist_palm.py; None: off). Numbers in that module.
    fold_creep_r, fold_creep_still_r : (session 18, tip radii; off) a long finger both views hold
        folded whose point in one view moved more than ``fold_creep_r`` from where both views came to
        rest while the other view's stayed within ``fold_creep_still_r`` is solved on the still view's
        ray only (hand/fold_creep.py: CH s7's right ring creeping onto the little finger's end).
        ``fold_creep_hold``: the creeping view's point held where both came to rest instead.
    fold_pair_swap : two long fingers both views found folded whose right points, swapped, give
        two-ray fold solves cheaper by more than this many mm^2 get them swapped
        (hand/fist_pairs.py; None: off). Numbers in that module.
    palm_forearm : while MapPalm holds (no tip in its fit), the held palm turns with the forearm's
        axis seen in both views' silhouettes (the smallest turn taking the calibration frame's axis
        onto this frame's), at most this many deg a frame (hand/fist_forearm.py; None: off, the
        earlier behaviour). It assumes a wrist that does not bend while the fingers close. Measured
        (session 8, 1.0 against None on the same tree, ``bench movements``): CH 15 -> 40 %, TIMR
        25 -> 40 % over seeds 0-19; IMR TMR TIM TIR (the rendered seeds 0-19) 33 -> 35 of 74, none
        lost; held-out 20-25 CH 2 -> 2 of 6 (won s25, lost s21), TIMR 0 -> 0 of 6, median joint
        error 5.7 -> 4.0 / 6.5 -> 4.0 deg; off-default 0 -> 0 of 3 each (TIMR median 7.2 -> 5.8 deg,
        CH 6.7 -> 7.4). More in that module.
    fold_one_view : a long finger found folded by ONE tracker only (hand/fold_one_view.py; None:
        off, the earlier behaviour): "drop" leaves the other view's (unfolded, on the knuckle)
        tracker point out of the rays the IK gets when the finger has no stereo point; "rays"
        gives a finger with a stereo point the two rays through it (the fold prior's two-ray
        solve); "both". On at "drop" (session 8): CH + TIMR seeds 0-19 16 -> 17 of 40 (TIMR s4), no
        verdict changed on held-out CH/TIMR 20-25, off-default CH/TIMR 0-2, IMR TIM TIR TMR (74) or
        TI IM (30) rendered seeds 0-19; "rays"/"both" lose held-out CH s25. Numbers in that module.
    fold_knuckle_cue : (session 18, knuckle helper; with ``IKConfig.fold_knuckle``) a folded long
        finger's view whose point the tracker-side model of vision/fold_knuckle_cue.py gives a
        probability above this of being the DIP knuckle, not the tip, goes to
        ``HandSolver.knuckle_views`` (that view's ray fitted by the model's DIP; None: off, no view
        named). Numbers in that module.
    fold_one_view_rays_max : (session 12; with ``fold_one_view`` "drop" only) a long finger folded
        in ONE view only that HAS a stereo point also gets "rays" (the two rays through its stereo point) while
        at most this many long fingers are in the fold set (2: the two-finger folds and the fist's
        first frames, not the fist itself, where session 8 found the stereo point the better evidence);
        the IK then takes the two-ray fold solve only where ``IKConfig.fold_one_view_flex_deg`` /
        ``fold_one_view_pip_gate`` allow (previous posture curled, within the prior's PIP target, the
        stereo point reachable), else eq. 7 on the stereo point as before. Why: a stereo-only one-view
        fold's cap is triangulated on the finger's back, 16-21 mm nearer the cameras than the tip with
        PIP ~75 against ~95-103 (TIR s18 index, TIM s13 index, TMR s11 and TIM s46 middle; session 11's
        "stereo-only fingers"). Measured 2 against None by IK-only replay of the start tree's (5e2447b)
        recorded solve inputs with the rays added where the pipeline adds them (/tmp/s12/pairs/rp1.py;
        null replay = the full runs on all 662), then full runs of every changed verdict: tuning seeds
        0-19 of the 12 fold movements and I M R, 40-59 of CH TIMR TIM TMR TIR (362): won IM s4, TIM
        s13, TIR s18, lost none; held-out 20-39 of the 12 fold movements and 22 of I M R (300): won MR
        s27, TI s29, lost none; off-default seeds 0-2 of the 17 (51): no verdict changed. It acts (a
        two-ray solve taken) in 280 / 205 / 25 of them; never in T or OH. Won TIR s18's index 18.8 mm
        -> pass. Without the flex gate: TM s0 lost; without the PIP gate: MR s37, TMR s46, TIR s34
        lost. None: off.
    ray_xyz : a tip without a stereo point that the IK solved on one view's camera
        ray (``IKConfig.ray_solve``) gets that solved tip as its ``xyz``, marked
        ``"source": "ray"`` (stereo points are ``"stereo"``); False leaves it null.
    grey_wall_flat : each view's first frame decides (vision/grey_wall.py): a grey frame (no colour)
        on a background that is not dark (45 % or less of it below grey 50, the tracker's own
        rule) has the wall set to 0 in every frame, the hand's grey kept (the hand found against
        the wall's smooth model, either polarity, its mask's holes filled unless flat at the wall's
        level), so that every later stage sees the paper's dark panel. Never acts on dark or
        colour frames (the real footage). False: the earlier behaviour. On by default (session 14):
        the synthetic light wall (grey 140, seeds 0-9 of all 17) 9 -> 133 of 170, none lost (dark
        renders of the same seeds: 146); it never acts on /tmp/pool, /tmp/pool_off or /tmp/pool_off2
        (first frames of 1730 views scanned: dark). About 15 ms thread CPU a 640x480 view frame in
        NumPy; 2-5 ms compiled (vision/fastwall.py, session 16).
    grey_wall_noise_trim : (grey_wall_flat's frames only) vision/grey_wall._noise_trim: under noise the
        mask's outline pixels nearer the wall's level than the hand's grey next to them (within 2.5
        raw noise sigmas of the wall, beside hand at least 5 sigmas off it) are wall, and mask holes of
        3 px or less fill. Without noise it takes nothing (see the function): the same masks on 2394
        sampled frames of /tmp/pool_wall and /tmp/pool_wall_ho, so their verdicts stand; it never acts
        on the dark pools (grey_wall never acts there: 1900 first frames of /tmp/pool, pool_off,
        pool_off2 decide dark). On since session 16, together with grey_wall_ring_grow (see there).
        Alone (session 15): the wall with the off-default settings (noise 8, vary-look, lens,
        principal offset; /tmp/pool_walloff seeds 3-9 of all 17) 25 -> 50 of 119, won 34, lost 9 (CH
        s8, OH s3 s8, R s7 s8, TI s7, TMR s3, TR s3 s6: mostly the thumb's depth, held from a 2-5 px
        2-D point, although the masks near every tip are closer to the truth); held-out (seeds 0-2,
        /tmp/pool_walloff_ho) 17 -> 21 of 51, won 14, lost 10 (8 of them seed 1, side light from +x:
        the thumb 26-63 mm off).
        A truth mask (the dark render's, the noisy grey kept) passes all 6 of OH s4 s5, T s3 s4,
        I s3 s4: the mask's 1-2 px outline is what fails there.
    grey_wall_ring_grow : (grey_wall_flat's frames only, and only noisy ones: the unblurred frame's robust
        sigma above 1 level; meant with grey_wall_noise_trim, whose trim it partly undoes where it was
        wrong) vision/grey_wall._ring_grow: the mask grows 2 px into its ring where the ring's grey,
        averaged along the outline (7x7 window), departs from the wall by more than 1.5 of that mean's
        sigmas on the hand's side: the partly covered pixels of a dark rim that noise_trim's
        single-pixel test took for the blur's halo. ON (session 16, with noise_trim; the lead's call
        against the strict rule, TEAM.md "session 16": it acts only on noisy grey walls, and there
        it wins on the tuning AND the held-out pool by far more than it loses): with noise_trim, /tmp/pool_walloff (seeds 3-9)
        25 -> 57 of 119 (noise_trim alone 50; against it +21 -14; against 81c1203 +40 -8: CH s8, IM s3
        s6, OH s8, R s7, T s5, TI s7, TR s8); held-out /tmp/pool_walloff_ho (0-2) 17 -> 29 of 51
        (noise_trim alone 21; against 81c1203 +19 -7: I IR MR T s1, TIM TMR TR s2). It never acts on
        a noise-free frame (raw sigma 0.000 on 3784 sampled /tmp/pool_wall, pool_wall_ho frames; masks
        equal on 1262 of them), so the wall pools' verdicts stand; grey_wall never acts on the dark
        pools (first frames of /tmp/pool, pool_off, pool_off2: 1900 views, none decides wall). The
        lit side's wall-level edge (session 15's item 2) it does not fix: the blur keeps what is
        above ~6 levels and the rest is below the ring mean's noise too. DESIGN.md "Session 16, the
        wall's outline under noise".
    grey_wall_unmix : (grey_wall_flat's frames only, and only noisy ones: the unblurred frame's robust
        sigma above 1 level) vision/wall_unmix.py: the mask's outer 2 px layers get the grey the dark
        panel would show, ``g - (1 - a) W`` (coverage ``a`` from the ratio against the hand's grey
        inside where that lies 20 levels or more below the wall, else from the 3x3 mask share):
        session 17's oracles on the walloff failures (the dark render's grey on grey_wall's own mask
        passes 16 of 18, the dark render's mask with the mixed grey 5 of 13). OFF: /tmp/pool_walloff
        (3-9) 57 -> 60 of 119 (+24 -21: by seed 3 -2, 4 -3, 5 +2, 6 -2, 7 +3, 8 +5, 9 0), held-out
        /tmp/pool_walloff_ho (0-2) 29 -> 26 of 51 (+4 -7). Never acts on a noise-free frame (2704
        sampled /tmp/pool_wall, pool_wall_ho frames: flattened frames equal) nor on the dark pools
        (grey_wall_flat's decision). DESIGN.md "Session 17, the wall's outline grey under noise".
    grey_wall_edge_fit : (grey_wall_flat's frames only, and only noisy ones: the unblurred frame's robust
        sigma above 1 level) vision/wall_edge.py: the edge band's pixels (within 2 px of the mask's smoothed
        edge, on and off the mask) get the grey the dark panel would show, ``g - (1 - a) W``, the coverage
        ``a`` the mean true coverage of band pixels that share three features (signed distance to the
        mask's edge, own grey, the hand's grey just inside) on renders of seeds 60-76 that no pool uses
        (data/wall_edge_cov.npz, benchmarks/fit_wall_edge.py). Outline error against the dark render
        36.5 -> 17.8 levels a pixel (wall_unmix 19.0). OFF (session 18, subsets at load ~17): walloff
        tuning, 32 sequences of CH TIMR TMR IMR TIR TIM, 7 -> 11 (+9 -5); walloff_ho held-out, 17
        sequences (one a movement), 9 -> 8 (+3 -4). It gives 0 calls on 1560 noise-free wall frames and
        never runs on a dark frame (grey_wall_flat's decision).
    grey_wall_outline, grey_wall_gaps, grey_wall_rim : (session 15, vision/grey_wall.py, acting only
        where grey_wall_flat does: never on dark or colour frames) the flattened frame made closer to
        the dark render of the same scene. outline: the mask grown 2 px into pixels whose own grey
        departs from the wall (the antialiased rim the blurred test misses where a finger's rim is
        darker than the wall and its inside brighter); gaps: wall-level regions that reach the
        outline taken out (the wedges between fingers' bases, filled as holes); rim: the outline
        pixels unmixed from the wall's grey. Against the dark render's hand on the noise-free wall
        (seeds 0-9 of all 17, every 25th frame, 1020 view frames): IoU 0.981 -> 0.996, FP 89 -> 39,
        FN 333 -> 40 px a view frame (outline + gaps). All three: wall 0-9 133 -> 138 of 170 (+23 -18,
        12 of the losses pass on the dark render); held-out wall 10-19, 116 of 170 run: 23 of the 40
        base wall-only failures won, 10 of 76 base passes lost (DESIGN.md "Session 15, the wall against
        the dark renders"); off: they lose sequences. ~3-4 ms thread CPU a view frame.
    grey_wall_rim_edge : (session 17, vision/wall_rim.unmix_edge; acting only where grey_wall_flat does)
        grey_wall_rim's unmixing with the hand's grey extrapolated to the silhouette (2 H2 - H3 from the
        mask's next two layers) and the coverage capped by the mask's own shape (replaces rim's when on).
        The inside's grey is brighter than a finger's edge, so rim read the outline 13 levels too bright
        (|error| 20.3 -> 16.8 levels, bias +13.0 -> +2.8 against the dark render, 101k outline pixels).
        With outline + gaps (pool_wall 0-9): 133 -> 139 of 170, +22 -16 (rim: 138, +23 -18); against
        rim +16 -15; held-out pool_wall_ho: 123 -> 136 (+32 -19; rim: 129, +26 -20; against rim +21 -14).
        The verdicts flip at the tracker's own noise floor: the dark render itself with
        +-1 grey on its outline pixels flips 15 of those 170 (+5 -10), so neither count tells the two
        unmixings apart (DESIGN.md "Session 17, the wall's verdicts at the tracker's noise floor").
        Off: it loses sequences. +0.45 ms thread CPU a view frame over rim's.
    grey_wall_clean_edge : (session 17, vision/wall_rim.noise_free) a view whose first frame is noise-free
        (the unblurred frame's robust sigma against the wall model at most 1 level) and turned dark by
        grey_wall_flat is flattened with outline + gaps + rim_edge, the frame nearest the dark render; a
        noisy view keeps the default mask (there the three lost: walloff 3-9, first 38 run, +3 -7). First
        views: pool_wall / pool_wall_ho 340 / 340 noise-free, walloff / walloff_ho 0 of 238 / 102, dark pools
        never flatten: only the noise-free wall's verdicts change. pool_wall 0-9: 133 -> 139 of 170 (+22 -16);
        held-out pool_wall_ho 10-19: 123 -> 136 (+32 -19); agreement with the dark render's verdict of the
        same seeds 134 -> 138 and 123 -> 142. ON (session 17, the lead's call against the strict no-loss
        rule, as for noise_trim + ring_grow in session 16; TEAM.md "session 17"): it acts on noise-free grey
        walls only, wins on tuning and on held-out by more than it loses, the frame it gives is the nearest
        to the dark render's (IoU 0.981 -> 0.996), and the losses sit at the tracker's noise floor (+-1 grey
        on the dark render's own outline flips 15 of 170, +5 -10). DESIGN.md "Session 17, the wall's verdicts
        at the tracker's noise floor".
    grey_wall_tip_profile : (session 24, vision/wall_tip_profile.py; None = off) on a view grey_wall_flat
        flattens whose first raw frame is noisy (stereo.frame_noise above 1 level), each measured, unfolded
        index, middle and ring tip (and the thumb's with ``grey_wall_tip_profile_thumb``) is placed from
        the RAW frame's departure from the wall model, averaged over 15 lines across the distal phalanx:
        each side edge is the outermost place within 1.8 radii where |departure| still reaches this
        fraction of the half profile's peak (or ``grey_wall_tip_profile_level`` grey levels where higher),
        which steps over the lit side's band at the wall's grey to the dark silhouette rim; the outer edge
        likewise on 7 lines along the axis, and the tip 0.45 of the width behind it. Reported points only
        (the trackers' filters keep their state). Under noise 8 the flattened frame's mask moved refine's
        centre +0.6 px across the finger and doubled the disparity's jitter; this estimate gives the same
        point with and without noise within 0.1 px a seed (the module's numbers). It never runs on a dark
        pool or a noise-free wall (the first frames: 0 of 1360 /tmp/pool views flattened, 340 of 340
        pool_wall views flattened and noise-free, every walloff view noisy). OFF (session 24, 0.15 with
        the thumb): the sequences' median px falls everywhere (walloff 1.90 -> 1.50, walloff_ho 2.49 ->
        1.83), but the last frame's verdicts churn: walloff 58 -> 59 of 119 (+9 -8), walloff_ho 28 -> 26
        of 51 (+3 -5); the noise-only wall pool (OH T M IM TIM TMR 3-5) 8 -> 12 of 18 (+5 -1).
    grey_wall_tip_profile_thumb : the thumb's tip too (``grey_wall_tip_profile``; default False).
    grey_wall_tip_profile_level : grey levels (default 0): ``grey_wall_tip_profile``'s side-edge level
        where it is higher than the fraction of the peak (``grey_wall_tip_profile: 0`` with a level: an
        absolute level alone).
    grey_wall_tip_profile_still : frames (default 0, off): a still tip's profile estimates averaged in each
        view over its run (each new one within 1 px of the run's mean; the last N kept; from 3 on):
        the estimate's own jitter under noise (disparity sd ~0.5 px a frame) is what is left once its
        bias is gone, and the trackers' filters, which smooth their own points, do not see it.
    grey_wall_tip_profile_along : (default True) the tip's place along the finger from the profile's outer
        edge too; False: only its centre across the finger (the tracker's place along kept).
    speed : (session 24) a named speed / accuracy preset of handmimic/speed_presets.py: "default" (the
        measured defaults) or "fast" (``tracker.thumb_refind_stereo`` off: 0.85 of the CPU a frame,
        dark seeds 0-19 311 -> 308; the costs of the other steps in that module's docstring). The preset's keys lie under the
        settings file's own (a key the file sets wins). CLI: ``--speed`` on track, bench movements
        and bench speed.
    parallel_views : speed (issue 6): the right view's tracker runs in a second thread while the
        left view's runs in the calling one (the two trackers share no state; the cross-view
        steps, thumb.stereo_pick and fold_cross, run after both, as before), so the same records,
        bit for bit. It pays where a second core is free: OpenCV and the compiled kernels release
        the GIL, the trackers' Python does not. ``stage_ms["track_left"]`` is then the left
        tracker's wall time and ``"track_right"`` the wait for the right one after it plus the
        cross-view steps. False (default): one thread, the earlier behaviour. Measured (session
        8, the 2-core machine shared by five, load 5-7, so no core was free): the records equal
        the one-thread run's to 4.9e-6 (TIMR CH TM s0, I s18); 63 % of a tracker's CPU time is
        in cv2 / numba calls (TIMR CH s0), yet per frame, alternating in one process (TIMR s0,
        both trackers), wall 19.6 ms one thread against 20.4 two, process CPU 15.9 / 16.6 ms;
        ``bench speed`` 21.2 ms against 23-26 (``--parallel-views``). Its gain needs an idle
        second core, unmeasured here.
    thumb_hidden : the thumb's tip hidden under the folded ring (hand/thumb_hidden.py, beyond
        the paper): where a view's tracked thumb point lies on the folded ring's 3-D model, the
        point is taken as the thumb's body and the tip as hidden, and the thumb's joints and its
        ``xyz`` (``"source": "hidden"``) come from the hand model (posterior mean over the eq. 6
        box) instead of eq. 9 on those points. TR, TIR, TMR, TIMR, CH x seeds 0-2: thumb fails
        13 -> 6, TR 0 -> 100 %; seeds 3-5: 14 -> 9. False: eq. 9 on the tracked points as before.
    thumb_hidden_under : (session 11; deg, None = off; default 30) with ``thumb_hidden`` on: while the solved
        ring is folded (thumb_hidden's occluder, MCP + PIP > 40 deg) and the previous frame's thumb
        has TM-FE + MCP-FE above this many degrees, the thumb is solved as hidden under the ring from
        the hand model alone (``thumb_hidden.refine_under``: refine's posterior mean without the ray
        terms: the tip hidden from both cameras, the pull to the previous thumb), whatever its tracked
        points say. With the ring folded over the crossing thumb both trackers' points end 25-65 px
        off on whatever lies nearby (little finger, index base) and an oracle with the renderer's 2-D
        thumb passes the thumb in every such failure, so the points are the fault. Measured with 30 (render_eval's
        evaluate_sequence on /tmp/pool, s11-thumb against the start tree's verdicts): tuning seeds
        0-19 of TR TIR TMR TIMR CH and 40-59 of TIR TMR TIMR CH won 12 (CH s0 s54 s56, TMR s5 s43
        s52, TIR s3 s6 s42 s51, TIMR s5 s10), lost none; it acts in every one of them and in none of
        IR MR IMR x 0-19 (the thumb open: the gate shut). One thumb made worse: CH s40 (a pass -> 15.9
        mm; the sequence fails on its middle and ring either way).
        Off-default (/tmp/pool_off, noise 8, vary-look, distortion, principal offset) TR TIR TMR TIMR
        CH IR MR IMR R x 0-2: won TIMR s1, lost none (acts in the first five only). Held-out TR
        20-39 (this tree with and without the key): won TR s22 s34, lost none (acts in 19 of 20).
        IR MR 20-39: it never acts. On since session 11's merge: the merged tree (with
        ``ik.fold_tip_inset_fist`` 0.15) with the key against the start tree on the held-out seeds
        20-39 of the 12 fold movements: with ``ik.fold_stereo_cap_mm`` 6.0 also on +16 -2, the two
        losses (TIMR s29 s38, the middle) the cap's alone (they pass with this key and without the
        cap); the tuning seeds with both +21 -0, off-default +1 -0 (TIMR s1).
    thumb_fold : (session 12; deg, None = off, the default; measured at 30) with ``thumb_hidden`` on, where it did not
        replace the thumb, the index or middle is solved folded (MCP + PIP > 40 deg) and the previous
        frame's thumb has TM-FE + MCP-FE above this many degrees: the thumb
        becomes the posterior mean over the eq. 6 box of its tracked points' capped ray misses and a
        fold posture prior (hand/thumb_fold.py; ``thumb_fold_target`` deg TM-FE, MCP-AA, MCP-FE, IP-FE,
        the renderer's fold centre, ``thumb_fold_sigma_deg`` its sigma), its ``xyz`` the mean tip
        (``"source": "fold"``). With the ring open (TM, TI, TIM) the thumb's stereo depth is 18-32 mm
        off with good 2-D (1 px of disparity ~ 11-13 mm) or its points lie on the folded middle's
        knuckle in both views; the posture gives the depth and outvotes points off the thumb.
        A prior fitted to the synthetic fold (as ``ik.fold_prior``): a real thumb folding otherwise is
        pulled toward it. CPU: ~1.2 ms a frame where it acts (thread time, constructed scene).
        Measured with 30 (/tmp/s12/thumb/ev.py = evaluate_sequence on /tmp/pool, against the start tree
        5e2447b's verdicts): tuning seeds 0-19 of the 12 fold movements and T, 40-59 of TIM TMR TIR TIMR
        CH won 9 (TM s5 s6 s16, TIM s8 s14 s47 s48 s52 s55), lost none; held-out 20-39 of the same
        won 5 (TM s20 s22 s26, TIM s25 s37), lost none; off-default (/tmp/pool_off, 17 x 0-2) won TM s0
        s1, lost none. It acts in every TM TI TIM sequence, in 12 of 27 acting TIR TMR TIMR CH ones
        (verdicts equal), never in T (0-39), IM IR MR IMR (0-19) or the off-default non-thumb ones. Without
        the folded-finger condition T 0-39 went +1 -1 (s34 / s32 15.5 mm).
        OFF (the lead, session 12): the wins need the prior's target to be the renderer's own fold.
        With the target at real thumbs' posture (IK on ../shared/data's stb_counting and dex-right
        frames with the thumb flexed and the index or middle folded: medians TM-FE 22 / 45, MCP-FE
        25 / 6, IP-FE 33 / 38; target (34, 0, 16, 36)) TM and TIM seeds 0-19 go 36 -> 2 of 40 with
        sigma 10 and 36 -> 10 with sigma 20, each lost on the thumb, 30-50 mm off: it acts in every
        TM and TIM sequence and its prior outvotes thumbs the stereo step had right. A hand that
        folds its thumb otherwise than the renderer (every real one measured) would be pulled there.
        Sigma 20 with the renderer's target: the same 40 verdicts as sigma 10.
    thumb_depth_jump_mm : (session 13; mm, None = off; 0.0, on, with ``thumb_depth_lat_k`` 2.0 and
        ``thumb_depth_all_beside``, the defaults: see the last) with ``thumb_hidden`` on, where neither it nor ``thumb_fold`` placed the thumb, the thumb is
        flexed beside a folded index or middle (thumb_fold's gate at 30 deg) and its tip is a two-view one
        (stereo, two rays): its depth change along its sight line from the previous frame's output tip is
        clamped to this + ``thumb_depth_lat_k`` x the measured tip's move across the line (hand/thumb_depth.py;
        ``"source": "held"``). A time signal, no posture target: on the renders' truth the thumb's tip
        never moves along the line of sight by more than 0.5 mm + 2 x its move across it in a frame.
        Measured (/tmp/s13/thumb/ev.py = run_sequence_dir + final_verdict on /tmp/pool, against the
        start tree dea14ef's verdicts; where it acts only, it never acts otherwise): tuning seeds 0-19
        of TI TM TIM TIR TMR TIMR CH and 40-59 of TIM TMR TIR TIMR CH (240) won TIM s8 s14 s48, lost TM s15
        (both views 20-30 px off the thumb over frames 43-51: the held, still wrong depth of those frames
        made the IK's later one-ray solve take the right view's wrong ray where the start tree took the
        left's good one); it acts in 19 TI, 18 TM, 37 TIM, no TIR TMR TIMR CH sequence. Held-out 20-39 of
        the same (140): won none, lost TM s35 (thumb 20.6 mm; seed 32's TM TIMR TI differ from the
        baseline file without it acting, and equal this tree without the key). Off-default (TI TM TIM TIR
        TMR TIMR CH T x 0-2): equal (acts in 8). OFF: -1 on tuning and held-out, both in TM.
    thumb_depth_lat_k : the allowance per mm of move across the sight line (above; 2.0).
    thumb_depth_prev_two : (false) only where the previous frame's tip was a two-view one too; run on TIM s8
        s14 s48 and TM s15 only: TIM s8 s14 lost back (their frame before the jump was a one-ray solve),
        TIM s48 won, TM s15 kept.
    thumb_depth_open_mm : (session 14, offdef; mm, None = off) with ``thumb_depth_jump_mm`` on, the same hold
        for an open thumb (the previous frame's TM-FE + MCP-FE at most 30 deg, any posture of the others):
        a two-view tip's depth change along its sight line clamped to this + ``thumb_depth_lat_k`` x its
        move across the line. On the off-default renders a still open thumb's 2-D point in one view
        jumps 2.5-5 px on single frames (side light, noise: pool_off2 M s3, T s3, TI s3), its stereo
        depth 12-28 mm. The renders' truth (17 movements, seeds 0-19 and 40-59, 17516 open-thumb frame
        pairs) moves at most 1.3 mm + 2 x the move across the line (a hand drifting in depth), so 2.5
        never holds the true motion. Measured at 2.5 (full runs, /tmp/s14/render_eval.py): off-default
        tuning pool_off2 seeds 3-9 of the 17: 88 -> 89 of 119 (won M s3, lost none); held-out pool_off
        0-2: 37 -> 37 of 51 (acts in 25); default renders, the open-thumb movements OH I M R IM IR MR
        IMR: seeds 0-19 155 -> 155 of 160 (acts in 77), held-out 20-39 149 -> 149 of 160 (acts in 31).
        The thumb-flexing movements' default pools (the lead, full runs): T TI TM TR TIM TIR TMR TIMR CH
        seeds 0-19 + CH TIMR TIM TMR TIR 40-59 214 -> 214 of 280, held-out 20-39 139 -> 139 of 180, the
        same verdicts. On since session 14 (2.5): +1 on the off-default tuning pool, nothing lost.
    thumb_depth_all_beside : (false) only with both the index and the middle folded (the cap between two
        folded fingers, TIM; in TM / TI one long neighbour is open and the thumb's cap is not boxed in):
        acts in TIM only (32 of A's 74 acting tuning sequences, 16 of its 55 held-out ones, 3 off-default);
        tuning won TIM s8 s14 s48, lost none; held-out (A's 55 acting) none won or lost (TM s35 kept);
        off-default (24) equal. It meets the rule's numbers, but the gate was chosen after A's held-out
        TM s35 loss was seen (its verdict, not its frames), so its held-out check is not blind. The lead
        therefore rendered 20 fresh TIM sequences (seeds 60-79, never looked at) and ran them with
        jump 0 both ways: 13 -> 13 passing, none won or lost (it acts: TIM s66's thumb 36.6 -> 34.0 mm).
        ON (jump 0, lat_k 2, all_beside true): tuning +3 -0, held-out and fresh seeds equal.
    """

    mono: bool = False
    mono_method: str = "paper"
    calib_frames: int = 8
    calib_origin: str = "tips"
    calib_epi_px: float | None = 8.0
    palm_tracking: bool = True
    palm_translation: str = "fit"
    palm_strict: bool = False
    palm_max_residual_mm: float | None = None
    palm_method: str | None = None
    palm_gate_mm: float = 10.0
    palm_prior_mm2: float = 500.0
    palm_min_tips: int = 1
    palm_single: str = "full"
    palm_reach_mm: float | None = 8.0
    palm_hold: str = "last"
    palm_fist_roll: float | None = None
    palm_fist_min: int = 2
    fold_pair_swap: float | None = None
    fold_creep_r: float | None = None
    fold_creep_still_r: float = 0.3
    fold_creep_hold: bool = False
    palm_forearm: float | None = 1.0
    fold_one_view: str | None = "drop"
    fold_one_view_rays_max: int | None = 2
    fold_knuckle_cue: float | None = None
    ray_xyz: bool = True
    thumb_hidden: bool = True
    thumb_hidden_under: float | None = 30.0
    thumb_fold: float | None = None
    thumb_fold_target: tuple = (55.0, 0.0, 45.0, 40.0)
    thumb_fold_sigma_deg: float = 10.0
    thumb_depth_jump_mm: float | None = 0.0
    thumb_depth_lat_k: float = 2.0
    thumb_depth_prev_two: bool = False
    thumb_depth_all_beside: bool = True
    thumb_depth_open_mm: float | None = 2.5
    parallel_views: bool = False
    grey_wall_flat: bool = True
    grey_wall_noise_trim: bool = True
    grey_wall_outline: bool = False
    grey_wall_gaps: bool = False
    grey_wall_rim: bool = False
    grey_wall_ring_grow: bool = True
    grey_wall_unmix: bool = False
    grey_wall_edge_fit: bool = False
    grey_wall_rim_edge: bool = False
    grey_wall_clean_edge: bool = True
    grey_wall_tip_profile: float | None = None
    grey_wall_tip_profile_thumb: bool = False
    grey_wall_tip_profile_level: float = 0.0
    grey_wall_tip_profile_still: int = 0
    grey_wall_tip_profile_along: bool = True
    speed: str = "default"
    tracker: Any = None
    stereo: Any = None
    ik: Any = None

    def __post_init__(self):
        from handmimic.speed_presets import SPEEDS

        if self.speed not in SPEEDS:
            raise ValueError(f"speed must be one of {', '.join(SPEEDS)}, not {self.speed!r}")
        if self.calib_frames < 1:
            raise ValueError("calib_frames must be at least 1")
        if self.grey_wall_tip_profile is not None and not 0.0 <= float(self.grey_wall_tip_profile) < 1.0:
            raise ValueError("grey_wall_tip_profile must be in [0, 1) (of the profile's peak) or null, "
                             f"got {self.grey_wall_tip_profile!r}")
        if not 0.0 <= float(self.grey_wall_tip_profile_level) < 255.0:
            raise ValueError("grey_wall_tip_profile_level must be in [0, 255) grey levels, "
                             f"got {self.grey_wall_tip_profile_level!r}")
        if int(self.grey_wall_tip_profile_still) < 0 or int(self.grey_wall_tip_profile_still) == 1:
            raise ValueError("grey_wall_tip_profile_still must be 0 (off) or at least 2 frames, "
                             f"got {self.grey_wall_tip_profile_still!r}")
        if self.grey_wall_tip_profile == 0.0 and not float(self.grey_wall_tip_profile_level) > 0.0:
            raise ValueError("grey_wall_tip_profile 0 needs grey_wall_tip_profile_level above 0 (the edges' level)")
        if self.calib_epi_px is not None and not self.calib_epi_px > 0:
            raise ValueError("calib_epi_px must be > 0 (px) or null")
        if self.calib_origin not in ("wrist", "tips"):
            raise ValueError(f"calib_origin must be 'wrist' or 'tips', not {self.calib_origin!r}")
        if self.mono_method not in ("paper", "ray"):
            raise ValueError(f"mono_method must be 'paper' or 'ray', not {self.mono_method!r}")
        if self.palm_translation not in ("fit", "wrist"):
            raise ValueError(f"palm_translation must be 'fit' or 'wrist', not {self.palm_translation!r}")
        fit_only = [k for k, on in (("palm_strict", self.palm_strict),
                                    ("palm_max_residual_mm", self.palm_max_residual_mm is not None),
                                    ("palm_translation", self.palm_translation != "fit")) if on]
        if self.palm_method is None:
            # not given: "map", unless a setting of the earlier tracker asks for it
            self.palm_method = "fit" if fit_only else "map"
        elif self.palm_method == "map" and fit_only:
            raise ValueError(f"{', '.join(fit_only)} apply to palm_method 'fit' only, not 'map'")
        if self.palm_method not in ("fit", "map"):
            raise ValueError(f"palm_method must be 'fit' or 'map', not {self.palm_method!r}")
        if not self.palm_gate_mm > 0 or not self.palm_prior_mm2 >= 0:
            raise ValueError("palm_gate_mm must be > 0 and palm_prior_mm2 >= 0")
        if int(self.palm_min_tips) < 1:
            raise ValueError("palm_min_tips must be >= 1")
        if self.palm_single not in ("fit", "rotation", "full"):
            raise ValueError(f"palm_single must be 'fit', 'rotation' or 'full', not {self.palm_single!r}")
        if self.palm_reach_mm is not None and not self.palm_reach_mm > 0:
            raise ValueError("palm_reach_mm must be > 0 or null")
        if self.palm_hold not in ("last", "prior"):
            raise ValueError(f"palm_hold must be 'last' or 'prior', not {self.palm_hold!r}")
        if self.palm_fist_roll is not None and not self.palm_fist_roll > 0:
            raise ValueError("palm_fist_roll must be > 0 (deg per frame) or null")
        if self.palm_forearm is not None and not self.palm_forearm > 0:
            raise ValueError("palm_forearm must be > 0 (deg per frame) or null")
        if self.fold_one_view is not None and self.fold_one_view not in ("rays", "drop", "both"):
            raise ValueError(f"fold_one_view must be 'rays', 'drop', 'both' or null, not {self.fold_one_view!r}")
        if self.fold_one_view_rays_max is not None and not 1 <= self.fold_one_view_rays_max <= 3:
            raise ValueError("fold_one_view_rays_max must be 1, 2, 3 or null")
        if self.fold_knuckle_cue is not None and not 0 < self.fold_knuckle_cue < 1:
            raise ValueError("fold_knuckle_cue must be in (0, 1) (a probability) or null")
        if self.fold_pair_swap is not None and not self.fold_pair_swap >= 0:
            raise ValueError("fold_pair_swap must be >= 0 (mm^2) or null")
        if self.fold_creep_r is not None and not self.fold_creep_r > 0:
            raise ValueError("fold_creep_r must be > 0 (tip radii) or null")
        if not self.fold_creep_still_r > 0:
            raise ValueError("fold_creep_still_r must be > 0 (tip radii)")
        if self.thumb_hidden_under is not None and not self.thumb_hidden_under >= 0:
            raise ValueError("thumb_hidden_under must be >= 0 (deg of thumb TM + MCP flexion) or null")
        if self.thumb_fold is not None and not self.thumb_fold >= 0:
            raise ValueError("thumb_fold must be >= 0 (deg of thumb TM + MCP flexion) or null")
        self.thumb_fold_target = tuple(float(v) for v in self.thumb_fold_target)
        if len(self.thumb_fold_target) != 4:
            raise ValueError("thumb_fold_target must be 4 deg: TM-FE, MCP-AA, MCP-FE, IP-FE")
        if not self.thumb_fold_sigma_deg > 0:
            raise ValueError("thumb_fold_sigma_deg must be > 0")
        if self.thumb_depth_jump_mm is not None and not self.thumb_depth_jump_mm >= 0:
            raise ValueError("thumb_depth_jump_mm must be >= 0 (mm along the line of sight) or null")
        if self.thumb_depth_open_mm is not None and not self.thumb_depth_open_mm >= 0:
            raise ValueError("thumb_depth_open_mm must be >= 0 (mm along the line of sight) or null")
        if not self.thumb_depth_lat_k >= 0:
            raise ValueError("thumb_depth_lat_k must be >= 0")
        if not 1 <= int(self.palm_fist_min) <= 3:
            raise ValueError("palm_fist_min must be 1, 2 or 3")

    @classmethod
    def from_dict(cls, d: dict | None) -> "PipelineConfig":
        from handmimic.hand.ik import IKConfig
        from handmimic.vision.stereo import StereoConfig
        from handmimic.vision.tracker import TrackerConfig

        d = dict(d or {})
        known = PIPELINE_KEYS
        unknown = set(d) - known
        if unknown:
            raise HandmimicError(f"unknown pipeline settings {sorted(unknown)}; expected {', '.join(sorted(known))}")
        speed = d.get("speed", "default")
        from handmimic.speed_presets import SPEEDS, apply as _apply_speed

        if speed not in SPEEDS:
            raise HandmimicError(f"bad pipeline settings: speed must be one of {', '.join(SPEEDS)}, not {speed!r}")
        d = _apply_speed(d, speed)  # the preset's keys under the file's own (speed_presets.py)
        # a key left out takes the dataclass's own default, the only one (session 13: a literal default
        # per key here disagreed with the field's, calib_epi_px's, and turned it off for every settings file)
        d = {**{f.name: f.default for f in fields(cls)
                if f.name not in ("tracker", "stereo", "ik") and f.default is not MISSING}, **d}
        try:
            return cls(mono=bool(d["mono"]), mono_method=str(d["mono_method"]),
                       calib_frames=int(d["calib_frames"]),
                       parallel_views=bool(d["parallel_views"]),
                       grey_wall_flat=bool(d["grey_wall_flat"]),
                       grey_wall_noise_trim=bool(d["grey_wall_noise_trim"]),
                       grey_wall_outline=bool(d["grey_wall_outline"]),
                       grey_wall_gaps=bool(d["grey_wall_gaps"]),
                       grey_wall_rim=bool(d["grey_wall_rim"]),
                       grey_wall_ring_grow=bool(d["grey_wall_ring_grow"]),
                       grey_wall_unmix=bool(d["grey_wall_unmix"]),
                       grey_wall_edge_fit=bool(d["grey_wall_edge_fit"]),
                       grey_wall_rim_edge=bool(d["grey_wall_rim_edge"]),
                       grey_wall_clean_edge=bool(d["grey_wall_clean_edge"]),
                       grey_wall_tip_profile=(None if d["grey_wall_tip_profile"] is None
                                              else float(d["grey_wall_tip_profile"])),
                       grey_wall_tip_profile_thumb=bool(d["grey_wall_tip_profile_thumb"]),
                       grey_wall_tip_profile_level=float(d["grey_wall_tip_profile_level"]),
                       grey_wall_tip_profile_still=int(d["grey_wall_tip_profile_still"]),
                       grey_wall_tip_profile_along=bool(d["grey_wall_tip_profile_along"]),
                       speed=str(d["speed"]),
                       calib_origin=str(d["calib_origin"]),
                       calib_epi_px=(None if d["calib_epi_px"] is None
                                     else float(d["calib_epi_px"])),
                       palm_tracking=bool(d["palm_tracking"]),
                       palm_translation=str(d["palm_translation"]),
                       palm_strict=bool(d["palm_strict"]),
                       palm_max_residual_mm=(None if d["palm_max_residual_mm"] is None
                                             else float(d["palm_max_residual_mm"])),
                       palm_method=None if d["palm_method"] is None else str(d["palm_method"]),
                       palm_gate_mm=float(d["palm_gate_mm"]),
                       palm_prior_mm2=float(d["palm_prior_mm2"]),
                       palm_min_tips=int(d["palm_min_tips"]),
                       palm_single=str(d["palm_single"]),
                       palm_reach_mm=(None if d["palm_reach_mm"] is None
                                      else float(d["palm_reach_mm"])),
                       palm_hold=str(d["palm_hold"]),
                       palm_fist_roll=(None if d["palm_fist_roll"] is None
                                       else float(d["palm_fist_roll"])),
                       palm_fist_min=int(d["palm_fist_min"]),
                       fold_pair_swap=(None if d["fold_pair_swap"] is None
                                       else float(d["fold_pair_swap"])),
                       fold_creep_r=None if d["fold_creep_r"] is None else float(d["fold_creep_r"]),
                       fold_creep_still_r=float(d["fold_creep_still_r"]),
                       fold_creep_hold=bool(d["fold_creep_hold"]),
                       palm_forearm=(None if d["palm_forearm"] is None
                                     else float(d["palm_forearm"])),
                       fold_one_view=(None if d["fold_one_view"] is None
                                      else str(d["fold_one_view"])),
                       fold_one_view_rays_max=(None if d["fold_one_view_rays_max"] is None
                                               else int(d["fold_one_view_rays_max"])),
                       fold_knuckle_cue=(None if d["fold_knuckle_cue"] is None
                                         else float(d["fold_knuckle_cue"])),
                       ray_xyz=bool(d["ray_xyz"]),
                       thumb_hidden=bool(d["thumb_hidden"]),
                       thumb_hidden_under=(None if d["thumb_hidden_under"] is None
                                           else float(d["thumb_hidden_under"])),
                       thumb_fold=(None if d["thumb_fold"] is None else float(d["thumb_fold"])),
                       thumb_fold_target=tuple(d["thumb_fold_target"]),
                       thumb_fold_sigma_deg=float(d["thumb_fold_sigma_deg"]),
                       thumb_depth_jump_mm=(None if d["thumb_depth_jump_mm"] is None
                                            else float(d["thumb_depth_jump_mm"])),
                       thumb_depth_lat_k=float(d["thumb_depth_lat_k"]),
                       thumb_depth_prev_two=bool(d["thumb_depth_prev_two"]),
                       thumb_depth_all_beside=bool(d["thumb_depth_all_beside"]),
                       thumb_depth_open_mm=(None if d["thumb_depth_open_mm"] is None
                                            else float(d["thumb_depth_open_mm"])),
                       tracker=TrackerConfig.from_dict(d.get("tracker") or {}),
                       stereo=StereoConfig.from_dict(d.get("stereo") or {}),
                       ik=IKConfig.from_dict(d.get("ik") or {}))
        except (TypeError, ValueError) as e:
            raise HandmimicError(f"bad pipeline settings: {e}") from None


# the top-level keys of a settings file (PipelineConfig's fields)
PIPELINE_KEYS = frozenset(f.name for f in fields(PipelineConfig))


@dataclass
class FrameResult:
    """One processed frame: the contract-3 record and what the sinks draw."""

    record: dict
    left: Any = None            # the left tracker's ViewResult
    right: Any = None           # the right tracker's ViewResult (None in mono)
    images: tuple = ()          # (left grey, right grey or None)
    stage_ms: dict = field(default_factory=dict)


class Sink(Protocol):
    def write(self, result: FrameResult) -> None: ...
    def close(self) -> None: ...


def _combine_state(*states) -> str:
    states = [s for s in states if s is not None]
    if "lost" in states:
        return "lost"
    if "init" in states:
        return "init"
    return "tracking"


class Pipeline:
    """Frames in, contract-3 records out.

    rig : the stereo (or monocular) rig.
    hand : a HandCalibration, or None to calibrate automatically from the first
        ``config.calib_frames`` tracked open-hand frames.
    mapper : a RobotMapper, or None for no robot joints.
    """

    def __init__(self, rig, config: PipelineConfig | None = None, hand=None, mapper=None):
        from handmimic.vision.tracker import FingertipTracker, TrackerConfig

        self.rig = rig
        self.config = config or PipelineConfig()
        if self.config.tracker is None:
            self.config.tracker = TrackerConfig()
        self.mono = bool(self.config.mono or rig is None or not rig.is_stereo)
        self.left_tracker = FingertipTracker(self.config.tracker)
        self.right_tracker = None if self.mono else FingertipTracker(self.config.tracker)
        self.matcher = None
        if not self.mono:
            from handmimic.vision.stereo import StereoConfig, StereoMatcher

            self.matcher = StereoMatcher(rig, self.config.stereo or StereoConfig())
        self.mapper = mapper
        self.calibration = hand
        self.solver = None
        self._calib_xyz: list[dict] = []
        self._calib_uv: list[dict] = []
        self._mono_solver = None
        self._last_human: dict | None = None
        self._last_robot: dict | None = None
        self._need_calib = True
        self.calib_epi_frames = 0  # calibration frames that only calib_epi_px admitted
        self._matches: dict = {}  # this frame's StereoPoints (calib_epi_px)
        self._hand_file = hand
        self._fold_cross: dict = {}  # (vision/fold_cross.py) each folded finger's last agreed pair
        self._distal: dict = {}  # (vision/fold_distal.py) finger -> the views that moved it, while folded there
        self._thumb_rs: dict = {}  # (vision/thumb_refind_stereo.py) the pair seen last frame, the images
        self._thumb_ur: dict = {}  # (vision/thumb_unreach.py) the pair seen last frame
        self._thumb_kn: dict = {}  # (vision/thumb_knuckle.py) each view's frames running with the thumb on a knuckle
        self._thumb_out_xyz: list | None = None  # (IKConfig.thumb_ray_anchor) last frame's output thumb tip
        self._views_pool = None  # (parallel_views) the right tracker's thread, made at its first frame
        self._flat = None  # (grey_wall_flat) the two views' vision/grey_wall.Flattener, made at the first frame

    def _right_async(self, image):
        """``parallel_views``: start the right tracker's update on ``image`` in its thread; a future."""
        if self._views_pool is None:
            from concurrent.futures import ThreadPoolExecutor

            self._views_pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="handmimic-right")
        return self._views_pool.submit(self.right_tracker.update, image)

    def close(self) -> None:
        """End the right view's thread (``parallel_views``); the pipeline stays usable (a later
        frame starts a new one)."""
        pool, self._views_pool = self._views_pool, None
        if pool is not None:
            pool.shutdown(wait=True)

    # -- stages ---------------------------------------------------------
    def _new_solver(self, calibration):
        """The HandSolver of ``calibration`` under this pipeline's IK config, with the rig's right camera
        centre (left camera frame; IKConfig.fold_point_rays) on a stereo rig."""
        from handmimic.hand.ik import HandSolver, IKConfig

        solver = HandSolver(calibration, self.config.ik or IKConfig())
        if self.rig is not None and self.rig.is_stereo:
            solver.right_centre = tuple(float(v) for v in self.rig.camera_center("right"))
        return solver

    def _make_solver(self, calibration):
        self.calibration = calibration
        self.solver = self._new_solver(calibration)
        self.palm = None
        if self.config.palm_tracking and self.config.palm_method == "map":
            from handmimic.hand.palm import MapPalm

            self.palm = MapPalm(calibration, gate_mm=self.config.palm_gate_mm,
                                prior_mm2=self.config.palm_prior_mm2,
                                min_tips=self.config.palm_min_tips, single=self.config.palm_single,
                                reach_mm=self.config.palm_reach_mm, hold=self.config.palm_hold)
        elif self.config.palm_tracking:
            from handmimic.hand.palm import PalmTracker

            self.palm = PalmTracker(calibration, translation=self.config.palm_translation,
                                    strict=self.config.palm_strict,
                                    max_residual_mm=self.config.palm_max_residual_mm)

    def _rays(self, uv: dict) -> dict:
        """finger -> {view: (camera centre, ray direction)} in the left camera frame (mm) of 2-D tips (px)."""
        if _RAYS_CACHE[0] and self.rig is not None:
            return _rays_cached(self, uv)
        out = {}
        for f, views in uv.items():
            for view, p in views.items():
                x, y = self.rig.normalized_points(np.asarray([p], float), view)[0]
                R, _ = self.rig.pose(view)
                out.setdefault(f, {})[view] = (self.rig.camera_center(view), R.T @ np.array([x, y, 1.0]))
        return out

    def _solve_stereo(self, xyz: dict, uv_only: dict | None = None, folded=None):
        """Calibrate (first open-hand frames) then solve; returns (joints or None, ray tips).

        folded : the set of fingers found folded in either view (their stereo depth is in doubt:
        ``IKConfig.max_tip_residual_mm``), or None."""
        if self._need_calib:
            # §4.1: the hand is calibrated from the initial pose, which every
            # (re)initialisation starts from. A hand file keeps its lengths and
            # only the pose of this session is fitted.
            got = dict(xyz)
            if self.config.calib_epi_px is not None:
                got.update(calib_epi_points(xyz, getattr(self, "_matches", None) or {}, self.config.calib_epi_px))
            if all(got.get(p) is not None for p in POINTS):
                self._calib_xyz.append({p: np.asarray(got[p], float) for p in POINTS})
                if len(got) > len(xyz):
                    self.calib_epi_frames += 1  # (calib_epi_px acted: a frame the strict rule refuses)
            if len(self._calib_xyz) >= self.config.calib_frames:
                from handmimic.hand.calibration import calibrate_hand

                base = self._hand_file
                cal = calibrate_hand(self._calib_xyz, n_initial=len(self._calib_xyz), motion=False,
                                     base=None if base is None else base.params,
                                     keep_lengths=base is not None, origin=self.config.calib_origin)
                self._make_solver(cal)
                self._need_calib = False
                if self.config.palm_forearm is not None and getattr(self, "_images", None) is not None:
                    from handmimic.hand import fist_forearm  # the forearm's axis in the calibrated pose

                    self._forearm_ref = fist_forearm.reference(self, self._images)
                log.info("hand calibrated from %d open-hand frames", len(self._calib_xyz))
        if self.solver is None:
            return None, {}
        palm = None
        if self.palm is not None:
            # MapPalm leaves out the tips the trackers found folded (the earlier PalmTracker does not)
            palm = self.palm.update(xyz, folded) if getattr(self.palm, "uses_folded", False) else self.palm.update(xyz)
            if self.config.palm_forearm is not None and getattr(self, "_images", None) is not None:
                from handmimic.hand import fist_forearm  # the held palm turned with the forearm

                palm = fist_forearm.apply(self, palm, self._images)
            if self.config.palm_fist_roll is not None and getattr(self, "_fist_uv", None):
                from handmimic.hand import fist_palm  # the held palm's roll from the folded tips' 2-D

                palm = fist_palm.apply(self, palm, folded, self._fist_uv)
        rays = self._rays(uv_only) if uv_only else None
        if self.solver.config.thumb_ray_conf_r is not None or self.solver.config.thumb_ray_conf_coast is not None:
            self.solver.ray_conf = getattr(self, "_thumb_conf", None)  # IKConfig.thumb_ray_conf_r
        self.solver.distal_tips = frozenset(getattr(self, "_distal", ()))  # (ik.fold_tip_inset_distal)
        if self.config.fold_knuckle_cue is not None or getattr(self, "knuckle_collect", False):
            from handmimic.vision import fold_knuckle_cue  # the views whose folded point is the DIP knuckle

            views = getattr(self, "_views", None)
            feats = {} if views is None or not rays else fold_knuckle_cue.features(
                self.rig, {"left": self.left_tracker, "right": self.right_tracker}, views[0], views[1],
                uv_only, rays, folded)
            self.knuckle_feats = feats
            if self.config.fold_knuckle_cue is not None:
                self.solver.knuckle_views = fold_knuckle_cue.knuckle_views(feats, self.config.fold_knuckle_cue)
        if self.solver.config.thumb_ray_anchor is not None:
            # (IKConfig.thumb_ray_anchor) the previous frame's output thumb tip, left camera frame
            self.solver.thumb_prev_xyz = self._thumb_out_xyz
        res = self.solver.solve(xyz, palm=palm, rays=rays, depth_doubt=folded)
        return dict(res.joints), res.ray_tips

    def _solve_mono(self, left_points: dict, shape):
        """Calibrate (solvePnP on the first open-hand frames) then solve; returns (joints or None, ray tips)."""
        from handmimic.hand.mono import MonoConfig, calibrate_mono, make_mono_solver

        if self._mono_solver is None:
            if all(left_points.get(p) is not None for p in POINTS):
                self._calib_uv.append({p: np.asarray(left_points[p], float) for p in POINTS})
            if len(self._calib_uv) < self.config.calib_frames:
                return None, {}
            rig = self.rig
            if rig is None:
                from handmimic.geometry.rig import Rig

                h, w = shape[:2]
                rig = Rig.ideal(w, h, baseline_mm=None)
                log.warning("no rig given: assuming a 60 degree field of view for the monocular mode")
            cal = calibrate_mono(self._calib_uv, rig, calibration=self._hand_file,
                                 n_initial=len(self._calib_uv))
            self._mono_solver = make_mono_solver(cal, rig, MonoConfig(method=self.config.mono_method),
                                                 self.config.ik, initial_uv=self._calib_uv)
        res = self._mono_solver.solve(left_points)
        return (None, {}) if res is None else (dict(res.joints), res.ray_tips)

    def _was_init_done(self) -> bool:
        return (not self._need_calib) or bool(self._calib_xyz) or bool(self._calib_uv)

    def _flatten(self, frame):
        """``grey_wall_flat``: the frame with a grey wall turned dark in each view (vision/grey_wall.py);
        the same frame where neither view acts."""
        from handmimic.vision import grey_wall

        if self._flat is None:
            kw = dict(noise_trim=self.config.grey_wall_noise_trim, outline=self.config.grey_wall_outline,
                      gaps=self.config.grey_wall_gaps, rim=self.config.grey_wall_rim,
                      ring_grow=self.config.grey_wall_ring_grow, unmix=self.config.grey_wall_unmix,
                      edge_fit=self.config.grey_wall_edge_fit,
                      rim_edge=self.config.grey_wall_rim_edge, clean_edge=self.config.grey_wall_clean_edge)
            self._flat = (grey_wall.Flattener(**kw), grey_wall.Flattener(**kw))
        left, right = self._flat[0](frame.left), self._flat[1](frame.right)
        if left is frame.left and right is frame.right:
            return frame
        return dataclasses.replace(frame, left=left, right=right)

    def _tip_profile(self, raw, left, right) -> None:
        """``grey_wall_tip_profile``: each flattened noisy view's measured tips placed from the raw frame's
        averaged profiles (vision/wall_tip_profile.py; reported points only, the filters keep their state)."""
        from handmimic.vision import wall_tip_profile

        if getattr(self, "_tipp", None) is None:
            f = self.config.grey_wall_tip_profile
            c = self.config
            kw = dict(thumb=c.grey_wall_tip_profile_thumb, level=c.grey_wall_tip_profile_level,
                      still=c.grey_wall_tip_profile_still, along=c.grey_wall_tip_profile_along)
            self._tipp = (wall_tip_profile.TipProfile(f, **kw), wall_tip_profile.TipProfile(f, **kw))
        flat = self._flat or (None, None)
        for k, (img, res, trk) in enumerate(((raw.left, left, self.left_tracker),
                                             (raw.right, right, self.right_tracker))):
            if res is not None and flat[k] is not None and flat[k].acted:
                self._tipp[k](img, res, trk)

    def _thumb_posteriors(self, human: dict, points: dict, right_points) -> None:
        """``thumb_hidden`` on: the thumb's model-based steps after the IK, in place on ``human`` and
        ``points``: thumb_hidden, then thumb_fold where it placed nothing, then thumb_depth
        (eval/ik_replay.py replays the same steps)."""
        from handmimic.hand import thumb_hidden

        q_prev = getattr(self, "_thumb_hidden_prev", None)  # the previous frame's output thumb
        replaced = thumb_hidden.apply(self, human, points, right_points)
        if not replaced and self.config.thumb_fold is not None:
            from handmimic.hand import thumb_fold  # the flexed thumb's depth from its fold posture

            replaced = thumb_fold.apply(self, human, points, right_points, q_prev)
        if self.config.thumb_depth_jump_mm is not None:
            from handmimic.hand import thumb_depth  # the flexed thumb's depth held against jumps

            thumb_depth.apply(self, human, points, q_prev, replaced)

    def process(self, frame) -> FrameResult:
        """Run every stage on one StereoFrame."""
        ms = {}
        t0 = time.perf_counter()
        raw = frame
        if self.config.grey_wall_flat:
            frame = self._flatten(frame)
        if self.config.palm_forearm is not None:
            self._images = (frame.left, frame.right)  # hand/fist_forearm.py reads both views' masks
        both = self.config.parallel_views and not self.mono and frame.right is not None
        fut = self._right_async(frame.right) if both else None
        left = self.left_tracker.update(frame.left)
        t1 = time.perf_counter()
        ms["track_left"] = (t1 - t0) * 1e3
        right = None
        if not self.mono and frame.right is not None:
            right = fut.result() if fut is not None else self.right_tracker.update(frame.right)
            if self.config.tracker.thumb_follow_stereo and self.config.tracker.thumb_follow_on:
                from handmimic.vision import thumb as _thumb  # both views' thumb tracks agree
                _thumb.stereo_pick(self.left_tracker, self.right_tracker, left, right, self.rig,
                                   getattr(self.matcher, "_ref_depth", None))
            from handmimic.vision import fold_cross  # both views' folded tips on one epipolar line
            if fold_cross.active(self.left_tracker, self.right_tracker):
                fold_cross.hold(self.left_tracker, self.right_tracker, left, right, self.rig, self._fold_cross,
                                getattr(self.matcher, "_ref_depth", None))
                if self.config.tracker.fold_cross_repick:
                    fold_cross.repick(self.left_tracker, self.right_tracker, left, right, (frame.left, frame.right),
                                      self.rig, self._fold_cross, getattr(self.matcher, "_ref_depth", None))
            from handmimic.vision import fold_id  # a one-view fold's other view on a neighbour's tip
            if fold_id.active(self.left_tracker, self.right_tracker):
                fold_id.check(self.left_tracker, self.right_tracker, left, right, (frame.left, frame.right),
                              self.rig, getattr(self.matcher, "_ref_depth", None))
            if self.config.tracker.fold_agree_r > 0:
                from handmimic.vision import fold_agree  # a one-view fold confirmed by the other view's
                if fold_agree.active(self.left_tracker, self.right_tracker):
                    fold_agree.apply(self.left_tracker, self.right_tracker, left, right, self.rig,
                                     getattr(self.matcher, "_ref_depth", None))
            if self.config.tracker.fold_column_r > 0:
                from handmimic.vision import fold_column  # two folded neighbours on one column in one view
                if fold_column.active(self.left_tracker, self.right_tracker):
                    fold_column.check(self.left_tracker, self.right_tracker, left, right, (frame.left, frame.right),
                                      self.rig, getattr(self.matcher, "_ref_depth", None), self._fold_cross)
            if self.config.tracker.fold_distal_r > 0:
                from handmimic.vision import fold_distal  # a fist's folded tip held above its distal phalanx
                moved = []
                if fold_distal.active(self.left_tracker, self.right_tracker):
                    moved = fold_distal.apply(self.left_tracker, self.right_tracker, left, right,
                                              (frame.left, frame.right), self._fold_cross)
                fold_distal.keep_moved(self._distal, moved, self.left_tracker, self.right_tracker)
            if self.config.tracker.fold_end_r > 0:
                from handmimic.vision import fold_end  # outside the fist: a folded tip above its end line
                if fold_end.active(self.left_tracker, self.right_tracker):
                    fold_end.apply(self.left_tracker, self.right_tracker, left, right,
                                   (frame.left, frame.right), self.rig)
            if self.config.tracker.fold_line_r > 0:
                from handmimic.vision import fold_line  # a folded tip on a neighbour's fold line, re-found
                if fold_line.active(self.left_tracker, self.right_tracker, self.solver):
                    fold_line.apply(self.left_tracker, self.right_tracker, left, right, (frame.left, frame.right),
                                    self.rig, self._fold_cross, getattr(self.matcher, "_ref_depth", None),
                                    self.solver)
            if self.config.tracker.thumb_refind_stereo:
                from handmimic.vision import thumb_refind_stereo  # the thumb re-found as a pair of both views
                if thumb_refind_stereo.active(self.left_tracker, self.right_tracker):
                    thumb_refind_stereo.apply(self.left_tracker, self.right_tracker, left, right,
                                              (frame.left, frame.right), self.rig, self._thumb_rs,
                                              getattr(self.matcher, "_ref_depth", None), self.solver)
            if self.config.tracker.thumb_unreach:
                from handmimic.vision import thumb_unreach  # the thumb re-found while its held pair is unreachable
                if thumb_unreach.active(self.left_tracker, self.right_tracker):
                    thumb_unreach.apply(self.left_tracker, self.right_tracker, left, right,
                                        (frame.left, frame.right), self.rig, self._thumb_ur,
                                        getattr(self.matcher, "_ref_depth", None), self.solver)
            if self.config.tracker.thumb_knuckle_r > 0:
                from handmimic.vision import thumb_knuckle  # the thumb taken off a folded finger's knuckle
                if thumb_knuckle.active(self.left_tracker, self.right_tracker, self.solver):
                    thumb_knuckle.apply(
                        self.left_tracker, self.right_tracker, left, right, (frame.left, frame.right), self.rig,
                        self.solver, self._thumb_kn, getattr(self.matcher, "_ref_depth", None))
                else:
                    self._thumb_kn.clear()
        if self.config.grey_wall_tip_profile is not None and frame is not raw:
            self._tip_profile(raw, left, right)
        t2 = time.perf_counter()
        ms["track_right"] = (t2 - t1) * 1e3
        state = _combine_state(left.state, None if right is None else right.state)
        if not self.mono and frame.right is None:
            state = "lost"

        points: dict[str, dict] = {}
        xyz: dict[str, Any] = {}
        uv_only: dict[str, dict] = {}
        collided: set = set()
        matches: dict = {}
        for p in POINTS:
            uv = left.points.get(p) if left.points else None
            points[p] = {"left": None if uv is None else [float(uv[0]), float(uv[1])],
                         "right": None, "xyz": None}
        if state == "tracking" and self.matcher is not None:
            # the trackers' fold flags: a tip found folded in one view only is matched from that view
            folded = {"left": getattr(self.left_tracker, "folded", None),
                      "right": getattr(self.right_tracker, "folded", None)}
            matches = self.matcher.match(frame.left, frame.right, left.points, right, folded=folded)
            self._matches = matches
            collided = set()
            for p, m in matches.items():
                if p not in points:
                    continue
                if m.right is not None:
                    points[p]["right"] = [float(m.right[0]), float(m.right[1])]
                if m.xyz is not None and m.reliable:
                    points[p]["xyz"] = [float(v) for v in m.xyz]
                    points[p]["source"] = "stereo"
                    xyz[p] = np.asarray(m.xyz, float)
            if self.matcher.config.still_frames:
                # StereoConfig.still_frames: a still point's xyz from its 2-D points averaged over its still run
                if getattr(self, "_still", None) is None:
                    from handmimic.vision.still_stereo import StillStereo

                    c = self.matcher.config
                    self._still = StillStereo(c.still_frames, c.still_r_px, c.still_min_frames)
                self._still.apply(self.rig, points, xyz)
            # tips without a 3-D point but with a 2-D one: the IK may solve them on that view's ray
            for p in ("thumb", "index", "middle", "ring"):
                if p in xyz:
                    continue
                views = {}
                if left.points and left.points.get(p) is not None:
                    views["left"] = left.points[p]
                rp = points[p]["right"] or (right.points.get(p) if right is not None and right.points else None)
                if rp is not None:
                    views["right"] = rp
                m = matches.get(p)
                if m is not None and m.reason == "collision":
                    # a one-view fold that lost to another finger's fold (stereo.fold_collision): that
                    # view's point is the other finger's tip; the finger is solved without it, unfolded
                    for v in ("left", "right"):
                        if folded.get(v) and folded[v].get(p):
                            views.pop(v, None)
                    collided.add(p)
                if views:
                    uv_only[p] = views
            if "thumb" in xyz and self.solver is not None and \
                    self.solver.config.thumb_max_residual_mm is not None:
                # the thumb's stereo tip may be one no thumb posture reaches (IKConfig.thumb_max_residual_mm:
                # a right thumb slid along the epipolar line): the IK gets its rays too
                views = {"left": left.points["thumb"]}
                if points["thumb"]["right"] is not None:
                    views["right"] = points["thumb"]["right"]
                uv_only["thumb"] = views
            self._thumb_conf = None
            if self.solver is not None and (self.solver.config.thumb_ray_conf_r is not None or
                                            self.solver.config.thumb_ray_conf_coast is not None) and \
                    len(uv_only.get("thumb") or ()) == 2:
                self._thumb_conf = thumb_view_conf(uv_only["thumb"], {"left": left, "right": right},
                                                   self.solver.config.thumb_ray_conf_r,
                                                   self.solver.config.thumb_ray_conf_coast)
        elif getattr(self, "_still", None) is not None:
            self._still.clear()  # no stereo this frame: a still run starts again
        t3 = time.perf_counter()
        ms["stereo"] = (t3 - t2) * 1e3

        human = None
        if state == "tracking":
            if self.mono:
                # mono_method "ray": the solved model's tips on the left view's rays
                human, ray_tips = self._solve_mono(left.points, frame.left.shape)
            else:
                fold = {p for t in (self.left_tracker, self.right_tracker)
                        for p, v in (getattr(t, "folded", None) or {}).items() if v}
                fold -= collided
                # the solver's own IKConfig (config.ik None = IKConfig()'s defaults): reading
                # self.config.ik here left the default run with the solver's half only (IR s1
                # index 32 mm without a config file, passed with one restating the defaults). Measured
                # (a6192da vs this, seeds 0-19): M TIMR IM IR TIR TIM 60 -> 71 of 120, no losses;
                # held-out 20-25 IM IR TIR 13 -> 13 of 18; off-default s0-2 IM IR TIR 5 -> 6 of 9
                if self.solver is not None and self.solver.config.fold_stereo_mm_per_rad is not None:
                    # IKConfig.fold_stereo_mm_per_rad: the stereo tip of a finger both views found folded
                    # goes with both views' rays (a fold one view only sees leaves the other view's point
                    # in doubt: TI seeds 4 and 17, the unfolded left point 36-38 px off)
                    both = {p for p, v in (getattr(self.left_tracker, "folded", None) or {}).items()
                            if v and (getattr(self.right_tracker, "folded", None) or {}).get(p)}
                    for p in fold & both:
                        if p in xyz and p not in uv_only and points[p]["left"] and points[p]["right"]:
                            uv_only[p] = {"left": points[p]["left"], "right": points[p]["right"]}
                    if self.solver.config.fold_epi_pair_px is not None:
                        # IKConfig.fold_epi_pair_px: a pair of folded points refused only for the
                        # epipolar check goes to the two-ray fold solve (its rays' miss weighs it)
                        self.solver.fold_pairs = fold_epi_pairs(fold & both, xyz, uv_only, matches,
                                                                self.solver.config.fold_epi_pair_px)
                    if self.config.fold_one_view is not None:
                        from handmimic.hand import fold_one_view  # a one-view fold solved as a fold

                        given = fold_one_view.apply(self, self.config.fold_one_view, fold, xyz, uv_only,
                                                    self.config.fold_one_view_rays_max)
                        if self.config.fold_one_view_rays_max is not None and self.config.fold_one_view == "drop":
                            # the IK decides per finger (IKConfig.fold_one_view_flex_deg)
                            self.solver.fold_one_view_rays = frozenset(given)
                    if self.config.fold_pair_swap is not None and len(fold & both) >= 2:
                        from handmimic.hand import fist_pairs  # two folded caps swapped in the right view

                        for a, b in fist_pairs.swap_pairs(self, uv_only, fold & both, self.config.fold_pair_swap):
                            points[a]["right"], points[b]["right"] = points[b]["right"], points[a]["right"]
                if self.config.palm_fist_roll is not None:
                    # both views' 2-D tips of the fingers the trackers found folded (hand/fist_palm.py)
                    self._fist_uv = {p: {v: points[p][v] for v in ("left", "right") if points[p][v]}
                                     for p in fold if p in ("index", "middle", "ring")}
                if self.config.fold_knuckle_cue is not None or getattr(self, "knuckle_collect", False):
                    # (fold_knuckle_cue) both views' tracker results and frames for _solve_stereo
                    self._views = ({"left": left, "right": right}, {"left": frame.left, "right": frame.right})
                if self.config.fold_creep_r is not None:
                    from handmimic.hand import fold_creep  # a folded point creeping in one view: left out

                    if getattr(self, "_creep", None) is None:
                        self._creep = fold_creep.Creep(self.config.fold_creep_r, self.config.fold_creep_still_r)
                    self._creep.apply(left, right, folded, xyz, uv_only, points,
                                      self._rays if self.config.fold_creep_hold else None)
                if self.solver is not None and (self.solver.config.fold_relax_miss_mm is not None or
                                                self.solver.config.fold_relax_sigma_mm is not None or
                                                self.solver.config.fold_stereo_track_miss_mm is not None):
                    # IKConfig.fold_relax_miss_mm / _sigma_mm: the rays through the trackers' own points (the right
                    # one before the matcher put it on the left point's epipolar line)
                    self.solver.fold_track_rays = track_rays(self, uv_only,
                                                             right.points if right is not None else None)
                human, ray_tips = self._solve_stereo(xyz, uv_only, fold)
            if self.config.ray_xyz:
                ray_points(points, ray_tips, uv_only)
            if self.config.thumb_hidden and human is not None and not self.mono:
                self._thumb_posteriors(human, points, right.points if right is not None else None)
        elif state == "init" and self._was_init_done():
            # the user shows the initial pose again (§5): the hand may have moved,
            # so its pose is fitted anew from the next open-hand frames
            self._need_calib = True
            self._calib_xyz, self._calib_uv = [], []
            if self.solver is not None:
                self.solver.reset()
            self._mono_solver = None
        if human is not None:
            self._last_human = {k: float(human[k]) for k in HUMAN_JOINTS if k in human}
        t4 = time.perf_counter()
        ms["ik"] = (t4 - t3) * 1e3

        robot = None
        if self.mapper is not None and human is not None:
            robot = self.mapper.map(self._last_human)
            self._last_robot = dict(robot)
        t5 = time.perf_counter()
        ms["mapping"] = (t5 - t4) * 1e3

        if self.solver is not None and self.solver.config.thumb_ray_anchor is not None:
            th = points.get("thumb") or {}
            self._thumb_out_xyz = None if th.get("xyz") is None else [float(v) for v in th["xyz"]]
        record = {
            "frame": int(frame.index), "t": float(frame.t), "state": state, "points": points,
            # lost or not yet solved: hold the last posture (the robot holds it too)
            "human": self._last_human,
            "robot": self._last_robot if self.mapper is not None else None,
        }
        return FrameResult(record, left, right, (frame.left, frame.right), ms)


def track_rays(pipe, uv_only: dict | None, right_points: dict | None) -> dict:
    """finger -> {view: ray} (:meth:`Pipeline._rays`, left camera frame, mm) of the long fingers ``uv_only``
    gives both views, through the left tracker's point and the RIGHT TRACKER'S OWN point ``right_points``
    [f] (px), not the matched one on the left point's epipolar line (``uv_only``'s right entry): their
    closest distance is the two trackers' disagreement across the epipolar plane, which the matched
    pair's rays (meeting by construction) do not show (``IKConfig.fold_relax_miss_mm``)."""
    if not uv_only or not right_points or pipe.rig is None:
        return {}
    uv = {}
    for f in ("index", "middle", "ring"):
        views = uv_only.get(f) or {}
        rp = right_points.get(f)
        if views.get("left") is not None and views.get("right") is not None and rp is not None:
            uv[f] = {"left": views["left"], "right": (float(rp[0]), float(rp[1]))}
    return pipe._rays(uv) if uv else {}


def _ray_view(pipe, view: str):
    """(speed, session 21: vision/speed21.py ``rays_cache``) what :meth:`Pipeline._rays` recomputed per
    tip of ``view``: (K, D, distorted, K's principal point (2,), inv(K[:2, :2]).T, R.T, camera centre), kept
    while the rig's K, D, R and T are the same arrays (a rig is not changed in place)."""
    rig = pipe.rig
    K, D, R, T = rig._view(view)
    cache = pipe.__dict__.setdefault("_ray_views", {})
    v = cache.get(view)
    keys = (K, D, R, T) if view == "right" else (K, D)  # (the left view's R and T are made per call)
    if v is None or v[0] is not rig or len(v[1]) != len(keys) or any(a is not b for a, b in zip(v[1], keys)):
        Rc, _ = rig.pose(view)
        v = (rig, keys, (K, D, bool(np.any(D)), K[:2, 2], np.linalg.inv(K[:2, :2]).T, Rc.T,
                         rig.camera_center(view)))
        cache[view] = v
    return v[2]


def _rays_cached(pipe, uv: dict) -> dict:
    """:meth:`Pipeline._rays` (``pipe``: the pipeline, or any object with its ``rig``) with each view's
    inverse intrinsics, rotation and camera centre kept (the same arithmetic on the same values: ``Rig.normalized_points``' ``(p - c) @ inv(K[:2, :2]).T`` or its
    ``cv2.undistortPoints``, ``R.T @ (x, y, 1)``; the centre a copy of ``-R.T @ T``)."""
    import cv2

    from handmimic.geometry.rig import _UNDISTORT_CRITERIA

    out = {}
    for f, views in uv.items():
        for view, p in views.items():
            K, D, dist, c, inv_t, RT, centre = _ray_view(pipe, view)
            pa = np.asarray([p], float)
            if pa.shape != (1, 2):
                x, y = pipe.rig.normalized_points(pa, view)[0]  # (its own shape checks and errors)
            elif dist:
                x, y = cv2.undistortPoints(pa.reshape(-1, 1, 2), K, D, criteria=_UNDISTORT_CRITERIA).reshape(-1, 2)[0]
            else:
                x, y = ((pa - c) @ inv_t)[0]
            out.setdefault(f, {})[view] = (centre.copy(), RT @ np.array([x, y, 1.0]))
    return out


def calib_epi_points(xyz: dict, matches: dict, limit_px: float) -> dict:
    """``PipelineConfig.calib_epi_px``: the tips missing from ``xyz`` (name -> (3,) mm, the reliable
    stereo points) whose StereoPoint in ``matches`` was refused only for the epipolar check, within
    ``limit_px`` of the line, with a triangulated point in front of the cameras: name -> (3,) mm."""
    out = {}
    for p in ("thumb", "index", "middle", "ring"):
        m = matches.get(p)
        if p in xyz or m is None or m.reason != "epipolar" or m.xyz is None or m.epipolar_px is None:
            continue
        if m.epipolar_px <= limit_px and np.all(np.isfinite(m.xyz)) and m.xyz[2] > 0:
            out[p] = np.asarray(m.xyz, float)
    return out


def ray_points(points: dict, ray_tips: dict, uv_only: dict) -> None:
    """The IK's ray tips (``PipelineConfig.ray_xyz``) into a frame's record points, in place: each
    tip solved on rays (view -> (``"left"``/``"right"``/``"both"``, tip (3,) mm)) becomes its point's
    ``xyz`` (``"source": "ray"``, ``ray_view``); a right-view ray without a matched right point gets
    the right tracker's own point (``uv_only``) as its ``right``."""
    for p, (view, tip) in ray_tips.items():
        points[p]["xyz"] = [float(v) for v in tip]
        points[p]["source"] = "ray"
        points[p]["ray_view"] = view
        if view in ("right", "both") and points[p]["right"] is None:
            # the ray came from the right tracker's own point (the matcher gave none)
            rp = uv_only[p]["right"]
            points[p]["right"] = [float(rp[0]), float(rp[1])]


def fold_epi_pairs(both: set, xyz: dict, uv_only: dict, matches: dict, limit_px: float) -> frozenset:
    """The fingers of ``both`` (long fingers both trackers found folded) that go to the IK's two-ray fold
    solve without a stereo point (``IKConfig.fold_epi_pair_px``, ``HandSolver.fold_pairs``): no 3-D
    point in ``xyz``, a 2-D point in both views in ``uv_only``, and a stereo match (``matches``: name ->
    StereoPoint) refused for the epipolar check alone with the right tracker's point at most
    ``limit_px`` px off the left point's epipolar line."""
    out = set()
    for p in both:
        m = matches.get(p)
        if p in xyz or len(uv_only.get(p) or ()) != 2 or m is None or m.reason != "epipolar":
            continue
        if m.epipolar_px is not None and m.epipolar_px <= limit_px:
            out.add(p)
    return frozenset(out)


def thumb_view_conf(views: dict, results: dict, k: float | None, coast: float | None = None) -> dict:
    """view -> the thumb's 2-D confidence in (0, 1] (``IKConfig.thumb_ray_conf_r``, ``thumb_ray_conf_coast``):
    min(1, (d / (k r))^2), d the view's thumb point's distance (px) to the nearest other tip (index, middle,
    ring) its tracker holds, r that tracker's tip radius (px) (1 where the view has no other tip or no
    radius, or ``k`` is None), times ``coast`` where the view's tracker coasted its thumb this frame
    (``ViewResult.measured``). ``views``: view -> the thumb's 2-D point; ``results``: view -> that view's
    ViewResult (or None)."""
    out = {}
    for v, uv in views.items():
        res = results.get(v)
        r = getattr(res, "radius", None)
        pts = getattr(res, "points", None) or {}
        ds = [math.hypot(float(uv[0]) - q[0], float(uv[1]) - q[1])
              for n in ("index", "middle", "ring") if (q := pts.get(n)) is not None]
        c = 1.0
        if ds and r and k is not None and k > 0:
            c = max(min(1.0, (min(ds) / (k * r)) ** 2), 1e-3)
        if coast is not None and res is not None and not (getattr(res, "measured", None) or {}).get("thumb", True):
            c *= coast
        out[v] = c
    return out


@dataclass
class RunSummary:
    """What a run did: frames, states, skipped input, speed."""

    frames: int = 0
    tracking: int = 0
    lost: int = 0
    init: int = 0
    skipped: int = 0
    seconds: float = 0.0
    interrupted: bool = False
    stage_ms: dict = field(default_factory=dict)

    @property
    def fraction_tracked(self) -> float:
        return self.tracking / self.frames if self.frames else 0.0

    @property
    def fps(self) -> float:
        return self.frames / self.seconds if self.seconds > 0 else 0.0

    def as_dict(self) -> dict:
        return {"frames": self.frames, "tracked": self.tracking, "lost": self.lost,
                "init": self.init, "fraction_tracked": round(self.fraction_tracked, 4),
                "skipped_frames": self.skipped, "seconds": round(self.seconds, 3),
                "fps": round(self.fps, 1), "interrupted": self.interrupted,
                "stage_ms_median": {k: round(float(np.median(v)), 4) for k, v in self.stage_ms.items() if v}}


def run(source: Iterable, pipeline: Pipeline, sinks: list, progress: bool = True,
        total: int | None = None, max_frames: int | None = None) -> RunSummary:
    """Drive ``source`` (StereoFrames) through ``pipeline`` into ``sinks``.

    Ctrl-C ends the run cleanly: every sink is closed (flushed) and the summary
    says ``interrupted``. A sink that fails is logged and dropped; the run goes on.
    """
    from tqdm import tqdm

    summary = RunSummary(stage_ms={s: [] for s in STAGES})
    bar = tqdm(total=total, unit="frame", disable=not progress, leave=False, dynamic_ncols=True)
    start = time.perf_counter()
    live = list(sinks)
    try:
        for frame in source:
            res = pipeline.process(frame)
            for sink in list(live):
                try:
                    sink.write(res)
                except Exception as e:  # a sink's trouble never stops the vision loop
                    log.warning("output %s failed and was dropped: %s", type(sink).__name__, e)
                    live.remove(sink)
            summary.frames += 1
            st = res.record["state"]
            setattr(summary, st, getattr(summary, st) + 1)
            for k, v in res.stage_ms.items():
                summary.stage_ms.setdefault(k, []).append(v)
            bar.update(1)
            if summary.frames % 15 == 0:
                bar.set_postfix(state=st, tracked=f"{summary.fraction_tracked:.0%}")
            if max_frames is not None and summary.frames >= max_frames:
                break
    except KeyboardInterrupt:
        summary.interrupted = True
    finally:
        bar.close()
        summary.seconds = time.perf_counter() - start
        for sink in live:
            try:
                sink.close()
            except Exception as e:
                log.warning("closing output %s failed: %s", type(sink).__name__, e)
        summary.skipped = int(getattr(source, "skipped", 0) or 0)
    return summary
