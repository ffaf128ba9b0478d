"""A fold's stillness confirmed on the median of its last ends (beyond the paper; session 16, offdef).

:meth:`FingertipTracker._fold_candidate` takes a folding finger's dark rounded end for its folded tip
once its fold search has found it ``fold_confirm`` frames IN A ROW, each within ``fold_still_r`` tip
radii of the previous frame's end (relative to the tracked knuckle point): the fold is over when the
end stops moving. Under the off-default renders' side light and noise one view's search finds the
true end on most frames but now and then a different end (the middle phalanx's shaded end, a shading
line) 1-1.5 radii away, or nothing; each such frame restarts the count, and the view never confirms
(session 15's class A; pool_off2 IMR s6, right view, middle, frames 36-43: the end found 1.7 3.7 9.5
0.9 6.0 4.8 12.5 4.7 px from the truth, jumps 2.5-12 px, the count never past 2; the left view folded
at 36 and the middle ended 50 mm off).

This test is the same stillness, robust to single outliers: over the last ``fold_still_n`` frames of
the plain fold search (not the settle or lost-finger searches), the ends found (relative to the
tracked point, as the old test) are at rest when at least ``fold_still_k`` of them, the current one
among them, lie within ``fold_still_med_r`` tip radii of their component-wise median. The tracker
asks it only where the old test has just restarted its count (this end not within ``fold_still_r``
of the last one): where the old test may still confirm on the next frames it is left to do so (on
pool_off2 3 of 5 over 5 frames, asked on every frame, acted in 83 of 119 sequences, mostly one or
two frames before the old test, and lost 11: the full runs flip at the criterion's edge). Only an
addition: where the old test confirms, nothing changes; the history is cleared at every
confirmation, and the settle and lost-finger searches leave it out. A confirmation here sets the
old state as after its own (``_fold_seen`` count ``fold_confirm``), so what follows (the settle
search) is the same as after an old confirmation.
"""

from __future__ import annotations

import math

import numpy as np


def note(tr, name: str, rel: np.ndarray | None) -> None:
    """Record this frame's plain-fold-search end of ``name`` (``rel``: relative to the tracked
    point; None: no end found, kept out)."""
    hist = tr.__dict__.setdefault("_fold_hist", {})
    h = hist.setdefault(name, [])
    if h and h[-1][0] >= tr.frame:  # a restart of the tracker's frame count, or a second call
        h.clear()
    if rel is not None:
        h.append((tr.frame, np.asarray(rel, float).copy()))
    n = tr.cfg.fold_still_n
    while h and h[0][0] <= tr.frame - n:
        h.pop(0)


def clear(tr, name: str) -> None:
    """Forget ``name``'s ends (a confirmation, either test)."""
    hist = getattr(tr, "_fold_hist", None)
    if hist is not None and name in hist:
        hist[name].clear()


def confirm(tr, name: str, rel: np.ndarray, r: float) -> bool:
    """Are ``name``'s last ``fold_still_n`` frames' ends at rest by the median test (module
    docstring)? ``rel`` is this frame's end (already :func:`note`-d), ``r`` the tip radius."""
    cfg = tr.cfg
    h = getattr(tr, "_fold_hist", {}).get(name) or []
    if len(h) < cfg.fold_still_k or h[-1][0] != tr.frame:
        return False
    pts = np.array([p for _, p in h])
    med = np.median(pts, axis=0)
    tol = cfg.fold_still_med_r * r
    d = np.hypot(*(pts - med).T)
    if float(math.hypot(*(np.asarray(rel, float) - med))) >= tol:
        return False  # this frame's end is an outlier: not the folded tip
    return int((d < tol).sum()) >= cfg.fold_still_k
