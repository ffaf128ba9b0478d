"""Benchmark of the one-view fingertip tracker (paper §3.1-3.2) on synthetic sequences.

For each movement x noise sigma (x seed, x size): the median and 95th-percentile
fingertip error (thumb, index, middle, ring; px, left view, against truth.jsonl),
the wrist's median error, the fraction of frames tracked (state ``tracking`` with
all four tips given; a null tip counts as an infinite error),
the fraction of tip-frames measured (not coasting), and ms per frame for the
view (frames in memory, one core: cv2.setNumThreads(1)).

Noise-free sequences are rendered once with ``handmimic synth --mono`` into
``--cache`` and Gaussian noise of sigma grey levels is added here (seeded), so
that the three noise levels see the same hand.

    .venv/bin/python benchmarks/bench_tracker.py [--json] [--method paper|refined]
        [--movements all|OH,T,...] [--noise 0,4,8] [--seeds 0] [--size 640x480]
        [--cache out/bench_tracker] [--set KEY=VALUE ...]
    .venv/bin/python benchmarks/bench_tracker.py --real ../shared/data/dexretargeting_real_hand/human_hand_video.mp4
        [--truth3d NPY] [--variants [s0,s3,...]] [--frames N]

``--real VIDEO --variants``: the real video in the variants of REAL_VARIANTS (start frames 0, 3,
7, 11 and 15; seeded noise of sigma 8 from frames 0 and 5; 640x360), a row each of the swap and
pair checks against the 3-D truth (:func:`real_swap_checks`) and their mean.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from handmimic.vision.tracker import TIPS, FingertipTracker, TrackerConfig  # noqa: E402

MOVEMENTS = ("OH", "T", "I", "M", "R", "TI", "TM", "TR", "IM", "IR", "MR",
             "TIM", "TIR", "IMR", "TMR", "TIMR", "CH")


def _renderer_fingerprint() -> str:
    """A hash of the renderer's source (src/handmimic/synth): a cache rendered by other code is stale."""
    import hashlib

    import handmimic.synth as synth

    h = hashlib.sha256()
    for f in sorted(Path(synth.__file__).parent.glob("*.py")):
        h.update(f.name.encode() + b"\0" + f.read_bytes())
    return h.hexdigest()[:16]


def ensure_sequences(cache: Path, seed: int, size: str) -> Path:
    """The 17 movements of one seed, rendered into ``cache`` unless an up-to-date render is there
    (a render made by another version of the renderer is made again: session 5 found a cache
    from before a renderer change, 4 % of its pixels different)."""
    out = cache / f"{size}_s{seed}"
    stamp = out / "renderer.sha256"
    fp = _renderer_fingerprint()
    fresh = stamp.is_file() and stamp.read_text().strip() == fp
    if not fresh or not all((out / f"{m}_s{seed}" / "truth.jsonl").is_file() for m in MOVEMENTS):
        if out.exists():
            shutil.rmtree(out)
        exe = ROOT / ".venv" / "bin" / "handmimic"
        cmd = [str(exe) if exe.exists() else "handmimic", "synth", "--movement", "all", "--seed", str(seed),
               "--size", size, "--mono", "--no-progress", "--out", str(out)]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        stamp.write_text(fp + "\n")
    return out


def load_sequence(folder: Path):
    frames = [cv2.imread(str(p), cv2.IMREAD_GRAYSCALE) for p in sorted((folder / "left").glob("*.png"))]
    truth = [json.loads(line) for line in (folder / "truth.jsonl").read_text().splitlines() if line.strip()]
    return frames, truth


