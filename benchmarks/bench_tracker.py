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
"""

from __future__ import annotations

import argparse
import json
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


def ensure_sequences(cache: Path, seed: int, size: str) -> Path:
    out = cache / f"{size}_s{seed}"
    if not all((out / f"{m}_s{seed}" / "truth.jsonl").is_file() for m in MOVEMENTS):
        exe = ROOT / ".venv" / "bin" / "handmimic"
        cmd = [str(exe) if exe.exists() else "handmimic", "synth", "--movement", "all", "--seed", str(seed),
               "--size", size, "--mono", "--no-progress", "--out", str(out)]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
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
    ap.add_argument("--real", metavar="VIDEO", help="instead: track a real video (no truth) and report the "
                    "fraction of frames with all four tips, and the time per frame")
    a = ap.parse_args(argv)
    import yaml
    over = {}
    for kv in a.set:
        k, _, v = kv.partition("=")
        over[k.strip()] = yaml.safe_load(v)
    if a.real:
        return real_video(a.real, a.method, a.json, over)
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


def real_video(path: str, method: str, as_json: bool, over: dict | None = None) -> int:
    from handmimic.vision.mono import colour_frames

    cv2.setNumThreads(1)
    frames = [img for _, _, img in colour_frames(path)[0]]  # in memory
    tr = FingertipTracker(TrackerConfig.from_dict({"method": method, **(over or {})}))
    n4 = meas = 0
    times, cpu, states = [], [], {}
    for img in frames:
        t0, c0 = time.perf_counter(), time.thread_time()
        res = tr.update(img)
        times.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
        states[res.state] = states.get(res.state, 0) + 1
        n4 += res.state == "tracking" and all(res.points.get(k) is not None for k in TIPS)
        meas += sum(bool(res.measured.get(k)) for k in TIPS)
    row = {"video": path, "method": method, "frames": len(frames), "tracked_all_four": n4 / len(frames),
           "tips_measured": meas / (4 * len(frames)), "states": states,
           "ms_per_frame": 1e3 * float(np.median(times)), "cpu_ms_per_frame": 1e3 * float(np.median(cpu)),
           "mean_ms_per_frame": 1e3 * float(np.mean(times))}
    print(json.dumps(row) if as_json else
          f"real {Path(path).name}: {row['frames']} frames, all four tips on {row['tracked_all_four']:.1%}, "
          f"tips measured {row['tips_measured']:.1%}, states {states}, {row['ms_per_frame']:.2f} ms/frame "
          f"(cpu {row['cpu_ms_per_frame']:.2f}, mean {row['mean_ms_per_frame']:.2f})")
    return 0


def _scale(size: str) -> float:
    w, h = (int(x) for x in size.split("x"))
    return w / 640.0


if __name__ == "__main__":
    sys.exit(main())
