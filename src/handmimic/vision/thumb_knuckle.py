"""The thumb taken off a folded finger's knuckle (session 21, thumb helper; ``TrackerConfig.thumb_knuckle_r``,
0 = off; ``refined``, dark background (the grey walls flattened to it included), two views, Pipeline hook
after thumb_unreach; beyond the paper, whose §3.2 tracker has no notion of one finger hiding another).

Where the thumb fails alone on a folding movement's last frame (issue 6's table: dark 0-19 TM s5 s6 s16,
held-out TM s20 s22 s26, TIM s25 s37, T s34, wall TM s0 s5), swapping the renderer's 2-D thumb in for both
trackers' (``python -m handmimic.eval.oracle ... 2d:thumb``) passes all eleven; ``xyz:thumb`` too (the stereo
and the IK are right given right points); the truth in ONE view passes 8 (left 7, right 7). The last frames'
crops show one kind in most: the thumb lies folded across the palm with its tip out on the little finger's
side of the folded middle's proximal phalanx, and the tracked thumb is the middle's PIP knuckle -- the
rounded end of the proximal phalanx seen end-on, a half-ring as good as the thumb's cap -- 0.05-0.5 tip radii
from the knuckle's projection in both views (TM s20, s22), while the true tip lies 2.2-3.9 tip radii from it.
thumb.follow's window holds the true cap 1-4 px off in most of these views (TM s20 right, s22 left: the
best or fifth candidate), but no track is near it, or a track on it costs more than the knuckle's.

Session 14's ``thumb_follow_column_r`` dropped caps on a long finger's line through its PREDICTED tip along
its open direction (the 2-D tracker's guess of where its body is): +10 -11. This rule asks the previous
frame's IK solve instead (``solver._prev``, the calibrated hand in the palm pose): the PIP joint of the index
or middle whose MCP + PIP flexion exceeds ``thumb_knuckle_fold_deg`` is projected into each view, and

* it acts only while the solved ring is open (MCP + PIP under ``thumb_unreach_ring_deg``: with the ring
  folded over the crossing thumb, thumb_hidden places it), and only in a view whose thumb point lies within
  ``thumb_knuckle_r`` tip radii of such a knuckle;
* that view's options are the thumb caps (:func:`handmimic.vision.thumb.cap_tips`) in a window of
  ``thumb_knuckle_window_r`` tip radii around the knuckle, farther than ``thumb_knuckle_r`` from every
  folded knuckle and than a tip radius from the view's other reported tips; a view whose thumb is on no
  knuckle keeps its point;
* a pair of the two views' options, at least one of them new, is kept if it lies on one epipolar line
  (``thumb_refind_stereo_tol`` tip radii), triangulates inside the hand's depth band (the matcher's reference
  depth -60 / +30 mm) and is a point the calibrated thumb chain reaches (eq. 9's residual, within
  ``thumb_refind_stereo_reach_mm``); the pair with the highest summed cap score (a kept point counts 0.5)
  becomes the views' thumb points (filters put there at rest, thumb.follow's tracks restart).

The sub-keys and why (each measured on the cases named, ``evaluate_sequence``-equal full runs, key 1.0):

* ``thumb_knuckle_frames`` 6: the thumb on a knuckle for 6 frames running. With 3, TM s22 acted at frame
  36-39, while the true tip was still passing under the middle (1.5 tip radii from the knuckle, its cap
  hidden), and took a wrong cap;
* ``thumb_knuckle_away_r`` 2.0: the options' least distance from every folded knuckle (the resting tips lie
  2.2-3.9 tip radii from it);
* ``thumb_knuckle_hold`` (on): without it the moved thumb went on with thumb.follow, whose candidates sit
  1-3 px off the same cap: TM s22's 2-D 3.8 / 1.1 px gave a 23 mm stereo tip (with the hold 3.0 / 2.4 px,
  10.3 mm: both views drift alike);
* ``thumb_knuckle_both`` (on): act only when both views' thumbs are on a knuckle. With one view enough, TM
  s3 (a pass) moved its left view to a wrong cap paired with the right view's wrong held point and was
  lost (25.0 mm);
* ``thumb_knuckle_reach`` (off): the thumb-reach gate refused TM s5's right pair (left 1.3 px, right 4.6 px
  off: 3.6 px from each other's epipolar line, 38.8 mm from every thumb posture);
* ``thumb_knuckle_body`` (on): no option within ``thumb_knuckle_r`` of the folded finger's projected middle
  and distal phalanges (PIP - DIP - tip): TM s26's best-scoring pair lay on the folded middle's column
  below the knuckle (0.47 / 0.49 against the true cap's 0.53 / 0.34);
* ``thumb_knuckle_on_hand`` (on): options on the hand mask only (cap_tips lists rims in the dark gaps
  between the fingers);
* ``thumb_knuckle_tip`` (off): the folded finger's solved tip (projected) counts as a knuckle too (the
  other kind of the table: TM s6 and wall TM s0 end with both views' thumbs 1.7-7.8 px from the folded
  middle's true tip);
* ``thumb_knuckle_beyond`` (off): options farther from the thumb's projected TM joint than the knuckle:
  it dropped the true caps of TM s20 and s22 (both lost, s22 with no thumb point at all).

Measured numbers of the key are in its comment in :class:`~handmimic.vision.config.TrackerConfig`.
"""
from __future__ import annotations

