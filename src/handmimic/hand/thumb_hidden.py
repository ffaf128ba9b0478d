"""The thumb's tip hidden under a folded finger (``PipelineConfig.thumb_hidden``, beyond the paper).

When the thumb folds across the palm under a folded finger (TR, TIR, TMR, TIMR, CH), its tip
goes out of sight in both views and both trackers' thumb points stop where the thumb's visible
body goes under the occluder. Measured on the baseline (a33c20a, 640x480, seeds 0-2): in every
failing thumb of those movements the true tip was hidden in both views on the last frame (the
renderer's ``visible`` flags; CH s2 and TMR s0: in one view), and the tracked points lay 15-50
px from the true tip; in TR seed 0 both views' rays through the tracked points pass 1.0 / 0.9
mm from the true thumb's proximal phalanx (MCP -> IP) and 19.5 / 11.0 mm from its tip: the
tracker sits on the thumb's body at the occluding ring's outline. Solved as a tip, eq. 9 then
puts the thumb's tip on those rays (25 mm off, constant over the last 20 frames: TR's
systematic 25 mm), with its joints at their limits (MCP 0, IP 90 against the true 48 / 42 deg).

:func:`refine` replaces that solution where a view's tracked thumb point lies on a folded
finger (its camera ray passes within that finger's radius plus ``_NEAR_R`` thumb tip radii of
the finger's 3-D model, solved this frame; a finger counts as folded above ``_FOLD_DEG`` of MCP +
PIP flexion). Each thumb posture (eq. 6 box, TM-AA = 0) is scored by

* in a view whose point lies on a folded finger: the ray's miss of the thumb's proximal and
  distal phalanges (the point is on the thumb's body), capped at ``_CAP`` sigma (the point may
  be off the thumb altogether: TR s1's last frames, the palm's outline);
* in a view whose point lies on none: the tip's distance to the ray, capped too;
* in every view: how far the tip is from being hidden by a folded finger (the sight line from
  the camera to the tip passing within a segment's radius, in front of the tip; the tip hidden
  in both views: the cameras are close, and the other view's point is often wrong elsewhere on
  the hand, CH s0's left);
* the pull toward the previous frame's thumb (``_PRIOR`` mm per rad);

as a negative log-likelihood (sigma ``_SIGMA`` mm), and the thumb becomes the posterior mean
(weights exp(-cost / 2)) over a 10 deg grid of the box, then over a 5 deg grid around that mean:
the mean, not the best posture, as the hidden tip is weakly determined (on TR seed 0's last
frame the grid postures with both rays within 4 mm of the thumb's body and the tip hidden in
both views have tips 0.4-19.7 mm from the truth, median 9.2, their mean 2.8; the best posture
with a prior of 30 mm/rad: 12 mm, the mean with 10: 4.8).

Only a folded ring is taken as the occluder (``_OCC``): with the index and middle too, TM s1
(the thumb's tip visible in both views beside the folded middle, the left point 17 px off on
the middle's outline) was taken as hidden and went 6.2 -> 22.6 mm (TM 67 -> 33 %); ring only:
TM as before, the five thumb-fold movements 7 -> 8 thumb fails of 15 (prior 10 mm/rad).

Measured (640x480, noise 0, the final frame's thumb within 15 mm, ``handmimic bench movements``
on a33c20a + this): TR, TIR, TMR, TIMR, CH x seeds 0-2: thumb fails 13 -> 6 (TR 3 -> 0, TIMR 3
-> 1, the one left lost on the last frame, CH 3 -> 1), TR 0 -> 100 %, the other rows' success
unchanged (their other fingers fail); held-out seeds 3-5: 14 -> 9, TR 0 -> 100 %; the 12 other
movements x 3: every verdict as before (TM's thumb included); ``--vary-look --noise 8``, 2
seeds: thumb fails 9 -> 2, TR and TIR 0 -> 50 %. Still failing: where the occluding fingers
are themselves solved 20-30 deg off (TMR s1-2, CH s0, TIR s1: the hidden region is then
elsewhere) and where the tracked points are 25-50 px off the thumb in both views. CPU: TR s0
26 of 62 frames replaced, 7.2 ms per call over its 55 calls (~15 ms where it replaces: two grids
of 4000 and 2400 postures; 0.0 where no view is on the folded ring); the pipeline's thread 23.0
vs 22.3 ms per frame off / on (noise), T s0 12.6 / 14.0. The
prior's weight (seeds 0-2): 10 mm/rad 8 thumb fails, 20: 8, 5 (taken): 6, 2.5 and 0: 6;
seeds 3-5: 10 and 5 both 9.

Tried and dropped (prior 10 mm/rad): the hidden tip required only in the views whose point lies on the folded
finger (7 -> 9 thumb fails: CH s0's left point, 60 px off elsewhere on the hand, then pinned
the tip); the best posture instead of the posterior mean (TR s0 / s2: 12.0 / 11.3 mm against
4.8 / 7.0; the prior, 30 mm/rad, anchors it on the IK's redundant posture before the tip hid,
IP 14 against the true 33 deg); acting only when every view's point lies on the folded finger
(10 fails: TR s1 back to 27 mm); keeping the IK's answer where "every point the visible tip"
explains the points as well (the log of the summed likelihood over the grid): 9 fails, TM s1
still lost.

Session 6 (``_OCC_BOTH``): the index and middle count as occluders too where the ring is folded
as well (a fist: the fingers folded over the thumb) and both views' points lie on a folded
finger (its ray within the finger's radius + ``_NEAR_R``); the hidden tip is then required in
both views as before. Measured (``handmimic bench movements --sequences 20``, 640x480, against
42c0576): TIMR 15 -> 30 % (thumb fails 11 -> 5 of 20: seeds 0, 4, 6, 8, 13, 14 pass the thumb),
TIR 30 -> 35 %, TMR 35 -> 35 %, CH 15 % (thumb fails 6 of 20 after); TM and TIM (the ring open)
65 -> 65 % and 15 -> 15 % (the same failing seeds); held-out seeds 20-25 TIMR 0 -> 0 %, CH 17 -> 17 %
(the same verdicts; CH s23 / s25's thumb 50.0 / 48.5 -> 34.9 / 21.0 mm); ``--noise 8 --vary-look
--distortion --principal-offset`` seeds 0-2 TIMR 33 -> 33 %, CH 0 -> 0 % (the same verdicts; CH
s1's thumb 41.8 -> 38.4 mm). Not measured: the 17 x 3 table. Tried: without the ring gate (the
index/middle whenever both views lie on them) TM 65 -> 35 % (seeds 1, 2, 11, 13, 14, 15, 19: the
tip visible over / beside the folded middle, both trackers on the middle's outline, taken as
hidden) while TIMR 15 -> 30 % the same.

CPU (session 4): :func:`refine` scores the grids through :func:`_costs_fast` (the coarse grid's
chains cached per thumb geometry, coordinates as rows, segment distances as quadratics in the
sample parameter, the sight lines against the occluders as one product, the clipped fine grid's
repeated postures scored once and weighed by their count, its chains from per-axis sines and
cosines), the same posterior mean as through :func:`_costs` to ~4e-12 deg / 2e-12 mm per call
(TR s0 + CH s0's 27 replacing calls). Per replacing call 18.2 -> 3.6 ms CPU (same process); over
TR, TIR, TMR, TIMR, CH x seeds 0-1 (527 calls) mean 6.2 -> 1.0 ms, p99 20.2 -> 3.1 ms; ``handmimic
bench speed`` (TIMR, 640x480, back to back, loaded 2-core machine) cpu median 38 -> 27-28 ms, the
ik stage's median 14 -> 3.2 ms. End to end, the records equal the reference's to <= 1.7e-4 deg,
the reference's own run-to-run spread (two runs of the same tree: up to 8e-4 deg, TIR s1); the
bench movements rows (TR TIR TMR TIMR CH x 3, and ``--vary-look --noise 8`` x 2) as before.
Session 5: the grids' costs and the fine grid's chains compiled (:mod:`handmimic.hand.fastik`,
numba; ``fastik.use(False)`` gives the NumPy path above): refine 0.78 -> 0.29 ms per call, the
ik stage of ``bench speed`` 3.3 -> 1.5 ms, the same posterior means to ~1e-11 deg.

Session 23 (checked, nothing built): a gate on how well the stereo thumb agrees with its two views cannot
separate anything. The pipeline's stereo thumb is the right tracker's own point triangulated with the left
tracker's (``StereoConfig.thumb_refine`` "off", ``use_tracker_point``, ``correlate`` "missing": the
correlation runs only where the right tracker has no thumb), so it agrees with both by construction.
Measured (/tmp/thumb23/scan.py, the pipeline with session 23's ``thumb_refind_stereo_unreach_mm`` 12, over T TI TM
TIM TIR TR TMR TIMR CH seeds 0-39, TM TIM 40-59 and the off-default T TI TM TIM 0-9, 440 sequences, every frame): the matcher's right thumb differed
from the right tracker's point by more than 0.5 px on 0 frames; this step replaced the thumb in 203 of the
440 (all 40 of TR, TIR, TMR, TIMR, CH; TIM 1, TM 2), on the last frame of 200. TMR s0's oracle case (the
true 3-D thumb overwritten) is the oracle's own: the trackers' 2-D points stay on the folded ring there, so
the step's trigger (a view's ray on the folded ring) holds; without the oracle the stereo thumb from those
points is wrong (session 21: ``thumb_hidden: false`` fails TMR s0 s1 s14, CH s7 on the thumb). A gate needs a signal
the stereo thumb does not share with the 2-D points, e.g. the left patch's correlation along the epipolar
line (``StereoConfig.thumb_refine`` "on") or the 3-D point's visibility test against the solved ring.
"""

