"""The thumb's own bump far from the thumb's filter (``wall_thumb_peak_far_r``,
:func:`handmimic.vision.wall_thumb_peak.far_from_filter`): the filter sits on a long finger and
index..ring are withheld. Constructed filters (no image), the key's validation and default, a grey
wall render that never runs it, and the real video's exit from its edge-on view (569-577)."""

from __future__ import annotations

from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import segment
from handmimic.vision import wall_thumb_peak as wtp
from handmimic.vision.config import TrackerConfig

RHO = 80.0  # palm radius, px
PALM = np.array([756.0, 280.0])
BUMP = np.array([858.0, 236.0])  # the thumb's own bump, 111 px from the palm centre


def _tracker(thumb_filter, far_r=1.2, wide=0.0):
    return SimpleNamespace(cfg=TrackerConfig.from_dict({"wall_thumb_peak_far_r": far_r, "wall_thumb_peak_far_wide": wide}),
                           hand=SimpleNamespace(palm_radius=RHO, radius=12.0, polarity=1), bg=None, _shape=(720, 1280),
                           filters={"thumb": SimpleNamespace(position=np.asarray(thumb_filter, float))})


def _points(**over):
    return {"thumb": tuple(BUMP), "index": (606.0, 126.0), "middle": (700.0, 150.0), "ring": (658.0, 181.0),
            "wrist": (780.0, 420.0), **over}


def test_a_filter_on_a_long_finger_far_from_the_bump_withholds_index_to_ring():
    pts = _points()
    # (the real video's 575) the thumb's filter on the index's tip, 2.3 palm radii from the bump
    assert wtp.far_from_filter(_tracker([698.0, 130.0]), None, pts, BUMP, PALM)
    assert pts["index"] is None and pts["middle"] is None and pts["ring"] is None
    assert pts["thumb"] == tuple(BUMP) and pts["wrist"] == (780.0, 420.0)  # untouched


@pytest.mark.parametrize("d_r, acts", [(0.0, False), (0.6, False), (1.19, False), (1.21, True), (2.3, True)])
def test_the_distance_in_palm_radii_decides(d_r, acts):
    # the filter straight out from the palm centre beyond the bump (always farther out than it)
    u = (BUMP - PALM) / np.linalg.norm(BUMP - PALM)
    pts = _points()
    assert wtp.far_from_filter(_tracker(BUMP + d_r * RHO * u), None, pts, BUMP, PALM) is acts
    assert (pts == _points()) is not acts


def test_a_filter_on_the_palm_is_not_on_a_long_finger():
    # nearer the palm centre than the bump (variant s7 576-578, r360 477): left alone
    pts = _points()
    assert not wtp.far_from_filter(_tracker(PALM + [-10.0, -20.0]), None, pts, BUMP, PALM)
    assert pts == _points()


def test_the_index_reported_at_the_thumbs_filter_keeps_its_label():
    # (variant s7 33) the thumb's filter joined the index on its tip: the index's own filter holds it
    q = np.array([698.0, 130.0])
    pts = _points(index=(700.0, 126.0))
    assert not wtp.far_from_filter(_tracker(q), None, pts, BUMP, PALM)
    assert pts == _points(index=(700.0, 126.0))
    pts = _points(index=(700.0 + 13.0, 126.0))  # more than a tip radius (12 px) off: acts
    assert wtp.far_from_filter(_tracker(q), None, pts, BUMP, PALM)
    assert pts["index"] is None


def _bar_mask(width: int) -> np.ndarray:
    m = np.zeros((720, 1280), np.uint8)
    cv2.circle(m, tuple(int(v) for v in PALM), 60, 255, -1)
    cv2.line(m, tuple(int(v) for v in PALM), (int(BUMP[0]) + 8, int(BUMP[1]) - 4), 255, width)  # the thumb's bump
    return m


@pytest.mark.parametrize("width, acts", [(14, False), (20, False), (30, True), (40, True)])
def test_a_bump_as_thin_as_a_long_finger_is_left_alone(monkeypatch, width, acts):
    # (variant r360 559, edge-on: the thumb-side bump 1.75 tip radii wide is the index's) the bump's
    # width (wall_thumb_peak.bump_width, twice its widest inscribed radius near the tip) against
    # wall_thumb_peak_far_wide 2 tip radii (24 px): the thumb's bumps at s0 569-577 were 2.3-2.7
    m = _bar_mask(width)
    monkeypatch.setattr(segment, "hand_mask", lambda image, bg, b, pol: m[b[1]:b[3], b[0]:b[2]])
    pts = _points()
    assert wtp.far_from_filter(_tracker([698.0, 130.0], wide=2.0), None, pts, BUMP, PALM) is acts
    assert (pts["index"] is None) is acts


def test_the_keys_defaults_and_validation():
    cfg = TrackerConfig()
    assert cfg.wall_thumb_peak_far_r == 1.2 and cfg.wall_thumb_peak_far_wide == 2.0 and cfg.wall_thumb_peak_far_reseat
    for k in ("wall_thumb_peak_far_r", "wall_thumb_peak_far_wide"):
        with pytest.raises(HandmimicError, match=k):
            TrackerConfig.from_dict({k: -0.5})


def test_never_on_a_grey_wall(never_on_grey_wall):
    never_on_grey_wall([(wtp, "far_from_filter"), (wtp, "thumb_peak")], "TIM", {"wall_thumb_peak_far_r": 1.2})


def test_the_real_videos_edge_on_exit(real_run):
    off = real_run({"wall_thumb_peak_far_r": 0.0})
    on = real_run({})  # the defaults: 1.2, wide 2, the thumb's filter moved onto its bump
    acted = [i for i, r in enumerate(on) if r.extra.get("thumb_far")]
    assert acted == [569], acted  # the first frame the thumb's own bump shows far from its filter
    assert all(on[569].points.get(k) is None for k in ("index", "middle", "ring"))
    assert np.allclose(on[569].filters["thumb"], on[569].points["thumb"], atol=1e-3)  # moved onto its bump
    # the path equal before, and again after the open hand's restart at 578
    for i in list(range(569)) + list(range(578, len(on))):
        for k in ("thumb", "index", "middle", "ring"):
            a, b = off[i].points.get(k), on[i].points.get(k)
            assert (a is None) == (b is None) and (a is None or np.hypot(a[0] - b[0], a[1] - b[1]) < 1e-3), (i, k)
    # 570-577: without the keys the thumb's filter held the index's tip and the index's coasted on
    # the wall (575, the swap); with them every tip tracked, the index on its tip (overlays:
    # x 675-710 px, y 119-154 px) right of the middle, the thumb on its bump
    assert off[575].points["index"][0] < 630
    for i in range(570, 578):
        p = on[i].points
        assert all(p.get(k) is not None for k in ("thumb", "index", "middle", "ring")), i
        assert 670 < p["index"][0] < 715 and 115 < p["index"][1] < 160, (i, p["index"])
        assert p["middle"][0] < p["index"][0] - 15 and p["thumb"][0] > p["index"][0] + 80, i
