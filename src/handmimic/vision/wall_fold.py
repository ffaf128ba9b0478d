"""A lost folded finger's knuckle on a colour wall (``refined``, ``wall_finger_fold``).

On the real video (a right hand before a plain grey wall) a finger that folds over the palm
is lost: its tip leaves the hand's outline and lies on the back of the hand, where the
saturation mask shows nothing of it (index frames 58-78, the middle 104-123 with the ring
lost in its stead, the ring 153-176, middle and ring in the closing fist 606-620). What the
outline does show is the folded finger's knuckle: a rounded end of the outline in the gap
between its two neighbours, about half the open finger's reach from the palm centre.

:func:`knuckles` finds it by rays from the palm centre over the hand mask, across the finger's
sector (its open-hand angle turned with the hand, ``wall_finger_fold_half`` finger spacings
either side, or ``wall_finger_fold_side`` of the open gap to that side's neighbour where wider: the
index's thumb side, less ``wall_finger_fold_clear`` spacings around each held neighbour's angle): the
ray whose run of mask from the palm centre reaches farthest between the valleys that end the two
neighbours' flanks (each walked in from the sector's end while the reach falls), kept when that reach lies within
``wall_finger_fold_lo`` .. ``wall_finger_fold_hi`` of the open hand's palm-to-tip distance
(a folded finger: an extended one is the re-acquisition's job) and stands out by at least
``wall_finger_fold_bump`` tip radii over the higher valley (a rounded end, not a
neighbour's flank). The point reported is ``wall_finger_fold_inset`` tip radii inside the
outline along that ray.

Guards: the knuckle keeps the thumb..little order with every finger reported this frame, and
those keep it among themselves (``wall_finger_fold_between``: a side view's stacked fingers);
the two neighbours' angle around the palm centre is at least ``wall_finger_fold_gap`` of the
open hand's; no reported point within ``wall_finger_fold_apart`` tip radii. With
``wall_finger_fold_valley`` (off) a sector without a rounded end whose whole reach is below
``wall_finger_fold_hi`` gives its ray at the finger's open-hand angle (the folded finger's base:
the ring folding across the palm in 153-176, whose outline shows only the gap's low point).

Measured (the real video, ``benchmarks/bench_tracker.py --real`` and the 8 variants of session
5: starts 0, 3, 7, 11, 15; noise 8 from 0 and 5; 640x360), all four / all_four_no_flag_pairs /
order-swapped frames:

=================  ======================  ================================
version            frame 0                 8-variant mean
=================  ======================  ================================
off                81.6 / 64.7 / 19        74.4 / 60.4 / 26.9
on (default)       88.2 / 68.3 / 19        78.6 / 62.2 / 26.9
on + valley        90.7 / 70.2 / 19        82.4 / 64.8 / 27.4
=================  ======================  ================================

On, every variant's all four and pairs rise and its swap frames are the same frames; flex-wrong
+0-2 frames a variant (a knuckle point above 0.7 of the open reach from the wrist). The valley
mode adds 1-2 swap frames in 4 variants (the pinch of 314-325, where the other fingers' labels
are shifted by one, and 551-554) and pinch-apart frames (start 11: 34 -> 65), so it stays off.
Before the order guard the rounded-end mode added swaps in a side view (518-520, start 3:
18 -> 21). Frames still lost: the ring under the thumb's touch (410-430, extended: no knuckle),
the side views (512-528, 559-577) and the closing fist (606-620, no gap between neighbours).
The sector, reach and bump keys were set on this one video (no other real wall video here).

Like :func:`handmimic.vision.thumb.wall_fold`, it only reports a point: the finger's filter stays
lost and its generic search goes on, so the tracker's path (which filter holds which tip, when
the hand is searched for again) is the same with the key on or off; on a dark background or a
grey wall it never runs.
"""

from __future__ import annotations

import math

import numpy as np

from handmimic.vision.segment import hand_mask

ORDER = ("thumb", "index", "middle", "ring", "little")


def _ang(v: np.ndarray) -> float:
    return math.degrees(math.atan2(float(v[1]), float(v[0])))


def _wrap(a: float) -> float:
    return (a + 180.0) % 360.0 - 180.0


