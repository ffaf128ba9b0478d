"""Where a folded long finger's tracked 2-D point lies on the finger (session 24, depth helper; a measurement).

Question: is the point the trackers report for a curled index / middle / ring the projection of the TIP
(the centre of the distal cap, DESIGN.md) or the end of the finger's SILHOUETTE in the image (the
outermost point of the distal / middle capsules along the finger's image direction), so that the fold
searches should fit a model-predicted visible end instead of the tip?

Reads IK-replay recordings (``python -m handmimic.eval.ik_replay record``: per frame the left tracker's
point ``uv_only[f]["left"]`` and the right tracker's OWN point ``right_points[f]``, before the matcher moves
it onto the epipolar line) and the rendered truth (``truth.jsonl``: joints and palm pose; ``meta.json``:
the hand's segment lengths and capsule radii). For each frame where the truth's PIP is >= 20 deg, per view:

``e_tip``     px from the true tip's projection (the renderer's cap centre);
``x_<dir>``   px from the predicted visible end: the point of the distal + middle segments' projected
              centre line farthest along a 2-D direction (mt: MCP->tip, pt: PIP->tip, dt: DIP->tip, ext:
              the extended finger's direction), i.e. the silhouette's end moved back by the cap radius
              (for a sphere-swept line the extreme of the outline along d less r d is the axis' extreme);
``sil``       px from the raw silhouette end (capsule surface samples farthest along MCP->tip);
``e_dip`` / ``e_pip``  px from the DIP / PIP joint's projection;
``axis``      px from the nearest point of the projected distal + middle centre line, and ``t`` where
              along it (0 PIP, 0.5 DIP, 1 tip).

Result (dark pool /tmp/pool, CH TMR TIMR TIM seeds 0-19, /tmp/depth22/rec, 10885 views; median / p90 px):

=========  =====  ==========  ==========  ==========  ==========  ==========  ==========  ==========
PIP deg    n      e_tip       x_mt        x_dt        x_ext       sil         e_dip       axis
=========  =====  ==========  ==========  ==========  ==========  ==========  ==========  ==========
20-45      846    0.8 / 5.0   0.7 / 3.4   0.8 / 9.6   0.7 / 3.5   8.2 / 13.0  6.3 / 12.9  0.6 / 2.5
45-70      995    17.2 / 34   3.2 / 30.5  17.2 / 34   2.0 / 13.1  11.2 / 37   6.1 / 17.2  1.0 / 6.3
70-90      4594   6.6 / 41.0  6.5 / 41.0  6.6 / 41.0  34 / 48     12.8 / 48   15.5 / 30   1.7 / 15.9
90+        4450   4.0 / 28.6  4.0 / 28.6  4.0 / 28.6  33 / 50     11.2 / 32   8.7 / 23.9  1.4 / 11.3
=========  =====  ==========  ==========  ==========  ==========  ==========  ==========  ==========

* Folded (PIP >= 70): every along-the-finger visible-end model gives the TIP itself (the tip is the
  centre line's extreme along MCP->tip, PIP->tip and DIP->tip: x = e_tip to 0.1 px); the raw silhouette
  end is a cap radius (~10 px) farther; the extended direction's end is the PIP knuckle (33-34 px). The
  tracker's point lies ON the finger's centre line (median 1.4-1.7 px) at t ~0.9 (20 % of the distal
  back from the tip), so the trackers already report the cap centre: a visible-end model is not nearer.
* Mid-fold (45-70): the point sits near the PIP (t median 0.14; x_ext 2.0 px): the fold not yet found
  (the knuckle is the silhouette's end along the extended direction), a transient.
* Last frame (376 views): 222 within 5 px of the tip; of the 39 views of main c5ad504's failing fingers
  (dark 0-19), 4 within 5 px, 8 past the tip along the curl (beyond the cap centre), 6 beside the tip
  across the finger, 10 off the finger (neighbour / thumb / palm), 5 on the PIP (the fold never found),
  6 on the distal / middle toward the DIP: the only class a visible-end model could speak to (6 of 39),
  and for those the geometric model predicts the tip too (an occlusion model would be needed). Held-out
  seeds 20-39 (368 last-frame views, /tmp/depth24/cls.py): 208 within 5 px; of the 45 views of main's failing
  fingers 6 within 5 px, 12 past the tip, 4 beside it, 6 off the finger, 3 on the PIP, 14 toward the DIP. A rough
  occlusion scan (/tmp/depth24/occ.py: the camera's line to the cap's nearest point against every finger
  capsule and the palm's primitives, last frames, PIP >= 70) finds the toward-the-DIP views hidden in 22 of
  55 and the within-5-px views in 72 of 222: occlusion does not set the toward-the-DIP class apart.
* What the IK can do with these points (the IK replay of the 640 recordings, against main's defaults):
  a fixed inset toward the DIP (``ik.fold_tip_inset`` on every fold) 0.1 +3 -5, 0.2 +6 -12; the relax's ray
  residual taken to the distal centre line's last half instead of the tip (/tmp/depth24/rp3.py) loses too
  (module doc of :mod:`handmimic.hand.fold_relax`); even a PERFECT choice of the better view where the
  trackers' rays miss by > 3 mm (that view's ray alone, the one-ray fold search; /tmp/depth24/rp2.py) +1 -6,
  > 8 mm +1 -3: the remaining failures are the 2-D points' (next: the trackers' folded-point placement).

Usage: ``benchmarks/bench_fold_visible.py [--rec /tmp/depth22/rec] [--movements CH,TMR,TIMR,TIM]
[--seeds 0-19] [--last] [--json]``.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

KEYS = ("e_tip", "x_mt", "x_pt", "x_dt", "x_ext", "sil", "e_dip", "e_pip", "axis")
BINS = ((20, 45), (45, 70), (70, 90), (90, 200))
TS = np.linspace(0.0, 1.0, 11)


def _sphere(n=96):
    i = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * i / n)
    th = np.pi * (1 + 5 ** 0.5) * i
    return np.stack([np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)], 1)


SPH = _sphere()


def _capsule(a, b, r):
    """Surface (and inner) samples of the capsule a-b of radius r (mm), (N, 3)."""
    ax = a[None] + TS[:, None] * (b - a)[None]
    return (ax[:, None, :] + r * SPH[None]).reshape(-1, 3)


def _unit(v):
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-9 else None


def view_row(rig, view, chain, ext, radii, q) -> dict:
    """The measures of the module doc for one view: ``chain`` (4, 3) MCP PIP DIP tip and ``ext`` (4, 3) the
    extended finger (mm, left camera frame), ``radii`` the 3 capsule radii (mm), ``q`` (2,) the tracker's px."""
    pj = rig.project(chain, view)
    pe = rig.project(ext, view)
    axis = np.vstack([pj[a] + TS[:, None] * (pj[a + 1] - pj[a]) for a in (1, 2)])
    row = {"e_tip": float(np.linalg.norm(q - pj[3])), "e_dip": float(np.linalg.norm(q - pj[2])),
           "e_pip": float(np.linalg.norm(q - pj[1]))}
    for name, d in (("mt", pj[3] - pj[0]), ("pt", pj[3] - pj[1]), ("dt", pj[3] - pj[2]), ("ext", pe[3] - pe[0])):
        d = _unit(d)
        if d is not None:
            row["x_" + name] = float(np.linalg.norm(q - axis[np.argmax(axis @ d)]))
    d = _unit(pj[3] - pj[0])
    if d is not None:
        surf = rig.project(np.vstack([_capsule(chain[2], chain[3], radii[2]), _capsule(chain[1], chain[2], radii[1])]),
                           view)
        row["sil"] = float(np.linalg.norm(q - surf[np.argmax(surf @ d)]))
        w = q - pj[3]
        row["along"], row["across"] = float(w @ d), float(w @ np.array([-d[1], d[0]]))
    k = int(np.argmin(np.linalg.norm(axis - q, axis=1)))
    row["axis"], row["t"] = float(np.linalg.norm(axis[k] - q)), k / (len(axis) - 1)
    return row


