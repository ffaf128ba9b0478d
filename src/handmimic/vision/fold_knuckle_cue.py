"""A tracker-side cue for the folded long finger whose 2-D point in a view is its DIP knuckle, not its tip
(``PipelineConfig.fold_knuckle_cue``, session 18, knuckle helper): per view and folded finger, a logistic
model on what the trackers and the image say, naming the views that :attr:`HandSolver.knuckle_views`
takes (``IKConfig.fold_knuckle``, hand/fold_knuckle.py: those views' rays are fitted by the model's DIP).

Why. hand/fold_knuckle.py's head: the tracker's folded point sits on the DIP (its place along the
projected true DIP -> tip below 0.4) in ~12 % of the folded views; with the truth's views the fold
solves win +19 -0 on the dark tuning pool, with the IK's own classifier (``fold_knuckle_cls_p``) only
+6 -1. The IK sees its costs only; the trackers see the two points and the image.

Features (:data:`NAMES`, per finger f and view v, o the other view), all from one frame:

* ``epi``: the signed distance (px, at the view's focal length) of v's ray from the epipolar plane of
  o's ray, positive where v's point lies below (+v) the epipolar line of o's: a knuckle view and a tip
  view miss each other along the epipolar direction's normal (the knuckle stands above the curled tip);
  ``abs_epi`` its size; 0 without the other view;
* ``along`` / ``lat``: the point against the view's wrist point along / across the finger's set-up
  direction (the open hand's wrist -> tip, :attr:`OpenHand.directions`), in set-up hand scales
  (wrist -> middle tip); ``d_along``: ``along`` of v minus that of o (0 without o);
* ``fold_age``: frames since the view's tracker found the finger folded, over 30, clipped to 1;
* ``score`` / ``strength`` / ``inverted``: the candidate at the point (the closest within one tip radius;
  0 where none: the tip coasted);
* ``epi_raw`` / ``abs_epi_raw`` / ``raw_off``: :func:`raw_features` (the two trackers' own points: a
  both-view fold's right ray point is the stereo matcher's, on the left point's epipolar line, so ``epi``
  is 0 there);
* ``g_m2`` .. ``g_p2``: the grey level (mean of a disc of one tip radius) at the point moved by -2, -1,
  +1, +2 tip radii along the finger's set-up direction, minus the level at the point, over the set-up
  contrast (:attr:`OpenHand.contrast`; the level's sign by its polarity).

The model (:data:`_W`, fitted by ``benchmarks/bench_knuckle_cue.py fit``, Newton steps on the truth labels
of the folded views of the dark tuning pool's fold movements, seeds 0-4): p = 1 / (1 + exp(-(w . x + b)));
a view with p > ``fold_knuckle_cue`` is named.

Measured (session 18; ``bench_knuckle_cue.py record`` of the 11 fold movements CH TIMR TIM TMR TIR TI TM TR
IM IR MR, dark pool, seeds 0-4 (tuning, 55 sequences) and 20-24 (held-out, 55); the other pools were not
rendered in time). Per view against the truth (the ray point's place along the projected true DIP -> tip
below 0.4), AUC 0.953 on the tuning views (4227, 11 % on the DIP), 0.931 held-out (4403, 15 %), against
the IK's own model's 0.846 / 0.827 (hand/fold_knuckle.py); held-out p > 0.3 precision 0.82 recall 0.50,
p > 0.4 0.87 / 0.43, p > 0.5 0.88 / 0.31, p > 0.7 0.88 / 0.19, p > 0.8 0.90 / 0.12 (the IK's model at
p > 0.5: 0.54 / 0.25). Verdicts (IK replays, ``bench_knuckle_cue.py replay``, ``ik.fold_knuckle`` on; every
changed verdict confirmed by a full ``bench movements`` run with the key set):
  the truth's views (oracle): tuning +3 -0 (TIMR s1, TIR s0, TM s4), held-out +3 -0 (TIMR s24, TIR s20,
    TMR s23);
  p > 0.3: tuning +2 -0 (TIMR s1, TIR s0), held-out +1 -1 (won TIMR s24, lost TR s20);
  p > 0.4: tuning +1 -0 (TIR s0), held-out +0 -1 (TR s20); 0.5 (replay): the same held-out loss;
  p > 0.6, 0.7: tuning +0 -0, held-out +0 -1 (TR s20); p > 0.8: +0 -0 both;
  p > 0.4 with the IK's own model (``fold_knuckle_cls_p`` 0.5) too: tuning +2 -0 (TIR s0, TM s4),
    held-out +0 -1 (TR s20); the IK's model alone: tuning +1 -0 (TM s4), held-out +0 -1 (TR s20).
TR s20's loss: the ring's left point named in the last three frames (55-57, p 0.74) where it sits at
0.66 of the DIP -> tip (no knuckle), the final posture's ring PIP 17 deg off. The oracle's wins the cue
misses: TIR s20's index on the DIP in BOTH views (s 0.03-0.07 from frame 48: the two points agree on the
epipolar line, p 0.04-0.16) and TM s4 / TMR s23, views at s 0.36 (next to the label's 0.4: half-way
along the distal, p 0.1-0.26). Off: every threshold that wins loses TR s20 held-out (the no-loss rule).
Cost: a few disc means and two epipolar distances per folded view, computed only while the key is set
(or ``Pipeline.knuckle_collect``, the benchmark's recording).
"""
from __future__ import annotations

