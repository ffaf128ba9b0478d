"""The distance of two image points without the 2-vector's NumPy round trip (speed, session 19; the
same floats).

The tracker's per-frame bookkeeping (the candidate pool's duplicates, §3.2 step 6's association
guards, the thumb's tracks, the merge and order checks) measures ~100-200 distances of 2-D points a
frame as ``math.hypot(*(a - b))``: a NumPy subtraction of two (2,) arrays, then the unpacking of the
result into two NumPy scalars (~1.5 us, ~3 % of a frame in all). ``a - b`` of float arrays is the
element-wise IEEE subtraction, so ``math.hypot(a[0] - b[0], a[1] - b[1])`` is the same float (the
same two differences, the same promotion of float32 / float64 operands) at about a third of the cost.
Only for points of two coordinates (px); ``_ON`` (``speed19`` switch ``hypot_scalar``) takes the
replaced expression.
"""

from __future__ import annotations

import math

_ON = [True]  # dist / dist3 take the scalar differences (speed19 "hypot_scalar")


def dist(a, b) -> float:
    """``math.hypot(*(a - b))`` of two 2-D points (px; arrays, or one array and a sequence)."""
    if _ON[0]:
        return math.hypot(a[0] - b[0], a[1] - b[1])
    return math.hypot(*(a - b))


def dist3(a, b, c) -> float:
    """``math.hypot(*(a - b - c))`` of 2-D points (px): the distance of ``a`` from ``b + c`` as the
    thumb's tracks measure it (``(a - b) - c``, in that order)."""
    if _ON[0]:
        return math.hypot(a[0] - b[0] - c[0], a[1] - b[1] - c[1])
    return math.hypot(*(a - b - c))
