"""PipelineConfig.fold_one_view_rays_max (hand/fold_one_view.py): the "rays" treatment of a one-view
fold with a stereo point, only while few long fingers are folded (the two-finger folds, not the fist)."""
from types import SimpleNamespace

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.geometry.rig import Rig
from handmimic.hand import fold_one_view
from handmimic.pipeline import PipelineConfig


def _pipe(fl, fr):
    rig = Rig.ideal(640, 480, baseline_mm=50.0)
    return SimpleNamespace(rig=rig, left_tracker=SimpleNamespace(folded=fl),
                           right_tracker=SimpleNamespace(folded=fr))


def test_gate_opens_for_two_folds_and_shuts_for_three():
    X = np.array([10.0, -20.0, 600.0])
    # index folded in the left view only (a stereo point), middle folded in both
    pipe = _pipe({"index": True, "middle": True}, {"index": False, "middle": True})
    uv_only = {}
    given = fold_one_view.apply(pipe, "drop", {"index", "middle"}, {"index": X}, uv_only, rays_max=2)
    assert set(uv_only) == {"index"} and given == {"index"}
    for v in ("left", "right"):
        assert np.allclose(uv_only["index"][v], pipe.rig.project(X.reshape(1, 3), v)[0], atol=1e-6)
    # the ring folded too: three long folds, the gate shuts ("drop" alone: the stereo point stays)
    pipe3 = _pipe({"index": True, "middle": True, "ring": True}, {"index": False, "middle": True, "ring": True})
    uv3 = {}
    assert fold_one_view.apply(pipe3, "drop", {"index", "middle", "ring"}, {"index": X}, uv3, rays_max=2) == set()
    assert uv3 == {}
    # off (None): as "drop"
    uv0 = {}
    fold_one_view.apply(pipe, "drop", {"index", "middle"}, {"index": X}, uv0, rays_max=None)
    assert uv0 == {}


def test_gate_still_drops_the_unfolded_views_point():
    pipe = _pipe({"ring": False}, {"ring": True})
    uv_only = {"ring": {"left": (100.0, 100.0), "right": (90.0, 160.0)}}
    fold_one_view.apply(pipe, "drop", {"ring"}, {}, uv_only, rays_max=2)
    assert uv_only["ring"] == {"right": (90.0, 160.0)}


def test_config_key():
    assert PipelineConfig.from_dict({"fold_one_view_rays_max": 2}).fold_one_view_rays_max == 2
    assert PipelineConfig.from_dict({"fold_one_view_rays_max": None}).fold_one_view_rays_max is None
    assert PipelineConfig().fold_one_view_rays_max == 2  # on by default
    assert PipelineConfig.from_dict({}).fold_one_view_rays_max == 2
    for bad in ({"fold_one_view_rays_max": 0}, {"fold_one_view_rays_max": 4}):
        with pytest.raises(HandmimicError):
            PipelineConfig.from_dict(bad)
