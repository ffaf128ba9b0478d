"""Searches not run again on a still image (speed, session 10; ``TrackerConfig.still_skip_grey``,
``still_reuse_grey``; "refined", dark background only: the wall path is unchanged).

Why: on a held hand (a fist, a pinch: the last ~13 frames of every benchmark sequence, where
``bench speed``'s median falls) the tracker keeps searching. On TIMR seed 0's still last 13
frames (thread CPU, loaded machine) a frame cost ~36 ms, of which the fold searches ~5-6, the
fold_column grid ~4.3, thumb.follow ~6.4, the folded tips' own windows ~2.

:func:`search` / :func:`column_search` (``still_skip_grey``): a fold search
(:meth:`FingertipTracker._fold_search`; :func:`fold_column._search`) that looked at the image
and found nothing (no end passed, ``_fold_seen`` None: no confirmation pending) is remembered
with its inputs: the finger's state (folded, lost, settle), its anchors (the predicted point
and the palm centre; fold_column: the other view's point, the expected place, the neighbour's
point), the turn estimate, and the frame's 1/8 grey reduction (INTER_AREA, as
``_still_image``) over a box holding everything the search reads. On a later frame it is
skipped (None, the same state) while the state is the same, every anchor moved at most
``still_skip_move_r`` tip radii, the turn at most ``still_skip_turn_deg``, and no cell of the
reduction over that box differs from the remembered one by more than ``still_skip_grey``
(compared with the reduction the search ran on: a slow drift adds up). The last two fruitless
searches of a finger are kept (the palm's prediction on a still image may alternate between two
places: TIMR s0's right view, 280.8 / 282.4 px). A (re)start clears the memory.

:func:`caps` / :func:`window_tips` (``still_reuse_grey``): thumb.follow's cap search and a folded
tip's dark-end search in its own Kalman window give the candidates they found before again
(copies) while the window is the same (the fold's direction too) and the reduction over it
(plus a margin) is within ``still_reuse_grey`` of the one they were found on.

Not exact: the anchors move a little from frame to frame on a still image (the folded tips'
running means, the Kalman predictions, the turn estimate), and a search's band and tests move
with them; an end at a test's boundary flips. Measured (a skipped search run for real on the
same frame and state, /tmp/s10/speed/gtall.py): with ``still_skip_move_r`` 0.1 a skipped settle
search would have found a lower end (TIMR s18 frame 38: the band moved 1.3 px; the sequence then
failed on middle_mcp_fe 16.3 deg); with ``still_skip_turn_deg`` 1.0 one found an end after a 0.64
deg turn (IMR s3 frame 39, lost: middle 17.0 mm); with 0.03 r / 0.1 deg (the defaults) TIR s11
frame 58 still found one after a 0.08 px move of the point. A search that returned before
looking (a point just above the fold zone) is not remembered (TIMR s0 frame 44), and the other
long fingers' fold states are part of the key (``_static_new`` reads them). With
``still_reuse_grey`` 8 thumb.follow's caps were reused while the thumb still crept (TIR s0, 4 px);
with 2 (below sensor noise: with noise sigma 8 a cell's noise is ~1 and its max over a window
~3, so under real noise it seldom reuses) the points were the same on TIMR s0, TIR s0, TMR s13,
but fold movements x seeds 0-19 lost MR s12 (middle_pip_fe 15.8 deg) and won none: off.
``still_skip_grey`` 8 alone (defaults 0.03 r, 0.1 deg): of TIM TIR TMR TIMR CH TM TI MR IMR x
seeds 0-19 (the 133 of 174 rendered ones checked in time), 128 had only exact skips (their
outputs are the default's), 5 had a skip that was not (TIR s11, TMR s1, TMR s2, TIMR s9, TM s18:
evaluated both ways, no verdict changed). Held-out and off-default not run: off.
Gain (lockstep thread CPU in one process, default against the key, loaded machine, TIMR s0 +
CH s0): -4.2 / -4.5 % (35.3 -> 33.7, 33.8 -> 32.4 ms a frame), with ``still_reuse_grey`` 2 too
-5.6 %. Why so little: on a still image the tracker's state is not still (the right view's palm
prediction on TIMR s0 alternates 280.8 / 282.4 px frame after frame, the turn estimate jumps, the
folded tips' running means creep), and most searches on a held fist find an end on every frame
without confirming it (not skippable).
"""
from __future__ import annotations

import copy
import math

import cv2
import numpy as np

