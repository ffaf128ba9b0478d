"""The palm's pose per frame, from the fingers that are still open.

§4.1 assumes the hand's orientation does not change after calibration, so the
finger-root frames of eq. 8 are fixed. A real hand drifts and rolls a little,
and a few degrees of roll move a finger root ~90 mm from the wrist by several
mm, which the planar IK reads as flexion (an open finger solved with PIP 15 deg).
While at least two fingers are open (their tip where the calibrated open hand
puts it, or as far from the wrist as in the initial pose), their tips fix the
palm's pose: the rigid motion that best maps the calibrated open-hand tips
(and, with a low weight, the wrist point) onto the observed ones (weighted
Kabsch, SVD). With fewer open fingers the last orientation is kept.

The translation (``translation="fit"``, the default): the tracked wrist point
is placed from the palm's silhouette (vision/tracker.py), and fingers folding
over the palm used to move it by up to ~20 mm (measured on the synthetic
movements this morning: IMR seed 0 moved its wrist point +20 mm while the truth
stayed within 3 mm), which the IK reads as 30-50 deg of MCP flexion. So while
fingers are open the palm's origin comes from the fit (the wrist point's offset
from it is remembered); with fewer than two open fingers the origin follows the
wrist point plus that offset, beyond a dead band of ``follow_mm``. With the
earlier wrist point a 25 mm band (a hold) was best; since the tracker's palm
matching (vision, 90e1a18) the wrist point no longer drifts that way and 0-8 mm
all do the same (51 synthetic sequences, seeds 0-2: 28-29 of 51 with a joint
> 15 deg on the last frame vs 30 for 25 mm or the wrist mode), so 4 mm: it only
absorbs jitter. A larger band protects against a wrist point that moves with
the fingers. ``translation="wrist"`` is the earlier behaviour (the origin is the
tracked wrist point in every frame, the rotation from the open fingers), and
``PipelineConfig.palm_tracking = False`` gives the paper's fixed orientation.

Fingers that close together (ik2, on e58416e): near the open posture a closing
tip still passes the open tests (within 8 mm of its last place), and I, M and R
closing together look like a palm pitch to the fit, which then follows them: on
exact synthetic points with a still palm, I+M+R closing over 30 frames turn the
fitted palm by 24 deg (17 with ``strict``). On the synthetic movements the last
frame's palm was 18-26 deg off in IMR seeds 2, 5, 6, 9, 12, 13, 14 and TIM 8, 12
(median 3.7 deg over the 37 of 20 seeds x 17 movements that fail on joints only).
``max_residual_mm`` (``PipelineConfig.palm_max_residual_mm``; None: off) bounds
the rigid fit's miss of every point it uses and of the wrist point, leaving out
fingers (the one whose absence fits the rest best) until it holds: 24 -> 8 deg
on the exact points with 3 mm. Measured, off by default (see pipeline.py).
"""

from __future__ import annotations

import numpy as np

from handmimic.hand.model import HandPose, zero_joints

_OPEN = ("index", "middle", "ring")


