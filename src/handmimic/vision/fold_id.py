"""A one-view fold's other view: its unfolded filter left on a neighbour's open tip (beyond the paper).

When a long finger X (index, middle, ring) folds, one view's tracker may find the fold while the
other's filter, still looking for an upright tip, slides up onto the neighbour's open tip (the oblique
right view of M and IM: the middle's filter on the ring's tip). The neighbour Y's own filter is then
pushed away (onto the little finger's tip, down its own body) and the stereo match of Y pairs the good
view's tip with a wrong point (M seed 0: the ring 22 mm off; M s18, IM s3 the same; the matcher itself
places X's point from the folded view along its epipolar line, so X is fine).

The rig tells which view's point is Y's: a 3-D tip lies on the epipolar line of its point in the
other view. :func:`check` (``TrackerConfig.fold_id_r``, tip radii; the Pipeline calls it after both
trackers and :mod:`fold_cross`, before stereo; ``refined``, dark background): for X folded in view A
only, and a neighbour Y of index..ring folded in neither view and open in A (above its fold zone, where
the fold search starts), when view B's X point lies within ``fold_id_r`` radii of the epipolar line of
A's Y point (and triangulates with it inside the hand's depth band around the matcher's reference
depth), B's own Y point lies off that line by more than twice that (or B has none), and B shows X's fold
-- a dark rounded end on the epipolar line of A's folded X point (:func:`fold_cross._partner`, the
search of ``fold_cross_repick``) -- B's filters are relabelled: Y takes X's point (the open tip both
views agree on), and X takes that end as folded. A's fold is not trusted within ``_LOST_FRAMES`` frames
of X being lost in A: a lost finger's fold search takes any dark end on its axis line, the folding
neighbour's included (TM seed 0: the right ring, lost to the middle's filter on its tip, found "folded"
131 px off; relabelling the left view by it put both fingers 100 mm off).

Measured (``fold_id_r`` 0.6 against 0 = 1500da2, the benchmark's renders, 640x480, noise 0; the
check acts on a sequence or leaves it exactly as before): seeds 0-19 of M R IM IR MR IMR TMR TIR TIM
TIMR CH TI TM I (280 sequences) it acted on 13 and won 5, lost none: M s0 s18 (the right ring 22-30 mm
off), IM s3 (the right ring found "folded" on its own body, 58.6 mm), TIR s4 (the left middle and ring
130 px off, 122 mm), TMR s18 (the left index lost, the middle's filter on its tip); M 85 -> 95 %,
IM 85 -> 90, TIR 60 -> 65, TMR 30 -> 35 (tuning seeds 70.6 -> 72.1 % overall). IM s0, TIM s4 and TM s4
still fail on the folded middle's own 2-D point (TIM s4's ring 104 mm -> within 15). Held-out seeds
20-25 of the same 14 movements: won IM s25, MR s21, lost none (IM 3 -> 4 of 6, MR 4 -> 5). Off-default
(``--noise 8 --vary-look --distortion --principal-offset``, seeds 0-2, the same 14): no verdict changed
(57.1 %). On by default (0.6, the tolerance of :mod:`fold_cross`). The colour wall (the real video) never
runs it (:func:`active`: dark background only).

No threshold is fitted to a seed: the test is the epipolar geometry of the two views with the tip
radius as its unit (the tolerance of :mod:`fold_cross`), the depth band that of ``fold_cross_band``.
"""

from __future__ import annotations

import math

import numpy as np

from handmimic.vision import fold_cross

LONG = ("index", "middle", "ring")
_LOST_FRAMES = 10  # a fold A found within this many frames of X being lost there is not trusted


def active(left_tr, right_tr) -> bool:
    """Is the check on (``fold_id_r`` > 0, ``refined`` with the fold search, dark background)?"""
    cfg = left_tr.cfg
    return (right_tr is not None and cfg.fold_id_r > 0 and cfg.fold_on
            and getattr(left_tr, "bg", None) is not None and left_tr.bg.kind == "dark")


def one_view_folds(trs):
    """(X, a, b) for each long finger X folded in view ``trs[a]`` only (``b`` the other view), unless
    A's fold was found within ``_LOST_FRAMES`` frames of X being lost there (the lost finger's search
    takes any dark end on its axis line: TM s0; :func:`check` records the losses)."""
    for x in LONG:
        fl = [bool(trs[0].folded.get(x)), bool(trs[1].folded.get(x))]
        if fl[0] == fl[1]:
            continue
        a = 0 if fl[0] else 1  # the view holding X folded
        t = trs[a].__dict__.get("_fold_id_lost", {}).get(x)
        if t is not None and 0 <= trs[a].frame - t <= _LOST_FRAMES:
            continue
        yield x, a, 1 - a


