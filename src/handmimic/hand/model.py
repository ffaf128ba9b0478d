"""The human hand model of the paper's §4 (after Lee and Kunii [7]).

The whole hand is a 27-DOF skeleton whose location is the wrist's middle point
and whose orientation is the palm's. Each finger II-V (index, middle, ring,
little) has an MCP joint with abduction/adduction (AA) and flexion/extension
(FE), and PIP and DIP joints with FE only; the thumb is a 5-DOF chain with a
trapezio-metacarpal (TM) joint (AA+FE), an MCP joint (AA+FE) and an IP joint
(FE). With the 6 DOF of the palm that makes 27.

Constraints (all selectable, see :func:`clamp_joints`, :func:`couple_dip`):

* static, eq. 6: -15 <= MCP-AA <= 15 (middle MCP-AA = 0), 0 <= MCP-FE <= 90,
  0 <= PIP-FE <= 110, 0 <= DIP-FE <= 90, TM-AA = 0;
* dynamic, eq. 7: DIP = 2/3 PIP for fingers II-IV (one tendon drives both);
* planarity: once its AA is set, a finger II-V is a planar 3-link manipulator.
  The model is built that way: AA rotates about the palm normal at the MCP, and
  all flexions are about one axis in the palm plane.

Frames (DESIGN.md):

* the **palm frame** P of this module: origin at the wrist point, +y along the
  palm toward the middle finger, +z the palm normal pointing out of the palm (the
  side the fingers flex toward), +x = y x z, toward the thumb for a right hand.
  A left hand is the mirror image (x negated), so "toward the thumb" is -x there.
* a **finger-root frame** Ofr: origin at the finger's first flexion joint (MCP
  for II-V, TM for the thumb), z toward the flexion side (the palm normal for
  II-V), x along the finger in the initial pose; returned by
  :meth:`HandModel.root_frame` as (origin, axes) in P.
* the camera frame: a :class:`HandPose` (R, t) maps P to it, p_cam = R p + t.

The **fingertip point** is the centre of the sphere capping the distal phalanx
(the distal length below ends there, not at the skin), the **wrist point** the
origin of P. Angles are degrees at every public boundary; lengths are mm.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from handmimic.errors import HandmimicError

FINGERS = ("thumb", "index", "middle", "ring", "little")
TRACKED_FINGERS = ("thumb", "index", "middle", "ring")
POINTS = ("thumb", "index", "middle", "ring", "wrist")
LONG_FINGERS = ("index", "middle", "ring", "little")

# The solved joints of DESIGN.md, in its order (degrees in every file).
HUMAN_JOINTS = (
    "thumb_tm_fe", "thumb_mcp_aa", "thumb_mcp_fe", "thumb_ip_fe",
    "index_mcp_aa", "index_mcp_fe", "index_pip_fe", "index_dip_fe",
    "middle_mcp_aa", "middle_mcp_fe", "middle_pip_fe", "middle_dip_fe",
    "ring_mcp_aa", "ring_mcp_fe", "ring_pip_fe", "ring_dip_fe",
)
# Every joint of the model: the solved ones, the fixed TM-AA, and the little finger.
ALL_JOINTS = HUMAN_JOINTS + (
    "thumb_tm_aa",
    "little_mcp_aa", "little_mcp_fe", "little_pip_fe", "little_dip_fe",
)

# Static constraints, eq. 6 (degrees). The paper gives no thumb limits beyond
# TM-AA = 0; those below are the usual anatomical ranges (ours).
LIMITS: dict[str, tuple[float, float]] = {
    "thumb_tm_aa": (0.0, 0.0),
    "thumb_tm_fe": (0.0, 70.0),
    "thumb_mcp_aa": (-15.0, 15.0),
    "thumb_mcp_fe": (0.0, 70.0),
    "thumb_ip_fe": (0.0, 90.0),
}
for _f in LONG_FINGERS:
    LIMITS[f"{_f}_mcp_aa"] = (-15.0, 15.0)
    LIMITS[f"{_f}_mcp_fe"] = (0.0, 90.0)
    LIMITS[f"{_f}_pip_fe"] = (0.0, 110.0)
    LIMITS[f"{_f}_dip_fe"] = (0.0, 90.0)
LIMITS["middle_mcp_aa"] = (0.0, 0.0)

DIP_PIP_RATIO = 2.0 / 3.0  # eq. 7


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v)
    if n == 0:
        raise ValueError("zero-length direction")
    return v / n


@dataclass
class FingerParams:
    """One finger's geometry in the palm frame of a right hand (mm, degrees).

    root : (3,) position of the first flexion joint (MCP; TM for the thumb).
    lengths : 3 segment lengths, joint to joint; the last ends at the centre of
        the distal cap (the fingertip point). Thumb: metacarpal, proximal, distal.
    radii : 3 segment radii (half widths); the last is the tip-cap radius.
    splay_deg : rest direction in the palm plane, degrees from +y toward the thumb
        (fingers II-V).
    elevation_deg : rest direction's angle out of the palm plane toward +z
        (used by the thumb).
    flex_dir : (3,) for the thumb, the direction TM flexion moves the metacarpal
        toward (across the palm); orthogonalised against the rest direction.
    twist_deg : for the thumb, how far the MCP/IP flexion plane is turned about
        the metacarpal from the TM flexion plane (the thumb's pronation), so
        that those joints curl the tip down onto the palm.
    """

    root: tuple[float, float, float]
    lengths: tuple[float, float, float]
    radii: tuple[float, float, float]
    splay_deg: float = 0.0
    elevation_deg: float = 0.0
    flex_dir: tuple[float, float, float] = (0.0, 0.0, 1.0)
    twist_deg: float = 0.0

    def __post_init__(self):
        self.root = tuple(float(x) for x in self.root)
        self.lengths = tuple(float(x) for x in self.lengths)
        self.radii = tuple(float(x) for x in self.radii)
        self.flex_dir = tuple(float(x) for x in self.flex_dir)
        if len(self.root) != 3 or len(self.lengths) != 3 or len(self.radii) != 3:
            raise ValueError("a finger needs a 3-vector root, 3 lengths and 3 radii")
        if min(self.lengths) <= 0 or min(self.radii) <= 0:
            raise ValueError("finger lengths and radii must be positive (mm)")


def _default_fingers() -> dict[str, FingerParams]:
    # An adult hand of about 185 mm (wrist point to middle fingertip skin).
    return {
        "thumb": FingerParams(root=(21.0, 24.0, 7.0), lengths=(40.0, 31.0, 19.0),
                              radii=(11.0, 10.0, 9.5), splay_deg=50.0, elevation_deg=15.0,
                              flex_dir=(-0.95, 0.0, 0.3), twist_deg=50.0),
        "index": FingerParams(root=(24.0, 89.0, 0.0), lengths=(40.0, 23.0, 15.0),
                              radii=(9.0, 8.5, 8.0), splay_deg=7.0),
        "middle": FingerParams(root=(4.0, 93.0, 0.0), lengths=(45.0, 27.0, 16.0),
                               radii=(9.2, 8.7, 8.2), splay_deg=0.0),
        "ring": FingerParams(root=(-14.0, 88.0, 0.0), lengths=(42.0, 26.0, 15.0),
                             radii=(8.8, 8.3, 7.8), splay_deg=-7.0),
        "little": FingerParams(root=(-30.0, 79.0, 0.0), lengths=(33.0, 19.0, 13.0),
                               radii=(7.8, 7.3, 6.8), splay_deg=-15.0),
    }


@dataclass
class HandParams:
    """Segment lengths and widths of one user's hand (mm), with adult defaults.

    The palm is drawn as a flattened box of ``palm_width`` x ``palm_length`` x
    ``palm_thickness`` between the wrist point and the MCP row; the forearm as a
    capsule of ``forearm_radius`` going ``forearm_length`` down from the wrist.
    """

    side: str = "right"
    fingers: dict[str, FingerParams] = field(default_factory=_default_fingers)
    palm_width: float = 82.0
    palm_thickness: float = 26.0
    forearm_length: float = 220.0
    forearm_radius: float = 27.0

    def __post_init__(self):
        if self.side not in ("right", "left"):
            raise ValueError(f"hand side must be 'right' or 'left', not {self.side!r}")
        missing = [f for f in FINGERS if f not in self.fingers]
        if missing:
            raise ValueError(f"hand parameters lack the fingers {missing}")
        for name, f in list(self.fingers.items()):
            if isinstance(f, dict):
                self.fingers[name] = FingerParams(**f)
        if min(self.palm_width, self.palm_thickness, self.forearm_length, self.forearm_radius) <= 0:
            raise ValueError("palm and forearm sizes must be positive (mm)")

    @property
    def palm_length(self) -> float:
        """Wrist point to the middle finger's MCP joint (mm)."""
        return float(np.linalg.norm(self.fingers["middle"].root))

    def scaled(self, s: float) -> "HandParams":
        """The same hand, every length and width times ``s``."""
        p = copy.deepcopy(self)
        for f in p.fingers.values():
            f.root = tuple(s * x for x in f.root)
            f.lengths = tuple(s * x for x in f.lengths)
            f.radii = tuple(s * x for x in f.radii)
        p.palm_width *= s
        p.palm_thickness *= s
        p.forearm_length *= s
        p.forearm_radius *= s
        return p

    def to_dict(self) -> dict:
        return {
            "side": self.side,
            "palm_width": self.palm_width,
            "palm_thickness": self.palm_thickness,
            "forearm_length": self.forearm_length,
            "forearm_radius": self.forearm_radius,
            "fingers": {
                n: {"root": list(f.root), "lengths": list(f.lengths), "radii": list(f.radii),
                    "splay_deg": f.splay_deg, "elevation_deg": f.elevation_deg,
                    "flex_dir": list(f.flex_dir), "twist_deg": f.twist_deg}
                for n, f in self.fingers.items()
            },
        }

    @classmethod
    def from_dict(cls, d: dict) -> "HandParams":
        try:
            fingers = {n: FingerParams(**f) for n, f in d["fingers"].items()}
            kw = {k: d[k] for k in ("side", "palm_width", "palm_thickness",
                                    "forearm_length", "forearm_radius") if k in d}
            return cls(fingers=fingers, **kw)
        except (KeyError, TypeError, ValueError) as e:
            raise HandmimicError(f"bad hand parameters: {e}") from None


@dataclass
class HandPose:
    """Pose of the palm frame in the camera frame: p_cam = R @ p_palm + t (mm)."""

    R: np.ndarray = field(default_factory=lambda: np.eye(3))
    t: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        self.R = np.asarray(self.R, dtype=float).reshape(3, 3)
        self.t = np.asarray(self.t, dtype=float).reshape(3)

    def apply(self, p: np.ndarray) -> np.ndarray:
        """Palm-frame points (..., 3) -> camera frame (..., 3)."""
        return np.asarray(p) @ self.R.T + self.t

    @classmethod
    def facing_camera(cls, distance_mm: float = 500.0, roll_deg: float = 0.0,
                      offset=(0.0, 0.0)) -> "HandPose":
        """The initial pose (fig. 2): palm toward the camera, fingers up.

        The wrist point sits ``offset`` (x, y mm) off the optical axis at depth
        ``distance_mm``; ``roll_deg`` turns the hand about the viewing axis.
        """
        # palm x -> camera x, palm y (fingers) -> camera -y (up), palm z -> camera -z
        R0 = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]])
        c, s = np.cos(np.radians(roll_deg)), np.sin(np.radians(roll_deg))
        Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
        return cls(Rz @ R0, np.array([offset[0], offset[1], distance_mm], dtype=float))


