"""The thumb's own bump far from the thumb's filter (``wall_thumb_peak_far_r``,
:func:`handmimic.vision.wall_thumb_peak.far_from_filter`): the filter sits on a long finger and
index..ring are withheld. Constructed filters (no image), the key's validation and default, a grey
wall render that never runs it, and the real video's exit from its edge-on view (569-577)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import wall_thumb_peak as wtp
from handmimic.vision.config import TrackerConfig

RHO = 80.0  # palm radius, px
PALM = np.array([756.0, 280.0])
BUMP = np.array([858.0, 236.0])  # the thumb's own bump, 111 px from the palm centre


def _tracker(thumb_filter, far_r=1.2):
    return SimpleNamespace(cfg=TrackerConfig.from_dict({"wall_thumb_peak_far_r": far_r}),
                           hand=SimpleNamespace(palm_radius=RHO, radius=12.0),
                           filters={"thumb": SimpleNamespace(position=np.asarray(thumb_filter, float))})


def _points(**over):
    return {"thumb": tuple(BUMP), "index": (606.0, 126.0), "middle": (700.0, 150.0), "ring": (658.0, 181.0),
            "wrist": (780.0, 420.0), **over}


def test_a_filter_on_a_long_finger_far_from_the_bump_withholds_index_to_ring():
    pts = _points()
    # (the real video's 575) the thumb's filter on the index's tip, 2.3 palm radii from the bump
    assert wtp.far_from_filter(_tracker([698.0, 130.0]), pts, BUMP, PALM)
    assert pts["index"] is None and pts["middle"] is None and pts["ring"] is None
    assert pts["thumb"] == tuple(BUMP) and pts["wrist"] == (780.0, 420.0)  # untouched


@pytest.mark.parametrize("d_r, acts", [(0.0, False), (0.6, False), (1.19, False), (1.21, True), (2.3, True)])
def test_the_distance_in_palm_radii_decides(d_r, acts):
    # the filter straight out from the palm centre beyond the bump (always farther out than it)
    u = (BUMP - PALM) / np.linalg.norm(BUMP - PALM)
    pts = _points()
    assert wtp.far_from_filter(_tracker(BUMP + d_r * RHO * u), pts, BUMP, PALM) is acts
    assert (pts == _points()) is not acts


def test_a_filter_on_the_palm_is_not_on_a_long_finger():
    # nearer the palm centre than the bump (variant s7 576-578, r360 477): left alone
    pts = _points()
    assert not wtp.far_from_filter(_tracker(PALM + [-10.0, -20.0]), pts, BUMP, PALM)
    assert pts == _points()


def test_the_index_reported_at_the_thumbs_filter_keeps_its_label():
    # (variant s7 33) the thumb's filter joined the index on its tip: the index's own filter holds it
    q = np.array([698.0, 130.0])
    pts = _points(index=(700.0, 126.0))
    assert not wtp.far_from_filter(_tracker(q), pts, BUMP, PALM)
    assert pts == _points(index=(700.0, 126.0))
    pts = _points(index=(700.0 + 13.0, 126.0))  # more than a tip radius (12 px) off: acts
    assert wtp.far_from_filter(_tracker(q), pts, BUMP, PALM)
    assert pts["index"] is None


def test_the_key_is_off_by_default_and_validated():
    assert TrackerConfig().wall_thumb_peak_far_r == 0.0
    with pytest.raises(HandmimicError, match="wall_thumb_peak_far_r"):
        TrackerConfig.from_dict({"wall_thumb_peak_far_r": -0.5})


def test_never_on_a_grey_wall(never_on_grey_wall):
    never_on_grey_wall([(wtp, "far_from_filter"), (wtp, "thumb_peak")], "TIM", {"wall_thumb_peak_far_r": 1.2})


def test_the_real_videos_edge_on_exit_is_withheld(real_run):
    off, on = real_run({}), real_run({"wall_thumb_peak_far_r": 1.2})
    acted = [i for i, r in enumerate(on) if r.extra.get("thumb_far")]
    assert acted and set(acted) <= set(range(569, 578)), acted  # only where the thumb's filter sits on the index
    assert 575 in acted
    for i in acted:
        assert all(on[i].points.get(k) is None for k in ("index", "middle", "ring")), i
        assert on[i].points["thumb"] is not None
        # the thumb reported at its bump, as without the key; the filters' path is the same
        assert np.allclose(on[i].points["thumb"], off[i].points["thumb"], atol=1e-3)
    for i in range(len(on)):
        for k in on[i].filters:
            assert np.allclose(on[i].filters[k], off[i].filters[k], atol=1e-3), (i, k)
    # 575: without the key the index is reported on the wall left of the ring (the truth-based swap)
    assert off[575].points["index"] is not None and off[575].points["index"][0] < 630
