"""A plain grey wall turned into the paper's dark background (``PipelineConfig.grey_wall_flat``).

Issue 3 item 1: segmentation on the dark panel AND on a plain non-dark background, chosen from
the first frame. On grey frames (no colour to find skin by) the tracker's own wall path
(:mod:`handmimic.vision.segment`, a grey test against a smooth wall model) keeps the grey
image as the templates' feature image, so every rule the refined tracker measured on the dark
panel (dark fold ends, the fist and rim rules, the template polarity, the fill of the
background with the hand's bright level) meets a mid-grey background instead of black; on the
synthetic light wall (``handmimic synth --background wall``, grey 140) nearly every movement
failed (68878b9, seeds 0-9: OH 8, I 0, M 0, R 1 of 10).

Here, per view, the first frame decides with the rule :func:`~segment.classify_background`
uses (``dark`` when more than 45 % of it is below grey 50). On a grey frame that is not dark,
each frame becomes a dark-background frame: the pixels outside the hand set to 0, the hand's
own grey kept, so that the tracker (and every later stage reading the frames) sees what the
dark panel gives. The hand is found against the wall model (:func:`~segment.wall_model`, the
frame's wide median) with the segment module's grey test (a 1.5 px blur, ``|frame - model|``
above max(14, 4 noise sigmas)), either polarity. A hand's shading crosses the wall's level in a
band between its bright inside and its dark silhouette rim (about 13 % of the hand's pixels lie
within 15 levels of grey 140 on the synthetic wall); the test misses that band, which is
enclosed by the hand, so the holes of the mask are filled, except a hole that looks like the
wall itself (60 % of its pixels within 0.3 thresholds of the model in the blurred frame: a real
gap, such as the loop of a pinch; a small hole's blurred rim counts as not flat, so small holes
fill: the evenly shaded tip of a folded finger can sit at the wall's level; the unblurred test
left such holes and lost 10 sequences, won 5, of 75 wall ones). Specks (components below ``MIN_AREA`` px) are dropped.

Limits (constructed scenes, tests/test_grey_wall.py): against a wall much darker or brighter than
the hand's edge (contrast above ~60 levels) the blur's halo leaves one pixel of wall grey along
that edge, and a flat gap inside the hand (a pinch's loop) has a wider blurred rim and fills; the
synthetic wall (grey 140) shows neither. Measured only on that wall's renders.

Under noise (``noise_trim``, :func:`_noise_trim`, PipelineConfig.grey_wall_noise_trim, on) the halo
trim's single-pixel test keeps most of the blur's halo (the mask 1-2 px too wide beside every dark
rim) and tiny holes at the wall's level stay: the outline pixels are told by the nearer level instead,
and holes of 3 px or less fill. ``ring_grow`` (:func:`_ring_grow`, PipelineConfig.grey_wall_ring_grow,
on; noisy frames only) then grows the mask into its ring where the ring's grey averaged along the
outline continues the hand's departure from the wall: the partly covered rim pixels that noise_trim's
single-pixel test takes for halo.

Colour frames (the real footage's colour wall) and dark frames are passed through untouched:
only a frame whose channels are equal (or a 2-D grey frame) on a non-dark background acts.
"""

from __future__ import annotations

import cv2
import numpy as np

from handmimic.vision import fastwall
from handmimic.vision.segment import WALL_BLUR, _robust_std, mask_box, wall_model

