"""The thumb re-found when its held pair is no point the thumb reaches (``refined``, dark background,
``TrackerConfig.thumb_unreach``, beyond the paper; session 9, on since session 10).

In TIM / TM / TIR the thumb folds across the palm while the index and middle fold over it: its
tip slides under the folded fingers and comes out on their little-finger side, a lit cap over the
palm seen in both views (TIM s3 / s19 from frame 35 on). Each view's thumb track coasts meanwhile
onto the folded fingers' outline (the 20-seed table's thumb failures: both views leave the truth
within 1-3 frames of each other, 20-45 px off, the held points on or beside the folded index's or
middle's tip). :mod:`handmimic.vision.thumb_refind_stereo` does not catch it: its trigger (a held
cap facing back or up) stops once the held point lies on a finger's body, and its candidates must be
newly arrived and near the held point.

What does tell: the two views' held points, triangulated, are a point the calibrated thumb chain
does not reach (its IK residual, :func:`~handmimic.vision.thumb_refind_stereo.thumb_reach`: TIM s3
18-22 mm from frame 37 on, TIM s19 18-43 mm from frame 28 on, TM s16 68-315 mm), since the two
views' wrong points lie on different surfaces. So, while that residual exceeds
``thumb_unreach_mm`` (the trigger, both views holding a thumb over the palm):

* each view lists the caps (:func:`handmimic.vision.thumb.cap_tips`) over the palm (a window of
  ``thumb_unreach_window_r`` palm radii around its centre), scoring >= ``thumb_refind_score``,
  facing across the palm (>= ``thumb_refind_face`` toward the little finger's side: the thumb's
  tip points there when it lies across the palm), ``_OTHER_R`` tip radii from the other tips, inside
  the hand mask eroded by ``thumb_unreach_inner_r`` tip radii;
* a re-find is a pair (two caps, or a cap and the other view's held point) on each other's epipolar
  line (``thumb_refind_stereo_tol``), inside the hand's depth band, that the thumb chain reaches
  within ``thumb_unreach_reach_mm`` and that stands ``thumb_refind_stereo_lift_mm`` above the palm;
  the best (scores summed; a held point counts ``thumb_refind_score``) seen two frames running
  becomes both views' points (filters at rest, thumb.follow's tracks restart).

With ``thumb_unreach_lost`` a view whose thumb the tracker has lost takes part too: the trigger is
then the lost view itself (no held pair), its options are its caps alone, and a re-found pair
starts its filter there (TIM s10: the right view's thumb lost from frame 37 while the left lists
the true cap from frame 41).

Tried and dropped: the hand-mask erosion of thumb_refind's candidates (``thumb_unreach_inner_r``
0.8 tip radii: TIM s19's true cap lies near the hand's outline in the right view, where the dark gap
between the ring's and middle's bases runs past it; 0 by default); a pair needing a cap facing
across in one view only (the cap's direction is view-dependent: TM s5's right cap faces -0.74,
TIM s14's left -0.66): no sequence won on the 18 thumb failures.

Session 10, the folded ring (``thumb_unreach_ring_deg``, 40 deg): no re-find while the previous
frame's solve has the ring's MCP + PIP flexion above that (the angle at which
:mod:`handmimic.hand.thumb_hidden` takes the ring as the thumb tip's occluder). The session-9 keys
lost held-out TR s21 s23 s24, the thumb opposing the folded ring: its tip lies under the ring (no cap
shows) and the re-find took another cap pair the chain reaches (TR s21 frame 48: the left view's
held point was 6.5 px from the truth, the right 21.7 px; the pair taken 43.4 / 42.7 px off, 30.6 mm;
TR s23 37 / 38 px, 38.5 mm; TR s24 34 / 34 px, 32.3 mm), while every seeds-0-19 win has the ring open
(TI, TM, TIM). Other guards looked at on these cases and not taken: the chosen pair's chain residual
(0.0-1.8 mm in the losses, 0.0 in the wins) and its lift above the palm (20.6-28.3 mm in the losses,
21.9-36.5 in the wins) do not separate; a pair keeping one view's held point is what the wins TM
s11, TI s16 and off-default TM s1 take, so it cannot be refused. With the gate both keys are on by
default.

Measured numbers: see the key's comment in :class:`~handmimic.vision.config.TrackerConfig`.

Session 22, a second trigger (``thumb_unreach_coast``, frames; 0 = off; 3 by default, the lead's call on
the numbers below): the re-find also runs while a view's :func:`handmimic.vision.thumb.follow` winner
has coasted (taken no cap) for that many frames running (:func:`coasting`), whether or not the held pair
is reachable, and that view's held point is no option (its options are its caps alone, as a lost view's;
the re-found point is set with the filter at rest and follow's tracks restart, the view is not "lost").
The ring gate, the candidates and the pair tests are the plain trigger's. Why: in the thumb-only
failures the thumb's 2-D leaves the cap while it crosses the palm and one view's tracks coast on (the
cheapest measured track off the hand mask, so a coasting one wins) over a held pair that the chain
reaches, so the plain trigger never fires: held-out TM s25 (both views coasting 4-6 radii off from frame
39; the caps list the true cap in both, 0.17 / 0.20 radii), T s34 (the right view coasting from frame
35, 29-38 px off). Runs only on the dark background (``active``), so the wall pools are untouched.

Measured with 3 (``handmimic bench movements --workers 1 --jsonl``, the key's YAML, against main
58afb23's verdicts, /tmp/s22/cmp.py), T TI TM TIM TIR TMR TIMR CH TR: dark seeds 0-19 148 -> 148 of
180 (+0 -0; every record median equal to main's); held-out seeds 20-39 142 -> 144 of 180 (+2 -0:
T s34, TM s25 -- the re-found pair 1.1-2.4 px from the true tip in both views; no other sequence's
medians changed); off-default T TI TM TIM x 0-9 (below) 28 -> 28 of 40, no record changed; fresh TM +
TIM seeds 40-59 (/tmp/thumb_pool) 26 -> 26 of 40 (the trigger held in 15
of them, every verdict equal); OH I M R IM IR MR IMR x 0-19 and 20-39 (/tmp/thumb22/ev.py, 320
sequences): no frame with a coasting run of 3 (the key cannot act there; 155 / 149 passing as main). The same picks with 6. Still failing: TM s16 and TIM s6 (the coasting view's
true cap is not among its caps facing across: nearest 2.7 radii; with thumb.follow's own
candidates as options too TM s16 went 17.9 -> 38.2 mm and TIM s6 16.2 -> 27.8, a wrong cap taken;
with thumb_refind_stereo's epipolar partners for the coasting view no change), TM s6 (no view coasts:
thumb_refind_stereo moves the left view off the true cap at frame 45, 1.1 -> 28 px, paired with the
right view's wrong held point), TIM s25 s37, TM s5 (a 3-D failure with the 2-D right).
Caveat: T s34 and TM s25 were among the failures looked at while building it, so the held-out pool
is not blind for it (one parameter, not tuned).

Session 22, ``thumb_unreach_follow`` (off): each view's options also hold this frame's
:func:`handmimic.vision.thumb.follow` candidates (:func:`follow_options`: not only caps facing
across; follow's own filters, off the other tips and the fingers' rims), each paired only with the
other view's cap facing across (never with a held point nor another follow candidate: a follow
candidate with the other view's held point took wrong caps, TM s16 17.9 -> 38.2 mm). Why: the true cap
is often a follow candidate that faces otherwise (TIM s25's left view 0.32 radii, TM s6's left),
while the other view lists it as a cap facing across. Measured with ``thumb_unreach_coast`` 3 as well
(the same runs as above, against main's verdicts): dark 0-19 148 -> 149 of 180 (+1 -0: TM s6; records
changed in TIM s6 s17, TM s2 s4 s5 s6: TIM s6 16.2 -> 43.0 mm and TM s5 18.2 -> 27.6 mm, both failing
before, TM s5's pairs 0.7 / 1.8 px from the truth but its 3-D worse); held-out 20-39 142 -> 146 of 180
(+4 -0: T s34, TIM s24 s25, TM s25); off-default T TI TM TIM x 0-9 (``--noise 8 --vary-look
--distortion --principal-offset``, /tmp/thumb_pool_off, rendered for it) 28 -> 29 of 40 (+2 -1: won T
s3, TI s3; lost TM s4, a wrong pair at frame 57, 35.8 / 15.5 px off, thumb 33.9 mm; the coasting key
alone keeps every verdict and record there); fresh TM + TIM seeds 40-59 26 -> 26 of 40 (+1 -1: won TM
s56, lost TIM s48: a wrong pair at frame 33, 20.8 / 17.4 px, thumb 32.8 mm, where the coasting key alone
re-finds the right view at frame 36, 1.3 / 2.2 px). Off by the no-loss rule (the off-default and fresh-seed losses).

Session 23, a third trigger (``thumb_unreach_epi_r``, tip radii; 0 = off, THE DEFAULT): the re-find also
runs while the two views' held points lie farther than that many tip radii off each other's epipolar line
(:func:`~handmimic.vision.thumb_refind_stereo._epi`, undistorted points), even where their triangulated
midpoint is a point the chain reaches. Why: two held points on different surfaces triangulate to a
midpoint that may well be reachable: held-out TIM s37 frames 49-69, both views 40-46 px off the tip on the
folded index / middle (1.4-3.9 tip radii from their tips), the held pair 17.9 px = 2.3 radii off its line,
its midpoint 0.0-3.5 mm from a thumb posture, while both views list the true cap facing across (0.10-0.17
radii, score 0.52-0.54, facing 0.85-0.98). The candidates, pair tests and ring gate are the plain trigger's.
Measured with 2.0 (/tmp/thumb23/scan.py: the default pipeline run as ``evaluate_sequence`` runs it, each
re-find logged with its points' px to the truth; T TI TM TIM TIR TR TMR TIMR CH seeds 0-39 of /tmp/pool,
TM TIM 40-59 of /tmp/thumb_pool, T TI TM TIM 0-9 of /tmp/thumb_pool_off, 440 sequences; verdicts against
main 83443e0's in /tmp/s23/base): it fires in 48 sequences and re-finds a pair in 12, the true cap in both
views in 11 (0.8-4.8 px, before 17-64 px off in at least one view: TIM s20 s21 s29 s37 s38, TM s3 s35, fresh
TM s58, off-default TI s6, TIM s2 s9), TI s33 12.6 / 12.2 px (from 21.3 / 12.2). Verdicts: dark 0-19 148 ->
148 of 180, held-out 20-39 144 -> 144, fresh 26 -> 26 of 40, off-default 28 -> 28 of 40: none changed. TIM
s37's thumb passes (41.0 mm -> under 15) but the sequence then fails on the middle's PIP (15.1 deg); TIM s29
(failing on its index MCP) fails on its ring instead (111 mm). Off: no verdict won. Where it acts the 2-D
thumb is right, so it is the candidate to turn on together with a fix of TIM s37's folded middle.
``active``'s dark gate also admits the noise-free grey wall: with this key and
``thumb_refind_stereo_unreach_mm`` 12 together, wall TM TIM TI T x 1-9 and TM TIM T TI TMR s0 (41 of 170): 30
-> 30, no verdict changed, this trigger firing in 12 (wall TIM s0: a pair 14.8 / 28.0 px off at frame 44, the
true cap 0.7 / 3.6 px at 52); OH I M R IM IR MR IMR x seeds 0 1 2 20 21 (40): 0 frames.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from handmimic.vision import fastmask, thumb, thumb_refind
from handmimic.vision.thumb_refind import _side
from handmimic.vision.thumb_refind_stereo import _BACK_MM, _FRONT_MM, _STARTS, _epi, _set, confirmed, palm_height

__all__ = ["active", "apply", "coasting", "follow_options", "held_reach", "ring_folded"]


def active(left_tr, right_tr) -> bool:
    """Is the re-find on (``thumb_unreach``, ``refined``, dark background, two views)?"""
    cfg = left_tr.cfg
    return (right_tr is not None and cfg.thumb_unreach and cfg.method == "refined"
            and getattr(left_tr, "bg", None) is not None and left_tr.bg.kind == "dark")


def held_reach(solver, xyz, limit: float) -> float:
    """:func:`~handmimic.vision.thumb_refind_stereo.thumb_reach` (mm) with an early answer: the
    solve from the previous posture alone when it is already within ``limit`` mm (the common case,
    one IK solve a frame instead of four)."""
    p = solver._to_root("thumb", np.asarray(xyz, float), solver._wrist)
    prev = solver._prev["thumb"]
    best = float(solver._thumb.solve(p, prev, prev)[1])
    if best <= limit:
        return best
    return float(min([best] + [solver._thumb.solve(p, s, s)[1] for s in _STARTS]))


def coasting(tr) -> bool:
    """(``thumb_unreach_coast``) Did :func:`handmimic.vision.thumb.follow`'s winning track coast this
    frame in tracker ``tr``'s view (it holds tracks, and the winner took no cap)?"""
    st = getattr(tr, "_thumb", None)
    return bool(thumb.engaged(tr) and st["hyps"][0].cand is None)


