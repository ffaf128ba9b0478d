"""A folded tip on a neighbour's fold, re-found on the good view's epipolar line (beyond the paper).

In the fist (CH, TIMR) one view's folded index/middle/ring point often sits on ANOTHER finger's
folded cap (the neighbour's, the little finger's) while the other view holds the finger's own tip
(session 9, the last frames of the 20 failing CH/TIMR seeds of 0-19: 17 of the 2-D points >= 10 px
off lay on a neighbour's cap, few on the finger's own knuckle). The stereo pair of such a finger is
then off its epipolar line, or on it at the neighbour's depth, and the IK ends 15-45 mm off.

The calibrated hand model tells which finger a folded point can belong to: with the palm the solver
holds (MapPalm, turned with the forearm in the fist), each long finger's folded tip lies near its
*fold line*, the segment from its MCP to the tip at the fold prior's posture (``IKConfig.fold_prior``
of the limits, no abduction), projected into each view; the little finger's line is the ring's moved
by the ring-minus-middle knuckle spacing (the solver has no little finger). A view's point whose own
finger's line is farther than another finger's line by more than ``fold_line_r`` tip radii is taken for
that other finger's cap. :func:`apply` (Pipeline hook after :mod:`fold_id`; refined, dark background,
both views tracking): for a finger both trackers hold folded whose point is such a capture in ONE view
only (the other view's point nearest its own line), the captured view looks for a partner of the good
view's point -- a dark rounded end of the fold search's kind on the good point's epipolar line (within
``fold_cross_r`` radii), triangulating inside the hand's depth band (:func:`fold_cross._partner`'s
search) -- that lies nearest the finger's own fold line; that end becomes the captured view's point
(point and filter). A capture in both views, or no such end, leaves the points as they were.

``fold_line_ncc`` (with ``fold_line_r``): where that view shows no such dark end (CH s7: the ring's true
right tip is no end the search finds, the little's is), the good view's patch is correlated along its
epipolar line where the finger's own fold line is the nearest (:func:`_partner_ncc`).

Measured (session 9, ``fold_line_r`` 1.0 + ``fold_line_ncc`` 0.5 against off, evaluate_sequence on the
benchmark's renders): CH + TIMR seeds 0-19 17 -> 16 of 40. The 2-D is fixed where it acts (CH s15 right
middle 26 -> 5 px, CH s2 left middle 42 -> 10 px and left index 25 -> 1 px, CH s0 right index 35 -> 16 px,
TIMR s14 right ring 31 -> 3 px, TIMR s16 right middle 17 -> 7 px) and CH s0/s4/s7/s15's ring or middle
tips pass, but those sequences still fail on PIP angles (16-19 deg), and CH s10 / TIMR s10 are lucky
passes lost: the base solved the middle on one ray (the other view's point missing, 3-8 mm), the
re-found pair has both points 4-8 px toward the DIP and the two-ray solve ends 17-18 mm off. Held-out
(seeds 20-25, CH + TIMR): 2 -> 2 of 12. With ``IKConfig.fold_tip_inset`` 0.15: 18 -> 17 of 40 (CH s10
lost). Off by default. Unchanged where it does not act: a capture in both views (CH s11 and TIMR s2:
the ring on the little's / the middle's cap in both views, a consistent pair) and a settle search that
creeps back onto the neighbour a few px a frame (CH s7 right ring: re-found at frame 53, back on the
little by frame 62: under ``fold_cross``'s jump tolerance).

No threshold is fitted to a seed: the unit is the tip radius, the lines come from the calibration and
the held palm, the pairing from the rig's epipolar geometry.
"""

from __future__ import annotations

import math

import numpy as np

from handmimic.vision import fold_cross

LONG = ("index", "middle", "ring")
_HALF_R = 2.5  # the partner search's window half-size, tip radii (fold_cross._partner's)


