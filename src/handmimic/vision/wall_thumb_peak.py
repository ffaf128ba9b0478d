"""The thumb reported at the outline's outermost peak on the thumb's side (``wall_thumb_peak``).

On the real video (a right hand before a plain grey wall) the hand turns edge-on twice with
the thumb sticking out on its own (frames 556-577): index..little stack into one or two
bumps of the outline, the thumb's filter slides onto that stack (the index's or the
middle's tip) and the true thumb, a separate bump on the thumb's side of the hand, carries no
label. The index and middle are lost there, and :mod:`handmimic.vision.wall_model_place`
refuses to place them: the thumb's point lies among the long fingers, out of order.

:func:`thumb_peak` casts the rays of :func:`handmimic.vision.wall_open_labels.open_tips`
(every direction from the palm centre but the forearm's) and takes the profile's peaks of
prominence ``wall_open_labels_bump`` tip radii. The outermost peak on the thumb's side (the
open hand's chirality) is the thumb's when

* it lies at least ``wall_thumb_peak_margin`` degrees beyond every point the view reports
  for index..ring and the little finger's filter (on the thumb's side of all of them: the
  thumb across the palm in opposition, video 451-455 and 512-525, has the index outermost,
  and the index's own tip is then a reported point at that peak);
* another peak stands on its far side (the stacked fingers), and the thumb's peak reaches at
  most ``wall_thumb_peak_ratio`` of that tallest peak's reach from the palm centre and at
  least ``wall_thumb_peak_min_reach`` of the thumb's open-hand reach (a lone index left
  outermost by a lost label is the tallest);
* the thumb's reported point lies more than ``wall_open_labels_near`` tip radii from the
  peak's tip and not beyond the peak (it sits on another finger).

The tip is then the climb along the bump to its end (as ``open_tips``), ``wall_finger_fold_inset``
radii inside; a climb that leaves the bump's ray by more than ``CLIMB_DEG`` or ends beyond
``CLIMB_REACH`` of the thumb's open reach refuses (it ran down the forearm's edge). The rays and
peaks are :func:`handmimic.vision.wall_open_labels.outline_profile`'s, kept for the frame, so
that the thumb's check casts no rays of its own. Only the reported point changes (the thumb's filter keeps what it holds and its
search goes on; the tracker's own path is the same with the key on or off, but for
:func:`far_from_filter`'s ``wall_thumb_peak_far_reseat``); the view's
``extra["thumb_peak"]`` marks the frame. On a dark background or a grey wall (every synthetic
render) it never runs.

Measured (``refined``; the real video's 8 variants of ``benchmarks/bench_tracker.py --variants``,
both trackers in lockstep on the same frames, /tmp/s13/real/multi.py), all four / pairs /
order-swapped / flex-wrong / lost frames, key off -> on:

=========  ==============================  ==============================
variant    off                             on (default)
=========  ==============================  ==============================
s0         94.5 / 73.8 / 12 / 50 / 34      94.8 / 74.1 / 12 / 50 / 32
s3         85.9 / 70.1 / 16 / 50 / 87      86.7 / 70.9 / 16 / 50 / 82
s7         94.5 / 77.4 / 18 / 39 / 34      94.5 / 77.4 / 18 / 39 / 34
s11        88.9 / 67.7 / 10 / 48 / 68      89.5 / 68.4 /  9 / 48 / 64
s15        78.7 / 67.0 / 11 / 50 / 129     79.0 / 67.2 / 11 / 50 / 127
n8s0       82.3 / 65.9 / 10 / 32 / 110     86.0 / 66.3 /  9 / 32 / 87
n8s5       90.6 / 58.4 / 23 / 56 / 58      91.4 / 58.9 / 23 / 56 / 53
r360       87.1 / 72.5 / 10 / 46 / 80      87.6 / 72.9 /  7 / 46 / 77
mean       87.8 / 69.1 / 13.75 / 46.4 / 75.0   88.7 / 69.5 / 13.1 / 46.4 / 69.5
=========  ==============================  ==============================

Thread CPU equal within noise (the rays are ``open_tips``'; s0 23.7 -> 23.1 ms a frame in
lockstep). Restarting the thumb's filter at the bump instead (not kept): s0 lost frames 34 -> 102,
swaps 12 -> 25 (the thumb's search then follows the pinch's wrong blob, 309-333).

**The bump at 558-566 is the index's, not the thumb's** (session 20, overlays of 550-570): at
553-555 the index comes down from the stack in front of the short thumb and at 556 covers it; until
566 the one bump on the thumb's side is the index (long and thin), the thumb hidden behind it, and
the thumb re-emerges to its right at 566-569 (the bump this rule then reports, 569-577, is the
thumb's). On s0 this rule reported the thumb on the index's tip at 558-566 (8 frames counted as
tracked), the index itself lost or placed by the model on the index's lower body. The two differ in
width near the end (:func:`bump_width`: twice the largest distance to the mask's edge within 2 tip
radii of the reported tip): the index 1.59-1.82 tip radii at 558-566, the thumb's bumps elsewhere
1.87 (frame 251), 2.07-2.71 (with the first set-up's tip radius; in-tracker widths:
:func:`thin_to_index`). ``wall_thumb_peak_thin`` (1.7, on since session 20) then withholds the thumb, reports the index at the bump where it has no point or one off the hand, and lets the hand
model place nothing that frame (it put the middle on the index's body); ``_thin_hold`` (frames)
keeps the thumb withheld after such a bump until the thumb's own wide bump shows (565, 567, 568:
its filter on the stacked fingers). Measured numbers: :func:`thin_to_index`.
"""

