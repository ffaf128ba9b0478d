"""PipelineConfig.thumb_depth_open_mm (session 14, offdef): the thumb_depth hold for an open thumb. An
open, still thumb whose stereo depth jumps along its sight line (one view's 2-D point 2.5-5 px off on a
single frame: off-default M s3) goes back to the carried depth; a real move (the hand drifting in
depth: the truth's open thumb moves at most 1.3 mm + 2 x its move across the line) is kept; off (None,
the start tree's behaviour) the jump stands."""
from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.hand import thumb_depth as td
from handmimic.hand.model import HandModel, HandPose, zero_joints
from handmimic.pipeline import PipelineConfig

_Q = ("thumb_tm_fe", "thumb_mcp_aa", "thumb_mcp_fe", "thumb_ip_fe")
CAMS = {"left": np.zeros(3), "right": np.array([100.0, 0.0, 0.0])}
MID = 0.5 * (CAMS["left"] + CAMS["right"])


class _Rig:
    def camera_center(self, v):
        return CAMS[v]


def _pipe(open_mm):
    m = HandModel()
    pose = HandPose.facing_camera(600.0)
    J = zero_joints()  # M's start: every finger open, the thumb open
    J.update(middle_mcp_fe=70.0, middle_pip_fe=95.0, middle_dip_fe=60.0)  # (M: the middle folded)
    solver = SimpleNamespace(model=m, _palm_R=pose.R, _wrist=pose.t, _prev={}, _vel_thumb=None)
    cfg = PipelineConfig(thumb_depth_jump_mm=0.0, thumb_depth_open_mm=open_mm)
    return SimpleNamespace(solver=solver, calibration=object(), config=cfg, rig=_Rig()), m, pose, J


def _along(p, cam, mm):
    u = np.asarray(p, float) - cam
    return p + mm * u / np.linalg.norm(u)


@pytest.mark.parametrize("open_mm, held", [(None, False), (2.5, True)])
def test_an_open_thumbs_depth_jump_is_held_only_with_the_key(open_mm, held):
    pipe, m, pose, J = _pipe(open_mm)
    tip = m.chain("thumb", J, pose)[3]
    q_prev = [J[n] for n in _Q]  # the open thumb: TM-FE + MCP-FE 0
    pts = {"thumb": {"xyz": list(tip), "source": "stereo"}}
    assert not td.apply(pipe, dict(J), pts, q_prev, False)  # the first frame: carried
    jumped = _along(tip, MID, -24.0)  # M s3 off-default: the right thumb 2.8 px off, 24 mm nearer
    pts = {"thumb": {"xyz": list(jumped), "source": "stereo"}}
    assert td.apply(pipe, dict(J), pts, q_prev, False) is held
    out = np.asarray(pts["thumb"]["xyz"])
    if held:
        assert pts["thumb"]["source"] == "held"
        assert abs(float(np.linalg.norm(out - tip)) - 2.5) < 0.3  # back to the carried depth + 2.5 mm
    else:
        assert pts["thumb"]["source"] == "stereo" and np.allclose(out, jumped)


def test_a_hand_drifting_in_depth_is_not_held():
    """2 mm along the sight line and 0.3 mm across in a frame (the truth's worst open-thumb frame pair,
    OH s11): within 2.5 + 2 x 0.3, kept."""
    pipe, m, pose, J = _pipe(2.5)
    tip = m.chain("thumb", J, pose)[3]
    q_prev = [J[n] for n in _Q]
    td.apply(pipe, dict(J), {"thumb": {"xyz": list(tip), "source": "stereo"}}, q_prev, False)
    u = (tip - MID) / np.linalg.norm(tip - MID)
    side = np.cross(u, [0.0, 1.0, 0.0])
    side /= np.linalg.norm(side)
    moved = tip + 2.0 * u + 0.3 * side
    pts = {"thumb": {"xyz": list(moved), "source": "stereo"}}
    assert not td.apply(pipe, dict(J), pts, q_prev, False)
    assert np.allclose(pts["thumb"]["xyz"], moved)


def test_a_flexed_thumb_keeps_the_fold_gate():
    """A flexed thumb (TM + MCP above 30) without a folded index or middle is not the open gate's."""
    pipe, m, pose, J = _pipe(2.5)
    J = dict(J, middle_mcp_fe=0.0, middle_pip_fe=0.0, thumb_tm_fe=40.0, thumb_mcp_fe=30.0)
    tip = m.chain("thumb", J, pose)[3]
    q_prev = [J[n] for n in _Q]
    td.apply(pipe, dict(J), {"thumb": {"xyz": list(tip), "source": "stereo"}}, q_prev, False)
    pts = {"thumb": {"xyz": list(_along(tip, MID, -24.0)), "source": "stereo"}}
    assert not td.apply(pipe, dict(J), pts, q_prev, False)


def test_the_key_is_read_from_a_settings_dict():
    assert PipelineConfig.from_dict({"thumb_depth_open_mm": 2.5}).thumb_depth_open_mm == 2.5
    assert PipelineConfig.from_dict({}).thumb_depth_open_mm == 2.5  # on since session 14
    assert PipelineConfig.from_dict({"thumb_depth_open_mm": None}).thumb_depth_open_mm is None
    with pytest.raises(ValueError):
        PipelineConfig(thumb_depth_open_mm=-1.0)
