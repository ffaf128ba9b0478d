"""Four extended long fingers named by the outline while the thumb lies across the palm
(``wall_open_labels_opposed_bump``; ``refined``, a colour wall segmented by saturation; reported
points only).

On the real video (a right hand before a plain grey wall) the hand opens from the thumb-to-ring
touch at 522-528: index, middle, ring and little stand extended while the thumb's tip still lies
over the palm, inside the hand's outline. :mod:`handmimic.vision.wall_open_labels` needs
five outline peaks (the thumb's among them) and gives nothing there; the tracker's own points are
wrong: the middle's filter on the ring finger's base (video 523-525, 30-90 px off), the ring's on
the wall, lost.

:func:`opposed_tips`: where :func:`handmimic.vision.wall_open_labels.open_tips` found no five-finger
outline, the same rays from the palm centre (``wall_open_labels_span`` either side of the
wrist-to-palm-centre direction) are searched for peaks of prominence ``wall_open_labels_opposed_bump``
tip radii (the middle's and index's touching tips stand 1.9 radii apart at 525, under the five-finger
rule's 2.5); peaks within 3 deg of the span's ends (the forearm's edge) are not fingers. Exactly four
must be left, at least ``wall_open_labels_gap`` of the open hand's mean finger spacing apart, each
climbed end (as ``open_tips``) at least ``wall_open_labels_reach`` of its finger's open reach out
(the little's: ``wall_open_labels_reach_little`` where set), named index..little in the open hand's
chirality; and the thumb's reported point must lie across the palm: its distance from the palm centre
under ``wall_open_labels_opposed_reach`` of the outline's reach on its own ray (a thumb at the outline
would make a fifth peak; at 525 it lies at 0.75 of it, beyond the index's angle) and at least
``wall_open_labels_opposed_clear`` tip radii from every named tip (frame 249: the thumb extended, its
reported point 2.8 radii below its own tip, whose peak with index, middle and ring made the four,
every label shifted by one finger; the accepted frames of the video from frame 0 lie 4.3-12.4 radii
off: a prior set on that one frame), and the first gap (index to middle) at most
``wall_open_labels_opposed_first_gap`` of the open hand's mean spacing: where the extended thumb's
peak passed for the index (its reported point wrong, on the palm: frames 249, 282, 333, 477 from
frame 0; 172, 176, 383, 576 from frame 7) that gap was 1.96-4.69 spacings, the open thumb-index
gap; on the accepted frames (16-31 the thumb folded, 429-431, 525) 0.54-1.46. Index..ring are then reported
as :func:`handmimic.vision.wall_open_labels.relabel` does (a reported point within
``wall_open_labels_near`` tip radii of the tip, else the tip), none where two names end within a tip
radius of one point (the noisy variant's 507: the index's tip split into two peaks, the middle named
on the index's point); the thumb keeps its point.

Only the reported points change: the filters keep what they hold, so the tracker's path is the same
with the key on or off; on a dark background or a grey wall (every synthetic render) it never runs
(the tracker's hook is behind ``_sat_wall``, as ``wall_open_labels``'): a scan of 20 grey-wall
sequences of /tmp/pool_wall and 20 dark ones of /tmp/pool (2455 left views, session 19) called
``opposed_tips`` and ``open_tips`` 0 times.

Measured (``benchmarks/bench_tracker.py --real VIDEO --variants``' 8 variants; session 19's harness,
one process a configuration), all four / pairs / order-swapped / flex-wrong / lost frames, with
``wall_open_labels_reach_little`` 0.6, key 0 -> 1.5 (on):

=========  ==============================  ==============================
variant    0                               1.5
=========  ==============================  ==============================
s0         97.1 / 76.2 /  3 / 50 /  18     equal
s3         87.7 / 71.8 / 11 / 50 /  76     equal
s7         96.1 / 78.0 / 14 / 39 /  24     equal
s11        91.5 / 69.8 /  8 / 48 /  52     equal
s15        80.2 / 68.3 / 10 / 46 / 120     equal
n8s0       86.5 / 66.8 /  9 / 32 /  84     86.5 / 67.3 /  9 / 32 /  84
n8s5       95.0 / 62.7 / 21 / 56 /  31     equal
r360       87.9 / 74.1 /  5 / 41 /  75     equal
=========  ==============================  ==============================

It acts on video 15-31 (the thumb folded across the palm: the ring's and middle's points from their
middle phalanx onto their tips) and 428-431 (the ring's filter on the wall or the palm: onto the
ring's tip; n8s0's pair flags 428-430 gone) in most variants; looked at on s0 20-24 and 429-430, s7
21 and 428, r360 428, n8s0 507 (before the one-point rule). Not reached: the lost frames 523-525
(three peaks at 523-524, the middle's tip a shoulder of the index's; at 525 four, but the little's
end at 0.56 of its open reach).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.signal import find_peaks

from handmimic.vision import wall_open_labels as wol

LONG4 = ("index", "middle", "ring", "little")


def opposed_tips(tr, image, palm: np.ndarray, wrist: np.ndarray, thumb) -> dict[str, np.ndarray] | None:
    """index..little -> (2,) px, their tips on the outline while the thumb (``thumb``: its reported
    point, px) lies across the palm, or None (see the module docstring)."""
    cfg, hand = tr.cfg, tr.hand
    if thumb is None or cfg.wall_open_labels_opposed_bump <= 0:
        return None
    r = hand.radius
    sp, sense = wol.open_spacing(hand)
    if sp < 1.0:
        return None
    prof = wol.outline_profile(tr, image, palm, wrist)
    if prof is None:
        return None
    angs, centre, reach, m, (x0, y0), _ = prof
    sm = reach.copy()
    sm[1:-1] = np.median(np.stack([reach[:-2], reach[1:-1], reach[2:]]), axis=0)
    peaks, _ = find_peaks(np.concatenate([[0.0], sm, [0.0]]), prominence=cfg.wall_open_labels_opposed_bump * r)
    peaks = peaks - 1
    half = cfg.wall_open_labels_span
    peaks = [int(j) for j in peaks if abs(float(angs[j])) < half - 3.0]  # not the forearm's edge
    if len(peaks) != 4:
        return None
    pk_ang = angs[peaks]
    if float(np.min(np.diff(pk_ang))) < cfg.wall_open_labels_gap * sp:
        return None
    # the thumb across the palm: its point well inside the outline on its own ray (a thumb at
    # the outline would be a fifth peak)
    t = np.asarray(thumb, float) - np.asarray(palm, float)
    ta = wol._wrap(math.degrees(math.atan2(t[1], t[0])) - centre)
    if abs(ta) > half:
        return None
    jt = int(np.argmin(np.abs(angs - ta)))
    if float(np.hypot(*t)) > cfg.wall_open_labels_opposed_reach * float(sm[jt]):
        return None
    order = LONG4 if sense > 0 else LONG4[::-1]
    gaps = np.diff(pk_ang) if sense > 0 else np.diff(pk_ang)[::-1]  # index-middle, middle-ring, ring-little
    if float(gaps[0]) > cfg.wall_open_labels_opposed_first_gap * sp:
        return None  # as wide as the open hand's thumb-index gap: the first peak is the thumb's
    th = np.radians(angs + centre)
    c = np.array([palm[0] - x0, palm[1] - y0])
    out = {}
    for name, j in zip(order, peaks):
        tip = wol.peak_tip(tr, name, float(reach[j]), float(th[j]), m, c)
        if tip is None:
            return None  # a folded finger's knuckle, not an extended tip
        out[name] = tip + np.array([x0, y0], float)
        if float(np.linalg.norm(out[name] - np.asarray(thumb, float))) < cfg.wall_open_labels_opposed_clear * r:
            return None  # the thumb's point by this peak's tip: the peak is the thumb's own
    return {k: out[k] for k in LONG4}