class PalmTracker:
    """Per-frame palm pose (palm -> left camera, mm) for :meth:`HandSolver.solve`'s ``palm``.

    open_tol : a finger counts as open when its wrist-to-tip distance is within
        this fraction of the calibrated one (or, for ``translation="fit"``, its
        tip is within max(3 open_tol x that distance, ``near_mm``) of where the
        last pose puts the open tip; with ``strict`` both must hold).
    max_turn_deg : a rotation from the calibrated orientation larger than this is
        not believed (a wrong point) and the last estimate is kept.
    translation : "fit" (origin from the open tips; held, with a dead band, while
        fewer than two are open) or "wrist" (the tracked wrist point every frame).
    follow_mm : the dead band of "fit", mm (see the module docstring).
    wrist_weight : the wrist point's weight in the fit (the tips weigh 1).
    use_thumb : the thumb tip counts as an open finger when it is at its rest place ("fit" only).
    max_residual_mm : the fit's largest miss of a used tip or the wrist point, mm
        (None: off; see the module docstring).
    near_mm, strict : see ``open_tol`` ("fit" only). Measured on the 51 synthetic
        sequences of seeds 0-2 (last frame, fingers >15 deg off): either test 21 of
        103 with a 3-D tip, strict 21, no thumb 22; "wrist" mode 33 (the earlier
        wrist point; 25 mm dead band).
    """

    def __init__(self, calibration, open_tol: float = 0.03, max_turn_deg: float = 25.0,
                 translation: str = "fit", follow_mm: float = 4.0, wrist_weight: float = 0.2,
                 use_thumb: bool = True, near_mm: float = 8.0, strict: bool = False,
                 max_residual_mm: float | None = None):
        if translation not in ("fit", "wrist"):
            raise ValueError(f"palm translation must be 'fit' or 'wrist', not {translation!r}")
        self.calibration = calibration
        self.open_tol = float(open_tol)
        self.max_turn = np.radians(max_turn_deg)
        self.translation = translation
        self.follow_mm = float(follow_mm)
        self.wrist_weight = float(wrist_weight)
        self.near_mm = float(near_mm)
        self.strict = bool(strict)
        self.max_residual_mm = None if max_residual_mm is None else float(max_residual_mm)
        self._fingers = (("thumb",) if use_thumb and translation == "fit" else ()) + _OPEN
        pts = calibration.model.points(zero_joints())  # palm frame, wrist at the origin
        self._P = {f: np.asarray(pts[f], float) for f in self._fingers}
        self._v = {f: calibration.palm_R @ self._P[f] for f in self._fingers}
        self.R = np.asarray(calibration.palm_R, float)
        self.t = np.asarray(calibration.wrist, float)
        self._delta = np.zeros(3)  # fitted origin - wrist point, at the last fit

    def update(self, xyz: dict) -> HandPose | None:
        """This frame's palm pose; None without a wrist point ("wrist" mode). xyz: name -> (3,) mm or None."""
        if self.translation == "wrist":
            return self._update_wrist(xyz)
        w = xyz.get("wrist")
        w = None if w is None else np.asarray(w, float)
        src, dst = [], []
        for f in self._fingers:
            p = xyz.get(f)
            if p is None:
                continue
            p = np.asarray(p, float)
            L = float(np.linalg.norm(self._P[f]))
            # open: as far from the wrist point as in the initial pose, and near where the last
            # pose puts the open tip (either test alone lets a closing finger pull the pose along)
            near = np.linalg.norm(p - (self.R @ self._P[f] + self.t)) <= max(3 * self.open_tol * L, self.near_mm)
            far = w is not None and abs(np.linalg.norm(p - w) - L) <= self.open_tol * L
            ok = (near and far) if self.strict else (near or far)
            if ok:
                src.append(self._P[f])
                dst.append(p)
        if len(src) >= 2:
            R, ma, mb = self._fit(src, dst, w)
            while self.max_residual_mm is not None and len(src) >= 2:
                # the rigid fit must put every used point (the wrist point too) where it is seen:
                # fingers closing together look like a palm turn, but the wrist point and the other
                # tips then miss; leave out the finger whose absence fits the rest best, and again
                if self._worst(R, ma, mb, src, dst, w) <= self.max_residual_mm:
                    break
                if len(src) == 2:
                    R = None
                    break
                best = None
                for k in range(len(src)):
                    s2, d2 = src[:k] + src[k + 1:], dst[:k] + dst[k + 1:]
                    fit = self._fit(s2, d2, w)
                    e = self._worst(*fit, s2, d2, w)
                    if best is None or e < best[0]:
                        best = (e, k, fit)
                _, k, (R, ma, mb) = best
                del src[k], dst[k]
            if R is None:
                src = []
        if len(src) >= 2:
            pose = self._accept(R, ma, mb, w)
            if pose is not None:
                return pose
        return self._hold(w)

    def _turn_ok(self, dR) -> bool:
        """Whether the rotation ``dR`` (3, 3) turns by at most ``max_turn_deg``."""
        return bool(np.arccos(np.clip((np.trace(dR) - 1) / 2, -1, 1)) <= self.max_turn)

    def _accept(self, R, ma, mb, w) -> HandPose | None:
        """The fitted pose (rotation ``R``, ``ma`` -> ``mb``), unless it turns more than
        ``max_turn_deg`` from the calibrated orientation (a wrong point): None then."""
        if not self._turn_ok(R @ self.calibration.palm_R.T):
            return None
        self.R, self.t = R, mb - R @ ma
        if w is not None:
            self._delta = self.t - w
        return HandPose(self.R, self.t)

    def _hold(self, w) -> HandPose:
        """The last pose; its origin follows the wrist point ``w`` only beyond the dead band (a real move)."""
        if w is not None:
            e = w + self._delta - self.t
            n = float(np.linalg.norm(e))
            if n > self.follow_mm:
                self.t = self.t + e * (1.0 - self.follow_mm / n)
        return HandPose(self.R, self.t)

    @staticmethod
    def _worst(R, ma, mb, src, dst, w):
        """The largest distance of a used point (and the wrist point) from where the fit puts it, mm."""
        e = [float(np.linalg.norm(R @ (np.asarray(a) - ma) + mb - b)) for a, b in zip(src, dst)]
        if w is not None:
            e.append(float(np.linalg.norm(mb - R @ ma - w)))
        return max(e)

    def _fit(self, src, dst, w):
        """Weighted Kabsch of the palm-frame open tips (and the wrist point, weight ``wrist_weight``) onto the seen ones."""
        src, dst, wt = list(src), list(dst), [1.0] * len(src)
        if w is not None:
            src.append(np.zeros(3))
            dst.append(w)
            wt.append(self.wrist_weight)
        A, B, W = np.asarray(src), np.asarray(dst), np.asarray(wt)[:, None]
        ma, mb = (W * A).sum(0) / W.sum(), (W * B).sum(0) / W.sum()
        U, _, Vt = np.linalg.svd(((B - mb) * W).T @ (A - ma))
        R = U @ np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))]) @ Vt
        return R, ma, mb

    def _update_wrist(self, xyz: dict) -> HandPose | None:
        """Rotation from the open fingers' wrist-to-tip directions, origin at the wrist point."""
        w = xyz.get("wrist")
        if w is None:
            return None
        w = np.asarray(w, float)
        src, dst = [], []
        for f in _OPEN:
            p = xyz.get(f)
            if p is None:
                continue
            u = np.asarray(p, float) - w
            v = self._v[f]
            if abs(np.linalg.norm(u) - np.linalg.norm(v)) <= self.open_tol * np.linalg.norm(v):
                src.append(v)
                dst.append(u)
        if len(src) >= 2:
            A, B = np.asarray(src), np.asarray(dst)
            U, _, Vt = np.linalg.svd(B.T @ A)
            D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))])
            dR = U @ D @ Vt  # maps the calibrated open vectors onto the observed ones
            if self._turn_ok(dR):
                self.R = dR @ self.calibration.palm_R
        return HandPose(self.R, w)


