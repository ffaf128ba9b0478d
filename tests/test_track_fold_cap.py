"""``fold_cap_centre`` (off by default): a folded tip's dark end found on its shaded cap's upper
edge is put at the cap's centre along the finger's axis (the distal sphere's projection, whose
centre is the true tip). Seeded stereo render of the 17-movement generator (noise-free); truth
from truth.jsonl."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.io.sequence import Sequence
from handmimic.vision.config import TrackerConfig
from handmimic.vision.extract import Candidate
from handmimic.vision.tracker import FingertipTracker, _rot


@pytest.fixture(scope="module")
def timr4(render_seq):
    return render_seq("TIMR", 4)  # the right view's index: on its cap's top


def test_key_default_off():
    assert not TrackerConfig().fold_cap_centre
    assert TrackerConfig.from_dict({"fold_cap_centre": True}).fold_cap_centre


def test_cap_centre_moves_a_point_on_the_caps_top_to_the_tip(timr4):
    seq = Sequence.open(timr4)
    tr = FingertipTracker(TrackerConfig())
    img = res = None
    for fr in seq:
        img = fr.right
        res = tr.update(img)
    assert tr.folded["index"]
    t = np.asarray(seq.truth[-1]["points"]["index"]["right"], float)
    r = tr.hand.radius
    ax = _rot(tr.hand.directions["index"], tr._turn_est)
    # the default tracker's own point lies about one tip radius up the axis from the truth
    assert float((np.asarray(res.points["index"]) - t) @ ax) > 0.7 * r
    top = Candidate(uv=t + r * ax, direction=-ax, score=0.5, count=3, radius=r, centroid=t + r * ax)
    assert tr._cap_centre(img, top, ax, r)
    assert float(np.hypot(*(top.uv - t))) < 2.5
    # a point already at the cap's centre stays there
    mid = Candidate(uv=t.copy(), direction=-ax, score=0.5, count=3, radius=r, centroid=t.copy())
    tr._cap_centre(img, mid, ax, r)
    assert float(np.hypot(*(mid.uv - t))) < 2.0
    # on the lit palm far from any cap nothing is moved
    palm = Candidate(uv=t - 4.0 * r * ax, direction=-ax, score=0.5, count=3, radius=r, centroid=t - 4.0 * r * ax)
    before = palm.uv.copy()
    if tr._cap_centre(img, palm, ax, r):
        assert float(np.hypot(*(palm.uv - before))) < 1.2 * r
