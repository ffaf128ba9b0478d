"""Benchmark of §3.3 + §4.1 on synthetic stereo: 3-D fingertip error and joint-angle error per movement.

For each movement, seed (seed -> hand size +-15 %, distance 350-650 mm,
baseline 50-150 mm, wrist drift) and image size, a sequence is rendered with
Gaussian noise, then:

* the left 2-D points come from ``--points truth`` (the truth projection plus
  ``--px-noise`` px of Gaussian noise: the stereo stage alone) or ``tracker``
  (both views' fingertip trackers, the whole front end);
* :class:`StereoMatcher` matches them in the right view and triangulates;
  ``tip3d`` is the distance of the reliable 3-D fingertips (thumb..ring) from the
  truth, ``cover`` the fraction of fingertip points that came out reliable;
* the hand is calibrated automatically from the initial-pose frames (as
  ``track`` does without a hand file) and :class:`HandSolver` solves every frame
  (unreliable points count as missing); ``joint`` is the error of index/middle/ring
  MCP-FE and PIP-FE against the truth, all frames;
* ``mono``: :class:`MonoSolver` on the left view's points alone (the same hand's
  size, its pose from the initial 2-D points), the same joint error.

Columns: tip50/tip95 all reliable fingertips, vis95 those the model says are
visible in both views, th95 the thumb; j50/j95 every target joint of every
frame, jlast the last (held) frame, jf50/jf95 only joints flexed > 5 deg in the
truth; mono50/mono95/mf50/mf95 the same for the monocular mode; ms the matcher's
time per frame (its ``correlate`` mode matters only with ``--points tracker``:
``--stereo correlate=always`` searches every point by correlation as §3.3 is
written, the default ``missing`` only those the right tracker lacks; the rows
are the same).

Run: ``.venv/bin/python benchmarks/bench_stereo.py [--json] [--quick] [--points truth|tracker]
[--sizes 640x480,1280x720] [--seeds 0,1] [--movements all|I,TIMR,...] [--noise 2]``.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

import handmimic  # noqa: E402,F401  (sets MUJOCO_GL before the renderer loads)
from handmimic.hand.calibration import calibrate_hand  # noqa: E402
from handmimic.hand.ik import HandSolver, IKConfig  # noqa: E402
from handmimic.hand.mono import MonoSolver, calibrate_mono  # noqa: E402
from handmimic.io.sequence import Sequence  # noqa: E402
from handmimic.vision.stereo import StereoConfig, StereoMatcher  # noqa: E402

TIPS = ("thumb", "index", "middle", "ring")
NAMES = TIPS + ("wrist",)
TARGET = [f"{f}_{q}" for f in ("index", "middle", "ring") for q in ("mcp_fe", "pip_fe")]


def _obstacles(model, joints, pose):
    """The rendered hand as capsules (a, b, r) and ellipsoids (centre, axes R, semi-axes) in the camera frame, mm."""
    from handmimic.synth.scene import palm_primitives

    caps, ells = [], []
    sk = model.skeleton(joints, pose)
    for f, fp in model.params.fingers.items():
        c = sk[f]
        for k in range(3):
            caps.append((c[k], c[k + 1], fp.radii[k]))
    for pr in palm_primitives(model.params):
        Rc = pose.R @ pr.R
        ctr = pose.apply(pr.pos)
        if pr.kind == "capsule":
            r, h = pr.size
            caps.append((ctr - h * Rc[:, 2], ctr + h * Rc[:, 2], r))
        else:
            ells.append((ctr, Rc, np.asarray(pr.size, float)))
    return caps, ells


def _visible(P, r_tip, cam, caps, ells) -> bool:
    """True when the ray from the camera centre to the tip centre P leaves the tip unoccluded (1 mm steps)."""
    d = cam - P
    L = float(np.linalg.norm(d))
    d /= L
    t = np.arange(1.15 * r_tip, min(L, 250.0), 1.0)
    X = P + t[:, None] * d
    for a, b, r in caps:
        ab = b - a
        u = np.clip(((X - a) @ ab) / max(ab @ ab, 1e-9), 0, 1)
        if np.any(np.linalg.norm(X - (a + u[:, None] * ab), axis=1) < r):
            return False
    for c, R, ax in ells:
        q = ((X - c) @ R) / ax
        if np.any((q ** 2).sum(1) < 1.0):
            return False
    return True


def run_sequence(path: Path, points: str, px_noise: float, rng, stereo: StereoConfig | None = None,
                 ik: IKConfig | None = None) -> dict:
    seq = Sequence.open(path)
    truth = seq.truth
    rig = seq.rig
    matcher = StereoMatcher(rig, stereo)
    trackers = None
    if points == "tracker":
        from handmimic.vision.tracker import FingertipTracker

        trackers = (FingertipTracker(), FingertipTracker())
    # the fingertip radius in px, as the tracker measures it at set-up (truth mode has no tracker)
    tip_r = float(seq.meta["hand"]["fingers"]["index"]["radii"][2])
    radius = rig.K1[0, 0] * tip_r / float(truth[0]["points"]["wrist"]["xyz"][2])
    tip_err, wrist_err, thumb_err, vis_err, n_tips, n_rel = [], [], [], [], 0, 0
    from handmimic.hand.model import HandModel, HandParams, HandPose

    model = HandModel(HandParams.from_dict(seq.meta["hand"]))
    cams = (np.zeros(3), -rig.R.T @ rig.T)
    xyz_frames, uv_frames, t_match = [], [], 0.0
    vis_cache: dict = {}
    for fr, tru in zip(seq.frames(), truth):
        if trackers is None:
            uvl = {n: np.asarray(tru["points"][n]["left"], float) + rng.normal(0, px_noise, 2) for n in NAMES}
            rr = None
        else:
            rl = trackers[0].update(fr.left)
            rr = trackers[1].update(fr.right)
            uvl = dict(rl.points)
        t0 = time.perf_counter()
        # the trackers' fold flags, as the pipeline passes them
        folded = None if trackers is None else {"left": trackers[0].folded, "right": trackers[1].folded}
        m = matcher.match(fr.left, fr.right, uvl, rr, radius_px=radius if rr is None else None, folded=folded)
        t_match += time.perf_counter() - t0
        xyz = {}
        for n in NAMES:
            sp = m.get(n)
            ok = sp is not None and sp.reliable and sp.xyz is not None
            xyz[n] = sp.xyz if ok else None
            if n in TIPS:
                n_tips += 1
                n_rel += ok
            if ok:
                e = float(np.linalg.norm(sp.xyz - np.asarray(tru["points"][n]["xyz"])))
                (tip_err if n in TIPS else wrist_err).append(e)
                if n == "thumb":
                    thumb_err.append(e)
                if n in TIPS:
                    pose = HandPose(np.array(tru["pose"]["R"]), np.array(tru["pose"]["t"]))
                    if vis_cache.get("frame") != fr.index:
                        vis_cache.clear()
                        vis_cache["frame"] = fr.index
                        vis_cache["obs"] = _obstacles(model, tru["human"], pose)
                    r_tip = model.params.fingers[n].radii[2]
                    P = np.asarray(tru["points"][n]["xyz"], float)
                    if all(_visible(P, r_tip, c, *vis_cache["obs"]) for c in cams):
                        vis_err.append(e)
        xyz_frames.append(xyz)
        uv_frames.append(uvl)
    hold = int(seq.meta.get("hold_frames", 10))
    joint, mono_joint, last_joint, moving, mono_moving = [], [], [], [], []
    try:
        cal = calibrate_hand(xyz_frames[:hold], n_initial=hold, motion=False)
    except handmimic.HandmimicError:
        cal = None
    if cal is not None:
        solver = HandSolver(cal, ik)
        for xyz, tru in zip(xyz_frames, truth):
            r = solver.solve(xyz)
            joint += [abs(r.joints[k] - tru["human"][k]) for k in TARGET]
            moving += [abs(r.joints[k] - tru["human"][k]) for k in TARGET if tru["human"][k] > 5.0]
        last_joint = [abs(r.joints[k] - truth[-1]["human"][k]) for k in TARGET]
        try:
            mcal = calibrate_mono(uv_frames[:hold], rig.monocular(), cal, n_initial=hold)
            ms = MonoSolver(mcal, rig.monocular())
            for uv, tru in zip(uv_frames, truth):
                r = ms.solve(uv)
                mono_joint += [abs(r.joints[k] - tru["human"][k]) for k in TARGET]
                mono_moving += [abs(r.joints[k] - tru["human"][k]) for k in TARGET if tru["human"][k] > 5.0]
        except handmimic.HandmimicError:
            pass
    return {"tip": tip_err, "wrist": wrist_err, "thumb": thumb_err, "visible": vis_err, "cover": n_rel / max(n_tips, 1), "joint": joint,
            "last_joint": last_joint, "mono": mono_joint, "moving": moving, "mono_moving": mono_moving, "frames": len(truth),
            "ms_match": 1e3 * t_match / max(len(truth), 1), "calibrated": cal is not None,
            "baseline_mm": float(rig.baseline_mm), "distance_mm": float(seq.meta["variation"]["distance_mm"])}


def _stats(v):
    v = np.asarray(v, float)
    if v.size == 0:
        return None, None
    return float(np.median(v)), float(np.percentile(v, 95))


def summarise(name: str, results: list[dict]) -> dict:
    cat = lambda k: [x for r in results for x in r[k]]  # noqa: E731
    tm, tp = _stats(cat("tip"))
    jm, jp = _stats(cat("joint"))
    mm, mp = _stats(cat("mono"))
    wm, _ = _stats(cat("wrist"))
    thm, thp = _stats(cat("thumb"))
    vm, vp = _stats(cat("visible"))
    lm, _ = _stats(cat("last_joint"))
    fm, fp = _stats(cat("moving"))
    mfm, mfp = _stats(cat("mono_moving"))
    return {"case": name, "sequences": len(results), "frames": int(sum(r["frames"] for r in results)),
            "tip3d_med_mm": tm, "tip3d_p95_mm": tp, "wrist3d_med_mm": wm,
            "thumb3d_med_mm": thm, "thumb3d_p95_mm": thp, "visible3d_med_mm": vm, "visible3d_p95_mm": vp,
            "cover": float(np.mean([r["cover"] for r in results])),
            "joint_med_deg": jm, "joint_p95_deg": jp, "last_joint_med_deg": lm,
            "flexed_joint_med_deg": fm, "flexed_joint_p95_deg": fp,
            "mono_flexed_joint_med_deg": mfm, "mono_flexed_joint_p95_deg": mfp,
            "mono_joint_med_deg": mm, "mono_joint_p95_deg": mp,
            "ms_match": float(np.mean([r["ms_match"] for r in results])),
            "baselines_mm": sorted({round(r["baseline_mm"]) for r in results}),
            "distances_mm": sorted({round(r["distance_mm"]) for r in results})}


# -- where the fingertips' 3-D points are lost (--classify) ------------------------------------------

def tracker_records(path: Path, config: dict | None = None, cache: Path | None = None) -> list:
    """Per frame what the pipeline hands the matcher: None (not tracking: no match asked for) or
    (left points, the right tracker's result as a namespace, the fold flags), from running the
    pipeline over the sequence (the matcher's own answer is not used: only what it was given). ``cache``: a
    pickle reused when present (the trackers' output fixed while the matcher changes)."""
    import copy
    import pickle
    from types import SimpleNamespace

    from handmimic.pipeline import Pipeline, PipelineConfig

    if cache is not None and cache.is_file():
        with open(cache, "rb") as f:
            return pickle.load(f)
    seq = Sequence.open(path)
    pipe = Pipeline(seq.rig, PipelineConfig.from_dict(config or {}))
    cap: dict = {}

    def match(left_grey, right_grey, left_points, right_result=None, radius_px=None, folded=None):
        rr = None if right_result is None else SimpleNamespace(
            state=right_result.state, points=dict(right_result.points or {}),
            windows=dict(getattr(right_result, "windows", None) or {}), radius=right_result.radius)
        cap["rec"] = (dict(left_points), rr, copy.deepcopy(folded))
        return {}

    pipe.matcher.match = match
    recs = []
    for fr in seq.frames():
        cap.clear()
        pipe.process(fr)
        recs.append(cap.get("rec"))
    if cache is not None:
        cache.parent.mkdir(parents=True, exist_ok=True)
        with open(cache, "wb") as f:
            pickle.dump(recs, f)
    return recs


def classify_sequence(path: Path, config: dict | None = None, cache: Path | None = None) -> dict:
    """Run the whole pipeline's trackers (:func:`tracker_records`) and the matcher (with their fold flags,
    as the pipeline calls it) over one sequence and classify every frame's fingertip (thumb..ring) by what
    the stereo stage had and did.

    Classes: ``not_tracking`` (the pipeline's state is not tracking: no match is asked for),
    ``left_missing`` (the left tracker has no point), ``right_missing`` (the right tracker has none:
    the correlation search along the epipolar line decides), ``fold_left`` / ``fold_right`` (the tip
    folded in that view only: matched by correlation from it), ``fold_both`` (folded in both views,
    both trackers have the point), ``both`` (both trackers have the point);
    each suffixed ``:ok`` (reliable) or ``:<reason>`` (:attr:`StereoPoint.reason`: which gate).
    ``good2d`` says whether the 2-D points the class relies on lie within one tip radius of the truth
    (left and right for ``both``, the left point for ``right_missing`` / ``fold_left``, the right one for
    ``fold_right``). Returns ``{"items": [...], "last": [...], "ms": [...]}`` (``last``: the last frame's
    items, which the movement table judges)."""
    from handmimic.pipeline import PipelineConfig

    recs = tracker_records(path, config, cache)
    seq = Sequence.open(path)
    truth = seq.truth
    cfg = PipelineConfig.from_dict(config or {})
    rig = seq.rig
    matcher = StereoMatcher(rig, cfg.stereo)
    fingers = seq.meta["hand"]["fingers"]
    items, ms = [], []
    frame_items = []
    for fr, tru, rec in zip(seq.frames(), truth, recs):
        res = None
        if rec is not None:
            t0 = time.perf_counter()
            res = matcher.match(fr.left, fr.right, rec[0], rec[1], folded=rec[2])
            ms.append(1e3 * (time.perf_counter() - t0))
        frame_items = []
        w = res.get("wrist") if res is not None else None
        fl = ((rec[2] or {}).get("left") or {}) if rec is not None else {}
        frf = ((rec[2] or {}).get("right") or {}) if rec is not None else {}
        for n in TIPS:
            sp = None
            P = np.asarray(tru["points"][n]["xyz"], float)
            rpx = rig.K1[0, 0] * float(fingers[n]["radii"][2]) / P[2]
            gl, gr = np.asarray(tru["points"][n]["left"]), np.asarray(tru["points"][n]["right"])
            ul = ur = None
            if rec is not None:
                ul = rec[0].get(n)
                if rec[1] is not None and rec[1].state == "tracking":
                    ur = rec[1].points.get(n)
            okl = ul is not None and float(np.linalg.norm(np.subtract(ul, gl))) <= rpx
            okr = ur is not None and float(np.linalg.norm(np.subtract(ur, gr))) <= rpx
            fL, fR = bool(fl.get(n)), bool(frf.get(n))
            err = None
            if res is None:
                cls, good = "not_tracking", None
            elif ul is None:
                cls, good = "left_missing", None
            else:
                if fL and fR and ur is not None:
                    kind, good = "fold_both", okl and okr
                elif fL and not fR:
                    kind, good = "fold_left", okl
                elif fR and not fL and ur is not None:
                    kind, good = "fold_right", okr
                elif ur is None:
                    kind, good = "right_missing", okl
                else:
                    kind, good = "both", okl and okr
                sp = res.get(n)
                if sp is not None and sp.reliable and sp.xyz is not None:
                    cls = kind + ":ok"
                    err = float(np.linalg.norm(np.asarray(sp.xyz) - P))
                else:
                    cls = kind + ":" + ((sp.reason or "?") if sp is not None else "?")
            vis = tru.get("visible") or {}
            frame_items.append({"name": n, "class": cls, "good2d": good, "err_mm": err, "frame": int(tru["frame"]),
                                "left_px": None if ul is None else float(np.linalg.norm(np.subtract(ul, gl))),
                                "right_px": None if ur is None else float(np.linalg.norm(np.subtract(ur, gr))),
                                "left_dx": None if ul is None else float(ul[0] - gl[0]),
                                "right_dx": None if ur is None else float(ur[0] - gr[0]),
                                "radius_px": float(rpx), "score": None if sp is None else float(sp.score),
                                "epipolar_px": None if sp is None else sp.epipolar_px,
                                "wrist": None if w is None else ("ok" if w.reliable else w.reason),
                                "wrist_err_mm": None if w is None or not w.reliable or w.xyz is None else
                                float(np.linalg.norm(np.asarray(w.xyz) - np.asarray(tru["points"]["wrist"]["xyz"]))),
                                "visible": bool(vis.get("left", {}).get(n, True) and vis.get("right", {}).get(n, True))})
        items += frame_items
    return {"items": items, "last": frame_items, "ms": ms}


def classify_table(results: dict) -> dict:
    """{class: counts and 3-D errors} over the items of several :func:`classify_sequence` results
    (``results``: label -> result)."""
    allit = [it for r in results.values() for it in r["items"]]
    total = max(len(allit), 1)
    rows = {}
    for it in allit:
        r = rows.setdefault(it["class"], {"n": 0, "good2d": 0, "err": []})
        r["n"] += 1
        r["good2d"] += bool(it["good2d"])
        if it["err_mm"] is not None:
            r["err"].append(it["err_mm"])
    out = []
    for c in sorted(rows, key=lambda c: -rows[c]["n"]):
        r = rows[c]
        e = np.asarray(r["err"], float)
        out.append({"class": c, "n": r["n"], "fraction": r["n"] / total, "good2d": r["good2d"] / r["n"],
                    "err_med_mm": float(np.median(e)) if e.size else None,
                    "err_p95_mm": float(np.percentile(e, 95)) if e.size else None,
                    "over15": int((e > 15.0).sum())})
    errs = np.asarray([it["err_mm"] for it in allit if it["err_mm"] is not None], float)
    last = [dict(it, seq=k) for k, r in results.items() for it in r["last"]]
    lastc: dict = {}
    for it in last:
        lastc[it["class"]] = lastc.get(it["class"], 0) + 1
    ms = [x for r in results.values() for x in r["ms"]]
    return {"rows": out, "items": len(allit),
            "reliable": float(errs.size / total), "err_med_mm": float(np.median(errs)) if errs.size else None,
            "err_p95_mm": float(np.percentile(errs, 95)) if errs.size else None,
            "over15": int((errs > 15.0).sum()),
            "last_frame": dict(sorted(lastc.items(), key=lambda kv: -kv[1])),
            "last_no_point": sorted(f"{it['seq']} {it['name']}: {it['class']}" for it in last
                                    if not it["class"].endswith(":ok")),
            "last_over15": sorted(f"{it['seq']} {it['name']}: {it['err_mm']:.1f} mm" for it in last
                                  if it["err_mm"] is not None and it["err_mm"] > 15.0),
            "ms_match_median": float(np.median(ms)) if ms else None,
            "ms_match_p95": float(np.percentile(ms, 95)) if ms else None}


def _fmt_classify(t: dict) -> str:
    lines = [f"{'class':<26} {'n':>6} {'frac':>6} {'good2d':>6} {'med':>6} {'p95':>6} {'>15mm':>5}"]
    for r in t["rows"]:
        lines.append(f"{r['class']:<26} {r['n']:>6} {r['fraction']:>6.3f} {r['good2d']:>6.2f} "
                     f"{_f(r['err_med_mm'])} {_f(r['err_p95_mm'])} {r['over15']:>5}")
    lines.append(f"ALL reliable {t['reliable']:.3f} of {t['items']}  3-D med {_f(t['err_med_mm'])} "
                 f"p95 {_f(t['err_p95_mm'])} mm  >15 mm {t['over15']}  match ms med "
                 f"{_f(t['ms_match_median'], 5, 3)} p95 {_f(t['ms_match_p95'], 5, 3)}")
    lines.append("last frame: " + ", ".join(f"{k} {v}" for k, v in t["last_frame"].items()))
    lines += ["  no point: " + s for s in t["last_no_point"]]
    lines += ["  > 15 mm:  " + s for s in t["last_over15"]]
    return "\n".join(lines)


def main(argv=None) -> int:
    from handmimic.synth.movements import MOVEMENTS
    from handmimic.synth.sequence import generate_sequence

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--quick", action="store_true", help="4 movements, one seed, 640x480")
    ap.add_argument("--points", choices=["truth", "tracker"], default="truth")
    ap.add_argument("--px-noise", type=float, default=0.5, help="px noise on truth 2-D points")
    ap.add_argument("--noise", type=float, default=2.0, help="image noise, grey levels")
    ap.add_argument("--sizes", default="640x480,1280x720")
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--movements", default="all")
    ap.add_argument("--distortion", action="store_true")
    ap.add_argument("--stereo", default="", help="StereoConfig overrides, e.g. feature=grey,band_px=2")
    ap.add_argument("--ik", default="", help="IKConfig overrides, e.g. follow_wrist=false")
    ap.add_argument("--keep", type=Path, default=None, help="keep the rendered sequences here (reused when present)")
    ap.add_argument("--classify", action="store_true",
                    help="the whole pipeline's trackers: where each fingertip's 3-D point is lost (a table per class)")
    ap.add_argument("--tracker-cache", type=Path, default=None,
                    help="with --classify: keep the trackers' output per sequence here and reuse it (the matcher alone changes)")
    ap.add_argument("--look", default="", help="render options: vary_look,principal_offset")
    ap.add_argument("--workers", type=int, default=1, help="(accepted for symmetry; runs in one process)")
    a = ap.parse_args(argv)
    sizes = [tuple(int(x) for x in s.split("x")) for s in a.sizes.split(",")]
    stereo = StereoConfig.from_dict(_overrides(a.stereo))
    ik = IKConfig.from_dict(_overrides(a.ik))
    seeds = [int(s) for s in a.seeds.split(",")]
    movements = list(MOVEMENTS) if a.movements == "all" else a.movements.split(",")
    if a.quick:
        sizes, seeds, movements = [(640, 480)], [0], ["I", "TI", "IMR", "TIMR"]
    tmp = tempfile.TemporaryDirectory(prefix="bench_stereo_") if a.keep is None else None
    base = Path(tmp.name) if tmp else a.keep
    look = {k: True for k in filter(None, a.look.split(","))}
    if a.classify:
        return _main_classify(a, sizes, seeds, movements, base, tmp, stereo, look)
    rows = []
    rng = np.random.default_rng(0)
    for size in sizes:
        per_size = []
        for mv in movements:
            res = []
            for seed in seeds:
                d = base / f"{mv}_s{seed}_{size[0]}x{size[1]}{'_d' if a.distortion else ''}_n{a.noise:g}"
                if not (d / "truth.jsonl").is_file():
                    generate_sequence(mv, seed, d, size=size, noise=a.noise, distortion=a.distortion, progress=False)
                res.append(run_sequence(d, a.points, a.px_noise, rng, stereo, ik))
            per_size += res
            rows.append(summarise(f"{size[0]}x{size[1]} {mv}", res))
            if not a.json:
                print(_fmt(rows[-1]), flush=True)
        rows.append(summarise(f"{size[0]}x{size[1]} ALL", per_size))
        if not a.json:
            print(_fmt(rows[-1]), flush=True)
    if a.json:
        print(json.dumps({"benchmark": "stereo", "points": a.points, "noise": a.noise, "px_noise": a.px_noise,
                          "seeds": seeds, "correlate": stereo.correlate, "rows": rows}, indent=1))
    if tmp:
        tmp.cleanup()
    return 0


def _main_classify(a, sizes, seeds, movements, base, tmp, stereo, look) -> int:
    import dataclasses as _dc

    from handmimic.synth.sequence import generate_sequence

    out = {"benchmark": "stereo-classify", "noise": a.noise, "seeds": seeds, "distortion": a.distortion,
           "look": sorted(look), "stereo": _overrides(a.stereo), "sizes": []}
    config = {"stereo": {k: v for k, v in _dc.asdict(stereo).items() if k != "extra"}}
    try:
        for size in sizes:
            res = {}
            for mv in movements:
                for seed in seeds:
                    tag = "".join(f"_{k}" for k in sorted(look))
                    d = base / f"{mv}_s{seed}_{size[0]}x{size[1]}{'_d' if a.distortion else ''}{tag}_n{a.noise:g}"
                    if not (d / "truth.jsonl").is_file():
                        generate_sequence(mv, seed, d, size=size, noise=a.noise, distortion=a.distortion,
                                          progress=False, **look)
                    cache = None if a.tracker_cache is None else a.tracker_cache / (d.name + ".pkl")
                    res[f"{mv} s{seed}"] = classify_sequence(d, config, cache)
            t = classify_table(res)
            t["size"] = f"{size[0]}x{size[1]}"
            out["sizes"].append(t)
            if not a.json:
                print(f"== {t['size']} noise {a.noise:g} seeds {seeds} {' '.join(sorted(look))}"
                      f"{' distortion' if a.distortion else ''}")
                print(_fmt_classify(t), flush=True)
    finally:
        if tmp:
            tmp.cleanup()
    if a.json:
        print(json.dumps(out, indent=1))
    return 0


def _overrides(text: str) -> dict:
    """``key=value,key=value`` -> dict, values parsed as JSON where they can be."""
    out = {}
    for kv in filter(None, text.split(",")):
        k, v = kv.split("=", 1)
        try:
            out[k] = json.loads(v)
        except json.JSONDecodeError:
            out[k] = v
    return out


def _f(v, w=6, p=2):
    return f"{'-':>{w}}" if v is None else f"{v:>{w}.{p}f}"


_HEADER = False


def _fmt(r) -> str:
    global _HEADER
    line = (f"{r['case']:<16} {r['frames']:>5} {_f(r['tip3d_med_mm'])} {_f(r['tip3d_p95_mm'])} "
            f"{_f(r['visible3d_p95_mm'])} {_f(r['thumb3d_p95_mm'])} {_f(r['wrist3d_med_mm'])} {_f(r['cover'], 5)} {_f(r['joint_med_deg'])} {_f(r['joint_p95_deg'])} "
            f"{_f(r['last_joint_med_deg'])} {_f(r['flexed_joint_med_deg'])} {_f(r['flexed_joint_p95_deg'])} "
            f"{_f(r['mono_joint_med_deg'])} {_f(r['mono_joint_p95_deg'])} "
            f"{_f(r['mono_flexed_joint_med_deg'])} {_f(r['mono_flexed_joint_p95_deg'])} "
            f"{_f(r['ms_match'], 5, 1)}")
    if not _HEADER:
        _HEADER = True
        head = (f"{'case':<16} {'frames':>5} {'tip50':>6} {'tip95':>6} {'vis95':>6} {'th95':>6} {'wrist':>6} {'cover':>5} {'j50':>6} "
                f"{'j95':>6} {'jlast':>6} {'jf50':>6} {'jf95':>6} {'mono50':>6} {'mono95':>6} {'mf50':>6} {'mf95':>6} "
                f"{'ms':>5}")
        return head + "\n" + line
    return line


if __name__ == "__main__":
    sys.exit(main())
