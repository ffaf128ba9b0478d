"""Benchmark of the monocular mode (§5): the paper's length ratios against the ray solve, per movement.

    .venv/bin/python benchmarks/bench_mono.py [--json] [--movements I,M,IMR,TIMR,CH] [--seeds 0,1]
        [--noise 0.5] [--hand default|truth] [--points truth|tracker --seq-root DIR] [--methods paper,ray]

Each movement x seed is the synthetic trajectory of handmimic.synth (no rendering
in ``--points truth``): the left camera's 2-D points of the truth (+ ``--noise``
px Gaussian, seeded) go to :func:`calibrate_mono` (solvePnP on the first
hold frames, the open hand) and then to the solver of each method
(``MonoConfig.method``). ``--points tracker`` reads rendered sequence folders
``DIR/<MOVEMENT>_s<SEED>*`` (e.g. those of bench_movements / generate_sequence)
and runs the left view's FingertipTracker on them instead (slow: the tracker).
``--hand default`` (as ``handmimic track --mono`` without ``--hand``): the adult
default hand, its size unknown to the solver; ``truth``: the sequence's hand.

Columns: j50/j95 the median / 95th percentile of |error| of index/middle/ring
MCP-FE and PIP-FE over every frame, deg; f50/f95 the same over the flexed joints
(truth > 5 deg); th50/th95 the thumb's TM-FE, MCP-FE and IP-FE; tip50/tip95 the
solved I/M/R tips' 3-D error, mm (the ray method only: the paper's has no 3-D
tips); us the solver's time per frame (median, one core).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import handmimic  # noqa: E402,F401
from handmimic.hand.calibration import HandCalibration  # noqa: E402
from handmimic.hand.model import HandParams  # noqa: E402
from handmimic.hand.mono import MONO_METHODS, MonoConfig, calibrate_mono, make_mono_solver  # noqa: E402

LONG = ("index", "middle", "ring")
NAMES = ("thumb",) + LONG + ("wrist",)
TARGET = [f"{f}_{q}" for f in LONG for q in ("mcp_fe", "pip_fe")]
THUMB = ["thumb_tm_fe", "thumb_mcp_fe", "thumb_ip_fe"]


def truth_case(movement: str, seed: int, size=(640, 480)):
    """(rig (monocular), hand params, hold frames, per frame truth dict name->(xyz, uv), joints)."""
    from handmimic.synth.movements import make_trajectory, trajectory_points
    from handmimic.synth.sequence import make_rig

    traj = make_trajectory(movement, seed)
    rig = make_rig(size, traj.baseline_mm, seed).monocular()
    frames = []
    for pts, j in zip(trajectory_points(traj), traj.joints):
        xyz = np.stack([pts[n] for n in NAMES])
        uv = rig.project(xyz, "left")
        frames.append(({n: (xyz[i], uv[i]) for i, n in enumerate(NAMES)}, j))
    return rig, traj.params, traj.hold_frames, frames


def seq_case(root: Path, movement: str, seed: int):
    """The same from a rendered sequence folder, with the left tracker's points."""
    from handmimic.io.sequence import Sequence
    from handmimic.vision.tracker import FingertipTracker

    cands = sorted(root.glob(f"{movement}_s{seed}_640x480*")) or sorted(root.glob(f"{movement}_s{seed}*"))
    if not cands:
        return None
    seq = Sequence.open(cands[0])
    rig = seq.rig.monocular() if seq.rig.is_stereo else seq.rig
    tr = FingertipTracker()
    frames, uvs = [], []
    for fr, tru in zip(seq.frames(), seq.truth):
        res = tr.update(fr.left)
        uvs.append({n: (None if res.points.get(n) is None else np.asarray(res.points[n], float)) for n in NAMES}
                   if res.state == "tracking" and res.points else {})
        frames.append(({n: (np.asarray(tru["points"][n]["xyz"], float), None) for n in NAMES}, tru["human"]))
    return rig, HandParams.from_dict(seq.meta["hand"]), int(seq.meta.get("hold_frames", 10)), frames, uvs