DARK_FRAC = 0.45  # (segment.classify_background's rule) a frame this much below grey 50 is dark
FLAT_FRAC = 0.6  # a mask hole with this fraction of its pixels within FLAT_K thresholds of the wall stays wall
FLAT_K = 0.3  # (of the blurred test's threshold)
MIN_THR = 3.0  # grey levels: the least departure from the wall model that is hand
BRIDGE = 3  # px: the widest shading line at the wall's level that is bridged
MIN_AREA = 30  # px: foreground components smaller than this are noise
NEAR_K = 2.5  # (noise_trim) an outline pixel within this many raw noise sigmas of the wall may be wall
NEAR_WIN = 5  # px: (noise_trim) the window of the hand's local grey next to an outline pixel
HOLE_FILL = 3  # px: (noise_trim) mask holes this small fill whatever their grey, on a noisy frame:
HOLE_SIGMA = 1.0  # grey levels: (noise_trim) the raw noise sigma above which a frame is noisy
GROW_STEPS = 2  # (outline) px: how far the mask grows into pixels whose own grey departs from the wall
GROW_K = 3.0  # (outline) ... by more than this many sigmas of the UNBLURRED frame's noise
GROW_MIN = 1.0  # (outline) grey levels, at least
GAP_LEVEL = 0.5  # (gaps) grey levels: a pixel this close to the wall model is at the wall's level exactly
GAP_MIN_AREA = 5  # (gaps) px: the least wall-level region on the outline that is opened
RING_WIN = 7  # px: (ring_grow) the window along the outline whose ring pixels are averaged
RING_K = 1.5  # (ring_grow) the ring's local mean departs from the wall by more than this many of its own sigmas
RING_STEPS = 2  # (ring_grow) px: how far the mask grows
RIM_HMIN = 40.0  # (rim) grey levels: the inside's departure from the wall below which its coverage is not read
RIM_GEO = (0.2, 0.6)  # (rim) coverage from the 3x3 share of mask pixels s: (s - a) / b, within [0.25, 1]


def is_grey(image: np.ndarray) -> bool:
    """A 2-D frame, or a 3-channel one whose channels are equal (on a subsample)."""
    if image.ndim == 2:
        return True
    s = image[::7, ::7]
    return bool(np.array_equal(s[..., 0], s[..., 1]) and np.array_equal(s[..., 0], s[..., 2]))


def decide(image: np.ndarray) -> bool:
    """Does this (first) frame show a grey, non-dark background that :func:`flatten` acts on?"""
    if image is None or image.dtype != np.uint8 or not is_grey(image):
        return False
    g = image if image.ndim == 2 else image[..., 0]
    return float(np.mean(g < 50)) <= DARK_FRAC


def hand_mask(g: np.ndarray, noise_trim: bool = False, outline: bool = False, gaps: bool = False,
              ring_grow: bool = False) -> np.ndarray:
    """The hand's mask (bool (H, W)) on a grey wall frame ``g`` (uint8 (H, W)), see the module;
    ``noise_trim``: :func:`_noise_trim` as well; ``ring_grow``: then grown by :func:`_ring_grow` (noisy
    frames only); ``outline``: then grown by :func:`_grow_outline`; ``gaps``: then opened by
    :func:`_open_gaps`. (Compiled, the same masks: :mod:`.fastwall`.)"""
    if fastwall.enabled():
        return fastwall.hand_mask(g, noise_trim, outline=outline, gaps=gaps, ring_grow=ring_grow)
    model = wall_model(g)
    raw = g.astype(np.float32) - model
    diff = cv2.GaussianBlur(g, (0, 0), WALL_BLUR).astype(np.float32) - model
    noise = max(0.5, _robust_std(diff[::4, ::4]))
    thr = max(MIN_THR, 4.0 * noise)
    fg = (np.abs(diff) > thr).view(np.uint8)
    out = np.zeros(g.shape, bool)
    b = mask_box(fg, 6)
    if b is None:
        return out
    # the rest inside the mask's box and a margin (speed): the wall around the box is one region
    # that reaches the frame's border, so a hole is a region that does not reach the box's border
    y0, y1, x0, x1 = b
    box = (slice(y0, y1), slice(x0, x1))
    fgb = fg[box].copy()
    near, fill = None, 0
    raw_sd = _robust_std(raw[::4, ::4]) if noise_trim or outline or ring_grow else 0.0  # the UNBLURRED frame's noise
    if noise_trim:
        sigma = max(0.5, raw_sd)
        near = _noise_trim(fgb, raw[box], sigma)
        fill = HOLE_FILL if sigma > HOLE_SIGMA else 0
    out[box] = _box_mask(fgb, g[box], raw[box], diff[box], model[box], thr, noise, near, fill)
    if ring_grow:
        _ring_grow_boxed(out, raw, raw_sd)
    if outline or gaps:  # (inside the mask's box and a margin: the same as on the whole frame)
        bb = mask_box(out, GROW_STEPS + 2)
        if bb is not None:
            b0, b1, c0, c1 = bb
            sub = out[b0:b1, c0:c1]
            if outline:
                sub = _grow_outline(sub, raw[b0:b1, c0:c1], raw_sd)
            if gaps:
                sub = _open_gaps(sub, raw[b0:b1, c0:c1])
            out[b0:b1, c0:c1] = sub
    return out


