"""PipelineConfig.fold_one_view (hand/fold_one_view.py): a long finger folded in one view only."""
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


def test_rays_mode_gives_both_projections_of_the_stereo_point():
    pipe = _pipe({"index": True, "middle": True}, {"index": False, "middle": True})
    X = np.array([10.0, -20.0, 600.0])
    xyz = {"index": X, "middle": X + 5}
    uv_only = {}
    fold_one_view.apply(pipe, "rays", {"index", "middle"}, xyz, uv_only)
    assert set(uv_only) == {"index"}  # the both-views fold is left to the pipeline's own rule
    for v in ("left", "right"):
        q = pipe.rig.project(X.reshape(1, 3), v)[0]
        assert np.allclose(uv_only["index"][v], q, atol=1e-6)
    # the two rays through the projections meet at the stereo point
    back = pipe.rig.triangulate(np.array([uv_only["index"]["left"]]), np.array([uv_only["index"]["right"]]))
    assert np.allclose(np.asarray(back).reshape(-1)[:3], X, atol=1e-3)


def test_drop_mode_keeps_only_the_folded_views_point():
    pipe = _pipe({"ring": False, "index": True}, {"ring": True, "index": True})
    uv_only = {"ring": {"left": (100.0, 100.0), "right": (90.0, 160.0)},
               "index": {"left": (200.0, 100.0), "right": (190.0, 101.0)}}
    fold_one_view.apply(pipe, "drop", {"ring", "index"}, {}, uv_only)
    assert uv_only["ring"] == {"right": (90.0, 160.0)}
    assert len(uv_only["index"]) == 2  # folded in both views: untouched
    # "rays" alone leaves a finger without a stereo point as it was
    uv2 = {"ring": {"left": (100.0, 100.0), "right": (90.0, 160.0)}}
    fold_one_view.apply(pipe, "rays", {"ring"}, {}, uv2)
    assert len(uv2["ring"]) == 2


def test_not_folded_or_thumb_untouched():
    pipe = _pipe({"thumb": True, "middle": False}, {"thumb": False, "middle": False})
    uv_only = {"thumb": {"left": (1.0, 2.0), "right": (3.0, 4.0)}}
    fold_one_view.apply(pipe, "both", {"thumb"}, {"middle": np.array([0.0, 0.0, 500.0])}, uv_only)
    assert uv_only == {"thumb": {"left": (1.0, 2.0), "right": (3.0, 4.0)}}


def test_config_key():
    assert PipelineConfig().fold_one_view == "drop"
    assert PipelineConfig.from_dict({}).fold_one_view == "drop"
    assert PipelineConfig.from_dict({"fold_one_view": None}).fold_one_view is None
    assert PipelineConfig.from_dict({"fold_one_view": "drop"}).fold_one_view == "drop"
    with pytest.raises(HandmimicError):
        PipelineConfig.from_dict({"fold_one_view": "sideways"})
