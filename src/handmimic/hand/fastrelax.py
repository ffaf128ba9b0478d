"""The fold relax's least-squares fit compiled (``IKConfig.fold_relax_w``, hand/fold_relax.py; issue 6's
speed): a small bounded Levenberg-Marquardt loop in numba over the 3 joints (MCP abduction, MCP, PIP).

:func:`handmimic.hand.fold_relax.relax` minimises

    sum_v |sw P_v (tip(q) - o_v)|^2 + (sm (MCP - tm))^2 + (sp (PIP - tp))^2

(P_v = I - d_v d_v^T the projection across view v's ray, tip(q) the chain's end of
:func:`handmimic.hand.ik._chain_end`, DIP = K x PIP) within eq. 6's limits, with scipy's
``least_squares`` (trf, Python residuals: 2.4-3.1 ms a call). :func:`fit` minimises the same cost from
the same start with analytic derivatives of the chain's end, an active set for the limits (a joint at
its limit whose gradient points outward is held there) and Marquardt's damping; it stops where the
step is below 1e-12 rad or the cost stops falling. It reaches the same minimum (not the same floats:
SciPy stops at its own ``xtol`` 1e-6): tests/test_ik_fold_relax.py compares the two on random folds
and wrong rays. Used where numba is present and :mod:`handmimic.hand.fastik` is on, for the per-angle
prior (no ``fold_prior_sum_share`` / ``fold_prior_depth_share``) and uncapped rays (the two-view
solve's ``fold_stereo_cap_mm`` None, the default); elsewhere SciPy runs.
"""

from __future__ import annotations

import math

import numpy as np

from handmimic._numba import HAVE_NUMBA, jit

__all__ = ["HAVE_NUMBA", "fit"]


def _cost_grad(L1, L2, L3, K, rays, sw, sm, sp, tm, tp, a, m, p, J, r):
    """The residuals ``r`` (n) and their Jacobian ``J`` (n, 3) at (a, m, p); returns the cost sum r^2."""
    F = L1 * math.cos(m) + L2 * math.cos(m + p) + L3 * math.cos(m + K * p)
    G = L1 * math.sin(m) + L2 * math.sin(m + p) + L3 * math.sin(m + K * p)
    Fp = -(L2 * math.sin(m + p) + K * L3 * math.sin(m + K * p))
    Gp = L2 * math.cos(m + p) + K * L3 * math.cos(m + K * p)
    ca, sa = math.cos(a), math.sin(a)
    tip = (F * ca, -F * sa, G)
    dt = ((-F * sa, -F * ca, 0.0), (-G * ca, G * sa, F), (Fp * ca, -Fp * sa, Gp))  # d tip / d (a, m, p)
    n = rays.shape[0]
    c = 0.0
    for v in range(n):
        ox, oy, oz, dx, dy, dz = rays[v, 0], rays[v, 1], rays[v, 2], rays[v, 3], rays[v, 4], rays[v, 5]
        vx, vy, vz = tip[0] - ox, tip[1] - oy, tip[2] - oz
        t = vx * dx + vy * dy + vz * dz
        px, py, pz = vx - t * dx, vy - t * dy, vz - t * dz
        r[3 * v], r[3 * v + 1], r[3 * v + 2] = sw * px, sw * py, sw * pz
        c += r[3 * v] ** 2 + r[3 * v + 1] ** 2 + r[3 * v + 2] ** 2
        for k in range(3):
            gx, gy, gz = dt[k]
            s = gx * dx + gy * dy + gz * dz
            J[3 * v, k] = sw * (gx - s * dx)
            J[3 * v + 1, k] = sw * (gy - s * dy)
            J[3 * v + 2, k] = sw * (gz - s * dz)
    i = 3 * n
    r[i], r[i + 1] = sm * (m - tm), sp * (p - tp)
    J[i, 0], J[i, 1], J[i, 2] = 0.0, sm, 0.0
    J[i + 1, 0], J[i + 1, 1], J[i + 1, 2] = 0.0, 0.0, sp
    return c + r[i] ** 2 + r[i + 1] ** 2


_cost_grad_c = jit(_cost_grad)