def _ring_grow_boxed(m: np.ndarray, raw: np.ndarray, raw_sd: float) -> None:
    """:func:`_ring_grow` on the mask ``m`` in place, inside its box and a margin (the same as on the
    whole frame), on a noisy frame only (``raw_sd``, the unblurred frame's robust sigma, above
    ``HOLE_SIGMA``: without noise the masks stay as they were)."""
    if raw_sd <= HOLE_SIGMA:
        return
    bb = mask_box(m, RING_STEPS + RING_WIN // 2 + 1)
    if bb is not None:
        b0, b1, c0, c1 = bb
        m[b0:b1, c0:c1] = _ring_grow(m[b0:b1, c0:c1].copy(), raw[b0:b1, c0:c1], raw_sd)


def _noise_trim(fg: np.ndarray, raw: np.ndarray, sigma: float) -> np.ndarray:
    """``noise_trim``: the outline pixels (bool, the mask's outer 2 px as :func:`_box_mask` trims) whose
    own grey is nearer the wall's level than the hand's grey next to them and within ``NEAR_K`` raw
    noise sigmas (``sigma``) of the wall. Under noise the halo trim's single-pixel test (``|raw| <=
    tol``, tol about 2 blurred sigmas) keeps most wall pixels of the blur's halo (noise 8: 70 % of them
    depart more than 3 levels), so the mask grew 1-2 px outward beside every dark rim; here the
    wall pixel is told from the hand's by which level it is nearer: the hand's local level is the mean
    raw grey of the mask's core (the mask eroded by 2 px) in a ``NEAR_WIN`` window. Without noise
    (sigma at the 0.5 floor) NEAR_K sigmas lie below MIN_THR, so nothing beyond the halo trim's own
    pixels is taken: the same masks."""
    k = np.ones((3, 3), np.uint8)
    core = cv2.erode(fg, k, iterations=2)
    ring = fg.astype(bool) & ~core.astype(bool)
    c = core.astype(np.float32)
    n = cv2.boxFilter(c, -1, (NEAR_WIN, NEAR_WIN), normalize=False)
    s = cv2.boxFilter(raw * c, -1, (NEAR_WIN, NEAR_WIN), normalize=False)
    h = s / np.maximum(n, 1.0)
    a = np.abs(raw)
    lim = NEAR_K * sigma
    return ring & (n > 0) & (np.abs(h) >= 2.0 * lim) & (a <= lim) & (a < np.abs(raw - h))


def _ring_grow(m: np.ndarray, raw: np.ndarray, sigma: float) -> np.ndarray:
    """``PipelineConfig.grey_wall_ring_grow``: the mask ``m`` grown, ``RING_STEPS`` times, into its ring
    (the 8-neighbours off it) where the ring's own grey, averaged ALONG the outline, continues the hand's
    departure from the wall: the mean of ``raw`` (frame - wall model) over the ring's pixels in a
    ``RING_WIN`` window departs from the wall by more than ``RING_K`` of that mean's noise sigma
    (``sigma`` / sqrt(ring pixels in the window); ``sigma``: the unblurred frame's robust noise) and
    on the same side as the mask's outer layer nearby (mean of its pixels in the window). Under noise
    (sigma 8) the hand's last 1-2 px, antialiased or shaded toward the wall's level (a dark rim's
    partly covered pixels 3-10 levels below the wall; the lit side's edge near it) are lost by any
    single-pixel test, and by the isotropic blur, which averages across the outline, hand with wall;
    averaged along the outline ~7 ring pixels give a sigma ~3 levels, and a ring of pure wall has
    mean 0. A hysteresis from the mask's confident core out: each step tests only the new ring."""
    k3 = np.ones((3, 3), np.uint8)
    win = (RING_WIN, RING_WIN)
    for _ in range(RING_STEPS):
        mu = m.view(np.uint8)
        ring = cv2.dilate(mu, k3).astype(bool) & ~m
        r = ring.astype(np.float32)
        n = cv2.boxFilter(r, -1, win, normalize=False)
        rb = cv2.boxFilter(raw * r, -1, win, normalize=False) / np.maximum(n, 1.0)
        outer = (m & ~cv2.erode(mu, k3).astype(bool)).astype(np.float32)
        ho = cv2.boxFilter(raw * outer, -1, win, normalize=False)  # (its sign: the hand's side of the wall)
        add = ring & (np.abs(rb) > RING_K * sigma / np.sqrt(np.maximum(n, 1.0))) & (rb * ho > 0)
        if not add.any():
            break
        m = m | add
    return m


def _open_gaps(m: np.ndarray, raw: np.ndarray) -> np.ndarray:
    """``PipelineConfig.grey_wall_gaps``: the mask ``m`` without the wall-level regions that reach its
    outline. A wedge of wall between two fingers' bases (2-6 px wide, ~30 px long) is closed at its
    mouth by the blurred test (the fingers' dark rims blur together) and then filled as a hole (its
    blurred inside is not flat), so the tracker saw the fingers joined by wall grey where the dark
    render has black. Such a wedge is the wall's grey exactly (``|raw| <= GAP_LEVEL``) on a noise-free
    frame, and, unlike the hand's own regions at the wall's level (a shading band, a folded tip), it
    touches the mask's outside: a 4-connected region of such pixels that is 8-adjacent to a pixel off
    the mask, holds ``GAP_MIN_AREA`` pixels or more and a 2x2 block of them (a 1-px shading line that
    reaches the outline stays, so the bridge's work is kept) is taken out. Under noise the exact level
    is rarely met (a 2x2 block of it at sigma 8: ~1e-5 a place), so it acts on noise-free frames."""
    lvl = (np.abs(raw) <= GAP_LEVEL) & m
    if not lvl.any():
        return m
    lu = lvl.view(np.uint8)
    n, lab, stats, _ = cv2.connectedComponentsWithStats(lu, connectivity=4)
    if n <= 1:
        return m
    k3 = np.ones((3, 3), np.uint8)
    outside = cv2.dilate((~m).view(np.uint8), k3, borderValue=0).astype(bool)  # pixels 8-adjacent to (or off) the mask
    block = cv2.erode(lu, np.ones((2, 2), np.uint8), anchor=(0, 0), borderValue=0).astype(bool)  # a 2x2 block's corner
    touch = np.zeros(n, bool)
    touch[np.unique(lab[lvl & outside])] = True
    has_block = np.zeros(n, bool)
    has_block[np.unique(lab[block & lvl])] = True
    keep_out = touch & has_block & (stats[:, cv2.CC_STAT_AREA] >= GAP_MIN_AREA)
    keep_out[0] = False
    if not keep_out.any():
        return m
    return m & ~keep_out[lab]


def _grow_outline(m: np.ndarray, raw: np.ndarray, sig: float) -> np.ndarray:
    """``PipelineConfig.grey_wall_outline``: the mask ``m`` grown, ``GROW_STEPS`` times, into the
    8-neighbours whose own grey departs from the wall model (``raw``: frame - model) by more than
    max(GROW_MIN, GROW_K sigmas of the unblurred frame's noise). The blurred test misses the hand's
    antialiased outline where its rim is darker than the wall and its inside brighter (the blur
    averages the two to the wall's level) or where the rim sits near the wall's level: on the
    noise-free synthetic wall ~100-500 of a view's hand pixels that the dark render of the same frame
    has (most of them 4 levels or more off the wall), along one side of every finger; the tracker then
    saw a hand thinner by a pixel on that side. A pixel of wall stays out on a noise-free frame (it is
    the model's grey exactly); under noise the tolerance grows with the noise (``sig``: the unblurred
    frame's robust sigma, measured on the whole frame)."""
    off = np.abs(raw) > max(GROW_MIN, GROW_K * sig)
    k3 = np.ones((3, 3), np.uint8)
    for _ in range(GROW_STEPS):
        grown = m | (cv2.dilate(m.view(np.uint8), k3).astype(bool) & off)
        if np.array_equal(grown, m):
            break
        m = grown
    return m


def _box_mask(fg: np.ndarray, g: np.ndarray, raw: np.ndarray, diff: np.ndarray, model: np.ndarray, thr: float,
              noise: float, near: np.ndarray | None = None, fill: int = 0) -> np.ndarray:
    """:func:`hand_mask` inside the mask's box (``fg``: uint8 0/1, the blurred grey test; ``noise``: its
    robust sigma). The halo trim and the bridge compare single pixels with the wall at 2 sigmas of the
    BLURRED frame's noise: with the unblurred frame's (session 14's first version) a noisy frame (sigma 8)
    stripped every outline pixel within 16 levels of the wall, and a dim hand (vary-look skin 0.61, 15-25
    levels above the 140 wall) lost its outline and the palm's shading band (wall + noise 8 + vary-look,
    OH I IM TIM CH seeds 0-2: 1 of 15). Without noise both sigmas sit at the 0.5 floor, tol at MIN_THR:
    the same masks."""
    tol = max(MIN_THR, 2.0 * noise)
    # the blur spreads the hand's step a pixel or two onto the wall: the mask's outer 2 px keep
    # only pixels whose own grey departs from the wall
    ring = fg.astype(bool) & ~cv2.erode(fg, np.ones((3, 3), np.uint8), iterations=2).astype(bool)
    fg[ring & (np.abs(raw) <= tol)] = 0
    if near is not None:  # noise_trim: the halo's wall pixels by the nearer level (_noise_trim)
        fg[near] = 0
    n, lab, stats, _ = cv2.connectedComponentsWithStats(fg, connectivity=8)
    if n > 1:  # specks out
        small = np.flatnonzero(stats[:, cv2.CC_STAT_AREA] < MIN_AREA)
        small = small[small > 0]
        if small.size:
            fg[np.isin(lab, small)] = 0
    fg = _bridge(fg, g.astype(np.float32), model, tol)
    bg = (fg == 0).view(np.uint8)
    n, lab, stats, _ = cv2.connectedComponentsWithStats(bg, connectivity=4)
    h, w = fg.shape
    flat = np.abs(diff) < FLAT_K * thr  # (blurred) at the wall's level
    out = fg.astype(bool)
    for i in range(1, n):
        x, y, bw, bh, area = stats[i]
        if x == 0 or y == 0 or x + bw >= w or y + bh >= h:
            continue  # touches the box's border: the wall around the hand
        sub = lab[y:y + bh, x:x + bw] == i
        if area <= fill:
            out[y:y + bh, x:x + bw] |= sub  # noise_trim: a speck of noise at the wall's level inside the hand
            continue
        if float(np.mean(flat[y:y + bh, x:x + bw][sub])) >= FLAT_FRAC:
            continue  # flat at the wall's level: a real gap
        out[y:y + bh, x:x + bw] |= sub
    return out


def _bridge(fg: np.ndarray, g: np.ndarray, model: np.ndarray, tol: float) -> np.ndarray:
    """``fg`` (uint8 0/1) with the thin lines where the hand's shading crosses the wall's level
    filled: a pixel off the mask with mask pixels ``a`` and ``b`` steps away on either side
    (a + b <= BRIDGE + 1; along a row, a column or a diagonal) whose grey levels straddle the
    wall's (one brighter, one darker) and whose own grey lies within ``tol`` of the line
    between them (a shading ramp; a real gap at the wall's level between two parts of the hand
    sits off that line)."""
    K = BRIDGE
    b = mask_box(fg, K)
    if b is None:
        return fg
    y0, y1, x0, x1 = b
    P = K + 1
    f = np.pad(fg[y0:y1, x0:x1].astype(bool), P)
    gg = np.pad(g[y0:y1, x0:x1], P, mode="edge")
    d = gg - np.pad(model[y0:y1, x0:x1], P, mode="edge")
    H, W = y1 - y0, x1 - x0
    c = (slice(P, P + H), slice(P, P + W))
    v = gg[c]
    add = np.zeros((H, W), bool)
    for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1)):
        for a in range(1, K + 1):
            for b in range(1, K + 2 - a):
                sa = (slice(P - a * dy, P - a * dy + H), slice(P - a * dx, P - a * dx + W))
                sb = (slice(P + b * dy, P + b * dy + H), slice(P + b * dx, P + b * dx + W))
                ends = f[sa] & f[sb] & (d[sa] * d[sb] < 0)
                lin = (gg[sa] * b + gg[sb] * a) / (a + b)
                add |= ends & (np.abs(v - lin) <= tol)
    out = fg.copy()
    out[y0:y1, x0:x1] |= (add & ~f[c]).view(np.uint8)
    return out