class MapPalm(PalmTracker):
    """The palm's pose as a MAP estimate: a rigid fit regularised toward the calibrated orientation,
    with fingers entering it by how well an open finger explains them (``palm_method: map``).

    Why (session 5, issue 4/6): :class:`PalmTracker` decides "open" against the last pose, so
    fingers that close together (I+M+R) pass its tests frame after frame and the fit follows them:
    on the 17-movement benchmark (seeds 0-2) its last-frame palm was 23-25 deg off the truth in IMR
    seeds 0-2 and 18-27 in TMR 1-2 / TIM 2. Here the palm is judged against the *prior*, which does
    not move with the fingers:

    * Gate. A long finger flexes only toward the palm's front (MCP-FE >= 0, eq. 6): its tip moves
      along the palm normal ``n`` (palm +z), 13.5 mm per 10 deg of MCP flexion, while its distance
      from the wrist changes by < 1 mm (which is why the wrist-distance test cannot see a closing
      finger). So each tip's *flexion offset* ``d = n . ((p - w) - R_ref P_open)`` (the seen tip
      relative to the wrist point ``w``, against the calibrated open finger in the calibrated
      orientation ``R_ref``: both translation-free) measures how far the finger has closed; a palm
      pitch moves it too (~3 mm/deg at the tips), so drift of a few deg passes. A tip enters the fit
      with weight 1 while ``d <= gate_mm``, 0 beyond ``2 gate_mm`` (linear between); a tip behind
      the open plane no flexion explains (a palm pitched back: 6 deg moves the tips ~19 mm), so it
      counts as open down to ``-2.5 gate_mm`` and not below ``-3.5 gate_mm`` (a wrong 3-D point:
      vary-look, noise 8, IR seed 1 and TIM seed 1 turned the palm 53-67 deg for a few frames
      without this bound and ``max_turn_deg``, which MapPalm keeps from PalmTracker). The thumb
      (which closes across the palm) uses its distance from its open place instead. Tips the
      trackers flag as folded in either view are left out.
    * Fit. Weighted Kabsch of the gated tips and the wrist point (weight ``wrist_weight``) with a
      prior ``prior_mm2 * tr(R^T R_ref)`` added to the cross-covariance: a rotation ``a`` from
      ``R_ref`` costs ``2 prior_mm2 a^2`` (a in rad) in the fit's squared mm: with the default
      2000 mm^2 a 4 deg turn costs what a 4.4 mm miss of one tip does.
    * Without a gated tip the orientation is held and the origin follows the wrist point
      (with ``follow_mm`` of dead band), as in :class:`PalmTracker`.

    Limitation: a real pitch of the palm toward its front of more than ~``gate_mm / 3`` deg, kept
    for good, is not followed (every finger then looks closed): the orientation holds there.

    The fist (session 6, CH 5 % and TIMR 20 % over 20 seeds): in CH every finger closes, and the
    orientation held is the last fit's. Measured with the renderer's palm pose (last frame, CH seeds
    0-19): MapPalm's palm is 7.1 deg off on average while the true drift is 5.8 deg (holding the
    calibrated orientation would do better), because the last fits before the hold have *one* tip:
    the thumb closing across the palm with a gate weight of 0.4-0.6 (CH seed 0: a 5 deg yaw at
    frame 24, held to the end, 9.4 deg off), or a long finger's wrong 3-D point behind the open
    plane (CH seed 18: the middle alone, 44 mm of origin jump, held as a 33 mm offset). A single
    tip and the wrist point fix the rotation only through that one tip, so:

    * ``single="full"``: a lone tip enters the fit only with full weight (within ``gate_mm`` of its
      open place); on its way out of the gate the pose is held instead.
    * ``reach_mm``: a long finger's weight is also scaled by its tip's distance from the wrist point
      against the calibrated open finger's (1 within ``reach_mm``, 0 beyond twice that): an open
      finger keeps that distance whatever the palm does (a palm turn does not change it; 30 deg of
      MCP flexion shortens it ~6 mm), so a tip much nearer or farther is closed or a wrong point.
    * The pipeline's defaults are ``single="full"`` and ``reach_mm=8`` (``PipelineConfig.palm_single``,
      ``palm_reach_mm``; this class's own defaults keep session 5's behaviour): CH 1 -> 3 of 20,
      TIMR, IMR, TMR unchanged (4, 13, 7 of 20), held-out and off-default the same success with
      smaller joint errors (numbers in pipeline.py).
    * ``hold="prior"`` (no tip in the fit: the calibrated orientation, the MAP estimate without data,
      instead of the last fit's): the fist's palm is nearer the truth (CH 7.0 -> 5.8 deg, TIMR 7.3 ->
      5.6) but CH 3 -> 2 of 20 and TMR's palm 4.2 -> 4.7 deg: off.
    * ``single="rotation"`` (the lone tip's rotation, the origin held) and ``min_tips=2`` (never a
      one-tip fit) were tried and are not the default (numbers in pipeline.py;
      ``single="rotation"``: CH 1 of 20; ``min_tips=2`` loses IMR 13 -> 8 and TMR 7 -> 4 of 20:
      there the thumb or the index alone stays open and rightly carries the drift).

    With the true palm pose swapped in, CH passes 4 of 20 and TIMR 6 of 20 (median largest joint
    error CH 21.9 -> 16.5 deg): the rest of the fist's failures are the folded fingers' own points
    and the thumb, not the palm.
    """

    uses_folded = True  # the pipeline passes the trackers' fold flags to update()

    def __init__(self, calibration, gate_mm: float = 10.0, prior_mm2: float = 500.0,
                 prior_to: str = "calibrated", min_tips: int = 1, single: str = "fit",
                 reach_mm: float | None = None, hold: str = "last", **kw):
        kw.setdefault("translation", "fit")
        super().__init__(calibration, **kw)
        if gate_mm <= 0 or prior_mm2 < 0:
            raise ValueError("MapPalm needs gate_mm > 0 and prior_mm2 >= 0")
        self.gate_mm = float(gate_mm)
        self.prior_mm2 = float(prior_mm2)
        if prior_to not in ("calibrated", "last"):
            raise ValueError(f"MapPalm prior_to must be 'calibrated' or 'last', not {prior_to!r}")
        self.prior_to = prior_to
        if int(min_tips) < 1:
            raise ValueError("MapPalm needs min_tips >= 1")
        self.min_tips = int(min_tips)
        if single not in ("fit", "rotation", "full"):
            raise ValueError(f"MapPalm single must be 'fit', 'rotation' or 'full', not {single!r}")
        self.single = single
        if reach_mm is not None and not reach_mm > 0:
            raise ValueError("MapPalm needs reach_mm > 0 or None")
        self.reach_mm = None if reach_mm is None else float(reach_mm)
        if hold not in ("last", "prior"):
            raise ValueError(f"MapPalm hold must be 'last' or 'prior', not {hold!r}")
        self.hold = hold
        self.weights: dict[str, float] = {}  # the last frame's gate weights (for diagnostics/tests)

    def _gate(self, f: str, p: np.ndarray, w: np.ndarray | None, pose=None) -> float:
        """The weight (0..1) of tip ``p`` of finger ``f`` in the fit (see the class docstring)."""
        R0 = self.calibration.palm_R
        if f == "thumb" or w is None:
            # distance from where a pose puts the open tip: the long fingers' fit of this frame
            # when there is one (a turned hand moves the thumb tip 15 mm per 10 deg), else the
            # prior orientation at the held origin
            R, t = pose if pose is not None else (R0, self.t if w is None else w + self._delta)
            d = float(np.linalg.norm(p - (R @ self._P[f] + t)))
        else:
            d = float(R0[:, 2] @ (p - w) - R0[:, 2] @ (R0 @ self._P[f]))
            if d < 0:
                # behind the open plane: a palm pitched back (6 deg: -19 mm), or far behind it a wrong point
                d = -d - 1.5 * self.gate_mm
            if self.reach_mm is not None:
                # an open finger's tip is as far from the wrist point as in the calibrated open hand,
                # whatever the palm's orientation: a tip nearer or farther is a closed finger or a wrong point
                r = abs(float(np.linalg.norm(p - w)) - float(np.linalg.norm(self._P[f])))
                return float(np.clip(2.0 - d / self.gate_mm, 0.0, 1.0) * np.clip(2.0 - r / self.reach_mm, 0.0, 1.0))
        return float(np.clip(2.0 - d / self.gate_mm, 0.0, 1.0))

    def update(self, xyz: dict, folded=None) -> HandPose:
        """This frame's palm pose. xyz: name -> (3,) mm or None; folded: fingers flagged folded in a view."""
        folded = set(folded or ())
        w = xyz.get("wrist")
        w = None if w is None else np.asarray(w, float)
        src, dst, wt = [], [], []
        self.weights = {}
        seen = {f: np.asarray(xyz[f], float) for f in self._fingers
                if xyz.get(f) is not None and f not in folded}
        for f, p in seen.items():
            if f == "thumb":
                continue
            g = self._gate(f, p, w)
            self.weights[f] = g
            if g > 0:
                src.append(self._P[f])
                dst.append(p)
                wt.append(g)
        if "thumb" in seen:
            pose = None
            if src:
                R, ma, mb = self._fit_prior(src, dst, wt, w)
                pose = (R, mb - R @ ma)
            g = self._gate("thumb", seen["thumb"], w, pose)
            self.weights["thumb"] = g
            if g > 0:
                src.append(self._P["thumb"])
                dst.append(seen["thumb"])
                wt.append(g)
        if len(src) == 1 and self.single == "full" and wt[0] < 1.0:
            src = []  # a lone tip on its way out of the gate (a closing thumb) turns the palm with it: hold
        if src and len(src) >= self.min_tips:
            R, ma, mb = self._fit_prior(src, dst, wt, w)
            if len(src) == 1 and self.single == "rotation" and w is not None:
                return self._accept_rotation(R, w)
            pose = self._accept(R, ma, mb, w)
            if pose is not None:
                return pose
            # a turn beyond max_turn_deg is not believed (a wrong point): hold
        if self.hold == "prior" and not src:
            # no tip in the fit: the MAP estimate is the prior's orientation (the origin as held)
            self.R = np.asarray(self.calibration.palm_R, float)
        return self._hold(w)

    def _accept_rotation(self, R, w) -> HandPose:
        """One tip's fit: its rotation (unless beyond ``max_turn_deg``), the origin held as in :meth:`_hold`."""
        if self._turn_ok(R @ self.calibration.palm_R.T):
            self.R = R
        return self._hold(w)

    def _fit_prior(self, src, dst, wt, w):
        """Weighted Kabsch with the rotation prior toward the calibrated orientation (see the class)."""
        src, dst, wt = list(src), list(dst), list(wt)
        if w is not None:
            src.append(np.zeros(3))
            dst.append(w)
            wt.append(self.wrist_weight)
        A, B, W = np.asarray(src), np.asarray(dst), np.asarray(wt, float)[:, None]
        ma, mb = (W * A).sum(0) / W.sum(), (W * B).sum(0) / W.sum()
        R_prior = self.calibration.palm_R if self.prior_to == "calibrated" else self.R
        H = ((B - mb) * W).T @ (A - ma) + self.prior_mm2 * R_prior
        U, _, Vt = np.linalg.svd(H)
        R = U @ np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))]) @ Vt
        return R, ma, mb
