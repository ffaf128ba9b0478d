"""Constrained inverse kinematics of the hand (paper §4.1, eq. 6-9).

Each fingertip (left camera frame, mm) is first expressed in its finger-root
frame, eq. 8: ``ft_fr = T_h^fr^-1 . T_c^h . ft_c`` where T_c^h moves the origin
to the tracked wrist point (the hand frame Oh keeps the camera's axes) and
T_h^fr is the fixed transform of the calibration (the palm orientation is
assumed constant, §4.1).

Fingers II-IV (index, middle, ring), a closed form and one scalar root:

* MCP-AA is the angle between the tip's projection on the palm plane and the
  root frame's x axis (middle: 0, eq. 6). When the tip projects close to the
  root (a curled finger) that angle is ill-defined and the previous frame's
  value is kept.
* Rotating the root frame by AA about z leaves a planar 3-link manipulator
  with DIP = 2/3 PIP (eq. 7). The tip's distance from the MCP depends on PIP
  alone, ``|L1 + L2 e(q) + L3 e(5q/3)|``, which is monotone on [0, 110] deg:
  PIP is its root (the 5/3 ratio has no closed form: a start from a
  precomputed table, then one or two safeguarded Newton steps), then MCP-FE
  follows in closed form from the direction of the tip. Out-of-reach tips
  give the nearest reachable posture; where MCP-FE hits its limit, PIP is
  re-fitted with MCP fixed (a 1-D Gauss-Newton).

Thumb: eq. 9, the distance between the measured tip and the forward
kinematics, minimised over (TM-FE, MCP-AA, MCP-FE, IP-FE) with TM-AA = 0 and
the box limits of eq. 6. The chain has 4 joints for 3 coordinates, so a small
prior toward the previous frame's joints (the paper's initial guess, "joint
angles vary little from time k-1 to time k") picks one posture in the null
space; the split between MCP and IP flexion is therefore the one nearest the
previous frame, not an observed one. The solver is a hand-rolled
Levenberg-Marquardt with an analytic Jacobian, an active set for the box, a
step solved through a 3x3 system (3 residuals), and a start at the
constant-velocity prediction; at most ``max_iterations`` (10, the paper's
"usually less than 10"), typically 2-3. It is hand-rolled rather than
``scipy.optimize.least_squares`` because one bounded SciPy call of this size
takes milliseconds (6.9 ms measured here, 10 evaluations), many times the
100 us budget for the whole hand (benchmarks/bench_ik.py); the math is plain Python floats for the same reason
(NumPy's per-call overhead dominates 3-vectors), and the same arithmetic runs compiled where numba is
present (hand/fastik.py, the same joints bit for bit on bench_ik's cases; ``fastik.use(False)``: this code).

A finger whose tip has no 3-D point but a 2-D one (the stereo match failed or
was refused) is solved on that camera's ray (``IKConfig.ray_solve``, ours, not
the paper's): the tip on the ray, the depth along it from the finger's
constant-velocity prediction in joint space (see :meth:`HandSolver.solve`).
From exact 2-D points in one view the solved index/middle/ring tip is 1.2 mm
from the truth (median; 95 % within 15 mm), the thumb's 5.3 mm (67 %), and the
MCP/PIP 1.4 deg (median; p95 13 deg) (benchmarks/bench_ik.py ``synthetic-ray``);
~200 us per hand when fingers are ray-solved in Python, ~55 us compiled (bench_ik medians);
``ray_solve: false`` holds the finger as before. A folded tip's stereo point that
no posture reaches (its depth behind the palm) goes on its left ray the same way
(``IKConfig.max_tip_residual_mm``, ours; ``null`` gives eq. 7's nearest posture).

The result never holds NaN and never leaves the limits of eq. 6: a missing or
non-finite point (and no usable ray) keeps that finger's previous joints.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

import numpy as np

from handmimic.config import dataclass_from_dict
from handmimic.errors import HandmimicError
from handmimic.hand import fastik
from handmimic.hand.calibration import HandCalibration
from handmimic.hand.model import DIP_PIP_RATIO, HUMAN_JOINTS, LIMITS, HandPose

__all__ = ["IKConfig", "IKResult", "HandSolver"]

_LONG = ("index", "middle", "ring")
_K = 1.0 + DIP_PIP_RATIO  # the DIP link's angle relative to MCP is K * PIP
_D2R = math.pi / 180.0
_R2D = 180.0 / math.pi


@dataclass
class IKConfig:
    """Settings of :class:`HandSolver` (lengths mm, angles degrees)."""

    max_iterations: int = 10  # per finger and frame (§4.1: "usually less then 10")
    tol_deg: float = 1e-2  # stop when the update is below this (1e-2 deg moves a tip by < 20 um)
    aa_min_radius: float = 0.08  # keep the previous MCP-AA while the tip projects within this fraction of the finger length (blend up to twice that)
    thumb_prior_mm_per_rad: float = 1.0  # weight of the pull toward the previous thumb joints
    thumb_lambda: float = 1.0  # initial LM damping, mm^2/rad^2 (Levenberg; x0.1 after a good step)
    follow_wrist: bool = True  # move the hand frame with the tracked wrist point (eq. 8's T_c^h)
    ray_solve: bool = True  # a finger with no 3-D tip but a 2-D one: solve it on that view's ray (False: hold it)
    ray_prior_mm_per_rad: float = 1.0  # weight of the pull toward the predicted joints in a long finger's ray solve (AA x30)
    ray_synergy_mm_per_rad: float = 0.0  # weight of PIP = (PIP max / MCP max) MCP in a long finger's ray solve (0: off; 10 measured worse)
    # the long fingers' ray solve (:meth:`_Long.solve_ray`): where its (undamped) Gauss-Newton steps end
    # worse than their start, the best posture they passed is returned instead of the last (they can cycle
    # and end far off the ray: TM seed 1's middle, 118 mm off its ray, 121 mm of tip error); False: the last.
    # A monotone variant (halving a step that raises the objective) lost M seed 0: an open ring on a ray
    # along its flexion settled at PIP 17 deg where the undamped steps had come back to 2 deg. Noticed:
    # --vary-look --noise 8 IM s0, both 2-D points of the middle 35 and 159 px off (failing either way), 18.8 -> 83.2 mm
    ray_monotone: bool = True
    # a folded tip whose stereo depth is unreachable (``max_tip_residual_mm``) and whose left ray's solve
    # misses that ray by more than this many mm holds the previous posture (:meth:`HandSolver._hold_on_ray_miss`;
    # None: the ray solve's posture as before). A right 2-D point passes within 1-2 mm of its finger; a
    # wrong one (TM s1: 8 px, 8 mm; IMR s1: 6.8 px, 4.2 mm -> MCP 90, PIP 40 deg, 27.6 mm off) does not.
    # Measured with ray_monotone (bench movements, 640x480, vs 2430751): seeds 0-2 70.6 -> 74.5 % (TM 67 ->
    # 100, IMR 67 -> 100; 5 mm: 72.5 %, IMR still failing); held-out seeds 3-5 58.8 -> 60.8 % (TMR s5; 5 mm:
    # 58.8 %); --vary-look --noise 8 seeds 0-1 61.8 -> 61.8 %.
    ray_hold_mm: float | None = 3.0
    ray_cap_mm: float = 10.0  # a candidate's distance to another view's ray counts up to this (a wrong 2-D point)
    # optional gates (None: off; measured on the synthetic movements, neither helped the joints):
    ray_max_residual_mm: float | None = None  # a ray farther than this from every reachable tip: hold the finger
    ray_max_jump_mm: float | None = None  # a ray solution this far from the previous frame's tip: hold the finger
    # a long finger's 3-D tip weighed less along the left camera's viewing ray (its stereo depth) than across
    # it (its image position): the depth residual's weight relative to the across-ray one (None: off, the
    # paper's exact tip; see :meth:`HandSolver.solve`)
    depth_weight: float | None = None
    # a long finger's 3-D tip whose depth is in doubt (``solve``'s ``depth_doubt``: in the pipeline a
    # tip the trackers found folded over the palm) and that no posture of the finger reaches within this
    # many mm, with MCP-AA left free (:meth:`HandSolver._in_plane_miss`: nearer the MCP than the curled
    # finger, i.e. its stereo depth behind the palm), is solved on the left camera's ray through that tip
    # instead (``ray_solve``'s long-finger solve, the depth from the joint-space prediction). The image
    # position is sure to ~1 px, the folded tip's stereo depth is not (IR seed 1: the right tracker's
    # folded tip 4 px off along the line, 32 mm too deep, index PIP 21 deg off; on its ray 4 deg).
    # Open tips and the total residual are not used: a palm frame 15 deg off leaves open tips 15+ mm
    # unreachable, and their ray solve went 47 mm off (TIM seed 1); a curled tip pushed sideways by it
    # (MCP-AA at its limit, 28 mm of residual, 4.7 mm of tip error: TIM seed 2) is kept.
    # Measured (bench movements, 640x480): 17 movements x seeds 0-2 49.0 -> 51.0 % (IR 33 -> 67 %, no row
    # loses; IMR p95 35.0 -> 29.2 mm, TIM 35.6 -> 41.4 mm); 14 fold movements x seeds 3-5 11/42 either
    # way (IM median 0.86 -> 1.02 deg, TMR 3.99 -> 4.37); --vary-look --noise 8 --distortion
    # --principal-offset, 11 fold movements x 2 seeds 5/22 either way, p95 mm I 36.9 -> 27.8, M 26.3 ->
    # 18.7, IM 33.2 -> 23.5, MR 38.8 -> 34.5, IMR median deg 10.5 -> 11.6. None: off (the nearest
    # reachable posture, the paper's eq. 7 as it is). See :meth:`HandSolver.solve`.
    max_tip_residual_mm: float | None = 15.0
    # a long finger whose depth is in doubt (``solve``'s ``depth_doubt``: in the pipeline a tip the trackers
    # found folded over the palm in either view) and that has no stereo point is solved on its camera rays
    # with the depth along them from the folded posture (:meth:`HandSolver._solve_fold`: MCP-FE and PIP-FE
    # near this fraction of their upper limits, MCP-AA free) instead of the constant-velocity prediction and
    # the point where the two views' rays meet. Of the postures whose tip lies on a folded tip's ray (a 40-50
    # mm stretch of depth seen from the front) the fist's is taken: the trackers flag a finger folded only
    # once it is nearly closed (PIP 80-100 deg in TI, IM, IR seeds 0-2), the true tip lay at 0-5 mm from
    # the deep end of that stretch in TI s0/s1/s2 and IR s0, and both the disparity (1 px ~ 12 mm at 626 mm:
    # TI s2's right point 4.5 px off put the meeting point 30 mm short, PIP 47 deg off) and the prediction
    # (carried through frames where the tip was lost) drift there. Beyond the paper (its eq. 7 on the
    # stereo tip). Measured (bench movements' pipeline on the trackers' cached 2-D points, 640x480):
    # seeds 0-2 29 -> 32 of 51 (TI 0 -> 67 %, IR 67 -> 100 %; no sequence lost; the 8 movements without
    # folds identical); held-out seeds 3-5, 9 fold movements: 5 -> 7 of 27 (TI s5, MR s4); --vary-look
    # --noise 8 --distortion --principal-offset, I, M, R + 9 fold movements x seeds 0-2: 13 -> 17 of 36
    # (IR s0, TMR s1, I s2, IM s2). About 0.3 ms of CPU per folded finger solved this way. The fraction matters: 0.75 10/27, 0.8 12/27 (held-out 8/27), 0.85 14/27 (7/27),
    # 0.9 12/27 (5/27) on the 9 fold movements x seeds 0-2 (baseline 11/27). ``fold_prior_stereo``: a
    # folded finger's stereo tip is replaced by its left ray's fold solve too (its image position kept,
    # its depth dropped): 12/27 (IM s1 passes; MR s1, TIM s1, TIM s2 lose a stereo depth that was right);
    # replacing it only when it lies 10-30 mm from that solve: 13/27. None: off (the prediction, as before).
    fold_prior: float | None = 0.85
    fold_prior_stereo: bool = False
    fold_prior_mm_per_rad: float = 10.0  # the weight of the folded posture against the distance to the ray
    # the thumb's stereo tip that no thumb posture (eq. 9's chain, TM-AA = 0, the eq. 6 box) reaches within
    # this many mm is solved on its camera rays instead (``solve``'s ``rays`` for the thumb, which the
    # pipeline then passes with every thumb stereo tip; the ray solve's candidates: each view's ray, and
    # the rays' meeting point, scored by their model tips' distance to both rays), its tip recorded as
    # ``"source": "ray"``. A right tracker's thumb that slides along the epipolar line over the palm
    # passes the stereo checks (TM seed 10: 5-18 px, the stereo tip 83-370 mm too deep, the chain 67-350
    # mm from it; the last frame's thumb 83.5 -> 10.2 mm); a correct stereo thumb lies within ~1 mm of
    # the chain. Beyond the paper (its eq. 9 on the stereo tip). Measured (bench movements, 640x480, with
    # thumb_refine "off"): T TM TI TIM x seeds 0-19 46 -> 47 of 80 (TM 60 -> 65 %, no sequence lost; the
    # last frame's thumb TI s6 36 -> 27, TIM s17 38 -> 16, TIM s3 36 -> 29 mm). None: off (eq. 9 on the
    # stereo tip, the earlier behaviour)
    thumb_max_residual_mm: float | None = 20.0
    # the thumb's one-ray solve (:meth:`HandSolver._solve_rays`) pulled toward the previous frame's posture
    # instead of the constant-velocity prediction (ours; the depth along one ray is free, so the prior's
    # centre sets it). A view switch of the ray solve (the other view's 2-D thumb re-found) moves the
    # posture by 20-30 mm in one frame; the velocity then carries the next frame's depth past the tip and
    # nothing measured brings it back: TM seed 17, right view re-found at frame 53 (2.3 px), 4.4 mm there,
    # 28.7 mm from frame 54 on; with this key 4.6 mm to the end. Measured (bench movements, 640x480, seeds
    # 0-19, on 5f330fb): TI 70 -> 70, TM 60 -> 65 (+s11, s17, -s15: 15.9 mm), TIM 30 -> 35 (+s8), but the
    # thumb worse in TI s1 (18.7 -> 36.2 mm), s7 (-> 17.5), TM s4 (-> 16.0), s6 (-> 21.7), TIM s6 (17.1 ->
    # 21.1): a moving thumb's depth along one ray is better guessed by the velocity. Held-out seeds 20-25:
    # TI 5 -> 5, TM 3 -> 3, TIM 3 -> 2 of 6 (-s22, thumb 15.7 mm). Off: it loses sequences. False: the prediction, as before.
    thumb_ray_still: bool = False
    # the thumb's velocity (the next frame's prediction) set to 0 on a frame whose tip came from another
    # source than the previous frame's (stereo, the left ray, the right ray, both rays): the jump of a
    # switch of views is no motion of the thumb (ours). TM seed 17 28.7 -> 4.4 mm (the right view
    # re-found at frame 53). Measured (bench movements, 640x480, seeds 0-19, on 5f330fb): TI 70 -> 75
    # (+s1), TM 60 -> 60 (+s17, -s15: the left view re-found at frame 52 on a ray, the velocity had
    # carried its depth from 14.3 to 4.4 mm, with the key 14-18 mm), TIM 30 -> 30; the thumb worse in TM s4
    # (-> 16.0 mm), s6 (-> 21.7), TIM s6 (17.1 -> 21.1). The depth along one ray is not measured: whether
    # the velocity helps is chance, either way. Held-out seeds 20-25: TI 5 -> 5, TM 3 -> 3, TIM 3 -> 2
    # of 6 (-s22, thumb 15.7 mm). Off: it loses sequences. False: as before.
    thumb_ray_switch_still: bool = False
    # the thumb's ray solve with two views (:meth:`HandSolver._solve_rays`) weighs each view's ray distance
    # by that view's 2-D confidence, set by the pipeline on ``HandSolver.ray_conf`` (view -> weight in
    # (0, 1]): c_v = min(1, (d_v / (k r_v))^2), d_v the view's thumb point's distance (px) to the nearest
    # other tracked tip (index, middle, ring) of that view, r_v its tip radius (px), k this key. A thumb
    # near another finger's tip in one view is the one a folding/touching finger's outline pulls off (ours,
    # session 8 thumb2). Measured (evaluate_sequence on the default renders, TI TM TIR TIM x seeds 0-19,
    # same tree d767f0a+ with and without the key, k = 4): 52 -> 52 of 80 (won TM s11, thumb 15.9 mm ->
    # pass; lost TM s10, -> thumb 19.9 mm); the view choice differed on some frame in 53 of the 80. It does
    # not fix off-default TM s1 (with thumb_refind_stereo_partner: 38.1 -> 35.4 mm, still the LEFT ray):
    # there the thumb's STEREO tips of frames 47-51 (left point 5.4-6.4 px off, mostly disparity, the
    # chain reaches them within 0.1 mm) are 22-34 mm off and carry the prediction onto the left ray; the
    # one-ray costs then differ by 3-5 mm^2 and conf 0.30 (left) vs 0.48 (right) does not outweigh the
    # prediction's 6 mm^2. Held-out seeds 20-25 (these movements): 15 -> 15 of 24 (choice differed in 13);
    # off-default (noise 8, vary_look, distortion, principal_offset, seeds 0-2): 6 -> 5 of 12 (TM s1 lost,
    # thumb 37.1 mm; it passes without the key by luck, see thumb_refind_stereo.py). Off: no gain.
    # None: off (equal weights, as before).
    thumb_ray_conf_r: float | None = None
    # the same weighing with a view whose tracker coasted its thumb this frame (no candidate measured it)
    # weighed by this factor (in (0, 1]; with ``thumb_ray_conf_r`` the two multiply). Measured as above
    # (0.3): 52 -> 52 of 80, no verdict changed (the choice differed in 25). None: off.
    thumb_ray_conf_coast: float | None = None
    # the thumb's stereo tip farther than this many mm from the previous frame's model tip is solved on its
    # camera rays instead (as ``thumb_max_residual_mm``'s unreachable tip; needs the pipeline's thumb rays,
    # which it passes with ``thumb_max_residual_mm`` set). A reachable stereo tip can be a disparity error:
    # off-default TM s1's frames 47-51 (left point 6 px off along the epipolar line, 22-34 mm too far in
    # one frame). Rays that meet (a consistent pair, e.g. a re-find) still win as the ray solve's "both"
    # candidate. Measured (15 mm, same runs as ``thumb_ray_conf_r``): off-default TM s1 passes, with or
    # without ``thumb_refind_stereo_partner`` (partners: 38.1 mm -> pass); seeds 0-19 TI TM TIR TIM 52 -> 51
    # of 80 (lost TM s15, thumb 26.2 mm: a true fast thumb motion sent to one ray; no win); held-out seeds
    # 20-25 15 -> 14 of 24 (lost TIM s22, thumb 31.5 mm); off-default seeds 0-2 6 -> 6 of 12. Off: it loses.
    # None: off.
    thumb_max_jump_mm: float | None = None
    # (session 24, thumb helper) the thumb on two views' rays that disagree (the stereo checks refused the
    # pair, :meth:`HandSolver._solve_rays`): each candidate (the left ray's, the right ray's, "both") is pulled
    # toward the previous frame's OUTPUT thumb tip (``HandSolver.thumb_prev_xyz``, left camera frame mm, set by
    # the pipeline with this key) with this weight per mm^2, in place of 0.02 x its distance to the
    # constant-velocity prediction. Why: where the two rays nearly meet, each one-view candidate lies near
    # their crossing, whose depth is the wrong view's disparity; the other ray's distance then picks the
    # wrong view, and the prediction (joint-space velocity) follows it. Fresh TM s56 frame 38: the left point
    # 0.9 px off, the right 10.5 px off; the left ray's candidate 1.4 mm from the true tip and 4.3 mm from
    # frame 37's output, the right ray's 11.6 mm and 16.8 mm, yet the right ray won (other ray 5.1 against
    # 7.5 mm) and was carried to the end (20.4 mm). The weight that flips that frame (> 0.093) also flips
    # TM s15 frame 42 the wrong way (< 0.089: there the left ray's candidate is 6.5 mm off its own ray), so
    # it goes with ``thumb_ray_own_mm``. Measured at 0.2 with ``thumb_ray_own_mm`` 3.0 (``bench movements
    # --workers 1 --config``, all 17 movements, against c5ad504's verdicts): dark 0-19 311 -> 312 of 340
    # (+TM s5: 18.2 mm, the left point 0.9 px off, the right 5.5 px, was on the right ray); held-out 20-39
    # 307 -> 307 (+0 -0); wall 0-9 144 -> 144 (+0 -0); fresh TM TIM 40-59 28 -> 29 of 40 (+TM s56); off-default
    # T TI TM TIM 0-9 28 -> 28 (+0 -0). It also changes the view on other movements (dark 0-9: R s9 4 frames,
    # MR s9 1, IMR s9 1; no verdict changed). Caveat: TM s56, TM s5, TM s15 and TM s35 were looked at while
    # building it (0.1 keeps TM s56 lost; own 1.5 gives the same six verdicts as 3.0). None: off (the
    # prediction, 0.02). On by default since session 24 (the lead; walloff 3-9 58 -> 59, +TM s3, walloff_ho
    # 0-2 28 -> 28: +3 -0 over seven pools).
    thumb_ray_anchor: float | None = 0.2
    # (with ``thumb_ray_anchor``) a candidate whose tip lies more than this many mm off its own ray (the
    # thumb's chain cannot reach that view's ray: its 2-D point is not the thumb's tip) is left out while
    # another candidate is within it. None: off.
    thumb_ray_own_mm: float | None = 3.0
    # a folded long finger with a stereo tip (``solve``'s ``depth_doubt``) and both views' camera rays
    # through its 2-D points (``solve``'s ``rays``; the pipeline passes them with this key on): its
    # posture minimises the squared distances of its tip to BOTH rays plus the pull toward the folded
    # posture of ``fold_prior`` (weight ``fold_stereo_mm_per_rad``, mm/rad), instead of eq. 7 on the
    # triangulated point (:meth:`HandSolver._solve_fold_stereo`). The two-ray cost is the stereo
    # measurement weighed by geometry: moving the tip along the left ray by dz moves it off the right
    # ray by ~ dz * baseline / depth, so a small baseline or a far hand (1 px of disparity = 10-30 mm
    # of depth at 50 mm / 650 mm) leaves the depth to the hand model's folded posture, and a wide one
    # keeps the stereo depth. The pipeline passes the rays of a finger BOTH views found folded only (a
    # fold one view alone sees leaves the other view's point in doubt: TI seeds 4, 17, 36-38 px off).
    # Measured with the pipeline's ``calib_origin: tips`` (bench movements, 640x480, vs 1eedd7b): TI IR
    # TIR TIM I IM x seeds 0-19 67 -> 87 of 120 (TI 50 -> 65 %, IR 70 -> 90, TIR 30 -> 55, TIM 15 -> 35,
    # I 95 -> 100, IM 75 -> 90; lost TI s5, the thumb's one-ray depth 27 mm off; with the fold in either
    # view: 85; that and calib_origin "wrist": 81); held-out seeds 20-25, 17 movements: 66 -> 70 of 102 (won I 24, TI 21, TR 21/25, IR 24,
    # TIR 20/25, IMR 22; lost IM 24 (both 2-D points 22-25 px off: the earlier solve's 1 mm was luck),
    # TIR 24, MR 24 and IMR 24 (middle PIP 15.1, 15.0 deg)). None: off (the triangulated tip, as before).
    # The weight (session 6, round 2, on a6192da; last frame, index/middle/ring MCP/PIP error deg): a
    # folded tip's 2-D points are several px off (IR s12: right 4.7 px, 19.4 mm in 3-D; IR s17: 5.6 / 3.3
    # px, 18.8 mm), more than the ~1 px the ray distances (~1 mm/px at 650 mm) stand for. IR s12 index
    # PIP +26.8 (k 10), +28.7 (3), +12.7 (20 and 30, passes); IR s17 +22.7, +29.9, +16.7; IMR s5 passes
    # at 20 (middle/ring PIP -14.1/-18.2 -> -0.3/-3.6, but their tips 3.3/2.3 -> 12.1/12.3 mm off). The
    # constructed scene (tests/test_ik_fold_prior.py) shows the trade: 20 halves the error of a 3-5 px
    # disparity error at the fist (MCP 75, PIP 95) and doubles it at PIP 80 with exact rays (10 -> 13
    # deg). 20 over seeds 0-19 (bench movements, 640x480): IR 90, IM 85, TIR 60, IMR 70, TMR 25, CH 20 %
    # (70 of 120; median/p95 deg IR 0.40/21.9, IMR 3.59/36.2, CH 5.85/48.7); the session start (1eedd7b)
    # had TMR 35, and a6192da's own 20-seed row was not ready before the stop: not shown to win, left at 10.
    # IMR s5's PIP errors at near-correct tips are not the prior's: the MapPalm roots are 2-3 mm off at
    # calibration (frame 9) and 8-13 mm (mostly depth, too far) in the fist (frame 44 on), so the model's
    # MCP-to-tip distance is 44-54 mm where the truth's is 52-64 mm (same segment lengths to 0.3 mm).
    fold_stereo_mm_per_rad: float | None = 10.0
    # the fold prior's weight grows with the two rays' own disagreement (:meth:`HandSolver._fold_miss_weight`,
    # session 7): k_eff = fold_stereo_mm_per_rad * sqrt(1 + (miss / fold_stereo_miss_mm)^2), miss the
    # distance (mm) at which the two views' rays pass each other. A right point off the epipolar line
    # by e px says the 2-D points are e px off, and the disparity (along the line) is as likely off by as
    # much: the two-ray depth is then worth less against the folded posture. On at 1.5 (session 7); None:
    # off (the fixed weight, as before).
    # Why (session 7, an oracle run: stereo + IK on truth.jsonl's 2-D points): with the truth's 2-D points in place of the trackers' the
    # near-threshold joint failures all pass (TIR 14/15/16, TMR 4/6/8/15, IMR 7/9, MR 10, M 6, R 9; IR 12
    # passes with the truth's 3-D), so they come from folded tips' 2-D points a few px off (median 1.5-7 px,
    # 2-4 px of it toward the knuckle in both views), not from the IK or the calibration. A right point
    # 3-5 px off the epipolar line went with 3-5 px of disparity error (IR s12 index: 3.8 px off the line,
    # 2.9 px of disparity, stereo depth +19 mm, PIP +16 deg; TIR s14 index 3.3 / 4.8 px, -25 mm, -16 deg),
    # while right points found along the line (miss 0) mostly carry a good depth that a stronger fixed
    # prior moves off (MR s1, TMR s1, TIMR s1 middle: the fixed weight 10 already pulls them 10-24 mm).
    # Measured with 1.5 (bench movements, 640x480, vs ad6162c): seeds 0-19 TIR 50 -> 60 % (s7, s14 pass),
    # TMR 25, IMR 65, MR 65 % unchanged (43 -> 45 of 80; no sequence lost); held-out seeds 20-25, TIR TMR
    # IMR MR IR IM TIM TIMR CH: 31 -> 31 of 54; off-default (--noise 8 --vary-look --distortion
    # --principal-offset, seeds 0-2) the same 9 movements 12 -> 12 of 27; seeds 0-19 TIMR 20 -> 20 %, CH 15
    # -> 20 % (s19 passes; CH s0/s7 ring 26/33 -> 18/20 mm, TIMR s16 middle 41 -> 24 mm); IR 90 -> 95 (s12),
    # TM 55 -> 60 (s1), IM TIM M R TI unchanged: 13 movements 150 -> 155 of 260. The sequences left at 1.5 of the
    # rendered fold cases (IM IMR IR MR TIM TIR TMR, 104): 47 -> 50 (IR s12 passes); 3 mm: 49; 1.5 with
    # fold_stereo_mm_per_rad 7 (weaker at miss 0): 48 (IM s1 lost). The 3-D p95 and joint median of the
    # fold movements do not move (TIR 32.7 mm / 0.59 deg, IMR 31.6 / 3.36 -> 3.44): their p95 comes from
    # mid-movement frames with gross 2-D picks, which this leaves to the trackers.
    fold_stereo_miss_mm: float | None = 1.5
    # ``fold_stereo_track_miss_mm`` s_t (mm; session 24, depth helper): the miss factor above reads the closest
    # distance of the rays through the TRACKERS' OWN points (:func:`handmimic.pipeline.track_rays`,
    # ``HandSolver.fold_track_rays``, as ``fold_relax_miss_mm`` does) with scale s_t: a + (miss_track / s_t)^2.
    # Why: the stereo matcher moves the right point onto the left point's epipolar line, so the rays the
    # search is given meet by construction (session 23: 64 % of the relax's calls under 0.001 mm) and
    # ``fold_stereo_miss_mm``'s factor is ~1 on nearly every fold; the trackers' own rays miss by a median
    # 1.2 mm. Where the pipeline gave no trackers' rays for the finger: the given rays' miss and
    # ``fold_stereo_miss_mm`` (as before). None: off (as before).
    # Measured (session 24, depth helper): a scan of every 4th of the 640 recordings' two-ray depth-doubt calls
    # (5360): the given rays' miss under 0.001 mm on 57 % (median 0, p90 5.9 mm), the trackers' median 1.5,
    # p90 13.5 mm; the given rays never miss by 0.5 mm more than the trackers', the trackers' by more than that
    # on 37 %. So the key strengthens the prior where the matched rays meet and, with s_t > 1.5, weakens it where
    # they do not. IK replay of the 640 recordings (``ik_replay`` over /tmp/depth22/rec, against the replay of
    # main's defaults, which gives main c5ad504's verdicts but for three thumb sequences the recordings predate:
    # T s34, TM s6, TM s25): 1.5 +2 -7 (won CH s33, TIM s16; lost IM s4, IMR s14, TIM s1, TIR s18, TIR s28,
    # TIR s32, TMR s33); 4.0 +3 -12; 1.5 on the search only (the relax's prior keeping the given rays' factor)
    # +0 -1 (TIR s18). Off: the rays' depth beats a prior strengthened by the trackers' disagreement.
    fold_stereo_track_miss_mm: float | None = None
    # the fold prior's centre moves toward the finger's own stereo posture when the two rays meet
    # (:meth:`HandSolver._fold_own_centre`, session 7 round 2): the targets of ``fold_prior`` (0.85 of
    # the limits, PIP ~93.5 deg) become t + a (q_own - t), a = fold_stereo_own / (1 + (miss / s)^2),
    # s = ``fold_stereo_miss_mm`` (1.5 mm where that is None),
    # q_own the posture (eq. 7, :meth:`_Long.solve`) of the point where the two views' rays pass nearest
    # each other, miss their distance apart (mm). Fingers that end less folded than the fixed target
    # (truth PIP 80-85 deg: TMR s1, TIMR s2/s15, TIM s5 middle) and right points found on the epipolar
    # line (miss ~0: MR s1, TMR s1, TIMR s1 middle) keep their own fold; a wide miss leaves the fixed
    # centre. None: off (the fixed centre, as before).
    # Off: it loses (session 7 round 2, 5f330fb + this key, evaluate_sequence on 144 rendered fold
    # cases: CH TMR TIMR IMR seeds 0-19, TIR MR IR TIM IM subsets):
    # 0.5: 64 -> 62 passed (TMR s1, IMR s16 pass; CH s19, IM s1, TIMR s6, TIR s7 lost); p95 mm / joint
    # median deg TMR 29.4 / 0.42 -> 29.4 / 0.43, TIMR 33.8 / 5.93 -> 34.2 / 6.21, IMR 31.6 / 3.37 -> 31.6 /
    # 3.24, TIR 33.6 / 0.58 -> 34.1 / 0.65, CH 35.0 / 5.80 -> 35.1 / 6.02; held-out seeds 20-25 (CH IMR
    # TIMR TMR, 24) 12 -> 12. On 39 of them 0.25: 19 -> 17, 0.5: 18, 1.0: 18 (IM s1, TIR s7 lost at every
    # share; TMR s1 passes from 0.5). Why: rays that meet do not say the depth is right: a 2-D error ALONG
    # the epipolar line (folded tips: 1.5-7 px, mostly toward the knuckle in both views) is a disparity
    # error with miss 0, and the own posture follows it (tests/test_ik_fold_own.py: 1.6 mm ~ 2 px along
    # the baseline, 75/95 deg: 2.5 deg off with the fixed centre, 15 with the own posture's full share).
    fold_stereo_own: float | None = None
    # a folded tip's 2-D points lie toward the DIP in both views (the dark rounded end the trackers find is
    # the curled distal phalanx's lower end, the tip itself turned under it): with this fraction a, the
    # fold solves (:meth:`HandSolver._solve_fold`, :meth:`_solve_fold_stereo`, fingers in depth doubt)
    # fit the point a of the way from the tip to the DIP (the chain with L3 (1 - a)) to the rays, and
    # report the full chain's tip (:meth:`HandSolver._fold_inset`). None: off (the tip itself).
    # Why (session 9, the CH/TIMR failures' last frames): both views' folded points sit 4-8 px from the
    # tip toward the DIP in many fists (CH s10, TIMR s1/s10 middle, CH s5 index), a consistent stereo pair
    # of the wrong point the two-ray solve follows (15-26 mm, PIP 17-23 deg off).
    # Measured 0.15 against None (evaluate_sequence on the benchmark's renders, 5667755): seeds 0-19 CH
    # 8 -> 8, TIMR 9 -> 10 (s14 won), IMR 15 -> 17, TMR 7 -> 9, TIR 13 -> 13, TIM 8 -> 8 (won IMR s7 s10,
    # TIR s0 s16, TMR s4 s6; lost TIR s7 s8 at 15.3/15.4 deg): 60 -> 65 of 120, the last frame's joint
    # median 3.35 -> 2.89 deg on IMR/TMR/TIM/TIR; held-out seeds 20-25 CH 2 -> 2, TIMR 0 -> 2 (s20 s25 won,
    # tips > 15 mm 6 -> 3 of 36); off-default (--noise 8 --vary-look --distortion --principal-offset, seeds
    # 0-2, CH TIMR IMR TMR TIM TIR) 6 -> 5 of 18 (TIR s1 lost: index MCP 16.5 deg; joint mean 5.77 -> 5.63,
    # median 4.17 -> 4.75). 0.2: CH s3 and TIMR s12 lost, 0.3: CH 8 -> 7. Off: an off-default loss
    fold_tip_inset: float | None = None
    # ``fold_tip_inset`` in the fist only: applied when every long finger (index, middle, ring) is in depth
    # doubt (folded in either view) and ``fold_tip_inset`` is None. Numbers in
    # :meth:`HandSolver._fold_inset` and below (session 11: on at 0.15). None: off
    # (session 10, fist helper, 0.15 on top of ``fold_epi_pair_px`` 8, evaluate_sequence on the /tmp/s6
    # renders: seeds 0-19 CH 8 -> 8, TIMR 10 -> 11 (s14), IMR 17 -> 18 (s10) of 20; held-out seeds 20-39
    # CH 4 -> 5 (s39), TIMR 6 -> 7 (s25), IMR 15 -> 16 (s38), none lost (session 9's IMR s24 loss is gone);
    # off-default CH TIMR IMR seeds 0-2 0/0/3 -> 0/0/3 of 3, joint median CH 7.05 -> 6.46, TIMR 5.38 ->
    # 5.49, IMR 2.65 -> 3.17 deg. Left off: not yet confirmed by a 20-seed bench movements run.)
    # (session 10, the lead, 0.15 on the final tree 098e8bd with the fold-prior weights, evaluate_sequence
    # against that tree's bench movements runs: seeds 0-19 CH 8 -> 7, TIMR 12 -> 13 (s14), IMR 19 -> 20
    # (s10) of 20, CH s3 lost; held-out 20-39 CH 6 -> 7 (s39), TIMR 10 -> 11 (s25), IMR 16 -> 18 (s36 s38),
    # none lost. Off-default not run. Left off for the CH s3 loss.)
    # (session 11, fist helper, 0.15 against None on 38fa819 (the IK as on 098e8bd), /tmp/s11/fist/run.py
    # = evaluate_sequence's verdicts, against /tmp/s11/base.jsonl / base_off.jsonl: seeds 0-19 of CH TIMR
    # IMR TMR 52 -> 53 of 80 (won IMR s10, TIMR s14; lost CH s3); seeds 40-59 of CH TIMR 22 -> 25 of 40
    # (won CH s46 s50, TIMR s57), none lost; it acts on no frame of TI TM TR IM 0-19 or TIM 40-59 and on
    # 13 frames of TMR s45 (verdict equal). CH s3 is a lucky pass of the hidden thumb (thumb_hidden: no
    # left point, the right one 44 px off) at 14.5 mm that the long fingers' inset postures (each tip
    # 0.3-0.7 mm nearer the truth) move to 15.2 mm; the 0.2 inset on 40-59: +2 -1 (TIMR s51 lost), the
    # middle alone at 0.25: the same verdicts as 0.15. Off-default (--noise 8 --vary-look --distortion
    # --principal-offset, seeds 0-2 of the 12 fold movements) 22 -> 22 of 36, no verdict changed (it acts
    # on CH TIMR IMR only). Held-out 20-39 not re-run (not rendered in time): the lead's session-10 run
    # above, same IK, +4 -0. On: the one loss is the hidden thumb's, explained above.)
    fold_tip_inset_fist: float | None = 0.15
    # the inset (as fold_tip_inset) of a folded finger whose tip in a view was placed on its distal phalanx
    # by tracker.fold_distal_r (the Pipeline sets HandSolver.distal_tips: the fingers still folded there
    # since the move); 0: none, None: as the other fingers. Why (session 13): fold_tip_inset_fist 0.15
    # was measured on tips held at the middle phalanx's end; a tip moved onto the distal phalanx is
    # within 1-4 px of the truth, and the inset then puts the model's tip past it. Measured (0 with
    # tracker.fold_distal_r 3, fold_distal_end_dip 20, on the 13 tuning sequences of CH TIMR 0-19 + 40-59
    # where it moves a tip): 9 -> 8 (TIMR s55 lost: the hidden thumb 15.6 mm, which the long fingers'
    # postures move; CH s3's kind), none won. Off
    fold_tip_inset_distal: float | None = None
    # the weight of the fold prior's PIP term against its MCP term in the fold solves
    # (:meth:`HandSolver._solve_fold`, :meth:`_solve_fold_stereo`): their cost's w (PIP - target)^2 is
    # multiplied by this (session 10, fold helper; 1.0: the earlier cost, MCP and PIP pulled alike).
    # Why: a folded tip's image position leaves a one-dimensional family of (MCP, PIP) postures with
    # two branches that differ mostly in PIP (and so in depth): TMR s1's folded middle (truth MCP/PIP
    # 61/81 deg, both views' points the same wrong spot 4 px toward the knuckle) is reached by
    # (58, 104) deg 31 mm above the palm and by (56, 81) deg 52 mm above it; the two-ray distance (a
    # 50 px disparity) favours the second by 2.9 mm^2, the prior the first by 3.7 mm^2, of which 2.4
    # from the MCP term whose target (0.85 of its limit, 76.5 deg) lies 18-20 deg from both branches.
    # At the last frame the failing folds' 3-D errors are depth (13-24 mm along the view, PIP off by
    # about 1.2 deg a mm), both signs; the oracle (the truth's 2-D) passes them all. Measured
    # (evaluate_sequence's IK replayed on each frame's recorded solve inputs, equal verdicts to the
    # full runs): the PIP term doubled decides the branch by PIP. 2.0 against 1.0 (the default tree
    # 162a32f otherwise; the replay's 1.0 equals /tmp/s9/final20.json, the held-out baseline and
    # final_off.json sequence for sequence): seeds 0-19 TMR 9 -> 12, IMR 16 -> 19, MR 17 -> 18, TIR 13
    # -> 14, TIMR 9 -> 10, IM 18, TIM 9, CH 8 unchanged of 20 (won TMR s4 s13 s15, IMR s7 s9 s16, MR s1,
    # TIR s15 s16, TIMR s6; lost TIR s8, index MCP 15.4 deg); held-out seeds 20-39 of the same eight
    # movements 84 -> 97 of 160 (won CH s24 s28, IM s21, IMR s37, MR s24 s38, TIMR s20 s21 s30 s35-s38,
    # TIR s39; lost TIR s37, index MCP 15.2 deg); off-default (--noise 8 --vary-look --distortion
    # --principal-offset, seeds 0-2, the same eight) 10 -> 12 of 24 (won IM s1, TMR s1; the full runs with
    # 2.0 give the replay's verdicts). 1.5: seeds 0-19 +6 -1; 3.0: +13 -3 (CH s6, IMR s5 lost), held-out
    # +5 -2 on TMR TIR MR IM. The trade (tests/test_ik_fold_pip_gain.py): a fold shallower than the target
    # (PIP 81 against 93.5 deg) with exact rays is pulled a few degrees further up. Halving the MCP
    # term instead (PIP alone pulled harder relative to it, no stronger prior): seeds 0-19 TMR TIR MR
    # +3 -2 (TIR s7 s8, index); 0 for the MCP term: TMR TIR +4 -5 (TIR index MCP 15-25 deg).
    fold_prior_pip_gain: float = 2.0
    # the fingers ``fold_prior_pip_gain`` applies to (the others keep the earlier cost). Measured per finger
    # (session 10): on the index the gain won TIR s15 s16 s39 and lost TIR s8 s37, TI s8 s30 (all the
    # index's MCP, 15.2-21.2 deg); on the middle and ring it lost nothing. With this default (replayed as
    # above, gain 2.0 against 1.0): seeds 0-19 TMR 9 -> 12, IMR 16 -> 18, MR 17 -> 18 of 20 (won TMR s4
    # s13 s15, IMR s7 s16, MR s1), none lost on TMR TIR MR IM IMR TIM TIMR CH TI TM TR x 0-19 and IR (13
    # of 0-19); held-out seeds 20-39 (TMR TIR MR IM IMR TIM TIMR CH TI) 99 -> 110 of 180 (won CH s24 s28,
    # IMR s37, MR s24 s38, TIMR s21 s30 s35-s38), none lost; off-default 10 -> 11 of 24 (TMR s1 won),
    # none lost. ("index", "middle", "ring"): the numbers of ``fold_prior_pip_gain`` above.
    fold_prior_pip_gain_fingers: tuple = ("middle", "ring")
    # a long finger that BOTH trackers found folded whose pair the stereo matcher refused only for the
    # epipolar check (the right tracker's point off the left point's epipolar line by more than
    # ``StereoConfig.max_epipolar_px`` but at most this many px) is solved on both views' rays by
    # :meth:`HandSolver._solve_fold_stereo` (whose prior weight grows with the rays' miss,
    # ``fold_stereo_miss_mm``), not on the one ray :meth:`HandSolver._solve_fold` picks. The pipeline
    # names these fingers in ``HandSolver.fold_pairs``. None: off (the one-ray fold solve, as before).
    # Why (session 10, the fist's last frames): TIMR s15's middle, left 0.8 px and right 5.7 px off the
    # truth, 5.2 px apart across the line, went on the worse (right) ray, 17.4 mm (two rays: passes);
    # TIMR s2's middle (2.5 / 2.0 px, 4.5 px across) on the right ray, 23.5 mm (two rays: 17.0).
    # Measured 8 against None (session 10, 162a32f + this key, evaluate_sequence on the /tmp/s6 renders
    # of bench movements' sequences): seeds 0-19 of CH TIMR TIM TIR TMR IMR TI TM TR IM IR MR (217
    # rendered) +3 -0 (TIMR s15, TMR s15, IMR s7; CH 8 -> 8, TIMR 9 -> 10 of 20); held-out seeds 20-39 of
    # the same 12 movements (234) +6 -0 (TMR s25 s31, TIMR s20 s21 s37, CH s28: TIMR 3 -> 6, CH 3 -> 4,
    # TMR 13 -> 15 of 20); off-default (--noise 8 --vary-look --distortion --principal-offset, seeds
    # 0-2) CH TIMR TMR IMR TIR TIM 5 -> 5 of 18, the same verdicts. On at 8 px.
    fold_epi_pair_px: float | None = 8.0
    # the index's own weights of the fold prior (session 10, index helper; :meth:`HandSolver._fold_gains`):
    # ``fold_prior_index_pip_gain`` (None: the rule above) and ``fold_prior_index_mcp_gain`` (1.0: the
    # earlier cost) weigh the index's PIP and MCP terms of :meth:`_solve_fold` / :meth:`_solve_fold_stereo`;
    # the PIP gain alone moved the index's MCP 15-21 deg off (TIR s8 s37, TI s8 s30), the MCP gain is its
    # guard: (4.0, 3.0), the index's prior ~3x as strong with PIP 4/3 of MCP, against (None, 1.0) (the
    # earlier cost), IK-only replay of recorded solve() inputs (/tmp/s10/fold/replay.py) on CH IM IMR TIM
    # TIMR TIR TI IR: seeds 0-19 won IMR s9, TIM s11, TIMR s6, TIR s13 s15 s16; seeds 40-59 (CH TIMR) won
    # CH s42 s48, TIMR s55; held-out 20-39 won CH s21, IM s39, IR s27, TIMR s20, TIR s39; off-default
    # (seeds 0-2 of eight fold movements) won IM s1; none lost. Full evaluate_sequence runs: the 14 won
    # and the neighbours' losers (TIR s8 s37, TI s8 s30, TIMR s37 s51, IR s32) 16 -> 0 failing of 21;
    # held-out 20-39 of TIR TIMR CH TI 41 -> 47 of 80 (also TI s22 s34 won), none lost. Neighbours: (3.5,
    # 3.0), (4.0, 3.5) +13 -0; (4.5, 3.0) lost TIMR s51, TIR s37; (5.0, 4.0) lost IR s32, TIMR s51; (2.0,
    # 1.5) +6 -0 +4 -0; (1.5, 1.0) lost TI s30, TIR s8 s37; (1.0, 2.0) -13. None / 1.0: the earlier cost.
    fold_prior_index_pip_gain: float | None = 4.0
    fold_prior_index_mcp_gain: float = 3.0
    # the other ray's squared distance in :meth:`HandSolver._solve_fold_stereo` counts up to this many mm
    # (squared), as ``ray_cap_mm`` caps it in :meth:`HandSolver._solve_fold`: a folded pair whose one view
    # is several px off along the epipolar line still meets (miss ~0) at a wrong depth, and the uncapped
    # two-ray cost follows it; capped, a ray far from the folded posture on the other ray stops pulling.
    # None: uncapped (the earlier cost). Measured (session 11, foldik) by IK-only replay of 38fa819's
    # recorded solve inputs (handmimic.eval.ik_replay; its null replay equals the full runs' verdicts on
    # all 391 sequences): 6.0 against None, seeds 0-19 of the 12 fold movements and 40-59 of CH TIMR TIM
    # TMR TIR (340) +5 -0 (CH s7 s53, TIMR s57, TIR s44, TMR s42); off-default renders (51, seeds 0-2 of
    # the 17 movements) +0 -0; 4.0 +4 -2 (TIMR s51, TMR s48), 8.0 +3 -0, 12.0 +2 -0 (on the first 96).
    # Off: on the merged tree (with thumb_hidden_under 30 and fold_tip_inset_fist 0.15) it lost held-out
    # TIMR s29 (middle 17.6 mm, PIP 17.1 deg off) and s38 (middle PIP 20.3 deg off), which pass without it.
    # Session 14 (helper combo), with ``TrackerConfig.fold_end_r`` 2.0, IK-only replay of 68878b9's recordings
    # (/tmp/s14/combo/rec: 339 tuning cases, 0-19 of the 12 fold movements + 40-59 of CH TIMR TIM TMR TIR;
    # the fold_end replay equals the full runs' verdicts on all 339) against fold_end alone: 5.0 +4 -3 (won
    # TIM s11 and TIR s11, fold_end's own losses: a right-view point 10 / 21 px off along the epipolar line,
    # the tracker's own; CH s7 s53; lost CH s54, TIM s44, TIR s51: TIM s44's middle has good rays, 0.5 px
    # disparity error, and the cap lets the prior's 93.5 win, PIP 17.5 deg off), against the start tree's
    # verdicts +11 -5 (fold_end alone +9 -4); 4.0 +11 -9; 6.0 / 8.0 keep TIM s11 lost (first 97). At the
    # real target (67, 82) 5.0 is +3 -4 against that target alone. A cap cannot tell a wrong ray from a wrong
    # target: off.
    fold_stereo_cap_mm: float | None = None
    # the weight (dimensionless, on mm^2) of the squared distance of a fold solve's candidate tip to the
    # finger's previous-frame model tip in :meth:`HandSolver._solve_fold` and ``_solve_fold_stereo``: a
    # fold is continuous, and two rays that miss each other leave the choice of ray to the prior alone.
    # None: no term (the earlier cost). Measured as ``fold_stereo_cap_mm`` (session 11): 0.03 against None
    # +5 -1 on the 340 tuning sequences (won CH s50, MR s11, TIR s40 s44, TMR s50; lost TR s11: from frame
    # 39 the right view's ring is back on its tip, 1.4 px, but the term keeps the ring on the left view's
    # ray, 29 px off, that the previous frames had to take: continuity locks an error in), off-default -1
    # (TM s2, middle MCP 15.2 deg); 0.05 as 0.03, 0.1 -3, 0.01 no change. With fold_stereo_cap_mm 6.0:
    # +10 -1 (the same loss). Off. Session 14 (helper combo), with ``TrackerConfig.fold_end_r`` 2.0, IK-only
    # replay of 68878b9's recordings (339 tuning cases as ``fold_stereo_cap_mm``'s): 0.03 against fold_end
    # alone +5 -1 (won MR s5 s11, TIR s40, TMR s19 s50, most of what the target (72, 93.5) won, with no
    # target change: a time signal; lost TR s11 again), against the start tree's verdicts 270 -> 279, +14 -5
    # (fold_end's IM s12, TIM s11 s58, TIR s11 and TR s11); with ``fold_stereo_cap_mm`` 5.0 280, +15 -5 (lost
    # CH s54, IM s12, TIM s58, TIR s51, TR s11). Held-out, 178 recorded cases (20-39 of IM TI TIM TIR TMR MR
    # TM TR, IR 20-37): against fold_end alone +2 -0 (MR s32, TR s37), against the start tree +7 -1 (fold_end's
    # IM s25, the open ring 79 mm). At the real target (67, 82) (first 208 tuning cases) +1 -2 against that
    # target alone: its wins lean on the target too. CH TIMR IMR I M R held-out and the off-default renders
    # not run: off.
    fold_prev_weight: float | None = None
    # a long finger folded in ONE view only whose stereo point the pipeline also gives as two rays
    # (``PipelineConfig.fold_one_view_rays_max``; ``HandSolver.fold_one_view_rays`` names them) goes to
    # the two-ray fold solve only if the previous frame's solve had it curled (MCP + PIP >= this many
    # deg: one tracker's spurious fold flag on an open finger, TM s0's ring, keeps its stereo point),
    # its stereo point is reachable (``max_tip_residual_mm``: else the unreachable branch, as before) and,
    # with ``fold_one_view_pip_gate``, the previous PIP is at most the fold prior's PIP target (a folded
    # cap's stereo point lies on the finger's back, nearer the cameras than the tip, so it errs toward
    # too little flexion; a stereo posture curled beyond the target is not corrected by the prior).
    # Otherwise eq. 7 on the stereo point, as without the rays. Numbers: PipelineConfig.fold_one_view_rays_max.
    fold_one_view_flex_deg: float = 60.0
    fold_one_view_pip_gate: bool = True
    # session 13 (prior helper): the fold prior's shape in :meth:`HandSolver._solve_fold` and
    # :meth:`_solve_fold_stereo` (:meth:`HandSolver._fold_prior_fn`); all off, none won. Measured by IK-only
    # replay (handmimic.eval.ik_replay, recorded on dea14ef; its null replay equals the full runs on all 340)
    # on the tuning cases, seeds 0-19 of the 12 fold movements and 40-59 of CH TIMR TIM TMR TIR (267 of 340
    # pass at dea14ef). Which term decides the 77 failing long fingers of those (/tmp/s13/prior/classify.py:
    # the last solve re-run at the recorded solver state): the rays alone (prior weight 0.01) pass 3
    # (TIMR s40 s43, TMR s50); 24 pass with the target at (67, 82) deg but NOT on the rays alone, whose
    # PIP goes to 100-110 (truth PIP 80-90: TMR s1 s12 s14 s40, TIM s5 s49 s50, IR s17, MR s5...): the
    # folded tips' rays err toward MORE flexion and the target's 93.5 only halves that; 50 neither.
    # ``fold_prior_target_deg``: the (MCP, PIP) target in deg instead of ``fold_prior`` x the limits (for the
    # fold solves only; the tracker's fold line, fist_pairs and ``fold_one_view_pip_gate`` keep
    # ``fold_prior``); None: as before. The verdicts rest on the renderer's centre (its final folds: MCP
    # median 72, PIP 92, 10-90 % 63-82 / 82-103 deg): (67, 82) (stb_counting's real PIPs) 267 -> 148 (+10
    # -129; full runs of TMR s1 s40, IM s2 give the replay's verdicts); (70.5, 88) 258 -> 222 of 331
    # (+15 -51); the renderer's median (72, 92) +10 -11.
    # Together with ``TrackerConfig.fold_end_r`` 2.0 (session 13, helper combo; recorded with fold_end on,
    # /tmp/s13/combo/rec*, replayed; full runs of the 24 changed cases of (72, 92) gave the replay's
    # verdicts), against the baseline files (dea14ef) on the 300 tuning cases of IM TIM TIR TMR TI IR MR TM
    # TR CH TIMR IMR 0-19 + TIM TMR TIR 40-59 (fold_end alone +9 -4: lost IM s12, TIM s11 s58, TIR s11):
    # (72, 93.5) +16 -3 (lost only fold_end's IM s12, TIM s11, TIR s11; won back TIM s58; +7 MR s5 s11, TIM
    # s50 s51, TIR s40, TMR s0 s50 over fold_end alone), held-out 20-39 of those 12 (240) +11 -2 (IM s25,
    # fold_end's; TIMR s38 index 15.4 mm), off-default (48) +2 -1 (TIR s1 ring 15.2 mm); (72, 93.5) WITHOUT
    # fold_end (dea14ef recording) +8 -4: the two are complementary. (72, 92) +18 -6, held-out +10 -6,
    # off-default +2 -2; (74, 93) +12 -4, held-out +9 -3, off +2 -1; (76.5, 92) +13 -5; (70.5, 88) +19 -39;
    # (67, 82) +9 -112. With fold_end, fold_prior_adapt 0.5 +11 -20, fold_stereo_agree_share 0.6 +9 -7,
    # (72, 92) + agree 0.6 +17 -9, the two-ray prior weak (fold_stereo_mm_per_rad 1) +5 -81: fold_end's 2-D
    # does not make the rays alone good enough. TIM s11 is lost under every variant (the rays, not the
    # target: a shallower target makes it worse). Best: fold_end 2.0 + (72, 93.5), not on (losses above).
    fold_prior_target_deg: tuple | None = None
    # ``fold_prior_sum_share`` s in [0, 1]: that share of the prior moved from the two angles onto the
    # flexion SUM MCP + PIP (:meth:`HandSolver._fold_prior_fn`); None: the per-angle terms (as before).
    # 0.5: 261 -> 244 of 334 (+4 -21); with the target at (67, 82) against that target alone +7 -15.
    fold_prior_sum_share: float | None = None
    # ``fold_prior_depth_share`` s in [0, 1]: that share moved onto the tip's height over the palm (the
    # root frame's z, G(MCP, PIP) of the chain) against the target posture's, per reach^2; None: as before.
    # 0.5: 261 -> 249 of 334 (+1 -13); at (67, 82): +6 -4 against that target alone.
    fold_prior_depth_share: float | None = None
    # ``fold_stereo_agree_share`` a in (0, 1]: the two-ray solve's miss factor is a + (miss / s)^2 instead
    # of 1 + (miss / s)^2 (``fold_stereo_miss_mm``): rays that meet weaken the prior to a of its weight.
    # None: 1 (as before). 0.3: 261 -> 246 of 334 (+0 -15), at (67, 82) +10 -4 against that target;
    # 0.6: 257 -> 254 of 330 (+0 -3), at (67, 82) +2 -2. Less dependence on the target, but the rays
    # that meet carry the folded tips' flexion error (above): a weaker prior loses on the renders.
    fold_stereo_agree_share: float | None = None
    # ``fold_prior_adapt`` a in (0, 1]: the two-ray fold solve's target moved a of the way toward the MEAN
    # posture of this fold's own ray meeting points (:meth:`HandSolver._fold_adapt`: the posture of the
    # point where the two rays pass nearest, on each frame of the finger's current depth-doubt run whose
    # rays miss by at most ``fold_stereo_miss_mm``, from the 3rd such frame on): a per-sequence target
    # from the finger's own measurements instead of the renderer's centre (``fold_stereo_own`` took one
    # frame's). None: off. Measured as the keys above (340 tuning cases): 0.5 267 -> 252 (+4 -19; won TIM
    # s49, TMR s1...), 1.0 267 -> 221 (+4 -50); with the target at (67, 82) against that target alone 0.5
    # 148 -> 184 (+43 -7), 1.0 148 -> 184 (+54 -18). It halves the verdicts' dependence on the target, but
    # the fold's own meeting points are worse than the renderer's centre on the renders: off.
    fold_prior_adapt: float | None = None
    # ``fold_single_back_mm`` (session 15, fold helper; :meth:`HandSolver._fold_single_back`): the stereo
    # point of a long finger folded in ONE view only (in ``depth_doubt``, with a stereo point and no
    # both-views rays, or one of ``fold_one_view_rays``) moved this far away from the cameras along the
    # left camera's ray before the IK fits it (a given pair of rays rebuilt through the moved point). Why:
    # such a point is the folded view's tracker point correlated into the other view, and the correlation
    # matches the surface the camera sees (the back of the folded cap and the finger above it), not the
    # tip's centre one cap radius behind it: over 371 such points (CH TIMR TMR IMR TIM TIR seeds 0-19, every
    # frame, start tree ad8eab6) the triangulated tip lay median 4.7 mm (left-view folds) / 3.1 mm
    # (right-view folds) in front of the truth, 75 % of them in front; the right view's correlated x
    # 2-7 px left of the tip (disparity too large) while the folded view's own point is within ~1 px.
    # A masked template (``stereo.fold_mask_factor``-like, 0.6 radii) does not remove it. It acts (recorded
    # solve inputs) in 428 of the 487 sequences below, on the last frame in 67. IK-only replay
    # (``eval.ik_replay``) of the start tree's recordings, each win confirmed by a full run: 5 mm, tuning
    # (0-19 of CH TIMR TMR TIM TIR IMR IM IR MR TI TM TR I M R, 40-59 of CH TIMR TMR TIM TIR; 400) +4 -0
    # (CH s5 s15 s58, TMR s11: a one-view fold's stereo tip 8-16 mm in front, MCP or PIP 15-19 deg off);
    # held-out 20-39 of CH TIMR TMR IMR and TIM s20-26 (87) +2 -0 (CH s30, TIMR s39); off-default
    # /tmp/pool_off 0-2 of CH TIMR TMR TIM TIR IMR (18) +1 -0 (TIR s2). 4 and 6 mm: the same tuning wins;
    # 8 mm loses TIMR s49, 10 mm TIMR s0. Full benchmarks of the merged session-15 tree with 5 mm (lead,
    # `bench movements --config`, against ad8eab6's verdicts): dark 0-19 302 -> 305 (+CH s5 s15, TMR s11),
    # held-out 20-39 288 -> 290 (+CH s30, TIMR s39), pool_off 37 -> 38 (+TIR s2), but pool_off2 89 -> 88
    # (-TM s4: middle_mcp_fe 16.0 deg) and the grey wall 0-9 133 -> 132 (+M s1, -MR s1 ring_pip_fe 19.0,
    # -TIMR s8 ring_pip_fe 15.3; each checked by a rerun with and without the key); wall 10-19 123 = 123;
    # dark 40-59 of CH TIMR TIM TMR TIR 67 -> 68 (+CH s58); wall + off-default 3-9 25 = 25, 0-2 17 -> 16
    # (-TMR s2, ring 15.6 deg). None: off (the rule: it loses on three pools, two of them tuning).
    fold_single_back_mm: float | None = None
    # ``fold_point_rays`` (session 16, folddip helper; hand/fold_point_rays.py): a long finger in
    # ``depth_doubt`` whose only evidence is a stereo point (no two-view rays: a one-view fold in the
    # fist, where ``PipelineConfig.fold_one_view_rays_max`` gives none) gets the two rays from both
    # camera centres through that point and the two-ray fold solve, under ``fold_one_view_rays``' gates
    # (:meth:`HandSolver._one_view_rays_ok`; ``fold_point_rays_pip_gate``) and the two keys below; else
    # eq. 7 on the point as before. False: off. Without ``fold_point_rays_open_deg`` it acts only where
    # three long fingers are folded (CH, TIMR, IMR; one TMR tuning sequence; never in the one- and
    # two-finger folds, TIM, TIR: a log of every solve of the 487 recordings below). Over its 731 acting
    # solves on CH TMR TIMR 0-19 + 40-59 the true tip lay behind the stereo point along the left sight
    # line in 91 % (median 3.6 mm, p90 18.4). IK-only replay of session 15's recordings (/tmp/s15/fold/rec;
    # their null replay on this tree gives 81c1203's verdicts on all 120 of CH TMR TIMR 0-19 + 40-59; the
    # wins and losses below confirmed by full runs), against the start tree:
    #   open_deg None, behind None: tuning (0-19 of the 12 fold movements and I M R, 40-59 of CH TIMR TMR TIM
    #     TIR; 400) +4 -2 (won CH s4 s5 s15 s58; lost CH s49: its stereo middle 10.8 mm off at PIP 100,
    #     pulled to 93 against 104.6; TIMR s0: its index's stereo point 1 mm from the truth, moved 6 mm back
    #     by the prior, MCP 72 -> 81 against 71); held-out 20-39 of CH TIMR TMR IMR + TIM 20-26 (87) +2 -0
    #     (CH s30, TIMR s39).
    #   behind 0: tuning +4 -1 (CH s49 kept), held-out +2 -0, pool_off 0-2 of CH TIMR TMR TIM TIR IMR (18)
    #     equal, pool_off2 3-9 of CH IMR TIMR TMR (28) equal, wall 0-9 of CH IMR TIMR (30) equal. With
    #     ``fold_single_back_mm`` 5 too: tuning +5 -1 (that key alone: +4 -0, the same wins but CH s4).
    #   behind 0, open_deg 150: tuning +3 -0 (CH s4 s5 s15), held-out +1 -0 (TIMR s39), off / off2 / wall
    #     equal; 150 deg lies inside real folds' MCP + PIP (stb_counting ~142-163), so not taken.
    #   behind 0, open_deg 90 (the defaults): tuning +1 -0 (CH s4: eq. 7 put the index open, PIP 0 against
    #     91, on a stereo point 45-50 mm in front; the two-ray solve 5 mm off), held-out, off, off2, wall
    #     equal. The two-ray solve is taken in CH s4 only (16 frames) over all 296 recordings of CH TIMR
    #     IMR TMR (dark 0-59, off 0-2, off2 3-9, wall 0-9); the rays are given but refused (eq. 7, the
    #     same output) in CH s31 and TMR s45.
    # Seen: where the two-ray solve ends beyond the prior's PIP target, the next frame's PIP gate refuses
    # it and eq. 7 returns the shallow fold, so such a finger alternates frame by frame (CH s5 44-49 with
    # open_deg None); ``fold_point_rays_pip_gate`` false changed no verdict of CH TMR TIMR (120).
    fold_point_rays: bool = True
    # ``fold_point_rays_behind_mm`` (with ``fold_point_rays``): its two-ray solve is kept only when the
    # solved tip lies at least this far (mm; negative: at most that far in front) behind the stereo point
    # along the left camera's sight line (the point is a surface the camera sees, in front of the tip or
    # on it, never behind it); else eq. 7 on the point. None: always kept. Numbers above.
    fold_point_rays_behind_mm: float | None = 0.0
    # ``fold_point_rays_pip_gate``: whether ``fold_point_rays``' fingers keep ``fold_one_view_pip_gate``'s
    # test (the previous PIP within the prior's target).
    fold_point_rays_pip_gate: bool = True
    # ``fold_point_rays_open_deg`` (with ``fold_point_rays``): the rays are given only where eq. 7 on the
    # stereo point would open the folded finger, its MCP + PIP below this many deg (a point the folded
    # finger cannot reach: a correlation on another surface); None: wherever fold_point_rays applies.
    # Numbers above.
    fold_point_rays_open_deg: float | None = 90.0
    # ``fold_knuckle`` (session 17, foldknuckle helper; hand/fold_knuckle.py): the fold solves fit the
    # model's DIP, not its tip, to the ray of each view the caller names in ``HandSolver.knuckle_views``
    # (finger -> views whose folded point is the DIP knuckle); False: those views are fitted as any other.
    # Numbers in hand/fold_knuckle.py's head.
    fold_knuckle: bool = False
    # ``fold_knuckle_inset``: the share of the distal length cut from the chain fitted to a knuckle view's
    # ray (1: the DIP joint itself; as ``fold_tip_inset``).
    fold_knuckle_inset: float = 1.0
    # ``fold_knuckle_miss``: with a knuckle view, ``fold_stereo_miss_mm``'s prior weight takes the miss of the
    # knuckle hypothesis (the rays' distances from the DIP / tip ends after a first search) instead of the
    # rays' own miss (which a DIP ray and a tip ray always have); False: the rays' own.
    fold_knuckle_miss: bool = True
    # ``fold_knuckle_cls_p`` (with ``fold_knuckle``): the IK names the knuckle views itself, those whose
    # probability by hand/fold_knuckle.py's logistic model (its fold search's costs with each view on the
    # DIP, the prior's target posture's DIP -> tip against the ray, the previous posture) exceeds this;
    # None: only the caller's ``knuckle_views``. Numbers in hand/fold_knuckle.py's head.
    fold_knuckle_cls_p: float | None = None
    # ``fold_knuckle_point_rays``: also on ``fold_point_rays``' two rays through a one-view fold's stereo point
    # (False: not there). True lost CH s4 (tuning): the DIP fit ends past the prior's PIP target, the next
    # frame's PIP gate refuses the rays and eq. 7 opens the index (PIP 0 / 94 alternating, 91.5 deg off).
    fold_knuckle_point_rays: bool = False
    # ``fold_relax_w`` w (per mm^2): after each fold search (:meth:`HandSolver._solve_fold`,
    # ``_solve_fold_stereo``) the posture is refined off the searched ray by a bounded least-squares fit of
    # w sum_v d_v^2 + the fold prior (hand/fold_relax.py: the search pins the tip on one ray, and a curled
    # finger's MCP is 2.5-4 deg per mm of tip across it). None: off (the search's answer, as before).
    # Measured (session 22, depth helper, on 58afb23; against /tmp/s22/base): IK-only replay
    # (eval/ik_replay.py) of the 640 dark recordings (16 fold movements x seeds 0-39), two-view search only:
    # 0.2 tuning 0-19 +9 -2 (won CH s7, IR s17, TIMR s1 s2 s16, TIM s5, TMR s1 s14, TM s4; lost IM s12 index
    # PIP 15.7 deg, TMR s16 ring 16.2 mm), held-out 20-39 +16 -0 (CH s26 s38, IM s21 s27 s36, MR s26, R s35,
    # TIMR s34, TIM s26 s32, TIR s20, TI s32 s33 s38, TMR s26 s28). Full ``bench movements`` runs with 0.2:
    # dark 0-19 303 -> 310 of 340 (the replay's +9 -2 exactly), held-out 20-39 291 -> 307 (+16 -0, the
    # replay's), the noise-free wall 0-9 139 -> 144 (+7 -2: won CH s5, IMR s9, MR s9, TIM s5, TM s8, TMR
    # s0 s5; lost R s9 ring 15.5 mm, TIMR s5 ring 15.0 mm). With ``fold_relax_one_view`` (the one-ray
    # search too) on the first 375-423 recordings: 0.2 +22 -4, 0.1 +30 -12 (tips pulled off a bad view's
    # ray: TIM s4 16.4 mm, IMR s11 17.0 mm, TI s14). Off by default: it loses 2 dark tuning and 2 wall
    # sequences (tips at 15.0-16.2 mm and one PIP at 15.7 deg); 19 of session 21's 31 joint-only failures won.
    # Session 22's lead tried it on: 29 fold-search unit tests failed, among them exact rays far from the
    # prior's target (MCP 45, PIP 60 deg, test_ik_fold_stereo.py's wide baseline: 6.3 / 13.0 deg off against
    # 5 / 6): with w 0.2 the prior outweighs rays that meet, so it pulls good 2-D toward the renderer's fold
    # range. Next: relax only where the search's rays do not meet. Cost: scipy's least_squares, 2.4-3.1 ms a
    # call, 0.4-0.8 calls a frame on fold movements (1.3-2.3 ms a frame, /tmp/s22/relaxtime/t.py).
    # Session 23: compiled (hand/fastrelax.py, ~0.1-0.4 ms a call) and ON at 0.2, gated by fold_relax_miss_mm.
    fold_relax_w: float | None = 0.2
    # ``fold_relax_one_view``: ``fold_relax_w`` also after the one-ray fold search (:meth:`HandSolver._solve_fold`:
    # two views' rays the stereo checks refused, the other ray capped at ``ray_cap_mm``, or one view's ray);
    # False: after the two-view search (``_solve_fold_stereo``) only.
    fold_relax_one_view: bool = False
    # ``fold_relax_miss_mm`` m (mm, with ``fold_relax_w``): the refinement acts only where the two rays pass
    # more than m apart (their closest distance, :func:`_rays_nearest`: the 2-D points' disagreement across
    # the epipolar plane, a measurement); rays that meet within m (exact 2-D, or an error along the
    # epipolar line, which no miss shows) keep the search's answer. None: wherever the search acts (as in
    # session 22). The miss is that of the rays through the TRACKERS' OWN points (the pipeline's
    # ``track_rays``: the matched pair's rays meet by construction, 64 % of the calls under 0.001 mm; the
    # trackers' median 1.2 mm, 26 % under 0.5). Measured (session 23, depth helper; IK replay of the 640
    # recordings, hand/fold_relax.py's table): 0.5 with w 0.2, tuning +8 -1 (lost TMR s16, ring 16.2 mm, rays
    # 4.2 mm apart), held-out +14 -0; session 22's ungated +9 -2 / +16 -0. Full ``bench movements --workers 1
    # --config`` (w 0.2, 0.5; compiled fit) against main 83443e0 (/tmp/s23/base): dark 0-19 303 -> 310 (+8 -1,
    # the replay's lists), held-out 20-39 293 -> 307 (+14 -0, the replay's), wall 0-9 139 -> 144 (+6: CH s5,
    # IMR s9, TIM s5, TM s8, TMR s0 s5; -1: R s9 ring 15.5 mm), walloff 3-9 57 -> 58 (+2 TIR s6 s8; -1 MR s6
    # middle 15.2 mm): +30 -3 (session 22 ungated: +32 -4 over the first three).
    # ON since session 23 (the lead: +30 -3 over four pools, held-out +14 -0; the three losses
    # within 1.2 mm of the 15 mm criterion; the half-fold from exact rays keeps the search's answer). Unit tests: with w 0.2 and 0.5
    # every tests/test_ik_*.py passes but test_the_keys_are_checked's default (exact rays keep the search's
    # answer: the MCP 45 / PIP 60 fold stays the search's 6-8 deg off, test_ik_fold_relax.py).
    fold_relax_miss_mm: float | None = 0.5
    # ``fold_relax_track_rays`` (with ``fold_relax_w``; session 24, depth helper): the refinement fits the chain's
    # end to the rays through the TRACKERS' OWN points (``HandSolver.fold_track_rays``, where the pipeline gave
    # both for the finger) instead of the matched pair it was given (the right point moved onto the left point's
    # epipolar line: the left view's 2-D error kept whole, the right's across the line dropped). False: the
    # given rays (as before). Measured (session 24, IK replay of the 640 recordings as for
    # ``fold_stereo_track_miss_mm``): +1 -8 (won CH s33; lost I s6, IM s4, M s23, MR s15, MR s37, TI s29, TIM
    # s26, TIR s32): the matched pair (the left tracker's point whole) is the better one to fit. Off.
    fold_relax_track_rays: bool = False
    # ``fold_relax_sigma_mm`` s (mm, with ``fold_relax_w``): the refinement's ray weight from the rays' own
    # disagreement instead of the fixed ``fold_relax_w``: w = 1 / (s^2 + miss^2) per mm^2, miss the rays'
    # closest distance (:func:`handmimic.hand.fold_relax.miss`, through the trackers' own points where the
    # pipeline gives them). The 2-D error across each ray is taken as the floor s plus what the rays show
    # across the epipolar plane (assumed as large along it, where no miss shows it): rays that meet are
    # trusted (exact rays give their meeting posture back, wherever the fold prior's target is), rays that
    # miss by 2 mm weigh ~0.25 (session 22's fixed 0.2). None: ``fold_relax_w`` as the weight. Measured
    # (session 23, IK replay of the 640 recordings): 0.05, tuning +5 -11, held-out +9 -10 (CH s4, IMR s3 s9
    # s16, IM s16, IR s19, M s3, TIMR s7, TI s16, TMR s16, TM s3; CH s22 s24, M s29, TIM s21, TIR s28 s32,
    # TI s39, TMR s37, TM s21 s38 lost): the benchmark's folds' 2-D errors lie mostly along the epipolar
    # line, where meeting rays hide them. It alone gives exact rays of MCP 45 / PIP 60 back within 2 deg.
    fold_relax_sigma_mm: float | None = None
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        if int(self.max_iterations) != self.max_iterations or not 1 <= self.max_iterations <= 100:
            raise HandmimicError(f"ik config: max_iterations must be an integer in 1..100, got {self.max_iterations!r}")
        if not self.tol_deg > 0:
            raise HandmimicError(f"ik config: tol_deg must be > 0, got {self.tol_deg!r}")
        if self.fold_relax_w is not None and not (isinstance(self.fold_relax_w, (int, float)) and
                                                  0 < self.fold_relax_w <= 1e6):
            raise HandmimicError(f"ik config: fold_relax_w must be a number in (0, 1e6] (per mm^2) or null, "
                                 f"got {self.fold_relax_w!r}")
        if self.fold_relax_miss_mm is not None and not (isinstance(self.fold_relax_miss_mm, (int, float)) and
                                                        0 <= self.fold_relax_miss_mm <= 1e3):
            raise HandmimicError(f"ik config: fold_relax_miss_mm must be a number in [0, 1000] (mm) or null, "
                                 f"got {self.fold_relax_miss_mm!r}")
        if self.fold_relax_sigma_mm is not None and not (isinstance(self.fold_relax_sigma_mm, (int, float)) and
                                                         0 < self.fold_relax_sigma_mm <= 1e3):
            raise HandmimicError(f"ik config: fold_relax_sigma_mm must be a number in (0, 1000] (mm) or null, "
                                 f"got {self.fold_relax_sigma_mm!r}")
        if not isinstance(self.fold_relax_one_view, bool):
            raise HandmimicError(f"ik config: fold_relax_one_view must be true or false, got {self.fold_relax_one_view!r}")
        if not 0 <= self.aa_min_radius < 1:
            raise HandmimicError(f"ik config: aa_min_radius must be in [0, 1), got {self.aa_min_radius!r}")
        if not self.ray_prior_mm_per_rad > 0:
            raise HandmimicError(f"ik config: ray_prior_mm_per_rad must be > 0, got {self.ray_prior_mm_per_rad!r}")
        if not self.ray_synergy_mm_per_rad >= 0:
            raise HandmimicError(f"ik config: ray_synergy_mm_per_rad must be >= 0, got {self.ray_synergy_mm_per_rad!r}")
        if not self.ray_cap_mm > 0:
            raise HandmimicError(f"ik config: ray_cap_mm must be > 0, got {self.ray_cap_mm!r}")
        if self.depth_weight is not None and not 0 <= self.depth_weight <= 1:
            raise HandmimicError(f"ik config: depth_weight must be in [0, 1] or null, got {self.depth_weight!r}")
        if self.thumb_max_jump_mm is not None and not self.thumb_max_jump_mm > 0:
            raise HandmimicError(f"ik config: thumb_max_jump_mm must be > 0 or null, got {self.thumb_max_jump_mm!r}")
        if self.thumb_ray_conf_coast is not None and not 0 < self.thumb_ray_conf_coast <= 1:
            raise HandmimicError(f"ik config: thumb_ray_conf_coast must be in (0, 1] or null, got {self.thumb_ray_conf_coast!r}")
        for k in ("thumb_ray_anchor", "thumb_ray_own_mm"):
            v = getattr(self, k)
            if v is not None and not v >= 0:
                raise HandmimicError(f"ik config: {k} must be >= 0 or null, got {v!r}")
        if self.thumb_ray_conf_r is not None and not self.thumb_ray_conf_r > 0:
            raise HandmimicError(f"ik config: thumb_ray_conf_r must be > 0 or null, got {self.thumb_ray_conf_r!r}")
        for k in ("ray_max_residual_mm", "ray_max_jump_mm", "max_tip_residual_mm", "ray_hold_mm",
                  "thumb_max_residual_mm"):
            v = getattr(self, k)
            if v is not None and not v > 0:
                raise HandmimicError(f"ik config: {k} must be > 0 or null, got {v!r}")
        if self.fold_prior is not None and not 0 <= self.fold_prior <= 1:
            raise HandmimicError(f"ik config: fold_prior must be in [0, 1] or null, got {self.fold_prior!r}")
        if self.fold_stereo_miss_mm is not None and not self.fold_stereo_miss_mm > 0:
            raise HandmimicError(f"ik config: fold_stereo_miss_mm must be > 0 or null, got {self.fold_stereo_miss_mm!r}")
        if not isinstance(self.fold_relax_track_rays, bool):
            raise HandmimicError(f"ik config: fold_relax_track_rays must be true or false, got {self.fold_relax_track_rays!r}")
        t = self.fold_stereo_track_miss_mm
        if t is not None and not (isinstance(t, (int, float)) and not isinstance(t, bool) and 0 < t <= 1e3):
            raise HandmimicError(f"ik config: fold_stereo_track_miss_mm must be a number in (0, 1000] (mm) or null, "
                                 f"got {t!r}")
        if self.fold_tip_inset_distal is not None and not 0 <= self.fold_tip_inset_distal < 1:
            raise HandmimicError("ik config: fold_tip_inset_distal must be in [0, 1) or null, "
                                 f"got {self.fold_tip_inset_distal!r}")
        if self.fold_tip_inset_fist is not None and not 0 < self.fold_tip_inset_fist < 1:
            raise HandmimicError("ik config: fold_tip_inset_fist must be in (0, 1) or null, "
                                 f"got {self.fold_tip_inset_fist!r}")
        self.fold_prior_pip_gain_fingers = tuple(self.fold_prior_pip_gain_fingers)
        if not set(self.fold_prior_pip_gain_fingers) <= {"index", "middle", "ring"}:
            raise HandmimicError("ik config: fold_prior_pip_gain_fingers must name index, middle or ring, got "
                                 f"{self.fold_prior_pip_gain_fingers!r}")
        if self.fold_prior_index_pip_gain is not None and not self.fold_prior_index_pip_gain > 0:
            raise HandmimicError("ik config: fold_prior_index_pip_gain must be > 0 or null, got "
                                 f"{self.fold_prior_index_pip_gain!r}")
        if not self.fold_prior_index_mcp_gain > 0:
            raise HandmimicError("ik config: fold_prior_index_mcp_gain must be > 0, got "
                                 f"{self.fold_prior_index_mcp_gain!r}")
        if self.fold_prev_weight is not None and not self.fold_prev_weight > 0:
            raise HandmimicError(f"ik config: fold_prev_weight must be > 0 or null, got {self.fold_prev_weight!r}")
        if self.fold_stereo_cap_mm is not None and not self.fold_stereo_cap_mm > 0:
            raise HandmimicError(f"ik config: fold_stereo_cap_mm must be > 0 or null, got {self.fold_stereo_cap_mm!r}")
        if not self.fold_prior_pip_gain > 0:
            raise HandmimicError(f"ik config: fold_prior_pip_gain must be > 0, got {self.fold_prior_pip_gain!r}")
        if not 0 < self.fold_knuckle_inset <= 1:
            raise HandmimicError(f"ik config: fold_knuckle_inset must be in (0, 1], got {self.fold_knuckle_inset!r}")
        if self.fold_tip_inset is not None and not 0 < self.fold_tip_inset < 1:
            raise HandmimicError(f"ik config: fold_tip_inset must be in (0, 1) or null, got {self.fold_tip_inset!r}")
        if self.fold_epi_pair_px is not None and not self.fold_epi_pair_px > 0:
            raise HandmimicError(f"ik config: fold_epi_pair_px must be > 0 or null, got {self.fold_epi_pair_px!r}")
        if self.fold_stereo_own is not None and not 0 < self.fold_stereo_own <= 1:
            raise HandmimicError(f"ik config: fold_stereo_own must be in (0, 1] or null, got {self.fold_stereo_own!r}")
        if self.fold_stereo_mm_per_rad is not None and not self.fold_stereo_mm_per_rad > 0:
            raise HandmimicError(f"ik config: fold_stereo_mm_per_rad must be > 0 or null, got {self.fold_stereo_mm_per_rad!r}")
        if self.fold_prior_target_deg is not None:
            self.fold_prior_target_deg = tuple(float(v) for v in self.fold_prior_target_deg)
            if len(self.fold_prior_target_deg) != 2:
                raise HandmimicError("ik config: fold_prior_target_deg must be (MCP, PIP) deg or null, got "
                                     f"{self.fold_prior_target_deg!r}")
        if self.fold_prior_sum_share is not None and not 0 <= self.fold_prior_sum_share <= 1:
            raise HandmimicError(f"ik config: fold_prior_sum_share must be in [0, 1] or null, got {self.fold_prior_sum_share!r}")
        if self.fold_prior_adapt is not None and not 0 < self.fold_prior_adapt <= 1:
            raise HandmimicError(f"ik config: fold_prior_adapt must be in (0, 1] or null, got {self.fold_prior_adapt!r}")
        if self.fold_single_back_mm is not None and not 0 <= self.fold_single_back_mm <= 50:
            raise HandmimicError(f"ik config: fold_single_back_mm must be in [0, 50] or null, got {self.fold_single_back_mm!r}")
        if self.fold_point_rays_behind_mm is not None and not -50 <= self.fold_point_rays_behind_mm <= 50:
            raise HandmimicError("ik config: fold_point_rays_behind_mm must be in [-50, 50] or null, got "
                                 f"{self.fold_point_rays_behind_mm!r}")
        if self.fold_point_rays_open_deg is not None and not 0 < self.fold_point_rays_open_deg <= 400:
            raise HandmimicError("ik config: fold_point_rays_open_deg must be in (0, 400] or null, got "
                                 f"{self.fold_point_rays_open_deg!r}")
        if self.fold_prior_depth_share is not None and not 0 <= self.fold_prior_depth_share <= 1:
            raise HandmimicError(f"ik config: fold_prior_depth_share must be in [0, 1] or null, got {self.fold_prior_depth_share!r}")
        if self.fold_stereo_agree_share is not None and not 0 < self.fold_stereo_agree_share <= 1:
            raise HandmimicError("ik config: fold_stereo_agree_share must be in (0, 1] or null, got "
                                 f"{self.fold_stereo_agree_share!r}")
        if not self.fold_prior_mm_per_rad > 0:
            raise HandmimicError(f"ik config: fold_prior_mm_per_rad must be > 0, got {self.fold_prior_mm_per_rad!r}")
        if self.thumb_prior_mm_per_rad < 0 or not self.thumb_lambda > 0:
            raise HandmimicError("ik config: thumb_prior_mm_per_rad must be >= 0 and thumb_lambda > 0")

    @classmethod
    def from_dict(cls, d: dict | None) -> "IKConfig":
        return dataclass_from_dict(cls, d, "ik")


@dataclass
class IKResult:
    """One frame's solution.

    joints : the human joints of DESIGN.md (HUMAN_JOINTS), degrees, within eq. 6, DIP = 2/3 PIP.
    residual_mm : finger -> distance between the measured tip and the solved
        model's tip, mm (None when the finger's point was missing: its joints
        are the previous frame's).
    iterations : finger -> iterations used (0 for a missing finger).
    ray_tips : finger -> (view, (3,) tip of the solved model, left camera frame, mm) for
        the fingers solved on a camera ray (no 3-D point, a 2-D one; see ``HandSolver.solve``).
    """

    joints: dict[str, float]
    residual_mm: dict[str, float | None]
    iterations: dict[str, int]
    ray_tips: dict[str, tuple[str, np.ndarray]] = field(default_factory=dict)


def _clip(x, lo, hi):
    return lo if x < lo else hi if x > hi else x


def _point(p):
    """(x, y, z) floats of a finite 3-vector, else None."""
    if p is None:
        return None
    try:
        if len(p) != 3:
            return None
        x, y, z = float(p[0]), float(p[1]), float(p[2])
    except (TypeError, ValueError):
        return None
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        return None
    return x, y, z


class _Long:
    """Fingers II-IV: closed-form AA and MCP, one scalar root for PIP."""

    def __init__(self, name, lengths, cfg: IKConfig):
        self.name = name
        self.L1, self.L2, self.L3 = (float(v) for v in lengths)
        self.aa_lo, self.aa_hi = (v * _D2R for v in LIMITS[f"{name}_mcp_aa"])
        self.m_lo, self.m_hi = (v * _D2R for v in LIMITS[f"{name}_mcp_fe"])
        # eq. 7 couples DIP to PIP: PIP is also bounded by DIP's own limit
        p_hi = min(LIMITS[f"{name}_pip_fe"][1], LIMITS[f"{name}_dip_fe"][1] / DIP_PIP_RATIO)
        self.p_lo, self.p_hi = LIMITS[f"{name}_pip_fe"][0] * _D2R, p_hi * _D2R
        self.dmax2 = self._g(self.p_lo)
        self.dmin2 = self._g(self.p_hi)
        self.aa_rmin = cfg.aa_min_radius * (self.L1 + self.L2 + self.L3)
        self.maxit = int(cfg.max_iterations)
        self.tol = cfg.tol_deg * _D2R
        self.monotone = bool(cfg.ray_monotone)
        # |g - d2| below this moves PIP by < tol: g' is at least ~L1*L2*sin(q) away from q = 0
        self.ftol = 1e-9 * self.dmax2
        # start table: t(q) = sqrt(g(0) - g(q)) is ~linear in q (g is flat at q = 0), so a
        # linear interpolation in t gives PIP to ~1e-4 rad and Newton needs one or two steps
        n = 128
        self._tq = [self.p_lo + (self.p_hi - self.p_lo) * k / (n - 1) for k in range(n)]
        self._tt = [math.sqrt(max(self.dmax2 - self._g(q), 0.0)) for q in self._tq]
        self._fast = None  # the compiled solves' constants (fastik.long_params), made on first use
        self._fast_exact = None

    def _g(self, q):
        """Squared tip distance from the MCP as a function of PIP (rad)."""
        L1, L2, L3 = self.L1, self.L2, self.L3
        return (L1 * L1 + L2 * L2 + L3 * L3 + 2 * L1 * L2 * math.cos(q) + 2 * L1 * L3 * math.cos(_K * q)
                + 2 * L2 * L3 * math.cos((_K - 1) * q))

    def _v(self, q):
        """The MCP->tip vector in the finger plane for MCP-FE = 0 and PIP q (rad)."""
        return (self.L1 + self.L2 * math.cos(q) + self.L3 * math.cos(_K * q),
                self.L2 * math.sin(q) + self.L3 * math.sin(_K * q))

    def solve(self, p, prev):
        """p: tip (x, y, z) in the root frame, mm; prev: (aa, mcp, pip) rad. Returns (aa, mcp, pip, residual, iters)."""
        if fastik.enabled():  # the same steps compiled (hand/fastik.py; fastik.use(False): this code)
            if self._fast_exact is None:
                self._fast_exact = fastik.long_exact_params(self, _K)
            return fastik.long_solve(self._fast_exact, p, prev)
        px, py, pz = p
        aa_prev, m_prev, q_prev = prev
        rho = math.hypot(px, py)
        if self.aa_hi > self.aa_lo and rho > self.aa_rmin:
            # the plane through z and the tip's projection, with its direction on the +x side
            aa = math.atan2(-py, px) if px >= 0 else math.atan2(py, -px)
            if rho < 2.0 * self.aa_rmin:
                # near the root the direction is noise-dominated: blend toward the previous frame
                w = rho / self.aa_rmin - 1.0
                aa = w * aa + (1.0 - w) * aa_prev
            aac = _clip(aa, self.aa_lo, self.aa_hi)
            clamped = aac != aa
            aa = aac
        else:
            aa = _clip(aa_prev, self.aa_lo, self.aa_hi)
            clamped = False
        ca, sa = math.cos(aa), math.sin(aa)
        r = px * ca - py * sa  # in-plane coordinate along the rotated x
        # (the out-of-plane part px * sa + py * ca is left in the residual below)
        if not clamped:
            # AA kept from the previous frame near the root: keep the tip's distance from the
            # MCP (so PIP and MCP stay exact) rather than project onto a slightly wrong plane
            r = math.copysign(rho, r)
        z = pz
        d2 = r * r + z * z
        its = 0
        if d2 >= self.dmax2:
            q = self.p_lo
        elif d2 <= self.dmin2:
            q = self.p_hi
        else:
            # safeguarded Newton on g(q) = d2 over the bracket [lo, hi] (g decreasing)
            lo, hi = self.p_lo, self.p_hi
            tt, tq = self._tt, self._tq
            t = math.sqrt(self.dmax2 - d2)
            k = min(max(bisect.bisect_right(tt, t), 1), len(tt) - 1)
            w = (t - tt[k - 1]) / (tt[k] - tt[k - 1]) if tt[k] > tt[k - 1] else 0.0
            q = tq[k - 1] + w * (tq[k] - tq[k - 1])
            L1, L2, L3 = self.L1, self.L2, self.L3
            while its < self.maxit:
                its += 1
                f = self._g(q) - d2
                if abs(f) < self.ftol:
                    break
                if f > 0:
                    lo = q
                else:
                    hi = q
                df = -2.0 * (L1 * L2 * math.sin(q) + _K * L1 * L3 * math.sin(_K * q)
                             + (_K - 1) * L2 * L3 * math.sin((_K - 1) * q))
                qn = q - f / df if df < -1e-9 else 0.5 * (lo + hi)
                if qn < lo or qn > hi:
                    qn = 0.5 * (lo + hi)
                step = abs(qn - q)
                q = qn
                if step < self.tol:
                    break
        vx, vy = self._v(q)
        m = math.atan2(z, r) - math.atan2(vy, vx)
        if m > math.pi:
            m -= 2 * math.pi
        elif m < -math.pi:
            m += 2 * math.pi
        mc = _clip(m, self.m_lo, self.m_hi)
        if mc != m:
            # MCP at its limit: the PIP that brings the tip nearest, MCP fixed (1-D Gauss-Newton)
            m = mc
            cm, sm = math.cos(m), math.sin(m)
            L1, L2, L3 = self.L1, self.L2, self.L3
            for _ in range(max(1, self.maxit - its)):
                its += 1
                c2, s2 = math.cos(m + q), math.sin(m + q)
                c3, s3 = math.cos(m + _K * q), math.sin(m + _K * q)
                dx = L1 * cm + L2 * c2 + L3 * c3 - r
                dz = L1 * sm + L2 * s2 + L3 * s3 - z
                jx = -L2 * s2 - _K * L3 * s3
                jz = L2 * c2 + _K * L3 * c3
                jj = jx * jx + jz * jz
                if jj < 1e-12:
                    break
                qn = _clip(q - (jx * dx + jz * dz) / jj, self.p_lo, self.p_hi)
                step = abs(qn - q)
                q = qn
                if step < self.tol:
                    break
            its = min(its, self.maxit)
        # residual from the forward kinematics of the solution
        cm, sm = math.cos(m), math.sin(m)
        fx = self.L1 * cm + self.L2 * math.cos(m + q) + self.L3 * math.cos(m + _K * q)
        fz = self.L1 * sm + self.L2 * math.sin(m + q) + self.L3 * math.sin(m + _K * q)
        res = math.sqrt((fx * ca - px) ** 2 + (-fx * sa - py) ** 2 + (fz - z) ** 2)
        return aa, m, q, res, max(its, 1)


    def solve_ray(self, o, d, pred, prior_w, maxit, synergy_w=0.0, synergy_k=1.0, depth_w=0.0, start=None):
        """The posture whose tip is on the ray o + t d (root frame, d unit), nearest ``pred`` (aa, mcp, pip rad).

        Minimises |P (tip(q) - o)|^2 + sum_i w_i (q_i - pred_i)^2, P the projection
        across the ray, by Gauss-Newton with an active set for the eq. 6 box (3x3
        normal equations, at most ``maxit`` steps). One view leaves the tip's depth
        along the ray free; the joint-space prior (a constant-velocity prediction)
        and ``synergy_w (pip - synergy_k mcp)^2`` (a finger closes along the
        diagonal of its eq. 6 box: a curled fist and a finger pointing at the camera
        project to the same pixel, and only this tells them apart) pick it.
        ``depth_w`` > 0 adds ``depth_w ((tip - o) . d)^2`` (a soft depth at ``o``:
        a stereo tip whose depth is less sure than its image position), and
        ``start`` (aa, mcp, pip) is one more starting posture.
        Returns (aa, mcp, pip, distance to the ray mm, iters).
        """
        if fastik.enabled():  # the same steps compiled (hand/fastik.py; fastik.use(False): this code)
            if self._fast is None:
                self._fast = fastik.long_params(self, _K)
            return fastik.long_solve_ray(self._fast, o, d, pred, prior_w, maxit, synergy_w, synergy_k, depth_w, start)
        L1, L2, L3 = self.L1, self.L2, self.L3
        lo = (self.aa_lo, self.m_lo, self.p_lo)
        hi = (self.aa_hi, self.m_hi, self.p_hi)
        q = [_clip(pred[i], lo[i], hi[i]) for i in range(3)]
        dx, dy, dz = d
        its = 0
        kd = 1.0 - math.sqrt(max(float(depth_w), 0.0))  # the along-ray part kept at sqrt(depth_w)

        def fk(q):
            aa, m, qp = q
            c1, s1 = math.cos(m), math.sin(m)
            c2, s2 = math.cos(m + qp), math.sin(m + qp)
            c3, s3 = math.cos(m + _K * qp), math.sin(m + _K * qp)
            F = L1 * c1 + L2 * c2 + L3 * c3
            G = L1 * s1 + L2 * s2 + L3 * s3
            ca, sa = math.cos(aa), math.sin(aa)
            dF = -(L2 * s2 + _K * L3 * s3)
            dG = L2 * c2 + _K * L3 * c3
            tip = (F * ca, -F * sa, G)
            J = ((-F * sa, -F * ca, 0.0), (-G * ca, G * sa, F), (dF * ca, -dF * sa, dG))
            return tip, J

        def perp(v):
            t = kd * (v[0] * dx + v[1] * dy + v[2] * dz)
            return (v[0] - t * dx, v[1] - t * dy, v[2] - t * dz)

        def objective(qq):
            # fk's tip alone, the same arithmetic (the start search needs no Jacobian)
            aa, m, qp = qq
            F = L1 * math.cos(m) + L2 * math.cos(m + qp) + L3 * math.cos(m + _K * qp)
            G = L1 * math.sin(m) + L2 * math.sin(m + qp) + L3 * math.sin(m + _K * qp)
            ca, sa = math.cos(aa), math.sin(aa)
            return cost_tip((F * ca, -F * sa, G), qq)

        def cost_tip(t, qq):
            # the cost of a posture whose tip is already computed (also the monotone check below)
            r = perp((t[0] - o[0], t[1] - o[1], t[2] - o[2]))
            c = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
            c += (prior_w[0] * (qq[0] - pred[0]) ** 2 + prior_w[1] * (qq[1] - pred[1]) ** 2
                  + prior_w[2] * (qq[2] - pred[2]) ** 2)  # = sum(...) in the same order
            return c + synergy_w * (qq[2] - synergy_k * qq[1]) ** 2

        # the start: the prediction or a point of the closing diagonal of the eq. 6 box, whichever
        # fits best. Near the open posture a flexion moves the tip along the viewing ray (the palm
        # faces the camera), so the image sees it only to second order and Gauss-Newton from the
        # open posture can walk the wrong way into the MCP/PIP bounds
        best = objective(q)
        if start is not None:
            qs = [_clip(start[i], lo[i], hi[i]) for i in range(3)]
            c = objective(qs)
            if c < best:
                best, q = c, qs
        for k in range(1, 13):
            t = k / 12.0
            qq = [q[0], lo[1] + t * (hi[1] - lo[1]), lo[2] + t * (hi[2] - lo[2])]
            c = objective(qq)
            if c < best:
                best, q = c, qq
        tip, J = fk(q)
        start_cost = best
        kept = (best, q)
        while its < maxit:
            its += 1
            r = perp((tip[0] - o[0], tip[1] - o[1], tip[2] - o[2]))
            PJ = [perp(c) for c in J]
            g = [PJ[i][0] * r[0] + PJ[i][1] * r[1] + PJ[i][2] * r[2] + prior_w[i] * (q[i] - pred[i]) for i in range(3)]
            H = [[PJ[i][0] * PJ[k][0] + PJ[i][1] * PJ[k][1] + PJ[i][2] * PJ[k][2] + (prior_w[i] if i == k else 0.0)
                  for k in range(3)] + [0.0] for i in range(3)] + [[0.0, 0.0, 0.0, 1.0]]
            if synergy_w:
                sv = synergy_w * (q[2] - synergy_k * q[1])
                g[1] -= synergy_k * sv
                g[2] += sv
                H[1][1] += synergy_w * synergy_k * synergy_k
                H[1][2] -= synergy_w * synergy_k
                H[2][1] -= synergy_w * synergy_k
                H[2][2] += synergy_w
            free = [not ((q[i] <= lo[i] and g[i] > 0) or (q[i] >= hi[i] and g[i] < 0)) for i in range(3)] + [False]
            step = _solve_spd(H, [-g[0], -g[1], -g[2], 0.0], free)
            qn = [_clip(q[i] + step[i], lo[i], hi[i]) for i in range(3)]
            big = max(abs(qn[i] - q[i]) for i in range(3))
            q = qn
            tip, J = fk(q)
            if self.monotone:
                # undamped, Gauss-Newton can cycle: a curled finger on a ray seen from the front went
                # open -> fist -> curled and ended on the open posture 118 mm off its own ray (TM seed 1,
                # middle, from frame 46: 121 mm of tip error); the best iterate is kept (see below)
                last = cost_tip(tip, q)
                if last < kept[0]:
                    kept = (last, q)
            if big < self.tol:
                break
        if self.monotone and kept[1] is not q and cost_tip(tip, q) > start_cost:
            # the iterations left the solve worse than its start: the best posture they passed
            q = kept[1]
            tip, J = fk(q)
        r = perp((tip[0] - o[0], tip[1] - o[1], tip[2] - o[2]))
        return q[0], q[1], q[2], math.sqrt(r[0] ** 2 + r[1] ** 2 + r[2] ** 2), its


class _Thumb:
    """The thumb's 4-joint chain (TM-AA = 0): eq. 9 by box-projected Levenberg-Marquardt."""

    NAMES = ("thumb_tm_fe", "thumb_mcp_aa", "thumb_mcp_fe", "thumb_ip_fe")

    def __init__(self, lengths, twist_deg, cfg: IKConfig):
        self.L0, self.L1, self.L2 = (float(v) for v in lengths)
        tw = twist_deg * _D2R
        self.cw, self.sw = math.cos(tw), math.sin(tw)
        self.lo = [LIMITS[n][0] * _D2R for n in self.NAMES]
        self.hi = [LIMITS[n][1] * _D2R for n in self.NAMES]
        self.maxit = int(cfg.max_iterations)
        self.tol = cfg.tol_deg * _D2R
        self.prior = cfg.thumb_prior_mm_per_rad ** 2
        self.lam0 = cfg.thumb_lambda
        self._fast = fastik.thumb_params(self)  # the compiled solve's constants (fastik.thumb_solve)

    def fk(self, q, jac):
        """Tip (3,) in the thumb's root frame and, with ``jac``, its Jacobian (4 columns of 3) in mm/rad.

        Mirrors :meth:`HandModel.chain_local` for the thumb.
        """
        tm, a, f1, ip = q
        cw, sw = self.cw, self.sw
        ct, st = math.cos(tm), math.sin(tm)
        m = (ct, 0.0, st)
        c = (-cw * st, sw, cw * ct)
        side = (sw * st, cw, -sw * ct)  # c x m
        ca, sa = math.cos(a), math.sin(a)
        xl = (ca * m[0] + sa * side[0], ca * m[1] + sa * side[1], ca * m[2] + sa * side[2])
        f2 = f1 + ip
        c1, s1, c2, s2 = math.cos(f1), math.sin(f1), math.cos(f2), math.sin(f2)
        A = self.L1 * c1 + self.L2 * c2
        B = self.L1 * s1 + self.L2 * s2
        L0 = self.L0
        tip = (L0 * m[0] + A * xl[0] + B * c[0], L0 * m[1] + A * xl[1] + B * c[1], L0 * m[2] + A * xl[2] + B * c[2])
        if not jac:
            return tip, None
        dm = (-st, 0.0, ct)
        dside = (sw * ct, 0.0, sw * st)
        dc = (-cw * ct, 0.0, -cw * st)
        # the columns written out (the same expressions as tuple(... for i in range(3)), faster)
        j_tm = (L0 * dm[0] + A * (ca * dm[0] + sa * dside[0]) + B * dc[0],
                L0 * dm[1] + A * (ca * dm[1] + sa * dside[1]) + B * dc[1],
                L0 * dm[2] + A * (ca * dm[2] + sa * dside[2]) + B * dc[2])
        j_a = (A * (-sa * m[0] + ca * side[0]), A * (-sa * m[1] + ca * side[1]), A * (-sa * m[2] + ca * side[2]))
        j_f1 = (-B * xl[0] + A * c[0], -B * xl[1] + A * c[1], -B * xl[2] + A * c[2])
        Aip, Bip = -self.L2 * s2, self.L2 * c2
        j_ip = (Aip * xl[0] + Bip * c[0], Aip * xl[1] + Bip * c[1], Aip * xl[2] + Bip * c[2])
        return tip, (j_tm, j_a, j_f1, j_ip)

    def ray_start(self, qpred, ray):
        """The ray solve's start (:meth:`HandSolver._solve_rays`): of ``qpred`` (4 joints, rad) and 8 points
        of the closing diagonal (TM, MCP, IP together, MCP-AA from ``qpred``), the posture whose tip passes
        nearest the ray (origin, unit direction; root frame, mm)."""
        if fastik.enabled():  # the same arithmetic compiled (hand/fastik.py)
            return fastik.thumb_ray_start(self._fast, qpred, ray)

        def dist(p):
            return math.sqrt(_ray_dist2(p, ray))

        start, bd = qpred, dist(self.fk(qpred, False)[0])
        for k in range(1, 9):
            qq = [self.lo[0] + k / 8.0 * (self.hi[0] - self.lo[0]), qpred[1],
                  self.lo[2] + k / 8.0 * (self.hi[2] - self.lo[2]), self.lo[3] + k / 8.0 * (self.hi[3] - self.lo[3])]
            dq = dist(self.fk(qq, False)[0])
            if dq < bd:
                start, bd = qq, dq
        return start

    def solve(self, p, prev, start=None, ray=None, wvec=None):
        """p: tip in the thumb's root frame (mm); prev: 4 joints (rad), the prior's centre;
        start: the first guess (default ``prev``). Returns (q, residual, iters).

        With ``ray`` = (origin, unit direction) in the root frame, ``p`` is ignored and
        the residual is the tip's offset across the ray (the tip on a camera ray,
        :meth:`HandSolver.solve`'s ``rays``): the same steps on the projected
        residual and Jacobian, the prior then choosing the depth along the ray.
        ``wvec``: per-joint prior weights (mm^2/rad^2) instead of the config's one;
        the step is then (J D^-1 J^T + I) y = J D^-1 g, d = -D^-1 (g - J^T y).

        Each step minimises |r + J d|^2 + w |q + d - prev|^2 + lam |d|^2 over the free
        joints (those not held at a bound by the gradient): with 3 residuals and up to
        4 unknowns it is solved through the 3x3 system (J J^T + a I) y = J g
        (push-through identity), cheaper in plain Python than the 4x4 normal equations.
        """
        if fastik.enabled():  # the same steps compiled (hand/fastik.py; fastik.use(False): this code)
            return fastik.thumb_solve(self._fast, p, prev, start, ray, wvec)
        lo, hi = self.lo, self.hi
        q0 = [_clip(prev[i], lo[i], hi[i]) for i in range(4)]
        q = q0 if start is None else [_clip(start[i], lo[i], hi[i]) for i in range(4)]
        w = self.prior
        wv = (w, w, w, w) if wvec is None else tuple(float(x) for x in wvec)
        lam = self.lam0
        fk = self.fk
        if ray is not None:
            (ox, oy, oz), (dx, dy, dz) = ray

            def fk_ray(qq, jac):
                t, Jt = self.fk(qq, True)
                vx, vy, vz = t[0] - ox, t[1] - oy, t[2] - oz
                k = vx * dx + vy * dy + vz * dz
                Jp = []
                for c in Jt:
                    e = c[0] * dx + c[1] * dy + c[2] * dz  # once per column (the same value)
                    Jp.append((c[0] - e * dx, c[1] - e * dy, c[2] - e * dz))
                return (vx - k * dx, vy - k * dy, vz - k * dz), Jp

            fk, p = fk_ray, (0.0, 0.0, 0.0)
        px, py, pz = p

        def cost(tip, qq):
            return ((tip[0] - px) ** 2 + (tip[1] - py) ** 2 + (tip[2] - pz) ** 2
                    + wv[0] * (qq[0] - q0[0]) ** 2 + wv[1] * (qq[1] - q0[1]) ** 2
                    + wv[2] * (qq[2] - q0[2]) ** 2 + wv[3] * (qq[3] - q0[3]) ** 2)

        tip, J = fk(q, True)
        c0 = cost(tip, q)
        its = 0
        while its < self.maxit:
            r0, r1, r2 = tip[0] - px, tip[1] - py, tip[2] - pz
            if r0 * r0 + r1 * r1 + r2 * r2 < 1e-8 and q == q0:
                break  # the previous posture still fits to 0.1 um
            its += 1
            g = [J[i][0] * r0 + J[i][1] * r1 + J[i][2] * r2 + wv[i] * (q[i] - q0[i]) for i in range(4)]
            # active set: a joint at a bound whose gradient pushes it out stays there
            fr = [i for i in range(4) if not ((q[i] <= lo[i] and g[i] > 0) or (q[i] >= hi[i] and g[i] < 0))]
            if not fr:
                break
            if wvec is None:
                a = w + lam
                # M = J_f J_f^T + a I (3x3, symmetric), v = J_f g_f: the sums in one loop over the
                # free joints, each accumulated in the order sum() would (the same values)
                m00 = m11 = m22 = m01 = m02 = m12 = v0 = v1 = v2 = 0
                for i in fr:
                    c0_, c1_, c2_ = J[i]
                    gi = g[i]
                    m00 += c0_ * c0_
                    m11 += c1_ * c1_
                    m22 += c2_ * c2_
                    m01 += c0_ * c1_
                    m02 += c0_ * c2_
                    m12 += c1_ * c2_
                    v0 += c0_ * gi
                    v1 += c1_ * gi
                    v2 += c2_ * gi
                m00, m11, m22 = a + m00, a + m11, a + m22
                A = [a] * 4
            else:
                # the same with D = diag(w_i + lam): M = J_f D^-1 J_f^T + I, v = J_f D^-1 g_f
                A = [wv[i] + lam for i in range(4)]
                m00 = m11 = m22 = m01 = m02 = m12 = v0 = v1 = v2 = 0  # as above, sum()'s order
                for i in fr:
                    c0_, c1_, c2_ = J[i]
                    gi, ai = g[i], A[i]
                    m00 += c0_ * c0_ / ai
                    m11 += c1_ * c1_ / ai
                    m22 += c2_ * c2_ / ai
                    m01 += c0_ * c1_ / ai
                    m02 += c0_ * c2_ / ai
                    m12 += c1_ * c2_ / ai
                    v0 += c0_ * gi / ai
                    v1 += c1_ * gi / ai
                    v2 += c2_ * gi / ai
                m00, m11, m22 = 1.0 + m00, 1.0 + m11, 1.0 + m22
            c00, c01, c02 = m11 * m22 - m12 * m12, m02 * m12 - m01 * m22, m01 * m12 - m02 * m11
            det = m00 * c00 + m01 * c01 + m02 * c02
            if not det > 1e-300:
                break
            c11, c12, c22 = m00 * m22 - m02 * m02, m01 * m02 - m00 * m12, m00 * m11 - m01 * m01
            y0 = (c00 * v0 + c01 * v1 + c02 * v2) / det
            y1 = (c01 * v0 + c11 * v1 + c12 * v2) / det
            y2 = (c02 * v0 + c12 * v1 + c22 * v2) / det
            qn = list(q)
            big = 0.0
            for i in fr:
                d = -(g[i] - (J[i][0] * y0 + J[i][1] * y1 + J[i][2] * y2)) / A[i]
                if abs(d) > big:
                    big = abs(d)
                qn[i] = _clip(q[i] + d, lo[i], hi[i])
            if big < self.tol:
                break
            tipn, Jn = fk(qn, True)
            cn = cost(tipn, qn)
            if cn <= c0:
                q, tip, J, c0 = qn, tipn, Jn, cn
                lam = max(lam * 0.1, 1e-9)
            else:
                lam = lam * 10.0 + 1.0
                if lam > 1e8:
                    break
        res = math.sqrt((tip[0] - px) ** 2 + (tip[1] - py) ** 2 + (tip[2] - pz) ** 2)
        return q, res, max(its, 1)


