"""The human-to-robot mapping unit (paper §4.1, the last step before the robot link).

Two modes:

* ``joints`` (default): each robot joint is a linear function of human joints,
  ``robot = offset + gain · Σ weight_i · human_i`` (degrees), clamped to the
  robot's limits. The table comes from the robot description's ``mapping:``
  section (the DIST-Hand follows the human hand one to one, with the human
  ranges of eq. 6 scaled into the robot's) or from a :class:`MappingConfig`.
* ``fingertips``: the robot's joints are solved so that its fingertips reach the
  human fingertips scaled to the robot's size (:mod:`handmimic.robot.fingertips`).

A joint-speed limit (:class:`RateLimiter`) can follow either mode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path


from handmimic.config import read_yaml
from handmimic.errors import HandmimicError
from handmimic.robot.description import RobotDescription
from handmimic.robot.safety import RateLimiter

__all__ = ["HUMAN_JOINTS", "JointMap", "MappingConfig", "RobotMapper", "RateLimiter"]

# DESIGN.md "Names": the human joints the hand solver produces, degrees.
HUMAN_JOINTS = ("thumb_tm_fe", "thumb_mcp_aa", "thumb_mcp_fe", "thumb_ip_fe") + tuple(
    f"{f}_{j}" for f in ("index", "middle", "ring") for j in ("mcp_aa", "mcp_fe", "pip_fe", "dip_fe")
)
# Eq. 6 ranges (thumb joints take the flexion ranges of the fingers' joints).
HUMAN_LIMITS = {
    **{f"{f}_mcp_aa": (-15.0, 15.0) for f in ("index", "middle", "ring")},
    **{f"{f}_mcp_fe": (0.0, 90.0) for f in ("index", "middle", "ring")},
    **{f"{f}_pip_fe": (0.0, 110.0) for f in ("index", "middle", "ring")},
    **{f"{f}_dip_fe": (0.0, 90.0) for f in ("index", "middle", "ring")},
    "thumb_tm_fe": (0.0, 90.0),
    "thumb_mcp_aa": (-15.0, 15.0),
    "thumb_mcp_fe": (0.0, 90.0),
    "thumb_ip_fe": (0.0, 90.0),
}


@dataclass
class JointMap:
    """One robot joint as a function of human joints, degrees."""

    joint: str  # robot joint name
    sources: dict[str, float]  # human joint -> weight
    gain: float = 1.0
    offset: float = 0.0  # degrees

    def __post_init__(self):
        bad = sorted(set(self.sources) - set(HUMAN_JOINTS))
        if bad:
            raise HandmimicError(f"mapping of {self.joint!r}: unknown human joints {bad}; use the names of DESIGN.md")
        for v in (self.gain, self.offset, *self.sources.values()):
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise HandmimicError(f"mapping of {self.joint!r}: gain, offset and weights must be finite numbers")


@dataclass
class MappingConfig:
    """Settings of the mapping unit; the defaults work on the DIST-Hand.

    ``joints`` None takes the robot description's ``mapping:`` section.
    """

    mode: str = "joints"  # "joints" or "fingertips"
    joints: list[JointMap] | None = None
    max_speed_deg_s: float | None = None  # rate limit applied by map(..., t=...); None: off
    # fingertip mode
    scale: float | None = None  # robot mm per human mm; None: robot hand length / human_hand_length_mm
    human_hand_length_mm: float = 185.0  # wrist point to the middle fingertip, open hand
    iterations: int = 30
    tolerance_mm: float = 0.2
    dip_pip_ratio: float | None = 2.0 / 3.0  # eq. 7 as a soft preference; None: off
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.mode not in ("joints", "fingertips"):
            raise HandmimicError(f"mapping mode must be 'joints' or 'fingertips', not {self.mode!r}")
        if self.max_speed_deg_s is not None and not (self.max_speed_deg_s > 0):
            raise HandmimicError("mapping max_speed_deg_s must be positive (deg/s) or null")
        if self.scale is not None and not (self.scale > 0 and math.isfinite(self.scale)):
            raise HandmimicError("mapping scale must be a positive number (robot mm per human mm) or null")
        if not (self.human_hand_length_mm > 0):
            raise HandmimicError("mapping human_hand_length_mm must be positive (mm)")
        if not (1 <= int(self.iterations) <= 1000):
            raise HandmimicError("mapping iterations must be 1..1000")

    @classmethod
    def from_dict(cls, raw: dict | None) -> "MappingConfig":
        raw = dict(raw or {})
        joints = raw.pop("joints", None)
        known = {f for f in cls.__dataclass_fields__ if f not in ("joints", "extra")}
        bad = sorted(set(raw) - known)
        if bad:
            raise HandmimicError(f"mapping config: unknown keys {bad}; known: {sorted(known | {'joints'})}")
        cfg = cls(**raw)
        if joints is not None:
            cfg.joints = joint_maps_from_dict(joints)
        return cfg

    @classmethod
    def from_yaml(cls, path: str | Path) -> "MappingConfig":
        return cls.from_dict(read_yaml(path, "mapping config"))


def joint_maps_from_dict(raw: dict) -> list[JointMap]:
    """``{robot_joint: {from: {human: weight}, gain: g, offset: o}}`` -> list of :class:`JointMap`."""
    if not isinstance(raw, dict):
        raise HandmimicError("mapping: expected robot joint -> {from: {human joint: weight}, gain, offset}")
    out = []
    for joint, spec in raw.items():
        spec = spec or {}
        src = spec.get("from", {})
        if isinstance(src, str):
            src = {src: 1.0}
        if not isinstance(src, dict):
            raise HandmimicError(f"mapping of {joint!r}: 'from' must map human joints to weights")
        out.append(JointMap(str(joint), {str(k): float(v) for k, v in src.items()},
                            float(spec.get("gain", 1.0)), float(spec.get("offset", 0.0))))
    return out


class RobotMapper:
    """Human joints (or fingertips) -> robot joint targets inside the robot's limits.

    Parameters
    ----------
    description : the robot
    config : :class:`MappingConfig`, a dict of its fields, or None (defaults)
    """

    def __init__(self, description: RobotDescription, config: MappingConfig | dict | None = None):
        if isinstance(config, dict):
            config = MappingConfig.from_dict(config)
        self.desc = description
        self.config = config or MappingConfig()
        maps = self.config.joints if self.config.joints is not None else joint_maps_from_dict(description.mapping)
        names = set(description.joint_names)
        bad = sorted({m.joint for m in maps} - names)
        if bad:
            raise HandmimicError(f"mapping names robot joints {bad} that {description.name!r} does not have")
        self.maps = {m.joint: m for m in maps}
        self.limits = description.limits
        self._human = {h: 0.0 for h in HUMAN_JOINTS}
        self.rate = RateLimiter(self.config.max_speed_deg_s) if self.config.max_speed_deg_s else None
        self._fingertips = None

    def map(self, human: dict[str, float], t: float | None = None) -> dict[str, float]:
        """Human joint angles (DESIGN.md names, degrees) -> every robot joint, degrees, within limits.

        A missing or non-finite human joint keeps its previous value (0 at
        first); unknown keys are ignored. With ``t`` (seconds) and
        ``config.max_speed_deg_s`` the output is also speed limited.
        """
        for k, v in human.items():
            if k in self._human and v is not None:
                try:
                    v = float(v)
                except (TypeError, ValueError):
                    continue
                if math.isfinite(v):
                    self._human[k] = v
        out = {}
        for j in self.desc.joints:
            m = self.maps.get(j.name)
            v = 0.0 if m is None else m.offset + m.gain * sum(w * self._human[h] for h, w in m.sources.items())
            out[j.name] = j.clamp(v)
        return self._limit(out, t)

    def _limit(self, out: dict[str, float], t: float | None) -> dict[str, float]:
        if self.rate is not None and t is not None:
            out = self.rate.step(out, t)
            out = {k: self.desc.joint(k).clamp(v) for k, v in out.items()}
        return out

    @property
    def fingertip_solver(self):
        if self._fingertips is None:
            from handmimic.robot.fingertips import FingertipSolver

            self._fingertips = FingertipSolver(self.desc, self.config)
        return self._fingertips

    def map_fingertips(self, tips_mm: dict, t: float | None = None) -> dict[str, float]:
        """Human fingertips in the hand frame (mm; see :mod:`handmimic.robot.fingertips`) -> robot joints."""
        return self._limit(self.fingertip_solver.solve(tips_mm), t)

    def rate_limiter(self, max_speed_deg_s: float = 360.0) -> RateLimiter:
        """A fresh joint speed limiter (deg/s) for a caller that limits on its own clock."""
        return RateLimiter(max_speed_deg_s)
