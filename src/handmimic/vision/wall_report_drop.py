"""Reported long-finger points withheld at reporting time on a colour wall.

Two rules, each only on the reported points (the filters keep what they hold, their searches go
on: the tracker's own path is the same with the keys on or off), before
:mod:`handmimic.vision.wall_model_place`, which may then place the finger between its held
neighbours:

* :func:`drop_off_hand` (``wall_report_off_hand_r``, off): a coasting filter over the wall;
* :func:`drop_measured_off_hand` (``wall_report_meas_off_hand_r``, on with ``_keep`` since session 19): a tip
  measured this frame on the wall itself (the wall panel's top edge: real video 510-511 and 526,
  the ring's search taking the edge's corner while the thumb lies across the palm);
* :func:`drop_coincident` (``wall_report_coincide``, ``settled`` since session 18, with
  ``wall_report_coincide_keep``: reported as before where the model places nothing): two
  filters on one tip.

Session 18 (the real video, bench_tracker --real, looked at frame by frame): of main's six swap
frames 314-316 are the thumb-index pinch, the index lost at 311 and re-acquired at 313 on the
middle's tip (both filters within 1 px there; the true index tip under the thumb's); ``settled``
withholds the index and the model places it (swaps 6 -> 3). 454-455 are no exchange of two
fingers: the thumb across the palm is reported on its own knuckle and the ring's point lies on
the thumb's tip where the two touch; the truth's thumb angle is within 9 deg of the index's.
575 is real: the edge-on hand turning open, the middle's point on the index's tip and the
index's filter on the wall beyond the ring (withheld by wall_report_off_order_r, not placed,
kept by its _keep). The loss of the rule: variant s7's 511-513, the middle re-acquired on the
index's tip where the two touch in truth; withheld and placed 80 px off, the pair check's pinch
flag fires (pairs 78.5 -> 78.0 %); nothing in the image tells that touch from the pinch's shift.

Session 19, ``wall_report_meas_off_hand_r`` 1.0 (the real video's 8 variants, /tmp/real2/run.py,
the same rows as ``bench_tracker.py --real VIDEO --variants``; all four % / pairs % / order-swapped /
flex-wrong / lost / placed frames), main 939ad2b -> on -> on with ``wall_report_meas_off_hand_keep``:

=========  =============================  =============================  =============================
variant    main                           on                             on + keep
=========  =============================  =============================  =============================
s0         97.1 / 76.2 /  3 / 50 /  18 / 63  96.3 / 77.9 /  2 / 40 /  23 / 76  97.1 / 77.9 /  3 / 40 /  18 / 76
s3         87.7 / 71.8 / 11 / 50 /  76 / 65  87.5 / 73.5 / 11 / 40 /  77 / 76  87.7 / 73.5 / 11 / 40 /  76 / 76
s7         96.1 / 78.0 / 14 / 39 /  24 / 96  95.6 / 79.0 / 14 / 36 /  27 / 103 96.1 / 79.0 / 14 / 39 /  24 / 103
s11        91.5 / 69.8 /  8 / 48 /  52 / 79  91.0 / 70.7 /  8 / 40 /  55 / 88  91.5 / 70.7 /  8 / 43 /  52 / 88
s15        80.2 / 68.3 / 10 / 46 / 120 / 79  80.0 / 68.3 / 10 / 46 / 121 / 79  equal to main
n8s0       86.5 / 67.3 /  9 / 32 /  84 / 46  85.2 / 67.6 /  9 / 26 /  92 / 49  86.5 / 67.6 /  9 / 32 /  84 / 49
n8s5       95.0 / 62.7 / 21 / 56 /  31 / 54  93.7 / 63.8 / 21 / 43 /  39 / 70  95.0 / 63.8 / 21 / 51 /  31 / 70
r360       87.9 / 74.1 /  5 / 41 /  75 / 47  87.8 / 75.2 /  5 / 33 /  76 / 56  87.9 / 75.2 /  5 / 34 /  75 / 56
=========  =============================  =============================  =============================

s0's changed frames (looked at on overlays): 59-77 the folded index measured on the wall above the
hand (the model places it on the curled finger), 177, 421 and 428 the folded ring on the wall left
of the middle (placed on the curled ring), 420 510 511 526 575 withheld and not placed (510-511 and
526 the ring on the wall panel's top edge, 575 the index on the wall: s0's swap frame 575 gone
without ``_keep``). Every changed point of the other variants checked (n8s0 60 312 514, n8s5 459,
s7 369 606, s11 363, s15 565) was on the wall. With ``_keep`` the unplaced ones come back (no column
worse than main on any variant; the wrong 510/511/526 ring points stay). On by default since session
19: r 1.0 with ``_keep`` (the lead's call: no column worse on any variant, pairs up on 7, flex-wrong down on 6).
On a dark background or a grey wall it never runs (behind ``_sat_wall``; 0 calls on 20 dark and 20
grey-wall pool sequences, /tmp/real2/scan.py).

Measured numbers: vision/config.py's comments of the two keys. On a dark background or a grey
wall (every synthetic render: the stereo pipeline's frames are grey) neither runs.
"""

