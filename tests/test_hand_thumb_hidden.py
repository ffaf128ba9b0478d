"""The thumb's tip hidden under a folded finger (hand/thumb_hidden.py): constructed scenes with
ground truth."""

import numpy as np
import pytest

from handmimic.hand import thumb_hidden as th
from handmimic.hand.model import HandModel, HandPose, zero_joints
from handmimic.pipeline import PipelineConfig

CAMS = {"left": np.zeros(3), "right": np.array([100.0, 0.0, 0.0])}


def _scene():
    """TR's last frame: the ring folded, the thumb folded under it (the renderer's ranges)."""
    m = HandModel()
    pose = HandPose.facing_camera(350.0)
    J = zero_joints()
    J.update(ring_mcp_fe=65.0, ring_pip_fe=95.0, ring_dip_fe=63.0,
             thumb_tm_fe=57.0, thumb_mcp_aa=2.0, thumb_mcp_fe=48.0, thumb_ip_fe=42.0)
    return m, pose, J


def _unit(v):
    return v / np.linalg.norm(v)


def _closest(rays):
    """The stereo answer: the midpoint of the two rays' closest approach."""
    (o1, d1), (o2, d2) = [(o, _unit(d)) for o, d in rays.values()]
    A = np.array([[d1 @ d1, -d1 @ d2], [d1 @ d2, -d2 @ d2]])
    b = np.array([(o2 - o1) @ d1, (o2 - o1) @ d2])
    s, t = np.linalg.solve(A, b)
    return 0.5 * (o1 + s * d1 + o2 + t * d2)


@pytest.mark.parametrize("side", ["right", "left"])
def test_thumb_chains_match_the_model(side):
    from handmimic.hand.model import HandParams

    m = HandModel(HandParams(side=side))
    pose = HandPose.facing_camera(350.0, roll_deg=20.0)
    rng = np.random.default_rng(3)
    Q = np.column_stack([rng.uniform(0, 70, 20), rng.uniform(-15, 15, 20), rng.uniform(0, 90, 20),
                         rng.uniform(0, 90, 20)])
    C = th.thumb_chains(m, pose, Q)
    for q, c in zip(Q, C):
        J = dict(zip(("thumb_tm_fe", "thumb_mcp_aa", "thumb_mcp_fe", "thumb_ip_fe"), q))
        np.testing.assert_allclose(c, m.chain("thumb", J, pose), atol=1e-6)


def test_hidden_tip_found_behind_the_folded_ring():
    m, pose, J = _scene()
    ch = m.chain("thumb", J, pose)
    tip = ch[3]
    occ = th.occluders(m, pose, J)
    assert len(occ) == 1  # the ring only
    for c in CAMS.values():  # the construction: the tip is hidden from both cameras
        assert th._uncovered(tip[None], c, occ)[0] <= 0
    # the trackers stop where the thumb's body goes under the ring: the IP joint (left), a
    # little along the distal phalanx (right)
    rays = {"left": (CAMS["left"], ch[2] - CAMS["left"]),
            "right": (CAMS["right"], ch[2] + 0.15 * (ch[3] - ch[2]) - CAMS["right"])}
    stereo = _closest(rays)
    assert np.linalg.norm(stereo - tip) > 12.0  # the tip solved on those points fails (15 mm)
    out = th.refine(m, pose, J, rays, CAMS, q_prev=[45.0, 1.0, 38.0, 33.0])  # the pose before it hid
    assert out is not None
    q, est, covered = out
    assert sorted(covered) == ["left", "right"]
    assert np.linalg.norm(est - tip) < 10.0
    assert np.linalg.norm(est - tip) < 0.75 * np.linalg.norm(stereo - tip)
    # the joints inside eq. 6 and the reported tip the model's (within the posterior's spread)
    assert 0.0 <= q["thumb_tm_fe"] <= 70.0 and -15.0 <= q["thumb_mcp_aa"] <= 15.0
    assert 0.0 <= q["thumb_mcp_fe"] <= 90.0 and 0.0 <= q["thumb_ip_fe"] <= 90.0
    fk = th.thumb_chains(m, pose, np.array([[q[k] for k in ("thumb_tm_fe", "thumb_mcp_aa",
                                                             "thumb_mcp_fe", "thumb_ip_fe")]]))[0, 3]
    assert np.linalg.norm(fk - est) < 8.0


