"""Session 18's equal-output speed-up, behind a one-element list that the code reads (``[True]``: on), as
:mod:`handmimic.vision.speed14`'s. Tests and ``benchmarks/bench_lockstep.py`` switch it off to compare the
replaced path with the new one on the same frames in one process.

* ``clean_edge_compiled`` (:data:`handmimic.vision.fastedge._ON`): ``grey_wall_clean_edge``'s outline
  growth, gap opening and rim_edge unmixing compiled (:mod:`handmimic.vision.fastedge`), the wall model and
  raw sigma of ``fastwall.hand_mask_parts`` handed on to ``wall_rim.unmix_edge`` and ``grey_wall_unmix``;
  off: session 17's NumPy code for those steps inside fastwall's compiled mask. The same masks and
  flattened frames (tests/test_fastedge.py; 434 view frames of pool_wall / walloff x 10 key sets).
"""

from __future__ import annotations

from handmimic.vision import fastedge, speedswitch

SWITCHES: dict[str, list] = {
    "clean_edge_compiled": fastedge._ON,
}

DEFAULTS, use, restore = speedswitch.switches(SWITCHES)  # (the states as shipped; use(on, names); restore())