import math

import numpy as np

from handmimic.vision import thumb as _thumb
from handmimic.vision.thumb_refind_stereo import _BACK_MM, _FRONT_MM, _epi, _set, thumb_reach
from handmimic.vision.thumb_unreach import ring_folded

__all__ = ["active", "knuckles", "apply"]

_FOLDERS = ("index", "middle")
_HELD = 0.5  # a kept point's value in the pair's sum (the half-ring score that costs nothing in thumb.follow)


def active(left_tr, right_tr, solver) -> bool:
    """Is the rule on and can it act this frame (the key > 0, refined, dark background, two views, a solver
    whose previous solve has the ring open and the index or middle folded)?"""
    cfg = left_tr.cfg
    if right_tr is None or solver is None or cfg.thumb_knuckle_r <= 0 or cfg.method != "refined":
        return False
    if getattr(left_tr, "bg", None) is None or left_tr.bg.kind != "dark":
        return False
    prev = getattr(solver, "_prev", None)
    if not prev or "ring" not in prev:
        return False
    if cfg.thumb_unreach_ring_deg > 0 and ring_folded(solver, cfg.thumb_unreach_ring_deg):
        return False
    return any(_flex_deg(solver, f) > cfg.thumb_knuckle_fold_deg for f in _FOLDERS)


def _flex_deg(solver, f: str) -> float:
    _, m, qp = solver._prev[f]
    return math.degrees(float(m) + float(qp))


def knuckles(solver, rig, view: str, fold_deg: float, body: bool = False) -> list:
    """The PIP joints (px, ``view``) of the index and middle whose previous solve has MCP + PIP above
    ``fold_deg`` (deg): the calibrated chain's proximal phalanx end (root frame, :func:`ik._chain_end`'s
    geometry) put in the left camera frame and projected. ``body``: instead, each such finger's projected
    (PIP, DIP, tip) as a (3, 2) array (the folded part seen below its knuckle)."""
    from handmimic.hand.ik import _chain_end

    out = []
    for f in _FOLDERS:
        if _flex_deg(solver, f) <= fold_deg:
            continue
        aa, m, qp = solver._prev[f]
        lg = solver._long[f]
        F1, G1 = lg.L1 * math.cos(m), lg.L1 * math.sin(m)
        pts = [(F1, G1)]
        if body:
            pts.append((F1 + lg.L2 * math.cos(m + qp), G1 + lg.L2 * math.sin(m + qp)))
        P = [solver._from_root(f, (F * math.cos(aa), -F * math.sin(aa), G), solver._wrist) for F, G in pts]
        if body:
            P.append(solver._from_root(f, _chain_end(lg, (aa, m, qp)), solver._wrist))
            out.append(np.asarray(rig.project(np.asarray(P, float), view), float))
        else:
            out.append(np.asarray(rig.project(np.asarray(P, float), view)[0], float))
    return out


def _seg_dist(p, a, b) -> float:
    d = b - a
    t = float(np.clip(((p - a) @ d) / max(float(d @ d), 1e-9), 0.0, 1.0))
    return float(np.hypot(*(p - a - t * d)))


def _near(uv, pts, r: float) -> bool:
    return any(math.hypot(uv[0] - q[0], uv[1] - q[1]) < r for q in pts)


