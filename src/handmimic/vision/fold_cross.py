"""Both views' folded index/middle/ring tips checked against each other before stereo (beyond the paper).

Each view's tracker places a folded tip alone (``FingertipTracker._fold_candidate``: the lowest dark
rounded end on the finger's axis below its knuckle, and afterwards the settle search for a lower end
of the same finger). Session 6 found the folded tips' failures to be gross picks in ONE view: the
lower end of another surface (the palm or the thumb under the cap), the neighbour's cap, the wrong
end of the finger. The other view then usually still holds the tip, and the rig tells which pairs
can be one point: a rectified stereo pair puts one 3-D point on one image row (in general on the
epipolar line of the left point, :meth:`Rig.epipolar_lines`).

:func:`hold` (``TrackerConfig.fold_cross_r``): a long finger that both trackers hold folded, whose
two points lay on each other's epipolar line (within ``fold_cross_r`` tip radii) on the last frame,
keeps that agreement: when one view's point moves by more than ``fold_cross_r`` radii while the other
view's stays within it and the pair leaves the line, the moved view's point and filter go back to
where they were (the settle search found a lower end in one view only: a real further curl moves the
tip in both). A put-back point is remembered for ``_PENDING`` frames: when the other view then jumps
onto its epipolar line, both take the new place (the two views' settle searches found the further
curl a few frames apart: IMR seed 1, right view 4 frames before the left). The check runs on the undistorted points, so it holds with lens distortion too.

:func:`repick` (``TrackerConfig.fold_cross_repick``, with ``fold_cross_r``): a pair off the line
with no agreed pair to go back to (the second view's fold found off the first one's line, a finger
re-found folded) is re-picked from both sides: each view's point looks for a partner in the other
view -- a dark rounded end of the fold search's kind (``FingertipTracker._dark_tips``, pointing down
the finger, the finger's body above it) within ``fold_cross_r`` radii of its epipolar line, in a
window around where its ray meets the hand's depth (the matcher's reference depth), triangulating
within the hand's depth band. When only one view's point has a partner, the other view's point and
filter move to that partner; when both or neither have one, nothing changes. Off by default (see
TrackerConfig.fold_cross_repick for what it fixed on the failing seeds, and where the true tip is no
dark end the search finds).

Measured (``fold_cross_r`` 0.6, the default; ``bench movements --sequences 20`` against ad6162c):
MR 65 -> 80, TMR 25 -> 30, IMR 65 -> 75, M 85, R 85 -> 90, TIR 50 %: 75 -> 82 of 120, none lost;
held-out seeds 20-25 29 -> 30 of 36; TI TM IM IR TIM TIMR x seeds 0-9 unchanged, CH 2 -> 1 of 10 (s2).
Of the 48 failing seeds' last frames (the tuning list), 40 of 84 folded tips were >= 8 px off in
exactly one view; 8 of those began as such a one-view jump off an agreed pair (this rule's cases: 7
fixed in 2-D, M s6 then still fails on its PIP angle by 0.1 deg); the rest were never on one line
(a one-view fold whose second view's fold landed elsewhere) or off in depth only (the neighbour's
cap, the thumb: on the line, a wrong disparity).

``fold_cross_band`` (off): a pair on the line counts as agreed (for :func:`hold` and :func:`repick`) only
where it triangulates inside the hand's depth band (the matcher's reference depth -60/+30 mm). Why:
CH seed 2, lost when fold_cross came on, is a lucky pass lost, not a wrong put-back: from frame 42 the
left tracker's middle fold sits 41 px along the row from the tip (on the line, e 3.7 px, the pair
~230 mm deep against the hand's ~345) in every configuration; without fold_cross the right view then
jumped 28 px onto a point that happened to agree with it (14.4 mm, passed), with it the right view
stays on the tip (7.8 px) and the IK ends 22.9 mm off. The left view has no dark rounded end at the
true tip (the nearest 13.5 px off, outside the band), so the band and repick do not bring it back
(CH s2 still 22.9 mm): a 2-D pick for the left tracker's fold search. Measured (band + repick against
the default, pre-rendered sequences CH TIMR TMR MR IMR, seeds 0-13 in each): CH s10, IMR s7,
TMR s6 s13 won; IMR s0, MR s4 (index 99 mm), MR s6, MR s12, TIMR s13 lost: 29 -> 28 of 68, so off.
``fold_pair_swap: 20`` (hand/fist_pairs.py) on the same 68: 29 -> 29, no verdict changed.

``fold_cross_pend_dark``: a put-back jump that the view's settle search took from a bright end
(``FingertipTracker._settle_bright``: the lower end of the palm or thumb below the folded cap, not the
cap's own dark end) is no pending proposal, a bright jump completes no other view's proposal, and a
bright end put back in the last ``_PENDING`` frames that both views then jump onto at once (the other
view's settle search finding the same surface, on the same line) sends both back (:func:`_back_both`).
R s10: the right view's bright end 19 px below the ring tip was put back on frames 41-45; on frame 46
the left view's dark end 20.6 px down on the same row came too, the pair agreed and both stayed there
(ring 26 mm off); with the key both stay on the tip (0.4 px). Numbers: TrackerConfig.fold_cross_pend_dark.
"""