import math

import numpy as np

NAMES = ("epi", "abs_epi", "along", "lat", "d_along", "fold_age", "score", "strength", "inverted",
         "g_m2", "g_m1", "g_p1", "g_p2", "epi_raw", "abs_epi_raw", "raw_off")
RAW_CLIP_PX = 20.0  # (epi_raw, raw_off) px
LONG = ("index", "middle", "ring")

# logistic weights over NAMES, then the bias: Newton steps (L2 1.0 on the weights) on the 4227 folded views
# of the dark tuning pool's fold movements CH TIMR TIM TMR TIR TI TM TR IM IR MR, seeds 0-4 (11 % on the
# DIP); AUC 0.953 there, 0.931 on held-out seeds 20-24 (4403 views, 15 % on the DIP)
_W = (-0.141, -0.052, -1.622, 6.363, -1.062, 0.281, -1.347, 0.296, -0.272, -3.844, -6.292, 4.096, -2.741,
      -0.026, 0.065, 0.617, -1.278)


def _grey(img: np.ndarray) -> np.ndarray:
    if img.ndim == 3:
        import cv2

        return cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    return img


def _disc_mean(g: np.ndarray, p, r: float) -> float | None:
    """Mean grey level of the disc of radius ``r`` px around ``p`` (u, v); None off the image."""
    h, w = g.shape
    ri = max(1, int(round(r)))
    u, v = int(round(p[0])), int(round(p[1]))
    if u - ri < 0 or v - ri < 0 or u + ri >= w or v + ri >= h:
        return None
    crop = g[v - ri:v + ri + 1, u - ri:u + ri + 1].astype(np.float64)
    yy, xx = np.mgrid[-ri:ri + 1, -ri:ri + 1]
    m = xx * xx + yy * yy <= ri * ri
    return float(crop[m].mean())


def _epi(rig, rays: dict, v: str, o: str) -> float:
    """Signed px distance of view v's ray from the epipolar plane through o's ray (+: v's point lower)."""
    cv, dv = rays[v]
    co, do = rays[o]
    b = np.asarray(cv, float) - np.asarray(co, float)
    n = np.cross(b, np.asarray(do, float))
    nn = float(np.linalg.norm(n))
    if nn == 0.0:
        return 0.0
    n /= nn
    R, _ = rig.pose(v)
    if float((R.T @ np.array([0.0, 1.0, 0.0])) @ n) < 0:  # orient: toward the view's image +v
        n = -n
    d = np.asarray(dv, float)
    s = float(n @ d) / float(np.linalg.norm(d))
    return math.asin(max(-1.0, min(1.0, s))) * float(rig.K(v)[1, 1])