from __future__ import annotations

import math

import numpy as np

from handmimic.hand.model import LIMITS

__all__ = ["refine", "refine_under", "under_gate", "thumb_chains", "occluders"]

_THUMB = ("thumb_tm_fe", "thumb_mcp_aa", "thumb_mcp_fe", "thumb_ip_fe")
_NEAR_R = 1.5  # a ray within the occluder's radius + this many thumb tip radii: the point is on it
_FOLD_DEG = 40.0  # a finger with MCP + PIP flexion above this may cover the thumb's tip (deg)
_OCC = ("ring",)  # the fingers that may hide the thumb's tip (index and middle too: TM s1 lost, below)
# session 6: the index and middle count as occluders too, but only with the ring folded (in _OCC)
# and where both views' points lie on a folded finger; () turns this off (numbers in the module
# docstring, "Session 6")
_OCC_BOTH = ("index", "middle")
_SIGMA = 3.0  # mm: a ray's miss of the thumb's body / tip, and the tip's uncovered margin, cost 1 at this
_PRIOR = 5.0  # mm per rad: the pull toward the previous frame's thumb joints
_CAP = 2.0  # a view's miss of the thumb's body counts up to this many sigma
_COARSE = 10.0  # deg: the first grid's step
_FINE = 5.0  # deg: the second grid's step ...
_FINE_HALF = 15.0  # ... within this many deg of the first grid's mean
_SAMPLES = 6  # points along each segment for the ray distances


