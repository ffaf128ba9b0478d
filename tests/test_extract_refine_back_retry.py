"""Extractor.refine's second try of the back cross-section (TrackerConfig.refine_back_retry_r):
a template direction far off the finger puts the 1.5-radii back section beside the finger, the
axis is never corrected and the tip goes down the finger; the retry nearer the tip corrects it."""
import math

import cv2
import numpy as np
import pytest

from handmimic.vision.config import TrackerConfig
from handmimic.vision.extract import Extractor


def _finger(angle_deg: float, r: float = 11.0, size: int = 120):
    """A bright open finger (a capsule, shaded across) on black, pointing at angle_deg from up
    (clockwise, image coords); returns (image, tip centre, unit direction toward the tip)."""
    a = math.radians(angle_deg)
    d = np.array([math.sin(a), -math.cos(a)])
    tip = np.array([60.3, 40.6])
    base = tip - 90.0 * d
    s = 8  # drawn at 8x, reduced (antialiased edge)
    big = np.zeros((size * s, size * s), np.float32)
    yy, xx = np.mgrid[0:size * s, 0:size * s]
    p = np.stack([(xx + 0.5) / s - 0.5, (yy + 0.5) / s - 0.5], -1)
    rel = p - base
    t = np.clip(rel @ d, 0.0, 90.0)
    dist = np.linalg.norm(rel - t[..., None] * d, axis=-1)
    inside = dist <= r
    big[inside] = 200.0 * np.sqrt(np.clip(1.0 - (dist[inside] / r) ** 2, 0.0, 1.0)) ** 0.3
    img = cv2.resize(big, (size, size), interpolation=cv2.INTER_AREA)
    return np.clip(img, 0, 255).astype(np.uint8), tip, d


def _refined(img, kb: float, wrong_deg: float, truth_d, r: float = 11.0):
    ex = Extractor(TrackerConfig(refine_back_retry_r=kb), r)
    cands = ex.extract_crop(img, (0, 0))
    assert cands
    c = min(cands, key=lambda q: np.linalg.norm(q.centroid - np.array([60.0, 40.0])))
    a = math.radians(wrong_deg)
    R = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    ex.reorient(c, R @ truth_d)  # the templates' direction, wrong_deg off the finger
    return ex.refine(c)


@pytest.mark.parametrize("wrong", [-55.0, -50.0, 50.0, 55.0])
def test_a_direction_far_off_is_corrected_with_the_retry(wrong):
    img, tip, d = _finger(14.0)
    off = _refined(img, 0.0, wrong, d)
    on = _refined(img, 0.75, wrong, d)
    e_off, e_on = float(np.linalg.norm(off.uv - tip)), float(np.linalg.norm(on.uv - tip))
    assert e_off > 2.0  # the bias the retry removes (the back section found no finger)
    assert e_on < 1.0
    assert float(on.direction @ d) > math.cos(math.radians(5))


def test_a_direction_near_the_finger_is_not_changed_by_the_retry():
    img, tip, d = _finger(14.0)
    off = _refined(img, 0.0, 10.0, d)
    on = _refined(img, 0.75, 10.0, d)
    assert np.allclose(off.uv, on.uv) and np.allclose(off.direction, on.direction)
    assert float(np.linalg.norm(on.uv - tip)) < 1.0


def _bent(bend_deg: float, r: float = 11.0, size: int = 140):
    """A finger whose distal phalanx (20 px, pointing 14 deg right of up) meets the middle phalanx
    bent by bend_deg (a folding finger); returns (image, tip centre, the distal direction)."""
    s = 8
    yy, xx = np.mgrid[0:size * s, 0:size * s]
    p = np.stack([(xx + 0.5) / s - 0.5, (yy + 0.5) / s - 0.5], -1)
    big = np.zeros((size * s, size * s), np.float32)
    tip = np.array([70.3, 40.6])
    a = tip
    for ang, length in ((14.0, 20.0), (14.0 + bend_deg, 80.0)):
        d = np.array([math.sin(math.radians(ang)), -math.cos(math.radians(ang))])
        b = a - length * d
        rel = p - b
        t = np.clip(rel @ d, 0.0, length)
        dist = np.linalg.norm(rel - t[..., None] * d, axis=-1)
        m = dist <= r
        big[m] = np.maximum(big[m], 200.0 * np.sqrt(np.clip(1.0 - (dist[m] / r) ** 2, 0.0, 1.0)) ** 0.3)
        a = b
    img = cv2.resize(big, (size, size), interpolation=cv2.INTER_AREA)
    return np.clip(img, 0, 255).astype(np.uint8), tip, np.array([math.sin(math.radians(14)), -math.cos(math.radians(14))])


def _refined_ex(img, kb, wrong_deg, truth_d, near, r=11.0):
    ex = Extractor(TrackerConfig(refine_back_retry_r=kb), r)
    c = min(ex.extract_crop(img, (0, 0)), key=lambda q: np.linalg.norm(q.centroid - near))
    a = math.radians(wrong_deg)
    ex.reorient(c, np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]]) @ truth_d)
    return ex.refine(c), ex


@pytest.mark.parametrize("wrong", [-50.0, 50.0])
def test_the_retry_is_taken_on_a_straight_finger_and_not_where_it_bends(wrong):
    img, tip, d = _bent(0.0)
    c, ex = _refined_ex(img, 0.75, wrong, d, tip)
    assert ex.retries == 1 and float(np.linalg.norm(c.uv - tip)) < 1.0
    img, tip, d = _bent(40.0)  # the section 2 radii back lies on the bent middle phalanx
    off, _ = _refined_ex(img, 0.0, wrong, d, tip)
    on, ex = _refined_ex(img, 0.75, wrong, d, tip)
    assert ex.retries == 0 and np.allclose(off.uv, on.uv)
