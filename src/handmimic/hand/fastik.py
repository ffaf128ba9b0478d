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


# --- the per-frame solvers of hand/ik.py, compiled (issue #4: <= 100 us per hand) --------------------
# Each kernel is the plain-Python method's arithmetic written out in the same order (no fastmath:
# no reassociation, no contraction), so the joints agree to round-off (tests/test_ik_fastsolve.py);
# the Python methods stay the reference (``fastik.use(False)``).

@jit
def _clipf(x, lo, hi):  # pragma: no cover - compiled
    return lo if x < lo else hi if x > hi else x


@jit
def _thumb_fk(q0, q1, q2, q3, L0, L1, L2, cw, sw):  # pragma: no cover - compiled
    """:meth:`handmimic.hand.ik._Thumb.fk` with the Jacobian: tip (3) and its columns (4 x 3)."""
    ct, st = math.cos(q0), math.sin(q0)
    m0, m1, m2 = ct, 0.0, st
    c0, c1, c2 = -cw * st, sw, cw * ct
    s0, s1, s2 = sw * st, cw, -sw * ct
    ca, sa = math.cos(q1), math.sin(q1)
    x0, x1, x2 = ca * m0 + sa * s0, ca * m1 + sa * s1, ca * m2 + sa * s2
    f2 = q2 + q3
    cf1, sf1, cf2, sf2 = math.cos(q2), math.sin(q2), math.cos(f2), math.sin(f2)
    A = L1 * cf1 + L2 * cf2
    B = L1 * sf1 + L2 * sf2
    tip = (L0 * m0 + A * x0 + B * c0, L0 * m1 + A * x1 + B * c1, L0 * m2 + A * x2 + B * c2)
    dm0, dm1, dm2 = -st, 0.0, ct
    ds0, ds1, ds2 = sw * ct, 0.0, sw * st
    dc0, dc1, dc2 = -cw * ct, 0.0, -cw * st
    J = np.empty((4, 3))
    J[0, 0] = L0 * dm0 + A * (ca * dm0 + sa * ds0) + B * dc0
    J[0, 1] = L0 * dm1 + A * (ca * dm1 + sa * ds1) + B * dc1
    J[0, 2] = L0 * dm2 + A * (ca * dm2 + sa * ds2) + B * dc2
    J[1, 0] = A * (-sa * m0 + ca * s0)
    J[1, 1] = A * (-sa * m1 + ca * s1)
    J[1, 2] = A * (-sa * m2 + ca * s2)
    J[2, 0] = -B * x0 + A * c0
    J[2, 1] = -B * x1 + A * c1
    J[2, 2] = -B * x2 + A * c2
    Aip, Bip = -L2 * sf2, L2 * cf2
    J[3, 0] = Aip * x0 + Bip * c0
    J[3, 1] = Aip * x1 + Bip * c1
    J[3, 2] = Aip * x2 + Bip * c2
    return tip, J


@jit
def _thumb_eval(q, L0, L1, L2, cw, sw, has_ray, o, d):  # pragma: no cover - compiled
    """The residual vector's 'tip' (the tip, or with a ray its offset across the ray) and J."""
    tip, J = _thumb_fk(q[0], q[1], q[2], q[3], L0, L1, L2, cw, sw)
    if not has_ray:
        return tip, J
    vx, vy, vz = tip[0] - o[0], tip[1] - o[1], tip[2] - o[2]
    k = vx * d[0] + vy * d[1] + vz * d[2]
    for i in range(4):
        e = J[i, 0] * d[0] + J[i, 1] * d[1] + J[i, 2] * d[2]
        J[i, 0] = J[i, 0] - e * d[0]
        J[i, 1] = J[i, 1] - e * d[1]
        J[i, 2] = J[i, 2] - e * d[2]
    return (vx - k * d[0], vy - k * d[1], vz - k * d[2]), J


