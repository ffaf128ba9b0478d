"""The MuJoCo scene of the synthetic renderer: a hand of capsules and ellipsoids seen by a rig.

The world frame of the scene is the **left camera frame** (OpenCV: x right,
y down, z forward), in metres inside MuJoCo (mm everywhere else; the factor
is :data:`MM`). Each finger segment is a capsule in its own mocap body, placed
per frame from :meth:`HandModel.skeleton`: a capsule between joint ``i`` and
``i+1`` of radius ``FingerParams.radii[i]``, so the distal capsule's end cap is
the sphere whose centre is the fingertip point (DESIGN.md). The palm, the wrist
and the forearm are one rigid mocap body (palm frame P of ``hand/model.py``):
a flattened ellipsoid, metacarpal capsules and a knuckle bar bridging the
wrist and the MCP row, a thenar ellipsoid, a wrist ellipsoid and a forearm
capsule.

The MuJoCo cameras take the rig's intrinsics (``focalpixel``,
``principalpixel``, ``sensorsize``, ``resolution``) and pose: MuJoCo cameras
look along their -z with +y up, so a camera's axes in the left frame are
``R^T diag(1, -1, -1)``. Measured on mujoco 4.0: ``principalpixel`` is the
offset of the principal point from the image centre ``((W-1)/2, (H-1)/2)``
with **both** signs opposite to OpenCV's (u right, v down), i.e.
``principalpixel = ((W-1)/2 - cx, (H-1)/2 - cy)``; tests/test_synth_render.py
checks the result to < 0.5 px.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from handmimic.hand.model import FINGERS, LONG_FINGERS, HandModel, HandParams, HandPose

MM = 1e-3  # MuJoCo lengths are metres; the rest of handmimic uses mm
WALL_GROUP = 2  # geom group of the background wall (rendered; left out of visibility rays)

# Per-finger capsule bodies, in this order (segment i of finger f: "f{i}").
SEGMENTS: tuple[tuple[str, int], ...] = tuple((f, i) for f in FINGERS for i in range(3))


@dataclass
class Look:
    """Photometric variation of the rendered images (the robustness knobs).

    Attributes
    ----------
    skin : float
        Grey albedo of the skin, 0..1.
    ambient, diffuse, specular : float
        Light terms (0..1) of the one directional light; ``specular`` is also the
        skin's shininess weight.
    light_dir : (3,)
        Direction the light travels, left camera frame (default: from behind
        and above the cameras onto the hand).
    background : float
        Grey level 0..1 of a plain, evenly lit wall behind the hand; 0 = black
        (the paper's dark background, no wall).
    wall_distance_mm : float
        Depth of that wall in the left camera frame, mm.
    noise_sigma : float
        Standard deviation of additive Gaussian noise, grey levels (0 = none).
    blur_sigma : float
        Gaussian blur of the rendered image, px (0 = none).
    seed : int
        Seed of the noise generator (the same seed gives the same noise).
    """

    skin: float = 0.78
    ambient: float = 0.25
    diffuse: float = 0.75
    specular: float = 0.08
    light_dir: tuple[float, float, float] = (0.25, 0.35, 1.0)
    background: float = 0.0
    wall_distance_mm: float = 1500.0
    noise_sigma: float = 0.0
    blur_sigma: float = 0.0
    seed: int = 0

    def __post_init__(self):
        self.light_dir = tuple(float(x) for x in self.light_dir)
        if len(self.light_dir) != 3 or not np.any(self.light_dir):
            raise ValueError("Look.light_dir must be a non-zero 3-vector")
        for name in ("skin", "ambient", "diffuse", "specular", "background"):
            v = float(getattr(self, name))
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"Look.{name} must be within 0..1, got {v}")
            setattr(self, name, v)
        if self.noise_sigma < 0 or self.blur_sigma < 0:
            raise ValueError("Look.noise_sigma and Look.blur_sigma must be >= 0")
        if self.wall_distance_mm <= 0:
            raise ValueError("Look.wall_distance_mm must be positive (mm)")

    @classmethod
    def varied(cls, seed: int, **overrides) -> "Look":
        """A seeded random look: skin albedo, shading and light direction vary; ``overrides`` win."""
        rng = np.random.default_rng([int(seed), 7])
        kw = dict(
            skin=float(rng.uniform(0.6, 0.9)),
            ambient=float(rng.uniform(0.15, 0.35)),
            diffuse=float(rng.uniform(0.55, 0.85)),
            specular=float(rng.uniform(0.0, 0.15)),
            light_dir=tuple(float(x) for x in (rng.uniform(-0.5, 0.5), rng.uniform(-0.2, 0.6), 1.0)),
            seed=int(seed),
        )
        kw.update(overrides)
        return cls(**kw)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["light_dir"] = list(self.light_dir)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "Look":
        return cls(**d)


@dataclass
class _Prim:
    """One rigid primitive of the palm body, palm frame P (mm)."""

    kind: str  # "capsule" | "ellipsoid"
    pos: np.ndarray
    size: tuple[float, ...]  # capsule: (radius, half length); ellipsoid: 3 semi-axes
    R: np.ndarray = field(default_factory=lambda: np.eye(3))  # local axes (columns) in P


def _capsule(a, b, r) -> _Prim:
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    L = float(np.linalg.norm(d))
    return _Prim("capsule", (a + b) / 2, (float(r), L / 2), _z_to(d / L))


def _z_to(d: np.ndarray) -> np.ndarray:
    """A rotation whose z column is the unit vector ``d``."""
    d = np.asarray(d, float)
    h = np.array([1.0, 0, 0]) if abs(d[0]) < 0.9 else np.array([0, 1.0, 0])
    x = np.cross(h, d)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(d, x), d], axis=1)


def palm_primitives(params: HandParams) -> list[_Prim]:
    """Palm, wrist and forearm as capsules and ellipsoids in the palm frame P (mm).

    Built for a right hand from the MCP roots, then mirrored (x negated) for a
    left hand, like :class:`HandModel`.
    """
    fp = params.fingers
    roots = {f: np.asarray(fp[f].root, float) for f in LONG_FINGERS}
    half_t = params.palm_thickness / 2
    w = params.palm_width
    L = params.palm_length
    xc = (roots["index"][0] + roots["little"][0]) / 2
    top = float(np.mean([roots[f][1] for f in LONG_FINGERS]))  # the MCP row
    x_in = roots["index"][0] + 0.9 * fp["index"].radii[0]  # palm edges: outside the index / little roots
    x_out = roots["little"][0] - 0.9 * fp["little"].radii[0]
    half_w = max((x_in - x_out) / 2, 0.5 * w * 0.9)
    prims: list[_Prim] = [
        # the flattened body of the palm as two stacked flat ellipsoids (squarer than one):
        # the upper one under the MCP row, the lower one toward the wrist
        _Prim("ellipsoid", np.array([xc, 0.68 * top, 0.0]), (1.08 * half_w, 0.4 * top, half_t)),
        _Prim("ellipsoid", np.array([xc, 0.32 * top, 0.0]), (0.98 * half_w, 0.42 * top, half_t)),
        # knuckle bar along the MCP row, little to index: the palm's rounded top edge
        _capsule(roots["little"] - [0, 3.0, 0], roots["index"] - [0, 3.0, 0],
                 min(0.85 * half_t, float(np.mean([fp[f].radii[0] for f in LONG_FINGERS])))),
    ]
    # thenar eminence between the wrist and the thumb's TM joint
    t0 = np.asarray(fp["thumb"].root, float)
    prims.append(_Prim("ellipsoid", np.array([0.6 * t0[0] + 0.4 * xc, 0.8 * t0[1], 0.5 * t0[2]]),
                       (0.2 * w, 0.3 * L, 0.85 * half_t), _rot_z(np.radians(-25.0))))
    # wrist and forearm, going down (-y) from the wrist point
    fr = params.forearm_radius
    prims.append(_Prim("ellipsoid", np.array([xc, -0.05 * L, 0.0]), (0.36 * w, 0.25 * L, 0.75 * fr)))
    prims.append(_capsule([xc, -0.25 * L, 0.0], [xc, -params.forearm_length, 0.0], 0.85 * fr))
    if params.side == "left":
        M = np.diag([-1.0, 1.0, 1.0])
        for p in prims:
            p.pos = M @ p.pos
            # mirror the axes, then flip x back so that the frame stays a rotation
            p.R = M @ p.R @ M
    return prims


def _rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def mat_to_quat(R: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotations -> (..., 4) MuJoCo quaternions (w, x, y, z)."""
    from scipy.spatial.transform import Rotation

    q = Rotation.from_matrix(np.asarray(R, float).reshape(-1, 3, 3)).as_quat()  # x y z w
    return np.concatenate([q[:, 3:], q[:, :3]], axis=1).reshape(np.shape(R)[:-2] + (4,))


def z_to_quat(d: np.ndarray) -> np.ndarray:
    """(N, 3) unit directions -> (N, 4) quaternions (w, x, y, z) turning +z onto each."""
    d = np.asarray(d, float)
    q = np.stack([1.0 + d[:, 2], -d[:, 1], d[:, 0], np.zeros(len(d))], axis=1)
    n = np.linalg.norm(q, axis=1)
    bad = n < 1e-9  # d == -z: any half turn about a horizontal axis
    q[bad] = [0.0, 1.0, 0.0, 0.0]
    n[bad] = 1.0
    return q / n[:, None]


def camera_xml(name: str, K: np.ndarray, R: np.ndarray, T: np.ndarray, width: int, height: int) -> str:
    """The MJCF ``<camera>`` of one view (K px; R, T: x_view = R x_left + T, mm)."""
    K = np.asarray(K, float)
    C = -R.T @ T * MM  # optical centre in the left frame, m
    x_ax, y_ax = R[0], -R[1]  # MuJoCo camera: +x right, +y up, looking along -z
    pitch = 1e-5  # sensor pixel size, m: any value works, only the ratios matter
    ppx = (width - 1) / 2.0 - K[0, 2]
    ppy = (height - 1) / 2.0 - K[1, 2]
    f = lambda v: " ".join(f"{x:.12g}" for x in v)  # noqa: E731
    return (
        f'<camera name="{name}" pos="{f(C)}" xyaxes="{f(x_ax)} {f(y_ax)}" '
        f'resolution="{width} {height}" sensorsize="{f([width * pitch, height * pitch])}" '
        f'focalpixel="{f([K[0, 0], K[1, 1]])}" principalpixel="{f([ppx, ppy])}"/>'
    )


def build_mjcf(params: HandParams, cameras: list[str], look: Look, width: int, height: int,
               samples: int = 4) -> str:
    """The MJCF text of the scene: mocap bodies of the hand, the cameras, one light, an optional wall.

    ``cameras`` are ``<camera>`` elements from :func:`camera_xml`; the offscreen
    buffer holds them side by side; ``samples`` is its multisampling (anti-aliasing).
    """
    f = lambda v: " ".join(f"{x:.9g}" for x in v)  # noqa: E731
    skin = look.skin
    bodies = []
    for name, i in SEGMENTS:
        r = params.fingers[name].radii[i] * MM
        h = params.fingers[name].lengths[i] * MM / 2
        bodies.append(f'<body name="{name}{i}" mocap="true"><geom type="capsule" size="{r:.9g} {h:.9g}" material="skin"/></body>')
    palm = []
    for p in palm_primitives(params):
        size = np.asarray(p.size) * MM
        palm.append(f'<geom type="{p.kind}" size="{f(size)}" pos="{f(p.pos * MM)}" '
                    f'quat="{f(mat_to_quat(p.R))}" material="skin"/>')
    bodies.append(f'<body name="palm" mocap="true">{"".join(palm)}</body>')
    ld = np.asarray(look.light_dir, float)
    ld = ld / np.linalg.norm(ld)
    a, dif, sp = look.ambient, look.diffuse, look.specular
    wall, g = "", 0.0
    if look.background > 0:
        z = look.wall_distance_mm * MM
        # a plane facing the cameras is lit evenly by a directional light: albedo
        # chosen so that it shows as `background` (ambient + diffuse * cos)
        g = min(1.0, look.background / max(a + dif * max(ld[2], 0.0), 1e-6))
        wall = (f'<geom name="wall" type="box" size="{50 * z:.6g} {50 * z:.6g} 0.001" pos="0 0 {z:.6g}" '
                f'group="{WALL_GROUP}" material="wall"/>')
    return f"""<mujoco model="handmimic_synth">
  <visual>
    <global offwidth="{width * max(1, len(cameras))}" offheight="{height}"/>
    <quality shadowsize="0" offsamples="{int(samples)}"/>
    <map znear="0.02" zfar="200"/>
    <headlight active="0" ambient="0 0 0" diffuse="0 0 0" specular="0 0 0"/>
    <rgba fog="0 0 0 1" haze="0 0 0 1"/>
  </visual>
  <statistic extent="1" center="0 0 0.5"/>
  <asset>
    <material name="skin" rgba="{skin} {skin} {skin} 1" specular="{sp}" shininess="0.3" reflectance="0"/>
    <material name="wall" rgba="{g} {g} {g} 1" specular="0" shininess="0" reflectance="0"/>
  </asset>
  <worldbody>
    <light name="key" directional="true" castshadow="false" pos="0 0 0" dir="{f(ld)}"
           ambient="{a} {a} {a}" diffuse="{dif} {dif} {dif}" specular="{sp} {sp} {sp}"/>
    {"".join(cameras)}
    {wall}
    {"".join(bodies)}
  </worldbody>
</mujoco>"""


class HandScene:
    """Moves the hand's mocap bodies to a posture: joints (deg) and pose (palm -> left camera, mm)."""

    def __init__(self, model, params: HandParams):
        import mujoco

        self.hand = HandModel(params)
        self._seg_mocap = np.array([model.body_mocapid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{n}{i}")]
                                    for n, i in SEGMENTS])
        self._palm_mocap = model.body_mocapid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "palm")]

    def apply(self, data, joints: dict[str, float], pose: HandPose) -> dict[str, np.ndarray]:
        """Set ``data.mocap_pos/quat``; returns the skeleton (camera frame, mm) it used."""
        sk = self.hand.skeleton(joints, pose)
        a = np.concatenate([sk[f][:3] for f in FINGERS])  # (15, 3) segment starts, mm
        b = np.concatenate([sk[f][1:] for f in FINGERS])
        d = b - a
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        data.mocap_pos[self._seg_mocap] = (a + b) / 2 * MM
        data.mocap_quat[self._seg_mocap] = z_to_quat(d)
        data.mocap_pos[self._palm_mocap] = pose.t * MM
        data.mocap_quat[self._palm_mocap] = mat_to_quat(pose.R)
        return sk