from __future__ import annotations

import math

import numpy as np
from handmimic.vision.wall_open_labels import ORDER, _ang, _climb, _wrap, outline_profile

# the climb from the bump's ray end must stay within this many degrees of the bump's ray and
# this share of the thumb's open reach from the palm centre: from a bump at the span's end (the
# forearm's edge beside the thumb's base) it ran down the forearm, 23 tip radii out at 175 deg
# (the real video's noise variant from frame 5, frames 550-551)
CLIMB_DEG = 30.0
CLIMB_REACH = 1.5


def thumb_peak(tr, image, palm: np.ndarray, wrist: np.ndarray, shown: dict) -> tuple[float, float] | None:
    """The thumb's point at its own bump of the outline, or None (see the module docstring).

    ``shown``: the points the view reports this frame, name -> (2,) px (thumb..ring, the
    little finger's filter), lost ones absent; ``palm``, ``wrist``: (2,) px."""
    cfg, hand = tr.cfg, tr.hand
    r = hand.radius
    palm = np.asarray(palm, float)
    up = palm - np.asarray(wrist, float)
    if float(np.hypot(*up)) < 1.0:
        return None
    a0 = {k: _ang(hand.tips[k] - hand.palm_centre) for k in ORDER}
    rel = {k: _wrap(a0[k] - a0["middle"]) for k in ORDER}
    side = 1.0 if rel["thumb"] > rel["little"] else -1.0  # image angles grow toward the thumb
    reach0 = {k: float(np.linalg.norm(hand.tips[k] - hand.palm_centre)) for k in ORDER}
    prof = outline_profile(tr, image, palm, wrist)
    if prof is None:
        return None
    angs, centre, reach, m, (x0, y0), peaks = prof
    if len(peaks) < 2:
        return None
    j = int(peaks[np.argmax(side * angs[peaks])])  # the outermost peak on the thumb's side
    tallest = float(np.max(reach[peaks[peaks != j]]))
    top = float(reach[j])
    if top > cfg.wall_thumb_peak_ratio * tallest or top < cfg.wall_thumb_peak_min_reach * reach0["thumb"]:
        return None
    others = [_wrap(_ang(np.asarray(p, float) - palm) - centre) for k, p in shown.items() if k != "thumb"]
    if not others or side * (angs[j] - max(others, key=lambda a: side * a)) < cfg.wall_thumb_peak_margin:
        return None
    th = math.radians(float(angs[j]) + centre)
    c = np.array([palm[0] - x0, palm[1] - y0])
    end = np.array([c[0] + top * math.cos(th), c[1] + top * math.sin(th)])
    tip = _climb(m, end, c, max(2.0, 0.5 * r))
    d = tip - c
    n = float(np.hypot(*d))
    if (n < 1.0 or n > CLIMB_REACH * reach0["thumb"]
            or abs(_wrap(_ang(d) - float(angs[j]) - centre)) > CLIMB_DEG):
        return None  # the climb ran on along the forearm's edge (a span-end bump): no thumb's tip
    tip = tip - cfg.wall_finger_fold_inset * r * d / n + np.array([x0, y0], float)
    t = shown.get("thumb")
    if t is not None:
        t = np.asarray(t, float)
        if float(np.linalg.norm(t - tip)) <= cfg.wall_open_labels_near * r:
            return None  # the thumb's filter is on it
        if side * _wrap(_ang(t - palm) - centre - float(angs[j])) > 0:
            return None  # the thumb's point lies beyond the peak: not on another finger
    return float(tip[0]), float(tip[1])