def active(left_tr, right_tr, solver) -> bool:
    """Is the check on (``fold_line_r`` > 0, ``refined`` with the fold search, dark background, a
    stereo solver with a palm)?"""
    cfg = left_tr.cfg
    return (right_tr is not None and getattr(cfg, "fold_line_r", 0.0) > 0 and cfg.fold_on
            and getattr(left_tr, "bg", None) is not None and left_tr.bg.kind == "dark"
            and solver is not None and getattr(solver, "_maps", None) is not None
            and getattr(solver, "_wrist", None) is not None)


def fold_lines_3d(solver) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """finger -> (MCP (3,), fold-prior tip (3,)), mm, left camera frame, from ``solver`` (a
    :class:`handmimic.hand.ik.HandSolver` with its palm and wrist of the last solve): index, middle,
    ring from the calibrated chains at (aa 0, MCP k m_hi, PIP k p_hi), k = ``IKConfig.fold_prior``
    (0.85 where None); "little" the ring's line moved by (ring - middle) knuckle spacing."""
    w = solver._wrist
    k = solver.config.fold_prior if solver.config.fold_prior is not None else 0.85
    out = {}
    for f in LONG:
        lg = solver._long[f]
        mcp = solver._from_root(f, (0.0, 0.0, 0.0), w)
        tip = solver._from_root(f, solver._tip_root(f, (0.0, k * lg.m_hi, k * lg.p_hi)), w)
        out[f] = (np.asarray(mcp, float), np.asarray(tip, float))
    step = out["ring"][0] - out["middle"][0]
    out["little"] = (out["ring"][0] + step, out["ring"][1] + step)
    return out


def _seg_dist(p, a, b) -> float:
    """Distance (px) of 2-D point ``p`` from the segment ``a``-``b``."""
    ab = b - a
    den = float(ab @ ab)
    t = 0.0 if den <= 1e-12 else min(max(float((p - a) @ ab) / den, 0.0), 1.0)
    return float(np.linalg.norm(p - a - t * ab))


def line_dists(lines2d: dict, uv) -> dict[str, float]:
    """finger -> distance (px) of ``uv`` from that finger's projected fold line."""
    p = np.asarray(uv, float)
    return {f: _seg_dist(p, a, b) for f, (a, b) in lines2d.items()}


def captured(d: dict, name: str, margin: float) -> bool:
    """Is a point with line distances ``d`` nearer another finger's line than ``name``'s by > ``margin`` px?"""
    others = [v for f, v in d.items() if f != name]
    return bool(others) and d[name] - min(others) > margin


def _own(d: dict, name: str) -> bool:
    """Is ``name``'s line the nearest (ties count)?"""
    return d[name] <= min(v for f, v in d.items() if f != name) + 1e-9


def _partner(tr, image, name: str, rig, uv, src: str, dst: str, z_ref: float, tol: float, lines2d: dict):
    """:func:`fold_cross._partner`'s search, keeping only ends nearest ``name``'s fold line in ``dst``."""
    return fold_cross._partner(tr, image, name, rig, uv, src, dst, z_ref, tol, half_r=_HALF_R,
                               keep=lambda p: _own(line_dists(lines2d, p), name))


def _grey32(image) -> np.ndarray:
    import cv2

    g = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY) if image.ndim == 3 else image
    return g.astype(np.float32)