def run_one(frames, truth, cfg: TrackerConfig, noise: float, seed: int) -> dict:
    rng = np.random.default_rng(1000 + seed)
    if noise > 0:
        frames = [np.clip(f + rng.normal(0, noise, f.shape) + 0.5, 0, 255).astype(np.uint8) for f in frames]
    cv2.setNumThreads(1)
    tr = FingertipTracker(cfg)
    errs, werrs, tracked, measured, times, cpu = [], [], 0, [], [], []
    for f, t in zip(frames, truth):
        t0, c0 = time.perf_counter(), time.thread_time()
        res = tr.update(f)
        times.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
        if res.state == "tracking" and all(res.points.get(k) is not None for k in TIPS):
            tracked += 1
        for k in TIPS:
            p, q = res.points.get(k), t["points"][k]["left"]
            errs.append(np.hypot(p[0] - q[0], p[1] - q[1]) if p is not None else np.inf)
            measured.append(bool(res.measured.get(k, False)))
        p, q = res.points.get("wrist"), t["points"]["wrist"]["left"]
        werrs.append(np.hypot(p[0] - q[0], p[1] - q[1]) if p is not None else np.inf)
    e = np.array(errs)
    # steady-state speed: skip the initialisation frame(s)
    ms = 1e3 * float(np.median(times[2:] if len(times) > 4 else times))
    fin = e[np.isfinite(e)]
    return {
        "median_px": float(np.median(e)) if e.size else float("nan"),
        "p95_px": float(np.percentile(e, 95, method="higher")) if e.size else float("nan"),
        "max_px": float(fin.max()) if fin.size else float("nan"),
        "wrist_median_px": float(np.median(werrs)),
        "tracked": tracked / max(1, len(frames)),
        "measured": float(np.mean(measured)) if measured else 0.0,
        "ms_per_frame": ms,  # median wall time, steady state
        "cpu_ms_per_frame": 1e3 * float(np.median(cpu[2:] if len(cpu) > 4 else cpu)),  # this thread's CPU
        "mean_ms_per_frame": 1e3 * float(np.mean(times)),  # includes init and the open-hand re-checks
        "frames": len(frames),
        "final_state": res.state,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    ap.add_argument("--method", default="refined", choices=("paper", "refined"))
    ap.add_argument("--movements", default="all")
    ap.add_argument("--noise", default="0,4,8")
    ap.add_argument("--seeds", default="0")
    ap.add_argument("--size", default="640x480")
    ap.add_argument("--cache", default=str(ROOT / "out" / "bench_tracker"))
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a tracker config override (YAML value), e.g. --set fold_search=true; repeatable")
    ap.add_argument("--real", metavar="VIDEO", help="instead: track a real video (no 2-D truth) and report the "
                    "fraction of frames with all four tips (and per tip), the time per frame, and, with --truth3d, "
                    "the swap checks of real_swap_checks")
    ap.add_argument("--truth3d", metavar="NPY", default=None,
                    help="with --real: (N, 21, 3) joints of the same motion in a wrist frame, MediaPipe order "
                    "(default: human_joint_right.npy next to the video, if there)")
    ap.add_argument("--variants", nargs="?", const="all", default=None, metavar="NAMES",
                    help="with --real: track the variants of REAL_VARIANTS (starts 0, 3, 7, 11, 15; noise 8 from "
                    "frames 0 and 5; 640x360), or only the comma-separated NAMES, each with a fresh tracker, and "
                    "print a row per variant (all four tips, all four without a flag of the swap and pair checks, "
                    "order-swapped and flex-wrong frames, lost frames: not all four) and their mean; needs the "
                    "3-D truth")
    ap.add_argument("--frames", type=int, default=None, metavar="N",
                    help="with --real: only the video's first N frames")
    a = ap.parse_args(argv)
    import yaml
    over = {}
    for kv in a.set:
        k, _, v = kv.partition("=")
        over[k.strip()] = yaml.safe_load(v)
    if a.variants and not a.real:
        ap.error("--variants needs --real VIDEO")
    if a.real and a.variants:
        res = real_variants(a.real, a.method, over, a.truth3d,
                            None if a.variants == "all" else a.variants.split(","), a.frames)
        if a.json:
            print(json.dumps(res))
        else:
            print_variants(res)
        return 0
    if a.real:
        return real_video(a.real, a.method, a.json, over, a.truth3d, a.frames)
    movements = MOVEMENTS if a.movements == "all" else tuple(a.movements.split(","))
    noises = [float(x) for x in a.noise.split(",")]
    seeds = [int(x) for x in a.seeds.split(",")]
    cfg = TrackerConfig.from_dict({"method": a.method, **over})
    rows = []
    for seed in seeds:
        root = ensure_sequences(Path(a.cache), seed, a.size)
        for m in movements:
            frames, truth = load_sequence(root / f"{m}_s{seed}")
            for n in noises:
                r = run_one(frames, truth, cfg, n, seed)
                r.update(movement=m, noise=n, seed=seed, size=a.size, method=a.method)
                rows.append(r)
                if not a.json:
                    print(f"{m:5s} s{seed} noise {n:3.0f}  median {r['median_px']:6.2f}  p95 {r['p95_px']:7.2f}  "
                          f"max {r['max_px']:7.2f}  wrist {r['wrist_median_px']:6.2f}  tracked {r['tracked']:6.1%}  "
                          f"measured {r['measured']:6.1%}  {r['ms_per_frame']:5.2f} ms (cpu {r['cpu_ms_per_frame']:5.2f})  "
                          f"{r['final_state']}",
                          flush=True)
    e_ok = [r for r in rows if r["median_px"] <= 1.5 * _scale(a.size) and r["p95_px"] <= 4 * _scale(a.size)
            and r["tracked"] >= 0.99]
    summary = {"rows": len(rows), "meeting_targets": len(e_ok),
               "median_of_medians_px": float(np.median([r["median_px"] for r in rows])),
               "worst_p95_px": float(max(r["p95_px"] for r in rows)),
               "min_tracked": float(min(r["tracked"] for r in rows)),
               "median_ms_per_frame": float(np.median([r["ms_per_frame"] for r in rows])),
               "median_cpu_ms_per_frame": float(np.median([r["cpu_ms_per_frame"] for r in rows]))}
    if a.json:
        print(json.dumps({"method": a.method, "size": a.size, "summary": summary, "rows": rows}))
    else:
        print(json.dumps(summary))
    return 0


def _read_video(path: str, frames: int | None = None) -> list:
    """The video's frames (BGR) in memory, the first ``frames`` of them when given; a clear
    error (SystemExit) for a missing file."""
    import itertools

    from handmimic.vision.mono import colour_frames

    if not Path(path).is_file():
        raise SystemExit(f"bench_tracker: the video {path} does not exist")
    return [img for _, _, img in itertools.islice(colour_frames(path)[0], frames)]


def _bar(total: int, desc: str):
    """A progress bar on stderr when it is a terminal (none in a pipe, a log or a test)."""
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="frame", leave=False, dynamic_ncols=True,
                disable=not sys.stderr.isatty())


