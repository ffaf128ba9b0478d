"""Held fingers re-labelled by their strips' bases (``refined``, colour wall; beyond the paper).

:mod:`handmimic.vision.strip_identity` traces each finger's strip of skin from its tip down to
the palm; the base's angle seen from the palm centre (turned back by the hand's turn) names the
finger: it keeps its place on the palm while the tip folds, leans or crosses. Session 6 used the
bases to REFUSE a lost finger's candidates, which kept fingers lost longer and lost over the 8
variants of the real video. Here the bases RE-LABEL the fingers the tracker holds instead (no
candidate is refused, no finger is kept lost): each frame, for the held, unfolded long fingers
(index..little) whose tips lie beyond a palm radius and whose strips reach the palm,

* ``wall_strip_relabel_lost``: a held finger whose base is nearer a LOST neighbour's open-hand
  base than its own (by ``wall_strip_relabel_deg``) hands its filter to that neighbour (the
  neighbour is held there, the finger itself lost and looked for afresh: the real video's frames
  107-128, the "middle" filter on the ring's tip while the middle folds and the ring is lost);
* ``wall_strip_relabel_swap``: two held neighbours whose bases fit each other's open-hand bases
  better than their own (the sum of the two angle misses smaller by ``wall_strip_relabel_deg``)
  swap filters (355-380: the "middle" filter's base left of the "index" filter's);
* ``wall_strip_relabel_same``: two held fingers whose bases lie within ``wall_strip_same_deg``
  of each other (one strip, two filters) and whose tips lie within 1.5 tip radii: the one whose
  open-hand base is farther loses its filter (159-173: the ring's filter on the little's tip).

A relabel acts only after it is seen ``wall_strip_relabel_frames`` frames in a row.
The thumb's base is not used (its strip runs across the palm in a pinch and meets it anywhere).
"""

from __future__ import annotations

import math

import numpy as np

from handmimic.vision import strip_identity as si
from handmimic.vision.handinit import FIVE

LONG = ("index", "middle", "ring", "little")


def active(trk, merge: bool = False) -> bool:
    """On (``refined`` on a colour wall segmented by saturation, and ``wall_strip_relabel``, or
    with ``merge`` also ``wall_strip_merge``)?"""
    return (trk.cfg.wall_strip_relabel or (merge and trk.cfg.wall_strip_merge)) and trk._sat_wall


def _move(trk, a: str, b: str) -> None:
    """Finger ``b`` takes finger ``a``'s filter state; ``a`` is lost."""
    fa, fb = trk.filters[a].kf, trk.filters[b].kf
    fb.statePost = fa.statePost.copy()
    fb.errorCovPost = fa.errorCovPost.copy()
    fb.measurementNoiseCov = fa.measurementNoiseCov.copy()
    trk.missed[b] = trk.missed[a]
    trk._off_hand[b] = trk._off_hand[a]
    trk.dirs[b] = trk.dirs[a].copy()
    trk.spin[b] = trk.spin[a]
    trk.finger_lost[b] = False
    trk.folded[b] = False
    trk.finger_lost[a] = True
    trk.folded[a] = False


def _swap(trk, a: str, b: str) -> None:
    """Fingers ``a`` and ``b`` exchange their filter states."""
    fa, fb = trk.filters[a].kf, trk.filters[b].kf
    for attr in ("statePost", "errorCovPost", "measurementNoiseCov"):
        va, vb = getattr(fa, attr).copy(), getattr(fb, attr).copy()
        setattr(fa, attr, vb)
        setattr(fb, attr, va)
    for d in (trk.missed, trk._off_hand, trk.spin, trk.dirs):
        d[a], d[b] = d[b], d[a]


def _reach(trk, uv: np.ndarray, name: str, palm: np.ndarray) -> float:
    """The tip ``uv``'s distance from the palm centre over finger ``name``'s in the open hand."""
    hand = trk.hand
    return float(np.hypot(*(uv - palm))) / max(float(np.hypot(*(hand.tips[name] - hand.palm_centre))), 1e-6)


