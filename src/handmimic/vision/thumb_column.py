"""The thumb's cap candidates kept off the long fingers' own columns (session 14, thumb2d helper;
``TrackerConfig.thumb_follow_column_r``, 0 = off; ``refined``, dark background, in
:func:`handmimic.vision.thumb.follow`).

While a long finger folds (palm toward the cameras), the part of it seen above its tip is its own
body: the middle and proximal phalanges end, seen end-on, in a rounded knuckle whose shaded outline
is a half-ring as good as the thumb's cap (0.47-0.57 against the true cap's 0.45-0.52). The thumb's
track search (:func:`handmimic.vision.thumb.follow`) keeps only candidates farther than a tip radius
from another finger's predicted tip; a knuckle 2-5 tip radii above that tip, or the folded tip's own
lower rim, passes, and in TM s5 (left), TM s16 (right), TM s6 (right) and TIM s47 (left) the
thumb's winning track ends on the folded middle's knuckle or tip 15-40 px from the true cap, which
was found in the same frames 1-3 px from the truth.

:func:`on_column` says whether an image point lies on such a column: within
``thumb_follow_column_r`` tip radii across the line through a long finger's (index, middle, ring; not
lost) predicted tip along its open direction turned with the hand, from
``thumb_follow_column_down`` radii below the tip to ``thumb_follow_column_up`` radii above it. For an
extended finger the part above its tip is background (no cap lies there); below the tip only the cap's
own rim is covered.

``thumb_follow_keep`` (the same session, in :func:`~handmimic.vision.thumb.follow`): last frame's
winning track, extended by a candidate, stays the winner unless another track is cheaper by more than
the key. Both off: the measured numbers are in the keys' comment in
:class:`~handmimic.vision.config.TrackerConfig` (tuning +10 -11 together).

The thumb failures of the tuning seeds, per view and frame (the follow search's tracks and candidates
against truth.jsonl): (1) the true cap found 1-3 px from the truth, but no track near it, the winner on a
folded finger's knuckle or tip (TM s5 left, TIM s47 left, TIM s55 left: a new track would be needed,
``thumb_follow_birth``); (2) a track on the true cap that loses at rest to a still mark scoring a little
more (TM s16 right, TIM s6 left: ``thumb_follow_keep``); (3) the thumb's track on a folding finger's
tip while that finger's own filter is lost or left on its knuckle (TM s6 right with the middle lost in
frames 36-41, TIM s6 right on the index, TIM s55 left): no column test reaches it; (4) a wrong right
view re-found as a pair moving the left view off its right point (TM s6: thumb_refind_stereo at frame 45).
"""
from __future__ import annotations

import numpy as np

__all__ = ["on_column", "keep_off_columns"]

_LONG = ("index", "middle", "ring")


def on_column(tr, uv, preds: dict) -> bool:
    """Does image point ``uv`` (px) lie on a long finger's column (module docstring)? ``tr``: the
    :class:`~handmimic.vision.tracker.FingertipTracker`; ``preds``: each point's prediction px."""
    from handmimic.vision.tracker import _rot

    cfg, hand = tr.cfg, tr.hand
    r = hand.radius
    p = np.asarray(uv, float)
    for k in _LONG:
        if tr.finger_lost.get(k) or k not in preds:
            continue
        u = _rot(hand.directions[k], tr._turn_est)
        d = p - np.asarray(preds[k], float)
        along = float(d @ u)
        if not (-cfg.thumb_follow_column_down * r <= along <= cfg.thumb_follow_column_up * r):
            continue
        if abs(float(d[0] * u[1] - d[1] * u[0])) < cfg.thumb_follow_column_r * r:
            return True
    return False


def keep_off_columns(tr, cands: list, preds: dict) -> list:
    """``cands`` without those on a long finger's column (``thumb_follow_column_r`` > 0)."""
    if tr.cfg.thumb_follow_column_r <= 0:
        return cands
    return [c for c in cands if not on_column(tr, c.uv, preds)]
