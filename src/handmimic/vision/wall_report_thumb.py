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
does not place is reported as before. The thumb keeps its point. On a dark background or a grey
wall (every synthetic render) it never runs (the tracker's hook is behind ``_sat_wall``). Numbers
in config.py.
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


def keep_unplaced(points: dict, dropped: dict, placed: dict) -> list[str]:
    """In place: each withheld point the model did not place is reported as before. Returns those names."""
    out = [k for k in dropped if k not in placed]
    for k in out:
        points[k] = dropped[k]
    return out