def thumb_chains(model, pose, q_deg: np.ndarray) -> np.ndarray:
    """The thumb's joints (TM, MCP, IP, tip) for postures ``q_deg`` (N, 4: TM-FE, MCP-AA,
    MCP-FE, IP-FE deg) in the camera frame of ``pose``, shape (N, 4, 3) mm. Vectorised
    :meth:`HandModel.chain <handmimic.hand.model.HandModel.chain>` for the thumb."""
    loc = _thumb_local(model, q_deg)
    o, A = model.root_frame("thumb")
    return (loc @ A.T + o) @ pose.R.T + pose.t


def _thumb_local(model, q_deg: np.ndarray) -> np.ndarray:
    """:func:`thumb_chains` in the thumb's root frame (before ``root_frame`` and the pose): (N, 4, 3) mm."""
    q = np.radians(np.asarray(q_deg, float))
    L = model.params.fingers["thumb"].lengths
    tw = math.radians(model.params.fingers["thumb"].twist_deg)
    tm, a, f1, ip = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    z = np.zeros_like(tm)
    m = np.stack([np.cos(tm), z, np.sin(tm)], 1)
    zl = np.stack([-np.sin(tm), z, np.cos(tm)], 1)
    c = math.cos(tw) * zl + math.sin(tw) * np.array([0.0, 1.0, 0.0])
    side = np.cross(c, m)
    xl = np.cos(a)[:, None] * m + np.sin(a)[:, None] * side
    f2 = f1 + ip
    p1 = L[0] * m
    p2 = p1 + L[1] * (np.cos(f1)[:, None] * xl + np.sin(f1)[:, None] * c)
    p3 = p2 + L[2] * (np.cos(f2)[:, None] * xl + np.sin(f2)[:, None] * c)
    return np.stack([np.zeros_like(p1), p1, p2, p3], 1)


def occluders(model, pose, joints: dict, fold_deg: float = _FOLD_DEG,
              fingers: tuple = _OCC) -> list[tuple[np.ndarray, np.ndarray]]:
    """The folded fingers of ``fingers`` (``_OCC``) as capsules: a list of (joints (4, 3) camera frame mm, the
    3 segments' radii (3,) mm), one per finger whose MCP + PIP flexion exceeds ``fold_deg``."""
    out = []
    for f in fingers:
        if float(joints.get(f"{f}_mcp_fe", 0.0)) + float(joints.get(f"{f}_pip_fe", 0.0)) <= fold_deg:
            continue
        out.append((model.chain(f, joints, pose), np.asarray(model.params.fingers[f].radii, float)))
    return out


_T = np.linspace(0.0, 1.0, _SAMPLES)  # the sample parameters along a segment (as _seg_samples)


def _seg_samples(P: np.ndarray, i: int) -> np.ndarray:
    """Points along segment i of chains P (..., 4, 3): (..., S, 3)."""
    t = _T[:, None]  # np.linspace(0, 1, _SAMPLES), made once
    a, b = P[..., i, None, :], P[..., i + 1, None, :]
    return a + (b - a) * t


