"""The edge-on hand's hidden thumb held, and index..ring named, on a thin-bump frame (``wall_thumb_peak_hide``).

On the real video (a right hand before a plain grey wall) the hand turns edge-on at 553-569:
the index comes down in front of the short thumb at 554-555 and hides it from 556 until the
thumb's own bump shows again at 567-569, near where it went in (~(757, 265) px at 555,
~(760-775, 250) at 567-568; overlays). :func:`handmimic.vision.wall_thumb_peak.thin_to_index`
sees the thin bump on the thumb's side at 558-566, reports the index there and withholds the
thumb (its filter slid up the index at 556-557 and on to the middle's tip at 558, where it stays
until 569). The frames are lost: the thumb withheld, the middle's filter lost (coasting above the
hand), the ring's reported point on the middle's body (558-560, 563-567). What the view shows
is three columns: the index (the thin bump), the middle (where the thumb's filter sits) and the
ring and little stacked (the outline's outermost peak on the far side).

:func:`apply`, on a frame where ``thin_to_index`` (or its ``_thin_hold``) withheld the thumb:

* the thumb is reported at its **hide point**: the newest point it was reported at that arrived
  by a step of at most ``HIDE_STEP`` tip radii from the point before it, among the points of the
  ``HIDE_HISTORY`` frames before the first thin frame, every later point having jumped (555 on
  s0: the points of 556-557 climbed the index 34-37 px a frame, 554 -> 555 was 8 px). The
  thumb is hidden there, behind the index: the point is an estimate held still, not a
  measurement (``extra["thumb_hidden_hold"]`` marks it), and it must lie near the hand mask (over
  ``HIDE_NEAR_FRAC`` of a box of ``HIDE_NEAR`` tip radii around it: the emerging thumb is faint
  at 565-566), at least ``HIDE_CLEAR`` tip radii from the index's point;
* the index keeps its point (``thin_to_index``'s, at the thin bump); on a ``_thin_hold`` frame
  (no thin bump, no index point) right after a frame this acted on, with
  ``wall_thumb_peak_hide_follow``, it is followed from its last point (:func:`follow_index`);
* the middle is reported at the thumb's filter where that lies on the mask, at least
  ``HIDE_CLEAR`` tip radii from the index's point and farther from the palm centre than the index
  (on a long finger's end, as :func:`handmimic.vision.wall_thumb_peak.far_from_filter`'s
  guard), else (558-559: the filter still on the wall above) at the middle peak where the outline
  shows exactly three (stack, middle, index);
* the ring is reported at the outline's outermost peak on the far side from the thumb (the
  climbed tip, as :func:`handmimic.vision.wall_open_labels.peak_tip`, but at least ``HIDE_REACH``
  of the ring's open reach out: the palm centre slides up the edge-on hand, 563-566, and the
  stack's tip stood at 0.64-0.73 of it), at least ``HIDE_CLEAR`` tip radii from the middle's and
  the index's points, and on the far side of the middle (angle order from the palm centre: ring,
  middle, index, thumb side).

All three or nothing; the episode's hold lasts at most ``wall_thumb_peak_hide`` frames from its
first thin frame (0 = off). Only the reported points change (the filters keep what they hold).
It runs inside :func:`handmimic.vision.wall_thumb_peak.thumb_peak`'s branch of the tracker
(colour walls segmented by saturation): never on a dark background or a grey wall (a scan of 20
grey-wall sequences of /tmp/pool_wall and 20 dark ones of /tmp/pool, 2455 left views, session 22:
0 calls of :func:`apply` and :func:`note_thumb`).

Measured (session 22; ``benchmarks/bench_tracker.py``'s 8 real-video variants, one process a
configuration, all four / pairs / swaps / flex-wrong / lost / placed), key 0 -> 12, and with
``wall_thumb_peak_hide_follow``:

=========  ================================  ================================  ================================
variant    0 (off)                           12                                12, follow (default)
=========  ================================  ================================  ================================
s0         96.1 / 77.9 / 2 / 40 / 24 / 61    97.4 / 78.9 / 4 / 40 / 16 / 61    97.7 / 79.2 / 4 / 40 / 14 / 61
s3         86.9 / 72.7 / 11 / 40 / 81 / 72   equal                             equal
s7         96.1 / 79.0 / 14 / 39 / 24 / 103  equal                             equal
s11        90.8 / 70.0 / 8 / 43 / 56 / 88    equal                             equal
s15        80.2 / 68.3 / 10 / 46 / 120 / 79  equal                             equal
n8s0       86.5 / 67.6 / 9 / 32 / 84 / 49    equal                             equal
n8s5       94.2 / 63.6 / 21 / 51 / 36 / 70   equal                             equal
r360       87.8 / 75.0 / 5 / 34 / 76 / 55    87.9 / 75.2 / 5 / 34 / 75 / 55    87.9 / 75.2 / 5 / 34 / 75 / 55
=========  ================================  ================================  ================================

(s0 per tip, 0 -> 12 + follow: thumb 97.9 -> 99.5, index 99.4 -> 99.7, middle 97.9 -> 99.5, ring
98.2 %.) ``_follow`` adds s0 565 and 567 (the index followed to (726, 204) and (705, 208): on its
tip, overlays; at 568 the index lies against the middle column, one piece of mask even eroded,
and the followed point, on the notch between them, fails the angle order: refused).

It acts on s0 558-564 and 566 (and 565, 567 with ``_follow``) and r360 560 only (every one looked at on overlays: the ring on the
stacked ring and little's tip, where the middle or the ring had been on the middle's body, the
middle on the middle column's tip, the index kept on its tip, the thumb held at (756.7, 265.2),
at the index's lower edge where the thumb went in at 555 and comes out at 566-567). The two new
swap frames (s0 561-562, thumb-index) are the truth-based order check's: the held thumb lies on the
wrist-to-index line, and the MediaPipe keypoints are wrong there (edge-on: they put the thumb
~100 mm out). Elsewhere it refuses: on s3 s7 s11 s15 n8s0 n8s5 the labels before the episode are
a finger off or the thumb's history has no smooth step before its slide (s3: the hide point would
be the index's tip, 559; the ring / middle checks refused it). Not reached on s0: 568 (above) and 569
(``far_from_filter``'s frame; index..ring withheld, no earlier frame of the episode to name them from).

Tried and dropped: restarting the filters of thumb..ring at these points on the episode's first
frame (the tracker's own search then follows them): 558-568 all tracked, but the thumb's filter
climbs the index again at 561-562, the labels at 569-579 are a finger off (index on the palm) and
the closing fist at 606-620 goes lost: s0 lost 24 -> 26.
"""