def track_real(frames, cfg: TrackerConfig, desc: str = "real") -> tuple[list[dict], dict]:
    """A fresh tracker run over ``frames`` (one core). Returns the per-frame track ({tip: (u, v) or
    None, "wrist", "little"}: what :func:`real_swap_checks` takes) and the row of counts: frames,
    the fraction with all four tips (``tracked_all_four``; ``lost_frames`` the others), per tip,
    the tips measured, the states, the frames with a point the hand model placed and those points
    (``placed_frames``, ``placed_points``: ``tracker.wall_model_place``), the median/mean ms and
    the median CPU ms per frame."""
    cv2.setNumThreads(1)
    tr = FingertipTracker(cfg)
    n = n4 = meas = placed_frames = placed_pts = 0
    times, cpu, states, track = [], [], {}, []
    per_tip = {k: 0 for k in TIPS}
    with _bar(len(frames) if hasattr(frames, "__len__") else None, desc) as bar:
        for img in frames:
            t0, c0 = time.perf_counter(), time.thread_time()
            res = tr.update(img)
            times.append(time.perf_counter() - t0)
            cpu.append(time.thread_time() - c0)
            n += 1
            states[res.state] = states.get(res.state, 0) + 1
            n4 += res.state == "tracking" and all(res.points.get(k) is not None for k in TIPS)
            meas += sum(bool(res.measured.get(k)) for k in TIPS)
            placed = (res.extra or {}).get("placed") or []  # points the hand model put (wall_model_place)
            placed_frames += bool(placed) and res.state == "tracking"
            placed_pts += len(placed) if res.state == "tracking" else 0
            for k in TIPS:
                per_tip[k] += res.state == "tracking" and res.points.get(k) is not None
            track.append({k: res.points.get(k) if res.state == "tracking" else None for k in TIPS + ("wrist",)})
            # (the little's filter, not reported: the swap checks' "coincide" sees a tip on the little's)
            track[-1]["little"] = (res.extra or {}).get("little") if res.state == "tracking" else None
            bar.update()
    row = {"frames": n, "tracked_all_four": n4 / max(1, n), "lost_frames": n - n4,
           "tracked_per_tip": {k: v / max(1, n) for k, v in per_tip.items()},
           "tips_measured": meas / max(1, 4 * n), "states": states,
           "placed_frames": placed_frames, "placed_points": placed_pts,
           "ms_per_frame": 1e3 * float(np.median(times)), "cpu_ms_per_frame": 1e3 * float(np.median(cpu)),
           "mean_ms_per_frame": 1e3 * float(np.mean(times))}
    return track, row


