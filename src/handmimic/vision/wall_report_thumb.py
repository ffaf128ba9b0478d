"""A long finger's point on the opposed thumb's withheld (``wall_report_on_thumb_r``; ``refined``, a
colour wall segmented by saturation; reported points only, the filters keep what they hold).

On the real video (a right hand before a plain grey wall) the thumb crosses the palm in
opposition at 509-528, its tip in front of the ring's base. The middle's tip, dim against the
wall and touching the index, gives no candidate from 504; its filter coasts down the middle's
side, takes the ring's tip at 509 and then follows the thumb's tip as it passes in front of the
ring (510-512): from 512 to 525 the view reports the middle on the thumb's tip, 1.4 tip radii from
the thumb's own point, and no ring (lost), while index, middle and ring stand extended. Session
16's ``wall_model_place_opposed`` (the thumb left out of the model's order checks where it breaks
the long fingers' order) then places the ring, but from the middle's wrong point: between it and
the little's filter, on the thumb (new swap frames).

:func:`drop_on_thumb`: index..ring reported within ``wall_report_on_thumb_r`` tip radii of the
reported thumb's point are withheld for :mod:`handmimic.vision.wall_model_place`, where the thumb's
point breaks the open hand's order of the other long fingers (the little's filter included) around
the palm centre or the wrist point (:func:`handmimic.vision.wall_place_opposed.free_thumb`: an
opposed thumb; a pinch of thumb and index keeps the order). The model, with the thumb free
(``wall_model_place_opposed``), places them between the held long fingers; a withheld point it
does not place is reported as before (:func:`handmimic.vision.wall_report_wrist.keep_unplaced`). The thumb keeps its point. On a dark background or a grey
wall (every synthetic render) it never runs (the tracker's hook is behind ``_sat_wall``).

:func:`thumb_side` (``wall_model_place_opposed_side``) then drops the model's places, made with the
thumb free, that lie on the other side of the thumb's point than the reported index seen from the
wrist point: what was left of the opposed pair's new swap frames (s0 517-518, s3 video 518-520: the
truth's thumb-ring pair reversed, the ring placed beyond the thumb).

Measured (``benchmarks/bench_tracker.py --real VIDEO --variants``' 8 variants; both trackers in
lockstep on the same frames, /tmp/s17/real/multi.py), all four / pairs / order-swapped / flex-wrong
/ lost frames, fd5e14f's defaults -> the two keys on with ``wall_model_place_opposed`` and
``_wrist`` (all four the defaults since session 17):

=========  ==============================  ==============================
variant    fd5e14f                         on
=========  ==============================  ==============================
s0         95.8 / 74.9 /  7 / 50 /  26     96.9 / 75.2 /  6 / 50 /  19
s3         86.9 / 71.0 / 14 / 50 /  81     87.7 / 71.2 / 14 / 50 /  76
s7         94.5 / 77.8 / 15 / 39 /  34     96.1 / 78.5 / 15 / 39 /  24
s11        89.5 / 68.4 /  8 / 48 /  64     91.5 / 69.8 /  8 / 48 /  52
s15        79.7 / 67.7 / 10 / 50 / 123     80.2 / 67.7 / 10 / 50 / 120
n8s0       86.3 / 66.7 /  9 / 32 /  85     86.5 / 66.8 /  9 / 32 /  84
n8s5       91.4 / 58.9 / 23 / 56 /  53     95.0 / 62.0 / 23 / 56 /  31
r360       87.6 / 73.0 /  7 / 46 /  77     equal (never acts)
mean       89.0 / 69.8 / 11.6 / 46.4 / 67.9   90.2 / 70.5 / 11.5 / 46.4 / 60.4
=========  ==============================  ==============================

Reported points differ on 11 / 14 / 10 / 14 / 3 / 2 / 22 / 0 frames (s0 278-280 and 514-522; s3
video 278-280 and 513-523; s7 video 265-267 and 509-525; in s11 s15 n8s0 n8s5 the opening fist of
video 256-282, the index by the thumb placed, and n8s5 video 521): s0's swap frame 519 (the truth's
thumb-middle pair) gone; each differing frame a lost frame now tracked or equal in every check. The places are tracked, not accurate: the model puts middle and
ring by angle between the index and the little's filter (on the curled little), so at 514-518 they
lie by the thumb's tip over the ring's base, not on the extended tips above it. Left: s0 523-525
(the little's filter on the thumb's tip too: the ring not placed), 528.
"""

from __future__ import annotations

import numpy as np

from handmimic.vision.wall_place_opposed import free_thumb

LONG = ("index", "middle", "ring")


def drop_on_thumb(tr, image, points: dict, palm: np.ndarray, wrist: np.ndarray | None, little) -> dict:
    """In place: the withholding of the module docstring on ``points`` (name -> (u, v) or None, the
    view's reported points). ``little``: the little's filter (2,) px or None. Returns the withheld
    points, name -> (u, v)."""
    t = points.get("thumb")
    if t is None:
        return {}
    t = np.asarray(t, float)
    lim = tr.cfg.wall_report_on_thumb_r * tr.hand.radius
    near = [k for k in LONG if points.get(k) is not None and float(np.linalg.norm(np.asarray(points[k], float) - t)) < lim]
    if not near:
        return {}
    shown = {k: np.asarray(points[k], float) for k in ("thumb",) + LONG if points.get(k) is not None and k not in near}
    if little is not None:
        shown["little"] = np.asarray(little, float)
    if not free_thumb(tr, image, palm, wrist, shown):
        return {}
    out = {k: points[k] for k in near}
    for k in near:
        points[k] = None
    return out


def thumb_side(placed: dict, shown: dict, free: tuple, wrist) -> dict:
    """``wall_model_place_opposed_side``: of the model's places (name -> (u, v)) made with the thumb
    free (``"thumb" in free``), the long fingers' that lie, seen from the wrist point, on the other
    side of the thumb's reported point than the reported index (or on its ray) are dropped: the
    opposed thumb's tip crosses toward the little, the extended long fingers stand on the index's
    side of it (real video 517-520: the ring placed beyond the thumb from the wrist, the truth's
    thumb-ring pair reversed). ``shown``: the reported points the model placed from, name -> (2,) px.
    Returns the places kept."""
    if "thumb" not in free or wrist is None or "thumb" not in shown or "index" not in shown:
        return placed
    w = np.asarray(wrist, float)

    def ang(p):
        d = np.asarray(p, float) - w
        return float(np.degrees(np.arctan2(d[1], d[0])))

    at = ang(shown["thumb"])
    side = ((ang(shown["index"]) - at + 180.0) % 360.0) - 180.0
    out = {}
    for k, q in placed.items():
        s = ((ang(q) - at + 180.0) % 360.0) - 180.0
        if k == "thumb" or s * side > 0:
            out[k] = q
    return out
