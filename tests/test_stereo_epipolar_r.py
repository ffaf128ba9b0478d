"""StereoConfig.max_epipolar_r: the right tracker's tip may lie farther off the epipolar line when the
tip is big (the limit in tip radii), never less far than max_epipolar_px."""
from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.geometry.rig import Rig
from handmimic.hand.model import HandModel, HandPose, zero_joints
from handmimic.vision.stereo import StereoConfig, StereoMatcher

NAMES = ("thumb", "index", "middle", "ring", "wrist")


@pytest.fixture(scope="module")
def pair():
    from handmimic.synth.render import StereoRenderer

    rig = Rig.ideal(640, 480, baseline_mm=100.0)
    pose = HandPose.facing_camera(420.0, offset=(50.0, 90.0))
    with StereoRenderer(rig) as r:
        left, right = r.render(zero_joints(), pose)
    pts = HandModel().points(zero_joints(), pose)
    ul = {n: rig.project(pts[n][None], "left")[0] for n in NAMES}
    ur = {n: rig.project(pts[n][None], "right")[0] for n in NAMES}
    return rig, left, right, pts, ul, ur


def _match(pair, cfg, radius, shift):
    rig, left, right, pts, ul, ur = pair
    win = {n: (int(ur[n][0]) - 30, int(ur[n][1]) - 30, int(ur[n][0]) + 30, int(ur[n][1]) + 30) for n in NAMES}
    # the right tracker's index ``shift`` px below the line (rectified rig: the line is a row)
    p = {n: (ur[n][0], ur[n][1] + (shift if n == "index" else 0.0)) for n in NAMES}
    res = StereoMatcher(rig, cfg).match(left, right, ul, SimpleNamespace(state="tracking", points=p, windows=win,
                                                                         radius=radius))
    return res, pts


def test_the_line_limit_grows_with_the_tip_radius(pair):
    res, _ = _match(pair, StereoConfig(), 12.0, 4.6)
    assert not res["index"].reliable and res["index"].reason == "epipolar"
    res, pts = _match(pair, StereoConfig(max_epipolar_r=0.45), 12.0, 4.6)  # 5.4 px at radius 12
    assert res["index"].reliable and res["index"].reason == ""
    assert np.linalg.norm(res["index"].xyz - pts["index"]) < 6.0
    # a small tip keeps max_epipolar_px (0.45 x 6 = 2.7 < 4): the same refusal as without the key
    res, _ = _match(pair, StereoConfig(max_epipolar_r=0.45), 6.0, 4.6)
    assert not res["index"].reliable and res["index"].reason == "epipolar"
    # beyond the radius limit: refused
    res, _ = _match(pair, StereoConfig(max_epipolar_r=0.45), 12.0, 6.0)
    assert not res["index"].reliable and res["index"].reason == "epipolar"


def test_max_epipolar_r_validated():
    with pytest.raises(HandmimicError, match="max_epipolar_r"):
        StereoConfig(max_epipolar_r=-1)
    assert StereoConfig().max_epipolar_r == 0.0
