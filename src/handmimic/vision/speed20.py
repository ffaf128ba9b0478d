"""Session 20's equal-output speed-ups of the pipeline's ``ik`` stage (issue 6), each behind a
one-element list that the code reads (``[True]``: on), as :mod:`handmimic.vision.speed14`'s. Tests
and ``benchmarks/bench_lockstep.py`` switch them off to compare the replaced path with the new one
on the same frames in one process.

Where the ik stage's time went (thread CPU, the default pipeline on /tmp/pool TIMR, CH, TMR, OH
seed 0, 218 frames, load ~7): ``Pipeline._solve_stereo`` 1.9 ms a frame, of which
``fist_forearm.apply`` 1.0 (2.6 ms on each of the 93 frames where MapPalm holds the palm; 3.0 on
TIMR s0, 31 of 50 frames: the held fist, where ``bench speed``'s median falls), the bare
``HandSolver.solve`` 0.41, ``MapPalm.update`` 0.21, ``Pipeline._rays`` 0.19; and
``Pipeline._thumb_posteriors`` 0.94 (``thumb_hidden.refine_under``'s two posterior grids, 2.1-2.6 ms a
call, about half in ``_uncovered_cost``). The numba compilation of the solver's kernels is not in a
frame's time once cached (``fastik.warm``, ~0.06 ms a solver from the cache).

* ``forearm_lean`` (:data:`handmimic.hand.fist_forearm._LEAN`): ``fist_forearm.forearm_axis`` (PipelineConfig
  ``palm_forearm``, the held palm turned with the forearm) by ``_axis_lean``: the scan points kept
  per forearm geometry, ``inv(K)`` kept per intrinsics, the scans' samples, maps and edge crossings
  in two compiled loops around the same ``cv2.remap`` (a scan's "inside the image" from its two
  ends: its samples are monotonic in each coordinate), one ``undistort_points`` per view, the line
  fit's thin SVD (its direction bit-equal to the full one's) and a sorted median: the same axis bit
  for bit; 2.4-3.0 -> 1.4-1.6 ms a call (126 recorded calls replayed, load ~7).
* ``uncovered_tail`` (:data:`handmimic.hand.thumb_hidden._TAIL`): ``thumb_hidden._uncovered_cost``
  (the thumb's uncovered margin behind the folded fingers, eq. 6's cover term, in
  ``refine_under`` / thumb_fold / thumb_depth's posteriors) with its seven element-wise passes and
  two minima over the (samples x postures) buffer in one compiled loop of the same IEEE operations
  after the same NumPy product: the same costs bit for bit; 4.3-4.8 -> 1.8-2.0 ms on 54 x 3000.

Equality: every ``forearm_axis`` and ``_uncovered_cost`` call of the default pipeline (switches on)
replayed with the switch off on the same inputs (``benchmarks/eq_speed20.py``; /tmp/pool CH s0 s3
s12 s25 s31, TIMR s0 s5 s22 s37, TMR s0 s7 s23, OH s0 s4, IMR s2, TIR s4; /tmp/pool_wall CH s1, TIMR
s2, TMR s5; /tmp/pool_walloff CH s3, TIMR s5, TMR s6 (lens distortion)): 530 axes and 2460 cost
vectors (5.68 M postures) bit-equal. ``benchmarks/bench_lockstep.py forearm_lean,uncovered_tail 2``
on 15 of those sequences (1796 frames): 2-D points bit-equal, no structural difference, joints within
5.2e-5 deg on 312 of 898 compared frames, which is the harness's own asymmetry (``none``, identical
code on both sides, the same 15 sequences: joints within 7.7e-5 on 324 of 898 frames).
Time (the same lockstep, thread CPU ms a frame, off -> on, load 6-7): fist_forearm.apply 1.53 ->
0.95, Pipeline._thumb_posteriors 1.47 -> 1.35, Pipeline._solve_stereo 2.75 -> 2.20; the whole
pipeline B/A 0.981.
"""

from __future__ import annotations

from handmimic.hand import fist_forearm, thumb_hidden
from handmimic.vision import speedswitch

SWITCHES: dict[str, list] = {
    "forearm_lean": fist_forearm._LEAN,
    "uncovered_tail": thumb_hidden._TAIL,
}

DEFAULTS, use, restore = speedswitch.switches(SWITCHES)  # (the states as shipped; use(on, names); restore())
