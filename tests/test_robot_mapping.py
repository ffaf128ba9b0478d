"""The human-to-robot mapping: joint mode, fingertip mode (MuJoCo Jacobians), rate limits."""

import math

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.robot.description import RobotDescription
from handmimic.robot.fingertips import FingertipSolver
from handmimic.robot.mapping import HUMAN_JOINTS, HUMAN_LIMITS, MappingConfig, RateLimiter, RobotMapper


@pytest.fixture(scope="module")
def desc():
    return RobotDescription.load("disthand")


def _random_human(rng):
    return {h: float(rng.uniform(*HUMAN_LIMITS[h])) for h in HUMAN_JOINTS}


def test_default_mapping_covers_every_robot_joint_inside_limits(desc):
    rng = np.random.default_rng(0)
    mapper = RobotMapper(desc)
    assert set(mapper.maps) == set(desc.joint_names)
    for _ in range(200):
        # human values far outside eq. 6 too: the output never leaves the robot's limits
        human = {h: float(rng.uniform(-400, 400)) for h in HUMAN_JOINTS}
        out = mapper.map(human)
        assert set(out) == set(desc.joint_names)
        for k, v in out.items():
            assert desc.joint(k).min_deg <= v <= desc.joint(k).max_deg


def test_mapping_is_one_to_one_on_the_dist_hand(desc):
    mapper = RobotMapper(desc)
    out = mapper.map({"index_mcp_fe": 40.0, "index_pip_fe": 110.0, "middle_mcp_aa": 0.0, "ring_mcp_aa": -10.0,
                      "thumb_tm_fe": 30.0})
    assert out["index_mcp"] == pytest.approx(40.0)
    assert out["index_pip"] == pytest.approx(100.0, abs=0.1)  # 110 human -> the robot's 100 deg
    assert out["ring_abd"] == pytest.approx(-10.0)
    assert out["thumb_rot"] == pytest.approx(30.0)
    # the open human hand is the open robot hand
    assert all(abs(v) < 1e-9 for v in RobotMapper(desc).map({h: 0.0 for h in HUMAN_JOINTS}).values())


def test_missing_and_non_finite_human_joints_hold_their_last_value(desc):
    mapper = RobotMapper(desc)
    mapper.map({"index_mcp_fe": 30.0})
    assert mapper.map({"index_mcp_fe": float("nan")})["index_mcp"] == pytest.approx(30.0)
    assert mapper.map({"index_mcp_fe": float("inf")})["index_mcp"] == pytest.approx(30.0)
    assert mapper.map({})["index_mcp"] == pytest.approx(30.0)


def test_config_driven_mapping_with_gain_offset_and_two_sources(desc):
    cfg = MappingConfig.from_dict({"joints": {"index_mcp": {"from": {"index_mcp_fe": 0.5, "middle_mcp_fe": 0.5},
                                                            "gain": 2.0, "offset": -10.0}}})
    out = RobotMapper(desc, cfg).map({"index_mcp_fe": 20.0, "middle_mcp_fe": 40.0})
    assert out["index_mcp"] == pytest.approx(-10.0 + 2.0 * 30.0)
    assert out["middle_mcp"] == 0.0  # not in the table: held at 0


@pytest.mark.parametrize(
    "raw, match",
    [
        ({"mode": "telepathy"}, "mode"),
        ({"joints": {"index_mcp": {"from": {"pinky_fe": 1}}}}, "unknown human joints"),
        ({"joints": {"nope": {"from": {"index_mcp_fe": 1}}}}, "does not have"),
        ({"max_speed_deg_s": -1}, "max_speed"),
        ({"scale": 0}, "scale"),
        ({"colour": "red"}, "unknown keys"),
    ],
)
def test_bad_mapping_config_is_rejected_at_load(desc, raw, match):
    with pytest.raises(HandmimicError, match=match):
        RobotMapper(desc, MappingConfig.from_dict(raw))


def test_mapping_yaml_round_trip(desc, tmp_path):
    p = tmp_path / "map.yaml"
    p.write_text("max_speed_deg_s: 100\njoints:\n  index_mcp: {from: index_mcp_fe, gain: 0.5}\n")
    cfg = MappingConfig.from_yaml(p)
    m = RobotMapper(desc, cfg)
    assert m.map({"index_mcp_fe": 80.0}, t=0.0)["index_mcp"] == pytest.approx(40.0)
    # rate limited: 0.1 s at 100 deg/s allows 10 deg toward 0
    assert m.map({"index_mcp_fe": 0.0}, t=0.1)["index_mcp"] == pytest.approx(30.0)


def test_rate_limiter_bounds_every_step():
    rng = np.random.default_rng(1)
    lim = RateLimiter(200.0)
    t, prev = 0.0, None
    for _ in range(300):
        dt = float(rng.uniform(0.001, 0.05))
        t += dt
        out = lim.step({"a": float(rng.uniform(-90, 90)), "b": float(rng.uniform(-90, 90))}, t)
        if prev is not None:
            for k in out:
                assert abs(out[k] - prev[k]) <= 200.0 * dt + 1e-9
        prev = out
    with pytest.raises(ValueError):
        RateLimiter(0.0)


