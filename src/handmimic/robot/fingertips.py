"""Fingertip-position mapping: robot joints whose fingertips reach the scaled human fingertips.

Input frame — the **hand frame** (mm), the same for the human and the robot:
origin at the wrist point (the middle of the wrist at the base of the palm,
DESIGN.md), x toward the root (MCP) of the middle finger, z out of the palm
(the side the fingers close toward), y = z × x, toward the ring finger.
This is a right hand's frame; mirror a left hand's points (y → −y) first. A
pipeline with points in the left camera frame builds the frame from the
wrist, the middle finger's root and the palm normal, then expresses each
fingertip in it (p_hand = Rᵀ (p_cam − wrist)). The fingertip point is the centre
of the sphere that caps the distal phalanx.

The human points are scaled about the wrist by ``scale`` (robot mm per human
mm; by default the robot's open-hand length over ``human_hand_length_mm``),
then the robot's joints q (all fingers at once) minimise

    Σ_f |p_f(q) − s · x_f|²  +  w_c² Σ_F (q_dip,F − c · q_pip,F)²  +  w_r² |q − q_prev|²

(the paper's eq. 9, with eq. 7's DIP/PIP coupling as a soft preference that
removes each finger's redundant degree of freedom), by damped Gauss–Newton
steps on MuJoCo's site Jacobians (``mj_jacSite``), each step projected onto
the joint limits, warm-started from the previous solution (§4.1: the motion
is slow, so the previous posture is a good first guess).
"""

from __future__ import annotations

import math

import numpy as np

from handmimic.errors import HandmimicError
from handmimic.robot.description import RobotDescription


class FingertipSolver:
    """Solve robot joints from fingertip targets. Not thread-safe (one per thread)."""

    def __init__(self, desc: RobotDescription, config=None):
        import mujoco

        from handmimic.robot.mapping import MappingConfig

        self._mj = mujoco
        self.desc = desc
        self.config = config or MappingConfig(mode="fingertips")
        self.model = mujoco.MjModel.from_xml_path(str(desc.mjcf))
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.names = desc.joint_names
        jids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in self.names]
        self._qadr = np.array([m.jnt_qposadr[j] for j in jids])
        self._dadr = np.array([m.jnt_dofadr[j] for j in jids])
        self._lo = np.radians([j.min_deg for j in desc.joints])
        self._hi = np.radians([j.max_deg for j in desc.joints])
        self.fingers = list(desc.fingertips)
        self._sites = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, desc.fingertips[f]) for f in self.fingers]
        self._base = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, desc.base_body)
        # eq. 7 pairs (dip, pip) by the robot's joint names, where the robot has them
        idx = {n: i for i, n in enumerate(self.names)}
        self._pairs = [(idx[f"{f}_dip"], idx[f"{f}_pip"]) for f in self.fingers
                       if f"{f}_dip" in idx and f"{f}_pip" in idx]
        self.q = np.clip(np.radians([desc.pose("open")[n] for n in self.names]), self._lo, self._hi)
        self.q_open = self.q.copy()
        self.open_tips_mm = self.forward(np.degrees(self.q))
        if self.config.scale is not None:
            self.scale = float(self.config.scale)
        else:
            ref = "middle" if "middle" in self.open_tips_mm else self.fingers[0]
            self.scale = float(np.linalg.norm(self.open_tips_mm[ref])) / self.config.human_hand_length_mm
        self.last_error_mm: dict[str, float] = {}
        self.last_iterations = 0

    def _fk(self, q: np.ndarray) -> None:
        d = self.data
        d.qpos[self._qadr] = q
        self._mj.mj_kinematics(self.model, d)
        self._mj.mj_comPos(self.model, d)

    def _tips(self) -> np.ndarray:
        """Fingertips in the hand frame, shape (n_fingers, 3), mm."""
        R = self.data.xmat[self._base].reshape(3, 3)
        o = self.data.xpos[self._base]
        return (self.data.site_xpos[self._sites] - o) @ R * 1000.0

    def forward(self, q_deg) -> dict[str, np.ndarray]:
        """Robot fingertips (hand frame, mm) of a posture: dict joint -> deg, or a vector in joint order."""
        if isinstance(q_deg, dict):
            q = self.q.copy()
            for k, v in q_deg.items():
                q[self.names.index(k)] = math.radians(v)
        else:
            q = np.radians(np.asarray(q_deg, float))
        self._fk(q)
        return {f: p for f, p in zip(self.fingers, self._tips())}

    def calibrate_scale(self, human_open_tips_mm: dict) -> float:
        """Set the scale from the human's open hand (fingertips, hand frame, mm); returns it."""
        ref = "middle" if "middle" in human_open_tips_mm else next(iter(human_open_tips_mm))
        h = float(np.linalg.norm(np.asarray(human_open_tips_mm[ref], float)))
        if not h > 0:
            raise HandmimicError("calibrate_scale: the human fingertip is at the wrist; give open-hand fingertips")
        self.scale = float(np.linalg.norm(self.open_tips_mm[ref])) / h
        return self.scale

    def solve(self, tips_mm: dict, q0_deg: dict | None = None, scaled: bool = False) -> dict[str, float]:
        """Human fingertips (hand frame, mm; any subset of the robot's fingers) -> robot joints, degrees.

        ``scaled=True`` takes the targets as robot fingertips already (no scale).
        The result is within the robot's limits; the residual per finger is in
        :attr:`last_error_mm`.
        """
        cfg = self.config
        fingers, targets = [], []
        for f, p in tips_mm.items():
            if f not in self.fingers or p is None:
                continue
            p = np.asarray(p, float).reshape(3)
            if not np.all(np.isfinite(p)):
                continue
            fingers.append(self.fingers.index(f))
            targets.append(p if scaled else p * self.scale)
        q = self.q.copy()
        if q0_deg is not None:
            for k, v in q0_deg.items():
                q[self.names.index(k)] = math.radians(v)
        if not fingers:
            return dict(zip(self.names, np.degrees(q).tolist()))
        targets = np.array(targets)
        best = None
        # Warm start first; when that ends in a poor local minimum (a joint stuck
        # on a limit on the way), restart from the middle of the ranges and from
        # the open hand and keep the best.
        for start in (q, 0.5 * (self._lo + self._hi), self.q_open):
            qs, it = self._descend(start.copy(), fingers, targets)
            self._fk(qs)
            e = np.linalg.norm(targets - self._tips()[fingers], axis=1)
            if best is None or e.max() < best[1].max():
                best = (qs, e, it)
            if e.max() < max(1.0, 5 * cfg.tolerance_mm):
                break
        q, err, it = best
        self.last_error_mm = {self.fingers[fi]: float(e) for fi, e in zip(fingers, err)}
        self.last_iterations = it
        self.q = q
        return dict(zip(self.names, np.degrees(q).tolist()))

    def _descend(self, q: np.ndarray, fingers: list[int], targets: np.ndarray) -> tuple[np.ndarray, int]:
        """Damped Gauss–Newton from ``q`` (rad); returns the final q and the iterations used."""
        mj = self._mj
        cfg = self.config
        q_prev = q.copy()
        n = len(self.names)
        nv = self.model.nv
        w_c = 8.0 if cfg.dip_pip_ratio is not None else 0.0  # mm per rad
        w_r = 0.5  # mm per rad: only breaks ties
        jacp = np.zeros((3, nv))
        R = None
        err = None
        it = 0
        for it in range(1, int(cfg.iterations) + 1):
            self._fk(q)
            R = self.data.xmat[self._base].reshape(3, 3)
            tips = self._tips()[fingers]
            err = targets - tips  # (k, 3) mm
            if np.max(np.linalg.norm(err, axis=1)) < cfg.tolerance_mm:
                break
            rows, rhs = [], []
            for i, fi in enumerate(fingers):
                mj.mj_jacSite(self.model, self.data, jacp, None, self._sites[fi])
                rows.append((R.T @ jacp[:, self._dadr]) * 1000.0)  # mm/rad, hand frame
                rhs.append(err[i])
            for di, pi in self._pairs:
                r = np.zeros(n)
                r[di], r[pi] = w_c, -w_c * cfg.dip_pip_ratio
                rows.append(r[None])
                rhs.append([-(w_c * (q[di] - cfg.dip_pip_ratio * q[pi]))])
            rows.append(np.eye(n) * w_r)
            rhs.append(-w_r * (q - q_prev))
            A = np.vstack(rows)
            b = np.concatenate([np.ravel(x) for x in rhs])
            lam = 1.0  # Levenberg damping (mm²/rad²)
            dq = np.linalg.solve(A.T @ A + lam * np.eye(n), A.T @ b)
            dq = np.clip(dq, -0.35, 0.35)  # at most 20 degrees per step
            q = np.clip(q + dq, self._lo, self._hi)
        return q, it


