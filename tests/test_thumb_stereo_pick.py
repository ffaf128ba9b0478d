"""Both views' thumb tracks made to agree along the epipolar line (``thumb_follow_stereo``,
:func:`handmimic.vision.thumb.stereo_pick`) and the index / middle as occluders of the hidden
thumb where both views' points lie on them (:data:`handmimic.hand.thumb_hidden._OCC_BOTH`).
Constructed scenes with ground truth (a parallel rig, known 3-D points)."""

from __future__ import annotations

from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from handmimic.geometry.rig import Rig
from handmimic.vision import thumb
from handmimic.vision.config import TrackerConfig
from handmimic.vision.extract import Candidate

K = np.array([[600.0, 0, 320], [0, 600.0, 240], [0, 0, 1]])
RIG = Rig(640, 480, K, None, K, None, np.eye(3), np.array([-100.0, 0.0, 0.0]))
X = np.array([10.0, 5.0, 350.0])  # the thumb's tip, left camera frame mm
R = 8.0  # tip radius px


def _tracker(hyps, cands=()):
    cfg = TrackerConfig()
    hand = SimpleNamespace(radius=R)
    kf = cv2.KalmanFilter(4, 2)
    p = hyps[0].pos
    kf.statePost = np.array([[p[0]], [p[1]], [0.0], [0.0]], np.float32)
    tr = SimpleNamespace(cfg=cfg, hand=hand, filters={"thumb": SimpleNamespace(kf=kf)})
    tr._thumb = {"hand": hand, "hyps": list(hyps), "cands": list(cands)}
    res = SimpleNamespace(points={"thumb": (float(p[0]), float(p[1]))}, measured={"thumb": True})
    return tr, res


def _cand(uv, score=0.55):
    uv = np.asarray(uv, float)
    return Candidate(uv, np.array([0.0, -1.0]), score, 5, R, uv.copy(), rim=True)


def _uv(view, P=X):
    return RIG.project(np.asarray(P, float)[None], view)[0]


def test_the_view_off_the_line_takes_its_track_that_agrees():
    uL, uR = _uv("left"), _uv("right")
    wrong = uR + np.array([0.0, 20.0])  # on the occluder's outline, 20 px off the line
    lt, lres = _tracker([thumb._Hyp(uL, [0, 0], 0.0, _cand(uL))])
    rt, rres = _tracker([thumb._Hyp(wrong, [1, 2], 0.0, _cand(wrong)), thumb._Hyp(uR, [0, 0], 1.0, _cand(uR))])
    assert thumb.stereo_pick(lt, rt, lres, rres, RIG, ref_depth=360.0)
    np.testing.assert_allclose(rres.points["thumb"], uR, atol=1e-9)
    np.testing.assert_allclose(rt.filters["thumb"].kf.statePost[:2, 0], uR, atol=1e-3)
    assert rt._thumb["hyps"][0].cost == pytest.approx(0.0)
    assert rt._thumb["hyps"][1].cost > 0.0  # the wrong track falls behind
    np.testing.assert_allclose(lres.points["thumb"], uL, atol=1e-9)  # the left view kept its winner
    # triangulated, the picked pair is the true tip
    np.testing.assert_allclose(RIG.triangulate(uL[None], np.asarray(rres.points["thumb"])[None])[0], X, atol=1e-6)


def test_a_candidate_off_every_track_becomes_the_winner():
    uL, uR = _uv("left"), _uv("right")
    wrong = uR + np.array([0.0, -25.0])
    lt, lres = _tracker([thumb._Hyp(uL, [0, 0], 0.0, _cand(uL))])
    rt, rres = _tracker([thumb._Hyp(wrong, [0, 0], 0.0, _cand(wrong))], cands=[_cand(uR, 0.6)])
    assert thumb.stereo_pick(lt, rt, lres, rres, RIG, ref_depth=350.0)
    top = rt._thumb["hyps"][0]
    np.testing.assert_allclose(top.pos, uR, atol=1e-9)
    assert top.cand is not None and rres.measured["thumb"]
    assert len(rt._thumb["hyps"]) == 2


