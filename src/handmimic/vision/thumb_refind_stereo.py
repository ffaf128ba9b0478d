"""The thumb's cap re-found in both views at once (``refined``, dark background,
``TrackerConfig.thumb_refind_stereo``, beyond the paper; session 8).

:mod:`handmimic.vision.thumb_refind` re-finds the thumb's cap in ONE view after a folding finger
passed over it (a thumb over the palm held on a cap facing back or up moves to a nearby newly
arrived cap facing across the palm). It fixed 5-7 sequences and broke 2-4 elsewhere (TR s1/s3,
held-out TI s20, off-default TM s1): a one-view trigger fires on a correct thumb, and a one-view
pick may be any cap-like feature of the palm. This module asks both views' geometry instead:

* each view's tracker that holds its thumb over the palm on a cap facing back or up (thumb_refind's
  trigger, the same ``thumb_refind_*`` keys) lists thumb_refind's candidates (caps facing across
  the palm, inside the hand mask, away from the other tips, newly arrived, scored less a distance
  cost), without its two-frame confirmation;
* a re-find is a PAIR: a candidate of a triggered view together with a candidate of the other
  view or the other view's held point (that view may be the right one already), which lie on each
  other's epipolar line (within ``thumb_refind_stereo_tol`` tip radii, undistorted points) and
  triangulate inside the hand's depth band (the matcher's reference depth -60/+30 mm, as
  :mod:`handmimic.vision.fold_cross`); a view's one-off pick with no partner in the other view is
  no thumb (the cap seen in one view only is a feature of that view's image, not a 3-D tip);
* with ``thumb_refind_stereo_partner`` (on within the key), a triggered view's cap may also be
  found on the epipolar line of the other view's candidates or held point (caps facing across,
  scoring >= ``thumb_refind_score``, where the line crosses the hand's depth band): the true cap
  that the view's own search did not list (TM s11: the left view right from frame 42, the right
  view's own search empty; TI s16);
* the pair's 3-D point must be one the calibrated thumb chain reaches (the thumb IK's residual
  <= ``thumb_refind_stereo_reach_mm``, :func:`thumb_reach`: TM s1's first pick, a cap-like crease
  16.5 mm from every thumb posture; with partners a pick on the thumb's own body 8.0 mm; the
  fixes 0-2.7) and stand ``thumb_refind_stereo_lift_mm`` above the palm's plane
  (:func:`palm_height`: TM s10's pick, a crease at the ring's base, 5.0 mm, the true tip 30.4;
  the fixes 21.7-36.6): a thumb lying over the palm stands a thumb's thickness off it;
* the best pair (the candidates' values summed) seen two frames running (each view within a tip
  radius) becomes both views' points (filters put there, at rest; thumb.follow's tracks restart).

On by default without partners (``thumb_refind_stereo_partner: false``, reach 8 mm: the version
that lost no held-out or off-default sequence; the lead's choice, session 8). Measured with
partners (reach 5 mm; ``evaluate_sequence`` on the default renders of TI TM TIR TIM TR T x seeds
0-19, the same tree with and without the key; the off run reproduces the 20-seed table's
rows): 84 -> 92 of 120: TI 70 -> 85 % (s1 s16 s18), TM 60 -> 75 (s3 s11 s12 s17), TIM 30 -> 40
(s17 s18), TIR 60 -> 55 (s18 lost: its index 18.9 mm, the thumb re-found nearer the truth in
both views, 37 -> 16 px left; thumb_refind broke the same case the same way), TR 100, T 100;
TR s1/s3 (thumb_refind's false triggers) hold. Held-out seeds 20-25 (``bench movements
--seed 20 --sequences 6``, these six movements): TI 83 -> 100 (s22), TR 83 -> 100 (s22), TM
50, TIR 67, TIM 50, T 100, none lost. Off-default (``--sequences 3 --noise 8 --vary-look
--distortion --principal-offset``): TM 67 -> 33 (s1 lost), the rest unchanged. TM s1 there is
a 3-D failure with good 2-D: the right view re-found 19.9 -> 0.9 px at frame 41, the last frame's
thumb 6.0 px left / 1.4 px right, but the stereo pair is refused and the IK's ray solve
takes the LEFT ray (the worse view), 38.1 mm off (without the key the right view stays 14.7 px
off and the IK ends 8.8 mm off: a lucky pass). Frames 58-61: the left point (4.5, 3.9) px off,
4.6 px from the right point's epipolar line, the two rays pass 4.5 mm apart (under
``ray_cap_mm``): most of the left error is disparity, which the rig's baseline turns into depth.
That is the left cap's 2-D accuracy and the IK's view choice (no per-view 2-D confidence
reaches ``HandSolver._solve_rays``), not a wrong re-find.
Without partners (``thumb_refind_stereo_partner: false``, reach 8 mm, THE DEFAULT): 84 -> 90 of
120 (won TI s1 s18, TM s3 s12 s17, TIM s17 s18; lost TIR s18 as above; TI s16 and TM s11 not
fixed), held-out and off-default unchanged (no win, no loss).
Tried: a trigger on the held pair's reach (re-find only while the held pair is farther than
``thumb_refind_stereo_held_mm`` from every thumb posture; 10 mm lost TI s18 and TIM s18, whose
held pairs on the folded finger's outline are reachable, 0.0 and 4.6 mm): left at 0 (off). A
candidate past the held point on the little finger's side (thumb_refind's occluder idea) lost
TM s17's fix and did not stop TM s1's crease: dropped.
Still failing with it (thumb): TM 5 (the right view's cap never listed, the left's true cap has
no partner), TM 16, TIR 6, TIM 3/8/9/10/14/19 (the thumb's tracks coast onto the folded fingers;
no triggered view lists the true cap). Runs only on the dark background (the wall path and the
real video are untouched: ``bench_tracker.py --real`` runs the trackers without the Pipeline).

Cost (session 8, thread CPU per frame, TIMR seed 0, the pipeline with this key off against on,
two alternated passes): 23.5 / 23.1 -> 31.8 / 35.1 ms. :func:`_view` runs :func:`thumb.cap_tips`
over the whole search window in both views every frame, only to test the trigger (about 4.4 ms
a view). The trigger's window cannot simply shrink: ``rim_tips`` fills the background with the
window's 90th-percentile level, so the scores depend on the window. Session 9 (speed, the same
outputs): :func:`thumb_refind.no_candidates` skips the trigger in a view where no pixel could hold
a candidate (without partners an untriggered view and a triggered one with no candidates give
:func:`apply` the same outcome), and :func:`thumb_refind._cannot_fire` decides most quiet
triggers on a 128 px crop with the whole window's fill level (numbers in their docstrings).

Oracle split that sized it (the 20-seed baseline's 21 thumb failures in TI/TM/TIR/TIM, the
pipeline on the tracker's 2-D with the thumb's 2-D point replaced by the renderer's truth in the
left view, the right view or both): both views' truth passes the thumb in 19 of 21 (TIR 3's
thumb is lost, TIM 10 16.4 mm), the left view's alone in 15, the right view's alone in 15: the
failures are 2-D, and one good view is mostly enough (the matcher finds the other view's point).

Session 23, ``thumb_refind_stereo_unreach_mm`` (mm; 0 = off, THE DEFAULT; measured at 12, thumb_unreach_mm's
value): while the held pair triangulates farther than that from every thumb posture (:func:`thumb_reach`),
one of the two held points is wrong and which one is not known, so no re-found pair may keep either view's
held point (the triggered view's candidates pair only with the other view's candidates); only where
:mod:`handmimic.vision.thumb_unreach` can repair the held pair instead (``thumb_unreach`` on, its ring gate
open: :func:`_unreach_runs`). Why: dark TM s6 frame 45, the left view triggered on the true cap (1.1 px)
paired a cap 28.0 px off the tip with the right view's held point (24.8 px off, its follow winner measuring a
cap on the thumb's body) and moved the left view off the tip; the held pair was 18.5 px off its epipolar
line and 33.8 mm from every thumb posture (frames 43-45), the thumb ended 23.6 mm off. With the rule no pair
is re-found, the left view stays on its cap (0.9 px) and the IK's ray solve passes the thumb. Without the
ring gate the rule lost TIMR s14 (middle 19.2 mm; the rule acted on frames 36-48 with the ring folded, where
thumb_unreach does not run). Measured (/tmp/thumb23/scan.py, the pipeline as ``evaluate_sequence`` runs it,
against main 83443e0's verdicts in /tmp/s23/base; T TI TM TIM TIR TR TMR TIMR CH x seeds 0-39 of /tmp/pool,
TM TIM 40-59 of /tmp/thumb_pool, T TI TM TIM 0-9 of /tmp/thumb_pool_off, 440 sequences): dark 0-19 148 -> 149
of 180 (+1: TM s6, -0), held-out 20-39 144 -> 144 (+0 -0), fresh TM TIM 40-59 26 -> 26 of 40, off-default 28
-> 28 of 40 (+0 -0); it acts (refuses the held points on some frame) in 111 of the 440 (TM 35, TIM 46, T 8,
TI 21, TMR 1; never in TIR TR TIMR CH). ``handmimic bench movements --workers 1 --sequences 20 --movement TM
--movement TIMR --keep /tmp/pool --config`` (the key at 12): 31 -> 32 of 40 (+TM s6 -0). ``active``'s dark
gate also admits the noise-free grey wall (its background is dark to :mod:`handmimic.vision.segment`): with this
key and ``thumb_unreach_epi_r`` 2 together, wall TM TIM TI x 1-9, T x 1-9 and TM TIM T TI TMR s0 (41 of the
wall pool's 170): 30 -> 30, no verdict changed, this rule acting in 20 of them; OH I M R IM IR MR IMR x seeds
0 1 2 20 21 (40): 0 frames. The rest of the wall pool was not run. Caveat: TM s6 is the case it was built on.
"""

