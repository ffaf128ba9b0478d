"""The edge-on hand's thumb looked for from a palm centre nearer the wrist (``wall_thumb_peak_low_r``).

On the real video (a right hand before a plain grey wall) the hand turns edge-on at 556-577:
index..little stack into one bump of the outline, the thumb sticks out as its own.
:mod:`handmimic.vision.wall_thumb_peak` reports the thumb at that bump, but from 563 the
tracker's palm centre slides up to the thumb's base (the palm seen edge-on is a thin strip; the
wrist filter follows the centre by the open hand's offset): seen from there the thumb's bump
is 2.5-4.3 tip radii tall (below ``wall_thumb_peak_min_reach``) or no bump at all (570-574), the
thumb is reported on the stacked fingers, and :mod:`handmimic.vision.wall_model_place` refuses to
place index and middle (the thumb's point lies among the long fingers, out of order).

:func:`thumb_peak_low`: where ``thumb_peak`` finds nothing and one of index..ring goes
unreported, the same check from the palm centre moved ``wall_thumb_peak_low_r`` palm radii
toward the wrist point (the wrist point moved with it, so that the rays' span keeps its
direction). Where it finds the thumb, ``wall_model_place`` places from that centre too. Only
the reported points change (the filters keep what they hold: the tracker's own path is the
same with the key on or off); the view's ``extra["thumb_low"]`` marks the frame. On a dark
background or a grey wall (every synthetic render: the stereo pipeline's frames are grey, and
``classify_background`` segments only colour frames by saturation) it never runs.

Measured: see the table below (filled in when measured).
"""

from __future__ import annotations

import numpy as np

from handmimic.vision import wall_thumb_peak


def thumb_peak_low(tr, image, palm: np.ndarray, wrist: np.ndarray, shown: dict):
    """:func:`handmimic.vision.wall_thumb_peak.thumb_peak` from the palm centre moved
    ``wall_thumb_peak_low_r`` palm radii toward the wrist point (the wrist moved with it), or
    None; else (the tip, the moved palm centre, the moved wrist). Only while one of index..ring goes unreported (an edge-on hand's lost fingers)."""
    cfg = tr.cfg
    if cfg.wall_thumb_peak_low_r <= 0 or all(k in shown for k in ("index", "middle", "ring")):
        return None
    palm = np.asarray(palm, float)
    wrist = np.asarray(wrist, float)
    d = wrist - palm
    n = float(np.hypot(*d))
    if n < 1.0:
        return None
    shift = cfg.wall_thumb_peak_low_r * tr.hand.palm_radius * d / n
    tip = wall_thumb_peak.thumb_peak(tr, image, palm + shift, wrist + shift, shown)
    return None if tip is None else (tip, palm + shift, wrist + shift)

