"""StereoConfig.still_frames (vision/still_stereo.py): a still point's xyz from its 2-D points averaged
over its still run; constructed noisy views of a known 3-D point on a distorted, off-centre rig."""
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.synth.sequence import make_rig
from handmimic.vision.still_stereo import StillStereo
from handmimic.vision.stereo import StereoConfig


def _rig():
    return make_rig(baseline_mm=55.0, seed=5, distortion=True, principal_offset=True)


def _frame(rig, X, rng, sigma):
    ul = rig.project(X[None], "left")[0] + rng.normal(0, sigma, 2)
    ur = rig.project(X[None], "right")[0] + rng.normal(0, sigma, 2)
    pts = {"index": {"left": [float(ul[0]), float(ul[1])], "right": [float(ur[0]), float(ur[1])], "xyz": None}}
    xyz = {"index": rig.triangulate(ul[None], ur[None])[0]}
    pts["index"]["xyz"] = [float(v) for v in xyz["index"]]
    return pts, xyz


def test_a_still_noisy_tip_gets_the_averaged_depth():
    rig = _rig()
    X = np.array([15.0, -100.0, 640.0])  # z^2 / (f B) ~ 13 mm of depth per px of disparity
    st = StillStereo(16, 3.0, 4)
    rng = np.random.default_rng(0)
    raw, avg = [], []
    for k in range(40):
        pts, xyz = _frame(rig, X, rng, 0.7)
        raw.append(np.linalg.norm(xyz["index"] - X))
        st.apply(rig, pts, xyz)
        if k >= 15:
            assert pts["index"]["still_n"] == 16
            avg.append(np.linalg.norm(xyz["index"] - X))
            # the record's xyz is the IK's input
            assert np.allclose(pts["index"]["xyz"], xyz["index"])
    assert np.median(raw[15:]) > 5.0
    assert np.median(avg) < 0.45 * np.median(raw[15:])


def test_the_average_is_the_triangulation_of_the_mean_points():
    rig = _rig()
    X = np.array([-20.0, 30.0, 500.0])
    st = StillStereo(8, 3.0, 4)
    rng = np.random.default_rng(1)
    L, R = [], []
    for _ in range(8):
        pts, xyz = _frame(rig, X, rng, 0.5)
        L.append(pts["index"]["left"]), R.append(pts["index"]["right"])
        st.apply(rig, pts, xyz)
    want = rig.triangulate(np.mean(L, 0)[None], np.mean(R, 0)[None])[0]
    assert np.allclose(xyz["index"], want, atol=1e-9)
    # distortion included: a distortion-free triangulation of the same mean pixels differs
    assert np.linalg.norm(rig.triangulate(np.mean(L, 0)[None], np.mean(R, 0)[None], distorted=False)[0] - want) > 1.0


def test_a_moving_tip_keeps_its_own_frame():
    rig = _rig()
    st = StillStereo(16, 2.0, 4)
    rng = np.random.default_rng(2)
    for k in range(30):
        X = np.array([15.0, -100.0 + 4.0 * k, 600.0 - 3.0 * k])  # ~4-5 px a frame in each view
        pts, xyz = _frame(rig, X, rng, 0.3)
        before = xyz["index"].copy()
        changed = st.apply(rig, pts, xyz)
        assert changed == {}
        assert np.array_equal(xyz["index"], before) and "still_n" not in pts["index"]


def test_a_jump_or_a_missing_frame_starts_the_run_again():
    rig = _rig()
    st = StillStereo(16, 3.0, 4)
    rng = np.random.default_rng(3)
    A, B = np.array([0.0, -80.0, 550.0]), np.array([30.0, -60.0, 550.0])
    for _ in range(10):
        pts, xyz = _frame(rig, A, rng, 0.3)
        st.apply(rig, pts, xyz)
    assert st.last_n == {"index": 10}
    # another place (a jump onto a neighbour): the run is the new frames only, averaged from 4 on
    for k in range(4):
        pts, xyz = _frame(rig, B, rng, 0.3)
        st.apply(rig, pts, xyz)
        assert st.last_n == ({} if k < 3 else {"index": 4})
        assert np.linalg.norm(xyz["index"] - B) < 5.0
    # a frame without a reliable point clears the history
    st.apply(rig, {}, {})
    pts, xyz = _frame(rig, B, rng, 0.3)
    st.apply(rig, pts, xyz)
    assert st.last_n == {}


def test_config_validation_and_default_off():
    assert StereoConfig().still_frames == 0
    StereoConfig(still_frames=16, still_r_px=3.0, still_min_frames=4)
    for bad in ({"still_frames": 1}, {"still_r_px": 0.0}, {"still_frames": 8, "still_min_frames": 9},
                {"still_min_frames": 1}):
        with pytest.raises(HandmimicError):
            StereoConfig(**bad)