def profile(tr, image, palm: np.ndarray, name: str, pos: dict):
    """The rays of ``name``'s sector: (angles deg, reach px, the sector's open reach px) or None."""
    cfg, hand = tr.cfg, tr.hand
    turn = tr._turn_est or 0.0
    a0 = {k: _ang(hand.tips[k] - hand.palm_centre) for k in ORDER}
    fingers = ("index", "middle", "ring", "little")
    gaps = [abs(_wrap(a0[b] - a0[a])) for a, b in zip(fingers[:-1], fingers[1:])]
    sp = float(np.mean(gaps))
    if sp < 1.0:
        return None
    centre = a0[name] + turn
    i = ORDER.index(name)
    # each side: half a spacing's share, or wall_finger_fold_side of the open gap to that side's
    # neighbour where it is wider (the index's thumb side)
    side = {k: max(cfg.wall_finger_fold_half * sp, cfg.wall_finger_fold_side * abs(_wrap(a0[k] - a0[name])))
            * (1.0 if _wrap(a0[k] - a0[name]) > 0 else -1.0) for k in (ORDER[i - 1], ORDER[i + 1])}
    lo, hi = min(side.values()), max(side.values())
    angs = np.arange(lo, hi + 1e-9, 1.0)
    keep = np.ones(len(angs), bool)
    for k in (ORDER[i - 1], ORDER[i + 1]):
        if k not in pos:
            continue
        ak = _wrap(_ang(pos[k] - palm) - centre)
        keep &= np.abs(angs - ak) > cfg.wall_finger_fold_clear * sp
    if not keep.any():
        return None
    # the sector's kept rays: one run only (the side beyond a neighbour is that one's)
    idx = np.nonzero(keep)[0]
    runs = np.split(idx, np.nonzero(np.diff(idx) > 1)[0] + 1)
    run = min(runs, key=lambda r_: float(np.min(np.abs(angs[r_]))))
    angs = angs[run]
    reach0 = float(np.linalg.norm(hand.tips[name] - hand.palm_centre))
    cast = ray_reach(tr, image, palm, angs + centre, reach0)
    if cast is None:
        return None
    return angs + centre, cast[0], reach0


def ray_reach(tr, image, palm: np.ndarray, dirs: np.ndarray, far: float):
    """Rays from the palm centre ``palm`` (px) in the image directions ``dirs`` (deg), from 0.3 palm
    radii out to 1.3 ``far`` px, over the hand mask of the box they span: (each ray's reach px, the
    run of mask from its start that its first gap ends; the boolean mask; the box's origin (x0, y0))
    or None where the box leaves the image."""
    hand = tr.hand
    H, W = tr._shape
    e = 1.3 * far + 2.0
    x0, y0 = int(max(0, palm[0] - e)), int(max(0, palm[1] - e))
    x1, y1 = int(min(W, palm[0] + e + 1)), int(min(H, palm[1] + e + 1))
    if x1 - x0 < 4 or y1 - y0 < 4:
        return None
    m = hand_mask(image, tr.bg, (x0, y0, x1, y1), hand.polarity) > 0
    ts = np.arange(0.3 * hand.palm_radius, 1.3 * far, 1.0)
    th = np.radians(dirs)
    u = palm[0] - x0 + np.cos(th)[:, None] * ts[None, :]
    v = palm[1] - y0 + np.sin(th)[:, None] * ts[None, :]
    ui, vi = np.round(u).astype(int), np.round(v).astype(int)
    inside = (ui >= 0) & (vi >= 0) & (ui < m.shape[1]) & (vi < m.shape[0])
    on = np.zeros(ui.shape, bool)
    on[inside] = m[vi[inside], ui[inside]]
    first_off = np.where((~on).any(axis=1), np.argmax(~on, axis=1), len(ts))
    reach = np.where(first_off > 0, ts[np.maximum(first_off - 1, 0)], 0.0)
    return reach, m, (x0, y0)


def _smooth(x: np.ndarray) -> np.ndarray:
    """A 3-ray running median (a ray through a notch of the mask is one ray)."""
    y = x.copy()
    y[1:-1] = np.median(np.stack([x[:-2], x[1:-1], x[2:]]), axis=0)
    return y


def _valleys(x: np.ndarray) -> tuple[int, int]:
    """The ends of the sector's flanks: from each end inward while the reach does not rise (a
    neighbour's side falling into the gap), the first ray where it rises again."""
    a = 0
    while a + 1 < len(x) and x[a + 1] <= x[a]:
        a += 1
    b = len(x) - 1
    while b - 1 > 0 and x[b - 1] <= x[b]:
        b -= 1
    return a, b


def _bump(reach: np.ndarray) -> int | None:
    """The ray of the farthest reach between the two flanks' valleys, or None (no bump)."""
    a, b = _valleys(_smooth(reach))
    if b - a < 2:
        return None
    return a + 1 + int(np.argmax(reach[a + 1:b]))