@jit
def _thumb_lm(P, p, q0t, st, has_start, has_ray, o, d, has_w, wt):  # pragma: no cover - compiled
    """:meth:`handmimic.hand.ik._Thumb.solve`. ``P``: (L0, L1, L2, cw, sw, lo x4, hi x4, prior, lambda0,
    tol, maxit). Returns (q0, q1, q2, q3, residual, iters)."""
    L0, L1, L2, cw, sw = P[0], P[1], P[2], P[3], P[4]
    lo = P[5:9]
    hi = P[9:13]
    w, lam, tol, maxit = P[13], P[14], P[15], int(P[16])
    q0 = np.empty(4)
    q = np.empty(4)
    for i in range(4):
        q0[i] = _clipf(q0t[i], lo[i], hi[i])
        q[i] = _clipf(st[i], lo[i], hi[i]) if has_start else q0[i]
    wv = np.empty(4)
    for i in range(4):
        wv[i] = wt[i] if has_w else w
    if has_ray:
        px, py, pz = 0.0, 0.0, 0.0
    else:
        px, py, pz = p[0], p[1], p[2]
    tip, J = _thumb_eval(q, L0, L1, L2, cw, sw, has_ray, o, d)
    c0 = ((tip[0] - px) ** 2 + (tip[1] - py) ** 2 + (tip[2] - pz) ** 2
          + wv[0] * (q[0] - q0[0]) ** 2 + wv[1] * (q[1] - q0[1]) ** 2
          + wv[2] * (q[2] - q0[2]) ** 2 + wv[3] * (q[3] - q0[3]) ** 2)
    its = 0
    g = np.empty(4)
    A = np.empty(4)
    free = np.empty(4, np.bool_)
    qn = np.empty(4)
    while its < maxit:
        r0, r1, r2 = tip[0] - px, tip[1] - py, tip[2] - pz
        if r0 * r0 + r1 * r1 + r2 * r2 < 1e-8 and q[0] == q0[0] and q[1] == q0[1] and q[2] == q0[2] \
                and q[3] == q0[3]:
            break
        its += 1
        nfree = 0
        for i in range(4):
            g[i] = J[i, 0] * r0 + J[i, 1] * r1 + J[i, 2] * r2 + wv[i] * (q[i] - q0[i])
            free[i] = not ((q[i] <= lo[i] and g[i] > 0) or (q[i] >= hi[i] and g[i] < 0))
            if free[i]:
                nfree += 1
        if nfree == 0:
            break
        m00 = m11 = m22 = m01 = m02 = m12 = v0 = v1 = v2 = 0.0
        if not has_w:
            a = w + lam
            for i in range(4):
                if free[i]:
                    e0, e1, e2 = J[i, 0], J[i, 1], J[i, 2]
                    gi = g[i]
                    m00 += e0 * e0
                    m11 += e1 * e1
                    m22 += e2 * e2
                    m01 += e0 * e1
                    m02 += e0 * e2
                    m12 += e1 * e2
                    v0 += e0 * gi
                    v1 += e1 * gi
                    v2 += e2 * gi
            m00, m11, m22 = a + m00, a + m11, a + m22
            for i in range(4):
                A[i] = a
        else:
            for i in range(4):
                A[i] = wv[i] + lam
            for i in range(4):
                if free[i]:
                    e0, e1, e2 = J[i, 0], J[i, 1], J[i, 2]
                    gi, ai = g[i], A[i]
                    m00 += e0 * e0 / ai
                    m11 += e1 * e1 / ai
                    m22 += e2 * e2 / ai
                    m01 += e0 * e1 / ai
                    m02 += e0 * e2 / ai
                    m12 += e1 * e2 / ai
                    v0 += e0 * gi / ai
                    v1 += e1 * gi / ai
                    v2 += e2 * gi / ai
            m00, m11, m22 = 1.0 + m00, 1.0 + m11, 1.0 + m22
        k00, k01, k02 = m11 * m22 - m12 * m12, m02 * m12 - m01 * m22, m01 * m12 - m02 * m11
        det = m00 * k00 + m01 * k01 + m02 * k02
        if not det > 1e-300:
            break
        k11, k12, k22 = m00 * m22 - m02 * m02, m01 * m02 - m00 * m12, m00 * m11 - m01 * m01
        y0 = (k00 * v0 + k01 * v1 + k02 * v2) / det
        y1 = (k01 * v0 + k11 * v1 + k12 * v2) / det
        y2 = (k02 * v0 + k12 * v1 + k22 * v2) / det
        big = 0.0
        for i in range(4):
            qn[i] = q[i]
        for i in range(4):
            if free[i]:
                dd = -(g[i] - (J[i, 0] * y0 + J[i, 1] * y1 + J[i, 2] * y2)) / A[i]
                if abs(dd) > big:
                    big = abs(dd)
                qn[i] = _clipf(q[i] + dd, lo[i], hi[i])
        if big < tol:
            break
        tipn, Jn = _thumb_eval(qn, L0, L1, L2, cw, sw, has_ray, o, d)
        cn = ((tipn[0] - px) ** 2 + (tipn[1] - py) ** 2 + (tipn[2] - pz) ** 2
              + wv[0] * (qn[0] - q0[0]) ** 2 + wv[1] * (qn[1] - q0[1]) ** 2
              + wv[2] * (qn[2] - q0[2]) ** 2 + wv[3] * (qn[3] - q0[3]) ** 2)
        if cn <= c0:
            for i in range(4):
                q[i] = qn[i]
            tip, J, c0 = tipn, Jn, cn
            lam = max(lam * 0.1, 1e-9)
        else:
            lam = lam * 10.0 + 1.0
            if lam > 1e8:
                break
    res = math.sqrt((tip[0] - px) ** 2 + (tip[1] - py) ** 2 + (tip[2] - pz) ** 2)
    return q[0], q[1], q[2], q[3], res, max(its, 1)