from __future__ import annotations

import math

import numpy as np

from handmimic.vision import thumb, thumb_refind
from handmimic.vision.thumb_refind import _side

__all__ = ["active", "apply", "confirmed"]

_FRONT_MM, _BACK_MM = 60.0, 30.0  # the hand's depth band around the matcher's reference depth (fold_cross)


def active(left_tr, right_tr) -> bool:
    """Is the stereo re-find on (``thumb_refind_stereo``, ``refined``, dark background, two views)?"""
    cfg = left_tr.cfg
    return (right_tr is not None and cfg.thumb_refind_stereo and cfg.method == "refined"
            and getattr(left_tr, "bg", None) is not None and left_tr.bg.kind == "dark")


def _view(tr, image, res, hist: list) -> tuple[bool, np.ndarray | None, list]:
    """One view: (triggered, held point px, candidates [(uv px, value)]). ``hist``: this view's last
    images (kept here: the arrival test compares the patch with ``thumb_refind_arrive_frames`` ago)."""
    cfg, hand = tr.cfg, tr.hand
    hist.append(image.copy())  # (a source may reuse its frame buffer)
    del hist[:-(cfg.thumb_refind_arrive_frames + 1)]
    pts = res.points or {}
    if pts.get("thumb") is None or tr.finger_lost.get("thumb") or not res.extra or "palm" not in res.extra:
        return False, None, []
    R = hand.palm_radius
    p = np.asarray(pts["thumb"], float)
    palm = np.asarray(res.extra["palm"], float)
    if float(np.linalg.norm(p - palm)) > cfg.thumb_refind_palm_r * R:
        return False, p, []
    _, side = _side(tr)
    win = thumb_refind.window(tr, image, p)
    if win is None:
        return False, p, []
    others = [pts[k] for k in ("index", "middle", "ring") if pts.get(k) is not None]
    if res.extra.get("little") is not None and not tr.finger_lost.get("little"):
        others.append(res.extra["little"])
    if not cfg.thumb_refind_stereo_partner and thumb_refind.no_candidates(tr, image, win, p, others, hist):
        # (speed, session 9) no cap here could be a candidate: without partners a triggered view with
        # no candidates and an untriggered one give apply the same outcome, so the trigger is not run
        return False, p, []
    caps = thumb_refind.trigger_caps(tr, image, win, p, side)
    if caps is None:
        return False, p, []  # no cap at the held point, or one facing across already: no trigger
    out = [(np.asarray(c.uv, float).copy(), v)
           for c, _d, v in thumb_refind.candidates(tr, image, win, caps, p, side, others, hist)]
    return True, p, out