def _ray_dist(X: np.ndarray, o: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Distance of points X (..., 3) to the ray o + t d (d unit), mm."""
    v = X - o
    k = v @ d
    return np.linalg.norm(v - k[..., None] * d, axis=-1)


def _on_occluder(o, d, occ, r_tip) -> bool:
    """Does the ray (o, d) pass within an occluder segment's radius + _NEAR_R tip radii?"""
    for P, rad in occ:
        for i in range(3):
            if float(_ray_dist(_seg_samples(P, i), o, d).min()) < rad[i] + _NEAR_R * r_tip:
                return True
    return False


def _uncovered(tips: np.ndarray, cam: np.ndarray, occ) -> np.ndarray:
    """How far (mm) each tip (N, 3) is from being hidden from camera ``cam`` by an occluder:
    min over the occluders' segments in front of it of (distance of the sight line to the
    segment's axis - its radius); <= 0: hidden. (N,)"""
    v = tips - cam
    L = np.linalg.norm(v, axis=1)
    d = v / L[:, None]
    best = np.full(len(tips), np.inf)
    for P, rad in occ:
        for i in range(3):
            S = _seg_samples(P, i)  # (S, 3)
            w = S - cam  # (S, 3)
            k = w @ d.T  # (S, N): each sample's depth along each sight line
            perp = np.linalg.norm(w[:, None, :] - k[..., None] * d[None], axis=2)  # (S, N)
            gap = np.where(k < L[None] - 1.0, perp - rad[i], np.inf)
            best = np.minimum(best, gap.min(0))
    return best


def _costs(Q, model, pose, views, occ, q_prev, r_tip):
    """The cost of each posture Q (N, 4 deg)."""
    C = thumb_chains(model, pose, Q)
    tips = C[:, 3]
    cost = np.zeros(len(Q))
    body = np.concatenate([_seg_samples(C, 1), _seg_samples(C, 2)], axis=1)  # (N, 2S, 3)
    for cam, o, d, covered in views:
        if covered:
            miss = np.maximum(_ray_dist(body, o, d).min(1) - r_tip, 0.0)
            cost += np.minimum(miss / _SIGMA, _CAP) ** 2  # capped: the point may be off the thumb
        else:  # the tip on the ray, capped too (a point of another view off the thumb)
            cost += np.minimum(_ray_dist(tips, o, d) / _SIGMA, _CAP) ** 2
        # the tip hidden from every camera: its two views lie close (the covered point's
        # neighbour in the other view may be a wrong point elsewhere on the hand: CH s0's left)
        un = np.maximum(_uncovered(tips, cam, occ) + 0.5 * r_tip, 0.0)
        cost += (np.minimum(un, 50.0) / _SIGMA) ** 2
    if q_prev is not None:
        cost += _prior_cost(Q, q_prev)
    return cost, tips


_LOCAL_CACHE: dict = {}  # (lengths, twist) -> (the coarse grid (N, 4 deg), its thumb chains in the root frame)


def _coarse_local(model, lo, hi):
    """The coarse grid of the eq. 6 box and its chains in the thumb's root frame, computed once per
    thumb geometry (they do not change from frame to frame: only the root frame and the pose do)."""
    fp = model.params.fingers["thumb"]
    key = (tuple(float(v) for v in fp.lengths), float(fp.twist_deg), tuple(lo), tuple(hi))
    hit = _LOCAL_CACHE.get(key)
    if hit is None:
        Q = _grid(lo, hi, _COARSE)
        hit = (Q, _thumb_local(model, Q))
        Q.setflags(write=False)
        hit[1].setflags(write=False)
        if len(_LOCAL_CACHE) > 16:
            _LOCAL_CACHE.clear()
        _LOCAL_CACHE[key] = hit
    return hit


def _occ_samples(occ):
    """The occluders' segment samples (M, 3), M = 3 segments x ``_SAMPLES`` per occluder, and each
    segment's radius (M / _SAMPLES,)."""
    S = np.concatenate([_seg_samples(P, i) for P, _ in occ for i in range(3)], axis=0)
    rad = np.concatenate([np.asarray(r, float)[:3] for _, r in occ])
    return S, rad


_INPLACE = [True]  # _uncovered_fast's tail in one buffer (speed19 "uncovered_inplace"; off: the temporaries)


def _uncovered_fast(tips: np.ndarray, cam: np.ndarray, S: np.ndarray, rad: np.ndarray) -> np.ndarray:
    """:func:`_uncovered` with the occluders' samples ``S`` (M, 3) / segment radii of
    :func:`_occ_samples`, the tips given as (3, N) coordinate rows, as one (M, N) product: a sample's
    squared distance to a sight line as |w|^2 - (w . d)^2 (d unit) instead of the norm of
    w - (w . d) d, the square root then taken once per segment, of its samples' minimum (equal to
    ~1e-11 mm where the tip is not hidden; where a sample lies on the sight line ~1e-5 mm, but there
    the gap is -radius and clipped away)."""
    v = tips - cam[:, None]  # (3, N)
    L = np.sqrt((v * v).sum(0))
    d = v / L
    w = S - cam  # (M, 3)
    k = w @ d  # (M, N): each sample's depth along each sight line (samples first: the minima
    # below then run over leading axes, row against row, not over short rows)
    if _INPLACE[0]:
        # (speed, session 19) the same element-wise operations into one (M, N) buffer instead of five
        # temporaries: the same values (the where's condition negated, so a NaN depth gives inf there too)
        p2 = np.multiply(k, k)
        np.subtract(np.einsum("ij,ij->i", w, w)[:, None], p2, out=p2)
        np.copyto(p2, np.inf, where=~(k < L - 1.0))
        p2 = p2.reshape(-1, _SAMPLES, tips.shape[1]).min(1)  # (segments, N)
        np.maximum(p2, 0.0, out=p2)
        np.sqrt(p2, out=p2)
        p2 -= rad[:, None]
        return p2.min(0)
    p2 = np.where(k < L - 1.0, np.einsum("ij,ij->i", w, w)[:, None] - k * k, np.inf)
    p2 = p2.reshape(-1, _SAMPLES, tips.shape[1]).min(1)  # (segments, N)
    return (np.sqrt(np.maximum(p2, 0.0)) - rad[:, None]).min(0)


_TW = np.stack([(1.0 - _T) ** 2, 2.0 * _T * (1.0 - _T), _T ** 2])  # |(1-t) a + t b|^2's coefficients
# ... for the 2 thumb segments (MCP-IP, IP-tip): rows (segment, t), columns |MCP|^2, |IP|^2, |tip|^2,
# MCP . IP, IP . tip (the offsets across a ray)
_TWM = np.zeros((2 * _SAMPLES, 5))
for _i in range(2):
    _TWM[_i * _SAMPLES:(_i + 1) * _SAMPLES, _i] = _TW[0]
    _TWM[_i * _SAMPLES:(_i + 1) * _SAMPLES, 3 + _i] = _TW[1]
    _TWM[_i * _SAMPLES:(_i + 1) * _SAMPLES, _i + 1] = _TW[2]
del _i


def _costs_fast(loc, model, pose, views, occ_s, Q, q_prev, r_tip):
    """:func:`_costs` from the postures' chains ``loc`` (N, 4, 3) in the thumb's root frame
    (:func:`_thumb_local`) and the occluders' samples ``occ_s`` (:func:`_occ_samples`), in fewer
    and smaller array passes (equal to ~1e-10 in cost; ``tests/test_thumb_hidden_fast.py``):

    * a ray's distance to the points along a segment from the segment ends' offsets across the
      ray (the offset is linear along the segment), as a quadratic in the sample parameter, the
      square root taken once of the minimum;
    * the sight lines' distances to the occluders as one product (:func:`_uncovered_fast`).
    """
    o, A = model.root_frame("thumb")
    n = len(loc)
    # coordinates as rows (3, joint x N): the root frame and the pose as one affine map
    Rm = pose.R @ A
    C = Rm @ np.ascontiguousarray(loc.transpose(2, 1, 0)).reshape(3, -1) + (pose.R @ o + pose.t)[:, None]
    tips = C[:, 3 * n:]  # (3, N)
    cost = np.zeros(n)
    for cam, ro, d, covered in views:
        if covered:
            V = C[:, n:] - ro[:, None]  # (3, 3N): MCP, IP, tip
            U = V - d[:, None] * (d @ V)[None]  # their offsets across the ray
            # the offset is linear along a segment: |(1-t) a + t b|^2 from |a|^2, a . b, |b|^2
            X = np.concatenate([(U * U).sum(0), (U[:, :2 * n] * U[:, n:]).sum(0)]).reshape(5, n)
            m2 = (_TWM @ X).min(0)  # (2 x _SAMPLES, N) squared distances -> their minimum
            miss = np.maximum(np.sqrt(np.maximum(m2, 0.0)) - r_tip, 0.0)
            cost += np.minimum(miss / _SIGMA, _CAP) ** 2
        else:
            v = tips - ro[:, None]
            u = v - d[:, None] * (d @ v)[None]
            cost += np.minimum(np.sqrt((u * u).sum(0)) / _SIGMA, _CAP) ** 2
        cost += _uncovered_cost(tips, cam, occ_s, r_tip)
    if q_prev is not None:
        cost += _prior_cost(Q, q_prev)
    return cost, tips.T


def _uncovered_cost(tips: np.ndarray, cam: np.ndarray, occ_s, r_tip: float) -> np.ndarray:
    """The cost of tips (3, N) seen by the camera at ``cam`` beyond the occluders' cover
    (``occ_s`` from :func:`_occ_samples`): the uncovered margin, capped at 50 mm, per sigma squared."""
    if _TAIL[0] and _tail_jit.enabled():
        return _uncovered_cost_tail(tips, cam, occ_s, r_tip)
    un = np.maximum(_uncovered_fast(tips, cam, *occ_s) + 0.5 * r_tip, 0.0)
    return (np.minimum(un, 50.0) / _SIGMA) ** 2


_TAIL = [True]  # _uncovered_cost's element-wise tail compiled (speed20 "uncovered_tail"; off: NumPy's passes)


def _uncovered_cost_tail(tips: np.ndarray, cam: np.ndarray, occ_s, r_tip: float) -> np.ndarray:
    """:func:`_uncovered_cost` bit for bit (speed, session 20; ``tests/test_speed_s20.py``):
    the sight lines, their unit directions, the (M, N) depth product ``w @ d`` and the samples'
    squared norms by the same NumPy calls as :func:`_uncovered_fast`, the rest (seven element-wise
    passes and two minima over the (M, N) buffer) in one compiled loop of the same IEEE operations
    (squares as products, the minima and maxima propagating NaN as NumPy's do)."""
    S, rad = occ_s
    v = tips - cam[:, None]  # (3, N)
    L = np.sqrt((v * v).sum(0))
    d = v / L
    w = S - cam  # (M, 3)
    k = w @ d  # (M, N)
    ww = np.einsum("ij,ij->i", w, w)
    return _cost_tail(k, ww, L, np.asarray(rad, float), 0.5 * r_tip, _SAMPLES, _SIGMA)


def _cost_tail_py(k, ww, L, rad, half_tip, samples, sigma):
    """(compiled) :func:`_uncovered_cost_tail`'s loop: per tip j, the least over segments of
    sqrt(max(least over the segment's samples of |w|^2 - k^2 (inf where k >= L - 1), 0)) - radius,
    then (min(max(that + half_tip, 0), 50) / sigma)^2."""
    M, N = k.shape
    nseg = M // samples
    out = np.empty(N)
    for j in range(N):
        lim = L[j] - 1.0
        best = np.inf
        for g in range(nseg):
            m = np.inf
            for t in range(samples):
                i = g * samples + t
                kk = k[i, j]
                x = ww[i] - kk * kk if kk < lim else np.inf
                if x < m or x != x:
                    if m == m:
                        m = x
            if m < 0.0:  # (np.maximum(m, 0.0): NaN and -0.0 kept)
                m = 0.0
            q = np.sqrt(m) - rad[g]
            if q < best or q != q:
                if best == best:
                    best = q
        u = best + half_tip
        if u < 0.0:
            u = 0.0
        if u > 50.0:
            u = 50.0
        u = u / sigma
        out[j] = u * u
    return out


from handmimic._numba import Switch as _Switch, jit as _jit  # noqa: E402

_cost_tail = _jit(_cost_tail_py)
_tail_jit = _Switch()  # (numba absent: NumPy's passes)


def _prior_cost(Q: np.ndarray, q_prev) -> np.ndarray:
    """The pull of the postures Q (N, 4) deg toward the previous thumb ``q_prev``."""
    dq = np.radians(Q - np.asarray(q_prev, float))
    return (_PRIOR / _SIGMA) ** 2 * (dq ** 2).sum(1)


def _score(loc, model, pose, views, occ_s, Q, q_prev, r_tip):
    """:func:`_costs_fast`, compiled where numba is present (:func:`handmimic.hand.fastik.thumb_costs`:
    the same costs to ~1e-10; ``fastik.use(False)`` gives the NumPy path)."""
    from handmimic.hand import fastik

    if fastik.enabled():
        return fastik.thumb_costs(loc, model, pose, views, occ_s, Q, q_prev, r_tip, _SAMPLES, _SIGMA, _CAP, _PRIOR)
    return _costs_fast(loc, model, pose, views, occ_s, Q, q_prev, r_tip)


def _local_grid(model, axes):
    """:func:`_thumb_local_grid`, compiled where numba is present (:func:`handmimic.hand.fastik.thumb_local_grid`)."""
    from handmimic.hand import fastik

    if fastik.enabled():
        fp = model.params.fingers["thumb"]
        return fastik.thumb_local_grid(axes, fp.lengths, fp.twist_deg)
    return _thumb_local_grid(model, axes)


def refine(model, pose, joints: dict, rays: dict, cams: dict, q_prev=None):
    """The thumb's joints when its tracked point lies on a folded finger in a view (see the module
    docstring).

    model : the calibrated :class:`~handmimic.hand.model.HandModel`; pose : the palm's
    :class:`~handmimic.hand.model.HandPose` this frame (left camera frame); joints : this frame's
    solved joints (deg; the long fingers are the occluders); rays : view -> (origin (3,), direction
    (3,)) of the thumb's tracked points, left camera frame mm; cams : view -> camera centre (3,);
    q_prev : the previous frame's thumb joints (4 deg, TM-FE, MCP-AA, MCP-FE, IP-FE) or None.

    Returns None where no view's point lies on a folded finger (the solution stands), else
    (thumb joints {name: deg}, tip (3,) mm, the views taken as covered).
    """
    occ = occluders(model, pose, joints)
    if not occ or not rays:
        return None  # without the ring folded the index / middle (_OCC_BOTH) do not count either
    r_tip = float(model.params.fingers["thumb"].radii[2])
    views, covered = [], []
    for v, (o, d) in rays.items():
        o, d = np.asarray(o, float), np.asarray(d, float)
        d = d / np.linalg.norm(d)
        c = _on_occluder(o, d, occ, r_tip)
        views.append((np.asarray(cams[v], float), o, d, c))
        if c:
            covered.append(v)
    more = occluders(model, pose, joints, fingers=_OCC_BOTH) if not covered and _OCC_BOTH and len(rays) == 2 else []
    if more:
        # the index / middle (_OCC_BOTH): only with the ring folded too (the fingers folded over the
        # thumb, a fist) and where both views' points lie on a folded finger
        allo = occ + more
        if all(_on_occluder(o, d, allo, r_tip) for _c, o, d, _x in views):
            occ = allo
            views = [(cm, o, d, True) for cm, o, d, _x in views]
            covered = list(rays)
    if not covered:
        return None
    # (the fast path: the same costs as _costs, to ~1e-10, see _costs_fast)
    occ_s = _occ_samples(occ)
    q, tip = _posterior(model, lambda loc, Q: _score(loc, model, pose, views, occ_s, Q, q_prev, r_tip))
    return {n: float(v) for n, v in zip(_THUMB, q)}, tip, covered


def _posterior(model, score):
    """The posterior mean (weights exp(-cost / 2)) of the thumb's joints over a coarse grid of the
    eq. 6 box, then over a finer grid around that mean: (joints (4,) deg, tip (3,) mm).
    ``score(loc, Q)``: (cost (N,), tips (N, 3)) of the postures Q (N, 4 deg), ``loc`` their
    :func:`_thumb_local` chains."""
    lo = np.array([LIMITS[n][0] for n in _THUMB])
    hi = np.array([LIMITS[n][1] for n in _THUMB])
    Q, loc = _coarse_local(model, lo, hi)
    cost, _ = score(loc, Q)
    qm = _post_mean(Q, cost)
    # np.clip(_grid(qm - _FINE_HALF, qm + _FINE_HALF, _FINE), lo, hi) repeats postures at the box's
    # faces: each scored once, weighed by its count (the clipped grid is the product of the clipped axes)
    axes, counts = _clipped_axes(qm - _FINE_HALF, qm + _FINE_HALF, _FINE, lo, hi)
    Qu = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 4)
    cnt = np.stack(np.meshgrid(*counts, indexing="ij"), -1).reshape(-1, 4).prod(1)
    cost, tips = score(_local_grid(model, axes), Qu)
    w = np.exp(-0.5 * (cost - cost.min())) * cnt
    w = w / w.sum()
    return w @ Qu, w @ tips