_Z3 = (0.0, 0.0, 0.0)
_Z4 = (0.0, 0.0, 0.0, 0.0)


def thumb_params(th) -> np.ndarray:
    """The constants of an :class:`handmimic.hand.ik._Thumb` as :func:`thumb_solve`'s array."""
    return np.array([th.L0, th.L1, th.L2, th.cw, th.sw, *th.lo, *th.hi, th.prior, th.lam0, th.tol,
                     float(th.maxit)], dtype=np.float64)


def thumb_solve(P, p, prev, start=None, ray=None, wvec=None):
    """:meth:`handmimic.hand.ik._Thumb.solve` compiled (``P`` from :func:`thumb_params`): (q list, residual, iters)."""
    if ray is not None:
        o, d = ray
        o = (float(o[0]), float(o[1]), float(o[2]))
        d = (float(d[0]), float(d[1]), float(d[2]))
        p = _Z3
    else:
        o = d = _Z3
        p = (float(p[0]), float(p[1]), float(p[2]))
    r = _thumb_lm(P, p, (float(prev[0]), float(prev[1]), float(prev[2]), float(prev[3])),
                  _Z4 if start is None else (float(start[0]), float(start[1]), float(start[2]), float(start[3])),
                  start is not None, ray is not None, o, d, wvec is not None,
                  _Z4 if wvec is None else (float(wvec[0]), float(wvec[1]), float(wvec[2]), float(wvec[3])))
    return [r[0], r[1], r[2], r[3]], r[4], r[5]


@jit
def _long_tip(aa, m, qp, L1, L2, L3, K):  # pragma: no cover - compiled
    F = L1 * math.cos(m) + L2 * math.cos(m + qp) + L3 * math.cos(m + K * qp)
    G = L1 * math.sin(m) + L2 * math.sin(m + qp) + L3 * math.sin(m + K * qp)
    ca, sa = math.cos(aa), math.sin(aa)
    return F * ca, -F * sa, G