def _solve_spd(H, b, free):
    """Solve H x = b for the free unknowns (others 0); H symmetric positive definite (4x4).

    Gaussian elimination without pivoting (safe for SPD), plain loops: for n <= 4
    this is ~5x faster than numpy.linalg.solve on a 4x4.
    """
    idx = [i for i in range(4) if free[i]]
    n = len(idx)
    x = [0.0, 0.0, 0.0, 0.0]
    if n == 0:
        return x
    A = [[H[i][k] for k in idx] + [b[i]] for i in idx]
    for c in range(n):
        piv = A[c][c]
        if piv <= 1e-15:
            return x
        rowc = A[c]
        for r in range(c + 1, n):
            f = A[r][c] / piv
            if f:
                rowr = A[r]
                for k in range(c, n + 1):
                    rowr[k] -= f * rowc[k]
    sol = [0.0] * n
    for r in range(n - 1, -1, -1):
        acc = A[r][n]
        for k in range(r + 1, n):
            acc -= A[r][k] * sol[k]
        sol[r] = acc / A[r][r]
    for j, i in enumerate(idx):
        x[i] = sol[j]
    return x



def _chain_end(lg, q):
    """Long-finger chain ``lg``'s end in its root frame (mm) for joints q = (aa, mcp, pip) rad, DIP = K x PIP
    (:meth:`HandSolver._tip_root` on the solver's own chain)."""
    aa, m, qp = q
    F = lg.L1 * math.cos(m) + lg.L2 * math.cos(m + qp) + lg.L3 * math.cos(m + _K * qp)
    G = lg.L1 * math.sin(m) + lg.L2 * math.sin(m + qp) + lg.L3 * math.sin(m + _K * qp)
    return (F * math.cos(aa), -F * math.sin(aa), G)


