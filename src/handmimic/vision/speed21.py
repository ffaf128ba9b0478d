"""Session 21's equal-output speed-ups of the stereo pipeline (issue 6), each behind a one-element
list that the code reads (``[True]``: on), as :mod:`handmimic.vision.speed14`'s. ``fold_search`` and
``rays_cache`` are on; the three memories (``caps_memo``, ``crop_memo``, ``rim_memo``) are OFF: they
answer only a search of bit-identical pixels, which a noise-free render's held hand gives and a
camera's sensor noise never does (0 reuses on /tmp/pool_walloff, noise 8), where they are pure cost
(lockstep on /tmp/pool_walloff CH s3, TIMR s5, TMR s6, TIM s5, OH s7, 600 frames: B/A 1.0195,
extract_crop 7.79 -> 8.32 ms a frame); on the noise-free pools they gain ~1 % more than the first
two (B/A 0.9531 / 0.9557 with all five against ~0.985 with the first two). Tests and
``benchmarks/bench_lockstep.py`` switch them off to compare the replaced path with the new one on
the same frames in one process; ``benchmarks/eq_speed21.py`` replays every call of the default
pipeline with the switch off on the same inputs.

Where the time went (``benchmarks/bench_steps.py``, thread CPU ms a frame, /tmp/pool TIMR s0 CH s1
TMR s2 OH s2 TIM s3 TIR s5, 362 frames, main aacd20f, load ~2): the process 16.4, the two trackers'
``update`` 5.5 + 5.2, ``thumb_refind_stereo.apply`` 2.4 (``thumb.cap_tips`` over the trigger's whole
window), ``StereoMatcher.match`` 0.87, ``Pipeline._solve_stereo`` 1.14 (of it ``HandSolver.solve``
0.43, of that ``_solve_fold_stereo`` 0.26), ``_thumb_posteriors`` 0.74, ``Pipeline._rays`` 0.17,
``thumb_hidden._prior_cost`` 0.08.

* ``fold_search`` (:data:`handmimic.hand.ik._FOLD_JIT`): ``HandSolver._solve_fold_stereo``'s search
  along each ray (``ik._depth_search`` of a Python closure around ``fastik.long_solve``, ~100 points a
  call) as one compiled call, :func:`handmimic.hand.fastfold.search`: the same IEEE operations in the
  same order, CPython's own ``math.hypot`` (:func:`handmimic.hand.fastfold.py_hypot`) and ``x ** 2``
  as C ``pow``. Python's loop where numba or fastik is off, for ``fold_prior_sum_share`` /
  ``fold_prior_depth_share``, and for a point with subnormal coordinates.
* ``rays_cache`` (:data:`handmimic.pipeline._RAYS_CACHE`): ``Pipeline._rays`` (the IK's camera rays of
  the 2-D-only tips) with each view's ``inv(K[:2, :2]).T``, ``R.T`` and camera centre kept per rig
  (``Rig.normalized_points`` / ``pose`` / ``camera_center`` rebuilt them for every tip); the same
  arithmetic (``cv2.undistortPoints`` where the view has distortion).
* ``caps_memo`` (:data:`handmimic.vision.thumb._MEMO`): ``thumb.cap_tips`` (the half-ring cap search of
  ``thumb.follow`` and of the thumb re-find's trigger, 2.4 ms a call on average, 432 calls on the 362
  frames above) on the dark background not run again for a window whose pixels, extractor, background,
  hand contrast, clip, k and score limit are those of one of the tracker's last 4 searches: the same
  candidates (copies). Oracle before building it (the same 362 frames, the last two searches per
  tracker and caller): 19 of 145 trigger searches and 42 of 281 follow searches repeat one exactly
  (a held hand on a still image).
* ``crop_memo`` (:data:`handmimic.vision.extract._CROP_MEMO`): ``Extractor.extract_crop`` (the §3.2
  template search of each finger's window, ~21 calls a frame, 7 ms of the frame's 26) not run again
  for a crop of the same origin, ``invert`` flag and pixels as one of the extractor's last 8 searches
  (its config, radius and polarity the same): the same candidates (copies; their blurred window,
  only read, shared). Oracle (/tmp/pool TIMR s0 CH s1 TMR s2, the last 8 searches per extractor):
  422 of 4777 searches repeat one exactly, 9.4 % of the searches' time.
* ``rim_memo`` (:data:`handmimic.vision.extract._RIM_MEMO`): ``Extractor.rim_tips`` (the half-ring
  search: the tracker's own ``thumb_rim`` step on the thumb's Kalman window, and cap_tips' searches
  that caps_memo did not answer) not run again for a crop, mask, origin and arguments of one of the
  extractor's last 4 searches (radius, polarity, min_contrast the same). Oracle (caps_memo on,
  /tmp/pool TIMR s0 CH s1 TMR s2 TIM s3, the last 4 per extractor): 96 of 526 searches repeat one,
  126 of 1280 ms.

The three memories remember a window's bytes at its first search and its candidates at its second: the
first version copied every search's candidates and compared with ``np.array_equal`` (8.6 us a
candidate copy, 23 us a compare, load ~4), which cost what the reuse saved (lockstep extract_crop
10.50 -> 10.44 ms a frame); bytes (``tobytes``, ~4 us) and the second-time copy: 9.39 -> 9.03.

Equality: ``benchmarks/eq_speed21.py`` (every call of the default pipeline, switches on, replayed
with its switch off on the same inputs) on /tmp/pool CH s0 s3 s25, TIMR s0 s5 s37, TMR s0 s23, OH s0
s4, IMR s2, TIR s4, TIM s3, TI s1, TM s3, /tmp/pool_wall CH s1, TIMR s2, TMR s5, /tmp/pool_walloff CH
s3, TIMR s5, TMR s6 (lens distortion), 1291 frames: 30356 template searches (2302 reused), 1584 cap
searches (171 reused), 591 two-view fold solves (1182 ray searches, all compiled), 1777 ray sets
(5584 rays): 0 differ (bit for bit); with rim_memo too, /tmp/pool CH s0 s3, TIMR s0 s37, TMR s0, OH s0,
TIR s4, TIM s3, TI s1, TM s3, /tmp/pool_wall CH s1, TIMR s2, /tmp/pool_walloff TIMR s5, TMR s6 (838
frames): 2827 half-ring searches (250 reused), 19906 template searches (1543), 1114 cap searches
(119), 380 fold solves, 1151 ray sets: 0 differ. ``benchmarks/bench_lockstep.py fold_search,rays_cache,caps_memo,
crop_memo 2`` on /tmp/pool CH s1 s4, TIMR s0 s3, TMR s2 s7, OH s2, TIM s3, TIR s5, IM s1, TM s5 and
/tmp/pool_wall TIMR s0, CH s0 (1518 frames): 2-D points bit-equal, no structural difference, joints
within 6.5e-6 deg, which is the harness's own asymmetry (``none`` on the same 13: joints within 3.0e-5
on 352 frames, B/A 1.0017). Time: see the session's RESULTS (the lockstep's B/A ~0.96).
"""

from __future__ import annotations

from handmimic import pipeline
from handmimic.hand import ik
from handmimic.vision import extract, speedswitch, thumb

SWITCHES: dict[str, list] = {
    "fold_search": ik._FOLD_JIT,
    "rays_cache": pipeline._RAYS_CACHE,
    "caps_memo": thumb._MEMO,
    "crop_memo": extract._CROP_MEMO,
    "rim_memo": extract._RIM_MEMO,
}

DEFAULTS, use, restore = speedswitch.switches(SWITCHES)  # (the states as shipped; use(on, names); restore())
