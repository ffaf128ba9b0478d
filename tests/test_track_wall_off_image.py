"""A tracker whose wrist filter lies outside the image on a colour wall is lost
(``TrackerConfig.wall_lose_off_image_r``; the real video's edge-on side view carried it to
y = 1635 px with every tip still reported). Drawn open hand on a grey wall (colour frames,
segmented by saturation); the wrist filter is put off the image by hand and the point update
stubbed, so that only the rule decides."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision.tracker import FingertipTracker, TrackerConfig

from test_track_wall_open_border import _draw


def _tracker(img, **cfg):
    tr = FingertipTracker(TrackerConfig.from_dict({"method": "refined", **cfg}))
    for _ in range(6):
        tr.update(img)
    assert tr.state == "tracking"
    return tr


def _push_off(tr, img, dy_r):
    h = img.shape[0]
    x, _ = tr.filters["wrist"].position
    tr.filters["wrist"].init(np.array([x, h - 1 + dy_r * tr.hand.palm_radius]))
    tr._track_points = lambda image: tr._empty()  # (the points' update: not what is tested)
    tr.cfg.open_check_every = tr.cfg.wall_open_check_every = 0  # (no open-hand restart either)
    tr._last_open_check = tr.frame
    return tr.update(img)


@pytest.mark.parametrize("r,dy,lost", [(0.5, 1.0, True), (0.5, 0.2, False), (0.0, 3.0, False)])
def test_wrist_off_the_image_loses_the_hand(r, dy, lost):
    img = _draw((320, 260), 0)
    tr = _tracker(img, wall_lose_off_image_r=r)
    res = _push_off(tr, img, dy)
    assert (res.state == "lost") == lost, (res.state, tr.lost_reason)
    if lost:
        assert "wrist" in tr.lost_reason


def test_grey_frames_never_lose():
    img = cv2.cvtColor(_draw((320, 260), 0), cv2.COLOR_BGR2GRAY)
    tr = FingertipTracker(TrackerConfig.from_dict({"method": "refined", "wall_lose_off_image_r": 0.5}))
    for _ in range(6):
        tr.update(img)
    if tr.state != "tracking":
        pytest.skip("the grey drawn hand is not found as an open hand")
    assert _push_off(tr, img, 3.0).state == "tracking"


def test_config_is_validated():
    with pytest.raises(HandmimicError, match="wall_lose_off_image_r"):
        TrackerConfig.from_dict({"wall_lose_off_image_r": -0.5})
