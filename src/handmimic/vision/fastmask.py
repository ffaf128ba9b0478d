"""The dark background's hand mask as a boolean window in one comparison (speed, session 19; §3.1's
segmentation, the same masks).

On a dark background :func:`handmimic.vision.segment.hand_mask` thresholds the grey window with
``cv2.threshold`` (uint8 0 / 255), and ~25 call sites a frame then compare that with 0 for a boolean
mask: two passes and two arrays per window (~10 us a 70 x 65 window, ~5 us of them call overhead).
For a uint8 grey frame OpenCV's 8-bit threshold compares each pixel with ``ithresh = cvFloor(thresh)``
(THRESH_BINARY: ``src > ithresh``; THRESH_BINARY_INV: ``src <= ithresh``); :func:`hand_mask` passes
``floor(t)`` (the hand brighter) or ``ceil(t) - 1`` (darker), so with ``0 <= ithresh <= 254`` the
boolean mask is exactly ``g > floor(t)`` or ``g <= ceil(t) - 1``: one NumPy comparison of the window's
view. Any other case (a wall, a colour frame, a threshold outside that range, an empty window) takes
``hand_mask(...) > 0`` itself.

:func:`fill_fraction` is the tracker's "how much of the window is on the hand" (``_track_points``:
``np.count_nonzero(crop > t) / max(crop.size, 1)`` with the feature threshold ``t`` a float): a uint8
window compared with a float is compared in float64 (~10 us); ``crop > t`` equals ``crop > floor(t)``
for integer pixels, compared in uint8 (~4 us), the same count and the same float.

:func:`palm_mask_f32` is the palm match's float mask (``hand_mask(...).astype(np.float32) / 255``, two
passes over the palm's box after the threshold): every mask of ``hand_mask`` is 0 / 255, so it is the
boolean mask cast to float32.

``_ON`` (``speed19`` switch ``mask_bool``) switches all three back to the replaced expressions.
"""

from __future__ import annotations

import math

import numpy as np

_ON = [True]  # hand_mask_bool / fill_fraction take the one-comparison paths (speed19 "mask_bool")


def hand_mask_bool(image: np.ndarray, bg, roi: tuple[int, int, int, int] | None = None,
                   polarity: int | None = None) -> np.ndarray:
    """``hand_mask(image, bg, roi, polarity) > 0``: the foreground of ``roi`` = (x0, y0, x1, y1) px
    (x1, y1 exclusive; None: the whole frame) of a grey (H, W) or BGR (H, W, 3) uint8 frame, bool
    (y1 - y0, x1 - x0); with ``polarity`` < 0 the pixels darker than the background threshold."""
    from handmimic.vision.segment import hand_mask

    if _ON[0] and bg.kind == "dark" and image.ndim == 2 and image.dtype == np.uint8:
        x0, y0, x1, y1 = roi if roi is not None else (0, 0, image.shape[1], image.shape[0])
        g = image[y0:y1, x0:x1]
        t = float(bg.threshold)
        if g.size and math.isfinite(t):
            inv = polarity is not None and polarity < 0
            it = math.ceil(t) - 1 if inv else math.floor(t)
            if 0 <= it <= 254:
                return g <= np.uint8(it) if inv else g > np.uint8(it)
    return hand_mask(image, bg, roi, polarity) > 0


def palm_mask_f32(image: np.ndarray, bg, roi: tuple[int, int, int, int],
                  polarity: int | None = None) -> np.ndarray:
    """``hand_mask(image, bg, roi, polarity).astype(np.float32) / 255.0`` (the tracker's palm match):
    hand_mask's masks are 0 / 255 only, so the float mask is the boolean mask's 0.0 / 1.0 exactly."""
    if _ON[0]:
        return hand_mask_bool(image, bg, roi, polarity).astype(np.float32)
    from handmimic.vision.segment import hand_mask

    return hand_mask(image, bg, roi, polarity).astype(np.float32) / 255.0


def fill_fraction(crop: np.ndarray, t: float) -> float:
    """``np.count_nonzero(crop > t) / max(crop.size, 1)``: the fraction of the window ``crop`` above
    the level ``t`` (grey levels)."""
    if _ON[0] and crop.dtype == np.uint8 and math.isfinite(t) and 0.0 <= t < 255.0:
        return np.count_nonzero(crop > np.uint8(math.floor(t))) / max(crop.size, 1)
    return np.count_nonzero(crop > t) / max(crop.size, 1)
