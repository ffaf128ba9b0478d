"""Held fingers re-labelled by their strips' bases (``refined``, colour wall; beyond the paper).

:mod:`handmimic.vision.strip_identity` traces each finger's strip of skin from its tip down to
the palm; the base's angle seen from the palm centre (turned back by the hand's turn) names the
finger: it keeps its place on the palm while the tip folds, leans or crosses. Session 6 used the
bases to REFUSE a lost finger's candidates, which kept fingers lost longer and lost over the 8
variants of the real video. Here the bases RE-LABEL the fingers the tracker holds instead (no
candidate is refused, no finger is kept lost): each frame, for the held, unfolded long fingers
(index..little) whose tips lie beyond a palm radius and whose strips reach the palm,

* ``wall_strip_relabel_lost``: a held finger whose base is nearer a LOST neighbour's open-hand
  base than its own (by ``wall_strip_relabel_deg``) hands its filter to that neighbour (the
  neighbour is held there, the finger itself lost and looked for afresh: the real video's frames
  107-128, the "middle" filter on the ring's tip while the middle folds and the ring is lost);
* ``wall_strip_relabel_swap``: two held neighbours whose bases fit each other's open-hand bases
  better than their own (the sum of the two angle misses smaller by ``wall_strip_relabel_deg``)
  swap filters (355-380: the "middle" filter's base left of the "index" filter's);
* ``wall_strip_relabel_same``: two held fingers whose bases lie within ``wall_strip_same_deg``
  of each other (one strip, two filters) and whose tips lie within 1.5 tip radii: the one whose
  open-hand base is farther loses its filter (159-173: the ring's filter on the little's tip).

* ``wall_strip_relabel_assign``: the held filters' names re-assigned at once (every injective
  map of them onto index..little tried) where the best map's angle misses sum to
  ``wall_strip_relabel_deg`` less than the labels' own (a shift by one: 313-343, the pinch);
  a finger whose name no held filter keeps is lost.
* ``wall_strip_relabel_arm``: the bases turned back by the forearm's turn (the mask 1.4-2.4 palm
  radii below the palm centre, :func:`_arm_angle`) instead of the tracker's ``_turn_est``, which
  comes from the labelled tips themselves: with every filter shifted by one the tips' median
  turn is one finger's spacing and the turned-back bases agree with the wrong labels (313-343:
  raw bases name the shift, turned-back ones do not).

A relabel acts only after it is seen ``wall_strip_relabel_frames`` frames in a row.
The thumb's base is not used (its strip runs across the palm in a pinch and meets it anywhere).
With ``wall_strip_merge`` (:func:`merge_drop`) the tracker's merge rule (two filters on one tip
for ``merge_frames``) drops the finger whose open-hand base is farther from the strip's base.

All off by default: none gains on the real video (``bench_tracker --real``; "pairs" = all four
tips tracked with no order, flex, pinch or coincide flag; start 64.7 % pairs, 81.6 % all four,
19 order swaps; 8-variant mean pairs 60.4 %, all four 74.4 %, swaps 26.9, the variants of
session 6: starts 0, 3, 7, 11, 15; noise 8 from 0 and 5; 640x360):

* lost + swap (wall_strip_relabel's defaults): frame 0 57.8 / 77.5 / 40;
* swap alone: 58.9 / 83.3 / 55 (one swap, frame 361: the bases of the index and the middle
  reversed while the truth keeps their order: the middle bent to the thumb, its strip traced
  from its knuckle);
* lost alone (reach 0.8): 57.8 / 75.7 / 42; 8-variant mean pairs 57.9 %, all four 72.3 %, swaps
  32.8. Its first move (111, middle -> ring) is right but the middle, lost, is re-found on an
  extended tip 3 frames later; the changed path then loses the ring and thumb at 252-282;
* same alone (wall_strip_same_deg 4): 54.8 / 72.3 / 42;
* arm + lost + swap: 57.8 / 75.7 / 43; arm + assign: 56.2 / 74.4 / 42, 8-variant mean pairs
  55.3 %, all four 71.5 %, swaps 33.4 (relabels fired at 108
  (right), 162/167 (flip-flop of ring and little on one tip), 219/225 (middle/ring swapped where
  the tracker was right), 450-564; none in the shift 313-343, where the base of the doubled
  middle tip lies at -105 deg, between the index's -92 and the middle's -117);
* merge: frame 0 identical (the one merge, frame 317, keeps its choice: the base lies within 2
  deg of halfway); 8-variant mean pairs 59.9 %, all four 74.6 %, swaps 27.4.

The traced bases scatter about +-10 deg from frame to frame while neighbouring fingers' bases lie
22-25 deg apart, and a relabel, right or wrong, changes the tracker's whole later path.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from handmimic.vision import strip_identity as si
from handmimic.vision.handinit import FIVE

LONG = ("index", "middle", "ring", "little")


def active(trk, merge: bool = False) -> bool:
    """On (``refined`` on a colour wall segmented by saturation, and ``wall_strip_relabel``, or
    with ``merge`` also ``wall_strip_merge``)?"""
    return (trk.cfg.wall_strip_relabel or (merge and trk.cfg.wall_strip_merge)) and trk._sat_wall


def _arm_angle(trk, m, off: np.ndarray, palm: np.ndarray, down: float):
    """The forearm's angle (deg, image, from the palm centre): the circular mean direction of
    the mask's pixels 1.4-2.4 palm radii from ``palm`` within 70 deg of ``down`` (the open
    hand's palm-to-wrist direction); None with too few pixels. A cue of the hand's in-plane turn
    that does not come from the (possibly wrong) labelled tips."""
    ys, xs = np.nonzero(m)
    if len(xs) == 0:
        return None
    v = np.stack([xs + off[0] - palm[0], ys + off[1] - palm[1]], axis=1).astype(float)
    d = np.hypot(v[:, 0], v[:, 1])
    rho = trk.hand.palm_radius
    ang = np.degrees(np.arctan2(v[:, 1], v[:, 0]))
    keep = (d >= 1.4 * rho) & (d <= 2.4 * rho) & (np.abs((ang - down + 180.0) % 360.0 - 180.0) <= 70.0)
    if np.count_nonzero(keep) < 20:
        return None
    a = np.radians(ang[keep])
    return math.degrees(math.atan2(float(np.sin(a).mean()), float(np.cos(a).mean())))


def note_open(trk, image, keep: bool = False) -> None:
    """The open hand found: :func:`strip_identity.note_open`'s bases, and (``wall_strip_relabel_arm``)
    the forearm's angle then."""
    si.note_open(trk, image, keep)
    if keep and getattr(trk, "_arm_ref", None) is not None:
        return
    trk._arm_ref = None
    if image is None or not trk.cfg.wall_strip_relabel_arm:
        return
    hand = trk.hand
    m, (x0, y0) = si._mask(trk, image, hand.palm_centre)
    if m is None:
        return
    down = si._angle(hand.wrist - hand.palm_centre)
    trk._arm_down = down
    trk._arm_ref = _arm_angle(trk, m, np.array([x0, y0], float), hand.palm_centre, down)


