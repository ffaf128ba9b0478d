"""A long finger's point off the hand and out of the fingers' order withheld at reporting time
(``wall_report_off_order_r``).

On the real video (a right hand before a plain grey wall) the index's filter coasts on the wall
beside the little finger while the hand turns from edge-on to open (frames 570-575): its point
lies off the hand mask and on the far side of the ring's tip from the thumb, an order swap of the
bench's check. Session 14's ``wall_report_off_hand_r`` (vision/wall_report_drop.py) withholds
coasting filters off the hand and costs lost frames where a lagging filter sits just past its own
finger's end; this rule asks for both signs of a filter on the wrong place: the point has no
skin within ``wall_report_off_order_r`` tip radii (a box: less than 5 % of it on the mask) and
it breaks the open hand's thumb..little order around the palm centre with the other reported
points that lie on the mask (the little finger's filter included), which are in order among
themselves. The point is then reported as None, for :mod:`handmimic.vision.wall_model_place`.

With ``wall_report_off_order_keep`` (on) a withheld point that
:mod:`handmimic.vision.wall_model_place` does not place is reported as before (the frame stays a
swap rather than becoming a lost one).

Measured (``refined``; the real video's 8 variants of ``benchmarks/bench_tracker.py --variants``),
all four / pairs / order-swapped / flex-wrong / lost frames, key 0 -> 0.5 with keep (default):

=========  ==============================  ==============================
variant    off                             on (default)
=========  ==============================  ==============================
s0         95.2 / 74.4 / 12 / 50 / 30      95.8 / 74.9 /  8 / 50 / 26
s3         86.7 / 70.9 / 16 / 50 / 82      86.9 / 71.0 / 15 / 50 / 81
s7         94.5 / 77.4 / 18 / 39 / 34      94.5 / 77.9 / 15 / 39 / 34
s11        89.5 / 68.4 /  9 / 48 / 64      89.5 / 68.4 /  8 / 48 / 64
s15        79.0 / 67.2 / 11 / 50 / 127     79.2 / 67.3 / 11 / 50 / 126
n8s0       86.0 / 66.3 /  9 / 32 / 87      86.2 / 66.5 /  9 / 32 / 86
n8s5       91.4 / 58.9 / 23 / 56 / 53      equal
r360       87.6 / 72.9 /  7 / 46 / 77      equal
mean       88.74 / 69.55 / 13.1 / 46.4 / 69.25   88.88 / 69.73 / 12.0 / 46.4 / 68.4
=========  ==============================  ==============================

Swap frames gone (variant's own frame numbers): s0 558 570 571 574, s3 379, s7 305 562 596, s11
301; none new. s0's acted frames looked at: 558 (index and middle on the wall above the edge-on
stack), 570 571 574 (the index's filter on the wall left of the little finger; index and middle
then placed between the thumb and the ring, in the V above the palm centre: tracked for the
bench, not on the fingers), 575 (the index on the ring's ray from the palm centre, out of order
only around the wrist; the model does not place it, kept: still a swap). Without keep: swaps
mean 11.6 (s0 7, s7 14, s15 10) but lost s7 34 -> 35 (video 568, index and ring withheld and
nothing placed) and s0 30 -> 29. Around the palm centre only (no wrist check), s0: swaps 12 -> 8,
lost 28 (without keep).

Only the reported points change (the filters keep what they hold and their searches go on: the
tracker's own path is the same with the key on or off). On a dark background or a grey wall
(every synthetic render: the stereo pipeline's frames are grey) it never runs: the tests patch it
to raise on a grey wall render, and a scan of the left views of /tmp/pool s0, /tmp/pool_wall s0,
/tmp/pool_off s0 and /tmp/pool_walloff s3 (all 17 movements, 4115 frames; session 15) called it 0
times. In lockstep over the real video from frame 0 (both trackers on the same frames) the filters'
positions are equal on all 621 frames and thread CPU is 18.02 -> 17.93 ms a frame mean (noise).
"""

from __future__ import annotations

import numpy as np

from handmimic.vision.wall_fold import ORDER, _ang, _wrap
from handmimic.vision.wall_report_drop import _skin_frac

LONG = ("index", "middle", "ring")


def _in_order(tr, pts: dict, palm: np.ndarray) -> bool:
    """Do the points (name -> (2,) px) keep the open hand's order around the palm centre?"""
    h = tr.hand
    names = [k for k in ORDER if k in pts]
    a0 = {k: _ang(h.tips[k] - h.palm_centre) for k in names}
    now = {k: _ang(np.asarray(pts[k], float) - palm) for k in names}
    return all(_wrap(now[y] - now[x]) * _wrap(a0[y] - a0[x]) > 0 for x, y in zip(names[:-1], names[1:]))


def drop_off_order(tr, image, points: dict, pos: dict, palm: np.ndarray, little=None,
                   wrist: np.ndarray | None = None) -> list[str]:
    """In place: index..ring reported at their filter's own position with no skin within
    ``wall_report_off_order_r`` tip radii, out of order with the other reported points on the
    hand mask (in order among themselves), are reported as None. ``little``: the little finger's
    filter (px) or None. Returns the names dropped."""
    r = tr.hand.radius
    half = tr.cfg.wall_report_off_order_r * r
    palm = np.asarray(palm, float)
    cand = {}
    for k, p in points.items():
        if k in ORDER and p is not None:
            cand[k] = np.asarray(p, float)
    if little is not None:
        cand["little"] = np.asarray(little, float)
    off: dict = {}

    def is_off(k):
        if k not in off:
            off[k] = _skin_frac(tr, image, cand[k], half) < 0.05
        return off[k]

    own = [k for k in LONG if points.get(k) is not None and not tr.finger_lost.get(k)
           and abs(points[k][0] - float(pos[k][0])) <= 1e-6 and abs(points[k][1] - float(pos[k][1])) <= 1e-6]
    if not any(is_off(k) for k in own):  # (the others' masks only where a long finger is off the hand)
        return []
    out = []
    for k in LONG:
        if k not in own or not is_off(k):
            continue  # (not own: another mechanism put it, wall_open_labels)
        on = {j: q for j, q in cand.items() if j != k and j not in out and not is_off(j)}
        if len(on) < 2:
            continue
        centres = [palm] + ([np.asarray(wrist, float)] if wrist is not None and tr.cfg.wall_report_off_order_wrist else [])
        if not any(_in_order(tr, on, c) and not _in_order(tr, {**on, k: cand[k]}, c) for c in centres):
            continue
        points[k] = None
        out.append(k)
    return out


def keep_unplaced(points: dict, dropped: list[str], placed: dict, pos: dict) -> list[str]:
    """In place (``wall_report_off_order_keep``): each name in ``dropped`` that
    :mod:`handmimic.vision.wall_model_place` did not place (not in ``placed``) is reported at its
    filter's point ``pos[name]`` again. Returns those names."""
    out = [k for k in dropped if k not in placed]
    for k in out:
        points[k] = (float(pos[k][0]), float(pos[k][1]))
    return out
