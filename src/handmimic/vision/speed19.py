"""Session 19's equal-output speed-ups of the dark path, each behind a one-element list that the code
reads (``[True]``: on), as :mod:`handmimic.vision.speed14`'s. Tests and ``benchmarks/bench_lockstep.py``
switch them off to compare the replaced path with the new one on the same frames in one process.

* ``mask_bool`` (:data:`handmimic.vision.fastmask._ON`): the dark background's boolean hand mask
  (``hand_mask(...) > 0``, §3.1) as one uint8 comparison of the window, and ``_track_points``' window
  fill (``count_nonzero(crop > t)``) compared in uint8 (:mod:`handmimic.vision.fastmask`): the same
  masks and counts (OpenCV's 8-bit threshold compares with ``floor(thresh)``).
* ``group_lists`` (:data:`handmimic.vision.fastgroup._LISTS`): ``fastgroup.groups``' tail (the kept
  groups' Peaks, §3.2 step 3) from Python lists of the compiled call's arrays instead of NumPy scalar
  indexing per item: the same floats and ints.
* ``uncovered_inplace`` (:data:`handmimic.hand.thumb_hidden._INPLACE`): ``thumb_hidden._uncovered_fast``'s
  element-wise tail (the occluders' distances to the sight lines, eq. 6's cover term) in one buffer:
  the same operations on the same values.
* ``bank_shared`` (:data:`handmimic.vision.extract._SHARED`): the §3.2 template banks and the thumb's
  half-ring bank built once per process and shared by every Extractor (a tracker's (re)initialisation
  made new extractors that rebuilt them): the same templates (pure functions of their arguments, never
  written to).
* ``hypot_scalar`` (:data:`handmimic.vision.fastdist._ON`): the tracker's, the thumb's and the thumb
  re-find's distances of 2-D points (``math.hypot(*(a - b))``, 15 hot sites) from the two scalar
  differences (:mod:`handmimic.vision.fastdist`): the same floats.
"""

from __future__ import annotations

from handmimic.hand import thumb_hidden
from handmimic.vision import extract, fastdist, fastgroup, fastmask, speedswitch

SWITCHES: dict[str, list] = {
    "mask_bool": fastmask._ON,
    "group_lists": fastgroup._LISTS,
    "uncovered_inplace": thumb_hidden._INPLACE,
    "bank_shared": extract._SHARED,
    "hypot_scalar": fastdist._ON,
}

DEFAULTS, use, restore = speedswitch.switches(SWITCHES)  # (the states as shipped; use(on, names); restore())