def _base_turn(trk, m, off: np.ndarray, palm: np.ndarray) -> float:
    """The turn the bases are turned back by: the forearm's (``wall_strip_relabel_arm``, where
    found) or the tracker's own (from its labelled tips)."""
    if trk.cfg.wall_strip_relabel_arm and getattr(trk, "_arm_ref", None) is not None:
        a = _arm_angle(trk, m, off, palm, si._wrap(trk._arm_down + trk._turn_est))
        if a is not None:
            return si._wrap(a - trk._arm_ref)
    return trk._turn_est


def _move(trk, a: str, b: str) -> None:
    """Finger ``b`` takes finger ``a``'s filter state; ``a`` is lost."""
    fa, fb = trk.filters[a].kf, trk.filters[b].kf
    fb.statePost = fa.statePost.copy()
    fb.errorCovPost = fa.errorCovPost.copy()
    fb.measurementNoiseCov = fa.measurementNoiseCov.copy()
    trk.missed[b] = trk.missed[a]
    trk._off_hand[b] = trk._off_hand[a]
    trk.dirs[b] = trk.dirs[a].copy()
    trk.spin[b] = trk.spin[a]
    trk.finger_lost[b] = False
    trk.folded[b] = False
    trk.finger_lost[a] = True
    trk.folded[a] = False


