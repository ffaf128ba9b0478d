"""Fingertip extraction inside one search window (paper §3.2, fig. 3).

Theory, in the paper's order:

1. Normalized correlation (cv2.matchTemplate, TM_CCOEFF_NORMED) of the window
   with the circle template and the semicircle templates
   (:mod:`handmimic.vision.templates`); the fingertip is bright on a darker
   background once the window's polarity is set.
2. An adaptive threshold of each response image (``rel_threshold`` times its
   maximum, never below ``min_score``) gives distinct regions; each response
   keeps its best 2-3 peaks lying in unconnected regions of the thresholded
   image (sub-pixel by a parabola through the 3x3 neighbourhood).
3. Near responses of different templates are grouped; groups are ranked by
   their number of points (then their summed score).
4. A group's centroid, and its direction: the vector sum of the orientations
   of its semicircle points (right 0 deg, up 90 deg, ...) weighted by their
   scores.
5. The candidate lies on the line through the centroid along that direction.
   The paper does not say where on the line; here: the fingertip's outer edge
   is found along the line (the half-way crossing between the finger's and
   the background's grey level, sub-pixel, in the lightly blurred window) and
   the candidate is one tip radius back from it, which is the centre of the
   rounded end (DESIGN.md). ``method="refined"`` also centres the line across
   the finger (the mid-point of the two side edges), takes the finger's axis
   from a second cross-section, and measures the radius on the spot.

Windows are resampled so that the tip radius is ``work_radius_px`` before the
correlation (speed: the cost grows with the window's and template's areas);
step 5 runs on the full-resolution window, so the resampling costs little
accuracy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from handmimic.vision import fastarea, fastgroup, fastmatch, fastrefine
from handmimic.vision.config import TrackerConfig
from handmimic.vision.templates import Template, template_bank

MAX_WORK_WINDOW = 32  # px: beyond this side matchTemplate gets slower by steps


@dataclass
class Peak:
    u: float  # px, full image
    v: float
    score: float  # normalized correlation, [-1, 1]
    template: int  # index in the bank (0 = circle)


@dataclass
class Candidate:
    """One fingertip candidate of a window (full-image px)."""

    uv: np.ndarray  # (2,) the candidate: centre of the rounded finger end, px
    direction: np.ndarray  # (2,) unit vector toward the tip, image coords (v down)
    score: float  # mean correlation of the group's points
    count: int  # number of points in the group (its rank key)
    radius: float  # tip radius used, px
    centroid: np.ndarray  # (2,) the group's centroid, px
    edge_found: bool = True  # False: the candidate fell back to the centroid
    peaks: list[Peak] = field(default_factory=list)
    strength: float = 1.0  # |score-weighted direction sum| / summed scores: 0 (a disc) .. 1 (clear)
    refined: bool = False  # True once Extractor.refine has placed it
    inset: float = 0.0  # distance to its window's border, px (set by the tracker)
    inverted: bool = False  # found as a dark tip on a bright surround (folded over the palm)
    rim: bool = False  # found by its dark rim (Extractor.rim_tips: the thumb over the palm)
    _img: np.ndarray | None = field(default=None, repr=False)  # blurred window (for refine)
    _origin: np.ndarray | None = field(default=None, repr=False)


def _subpixel(r: np.ndarray, i: int, j: int) -> tuple[float, float]:
    """Parabola vertex through the 3x3 neighbourhood of (i, j); offsets in [-0.5, 0.5]."""
    h, w = r.shape
    dx = dy = 0.0
    if 0 < j < w - 1:
        a, b, c = r[i, j - 1:j + 2].tolist()
        den = a - 2 * b + c
        if den < 0:
            dx = min(0.5, max(-0.5, 0.5 * (a - c) / den))
    if 0 < i < h - 1:
        a, b, c = r[i - 1:i + 2, j].tolist()
        den = a - 2 * b + c
        if den < 0:
            dy = min(0.5, max(-0.5, 0.5 * (a - c) / den))
    return dx, dy


def response_peaks(resp: np.ndarray, min_score: float, rel: float, k: int) -> list[tuple[float, float, float]]:
    """Step 2: the best ``k`` peaks of one response image in unconnected regions of its
    adaptive threshold. Returns [(x, y, score)] in response coordinates (sub-pixel)."""
    if not resp.size:
        return []
    _, m, _, (j, i) = cv2.minMaxLoc(resp)
    if not m > min_score:
        return []
    thr = max(min_score, rel * m)
    _, binary = cv2.threshold(resp, thr, 1, cv2.THRESH_BINARY)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(binary.astype(np.uint8), connectivity=8)
    out = []
    if n == 2:  # one region: its maximum is the global one
        dx, dy = _subpixel(resp, i, j)
        return [(j + dx, i + dy, m)]
    for lab in range(1, n):
        x, y, w, h = stats[lab, :4]
        sub = resp[y:y + h, x:x + w]
        masked = np.where(labels[y:y + h, x:x + w] == lab, sub, -2.0)
        _, mv, _, (jj, ii) = cv2.minMaxLoc(masked)
        out.append((float(mv), y + ii, x + jj))
    out.sort(reverse=True)
    res = []
    for s, i, j in out[:k]:
        dx, dy = _subpixel(resp, i, j)
        res.append((j + dx, i + dy, s))
    return res


def stack_peaks(resps: np.ndarray, min_score: float, rel: float, k: int) -> list[tuple[float, float, float, int]]:
    """Step 2 for a stack of response images (T, h, w) at once: exactly
    ``[(x, y, s, t) for t in range(T) for x, y, s in response_peaks(resps[t], ...)]``.

    One connected-component labelling for all responses: they are stacked
    vertically with an empty row between two, so no region joins two responses
    (8-connectivity), each thresholded at its own adaptive level (as
    cv2.threshold applies it to a float32 image). A response with one region
    keeps its global maximum (as :func:`response_peaks` does); one with more
    keeps the maxima of its ``k`` best regions, found and ordered as there."""
    T, h, w = resps.shape
    if not resps.size:
        return []
    flat = resps.reshape(T, h * w)
    ms = flat.max(axis=1).tolist()  # minMaxLoc's maxima, in double
    am = flat.argmax(axis=1).tolist()  # and their places (the first in raster order)
    thr = [max(min_score, rel * m) if m > min_score else math.inf for m in ms]
    if all(t == math.inf for t in thr):
        return []
    binary = np.zeros((T, h + 1, w), np.uint8)
    np.greater(resps, np.array(thr, np.float32)[:, None, None], out=binary[:, :h, :])
    n, labels = cv2.connectedComponents(binary.reshape(T * (h + 1), w), connectivity=8, ltype=cv2.CV_32S)
    slabs = labels.reshape(T, h + 1, w)
    # the regions of each response: cv2 numbers them in raster order, so a response's are one
    # consecutive range (checked: else each response's own labels are looked up)
    hi = slabs.max(axis=(1, 2)).tolist()
    lo = np.where(slabs > 0, slabs, n).min(axis=(1, 2)).tolist()
    regions: list[range] = []
    prev = 0
    for t in range(T):
        if hi[t] == 0:
            regions.append(range(0))
            continue
        if lo[t] != prev + 1:
            break
        regions.append(range(lo[t], hi[t] + 1))
        prev = hi[t]
    if len(regions) < T or prev != n - 1:
        regions = [range(0) if hi[t] == 0 else np.unique(slabs[t][slabs[t] > 0]).tolist() for t in range(T)]
    out = []
    for t in range(T):
        regs = regions[t]
        if not len(regs):
            continue
        resp = resps[t]
        if len(regs) == 1:  # one region: its maximum is the global one
            i, j = divmod(am[t], w)
            dx, dy = _subpixel(resp, i, j)
            out.append((j + dx, i + dy, ms[t], t))
            continue
        lt = slabs[t, :h]
        found = []
        for lab in regs:
            # the region's maximum, the first in raster order among equals (as in response_peaks)
            _, mv, _, (jj, ii) = cv2.minMaxLoc(resp, (lt == lab).view(np.uint8))
            found.append((float(mv), ii, jj))
        found.sort(reverse=True)
        for sc, i, j in found[:k]:
            dx, dy = _subpixel(resp, i, j)
            out.append((j + dx, i + dy, sc, t))
    return out


def group_peaks(peaks: list[Peak], dist: float) -> list[list[Peak]]:
    """Step 3: greedy grouping of near responses, one point per template per group,
    ranked by size then summed score."""
    groups: list[list[Peak]] = []
    seeds: list[tuple[float, float]] = []
    used: list[set[int]] = []  # each group's templates
    for p in sorted(peaks, key=lambda p: -p.score):
        best, bd = -1, dist
        pu, pv, pt = p.u, p.v, p.template
        for gi, (su, sv) in enumerate(seeds):
            d = math.hypot(pu - su, pv - sv)
            if d < bd and pt not in used[gi]:
                best, bd = gi, d
        if best < 0:
            groups.append([p])
            seeds.append((pu, pv))
            used.append({pt})
        else:
            groups[best].append(p)
            used[best].add(pt)
    groups.sort(key=lambda g: (-len(g), -sum(q.score for q in g)))
    return groups


def _sample(img: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Bilinear samples of float32 ``img`` at pts (N, 2) (u, v) in img's pixel coords."""
    mx = np.ascontiguousarray(pts[:, 0], np.float32).reshape(1, -1)
    my = np.ascontiguousarray(pts[:, 1], np.float32).reshape(1, -1)
    return cv2.remap(img, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)[0]