def _epi(rig, uv_l, uv_r) -> float:
    """Distance of the right point from the left point's epipolar line, px (undistorted pixels)."""
    ul = rig.undistort_points(np.asarray([uv_l], float), "left")
    ur = rig.undistort_points(np.asarray([uv_r], float), "right")
    line = rig.epipolar_lines(ul, "right")[0]
    return abs(float(line[0] * ur[0, 0] + line[1] * ur[0, 1] + line[2]))


def _partners(tr, image, res, rig, uv, src: str, dst: str, z_ref, tol: float) -> list:
    """``thumb_refind_stereo_partner``: caps in view ``dst`` (its tracker, image and result) on the
    epipolar line of the point ``uv`` of view ``src`` (within ``tol`` px), where the line crosses the
    hand's depth band, facing across the palm (``thumb_refind_face``), scoring >= ``thumb_refind_score``,
    away from ``dst``'s other tips: [(uv px, value 0)]. (The cap a view's own search did not list:
    too near its held point's window edge, or not newly arrived there.)"""
    if z_ref is None:
        return []
    hand = tr.hand
    r = hand.radius
    q = rig.normalized_points(np.asarray([uv], float), src)[0]
    ray = np.array([q[0], q[1], 1.0])
    ends = []
    for z in (z_ref - _FRONT_MM, z_ref + _BACK_MM):
        X = ray * z
        if src == "right":
            R, T = rig.pose("right")
            X = R.T @ (X - np.asarray(T, float).ravel())
        ends.append(rig.project(X[None], dst)[0])
    H, W = image.shape[:2]
    lo, hi = np.minimum(ends[0], ends[1]) - 1.5 * r, np.maximum(ends[0], ends[1]) + 1.5 * r
    win = (int(max(0, lo[0])), int(max(0, lo[1])), int(min(W, hi[0] + 1)), int(min(H, hi[1] + 1)))
    if win[2] - win[0] < 4 or win[3] - win[1] < 4:
        return []
    _, side = _side(tr)
    pts = res.points or {}
    others = [pts[k] for k in ("index", "middle", "ring") if pts.get(k) is not None]
    out = []
    for c in thumb.cap_tips(tr, image, win, k=20, min_score=0.3):
        if not thumb_refind.facing_apart(tr, c, side, others):
            continue
        e = _epi(rig, uv, c.uv) if src == "left" else _epi(rig, c.uv, uv)
        if e <= tol:
            out.append((np.asarray(c.uv, float).copy(), 0.0))
    return out