def _assign(trk, names: dict) -> None:
    """Held filters re-labelled at once: filter ``k`` becomes finger ``names[k]``; a finger
    whose name no filter takes any more (held or folded before) is lost."""
    keep = {}
    for k, n in names.items():
        f = trk.filters[k].kf
        keep[n] = (f.statePost.copy(), f.errorCovPost.copy(), f.measurementNoiseCov.copy(),
                   trk.missed[k], trk._off_hand[k], trk.dirs[k].copy(), trk.spin[k])
    for k in set(names) - set(names.values()):
        trk.finger_lost[k] = True
        trk.folded[k] = False
    for n, (st, P, R, mi, oh, d, sp) in keep.items():
        f = trk.filters[n].kf
        f.statePost, f.errorCovPost, f.measurementNoiseCov = st, P, R
        trk.missed[n], trk._off_hand[n], trk.dirs[n], trk.spin[n] = mi, oh, d, sp
        trk.finger_lost[n] = False
        trk.folded[n] = False


def _swap(trk, a: str, b: str) -> None:
    """Fingers ``a`` and ``b`` exchange their filter states."""
    fa, fb = trk.filters[a].kf, trk.filters[b].kf
    for attr in ("statePost", "errorCovPost", "measurementNoiseCov"):
        va, vb = getattr(fa, attr).copy(), getattr(fb, attr).copy()
        setattr(fa, attr, vb)
        setattr(fb, attr, va)
    for d in (trk.missed, trk._off_hand, trk.spin, trk.dirs):
        d[a], d[b] = d[b], d[a]


def _reach(trk, uv: np.ndarray, name: str, palm: np.ndarray) -> float:
    """The tip ``uv``'s distance from the palm centre over finger ``name``'s in the open hand."""
    hand = trk.hand
    return float(np.hypot(*(uv - palm))) / max(float(np.hypot(*(hand.tips[name] - hand.palm_centre))), 1e-6)