from __future__ import annotations

import math

import numpy as np

LONG = ("index", "middle", "ring")
_PENDING = 8  # frames a put-back jump waits for the other view's
_FRONT_MM, _BACK_MM, _AT_MM = 60.0, 30.0, 15.0  # the depth band around the reference depth; the window's depth


def _epi(rig, uv_l, uv_r) -> float:
    """Distance of the right point from the left point's epipolar line, px (undistorted pixels)."""
    ul = rig.undistort_points(np.asarray([uv_l], float), "left")
    ur = rig.undistort_points(np.asarray([uv_r], float), "right")
    line = rig.epipolar_lines(ul, "right")[0]
    return abs(float(line[0] * ur[0, 0] + line[1] * ur[0, 1] + line[2]))


def _agree(rig, pl, pr, tol: float, z_ref) -> bool:
    """Are ``pl``/``pr`` one folded tip: within ``tol`` px of each other's epipolar line and (``z_ref``
    not None: ``fold_cross_band``) triangulating inside the hand's depth band around ``z_ref``?"""
    if _epi(rig, pl, pr) > tol:
        return False
    return z_ref is None or _in_band(rig, pl, pr, z_ref)


def _in_band(rig, pl, pr, z_ref: float) -> bool:
    """Does the pair triangulate inside the hand's depth band (``z_ref`` -_FRONT_MM/+_BACK_MM, mm)?"""
    z = float(rig.triangulate(np.asarray([pl], float), np.asarray([pr], float))[0, 2])
    return z_ref - _FRONT_MM <= z <= z_ref + _BACK_MM


def _bright_now(tr, name: str) -> bool:
    """``fold_cross_pend_dark``: did tracker ``tr``'s settle search take a bright end for ``name`` on
    its current frame (a surface below the folded cap rather than the cap's own dark end)?"""
    f = getattr(tr, "_settle_bright", {}).get(name)
    return f is not None and f == getattr(tr, "frame", None)


def _set(tr, res, name: str, uv) -> None:
    """Put a tracker's point (its filter, at rest, and this frame's result) back at ``uv``."""
    kf = tr.filters[name].kf
    st = kf.statePost
    st[0, 0], st[1, 0] = float(uv[0]), float(uv[1])
    st[2:, 0] = 0.0
    kf.statePost = st
    if res is not None and res.points is not None and res.points.get(name) is not None:
        res.points[name] = (float(uv[0]), float(uv[1]))



