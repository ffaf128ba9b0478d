"""Robot hand descriptions: a YAML file naming an MJCF, its joints, limits and fingertips.

A description is what the mapping, the client, the server and the simulator
share about a robot hand. The packaged ``disthand`` (``data/robots/disthand.yaml``)
is the default; another hand is added by writing a YAML file of the same shape
(see that file) next to its MJCF::

    name: myhand
    mjcf: myhand.xml              # relative to the YAML file
    base_body: hand_base          # body whose frame is the hand frame
    joints: [{name: j1, min: -10, max: 90}, ...]      # degrees
    fingertips: {thumb: thumb_tip, index: index_tip}  # MJCF sites
    poses: {open: {}, closed: {j1: 80}}               # optional, degrees
    mapping: {j1: {from: {index_mcp_fe: 1.0}, gain: 1.0, offset: 0.0}}
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path


from handmimic.config import read_yaml
from handmimic.errors import HandmimicError

ROBOTS_DIR = Path(__file__).resolve().parents[1] / "data" / "robots"


@dataclass(frozen=True)
class JointSpec:
    """One robot joint and its safety limits in degrees."""

    name: str
    min_deg: float
    max_deg: float

    def __post_init__(self):
        if not (math.isfinite(self.min_deg) and math.isfinite(self.max_deg)):
            raise HandmimicError(f"joint {self.name!r}: limits must be finite numbers of degrees")
        if self.min_deg > self.max_deg:
            raise HandmimicError(f"joint {self.name!r}: min ({self.min_deg}) is above max ({self.max_deg})")

    def clamp(self, value_deg: float) -> float:
        return min(max(value_deg, self.min_deg), self.max_deg)


@dataclass
class RobotDescription:
    """A robot hand: its MJCF model, joints (degrees), fingertip sites and named poses.

    Attributes
    ----------
    name : str
    mjcf : Path, the MJCF file of the hand alone (hand frame = ``base_body``'s frame)
    joints : list[JointSpec], in actuator order
    fingertips : dict finger -> MJCF site name (centre of the distal cap)
    base_body : str
    poses : dict pose name -> {joint: degrees}; every pose holds all joints
    mapping : dict, the raw ``mapping:`` section (see :mod:`handmimic.robot.mapping`)
    source : Path of the YAML file it came from
    """

    name: str
    mjcf: Path
    joints: list[JointSpec]
    fingertips: dict[str, str]
    base_body: str = "hand_base"
    poses: dict[str, dict[str, float]] = field(default_factory=dict)
    mapping: dict = field(default_factory=dict)
    source: Path | None = None

    @property
    def joint_names(self) -> list[str]:
        return [j.name for j in self.joints]

    @property
    def limits(self) -> dict[str, tuple[float, float]]:
        """Joint name -> (min_deg, max_deg)."""
        return {j.name: (j.min_deg, j.max_deg) for j in self.joints}

    def joint(self, name: str) -> JointSpec:
        for j in self.joints:
            if j.name == name:
                return j
        raise KeyError(name)

    def pose(self, name: str) -> dict[str, float]:
        """A named posture, all joints, degrees (``open`` is all zeros clamped if absent)."""
        if name in self.poses:
            return dict(self.poses[name])
        if name == "open":
            return {j.name: j.clamp(0.0) for j in self.joints}
        raise HandmimicError(f"robot {self.name!r} has no pose {name!r}; it has {sorted(self.poses)}")

    @classmethod
    def load(cls, name_or_path: str | Path = "disthand") -> "RobotDescription":
        """Load a packaged robot by name (``disthand``) or a YAML description by path."""
        p = Path(name_or_path)
        if p.suffix not in (".yaml", ".yml"):
            cand = ROBOTS_DIR / f"{name_or_path}.yaml"
            if not cand.is_file():
                known = sorted(x.stem for x in ROBOTS_DIR.glob("*.yaml"))
                raise HandmimicError(
                    f"unknown robot {str(name_or_path)!r}: give a packaged name ({', '.join(known)}) "
                    "or the path of a robot YAML file"
                )
            p = cand
        return cls.from_dict(read_yaml(p, "robot description"), source=p)

    @classmethod
    def from_dict(cls, raw: dict, source: Path | None = None) -> "RobotDescription":
        where = str(source) if source else "robot description"
        if not isinstance(raw, dict):
            raise HandmimicError(f"{where}: expected a mapping with keys name, mjcf, joints, fingertips")
        for key in ("name", "mjcf", "joints", "fingertips"):
            if key not in raw:
                raise HandmimicError(f"{where}: missing key {key!r}")
        base = source.parent if source else Path.cwd()
        mjcf = Path(raw["mjcf"])
        if not mjcf.is_absolute():
            mjcf = base / mjcf
        if not mjcf.is_file():
            raise HandmimicError(f"{where}: key 'mjcf' names {mjcf}, which does not exist")
        joints = []
        for i, j in enumerate(raw["joints"] or []):
            try:
                joints.append(JointSpec(str(j["name"]), float(j["min"]), float(j["max"])))
            except (KeyError, TypeError, ValueError):
                raise HandmimicError(f"{where}: joints[{i}] needs name, min and max (degrees)") from None
        if not joints:
            raise HandmimicError(f"{where}: 'joints' is empty")
        names = [j.name for j in joints]
        if len(set(names)) != len(names):
            raise HandmimicError(f"{where}: joint names repeat")
        tips = raw["fingertips"]
        if not isinstance(tips, dict) or not tips:
            raise HandmimicError(f"{where}: 'fingertips' must map finger names to MJCF site names")
        poses = {}
        for pname, pose in (raw.get("poses") or {}).items():
            pose = pose or {}
            bad = sorted(set(pose) - set(names))
            if bad:
                raise HandmimicError(f"{where}: pose {pname!r} names unknown joints {bad}")
            poses[pname] = {j.name: j.clamp(float(pose.get(j.name, 0.0))) for j in joints}
        desc = cls(
            name=str(raw["name"]),
            mjcf=mjcf,
            joints=joints,
            fingertips={str(k): str(v) for k, v in tips.items()},
            base_body=str(raw.get("base_body", "hand_base")),
            poses=poses,
            mapping=dict(raw.get("mapping") or {}),
            source=source,
        )
        desc._check_against_mjcf(where)
        return desc

    def _check_against_mjcf(self, where: str) -> None:
        """Every joint, actuator and site exists; the YAML limits lie in the MJCF ranges."""
        import mujoco

        try:
            model = mujoco.MjModel.from_xml_path(str(self.mjcf))
        except Exception as e:  # MuJoCo's parser messages are specific; pass them on
            raise HandmimicError(f"{self.mjcf}: MuJoCo cannot load it: {str(e).splitlines()[0]}") from None
        for j in self.joints:
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j.name)
            if jid < 0:
                raise HandmimicError(f"{where}: joint {j.name!r} is not in {self.mjcf.name}")
            if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, j.name) < 0:
                raise HandmimicError(f"{where}: joint {j.name!r} has no actuator of the same name in {self.mjcf.name}")
            lo, hi = (math.degrees(x) for x in model.jnt_range[jid])
            if model.jnt_limited[jid] and (j.min_deg < lo - 1e-6 or j.max_deg > hi + 1e-6):
                raise HandmimicError(
                    f"{where}: joint {j.name!r} limits [{j.min_deg}, {j.max_deg}] leave the MJCF range [{lo:.6g}, {hi:.6g}]"
                )
        for f, s in self.fingertips.items():
            if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, s) < 0:
                raise HandmimicError(f"{where}: fingertip {f!r} names site {s!r}, which is not in {self.mjcf.name}")
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, self.base_body) < 0:
            raise HandmimicError(f"{where}: base_body {self.base_body!r} is not in {self.mjcf.name}")

    def welcome_joints(self) -> list[dict]:
        """The joints as the protocol's welcome message lists them (degrees)."""
        return [{"name": j.name, "min": j.min_deg, "max": j.max_deg} for j in self.joints]
