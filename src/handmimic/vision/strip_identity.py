"""Fingers' identities from each finger's strip of skin (``refined``, colour wall; beyond the paper).

A finger's tip can cross, fold or lean into a neighbour's place, but the finger's base (where
its strip of the skin mask meets the palm) keeps its place on the palm and its order. From a
tip, :func:`trace_base` walks the mask's strip down towards the palm centre (steps of half a
tip radius, each re-centred on the skin run across the strip) until the run widens to the
palm's (``WIDE`` times the strip's width near the tip) or comes within ``NEAR`` palm radii of
the palm centre: that point is the finger's base. No skin across the strip for ``GAP`` steps
(the tip is on the wall: the real video's frames 58-78, the index "re-found" on the wall
panel's dark top edge) gives no base.

When the open hand is found (:func:`note_open`) each finger's base is kept as its angle seen
from the palm centre. With ``wall_strip_reacquire`` a lost finger (index..little) is not
re-acquired on a candidate (farther than ``NEAR`` palm radii from the palm centre: a folded tip
lies on the palm, with no strip of its own) whose strip has no base (``wall_strip_need``), whose
base is not strictly between the bases of the held fingers either side of it in the hand's
order (``wall_strip_order``), or (``wall_strip_owner``) is nearer, in angle turned with the
hand, another finger's open-hand base than its own.

Off by default: no gain. Over the 8 variants of the real video (starts 0, 3, 7, 11, 15; noise 8
from 0 and 5; 640x360; "pairs" = all four tips with no order, flex, pinch or coincide flag),
start (off): mean pairs 60.4 %, all four 74.4 %, swaps 26.9 (frame 0: 64.7 / 81.6 / 19):

* need + order: mean pairs 57.1 %, all four 69.1 %, swaps 30.0 (frame 0: 60.9 / 68.6 / 22);
* order alone: mean pairs 58.4 %, all four 71.3 %, swaps 26.5 (frame 0: 55.9 / 71.0 / 30);
* need alone: mean pairs 56.9 %, all four 68.3 %, swaps 26.2 (frame 0: 60.9 / 68.6 / 27).
* same base (``wall_strip_same_deg`` 6 alone: refuse a candidate whose base is within 6 deg of a
  held finger's): mean pairs 56.9 %, all four 68.9 %, swaps 21.5, coincide 37.1 -> 30.8
  (frame 0: 58.6 / 68.8 / 22).

The bases themselves name the fingers right where the tracker's labels are wrong (frame 110:
the "middle" filter's strip meets the palm at the ring's base; 320-330, the pinch: the "index"
filter's strip meets the palm at the thumb's base, the "little" filter's at the index's), but
refusing a re-acquisition keeps a finger lost longer (more restarts: the thumb tracked 99.4 ->
81.5 % from frame 0 with need + order), and the path changes after the first refusal, as with
wall_identity.py and outline_identity.py.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from handmimic.vision.associate import BIG
from handmimic.vision.handinit import FIVE
from handmimic.vision.segment import hand_mask

WIDE = 1.9  # the palm: a run this many times the strip's width near the tip
NEAR = 1.0  # palm radii: the base is at most here
GAP = 2  # steps with no skin across the strip: no strip


def active(trk) -> bool:
    """On (``refined`` on a colour wall segmented by saturation, and ``wall_strip_reacquire``)?"""
    return trk.cfg.wall_strip_reacquire and trk._sat_wall


def _mask(trk, image, palm: np.ndarray):
    """(mask, (x0, y0)): the hand's skin mask around ``palm`` (the open hand's reach + 3 r)."""
    hand = trk.hand
    reach = max(float(np.hypot(*(hand.tips[k] - hand.palm_centre))) for k in FIVE) + 3.0 * hand.radius
    h, w = trk._shape
    x0, y0 = int(max(0, palm[0] - reach)), int(max(0, palm[1] - reach))
    x1, y1 = int(min(w, palm[0] + reach + 1)), int(min(h, palm[1] + reach + 1))
    if x1 - x0 < 8 or y1 - y0 < 8:
        return None, (x0, y0)
    m = hand_mask(image, trk.bg, (x0, y0, x1, y1), trk.hand.polarity)
    return cv2.morphologyEx(m, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8)) > 0, (x0, y0)


def _run(m: np.ndarray, p: np.ndarray, n: np.ndarray, half: int):
    """The skin run across the strip at ``p`` (mask coordinates) along the unit normal ``n``:
    (width px, its middle) or None where no skin lies within ``half`` / 3 of ``p``."""
    h, w = m.shape
    t = np.arange(-half, half + 1, dtype=float)
    xs = np.rint(p[0] + t * n[0]).astype(int)
    ys = np.rint(p[1] + t * n[1]).astype(int)
    ok = (xs >= 0) & (xs < w) & (ys >= 0) & (ys < h)
    on = np.zeros(len(t), bool)
    on[ok] = m[ys[ok], xs[ok]]
    c = half
    near = [i for i in range(max(0, c - half // 3), min(len(t), c + half // 3 + 1)) if on[i]]
    if not near:
        return None
    s = min(near, key=lambda i: abs(i - c))
    a = s
    while a > 0 and on[a - 1]:
        a -= 1
    b = s
    while b < len(t) - 1 and on[b + 1]:
        b += 1
    width = b - a + 1
    if a == 0 or b == len(t) - 1:
        width = max(width, 2 * half + 1)  # runs off the scan: wider than it
    return float(width), p + 0.5 * (t[a] + t[b]) * n


def trace_base(m: np.ndarray, tip: np.ndarray, palm: np.ndarray, r: float, palm_r: float):
    """The base of the finger whose tip is at ``tip`` (mask coordinates): where its strip
    meets the palm, or None where no strip of skin leads from the tip towards ``palm``."""
    step = max(1.0, 0.5 * r)
    half = int(math.ceil(4.0 * r))
    p = np.asarray(tip, float).copy()
    d = palm - p
    dist = float(np.hypot(*d))
    if dist < 1e-6:
        return p
    d = d / dist
    widths: list[float] = []
    gaps = 0
    base = p.copy()
    for k in range(int(2.0 * dist / step) + 2):
        if float(np.hypot(*(p - palm))) <= NEAR * palm_r:
            return base
        q = p + step * d
        n = np.array([-d[1], d[0]])
        run = _run(m, q, n, half)
        if run is None:
            gaps += 1
            if gaps >= GAP:
                return None
            p = q
            continue
        gaps = 0
        width, mid = run
        if len(widths) >= 3 and width > WIDE * float(np.median(widths[:6])):
            return base
        if k >= 1:  # the tip's cap is narrower than the strip
            widths.append(width)
        p = mid
        base = p.copy()
        g = palm - p
        gn = float(np.hypot(*g))
        if gn < 1e-6:
            return base
        d = 0.6 * d + 0.4 * g / gn
        d = d / float(np.hypot(*d))
    return base


def _angle(v) -> float:
    return math.degrees(math.atan2(float(v[1]), float(v[0])))


def _wrap(a: float) -> float:
    return (a + 180.0) % 360.0 - 180.0


def note_open(trk, image, keep: bool = False) -> None:
    """The open hand found (tracker ``_started``): each finger's base angle from the palm
    centre, kept on the tracker (a restart while tracking keeps the bases found before where
    all five were)."""
    hand = trk.hand
    old = getattr(trk, "_strip_ref", None)
    if keep and old and all(v is not None for v in old.values()):
        return
    trk._strip_ref = None
    if image is None:
        return
    m, (x0, y0) = _mask(trk, image, hand.palm_centre)
    if m is None:
        return
    off = np.array([x0, y0], float)
    pc = hand.palm_centre - off
    ref = {}
    for k in FIVE:
        b = trace_base(m, hand.tips[k] - off, pc, hand.radius, hand.palm_radius)
        ref[k] = None if b is None else _angle(b - pc)
    trk._strip_ref = ref


def base_angle(trk, m, off: np.ndarray, uv: np.ndarray, palm: np.ndarray):
    """The angle (deg, turned back by the hand's turn) of the base of the strip from tip
    ``uv``; ``"none"`` where no strip leads from it to the palm."""
    b = trace_base(m, uv - off, palm - off, trk.hand.radius, trk.hand.palm_radius)
    if b is None:
        return "none"
    return _wrap(_angle(b - (palm - off)) - trk._turn_est)


def owner(ref: dict, ang: float):
    """The finger whose open-hand base angle is nearest ``ang``."""
    best, bd = None, 1e9
    for k, a in ref.items():
        if a is None:
            continue
        dd = abs(_wrap(ang - a))
        if dd < bd:
            best, bd = k, dd
    return best


def clear_lost(trk, image, cost: np.ndarray, names, C: np.ndarray, palm: np.ndarray, preds: dict) -> None:
    """In place: ``cost[i, j]`` = BIG for a lost finger ``names[i]`` (index..little) and a
    candidate ``C[j]`` whose strip has no base, or whose base is not strictly between the bases
    of the nearest held fingers either side of it (traced from their predictions ``preds``;
    with ``wall_strip_order``), or (``wall_strip_owner``) nearer another finger's open-hand base."""
    ref = getattr(trk, "_strip_ref", None)
    if not ref or ref.get("index") is None or ref.get("little") is None:
        return
    lost = [i for i, k in enumerate(names) if trk.finger_lost.get(k, False) and k != "thumb"]
    if not lost:
        return
    near = NEAR * trk.hand.palm_radius
    js = [j for j in range(len(C)) if any(cost[i, j] < BIG for i in lost)
          and float(np.hypot(*(C[j] - palm))) > near]
    if not js:
        return
    m, (x0, y0) = _mask(trk, image, palm)
    if m is None:
        return
    off = np.array([x0, y0], float)
    sense = 1.0 if _wrap(ref["little"] - ref["index"]) > 0 else -1.0
    held = {}
    for k in FIVE:
        if trk.finger_lost.get(k, False) or trk.folded.get(k, False):
            continue
        if float(np.hypot(*(preds[k] - palm))) <= near:
            continue
        a = base_angle(trk, m, off, preds[k], palm)
        if a != "none":
            held[k] = a
    for j in js:
        a = base_angle(trk, m, off, C[j], palm)
        for i in lost:
            name = names[i]
            if a == "none":
                if trk.cfg.wall_strip_need:
                    cost[i, j] = BIG
                continue
            bad = False
            if trk.cfg.wall_strip_owner and ref.get(name) is not None:
                bad = owner(ref, a) != name
            if not bad and trk.cfg.wall_strip_order:
                n = FIVE.index(name)
                lo = next((held[k] for k in reversed(FIVE[:n]) if k in held), None)
                hi = next((held[k] for k in FIVE[n + 1:] if k in held), None)
                bad = (lo is not None and sense * _wrap(a - lo) <= 0) or (hi is not None and sense * _wrap(hi - a) <= 0)
            same = trk.cfg.wall_strip_same_deg
            if not bad and same > 0:  # the base of a finger already held: another finger's tip
                bad = any(abs(_wrap(a - b)) < same for k, b in held.items() if k != name)
            if bad:
                cost[i, j] = BIG