def _sample_line(img: np.ndarray, c, d, ts: np.ndarray) -> np.ndarray:
    """As :func:`_sample` at the points c + t d, t in ``ts`` (px): one two-channel map for the
    line (the same float64 products and sums as ``c[None, :] + ts[:, None] * d[None, :]``)."""
    if fastmatch.enabled() and ts.dtype == np.float64:  # (the same float32 map, compiled: speed2)
        m = fastmatch.line_map(c, d, ts)
    else:
        m = (c + ts[:, None] * d).astype(np.float32)[None]
    return cv2.remap(img, m, None, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)[0]


_SHARED = [True]  # template banks shared by the extractors of one process (speed19 "bank_shared")
_BANKS: dict = {}  # (work radius key, orientations, margin_r) -> template_bank's list (_shared_bank)
_RIMS: dict = {}  # tip radius px -> rim_bank's (half, [(direction, half-ring)])


def _shared_bank(key: float, orientations: int, margin_r: float) -> list[Template]:
    """``template_bank(key, orientations, margin_r)``, built once per process and argument set (speed,
    session 19): each tracker's (re)initialisation made new Extractors that rebuilt their banks
    (~4 a tracker over a 60-frame pool sequence, ~0.7 % of its time); the banks are pure functions of
    their arguments and nobody writes into them (frozen Templates; rim_tips copies the directions), so
    sharing them gives the same templates, and fastmatch's spectra caches (by the templates' identity)
    then hit across extractors too."""
    k = (float(key), int(orientations), float(margin_r))
    b = _BANKS.get(k)
    if b is None:
        if len(_BANKS) > 256:
            _BANKS.clear()
        b = _BANKS[k] = template_bank(key, orientations, margin_r)
    return b


_CROP_MEMO = [False]  # Extractor.extract_crop's exact reuse of a repeated search (vision/speed21.py ``crop_memo``; off)
_CROP_MEMO_N = 8  # searches remembered per extractor (a tracker's fingers' windows of one frame and the last)


def _cand_copy(c: "Candidate") -> "Candidate":
    """A copy of candidate ``c`` that later steps (refine, reorient, the tracker's fields) may change
    without touching a remembered one: its arrays and peak list copied (the peaks and its blurred
    window ``_img`` are only read)."""
    q = Candidate.__new__(Candidate)
    q.__dict__.update(c.__dict__)
    q.uv, q.direction, q.centroid = c.uv.copy(), c.direction.copy(), c.centroid.copy()
    q.peaks = list(c.peaks)
    return q


