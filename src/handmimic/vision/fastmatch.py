"""Faster, bit-identical kernels of the §3.2 extraction (speed, issues #3 and #6).

* :func:`match_stack`: ``cv2.matchTemplate(img, t, TM_CCOEFF_NORMED)`` for several templates
  of one size on one image. OpenCV computes TM_CCOEFF_NORMED as the plain cross-correlation
  (the very TM_CCORR result: ``matchTemplate`` runs the same ``crossCorr`` / IPP call for both)
  followed by a normalisation from the image's integral images, in double; each call
  recomputes the integrals. Here the TM_CCORR responses come from cv2 and the normalisation,
  with its arithmetic written out in the same order (OpenCV's ``common_matchTemplate``: the
  window sums ``p0 - p1 - p2 + p3``, the flat-window rule, the 1.125 clamp), runs once for all
  templates. The same float32 values, bit for bit (checked on every window of the TIMR and T
  runs: 8 half-rings x 113 windows, 5 templates x 1484 windows, tests/test_vision_fastmatch.py).
* :func:`stack_peaks`: :func:`handmimic.vision.extract.stack_peaks` (the peaks of each
  response in unconnected regions of its adaptive threshold) as one compiled loop: the same
  regions (8-connected), maxima (the first in raster order among equals), order and sub-pixel
  arithmetic, in double.

Both need numba (``cache=True``: compiled once per machine into ``__pycache__``; the first
call of a fresh cache costs about 2-4 s, later processes load it in ~0.1 s); without numba
(``HAVE_NUMBA`` False) the callers keep their cv2 / NumPy code.
"""

from __future__ import annotations

import math
import threading

import cv2
import numpy as np

from handmimic._numba import HAVE_NUMBA, Switch, jit

__all__ = ["HAVE_NUMBA", "match_stack", "stack_peaks", "enabled"]

_FLT_EPS = 1.1920928955078125e-07  # FLT_EPSILON, as OpenCV's flat-window rule uses it
_SWITCH = Switch()
enabled = _SWITCH.enabled  # are the compiled kernels used (numba present, not switched off)?
use = _SWITCH.use  # switch them on or off (tests and benchmarks compare the two paths)


@jit
def _window_sums(s1, s2, n, inv, h, w):  # pragma: no cover - compiled
    """Each (h, w) window's sum and deviation from the integral images ``s1``, ``s2`` (double) for a
    template of side ``n`` (``inv`` = 1 / n^2), as OpenCV's common_matchTemplate computes them, its
    flat-window rule included: (sums, deviations). Shared by :func:`_normed` and :func:`_normed_sel`."""
    ts = np.empty((h, w))
    sds = np.empty((h, w))
    for i in range(h):
        for j in range(w):
            t = s1[i, j] - s1[i, j + n] - s1[i + n, j] + s1[i + n, j + n]
            q = s2[i, j] - s2[i, j + n] - s2[i + n, j] + s2[i + n, j + n]
            wm2 = t * t
            wm2 *= inv
            diff2 = q - wm2
            if diff2 < 0.0:
                diff2 = 0.0
            lim = 10 * _FLT_EPS * q
            if lim > 0.5:
                lim = 0.5
            ts[i, j] = t
            sds[i, j] = 0.0 if diff2 <= lim else math.sqrt(diff2)
    return ts, sds


@jit
def _normed(cc, s1, s2, tm, tnorm, n, out):  # pragma: no cover - compiled
    """OpenCV's common_matchTemplate for TM_CCOEFF_NORMED, one channel, for the T responses
    ``cc`` (T, h, w) float32 of TM_CCORR at once; ``s1``, ``s2``: the image's integral and
    squared integral (double); ``tm``, ``tnorm``: each template's mean and norm as OpenCV
    computes them; ``n``: the template side. Writes ``out`` (may be ``cc``)."""
    T, h, w = cc.shape
    inv = 1.0 / (n * n)
    # each window's sum and deviation once (the same double arithmetic), then one template's plane
    # at a time in memory order (speed, session 14: the template loop innermost strode across the
    # T planes; the same values)
    ts, sds = _window_sums(s1, s2, n, inv, h, w)
    for k in range(T):
        tmk = tm[k]
        tnk = tnorm[k]
        for i in range(h):
            for j in range(w):
                num = np.float64(cc[k, i, j]) - ts[i, j] * tmk
                den = sds[i, j] * tnk
                a = abs(num)
                if a < den:
                    num = num / den
                elif a < den * 1.125:
                    num = 1.0 if num > 0 else -1.0
                else:
                    num = 0.0
                out[k, i, j] = np.float32(num)
    return out


