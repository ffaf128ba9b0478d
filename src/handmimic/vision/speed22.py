"""Session 22's equal-output speed-ups of the stereo pipeline (issues 3 and 6), each behind a
one-element list that the code reads (``[True]``: on), as :mod:`handmimic.vision.speed14`'s. Tests and
``benchmarks/bench_lockstep.py`` switch them off to compare the replaced path with the new one on the
same frames in one process; ``benchmarks/eq_speed22.py`` replays every call of the default pipeline
with the switch off on the same inputs.

Where the time went (``benchmarks/bench_stages.py --floor``, /tmp/pool TIMR s0 CH s1 TMR s2 OH s2, 245
frames, main 58afb23, load ~2, thread CPU ms a frame): the process 18.85, the two trackers' ``update``
12.90, ``Extractor.extract_crop`` 5.85 (22.6 calls), ``Extractor.rim_tips`` 3.82 (1.7 calls; its 8
half-ring ``cv2.matchTemplate`` calls ~1.4 ms a call), ``tracker._dark_tips`` 3.80 (12.2 calls: the
folded fingers' tiles), ``thumb_refind_stereo.apply`` 2.59; native code 8.6 of it, Python and NumPy
10.3. A recorded replay of the 5527 ``extract_crop`` calls of those frames (/tmp/speed22/replay.py): 218-
239 us a call, of which the correlations' ``match_stack`` 132 (cv2's DFT path 74, IPP matchTemplate 28),
``cv2.GaussianBlur`` 27, ``cv2.resize`` 27, ``fastgroup.groups`` 24, the rest Python.

* ``area_resize`` (:data:`handmimic.vision.fastarea._ON`): ``Extractor.extract_crop``'s shrink of each
  window (``cv2.resize`` INTER_AREA at s = min(6 / r, 32 / side), a non-integer factor: OpenCV's
  general area path, 27-60 us a call, mostly set-up) as one compiled loop with OpenCV's own weight
  tables and float32 order (:mod:`handmimic.vision.fastarea`): the same uint8 pixels.
* ``greedy_planes`` (:data:`handmimic.vision.fastmatch._GREEDY_PLANES`): ``fastmatch._greedy`` (the
  half-ring peaks of ``rim_tips`` / ``thumb.cap_tips``, ~0.3 ms a frame) builds its orientations'
  maximum map one plane at a time in memory order: each pixel meets the planes in the same order with
  the same comparison, so the same map and peaks; and a row the suppression square crosses scanned
  again only where its maximum lies in the square's columns (or is <= -1).
* ``normed_select`` (:data:`handmimic.vision.fastmatch._SELECT`): ``fastmatch.match_stack``'s
  TM_CCOEFF_NORMED normalisation (``_normed``: every extract_crop and half-ring search) with its
  three-way choice as selects under numba's NumPy error model (no zero test before the division, which
  kept the loop from vectorising): the same float32 values.

Equality: ``benchmarks/eq_speed22.py`` (every call of the default pipeline replayed with the switch off /
by cv2) on /tmp/pool CH s0 s3 s25, TIMR s0 s5 s37, TMR s0 s7, OH s0 s4, TIM s3, TIR s4, TI s1, TM s3, IMR
s2, /tmp/pool_wall CH s1, TIMR s2, TMR s5, /tmp/pool_walloff CH s3, TIMR s5, TMR s6 (lens distortion),
1291 frames: 30024 window shrinks (29265 by the compiled loop, the rest integer factors or unshrunk: cv2),
33013 correlation stacks, 1597 half-ring peak searches: 0 differ (bit for bit). A replay of 5527
recorded extract_crop and 419 rim_tips calls: 0 differ.

Time, ``benchmarks/bench_lockstep.py SWITCHES 2 SEQS`` (thread CPU ms a frame, A off -> B on; load 6-8,
the harness's own ``none`` run on the six: B/A 0.9879 and 1.0067):

============================================  =======  ===================================================
switches, sequences                           B/A      rows (A -> B)
============================================  =======  ===================================================
all three, /tmp/pool CH s1 TIMR s0 TMR s2     0.9759   process 20.71 -> 20.21, extract_crop 6.08 -> 5.86,
OH s2 TIM s3 TIR s5 (724 frames)                       rim_tips 3.93 -> 3.68, match_stack 5.64 -> 5.48
all three, those + CH s4 TIMR s3 TMR s7 IM    0.9792   process 29.04 -> 28.43, extract_crop 7.13 -> 6.87,
s1 TM s5, pool_wall TIMR s0 CH s0,                     rim_tips 4.65 -> 4.38
pool_walloff TMR s6 CH s3 (1768 frames)
area_resize alone, the six                    0.9893   extract_crop 6.04 -> 5.82
greedy_planes, normed_select, the six         0.9878   rim_tips 3.98 -> 3.77, match_stack 5.79 -> 5.69
none (the harness), the fifteen               0.9961   process 25.05 -> 24.95
============================================  =======  ===================================================

2-D points bit-equal in every run, joints within 6.8e-5 deg (the harness's own: 4.7e-5). About 2 % of a
frame (0.4-0.6 ms): the brief's >= 300 fps stays ~15x away; what is left is IPP's correlations (18 % of a
frame, untouchable for equal output), cv2's DFT path, the blur, and Python spread over ~100 functions.

Checked and not built (levers of the brief, their measurements):

* The five fingers' windows (and a folded finger's tiles) pre-processed once on their union: the
  correlations are not local. cv2.matchTemplate (TM_CCORR, IPP, OpenCV 5.1) of a sub-window is not the
  slice of the whole window's response: 200 of 200 random image / template / sub-window triples differ
  (up to 5e-3 on a ~1e4 response; /tmp/speed22/ipp_local.py), and cv2's own DFT path depends on the
  image size by construction. The tiles' ``fill_outside`` level is each tile's own 90th percentile, and
  no plain window was searched again inverted on the same pixels (0 of 5527 recorded calls).
* One call per template size: the TM_CCOEFF_NORMED normalisation is already once per window for all
  templates (``fastmatch.match_stack`` since session 14, ``_normed``), and the DFT path shares the
  window's spectrum; IPP's per-template call cannot be batched with the same bits.
* ``cap_tips`` in the re-find trigger reusing the tracker's half-ring responses: its black-hat is of
  the trigger's own window (the fill level is that window's 90th percentile, the blur's and the
  black-hat's borders are its edges), and the correlation is not local (above), so no response image
  of another window gives its bits.
"""

from __future__ import annotations

from handmimic.vision import fastarea, fastmatch, speedswitch

SWITCHES: dict[str, list] = {
    "area_resize": fastarea._ON,
    "greedy_planes": fastmatch._GREEDY_PLANES,
    "normed_select": fastmatch._SELECT,
}

DEFAULTS, use, restore = speedswitch.switches(SWITCHES)  # (the states as shipped; use(on, names); restore())
