"""Fingers' identities on a colour wall (``refined``, ``wall_skin: sat``; beyond the paper).

On the real video (a right hand before a grey wall, bench_tracker --real) a finger lost
while folding is looked for where the open hand had it (§5), turned with the hand; when the
hand has moved or turned meanwhile, that place holds a neighbour's tip, and the lost finger
was re-acquired on the very tip another filter was tracking:

* frame 313, a thumb-index pinch: the index lost at 311, re-acquired at (715, 125) on the
  middle's tip, where the middle's filter was measured at (715, 124); after ``merge_frames``
  the merge rule dropped the middle, which was then re-acquired on the ring's tip, the ring's
  filter slid onto the palm: every finger shifted by one, the angular order kept (no check
  flagged it);
* frame 159: the ring lost at 153, re-acquired at (665, 203) on the little's tip, where the
  little's filter was at (665, 202); both coasted there together for 15 frames.

:func:`clear_lost` therefore keeps, in the data association, a lost finger off every candidate
within ``wall_reacquire_clear_r`` tip radii of another tracked finger's prediction (the little
finger's included: it is tracked as a known distractor), and :func:`clear_found` does the same
for the tips the fold search proposes for a lost finger. A finger whose filter holds a tip
keeps it; the lost one waits for a tip of its own (or for the open hand's restart).

A lost finger's candidate must also lie on the hand mask (``wall_reacquire_on_hand``): frames
58-78 there, the index folded, its window at the open hand's place held the wall panel's dark
top edge, 45 px above the folded finger with no skin within a tip radius; the index was
re-acquired there, lost after ``off_hand_frames`` and re-acquired again, 12 of those frames
"measured" (the flex-wrong frames of bench_tracker).

:func:`little_merge` (``wall_little_merge``) loses a reported tip that sat on the little's
filter for ``merge_frames`` frames (the tracker's merge rule pairs the reported tips only), and
:func:`merge_drop` (``wall_merge_recent``) makes the merge rule drop, of two merged filters,
the one re-acquired more recently.

All off by default (config.py has the numbers): they keep the wrong tips above off (null
instead), but over 8 variants of the real video (other start frames, noise, 640x360) the
tracker's path changes chaotically after the first difference and the frames with all four
tips and no flag (bench_tracker's pair checks included) fell 60.4 -> 58.8 % (clear_r 1.0,
better in 1 of 8).
"""

from __future__ import annotations

import numpy as np

from handmimic.vision.associate import BIG
from handmimic.vision.handinit import FIVE
from handmimic.vision.segment import hand_mask


def active(trk) -> bool:
    """Are the checks on (``refined`` on a colour wall segmented by saturation, and
    ``wall_reacquire_clear_r`` > 0)?"""
    return trk.cfg.wall_reacquire_clear_r > 0 and trk._sat_wall


def _held(trk, preds: dict, name: str) -> np.ndarray:
    """(K, 2) px: the predictions of the fingers other than ``name`` that are not lost."""
    pts = [preds[k] for k in FIVE if k != name and not trk.finger_lost.get(k, False)]
    return np.array(pts, float).reshape(-1, 2)


def clear_lost(trk, image, cost: np.ndarray, names, C: np.ndarray, preds: dict) -> None:
    """In place: ``cost[i, j]`` = BIG for a lost finger ``names[i]`` and a candidate ``C[j]``
    ((M, 2) px) within ``wall_reacquire_clear_r`` tip radii of another, tracked finger's
    prediction (``preds``: name -> (2,) px), and, with ``wall_reacquire_on_hand``, for one off
    the hand mask (less than a tenth of skin within a tip radius)."""
    r = trk.hand.radius
    lim = trk.cfg.wall_reacquire_clear_r * r
    off = None
    for i, name in enumerate(names):
        if not trk.finger_lost.get(name, False):
            continue
        if trk.cfg.wall_reacquire_on_hand and name != "thumb":
            if off is None:
                off = np.array([_skin_near(trk, image, c, r) < 0.1 for c in C], bool)
            cost[i, off] = BIG
        held = _held(trk, preds, name)
        if not len(held):
            continue
        d = np.linalg.norm(C[:, None, :] - held[None, :, :], axis=2).min(axis=1)
        cost[i, d < lim] = BIG


