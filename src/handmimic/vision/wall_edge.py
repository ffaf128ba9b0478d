"""The outline's coverage from a fitted table on a noisy grey wall (``PipelineConfig.grey_wall_edge_fit``).

Paper section 3.1 (segmentation against the dark panel). The tracker was built for a hand on a dark
background, where an antialiased outline pixel shows ``a H`` (``a`` is how much of the pixel the hand
covers, ``H`` the hand's grey there). On a grey wall the same pixel is ``a H + (1 - a) W`` (``W`` the
wall's grey, ~140 levels), and grey_wall's flattened frame keeps that value. Session 17's oracle on the
walloff failures that pass on the dark render: grey_wall's own mask with the dark render's grey passes
16 of 18. The flattened frame with the true coverage put into its edge band (``|phi| < BAND``, see below)
is 6.4 levels a pixel from the dark render's grey. grey_wall keeps each pixel's own grey (36.5 levels
off). wall_unmix (session 17, a ratio against the hand's grey inside) gets 19.0.

A single outline pixel under noise 8 says little about its own coverage. On the lit side, where the
hand's grey meets the wall's level, it says nothing at all. So ``a`` here is the mean coverage, on
renders, of the band pixels that share three measured features:

* ``phi``: the pixel's signed distance (px, positive inside) from the mask's edge. The mask is blurred by
  ``PHI_SIGMA`` px and pushed back through the inverse normal CDF, which gives the distance to the
  mask's stair-stepped boundary, smoothed along it (:func:`signed_distance`). Bins of 0.5 px over
  -BAND..BAND.
* ``d``: the pixel's grey minus the wall model's, in bins of 8 levels.
* ``hin``: the hand's level just inside, i.e. the mean ``d`` of the pixels with ``phi > 1`` in a 5x5
  window. Where there are none it is read from ``phi > 2`` in 7x7, then 15x15. Bins of 16 levels.

The table (``data/wall_edge_cov.npz``: the coverage, 8 x 28 x 14) comes from
``benchmarks/fit_wall_edge.py``. That script uses renders of seeds 60-76, one of each of the 17
movements, which no pool uses. Each is rendered with the walloff settings (vary-look, lens distortion,
principal offset) twice, on the wall and on the dark panel, without noise. The true coverage is ``1 -
(wall - dark) / 140``. Noise 8 is added twice a frame, and the masks come from grey_wall with main's
keys (noise_trim, ring_grow). A cell with fewer than 5 samples takes the mean over ``hin``; if that
also has fewer than 5, the pixel takes ``clip(0.5 + phi, 0, 1)``.

Each band pixel then gets ``g - (1 - a) W``, or 0 (the wall) where ``a < A_MIN``. This includes the
pixels just off the mask, so the result is the dark panel's view of the same frame with the noise kept.
Outline grey error against the dark render of the same frame with the same noise (mean absolute,
levels a pixel, the pixels within 2 px of the true edge; 10 walloff sequences of pool seeds 3-9, every
10th frame, both views; ``/tmp/s18/walloff/err2.py``): all 36.5 -> 17.8 (wall_unmix 19.0), dark side
43.5 -> 19.6 (wall_unmix 17.9), lit side 20.7 -> 13.9 (wall_unmix 21.4).

Verdicts (session 18, OFF; ``/tmp/s18/walloff/pair.py``: the same process evaluates main's keys and
main's keys + this one on each sequence; load ~17, so only subsets):

* walloff tuning (``/tmp/pool_walloff``): 32 of the 119 sequences, all from the six hardest movements
  (CH TIMR TMR IMR TIR TIM). 7 -> 11 (+9 -5). Won IMR s3 s4 s5 s7, TIMR s3 s7, TIR s5 s7 s9; lost CH s7,
  IMR s6, TMR s3 s6 s7.
* walloff_ho held-out (``/tmp/pool_walloff_ho``): 17 of the 51, one sequence a movement. 9 -> 8 (+3 -4).
  Won T s1, TIM s2, TM s0; lost I s2, IMR s1, TIMR s0, TIR s0.

The lower outline error does not give a clear net gain, as with wall_unmix (session 17: +24 -21, +4 -7).
These verdicts flip on a few levels of outline grey.

Where it acts (``/tmp/s18/walloff/scan.py``): 1560 sampled noise-free /tmp/pool_wall and pool_wall_ho
frames, flattened with main's keys (clean_edge's outline, gaps and rim_edge included), are equal with
and without it, with 0 calls. It never flattens a dark frame: 122 first view frames of /tmp/pool, and
144 frames rendered like /tmp/pool_off2 (the dark panel, walloff's seeds and settings, noise 8), all
decide dark.

It acts only on a noisy frame, meaning the unblurred frame's robust sigma is above
``grey_wall.HOLE_SIGMA``, and only where grey_wall flattens, i.e. on a grey, non-dark first frame. The
dark pools and the noise-free wall are untouched by construction (:data:`CALLS` counts the frames it
rewrote).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from scipy.special import ndtri

from handmimic.vision.segment import mask_box

PHI_SIGMA = 1.0  # px: the mask's blur for its signed distance
BAND = 2.0  # px: |phi| below this is the edge band (rewritten)
PHI_BIN = 0.5  # px: the table's phi bins over -BAND..BAND
D_BIN, D_LO, D_N = 8.0, -144.0, 28  # grey levels: the pixel's own departure from the wall
H_BIN, H_LO, H_N = 16.0, -144.0, 14  # grey levels: the hand's departure just inside
MIN_N = 5  # samples: a table cell with fewer falls back (see the module)
A_MIN = 0.05  # coverage below this is wall (0 in the output)
TABLE = Path(__file__).resolve().parents[1] / "data" / "wall_edge_cov.npz"

CALLS = [0]  # frames rewritten (the scan that shows where it acts)
_TAB: list = []


def signed_distance(mb: np.ndarray, sigma: float = PHI_SIGMA) -> np.ndarray:
    """The mask's signed distance (float32 (H, W), px, positive inside; ``mb`` bool). The mask is
    blurred by ``sigma`` and pushed back through the inverse normal CDF. For a straight edge this is the
    distance to the boundary line between the last mask pixel and the first off pixel, so a mask
    pixel's centre on that line sits at +0.5."""
    s = cv2.GaussianBlur(mb.astype(np.float32), (0, 0), sigma)
    return (sigma * ndtri(np.clip(s, 1e-4, 1.0 - 1e-4))).astype(np.float32)