from __future__ import annotations

import numpy as np


def drop_off_hand(tr, image, points: dict, pos: dict, measured: dict) -> list[str]:
    """In place: index..ring reported at their filter's own position, unmeasured this frame, while
    that filter sits off the hand mask (``tr._off_hand`` > 0: coasting over the wall, not yet
    lost after ``off_hand_frames``) with no skin within ``wall_report_off_hand_r`` tip radii
    (a box: less than 5 % of it on the mask) are reported as None (for
    :mod:`handmimic.vision.wall_model_place`); a point just past the finger's end (a fast move)
    has skin near it and stays. Returns the names dropped."""
    return _drop_far_from_skin(tr, image, points, pos, tr.cfg.wall_report_off_hand_r,
                               lambda k: not (tr.finger_lost.get(k) or measured.get(k) or tr._off_hand.get(k, 0) <= 0))


def drop_measured_off_hand(tr, image, points: dict, pos: dict, measured: dict) -> list[str]:
    """In place: index..ring reported at their filter's own position, measured this frame, with
    no skin within ``wall_report_meas_off_hand_r`` tip radii of it (a box: less than 5 % of it on
    the hand mask) are reported as None (for :mod:`handmimic.vision.wall_model_place`). A
    fingertip's candidate lies at its finger's end, so the box around it holds the finger; one on
    the wall holds none. The real video (a right hand before a grey wall with a darker panel):
    at 510-511 and 526 the ring's candidate is the panel's top edge, 60-120 px from any finger,
    while the thumb lies across the palm and the ring stands short behind it; the filter then
    goes off the hand (lost at 512 by ``off_hand_frames``). Returns the names dropped."""
    return _drop_far_from_skin(tr, image, points, pos, tr.cfg.wall_report_meas_off_hand_r,
                               lambda k: bool(measured.get(k)))


def _drop_far_from_skin(tr, image, points: dict, pos: dict, radius_r: float, eligible) -> list[str]:
    """The two rules' shared step: each of index..ring that ``eligible(name)`` admits, reported at
    its filter's own point (another mechanism's point, e.g. wall_open_labels', is left alone),
    with less than 5 % of the box of half-side ``radius_r`` tip radii around that point on the hand
    mask, is set to None. Returns the names dropped."""
    out = []
    r = tr.hand.radius
    for k in ("index", "middle", "ring"):
        p = points.get(k)
        if p is None or not eligible(k):
            continue
        if abs(p[0] - float(pos[k][0])) > 1e-6 or abs(p[1] - float(pos[k][1])) > 1e-6:
            continue  # another mechanism put it (wall_open_labels): not the filter's own point
        if _skin_frac(tr, image, pos[k], radius_r * r) >= 0.05:
            continue
        points[k] = None
        out.append(k)
    return out