def _skin_near(trk, image, p: np.ndarray, r: float) -> float:
    """The skin fraction of the hand mask in a box of one tip radius around ``p`` (px)."""
    h, w = trk._shape
    q = max(1, int(round(r)))
    x, y = int(round(p[0])), int(round(p[1]))
    x0, y0, x1, y1 = max(0, x - q), max(0, y - q), min(w, x + q + 1), min(h, y + q + 1)
    if x1 <= x0 or y1 <= y0:
        return 0.0
    return float(hand_mask(image, trk.bg, (x0, y0, x1, y1), trk.hand.polarity).mean()) / 255.0


def clear_found(trk, found: dict, preds: dict) -> None:
    """In place: drop from ``found`` (name -> Candidate, e.g. the fold search's tips) a lost
    finger's candidate within ``wall_reacquire_clear_r`` tip radii of another, tracked
    finger's prediction."""
    lim = trk.cfg.wall_reacquire_clear_r * trk.hand.radius
    for name in [k for k in found if trk.finger_lost.get(k, False)]:
        held = _held(trk, preds, name)
        if len(held) and float(np.linalg.norm(held - found[name].uv[None, :], axis=1).min()) < lim:
            found.pop(name)


def little_merge(trk, pos: dict) -> bool:
    """``wall_little_merge`` (a colour wall segmented by saturation): a reported tip (thumb..ring)
    within ``merge_dist_r`` tip radii of the little's filter for ``merge_frames`` frames in a row
    is lost (the little finger being the known distractor: the merge rule of the tracker pairs
    the reported tips only, and on the real video the ring's filter sat on the little's tip,
    both coasting, for 15 frames, 159-173). ``pos``: name -> (2,) px, the filters' positions
    after this frame's correction. Returns whether a tip was dropped."""
    if not (trk.cfg.wall_little_merge and trk._sat_wall) or trk.finger_lost.get("little", False):
        if hasattr(trk, "_little_near"):
            trk._little_near = {}
        return False
    near = getattr(trk, "_little_near", {})
    lim = trk.cfg.merge_dist_r * trk.hand.radius
    dropped = False
    for k in ("thumb", "index", "middle", "ring"):
        if trk.finger_lost.get(k, False):
            near[k] = 0
            continue
        d = float(np.hypot(*(pos[k] - pos["little"])))
        near[k] = near.get(k, 0) + 1 if d < lim else 0
        if near[k] >= trk.cfg.merge_frames:
            trk.finger_lost[k] = True
            trk.folded[k] = False
            near[k] = 0
            dropped = True
    trk._little_near = near
    return dropped


RECENT_FRAMES = 30  # a re-acquisition this recent counts for merge_drop


def note_reacquired(trk, name: str) -> None:
    """Remember the frame a lost finger was re-acquired (for :func:`merge_drop`)."""
    if not hasattr(trk, "_reacquired") or trk.frame == 0:
        trk._reacquired = {}
    trk._reacquired[name] = trk.frame


def merge_drop(trk, a: str, b: str, drop: str) -> str:
    """``wall_merge_recent`` (a colour wall segmented by saturation): of two merged filters the one
    re-acquired more recently slid (it was re-acquired on the other's tip: the real video's
    frame 313, the lost index on the middle's tip; the tracker's rule, the longer without a
    candidate, dropped the middle); ``drop`` (the tracker's choice) where neither was
    re-acquired in the last RECENT_FRAMES frames."""
    if not (trk.cfg.wall_merge_recent and trk._sat_wall):
        return drop
    ra = getattr(trk, "_reacquired", {})
    recent = trk.frame - RECENT_FRAMES
    fa, fb = ra.get(a, -1), ra.get(b, -1)
    if max(fa, fb) < recent or fa == fb:
        return drop
    return a if fa > fb else b