def _partner(tr, image, name: str, rig, uv, src: str, dst: str, z_ref: float, tol: float,
             half_r: float = 2.5, keep=None):
    """A folded-tip candidate in view ``dst`` (tracker ``tr``, its image) for the point ``uv`` of view
    ``src``: on its epipolar line within ``tol`` px, at a depth within the hand's band; None if none.
    ``half_r``: the search window's half size, tip radii; ``keep``: an extra test of a candidate's
    ``uv`` (None: none; fold_line.py keeps the ends nearest the finger's own fold line)."""
    from handmimic.vision import fastmask
    from handmimic.vision.segment import feature_crop
    from handmimic.vision.tracker import _rot

    r = tr.hand.radius
    q = rig.normalized_points(np.asarray([uv], float), src)[0]
    ray = np.array([q[0], q[1], 1.0])
    if src == "left":
        X = ray * (z_ref - _AT_MM)
    else:
        R, T = rig.pose("right")
        X = R.T @ (ray * (z_ref - _AT_MM) - T)
    c0 = rig.project(X[None], dst)[0]
    h, w = image.shape[:2]
    half = half_r * r
    win = (int(max(0, c0[0] - half)), int(max(0, c0[1] - half)),
           int(min(w, c0[0] + half + 1)), int(min(h, c0[1] + half + 1)))
    if win[2] - win[0] < 4 or win[3] - win[1] < 4:
        return None
    ax = _rot(tr.hand.directions[name], tr._turn_est)
    n = np.array([-ax[1], ax[0]])
    cos_d = math.cos(math.radians(tr.cfg.fold_direction_deg))
    mwin = (int(max(0, win[0] - 3 * r)), int(max(0, win[1] - 3 * r)), int(min(w, win[2] + 3 * r)),
            int(min(h, win[3] + 3 * r)))
    mask = fastmask.hand_mask_bool(image, tr.bg, mwin, tr.hand.polarity)
    best, be = None, None
    for c in tr._dark_tips(image, feature_crop(image, tr.bg, win), win, -ax):
        if not c.edge_found or float(c.direction @ -ax) < cos_d:
            continue
        if not tr._body_above(mask, mwin, c.uv, ax, n, r, 2.0 * r):
            continue
        e = _epi(rig, uv, c.uv) if src == "left" else _epi(rig, c.uv, uv)
        if e > tol:
            continue
        pl, pr = (uv, c.uv) if src == "left" else (c.uv, uv)
        if not _in_band(rig, pl, pr, z_ref):
            continue
        if keep is not None and not keep(c.uv):
            continue
        if be is None or e < be:
            best, be = np.asarray(c.uv, float).copy(), e
    return best


def repick(left_tr, right_tr, left_res, right_res, images, rig, state: dict, z_ref) -> list[str]:
    """Re-pick a folded finger's point in the view whose point has no partner (see the module
    docstring); run after :func:`hold`. ``images``: (left, right) grey frames; ``z_ref``: the
    matcher's reference depth, mm (None: nothing is done). Returns the moved ``view:name``."""
    out: list[str] = []
    if z_ref is None or left_res is None or right_res is None or left_res.state != "tracking" \
            or right_res.state != "tracking":
        return out
    r = 0.5 * (left_tr.hand.radius + right_tr.hand.radius)
    tol = left_tr.cfg.fold_cross_r * r
    for name in LONG:
        if name in state or not (left_tr.folded.get(name) and right_tr.folded.get(name)):
            continue  # agreed (or put back by hold), or not folded in both views
        pl, pr = (left_res.points or {}).get(name), (right_res.points or {}).get(name)
        if pl is None or pr is None:
            continue
        pl, pr = np.asarray(pl, float), np.asarray(pr, float)
        if _agree(rig, pl, pr, tol, z_ref if left_tr.cfg.fold_cross_band else None):
            continue
        for_l = _partner(right_tr, images[1], name, rig, pl, "left", "right", z_ref, tol)
        for_r = _partner(left_tr, images[0], name, rig, pr, "right", "left", z_ref, tol)
        if for_l is not None and for_r is None and math.hypot(*(for_l - pr)) > tol:
            _set(right_tr, right_res, name, for_l)
            state[name] = (pl.copy(), for_l.copy())
            out.append("right:" + name)
        elif for_r is not None and for_l is None and math.hypot(*(for_r - pl)) > tol:
            _set(left_tr, left_res, name, for_r)
            state[name] = (for_r.copy(), pr.copy())
            out.append("left:" + name)
    return out


def active(left_tr, right_tr) -> bool:
    """Is the check on (``fold_cross_r`` > 0, ``refined`` with the fold search, dark background)?"""
    cfg = left_tr.cfg
    return (right_tr is not None and cfg.fold_cross_r > 0 and cfg.fold_on
            and getattr(left_tr, "bg", None) is not None and left_tr.bg.kind == "dark")


