"""The thumb folding across the palm (``refined``, dark background, beyond the paper).

Over the palm the thumb's tip cap is as bright as the palm around it; its only mark is the
dark shading rim of its outline. The generic step of
:class:`~handmimic.vision.tracker.FingertipTracker` looks for such rims (``thumb_rim``) in the
thumb's Kalman window and lets the data association choose. Measured on T seed 0 (640x480,
dark background) that lost the tip within 2-4 frames of the swing across the palm (~20
px/frame) and never found it again (final thumb 32 / 62 px off in the left / right view):

* the rims' black-hat is dominated by the dark background between the fingers (~100 grey
  levels against 5-20 for the cap's outline), so in the right view the true cap was the best
  half-ring of a window centred on it in 4 of 28 frames;
* the association took whichever candidate lay nearest the prediction (the palm's other rims:
  finger bases, creases, the thumb's own proximal outline), and once off, the Kalman window
  (centred on the wrong point, sized by its innovation covariance) left the true cap within a
  template's half-size of its border, where no peak can lie.

:func:`follow` (``thumb_follow``) replaces the association's answer for the thumb while its
window lies on the hand:

1. :func:`cap_tips`: the half-rings of :meth:`Extractor.rim_tips
   <handmimic.vision.extract.Extractor.rim_tips>`, on a black-hat with the background filled
   with the hand's bright level and clipped at ``thumb_follow_clip`` of the set-up contrast
   (the true cap the best half-ring: T s0 right 4 -> 24 of 28 frames, s1 left 2 -> 35 of 44,
   s1 right 3 -> 40 of 44, s2 left 3 -> 24 of 26, TI s0 right 1 -> 25 of 29), in a window of
   its own around all tracks' predictions (``thumb_follow_window_r``);
2. a causal multiple-hypothesis search: up to ``thumb_follow_tracks`` tracks of the tip are
   kept from frame to frame; each candidate extends the track whose constant-velocity
   prediction it fits best (within ``thumb_follow_gate_r`` tip radii); a track's cost is the
   decayed sum of its squared misses (in ``thumb_follow_sigma_r`` radii) and of its
   candidates' lack of score (``thumb_follow_score_w``); a track may coast a frame at a price
   (a cap missed for a frame, or hidden); the cheapest track gives the thumb's point, and the
   thumb's filter is put on it.

Tried and dropped (measured on 16 thumb sequences x 2 views, thumb final <= 3 px): the tracks'
gate as the segment from the last point to one velocity ahead (the tip slowing down as it
reaches the palm) 10 against 12 of 32 for the plain constant-velocity gate; a bonus for motion
energy (the frame difference at the candidate: a still palm's rims do not change) 10 of 32
against 12 without; the cap test of the thumb's body behind the cap (``thumb_rim_side_frac``:
the palm's false rims had side outlines as strong as the true caps' here); engaging the search
earlier (window 20 or 35 % on the hand instead of ``thumb_rim_fill``) 10 and 12 of 32; a
preference for candidates farther from the wrist (the thumb's own joints and proximal outline
lie nearer its base) 11 and 9 of 54 views against 13 of 54.

Still lost (measured, the 9 thumb movements x seeds 0-2): a tip hidden behind a folded finger
(TR: under the ring's middle phalanx; TI seeds 1-2: behind the folding index) -- the tracks
coast and lose it to the occluder's outline; the thumb over the folded fingers of TIMR and CH.

Tried and dropped in a second round (measured with the same 27 sequences x 2 views: the
thumb's final 2-D point within 3 / 8 / 15 px in 13 / 20 / 21 of 54 views before; the failures
it aimed at are ambiguous in one view: the true track coasts under the covering finger or ties
with a detected track on the occluder's edge or on the thumb's own body, 2-5 radii away, with
half-ring scores alike, 0.46-0.53; in TR s1 the two lie on the same image row, so that the
epipolar line would not separate them either):

* a price for the winner's jump, ``w (d / r)^2`` for a track d px from where the last winner
  was heading, or with d scaled by r + the winner's speed, capped at 4 or 8, or measured from
  the winner's last measured point with the scale growing with the frames since: 9-11 of 54
  within 3 px (TR s1 left 27.9 -> 8.2 px, but TI s2 left 4.6 -> 81 px and TIM s1 right 1.1 ->
  31.6 px: a winner coasting on after the tip was missed kept its place); weight 4, d scaled
  by r + speed, capped at 8, on the 9 thumb movements x 3 (``bench movements``): 25.9 ->
  18.5 % (TR 0 -> 33 %, but TM 67 -> 0 %, TIR 33 -> 0 %); the same only while the winner
  moves slower than 0.6 radii per frame (a tip come to rest under a finger): 14.8 %;
* a price for a track's cap turning between frames (the rim bank's 8 directions): 9-11;
* a bonus for the last winner's own extensions (0.5 / 1.5): 13 / 12 (20 / 18 within 8 px);
* a price for a cap not facing the way its track moves (a moving tip leads its finger; of the
  caps within 0.5 radii of the truth on tracks faster than 0.3 radii per frame 3 % face more
  than 120 degrees away from the motion, of those beyond 1.5 radii 38 %): weight 1: 12 / 21 /
  23 of 54 within 3 / 8 / 15 px, but the 9 thumb movements x 3 (``bench movements``) 25.9 ->
  14.8 % (TM 67 -> 33 %, TIR and TMR 33 -> 0 %);
* a lost thumb looked for again over the palm (the best cap within 1.5 palm radii, score >=
  0.5 / 0.6): the three views that end without a thumb point (TI s1, TIMR s1, TIR s2 left) got
  one 20-65 px off / none;
* the search on a wall (the real video): all four tips 66.3 -> 70.5 %, but thumb order swaps
  23 -> 48 frames (frames 475-505: the track held on the lower palm with the thumb stretched
  out), and it never engaged where it was meant to (frames 13-34: the thumb's window is 13-31 %
  on the hand, under ``thumb_rim_fill``, and the thumb is lost at frame 15).

On a colour wall (the real video) :func:`wall_fold` (``wall_thumb_fold``) looks for the lost
thumb resting across the palm instead (measured numbers in its docstring).

The module keeps its state on the tracker (``tr._thumb``, ``tr._wall_thumb``), dropped with the
hand it was made for.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from handmimic.vision.extract import Candidate, _cand_copy
from handmimic.vision import fastdist, fastmask, still_skip, thumb_column
from handmimic.vision.segment import feature_crop, hand_mask

__all__ = ["follow", "engaged", "cap_tips", "wall_fold", "stereo_pick"]

# fixed parts of the track search (measured once on T/TI/TM seeds 0-2, not tuned further)
_SCORE0 = 0.5  # a half-ring score of this costs nothing; each 0.1 below costs 0.1 x score_w
_DECAY = 0.8  # a track's past costs fade by this per frame (a wrong track can be left)
_MISS = 3.0  # the cost of a coasted frame
_ALPHA = 0.5  # a track's velocity: this much of the last step, the rest its old velocity
_COAST_DECAY = 0.8  # a coasting track's velocity is slowed by this per frame
_PLAIN_W = 0.6  # a plain candidate's template score counts this much (it is placed off a cap
# lying partly over the hand)
_OTHER_R = 1.0  # no candidate within this many tip radii of another finger's prediction
_REACH = 2.0  # ... nor more than this many palm radii above the palm centre (the fingers' rims)
_KEEP_FILL = 0.2  # once tracking, go on while this much of the Kalman window is on the hand
_MIN_SCORE = 0.3  # the least half-ring score of a candidate
_PEAKS = 12  # the most candidates per frame


class _Hyp:
    """One track of the thumb's tip: its last point px, velocity px/frame, the decayed sum of
    its costs, and the candidate it took this frame (None: it coasted)."""

    __slots__ = ("pos", "vel", "cost", "cand", "lead")

    def __init__(self, pos, vel, cost, cand=None, lead=False):
        self.pos, self.vel, self.cost, self.cand = np.asarray(pos, float), np.asarray(vel, float), float(cost), cand
        self.lead = lead  # (thumb_follow_keep) extends last frame's winning track


_MEMO = [False]  # cap_tips' exact reuse on an unchanged window (vision/speed21.py ``caps_memo``; off: see there)
_MEMO_N = 4  # searches remembered per tracker (thumb.follow's window, the re-find trigger's, ...)


def cap_tips(tr, image, win, k: int = _PEAKS, min_score: float = _MIN_SCORE) -> list[Candidate]:
    """:func:`_cap_tips`; on the dark background with ``caps_memo`` on (speed, session 21,
    :mod:`handmimic.vision.speed21`) a search the tracker ran before on the same window of the same
    pixels, with the same extractor, background, hand contrast and polarity, clip, ``k`` and
    ``min_score``, is not run again (from its third time on): its candidates are handed out again
    (copies). Exact by
    construction: the search reads nothing else (``feature_crop`` and ``hand_mask_bool`` read the
    window's pixels and the background's threshold; ``rim_tips`` the extractor's radius, polarity and
    half-ring bank); the window's pixels are compared in full (its bytes), only when the rest
    of the key matches (a held hand: the same window of an unchanged image, 13-15 % of the calls on
    /tmp/pool TIMR CH TMR OH TIM TIR)."""
    if _MEMO[0] and getattr(tr.bg, "kind", None) == "dark":
        return _cap_tips_memo(tr, image, win, k, min_score)
    return _cap_tips(tr, image, win, k, min_score)


def _cap_tips_memo(tr, image, win, k, min_score) -> list[Candidate]:
    """:func:`cap_tips`' reuse (see there): the last ``_MEMO_N`` windows of tracker ``tr``, each
    remembered by its bytes at its first search and its candidates (copies) at its second (copying
    every search's 20 candidates would cost ~0.15 ms a call)."""
    cfg, hand, ext, bg = tr.cfg, tr.hand, tr.extractor, tr.bg
    x0, y0, x1, y1 = win
    g = image[y0:y1, x0:x1]
    key = (tuple(win), k, min_score, float(bg.threshold), hand.polarity, float(cfg.thumb_follow_clip * hand.contrast),
           ext.radius, ext.polarity, ext.min_contrast, image.ndim, image.dtype.str, g.shape)
    memo = tr.__dict__.get("_cap_memo")
    if memo is None:
        memo = tr._cap_memo = []
    b = g.tobytes()
    for e in memo:
        if e[0] == key and e[1] is ext and e[2] is bg and e[3] == b:
            if e[4] is not None:
                return [_cand_copy(c) for c in e[4]]
            cands = _cap_tips(tr, image, win, k, min_score)
            e[4] = [_cand_copy(c) for c in cands]
            return cands
    cands = _cap_tips(tr, image, win, k, min_score)
    memo.insert(0, [key, ext, bg, b, None])
    del memo[_MEMO_N:]
    return cands


def _cap_tips(tr, image, win, k: int = _PEAKS, min_score: float = _MIN_SCORE) -> list[Candidate]:
    """The thumb's cap outlines in window ``win`` (x0, y0, x1, y1 px; x1/y1 exclusive) of
    ``image``, best first: :meth:`Extractor.rim_tips
    <handmimic.vision.extract.Extractor.rim_tips>` made for a cap lying over the hand, on the
    black-hat with the background filled with the hand's bright level (the dark gaps between
    the fingers are no rims) and clipped at ``thumb_follow_clip`` of the set-up contrast (no
    strong edge outweighs the cap's faint outline), without its weak-rim test, correlated by
    cv2.matchTemplate (the FFT responses, equal to ~1e-6, flipped TIM s0's right view 3.4 ->
    20 px). Candidates (``rim=True``) at the ring's centre (the tip's centre), at least a tip
    radius apart, scores >= ``min_score``, at most ``k``."""
    cfg, hand = tr.cfg, tr.hand
    m = fastmask.hand_mask_bool(image, tr.bg, win, hand.polarity)
    return tr.extractor.rim_tips(feature_crop(image, tr.bg, win), win[:2], min_score, k, mask=m,
                                 clip=cfg.thumb_follow_clip * hand.contrast, rim_test=False, batched=False)


def engaged(tr) -> bool:
    """Is :func:`follow` tracking the thumb over the palm (it holds tracks)?"""
    st = getattr(tr, "_thumb", None)
    return bool(st and st.get("hand") is tr.hand and st["hyps"])


def _up(tr) -> np.ndarray:
    """The hand's "up" (the middle finger's open-hand direction, turned with the hand), unit."""
    from handmimic.vision.tracker import _rot
    return _rot(tr.hand.directions["middle"], tr._turn_est)


def follow(tr, image, preds: dict, vel: dict, palm: np.ndarray, proposals: dict[str, Candidate],
           on_hand_frac: float | None, plain: list[Candidate] | None = None) -> None:
    """The thumb's candidate while its window lies on the hand (see the module docstring).

    In place: ``proposals["thumb"]`` becomes the winning track's candidate (popped when the
    track coasts; another finger's proposal on the same spot is dropped), and the thumb's
    filter's prediction is moved onto the track, so that the correction (or the coast) starts
    there. ``tr``: the :class:`~handmimic.vision.tracker.FingertipTracker`; ``preds``: each
    point's prediction px; ``vel``: each filter's velocity px/frame before the prediction;
    ``palm``: the predicted palm centre px; ``on_hand_frac``: the fraction of the thumb's
    Kalman window on the hand (None: no window); ``plain``: the thumb window's plain
    (template) candidates. Starts when more than ``thumb_rim_fill`` of the window is on the
    hand, goes on while the winning track's point is on the hand mask."""
    cfg, hand = tr.cfg, tr.hand
    r = hand.radius
    st = getattr(tr, "_thumb", None)
    if st is None or st.get("hand") is not hand:
        st = tr._thumb = {"hand": hand, "hyps": []}
    going = (bool(st["hyps"]) and on_hand_frac is not None and on_hand_frac > _KEEP_FILL
             and tr._on_hand(image, st["hyps"][0].pos, r))
    if tr.finger_lost["thumb"] or on_hand_frac is None or (on_hand_frac <= cfg.thumb_rim_fill and not going):
        st["hyps"] = []
        return
    kf = tr.filters["thumb"]
    hyps: list[_Hyp] = st["hyps"] or [_Hyp(preds["thumb"] - vel["thumb"], vel["thumb"], 0.0)]
    # candidates: the caps in one window over all tracks' predictions, and the plain ones
    ends = np.array([h.pos + h.vel for h in hyps] + [h.pos for h in hyps])
    half = cfg.thumb_follow_window_r * r
    H, W = tr._shape
    win = (int(max(0, ends[:, 0].min() - half)), int(max(0, ends[:, 1].min() - half)),
           int(min(W, ends[:, 0].max() + half + 1)), int(min(H, ends[:, 1].max() + half + 1)))
    cands = (still_skip.caps(tr, image, win)  # (still_reuse_grey)
             if win[2] - win[0] >= 4 and win[3] - win[1] >= 4 else [])
    for c in plain or []:
        if c.edge_found and not c.rim and not any(fastdist.dist(c.uv, q.uv) < 0.3 * r for q in cands):
            cands.append(c)
    up = _up(tr)
    if cfg.thumb_follow_birth is not None:
        cands = _birth_cands(tr, image, palm, cands)
        hist = st.setdefault("hist", [])  # the last frames (grey), for the births' arrival test
        hist.append(image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY))
        del hist[:-(cfg.thumb_follow_birth_frames + 1)]
    others = [preds[k] for k in ("index", "middle", "ring", "little") if not tr.finger_lost[k]]
    cands = [c for c in cands
             if float((c.uv - palm) @ up) <= _REACH * hand.palm_radius  # the fingers' own rims
             and not any(fastdist.dist(c.uv, q) < _OTHER_R * r for q in others)]  # another's tip
    if cfg.thumb_follow_column_r > 0:  # nor on a long finger's own column (thumb_column.py)
        cands = thumb_column.keep_off_columns(tr, cands, preds)
    # each candidate extends the track it fits best; each track may coast
    gate, sig, sw = cfg.thumb_follow_gate_r * r, cfg.thumb_follow_sigma_r * r, cfg.thumb_follow_score_w
    new: list[_Hyp] = []
    for c in cands:
        s = c.score * (1.0 if c.rim else _PLAIN_W)
        best = None
        for h in hyps:
            d = float(fastdist.dist3(c.uv, h.pos, h.vel))
            if d > gate:
                continue
            cost = _DECAY * h.cost + (d / sig) ** 2 + sw * (_SCORE0 - s)
            if best is None or cost < best.cost:
                best = _Hyp(c.uv, _ALPHA * (c.uv - h.pos) + (1.0 - _ALPHA) * h.vel, cost, c, h.lead)
        if best is not None:
            new.append(best)
    for h in hyps:
        new.append(_Hyp(h.pos + h.vel, _COAST_DECAY * h.vel, _DECAY * h.cost + _MISS, None, h.lead))
    crossed = ((tr.folded.get("index") and tr.folded.get("middle")) if cfg.thumb_follow_birth_both
               else (tr.folded.get("index") or tr.folded.get("middle")))
    if cfg.thumb_follow_birth is not None and crossed and not tr.folded.get("ring"):
        new += _births(tr, image, palm, up, cands, hyps, gate)
    new.sort(key=lambda h: h.cost)
    kept: list[_Hyp] = []
    for h in new:  # the cheapest of tracks that met
        if all(fastdist.dist(h.pos, q.pos) > 0.4 * r for q in kept):
            kept.append(h)
            if len(kept) >= cfg.thumb_follow_tracks:
                break
    # the cheapest track on the hand wins (a track off the hand mask would have the thumb lost
    # after off_hand_frames: the quick demo's right view, CH, then had no tip measured at all
    # and was lost); none on the hand: the generic step's answer stands
    top = next((h for h in kept if tr._on_hand(image, h.pos, r)), None)
    st["cands"] = cands  # (for stereo_pick)
    if top is None:
        st["hyps"] = []
        return
    if cfg.thumb_follow_keep > 0 and not top.lead:  # last frame's winner kept unless clearly beaten
        inc = next((h for h in kept if h.lead and h.cand is not None and tr._on_hand(image, h.pos, r)), None)
        if inc is not None and inc.cost <= top.cost + cfg.thumb_follow_keep:
            top = inc
    for h in kept:
        h.lead = h is top
    kept.remove(top)
    kept.insert(0, top)
    low = top.cost
    for h in kept:
        h.cost -= low
    st["hyps"] = kept
    x = kf.kf.statePre.copy()
    x[:2, 0] = top.pos.astype(np.float32)
    x[2:4, 0] = top.vel.astype(np.float32)
    kf.kf.statePre = x
    kf.kf.statePost = x.copy()
    if top.cand is None:
        proposals.pop("thumb", None)
        return
    c = top.cand
    for k in [k for k, q in proposals.items() if k != "thumb" and fastdist.dist(q.uv, c.uv) < 0.5 * r]:
        proposals.pop(k)
    proposals["thumb"] = c


