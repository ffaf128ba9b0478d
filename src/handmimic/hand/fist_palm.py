"""The palm's roll in the fist, from the folded tips' image positions (``PipelineConfig.palm_fist_roll``,
off by default).

Why (session 7, issue 6): once the long fingers are folded no tip enters MapPalm's fit
(:class:`~handmimic.hand.palm.MapPalm`: folded tips are left out, a closed tip is gated out) and
the palm's orientation is held at the last fit's. A hand that turns while it closes (the renderer's
drift: up to +-6 deg per axis, during the closing) keeps that turn unseen. Measured (CH + TIMR,
seeds 0-19, last frame, diagnostic script that swaps in the renderer's values): with the trackers'
2-D replaced by the truth, 21 of 40 pass with MapPalm's palm (CH 11, TIMR 10), 38 with the true palm
pose, 36 with the true rotation and MapPalm's origin, 29 with only the true turn about the camera's
z axis (the in-plane roll); with the trackers' own 2-D, 7 of 40 (CH 3, TIMR 4) and 13 with the true
rotation (CH 4, TIMR 9). So the palm is the fist's largest 3-D/IK cost once the 2-D is right.

What: while MapPalm holds (no tip in its fit) and at least ``palm_fist_min`` of index, middle, ring
are flagged folded with a 2-D point, the previous frame's solved flexions (MCP-AA taken as 0) are
placed in the held palm, projected into each view with a 2-D point, and the in-plane angle about
the wrist's image point between each model tip and its tracked point is taken (Procrustes over the
(finger, view) pairs, pairs more than ``outlier_deg`` from the median left out: a neighbour's cap
picked in one view). The palm turns by that angle (at most ``palm_fist_roll`` deg a frame) about the
left camera's ray through the wrist point, and MapPalm holds the turned orientation. Beyond the
paper (its §4.1 palm comes from the open hand only).

Why it is off: the IK absorbs the turn. Each folded finger has 3 joints for its tip's 3 numbers, so
under a palm 5 deg off (CH s0, truth 2-D) the solved fingers already put their tips within 0.1-0.3
deg (in-plane) of the tracked points, and with the trackers' 2-D the per-finger angles disagree by
3-13 deg (one-view picks). ``palm_fist_roll: 1.0``, CH + TIMR seeds 0-19: trackers' 2-D 7 -> 9 of 40
(won CH s3, s18, TIMR s0; lost CH s2), truth 2-D 21 -> 23; not shown on held-out seeds. Tried and
dropped: turning the held palm (camera y and z, coordinate descent, prior toward the calibrated
orientation) to minimise the folded fingers' two-ray fold cost (:meth:`HandSolver._solve_fold_stereo`'s
cost): 7 -> 7 of 40 (CH 2, TIMR 5), truth 2-D 21 -> 23; a constructed fist exactly at the fold
prior's posture with the palm turned 4 deg about y was not turned back at all (the fingers absorb
it for < 1 mm^2 of cost), and all three axes drifted 17 deg in pitch (CH s0).
"""

from __future__ import annotations

import math

import numpy as np

from handmimic.hand.model import HandPose

_LONG = ("index", "middle", "ring")


def _axis_angle(a, phi):
    """Rotation matrix about unit axis ``a`` by ``phi`` rad (Rodrigues)."""
    a = np.asarray(a, float)
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(phi) * K + (1.0 - math.cos(phi)) * (K @ K)


def palm_held(palm) -> bool:
    """True when MapPalm's last update fitted no tip (all gate weights 0, or one lone tip below 1)."""
    ws = [w for w in (getattr(palm, "weights", None) or {}).values() if w > 0]
    return not ws or (len(ws) == 1 and ws[0] < 1.0 and getattr(palm, "single", "fit") == "full")


def roll_angle(solver, pose: HandPose, uv: dict, rig, fingers, outlier_deg: float = 4.0):
    """The in-plane turn (rad, about +z of the camera: image x toward image y) that brings the
    solver's previous-frame model tips of ``fingers`` (placed with palm ``pose``) onto their tracked
    2-D points ``uv`` (finger -> {view: (u, v) px}); None without two usable pairs.

    Each pair's angle is measured about the wrist's image point (``pose.t`` projected) in its own
    view; pairs within 15 px of the wrist's image point carry no angle and are skipped."""
    w = np.asarray(pose.t, float)
    solver._set_palm(pose.R)
    wt = tuple(float(v) for v in w)
    tips = {f: solver._from_root(f, solver._tip_root(f, (0.0,) + tuple(solver._prev[f][1:])), wt) for f in fingers}
    pairs = []
    for view in ("left", "right"):
        fs = [f for f in fingers if (uv.get(f) or {}).get(view) is not None]
        if not fs:
            continue
        P = np.array([w] + [tips[f] for f in fs])
        proj = rig.project(P, view)
        c = proj[0]
        for f, q in zip(fs, proj[1:]):
            a = q - c
            b = np.asarray(uv[f][view], float) - c
            if np.hypot(*a) < 15.0 or np.hypot(*b) < 15.0:
                continue
            pairs.append((math.atan2(a[0] * b[1] - a[1] * b[0], a @ b), a, b))
    if len(pairs) < 2:
        return None
    med = float(np.median([p[0] for p in pairs]))
    keep = [p for p in pairs if abs(p[0] - med) <= math.radians(outlier_deg)]
    if len(keep) < 2:
        return None
    cross = sum(a[0] * b[1] - a[1] * b[0] for _, a, b in keep)
    dot = sum(float(a @ b) for _, a, b in keep)
    return math.atan2(cross, dot)


def apply(pipe, pose: HandPose, folded, uv: dict) -> HandPose:
    """The pipeline's hook (``PipelineConfig.palm_fist_roll``): ``pose`` turned by the fist's roll,
    MapPalm's held orientation updated with it; ``pose`` itself when the palm was fitted this frame,
    fewer than ``palm_fist_min`` long fingers are folded with a 2-D point, or no angle is found."""
    palm, solver = pipe.palm, pipe.solver
    if palm is None or solver is None or not palm_held(palm):
        return pose
    fingers = [f for f in _LONG if f in (folded or ()) and uv.get(f)]
    if len(fingers) < pipe.config.palm_fist_min:
        return pose
    phi = roll_angle(solver, pose, uv, pipe.rig, fingers)
    if phi is None:
        return pose
    lim = math.radians(pipe.config.palm_fist_roll)
    phi = max(-lim, min(lim, phi))
    w = np.asarray(pose.t, float)
    n = float(np.linalg.norm(w))
    if not n > 0:
        return pose
    R = _axis_angle(w / n, phi) @ pose.R
    if hasattr(palm, "_turn_ok") and not palm._turn_ok(R @ palm.calibration.palm_R.T):
        return pose
    palm.R = R
    return HandPose(R, pose.t)