@jit
def _normed_pixels(cc, s1, s2, tm, tnorm, n, out):  # pragma: no cover - compiled
    """:func:`_normed` as it was before session 14 (the templates innermost), kept for the
    lockstep comparison (``speed14`` switch ``normed_planes`` off)."""
    T, h, w = cc.shape
    inv = 1.0 / (n * n)
    for i in range(h):
        for j in range(w):
            t = s1[i, j] - s1[i, j + n] - s1[i + n, j] + s1[i + n, j + n]
            q = s2[i, j] - s2[i, j + n] - s2[i + n, j] + s2[i + n, j + n]
            wm2 = t * t
            wm2 *= inv
            diff2 = q - wm2
            if diff2 < 0.0:
                diff2 = 0.0
            lim = 10 * _FLT_EPS * q
            if lim > 0.5:
                lim = 0.5
            sd = 0.0 if diff2 <= lim else math.sqrt(diff2)
            for k in range(T):
                num = np.float64(cc[k, i, j]) - t * tm[k]
                den = sd * tnorm[k]
                a = abs(num)
                if a < den:
                    num = num / den
                elif a < den * 1.125:
                    num = 1.0 if num > 0 else -1.0
                else:
                    num = 0.0
                out[k, i, j] = np.float32(num)
    return out


def _normed_sel(cc, s1, s2, tm, tnorm, n, out):  # pragma: no cover - compiled
    """:func:`_normed` with its three-way choice written as selects and compiled with numba's NumPy
    error model (speed, session 22, :mod:`handmimic.vision.speed22` ``normed_select``): Python's
    error model puts a zero test before every division, and that branch kept the planes' loop from
    being vectorised (the rim's 8 half-ring planes ~35 % faster). The same values: the quotient is
    taken only where ``|num| < den`` (so den > 0, the same division), elsewhere +-1 or 0 as before;
    the quotients computed and not taken (den 0: an infinity or NaN, no exception) are dropped."""
    T, h, w = cc.shape
    inv = 1.0 / (n * n)
    ts, sds = _window_sums(s1, s2, n, inv, h, w)
    for k in range(T):
        tmk = tm[k]
        tnk = tnorm[k]
        for i in range(h):
            for j in range(w):
                num = np.float64(cc[k, i, j]) - ts[i, j] * tmk
                den = sds[i, j] * tnk
                a = abs(num)
                quo = num / den
                sg = 1.0 if num > 0 else -1.0
                out[k, i, j] = np.float32(quo if a < den else (sg if a < den * 1.125 else 0.0))
    return out


_normed_sel = jit(_normed_sel, error_model="numpy")
_SELECT = [True]  # match_stack normalises with _normed_sel (speed22 "normed_select")
_PLANES = [True]  # _normed (one template's plane at a time) rather than _normed_pixels


_TPL: dict = {}  # id(first template) -> (templates, means, norms): OpenCV's template statistics


def _stats(templates):
    key = tuple(id(t) for t in templates)
    v = _TPL.get(key)
    if v is None or any(a is not b for a, b in zip(v[0], templates)):
        if len(_TPL) > 256:
            _TPL.clear()
        n = templates[0].shape[0]
        inv = 1.0 / (n * templates[0].shape[1])
        tm, tn = [], []
        for t in templates:
            mean, sdv = cv2.meanStdDev(t)
            norm = float(sdv[0, 0]) * float(sdv[0, 0])
            tm.append(float(mean[0, 0]))
            # (norm < DBL_EPSILON: OpenCV returns all ones; such a template takes cv2's own path)
            tn.append(math.sqrt(norm) / math.sqrt(inv) if norm >= 2.220446049250313e-16 else -1.0)
        v = (list(templates), np.array(tm), np.array(tn))
        _TPL[key] = v
    return v


_PLANS: dict = {}  # id(templates list) -> (that list, a copy of its items, (means, norms) or None)


def _plan(templates):
    """(means, norms) of :func:`_stats` for a list of square float32-ready templates whose norms
    are all usable, None where match_stack must take cv2's own TM_CCOEFF_NORMED path; cached by
    the list's identity (the Extractor's template lists live as long as their banks), checked
    item by item against the list's current items (speed2: the shape test, the statistics'
    key and the norms' test of every call cost ~10 us each, 15 calls a view-frame)."""
    v = _PLANS.get(id(templates))
    if v is not None and v[0] is templates and len(v[1]) == len(templates) \
            and all(a is b for a, b in zip(v[1], templates)):
        return v[2]
    n = templates[0].shape[0]
    plan = None
    if all(t.shape == (n, n) for t in templates):
        _, tm, tn = _stats(templates)
        if not (tn < 0).any():
            plan = (tm, tn)
    if len(_PLANS) > 256:
        _PLANS.clear()
    _PLANS[id(templates)] = (templates, list(templates), plan)
    return plan


_DFT = [True]  # match_stack's TM_CCORR responses from one shared image DFT where cv2 takes its DFT path
_SPECTRA: dict = {}  # (id(template), DFT rows, cols) -> (the template, its double DFT): _ccorr_dft


