"""Session 17's equal-output speed-ups, each behind a one-element list that the code reads
(``[True]``: on), as :mod:`handmimic.vision.speed14`'s. Tests and ``benchmarks/bench_lockstep.py``
switch them off to compare the replaced path with the new one on the same frames in one process.

* ``precheck_skip`` (:data:`handmimic.vision.thumb_refind._PRESKIP`): ``thumb_refind.trigger_caps``
  without its crop precheck on the frame after that view's precheck could not decide (or its trigger
  fired); the same answers (:func:`handmimic.vision.thumb_refind._full_again`).
"""

from __future__ import annotations

from handmimic.vision import speedswitch, thumb_refind

SWITCHES: dict[str, list] = {
    "precheck_skip": thumb_refind._PRESKIP,
}

DEFAULTS, use, restore = speedswitch.switches(SWITCHES)  # (the states as shipped; use(on, names); restore())
