"""A folded tip held on the middle phalanx's end above the distal phalanx (beyond the paper).

In the fist a folded long finger shows, from the front, its lit middle phalanx, a dark DIP crease, and
below it the distal phalanx as a short darker segment whose lower end is a dark line on the brighter
palm. The fold search (``FingertipTracker._fold_candidate``, its settle search) can stop on the middle
phalanx's lower end, just above the crease: the extraction finds no rounded end on the short distal
segment (CH s45's left middle: two candidates at the crease, both pointing up the finger; none at the
tip), so the tip is held one phalanx too high in both views (CH s45 middle 24.7 / 22.3 px, TIMR s11
27 / 27 px, toward the knuckle), the 3-D tip 13-14 mm off.

:func:`apply` (``TrackerConfig.fold_distal_r``, tip radii; the Pipeline calls it after
:mod:`fold_column`; ``refined``, dark background): for each long finger folded in a view while index,
middle and ring are all folded there (the fist), the grey level is sampled down the finger's axis from
its point (turned with the hand; the median of three lines 0.3 tip radii apart across it). When the
profile shows, below the point, a crease (a minimum at 0.3-2 radii at least ``fold_distal_dip`` grey
levels darker than the point), then a segment (over 0.4-1.2 radii past the crease) brighter than the
crease by ``0.5 * fold_distal_dip`` and darker than the point by ``0.3 * fold_distal_dip``, then an end
line (a minimum 1-``fold_distal_r`` radii past the crease, ``fold_distal_dip`` darker than the segment,
which is flat between them to 0.6 ``fold_distal_dip``)
with a rise of ``fold_distal_dip`` after it within one radius, the point moves to ``fold_distal_inset``
radii above the end line (the distal phalanx's tip seen from the front). A point already on the distal
segment has the end line and the bright palm directly below it: no segment darker than the point follows
its first minimum, and nothing moves.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

LONG = ("index", "middle", "ring")


def dark_fold_on(tr, key: str) -> bool:
    """Is the fold move of ``TrackerConfig.<key>`` on: > 0, the fold search, dark background
    (this module's and :mod:`fold_end`'s)?"""
    cfg = tr.cfg
    return (getattr(cfg, key, 0.0) > 0 and cfg.fold_on and getattr(tr, "bg", None) is not None
            and tr.bg.kind == "dark")


def active(left_tr, right_tr) -> bool:
    """Is it on (``fold_distal_r`` > 0, the fold search, dark background)?"""
    return dark_fold_on(left_tr, "fold_distal_r")


def folded_profiles(tr, res, img, t_max_r: float, skip=None):
    """For each long finger folded, held and reported in this view (``skip(name)`` true: left out):
    (name, its point, the unit direction down its axis turned with the hand, and :func:`profile`'s
    (t, level) down to ``t_max_r`` tip radii). The grey image is made once, on the first finger."""
    from handmimic.vision.tracker import _rot

    r = tr.hand.radius
    grey = None
    for name in LONG:
        p = (res.points or {}).get(name)
        if p is None or not tr.folded.get(name) or tr.finger_lost.get(name):
            continue
        if skip is not None and skip(name):
            continue
        if grey is None:
            grey = img if img.ndim == 2 else cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
        down = -np.asarray(_rot(tr.hand.directions[name], tr._turn_est), float)
        ts, v = profile(grey, p, down, r, t_max_r * r)
        yield name, p, down, ts, v


def profile(grey: np.ndarray, p, down, r: float, t_max: float) -> tuple[np.ndarray, np.ndarray]:
    """Grey levels down ``down`` (unit) from ``p`` (px): (t, level), t from -0.5 r to ``t_max`` px in 1 px
    steps, each the median of three lines -0.3, 0, +0.3 tip radii across (bilinear)."""
    down = np.asarray(down, float)
    n = np.array([-down[1], down[0]])
    ts = np.arange(-0.5 * r, t_max + 1e-6, 1.0)
    offs = np.array([-0.3, 0.0, 0.3]) * r
    pts = (np.asarray(p, float)[None, None, :] + ts[:, None, None] * down[None, None, :]
           + offs[None, :, None] * n[None, None, :])
    mx = pts[..., 0].astype(np.float32)
    my = pts[..., 1].astype(np.float32)
    vals = cv2.remap(grey, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return ts, np.median(vals.astype(np.float32), axis=1)


def find(ts: np.ndarray, v: np.ndarray, r: float, dip: float, reach_r: float, inset_r: float,
         end_dip: float | None = None) -> float | None:
    """The distance down the axis (px) to place the tip at, from a profile (:func:`profile`), or None
    (see the module docstring for the pattern). ``end_dip``: the end line's depth below the segment (grey
    levels; None: ``dip``)."""
    def window(a, b):
        return (ts >= a) & (ts <= b)

    at = window(-0.3 * r, 0.3 * r)
    if not at.any():
        return None
    l0 = float(np.median(v[at]))
    w1 = window(0.3 * r, 2.0 * r)
    if not w1.any():
        return None
    i1 = int(np.flatnonzero(w1)[np.argmin(v[w1])])
    t1, v1 = float(ts[i1]), float(v[i1])
    if v1 > l0 - dip:
        return None  # no crease below the point
    wp = window(t1 + 0.4 * r, t1 + 1.2 * r)
    if not wp.any():
        return None
    seg = float(np.median(v[wp]))
    if not (v1 + 0.5 * dip < seg < l0 - 0.3 * dip):
        return None  # past the minimum the palm (brighter than the point) or no segment
    w2 = window(t1 + 1.0 * r, t1 + reach_r * r)
    if not w2.any():
        return None
    i2 = int(np.flatnonzero(w2)[np.argmin(v[w2])])
    t2, v2 = float(ts[i2]), float(v[i2])
    if v2 > seg - (dip if end_dip is None else end_dip):
        return None  # no end line
    wf = window(t1 + 0.4 * r, t2 - 0.4 * r)
    if wf.any() and float(v[wf].max() - v[wf].min()) > 0.6 * dip:
        return None  # not one flat segment (a slope of the palm or the thumb below the crease)
    wr = window(t2, t2 + 1.0 * r)
    if float(v[wr].max()) < v2 + dip:
        return None  # a dark region, not the end's line on the palm
    t = t2 - inset_r * r
    return t if t > t1 else None


def _taken(tr, res, name: str, uv, dist: float) -> bool:
    """Is another tracked tip of this view (thumb, index, middle, ring: the reported point; the little:
    its filter) within ``dist`` px of ``uv``?"""
    others = [(k, (res.points or {}).get(k)) for k in ("thumb",) + LONG if k != name]
    if not tr.finger_lost.get("little", True) and "little" in tr.filters:
        others.append(("little", tr.filters["little"].position))
    for _, q in others:
        if q is not None and math.hypot(float(q[0]) - uv[0], float(q[1]) - uv[1]) < dist:
            return True
    return False


def apply(left_tr, right_tr, left_res, right_res, images, cross_state=None) -> list[str]:
    """Move folded tips held above the distal phalanx down onto it (module docstring). ``images``: the
    (left, right) frames; ``cross_state``: :func:`fold_cross.hold`'s dict, whose pair for a moved finger
    is dropped (else hold would put the move back). Returns the moved ``view:name``."""
    from handmimic.vision.fold_id import _fold_at

    out: list[str] = []
    for tr, res, img, view in ((left_tr, left_res, images[0], "left"), (right_tr, right_res, images[1], "right")):
        if tr is None or res is None or res.state != "tracking" or img is None:
            continue
        if not all(tr.folded.get(k) for k in LONG):
            continue  # the fist only (two-finger folds: not measured)
        cfg = tr.cfg
        r = tr.hand.radius

        def fresh(name, tr=tr, cfg=cfg):  # (fold_distal_after) found folded only now: the finger may still curl
            return tr.frame - tr._folded_at.get(name, tr.frame) < cfg.fold_distal_after

        for name, p, down, ts, v in folded_profiles(tr, res, img, 2.0 + cfg.fold_distal_r + 1.0, fresh):
            t = find(ts, v, r, cfg.fold_distal_dip, cfg.fold_distal_r, cfg.fold_distal_inset,
                     cfg.fold_distal_end_dip or None)
            if t is None:
                continue
            uv = np.asarray(p, float) + t * down
            if not (math.isfinite(uv[0]) and math.isfinite(uv[1])):
                continue
            if cfg.fold_distal_clear_r > 0 and _taken(tr, res, name, uv, cfg.fold_distal_clear_r * r):
                continue  # (fold_distal_clear_r) another finger's point is there: the move would merge them
            _fold_at(tr, res, name, uv)
            out.append(f"{view}:{name}")
            if cross_state is not None:
                cross_state.pop(name, None)
                cross_state.get("_pending", {}).pop(name, None)
                cross_state.get("_bright", {}).pop(name, None)
    return out


def keep_moved(moved_at: dict, moved: list[str], left_tr, right_tr) -> dict:
    """Update ``moved_at`` (finger -> the views whose point :func:`apply` moved, in place): add this frame's
    ``moved`` (``view:name``), drop a view where the finger is no longer folded or is lost, and a finger
    with no view left. For ``IKConfig.fold_tip_inset_distal``."""
    for m in moved:
        view, name = m.split(":")
        moved_at.setdefault(name, set()).add(view)
    trs = {"left": left_tr, "right": right_tr}
    for name in list(moved_at):
        keep = {v for v in moved_at[name] if trs[v] is not None and trs[v].folded.get(name)
                and not trs[v].finger_lost.get(name)}
        if keep:
            moved_at[name] = keep
        else:
            del moved_at[name]
    return moved_at
