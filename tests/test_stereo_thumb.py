"""The thumb's stereo point while it lies across the palm (StereoConfig.thumb_refine, thumb_rematch).

A rendered pair like T seed 5's last frame (a 56 mm baseline, the hand 640 mm away, the thumb folded
across the palm): one pixel of disparity is ~12 mm of depth there, and the palm behind the thumb's cap
sits ~30 mm farther, so a patch correlation that takes in the palm is pulled toward the palm's disparity.
"""

from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.geometry.rig import Rig
from handmimic.hand.model import HandModel, HandPose, constrain, zero_joints
from handmimic.vision.stereo import StereoConfig, StereoMatcher

NAMES = ("thumb", "index", "middle", "ring", "wrist")


@pytest.fixture(scope="module")
def thumb_pair():
    from handmimic.synth.render import StereoRenderer

    rig = Rig.ideal(640, 480, baseline_mm=56.0)
    j = constrain({**zero_joints(), "thumb_tm_fe": 50.0, "thumb_mcp_aa": 5.0, "thumb_mcp_fe": 42.0,
                   "thumb_ip_fe": 44.0})
    pose = HandPose.facing_camera(640.0, offset=(20.0, 60.0))
    with StereoRenderer(rig) as r:
        left, right = r.render(j, pose)
    pts = HandModel().points(j, pose)
    ul = {n: tuple(rig.project(pts[n][None], "left")[0]) for n in NAMES}
    ur = {n: tuple(rig.project(pts[n][None], "right")[0]) for n in NAMES}
    return rig, left, right, pts, ul, ur


def _result(points, radius=8.0):
    win = {n: (int(p[0]) - 30, int(p[1]) - 30, int(p[0]) + 30, int(p[1]) + 30) for n, p in points.items()
           if n != "wrist"}
    return SimpleNamespace(state="tracking", points=dict(points), windows=win, radius=radius)


def _err(sp, truth):
    return float(np.linalg.norm(np.asarray(sp.xyz, float) - truth))


def _frames(m, pair, right_points, n=3):
    rig, left, right, pts, ul, ur = pair
    return [m.match(left, right, ul, _result(right_points)) for _ in range(n)]


def test_the_refinement_pulls_the_thumb_toward_the_palm(thumb_pair):
    # both trackers on the true tip: the refinement's match moves the right point ~2 px, 25 mm of depth
    pts, ur = thumb_pair[3], thumb_pair[5]
    sp = _frames(StereoMatcher(thumb_pair[0], StereoConfig(thumb_refine="on")), thumb_pair, ur)[-1]["thumb"]
    assert sp.reliable and _err(sp, pts["thumb"]) > 15.0
    assert float(np.asarray(sp.xyz)[2] - pts["thumb"][2]) > 15.0  # too far: toward the palm


def test_the_thumb_keeps_its_trackers_points(thumb_pair):
    pts, ur = thumb_pair[3], thumb_pair[5]
    out = _frames(StereoMatcher(thumb_pair[0], StereoConfig()), thumb_pair, ur)[-1]
    assert out["thumb"].reliable and _err(out["thumb"], pts["thumb"]) < 2.0
    # the other tips are refined as before (the same points either way)
    on = _frames(StereoMatcher(thumb_pair[0], StereoConfig(thumb_refine="on")), thumb_pair, ur)[-1]
    for n in ("index", "middle", "ring", "wrist"):
        assert np.allclose(out[n].xyz, on[n].xyz, atol=1e-6), n


def test_config_errors():
    with pytest.raises(HandmimicError, match="thumb_refine"):
        StereoConfig(thumb_refine="maybe")