def flatten(image: np.ndarray, noise_trim: bool = False, outline: bool = False, gaps: bool = False,
            rim: bool = False, ring_grow: bool = False, unmix: bool = False, rim_edge: bool = False,
            edge_fit: bool = False) -> np.ndarray:
    """The frame with the wall set to 0 and the hand's grey kept (uint8 (H, W), or the same
    3-channel layout as given); ``noise_trim``, ``outline``, ``gaps``: :func:`hand_mask`'s; ``rim``:
    the outline pixels' grey by :func:`_unmix_rim`; ``rim_edge``: by :func:`.wall_rim.unmix_edge`
    instead (``rim`` then unused); ``unmix``: on a noisy frame the outline's grey by
    :func:`handmimic.vision.wall_unmix.unmix` (after ``rim``); ``edge_fit``: on a noisy frame the edge
    band's grey by :func:`handmimic.vision.wall_edge.edge_fit` (last)."""
    rim_edge = bool(rim_edge)
    rim = bool(rim) or rim_edge
    g = image if image.ndim == 2 else np.ascontiguousarray(image[..., 0])
    wall = model = None
    from handmimic.vision import fastedge
    handed = fastedge.enabled()  # (session 18: the wall model and raw sigma from the mask's own, made once)
    need_wall = unmix or edge_fit  # (both act on noisy frames only, with the wall model)
    if need_wall and not handed:  # (noisy frames only: the unblurred frame's robust sigma, as hand_mask measures it)
        from handmimic.vision.segment import wall_model_u8
        wall = wall_model_u8(g)
        if fastwall.robust_std_int(g[::4, ::4].astype(np.int32) - wall[::4, ::4].astype(np.int32)) <= HOLE_SIGMA:
            wall = None
    if fastwall.enabled():
        out, mb, box, model, raw_sd = fastwall.flatten_grey(g, noise_trim, outline=outline, gaps=gaps,
                                                            ring_grow=ring_grow, parts=True)
        if not handed:
            model = None
        elif need_wall:
            if raw_sd is None:
                raw_sd = fastwall.robust_std_int(g[::4, ::4].astype(np.int32) - model[::4, ::4].astype(np.int32))
            wall = model if raw_sd > HOLE_SIGMA else None
        if rim or wall is not None:
            m = np.zeros(g.shape, bool)
            if mb is not None:
                m[box] = mb
    else:
        m = hand_mask(g, noise_trim, outline=outline, gaps=gaps, ring_grow=ring_grow)
        out = np.zeros_like(g)
        out[m] = g[m]
    if rim_edge:
        from handmimic.vision import wall_rim
        wall_rim.unmix_edge(out, m, g, model)
    elif rim:
        _unmix_rim(out, m, g)
    if wall is not None and unmix:
        from handmimic.vision import wall_unmix
        wall_unmix.unmix(out, m, g, wall)
    if wall is not None and edge_fit:
        from handmimic.vision import wall_edge
        wall_edge.edge_fit(out, m, g, wall)
    if image.ndim == 3:
        out = cv2.cvtColor(out, cv2.COLOR_GRAY2BGR)
    return out


