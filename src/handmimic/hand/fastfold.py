"""The two-view fold solve's depth search compiled (speed, session 21; issue 6): the same floats as
:meth:`handmimic.hand.ik.HandSolver._solve_fold_stereo`'s Python loop.

``_solve_fold_stereo`` (IKConfig ``fold_stereo_mm_per_rad``: a long finger found folded in both
views, eq. 7's exact posture at points along each camera ray, scored by the other ray's distance and
the fold prior) searches each ray with :func:`handmimic.hand.ik._depth_search`: ~45 points on a 4 mm
grid across the finger's reach of its MCP, then 6 more around the best, each a Python closure around
the compiled :func:`handmimic.hand.fastik.long_solve` (~5 us a point, ~100 points a call, 0.26 ms a
frame on /tmp/pool TIMR CH TMR OH TIM TIR). :func:`search` runs one ray's whole search in one
compiled call with the same IEEE operations in the same order:

* the point ``o + t d`` and ``t = t0 - reach + 4 k`` as the Python expressions (no FMA: numba does
  not contract without fastmath);
* ``rho = math.hypot(px, py)`` as CPython 3.8+ computes it (:func:`py_hypot`, CPython's
  ``vector_norm``: a lossless scaling, an exact square by Dekker's split, a compensated sum and one
  differential correction); libm's ``hypot`` differs from it in the last bit for ~0.6 % of inputs
  (``fastik.long_solve``'s note), so it cannot be numba's ``math.hypot``;
* ``x ** 2`` (a Python float to an int power: C ``pow(x, 2.0)``) as ``math.pow(x, two)`` with ``two``
  a run-time argument, which keeps LLVM from folding it into ``x * x`` (glibc's pow is correctly
  rounded there, so the two agree anyway; the call keeps the Python code's operation);
* (a point with subnormal x, y: the Python loop, see :func:`search`)
* Python's ``min`` / ``max`` of two floats and ``min(range, key=...)``'s first minimum, NaN
  included (a comparison that is False keeps the earlier value).

Equality: :func:`py_hypot` against ``math.hypot`` on 2 M random pairs of the search's magnitudes and
of wide random exponents (tests/test_speed_s21.py, and ``benchmarks/eq_speed21.py``: every
``_solve_fold_stereo`` call of the default pipeline replayed with the switch off on the same
inputs). Used only where numba is present and :mod:`handmimic.hand.fastik` is on (``long_solve``'s
compiled path, the one this loop calls), and only for the fold prior without
``fold_prior_sum_share`` / ``fold_prior_depth_share`` (the default); elsewhere the Python loop runs.
"""

from __future__ import annotations

import math

from handmimic._numba import HAVE_NUMBA, jit

__all__ = ["HAVE_NUMBA", "py_hypot", "search"]

_DBL_MIN = 2.2250738585072014e-308


def _dl_mul_py(x, y):  # pragma: no cover - compiled
    """CPython's ``dl_mul``: ``(z, zz)`` with ``z`` the rounded ``x * y`` and ``zz`` its exact error, by
    Dekker's split (CPython 3.11's; 3.12+ computes it with an fma, the same bits)."""
    t = x * 134217729.0
    xhi = t - (t - x)
    xlo = x - xhi
    t = y * 134217729.0
    yhi = t - (t - y)
    ylo = y - yhi
    p = xhi * yhi
    q = xhi * ylo + xlo * yhi
    z = p + q
    return z, p - z + q + xlo * ylo


def _dl_fast_sum_py(a, b):  # pragma: no cover - compiled
    """CPython's ``dl_fast_sum`` (|a| >= |b|): ``(s, sl)``, the rounded sum and its exact error."""
    s = a + b
    return s, (a - s) + b


_dl_mul = jit(_dl_mul_py)
_dl_fast_sum = jit(_dl_fast_sum_py)


