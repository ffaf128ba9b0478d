"""The thumb taken as hidden under the folded ring without its tracked points
(PipelineConfig.thumb_hidden_under, hand/thumb_hidden.refine_under): constructed scenes with truth."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand import thumb_hidden as th
from handmimic.pipeline import PipelineConfig
from test_hand_thumb_hidden import CAMS, _scene

_Q = ("thumb_tm_fe", "thumb_mcp_aa", "thumb_mcp_fe", "thumb_ip_fe")


def _rig_pipe(m, pose, under):
    from handmimic.geometry.rig import Rig
    from handmimic.hand.calibration import HandCalibration
    from handmimic.pipeline import Pipeline

    K = np.array([[600.0, 0, 320], [0, 600.0, 240], [0, 0, 1]])
    rig = Rig(640, 480, K, None, K, None, np.eye(3), np.array([-100.0, 0.0, 0.0]))
    pipe = Pipeline(rig, PipelineConfig(thumb_hidden_under=under))
    pipe._make_solver(HandCalibration(m.params, pose.R, pose.t))
    return rig, pipe


def test_hidden_tip_found_without_points():
    """TR's last frame: the tip under the folded ring; from the previous posture (before it hid) the
    rayless posterior lands within 10 mm of the true tip, hidden from both cameras, and much nearer
    than the previous posture's tip."""
    m, pose, J = _scene()
    tip = m.chain("thumb", J, pose)[3]
    prev = [45.0, 1.0, 38.0, 33.0]
    prev_tip = th.thumb_chains(m, pose, np.array([prev]))[0, 3]
    out = th.refine_under(m, pose, J, CAMS, q_prev=prev)
    assert out is not None
    q, est, views = out
    assert sorted(views) == ["left", "right"]
    assert np.linalg.norm(est - tip) < 10.0
    assert np.linalg.norm(est - tip) < 0.6 * np.linalg.norm(prev_tip - tip)
    fk = th.thumb_chains(m, pose, np.array([[q[k] for k in _Q]]))[0, 3]
    occ = th.occluders(m, pose, J)
    for c in CAMS.values():  # the mean posture's own tip lies (nearly) hidden from both cameras
        assert th._uncovered(fk[None], c, occ)[0] < 3.0
    # the ring open: nothing hides the tip, no answer
    J2 = dict(J, ring_mcp_fe=0.0, ring_pip_fe=0.0, ring_dip_fe=0.0)
    assert th.refine_under(m, pose, J2, CAMS, q_prev=prev) is None


def test_gate_needs_a_flexed_thumb():
    assert not th.under_gate(None, 30.0)
    assert not th.under_gate([10.0, 0.0, 15.0, 5.0], 30.0)  # TM + MCP 25 deg: an open-ish thumb (IMR)
    assert th.under_gate([20.0, 0.0, 15.0, 5.0], 30.0)


@pytest.mark.parametrize("under", [None, 30.0])
def test_pipeline_step(under):
    """thumb_hidden.apply with the key: tracked points far off the thumb (on the little finger's side
    of the hand, where the trackers end in TMR s43) put the thumb there with the key off (refine does
    not act: no ray lies on the ring); with the key the thumb goes under the ring."""
    from handmimic.hand.model import HUMAN_JOINTS

    m, pose, J = _scene()
    rig, pipe = _rig_pipe(m, pose, under)
    tip = m.chain("thumb", J, pose)[3]
    off = tip + np.array([-60.0, -50.0, 0.0])  # a point away from the hand's folded ring
    points = {"thumb": {v: [float(x) for x in rig.project(off[None], v)[0]] for v in ("left", "right")}}
    points["thumb"]["xyz"] = [float(x) for x in off]
    human = {n: float(J.get(n, 0.0)) for n in HUMAN_JOINTS}
    pipe._thumb_hidden_prev = [45.0, 1.0, 38.0, 33.0]
    done = th.apply(pipe, human, points, None)
    if under is None:
        assert not done and points["thumb"]["xyz"] == [float(x) for x in off]
    else:
        assert done and points["thumb"]["source"] == "hidden"
        assert np.linalg.norm(np.asarray(points["thumb"]["xyz"]) - tip) < 10.0
        np.testing.assert_allclose(np.degrees(pipe.solver._prev["thumb"]), [human[n] for n in _Q], atol=1e-9)
    # an open previous thumb: the gate is shut, the frame as without the key
    pipe._thumb_hidden_prev = [0.0, 0.0, 0.0, 0.0]
    pts2 = {"thumb": {"left": points["thumb"]["left"], "right": points["thumb"]["right"], "xyz": [1.0, 2.0, 3.0]}}
    assert not th.apply(pipe, {n: float(J.get(n, 0.0)) for n in HUMAN_JOINTS}, pts2, None)
    assert pts2["thumb"]["xyz"] == [1.0, 2.0, 3.0]


def test_config_key():
    assert PipelineConfig().thumb_hidden_under == 30.0  # on since session 11
    assert PipelineConfig.from_dict({}).thumb_hidden_under == 30.0
    assert PipelineConfig.from_dict({"thumb_hidden_under": 30}).thumb_hidden_under == 30.0
    assert PipelineConfig.from_dict({"thumb_hidden_under": None}).thumb_hidden_under is None
    with pytest.raises(HandmimicError):
        PipelineConfig.from_dict({"thumb_hidden_under": -1})
