"""The flattened outline's grey read from the hand's edge, not its inside (``PipelineConfig.grey_wall_rim_edge``).

grey_wall's ``rim`` (:func:`~handmimic.vision.grey_wall._unmix_rim`) unmixes an antialiased outline pixel
``g = a H + (1 - a) W`` (``a`` its coverage, ``H`` the hand's grey under it, ``W`` the wall's) into the dark
panel's ``a H`` with ``H`` the mean of the inside mask pixels around it. The hand's shading falls toward its
silhouette (the dark rim), so the inside's grey is brighter than the part of the pixel the hand covers:
against the dark render of the same frame (session 17, noise-free wall, 6 sequences x 8 view frames, 76k
outline pixels both masks hold) the inside mean was 18 (a = 1) to 45 (a = 1/4) levels too bright, ``a``
came out too large, and the unmixed outline 13 levels too bright on average (|error| 19.9; the quarter-covered
pixels +41): a finger's edge and a folded end read brighter than on the dark panel, where every rule was tuned.

Here ``H`` is extrapolated to the outline from the mask's next two layers (chessboard distance 2 and 3 from
the outside: ``2 H2 - H3``, each the mean of that layer's pixels in a 5x5 window), the coverage from that
``H`` where ``|H - W| >= RIM_HMIN`` (as before), and the result capped by the coverage the mask's own shape
gives (the 3x3 share ``s`` of mask pixels as ``(s - EDGE_GEO[0]) / EDGE_GEO[1]`` within [0, 1]): the smaller
of the two, since both over-read the coverage of a pixel the hand barely covers. Against the dark render:
bias +13.0 -> +2.8 levels, |error| 20.3 -> 16.8 (8 other tuning sequences, 101k pixels).

``PipelineConfig.grey_wall_clean_edge`` (:func:`noise_free`): a view whose first frame is noise-free gets the
flattened frame nearest the dark render (grey_wall's outline + gaps + this unmixing); a noisy view (the walloff
pools: there the three lost 7 and won 3 of 38) keeps the default mask. See DESIGN.md "Session 17, the wall's
verdicts at the tracker's noise floor".
"""

from __future__ import annotations

import cv2
import numpy as np

from handmimic.vision.segment import _robust_std, mask_box, wall_model

RIM_HMIN = 40.0  # grey levels: the extrapolated hand grey's departure from the wall below which its ratio is not read
EDGE_GEO = (0.3, 0.5)  # the shape's coverage from the 3x3 share of mask pixels s: (s - a) / b, within [0, 1]
CLEAN_SIGMA = 1.0  # grey levels: (clean_edge) a view whose first frame's raw noise sigma is at most this is noise-free
            # (grey_wall.HOLE_SIGMA's level; pool_wall / pool_wall_ho: 0.000 on every first view, walloff ~8)


def noise_free(g: np.ndarray) -> bool:
    """``PipelineConfig.grey_wall_clean_edge``'s per-view decision (on the view's first frame): the unblurred
    grey frame's robust sigma against the wall model (sampled every 4th pixel, as grey_wall.hand_mask) is at
    most ``CLEAN_SIGMA``."""
    raw = g.astype(np.float32) - wall_model(g)
    return _robust_std(raw[::4, ::4]) <= CLEAN_SIGMA


def _layer_mean(v: np.ndarray, sel: np.ndarray, win: int) -> tuple[np.ndarray, np.ndarray]:
    s = cv2.boxFilter(v * sel, -1, (win, win), normalize=False)
    n = cv2.boxFilter(sel, -1, (win, win), normalize=False)
    return s / np.maximum(n, 1e-6), n


def unmix_edge(out: np.ndarray, m: np.ndarray, g: np.ndarray, model: np.ndarray | None = None) -> None:
    """The mask ``m``'s outline pixels (8-adjacent to a pixel off it) in ``out`` (uint8, the flattened
    frame) given the grey the dark panel would show, in place; ``g`` the grey frame (uint8); ``model``:
    its wall model (uint8, :func:`~segment.wall_model_u8`) where the caller has it. Compiled (the same
    frame, session 18): :func:`handmimic.vision.fastedge.unmix_edge`."""
    from handmimic.vision import fastedge
    if fastedge.enabled():
        from handmimic.vision.segment import wall_model_u8
        fastedge.unmix_edge(out, m, g, wall_model_u8(g) if model is None else model)
        return
    _unmix_edge_np(out, m, g)


def _unmix_edge_np(out: np.ndarray, m: np.ndarray, g: np.ndarray) -> None:
    """:func:`unmix_edge` in NumPy / OpenCV over the mask's box."""
    mu = m.view(np.uint8)
    b = mask_box(m, 4)
    if b is None:
        return
    y0, y1, x0, x1 = b
    sub = np.pad(mu[y0:y1, x0:x1], 1)  # the frame's border counts as outside
    d = cv2.distanceTransform(sub, cv2.DIST_C, 3)[1:-1, 1:-1]
    rim = d == 1
    if not rim.any():
        return
    W = wall_model(g)[y0:y1, x0:x1].astype(np.float32)
    gf = g[y0:y1, x0:x1].astype(np.float32)
    h2, n2 = _layer_mean(gf, (d == 2).astype(np.float32), 5)
    h3, n3 = _layer_mean(gf, (d == 3).astype(np.float32), 5)
    H = np.where(n3 > 0, 2.0 * h2 - h3, h2)
    share = cv2.boxFilter(mu[y0:y1, x0:x1].astype(np.float32), -1, (3, 3))
    a_geo = np.clip((share - EDGE_GEO[0]) / EDGE_GEO[1], 0.0, 1.0)
    den = H - W
    ok = (np.abs(den) >= RIM_HMIN) & (n2 > 0)
    a_ph = np.where(ok, np.clip((gf - W) / np.where(ok, den, 1.0), 0.05, 1.0), 1.0)
    a = np.minimum(a_ph, a_geo)
    v = np.clip(np.round(gf - (1.0 - a) * W), 0, 255).astype(np.uint8)
    o = out[y0:y1, x0:x1]
    o[rim] = v[rim]