def _ccorr_dft(img: np.ndarray, templates, out: np.ndarray) -> bool:
    """``cv2.matchTemplate(img, t, cv2.TM_CCORR, out[k])`` for every template ``t`` (square, n x n,
    float32 like ``img``) at once, the same float32 values, where OpenCV 5.1 computes it with its own
    ``crossCorr`` (speed, session 14): a template whose area is over a quarter of the image's is refused
    by the IPP path, and an image that small is one DFT block. crossCorr's steps are then: the block
    and DFT sizes (``cvRound(4.5 n)``, at least 256 - n + 1, at most the response's side; the DFT size
    ``getOptimalDFTSize(block + n - 1)`` and the block recomputed from it), the image and the
    zero-padded template in double (``cv2.dft`` of their rows that hold data), ``mulSpectrums`` with
    the template's spectrum conjugated, the scaled inverse DFT of the response's rows, its top-left
    corner rounded to float32. Here the image's DFT is taken once for all templates and each
    template's spectrum is kept (the banks' templates live as long as their extractor): bit-equal to
    cv2 on all 2310 such stacks of TIMR / CH s0 (the 30 x 30 windows' 19 px templates) and on random
    sizes (tests/test_speed_s14.py). False (nothing written) where cv2's IPP path or more than one
    block would be taken."""
    H, W = img.shape
    n = templates[0].shape[0]
    if 4 * n * n <= H * W:
        return False
    ch, cw = H - n + 1, W - n + 1
    bw = min(max(round(n * 4.5), 256 - n + 1), cw)
    bh = min(max(round(n * 4.5), 256 - n + 1), ch)
    dw = max(cv2.getOptimalDFTSize(bw + n - 1), 2)
    dh = cv2.getOptimalDFTSize(bh + n - 1)
    if min(dw - n + 1, cw) < cw or min(dh - n + 1, ch) < ch or dh < H or dw < W:
        return False
    buf = np.zeros((dh, dw))
    buf[:H, :W] = img
    spec = cv2.dft(buf, flags=0, nonzeroRows=H)
    if len(_SPECTRA) > 512:
        _SPECTRA.clear()
    for k, t in enumerate(templates):
        key = (id(t), dh, dw)
        v = _SPECTRA.get(key)
        if v is None or v[0] is not t:
            tb = np.zeros((dh, dw))
            tb[:n, :n] = t
            v = _SPECTRA[key] = (t, cv2.dft(tb, flags=0, nonzeroRows=n))
        r = cv2.dft(cv2.mulSpectrums(spec, v[1], 0, conjB=True), flags=cv2.DFT_INVERSE | cv2.DFT_SCALE, nonzeroRows=ch)
        out[k] = r[:ch, :cw]
    return True


def match_stack(img: np.ndarray, templates, out: np.ndarray | None = None) -> np.ndarray:
    """``np.stack([cv2.matchTemplate(img, t, cv2.TM_CCOEFF_NORMED) for t in templates])``, the
    same float32 values: (T, H - n + 1, W - m + 1). ``img``: float32 (H, W); ``templates``:
    float32 arrays of one square size n x n (m = n), each no larger than ``img``; ``out``: an
    optional C-contiguous float32 array of that shape to fill."""
    H, W = img.shape
    n = templates[0].shape[0]
    shape = (len(templates), H - n + 1, W - n + 1)
    if out is None:
        out = np.empty(shape, np.float32)
    plan = _plan(templates) if enabled() and img.dtype == np.float32 else None
    if plan is None:
        for k, t in enumerate(templates):
            cv2.matchTemplate(img, t, cv2.TM_CCOEFF_NORMED, out[k])
        return out
    tm, tn = plan
    sel = _SELECT[0] and _PLANES[0]
    # (normed_select: the TM_CCORR responses into a kept scratch stack, normalised into ``out``: the
    # kernel vectorises only when its input and output are different arrays)
    cc = _scratch(shape) if sel else out
    if not (_DFT[0] and _ccorr_dft(img, templates, cc)):
        for k, t in enumerate(templates):
            cv2.matchTemplate(img, t, cv2.TM_CCORR, cc[k])
    s1, s2 = cv2.integral2(img, sdepth=cv2.CV_64F)
    if sel:
        return _normed_sel(cc, s1, s2, tm, tn, n, out)
    return (_normed if _PLANES[0] else _normed_pixels)(out, s1, s2, tm, tn, n, out)


_TLS = threading.local()  # .scratch: shape -> the float32 stack match_stack's responses go through (normed_select)


def _scratch(shape) -> np.ndarray:
    """A C-contiguous float32 array of ``shape``, kept per shape and per thread (PipelineConfig
    ``parallel_views`` tracks the right view in a second thread); its contents are not kept: only
    :func:`match_stack` writes and reads it, within one call."""
    d = getattr(_TLS, "scratch", None)
    if d is None:
        d = _TLS.scratch = {}
    a = d.get(shape)
    if a is None:
        if len(d) >= 32:
            d.clear()
        a = d[shape] = np.empty(shape, np.float32)
    return a


