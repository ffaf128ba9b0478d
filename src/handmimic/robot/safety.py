"""Safety shared by the client and the server: limits, finite values, speed limit, watchdog.

* :func:`check_joints` refuses unknown joints, non-numbers, NaN and infinity;
* :func:`clamp_joints` clamps to the description's limits (degrees);
* :class:`RateLimiter` limits joint speed (deg/s) between successive targets;
* :class:`SafetyController` is the server side: a goal (clamped command) and a
  setpoint that moves toward it no faster than the speed limit, plus a watchdog
  that holds the last posture, or opens the hand, when commands stop.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numpy as np

from handmimic.robot.description import RobotDescription


class JointError(ValueError):
    """A bad joint dict; ``code`` is the protocol error code (see docs/protocol.md)."""

    def __init__(self, code: str, message: str):
        super().__init__(message)
        self.code = code


def check_joints(joints, names) -> dict[str, float]:
    """Validate a ``{joint: degrees}`` dict: known names, finite real numbers.

    Raises :class:`JointError` with code ``bad_field`` (not a dict, or a value that
    is not a number), ``unknown_joint`` or ``not_finite``.
    """
    if not isinstance(joints, dict):
        raise JointError("bad_field", "'joints' must be an object of joint name -> degrees")
    out = {}
    known = names if isinstance(names, (set, frozenset, dict)) else set(names)
    for k, v in joints.items():
        if k not in known:
            raise JointError("unknown_joint", f"unknown joint {str(k)[:80]!r}")
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise JointError("bad_field", f"joint {k!r}: value must be a number of degrees")
        v = float(v)
        if not math.isfinite(v):
            raise JointError("not_finite", f"joint {k!r}: value must be finite (no NaN or infinity)")
        out[k] = v
    return out


def clamp_joints(joints: dict[str, float], limits: dict[str, tuple[float, float]]) -> tuple[dict[str, float], list[str]]:
    """Clamp to ``limits`` (degrees); returns the clamped dict and the names that were clamped."""
    out, clamped = {}, []
    for k, v in joints.items():
        lo, hi = limits[k]
        c = min(max(v, lo), hi)
        if c != v:
            clamped.append(k)
        out[k] = c
    return out, clamped


class RateLimiter:
    """Joint speed limit: each output moves at most ``max_speed_deg_s`` · dt from the last.

    ``step(target, t)`` takes a target dict (degrees) and the time in seconds;
    the first call passes the target through. Joints absent from a call keep
    their last value. ``max_speed_deg_s=None`` disables the limit.
    """

    def __init__(self, max_speed_deg_s: float | None = 360.0):
        if max_speed_deg_s is not None and not (max_speed_deg_s > 0 and math.isfinite(max_speed_deg_s)):
            raise ValueError("max_speed_deg_s must be a positive number of deg/s, or None")
        self.max_speed = max_speed_deg_s
        self.last: dict[str, float] = {}
        self._t: float | None = None

    def reset(self) -> None:
        self.last, self._t = {}, None

    def step(self, target: dict[str, float], t: float) -> dict[str, float]:
        dt = 0.0 if self._t is None else max(0.0, t - self._t)
        self._t = t
        out = dict(self.last)
        for k, v in target.items():
            prev = self.last.get(k)
            if prev is None or self.max_speed is None:
                out[k] = v
            else:
                d = self.max_speed * dt
                out[k] = prev + min(max(v - prev, -d), d)
        self.last = out
        return {k: out[k] for k in target} if target else {}


@dataclass
class SafetyConfig:
    """Server-side safety settings."""

    max_speed_deg_s: float | None = 360.0  # joint speed limit; None: off
    watchdog_s: float | None = 0.5  # no command for this long -> watchdog; None: off
    on_watchdog: str = "hold"  # "hold" the last posture, or "open" the hand

    def __post_init__(self):
        if self.max_speed_deg_s is not None and not (self.max_speed_deg_s > 0 and math.isfinite(self.max_speed_deg_s)):
            raise ValueError("safety max_speed_deg_s must be a positive number of deg/s, or None")
        if self.watchdog_s is not None and not (self.watchdog_s > 0 and math.isfinite(self.watchdog_s)):
            raise ValueError("safety watchdog_s must be a positive number of seconds, or None")
        if self.on_watchdog not in ("hold", "open"):
            raise ValueError("safety on_watchdog must be 'hold' or 'open'")


class SafetyController:
    """The server's guard between commands and the servos. Thread-safe.

    Holds the *goal* (last command, clamped) and the *setpoint* that the position
    servos track; :meth:`advance` moves the setpoint toward the goal at no more
    than the speed limit. Times are seconds on one clock chosen by the owner.
    """

    def __init__(self, desc: RobotDescription, config: SafetyConfig | None = None, t0: float = 0.0):
        self.desc = desc
        self.config = config or SafetyConfig()
        self.names = desc.joint_names
        self.index = {n: i for i, n in enumerate(self.names)}
        self.limits = desc.limits
        self._lo = np.array([j.min_deg for j in desc.joints])
        self._hi = np.array([j.max_deg for j in desc.joints])
        self._open = np.array([desc.pose("open")[n] for n in self.names])
        self.setpoint = self._open.copy()
        self.goal = self._open.copy()
        self._t = t0
        self._last_cmd = t0
        self.watchdog_tripped = False
        self.lock = threading.Lock()

    def _move(self, t: float) -> None:
        dt = max(0.0, t - self._t)
        self._t = max(self._t, t)
        if self.config.max_speed_deg_s is None:
            self.setpoint = self.goal.copy()
        else:
            d = self.config.max_speed_deg_s * dt
            self.setpoint = self.setpoint + np.clip(self.goal - self.setpoint, -d, d)

    def _advance(self, t: float) -> None:
        cfg = self.config
        if cfg.watchdog_s is not None and not self.watchdog_tripped:
            t_trip = self._last_cmd + cfg.watchdog_s
            if t > t_trip:
                self._move(t_trip)  # the posture reached at the moment the commands stopped counting
                self.watchdog_tripped = True
                # hold: stop where the hand is; open: go to the open pose (speed limited)
                self.goal = self.setpoint.copy() if cfg.on_watchdog == "hold" else self._open.copy()
        self._move(t)

    def advance(self, t: float) -> np.ndarray:
        """Move the setpoint to time ``t``; returns it, shape (n_joints,), degrees."""
        with self.lock:
            self._advance(t)
            return self.setpoint.copy()

    def command(self, joints: dict[str, float], t: float) -> dict:
        """Take a validated command at time ``t``.

        Returns ``applied`` (the setpoint now in force, all joints), ``target``
        (the clamped goal, all joints), ``clamped`` (names clamped), degrees,
        and ``resumed`` (the watchdog had tripped before this command).
        """
        with self.lock:
            self._advance(t)
            clamped = []
            for k, v in joints.items():
                i = self.index[k]
                c = min(max(v, self._lo[i]), self._hi[i])
                if c != v:
                    clamped.append(k)
                self.goal[i] = c
            self._last_cmd = t
            resumed = self.watchdog_tripped
            self.watchdog_tripped = False
            if self.config.max_speed_deg_s is None:
                self.setpoint = self.goal.copy()
            return {
                "applied": dict(zip(self.names, self.setpoint.tolist())),
                "target": dict(zip(self.names, self.goal.tolist())),
                "clamped": clamped,
                "resumed": resumed,
            }

    def state(self, t: float) -> dict:
        with self.lock:
            self._advance(t)
            return {
                "applied": dict(zip(self.names, self.setpoint.tolist())),
                "target": dict(zip(self.names, self.goal.tolist())),
                "watchdog": self.watchdog_tripped,
            }
