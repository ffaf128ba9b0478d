"""The pipeline with no config behaves as one whose file restates the defaults.

Round 2 of session 6: ``Pipeline`` read ``config.ik`` (None without a config file) to decide whether a
finger both views flag folded goes to the IK with both views' rays (``IKConfig.fold_stereo_mm_per_rad``),
while the solver itself ran ``IKConfig()``: the default run had the solver's half of the mechanism only,
and a config file restating the defaults changed the result (IR seed 1: index 32 mm off without a file,
passed with one)."""

import math
from pathlib import Path

import pytest


@pytest.fixture(scope="module")
def seq_i(render_seq) -> Path:
    # the index folds in both views from frame ~30 on
    return render_seq("I", 3, frames=45)


def _run(seq, config):
    import cv2

    from handmimic.eval.movements import run_sequence_dir

    cv2.setNumThreads(1)
    recs, _ = run_sequence_dir(seq, config)
    return recs


def _both(recs):
    return [(r["frame"], p) for r in recs for p, v in (r.get("points") or {}).items()
            if v and v.get("ray_view") == "both"]


def test_no_config_equals_a_config_restating_the_defaults(seq_i):
    from handmimic.pipeline import PipelineConfig

    a = _run(seq_i, None)
    b = _run(seq_i, PipelineConfig.from_dict({"ik": {"fold_stereo_mm_per_rad": 10.0}}))
    assert len(a) == len(b)
    for ra, rb in zip(a, b):
        assert ra["state"] == rb["state"]
        pa, pb = ra.get("points") or {}, rb.get("points") or {}
        assert set(pa) == set(pb)
        for p in pa:
            if not pa[p]:
                assert not pb[p]
                continue
            assert pa[p].get("source") == pb[p].get("source")
            assert pa[p].get("ray_view") == pb[p].get("ray_view")
            if pa[p].get("xyz") is not None:
                assert math.dist(pa[p]["xyz"], pb[p]["xyz"]) < 1e-3
    # and the folded index is solved on both views' rays in the default run
    assert len(_both(a)) >= 5


def test_fold_stereo_off_takes_neither_half(seq_i):
    from handmimic.pipeline import PipelineConfig

    recs = _run(seq_i, PipelineConfig.from_dict({"ik": {"fold_stereo_mm_per_rad": None}}))
    assert _both(recs) == []
