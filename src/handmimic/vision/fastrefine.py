"""``Extractor.refine`` as one compiled call (speed, session 15; the same outputs).

:meth:`handmimic.vision.extract.Extractor.refine` (``method="refined"``, ~22 calls a frame) is a
few dozen float64 operations around up to six profile lines (two cross-sections and the outer
edge, twice when the axis turned), each line already sampled and scanned inside the compiled
kernels of :mod:`handmimic.vision.fastmatch` (``_side_at``, ``_outer_at``). Its Python around them
(small NumPy vectors, the line caches, the kernels' argument checks) was ~40 us of a ~45 us call.
:func:`refine_fused` runs the whole of it, the same arithmetic in the same order, in one call:

* the vectors' element-wise NumPy steps written out per coordinate (``c + 0.5 * (a + b) * n`` is
  ``c[i] + (0.5 * (a + b)) * n[i]``; no fused multiply-add: numba does not contract);
* NumPy's 1-D float64 ``dot`` / ``@`` of two 2-vectors (the 2-norm ``_norm`` and the turn's
  cosine), which this machine's BLAS computes as ``fma(x1, y1, x0 * y0)`` (every one of 40k
  random pairs), replayed with LLVM's correctly rounded ``llvm.fma``; :func:`self_check` tries
  that and the plain ``x0 * y0 + x1 * y1`` against NumPy at warm-up and keeps the one that
  matches all (neither: the fused path off, refine's own code runs);
* the profile lines' sample positions (``extract._line``: ``np.arange`` and its fixed indices)
  rebuilt as NumPy's float ``arange`` fills them (``start``, ``start + step``, then
  ``start + i * ((start + step) - start)``, its length ``ceil((stop - start) / step)``).

It applies where refine's own code would take the fused kernels on every line (a float32 2-D
image, ``refine_back_retry_r`` 0 (the default: no retry section), the points and directions
finite within 1e6); else (or on a line where the check fails mid-way: nothing is written then)
refine runs as before. ``_ON`` switches it (tests and ``benchmarks/bench_lockstep.py`` compare).

:func:`candidate_tail` does the same for ``Extractor._candidate`` after its sums over the group's
peaks (kept in Python, in their order): the centroid, the direction (the weighted sum's 2-norm, the
same replayed dot), the outer edge along it and the point one radius behind it (``_CAND``).
"""

from __future__ import annotations

import math

import numpy as np

from handmimic._numba import HAVE_NUMBA, jit
from handmimic.vision import fastmatch

_ON = [True]  # Extractor.refine takes refine_fused (tests switch it off to compare)
_WARM = [False]  # warm() done (self_check run)
_DOT = [1]  # 1: fma(x1, y1, x0 * y0) (this machine's NumPy), 0: x0 * y0 + x1 * y1; -1: off (self_check)

if HAVE_NUMBA:  # pragma: no cover - the intrinsic's codegen
    from llvmlite import ir as _ir
    from numba.core import types as _types
    from numba.extending import intrinsic as _intrinsic

    @_intrinsic
    def _fma(typingctx, a, b, c):
        sig = _types.float64(_types.float64, _types.float64, _types.float64)

        def codegen(context, builder, signature, args):
            dbl = _ir.DoubleType()
            fn = builder.module.declare_intrinsic("llvm.fma", [dbl], _ir.FunctionType(dbl, [dbl, dbl, dbl]))
            return builder.call(fn, args)

        return sig, codegen
else:  # pragma: no cover
    def _fma(a, b, c):
        return a * b + c


@jit
def _dot(x0, x1, y0, y1, mode):  # pragma: no cover - compiled
    if mode == 1:
        return _fma(x1, y1, x0 * y0)
    return x0 * y0 + x1 * y1


@jit
def _arange(start, stop, step):  # pragma: no cover - compiled
    """``np.arange(start, stop, step)`` for float64, the values NumPy's fill gives."""
    n = int(math.ceil((stop - start) / step))
    if n < 0:
        n = 0
    ts = np.empty(n)
    if n > 0:
        ts[0] = start
    if n > 1:
        ts[1] = start + step
        delta = ts[1] - start
        for i in range(2, n):
            ts[i] = start + i * delta
    return ts


