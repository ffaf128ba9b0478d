"""vision/fold_line.py (TrackerConfig.fold_line_r, fold_line_ncc): a folded tip on another finger's
projected fold line, and the fold lines from the calibrated chains."""

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import constrain, zero_joints
from handmimic.vision import fold_line
from handmimic.vision.config import TrackerConfig
from test_ik_unreachable import _setup


def test_the_keys_are_checked():
    assert TrackerConfig().fold_line_r == 0.0 and TrackerConfig().fold_line_ncc == 0.0  # off
    assert TrackerConfig.from_dict({"fold_line_r": 1.0, "fold_line_ncc": 0.5}).fold_line_r == 1.0
    with pytest.raises(HandmimicError, match="fold_line_r"):
        TrackerConfig(fold_line_r=-1.0)
    with pytest.raises(HandmimicError, match="fold_line_ncc"):
        TrackerConfig(fold_line_ncc=1.5)


def test_a_point_on_the_neighbours_line_is_captured():
    lines = {"index": (np.array([0.0, 0.0]), np.array([0.0, 40.0])),
             "middle": (np.array([20.0, 0.0]), np.array([20.0, 40.0])),
             "ring": (np.array([40.0, 0.0]), np.array([40.0, 40.0]))}
    d = fold_line.line_dists(lines, (38.0, 30.0))  # on the ring's line
    assert d["ring"] == pytest.approx(2.0) and d["middle"] == pytest.approx(18.0)
    assert fold_line.captured(d, "middle", 8.0)
    assert not fold_line.captured(d, "ring", 8.0)
    assert not fold_line.captured(fold_line.line_dists(lines, (28.0, 30.0)), "middle", 8.0)  # 8 vs 12: own nearer
    # past a segment's end the distance is to the end point
    assert fold_line.line_dists(lines, (0.0, 50.0))["index"] == pytest.approx(10.0)


def test_the_fold_lines_come_from_the_calibrated_chains():
    model, pose, cal = _setup()
    s = HandSolver(cal, IKConfig())
    s.solve(model.points(zero_joints(), pose))
    lines = fold_line.fold_lines_3d(s)
    assert set(lines) == {"index", "middle", "ring", "little"}
    k = s.config.fold_prior
    for f in ("index", "middle", "ring"):
        lg = s._long[f]
        q = constrain({**zero_joints(), f"{f}_mcp_fe": np.degrees(k * lg.m_hi), f"{f}_pip_fe": np.degrees(k * lg.p_hi)})
        ch = model.chain(f, q, pose)
        assert np.linalg.norm(lines[f][0] - ch[0]) < 1.0  # the MCP
        assert np.linalg.norm(lines[f][1] - ch[3]) < 2.0  # the fold prior's tip
    step = lines["ring"][0] - lines["middle"][0]
    assert np.allclose(lines["little"][0], lines["ring"][0] + step)
