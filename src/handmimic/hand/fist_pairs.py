"""Two folded fingers' right-view points swapped (``PipelineConfig.fold_pair_swap``).

Why (session 7, issue 6): in the fist the folded index, middle and ring caps lie side by side,
15-25 px apart, and a tracker can hand two of them each other's cap in one view (CH s15: the
right view's middle and ring swapped, the two-ray solves 16-17 mm off; TIMR s16 the same pair).
The epipolar row does not tell such a pair apart (the caps sit side by side along the rows), but
the depth does: a swapped correspondence puts one tip ~70 mm in front of the fist and the other
~70 mm behind it (CH s15, relative to the wrist: middle/ring -107/+39 mm tracked, -39/-52 with
the right points swapped, -36/-42 true; TIMR s16 -116/+100, -32/-24, -30/-27).

What: for each pair of long fingers that both views found folded (the pipeline passes both views'
points to the IK, ``IKConfig.fold_stereo_mm_per_rad``), the two-ray fold solve
(:meth:`HandSolver._solve_fold_stereo`) is scored with the right points as tracked and swapped; the
score is the solve's own cost (the tip's squared distances to both rays plus the fold prior's
term, mm^2). The right points are swapped when that makes the pair's summed cost smaller by more
than ``fold_pair_swap`` mm^2 and each finger's swapped cost is below its tracked one or small. The
left view keeps the identities (the left tracker's labels name the fingers). Beyond the paper.

Measured (``fold_pair_swap: 20``, bench movements, 640x480, seeds 0-19, against ad6162c): CH and
TIMR the same verdicts (15 %, 20 %), CH s15's ring 16.4 mm / ring PIP 21.4 deg and TIMR s16's
middle 40.7 mm / middle PIP 35.1 deg brought within 15 (each still fails on another part: the
middle 17.3 mm, the thumb 27 mm); IMR, TMR, TIM the same verdicts (65, 25, 30 %), TMR s13's middle
15.3 -> 23.8 mm: the ring's right point was a wrong pick 21 px off (not a swap), and swapping moved
the middle's good right point onto it (4 -> 13 px off). The cost cannot see an error along the
epipolar line that a folded posture absorbs; requiring both tracked costs above the margin still
swapped TMR s13. Held-out seeds 20-25 (CH TIMR IMR TMR TIM): the same verdicts, TMR s23's middle
21.6 mm / PIP 16.3 deg brought within 15; off-default (``--noise 8 --vary-look --distortion
--principal-offset``, seeds 0-2, the same five): TIMR 0 -> 33 % (s2, middle PIP 15.6 deg), none
lost. Off: no sequence of the 20-seed table won; worth trying on the merged tree, whose folded
tips' 2-D differs.
"""

from __future__ import annotations

import itertools

import numpy as np

_LONG = ("index", "middle", "ring")


def fold_cost(solver, f, rays: dict, w) -> float:
    """The two-ray fold solve's cost for finger ``f`` (mm^2): d_left^2 + d_right^2 + k^2 ((MCP -
    target)^2 + (PIP - target)^2) at its solution, inf when it has none."""
    cfg = solver.config
    lg = solver._long[f]
    target = (None, cfg.fold_prior * lg.m_hi, cfg.fold_prior * lg.p_hi)
    sol = solver._solve_fold_stereo(f, rays, w, target)
    if sol is None:
        return float("inf")
    q, _, _, _, tip = sol
    total = 0.0
    for o, d in rays.values():
        o, d = np.asarray(o, float), np.asarray(d, float)
        d = d / np.linalg.norm(d)
        v = tip - o
        total += float(v @ v - (v @ d) ** 2)
    return total + cfg.fold_stereo_mm_per_rad ** 2 * ((q[1] - target[1]) ** 2 + (q[2] - target[2]) ** 2)


def swap_pairs(pipe, uv_only: dict, fingers, margin_mm2: float) -> list[tuple[str, str]]:
    """Swap (in place) the right points in ``uv_only`` (finger -> {"left", "right"} px) of the pairs
    of ``fingers`` whose swapped two-ray fold solves cost less (see the module); returns the pairs
    swapped. Needs a solver whose fold prior and two-ray solve are on."""
    solver = pipe.solver
    cfg = getattr(solver, "config", None)
    if solver is None or cfg.fold_prior is None or cfg.fold_stereo_mm_per_rad is None:
        return []
    names = [f for f in _LONG if f in fingers and len(uv_only.get(f) or ()) == 2]
    if len(names) < 2:
        return []
    w = tuple(float(v) for v in solver._wrist)
    solver._set_palm(solver._palm_R)
    cache = {}

    def cost(f, right_of):
        key = (f, right_of)
        if key not in cache:
            rays = pipe._rays({f: {"left": uv_only[f]["left"], "right": uv_only[right_of]["right"]}})[f]
            cache[key] = fold_cost(solver, f, rays, w)
        return cache[key]

    swapped = []
    used = set()
    cands = []
    for a, b in itertools.combinations(names, 2):
        ca, cb = cost(a, a), cost(b, b)
        sa, sb = cost(a, b), cost(b, a)
        gain = (ca + cb) - (sa + sb)
        if gain > margin_mm2 and sa <= max(ca, margin_mm2) and sb <= max(cb, margin_mm2):
            cands.append((gain, a, b))
    for gain, a, b in sorted(cands, reverse=True):
        if a in used or b in used:
            continue
        ra, rb = uv_only[a]["right"], uv_only[b]["right"]
        uv_only[a] = dict(uv_only[a], right=rb)
        uv_only[b] = dict(uv_only[b], right=ra)
        used.update((a, b))
        swapped.append((a, b))
    return swapped