_RIM_MEMO = [False]  # Extractor.rim_tips' exact reuse of a repeated search (vision/speed21.py ``rim_memo``; off)
_RIM_MEMO_N = 4  # searches remembered per extractor

_GREEDY = [True]  # rim_tips without its rim test picks its peaks in fastmatch.greedy_peaks (tests: False)
_RIM_SPECTRA: dict = {}  # (radius, FFT size) -> the half-rings' spectra (Extractor._rim_responses)
_LINES: dict = {}  # (kind, r, step) -> the sample positions of a profile line and its fixed indices


def _line(kind: str, r: float, step: float):
    key = (kind, r, step)
    v = _LINES.get(key)
    if v is None:
        if len(_LINES) > 4096:  # refine's local radii vary continuously: keep the cache bounded
            _LINES.clear()
        if kind == "outer":
            ts = np.arange(-0.5 * r, 3.0 * r + step, step)
            v = (ts, int(np.count_nonzero(ts <= 0.5 * r)))
        else:
            ts = np.arange(-2.5 * r, 2.5 * r + step, step)
            ic = int(np.argmin(np.abs(ts)))
            w = int(0.4 * r / step)
            rev = -ts[::-1]
            v = (ts, max(0, ic - w), ic + w + 1, rev)
        _LINES[key] = v
    return v


def _falling_edge(f: np.ndarray, ts: np.ndarray, i0: int, min_contrast: float = 6.0) -> float | None:
    """Where profile ``f`` (sampled at ``ts``, outward) falls steepest after index ``i0``,
    before it reaches the background; sub-pixel (parabola through the derivative).

    The steepest fall is the silhouette: on a shaded finger the grey level drifts
    down toward the rim, which would pull a half-way crossing inward (by about a
    pixel on the renders), while the step to the background stays the steepest."""
    seg = f[i0:]
    if seg.shape[0] < 3:
        return None
    j_min = int(seg.argmin())
    if j_min < 1 or float(seg[0]) - float(seg[j_min]) < min_contrast:
        return None
    g = seg[1:j_min + 1] - seg[:j_min]  # np.diff: g[k] = f[k+1] - f[k], most negative at the edge
    k = int(g.argmin())
    off = 0.0
    if 0 < k < j_min - 1:
        a, b, c = g[k - 1], g[k], g[k + 1]  # float32 scalars, as np.diff gave them
        den = a - 2 * b + c
        if den > 0:
            off = float(min(0.5, max(-0.5, 0.5 * (a - c) / den)))
    step = float(ts[1] - ts[0])
    return float(ts[i0] + (k + 0.5 + off) * step)


def _outer_edge(img, c, d, r, step=0.5, min_contrast=6.0):
    """Distance t along d from c to the fingertip's outer edge; None without contrast."""
    ts, n_in = _line("outer", r, step)  # ts <= 0.5 r: a prefix of the increasing ts
    t = fastmatch.outer_edge_at(img, c, d, ts, n_in, min_contrast)  # (the same samples and edge in
    if t is not fastmatch.NO_FUSED:  # one compiled call: speed, s14)
        return t
    f = _sample_line(img, c, d, ts)
    if fastmatch.enabled():  # (the same arithmetic, compiled: speed)
        return fastmatch.outer_edge(f, ts, n_in, min_contrast)
    i0 = int(f[:n_in].argmax())
    return _falling_edge(f, ts, i0, min_contrast)


def _side_edges(img, c, n, r, step=0.5, min_contrast=6.0):
    """Signed distances (t_left, t_right) along n from c to the finger's two side edges, or None."""
    ts, lo, hi, rev = _line("side", r, step)
    e = fastmatch.side_edges_at(img, c, n, ts, lo, hi, rev, min_contrast)  # (the same samples and
    if e is not fastmatch.NO_FUSED:  # edges in one compiled call: speed, s14)
        return e
    f = _sample_line(img, c, n, ts)
    if fastmatch.enabled():  # (the same arithmetic, compiled: speed)
        return fastmatch.side_edges(f, ts, lo, hi, rev, min_contrast)
    i_max = lo + int(f[lo:hi].argmax())
    right = _falling_edge(f, ts, i_max, min_contrast)
    if right is None:
        return None
    left = _falling_edge(f[::-1], rev, len(f) - 1 - i_max, min_contrast)
    if left is None:
        return None
    return -left, right



def _norm(v: np.ndarray) -> float:
    """``float(np.linalg.norm(v))`` of a 1-D float64 array, the same float without its overhead
    (speed helper, session 12: ~6 us a call, ~70 calls a frame): NumPy's 2-norm of a real vector is
    ``sqrt(v.dot(v))``, and both square roots are IEEE's correctly rounded one; another dtype or
    shape takes NumPy's own."""
    if v.dtype == np.float64 and v.ndim == 1:
        return math.sqrt(float(v.dot(v)))
    return float(np.linalg.norm(v))


