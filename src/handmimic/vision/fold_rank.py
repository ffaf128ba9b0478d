"""The fold ends of a view's long fingers assigned jointly (beyond the paper; session 17, foldrank).

Each view's tracker looks for a finger's folded tip alone (``FingertipTracker._fold_candidate``: the
lowest dark rounded end in a band below its knuckle, within ``fold_lateral_r`` radii of its axis line;
once folded, a settle search for a lower end below it). In the fist the neighbours' folded caps lie in
that band too, 2-2.7 tip radii apart across the hand, and the lower one wins: session 15's identity
class (a view's point nearest ANOTHER finger's joint) is 26 of the 52 failing folded long fingers of
CH/TMR/TIMR. Session 16 (:mod:`fold_taken`, off) refused an end on another FOLDED finger's point; the
refusal was right but the next end the search then took was often worse: a neighbour still folding
(not yet flagged, so no holder: TIMR s50 right, the ring onto the folding middle's tip) or the holder
itself wrong (CH s6). The ranking has to know every neighbour, folding ones included.

:func:`prepare` (``TrackerConfig.fold_rank_r`` > 0, ``refined``, dark background; called by
``_track_points`` before its fold searches): every fold search the frame will run (first find, lost,
settle: the same decisions as the loop that follows) is run first in a gathering mode that changes no
state and returns every end that passed the search's own tests, with its own ranking value (``dist``:
the lowest end in a band, the nearest to the expected place otherwise; the search's speed shortcut is
off then, so the expensive tests run on every end; its best end is the same). Each finger's choice by
its own ranking (its best end) is checked against the other fingers' choices: their best ends, or
where a finger searches nothing or finds nothing, the point it keeps (its prediction; every tracked
long finger, the little finger included, folded or still folding). Only where a chosen end lies within
``fold_rank_r`` tip radii of another finger's choice (a clash) does anything change: the fingers whose
ends clash are assigned jointly, each combination costing, in tip radii, ``fold_rank_col`` x each
changed finger's end's distance across from its own open-hand column (the set-up frame's tip and axis
turned with the hand and moved with the palm centre: :func:`handmimic.vision.fold_column.axis_line`) +
``fold_rank_regret`` x how much worse its own ranking puts it than its best end, + ``fold_rank_clash``
for each clash left; a folded finger's settle search may stay (its column there + ``fold_rank_stay``).
The real search then takes the end it was assigned (:func:`choose`; the search runs again, the same
ends come back). ``fold_rank_none`` (off) lets a first find take no end; ``fold_rank_exempt`` (off)
is fold_taken's column test on a kept point; ``fold_rank_thumb`` (off) counts a changed end on the
thumb's point as a clash.

Measured (``/tmp/s17/foldrank/reval.py``: render_eval plus the count of frames where it changed a
choice; against fd5e14f's verdicts; 1.5 with the defaults): tuning CH TMR TIMR 0-19 + 40-59 (120) 78 -> 78
(+CH s59, TIMR s9 s48; -CH s19, TIMR s50, TMR s16; acts in 49), the other fold movements' tuning seeds
TI TM TR IM IR MR TIM TIR IMR 0-19 + TIM TIR 40-59 (220) 193 = 193 (acts in 18: IM MR TIM IMR only; never in
TI TM TR IR TIR). Held-out 20-39 of the seven it acts in (CH TMR TIMR IM MR TIM IMR, 140) 103 -> 104 (+CH s37,
IM s27; -CH s39; acts in 53); off-default held-out pool_off 0-2 of the same seven (21) 12 -> 13 (+CH s2),
pool_off2 3-9 (49) 29 -> 28 (-TIM s3, index 16.2 mm, acted on 15 frames); wall 0-9 CH TMR TIMR (30) 17 = 17
(acts in 20: the grey wall's flattened frames count as dark). Off: it wins nothing net on tuning. Settings tried on the 120: with ``fold_rank_none`` 1.5
(regret 0.5) on CH 0-19 10 -> 7 (+3 -6; it acted on 20-34 frames of most CH sequences: a first find refused
keeps the finger from folding at all, CH s10's right middle, which base let fold onto the ring's tip and
fold_column then parted); regret 0.5, no stay, CH 0-19 10 -> 8 (+0 -2; CH s4's left ring moved from its tip,
6.6 px, onto the thumb, 30 px); regret 1.5, stay 2.0 with the exemption 78 -> 78 (+2 -2); with
``fold_rank_thumb`` 45 sequences run, equal.

What it cannot fix, from the decisions logged with the truth (``/tmp/s17/foldrank/dlog.py``, ``show.py``,
crops by ``crop.py``): TIMR s50's right ring (frame 41, png/timr50_r41.png) has its tracked point on the
middle's column before any fold, and its own folded tip is not among its ends at all: both its ends are
the index's and the middle's caps, and the assignment only swaps one wrong end for another (the loss);
CH s19: the little moved off the ring's tip onto its own (right, frame 34, 12.4 -> 1.5 px: right), then the
LOST right ring's search took the little's tip at frame 41 (no other end: kept as a clash), where base
had the little there and the ring found its own tip at frame 44; TMR s16's left middle's best end lies
between the middle's and the ring's tips (1.0 / 1.4 radii): the ring, on its own tip, was moved 5 px
off. The open-hand columns sit 1-1.5 radii off the folded tips in many views (CH s59's left ring's own
tip 1.7 radii from its column, 0.2 from the middle's), so the column is weak evidence of identity.
An offline re-run of the assignment on the base run's clash events (``rec.py`` + ``sim.py``: each
changed decision judged by the finger's own truth tip) rates most settings 4-8 right moves to one wrong
(first decisions per view-finger at the defaults: 48 nearer the finger's tip by half a radius, 6
farther), yet the verdicts do not follow: later effects (the fold flag, fold_column's pairs) decide.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

LONG4 = ("index", "middle", "ring", "little")
_MISSING = object()


def active(tracker) -> bool:
    """Is the joint assignment on (``fold_rank_r`` > 0, ``refined``, dark background)?"""
    return tracker.cfg.fold_rank_r > 0 and tracker._more_dark


def _across(tracker, k: str, uv, palm) -> float:
    from handmimic.vision.fold_column import axis_line

    p0, _, nrm = axis_line(tracker, k, palm)
    return abs(float((np.asarray(uv, float) - p0) @ nrm))


def _gather(tracker, image, name, pred, palm, lost, settle) -> list:
    """Every end ``name``'s fold search passes now, [(Candidate, dist)] best first (the search's own
    order: its first best is the end it would take); no tracker state changed."""
    seen = tracker._fold_seen.get(name, _MISSING)
    tracker._rank_gathering, tracker._rank_list = True, []
    try:
        tracker._fold_candidate(image, name, pred, palm, lost, settle)
    finally:
        tracker._rank_gathering = False
        if seen is _MISSING:
            tracker._fold_seen.pop(name, None)
        else:
            tracker._fold_seen[name] = seen
    return sorted(tracker._rank_list, key=lambda e: e[1])


def searches(tracker, windows) -> dict:
    """The fold searches ``_track_points``' loop will run this frame: name -> (lost, settle) (a folded
    finger's unfold test is not made here: where it fires, its settle search is not run after all)."""
    cfg = tracker.cfg
    out = {}
    for name in LONG4:
        if tracker.folded[name]:
            if (cfg.fold_settle_r > 0 and tracker._more
                    and (not cfg.fold_settle_frames
                         or tracker.frame - tracker._folded_at.get(name, -10**9) <= cfg.fold_settle_frames)):
                out[name] = (False, True)
            continue
        if tracker.finger_lost[name] and windows[name][2] <= windows[name][0]:
            continue
        out[name] = (bool(tracker.finger_lost[name] or tracker._coasting(name)), False)
    return out