def _truth3d(path: str, truth3d: str | None) -> Path:
    return Path(truth3d) if truth3d else Path(path).with_name("human_joint_right.npy")


def real_video(path: str, method: str, as_json: bool, over: dict | None = None, truth3d: str | None = None,
               frames: int | None = None) -> int:
    imgs = _read_video(path, frames)  # in memory
    track, counts = track_real(imgs, TrackerConfig.from_dict({"method": method, **(over or {})}))
    row = {"video": path, "method": method, **counts}
    npy = _truth3d(path, truth3d)
    if npy.is_file():
        row["swap_checks"] = real_swap_checks(track, np.load(npy))
    if as_json:
        print(json.dumps(row))
    else:
        tips = " ".join(f"{k} {v:.1%}" for k, v in row["tracked_per_tip"].items())
        print(f"real {Path(path).name}: {row['frames']} frames, all four tips on {row['tracked_all_four']:.1%} "
              f"({tips}), tips measured {row['tips_measured']:.1%}, states {row['states']}, "
              f"{row['ms_per_frame']:.2f} ms/frame (cpu {row['cpu_ms_per_frame']:.2f}, mean {row['mean_ms_per_frame']:.2f})")
        if "swap_checks" in row:
            print("swap checks: " + json.dumps(row["swap_checks"]))
    return 0


# The variants of the real video (session 11): the tracker's start frame (a restart lands on
# another pose), Gaussian noise of sigma 8 grey levels (seeded, REAL_NOISE_SEED, the same noise
# every run) and a 640x360 copy (cv2.INTER_AREA). name: (first frame, noise sigma, size or None).
REAL_VARIANTS = {"s0": (0, 0.0, None), "s3": (3, 0.0, None), "s7": (7, 0.0, None), "s11": (11, 0.0, None),
                 "s15": (15, 0.0, None), "n8s0": (0, 8.0, None), "n8s5": (5, 8.0, None),
                 "r360": (0, 0.0, (640, 360))}
REAL_NOISE_SEED = 0
VARIANT_MEAN_KEYS = ("tracked_all_four", "all_four_no_flag_pairs", "order_swapped_frames", "flex_wrong_frames",
                     "lost_frames", "cpu_ms_per_frame")


def variant_frames(frames: list, name: str):
    """The frames of variant ``name`` of REAL_VARIANTS, made one at a time from ``frames`` (a
    noise variant draws its noise frame by frame from one generator seeded REAL_NOISE_SEED, so
    that it repeats exactly). A list-like: ``len()`` and one pass of iteration."""
    start, sigma, size = REAL_VARIANTS[name]

    class _Frames:
        def __len__(self):
            return max(0, len(frames) - start)

        def __iter__(self):
            rng = np.random.default_rng(REAL_NOISE_SEED)
            for f in frames[start:]:
                if sigma > 0:
                    f = np.clip(f + rng.normal(0, sigma, f.shape) + 0.5, 0, 255).astype(np.uint8)
                if size is not None:
                    f = cv2.resize(f, size, interpolation=cv2.INTER_AREA)
                yield f

    return _Frames()


def variant_mean(rows: dict) -> dict:
    """The mean over the variants' rows of VARIANT_MEAN_KEYS."""
    return {k: float(np.mean([r[k] for r in rows.values()])) for k in VARIANT_MEAN_KEYS}


