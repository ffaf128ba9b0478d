"""A lost finger reported where the hand model puts it from the held tips (``wall_model_place``).

On the real video (a right hand before a plain grey wall) a finger is lost for whole spans
that no search re-finds: the ring hidden behind its neighbours in a side view (frames
512-528), index and middle stacked edge-on (559-577), middle and ring curled into the fist
seen from the palm side (607-620). :func:`handmimic.vision.wall_fold.knuckles` refuses those
frames on purpose (no gap between the neighbours). Yet the held tips say where the hand is
and how far its fingers are curled, and the open hand at set-up says how the fingers lie
relative to each other.

:func:`place` puts each lost finger (``thumb``..``ring``, the order thumb..little) between its
nearest held neighbours on either side: its angle around the palm centre is the neighbours'
angles now, interpolated by where the finger's open-hand angle lies between theirs (one
neighbour only: that neighbour's angle now plus the open hand's angle between the two); its
distance from the palm centre is its open-hand distance times the mean ratio, now to open, of
the held long neighbours (how far the hand is curled there; 1 with only the thumb). A point
beyond the hand mask's outline on that ray is pulled in to ``wall_model_place_inset`` tip
radii inside it. Only held points on the hand mask count as neighbours (the little finger's
filter drifts off the hand in the fist), at least ``wall_model_place_min_held`` of them; with
``wall_model_place_order`` the held points and the placed one must keep the open hand's order
around the palm centre (:func:`handmimic.vision.wall_fold._between`: a side view's stacked
fingers, a filter on another's tip, leave no order to place by), and with
``wall_model_place_wrist_order`` also around the wrist point, with every point the view
reports (thumb..ring, on the mask or not): a point curled in toward the palm centre between its
neighbours' angles there may lie beyond one of them seen from the wrist. The thumb is placed
only with ``wall_model_place_thumb`` (off): it swings across the palm in opposition, where its
open-hand angle says nothing (real video 451-455, the thumb on the ring's tip).

Measured (``refined``; ``benchmarks/bench_tracker.py --real VIDEO --variants``: the real video's 8
variants), all four / all_four_no_flag_pairs / order-swapped frames / flex-wrong frames, key off ->
on (index..ring placed):

=========  ===========================  ===========================
variant    off                          on (default)
=========  ===========================  ===========================
s0         88.4 / 69.6 / 12 / 50        94.5 / 73.8 / 12 / 50
s3         80.3 / 65.0 / 16 / 50        85.9 / 70.1 / 16 / 50
s7         81.3 / 65.8 / 18 / 39        94.5 / 77.4 / 18 / 39
s11        79.3 / 63.8 / 10 / 48        88.9 / 67.7 / 10 / 48
s15        67.7 / 58.3 / 11 / 48        78.7 / 67.0 / 11 / 50
n8s0       77.0 / 61.8 / 10 / 32        82.3 / 65.9 / 10 / 32
n8s5       86.9 / 57.0 / 23 / 56        90.6 / 58.4 / 23 / 56
r360       81.0 / 68.1 / 10 / 46        87.1 / 72.5 / 10 / 46
mean       80.2 / 63.7 / 13.8 / 46.1    87.8 / 69.1 / 13.8 / 46.4
=========  ===========================  ===========================

The swap frames are the same frames in every variant; s15's two flex-wrong frames (video 254, 258)
are a ring and an index placed on the curled fingers of a closing hand seen from the palm side,
above 0.7 of the open reach from the wrist. Without the wrist-order guard s0 / s11 / r360 gained a
swap frame (a point curled in toward the palm centre, between its neighbours there, beyond one of
them seen from the wrist: s11's video 382); with the thumb placed too, s3 gained two (451-452).
Thread CPU in lockstep (both trackers on the same 621 frames, one process): 19.735 -> 19.779 ms a
frame mean (+0.2 %), 39 frames placed.

Like :mod:`handmimic.vision.wall_fold`, it only reports a point (listed in the view's
``extra["placed"]``): the finger's filter stays lost and its search goes on, so the tracker's
own path is the same with the key on or off; on a dark background or a grey wall (every
synthetic render) it never runs.
"""

