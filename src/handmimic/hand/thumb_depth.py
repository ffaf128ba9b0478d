"""The flexed thumb's depth held against jumps along its line of sight (``PipelineConfig.thumb_depth_jump_mm``,
session 13, beyond the paper; off by default, numbers in the key's comment).

Where the thumb folds across the palm beside the folded index / middle (TM, TI, TIM), its 3-D tip comes
from one view's ray or from a stereo pair whose 2-D points are each 1-3 px off; at ~600 mm one pixel of
disparity is ~11-13 mm, so the tip's depth along the line of sight is what the measurement cannot give,
while its place across the line of sight is good to a few mm. The start tree's (dea14ef) failures show
the depth jumping while the image stays put, e.g. TIM s14 frame 38: the left ray's solve 5 mm off, then
a stereo pair with both views 2-3 px off 30 mm nearer the cameras, held for the remaining 17 frames;
TIM s48 frame 37: a stereo tip 2 mm off, then a two-ray solve with the left point 11 px off 29 mm
nearer; TIM s8 from frame 40: both views ~1 px off, the stereo tip 15-20 mm near.

The signal is time, not a pose: on the renders' truth (TM TIM TI TIMR CH TIR TMR TR, seeds 0-19 and
40-59, 15605 frame pairs) the thumb's tip never moves along the left camera's line of sight by more than
0.6 mm + 1.0 x (or 0.5 mm + 2.0 x) its move across it in a frame: a depth change without a move across
the line of sight is the disparity's, not the thumb's. So, while the thumb is flexed beside a folded
index or middle (``thumb_fold``'s gate: the previous frame's thumb TM-FE + MCP-FE above ``_FLEX_DEG``,
index or middle MCP + PIP above 40 deg this frame), :mod:`thumb_hidden` did not place the thumb and its
tip is a two-view one (``source`` stereo, or two rays): the depth change from the previous frame's output
tip (left camera frame; the solved palm frame jumps 10-15 mm a frame while the fingers fold, so it is
not used) along the tip's sight line (from the cameras' midpoint) is clamped to ``thumb_depth_jump_mm`` +
``thumb_depth_lat_k`` x the measured tip's move across that line since the previous frame's measured tip
(:func:`held_point`). The clamped point is the thumb's ``xyz`` (``"source": "held"``) and its joints the
posterior mean (``thumb_hidden``'s two grids over the eq. 6 box) of the tip's distance to it
(``_SIGMA`` mm) and thumb_hidden's pull toward the previous thumb (the joints are not scored; the point
is). The held tip is the next frame's carried tip, so a wrong stereo depth that persists keeps being
refused while the image stays put. A one-ray tip is left alone: its depth is the IK's own choice along
the ray, not a measurement (holding one-ray tips too: on the first 69 tuning sequences the same wins and
the same loss, TM s15, there through the one-ray frames 52-69, whose IK depth crept from a wrong start
toward the right one and was stopped).

Target independence: no posture target enters the held point (the posterior's joints follow it, the
pull is toward the previous thumb); thumb_fold's target (off) does not act.
"""
from __future__ import annotations

import numpy as np

_FLEX_DEG = 30.0  # the previous thumb's TM-FE + MCP-FE above this: flexed (thumb_fold's gate at 30)
_SIGMA = 3.0  # mm: the tip's distance to the held point costing 1


def sight_origin(pipe, th: dict) -> np.ndarray:
    """The camera centre the thumb's 3-D tip was measured from: its one ray's camera (``ray_view`` left /
    right), else the midpoint of both cameras (a stereo or two-ray tip). (3,) mm, left camera frame."""
    v = th.get("ray_view")
    if v in ("left", "right"):
        return np.asarray(pipe.rig.camera_center(v), float)
    return 0.5 * (np.asarray(pipe.rig.camera_center("left"), float) + np.asarray(pipe.rig.camera_center("right"), float))


