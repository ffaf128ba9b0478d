"""A folded tip reported a tip radius above its end line outside the fist (beyond the paper; session 13).

The fold search places a folded tip at the centre of the rounded end it finds (the extraction's cap,
about a tip radius inside the outline). On the last frames of the two-finger folds (IM IR MR TIM TIR TMR
TI TM, seeds 0-19, start tree dea14ef, 340 folded tips in views with fewer than three long fingers
folded) the renderer's tip lies at the tracked point when the first dark minimum of the grey profile
down the finger's axis (its end line on the palm) is under a tip radius below it (median 0.0 r), but
when that line lies 1.0-2.0 r below, the tip lies ~0.9 r above the line, i.e. below the point (tmin
1.2-1.4 r: the tip 0.41 r down; 1.4-1.7 r: 0.62 r): the cap found was the DIP's rounded back, the
distal phalanx's short foreshortened end below it. Such a point stereo-triangulates one phalanx high
and the IK fits the MCP 14-18 deg low (TIM s46, TIR s57, TMR s58).

:func:`apply` (``TrackerConfig.fold_end_r``, tip radii, 0 = off; the Pipeline calls it after
:mod:`fold_column` / :mod:`fold_distal`; ``refined``, dark background): for each of index, middle and
ring folded in a view where not all three are folded (the fist is :mod:`fold_distal`'s), when the
profile (:func:`fold_distal.profile`) shows its minimum over 0.2-2 r at ``fold_end_min_r`` to
``fold_end_r`` radii below the point, at least ``fold_end_dip`` grey levels darker than the point and
followed by a rise of ``fold_end_rise`` within one radius (an end line on the brighter palm), the
reported point moves to ``fold_end_inset`` radii above the line. Reported points only: the tracker's
filter keeps its state (the cap it follows), so the move is made again on each frame.
"""

from __future__ import annotations

import math

import numpy as np

from handmimic.vision.fold_distal import LONG, dark_fold_on, folded_profiles


def active(left_tr, right_tr) -> bool:
    """Is it on (``fold_end_r`` > 0, the fold search, dark background)?"""
    return dark_fold_on(left_tr, "fold_end_r")


def end_line(ts: np.ndarray, v: np.ndarray, r: float, lo_r: float, hi_r: float, dip: float,
             rise: float) -> float | None:
    """The end line's distance down the axis (px) from a profile (:func:`fold_distal.profile`: t px, grey),
    or None: the darkest level over 0.2-2 r (and up to ``hi_r``) lying at ``lo_r``..``hi_r`` r, at least
    ``dip`` below the point's level (median over -0.3..0.3 r) and followed within one radius by a level
    ``rise`` above it."""
    at = (ts >= -0.3 * r) & (ts <= 0.3 * r)
    w = (ts >= 0.2 * r) & (ts <= max(2.0, hi_r) * r)
    if not at.any() or not w.any():
        return None
    l0 = float(np.median(v[at]))
    i = int(np.flatnonzero(w)[np.argmin(v[w])])
    t, vm = float(ts[i]), float(v[i])
    if not lo_r * r <= t <= hi_r * r or vm > l0 - dip:
        return None
    after = v[(ts > t) & (ts <= t + r)]
    if not after.size or float(after.max()) < vm + rise:
        return None
    return t


def candidates(tr, res, img) -> dict[str, np.ndarray]:
    """The moves :func:`apply` would make in one view: name -> new point (px)."""
    out: dict[str, np.ndarray] = {}
    if tr is None or res is None or res.state != "tracking" or img is None or not res.points:
        return out
    if all(tr.folded.get(k) for k in LONG):
        return out  # the fist: fold_distal's
    cfg = tr.cfg
    r = tr.hand.radius
    for name, p, down, ts, v in folded_profiles(tr, res, img, max(2.0, cfg.fold_end_r) + 1.0):
        t = end_line(ts, v, r, cfg.fold_end_min_r, cfg.fold_end_r, cfg.fold_end_dip, cfg.fold_end_rise)
        if t is None:
            continue
        uv = np.asarray(p, float) + (t - cfg.fold_end_inset * r) * down
        if math.isfinite(uv[0]) and math.isfinite(uv[1]):
            out[name] = uv
    return out


def apply(left_tr, right_tr, left_res, right_res, images, rig=None) -> list[str]:
    """Move the reported folded tips onto the distal phalanx's end outside the fist (module docstring).
    ``images``: the (left, right) frames; ``rig``: for ``fold_end_epi_r`` (None: that check off). Returns
    the moved ``view:name``."""
    out: list[str] = []
    views = ((left_tr, left_res, images[0], "left"), (right_tr, right_res, images[1], "right"))
    moves = [candidates(tr, res, img) for tr, res, img, _ in views]
    if getattr(left_tr.cfg, "fold_end_both", False):
        # (fold_end_both) only a finger both views move: one view's move alone can bring a wrong other
        # view's point onto its epipolar line (TIR s11's ring, the right point 21.6 px off)
        both = set(moves[0]) & set(moves[1])
        moves = [{k: v for k, v in m.items() if k in both} for m in moves]
    epi_r = getattr(left_tr.cfg, "fold_end_epi_r", 0.0)
    if epi_r > 0 and rig is not None and left_res is not None and right_res is not None:
        # (fold_end_epi_r) no one-view move of a finger whose two views' points (before the move) lie
        # more than epi_r tip radii off each other's epipolar line: the move would make a pair the
        # matcher refused agree (TIR s11's ring: the right point on another surface, 21.6 px off)
        from handmimic.vision.fold_cross import _epi

        r = left_tr.hand.radius
        for i in (0, 1):
            for name in [k for k in moves[i] if k not in moves[1 - i]]:
                pl, pr = left_res.points.get(name), right_res.points.get(name)
                if pl is not None and pr is not None and _epi(rig, pl, pr) > epi_r * r:
                    del moves[i][name]
    for (tr, res, img, view), m in zip(views, moves):
        for name, uv in m.items():
            res.points[name] = (float(uv[0]), float(uv[1]))
            out.append(f"{view}:{name}")
    return out