@jit
def _ray_cost(t0, t1, t2, q0, q1, q2, o, d, kd, pw, pred, sw, sk):  # pragma: no cover - compiled
    v0, v1, v2 = t0 - o[0], t1 - o[1], t2 - o[2]
    t = kd * (v0 * d[0] + v1 * d[1] + v2 * d[2])
    r0, r1, r2 = v0 - t * d[0], v1 - t * d[1], v2 - t * d[2]
    c = r0 * r0 + r1 * r1 + r2 * r2
    c += (pw[0] * (q0 - pred[0]) ** 2 + pw[1] * (q1 - pred[1]) ** 2 + pw[2] * (q2 - pred[2]) ** 2)
    return c + sw * (q2 - sk * q1) ** 2


@jit
def _long_ray(P, o, d, pred, pw, maxit, sw, sk, depth_w, has_start, st):  # pragma: no cover - compiled
    """:meth:`handmimic.hand.ik._Long.solve_ray`. ``P``: (L1, L2, L3, K, aa_lo, m_lo, p_lo, aa_hi, m_hi,
    p_hi, tol, monotone). Returns (aa, mcp, pip, distance to the ray, iters)."""
    L1, L2, L3, K = P[0], P[1], P[2], P[3]
    lo = P[4:7]
    hi = P[7:10]
    tol, monotone = P[10], P[11] != 0.0
    dx, dy, dz = d[0], d[1], d[2]
    q = np.empty(3)
    for i in range(3):
        q[i] = _clipf(pred[i], lo[i], hi[i])
    its = 0
    kd = 1.0 - math.sqrt(max(depth_w, 0.0))
    t0, t1, t2 = _long_tip(q[0], q[1], q[2], L1, L2, L3, K)
    best = _ray_cost(t0, t1, t2, q[0], q[1], q[2], o, d, kd, pw, pred, sw, sk)
    if has_start:
        s0, s1, s2 = _clipf(st[0], lo[0], hi[0]), _clipf(st[1], lo[1], hi[1]), _clipf(st[2], lo[2], hi[2])
        t0, t1, t2 = _long_tip(s0, s1, s2, L1, L2, L3, K)
        c = _ray_cost(t0, t1, t2, s0, s1, s2, o, d, kd, pw, pred, sw, sk)
        if c < best:
            best = c
            q[0], q[1], q[2] = s0, s1, s2
    for k in range(1, 13):
        t = k / 12.0
        a0, a1, a2 = q[0], lo[1] + t * (hi[1] - lo[1]), lo[2] + t * (hi[2] - lo[2])
        t0, t1, t2 = _long_tip(a0, a1, a2, L1, L2, L3, K)
        c = _ray_cost(t0, t1, t2, a0, a1, a2, o, d, kd, pw, pred, sw, sk)
        if c < best:
            best = c
            q[0], q[1], q[2] = a0, a1, a2
    start_cost = best
    kept_c = best
    kept = q.copy()
    kept_is_q = True
    J = np.empty((3, 3))
    PJ = np.empty((3, 3))
    g = np.empty(3)
    H = np.empty((3, 3))
    free = np.empty(3, np.bool_)
    qn = np.empty(3)

    def fk(q, J):
        aa, m, qp = q[0], q[1], q[2]
        c1, s1 = math.cos(m), math.sin(m)
        c2, s2 = math.cos(m + qp), math.sin(m + qp)
        c3, s3 = math.cos(m + K * qp), math.sin(m + K * qp)
        F = L1 * c1 + L2 * c2 + L3 * c3
        G = L1 * s1 + L2 * s2 + L3 * s3
        ca, sa = math.cos(aa), math.sin(aa)
        dF = -(L2 * s2 + K * L3 * s3)
        dG = L2 * c2 + K * L3 * c3
        J[0, 0], J[0, 1], J[0, 2] = -F * sa, -F * ca, 0.0
        J[1, 0], J[1, 1], J[1, 2] = -G * ca, G * sa, F
        J[2, 0], J[2, 1], J[2, 2] = dF * ca, -dF * sa, dG
        return F * ca, -F * sa, G

    t0, t1, t2 = fk(q, J)
    while its < maxit:
        its += 1
        v0, v1, v2 = t0 - o[0], t1 - o[1], t2 - o[2]
        t = kd * (v0 * dx + v1 * dy + v2 * dz)
        r0, r1, r2 = v0 - t * dx, v1 - t * dy, v2 - t * dz
        for i in range(3):
            t = kd * (J[i, 0] * dx + J[i, 1] * dy + J[i, 2] * dz)
            PJ[i, 0], PJ[i, 1], PJ[i, 2] = J[i, 0] - t * dx, J[i, 1] - t * dy, J[i, 2] - t * dz
        for i in range(3):
            g[i] = PJ[i, 0] * r0 + PJ[i, 1] * r1 + PJ[i, 2] * r2 + pw[i] * (q[i] - pred[i])
            for k in range(3):
                H[i, k] = PJ[i, 0] * PJ[k, 0] + PJ[i, 1] * PJ[k, 1] + PJ[i, 2] * PJ[k, 2] + (pw[i] if i == k else 0.0)
        if sw:
            sv = sw * (q[2] - sk * q[1])
            g[1] -= sk * sv
            g[2] += sv
            H[1, 1] += sw * sk * sk
            H[1, 2] -= sw * sk
            H[2, 1] -= sw * sk
            H[2, 2] += sw
        for i in range(3):
            free[i] = not ((q[i] <= lo[i] and g[i] > 0) or (q[i] >= hi[i] and g[i] < 0))
        # handmimic.hand.ik._solve_spd on the free unknowns: elimination without pivoting
        idx = np.empty(3, np.int64)
        n = 0
        for i in range(3):
            if free[i]:
                idx[n] = i
                n += 1
        step = np.zeros(3)
        if n > 0:
            Am = np.empty((3, 4))
            for a in range(n):
                for b in range(n):
                    Am[a, b] = H[idx[a], idx[b]]
                Am[a, n] = -g[idx[a]]
            ok = True
            for c in range(n):
                piv = Am[c, c]
                if piv <= 1e-15:
                    ok = False
                    break
                for rr in range(c + 1, n):
                    fct = Am[rr, c] / piv
                    if fct:
                        for kk in range(c, n + 1):
                            Am[rr, kk] -= fct * Am[c, kk]
            if ok:
                sol = np.empty(3)
                for rr in range(n - 1, -1, -1):
                    acc = Am[rr, n]
                    for kk in range(rr + 1, n):
                        acc -= Am[rr, kk] * sol[kk]
                    sol[rr] = acc / Am[rr, rr]
                for j in range(n):
                    step[idx[j]] = sol[j]
        big = 0.0
        for i in range(3):
            qn[i] = _clipf(q[i] + step[i], lo[i], hi[i])
            if abs(qn[i] - q[i]) > big:
                big = abs(qn[i] - q[i])
        for i in range(3):
            q[i] = qn[i]
        kept_is_q = False
        t0, t1, t2 = fk(q, J)
        if monotone:
            last = _ray_cost(t0, t1, t2, q[0], q[1], q[2], o, d, kd, pw, pred, sw, sk)
            if last < kept_c:
                kept_c = last
                kept[0], kept[1], kept[2] = q[0], q[1], q[2]
                kept_is_q = True
        if big < tol:
            break
    if monotone and not kept_is_q and _ray_cost(t0, t1, t2, q[0], q[1], q[2], o, d, kd, pw, pred, sw, sk) > start_cost:
        q[0], q[1], q[2] = kept[0], kept[1], kept[2]
        t0, t1, t2 = fk(q, J)
    v0, v1, v2 = t0 - o[0], t1 - o[1], t2 - o[2]
    t = kd * (v0 * dx + v1 * dy + v2 * dz)
    r0, r1, r2 = v0 - t * dx, v1 - t * dy, v2 - t * dz
    return q[0], q[1], q[2], math.sqrt(r0 ** 2 + r1 ** 2 + r2 ** 2), its


