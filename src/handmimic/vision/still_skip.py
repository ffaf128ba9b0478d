"""A fruitless fold search is not run again on a still image (``TrackerConfig.still_skip_grey``).

Speed ("refined", dark background only; the wall path is unchanged). The fold searches
(:meth:`FingertipTracker._fold_search`: a folding finger's band below its point, a folded tip's
settle search, a lost finger's axis line) run on every frame and cost 1-4 ms each; most find
nothing, frame after frame, while the hand is held still (a fist, a held pinch: about half the
frames of every benchmark sequence, and the frames ``bench speed``'s median falls on).

A search that found nothing at all (no end passed its tests, so ``_fold_seen`` is None: no
confirmation is pending) is remembered with its inputs: the finger's state (folded, lost,
settle), its predicted point and the palm centre (px), the hand's turn estimate (deg) and the
frame's 1/8 grey reduction (INTER_AREA, as ``_still_image``) over a box holding everything the
search reads (the point, the palm centre, the band below the point, plus the windows' half size
and the mask margin). On a later frame the search is skipped, with the same outcome (None,
``_fold_seen`` still None), while the state is the same, the point and palm centre moved at most
``still_skip_move_r`` tip radii, the turn at most ``still_skip_turn_deg``, and no cell of the
reduction over that box differs from the remembered one by more than ``still_skip_grey`` grey
levels (compared with the reduction of the search that ran, so a slow drift adds up and ends the
skipping). Any search that runs (found something, or the inputs changed) replaces the memory; a
(re)start of the tracker clears it.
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
    key = (bool(tracker.folded.get(name)), bool(lost), bool(settle))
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