def prepare(tracker, image, preds: dict, palm: np.ndarray, windows: dict) -> None:
    """Gather every fold search of this frame, and where two fingers' choices clash, assign their ends
    jointly: ``tracker._rank_force`` (name -> the end's uv, or None for no end) for the fingers whose
    assigned end differs from their own best; :func:`choose` applies it."""
    tracker._rank_force = {}
    lists = {n: _gather(tracker, image, n, preds[n], palm, lost, settle)
             for n, (lost, settle) in searches(tracker, windows).items()}
    tracker._rank_force = assign(tracker, lists, preds, palm)


def assign(tracker, lists: dict, preds: dict, palm: np.ndarray) -> dict:
    """The joint assignment (module docstring): ``lists`` name -> [(Candidate, dist)] best first for
    the fingers that search; returns name -> uv (or None) where it differs from each one's best."""
    cfg, r = tracker.cfg, tracker.hand.radius
    lim = cfg.fold_rank_r * r
    keep = {k: np.asarray(preds[k], float) for k in LONG4 if not tracker.finger_lost.get(k)}
    col: dict = {}

    def across(k, uv):
        key = (k, float(uv[0]), float(uv[1]))
        if key not in col:
            col[key] = _across(tracker, k, uv, palm) / r
        return col[key]

    thumb = None
    if cfg.fold_rank_thumb and "thumb" in preds and not tracker.finger_lost.get("thumb"):
        thumb = np.asarray(preds["thumb"], float)
    # each finger's own choice: (kind, point): ("end", uv) its best end; ("keep", uv) the point it keeps
    base = {}
    for k in LONG4:
        L = lists.get(k)
        if L:
            base[k] = ("end", np.asarray(L[0][0].uv, float))
        elif k in keep:
            base[k] = ("keep", keep[k])

    def clash(a, ca, b, cb) -> bool:
        (ka, pa), (kb, pb) = ca, cb
        if ka == "keep" and kb == "keep":
            return False  # two points kept: nothing this search chose
        if math.hypot(*(pa - pb)) >= lim:
            return False
        if cfg.fold_rank_exempt and ka == "end" and kb == "keep":
            return not across(a, pa) < across(b, pa)  # on its own column: the keeper is the intruder
        if cfg.fold_rank_exempt and ka == "keep" and kb == "end":
            return not across(b, pb) < across(a, pb)
        return True

    names = list(base)
    hot = set()
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            if clash(a, base[a], b, base[b]):
                hot.update(k for k in (a, b) if base[k][0] == "end")
    tracker._rank_hot = bool(hot)
    if not hot:
        return {}
    hot = sorted(hot, key=LONG4.index)
    fixed = {k: base[k] for k in names if k not in hot}
    opts = {}
    for k in hot:
        L = lists[k][:max(1, cfg.fold_rank_options)]
        d0 = L[0][1]
        wc = cfg.fold_rank_col
        o = [(wc * across(k, np.asarray(c.uv, float)) + cfg.fold_rank_regret * (d - d0) / r,
              ("end", np.asarray(c.uv, float))) for c, d in L]
        if tracker.folded.get(k) and k in keep:
            # a folded finger's settle search: no end = it stays where it is (its column there, plus fold_rank_stay)
            o.append((wc * across(k, keep[k]) + cfg.fold_rank_stay, ("keep", keep[k])))
        elif cfg.fold_rank_none > 0:
            o.append((cfg.fold_rank_none, ("keep", keep[k]) if k in keep else None))
        opts[k] = o
    best, bkey = None, None
    for combo in itertools.product(*(range(len(opts[k])) for k in hot)):
        ch = {k: opts[k][j][1] for k, j in zip(hot, combo)}
        pts = dict(fixed)
        pts.update({k: c for k, c in ch.items() if c is not None})
        ks = list(pts)
        n = sum(clash(a, pts[a], b, pts[b]) for i, a in enumerate(ks) for b in ks[i + 1:])
        if thumb is not None:  # (fold_rank_thumb) a changed end on the thumb's point is the thumb's
            n += sum(j != 0 and ch[k] is not None and ch[k][0] == "end" and math.hypot(*(ch[k][1] - thumb)) < lim
                     for k, j in zip(hot, combo))
        if n and cfg.fold_rank_clash <= 0:
            continue
        cost = sum(opts[k][j][0] for k, j in zip(hot, combo)) + cfg.fold_rank_clash * n
        key = (round(cost, 9), sum(j != 0 for j in combo))  # ties: the fewest changes
        if bkey is None or key < bkey:
            best, bkey = combo, key
    if best is None:
        return {}
    out = {}
    for k, j in zip(hot, best):
        if j == 0:
            continue
        c = opts[k][j][1]
        out[k] = None if c is None or c[0] == "keep" else c[1]
    tracker._rank_acts = getattr(tracker, "_rank_acts", 0) + bool(out)
    return out


def choose(tracker, name: str, passing: list, best):
    """The end ``name``'s real search takes: the one :func:`prepare` assigned it (``passing``: every end
    that passed, as gathered), None where it was assigned none, else its own ``best``."""
    force = getattr(tracker, "_rank_force", None) or {}
    if name not in force:
        return best
    uv = force[name]
    if uv is None:
        return None
    for c, _ in passing:
        if math.hypot(float(c.uv[0] - uv[0]), float(c.uv[1] - uv[1])) < 0.5:
            return c
    return best
