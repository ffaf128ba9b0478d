"""The demo's grasp (paper fig. 7) on the TRACKED posture, end to end but without real time.

A short grasp tour (open hand, then the fist held: :func:`handmimic.demo.grasp_tour`)
is rendered, tracked by the whole pipeline (:func:`handmimic.runner.track`,
no robot), and the robot commands it wrote are played through the simulator's
safety controller at 30 fps in the demo's scene (:meth:`GraspPlan.scene`: the
hand stands back, the arm reaches the glass once the robot hand is open, the
closed hand lifts). The tracked fist must bring the glass up with the hand.
"""

import dataclasses
import json

import pytest

from handmimic.demo import grasp_tour
from handmimic.robot.description import RobotDescription

pytestmark = pytest.mark.slow  # renders and tracks 246 frames: ~15 s of CPU


@pytest.fixture(scope="module")
def tracked(tmp_path_factory):
    import cv2

    from handmimic.runner import track
    from handmimic.synth.sequence import generate_sequence

    cv2.setNumThreads(1)  # as the benchmarks: the tracking depends on OpenCV's thread count
    out = tmp_path_factory.mktemp("demo_tracked")
    traj, plan = grasp_tour(("OH", "CH"), seed=7)
    seq = generate_sequence(traj, 7, out / "sequence", progress=False)
    track(out, seq=str(seq), video=False, progress=False)
    desc = RobotDescription.load("disthand")
    cmds, last = [], desc.pose("open")
    for line in (out / "track.jsonl").read_text().splitlines():
        rec = json.loads(line)
        last = rec.get("robot") or last  # a frame without a command keeps the last one (as the robot does)
        cmds.append(dict(last))
    return cmds, plan


def test_the_tracked_fist_reaches_and_lifts_the_glass(tracked, play_glass):
    cmds, plan = tracked
    assert len(cmds) == plan.frames
    closed = cmds[plan.closed_frame]
    assert closed["index_mcp"] > 40 and closed["middle_mcp"] > 40  # really a tracked fist, not the truth
    s, srv = play_glass(cmds, plan)
    assert s["arm_reached_at_frame"] is not None and s["arm_reached_at_frame"] <= plan.approach_by, s
    assert s["glass_held"], s
    assert s["glass_lift_mm"] > 85 and s["glass_above_table_mm"] > 80, s  # up in the air with the hand
    assert s["glass_tilt_held_deg"] < 45, s
    assert len(srv.sim.bodies_touching("glass")) >= 3


def test_a_hand_that_never_opens_does_not_reach(tracked, play_glass):
    cmds, plan = tracked
    fist = [dict(cmds[plan.closed_frame])] * len(cmds)  # closed from the start: the arm must not sweep it in
    plan = dataclasses.replace(plan, approach_frame=20, approach_by=40)  # the robot hand has closed by then
    s, _ = play_glass(fist, plan)
    assert s["arm_reached_at_frame"] is None and s["glass_held"] is False, s
    assert abs(s["glass_lift_mm"]) < 5 and "did not reach" in s["grasp"], s
