"""Initialisation from the open hand (paper §3.1, fig. 2; the set-up phase of §3).

The hand is shown open, palm toward the camera, fingers extended and slightly
spread. Then, as the paper says, the first estimate is straightforward:

1. the hand is the largest foreground component that has five fingers
   (:mod:`handmimic.vision.segment`);
2. the palm centre is the maximum of the component's distance transform, the
   palm radius its value;
3. fingers are the prominent maxima of the contour's distance from the palm
   centre (points on the image border, where the arm leaves, do not count);
4. sorted by angle around the palm centre, the five fingers run from thumb to
   little; the thumb is the end finger with the larger angular gap to its
   neighbour (it is the most spread);
5. each finger's radius is the distance transform on its axis; the tip radius
   (which scales the templates, §3.2) is the median over index..little;
6. each fingertip is then placed by the extraction of §3.2 in a window at the
   contour's outermost point;
7. the wrist point lies ``wrist_offset`` palm radii from the palm centre,
   opposite the fingers; the hand's size ``scale`` is the distance from the
   wrist to the middle fingertip.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from handmimic.vision.config import TrackerConfig
from handmimic.vision.extract import Extractor
from handmimic.vision.segment import Background, feature_crop, hand_mask, uses_skin

FIVE = ("thumb", "index", "middle", "ring", "little")
WRIST_OFFSET = 1.066  # palm radii from the palm centre to the wrist point (1.064-1.068 on three rendered hands)


@dataclass
class OpenHand:
    """The set-up measure of an open hand (px, image coordinates)."""

    tips: dict[str, np.ndarray]  # thumb..little -> (2,) centre of the rounded finger end
    directions: dict[str, np.ndarray]  # unit vectors toward each tip
    radius: float  # fingertip radius (templates' scale), px
    palm_centre: np.ndarray  # (2,)
    palm_radius: float  # px
    wrist: np.ndarray  # (2,)
    scale: float  # wrist to middle tip, px
    polarity: int  # +1: hand brighter than the background in grey
    contrast: float = 0.0  # fingertip against its background, grey levels (of the feature image)


def _contour_peaks(cnt: np.ndarray, c: np.ndarray, rho: float, shape) -> list[int]:
    """Indices of prominent maxima of |contour - c| (step 3)."""
    d = np.hypot(cnt[:, 0] - c[0], cnt[:, 1] - c[1])
    n = len(d)
    k = max(3, int(rho * 0.15))
    ker = np.ones(2 * k + 1) / (2 * k + 1)
    ds = np.convolve(np.concatenate([d[-k:], d, d[:k]]), ker, mode="valid")
    L = max(5, int(rho * 1.2))  # contour length over which a maximum must dominate
    h, w = shape
    out = []
    ext = np.concatenate([ds[-L:], ds, ds[:L]])
    if len(ext) >= n + 2 * L:
        # (speed) the window maxima at once; the few points that are their window's maximum are
        # then judged one by one, as the loop below does for every point
        top = np.lib.stride_tricks.sliding_window_view(ext, 2 * L + 1)[:n].max(axis=1)
        todo = np.flatnonzero((ds >= top) & (ds >= 1.25 * rho)).tolist()
    else:
        todo = range(n)
    for i in todo:
        seg = ext[i: i + 2 * L + 1]
        if ds[i] < seg.max() or ds[i] < 1.25 * rho:
            continue
        if out and i - out[-1] < L:
            continue
        prom = ds[i] - max(seg[:L].min(), seg[L + 1:].min())
        if prom < 0.45 * rho:
            continue
        x, y = cnt[i]
        if x <= 2 or y <= 2 or x >= w - 3 or y >= h - 3:
            continue
        out.append(i)
    return out


def _mean_at(grey, q, rad):
    x, y, r = int(round(q[0])), int(round(q[1])), max(1, int(rad))
    patch = grey[max(0, y - r): y + r + 1, max(0, x - r): x + r + 1]
    return float(patch.mean()) if patch.size else None


def find_open_hand(image: np.ndarray, bg: Background, config: TrackerConfig,
                   mask: np.ndarray | None = None, sense: float | None = None) -> OpenHand | None:
    """The open hand in a frame (grey (H, W) or BGR (H, W, 3) uint8), or None.

    Tip positions are measured in :func:`~handmimic.vision.segment.feature_crop`'s image.
    ``sense`` (+1 or -1, optional): the hand's known chirality, the sign of the thumb's angle
    around the palm centre minus the little finger's (image angles, counter-clockwise positive,
    wrapped to +-180 deg; :func:`hand_sense`); given, it decides which end of the five fingers is
    the thumb instead of step 4's larger gap (the same hand shown again, palm to the camera,
    keeps it: on the real footage a re-start after a side view took the little finger for the
    thumb, every tip one finger off)."""
    grey = feature_crop(image, bg, (0, 0, image.shape[1], image.shape[0]))
    h, w = grey.shape
    if mask is None:
        if bg.kind == "wall" and not uses_skin(image, bg):
            # grey on a wall: the hand is brighter or darker than it, not both (its shaded rims
            # would otherwise stick to it as slivers)
            for pol in (1, -1):
                hand = find_open_hand(image, bg, config, hand_mask(image, bg, polarity=pol), sense)
                if hand is not None:
                    return hand
            return None
        mask = hand_mask(image, bg)
    mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    # (speed) the components of the foreground's bounding box only, 1 px wider (their labels keep
    # the raster order), put back into a frame-sized label image; the stats shifted to the frame
    rx, ry, rw, rh = cv2.boundingRect(mask)
    if rw == 0 or rh == 0:
        return None
    rx, ry, rx1, ry1 = max(0, rx - 1), max(0, ry - 1), min(w, rx + rw + 1), min(h, ry + rh + 1)
    n, box_labels, stats, _ = cv2.connectedComponentsWithStats(mask[ry:ry1, rx:rx1], connectivity=8)
    labels = np.zeros((h, w), box_labels.dtype)
    labels[ry:ry1, rx:rx1] = box_labels
    stats[:, 0] += rx
    stats[:, 1] += ry
    order = np.argsort(-stats[1:, cv2.CC_STAT_AREA]) + 1
    min_area = 0.004 * h * w
    for lab in order[:3]:
        if stats[lab, cv2.CC_STAT_AREA] < min_area:
            break
        hand = _hand_from_component(grey, labels == lab, bg, config, uses_skin(image, bg), sense)
        if hand is not None and not on_border(hand, image, bg, config):
            return hand
    return None


def on_border(hand: OpenHand, image: np.ndarray, bg: Background, config: TrackerConfig) -> bool:
    """Whether an open hand is refused for a palm centre within ``wall_open_border_r`` palm
    radii of the image's border (``refined``, a colour wall segmented by saturation only; 0 =
    off): a palm cut by the border cannot show five fingers around it, and the real video's
    dark door frame at its left edge passes the saturation mask (with noise it was taken for
    an open hand, palm centre at x = 0)."""
    r = config.wall_open_border_r
    if r <= 0 or config.method != "refined" or not (uses_skin(image, bg) and bg.skin == "sat"):
        return False
    h, w = image.shape[:2]
    x, y = float(hand.palm_centre[0]), float(hand.palm_centre[1])
    m = r * float(hand.palm_radius)
    return min(x, y, w - 1 - x, h - 1 - y) < m


def hand_sense(thumb: np.ndarray, little: np.ndarray, palm: np.ndarray) -> float:
    """+1 when the thumb's image angle around ``palm`` exceeds the little finger's (wrapped to
    +-180 deg, counter-clockwise positive with v down), else -1 (px, (2,) each)."""
    a_t = math.atan2(-(thumb[1] - palm[1]), thumb[0] - palm[0])
    a_l = math.atan2(-(little[1] - palm[1]), little[0] - palm[0])
    return 1.0 if ((a_t - a_l + math.pi) % (2 * math.pi) - math.pi) > 0 else -1.0


def _hand_from_component(grey, comp: np.ndarray, bg: Background, cfg: TrackerConfig,
                         skin: bool = False, sense: float | None = None) -> OpenHand | None:
    m = comp.astype(np.uint8) * 255
    # (speed) the component's bounding box and a 1 px frame of background around it (where the box
    # does not reach the image border): the distance transform, its plateau and the outer contour
    # are those of the whole frame, at the offset (ox, oy)
    bx, by, bw, bh = cv2.boundingRect(m)
    ox, oy = max(0, bx - 1), max(0, by - 1)
    m = m[oy:min(m.shape[0], by + bh + 1), ox:min(m.shape[1], bx + bw + 1)]
    dt = cv2.distanceTransform(m, cv2.DIST_L2, 5)
    rho = float(dt.max())
    ys, xs = np.nonzero(dt >= 0.9 * rho)  # the plateau's centroid (the argmax wanders along it)
    c = np.array([(xs + ox).mean(), (ys + oy).mean()], float)
    if rho < 6 or rho > 0.4 * min(grey.shape):  # no palm, or no background around it
        return None
    cnts, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE, offset=(ox, oy))
    cnt = max(cnts, key=len)[:, 0, :].astype(float)
    peaks = _contour_peaks(cnt, c, rho, grey.shape)
    if len(peaks) < 5:
        return None
    pts = cnt[peaks]
    ang = np.arctan2(-(pts[:, 1] - c[1]), pts[:, 0] - c[0])
    srt = np.argsort(ang)
    pts, ang = pts[srt], ang[srt]
    if len(pts) > 5:  # keep the five most compact in angle (drop, e.g., a wrist end)
        best, bspan = None, 1e9
        m_ = len(pts)
        for s0 in range(m_):
            idx = [(s0 + q) % m_ for q in range(5)]
            span = (ang[idx[-1]] - ang[idx[0]]) % (2 * math.pi)
            if span < bspan:
                best, bspan = idx, span
        pts, ang = pts[best], ang[best]
    else:
        # rotate so that the largest gap (the arm's side) is outside the sequence
        gaps = np.diff(np.concatenate([ang, [ang[0] + 2 * math.pi]]))
        g = int(np.argmax(gaps))
        idx = [(g + 1 + q) % 5 for q in range(5)]
        pts, ang = pts[idx], ang[idx]
    ua = np.unwrap(ang)
    span = ua[-1] - ua[0]
    if not (math.radians(50) < span < math.radians(220)):
        return None
    gaps = np.diff(ua)
    if sense is not None:  # the chirality known: it says which end is the thumb
        if hand_sense(pts[0], pts[-1], c) != sense:
            pts = pts[::-1]
    elif gaps[-1] > gaps[0]:  # the thumb is the end with the larger gap
        pts = pts[::-1]
    # step 5: finger radii from the distance transform on each finger's axis
    radii = []
    dirs = []
    for p in pts:
        dvec = (p - c) / max(np.linalg.norm(p - c), 1e-9)
        dirs.append(dvec)
        vals = []
        for t in (0.35, 0.45, 0.55):
            q = p - t * rho * dvec
            x, y = int(round(q[0])) - ox, int(round(q[1])) - oy
            rr = max(1, int(0.25 * rho))
            # (the box's frame and all beyond it is background: 0, as an empty patch gives)
            patch = dt[max(0, y - rr): max(0, y + rr + 1), max(0, x - rr): max(0, x + rr + 1)]
            vals.append(float(patch.max()) if patch.size else 0.0)
        radii.append(float(np.median(vals)))
    radius = float(np.median(radii[1:]))
    if not (0.08 * rho <= radius <= 0.5 * rho):
        return None
    # polarity of the hand in grey: inside each finger against just beyond its tip
    contrast = []
    for p, dvec in zip(pts, dirs):
        inside = p - 2.0 * radius * dvec
        outside = p + 1.5 * radius * dvec
        vi = _mean_at(grey, inside, radius * 0.5)
        vo = _mean_at(grey, outside, radius * 0.5)
        if vi is not None and vo is not None:
            contrast.append(vi - vo)
    polarity = 1 if skin or not contrast or float(np.median(contrast)) >= 0 else -1
    ex = Extractor(cfg, radius, polarity)
    tips, tdirs = {}, {}
    for name, p, dvec in zip(FIVE, pts, dirs):
        guess = p - radius * dvec
        hw = int(math.ceil(2.5 * radius))
        x0, y0 = max(0, int(guess[0]) - hw), max(0, int(guess[1]) - hw)
        x1, y1 = min(grey.shape[1], int(guess[0]) + hw + 1), min(grey.shape[0], int(guess[1]) + hw + 1)
        cands = ex.extract(grey, (x0, y0, x1, y1))
        cands = [cd for cd in cands if np.linalg.norm(cd.uv - guess) < 1.5 * radius]
        if cands:
            best = ex.refine(min(cands, key=lambda cd: np.linalg.norm(cd.uv - guess) - cd.count))
            tips[name], tdirs[name] = best.uv, best.direction
        else:
            tips[name], tdirs[name] = guess, dvec
    falls = []
    for name in FIVE:
        vi = _mean_at(grey, tips[name], 0.3 * radius)
        vo = _mean_at(grey, tips[name] + 2.2 * radius * tdirs[name], 0.3 * radius)
        if vi is not None and vo is not None:
            falls.append(polarity * (vi - vo))
    contrast = float(np.median(falls)) if falls else 0.0
    fingers_dir = np.mean([dirs[k] for k in range(1, 5)], axis=0)
    fingers_dir /= max(np.linalg.norm(fingers_dir), 1e-9)
    wrist = c - WRIST_OFFSET * rho * fingers_dir
    scale = float(np.linalg.norm(tips["middle"] - wrist))
    return OpenHand(tips, tdirs, radius, c, rho, wrist, scale, polarity, contrast)
