"""The thumb's cap re-found after a folding finger passes over it (``refined``, dark background,
``thumb_refind``, beyond the paper; session 7).

In TI / TM / TIR the thumb folds across the palm while a long finger folds over it: the thumb
slides under the folded finger and its cap comes out on the finger's far (little-finger) side,
plainly visible, facing across the palm. Both views' trackers stay on the occluder's outline
(the folded finger's PIP knuckle, its side, the palm below it): 20-45 px off for the rest of the
sequence (the 20-seed baseline's thumb failures TI 1/6/16/18, TM 3/5/11/12/16/17, TIR 3/4/6;
in 10 of those 13 both views' thumb points are off, in TI 1 / TM 11 / TM 17 one view). Over
the palm the true cap was among the four best half-rings (:func:`handmimic.vision.thumb.cap_tips`)
of a window around it in 11 of 13 probed views, facing across the palm (its direction on the
little finger's side >= 0.7), while the held point's cap faced up or back toward the thumb's
root (the knuckle's top: the side product <= -0.7) in 7 of them.

The geometric prior used: a thumb lying across the palm points across it (its cap faces the
little finger's side). While the thumb's point lies over the palm (within
``thumb_refind_palm_r`` palm radii of the palm centre) and its own cap faces elsewhere
(side product < ``thumb_refind_face``, or no cap there), the caps within
``thumb_refind_window_r`` tip radii that face across (>= ``thumb_refind_face``), lie on the
hand mask, away from the other fingers' tips, and score >= ``thumb_refind_score`` are
candidates; the best by score less ``thumb_refind_dist_w`` per tip radius of distance from the
held point, found in two frames running within a tip radius, becomes the thumb's point (its
filter is put there, at rest). Two more tests keep it off the palm's own features: a candidate
at least ``thumb_refind_inner_r`` tip radii inside the hand mask (TM seed 0: without it the
thumb jumped to the palm's outline on the little finger's side, 43 px off), and one whose grey
patch (2 radii) changed by >= ``thumb_refind_arrive`` of the set-up contrast over the last
``thumb_refind_arrive_frames`` frames (the thumb come there: TI seed 1's true cap 46-59 grey
levels, TM seed 13's static palm crease 8.5, contrast ~185). The held point triggers the search
only when it has a cap of its own within a tip radius facing back or up
(side product < ``thumb_refind_own_face``; with "no cap there" as a trigger too, TIR seed 12's
thumb, right while it swung blurred across the palm, was moved 31 px off).

Off by default (measured with ``handmimic bench movements --sequences 20 --workers 2``, 640x480,
against the session-7 start ad6162c): TI 70 -> 80 %, TM 55 -> 70, TIR 50 -> 45 (thumb fixed:
TI 1/18, TM 5/11/12/17, TIR 4/6 (TIR 4 still fails on the middle), TI 6's thumb 37 -> 4.5 mm
(its index still fails); newly failing: TIR 5 thumb 15.1 mm, TM 14 thumb 28.3 mm, TIR 18 index
18.8 mm); held-out seeds 20-25: TI 67 -> 67, TM 50 -> 67, TIR 67 -> 67 (TI s22 and TM s22/s25
fixed, TI s20 and TM s23 broken); off-default (``--sequences 3 --noise 8 --vary-look
--distortion --principal-offset``): TI 67 -> 67, TM 67 -> 33 (s1 thumb 38.1 mm), TIR 33 -> 67;
T 100 -> 100 %, TR 100 -> 95 (seed 1's thumb 33.3 mm) over seeds 0-19.
Still failing with it: TI 16, TM 3 / 16 (both views on the occluder and the true cap not among
the caps facing across, or seen only once), TIR 3 (the thumb lost in both views).
Tried and dropped on the 13 baseline failures: no hand-mask margin (TM 0 broken), a 1.5-radius
margin (the true caps lie near the dark gaps at the fingers' bases: all fixes lost), a window of
6 radii / the palm test at 1.5 palm radii (TI 1 and TI 18's caps 5-6 radii away, the held
points 1.6-1.8 palm radii from the palm centre: not reached).

The occluder gate (``thumb_refind_occluder_r``, 0 = none; round 2 of session 7): the re-find acts
only while a long finger's tracked point (folded or not: TI seed 18's right view never flags its
index folded) lies on a line through the held point (within that many tip radii across the hand,
``thumb_refind_occluder_up`` along it), and takes only a cap at least a tip radius past that
finger on its little-finger side with no other long finger's point between (the thumb come out
from under the one finger that passed over it). A first gate, "a finger tracked folded within 3
tip radii of the held point now or in the last 15 frames", was dropped unmeasured: TR seed 1's
false trigger has the folded ring 1.7 radii off (it passes), and TI seed 18's right view has no
index flagged folded (its fix lost). With the line gate (1.5 / 6 radii), TR seed 1's jumps (22
and 54 px) and TM 14 / TIR 5's no longer happen; on seeds 0-19 (``--sequences 20 --workers 2``,
merged round-1 tree 5f330fb, off row = base20 plus round 1's gains, checked per seed): TI 70 ->
80 (1 / 18 fixed; seed 7, already failing on the index, also fails on the thumb: 4.5 -> 21.5 mm),
TM 60 -> 75 (5 / 11 / 12 / 17 fixed, seed 1 broken: middle 15.0 mm), TIR 60 -> 65 (6 fixed),
TIM 30 -> 30, TR 100 -> 95 (seed 3 broken: thumb 32.0 mm; it passes with the ungated re-find);
held-out seeds 20-25 (off vs gate, same tree): TI 83 -> 67 (s20 broken, thumb 37.3 mm), TM
50 -> 50 (s22 fixed, s23 broken), TIR 67 -> 67, TIM 50 -> 67 (s20 fixed), TR 83 -> 83.
Off-default (``--sequences 3 --noise 8 --vary-look --distortion --principal-offset``, off vs
gate): TI 67 -> 67, TM 67 -> 33 (s1 broken, thumb 38.1 mm, as ungated), TIR 33 -> 33, TIM 0 -> 0,
TR 100 -> 100, T 100 -> 100.
It still loses (TR, TM s1, held-out TI): off. The re-find runs only on the dark background (the
tracker calls it only with ``bg.kind == "dark"``); the real video was not rerun for it.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from handmimic.vision import fastdist, fastmask, thumb
from handmimic.vision.segment import feature_crop, hand_mask

__all__ = ["apply", "candidates", "no_candidates", "trigger_caps", "window"]

_NEAR_R = 1.0  # the held point's own cap: the nearest within this many tip radii
_OTHER_R = 1.5  # no candidate within this many tip radii of another finger's point
_BEYOND_R = 1.0  # (occluder gate) the cap at least this far past the passed finger's line: beyond its edge


def _side(tr) -> tuple[np.ndarray, np.ndarray]:
    """The hand's "up" and its "across" (unit, toward the little finger's side), turned with the hand."""
    from handmimic.vision.tracker import _rot
    hand = tr.hand
    up = _rot(hand.directions["middle"], tr._turn_est)
    side = np.array([-up[1], up[0]])
    if float((hand.tips["little"] - hand.tips["thumb"]) @ _rot(side, -tr._turn_est)) < 0:
        side = -side
    return up, side


def _occluders(tr, pos: dict, p: np.ndarray, side: np.ndarray) -> list[np.ndarray]:
    """``thumb_refind_occluder_r``: the tracked points (not lost, folded or not) of the long fingers
    whose line runs through the thumb's held point p: within that many tip radii of it across the
    hand and ``thumb_refind_occluder_up`` tip radii along it (the held point on that finger)."""
    cfg, r = tr.cfg, tr.hand.radius
    up = np.array([side[1], -side[0]])  # (only |.| is used: the sign does not matter)
    out = []
    for k in ("index", "middle", "ring", "little"):
        if k not in pos or tr.finger_lost.get(k):
            continue
        d = np.asarray(pos[k], float) - p
        if abs(float(d @ side)) <= cfg.thumb_refind_occluder_r * r and abs(float(d @ up)) <= cfg.thumb_refind_occluder_up * r:
            out.append(np.asarray(pos[k], float))
    return out


def _between(tr, pos: dict, p: np.ndarray, side: np.ndarray, q: np.ndarray, c: np.ndarray) -> bool:
    """(occluder gate) does another long finger's tracked point, within ``thumb_refind_occluder_up``
    tip radii of the held point p along the hand, lie across the hand between the passed finger's
    point q and the cap c? (The cap would be past two fingers: not the thumb come out from under one.)"""
    cfg, r = tr.cfg, tr.hand.radius
    up = np.array([side[1], -side[0]])
    a, b = float(q @ side), float(c @ side)
    for k in ("index", "middle", "ring", "little"):
        if k not in pos or tr.finger_lost.get(k):
            continue
        x = np.asarray(pos[k], float)
        if abs(float((x - p) @ up)) <= cfg.thumb_refind_occluder_up * r and a < float(x @ side) < b:
            return True
    return False


def window(tr, image, p: np.ndarray) -> tuple[int, int, int, int] | None:
    """The search window (x0, y0, x1, y1 px; x1/y1 exclusive) around the thumb's held point ``p``:
    ``thumb_refind_window_r`` tip radii plus the cap's 1.5, clipped to ``image``; None when under 4 px."""
    cfg, r = tr.cfg, tr.hand.radius
    H, W = image.shape[:2]
    half = cfg.thumb_refind_window_r * r + 1.5 * r
    win = (int(max(0, p[0] - half)), int(max(0, p[1] - half)),
           int(min(W, p[0] + half + 1)), int(min(H, p[1] + half + 1)))
    return None if win[2] - win[0] < 4 or win[3] - win[1] < 4 else win