def ring_folded(solver, limit_deg: float) -> bool:
    """Has the previous frame's solve (``solver._prev``) the ring folded: MCP + PIP flexion above
    ``limit_deg`` (deg)? (``thumb_unreach_ring_deg``; as :mod:`handmimic.hand.thumb_hidden`'s
    ``_FOLD_DEG`` decides that the folded ring may cover the thumb's tip.)"""
    prev = getattr(solver, "_prev", None)
    if not prev or "ring" not in prev:
        return False
    _, mcp, pip = prev["ring"]
    return math.degrees(float(mcp) + float(pip)) > limit_deg


def _caps(tr, image, res) -> list:
    """One view's caps over the palm: [(uv px, score)] (see the module docstring)."""
    cfg, hand = tr.cfg, tr.hand
    r, R = hand.radius, hand.palm_radius
    pts = res.points or {}
    palm = np.asarray(res.extra["palm"], float)
    H, W = image.shape[:2]
    half = cfg.thumb_unreach_window_r * R
    win = (int(max(0, palm[0] - half)), int(max(0, palm[1] - half)),
           int(min(W, palm[0] + half + 1)), int(min(H, palm[1] + half + 1)))
    if win[2] - win[0] < 4 or win[3] - win[1] < 4:
        return []
    _, side = _side(tr)
    others = [pts[k] for k in ("index", "middle", "ring") if pts.get(k) is not None]
    if res.extra.get("little") is not None and not tr.finger_lost.get("little"):
        others.append(res.extra["little"])
    m = fastmask.hand_mask_bool(image, tr.bg, win, hand.polarity)
    ks = int(2 * cfg.thumb_unreach_inner_r * r) | 1
    inner = cv2.erode(m.astype(np.uint8), np.ones((ks, ks), np.uint8)) > 0 if ks > 1 else m
    out = []
    for c in thumb.cap_tips(tr, image, win, k=30, min_score=0.3):
        if not thumb_refind.facing_apart(tr, c, side, others):
            continue
        u, v = int(c.uv[0]) - win[0], int(c.uv[1]) - win[1]
        if not (0 <= v < inner.shape[0] and 0 <= u < inner.shape[1] and inner[v, u]):
            continue
        out.append((np.asarray(c.uv, float).copy(), float(c.score)))
    return out


