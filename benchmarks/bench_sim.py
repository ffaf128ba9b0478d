"""Speed of the simulator (issue 5 target: rendering >= 30 frames/s at 640x480, headless).

Run: ``.venv/bin/python benchmarks/bench_sim.py [--json] [--frames N]``

* ``render``: :meth:`SimServer.render` (a snapshot of the live state rendered
  offscreen, EGL, shadows off) of the grasp scene while the hand closes and
  opens, after 5 warm-up frames; frames per second at each size.
* ``render while serving``: the same while the server's physics thread steps
  in real time and a client streams 100 commands per second.
* ``physics``: simulated seconds per wall-clock second of the stepping alone.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

import handmimic  # noqa: E402,F401  (sets MUJOCO_GL=egl without a display)
from handmimic.robot.client import RobotLink  # noqa: E402
from handmimic.sim.server import SimServer  # noqa: E402


def _gl_renderer() -> str:
    try:
        from OpenGL import GL

        return GL.glGetString(GL.GL_RENDERER).decode()
    except Exception:
        return "unknown"


def bench_render(frames: int, size: tuple[int, int]) -> dict:
    srv = SimServer(port=0, realtime=False, watchdog_s=None)
    closed = srv.desc.pose("closed")
    w, h = size
    for _ in range(5):
        srv.render(w, h)
    gl = _gl_renderer()
    dt = 0.0
    for i in range(frames):
        s = 0.5 - 0.5 * np.cos(i * 0.1)
        srv.safety.command({k: s * v for k, v in closed.items()}, srv.sim.time)
        srv.step(1 / 30)  # the hand moves between frames; only the render is timed
        t0 = time.perf_counter()
        srv.render(w, h)
        dt += time.perf_counter() - t0
    srv.sim.close()
    fps = frames / dt
    return {"case": f"render {w}x{h}", "frames": frames, "fps": fps, "ms_per_frame": 1000 / fps,
            "gl": gl, "target": ">= 30 fps" if size == (640, 480) else "", "ok": bool(fps >= 30) if size == (640, 480) else None}


def bench_render_serving(frames: int) -> dict:
    srv = SimServer(port=0, realtime=True, watchdog_s=None)
    port = srv.start()
    link = RobotLink(f"tcp://127.0.0.1:{port}")
    link.wait_connected(5)
    stop = threading.Event()
    closed = srv.desc.pose("closed")

    def stream():
        i = 0
        while not stop.is_set():
            s = 0.5 - 0.5 * np.cos(i * 0.05)
            link.send({k: s * v for k, v in closed.items()})
            i += 1
            time.sleep(0.01)

    th = threading.Thread(target=stream, daemon=True)
    th.start()
    for _ in range(5):
        srv.render()
    t0 = time.perf_counter()
    for _ in range(frames):
        srv.render()
    dt = time.perf_counter() - t0
    stop.set()
    th.join()
    lat = link.latency_ms()
    link.close()
    srv.stop()
    fps = frames / dt
    return {"case": "render 640x480 while serving", "frames": frames, "fps": fps, "ms_per_frame": 1000 / fps,
            "gl": "", "target": ">= 30 fps", "ok": bool(fps >= 30), "link_p50_ms": lat["p50"]}


def bench_physics(seconds: float = 5.0) -> dict:
    srv = SimServer(port=0, realtime=False, watchdog_s=None)
    srv.safety.command(srv.desc.pose("closed"), 0.0)
    t0 = time.perf_counter()
    srv.step(seconds)
    dt = time.perf_counter() - t0
    return {"case": "physics (grasp scene, 2 ms steps)", "frames": int(seconds / srv.sim.model.opt.timestep),
            "fps": seconds / dt, "ms_per_frame": 1000 * dt / (seconds / srv.sim.model.opt.timestep), "gl": "",
            "target": "> 1x real time", "ok": bool(seconds / dt > 1)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    ap.add_argument("--frames", type=int, default=150, help="frames per render case")
    args = ap.parse_args(argv)
    rows = [bench_render(args.frames, (640, 480)), bench_render(args.frames, (1280, 720)),
            bench_render_serving(args.frames), bench_physics()]
    result = {"benchmark": "sim", "python": platform.python_version(), "cores": os.cpu_count(),
              "mujoco_gl": os.environ.get("MUJOCO_GL"), "gl_renderer": rows[0]["gl"], "rows": rows}
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"GL: {result['mujoco_gl']} / {result['gl_renderer']}")
    print(f"{'case':36} {'n':>6} {'rate':>10} {'ms/each':>9}  target           ok")
    for r in rows:
        unit = "x realtime" if r["case"].startswith("physics") else "fps"
        print(f"{r['case']:36} {r['frames']:>6} {r['fps']:7.1f} {unit:<3} {r['ms_per_frame']:8.3f}  "
              f"{r['target']:16} {'' if r['ok'] is None else r['ok']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