def real_variants(path: str, method: str, over: dict | None = None, truth3d: str | None = None,
                  names=None, frames: int | None = None) -> dict:
    """Track each variant of REAL_VARIANTS (``names``: a subset) of the video with a fresh tracker
    and check it against the 3-D truth (:func:`real_swap_checks` on the truth from the variant's
    first frame). Returns {"variants": {name: row}, "mean": :func:`variant_mean`}."""
    names = list(REAL_VARIANTS) if names is None else list(names)
    unknown = [n for n in names if n not in REAL_VARIANTS]
    if unknown:
        raise SystemExit(f"bench_tracker: unknown variant(s) {','.join(unknown)} (known: {','.join(REAL_VARIANTS)})")
    npy = _truth3d(path, truth3d)
    imgs = _read_video(path, frames)
    if not npy.is_file():
        raise SystemExit(f"bench_tracker: --variants needs the 3-D truth; {npy} does not exist (give --truth3d)")
    joints = np.load(npy)
    cfg = TrackerConfig.from_dict({"method": method, **(over or {})})
    rows = {}
    for name in names:
        start, sigma, size = REAL_VARIANTS[name]
        track, counts = track_real(variant_frames(imgs, name), cfg, desc=name)
        sc = real_swap_checks(track, joints[start:])
        rows[name] = {"start": start, "noise": sigma, "size": "x".join(map(str, size)) if size else None, **counts,
                      "all_four_no_flag_pairs": sc["all_four_no_flag_pairs"],
                      "order_swapped_frames": sc["order_swapped_frames"], "flex_wrong_frames": sc["flex_wrong_frames"],
                      "swap_checks": sc}
    return {"video": path, "method": method, "set": over or {}, "variants": rows, "mean": variant_mean(rows)}


def print_variants(res: dict) -> None:
    print(f"real {Path(res['video']).name} variants ({res['method']}"
          + (f", set {json.dumps(res['set'])}" if res["set"] else "") + ")")
    print(f"{'variant':8s} {'start':>5s} {'noise':>5s} {'size':>8s} {'frames':>6s}  {'all four':>8s}  "
          f"{'pairs':>7s}  {'swaps':>6s}  {'flex-wrong':>10s}  {'lost':>6s}  {'cpu ms':>6s}")

    def line(name, r, head):
        print(f"{name:8s} {head}  {r['tracked_all_four']:8.1%}  {r['all_four_no_flag_pairs']:7.1%}  "
              f"{r['order_swapped_frames']:6g}  {r['flex_wrong_frames']:10g}  {r['lost_frames']:6g}  "
              f"{r['cpu_ms_per_frame']:6.2f}")

    for name, r in res["variants"].items():
        line(name, r, f"{r['start']:5d} {r['noise']:5g} {r['size'] or 'full':>8s} {r['frames']:6d}")
    m = res["mean"]
    print(f"{'mean':8s} {'':5s} {'':5s} {'':8s} {'':6s}  {m['tracked_all_four']:8.1%}  "
          f"{m['all_four_no_flag_pairs']:7.1%}  {m['order_swapped_frames']:6.1f}  {m['flex_wrong_frames']:10.1f}  "
          f"{m['lost_frames']:6.1f}  {m['cpu_ms_per_frame']:6.2f}")


TRUTH_TIP = {"thumb": 4, "index": 8, "middle": 12, "ring": 16}  # MediaPipe joint indices
TRUTH_MCP = {"thumb": 2, "index": 5, "middle": 9, "ring": 13}
TRUTH_TIP5 = {**TRUTH_TIP, "little": 20}


