"""The flexed thumb's depth held against jumps along its line of sight (PipelineConfig.thumb_depth_jump_mm,
hand/thumb_depth.py): constructed scenes with truth at the pool's geometry (the hand at 600 mm, 1 px of
disparity ~12 mm of depth), the pipeline step on a stand-in pipeline, and a rendered case (TIM s14)."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.hand import thumb_depth as td
from handmimic.hand import thumb_hidden as th
from handmimic.hand.model import HandModel, HandPose, zero_joints
from handmimic.pipeline import PipelineConfig

_Q = ("thumb_tm_fe", "thumb_mcp_aa", "thumb_mcp_fe", "thumb_ip_fe")
CAMS = {"left": np.zeros(3), "right": np.array([100.0, 0.0, 0.0])}
MID = 0.5 * (CAMS["left"] + CAMS["right"])


def _scene():
    """TIM's last frame: index and middle folded, the ring open, the thumb folded across the palm."""
    m = HandModel()
    pose = HandPose.facing_camera(600.0)
    J = zero_joints()
    J.update(index_mcp_fe=70.0, index_pip_fe=95.0, index_dip_fe=60.0,
             middle_mcp_fe=70.0, middle_pip_fe=95.0, middle_dip_fe=60.0,
             thumb_tm_fe=52.0, thumb_mcp_aa=3.0, thumb_mcp_fe=43.0, thumb_ip_fe=38.0)
    return m, pose, J


def _along(p, cam, mm):
    u = np.asarray(p, float) - cam
    return p + mm * u / np.linalg.norm(u)


def test_a_depth_jump_without_image_motion_is_held():
    """TIM s14 frame 38: the stereo tip 23-30 mm nearer the cameras while the thumb's images stay put:
    the tip goes back to the carried depth, on its sight line."""
    m, pose, J = _scene()
    tip = m.chain("thumb", J, pose)[3]
    jumped = _along(tip, MID, -25.0)
    held = td.held_point(jumped, tip, jumped, MID, 0.0, 2.0)  # the measurement did not move across
    assert held is not None
    assert np.linalg.norm(held - tip) < 0.5
    # the held point stays on the measured point's sight line
    u = (jumped - MID) / np.linalg.norm(jumped - MID)
    v = held - MID
    assert np.linalg.norm(v - (v @ u) * u) < 1e-9


def test_a_moving_thumb_keeps_its_depth_change():
    """The renders' thumb moves at most 0.6 mm + 1.0 x its move across the sight line along it per frame:
    a measured move of 5 mm across and 6 mm along is the thumb's, not the disparity's."""
    m, pose, J = _scene()
    tip = m.chain("thumb", J, pose)[3]
    u = (tip - MID) / np.linalg.norm(tip - MID)
    side = np.cross(u, [0.0, 1.0, 0.0])
    side /= np.linalg.norm(side)
    new = tip + 5.0 * side + 6.0 * u
    assert td.held_point(new, tip, tip, MID, 0.0, 2.0) is None
    # 15 mm along with the same 5 mm across: clamped to 10 mm along
    new = tip + 5.0 * side + 15.0 * u
    held = td.held_point(new, tip, tip, MID, 0.0, 2.0)
    assert held is not None
    un = (new - MID) / np.linalg.norm(new - MID)
    assert abs(float(un @ (held - tip)) - 10.0) < 0.5  # (the allowance is measured across the new sight line)


def test_one_ray_stays_on_its_ray():
    """A tip solved on the right view's ray alone (ray_view right) moves along that ray."""
    m, pose, J = _scene()
    tip = m.chain("thumb", J, pose)[3]
    cam = CAMS["right"]
    jumped = _along(tip, cam, 20.0)
    held = td.held_point(jumped, tip, jumped, cam, 0.0, 2.0)
    d = (tip - cam) / np.linalg.norm(tip - cam)
    v = held - cam
    assert np.linalg.norm(v - (v @ d) * d) < 1e-6
    assert np.linalg.norm(held - tip) < 0.5


def test_solve_to_reaches_a_reachable_tip():
    """The joints for the held point: the posterior mean's tip within a few mm of a tip the thumb reaches."""
    m, pose, J = _scene()
    tip = m.chain("thumb", J, pose)[3]
    q_prev = [J[n] for n in _Q]
    q, est = td.solve_to(m, pose, tip, q_prev)
    assert np.linalg.norm(est - tip) < 3.0
    fk = th.thumb_chains(m, pose, np.array([[q[k] for k in _Q]]))[0, 3]
    assert np.linalg.norm(fk - tip) < 4.0


class _Rig:
    def camera_center(self, v):
        return CAMS[v]


def _pipe(jump=0.0, k=2.0):
    m, pose, J = _scene()
    solver = SimpleNamespace(model=m, _palm_R=pose.R, _wrist=pose.t, _prev={}, _vel_thumb=None)
    # the flexed-thumb hold alone: thumb_depth_open_mm (on since session 14) holds an open thumb too, and
    # has its own test (test_hand_thumb_depth_open.py)
    cfg = PipelineConfig(thumb_depth_jump_mm=jump, thumb_depth_lat_k=k, thumb_depth_all_beside=False,
                         thumb_depth_open_mm=None)
    return SimpleNamespace(solver=solver, calibration=object(), config=cfg, rig=_Rig()), m, pose, J