def long_params(lg, K) -> np.ndarray:
    """The constants of an :class:`handmimic.hand.ik._Long` as :func:`long_solve_ray`'s array."""
    return np.array([lg.L1, lg.L2, lg.L3, K, lg.aa_lo, lg.m_lo, lg.p_lo, lg.aa_hi, lg.m_hi, lg.p_hi, lg.tol,
                     1.0 if lg.monotone else 0.0], dtype=np.float64)


def _t3(v):
    return (float(v[0]), float(v[1]), float(v[2]))


def long_solve_ray(P, o, d, pred, prior_w, maxit, synergy_w=0.0, synergy_k=1.0, depth_w=0.0, start=None):
    """:meth:`handmimic.hand.ik._Long.solve_ray` compiled (``P`` from :func:`long_params`)."""
    return _long_ray(P, _t3(o), _t3(d), _t3(pred), _t3(prior_w), int(maxit), float(synergy_w), float(synergy_k),
                     float(depth_w), start is not None, _Z3 if start is None else _t3(start))


@jit
def _long_g(q, L1, L2, L3, K):  # pragma: no cover - compiled
    return (L1 * L1 + L2 * L2 + L3 * L3 + 2 * L1 * L2 * math.cos(q) + 2 * L1 * L3 * math.cos(K * q)
            + 2 * L2 * L3 * math.cos((K - 1) * q))


