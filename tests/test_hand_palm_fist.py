"""MapPalm in the fist (hand/palm.py ``single``, ``reach_mm``, ``min_tips``): a lone closing thumb or a
long finger's wrong 3-D point must not turn or move the held palm."""

import numpy as np
import pytest

from handmimic.hand.calibration import HandCalibration
from handmimic.hand.model import HandModel, HandParams, HandPose, zero_joints
from handmimic.hand.palm import MapPalm
from handmimic.pipeline import PipelineConfig

LONG = ("index", "middle", "ring")


def _angle(R1, R2):
    return np.degrees(np.arccos(np.clip((np.trace(R1.T @ R2) - 1) / 2, -1, 1)))


def _setup():
    params = HandParams()
    pose0 = HandPose.facing_camera(500.0, roll_deg=4.0)
    return HandCalibration(params, pose0.R, pose0.t), HandModel(params), pose0


def _fist_with_closing_thumb(tr, model, pose0, steps=20, move_mm=24.0):
    """A still palm; the long fingers flagged folded; the thumb tip moves ``move_mm`` across the
    palm (palm -x, toward the little finger) in ``steps`` frames. Returns the last pose."""
    pts0 = model.points(zero_joints(), pose0)
    across = -pose0.R[:, 0]
    out = None
    for k in range(1, steps + 1):
        pts = dict(pts0)
        pts["thumb"] = np.asarray(pts0["thumb"], float) + across * move_mm * k / steps
        out = tr.update(pts, folded=set(LONG))
    return out


def test_a_lone_closing_thumb_turns_the_palm_only_while_fully_in_the_gate():
    """The long fingers folded (CH), the thumb alone closes 24 mm across the palm (gate 10 mm: full
    weight to 10 mm, none beyond 20): the one-tip fit follows it until its weight reaches 0 and the
    palm is held turned; with ``single="full"`` the fit stops at 10 mm, so the held turn is smaller
    (both measured against the still truth)."""
    cal, model, pose0 = _setup()
    old = _fist_with_closing_thumb(MapPalm(cal), model, pose0)
    new = _fist_with_closing_thumb(MapPalm(cal, single="full"), model, pose0)
    e_old, e_new = _angle(old.R, pose0.R), _angle(new.R, pose0.R)
    assert e_old > 3.0
    assert e_new < 0.75 * e_old
    assert np.linalg.norm(new.t - pose0.t) < np.linalg.norm(old.t - pose0.t) + 0.5


def test_full_still_follows_an_open_thumb_alone():
    """IMR: the thumb alone stays open (weight 1) while the palm turns 4 deg: ``single="full"`` keeps
    the one-tip fit and follows the turn as the default does."""
    cal, model, pose0 = _setup()
    import cv2

    turn = cv2.Rodrigues(np.radians([0.0, 0.0, 4.0]))[0]
    poses = []
    for tr in (MapPalm(cal), MapPalm(cal, single="full")):
        for s in np.linspace(0.1, 1.0, 10):
            pose = HandPose(cv2.Rodrigues(np.radians([0.0, 0.0, 4.0 * s]))[0] @ pose0.R, pose0.t)
            out = tr.update(model.points(zero_joints(), pose), folded=set(LONG))
        assert tr.weights["thumb"] == pytest.approx(1.0)
        poses.append(out)
    assert _angle(poses[1].R, poses[0].R) < 1e-6
    assert _angle(poses[1].R, turn @ pose0.R) < 4.0


