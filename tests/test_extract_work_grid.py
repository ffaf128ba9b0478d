"""TrackerConfig.work_grid (session 14, offdef): the window's resampling anchored to the image's
pixel grid. Without it, cv2.resize by a non-integer factor samples a window at a phase set by the
window's own origin, so the same image gives a tip candidate that moves with the window (the
search window follows the Kalman prediction: a held thumb's 2-D point cycled 2.5 px off every 4th
frame on the vary-look M s8 render). With it the candidate is the same for every window origin."""
import math

import cv2
import numpy as np
import pytest

from handmimic.vision.config import TrackerConfig
from handmimic.vision.extract import Extractor


def _finger(angle_deg: float, r: float = 11.0, size: int = 140, light: float = 0.3):
    """A bright open finger (a capsule) on black, lit from one side (``light``: the shading's
    slant across the finger), pointing angle_deg from up; returns (image, tip centre)."""
    a = math.radians(angle_deg)
    d = np.array([math.sin(a), -math.cos(a)])
    n = np.array([-d[1], d[0]])
    tip = np.array([70.3, 45.6])
    base = tip - 100.0 * d
    s = 8
    yy, xx = np.mgrid[0:size * s, 0:size * s]
    p = np.stack([(xx + 0.5) / s - 0.5, (yy + 0.5) / s - 0.5], -1)
    rel = p - base
    t = np.clip(rel @ d, 0.0, 100.0)
    off = rel - t[..., None] * d
    dist = np.linalg.norm(off, axis=-1)
    inside = dist <= r
    across = (off @ n) / r
    shade = np.sqrt(np.clip(1.0 - (dist / r) ** 2, 0.0, 1.0)) ** 0.3 * (1.0 + light * across) / (1.0 + light)
    big = np.where(inside, 150.0 * shade, 0.0).astype(np.float32)
    img = cv2.resize(big, (size, size), interpolation=cv2.INTER_AREA)
    return np.clip(img, 0, 255).astype(np.uint8), tip


def _tips(img, grid: bool, r: float = 11.0):
    """The refined candidate nearest the tip for windows whose origin moves by 0..4 px."""
    ex = Extractor(TrackerConfig(work_grid=grid), r)
    out = []
    for dx in range(5):
        for dy in range(0, 5, 2):
            x0, y0 = 30 + dx, 8 + dy
            crop = img[y0:y0 + 72, x0:x0 + 72]
            cands = ex.extract_crop(crop, (x0, y0))
            assert cands
            c = min(cands, key=lambda q: np.linalg.norm(q.uv - np.array([70.0, 46.0])))
            out.append(ex.refine(c).uv.copy())
    return np.array(out)


@pytest.mark.parametrize("angle", [0.0, 17.0, -23.0])
def test_the_candidate_does_not_move_with_the_window(angle):
    img, tip = _finger(angle)
    on = _tips(img, True)
    spread_on = float(np.max(np.linalg.norm(on - on.mean(0), axis=1)))
    assert spread_on < 0.05  # the same work pixels whatever the window: the same point
    assert float(np.max(np.linalg.norm(on - tip, axis=1))) < 2.0


def test_without_the_grid_the_candidate_moves_with_the_window():
    """The earlier resampling: the same image, windows 1-4 px apart, candidates apart (the bug)."""
    spreads = []
    for angle in (0.0, 17.0, -23.0):
        img, _ = _finger(angle)
        off = _tips(img, False)
        spreads.append(float(np.max(np.linalg.norm(off - off.mean(0), axis=1))))
    assert max(spreads) > 0.2
