"""An open hand's five fingertips labelled by their order at reporting time (``wall_open_labels``).

On the real video (a right hand before a plain grey wall) the tracker's filters shift by one
finger in a pinch and stay shifted after the hand opens again: frames 337-343 the index's
filter on the middle's tip, the middle's on the ring's, the open index without a label; frame
283 (a fast upward swing) every filter left on the palm while the hand is open above it. The
tracker puts such a shift right only when its open-hand search restarts it. What the
saturation mask shows on those frames is five separate extended fingers, and their order
around the palm centre names them.

:func:`open_tips` casts rays every degree from the palm centre over the hand mask,
``wall_open_labels_span`` degrees either side of the wrist-to-palm-centre direction (every
direction but the forearm's; no calibration angle or turn estimate, which are wrong exactly
when the labels are), and takes each ray's run of mask from the palm centre (as
:mod:`handmimic.vision.wall_fold`). The profile's peaks that stand ``wall_open_labels_bump``
tip radii above the valleys either side (scipy's prominence) are the extended fingers; only
when there are exactly five, at least ``wall_open_labels_gap`` of the open hand's mean finger
spacing apart, are they used, thumb..little in the order of the open hand's chirality. From
each peak's ray end a climb over the mask (steps of half a tip radius to the pixel farthest
from the palm centre) goes on to the finger's end (a slanted finger's ray leaves it at its
side, below the tip); the end must lie at least ``wall_open_labels_reach`` of that finger's
open-hand palm-to-tip distance out, and the tip is ``wall_finger_fold_inset`` radii inside it.
:func:`relabel` then reports each of thumb..ring at the nearest point the view reports this
frame (any label's, or the little finger's filter) within ``wall_open_labels_near`` tip radii
of its own tip, else at the tip itself.

Measured (``refined``; the real video and the 8 variants of session 5: starts 0, 3, 7, 11, 15;
noise 8 from 0 and 5; 640x360), all four / all_four_no_flag_pairs / order-swapped frames /
flex-wrong frames, key off -> on:

=========  =================================  ==================================
variant    off                                on (default)
=========  =================================  ==================================
start 0    88.2 / 68.3 / 19 / 50              88.4 / 69.6 / 12 / 50
start 3    79.6 / 64.2 / 18 / 50              80.3 / 65.0 / 16 / 50
start 7    80.6 / 64.5 / 22 / 39              81.3 / 65.8 / 18 / 39
start 11   78.5 / 62.6 / 13 / 48              79.3 / 63.8 / 10 / 48
start 15   67.3 / 57.9 / 13 / 48              67.7 / 58.3 / 11 / 48
noise 8    80.0 / 60.9 / 45 / 37              80.4 / 64.3 / 25 / 37
n8 s5      71.3 / 50.8 / 77 / 51              71.8 / 52.6 / 67 / 51
640x360    80.7 / 66.8 / 14 / 46              81.0 / 68.1 / 10 / 46
mean       78.3 / 62.0 / 27.6 / 46.1          78.8 / 63.4 / 21.1 / 46.1
=========  =================================  ==================================

Frame 0's swap frames 283 and 337-343 are gone; left: 282 (motion blur), 314-316 (the pinch:
four peaks), 454-455, 519, 558, 570-575 (side views). With a prominence of 1.5 tip radii the
folded index of frames 61-77 (its middle phalanx standing 1.6 radii out of the outline, seen
end-on) passed for an extended finger and the noisy variant from frame 5 gained 12 flex-wrong
frames; extended fingers stand 4-22 radii out. Without the climb the ring was reported at its
DIP in 102-198 (18-68 px below the tip). Cost: +3.3 ms thread CPU a frame on the real video
(15.5 -> 18.8 ms mean, two trackers in lockstep), mostly the saturation mask of the rays' box.

``wall_open_labels_reach_little`` (0.6, session 19): the little's climbed end needs only that share
of its open reach. On the real video's opening hand (527-528, after the thumb-to-ring touch) the
five peaks stood in order but the little's end lay at 0.72-0.74 of its open reach (thumb..ring
0.80-1.04), so nothing was relabelled: the middle's filter sat on the ring's tip and the ring was
lost (528) or on the wall (527). The little is never reported, it only names the others. 8 variants
(``benchmarks/bench_tracker.py --variants``), all four / pairs / swaps / flex-wrong / lost, 0.75 ->
0.6: s0 96.9 / 75.8 / 3 / 50 / 19 -> 97.1 / 76.2 / 3 / 50 / 18; r360 lost 77 -> 75 (527-528, the
index given back); s7 527-528 index and middle moved from the index's middle phalanx and the index's
tip onto their own tips (no column changes); s3 s11 s15 n8s0 n8s5 equal in every column.

Like :mod:`handmimic.vision.wall_fold`, it only changes the reported points: the filters keep
what they hold and their searches go on, so the tracker's path is the same with the key on or
off; on a dark background or a grey wall (every synthetic render) it never runs.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.signal import find_peaks

from handmimic.vision import wall_fold

ORDER = ("thumb", "index", "middle", "ring", "little")


def _ang(v: np.ndarray) -> float:
    return math.degrees(math.atan2(float(v[1]), float(v[0])))


def _wrap(a: float) -> float:
    return (a + 180.0) % 360.0 - 180.0


def open_tips(tr, image, palm: np.ndarray, wrist: np.ndarray) -> dict[str, np.ndarray] | None:
    """The five extended fingertips the hand mask shows, thumb..little -> (2,) px, or None
    when the outline does not show exactly five in order (see the module docstring).
    ``palm``, ``wrist``: this frame's palm centre and wrist point, (2,) px."""
    cfg = tr.cfg
    sp, sense = open_spacing(tr.hand)
    up = np.asarray(palm, float) - np.asarray(wrist, float)
    if sp < 1.0 or float(np.hypot(*up)) < 1.0:
        return None
    prof = outline_profile(tr, image, palm, wrist)
    if prof is None:
        return None
    angs, centre, reach, m, (x0, y0), peaks = prof
    th = np.radians(angs + centre)
    if len(peaks) != 5:
        return None
    order = ORDER if sense > 0 else ORDER[::-1]
    pk_ang = angs[peaks]
    if np.min(np.diff(pk_ang)) < cfg.wall_open_labels_gap * sp:
        return None
    out = {}
    c = np.array([palm[0] - x0, palm[1] - y0])
    for name, j in zip(order, peaks):
        tip = peak_tip(tr, name, float(reach[j]), float(th[j]), m, c)
        if tip is None:
            return None  # a folded finger's knuckle, not an extended tip
        out[name] = tip + np.array([x0, y0], float)
    return {k: out[k] for k in ORDER}


