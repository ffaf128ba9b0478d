"""``grey_wall.hand_mask`` with its per-pixel steps compiled (speed, session 16; the same masks).

On a light-wall frame :func:`handmimic.vision.grey_wall.hand_mask` cost ~14 ms thread CPU a view
(more than the tracker; wall TIMR s0 / OH s1, walloff CH s3): the wall model itself (the wide median
on a 64 px image and its resize back) only ~0.6 ms of it. The rest was NumPy over the hand's box
(~140k px): the bridge's 24 shifted whole-box comparisons 5.5 ms, ``np.nonzero`` for the boxes 1.3,
the specks' ``np.isin`` 0.8, the holes' Python loop over ~120 components 1.7, the float32 ``raw`` /
``diff`` frames 1.5. Here:

* every grey difference is an integer: the frame, its 1.5 px blur and the wall model are uint8
  (``wall_model`` is a uint8 resize cast to float32), so ``frame - model`` in float32 is exact; the
  kernels take the uint8 planes and compare ``|g - m|`` (an int, exact in float32) with the
  thresholds cast to float32, as NumPy 2 compares a float32 array with a Python float (NEP 50);
* the bridge's ramp test ``|v - (g_a b + g_b a) / (a + b)| <= tol`` in float32, the products and
  the sum exact (integers below 2^24), the quotient and the difference each rounded once, as NumPy
  does (checked exhaustively in tests/test_fastwall.py);
* a hole's flat share ``count / area`` in float64 (NumPy's mean of a bool array sums 1.0s in float64:
  exact, then one division);
* the boxes from one pass over the test (the same bounds as ``np.nonzero``'s min / max);
* the noise sigmas (``segment._robust_std``: two float32 medians of 19200 integers) from counts;
* the two connected-component labellings by union-find: the specks' over runs of mask pixels, the
  holes' over pixels, only between each row's first and last mask pixel (the rest of a row reaches
  the box's border) and on the mask's bounds after the specks (the bridge there too).

``cv2`` keeps the wall model, the blur and the erosion. The optional keys
(``noise_trim``, ``outline``, ``gaps``) run their own NumPy code on ``raw`` made for their region
only. ``_ON`` switches it (tests and ``benchmarks/bench_lockstep.py`` compare the two paths).
"""

from __future__ import annotations

import cv2
import numpy as np

from handmimic._numba import HAVE_NUMBA, jit
from handmimic.vision.segment import mask_box, wall_model_u8

_ON = [True]  # grey_wall.hand_mask / flatten take this path (tests switch it off to compare)


def enabled() -> bool:
    return HAVE_NUMBA and _ON[0]


