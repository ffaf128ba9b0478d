"""A fold end on another folded finger's point is that finger's (beyond the paper; session 16, foldid).

In the fist (CH, TIMR, TMR) the folded tips lie side by side over the palm, about 2-2.7 tip radii
apart across the hand. Each view's tracker looks for a finger's folded tip alone
(``FingertipTracker._fold_candidate``: the lowest dark rounded end in a band below its knuckle, within
``fold_lateral_r`` radii of its axis line; once folded, its settle search for a lower end within
``fold_settle_r`` radii below). Nothing there knows the neighbours: a neighbour's folded cap in the band
is as good an end as the finger's own, and the lower one wins. Session 15's class table of the failing
folded long fingers (CH/TMR/TIMR seeds 0-19 + 40-59, last frame) had 26 of 52 fingers with a view's point
nearest ANOTHER finger's joint. A per-frame trace of those (``/tmp/s16/foldid/trace.py``: each view's
filters against the truth's projected skeleton) shows at the frame the point went over:
the first fold find jumping from the knuckle onto a neighbour's cap that is already folded and tracked
there (CH s59 left middle onto the ring's point, 0.1 radii from it; TIMR s47 left middle, 0.8 radii; CH s4
left index onto the middle's, 1.3), or the settle search of a folded tip taking the neighbour's lower cap
(TIMR s2: the ring onto the middle's tip in both views, 27-29 px jumps, 1.4-1.5 radii from the middle's
point; TIMR s48 left ring, 0.3 radii). In each of these the neighbour's own point was right (within 0.4
radii of its tip).

:func:`refused` (``TrackerConfig.fold_taken_r``, tip radii; called in ``_fold_candidate`` for every end
that passed the search's own tests, first find and settle, ``refined`` on the dark background): an end
within ``fold_taken_r`` radii of the current point of another long finger (index, middle, ring or the
little finger: tracked, not reported) that this view tracks as folded (and not lost) is refused; the
search takes its next end, or none this frame. The finger holding the place keeps it: it was there
first, found by its own search. Two folded neighbours' tips lie >= 2 radii apart, so a limit under 2
refuses no real neighbour pair.

``fold_taken_column``: the end is refused only where it lies no nearer its own finger's column (the
set-up frame's tip and axis turned with the hand, moved with the palm centre: :mod:`fold_column`'s lines)
than the holder's; on its own column the holder is the intruder (CH s6: the left ring's end 1.2 radii
from its tip refused for a middle point itself 2.2 radii off its own tip).

Measured (``/tmp/s16/foldid/reval.py``, /tmp/s16/render_eval.py with a count of refusals, against the
start tree 81c1203's verdicts; the rule acts on 70 of the 120 tuning fist sequences): tuning CH TMR TIMR
seeds 0-19 + 40-59 (120) 77 -> 79 at 1.5 (+9 -7), 76 at 1.0 (+7 -8), **82 at 1.5 + column** (+9: CH s1
s9 s15 s16 s59, TIMR s2 s48, TMR s12 s56; -4: CH s6 s13 s46, TIMR s50). Of the losses CH s13 is a lucky
pass lost (the base's left middle already 27 px off, on the ring's tip); CH s46 / TIMR s50 are a good
refusal whose next end is a neighbour that is not yet flagged folded (TIMR s50 right: the ring's end by
the folded index refused at frame 41, the ring then confirms the folding middle's tip at frame 42, 14 px
off to the end, where the base confirmed its own tip at frame 48). 1.5 + column on held-out 20-39 of the
same three (60): 39 -> 37 (+CH s30; -CH s23 s34, TIMR s23, each the index 16-24 mm); off-default pool_off2
3-9 (21) 10 = 10, pool_off 0-2 (9) 3 -> 5 (+CH s1 s2); tuning TIM TIR 40-59 + IMR TIM TIR MR IM IR 0-19
(160, acted on 23: IMR 11, MR 7, TIM 4, IM 1, never TIR IR) 140 -> 137 (-IMR s7 s16, MR s18; IMR s16: the
ring's ends by the middle's folded point refused, all right refusals, and the ring then pairs on an end
48 px off in both views where the base shared the middle's, 18 px). Off: it loses on tuning and held-out.
Tried and dropped (not in the tree): taking no end on a frame where the end that would have won is refused
(the finger keeps its point): 85 of the 120 tuning fist sequences +6 -7.

No threshold is fitted to a seed: the unit is the tip radius, the limit below the folded tips' spacing.
"""

from __future__ import annotations

import math

import numpy as np

LONG4 = ("index", "middle", "ring", "little")


def active(tracker) -> bool:
    """Is the rule on (``fold_taken_r`` > 0, ``refined``, dark background)?"""
    return tracker.cfg.fold_taken_r > 0 and tracker._more_dark


def _across(tracker, k: str, uv: np.ndarray, palm: np.ndarray) -> float:
    """How far ``uv`` lies across the hand from finger ``k``'s open-hand axis line in this view (the
    set-up frame's tip and axis turned with the hand about the palm centre and moved with it: the
    column the calibrated finger folds down: :func:`handmimic.vision.fold_column.axis_line`), px."""
    from handmimic.vision.fold_column import axis_line

    p0, _, nrm = axis_line(tracker, k, palm)
    return abs(float((uv - p0) @ nrm))


def refused(tracker, name: str, uv: np.ndarray, r: float, palm: np.ndarray | None = None) -> bool:
    """Does ``uv`` (a fold end of finger ``name``) lie within ``fold_taken_r`` tip radii of another
    folded, tracked long finger's point in this view (with ``fold_taken_column`` and a palm centre:
    and no nearer its own finger's column than that finger's)?"""
    cfg = tracker.cfg
    lim = cfg.fold_taken_r * r
    uv = np.asarray(uv, float)
    for k in LONG4:
        if k == name or not tracker.folded.get(k) or tracker.finger_lost.get(k):
            continue
        kf = tracker.filters.get(k)
        if kf is None:
            continue
        p = kf.position
        if math.hypot(float(uv[0] - p[0]), float(uv[1] - p[1])) >= lim:
            continue
        if cfg.fold_taken_column and palm is not None and (
                _across(tracker, name, uv, palm) < _across(tracker, k, uv, palm)):
            continue  # on its own column: the holder is the intruder there
        return True
    return False