@jit
def _sub(r, i, j):  # pragma: no cover - compiled
    """extract._subpixel: the parabola vertex through the 3x3 neighbourhood, in double."""
    h, w = r.shape
    dx = 0.0
    dy = 0.0
    if 0 < j < w - 1:
        a = np.float64(r[i, j - 1])
        b = np.float64(r[i, j])
        c = np.float64(r[i, j + 1])
        den = a - 2 * b + c
        if den < 0:
            x = 0.5 * (a - c) / den
            dx = min(0.5, max(-0.5, x))
    if 0 < i < h - 1:
        a = np.float64(r[i - 1, j])
        b = np.float64(r[i, j])
        c = np.float64(r[i + 1, j])
        den = a - 2 * b + c
        if den < 0:
            y = 0.5 * (a - c) / den
            dy = min(0.5, max(-0.5, y))
    return dx, dy


@jit
def _peaks(resps, min_score, rel, k):  # pragma: no cover - compiled
    """extract.stack_peaks as one loop: rows (x, y, score, t)."""
    T, h, w = resps.shape
    out = np.empty((T * max(k, 1), 4))
    no = 0
    lab = np.empty((h, w), np.int32)
    qi = np.empty(h * w, np.int64)
    qj = np.empty(h * w, np.int64)
    rs = np.empty(h * w)
    ri = np.empty(h * w, np.int64)
    rj = np.empty(h * w, np.int64)
    for t in range(T):
        r = resps[t]
        m = r[0, 0]
        mi = 0
        mj = 0
        for i in range(h):
            for j in range(w):
                if r[i, j] > m:
                    m = r[i, j]
                    mi = i
                    mj = j
        md = np.float64(m)
        if not md > min_score:
            continue
        thr = rel * md
        if min_score >= thr:
            thr = min_score
        thr32 = np.float32(thr)
        lab[:, :] = 0
        nreg = 0
        for i0 in range(h):
            for j0 in range(w):
                if lab[i0, j0] != 0 or not r[i0, j0] > thr32:
                    continue
                nreg += 1
                lab[i0, j0] = nreg
                qi[0] = i0
                qj[0] = j0
                head = 0
                tail = 1
                bs = r[i0, j0]
                bi = i0
                bj = j0
                while head < tail:
                    ci = qi[head]
                    cj = qj[head]
                    head += 1
                    v = r[ci, cj]
                    # the region's maximum, the first in raster order among equals
                    if v > bs or (v == bs and (ci < bi or (ci == bi and cj < bj))):
                        bs = v
                        bi = ci
                        bj = cj
                    for di in range(-1, 2):
                        ni = ci + di
                        if ni < 0 or ni >= h:
                            continue
                        for dj in range(-1, 2):
                            nj = cj + dj
                            if nj < 0 or nj >= w or lab[ni, nj] != 0:
                                continue
                            if r[ni, nj] > thr32:
                                lab[ni, nj] = nreg
                                qi[tail] = ni
                                qj[tail] = nj
                                tail += 1
                rs[nreg - 1] = np.float64(bs)
                ri[nreg - 1] = bi
                rj[nreg - 1] = bj
        if nreg == 0:
            continue
        if nreg == 1:  # one region: its maximum is the global one
            dx, dy = _sub(r, mi, mj)
            out[no, 0] = mj + dx
            out[no, 1] = mi + dy
            out[no, 2] = md
            out[no, 3] = t
            no += 1
            continue
        # the k best regions, ordered as Python's sort(reverse=True) of (score, i, j)
        used = np.zeros(nreg, np.bool_)
        for _ in range(min(k, nreg)):
            b = -1
            for g in range(nreg):
                if used[g]:
                    continue
                if b < 0 or rs[g] > rs[b] or (rs[g] == rs[b] and (ri[g] > ri[b] or (ri[g] == ri[b] and rj[g] > rj[b]))):
                    b = g
            used[b] = True
            dx, dy = _sub(r, ri[b], rj[b])
            out[no, 0] = rj[b] + dx
            out[no, 1] = ri[b] + dy
            out[no, 2] = rs[b]
            out[no, 3] = t
            no += 1
    return out[:no]


def stack_peaks(resps: np.ndarray, min_score: float, rel: float, k: int) -> list[tuple[float, float, float, int]]:
    """:func:`handmimic.vision.extract.stack_peaks`, compiled (the same list); requires numba."""
    if not resps.size:
        return []
    return [(x, y, s, int(t)) for x, y, s, t in _peaks(resps, float(min_score), float(rel), int(k)).tolist()]


@jit
def _fall(f, ts, i0, min_contrast):  # pragma: no cover - compiled
    """extract._falling_edge, NaN for None: the same float32 differences and parabola, in the
    same order (a - 2 b + c and 0.5 (a - c) / den in float32, the rest in double)."""
    n = f.shape[0] - i0
    if n < 3:
        return np.nan
    j_min = 0
    vmin = f[i0]
    for j in range(1, n):
        if f[i0 + j] < vmin:
            vmin = f[i0 + j]
            j_min = j
    if j_min < 1 or np.float64(f[i0]) - np.float64(vmin) < min_contrast:
        return np.nan
    k = 0
    gmin = f[i0 + 1] - f[i0]
    for q in range(1, j_min):
        g = f[i0 + q + 1] - f[i0 + q]
        if g < gmin:
            gmin = g
            k = q
    off = 0.0
    if 0 < k < j_min - 1:
        a = f[i0 + k] - f[i0 + k - 1]
        b = gmin
        c = f[i0 + k + 2] - f[i0 + k + 1]
        den = a - np.float32(2.0) * b + c
        if den > 0:
            x = np.float32(0.5) * (a - c) / den
            off = min(0.5, max(-0.5, np.float64(x)))
    step = ts[1] - ts[0]
    return ts[i0] + (k + 0.5 + off) * step


