"""IK on real human motion (../shared/data): every frame solved, within limits, near the given tips."""

import math

import numpy as np
import pytest

from handmimic.hand.calibration import calibrate_from_skeleton
from handmimic.hand.ik import HandSolver
from handmimic.hand.model import TRACKED_FINGERS, HandPose, limit_violations

STB_CHAINS = {"little": [1, 2, 3, 4], "ring": [5, 6, 7, 8], "middle": [9, 10, 11, 12], "index": [13, 14, 15, 16],
              "thumb": [17, 18, 19, 20]}
MP_CHAINS = {"thumb": [1, 2, 3, 4], "index": [5, 6, 7, 8], "middle": [9, 10, 11, 12], "ring": [13, 14, 15, 16],
             "little": [17, 18, 19, 20]}


@pytest.mark.parametrize("rel,chains,side,scale,med_mm", [
    ("stb_counting/B1Counting_BB_joints_mm.npy", STB_CHAINS, "left", 1.0, 3.0),
    ("dexretargeting_real_hand/human_joint_right.npy", MP_CHAINS, "right", 1000.0, 8.0),
])
def test_every_frame_of_real_motion_is_solved(shared_data, rel, chains, side, scale, med_mm):
    path = shared_data / rel
    if not path.is_file():
        pytest.skip(f"{path} is absent")
    kp = np.load(path)[::3] * scale
    origin = kp[:, 0]
    ch = {f: kp[:, idx] for f, idx in chains.items()}
    cal, R = calibrate_from_skeleton(origin, ch, side)
    assert cal.side == side
    solver = HandSolver(cal)
    errs = []
    for i in range(len(kp)):
        pose = HandPose(R[i], origin[i])
        given = {f: ch[f][i, 3] for f in TRACKED_FINGERS}
        r = solver.solve(given, pose)
        assert all(math.isfinite(v) for v in r.joints.values())
        assert not limit_violations(r.joints)
        assert max(r.iterations.values()) <= 10
        pts = cal.model.points(r.joints, pose)
        errs += [np.linalg.norm(pts[f] - given[f]) for f in TRACKED_FINGERS]
    assert np.median(errs) < med_mm
