"""A folded tip reported a tip radius above its end line outside the fist (vision/fold_end.py,
``TrackerConfig.fold_end_r``).

Constructed grey images of one folded finger seen from the front, straight down the image: the lit
finger, its dark end line on the brighter palm. A point whose end line lies 1-2 tip radii below moves to
``fold_end_inset`` radii above the line; a point with the line under a radius below (the cap on the
distal phalanx's end, where the renderer's tip lies), a line too faint, a dark region with no palm after
it, a fist and a tracker with the key off are left alone, and the tracker's filter keeps its state."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.vision import fold_distal, fold_end
from handmimic.vision.config import TrackerConfig
from handmimic.vision.kalman import PointKalman
from handmimic.vision.tracker import ViewResult

R = 10.0


def _finger(x=100, end=126, finger=190, line=80, palm=150):
    """A 200x240 grey image: the palm (``palm``), a finger column x-10..x+10 (``finger``) from row 40 down
    to ``end``, its end line (``line``, 3 px) below it, the palm again below the line."""
    g = np.full((240, 200), palm, np.uint8)
    g[40:end, x - 10:x + 11] = finger
    g[end:end + 3, x - 10:x + 11] = line
    return g


def _line(g, y):
    ts, v = fold_distal.profile(g.astype(np.float32), (100.0, y), np.array([0.0, 1.0]), R, 3 * R)
    return fold_end.end_line(ts, v, R, 1.0, 2.0, 30.0, 25.0)


def test_end_line_found_only_one_to_two_radii_below():
    g = _finger()
    assert _line(g, 112.0) == pytest.approx(15.0, abs=1.5)  # the line at row 127: 1.5 radii below
    assert _line(g, 120.0) is None  # 0.7 radii below: the point is on the distal end already
    assert _line(g, 100.0) is None  # 2.7 radii below: out of reach
    assert _line(_finger(line=170), 112.0) is None  # no darker line (15 grey levels: too faint)
    assert _line(_finger(palm=80), 112.0) is None  # a dark region below, no palm after the line


class _Hand:
    radius = R
    directions = {k: np.array([0.0, -1.0]) for k in ("index", "middle", "ring")}


class _Tr:
    def __init__(self, folded, **kw):
        self.cfg = TrackerConfig(**{"fold_end_r": 2.0, **kw})
        self.hand = _Hand()
        self._turn_est = 0.0
        self.folded = dict(folded)
        self.finger_lost = {k: False for k in folded}
        self.filters = {k: PointKalman() for k in folded}
        for k in folded:
            self.filters[k].init(np.array([100.0, 112.0]))


def test_apply_moves_the_reported_point_outside_the_fist_only():
    img = _finger()
    pts = {"index": (40.0, 60.0), "middle": (100.0, 112.0), "ring": (160.0, 60.0)}  # index/ring on flat palm
    pair = {"index": True, "middle": True, "ring": False}
    lt, rt = _Tr(pair), _Tr(pair)
    lr, rr = ViewResult(0, "tracking", dict(pts)), ViewResult(0, "tracking", dict(pts))
    assert fold_end.active(type("T", (), {"cfg": lt.cfg, "bg": type("B", (), {"kind": "dark"})()})(), None)
    moved = fold_end.apply(lt, rt, lr, rr, (img, img))
    assert moved == ["left:middle", "right:middle"]
    assert lr.points["middle"][0] == pytest.approx(100.0, abs=0.5)
    assert lr.points["middle"][1] == pytest.approx(127.0 - 9.0, abs=1.5)  # 0.9 radii above the line
    assert lr.points["index"] == pts["index"]
    assert np.allclose(lt.filters["middle"].position, [100.0, 112.0], atol=1e-3)  # reported point only
    # the fist (fold_distal's), an unfolded middle, the key off: nothing
    fist = {"index": True, "middle": True, "ring": True}
    res = ViewResult(0, "tracking", dict(pts))
    assert fold_end.apply(_Tr(fist), None, res, None, (img, None)) == [] and res.points == pts
    res = ViewResult(0, "tracking", dict(pts))
    assert fold_end.apply(_Tr({"index": True, "middle": False, "ring": False}), None, res, None, (img, None)) == []
    off = _Tr(pair, fold_end_r=0.0)
    assert not fold_end.active(type("T", (), {"cfg": off.cfg, "bg": type("B", (), {"kind": "dark"})()})(), None)


def test_config_checks():
    TrackerConfig(fold_end_r=2.0)
    with pytest.raises(HandmimicError):
        TrackerConfig(fold_end_r=0.5)  # below fold_end_min_r
    with pytest.raises(HandmimicError):
        TrackerConfig(fold_end_r=2.0, fold_end_inset=1.2)


def test_both_views_gate():
    img, flat = _finger(), np.full((240, 200), 150, np.uint8)  # the right view shows no end line
    pts = {"index": (40.0, 60.0), "middle": (100.0, 112.0), "ring": (160.0, 60.0)}
    pair = {"index": True, "middle": True, "ring": False}
    lr, rr = ViewResult(0, "tracking", dict(pts)), ViewResult(0, "tracking", dict(pts))
    assert fold_end.apply(_Tr(pair), _Tr(pair), lr, rr, (img, flat)) == ["left:middle"]
    lr, rr = ViewResult(0, "tracking", dict(pts)), ViewResult(0, "tracking", dict(pts))
    assert fold_end.apply(_Tr(pair, fold_end_both=True), _Tr(pair, fold_end_both=True), lr, rr, (img, flat)) == []
    assert lr.points == pts
    lr, rr = ViewResult(0, "tracking", dict(pts)), ViewResult(0, "tracking", dict(pts))
    assert fold_end.apply(_Tr(pair, fold_end_both=True), _Tr(pair, fold_end_both=True), lr, rr,
                          (img, img)) == ["left:middle", "right:middle"]


class _RectRig:
    """A rectified rig: the epipolar line of a left point (u, v) is the right view's row v."""

    def undistort_points(self, uv, view):
        return np.asarray(uv, float)

    def epipolar_lines(self, uv, view):
        return np.array([[0.0, 1.0, -float(p[1])] for p in uv])


