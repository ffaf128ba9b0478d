"""Pre-processing and hand/background segmentation (paper §2 step 1, §3: the set-up phase).

Two backgrounds, chosen automatically from the first frame:

* ``dark``: the paper's black panel. Most of the frame is dark; the hand is the
  bright part above an Otsu threshold.
* ``wall``: a plain, non-dark background (a wall). With colour frames the hand
  is found by its skin colour, in one of two ways (``skin``, the tracker's
  ``wall_skin``): ``chroma``, the wall's chroma (the frame's median Cr, Cb) is
  the reference and skin departs from it toward red (Cr - Cb rises by some 30
  levels on the real footage, where the wall's spread is 2-3); or ``sat`` (the
  default), the HSV saturation S = (max - min) / max of B, G, R against the
  wall's median S. Video keeps chroma at half resolution and in 16 px blocks,
  so the Cr - Cb map of the real footage (1280x720 H.264) is blurred and blocky
  and its fingertips fade out (less lit, less chroma); S divides by the
  full-resolution brightness and gives the fingers' outline sharply (wall S
  about 25, hand 80-115 there). With grey
  frames only, the wall's illumination is modelled as a smooth image, the
  median of the frame over a neighbourhood larger than the hand, and the hand
  is where the frame departs from it by a few noise sigmas (weaker: a lit
  wall and a hand can have the same grey level).

Both give an 8-bit mask (255 = hand or other foreground) and the hand's
polarity (+1 brighter than the background, -1 darker), which the template
correlation needs.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import cv2
import numpy as np


WALL_BLUR = 1.5  # px: grey on a wall is compared with its model after this blur (noise)


@dataclass
class Background:
    kind: str  # "dark" | "wall"
    threshold: float  # dark: grey level; wall: |frame - model| in grey levels
    model: np.ndarray | None = None  # wall: float32 (H, W), the background's grey level
    noise: float = 2.0  # grey levels, robust std of the background
    polarity: int = 1  # +1: the hand is brighter than the background
    chroma: tuple[float, float] | None = None  # wall, colour frames: the wall's (Cr, Cb)
    chroma_threshold: float = 14.0  # skin: (Cr - Cr0) - (Cb - Cb0) above this
    skin: str = "chroma"  # wall, colour frames: "chroma" (Cr - Cb) or "sat" (HSV saturation), SKIN_MODES
    sat0: float = 0.0  # "sat": the wall's saturation (median, OpenCV's 0-255)
    sat_threshold: float = 40.0  # "sat": skin where S - sat0 exceeds this


def _robust_std(x: np.ndarray) -> float:
    med = np.median(x)
    return float(1.4826 * np.median(np.abs(x - med)))


def wall_model(grey: np.ndarray) -> np.ndarray:
    """The smooth background image of a wall: a wide median of the frame (float32, (H, W))."""
    return wall_model_u8(grey).astype(np.float32)


def mask_box(m: np.ndarray, pad: int) -> tuple[int, int, int, int] | None:
    """The bounds (y0, y1, x0, x1), ends exclusive, of the set pixels of mask ``m`` (H, W) grown by ``pad`` px
    and clipped to the frame; None where none is set. From the rows' and columns' any() (the same bounds as
    ``np.nonzero``'s min / max, without listing every pixel)."""
    ys = np.flatnonzero(m.any(axis=1))
    if ys.size == 0:
        return None
    xs = np.flatnonzero(m.any(axis=0))
    h, w = m.shape
    return (max(0, int(ys[0]) - pad), min(h, int(ys[-1]) + pad + 1),
            max(0, int(xs[0]) - pad), min(w, int(xs[-1]) + pad + 1))


def wall_model_u8(grey: np.ndarray) -> np.ndarray:
    """:func:`wall_model` before its float32 cast (uint8 (H, W); vision/fastwall works on it)."""
    h, w = grey.shape
    f = 64.0 / min(h, w)
    small = cv2.resize(grey, (max(8, int(round(w * f))), max(8, int(round(h * f)))), interpolation=cv2.INTER_AREA)
    k = int(min(small.shape) * 0.6) | 1
    med = cv2.medianBlur(small, min(k, 255))
    med = cv2.blur(med, (5, 5))
    return cv2.resize(med, (w, h), interpolation=cv2.INTER_LINEAR)


def to_grey(image: np.ndarray) -> np.ndarray:
    """uint8 (H, W) grey from a grey (H, W) or BGR (H, W, 3) frame."""
    return image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)


