"""Speed and accuracy of the synthetic stereo renderer (issue 2 target: >= 20 stereo frames/s at 640x480).

Run: ``.venv/bin/python benchmarks/bench_render.py [--json] [--frames N]``

Speed rows render the frames of a TIMR trajectory (hand moving) with one
:class:`StereoRenderer`, after a few warm-up frames, and report stereo frames
per second (both views, grey uint8, post-processing included). The
``generate_sequence`` row is the whole ``handmimic synth`` path (render,
truth, PNG writing). Accuracy rows render flat-shaded 3 mm marker spheres and
report how far their blob centroids are from ``rig.project`` (px, both views),
and how far the silhouette's edge beyond each long fingertip is from the
projected distal cap.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "tests"))

from handmimic.synth.movements import make_trajectory  # noqa: E402
from handmimic.synth.render import StereoRenderer  # noqa: E402
from handmimic.synth.scene import Look  # noqa: E402
from handmimic.synth.sequence import generate_sequence, make_rig  # noqa: E402


def _speed(name, size, frames, look=None, antialias=4, distortion=False, offset=False, mono=False, crop=True):
    tr = make_trajectory("TIMR", seed=0)
    rig = make_rig(size, tr.baseline_mm, 0, distortion, offset)
    if mono:
        rig = rig.monocular()
    idx = [i % len(tr) for i in range(frames)]
    with StereoRenderer(rig, tr.params, look or Look(), antialias=antialias, crop=crop) as r:
        for i in range(5):
            r.render(tr.joints[i], tr.poses[i])
        t0, c0 = time.perf_counter(), time.process_time()
        for i in idx:
            r.render(tr.joints[i], tr.poses[i])
        dt, dc = time.perf_counter() - t0, time.process_time() - c0
    return {"case": name, "size": f"{size[0]}x{size[1]}", "views": 1 if mono else 2, "antialias": antialias,
            "crop": crop, "fps": frames / dt, "ms_per_frame": 1000 * dt / frames, "cpu_ms_per_frame": 1000 * dc / frames}


def _sequence_speed(size, frames):
    with tempfile.TemporaryDirectory() as d:
        t0, c0 = time.perf_counter(), time.process_time()
        generate_sequence("TIMR", 0, Path(d) / "s", size=size, frames=max(frames, 12), progress=False)
        dt, dc = time.perf_counter() - t0, time.process_time() - c0
    return {"case": "generate_sequence (render+truth+PNG)", "size": f"{size[0]}x{size[1]}", "views": 2,
            "antialias": 4, "crop": True, "fps": max(frames, 12) / dt, "ms_per_frame": 1000 * dt / max(frames, 12),
            "cpu_ms_per_frame": 1000 * dc / max(frames, 12)}


def _accuracy():
    import test_synth_render as T  # the test's measurement, reused

    rows = []
    for name, dist, off in (("ideal", False, False), ("principal offset", False, True),
                            ("distortion + principal offset", True, True)):
        rig = make_rig((640, 480), 110.0, seed=5, distortion=dist, principal_offset=off)
        for aa in (0, 4):
            e = T._marker_errors(rig, antialias=aa)
            rows.append({"case": f"markers, {name}", "antialias": aa, "n": int(len(e)),
                         "max_px": float(e.max()), "mean_px": float(e.mean())})
    rows.extend(_silhouette())
    return rows


def _silhouette():
    import test_synth_render as T
    from handmimic.hand.model import HandModel, HandParams, HandPose, zero_joints

    rig = make_rig((640, 480), 100.0, seed=0)
    params, pose = HandParams(), HandPose.facing_camera(400, offset=(50, 70))
    sk = HandModel(params).skeleton(zero_joints(), pose)
    rows = []
    for aa in (0, 4):
        rows.append(_silhouette_row(rig, params, pose, sk, aa))
    return rows


def _silhouette_row(rig, params, pose, sk, aa):
    import test_synth_render as T
    from handmimic.hand.model import zero_joints

    with StereoRenderer(rig, params, look=T.FLAT, antialias=aa) as r:
        imgs = dict(zip(("left", "right"), r.render(zero_joints(), pose)))
    rng = np.random.default_rng(0)
    sph = rng.normal(size=(40000, 3))
    sph /= np.linalg.norm(sph, axis=1, keepdims=True)
    errs = []
    for view, img in imgs.items():
        for f in ("index", "middle", "ring", "little"):
            c, b = rig.project(np.stack([sk[f][3], sk[f][2]]), view)
            d = (c - b) / np.linalg.norm(c - b)
            exp = ((rig.project(sk[f][3] + params.fingers[f].radii[2] * sph, view) - c) @ d).max()
            errs.append(abs(T._edge_along(img, c, d, 30) - exp))
    return {"case": "fingertip silhouette edge vs projected cap", "antialias": aa, "n": len(errs),
            "max_px": float(max(errs)), "mean_px": float(np.mean(errs))}


def run(frames: int) -> dict:
    s = (640, 480)
    speed = [
        _speed("plain (default look)", s, frames),
        _speed("no anti-aliasing", s, frames, antialias=0),
        _speed("full frame (no crop)", s, frames, crop=False),
        _speed("noise 3 + blur 1", s, frames, Look(noise_sigma=3.0, blur_sigma=1.0)),
        _speed("distortion + principal offset", s, frames, distortion=True, offset=True),
        _speed("plain wall", s, frames, Look(background=0.55)),
        _speed("mono", s, frames, mono=True),
        _speed("plain (default look)", (320, 240), frames),
        _speed("plain (default look)", (1280, 720), frames),
        _sequence_speed(s, frames),
    ]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    return {"benchmark": "render", "frames": frames, "machine": platform.processor() or platform.machine(),
            "cpus": os.cpu_count(), "load_1min_at_start": load,
            "target_fps_640x480": 20.0, "speed": speed, "accuracy": _accuracy()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    ap.add_argument("--frames", type=int, default=90, help="frames per speed row (>= 12)")
    a = ap.parse_args(argv)
    res = run(a.frames)
    if a.json:
        print(json.dumps(res))
        return 0
    print(f"renderer speed, {a.frames} frames per row (target >= 20 stereo frames/s at 640x480); "
          f"{res['cpus']} CPUs, load {res['load_1min_at_start']:.2f} at start")
    print(f"{'case':40s} {'size':>8s} {'views':>5s} {'AA':>3s} {'fps':>7s} {'ms/frame':>9s} {'cpu ms':>7s}")
    for r in res["speed"]:
        print(f"{r['case']:40s} {r['size']:>8s} {r['views']:5d} {r['antialias']:3d} {r['fps']:7.1f} "
              f"{r['ms_per_frame']:9.1f} {r['cpu_ms_per_frame']:7.1f}")
    print()
    print("projection accuracy, 640x480 (px; rig.project vs rendered)")
    print(f"{'case':46s} {'AA':>3s} {'n':>3s} {'max':>6s} {'mean':>6s}")
    for r in res["accuracy"]:
        print(f"{r['case']:46s} {r['antialias']:3d} {r['n']:3d} {r['max_px']:6.3f} {r['mean_px']:6.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