class Extractor:
    """Runs steps 1-5 in a window of a grey frame.

    ``radius``: the fingertip radius in px of the full image (the set-up phase's
    measure; the templates are scaled to it). ``polarity``: +1 when the hand is
    brighter than its background, -1 when darker.
    """

    def __init__(self, config: TrackerConfig, radius: float, polarity: int = 1):
        self.cfg = config
        self.radius = float(radius)
        self.polarity = 1 if polarity >= 0 else -1
        self._banks: dict[float, list[Template]] = {}
        self.refined = config.method == "refined"
        # a tip's fall to the background must be at least this (grey levels): normalized
        # correlation alone also scores the faint texture of a palm
        self.min_contrast = 6.0
        # True: all templates' peaks found in one labelling (stack_peaks); False: the reference
        # loop over response_peaks. The same candidates either way (tests/test_vision_speed_equivalence.py)
        self.batched = True
        self._dirs: dict[float, list[tuple[float, float]]] = {}
        self._imgs: dict[int, tuple] = {}  # id(bank) -> (bank, its template images) (_images)
        # rim_tips' default: True the FFT responses (_rim_responses), False one cv2.matchTemplate per
        # half-ring. False (speed): with OpenCV 5.1 / IPP the 8 matchTemplate calls took 1.12 ms a
        # thumb window against 1.48 ms for the FFT (TIMR and T s0, 57 windows, the same rim tips)
        self.rim_fft = False
        self.retries = 0  # refine's back sections taken from the retry (refine_back_retry_r)
        self.retry_ok = True  # may refine retry its back section (the tracker's refine_back_retry_open)

    def bank(self, work_radius: float) -> list[Template]:
        key = round(work_radius * 4) / 4
        b = self._banks.get(key)
        if b is None:
            b = _shared_bank(key, self.cfg.orientations, self.cfg.margin_r) if _SHARED[0] else \
                template_bank(key, self.cfg.orientations, self.cfg.margin_r)
            self._banks[key] = b
        return b

    def _images(self, bank) -> list[np.ndarray]:
        """The template images of ``bank`` (a template_bank or rim_bank list), one list per bank
        (fastmatch caches the templates' statistics by their identity)."""
        v = self._imgs.get(id(bank))
        if v is None or v[0] is not bank:
            v = self._imgs[id(bank)] = (bank, [t.image if isinstance(t, Template) else t[1] for t in bank])
        return v[1]

    def work_scale(self, side: float) -> float:
        """Resampling factor (<= 1) of a window of ``side`` px."""
        s = 1.0
        if self.cfg.work_radius_px > 0:
            s = min(s, self.cfg.work_radius_px / self.radius)
            s = min(s, MAX_WORK_WINDOW / max(side, 1.0))
        return s

    def extract(self, grey: np.ndarray, window: tuple[int, int, int, int]) -> list[Candidate]:
        """Candidates in ``window`` = (x0, y0, x1, y1) px (x1, y1 exclusive) of a one-channel
        image (H, W) (grey, or a skin map), best first."""
        x0, y0, x1, y1 = window
        return self.extract_crop(grey[y0:y1, x0:x1], (x0, y0))

    def extract_crop(self, crop: np.ndarray, origin: tuple[int, int], invert: bool = False) -> list[Candidate]:
        """As :meth:`extract` on a window already cut out; ``origin`` = its (x0, y0) in the image.

        ``invert``: look for a tip darker than its surround (a finger folded over the palm,
        shaded against the lit palm behind it) by correlating the inverted window.

        With ``crop_memo`` on (speed, session 21, :mod:`handmimic.vision.speed21`) a search this
        extractor ran twice before on the same origin, ``invert`` and pixels (one of its last
        ``_CROP_MEMO_N`` crops) is not run again: its candidates are handed out again (copies). Exact by
        construction: the search reads the crop, the origin, ``invert`` and the extractor's config,
        radius, polarity, ``min_contrast`` (the candidates' edge test) and ``batched`` (all in the
        key) and nothing else."""
        if _CROP_MEMO[0]:
            return self._extract_crop_memo(crop, origin, invert)
        return self._extract_crop(crop, origin, invert)

    def _extract_crop_memo(self, crop: np.ndarray, origin, invert: bool) -> list[Candidate]:
        """:meth:`extract_crop`'s reuse (see there). A crop is remembered by its bytes at its first
        search, its candidates (copies) at its second (a first search's copies would cost every call
        ~20-40 us; a held hand repeats a window for many frames running)."""
        key = (int(origin[0]), int(origin[1]), bool(invert), crop.shape, crop.dtype.str, self.radius, self.polarity,
               self.min_contrast, self.batched)  # (min_contrast: the tracker's fold search lowers it for a while)
        memo = self.__dict__.get("_crop_memo")
        if memo is None:
            memo = self._crop_memo = []
        b = crop.tobytes()
        for e in memo:
            if e[0] == key and e[1] is self.cfg and e[2] == b:
                if e[3] is not None:
                    return [_cand_copy(c) for c in e[3]]
                out = self._extract_crop(crop, origin, invert)
                e[3] = [_cand_copy(c) for c in out]
                return out
        out = self._extract_crop(crop, origin, invert)
        memo.insert(0, [key, self.cfg, b, None])
        del memo[_CROP_MEMO_N:]
        return out

    def _extract_crop(self, crop: np.ndarray, origin: tuple[int, int], invert: bool = False) -> list[Candidate]:
        """:meth:`extract_crop`'s search."""
        cfg = self.cfg
        x0, y0 = origin
        if crop.shape[0] < 4 or crop.shape[1] < 4:
            return []
        s = self.work_scale(max(crop.shape))
        if s < 0.999 and cfg.work_grid:
            # (work_grid) the factor 1 / s rounded to a half, k / 2, and the window trimmed to the
            # image's k-px grid: INTER_AREA's pixel footprints [j k / 2, (j + 1) k / 2) then sit
            # on the same image pixels whatever the window's origin
            k = max(2, int(round(2.0 / s)))
            dx, dy = (-x0) % k, (-y0) % k
            h2, w2 = (crop.shape[0] - dy) // k * k, (crop.shape[1] - dx) // k * k
            if h2 < 4 or w2 < 4:
                return []
            crop = crop[dy:dy + h2, dx:dx + w2]
            x0, y0 = x0 + dx, y0 + dy
            s = 2.0 / k
        # (fastarea: cv2's general INTER_AREA shrink compiled, the same pixels: speed22 area_resize)
        work = crop if s >= 0.999 else fastarea.resize_area(crop, s, s)
        sy, sx = work.shape[0] / crop.shape[0], work.shape[1] / crop.shape[1]
        rw = self.radius * min(sx, sy)
        bank = self.bank(rw)
        work = work.astype(np.float32)
        flip = (self.polarity < 0) != invert
        if flip:
            work = 255.0 - work
        if work.shape[0] < bank[0].image.shape[0] or work.shape[1] < bank[0].image.shape[1]:
            return []
        # 1-2: responses and their peaks
        half = bank[0].half
        peaks: list[Peak] = []
        groups = None
        if self.batched:
            # every template's response into one stack, the peaks of all in one labelling
            # (fastmatch: the TM_CCOEFF_NORMED normalisation once for all templates, and the peaks
            # in one compiled loop; the same values bit for bit, speed)
            resps = fastmatch.match_stack(work, self._images(bank))
            if fastgroup.enabled():  # (positions, grouping and filter in one compiled call: speed, s16)
                rows = (fastmatch._peaks(resps, float(cfg.min_score), float(cfg.rel_threshold),
                                         int(cfg.peaks_per_response)) if resps.size else np.empty((0, 4)))
                if cfg.max_candidates > 0:
                    groups = fastgroup.groups(rows, (x0, y0), half, sx, sy, cfg.group_dist_r * self.radius,
                                              cfg.min_group_size, cfg.max_candidates, Peak)
                found = [(x, y, sc, int(t)) for x, y, sc, t in rows.tolist()] if groups is None else []
            elif fastmatch.enabled():
                found = fastmatch.stack_peaks(resps, cfg.min_score, cfg.rel_threshold, cfg.peaks_per_response)
            else:
                found = stack_peaks(resps, cfg.min_score, cfg.rel_threshold, cfg.peaks_per_response)
        else:  # the reference path: one response at a time (the same peaks)
            found = []
            for ti, t in enumerate(bank):
                resp = cv2.matchTemplate(work, t.image, cv2.TM_CCOEFF_NORMED)
                found += [(x, y, sc, ti) for x, y, sc in
                          response_peaks(resp, cfg.min_score, cfg.rel_threshold, cfg.peaks_per_response)]
        for x, y, sc, ti in found:
            # work pixel (x + half) -> full-image coordinate
            u = x0 + (x + half + 0.5) / sx - 0.5
            v = y0 + (y + half + 0.5) / sy - 0.5
            peaks.append(Peak(u, v, sc, ti))
        # 3: groups, ranked
        if not self.batched or groups is None:
            groups = group_peaks(peaks, cfg.group_dist_r * self.radius)
            groups = [g for g in groups if len(g) >= cfg.min_group_size and any(p.template > 0 for p in g)]
            groups = groups[: cfg.max_candidates]
        if not groups:
            return []
        full = crop.astype(np.float32)
        if flip:
            full = 255.0 - full
        sig = max(0.6, 0.12 * self.radius)
        full = cv2.GaussianBlur(full, (0, 0), sig)
        out = []
        for g in groups:
            c = self._candidate(g, bank, full, (x0, y0))
            c.inverted = invert
            out.append(c)
        return out

    def _candidate(self, g: list[Peak], bank, img, origin) -> Candidate:
        """Steps 4-5 for one group, the paper's way; ``img`` is the blurred full-resolution window."""
        o = np.array(origin, float)
        n = len(g)
        # (the same sums, in the same order, as numpy's mean over the group and its += loop)
        cu = cv = 0.0
        for p in g:
            cu += p.u
            cv += p.v
        dirs = self._dirs.get(id(bank))
        if dirs is None:
            dirs = self._dirs[id(bank)] = [tuple(t.direction.tolist()) for t in bank]
        vx = vy = 0.0
        tot = 1e-9
        for p in g:
            if p.template > 0:
                w = max(p.score, 0.0)
                dx, dy = dirs[p.template]
                vx += w * dx
                vy += w * dy
                tot += w
        r = self.radius
        got = fastrefine.candidate_tail(img, cu, cv, n, vx, vy, o, r, self.min_contrast)
        if got is not None:  # (the same arithmetic in one compiled call: speed, session 15)
            cen, d, uv, edge_ok, nrm = got
            sc = 0.0
            for p in g:
                sc += p.score
            return Candidate(uv=uv, direction=d, score=float(sc / n), count=n,
                             radius=r, centroid=cen, edge_found=edge_ok, peaks=g, strength=nrm / tot,
                             _img=img, _origin=o)
        cen = np.array([cu / n, cv / n])
        vec = np.array([vx, vy])
        nrm = _norm(vec)
        d = vec / nrm if nrm > 1e-9 else np.array([0.0, -1.0])
        r = self.radius
        c = cen - o  # window coordinates
        t = _outer_edge(img, c, d, r, min_contrast=self.min_contrast)
        cand, edge_ok = (c + (t - r) * d, True) if t is not None else (c, False)
        sc = 0.0
        for p in g:
            sc += p.score
        return Candidate(uv=cand + o, direction=d, score=float(sc / n), count=n,
                         radius=r, centroid=cen, edge_found=edge_ok, peaks=g, strength=nrm / tot,
                         _img=img, _origin=o)

    def rim_bank(self) -> tuple[int, list[tuple[np.ndarray, np.ndarray]]]:
        """Half-ring templates (beyond the paper, ``refined``): a thin arc of the tip radius
        facing each of 8 directions, zero mean; (half-size px, [(direction, template)])."""
        if getattr(self, "_rim", None) is None and _SHARED[0]:
            self._rim = _RIMS.get(self.radius)  # (another extractor's of this radius: speed19 bank_shared)
        if getattr(self, "_rim", None) is None:
            r = self.radius
            half = int(math.ceil(1.4 * r))
            yy, xx = np.mgrid[-half:half + 1, -half:half + 1].astype(np.float32)
            rho = np.hypot(xx, yy)
            bank = []
            for a in range(8):
                th = 2.0 * math.pi * a / 8
                d = np.array([math.cos(th), math.sin(th)])
                # (tried: the finger's two sides behind the half-ring too; measured no better)
                ring = np.exp(-0.5 * ((rho - r) / (0.15 * r)) ** 2) * ((xx * d[0] + yy * d[1]) > -0.1 * r)
                ring = ring - ring.mean()
                # the cap inside the rim is smooth: a rim across it is another part of the hand
                ring[rho < 0.7 * r] = -float(ring.max())
                bank.append((d, (ring - ring.mean()).astype(np.float32)))
            self._rim = (half, bank)
            if _SHARED[0]:
                if len(_RIMS) > 64:
                    _RIMS.clear()
                _RIMS[self.radius] = self._rim
        return self._rim

    def _rim_responses(self, bh: np.ndarray) -> np.ndarray:
        """TM_CCOEFF_NORMED of ``bh`` (float32, H x W) with every half-ring of :meth:`rim_bank`
        at once, shape (8, H - 2 half, W - 2 half): one float32 FFT of the window, the rings'
        spectra cached per FFT size, one batched inverse; normalised as cv2.matchTemplate does
        (window sums from integral images, the same flat-window rule). Equal to the 8
        matchTemplate calls to ~1e-6 (float rounding); session 3 measured it about twice as fast, but
        with OpenCV 5.1 / IPP the matchTemplate calls are faster (1.12 against 1.48 ms a thumb
        window, 2.34 against 5.05 ms a thumb.follow cap window), so it is no longer the default
        (``rim_fft``)."""
        import scipy.fft as sfft

        half, bank = self.rim_bank()
        H, W = bh.shape
        n = 2 * half + 1
        # FFT sizes on a 16 px grid, the spectra cached per (radius, size) for every extractor
        # (windows vary by a px or two from frame to frame; a tracker restart keeps the radius)
        N = (sfft.next_fast_len(-(-H // 16) * 16, True), sfft.next_fast_len(-(-W // 16) * 16, True))
        key = (self.radius,) + N
        spec = _RIM_SPECTRA.get(key)
        if spec is None:
            if len(_RIM_SPECTRA) > 64:
                _RIM_SPECTRA.clear()
            T = np.stack([t for _, t in bank]).astype(np.float32)
            t64 = T.astype(np.float64)
            mean = t64.mean(axis=(1, 2))
            norm = np.sqrt(((t64 - mean[:, None, None]) ** 2).sum(axis=(1, 2)))
            spec = (np.conj(sfft.rfft2(T, s=N)), mean, norm)
            _RIM_SPECTRA[key] = spec
        tf, mean, norm = spec
        h, w = H - n + 1, W - n + 1
        cc = sfft.irfft2(sfft.rfft2(bh, s=N)[None] * tf, s=N)[:, :h, :w]
        s1, s2 = cv2.integral2(bh, sdepth=cv2.CV_64F)
        ws = s1[n:, n:] - s1[:-n, n:] - s1[n:, :-n] + s1[:-n, :-n]
        ws2 = s2[n:, n:] - s2[:-n, n:] - s2[n:, :-n] + s2[:-n, :-n]
        num = cc - ws[None] * mean[:, None, None]
        diff2 = np.maximum(ws2 - ws * ws / (n * n), 0.0)
        # cv2: a flat window (diff2 tiny) scores 0; |num| a little above the norm (rounding) is +-1
        den = np.where(diff2 <= np.minimum(0.5, 10 * 1.1920929e-07 * ws2), 0.0, np.sqrt(diff2))[None] \
            * norm[:, None, None]
        a = np.abs(num)
        with np.errstate(divide="ignore", invalid="ignore"):
            out = np.where(a < den, num / den, np.where(a < 1.125 * den, np.sign(num), 0.0))
        return out.astype(np.float32)

    def rim_tips(self, crop: np.ndarray, origin: tuple[int, int], min_score: float = 0.4,
                 k: int = 5, mask: np.ndarray | None = None, clip: float = 0.0,
                 rim_test: bool = True, batched: bool | None = None) -> list[Candidate]:
        """:meth:`_rim_tips`; with ``rim_memo`` on (speed, session 21, :mod:`handmimic.vision.speed21`)
        a search this extractor ran twice before on the same crop bytes, mask, origin and arguments
        (one of its last ``_RIM_MEMO_N``; its radius, polarity and ``min_contrast`` the same) is not
        run again: its candidates are handed out again (copies). Exact by construction: the search
        reads nothing else (the tracker's thumb_rim step on a held thumb's Kalman window repeats)."""
        if not _RIM_MEMO[0]:
            return self._rim_tips(crop, origin, min_score, k, mask, clip, rim_test, batched)
        key = (int(origin[0]), int(origin[1]), float(min_score), int(k), float(clip), bool(rim_test),
               self.rim_fft if batched is None else bool(batched), crop.shape, crop.dtype.str,
               None if mask is None else (mask.shape, mask.dtype.str), self.radius, self.polarity, self.min_contrast)
        memo = self.__dict__.get("_rim_memo")
        if memo is None:
            memo = self._rim_memo = []
        b = crop.tobytes()
        mb = None if mask is None else mask.tobytes()
        for e in memo:
            if e[0] == key and e[1] == b and e[2] == mb:
                if e[3] is not None:
                    return [_cand_copy(c) for c in e[3]]
                out = self._rim_tips(crop, origin, min_score, k, mask, clip, rim_test, batched)
                e[3] = [_cand_copy(c) for c in out]
                return out
        out = self._rim_tips(crop, origin, min_score, k, mask, clip, rim_test, batched)
        memo.insert(0, [key, b, mb, None])
        del memo[_RIM_MEMO_N:]
        return out

    def _rim_tips(self, crop: np.ndarray, origin: tuple[int, int], min_score: float = 0.4,
                  k: int = 5, mask: np.ndarray | None = None, clip: float = 0.0,
                  rim_test: bool = True, batched: bool | None = None) -> list[Candidate]:
        """Tips outlined by a thin dark rim on a surface as bright as themselves (beyond the
        paper, ``refined``: the thumb's tip cap lying over the palm, whose only mark is the
        shading of its silhouette). The rims are picked out by a black-hat of 0.6 tip radii,
        and correlated (normalized) with half-rings of the tip radius in 8 orientations; the
        best ``k`` peaks (max over orientations, at least a radius apart, score >= ``min_score``)
        are the candidates, placed at the ring's centre (the tip's centre, as §3.2 places a
        candidate one radius behind the outer edge). ``crop``: the window of
        :func:`~handmimic.vision.segment.feature_crop` (uint8); ``origin``: its (x0, y0) px.

        ``clip`` > 0: the black-hat capped at that many grey levels, so that no strong edge
        outweighs a faint outline; ``rim_test`` False: no peak is dropped for a weak rim under
        its ring (with a low ``clip`` every rim is weak); ``batched``: the FFT responses
        (:meth:`_rim_responses`) or one cv2.matchTemplate per orientation (default
        ``self.rim_fft``, False). :func:`handmimic.vision.thumb.cap_tips` uses all three."""
        wr = float(getattr(self.cfg, "thumb_rim_work_radius_px", 0.0) or 0.0)
        if wr > 0 and self.radius > 1.05 * wr:
            return self._rim_tips_coarse(wr, crop, origin, min_score, k, mask, clip, rim_test, batched)
        half, bank = self.rim_bank()
        if crop.shape[0] < 2 * half + 2 or crop.shape[1] < 2 * half + 2:
            return []
        r = self.radius
        bh, resps = self.rim_responses(crop, mask, clip, batched)
        out: list[Candidate] = []
        sup = max(1, int(round(r)))
        if not rim_test and _GREEDY[0] and fastmatch.enabled() and resps.dtype == np.float32 and resps.shape[0] > 0:
            # (the same peaks, orientations and sub-pixel offsets from one compiled loop: speed, s14)
            for x, y, mx, ti, dx, dy, inside in fastmatch.greedy_peaks(resps, k, min_score, sup):
                uv = np.array([origin[0] + x + half, origin[1] + y + half], float)
                if inside:
                    uv += (dx, dy)
                out.append(Candidate(uv=uv, direction=bank[ti][0].copy(), score=mx, count=3, radius=r,
                                     centroid=uv.copy(), edge_found=True, strength=0.0, refined=True, rim=True))
            return out
        resp = resps.max(axis=0)  # (the orientation is looked up at the few peaks only)
        work = resp.copy()
        for _ in range(2 * k):
            if len(out) >= k:
                break
            _, mx, _, loc = cv2.minMaxLoc(work)
            if mx < min_score:
                break
            x, y = loc
            work[max(0, y - sup):y + sup + 1, max(0, x - sup):x + sup + 1] = -1.0
            d, t = bank[int(resps[:, y, x].argmax())]
            on = t > 0.5 * float(t.max())
            if rim_test and float(bh[y:y + 2 * half + 1, x:x + 2 * half + 1][on].mean()) < 0.1 * self.min_contrast:
                continue  # no rim there (a flat patch's normalized correlation is noise)
            d = d.copy()
            uv = np.array([origin[0] + x + half, origin[1] + y + half], float)
            if 0 < x < resp.shape[1] - 1 and 0 < y < resp.shape[0] - 1:
                dx, dy = _subpixel(resp, y, x)
                uv += (dx, dy)
            out.append(Candidate(uv=uv, direction=d, score=float(mx), count=3, radius=r, centroid=uv.copy(),
                                 edge_found=True, strength=0.0, refined=True, rim=True))
        return out

    def _rim_tips_coarse(self, wr: float, crop: np.ndarray, origin, min_score, k, mask, clip, rim_test,
                         batched) -> list[Candidate]:
        """:meth:`_rim_tips` at a smaller scale (speed, session 24: ``thumb_rim_work_radius_px``): the
        window (and ``mask``) shrunk by INTER_AREA so that the tip radius is ``wr`` px, searched there
        by an extractor of radius ``wr`` (its half-rings, black-hat and blur scaled with it), and
        the peaks mapped back to the full image (pixel centres: full = (coarse + 0.5) / s - 0.5 +
        origin), with the full radius. The scores are those of the shrunk window (the same
        ``min_score``); the positions are not refined at full scale (a coarse pixel is r / wr px)."""
        H, W = crop.shape[:2]
        s = wr / self.radius
        Wc, Hc = max(1, int(round(W * s))), max(1, int(round(H * s)))
        cc = cv2.resize(crop, (Wc, Hc), interpolation=cv2.INTER_AREA)
        mc = None
        if mask is not None:
            mc = cv2.resize(mask.astype(np.uint8) * 255, (Wc, Hc), interpolation=cv2.INTER_AREA) >= 128
        sub = self.__dict__.get("_rim_sub")
        if sub is None or sub.radius != wr or sub.cfg is not self.cfg or sub.polarity != self.polarity:
            sub = self._rim_sub = Extractor(self.cfg, wr, self.polarity)
        sub.min_contrast = self.min_contrast
        sub.rim_fft = self.rim_fft
        sx, sy = Wc / W, Hc / H
        out = sub._rim_tips(cc, (0, 0), min_score, k, mc, clip, rim_test, batched)
        for c in out:
            uv = np.array([(c.uv[0] + 0.5) / sx - 0.5 + origin[0], (c.uv[1] + 0.5) / sy - 0.5 + origin[1]])
            c.uv, c.centroid, c.radius = uv, uv.copy(), self.radius
        return out

    def rim_fill_level(self, crop: np.ndarray, mask: np.ndarray | None):
        """The grey level :meth:`rim_tips` fills ``crop``'s background with (float32): the hand's
        (``mask``'s) 90th percentile, in the extractor's polarity; None when ``mask`` is None, of
        another shape or empty (no fill)."""
        if mask is None or mask.shape != crop.shape or not mask.any():
            return None
        if fastmatch.enabled() and crop.dtype == np.uint8:  # (the same level from a histogram)
            return fastmatch.percentile_f32(crop if self.polarity >= 0 else 255 - crop, mask, 90)
        img = crop.astype(np.float32)
        if self.polarity < 0:
            img = 255.0 - img
        return np.float32(np.percentile(img[mask], 90))

    def rim_responses(self, crop: np.ndarray, mask: np.ndarray | None = None, clip: float = 0.0,
                      batched: bool | None = None, level=None) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`rim_tips`' images of ``crop``: (the black-hat (H, W) float32, the half-rings'
        normalized correlations (8, H - 2 half, W - 2 half)). ``level``: the background's fill
        (None: :meth:`rim_fill_level` of ``crop`` and ``mask``; a crop of a larger window passes
        the window's, as ``thumb_refind``'s trigger precheck does)."""
        half, bank = self.rim_bank()
        r = self.radius
        img = crop.astype(np.float32)
        if self.polarity < 0:
            img = 255.0 - img
        if level is None:
            level = self.rim_fill_level(crop, mask)
        if level is not None:
            # the background filled with the hand's bright level: where the tip's end borders
            # the background (the gap by the index finger) its silhouette still reads as a rim
            img = np.where(mask, img, level)
        img = cv2.GaussianBlur(img, (0, 0), max(0.8, 0.1 * r))
        ks = max(3, int(round(0.6 * r)) | 1)
        bh = cv2.morphologyEx(img, cv2.MORPH_BLACKHAT, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (ks, ks)))
        if clip > 0:
            bh = np.minimum(bh, np.float32(clip))
        if self.rim_fft if batched is None else batched:
            resps = self._rim_responses(bh)
        else:  # the reference: one cv2.matchTemplate per orientation
            # (the same values as np.stack of the 8 calls, the normalisation shared: fastmatch)
            resps = fastmatch.match_stack(bh, self._images(bank))
        return bh, resps

    def reorient(self, cand: Candidate, d: np.ndarray) -> Candidate:
        """Step 5 again with the direction ``d`` (unit, image coords) given: the candidate on the
        line through its group's centroid along ``d``, one radius behind the outer edge found
        there (in place; returns it)."""
        d = np.asarray(d, float)
        d = d / max(_norm(d), 1e-9)
        o = cand._origin
        c = cand.centroid - o
        t = _outer_edge(cand._img, c, d, self.radius, min_contrast=self.min_contrast)
        cand.uv = (c + (t - self.radius) * d if t is not None else c) + o
        cand.edge_found = t is not None
        cand.direction = d
        cand.strength = 1.0
        return cand

    def refine(self, cand: Candidate) -> Candidate:
        """``method="refined"``: centre the candidate across the finger (mid-point of the two side
        edges), take the finger's axis from a second cross-section 1.5 radii back, measure the
        radius there and place the point one radius behind the outer edge. In place; returns it."""
        if not self.refined or cand.refined or cand._img is None:
            return cand
        img, o = cand._img, cand._origin
        if (self.cfg.refine_back_retry_r <= 0 and cand.direction.dtype == np.float64 and cand.uv.dtype == np.float64
                and cand.direction.shape == (2,) and cand.uv.shape == (2,)):
            # (the same loop, the same arithmetic, in one compiled call: speed, session 15)
            got = fastrefine.refine_fused(img, cand.uv - o, cand.direction, self.radius, self.min_contrast)
            if got is not None:
                c, d, r = got
                cand.uv, cand.direction, cand.radius, cand.refined = c + o, d, r, True
                return cand
        d = cand.direction.copy()
        r = self.radius
        mc = self.min_contrast
        c = cand.uv - o  # the paper's candidate: one radius behind the outer edge
        for it in range(2):  # the second pass measures across the corrected axis
            n = np.array([-d[1], d[0]])
            sides = _side_edges(img, c, n, r, min_contrast=mc)
            if sides is None:
                break
            width = sides[1] - sides[0]
            c = c + 0.5 * (sides[0] + sides[1]) * n
            back = c - 1.5 * r * d
            sb = _side_edges(img, back, n, r, min_contrast=mc)
            ok = sb is not None and abs((sb[1] - sb[0]) - width) < 0.5 * r
            kb = self.cfg.refine_back_retry_r
            if kb > 0 and not ok and self.retry_ok:
                # the back section missed the finger (a direction far off): again nearer the tip.
                # A chord slanted by a through the cap's centre meets the cap at r on one side and
                # the finger's side at r / cos a on the other; behind the cap both are r / cos a
                b2 = c - kb * r * d
                s2 = _side_edges(img, b2, n, r, min_contrast=mc)
                if s2 is not None and min(abs((s2[1] - s2[0]) - width),
                                          abs((s2[1] - s2[0]) - 2 * max(-sides[0], sides[1]))) < 0.5 * r:
                    ax = c - (b2 + 0.5 * (s2[0] + s2[1]) * n)
                    an = _norm(ax)
                    # only a large correction fits the premise (the section 1.5 radii back misses
                    # a straight finger only for a direction over ~40 deg off); a smaller one means
                    # the finger bends or is occluded there, as before: no turn
                    if an > 1e-6 and float(ax @ d) / an < math.cos(math.radians(self.cfg.refine_back_retry_deg)):
                        # and the finger goes on straight along the corrected axis: a section
                        # 2 radii back, across it, centred on it with the width the slant implies
                        # (a bent finger's middle phalanx, or a palm behind a fold, is not)
                        u = ax / an
                        n3 = np.array([-u[1], u[0]])
                        s3 = _side_edges(img, c - 2.0 * r * u, n3, r, min_contrast=mc)
                        w_exp = (s2[1] - s2[0]) * float(ax @ d) / an
                        if (s3 is not None and abs(0.5 * (s3[0] + s3[1])) < 0.25 * r
                                and abs((s3[1] - s3[0]) - w_exp) < 0.5 * r):
                            back, sb, ok = b2, s2, True
                            self.retries += 1
            turned = False
            if ok:
                axis = c - (back + 0.5 * (sb[0] + sb[1]) * n)
                an = _norm(axis)
                if an > 1e-6 and float(axis @ d) / an > math.cos(math.radians(50)):
                    turned = float(axis @ d) / an < math.cos(math.radians(3))
                    d = axis / an
            r_loc = min(1.4 * self.radius, max(0.6 * self.radius, 0.5 * width))
            t2 = _outer_edge(img, c, d, r_loc, min_contrast=mc)
            if t2 is not None:
                c, r = c + (t2 - r_loc) * d, r_loc
            if not turned:
                break
        cand.uv, cand.direction, cand.radius, cand.refined = c + o, d, r, True
        return cand