def _birth_cands(tr, image, palm: np.ndarray, cands: list[Candidate]) -> list[Candidate]:
    """``cands`` and the caps over the palm (``thumb_follow_birth``): a window of
    ``thumb_follow_birth_r`` palm radii around the predicted palm centre ``palm`` px, so that
    a cap the tracks have left behind (or run ahead of) is still seen. Caps within 0.3 tip
    radii of one in ``cands`` are not added twice."""
    cfg, hand = tr.cfg, tr.hand
    r = hand.radius
    half = cfg.thumb_follow_birth_r * hand.palm_radius
    H, W = tr._shape
    win = (int(max(0, palm[0] - half)), int(max(0, palm[1] - half)),
           int(min(W, palm[0] + half + 1)), int(min(H, palm[1] + half + 1)))
    if win[2] - win[0] < 4 or win[3] - win[1] < 4:
        return cands
    out = list(cands)
    for c in cap_tips(tr, image, win, k=2 * _PEAKS):
        if not any(math.hypot(*(c.uv - q.uv)) < 0.3 * r for q in out):
            out.append(c)
    return out


def _births(tr, image, palm: np.ndarray, up: np.ndarray, cands: list[Candidate], hyps: list[_Hyp],
            gate: float) -> list[_Hyp]:
    """New tracks (``thumb_follow_birth``, session 7, off by default): each cap of ``cands``
    farther than ``gate`` px from every track's prediction starts a track at rest, costing
    ``thumb_follow_birth`` plus its lack of score (as an extension's). :func:`follow` asks for
    births only while the index or the middle is folded in this view and the ring is not (with
    the ring folded the thumb lies under the folded fingers: :mod:`handmimic.hand.thumb_hidden`).

    Why: without births a track lost in the crossing is never started again. TIM (tuning seeds
    3/9/10/11/17/18/19, both views): the cap goes unseen for 2-4 frames while the index and
    middle fold over its path, the tracks coast on and take the folded fingers' outlines
    (TIM s3 left: 5 radii off from frame 33 on, the true cap found at 0.1-0.4 radii in frames
    33-37 by a track-less candidate), and the thumb comes to rest, visible, at the ring's base.

    A birth must look like the thumb's tip come to rest over the palm (each test removed a class
    of wrong births, seen on TIM/T tuning seeds 0-19): its distance from the middle of wrist and
    palm centre in ``wall_thumb_fold_reach_min`` .. ``thumb_follow_birth_reach`` of the open
    hand's thumb reach (a thumb folded over the palm is flexed, its span shorter than the open
    thumb's; above 0.75 the folded index's knuckle won: 0.77-0.88 against the true 0.48-0.69),
    at least ``wall_thumb_fold_low`` palm radii above the palm centre, on the little finger's
    side of it by ``thumb_follow_birth_side`` palm radii (the thumb's own half holds its body's
    outline), with the hand mask all over the disc of ``thumb_follow_birth_inside`` tip radii,
    and the patch there changed by ``thumb_follow_birth_arrive`` grey levels (mean absolute)
    over ``thumb_follow_birth_frames`` frames (the thumb came there; a palm's crease did not).
    Measured numbers: the key's comment in :class:`~handmimic.vision.config.TrackerConfig`."""
    cfg, hand = tr.cfg, tr.hand
    r, R = hand.radius, hand.palm_radius
    sw = cfg.thumb_follow_score_w
    base = palm + 0.5 * tr._wrist_offset  # the middle of wrist and palm centre
    reach = float(np.linalg.norm(hand.tips["thumb"] - 0.5 * (hand.wrist + hand.palm_centre)))
    side = _little_side(tr, up)
    out = []
    for c in cands:
        if not all(math.hypot(*(c.uv - h.pos - h.vel)) > gate for h in hyps):
            continue
        d = float(np.linalg.norm(c.uv - base)) / max(reach, 1e-6)
        if not (cfg.wall_thumb_fold_reach_min <= d <= cfg.thumb_follow_birth_reach
                and float((c.uv - palm) @ up) >= cfg.wall_thumb_fold_low * R):
            continue
        if cfg.thumb_follow_birth_side is not None and float((c.uv - palm) @ side) < cfg.thumb_follow_birth_side * R:
            continue
        if not _inside(tr, image, c.uv, cfg.thumb_follow_birth_inside * r):
            continue
        hist = tr._thumb.get("hist") or []
        if cfg.thumb_follow_birth_arrive > 0:
            p0, p1 = (_patch(hist[0], c.uv, r), _patch(hist[-1], c.uv, r)) if len(hist) > 1 else (None, None)
            if p0 is None or p1 is None or float(np.abs(p1 - p0).mean()) < cfg.thumb_follow_birth_arrive:
                continue  # the same there frames ago: the palm's own outline, not the thumb come
        if True:
            s = c.score * (1.0 if c.rim else _PLAIN_W)
            out.append(_Hyp(c.uv, np.zeros(2), cfg.thumb_follow_birth + sw * (_SCORE0 - s), c))
    return out


