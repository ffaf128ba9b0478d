"""The physics of the simulator: a MuJoCo model of the scene, stepped and rendered.

:class:`HandSim` is single-owner (the server's physics thread, or a test);
:meth:`snapshot` and :meth:`render_snapshot` let other threads render a copy of
the state without touching the live ``MjData``.
"""

from __future__ import annotations

import math
import threading

import numpy as np

from handmimic.robot.description import RobotDescription
from handmimic.sim.scene import SceneConfig, build_model


class HandSim:
    """The robot hand in its scene. Joint values in degrees, positions in metres (world)."""

    def __init__(self, robot: str | RobotDescription = "disthand", scene: SceneConfig | None = None):
        import mujoco

        self._mj = mujoco
        self.desc = robot if isinstance(robot, RobotDescription) else RobotDescription.load(robot)
        self.scene = scene or SceneConfig()
        self.model = build_model(self.desc, self.scene)
        self.data = mujoco.MjData(self.model)
        m = self.model
        names = self.desc.joint_names
        self._qadr = np.array([m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in names])
        self._act = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in names])
        mount = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "hand_mount")
        self._mocap = int(m.body_mocapid[mount])
        gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "glass")
        self._glass_body = gid if gid >= 0 else None
        self._renderers = threading.local()
        mujoco.mj_forward(m, self.data)

    # -- control ----------------------------------------------------------------
    def set_targets_deg(self, joints: dict[str, float]) -> None:
        """Position-servo targets, degrees; joints not named keep their target."""
        idx = {n: i for i, n in enumerate(self.desc.joint_names)}
        for n, v in joints.items():
            self.data.ctrl[self._act[idx[n]]] = math.radians(v)

    def set_targets_vec(self, q_deg: np.ndarray) -> None:
        """Targets for all joints in description order, shape (n_joints,), degrees."""
        self.data.ctrl[self._act] = np.radians(q_deg)

    def joint_positions_deg(self) -> dict[str, float]:
        q = np.degrees(self.data.qpos[self._qadr])
        return {n: float(v) for n, v in zip(self.desc.joint_names, q)}

    def set_joint_positions_deg(self, joints: dict[str, float]) -> None:
        """Teleport joints (and their targets) to a posture; for tests and resets."""
        idx = {n: i for i, n in enumerate(self.desc.joint_names)}
        for n, v in joints.items():
            self.data.qpos[self._qadr[idx[n]]] = math.radians(v)
        self.set_targets_deg(joints)
        self._mj.mj_forward(self.model, self.data)

    # -- the world ----------------------------------------------------------------
    @property
    def time(self) -> float:
        return float(self.data.time)

    def step(self, seconds: float | None = None, n: int | None = None) -> None:
        """Advance the physics by ``seconds`` (rounded to whole time steps) or ``n`` steps."""
        if n is None:
            n = max(1, int(round((seconds or 0.0) / self.model.opt.timestep)))
        self._mj.mj_step(self.model, self.data, nstep=n)

    @property
    def base_pos(self) -> np.ndarray:
        """World position of the hand frame's origin, shape (3,), m."""
        return self.data.mocap_pos[self._mocap].copy()

    def set_base_pos(self, pos) -> None:
        self.data.mocap_pos[self._mocap] = np.asarray(pos, float)

    def move_base(self, delta, seconds: float = 1.0) -> None:
        """Move the hand's base by ``delta`` (m, world) smoothly over ``seconds``, stepping physics."""
        start = self.base_pos
        delta = np.asarray(delta, float)
        dt = self.model.opt.timestep
        n = max(1, int(round(seconds / dt)))
        for i in range(1, n + 1):
            s = i / n
            s = s * s * (3 - 2 * s)  # smooth start and stop: no jerk on the grasp
            self.set_base_pos(start + s * delta)
            self._mj.mj_step(self.model, self.data)

    def set_gravity(self, g) -> None:
        """Gravity vector, shape (3,), m/s², world frame."""
        self.model.opt.gravity[:] = np.asarray(g, float)

    def glass_pos(self) -> np.ndarray | None:
        """World position of the glass's centre, shape (3,), m (None without a glass)."""
        if self._glass_body is None:
            return None
        return self.data.xpos[self._glass_body].copy()

    def glass_tilt_deg(self) -> float | None:
        """Angle between the glass's axis and the world's vertical, degrees (0 upright, 90 lying)."""
        if self._glass_body is None:
            return None
        c = float(self.data.xmat[self._glass_body][8])  # R[2, 2]: the glass axis's world z
        return math.degrees(math.acos(max(-1.0, min(1.0, c))))

    def glass_bottom_height(self) -> float | None:
        """Height of the glass's lowest point above the table top, m (0 standing on it)."""
        if self._glass_body is None:
            return None
        c = abs(float(self.data.xmat[self._glass_body][8]))
        hh = self.scene.glass_height / 2
        from handmimic.sim.scene import GLASS_RADIUS

        return float(self.data.xpos[self._glass_body][2]) - hh * c - GLASS_RADIUS * math.sqrt(max(0.0, 1 - c * c))

    def glass_in_hand(self) -> np.ndarray | None:
        """The glass's centre in the hand frame, shape (3,), m."""
        if self._glass_body is None:
            return None
        bid = self._mj.mj_name2id(self.model, self._mj.mjtObj.mjOBJ_BODY, self.desc.base_body)
        Rh = self.data.xmat[bid].reshape(3, 3)
        return Rh.T @ (self.data.xpos[self._glass_body] - self.data.xpos[bid])

    def fingertips_world(self) -> dict[str, np.ndarray]:
        """Fingertip site positions in the world, m."""
        out = {}
        for f, s in self.desc.fingertips.items():
            sid = self._mj.mj_name2id(self.model, self._mj.mjtObj.mjOBJ_SITE, s)
            out[f] = self.data.site_xpos[sid].copy()
        return out

    def bodies_touching(self, body: str = "glass") -> set[str]:
        """Names of the hand's bodies in contact with ``body`` now."""
        m, d, mj = self.model, self.data, self._mj
        bid = mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, body)
        hand = m.body_rootid[mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, self.desc.base_body)]
        out = set()
        for c in d.contact[: d.ncon]:
            b1, b2 = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
            other = b2 if b1 == bid else b1 if b2 == bid else None
            if other is not None and m.body_rootid[other] == hand:
                out.add(m.body(other).name)
        return out

    # -- rendering ----------------------------------------------------------------
    def snapshot(self) -> dict:
        """A copy of what rendering needs (qpos, mocap pose), cheap; take it under the owner's lock."""
        return {
            "qpos": self.data.qpos.copy(),
            "mocap_pos": self.data.mocap_pos.copy(),
            "mocap_quat": self.data.mocap_quat.copy(),
        }

    def render_snapshot(self, snap: dict, width: int = 640, height: int = 480, camera: str | int = "front") -> np.ndarray:
        """RGB image, shape (height, width, 3), uint8, of a snapshot; safe from any thread.

        Each thread gets its own renderer (an OpenGL context is current in one
        thread at a time) and its own ``MjData``.
        """
        mj = self._mj
        tl = self._renderers
        key = (width, height)
        if getattr(tl, "key", None) != key:
            if getattr(tl, "renderer", None) is not None:
                tl.renderer.close()
            tl.renderer = mj.Renderer(self.model, height=height, width=width)
            tl.data = mj.MjData(self.model)
            tl.key = key
        d = tl.data
        d.qpos[:] = snap["qpos"]
        d.mocap_pos[:] = snap["mocap_pos"]
        d.mocap_quat[:] = snap["mocap_quat"]
        mj.mj_kinematics(self.model, d)
        mj.mj_camlight(self.model, d)  # cameras and lights follow their bodies
        tl.renderer.update_scene(d, camera=camera)
        return tl.renderer.render()

    def render(self, width: int = 640, height: int = 480, camera: str | int = "front") -> np.ndarray:
        """RGB image, shape (height, width, 3), uint8, of the current state."""
        return self.render_snapshot(self.snapshot(), width, height, camera)

    def close(self) -> None:
        r = getattr(self._renderers, "renderer", None)
        if r is not None:
            r.close()
            self._renderers.renderer = None
            self._renderers.key = None
