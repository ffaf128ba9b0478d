"""A folded long finger whose 2-D point in a view is its DIP knuckle, not its tip: that view's ray is
fitted by the model's DIP (``IKConfig.fold_knuckle``, session 17, foldknuckle helper; hook in
:meth:`HandSolver._fold_inset`).

Why. Session 16 (folddip): the tracker's folded point sits on the DIP (its position along the projected
DIP -> tip below 0.4) in ~25 % of the views where the distal phalanx points within ~37 deg of the sight
line (the tip hidden behind the knuckle), 8-14 % otherwise, from the first folded frame; the two views
are nearly independent. The fold solves fit the chain's end (the tip, or a point ``fold_tip_inset`` of
the distal toward the DIP) to every ray, so a view on the DIP pulls the fitted tip forward and the
fold shallow, and forcing the DIP on every view (``fold_tip_inset`` 0.95) wins 7 but loses 32 of 120.

What. ``HandSolver.knuckle_views`` (finger -> the views whose point is the knuckle; set by the caller
before each solve, e.g. the Pipeline from a per-view classifier) makes the two fold solves
(:meth:`HandSolver._solve_fold_stereo`, :meth:`HandSolver._solve_fold`) use, per view, the chain whose
end is the DIP (its distal length times 1 - ``fold_knuckle_inset``; 1: the DIP joint itself) on that
view's ray and the usual chain (tip, or the inset point) on the other view's. The search, the prior and
the gates are those of the two solves; the returned tip is the full chain's. With a knuckle view the
``fold_stereo_miss_mm`` weight takes the hypothesis' own miss (``fold_knuckle_miss``: a DIP ray and a tip
ray always miss each other, which is no disparity error). ``fold_point_rays``' rays through a one-view
fold's stereo point are left alone (``fold_knuckle_point_rays``).

Who names the views. ``fold_knuckle_cls_p``: the IK itself, by a logistic model (``_W`` below) on what it
has: its fold search's costs with each view on the DIP against none, the ray's place along the fold
prior's target posture's DIP -> tip, the previous posture's MCP and distal direction against the sight
line. Per view against the truth (the point's place along the projected true DIP -> tip below 0.4; 12 %
of the folded views), runtime probabilities of the replays below: p > 0.5 precision 0.75 recall 0.35 on
tuning seeds (31.5k views), 0.54 / 0.25 on held-out 20-39 (8.9k); p > 0.7 0.81 / 0.22 and 0.66 / 0.15.
A tracker-side cue (the end's darkness / shape, its place along the finger's column) would set
``HandSolver.knuckle_views`` instead (the Pipeline sets none today).

Measured (IK replay, /tmp/s17/foldknuckle/rp.py = ``eval.ik_replay.replay`` with the views set before
each solve). Recordings: session 15's 487 (the 15 fold and single-finger movements 0-19, CH TIMR TIM TMR
TIR 40-59, CH IMR TIMR TMR 20-39 + TIM 20-26), 153 new ones of the other held-out folds (TI TM TR IM IR
MR TIR 20-39, TIM 27-39), pool_off's 18 (CH IMR TIM TIMR TIR TMR 0-2) and pool_off2's 28 (CH IMR TIMR
TMR 3-9); their replays with main's defaults equal fd5e14f's verdicts on every case (tuning 400: 330,
held-out 240: 191, off 18: 9, off2 28: 14). Changed verdicts confirmed by full runs (render_eval with the
key set: CH s4 s12 s26, MR s5 s31 s32, TI s6, TIM s51, TM s4, TMR s16 s19, TR s20, off2 IMR s7: 13 of 13).
  the truth's views (oracle: the upper bound of a perfect classifier): tuning +19 -0 (CH s7 s12 s59,
    MR s5, R s9, TI s6, TIM s46 s51, TIMR s1 s16 s43, TIR s0 s40 s57, TM s4, TMR s19 s56 s58 s59),
    held-out +16 -2 (CH s26 s33 s38, IM s27, IR s35, MR s26, TI s38, TIM s26 s29 s32, TIMR s24 s27,
    TIR s20, TMR s23 s28 s30; lost MR s31, TI s29), off +2 -0 (CH s0, TIR s2), off2 +3 -0 (CH s6 s9,
    TIMR s9);
  fold_knuckle_cls_p 0.5: tuning +6 -1 (won CH s12, MR s5, TI s6, TIM s51, TM s4, TMR s19; lost TMR s16:
    the left ring at s 0.56, p 0.58, MCP 62 -> 71 against 62), held-out +2 -2 (won CH s26, MR s32; lost
    MR s31, TR s20), off +0 -0, off2 +0 -1 (IMR s7);
  0.4: tuning +9 -3 (lost TIMR s56, TIR s54, TMR s16), held-out (87 of session 15) +3 -0;
  0.6: tuning +5 -0 (CH s12, MR s5, TIM s51, TM s4, TMR s19), held-out +0 -3 (TIMR s38, MR s31, TR s20),
    off +0 -0, off2 +0 -1 (IMR s7).
  With fold_knuckle_point_rays true every setting also lost CH s4 (the DIP fit past the prior's PIP
  target, the next frame's PIP gate refusing the rays: PIP 0 / 94 alternating).
Off: every setting loses on held-out seeds or off2. Cost: the model runs 1 + views extra fold searches per
folded finger: IK replay 1.40 -> 2.22 ms thread CPU a frame (lockstep, CH + TMR s0-5 recordings, p 0.5).
"""
from __future__ import annotations

