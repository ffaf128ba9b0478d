"""Compiled kernels of the IK stage (speed, issues #4 and #6).

* :func:`thumb_costs`: :func:`handmimic.hand.thumb_hidden._costs_fast` (the cost of each thumb
  posture of :func:`~handmimic.hand.thumb_hidden.refine`'s grids) as one compiled loop over the
  postures: the chains mapped into the camera frame, each view's ray miss of the thumb's body (or
  tip) and the tip's uncovered margin, the prior. The same formulas as the reference
  ``_costs`` (a sample's distance to a ray as the norm of its offset across it; the sight lines'
  distances to the occluders' samples as |w|^2 - (w . d)^2, as ``_uncovered_fast``), so the
  costs agree with both NumPy paths to ~1e-10 (not bit for bit: other operation order;
  tests/test_ik_fast.py).

Measured (CPU ``time.thread_time``, loaded 2-core machine, old and new in the same process): on
the 136 :func:`~handmimic.hand.thumb_hidden.refine` calls of TIMR seeds 0-1 and CH seed 0 (51 of them
replacing the thumb) refine's mean 0.78 -> 0.29 ms per call (p99 2.5 -> 0.86 ms), the posterior
means equal to 1.1e-11 deg / 6.8e-12 mm; the coarse grid's 2560 postures 0.99 -> 0.19 ms (NumPy
``_costs_fast`` against this kernel; the postures as the inner loop, branch-free, so that it
vectorises: the first, per-posture loop took 0.34 ms). ``handmimic bench speed --repeats 3`` (TIMR,
back to back, twice): the ik stage's median 3.23 / 3.36 -> 1.55 / 1.47 ms, cpu median 22.9 / 23.8
-> 21.8 / 21.1 ms; ``bench movements`` rows (17 x seeds 0-2; TR TIR TMR TIMR CH ``--vary-look
--noise 8`` x 2) with the same success and failing parts, numbers equal to <= 4e-6.

Needs numba (``cache=True``, as :mod:`handmimic.vision.fastmatch`: compiled once per machine
into ``__pycache__``); without numba (``HAVE_NUMBA`` False) or switched off by :func:`use`,
the callers keep their NumPy code.
"""

from __future__ import annotations

import math

import numpy as np

from handmimic._numba import HAVE_NUMBA, Switch, jit

__all__ = ["HAVE_NUMBA", "enabled", "use", "thumb_costs"]

_SWITCH = Switch()
enabled = _SWITCH.enabled  # are the compiled kernels used (numba present, not switched off)?
use = _SWITCH.use  # switch them on or off (tests and benchmarks compare the two paths)


def _jit_fm(f):
    # reassociation and contraction only (no nnan / ninf: the kernels compare against inf)
    return jit(f, fastmath={"reassoc", "contract", "nsz", "arcp"})