def zero_joints() -> dict[str, float]:
    """The initial pose's joints: everything 0 (open hand, fingers slightly spread)."""
    return {j: 0.0 for j in ALL_JOINTS}


def clamp_joints(joints: dict[str, float]) -> dict[str, float]:
    """Static constraints, eq. 6: each joint clipped to its range (TM-AA = middle MCP-AA = 0)."""
    out = dict(joints)
    for name, (lo, hi) in LIMITS.items():
        if name in out:
            out[name] = float(min(max(out[name], lo), hi))
    out["thumb_tm_aa"] = 0.0
    out["middle_mcp_aa"] = 0.0
    return out


def couple_dip(joints: dict[str, float], fingers=("index", "middle", "ring", "little")) -> dict[str, float]:
    """Dynamic constraint, eq. 7: DIP-FE = 2/3 PIP-FE for the given fingers."""
    out = dict(joints)
    for f in fingers:
        out[f"{f}_dip_fe"] = DIP_PIP_RATIO * float(out.get(f"{f}_pip_fe", 0.0))
    return out


def constrain(joints: dict[str, float]) -> dict[str, float]:
    """Eq. 6 then eq. 7 (the model the paper solves in)."""
    return clamp_joints(couple_dip(clamp_joints(joints)))


def limit_violations(joints: dict[str, float], tol: float = 1e-6) -> list[str]:
    """Names of the joints outside eq. 6 (by more than ``tol`` degrees)."""
    bad = []
    for name, (lo, hi) in LIMITS.items():
        v = joints.get(name)
        if v is not None and not (lo - tol <= v <= hi + tol):
            bad.append(name)
    return bad


