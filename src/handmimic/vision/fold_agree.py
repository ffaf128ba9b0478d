"""A one-view fold confirmed by the other view's (beyond the paper; session 15, offdef helper).

A tracker takes a folding finger's dark rounded end for its folded tip only once its fold search has
found it ``fold_confirm`` frames in a row within ``fold_still_r`` tip radii of one place relative to
the tracked point (:meth:`FingertipTracker._fold_candidate`: the fold is over when the end stops
moving with the knuckle). Under the off-default renders' strong side light (vary-look, light_dir x
+-0.46..0.49) and noise 8 the shaded end found in one view jitters by 0.5-1.5 radii from frame to
frame and the knuckle point it is measured against wanders with it, so that view never confirms the
fold while the other view does (pool_off2 IMR s6: the left view folds the middle at frame 36, the
right view's search finds the true end 1-5 px off on 20 of the next 25 frames but reaches two frames
in a row twice and three never; its unfolded filter stays on the knuckle and the middle ends 50 mm
off). This is session 14's "class A" of the off-default failures.

The other view is a second witness the temporal test does not use: a fold confirmed in view A and a
fold end found (not yet confirmed) in view B on this frame are one folded tip when B's end lies within
``fold_agree_r`` tip radii of the epipolar line of A's folded point and the pair triangulates inside
the hand's depth band around the matcher's reference depth (:func:`fold_cross._in_band`). Then B takes
that end as folded now (:func:`fold_id._fold_at`, as its own step 5 does for a confirmed fold).
The end passed every test of B's own fold search (its band below the knuckle, direction, the body
above it, above the palm centre, not a mark of the open hand's palm); only the stillness over frames
is replaced by the agreement across views. A's fold is not trusted within ``fold_id._LOST_FRAMES``
frames of the finger being lost in A (the lost finger's search takes any dark end on its axis line,
fold_id's rule), and B's end is not taken where another of B's tracked tips lies within one tip
radius of it (that end is another finger's).

:func:`apply` runs in the Pipeline after :mod:`fold_id`, before stereo (``refined``, dark background,
both views tracking, ``fold_agree_r`` > 0). The tracker records each unconfirmed end in
``_fold_pending`` (only with the key on); ``fold_agree_after`` (3): A must have held the fold that many
frames (a view finding the end on the same frames confirms it itself).

Measured (``fold_agree_r`` 0.6 against ad8eab6's verdicts): pool_off2 (off-default tuning, seeds 3-9) 89 -> 91
of 119 (won TIMR s5 s7, TM s6, TMR s9; lost TIMR s6, TM s8), pool_off (held-out, seeds 0-2) 37 -> 38 of 51
(won IM s0); the dark renders, seeds 0-19 of the 12 fold movements and I M R, 262 -> 262 of 300 (won TIM s5,
lost TI s19); seeds 40-59 of CH TIMR TIM TMR TIR 67 -> 62 of 100 (won TIM s49, lost CH s50 s55, TIMR s50 s55
s57, TMR s48: in the fist the folded tips lie side by side along the epipolar lines, so an end on A's line is
often a neighbour's; not examined frame by frame); held-out seeds 20-39 of the 12 fold movements and I M R
249 -> 250 of 300 (won CH s37, TIMR s39, TMR s26, lost MR s27, TIR s34). It acted on 90 of the 300 tuning and
91 of the 300 held-out dark sequences, 45 of 119 on pool_off2, never on OH or T. Both off2 losses are lucky passes
lost: the base left the other view's point 40 px off and solved the tip on the good view's ray (the one-view
fold path); with the fold taken there the lagging view's folded point is 3-14 px off (TIMR s6's right ring end
found 7 px above its cap, epipolar distance 4.65 px of the 4.8 px tolerance; TM s8: the left point itself
6.6 px off) and the two-ray solve ends 15-19 mm off. TI s19 (dark): the left index was found folded mid-curl
(16-23 px above its tip, its settle search still to move it down); the right view took an end on that wrong
point's line and :mod:`fold_cross` then held the wrong pair (base: the right view confirmed the true tip
itself 8 frames later and the left settled onto it). A test of A's point at rest over the last frames
(tried: 0.5 radii over 3 frames) does not catch it (the point was at rest while the finger still curled) and
lost TIMR s7. 0.4 radii: off2 the same losses, TIMR s5 lost. Left off: it loses tuning cases.
"""

from __future__ import annotations

import math

import numpy as np

from handmimic.vision import fold_cross, fold_id


def active(left_tr, right_tr) -> bool:
    """Is the check on (``fold_agree_r`` > 0, ``refined`` with the fold search, dark background)?"""
    cfg = left_tr.cfg
    return (right_tr is not None and cfg.fold_agree_r > 0 and cfg.fold_on
            and getattr(left_tr, "bg", None) is not None and left_tr.bg.kind == "dark")


def apply(left_tr, right_tr, left_res, right_res, rig, z_ref) -> list[str]:
    """Confirm a one-view fold's pending end in the other view (module docstring). Returns what was
    done, ``"view:X folded"``."""
    out: list[str] = []
    if z_ref is None or left_res is None or right_res is None or left_res.state != "tracking" \
            or right_res.state != "tracking":
        return out
    trs, ress, views = (left_tr, right_tr), (left_res, right_res), ("left", "right")
    r = 0.5 * (left_tr.hand.radius + right_tr.hand.radius)
    tol = left_tr.cfg.fold_agree_r * r
    for x, a, b in fold_id.one_view_folds(trs):  # (A's fold not found by the lost finger's search)
        pend = getattr(trs[b], "_fold_pending", {}).get(x)
        if pend is None or pend[0] != trs[b].frame:
            continue  # B's fold search found no end of X on this frame
        since = trs[a]._folded_at.get(x)
        if since is None or trs[a].frame - since < trs[a].cfg.fold_agree_after:
            continue  # A's fold too new: B, finding the end on the same frames, confirms it itself
        pa = (ress[a].points or {}).get(x)
        if pa is None:
            continue
        pa = np.asarray(pa, float)
        pb = np.asarray(pend[1].uv, float)
        pl, pr = (pa, pb) if a == 0 else (pb, pa)
        if fold_cross._epi(rig, pl, pr) > tol or not fold_cross._in_band(rig, pl, pr, z_ref):
            continue  # B's end is not A's folded tip
        pts = ress[b].points or {}
        if any(k != x and pts.get(k) is not None and not trs[b].finger_lost.get(k)
               and math.hypot(*(np.asarray(pts[k], float) - pb)) < trs[b].hand.radius
               for k in ("thumb", "index", "middle", "ring")):
            continue  # another finger's tip there in B
        fold_id._fold_at(trs[b], ress[b], x, pb)
        trs[b].dirs[x] = np.asarray(pend[1].direction, float).copy()
        out.append(f"{views[b]}:{x} folded")
    return out
