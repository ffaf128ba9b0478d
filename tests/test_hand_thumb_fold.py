"""The flexed thumb's depth from its fold posture (PipelineConfig.thumb_fold, hand/thumb_fold.py):
constructed scenes with truth, at the pool's geometry (f 554 px, baseline 50 mm, the hand at 600 mm:
1 px of disparity is ~13 mm of depth)."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand import thumb_fold as tf
from handmimic.hand import thumb_hidden as th
from handmimic.hand.model import HandModel, HandPose, zero_joints
from handmimic.pipeline import PipelineConfig

_Q = ("thumb_tm_fe", "thumb_mcp_aa", "thumb_mcp_fe", "thumb_ip_fe")
CAMS = {"left": np.zeros(3), "right": np.array([50.0, 0.0, 0.0])}
TARGET = (55.0, 0.0, 45.0, 40.0)


def _scene():
    """TIM's last frame: index and middle folded, the ring open, the thumb folded across the palm."""
    m = HandModel()
    pose = HandPose.facing_camera(600.0)
    J = zero_joints()
    J.update(index_mcp_fe=70.0, index_pip_fe=95.0, index_dip_fe=60.0,
             middle_mcp_fe=70.0, middle_pip_fe=95.0, middle_dip_fe=60.0,
             thumb_tm_fe=52.0, thumb_mcp_aa=3.0, thumb_mcp_fe=43.0, thumb_ip_fe=38.0)
    return m, pose, J


def _ray(cam, p):
    d = np.asarray(p, float) - cam
    return cam, d / np.linalg.norm(d)


def _closest(rays):
    (o1, d1), (o2, d2) = rays.values()
    A = np.array([[d1 @ d1, -d1 @ d2], [d1 @ d2, -d2 @ d2]])
    b = np.array([(o2 - o1) @ d1, (o2 - o1) @ d2])
    s, t = np.linalg.solve(A, b)
    return 0.5 * (o1 + s * d1 + o2 + t * d2)


def test_depth_from_the_posture_not_the_disparity():
    """TIM s8: both views on the tip, the right one 1.5 mm (~1.4 px) aside: the rays' meeting point is
    ~18 mm too near; the fold posterior keeps the tip on the left ray and takes its depth from the fold."""
    m, pose, J = _scene()
    tip = m.chain("thumb", J, pose)[3]
    rays = {"left": _ray(CAMS["left"], tip), "right": _ray(CAMS["right"], tip + np.array([1.5, 0.0, 0.0]))}
    assert np.linalg.norm(_closest(rays) - tip) > 15.0
    q, est = tf.refine_fold(m, pose, rays, TARGET, 10.0)
    assert np.linalg.norm(est - tip) < 6.0
    fk = th.thumb_chains(m, pose, np.array([[q[k] for k in _Q]]))[0, 3]
    assert np.linalg.norm(fk - est) < 3.0  # the mean posture's own tip: near the mean tip


def test_points_off_the_thumb_are_outvoted():
    """TM s6: both views' points consistent on the folded middle's knuckle, 25 mm from the tip (a
    stereo point the matcher accepts): the capped ray terms give way to the posture."""
    m, pose, J = _scene()
    tip = m.chain("thumb", J, pose)[3]
    off = tip + np.array([15.0, -20.0, -5.0])
    rays = {v: _ray(c, off) for v, c in CAMS.items()}
    _, est = tf.refine_fold(m, pose, rays, TARGET, 10.0)
    assert np.linalg.norm(off - tip) > 25.0
    assert np.linalg.norm(est - tip) < 12.0
    # no points at all (TIM s52, both trackers lost): the posture alone
    _, est0 = tf.refine_fold(m, pose, {}, TARGET, 10.0)
    assert np.linalg.norm(est0 - tip) < 12.0


def test_one_right_view_keeps_its_ray():
    """TIM s14 / s48: the right view on the tip, the left 30 px off: the tip stays on the right ray."""
    m, pose, J = _scene()
    tip = m.chain("thumb", J, pose)[3]
    rays = {"left": _ray(CAMS["left"], tip + np.array([-25.0, 20.0, 0.0])), "right": _ray(CAMS["right"], tip)}
    _, est = tf.refine_fold(m, pose, rays, TARGET, 10.0)
    o, d = rays["right"]
    v = est - o
    assert np.linalg.norm(v - (v @ d) * d) < 4.0  # (the posterior mean: the fold pulls it 3.2 mm aside)
    assert np.linalg.norm(est - tip) < 8.0


def test_gate():
    assert not tf.gate(None, 30.0)
    assert not tf.gate([10.0, 0.0, 15.0, 5.0], 30.0)
    assert tf.gate([20.0, 0.0, 15.0, 5.0], 30.0)