class HandModel:
    """Forward kinematics of the hand skeleton (§4).

    >>> m = HandModel()
    >>> pts = m.points(zero_joints(), HandPose.facing_camera(500))
    >>> sorted(pts)
    ['index', 'little', 'middle', 'ring', 'thumb', 'wrist']
    """

    def __init__(self, params: HandParams | None = None):
        self.params = params or HandParams()
        self._mirror = np.array([-1.0 if self.params.side == "left" else 1.0, 1.0, 1.0])
        self._frames = {f: self._rest_frame(f) for f in FINGERS}

    # -- frames ---------------------------------------------------------
    def _rest_frame(self, finger: str):
        """Right-hand root frame: origin, axes (columns x0 along the finger, y0, z0 flexion side)."""
        fp = self.params.fingers[finger]
        s, e = np.radians(fp.splay_deg), np.radians(fp.elevation_deg)
        x0 = np.array([np.sin(s) * np.cos(e), np.cos(s) * np.cos(e), np.sin(e)])
        if finger == "thumb":
            v = np.asarray(fp.flex_dir, dtype=float)
            z0 = _unit(v - (v @ x0) * x0)
        else:
            z0 = np.array([0.0, 0.0, 1.0])
            z0 = _unit(z0 - (z0 @ x0) * x0)
        y0 = np.cross(z0, x0)
        return np.asarray(fp.root, dtype=float), np.stack([x0, y0, z0], axis=1)

    def root_frame(self, finger: str) -> tuple[np.ndarray, np.ndarray]:
        """Finger-root frame Ofr in the palm frame: origin (3,) mm and axes (3,3), columns x, y, z.

        For a left hand the frame is mirrored (its determinant is -1), so that
        the chain formulas and the sign of AA (positive toward the thumb) are the
        same for both hands.
        """
        o, A = self._frames[finger]
        return o * self._mirror, A * self._mirror[:, None]

    # -- kinematics -----------------------------------------------------
    def chain_local(self, finger: str, joints: dict[str, float]) -> np.ndarray:
        """Joint positions of one finger in its root frame, shape (4, 3), mm.

        Rows: root joint, the two middle joints, the fingertip point. Fingers
        II-V: MCP, PIP, DIP, tip; thumb: TM, MCP, IP, tip.
        """
        L = self.params.fingers[finger].lengths
        g = lambda k: np.radians(float(joints.get(f"{finger}_{k}", 0.0)))  # noqa: E731
        if finger == "thumb":
            # TM-FE sweeps the metacarpal in the (x0, z0) plane, across the palm
            # (TM-AA = 0, eq. 6). MCP and IP flex in a plane turned by the thumb's
            # twist about the metacarpal; MCP-AA tilts the chain out of that plane.
            tm = g("tm_fe")
            tw = np.radians(self.params.fingers["thumb"].twist_deg)
            m = np.array([np.cos(tm), 0.0, np.sin(tm)])
            zl = np.array([-np.sin(tm), 0.0, np.cos(tm)])
            c = np.cos(tw) * zl + np.sin(tw) * np.array([0.0, 1.0, 0.0])
            side = np.cross(c, m)
            a = g("mcp_aa")
            xl = np.cos(a) * m + np.sin(a) * side
            p0 = np.zeros(3)
            p1 = p0 + L[0] * m
            f1 = g("mcp_fe")
            f2 = f1 + g("ip_fe")
            p2 = p1 + L[1] * (np.cos(f1) * xl + np.sin(f1) * c)
            p3 = p2 + L[2] * (np.cos(f2) * xl + np.sin(f2) * c)
            return np.stack([p0, p1, p2, p3])
        a = g("mcp_aa")
        # positive AA toward the thumb, i.e. toward -y0 of the root frame
        x1 = np.array([np.cos(a), -np.sin(a), 0.0])
        z = np.array([0.0, 0.0, 1.0])
        t1 = g("mcp_fe")
        t2 = t1 + g("pip_fe")
        t3 = t2 + g("dip_fe")
        p0 = np.zeros(3)
        p1 = p0 + L[0] * (np.cos(t1) * x1 + np.sin(t1) * z)
        p2 = p1 + L[1] * (np.cos(t2) * x1 + np.sin(t2) * z)
        p3 = p2 + L[2] * (np.cos(t3) * x1 + np.sin(t3) * z)
        return np.stack([p0, p1, p2, p3])

    def chain(self, finger: str, joints: dict[str, float], pose: HandPose | None = None) -> np.ndarray:
        """Joint positions of one finger, shape (4, 3), mm, in the palm frame or, given a pose, the camera frame."""
        o, A = self.root_frame(finger)
        p = self.chain_local(finger, joints) @ A.T + o
        return pose.apply(p) if pose is not None else p

    def skeleton(self, joints: dict[str, float], pose: HandPose | None = None) -> dict[str, np.ndarray]:
        """Every finger's chain (4, 3) and the wrist point (3,), palm or camera frame, mm."""
        out = {f: self.chain(f, joints, pose) for f in FINGERS}
        w = np.zeros(3)
        out["wrist"] = pose.apply(w) if pose is not None else w
        return out

    def points(self, joints: dict[str, float], pose: HandPose | None = None) -> dict[str, np.ndarray]:
        """The tracked points of DESIGN.md (and the little tip): name -> (3,) mm."""
        sk = self.skeleton(joints, pose)
        pts = {f: sk[f][-1] for f in FINGERS}
        pts["wrist"] = sk["wrist"]
        return pts


# -- hand.yaml ------------------------------------------------------------
def save_hand(params: HandParams, path: str | Path, extra: dict | None = None) -> None:
    """Write a hand file (YAML): the parameters and any extra calibration data."""
    import yaml

    data = {"hand": params.to_dict()}
    if extra:
        data.update(extra)
    Path(path).write_text(yaml.safe_dump(data, sort_keys=False))


def load_hand(path: str | Path) -> tuple[HandParams, dict]:
    """Read a hand file written by :func:`save_hand`; returns (params, the other keys)."""
    from handmimic.config import read_yaml

    p = Path(path)
    data = read_yaml(p, "hand file")
    if not isinstance(data, dict) or "hand" not in data:
        raise HandmimicError(f"hand file {p} has no 'hand' key")
    params = HandParams.from_dict(data.pop("hand"))
    return params, data