from __future__ import annotations

import math

import numpy as np

from handmimic.vision import wall_open_labels as wol

HIDE_HISTORY = 6  # frames of reported thumb points kept before a thin frame
HIDE_STEP = 1.5  # tip radii: a reported thumb step at most this is a smooth one (not a slide)
HIDE_CLEAR = 2.0  # tip radii: the held / named points at least this far from the index's / each other
HIDE_NEAR = 1.5  # tip radii: the hide point's box (half side) must hold some hand mask:
HIDE_REACH = 0.5  # of the finger's open reach: a named stack / middle tip at least this far out
FOLLOW_WIN = 2.0  # tip radii: the window around the index's last point (_follow)
FOLLOW_ERODE = 2  # 3x3 erosions of the mask there before its pieces are told apart
HIDE_NEAR_FRAC = 0.02  # more than this share (the emerging thumb is faint, 565-566)


def note_thumb(tr, frame: int, point) -> None:
    """Keep the view's reported thumb point of ``frame`` (px or None) for :func:`hide_point`."""
    hist = tr.__dict__.setdefault("_thumb_hist", [])
    hist.append((frame, None if point is None else (float(point[0]), float(point[1]))))
    del hist[:-HIDE_HISTORY - 1]


def hide_point(tr, before: int):
    """The thumb's hide point (px) from the reported points of the frames before ``before``, or
    None (see the module docstring)."""
    r = tr.hand.radius
    hist = [(f, p) for f, p in getattr(tr, "_thumb_hist", []) if before - HIDE_HISTORY <= f < before]
    pts = [(f, np.asarray(p, float)) for f, p in hist if p is not None]
    if len(pts) < 2 or pts[-1][0] != before - 1:
        return None
    for i in range(len(pts) - 1, 0, -1):
        (f0, p0), (f1, p1) = pts[i - 1], pts[i]
        if f1 - f0 == 1 and float(np.hypot(*(p1 - p0))) <= HIDE_STEP * r:
            return p1
    return None


