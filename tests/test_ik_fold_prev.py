"""IKConfig.fold_prev_weight (session 11, foldik): the fold solves weigh the candidate tip's squared
distance to the finger's previous-frame model tip, so of two rays that miss each other (one view's
point off across the epipolar line: each candidate pays ray_cap_mm for the other ray, the prior alone
chooses) the one continuous with the fold so far is preferred."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import constrain, zero_joints
from test_ik_fold_miss import _scene
from test_ik_fold_stereo import _err

MCP, PIP = 62.0, 85.0  # a fold shallower than the prior's target (76.5, 93.5 deg): the prior leans off it


def _solve(off, w, stereo=False):
    model, pose, cal, xyz, rays, tip = _scene(MCP, PIP, off)
    s = HandSolver(cal, IKConfig(fold_prev_weight=w))
    s.solve(model.points(zero_joints(), pose))
    s.solve(model.points(constrain({**zero_joints(), "index_mcp_fe": MCP, "index_pip_fe": PIP}), pose))
    if not stereo:
        xyz = {k: v for k, v in xyz.items() if k != "index"}  # the pair refused: the one-ray fold solve
    r = s.solve(xyz, rays=rays, depth_doubt={"index"})
    return r, float(np.linalg.norm(r.ray_tips["index"][1] - tip))


def test_the_key_is_checked():
    assert IKConfig.from_dict({"fold_prev_weight": None}).fold_prev_weight is None
    assert IKConfig.from_dict({"fold_prev_weight": 0.03}).fold_prev_weight == 0.03
    for bad in (0.0, -0.1):
        with pytest.raises(HandmimicError, match="fold_prev_weight"):
            IKConfig(fold_prev_weight=bad)


@pytest.mark.parametrize("off,stereo", [((0.0, 12.0, 0.0), False), ((0.0, -12.0, 0.0), False),
                                        ((8.0, 12.0, 0.0), False), ((10.0, 0.0, 0.0), True)])
def test_the_previous_tip_pulls_toward_itself(off, stereo):
    # the previous frame solved at the truth: every fold solve lands nearer it with the term
    _, e0 = _solve(off, None, stereo)
    _, e1 = _solve(off, 0.03, stereo)
    assert e1 < e0 - 0.3


def test_a_strong_weight_picks_the_continuous_ray():
    # the right view 12 mm off across the baseline: the prior alone takes the right ray (14.6 mm off);
    # continuity with the previous tip takes the left one
    r0, e0 = _solve((0.0, 12.0, 0.0), None)
    r1, e1 = _solve((0.0, 12.0, 0.0), 0.2)
    assert r0.ray_tips["index"][0] == "right" and e0 > 12.0
    assert r1.ray_tips["index"][0] == "left" and e1 < 4.0
    assert _err(r1, MCP, PIP) < 5.0