# -- the fingertip mode ------------------------------------------------------------------


def _coupled_random_pose(desc, rng):
    lo = np.array([j.min_deg for j in desc.joints])
    hi = np.array([j.max_deg for j in desc.joints])
    q = rng.uniform(lo, hi)
    names = desc.joint_names
    for f in ("index", "middle", "ring"):  # eq. 7, as a human hand would
        i, p = names.index(f"{f}_dip"), names.index(f"{f}_pip")
        q[i] = np.clip(q[p] * 2 / 3, lo[i], hi[i])
    return q


def test_fingertip_round_trip_from_the_open_hand(desc):
    """Random robot postures -> fingertips (FK) -> solve from the open hand -> the same fingertips."""
    rng = np.random.default_rng(0)
    solver = FingertipSolver(desc, MappingConfig(mode="fingertips", scale=1.0, iterations=60))
    errs = []
    for _ in range(30):
        q = _coupled_random_pose(desc, rng)
        tips = solver.forward(q)
        solver.q = solver.q_open.copy()
        out = solver.solve(tips)
        assert all(desc.joint(k).min_deg - 1e-9 <= v <= desc.joint(k).max_deg + 1e-9 for k, v in out.items())
        got = solver.forward(out)
        errs.append(max(np.linalg.norm(got[f] - tips[f]) for f in tips))
    assert np.median(errs) < 0.3 and max(errs) < 2.0, errs


def test_fingertip_tracking_warm_start_follows_a_slow_motion(desc):
    """A closing motion, frame by frame (§4.1's slow-motion assumption): < 0.5 mm per frame."""
    solver = FingertipSolver(desc, MappingConfig(mode="fingertips", scale=1.0))
    closed = desc.pose("closed")
    for s in np.linspace(0, 1, 25):
        q = {k: s * v for k, v in closed.items()}
        solver.solve(solver.forward(q))
        assert max(solver.last_error_mm.values()) < 0.5
        assert solver.last_iterations <= 30


def test_fingertip_mode_scales_human_points_to_the_robot(desc):
    mapper = RobotMapper(desc, MappingConfig(mode="fingertips"))
    solver = mapper.fingertip_solver
    robot_open = solver.forward(solver.q_open)
    # a human hand 185 mm long (the default): the open robot hand maps to itself
    s = solver.scale
    assert s == pytest.approx(np.linalg.norm(robot_open["middle"]) / 185.0)
    human = {f: p / s for f, p in robot_open.items()}
    out = mapper.map_fingertips(human)
    assert max(abs(v) for v in out.values()) < 1.0
    # calibration from the user's own open hand
    bigger = {f: p * 1.2 for f, p in human.items()}
    assert solver.calibrate_scale(bigger) == pytest.approx(s / 1.2)


def test_fingertip_mode_closes_the_index_when_the_human_index_closes(desc):
    mapper = RobotMapper(desc, MappingConfig(mode="fingertips", scale=1.0))
    solver = mapper.fingertip_solver
    target = solver.forward({"index_mcp": 50.0, "index_pip": 60.0, "index_dip": 40.0})
    out = mapper.map_fingertips({"index": target["index"], "middle": target["middle"]})
    assert out["index_mcp"] == pytest.approx(50.0, abs=3)
    assert out["index_pip"] == pytest.approx(60.0, abs=3)
    assert abs(out["middle_mcp"]) < 1.0
    # NaN fingertips are ignored; nothing given keeps the posture
    again = mapper.map_fingertips({"index": [math.nan, 0, 0]})
    assert again == pytest.approx(out)


def test_hand_frame_recovers_the_robot_frame_from_camera_points(desc):
    """Open robot hand placed anywhere in a camera frame -> HandFrame -> the hand-frame fingertips."""
    from scipy.spatial.transform import Rotation

    from handmimic.robot.fingertips import HandFrame

    solver = FingertipSolver(desc, MappingConfig(mode="fingertips", scale=1.0))
    tips = solver.forward(solver.q_open)
    rng = np.random.default_rng(3)
    R = Rotation.random(random_state=4).as_matrix()
    t = rng.uniform(-300, 300, 3) + [0, 0, 600]
    cam = {f: R @ p + t for f, p in tips.items()}
    wrist = t  # the hand frame's origin
    hf = HandFrame.from_points(wrist, cam["middle"], cam["index"], cam["ring"])
    assert np.linalg.det(hf.R) == pytest.approx(1.0)
    back = hf.fingertips_to_hand(cam)
    # the open robot hand's fingertips lie in its x-y plane, so the frame is recovered exactly
    for f in tips:
        assert np.allclose(back[f], tips[f], atol=1e-6)
    # a left hand (the mirror image) comes out as the same right hand
    M = np.diag([1.0, -1.0, 1.0])
    cam_left = {f: R @ (M @ p) + t for f, p in tips.items()}
    hl = HandFrame.from_points(wrist, cam_left["middle"], cam_left["index"], cam_left["ring"], right_hand=False)
    closed = solver.forward(desc.pose("closed"))
    got = hl.to_hand(R @ (M @ closed["index"]) + t)
    assert np.allclose(got, closed["index"], atol=1e-6)
