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