def test_visible_tip_or_no_folded_finger_left_alone():
    m, pose, J = _scene()
    # the thumb open beside the folded ring: its tip's rays are on no folded finger
    J2 = dict(J, thumb_tm_fe=0.0, thumb_mcp_aa=0.0, thumb_mcp_fe=0.0, thumb_ip_fe=0.0)
    tip = m.chain("thumb", J2, pose)[3]
    rays = {v: (c, tip - c) for v, c in CAMS.items()}
    assert th.refine(m, pose, J2, rays, CAMS) is None
    # no finger folded: nothing can hide the tip
    J3 = dict(J, ring_mcp_fe=0.0, ring_pip_fe=0.0, ring_dip_fe=0.0)
    ch = m.chain("thumb", J3, pose)
    rays = {v: (c, ch[2] - c) for v, c in CAMS.items()}
    assert th.refine(m, pose, J3, rays, CAMS) is None
    assert th.refine(m, pose, J, {}, CAMS) is None


@pytest.mark.parametrize("value", [True, False])
def test_config_key(value):
    assert PipelineConfig.from_dict({"thumb_hidden": value}).thumb_hidden is value
    assert PipelineConfig().thumb_hidden is True


def test_pipeline_step_replaces_the_thumb():
    """thumb_hidden.apply on a Pipeline: the tracked points at the thumb's body under the ring
    (projected with the rig) give a thumb xyz near the hidden tip, marked "hidden", and the IK's
    thumb state moves there; a frame without the occlusion leaves everything alone."""
    from handmimic.geometry.rig import Rig
    from handmimic.hand.calibration import HandCalibration
    from handmimic.hand.model import HUMAN_JOINTS
    from handmimic.pipeline import Pipeline

    m, pose, J = _scene()
    K = np.array([[600.0, 0, 320], [0, 600.0, 240], [0, 0, 1]])
    rig = Rig(640, 480, K, None, K, None, np.eye(3), np.array([-100.0, 0.0, 0.0]))
    np.testing.assert_allclose(rig.camera_center("right"), CAMS["right"], atol=1e-9)
    pipe = Pipeline(rig)
    pipe._make_solver(HandCalibration(m.params, pose.R, pose.t))
    ch = m.chain("thumb", J, pose)
    body = {"left": ch[2], "right": ch[2] + 0.15 * (ch[3] - ch[2])}
    points = {"thumb": {v: [float(x) for x in rig.project(body[v][None], v)[0]] for v in ("left", "right")}}
    points["thumb"]["xyz"] = [0.0, 0.0, 0.0]
    human = {n: float(J.get(n, 0.0)) for n in HUMAN_JOINTS}
    pipe._thumb_hidden_prev = [45.0, 1.0, 38.0, 33.0]
    assert th.apply(pipe, human, points, None)
    assert points["thumb"]["source"] == "hidden"
    assert np.linalg.norm(np.asarray(points["thumb"]["xyz"]) - ch[3]) < 10.0
    np.testing.assert_allclose(np.degrees(pipe.solver._prev["thumb"]),
                               [human[n] for n in ("thumb_tm_fe", "thumb_mcp_aa", "thumb_mcp_fe", "thumb_ip_fe")],
                               atol=1e-9)
    # the ring open: nothing hides the tip, the frame is left as it was
    human2 = dict(human, ring_mcp_fe=0.0, ring_pip_fe=0.0, ring_dip_fe=0.0)
    pts2 = {"thumb": {"left": points["thumb"]["left"], "right": points["thumb"]["right"], "xyz": [1.0, 2.0, 3.0]}}
    assert not th.apply(pipe, dict(human2), pts2, None)
    assert pts2["thumb"]["xyz"] == [1.0, 2.0, 3.0] and "source" not in pts2["thumb"]