def posterior_tip(model, pose, tip_cost):
    """:func:`_posterior` of a cost of the thumb's tip in the camera frame: ``tip_cost(tips (3, N) mm,
    Q (N, 4 deg))`` -> cost (N,), the tips those of ``pose`` (the palm's
    :class:`~handmimic.hand.model.HandPose`). Returns (thumb joints {name: deg}, tip (3,) mm).
    The one place the posterior steps (:func:`refine_under`, thumb_fold, thumb_depth) turn grid
    chains into camera-frame tips."""
    o, A = model.root_frame("thumb")
    Rm, t0 = pose.R @ A, pose.R @ o + pose.t

    def score(loc, Q):
        tips = Rm @ np.ascontiguousarray(loc[:, 3].T) + t0[:, None]  # (3, N)
        return tip_cost(tips, Q), tips.T

    q, tip = _posterior(model, score)
    return {n: float(v) for n, v in zip(_THUMB, q)}, tip


def _grid(lo, hi, step) -> np.ndarray:
    """The postures (N, 4 deg) of a grid over the box lo..hi (4,) with about ``step`` deg steps."""
    axes = [np.linspace(a, b, max(2, int(round((b - a) / step)) + 1)) for a, b in zip(lo, hi)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 4)


def _thumb_local_grid(model, axes) -> np.ndarray:
    """:func:`_thumb_local` of the product grid of ``axes`` (4 arrays of deg: TM-FE, MCP-AA, MCP-FE,
    IP-FE; the postures in ``np.meshgrid(*axes, indexing="ij")`` order), the sines and cosines
    taken per axis value (TM, AA, MCP) or per (MCP, IP) pair instead of per posture: (N, 4, 3) mm."""
    L = model.params.fingers["thumb"].lengths
    tw = math.radians(model.params.fingers["thumb"].twist_deg)
    cw, sw = math.cos(tw), math.sin(tw)
    tm, a, f1, ip = (np.radians(np.asarray(x, float)) for x in axes)
    ct, st = np.cos(tm)[:, None, None, None], np.sin(tm)[:, None, None, None]
    ca, sa = np.cos(a)[None, :, None, None], np.sin(a)[None, :, None, None]
    f2 = f1[:, None] + ip[None]
    c1, s1 = np.cos(f1)[None, None, :, None], np.sin(f1)[None, None, :, None]
    c2, s2 = np.cos(f2)[None, None], np.sin(f2)[None, None]
    z = 0.0 * ct
    m = (ct, z, st)
    c = (cw * -st, sw + z, cw * ct)
    side = (c[1] * m[2] - c[2] * m[1], c[2] * m[0] - c[0] * m[2], c[0] * m[1] - c[1] * m[0])
    xl = [ca * m[i] + sa * side[i] for i in range(3)]
    shape = (len(tm), len(a), len(f1), len(ip))
    out = np.zeros(shape + (4, 3))
    for i in range(3):
        p1 = L[0] * m[i]
        p2 = p1 + L[1] * (c1 * xl[i] + s1 * c[i])
        p3 = p2 + L[2] * (c2 * xl[i] + s2 * c[i])
        out[..., 1, i] = p1
        out[..., 2, i] = p2
        out[..., 3, i] = p3
    return out.reshape(-1, 4, 3)