import math

from handmimic.hand.ik import _chain_end


def solve(solver, solve, f: str, rays: dict, w, target, views, inset):
    """``solve`` (the solver's ``_solve_fold_stereo`` or ``_solve_fold``) of long finger ``f`` with the
    views in ``views`` fitted by the DIP chain and the others by the chain of ``inset`` (None: the tip).
    Returns what ``solve`` returns (the full chain's tip) or None (no ray of ``views``: ``solve``'s own)."""
    local = solver._rays_to_root(f, rays, w)
    if not local:
        return None
    stereo = getattr(solve, "__name__", "") == "_solve_fold_stereo"
    pmin = solver.config.fold_knuckle_cls_p
    if pmin is not None:  # IKConfig.fold_knuckle_cls_p: the views the model names
        pv = probabilities(solver, f, local, w, target, inset, stereo)
        views = set(views) | {v for v, p in pv.items() if p > pmin}
        log = solver.__dict__.get("knuckle_log")
        if log is not None:
            log.append((f, pv))
    if not any(v in views for v in local):
        return None
    got = search(solver, f, local, w, target, views, inset, stereo)
    if got is None:
        return None
    _, q, own, view, tip, its = got
    return q, own, min(its, solver.config.max_iterations), view, tip


def search(solver, f: str, local: dict, w, target, views, inset, stereo: bool):
    """The fold search of :func:`solve` on root-frame rays ``local`` (view -> (o, d)): (cost, q, own,
    view, tip (left camera frame), evaluations) or None. ``views`` empty: the search of
    ``_solve_fold_stereo`` (``stereo``) or ``_solve_fold`` with ``inset``'s chain on every view.

    ``fold_stereo_miss_mm``'s weight (the rays' miss: a disparity error, so the prior weighs more) is, with
    a knuckle view, the miss of this hypothesis: the sum of the two rays' distances from their chain ends
    after a first search at the unweighted prior (``fold_knuckle_miss``; False: the rays' own miss)."""
    cfg = solver.config
    if stereo and len(local) != 2:
        return None
    chains = {v: solver._inset_long(f, cfg.fold_knuckle_inset if v in views else inset) for v in local}
    if not stereo or cfg.fold_stereo_miss_mm is None:
        return _search(solver, f, local, w, target, chains, stereo, 1.0)
    if not (views and cfg.fold_knuckle_miss):
        return _search(solver, f, local, w, target, chains, stereo, solver._fold_miss_weight(local))
    from handmimic.hand.ik import _ray_dist2

    a = cfg.fold_stereo_agree_share
    first = _search(solver, f, local, w, target, chains, stereo, 1.0 if a is None else a)
    if first is None:
        return None
    q = first[1]
    miss = sum(math.sqrt(_ray_dist2(_chain_end(chains[v], q), r)) for v, r in local.items())
    got = _search(solver, f, local, w, target, chains, stereo,
                  (1.0 if a is None else a) + (miss / cfg.fold_stereo_miss_mm) ** 2)
    return None if got is None else got[:5] + (got[5] + first[5],)


