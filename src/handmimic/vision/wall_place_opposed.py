"""A thumb across the palm left out of wall_model_place's neighbours (``wall_model_place_opposed``).

On the real video (a right hand before a plain grey wall) the thumb crosses the palm in
opposition at 509-528: its tip lies over the middle and ring fingers' bases, among the long
fingers' angles around the palm centre (or the wrist), and the ring is lost there.
:mod:`handmimic.vision.wall_model_place` then refuses to place the ring: its order checks count
the thumb's point with the held fingers, and the thumb out of the open hand's order around the
palm centre or the wrist leaves no order to place by. Yet an opposed thumb says nothing about
where the long fingers are (its open-hand angle is the one part of the model that does not hold;
that is why the model does not place the thumb itself, ``wall_model_place_thumb`` off).

:func:`without_thumb`: where the held long fingers and the little finger's filter (on the hand
mask, at least two) keep the open hand's order among themselves around the palm centre or the
wrist point, and the thumb's reported point added to them breaks that order there, the thumb is
left out of the points the model places from. Only the reported points change (the filters keep
what they hold; the tracker's own path is the same with the key on or off). On a dark background
or a grey wall (every synthetic render) it never runs (the tracker's hook is behind ``_sat_wall``,
as wall_model_place's).

Measured (the real video's 8 variants of ``benchmarks/bench_tracker.py --variants``, all
configurations in lockstep on the same frames, /tmp/s16/real/multi.py), all four / pairs /
order-swapped / flex-wrong / lost frames, off -> on with ``wall_model_place_opposed_wrist``:

=========  ==============================  ==============================
variant    off (default)                   on, _wrist on
=========  ==============================  ==============================
s0         95.8 / 74.9 /  8 / 50 /  26     97.3 / 75.2 / 12 / 50 /  17
s3         86.9 / 71.0 / 15 / 50 /  81     89.3 / 71.7 / 18 / 50 /  66
s7         94.5 / 77.8 / 15 / 39 /  34     96.9 / 78.5 / 15 / 39 /  19
s11        89.5 / 68.4 /  8 / 48 /  64     91.6 / 70.0 /  8 / 48 /  51
s15        79.2 / 67.3 / 11 / 50 / 126     80.4 / 67.3 / 11 / 50 / 119
n8s0       86.2 / 66.5 /  9 / 32 /  86     87.1 / 66.7 /  9 / 32 /  80
n8s5       91.4 / 58.9 / 23 / 56 /  53     95.1 / 62.2 / 23 / 56 /  30
r360       87.6 / 73.0 /  7 / 46 /  77     equal (never acts)
mean       88.9 / 69.7 / 12.0 / 46.4 / 68.4    90.7 / 70.6 / 12.9 / 46.4 / 57.4
=========  ==============================  ==============================

It acts (reported points differ) on 9 / 15 / 15 / 15 / 7 / 6 / 23 / 0 frames: the opposed thumb
(s0 411 509 512-518, s3 video 508-524, n8s0 508-522), and the fists of video 256-282 (s7 s11 s15
n8s5: index and ring placed on the fist). The new swap frames, looked at: s0 515-518 the ring
placed between the middle's filter (on the ring finger) and the little's, beyond the thumb seen
from the wrist (the truth's thumb-ring pair), within 1-1.7 tip radii of the little's and the
middle's points; s3 (video 518-520) the ring placed on the thumb's own tip (the thumb's filter
lies on its body, the little's on the thumb too). Off by the rule. With the thumb kept in the
wrist's order check (``_wrist`` off) it never acts on s0 s3 s15 n8s0 n8s5 r360 (the opposed
thumb breaks the wrist's order too) and on one s11 frame (no check changes).
"""

from __future__ import annotations

import numpy as np

from handmimic.vision.wall_report_order import _in_order

LONG = ("index", "middle", "ring", "little")


def free_thumb(tr, image, palm: np.ndarray, wrist: np.ndarray | None, shown: dict) -> tuple:
    """("thumb",) where the thumb's point in ``shown`` (name -> (2,) px: the points reported this
    frame, thumb..ring, and the little finger's filter) breaks the open hand's order of the held
    long fingers around the palm centre or the wrist (see the module docstring); else ()."""
    t = shown.get("thumb")
    if t is None:
        return ()
    r = tr.hand.radius
    longs = {k: np.asarray(shown[k], float) for k in LONG
             if k in shown and tr._on_hand(image, np.asarray(shown[k], float), r)}
    if len(longs) < 2:
        return ()
    centres = [np.asarray(palm, float)] + ([np.asarray(wrist, float)] if wrist is not None else [])
    for c in centres:
        if _in_order(tr, longs, c) and not _in_order(tr, {**longs, "thumb": np.asarray(t, float)}, c):
            return ("thumb",)
    return ()