def hold(left_tr, right_tr, left_res, right_res, rig, state: dict, z_ref=None) -> list[str]:
    """Keep both views' folded tips on each other's epipolar line (see the module docstring).

    ``state`` (the caller's dict, kept between frames) holds each finger's last agreed pair.
    Returns the fingers whose point was put back (``view:name``). ``z_ref``: the matcher's reference
    depth, mm, used where ``fold_cross_band`` is on (None: the line alone)."""
    out: list[str] = []
    if left_res is None or right_res is None or left_res.state != "tracking" or right_res.state != "tracking":
        state.clear()
        return out
    r = 0.5 * (left_tr.hand.radius + right_tr.hand.radius)
    tol = left_tr.cfg.fold_cross_r * r
    pending = state.setdefault("_pending", {})
    bright = state.setdefault("_bright", {})  # (fold_cross_pend_dark) bright settle ends put back, per view
    dark_only = bool(getattr(left_tr.cfg, "fold_cross_pend_dark", False))
    zb = z_ref if left_tr.cfg.fold_cross_band else None
    views, trackers, results = ("left", "right"), (left_tr, right_tr), (left_res, right_res)

    def ok(a, b) -> bool:
        return _agree(rig, a, b, tol, zb)

    for name in LONG:
        pl, pr = (left_res.points or {}).get(name), (right_res.points or {}).get(name)
        both = bool(left_tr.folded.get(name)) and bool(right_tr.folded.get(name))
        if not both or pl is None or pr is None:
            state.pop(name, None)
            pending.pop(name, None)
            bright.pop(name, None)
            continue
        pl, pr = np.asarray(pl, float), np.asarray(pr, float)
        last = state.get(name)
        agreed = ok(pl, pr)
        pend = pending.get(name, {})
        if dark_only and agreed and last is not None and _back_both(name, pl, pr, last, bright, tol):
            for t, res_, q in zip(trackers, results, last):
                _set(t, res_, name, q)
            pl, pr = last[0].copy(), last[1].copy()
            out.extend(v + "=:" + name for v in views)
        if not agreed and last is not None:
            pts = [pl, pr]
            moved = [math.hypot(*(pl - last[0])), math.hypot(*(pr - last[1]))]
            # one view (j) jumped, the other (k) held still: the jumped one goes back if that restores the
            # line, unless the other view's own jump, put back within the last _PENDING frames, meets it
            # there (the two views' settle searches found the further curl a few frames apart)
            for j, k in ((0, 1), (1, 0)):
                back = list(pts)
                back[j] = last[j]
                if not (moved[j] > tol and moved[k] <= tol and ok(*back)):
                    continue
                q = pend.get(views[k])
                meet = list(pts)
                if q is not None:
                    meet[k] = q[0]
                if q is not None and ok(*meet) and not (dark_only and _bright_now(trackers[j], name)):
                    _set(trackers[k], results[k], name, q[0])
                    pts[k] = q[0]
                    pend.pop(views[k])
                    out.append(views[k] + "+:" + name)
                else:
                    if dark_only and _bright_now(trackers[j], name):
                        bright.setdefault(name, {})[views[j]] = (pts[j].copy(), 0)  # no proposal
                    else:
                        pend[views[j]] = (pts[j].copy(), 0)
                    _set(trackers[j], results[j], name, last[j])
                    pts[j] = last[j]
                    out.append(views[j] + ":" + name)
                agreed = True
                break
            pl, pr = pts
        # a put-back proposal waits _PENDING frames for the other view
        pend = {v: (q[0], q[1] + 1) for v, q in pend.items() if q[1] + 1 <= _PENDING}
        pending[name] = pend
        if name in bright:
            bright[name] = {v: (q[0], q[1] + 1) for v, q in bright[name].items() if q[1] + 1 <= _PENDING}
        if agreed:
            state[name] = (pl.copy(), pr.copy())
        else:
            state.pop(name, None)
            pending.pop(name, None)
            bright.pop(name, None)
    return out


def _back_both(name: str, pl, pr, last, bright: dict, tol: float) -> bool:
    """``fold_cross_pend_dark``: both views jumped at once (each by more than ``tol`` px) onto a pair that
    agrees, and one view's new point is the bright settle end :func:`hold` put back there within the last
    ``_PENDING`` frames: the surface below the folded cap, which the other view's settle search now finds
    too (R s10: the right view's bright end put back on frames 41-45, the left's dark end on the same
    line at frame 46, both 20 px below the tip). Both go back; the memory is renewed."""
    mem = bright.get(name)
    if not mem or math.hypot(*(pl - last[0])) <= tol or math.hypot(*(pr - last[1])) <= tol:
        return False
    hit = False
    for v, p in (("left", pl), ("right", pr)):
        q = mem.get(v)
        if q is not None and math.hypot(*(p - q[0])) <= tol:
            mem[v] = (q[0], -1)  # renewed (aged to 0 below)
            hit = True
    return hit
