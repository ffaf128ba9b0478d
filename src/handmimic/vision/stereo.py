"""Stereo correspondence and triangulation of the tracked points (paper §3.3).

"Epipolar geometry is used to find correspondences between two views. In order
to reduce computational efforts, matching features are searched on the
epipolar line in the search window of the second image provided by KF by means
of normalized correlation. 3D fingertip coordinates are computed by a standard
triangulation algorithm."

For each point tracked in the left view, :meth:`StereoMatcher.match`

1. takes a patch around it from the left image (sub-pixel, ``cv2.getRectSubPix``;
   its size follows the fingertip radius, larger for the wrist whose texture is
   the forearm's edges);
2. correlates it (``cv2.matchTemplate``, normalised cross-correlation
   ``TM_CCOEFF_NORMED``) with the right image inside the right tracker's Kalman
   window, or, without one, along the epipolar segment of the plausible depths;
3. keeps only responses within ``band_px`` of the epipolar line (the line of
   the undistorted point through the rig's fundamental matrix, mapped into the
   distorted image by the local Jacobian of the lens model), takes the best,
   refines it to sub-pixel by a parabola and snaps it onto the line;
4. checks it against the right view's own tracker when its result is given:
   the tracker's point must lie within ``max_epipolar_px`` of the line and
   within ``max_agree_px`` of the correlation match, and the disparity must be
   continuous with the previous frame's (``max_disparity_jump_px``); otherwise
   the point is marked unreliable for this frame;
5. triangulates (undistortion included) with :meth:`Rig.triangulate`:
   millimetres in the left camera frame.

Two additions to §3.3 as written (each can be switched off in :class:`StereoConfig`):

* ``refine``: where a pixel of disparity is worth >= ``refine_mm_per_px`` of depth at the hand's
  depth (z^2 / (f B); a narrow baseline or a far hand), a fingertip's right tracker point that passes
  the checks is replaced by the correlation's match within ``refine_px`` of it along the line, when
  that scores >= ``refine_score`` (the two trackers place a cap 1-3 px apart: 15-40 mm there);
* ``fold_refine``: a fingertip folded in both views (both trackers' fold flags) is refined that way
  whatever ``refine_mm_per_px`` says, above ``fold_refine_score`` (0.7). The two trackers' folded tip
  lands on different parts of the shaded cap: over 30 folded tips at the final frame the right view's
  x was -1.66 px off on average (std 1.95), the left's -0.04, +1.6 px of disparity (16-27 mm of depth).
  Measured (``bench_stereo.py --classify --tracker-cache``, I/M/IM/IR/MR/IMR/TIMR/CH x seeds 0-1,
  noise 2, 640x480; the trackers' output cached, the matcher alone changes): the both-views folded
  tips' 3-D error median 6.11 -> 3.99 mm, p95 58.5 -> 52.1 mm, > 8 mm 138 -> 92 and > 15 mm 66 -> 54
  of 562 (reliable 0.621 either way); every tip's p95 18.31 -> 17.27 mm. ``handmimic bench movements``
  x 3 seeds: the 8 fold movements 8/24 -> 11/24 (I, M, MR gain; IM and IR seed 1's index 30/32 mm
  off), seeds 3-5 6/24 -> 9/24 (I, IM, IR gain, none lose), the 17 movements 22/51 -> 25/51; ``--vary-look --noise 8 --distortion --principal-offset`` on
  I/M/IR/MR/IMR/TIMR 6/18 either way, MR's stereo p95 38.6 -> 16.1 mm. Scores 0.5 / 0.6: median 3.7 mm
  but p95 58 mm and every tip's p95 20.5 mm; 0.8: median 5.5 mm; 0.85 (refine_score): no change (a
  correct folded match scores ~0.7: the palm's edges behind the tip shift between the views).
  ``fold_fallback`` (off): such a tip whose right tracker point fails the line is matched by the same
  correlation instead: reliable 0.62 -> 0.70 but > 15 mm 54 -> 67, the 8 fold movements 11/24 -> 10/24;
  ``fold_mask_factor`` (0: off) 0.9, the folded patch correlated within 0.9 radii: folded tips > 8 mm
  92 -> 68, > 15 mm 54 -> 41 (median 4.06 mm), every tip's > 15 mm 215 -> 201, but the 8 fold
  movements 11/24 either way (IM s1 and IMR s2 gain, IM s2 and MR s2 lose), seeds 3-5 9/24 -> 8/24
  (IM s5 loses): left off;
* ``thumb_refine`` ("off", session 6): the thumb's tip is not refined; the right tracker's point that
  passes the checks is triangulated as it is. Over the palm the thumb's patch takes in the palm ~30 mm
  behind the cap, whose edges shift between the views: the correlation is pulled toward the palm's
  disparity (the last frames of T seeds 5/17: both trackers within 0.1 px of the true disparity, the
  refinement's match 2.2 / 2.0 px short, 28.6 / 19.7 mm too deep; over T seeds 0-3, 5, 13, 17 the
  refinement's disparity error was -2.5 .. -0.3 px, always short). The trackers place the thumb's cap
  alike in both views (the same half-ring search, seen from near directions). Measured (``bench
  movements``, 640x480, against 1eedd7b): T TM TI TIM x seeds 0-19 42 -> 46 of 80 (T 85 -> 100 %, TI 50 ->
  55 %, TM and TIM the same; TI s9 loses: its right thumb is 15 px off and the left ray's depth falls the
  other way); held-out seeds 20-25 13 -> 14 of 24 (T 83 -> 100 %, no loss); ``--noise 8 --vary-look
  --distortion --principal-offset`` seeds 0-2 6 -> 7 of 12; 17 movements x seeds 0-2 unchanged. With
  ``IKConfig.thumb_max_residual_mm``, TR TIR TMR TIMR x seeds 0-19 36 -> 34 of 80: TR s17 (thumb 15.1 mm)
  and TIMR s3 (middle PIP 15.6 deg) pass with "on" (checked one by one). "on" is the earlier behaviour;
* ``refine_noisy_score`` (session 23, robust helper; None: **off**): on a noisy frame (:func:`frame_noise`
  of the frame the matcher sees above ``refine_noisy_sigma``, 2 grey levels) the refinement above is taken
  from that score on. Why: the noise's damage on the grey wall is depth along the sight line (of the tips'
  per-frame errors over 15 mm on walloff, 95 % lie along it, median 19 mm against 2 mm across): both
  views' tip points err by ~1 px, with a disparity bias (median |bias| 0.44 px over the still tips of the
  final holds, + (toward the cameras) in 28 of 34) and jitter (0.57 px), times z^2 / (f B) (2-13 mm per px
  on the benchmark's rigs; seeds 5 and 8, at 13.4 and 10.6, pass 4 and 2 of 17 on walloff). The
  correlation's match of a correct tip scores 0.6-0.85 at noise 8, so refine_score 0.85 rejects it on
  50-75 % of frames (T s5 walloff: acted on 24 of 60 index frames at 0.85, 59 of 60 at 0.6; the middle's
  right-view error -1.35 -> -0.96 px). Measured with 0.6 (``--config`` ``stereo: {refine_noisy_score:
  0.6}``; ``refine_score: 0.6`` gives the same decisions on these frames, frame_noise ~7.9-8.5 there):
  walloff (``bench movements --seed 3 --sequences 7 --noise 8 --vary-look --distortion --principal-offset
  --background wall --keep /tmp/pool_walloff``) 57 -> 63 of 119, +7 (IM s5, IMR s7, IR s5, T s5 s8 s9, TIR
  s3) -1 (I s5); held-out walloff_ho (``--seed 0 --sequences 3 ... --keep /tmp/pool_walloff_ho``) 29 -> 29,
  +2 (CH s1, I s1) -2 (OH s2, TI s1). Confined to noisy frames: frame_noise is 0.000 on every sampled
  left view of /tmp/pool_wall (1126 raw frames, every 10th) and < 1 on the hand's own pixels of a clean
  render (the flattened wall frame and the dark panel count only pixels above 0); the refinement is asked
  only where a score falls between the two thresholds, so a clean frame's matches are those without the
  setting (tests/test_stereo_refine_noisy.py);
* ``fallback="wrist"``: a right tracker's wrist off the epipolar line (the two trackers put the wrist
  at different heights of the forearm) is matched by correlation near the tracker's disparity instead
  of being dropped (the one-view fold checks and the hand's calibration need the wrist's 3-D point).

Every unreliable point says why (:attr:`StereoPoint.reason`); ``benchmarks/bench_stereo.py
--classify`` counts them over the movements.

The "disparity" is measured along the epipolar line from the image of the
left ray's point at infinity, so it is defined for any rig, not only a
rectified one (for parallel cameras it is u_left - u_right).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from handmimic.config import dataclass_from_dict
from handmimic.errors import HandmimicError
from handmimic.geometry.rig import Rig

__all__ = ["StereoConfig", "StereoPoint", "StereoMatcher", "triangulate_points"]


@dataclass
class StereoConfig:
    """Settings of :class:`StereoMatcher` (px unless stated)."""

    patch_radius_factor: float = 1.0  # template half-size = this x the tip radius (more takes in the palm behind it)
    mask_radius_factor: float = 0.0  # fingertips: correlate only within this x the radius (0 = whole patch);
    # a flexed tip lies in front of the palm, whose edges shift against it between the views
    wrist_patch_factor: float = 5.5  # the wrist's template half-size, in fingertip radii
    default_radius_px: float = 8.0  # fingertip radius when no tracker result says it
    band_px: float = 1.5  # how far off the epipolar line a match may lie (calibration error)
    snap_to_line: bool = True  # move the match onto the epipolar line before triangulating
    min_score: float = 0.5  # normalised correlation below this: unreliable
    max_epipolar_px: float = 4.0  # the right tracker's point to the epipolar line
    # ... and for a fingertip at least this many tip radii (0 = off: max_epipolar_px alone). A big hand
    # near the cameras (tip radius 11-12 px) had its right index placed 4.0-4.8 px off the left's line
    # on a still open hand (0.35-0.4 radii below the disc centre, the left view's on it), refused on
    # every frame: never reliable, calibrated late or never (PipelineConfig.calib_epi_px). Off, measured
    # only on session 12's own renders of seed 32's hand and framing (seeds 70-84, 0.45): the same
    # verdicts as calib_epi_px 8 on all 17 (MR TM TR TIM s71 s74 2 -> 7 of 8; TI 7 -> 6, TI s71 lost:
    # so that loss is the open-hand calibration's, not the admitted point's); TM s90 and its hand moved
    # down 90-160 mm: unchanged. 0.6: the same on those 17, and TM s90 (518 mm, scale 1.05, its right
    # index 4.5-4.7 px off, calibrated at frame 25 without) with the hand 0 / 90 / 130 / 160 mm lower
    # 1 -> 2 of 4 (won the 130 mm one). Not run on /tmp/pool: 0.45 acts on every frame of a tip above
    # 8.9 px radius, 0.6 above 6.7 px (most hands), so it needs the whole pools both ways
    max_epipolar_r: float = 0.0
    max_agree_px: float = 6.0  # the right tracker's point to the correlation match
    max_disparity_jump_px: float = 20.0  # disparity change from the previous reliable frame
    reset_after: int = 5  # unreliable frames in a row after which the disparity history is dropped
    # without a disparity history, search the hand's depth range: this far in front of its
    # reference depth (a flexed finger comes toward the cameras) and this far behind
    hand_front_mm: float = 120.0
    hand_back_mm: float = 60.0
    acquire_score: float = 0.7  # a point without a disparity history needs this score to become reliable,
    confirm_frames: int = 3  # or min_score with the same disparity (within 3 px) this many frames in a row
    min_depth_mm: float = 150.0  # plausible depths when nothing else is known
    max_depth_mm: float = 2500.0
    # what is correlated: "grey" levels, or the "gradient" magnitude (the silhouette's edges
    # dominate it, which both views see around the same 3-D centre; shading inside a
    # rounded tip is seen from two directions and pulls the grey match toward the camera)
    feature: str = "gradient"
    use_tracker_point: bool = True  # triangulate with the right tracker's point when it passes the checks
    require_agreement: bool = False  # also require the right tracker's point within max_agree_px of the correlation match
    # when the normalised correlation runs (with use_tracker_point and without require_agreement the
    # right tracker's point alone decides whether a point is reliable, and is what is triangulated):
    # "always": for every point (§3.3 as written; every score is reported);
    # "failed": not where the right tracker's point passes the checks (epipolar line, disparity gate;
    #   score 0 there), for the points whose tracker point fails them or is missing;
    # "missing": only for the points the right tracker does not have; a tracker point that fails the
    #   checks is reported as it is, unreliable, without a search.
    # The three give the same reliable points and 3-D coordinates; they differ in the score and in
    # `right` / `xyz` of unreliable points (the correlation's match or the tracker's point).
    correlate: str = "missing"
    # a tip folded in one view only (matched by correlation from that view) must lie this far from
    # every other reliable fingertip (two tips cannot share a place; the fold found another finger's)
    min_tip_separation_mm: float = 10.0
    # ... and project into the other view within this many tip radii of that view's own tracker point
    # (which stopped on the finger's knuckle, ~4.5 radii above the folded tip, or stayed up to ~11 radii
    # away where the open tip was; a fold found on another part of the hand lands farther); 0: not checked
    fold_reach_r: float = 12.0
    # two tips folded in one view each (e.g. the left tracker's middle fold matched into the right view,
    # the right tracker's ring fold matched back into the left one) whose 3-D points lie within
    # min_tip_separation_mm of each other found the same folded tip: the separation check alone kept the
    # one checked first (the finger order decided). "drop": both become unreliable ("collision"; their
    # fingers fall back to the ray / fold prior solve, or fold_rematch below); "score": the higher
    # correlation score keeps it (a coin flip: TM seed 0 had the true middle fold at 0.71 against the
    # spurious ring's 0.63, the constructed pair of tests/test_stereo_fold_collision.py the spurious one
    # at 0.73 against 0.70); "off": the old order-dependent behaviour. TM seed 0's last frame: the right
    # tracker's ring fold sat on the middle's folded tip (131 px below the open ring tip, 11.4 tip radii:
    # inside fold_reach_r) and was kept 105 mm off (ring MCP/PIP 70/78 deg off); "drop" + fold_rematch:
    # ring 1.4 mm (stereo), middle 1.3 mm (ray), TM 2 -> 3 of 3; no other of the 51 sequences of seeds
    # 0-2 or the 27 held-out fold sequences of seeds 3-5 changes its verdict
    fold_collision: str = "drop"
    # ... and a right-view-only fold that lost is matched again from the left tracker's point (correlation
    # along the epipolar line, without the right tracker's point); False: it stays unreliable
    fold_rematch: bool = True
    # a right tracker's point that fails the checks (off the epipolar line, outside the disparity gate):
    # "none": the point is unreliable (§3.3 with the tracker as the judge); "wrist": for the wrist the
    # correlation along the epipolar line inside the window decides instead (the two trackers place the
    # wrist at different heights of the forearm, which the line does not forgive; its large patch
    # matches well; where a pixel of disparity is worth < refine_mm_per_px, without a distorted right view,
    # the tracker's wrist moved onto the line within wrist_line_r tip radii is taken instead: no
    # correlation); "all": for every point
    fallback: str = "wrist"
    wrist_line_r: float = 3.0  # ... within this many tip radii of the line (farther: the correlation decides)
    wrist_fallback_factor: float = 3.0  # the wrist's template half-size in that search, tip radii (a quarter
    # of the work of wrist_patch_factor's; the same 3-D wrist error over the 17 movements)
    # a fingertip the right tracker has: the left patch is correlated along the epipolar line within
    # max_agree_px of the tracker's point, and a match there (score >= min_score) replaces the tracker's
    # point (sub-pixel, on the line: the two trackers place a folded or shaded cap 0.2-0.5 radii apart,
    # which at a 50 mm baseline and 650 mm is 15-40 mm of depth); a tracker point that fails the checks
    # stays unreliable (rescuing it by this match gave 31 mm median errors: both trackers were off the
    # tip). False: the tracker's point as it is
    refine: bool = True
    refine_px: float = 6.0  # how far along the line from the tracker's point the refinement looks
    refine_score: float = 0.85  # the refinement's match replaces the tracker's point only above this score
    # refine only where a pixel of disparity is worth at least this much depth at the hand's depth,
    # z^2 / (f B) mm (a wide baseline forgives the trackers' pixel; the patch's own bias then dominates)
    refine_mm_per_px: float = 4.0
    # a fingertip folded in BOTH views (both trackers' fold flags): the refinement above runs for it
    # whatever refine_mm_per_px says (the two trackers' folded tip lands on different parts of the
    # shaded cap: the right view's x averaged -1.66 px off (std 1.95), the left's -0.04, over 30 folded
    # tips; +1.6 px of disparity, 16-27 mm of depth); its match replaces the right tracker's point only
    # above fold_refine_score. False: the tracker's point as refine_mm_per_px decides (the old behaviour)
    fold_refine: bool = True
    fold_refine_score: float = 0.7
    # (session 7, measured, no key: over 95 tips folded in both views at the last frames of CH TIMR TMR MR
    # IMR seeds 0-7 this refinement's right point beats the right tracker's own: median 2.8 vs 3.4 px off
    # the truth, the raw triangulation 6.6 vs 9.9 mm (3.7 vs 6.2 where the left point is within 4 px;
    # 2 mm better in 19, worse in 6); the tracker's point moved onto the line: 4.0 px, 10.0 mm)
    # ... and such a tip whose right tracker point fails the checks (off the epipolar line: 38 % of the
    # folded tips) is matched by that correlation near it instead (score >= fold_refine_score)
    fold_fallback: bool = False
    # ... and its patch is correlated only within this x the tip radius (mask_radius_factor for it; the
    # palm's edges behind a folded tip shift between the views); 0: mask_radius_factor
    fold_mask_factor: float = 0.0
    # the thumb's tip: "off" triangulates the right tracker's point as it passes the checks; "on" refines
    # it as every other tip (refine above; the earlier behaviour). See the module docstring
    thumb_refine: str = "off"
    # a still point's stereo xyz from its 2-D points averaged over the frames it has been still (vision/
    # still_stereo.py, session 23): at most this many frames (0 = off: each frame triangulated alone, §3.3);
    # a run counts as still when every frame's point lies within still_r_px of the run's mean in both views,
    # and is averaged from still_min_frames frames on. Off: walloff 16 / 3.0 px +2 -9 of 55 (the module doc)
    still_frames: int = 0
    still_r_px: float = 2.0
    still_min_frames: int = 4
    # on a noisy frame (frame_noise of the left view above refine_noisy_sigma grey levels) the refinement
    # above is taken from this score on instead of refine_score (None = off): the normalised correlation
    # of a correct match falls with the pixel noise (noise 8 on the grey wall: the open tips' refinement
    # scores a median 0.79-0.88, below refine_score in 50-75 % of frames, session 23). Off: 0.6 on the walloff
    # pool 57 -> 63 of 119 (+IM s5, IMR s7, IR s5, T s5 s8 s9, TIR s3; -I s5), held-out walloff_ho 29 -> 29
    # (+CH s1, I s1; -OH s2, TI s1): no net gain on the held-out pool (the module doc)
    refine_noisy_score: float | None = None
    refine_noisy_sigma: float = 2.0
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        for n in ("patch_radius_factor", "wrist_patch_factor", "default_radius_px", "band_px", "hand_front_mm",
                  "hand_back_mm",
                  "max_epipolar_px", "max_agree_px", "max_disparity_jump_px", "min_depth_mm",
                  "min_tip_separation_mm", "refine_px", "wrist_fallback_factor"):
            if not float(getattr(self, n)) > 0:
                raise HandmimicError(f"stereo config: {n} must be > 0, got {getattr(self, n)!r}")
        if not float(self.max_epipolar_r) >= 0:
            raise HandmimicError(f"stereo config: max_epipolar_r must be >= 0, got {self.max_epipolar_r!r}")
        if not -1.0 <= self.min_score < 1.0:
            raise HandmimicError(f"stereo config: min_score must be in [-1, 1), got {self.min_score!r}")
        if self.max_depth_mm <= self.min_depth_mm:
            raise HandmimicError("stereo config: max_depth_mm must exceed min_depth_mm")
        if self.feature not in ("grey", "gradient"):
            raise HandmimicError(f"stereo config: feature must be 'grey' or 'gradient', not {self.feature!r}")
        if self.correlate not in ("always", "failed", "missing"):
            raise HandmimicError("stereo config: correlate must be 'always', 'failed' or 'missing', "
                                 f"not {self.correlate!r}")
        if not -1.0 <= float(self.fold_refine_score) <= 1.0:
            raise HandmimicError(f"stereo config: fold_refine_score must be in [-1, 1], got {self.fold_refine_score!r}")
        if not float(self.fold_mask_factor) >= 0:
            raise HandmimicError(f"stereo config: fold_mask_factor must be >= 0, got {self.fold_mask_factor!r}")
        if not float(self.fold_reach_r) >= 0:
            raise HandmimicError(f"stereo config: fold_reach_r must be >= 0, got {self.fold_reach_r!r}")
        if self.fold_collision not in ("off", "score", "drop"):
            raise HandmimicError("stereo config: fold_collision must be 'off', 'score' or 'drop', "
                                 f"not {self.fold_collision!r}")
        if self.thumb_refine not in ("on", "off"):
            raise HandmimicError(f"stereo config: thumb_refine must be 'on' or 'off', not {self.thumb_refine!r}")
        if self.fallback not in ("none", "wrist", "all"):
            raise HandmimicError(f"stereo config: fallback must be 'none', 'wrist' or 'all', not {self.fallback!r}")
        if int(self.still_frames) != 0 and int(self.still_frames) < 2:
            raise HandmimicError(f"stereo config: still_frames must be 0 (off) or >= 2, got {self.still_frames!r}")
        if not float(self.still_r_px) > 0:
            raise HandmimicError(f"stereo config: still_r_px must be > 0, got {self.still_r_px!r}")
        if int(self.still_min_frames) < 2 or (int(self.still_frames) and int(self.still_min_frames) > int(self.still_frames)):
            raise HandmimicError("stereo config: still_min_frames must be >= 2 and <= still_frames, "
                                 f"got {self.still_min_frames!r}")
        if self.refine_noisy_score is not None and not -1.0 <= float(self.refine_noisy_score) <= 1.0:
            raise HandmimicError(f"stereo config: refine_noisy_score must be in [-1, 1] or None, got {self.refine_noisy_score!r}")
        if not float(self.refine_noisy_sigma) >= 0:
            raise HandmimicError(f"stereo config: refine_noisy_sigma must be >= 0, got {self.refine_noisy_sigma!r}")
        if int(self.reset_after) < 1 or int(self.confirm_frames) < 1:
            raise HandmimicError("stereo config: reset_after and confirm_frames must be integers >= 1")

    @classmethod
    def from_dict(cls, d: dict | None) -> "StereoConfig":
        return dataclass_from_dict(cls, d, "stereo")


@dataclass
class StereoPoint:
    """One point's stereo result.

    right : (u, v) px in the right image (distorted, as observed), or None.
    xyz : (3,) mm in the left camera frame, or None.
    reliable : the match passed every check of §3.3 this frame.
    epipolar_px : distance of the right tracker's point (else of the raw
        correlation peak) to the epipolar line, px; None when there is none.
    score : normalised correlation of the match (-1..1; 0 when not searched).
    disparity_px : along the epipolar line, from the image of the point at infinity, px.
    reason : why it is not reliable ("" when it is): "no_left" (no finite left point), "no_region"
        (the search region leaves the image), "line_misses" (the epipolar band misses the region or the
        disparity gate), "flat" (a template without texture), "score" (correlation below min_score, or
        below acquire_score without confirm_frames), "epipolar" (the right tracker's point off the line),
        "disparity" (outside the disparity gate), "agree" (require_agreement), "triangulation",
        "no_wrist" / "behind_wrist" / "separation" / "reach" / "collision" (a one-view fold's checks).
    """

    right: tuple[float, float] | None
    xyz: np.ndarray | None
    reliable: bool
    epipolar_px: float | None
    score: float
    disparity_px: float | None = None
    reason: str = ""


def frame_noise(img, step: int = 8, min_px: int = 200) -> float:
    """A robust estimate of a frame's pixel noise sigma, grey levels (``StereoConfig.refine_noisy_score``):
    the horizontal second difference ``I[x-1] - 2 I[x] + I[x+1]`` of every ``step``-th row (its sigma is
    sqrt(6) that of white noise), by 1.4826 x its median absolute deviation, so that the sparse edges
    and the smooth shading of a clean frame do not count: 0.0 on the noise-free renders (a flat
    background, antialiased edges), ~8 at the renderer's ``--noise 8``. Only places whose three pixels
    are all above 0 count: the matcher sees the grey wall's frame flattened (``vision/grey_wall.py``:
    the wall set to 0, the hand's pixels keep their noise), and a dark panel is 0 too; fewer than
    ``min_px`` such places: 0.0. BGR is converted to grey."""
    a = np.asarray(img)
    if a.ndim == 3:
        a = cv2.cvtColor(a, cv2.COLOR_BGR2GRAY)
    rows = a[::max(1, int(step))].astype(np.float32)
    if rows.shape[1] < 3:
        return 0.0
    l, c, r = rows[:, :-2], rows[:, 1:-1], rows[:, 2:]
    d = (l - 2.0 * c + r)[(l > 0) & (c > 0) & (r > 0)]
    if d.size < int(min_px):
        return 0.0
    med = float(np.median(d))
    return float(1.4826 * np.median(np.abs(d - med)) / math.sqrt(6.0))


def triangulate_points(rig: Rig, left: dict, right: dict) -> dict:
    """Triangulate named pixel pairs: name -> (3,) mm (left camera frame) for names with both views."""
    names = [n for n in left if left.get(n) is not None and right.get(n) is not None]
    if not names:
        return {}
    X = rig.triangulate(np.array([left[n] for n in names], float), np.array([right[n] for n in names], float))
    return {n: X[i] for i, n in enumerate(names)}


def _finite_uv(p):
    if p is None:
        return None
    try:
        u, v = float(p[0]), float(p[1])
    except (TypeError, ValueError, IndexError):
        return None
    return (u, v) if math.isfinite(u) and math.isfinite(v) else None


class StereoMatcher:
    """Finds each left point's match in the right view and triangulates it (§3.3)."""

    def __init__(self, rig: Rig, config: StereoConfig | None = None, _reverse: bool = True):
        if not rig.is_stereo:
            raise HandmimicError("stereo matching needs a stereo rig (K2, D2, R, T in rig.yaml)")
        self.rig = rig
        self.config = config or StereoConfig()
        self._F = rig.fundamental()
        self._KR = rig.K2 @ rig.R
        # the same as Python floats, for the scalar arithmetic of a few points per frame
        self._Fl = self._F.tolist()
        self._KRl = self._KR.tolist()
        self._KTl = (rig.K2 @ rig.T).tolist()
        self._K1l = rig.K1.tolist()
        self._dist_left, self._dist_right = rig.has_distortion("left"), rig.has_distortion("right")
        # Rig.triangulate's constants (normalised coordinates of undistorted pixels, the two cameras)
        self._c1, self._c2 = rig.K1[:2, 2].copy(), rig.K2[:2, 2].copy()
        self._Ki1, self._Ki2 = np.linalg.inv(rig.K1[:2, :2]).T, np.linalg.inv(rig.K2[:2, :2]).T
        self._P1 = np.hstack([np.eye(3), np.zeros((3, 1))])
        self._P2 = np.hstack([rig.R, rig.T[:, None]])
        self._masks: dict = {}
        self._nc: dict = {"left": {}, "right": {}}  # the frame's undistorted pixels (_undist)
        self._zcap: float | None = None  # a folded tip lies in front of the palm: the search's far depth, mm
        self._fB = float(rig.K1[0, 0]) * float(rig.baseline_mm)
        self._refine_now = False
        self._rscore = self.config.refine_score
        self._noise_sd = None
        self._fold_mask = 0.0  # this point: the mask of a both-views fold's patch (fold_mask_factor)
        self._fold_fb = False  # this point: a folded tip's tracker point that fails is matched (fold_fallback)
        self.reset()
        # the right-to-left matcher for tips folded in the right view only (built here, not in a frame)
        self._rev = StereoMatcher(rig.swapped(), self.config, _reverse=False) if _reverse else None

    def reset(self) -> None:
        """Forget the disparity history (after the tracker re-initialises)."""
        self._disp: dict[str, float] = {}
        self._bad: dict[str, int] = {}
        self._cand: dict[str, tuple[float, int]] = {}  # unconfirmed disparity and its frame count
        self._ref_depth: float | None = None  # the hand's depth: this frame's wrist, else the last frame's points
        self._fold_state: dict[str, tuple[bool, bool]] = {}  # (left, right) trackers' fold flags last frame
        if getattr(self, "_rev", None) is not None:
            self._rev.reset()

    # -- geometry (scalar arithmetic: these run a few times per point and frame) ------------
    def _line(self, uv_left_ideal):
        """Epipolar line (a, b, c), a^2+b^2 = 1, in the right view's ideal pixels."""
        (f00, f01, f02), (f10, f11, f12), (f20, f21, f22) = self._Fl
        u, v = uv_left_ideal
        a, b, c = f00 * u + f01 * v + f02, f10 * u + f11 * v + f12, f20 * u + f21 * v + f22
        n = math.hypot(a, b)
        return a / n, b / n, c / n

    def _ideal_right(self, uv):
        return self.rig.undistort_points(np.asarray(uv, float).reshape(-1, 2), "right")

    def _undist(self, view: str, pts: list) -> list:
        """Ideal px of distorted pixels ``pts`` ((u, v) float tuples) of ``view``, through the frame's
        cache (:meth:`match` empties it): one :meth:`Rig.undistort_normalized` call for those not
        seen yet this frame, their normalised coordinates kept for :meth:`_triangulate`. (Speed: with
        lens distortion a tip was undistorted up to three times per frame; the same values.)"""
        c = self._nc[view]
        miss = list(dict.fromkeys(p for p in pts if p not in c))
        if miss:
            nn, qq = self.rig.undistort_normalized(np.array(miss, float), view)
            for p, a, b in zip(miss, nn.tolist(), qq.tolist()):
                c[p] = (a, b)
        return [c[p][1] for p in pts]

    def _line_distorted(self, line, centre):
        """The line as a linear function of distorted right pixels near ``centre``: (A, B, C), A^2+B^2 = 1."""
        if not self._dist_right:
            return line
        c = np.asarray(centre, float)
        pts = np.array([c, c + (1.0, 0.0), c + (0.0, 1.0)])
        q = self._ideal_right(pts)
        J = np.stack([q[1] - q[0], q[2] - q[0]], axis=1)  # d ideal / d distorted
        a, b, cc = line
        g = np.array([a, b]) @ J
        off = a * q[0, 0] + b * q[0, 1] + cc - g @ c
        n = math.hypot(g[0], g[1])
        return float(g[0] / n), float(g[1] / n), float(off / n)

    def _ray(self, uv_left_ideal):
        """The left ray's direction K1^-1 (u, v, 1) (z = 1)."""
        K = self._K1l
        y = (uv_left_ideal[1] - K[1][2]) / K[1][1]
        x = (uv_left_ideal[0] - K[0][2] - K[0][1] * y) / K[0][0]
        return x, y

    def _ray_pixels(self, uv_left_ideal, zlo, zhi):
        """Bounding box (u0, v0, u1, v1) of the right (distorted) pixels of the left ray between the
        depths zlo and zhi (mm), or None."""
        x, y = self._ray(uv_left_ideal)
        if not self._dist_right:
            # a segment in front of the right camera projects onto the segment of its end points' images
            ends = []
            for z in (zlo, zhi):
                (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = self._KRl
                w = (c0 * x + c1 * y + c2) * z + self._KTl[2]
                if not w > 0:
                    ends = None
                    break
                ends.append((((a0 * x + a1 * y + a2) * z + self._KTl[0]) / w,
                             ((b0 * x + b1 * y + b2) * z + self._KTl[1]) / w))
            if ends is not None:
                (ua, va), (ub, vb) = ends
                if all(math.isfinite(s) for s in (ua, va, ub, vb)):
                    return min(ua, ub), min(va, vb), max(ua, ub), max(va, vb)
                return None
        P = np.outer(np.geomspace(zlo, zhi, 32), [x, y, 1.0])
        seg = self.rig.project(P, "right")
        seg = seg[np.all(np.isfinite(seg), axis=1)]
        if not len(seg):
            return None
        lo, hi = seg.min(0), seg.max(0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    def _inf_point(self, uv_left_ideal, line):
        """The image (ideal right px) of the left ray's point at infinity, and the line's direction."""
        x, y = self._ray(uv_left_ideal)
        (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = self._KRl
        w = c0 * x + c1 * y + c2
        if abs(w) < 1e-12:
            return None, None
        return ((a0 * x + a1 * y + a2) / w, (b0 * x + b1 * y + b2) / w), (-line[1], line[0])

    def _disparity_at(self, uv_left_ideal, line, z_mm, pi, t):
        """Disparity (px) of the left ray's point at depth ``z_mm`` (``pi, t`` from :meth:`_inf_point`)."""
        x, y = self._ray(uv_left_ideal)
        (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = self._KRl
        w = (c0 * x + c1 * y + c2) * z_mm + self._KTl[2]
        if pi is None or w == 0:
            return 0.0
        u = ((a0 * x + a1 * y + a2) * z_mm + self._KTl[0]) / w
        v = ((b0 * x + b1 * y + b2) * z_mm + self._KTl[1]) / w
        return _disp((u, v), pi, t) or 0.0

    def _normalized(self, view: str, uv: np.ndarray) -> np.ndarray:
        """(N, 2) normalised coordinates of distorted pixels ``uv`` (N, 2) of ``view``: those the
        frame's undistortions (:meth:`_undist`) left in the cache."""
        keys = [(float(u), float(v)) for u, v in uv.tolist()]
        self._undist(view, keys)
        return np.array([self._nc[view][k][0] for k in keys], float).reshape(-1, 2)

    def _triangulate(self, uv_left, uv_right) -> np.ndarray:
        """(N, 3) mm: :meth:`Rig.triangulate` of distorted pixel lists, without its per-call set-up."""
        a, b = np.array(uv_left, float), np.array(uv_right, float)
        a = self._normalized("left", a) if self._dist_left else (a - self._c1) @ self._Ki1
        b = self._normalized("right", b) if self._dist_right else (b - self._c2) @ self._Ki2
        X = cv2.triangulatePoints(self._P1, self._P2, a.T.copy(), b.T.copy())
        return (X[:3] / X[3]).T

    def _gate_box(self, box, line, pi, t, dlo, dhi):
        """Integer bounding box (x0, y0, x1, y1, inclusive) of the pixels of ``box`` (inclusive) within
        ``band_px`` of ``line`` (distorted px) whose disparity lies in [dlo, dhi]; None when there are none.

        The region is the window clipped by two slabs: a convex polygon on each side of the
        point at infinity (the gate is on |disparity|)."""
        band = self.config.band_px
        A, B, C = line
        planes = [(A, B, C - band), (-A, -B, -C - band)]
        if pi is None:
            spans = [None]
        elif dhi < 0 or dhi < dlo:
            return None
        elif dlo <= 0:
            spans = [(-dhi, dhi)]
        else:
            spans = [(dlo, dhi), (-dhi, -dlo)]
        xa, ya, xb, yb = box
        lo_x = lo_y = math.inf
        hi_x = hi_y = -math.inf
        det = 0.0 if pi is None else A * t[1] - B * t[0]
        for span in spans:
            if abs(det) > 0.1:
                # the band and the gate cross: a parallelogram, whose corners bound the region
                k = pi[0] * t[0] + pi[1] * t[1]
                poly = []
                for e in (-C - band, -C + band):  # A x + B y = e
                    for g in (k + span[0], k + span[1]):  # t0 x + t1 y = g
                        poly.append(((e * t[1] - B * g) / det, (A * g - t[0] * e) / det))
            else:
                hp = planes
                if span is not None:
                    k = pi[0] * t[0] + pi[1] * t[1]
                    hp = planes + [(t[0], t[1], -k - span[1]), (-t[0], -t[1], k + span[0])]
                poly = _clip([(xa, ya), (xb, ya), (xb, yb), (xa, yb)], hp)
            if poly:
                px, py = [q[0] for q in poly], [q[1] for q in poly]
                lo_x, hi_x = min(lo_x, min(px)), max(hi_x, max(px))
                lo_y, hi_y = min(lo_y, min(py)), max(hi_y, max(py))
        if lo_x > hi_x:
            return None
        bx0, bx1 = max(xa, math.ceil(lo_x - 1e-6)), min(xb, math.floor(hi_x + 1e-6))
        by0, by1 = max(ya, math.ceil(lo_y - 1e-6)), min(yb, math.floor(hi_y + 1e-6))
        if bx0 > bx1 or by0 > by1:
            return None
        return int(bx0), int(by0), int(bx1), int(by1)

    # -- the match ----------------------------------------------------------------------
    def match(self, left_grey: np.ndarray, right_grey: np.ndarray, left_points: dict,
              right_result=None, radius_px: float | None = None,
              folded: dict | None = None) -> dict[str, StereoPoint]:
        """Match and triangulate every named left point.

        Parameters
        ----------
        left_grey, right_grey : (H, W) uint8
            The two views (BGR is converted).
        left_points : dict
            name -> (u, v) px in the left image, or None.
        right_result : ViewResult, optional
            The right view's own tracker result this frame: its search windows
            (Kalman, §3.1) bound the search, its points must agree.
        radius_px : float, optional
            Fingertip radius in px (default: the right result's, else the config's).
        folded : dict, optional
            ``{"left": {name: bool}, "right": {name: bool}}``: the trackers' fold flags (a tip
            found folded over the palm, far below the knuckle the finger's window followed).
            When a flag changes, that point's disparity history is dropped (the tip jumps by a
            real 20-40 mm in depth) and it is acquired again. When only one view has the fold,
            the other view's tracker is still on the knuckle: its point and window are not used;
            the folded view's point is searched by correlation along its epipolar line in the
            other view (the hand's depth range; the acquisition score applies), from the right
            view into the left one when it is the right view that folded.

        Returns
        -------
        dict name -> StereoPoint (every name of ``left_points``).

        Only small regions of the images are read: the features (grey or gradient) are
        computed in the template's patch and in the strip of the search region that the
        epipolar band and the disparity gate leave, which gives the same correlation
        values as the features of the whole image (the filters' margins are included).
        The pipeline calls this once per frame, after both trackers.
        """
        cfg = self.config
        left_grey, right_grey = np.asarray(left_grey), np.asarray(right_grey)
        windows = getattr(right_result, "windows", None) or {}
        rpoints = {}
        if right_result is not None and getattr(right_result, "state", "tracking") == "tracking":
            rpoints = getattr(right_result, "points", None) or {}
        r = radius_px or getattr(right_result, "radius", None) or cfg.default_radius_px
        H, W = right_grey.shape[:2]
        out: dict[str, StereoPoint] = {}
        # the wrist first: its large patch is the most robust, and its depth then bounds the tips' search
        order = sorted(left_points, key=lambda n: n != "wrist")
        uvs = {}
        for name in order:
            uv = _finite_uv(left_points[name])
            if uv is None:
                out[name] = StereoPoint(None, None, False, None, 0.0, reason="no_left")
            else:
                uvs[name] = uv
        ideal = {}
        self._nc = {"left": {}, "right": {}}  # this frame's undistorted pixels (_undist)
        if uvs:  # one undistortion call per frame for the left points
            names = list(uvs)
            q = self._undist("left", [uvs[n] for n in names]) if self._dist_left else None
            for k, n in enumerate(names):
                ideal[n] = (float(q[k][0]), float(q[k][1])) if q is not None else uvs[n]
            if self._dist_right:  # and one for the right tracker's points
                self._undist("right", [p for p in (_finite_uv(rpoints.get(n)) for n in names) if p is not None])
        fl, fr = (folded or {}).get("left") or {}, (folded or {}).get("right") or {}
        z = self._ref_depth
        self._refine_now = bool(cfg.refine and z is not None and z * z >= cfg.refine_mm_per_px * self._fB)
        self._rscore = cfg.refine_score  # the refinement's score this point (fold_refine_score for a fold)
        self._noise_sd = None  # (refine_noisy_score) this frame's noise sigma, measured when first needed
        rev = {}
        single = []  # points folded in one view only: the weaker evidence, checked once more below
        other = {}  # their other view's tracker point: (view, (u, v))
        pend = []
        for name in (n for n in order if n in uvs):
            st = (bool(fl.get(name)), bool(fr.get(name)))
            if st != self._fold_state.get(name, (False, False)):
                # the tip jumped from its knuckle to the folded tip (or back) in a view: a real depth
                # change the disparity gate must not read as a mismatch; re-acquire the point
                self._disp.pop(name, None)
                self._cand.pop(name, None)
            self._fold_state[name] = st
            win, trk = windows.get(name), _finite_uv(rpoints.get(name))
            if name != "wrist" and st == (False, True) and trk is not None:
                rev[name] = trk  # only the right view folded: matched from the right view, below
                single.append(name)
                other[name] = ("left", uvs[name])
                continue
            if name != "wrist" and st == (True, False):
                if trk is not None:
                    other[name] = ("right", trk)
                win, trk = None, None  # only the left view folded: the right tracker is on the knuckle
                single.append(name)
            self._zcap = self._ref_depth + 10.0 if (st == (True, False) and self._ref_depth is not None) else None
            both_fold = bool(cfg.fold_refine and cfg.refine and name != "wrist" and st == (True, True))
            refine_now = self._refine_now
            if name == "thumb" and cfg.thumb_refine == "off":
                self._refine_now = False
            if both_fold:
                self._refine_now, self._rscore = True, cfg.fold_refine_score
                self._fold_fb, self._fold_mask = bool(cfg.fold_fallback), float(cfg.fold_mask_factor)
            c = self._correlate(name, left_grey, right_grey, (W, H), uvs[name], ideal[name], win, trk, r)
            self._zcap = None
            self._refine_now, self._rscore, self._fold_fb, self._fold_mask = refine_now, cfg.refine_score, False, 0.0
            if isinstance(c, StereoPoint):
                out[name] = c
            elif name == "wrist":
                out[name] = self._finish([c])[0]
                if out[name].reliable:
                    self._ref_depth = float(out[name].xyz[2])
            else:
                pend.append(c)
        for c, sp in zip(pend, self._finish(pend)):  # one triangulation for the fingertips
            out[c["name"]] = sp
        if rev:
            out.update(self._match_reverse(left_grey, right_grey, rev, r))
        else:
            self._rev_forget(left_points)
        if single:
            self._check_single_folds(out, single, other, r)
        if single and cfg.fold_collision != "off" and cfg.fold_rematch:
            # a right-view-only fold that lost a collision: the right tracker's fold was another finger's
            # tip; the left tracker's (unfolded) point is matched as usual, without the right tracker's
            for n in [n for n in single if n in rev and out[n].reason == "collision"]:
                c = self._correlate(n, left_grey, right_grey, (W, H), uvs[n], ideal[n], None, None, r)
                if not isinstance(c, StereoPoint):
                    sp = self._finish([c])[0]
                    if sp.reliable:
                        out[n] = sp
        zs = sorted(float(sp.xyz[2]) for sp in out.values() if sp.reliable and sp.xyz is not None)
        if zs:  # their median
            h = len(zs) // 2
            self._ref_depth = zs[h] if len(zs) % 2 else (zs[h - 1] + zs[h]) / 2.0
        return {n: out[n] for n in left_points}

    def _match_reverse(self, left_grey, right_grey, points: dict, radius: float) -> dict:
        """Right-view points matched in the left view (the swapped rig, the same checks), xyz in the
        left camera frame; their StereoPoint's ``right`` is the right view's point."""
        rv = self._rev
        if rv is None:  # (the reverse matcher itself)
            return {n: StereoPoint(None, None, False, None, 0.0, reason="no_region") for n in points}
        rv._ref_depth = self._ref_depth
        rv._zcap = None if self._ref_depth is None else self._ref_depth + 10.0  # (the right camera's depth is near)
        for n in list(rv._disp):
            if n not in points:  # only the history of a continuous reverse match is kept
                rv._disp.pop(n, None)
                rv._cand.pop(n, None)
        res = rv.match(right_grey, left_grey, points, None, radius_px=radius)
        out = {}
        for n, sp in res.items():
            xyz = None if sp.xyz is None else self.rig.R.T @ (np.asarray(sp.xyz, float) - self.rig.T)
            ok = sp.reliable and xyz is not None
            out[n] = StereoPoint(points[n], xyz, ok, sp.epipolar_px, sp.score, sp.disparity_px,
                                 "" if ok else (sp.reason or "triangulation"))
            self._disp.pop(n, None)
        return out

    def _check_single_folds(self, out: dict, names: list, other: dict | None = None,
                            radius: float = 0.0) -> None:
        """A tip folded in one view only rests on the palm, which faces the cameras: its 3-D point must
        lie in front of the wrist (this frame's reliable wrist point; none: not trusted) and apart from
        every other reliable fingertip (closer than ``min_tip_separation_mm``: the fold found another
        finger's tip), and its image in the other view within ``fold_reach_r`` tip radii of that view's
        tracker point (``other``: name -> (view, (u, v)); the knuckle that tracker stopped on). Points
        that fail become unreliable and lose their disparity history."""
        cfg = self.config
        w = out.get("wrist")
        zw = float(w.xyz[2]) if (w is not None and w.reliable and w.xyz is not None) else None
        if cfg.fold_collision != "off":
            self._fold_collisions(out, names)
        for n in names:
            sp = out.get(n)
            if sp is None or not sp.reliable:
                continue
            ok = zw is not None and float(sp.xyz[2]) < zw
            why = "no_wrist" if zw is None else "behind_wrist"
            if ok and cfg.fold_reach_r > 0 and radius > 0 and n in (other or {}):
                view, q = other[n]
                p = self.rig.project(np.asarray(sp.xyz, float)[None], view)[0]
                if not float(np.hypot(p[0] - q[0], p[1] - q[1])) <= cfg.fold_reach_r * radius:
                    ok, why = False, "reach"
            if ok:
                for m, o in out.items():
                    if m != n and m != "wrist" and o.reliable and o.xyz is not None and \
                            float(np.linalg.norm(o.xyz - sp.xyz)) < cfg.min_tip_separation_mm:
                        ok, why = False, "separation"
                        break
            if not ok:
                out[n] = dataclasses.replace(sp, reliable=False, reason=why)
                self._disp.pop(n, None)
                rv = getattr(self, "_rev", None)
                if rv is not None:
                    rv._disp.pop(n, None)

    def _fold_collisions(self, out: dict, names: list) -> None:
        """Two reliable one-view folds (``names``) closer than ``min_tip_separation_mm`` found the same
        folded tip: ``fold_collision`` "score" keeps the higher-scoring one, "drop" neither (nor one that
        collides with a fold still being acquired); the losers become unreliable ("collision") and lose
        their disparity history."""
        cfg = self.config
        live = [n for n in names if out.get(n) is not None and out[n].reliable and out[n].xyz is not None]
        # "drop" also counts a one-view fold still being acquired (a match below acquire_score, not yet
        # confirmed): the first of the two to be acquired must not keep the tip until the other one is
        cand = [n for n in names if cfg.fold_collision == "drop" and out.get(n) is not None and
                not out[n].reliable and out[n].reason == "score" and out[n].xyz is not None]
        lose = set()
        for i, n in enumerate(live):
            for m in live[i + 1:] + cand:
                a, b = out[n], out[m]
                if float(np.linalg.norm(np.asarray(a.xyz, float) - np.asarray(b.xyz, float))) >= \
                        cfg.min_tip_separation_mm:
                    continue
                if cfg.fold_collision == "drop":
                    lose.update((n, m) if out[m].reliable else (n,))
                else:
                    lose.add(m if float(a.score) >= float(b.score) else n)
        for n in lose:
            out[n] = dataclasses.replace(out[n], reliable=False, reason="collision")
            self._disp.pop(n, None)
            rv = getattr(self, "_rev", None)
            if rv is not None:
                rv._disp.pop(n, None)

    def _rev_forget(self, names) -> None:
        rv = getattr(self, "_rev", None)
        if rv is not None and rv._disp:
            rv._disp.clear()
            rv._cand.clear()

    def _mask(self, half: int, radius: float):
        rr = (self._fold_mask if self._fold_mask > 0 else self.config.mask_radius_factor) * radius
        if rr <= 0 or rr >= half:
            return None
        key = (half, round(rr, 1))
        if key not in self._masks:
            m = np.zeros((2 * half + 1, 2 * half + 1), np.float32)
            cv2.circle(m, (half, half), int(round(rr)), 1.0, -1)
            self._masks[key] = m
        return self._masks[key]

    def _half(self, name, radius, W, H) -> int:
        cfg = self.config
        half = int(math.ceil((cfg.wrist_patch_factor if name == "wrist" else cfg.patch_radius_factor) * radius))
        return max(3, min(half, (min(W, H) - 1) // 4))

    def _noisy_ok(self, score: float, img) -> bool:
        """``refine_noisy_score``: a refinement scoring below ``refine_score`` is taken above
        ``refine_noisy_score`` on a noisy frame (:func:`frame_noise` of the left view above
        ``refine_noisy_sigma`` grey levels, measured once per frame when first asked); never for a
        folded tip's ``fold_refine_score`` nor where the setting is off."""
        cfg = self.config
        if cfg.refine_noisy_score is None or score < cfg.refine_noisy_score or self._rscore != cfg.refine_score:
            return False
        if self._noise_sd is None:
            self._noise_sd = frame_noise(img)
        return self._noise_sd > cfg.refine_noisy_sigma

    def _correlate(self, name, Limg, Rimg, size, uv, uvi, window, tracked, radius):
        """Steps 1-4 of the module docstring for one point: a dict for :meth:`_finish`, or a StereoPoint
        without a match (the state is then left alone)."""
        cfg = self.config
        W, H = size
        # the line's limit for the right tracker's point (max_epipolar_r: wider for a big fingertip)
        elim = cfg.max_epipolar_px if name == "wrist" or not cfg.max_epipolar_r > 0 else \
            max(cfg.max_epipolar_px, cfg.max_epipolar_r * radius)
        # may the correlation decide where the tracker's point fails the line or the gate?
        fb = cfg.fallback == "all" or (cfg.fallback == "wrist" and name == "wrist") or self._fold_fb
        line = self._line(uvi)
        half = self._half(name, radius, W, H)
        # the search region: the Kalman window, else the epipolar segment of plausible depths
        prev = self._disp.get(name)
        zlo, zhi = cfg.min_depth_mm, cfg.max_depth_mm
        if self._ref_depth is not None:
            zlo = max(zlo, self._ref_depth - cfg.hand_front_mm)
            zhi = min(zhi, self._ref_depth + cfg.hand_back_mm)
        if self._zcap is not None and window is None:
            zhi = max(zlo + 1.0, min(zhi, self._zcap))
        pi, t = self._inf_point(uvi, line)
        if prev is not None:
            dlo, dhi = prev - cfg.max_disparity_jump_px, prev + cfg.max_disparity_jump_px
        else:
            d_a, d_b = self._disparity_at(uvi, line, zlo, pi, t), self._disparity_at(uvi, line, zhi, pi, t)
            dlo, dhi = min(d_a, d_b) - 1.0, max(d_a, d_b) + 1.0
        if window is not None:
            x0, y0, x1, y1 = (int(v) for v in window)
            if tracked is not None:
                # the window is the Kalman prediction's; the tracker may have placed its point outside
                # it (a tip found folded over the palm, ~4.5 radii below its knuckle): the region
                # always holds the tracker's point and the epipolar band around it
                m = elim + 2
                x0, y0 = min(x0, int(math.floor(tracked[0] - m))), min(y0, int(math.floor(tracked[1] - m)))
                x1, y1 = max(x1, int(math.ceil(tracked[0] + m + 1))), max(y1, int(math.ceil(tracked[1] + m + 1)))
            if self._refine_now and name != "wrist" and tracked is not None:
                # only the stretch of the line near the right tracker's point: its refinement
                m = cfg.refine_px + cfg.band_px + 2
                x0, y0 = int(math.floor(tracked[0] - m)), int(math.floor(tracked[1] - m))
                x1, y1 = int(math.ceil(tracked[0] + m + 1)), int(math.ceil(tracked[1] + m + 1))
        else:
            seg = self._ray_pixels(uvi, zlo, zhi)
            if seg is None:
                return StereoPoint(None, None, False, None, 0.0, reason="no_region")
            x0, y0 = int(math.floor(seg[0] - cfg.band_px - 1)), int(math.floor(seg[1] - cfg.band_px - 1))
            x1, y1 = int(math.ceil(seg[2] + cfg.band_px + 2)), int(math.ceil(seg[3] + cfg.band_px + 2))
        x0, y0, x1, y1 = max(0, x0), max(0, y0), min(W, x1), min(H, y1)
        if x1 - x0 < 1 or y1 - y0 < 1:
            return StereoPoint(None, None, False, None, 0.0, reason="no_region")
        if self._dist_right:
            A, B, C = self._line_distorted(line, ((x0 + x1) / 2.0, (y0 + y1) / 2.0))
        else:
            A, B, C = line
        # the template centres that can pass: the window, within band_px of the line and inside the
        # disparity gate (a convex polygon per side of the point at infinity); their bounding box
        box = self._gate_box((x0, y0, x1 - 1, y1 - 1), (A, B, C), pi, t, dlo, dhi)
        refine = self._refine_now and tracked is not None and name != "wrist" and window is not None
        short = None  # the tracker's point judged alone (what a refinement that cannot run falls back to)
        if tracked is not None and cfg.correlate != "always" and cfg.use_tracker_point and \
                not cfg.require_agreement:
            ti = self._undist("right", [tracked])[0] if self._dist_right else tracked
            epi = float(abs(line[0] * ti[0] + line[1] * ti[1] + line[2]))
            d_t = _disp(ti, pi, t)
            ok = epi <= elim and d_t is not None and dlo <= d_t <= dhi
            why = "" if ok else ("epipolar" if not epi <= elim else "disparity")
            short = {"name": name, "uv": uv, "m": (float(tracked[0]), float(tracked[1])), "reliable": ok,
                     "epi": epi, "score": 0.0, "disp": d_t, "why": why}
            if not refine and (ok or (cfg.correlate == "missing" and not fb)):
                return short  # what "always" concludes whatever the correlation finds
            if refine and ((not ok and not self._fold_fb) or box is None):
                return short  # only a tracker point that passes is refined (none is rescued: see refine)
            if name == "wrist" and not ok and why == "epipolar" and d_t is not None and fb and \
                    not self._refine_now and self._ref_depth is not None and \
                    epi <= cfg.wrist_line_r * radius and not self._dist_right:
                # where a pixel of disparity is worth little depth (see refine_mm_per_px) the tracker's
                # wrist moved onto the line (the foot of its perpendicular: the same disparity) is
                # close enough, without the correlation of the wrist's large patch
                fu, fv = ti[0] - line[0] * (line[0] * ti[0] + line[1] * ti[1] + line[2]), \
                    ti[1] - line[1] * (line[0] * ti[0] + line[1] * ti[1] + line[2])
                return dict(short, m=(float(fu), float(fv)), reliable=True, why="")
            if name == "wrist" and not ok and why == "epipolar" and d_t is not None:
                # the two trackers place the wrist at different heights of the forearm, at about the
                # same disparity: the search is the line's stretch near the tracker's disparity
                half = max(3, min(half, int(math.ceil(cfg.wrist_fallback_factor * radius))))
                dlo, dhi = max(dlo, d_t - cfg.refine_px - 2.0), min(dhi, d_t + cfg.refine_px + 2.0)
                box = self._gate_box((x0, y0, x1 - 1, y1 - 1), (A, B, C), pi, t, dlo, dhi) if dlo <= dhi else None
        if box is None:
            return StereoPoint(None, None, False, None, 0.0, reason="line_misses")  # the line misses the window
        bx0, by0, bx1, by1 = box
        # one more response around it, for the sub-pixel parabola
        ex0, ey0, ex1, ey1 = max(x0, bx0 - 1), max(y0, by0 - 1), min(x1 - 1, bx1 + 1), min(y1 - 1, by1 + 1)
        tpl = _template(Limg, uv, half, cfg.feature)
        tpl_std = float(cv2.meanStdDev(tpl)[1][0, 0])
        if tpl_std < 1e-3:
            if short is not None and refine:
                return short
            return StereoPoint(None, None, False, None, 0.0, reason="flat")  # a flat patch matches everywhere
        region = _region(Rimg, ex0 - half, ey0 - half, ex1 + half + 1, ey1 + half + 1, cfg.feature)
        mask = self._mask(half, radius) if name != "wrist" else None
        res = cv2.matchTemplate(region, tpl, cv2.TM_CCOEFF_NORMED, mask=mask) if mask is not None else \
            cv2.matchTemplate(region, tpl, cv2.TM_CCOEFF_NORMED)
        if not np.isfinite(res).all():
            res = np.nan_to_num(res, nan=-1.0, posinf=-1.0, neginf=-1.0)
        xs = np.arange(bx0, bx1 + 1)[None, :]
        ys = np.arange(by0, by1 + 1)[:, None]
        ok = np.abs(A * xs + B * ys + C) <= cfg.band_px
        if pi is not None:
            dm = np.abs((xs - pi[0]) * t[0] + (ys - pi[1]) * t[1])
            ok &= (dm >= dlo) & (dm <= dhi)
        k = 2 * half + 1
        min_std = 0.01 * tpl_std
        for attempt in (0, 1):
            sub = res[by0 - ey0:by1 - ey0 + 1, bx0 - ex0:bx1 - ex0 + 1]
            masked = np.where(ok, sub, -2.0)
            best = int(np.argmax(masked))
            i, j = divmod(best, masked.shape[1])
            score = float(masked[i, j])
            if score <= -2.0 or attempt:
                break
            # a window without texture (a flat background) has no meaningful correlation: OpenCV's value
            # there is rounding noise of the transform over the whole region (it may correlate by DFT),
            # which can reach 1 and differs from run to run; such windows score -1
            wi, wj = by0 - ey0 + i, bx0 - ex0 + j
            if float(cv2.meanStdDev(region[wi:wi + k, wj:wj + k])[1][0, 0]) >= min_std:
                break
            res[_flat_windows(region, k, min_std)] = -1.0
        if score <= -2.0:
            if short is not None and refine:
                return short
            return StereoPoint(None, None, False, None, 0.0, reason="line_misses")  # the line misses the window
        X, Y = bx0 + j, by0 + i  # the best template centre, px
        i, j = Y - ey0, X - ex0  # in res
        du = _parabola(res[i, j - 1], res[i, j], res[i, j + 1]) if x0 < X < x1 - 1 else 0.0
        dv = _parabola(res[i - 1, j], res[i, j], res[i + 1, j]) if y0 < Y < y1 - 1 else 0.0
        mx, my = X + du, Y + dv
        e = A * mx + B * my + C
        raw_epi = abs(e)
        if cfg.snap_to_line:
            mx, my = mx - e * A, my - e * B
        if self._dist_right:
            q = self._undist("right", [(float(mx), float(my))] + ([tracked] if tracked is not None else []))
            mi, ti = q[0], (None if tracked is None else q[1])
        else:
            mi, ti = (mx, my), tracked
        disp = _disp(mi, pi, t)
        if prev is not None:
            reliable = score >= cfg.min_score
        else:
            # (re)acquisition: a high score, or a decent one at a steady disparity
            c = self._cand.get(name)
            n = c[1] + 1 if (c is not None and disp is not None and abs(disp - c[0]) <= 3.0
                             and score >= cfg.min_score) else 1
            if disp is not None and score >= cfg.min_score:
                self._cand[name] = (disp, n)
            else:
                self._cand.pop(name, None)
            reliable = score >= max(cfg.min_score, cfg.acquire_score) or (
                score >= cfg.min_score and n >= cfg.confirm_frames)
        why = "" if reliable else "score"
        epi = float(raw_epi)
        m = (float(mx), float(my))
        if tracked is not None:
            # the right view's own tracker: its point must lie on the epipolar line, at a disparity
            # continuous with the previous frame's (inside the hand's range without one)
            epi = float(abs(line[0] * ti[0] + line[1] * ti[1] + line[2]))
            d_t = _disp(ti, pi, t)
            agree = math.hypot(tracked[0] - m[0], tracked[1] - m[1]) <= cfg.max_agree_px
            corr_reliable, corr_why = reliable, why
            reliable = (epi <= elim and d_t is not None and dlo <= d_t <= dhi
                        and (agree or not cfg.require_agreement))
            why = "" if reliable else ("epipolar" if not epi <= elim else
                                       "disparity" if not (d_t is not None and dlo <= d_t <= dhi) else "agree")
            if refine and reliable and (score >= self._rscore or self._noisy_ok(score, Limg)) and \
                    math.hypot(tracked[0] - m[0], tracked[1] - m[1]) <= cfg.refine_px:
                # the correlation's match beside the tracker's point: on the line, sub-pixel
                reliable, why, epi = True, "", float(raw_epi)
            elif not reliable and fb and why != "agree":
                # the tracker's point failed the line or the gate: the correlation's match decides
                reliable, why, epi = corr_reliable, corr_why, float(raw_epi)
                if self._fold_fb and reliable and score < self._rscore:
                    reliable, why = False, "score"  # (a folded tip's rescue: fold_refine_score)
            elif reliable and cfg.use_tracker_point:
                # the trackers localise the tip's disc centre in both views; the correlation of a
                # patch is pulled by the finger's body, which a wide baseline sees differently
                m, disp = (float(tracked[0]), float(tracked[1])), d_t
        elif prev is not None and disp is not None and abs(disp - prev) > cfg.max_disparity_jump_px:
            reliable, why = False, "disparity"
        return {"name": name, "uv": uv, "m": m, "reliable": bool(reliable), "epi": epi, "score": score,
                "disp": disp, "why": why}

    def _finish(self, pend: list) -> list:
        """Step 5 for matched points (one triangulation), and their disparity history."""
        if not pend:
            return []
        cfg = self.config
        X = self._triangulate([c["uv"] for c in pend], [c["m"] for c in pend])
        out = []
        for c, x in zip(pend, X):
            name, reliable, why = c["name"], c["reliable"], c.get("why", "")
            xyz = x if np.all(np.isfinite(x)) and x[2] > 0 else None
            if xyz is None:
                reliable, why = False, why or "triangulation"
            if reliable:
                self._disp[name] = c["disp"]
                self._bad[name] = 0
            else:
                self._bad[name] = self._bad.get(name, 0) + 1
                if self._bad[name] >= cfg.reset_after:
                    self._disp.pop(name, None)
            out.append(StereoPoint(c["m"], xyz, bool(reliable), c["epi"], c["score"], c["disp"],
                                   "" if reliable else why))
        return out


def _disp(uv_right_ideal, pi, t):
    """Distance along the epipolar line (direction ``t``) from the image ``pi`` of the ray's point at
    infinity, px; None without it."""
    if pi is None:
        return None
    return float(abs((uv_right_ideal[0] - pi[0]) * t[0] + (uv_right_ideal[1] - pi[1]) * t[1]))


def _clip(poly, planes):
    """Sutherland-Hodgman: the convex polygon ``poly`` [(x, y)] clipped by a*x + b*y + c <= 1e-6 per plane."""
    for a, b, c in planes:
        c = c - 1e-6
        out = []
        n = len(poly)
        for k in range(n):
            p, q = poly[k], poly[(k + 1) % n]
            fp, fq = a * p[0] + b * p[1] + c, a * q[0] + b * q[1] + c
            if fp <= 0:
                out.append(p)
            if (fp < 0 < fq) or (fq < 0 < fp):
                s = fp / (fp - fq)
                out.append((p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1])))
        poly = out
        if not poly:
            break
    return poly


def _flat_windows(region, k, min_std):
    """(H - k + 1, W - k + 1) bool: the k x k windows of ``region`` whose standard deviation is below ``min_std``."""
    s1, s2 = cv2.integral2(region, sdepth=cv2.CV_64F)
    n = float(k * k)
    a = s1[k:, k:] - s1[:-k, k:] - s1[k:, :-k] + s1[:-k, :-k]
    b = s2[k:, k:] - s2[:-k, k:] - s2[k:, :-k] + s2[:-k, :-k]
    return b * n - a * a < (min_std * n) ** 2


def _parabola(a, b, c):
    """Vertex offset (-0.5..0.5) of the parabola through (-1, a), (0, b), (1, c)."""
    den = a - 2.0 * b + c
    if den >= 0:
        return 0.0
    return float(min(0.5, max(-0.5, 0.5 * (a - c) / den)))


# pixels around a region that its features depend on: the Gaussian (sigma 1 on float32: 9 taps) and Sobel (3)
_MARGIN = {"grey": 0, "gradient": 6}


def _crop_features(img, xa, ya, xb, yb, kind):
    """Features of ``img`` (H, W[, 3]) in columns [xa, xb), rows [ya, yb) plus the filters' margin, clipped
    to the image (at least one pixel): (crop float32, its x0, its y0). Inside [xa, xb) x [ya, yb) they equal
    the features of the whole image (the filters' border rule applies at the image's own edges)."""
    H, W = img.shape[:2]
    mg = _MARGIN[kind]
    cx0 = min(max(0, xa - mg), W - 1)
    cy0 = min(max(0, ya - mg), H - 1)
    cx1 = max(min(W, xb + mg), cx0 + 1)
    cy1 = max(min(H, yb + mg), cy0 + 1)
    return _features(_grey(img[cy0:cy1, cx0:cx1]), kind), cx0, cy0


def _template(img, uv, half, kind):
    """The (2 half + 1)^2 float32 feature patch centred at ``uv`` (sub-pixel, ``cv2.getRectSubPix``)."""
    # getRectSubPix works in float32: shift the centre after rounding it, as the whole image would see it
    u, v = float(np.float32(uv[0])), float(np.float32(uv[1]))
    u, v = min(max(u, -1e6), 1e6), min(max(v, -1e6), 1e6)
    iu, iv = int(math.floor(u)), int(math.floor(v))
    f, cx0, cy0 = _crop_features(img, iu - half - 1, iv - half - 1, iu + half + 3, iv + half + 3, kind)
    return cv2.getRectSubPix(f, (2 * half + 1, 2 * half + 1), (u - cx0, v - cy0))


def _region(img, xa, ya, xb, yb, kind):
    """Features of ``img`` in columns [xa, xb), rows [ya, yb); outside the image the border is replicated."""
    H, W = img.shape[:2]
    f, cx0, cy0 = _crop_features(img, xa, ya, xb, yb, kind)
    ia, ja = max(0, xa), max(0, ya)
    ib, jb = min(W, xb), min(H, yb)
    inner = f[ja - cy0:jb - cy0, ia - cx0:ib - cx0]
    top, bottom, left, right = ja - ya, yb - jb, ia - xa, xb - ib
    # a contiguous copy: copyMakeBorder on a strided view read pixels outside it (run-to-run different)
    inner = np.ascontiguousarray(inner)
    if top or bottom or left or right:
        inner = cv2.copyMakeBorder(inner, top, bottom, left, right, cv2.BORDER_REPLICATE | cv2.BORDER_ISOLATED)
    return inner


def _features(img: np.ndarray, kind: str) -> np.ndarray:
    """The image that is correlated: float32 grey, or its gradient magnitude (Sobel after a light blur)."""
    f = img.astype(np.float32)
    if kind == "grey":
        return f
    f = cv2.GaussianBlur(f, (0, 0), 1.0)
    gx = cv2.Sobel(f, cv2.CV_32F, 1, 0, ksize=3)
    gy = cv2.Sobel(f, cv2.CV_32F, 0, 1, ksize=3)
    return cv2.magnitude(gx, gy)


def _grey(img):
    img = np.asarray(img)
    if img.ndim == 3:
        return cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    return img
