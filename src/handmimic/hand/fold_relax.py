"""A folded long finger's posture refined off its camera rays (``IKConfig.fold_relax_w``, session 22,
depth helper; hook in :meth:`HandSolver._fold_inset`).

Why. The fold solves (:meth:`HandSolver._solve_fold`, :meth:`HandSolver._solve_fold_stereo`) search the
tip's depth along ONE camera ray and put the model's tip exactly on it (eq. 7's exact solve of each
point on the ray): that ray is trusted to 0 mm while the other view's ray and the fold prior (eq. 6's
folded posture) are traded in mm^2. A folded tip's 2-D points are 4-12 px off in the failing cases
(the dark end the trackers find is the curled distal phalanx's lower end, 2-4 px of it toward the
knuckle in both views), and a curled finger's tip barely moves with its MCP: with MCP 60-85 deg and
PIP 80-105 deg the tip lies 15-25 mm from the MCP, so 1 mm of tip across the ray is 2.5-4 deg of MCP
(R s9's ring: the point of its left ray at the TRUE depth, 4.4 mm from the true tip, solves to MCP
63.8 deg against the truth's 79.4; the search's own answer, 59.2). The pinned ray decides the MCP.

What. After the search, the posture (MCP abduction, MCP, PIP; eq. 6 limits) is refined by a bounded
least-squares fit (scipy's ``least_squares``, trf) from the search's answer of

    w sum_v min(d_v^2, cap^2) + prior(MCP, PIP)

d_v the distance (mm) of the chain's end (the chain the search fitted: the inset one where
``fold_tip_inset`` acts) to view v's ray, w = ``fold_relax_w`` (per mm^2; the search's own weight is 1
on the other ray and infinite on the searched one), cap ``ray_cap_mm`` for the one-view solve's rays
(none for the two-view solve, as there), prior the search's own fold prior term (:meth:`HandSolver.
_fold_prior_fn`: ``fold_stereo_mm_per_rad`` with the rays' miss factor, or ``fold_prior_mm_per_rad``;
``fold_prior_pip_gain`` / index gains; the target ``fold_prior`` x the limits or
``fold_prior_target_deg``). w of 1/sigma^2 says the 2-D points are good to sigma mm across the ray.

A one-view fold on the two-ray path (``fold_one_view_rays``, ``fold_point_rays``) whose searched PIP is
within the prior's target keeps it there (the next frame's gate reads it).

Where (session 23, depth helper). At w 0.2 the fit trades each ray at ~2.2 mm against the prior, also
where the two rays meet; exact rays of a half-folded finger (MCP 45, PIP 60 deg) were pulled toward the
prior's target (tests/test_ik_fold_stereo.py's wide baseline: 6.3 / 13.0 deg off). Two rules, both stated
in the rays' own disagreement, their closest distance ``miss`` (:func:`miss`):

* ``fold_relax_miss_mm`` m: the fit acts only where miss > m; rays that meet keep the search's answer
  (bit for bit). The pipeline's two rays of a matched fold meet BY CONSTRUCTION (the stereo matcher puts
  the right point on the left point's epipolar line: 64 % of the fit's calls on the 640 recordings had
  miss < 0.001 mm), so the miss is taken from the rays through the trackers' own points
  (:func:`handmimic.pipeline.track_rays`, ``solver.fold_track_rays``; median 1.2 mm, 25 % under 0.5 mm).
* ``fold_relax_sigma_mm`` s: the ray weight 1 / (s^2 + miss^2) (the 2-D error across the ray taken as
  large along the epipolar line as across it): exact rays give their posture back (MCP 45 / PIP 60
  within 2 deg at s 0.05, where the search alone is 6-8 deg off), but on the benchmark the folds'
  errors lie mostly ALONG the epipolar line (rays that meet at the wrong depth): -21 on the replay.

IK replay of the 640 recordings (``python -m handmimic.eval.ik_replay replay /tmp/depth22/rec JSON``,
against their full runs on 58afb23; tuning = seeds 0-19, held-out 20-39):

======================================================  ============  ==========
keys (with fold_relax_w 0.2)                             tuning        held-out
======================================================  ============  ==========
none (session 22)                                        +9 -2         +16 -0
fold_relax_miss_mm 0.5 on the matched rays (given rays)  +6 -1         +11 -0
fold_relax_miss_mm 0.5 on the trackers' own rays         +8 -1         +14 -0
fold_relax_sigma_mm 0.05 (trackers' rays)                +5 -11        +9 -10
======================================================  ============  ==========

(gated 0.5: won CH s7, IR s17, TIMR s1 s2 s16, TIM s5, TMR s14, TM s4 and CH s26 s38, IM s21 s27, MR
s26, R s35, TIMR s34, TIM s26 s32, TIR s20, TI s32 s33, TMR s26 s28; lost TMR s16, ring 16.2 mm, its
rays 4.2 mm apart; session 22's IM s12 loss, rays 0.5 mm apart on the matched pair, is gone.)

Full runs (``handmimic bench movements --workers 1 ... --config`` with ``ik: {fold_relax_w: 0.2,
fold_relax_miss_mm: 0.5}``, the compiled fit; against main 83443e0's /tmp/s23/base, ``/tmp/s23/cmp.py``):

=====================================  =========  =========  =============================================
pool                                   main       gated      won / lost
=====================================  =========  =========  =============================================
dark 0-19 (``--sequences 20``)         303 / 340  310        +8 (the replay's) / -1 TMR s16 ring 16.2 mm
held-out 20-39 (``--seed 20``)         293 / 340  307        +14 (the replay's) / -0
wall 0-9 (``--background wall``)       139 / 170  144        +6 CH s5, IMR s9, TIM s5, TM s8, TMR s0 s5 /
                                                             -1 R s9 ring 15.5 mm
walloff 3-9 (noise 8, vary-look, ...)  57 / 119   58         +2 TIR s6 s8 / -1 MR s6 middle 15.2 mm
=====================================  =========  =========  =============================================

The fit is compiled where it can be (:mod:`handmimic.hand.fastrelax`: the same minimum, 0.4 ms a call
against SciPy's 9 ms at load 7).

Session 24 (depth helper; IK replay of the 640 recordings against the replay of main c5ad504's defaults, which
gives its verdicts but for three thumb sequences the recordings predate, T s34, TM s6, TM s25), all lose:

==============================================================================  ===========
variant                                                                         won / lost
==============================================================================  ===========
``fold_relax_track_rays`` (fit the trackers' own rays, not the matched pair)     +1 -8
``fold_stereo_track_miss_mm`` 1.5 (the prior's miss factor from those rays)      +2 -7
  the same, the search only (this fit's prior keeps the given rays' factor)      +0 -1
  4.0                                                                            +3 -12
each ray's residual to the distal centre line's last half (DIP + 0.5 (tip -     +2 -10
DIP) to the tip), not to the tip (the tracked point anywhere on the distal's
end; /tmp/depth24/rp3.py, SciPy)
``fold_tip_inset`` 0.1 on every fold (not only the fist's 0.15)                  +3 -5
  0.2                                                                            +6 -12
==============================================================================  ===========

(Losses recurring across variants: IM s4, IMR s14, TIM s1, TIR s28, TIR s32, TMR s33; the recurring win CH s33.)
Where the folded tracked point lies on the finger: ``benchmarks/bench_fold_visible.py`` (the tip itself, on the
finger's centre line ~20 % of the distal back; no silhouette-end model is nearer).

Measured: see the keys' comments in :class:`IKConfig` (off by default).
"""
from __future__ import annotations