def open_spacing(hand) -> tuple[float, float]:
    """The set-up's open hand: the mean angle (deg) between neighbours of index..little around the
    palm centre, and the hand's chirality in the image (+1: the angles grow from thumb to little)."""
    a0 = {k: _ang(hand.tips[k] - hand.palm_centre) for k in ORDER}
    rel = {k: _wrap(a0[k] - a0["middle"]) for k in ORDER}  # around the middle: no wrap inside
    fingers = ORDER[1:]
    sp = float(np.mean([abs(rel[b] - rel[a]) for a, b in zip(fingers[:-1], fingers[1:])]))
    return sp, (1.0 if rel["little"] > rel["thumb"] else -1.0)


def peak_tip(tr, name: str, top: float, a: float, m: np.ndarray, c: np.ndarray) -> np.ndarray | None:
    """The fingertip ``name`` at an outline peak: the mask ``m``'s end climbed from ``top`` px along
    the ray of angle ``a`` (rad) from ``c`` (the palm centre; both in ``m``'s pixels), set back by
    ``wall_finger_fold_inset`` tip radii; None when it reaches under ``wall_open_labels_reach``
    (the little: ``wall_open_labels_reach_little`` where set) of the finger's open-hand reach."""
    cfg, hand = tr.cfg, tr.hand
    r = hand.radius
    end = np.array([c[0] + top * math.cos(a), c[1] + top * math.sin(a)])
    tip = _climb(m, end, c, max(2.0, 0.5 * r))
    d = tip - c
    n = float(np.hypot(*d))
    need = cfg.wall_open_labels_reach
    if name == "little" and cfg.wall_open_labels_reach_little > 0:
        need = cfg.wall_open_labels_reach_little  # (the little is never reported)
    if n < need * float(np.linalg.norm(hand.tips[name] - hand.palm_centre)) or n < 1.0:
        return None
    return tip - cfg.wall_finger_fold_inset * r * d / n


def outline_profile(tr, image, palm: np.ndarray, wrist: np.ndarray):
    """The rays of :func:`open_tips` and their profile's peaks: (angles from the wrist-to-palm-
    centre direction, deg; that direction, deg; each ray's reach px; the mask; the box's origin;
    the peaks' indices, prominence ``wall_open_labels_bump`` tip radii), or None. Kept for the
    frame (``tr._outline_memo``: the same frame, palm and wrist give the same profile), so that
    :mod:`handmimic.vision.wall_thumb_peak` reads the rays ``open_tips`` cast."""
    frame = getattr(tr, "frame", None)
    if frame is None:
        return _outline_profile(tr, image, palm, wrist)
    key = (frame, float(palm[0]), float(palm[1]), float(wrist[0]), float(wrist[1]))
    memo = getattr(tr, "_outline_memo", None)
    if memo is not None and memo[0] == key:
        return memo[1]
    out = _outline_profile(tr, image, palm, wrist)
    tr._outline_memo = (key, out)
    return out