def run_case(rig, params, hold, frames, method, noise, seed, hand, uvs=None) -> dict:
    rng = np.random.default_rng(1000 + seed)
    if uvs is None:
        uvs = [{n: uv + rng.normal(0, noise, 2) for n, (_, uv) in tr.items()} for tr, _ in frames]
    start = next((i for i, u in enumerate(uvs) if all(u.get(n) is not None for n in NAMES)), None)
    out = {"joint": [], "flexed": [], "thumb": [], "tip": [], "us": [], "frames": len(frames)}
    if start is None:
        return out
    cal0 = HandCalibration(params) if hand == "truth" else None
    init = [u for u in uvs[start:start + hold] if all(u.get(n) is not None for n in NAMES)]
    cal = calibrate_mono(init, rig, cal0, n_initial=len(init))
    solver = make_mono_solver(cal, rig, MonoConfig(method=method), initial_uv=init)
    for (tr, j), uv in zip(frames[start:], uvs[start:]):
        t0 = time.perf_counter()
        r = solver.solve(uv)
        out["us"].append((time.perf_counter() - t0) * 1e6)
        e = [abs(r.joints[k] - j[k]) for k in TARGET]
        out["joint"] += e
        out["flexed"] += [x for x, k in zip(e, TARGET) if j[k] > 5.0]
        out["thumb"] += [abs(r.joints[k] - j[k]) for k in THUMB]
        for f, (_, tip) in r.ray_tips.items():
            if f in LONG:
                out["tip"].append(float(np.linalg.norm(np.asarray(tip) - tr[f][0])))
    return out


def _st(v):
    v = np.asarray(v, float)
    return (None, None) if v.size == 0 else (float(np.median(v)), float(np.percentile(v, 95)))


def summarise(movement, method, results):
    cat = lambda k: [x for r in results for x in r[k]]  # noqa: E731
    j = _st(cat("joint"))
    f = _st(cat("flexed"))
    t = _st(cat("thumb"))
    p = _st(cat("tip"))
    return {"movement": movement, "method": method, "frames": int(sum(r["frames"] for r in results)),
            "joint_med_deg": j[0], "joint_p95_deg": j[1], "flexed_med_deg": f[0], "flexed_p95_deg": f[1],
            "thumb_med_deg": t[0], "thumb_p95_deg": t[1], "tip_med_mm": p[0], "tip_p95_mm": p[1],
            "us_per_frame": _st(cat("us"))[0]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--movements", default="I,M,R,IMR,TIMR,CH")
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--noise", type=float, default=0.5, help="px, on the truth points")
    ap.add_argument("--hand", choices=("default", "truth"), default="default")
    ap.add_argument("--points", choices=("truth", "tracker"), default="truth")
    ap.add_argument("--seq-root", type=Path, help="rendered sequences for --points tracker")
    ap.add_argument("--methods", default=",".join(MONO_METHODS))
    a = ap.parse_args(argv)
    try:
        import os

        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    except (AttributeError, OSError):
        pass
    movements = [m.strip().upper() for m in a.movements.split(",") if m.strip()]
    seeds = [int(s) for s in a.seeds.split(",")]
    methods = [m.strip() for m in a.methods.split(",")]
    if a.points == "tracker" and a.seq_root is None:
        ap.error("--points tracker needs --seq-root")
    rows, per = [], {m: [] for m in methods}
    for mv in movements:
        res = {m: [] for m in methods}
        for s in seeds:
            if a.points == "truth":
                rig, params, hold, frames = truth_case(mv, s)
                uvs = None
            else:
                c = seq_case(a.seq_root, mv, s)
                if c is None:
                    continue
                rig, params, hold, frames, uvs = c
            for m in methods:
                r = run_case(rig, params, hold, frames, m, a.noise, s, a.hand, uvs)
                res[m].append(r)
                per[m].append(r)
        for m in methods:
            if res[m]:
                rows.append(summarise(mv, m, res[m]))
    for m in methods:
        if per[m]:
            rows.append(summarise("all", m, per[m]))
    out = {"points": a.points, "noise_px": a.noise, "hand": a.hand, "seeds": seeds, "rows": rows}
    if a.json:
        print(json.dumps(out))
        return 0
    f = lambda v, k="{:6.1f}": "     -" if v is None else k.format(v)  # noqa: E731
    print(f"monocular mode, {a.points} points (+{a.noise} px), hand {a.hand}, seeds {seeds}")
    print(f"{'mv':>5} {'method':>6} {'frames':>6} {'j50':>6} {'j95':>6} {'f50':>6} {'f95':>6} {'th50':>6} "
          f"{'th95':>6} {'tip50':>6} {'tip95':>6} {'us':>6}")
    for r in rows:
        print(f"{r['movement']:>5} {r['method']:>6} {r['frames']:>6} {f(r['joint_med_deg'])} {f(r['joint_p95_deg'])} "
              f"{f(r['flexed_med_deg'])} {f(r['flexed_p95_deg'])} {f(r['thumb_med_deg'])} {f(r['thumb_p95_deg'])} "
              f"{f(r['tip_med_mm'])} {f(r['tip_p95_mm'])} {f(r['us_per_frame'], '{:6.0f}')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
