"""A still tip's stereo point from its 2-D points averaged over the frames it has been still
(``StereoConfig.still_frames``; beyond the paper's §3.3, which triangulates each frame on its own).

Why (session 23, robust helper): a stereo tip's depth error is the disparity error times
``z^2 / (f B)`` mm per px, 2-13 mm per px on the benchmark's rigs (z 410-650 mm, B 51-143 mm,
f 554 px). On a noisy frame (render noise sigma 8) each view's tracker point moves by ~0.5-1.5 px
from frame to frame about the true tip, independently in the two views, so a still open finger's
triangulated tip jumps by 1-30 mm between frames (OH s8 of the walloff pool, the index: 0.4 - 29 mm
over 77 frames, mostly along the sight line; the verdict reads one frame, the last). Averaging the
N frames' 2-D points of a tip that has not moved divides that noise by ~sqrt(N) at no lag.

The rule, per point (fingertips, wrist, little; only reliable stereo points): the frames in a row
with a reliable point are kept (at most ``still_frames``; any frame without one clears them). The
longest run of the newest frames whose points all lie within ``still_r_px`` of the run's mean, in
BOTH views, of at least ``still_min_frames`` frames, is the still run; the point's ``xyz`` becomes the
triangulation (:meth:`Rig.triangulate`, distortion included) of the run's mean left and mean right
points. The reported 2-D points are left as they are (only ``xyz`` changes). A tip in motion fails the
spread test (its run is shorter than ``still_min_frames``) and keeps its own frame's triangulation;
within a still run the mean lags a slow motion by at most ``still_r_px`` in each view, and the two
views' lags are nearly equal (the same motion), so the disparity (depth) error it adds is small.

Measured (session 23, **off**): ``stereo: {still_frames: 16, still_r_px: 3.0}`` on the walloff pool
(``bench movements --seed 3 --sequences 7 --noise 8 --vary-look --distortion --principal-offset
--background wall --keep /tmp/pool_walloff``, 55 of the 119 run: OH T I M R TI TM TR): 34 -> 27 of 55,
+2 (T s8, TR s7) -9 (I s5, OH s5, R s8, T s3, TI s5 s6, TM s6 s9, TR s5), although the sequences'
median tip error fell (median of the per-sequence medians 4.71 -> 3.80 mm). Why it loses: the still
frames' disparity error is half bias, half jitter (34 still tips of walloff OH s3-s9, T s5, M s5 over
their final hold: |bias| median 0.44 px, jitter (std) 0.57 px; the noise-free wall: 0.16 / 0.00 px),
and at 10-13 mm of depth per px (seeds 5, 8) a 1 px bias alone fails the 15 mm criterion: averaging
turns the jitter's lucky last frames into the bias's steady miss as often as the reverse, and the
averaged points also change the IK's and the thumb mechanisms' later decisions (TM s6's thumb 38 mm,
joint-only losses TI s5 s6, TM s9). The jitter is not what decides these verdicts; the bias is
(nearly always toward the cameras: + disparity in 21 of 23 still tips of the noise-only wall render,
28 of 34 on walloff). Acts on every still tip of every pool (not confined), so the dark and wall pools
were not run.
"""
from __future__ import annotations

from collections import deque

import numpy as np


class StillStereo:
    """The per-point history and the averaging (one per pipeline; see the module doc).

    frames : the most frames averaged (``StereoConfig.still_frames``, >= 2).
    r_px : every point of a still run lies within this of the run's mean in each view, px.
    min_frames : the shortest still run that is averaged (>= 2).
    """

    def __init__(self, frames: int, r_px: float, min_frames: int):
        self.frames, self.r_px, self.min_frames = int(frames), float(r_px), int(min_frames)
        self._hist: dict[str, deque] = {}
        self.last_n: dict[str, int] = {}  # point -> the run averaged this frame (diagnostics)

    def clear(self) -> None:
        self._hist.clear()
        self.last_n = {}

    def run_length(self, pts: np.ndarray) -> int:
        """The longest still run at the end of ``pts`` ((N, 4): left u v, right u v, oldest first)."""
        best = 0
        r2 = self.r_px * self.r_px
        for k in range(self.min_frames, len(pts) + 1):
            w = pts[-k:]
            d = w - w.mean(axis=0)
            if max(float(np.max(d[:, 0] ** 2 + d[:, 1] ** 2)), float(np.max(d[:, 2] ** 2 + d[:, 3] ** 2))) <= r2:
                best = k
        return best

    def apply(self, rig, points: dict, xyz: dict) -> dict:
        """Update with this frame's reliable stereo points and average the still ones, in place.

        points : name -> {"left": [u, v] | None, "right": [u, v] | None, "xyz": [...] | None, ...}
            (the pipeline's record points); a point is taken when it is in ``xyz`` with both views.
        xyz : name -> (3,) mm, the reliable stereo points (the IK's input).
        Returns name -> the run length averaged (only points that changed)."""
        out = {}
        for p in list(self._hist):
            if p not in xyz:
                del self._hist[p]
        for p, X in xyz.items():
            rec = points.get(p) or {}
            if rec.get("left") is None or rec.get("right") is None:
                self._hist.pop(p, None)
                continue
            h = self._hist.setdefault(p, deque(maxlen=self.frames))
            h.append((*rec["left"], *rec["right"]))
            if len(h) < self.min_frames:
                continue
            pts = np.asarray(h, float)
            n = self.run_length(pts)
            if n < self.min_frames:
                continue
            m = pts[-n:].mean(axis=0)
            Y = rig.triangulate(m[None, :2], m[None, 2:])[0]
            if not np.all(np.isfinite(Y)) or Y[2] <= 0:
                continue
            xyz[p] = np.asarray(Y, float)
            rec["xyz"] = [float(v) for v in Y]
            rec["still_n"] = n
            out[p] = n
        self.last_n = out
        return out
