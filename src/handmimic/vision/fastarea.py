"""``cv2.resize(img, None, fx=s, fy=s, interpolation=cv2.INTER_AREA)`` of a one-channel uint8 window at a
non-integer shrink, compiled (speed, session 22, :mod:`handmimic.vision.speed22` ``area_resize``; the
same pixels bit for bit).

``Extractor.extract_crop`` shrinks each finger window so the tip radius is ``work_radius_px`` (§3.2's
search at a fixed template size): s = min(6 / r, 32 / side), 0.49 for a 12.2 px tip in a 62 px window,
so 1 / s is not an integer and OpenCV takes its general area resampling (``resizeArea_``, not
``resizeAreaFast``): 20-60 us a call (~22 calls a frame; its scalar loop scatters each source pixel into
the output row, and it builds two weight tables a call). Here the tables are kept per window shape and
factor and the horizontal pass runs over all source rows at once (~35 % less a call on repeated windows;
in the pipeline's lockstep extract_crop 6.04 -> 5.82 ms a frame). OpenCV's steps, written out here in the
same order and precision (``imgproc/src/resize.cpp``: ``computeResizeAreaTab`` and ``ResizeArea_Invoker``
with T = uchar, WT = float):

* the output size ``cvRound(W * s)`` x ``cvRound(H * s)`` (the input's own size: cv2 copies it); scale
  = 1 / s (double);
* per output column (row) ``dx``: fsx1 = dx scale, fsx2 = fsx1 + scale, cellWidth = min(scale,
  W - fsx1), sx1 = ceil(fsx1), sx2 = min(floor(fsx2), W - 1), sx1 = min(sx1, sx2); the weights
  (float32 of the double quotients): the partial left pixel (sx1 - fsx1) / cellWidth where that is
  > 1e-3, 1 / cellWidth for each whole pixel sx1 .. sx2 - 1, the partial right pixel
  min(fsx2 - sx2, 1, cellWidth) / cellWidth where fsx2 - sx2 > 1e-3;
* for each (source row sy, weight beta) of the row table in order: buf = 0, buf[dx] += S[sx] * alpha
  over the column table in order (float32); the first row of an output row sets sum = beta * buf,
  each next one adds beta * buf; the output pixel is saturate_cast<uchar>(sum): round half to even,
  clamped to 0..255.

numba compiles float32 arithmetic as float32 and does not contract a * b + c into a fused multiply-add,
so each operation rounds as OpenCV's scalar C++ does. :func:`resize_area` falls back to cv2 for
anything else (an integer shrink, which OpenCV takes by its fast path; an enlargement; another dtype or
channel count; numba absent or the switch off). :func:`self_check` compares it with cv2 on random
windows at the tracker's first use and switches it off where this machine's cv2 differs.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from handmimic._numba import HAVE_NUMBA, jit

_ON = [True]  # speed22 "area_resize"
_CHECKED = [False]  # self_check run (and passed, else _OK False)
_OK = [True]
_DBL_EPS = 2.220446049250313e-16
_TABS: dict = {}  # (src side, dst side, scale) -> (si, di, alpha) tables
_ARGS: dict = {}  # (shape, fx, fy) -> _area's table arguments, () where cv2 runs


def _cv_round(x: float) -> int:
    """OpenCV's cvRound of a double (round half to even, as lrint in the default mode)."""
    return int(round(x))


def _tab(ssize: int, dsize: int, scale: float):
    """computeResizeAreaTab (cn = 1): (source index, destination index, float32 weight) arrays."""
    key = (ssize, dsize, scale)
    v = _TABS.get(key)
    if v is not None:
        return v
    si, di, al = [], [], []
    for dx in range(dsize):
        fsx1 = dx * scale
        fsx2 = fsx1 + scale
        cell = min(scale, ssize - fsx1)
        sx1, sx2 = math.ceil(fsx1), math.floor(fsx2)
        sx2 = min(sx2, ssize - 1)
        sx1 = min(sx1, sx2)
        if sx1 - fsx1 > 1e-3:
            di.append(dx)
            si.append(sx1 - 1)
            al.append((sx1 - fsx1) / cell)
        for sx in range(sx1, sx2):
            di.append(dx)
            si.append(sx)
            al.append(1.0 / cell)
        if fsx2 - sx2 > 1e-3:
            di.append(dx)
            si.append(sx2)
            al.append(min(min(fsx2 - sx2, 1.0), cell) / cell)
    v = (np.array(si, np.int64), np.array(di, np.int64), np.array(al, np.float64).astype(np.float32))
    if len(_TABS) > 512:
        _TABS.clear()
    _TABS[key] = v
    return v