def real_pair_checks(track: list[dict], joints: np.ndarray, touch: float = 0.4, apart: float = 0.5,
                     coincide: float = 0.2, distinct: float = 0.6) -> dict:
    """Two checks on pairs of tips, from 3-D truth (see :func:`real_swap_checks`), that the
    angular order misses when every finger is shifted by one (the real video's thumb-index
    pinch, frames 313-333 at session 5's start: the index's filter on the middle's tip, the
    middle's on the ring's, the order kept). Distances are relative to the pair's own at its
    first frame with both tracked (2-D, px) and at frame 0 (3-D):

    * ``pinch``: a pair touching in truth (3-D distance below ``touch`` of its open one) whose
      tracked points lie apart (2-D distance above ``apart`` of the open one): one of the two
      filters sits on another finger;
    * ``coincide``: two tracked points on one tip (2-D distance below ``coincide`` of the open
      one) while the true tips are apart (above ``distinct`` of the open one) and one of the two
      is extended in truth (wrist-to-tip distance at least 0.85 of frame 0's: folded tips lie
      together over the palm in a fist's image, whatever their depth); the little's
      filter (``track[i]["little"]``, where given) counts as a fifth point, so that a tip on the
      little's tip is seen (frames 159-173 there: the ring's filter on it).

    Returns frame counts, per pair, and the per-frame flags (``bad``, a list of bools) that
    :func:`real_swap_checks` folds into ``all_four_no_flag_pairs``."""
    n = min(len(track), len(joints))
    J = joints[:n].astype(float)
    names = [k for k in TRUTH_TIP5 if k != "little" or any(t.get("little") is not None for t in track[:n])]
    pts = {k: np.array([t[k] if t.get(k) is not None else (np.nan, np.nan) for t in track[:n]], float) for k in names}
    ext = {k: np.linalg.norm(J[:, i] - J[:, 0], axis=1) for k, i in TRUTH_TIP5.items()}
    ext = {k: v / max(v[0], 1e-9) for k, v in ext.items()}
    bad_p, bad_c = np.zeros(n, bool), np.zeros(n, bool)
    pairs_p, pairs_c = {}, {}
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            d3 = np.linalg.norm(J[:, TRUTH_TIP5[a]] - J[:, TRUTH_TIP5[b]], axis=1)
            d3 = d3 / max(d3[0], 1e-9)
            d2 = np.hypot(*(pts[a] - pts[b]).T)
            ok = np.isfinite(d2)
            if not ok.any():
                continue
            d2 = d2 / max(d2[ok][0], 1e-9)
            p = ok & (d3 < touch) & (d2 > apart)
            c = ok & (d3 > distinct) & (d2 < coincide) & ((ext[a] >= 0.85) | (ext[b] >= 0.85))
            bad_p |= p
            bad_c |= c
            if p.any():
                pairs_p[f"{a}-{b}"] = int(p.sum())
            if c.any():
                pairs_c[f"{a}-{b}"] = int(c.sum())
    return {"pinch_apart_frames": int(bad_p.sum()), "pinch_pairs": pairs_p,
            "pinch_first": [int(i) for i in np.nonzero(bad_p)[0][:20]],
            "coincide_frames": int(bad_c.sum()), "coincide_pairs": pairs_c,
            "coincide_first": [int(i) for i in np.nonzero(bad_c)[0][:20]], "bad": (bad_p | bad_c).tolist()}


