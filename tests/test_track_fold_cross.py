"""Both views' folded tips kept on one epipolar line (vision/fold_cross.py, ``TrackerConfig.fold_cross_r``).

A rendered R sequence (seed 12, 640x480, noise-free, the benchmark's render): both trackers find the
folded ring tip within 1 px of the truth, on one image row, by frame 42; at frame 43 the right
tracker's settle search moves it 17 px down onto another lower end while the left stays, and it stays
there to the end (the 3-D ring 19 mm off, the sequence failed). With the cross-view check the right
point goes back, and both views end on the tip. Plus the check's own logic on a synthetic rig."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.geometry.rig import Rig
from handmimic.io.sequence import Sequence
from handmimic.vision import fold_cross
from handmimic.vision.config import TrackerConfig
from handmimic.vision.kalman import PointKalman
from handmimic.vision.tracker import FingertipTracker, ViewResult


@pytest.fixture(scope="module")
def ring_fold(render_seq):
    return render_seq("R", 12)


def _run(path, cfg: TrackerConfig, last: int):
    seq = Sequence.open(path)
    lt, rt = FingertipTracker(cfg), FingertipTracker(cfg)
    state: dict = {}
    out = []
    for fr, t in zip(seq, seq.truth):
        if t["frame"] > last:
            break
        lr, rr = lt.update(fr.left), rt.update(fr.right)
        if fold_cross.active(lt, rt):
            fold_cross.hold(lt, rt, lr, rr, seq.rig, state)
        e = []
        for res, view in ((lr, "left"), (rr, "right")):
            p, q = res.points.get("ring"), t["points"]["ring"][view]
            e.append(float(np.hypot(p[0] - q[0], p[1] - q[1])) if p is not None else float("inf"))
        out.append((t["frame"], e, bool(rt.folded["ring"] and lt.folded["ring"])))
    return out


def test_fold_cross_keeps_the_right_view_on_the_folded_ring(ring_fold):
    import cv2
    cv2.setNumThreads(1)  # (as the benchmarks: the correlation's rounding depends on the thread count)
    off = _run(ring_fold, TrackerConfig(fold_cross_r=0.0), 47)
    on = _run(ring_fold, TrackerConfig(fold_cross_r=0.6), 47)
    # without the check: the right view jumps off the tip once both views hold it folded
    assert any(f >= 44 and both and e[1] > 12.0 and e[0] < 3.0 for f, e, both in off)
    # with it: from the frame both views hold the fold, both stay on the tip
    tail = [(f, e) for f, e, both in on if f >= 44]
    assert tail and all(both for f, e, both in on if f >= 44)
    assert all(e[0] < 4.0 and e[1] < 4.0 for f, e in tail), tail


class _Hand:
    radius = 8.0


class _Tr:
    """A stand-in tracker: a folded ring filter and the config."""

    def __init__(self, uv, folded=True):
        self.cfg = TrackerConfig(fold_cross_r=0.6)
        self.hand = _Hand()
        self.folded = {"index": False, "middle": False, "ring": folded}
        self.filters = {"ring": PointKalman()}
        self.filters["ring"].init(np.asarray(uv, float))


def _res(uv):
    return ViewResult(0, "tracking", {"ring": (float(uv[0]), float(uv[1]))})


def test_fold_cross_hold_logic():
    rig = Rig.ideal(640, 480, baseline_mm=60.0)
    state: dict = {}
    L, R = np.array([300.0, 250.0]), np.array([220.0, 250.0])  # one row: agree
    lt, rt = _Tr(L), _Tr(R)
    assert fold_cross.hold(lt, rt, _res(L), _res(R), rig, state) == []
    assert "ring" in state
    # the right view jumps 17 px down the finger, the left stays: the right goes back
    R2 = R + [0.0, 17.0]
    rt.filters["ring"].init(R2)
    rr = _res(R2)
    assert fold_cross.hold(lt, rt, _res(L), rr, rig, state) == ["right:ring"]
    assert np.allclose(rr.points["ring"], R, atol=1e-6)
    assert np.allclose(rt.filters["ring"].position, R, atol=1e-3)
    # the left view then jumps onto the line of the right view's put-back point: both take the new place
    R2b = R + [0.0, 14.0]
    rt.filters["ring"].init(R2b)
    assert fold_cross.hold(lt, rt, _res(L), _res(R2b), rig, state) == ["right:ring"]
    L2b = L + [0.5, 14.0]
    rr = _res(R)
    assert fold_cross.hold(lt, rt, _res(L2b), rr, rig, state) == ["right+:ring"]
    assert np.allclose(rr.points["ring"], R2b, atol=1e-6) and np.allclose(state["ring"][1], R2b)
    L, R = L2b, R2b
    # both views move down together (a real further curl): kept
    L3, R3 = L + [1.0, 12.0], R + [0.5, 12.0]
    assert fold_cross.hold(lt, rt, _res(L3), _res(R3), rig, state) == []
    assert np.allclose(state["ring"][1], R3)
    # a jump that does not restore the line (both far off): nothing to go back to, the history is dropped
    L4, R4 = L3 + [0.0, 30.0], R3 + [0.0, -20.0]
    assert fold_cross.hold(lt, rt, _res(L4), _res(R4), rig, state) == []
    assert "ring" not in state
    # not folded in one view: no check, no history
    assert fold_cross.hold(lt, _Tr(R, folded=False), _res(L), _res(R), rig, state) == [] and "ring" not in state


def test_fold_cross_key_validated():
    assert TrackerConfig().fold_cross_r >= 0.0
    with pytest.raises(Exception):
        TrackerConfig(fold_cross_r=-1.0)