def apply(trk, image, palm: np.ndarray) -> bool:
    """Re-label the held long fingers by their strips' bases (module docstring), in place on
    the tracker; True where a filter changed hands (the caller re-reads the positions)."""
    cfg = trk.cfg
    ref = getattr(trk, "_strip_ref", None)
    seen = getattr(trk, "_relabel_seen", None)
    if seen is None:
        seen = trk._relabel_seen = {}
    if not ref or any(ref.get(k) is None for k in LONG):
        seen.clear()
        return False
    near = si.NEAR * trk.hand.palm_radius
    held = [k for k in LONG if not trk.finger_lost[k] and not trk.folded.get(k, False)
            and float(np.hypot(*(trk.filters[k].position - palm))) > near]
    if not held:
        seen.clear()
        return False
    m, (x0, y0) = si._mask(trk, image, palm)
    if m is None:
        seen.clear()
        return False
    off = np.array([x0, y0], float)
    ang = {}
    for k in held:
        a = si.base_angle(trk, m, off, trk.filters[k].position, palm)
        if a != "none":
            ang[k] = a
    miss = lambda a, k: abs(si._wrap(a - ref[k]))  # noqa: E731
    M = cfg.wall_strip_relabel_deg
    want = []  # (kind, a, b)
    if cfg.wall_strip_relabel_same and cfg.wall_strip_same_deg > 0:
        ks = list(ang)
        for i, a in enumerate(ks):
            for b in ks[i + 1:]:
                if (abs(si._wrap(ang[a] - ang[b])) < cfg.wall_strip_same_deg
                        and math.hypot(*(trk.filters[a].position - trk.filters[b].position)) < 1.5 * trk.hand.radius):
                    c = 0.5 * (ang[a] + ang[b])
                    want.append(("same", a, b) if miss(c, a) > miss(c, b) else ("same", b, a))
    if cfg.wall_strip_relabel_lost:
        for a, x in ang.items():
            n = FIVE.index(a)
            for b in (FIVE[n - 1], FIVE[n + 1] if n + 1 < len(FIVE) else None):
                if (b in LONG and trk.finger_lost[b] and miss(x, a) - miss(x, b) > M
                        and _reach(trk, trk.filters[a].position, b, palm) >= cfg.wall_strip_relabel_reach):
                    want.append(("lost", a, b))
    if cfg.wall_strip_relabel_swap:
        ks = [k for k in LONG if k in ang]
        for a, b in zip(ks, ks[1:]):
            if FIVE.index(b) - FIVE.index(a) != 1:
                continue
            if miss(ang[a], a) + miss(ang[b], b) - miss(ang[a], b) - miss(ang[b], a) > M:
                want.append(("swap", a, b))
    now = {w: seen.get(w, 0) + 1 for w in want}
    seen.clear()
    seen.update(now)
    done = set()
    changed = False
    for w, cnt in now.items():
        kind, a, b = w
        if cnt < cfg.wall_strip_relabel_frames or a in done or b in done:
            continue
        if kind == "same":  # a loses its filter: b's strip, b's tip
            trk.finger_lost[a] = True
            trk.folded[a] = False
        elif kind == "lost":
            if trk.finger_lost[a] or not trk.finger_lost[b]:
                continue
            _move(trk, a, b)
        else:
            _swap(trk, a, b)
        done |= {a, b}
        seen.pop(w, None)
        changed = True
    return changed


def merge_drop(trk, image, a: str, b: str, drop: str, palm: np.ndarray) -> str:
    """``wall_strip_merge``: of two long fingers' filters on one tip (the tracker's merge rule,
    ``merge_dist_r`` / ``merge_frames``), the one to drop is the finger whose open-hand base lies
    farther from the base of the strip under the two (by ``wall_strip_relabel_deg``); ``drop``
    (the filter with more frames without a candidate) where the strip gives no base, the
    margin is smaller, or one of the two is the thumb. The real video's pinch (frames 313-319:
    the index's filter slid onto the middle's tip beside the middle's own; the merge rule
    dropped the middle, which then took the ring's tip: the shift by one)."""
    if "thumb" in (a, b) or not trk.cfg.wall_strip_merge or not trk._sat_wall:
        return drop
    ref = getattr(trk, "_strip_ref", None)
    if not ref or ref.get(a) is None or ref.get(b) is None:
        return drop
    m, (x0, y0) = si._mask(trk, image, palm)
    if m is None:
        return drop
    off = np.array([x0, y0], float)
    uv = 0.5 * (trk.filters[a].position + trk.filters[b].position)
    x = si.base_angle(trk, m, off, uv, palm)
    if x == "none":
        return drop
    da, db = abs(si._wrap(x - ref[a])), abs(si._wrap(x - ref[b]))
    if abs(da - db) <= trk.cfg.wall_strip_relabel_deg:
        return drop
    return a if da > db else b