@jit
def _long_exact(P, tq, tt, px, py, pz, rho, aa_prev, m_prev, q_prev):  # pragma: no cover - compiled
    """:meth:`handmimic.hand.ik._Long.solve`. ``P``: :func:`long_params` then (aa_rmin, dmax2, dmin2,
    ftol, maxit); ``tq``, ``tt``: the start table; ``rho``: Python's ``math.hypot(px, py)`` (libm's
    hypot differs from it in the last bit for ~0.6 % of inputs). Returns (aa, mcp, pip, residual, iters)."""
    L1, L2, L3, K = P[0], P[1], P[2], P[3]
    aa_lo, m_lo, p_lo, aa_hi, m_hi, p_hi, tol = P[4], P[5], P[6], P[7], P[8], P[9], P[10]
    aa_rmin, dmax2, dmin2, ftol, maxit = P[12], P[13], P[14], P[15], int(P[16])
    if aa_hi > aa_lo and rho > aa_rmin:
        aa = math.atan2(-py, px) if px >= 0 else math.atan2(py, -px)
        if rho < 2.0 * aa_rmin:
            w = rho / aa_rmin - 1.0
            aa = w * aa + (1.0 - w) * aa_prev
        aac = _clipf(aa, aa_lo, aa_hi)
        clamped = aac != aa
        aa = aac
    else:
        aa = _clipf(aa_prev, aa_lo, aa_hi)
        clamped = False
    ca, sa = math.cos(aa), math.sin(aa)
    r = px * ca - py * sa
    if not clamped:
        r = math.copysign(rho, r)
    z = pz
    d2 = r * r + z * z
    its = 0
    if d2 >= dmax2:
        q = p_lo
    elif d2 <= dmin2:
        q = p_hi
    else:
        lo, hi = p_lo, p_hi
        t = math.sqrt(dmax2 - d2)
        n = tt.shape[0]
        k = min(max(np.searchsorted(tt, t, side="right"), 1), n - 1)
        w = (t - tt[k - 1]) / (tt[k] - tt[k - 1]) if tt[k] > tt[k - 1] else 0.0
        q = tq[k - 1] + w * (tq[k] - tq[k - 1])
        while its < maxit:
            its += 1
            f = _long_g(q, L1, L2, L3, K) - d2
            if abs(f) < ftol:
                break
            if f > 0:
                lo = q
            else:
                hi = q
            df = -2.0 * (L1 * L2 * math.sin(q) + K * L1 * L3 * math.sin(K * q)
                         + (K - 1) * L2 * L3 * math.sin((K - 1) * q))
            qn = q - f / df if df < -1e-9 else 0.5 * (lo + hi)
            if qn < lo or qn > hi:
                qn = 0.5 * (lo + hi)
            step = abs(qn - q)
            q = qn
            if step < tol:
                break
    vx = L1 + L2 * math.cos(q) + L3 * math.cos(K * q)
    vy = L2 * math.sin(q) + L3 * math.sin(K * q)
    m = math.atan2(z, r) - math.atan2(vy, vx)
    if m > math.pi:
        m -= 2 * math.pi
    elif m < -math.pi:
        m += 2 * math.pi
    mc = _clipf(m, m_lo, m_hi)
    if mc != m:
        m = mc
        cm, sm = math.cos(m), math.sin(m)
        for _ in range(max(1, maxit - its)):
            its += 1
            c2, s2 = math.cos(m + q), math.sin(m + q)
            c3, s3 = math.cos(m + K * q), math.sin(m + K * q)
            dx = L1 * cm + L2 * c2 + L3 * c3 - r
            dz = L1 * sm + L2 * s2 + L3 * s3 - z
            jx = -L2 * s2 - K * L3 * s3
            jz = L2 * c2 + K * L3 * c3
            jj = jx * jx + jz * jz
            if jj < 1e-12:
                break
            qn = _clipf(q - (jx * dx + jz * dz) / jj, p_lo, p_hi)
            step = abs(qn - q)
            q = qn
            if step < tol:
                break
        its = min(its, maxit)
    cm, sm = math.cos(m), math.sin(m)
    fx = L1 * cm + L2 * math.cos(m + q) + L3 * math.cos(m + K * q)
    fz = L1 * sm + L2 * math.sin(m + q) + L3 * math.sin(m + K * q)
    res = math.sqrt((fx * ca - px) ** 2 + (-fx * sa - py) ** 2 + (fz - z) ** 2)
    return aa, m, q, res, max(its, 1)


