"""The ring named at its own outline bump beside the index-and-middle column (``wall_ring_bump``).

On the real video (a right hand before a plain colour wall, frames 505-526) the index and the
middle stand stacked side by side, one piece of the saturation mask with no gap between them,
while the thumb swings across the palm in front of the ring and the little (overlays: at 510 the
thumb's tip lies under the ring's, at 513-520 over the little, back out by 524). Seen from the
palm centre the outline shows the index column's peak (its tip the index's; the middle's tip
1-3 tip radii lower on its ring side, no peak of its own), then, on the little side, the ring's
tip as a smaller bump (prominence 0.5-2.7 tip radii, 0.60-0.66 of the index peak's reach), then
the little (or the thumb's tip, 512-520). The tracker's filters lose the identities there: the
middle's slid onto the ring's tip (506-511), the ring's stayed behind on the wall or on the
little's side (lost), and the hand model (``wall_model_place``), placing between the index and
the little's filter (on the thumb's tip), put the middle and the ring on the thumb (514-522).

:func:`apply` (after every other report hook, on frames that neither withheld the thumb as
hidden nor the long fingers as far: ``wall_thumb_peak_thin`` / ``_far_r``):

* the **index peak** is the outline profile's farthest local maximum
  (:func:`handmimic.vision.wall_open_labels.outline_profile`, the rays ``wall_thumb_peak``
  reads); the reported index must lie within ``PEAK_NEAR`` tip radii of it;
* the **ring bump** is the first local maximum of the 3-ray-median profile on the little side of
  the index peak (the side the open hand's ring lies on) with a prominence of at least
  ``wall_ring_bump`` tip radii, ``BUMP_GAP`` deg from the index peak at most, its reach
  ``BUMP_RATIO`` of the index peak's (a middle standing on its own is as long as the index
  there: 0.83 at 505; the ring 0.60-0.68); a local maximum between the two with a prominence of
  ``MID_PROM`` tip radii or more is the middle showing on its own, and nothing is done;
* nothing is done where the reported ring already lies within ``PEAK_NEAR`` tip radii of the
  bump's tip point (the bump's outline point ``INSET`` tip radii in along its ray), or where it
  lies at another such bump farther on the little side (then the first bump may be the middle's);
* else the ring is reported at the bump's tip point, and the middle is placed as
  ``wall_model_place`` would between the index and the ring (its open-hand angle fraction
  between theirs, its open reach times their mean reach ratio, at most ``INSET`` tip radii inside
  the mask along that ray) where its reported point is missing, lies within ``PEAK_NEAR`` tip
  radii of the bump (on the ring's tip), or lies beyond the bump on the little side (on the
  thumb, the little); a middle that cannot be placed is withheld. Both are listed in
  ``extra["placed"]`` (hand-model estimates beside a seen bump); the filters keep what they hold.

Two refusals came from the variants and the overlays: a ring *measured* this frame on the hand
mask is left as it is (without it the curled ring's own tip at 364 moved 30 px down its side),
and so is a frame whose reported middle lies between the index peak and the bump, over
``MID_ABOVE`` tip radii farther out than the bump (the noisy variant n8s5's 55, a fast move:
the ring moved from its own tip, 651, 189, onto a low bump between the middle and the ring,
717, 213). A bump within ``THUMB_NEAR`` tip radii of the
reported thumb is the thumb's own tip across the palm (515-516), not a farther finger's.

It runs only on a colour wall segmented by saturation (``refined``): never on a dark background
or a grey wall (a scan of 20 grey-wall sequences of /tmp/pool_wall and 20 dark ones of
/tmp/pool, 2455 left views: 0 calls of :func:`apply` / :func:`find_bump`, session 23). The
constants are priors read off this one video.

Measured (session 23; ``benchmarks/bench_tracker.py``'s 8 real-video variants through
``track_real`` + ``real_swap_checks``, one process a configuration; all four % / pairs % / swap
frames / flex-wrong frames / lost / placed), key 0 -> 0.4:

=========  ================================  ================================
variant    0 (off)                           0.4 (default)
=========  ================================  ================================
s0         97.7 / 79.2 / 4 / 40 / 14 / 61    98.9 / 79.9 / 4 / 40 / 7 / 72
s3         86.9 / 72.7 / 11 / 40 / 81 / 72   87.9 / 73.0 / 11 / 40 / 75 / 72
s7         96.1 / 79.0 / 14 / 39 / 24 / 103  equal
s11        90.8 / 70.0 / 8 / 43 / 56 / 88    equal
s15        80.2 / 68.3 / 10 / 46 / 120 / 79  80.2 / 68.3 / 10 / 46 / 120 / 80
n8s0       86.5 / 67.6 / 9 / 32 / 84 / 49    87.4 / 67.8 / 9 / 32 / 78 / 55
n8s5       94.2 / 63.6 / 21 / 51 / 36 / 70   equal
r360       87.9 / 75.2 / 5 / 34 / 75 / 55    equal
=========  ================================  ================================

Frames changed: s0 506-520, 522-524 (lost 509, 512, 513, 517, 518, 523, 524 now tracked; the
ring per tip 98.2 -> 99.4 %), s3 513-523, n8s0 511-524 (the same phase), s15 450-476 (the
curled ring: from the palm below its base, 692, 273, to its bent outline, ~665, 229). The
overlays show the ring on its own tip and the middle on the index column's ring-side edge
beside the index on every changed frame of 506-524 (s0, s3, n8s0), where without it the middle
sat on the ring's tip (506-511), on the thumb (514-522) or on the little (523-524) and the ring
on the wall (510-511) or on the thumb's tip (514-516, 519-520).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.signal import find_peaks

from handmimic.vision.wall_fold import ORDER, _ang, _smooth, _wrap, ray_reach
from handmimic.vision.wall_open_labels import outline_profile

PEAK_NEAR = 1.5  # tip radii: a reported point "at" a bump's tip point
INDEX_NEAR = 2.0  # tip radii: the reported index "at" the index peak's outline point (it lags 1-1.6)
BUMP_GAP = 30.0  # deg: the ring bump at most this far around the palm centre from the index peak
BUMP_RATIO = (0.45, 0.78)  # the ring bump's reach over the index peak's
MID_PROM = 0.3  # tip radii: a bump between the two this prominent is the middle, shown
MID_ABOVE = 2.5  # tip radii: a middle between the two this much farther out than the bump stands alone
THUMB_NEAR = 2.5  # tip radii: a bump this near the reported thumb is the thumb's tip (2.0-2.4 at 515-516)
INSET = 0.6  # tip radii: the tip point this far inside the outline point along its ray


def _point(palm, ang_deg: float, dist: float) -> np.ndarray:
    th = math.radians(ang_deg)
    return np.array([palm[0] + dist * math.cos(th), palm[1] + dist * math.sin(th)])


def find_bump(tr, image, points: dict, palm: np.ndarray, wrist: np.ndarray):
    """The index peak and the ring bump of this frame's outline: (index peak's absolute angle deg,
    its reach px, the bump's absolute angle deg, its reach px, the little side's sign, the other
    bumps beyond it as [(angle deg, reach px)]), or None where the frame shows no such pair (the
    rules of the module docstring)."""
    hand = tr.hand
    r = hand.radius
    ix = points.get("index")
    if ix is None:
        return None
    prof = outline_profile(tr, image, palm, wrist)
    if prof is None:
        return None
    angs, centre, reach = prof[0], prof[1], prof[2]
    sm = _smooth(reach)
    pk, pr = find_peaks(np.concatenate([[0.0], sm, [0.0]]), prominence=0.05 * r)
    pk = pk - 1
    if len(pk) == 0:
        return None
    prom = pr["prominences"]
    top = int(np.argmax(reach[pk]))
    a_top, d_top = float(angs[pk[top]] + centre), float(reach[pk[top]])
    if np.linalg.norm(_point(palm, a_top, d_top) - np.asarray(ix, float)) > INDEX_NEAR * r:
        return None
    a0 = {k: _ang(hand.tips[k] - hand.palm_centre) for k in ORDER}
    side = 1.0 if _wrap(a0["ring"] - a0["index"]) > 0 else -1.0
    beyond = sorted((j for j in range(len(pk)) if side * (angs[pk[j]] - angs[pk[top]]) > 0),
                    key=lambda j: side * (angs[pk[j]] - angs[pk[top]]))
    for n, j in enumerate(beyond):
        if prom[j] < MID_PROM * r:
            continue
        if prom[j] < tr.cfg.wall_ring_bump * r:
            return None  # a bump between the index and the ring's: the middle, shown
        a_b, d_b = float(angs[pk[j]] + centre), float(reach[pk[j]])
        if abs(_wrap(a_b - a_top)) > BUMP_GAP or not BUMP_RATIO[0] <= d_b / max(d_top, 1e-6) <= BUMP_RATIO[1]:
            return None
        rest = [(float(angs[pk[k]] + centre), float(reach[pk[k]])) for k in beyond[n + 1:]
                if prom[k] >= tr.cfg.wall_ring_bump * r]
        return a_top, d_top, a_b, d_b, side, rest
    return None


def apply(tr, image, points: dict, palm: np.ndarray, wrist: np.ndarray, measured: dict | None = None) -> list[str]:
    """Name the ring at its bump (and re-place the middle) in ``points`` (name -> (u, v) px or
    None, changed in place); returns the names it set (reported as placed), [] where it did
    nothing. ``measured``: name -> whether the finger's filter took a candidate this frame; a
    ring measured this frame on the hand mask is left as it is (the tracker's own evidence)."""
    hand = tr.hand
    r = hand.radius
    ring = points.get("ring")
    if (ring is not None and measured is not None and measured.get("ring")
            and tr._on_hand(image, np.asarray(ring, float), r)):
        return []
    found = find_bump(tr, image, points, palm, wrist)
    if found is None:
        return []
    a_top, d_top, a_b, d_b, side, rest = found
    tip = _point(palm, a_b, d_b - INSET * r)
    if ring is not None:
        ring = np.asarray(ring, float)
        if np.linalg.norm(ring - tip) <= PEAK_NEAR * r:
            return []  # the ring is at its bump
        thumb = points.get("thumb")
        for a, d in rest:
            q = _point(palm, a, d - INSET * r)
            if thumb is not None and np.linalg.norm(q - np.asarray(thumb, float)) <= THUMB_NEAR * r:
                continue  # the thumb's own tip across the palm (513-520), not a finger's
            if np.linalg.norm(ring - q) <= PEAK_NEAR * r:
                return []  # the ring at a bump farther out: the first may be the middle's
    out = {"ring": (float(tip[0]), float(tip[1]))}
    mid = points.get("middle")
    redo = mid is None
    if mid is not None:
        mid = np.asarray(mid, float)
        a_m = _ang(mid - palm)
        if (side * _wrap(a_m - a_top) > 0 and side * _wrap(a_b - a_m) > 0
                and np.linalg.norm(mid - palm) > d_b + MID_ABOVE * r):
            return []  # the middle reported on its own, well beyond the bump: no stacked column
        redo = (np.linalg.norm(mid - tip) <= PEAK_NEAR * r or side * _wrap(a_m - a_b) > 0)
    if redo:
        out["middle"] = _place_middle(tr, image, palm, points["index"], tip)
    points.update(out)
    return sorted(out)


def _place_middle(tr, image, palm, index, ring) -> tuple[float, float] | None:
    """The middle on the index column's ring-side edge (px), or None: at the distance from the palm
    centre ``wall_model_place`` would give it between the index and the named ring (its open reach
    times their mean reach ratio now, kept ``INSET`` tip radii inside both of theirs), at the first
    angle from the index's toward the ring's where that circle leaves the hand mask, ``INSET`` tip
    radii back inside. The middle's tip stands on that edge, one piece of mask with the index
    (rays toward it leave the mask at the ring's notch first, so a ray's reach does not place it).
    None where the circle never leaves the mask before the ring's angle (no column edge)."""
    hand = tr.hand
    r = hand.radius
    d0 = {k: float(np.linalg.norm(hand.tips[k] - hand.palm_centre)) for k in ORDER}
    index, ring = np.asarray(index, float), np.asarray(ring, float)
    di, dr = float(np.linalg.norm(index - palm)), float(np.linalg.norm(ring - palm))
    ratio = 0.5 * (di / max(d0["index"], 1e-6) + dr / max(d0["ring"], 1e-6))
    dist = min(float(ratio), tr.cfg.wall_model_place_max_ratio) * d0["middle"]
    lo, hi = dr + INSET * r, di - INSET * r
    if hi <= lo:
        return None
    dist = min(max(dist, lo), hi)
    ai, ar = _ang(index - palm), _ang(ring - palm)
    span = _wrap(ar - ai)
    steps = np.arange(0.0, abs(span), 0.5) * (1.0 if span > 0 else -1.0)
    cast = ray_reach(tr, image, palm, np.array([ai]), dist)
    if cast is None or len(steps) < 2:
        return None
    m, (x0, y0) = cast[1], cast[2]
    th = np.radians(ai + steps)
    u = np.round(palm[0] - x0 + dist * np.cos(th)).astype(int)
    v = np.round(palm[1] - y0 + dist * np.sin(th)).astype(int)
    ok = (u >= 0) & (v >= 0) & (u < m.shape[1]) & (v < m.shape[0])
    on = np.zeros(len(steps), bool)
    on[ok] = m[v[ok], u[ok]]
    if not on[0] or on.all():
        return None
    edge = int(np.argmax(~on))
    back = math.degrees(INSET * r / dist) * (1.0 if span > 0 else -1.0)
    q = _point(palm, ai + steps[edge] - back, dist)
    return (float(q[0]), float(q[1]))
