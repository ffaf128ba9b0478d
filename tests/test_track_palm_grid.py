"""The palm match on a fixed pixel grid (``TrackerConfig.palm_match_grid``, issue #3's wrist point):
the silhouette match's measured palm centre must not depend on where the prediction put the search
box, or a still hand's palm cycles frame to frame (TIMR seed 0's right view: 280.6 <-> 282.5 px).
A seeded mono render of the 17-movement generator's TIMR; the tracker is run to its last frame and
its palm match is then called with predictions a few px apart on that same image."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.io.sequence import Sequence
from handmimic.vision.config import TrackerConfig
from handmimic.vision.tracker import FingertipTracker


@pytest.fixture(scope="module")
def timr(tmp_path_factory):
    """Grey left-view frames of TIMR seed 0."""
    import cv2
    from handmimic.synth.sequence import generate_sequence
    path = generate_sequence("TIMR", 0, tmp_path_factory.mktemp("grid") / "TIMR_s0", mono=True, progress=False)
    return [f.left if f.left.ndim == 2 else cv2.cvtColor(f.left, cv2.COLOR_BGR2GRAY) for f in Sequence.open(path)]


def _tracked(frames, grid: bool):
    import cv2
    cv2.setNumThreads(1)
    tr = FingertipTracker(TrackerConfig(palm_match_grid=grid))
    for f in frames:
        tr.update(f)
    return tr


def _matches(tr, image):
    """The palm centre measured from predictions shifted by up to 2.6 px around the filter's."""
    c = tr.filters["wrist"].position - tr._wrist_offset
    out = []
    for d in [(0, 0), (0.4, 0), (0, 0.7), (1.3, -1.1), (-2.6, 1.9), (2.1, 2.6)]:
        m = tr._match_palm(image, c + np.array(d))
        assert m is not None
        out.append(m)
    return np.array(out)


def test_key_default_off():
    assert TrackerConfig().palm_match_grid is False


def test_grid_box_starts_and_ends_on_the_step(timr):
    tr = _tracked(timr[:3], True)
    k = int(round(1.0 / tr._palm_scale()))
    assert k >= 1 and abs(1.0 / k - tr._palm_scale()) < 1e-12
    h, w = tr._shape
    for box in [(5, 7, 101, 90), (0, 0, 33, 17), (w - 40, h - 30, w, h)]:
        g = tr._grid_box(box)
        assert g[0] % k == 0 and g[1] % k == 0
        assert g[0] <= box[0] and g[1] <= box[1] and g[2] >= box[2] and g[3] >= box[3]
        assert g[2] == w or g[2] % k == 0
        assert g[3] == h or g[3] % k == 0


def test_the_measured_palm_does_not_follow_the_prediction(timr):
    image = timr[-1]
    on = _matches(_tracked(timr, True), image)
    assert np.abs(on - on[0]).max() < 1e-6  # one image, one grid: one answer
    off = _matches(_tracked(timr, False), image)
    # the witness: without the grid the same image gives answers that move with the box
    assert np.abs(off - off[0]).max() > 0.2


def test_a_still_hand_has_a_still_palm(timr):
    tr = _tracked(timr, True)
    palms = []
    for _ in range(12):
        res = tr.update(timr[-1])
        palms.append(res.extra["palm"])
    palms = np.array(palms[4:])
    assert np.ptp(palms, axis=0).max() < 0.05
