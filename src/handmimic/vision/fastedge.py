"""``grey_wall_clean_edge``'s three NumPy steps compiled (speed, session 18; the same masks and frames).

On a noise-free grey wall (``PipelineConfig.grey_wall_clean_edge``, on: pool_wall / pool_wall_ho) each view
frame's mask is grown by session 15's outline (:func:`grey_wall._grow_outline`), opened by its gaps
(:func:`grey_wall._open_gaps`) and its outline pixels unmixed by session 17's :func:`wall_rim.unmix_edge`.
In NumPy / OpenCV over the hand's box (~100k px) they cost ~9 ms thread CPU a view at load 7 (flatten 15.7
against 6.6 ms without them): a full-frame mask and ``raw`` frame, two dilations and an equality test, a
connected-component labelling with two ``np.unique``, and for the unmixing a second wall model (1.3 ms),
a distance transform, three box filters and a dozen whole-box float32 passes, of which only the ~2000
outline pixels are kept. Here:

* :func:`grow_outline` -- the ``GROW_STEPS`` dilations into the pixels whose ``|g - model|`` (an integer,
  exact in float32) exceeds the float32 threshold (NEP 50: a float32 array against a Python float), the
  3x3 neighbourhood inside the frame (cv2.dilate's border adds nothing); the early stop does not change
  the mask;
* :func:`open_gaps` -- the 4-connected wall-level regions (``|raw| <= GAP_LEVEL`` on an integer ``raw``:
  ``g == model``) by union-find, each with its area, whether a pixel of it is 8-adjacent to one off the mask
  (inside the box: dilate's ``borderValue=0``) and whether it holds a 2x2 block (erode's anchor (0, 0),
  ``borderValue=0``);
* :func:`unmix_edge` -- the chessboard distance (cv2's ``DIST_C`` on the box padded by one zero) by two
  passes, then per outline pixel (distance 1) only: its 5x5 layer sums of ``g`` on distance 2 and 3 and
  their counts (cv2.boxFilter of float32 sums in float64, exact for these integers; BORDER_REFLECT_101 at
  the box's edge, which is the frame's), its 3x3 mask share (cv2's float64 ``count * (1 / 9)`` cast to
  float32) and then wall_rim's float32 arithmetic in NumPy's order, rounding half to even;
* the wall model (uint8) and the raw noise sigma of :func:`fastwall.hand_mask_box` are handed on, so
  ``unmix_edge`` and ``grey_wall_unmix`` do not make them again.

The NumPy path (``fastwall._ON`` off, or no numba) is unchanged, and so is session 17's (this module's
``_ON`` off: vision/speed18 ``clean_edge_compiled``); tests/test_fastedge.py compares the three.

Measured (session 18, 2-core machine at load 12-17): the same flattened frames and masks as the NumPy path on
710 view frames (pool_wall 0-9 and walloff, 10 key sets each: 14200 outputs); ``Pipeline._flatten``'s
frames equal to 02103f2's on TR s2 / IM s1 (115 frame pairs); bench_lockstep.py clean_edge_compiled
(pool_wall TM s0, IM s0, OH s0, 316 frames): 2-D points identical, flatten 54.5 -> 35.5 ms a frame, process
B/A 0.758. bench_stages.py (TIMR s0, OH s0, TM s0 of pool_wall, 02103f2 and this alternating, twice):
flatten 29.7 / 29.7 -> 19.3 / 18.1 ms a frame, process 58.9 / 58.8 -> 49.9 / 45.9.
"""

from __future__ import annotations

import numpy as np

from handmimic._numba import jit

_ON = [True]  # (vision/speed18 ``clean_edge_compiled``) these kernels, and the wall model handed on, used
# where fastwall's path runs; off: that path's session 17 code (NumPy outline / gaps / unmix_edge, the
# wall model made again), for tests and benchmarks/bench_lockstep.py to compare on the same frames


def enabled() -> bool:
    """Are the compiled clean-edge steps used (fastwall's compiled path on, and this switch)?"""
    from handmimic.vision import fastwall
    return fastwall.enabled() and _ON[0]