def _clipped_axes(a, b, step, lo, hi):
    """The distinct values of each axis of ``np.clip(_grid(a, b, step), lo, hi)`` and their counts."""
    axes, counts = [], []
    for x, y, l, h in zip(a, b, lo, hi):
        # the clipped linspace is sorted: its distinct values and counts are its runs (as np.unique)
        v = np.clip(np.linspace(x, y, max(2, int(round((y - x) / step)) + 1)), l, h).tolist()
        u, c = [v[0]], [1]
        for t in v[1:]:
            if t == u[-1]:
                c[-1] += 1
            else:
                u.append(t)
                c.append(1)
        axes.append(np.array(u))
        counts.append(np.array(c))
    return axes, counts


def _clipped_grid(a, b, step, lo, hi) -> tuple[np.ndarray, np.ndarray]:
    """The distinct postures (K, 4 deg) of ``np.clip(_grid(a, b, step), lo, hi)`` and how many
    times each occurs there (K,)."""
    axes, counts = _clipped_axes(a, b, step, lo, hi)
    Q = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 4)
    C = np.stack(np.meshgrid(*counts, indexing="ij"), -1).reshape(-1, 4).prod(1)
    return Q, C


def _weights(cost) -> np.ndarray:
    w = np.exp(-0.5 * (cost - cost.min()))
    return w / w.sum()