def _options(tr, image, res, kn: list, cfg, count: dict, view: str, root=None, bodies=None) -> list | None:
    """One view's options [(uv px, value)]: None where its thumb is on no knuckle, or has been on one for
    fewer than ``thumb_knuckle_frames`` frames running (``count[view]``; it keeps its point), else the caps
    around the knuckle it is on, at least ``thumb_knuckle_away_r`` tip radii from every folded knuckle
    (module docstring); with ``root`` (px, the thumb's TM joint projected: ``thumb_knuckle_beyond``) only
    caps farther from it than the knuckle."""
    pts = res.points or {}
    p = pts.get("thumb")
    r = tr.hand.radius
    if p is None or not kn or not _near(p, kn, cfg.thumb_knuckle_r * r):
        count[view] = 0
        return None
    count[view] = count.get(view, 0) + 1
    if count[view] < cfg.thumb_knuckle_frames:
        return None
    k = min(kn, key=lambda q: math.hypot(p[0] - q[0], p[1] - q[1]))
    half = cfg.thumb_knuckle_window_r * r
    H, W = image.shape[:2]
    win = (int(max(0, k[0] - half)), int(max(0, k[1] - half)), int(min(W, k[0] + half + 1)),
           int(min(H, k[1] + half + 1)))
    if win[2] - win[0] < 4 or win[3] - win[1] < 4:
        return []
    others = [pts[f] for f in ("index", "middle", "ring") if pts.get(f) is not None]
    out = []
    reach = None if root is None else math.hypot(k[0] - root[0], k[1] - root[1])
    for c in _thumb.cap_tips(tr, image, win):
        uv = np.asarray(c.uv, float)
        if _near(uv, kn, max(cfg.thumb_knuckle_r, cfg.thumb_knuckle_away_r) * r) or _near(uv, others, r):
            continue
        if bodies and any(_seg_dist(uv, B[i], B[i + 1]) < cfg.thumb_knuckle_r * r for B in bodies for i in (0, 1)):
            continue  # (thumb_knuckle_body) on the folded finger's middle or distal phalanx
        if cfg.thumb_knuckle_on_hand and not tr._on_hand(image, uv, r):
            continue
        if reach is not None and math.hypot(uv[0] - root[0], uv[1] - root[1]) < reach:
            continue  # (thumb_knuckle_beyond) nearer the thumb's root than the knuckle: its own body
        out.append((uv.copy(), float(c.score)))
    return out


def apply(left_tr, right_tr, left_res, right_res, images, rig, solver, state: dict, z_ref=None) -> list[str]:
    """Take the thumb off a folded finger's knuckle (module docstring). ``images``: (left, right) as the
    trackers got them; ``solver``: the pipeline's HandSolver; ``state``: the caller's dict kept between
    frames (each view's count of frames running with the thumb on a knuckle); ``z_ref``: the matcher's
    reference depth mm (None: no depth band). Returns the views whose thumb point moved."""
    if left_res is None or right_res is None or left_res.state != "tracking" or right_res.state != "tracking" or \
            (left_res.points or {}).get("thumb") is None or (right_res.points or {}).get("thumb") is None:
        state.clear()
        return []
    cfg = left_tr.cfg
    moved = _hold(left_tr, right_tr, left_res, right_res, images, rig, state) if cfg.thumb_knuckle_hold else []
    kl = knuckles(solver, rig, "left", cfg.thumb_knuckle_fold_deg)
    kr = knuckles(solver, rig, "right", cfg.thumb_knuckle_fold_deg)
    if cfg.thumb_knuckle_tip:  # the folded finger's solved tip counts as a knuckle too
        kl += [B[2] for B in knuckles(solver, rig, "left", cfg.thumb_knuckle_fold_deg, body=True)]
        kr += [B[2] for B in knuckles(solver, rig, "right", cfg.thumb_knuckle_fold_deg, body=True)]
    roots = {"left": None, "right": None}
    if cfg.thumb_knuckle_beyond:
        t0 = np.asarray(solver._from_root("thumb", (0.0, 0.0, 0.0), solver._wrist), float)[None]
        roots = {v: np.asarray(rig.project(t0, v)[0], float) for v in roots}
    bodies = {v: knuckles(solver, rig, v, cfg.thumb_knuckle_fold_deg, body=True) if cfg.thumb_knuckle_body else None
              for v in ("left", "right")}
    ol = _options(left_tr, images[0], left_res, kl, cfg, state, "left", roots["left"], bodies["left"])
    orr = _options(right_tr, images[1], right_res, kr, cfg, state, "right", roots["right"], bodies["right"])
    if (ol is None and orr is None) or (cfg.thumb_knuckle_both and (ol is None or orr is None)):
        return moved
    pl = np.asarray(left_res.points["thumb"], float)
    pr = np.asarray(right_res.points["thumb"], float)
    optl = [(uv, v, True) for uv, v in ol] if ol is not None else [(pl, _HELD, False)]
    optr = [(uv, v, True) for uv, v in orr] if orr is not None else [(pr, _HELD, False)]
    r = 0.5 * (left_tr.hand.radius + right_tr.hand.radius)
    tol = cfg.thumb_refind_stereo_tol * r
    best, best_v = None, -1e9
    for a, va, _ in optl:
        for b, vb, _ in optr:
            v = va + vb
            if v <= best_v or _epi(rig, a, b) > tol:
                continue
            X = rig.triangulate(np.asarray([a], float), np.asarray([b], float))[0]
            if z_ref is not None and not (z_ref - _FRONT_MM <= float(X[2]) <= z_ref + _BACK_MM):
                continue
            if cfg.thumb_knuckle_reach and cfg.thumb_refind_stereo_reach_mm > 0 and \
                    thumb_reach(solver, X) > cfg.thumb_refind_stereo_reach_mm:
                continue
            best, best_v = (a, b), v
    if best is None:
        return moved
    for name, tr, res, uv, held in (("left", left_tr, left_res, best[0], pl), ("right", right_tr, right_res, best[1], pr)):
        if math.hypot(*(uv - held)) > 1e-9:
            _set(tr, res, uv)
            if name not in moved:
                moved.append(name)
            state[name] = 0
            state.setdefault("anchor", {})[name] = np.asarray(uv, float).copy()
    return moved


