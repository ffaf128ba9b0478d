"""Per-view vision: preprocessing, templates, fingertip extraction, Kalman tracking, stereo matching (paper §3).

The one-view tracker of §3.1-3.2:

* :class:`~handmimic.vision.tracker.FingertipTracker` (``update(image) -> ViewResult``,
  ``predicted_windows()``, ``reset()``) configured by
  :class:`~handmimic.vision.config.TrackerConfig` (``method="paper"|"refined"``);
* :func:`~handmimic.vision.draw.annotate` draws a result on a frame;
* :func:`~handmimic.vision.mono.track_frames` runs a tracker over frames into track.jsonl.

Behind them: :mod:`.kalman` (eq. 1-5), :mod:`.templates` and :mod:`.extract` (the
correlation, peaks, groups and candidates), :mod:`.associate` (gated assignment),
:mod:`.segment` (dark panel or wall), :mod:`.handinit` (the open hand),
:mod:`.constructed` (hand-like test images).
"""