def features(rig, trackers: dict, results: dict, images: dict, uv: dict, rays: dict, folded) -> dict:
    """(finger, view) -> feature vector (:data:`NAMES`) of every long finger in ``folded`` with a 2-D
    point of that view in ``uv`` (finger -> {view: (u, v)}); ``rays`` as ``Pipeline._rays(uv)``,
    ``trackers`` / ``results`` / ``images``: view -> the FingertipTracker, its ViewResult, the frame."""
    out = {}
    for f in LONG:
        if f not in (folded or ()) or f not in uv:
            continue
        views = uv[f]
        al = {}
        for v, p in views.items():
            t = trackers[v]
            hand = t.hand
            wr = (results[v].points or {}).get("wrist")
            if hand is None or wr is None or f not in hand.directions:
                continue
            d = np.asarray(hand.directions[f], float)
            rel = np.asarray(p, float) - np.asarray(wr, float)
            al[v] = (float(rel @ d) / hand.scale, float(rel[0] * d[1] - rel[1] * d[0]) / hand.scale, d)
        for v, p in views.items():
            if v not in al:
                continue
            o = "right" if v == "left" else "left"
            t = trackers[v]
            hand = t.hand
            a, lat, d = al[v]
            e = _epi(rig, rays[f], v, o) if o in views and f in rays and o in rays[f] else 0.0
            da = a - al[o][0] if o in al else 0.0
            age = min(1.0, (t.frame - t._folded_at.get(f, t.frame)) / 30.0)
            r = float(hand.radius)
            sc = st = inv = 0.0
            best = r
            for c in (results[v].candidates or {}).get(f, ()):
                dd = math.hypot(c.uv[0] - p[0], c.uv[1] - p[1])
                if dd <= best:
                    best, sc, st, inv = dd, float(c.score), float(c.strength), float(c.inverted)
            g = _grey(images[v])
            g0 = _disc_mean(g, p, r)
            con = max(float(hand.contrast), 1.0) * (1 if hand.polarity >= 0 else -1)
            gs = []
            for k in (-2.0, -1.0, 1.0, 2.0):
                gk = _disc_mean(g, (p[0] + k * r * d[0], p[1] + k * r * d[1]), r)
                gs.append(0.0 if g0 is None or gk is None else (gk - g0) / con)
            raw = {w: (results[w].points or {}).get(f) for w in ("left", "right") if w in results}
            out[(f, v)] = np.array([e, abs(e), a, lat, da, age, sc, st, inv] + gs + raw_features(rig, raw, p, v),
                                   float)
    return out


def raw_features(rig, raw: dict, p, v: str) -> list:
    """[epi_raw, abs_epi_raw, raw_off] of view v's ray point ``p``: the signed epipolar offset (px, as
    ``epi``) of the two trackers' OWN points of the finger (``raw``: view -> (u, v) or None; the ray's right
    point may be the stereo matcher's, on the left point's epipolar line), clipped to +-RAW_CLIP_PX (0
    without both), and the distance of ``p`` from the view's own tracker point, px clipped to RAW_CLIP_PX,
    over 10 (RAW_CLIP_PX where the tracker has none)."""
    o = "right" if v == "left" else "left"
    rv, ro = raw.get(v), raw.get(o)
    e = 0.0
    if rv is not None and ro is not None:
        rays = {}
        for w, q in ((v, rv), (o, ro)):
            x, y = rig.normalized_points(np.asarray([q], float), w)[0]
            R, _ = rig.pose(w)
            rays[w] = (rig.camera_center(w), R.T @ np.array([x, y, 1.0]))
        e = max(-RAW_CLIP_PX, min(RAW_CLIP_PX, _epi(rig, rays, v, o)))
    off = RAW_CLIP_PX if rv is None else min(RAW_CLIP_PX, math.hypot(rv[0] - p[0], rv[1] - p[1]))
    return [e, abs(e), off / 10.0]


def probability(x: np.ndarray, W=None) -> float:
    """The model's p of "this view's point is the knuckle" for feature vector ``x``."""
    W = _W if W is None else W
    z = float(np.dot(np.asarray(W[:-1], float), x) + W[-1])
    return 1.0 / (1.0 + math.exp(-max(-50.0, min(50.0, z))))


def knuckle_views(feats: dict, p_min: float, W=None) -> dict:
    """finger -> frozenset of the views whose probability exceeds ``p_min``."""
    out: dict = {}
    for (f, v), x in feats.items():
        if probability(x, W) > p_min:
            out.setdefault(f, set()).add(v)
    return {f: frozenset(s) for f, s in out.items()}
