"""Benchmark of the constrained IK of §4.1 (eq. 6-9): accuracy, iterations and speed.

Rows:

* ``synthetic-truth-known-hand``: the 17 movements (and CAL) of the synthetic set,
  fingertips from the constrained model itself (no drift: the palm keeps its
  orientation, as §4.1 assumes), solved with the renderer's own hand: the IK
  alone. Joint error of index/middle/ring MCP-FE and PIP-FE (target <= 1 deg),
  fingertip distance after FK.
* ``synthetic-truth``: the same, with a hand calibrated from the sequence's own
  initial-pose points (the split of a finger into phalanges is then the scaled
  default's, so the joints may differ where the tips agree).
* ``synthetic-drift``: the same movements with the renderer's wrist drift (+-6 deg
  roll/tilt): the paper's fixed-orientation assumption costs this much.
* ``synthetic-ray``: the same movements (no drift, the hand calibrated from its
  initial pose), but the fingers the movement closes have no 3-D tip once the
  initial hold ends, only their left-view pixel (an ideal 640x480 rig): each is
  solved on its camera ray (``IKConfig.ray_solve``). Joint errors over those
  frames; ``tip`` is the solved ray tip vs the true one (a measured 3-D estimate,
  not a guess: what the pipeline writes as ``xyz`` with ``source: ray``).
* ``synthetic-proportions``: a hand whose phalanx split and MCP roots differ from
  the default proportions (seeded: each phalanx x0.85-1.15, each root +-5 mm in
  the palm plane), calibrated from its initial pose (which cannot see the split,
  calibration.py): what the default-proportion assumption costs.
* ``random-postures``: independent uniform postures within eq. 6-7, each warm-started
  from the previous one (the worst case for iterations).
* ``stb-counting`` (a LEFT hand, camera frame, mm) and ``dex-right`` (a right hand,
  wrist frame, m): real human motion. A hand is calibrated to each data set's own
  skeleton (roots = its MCP joints, lengths = its median bone lengths), the palm's
  orientation comes from its palm joints in every frame, and the four fingertips
  are solved; the distance of the solved model's tips from the given ones measures
  how well the constrained model (planar fingers, DIP = 2/3 PIP, the thumb chain)
  fits real hands. ``*-fixed-palm`` rows use frame 0's palm for every frame (the
  paper's assumption).

``us/hand`` is the CPU time (``time.thread_time_ns``) of one :meth:`HandSolver.solve`
for the four fingers, on one core (the process is pinned to one CPU where the
OS allows it); with ``palm`` (the real-data rows) it includes re-deriving the
eq. 8 transforms for that frame's palm.

Run: ``.venv/bin/python benchmarks/bench_ik.py [--json] [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from handmimic.hand.calibration import HandCalibration, calibrate_from_skeleton, calibrate_hand  # noqa: E402
from handmimic.hand.ik import HandSolver  # noqa: E402
from handmimic.hand.model import LIMITS, TRACKED_FINGERS, HandModel, HandPose, constrain, limit_violations  # noqa: E402

DATA = (ROOT / ".." / "shared" / "data").resolve()
STB = DATA / "stb_counting" / "B1Counting_BB_joints_mm.npy"
DEX = DATA / "dexretargeting_real_hand" / "human_joint_right.npy"
STB_CHAINS = {"little": [1, 2, 3, 4], "ring": [5, 6, 7, 8], "middle": [9, 10, 11, 12], "index": [13, 14, 15, 16],
              "thumb": [17, 18, 19, 20]}
MP_CHAINS = {"thumb": [1, 2, 3, 4], "index": [5, 6, 7, 8], "middle": [9, 10, 11, 12], "ring": [13, 14, 15, 16],
             "little": [17, 18, 19, 20]}
TARGET_JOINTS = [f"{f}_{q}" for f in ("index", "middle", "ring") for q in ("mcp_fe", "pip_fe")]


def _pin_one_core():
    try:
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    except (AttributeError, OSError):
        pass


class _Acc:
    def __init__(self):
        self.joint, self.tip, self.iters, self.us, self.bad, self.nan = [], [], [], [], 0, 0

    def add(self, r, us, truth_joints=None, tip_err=None):
        self.us.append(us)
        self.iters.append(max(r.iterations.values()))
        if any(not np.isfinite(v) for v in r.joints.values()):
            self.nan += 1
        if limit_violations(r.joints):
            self.bad += 1
        if truth_joints is not None:
            self.joint += [abs(r.joints[k] - truth_joints[k]) for k in TARGET_JOINTS]
        if tip_err is not None:
            self.tip += list(tip_err)

    def row(self, name, frames):
        j, t = np.array(self.joint or [np.nan]), np.array(self.tip or [np.nan])
        return {
            "case": name, "frames": frames,
            "joint_med_deg": float(np.median(j)), "joint_p95_deg": float(np.percentile(j, 95)),
            "joint_max_deg": float(np.max(j)),
            "tip_med_mm": float(np.median(t)), "tip_p95_mm": float(np.percentile(t, 95)),
            "iters_mean": float(np.mean(self.iters)), "iters_max": int(np.max(self.iters)),
            "us_per_hand_med": float(np.median(self.us)), "us_per_hand_p95": float(np.percentile(self.us, 95)),
            "nan_frames": self.nan, "limit_violations": self.bad,
        }


def _timed(solver, xyz, palm=None):
    # CPU time of this thread: the machine is shared, and wall time would count the waits
    t0 = time.thread_time_ns()
    r = solver.solve(xyz, palm) if palm is not None else solver.solve(xyz)
    return r, (time.thread_time_ns() - t0) * 1e-3


def _tip_errors(model, r, pose, given):
    pts = model.points(r.joints, pose)
    return [float(np.linalg.norm(pts[f] - given[f])) for f in TRACKED_FINGERS]


def bench_synthetic(drift: bool, seeds, known_hand: bool = False) -> dict:
    from handmimic.synth.movements import MOVEMENTS, make_trajectory

    acc, n = _Acc(), 0
    for seed in seeds:
        for mv in MOVEMENTS + ("CAL",):
            tr = make_trajectory(mv, seed, drift=drift)
            m = HandModel(tr.params)
            frames = [m.points(j, p) for j, p in zip(tr.joints, tr.poses)]
            if known_hand:  # the IK alone: the renderer's own hand and initial pose
                cal = HandCalibration(tr.params, tr.poses[0].R, tr.poses[0].t)
            else:
                cal = calibrate_hand(frames, motion=False)
            solver = HandSolver(cal)
            for fr, j, p in zip(frames, tr.joints, tr.poses):
                r, us = _timed(solver, fr)
                acc.add(r, us, j, _tip_errors(cal.model, r, HandPose(cal.palm_R, fr["wrist"]), fr))
                n += 1
    name = "synthetic-drift" if drift else "synthetic-truth"
    return acc.row(name + ("-known-hand" if known_hand else ""), n)


def bench_ray(seeds) -> dict:
    from handmimic.geometry.rig import Rig
    from handmimic.synth.movements import MOVEMENTS, make_trajectory, movement_fingers

    rig = Rig.ideal(640, 480, baseline_mm=100.0)
    R_left, _ = rig.pose("left")
    acc, n = _Acc(), 0
    for seed in seeds:
        for mv in MOVEMENTS:
            tr = make_trajectory(mv, seed, drift=False)
            m = HandModel(tr.params)
            frames = [m.points(j, p) for j, p in zip(tr.joints, tr.poses)]
            cal = calibrate_hand(frames[:tr.hold_frames], motion=False)
            solver = HandSolver(cal)
            hidden = [f for f in movement_fingers(mv) if f in TRACKED_FINGERS]
            for k, (fr, j) in enumerate(zip(frames, tr.joints)):
                xyz, rays = dict(fr), None
                if k >= tr.hold_frames and hidden:
                    rays = {}
                    for f in hidden:
                        x, y = rig.normalized_points(rig.project(fr[f][None], "left"), "left")[0]
                        rays[f] = {"left": (rig.camera_center("left"), R_left.T @ np.array([x, y, 1.0]))}
                        xyz[f] = None
                t0 = time.thread_time_ns()
                r = solver.solve(xyz, rays=rays)
                us = (time.thread_time_ns() - t0) * 1e-3
                if rays is None:
                    continue
                long_hidden = [f for f in hidden if f != "thumb"]
                acc.us.append(us)
                acc.iters.append(max(r.iterations.values()))
                acc.nan += int(any(not np.isfinite(v) for v in r.joints.values()))
                acc.bad += int(bool(limit_violations(r.joints)))
                acc.joint += [abs(r.joints[f"{f}_{q}"] - j[f"{f}_{q}"]) for f in long_hidden for q in ("mcp_fe", "pip_fe")]
                acc.tip += [float(np.linalg.norm(r.ray_tips[f][1] - fr[f])) for f in hidden if f in r.ray_tips]
                n += 1
    return acc.row("synthetic-ray", n)


def bench_proportions(seeds) -> dict:
    from handmimic.synth.movements import MOVEMENTS, make_trajectory

    acc, n = _Acc(), 0
    for seed in seeds:
        rng = np.random.default_rng(1000 + seed)
        for mv in MOVEMENTS:
            tr = make_trajectory(mv, seed, drift=False)
            params = tr.params
            for f in ("index", "middle", "ring", "little", "thumb"):
                fp = params.fingers[f]
                fp.lengths = tuple(float(L * rng.uniform(0.85, 1.15)) for L in fp.lengths)
                if f != "thumb":
                    fp.root = (fp.root[0] + rng.uniform(-5, 5), fp.root[1] + rng.uniform(-5, 5), fp.root[2])
            m = HandModel(params)
            frames = [m.points(j, p) for j, p in zip(tr.joints, tr.poses)]
            cal = calibrate_hand(frames[:tr.hold_frames], motion=False)
            solver = HandSolver(cal)
            for fr, j, p in zip(frames, tr.joints, tr.poses):
                r, us = _timed(solver, fr)
                acc.add(r, us, j, _tip_errors(cal.model, r, HandPose(cal.palm_R, fr["wrist"]), fr))
                n += 1
    return acc.row("synthetic-proportions", n)


def bench_random(n: int) -> dict:
    rng = np.random.default_rng(0)
    from handmimic.hand.model import HandParams

    params = HandParams()
    pose = HandPose.facing_camera(500.0)
    model, solver = HandModel(params), HandSolver(HandCalibration(params, pose.R, pose.t))
    acc = _Acc()
    for _ in range(n):
        j = constrain({k: rng.uniform(*LIMITS[k]) for k in LIMITS})
        fr = model.points(j, pose)
        r, us = _timed(solver, fr)
        acc.add(r, us, j, _tip_errors(model, r, pose, fr))
    return acc.row("random-postures", n)


def bench_real(name: str, kp: np.ndarray, chains: dict, side: str, fixed_palm: bool) -> dict:
    origin = kp[:, 0]
    ch = {f: kp[:, idx] for f, idx in chains.items()}
    cal, R = calibrate_from_skeleton(origin, ch, side)
    solver = HandSolver(cal)
    acc = _Acc()
    for i in range(len(kp)):
        given = {f: ch[f][i, 3] for f in TRACKED_FINGERS}
        pose = HandPose(R[0] if fixed_palm else R[i], origin[i])
        xyz = dict(given, wrist=origin[i])
        r, us = _timed(solver, xyz, pose)
        acc.add(r, us, None, _tip_errors(cal.model, r, pose, given))
    row = acc.row(name + ("-fixed-palm" if fixed_palm else ""), len(kp))
    row["hand_scale"] = cal.scale
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    ap.add_argument("--quick", action="store_true", help="one seed, fewer random postures")
    a = ap.parse_args(argv)
    _pin_one_core()
    seeds = (0,) if a.quick else (0, 1, 2)
    rows = [bench_synthetic(False, seeds, known_hand=True), bench_synthetic(False, seeds),
            bench_synthetic(True, seeds), bench_ray(seeds), bench_proportions(seeds),
            bench_random(500 if a.quick else 3000)]
    if STB.is_file():
        kp = np.load(STB)
        rows += [bench_real("stb-counting", kp, STB_CHAINS, "left", False),
                 bench_real("stb-counting", kp, STB_CHAINS, "left", True)]
    if DEX.is_file():
        kp = np.load(DEX) * 1000.0
        rows += [bench_real("dex-right", kp, MP_CHAINS, "right", False),
                 bench_real("dex-right", kp, MP_CHAINS, "right", True)]
    if a.json:
        print(json.dumps({"benchmark": "ik", "rows": rows}, indent=1))
        return 0
    cols = [("case", "{:<28}"), ("frames", "{:>6}"), ("joint_med_deg", "{:>9.3f}"), ("joint_p95_deg", "{:>9.3f}"),
            ("tip_med_mm", "{:>8.2f}"), ("tip_p95_mm", "{:>8.2f}"), ("iters_mean", "{:>6.2f}"),
            ("iters_max", "{:>5}"), ("us_per_hand_med", "{:>8.1f}"), ("us_per_hand_p95", "{:>8.1f}"),
            ("nan_frames", "{:>4}"), ("limit_violations", "{:>4}")]
    heads = ["case", "frames", "jointmed", "jointp95", "tipmed", "tipp95", "itavg", "itmax", "us_med", "us_p95",
             "nan", "lim"]
    print(" ".join(f"{h:>{len(fmt.format(rows[0][c]))}}" if i else f"{h:<28}"
                   for i, (h, (c, fmt)) in enumerate(zip(heads, cols))))
    for r in rows:
        print(" ".join(fmt.format(r[c]) for c, fmt in cols))
    print("joint errors: index/middle/ring MCP-FE and PIP-FE, deg (nan for real data: no joint truth); "
          "tips: solved model's fingertips vs the given ones, mm")
    return 0


if __name__ == "__main__":
    sys.exit(main())