def _unmix_rim(out: np.ndarray, m: np.ndarray, g: np.ndarray) -> None:
    """``PipelineConfig.grey_wall_rim``: the mask's outline pixels (8-adjacent to a pixel off it) in
    ``out`` given the grey the dark panel would show, in place. An antialiased outline pixel is
    ``a H + (1 - a) W`` (``a`` its coverage, ``H`` the hand's grey, ``W`` the wall's) where the dark
    render has ``a H``: kept as it is it brightens the outline by ``(1 - a) W`` (a fingertip's
    quarter-covered pixels: ~140 where the dark render has ~35), and the tracker put tips 1-3 px out
    on it. Here ``a`` = (g - W) / (H - W) with ``H`` the mean of the inside mask pixels around it (3x3)
    where ``|H - W| >= RIM_HMIN``, else (a rim at the wall's own grey: the ratio means nothing) from
    the 3x3 share of mask pixels ``s`` as ``(s - RIM_GEO[0]) / RIM_GEO[1]`` within [0.25, 1]; the
    pixel becomes ``g - (1 - a) W``. On the noise-free wall's outlines the mean error against the dark
    render's grey 44 -> 22 levels (I s7, M s6, TIM s2, CH s3, MR s6, IR s0, every 10th frame)."""
    k3 = np.ones((3, 3), np.uint8)
    mu = m.view(np.uint8)
    rim = m & cv2.dilate((~m).view(np.uint8), k3, borderValue=0).astype(bool)
    b = mask_box(rim, 2)
    if b is None:
        return
    y0, y1, x0, x1 = b
    W = wall_model(g)[y0:y1, x0:x1]
    gf = g[y0:y1, x0:x1].astype(np.float32)
    r = rim[y0:y1, x0:x1]
    inner = (m[y0:y1, x0:x1] & ~r).astype(np.float32)
    s = cv2.boxFilter(gf * inner, -1, (3, 3), normalize=False)
    n = cv2.boxFilter(inner, -1, (3, 3), normalize=False)
    H = np.where(n > 0, s / np.maximum(n, 1e-6), gf)
    share = cv2.boxFilter(mu[y0:y1, x0:x1].astype(np.float32), -1, (3, 3))
    den = H - W
    ok = np.abs(den) >= RIM_HMIN
    a = np.where(ok, np.clip((gf - W) / np.where(ok, den, 1.0), 0.05, 1.0),
                 np.clip((share - RIM_GEO[0]) / RIM_GEO[1], 0.25, 1.0))
    v = np.clip(np.round(gf - (1.0 - a) * W), 0, 255).astype(np.uint8)
    o = out[y0:y1, x0:x1]
    o[r] = v[r]