@_jit_fm
def _thumb_costs(loc, Rm, b, cams, ros, ds, cov, S, rad, ns, Q, qprev, has_prev, r_tip,
                 sigma, cap, prior, cost, tips):  # pragma: no cover - compiled
    """See :func:`thumb_costs`; writes ``cost`` (N,) and ``tips`` (N, 3). The inner loops run over
    the postures (coordinates as rows), branch-free, so that they vectorise."""
    n = loc.shape[0]
    nv = cams.shape[0]
    m = S.shape[0]
    nseg = m // ns
    C = np.empty((3, 3, n))  # (joint MCP / IP / tip, coordinate, posture), camera frame
    for jn in range(3):
        for r in range(3):
            for i in range(n):
                C[jn, r, i] = b[r] + Rm[r, 0] * loc[i, jn + 1, 0] + Rm[r, 1] * loc[i, jn + 1, 1] + Rm[r, 2] * loc[i, jn + 1, 2]
    for i in range(n):
        tips[i, 0] = C[2, 0, i]
        tips[i, 1] = C[2, 1, i]
        tips[i, 2] = C[2, 2, i]
        cost[i] = 0.0
    best = np.empty(n)
    U = np.empty((3, 3, n))  # the joints' offsets across a view's ray
    dx_ = np.empty(n)
    dy_ = np.empty(n)
    dz_ = np.empty(n)
    Ln = np.empty(n)
    gap = np.empty(n)
    p2 = np.empty(n)
    for v in range(nv):
        ox, oy, oz = ros[v, 0], ros[v, 1], ros[v, 2]
        dx, dy, dz = ds[v, 0], ds[v, 1], ds[v, 2]
        j0 = 0 if cov[v] else 2
        for jn in range(j0, 3):
            for i in range(n):
                px, py, pz = C[jn, 0, i] - ox, C[jn, 1, i] - oy, C[jn, 2, i] - oz
                kk = px * dx + py * dy + pz * dz
                U[jn, 0, i] = px - kk * dx
                U[jn, 1, i] = py - kk * dy
                U[jn, 2, i] = pz - kk * dz
        if cov[v]:
            # the offset across the ray is linear along a segment: sample it (MCP -> IP, IP -> tip)
            for i in range(n):
                best[i] = np.inf
            for sg in range(2):
                for k in range(ns):
                    t = k / (ns - 1.0)
                    for i in range(n):
                        ux = U[sg, 0, i] + (U[sg + 1, 0, i] - U[sg, 0, i]) * t
                        uy = U[sg, 1, i] + (U[sg + 1, 1, i] - U[sg, 1, i]) * t
                        uz = U[sg, 2, i] + (U[sg + 1, 2, i] - U[sg, 2, i]) * t
                        best[i] = min(best[i], ux * ux + uy * uy + uz * uz)
            for i in range(n):
                e = min(max(math.sqrt(best[i]) - r_tip, 0.0) / sigma, cap)
                cost[i] += e * e
        else:
            for i in range(n):
                e = min(math.sqrt(U[2, 0, i] ** 2 + U[2, 1, i] ** 2 + U[2, 2, i] ** 2) / sigma, cap)
                cost[i] += e * e
        # the tip's uncovered margin from this camera: the occluders' samples against the sight lines
        cx, cy, cz = cams[v, 0], cams[v, 1], cams[v, 2]
        for i in range(n):
            vx, vy, vz = C[2, 0, i] - cx, C[2, 1, i] - cy, C[2, 2, i] - cz
            L = math.sqrt(vx * vx + vy * vy + vz * vz)
            Ln[i] = L - 1.0
            dx_[i] = vx / L
            dy_[i] = vy / L
            dz_[i] = vz / L
            gap[i] = np.inf
        for sg in range(nseg):
            for i in range(n):
                p2[i] = np.inf
            for k in range(sg * ns, (sg + 1) * ns):
                wx, wy, wz = S[k, 0] - cx, S[k, 1] - cy, S[k, 2] - cz
                w2 = wx * wx + wy * wy + wz * wz
                for i in range(n):
                    kk = wx * dx_[i] + wy * dy_[i] + wz * dz_[i]
                    q = w2 - kk * kk if kk < Ln[i] else np.inf
                    p2[i] = min(p2[i], q)
            rs = rad[sg]
            for i in range(n):
                g = math.sqrt(max(p2[i], 0.0)) - rs
                gap[i] = min(gap[i], g)
        for i in range(n):
            un = min(max(gap[i] + 0.5 * r_tip, 0.0), 50.0)
            cost[i] += (un / sigma) ** 2
    if has_prev:
        dq2 = (prior / sigma) ** 2
        d2r = math.pi / 180.0
        for i in range(n):
            s = 0.0
            for c in range(4):
                x = (Q[i, c] - qprev[c]) * d2r
                s += x * x
            cost[i] += dq2 * s