def _ray_dist2(p, ray) -> float:
    """The squared distance (mm^2) of point p (3,) to the line ``ray`` = (origin (3,), unit direction (3,))."""
    (ox, oy, oz), (dx, dy, dz) = ray
    vx, vy, vz = p[0] - ox, p[1] - oy, p[2] - oz
    t = vx * dx + vy * dy + vz * dz
    return max(vx * vx + vy * vy + vz * vz - t * t, 0.0)


def _rays_nearest(r1, r2):
    """Where two lines ``r1``, ``r2`` = (origin (3,), unit direction (3,)) pass nearest each other:
    (t1, t2, gap, mid), t the lines' parameters (mm along each direction), gap their distance apart
    (mm), mid the point halfway between; None for (nearly) parallel lines."""
    (o1, d1), (o2, d2) = r1, r2
    w0 = (o1[0] - o2[0], o1[1] - o2[1], o1[2] - o2[2])
    b = d1[0] * d2[0] + d1[1] * d2[1] + d1[2] * d2[2]
    dd, e = d1[0] * w0[0] + d1[1] * w0[1] + d1[2] * w0[2], d2[0] * w0[0] + d2[1] * w0[1] + d2[2] * w0[2]
    den = 1.0 - b * b
    if not den > 1e-9:
        return None
    t1, t2 = (b * e - dd) / den, (e - b * dd) / den
    p1 = (o1[0] + t1 * d1[0], o1[1] + t1 * d1[1], o1[2] + t1 * d1[2])
    p2 = (o2[0] + t2 * d2[0], o2[1] + t2 * d2[1], o2[2] + t2 * d2[2])
    gap = math.sqrt(sum((p1[i] - p2[i]) ** 2 for i in range(3)))
    return t1, t2, gap, tuple(0.5 * (p1[i] + p2[i]) for i in range(3))


