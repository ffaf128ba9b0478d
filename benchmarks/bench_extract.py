"""Speed of the one-view tracker and of the §3.2 extraction pieces (issue #3: <= 1 ms per view).

ms per view per frame of ``FingertipTracker.update`` (default config) over
rendered sequences held in memory, on one core (cv2.setNumThreads(1) and the
process pinned to one CPU), median and p99 over all frames of all repeats;
and the per-call us of the extraction pieces, replayed on the windows the
tracker really cut out.

Old vs new in the same process, interleaved: ``--ref REV`` builds the
reference package from the current tree with the files of the speed work
(vision/extract.py, templates.py, segment.py, kalman.py, associate.py, handinit.py) taken
from git revision REV (default 003e2ee, before it), renamed ``handmimic_ref``
so that both import side by side; each repeat runs new, then ref, over the
same frames; the points of the two are compared (max |difference| px).
``--ref none`` times the current code alone.

    .venv/bin/python benchmarks/bench_extract.py [--json] [--movements TIMR,IM,T,OH]
        [--seed 0] [--noise 0] [--views left,right] [--repeats 5] [--ref 003e2ee|none]
        [--cache out/bench_extract] [--cpu N]
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

SPEED_FILES = ("extract", "templates", "segment", "kalman", "associate", "handinit")
POINTS7 = ("thumb", "index", "middle", "ring", "wrist")


def pin_one_core(cpu: int | None = None) -> int:
    """One OpenCV thread, the process on one CPU: ``cpu``, or the last one allowed (the other
    benchmarks of this repo pin themselves to the first, so on a shared machine the last is the
    quieter)."""
    cv2.setNumThreads(1)
    allowed = sorted(os.sched_getaffinity(0))
    cpu = allowed[-1] if cpu is None else cpu
    os.sched_setaffinity(0, {cpu})
    return cpu


def load_frames(cache: Path, movement: str, seed: int, noise: float, views) -> list[np.ndarray]:
    from handmimic.io.sequence import Sequence
    from handmimic.synth.sequence import generate_sequence

    d = cache / f"{movement}_s{seed}_n{noise:g}"
    if not (d / "truth.jsonl").is_file():
        generate_sequence(movement, seed, d, size=(640, 480), noise=noise, progress=False)
    frames = list(Sequence.open(d).frames())
    return [[getattr(f, v) for f in frames] for v in views]


def build_ref(rev: str, tmp: Path):
    """The current package with the speed-work files of ``rev``, importable as handmimic_ref."""
    dst = tmp / "handmimic_ref"
    shutil.copytree(ROOT / "src" / "handmimic", dst, ignore=shutil.ignore_patterns("__pycache__"))
    for name in SPEED_FILES:
        rel = f"src/handmimic/vision/{name}.py"
        r = subprocess.run(["git", "-C", str(ROOT), "show", f"{rev}:{rel}"], capture_output=True, text=True)
        if r.returncode == 0:
            (dst / "vision" / f"{name}.py").write_text(r.stdout)
        else:
            raise SystemExit(f"bench_extract: git show {rev}:{rel} failed: {r.stderr.strip()}")
    pat = re.compile(r"\bhandmimic(?=[.\s])")
    for p in dst.rglob("*.py"):
        s = p.read_text()
        s2 = "\n".join(pat.sub("handmimic_ref", line) if ("import" in line or "handmimic." in line) else line
                       for line in s.split("\n"))
        p.write_text(s2)
    sys.path.insert(0, str(tmp))
    return importlib.import_module("handmimic_ref.vision.tracker")


def run_tracker(mod, frames) -> tuple[np.ndarray, np.ndarray]:
    """ms per frame and the points (N, 5, 2) (nan: none) of one tracker over ``frames``."""
    t = mod.FingertipTracker()
    ms = np.empty(len(frames))
    pts = np.full((len(frames), len(POINTS7), 2), np.nan)
    for i, f in enumerate(frames):
        t0 = time.perf_counter()
        r = t.update(f)
        ms[i] = 1e3 * (time.perf_counter() - t0)
        for j, k in enumerate(POINTS7):
            if r.points.get(k) is not None:
                pts[i, j] = r.points[k]
    return ms, pts


def record_calls(mod, frames) -> dict:
    """The extraction calls one tracker run makes: (crop, origin, invert) of extract_crop, the
    rim_tips crops, the candidates refine was given (their state before), hand_mask's args."""
    ex_mod = sys.modules[mod.__name__.replace("tracker", "extract")]
    E = ex_mod.Extractor
    rec = {"extract": [], "rim": [], "refine": [], "mask": [], "extractor": None}
    f_ex, f_rim, f_ref, f_mask = E.extract_crop, E.rim_tips, E.refine, mod.hand_mask

    def w_ex(self, crop, origin, invert=False):
        rec["extractor"] = self
        rec["extract"].append((crop.copy(), tuple(origin), invert))
        return f_ex(self, crop, origin, invert)

    def w_rim(self, crop, origin, *a, **k):
        rec["rim"].append((crop.copy(), tuple(origin), a, k))
        return f_rim(self, crop, origin, *a, **k)

    def w_ref(self, cand):
        if self.refined and not cand.refined and cand._img is not None:
            rec["refine"].append((cand.uv.copy(), cand.direction.copy(), cand.radius, cand._img, cand._origin))
        return f_ref(self, cand)

    def w_mask(image, bg, roi=None, polarity=None):
        rec["mask"].append((image, bg, roi, polarity))
        return f_mask(image, bg, roi, polarity)

    E.extract_crop, E.rim_tips, E.refine, mod.hand_mask = w_ex, w_rim, w_ref, w_mask
    try:
        run_tracker(mod, frames)
    finally:
        E.extract_crop, E.rim_tips, E.refine, mod.hand_mask = f_ex, f_rim, f_ref, f_mask
    return rec


