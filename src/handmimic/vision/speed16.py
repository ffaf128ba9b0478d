"""Session 16's equal-output speed-ups, each behind a one-element list that the code reads
(``[True]``: on), as :mod:`handmimic.vision.speed14`'s and :mod:`handmimic.vision.speed15`'s. Tests
and ``benchmarks/bench_lockstep.py`` switch them off to compare the replaced path with the new one on
the same frames in one process.

* ``fast_wall`` (:data:`handmimic.vision.fastwall._ON`): ``grey_wall.hand_mask`` / ``flatten`` with
  their per-pixel steps compiled (:mod:`handmimic.vision.fastwall`; the same masks).
"""

from __future__ import annotations

from handmimic.vision import fastwall

SWITCHES: dict[str, list] = {
    "fast_wall": fastwall._ON,
}


def use(on: bool, names=None) -> None:
    """Switch the named speed-ups (default: all) on or off."""
    for n in (SWITCHES if names is None else names):
        SWITCHES[n][0] = bool(on)