def _grow_k(m, g, model, thr, steps):
    """:func:`grey_wall._grow_outline` on the uint8 planes: ``m`` (bool) grown ``steps`` times into the
    8-neighbours with ``float32(|g - model|) > thr`` (bool, a new array). The candidates (off the mask,
    departing) are listed once; a pixel added at step ``s`` is stamped ``s + 1`` and counts as mask from
    step ``s + 1`` on (each step grows from the mask as the step before left it)."""
    h, w = m.shape
    st = np.zeros((h, w), np.uint8)
    ny = 0
    cy = np.empty(h * w, np.int32)
    cx = np.empty(h * w, np.int32)
    for y in range(h):
        for x in range(w):
            if m[y, x]:
                st[y, x] = 1
                continue
            d = np.int32(g[y, x]) - np.int32(model[y, x])
            if np.float32(abs(d)) > thr:
                cy[ny] = y
                cx[ny] = x
                ny += 1
    for s in range(1, steps + 1):
        changed = False
        for k in range(ny):
            y, x = cy[k], cx[k]
            if st[y, x] != 0:
                continue
            hit = False
            for yy in range(max(0, y - 1), min(h, y + 2)):
                for xx in range(max(0, x - 1), min(w, x + 2)):
                    v = st[yy, xx]
                    if v != 0 and v <= s:
                        hit = True
            if hit:
                st[y, x] = s + 1
                changed = True
        if not changed:
            break
    out = np.empty((h, w), np.bool_)
    for y in range(h):
        for x in range(w):
            out[y, x] = st[y, x] != 0
    return out


def _find(parent, i):
    r = i
    while parent[r] != r:
        r = parent[r]
    while parent[i] != r:
        j = parent[i]
        parent[i] = r
        i = j
    return r


def _gaps_k(m, g, model, min_area):
    """:func:`grey_wall._open_gaps` on the uint8 planes (``GAP_LEVEL`` 0.5 on integers: ``g == model``):
    ``m`` without each 4-connected region of wall-level mask pixels that is 8-adjacent to a pixel off the
    mask, holds a 2x2 block of them and ``min_area`` px or more (bool, a new array). Union-find over the
    wall-level pixels only (numbered in raster order)."""
    h, w = m.shape
    lab = np.full((h, w), -1, np.int32)
    n = 0
    for y in range(h):
        for x in range(w):
            if m[y, x] and g[y, x] == model[y, x]:
                lab[y, x] = n
                n += 1
    out = m.copy()
    if n == 0:
        return out
    parent = np.arange(n).astype(np.int32)
    for y in range(h):
        for x in range(w):
            r = lab[y, x]
            if r < 0:
                continue
            if x > 0 and lab[y, x - 1] >= 0:
                q = _find(parent, lab[y, x - 1])
                rr = _find(parent, r)
                if q != rr:
                    if q < rr:
                        parent[rr] = q
                    else:
                        parent[q] = rr
            if y > 0 and lab[y - 1, x] >= 0:
                q = _find(parent, lab[y - 1, x])
                rr = _find(parent, r)
                if q != rr:
                    if q < rr:
                        parent[rr] = q
                    else:
                        parent[q] = rr
    area = np.zeros(n, np.int64)
    touch = np.zeros(n, np.bool_)
    block = np.zeros(n, np.bool_)
    for y in range(h):
        for x in range(w):
            if lab[y, x] < 0:
                continue
            i = _find(parent, lab[y, x])
            area[i] += 1
            if not touch[i]:
                for yy in range(max(0, y - 1), min(h, y + 2)):
                    for xx in range(max(0, x - 1), min(w, x + 2)):
                        if not m[yy, xx]:
                            touch[i] = True
            if not block[i] and y + 1 < h and x + 1 < w and lab[y, x + 1] >= 0 and lab[y + 1, x] >= 0 \
                    and lab[y + 1, x + 1] >= 0:
                block[i] = True
    for y in range(h):
        for x in range(w):
            if lab[y, x] < 0:
                continue
            i = _find(parent, lab[y, x])
            if touch[i] and block[i] and area[i] >= min_area:
                out[y, x] = False
    return out


def _refl(i, n):
    """BORDER_REFLECT_101's index (``n`` >= 2; a window of radius <= n - 1)."""
    if i < 0:
        return -i
    if i >= n:
        return 2 * n - 2 - i
    return i


