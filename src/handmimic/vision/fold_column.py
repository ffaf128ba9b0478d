"""Two folded neighbours on one finger's column in one view (beyond the paper).

When two neighbouring long fingers (index/middle, middle/ring) are both folded over the palm, each
tracker places each folded tip alone (``FingertipTracker._fold_candidate`` and its settle search,
which looks only below the current point and within ``fold_lateral_r`` radii of it). In one view the
settle search of one finger may end on the neighbour's folded phalanx or cap: both points then lie on
one finger's column, across the hand less than a tip radius apart, where the two fingers' folded tips
lie about two tip radii apart (the fingers' width; TMR seed 13: the right ring on the middle's middle
phalanx, 20.7 px off, 12.6 px from the middle's tip; seed 16: the left middle on the ring's tip).
Nothing in the view can bring the intruder back: its settle search only looks lower, on the wrong
column.

:func:`check` (``TrackerConfig.fold_column_r``, tip radii; the Pipeline calls it after
:mod:`fold_cross` and :mod:`fold_id`, before stereo; ``refined``, dark background): for two neighbours
X, Y folded in view V whose points lie within ``fold_column_r`` radii of each other across the hand
(along the normal of their open-hand axes, turned with the hand), the intruder is the one whose point
lies farther across from its own open-hand axis line (the set-up frame's tip + axis, turned with the
hand and moved with the palm centre: the calibrated hand's own column). Its new place must be a dark
rounded end of the fold search's kind (``FingertipTracker._dark_tips``, pointing down the finger, the
finger's body above it) on the epipolar line of the intruder's point in the other view W (within
``fold_cross_r`` radii), triangulating inside the hand's depth band, across from the neighbour's point
by the open hand's column spacing (within one tip radius), and at least ``fold_column_r`` radii across
from the neighbour's point. When there is no such end nothing changes; when there is, the intruder's
point and filter move there (as a folded tip found now).

The lines' spacing is taken at the good point's height (the fingers' axes converge toward the wrist);
the folded tips of two neighbours lie about 2-2.7 tip radii apart across the hand on the renders, a
collision at under 1 radius. A found end within one tip radius of the judged intruder's own point means
the judgement was wrong (TIMR s12: the ring, 0.7 px off, was moved 3 px and the sequence lost): the other
finger is then tried as the intruder.

Measured (``fold_column_r`` 1.0 against 0, evaluate_sequence on the benchmark's renders, 640x480, noise
0): TMR MR IMR TIM IM TIMR CH x seeds 0-19 (124 rendered) it acted on 23 and won TMR s6 (the right ring
27.0 -> 1.5 px), MR s18, IMR s19, TIM s4, lost none (TMR 7 -> 8, MR 10 -> 11 of 14, IMR 15 -> 16, TIM
8 -> 9 of 20); it also fixed TMR s13's right ring (20.7 -> 3.1 px) and s16's left middle (15.8 -> 0.9
px), which still fail on their other folded tips' 3-8 px (toward the knuckle). Held-out seeds 20-25 of
the same 7 (42): acted on 5, no verdict changed. Off-default (``--noise 8 --vary-look --distortion
--principal-offset``, seeds 0-2, the same 7, ``bench movements``): MR s1 won, IM s1 lost -- a lucky pass
lost: without the check the left index and middle lie 32.5 and 34.8 px off, with it 5.3 and 0.1 px
(tips 12.5 / 8.1 -> 9.8 / 4.5 mm), but the index's PIP ends 16.2 deg off (11.3 before). TMR s19 (the
right ring on the middle's column) is not moved: the left ring is not folded and 30 px off, so its
epipolar line holds no end of the ring.
"""

from __future__ import annotations

import math

import numpy as np

from handmimic.vision import fastmask, fold_cross, still_skip

PAIRS = (("index", "middle"), ("middle", "ring"))
LITTLE_PAIR = ("ring", "little")  # (fold_column_little) the little is tracked, not reported


def _point(tr, res, k):
    """``k``'s point in this view (px) or None; the little's from ``res.extra`` (it is not reported), and
    only while its tracker has it folded and not lost."""
    if k == "little":
        if not tr.folded.get("little") or tr.finger_lost.get("little"):
            return None
        return (getattr(res, "extra", None) or {}).get("little")
    return (res.points or {}).get(k)