def bump_width(tr, image, tip) -> float:
    """The width of the hand mask's bump at ``tip`` (px; a reported fingertip, a tip radius or so
    inside the outline's end), in tip radii: twice the largest distance to the mask's edge among
    the mask pixels within 2 tip radii of ``tip`` (the finger's widest inscribed circle near its
    end; a finger cut off by the box's border counts the border as its edge)."""
    import cv2

    from handmimic.vision.segment import hand_mask

    r = tr.hand.radius
    H, W = tr._shape
    e = int(math.ceil(2.0 * r)) + 2
    x, y = int(round(float(tip[0]))), int(round(float(tip[1])))
    x0, y0, x1, y1 = max(0, x - e), max(0, y - e), min(W, x + e + 1), min(H, y + e + 1)
    if x1 - x0 < 3 or y1 - y0 < 3:
        return 0.0
    m = (hand_mask(image, tr.bg, (x0, y0, x1, y1), tr.hand.polarity) > 0).astype(np.uint8)
    dt = cv2.distanceTransform(cv2.copyMakeBorder(m, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0),
                               cv2.DIST_L2, 3)[1:-1, 1:-1]
    yy, xx = np.mgrid[y0:y1, x0:x1]
    near = (xx - float(tip[0])) ** 2 + (yy - float(tip[1])) ** 2 <= (2.0 * r) ** 2
    if not near.any():
        return 0.0
    return 2.0 * float(dt[near].max()) / r