def apply(tr, image, points: dict, palm, wrist, first_thin: int) -> bool:
    """In place: on a thin-bump frame (``first_thin``: the episode's first thin frame; ``palm``,
    ``wrist``: this frame's palm centre and wrist point, px), the thumb at its
    hide point, the middle at the thumb's filter and the ring at the far side's outermost peak.
    Returns whether it acted (see the module docstring)."""
    from handmimic.vision.wall_report_drop import _skin_frac

    cfg, hand = tr.cfg, tr.hand
    if cfg.wall_thumb_peak_hide <= 0 or tr.frame - first_thin >= cfg.wall_thumb_peak_hide:
        return False
    r = hand.radius
    clear = HIDE_CLEAR * r
    idx = points.get("index")
    prev = getattr(tr, "_hide_index", None)  # (frame, the index's point) of the last frame it acted
    follow = cfg.wall_thumb_peak_hide_follow and idx is None and prev is not None and prev[0] == tr.frame - 1
    if idx is None and not follow:
        return False
    palm = np.asarray(palm, float)
    hold = getattr(tr, "_hide_point", None)
    if hold is None or getattr(tr, "_hide_first", None) != first_thin:
        hold = hide_point(tr, first_thin)
        tr._hide_point, tr._hide_first = hold, first_thin
    if hold is None or _skin_frac(tr, image, hold, HIDE_NEAR * r) <= HIDE_NEAR_FRAC:
        return False  # no hide point, or one off the hand (the hand moved away)
    prof = wol.outline_profile(tr, image, palm, wrist)
    if prof is None:
        return False
    angs, centre, reach, m, (x0, y0), peaks = prof
    if follow:  # (_follow) a _thin_hold frame: the index's end nearest its last point
        idx = follow_index(m, np.asarray(prev[1], float) - [x0, y0], hold - [x0, y0], r, cfg.wall_finger_fold_inset)
        if idx is None:
            return False
        idx = idx + np.array([x0, y0], float)
    idx = np.asarray(idx, float)
    if float(np.hypot(*(hold - idx))) < clear:
        return False
    if len(peaks) < 1:
        return False
    a0 = {k: wol._ang(hand.tips[k] - hand.palm_centre) for k in wol.ORDER}
    rel = {k: wol._wrap(a0[k] - a0["middle"]) for k in wol.ORDER}
    side = 1.0 if rel["thumb"] > rel["little"] else -1.0  # image angles grow toward the thumb
    order = sorted((int(j) for j in peaks), key=lambda j: side * float(angs[j]))  # far side first
    c = np.array([palm[0] - x0, palm[1] - y0])

    def tip_at(name, j):
        # (peak_tip's climb, with HIDE_REACH: the palm centre slides up the edge-on hand, 563-566)
        a = math.radians(float(angs[j]) + centre)
        end = np.array([c[0] + float(reach[j]) * math.cos(a), c[1] + float(reach[j]) * math.sin(a)])
        t = wol._climb(m, end, c, max(2.0, 0.5 * r))
        d = t - c
        n = float(np.hypot(*d))
        if n < 1.0 or n < HIDE_REACH * float(np.linalg.norm(hand.tips[name] - hand.palm_centre)):
            return None
        return t - cfg.wall_finger_fold_inset * r * d / n + np.array([x0, y0], float)

    ring = tip_at("ring", order[0])  # the outermost peak on the far side
    if ring is None:
        return False
    mid = np.asarray(tr.filters["thumb"].position, float)
    if (_skin_frac(tr, image, mid, 0.5 * r) < 0.5 or float(np.hypot(*(mid - idx))) < clear
            or float(np.hypot(*(mid - palm))) <= float(np.hypot(*(idx - palm)))):
        # the thumb's filter not (yet) on the middle's end: the middle column's own peak, where
        # the outline shows exactly the three columns (stack, middle, index)
        mid = tip_at("middle", order[1]) if len(order) == 3 else None
        if mid is None or float(np.hypot(*(mid - idx))) < clear:
            return False
    if float(np.hypot(*(ring - mid))) < clear or float(np.hypot(*(ring - idx))) < clear:
        return False

    def rel_ang(p):
        return side * wol._wrap(wol._ang(np.asarray(p, float) - palm) - centre)

    if not rel_ang(ring) < rel_ang(mid) < rel_ang(idx):
        return False  # not ring, middle, index toward the thumb's side
    points["thumb"] = (float(hold[0]), float(hold[1]))
    points["index"] = (float(idx[0]), float(idx[1]))
    points["middle"] = (float(mid[0]), float(mid[1]))
    points["ring"] = (float(ring[0]), float(ring[1]))
    tr._hide_index = (tr.frame, points["index"])
    return True


