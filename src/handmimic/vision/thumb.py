"""The thumb folding across the palm (``refined``, beyond the paper): its own tip search.

Over the palm the thumb's tip cap is as bright as the palm around it; its only mark is the
dark shading rim of its outline, found by half-ring templates on the rims' black-hat
(:meth:`~handmimic.vision.extract.Extractor.rim_tips`). The generic step of
:class:`~handmimic.vision.tracker.FingertipTracker` looks for those rims in the thumb's Kalman
window and lets the data association choose; measured on T seed 0 (left view) this lost the
tip within 2 frames of the swing across the palm and never found it again:

* the window, sized by the filter's innovation covariance and centred on the prediction,
  left the true cap within half a template of its border (a rim peak can only lie a
  template's half-size inside the window), so the true cap (rim score 0.47, the best in a
  window centred on it) was not even a candidate once the point had slid 30 px down;
* the association took whichever candidate was nearest the prediction among the palm's
  other rims (the thumb's own proximal outline, the crease) and plain candidates placed
  off the turning tip.

:func:`follow` replaces the association's answer for the thumb while its window lies on the
hand (``thumb_follow``): rims are searched in a window of their own, wide enough for the
swing, and the one nearest the prediction within a gate wins; no rim within the gate: the
thumb coasts rather than take a plain candidate far off. The module keeps its state on the
tracker (``tr._thumb``).
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from handmimic.vision.extract import Candidate
from handmimic.vision.segment import feature_crop, hand_mask

__all__ = ["follow", "engaged", "cap_tips"]


def _x(cfg, key, default):
    return cfg.extra.get(key, default) if cfg.extra else default


class _Hyp:
    """One track of the thumb's tip over the palm: its last point px, velocity px/frame, the
    decayed sum of its costs, and the candidate it took this frame (None: it coasted)."""

    __slots__ = ("pos", "vel", "cost", "cand")

    def __init__(self, pos, vel, cost, cand=None):
        self.pos, self.vel, self.cost, self.cand = np.asarray(pos, float), np.asarray(vel, float), float(cost), cand


def _seg_dist(c: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance px of point ``c`` from the segment ``a``-``b``."""
    ab = b - a
    L2 = float(ab @ ab)
    t = 0.0 if L2 < 1e-9 else float(np.clip((c - a) @ ab / L2, 0.0, 1.0))
    return float(math.hypot(*(c - a - t * ab)))


def cap_tips(tr, image, win, k: int = 8, min_score: float = 0.3) -> list[Candidate]:
    """The thumb's cap outlines in window ``win`` (x0, y0, x1, y1 px): the half-ring search of
    :meth:`~handmimic.vision.extract.Extractor.rim_tips` (its templates), on a black-hat made
    for a cap lying over the hand: the background is filled with the hand's bright level first
    (``tf_mask``) and the black-hat is clipped at ``tf_clip`` of the set-up contrast. Without
    both, the background between the fingers (black-hat ~100 grey levels) outweighed the cap's
    faint outline (5-20) in every normalized correlation around it. Measured over frames
    27-54, window centred within a tip radius of the true cap: the best peak on the cap
    (within 0.4 radii) T s0 right 4 -> 24 of 28, s1 left 2 -> 35 of 44, s1 right 3 -> 40 of
    44, s2 left 3 -> 24 of 26, TI s0 right 1 -> 25 of 29 (unchanged: T s0 left 25-26 of 28)."""
    cfg, hand = tr.cfg, tr.hand
    ex = tr.extractor
    half, bank = ex.rim_bank()
    r = hand.radius
    if win[3] - win[1] < 2 * half + 2 or win[2] - win[0] < 2 * half + 2:
        return []
    crop = feature_crop(image, tr.bg, win).astype(np.float32)
    if hand.polarity < 0:
        crop = 255.0 - crop
    if _x(cfg, "tf_mask", True):
        m = hand_mask(image, tr.bg, win, hand.polarity) > 0
        if m.shape == crop.shape and m.any():
            crop = np.where(m, crop, np.float32(np.percentile(crop[m], 90)))
    crop = cv2.GaussianBlur(crop, (0, 0), max(0.8, 0.1 * r))
    ks = max(3, int(round(0.6 * r)) | 1)
    bh = cv2.morphologyEx(crop, cv2.MORPH_BLACKHAT, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (ks, ks)))
    clip = _x(cfg, "tf_clip", 0.05)
    if clip > 0:
        bh = np.minimum(bh, np.float32(clip * hand.contrast))
    resps = np.stack([cv2.matchTemplate(bh, t, cv2.TM_CCOEFF_NORMED) for _, t in bank])
    resp = resps.max(axis=0)
    out: list[Candidate] = []
    sup = max(1, int(round(r)))
    work = resp.copy()
    for _ in range(k):
        _, mx, _, loc = cv2.minMaxLoc(work)
        if mx < min_score:
            break
        x, y = loc
        work[max(0, y - sup):y + sup + 1, max(0, x - sup):x + sup + 1] = -1.0
        d = bank[int(resps[:, y, x].argmax())][0].copy()
        uv = np.array([win[0] + x + half, win[1] + y + half], float)
        if 0 < x < resp.shape[1] - 1 and 0 < y < resp.shape[0] - 1:
            uv += _subpx(resp, y, x)
        out.append(Candidate(uv=uv, direction=d, score=float(mx), count=3, radius=r, centroid=uv.copy(),
                             edge_found=True, strength=0.0, refined=True, rim=True))
    return out


