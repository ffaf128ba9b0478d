"""Session 16's equal-output speed-ups, each behind a one-element list that the code reads
(``[True]``: on), as :mod:`handmimic.vision.speed14`'s and :mod:`handmimic.vision.speed15`'s. Tests
and ``benchmarks/bench_lockstep.py`` switch them off to compare the replaced path with the new one on
the same frames in one process.

* ``fast_wall`` (:data:`handmimic.vision.fastwall._ON`): ``grey_wall.hand_mask`` / ``flatten`` with
  their per-pixel steps compiled (:mod:`handmimic.vision.fastwall`; the same masks).
* ``fused_groups`` (:data:`handmimic.vision.fastgroup._ON`): ``extract_crop``'s peak positions, grouping
  and group filter in one compiled call (:mod:`handmimic.vision.fastgroup`; the same groups).
"""

from __future__ import annotations

from handmimic.vision import fastgroup, fastwall, speedswitch

SWITCHES: dict[str, list] = {
    "fast_wall": fastwall._ON,
    "fused_groups": fastgroup._ON,
}

DEFAULTS, use, restore = speedswitch.switches(SWITCHES)  # (the states as shipped; use(on, names); restore())
