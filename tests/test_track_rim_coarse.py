"""``thumb_rim_work_radius_px`` (speed, session 24): the thumb's rim search on the window shrunk so that
the tip radius is that many px, its peaks mapped back to the full image (Extractor._rim_tips_coarse)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision.config import TrackerConfig
from handmimic.vision.extract import Extractor


def _rim_image():
    # a bright finger ending in a half-disc at (60, 50) pointing left (-u), outlined by a dark rim,
    # on a surface of the same grey (tests/test_track_thumb.py's scene)
    img = np.full((100, 120), 180, np.uint8)
    cv2.ellipse(img, (60, 50), (10, 10), 0, 90, 270, 90, 2, cv2.LINE_AA)
    cv2.line(img, (60, 40), (110, 40), 90, 2, cv2.LINE_AA)
    cv2.line(img, (60, 60), (110, 60), 90, 2, cv2.LINE_AA)
    return img


def _best(cands, at=(60, 50)):
    return min(cands, key=lambda c: np.linalg.norm(c.uv - at))


@pytest.mark.parametrize("wr", [5.0, 4.0])
def test_coarse_rim_finds_the_tip_in_full_image_px(wr):
    img = _rim_image()
    ex = Extractor(TrackerConfig(thumb_rim_work_radius_px=wr), 10.0, 1)
    cands = ex.rim_tips(img, (0, 0))
    assert cands and all(c.rim and c.radius == 10.0 for c in cands)
    b = _best(cands)
    assert np.linalg.norm(b.uv - (60, 50)) < 1.5
    assert b.score == max(c.score for c in cands)
    assert ex._rim_sub.radius == wr  # the search ran at the small scale


def test_coarse_rim_maps_a_window_origin_back():
    # the same scene cut out at (7, 11): the candidate moves with the image, not with the window
    img = _rim_image()
    big = np.full((140, 160), 180, np.uint8)
    big[11:111, 7:127] = img
    ex = Extractor(TrackerConfig(thumb_rim_work_radius_px=5.0), 10.0, 1)
    win = big[5:115, 3:140]
    b = _best(ex.rim_tips(win, (3, 5)), at=(67, 61))
    assert np.linalg.norm(b.uv - (67, 61)) < 1.5


def test_coarse_rim_off_at_or_above_the_radius_is_the_full_search():
    img = _rim_image()
    full = Extractor(TrackerConfig(), 10.0, 1).rim_tips(img, (0, 0))
    same = Extractor(TrackerConfig(thumb_rim_work_radius_px=10.0), 10.0, 1).rim_tips(img, (0, 0))
    assert [tuple(c.uv) for c in full] == [tuple(c.uv) for c in same]
    assert [c.score for c in full] == [c.score for c in same]


def test_coarse_rim_key_validated():
    assert TrackerConfig().thumb_rim_work_radius_px == 0.0  # off by default
    with pytest.raises(HandmimicError):
        TrackerConfig(thumb_rim_work_radius_px=-1.0)