def long_exact_params(lg, K):
    """:func:`long_solve`'s constants of an :class:`handmimic.hand.ik._Long`: (P, tq, tt)."""
    P = np.concatenate([long_params(lg, K), [lg.aa_rmin, lg.dmax2, lg.dmin2, lg.ftol, float(lg.maxit)]])
    return P, np.array(lg._tq, dtype=np.float64), np.array(lg._tt, dtype=np.float64)


def long_solve(Pt, p, prev):
    """:meth:`handmimic.hand.ik._Long.solve` compiled (``Pt`` from :func:`long_exact_params`)."""
    P, tq, tt = Pt
    px, py = float(p[0]), float(p[1])
    return _long_exact(P, tq, tt, px, py, float(p[2]), math.hypot(px, py), float(prev[0]), float(prev[1]),
                       float(prev[2]))


@jit
def _thumb_start(P, q0, q1, q2, q3, o, d):  # pragma: no cover - compiled
    """:meth:`handmimic.hand.ik._Thumb.ray_start`: the index (0: the prediction, k: the k-th diagonal
    point) and that posture."""
    L0, L1, L2, cw, sw = P[0], P[1], P[2], P[3], P[4]
    lo = P[5:9]
    hi = P[9:13]
    best_k = 0
    bd = 0.0
    b0, b1, b2, b3 = q0, q1, q2, q3
    for k in range(0, 9):
        if k == 0:
            a0, a1, a2, a3 = q0, q1, q2, q3
        else:
            a0 = lo[0] + k / 8.0 * (hi[0] - lo[0])
            a1 = q1
            a2 = lo[2] + k / 8.0 * (hi[2] - lo[2])
            a3 = lo[3] + k / 8.0 * (hi[3] - lo[3])
        tip, _ = _thumb_fk(a0, a1, a2, a3, L0, L1, L2, cw, sw)
        vx, vy, vz = tip[0] - o[0], tip[1] - o[1], tip[2] - o[2]
        t = vx * d[0] + vy * d[1] + vz * d[2]
        dq = math.sqrt(max(vx * vx + vy * vy + vz * vz - t * t, 0.0))
        if k == 0 or dq < bd:
            best_k, bd = k, dq
            b0, b1, b2, b3 = a0, a1, a2, a3
    return best_k, b0, b1, b2, b3


