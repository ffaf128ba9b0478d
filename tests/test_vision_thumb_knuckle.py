"""TrackerConfig.thumb_knuckle_r (vision/thumb_knuckle.py): the thumb taken off a folded finger's knuckle."""

from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.geometry.rig import Rig
from handmimic.hand.calibration import HandCalibration
from handmimic.hand.ik import HandSolver
from handmimic.hand.model import HandModel, HandParams, HandPose, constrain, zero_joints
from handmimic.vision import thumb_knuckle
from handmimic.vision.config import TrackerConfig


def test_keys_are_checked_and_on_by_default():
    assert TrackerConfig().thumb_knuckle_r == 1.0
    assert TrackerConfig.from_dict({"thumb_knuckle_r": 0.0}).thumb_knuckle_r == 0.0
    for bad in ({"thumb_knuckle_r": -1.0}, {"thumb_knuckle_window_r": 0.0}, {"thumb_knuckle_away_r": -0.5},
                {"thumb_knuckle_frames": 0}, {"thumb_knuckle_fold_deg": -5.0}):
        with pytest.raises(HandmimicError, match="thumb_knuckle"):
            TrackerConfig.from_dict(bad)


def _solved(middle=(70.0, 100.0), ring=(0.0, 0.0)):
    """A solver that solved the model's own 3-D tips (the middle and ring at (MCP, PIP) deg), the model,
    the pose and the joints."""
    params = HandParams(side="right")
    pose = HandPose.facing_camera(450.0, roll_deg=8.0, offset=(10.0, -30.0))
    model = HandModel(params)
    j = constrain({**zero_joints(), "middle_mcp_fe": middle[0], "middle_pip_fe": middle[1],
                   "ring_mcp_fe": ring[0], "ring_pip_fe": ring[1], "thumb_tm_fe": 30.0, "thumb_mcp_fe": 20.0})
    solver = HandSolver(HandCalibration(params, pose.R, pose.t))
    pts = model.points(j, pose)
    solver.solve({k: pts[k] for k in ("thumb", "index", "middle", "ring", "wrist")}, palm=pose)
    return solver, model, pose, j


def test_knuckles_are_the_solved_fingers_projected_pip_joints():
    """Ground truth: the hand model's own PIP joint, DIP and tip of the folded middle, projected, for a
    solve of the model's exact tips; the open index gives none."""
    solver, model, pose, j = _solved()
    rig = Rig.ideal()
    chain = model.chain("middle", j, pose)  # MCP, PIP, DIP, tip (left camera frame, mm)
    for view in ("left", "right"):
        kn = thumb_knuckle.knuckles(solver, rig, view, 50.0)
        assert len(kn) == 1
        want = rig.project(chain[1][None], view)[0]
        assert float(np.hypot(*(kn[0] - want))) < 1.0
        body = thumb_knuckle.knuckles(solver, rig, view, 50.0, body=True)[0]
        assert body.shape == (3, 2)
        assert np.max(np.hypot(*(body - rig.project(chain[1:], view)).T)) < 1.5
    assert thumb_knuckle.knuckles(solver, rig, "left", 175.0) == []  # MCP + PIP 170 is not above 175


def _tr(cfg, kind="dark"):
    return SimpleNamespace(cfg=cfg, bg=SimpleNamespace(kind=kind))


def test_active_only_with_a_folded_middle_an_open_ring_and_the_key():
    on = TrackerConfig.from_dict({"thumb_knuckle_r": 1.0})
    solver = _solved()[0]
    assert thumb_knuckle.active(_tr(on), _tr(on), solver)
    off = TrackerConfig.from_dict({"thumb_knuckle_r": 0.0})
    assert not thumb_knuckle.active(_tr(off), _tr(off), solver)  # the key off
    assert not thumb_knuckle.active(_tr(on), None, solver)  # one view
    assert not thumb_knuckle.active(_tr(on), _tr(on), None)  # before the calibration
    assert not thumb_knuckle.active(_tr(on, "bright"), _tr(on, "bright"), solver)
    assert not thumb_knuckle.active(_tr(on), _tr(on), _solved(middle=(20.0, 20.0))[0])  # nothing folded
    assert not thumb_knuckle.active(_tr(on), _tr(on), _solved(ring=(50.0, 60.0))[0])  # ring folded: thumb_hidden's


def test_held_out_tm_s20_thumb_taken_off_the_middles_knuckle(render_seq):
    """Held-out TM seed 20 (the benchmark's render): main's thumb ends on the folded middle's PIP knuckle in
    both views, 28 mm off; with the key the views' thumbs move to the cap beside the middle and the
    sequence passes (session 21's measurement: 28.1 -> under 15 mm)."""
    from handmimic.eval.movements import evaluate_sequence

    seq = render_seq("TM", 20)
    off = evaluate_sequence(seq, {"tracker": {"thumb_knuckle_r": 0.0}})
    on = evaluate_sequence(seq)  # the default (1.0)
    assert not off["success"] and any(r.startswith("thumb") for r in off["reasons"])
    assert on["success"], on["reasons"]
