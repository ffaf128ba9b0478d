"""New thumb tracks over the palm (``thumb_follow_birth``, :func:`handmimic.vision.thumb._births`).

Ground truth: the rendered TIM seed 18 (the thumb crosses the palm while the index and middle
fold over its path; the tracks lose the cap in the crossing and take the folded fingers'
outlines, 49 px off in the left view at the last frame, while the thumb comes to rest, visible,
at the ring finger's base)."""

from __future__ import annotations

import pytest

from handmimic.errors import HandmimicError
from handmimic.vision.config import TrackerConfig


@pytest.fixture(scope="module")
def tim18(render_seq):
    return render_seq("TIM", 18)


def test_thumb_birth_config_validated():
    assert TrackerConfig().thumb_follow_birth is None and not TrackerConfig().thumb_follow_birth_both  # off
    for bad in ({"thumb_follow_birth": -1.0}, {"thumb_follow_birth_r": 0.0}, {"thumb_follow_birth_reach": 0.0},
                {"thumb_follow_birth_frames": 0}, {"thumb_follow_birth_frames": 1.5},
                {"thumb_follow_birth_arrive": -1.0}, {"thumb_follow_birth_inside": -0.5}):
        with pytest.raises(HandmimicError):
            TrackerConfig(**bad)
    assert TrackerConfig.from_dict({"thumb_follow_birth": 6.0}).thumb_follow_birth == 6.0


def test_thumb_refound_where_it_comes_to_rest(tim18, last_thumb_err):
    off = last_thumb_err(tim18, TrackerConfig(), "left")
    on = last_thumb_err(tim18, TrackerConfig(thumb_follow_birth=6.0, thumb_follow_birth_arrive=15.0), "left")
    assert off > 20.0  # the tracks hold the folded fingers' outlines
    assert on < 4.0  # a new track on the resting cap wins
