"""The simulator scene: the robot hand on a movable base, a table and a glass (paper fig. 7).

The hand's MJCF (from its :class:`~handmimic.robot.description.RobotDescription`)
is put into a world with a table whose top is at z = 0 and a glass of water (a
free cylinder, 64 mm wide, 120 mm tall, 150 g of glass holding 200 g of water
in its lower 65 mm, which puts its centre of mass low, as a real one's) standing
on it just in front of the palm (:data:`GLASS_POS`), where the closing
fingers wrap it and press it against the palm, rather than hook it away. The
hand's base body is free and welded to a *mocap* body, the mount: the simulator
moves the mount (lift the glass, carry it), as an arm would, and the weld drags
the hand; the fingers are driven by their position actuators. World frame: z up, metres. The hand is placed with its palm
facing the glass (hand z = world +x), fingers horizontal (hand x = world -y),
index on top, ready for a power grasp.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from handmimic.robot.description import RobotDescription

GLASS_RADIUS = 0.032  # m
GLASS_HALF_HEIGHT = 0.06  # m
GLASS_MASS = 0.15  # kg, the empty glass
WATER_MASS = 0.2  # kg (200 ml)
WATER_HEIGHT = 0.065  # m, the water column from the glass's bottom
# On the table, m: 1 mm off the palm's face (world x = -0.040) and in front of
# the palm's centre (y = 0.041; the fingers' roots are at y = 0), where even a
# straight finger flexed 90 deg at its MCP passes beside it.
GLASS_POS = (-0.007, 0.041)

# World pose of the hand frame in the grasp-ready placement: rotation columns are
# the hand's x, y, z axes in world coordinates.
HAND_R = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
HAND_POS = np.array([-0.052, 0.095, 0.055])


@dataclass
class SceneConfig:
    """Where things are; defaults give the grasp scene of the tests and the demo."""

    hand_pos: tuple[float, float, float] = tuple(HAND_POS)  # m, world
    glass: bool = True
    glass_pos: tuple[float, float] = GLASS_POS  # m, on the table top
    glass_height: float = 2 * GLASS_HALF_HEIGHT  # m
    glass_mass: float = GLASS_MASS  # kg, the empty glass
    water_mass: float = WATER_MASS  # kg; 0: an empty glass
    water_height: float = WATER_HEIGHT  # m, from the glass's bottom
    # glass on a varnished wooden table slides at ~0.4; None: MuJoCo's default
    # rule (the larger of the two geoms' frictions, the glass's grippy 1.2)
    table_friction: float | None = 0.4
    width: int = 1920  # largest offscreen render size, px
    height: int = 1080

    def __post_init__(self):
        if len(self.hand_pos) != 3 or not np.all(np.isfinite(self.hand_pos)):
            raise ValueError("scene hand_pos must be three finite numbers (m)")
        if not (self.glass_mass > 0 and self.water_mass >= 0):
            raise ValueError("scene glass_mass must be > 0 and water_mass >= 0 (kg)")
        if not 0.03 <= self.glass_height <= 0.3:
            raise ValueError("scene glass_height must be 0.03..0.3 m")
        if not 0 < self.water_height <= self.glass_height - 0.005:
            raise ValueError("scene water_height must be > 0 and 5 mm below the glass's rim (m)")
        if self.table_friction is not None and not self.table_friction > 0:
            raise ValueError("scene table_friction must be > 0 (or None)")
        if not (16 <= self.width <= 4096 and 16 <= self.height <= 4096):
            raise ValueError("scene render size must be 16..4096 px")


def _quat_from_R(R: np.ndarray) -> np.ndarray:
    import mujoco

    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(R, float).reshape(9))
    return q


def _look_at(pos, target, up=(0.0, 0.0, 1.0)) -> str:
    """MJCF ``xyaxes`` of a camera at ``pos`` looking at ``target`` (MuJoCo cameras look along -z)."""
    f = np.subtract(target, pos).astype(float)
    f /= np.linalg.norm(f)
    x = np.cross(f, up)
    x /= np.linalg.norm(x)
    y = np.cross(x, f)
    return " ".join(f"{v:.6g}" for v in (*x, *y))


def scene_xml(desc: RobotDescription, cfg: SceneConfig | None = None) -> str:
    """The scene MJCF as a string (robot MJCF + table + glass + lights + cameras)."""
    cfg = cfg or SceneConfig()
    root = ET.fromstring(desc.mjcf.read_text())
    root.set("model", f"{desc.name}_scene")
    world = root.find("worldbody")
    base = None
    for b in world.iter("body"):
        if b.get("name") == desc.base_body:
            base = b
            break
    if base is None or base not in list(world):
        raise ValueError(f"base body {desc.base_body!r} must be a direct child of the worldbody")
    # The base is a free body welded to a mocap "mount": moving the mount drags
    # the hand through the weld, so the hand has a real velocity and friction
    # carries the glass (a mocap body itself has none and would slide through it).
    pos = " ".join(f"{x:.6g}" for x in cfg.hand_pos)
    quat = " ".join(f"{x:.9g}" for x in _quat_from_R(HAND_R))
    base.set("pos", pos)
    base.set("quat", quat)
    ET.SubElement(base, "freejoint", name="hand_mount")
    base.insert(0, base[-1])
    del base[-1]
    world.insert(0, ET.Element("body", name="hand_mount", mocap="true", pos=pos, quat=quat))
    eq = root.find("equality")
    if eq is None:
        eq = ET.SubElement(root, "equality")
    ET.SubElement(eq, "weld", name="hand_mount", body1="hand_mount", body2=desc.base_body, solref="0.005 1")

    vis = root.find("visual")
    if vis is None:
        vis = ET.SubElement(root, "visual")
    # shadows and multisampling off: 2-3x faster offscreen rendering in software GL (llvmpipe)
    ET.SubElement(vis, "quality", shadowsize="0", offsamples="0")
    ET.SubElement(vis, "global", offwidth=str(max(cfg.width, 640)), offheight=str(max(cfg.height, 480)))
    ET.SubElement(vis, "headlight", ambient="0.35 0.35 0.35", diffuse="0.5 0.5 0.5")

    asset = root.find("asset")
    if asset is None:
        asset = ET.SubElement(root, "asset")
    ET.SubElement(asset, "texture", name="grid", type="2d", builtin="checker", width="256", height="256",
                  rgb1="0.25 0.27 0.3", rgb2="0.2 0.22 0.25")
    ET.SubElement(asset, "material", name="grid", texture="grid", texrepeat="8 8")

    ET.SubElement(world, "light", name="key", pos="0.3 0.6 1.2", dir="-0.25 -0.5 -1", castshadow="false",
                  diffuse="0.6 0.6 0.6")
    ET.SubElement(world, "geom", name="floor", type="plane", pos="0 0 -0.75", size="2 2 0.05", material="grid")
    table = ET.SubElement(world, "geom", name="table", type="box", pos="0 0 -0.02", size="0.35 0.35 0.02",
                          rgba="0.55 0.4 0.28 1", friction="0.6 0.01 0.001")
    if cfg.table_friction is not None:
        # a higher priority makes the table's friction the contact's (not the max of the two)
        table.set("friction", f"{cfg.table_friction:.6g} 0.01 0.001")
        table.set("priority", "1")
    target = (0.0, 0.02, 0.07)
    # the front camera frames the glass on the table and lifted 10 cm in the hand (the demo)
    ET.SubElement(world, "camera", name="front", pos="0.36 -0.25 0.31",
                  xyaxes=_look_at((0.36, -0.25, 0.31), (0.0, 0.03, 0.11)))
    ET.SubElement(world, "camera", name="side", pos="-0.02 -0.42 0.16", xyaxes=_look_at((-0.02, -0.42, 0.16), target))
    ET.SubElement(world, "camera", name="top", pos="0.0 0.02 0.5", xyaxes="1 0 0 0 1 0")
    if cfg.glass:
        gx, gy = cfg.glass_pos
        hh = cfg.glass_height / 2
        glass = ET.SubElement(world, "body", name="glass", pos=f"{gx:.6g} {gy:.6g} {hh + 0.0005:.6g}")
        ET.SubElement(glass, "freejoint", name="glass")
        ET.SubElement(glass, "geom", name="glass", type="cylinder", size=f"{GLASS_RADIUS} {hh:.6g}",
                      mass=f"{cfg.glass_mass:.6g}", rgba="0.55 0.75 0.95 0.45", friction="1.2 0.02 0.002",
                      condim="4")
        if cfg.water_mass > 0:
            # the water: mass and a colour, no contacts (the glass's wall is what touches)
            hw = cfg.water_height / 2
            ET.SubElement(glass, "geom", name="water", type="cylinder", size=f"{GLASS_RADIUS - 0.003:.6g} {hw:.6g}",
                          pos=f"0 0 {hw - hh + 0.004:.6g}", mass=f"{cfg.water_mass:.6g}",
                          contype="0", conaffinity="0", rgba="0.25 0.5 0.95 0.55")
    return ET.tostring(root, encoding="unicode")


def build_model(desc: RobotDescription, cfg: SceneConfig | None = None):
    """Compile the scene: returns a ``mujoco.MjModel``."""
    import mujoco

    return mujoco.MjModel.from_xml_string(scene_xml(desc, cfg))
