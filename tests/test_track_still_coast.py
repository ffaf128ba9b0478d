"""A fist held still keeps its folded tips (``TrackerConfig.still_coast_grey``, issue #3's loss
detection and issue #6's demo grasp): frames on which the hand's part of the image has not changed
do not count toward the coast limits. A seeded mono render of the 17-movement generator's CH; its
most closed frame is shown again and again, as a camera sees a fist that holds a glass."""

from __future__ import annotations

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.io.sequence import Sequence
from handmimic.vision.config import TrackerConfig
from handmimic.vision.tracker import TIPS, FingertipTracker


@pytest.fixture(scope="module")
def fist(tmp_path_factory):
    """(frames up to the most closed one, the truth there) of CH seed 0, left view, grey."""
    import cv2
    from handmimic.synth.sequence import generate_sequence
    path = generate_sequence("CH", 0, tmp_path_factory.mktemp("still") / "CH_s0", mono=True, progress=False)
    seq = Sequence.open(path)
    frames = [f.left if f.left.ndim == 2 else cv2.cvtColor(f.left, cv2.COLOR_BGR2GRAY) for f in seq]
    flex = [sum(abs(v) for v in (t.get("human") or {}).values() if v is not None) for t in seq.truth]
    k = int(np.argmax(flex))
    return frames[:k + 1], seq.truth[k]


def _hold(fist, grey: float, noise: float, n: int = 120):
    """Track up to the closed frame, then show it ``n`` more times (fresh noise each time)."""
    import cv2
    cv2.setNumThreads(1)
    frames, _ = fist
    tr = FingertipTracker(TrackerConfig(still_coast_grey=grey))
    for f in frames:
        res = tr.update(f)
    held = []
    rng = np.random.default_rng(3)
    lost = set()
    for _ in range(n):
        f = frames[-1]
        if noise:
            f = np.clip(f + rng.normal(0, noise, f.shape) + 0.5, 0, 255).astype(np.uint8)
        res = tr.update(f)
        lost |= {k for k in TIPS if res.state != "tracking" or res.points.get(k) is None}
        held.append(res.points.get("index"))
    return tr, held, res, lost


def test_key_default_and_validated():
    assert TrackerConfig().still_coast_grey == 8.0
    with pytest.raises(HandmimicError):
        TrackerConfig.from_dict({"still_coast_grey": -1.0})


@pytest.mark.parametrize("noise", [0.0, 8.0])
def test_a_still_fist_keeps_its_coasting_folded_index(fist, noise):
    # the folded index shows no tip-like candidate: it coasts on every frame of the hold
    _, _, _, lost_off = _hold(fist, 0.0, noise)
    assert "index" in lost_off  # the earlier rule: dropped after max_coast frames
    tr, held, res, lost_on = _hold(fist, 8.0, noise)
    assert "index" not in lost_on
    n = tr.missed["index"]
    assert n > tr.cfg.max_coast  # it coasted longer than the limit ...
    # ... and stayed where it was (the fold search had placed it early in the hold), near the truth
    assert max(np.linalg.norm(np.subtract(p, held[-1])) for p in held[-n:]) < 1.0
    truth = np.asarray(fist[1]["points"]["index"]["left"], float)
    assert np.linalg.norm(np.asarray(res.points["index"], float) - truth) < 3.0 * tr.hand.radius


def test_a_changed_image_is_not_still(fist):
    import cv2
    cv2.setNumThreads(1)
    frames, _ = fist
    tr = FingertipTracker(TrackerConfig())
    for f in frames:
        tr.update(f)
    pos = {k: tr.filters[k].position for k in tr._names()}
    tr.missed["index"] = max(1, tr.missed["index"])
    r = tr.hand.radius
    tr._still_ref = None
    assert not tr._still_image(frames[-1], pos, r)  # the first frame starts the reference
    assert tr._still_image(frames[-1], pos, r)  # the same image again: still
    assert not tr._still_image(np.roll(frames[-1], 3, axis=1), pos, r)  # the hand moved 3 px
    tr.missed = {k: 0 for k in tr.missed}
    assert not tr._still_image(frames[-1], pos, r)  # nothing coasts: not looked at
    assert tr._still_ref is None
