"""The palm's roll in the fist, from the folded tips' image positions (``PipelineConfig.palm_fist_roll``).

Why (session 7, issue 6): once the long fingers are folded no tip enters MapPalm's fit
(:class:`~handmimic.hand.palm.MapPalm`: folded tips are left out, a closed tip is gated out) and
the palm's orientation is held at the last fit's. A hand that turns while it closes (the renderer's
drift: up to +-6 deg per axis, during the closing) keeps that turn unseen: with the trackers' 2-D
replaced by the truth, CH and TIMR pass 21 of 40 with MapPalm's palm, 38 of 40 with the true palm,
and 35 of 40 (CH s0-19 14+, TIMR ...) with only the true palm's turn about the camera's z axis
(the roll in the image plane) -- the component a fist shows best: the folded tips turn with the
palm about the wrist in both images, and a folded tip's flexion moves it along its finger, toward
the wrist, not around it (the middle's MCP-AA is fixed at 0, and the index/ring hold theirs while
their tip projects near the root: ``IKConfig.aa_min_radius``).

What: while MapPalm holds (no tip in its fit) and at least ``min_fingers`` of index, middle, ring
are flagged folded with a 2-D point, the previous frame's solved postures (the solver's warm
start) are placed in the held palm, projected into each view with a 2-D point, and the in-plane
angle about the wrist's image point between each model tip and its tracked point is taken
(Procrustes over the (finger, view) pairs, pairs more than ``outlier_deg`` from the median left
out: a neighbour's cap picked in one view). The palm turns by that angle (at most ``max_step_deg``
a frame) about the left camera's ray through the wrist point, and MapPalm holds the turned
orientation. Beyond the paper (its §4.1 palm comes from the open hand only).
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