def test_reach_gates_out_a_long_tip_at_the_wrong_distance_from_the_wrist():
    """The middle alone unfolded and seen 40 mm nearer the wrist than its open tip, in the open plane
    (a wrong 3-D point the normal-offset gate passes): without ``reach_mm`` it enters the one-tip fit
    and the palm's origin jumps > 10 mm; with ``reach_mm=8`` its weight is 0 and the origin holds."""
    cal, model, pose0 = _setup()
    pts0 = model.points(zero_joints(), pose0)
    w = np.asarray(pts0["wrist"], float)
    m = np.asarray(pts0["middle"], float)
    bad = dict(pts0)
    bad["middle"] = w + (m - w) * (1.0 - 40.0 / np.linalg.norm(m - w))
    bad["thumb"] = None
    res = {}
    for key, tr in (("off", MapPalm(cal)), ("on", MapPalm(cal, reach_mm=8.0))):
        tr.update(pts0)
        out = tr.update(bad, folded={"index", "ring"})
        res[key] = (out, dict(tr.weights))
    assert res["off"][1]["middle"] > 0.5
    assert np.linalg.norm(res["off"][0].t - pose0.t) > 10.0
    assert res["on"][1]["middle"] == 0.0
    assert np.linalg.norm(res["on"][0].t - pose0.t) < 1.0
    assert _angle(res["on"][0].R, pose0.R) < 0.5


def test_reach_keeps_open_fingers_of_a_turning_hand():
    """A turn changes no tip's distance from the wrist: with ``reach_mm`` an open hand turned 8 deg
    keeps every long finger's weight at 1."""
    import cv2

    cal, model, pose0 = _setup()
    tr = MapPalm(cal, reach_mm=8.0)
    for s in np.linspace(0.1, 1.0, 10):
        pose = HandPose(cv2.Rodrigues(np.radians([0.0, 5.0 * s, 6.0 * s]))[0] @ pose0.R, pose0.t)
        tr.update(model.points(zero_joints(), pose))
    assert all(tr.weights[f] == pytest.approx(1.0) for f in LONG)


def test_min_tips_two_holds_a_one_tip_fit():
    cal, model, pose0 = _setup()
    out = _fist_with_closing_thumb(MapPalm(cal, min_tips=2), model, pose0)
    assert _angle(out.R, pose0.R) < 1e-6


@pytest.mark.parametrize("kw", [{"single": "maybe"}, {"reach_mm": 0.0}, {"min_tips": 0}])
def test_bad_settings_are_refused(kw):
    cal, _, _ = _setup()
    with pytest.raises(ValueError):
        MapPalm(cal, **kw)


def test_pipeline_keys():
    c = PipelineConfig.from_dict({"palm_single": "full", "palm_reach_mm": 8, "palm_min_tips": 1})
    assert (c.palm_single, c.palm_reach_mm, c.palm_min_tips) == ("full", 8.0, 1)
    for bad in ({"palm_single": "x"}, {"palm_reach_mm": -1}, {"palm_min_tips": 0}):
        with pytest.raises(Exception):
            PipelineConfig.from_dict(bad)


def test_hold_prior_returns_to_the_calibrated_orientation_without_a_tip():
    """``hold="prior"``: once no tip is in the fit the orientation is the calibrated one (the default
    keeps the last fit's, here turned by the closing thumb)."""
    cal, model, pose0 = _setup()
    last = _fist_with_closing_thumb(MapPalm(cal), model, pose0, steps=40, move_mm=60.0)
    tr = MapPalm(cal, hold="prior")
    prior = _fist_with_closing_thumb(tr, model, pose0, steps=40, move_mm=60.0)
    assert tr.weights["thumb"] == 0.0
    assert _angle(last.R, cal.palm_R) > 3.0
    assert _angle(prior.R, cal.palm_R) < 1e-6
    with pytest.raises(ValueError):
        MapPalm(cal, hold="never")


def test_pipeline_defaults_are_the_fist_settings():
    c = PipelineConfig()
    assert (c.palm_single, c.palm_reach_mm, c.palm_min_tips, c.palm_hold) == ("full", 8.0, 1, "last")
    assert PipelineConfig.from_dict({"palm_reach_mm": None}).palm_reach_mm is None
    with pytest.raises(Exception):
        PipelineConfig.from_dict({"palm_hold": "x"})