def _post_mean(Q, cost) -> np.ndarray:
    return _weights(cost) @ Q


def under_gate(q_prev, flex_deg) -> bool:
    """``PipelineConfig.thumb_hidden_under``'s thumb condition: the previous frame's thumb (``q_prev``,
    4 deg: TM-FE, MCP-AA, MCP-FE, IP-FE) flexed, its TM-FE + MCP-FE above ``flex_deg`` (deg)."""
    return q_prev is not None and float(q_prev[0]) + float(q_prev[2]) > flex_deg


def refine_under(model, pose, joints: dict, cams: dict, q_prev=None):
    """The thumb's joints taken as hidden under the folded ring without its tracked points
    (``PipelineConfig.thumb_hidden_under``; session 11): the posterior mean over the eq. 6 box
    (the same two grids as :func:`refine`) of the cost of :func:`refine` with no ray terms, i.e. the
    tip's uncovered margin from every camera in ``cams`` (view -> centre (3,), both views) and the
    pull toward ``q_prev``.

    Why without the rays: with the ring folded over the crossing thumb, the thumb's tip is out of
    sight and both trackers' thumb points end 25-65 px off on whatever lies nearby (the little
    finger, the index's base, the folded index's tip: CH s54 s56, TMR s43 s52, TIR s42 s51 on
    seeds 40-59); an oracle with the renderer's 2-D thumb passes every one (thumb 3-6 mm), so the
    downstream is sound and the points are the fault, while a tip hidden from both cameras under
    the solved ring is itself a narrow region (the posterior mean 3-12 mm from the truth there).

    Returns None where the ring is not folded (:func:`occluders`), else (thumb joints {name: deg},
    tip (3,) mm, the views, all taken as covered).
    """
    occ = occluders(model, pose, joints)
    if not occ or not cams:
        return None
    r_tip = float(model.params.fingers["thumb"].radii[2])
    occ_s = _occ_samples(occ)
    cams = [np.asarray(c, float) for c in cams.values()]

    def tip_cost(tips, Q):
        cost = np.zeros(len(Q))
        for cam in cams:
            cost += _uncovered_cost(tips, cam, occ_s, r_tip)
        if q_prev is not None:
            cost += _prior_cost(Q, q_prev)
        return cost

    q, tip = posterior_tip(model, pose, tip_cost)
    return q, tip, ["left", "right"]


