"""`handmimic bench speed`: the time of each stage and of the whole per-frame pipeline.

Frames are rendered first and held in memory (stereo, 640x480 by default), so
only the pipeline is timed: track left, track right, stereo, IK, mapping and
send (a non-blocking hand-off to the robot link, with a simulator server
listening on loopback). The process is pinned to one core and OpenCV to one
thread; the simulator server runs in a process of its own (as a robot
controller would), on another core when there is one, so that its physics
thread does not share the timed core. The paper ran at 10 frames per second on
a Pentium III (§5). On a shared machine the wall times include the time other
processes took of the core; the timed thread's own CPU time per frame is
reported beside them (``cpu_ms_median``, ``cpu_ms_p99``).
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import numpy as np

from handmimic.pipeline import STAGES


def _one_core() -> int | None:
    """Pin this process to one core (and OpenCV to one thread); returns the core, or None."""
    import cv2

    cv2.setNumThreads(1)
    try:
        core = sorted(os.sched_getaffinity(0))[0]
        os.sched_setaffinity(0, {core})
        return core
    except (AttributeError, OSError):
        return None


def _cores(n: int) -> int | None:
    """Pin this process to its first ``n`` cores (OpenCV to one thread); returns the first core
    (the simulator server avoids that one), or None. ``n`` = 1: :func:`_one_core`."""
    if n <= 1:
        return _one_core()
    import cv2

    cv2.setNumThreads(1)
    try:
        mine = sorted(os.sched_getaffinity(0))[:n]
        os.sched_setaffinity(0, set(mine))
        return mine[0]
    except (AttributeError, OSError):
        return None


def _serve(port_q, stop_ev, avoid: int | None) -> None:
    """Child process: a headless simulator server until ``stop_ev`` is set."""
    try:
        others = [c for c in range(os.cpu_count() or 1) if c != avoid]
        if others:
            os.sched_setaffinity(0, set(others))
    except (AttributeError, OSError):
        pass
    from handmimic.sim.server import SimServer

    server = SimServer(headless=True)
    port_q.put(server.start())
    try:
        stop_ev.wait()
    finally:
        server.stop()


class _ServerProcess:
    """The simulator server in a child process (spawned: no inherited threads or GL state)."""

    def __init__(self, avoid_core: int | None):
        import multiprocessing as mp

        ctx = mp.get_context("spawn")
        self._q, self._stop = ctx.Queue(), ctx.Event()
        self._p = ctx.Process(target=_serve, args=(self._q, self._stop, avoid_core), daemon=True)
        self._p.start()
        try:
            self.port = int(self._q.get(timeout=120))
        except Exception:
            self.stop()
            raise RuntimeError("the simulator server process did not start") from None

    def stop(self) -> None:
        self._stop.set()
        self._p.join(timeout=10)
        if self._p.is_alive():
            self._p.terminate()


def bench_speed(movement: str = "TIMR", seed: int = 0, size=(640, 480), repeats: int = 3,
                send: bool = True, progress: bool = True, distortion: bool = False, warmup: int = 1,
                parallel_views: bool = False, config: dict | None = None) -> dict:
    """Median and p99 ms of each stage and of the pipeline, and the fps it gives; ``distortion``:
    a rig with lens distortion (as ``bench movements --distortion``).

    ``warmup``: untimed passes over the frames first (a fresh pipeline each, as the timed repeats).
    The compiled kernels (numba, ``cache=True``) load from their cache at their first call, 20-100 ms
    each: without a warm-up the first repeat's frames that first reach a kernel (TIMR seed 0: the
    IK stage of frames 7 and 24, 102 and 57 ms wall, 51 and 44 ms CPU against a 21-23 ms median)
    are the p99 of 3 repeats (150 frames), a one-off start-up cost of the process, not frame-to-frame
    jitter. A live run pays it once, in its first frames.

    ``parallel_views``: ``PipelineConfig.parallel_views`` (the right view tracked in a second
    thread), the process pinned to two cores instead of one; ``process_cpu_ms_median`` is then
    the CPU time of both threads per frame (the timed thread's alone misses the right view's).

    ``config``: a settings mapping (tracker:, stereo:, ik:, ``speed:`` a preset of
    handmimic/speed_presets.py) for the timed pipelines; None: the defaults."""
    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline
    from handmimic.robot.description import RobotDescription
    from handmimic.robot.mapping import RobotMapper
    from handmimic.synth.sequence import generate_sequence

    from handmimic.pipeline import PipelineConfig

    pcfg = {**(config or {}), "parallel_views": bool(parallel_views)}
    speed_name = PipelineConfig.from_dict(pcfg).speed  # bad settings: before the render
    core = _cores(2 if parallel_views else 1)
    with tempfile.TemporaryDirectory() as tmp:
        seq_dir = generate_sequence(movement, seed, Path(tmp) / "seq", size=size, distortion=distortion,
                                    progress=progress)
        seq = Sequence.open(seq_dir)
        frames = list(seq.frames())
        rig = seq.rig
    mapper = RobotMapper(RobotDescription.load("disthand"))
    server = link = None
    if send:
        from handmimic.robot.client import RobotLink

        server = _ServerProcess(core)
        link = RobotLink(f"tcp://127.0.0.1:{server.port}")
    per_stage = {s: [] for s in STAGES}
    total = []
    cpu = []  # this thread's CPU time per frame: what preemption on a shared machine leaves alone
    pcpu = []  # the process's (all threads; the server is another process)
    try:
        for _ in range(max(0, int(warmup))):  # untimed: the kernels' first calls (see above)
            pipe = Pipeline(rig, PipelineConfig.from_dict(pcfg), mapper=mapper)
            for fr in frames:
                pipe.process(fr)
            pipe.close()
        for _ in range(repeats):
            pipe = Pipeline(rig, PipelineConfig.from_dict(pcfg), mapper=mapper)
            for fr in frames:
                c0 = time.thread_time()
                p0 = time.process_time()
                t0 = time.perf_counter()
                res = pipe.process(fr)
                t1 = time.perf_counter()
                if link is not None and res.record.get("robot"):
                    link.send(res.record["robot"])
                t2 = time.perf_counter()
                cpu.append((time.thread_time() - c0) * 1e3)
                pcpu.append((time.process_time() - p0) * 1e3)
                for k, v in res.stage_ms.items():
                    per_stage[k].append(v)
                per_stage["send"].append((t2 - t1) * 1e3)
                total.append((t2 - t0) * 1e3)
            pipe.close()
    finally:
        if link is not None:
            link.close()
        if server is not None:
            server.stop()
    tot = np.asarray(total)
    med = float(np.median(tot))
    return {
        "movement": movement, "size": f"{size[0]}x{size[1]}", "frames": len(frames),
        "repeats": repeats, "warmup": int(warmup), "distortion": bool(distortion),
        "speed": speed_name,
        "pipeline_ms_median": med,
        "pipeline_ms_p99": float(np.percentile(tot, 99)),
        "p99_over_median": float(np.percentile(tot, 99)) / med if med > 0 else None,  # issue #6: <= 2
        "cpu_ms_median": float(np.median(cpu)),
        "cpu_ms_p99": float(np.percentile(cpu, 99)),
        "process_cpu_ms_median": float(np.median(pcpu)),
        "parallel_views": bool(parallel_views),
        "fps": 1000.0 / med if med > 0 else None,
        "per_stage_ms": {k: {"median": float(np.median(v)), "p99": float(np.percentile(v, 99))}
                         for k, v in per_stage.items() if v},
        "paper_fps": 10,
    }


def format_speed(r: dict) -> str:
    lines = [f"pipeline speed, {r['size']} stereo{' (lens distortion)' if r.get('distortion') else ''}, "
             f"{r['frames']} frames x {r['repeats']}, "
             f"{'two cores (the right view in a second thread)' if r.get('parallel_views') else 'one core'}",
             "", "| stage | median ms | p99 ms |", "|---|---:|---:|"]
    for k, v in r["per_stage_ms"].items():
        lines.append(f"| {k} | {v['median']:.3f} | {v['p99']:.3f} |")
    lines.append(f"| **whole pipeline** | **{r['pipeline_ms_median']:.3f}** | **{r['pipeline_ms_p99']:.3f}** |")
    lines += ["", f"fps (1000 / median): {r['fps']:.0f}   (paper: {r['paper_fps']} fps on a Pentium III)"]
    if r.get("p99_over_median") is not None:
        lines.append(f"p99 / median: {r['p99_over_median']:.2f}")
    if r.get("cpu_ms_median") is not None:
        lines.append(f"CPU time of the timed thread per frame: median {r['cpu_ms_median']:.3f} ms, "
                     f"p99 {r['cpu_ms_p99']:.3f} ms (wall time minus what other processes took of the core)")
    if r.get("parallel_views") and r.get("process_cpu_ms_median") is not None:
        lines.append(f"CPU time of both threads per frame: median {r['process_cpu_ms_median']:.3f} ms")
    return "\n".join(lines)