class Flattener:
    """One view's: the first frame given decides (:func:`decide`), later frames are flattened
    when it said so and returned as they are otherwise. ``acted``: whether it acts; ``noise_trim``
    (``PipelineConfig.grey_wall_noise_trim``), ``outline``, ``gaps``, ``rim``, ``ring_grow``, ``unmix``
    (``PipelineConfig.grey_wall_unmix``), ``rim_edge``, ``edge_fit`` (``PipelineConfig.grey_wall_edge_fit``):
    :func:`flatten`'s; ``clean_edge``
    (``PipelineConfig.grey_wall_clean_edge``): outline, gaps and rim_edge on when the first frame is
    noise-free (:func:`handmimic.vision.wall_rim.noise_free`)."""

    def __init__(self, noise_trim: bool = False, outline: bool = False, gaps: bool = False, rim: bool = False,
                 ring_grow: bool = False, unmix: bool = False, rim_edge: bool = False, clean_edge: bool = False,
                 edge_fit: bool = False):
        self.acted: bool | None = None
        self.rim_edge = bool(rim_edge)
        self.clean_edge = bool(clean_edge)  # (PipelineConfig.grey_wall_clean_edge: vision/wall_rim.noise_free)
        self.noise_trim = bool(noise_trim)
        self.outline = bool(outline)
        self.gaps = bool(gaps)
        self.rim = bool(rim)
        self.ring_grow = bool(ring_grow)
        self.unmix = bool(unmix)
        self.edge_fit = bool(edge_fit)

    def __call__(self, image):
        if image is None:
            return image
        if self.acted is None:
            self.acted = decide(image)
            if self.acted and self.clean_edge:
                from handmimic.vision import wall_rim
                if wall_rim.noise_free(image if image.ndim == 2 else np.ascontiguousarray(image[..., 0])):
                    self.outline = self.gaps = self.rim_edge = True
        return flatten(image, self.noise_trim, outline=self.outline, gaps=self.gaps, rim=self.rim,
                       ring_grow=self.ring_grow, unmix=self.unmix, rim_edge=self.rim_edge,
                       edge_fit=self.edge_fit) if self.acted else image