def _outline_profile(tr, image, palm, wrist):
    cfg, hand = tr.cfg, tr.hand
    r = hand.radius
    up = np.asarray(palm, float) - np.asarray(wrist, float)
    if float(np.hypot(*up)) < 1.0:
        return None
    # every direction from the palm centre but the forearm's
    half = cfg.wall_open_labels_span
    angs = np.arange(-half, half + 1e-9, 1.0)
    centre = _ang(up)
    far = max(float(np.linalg.norm(hand.tips[k] - hand.palm_centre)) for k in ORDER)
    cast = wall_fold.ray_reach(tr, image, palm, angs + centre, far)
    if cast is None:
        return None
    reach, m, origin = cast
    sm = reach.copy()
    sm[1:-1] = np.median(np.stack([reach[:-2], reach[1:-1], reach[2:]]), axis=0)
    # the profile's ends as valleys (a finger at the span's edge still has two sides)
    padded = np.concatenate([[0.0], sm, [0.0]])
    peaks, _ = find_peaks(padded, prominence=cfg.wall_open_labels_bump * r)
    return angs, centre, reach, m, origin, peaks - 1


def _climb(m: np.ndarray, p: np.ndarray, centre: np.ndarray, step: float) -> np.ndarray:
    """From ``p`` (mask coordinates, px) to the mask pixel farthest from ``centre`` reached by
    steps of at most ``step`` px over the mask: a ray from the palm centre that leaves a slanted
    finger at its side ends below its tip; the climb goes on along the finger to the tip."""
    H, W = m.shape
    s = int(math.ceil(step))
    yy, xx = np.mgrid[-s:s + 1, -s:s + 1]
    disc = (xx * xx + yy * yy) <= step * step
    p = np.round(p).astype(int)
    best = float(np.hypot(*(p - centre)))
    for _ in range(200):
        x0, y0 = max(0, p[0] - s), max(0, p[1] - s)
        x1, y1 = min(W, p[0] + s + 1), min(H, p[1] + s + 1)
        if x1 <= x0 or y1 <= y0:
            break
        sub = m[y0:y1, x0:x1] & disc[y0 - p[1] + s:y1 - p[1] + s, x0 - p[0] + s:x1 - p[0] + s]
        ys, xs = np.nonzero(sub)
        if len(xs) == 0:
            break
        dist = np.hypot(xs + x0 - centre[0], ys + y0 - centre[1])
        k = int(np.argmax(dist))
        if float(dist[k]) < best + 0.5:
            break
        best = float(dist[k])
        p = np.array([xs[k] + x0, ys[k] + y0])
    return p.astype(float)


def relabel(tr, image, palm: np.ndarray, wrist: np.ndarray, shown: dict) -> dict[str, tuple[float, float]] | None:
    """The points to report for thumb..ring this frame, or None (no five-finger open outline).
    With ``wall_open_labels_opposed_bump`` > 0 and no five-finger outline, index..ring of
    :func:`handmimic.vision.wall_open_four.opposed_tips` (the thumb across the palm; the thumb's
    point is not among those returned), or None where two of them end on one point.

    ``shown``: the points the view reports this frame, name -> (2,) px (thumb..ring, the
    little finger's filter), lost ones absent."""
    tips = open_tips(tr, image, palm, wrist)
    names, cands = ORDER[:4], shown
    if tips is None and tr.cfg.wall_open_labels_opposed_bump > 0 and shown.get("thumb") is not None:
        from handmimic.vision.wall_open_four import opposed_tips

        tips = opposed_tips(tr, image, palm, wrist, shown["thumb"])  # (the thumb across the palm)
        names, cands = ORDER[1:4], {k: p for k, p in shown.items() if k != "thumb"}
    if tips is None:
        return None
    r = tr.hand.radius
    out = {}
    for name in names:
        q = tips[name]
        best, bd = None, tr.cfg.wall_open_labels_near * r
        for p in cands.values():
            d = float(np.linalg.norm(np.asarray(p, float) - q))
            if d <= bd:
                best, bd = np.asarray(p, float), d
        p = q if best is None else best
        out[name] = (float(p[0]), float(p[1]))
    if names != ORDER[:4]:  # (the opposed four) two names on one point: the peaks are not the four fingers
        q = [np.asarray(out[k], float) for k in names]
        if any(float(np.linalg.norm(q[i] - q[j])) < r for i in range(len(q)) for j in range(i + 1, len(q))):
            return None
    return out