def _skin_frac(tr, image, p, half: float) -> float:
    """The share of the hand mask in a box of ``half`` px around ``p`` (px)."""
    from handmimic.vision.segment import hand_mask

    h, w = tr._shape
    q = max(1, int(round(half)))
    x, y = int(round(float(p[0]))), int(round(float(p[1])))
    x0, y0, x1, y1 = max(0, x - q), max(0, y - q), min(w, x + q + 1), min(h, y + q + 1)
    if x1 <= x0 or y1 <= y0:
        return 0.0
    return float(hand_mask(image, tr.bg, (x0, y0, x1, y1), tr.hand.polarity).mean()) / 255.0


RECENT_FRAMES = 30  # wall_report_coincide "recent" / "settled": a re-acquisition this recent (frames)


def drop_coincident(tr, points: dict, pos: dict, palm: np.ndarray) -> list[str]:
    """In place: of two of index..ring reported at their filters' own positions within
    ``merge_dist_r`` tip radii of each other, one is reported as None (for
    :mod:`handmimic.vision.wall_model_place`), by ``wall_report_coincide``:

    * ``recent``: the one re-acquired within the last RECENT_FRAMES frames and later than the
      other (re-acquired on the other's tip: the real video's 313-316, the lost index on the
      middle's tip in the pinch);
    * ``settled``: as ``recent``, and only where the other filter was itself not re-acquired within
      the last RECENT_FRAMES frames (it has held its tip since: the pinch at 313, the middle's
      last re-acquisition at 131). Where both came back recently neither is trusted over the other
      and both are kept: at 124 the ring, lost at 107, came back on its own tip, where the
      middle's filter, re-acquired at 107 on the ring's tip, sat (the middle folded in truth);
      ``recent`` withheld the ring there, though the ring was the one on its own tip;
    * ``angle``: the one whose open-hand direction from the palm centre, turned by the hand's
      turn estimate, lies farther from the point's direction, by at least a quarter of the
      open hand's angle between the two fingers.

    Returns the names dropped."""
    from handmimic.vision.wall_open_labels import _ang, _wrap

    cfg, hand = tr.cfg, tr.hand
    lim = cfg.merge_dist_r * hand.radius
    re = getattr(tr, "_reacquired", {})
    own = [k for k in ("index", "middle", "ring") if points.get(k) is not None and not tr.finger_lost.get(k)
           and abs(points[k][0] - float(pos[k][0])) <= 1e-6 and abs(points[k][1] - float(pos[k][1])) <= 1e-6]
    out = []
    for i, a in enumerate(own):
        for b in own[i + 1:]:
            if a in out or b in out:
                continue
            pa, pb = np.asarray(pos[a], float), np.asarray(pos[b], float)
            if float(np.hypot(*(pa - pb))) >= lim:
                continue
            if cfg.wall_report_coincide in ("recent", "settled"):
                fa, fb = re.get(a, -10**9), re.get(b, -10**9)
                if fa == fb:
                    continue
                late = a if fa > fb else b
                if tr.frame - re[late] > RECENT_FRAMES:
                    continue
                if cfg.wall_report_coincide == "settled" and tr.frame - min(fa, fb) <= RECENT_FRAMES:
                    continue  # the other came back recently too: neither is the settled one
            else:
                at = _ang(0.5 * (pa + pb) - np.asarray(palm, float))
                turn = float(getattr(tr, "_turn_est", 0.0) or 0.0)
                e = {k: _ang(hand.tips[k] - hand.palm_centre) + turn for k in (a, b)}
                dev = {k: abs(_wrap(at - e[k])) for k in (a, b)}
                span = abs(_wrap(e[a] - e[b]))
                if abs(dev[a] - dev[b]) < 0.25 * span:
                    continue
                late = a if dev[a] > dev[b] else b
            points[late] = None
            out.append(late)
    return out