def thin_to_index(tr, image, points: dict, tip) -> bool:
    """In place (``wall_thumb_peak_thin``): the thumb's bump at ``tip`` narrower than
    ``wall_thumb_peak_thin`` tip radii (:func:`bump_width`) is a long finger's, the index covering
    the thumb in an edge-on view (see the module docstring): the thumb is reported as None and,
    where the index has no point this frame or one off the hand (under 5 % of a box of half a tip
    radius around it on the mask), the index at ``tip``. Returns whether it acted.

    The tracker also skips the hand model's placement on such a frame and leaves the points other
    rules withheld withheld (their ``_keep`` re-reports put the ring's filter on the forearm, s3
    561-564), and with ``wall_thumb_peak_thin_hold`` keeps the thumb withheld that many frames
    after unless :func:`thumb_peak` reports a wide bump. In-tracker widths at this rule's frames
    over six variants: the index's bump 556-566 1.51-1.78, the thumb's elsewhere 1.73 (n8s0 282),
    1.83-3.08: 1.7 acts on the index's only.

    Measured (session 20; ``benchmarks/bench_tracker.py``'s 8 real-video variants, all four / pairs
    / swaps / flex-wrong / lost / placed), key 0 -> 1.7 with ``_hold`` 2 (on by default since session 20: lost rises, but every thumb
    it withholds on s0 was a wrong point, and a lost frame holds the robot's posture):

    =========  ================================  ================================
    variant    off                               1.7, hold 2 (default)
    =========  ================================  ================================
    s0         97.1 / 77.9 / 3 / 40 / 18 / 76    96.1 / 77.9 / 3 / 40 / 24 / 70
    s3         87.7 / 73.5 / 11 / 40 / 76 / 76   86.9 / 72.7 / 11 / 40 / 81 / 72
    s7         96.1 / 79.0 / 14 / 39 / 24 / 103  equal
    s11        91.5 / 70.7 / 8 / 43 / 52 / 88    90.8 / 70.0 / 8 / 43 / 56 / 88
    s15        80.2 / 68.3 / 10 / 46 / 120 / 79  equal
    n8s0       86.5 / 67.6 / 9 / 32 / 84 / 49    equal
    n8s5       95.0 / 63.8 / 21 / 51 / 31 / 70   94.2 / 63.6 / 21 / 51 / 36 / 70
    r360       87.9 / 75.2 / 5 / 34 / 75 / 56    87.8 / 75.0 / 5 / 34 / 76 / 55
    =========  ================================  ================================

    s0's 11 changed frames (558-568, overlays): 11 thumb points withheld, every one wrong (8 on the
    index's tip, 3 its filter on the stacked fingers), 8 index points moved onto the index's tip (2
    of them, 561-562, new), 5 middle points the model had put on the index's body withheld; no point
    moved onto a wrong place. Changed frames of s3 s11 n8s5 r360 (560-567) looked at: thumbs on the
    index or the wall and rings on the hand's body withheld, r360 560's index moved from the wall to
    its tip. 0 calls on 40 grey-wall and dark pool sequences (2455 left views)."""
    from handmimic.vision.wall_report_drop import _skin_frac

    if bump_width(tr, image, tip) >= tr.cfg.wall_thumb_peak_thin:
        return False
    points["thumb"] = None
    q = points.get("index")
    if q is None or _skin_frac(tr, image, q, 0.5 * tr.hand.radius) < 0.05:
        points["index"] = (float(tip[0]), float(tip[1]))
    return True