def _search(solver, f, local, w, target, chains, stereo, miss_weight):
    from handmimic.hand.ik import _depth_search, _ray_dist2

    cfg = solver.config
    full = solver._long[f]
    wm, wp = solver._fold_gains(f)
    _, tm, tp = target
    prev = solver._prev[f]
    if stereo:
        wf = cfg.fold_stereo_mm_per_rad ** 2 * miss_weight
        if cfg.fold_stereo_own is not None:
            tm, tp = solver._fold_own_centre(f, local, tm, tp, prev)
        if cfg.fold_prior_adapt is not None:
            tm, tp = solver._fold_adapt(f, local, tm, tp, prev)
        cap2 = math.inf if cfg.fold_stereo_cap_mm is None else cfg.fold_stereo_cap_mm ** 2
    else:
        wf = cfg.fold_prior_mm_per_rad ** 2
        cap2 = cfg.ray_cap_mm ** 2
    prior = solver._fold_prior_fn(full, wf, wm, wp, tm, tp)
    wt = cfg.fold_prev_weight
    pt0 = solver._tip_root(f, prev) if wt is not None else None
    best = None
    its = 0
    for view, (o, d) in local.items():
        lg = chains[view]
        others = [(chains[v2], r) for v2, r in local.items() if v2 != view]

        def score(t, o=o, d=d, lg=lg, others=others):
            aa, m, qp, res, _ = lg.solve((o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]), prev)
            q = (aa, m, qp)
            c = res * res + prior(m, qp)
            if stereo:  # the other ray in the search (_solve_fold_stereo), uncapped unless fold_stereo_cap_mm
                for lg2, r in others:
                    c += min(_ray_dist2(_chain_end(lg2, q), r), cap2)
            if wt is not None:
                tip = _chain_end(full, q)
                c += wt * ((tip[0] - pt0[0]) ** 2 + (tip[1] - pt0[1]) ** 2 + (tip[2] - pt0[2]) ** 2)
            return c, q

        reach = lg.L1 + lg.L2 + lg.L3  # (as the two solves: the fitted chain's reach)
        t0 = -(o[0] * d[0] + o[1] * d[1] + o[2] * d[2])
        if t0 - reach <= 0:
            if stereo:
                return None
            continue
        cb, qb, n = _depth_search(score, t0, reach)
        its += n
        if not stereo:  # _solve_fold: the other rays' capped distances choose between the views
            cb += sum(min(_ray_dist2(_chain_end(lg2, qb), r), cap2) for lg2, r in others)
        if best is None or cb < best[0]:
            best = (cb, qb, view)
    if best is None:
        return None
    cost, q, view = best
    own = math.sqrt(max(_ray_dist2(_chain_end(chains[v], q), r) for v, r in local.items())) if stereo else \
        math.sqrt(_ray_dist2(_chain_end(chains[view], q), local[view]))
    return cost, q, own, ("both" if stereo else view), solver._from_root(f, _chain_end(full, q), w), its


# ``IKConfig.fold_knuckle_cls_p``: a logistic model of "this view's folded point is the DIP" (the truth:
# the point's position along the projected true DIP -> tip below 0.4), fitted (Newton, /tmp/s17/foldknuckle/
# lr2.py) on every folded long finger's view of the tuning seeds' fold solves (32.7k views of session 15's
# recordings of the 15 fold / single-finger movements, seeds 0-19 + 40-59; 12 % on the DIP). Features, in
# order: log(1 + c0) - log(1 + c_v), log(1 + c0) - log(1 + c_o), log(1 + c0) (c0 the fold search's cost
# with every view on the tip, c_v with this view on the DIP, c_o with the other view on the DIP; c0 where
# there is no other view), s_t (the ray's place along the fold prior's target posture's DIP -> tip, in
# the plane at unit depth, clipped to [-3, 4]), the previous MCP (deg / 100), cos_p and cos_t (the
# distal phalanx of the previous / target posture against the sight line to its DIP); then the bias.
# AUC 0.846 on those views, 0.827 on held-out seeds 20-39 (11.9k views).
_W = (0.539, -0.509, 0.359, -1.763, 7.345, -0.809, 5.194, -11.585)