def apply(left_tr, right_tr, left_res, right_res, images, rig, state: dict, z_ref=None,
          solver=None) -> list[str]:
    """Re-find the thumb while its held pair is unreachable (see the module docstring). Arguments as
    :func:`handmimic.vision.thumb_refind_stereo.apply` (``solver`` required: None does nothing).
    Returns the views whose thumb point moved."""
    if solver is None or left_res is None or right_res is None or left_res.state != "tracking" or \
            right_res.state != "tracking":
        state.clear()
        return []
    cfg = left_tr.cfg
    coast = False
    if cfg.thumb_unreach_coast > 0:  # (session 22) each view's frames running with follow's winner coasting
        runs = state.setdefault("coast", [0, 0])
        for i, tr in enumerate((left_tr, right_tr)):
            runs[i] = runs[i] + 1 if coasting(tr) else 0
        coast = max(runs) >= cfg.thumb_unreach_coast
    if cfg.thumb_unreach_ring_deg > 0 and ring_folded(solver, cfg.thumb_unreach_ring_deg):
        state["seen"] = None
        return []  # the thumb crossing the palm ends under the folded ring: no cap is its tip
    held, lost = [], []
    for i, (tr, res) in enumerate(((left_tr, left_res), (right_tr, right_res))):
        pts = res.points or {}
        if not res.extra or "palm" not in res.extra:
            state["seen"] = None
            return []
        if coast and state["coast"][i] >= cfg.thumb_unreach_coast:
            held.append(None)  # (thumb_unreach_coast) this view's tip is lost on a coasting track: caps alone
            continue
        if pts.get("thumb") is None or tr.finger_lost.get("thumb"):
            if not cfg.thumb_unreach_lost:
                state["seen"] = None
                return []
            held.append(None)  # (thumb_unreach_lost) this view's thumb is lost: re-found from the caps alone
            lost.append(tr)
            continue
        p = np.asarray(pts["thumb"], float)
        if float(np.linalg.norm(p - np.asarray(res.extra["palm"], float))) > cfg.thumb_refind_palm_r * tr.hand.palm_radius:
            state["seen"] = None
            return []
        held.append(p)
    pl, pr = held

    def tri(a, b):
        return rig.triangulate(np.asarray([a], float), np.asarray([b], float))[0]

    r = 0.5 * (left_tr.hand.radius + right_tr.hand.radius)
    if not lost and not coast and held_reach(solver, tri(pl, pr), cfg.thumb_unreach_mm) <= cfg.thumb_unreach_mm:
        if not (cfg.thumb_unreach_epi_r > 0 and _epi(rig, pl, pr) > cfg.thumb_unreach_epi_r * r):
            state["seen"] = None
            return []  # the held pair is a point the thumb reaches (thumb_unreach_epi_r: on its epipolar line)
        state["epi_at"] = int(getattr(left_tr, "frame", -1))  # (thumb_unreach_epi_r fired: the frame, for scans)
    cl = _caps(left_tr, images[0], left_res)
    cr = _caps(right_tr, images[1], right_res)
    s0 = cfg.thumb_refind_score
    # options: (uv, value, kind): 1 a cap, 0 the held point, 2 (thumb_unreach_follow) a follow candidate
    optl = [(uv, v, 1) for uv, v in cl] + ([] if pl is None else [(pl, s0, 0)])
    optr = [(uv, v, 1) for uv, v in cr] + ([] if pr is None else [(pr, s0, 0)])
    if cfg.thumb_unreach_follow:
        optl += [(uv, v, 2) for uv, v in follow_options(left_tr, cl)]
        optr += [(uv, v, 2) for uv, v in follow_options(right_tr, cr)]
    tol = cfg.thumb_refind_stereo_tol * r
    best, best_v = None, -1e9
    for a, va, na in optl:
        for b, vb, nb in optr:
            if not (na or nb) or va + vb <= best_v:
                continue  # (the held pair: nothing re-found)
            if (na == 2 or nb == 2) and na + nb != 3:
                continue  # a follow candidate pairs only with the other view's cap
            if _epi(rig, a, b) > tol:
                continue
            X = tri(a, b)
            if z_ref is not None and not (z_ref - _FRONT_MM <= float(X[2]) <= z_ref + _BACK_MM):
                continue
            if held_reach(solver, X, 0.0) > cfg.thumb_unreach_reach_mm:
                continue
            if cfg.thumb_refind_stereo_lift_mm > 0 and palm_height(solver, X) < cfg.thumb_refind_stereo_lift_mm:
                continue
            best, best_v = (a, b), va + vb
    if not confirmed(state, best, r):
        return []
    moved = []
    for name, tr, res, uv, h in (("left", left_tr, left_res, best[0], pl), ("right", right_tr, right_res, best[1], pr)):
        if h is None:
            if tr in lost:
                _found(tr, res, uv)
            else:
                _set(tr, res, uv)
            moved.append(name)
        elif math.hypot(*(uv - h)) > 1e-9:
            _set(tr, res, uv)
            moved.append(name)
    return moved