@jit
def _outer(f, ts, n_in, min_contrast):  # pragma: no cover - compiled
    """extract._outer_edge after the sampling: the brightest of the first ``n_in`` samples
    (the first among equals), then the falling edge; NaN for None."""
    i0 = 0
    for i in range(1, n_in):
        if f[i] > f[i0]:
            i0 = i
    return _fall(f, ts, i0, min_contrast)


@jit
def _side(f, ts, lo, hi, rev, min_contrast):  # pragma: no cover - compiled
    """extract._side_edges after the sampling: (left, right) distances, NaN for None."""
    i_max = lo
    for i in range(lo + 1, hi):
        if f[i] > f[i_max]:
            i_max = i
    right = _fall(f, ts, i_max, min_contrast)
    if np.isnan(right):
        return np.nan, np.nan
    left = _fall(f[::-1], rev, f.shape[0] - 1 - i_max, min_contrast)
    if np.isnan(left):
        return np.nan, np.nan
    return -left, right


@jit
def _line_map(c0, c1, d0, d1, ts):  # pragma: no cover - compiled
    """extract._sample_line's map: (1, N, 2) float32 of c + t d, each coordinate the float64
    product t * d then the sum with c (numpy's ``c + ts[:, None] * d``: the same two roundings,
    no fused multiply-add), then rounded to float32 as ``astype`` does."""
    n = ts.shape[0]
    m = np.empty((1, n, 2), np.float32)
    for i in range(n):
        t = ts[i]
        m[0, i, 0] = np.float32(c0 + t * d0)
        m[0, i, 1] = np.float32(c1 + t * d1)
    return m


@jit
def _line_samples(img, c0, c1, d0, d1, ts):  # pragma: no cover - compiled
    """``cv2.remap(img, line_map(c, d, ts), None, INTER_LINEAR, borderMode=BORDER_REPLICATE)[0]``
    for a float32 (H, W) ``img``, the same float32 values (speed, session 14): each point of
    :func:`_line_map`'s map (float64 t d + c, rounded to float32), its cell's corners clamped to
    the image (BORDER_REPLICATE), fx = x - floor(x) and fy likewise in float32, and OpenCV 5.1's
    float32 bilinear step t0 = fma(fx, s1 - s0, s0), t1 = fma(fx, s3 - s2, s2), fma(fy, t1 - t0,
    t0), each fused multiply-add as the exact float64 product plus the addend, rounded to float32
    (bit-equal to cv2.remap on 715k samples of random short lines over random blurred images,
    borders included: tests/test_speed_s14.py)."""
    n = ts.shape[0]
    H, W = img.shape
    f = np.empty(n, np.float32)
    for i in range(n):
        t = ts[i]
        x = np.float32(c0 + t * d0)
        y = np.float32(c1 + t * d1)
        xf = math.floor(x)
        yf = math.floor(y)
        fx = np.float32(x - np.float32(xf))
        fy = np.float32(y - np.float32(yf))
        ix = int(xf)
        iy = int(yf)
        xa = min(max(ix, 0), W - 1)
        xb = min(max(ix + 1, 0), W - 1)
        ya = min(max(iy, 0), H - 1)
        yb = min(max(iy + 1, 0), H - 1)
        s0 = img[ya, xa]
        s1 = img[ya, xb]
        s2 = img[yb, xa]
        s3 = img[yb, xb]
        t0 = np.float32(np.float64(fx) * np.float64(np.float32(s1 - s0)) + np.float64(s0))
        t1 = np.float32(np.float64(fx) * np.float64(np.float32(s3 - s2)) + np.float64(s2))
        f[i] = np.float32(np.float64(fy) * np.float64(np.float32(t1 - t0)) + np.float64(t0))
    return f


@jit
def _outer_at(img, c0, c1, d0, d1, ts, n_in, min_contrast):  # pragma: no cover - compiled
    """:func:`_outer` on the samples of :func:`_line_samples` (one call, speed, session 14)."""
    return _outer(_line_samples(img, c0, c1, d0, d1, ts), ts, n_in, min_contrast)


@jit
def _side_at(img, c0, c1, d0, d1, ts, lo, hi, rev, min_contrast):  # pragma: no cover - compiled
    """:func:`_side` on the samples of :func:`_line_samples` (one call, speed, session 14)."""
    return _side(_line_samples(img, c0, c1, d0, d1, ts), ts, lo, hi, rev, min_contrast)


