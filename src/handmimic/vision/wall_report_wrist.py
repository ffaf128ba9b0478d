"""A long finger's point on the wrist's side of the palm centre withheld (``wall_report_wrist_side_r``).

On the real video (a right hand before a plain grey wall) a long finger's filter is left behind
on the palm's lower part or the forearm's edge when the hand moves fast or turns: the index's at
the fist's opening (video 270-282, 0.8-1.0 palm radii below the palm centre toward the wrist;
282 is an order-swap frame once the fingers are extended), the index at the edge-on turn from
start 15 (video 550-557, up to 1.7 palm radii: five swap frames), the ring from start 3 (video
561-565). No fingertip of index..ring lies there: extended it is beyond the palm centre, curled
into the fist it rests on the palm's upper half.

:func:`drop_wrist_side`: index..ring reported points whose offset from the palm centre along the
palm-centre-to-wrist direction exceeds ``wall_report_wrist_side_r`` palm radii are reported as
None (:mod:`handmimic.vision.wall_model_place` may then place them between their held
neighbours). Only the reported points change (the filters keep what they hold, their searches
go on: the tracker's own path is the same with the key on or off). On a dark background or a grey
wall (every synthetic render: the stereo pipeline's frames are grey) it never runs (the tracker's
hook is behind ``_sat_wall``).

With ``wall_report_wrist_side_keep`` (on) a withheld point the model does not place is reported
as before: the rule then changes only frames where the model places the finger.

Measured (the real video's 8 variants of ``benchmarks/bench_tracker.py --variants``, all
configurations in lockstep on the same frames, /tmp/s16/real/multi.py), all four / pairs /
order-swapped / flex-wrong / lost frames, off -> 0.75 (default):

=========  ==============================  ==============================
variant    off                             0.75 (default)
=========  ==============================  ==============================
s0         95.8 / 74.9 /  8 / 50 /  26     95.8 / 74.9 /  7 / 50 /  26
s3         86.9 / 71.0 / 15 / 50 /  81     86.9 / 71.0 / 14 / 50 /  81
s15        79.2 / 67.3 / 11 / 50 / 126     79.7 / 67.7 / 10 / 50 / 123
n8s0       86.2 / 66.5 /  9 / 32 /  86     86.3 / 66.7 /  9 / 32 /  85
s7 s11 n8s5 r360                           equal (never act)
=========  ==============================  ==============================

Acts (reported points differ) on s0 281-282, s3 video 281-282 and 561-564, s15 video 553-555,
n8s0 261; every one looked at or checked: the index (s3: the ring, the palm centre sliding down the
forearm at the edge-on turn) placed back between its neighbours near the palm, the swap frames
282 (s0, s3) and 555 (s15) gone; s0's placed index lies by the middle's point on the palm, not
on the blurred extended index (tracked, not accurate). 0.5: s15 swaps 11 -> 12 (the index placed
out of order at video 551-552), otherwise as 0.75. Without keep (0.5): s0 lost 26 -> 35 (270-280,
the fist's index not placed).
"""

from __future__ import annotations

import numpy as np

LONG = ("index", "middle", "ring")


def drop_wrist_side(tr, points: dict, palm: np.ndarray, wrist: np.ndarray) -> dict:
    """In place: index..ring points more than ``wall_report_wrist_side_r`` palm radii from the palm
    centre toward the wrist point are reported as None. Returns the dropped points, name -> (u, v)."""
    palm = np.asarray(palm, float)
    d = np.asarray(wrist, float) - palm
    n = float(np.hypot(*d))
    if n < 1.0:
        return {}
    u = d / n
    lim = tr.cfg.wall_report_wrist_side_r * tr.hand.palm_radius
    out = {}
    for k in LONG:
        p = points.get(k)
        if p is not None and float(np.dot(np.asarray(p, float) - palm, u)) > lim:
            points[k] = None
            out[k] = p
    return out


def keep_unplaced(points: dict, dropped: dict, placed: dict) -> list[str]:
    """In place (``wall_report_wrist_side_keep``; also :mod:`handmimic.vision.wall_report_thumb`'s withheld
    points): each point in ``dropped`` (name -> (u, v)) that :mod:`handmimic.vision.wall_model_place` did not
    place is reported as before. Returns those names."""
    out = [k for k in dropped if k not in placed]
    for k in out:
        points[k] = dropped[k]
    return out