def _hold(left_tr, right_tr, left_res, right_res, images, rig, state: dict) -> list[str]:
    """``thumb_knuckle_hold``: the views whose thumb this rule moved keep it on those caps while the rule
    stays active: each frame the thumb caps within a tip radius of each anchor are found again
    (:func:`~handmimic.vision.thumb.cap_tips`, a window of 1.5 tip radii) and the nearest becomes the
    thumb's point and the new anchor (thumb.follow's own candidates sit 1-3 px off the same cap, which the
    stereo step turns into 20 mm of depth: TM s22). The hold ends (both anchors dropped, nothing set) when
    a view has no cap there, or when the two views' points would leave one epipolar line
    (``thumb_refind_stereo_tol`` tip radii: the other view found its thumb elsewhere). Returns the views
    whose point it set."""
    anchors = state.get("anchor") or {}
    if not anchors:
        return []
    new = {}
    for name, tr, res, image in (("left", left_tr, left_res, images[0]), ("right", right_tr, right_res, images[1])):
        a = anchors.get(name)
        if a is None:
            new[name] = np.asarray(res.points["thumb"], float)
            continue
        r = tr.hand.radius
        H, W = image.shape[:2]
        win = (int(max(0, a[0] - 1.5 * r)), int(max(0, a[1] - 1.5 * r)), int(min(W, a[0] + 1.5 * r + 1)),
               int(min(H, a[1] + 1.5 * r + 1)))
        caps = [np.asarray(c.uv, float) for c in _thumb.cap_tips(tr, image, win)] \
            if win[2] - win[0] >= 4 and win[3] - win[1] >= 4 else []
        caps = [c for c in caps if math.hypot(*(c - a)) <= r]
        if not caps:
            state.pop("anchor", None)
            return []
        new[name] = min(caps, key=lambda c: math.hypot(*(c - a)))
    tol = left_tr.cfg.thumb_refind_stereo_tol * 0.5 * (left_tr.hand.radius + right_tr.hand.radius)
    if _epi(rig, new["left"], new["right"]) > tol:
        state.pop("anchor", None)
        return []
    moved = []
    for name, tr, res in (("left", left_tr, left_res), ("right", right_tr, right_res)):
        if name not in anchors:
            continue
        anchors[name] = new[name].copy()
        if math.hypot(*(np.asarray(res.points["thumb"], float) - new[name])) > 1e-9:
            _set(tr, res, new[name])
            moved.append(name)
    return moved