@jit
def _ok(c0, c1, d0, d1):  # pragma: no cover - compiled
    """fastmatch._fused_args' range test (a NaN or an infinity fails it)."""
    return -1e6 < c0 < 1e6 and -1e6 < c1 < 1e6 and -1e6 < d0 < 1e6 and -1e6 < d1 < 1e6


@jit
def _side_lines(img, c0, c1, n0, n1, r, mc):  # pragma: no cover - compiled
    """extract._side_edges(img, c, n, r, step=0.5, min_contrast=mc) on the fused path: (ok, left, right),
    left NaN for None."""
    if not _ok(c0, c1, n0, n1):
        return False, np.nan, np.nan
    step = 0.5
    ts = _arange(-2.5 * r, 2.5 * r + step, step)
    ic = 0
    for i in range(1, ts.shape[0]):
        if abs(ts[i]) < abs(ts[ic]):
            ic = i
    w = int(0.4 * r / step)
    rev = np.empty_like(ts)
    m = ts.shape[0]
    for i in range(m):
        rev[i] = -ts[m - 1 - i]
    lo = max(0, ic - w)
    hi = ic + w + 1
    a, b = fastmatch._side_at(img, c0, c1, n0, n1, ts, lo, hi, rev, mc)
    return True, a, b


@jit
def _outer_line(img, c0, c1, d0, d1, r, mc):  # pragma: no cover - compiled
    """extract._outer_edge(img, c, d, r, step=0.5, min_contrast=mc) on the fused path: (ok, t), t NaN
    for None."""
    if not _ok(c0, c1, d0, d1):
        return False, np.nan
    step = 0.5
    ts = _arange(-0.5 * r, 3.0 * r + step, step)
    n_in = 0
    for i in range(ts.shape[0]):
        if ts[i] <= 0.5 * r:
            n_in += 1
    return True, fastmatch._outer_at(img, c0, c1, d0, d1, ts, n_in, mc)


@jit
def _refine(img, c0, c1, d0, d1, R, mc, mode):  # pragma: no cover - compiled
    """Extractor.refine's loop (no retry section): (ok, c0, c1, d0, d1, r) in window coordinates."""
    r = R
    cos50 = math.cos(math.radians(50))
    cos3 = math.cos(math.radians(3))
    for it in range(2):
        n0 = -d1
        n1 = d0
        ok, s0, s1 = _side_lines(img, c0, c1, n0, n1, r, mc)
        if not ok:
            return False, c0, c1, d0, d1, r
        if np.isnan(s0):
            break
        width = s1 - s0
        h = 0.5 * (s0 + s1)
        c0 = c0 + h * n0
        c1 = c1 + h * n1
        k = 1.5 * r
        b0 = c0 - k * d0
        b1 = c1 - k * d1
        ok, t0, t1 = _side_lines(img, b0, b1, n0, n1, r, mc)
        if not ok:
            return False, c0, c1, d0, d1, r
        good = (not np.isnan(t0)) and abs((t1 - t0) - width) < 0.5 * r
        turned = False
        if good:
            hb = 0.5 * (t0 + t1)
            a0 = c0 - (b0 + hb * n0)
            a1 = c1 - (b1 + hb * n1)
            an = math.sqrt(_dot(a0, a1, a0, a1, mode))
            if an > 1e-6 and _dot(a0, a1, d0, d1, mode) / an > cos50:
                turned = _dot(a0, a1, d0, d1, mode) / an < cos3
                d0 = a0 / an
                d1 = a1 / an
        r_loc = min(1.4 * R, max(0.6 * R, 0.5 * width))
        ok, t2 = _outer_line(img, c0, c1, d0, d1, r_loc, mc)
        if not ok:
            return False, c0, c1, d0, d1, r
        if not np.isnan(t2):
            g = t2 - r_loc
            c0 = c0 + g * d0
            c1 = c1 + g * d1
            r = r_loc
        if not turned:
            break
    return True, c0, c1, d0, d1, r


def refine_fused(img, c: np.ndarray, d: np.ndarray, radius: float, min_contrast: float):
    """Extractor.refine's result ((c + nothing) in window px (2,), d (2,), r) for the window image
    ``img``, the candidate's window point ``c`` and direction ``d``; None where the fused path does
    not apply (refine's own code then runs)."""
    if not _WARM[0]:
        warm()  # (the self-check before the first use: an extractor made without a tracker)
    if not (_ON[0] and _DOT[0] >= 0 and fastmatch.enabled() and fastmatch._FUSED[0] and img.ndim == 2
            and img.dtype == np.float32):
        return None
    ok, c0, c1, d0, d1, r = _refine(img, float(c[0]), float(c[1]), float(d[0]), float(d[1]), float(radius),
                                    float(min_contrast), _DOT[0])
    if not ok:
        return None
    return np.array([c0, c1]), np.array([d0, d1]), r


