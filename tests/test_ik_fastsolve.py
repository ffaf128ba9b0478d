"""The compiled per-frame IK solves (hand/fastik.py: the thumb's LM, a long finger's exact solve and
its ray solve, the thumb's ray start) against the plain-Python methods of hand/ik.py on whole solved
sequences: the same joints (to 1e-6 deg; measured equal here), residuals, iterations and ray tips.
Different code paths (compiled libm calls may differ in the last bit elsewhere): tolerances, never
bit for bit."""

import numpy as np
import pytest

from handmimic.geometry.rig import Rig
from handmimic.hand import fastik
from handmimic.hand.calibration import HandCalibration, calibrate_from_skeleton, calibrate_hand
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import LIMITS, TRACKED_FINGERS, HandModel, HandParams, HandPose, constrain

pytestmark = pytest.mark.skipif(not fastik.HAVE_NUMBA, reason="numba missing")


@pytest.fixture(autouse=True)
def _restore():
    yield
    fastik.use(True)


def _both(run):
    """``run()``'s list of IKResult with the compiled solves off, then on."""
    fastik.use(False)
    ref = run()
    fastik.use(True)
    return ref, run()


def _same(ref, fast):
    assert len(ref) == len(fast) > 0
    for a, b in zip(ref, fast):
        for k, v in a.joints.items():
            assert b.joints[k] == pytest.approx(v, abs=1e-6)
            assert np.isfinite(b.joints[k])
        assert a.iterations == b.iterations
        for f, r in a.residual_mm.items():
            assert (r is None) == (b.residual_mm[f] is None)
            if r is not None:
                assert b.residual_mm[f] == pytest.approx(r, abs=1e-6)
        assert set(a.ray_tips) == set(b.ray_tips)
        for f, (view, tip) in a.ray_tips.items():
            assert b.ray_tips[f][0] == view
            np.testing.assert_allclose(b.ray_tips[f][1], tip, atol=1e-6)


def test_random_postures_same_joints():
    params = HandParams()
    pose = HandPose.facing_camera(500.0)
    model = HandModel(params)
    rng = np.random.default_rng(3)
    frames = [model.points(constrain({k: rng.uniform(*LIMITS[k]) for k in LIMITS}), pose) for _ in range(150)]

    def run():
        s = HandSolver(HandCalibration(params, pose.R, pose.t))
        return [s.solve(fr) for fr in frames]

    ref, fast = _both(run)
    _same(ref, fast)
    assert max(max(r.iterations.values()) for r in ref) > 2  # the LM iterates (not only the closed form)


def _trajectory_rays(mv, seed, two_views):
    from handmimic.synth.movements import make_trajectory, movement_fingers

    rig = Rig.ideal(640, 480, baseline_mm=100.0)
    tr = make_trajectory(mv, seed, drift=False)
    m = HandModel(tr.params)
    frames = [m.points(j, p) for j, p in zip(tr.joints, tr.poses)]
    hidden = [f for f in movement_fingers(mv) if f in TRACKED_FINGERS]
    views = ("left", "right") if two_views else ("left",)
    cases = []
    for k, fr in enumerate(frames):
        xyz, rays = dict(fr), None
        if k >= tr.hold_frames:
            rays = {}
            for f in hidden:
                rays[f] = {}
                for v in views:
                    R, _ = rig.pose(v)
                    x, y = rig.normalized_points(rig.project(fr[f][None], v), v)[0]
                    rays[f][v] = (rig.camera_center(v), R.T @ np.array([x, y, 1.0]))
                xyz[f] = None
        cases.append((xyz, rays))
    return calibrate_hand(frames[:tr.hold_frames], motion=False), cases, hidden


@pytest.mark.parametrize("mv,two", [("TIMR", False), ("CH", True)])
def test_ray_solves_same_joints(mv, two):
    cal, cases, hidden = _trajectory_rays(mv, 0, two)

    def run():
        s = HandSolver(cal)
        return [s.solve(xyz, rays=rays) for xyz, rays in cases]

    ref, fast = _both(run)
    _same(ref, fast)
    assert sum(len(r.ray_tips) for r in ref) > 20  # the ray solves ran


def test_fold_and_depth_paths_same_joints():
    # the folded-finger search (many exact solves along a ray) and the depth-weighted ray solve with a start
    cal, cases, hidden = _trajectory_rays("IMR", 1, False)
    cfg = IKConfig(depth_weight=0.02)

    def run():
        s = HandSolver(cal, cfg)
        out = []
        for k, (xyz, rays) in enumerate(cases):
            doubt = set(hidden) if k % 2 else None
            out.append(s.solve(xyz, rays=rays, depth_doubt=doubt))
        return out

    ref, fast = _both(run)
    _same(ref, fast)
    assert sum(len(r.ray_tips) for r in ref) > 20


def test_real_motion_same_joints(shared_data):
    path = shared_data / "dexretargeting_real_hand" / "human_joint_right.npy"
    if not path.is_file():
        pytest.skip("dex-retargeting joints missing")
    kp = np.load(path)[:200] * 1000.0
    chains = {"thumb": [1, 2, 3, 4], "index": [5, 6, 7, 8], "middle": [9, 10, 11, 12], "ring": [13, 14, 15, 16],
              "little": [17, 18, 19, 20]}
    ch = {f: kp[:, idx] for f, idx in chains.items()}
    cal, R = calibrate_from_skeleton(kp[:, 0], ch, "right")

    def run():
        s = HandSolver(cal)
        return [s.solve(dict({f: ch[f][i, 3] for f in TRACKED_FINGERS}, wrist=kp[i, 0]), HandPose(R[i], kp[i, 0]))
                for i in range(len(kp))]

    ref, fast = _both(run)
    _same(ref, fast)
