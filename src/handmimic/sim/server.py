"""The simulator server: the robot hand in MuJoCo, driven over the wire protocol.

:class:`SimServer` listens on TCP (127.0.0.1 unless told otherwise), speaks
protocol version 1 (docs/protocol.md) with any number of clients, and drives
the hand's position servos through a :class:`~handmimic.robot.safety.SafetyController`
(limits, speed limit, watchdog). Threads: one accepts connections, one per
connection, one steps the physics in real time (``realtime=True``; otherwise
the owner calls :meth:`step`), and one renders the recording, if any.

In-process use (the demo)::

    srv = SimServer(port=0)
    port = srv.start()
    link = RobotLink(f"tcp://127.0.0.1:{port}")
    ...
    img = srv.render(640, 480)
    srv.stop()
"""

from __future__ import annotations

import logging
import os
import queue
import socket
import threading
import time
from pathlib import Path

import numpy as np

from handmimic.errors import HandmimicError
from handmimic.robot import protocol
from handmimic.robot.protocol import LineReader
from handmimic.robot.safety import SafetyConfig, SafetyController
from handmimic.sim.engine import HandSim
from handmimic.sim.scene import SceneConfig
from handmimic.sim.session import Session

log = logging.getLogger(__name__)

DEFAULT_PORT = 7373


class Recorder:
    """Renders snapshots in its own thread and writes a video (.mp4/.avi/.mkv) or PNGs (a folder)."""

    def __init__(self, sim: HandSim, path: str | Path, fps: float = 30.0, width: int = 640, height: int = 480,
                 camera: str = "front"):
        self.sim, self.path, self.fps = sim, Path(path), fps
        self.width, self.height, self.camera = width, height, camera
        self.video = self.path.suffix.lower() in (".mp4", ".avi", ".mkv", ".mov")
        if self.video:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        else:
            self.path.mkdir(parents=True, exist_ok=True)
        self.q: queue.Queue = queue.Queue(maxsize=int(fps * 2))
        self.frames = 0
        self.dropped = 0
        self._writer = None
        self._thread = threading.Thread(target=self._run, name="sim-recorder", daemon=True)
        self._thread.start()

    def push(self, snap: dict) -> None:
        try:
            self.q.put_nowait(snap)
        except queue.Full:  # never stall the physics; say so in the summary
            self.dropped += 1

    def _run(self) -> None:
        import cv2

        while True:
            snap = self.q.get()
            if snap is None:
                break
            img = self.sim.render_snapshot(snap, self.width, self.height, self.camera)
            bgr = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
            if self.video:
                if self._writer is None:
                    fourcc = cv2.VideoWriter_fourcc(*("mp4v" if self.path.suffix.lower() in (".mp4", ".mov") else "MJPG"))
                    self._writer = cv2.VideoWriter(str(self.path), fourcc, self.fps, (self.width, self.height))
                self._writer.write(bgr)
            else:
                cv2.imwrite(str(self.path / f"{self.frames:06d}.png"), bgr)
            self.frames += 1
        if self._writer is not None:
            self._writer.release()
        self.sim.close()

    def close(self) -> None:
        """Write what is queued, then close the file."""
        self.q.put(None)
        self._thread.join()