def test_beside_fold_needs_a_folded_index_or_middle():
    _, _, J = _scene()
    assert tf.beside_fold(J)
    assert tf.beside_fold(dict(J, index_mcp_fe=0.0, index_pip_fe=0.0))  # TM: the middle
    assert not tf.beside_fold(dict(J, index_mcp_fe=0.0, index_pip_fe=0.0, middle_mcp_fe=20.0, middle_pip_fe=15.0))
    # the ring alone (thumb_hidden's case) does not open it
    assert not tf.beside_fold(dict(J, index_mcp_fe=0.0, index_pip_fe=0.0, middle_mcp_fe=0.0, middle_pip_fe=0.0,
                                   ring_mcp_fe=70.0, ring_pip_fe=95.0))


def _rig_pipe(m, pose, fold):
    from handmimic.geometry.rig import Rig
    from handmimic.hand.calibration import HandCalibration
    from handmimic.pipeline import Pipeline

    K = np.array([[554.0, 0, 319.5], [0, 554.0, 239.5], [0, 0, 1]])
    rig = Rig(640, 480, K, None, K, None, np.eye(3), np.array([-50.0, 0.0, 0.0]))
    pipe = Pipeline(rig, PipelineConfig(thumb_fold=fold))
    pipe._make_solver(HandCalibration(m.params, pose.R, pose.t))
    return rig, pipe


@pytest.mark.parametrize("fold", [None, 30.0])
def test_pipeline_step(fold):
    """thumb_fold.apply: off, or the previous thumb open, nothing changes; on with a flexed previous
    thumb, the thumb's joints, xyz ("source": "fold") and the IK's thumb state become the posterior's."""
    from handmimic.hand.model import HUMAN_JOINTS

    m, pose, J = _scene()
    rig, pipe = _rig_pipe(m, pose, fold)
    tip = m.chain("thumb", J, pose)[3]
    near = tip + np.array([0.0, 0.0, -20.0])  # a stereo point 20 mm too near, on the left ray's line
    uv = {v: [float(x) for x in rig.project(tip[None], v)[0]] for v in ("left", "right")}
    uv["right"][0] += 1.6
    human = {n: float(J.get(n, 0.0)) for n in HUMAN_JOINTS}
    points = {"thumb": dict(uv, xyz=[float(x) for x in near], source="stereo")}
    assert not tf.apply(pipe, dict(human), {"thumb": dict(points["thumb"])}, None, [0.0, 0.0, 0.0, 0.0])
    # T: the thumb folds alone (no folded index / middle): nothing changes either
    t_only = dict(human, index_mcp_fe=0.0, index_pip_fe=0.0, middle_mcp_fe=0.0, middle_pip_fe=0.0)
    assert not tf.apply(pipe, t_only, {"thumb": dict(points["thumb"])}, None, [50.0, 0.0, 40.0, 35.0])
    done = tf.apply(pipe, human, points, None, [50.0, 0.0, 40.0, 35.0])
    if fold is None:
        assert not done and points["thumb"]["source"] == "stereo"
        return
    assert done and points["thumb"]["source"] == "fold"
    assert np.linalg.norm(np.asarray(points["thumb"]["xyz"]) - tip) < 6.0
    np.testing.assert_allclose(np.degrees(pipe.solver._prev["thumb"]), [human[n] for n in _Q], atol=1e-9)
    assert pipe._thumb_hidden_prev == [human[n] for n in _Q]


def test_config_keys():
    assert PipelineConfig().thumb_fold is None  # off: its prior is the renderer's fold (pipeline.py)
    assert PipelineConfig.from_dict({}).thumb_fold is None
    assert PipelineConfig.from_dict({"thumb_fold": 30}).thumb_fold == 30.0
    assert PipelineConfig.from_dict({"thumb_fold": None}).thumb_fold is None
    c = PipelineConfig.from_dict({"thumb_fold": 30, "thumb_fold_target": [50, 1, 40, 35], "thumb_fold_sigma_deg": 8})
    assert c.thumb_fold == 30.0 and c.thumb_fold_target == (50.0, 1.0, 40.0, 35.0) and c.thumb_fold_sigma_deg == 8.0
    for bad in ({"thumb_fold": -1}, {"thumb_fold_target": [1, 2, 3]}, {"thumb_fold_sigma_deg": 0}):
        with pytest.raises(HandmimicError):
            PipelineConfig.from_dict(bad)


def test_a_far_target_outvotes_a_thumb_both_views_have_right():
    """Why thumb_fold is off: with the prior's target at real thumbs' median fold (stb_counting /
    dex-right, (34, 0, 16, 36)) instead of the renderer's, both views' rays exactly on the true tip
    still lose to the prior: the tip lands far from both (TM / TIM seeds 0-19: 36 -> 2 of 40)."""
    m, pose, J = _scene()
    tip = m.chain("thumb", J, pose)[3]
    rays = {v: _ray(c, tip) for v, c in CAMS.items()}
    _, est = tf.refine_fold(m, pose, rays, TARGET, 10.0)
    assert np.linalg.norm(est - tip) < 3.0  # the target near the truth: the rays hold it
    _, far = tf.refine_fold(m, pose, rays, (34.0, 0.0, 16.0, 36.0), 10.0)
    assert np.linalg.norm(far - tip) > 10.0