def _depth_search(score, t0: float, reach: float):
    """The fold solves' search along a camera ray: ``score(t)`` -> (cost, posture) at the ray's
    parameter t (mm), on a 4 mm grid across t0 +- reach (the finger's reach of its MCP), then
    +-1..3 mm around the grid's best. Returns (cost, posture, evaluations)."""
    step = 4.0
    ts = [t0 - reach + step * k for k in range(int(2 * reach / step) + 1)]
    sc = [score(t) for t in ts]
    k = min(range(len(ts)), key=lambda i: sc[i][0])
    cb, qb = sc[k]
    for dt in (-3.0, -2.0, -1.0, 1.0, 2.0, 3.0):
        c, q = score(ts[k] + dt)
        if c < cb:
            cb, qb = c, q
    return cb, qb, len(ts) + 6

_FOLD_JIT = [True]  # _solve_fold_stereo's depth search compiled (vision/speed21.py ``fold_search``)


def _fold_search_fast(lg, o, d, other, prev, t0, reach, cap2, wf, wm, wp, tm, tp, wt, pt0):
    """:func:`_depth_search` of :meth:`HandSolver._solve_fold_stereo`'s score on the ray (o, d) of chain
    ``lg`` in one compiled call (:func:`handmimic.hand.fastfold.search`, the same floats): (cost, posture,
    evaluations); evaluations -1 where it declined (the caller's Python search then runs)."""
    from handmimic.hand import fastfold

    if lg._fast_exact is None:
        lg._fast_exact = fastik.long_exact_params(lg, _K)
    P, tq, tt = lg._fast_exact
    (a0, a1, a2), (b0, b1, b2) = other
    c, qa, qm, qp, n = fastfold.search(
        P, tq, tt, (float(o[0]), float(o[1]), float(o[2])), (float(d[0]), float(d[1]), float(d[2])),
        (float(a0), float(a1), float(a2), float(b0), float(b1), float(b2)),
        (float(prev[0]), float(prev[1]), float(prev[2])), float(t0), float(reach), float(cap2), float(wf),
        float(wm), float(wp), float(tm), float(tp), -1.0 if wt is None else float(wt),
        (0.0, 0.0, 0.0) if pt0 is None else (float(pt0[0]), float(pt0[1]), float(pt0[2])), 2.0)
    return c, (qa, qm, qp), n


