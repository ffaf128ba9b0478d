"""The tracker at 1280x720 (the issue's target: the same behaviour as at 640x480, errors scaled by
the image size): a fold over the palm rendered at 1280x720, its final tips within twice the
640x480 tolerance."""

from __future__ import annotations

import json
import math

import pytest


@pytest.fixture(scope="module")
def im1_hd(tmp_path_factory):
    from handmimic.synth.sequence import generate_sequence
    # IM seed 1: index and middle fold over the palm; at 1280x720 the right view's lower-palm
    # shading line passed for the folded index tip (31 px off) until fold_static_lateral_r
    return generate_sequence("IM", 1, tmp_path_factory.mktemp("hd") / "IM_s1", size=(1280, 720),
                             progress=False)


def test_fold_at_1280x720(im1_hd):
    from handmimic.io.sequence import Sequence
    from handmimic.vision.tracker import TIPS, FingertipTracker

    truth = [json.loads(line) for line in open(im1_hd / "truth.jsonl")]
    tr = FingertipTracker()
    for frame in Sequence.open(im1_hd).frames():
        res = tr.update(frame.right)
    assert res.state == "tracking"
    # the tip radius scales with the image: ~2x the 640x480 one (7.7 px there)
    assert 12.0 < res.radius < 19.0
    tol = 2 * 6.0  # 2x the 640x480 tolerance (6 px), the image being 2x as wide
    last = truth[-1]["points"]
    for k in TIPS:
        p = res.points[k]
        assert p is not None, k
        g = last[k]["right"]
        assert math.hypot(p[0] - g[0], p[1] - g[1]) < tol, k