def real_swap_checks(track: list[dict], joints: np.ndarray, min_sep_deg: float = 8.0, flex_far: float = 0.7) -> dict:
    """Checks that no two tracked tips swapped, from 3-D truth of the same motion in a wrist frame.

    ``track``: per frame {tip: (u, v) px or None, "wrist": ...}; ``joints``: (N, 21, 3) m, MediaPipe
    order, in a wrist frame whose y-z plane is the palm's (z toward the middle finger's base, y
    toward the thumb: the dexretargeting recording). Two checks, both counted over frames:

    * ``order``: the angular order of the tracked tips around the tracked wrist (image) against
      the order of the true tips' angles atan2(y, z) in the palm plane, pair by pair, for pairs
      whose true angles differ by at least ``min_sep_deg`` and whose fingers are both extended
      in truth (wrist-to-tip distance at least 0.85 of frame 0's: a tip folded over the palm lies
      near the wrist, where its image angle depends on the wrist point and on the hand's tilt; the
      thumb across the palm passed the index there in truth but not in the image), the mirror
      sense fixed by the majority. A swap of two neighbours reverses their pair; frames with any
      reversed pair count.
    * ``flex``: index..ring only: a tip whose finger is folded in truth (wrist-to-tip distance
      below 0.6 of frame 0's) while its tracked point is nearly as far from the wrist as in the
      open hand (above ``flex_far`` of the first tracked frame's): the filter sits on another,
      extended finger (a slide or a swap). Frames with any such tip count, per tip too.
      (``flex_far`` was 0.85: on the real video's overlay the middle's filter on the ring's tip
      (frames 104-126) lay at 0.72-0.85 and the ring's on the little's tip (159-173) at 0.82,
      both unflagged; of the tracked frames of folded fingers there (main at session 4's start)
      93 of 158 lay below 0.6 and 10 in 0.6-0.7. Frames flagged there: 10 -> 54.)

    Also the correlation, over the frames where each tip is tracked, of its 2-D wrist distance
    with each finger's true one (``corr``): a tip that follows another finger's flexion better
    than its own's is listed in ``best_match_other``."""
    n = min(len(track), len(joints))
    J = joints[:n].astype(float)
    ang3 = {k: np.degrees(np.arctan2(J[:, i, 1], J[:, i, 2])) for k, i in TRUTH_TIP.items()}
    ext3 = {k: np.linalg.norm(J[:, i] - J[:, 0], axis=1) for k, i in TRUTH_TIP.items()}
    ext3 = {k: v / max(v[0], 1e-9) for k, v in ext3.items()}
    pts = {k: np.array([t[k] if t.get(k) is not None and t.get("wrist") is not None else (np.nan, np.nan)
                        for t in track[:n]], float) for k in TIPS}
    wr = np.array([t["wrist"] if t.get("wrist") is not None else (np.nan, np.nan) for t in track[:n]], float)
    ang2 = {k: np.degrees(np.arctan2(-(pts[k][:, 1] - wr[:, 1]), pts[k][:, 0] - wr[:, 0])) for k in TIPS}
    ext2 = {k: np.hypot(*(pts[k] - wr).T) for k in TIPS}
    for k in TIPS:
        ok = np.isfinite(ext2[k])
        ext2[k] = ext2[k] / ext2[k][ok][0] if ok.any() else ext2[k]
    pairs = [(a, b) for i, a in enumerate(TIPS) for b in TIPS[i + 1:]]
    # the mirror sense: the image angle difference's sign against the truth's, by majority
    votes = []
    for a, b in pairs:
        d3 = ang3[a] - ang3[b]
        d2 = (ang2[a] - ang2[b] + 180.0) % 360.0 - 180.0
        ok = np.isfinite(d2) & (np.abs(d3) >= min_sep_deg) & (ext3[a] >= 0.85) & (ext3[b] >= 0.85)
        votes.extend(np.sign(d2[ok] * d3[ok]).tolist())
    sense = 1.0 if not votes or np.sum(votes) >= 0 else -1.0
    bad_order = np.zeros(n, bool)
    bad_pairs = {}
    for a, b in pairs:
        d3 = ang3[a] - ang3[b]
        d2 = (ang2[a] - ang2[b] + 180.0) % 360.0 - 180.0
        ok = np.isfinite(d2) & (np.abs(d3) >= min_sep_deg) & (ext3[a] >= 0.85) & (ext3[b] >= 0.85)
        bad = ok & (sense * d2 * d3 < 0)
        bad_order |= bad
        if bad.any():
            bad_pairs[f"{a}-{b}"] = int(bad.sum())
    bad_flex = np.zeros(n, bool)
    flex_tips = {}
    for k in ("index", "middle", "ring"):
        bad = np.isfinite(ext2[k]) & (ext3[k] < 0.6) & (ext2[k] > flex_far)
        bad_flex |= bad
        if bad.any():
            flex_tips[k] = int(bad.sum())
    corr, other = {}, []
    for k in TIPS:
        ok = np.isfinite(ext2[k])
        if ok.sum() < 10:
            continue
        with np.errstate(invalid="ignore", divide="ignore"):  # (a constant series: nan)
            cs = {j: float(np.corrcoef(ext2[k][ok], ext3[j][ok])[0, 1]) for j in TIPS}
        cs = {j: v if np.isfinite(v) else 0.0 for j, v in cs.items()}
        corr[k] = {j: round(v, 3) for j, v in cs.items()}
        if k != "thumb" and max((v, j) for j, v in cs.items() if j != "thumb")[1] != k:
            other.append(k)
    four = np.array([all(t.get(k) is not None for k in TIPS) for t in track[:n]])
    pc = real_pair_checks(track, joints)
    bad_pair = np.array(pc.pop("bad"), bool)
    return {"frames": n, "all_four_no_flag": float(np.mean(four & ~bad_order & ~bad_flex)),
            "all_four_no_flag_pairs": float(np.mean(four & ~bad_order & ~bad_flex & ~bad_pair)), **pc,
            "order_swapped_frames": int(bad_order.sum()), "order_pairs": bad_pairs,
            "order_swapped_first": [int(i) for i in np.nonzero(bad_order)[0][:20]],
            "flex_wrong_frames": int(bad_flex.sum()), "flex_wrong_tips": flex_tips,
            "flex_wrong_first": [int(i) for i in np.nonzero(bad_flex)[0][:20]],
            "corr": corr, "best_match_other": other}


def _scale(size: str) -> float:
    w, h = (int(x) for x in size.split("x"))
    return w / 640.0


if __name__ == "__main__":
    sys.exit(main())
