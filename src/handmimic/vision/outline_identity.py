"""Fingers' identities from the hand's outline (``refined``, colour wall; beyond the paper).

The valleys between neighbouring fingers are the deep convexity defects of the hand's contour
(``cv2.convexityDefects``); each finger's base sits between two of them, so a tip seen from
the palm centre must lie between the valleys either side of its finger's base: the index
beyond the thumb|index valley and before the index|middle one, the little beyond the
ring|little valley. When the open hand is found (:func:`note_open`) the four valleys
thumb|index, index|middle, middle|ring and ring|little are taken from that frame's outline (the
deepest defect between each two neighbouring open-hand tips, seen from the palm centre) and
kept as offsets from the palm centre. In a later frame (:func:`frame_valleys`) the defects of
the outline are matched to those valleys turned with the hand (the nearest within
``MATCH_FRAC`` of the angular gap to the neighbouring valleys); a valley that is not seen (a
folded finger's neighbours close over its knuckle, a pinch closes the thumb|index loop) is not
judged, and a folded finger's knuckle leaves one defect between its neighbours, which still
lies on each neighbour's right side. :func:`sector_ok` judges a tip (not the thumb, which lies
across the palm; not one within 0.9 palm radii of the palm centre: folded).

Used (config ``wall_outline_reacquire``, ``wall_outline_every``) where the identity is decided:
a lost finger is not re-acquired on a candidate outside its sector (the real video's frame 313:
the lost index re-acquired on the middle's tip, frame 159: the ring on the little's), and every
``wall_outline_every`` frames a held finger (the little's included: it is tracked as a known
distractor) whose filter is outside its sector is lost, to be looked for again.

All off by default: no gain measured. bench_tracker --real (frame 0) and 8 variants (starts
0, 3, 7, 11, 15, noise 8 from 0 and 5, 640x360); "pairs" = all four tips with no order, flex,
pinch or coincide flag; start (keys off): frame 0 pairs 64.7 %, all four 81.6 %, swaps 19;
mean of the 8 pairs 60.4 %, all four 74.4 %, swaps 26.9.

* ``wall_outline_reacquire`` alone: frame 0 pairs 64.7 %, all four 81.6 %, swaps 19 -> 17;
  mean pairs 58.2 %, all four 74.2 %, swaps 36.2 (the path changes after the first refused
  candidate, 3 of 8 runs worse by > 3 points);
* with ``wall_outline_every`` 4: frame 0 pairs 59.3 %, all four 72.9 %, swaps 28; mean pairs
  53.1 %, swaps 27.5; alone, frame 0 pairs 60.7 % (every 8: 60.1 %; margin 2 r: 61.0 %; with
  ``wall_outline_present``: 59.4 %). It drops correct fingers: frame 220, the ring and little
  folded, the middle's tip (correctly held) judged outside; a folded neighbour's knuckle leaves
  a defect that matches a valley the wrong side of the finger's lean, and every drop costs
  frames (the thumb tracked 99.4 -> 87.9 % of frames from frame 0);
* ``wall_outline_axis`` (the finger's own direction): frame 0 pairs 58.0 % (reacquire), 51.2 %
  (every 4): the candidates' and filters' directions are too rough (a 10 deg error moves the
  axis 1 tip radius at the valley).

The first version judged tips by the ray from the palm centre through each valley: the
fingers are nearly parallel and the palm centre sits low, so a correct ring tip leaning toward
the middle lay across the middle|ring ray (frame 56: 21 held fingers dropped from frame 0, against 9 with the
lines along the fingers' bisector that replaced it). Reacquire + every 4 with the rays: frame
0 pairs 55.4 %, all four 59.6 %, swaps 11; mean pairs 54.5 %, swaps 23.4 (the lines: 59.3 %,
72.9 %, 28; mean 53.1 %, 27.5).
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from handmimic.vision.associate import BIG
from handmimic.vision.handinit import FIVE
from handmimic.vision.segment import hand_mask

MATCH_FRAC = 0.45  # a defect matches a setup valley within this fraction of the gap to its neighbours
GATE_RHO = 0.7  # a defect matches a valley within this many palm radii of its turned place


def active(trk) -> bool:
    """On (``refined`` on a colour wall segmented by saturation, and one of the keys)?"""
    cfg = trk.cfg
    return (cfg.wall_outline_reacquire or cfg.wall_outline_every > 0) and trk._sat_wall


def valleys(mask: np.ndarray, offset=(0, 0), min_depth: float = 1.0) -> np.ndarray:
    """(K, 2) px: the far points of the convexity defects deeper than ``min_depth`` px of the
    largest outer contour of ``mask`` (uint8, nonzero = hand), in image coordinates (``offset``
    = the mask's top-left corner)."""
    cs, _ = cv2.findContours((mask > 0).astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not cs:
        return np.zeros((0, 2))
    c = max(cs, key=cv2.contourArea)
    if len(c) < 5:
        return np.zeros((0, 2))
    try:
        hull = cv2.convexHull(c, returnPoints=False)
        d = cv2.convexityDefects(c, hull)
    except cv2.error:  # a self-touching outline: "the convex hull indices are not monotonous"
        return np.zeros((0, 2))
    if d is None:
        return np.zeros((0, 2))
    d = d.reshape(-1, 4)
    keep = d[:, 3] / 256.0 > min_depth
    pts = c[d[keep, 2], 0].astype(float)
    return pts + np.asarray(offset, float)[None, :]


def _angle(v: np.ndarray) -> float:
    """Image angle of offset ``v`` (counter-clockwise on screen, rad)."""
    return math.atan2(-float(v[1]), float(v[0]))


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def setup_valleys(tips: dict, palm: np.ndarray, found: np.ndarray, min_dist: float) -> list:
    """The four valleys between neighbouring fingers of an open hand: for each two neighbours
    (thumb|index .. ring|little) the offset from ``palm`` of the defect of ``found`` ((K, 2) px)
    nearest to ``palm`` (the bottom of the notch) whose angle lies strictly between the two
    tips' angles, at least ``min_dist`` px from ``palm``; None where there is none.
    ``tips``: name -> (2,) px."""
    out = []
    for a, b in zip(FIVE[:-1], FIVE[1:]):
        ta, tb = _angle(tips[a] - palm), _angle(tips[b] - palm)
        span = _wrap(tb - ta)
        best, bd = None, None
        for p in found:
            v = p - palm
            dist = float(np.hypot(*v))
            if dist < min_dist:
                continue
            t = _wrap(_angle(v) - ta)
            if not span or not 0 < t / span < 1:
                continue
            if bd is None or dist < bd:
                best, bd = v.copy(), dist
        out.append(best)
    return out


def _turned(v: np.ndarray, deg: float) -> np.ndarray:
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def match(ref: list, palm: np.ndarray, turn_deg: float, found: np.ndarray, gate: float = 1e9) -> list:
    """The defects of ``found`` ((K, 2) px) that match this frame the setup valleys ``ref``
    (offsets from the palm centre, or None) turned by ``turn_deg`` around ``palm``: (2,) px
    each, or None. A defect matches the valley nearest in angle (seen from ``palm``) within
    MATCH_FRAC of its gap to the neighbouring valleys, within ``gate`` px of its turned place."""
    ang = [None if v is None else _angle(_turned(v, turn_deg)) for v in ref]
    fa = [_angle(p - palm) for p in found]
    out = [None] * len(ref)
    for k, a in enumerate(ang):
        if a is None:
            continue
        gaps = [abs(_wrap(ang[j] - a)) for j in (k - 1, k + 1) if 0 <= j < len(ang) and ang[j] is not None]
        tol = MATCH_FRAC * (min(gaps) if gaps else math.radians(20.0))
        best, bd = None, None
        place = palm + _turned(ref[k], turn_deg)
        for f, p in zip(fa, found):
            d = abs(_wrap(f - a))
            if d < tol and float(np.hypot(*(p - place))) < gate and (bd is None or d < bd):
                best, bd = p, d
        out[k] = best
    return out


def axes(directions: dict, tips: dict, ref: list) -> list:
    """Per valley k (between FIVE[k] and FIVE[k+1]): (u, side), u the unit bisector of the two
    fingers' open-hand ``directions`` (name -> unit (2,)), side = +1 or -1 the sign of
    cross(u, tip - valley) on FIVE[k+1]'s side (``tips``: the open hand's; ``ref``: the valleys'
    places, px, or None)."""
    out = []
    for k, (a, b) in enumerate(zip(FIVE[:-1], FIVE[1:])):
        u = np.asarray(directions[a], float) + np.asarray(directions[b], float)
        u = u / max(float(np.hypot(*u)), 1e-9)
        if ref[k] is None:
            out.append((u, 1.0))
            continue
        w = np.asarray(tips[b], float) - ref[k]
        out.append((u, 1.0 if u[0] * w[1] - u[1] * w[0] > 0 else -1.0))
    return out


def sector_ok(name: str, uv: np.ndarray, palm: np.ndarray, seen: list, ax: list, turn_deg: float,
              near: float, margin: float = 0.0, direction=None, side: float = 1.0) -> bool:
    """Does tip ``uv`` (px) lie in finger ``name``'s sector between the valleys ``seen``
    (:func:`match`'s points, None = not seen)?

    With the finger's ``direction`` (unit (2,), from its base to its tip: the candidate's or the
    filter's) the finger's axis through the tip must pass each valley on its own side: the
    valleys before it (thumb|index .. up to its own) on the thumb's side, the others on the
    little's (``side``: the sign of the cross product direction x (valley - tip) on the
    little's side, :func:`axis_side`); a valley more than ``margin`` px the wrong side of the
    axis puts the tip outside. Without a direction each valley's line runs through it along the
    bisector of its two fingers (``ax``: :func:`axes`, turned by ``turn_deg``) and the tip must
    not lie beyond it by more than ``margin`` px. The thumb, a tip within ``near`` px of
    ``palm`` (folded) and a tip not beyond the valley along its line are not judged (True)."""
    if name == "thumb" or float(np.hypot(*(uv - palm))) < near:
        return True
    i = FIVE.index(name)
    for k, p in enumerate(seen):
        if p is None:
            continue
        u, sd = ax[k]
        u = _turned(u, turn_deg)
        w = uv - p
        if float(w @ u) <= 0:
            continue
        if direction is not None:
            # valley k lies between FIVE[k] and FIVE[k+1]: on the little's side of finger i's
            # axis for k >= i, on the thumb's for k < i
            e = side * float(direction[0] * -w[1] - direction[1] * -w[0])
            if k >= i and e < -margin:
                return False
            if k < i and e > margin:
                return False
            continue
        d = sd * float(u[0] * w[1] - u[1] * w[0])
        if k < i and d < -margin:
            return False
        if k >= i and d > margin:
            return False
    return True


def axis_side(directions: dict, tips: dict) -> float:
    """+1 or -1: the sign of cross(direction, point - tip) for a point on the little's side of
    the middle finger's axis (the open hand's ``directions`` and ``tips``, name -> (2,))."""
    d = np.asarray(directions["middle"], float)
    w = np.asarray(tips["little"], float) - np.asarray(tips["middle"], float)
    return 1.0 if d[0] * w[1] - d[1] * w[0] > 0 else -1.0


def _roi(trk, palm: np.ndarray):
    """The box around the hand at palm centre ``palm``: the open hand's reach + 2 tip radii."""
    hand = trk.hand
    reach = max(float(np.hypot(*(hand.tips[k] - hand.palm_centre))) for k in FIVE) + 2.0 * hand.radius
    h, w = trk._shape
    x0, y0 = int(max(0, palm[0] - reach)), int(max(0, palm[1] - reach))
    x1, y1 = int(min(w, palm[0] + reach + 1)), int(min(h, palm[1] + reach + 1))
    return x0, y0, x1, y1


def _found(trk, image, palm: np.ndarray) -> np.ndarray:
    roi = _roi(trk, palm)
    if roi[2] - roi[0] < 8 or roi[3] - roi[1] < 8:
        return np.zeros((0, 2))
    m = hand_mask(image, trk.bg, roi, trk.hand.polarity)
    m = cv2.morphologyEx(m, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    return valleys(m, roi[:2], trk.cfg.wall_outline_depth_r * trk.hand.radius)


def note_open(trk, image, keep: bool = False) -> None:
    """The open hand found (tracker ``_started``): its four valleys, kept on the tracker. A
    restart while tracking (``keep``) keeps the valleys found before where all four were (an
    open hand found again may be half folded: a valley missed shifts the others' names)."""
    hand = trk.hand
    old = getattr(trk, "_outline_ref", None)
    if keep and old and all(v is not None for v in old):
        return
    trk._outline_ref = None
    if image is None:
        return
    found = _found(trk, image, hand.palm_centre)
    trk._outline_ref = setup_valleys(hand.tips, hand.palm_centre, found, 0.3 * hand.palm_radius)
    trk._outline_axes = axes(hand.directions, {k: v - hand.palm_centre for k, v in hand.tips.items()},
                             trk._outline_ref)
    trk._outline_side = axis_side(hand.directions, hand.tips)


def frame_valleys(trk, image, palm: np.ndarray):
    """This frame's matched valley angles (:func:`match`) around ``palm``, or None where the
    open hand's valleys are unknown."""
    ref = getattr(trk, "_outline_ref", None)
    if not ref or all(v is None for v in ref):
        return None
    return match(ref, palm, trk._turn_est, _found(trk, image, palm), GATE_RHO * trk.hand.palm_radius)


def _present(trk, seen: list, name: str) -> list:
    """``seen`` with the valleys None that do not lie between two extended fingers (a lost or
    folded neighbour leaves no valley there: its knuckle's defect would pass for one), ``name``
    (the finger judged) counted as extended (``wall_outline_present``)."""
    if not trk.cfg.wall_outline_present:
        return seen
    up = {k: k == name or not (trk.finger_lost.get(k, False) or trk.folded.get(k, False)) for k in FIVE}
    return [p if up[FIVE[k]] and up[FIVE[k + 1]] else None for k, p in enumerate(seen)]


def clear_lost(trk, image, cost: np.ndarray, names, C: np.ndarray, palm: np.ndarray, Cd=None) -> None:
    """In place: ``cost[i, j]`` = BIG for a lost finger ``names[i]`` and a candidate ``C[j]``
    ((M, 2) px; ``Cd``: their directions, (M, 2), used with ``wall_outline_axis``) outside its
    sector (``wall_outline_reacquire``)."""
    if not trk.cfg.wall_outline_reacquire:
        return
    lost = [i for i, k in enumerate(names) if trk.finger_lost.get(k, False) and k != "thumb"]
    if not lost:
        return
    seen = frame_valleys(trk, image, palm)
    if seen is None:
        return
    near = 0.9 * trk.hand.palm_radius
    margin = trk.cfg.wall_outline_margin_r * trk.hand.radius
    for i in lost:
        for j in range(len(C)):
            if not sector_ok(names[i], C[j], palm, _present(trk, seen, names[i]), trk._outline_axes,
                             trk._turn_est, near, margin,
                             None if Cd is None or not trk.cfg.wall_outline_axis else Cd[j], trk._outline_side):
                cost[i, j] = BIG


def check_held(trk, image, pos: dict, palm: np.ndarray) -> list:
    """Every ``wall_outline_every`` frames: a held, unfolded finger (index..little) whose filter
    (``pos``: name -> (2,) px) is outside its sector is lost. Returns the names lost."""
    every = trk.cfg.wall_outline_every
    if every <= 0 or trk.frame % every:
        return []
    seen = frame_valleys(trk, image, palm)
    if seen is None:
        return []
    near = 0.9 * trk.hand.palm_radius
    margin = trk.cfg.wall_outline_margin_r * trk.hand.radius
    out = []
    for k in FIVE[1:]:
        if trk.finger_lost.get(k, False) or trk.folded.get(k, False):
            continue
        d = _turned(trk.dirs[k], trk.spin[k]) if trk.cfg.wall_outline_axis else None
        if not sector_ok(k, pos[k], palm, _present(trk, seen, k), trk._outline_axes, trk._turn_est, near,
                         margin, d, trk._outline_side):
            trk.finger_lost[k] = True
            out.append(k)
    return out