def _fold_at(tr, res, name: str, uv) -> None:
    """Tracker ``tr`` takes ``uv`` as ``name``'s folded tip found now (as its step 5 does for a fold)."""
    cfg = tr.cfg
    kf = tr.filters[name]
    rm = cfg.fold_r_meas
    kf.kf.measurementNoiseCov = np.diag([rm**2, rm**2]).astype(np.float32)
    kf.init(np.asarray(uv, float), r_std=cfg.r_meas)
    tr.folded[name] = True
    tr._folded_at[name] = tr.frame
    tr.finger_lost[name] = False
    tr.missed[name] = 0
    tr.spin[name] = 0.0
    tr._fold_seen[name] = None
    if res is not None and res.points is not None:
        res.points[name] = (float(uv[0]), float(uv[1]))


def _open(tr, res, name: str) -> bool:
    """Is ``name``'s point in this view an open finger's: above its fold zone (``fold_zone`` of the open
    hand's reach from the palm centre, along its axis turned with the hand), the place the tracker's fold
    search starts below? (A folding neighbour is no fixed tip to relabel by: TM seed 0.)"""
    from handmimic.vision.tracker import _rot

    p = (res.points or {}).get(name)
    palm = (getattr(res, "extra", None) or {}).get("palm")
    if p is None or palm is None:
        return False
    ax = _rot(tr.hand.directions[name], tr._turn_est)
    a = float((np.asarray(p, float) - np.asarray(palm, float)) @ ax)
    return a > tr.cfg.fold_zone * tr._reach[name] * tr.hand.palm_radius


def check(left_tr, right_tr, left_res, right_res, images, rig, z_ref) -> list[str]:
    """Relabel a one-view fold's other view (see the module docstring). ``images``: (left, right)
    grey frames; ``z_ref``: the matcher's reference depth, mm (None: nothing is done). Returns what
    was done, ``"view:Y<-X"`` and ``"view:X folded"``."""
    out: list[str] = []
    for tr, res in ((left_tr, left_res), (right_tr, right_res)):
        # each view's last frame with each long finger lost (its point None while tracking)
        seen = tr.__dict__.setdefault("_fold_id_lost", {})
        if res is not None and res.state == "tracking":
            for k in LONG:
                if (res.points or {}).get(k) is None:
                    seen[k] = tr.frame
    if z_ref is None or left_res is None or right_res is None or left_res.state != "tracking" \
            or right_res.state != "tracking":
        return out
    r = 0.5 * (left_tr.hand.radius + right_tr.hand.radius)
    tol = left_tr.cfg.fold_id_r * r
    trs, ress, views = (left_tr, right_tr), (left_res, right_res), ("left", "right")

    def epi(a: int, pa, pb) -> float:  # pa in view a, pb in the other view
        return fold_cross._epi(rig, pa, pb) if a == 0 else fold_cross._epi(rig, pb, pa)

    def band(a: int, pa, pb) -> bool:
        return fold_cross._in_band(rig, pa, pb, z_ref) if a == 0 else fold_cross._in_band(rig, pb, pa, z_ref)

    for x, a, b in one_view_folds(trs):
        pa_x = (ress[a].points or {}).get(x)
        pb_x = (ress[b].points or {}).get(x)
        if pa_x is None or pb_x is None:
            continue
        pa_x, pb_x = np.asarray(pa_x, float), np.asarray(pb_x, float)
        for y in LONG:
            if y == x or left_tr.folded.get(y) or right_tr.folded.get(y):
                continue
            pa_y = (ress[a].points or {}).get(y)
            pb_y = (ress[b].points or {}).get(y)
            if pa_y is None:
                continue
            pa_y = np.asarray(pa_y, float)
            if not _open(trs[a], ress[a], y):
                continue  # Y folding in A: no open tip B's X could have slid onto
            if epi(a, pa_y, pb_x) > tol or not band(a, pa_y, pb_x):
                continue  # B's X point is no tip A's Y could be
            if pb_y is not None and epi(a, pa_y, np.asarray(pb_y, float)) <= 2.0 * tol:
                continue  # B's own Y point is on the line: nothing to relabel
            found = fold_cross._partner(trs[b], images[b], x, rig, pa_x, views[a], views[b], z_ref, tol)
            if found is None or math.hypot(*(found - pb_x)) <= tol:
                continue  # B shows no fold of X on A's line (apart from where B's X point is)
            fold_cross._set(trs[b], ress[b], y, pb_x)
            trs[b].finger_lost[y] = False
            trs[b].missed[y] = 0
            _fold_at(trs[b], ress[b], x, found)
            out += [f"{views[b]}:{y}<-{x}", f"{views[b]}:{x} folded"]
            break
    return out
