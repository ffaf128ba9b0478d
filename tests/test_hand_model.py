"""The hand model of §4: geometry, frames, conventions and constraints (eq. 6-7)."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.model import (
    HUMAN_JOINTS, LIMITS, LONG_FINGERS, HandModel, HandParams, HandPose,
    clamp_joints, constrain, limit_violations, load_hand, save_hand, zero_joints,
)


def test_initial_pose_tip_is_root_plus_finger_length():
    m = HandModel()
    pts = m.points(zero_joints())
    for f in LONG_FINGERS:
        fp = m.params.fingers[f]
        o, A = m.root_frame(f)
        np.testing.assert_allclose(pts[f], o + sum(fp.lengths) * A[:, 0], atol=1e-9)
    np.testing.assert_allclose(pts["wrist"], 0.0)


def test_root_frames_are_orthonormal_with_z_the_palm_normal():
    m = HandModel()
    for f in ("thumb",) + LONG_FINGERS:
        _, A = m.root_frame(f)
        np.testing.assert_allclose(A.T @ A, np.eye(3), atol=1e-12)
    for f in LONG_FINGERS:
        np.testing.assert_allclose(m.root_frame(f)[1][:, 2], [0, 0, 1], atol=1e-12)


def test_flexion_closes_toward_the_palm_and_aa_turns_toward_the_thumb():
    m = HandModel()
    j = zero_joints()
    j["index_mcp_fe"] = 30.0
    assert m.points(j)["index"][2] > 20.0  # toward +z, the palm side
    j = zero_joints()
    base = m.points(j)["ring"][0]
    j["ring_mcp_aa"] = 10.0
    assert m.points(j)["ring"][0] > base + 5.0  # right hand: the thumb is +x


def test_planarity_each_long_finger_stays_in_one_plane():
    m = HandModel()
    rng = np.random.default_rng(0)
    for _ in range(20):
        j = {k: rng.uniform(*LIMITS[k]) for k in LIMITS}
        for f in LONG_FINGERS:
            c = m.chain(f, j)
            n = np.cross(c[1] - c[0], c[2] - c[0])
            if np.linalg.norm(n) > 1e-6:
                n /= np.linalg.norm(n)
                assert abs((c[3] - c[0]) @ n) < 1e-9


def test_segment_lengths_are_preserved_by_any_posture():
    m = HandModel()
    rng = np.random.default_rng(1)
    j = {k: rng.uniform(*LIMITS[k]) for k in LIMITS}
    for f, fp in m.params.fingers.items():
        c = m.chain(f, j)
        np.testing.assert_allclose(np.linalg.norm(np.diff(c, axis=0), axis=1), fp.lengths, atol=1e-9)


def test_left_hand_is_the_mirror_image():
    right, left = HandModel(HandParams(side="right")), HandModel(HandParams(side="left"))
    j = zero_joints()
    j.update(index_mcp_fe=40, index_mcp_aa=10, thumb_tm_fe=30, thumb_mcp_fe=20)
    pr, pl = right.points(j), left.points(j)
    for k in pr:
        np.testing.assert_allclose(pl[k], pr[k] * [-1, 1, 1], atol=1e-9)


def test_pose_facing_camera_puts_fingers_up_and_palm_toward_camera():
    m = HandModel()
    pose = HandPose.facing_camera(500.0)
    pts = m.points(zero_joints(), pose)
    assert pts["middle"][1] < pts["wrist"][1] - 150  # up in the image: -y
    assert pts["thumb"][0] > pts["wrist"][0]  # right hand: thumb on image right
    j = zero_joints()
    j["index_mcp_fe"] = 60
    assert m.points(j, pose)["index"][2] < 500 - 20  # flexes toward the camera


def test_static_and_dynamic_constraints():
    j = {k: 500.0 for k in HUMAN_JOINTS}
    c = constrain(j)
    assert limit_violations(c) == []
    assert c["middle_mcp_aa"] == 0 and c["thumb_tm_aa"] == 0
    assert c["index_pip_fe"] == 110 and c["index_dip_fe"] == pytest.approx(110 * 2 / 3)
    assert clamp_joints({"ring_mcp_aa": -40})["ring_mcp_aa"] == -15
    assert "index_mcp_fe" in limit_violations({"index_mcp_fe": 91})


def test_scaled_hand_scales_every_point():
    m, m2 = HandModel(), HandModel(HandParams().scaled(1.15))
    j = zero_joints()
    j.update(middle_mcp_fe=45, thumb_tm_fe=20)
    for k, v in m.points(j).items():
        np.testing.assert_allclose(m2.points(j)[k], 1.15 * v, atol=1e-9)


def test_hand_file_round_trip_and_errors(tmp_path):
    p = HandParams(side="left").scaled(0.9)
    save_hand(p, tmp_path / "hand.yaml", extra={"note": "x"})
    q, extra = load_hand(tmp_path / "hand.yaml")
    assert q.side == "left" and extra == {"note": "x"}
    assert q.fingers["ring"].lengths == pytest.approx(p.fingers["ring"].lengths)
    with pytest.raises(HandmimicError, match="does not exist"):
        load_hand(tmp_path / "missing.yaml")
    (tmp_path / "bad.yaml").write_text("hand: [1, 2\n")
    with pytest.raises(HandmimicError, match="not valid YAML"):
        load_hand(tmp_path / "bad.yaml")
    (tmp_path / "nohand.yaml").write_text("x: 1\n")
    with pytest.raises(HandmimicError, match="no 'hand' key"):
        load_hand(tmp_path / "nohand.yaml")
