"""``extract_crop``'s steps 2-3 after the peaks (peak positions, :func:`extract.group_peaks`, the
groups' filter) in one compiled call (speed, session 16; the same groups).

``Extractor.extract_crop`` (~22 calls a frame) made a :class:`~handmimic.vision.extract.Peak` for each
of its ~10-60 response peaks and grouped them in Python (a greedy nearest-seed loop with
``math.hypot``), then kept at most ``max_candidates`` groups. Here the positions and the grouping run
compiled on the peak rows of :func:`fastmatch._peaks`, and Peaks are made only for the kept groups'
members, in the order ``group_peaks`` appends them:

* the positions ``x0 + (x + half + 0.5) / sx - 0.5`` in float64, the same operations in the same
  order (numba does not contract to fused multiply-adds);
* the peaks' order: a stable sort on the negated score (``sorted(key=-score)``);
* the group sums (the ranking's tie-break) added in the members' order from 0, as ``sum`` does;
* the ranking ``(-len, -sum)`` by a stable insertion sort.

numba's ``math.hypot`` (the C library's) and Python's differ in the last bit on ~0.6 % of pairs
(measured: 11703 of 2M), so a distance that decides a comparison (a seed nearer than the best so
far, or than ``dist``) within a relative 1e-12 of the other side is a near tie: the call returns
None and ``group_peaks`` runs as before (both hypots lie within an ulp or so of the true distance,
so outside such a tie the two comparisons agree). ``_ON`` switches it (``speed16``).
"""

from __future__ import annotations

import math

import numpy as np

from handmimic._numba import HAVE_NUMBA, jit
from handmimic.vision import fastmatch

_ON = [True]  # extract_crop takes group_fused (tests and bench_lockstep switch it off)
_LISTS = [True]  # groups' tail reads Python lists (speed19 "group_lists"; off: the NumPy-indexed loop)
_TIE = 1e-12  # relative: a deciding distance this close to the other side falls back to group_peaks


def enabled() -> bool:
    return HAVE_NUMBA and _ON[0] and fastmatch.enabled()


def _group(rows, x0, y0, half, sx, sy, dist, tie):
    """(ok, u, v, order, grp, gorder, glen): the peaks' positions, their processing order, each
    processed peak's group, the groups ranked, their sizes; ok False on a near tie."""
    n = rows.shape[0]
    u = np.empty(n)
    v = np.empty(n)
    for i in range(n):
        u[i] = x0 + (rows[i, 0] + half + 0.5) / sx - 0.5
        v[i] = y0 + (rows[i, 1] + half + 0.5) / sy - 0.5
    order = np.argsort(-rows[:, 2], kind="mergesort")
    nt = 1
    for i in range(n):
        t = int(rows[i, 3])
        if t + 1 > nt:
            nt = t + 1
    su = np.empty(n)
    sv = np.empty(n)
    used = np.zeros((n, nt), np.bool_)
    glen = np.zeros(n, np.int64)
    gsum = np.zeros(n)
    grp = np.empty(n, np.int64)
    ng = 0
    ok = True
    for k in range(n):
        i = order[k]
        pu, pv, pt = u[i], v[i], int(rows[i, 3])
        best, bd = -1, dist
        for gi in range(ng):
            if used[gi, pt]:
                continue
            d = math.hypot(pu - su[gi], pv - sv[gi])
            if abs(d - bd) <= tie * max(d, bd):
                ok = False
            if d < bd:
                best, bd = gi, d
        if best < 0:
            best = ng
            su[ng], sv[ng] = pu, pv
            ng += 1
        grp[k] = best
        used[best, pt] = True
        glen[best] += 1
        gsum[best] += rows[i, 2]
    gorder = np.arange(ng)
    for a in range(1, ng):  # stable insertion sort on (-len, -sum)
        g = gorder[a]
        b = a - 1
        while b >= 0:
            h = gorder[b]
            if -glen[g] < -glen[h] or (-glen[g] == -glen[h] and -gsum[g] < -gsum[h]):
                gorder[b + 1] = h
                b -= 1
            else:
                break
        gorder[b + 1] = g
    return ok, u, v, order, grp, gorder, glen[:ng]


_group = jit(_group)


def groups(rows: np.ndarray, origin, half: int, sx: float, sy: float, dist: float, min_size: int, max_groups: int,
           peak_cls):
    """``group_peaks`` of the peaks of ``rows`` (``fastmatch._peaks``' (x, y, score, t) rows) after
    ``extract_crop``'s filter (``min_size`` points or more, a template other than the circle among
    them) and cut to ``max_groups``: a list of lists of ``peak_cls``; None on a near tie."""
    x0, y0 = origin
    if rows.shape[0] == 0:
        return []
    ok, u, v, order, grp, gorder, glen = _group(rows, float(x0), float(y0), float(half), float(sx), float(sy),
                                                float(dist), _TIE)
    if not ok:
        return None
    out = []
    members = None
    if _LISTS[0]:
        # (speed, session 19) the same groups from Python lists: NumPy's float64 / int64 items are the
        # same Python floats / ints that float() / int() of each indexed element give, without the
        # per-item NumPy scalar indexing (~40 % of this function's own time)
        gl, tl = glen.tolist(), rows[:, 3].tolist()
        for g in gorder.tolist():
            if gl[g] < min_size:
                continue
            if members is None:
                members = [[] for _ in range(len(gl))]
                for k, gi in zip(order.tolist(), grp.tolist()):
                    members[gi].append(k)
                ul, vl, sl = u.tolist(), v.tolist(), rows[:, 2].tolist()
            idx = members[g]
            if not any(tl[i] > 0 for i in idx):
                continue
            out.append([peak_cls(ul[i], vl[i], sl[i], int(tl[i])) for i in idx])
            if len(out) >= max_groups:
                break
        return out
    for g in gorder.tolist():
        if glen[g] < min_size:
            continue
        if members is None:
            members = [[] for _ in range(glen.size)]
            for k, gi in enumerate(grp.tolist()):
                members[gi].append(int(order[k]))
        idx = members[g]
        if not any(rows[i, 3] > 0 for i in idx):
            continue
        out.append([peak_cls(float(u[i]), float(v[i]), float(rows[i, 2]), int(rows[i, 3])) for i in idx])
        if len(out) >= max_groups:
            break
    return out


def warm() -> None:
    """Compile (or load) the kernel before the first frame."""
    if HAVE_NUMBA:
        _group(np.array([[1.0, 1.0, 0.9, 1.0], [2.0, 1.0, 0.8, 2.0]]), 0.0, 0.0, 3.0, 1.0, 1.0, 5.0, _TIE)
