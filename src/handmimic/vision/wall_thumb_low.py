"""The edge-on hand's thumb looked for from a palm centre nearer the wrist (``wall_thumb_peak_low_r``).

On the real video (a right hand before a plain grey wall) the hand turns edge-on at 556-577:
index..little stack into one bump of the outline, the thumb sticks out as its own.
:mod:`handmimic.vision.wall_thumb_peak` reports the thumb at that bump, but from 563 the
tracker's palm centre slides up to the thumb's base (the palm seen edge-on is a thin strip; the
wrist filter follows the centre by the open hand's offset): seen from there the thumb's bump
is 2.5-4.3 tip radii tall (below ``wall_thumb_peak_min_reach``) or no bump at all (570-574), the
thumb is reported on the stacked fingers, and :mod:`handmimic.vision.wall_model_place` refuses to
place index and middle (the thumb's point lies among the long fingers, out of order).

:func:`thumb_peak_low`: where ``thumb_peak`` finds nothing and one of index..ring goes
unreported, the same check from the palm centre moved ``wall_thumb_peak_low_r`` palm radii
toward the wrist point (the wrist point moved with it, so that the rays' span keeps its
direction). Where it finds the thumb, ``wall_model_place`` places from that centre too. Only
the reported points change (the filters keep what they hold: the tracker's own path is the
same with the key on or off); the view's ``extra["thumb_low"]`` marks the frame. On a dark
background or a grey wall (every synthetic render: the stereo pipeline's frames are grey, and
``classify_background`` segments only colour frames by saturation) it never runs.

Measured (``refined``; the real video's 8 variants of ``benchmarks/bench_tracker.py --variants``,
/tmp/s14/real/dump.py: the same rows), all four / pairs / order-swapped / flex-wrong / lost
frames, key 0 -> 1.0:

=========  ==============================  ==============================
variant    off                             on (default, 1.0)
=========  ==============================  ==============================
s0         94.8 / 74.1 / 12 / 50 / 32      95.2 / 74.4 / 12 / 50 / 30
s3         86.7 / 70.9 / 16 / 50 / 82      equal
s7         94.5 / 77.4 / 18 / 39 / 34      equal
s11        89.5 / 68.4 /  9 / 48 / 64      equal
s15        79.0 / 67.2 / 11 / 50 / 127     equal
n8s0       86.0 / 66.3 /  9 / 32 / 87      equal
n8s5       91.4 / 58.9 / 23 / 56 / 53      equal
r360       87.6 / 72.9 /  7 / 46 / 77      equal
mean       88.70 / 69.51 / 13.1 / 46.4 / 69.5   88.74 / 69.55 / 13.1 / 46.4 / 69.25
=========  ==============================  ==============================

Every frame it acts on was looked at: s0 563 564 566 569-574 (the thumb from the stacked
fingers to its own tip; index and middle placed at 564 566 572 573 between the thumb and the
ring, near the palm: in the V between the thumb and the stack, not on the stack, so they are
tracked in the bench's sense but not accurately), s7 570 (the same), and s7 159 176, s11 159
176 381, s15 158 163 171, n8s0 155, r360 165 327 (the thumb, already on the thumb, moved a few
px to its end: no check changes). 0.5 / 0.75 / 1.5 / 2.0 act on 9 / 10 / 6 / 0 frames of s0.
Cost: a second ray cast on the frames where it is tried (s0 61 of 621, n8s0 95); thread CPU not
measured in lockstep. Left: 565, 567-568 (no bump from either centre), 570-571 and 574-575 (the
index's filter coasts on the wall left of the stack, reported: the swap frames there;
``wall_report_off_hand_r`` withholds it, off).
"""

from __future__ import annotations

import numpy as np

from handmimic.vision import wall_thumb_peak


def thumb_peak_low(tr, image, palm: np.ndarray, wrist: np.ndarray, shown: dict):
    """:func:`handmimic.vision.wall_thumb_peak.thumb_peak` from the palm centre moved
    ``wall_thumb_peak_low_r`` palm radii toward the wrist point (the wrist moved with it), or
    None; else (the tip, the moved palm centre, the moved wrist). Only while one of index..ring goes unreported (an edge-on hand's lost fingers)."""
    cfg = tr.cfg
    if cfg.wall_thumb_peak_low_r <= 0 or all(k in shown for k in ("index", "middle", "ring")):
        return None
    palm = np.asarray(palm, float)
    wrist = np.asarray(wrist, float)
    d = wrist - palm
    n = float(np.hypot(*d))
    if n < 1.0:
        return None
    shift = cfg.wall_thumb_peak_low_r * tr.hand.palm_radius * d / n
    tip = wall_thumb_peak.thumb_peak(tr, image, palm + shift, wrist + shift, shown)
    return None if tip is None else (tip, palm + shift, wrist + shift)