from __future__ import annotations

import math

import numpy as np

from handmimic.vision.wall_fold import ORDER, _ang, _between, _wrap, ray_reach

PLACED = ("thumb", "index", "middle", "ring")


def place(tr, image, palm: np.ndarray, pos: dict, wrist: np.ndarray | None = None,
          free: tuple = (), free_wrist: bool = False) -> dict[str, tuple[float, float]]:
    """The model's points for the lost fingers this frame: name -> (u, v) px.

    ``pos``: the points reported this frame for the other fingers, name -> (2,) px (thumb..ring,
    the little finger's filter), lost ones absent; ``wrist``: the wrist point (px), for
    ``wall_model_place_wrist_order``; ``free``: names in ``pos`` left out of the neighbours and
    the palm centre's order check (not placed either; :mod:`handmimic.vision.wall_place_opposed`),
    with ``free_wrist`` out of the wrist's order check too."""
    cfg, hand = tr.cfg, tr.hand
    r = hand.radius
    held = {k: np.asarray(p, float) for k, p in pos.items()
            if k not in free and tr._on_hand(image, np.asarray(p, float), r)}
    if len(held) < cfg.wall_model_place_min_held:
        return {}
    a0 = {k: _ang(hand.tips[k] - hand.palm_centre) for k in ORDER}
    d0 = {k: float(np.linalg.norm(hand.tips[k] - hand.palm_centre)) for k in ORDER}
    now = {k: _ang(p - palm) for k, p in held.items()}
    dn = {k: float(np.linalg.norm(p - palm)) for k, p in held.items()}
    out = {}
    for name in PLACED:
        if name in pos or (name == "thumb" and not cfg.wall_model_place_thumb):
            continue
        i = ORDER.index(name)
        a = next((k for k in reversed(ORDER[:i]) if k in held), None)
        b = next((k for k in ORDER[i + 1:] if k in held), None)
        if a is None and b is None:
            continue
        if a is not None and b is not None:
            span0 = _wrap(a0[b] - a0[a])
            if abs(span0) < 1e-6:
                continue
            t = _wrap(a0[name] - a0[a]) / span0
            ang = now[a] + t * _wrap(now[b] - now[a])
        else:
            k = a if a is not None else b
            ang = now[k] + _wrap(a0[name] - a0[k])
        longs = [k for k in (a, b) if k is not None and k != "thumb"]
        ratio = float(np.mean([dn[k] / max(d0[k], 1e-6) for k in longs])) if longs else 1.0
        ratio = min(max(ratio, 0.0), cfg.wall_model_place_max_ratio)
        dist = ratio * d0[name]
        if cfg.wall_model_place_order and not _between(tr, name, ang, held, palm):
            continue  # the held points out of the open hand's order: which finger is where is unclear
        cast = ray_reach(tr, image, palm, np.array([ang]), d0[name])
        if cast is None:
            continue
        edge = float(cast[0][0]) - cfg.wall_model_place_inset * r
        dist = min(dist, edge)
        if dist <= 0.3 * hand.palm_radius:
            continue  # the ray leaves the hand at once: nowhere to put it
        th = math.radians(ang)
        q = np.array([palm[0] + dist * math.cos(th), palm[1] + dist * math.sin(th)])
        shown = {k: np.asarray(p, float) for k, p in pos.items() if k != "little" and not (free_wrist and k in free)}
        if (cfg.wall_model_place_wrist_order and wrist is not None
                and not _between(tr, name, _ang(q - wrist), shown, wrist)):
            continue  # between its neighbours around the palm centre but not around the wrist
        out[name] = (float(q[0]), float(q[1]))
    return out