def features(mb: np.ndarray, d: np.ndarray):
    """``(phi, band, hin)`` of the mask ``mb`` (bool (H, W)) and the departure from the wall ``d``
    (float32, levels): the signed distance, the edge band and the hand's level just inside (see the
    module)."""
    phi = signed_distance(mb)
    band = np.abs(phi) < BAND
    hin = np.zeros_like(d)
    done = np.zeros(d.shape, bool)
    for lim, k in ((1.0, 5), (2.0, 7), (2.0, 15)):
        c = (phi > lim).astype(np.float32)
        n = cv2.boxFilter(c, -1, (k, k), normalize=False)
        s = cv2.boxFilter(d * c, -1, (k, k), normalize=False)
        new = (n > 0) & ~done
        hin[new] = (s / np.maximum(n, 1.0))[new]
        done |= new
    return phi, band, hin


def bins(phi: np.ndarray, d: np.ndarray, hin: np.ndarray):
    """The table's indices of each pixel (three int arrays)."""
    p = np.clip(((phi + BAND) / PHI_BIN).astype(np.int32), 0, int(2 * BAND / PHI_BIN) - 1)
    i = np.clip(((d - D_LO) / D_BIN).astype(np.int32), 0, D_N - 1)
    j = np.clip(((hin - H_LO) / H_BIN).astype(np.int32), 0, H_N - 1)
    return p, i, j


def make_table(S: np.ndarray, N: np.ndarray) -> np.ndarray:
    """The coverage table (float32, NaN where nothing is known) from the sums ``S`` and counts ``N`` of
    the true coverage per cell: a cell with fewer than ``MIN_N`` samples takes its mean over ``hin``."""
    S2, N2 = S.sum(2), N.sum(2)
    marg = np.where(N2 >= MIN_N, S2 / np.maximum(N2, 1), np.nan)
    return np.where(N >= MIN_N, S / np.maximum(N, 1), marg[:, :, None]).astype(np.float32)


def table() -> np.ndarray:
    """The stored table (:data:`TABLE`), loaded once."""
    if not _TAB:
        with np.load(TABLE) as z:
            _TAB.append(np.asarray(z["cov"], np.float32))
    return _TAB[0]


def coverage(mb: np.ndarray, d: np.ndarray, tab: np.ndarray | None = None):
    """``(a, band)``: each pixel's coverage from the table (``tab``, default :func:`table`), with
    ``clip(0.5 + phi, 0, 1)`` where the table knows nothing, and the edge band (bool)."""
    phi, band, hin = features(mb, d)
    t = table() if tab is None else tab
    a = t[bins(phi, d, hin)]
    a = np.where(np.isnan(a), np.clip(0.5 + phi, 0.0, 1.0), a)
    return a.astype(np.float32), band


def edge_fit(out: np.ndarray, m: np.ndarray, g: np.ndarray, wall: np.ndarray) -> int:
    """Rewrites ``out`` in place: each edge band pixel gets ``g - (1 - a) W``, or 0 where ``a <
    A_MIN`` (see the module). ``out`` is the flattened frame (uint8 (H, W): ``g`` on the mask ``m``, 0
    elsewhere); ``wall`` is the wall model (numeric (H, W)). Returns how many pixels it rewrote (0 where
    the mask is empty)."""
    b = mask_box(m, int(BAND) + 8)
    if b is None:
        return 0
    y0, y1, x0, x1 = b
    gf = g[y0:y1, x0:x1].astype(np.float32)
    W = wall[y0:y1, x0:x1].astype(np.float32)
    a, band = coverage(m[y0:y1, x0:x1], gf - W)
    v = np.where(a >= A_MIN, np.clip(np.round(gf - (1.0 - a) * W), 0, 255), 0).astype(np.uint8)
    o = out[y0:y1, x0:x1]
    o[band] = v[band]
    CALLS[0] += 1
    return int(band.sum())