def knuckles(tr, image, palm: np.ndarray, pos: dict) -> dict[str, tuple[float, float]]:
    """The points reported for the lost folded fingers (index..ring) this frame: name -> (u, v) px.

    ``pos``: the points reported for the other fingers this frame, name -> (2,) px (thumb..ring
    as the view reports them, the thumb's folded hold included; the little finger's filter),
    lost ones absent."""
    cfg, hand = tr.cfg, tr.hand
    r = hand.radius
    out = {}
    for name in ("index", "middle", "ring"):
        if not tr.finger_lost.get(name, False):
            continue
        p = profile(tr, image, palm, name, pos)
        if p is None:
            continue
        angs, reach, reach0 = p
        if len(angs) < 5:
            continue
        j = _bump(reach)
        if j is not None:
            a_, b_ = _valleys(_smooth(reach))
            if float(reach[j]) - max(float(reach[a_]), float(reach[b_])) < cfg.wall_finger_fold_bump * r:
                j = None
        if j is None and cfg.wall_finger_fold_valley and float(reach.max()) <= cfg.wall_finger_fold_hi * reach0:
            # no rounded end: the whole gap low, the folded finger's base (its knuckle seen from
            # above); the ray nearest the open-hand angle turned with the hand
            j = int(np.argmin(np.abs(_wrap_arr(angs - centre_of(tr, name)))))
        if j is None:
            continue
        top = float(reach[j])
        if not (cfg.wall_finger_fold_lo * reach0 <= top <= cfg.wall_finger_fold_hi * reach0):
            continue
        if cfg.wall_finger_fold_between and not _between(tr, name, float(angs[j]), pos, palm):
            continue
        if cfg.wall_finger_fold_gap > 0 and not _gap_open(tr, name, pos, palm, cfg.wall_finger_fold_gap):
            continue
        t = top - cfg.wall_finger_fold_inset * r
        a = math.radians(float(angs[j]))
        q = np.array([palm[0] + t * math.cos(a), palm[1] + t * math.sin(a)])
        taken = list(pos.values()) + [np.array(v) for v in out.values()]
        if any(float(np.linalg.norm(q - p_)) < cfg.wall_finger_fold_apart * r for p_ in taken):
            continue  # on a held tip or another lost finger's knuckle: whose it is is unclear
        out[name] = (float(q[0]), float(q[1]))
    return out


def _between(tr, name: str, ang: float, pos: dict, palm: np.ndarray) -> bool:
    """Does the ray at ``ang`` (deg) keep the fingers' order around the palm centre with every
    held finger (``wall_finger_fold_between``), and are the held fingers in order among
    themselves? Each held finger must lie on the side of the knuckle it has in the open hand;
    held fingers out of order (a side view's stacked fingers, a filter on another's tip: frames
    518-520 and 551-554 of the real video from starts 3 and 15) leave no knuckle to name."""
    h = tr.hand
    a0 = {k: _ang(h.tips[k] - h.palm_centre) for k in ORDER}
    held = [k for k in ORDER if k != name and k in pos]
    now = {k: _ang(pos[k] - palm) for k in held}
    now[name] = ang
    names = [k for k in ORDER if k in now]
    for x, y in zip(names[:-1], names[1:]):  # neighbours in the thumb..little order
        if _wrap(now[y] - now[x]) * _wrap(a0[y] - a0[x]) <= 0:
            return False
    return True


def _gap_open(tr, name: str, pos: dict, palm: np.ndarray, frac: float) -> bool:
    """Is the angle between ``name``'s two held neighbours around the palm centre at least
    ``frac`` of the open hand's (``wall_finger_fold_gap``)? A folded finger leaves its
    neighbours where they were; a gap shrunk to one finger's is a side view (the fingers
    stacked, frames 513-520 and 551-554 of the real video) or a neighbour's filter on this
    finger's tip (the middle's on the ring's in 104-123, the pinch's shift by one in 314-325),
    where the outline's low point is no folded finger's knuckle. True when a neighbour is lost."""
    i = ORDER.index(name)
    a, b = ORDER[i - 1], ORDER[i + 1]
    if any(k not in pos for k in (a, b)):
        return True
    now = abs(_wrap(_ang(pos[a] - palm) - _ang(pos[b] - palm)))
    h = tr.hand
    open_ = abs(_wrap(_ang(h.tips[a] - h.palm_centre) - _ang(h.tips[b] - h.palm_centre)))
    return now >= frac * open_


def _wrap_arr(a: np.ndarray) -> np.ndarray:
    return (a + 180.0) % 360.0 - 180.0


def centre_of(tr, name: str) -> float:
    """``name``'s open-hand angle around the palm centre turned with the hand, deg."""
    return _ang(tr.hand.tips[name] - tr.hand.palm_centre) + (tr._turn_est or 0.0)