def _move(tr, res, name, uv) -> None:
    """:func:`fold_id._fold_at`; for the little its point goes to ``res.extra`` (never ``res.points``)."""
    from handmimic.vision.fold_id import _fold_at

    if name != "little":
        _fold_at(tr, res, name, uv)
        return
    _fold_at(tr, None, name, uv)
    if res is not None and getattr(res, "extra", None) is not None:
        res.extra["little"] = (float(uv[0]), float(uv[1]))


def active(left_tr, right_tr) -> bool:
    """Is the check on (``fold_column_r`` > 0, ``fold_cross_r`` > 0, ``refined`` with the fold search, dark
    background)?"""
    cfg = left_tr.cfg
    return (right_tr is not None and getattr(cfg, "fold_column_r", 0.0) > 0 and cfg.fold_cross_r > 0
            and cfg.fold_on and getattr(left_tr, "bg", None) is not None and left_tr.bg.kind == "dark")


def _lines(tr, res):
    """Each long finger's open-hand axis line in this view now: (point on it, unit axis, unit normal),
    the set-up frame's tip turned with the hand (``_turn_est``) about the palm centre and moved with it;
    None without a palm centre."""
    palm = (getattr(res, "extra", None) or {}).get("palm")
    if palm is None:
        return None
    palm = np.asarray(palm, float)
    return {k: axis_line(tr, k, palm) for k in ("index", "middle", "ring", "little")
            if k in tr.hand.directions and k in tr.hand.tips}


def axis_line(tr, k: str, palm: np.ndarray):
    """Long finger ``k``'s open-hand axis line in this view now, the palm centre at ``palm``: (point on
    it, unit axis, unit normal), the set-up frame's tip and axis turned with the hand (``_turn_est``)
    about the palm centre and moved with it (the column the calibrated finger folds down)."""
    from handmimic.vision.tracker import _rot

    hand, turn = tr.hand, tr._turn_est
    ax = np.asarray(_rot(hand.directions[k], turn), float)
    return (palm + np.asarray(_rot(hand.tips[k] - hand.palm_centre, turn), float), ax,
            np.array([-ax[1], ax[0]]))


def _at(line, p) -> np.ndarray:
    """The point of an axis line (point, unit axis, normal) across from ``p`` (at its height along the axis)."""
    b, ax, _ = line
    return b + float((p - b) @ ax) * ax


def _search(tr, image, name: str, rig, uv_w, w: str, v: str, expect, n, z_ref: float, tol: float,
            away, min_sep: float):
    """A dark rounded end for ``name`` in view ``v`` (tracker ``tr``) near ``expect`` (within one tip radius
    across ``n``), on the epipolar line of ``uv_w`` (view ``w``) within ``tol`` px, inside the hand's
    depth band, and at least ``min_sep`` px across from ``away`` (the neighbour's point); None if none."""
    from handmimic.vision.segment import feature_crop
    from handmimic.vision.tracker import _rot

    r = tr.hand.radius
    h, wd = image.shape[:2]
    half = 2.5 * r
    ax = np.asarray(_rot(tr.hand.directions[name], tr._turn_est), float)
    nn = np.array([-ax[1], ax[0]])
    # where the column meets the epipolar line of the other view's point (undistorted pixels; the
    # window's centre only): the extraction keeps a window's few best groups, so windows are tiled
    # one tip radius apart around that place
    ctr = np.asarray(expect, float)
    line = rig.epipolar_lines(rig.undistort_points(np.asarray([uv_w], float), w), v)[0]
    e_u = rig.undistort_points(ctr[None], v)[0]
    den = float(line[0] * ax[0] + line[1] * ax[1])
    if abs(den) > 0.3:
        t = -float(line[0] * e_u[0] + line[1] * e_u[1] + line[2]) / den
        if abs(t) <= 3.0 * r:
            ctr = ctr + t * ax
    centres = [ctr + i * r * ax + j * r * n for i in (-1, 0, 1) for j in (-1, 0, 1)]
    cs = np.array(centres)
    mwin = (int(max(0, cs[:, 0].min() - half - 3 * r)), int(max(0, cs[:, 1].min() - half - 3 * r)),
            int(min(wd, cs[:, 0].max() + half + 3 * r + 1)), int(min(h, cs[:, 1].max() + half + 3 * r + 1)))
    if mwin[2] - mwin[0] < 4 or mwin[3] - mwin[1] < 4:
        return None
    mask = fastmask.hand_mask_bool(image, tr.bg, mwin, tr.hand.polarity)
    cos_d = math.cos(math.radians(tr.cfg.fold_direction_deg))
    cands, seen = [], []
    for cc in centres:
        win = (int(max(0, cc[0] - half)), int(max(0, cc[1] - half)),
               int(min(wd, cc[0] + half + 1)), int(min(h, cc[1] + half + 1)))
        if win[2] - win[0] < 4 or win[3] - win[1] < 4:
            continue
        for c in tr._dark_tips(image, feature_crop(image, tr.bg, win), win, -ax):
            if any(math.hypot(*(c.uv - q)) < 0.5 * r for q in seen):
                continue  # (windows overlap)
            seen.append(np.asarray(c.uv, float))
            cands.append(c)
    best, bd = None, None
    for c in cands:
        if not c.edge_found or float(c.direction @ -ax) < cos_d:
            continue
        uv = np.asarray(c.uv, float)
        if abs(float((uv - expect) @ n)) > r or abs(float((uv - away) @ n)) < min_sep:
            continue
        if not tr._body_above(mask, mwin, c.uv, ax, nn, r, 2.0 * r):
            continue
        pl, pr = (uv, uv_w) if v == "left" else (uv_w, uv)
        if fold_cross._epi(rig, pl, pr) > tol or not fold_cross._in_band(rig, pl, pr, z_ref):
            continue
        d = math.hypot(*(uv - expect))
        if bd is None or d < bd:
            best, bd = uv.copy(), d
    return best