def _partner_ncc(images, j: int, k: int, name: str, rig, uv, z_ref: float, r: float, lines2d: dict,
                 min_score: float):
    """The captured view ``j``'s point for the good view ``k``'s point ``uv`` by correlation: the good
    ray's depths across the hand's band (:mod:`fold_cross`'s, 0.5 mm steps) projected into view ``j``,
    kept where ``name``'s fold line is the nearest, scored by the normalised cross-correlation of a
    (3 r + 1)-px square patch around ``uv`` against the patch there; the best at >= ``min_score``, or None."""
    import cv2

    views = ("left", "right")
    q = rig.normalized_points(np.asarray([uv], float), views[k])[0]
    ray = np.array([q[0], q[1], 1.0])
    zs = np.arange(z_ref - fold_cross._FRONT_MM, z_ref + fold_cross._BACK_MM + 1e-6, 0.5)
    if views[k] == "left":
        X = ray[None, :] * zs[:, None]
    else:
        R, T = rig.pose("right")  # right = R left + T; the ray's depth in the right camera
        X = (R.T @ (ray[None, :] * zs[:, None] - T[None, :]).T).T
    cs = rig.project(X, views[j])
    half = int(round(1.5 * r))
    size = (2 * half + 1, 2 * half + 1)
    gk, gj = _grey32(images[k]), _grey32(images[j])
    h, w = gj.shape[:2]
    t = cv2.getRectSubPix(gk, size, (float(uv[0]), float(uv[1])))
    t = t - t.mean()
    tn = float(np.sqrt((t * t).sum()))
    if tn < 1e-6:
        return None
    best, bs = None, None
    for c in cs:
        if not (half <= c[0] < w - half and half <= c[1] < h - half):
            continue
        if not _own(line_dists(lines2d, c), name):
            continue
        p = cv2.getRectSubPix(gj, size, (float(c[0]), float(c[1])))
        p = p - p.mean()
        pn = float(np.sqrt((p * p).sum()))
        if pn < 1e-6:
            continue
        sc = float((t * p).sum()) / (tn * pn)
        if bs is None or sc > bs:
            best, bs = np.asarray(c, float).copy(), sc
    if best is None or bs < min_score:
        return None
    return best


def apply(left_tr, right_tr, left_res, right_res, images, rig, state: dict, z_ref, solver) -> list[str]:
    """Re-find a folded finger's point in the view where it sits on another finger's fold line (see the
    module docstring). ``images``: (left, right) grey frames; ``state``: :mod:`fold_cross`'s dict (a
    re-found pair is recorded there as agreed); ``z_ref``: the matcher's reference depth, mm (None:
    nothing is done); ``solver``: the pipeline's HandSolver. Returns the moved ``view:name``."""
    out: list[str] = []
    if z_ref is None or left_res is None or right_res is None or left_res.state != "tracking" \
            or right_res.state != "tracking":
        return out
    r = 0.5 * (left_tr.hand.radius + right_tr.hand.radius)
    margin = left_tr.cfg.fold_line_r * r
    tol = left_tr.cfg.fold_cross_r * r
    lines = None
    views, trackers, results = ("left", "right"), (left_tr, right_tr), (left_res, right_res)
    for name in LONG:
        if not (left_tr.folded.get(name) and right_tr.folded.get(name)):
            continue
        pts = [(res.points or {}).get(name) for res in results]
        if pts[0] is None or pts[1] is None:
            continue
        if lines is None:
            l3 = fold_lines_3d(solver)
            lines = {v: {f: (rig.project(a[None], v)[0], rig.project(b[None], v)[0]) for f, (a, b) in l3.items()}
                     for v in views}
        d = [line_dists(lines[v], p) for v, p in zip(views, pts)]
        bad = [captured(d[i], name, margin) for i in (0, 1)]
        if bad[0] == bad[1]:
            continue
        j = 0 if bad[0] else 1  # the captured view
        k = 1 - j
        if not _own(d[k], name):
            continue
        p = _partner(trackers[j], images[j], name, rig, np.asarray(pts[k], float), views[k], views[j], z_ref, tol,
                     lines[views[j]])
        if p is None and left_tr.cfg.fold_line_ncc > 0:
            p = _partner_ncc(images, j, k, name, rig, np.asarray(pts[k], float), z_ref, r, lines[views[j]],
                             left_tr.cfg.fold_line_ncc)
            if p is not None and math.hypot(*(p - np.asarray(pts[j], float))) <= tol:
                p = None
        if p is None:
            continue
        fold_cross._set(trackers[j], results[j], name, p)
        pair = [np.asarray(pts[0], float), np.asarray(pts[1], float)]
        pair[j] = p
        state[name] = (pair[0].copy(), pair[1].copy())
        out.append(views[j] + ":" + name)
    return out
