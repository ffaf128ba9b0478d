"""A long finger found folded in ONE view only, solved like a both-views fold
(``PipelineConfig.fold_one_view``, "drop" by default; None: off, the earlier behaviour).

Why (session 8, fist2, CH/TIMR seeds 0-19 on d767f0a): an oracle with the truth's 2-D points for
the folded index/middle/ring passes 16 of the 24 failing CH/TIMR sequences (the true palm rotation
alone: 2). In the fist a finger is often found folded by one tracker while the other view's
tracker stays on the knuckle (its point 30-80 px off, toward the knuckle: CH s5/s15 index, CH s8
middle, CH s11 ring, TIMR s15 index at the last frame). The stereo matcher already treats that
view's point as wrong (the folded view's point is correlated into the other view,
``vision/stereo.py``), but the IK then solves such a finger either by eq. 7 on that triangulated
point (no fold prior: the fold prior's two-ray solve, ``IKConfig.fold_stereo_mm_per_rad``, is
given only the fingers BOTH trackers hold folded) or, where the match failed, on the rays of BOTH
trackers' points (``HandSolver._solve_fold``), the knuckle view's ray included and sometimes
chosen (CH s11 ring: the right ray, 79 px off).

What, for a finger in the either-view fold set but folded in one tracker only:
  "rays": with a reliable stereo point, the IK gets the two camera rays through that point (its
    projections into both views: the folded view's tracker point and the matcher's correlated
    point in the other view), so the finger goes through ``HandSolver._solve_fold_stereo`` (the
    two rays plus the fold prior) as a both-views fold does;
  "drop": without a stereo point, the other view's (unfolded) tracker point is left out of the
    rays the IK gets (the finger on the folded view's ray, its depth from the fold prior);
  "both": both.

Measured (session 8, fist2, ``evaluate_sequence`` on the rendered sequences, d767f0a + this key
against the same tree without it; seeds 0-19 against that tree's failing list):
  "drop": CH + TIMR seeds 0-19 16 -> 17 of 40 (won TIMR s4: its index, folded in the right view
    only, was solved on the LEFT tracker's ray, 21 px off; now on the right one's, 7 px off; no
    sequence lost; CH s11 ring 22.6 -> 16.8 mm, the thumb passes); IMR TIM TIR TMR (the 74 rendered
    seeds 0-19) 37 -> 37 and TI IM (30) 24 -> 24, every verdict and reason the same; held-out CH +
    TIMR seeds 20-25 2 -> 2 of 12, every verdict and reason the same;
    off-default (noise 8, --vary-look, distortion, principal offset) CH + TIMR seeds 0-2 0 -> 0 of
    6 (CH s2 middle 20.6 -> 18.3 mm).
  "both": CH + TIMR seeds 0-19 16 -> 18 of 40 (won CH s5, TIMR s4; CH s4 index 52 -> below 15 mm,
    still failing on the ring); held-out 2 -> 1 of 12 (lost CH s25: its middle and ring folded in
    the left view only, their correlated stereo points right, eq. 7 passes them; the fold prior's
    two-ray solve pulls the ring 6.8 mm off its rays, 17.4 mm off the truth); off-default 0 -> 0.
  So "rays" imposes the fist's folded posture (0.85 of the limits) on a finger one view calls
  folded, and the stereo point, when the correlation found one, is often the better evidence.

Session 12 (fist helper), "both" against "drop" re-measured on 5e2447b (fold_tip_inset_fist and the
index's fold-prior gains on since session 8; ``evaluate_sequence`` on /tmp/pool against the start tree's
verdicts): CH + TIMR seeds 0-19 and 40-59 52 -> 54 of 80 (won CH s4 s5 s15 s58: a finger folded in one
view only, both points ~6 px toward the knuckle, its stereo tip 10-14 mm in front of the truth; lost
CH s49, middle 15.3 mm, and TIMR s0, index MCP 15.6 deg, both near the limit); held-out CH + TIMR 20-39
23 -> 25 of 40 (won CH s30, TIMR s39, lost none; CH s25, lost in session 8, passes); off-default CH +
TIMR 0-2 1 -> 1 of 6. Not measured on the two-finger folds it also reaches (IMR TMR TIR TIM IM IR MR TI
TM TR): "drop" stays the default.
"""

from __future__ import annotations

import numpy as np

MODES = ("rays", "drop", "both")


def apply(pipe, mode: str, fold: set, xyz: dict, uv_only: dict, rays_max: int | None = None) -> set:
    """Edit ``uv_only`` (finger -> {view: (u, v) px}) in place for the one-view folds of ``fold``
    (the either-view fold set) per ``mode`` (see the module). ``xyz``: finger -> stereo point (mm,
    left camera frame) of the reliable matches. ``rays_max`` (``PipelineConfig.fold_one_view_rays_max``):
    the "rays" treatment also applies, whatever ``mode``, while at most this many long fingers are in
    ``fold`` (None: ``mode`` alone decides). Returns the fingers given the two rays of their stereo point."""
    fl = getattr(pipe.left_tracker, "folded", None) or {}
    fr = getattr(pipe.right_tracker, "folded", None) or {}
    given = set()
    if rays_max is not None and mode == "drop" and len(fold & {"index", "middle", "ring"}) <= rays_max:
        mode = "both"
    for p in ("index", "middle", "ring"):
        if p not in fold or bool(fl.get(p)) == bool(fr.get(p)):
            continue
        view = "left" if fl.get(p) else "right"
        if p in xyz and p not in uv_only and mode in ("rays", "both"):
            X = np.asarray(xyz[p], float).reshape(1, 3)
            if not np.all(np.isfinite(X)):
                continue
            uv = {}
            for v in ("left", "right"):
                q = pipe.rig.project(X, v)[0]
                if np.all(np.isfinite(q)):
                    uv[v] = (float(q[0]), float(q[1]))
            if len(uv) == 2:
                uv_only[p] = uv
                given.add(p)
        elif p not in xyz and p in uv_only and mode in ("drop", "both"):
            views = uv_only[p]
            if view in views and len(views) == 2:
                uv_only[p] = {view: views[view]}
    return given
