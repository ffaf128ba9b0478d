"""The outline's grey unmixed from the wall on a noisy grey wall (``PipelineConfig.grey_wall_unmix``).

On the wall + off-default renders (noise 8) grey_wall's flattened frame keeps each outline pixel's
own grey, ``a H + (1 - a) W`` (``a`` its coverage, ``H`` the hand's grey there, ``W`` the wall's),
where the dark panel shows ``a H``: beside a dark rim the outer pixel layer of the mask is ~84
levels too bright against the dark render of the same frame with the same noise (the perfect
flatten), the next layer ~26 (5 cases x 3 frames x 2 views). Oracles on the walloff tuning
failures that pass on the dark off-default renders (session 17, /tmp/s17/walloff/oracle.py): the
dark render's exact mask with the wall-mixed grey passes 5 of 13, grey_wall's own mask with the
dark render's grey 16 of 18: the wall-mixed outline grey, not the mask, is what fails there.

Here the mask's outer two pixel layers are given ``g - (1 - a) W``, inner layer first: on the dark
side (the hand's grey next to the pixel, ``H``, the mean of the already-known inner pixels in its 3x3,
lies ``HMIN`` levels or more below the wall) ``a = (g - W) / (H - W)`` within [0, 1]; elsewhere (the
lit side, where the hand's shading meets the wall's level and such a ratio means nothing) from the
3x3 share ``s`` of mask pixels, ``(s - 0.2) / 0.6`` within [0.25, 1] (grey_wall's ``rim`` rule). The
ratio is not used on the lit side: the lit edge's own grey sits at the wall's level (its missed
pixels' noise-free grey +0.9 levels on average), so a ratio against the brighter inside would
blacken it. Outline grey error against the perfect flatten (mean absolute, per pixel, outer / next
layer, dark side): 83.9 / 26.2 -> 23.0 / 16.2; lit side 36.2 / 5.0 -> 31.6 / 5.0 (grey_wall's ``rim``
unmix, built for the noise-free wall: 46.9 / 26.2 and 38.2 / 5.0).

Acts only on noisy frames (the unblurred frame's robust sigma above ``grey_wall.HOLE_SIGMA``): the
noise-free wall's frames are returned as they were (2704 sampled /tmp/pool_wall, pool_wall_ho frames:
equal). Verdicts (off): /tmp/pool_walloff 3-9 57 -> 60 of 119 (+24 -21), held-out /tmp/pool_walloff_ho
0-2 29 -> 26 of 51 (+4 -7): the perfect grey's gain is not reached by this estimate (its outline error
is still 23-32 levels a pixel: the ratio amplifies the noise by W / |H - W|, 2-7 x, and the lit side's
coverage is only the mask share's guess). The lit side's grey kept instead (the ratio on the dark side only):
walloff 57 -> 56 (+20 -21). ~4.3 ms thread CPU a view frame (12.95 -> 17.29, 21 walloff frames x 3).
"""

from __future__ import annotations

import cv2
import numpy as np

from handmimic.vision.segment import mask_box

HMIN = 20.0  # grey levels: the hand's grey next to an outline pixel this far below the wall: the ratio rule
GEO = (0.2, 0.6)  # elsewhere coverage from the 3x3 share s of mask pixels: (s - a) / b, within [0.25, 1]
LAYERS = 2  # the mask's outer pixel layers unmixed

_K3 = np.ones((3, 3), np.uint8)


def unmix(out: np.ndarray, m: np.ndarray, g: np.ndarray, wall: np.ndarray) -> None:
    """``out`` (uint8 (H, W), the flattened frame: ``g`` on the mask ``m``, 0 elsewhere) with the
    mask's outer ``LAYERS`` pixel layers unmixed from the wall (``wall``: the wall model's grey, any
    numeric (H, W)), in place; see the module."""
    b = mask_box(m, 4)
    if b is None:
        return
    y0, y1, x0, x1 = b
    mb = m[y0:y1, x0:x1]
    mu = mb.view(np.uint8)
    gf = g[y0:y1, x0:x1].astype(np.float32)
    W = wall[y0:y1, x0:x1].astype(np.float32)
    layers, prev = [], mb
    for i in range(1, LAYERS + 1):
        e = cv2.erode(mu, _K3, iterations=i, borderValue=1).astype(bool)
        layers.append(prev & ~e)
        prev = e
    known = prev.copy()
    val = gf.copy()
    share = cv2.boxFilter(mb.astype(np.float32), -1, (3, 3))
    ageo = np.clip((share - GEO[0]) / GEO[1], 0.25, 1.0)
    band = np.zeros_like(mb)
    for lay in layers[::-1]:  # inner layer first: the next one's hand grey from the unmixed values
        kf = known.astype(np.float32)
        s3 = cv2.boxFilter(val * kf, -1, (3, 3), normalize=False)
        n3 = cv2.boxFilter(kf, -1, (3, 3), normalize=False)
        s7 = cv2.boxFilter(val * kf, -1, (7, 7), normalize=False)
        n7 = cv2.boxFilter(kf, -1, (7, 7), normalize=False)
        H = np.where(n3 > 0, s3 / np.maximum(n3, 1e-6), np.where(n7 > 0, s7 / np.maximum(n7, 1e-6), W))
        den = H - W
        ok = den <= -HMIN
        a = np.where(ok, np.clip((gf - W) / np.where(ok, den, -1.0), 0.0, 1.0), ageo)
        val = np.where(lay, gf - (1.0 - a) * W, val)
        known |= lay
        band |= lay
    v = np.clip(np.round(val), 0, 255).astype(np.uint8)
    o = out[y0:y1, x0:x1]
    o[band] = v[band]