def _py_hypot_py(x, y):  # pragma: no cover - compiled (the Python body is the reference's text)
    """CPython's ``math.hypot(x, y)`` (Modules/mathmodule.c ``math_hypot`` -> ``vector_norm``)."""
    ax = abs(x)
    ay = abs(y)
    found_nan = math.isnan(ax) or math.isnan(ay)
    mx = 0.0
    if ax > mx:
        mx = ax
    if ay > mx:
        mx = ay
    if math.isinf(mx):
        return mx
    if found_nan:
        return math.nan
    if mx == 0.0:
        return mx
    fr, max_e = math.frexp(mx)
    if max_e < -1023:
        # (subnormal: ldexp(1.0, -max_e) would overflow) CPython divides by DBL_MIN and recurses once
        ax = ax / _DBL_MIN
        ay = ay / _DBL_MIN
        mx = mx / _DBL_MIN
        fr, max_e = math.frexp(mx)
        outer = _DBL_MIN
    else:
        outer = 1.0
    scale = math.ldexp(1.0, -max_e)
    csum = 1.0
    frac1 = 0.0
    frac2 = 0.0
    for i in range(2):
        v = ax if i == 0 else ay
        v = v * scale
        z, zz = _dl_mul(v, v)
        csum, sl = _dl_fast_sum(csum, z)
        frac1 += zz
        frac2 += sl
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    z, zz = _dl_mul(-h, h)
    csum, sl = _dl_fast_sum(csum, z)
    frac1 += zz
    frac2 += sl
    v = csum - 1.0 + (frac1 + frac2)
    h += v / (2.0 * h)
    return outer * (h / scale)


py_hypot = jit(_py_hypot_py)


if HAVE_NUMBA:
    from handmimic.hand.fastik import _long_exact
else:  # pragma: no cover - without numba the callers keep the Python loop
    _long_exact = None


def _search_py(P, tq, tt, o, d, other, prev, t0, reach, cap2, wf, wm, wp, tm, tp, wt, pt0, two):
    """One ray's :func:`handmimic.hand.ik._depth_search` of ``_solve_fold_stereo``'s ``score``:
    (cost, aa, mcp, pip, evaluations). ``P, tq, tt``: :func:`handmimic.hand.fastik.long_exact_params`
    of the finger's chain; ``o``, ``d``: the ray (root frame, mm, unit); ``other``: the other view's
    ray (origin, direction as 6 floats); ``prev``: the previous posture (rad); ``cap2``: the other
    ray's cap (mm^2, inf: none); ``wf, wm, wp, tm, tp``: the fold prior's weight, gains and targets;
    ``wt`` < 0: no previous-tip term, else its weight with ``pt0`` the previous tip; ``two``: 2.0.
    Evaluations -1: a point with subnormal coordinates met (:func:`py_hypot` differs from CPython's
    in the last bit there: 5 of 2 M wide random pairs, all subnormal), nothing decided: run the
    Python loop."""
    L1, L2, L3, K = P[0], P[1], P[2], P[3]
    step = 4.0
    n = int(2 * reach / step) + 1
    best_c = 0.0
    best_k = 0
    ba = bm = bp = 0.0
    ka = km = kp = 0.0
    kc = 0.0
    for j in range(n + 6):
        if j < n:
            t = t0 - reach + step * j
        else:
            dt = (-3.0, -2.0, -1.0, 1.0, 2.0, 3.0)[j - n]
            t = (t0 - reach + step * best_k) + dt
        px = o[0] + t * d[0]
        py = o[1] + t * d[1]
        pz = o[2] + t * d[2]
        mx = max(abs(px), abs(py))
        if 0.0 < mx < _DBL_MIN:
            return math.nan, 0.0, 0.0, 0.0, -1  # (subnormal: the caller's Python loop, see py_hypot)
        aa, m, qp, res, _its = _long_exact(P, tq, tt, px, py, pz, py_hypot(px, py), prev[0], prev[1], prev[2])
        F = L1 * math.cos(m) + L2 * math.cos(m + qp) + L3 * math.cos(m + K * qp)
        G = L1 * math.sin(m) + L2 * math.sin(m + qp) + L3 * math.sin(m + K * qp)
        x0 = F * math.cos(aa)
        x1 = -F * math.sin(aa)
        x2 = G
        vx, vy, vz = x0 - other[0], x1 - other[1], x2 - other[2]
        tt_ = vx * other[3] + vy * other[4] + vz * other[5]
        r2 = vx * vx + vy * vy + vz * vz - tt_ * tt_
        if 0.0 > r2:
            r2 = 0.0
        if cap2 < r2:
            r2 = cap2
        c = res * res + r2 + wf * (wm * math.pow(m - tm, two) + wp * math.pow(qp - tp, two))
        if wt >= 0.0:
            c += wt * (math.pow(x0 - pt0[0], two) + math.pow(x1 - pt0[1], two) + math.pow(x2 - pt0[2], two))
        if j == 0 or (j < n and c < best_c):
            best_c, best_k = c, j  # (min(range, key=...): the first minimum)
            ba, bm, bp = aa, m, qp
        if j == n - 1:
            ka, km, kp = ba, bm, bp
            kc = best_c
        if j >= n and c < kc:
            kc = c
            ka, km, kp = aa, m, qp
    return kc, ka, km, kp, n + 6


search = jit(_search_py)
