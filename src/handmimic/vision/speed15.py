"""Session 15's equal-output speed-ups, each behind a one-element list that the code reads
(``[True]``: on), as :mod:`handmimic.vision.speed14`'s. Tests and ``benchmarks/bench_lockstep.py``
switch them off to compare the replaced path with the new one on the same frames in one process.

* ``fused_refine`` (:data:`handmimic.vision.fastrefine._ON`): ``Extractor.refine`` in one compiled
  call (:func:`handmimic.vision.fastrefine.refine_fused`).
* ``fused_candidate`` (:data:`handmimic.vision.fastrefine._CAND`): ``Extractor._candidate`` after its
  sums (centroid, direction, outer edge, point) in one compiled call
  (:func:`handmimic.vision.fastrefine.candidate_tail`).
"""

from __future__ import annotations

from handmimic.vision import fastrefine, speedswitch

SWITCHES: dict[str, list] = {
    "fused_refine": fastrefine._ON,
    "fused_candidate": fastrefine._CAND,
}

DEFAULTS, use, restore = speedswitch.switches(SWITCHES)  # (the states as shipped; use(on, names); restore())
