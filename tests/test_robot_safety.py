"""Safety: joint checks, clamping, the speed-limited set point, the watchdog (hold / open)."""

import numpy as np
import pytest

from handmimic.robot.description import RobotDescription
from handmimic.robot.safety import JointError, SafetyConfig, SafetyController, check_joints, clamp_joints

DESC = RobotDescription.load("disthand")


def test_check_joints_refuses_unknown_names_and_non_finite_values():
    names = DESC.joint_names
    assert check_joints({"index_mcp": 3}, names) == {"index_mcp": 3.0}
    for bad, code in [({"nope": 1}, "unknown_joint"), ({"index_mcp": float("nan")}, "not_finite"),
                      ({"index_mcp": float("-inf")}, "not_finite"), ({"index_mcp": "1"}, "bad_field"),
                      ({"index_mcp": None}, "bad_field"), ([1], "bad_field")]:
        with pytest.raises(JointError) as e:
            check_joints(bad, names)
        assert e.value.code == code


def test_clamp_joints_reports_what_it_clamped():
    out, clamped = clamp_joints({"index_mcp": 200.0, "index_abd": -5.0}, DESC.limits)
    assert out == {"index_mcp": 90.0, "index_abd": -5.0} and clamped == ["index_mcp"]


def test_setpoint_moves_at_most_at_the_speed_limit():
    sc = SafetyController(DESC, SafetyConfig(max_speed_deg_s=100.0, watchdog_s=None))
    i = DESC.joint_names.index("index_mcp")
    res = sc.command({"index_mcp": 80.0}, t=0.0)
    assert res["target"]["index_mcp"] == 80.0 and res["applied"]["index_mcp"] == 0.0
    assert sc.advance(0.1)[i] == pytest.approx(10.0)
    assert sc.advance(0.5)[i] == pytest.approx(50.0)
    assert sc.advance(5.0)[i] == pytest.approx(80.0)  # and stops at the goal
    # going back down is limited too
    sc.command({"index_mcp": 0.0}, t=5.0)
    assert sc.advance(5.2)[i] == pytest.approx(60.0)


def test_watchdog_holds_the_reached_posture():
    sc = SafetyController(DESC, SafetyConfig(max_speed_deg_s=100.0, watchdog_s=0.5, on_watchdog="hold"))
    i = DESC.joint_names.index("ring_mcp")
    sc.command({"ring_mcp": 90.0}, t=0.0)
    sc.advance(0.4)
    q = sc.advance(0.6)[i]  # tripped at 0.5 s: the set point stops where it was then
    assert sc.watchdog_tripped and q == pytest.approx(50.0)
    assert sc.advance(3.0)[i] == pytest.approx(50.0)
    res = sc.command({}, t=3.0)  # a keep-alive resumes control; the held goal stays
    assert res["resumed"] and not sc.watchdog_tripped
    assert sc.advance(3.5)[i] == pytest.approx(50.0)


def test_watchdog_opens_the_hand_when_configured():
    sc = SafetyController(DESC, SafetyConfig(max_speed_deg_s=None, watchdog_s=0.2, on_watchdog="open"))
    sc.command(DESC.pose("closed"), t=0.0)
    assert sc.advance(0.1).max() > 50
    q = sc.advance(0.3)
    assert sc.watchdog_tripped and np.allclose(q, [DESC.pose("open")[n] for n in DESC.joint_names])


@pytest.mark.parametrize("kw", [{"max_speed_deg_s": 0}, {"watchdog_s": -1}, {"on_watchdog": "panic"}])
def test_bad_safety_config(kw):
    with pytest.raises(ValueError):
        SafetyConfig(**kw)