def _posture_points(lg, q):
    """(DIP, tip) of chain ``lg`` (its L3 the distal) in its root frame for joints q (rad)."""
    from handmimic.hand.ik import _K

    aa, m, qp = q
    out = []
    for L3 in (0.0, lg.L3):
        F = lg.L1 * math.cos(m) + lg.L2 * math.cos(m + qp) + L3 * math.cos(m + _K * qp)
        G = lg.L1 * math.sin(m) + lg.L2 * math.sin(m + qp) + L3 * math.sin(m + _K * qp)
        out.append((F * math.cos(aa), -F * math.sin(aa), G))
    return out


def _plane(X, o, d):
    v = (X[0] - o[0], X[1] - o[1], X[2] - o[2])
    z = v[0] * d[0] + v[1] * d[1] + v[2] * d[2]
    if not z > 1e-9:
        return None
    return (v[0] / z - d[0], v[1] / z - d[1], v[2] / z - d[2])


def _cos_distal(D, T, o):
    a = (T[0] - D[0], T[1] - D[1], T[2] - D[2])
    b = (D[0] - o[0], D[1] - o[1], D[2] - o[2])
    na = math.sqrt(a[0] ** 2 + a[1] ** 2 + a[2] ** 2)
    nb = math.sqrt(b[0] ** 2 + b[1] ** 2 + b[2] ** 2)
    return (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / (na * nb) if na > 0 and nb > 0 else 0.0


def probabilities(solver, f: str, local: dict, w, target, inset, stereo: bool) -> dict:
    """view -> the model's probability that long finger ``f``'s folded point in that view is its DIP
    (``_W``); {} where a search fails."""
    cfg = solver.config
    full = solver._long[f]
    chains0 = {v: solver._inset_long(f, inset) for v in local}
    mw = solver._fold_miss_weight(local) if stereo and cfg.fold_stereo_miss_mm is not None and len(local) == 2 \
        else 1.0
    h0 = _search(solver, f, local, w, target, chains0, stereo, mw)
    if h0 is None:
        return {}
    cost = {}
    for v in local:
        ch = dict(chains0)
        ch[v] = solver._inset_long(f, cfg.fold_knuckle_inset)
        g = _search(solver, f, local, w, target, ch, stereo, mw)
        if g is None:
            return {}
        cost[v] = max(g[0], 0.0)
    c0 = math.log1p(max(h0[0], 0.0))
    prev = solver._prev[f]
    _, tm, tp = target
    Dp, Tp = _posture_points(full, prev)
    Dt, Tt = _posture_points(full, (prev[0], tm, tp))
    out = {}
    for v, (o, d) in local.items():
        others = [cost[u] for u in local if u != v]
        lo = c0 - math.log1p(others[0]) if others else 0.0
        a, b = _plane(Dt, o, d), _plane(Tt, o, d)
        st = 1.0
        if a is not None and b is not None:
            ab = (b[0] - a[0], b[1] - a[1], b[2] - a[2])
            L2 = ab[0] ** 2 + ab[1] ** 2 + ab[2] ** 2
            if L2 > 1e-12:
                st = -(a[0] * ab[0] + a[1] * ab[1] + a[2] * ab[2]) / L2
        st = min(max(st, -3.0), 4.0)
        x = (c0 - math.log1p(cost[v]), lo, c0, st, math.degrees(prev[1]) / 100.0, _cos_distal(Dp, Tp, o),
             _cos_distal(Dt, Tt, o))
        z = _W[-1] + sum(wi * xi for wi, xi in zip(_W, x))
        out[v] = 1.0 / (1.0 + math.exp(-z)) if z > -50 else 0.0
    return out