_PRECHECK = [True]  # trigger_caps runs _cannot_fire first (tests switch it off to compare)
# the crop's side: cv2.matchTemplate (a 37 px half-ring) took 0.07 ms on 128 x 128 px, 0.11 on 130 x 128,
# 0.20-0.29 on 132-236 px squares (OpenCV 4, one thread); the trigger's window is ~19 tip radii (236 px)
_CHEAP = 128
_EPS = 1e-4  # the precheck's margin on the half-ring scores (crop sizes move cv2's DFT sums by ~1e-6)


def _cannot_fire(tr, image, win, p: np.ndarray, side: np.ndarray, local_nms: bool = False) -> bool:
    """True when :func:`trigger_caps` returns None, decided on a small crop around the held point
    ``p`` (speed, session 9). The trigger needs a cap (a half-ring peak, score >= 0.3) within a tip
    radius of ``p`` whose direction faces less than ``thumb_refind_own_face`` across. Every cap
    :func:`thumb.cap_tips` lists sits at a pixel of its response map (plus a sub-pixel offset <= 0.5 px
    a coordinate), with the direction of that pixel's best half-ring, and the response at a pixel
    depends only on the filled window's pixels a blur, a black-hat and a half-ring away (the fill
    level is the WHOLE window's 90th percentile, taken as cap_tips takes it). The crop: (2 r + 2 +
    ring) px plus the filters' margins (and with ``local_nms`` 3 suppression radii more) instead of
    the whole window (8 radii each way); the correlations are most of the trigger's cost.

    Exact test: no response pixel within a tip radius + 1 px of ``p`` scores >= 0.3 - ``_EPS`` with a
    half-ring (within ``_EPS`` of its best) facing back: no listed cap can trigger, whatever the rest
    of the window holds (its peaks only suppress, never add).

    ``local_nms`` (``thumb_refind_trigger_local``): else cap_tips' own peak picking (greedy, a tip
    radius apart) run on the crop's response map, and its nearest peak within a tip radius of ``p``
    taken as the trigger's. Not exact in principle (a chain of suppressions from outside the crop, or
    the 20-peak limit, could change the held point's peak), the same in every test measured (see the
    key); left out where its crop would be over 0.6 of the window (a small hand). False (unknown:
    run the full test) when the crop would be about the window's size or the window is too small.
    Measured (the default pipeline's 9904 trigger tests on the renders of CH TIMR TIM TIR TI TM TR T x
    seeds 0-19): no "cannot fire" where the full window fired; 5119 of the 6951 quiet tests ruled
    out (seeds 9, 10 and 19, small hands, by the exact test alone)."""
    cfg, hand, ext = tr.cfg, tr.hand, tr.extractor
    half, bank = ext.rim_bank()
    x0, y0, x1, y1 = win
    if y1 - y0 < 2 * half + 2 or x1 - x0 < 2 * half + 2:
        return False
    r = ext.radius
    sigma = max(0.8, 0.1 * r)
    ks = max(3, int(round(0.6 * r)) | 1)
    sup = max(1, int(round(r)))
    reach = _NEAR_R * hand.radius + 1.0
    base = int(math.ceil(4.0 * sigma)) + 2 + 2 * (ks // 2) + 2  # the blur's and the black-hat's reach, px
    core = int(math.ceil(2 * reach)) + 2 * half + 2  # the crop without margins
    # the local peak picking's margin: 3 suppression radii, as much as keeps the crop within _CHEAP px
    extra = max(0, min(3 * sup, (_CHEAP - core) // 2 - base)) if local_nms else 0
    if extra < sup:
        local_nms, extra = False, 0  # (a large hand: no room for the peak picking, the exact test alone)
    for extra in ((extra, 0) if extra else (0,)):
        local_nms = extra > 0
        margin = base + extra
        sx0 = max(x0, int(math.floor(p[0] - reach)) - half - margin)
        sy0 = max(y0, int(math.floor(p[1] - reach)) - half - margin)
        sx1 = min(x1, int(math.ceil(p[0] + reach)) + half + margin + 1)
        sy1 = min(y1, int(math.ceil(p[1] + reach)) + half + margin + 1)
        if (sx1 - sx0) * (sy1 - sy0) <= 0.6 * (x1 - x0) * (y1 - y0):
            break  # (else a window clipped by the image's border: the exact test's smaller crop)
    else:
        return False  # not much smaller than the window: the full test
    if sy1 - sy0 < 2 * half + 2 or sx1 - sx0 < 2 * half + 2:
        return False
    # (taken before the crop's responses, as it needs none of them: no half-ring facing back, no trigger)
    back = np.array([float(d @ side) < cfg.thumb_refind_own_face for d, _t in bank])
    if not back.any():
        return True
    crop = feature_crop(image, tr.bg, win)
    m = fastmask.hand_mask_bool(image, tr.bg, win, hand.polarity)
    # cap_tips' images of the crop, the background filled with the WHOLE window's level
    _bh, resps = ext.rim_responses(crop[sy0 - y0:sy1 - y0, sx0 - x0:sx1 - x0], m[sy0 - y0:sy1 - y0, sx0 - x0:sx1 - x0],
                                   cfg.thumb_follow_clip * hand.contrast, batched=False,
                                   level=ext.rim_fill_level(crop, m))
    best = resps.max(axis=0)
    ox, oy = sx0 + half, sy0 + half  # response pixel (0, 0)'s cap centre, image px
    # the exact test: the response pixels whose caps could lie within a tip radius of p
    ys, xs = np.ogrid[0:resps.shape[1], 0:resps.shape[2]]  # (broadcast: the same values as np.mgrid's)
    near = (xs + ox - p[0]) ** 2 + (ys + oy - p[1]) ** 2 <= reach ** 2
    near &= best >= 0.3 - _EPS
    if not near.any():
        return True  # no cap at the held point
    contender = resps[:, near] >= (best[near] - _EPS)[None, :]
    if not bool((contender & back[:, None]).any()):
        return True
    if not local_nms:
        return False
    # cap_tips' greedy peaks on the crop (Extractor.rim_tips' loop, without its 20-peak limit)
    from handmimic.vision.extract import _subpixel

    work = best.copy()
    own = []  # (distance px, score, faces back) of the peaks within a tip radius of p
    lim = _NEAR_R * hand.radius
    # (speed, session 11; the same answer as the loop run to its end) a peak within lim of p sits at a
    # response pixel within lim + 0.5 px a coordinate of p (_subpixel's offsets): once none of those
    # pixels is left at 0.3 (suppression only lowers them), no later peak joins ``own``
    zone = work[max(0, int(math.floor(p[1] - lim - oy)) - 1):max(0, int(math.ceil(p[1] + lim - oy)) + 2),
                max(0, int(math.floor(p[0] - lim - ox)) - 1):max(0, int(math.ceil(p[0] + lim - ox)) + 2)]
    while zone.size and float(zone.max()) >= 0.3:
        _, mx, _, (x, y) = cv2.minMaxLoc(work)
        if mx < 0.3:
            break
        work[max(0, y - sup):y + sup + 1, max(0, x - sup):x + sup + 1] = -1.0
        u, v = float(x + ox), float(y + oy)
        if 0 < x < best.shape[1] - 1 and 0 < y < best.shape[0] - 1:
            dx, dy = _subpixel(best, y, x)
            u, v = u + dx, v + dy
        dd = math.hypot(u - p[0], v - p[1])
        if dd <= lim:
            d = bank[int(resps[:, y, x].argmax())][0]
            own.append((dd, float(mx), float(d @ side) < cfg.thumb_refind_own_face))
            if not _quiet(own):
                # (the same answer as the loop run to its end) the peaks come best first: a later
                # nearest one scores no more than the peak facing back already in ``own``
                return False
    return _quiet(own)


def _quiet(own: list) -> bool:
    """:func:`_cannot_fire`'s answer from its peaks within a tip radius of the held point
    (``own``: (distance px, score, faces back) each): True when none fires."""
    if not own:
        return True
    a = min(own)
    if a[2]:
        return False  # the nearest peak faces back: it fires
    # cap_tips lists the best 20 peaks only: the nearest peak A (facing across) may be left out, and
    # then a farther peak facing back decides, unless every such peak scores below A (left out too)
    return not any(b and s >= a[1] - _EPS for _d, s, b in own)


def trigger_caps(tr, image, win, p: np.ndarray, side: np.ndarray) -> list | None:
    """The trigger: the caps in ``win`` (:func:`thumb.cap_tips`, best 20, score >= 0.3) when the one
    nearest the held point ``p`` (within a tip radius) faces back or up (less than
    ``thumb_refind_own_face`` across the palm along ``side``); None when there is no such cap.
    :func:`_cannot_fire` first rules out, on a small crop, the held points that cannot trigger; not
    on the frame after this view's precheck could not decide (it mostly cannot then either, ``_PRESKIP``)."""
    r = tr.hand.radius
    last = getattr(tr, "_trigger_last", None)  # (frame, the whole window searched, it fired)
    if _PRECHECK[0] and not (_PRESKIP[0] and _full_again(last, tr.frame)):
        if _cannot_fire(tr, image, win, p, side, tr.cfg.thumb_refind_trigger_local):
            tr._trigger_last = (tr.frame, False, False)
            return None
        checked = True
    else:
        checked = False
    caps = thumb.cap_tips(tr, image, win, k=20, min_score=0.3)
    own = [c for c in caps if fastdist.dist(c.uv, p) <= _NEAR_R * r]
    if not own or float(min(own, key=lambda c: fastdist.dist(c.uv, p)).direction @ side) >= tr.cfg.thumb_refind_own_face:
        tr._trigger_last = (tr.frame, checked, False)
        return None
    tr._trigger_last = (tr.frame, True, True)
    return caps


_PRESKIP = [True]  # trigger_caps skips its precheck after an undecided one (speed17's precheck_skip)


def _full_again(last, frame: int) -> bool:
    """(speed, session 17) Skip :func:`_cannot_fire` this frame? Yes when the view's test on the frame
    before searched its whole window after a precheck that could not decide, or fired there: the
    precheck decides little on the frame after (CH TIMR TIM TMR TIR OH TM TI, seeds of
    benchmarks/bench_lockstep.py: of 293 tests 153 follow an undecided precheck, and 29 of those
    would have been decided). The outcome is the same either way: the precheck only answers what
    the whole window's search answers (its exact test; ``thumb_refind_trigger_local``'s peak picking
    the same in every test measured), so skipping it changes the cost alone (a decided test taken the
    whole window's way, ~3 ms against ~0.9)."""
    return last is not None and last[0] == frame - 1 and last[1]


def facing_apart(tr, c, side: np.ndarray, others: list) -> bool:
    """Does cap ``c`` look like a thumb a re-find may take, by itself: scoring >= ``thumb_refind_score``,
    facing across the palm (>= ``thumb_refind_face`` along ``side``), and ``_OTHER_R`` tip radii from
    every point of ``others`` (px). Shared by :func:`candidates`, :mod:`thumb_refind_stereo` and
    :mod:`thumb_unreach`."""
    cfg = tr.cfg
    if c.score < cfg.thumb_refind_score or float(c.direction @ side) < cfg.thumb_refind_face:
        return False
    return not any(fastdist.dist(c.uv, q) < _OTHER_R * tr.hand.radius for q in others)


def candidates(tr, image, win, caps: list, p: np.ndarray, side: np.ndarray, others: list, hist: list,
               keep=None):
    """Yield (cap, distance from ``p`` px, value) for each of ``caps`` a re-find may take: between
    one and ``thumb_refind_window_r`` tip radii from the held point, scoring >= ``thumb_refind_score``,
    facing across the palm (>= ``thumb_refind_face`` along ``side``), ``_OTHER_R`` tip radii from
    every point of ``others``, accepted by ``keep`` (a further test, or None), inside the hand mask
    eroded by ``thumb_refind_inner_r`` (not on the palm's outline), and newly arrived (its patch
    changed by ``thumb_refind_arrive`` of the contrast since ``hist[0]``). The value is the score
    less ``thumb_refind_dist_w`` per tip radius of distance."""
    cfg, hand = tr.cfg, tr.hand
    r = hand.radius
    m = fastmask.hand_mask_bool(image, tr.bg, win, hand.polarity)
    ks = int(2 * cfg.thumb_refind_inner_r * r) | 1
    inner = cv2.erode(m.astype(np.uint8), np.ones((ks, ks), np.uint8)) > 0
    for c in caps:
        d = fastdist.dist(c.uv, p)
        if d <= _NEAR_R * r or d > cfg.thumb_refind_window_r * r or not facing_apart(tr, c, side, others):
            continue
        if keep is not None and not keep(c):
            continue
        u, v = int(c.uv[0]) - win[0], int(c.uv[1]) - win[1]
        if not (0 <= v < inner.shape[0] and 0 <= u < inner.shape[1] and inner[v, u]):
            continue  # on or near the hand's outline (the palm's edge): no thumb lying over the palm
        p0, p1 = thumb._patch(hist[0], c.uv, r), thumb._patch(image, c.uv, r)
        arrive = float(np.abs(p1 - p0).mean()) if p0 is not None and p1 is not None else 0.0
        if arrive < cfg.thumb_refind_arrive * hand.contrast:
            continue  # the same there frames ago: a crease or edge of the palm, not the thumb come
        yield c, d, c.score - cfg.thumb_refind_dist_w * d / r


def no_candidates(tr, image, win, p: np.ndarray, others: list, hist: list) -> bool:
    """True when :func:`candidates` surely yields nothing in ``win`` whatever caps the window holds
    (speed, session 9; used by :mod:`handmimic.vision.thumb_refind_stereo` before its trigger test).
    Every candidate lies between one and ``thumb_refind_window_r`` tip radii from ``p``,
    ``_OTHER_R`` tip radii from each point of ``others``, on the eroded hand mask (at its truncated
    pixel) and where its 2-radius grey patch changed by ``thumb_refind_arrive`` of the contrast since
    ``hist[0]`` (at its rounded pixel); a cap sits within 0.5 px a coordinate of a pixel centre. So
    when no pixel passes the four tests (each with slack: the mask and the change map dilated by
    one pixel, 2 px on the distances (drawn discs), the change threshold less 0.51 grey levels (a
    rounded box mean)), no cap can. The half-ring scores (the cost) are not needed for that. Measured on TIMR s0: 8 of the 24
    triggered tests had no cap that could pass (the fist held still: nothing newly arrived)."""
    cfg, hand = tr.cfg, tr.hand
    r = hand.radius
    x0, y0, x1, y1 = win
    H, W = image.shape[:2]
    # the pixels a candidate may sit on, drawn (filled circles, 1/16 px centres; each radius 1 px more
    # slack than the tests': cv2.circle's rim pixels lie within a pixel of the true circle)
    ok = np.zeros((y1 - y0, x1 - x0), np.uint8)

    def disc(c, rad, val):
        if rad > 0:
            cv2.circle(ok, (int(round((c[0] - x0) * 16)), int(round((c[1] - y0) * 16))), int(round(rad * 16)),
                       val, -1, cv2.LINE_8, 4)

    disc(p, cfg.thumb_refind_window_r * r + 2.0, 1)
    disc(p, _NEAR_R * r - 2.0, 0)
    for q in others:
        disc(q, _OTHER_R * r - 2.0, 0)
    if not cv2.countNonZero(ok):
        return True
    k3 = np.ones((3, 3), np.uint8)
    m = hand_mask(image, tr.bg, win, hand.polarity)
    ks = int(2 * cfg.thumb_refind_inner_r * r) | 1
    inner = cv2.erode((m > 0).astype(np.uint8), np.ones((ks, ks), np.uint8))
    ok &= cv2.dilate(inner, k3)
    if not cv2.countNonZero(ok):
        return True
    if not hist:
        return True  # (no earlier image: nothing arrived)
    h = int(round(2 * r))
    ex0, ey0, ex1, ey1 = max(0, x0 - h - 2), max(0, y0 - h - 2), min(W, x1 + h + 2), min(H, y1 + h + 2)

    def grey(a):
        g = a[ey0:ey1, ex0:ex1]
        return g if g.ndim == 2 else cv2.cvtColor(g, cv2.COLOR_BGR2GRAY)

    # the patch means of |now - then| (uint8 box mean, rounded: 0.5 grey levels more slack)
    mean = cv2.blur(cv2.absdiff(grey(image), grey(hist[0])), (2 * h + 1, 2 * h + 1), borderType=cv2.BORDER_CONSTANT)
    arr = (mean >= cfg.thumb_refind_arrive * hand.contrast - 0.51).astype(np.uint8)
    arr = cv2.dilate(arr, k3)[y0 - ey0:y1 - ey0, x0 - ex0:x1 - ex0]
    return not cv2.countNonZero(ok & arr)


def apply(tr, image, pos: dict, palm: np.ndarray) -> bool:
    """Re-find the thumb's cap (see the module docstring). ``pos``: each filter's corrected
    position px (``pos["thumb"]`` is replaced in place on a re-find); ``palm``: the palm centre
    px. Returns True when the thumb's point moved."""
    cfg, hand = tr.cfg, tr.hand
    r, R = hand.radius, hand.palm_radius
    st = getattr(tr, "_thumb_refind", None)
    if st is None or st.get("hand") is not hand:
        st = tr._thumb_refind = {"hand": hand, "seen": None}
    hist = st.setdefault("hist", [])
    hist.append(image.copy())  # (a source may reuse its frame buffer)
    del hist[:-(cfg.thumb_refind_arrive_frames + 1)]
    p = np.asarray(pos["thumb"], float)
    if tr.finger_lost["thumb"] or float(np.linalg.norm(p - palm)) > cfg.thumb_refind_palm_r * R:
        st["seen"] = None
        return False
    _, side = _side(tr)
    win = window(tr, image, p)
    if win is None:
        return False
    caps = trigger_caps(tr, image, win, p, side)
    if caps is None:
        st["seen"] = None
        return False  # no cap at the held point (a tip moving, blurred), or one not facing back: the thumb's
    occ = _occluders(tr, pos, p, side)
    if cfg.thumb_refind_occluder_r > 0 and not occ:
        st["seen"] = None
        return False  # no long finger through the held point: nothing passed over the thumb there
    others = [pos[k] for k in ("index", "middle", "ring", "little") if k in pos and not tr.finger_lost.get(k)]
    def past_one(c):  # out on the passed finger's far (little-finger) side, and past that finger only
        return any(float((c.uv - q) @ side) >= _BEYOND_R * r and not _between(tr, pos, p, side, q, c.uv)
                   for q in occ)

    keep = past_one if cfg.thumb_refind_occluder_r > 0 else None
    best, best_v = None, -1e9
    for c, _d, v in candidates(tr, image, win, caps, p, side, others, hist, keep):
        if v > best_v:
            best, best_v = c, v
    if best is None:
        st["seen"] = None
        return False
    if st["seen"] is None or math.hypot(*(best.uv - st["seen"])) > r:
        st["seen"] = best.uv.copy()
        return False
    st["seen"] = None
    kf = tr.filters["thumb"]
    x = kf.kf.statePost.copy()
    x[:2, 0] = best.uv.astype(np.float32)
    x[2:4, 0] = 0.0
    kf.kf.statePost = x
    pos["thumb"] = best.uv.astype(np.float64).copy()
    ts = getattr(tr, "_thumb", None)
    if ts is not None:
        ts["hyps"] = []  # the follow search starts again from the re-found cap
    return True