def measure(rec_dir, movements, seeds, min_pip=20.0):
    from handmimic.eval import ik_replay
    from handmimic.hand.model import HandModel, HandParams, HandPose
    from handmimic.io.sequence import Sequence

    rows = []
    for m in movements:
        for s in seeds:
            pk = Path(rec_dir) / f"{m}_s{s}.pkl"
            if not pk.exists():
                continue
            rec = ik_replay.load(pk)
            seq = Sequence.open(rec["seq_dir"])
            hm = HandModel(HandParams.from_dict(json.loads((Path(rec["seq_dir"]) / "meta.json").read_text())["hand"]))
            truth, n = seq.truth, len(rec["frames"])
            for i, fr in enumerate(rec["frames"]):
                ev = [e for k, e in fr["events"] if k == "solve"]
                if not ev:
                    continue
                e, t = ev[-1], truth[i]
                pose = HandPose(t["pose"]["R"], t["pose"]["t"])
                for f in ("index", "middle", "ring"):
                    pip = t["human"][f"{f}_pip_fe"]
                    if pip < min_pip:
                        continue
                    chain, ext = hm.chain(f, t["human"], pose), hm.chain(f, {}, pose)
                    trk = {"left": ((e.get("uv_only") or {}).get(f) or {}).get("left"),
                           "right": (e.get("right_points") or {}).get(f)}
                    for v, q in trk.items():
                        if q is None:
                            continue
                        r = view_row(seq.rig, v, chain, ext, hm.params.fingers[f].radii, np.asarray(q, float))
                        rows.append({"m": m, "s": s, "frame": i, "last": i == n - 1, "f": f, "v": v, "pip": pip, **r})
    return rows


def table(rows) -> list[dict]:
    out = []
    for lo, hi in BINS + ((20, 200),):
        b = [r for r in rows if lo <= r["pip"] < hi]
        if not b:
            continue
        cell = {"pip": f"{lo}-{hi}", "n": len(b)}
        for k in KEYS:
            v = np.array([r[k] for r in b if k in r])
            if len(v):
                cell[k] = (float(np.median(v)), float(np.percentile(v, 90)))
        cell["t_median"] = float(np.median([r["t"] for r in b]))
        out.append(cell)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rec", default="/tmp/depth22/rec", help="ik_replay recordings (MOV_sSEED.pkl)")
    ap.add_argument("--movements", default="CH,TMR,TIMR,TIM")
    ap.add_argument("--seeds", default="0-19", help="LO-HI")
    ap.add_argument("--last", action="store_true", help="only each sequence's last frame")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    lo, hi = map(int, a.seeds.split("-"))
    rows = measure(a.rec, a.movements.split(","), range(lo, hi + 1))
    if a.last:
        rows = [r for r in rows if r["last"]]
    tab = table(rows)
    if a.json:
        print(json.dumps({"views": len(rows), "table": tab}))
        return 0
    print(f"{len(rows)} views; median / p90 px")
    print(f"{'PIP':>8} {'n':>6} " + " ".join(f"{k:>12}" for k in KEYS) + "  t_med")
    for c in tab:
        print(f"{c['pip']:>8} {c['n']:>6} " + " ".join(
            f"{c[k][0]:5.1f}/{c[k][1]:5.1f}" if k in c else f"{'-':>12}" for k in KEYS) + f"  {c['t_median']:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