@jit
def _greedy(resps, k, min_score, sup, planes=False):  # pragma: no cover - compiled
    """Extractor.rim_tips' peak loop without its rim test, compiled (speed, session 14): the
    orientations' maximum map (``resps.max(axis=0)``), then at most ``k`` times its maximum (the
    first in raster order among equals, as cv2.minMaxLoc gives it; from per-row maxima kept up to
    date under the suppression), stopping below ``min_score``, its (2 sup + 1)-square set to -1,
    the best orientation there (the first among equals) and the sub-pixel offsets of the maximum
    map's parabola (inside its border only). Rows (x, y, score, orientation, dx, dy, inside).

    ``planes`` (speed, session 22, :mod:`handmimic.vision.speed22` ``greedy_planes``): the maximum map
    built one orientation's plane at a time in memory order (the orientations innermost strode
    across the 8 planes, as ``_normed`` did before session 14); each pixel's running maximum still
    meets the planes in the order 0 .. T - 1 with the same strict ``>``, so the same values. And a
    row the suppression square crosses is scanned again only where its maximum (the first of its
    value) lies in the square's columns or is <= -1: setting other pixels of the row to -1 can
    neither raise a pixel above it nor put an equal value before it."""
    T, h, w = resps.shape
    best = np.empty((h, w), np.float32)
    if planes:
        for i in range(h):
            for j in range(w):
                best[i, j] = resps[0, i, j]
        for t in range(1, T):
            for i in range(h):
                for j in range(w):
                    v = resps[t, i, j]
                    b = best[i, j]
                    best[i, j] = v if v > b else b  # (a select: vectorised)
    else:
        for i in range(h):
            for j in range(w):
                m = resps[0, i, j]
                for t in range(1, T):
                    v = resps[t, i, j]
                    if v > m:
                        m = v
                best[i, j] = m
    work = best.copy()
    rm = np.empty(h, np.float32)
    rj = np.empty(h, np.int64)
    for i in range(h):
        m = work[i, 0]
        mj = 0
        for j in range(1, w):
            if work[i, j] > m:
                m = work[i, j]
                mj = j
        rm[i] = m
        rj[i] = mj
    out = np.empty((max(k, 0), 7))
    n = 0
    while n < k:
        gi = 0
        gm = rm[0]
        for i in range(1, h):
            if rm[i] > gm:
                gm = rm[i]
                gi = i
        mx = np.float64(gm)
        if mx < min_score:
            break
        y = gi
        x = rj[gi]
        for i in range(max(0, y - sup), min(h, y + sup + 1)):
            for j in range(max(0, x - sup), min(w, x + sup + 1)):
                work[i, j] = -1.0
            if planes and not (x - sup <= rj[i] <= x + sup) and rm[i] > -1.0:
                # (greedy_planes) the row's maximum lies outside the square and above -1: lowering
                # other pixels to -1 leaves it the row's maximum and the first of its value
                continue
            m = work[i, 0]
            mj = 0
            for j in range(1, w):
                if work[i, j] > m:
                    m = work[i, j]
                    mj = j
            rm[i] = m
            rj[i] = mj
        ti = 0
        tv = resps[0, y, x]
        for t in range(1, T):
            if resps[t, y, x] > tv:
                tv = resps[t, y, x]
                ti = t
        dx = 0.0
        dy = 0.0
        inside = 0.0
        if 0 < x < w - 1 and 0 < y < h - 1:
            dx, dy = _sub(best, y, x)
            inside = 1.0
        out[n, 0] = x
        out[n, 1] = y
        out[n, 2] = mx
        out[n, 3] = ti
        out[n, 4] = dx
        out[n, 5] = dy
        out[n, 6] = inside
        n += 1
    return out[:n]


_GREEDY_PLANES = [True]  # _greedy's maximum map plane by plane (speed22 "greedy_planes")


def greedy_peaks(resps: np.ndarray, k: int, min_score: float, sup: int) -> list:
    """:func:`_greedy` for a float32 (T, h, w) stack (h, w >= 1): a list of (x, y, score,
    orientation, dx, dy, inside) with ints x, y, orientation and a bool inside (requires numba)."""
    return [(int(x), int(y), s, int(t), dx, dy, bool(ins))
            for x, y, s, t, dx, dy, ins in _greedy(resps, int(k), float(min_score), int(sup),
                                                     bool(_GREEDY_PLANES[0])).tolist()]


_F32 = np.dtype(np.float32)
_FUSED = [True]  # extract's profiles sampled inside the kernels (tests switch it off to compare)


NO_FUSED = object()  # outer_edge_at / side_edges_at: the fused path does not apply, take cv2's


def _fused_args(img, c, d):
    """(c0, c1, d0, d1) floats where the fused kernels may sample ``img`` along c + t d (the kernels
    on, a float32 2-D image, c and d finite and within 1e6), else None (cv2.remap's own path)."""
    if not (_FUSED[0] and _SWITCH._on and HAVE_NUMBA and img.ndim == 2
            and (img.dtype is _F32 or img.dtype == np.float32)):
        return None
    c0, c1, d0, d1 = float(c[0]), float(c[1]), float(d[0]), float(d[1])
    # (a NaN, an infinity or a far point fails these)
    if -1e6 < c0 < 1e6 and -1e6 < c1 < 1e6 and -1e6 < d0 < 1e6 and -1e6 < d1 < 1e6:
        return c0, c1, d0, d1
    return None


