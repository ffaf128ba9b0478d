"""The robot link: the pipeline's client of the wire protocol (docs/protocol.md).

:class:`RobotLink` never blocks its caller. :meth:`RobotLink.send` validates,
clamps and (optionally) speed-limits a command, stores it as *the latest* and
returns; a background thread connects, says hello, sends the latest command,
waits for its ``state`` reply (one command in flight: commands sent while one
is in flight are replaced by newer ones, the latest wins), measures the round
trip, and reconnects with exponential back-off when the server goes away
(re-sending the latest command once it is back).
"""

from __future__ import annotations

import logging
import math
import select
import socket
import threading
import time
from collections import deque
from urllib.parse import urlparse

import numpy as np

from handmimic.errors import HandmimicError
from handmimic.robot import protocol
from handmimic.robot.protocol import LineReader, ProtocolError
from handmimic.robot.safety import RateLimiter

log = logging.getLogger(__name__)


def parse_url(url: str) -> tuple[str, int]:
    """``tcp://HOST:PORT`` (or ``HOST:PORT``) -> (host, port)."""
    u = urlparse(url if "://" in url else f"tcp://{url}")
    if u.scheme != "tcp" or not u.hostname or u.port is None:
        raise HandmimicError(f"robot address {url!r} must look like tcp://127.0.0.1:7373")
    return u.hostname, u.port


class _Closed(Exception):
    pass