class HandFrame:
    """The hand frame (see the module docstring) from points in another frame, e.g. the left camera.

    ``R`` (3, 3): columns are the hand frame's x, y, z axes in the source frame;
    ``origin`` (3,): the wrist point, source frame, mm. A left hand is mirrored
    (``R`` is then a reflection) so that the result is in the right hand's convention.
    """

    def __init__(self, R: np.ndarray, origin: np.ndarray, mirror: bool = False):
        self.R = np.asarray(R, float)
        self.origin = np.asarray(origin, float)
        self.mirror = mirror

    @classmethod
    def from_points(cls, wrist, middle, index, ring, right_hand: bool = True) -> "HandFrame":
        """From the wrist and three points of the middle, index and ring fingers (source frame, mm).

        The points may be the fingertips of the open initial pose (DESIGN.md:
        fingers extended, slightly spread) or the finger roots: x points from the
        wrist to ``middle``, y across the palm from ``index`` toward ``ring``
        (made orthogonal to x), z = x × y for a right hand (out of the palm).
        """
        wrist, middle, index, ring = (np.asarray(p, float).reshape(3) for p in (wrist, middle, index, ring))
        x = middle - wrist
        if np.linalg.norm(x) < 1e-6:
            raise HandmimicError("HandFrame: the middle finger point is at the wrist")
        x /= np.linalg.norm(x)
        across = ring - index
        y = across - (across @ x) * x
        if np.linalg.norm(y) < 1e-6:
            raise HandmimicError("HandFrame: the index and ring points do not span the palm")
        y /= np.linalg.norm(y)
        # a left hand's x × y points out of the back of the hand: its palm normal is y × x
        z = np.cross(x, y) if right_hand else np.cross(y, x)
        return cls(np.stack([x, y, z], axis=1), wrist, mirror=not right_hand)

    def to_hand(self, p) -> np.ndarray:
        """Points (…, 3) in the source frame, mm -> hand frame, mm (mirrored for a left hand)."""
        # for a left hand R is a reflection (det -1): its points come out as the
        # mirror-image right hand's, which is what the robot (a right hand) follows
        return (np.asarray(p, float) - self.origin) @ self.R

    def fingertips_to_hand(self, tips: dict) -> dict:
        """``{finger: xyz or None}`` (source frame) -> ``{finger: xyz}`` (hand frame); None stays out."""
        return {f: self.to_hand(p) for f, p in tips.items() if p is not None}