@jit
def _area(src, xsi, xdi, xal, ysi, ydi, yal, dw, dh):  # pragma: no cover - compiled
    """ResizeArea_Invoker<uchar, float> over all output rows (one range), its loops reordered so that
    each float32 value sees the same operations in the same order: the horizontal pass for every source
    row at once (column entry by column entry, the rows innermost; each row's buf[dx] still gets its
    terms in the column table's order, from 0), then the vertical pass as OpenCV runs it. (A window of
    ~60 x 60 px and its buffers stay in the first-level cache.)"""
    H = src.shape[0]
    buf = np.zeros((dw, H), np.float32)  # buf[dx, sy]: OpenCV's buf[dx] of source row sy
    for k in range(xsi.shape[0]):
        d = xdi[k]
        sx = xsi[k]
        a = xal[k]
        for i in range(H):
            buf[d, i] += np.float32(src[i, sx]) * a
    out = np.empty((dh, dw), np.uint8)
    sm = np.zeros(dw, np.float32)
    prev = ydi[0]
    for j in range(ysi.shape[0]):
        beta = yal[j]
        dy = ydi[j]
        sy = ysi[j]
        if dy != prev:
            for dx in range(dw):
                v = np.rint(sm[dx])
                out[prev, dx] = 0 if v < 0 else (255 if v > 255 else np.uint8(v))
            for dx in range(dw):
                sm[dx] = beta * buf[dx, sy]
            prev = dy
        else:
            for dx in range(dw):
                sm[dx] += beta * buf[dx, sy]
    for dx in range(dw):
        v = np.rint(sm[dx])
        out[prev, dx] = 0 if v < 0 else (255 if v > 255 else np.uint8(v))
    return out


def _plan(shape, fx: float, fy: float):
    """(dst w, dst h, scale x, scale y) where OpenCV takes the general area path, else None."""
    H, W = shape
    dw, dh = _cv_round(W * fx), _cv_round(H * fy)
    if dw <= 0 or dh <= 0 or (dw == W and dh == H):
        return None  # (cv2's error; cv2 copies a same-size "resize")
    sx, sy = 1.0 / fx, 1.0 / fy
    if not (sx >= 1 and sy >= 1):
        return None  # (an enlargement: cv2's INTER_LINEAR-like path)
    if abs(sx - _cv_round(sx)) < _DBL_EPS and abs(sy - _cv_round(sy)) < _DBL_EPS:
        return None  # (resizeAreaFast)
    return dw, dh, sx, sy


def enabled() -> bool:
    return HAVE_NUMBA and _ON[0] and _OK[0]


def resize_area(img: np.ndarray, fx: float, fy: float) -> np.ndarray:
    """``cv2.resize(img, None, fx=fx, fy=fy, interpolation=cv2.INTER_AREA)``, the same uint8 pixels."""
    if not _CHECKED[0]:
        self_check()
    if _ON[0] and _OK[0] and HAVE_NUMBA and img.dtype == np.uint8 and img.ndim == 2 and img.size:
        key = (img.shape, fx, fy)
        a = _ARGS.get(key)
        if a is None:
            p = _plan(img.shape, float(fx), float(fy))
            if p is not None:
                dw, dh, sx, sy = p
                a = _tab(img.shape[1], dw, sx) + _tab(img.shape[0], dh, sy) + (dw, dh)
            else:
                a = ()
            if len(_ARGS) > 1024:
                _ARGS.clear()
            _ARGS[key] = a
        if a:
            return _area(img, *a)
    return cv2.resize(img, None, fx=fx, fy=fy, interpolation=cv2.INTER_AREA)


def self_check(n: int = 60, seed: int = 0) -> bool:
    """Compare :func:`resize_area` with cv2 on ``n`` random uint8 windows (sides 8-140, shrinks
    0.2-0.95, a few with exact-half weights); on any difference the compiled path stays off."""
    _CHECKED[0] = True
    if not (HAVE_NUMBA and _ON[0]):
        return False
    rng = np.random.default_rng(seed)
    ok = True
    for i in range(n):
        h, w = int(rng.integers(8, 141)), int(rng.integers(8, 141))
        img = rng.integers(0, 256, (h, w)).astype(np.uint8)
        if i % 3 == 0:
            img = (img // 64 * 64).astype(np.uint8)
        s = float(rng.uniform(0.2, 0.95))
        p = _plan(img.shape, s, s)
        if p is None:
            continue
        dw, dh, sx, sy = p
        xsi, xdi, xal = _tab(w, dw, sx)
        ysi, ydi, yal = _tab(h, dh, sy)
        mine = _area(img, xsi, xdi, xal, ysi, ydi, yal, dw, dh)
        ref = cv2.resize(img, None, fx=s, fy=s, interpolation=cv2.INTER_AREA)
        if mine.shape != ref.shape or not np.array_equal(mine, ref):
            ok = False
            break
    _OK[0] = ok
    return ok
