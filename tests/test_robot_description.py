"""Robot descriptions: the packaged DIST-Hand, its generated MJCF, and bad YAML files."""

import math

import handmimic  # noqa: F401  (first: it picks MuJoCo's EGL backend without a display)
import mujoco
import numpy as np
import pytest
import yaml

from handmimic.errors import HandmimicError
from handmimic.robot import disthand
from handmimic.robot.description import ROBOTS_DIR, RobotDescription


def test_disthand_has_16_joints_four_fingers_and_actuators():
    d = RobotDescription.load("disthand")
    assert d.name == "disthand" and len(d.joints) == 16
    assert set(d.fingertips) == {"thumb", "index", "middle", "ring"}
    m = mujoco.MjModel.from_xml_path(str(d.mjcf))
    assert m.nu == 16 and m.njnt == 16
    for j in d.joints:
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j.name)
        lo, hi = np.degrees(m.jnt_range[jid])
        assert lo - 1e-6 <= j.min_deg < j.max_deg <= hi + 1e-6
    # every pose holds every joint inside the limits
    for name in ("open", "closed"):
        pose = d.pose(name)
        assert set(pose) == set(d.joint_names)
        assert all(d.joint(k).min_deg <= v <= d.joint(k).max_deg for k, v in pose.items())


def test_load_by_path_equals_load_by_name():
    a = RobotDescription.load("disthand")
    b = RobotDescription.load(ROBOTS_DIR / "disthand.yaml")
    assert a.limits == b.limits and a.mjcf == b.mjcf


def test_committed_mjcf_is_the_generators_output():
    assert (ROBOTS_DIR / "disthand.xml").read_text() == disthand.mjcf()


def test_open_hand_is_human_sized():
    """Open hand: fingertips 180-200 mm from the wrist along x, the thumb toward the index side (-y)."""
    d = RobotDescription.load()
    m = mujoco.MjModel.from_xml_path(str(d.mjcf))
    data = mujoco.MjData(m)
    mujoco.mj_forward(m, data)
    tip = {f: data.site(s).xpos * 1000 for f, s in d.fingertips.items()}
    assert 180 < tip["middle"][0] < 200
    assert tip["index"][1] < tip["middle"][1] < tip["ring"][1]
    assert tip["thumb"][1] < tip["index"][1]


def test_flexion_closes_toward_the_palm_front_and_abduction_toward_the_thumb():
    d = RobotDescription.load()
    m = mujoco.MjModel.from_xml_path(str(d.mjcf))
    data = mujoco.MjData(m)

    def tip_after(joint, deg):
        data.qpos[:] = 0
        data.qpos[m.joint(joint).qposadr[0]] = math.radians(deg)
        mujoco.mj_kinematics(m, data)
        return data.site("index_tip").xpos.copy()

    assert tip_after("index_mcp", 45)[2] > 0.05  # +z: out of the palm
    assert tip_after("index_abd", 15)[1] < tip_after("index_abd", 0)[1]  # toward the thumb (-y)


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda r: r.pop("joints"), "missing key 'joints'"),
        (lambda r: r.update(mjcf="nope.xml"), "does not exist"),
        (lambda r: r["joints"].append({"name": "nope", "min": 0, "max": 1}), "not in"),
        (lambda r: r["joints"][0].update(min=-90), "leave the MJCF range"),
        (lambda r: r["joints"][0].update(min=50, max=10), "above max"),
        (lambda r: r["fingertips"].update(thumb="no_site"), "no_site"),
        (lambda r: r["poses"].update(bad={"nope": 1}), "unknown joints"),
    ],
)
def test_bad_descriptions_are_one_clear_error(tmp_path, edit, match):
    raw = yaml.safe_load((ROBOTS_DIR / "disthand.yaml").read_text())
    raw["mjcf"] = str(ROBOTS_DIR / "disthand.xml")
    edit(raw)
    p = tmp_path / "robot.yaml"
    p.write_text(yaml.safe_dump(raw))
    with pytest.raises(HandmimicError, match=match):
        RobotDescription.load(p)


def test_unknown_robot_name():
    with pytest.raises(HandmimicError, match="unknown robot 'nohand'"):
        RobotDescription.load("nohand")