def _subpx(resp: np.ndarray, i: int, j: int) -> np.ndarray:
    """Sub-pixel offset (du, dv) of the peak at row ``i``, column ``j`` (parabolas)."""
    def par(a, b, c):
        den = a - 2.0 * b + c
        return float(np.clip(0.5 * (a - c) / den, -0.5, 0.5)) if den < 0 else 0.0
    return np.array([par(resp[i, j - 1], resp[i, j], resp[i, j + 1]), par(resp[i - 1, j], resp[i, j], resp[i + 1, j])])


def follow(tr, image, preds: dict, vel: dict, palm: np.ndarray, proposals: dict[str, Candidate],
           on_hand_frac: float | None, plain: list[Candidate] | None = None) -> None:
    """The thumb's candidate while its window lies on the hand (in place on ``proposals``; may
    move the thumb filter's prediction onto the winning track).

    A few tracks of the tip are kept from frame to frame (a causal multiple-hypothesis
    search): each frame every rim (and plain) candidate extends the track it fits best, a
    candidate fits a track when it lies within ``tf_gate_r`` tip radii of the segment from the
    track's last point to that point plus ``tf_ahead`` times its velocity (the tip keeps on or
    slows down as it reaches the palm); a track's cost is the decayed sum of its squared misses
    and of its candidates' lack of score; a track may also coast a frame at a price. The
    cheapest track gives the thumb's point.

    ``preds``: each point's prediction px; ``vel``: each filter's velocity px/frame before
    the prediction; ``palm``: the predicted palm centre px; ``on_hand_frac``: the fraction of
    the thumb's Kalman window on the hand (None: no window); ``plain``: the thumb window's
    plain candidates."""
    cfg, hand = tr.cfg, tr.hand
    r = hand.radius
    st = getattr(tr, "_thumb", None)
    if st is None or st.get("hand") is not hand:
        st = tr._thumb = {"hand": hand, "hyps": []}
    engaged = bool(st["hyps"]) and on_hand_frac is not None and on_hand_frac > _x(cfg, "tf_keep_fill", 0.2) \
        and tr._on_hand(image, st["hyps"][0].pos, r)
    if tr.finger_lost["thumb"] or on_hand_frac is None or (on_hand_frac <= cfg.thumb_rim_fill and not engaged):
        st["hyps"] = []
        st["prev"] = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        return
    kf = tr.filters["thumb"]
    hyps: list[_Hyp] = st["hyps"]
    if not hyps:
        v0 = vel["thumb"]
        hyps = [_Hyp(preds["thumb"] - v0, v0, 0.0)]
    ahead = _x(cfg, "tf_ahead", 1.2)
    speed = max(float(math.hypot(*h.vel)) for h in hyps)
    ends = np.array([h.pos + ahead * h.vel for h in hyps] + [h.pos for h in hyps])
    half = _x(cfg, "tf_win_r", 3.5) * r
    h_, w_ = tr._shape
    win = (int(max(0, ends[:, 0].min() - half)), int(max(0, ends[:, 1].min() - half)),
           int(min(w_, ends[:, 0].max() + half + 1)), int(min(h_, ends[:, 1].max() + half + 1)))
    cands: list[Candidate] = []
    if win[2] - win[0] >= 4 and win[3] - win[1] >= 4:
        crop = feature_crop(image, tr.bg, win)
        if _x(cfg, "tf_det", "cap") == "cap":
            cands = cap_tips(tr, image, win, k=_x(cfg, "tf_k", 12), min_score=_x(cfg, "tf_score", 0.3))
        else:
            cands = tr.extractor.rim_tips(crop, (win[0], win[1]), _x(cfg, "tf_score", 0.33), k=_x(cfg, "tf_k", 12))
    pw = _x(cfg, "tf_plain_w", 0.6)
    for c in plain or []:
        if c.edge_found and not c.rim and not any(math.hypot(*(c.uv - q.uv)) < 0.3 * r for q in cands):
            cands.append(c)
    up = tr_up(tr)
    others = [preds[k] for k in ("index", "middle", "ring", "little") if not tr.finger_lost[k]]
    reach = _x(cfg, "tf_reach", 2.0) * hand.palm_radius
    ok = []
    for c in cands:
        if float((c.uv - palm) @ up) > reach:
            continue  # far above the palm: the fingers' own rims
        if any(math.hypot(*(c.uv - q)) < _x(cfg, "tf_other_r", 1.0) * r for q in others):
            continue  # another finger's tip
        ok.append(c)
    gate = _x(cfg, "tf_gate_r", 1.5) * r
    sig = _x(cfg, "tf_sigma_r", 0.5) * r
    sw, s0 = _x(cfg, "tf_score_w", 5.0), _x(cfg, "tf_score0", 0.5)
    lam = _x(cfg, "tf_decay", 0.8)
    miss = _x(cfg, "tf_miss", 3.0)
    # motion energy: the thumb is what moves over a still palm, and its tip fastest; the
    # palm's rims (finger bases, creases) do not change from frame to frame
    grey = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    prev = st.get("prev")
    st["prev"] = grey
    mot = {}
    wm = _x(cfg, "tf_motion_w", 3.0)
    if wm > 0 and prev is not None and prev.shape == grey.shape and ok:
        q = max(1, int(0.5 * r))
        for i, c in enumerate(ok):
            x, y = int(round(c.uv[0])), int(round(c.uv[1]))
            a_ = grey[max(0, y - q):y + q + 1, max(0, x - q):x + q + 1].astype(np.float32)
            b_ = prev[max(0, y - q):y + q + 1, max(0, x - q):x + q + 1].astype(np.float32)
            mot[i] = float(np.abs(a_ - b_).mean()) if a_.size else 0.0
        top_m = max(mot.values())
        floor = _x(cfg, "tf_motion_floor", 0.05) * hand.contrast
        mot = {i: (m / top_m if top_m > floor else 0.0) for i, m in mot.items()}
    new: list[_Hyp] = []
    mode = _x(cfg, "tf_mode", "cv")
    alpha = _x(cfg, "tf_alpha", 0.5)
    b0, b1 = _x(cfg, "tf_b0", 0.5), _x(cfg, "tf_b1", 1.1)
    for i, c in enumerate(ok):
        s = c.score * (1.0 if c.rim else pw)
        best = None
        for h in hyps:
            if mode == "seg":
                d = _seg_dist(c.uv, h.pos, h.pos + ahead * h.vel)
            elif mode == "damp":
                d = _seg_dist(c.uv, h.pos + b0 * h.vel, h.pos + b1 * h.vel)
            else:
                d = float(math.hypot(*(c.uv - h.pos - h.vel)))
            if d > gate:
                continue
            cost = lam * h.cost + (d / sig) ** 2 + sw * (s0 - s) - wm * mot.get(i, 0.0)
            if best is None or cost < best.cost:
                v = c.uv - h.pos if mode == "seg" else alpha * (c.uv - h.pos) + (1.0 - alpha) * h.vel
                best = _Hyp(c.uv, v, cost, c)
        if best is not None:
            new.append(best)
    for h in hyps:  # each track may coast a frame
        cd = _x(cfg, "tf_coast_decay", 0.5) if mode == "seg" else _x(cfg, "tf_coast_decay", 0.8)
        new.append(_Hyp(h.pos + h.vel, cd * h.vel, lam * h.cost + miss))
    new.sort(key=lambda h: h.cost)
    kept: list[_Hyp] = []
    for h in new:
        if all(math.hypot(*(h.pos - q.pos)) > 0.4 * r for q in kept):
            kept.append(h)
        if len(kept) >= _x(cfg, "tf_tracks", 6):
            break
    m = kept[0].cost
    for h in kept:
        h.cost -= m
    st["hyps"] = kept
    top = kept[0]
    # the filter follows the winning track: its prediction is put on the track's, so that the
    # correction (or the coast) starts there
    x = kf.kf.statePre.copy()
    x[:2, 0] = (top.pos - (0.0 if top.cand is None else top.vel)).astype(np.float32)
    if top.cand is not None:
        x[:2, 0] = (top.pos).astype(np.float32)
    x[2:4, 0] = top.vel.astype(np.float32)
    kf.kf.statePre = x
    kf.kf.statePost = x.copy()
    if top.cand is None:
        proposals.pop("thumb", None)
        return
    c = top.cand
    for k in [k for k, q in proposals.items() if k != "thumb" and math.hypot(*(q.uv - c.uv)) < 0.5 * r]:
        proposals.pop(k)
    proposals["thumb"] = c

def engaged(tr) -> bool:
    """Is :func:`follow` tracking the thumb over the palm (it has tracks)?"""
    st = getattr(tr, "_thumb", None)
    return bool(st and st.get("hand") is tr.hand and st["hyps"])


def tr_up(tr) -> np.ndarray:
    """The hand's "up" (the middle finger's open-hand direction, turned with the hand), unit."""
    from handmimic.vision.tracker import _rot
    return _rot(tr.hand.directions["middle"], tr._turn_est)
