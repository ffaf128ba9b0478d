"""fold_cross_band (vision/fold_cross.py): a folded pair on the epipolar line counts as agreed only inside
the hand's depth band around the matcher's reference depth. CH seed 2's left middle fold landed on the
line 41 px along the row from the tip (the pair 230 mm deep, the hand at 345): with the line alone that
was an agreement hold kept; with the band it is none, and a one-view jump onto such a point goes back."""

from __future__ import annotations

import numpy as np

from handmimic.geometry.rig import Rig
from handmimic.vision import fold_cross
from handmimic.vision.config import TrackerConfig
from handmimic.vision.kalman import PointKalman
from handmimic.vision.tracker import ViewResult


class _Hand:
    radius = 8.0


class _Tr:
    def __init__(self, uv, band):
        self.cfg = TrackerConfig(fold_cross_r=0.6, fold_cross_band=band)
        self.hand = _Hand()
        self.folded = {"index": False, "middle": True, "ring": False}
        self.filters = {"middle": PointKalman()}
        self.filters["middle"].init(np.asarray(uv, float))


def _res(uv):
    return ViewResult(0, "tracking", {"middle": (float(uv[0]), float(uv[1]))})


def _z(rig, pl, pr):
    return float(rig.triangulate(np.asarray([pl], float), np.asarray([pr], float))[0, 2])


def _case(band):
    rig = Rig.ideal(640, 480, baseline_mm=60.0)
    L, R = np.array([330.0, 250.0]), np.array([250.0, 250.0])
    z_ref = _z(rig, L, R)
    # the left point slides along the row until the pair lies 100 mm in front of the hand
    L2 = L.copy()
    while _z(rig, L2, R) > z_ref - 100.0:
        L2 = L2 + [1.0, 0.0]
    assert fold_cross._epi(rig, L2, R) < 1e-6  # still on the line
    lt, rt = _Tr(L, band), _Tr(R, band)
    state: dict = {}
    assert fold_cross.hold(lt, rt, _res(L), _res(R), rig, state, z_ref) == [] and "middle" in state
    lt.filters["middle"].init(L2)
    lr = _res(L2)
    moved = fold_cross.hold(lt, rt, lr, _res(R), rig, state, z_ref)
    return moved, np.asarray(lr.points["middle"]), L, L2, state


def test_band_off_keeps_the_line_alone():
    moved, p, L, L2, state = _case(False)
    assert moved == [] and np.allclose(p, L2)  # the line alone: an agreement, nothing goes back
    assert np.allclose(state["middle"][0], L2)


def test_band_on_puts_the_implausible_jump_back():
    moved, p, L, L2, state = _case(True)
    assert moved == ["left:middle"] and np.allclose(p, L, atol=1e-6)
    assert np.allclose(state["middle"][0], L)


def test_band_without_reference_depth_is_the_line():
    rig = Rig.ideal(640, 480, baseline_mm=60.0)
    L, R = np.array([330.0, 250.0]), np.array([250.0, 250.0])
    assert fold_cross._agree(rig, L, R, 4.8, None)
    z = _z(rig, L, R)
    assert fold_cross._agree(rig, L, R, 4.8, z) and not fold_cross._agree(rig, L, R, 4.8, z + 100.0)
    assert not fold_cross._agree(rig, L, R + [0.0, 10.0], 4.8, z)  # off the line
