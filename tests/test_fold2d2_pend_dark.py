"""fold_cross_pend_dark (vision/fold_cross.py): a bright settle end that fold_cross.hold put back in one
view is the surface below the folded cap, not a further curl: it becomes no pending proposal, cannot
complete one, and when the other view's settle search then jumps onto the same 3-D point (both views at
once) both go back. R seed 10 in miniature: the right view's bright end 20 px below the ring tip put back
frame after frame, then the left view's dark end on the same row."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.geometry.rig import Rig
from handmimic.vision import fold_cross
from handmimic.vision.config import TrackerConfig
from handmimic.vision.kalman import PointKalman
from handmimic.vision.tracker import ViewResult


class _Hand:
    radius = 8.0


class _Tr:
    def __init__(self, uv, on):
        self.cfg = TrackerConfig(fold_cross_r=0.6, fold_cross_pend_dark=on)
        self.hand = _Hand()
        self.folded = {"index": False, "middle": False, "ring": True}
        self.filters = {"ring": PointKalman()}
        self.filters["ring"].init(np.asarray(uv, float))
        self.frame = 0
        self._settle_bright: dict = {}

    def step(self, uv=None, bright=False):
        """The next frame: the point (and filter) at ``uv`` (None: where the filter is), found by a
        bright settle end or not; returns this frame's result."""
        self.frame += 1
        if uv is not None:
            self.filters["ring"].init(np.asarray(uv, float))
        if bright:
            self._settle_bright["ring"] = self.frame
        st = self.filters["ring"].kf.statePost
        return ViewResult(self.frame, "tracking", {"ring": (float(st[0, 0]), float(st[1, 0]))})


RIG = Rig.ideal(640, 480, baseline_mm=60.0)
L, R = np.array([330.0, 250.0]), np.array([250.0, 250.0])
DOWN = np.array([0.0, 20.0])  # the surface below the folded cap, 20 px down in both views (one row)


def _start(on):
    lt, rt = _Tr(L, on), _Tr(R, on)
    state: dict = {}
    assert fold_cross.hold(lt, rt, lt.step(), rt.step(), RIG, state) == []
    return lt, rt, state


def _pt(res):
    return np.asarray(res.points["ring"], float)


@pytest.mark.parametrize("on", [False, True])
def test_bright_end_put_back_then_both_views_on_it(on):
    lt, rt, state = _start(on)
    for _ in range(3):  # the right view's bright end, off the left point's row: put back each frame
        lr, rr = lt.step(), rt.step(R + DOWN, bright=True)
        assert fold_cross.hold(lt, rt, lr, rr, RIG, state) == ["right:ring"]
        assert np.allclose(_pt(rr), R, atol=1e-6)
    # the left view's (dark) settle end on the same row, the right view's bright end again: one pair
    lr, rr = lt.step(L + DOWN), rt.step(R + DOWN, bright=True)
    moved = fold_cross.hold(lt, rt, lr, rr, RIG, state)
    if on:
        assert sorted(moved) == ["left=:ring", "right=:ring"]
        assert np.allclose(_pt(lr), L, atol=1e-6) and np.allclose(_pt(rr), R, atol=1e-6)
        assert np.allclose(state["ring"][0], L) and np.allclose(state["ring"][1], R)
        st = lt.filters["ring"].kf.statePost
        assert abs(float(st[1, 0]) - L[1]) < 1e-6  # the filter went back too
    else:
        assert moved == [] and np.allclose(_pt(lr), L + DOWN) and np.allclose(_pt(rr), R + DOWN)


@pytest.mark.parametrize("on", [False, True])
def test_bright_end_is_no_pending_proposal(on):
    lt, rt, state = _start(on)
    lr, rr = lt.step(), rt.step(R + DOWN, bright=True)
    assert fold_cross.hold(lt, rt, lr, rr, RIG, state) == ["right:ring"]
    # two frames later the left view alone jumps onto the row of the put-back bright end
    lr, rr = lt.step(), rt.step()
    assert fold_cross.hold(lt, rt, lr, rr, RIG, state) == []
    lr, rr = lt.step(L + DOWN), rt.step()
    moved = fold_cross.hold(lt, rt, lr, rr, RIG, state)
    if on:  # no proposal to meet: the left's jump goes back like any one-view jump
        assert moved == ["left:ring"] and np.allclose(_pt(lr), L, atol=1e-6) and np.allclose(_pt(rr), R)
    else:  # the pending rule: the right view takes its put-back point, both move down
        assert moved == ["right+:ring"] and np.allclose(_pt(lr), L + DOWN) and np.allclose(_pt(rr), R + DOWN)


def test_dark_end_still_pending_with_the_key():
    """The pending rule itself stays: a dark settle end put back in one view is met by the other view's
    later jump (IMR seed 1: the two views found the further curl 4 frames apart)."""
    lt, rt, state = _start(True)
    lr, rr = lt.step(), rt.step(R + DOWN)
    assert fold_cross.hold(lt, rt, lr, rr, RIG, state) == ["right:ring"]
    lr, rr = lt.step(L + DOWN), rt.step()
    assert fold_cross.hold(lt, rt, lr, rr, RIG, state) == ["right+:ring"]
    assert np.allclose(_pt(lr), L + DOWN) and np.allclose(_pt(rr), R + DOWN)


def test_bright_end_cannot_complete_a_dark_proposal():
    lt, rt, state = _start(True)
    lr, rr = lt.step(L + DOWN), rt.step()  # the left's dark end put back: a proposal
    assert fold_cross.hold(lt, rt, lr, rr, RIG, state) == ["left:ring"]
    lr, rr = lt.step(), rt.step(R + DOWN, bright=True)  # the right's bright end on its row
    assert fold_cross.hold(lt, rt, lr, rr, RIG, state) == ["right:ring"]
    assert np.allclose(_pt(lr), L, atol=1e-6) and np.allclose(_pt(rr), R, atol=1e-6)
