"""A one-view fold confirmed by the other view's (vision/fold_agree.py, ``TrackerConfig.fold_agree_r``).

A rendered off-default IMR sequence (seed 6, 640x480, noise 8, vary-look, lens distortion, principal
offset: pool_off2's render): the left tracker confirms the folded middle at frame 36, while the right
tracker's fold search finds the true folded end 1-5 px off on most later frames but never three frames
in a row at rest (the side-lit end jitters), so its unfolded filter stays on the knuckle and the middle
ends ~50 mm off. With the check the right view takes the end found on the left fold's epipolar line.
Plus the check's logic on a synthetic rig (stand-in trackers)."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.geometry.rig import Rig
from handmimic.vision import fold_agree, fold_id
from handmimic.vision.config import TrackerConfig
from handmimic.vision.kalman import PointKalman
from handmimic.vision.extract import Candidate
from handmimic.vision.tracker import ViewResult


@pytest.fixture(scope="module")
def imr_off(render_seq):
    return render_seq("IMR", 6, size=(640, 480), noise=8.0, distortion=True, principal_offset=True, vary_look=True)


def _last_middle(path, r):
    import cv2
    cv2.setNumThreads(1)  # (as the benchmarks)
    from handmimic.eval.movements import run_sequence_dir
    from handmimic.io.sequence import Sequence
    recs, _ = run_sequence_dir(path, {"tracker": {"fold_agree_r": r}})
    truth = {t["frame"]: t for t in Sequence.open(path).truth}
    last = recs[-1]
    g = truth[last["frame"]]["points"]["middle"]
    return float(np.linalg.norm(np.asarray(last["points"]["middle"]["xyz"]) - g["xyz"]))


def test_fold_agree_folds_the_right_middle_under_side_light(imr_off):
    mm0 = _last_middle(imr_off, 0.0)
    mm1 = _last_middle(imr_off, 0.6)
    assert mm0 > 30.0, mm0  # without: the right view's middle on its knuckle, unfolded
    assert mm1 < 15.0, mm1  # the verdict's tip criterion


class _Hand:
    radius = 8.0


class _Tr:
    """A stand-in tracker: thumb..ring filters, fold flags, the pending fold ends and the fields set."""

    def __init__(self, pts: dict, folded: dict):
        self.cfg = TrackerConfig(fold_agree_r=0.6)
        self.hand = _Hand()
        self.frame = 20
        self.folded = {k: bool(folded.get(k)) for k in pts}
        self.finger_lost = {k: False for k in pts}
        self.missed = {k: 3 for k in pts}
        self.spin, self._fold_seen, self._folded_at, self._fold_pending = {}, {}, {}, {}
        self.dirs = {k: np.array([0.0, -1.0]) for k in pts}
        self.filters = {}
        for k, uv in pts.items():
            self.filters[k] = PointKalman()
            self.filters[k].init(np.asarray(uv, float))


def _res(pts):
    return ViewResult(0, "tracking", {k: (float(v[0]), float(v[1])) for k, v in pts.items()})


def _pend(tr, name, uv, frame=None):
    c = Candidate(uv=np.asarray(uv, float), direction=np.array([0.0, 1.0]), score=0.5, count=5, radius=8.0,
                  centroid=np.asarray(uv, float))
    tr._fold_pending[name] = (tr.frame if frame is None else frame, c)


def _scene():
    rig = Rig.ideal(640, 480, baseline_mm=60.0)
    # the left view: the middle folded at row 260; the right view's middle filter on its knuckle (row 220)
    Lp = {"thumb": np.array([400.0, 300.0]), "index": np.array([280.0, 140.0]),
          "middle": np.array([310.0, 260.0]), "ring": np.array([340.0, 150.0])}
    Rp = {"thumb": np.array([330.0, 300.0]), "index": np.array([210.0, 140.0]),
          "middle": np.array([242.0, 220.0]), "ring": np.array([270.0, 150.0])}
    z_ref = float(rig.triangulate(Lp["middle"][None], np.array([[240.0, 260.0]]))[0, 2])
    lt, rt = _Tr(Lp, {"middle": True}), _Tr(Rp, {})
    lt._folded_at["middle"] = lt.frame - 3  # held folded fold_agree_after (3) frames
    return rig, lt, rt, _res(Lp), _res(Rp), z_ref


def test_fold_agree_takes_the_pending_end_on_the_line():
    rig, lt, rt, lr, rr, z_ref = _scene()
    assert fold_agree.active(lt, rt) is False  # (no background model: the stand-in is no dark-background run)
    _pend(rt, "middle", (240.0, 261.0))
    assert fold_agree.apply(lt, rt, lr, rr, rig, z_ref) == ["right:middle folded"]
    assert rt.folded["middle"] and rt.missed["middle"] == 0 and rt._folded_at["middle"] == rt.frame
    assert np.allclose(rr.points["middle"], [240.0, 261.0])
    assert np.allclose(rt.filters["middle"].position, [240.0, 261.0], atol=1e-3)
    assert np.allclose(rt.dirs["middle"], [0.0, 1.0])
    # the left view is left alone; a second call finds both views folded: nothing more
    assert np.allclose(lr.points["middle"], [310.0, 260.0]) and lt.folded["middle"]
    assert fold_agree.apply(lt, rt, lr, rr, rig, z_ref) == []


def test_fold_agree_left_view_from_the_right():
    rig, lt, rt, lr, rr, z_ref = _scene()
    lt.folded["middle"], rt.folded["middle"] = False, True
    rr.points["middle"] = (240.0, 260.0)
    rt._folded_at["middle"] = rt.frame - 8
    _pend(lt, "middle", (311.0, 259.5))
    assert fold_agree.apply(lt, rt, lr, rr, rig, z_ref) == ["left:middle folded"]
    assert lt.folded["middle"] and np.allclose(lr.points["middle"], [311.0, 259.5])


def test_fold_agree_needs_agreement():
    rig, lt, rt, lr, rr, z_ref = _scene()
    _pend(rt, "middle", (240.0, 272.0))  # 12 px off the left fold's epipolar row (tol 0.6 x 8 = 4.8 px)
    assert fold_agree.apply(lt, rt, lr, rr, rig, z_ref) == [] and not rt.folded["middle"]
    _pend(rt, "middle", (300.0, 260.0))  # on the row, but a 10 px disparity: far behind the hand's band
    assert fold_agree.apply(lt, rt, lr, rr, rig, z_ref) == [] and not rt.folded["middle"]
    _pend(rt, "middle", (240.0, 261.0), frame=rt.frame - 1)  # found last frame, not now
    assert fold_agree.apply(lt, rt, lr, rr, rig, z_ref) == [] and not rt.folded["middle"]
    _pend(rt, "middle", (240.0, 261.0))
    assert fold_agree.apply(lt, rt, lr, rr, rig, None) == []  # no reference depth yet
    assert fold_agree.apply(lt, rt, lr, ViewResult(0, "lost", {}), rig, z_ref) == []
    np.testing.assert_allclose(rr.points["middle"], [242.0, 220.0])


def test_fold_agree_waits_for_a_lagging_view():
    rig, lt, rt, lr, rr, z_ref = _scene()
    _pend(rt, "middle", (240.0, 261.0))
    lt._folded_at["middle"] = lt.frame - 2  # the left fold 2 frames old: the right view may confirm it itself
    assert fold_agree.apply(lt, rt, lr, rr, rig, z_ref) == [] and not rt.folded["middle"]
    lt._folded_at["middle"] = lt.frame - 3
    assert fold_agree.apply(lt, rt, lr, rr, rig, z_ref) == ["right:middle folded"]


def test_fold_agree_skips_another_fingers_tip_and_a_fold_after_a_loss():
    rig, lt, rt, lr, rr, z_ref = _scene()
    _pend(rt, "middle", (240.0, 261.0))
    rr.points["ring"] = (243.0, 263.0)  # the right ring's tip there: that end is the ring's
    assert fold_agree.apply(lt, rt, lr, rr, rig, z_ref) == []
    rr.points["ring"] = (270.0, 150.0)
    lt.__dict__["_fold_id_lost"] = {"middle": lt.frame - 3}  # the left middle lost 3 frames ago
    assert fold_agree.apply(lt, rt, lr, rr, rig, z_ref) == []
    lt.__dict__["_fold_id_lost"] = {"middle": lt.frame - fold_id._LOST_FRAMES - 1}
    assert fold_agree.apply(lt, rt, lr, rr, rig, z_ref) == ["right:middle folded"]


def test_fold_agree_key_validated_and_off_by_default():
    assert TrackerConfig().fold_agree_r == 0.0
    with pytest.raises(HandmimicError):
        TrackerConfig(fold_agree_r=-0.5)
    with pytest.raises(HandmimicError):
        TrackerConfig(fold_agree_after=-1)