def test_epipolar_gate_on_one_view_moves():
    img, flat = _finger(), np.full((240, 200), 150, np.uint8)  # only the left view moves the middle
    pts = {"index": (40.0, 60.0), "middle": (100.0, 112.0), "ring": (160.0, 60.0)}
    pair = {"index": True, "middle": True, "ring": False}
    on = dict(fold_end_epi_r=1.0)
    # the right point on the left point's row: the one-view move is made
    lr, rr = ViewResult(0, "tracking", dict(pts)), ViewResult(0, "tracking", dict(pts))
    assert fold_end.apply(_Tr(pair, **on), _Tr(pair, **on), lr, rr, (img, flat), _RectRig()) == ["left:middle"]
    # the right point 2.8 radii off that row: no move (the key off or no rig: moved as before)
    far = dict(pts, middle=(100.0, 140.0))
    lr, rr = ViewResult(0, "tracking", dict(pts)), ViewResult(0, "tracking", dict(far))
    assert fold_end.apply(_Tr(pair, **on), _Tr(pair, **on), lr, rr, (img, flat), _RectRig()) == []
    assert lr.points == pts
    lr, rr = ViewResult(0, "tracking", dict(pts)), ViewResult(0, "tracking", dict(far))
    assert fold_end.apply(_Tr(pair), _Tr(pair), lr, rr, (img, flat), _RectRig()) == ["left:middle"]
    # both views moved: the gate does not apply
    lr, rr = ViewResult(0, "tracking", dict(pts)), ViewResult(0, "tracking", dict(pts, middle=(100.0, 113.0)))
    assert fold_end.apply(_Tr(pair, **on), _Tr(pair, **on), lr, rr, (img, img), _RectRig()) == \
        ["left:middle", "right:middle"]
    with pytest.raises(HandmimicError):
        TrackerConfig(fold_end_r=2.0, fold_end_epi_r=-1.0)