def thumb_costs(loc, model, pose, views, occ_s, Q, q_prev, r_tip, samples, sigma, cap, prior):
    """:func:`handmimic.hand.thumb_hidden._costs_fast` compiled: the cost (N,) of each posture
    ``Q`` (N, 4 deg) whose chains in the thumb's root frame are ``loc`` (N, 4, 3 mm), and its tip
    (N, 3 mm, camera frame). ``views``: (camera centre, ray origin, unit direction, covered) per
    view; ``occ_s``: the occluders' samples (M, 3) and segment radii (M / samples,);
    ``samples``, ``sigma``, ``cap``, ``prior``: thumb_hidden's ``_SAMPLES``, ``_SIGMA``, ``_CAP``,
    ``_PRIOR``."""
    o, A = model.root_frame("thumb")
    Rm = np.ascontiguousarray(pose.R @ A, dtype=np.float64)
    b = np.ascontiguousarray(pose.R @ o + pose.t, dtype=np.float64)
    cams = np.array([np.asarray(v[0], float) for v in views], dtype=np.float64).reshape(-1, 3)
    ros = np.array([np.asarray(v[1], float) for v in views], dtype=np.float64).reshape(-1, 3)
    ds = np.array([np.asarray(v[2], float) for v in views], dtype=np.float64).reshape(-1, 3)
    cov = np.array([bool(v[3]) for v in views], dtype=np.bool_)
    S = np.ascontiguousarray(occ_s[0], dtype=np.float64)
    rad = np.ascontiguousarray(occ_s[1], dtype=np.float64)
    has_prev = q_prev is not None
    qp = np.asarray(q_prev if has_prev else np.zeros(4), dtype=np.float64)
    n = len(loc)
    cost = np.empty(n)
    tips = np.empty((n, 3))
    _thumb_costs(np.ascontiguousarray(loc, dtype=np.float64), Rm, b, cams, ros, ds, cov, S, rad, int(samples),
                 np.ascontiguousarray(Q, dtype=np.float64), qp, has_prev, float(r_tip), float(sigma),
                 float(cap), float(prior), cost, tips)
    return cost, tips


@jit
def _local_grid(tm, a, f1, ip, L, cw, sw, out):  # pragma: no cover - compiled
    """See :func:`thumb_local_grid`; writes ``out`` (N, 4, 3)."""
    i = 0
    for i0 in range(tm.shape[0]):
        ct, st = math.cos(tm[i0]), math.sin(tm[i0])
        m0, m1, m2 = ct, 0.0, st
        c0, c1, c2 = cw * -st, sw, cw * ct
        s0, s1, s2 = c1 * m2 - c2 * m1, c2 * m0 - c0 * m2, c0 * m1 - c1 * m0  # c x m
        for i1 in range(a.shape[0]):
            ca, sa = math.cos(a[i1]), math.sin(a[i1])
            x0, x1, x2 = ca * m0 + sa * s0, ca * m1 + sa * s1, ca * m2 + sa * s2
            for i2 in range(f1.shape[0]):
                cf, sf = math.cos(f1[i2]), math.sin(f1[i2])
                p10, p11, p12 = L[0] * m0, L[0] * m1, L[0] * m2
                p20 = p10 + L[1] * (cf * x0 + sf * c0)
                p21 = p11 + L[1] * (cf * x1 + sf * c1)
                p22 = p12 + L[1] * (cf * x2 + sf * c2)
                for i3 in range(ip.shape[0]):
                    f2 = f1[i2] + ip[i3]
                    c2f, s2f = math.cos(f2), math.sin(f2)
                    out[i, 0, 0] = 0.0
                    out[i, 0, 1] = 0.0
                    out[i, 0, 2] = 0.0
                    out[i, 1, 0] = p10
                    out[i, 1, 1] = p11
                    out[i, 1, 2] = p12
                    out[i, 2, 0] = p20
                    out[i, 2, 1] = p21
                    out[i, 2, 2] = p22
                    out[i, 3, 0] = p20 + L[2] * (c2f * x0 + s2f * c0)
                    out[i, 3, 1] = p21 + L[2] * (c2f * x1 + s2f * c1)
                    out[i, 3, 2] = p22 + L[2] * (c2f * x2 + s2f * c2)
                    i += 1


def thumb_local_grid(axes, lengths, twist_deg) -> np.ndarray:
    """:func:`handmimic.hand.thumb_hidden._thumb_local_grid` compiled: the thumb's chains (N, 4, 3 mm,
    its root frame) of the product grid of ``axes`` (TM-FE, MCP-AA, MCP-FE, IP-FE values, deg;
    ``np.meshgrid(..., indexing="ij")`` order), for phalanx ``lengths`` (3 mm) and ``twist_deg``."""
    tm, a, f1, ip = (np.ascontiguousarray(np.radians(np.asarray(x, float))) for x in axes)
    tw = math.radians(float(twist_deg))
    out = np.empty((len(tm) * len(a) * len(f1) * len(ip), 4, 3))
    _local_grid(tm, a, f1, ip, np.asarray(lengths, dtype=np.float64), math.cos(tw), math.sin(tw), out)
    return out
