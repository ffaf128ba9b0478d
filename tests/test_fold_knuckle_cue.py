"""PipelineConfig.fold_knuckle_cue (vision/fold_knuckle_cue.py): the tracker-side features of a folded
view's point and the views the model names for HandSolver.knuckle_views."""
from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.geometry.rig import Rig
from handmimic.pipeline import PipelineConfig
from handmimic.vision import fold_knuckle_cue as cue


def _rays(rig, uv):
    out = {}
    for f, views in uv.items():
        for v, p in views.items():
            x, y = rig.normalized_points(np.asarray([p], float), v)[0]
            R, _ = rig.pose(v)
            out.setdefault(f, {})[v] = (rig.camera_center(v), R.T @ np.array([x, y, 1.0]))
    return out


RIG = Rig.ideal(640, 480, baseline_mm=60.0)
X = np.array([20.0, -10.0, 400.0])


@pytest.mark.parametrize("dv", [-6.0, 3.0, 8.0])
def test_epi_is_the_signed_row_offset(dv):
    # an ideal rig (the epipolar lines are image rows): a right point moved down by dv px lies dv px
    # below the left point's epipolar line, and the left point as far above the right's
    pl = RIG.project(X.reshape(1, 3), "left")[0]
    pr = RIG.project(X.reshape(1, 3), "right")[0] + np.array([0.0, dv])
    rays = _rays(RIG, {"index": {"left": pl, "right": pr}})["index"]
    assert cue._epi(RIG, rays, "right", "left") == pytest.approx(dv, abs=0.05)
    assert cue._epi(RIG, rays, "left", "right") == pytest.approx(-dv, abs=0.05)


def _tracker(dirs, folded_at=0, frame=10):
    hand = SimpleNamespace(directions=dirs, scale=200.0, radius=6.0, contrast=100.0, polarity=1)
    return SimpleNamespace(hand=hand, frame=frame, _folded_at={"index": folded_at})


def test_features_of_a_folded_view():
    img = np.zeros((480, 640), np.uint8)
    img[:, :] = 20
    img[150:, :] = 120  # the image brighter from row 150 down: +v of a point at row 150
    up = np.array([0.0, -1.0])
    trk = {v: _tracker({"index": up}) for v in ("left", "right")}
    pl = RIG.project(X.reshape(1, 3), "left")[0]
    pr = RIG.project(X.reshape(1, 3), "right")[0] + np.array([0.0, 4.0])
    uv = {"index": {"left": (float(pl[0]), 150.0), "right": (float(pr[0]), 150.0 + 4.0)}}
    res = {v: SimpleNamespace(points={"wrist": (pl[0], 350.0)}, candidates={}) for v in ("left", "right")}
    feats = cue.features(RIG, trk, res, {"left": img, "right": img}, uv, _rays(RIG, uv), {"index", "ring"})
    assert set(feats) == {("index", "left"), ("index", "right")}  # the ring has no point: none
    x = dict(zip(cue.NAMES, feats[("index", "left")]))
    # the left point 200 px above its wrist along the set-up direction (up), scale 200 px: along 1
    assert x["along"] == pytest.approx(1.0) and x["lat"] == pytest.approx(0.0)
    assert x["fold_age"] == pytest.approx(10 / 30)
    assert x["score"] == 0.0  # no candidate at the point
    # two radii up (toward the set-up tip) the image is darker than at the point, two radii down brighter
    assert x["g_p2"] < 0 < x["g_m2"]
    y = dict(zip(cue.NAMES, feats[("index", "right")]))
    assert y["d_along"] == pytest.approx(-4.0 / 200.0, abs=2e-3) and x["d_along"] == pytest.approx(-y["d_along"])
    # an unfolded finger, a finger without the set-up hand: no features
    assert cue.features(RIG, trk, res, {"left": img, "right": img}, uv, _rays(RIG, uv), set()) == {}


def test_views_named_by_the_threshold():
    n = len(cue.NAMES)
    W = tuple([0.0] * n) + (0.0,)  # p 0.5 for every view
    Wa = tuple([1.0] + [0.0] * (n - 1)) + (0.0,)  # p = sigmoid(epi)
    feats = {("index", "left"): np.r_[3.0, np.zeros(n - 1)], ("index", "right"): np.r_[-3.0, np.zeros(n - 1)],
             ("ring", "left"): np.zeros(n)}
    assert cue.knuckle_views(feats, 0.4, W) == {"index": frozenset({"left", "right"}), "ring": frozenset({"left"})}
    assert cue.knuckle_views(feats, 0.6, W) == {}
    assert cue.knuckle_views(feats, 0.9, Wa) == {"index": frozenset({"left"})}
    assert cue.probability(feats[("index", "right")], Wa) == pytest.approx(1 / (1 + np.exp(3.0)))


def test_config_key():
    assert PipelineConfig().fold_knuckle_cue is None  # off by default
    assert PipelineConfig.from_dict({"fold_knuckle_cue": 0.7}).fold_knuckle_cue == 0.7
    for bad in (0.0, 1.0, -0.2):
        with pytest.raises(HandmimicError):
            PipelineConfig.from_dict({"fold_knuckle_cue": bad})


def test_the_pipeline_names_the_models_views(render_seq):
    # a rendered index fold (test_pipeline's I s3, 45 frames): the features are computed while the key
    # is set (or knuckle_collect) and leave the run alone; with the key set the solver's knuckle_views
    # are the model's views of them
    from handmimic.hand.ik import IKConfig
    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline

    seq = Sequence.open(render_seq("I", 3, frames=45))

    def run(config, collect=False):
        pipe = Pipeline(seq.rig, config)
        pipe.knuckle_collect = collect
        out = []
        try:
            for fr in seq.frames():
                pipe.knuckle_feats = None
                rec = pipe.process(fr).record
                kv = getattr(pipe.solver, "knuckle_views", None) if pipe.solver is not None else None
                out.append((rec, pipe.knuckle_feats, kv))
        finally:
            pipe.close()
        return out

    plain = run(PipelineConfig())
    seen = run(PipelineConfig(), collect=True)
    # the features change nothing: the same records (two runs of one config differ by ~1e-7 px in the
    # stereo right points, and under heavy load once by more: the frames' states and tracked tips kept)
    for (a, _, _), (b, _, _) in zip(plain, seen):
        assert a["state"] == b["state"] and {p: v["left"] is None for p, v in a["points"].items()} == \
            {p: v["left"] is None for p, v in b["points"].items()}
    assert all(f is None for _, f, _ in plain)
    feats = [f for _, f, _ in seen if f]
    assert feats and all(k[0] == "index" and len(x) == len(cue.NAMES) for f in feats for k, x in f.items())
    on = run(PipelineConfig(fold_knuckle_cue=0.3, ik=IKConfig(fold_knuckle=True)))
    for rec, f, kv in on:
        if f is not None:  # (every solved frame: {} without a folded view, and no view named then)
            assert kv == cue.knuckle_views(f, 0.3)
    assert any(f for _, f, _ in on)  # computed with the key set alone