def apply(pipe, human: dict, points: dict, right_points: dict | None) -> bool:
    """:func:`refine` as a step of :class:`~handmimic.pipeline.Pipeline` (``thumb_hidden``), in
    place: where it gives an answer, ``human``'s thumb joints become its joints, the thumb's
    ``xyz`` its model tip (``"source": "hidden"``), and the IK's thumb state (the next frame's
    start and prior) those joints. ``points``: the frame's record points (left / right px);
    ``right_points``: the right tracker's own points (a thumb the matcher gave no right point).
    Returns whether it replaced the thumb."""
    from handmimic.hand.model import HandPose

    solver = pipe.solver
    q_prev = getattr(pipe, "_thumb_hidden_prev", None)
    if solver is None or pipe.calibration is None:
        return False
    uv = {}
    th = points.get("thumb") or {}
    if th.get("left") is not None:
        uv["left"] = th["left"]
    rp = th.get("right") or ((right_points or {}).get("thumb"))
    if rp is not None:
        uv["right"] = rp
    out = None
    under = getattr(pipe.config, "thumb_hidden_under", None)
    if under is not None and under_gate(q_prev, under):
        # PipelineConfig.thumb_hidden_under: the ring folded over a flexed thumb, solved without its points
        pose = HandPose(solver._palm_R, np.asarray(solver._wrist, float))
        out = refine_under(solver.model, pose, human, {v: pipe.rig.camera_center(v) for v in ("left", "right")},
                           q_prev)
    if out is None and uv:
        rays = pipe._rays({"thumb": uv})["thumb"]
        cams = {v: pipe.rig.camera_center(v) for v in rays}
        pose = HandPose(solver._palm_R, np.asarray(solver._wrist, float))
        out = refine(solver.model, pose, human, rays, cams, q_prev)
    if out is None:
        pipe._thumb_hidden_prev = [float(human[n]) for n in _THUMB]
        return False
    q, tip, cov = out
    place(pipe, human, th, q, tip, "hidden")
    return True


def place(pipe, human: dict, th: dict, q: dict, tip, source: str) -> None:
    """The thumb's joints ``q`` (deg) and tip from the hand model into the frame: ``human``, the
    point ``th`` (``xyz``, ``source``, no ``ray_view``), the IK's thumb state (held, no velocity)
    and the previous thumb the next frame's gates read; for ``apply`` and thumb_fold.apply."""
    human.update(q)
    th["xyz"] = [float(v) for v in tip]
    th["source"] = source
    th.pop("ray_view", None)
    pipe.solver._prev["thumb"] = [math.radians(q[n]) for n in _THUMB]
    pipe.solver._vel_thumb = [0.0, 0.0, 0.0, 0.0]
    pipe._thumb_hidden_prev = [q[n] for n in _THUMB]