def _little_side(tr, up: np.ndarray) -> np.ndarray:
    """The image direction across the palm toward the little finger (unit, normal to ``up``)."""
    from handmimic.vision.tracker import _rot
    hand = tr.hand
    side = np.array([-up[1], up[0]])
    if float((hand.tips["little"] - hand.tips["thumb"]) @ _rot(side, -tr._turn_est)) < 0:
        side = -side
    return side


def _inside(tr, image, uv: np.ndarray, r: float) -> bool:
    """Is the hand mask on all of the disc of one tip radius ``r`` around ``uv`` (a cap lying on
    the hand, not on its outline)?"""
    H, W = tr._shape
    h = int(math.ceil(r))
    x, y = int(round(uv[0])), int(round(uv[1]))
    if x - h < 0 or y - h < 0 or x + h + 1 > W or y + h + 1 > H:
        return False
    m = fastmask.hand_mask_bool(image, tr.bg, (x - h, y - h, x + h + 1, y + h + 1), tr.hand.polarity)
    yy, xx = np.mgrid[-h:h + 1, -h:h + 1]
    return bool(m[(xx * xx + yy * yy) <= r * r].all())


_EPI_SIG_R = 0.25  # stereo_pick: an epipolar miss of this many tip radii costs 1
_EPI_CAP = 9.0  # ... at most this much (a pair off the line, or at an impossible depth)
_EPI_GATE_R = 1.0  # the winners disagree beyond this many tip radii off the line
_DEPTH_NEAR, _DEPTH_FAR = 80.0, 60.0  # a pair's depth within this many mm before / behind the hand's