def _set(tr, res, uv) -> None:
    """The view's thumb point, filter (at rest) and this frame's result at ``uv``; thumb.follow restarts."""
    kf = tr.filters["thumb"].kf
    x = kf.statePost.copy()
    x[:2, 0] = np.asarray(uv, np.float32)
    x[2:, 0] = 0.0
    kf.statePost = x
    res.points["thumb"] = (float(uv[0]), float(uv[1]))
    ts = getattr(tr, "_thumb", None)
    if ts is not None:
        ts["hyps"] = []


_STARTS = ((0.0, 0.0, 0.0, 0.0), (0.5, 0.5, 0.5, 0.5), (1.0, 0.3, 0.8, 0.8))  # rad: open, half, across the palm


def confirmed(state: dict, best, r: float) -> bool:
    """Is this frame's best re-found pair ``best`` ((left, right) px, or None) the one ``state``
    holds from the last frame, both points within ``r`` px (a re-find must be seen two frames
    running)? A new pair is kept in ``state["seen"]`` for the next frame; a confirmed one, or
    None, clears it."""
    seen = state.get("seen")
    if best is not None and (seen is None or math.hypot(*(best[0] - seen[0])) > r
                             or math.hypot(*(best[1] - seen[1])) > r):
        state["seen"] = (best[0].copy(), best[1].copy())
        return False
    state["seen"] = None
    return best is not None


def thumb_reach(solver, xyz) -> float:
    """How far (mm) the calibrated hand's thumb chain stays from the 3-D point ``xyz`` (left camera
    frame, mm): the least residual of the thumb's IK (eq. 9, :class:`handmimic.hand.ik._Thumb`) from
    the previous posture and three fixed starts; ``solver`` a :class:`handmimic.hand.ik.HandSolver`."""
    p = solver._to_root("thumb", np.asarray(xyz, float), solver._wrist)
    prev = solver._prev["thumb"]
    return float(min(solver._thumb.solve(p, s, s)[1] for s in (prev,) + _STARTS))


def palm_height(solver, xyz) -> float:
    """Height (mm) of the 3-D point ``xyz`` (left camera frame) above the palm's plane, the plane
    through the wrist and the index and ring roots (MCP) of the solver's calibrated hand in its
    current palm pose, positive on the palm's side (where the fingers flex to)."""
    w = solver._wrist
    wv = np.asarray(w, float)
    a = solver._from_root("index", (0.0, 0.0, 0.0), w) - wv
    b = solver._from_root("ring", (0.0, 0.0, 0.0), w) - wv
    n = np.cross(a, b)
    n /= float(np.linalg.norm(n)) or 1.0
    flex = solver._from_root("index", solver._tip_root("index", (0.0, 1.5, 0.0)), w) - \
        solver._from_root("index", solver._tip_root("index", (0.0, 0.0, 0.0)), w)
    if float(n @ flex) < 0:
        n = -n
    return float(n @ (np.asarray(xyz, float) - wv))


