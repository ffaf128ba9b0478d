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

The module keeps its state on the tracker (``tr._thumb``), dropped with the hand it was made
for.
"""

from __future__ import annotations

import math

import numpy as np

from handmimic.vision.extract import Candidate
from handmimic.vision.segment import feature_crop, hand_mask

__all__ = ["follow", "engaged", "cap_tips"]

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

    __slots__ = ("pos", "vel", "cost", "cand")

    def __init__(self, pos, vel, cost, cand=None):
        self.pos, self.vel, self.cost, self.cand = np.asarray(pos, float), np.asarray(vel, float), float(cost), cand


def cap_tips(tr, image, win, k: int = _PEAKS, min_score: float = _MIN_SCORE) -> list[Candidate]:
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
    m = hand_mask(image, tr.bg, win, hand.polarity) > 0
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
    cands = cap_tips(tr, image, win) if win[2] - win[0] >= 4 and win[3] - win[1] >= 4 else []
    for c in plain or []:
        if c.edge_found and not c.rim and not any(math.hypot(*(c.uv - q.uv)) < 0.3 * r for q in cands):
            cands.append(c)
    up = _up(tr)
    others = [preds[k] for k in ("index", "middle", "ring", "little") if not tr.finger_lost[k]]
    cands = [c for c in cands
             if float((c.uv - palm) @ up) <= _REACH * hand.palm_radius  # the fingers' own rims
             and not any(math.hypot(*(c.uv - q)) < _OTHER_R * r for q in others)]  # another's tip
    # each candidate extends the track it fits best; each track may coast
    gate, sig, sw = cfg.thumb_follow_gate_r * r, cfg.thumb_follow_sigma_r * r, cfg.thumb_follow_score_w
    new: list[_Hyp] = []
    for c in cands:
        s = c.score * (1.0 if c.rim else _PLAIN_W)
        best = None
        for h in hyps:
            d = float(math.hypot(*(c.uv - h.pos - h.vel)))
            if d > gate:
                continue
            cost = _DECAY * h.cost + (d / sig) ** 2 + sw * (_SCORE0 - s)
            if best is None or cost < best.cost:
                best = _Hyp(c.uv, _ALPHA * (c.uv - h.pos) + (1.0 - _ALPHA) * h.vel, cost, c)
        if best is not None:
            new.append(best)
    for h in hyps:
        new.append(_Hyp(h.pos + h.vel, _COAST_DECAY * h.vel, _DECAY * h.cost + _MISS))
    new.sort(key=lambda h: h.cost)
    kept: list[_Hyp] = []
    for h in new:  # the cheapest of tracks that met
        if all(math.hypot(*(h.pos - q.pos)) > 0.4 * r for q in kept):
            kept.append(h)
            if len(kept) >= cfg.thumb_follow_tracks:
                break
    # the cheapest track on the hand wins (a track off the hand mask would have the thumb lost
    # after off_hand_frames: the quick demo's right view, CH, then had no tip measured at all
    # and was lost); none on the hand: the generic step's answer stands
    top = next((h for h in kept if tr._on_hand(image, h.pos, r)), None)
    if top is None:
        st["hyps"] = []
        return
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
    for k in [k for k, q in proposals.items() if k != "thumb" and math.hypot(*(q.uv - c.uv)) < 0.5 * r]:
        proposals.pop(k)
    proposals["thumb"] = c
