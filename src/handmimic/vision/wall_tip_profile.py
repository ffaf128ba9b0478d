"""A noisy grey wall's fingertips placed from the raw frame's averaged profiles (``PipelineConfig.grey_wall_tip_profile``).

Paper sections 3.1-3.2 (the fingertip's sub-pixel point). On a grey wall the tracker works on
:mod:`~handmimic.vision.grey_wall`'s flattened frame: the wall set to 0, the hand's grey kept inside a
mask. ``Extractor.refine`` then centres the tip across the finger between the two side edges (the
steepest falls of one blurred line across it) and places it one half-width behind the outer edge.
Without noise the mask's outline follows the antialiased silhouette (session 17's clean edge), and the
tips are good. Under noise (renderer ``--noise 8``) the mask's outline is decided pixel by pixel: on
the lit side a finger's shading crosses the wall's grey one pixel inside its dark silhouette rim
(a profile 185 170 159 142 116 | 140 140 on the 140 wall, OH s3's middle tip), and the blur's halo
stays beside a dark rim.

Measured (session 24, ``/tmp/robust24/proto2.py``; OH T M IM seeds 3-5, the index, middle and ring
truth tips, every 7th frame, both views, ~600 view tips; the same renders with and without noise):

* refine's centre on the flattened frame lies -0.16 px across the finger on the clean frames and
  +0.61 px under noise 8 (sd 0.45 -> 0.84). Its width is 16.6 px on the clean frames and 18.0 px under
  noise. Left minus right u error (the disparity error) is +0.33 +- 0.38 px clean and +0.44 +- 0.92 px
  under noise. The seeds' means under noise run from -0.4 to +1.1 px, against +0.2 to +0.4 clean.
* the pipeline itself (``/tmp/robust24/stage.py``, the trackers' 2-D points against truth, the same
  12 sequences): the disparity error's sd is 0.2-0.4 px on the clean wall and 1.1-1.8 px under noise.
  Its means are +0.1..+0.7 clean and +0.0..+0.7 noisy. The damage is mostly the per-frame jitter,
  which is twice as large at the tracker's own points as at the truth's.

Here the tip is measured on the raw frame's departure from the wall model (``frame - wall_model``),
averaged over many parallel lines so that the noise averages out, and read at a threshold relative to
the profile's own peak (``frac`` of it), the same rule with noise and without:

* across: ``LINES`` lines across the finger (along ``n``, the direction turned 90 deg), spaced evenly
  from ``BACK[0]`` to ``BACK[1]`` radii behind the tip's point (the distal phalanx's straight part).
  On their mean profile, each side's edge is the OUTERMOST place, within ``SIDE_R`` radii, where
  ``|departure|`` still reaches ``frac`` of the half profile's peak. The outermost place steps over
  the lit side's band at the wall's level to the dark silhouette rim beyond it. The crossing is
  linearly interpolated. The new centre is the mid-point of the two edges.
* along: ``END_LINES`` lines along the direction through the new centre, spread over ``END_SPREAD``
  radii across. The outer edge is read the same way, at ``END_FRAC`` of the peak (a higher level than
  across, because fewer lines are averaged there). The tip is placed ``END_K`` (0.45) of the measured
  width behind it, clamped to refine's [0.6, 1.4] radii: at the truth tips below the outer edge lies
  8.30 px from the tip's point and the width read at 0.15 is 18.46 px (refine's 0.5 of the flattened
  frame's narrower width put this estimate's point 1 px behind the truth on OH s3).

At the truth tips (the same ~600 view tips), with ``frac`` 0.15 across and 0.25 along: the centre
lies +0.17 px across clean and +0.20 under noise (sd 0.33 / 0.37). The disparity error is
-0.11 +- 0.46 px clean and -0.13 +- 0.51 under noise, and each seed's mean is the same with and
without noise within 0.1 px. The outer edge is 8.31 / 8.30 px from the truth tip (at 0.15 along it
is 8.56 / 9.31: 5 lines were too few there). So the estimate is unbiased under noise; its own offset,
which is the same in both conditions, is that of the clean frame.

In the pipeline (``/tmp/robust24/stage.py`` and ``an2.py``, the 12 sequences above, the 2-D points the
stereo matcher gets, against truth; main / ``grey_wall_tip_profile: 0.15`` / the noise-free wall):

* index, middle, ring: the left view's median 2-D error 1.42-1.71 -> 0.48-0.63 px (noise-free 0.37-0.46);
  the disparity error's median +0.39 / +0.53 / +0.75 -> -0.39 / 0.00 / 0.00 px, its robust sd
  0.98 / 0.95 / 0.73 -> 0.81 / 0.67 / 0.63 (noise-free 0.19-0.39).
* over each sequence's final still frames (``still.py``, 48 tips): the disparity bias's median
  0.70 -> 0.41 px (noise-free 0.31), its jitter 0.76 -> 0.63 px (noise-free 0.01: the same frame).
* the thumb is not helped (disparity median -0.61 -> -1.05 px with it measured, robust sd 2.2-2.5):
  its tip is wider and turned; ``thumb`` is a separate switch.
* issue 3's 2-D error on the open movements (OH, T; both views, all four tips): median 1.41 -> 0.74 px,
  p95 3.10 -> 2.87 px (noise-free 0.49 / 1.65); index, middle and ring alone 1.25 -> 0.56, p95 2.73 ->
  1.75 (noise-free 0.43 / 0.80).

Verdicts (session 24, OFF: the 2-D error falls on every pool, the last frame's verdicts churn;
``handmimic bench movements --workers 1 ... --config``, against main c5ad504's /tmp/s24/base):

* the noise pool (``--seed 3 --sequences 3 --movement OH T M IM TIM TMR --noise 8 --background wall
  --keep /tmp/robust_pool_noise``, 18): 8 -> 10 (+3 -1: OH s3, TIM s5, TMR s3; lost M s5); with the thumb
  12 (+5 -1: also IM s3, M s3); per sequence median px 1.80 -> 0.84 / 0.80, median mm 7.72 -> 6.33 / 6.20.
* walloff (``--seed 3 --sequences 7 --noise 8 --vary-look --distortion --principal-offset --background
  wall --keep /tmp/pool_walloff``, 119), with the thumb: 58 -> 59 (+9 -8: won IM s5 s7, IMR s7, M s3, MR s6,
  OH s8, T s8 s9, TM s3; lost I s5 s8, OH s5, TI s5 s6, TIMR s6, TMR s3, TR s5); the sequences' median px
  1.90 -> 1.50, median mm 5.39 -> 5.15 (better in 67 of 119; worse on seed 8, the dim side-lit hand, +0.77
  mm, where a level of 0.15 of a low peak lies within the averaged noise: ``level`` 6 there, 10 sequences
  of seeds 8-9, 6 -> 8 passes as without it, median mm summed 54.0 -> 48.6 against main's 51.5).
* walloff_ho (``--seed 0 --sequences 3 ... --keep /tmp/pool_walloff_ho``, 51), with the thumb: 28 -> 26
  (+3 -5: won I s1, MR s1, TMR s0; lost IMR s1, OH s1, R s1, TIMR s0, TR s1; two are the thumb 18-20 mm
  off); median px 2.49 -> 1.83, median mm 5.83 -> 4.98 (better in 44 of 51).
* the verdict reads the LAST frame: each tip within 15 mm, i.e. ~1.1 px of disparity at seed 5's 13.4 mm
  a px. The estimate's jitter (~0.5 px a frame) and its seed-to-seed offset (-0.5..+0.2 px at the truth
  tips) decide those at the threshold either way. ``still`` 12 (seeds 8-9, 10 sequences): the same
  8 passes, median mm summed 52.4. ``along`` False (the centre across only): 5 of those 10, 56.2 mm.

A tip is left as the tracker gave it where any check fails:

* it was not measured this frame, or it is folded in that view, or it has no direction;
* an edge lies beyond ``SIDE_R`` radii, or the width is outside ``WIDTH_R`` radii;
* the profile does not come back to the wall's level within ``WALL_R`` radii beyond an edge, which
  means a neighbouring finger or the palm is there;
* the new point moves more than ``MAX_MOVE_R`` radii.

The points changed are the reported ones only. The trackers' filters keep their own state, and the
stereo matcher and the IK get the new points. It acts only on the views :mod:`.grey_wall` flattens
(a grey, non-dark first frame) whose first frame is noisy (:func:`handmimic.vision.stereo.frame_noise`
of the raw frame above ``NOISY``: 0.0 on the noise-free renders, ~8 at ``--noise 8``). So the dark
pools and the noise-free wall pools are untouched by construction, and :data:`CALLS` counts the view
frames it measured.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

LINES = 15  # profiles across the finger that are averaged
BACK = (0.3, 1.5)  # radii behind the tip's point: where those profiles lie (the distal phalanx)
SIDE_R = 1.8  # radii: the farthest a side edge may lie from the centre
STEP = 0.25  # px: the profiles' sample step
END_LINES = 7  # profiles along the finger that are averaged for its outer edge
END_SPREAD = 0.3  # radii either side of the centre line: where those lie
END_FRAC = 0.25  # the outer edge's level, of its profile's peak
END_R = (-0.5, 2.5)  # radii from the new centre along the direction: the outer profile's extent
END_K = 0.45  # the tip's point lies this fraction of the measured width behind the outer edge
WIDTH_R = (1.0, 3.2)  # radii: the measured width's allowed range
WALL_R = 0.8  # radii beyond each edge in which the profile must be back at the wall's level
MAX_MOVE_R = 0.5  # radii: the most the point may move
STILL_R = 1.0  # px: (still) a new estimate this near its run's mean continues the run
STILL_MIN = 3  # (still) estimates in a run before their mean is reported
NOISY = 1.0  # grey levels: a view's first frame with frame_noise above this is noisy

TIPS = ("index", "middle", "ring")  # the tips it measures; the thumb only with ``thumb`` (see the module)
CALLS = [0]  # view frames measured (scans: 0 on the noise-free and dark pools)


def _sample(img: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Bilinear samples of float32 ``img`` at ``pts`` (..., 2) (u, v) px; the wall's grey off the frame."""
    mx = np.ascontiguousarray(pts[..., 0], np.float32)
    my = np.ascontiguousarray(pts[..., 1], np.float32)
    return cv2.remap(img, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


def _outer_crossing(a: np.ndarray, t: np.ndarray, i0: int, frac: float,
                    level: float = 0.0) -> tuple[float, int] | None:
    """Where ``a`` (|departure|, sampled at increasing ``t``) last reaches ``frac`` of its peak over
    ``a[i0:]`` (or ``level`` grey levels where that is higher), the crossing between that sample and the
    next interpolated (px), and that sample's index; None when it reaches it at the last sample (no
    edge in range) or the peak does not reach the level."""
    seg = a[i0:]
    pk = float(seg.max()) if seg.size else 0.0
    thr = max(frac * pk, level)
    if pk <= 0.0 or pk < thr:
        return None
    j = i0 + int(np.flatnonzero(seg >= thr)[-1])
    if j + 1 >= a.shape[0]:
        return None
    f = (float(a[j]) - thr) / max(float(a[j]) - float(a[j + 1]), 1e-6)
    return float(t[j] + f * (t[1] - t[0])), j


def tip_point(dep: np.ndarray, p, d, r: float, frac: float = 0.15, sigma: float = 0.0, level: float = 0.0,
              along: bool = True):
    """The tip's point from the departure image ``dep`` (float32 (H, W), frame minus wall model, grey
    levels) near the tracker's point ``p`` (u, v px) with the finger's direction ``d`` (unit, toward
    the tip) and the tip radius ``r`` (px); ``frac``: the side edges' level, of the across profile's
    peak; ``level``: (grey levels) the side edges' level where that is higher
    (``PipelineConfig.grey_wall_tip_profile_level``); ``sigma``: the frame's noise (levels, the wall
    test's allowance); ``along``: False keeps the point's place along the finger (the new centre across
    it only, ``PipelineConfig.grey_wall_tip_profile_along``). Returns ``(uv, width)``
    ((2,) px, px) or None where a check of the module fails."""
    p = np.asarray(p, float)
    d = np.asarray(d, float)
    nd = math.hypot(d[0], d[1])
    if not (r > 0 and nd > 1e-9):
        return None
    d = d / nd
    n = np.array([-d[1], d[0]])
    # across: the mean of LINES profiles behind the point
    t = np.arange(-SIDE_R * r - WALL_R * r, SIDE_R * r + WALL_R * r + 1e-9, STEP)
    ss = np.linspace(BACK[0] * r, BACK[1] * r, LINES)
    pts = p[None, None, :] - ss[:, None, None] * d[None, None, :] + t[None, :, None] * n[None, None, :]
    A = _sample(dep, pts).mean(axis=0)
    a = np.abs(A)
    ic = int(np.argmin(np.abs(t)))
    lim = int(np.searchsorted(t, SIDE_R * r, side="right"))  # samples past SIDE_R r: the wall check's
    rgt = _outer_crossing(a[:lim], t[:lim], ic, frac, level)
    ar, tr = a[::-1], -t[::-1]
    lim2 = int(np.searchsorted(tr, SIDE_R * r, side="right"))
    lft = _outer_crossing(ar[:lim2], tr[:lim2], a.shape[0] - 1 - ic, frac, level)
    if rgt is None or lft is None:
        return None
    (er, jr), (el, jl) = rgt, lft
    width = er + el
    if not (WIDTH_R[0] * r <= width <= WIDTH_R[1] * r):
        return None
    # beyond each edge, up to WALL_R radii, the wall: nothing at the edge's level (another finger, the palm)
    peak_r, peak_l = float(a[ic:lim].max()), float(ar[a.shape[0] - 1 - ic:lim2].max())
    tol_r = max(frac * peak_r, level, 3.0 * sigma / math.sqrt(LINES))
    tol_l = max(frac * peak_l, level, 3.0 * sigma / math.sqrt(LINES))
    kw = int(round(WALL_R * r / STEP))  # samples: WALL_R radii beyond an edge
    if float(a[jr + 1:jr + 1 + kw].max(initial=0.0)) >= tol_r or float(ar[jl + 1:jl + 1 + kw].max(initial=0.0)) >= tol_l:
        return None
    c = p + 0.5 * (er - el) * n
    if not along:
        return (c, width) if 0.5 * abs(er - el) <= MAX_MOVE_R * r else None
    # along: the outer edge on END_LINES profiles through the new centre
    ta = np.arange(END_R[0] * r, END_R[1] * r + 1e-9, STEP)
    offs = np.linspace(-END_SPREAD * r, END_SPREAD * r, END_LINES)
    pa = c[None, None, :] + offs[:, None, None] * n[None, None, :] + ta[None, :, None] * d[None, None, :]
    B = np.abs(_sample(dep, pa).mean(axis=0))
    e = _outer_crossing(B, ta, int(np.argmin(np.abs(ta))), END_FRAC)
    if e is None:
        return None
    r_loc = min(1.4 * r, max(0.6 * r, END_K * width))
    uv = c + (e[0] - r_loc) * d
    if math.hypot(uv[0] - p[0], uv[1] - p[1]) > MAX_MOVE_R * r:
        return None
    return uv, width


def departure(raw: np.ndarray) -> np.ndarray:
    """A grey frame's departure from its wall model (float32 (H, W), levels): ``frame - wall_model``."""
    from handmimic.vision.segment import wall_model

    g = raw if raw.ndim == 2 else np.ascontiguousarray(raw[..., 0])
    return g.astype(np.float32) - wall_model(g)


class TipProfile:
    """One view's: ``__call__(raw, result, tracker)`` moves the view's measured, unfolded tips of
    ``result.points`` (a new dict) to :func:`tip_point`'s, on a noisy flattened view only (the first
    raw frame decides, :data:`NOISY`). ``frac``, ``level``, ``along``: :func:`tip_point`'s; ``thumb``: the thumb's tip too
    (``PipelineConfig.grey_wall_tip_profile_thumb``); ``still``: frames of a still tip's estimates averaged
    (``PipelineConfig.grey_wall_tip_profile_still``, 0: none; :meth:`_still_mean`)."""

    def __init__(self, frac: float, thumb: bool = False, level: float = 0.0, still: int = 0, along: bool = True):
        self.frac = float(frac)
        self.along = bool(along)
        self.level = float(level)
        self.still = int(still)
        self.runs: dict[str, list] = {}  # (still) a tip's run of estimates within STILL_R px of their mean
        self.tips = TIPS + ("thumb",) if thumb else TIPS
        self.noise: float | None = None  # the first frame's noise sigma (levels)
        self.moved = 0  # tips moved

    def __call__(self, raw, result, tracker) -> None:
        from handmimic.vision.stereo import frame_noise

        if raw is None or result is None or result.state != "tracking" or not result.points:
            return
        if self.noise is None:
            self.noise = float(frame_noise(raw))
        if self.noise <= NOISY or not result.radius:
            return
        folded = getattr(tracker, "folded", None) or {}
        dirs = getattr(tracker, "dirs", None) or {}
        measured = result.measured or {}
        todo = [k for k in self.tips if result.points.get(k) is not None and measured.get(k)
                and not folded.get(k) and dirs.get(k) is not None]
        if not todo:
            return
        CALLS[0] += 1
        dep = departure(raw)
        pts = dict(result.points)
        for k in self.tips:
            got = None
            if k in todo:
                got = tip_point(dep, pts[k], dirs[k], float(result.radius), self.frac, self.noise, self.level,
                                self.along)
            if got is None:
                self.runs.pop(k, None)
                continue
            uv = got[0]
            if self.still >= 2:
                uv = self._still_mean(k, uv)
            pts[k] = (float(uv[0]), float(uv[1]))
            self.moved += 1
        result.points = pts

    def _still_mean(self, k: str, uv: np.ndarray) -> np.ndarray:
        """(``still``) the mean of tip ``k``'s run of estimates: a run goes on while each new estimate lies
        within ``STILL_R`` px of the run's mean (the last ``still`` kept) and starts again at one that does
        not; the estimate itself until the run holds ``STILL_MIN`` of them."""
        run = self.runs.get(k)
        if run and math.hypot(*(uv - np.mean(run, axis=0))) <= STILL_R:
            run.append(uv)
            del run[:-self.still]
        else:
            run = self.runs[k] = [uv]
        return np.mean(run, axis=0) if len(run) >= STILL_MIN else uv