def check(left_tr, right_tr, left_res, right_res, images, rig, z_ref, cross_state=None) -> list[str]:
    """Move an intruding folded point back to its own column (see the module docstring). ``images``:
    (left, right) grey frames; ``z_ref``: the matcher's reference depth, mm (None: nothing is done);
    ``cross_state``: :func:`fold_cross.hold`'s dict, whose agreed pair for a moved finger becomes the new
    pair (else hold would put the move back next frame). Returns the moved ``view:name``."""
    out: list[str] = []
    if z_ref is None or left_res is None or right_res is None or left_res.state != "tracking" \
            or right_res.state != "tracking":
        return out
    trs, ress, views = (left_tr, right_tr), (left_res, right_res), ("left", "right")
    for a in (0, 1):
        b = 1 - a
        tr, res = trs[a], ress[a]
        r = tr.hand.radius
        sep_min = tr.cfg.fold_column_r * r
        tol = tr.cfg.fold_cross_r * 0.5 * (left_tr.hand.radius + right_tr.hand.radius)
        lines = None
        pairs = PAIRS + ((LITTLE_PAIR,) if getattr(tr.cfg, "fold_column_little", False) else ())
        for x, y in pairs:
            if not (tr.folded.get(x) and tr.folded.get(y)):
                continue
            px, py = _point(tr, res, x), _point(tr, res, y)
            if px is None or py is None:
                continue
            if lines is None:
                lines = _lines(tr, res)
                if lines is None:
                    break
            if x not in lines or y not in lines:
                continue
            px, py = np.asarray(px, float), np.asarray(py, float)
            n = lines[x][2] + lines[y][2]
            n /= float(np.linalg.norm(n)) + 1e-12
            if abs(float((px - py) @ n)) >= sep_min:
                continue  # on two columns
            off = {k: abs(float((p - lines[k][0]) @ lines[k][2])) for k, p in ((x, px), (y, py))}
            order = ((x, y), (y, x)) if off[x] > off[y] else ((y, x), (x, y))
            found = None
            for bad, good in order:
                pb = _point(trs[b], ress[b], bad)
                if pb is None:
                    continue  # no point in the other view to search along
                p_bad, p_good = (px, py) if bad == x else (py, px)
                # the open hand's columns, across, at the height of the good point (the fingers' axes
                # converge toward the wrist)
                expect = p_good + (_at(lines[bad], p_good) - _at(lines[good], p_good)) @ n * n
                found = still_skip.column_search(tr, images[a], bad, rig, np.asarray(pb, float), views[b], views[a],
                                                 expect, n, z_ref, tol, p_good, sep_min)  # (still_skip_grey)
                if found is not None and math.hypot(*(found - p_bad)) < r:
                    found = None  # its own end where it is: the other one is the intruder
                if found is not None:
                    break
            if found is None:
                continue
            _move(tr, res, bad, found)
            out.append(f"{views[a]}:{bad}" + ("/little" if (x, y) == LITTLE_PAIR else ""))
            if cross_state is not None and bad != "little":
                pair = (found.copy(), np.asarray(pb, float).copy()) if a == 0 else \
                    (np.asarray(pb, float).copy(), found.copy())
                cross_state[bad] = pair
                cross_state.get("_pending", {}).pop(bad, None)
                cross_state.get("_bright", {}).pop(bad, None)
    return out