def stereo_pick(left_tr, right_tr, left_res, right_res, rig, ref_depth: float | None = None) -> bool:
    """Both views' thumb tracks made to agree (``refined``, ``thumb_follow_stereo``, dark background).

    :func:`follow` picks each view's track alone; where a finger folds over or beside the thumb
    one view's winner may sit on the occluder's outline while the other's is on the cap (TM s3
    frame 44: left 32.5 px off on the middle's edge, right 3.5 px, the two winners 17 px off each
    other's epipolar line). When both views are following the thumb and their winners lie more
    than ``_EPI_GATE_R`` radii off the epipolar line (or triangulate outside the hand's depth
    band around ``ref_depth``), each view's options -- its tracks (their costs) and this frame's
    candidates not on a track (the price of a new track) -- are paired with the other view's;
    a pair costs both options' costs plus its epipolar miss in ``_EPI_SIG_R`` radii, squared,
    capped at ``_EPI_CAP`` (also the price of a pair at an impossible depth). The cheapest pair
    becomes each view's winner; every option's cost becomes that of its cheapest pair less the
    best's (tracks with no partner in the other view fall behind). The trackers' thumb points,
    their filters and ``left_res`` / ``right_res`` are updated in place. Returns True when a
    view's winner changed.

    Off by default (session 6, measured with ``handmimic bench movements --sequences 20``,
    640x480, against 42c0576): TM 65 -> 25 %, TI 55 -> 60 %, TIM 15 -> 10 %, TIMR 15 -> 10 %.
    The folding finger's outline beside the hidden or half-hidden cap is itself a 3-D feature seen
    in both views: where one view was right (TM s3 frame 44: right 3.5 px, left 32.5 px, the true
    cap among neither view's tracks nor candidates in the left), the pick moved the right view onto
    the occluder's outline too (both 30 px off, 0.3 px off each other's line); epipolar agreement
    does not tell the cap from the occluder, only which pairs are consistent."""
    sl, sr = getattr(left_tr, "_thumb", None), getattr(right_tr, "_thumb", None)
    if not (engaged(left_tr) and engaged(right_tr)) or left_res is None or right_res is None:
        return False
    r = 0.5 * (left_tr.hand.radius + right_tr.hand.radius)
    sw = left_tr.cfg.thumb_follow_score_w

    def options(st):
        opts = [(h.pos, h.cost, h) for h in st["hyps"]]
        taken = [h.cand for h in st["hyps"] if h.cand is not None]
        for c in st.get("cands") or []:
            if any(c is t for t in taken) or any(math.hypot(*(c.uv - h.pos)) < 0.4 * r for h in st["hyps"]):
                continue
            s = c.score * (1.0 if c.rim else _PLAIN_W)
            opts.append((c.uv, _MISS + sw * (_SCORE0 - s), c))
        return opts

    ol, orr = options(sl), options(sr)
    ul = rig.undistort_points(np.array([o[0] for o in ol], float), "left")
    ur = rig.undistort_points(np.array([o[0] for o in orr], float), "right")
    lines = rig.epipolar_lines(ul, "right")  # (nl, 3), unit normals
    e = np.abs(lines[:, :2] @ ur.T + lines[:, 2:3])  # (nl, nr) px
    pen = np.minimum((e / (_EPI_SIG_R * r)) ** 2, _EPI_CAP)
    if ref_depth is not None:
        z = rig.triangulate(np.repeat(ul, len(ur), 0), np.tile(ur, (len(ul), 1)), distorted=False)[:, 2]
        bad = ((z < ref_depth - _DEPTH_NEAR) | (z > ref_depth + _DEPTH_FAR)).reshape(len(ul), len(ur))
        pen[bad] = _EPI_CAP
    else:
        bad = np.zeros_like(pen, bool)
    if e[0, 0] <= _EPI_GATE_R * r and not bad[0, 0]:
        return False
    tot = np.array([o[1] for o in ol])[:, None] + np.array([o[1] for o in orr])[None, :] + pen
    i, j = np.unravel_index(int(np.argmin(tot)), tot.shape)
    best = float(tot[i, j])
    changed = False
    for tr, res, st, opts, k, marg in ((left_tr, left_res, sl, ol, i, tot.min(1)), (right_tr, right_res, sr, orr, j, tot.min(0))):
        new = []
        for (uv, _c, o), m in zip(opts, marg):
            h = o if isinstance(o, _Hyp) else _Hyp(o.uv, np.zeros(2), 0.0, o)
            h.cost = float(m) - best
            new.append(h)
        top = new[k]
        rest = sorted((h for n, h in enumerate(new) if n != k), key=lambda h: h.cost)
        st["hyps"] = [top] + rest[:tr.cfg.thumb_follow_tracks - 1]
        if k == 0:
            continue
        changed = True
        kf = tr.filters["thumb"]
        x = kf.kf.statePost.copy()
        x[:2, 0] = top.pos.astype(np.float32)
        x[2:4, 0] = top.vel.astype(np.float32)
        kf.kf.statePost = x
        if res.points.get("thumb") is not None:
            res.points["thumb"] = (float(top.pos[0]), float(top.pos[1]))
        res.measured["thumb"] = top.cand is not None
    return changed