def fused_ok(img: np.ndarray, c: np.ndarray, d: np.ndarray) -> bool:
    """May :func:`outer_edge_at` / :func:`side_edges_at` sample ``img`` along c + t d?"""
    return _fused_args(img, c, d) is not None


def outer_edge_at(img, c, d, ts, n_in: int, min_contrast: float):
    """extract._outer_edge's sampling and tail in one compiled call: t px or None; :data:`NO_FUSED`
    where the fused path does not apply (:func:`_fused_args`)."""
    a = _fused_args(img, c, d)
    if a is None:
        return NO_FUSED
    t = _outer_at(img, a[0], a[1], a[2], a[3], ts, n_in, float(min_contrast))
    return None if t != t else float(t)


def side_edges_at(img, c, n, ts, lo: int, hi: int, rev, min_contrast: float):
    """extract._side_edges' sampling and tail in one compiled call: (left, right) px or None;
    :data:`NO_FUSED` where the fused path does not apply (:func:`_fused_args`)."""
    a = _fused_args(img, c, n)
    if a is None:
        return NO_FUSED
    lft, rgt = _side_at(img, a[0], a[1], a[2], a[3], ts, lo, hi, rev, float(min_contrast))
    return None if lft != lft else (float(lft), float(rgt))


def line_map(c: np.ndarray, d: np.ndarray, ts: np.ndarray) -> np.ndarray:
    """``(c + ts[:, None] * d).astype(np.float32)[None]`` for float64 (2,) ``c``, ``d`` and (N,)
    ``ts``: the same float32 values in one compiled loop (speed2: ~5 us of NumPy temporaries a
    profile line, ~65 lines a view-frame; requires numba)."""
    return _line_map(float(c[0]), float(c[1]), float(d[0]), float(d[1]), ts)


def outer_edge(f: np.ndarray, ts: np.ndarray, n_in: int, min_contrast: float) -> float | None:
    """The compiled tail of :func:`handmimic.vision.extract._outer_edge` (requires numba)."""
    t = _outer(f, ts, n_in, float(min_contrast))
    return None if t != t else float(t)


def side_edges(f: np.ndarray, ts: np.ndarray, lo: int, hi: int, rev: np.ndarray,
               min_contrast: float) -> tuple[float, float] | None:
    """The compiled tail of :func:`handmimic.vision.extract._side_edges` (requires numba)."""
    a, b = _side(f, ts, lo, hi, rev, float(min_contrast))
    return None if a != a else (float(a), float(b))


@jit
def _order(img, mask, q):  # pragma: no cover - compiled
    """The masked histogram's order statistics around numpy's "linear" q-th percentile of the
    uint8 ``img`` where ``mask`` (uint8, non-zero): (a, b, t, n) with the percentile
    a + (b - a) t (t = the virtual index's fraction); n = 0: an empty mask."""
    hist = np.zeros(256, np.int64)
    h, w = img.shape
    for i in range(h):
        for j in range(w):
            if mask[i, j] != 0:
                hist[img[i, j]] += 1
    n = 0
    for v in range(256):
        n += hist[v]
    if n == 0:
        return 0, 0, 0.0, 0
    vi = (n - 1) * (q / 100)
    if vi >= n - 1:
        top = 255
        while hist[top] == 0:
            top -= 1
        return top, top, 0.0, n
    lo = max(0, int(math.floor(vi)))
    t = vi - lo
    # the values at sorted positions lo and lo + 1
    a = -1
    b = -1
    c = 0
    for v in range(256):
        c += hist[v]
        if a < 0 and c > lo:
            a = v
        if c > lo + 1:
            b = v
            break
    return a, b, t, n


@jit
def _fill(crop, mask, q, out):  # pragma: no cover - compiled
    """segment.fill_outside: masked_percentile's float64 arithmetic, the uint8 truncation, and
    the crop copied inside the mask."""
    a, b, t, n = _order(crop, mask, q)
    if t >= 0.5:
        d = np.float64(b - a)
        v = b - d * (1 - t)
    else:
        d = np.float64(b - a)
        v = a + d * t
    f = np.uint8(v)
    h, w = crop.shape
    for i in range(h):
        for j in range(w):
            out[i, j] = crop[i, j] if mask[i, j] != 0 else f
    return out


def fill_outside(crop: np.ndarray, mask: np.ndarray, q: float) -> np.ndarray:
    """:func:`handmimic.vision.segment.fill_outside` (uint8 crop, bool or uint8 mask, not empty),
    compiled: the same image (requires numba)."""
    m = mask.view(np.uint8) if mask.dtype == np.bool_ else mask
    if not m.any():
        raise ValueError("masked_percentile: the mask is empty")
    return _fill(crop, m, float(q), np.empty(crop.shape, np.uint8))