def thumb_ray_start(P, qpred, ray):
    """:meth:`handmimic.hand.ik._Thumb.ray_start` compiled (``P`` from :func:`thumb_params`)."""
    o, d = ray
    k, a0, a1, a2, a3 = _thumb_start(P, float(qpred[0]), float(qpred[1]), float(qpred[2]), float(qpred[3]),
                                     _t3(o), _t3(d))
    return qpred if k == 0 else [a0, a1, a2, a3]


_WARM = [False]


def warm(solver) -> None:
    """Load (or, on a fresh cache, compile) every kernel of this module once, through ``solver``'s
    (a :class:`handmimic.hand.ik.HandSolver`) own finger objects and model, so that the cost (20-100 ms
    a kernel from the cache) falls on the solver's construction and not on a frame (as
    :func:`handmimic.vision.fastmatch.warm` does for the tracker). Measured before: ``bench speed``'s
    first repeat, TIMR seed 0, frames 7 and 24 (the first thumb refine, the first fold solve) took
    51 and 44 ms of CPU against a 21-23 ms median. Cheap after the first call; nothing without numba."""
    if _WARM[0] or not enabled():
        return
    _WARM[0] = True
    from handmimic.hand import thumb_hidden as th_mod
    from handmimic.hand.model import HandPose

    th = solver._thumb
    lg = next(iter(solver._long.values()))
    z4 = [0.0, 0.0, 0.0, 0.0]
    ray = ((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    th.solve((30.0, 10.0, 40.0), z4)
    th.solve((30.0, 10.0, 40.0), z4, z4)
    th.solve(None, z4, z4, ray=ray, wvec=(1.0, 1.0, 1.0, 1.0))
    th.ray_start(z4, ray)
    lg.solve((60.0, 0.0, 10.0), (0.0, 0.0, 0.0))
    lg.solve_ray(ray[0], ray[1], (0.0, 0.0, 0.0), (1.0, 1.0, 1.0), 2, 1.0, 1.0)
    lg.solve_ray(ray[0], ray[1], (0.0, 0.0, 0.0), (1.0, 1.0, 1.0), 2, 1.0, 1.0, depth_w=0.02, start=(0.0, 0.0, 0.0))
    fp = solver.model.params.fingers["thumb"]
    loc = thumb_local_grid([[0.0], [0.0], [0.0, 10.0], [0.0]], fp.lengths, fp.twist_deg)
    Q = np.zeros((2, 4))
    S = np.zeros((3 * th_mod._SAMPLES, 3))
    S[:, 2] = 400.0
    occ_s = (S, np.ones(3))
    pose = HandPose.facing_camera(500.0)
    views = [(np.zeros(3), np.zeros(3), np.array([0.0, 0.0, 1.0]), True),
             (np.array([100.0, 0.0, 0.0]), np.array([100.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]), False)]
    loc_ro, Q_ro = loc.copy(), Q.copy()  # thumb_hidden's cached grids are read-only (another signature)
    loc_ro.flags.writeable = False
    Q_ro.flags.writeable = False
    for lc, qq in ((loc, Q), (loc_ro, Q_ro)):
        for q_prev in (None, z4):
            thumb_costs(lc, solver.model, pose, views, occ_s, qq, q_prev, 5.0, th_mod._SAMPLES, th_mod._SIGMA,
                        th_mod._CAP, th_mod._PRIOR)
