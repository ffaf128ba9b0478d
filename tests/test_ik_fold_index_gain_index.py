"""IKConfig.fold_prior_index_pip_gain / fold_prior_index_mcp_gain (session 10, index helper): the index's
own weights of the fold prior's PIP and MCP terms."""

import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.ik import HandSolver, IKConfig
from handmimic.hand.model import limit_violations
from test_ik_fold_pip_gain import _solve_cfg
from test_ik_unreachable import _setup  # the same hand and pose (480 mm from the left camera)


def _solve(cfg, mcp, pip, shift_mm, disparity_mm, f="index"):
    """tests/test_ik_fold_pip_gain.py's scene: finger ``f`` folded at (MCP, PIP) deg, both views on a
    spot ``shift_mm`` along the open finger, the right one ``disparity_mm`` off along the baseline."""
    return _solve_cfg(cfg, mcp, pip, shift_mm, disparity_mm, f)[0]


def test_keys_are_checked():
    c = IKConfig()
    assert c.fold_prior_index_pip_gain == 4.0 and c.fold_prior_index_mcp_gain == 3.0  # on by default
    c = IKConfig.from_dict({"fold_prior_index_pip_gain": None, "fold_prior_index_mcp_gain": 1.0})
    assert c.fold_prior_index_pip_gain is None and c.fold_prior_index_mcp_gain == 1.0  # the earlier cost
    c = IKConfig.from_dict({"fold_prior_index_pip_gain": 4.0, "fold_prior_index_mcp_gain": 3.0})
    assert (c.fold_prior_index_pip_gain, c.fold_prior_index_mcp_gain) == (4.0, 3.0)
    for bad in (0.0, -1.0):
        with pytest.raises(HandmimicError, match="fold_prior_index_pip_gain"):
            IKConfig(fold_prior_index_pip_gain=bad)
        with pytest.raises(HandmimicError, match="fold_prior_index_mcp_gain"):
            IKConfig(fold_prior_index_mcp_gain=bad)


def test_gains_per_finger():
    _, _, cal = _setup()
    s = HandSolver(cal, IKConfig(fold_prior_index_pip_gain=None, fold_prior_index_mcp_gain=1.0))
    assert s._fold_gains("index") == (1.0, 1.0)  # the earlier cost
    assert s._fold_gains("middle") == (1.0, 2.0)  # fold_prior_pip_gain on middle/ring
    s = HandSolver(cal, IKConfig(fold_prior_index_pip_gain=4.0, fold_prior_index_mcp_gain=3.0))
    assert s._fold_gains("index") == (3.0, 4.0)
    assert s._fold_gains("ring") == (1.0, 2.0)  # the other fingers keep theirs


def test_off_gives_the_earlier_solve():
    a = _solve(IKConfig(fold_prior_index_pip_gain=None, fold_prior_index_mcp_gain=1.0), 70.0, 92.0, 4.0, 4.0)
    b = _solve(IKConfig(fold_prior_index_pip_gain=1.0, fold_prior_index_mcp_gain=1.0), 70.0, 92.0, 4.0, 4.0)
    for n in ("index_mcp_fe", "index_pip_fe", "index_dip_fe"):
        assert abs(a.joints[n] - b.joints[n]) < 1e-6


@pytest.mark.parametrize("disparity_mm", [-4.0, 4.0])
def test_stronger_index_prior_pulls_both_joints_toward_the_target(disparity_mm):
    # a wrong depth (disparity error) on a fold near the prior's posture: the stronger index terms keep
    # MCP and PIP nearer the folded target; the middle/ring are untouched by these keys
    mcp, pip = 70.0, 92.0
    off = IKConfig(fold_prior_index_pip_gain=None, fold_prior_index_mcp_gain=1.0)
    old = _solve(off, mcp, pip, 4.0, disparity_mm)
    new = _solve(IKConfig(), mcp, pip, 4.0, disparity_mm)
    e_old = abs(old.joints["index_mcp_fe"] - mcp) + abs(old.joints["index_pip_fe"] - pip)
    e_new = abs(new.joints["index_mcp_fe"] - mcp) + abs(new.joints["index_pip_fe"] - pip)
    assert e_new < e_old
    assert not limit_violations(new.joints)
    m_old = _solve(off, mcp, pip, 4.0, disparity_mm, f="middle")
    m_new = _solve(IKConfig(), mcp, pip, 4.0, disparity_mm, f="middle")
    assert abs(m_old.joints["middle_pip_fe"] - m_new.joints["middle_pip_fe"]) < 1e-6