_SCALE = 8  # the reduction's factor (as FingertipTracker._still_image)
_DOWN_TOL = 1e-4  # window_tips: the fold's direction (unit) the same (a candidate is put on its line)
_MEMOS = 2  # fruitless searches remembered per finger (the palm's prediction on a still image can
# alternate between two places, frame after frame: TIMR s0's right view, 280.8 / 282.4 px)


def _small(tracker, image) -> np.ndarray:
    """The frame's 1/8 grey reduction, computed once per frame (uint8, (H/8, W/8))."""
    memo = getattr(tracker, "_still_skip_small", None)
    if memo is not None and memo[0] == tracker.frame and memo[1] is image:
        return memo[2]
    h, w = image.shape[:2]
    small = cv2.resize(image, (max(1, w // _SCALE), max(1, h // _SCALE)), interpolation=cv2.INTER_AREA)
    if small.ndim == 3:
        small = cv2.cvtColor(small, cv2.COLOR_BGR2GRAY)
    tracker._still_skip_small = (tracker.frame, image, small)
    return small


def _box(tracker, name: str, pred: np.ndarray, palm: np.ndarray, shape) -> tuple[int, int, int, int]:
    """Cells (x0, y0, x1, y1) of the reduction (x1, y1 exclusive) covering what ``name``'s fold
    search reads: its point, the palm centre and the band's lower end below the point, plus the
    tiles' half size (2.5 r), the hand mask's margin (3 r) and 1 r of refinement."""
    cfg, hand, r = tracker.cfg, tracker.hand, tracker.hand.radius
    from handmimic.vision.tracker import _rot  # (no import cycle at module load)
    ax = _rot(hand.directions[name], tracker._turn_est)
    low = pred - (cfg.fold_expect_r + cfg.fold_span_r + cfg.fold_settle_r) * r * ax
    pts = np.array([pred, palm, low], float)
    m = 6.5 * r
    lo = np.floor((pts.min(axis=0) - m) / _SCALE).astype(int)
    hi = np.ceil((pts.max(axis=0) + m) / _SCALE).astype(int) + 1
    return (max(0, int(lo[0])), max(0, int(lo[1])), min(shape[1], int(hi[0])), min(shape[0], int(hi[1])))


def _others(tracker, name: str, palm: np.ndarray) -> tuple:
    """The other long fingers' states a fold search reads (``_static_new``: folded, lost, below its
    fold zone; IMR s3 frame 39: a settle search found an end once another finger's state changed)."""
    from handmimic.vision.tracker import _rot

    out = []
    for k in ("index", "middle", "ring", "little"):
        if k == name:
            continue
        ax = _rot(tracker.hand.directions[k], tracker._turn_est)
        top = tracker.cfg.fold_zone * tracker._reach[k] * tracker.hand.palm_radius
        out.append((bool(tracker.folded.get(k)), bool(tracker.finger_lost.get(k)),
                    float((tracker.filters[k].position - palm) @ ax) <= top))
    return tuple(out)


def _idle_count(tracker, name: str, lost: bool, settle: bool) -> None:
    """A skipped search counts as a fruitless one for ``fold_idle_every`` (as ``_fold_search``
    counts it: the idle rule's later frames are the same as without the skip)."""
    cfg = tracker.cfg
    every = cfg.fold_idle_every
    folding_too = cfg.fold_idle_folding and not lost and tracker._more_dark
    if every <= 1 or (cfg.fold_idle_settle_only and not settle and not folding_too):
        return
    key = (bool(tracker.folded.get(name)), bool(lost), bool(settle))
    k0, k = tracker._fold_idle.get(name, (key, 0))
    tracker._fold_idle[name] = (key, (0 if k0 != key else k) + 1)


def search(tracker, image, name: str, pred: np.ndarray, palm: np.ndarray,
           lost: bool = False, settle: bool = False):
    """``tracker._fold_search(image, name, pred, palm, lost, settle)``, skipped (None) while its
    last run found nothing and nothing it reads has changed (module docstring)."""
    cfg = tracker.cfg
    if cfg.still_skip_grey <= 0 or tracker.bg.kind != "dark":
        return tracker._fold_search(image, name, pred, palm, lost, settle)
    memo = getattr(tracker, "_still_skip", None)
    if memo is None or memo[0] is not tracker.filters:  # a (re)start: nothing remembered
        memo = tracker._still_skip = (tracker.filters, {})
    mem = memo[1]
    key = (bool(tracker.folded.get(name)), bool(lost), bool(settle), _others(tracker, name, palm))
    small = _small(tracker, image)
    r = tracker.hand.radius
    move = cfg.still_skip_move_r * r
    if tracker._fold_seen.get(name) is None:
        for e in mem.get(name, ()):
            if (e["key"] == key and math.hypot(*(pred - e["pred"])) <= move
                    and math.hypot(*(palm - e["palm"])) <= move
                    and abs(tracker._turn_est - e["turn"]) <= cfg.still_skip_turn_deg):
                x0, y0, x1, y1 = e["box"]
                if x1 > x0 and y1 > y0 and float(cv2.absdiff(small[y0:y1, x0:x1], e["ref"]).max()) <= cfg.still_skip_grey:
                    tracker._still_skip_n = getattr(tracker, "_still_skip_n", 0) + 1
                    _idle_count(tracker, name, lost, settle)
                    return None
    looked = [0]
    dark_tips = tracker._dark_tips

    def counted(*a, **k):
        looked[0] += 1
        return dark_tips(*a, **k)

    tracker._dark_tips = counted  # (an instance attribute for this call only)
    try:
        c = tracker._fold_search(image, name, pred, palm, lost, settle)
    finally:
        del tracker._dark_tips
    if c is None and tracker._fold_seen.get(name) is None and looked[0]:
        # (only a search that looked at the image: one that returned at once, e.g. a point just above
        # the fold zone, may run next frame with anchors moved a fraction of a pixel)
        box = _box(tracker, name, pred, palm, small.shape)
        x0, y0, x1, y1 = box
        e = {"key": key, "pred": np.array(pred, float), "palm": np.array(palm, float),
             "turn": float(tracker._turn_est), "box": box, "ref": small[y0:y1, x0:x1].copy()}
        mem[name] = (mem.get(name, []) + [e])[-_MEMOS:]
    else:
        mem.pop(name, None)
    return c


def _cells(small_shape, pts: np.ndarray, m: float) -> tuple[int, int, int, int]:
    """Cells (x0, y0, x1, y1) of the reduction covering the points ``pts`` (N, 2) px plus ``m`` px."""
    lo = np.floor((pts.min(axis=0) - m) / _SCALE).astype(int)
    hi = np.ceil((pts.max(axis=0) + m) / _SCALE).astype(int) + 1
    return (max(0, int(lo[0])), max(0, int(lo[1])), min(small_shape[1], int(hi[0])), min(small_shape[0], int(hi[1])))


def _unchanged(small: np.ndarray, e: dict, grey: float) -> bool:
    x0, y0, x1, y1 = e["box"]
    return x1 > x0 and y1 > y0 and float(cv2.absdiff(small[y0:y1, x0:x1], e["ref"]).max()) <= grey


def column_search(tr, image, name: str, rig, uv_w, w: str, v: str, expect, n, z_ref: float, tol: float,
                  away, min_sep: float):
    """``fold_column._search(...)`` (the same arguments), skipped (None) while its last run with the
    same finger and views found nothing, its anchors (the other view's point ``uv_w``, ``expect``,
    ``away``) moved at most ``still_skip_move_r`` tip radii, the turn at most
    ``still_skip_turn_deg``, and the 1/8 grey reduction of ``image`` over the box the search
    reads (``expect`` plus 9.5 tip radii: the 3x3 grid, its epipolar shift of up to 3 radii, the
    windows' half size, the mask margin and the refinement) is within ``still_skip_grey`` of the
    reduction it ran on (``TrackerConfig.still_skip_grey``; module docstring)."""
    from handmimic.vision import fold_column

    cfg = tr.cfg
    if cfg.still_skip_grey <= 0:
        return fold_column._search(tr, image, name, rig, uv_w, w, v, expect, n, z_ref, tol, away, min_sep)
    memo = getattr(tr, "_still_skip_col", None)
    if memo is None or memo[0] is not tr.filters:
        memo = tr._still_skip_col = (tr.filters, {})
    mem = memo[1]
    key = (name, w, v)
    r = tr.hand.radius
    move = cfg.still_skip_move_r * r
    small = _small(tr, image)
    pts = np.array([uv_w, expect, away], float)
    for e in mem.get(key, ()):
        if (float(np.abs(pts - e["pts"]).max()) <= move and abs(tr._turn_est - e["turn"]) <= cfg.still_skip_turn_deg
                and abs(min_sep - e["sep"]) <= move and abs(tol - e["tol"]) <= move
                and float(np.abs(np.asarray(n, float) - e["n"]).max()) <= 0.01
                and e["z"] is not None and z_ref is not None and abs(z_ref - e["z"]) <= 1.0
                and _unchanged(small, e, cfg.still_skip_grey)):
            tr._still_skip_n = getattr(tr, "_still_skip_n", 0) + 1
            return None
    found = fold_column._search(tr, image, name, rig, uv_w, w, v, expect, n, z_ref, tol, away, min_sep)
    if found is None:
        box = _cells(small.shape, np.asarray(expect, float)[None], 9.5 * r)
        x0, y0, x1, y1 = box
        e = {"pts": pts, "turn": float(tr._turn_est), "sep": float(min_sep), "tol": float(tol),
             "n": np.asarray(n, float).copy(), "z": None if z_ref is None else float(z_ref), "box": box,
             "ref": small[y0:y1, x0:x1].copy()}
        mem[key] = (mem.get(key, []) + [e])[-_MEMOS:]
    else:
        mem.pop(key, None)
    return found


def _copy(c):
    """A copy of candidate ``c`` that later steps may move without touching the remembered one."""
    q = copy.copy(c)
    q.uv, q.direction, q.centroid = c.uv.copy(), c.direction.copy(), c.centroid.copy()
    q.peaks = list(c.peaks)
    return q


def caps(tr, image, win):
    """``thumb.cap_tips(tr, image, win)`` (``thumb.follow``'s cap search), the last frame's caps again
    (copies) while the window is the same and the 1/8 grey reduction over it plus one tip radius is
    within ``still_reuse_grey`` grey levels of the reduction of the frame the caps were found on
    (``TrackerConfig.still_reuse_grey``; 0: always searched)."""
    from handmimic.vision import thumb

    grey = tr.cfg.still_reuse_grey
    if grey <= 0 or tr.bg.kind != "dark":
        return thumb.cap_tips(tr, image, win)
    small = _small(tr, image)
    e = getattr(tr, "_cap_still", None)
    if (e is not None and e["filters"] is tr.filters and e["win"] == tuple(win)
            and _unchanged(small, e, grey)):
        tr._still_reuse_n = getattr(tr, "_still_reuse_n", 0) + 1
        return [_copy(c) for c in e["cands"]]
    cands = thumb.cap_tips(tr, image, win)
    r = tr.hand.radius
    box = _cells(small.shape, np.array([win[:2], win[2:]], float), r)
    x0, y0, x1, y1 = box
    tr._cap_still = {"filters": tr.filters, "win": tuple(win), "box": box, "ref": small[y0:y1, x0:x1].copy(),
                     "cands": [_copy(c) for c in cands]}
    return cands


def window_tips(tr, image, crop, win, down, name: str):
    """``tr._dark_tips(image, crop, win, down)`` (a folded tip's search in its own Kalman window),
    the candidates found before again (copies) while ``win`` is the same, ``down`` (unit) the same within
    1e-4 (a weak candidate is put on the line along it), and the 1/8 grey reduction over the window plus two tip radii (the
    cap-centre placement reads round a candidate) within ``still_reuse_grey`` grey levels of the
    reduction they were found on (``TrackerConfig.still_reuse_grey``; 0: always searched)."""
    grey = tr.cfg.still_reuse_grey
    if grey <= 0 or tr.bg.kind != "dark":
        return tr._dark_tips(image, crop, win, down)
    small = _small(tr, image)
    memo = getattr(tr, "_still_win", None)
    if memo is None or memo[0] is not tr.filters:
        memo = tr._still_win = (tr.filters, {})
    e = memo[1].get(name)
    down = np.asarray(down, float)
    if (e is not None and e["win"] == tuple(win)
            and float(np.abs(down - e["down"]).max()) <= _DOWN_TOL
            and _unchanged(small, e, grey)):
        tr._still_reuse_n = getattr(tr, "_still_reuse_n", 0) + 1
        return [_copy(c) for c in e["cands"]]
    cands = tr._dark_tips(image, crop, win, down)
    r = tr.hand.radius
    box = _cells(small.shape, np.array([win[:2], win[2:]], float), 2.0 * r)
    x0, y0, x1, y1 = box
    memo[1][name] = {"win": tuple(win), "down": down.copy(), "box": box, "ref": small[y0:y1, x0:x1].copy(),
                     "cands": [_copy(c) for c in cands]}
    return cands
