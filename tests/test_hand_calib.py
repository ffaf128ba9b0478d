"""Hand calibration (§4.1): recovers the renderer's hand, frames of eq. 8, hand.yaml, the CLI."""

import numpy as np
import pytest

from handmimic.cli import main
from handmimic.errors import HandmimicError
from handmimic.hand.calibration import HandCalibration, calibrate_hand, calibrate_hand_from_sequence
from handmimic.hand.ik import HandSolver
from handmimic.hand.model import FINGERS, TRACKED_FINGERS, HandModel, HandPose, zero_joints
from handmimic.synth.movements import make_trajectory


def _truth_frames(traj):
    m = HandModel(traj.params)
    return [m.points(j, p) for j, p in zip(traj.joints, traj.poses)]


@pytest.mark.parametrize("seed,side", [(0, "right"), (1, "right"), (2, "left"), (5, "right")])
def test_recovers_the_renderers_hand_within_3mm_per_segment(seed, side):
    traj = make_trajectory("CAL", seed, side=side)
    cal = calibrate_hand(_truth_frames(traj))
    assert cal.side == side
    for f in FINGERS:
        got, want = np.array(cal.params.fingers[f].lengths), np.array(traj.params.fingers[f].lengths)
        assert np.abs(got - want).max() < 3.0, f
        assert np.linalg.norm(np.subtract(cal.params.fingers[f].root, traj.params.fingers[f].root)) < 3.0, f
    assert cal.motion_residual_mm < 0.5
    np.testing.assert_allclose(cal.palm_R, traj.poses[0].R, atol=0.02)
    np.testing.assert_allclose(cal.wrist, traj.poses[0].t, atol=1e-6)


def test_noisy_points_still_within_3mm():
    traj = make_trajectory("CAL", 4)
    rng = np.random.default_rng(0)
    frames = [{k: v + rng.normal(0, 1.5, 3) for k, v in fr.items()} for fr in _truth_frames(traj)]
    cal = calibrate_hand(frames)
    for f in TRACKED_FINGERS:
        assert np.abs(np.subtract(cal.params.fingers[f].lengths, traj.params.fingers[f].lengths)).max() < 3.0


def test_frames_of_eq8_map_the_model_tips_into_the_root_frames():
    traj = make_trajectory("CAL", 3)
    cal = calibrate_hand(_truth_frames(traj))
    T = cal.root_transforms()
    pts = cal.model.points(zero_joints(), cal.pose)
    for f in TRACKED_FINGERS:
        ft_h = pts[f] - cal.wrist  # T_c^h: the hand frame has the camera's axes
        ft_fr = np.linalg.solve(T[f][:3, :3], ft_h - T[f][:3, 3])
        np.testing.assert_allclose(ft_fr, [sum(cal.params.fingers[f].lengths), 0, 0], atol=1e-6)
    n, d = cal.palm_plane()
    assert n @ cal.wrist == pytest.approx(d)
    assert n @ -cal.wrist > 0  # the palm faces the cameras


def test_hand_yaml_round_trip(tmp_path):
    traj = make_trajectory("CAL", 1)
    cal = calibrate_hand(_truth_frames(traj))
    cal.save(tmp_path / "hand.yaml")
    back = HandCalibration.load(tmp_path / "hand.yaml")
    np.testing.assert_allclose(back.palm_R, cal.palm_R)
    np.testing.assert_allclose(back.wrist, cal.wrist)
    assert back.params.to_dict() == cal.params.to_dict()
    r1 = HandSolver(cal).solve(_truth_frames(traj)[40])
    r2 = HandSolver(back).solve(_truth_frames(traj)[40])
    assert r1.joints == pytest.approx(r2.joints)


def test_keep_lengths_fits_only_the_pose():
    traj = make_trajectory("I", 2)
    frames = _truth_frames(traj)
    cal = calibrate_hand(frames, base=traj.params, keep_lengths=True)
    assert cal.params.to_dict() == traj.params.to_dict()
    np.testing.assert_allclose(cal.palm_R, traj.poses[0].R, atol=1e-6)


def test_bad_input_is_one_clear_error():
    with pytest.raises(HandmimicError, match="lack the points"):
        calibrate_hand([{"wrist": [0, 0, 500], "index": [0, -150, 500]}] * 10)
    with pytest.raises(HandmimicError, match="at least one frame"):
        calibrate_hand([])
    pose = HandPose.facing_camera(500.0)
    pts = HandModel().points(zero_joints(), pose)
    with pytest.raises(HandmimicError, match="units"):
        calibrate_hand([{k: v / 1000.0 + [0, 0, 0.5] for k, v in pts.items()}])  # metres, not mm


@pytest.fixture(scope="module")
def cal_sequence(tmp_path_factory):
    from handmimic.synth.sequence import generate_sequence

    return generate_sequence("CAL", 6, tmp_path_factory.mktemp("seq") / "cal", frames=60, noise=2.0)


def test_calibration_from_tracked_and_reconstructed_points(cal_sequence):
    """The whole §4.1 path on rendered images: tracker, §3.3 matcher, triangulation, fit."""
    from handmimic.io.sequence import Sequence

    seq = Sequence.open(cal_sequence)
    hand = make_trajectory("CAL", 6).params
    cal = calibrate_hand_from_sequence(seq)
    for f in ("index", "middle", "ring"):
        err = np.abs(np.subtract(cal.params.fingers[f].lengths, hand.fingers[f].lengths)).max()
        assert err < 3.0, (f, err)


def test_cli_writes_hand_yaml_and_picture(cal_sequence, tmp_path, capsys):
    out = tmp_path / "hand.yaml"
    assert main(["calibrate", "hand", "--seq", str(cal_sequence), "--out", str(out), "--truth"]) == 0
    assert out.is_file() and (tmp_path / "hand.png").is_file()
    cal = HandCalibration.load(out)
    assert cal.side == "right"
    assert "wrote" in capsys.readouterr().out


def test_cli_missing_sequence_is_one_line(tmp_path, capsys):
    rc = main(["calibrate", "hand", "--seq", str(tmp_path / "nope"), "--out", str(tmp_path / "h.yaml")])
    err = capsys.readouterr().err
    assert rc != 0
    assert err.count("\n") == 1 and "nope" in err and "Traceback" not in err