def test_apply_holds_only_a_flexed_thumb_beside_a_fold():
    pipe, m, pose, J = _pipe()
    tip = m.chain("thumb", J, pose)[3]
    q_prev = [J[n] for n in _Q]
    human = dict(J)
    pts = {"thumb": {"left": [0.0, 0.0], "right": [0.0, 0.0], "xyz": list(tip), "source": "stereo"}}
    assert not td.apply(pipe, human, pts, q_prev, False)  # the first frame: only carried
    jumped = _along(tip, MID, -25.0)
    pts = {"thumb": {"left": [0.0, 0.0], "right": [0.0, 0.0], "xyz": list(jumped), "source": "stereo"}}
    assert td.apply(pipe, human, pts, q_prev, False)
    assert pts["thumb"]["source"] == "held"
    assert np.linalg.norm(np.asarray(pts["thumb"]["xyz"]) - tip) < 0.5
    assert len(pipe.solver._prev["thumb"]) == 4
    assert abs(math.degrees(pipe.solver._prev["thumb"][0]) - human["thumb_tm_fe"]) < 1e-9
    # the same measured jump again (the stereo pair persists): still held at the carried depth
    pts = {"thumb": {"left": [0.0, 0.0], "right": [0.0, 0.0], "xyz": list(jumped), "source": "stereo"}}
    assert td.apply(pipe, human, pts, q_prev, False)
    assert np.linalg.norm(np.asarray(pts["thumb"]["xyz"]) - tip) < 0.5

    # thumb_depth_all_beside: the index folded, the middle open (TI): not held; both folded (TIM): held
    for mid, want in ((0.0, False), (70.0, True)):
        pc, m, pose, J = _pipe()
        pc.config = PipelineConfig(thumb_depth_jump_mm=0.0, thumb_depth_all_beside=True)
        hum = dict(J, middle_mcp_fe=mid, middle_pip_fe=mid)
        td.apply(pc, hum, {"thumb": {"xyz": list(tip), "source": "stereo"}}, q_prev, False)
        assert td.apply(pc, hum, {"thumb": {"xyz": list(jumped), "source": "stereo"}}, q_prev, False) is want

    # thumb_depth_prev_two: the previous frame's tip on one ray: its depth is not carried
    pc, m, pose, J = _pipe()
    pc.config = PipelineConfig(thumb_depth_jump_mm=0.0, thumb_depth_prev_two=True)
    td.apply(pc, dict(J), {"thumb": {"xyz": list(tip), "source": "ray", "ray_view": "left"}}, q_prev, False)
    assert not td.apply(pc, dict(J), {"thumb": {"xyz": list(jumped), "source": "stereo"}}, q_prev, False)
    assert td.apply(pc, dict(J), {"thumb": {"xyz": list(tip), "source": "stereo"}}, q_prev, False)

    # a tip solved on one ray: its depth is the IK's own choice along the ray, not a disparity: not held
    pts = {"thumb": {"xyz": list(_along(tip, CAMS["left"], -25.0)), "source": "ray", "ray_view": "left"}}
    assert not td.apply(pipe, human, pts, q_prev, False)
    assert pts["thumb"]["source"] == "ray"

    # an open thumb (T's start, TM + MCP 10 deg), or no folded index / middle, or a thumb already
    # placed by thumb_hidden: the jump stands (and is carried)
    for qp, hum, rep in (([5.0, 0.0, 5.0, 0.0], dict(J), False),
                         (q_prev, dict(J, index_mcp_fe=0.0, index_pip_fe=0.0, middle_mcp_fe=0.0, middle_pip_fe=0.0), False),
                         (q_prev, dict(J), True)):
        pipe, m, pose, J = _pipe()
        td.apply(pipe, dict(J), {"thumb": {"xyz": list(tip)}}, q_prev, False)
        pts = {"thumb": {"xyz": list(jumped), "source": "stereo"}}
        assert not td.apply(pipe, hum, pts, qp, rep)
        assert pts["thumb"]["source"] == "stereo"
        assert np.allclose(pipe._thumb_depth_anchor, jumped)


def test_config_keys():
    # on by default (session 13): jump 0, lat_k 2, only with index and middle both folded
    for c in (PipelineConfig(), PipelineConfig.from_dict({})):
        assert c.thumb_depth_jump_mm == 0.0 and c.thumb_depth_lat_k == 2.0
        assert not c.thumb_depth_prev_two and c.thumb_depth_all_beside
    assert PipelineConfig.from_dict({"thumb_depth_jump_mm": None}).thumb_depth_jump_mm is None
    c = PipelineConfig.from_dict({"thumb_depth_prev_two": True, "thumb_depth_all_beside": False})
    assert c.thumb_depth_prev_two and not c.thumb_depth_all_beside
    with pytest.raises(ValueError):
        PipelineConfig(thumb_depth_jump_mm=-1.0)
    with pytest.raises(ValueError):
        PipelineConfig(thumb_depth_lat_k=-0.5)


def test_rendered_tim_s14_thumb_depth(render_seq):
    """TIM seed 14 (the pool's 640x480 render): from frame 38 a stereo pair with both views 2-3 px off puts
    the thumb 23 mm too near for the rest of the sequence (the start tree's last frame 22.5 mm off); with
    the depth held the last frame's thumb is within 15 mm (5.7 mm measured) and only two-view frames are held."""
    from handmimic.eval.metrics import final_verdict
    from handmimic.eval.movements import run_sequence_dir
    from handmimic.io.sequence import Sequence

    d = render_seq("TIM", 14)
    truth = Sequence.open(d).truth
    off, _ = run_sequence_dir(d, {"thumb_depth_jump_mm": None})
    on, _ = run_sequence_dir(d, {})  # the defaults: jump 0, lat_k 2, index and middle folded (TIM)
    v_off, v_on = final_verdict(off, truth), final_verdict(on, truth)
    assert v_off.tip_mm["thumb"] > 15.0
    assert v_on.tip_mm["thumb"] < 15.0
    held = [r["frame"] for r in on if (r["points"].get("thumb") or {}).get("source") == "held"]
    assert held and min(held) >= 30
    assert not any((r["points"].get("thumb") or {}).get("source") == "held" for r in off)
