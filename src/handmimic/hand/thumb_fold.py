"""The flexed thumb's depth from its fold posture (``PipelineConfig.thumb_fold``, session 12, beyond the paper).

With the thumb folded across the palm and the ring open (TM, TI, TIM), the trackers' thumb points sit
on the thumb's cap half hidden beside the folded middle / index. The failures of the start tree
(5e2447b) on tuning seeds, classified with ``handmimic.eval.diag`` on the last frame:

* both views within ~1-3 px of the true tip, the stereo point 18-23 mm too near the cameras
  (TIM s8: left +0.75 px, right -1.0 px, disparity 1.7 px too large; 1 px of disparity is ~11 mm at
  600 mm) or one view right and its ray solved at the wrong depth (TIM s14: right 1.6 px, left 32 px,
  the right ray's tip 22 mm near; TIM s48: right 2.4, left 10.9 px, the rays' meeting point 32 mm near);
* both views 16-66 px off on the folded middle's knuckle or the palm (TM s5 s6 s16, TIM s47 s55),
  the stereo pair consistent (TM s6) or refused;
* both views lost (TIM s52: no 3-D point).

The depth along a thumb ray is what the 2-D cannot give there, and a wrong point is what no
triangulation rejects. So where the thumb was flexed on the previous frame (TM-FE + MCP-FE above
``thumb_fold`` deg), the index or middle is folded this frame (:func:`beside_fold`) and
:mod:`thumb_hidden` did not replace the thumb, the thumb's joints become the
posterior mean (the same two grids over the eq. 6 box as ``thumb_hidden.refine``) of

* per view with a tracked point: the tip's distance to that view's ray / ``_SIGMA`` mm, capped at
  ``_CAP`` (a point off the thumb costs a constant: it is outvoted by the posture);
* the fold posture: sum over TM-FE, MCP-AA, MCP-FE, IP-FE of ((q - target) / sigma)^2,
  ``thumb_fold_target`` and ``thumb_fold_sigma_deg``.

The target is the renderer's fold (hand/synth/movements.py: TM 50-60, MCP 40-50, IP 35-45, MCP-AA
+-5, the thumb geometry of hand/model.py putting its tip over the palm), as the long fingers'
``IKConfig.fold_prior`` is the renderer's 0.85 of their limits: a prior fitted to the synthetic data.
The tip's two rays, where right, still fix it across the line of sight (a 1 px error is ~1 mm there);
along it (a depth error of 18 mm moves the tip ~1.5 mm off the other ray) the posture decides.
"""
from __future__ import annotations

import numpy as np

_SIGMA = 3.0  # mm: a view's ray miss costing 1
_CAP = 2.0  # a view's ray miss counts up to this many sigma
_BESIDE = ("index", "middle")  # a folded one of these beside the thumb's cap: the gate (beside_fold)
_FOLD_DEG = 40.0  # MCP + PIP flexion above this: folded (as thumb_hidden's occluders)


def gate(q_prev, flex_deg) -> bool:
    """The thumb flexed on the previous frame: TM-FE + MCP-FE of ``q_prev`` (4 deg) above ``flex_deg``."""
    return q_prev is not None and float(q_prev[0]) + float(q_prev[2]) > flex_deg


def beside_fold(joints: dict, fold_deg: float = _FOLD_DEG, both: bool = False) -> bool:
    """A finger of ``_BESIDE`` (the index, the middle) folded in ``joints`` (this frame's solve, deg):
    MCP-FE + PIP-FE above ``fold_deg``; ``both``: each of them folded (``thumb_depth_all_beside``).
    Without one (T: the thumb folds alone, its cap in plain view and its stereo tip right) the
    posture only adds its own error: T 0-39 with the flexed thumb alone as the gate won s34 and lost
    s32 (thumb 15.5 mm) of 40."""
    folded = (float(joints.get(f"{f}_mcp_fe", 0.0)) + float(joints.get(f"{f}_pip_fe", 0.0)) > fold_deg
              for f in _BESIDE)
    return all(folded) if both else any(folded)


def refine_fold(model, pose, rays: dict, target, sigma_deg: float):
    """The thumb's joints as the posterior mean of the ray terms and the fold posture (module docstring).

    model : the calibrated :class:`~handmimic.hand.model.HandModel`; pose : the palm's
    :class:`~handmimic.hand.model.HandPose` this frame (left camera frame); rays : view -> (origin (3,),
    direction (3,)) of the thumb's tracked points (may be empty: the posture alone); target : 4 deg
    (TM-FE, MCP-AA, MCP-FE, IP-FE); sigma_deg : the posture's sigma (deg).
    Returns (thumb joints {name: deg}, tip (3,) mm in the left camera frame)."""
    from handmimic.hand.thumb_hidden import posterior_tip

    views = []
    for oo, dd in rays.values():
        oo, dd = np.asarray(oo, float), np.asarray(dd, float)
        views.append((oo, dd / np.linalg.norm(dd)))
    tq = np.asarray(target, float)
    ws = 1.0 / float(sigma_deg) ** 2

    def tip_cost(tips, Q):
        cost = ws * ((Q - tq) ** 2).sum(1)
        for oo, dd in views:
            v = tips - oo[:, None]
            k = dd @ v
            miss = np.sqrt(np.maximum((v * v).sum(0) - k * k, 0.0))
            cost += np.minimum(miss / _SIGMA, _CAP) ** 2
        return cost

    return posterior_tip(model, pose, tip_cost)


def apply(pipe, human: dict, points: dict, right_points: dict | None, q_prev) -> bool:
    """:func:`refine_fold` as a step of :class:`~handmimic.pipeline.Pipeline` (``thumb_fold``) after
    :func:`handmimic.hand.thumb_hidden.apply` did not replace the thumb, in place as that step:
    ``human``'s thumb joints, the thumb's ``xyz`` (``"source": "fold"``) and the IK's thumb state.
    ``q_prev``: the previous frame's output thumb joints (4 deg) or None. Returns whether it acted."""
    from handmimic.hand.model import HandPose

    cfg = pipe.config
    solver = pipe.solver
    if solver is None or pipe.calibration is None or cfg.thumb_fold is None or not gate(q_prev, cfg.thumb_fold):
        return False
    if not beside_fold(human):
        return False
    th = points.get("thumb")
    if th is None:
        return False
    uv = {}
    if th.get("left") is not None:
        uv["left"] = th["left"]
    rp = th.get("right") or ((right_points or {}).get("thumb"))
    if rp is not None:
        uv["right"] = rp
    rays = pipe._rays({"thumb": uv})["thumb"] if uv else {}
    pose = HandPose(solver._palm_R, np.asarray(solver._wrist, float))
    q, tip = refine_fold(solver.model, pose, rays, cfg.thumb_fold_target, cfg.thumb_fold_sigma_deg)
    from handmimic.hand.thumb_hidden import place

    place(pipe, human, th, q, tip, "fold")
    return True