def held_point(x, anchor, x_prev, cam, jump_mm: float, lat_k: float):
    """``x`` (3,), this frame's measured tip, moved along its sight line from ``cam`` toward the depth of
    ``anchor`` (3,), the previous frame's output tip, where its depth along that line moved from the
    anchor's by more than ``jump_mm`` + ``lat_k`` x the measured tip's move across the line since the
    previous frame's measured tip ``x_prev`` (3,): the depth change clamped to that allowance. Else None.
    (3,) mm or None."""
    x, a, xp, c = (np.asarray(v, float) for v in (x, anchor, x_prev, cam))
    u = x - c
    u = u / np.linalg.norm(u)
    dz = float(u @ (x - a))
    m = x - xp
    lat = float(np.linalg.norm(m - float(u @ m) * u))
    allow = jump_mm + lat_k * lat
    if abs(dz) <= allow:
        return None
    return x - (dz - np.sign(dz) * allow) * u


def solve_to(model, pose, target, q_prev):
    """The thumb's joints with the tip at ``target`` (3,) mm (camera frame): the posterior mean of the tip's
    squared distance / ``_SIGMA`` and thumb_hidden's pull toward ``q_prev`` (4 deg or None).
    Returns (thumb joints {name: deg}, tip (3,) mm)."""
    from handmimic.hand.thumb_hidden import _prior_cost, posterior_tip

    tg = np.asarray(target, float)

    def tip_cost(tips, Q):
        v = tips - tg[:, None]
        cost = (v * v).sum(0) / _SIGMA ** 2
        if q_prev is not None:
            cost = cost + _prior_cost(Q, q_prev)
        return cost

    return posterior_tip(model, pose, tip_cost)


def apply(pipe, human: dict, points: dict, q_prev, replaced: bool) -> bool:
    """The step of :class:`~handmimic.pipeline.Pipeline` (``thumb_depth_jump_mm``) after thumb_hidden /
    thumb_fold: holds the thumb's depth where it jumped (module docstring), in place as
    :func:`handmimic.hand.thumb_hidden.place`; always carries this frame's output thumb tip (left camera
    frame) for the next frame. ``replaced``: thumb_hidden or thumb_fold already placed the thumb (not
    judged, only carried). Returns whether it moved the thumb."""
    from handmimic.hand import thumb_fold
    from handmimic.hand.model import HandPose

    solver = pipe.solver
    th = points.get("thumb") or {}
    if solver is None or pipe.calibration is None or th.get("xyz") is None:
        return False
    R = np.asarray(solver._palm_R, float)
    w = np.asarray(solver._wrist, float)
    prev = getattr(pipe, "_thumb_depth_anchor", None)  # the previous output tip, left camera frame
    meas = getattr(pipe, "_thumb_depth_meas", None)  # the previous measured tip (before this step)
    x = np.asarray(th["xyz"], float)
    pipe._thumb_depth_meas = x
    acted = False
    two = th.get("source") == "stereo" or th.get("ray_view") == "both"  # a depth measured by disparity
    prev_two = getattr(pipe, "_thumb_depth_prev_two", False)
    pipe._thumb_depth_prev_two = two
    if pipe.config.thumb_depth_prev_two and not prev_two:
        two = False  # (thumb_depth_prev_two) the carried depth must itself be a two-view one
    beside = thumb_fold.beside_fold(human, both=pipe.config.thumb_depth_all_beside)
    jump = pipe.config.thumb_depth_jump_mm
    flexed = thumb_fold.gate(q_prev, _FLEX_DEG)
    gate = flexed and beside
    open_mm = pipe.config.thumb_depth_open_mm
    if not flexed and open_mm is not None and q_prev is not None:
        gate, jump = True, open_mm  # (thumb_depth_open_mm) the open thumb, its own allowance
    if prev is not None and meas is not None and not replaced and two and gate:
        held = held_point(x, prev, meas, sight_origin(pipe, th), jump, pipe.config.thumb_depth_lat_k)
        if held is not None:
            q, _tip = solve_to(solver.model, HandPose(R, w), held, q_prev)
            from handmimic.hand.thumb_hidden import place

            place(pipe, human, th, q, held, "held")
            x = held
            acted = True
    pipe._thumb_depth_anchor = x
    return acted