def _med2(c, n: int, off: int) -> int:
    """Twice the median of ``n`` integers given by their counts ``c`` (``c[i]``: how many equal
    ``i - off``): the two middle values' sum (n even) or twice the middle one."""
    cs = np.cumsum(c)
    if n % 2:
        return 2 * (int(np.searchsorted(cs, n // 2 + 1)) - off)
    return int(np.searchsorted(cs, n // 2)) + int(np.searchsorted(cs, n // 2 + 1)) - 2 * off


def robust_std_int(d: np.ndarray) -> float:
    """:func:`handmimic.vision.segment._robust_std` of the float32 copy of ``d`` (integers in
    -255..255), the same float: both medians from counts (NumPy's median of an even count is the
    float32 mean of the two middle values: exact for integers and half-integers), then
    ``1.4826 *`` the float32 median as NumPy 2 multiplies (NEP 50: a float32 product)."""
    d = d.ravel()
    n = d.size
    m2 = _med2(np.bincount(d + 255, minlength=511), n, 255)  # 2 x the median
    q = _med2(np.bincount(np.abs(2 * d - m2)), n, 0)  # 4 x the median of |d - median|
    return float(1.4826 * np.float32(q / 4.0))


def _fg_bbox(gb, m, thr):
    """The blurred test ``|gb - m| > thr`` (uint8 0/1) and its pixels' bounds (ymin, ymax, xmin, xmax;
    ymin -1: none)."""
    h, w = gb.shape
    fg = np.zeros((h, w), np.uint8)
    ymin, ymax, xmin, xmax = -1, -1, w, -1
    for y in range(h):
        any_ = False
        for x in range(w):
            d = np.int32(gb[y, x]) - np.int32(m[y, x])
            if np.float32(abs(d)) > thr:
                fg[y, x] = 1
                any_ = True
                if x < xmin:
                    xmin = x
                if x > xmax:
                    xmax = x
        if any_:
            if ymin < 0:
                ymin = y
            ymax = y
    return fg, ymin, ymax, xmin, xmax


def _trim(fg, er, g, m, tol):
    """The halo trim in place: a pixel of ``fg`` not in ``er`` (the 2-px erosion) whose own grey lies
    within ``tol`` of the wall is taken out."""
    h, w = fg.shape
    for y in range(h):
        for x in range(w):
            if fg[y, x] and not er[y, x]:
                d = np.int32(g[y, x]) - np.int32(m[y, x])
                if np.float32(abs(d)) <= tol:
                    fg[y, x] = 0


def _find(parent, i):
    r = i
    while parent[r] != r:
        r = parent[r]
    while parent[i] != r:  # (path compression)
        j = parent[i]
        parent[i] = r
        i = j
    return r


def _specks_runs(fg, min_area):
    """Specks out in place: the 8-connected components of ``fg`` below ``min_area`` px, by runs: each row's runs of mask pixels joined (union-find) with the previous
    row's runs they touch 8-connected (overlapping or diagonal: columns [s - 1, e]); the
    components' areas are their runs' lengths summed; the runs of the small ones cleared."""
    h, w = fg.shape
    cap = (h * w) // 2 + h + 1  # (at most ceil(w / 2) runs a row)
    rs = np.empty(cap, np.int64)  # run start column
    re = np.empty(cap, np.int64)  # run end column (exclusive)
    ry = np.empty(cap, np.int64)
    parent = np.empty(cap, np.int64)
    n = 0
    prev0, prev1 = 0, 0  # the previous row's runs [prev0, prev1)
    for y in range(h):
        cur0 = n
        x = 0
        while x < w:
            if fg[y, x] == 0:
                x += 1
                continue
            s0 = x
            while x < w and fg[y, x] != 0:
                x += 1
            rs[n], re[n], ry[n] = s0, x, y
            parent[n] = n
            # previous row's runs touching [s0 - 1, x] (8-connected)
            for j in range(prev0, prev1):
                if re[j] < s0 or rs[j] > x:  # (re exclusive: re[j] >= s0 means its last pixel >= s0 - 1)
                    continue
                a = _find(parent, j)
                b = _find(parent, n)
                if a != b:
                    if a < b:
                        parent[b] = a
                    else:
                        parent[a] = b
            n += 1
        prev0, prev1 = cur0, n
    area = np.zeros(n, np.int64)
    for i in range(n):
        area[_find(parent, i)] += re[i] - rs[i]
    for i in range(n):
        if area[_find(parent, i)] < min_area:
            for x in range(rs[i], re[i]):
                fg[ry[i], x] = 0


def _bridge_k(fg, near, g, m, tol, K):
    """``grey_wall._bridge`` (``fg`` uint8 0/1, the box's uint8 grey ``g`` and model ``m``; ``near``:
    ``fg`` dilated by a (2 K + 1) square, the only pixels with both ends in reach): the new mask, and
    its complement (uint8 0/1) for the hole labelling."""
    h, w = fg.shape
    out = fg.copy()
    for y in range(h):
        for x in range(w):
            if fg[y, x] or not near[y, x]:
                continue
            v = np.float32(g[y, x])
            hit = False
            for di in range(4):
                if di == 0:
                    dy, dx = 0, 1
                elif di == 1:
                    dy, dx = 1, 0
                elif di == 2:
                    dy, dx = 1, 1
                else:
                    dy, dx = 1, -1
                for a in range(1, K + 1):
                    ya, xa = y - a * dy, x - a * dx
                    if ya < 0 or ya >= h or xa < 0 or xa >= w or not fg[ya, xa]:
                        continue
                    ga = np.int32(g[ya, xa])
                    da = ga - np.int32(m[ya, xa])
                    for b in range(1, K + 2 - a):
                        yb, xb = y + b * dy, x + b * dx
                        if yb < 0 or yb >= h or xb < 0 or xb >= w or not fg[yb, xb]:
                            continue
                        gbv = np.int32(g[yb, xb])
                        db = gbv - np.int32(m[yb, xb])
                        if not ((da < 0 and db > 0) or (da > 0 and db < 0)):
                            continue
                        lin = np.float32(ga * b + gbv * a) / np.float32(a + b)
                        if np.float32(abs(v - lin)) <= tol:
                            hit = True
                            break
                    if hit:
                        break
                if hit:
                    break
            if hit:
                out[y, x] = 1
    bg = np.empty((h, w), np.uint8)
    for y in range(h):
        for x in range(w):
            bg[y, x] = 1 if out[y, x] == 0 else 0
    return out, bg


def _holes3(fg, gb, m, flat_lim, fill, flat_frac):
    """``_box_mask``'s hole fill: ``fg`` (uint8) with every 4-connected background component that does
    not touch the box's border filled, unless (above ``fill`` px) its share of blurred pixels within
    ``flat_lim`` of the wall is ``flat_frac`` or more (bool (H, W)). Only the background between each
    row's first and last mask pixel is labelled:
    the rest of a row reaches the box's left or right border along it, so it lies in a component
    that touches the border (stays wall), and so does every pixel 4-joined to it (a virtual root)."""
    h, w = fg.shape
    lo = np.full(h, w, np.int64)
    hi = np.full(h, -1, np.int64)
    for y in range(h):
        for x in range(w):
            if fg[y, x]:
                lo[y] = x
                break
        for x in range(w - 1, -1, -1):
            if fg[y, x]:
                hi[y] = x
                break
    OUT = h * w
    parent = np.empty(h * w + 1, np.int32)
    parent[OUT] = OUT
    lab = np.full((h, w), -1, np.int32)
    for y in range(h):
        for x in range(lo[y] + 1, hi[y]):
            if fg[y, x]:
                continue
            r = -1
            if y == 0 or y == h - 1:
                r = _find(parent, OUT)  # (x is inside the row's span: never on the left or right border)
            else:
                for yy in (y - 1, y + 1):
                    if x < lo[yy] or x > hi[yy]:
                        r = _find(parent, OUT)
            if x > 0 and lab[y, x - 1] >= 0:
                q = _find(parent, lab[y, x - 1])
                r = q if r < 0 else r
                if q != r:
                    if q < r:
                        parent[r] = q
                        r = q
                    else:
                        parent[q] = r
            if y > 0 and lab[y - 1, x] >= 0:
                q = _find(parent, lab[y - 1, x])
                if r < 0:
                    r = q
                elif q != r:
                    if q < r:
                        parent[r] = q
                        r = q
                    else:
                        parent[q] = r
            if r < 0:
                r = y * w + x
                parent[r] = r
            lab[y, x] = r
    area = np.zeros(h * w + 1, np.int64)
    cnt = np.zeros(h * w + 1, np.float64)
    for y in range(h):
        for x in range(lo[y] + 1, hi[y]):
            if lab[y, x] < 0:
                continue
            i = _find(parent, lab[y, x])
            lab[y, x] = i
            area[i] += 1
            d = np.int32(gb[y, x]) - np.int32(m[y, x])
            if np.float32(abs(d)) < flat_lim:
                cnt[i] += 1.0
    root_out = _find(parent, OUT)
    out = np.empty((h, w), np.bool_)
    for y in range(h):
        for x in range(w):
            if fg[y, x]:
                out[y, x] = True
                continue
            i = lab[y, x]
            if i < 0 or i == root_out:
                out[y, x] = False
            elif area[i] <= fill:
                out[y, x] = True
            else:
                out[y, x] = not (cnt[i] / area[i] >= flat_frac)
    return out


def _masked(g, mk):
    """``g`` where ``mk``, 0 elsewhere (uint8)."""
    h, w = g.shape
    out = np.zeros((h, w), np.uint8)
    for y in range(h):
        for x in range(w):
            if mk[y, x]:
                out[y, x] = g[y, x]
    return out


_fg_bbox = jit(_fg_bbox)
_trim = jit(_trim)
_find = jit(_find)
_specks_runs = jit(_specks_runs)
_holes3 = jit(_holes3)
_bridge_k = jit(_bridge_k)
_masked = jit(_masked)


def hand_mask_box(g: np.ndarray, noise_trim: bool = False, outline: bool = False, gaps: bool = False,
                  ring_grow: bool = False):
    """:func:`grey_wall.hand_mask`'s mask as ``(mask, box)``: ``mask`` bool over ``box`` (a pair of
    slices; the mask is False outside it), or ``(None, None)`` where nothing departs from the wall."""
    return hand_mask_parts(g, noise_trim, outline, gaps, ring_grow)[:2]


def hand_mask_parts(g: np.ndarray, noise_trim: bool = False, outline: bool = False, gaps: bool = False,
                    ring_grow: bool = False):
    """:func:`hand_mask_box`'s ``(mask, box)`` and what it made on the way: the wall model (uint8 (H, W),
    :func:`~segment.wall_model_u8`) and the unblurred frame's robust sigma (:func:`robust_std_int` of
    every 4th pixel's ``g - model``; None where no key needed it), for grey_wall.flatten's ``rim_edge``
    and ``unmix``. ``outline`` / ``gaps`` without a growing ``ring_grow`` run compiled
    (:mod:`.fastedge`) on the mask's box and a margin, the mask returned over ``box``."""
    from handmimic.vision import grey_wall as gw
    from handmimic.vision.segment import WALL_BLUR

    model = wall_model_u8(g)
    gb = cv2.GaussianBlur(g, (0, 0), WALL_BLUR)
    ms = model[::4, ::4].astype(np.int32)
    noise = max(0.5, robust_std_int(gb[::4, ::4].astype(np.int32) - ms))
    thr = max(gw.MIN_THR, 4.0 * noise)
    fg, ymin, ymax, xmin, xmax = _fg_bbox(gb, model, np.float32(thr))
    raw_sd = robust_std_int(g[::4, ::4].astype(np.int32) - ms) if noise_trim or outline or ring_grow else None
    if ymin < 0:
        return None, None, model, raw_sd
    h, w = g.shape
    M = 6
    y0, y1, x0, x1 = max(0, ymin - M), min(h, ymax + M + 1), max(0, xmin - M), min(w, xmax + M + 1)
    box = (slice(y0, y1), slice(x0, x1))
    fgb = np.ascontiguousarray(fg[box])
    gx, gbx, mx = np.ascontiguousarray(g[box]), np.ascontiguousarray(gb[box]), np.ascontiguousarray(model[box])
    near, fill = None, 0
    if noise_trim:
        sigma = max(0.5, raw_sd)
        near = gw._noise_trim(fgb, gx.astype(np.float32) - mx.astype(np.float32), sigma)
        fill = gw.HOLE_FILL if sigma > gw.HOLE_SIGMA else 0
    tol = np.float32(max(gw.MIN_THR, 2.0 * noise))
    er = cv2.erode(fgb, np.ones((3, 3), np.uint8), iterations=2)
    _trim(fgb, er, gx, mx, tol)
    if near is not None:
        fgb[near] = 0
    _specks_runs(fgb, gw.MIN_AREA)
    mb = np.zeros(fgb.shape, bool)
    bx, by, bw, bh = cv2.boundingRect(fgb)  # (the mask's pixels after the specks: on a noisy frame the
    if bw > 0:  # box spans the frame, the hand a part of it)
        H, W = fgb.shape
        K = gw.BRIDGE
        # the bridge adds pixels between two mask pixels only: on the mask's bounds and K px (_bridge's)
        c = (slice(max(0, by - K), min(H, by + bh + K)), slice(max(0, bx - K), min(W, bx + bw + K)))
        sub = np.ascontiguousarray(fgb[c])
        sub, _ = _bridge_k(sub, cv2.dilate(sub, np.ones((2 * K + 1, 2 * K + 1), np.uint8)),
                           np.ascontiguousarray(gx[c]), np.ascontiguousarray(mx[c]), tol, K)
        fgb[c] = sub
        # the holes on the mask's bounds and 1 px: that ring is background joined to the box's border
        # (or is the box's border), so a component reaching it is the wall's, as one reaching the border
        r = (slice(max(0, by - 1), min(H, by + bh + 1)), slice(max(0, bx - 1), min(W, bx + bw + 1)))
        mb[r] = _holes3(np.ascontiguousarray(fgb[r]), np.ascontiguousarray(gbx[r]), np.ascontiguousarray(mx[r]),
                        np.float32(gw.FLAT_K * thr), fill, gw.FLAT_FRAC)
    grow = ring_grow and raw_sd > gw.HOLE_SIGMA  # (ring_grow acts on noisy frames only)
    from handmimic.vision import fastedge
    if (outline or gaps) and not grow and fastedge.enabled():  # compiled (session 18), on the mask's bounds
        # (inside box: the mask lies within the blurred test's bounds, box those and 6 px)
        bb = mask_box(mb, gw.GROW_STEPS + 2)
        if bb is not None:
            b0, b1, c0, c1 = bb
            gs, ms_ = gx[b0:b1, c0:c1], mx[b0:b1, c0:c1]
            sub = mb[b0:b1, c0:c1]
            if outline:
                sub = fastedge.grow_outline(sub, gs, ms_, raw_sd)
            if gaps:
                sub = fastedge.open_gaps(sub, gs, ms_)
            mb[b0:b1, c0:c1] = sub
        return mb, box, model, raw_sd
    if grow or outline or gaps:  # (the keys' own code, on the mask's box and a margin: grey_wall.hand_mask's)
        out = np.zeros(g.shape, bool)
        out[box] = mb
        raw = g.astype(np.float32) - model.astype(np.float32) if grow else None
        if grow:
            gw._ring_grow_boxed(out, raw, raw_sd)
        bb = mask_box(out, gw.GROW_STEPS + 2) if outline or gaps else None
        if bb is not None:
            b0, b1, c0, c1 = bb
            rb = (raw[b0:b1, c0:c1] if raw is not None
                  else g[b0:b1, c0:c1].astype(np.float32) - model[b0:b1, c0:c1].astype(np.float32))
            sub = out[b0:b1, c0:c1]
            if outline:
                sub = gw._grow_outline(sub, rb, raw_sd)
            if gaps:
                sub = gw._open_gaps(sub, rb)
            out[b0:b1, c0:c1] = sub
        return out, (slice(0, h), slice(0, w)), model, raw_sd
    return mb, box, model, raw_sd


def hand_mask(g: np.ndarray, noise_trim: bool = False, outline: bool = False, gaps: bool = False,
              ring_grow: bool = False) -> np.ndarray:
    """:func:`grey_wall.hand_mask` (bool (H, W))."""
    mb, box = hand_mask_box(g, noise_trim, outline, gaps, ring_grow)
    out = np.zeros(g.shape, bool)
    if mb is not None:
        out[box] = mb
    return out


def flatten_grey(g: np.ndarray, noise_trim: bool = False, outline: bool = False, gaps: bool = False,
                 ring_grow: bool = False, parts: bool = False):
    """(``grey_wall.flatten``'s uint8 frame before ``rim``, the mask over its box and the box; ``parts``:
    and :func:`hand_mask_parts`'s wall model and raw sigma)."""
    mb, box, model, raw_sd = hand_mask_parts(g, noise_trim, outline, gaps, ring_grow)
    out = np.zeros_like(g)
    if mb is not None:
        out[box] = _masked(np.ascontiguousarray(g[box]), np.ascontiguousarray(mb))
    return (out, mb, box, model, raw_sd) if parts else (out, mb, box)