def far_from_filter(tr, image, points: dict, tip, palm) -> bool:
    """In place (``wall_thumb_peak_far_r``, palm radii; on since session 21): the thumb reported at
    its own bump ``tip`` (px) at least that far from the thumb's filter, the filter farther from the
    palm centre ``palm`` (px) than the bump (on a long finger, not on the palm), not within a tip
    radius of the reported index (there the index's own filter holds its tip: variant s7's frame
    33, index..ring all on their tips), and the bump at least ``wall_thumb_peak_far_wide`` tip radii
    wide (:func:`bump_width`; the thumb's, not a long finger's: variant r360's 559, edge-on, where
    the thumb-side bump 1.75 wide is the index's): the thumb's filter slid onto a long finger and
    index..ring's filters, kept off it by the association, are a finger off or on the wall.
    index..ring are reported as None (the thumb stays at its bump); returns whether it acted. The
    tracker then skips the hand model's placement (it would place them around a palm centre the
    turning hand dragged off, see below) and the ``_keep`` re-reports, as on a
    ``wall_thumb_peak_thin`` frame, and with ``wall_thumb_peak_far_reseat`` moves the thumb's filter
    onto the bump (``PointKalman.init``: zero velocity) and looks for the open hand on every frame
    until the tracker restarts (its restart condition met by that flag alone). Colour walls
    segmented by saturation only (it runs inside :func:`thumb_peak`'s branch of the tracker): 0
    calls on 40 grey-wall and dark pool sequences (2455 left views).

    On the real video (s0, main aacd20f) the hand comes back from its edge-on view at 569-577:
    the thumb's filter stayed on the index's tip or on the stacked fingers (it slid there at 558),
    the true thumb is a separate bump 1.66-2.31 palm radii away (2.3-2.7 tip radii wide), the
    index's filter coasts on the wall left of the ring (575: the one real exchange the truth-based
    order check flags), index and middle are placed on the palm or measured on the next finger,
    until the open hand restarts the tracker at 578 (the open-hand check finds the fingers too
    close together before: 3-4 outline peaks). Elsewhere on s0 the thumb's bump lies within 0.6
    palm radii of its filter (33: 0.53, 251: 0.60). With the thumb's filter moved onto its bump
    at 569 (the rule's only frame there), the association gives the index's tip back to the
    index's filter at 570 and every tip is tracked on its own finger at 570-577 (overlays: index
    and middle on or just below their tips, the ring on its distal phalanx); the restart at 578
    comes on the same frame as before, and the track is the same from there on. Moving the filter
    only after two such frames came too late (the index's filter was on the wall by 570: s0 lost
    31, swaps 3). The palm centre is ~60 px too high there (the silhouette match slid up the
    turning hand from 541 on, against a distance-transform plateau steady at y ~ 340): taking the
    plateau instead (where the two disagree by over 0.55 palm radii) kept every tip "tracked" at
    569-577 but each label a finger off and, with no tip lost, delayed the restart: not kept.

    Measured (session 21; ``benchmarks/bench_tracker.py``'s 8 real-video variants, all four / pairs
    / swaps / flex-wrong / lost / placed), key 0 -> 1.2:

    =========  ================================  ================================  ================================
    variant    0 (off)                           1.2, report only                  1.2, wide 2, reseat (default)
    =========  ================================  ================================  ================================
    s0         96.1 / 77.9 / 3 / 40 / 24 / 70    94.8 / 76.8 / 2 / 40 / 32 / 61    96.1 / 77.9 / 2 / 40 / 24 / 61
    s3         86.9 / 72.7 / 11 / 40 / 81 / 72   equal                             equal
    s7         96.1 / 79.0 / 14 / 39 / 24 / 103  equal                             equal
    s11        90.8 / 70.0 / 8 / 43 / 56 / 88    equal                             equal
    s15        80.2 / 68.3 / 10 / 46 / 120 / 79  equal                             equal
    n8s0       86.5 / 67.6 / 9 / 32 / 84 / 49    equal                             equal
    n8s5       94.2 / 63.6 / 21 / 51 / 36 / 70   equal                             equal
    r360       87.8 / 75.0 / 5 / 34 / 76 / 55    87.6 / 74.9 / 5 / 34 / 77 / 54    equal
    =========  ================================  ================================  ================================

    (The report-only column had no width guard: it acted at r360 559 too. Reseating there, at the
    index's bump, put index..ring on the stacked fingers at 561-569: r360 swaps 5 -> 8; the width
    guard keeps it off that frame.) s0's changed frames: 569 (index and ring withheld: the index on
    the palm, wrong; the ring on the stacked fingers' top) and 570-577 (24 points moved from a finger off, the palm or the
    wall onto their own fingers; the model placed 9 fewer). Without the reported-index and palm
    guards (distance only) it also withheld s7 33 (three correct points), s7 576-578, s11 282, n8s0
    282 and r360 477 (a correct index)."""
    q = np.asarray(tr.filters["thumb"].position, float)
    tip = np.asarray(tip, float)
    if float(np.hypot(*(tip - q))) < tr.cfg.wall_thumb_peak_far_r * tr.hand.palm_radius:
        return False
    palm = np.asarray(palm, float)
    if float(np.hypot(*(q - palm))) <= float(np.hypot(*(tip - palm))):
        return False  # the filter nearer the palm than the bump: on the palm, not on a long finger
    p = points.get("index")
    if p is not None and float(np.hypot(*(np.asarray(p, float) - q))) <= tr.hand.radius:
        return False  # the index reported where the thumb's filter is: its own filter holds its tip
    wide = tr.cfg.wall_thumb_peak_far_wide
    if wide > 0 and bump_width(tr, image, tip) < wide:
        return False  # a bump no wider than a long finger's: perhaps the index's (edge-on)
    for k in ("index", "middle", "ring"):
        points[k] = None
    return True