def percentile_f32(img: np.ndarray, mask: np.ndarray, q: float) -> np.float32:
    """``np.percentile(img.astype(np.float32)[mask], q)`` for a uint8 ``img`` and a bool mask
    (not empty), ``q`` a Python number: numpy's float32 arithmetic (the weak-scalar lerp
    a + (b - a) t, from t >= 0.5 on b - (b - a)(1 - t), each product rounded to float32), from
    the masked histogram (requires numba)."""
    m = mask.view(np.uint8) if mask.dtype == np.bool_ else mask
    a, b, t, n = _order(img, m, float(q))
    if n == 0:
        raise ValueError("percentile_f32: the mask is empty")
    a32, b32 = np.float32(a), np.float32(b)
    d = b32 - a32
    if t >= 0.5:
        return np.float32(b32 - d * np.float32(1 - t))
    return np.float32(a32 + d * np.float32(t))


_WARM = [False]


def self_check() -> None:
    """The replayed OpenCV arithmetic checked against this machine's cv2 (another OpenCV build or
    CPU, e.g. one without fused multiply-adds or IPP, may compute remap / matchTemplate otherwise):
    a fixed set of random lines and small stacks; a speed-up whose values differ anywhere is switched
    off (``_FUSED``, ``_DFT``), so the outputs stay cv2's. Called once by :func:`warm` (~2 ms)."""
    rng = np.random.default_rng(1406)
    ok = True
    for _ in range(60):
        h, w = (int(v) for v in rng.integers(6, 60, 2))
        img = cv2.GaussianBlur((rng.random((h, w)) * 255).astype(np.float32), (0, 0), 1.0)
        c = rng.uniform(-4, 1, 2) + rng.random(2) * [w + 6, h + 6]
        d = rng.normal(size=2)
        d /= np.linalg.norm(d)
        ts = np.arange(40) * 0.5 - 8.0
        want = cv2.remap(img, _line_map(float(c[0]), float(c[1]), float(d[0]), float(d[1]), ts), None,
                         cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)[0]
        if not np.array_equal(want, _line_samples(img, float(c[0]), float(c[1]), float(d[0]), float(d[1]), ts)):
            ok = False
            break
    if not ok:
        _FUSED[0] = False
    ok = True
    for n, H, W in ((19, 30, 30), (19, 31, 30), (13, 20, 24), (7, 13, 12)):
        img = cv2.GaussianBlur((rng.random((H, W)) * 255).astype(np.float32), (0, 0), 1.0)
        tpls = [rng.random((n, n)).astype(np.float32) for _ in range(2)]
        out = np.empty((2, H - n + 1, W - n + 1), np.float32)
        if _ccorr_dft(img, tpls, out) and not np.array_equal(
                out, np.stack([cv2.matchTemplate(img, t, cv2.TM_CCORR) for t in tpls])):
            ok = False
            break
    if not ok:
        _DFT[0] = False


def warm() -> None:
    """Load (or, on a fresh cache, compile) every kernel once, on tiny inputs, so that the cost
    (about 0.3-3 s in a new process on the 2-core development machine, more while it is loaded;
    a fresh compile some seconds more) falls on the tracker's construction and not on a frame.
    Cheap after the first call; nothing without numba."""
    if _WARM[0] or not enabled():
        return
    _WARM[0] = True
    img = np.arange(64, dtype=np.float32).reshape(8, 8)
    tpl = np.eye(3, dtype=np.float32)
    match_stack(img, [tpl, tpl[::-1].copy()])
    _PLANES[0] = not _PLANES[0]
    match_stack(img, [tpl, tpl[::-1].copy()])  # (both kernels: tests and benchmarks compare them)
    _PLANES[0] = not _PLANES[0]
    stack_peaks(np.ones((1, 3, 3), np.float32), 0.3, 0.6, 2)
    f = np.linspace(200, 0, 16).astype(np.float32)
    ts = np.arange(16, dtype=np.float64)
    outer_edge(f, ts, 4, 6.0)
    line_map(np.zeros(2), np.ones(2), ts)
    side_edges(f, ts, 2, 6, -ts[::-1], 6.0)
    blk = np.arange(64, dtype=np.float32).reshape(8, 8)
    greedy_peaks(np.stack([blk, blk[::-1]]), 2, 0.3, 1)
    self_check()
    outer_edge_at(blk, np.array([3.0, 3.0]), np.array([1.0, 0.0]), ts, 4, 6.0)
    side_edges_at(blk, np.array([3.0, 3.0]), np.array([1.0, 0.0]), ts, 2, 6, -ts[::-1], 6.0)
    m = np.ones((4, 4), bool)
    grey = np.zeros((6, 6), np.uint8)
    for crop in (grey[:4, :4], grey[:4, :4].copy()):  # a view of a grey frame, and a copy
        fill_outside(crop, m, 90)
        percentile_f32(crop, m, 90)