def piece_timings(mods: dict, rec: dict, repeats: int) -> dict:
    """Median us per call of each piece, for every implementation in ``mods``, call by call in turn."""
    from handmimic.vision.config import TrackerConfig

    ex0 = rec["extractor"]
    cfg = TrackerConfig()
    impl = {}
    for name, mod in mods.items():
        em = sys.modules[mod.__name__.replace("tracker", "extract")]
        km = sys.modules[mod.__name__.replace("tracker", "kalman")]
        sm = sys.modules[mod.__name__.replace("tracker", "segment")]
        ex = em.Extractor(cfg, ex0.radius, ex0.polarity)
        ex.min_contrast = ex0.min_contrast
        impl[name] = (em, km, sm, ex)
    t: dict[str, dict[str, list[float]]] = {}

    def timed(key, name, fn, *a, **kw):
        t0 = time.perf_counter()
        fn(*a, **kw)
        t.setdefault(key, {}).setdefault(name, []).append(1e6 * (time.perf_counter() - t0))

    # the responses of the windows, for the peak search alone
    em_new, _, _, ex_new = impl["new"]
    resps = []
    for crop, origin, invert in rec["extract"][:400]:
        s = ex_new.work_scale(max(crop.shape))
        work = crop if s >= 0.999 else cv2.resize(crop, None, fx=s, fy=s, interpolation=cv2.INTER_AREA)
        bank = ex_new.bank(ex_new.radius * min(work.shape[0] / crop.shape[0], work.shape[1] / crop.shape[1]))
        work = work.astype(np.float32)
        if work.shape[0] < bank[0].image.shape[0] or work.shape[1] < bank[0].image.shape[1]:
            continue
        resps.append((work, bank, np.stack([cv2.matchTemplate(work, b.image, cv2.TM_CCOEFF_NORMED) for b in bank])))
    def calls(name):
        """The timed calls of one implementation, as (piece, fn, args, kwargs), in a fixed order."""
        em, km, sm, ex = impl[name]
        out = []
        for crop, origin, invert in rec["extract"]:
            out.append(("extract_crop", ex.extract_crop, (crop, origin, invert), {}))
        for crop, origin, a, k in rec["rim"]:
            out.append(("rim_tips", ex.rim_tips, (crop, origin) + tuple(a), k))
        for uv, d, r, img, o in rec["refine"]:
            c = em.Candidate(uv=uv.copy(), direction=d.copy(), score=1.0, count=3, radius=r,
                             centroid=uv.copy(), _img=img, _origin=o)
            out.append(("refine", ex.refine, (c,), {}))
            out.append(("_outer_edge", em._outer_edge, (img, uv - o, d, r, 0.5, ex.min_contrast), {}))
            out.append(("_side_edges", em._side_edges, (img, uv - o, np.array([-d[1], d[0]]), r, 0.5,
                                                        ex.min_contrast), {}))
        for work, bank, rs in resps:
            out.append(("matchTemplate x5", lambda w, b: [cv2.matchTemplate(w, q.image, cv2.TM_CCOEFF_NORMED)
                                                         for q in b], (work, bank), {}))
            if hasattr(em, "stack_peaks"):
                out.append(("peaks (5 responses)", em.stack_peaks,
                            (rs, cfg.min_score, cfg.rel_threshold, cfg.peaks_per_response), {}))
            else:
                out.append(("peaks (5 responses)", lambda r: [em.response_peaks(x, cfg.min_score, cfg.rel_threshold,
                            cfg.peaks_per_response) for x in r], (rs,), {}))
        for image, bg, roi, pol in rec["mask"]:
            out.append(("hand_mask", sm.hand_mask, (image, bg, roi, pol), {}))
        kf = km.PointKalman(1.0, 1.0, 4.0, 1.0)
        kf.init((300.0, 200.0))
        for i in range(200):
            out.append(("kalman predict", kf.predict, (), {}))
            out.append(("kalman innovation_cov", kf.innovation_cov, (), {}))
            out.append(("kalman correct", kf.correct, ((300.0 + i, 200.0 - 0.5 * i),), {}))
        return out

    names = list(impl)
    for rep in range(repeats):
        per = {n: calls(n) for n in names}  # (refine works in place: fresh candidates each repeat)
        for i in range(len(per[names[0]])):
            # call by call, each implementation in turn (alternating which goes first)
            for n in (names if (i + rep) % 2 == 0 else names[::-1]):
                key, fn, a, kw = per[n][i]
                timed(key, n, fn, *a, **kw)
    return {k: {n: float(np.median(v)) for n, v in d.items()} | {"calls": len(next(iter(d.values()))) // repeats}
            for k, d in t.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--movements", default="TIMR,IM,T,OH")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--noise", type=float, default=0.0)
    ap.add_argument("--views", default="left,right")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--ref", default="003e2ee", help="git revision of the reference files, or 'none'")
    ap.add_argument("--cache", default=str(ROOT / "out" / "bench_extract"))
    ap.add_argument("--cpu", type=int, default=None, help="the CPU to pin to (default: the last allowed)")
    args = ap.parse_args(argv)
    cpu = pin_one_core(args.cpu)
    import handmimic.vision.tracker as new_mod

    views = args.views.split(",")
    seqs = {}
    for mv in args.movements.split(","):
        for v, fr in zip(views, load_frames(Path(args.cache), mv, args.seed, args.noise, views)):
            seqs[f"{mv}/{v}"] = fr
    mods = {"new": new_mod}
    tmp = None
    if args.ref != "none":
        tmp = Path(tempfile.mkdtemp(prefix="bench_extract_"))
        mods["ref"] = build_ref(args.ref, tmp)
    try:
        times = {n: [] for n in mods}
        worst = 0.0
        differ = 0
        names = list(mods)
        for rep in range(args.repeats):
            for key, fr in seqs.items():
                # lockstep: every frame goes to each implementation's tracker in turn (the order
                # alternating frame by frame), so that the machine's load drifts cancel in the pairs
                trackers = {n: mods[n].FingertipTracker() for n in names}
                ms = {n: np.empty(len(fr)) for n in names}
                pts = {n: np.full((len(fr), len(POINTS7), 2), np.nan) for n in names}
                for i, f in enumerate(fr):
                    for n in (names if (i + rep) % 2 == 0 else names[::-1]):
                        t0 = time.perf_counter()
                        r = trackers[n].update(f)
                        ms[n][i] = 1e3 * (time.perf_counter() - t0)
                        for j, k in enumerate(POINTS7):
                            if r.points.get(k) is not None:
                                pts[n][i, j] = r.points[k]
                for n in names:
                    times[n].append(ms[n][1:])  # (the first frame classifies the background)
                if "ref" in mods:
                    a, b = pts["new"], pts["ref"]
                    differ += int(((np.isnan(a) != np.isnan(b)).any(axis=(1, 2))
                                   | (np.nan_to_num(np.abs(a - b)) > 0.05).any(axis=(1, 2))).sum())
                    both = ~(np.isnan(a) | np.isnan(b))
                    if both.any():
                        worst = max(worst, float(np.abs(a - b)[both].max()))
        rows = {}
        for n, tl in times.items():
            allms = np.concatenate(tl)
            rows[n] = {"ms_median": float(np.median(allms)), "ms_p99": float(np.percentile(allms, 99)),
                       "ms_mean": float(allms.mean()), "frames": int(allms.size)}
        if "ref" in mods:
            ratio = np.concatenate(times["ref"]) / np.concatenate(times["new"])
            rows["new"]["paired_speedup_median"] = float(np.median(ratio))
        rec = record_calls(new_mod, seqs[next(iter(seqs))])
        pieces = piece_timings(mods, rec, max(1, args.repeats // 2 + 1))
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    out = {"cpu": cpu, "sequences": list(seqs), "frames_per_repeat": sum(len(f) for f in seqs.values()),
           "repeats": args.repeats, "ref": args.ref, "tracker": rows, "pieces_us": pieces}
    if "ref" in mods:
        out["points_max_abs_diff_px"] = worst
        out["frames_differing"] = differ
        out["speedup_median"] = rows["ref"]["ms_median"] / rows["new"]["ms_median"]
        out["speedup_paired_median"] = rows["new"]["paired_speedup_median"]
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"FingertipTracker.update, ms per view per frame (one core, cpu {cpu}; {out['frames_per_repeat']} "
          f"frames x {args.repeats} repeats; {', '.join(seqs)})")
    print(f"{'impl':6s} {'median':>8s} {'p99':>8s} {'mean':>8s}")
    for n, r in rows.items():
        print(f"{n:6s} {r['ms_median']:8.3f} {r['ms_p99']:8.3f} {r['ms_mean']:8.3f}")
    if "ref" in mods:
        print(f"speed-up: ratio of medians {out['speedup_median']:.2f}x, median of per-frame ratios "
              f"{out['speedup_paired_median']:.2f}x; points new vs ref: max |d| "
              f"{worst:.2e} px, frames differing (> 0.05 px or a point None in one) {differ}")
    print(f"\nextraction pieces, us per call (median; calls per run of {next(iter(seqs))})")
    names = list(mods)
    print(f"{'piece':24s} {'calls':>6s} " + " ".join(f"{n:>8s}" for n in names))
    for k, d in pieces.items():
        print(f"{k:24s} {d['calls']:6d} " + " ".join(f"{d.get(n, float('nan')):8.1f}" for n in names))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