class SimServer:
    """The MuJoCo simulator of a robot hand behind the wire protocol.

    Parameters
    ----------
    robot : packaged robot name or YAML description path
    host, port : where to listen; port 0 picks a free port (see :meth:`start`)
    token : if set, a hello must carry it before any command is taken
    headless : no viewer window (the viewer needs a DISPLAY)
    record : a video path (.mp4, .avi) or a folder for PNG frames, or None
    watchdog_s : no command for this long -> hold (or open, ``on_watchdog="open"``); None: off
    realtime : physics stepped in real time by a thread; False: the owner calls :meth:`step`
    max_speed_deg_s : joint speed limit of the setpoints; None: off
    """

    def __init__(self, robot="disthand", host: str = "127.0.0.1", port: int = 0, token: str | None = None,
                 headless: bool = True, record=None, watchdog_s: float | None = 0.5, realtime: bool = True,
                 max_speed_deg_s: float | None = 360.0, on_watchdog: str = "hold", record_fps: float = 30.0,
                 scene: SceneConfig | None = None, camera: str = "front"):
        try:
            self.safety_config = SafetyConfig(max_speed_deg_s, watchdog_s, on_watchdog)
        except ValueError as e:
            raise HandmimicError(str(e)) from None
        if token is not None and not token:
            raise HandmimicError("--token must not be empty")
        self.sim = HandSim(robot, scene)
        self.desc = self.sim.desc
        self.host, self.port, self.token = host, int(port), token
        self.headless = headless or not os.environ.get("DISPLAY")
        self.realtime = realtime
        self.record_path = record
        self.record_fps = record_fps
        self.camera = camera
        self.lock = threading.RLock()  # guards self.sim.data
        self._t0 = time.monotonic()
        self.safety = SafetyController(self.desc, self.safety_config, t0=self._clock())
        self._measured = self.sim.joint_positions_deg()
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._conns: set[socket.socket] = set()
        self._conns_lock = threading.Lock()
        self._listener: socket.socket | None = None
        self._recorder: Recorder | None = None
        self._next_frame_t = 0.0
        self._recorded = (0, 0)
        self.started = False
        self.stats = {"connections": 0, "commands": 0, "errors": 0}
        self.stalls = 0  # times the real-time physics fell > 0.25 s behind and skipped ahead

    # -- clock --------------------------------------------------------------------
    def _clock(self) -> float:
        """Seconds: wall time since construction (realtime) or simulation time."""
        if self.realtime:
            return time.monotonic() - self._t0
        return self.sim.time

    # -- lifecycle ----------------------------------------------------------------
    def start(self) -> int:
        """Bind, start serving in background threads; returns the bound port."""
        if self.started:
            return self.port
        try:
            ls = socket.create_server((self.host, self.port), reuse_port=False)
        except OSError as e:
            raise HandmimicError(f"cannot listen on {self.host}:{self.port}: {e.strerror or e}") from None
        ls.settimeout(0.2)
        self._listener = ls
        self.port = ls.getsockname()[1]
        if self.record_path:
            self._recorder = Recorder(self.sim, self.record_path, self.record_fps, camera=self.camera)
        self._stop.clear()
        self._spawn(self._accept_loop, "sim-accept")
        if self.realtime:
            self._spawn(self._physics_loop, "sim-physics")
        self.started = True
        log.info("handmimic sim: %s listening on %s:%d", self.desc.name, self.host, self.port)
        return self.port

    def _spawn(self, fn, name, *args) -> threading.Thread:
        t = threading.Thread(target=fn, args=args, name=name, daemon=True)
        t.start()
        self._threads.append(t)
        return t

    def stop(self) -> None:
        """Stop serving, close every connection, flush the recording. Idempotent."""
        if not self.started:
            return
        self._stop.set()
        if self._listener is not None:
            self._listener.close()
        with self._conns_lock:
            conns = list(self._conns)
        for c in conns:
            try:
                c.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        for t in self._threads:
            t.join(timeout=5)
        self._threads = []
        if self._recorder is not None:
            self._recorder.close()
            self._recorded = (self._recorder.frames, self._recorder.dropped)
            self._recorder = None
        self.started = False

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.stop()

    @property
    def url(self) -> str:
        return f"tcp://{self.host}:{self.port}"

    @property
    def recording_frames(self) -> int:
        """Frames written to the recording so far (all of them once stopped)."""
        return self._recorder.frames if self._recorder else self._recorded[0]

    # -- physics --------------------------------------------------------------------
    def _apply_setpoint(self, t: float) -> None:
        self.sim.set_targets_vec(self.safety.advance(t))

    def _after_step(self) -> None:
        self._measured = self.sim.joint_positions_deg()
        if self._recorder is not None and self.sim.time >= self._next_frame_t:
            # keep to the frame schedule (not "now + period"): the video's clock is the simulation's
            self._next_frame_t = max(self._next_frame_t + 1.0 / self.record_fps, self.sim.time - 0.5 / self.record_fps)
            self._recorder.push(self.sim.snapshot())

    def step(self, seconds: float) -> None:
        """Advance the physics by ``seconds`` (for ``realtime=False``): setpoints, servos, recording."""
        dt = self.sim.model.opt.timestep
        n = max(1, int(round(seconds / dt)))
        per = max(1, int(round(0.005 / dt)))  # setpoints refreshed every 5 ms of simulated time
        with self.lock:
            while n > 0:
                k = min(per, n)
                self._apply_setpoint(self._clock())
                self.sim.step(n=k)
                n -= k
                self._after_step()

    def _physics_loop(self) -> None:
        dt = self.sim.model.opt.timestep
        per = max(1, int(round(0.005 / dt)))
        viewer = None
        if not self.headless:
            try:
                import mujoco.viewer

                viewer = mujoco.viewer.launch_passive(self.sim.model, self.sim.data)
            except Exception as e:  # no usable display: carry on headless
                log.warning("handmimic sim: no viewer (%s); running headless", e)
        sim_t0 = self.sim.time
        wall_t0 = self._clock()
        last_sync = 0.0
        while not self._stop.is_set():
            now = self._clock()
            behind = (now - wall_t0) - (self.sim.time - sim_t0)
            if behind > 0.25:  # a stall (debugger, suspended laptop, overload): do not try to catch up
                sim_t0 -= behind
                behind = 0.0
                self.stalls += 1
            if behind < dt * per:
                time.sleep(max(0.0, dt * per - behind))
                continue
            with self.lock:
                self._apply_setpoint(now)
                self.sim.step(n=per)
                self._after_step()
            if viewer is not None and now - last_sync > 1 / 60:
                last_sync = now
                if not viewer.is_running():
                    viewer = None
                else:
                    with self.lock:
                        viewer.sync()
        if viewer is not None:
            viewer.close()

    # -- network --------------------------------------------------------------------
    def _accept_loop(self) -> None:
        ls = self._listener
        while not self._stop.is_set():
            try:
                conn, addr = ls.accept()
            except TimeoutError:
                continue
            except OSError:
                break
            conn.settimeout(None)
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            with self._conns_lock:
                self._conns.add(conn)
            self.stats["connections"] += 1
            self._spawn(self._serve_conn, f"sim-conn-{addr[1]}", conn)
            # forget finished connection threads so a long run does not grow
            self._threads = [t for t in self._threads if t.is_alive()]

    def _serve_conn(self, conn: socket.socket) -> None:
        session = Session(self.safety, self._clock, lambda: self._measured, self.token)
        reader = LineReader()
        try:
            while not self._stop.is_set():
                data = conn.recv(65536)
                if not data:
                    break
                out = []
                for item in reader.feed(data):
                    out.extend(session.handle(item))
                if out:
                    conn.sendall(b"".join(protocol.encode(m) for m in out))
        except OSError:
            pass
        finally:
            self.stats["commands"] += session.commands
            self.stats["errors"] += session.errors
            with self._conns_lock:
                self._conns.discard(conn)
            try:
                conn.close()
            except OSError:
                pass

    # -- what the demo and the tests read ----------------------------------------------
    def joint_positions_deg(self) -> dict[str, float]:
        """Measured joint positions of the simulated hand, degrees."""
        return dict(self._measured)

    def render(self, width: int = 640, height: int = 480, camera: str | None = None) -> np.ndarray:
        """RGB image, shape (height, width, 3), uint8, of the current scene (any thread)."""
        with self.lock:
            snap = self.sim.snapshot()
        return self.sim.render_snapshot(snap, width, height, camera or self.camera)

    def move_base(self, delta, seconds: float = 1.0) -> None:
        """Move the hand's mount by ``delta`` (m, world) over ``seconds`` (the arm lifts the hand)."""
        if self.realtime:
            start = self.sim.base_pos
            t0 = time.monotonic()
            while (s := (time.monotonic() - t0) / seconds) < 1.0:
                with self.lock:
                    self.sim.set_base_pos(start + (s * s * (3 - 2 * s)) * np.asarray(delta, float))
                time.sleep(0.005)
            with self.lock:
                self.sim.set_base_pos(start + np.asarray(delta, float))
        else:
            start = self.sim.base_pos
            n = max(1, int(round(seconds / 0.005)))
            for i in range(1, n + 1):
                s = i / n
                with self.lock:
                    self.sim.set_base_pos(start + (s * s * (3 - 2 * s)) * np.asarray(delta, float))
                self.step(0.005)

    def set_gravity(self, g) -> None:
        with self.lock:
            self.sim.set_gravity(g)