def follow_options(tr, caps: list) -> list:
    """(``thumb_unreach_follow``) This frame's :func:`handmimic.vision.thumb.follow` candidates of
    tracker ``tr``'s view that are not within 0.3 tip radii of one of ``caps`` ([(uv px, score)]):
    [(uv px, half-ring score; a plain candidate's weighted as follow weighs it)]; none while follow
    holds no tracks (its candidates would be another frame's)."""
    if not thumb.engaged(tr):
        return []
    r = tr.hand.radius
    out = []
    for c in tr._thumb.get("cands") or []:
        if any(math.hypot(*(c.uv - u)) < 0.3 * r for u, _ in caps):
            continue
        out.append((np.asarray(c.uv, float).copy(), float(c.score) * (1.0 if c.rim else thumb._PLAIN_W)))
    return out


def _found(tr, res, uv) -> None:
    """(``thumb_unreach_lost``) a lost thumb found again at ``uv``: its filter started there (as the
    tracker's own re-acquisition does), not lost, this frame's result at ``uv``."""
    kf = tr.filters["thumb"]
    kf.init(np.asarray(uv, float), r_std=tr.cfg.r_meas)
    tr.finger_lost["thumb"] = False
    tr._off_hand["thumb"] = 0
    tr.missed["thumb"] = 0
    res.points["thumb"] = (float(uv[0]), float(uv[1]))
    ts = getattr(tr, "_thumb", None)
    if ts is not None:
        ts["hyps"] = []