def self_check() -> None:
    """Which 2-vector dot NumPy computes on this machine (:data:`_DOT`; -1: neither replay matches,
    the fused refine off), and the arange replay checked. Called once by ``fastmatch.warm``'s caller."""
    if not HAVE_NUMBA:
        _DOT[0] = -1
        return
    rng = np.random.default_rng(1515)
    xs = rng.normal(size=(400, 4)) * rng.uniform(0.01, 50, size=(400, 1))
    want = np.array([np.array(x[:2]).dot(np.array(x[2:])) for x in xs])
    pick = -1
    for mode in (1, 0):
        got = np.array([_dot(float(x[0]), float(x[1]), float(x[2]), float(x[3]), mode) for x in xs])
        if np.array_equal(got, want):
            pick = mode
            break
    for r in rng.uniform(1.0, 40.0, 50):
        for a, b in ((-0.5 * r, 3.0 * r + 0.5), (-2.5 * r, 2.5 * r + 0.5)):
            if not np.array_equal(_arange(a, b, 0.5), np.arange(a, b, 0.5)):
                pick = -1
    _DOT[0] = pick


def warm() -> None:
    """:func:`self_check` and the kernel loaded once (the tracker's construction, as fastmatch.warm)."""
    if _WARM[0] or not HAVE_NUMBA or not fastmatch.enabled():
        return
    _WARM[0] = True
    self_check()
    img = np.zeros((12, 12), np.float32)
    img[2:10, 3:9] = 200.0
    refine_fused(img, np.array([6.0, 4.0]), np.array([0.0, -1.0]), 3.0, 6.0)
    candidate_tail(img, 12.0, 8.0, 2, 0.1, -0.9, np.zeros(2), 3.0, 6.0)


@jit
def _cand_tail(img, cu, cv, n, vx, vy, nrm_sq_mode, o0, o1, r, mc):  # pragma: no cover - compiled
    """Extractor._candidate after its sums: (ok, centroid u, v, direction d0, d1, point u, v, edge
    found, norm) in image px; ok False where the fused edge test does not apply (the caller's code runs)."""
    cen0 = cu / n
    cen1 = cv / n
    nrm = math.sqrt(_dot(vx, vy, vx, vy, nrm_sq_mode))
    if nrm > 1e-9:
        d0 = vx / nrm
        d1 = vy / nrm
    else:
        d0 = 0.0
        d1 = -1.0
    c0 = cen0 - o0
    c1 = cen1 - o1
    ok, t = _outer_line(img, c0, c1, d0, d1, r, mc)
    if not ok:
        return False, cen0, cen1, d0, d1, c0, c1, False, nrm
    edge = not np.isnan(t)
    if edge:
        g = t - r
        c0 = c0 + g * d0
        c1 = c1 + g * d1
    return True, cen0, cen1, d0, d1, c0 + o0, c1 + o1, edge, nrm


_CAND = [True]  # Extractor._candidate's tail in _cand_tail (tests switch it off to compare)


def candidate_tail(img, cu: float, cv: float, n: int, vx: float, vy: float, o: np.ndarray, r: float, mc: float):
    """:func:`_cand_tail` for Extractor._candidate: (centroid (2,), direction (2,), point (2,), edge found,
    norm), or None where the fused path does not apply."""
    if not _WARM[0]:
        warm()
    if not (_CAND[0] and _DOT[0] >= 0 and fastmatch.enabled() and fastmatch._FUSED[0] and img.ndim == 2
            and img.dtype == np.float32):
        return None
    ok, a0, a1, d0, d1, u0, u1, edge, nrm = _cand_tail(img, float(cu), float(cv), float(n), float(vx), float(vy),
                                                         _DOT[0], float(o[0]), float(o[1]), float(r), float(mc))
    if not ok:
        return None
    return np.array([a0, a1]), np.array([d0, d1]), np.array([u0, u1]), bool(edge), nrm