def follow_index(m: np.ndarray, prev: np.ndarray, hold: np.ndarray, r: float, inset: float):
    """(``wall_thumb_peak_hide_follow``) The index's end this frame (``m``'s pixels) from its point
    of the frame before, ``prev``: within ``FOLLOW_WIN`` tip radii of it, the piece of the mask
    ``m`` (uint8 0/1 or 0/255) holding the mask pixel nearest ``prev`` (at most a tip radius off),
    its pixel farthest along the finger (from the thumb's hide point ``hold`` toward ``prev``), set
    back by ``inset`` tip radii along it (``r``: the tip radius, px); None where no mask lies near."""
    import cv2

    H, W = m.shape
    e = int(math.ceil(FOLLOW_WIN * r))
    x, y = int(round(float(prev[0]))), int(round(float(prev[1])))
    bx0, by0, bx1, by1 = max(0, x - e), max(0, y - e), min(W, x + e + 1), min(H, y + e + 1)
    if bx1 - bx0 < 3 or by1 - by0 < 3:
        return None
    yy, xx = np.mgrid[by0:by1, bx0:bx1]
    sub = (m[by0:by1, bx0:bx1] > 0).astype(np.uint8)
    if FOLLOW_ERODE > 0:  # (two fingers touching in the blur, 568: apart once eroded)
        sub = cv2.erode(sub, np.ones((3, 3), np.uint8), iterations=FOLLOW_ERODE)
    sub = (sub > 0) & ((xx - prev[0]) ** 2 + (yy - prev[1]) ** 2 <= (FOLLOW_WIN * r) ** 2)
    if not sub.any():
        return None
    d2 = (xx - prev[0]) ** 2 + (yy - prev[1]) ** 2
    d2 = np.where(sub, d2, np.inf)
    k = np.unravel_index(int(np.argmin(d2)), d2.shape)
    if d2[k] > r * r:
        return None
    _, lab = cv2.connectedComponents(sub.astype(np.uint8), connectivity=8)
    piece = lab == lab[k]
    u = np.asarray(prev, float) - np.asarray(hold, float)
    n = float(np.hypot(*u))
    if n < 1.0:
        return None
    u = u / n
    proj = np.where(piece, (xx - prev[0]) * u[0] + (yy - prev[1]) * u[1], -np.inf)
    j = np.unravel_index(int(np.argmax(proj)), proj.shape)
    return np.array([float(xx[j]), float(yy[j])]) - inset * r * u