SKIN_MODES = ("chroma", "sat")
SAT_MIN_V = 25  # "sat": pixels darker than this (V, 0-255) are not skin (S is noise there)
SAT_BLUR = 1.0  # "sat": px, the colour frame's Gaussian blur before S (5x5 kernel)
# "sat" needs a nearly grey wall (the real footage's: S about 25, skin 80-115): a wall more
# saturated than this (median S) keeps the chroma map
SAT_MAX_WALL = 50.0


_FRAME = threading.local()  # .v: [the frame, {(roi, sat0): its saturation crop}] inside a frame_scope


class frame_scope:
    """``with frame_scope(image):`` while one frame is processed (FingertipTracker.update):
    :func:`_saturation` keeps each crop it computes of that frame and gives a copy of it when the
    same crop (the same clipped roi and ``sat0``) is asked again (speed2: the real footage's wall
    path asks ~30 crops a frame, 37 % of their area the very same crops again: feature_crop and
    hand_mask of one window; a whole-frame map instead cost 7 ms a 1280x720 frame, more than the
    crops). The same floats: a repeat is the same pure computation on the same pixels. Only the
    frame object given (by identity) is served; per thread; nested scopes restore the outer one.
    The frame must not be written to inside the scope."""

    def __init__(self, image: np.ndarray):
        self.image = image

    def __enter__(self):
        self._prev = getattr(_FRAME, "v", None)
        _FRAME.v = [self.image, {}]
        return self

    def __exit__(self, *exc):
        _FRAME.v = self._prev
        return False


def _saturation(image: np.ndarray, roi: tuple[int, int, int, int], sat0: float) -> np.ndarray:
    """HSV saturation (float32, OpenCV's 0-255) of the ``roi`` crop of a BGR frame, after a
    SAT_BLUR Gaussian blur (S amplifies per-channel noise: sigma 8 grey levels raised the wall's
    median S from 25 to 38 on the real footage, 27 after the blur), ``sat0`` where V < SAT_MIN_V.
    The crop is blurred with a margin, so that it equals the same cut of the whole frame's."""
    x0, y0, x1, y1 = roi
    h, w = image.shape[:2]
    x0, y0, x1, y1 = max(0, x0), max(0, y0), min(w, x1), min(h, y1)
    if x1 <= x0 or y1 <= y0:  # (an empty cut, as slicing gives)
        return np.zeros((max(0, y1 - y0), max(0, x1 - x0)), np.float32)
    v = getattr(_FRAME, "v", None)
    key = None
    if v is not None and v[0] is image:  # (frame_scope: a crop asked again, speed2)
        key = (x0, y0, x1, y1, sat0)
        s = v[1].get(key)
        if s is not None:
            return s.copy()
    a0, b0, a1, b1 = max(0, x0 - 2), max(0, y0 - 2), min(w, x1 + 2), min(h, y1 + 2)
    c = cv2.GaussianBlur(image[b0:b1, a0:a1], (5, 5), SAT_BLUR)[y0 - b0:y1 - b0, x0 - a0:x1 - a0]
    hsv = cv2.cvtColor(c, cv2.COLOR_BGR2HSV)
    s = hsv[..., 1].astype(np.float32)
    s[hsv[..., 2] < SAT_MIN_V] = sat0
    if key is not None:
        v[1][key] = s.copy()
    return s


