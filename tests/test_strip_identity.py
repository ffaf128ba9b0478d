"""strip_identity.trace_base: a finger's strip of the mask traced from its tip to the palm."""

import numpy as np
import cv2

from handmimic.vision import strip_identity as si
from handmimic.vision.config import TrackerConfig


def _hand():
    """A palm disc (centre (200, 260), radius 70) with three fingers (width 24) upwards, tilted."""
    m = np.zeros((400, 400), np.uint8)
    cv2.circle(m, (200, 260), 70, 255, -1)
    bases = {"a": (150, 215), "b": (200, 195), "c": (250, 215)}
    tips = {"a": (110, 90), "b": (200, 70), "c": (290, 90)}
    for k in bases:
        cv2.line(m, bases[k], tips[k], 255, 24)
    return m > 0, bases, tips


def test_base_where_strip_meets_palm():
    m, bases, tips = _hand()
    palm = np.array([200.0, 260.0])
    for k in tips:
        b = si.trace_base(m, np.array(tips[k], float), palm, 12.0, 70.0)
        assert b is not None
        # on the finger's line, within 1.5 finger widths of where it enters the disc
        assert np.hypot(*(b - np.array(bases[k]))) < 36.0, (k, b)
    # the three bases keep the fingers' order seen from the palm centre
    ang = [si._angle(si.trace_base(m, np.array(tips[k], float), palm, 12.0, 70.0) - palm) for k in "abc"]
    assert ang[0] < ang[1] < ang[2]


def test_no_strip_from_the_background():
    m, _, _ = _hand()
    assert si.trace_base(m, np.array([40.0, 40.0]), np.array([200.0, 260.0]), 12.0, 70.0) is None


def test_off_by_default():
    cfg = TrackerConfig()
    assert cfg.wall_strip_reacquire is False
    assert TrackerConfig.from_dict({"wall_strip_reacquire": True}).wall_strip_reacquire is True
