"""Fingertip extraction of paper §3.2, step by step, on constructed images with known tips."""

import math

import numpy as np
import pytest

from handmimic.vision.config import TrackerConfig
from handmimic.vision.constructed import finger_image
from handmimic.vision.extract import Extractor, Peak, group_peaks, response_peaks
from handmimic.vision.templates import circle_template, semicircle_template, template_bank


def test_templates_shape_and_orientation():
    c = circle_template(10.0)
    assert c.image.shape == (21, 21) and c.half == 10  # the paper's 20x20 square, radius 10 (odd side)
    assert c.image[10, 10] == 1.0 and c.image[0, 0] == 0.0
    up = semicircle_template(10.0, 90.0, margin_r=0.5)
    h = up.half
    # ahead of the centre: the rounded cap (corners dark); behind: the finger's band
    assert up.image[h - 9, h] > 0.9 and up.image[h - 9, h - 8] < 0.1
    assert up.image[h + 9, h - 8] > 0.9 and up.image[h + 9, h + 8] > 0.9
    assert up.image[h, h + 14] < 0.1  # the margin
    np.testing.assert_allclose(up.direction, [0.0, -1.0], atol=1e-12)  # up is -v
    right = semicircle_template(10.0, 0.0)
    np.testing.assert_allclose(right.direction, [1.0, 0.0], atol=1e-12)
    bank = template_bank(10.0, 4)
    assert [t.angle_deg for t in bank] == [None, 0.0, 90.0, 180.0, 270.0]


def test_response_peaks_one_per_unconnected_region():
    resp = np.zeros((40, 40), np.float32)
    yy, xx = np.mgrid[0:40, 0:40]
    resp += 0.9 * np.exp(-((xx - 10) ** 2 + (yy - 12) ** 2) / 8.0)
    resp += 0.8 * np.exp(-((xx - 30) ** 2 + (yy - 25) ** 2) / 8.0)
    resp += 0.5 * np.exp(-((xx - 30) ** 2 + (yy - 5) ** 2) / 8.0)  # below the adaptive threshold
    peaks = response_peaks(resp, min_score=0.3, rel=0.75, k=3)
    assert len(peaks) == 2
    (x0, y0, s0), (x1, y1, s1) = peaks
    assert s0 > s1
    assert abs(x0 - 10) < 0.1 and abs(y0 - 12) < 0.1
    assert abs(x1 - 30) < 0.1 and abs(y1 - 25) < 0.1
    assert response_peaks(resp * 0.2, min_score=0.3, rel=0.75, k=3) == []


def test_grouping_ranks_by_size_and_takes_one_point_per_template():
    peaks = [Peak(10, 10, 0.9, 0), Peak(10.5, 10, 0.8, 1), Peak(10, 11, 0.7, 2), Peak(10.2, 10.1, 0.6, 1),
             Peak(40, 40, 0.95, 3)]
    groups = group_peaks(peaks, dist=3.0)
    assert [len(g) for g in groups] == [3, 1, 1]
    assert sorted(p.template for p in groups[0]) == [0, 1, 2]


@pytest.mark.parametrize("method", ["paper", "refined"])
@pytest.mark.parametrize("radius", [6.0, 10.0, 14.0])
def test_tip_at_known_point_and_orientation_is_found_within_1px(method, radius):
    rng = np.random.default_rng(int(radius) + (0 if method == "paper" else 100))
    cfg = TrackerConfig(method=method)
    ex = Extractor(cfg, radius)
    for _ in range(12):
        ang = float(rng.uniform(0, 360))
        tip = (60 + rng.uniform(-3, 3), 60 + rng.uniform(-3, 3))
        img = finger_image((120, 120), tip, ang, radius, noise=3.0, rng=rng)
        h = int(3 * radius)
        dx = int(rng.integers(-4, 5))
        window = (int(tip[0]) - h + dx, int(tip[1]) - h, int(tip[0]) + h + dx, int(tip[1]) + h)
        cands = ex.extract(img, window)
        assert cands, "no candidate"
        c = ex.refine(cands[0])
        assert math.hypot(c.uv[0] - tip[0], c.uv[1] - tip[1]) < 1.0
        # the direction vector points toward the tip (semicircle orientations, paper: right 0, up 90)
        truth = np.array([math.cos(math.radians(ang)), -math.sin(math.radians(ang))])
        assert float(c.direction @ truth) > math.cos(math.radians(15 if method == "paper" else 3))


def test_empty_window_gives_no_candidate():
    img = np.full((80, 80), 20, np.uint8)
    assert Extractor(TrackerConfig(), 8.0).extract(img, (10, 10, 60, 60)) == []