def apply(trk, image, palm: np.ndarray) -> bool:
    """Re-label the held long fingers by their strips' bases (module docstring), in place on
    the tracker; True where a filter changed hands (the caller re-reads the positions)."""
    cfg = trk.cfg
    ref = getattr(trk, "_strip_ref", None)
    seen = getattr(trk, "_relabel_seen", None)
    if seen is None:
        seen = trk._relabel_seen = {}
    if not ref or any(ref.get(k) is None for k in LONG):
        seen.clear()
        return False
    near = si.NEAR * trk.hand.palm_radius
    held = [k for k in LONG if not trk.finger_lost[k] and not trk.folded.get(k, False)
            and float(np.hypot(*(trk.filters[k].position - palm))) > near]
    if not held:
        seen.clear()
        return False
    m, (x0, y0) = si._mask(trk, image, palm)
    if m is None:
        seen.clear()
        return False
    off = np.array([x0, y0], float)
    turn = _base_turn(trk, m, off, palm)
    ang = {}
    for k in held:
        a = si.base_angle(trk, m, off, trk.filters[k].position, palm)
        if a != "none":
            ang[k] = si._wrap(a + trk._turn_est - turn)
    miss = lambda a, k: abs(si._wrap(a - ref[k]))  # noqa: E731
    M = cfg.wall_strip_relabel_deg
    want = []  # (kind, a, b)
    if cfg.wall_strip_relabel_same and cfg.wall_strip_same_deg > 0:
        ks = list(ang)
        for i, a in enumerate(ks):
            for b in ks[i + 1:]:
                if (abs(si._wrap(ang[a] - ang[b])) < cfg.wall_strip_same_deg
                        and math.hypot(*(trk.filters[a].position - trk.filters[b].position)) < 1.5 * trk.hand.radius):
                    c = 0.5 * (ang[a] + ang[b])
                    want.append(("same", a, b) if miss(c, a) > miss(c, b) else ("same", b, a))
    if cfg.wall_strip_relabel_lost:
        for a, x in ang.items():
            n = FIVE.index(a)
            for b in (FIVE[n - 1], FIVE[n + 1] if n + 1 < len(FIVE) else None):
                if (b in LONG and trk.finger_lost[b] and miss(x, a) - miss(x, b) > M
                        and _reach(trk, trk.filters[a].position, b, palm) >= cfg.wall_strip_relabel_reach):
                    want.append(("lost", a, b))
    if cfg.wall_strip_relabel_swap:
        ks = [k for k in LONG if k in ang]
        for a, b in zip(ks, ks[1:]):
            if FIVE.index(b) - FIVE.index(a) != 1:
                continue
            if miss(ang[a], a) + miss(ang[b], b) - miss(ang[a], b) - miss(ang[b], a) > M:
                want.append(("swap", a, b))
    if cfg.wall_strip_relabel_assign and len(ang) >= 2:
        ks = list(ang)
        own = sum(miss(ang[k], k) for k in ks)
        best, bc = None, own
        for perm in itertools.permutations(LONG, len(ks)):
            c = sum(miss(ang[k], n) for k, n in zip(ks, perm))
            if c < bc - 1e-9:
                best, bc = perm, c
        if best is not None and own - bc > M:
            want.append(("assign", tuple(ks), best))
    now = {w: seen.get(w, 0) + 1 for w in want}
    seen.clear()
    seen.update(now)
    done = set()
    changed = False
    for w, cnt in now.items():
        kind, a, b = w
        if kind == "assign":
            if cnt < cfg.wall_strip_relabel_frames or done:
                continue
            _assign(trk, dict(zip(a, b)))
            done |= set(a) | set(b)
            seen.pop(w, None)
            changed = True
            continue
        if cnt < cfg.wall_strip_relabel_frames or a in done or b in done:
            continue
        if kind == "same":  # a loses its filter: b's strip, b's tip
            trk.finger_lost[a] = True
            trk.folded[a] = False
        elif kind == "lost":
            if trk.finger_lost[a] or not trk.finger_lost[b]:
                continue
            _move(trk, a, b)
        else:
            _swap(trk, a, b)
        done |= {a, b}
        seen.pop(w, None)
        changed = True
    return changed


def merge_drop(trk, image, a: str, b: str, drop: str, palm: np.ndarray) -> str:
    """``wall_strip_merge``: of two long fingers' filters on one tip (the tracker's merge rule,
    ``merge_dist_r`` / ``merge_frames``), the one to drop is the finger whose open-hand base lies
    farther from the base of the strip under the two (by ``wall_strip_relabel_deg``); ``drop``
    (the filter with more frames without a candidate) where the strip gives no base, the
    margin is smaller, or one of the two is the thumb. The real video's pinch (frames 313-319:
    the index's filter slid onto the middle's tip beside the middle's own; the merge rule
    dropped the middle, which then took the ring's tip: the shift by one)."""
    if "thumb" in (a, b) or not trk.cfg.wall_strip_merge or not trk._sat_wall:
        return drop
    ref = getattr(trk, "_strip_ref", None)
    if not ref or ref.get(a) is None or ref.get(b) is None:
        return drop
    m, (x0, y0) = si._mask(trk, image, palm)
    if m is None:
        return drop
    off = np.array([x0, y0], float)
    uv = 0.5 * (trk.filters[a].position + trk.filters[b].position)
    x = si.base_angle(trk, m, off, uv, palm)
    if x == "none":
        return drop
    x = si._wrap(x + trk._turn_est - _base_turn(trk, m, off, palm))
    da, db = abs(si._wrap(x - ref[a])), abs(si._wrap(x - ref[b]))
    if abs(da - db) <= trk.cfg.wall_strip_relabel_deg:
        return drop
    return a if da > db else b