def _unmix_k(out, mu, g, model, hmin, geo0, geo1, ninth):
    """:func:`wall_rim.unmix_edge` on the box (``mu``: the mask uint8 0/1, ``out`` / ``g`` / ``model``: the
    flattened frame, the grey frame and the wall model there, uint8), ``out`` in place."""
    h, w = mu.shape
    dp = np.zeros((h + 2, w + 2), np.int32)  # chessboard distance to a pixel off the mask or outside the box
    for y in range(h):  # (padded by one 0: cv2.distanceTransform on the box padded): forward pass
        for x in range(w):
            if mu[y, x] != 0:
                dp[y + 1, x + 1] = min(min(dp[y + 1, x], dp[y, x]), min(dp[y, x + 1], dp[y, x + 2])) + 1
    for y in range(h - 1, -1, -1):  # backward pass
        for x in range(w - 1, -1, -1):
            if mu[y, x] != 0:
                v = min(min(dp[y + 1, x + 2], dp[y + 2, x + 2]), min(dp[y + 2, x + 1], dp[y + 2, x])) + 1
                if v < dp[y + 1, x + 1]:
                    dp[y + 1, x + 1] = v
    d = dp[1:h + 1, 1:w + 1]
    f1 = np.float32(1.0)
    f0 = np.float32(0.0)
    f2 = np.float32(2.0)
    lo = np.float32(0.05)
    tiny = np.float32(1e-6)
    for y in range(h):
        for x in range(w):
            if d[y, x] != 1:
                continue
            s2 = 0.0
            s3 = 0.0
            c2 = 0
            c3 = 0
            for dy in range(-2, 3):
                yy = _refl(y + dy, h)
                for dx in range(-2, 3):
                    xx = _refl(x + dx, w)
                    dd = d[yy, xx]
                    if dd == 2:
                        s2 += np.float64(g[yy, xx])
                        c2 += 1
                    elif dd == 3:
                        s3 += np.float64(g[yy, xx])
                        c3 += 1
            cs = 0
            for dy in range(-1, 2):
                yy = _refl(y + dy, h)
                for dx in range(-1, 2):
                    cs += np.int64(mu[yy, _refl(x + dx, w)])
            n2 = np.float32(c2)
            n3 = np.float32(c3)
            h2 = np.float32(s2) / max(n2, tiny)
            h3 = np.float32(s3) / max(n3, tiny)
            H = f2 * h2 - h3 if n3 > f0 else h2
            share = np.float32(np.float64(cs) * ninth)
            ag = (share - geo0) / geo1
            ag = min(max(ag, f0), f1)
            W = np.float32(model[y, x])
            gf = np.float32(g[y, x])
            den = H - W
            if abs(den) >= hmin and n2 > f0:
                ap = (gf - W) / den
                ap = min(max(ap, lo), f1)
            else:
                ap = f1
            a = min(ap, ag)
            v = gf - (f1 - a) * W
            r = np.floor(v)  # round half to even (np.round)
            fr = v - r
            if fr > np.float32(0.5) or (fr == np.float32(0.5) and (np.int64(r) & 1) != 0):
                r = r + f1
            r = min(max(r, f0), np.float32(255.0))
            out[y, x] = np.uint8(r)


_grow_k = jit(_grow_k)
_find = jit(_find)
_gaps_k = jit(_gaps_k)
_refl = jit(_refl)
_unmix_k = jit(_unmix_k)


def grow_outline(m: np.ndarray, g: np.ndarray, model: np.ndarray, sig: float) -> np.ndarray:
    """:func:`grey_wall._grow_outline` (``m`` bool, ``g`` / ``model`` uint8 of the same box; ``sig``: the
    unblurred frame's robust sigma), the same mask."""
    from handmimic.vision import grey_wall as gw
    thr = np.float32(max(gw.GROW_MIN, gw.GROW_K * sig))
    return _grow_k(np.ascontiguousarray(m), np.ascontiguousarray(g), np.ascontiguousarray(model), thr,
                   gw.GROW_STEPS)


def open_gaps(m: np.ndarray, g: np.ndarray, model: np.ndarray) -> np.ndarray:
    """:func:`grey_wall._open_gaps` (``m`` bool, ``g`` / ``model`` uint8 of the same box), the same mask."""
    from handmimic.vision import grey_wall as gw
    assert gw.GAP_LEVEL < 1.0  # (on integer differences: the wall's grey exactly)
    return _gaps_k(np.ascontiguousarray(m), np.ascontiguousarray(g), np.ascontiguousarray(model),
                   gw.GAP_MIN_AREA)


def unmix_edge(out: np.ndarray, m: np.ndarray, g: np.ndarray, model: np.ndarray) -> None:
    """:func:`wall_rim.unmix_edge` (``out`` uint8 in place; ``m`` bool, ``g`` and the wall model ``model``
    uint8, all (H, W)), the same frame."""
    from handmimic.vision import wall_rim as wr
    from handmimic.vision.segment import mask_box
    b = mask_box(m, 4)
    if b is None:
        return
    y0, y1, x0, x1 = b
    if y1 - y0 < 3 or x1 - x0 < 3:  # (one reflection needs 3 px: a hand's box has 9 or more)
        return wr._unmix_edge_np(out, m, g)
    o = out[y0:y1, x0:x1]
    oc = np.ascontiguousarray(o)
    _unmix_k(oc, np.ascontiguousarray(m[y0:y1, x0:x1]).view(np.uint8), np.ascontiguousarray(g[y0:y1, x0:x1]),
             np.ascontiguousarray(model[y0:y1, x0:x1]), np.float32(wr.RIM_HMIN), np.float32(wr.EDGE_GEO[0]),
             np.float32(wr.EDGE_GEO[1]), 1.0 / 9.0)
    o[...] = oc