import math

import numpy as np

_FAST = [True]  # the fit compiled (hand/fastrelax.py) where it applies; False: SciPy's least_squares


def miss(solver, f: str, rays: dict) -> float:
    """The closest distance (mm) of finger ``f``'s two camera rays: those through the trackers' own
    points where the pipeline gave them (``solver.fold_track_rays``, :func:`handmimic.pipeline.track_rays`),
    else ``rays`` (view -> (origin, unit direction), left camera frame); 0 for fewer than two rays or
    (nearly) parallel ones."""
    from handmimic.hand import ik

    own = solver._track_rays(f)
    r = rays if own is None else own
    if len(r) != 2:
        return 0.0
    lines = []
    for o, d in r.values():
        d = np.asarray(d, float)
        n = float(np.linalg.norm(d))
        if not n > 0:
            return 0.0
        lines.append((np.asarray(o, float), d / n))
    near = ik._rays_nearest(*lines)
    return 0.0 if near is None else float(near[2])


def relax(solver, f: str, rays: dict, w, target, sol, stereo: bool):
    """``sol`` ((aa, mcp, pip) rad, own distance, iters, view, tip) of a fold solve of long finger ``f``
    refined as the module doc says; ``rays`` view -> (origin, direction) in the left camera frame,
    ``w`` the wrist (mm), ``target`` (None, MCP, PIP) rad, ``stereo``: the two-view solve's weighting.
    Returns the refined solution in the same form (the tip that of the solver's current chain), or
    ``sol`` itself when there is nothing to refine (None, no rays)."""
    from scipy.optimize import least_squares

    from handmimic.hand import fastik, fastrelax, ik

    if sol is None:
        return sol
    cfg = solver.config
    wr = cfg.fold_relax_w
    local = solver._rays_to_root(f, rays, w)
    if not local:
        return sol
    if cfg.fold_relax_miss_mm is not None or cfg.fold_relax_sigma_mm is not None:
        m = miss(solver, f, rays)
        if cfg.fold_relax_miss_mm is not None and not m > cfg.fold_relax_miss_mm:
            return sol  # (fold_relax_miss_mm) rays that meet keep the search's answer
        if cfg.fold_relax_sigma_mm is not None:
            wr = 1.0 / (cfg.fold_relax_sigma_mm ** 2 + m * m)  # (fold_relax_sigma_mm) the rays' own error
    lg = solver._long[f]
    wm, wp = solver._fold_gains(f)
    _, tm, tp = target
    if stereo:
        wf = cfg.fold_stereo_mm_per_rad ** 2
        if (cfg.fold_stereo_miss_mm is not None or cfg.fold_stereo_track_miss_mm is not None) and len(local) == 2:
            wf *= solver._fold_miss_weight(local, f)  # (fold_stereo_track_miss_mm: the trackers' rays' miss)
        cap = None if cfg.fold_stereo_cap_mm is None else cfg.fold_stereo_cap_mm
    else:
        wf = cfg.fold_prior_mm_per_rad ** 2
        cap = cfg.ray_cap_mm
    prior = solver._fold_prior_fn(lg, wf, wm, wp, tm, tp)
    fit = local
    if cfg.fold_relax_track_rays:  # (IKConfig.fold_relax_track_rays) the trackers' own two rays, where given
        own = solver._track_rays(f)
        if own is not None:
            fit = solver._rays_to_root(f, own, w) or local
    rays_l = [(np.asarray(o, float), np.asarray(d, float)) for o, d in fit.values()]
    sw = math.sqrt(wr)
    # the default per-angle prior as two smooth residuals (the shares' forms as one, its square root)
    sep = not cfg.fold_prior_sum_share and not cfg.fold_prior_depth_share  # (0 / 0: the per-angle prior itself)
    sm, sp = math.sqrt(wf * wm), math.sqrt(wf * wp)
    q0 = np.asarray(sol[0], float)
    lo = np.array([lg.aa_lo, lg.m_lo, lg.p_lo])
    hi = np.array([lg.aa_hi, lg.m_hi, lg.p_hi])
    if lo[0] == hi[0]:  # the middle finger's abduction is fixed at 0 (eq. 6): no free variable there
        lo[0], hi[0] = lo[0] - 1e-9, hi[0] + 1e-9
    gated = f in getattr(solver, "fold_one_view_rays", ()) or getattr(solver, "_point_rays_f", None) == f
    if gated and cfg.fold_prior is not None and q0[2] <= cfg.fold_prior * lg.p_hi:
        # the next frame's gate (HandSolver._one_view_rays_ok: the previous PIP within the prior's target)
        # must see the side the search chose: a relaxed PIP past it flips this finger between the two-ray
        # fold solve and eq. 7 on its stereo point every other frame (TIM s13's index at w 0.25)
        hi[2] = max(min(hi[2], cfg.fold_prior * lg.p_hi), lo[2] + 1e-9)
    q0 = np.clip(q0, lo, hi)

    def resid(q):
        tip = np.asarray(ik._chain_end(lg, (q[0], q[1], q[2])), float)
        out = []
        for o, d in rays_l:
            v = tip - o
            perp = v - (v @ d) * d
            n = float(np.linalg.norm(perp))
            if cap is not None and n > cap:
                perp = perp * (cap / n)  # the capped distance, as the searches cap it
            out.extend(sw * perp)
        if sep:
            out.extend((sm * (q[1] - tm), sp * (q[2] - tp)))
        else:
            out.append(math.sqrt(max(prior(q[1], q[2]), 0.0)))
        return np.asarray(out)

    if _FAST[0] and sep and cap is None and fastik.enabled():  # (speed: hand/fastrelax.py, the same minimum)
        q, nfev = fastrelax.fit(lg, ik._K, rays_l, sw, sm, sp, tm, tp, q0, lo, hi)
    else:
        try:
            r = least_squares(resid, q0, bounds=(lo, hi), method="trf", max_nfev=60, xtol=1e-6)
        except ValueError:
            return sol
        q, nfev = tuple(float(v) for v in r.x), int(r.nfev)
    tip = ik._chain_end(lg, q)
    own = max(math.sqrt(ik._ray_dist2(tip, ray)) for ray in local.values())
    q, own, its, view = q, own, sol[2] + nfev, sol[3]
    return q, own, min(its, cfg.max_iterations), view, solver._from_root(f, tip, w)