def test_agreeing_winners_and_impossible_depths_left_alone():
    uL, uR = _uv("left"), _uv("right")
    lt, lres = _tracker([thumb._Hyp(uL, [0, 0], 0.0, _cand(uL))])
    other = uR + np.array([0.0, 30.0])
    rt, rres = _tracker([thumb._Hyp(uR, [0, 0], 0.0, _cand(uR)), thumb._Hyp(other, [0, 0], 0.5)])
    assert not thumb.stereo_pick(lt, rt, lres, rres, RIG, ref_depth=350.0)
    np.testing.assert_allclose(rres.points["thumb"], uR)
    assert rt._thumb["hyps"][0].pos is not None and np.allclose(rt._thumb["hyps"][0].pos, uR)
    # the right winner off the line; the only track on the line lies at 2x the depth (on the same
    # row, disparity halved): not taken, the winners stay
    far = _uv("right", X * 2.0)
    far = np.array([far[0], uR[1] + 20.0])
    rt, rres = _tracker([thumb._Hyp(far, [0, 0], 0.0, _cand(far)),
                         thumb._Hyp(_uv("right", X * 2.0) + [0, 0], [0, 0], 0.2)])
    lt, lres = _tracker([thumb._Hyp(_uv("left", X * 2.0), [0, 0], 0.0)])
    # a left winner at 2x the depth too: every pair at 700 mm lies outside the hand's band (350)
    assert not thumb.stereo_pick(lt, rt, lres, rres, RIG, ref_depth=350.0)
    np.testing.assert_allclose(rres.points["thumb"], far)


def test_not_engaged_and_config_key():
    uL = _uv("left")
    lt, lres = _tracker([thumb._Hyp(uL, [0, 0], 0.0)])
    rt, rres = _tracker([thumb._Hyp(uL + 50, [0, 0], 0.0)])
    rt._thumb["hyps"] = []  # the right view is not following the thumb over the palm
    assert not thumb.stereo_pick(lt, rt, lres, rres, RIG, ref_depth=350.0)
    assert not thumb.stereo_pick(lt, lt, lres, None, RIG)
    assert TrackerConfig().thumb_follow_stereo is False  # off by default (measured losses)
    assert TrackerConfig.from_dict({"thumb_follow_stereo": True}).thumb_follow_stereo is True


def _middle_scene():
    """The index and ring folded over the palm (TIMR's ranges), the middle open; the thumb folded."""
    from handmimic.hand.model import HandModel, HandPose, zero_joints
    m = HandModel()
    pose = HandPose.facing_camera(350.0)
    J = zero_joints()
    J.update(index_mcp_fe=65.0, index_pip_fe=95.0, index_dip_fe=63.0,
             ring_mcp_fe=65.0, ring_pip_fe=95.0, ring_dip_fe=63.0, thumb_tm_fe=57.0, thumb_mcp_aa=2.0, thumb_mcp_fe=48.0, thumb_ip_fe=42.0)
    return m, pose, J


CAMS = {"left": np.zeros(3), "right": np.array([100.0, 0.0, 0.0])}


def test_index_counts_as_occluder_only_where_both_views_lie_on_it(monkeypatch):
    from handmimic.hand import thumb_hidden as th
    m, pose, J = _middle_scene()
    assert len(th.occluders(m, pose, J)) == 1  # the folded ring (_OCC)
    assert len(th.occluders(m, pose, J, fingers=th._OCC_BOTH)) == 1  # the folded index
    mid = m.chain("index", J, pose)
    on = 0.5 * (mid[1] + mid[2])  # the index's middle phalanx: on the occluder in both views
    rays = {v: (c, on - c) for v, c in CAMS.items()}
    out = th.refine(m, pose, J, rays, CAMS, q_prev=[50.0, 0.0, 40.0, 35.0])
    assert out is not None and sorted(out[2]) == ["left", "right"]
    q = out[0]
    assert 0.0 <= q["thumb_tm_fe"] <= 70.0 and 0.0 <= q["thumb_ip_fe"] <= 90.0
    # one view's point off every folded finger (the thumb's tip seen beside the index): left alone
    far = on + np.array([0.0, 150.0, 0.0])  # well off the hand
    rays1 = {"left": rays["left"], "right": (CAMS["right"], far - CAMS["right"])}
    assert th.refine(m, pose, J, rays1, CAMS) is None
    assert th.refine(m, pose, J, {"left": rays["left"]}, CAMS) is None  # one view only
    # the ring open (TI, TM, TIM: the thumb beside the folded finger, visible): left alone
    J_open = dict(J, ring_mcp_fe=0.0, ring_pip_fe=0.0, ring_dip_fe=0.0)
    assert th.refine(m, pose, J_open, rays, CAMS) is None
    monkeypatch.setattr(th, "_OCC_BOTH", ())
    assert th.refine(m, pose, J, rays, CAMS) is None  # off: the ring only, as before (not on it)