def classify_background(image: np.ndarray, kind: str = "auto", skin_mode: str = "chroma") -> Background:
    """Decide dark panel or wall from one frame, grey (H, W) or BGR (H, W, 3) uint8, and build its model.

    ``skin_mode`` (wall, colour frames): "chroma" or "sat", see the module docstring; the
    saturation threshold is twice the wall's robust spread of S, within [30, 60] (25 and 41 on
    the real footage); a wall whose median S exceeds SAT_MAX_WALL keeps "chroma"."""
    g = to_grey(image)
    if kind == "auto":
        dark_frac = float(np.mean(g < 50))
        kind = "dark" if dark_frac > 0.45 else "wall"
    if kind == "dark":
        otsu, _ = cv2.threshold(g, 0, 255, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
        low = g[g < otsu]
        noise = _robust_std(low[:: max(1, low.size // 20000)]) if low.size else 2.0
        base = float(np.median(low)) if low.size else 0.0
        thr = max(float(otsu) * 0.6, base + 5.0 * noise, base + 12.0)
        if otsu > base + 12.0:  # a real second mode: stay below it
            thr = min(thr, float(otsu))
        return Background("dark", thr, None, noise, 1)
    gb = cv2.GaussianBlur(g, (0, 0), WALL_BLUR)  # the grey test below works on a lightly blurred frame
    model = wall_model(g)
    diff = gb.astype(np.float32) - model
    noise = max(1.0, _robust_std(diff[::4, ::4]))
    chroma, cthr = None, 14.0
    if image.ndim == 3:
        ycc = cv2.cvtColor(image[::4, ::4], cv2.COLOR_BGR2YCrCb).astype(np.float32)
        cr0, cb0 = float(np.median(ycc[..., 1])), float(np.median(ycc[..., 2]))
        skin = (ycc[..., 1] - cr0) - (ycc[..., 2] - cb0)
        chroma, cthr = (cr0, cb0), float(np.clip(4.0 * _robust_std(skin), 10.0, 18.0))
    out = Background("wall", max(14.0, 4.0 * noise), model, noise, 1, chroma, cthr)
    if image.ndim == 3 and skin_mode == "sat":
        sat = _saturation(image, (0, 0, image.shape[1], image.shape[0]), 0.0)[::4, ::4]
        s0 = float(np.median(sat))
        if s0 <= SAT_MAX_WALL:  # (a coloured wall: as saturated as skin, the chroma map it is)
            out.skin, out.sat0 = "sat", s0
            out.sat_threshold = float(np.clip(2.0 * _robust_std(sat), 30.0, 60.0))
    return out


def feature_crop(image: np.ndarray, bg: Background, roi: tuple[int, int, int, int]) -> np.ndarray:
    """The one-channel image the templates are correlated with, cut to ``roi`` (uint8).

    Grey on a dark background (the paper). On a wall with colour frames, a skin
    map: 40 + 4 * ((Cr - Cr0) - (Cb - Cb0)), so that the wall sits near 40 and
    skin near 170 (the real footage's grey levels give a hand as bright as the
    wall in places, with dark rims, where the skin chroma stands out clearly).
    With ``skin`` "sat": 40 + (S - S0), the wall near 40 and skin near 120-160.
    """
    x0, y0, x1, y1 = roi
    if uses_skin(image, bg) and bg.skin == "sat":
        sat = _saturation(image, roi, bg.sat0)
        return np.clip(40.0 + (sat - bg.sat0), 0, 255).astype(np.uint8)
    if uses_skin(image, bg):
        ycc = cv2.cvtColor(image[y0:y1, x0:x1], cv2.COLOR_BGR2YCrCb)
        s = (ycc[..., 1].astype(np.float32) - ycc[..., 2]) - (bg.chroma[0] - bg.chroma[1])
        return np.clip(40.0 + 4.0 * s, 0, 255).astype(np.uint8)
    return to_grey(image[y0:y1, x0:x1])


def feature_threshold(bg: Background) -> float:
    """The level of :func:`feature_crop`'s image that separates hand from background."""
    if bg.kind == "dark":
        return bg.threshold
    if bg.chroma is not None and bg.skin == "sat":
        return 40.0 + bg.sat_threshold
    if bg.chroma is not None:
        return 40.0 + 4.0 * bg.chroma_threshold
    return 128.0


def uses_skin(image: np.ndarray, bg: Background) -> bool:
    """True when :func:`feature_crop` gives the skin map (polarity is then +1)."""
    return bg.kind == "wall" and bg.chroma is not None and image.ndim == 3


def hand_mask(image: np.ndarray, bg: Background, roi: tuple[int, int, int, int] | None = None,
              polarity: int | None = None) -> np.ndarray:
    """Foreground mask, uint8 (H, W) or the ``roi`` = (x0, y0, x1, y1) crop of it.

    ``image``: grey (H, W) or BGR (H, W, 3) uint8. With ``polarity`` given, only
    grey departures of that sign count (the hand's side)."""
    x0, y0, x1, y1 = roi if roi is not None else (0, 0, image.shape[1], image.shape[0])
    if uses_skin(image, bg) and bg.skin == "sat":
        return _to255(_saturation(image, (x0, y0, x1, y1), bg.sat0) - bg.sat0 > bg.sat_threshold)
    if uses_skin(image, bg):
        ycc = cv2.cvtColor(image[y0:y1, x0:x1], cv2.COLOR_BGR2YCrCb)
        cr = ycc[..., 1].astype(np.int16) - int(round(bg.chroma[0]))
        cb = ycc[..., 2].astype(np.int16) - int(round(bg.chroma[1]))
        return _to255((cr - cb) > bg.chroma_threshold)
    g = to_grey(image[y0:y1, x0:x1])  # (the grey of the crop only: the conversion is per pixel)
    if bg.kind == "wall":
        g = cv2.GaussianBlur(g, (0, 0), WALL_BLUR)
    if bg.kind == "dark":
        # cv2.threshold on uint8 compares with floor(thresh): g > t  <=>  g > floor(t), and
        # g < t  <=>  g <= ceil(t) - 1 (THRESH_BINARY_INV); the same masks, one call
        if polarity is not None and polarity < 0:
            return cv2.threshold(g, math.ceil(bg.threshold) - 1, 255, cv2.THRESH_BINARY_INV)[1]
        return cv2.threshold(g, math.floor(bg.threshold), 255, cv2.THRESH_BINARY)[1]
    diff = g.astype(np.float32) - bg.model[y0:y1, x0:x1]
    if polarity is None:
        m = np.abs(diff) > bg.threshold
    elif polarity > 0:
        m = diff > bg.threshold
    else:
        m = diff < -bg.threshold
    return _to255(m)


def _to255(m: np.ndarray) -> np.ndarray:
    """A boolean mask as uint8 0/255 (without the int64 temporary of ``m * 255``)."""
    return m.view(np.uint8) * np.uint8(255)


def masked_percentile(image: np.ndarray, mask: np.ndarray, q: float) -> float:
    """``np.percentile(image[mask], q)`` (numpy's default "linear" method) of a uint8 image
    (H, W) and its mask (bool, or uint8 0/nonzero, same shape), exactly, from the masked
    histogram (one cv2.calcHist instead of a boolean gather and a partition). ``q`` in
    percent, [0, 100]. ValueError on an empty mask (numpy: an IndexError)."""
    m = mask.view(np.uint8) if mask.dtype == np.bool_ else mask
    hist = cv2.calcHist([image], [0], m, [256], [0, 256]).ravel()
    cum = np.cumsum(hist.astype(np.int64))
    n = int(cum[-1])
    if n == 0:
        raise ValueError("masked_percentile: the mask is empty")
    # numpy's arithmetic: virtual index (n - 1) q / 100, its floor, the fraction gamma, and the
    # lerp a + (b - a) gamma (b - (b - a)(1 - gamma) from gamma 0.5 on)
    vi = (n - 1) * (np.float64(q) / 100)
    if vi >= n - 1:
        return float(np.searchsorted(cum, n - 1, side="right"))
    lo = max(0, math.floor(vi))
    a, b = (int(x) for x in np.searchsorted(cum, (lo, lo + 1), side="right"))
    t = float(vi - lo)
    d = float(b - a)
    return float(b - d * (1 - t)) if t >= 0.5 else float(a + d * t)


def fill_outside(crop: np.ndarray, mask: np.ndarray, q: float) -> np.ndarray:
    """``np.where(mask, crop, np.uint8(np.percentile(crop[mask], q))).astype(np.uint8)``,
    exactly and faster: a uint8 window (H, W) with the pixels outside ``mask`` (bool or
    uint8, same shape, not empty) set to the ``q`` percentile of those inside (the tracker's
    dark-tip search fills the background with the hand's bright level, q = 90)."""
    from handmimic.vision import fastmatch

    if fastmatch.enabled() and crop.dtype == np.uint8 and crop.ndim == 2:
        return fastmatch.fill_outside(crop, mask, q)  # (the same image, compiled: speed)
    m = mask.view(np.uint8) if mask.dtype == np.bool_ else mask
    fill = np.uint8(masked_percentile(crop, m, q))  # (a float64 to uint8 cast truncates, as there)
    out = np.full(crop.shape, fill, np.uint8)
    cv2.copyTo(crop, m, out)
    return out
