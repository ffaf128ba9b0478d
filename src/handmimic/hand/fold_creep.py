"""A folded long finger whose point creeps away in one view while the other view's holds still: the
creeping view's ray is left out of the solve (``PipelineConfig.fold_creep_r``, session 18, fist helper;
off by default).

Why (session 18's oracles on the dark tuning pool's ten failing CH sequences, :mod:`handmimic.eval.oracle`):
nine pass when the failing finger's 2-D points are the truth's in both views (CH s15 needs the truth's
stereo point as well), so they are 2-D failures of one finger (the truth's palm pose alone passes 1 of 3). CH s7: both views hold the folded ring 2-6 px off its tip from frame 42;
from frame 47 the right view's point creeps down onto the little finger's folded end (5.7 -> 15 px off,
1.2 px from the little's true tip) while the left view's stays within 0.3 px of where it was (2.0 px
off). Leaving the right view out of the ring's solve from there (the "drop" oracle) passes. A real tip
moves in both views (its image moves in the other view too unless it moves along that view's ray); a
point moving in one view alone, after both had come to rest, is that view's tracker leaving the tip.

What (beyond the paper; §4.1's solve). :func:`Creep.apply`, called by the Pipeline just before the
solve: for each of index, middle, ring that both trackers hold folded, the two views' tracker points
(px) are followed; the first frame where both moved less than ``still_r`` tip radii since the frame
before sets the anchor (both points). While both stay folded, a view whose point lies more than ``r``
tip radii from its anchor while the other view's lies within ``still_r`` of its own is the creeping
one: the finger's stereo point is dropped and the IK gets only the still view's ray (its tracker's
point; the one-view fold solve ``HandSolver._solve_fold``). The anchor is forgotten when the finger is
no longer folded in both views, or when both points have moved (the hand moves: set anew). Tip radius:
``ViewResult.radius`` of each view. ``fold_creep_hold`` (``rays`` given): the creeping view's point is
held at its anchor instead, so the finger keeps its two-ray fold solve.

Measured (session 18, ``evaluate_sequence`` with ``fold_creep_r`` 1.0 against main 02103f2's verdicts,
the dark renders; a sequence where it never acts is unchanged by construction):
  drop: tuning CH TMR TIMR 0-19 39 -> 40 of 60 (+CH s7, -0; acted on 18 of 60), held-out CH TIMR 20-39
    24 -> 25 of 40 (+CH s35 TIMR s34, -TIMR s38; acted on 19 of 40). TIMR s38 is a right detection with a
    worse answer: the left middle did creep (4.9 -> 9.8 px off while the right stayed 3.6 px), but the
    one-ray solve with the fold prior's depth ends farther off than the two-ray solve on the crept point.
  hold: tuning 39 -> 40 (+CH s7, -0; CH s16 and TIMR s2 each one joint from passing), held-out 24 -> 24
    (+CH s35 TIMR s34, -TIMR s25 s29).
Off: each loses on the held-out seeds; the other pools it can reach (every fold movement, the wall and
off-default pools) were not run.
"""
from __future__ import annotations

import math

LONG = ("index", "middle", "ring")


def _dist(p, q) -> float:
    return math.hypot(p[0] - q[0], p[1] - q[1])


class Creep:
    """The per-finger anchors of one run (``r``, ``still_r``: tip radii)."""

    def __init__(self, r: float, still_r: float = 0.3):
        self.r = float(r)
        self.still_r = float(still_r)
        self.prev: dict = {}  # finger -> (left (u, v), right (u, v)) last frame
        self.anchor: dict = {}  # finger -> (left, right) where both came to rest
        self.drops = 0  # (finger, frame) drops made

    def creeping(self, left, right, folded: dict) -> dict:
        """finger -> the view ("left" / "right") whose point creeps, updating the anchors. ``left`` /
        ``right``: the views' :class:`~handmimic.vision.tracker.ViewResult`; ``folded``: {"left":
        {name: bool}, "right": ...}."""
        out = {}
        if left is None or right is None or not left.points or not right.points or \
                left.radius is None or right.radius is None:
            self.prev.clear()
            self.anchor.clear()
            return out
        rad = {"left": float(left.radius), "right": float(right.radius)}
        for f in LONG:
            pts = (left.points.get(f), right.points.get(f))
            both = all((folded.get(v) or {}).get(f) for v in ("left", "right"))
            if not both or pts[0] is None or pts[1] is None:
                self.prev.pop(f, None)
                self.anchor.pop(f, None)
                continue
            prev = self.prev.get(f)
            self.prev[f] = pts
            if prev is None:
                continue
            still = [_dist(pts[i], prev[i]) < self.still_r * rad[v] for i, v in enumerate(("left", "right"))]
            a = self.anchor.get(f)
            if a is None:
                if all(still):
                    self.anchor[f] = pts
                continue
            moved = [_dist(pts[i], a[i]) / rad[v] for i, v in enumerate(("left", "right"))]
            if moved[0] > self.r and moved[1] <= self.still_r:
                out[f] = "left"
            elif moved[1] > self.r and moved[0] <= self.still_r:
                out[f] = "right"
            elif moved[0] > self.still_r and moved[1] > self.still_r:
                self.anchor.pop(f, None)  # both moved: the finger (or the hand) moves
                if all(still):
                    self.anchor[f] = pts
        return out

    def apply(self, left, right, folded: dict, xyz: dict, uv_only: dict, points: dict, rays=None) -> dict:
        """Leave out each creeping view of its finger: ``xyz`` loses the finger's stereo point,
        ``uv_only`` keeps only the still view's tracker point (px), ``points`` (the frame's record)
        loses its stereo 3-D point. With ``rays`` (the Pipeline's ``_rays``: {finger: {view: px}} ->
        {finger: {view: (origin, direction)}}; ``fold_creep_hold``) the creeping view's point is held at
        its anchor instead: the finger keeps both views (the still one's point, the anchor) and the
        stereo point where their rays pass nearest. Returns what :meth:`creeping` returned."""
        got = self.creeping(left, right, folded)
        for f, bad in got.items():
            keep = "right" if bad == "left" else "left"
            p = (right if keep == "right" else left).points[f]
            self.drops += 1
            if rays is not None:
                from handmimic.hand.ik import _rays_nearest

                views = {keep: p, bad: self.anchor[f][0 if bad == "left" else 1]}
                r = rays({f: views})[f]
                unit = {v: (o, d / math.sqrt(float(d @ d))) for v, (o, d) in r.items()}
                near = _rays_nearest(unit["left"], unit["right"])
                if near is not None:
                    xyz[f] = _array(near[3])
                    uv_only[f] = views
                    if points.get(f) is not None:
                        points[f]["xyz"] = [float(v) for v in near[3]]
                        points[f]["source"] = "stereo"
                        points[f][bad] = [float(v) for v in views[bad]]
                    continue
            xyz.pop(f, None)
            uv_only[f] = {keep: p}
            if points.get(f) is not None:
                points[f]["xyz"] = None
                points[f].pop("source", None)
        return got


def _array(p):
    import numpy as np

    return np.asarray(p, float)
