"""A fist's folded tip held above its distal phalanx (vision/fold_distal.py, ``TrackerConfig.fold_distal_r``).

Constructed grey images of one folded finger seen from the front, straight down the image: the lit middle
phalanx, the DIP crease, the darker distal segment, its end line on the bright palm. The profile rule must
move a point held on the middle phalanx down to the distal segment, and leave a point already there, a
point over a sloping palm, and a view that is not a fist alone."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import fold_distal
from handmimic.vision.config import TrackerConfig
from handmimic.vision.kalman import PointKalman
from handmimic.vision.tracker import ViewResult

R = 10.0


def _finger(x=100, crease=120, end=142, seg=150, palm=185):
    """A 200x240 grey image: a finger column x-10..x+10; middle phalanx (190) above ``crease``, the crease
    (110, 3 px), the distal segment (``seg``) down to ``end``, the end line (90, 3 px), the palm below."""
    g = np.full((240, 200), palm, np.uint8)
    g[:, x - 10:x + 11] = palm
    g[40:crease, x - 10:x + 11] = 190
    g[crease:crease + 3, x - 10:x + 11] = 110
    g[crease + 3:end, x - 10:x + 11] = seg
    g[end:end + 3, x - 10:x + 11] = 90
    return g


def test_find_on_the_pattern_and_not_elsewhere():
    g = _finger()
    down = np.array([0.0, 1.0])
    ts, v = fold_distal.profile(g.astype(np.float32), (100.0, 112.0), down, R, 6 * R)
    t = fold_distal.find(ts, v, R, 25.0, 3.0, 0.85)
    assert t is not None and abs((112.0 + t) - (143.0 - 8.5)) < 2.0, t  # 0.85 radii above the end line
    # a point already on the distal segment: the end line, then the bright palm: nothing
    ts, v = fold_distal.profile(g.astype(np.float32), (100.0, 134.0), down, R, 6 * R)
    assert fold_distal.find(ts, v, R, 25.0, 3.0, 0.85) is None
    # below the crease a slope (not one flat segment): nothing
    s = g.copy()
    s[123:142, 90:111] = np.linspace(175, 135, 19).astype(np.uint8)[:, None]
    ts, v = fold_distal.profile(s.astype(np.float32), (100.0, 112.0), down, R, 6 * R)
    assert fold_distal.find(ts, v, R, 25.0, 3.0, 0.85) is None
    # the segment as bright as the phalanx above (no darker distal segment): nothing
    b = _finger(seg=188)
    ts, v = fold_distal.profile(b.astype(np.float32), (100.0, 112.0), down, R, 6 * R)
    assert fold_distal.find(ts, v, R, 25.0, 3.0, 0.85) is None


class _Hand:
    radius = R
    directions = {k: np.array([0.0, -1.0]) for k in ("index", "middle", "ring")}


class _Tr:
    def __init__(self, folded):
        self.cfg = TrackerConfig(fold_distal_r=3.0)
        self.hand = _Hand()
        self._turn_est = 0.0
        self.frame = 9
        self.folded = dict(folded)
        self.finger_lost = {k: False for k in folded}
        self.missed = {k: 0 for k in folded}
        self.spin, self._fold_seen, self._folded_at = {}, {}, {}
        self.filters = {k: PointKalman() for k in folded}
        for k in folded:
            self.filters[k].init(np.array([100.0, 112.0]))


def test_apply_moves_the_held_tip_in_the_fist_only():
    img = _finger()
    pts = {"index": (40.0, 60.0), "middle": (100.0, 112.0), "ring": (160.0, 60.0)}  # index/ring on flat palm
    fist = {"index": True, "middle": True, "ring": True}
    lt, rt = _Tr(fist), _Tr(fist)
    lr, rr = ViewResult(0, "tracking", dict(pts)), ViewResult(0, "tracking", dict(pts))
    state = {"middle": ("a", "b"), "_pending": {"middle": {}}}
    out = fold_distal.apply(lt, rt, lr, rr, (img, img), state)
    assert out == ["left:middle", "right:middle"]
    assert abs(lr.points["middle"][1] - 134.5) < 2.0 and abs(lr.points["middle"][0] - 100.0) < 0.5
    assert np.allclose(lt.filters["middle"].position, lr.points["middle"], atol=1e-3)
    assert "middle" not in state and "middle" not in state["_pending"]
    # a second pass: the tip is on the distal segment now, nothing moves
    assert fold_distal.apply(lt, rt, lr, rr, (img, img), state) == []
    # not a fist in the view (the ring open): nothing
    lt2 = _Tr({"index": True, "middle": True, "ring": False})
    lr2 = ViewResult(0, "tracking", dict(pts))
    assert fold_distal.apply(lt2, None, lr2, None, (img, None)) == []
    assert lr2.points["middle"] == (100.0, 112.0)


def test_apply_waits_fold_distal_after_frames():
    img = _finger()
    pts = {"index": (40.0, 60.0), "middle": (100.0, 112.0), "ring": (160.0, 60.0)}
    lt = _Tr({"index": True, "middle": True, "ring": True})
    lt.cfg = TrackerConfig(fold_distal_r=3.0, fold_distal_after=3)
    lt._folded_at = {"middle": 8}  # found folded one frame ago
    lr = ViewResult(0, "tracking", dict(pts))
    assert fold_distal.apply(lt, None, lr, None, (img, None)) == []
    lt.frame = 11
    assert fold_distal.apply(lt, None, lr, None, (img, None)) == ["left:middle"]


def test_keys():
    c = TrackerConfig()
    assert c.fold_distal_r == 0.0  # off by default
    with pytest.raises(HandmimicError):
        TrackerConfig(fold_distal_dip=0.0)
    with pytest.raises(HandmimicError):
        TrackerConfig(fold_distal_r=-1.0)
    with pytest.raises(HandmimicError):
        TrackerConfig(fold_distal_after=-1)
