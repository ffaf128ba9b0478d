"""A folded long finger whose only 3-D evidence is a stereo point, solved on the two rays through it
(``IKConfig.fold_point_rays``, session 16, folddip helper; hook in :meth:`HandSolver.solve`).

Why. A long finger the trackers found folded in ONE view only reaches the IK as a stereo point whose
right-view half is a correlation of the folded view's point (or the unfolded tracker's point), not a
second fold search. Eq. 7 then puts the model's tip exactly on that point. The point's image position
in the folded view is good to a few px, its depth is not: the correlation matches the visible surface
(the back of the cap, the DIP knuckle above a hidden tip), so the tip lands in front of the truth and the
fold comes out shallow. Last frames of the 52 failing folded long fingers of CH / TMR / TIMR (seeds 0-19 +
40-59, session 15's class table): every one solved from such a point (source ``stereo``, fold ``L-``/
``-R``: CH s5 s15 s40 s52 s58 index/middle/ring, TMR s11, TIMR s46) has its tip 8-28 mm in front and
its PIP 10-25 deg shallow. A finger folded in both views gets both views' rays and the two-ray fold
solve (:meth:`HandSolver._solve_fold_stereo`), where the rays' geometry, not one triangulated depth,
sets the depth (the right ray's distance grows with the depth error by ~ baseline / depth) with the fold
prior. ``PipelineConfig.fold_one_view_rays_max`` (2) gives one-view folds those rays outside the fist
only; this gives them (in the IK, so IK-only replays measure it) to every such finger: the rays from
both camera centres through its stereo point, under the same gates as ``fold_one_view_rays``
(:meth:`HandSolver._one_view_rays_ok`: the previous posture curled, its PIP within the prior's target,
the stereo point reachable); otherwise eq. 7 on the point, as before.

The right camera's centre (left camera frame) is ``HandSolver.right_centre``, which the Pipeline (and the
IK replay) set for a stereo rig; without it nothing changes.
"""
from __future__ import annotations

import math


def point_rays(solver, f: str, pt, rays: dict | None, depth_doubt) -> tuple[dict | None, bool]:
    """(rays, added): ``rays`` with long finger ``f``'s two rays through its stereo point ``pt`` (left
    camera frame, mm) added when ``f`` is in ``depth_doubt``, has no two-view rays, and the solver knows
    the right camera's centre; else ``rays`` unchanged (not edited in place) and False."""
    o2 = getattr(solver, "right_centre", None)
    if o2 is None or pt is None or depth_doubt is None or f not in depth_doubt:
        return rays, False
    if len((rays or {}).get(f) or ()) == 2:
        return rays, False
    out = {}
    for view, o in (("left", (0.0, 0.0, 0.0)), ("right", tuple(float(v) for v in o2))):
        d = (pt[0] - o[0], pt[1] - o[1], pt[2] - o[2])
        n = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        if not n > 0:
            return rays, False
        out[view] = (o, (d[0] / n, d[1] / n, d[2] / n))
    rays = dict(rays or {})
    rays[f] = out
    return rays, True


def behind(pt, tip, margin_mm: float) -> bool:
    """``IKConfig.fold_point_rays_behind_mm``: whether ``tip`` (left camera frame, mm) lies at least
    ``margin_mm`` farther from the left camera than the stereo point ``pt`` along ``pt``'s sight line."""
    n = math.sqrt(pt[0] * pt[0] + pt[1] * pt[1] + pt[2] * pt[2])
    if not n > 0:
        return False
    depth = (tip[0] * pt[0] + tip[1] * pt[1] + tip[2] * pt[2]) / n
    return depth - n >= margin_mm


def open_on_point(solver, f: str, pt, w) -> bool:
    """``IKConfig.fold_point_rays_open_deg``: whether eq. 7 on stereo point ``pt`` (wrist ``w``) puts long
    finger ``f`` at MCP + PIP below that many deg (True where the key is None)."""
    lim = solver.config.fold_point_rays_open_deg
    if lim is None:
        return True
    _, m, qp, _, _ = solver._long[f].solve(solver._to_root(f, pt, w), solver._prev[f])
    return math.degrees(m + qp) < lim
