"""Hands off the default proportions: what calibration from fingertips can and cannot recover (§4.1)."""

import numpy as np

from handmimic.hand.calibration import HandCalibration, calibrate_hand
from handmimic.hand.ik import HandSolver
from handmimic.hand.model import HandModel, HandParams, HandPose, constrain, zero_joints

LONG = ("index", "middle", "ring")


def _closing(n=25, upto=1.0):
    out = []
    for k in range(n + 1):
        j = zero_joints()
        for f in LONG:
            j[f"{f}_mcp_fe"], j[f"{f}_pip_fe"] = 80.0 * upto * k / n, 100.0 * upto * k / n
        out.append(constrain(j))
    return out


def _odd_hand(seed):
    """A hand whose phalanx split and MCP roots differ from the default proportions."""
    rng = np.random.default_rng(seed)
    p = HandParams().scaled(rng.uniform(0.9, 1.1))
    for f in LONG + ("little", "thumb"):
        fp = p.fingers[f]
        fp.lengths = tuple(float(L * rng.uniform(0.85, 1.15)) for L in fp.lengths)
        if f != "thumb":
            fp.root = (fp.root[0] + rng.uniform(-5, 5), fp.root[1] + rng.uniform(-5, 5), 0.0)
    return p


def test_a_flexing_fingers_tips_do_not_tell_its_phalanges_apart():
    # DIP = 2/3 PIP leaves two joints for the tip's two in-plane coordinates: a hand with another
    # split of the same finger length reproduces the tip path, with other joint angles, as long as
    # neither hand meets a joint limit (near full flexion the limits of eq. 6 make the split weakly
    # observable: there the other hand misses the tips by a few mm)
    a = HandParams()
    b = HandParams()
    L = a.fingers["index"].lengths
    b.fingers["index"].lengths = (L[0] + 6.0, L[1] - 4.0, L[2] - 2.0)
    pose = HandPose.facing_camera(450.0)
    ma = HandModel(a)
    solver = HandSolver(HandCalibration(b, pose.R, pose.t))
    diffs = []
    for j in _closing(upto=0.7):
        r = solver.solve(ma.points(j, pose))
        assert r.residual_mm["index"] < 0.05
        diffs.append(abs(r.joints["index_pip_fe"] - j["index_pip_fe"]))
    assert max(diffs) > 1.5  # the tips agree, the joints do not


def test_a_hand_off_the_default_proportions_keeps_its_tips_and_bounded_joint_errors():
    for seed in range(3):
        params = _odd_hand(seed)
        model = HandModel(params)
        pose = HandPose.facing_camera(480.0, roll_deg=4.0, offset=(20.0, 50.0))
        frames = [model.points(j, pose) for j in _closing()]
        cal = calibrate_hand([frames[0]] * 10, motion=False)
        fitted = cal.model.points(zero_joints(), cal.pose)
        for f in LONG:  # each finger's length and rest direction come from its own initial-pose tip
            assert np.linalg.norm(fitted[f] - frames[0][f]) < 0.5, (seed, f)
        solver = HandSolver(cal)
        errs = []
        for j, fr in zip(_closing(), frames):
            r = solver.solve(fr)
            for f in LONG:
                assert r.residual_mm[f] < 8.0  # the tips are reproduced (to a few mm at full flexion)
                errs += [abs(r.joints[f"{f}_{q}"] - j[f"{f}_{q}"]) for q in ("mcp_fe", "pip_fe")]
        # the split and the roots are the default proportions' (unobservable from tips): a bounded cost
        assert np.percentile(errs, 95) < 15.0, (seed, np.percentile(errs, 95))