class RobotLink:
    """Non-blocking client of a robot controller or of ``handmimic sim``.

    Parameters
    ----------
    url : ``tcp://HOST:PORT``
    token : sent in the hello (a server started with ``--token`` needs it)
    robot : a :class:`~handmimic.robot.description.RobotDescription` whose limits
        apply before the first welcome (the welcome's limits apply after it)
    max_speed_deg_s : client-side joint speed limit; None: only the server's
    reply_timeout_s : a reply later than this means the connection is dead
    backoff_s : (first, max) wait between reconnection attempts
    idle_s, on_idle : when no :meth:`send` for ``idle_s`` seconds and ``on_idle``
        is ``"open"``, send the open posture once (the server's watchdog also guards)
    """

    def __init__(self, url: str = "tcp://127.0.0.1:7373", token: str | None = None, robot=None,
                 max_speed_deg_s: float | None = None, connect_timeout_s: float = 1.0,
                 reply_timeout_s: float = 2.0, backoff_s: tuple[float, float] = (0.05, 2.0),
                 idle_s: float | None = None, on_idle: str = "hold", autostart: bool = True):
        self.host, self.port = parse_url(url)
        self.url = f"tcp://{self.host}:{self.port}"
        self.token = token
        if on_idle not in ("hold", "open"):
            raise HandmimicError("on_idle must be 'hold' or 'open'")
        self.on_idle, self.idle_s = on_idle, idle_s
        self.connect_timeout_s, self.reply_timeout_s = connect_timeout_s, reply_timeout_s
        self.backoff_s = backoff_s
        self._limits: dict[str, tuple[float, float]] | None = robot.limits if robot is not None else None
        self._open = robot.pose("open") if robot is not None else None
        self._rate = RateLimiter(max_speed_deg_s) if max_speed_deg_s else None
        self._cond = threading.Condition()
        self._latest: dict | None = None  # joints to send next (None: nothing pending)
        self._last_sent_joints: dict | None = None
        self._last_user_send = time.monotonic()
        self._idle_sent = False
        self._seq = 0
        self._stop = threading.Event()
        self._sock: socket.socket | None = None
        self._rtt = deque(maxlen=10000)
        self.connected = False
        self.welcome: dict | None = None
        self.last_state: dict | None = None
        self.last_error: dict | None = None
        self.refused = 0  # non-finite joint values dropped by send()
        self.replaced = 0  # commands overwritten by a newer one before being sent
        self.reconnects = 0
        self._thread = threading.Thread(target=self._run, name="robot-link", daemon=True)
        if autostart:
            self._thread.start()

    # -- the caller's side ---------------------------------------------------------
    def send(self, joints: dict[str, float], t: float | None = None) -> None:
        """Queue a command (joint -> degrees); returns at once. The latest command wins.

        Non-finite values are dropped (counted in :attr:`refused`); values are
        clamped to the robot's limits once they are known; an unknown joint
        name (once the welcome is known) raises ``ValueError``.
        """
        clean = {}
        for k, v in joints.items():
            try:
                v = float(v)
            except (TypeError, ValueError):
                raise ValueError(f"joint {k!r}: value must be a number of degrees") from None
            if not math.isfinite(v):
                self.refused += 1
                continue
            clean[k] = v
        limits = self._limits
        if limits is not None:
            unknown = sorted(set(clean) - set(limits))
            if unknown:
                raise ValueError(f"unknown robot joints {unknown}; the robot has {sorted(limits)}")
            clean = {k: min(max(v, limits[k][0]), limits[k][1]) for k, v in clean.items()}
        now = time.monotonic()
        if self._rate is not None:
            clean = self._rate.step(clean, now)
        with self._cond:
            if self._latest is not None:
                self.replaced += 1
                merged = dict(self._latest)
                merged.update(clean)
                clean = merged
            self._latest = clean
            self._last_user_send = now
            self._idle_sent = False
            self._cond.notify()

    def latency_ms(self) -> dict:
        """Round-trip statistics of the last 10,000 commands: p50, p99, mean, max (ms) and n."""
        a = np.array(self._rtt, float)
        if a.size == 0:
            return {"p50": None, "p99": None, "mean": None, "max": None, "n": 0}
        return {"p50": float(np.percentile(a, 50)), "p99": float(np.percentile(a, 99)),
                "mean": float(a.mean()), "max": float(a.max()), "n": int(a.size)}

    def wait_connected(self, timeout: float = 5.0) -> bool:
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end:
            if self.connected:
                return True
            time.sleep(0.005)
        return self.connected

    def wait_state(self, seq_after: int | None = None, timeout: float = 5.0) -> dict | None:
        """Wait for a state newer than ``seq_after`` (default: any); returns it or None."""
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end:
            st = self.last_state
            if st is not None and (seq_after is None or st.get("seq", -1) > seq_after):
                return st
            time.sleep(0.001)
        return None

    @property
    def seq(self) -> int:
        """The sequence number of the last command sent."""
        return self._seq

    def close(self) -> None:
        """Stop the I/O thread and close the connection."""
        self._stop.set()
        with self._cond:
            self._cond.notify()
        s = self._sock
        if s is not None:
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        if self._thread.is_alive():
            self._thread.join(timeout=5)
        self.connected = False

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- the I/O thread ---------------------------------------------------------------
    def _run(self) -> None:
        delay = self.backoff_s[0]
        while not self._stop.is_set():
            try:
                self._session()
                delay = self.backoff_s[0]
            except (OSError, _Closed, ProtocolError) as e:
                if self.connected:
                    log.info("robot link to %s lost: %s", self.url, e)
            finally:
                self.connected = False
                s, self._sock = self._sock, None
                if s is not None:
                    s.close()
            if self._stop.wait(delay):
                break
            delay = min(delay * 2, self.backoff_s[1])
            self.reconnects += 1

    def _session(self) -> None:
        s = socket.create_connection((self.host, self.port), timeout=self.connect_timeout_s)
        s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        s.settimeout(self.reply_timeout_s)
        self._sock = s
        reader = LineReader()
        pending: deque = deque()

        def read_msg() -> dict:
            while not pending:
                data = s.recv(65536)
                if not data:
                    raise _Closed("server closed the connection")
                for item in reader.feed(data):
                    if isinstance(item, ProtocolError):
                        raise item
                    pending.append(protocol.parse_reply(item))
            return pending.popleft()

        hello = {"type": "hello", "version": protocol.VERSION, "client": "handmimic"}
        if self.token is not None:
            hello["token"] = self.token
        s.sendall(protocol.encode(hello))
        msg = read_msg()
        if msg.get("type") != "welcome":
            self.last_error = msg
            raise _Closed(f"hello refused: {msg.get('code')}: {msg.get('message')}")
        self.welcome = msg
        self._limits = {j["name"]: (float(j["min"]), float(j["max"])) for j in msg["joints"]}
        self._open = {n: min(max(0.0, lo), hi) for n, (lo, hi) in self._limits.items()}
        self.connected = True
        with self._cond:
            if self._latest is None and self._last_sent_joints is not None:
                self._latest = dict(self._last_sent_joints)  # the robot takes the latest posture again
        while not self._stop.is_set():
            with self._cond:
                if self._latest is None:
                    self._cond.wait(timeout=0.05)
                joints = self._latest
                self._latest = None
                if joints is None and self._idle_due():
                    joints = dict(self._open)
                    self._idle_sent = True
            if joints is None:
                self._poll_closed(s, reader, pending)
                continue
            self._seq += 1
            seq = self._seq
            cmd = {"type": "command", "seq": seq, "t": time.time(), "joints": joints}
            t_send = time.perf_counter()
            s.sendall(protocol.encode(cmd))
            self._last_sent_joints = joints
            while True:
                msg = read_msg()
                if msg.get("seq") == seq and msg.get("type") in ("state", "error"):
                    break
            if msg["type"] == "state":
                self._rtt.append((time.perf_counter() - t_send) * 1000.0)
                self.last_state = msg
            else:
                self.last_error = msg

    @staticmethod
    def _poll_closed(s: socket.socket, reader: LineReader, pending: deque) -> None:
        """While idle, notice a server that went away (so :attr:`connected` tells the truth)."""
        r, _, _ = select.select([s], [], [], 0)
        if r:
            data = s.recv(65536)
            if not data:
                raise _Closed("server closed the connection")
            for item in reader.feed(data):
                if not isinstance(item, ProtocolError):
                    pending.append(protocol.parse_reply(item))

    def _idle_due(self) -> bool:
        return (self.on_idle == "open" and self.idle_s is not None and not self._idle_sent
                and self._open is not None and time.monotonic() - self._last_user_send > self.idle_s)