def _unreach_runs(cfg, solver) -> bool:
    """(``thumb_refind_stereo_unreach_mm``) Can :mod:`handmimic.vision.thumb_unreach` repair the held pair
    this frame: it is on and its ring gate (``thumb_unreach_ring_deg``, the previous solve's ring) is open?"""
    from handmimic.vision.thumb_unreach import ring_folded  # (thumb_unreach imports this module)

    return bool(cfg.thumb_unreach) and not (cfg.thumb_unreach_ring_deg > 0 and
                                            ring_folded(solver, cfg.thumb_unreach_ring_deg))


def apply(left_tr, right_tr, left_res, right_res, images, rig, state: dict, z_ref=None,
          solver=None) -> list[str]:
    """Re-find the thumb in both views (see the module docstring). ``images``: (left, right) as the
    trackers got them; ``state``: the caller's dict kept between frames; ``z_ref``: the matcher's
    reference depth mm (None: no depth band); ``solver``: the pipeline's HandSolver (None: no
    reach tests). Returns the views whose thumb point moved."""
    if left_res is None or right_res is None or left_res.state != "tracking" or right_res.state != "tracking":
        state.clear()
        return []
    hists = state.setdefault("hist", ([], []))
    (tl, pl, cl) = _view(left_tr, images[0], left_res, hists[0])
    (tr_, pr, cr) = _view(right_tr, images[1], right_res, hists[1])
    if pl is None or pr is None or not (tl or tr_) or \
            not ((tl and cl) or (tr_ and cr) or left_tr.cfg.thumb_refind_stereo_partner):
        state["seen"] = None
        return []
    cfg = left_tr.cfg
    r = 0.5 * (left_tr.hand.radius + right_tr.hand.radius)
    tol = cfg.thumb_refind_stereo_tol * r

    def tri(a, b):
        return rig.triangulate(np.asarray([a], float), np.asarray([b], float))[0]

    if solver is not None and cfg.thumb_refind_stereo_held_mm > 0 and \
            thumb_reach(solver, tri(pl, pr)) <= cfg.thumb_refind_stereo_held_mm:
        state["seen"] = None
        return []  # the held pair is a point the thumb reaches: no trigger
    keep_held = True
    if solver is not None and cfg.thumb_refind_stereo_unreach_mm > 0 and _unreach_runs(cfg, solver) and \
            thumb_reach(solver, tri(pl, pr)) > cfg.thumb_refind_stereo_unreach_mm:
        keep_held = False  # (session 23) one held point is wrong, which one unknown: no pair keeps either
        state["refused_at"] = int(getattr(left_tr, "frame", -1))  # (the frame the guard acted, for scans)
    optl = ([(uv, v, True) for uv, v in cl] if tl else []) + ([(pl, 0.0, False)] if keep_held else [])
    optr = ([(uv, v, True) for uv, v in cr] if tr_ else []) + ([(pr, 0.0, False)] if keep_held else [])
    if cfg.thumb_refind_stereo_partner:
        # a triggered view's cap found from the other view's options (its candidates, its held point)
        extra_r = [(uv, v, True) for a, _, _ in optl for uv, v in
                   _partners(right_tr, images[1], right_res, rig, a, "left", "right", z_ref, tol)] if tr_ else []
        extra_l = [(uv, v, True) for b, _, _ in optr for uv, v in
                   _partners(left_tr, images[0], left_res, rig, b, "right", "left", z_ref, tol)] if tl else []
        optl, optr = optl + extra_l, optr + extra_r
    best, best_v = None, -1e9
    for a, va, na in optl:
        for b, vb, nb in optr:
            if not (na or nb):
                continue  # the held pair: nothing re-found
            if _epi(rig, a, b) > tol:
                continue
            if z_ref is not None:
                z = float(tri(a, b)[2])
                if not (z_ref - _FRONT_MM <= z <= z_ref + _BACK_MM):
                    continue
            v = va + vb
            if v <= best_v:
                continue
            if solver is not None and cfg.thumb_refind_stereo_reach_mm > 0 and \
                    thumb_reach(solver, tri(a, b)) > cfg.thumb_refind_stereo_reach_mm:
                continue  # no posture of the thumb puts its tip there
            if solver is not None and cfg.thumb_refind_stereo_lift_mm > 0 and \
                    palm_height(solver, tri(a, b)) < cfg.thumb_refind_stereo_lift_mm:
                continue  # on the palm's surface (a crease), not a thumb lying over it
            if v > best_v:
                best, best_v = (a, b), v
    if not confirmed(state, best, r):
        return []
    moved = []
    for name, tr, res, uv, held in (("left", left_tr, left_res, best[0], pl), ("right", right_tr, right_res, best[1], pr)):
        if math.hypot(*(uv - held)) > 1e-9:
            _set(tr, res, uv)
            moved.append(name)
    return moved