def _fit_py(L1, L2, L3, K, rays, sw, sm, sp, tm, tp, q0, lo, hi, max_iter):
    """The bounded LM fit (module doc): (a, m, p, evaluations)."""
    n = rays.shape[0] * 3 + 2
    J = np.zeros((n, 3))
    r = np.zeros(n)
    Jn = np.zeros((n, 3))
    rn = np.zeros(n)
    q = np.empty(3)
    for k in range(3):
        q[k] = min(max(q0[k], lo[k]), hi[k])
    c = _cost_grad_c(L1, L2, L3, K, rays, sw, sm, sp, tm, tp, q[0], q[1], q[2], J, r)
    evals = 1
    lam = -1.0
    A = np.zeros((3, 3))
    g = np.zeros(3)
    for _ in range(max_iter):
        for i in range(3):
            s = 0.0
            for j in range(n):
                s += J[j, i] * r[j]
            g[i] = s
            for k in range(3):
                s = 0.0
                for j in range(n):
                    s += J[j, i] * J[j, k]
                A[i, k] = s
        if lam < 0.0:
            lam = 1e-3 * max(A[0, 0], A[1, 1], A[2, 2])
        free = np.ones(3, dtype=np.bool_)
        for i in range(3):
            if hi[i] - lo[i] < 1e-6:
                free[i] = False  # (the middle finger's fixed abduction)
            elif q[i] <= lo[i] and g[i] > 0.0:
                free[i] = False  # at its limit, the cost falling outward
            elif q[i] >= hi[i] and g[i] < 0.0:
                free[i] = False
        done = False
        accepted = False
        for _t in range(30):
            # (A + lam diag A) dq = -g on the free joints (Cholesky of a 3 x 3)
            M = np.zeros((3, 3))
            b = np.zeros(3)
            for i in range(3):
                for k in range(3):
                    M[i, k] = A[i, k] if (free[i] and free[k]) else 0.0
                M[i, i] = M[i, i] + lam * max(A[i, i], 1e-12) if free[i] else 1.0
                b[i] = -g[i] if free[i] else 0.0
            Lc = np.zeros((3, 3))
            ok = True
            for i in range(3):
                for k in range(i + 1):
                    s = M[i, k]
                    for j in range(k):
                        s -= Lc[i, j] * Lc[k, j]
                    if i == k:
                        if not s > 0.0:
                            ok = False
                            break
                        Lc[i, i] = math.sqrt(s)
                    else:
                        Lc[i, k] = s / Lc[k, k]
                if not ok:
                    break
            if not ok:
                lam *= 10.0
                continue
            y = np.zeros(3)
            for i in range(3):
                s = b[i]
                for j in range(i):
                    s -= Lc[i, j] * y[j]
                y[i] = s / Lc[i, i]
            dq = np.zeros(3)
            for i in range(2, -1, -1):
                s = y[i]
                for j in range(i + 1, 3):
                    s -= Lc[j, i] * dq[j]
                dq[i] = s / Lc[i, i]
            qn = np.empty(3)
            step = 0.0
            for i in range(3):
                qn[i] = min(max(q[i] + dq[i], lo[i]), hi[i]) if free[i] else q[i]
                step = max(step, abs(qn[i] - q[i]))
            if step < 1e-12:
                done = True
                break
            cn = _cost_grad_c(L1, L2, L3, K, rays, sw, sm, sp, tm, tp, qn[0], qn[1], qn[2], Jn, rn)
            evals += 1
            if cn < c:
                falls = c - cn
                for i in range(3):
                    q[i] = qn[i]
                for j in range(n):
                    r[j] = rn[j]
                    for k in range(3):
                        J[j, k] = Jn[j, k]
                c = cn
                lam = max(lam * 0.3, 1e-12)
                accepted = True
                if falls <= 1e-14 * (1.0 + c) or step < 1e-10:
                    done = True
                break
            lam *= 10.0
        if done or not accepted:
            break
    return q[0], q[1], q[2], evals


_fit_c = jit(_fit_py)


def fit(lg, K: float, rays, sw: float, sm: float, sp: float, tm: float, tp: float, q0, lo, hi,
        compiled: bool = True, max_iter: int = 100):
    """The fit of the module doc for chain ``lg`` (L1, L2, L3 mm), ``rays`` [(origin (3,), unit direction
    (3,))] in its root frame, weights ``sw`` (per mm), ``sm``, ``sp`` (mm per rad), the targets (rad), the
    start ``q0`` and limits ``lo``, ``hi`` (3,) rad: ((a, m, p) rad, evaluations). ``compiled`` False:
    the same loop in Python (tests)."""
    R = np.array([[o[0], o[1], o[2], d[0], d[1], d[2]] for o, d in rays], float).reshape(-1, 6)
    f = _fit_c if compiled else _fit_py
    a, m, p, n = f(float(lg.L1), float(lg.L2), float(lg.L3), float(K), R, float(sw), float(sm), float(sp),
                   float(tm), float(tp), np.asarray(q0, float), np.asarray(lo, float), np.asarray(hi, float),
                   int(max_iter))
    return (float(a), float(m), float(p)), int(n)