def wall_fold(tr, image, palm: np.ndarray) -> tuple[float, float] | None:
    """The lost thumb folded across the palm on a colour wall (``refined``, ``wall_thumb_fold``):
    the point reported for the thumb while its filter is lost, or None.

    On the real video (a right hand before a grey wall, frames 15-33) the thumb swings across
    the palm in 3 frames (~65 px/frame), its filter coasts in the air and it is lost; the
    generic lost search looks for it where the open hand had it only. Over the palm its cap's
    half-rings (:func:`cap_tips`) lie among the palm's creases and the thumb's own upper
    outline, with scores alike (0.44-0.53). The prior used: the thumb's tip lies within its
    reach around its base (``wall_thumb_fold_reach_min`` .. ``_max``: the distance from the middle of wrist and
    palm centre, over that of the open hand's thumb tip), between ``wall_thumb_fold_low`` and
    ``wall_thumb_fold_high`` palm radii above the palm centre, at least a tip radius inside the
    hand mask, and, of those, the farthest across the palm (toward the little finger's side: the
    end of the thumb's body, not its upper outline). Found in two frames running within a tip
    radius, the point is held (a folded thumb rests on the palm) and moved by the caps found
    within ``wall_thumb_fold_gate_r`` radii of it; without one for ``wall_thumb_fold_keep``
    frames it is dropped, or at once when the grey patch of 2 radii around it changes by more
    than ``wall_thumb_fold_change`` grey levels (mean absolute) since the last cap found there
    (the thumb swinging out, blurred: frames 31/32/33 27/37/51 against 2-15 while it rests).
    The thumb's filter stays lost (its generic search where the open hand had it goes on and
    ends the hold when it finds the thumb).

    The acquisition needs, besides: the cap facing across the palm (its direction on the
    little finger's side >= ``wall_thumb_fold_face``: the true tip 0.46-0.48, the lower palm's
    outline -0.94, a crease at the index pinch -0.72); no other finger lost or folded
    (``wall_thumb_fold_others``: in the pinches and touches of frames 311, 411-432, 451-476,
    561-571 the tip hides under the other finger and a crease of the palm was held, 2-4 radii
    off, adding 5-15 order-swap frames per start); and the thumb come there: the patch at the
    cap changed by >= ``wall_thumb_fold_arrive`` grey levels over the last
    ``wall_thumb_fold_arrive_frames`` frames (the folding thumb 42-47, a static crease held
    from start 3's frame 411: 24 then 11).

    Measured (``benchmarks/bench_tracker.py --real``, the video from frame 0, 1280x720): all
    four tips 79.1 -> 81.6 %, the thumb 96.8 -> 99.4 %, unflagged 71.7 -> 74.2 %, order swaps
    19 -> 19, flex-wrong 49 -> 49; from frame 3 72.5 -> 75.2 % (unflagged 65.2 -> 68.0, swaps
    18 -> 18), at 640x360 72.8 -> 75.4 % (65.7 -> 68.3, 14 -> 14); from frames 7, 11, 15 and
    with noise 8 (from 0 and 5) unchanged (the fold at frames 15-33 is not lost there, comes
    before the set-up, or its cap scores under ``wall_thumb_fold_score``). The three
    acquisition tests were set on this one video (no other real wall video here): priors, not
    measured on held-out footage. Without them (the reach, height, mask and farthest-across
    tests only) all four 76.1 % mean over the 8 variants against 73.4 %, but order swaps 26.9
    -> 32.4 frames per variant."""
    from handmimic.vision.tracker import _rot
    cfg, hand = tr.cfg, tr.hand
    r, R = hand.radius, hand.palm_radius
    st = getattr(tr, "_wall_thumb", None)
    if st is None or st.get("hand") is not hand:
        st = tr._wall_thumb = {"hand": hand, "held": None, "miss": 0, "seen": None}
    # the last few grey frames around the palm (the thumb's arrival), with their offsets
    H, W = tr._shape
    e = 2.0 * R + 3.0 * r
    x0, y0 = int(max(0, palm[0] - e)), int(max(0, palm[1] - e))
    x1, y1 = int(min(W, palm[0] + e + 1)), int(min(H, palm[1] + e + 1))
    hist = st.setdefault("hist", [])
    if x1 > x0 and y1 > y0:
        sub = image[y0:y1, x0:x1]
        hist.append((sub if sub.ndim == 2 else cv2.cvtColor(sub, cv2.COLOR_BGR2GRAY), np.array([x0, y0], float)))
    del hist[:-(cfg.wall_thumb_fold_arrive_frames + 1)]
    if not tr.finger_lost["thumb"]:
        st["held"], st["seen"] = None, None
        return None
    up = _rot(hand.directions["middle"], tr._turn_est)
    side = np.array([-up[1], up[0]])
    if float((hand.tips["little"] - hand.tips["thumb"]) @ _rot(side, -tr._turn_est)) < 0:
        side = -side  # toward the little finger's side
    wrist = palm + tr._wrist_offset
    base = 0.5 * (wrist + palm)
    reach = float(np.linalg.norm(hand.tips["thumb"] - 0.5 * (hand.wrist + hand.palm_centre)))
    if st["held"] is not None:
        c0 = st["held"]
        half = cfg.wall_thumb_fold_gate_r * r + r
    else:
        c0 = palm + 0.5 * R * up
        half = 2.0 * R
    win = (int(max(0, c0[0] - half)), int(max(0, c0[1] - half)),
           int(min(W, c0[0] + half + 1)), int(min(H, c0[1] + half + 1)))
    if win[2] - win[0] < 4 or win[3] - win[1] < 4:
        return None
    m = hand_mask(image, tr.bg, win, hand.polarity)
    inner = cv2.erode((m > 0).astype(np.uint8), np.ones((int(2 * r) + 1,) * 2, np.uint8)) > 0
    lo_r, hi_r = cfg.wall_thumb_fold_reach_min, cfg.wall_thumb_fold_reach_max
    ok = []
    for c in cap_tips(tr, image, win, k=20, min_score=cfg.wall_thumb_fold_score):
        u, v = int(c.uv[0]) - win[0], int(c.uv[1]) - win[1]
        if not (0 <= v < inner.shape[0] and 0 <= u < inner.shape[1] and inner[v, u]):
            continue
        d = float(np.linalg.norm(c.uv - base)) / max(reach, 1e-6)
        ht = float((c.uv - palm) @ up) / R
        if lo_r <= d <= hi_r and cfg.wall_thumb_fold_low <= ht <= cfg.wall_thumb_fold_high:
            ok.append(c)
    if st["held"] is not None:
        near = [c for c in ok if math.hypot(*(c.uv - st["held"])) <= cfg.wall_thumb_fold_gate_r * r]
        patch = _patch(image, st["held"], r)
        change = float(np.abs(patch - st["patch"]).mean()) if patch is not None and st.get("patch") is not None else 0.0
        if change > cfg.wall_thumb_fold_change:
            st["held"], st["seen"] = None, None  # the thumb moves off (motion blur): no longer resting
            return None
        if near:
            c = min(near, key=lambda q: math.hypot(*(q.uv - st["held"])))
            st["held"] = 0.5 * st["held"] + 0.5 * c.uv
            st["miss"] = 0
            st["patch"] = _patch(image, st["held"], r)
        else:
            st["miss"] += 1
            if st["miss"] > cfg.wall_thumb_fold_keep:
                st["held"], st["seen"] = None, None
                return None
        return float(st["held"][0]), float(st["held"][1])
    # a thumb folded across the palm points across it, toward the little finger's side, while the
    # other fingers stand (a finger lost or folded too: a pinch or a touch, its tip hidden)
    ok = [c for c in ok if float(c.direction @ side) >= cfg.wall_thumb_fold_face]
    if cfg.wall_thumb_fold_others and any(tr.finger_lost[k] or tr.folded[k] for k in ("index", "middle", "ring", "little")):
        ok = []
    if not ok:
        st["seen"] = None
        return None
    c = max(ok, key=lambda q: float(q.uv @ side))
    p0, p1 = (_patch(hist[0][0], c.uv - hist[0][1], r), _patch(hist[-1][0], c.uv - hist[-1][1], r)) if hist else (None, None)
    arrive = float(np.abs(p1 - p0).mean()) if p0 is not None and p1 is not None else 0.0
    if arrive < cfg.wall_thumb_fold_arrive:
        st["seen"] = None  # the same there frames ago: a crease of the palm, not the thumb come
        return None
    if st["seen"] is not None and math.hypot(*(c.uv - st["seen"])) <= r:
        st["held"], st["miss"], st["seen"] = c.uv.copy(), 0, None
        st["patch"] = _patch(image, st["held"], r)
        return float(c.uv[0]), float(c.uv[1])
    st["seen"] = c.uv.copy()
    return None


def _patch(image, uv, r: float):
    """The grey patch of 2 tip radii around ``uv`` (float32), or None at the image's border. A
    colour frame is converted on the patch only (the conversion is per pixel)."""
    h = int(round(2 * r))
    x, y = int(round(uv[0])), int(round(uv[1]))
    if x - h < 0 or y - h < 0 or x + h + 1 > image.shape[1] or y + h + 1 > image.shape[0]:
        return None
    g = image[y - h:y + h + 1, x - h:x + h + 1]
    return (g if g.ndim == 2 else cv2.cvtColor(g, cv2.COLOR_BGR2GRAY)).astype(np.float32)