class HandSolver:
    """The per-frame IK of §4.1 for one calibrated hand, warm-started from the previous frame.

    >>> solver = HandSolver(calibration)            # doctest: +SKIP
    >>> r = solver.solve({"index": xyz, ...})       # doctest: +SKIP
    >>> r.joints["index_pip_fe"]                    # doctest: +SKIP
    """

    def __init__(self, calibration: HandCalibration, config: IKConfig | None = None):
        if not isinstance(calibration, HandCalibration):
            raise TypeError("HandSolver needs a HandCalibration (see handmimic.hand.calibration)")
        self.calibration = calibration
        self.config = config or IKConfig()
        self.model = calibration.model  # the calibrated HandModel (hand/thumb_hidden.py reuses it)
        self._roots = {f: self.model.root_frame(f) for f in ("thumb",) + _LONG}
        p = calibration.params
        self._long = {f: _Long(f, p.fingers[f].lengths, self.config) for f in _LONG}
        self._thumb = _Thumb(p.fingers["thumb"].lengths, p.fingers["thumb"].twist_deg, self.config)
        self._set_palm(calibration.palm_R)
        # prior weights of the long fingers' ray solve, mm^2/rad^2: AA barely moves (x30 in mm/rad: measured
        # better than x10), the flexions follow the ray
        w = self.config.ray_prior_mm_per_rad ** 2
        self._ray_w = (900.0 * w, w, w)
        self._ray_w_thumb = (w, 900.0 * w, w, w)  # TM, MCP-AA, MCP, IP
        # the fingers of this frame whose two folded points go to the two-ray fold solve without a
        # stereo point (IKConfig.fold_epi_pair_px; the pipeline sets it before each solve)
        self.fold_pairs: frozenset = frozenset()
        # the one-view folds whose stereo point the pipeline also gave as two rays
        # (PipelineConfig.fold_one_view_rays_max; IKConfig.fold_one_view_flex_deg decides per finger)
        self.fold_one_view_rays: frozenset = frozenset()
        self.reset()
        fastik.warm(self)  # the compiled kernels loaded now, not in the first frames (speed)

    def _set_palm(self, R):
        """Precompute ft_fr = M (ft_c - wrist) - c for every finger (eq. 8)."""
        R = np.asarray(R, dtype=float)
        self._palm_R = R
        if not hasattr(self, "_consts"):
            self._consts = {f: (A.T, (A.T @ o).tolist()) for f, (o, A) in self._roots.items()}
        RT = R.T
        self._maps = {f: ((At @ RT).tolist(), c) for f, (At, c) in self._consts.items()}

    def reset(self) -> None:
        """Forget the previous frame: the next solve starts from the initial pose (all joints 0)."""
        self._prev = {f: (0.0, 0.0, 0.0) for f in _LONG}
        self._prev["thumb"] = [0.0, 0.0, 0.0, 0.0]
        self._vel_thumb = [0.0, 0.0, 0.0, 0.0]
        self._vel_long = {f: (0.0, 0.0, 0.0) for f in _LONG}
        self._wrist = tuple(float(v) for v in self.calibration.wrist)
        self._adapt = {}  # (IKConfig.fold_prior_adapt) finger -> [sum MCP, sum PIP, n] of its fold run

    def solve(self, xyz: dict, palm: HandPose | None = None, rays: dict | None = None,
              depth_doubt=None) -> IKResult:
        """Joint angles of one frame.

        Parameters
        ----------
        xyz : dict
            name -> (3,) mm in the left camera frame (or None): ``thumb``,
            ``index``, ``middle``, ``ring`` and ``wrist``. A missing wrist
            keeps the last one seen.
        palm : HandPose, optional
            This frame's palm pose (palm -> camera), overriding the calibrated
            orientation and the wrist (for data where the palm is known to turn).
        rays : dict, optional
            finger -> {view: (origin (3,), direction (3,))}: the camera rays (left
            camera frame, mm) through the finger's 2-D tip in each view that has
            one. Used, with ``config.ray_solve``, for a finger whose ``xyz`` is
            missing: the tip lies on the ray, and of the postures that put it
            there the one nearest the finger's constant-velocity prediction in
            joint space is taken (one view leaves the depth along the ray to that
            prior): Gauss-Newton for I/M/R (:meth:`_Long.solve_ray`), the thumb's
            LM on the residual across the ray; at most ``max_iterations`` each.
            With rays from two views (their 2-D points did not pass the stereo
            checks) the point where they pass nearest each other is a third
            candidate when they pass within ``ray_cap_mm``; each candidate is
            scored by its distance to every ray (capped at ``ray_cap_mm``: a
            wrong 2-D point) and, weakly, to the previous tip. Without a ray
            the finger holds its previous joints.
        depth_doubt : set of names, optional
            The fingers whose 3-D tip's depth is in doubt (the pipeline: a tip the
            trackers found folded over the palm in either view); ``config.max_tip_residual_mm``
            and ``config.fold_prior`` apply to these only. None (callers that do not know: the calibration's
            check, the benchmarks): to none.

        Returns
        -------
        IKResult
        """
        if palm is not None:
            self._set_palm(palm.R)
            w = tuple(float(v) for v in palm.t)
        else:
            w = _point(xyz.get("wrist")) if self.config.follow_wrist else None
            if w is None:
                w = self._wrist
        self._wrist = w
        wx, wy, wz = w
        joints: dict[str, float] = {}
        residual: dict[str, float | None] = {}
        iters: dict[str, int] = {}
        ray_tips: dict[str, tuple[str, np.ndarray]] = {}
        use_rays = bool(rays) and self.config.ray_solve
        self._inset_a = self.config.fold_tip_inset  # (_fold_inset) this solve's inset, None: none
        if self._inset_a is None and self.config.fold_tip_inset_fist is not None and depth_doubt is not None \
                and all(f in depth_doubt for f in _LONG):
            self._inset_a = self.config.fold_tip_inset_fist
        if self.config.fold_prior_adapt is not None:
            ad = self.__dict__.setdefault("_adapt", {})
            for f in list(ad):
                if depth_doubt is None or f not in depth_doubt:
                    del ad[f]  # IKConfig.fold_prior_adapt: the fold run ended
        back = self.config.fold_single_back_mm
        for f in ("thumb",) + _LONG:
            pt = _point(xyz.get(f))
            moved = False
            if back and f != "thumb" and pt is not None:
                pt0 = pt
                pt, rays = self._fold_single_back(f, pt, rays, depth_doubt, back)
                moved = pt is not pt0
            point_rays = False
            if self.config.fold_point_rays and f != "thumb" and pt is not None:
                from handmimic.hand import fold_point_rays  # IKConfig.fold_point_rays

                rays0 = rays
                rays, point_rays = fold_point_rays.point_rays(self, f, pt, rays, depth_doubt)
                if point_rays and not fold_point_rays.open_on_point(self, f, pt, w):
                    rays, point_rays = rays0, False  # (fold_point_rays_open_deg) eq. 7 keeps it curled
                use_rays = bool(rays) and self.config.ray_solve
            self._point_rays_f = f if point_rays else None  # (fold_knuckle_point_rays)
            if pt is not None:
                p = self._to_root(f, pt, w)
                if not (abs(p[0]) < 1e6 and abs(p[1]) < 1e6 and abs(p[2]) < 1e6):
                    pt = None  # absurdly far: treat as missing rather than let floats overflow
            ray_sol = None
            fold_q = None
            if f != "thumb" and self.config.fold_prior is not None and self.config.ray_solve and \
                    depth_doubt is not None and f in depth_doubt:
                lg = self._long[f]
                fold_q = (None, self.config.fold_prior * lg.m_hi, self.config.fold_prior * lg.p_hi)
                if self.config.fold_prior_target_deg is not None:
                    fold_q = (None,) + tuple(v * _D2R for v in self.config.fold_prior_target_deg)  # IKConfig
                if pt is not None and self.config.fold_prior_stereo:
                    # the stereo tip's image position (the left camera's ray through it), not its depth
                    ray_sol = self._solve_fold(f, {"left": ((0.0, 0.0, 0.0), pt)}, w, fold_q)
                elif pt is not None and self.config.fold_stereo_mm_per_rad is not None and rays and \
                        len(rays.get(f) or ()) == 2 and \
                        ((f not in self.fold_one_view_rays and not point_rays) or
                         self._one_view_rays_ok(f, pt, w, pip_gate=(self.config.fold_point_rays_pip_gate
                                                                    if point_rays else None))):
                    # both views' rays and the folded posture, not the triangulated depth alone
                    ray_sol = self._fold_inset(self._solve_fold_stereo, f, rays[f], w, fold_q)
                    if point_rays and ray_sol is not None and self.config.fold_point_rays_behind_mm is not None:
                        from handmimic.hand import fold_point_rays  # IKConfig.fold_point_rays_behind_mm

                        if not fold_point_rays.behind(pt, ray_sol[4], self.config.fold_point_rays_behind_mm):
                            ray_sol = None  # the solve put the tip in front of the surface point: eq. 7
            if pt is None and use_rays and rays.get(f):
                if fold_q is not None and f in self.fold_pairs and len(rays[f]) == 2:
                    # IKConfig.fold_epi_pair_px: both views' folded points, refused only for the line
                    ray_sol = self._fold_inset(self._solve_fold_stereo, f, rays[f], w, fold_q)
                if ray_sol is None:
                    ray_sol = (self._solve_rays(f, rays[f], w) if fold_q is None
                               else self._fold_inset(self._solve_fold, f, rays[f], w, fold_q))
            if f == "thumb":
                prev = self._prev["thumb"]
                if ray_sol is not None:
                    q, res, its, view, tip = ray_sol
                    ray_tips[f] = (view, tip)
                elif pt is None:
                    q, res, its = prev, None, 0
                else:
                    # start from the constant-velocity prediction (slow, smooth motion, §4.1)
                    v = self._vel_thumb
                    q, res, its = self._thumb.solve(p, prev, [prev[i] + v[i] for i in range(4)])
                    lim = self.config.thumb_max_residual_mm
                    jl = self.config.thumb_max_jump_mm
                    jumped = False
                    if jl is not None:
                        # IKConfig.thumb_max_jump_mm: the stereo tip far from the previous model tip
                        t0 = self._tip_root(f, prev)
                        jumped = math.sqrt((p[0] - t0[0]) ** 2 + (p[1] - t0[1]) ** 2 + (p[2] - t0[2]) ** 2) > jl
                    if ((lim is not None and res > lim) or jumped) and use_rays and rays.get(f):
                        sol = self._solve_rays(f, rays[f], w)
                        if sol is not None:
                            q, res, its, view, tip = sol
                            ray_tips[f] = (view, tip)
                self._vel_thumb = [0.5 * (q[i] - prev[i]) for i in range(4)]
                if self.config.thumb_ray_switch_still:
                    # IKConfig.thumb_ray_switch_still: a change of the tip's source is not a motion
                    src = ray_tips[f][0] if f in ray_tips else ("stereo" if pt is not None else None)
                    if src != getattr(self, "_thumb_src", None):
                        self._vel_thumb = [0.0, 0.0, 0.0, 0.0]
                    self._thumb_src = src
                self._prev["thumb"] = q
                for n, v in zip(_Thumb.NAMES, q):
                    joints[n] = v * _R2D
            else:
                if ray_sol is not None:
                    (aa, m, qp), res, its, view, tip = ray_sol
                    ray_tips[f] = (view, tip)
                elif pt is None:
                    aa, m, qp = self._prev[f]
                    res, its = None, 0
                else:
                    aa, m, qp, res, its = self._long[f].solve(p, self._prev[f])
                    if self.config.depth_weight is not None:
                        aa, m, qp, res, its = self._solve_depth(f, pt, p, w, (aa, m, qp), its)
                    lim = self.config.max_tip_residual_mm
                    if lim is not None and res > lim and self.config.ray_solve and \
                            depth_doubt is not None and f in depth_doubt and \
                            self._in_plane_miss(f, p, self._prev[f]) > lim:
                        # unreachable: its stereo depth is what is wrong (the image position is sure
                        # to ~1 px), so the finger goes on the left camera's ray through the tip
                        sol = self._solve_rays(f, {"left": ((0.0, 0.0, 0.0), pt)}, w)
                        hold = self.config.ray_hold_mm
                        if sol is not None and hold is not None and sol[1] > hold:
                            sol = self._hold_on_ray_miss(f, w, its, res)
                        if sol is not None:
                            (aa, m, qp), res, its, view, tip = sol
                            ray_tips[f] = (view, tip)
                if moved and f not in ray_tips:
                    # (fold_single_back_mm) the moved point, fitted: the solved tip is the finger's 3-D tip
                    ray_tips[f] = ("left", self._from_root(f, self._tip_root(f, (aa, m, qp)), w))
                pv = self._prev[f]
                self._vel_long[f] = (0.5 * (aa - pv[0]), 0.5 * (m - pv[1]), 0.5 * (qp - pv[2]))
                self._prev[f] = (aa, m, qp)
                joints[f"{f}_mcp_aa"] = aa * _R2D
                joints[f"{f}_mcp_fe"] = m * _R2D
                joints[f"{f}_pip_fe"] = qp * _R2D
                joints[f"{f}_dip_fe"] = DIP_PIP_RATIO * qp * _R2D
            residual[f] = res
            iters[f] = its
        # float round-off must not leave eq. 6 by 1e-14
        for n in HUMAN_JOINTS:
            lo, hi = LIMITS[n]
            v = joints[n]
            joints[n] = lo if v < lo else hi if v > hi else v
        return IKResult({n: joints[n] for n in HUMAN_JOINTS}, residual, iters, ray_tips)

    def _fold_single_back(self, f, pt, rays, depth_doubt, back):
        """``IKConfig.fold_single_back_mm``: (pt, rays) of long finger ``f`` with its stereo point ``pt``
        moved ``back`` mm away from the left camera along its ray when ``f`` is a one-view fold (in
        ``depth_doubt``; no two-view rays, or one of ``fold_one_view_rays``, whose right ray is rebuilt
        through the moved point); else (pt, rays) as they were (``rays`` is not changed in place)."""
        if depth_doubt is None or f not in depth_doubt:
            return pt, rays
        fr = (rays or {}).get(f) or {}
        if len(fr) == 2 and f not in self.fold_one_view_rays:
            return pt, rays  # folded in both views: its two trackers' points, not a correlation
        n = math.sqrt(pt[0] * pt[0] + pt[1] * pt[1] + pt[2] * pt[2])
        if not n > 0:
            return pt, rays
        s = 1.0 + back / n
        q = (pt[0] * s, pt[1] * s, pt[2] * s)
        if len(fr) == 2:
            o, _ = fr["right"]
            d = (q[0] - o[0], q[1] - o[1], q[2] - o[2])
            dn = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
            if dn > 0:
                rays = dict(rays)
                rays[f] = dict(fr)
                rays[f]["right"] = (o, (d[0] / dn, d[1] / dn, d[2] / dn))
        return q, rays

    def _one_view_rays_ok(self, f, pt, w, pip_gate=None) -> bool:
        """Whether one-view fold ``f`` (``fold_one_view_rays``) with stereo tip ``pt`` goes to the two-ray
        fold solve (``IKConfig.fold_one_view_flex_deg``, ``fold_one_view_pip_gate``): the previous
        posture curled, the previous PIP within the fold prior's target, the stereo tip reachable.
        ``pip_gate``: instead of ``fold_one_view_pip_gate`` (None: that key)."""
        cfg = self.config
        _, m0, q0 = self._prev[f]
        if (m0 + q0) * _R2D < cfg.fold_one_view_flex_deg:
            return False
        if pip_gate is None:
            pip_gate = cfg.fold_one_view_pip_gate
        if pip_gate and cfg.fold_prior is not None and q0 > cfg.fold_prior * self._long[f].p_hi:
            return False
        lim = cfg.max_tip_residual_mm
        if lim is not None:
            p = self._to_root(f, pt, w)
            res = self._long[f].solve(p, self._prev[f])[3]
            if res > lim and self._in_plane_miss(f, p, self._prev[f]) > lim:
                return False
        return True

    def _hold_on_ray_miss(self, f, w, its, res):
        """The previous posture of long finger ``f``, as a solve result (q, res, its, "left", tip; ``res``
        the stereo tip's residual mm):
        ``IKConfig.ray_hold_mm``. The left ray through an unreachable folded tip that passes farther than
        that from every posture of the finger (its MCP-AA pulled to the previous one) comes from a wrong
        2-D point, and the posture nearest it is a guess along a 40-50 mm stretch of depth: TM seed 1's
        middle, the left point 8 px off from frame 46, its ray 8 mm from the finger's plane, went 54 mm
        off (118 mm before ``ray_monotone``) while the previous frame's fist was 9 mm off; IMR seed 1
        (the left point 6.8 px off) went 27.6 mm off on a ray 4.2 mm from the finger, held 2.4 mm."""
        q = self._prev[f]
        return q, res, its, "left", self._from_root(f, self._tip_root(f, q), w)

    def _in_plane_miss(self, f, p, q):
        """How far the tip ``p`` (root frame, mm) lies from every posture of finger ``f`` when MCP-AA is
        left free (the tip turned into the finger's plane about the root's z axis): the miss that no
        sideways error explains. A palm frame turned off the truth moves a tip sideways (MCP-AA at its
        limit: 28 mm of residual, 4.7 mm of tip error in TIM seed 2); a stereo depth behind the palm
        leaves it nearer the MCP than the curled finger reaches (IR seed 1: 16 mm, 32 mm of error).
        ``q``: the previous joints (rad), the solve's start."""
        rho = math.hypot(p[0], p[1])
        return self._long[f].solve((math.copysign(rho, p[0]), 0.0, p[2]), q)[3]

    def _solve_depth(self, f, pt, p, w, exact, its0):
        """A long finger's 3-D tip with its depth weighed ``config.depth_weight`` (IKConfig) of its image position.

        The left camera's ray through the stereo tip (the left camera at the
        origin of the camera frame) carries the tip's image position, which is
        sure to ~1 px; the depth along it comes from the disparity, and on a
        folded finger it is off by 10-15 mm for many frames while across the
        ray it is off by 1-4 mm (I seeds 1 and 10, IR seed 9 on e58416e): a
        15 mm depth error at the last frame turned into 20 deg of MCP or PIP.
        Solved as :meth:`_Long.solve_ray` with the depth residual weighed
        ``depth_weight`` and the joint-space pull toward the constant-velocity
        prediction, started from the exact solution (``exact``) as well.
        Measured (e58416e, off by default): the held fold's depth error lasts for
        20+ frames, so the pull toward the prediction only delays it; of the 37
        sequences that failed on joints only, 0.02 passes I 1, I 3, M 15 (0.1: I 1;
        0.0, a pure ray solve: I 1, I 10 but IR 5/9, I 3/7, M 9 much worse), and
        on I, M, IM, IR, MR, IMR, TI, TM x seeds 0-2 0.02 gives 11 of 24 vs 10
        with the median deg of IM, IR, MR up by 0.5-0.7.
        Returns (aa, mcp, pip, distance to the measured tip mm, iters).
        """
        n = math.sqrt(pt[0] * pt[0] + pt[1] * pt[1] + pt[2] * pt[2])
        if not n > 0:
            return exact + (0.0, its0)
        d = self._dir_to_root(f, (pt[0] / n, pt[1] / n, pt[2] / n))
        prev, v = self._prev[f], self._vel_long[f]
        qpred = (prev[0] + v[0], prev[1] + v[1], prev[2] + v[2])
        lg = self._long[f]
        aa, m, qp, _, its = lg.solve_ray(p, d, qpred, self._ray_w, self.config.max_iterations,
                                         self.config.ray_synergy_mm_per_rad ** 2, lg.p_hi / lg.m_hi,
                                         depth_w=self.config.depth_weight, start=exact)
        tip = self._tip_root(f, (aa, m, qp))
        res = math.sqrt((tip[0] - p[0]) ** 2 + (tip[1] - p[1]) ** 2 + (tip[2] - p[2]) ** 2)
        return aa, m, qp, res, max(its, its0)

    # -- eq. 8 and its inverse ---------------------------------------------------------
    def _to_root(self, f, pt, w):
        """A left-camera point (mm) in finger ``f``'s root frame: M (pt - wrist) - c."""
        (M0, M1, M2), (c0, c1, c2) = self._maps[f]
        dx, dy, dz = pt[0] - w[0], pt[1] - w[1], pt[2] - w[2]
        return (M0[0] * dx + M0[1] * dy + M0[2] * dz - c0,
                M1[0] * dx + M1[1] * dy + M1[2] * dz - c1,
                M2[0] * dx + M2[1] * dy + M2[2] * dz - c2)

    def _dir_to_root(self, f, d):
        (M0, M1, M2), _ = self._maps[f]
        return (M0[0] * d[0] + M0[1] * d[1] + M0[2] * d[2], M1[0] * d[0] + M1[1] * d[1] + M1[2] * d[2],
                M2[0] * d[0] + M2[1] * d[1] + M2[2] * d[2])

    def _from_root(self, f, p, w) -> np.ndarray:
        """Inverse of :meth:`_to_root` (M is orthogonal): M^T (p + c) + wrist."""
        (M0, M1, M2), (c0, c1, c2) = self._maps[f]
        a, b, c = p[0] + c0, p[1] + c1, p[2] + c2
        return np.array([M0[0] * a + M1[0] * b + M2[0] * c + w[0], M0[1] * a + M1[1] * b + M2[1] * c + w[1],
                         M0[2] * a + M1[2] * b + M2[2] * c + w[2]])

    def _tip_root(self, f, q):
        """The model's tip in the root frame for the solver's joints (rad): long (aa, mcp, pip), thumb 4."""
        if f == "thumb":
            return self._thumb.fk(q, False)[0]
        return _chain_end(self._long[f], q)

    def _inset_long(self, f, a):
        """Long finger ``f``'s chain with its distal length times (1 - a) (``a`` None or 0: the full chain;
        its end lies that far from the tip toward the DIP), cached per (f, a) while the full chain stands."""
        full = self._long[f]
        if not a:
            return full
        cache = self.__dict__.setdefault("_long_inset", {})
        key = (f, a)
        if key not in cache or cache[key][0] is not full:
            cache[key] = (full, _Long(f, (full.L1, full.L2, full.L3 * (1.0 - a)), self.config))
        return cache[key][1]

    def _fold_gains(self, f):
        """(MCP, PIP) weights of finger ``f``'s fold-prior terms: ``IKConfig.fold_prior_pip_gain`` on
        ``fold_prior_pip_gain_fingers`` (else 1); on the index ``fold_prior_index_pip_gain`` (when set)
        replaces the PIP weight and ``fold_prior_index_mcp_gain`` is the MCP weight."""
        cfg = self.config
        wp = cfg.fold_prior_pip_gain if f in cfg.fold_prior_pip_gain_fingers else 1.0
        wm = 1.0
        if f == "index":
            ip = getattr(cfg, "fold_prior_index_pip_gain", None)
            if ip is not None:
                wp = ip
            wm = getattr(cfg, "fold_prior_index_mcp_gain", 1.0)
        return wm, wp

    def _fold_prior_fn(self, lg, wf, wm, wp, tm, tp):
        """The fold prior's cost (mm^2) as a function of (MCP, PIP) rad for the fold solves of chain ``lg``:
        wf (wm (m - tm)^2 + wp (p - tp)^2) (as before); with ``IKConfig.fold_prior_sum_share`` s that share
        of it moved onto the flexion sum, wf s (wm + wp) / 4 (m + p - tm - tp)^2 (an equal error e of both
        angles costs what the per-angle terms charge, wf (wm + wp) e^2); with ``fold_prior_depth_share`` s
        onto the tip's height over the palm, wf s (wm + wp) / 2 ((G(m, p) - G(tm, tp)) / reach)^2."""
        ss, sd = self.config.fold_prior_sum_share, self.config.fold_prior_depth_share
        if ss is None and sd is None:
            return lambda m, qp: wf * (wm * (m - tm) ** 2 + wp * (qp - tp) ** 2)
        ss, sd = ss or 0.0, sd or 0.0
        keep = max(0.0, 1.0 - ss - sd)
        ws, tsum = ss * (wm + wp) / 4.0, tm + tp
        L1, L2, L3 = lg.L1, lg.L2, lg.L3
        reach = L1 + L2 + L3
        wd = sd * (wm + wp) / 2.0 / (reach * reach)
        g0 = L1 * math.sin(tm) + L2 * math.sin(tm + tp) + L3 * math.sin(tm + _K * tp)

        def prior(m, qp):
            c = keep * (wm * (m - tm) ** 2 + wp * (qp - tp) ** 2) + ws * (m + qp - tsum) ** 2
            if wd:
                g = L1 * math.sin(m) + L2 * math.sin(m + qp) + L3 * math.sin(m + _K * qp)
                c += wd * (g - g0) ** 2
            return wf * c
        return prior

    def _solve_fold(self, f, rays: dict, w, target):
        """A folded long finger on one of its camera rays, the depth along it from the folded posture
        (``IKConfig.fold_prior``); returns (q, distance to its ray mm, iters, view, tip) or None.

        For each ray, points along it within the finger's reach of its MCP are solved exactly (eq. 7's
        nearest posture, :meth:`_Long.solve`) and scored by residual^2 + w (MCP - target)^2 + g w (PIP -
        target)^2 (w = ``fold_prior_mm_per_rad``^2, mm^2/rad^2, g = ``fold_prior_pip_gain``): the reachable stretch of a folded tip's ray
        is 40-50 mm deep and its depth comes from the posture, not from a disparity. With two rays the
        other ray's distance is added (capped at ``ray_cap_mm``: a wrong 2-D point), as in :meth:`_solve_rays`."""
        cfg = self.config
        lg = self._long[f]
        reach = lg.L1 + lg.L2 + lg.L3
        wf = cfg.fold_prior_mm_per_rad ** 2
        wm, wp = self._fold_gains(f)  # IKConfig.fold_prior_pip_gain, fold_prior_index_*
        _, tm, tp = target
        local = self._rays_to_root(f, rays, w)
        if not local:
            return None
        prev = self._prev[f]
        cap2 = cfg.ray_cap_mm ** 2
        prior = self._fold_prior_fn(lg, wf, wm, wp, tm, tp)

        def on(t, o, d):
            return (o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2])

        wt = cfg.fold_prev_weight
        if wt is None:
            def score(t, o, d):
                aa, m, qp, res, _ = lg.solve(on(t, o, d), prev)
                return res * res + prior(m, qp), (aa, m, qp)
        else:
            pt0 = self._tip_root(f, prev)

            def score(t, o, d):
                aa, m, qp, res, _ = lg.solve(on(t, o, d), prev)
                tip = self._tip_root(f, (aa, m, qp))
                return res * res + prior(m, qp) + \
                    wt * ((tip[0] - pt0[0]) ** 2 + (tip[1] - pt0[1]) ** 2 + (tip[2] - pt0[2]) ** 2), (aa, m, qp)

        best = None
        its = 0
        for view, (o, d) in local.items():
            # the MCP (the root's origin) along the ray: the reachable stretch lies within +-reach of it
            t0 = -(o[0] * d[0] + o[1] * d[1] + o[2] * d[2])
            if t0 - reach <= 0:
                continue
            cb, qb, n = _depth_search(lambda t: score(t, o, d), t0, reach)
            its += n
            tip = self._tip_root(f, qb)
            own = math.sqrt(_ray_dist2(tip, (o, d)))
            cost = cb + sum(min(_ray_dist2(tip, r), cap2) for v2, r in local.items() if v2 != view)
            if best is None or cost < best[0]:
                best = (cost, qb, own, view, tip)
        if best is None:
            return None
        _, q, own, view, tip = best
        return q, own, min(its, cfg.max_iterations), view, self._from_root(f, tip, w)

    def _fold_inset(self, solve, f, rays: dict, w, target):
        """``solve`` (:meth:`_solve_fold` or :meth:`_solve_fold_stereo`) with ``IKConfig.fold_tip_inset``:
        finger ``f``'s chain with its distal length times (1 - inset) is fitted to the rays (its end is the
        point that far from the tip toward the DIP); the result's tip is the full chain's. None: ``solve``.

        ``IKConfig.fold_tip_inset_fist`` 0.15 (the inset only on frames where index, middle and ring are all
        in depth doubt) against off, session 9 (evaluate_sequence on the benchmark's renders, 2a54c4d+):
        seeds 0-19 CH 8 -> 8, TIMR 9 -> 10 (s14 won), IMR 15 -> 17 (s7, s10 won), none lost; held-out
        seeds 20-25 CH 2 -> 2, TIMR 0 -> 2 (s20, s25 won; tips > 15 mm 6 -> 3 of 36), IMR 6 -> 5 (s24
        lost: middle PIP 15.2 deg); off-default (--noise 8 --vary-look --distortion --principal-offset,
        seeds 0-2 of CH TIMR IMR TMR TIM TIR) 6 -> 6 of 18, no verdict changed (CH s2 middle 18.3 -> 19.8
        mm; TIMR s0 index PIP 17.1 deg -> pass, TIMR s2 19.9 -> 18.8 deg). Off: not yet confirmed with
        ``bench movements``."""
        stereo = getattr(solve, "__name__", "") == "_solve_fold_stereo"
        if self.config.fold_relax_w is not None and (stereo or self.config.fold_relax_one_view):
            from handmimic.hand import fold_relax  # IKConfig.fold_relax_w: the posture off the pinned ray

            inner = solve

            def solve(f, rays, w, target):
                return fold_relax.relax(self, f, rays, w, target, inner(f, rays, w, target), stereo)
            solve.__name__ = inner.__name__  # (fold_knuckle.solve tells the two-view search by its name)
        a = getattr(self, "_inset_a", self.config.fold_tip_inset)
        if self.config.fold_tip_inset_distal is not None and f in getattr(self, "distal_tips", ()):
            a = self.config.fold_tip_inset_distal or None  # (fold_tip_inset_distal) a tip on its distal phalanx
        kv = getattr(self, "knuckle_views", None) or {}
        if self.config.fold_knuckle and (kv.get(f) or self.config.fold_knuckle_cls_p is not None) and \
                (self.config.fold_knuckle_point_rays or getattr(self, "_point_rays_f", None) != f):
            from handmimic.hand import fold_knuckle  # IKConfig.fold_knuckle: a view on the DIP knuckle

            sol = fold_knuckle.solve(self, solve, f, rays, w, target, kv.get(f, ()), a)
            if sol is not None:
                return sol
        if a is None:
            return solve(f, rays, w, target)
        full = self._long[f]
        self._long[f] = self._inset_long(f, a)
        try:
            sol = solve(f, rays, w, target)
        finally:
            self._long[f] = full
        if sol is None:
            return None
        q, own, its, view, _ = sol
        return q, own, its, view, self._from_root(f, self._tip_root(f, q), w)

    def _solve_fold_stereo(self, f, rays: dict, w, target):
        """A folded long finger seen in both views (``IKConfig.fold_stereo_mm_per_rad``): the posture
        minimising d_left^2 + d_right^2 + k^2 ((MCP - target)^2 + g (PIP - target)^2) (g = ``fold_prior_pip_gain``), d_v the distance
        (mm) of the model's tip to view v's camera ray, k = ``fold_stereo_mm_per_rad``, the targets
        those of ``IKConfig.fold_prior`` (``target``: (None, MCP, PIP) rad).

        Searched along each ray (the tip on it, its depth in 4 mm steps across the finger's reach of
        its MCP, then +-1..3 mm; each point solved exactly by eq. 7, :meth:`_Long.solve`, whose
        residual is the distance to that ray) with the other ray's distance added; the better view's
        best is kept. Unlike :meth:`_solve_fold` the other ray sets the depth (it is not capped: these
        2-D points passed the stereo checks), weighed by the geometry itself: the right ray's distance
        grows with the depth error by ~ baseline / depth. Returns (q, distance to the farther ray mm,
        iters, "both", tip (3,) left camera frame) or None (a ray behind the camera or malformed)."""
        lg = self._long[f]
        reach = lg.L1 + lg.L2 + lg.L3
        wf = self.config.fold_stereo_mm_per_rad ** 2
        wm, wp = self._fold_gains(f)  # IKConfig.fold_prior_pip_gain, fold_prior_index_*
        _, tm, tp = target
        local = self._rays_to_root(f, rays, w)
        if len(local) != 2:
            return None
        if self.config.fold_stereo_miss_mm is not None or self.config.fold_stereo_track_miss_mm is not None:
            wf *= self._fold_miss_weight(local, f)
        prev = self._prev[f]
        if self.config.fold_stereo_own is not None:
            tm, tp = self._fold_own_centre(f, local, tm, tp, prev)
        if self.config.fold_prior_adapt is not None:
            tm, tp = self._fold_adapt(f, local, tm, tp, prev)

        best = None
        its = 0
        views = list(local.items())
        cap2 = math.inf if self.config.fold_stereo_cap_mm is None else self.config.fold_stereo_cap_mm ** 2
        wt = self.config.fold_prev_weight  # (the previous tip, in the root frame)
        pt0 = self._tip_root(f, prev) if wt is not None else None
        prior = self._fold_prior_fn(lg, wf, wm, wp, tm, tp)
        fast = _FOLD_JIT[0] and fastik.enabled() and self.config.fold_prior_sum_share is None and \
            self.config.fold_prior_depth_share is None and (wt is None or wt >= 0)  # (speed, session 21: hand/fastfold.py)
        for i, (view, (o, d)) in enumerate(views):
            other = views[1 - i][1]

            def score(t):
                aa, m, qp, res, _ = lg.solve((o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]), prev)
                q = (aa, m, qp)
                tip = self._tip_root(f, q)
                c = res * res + min(_ray_dist2(tip, other), cap2) + prior(m, qp)
                if wt is not None:
                    c += wt * ((tip[0] - pt0[0]) ** 2 + (tip[1] - pt0[1]) ** 2 + (tip[2] - pt0[2]) ** 2)
                return c, q

            t0 = -(o[0] * d[0] + o[1] * d[1] + o[2] * d[2])
            if t0 - reach <= 0:
                return None
            n = -1
            if fast:  # the same search, one compiled call (vision/speed21.py's ``fold_search``)
                cb, qb, n = _fold_search_fast(lg, o, d, other, prev, t0, reach, cap2, wf, wm, wp, tm, tp, wt, pt0)
            if n < 0:
                cb, qb, n = _depth_search(score, t0, reach)
            its += n
            if best is None or cb < best[0]:
                best = (cb, qb)
        _, q = best
        tip = self._tip_root(f, q)
        own = math.sqrt(max(_ray_dist2(tip, r) for r in local.values()))
        return q, own, min(its, self.config.max_iterations), "both", self._from_root(f, tip, w)

    def _fold_miss_weight(self, local: dict, f: str | None = None) -> float:
        """The factor 1 + (miss / ``fold_stereo_miss_mm``)^2 on the fold prior's squared weight in
        :meth:`_solve_fold_stereo`; miss (mm) the closest distance between the two rays of ``local``
        (view -> (origin, unit direction), any one frame). Parallel rays: their distance apart.

        With ``IKConfig.fold_stereo_track_miss_mm`` s_t and the trackers' own two rays of finger ``f``
        (``self.fold_track_rays``, left camera frame; the distance is the same in any frame): a + (miss_track /
        s_t)^2 (:meth:`_track_miss`); without them the given rays' factor (1 where ``fold_stereo_miss_mm`` is None).

        Measured (session 24, depth helper): the key's comment in :class:`IKConfig` (IK replay: it loses)."""
        a = self.config.fold_stereo_agree_share
        a = 1.0 if a is None else a
        st = self.config.fold_stereo_track_miss_mm
        if st is not None and f is not None:
            m = self._track_miss(f)
            if m is not None:
                return a + (m / st) ** 2
        if self.config.fold_stereo_miss_mm is None:
            return 1.0
        (o1, d1), (o2, d2) = list(local.values())[:2]
        w0 = (o1[0] - o2[0], o1[1] - o2[1], o1[2] - o2[2])
        cx, cy, cz = d1[1] * d2[2] - d1[2] * d2[1], d1[2] * d2[0] - d1[0] * d2[2], d1[0] * d2[1] - d1[1] * d2[0]
        n = math.sqrt(cx * cx + cy * cy + cz * cz)
        if n > 1e-9:
            miss = abs(w0[0] * cx + w0[1] * cy + w0[2] * cz) / n
        else:
            miss = math.sqrt(_ray_dist2(o1, (o2, d2)))
        return a + (miss / self.config.fold_stereo_miss_mm) ** 2

    def _track_rays(self, f: str) -> dict | None:
        """Finger ``f``'s two rays through the trackers' own points (``self.fold_track_rays`` [f]: view ->
        (origin, direction), left camera frame; set by the pipeline before each solve); None where there are
        not two such rays."""
        own = (getattr(self, "fold_track_rays", None) or {}).get(f)
        return own if own is not None and len(own) == 2 else None

    def _track_miss(self, f: str) -> float | None:
        """The closest distance (mm) of :meth:`_track_rays` (:func:`handmimic.hand.fold_relax.miss`), 0 for
        (nearly) parallel ones; None where there are not two such rays."""
        from handmimic.hand import fold_relax

        own = self._track_rays(f)
        return None if own is None else fold_relax.miss(self, f, own)

    def _fold_adapt(self, f, local: dict, tm: float, tp: float, prev) -> tuple[float, float]:
        """``IKConfig.fold_prior_adapt``: this frame's ray meeting posture (rays missing by at most
        ``fold_stereo_miss_mm``, 1.5 where None) added to finger ``f``'s run (cleared by :meth:`solve` when
        the finger leaves depth doubt, and by :meth:`reset`); from 3 postures on the targets ``tm``, ``tp``
        move ``fold_prior_adapt`` of the way toward their mean."""
        acc = self.__dict__.setdefault("_adapt", {}).setdefault(f, [0.0, 0.0, 0])
        near = _rays_nearest(*list(local.values())[:2])
        if near is not None and near[0] > 0 and near[1] > 0 and near[2] <= (self.config.fold_stereo_miss_mm or 1.5):
            _, m, qp, _, _ = self._long[f].solve(near[3], prev)
            acc[0] += m
            acc[1] += qp
            acc[2] += 1
        if acc[2] < 3:
            return tm, tp
        a = self.config.fold_prior_adapt
        return tm + a * (acc[0] / acc[2] - tm), tp + a * (acc[1] / acc[2] - tp)

    def _fold_own_centre(self, f, local: dict, tm: float, tp: float, prev) -> tuple[float, float]:
        """The fold prior's (MCP, PIP) centre (rad) for :meth:`_solve_fold_stereo` with
        ``IKConfig.fold_stereo_own``: the fixed targets ``tm``, ``tp`` moved toward the posture of
        the point where the two rays of ``local`` (view -> (origin, unit direction), finger ``f``'s root
        frame) pass nearest each other by a = fold_stereo_own / (1 + (miss / s)^2), miss their
        distance apart (mm), s = ``fold_stereo_miss_mm`` (1.5 where None). Parallel rays or a point behind either camera: the fixed targets."""
        near = _rays_nearest(*list(local.values())[:2])
        if near is None or near[0] <= 0 or near[1] <= 0:
            return tm, tp
        _, _, miss, mid = near
        _, m, qp, _, _ = self._long[f].solve(mid, prev)
        scale = self.config.fold_stereo_miss_mm or 1.5
        a = self.config.fold_stereo_own / (1.0 + (miss / scale) ** 2)
        return tm + a * (m - tm), tp + a * (qp - tp)

    def _rays_to_root(self, f, rays: dict, w) -> dict:
        """view -> (origin, unit direction) of each well-formed camera ray of ``rays`` in finger
        ``f``'s root frame (wrist point ``w``); malformed or zero-length rays are left out."""
        local = {}
        for view, ray in rays.items():
            try:
                o, d = _point(ray[0]), _point(ray[1])
            except (TypeError, IndexError):
                continue
            if o is None or d is None:
                continue
            n = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
            if not n > 0:
                continue
            local[view] = (self._to_root(f, o, w), self._dir_to_root(f, (d[0] / n, d[1] / n, d[2] / n)))
        return local

    def _solve_rays(self, f, rays: dict, w):
        """Finger ``f`` on one of its camera rays (see :meth:`solve`); returns (q, residual, iters, view, tip) or None."""
        cfg = self.config
        prev = self._prev[f]
        pred = self._tip_root(f, prev)
        local = self._rays_to_root(f, rays, w)
        if not local:
            return None

        def dist(p, ray):
            (ox, oy, oz), (dx, dy, dz) = ray
            vx, vy, vz = p[0] - ox, p[1] - oy, p[2] - oz
            t = vx * dx + vy * dy + vz * dz
            return math.sqrt(max(vx * vx + vy * vy + vz * vz - t * t, 0.0)), t

        cap2 = cfg.ray_cap_mm ** 2
        cands = []
        for view, ray in local.items():
            (ox, oy, oz), (dx, dy, dz) = ray
            if f != "thumb":
                # joint-space prior: the constant-velocity prediction (the depth along one ray is free)
                v = self._vel_long[f]
                qpred = (prev[0] + v[0], prev[1] + v[1], prev[2] + v[2])
                lg = self._long[f]
                aa, m, qp, _, its = lg.solve_ray(ray[0], ray[1], qpred, self._ray_w, cfg.max_iterations,
                                                 cfg.ray_synergy_mm_per_rad ** 2, lg.p_hi / lg.m_hi)
                q = (aa, m, qp)
                tip = self._tip_root(f, q)
            else:
                # the thumb's LM (eq. 9) on the residual across the ray, pulled toward the
                # constant-velocity prediction
                v = self._vel_thumb
                th = self._thumb
                if cfg.thumb_ray_still:
                    v = (0.0, 0.0, 0.0, 0.0)  # IKConfig.thumb_ray_still: the previous posture, no extrapolation
                qpred = [_clip(prev[i] + v[i], th.lo[i], th.hi[i]) for i in range(4)]
                # start: the prediction or a point of the closing diagonal (TM, MCP, IP together), the
                # nearest to the ray (as for I/M/R, the open posture sees a flexion only to second order)
                start = th.ray_start(qpred, ray)
                q, _, its = th.solve(None, qpred, start, ray=ray, wvec=self._ray_w_thumb)
                tip = self._tip_root(f, q)
                if dist(tip, ray)[1] <= 0:
                    continue  # behind the camera
            if its == 0:
                continue
            own, _ = dist(tip, ray)
            cands.append((view, q, its, tip, own))
        if len(local) == 2:
            # both views: where the two rays pass nearest each other (the stereo checks refused the pair,
            # but rays that nearly meet are a 3-D point), solved like a measured tip
            near = _rays_nearest(*local.values())
            if near is not None and near[0] > 0 and near[1] > 0 and near[2] < cfg.ray_cap_mm:
                mid = near[3]
                if f == "thumb":
                    q, _, k = self._thumb.solve(mid, self._prev["thumb"], prev)
                else:
                    aa, m, qp, _, k = self._long[f].solve(mid, prev)
                    q = (aa, m, qp)
                tip = self._tip_root(f, q)
                cands.append(("both", q, k, tip, max(dist(tip, r)[0] for r in local.values())))
        conf = getattr(self, "ray_conf", None) if f == "thumb" and (
            cfg.thumb_ray_conf_r is not None or cfg.thumb_ray_conf_coast is not None) else None

        def choose(cands, pred, pull):
            best = None
            for view, q, its, tip, own in cands:
                if conf:
                    # IKConfig.thumb_ray_conf_r: each view's ray distance weighed by its 2-D confidence
                    cost = sum(conf.get(v2, 1.0) * min(dist(tip, r)[0] ** 2, cap2) for v2, r in local.items())
                else:
                    cost = sum(min(dist(tip, r)[0] ** 2, cap2) for r in local.values())
                cost += pull * ((tip[0] - pred[0]) ** 2 + (tip[1] - pred[1]) ** 2 + (tip[2] - pred[2]) ** 2)
                if best is None or cost < best[0]:
                    best = (cost, q, own, min(its, cfg.max_iterations), view, tip)
            return best

        if f == "thumb" and cfg.thumb_ray_anchor is not None and len(local) == 2 and \
                getattr(self, "thumb_prev_xyz", None) is not None and cands:
            # IKConfig.thumb_ray_anchor: the pull toward the previous output tip, the unreachable rays out
            base = choose(cands, pred, 0.02)
            pred = self._to_root("thumb", self.thumb_prev_xyz, w)
            if cfg.thumb_ray_own_mm is not None:
                near = [c for c in cands if c[4] <= cfg.thumb_ray_own_mm]
                if near:
                    cands = near
            best = choose(cands, pred, cfg.thumb_ray_anchor)
            st = self.__dict__.setdefault("thumb_anchor_stats", [0, 0])  # [solves, view choice changed]
            st[0] += 1
            st[1] += int(best[4] != base[4])
        else:
            best = choose(cands, pred, 0.02)
        if best is None:
            return None
        _, q, own, its, view, tip = best
        jump = math.sqrt((tip[0] - pred[0]) ** 2 + (tip[1] - pred[1]) ** 2 + (tip[2] - pred[2]) ** 2)
        if ((cfg.ray_max_residual_mm is not None and own > cfg.ray_max_residual_mm)
                or (cfg.ray_max_jump_mm is not None and jump > cfg.ray_max_jump_mm)):
            return None
        return q, own, its, view, self._from_root(f, tip, w)
