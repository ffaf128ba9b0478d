"""The monocular mode of the paper's §5: joint angles from one camera.

"A more reactive behavior of the system is obtained if it is used only the
images of a single camera: avoiding the 3D reconstruction of the fingertips,
it is possible to perform the control of the robotic hand using the variations
of the length ratios from the initial position. Naturally, the precision is
lower but it is enough to execute manipulation or grasping tasks."

How it is done here, with the calibrated hand model:

* **Initial pose**: the palm's pose in the camera comes from the 2-D points of
  the initial pose (wrist and fingertips) and the hand model, by
  ``cv2.solvePnP``: with one camera the hand's size and its distance are one
  unknown, so the hand's size is the calibrated one (or the default adult
  hand's). Then the palm is taken to keep its orientation and depth (§4.1's
  assumption); it follows the wrist's 2-D position.
* **Fingers II-IV**: the *length ratio* of a finger is its projected MCP->tip
  vector, measured along the finger's direction in the initial image, over its
  length there. A flexion along the natural curl (MCP-FE : PIP-FE = 3 : 4,
  DIP = 2/3 PIP) shortens it monotonically; a table of that ratio against the
  curl, computed by projecting the model (perspective included: a flexing tip
  comes toward the camera), is inverted by interpolation. MCP-AA is the change
  of the finger's direction in the image.
* **Thumb**: its tip moves across the palm, mostly in the image plane, so its
  curl is the point of the projected curl path nearest the observed tip.

What is lost against stereo (benchmarks/bench_stereo.py, 640x480, the 17
movements x 2 seeds, truth 2-D points + 0.5 px; errors of index/middle/ring
MCP-FE and PIP-FE): over the flexed joints (truth > 5 deg) the median is about
the same (mono 3.9 deg, stereo 4.1) but the 95th percentile is 19 deg against
23 (mono never loses a point to the stereo checks); over every frame the 95th
percentile is 15 deg against 11. The synthetic movements close along the very
MCP : PIP = 3 : 4 curl this mode assumes, so those numbers flatter it. What is
structurally lost:

* one number per finger is observed: MCP and PIP are not separated (the curl
  assumes their ratio), and a posture off that curl is read as the nearest
  curl (a hook fist, PIP without MCP, is wrong by tens of degrees);
* the ratio is flat near the open hand (a cosine): flexions under about 5 deg
  (MCP) / 6 deg (PIP) read as 0, and 0.5 px of noise is several degrees there;
* a change of the hand's depth or tilt reads as flexion, unless some finger
  stays open to give the image scale (``scale_track``);
* no 3-D fingertips (``xyz`` stays null), thumb joints along one fixed curl.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from handmimic.config import dataclass_from_dict
from handmimic.errors import HandmimicError
from handmimic.hand.calibration import HandCalibration
from handmimic.hand.ik import IKResult
from handmimic.hand.model import (
    DIP_PIP_RATIO, HUMAN_JOINTS, LIMITS, HandModel, HandPose, constrain, zero_joints,
)

__all__ = ["MonoConfig", "MonoSolver", "calibrate_mono"]

_LONG = ("index", "middle", "ring")
_THUMB_CURL = {"thumb_tm_fe": 55.0, "thumb_mcp_fe": 45.0, "thumb_ip_fe": 40.0}  # at curl 1


@dataclass
class MonoConfig:
    """Settings of :class:`MonoSolver` (degrees)."""

    mcp_per_curl: float = 75.0  # MCP-FE at curl 1
    pip_per_curl: float = 100.0  # PIP-FE at curl 1 (DIP = 2/3 PIP)
    max_curl: float = 1.1  # PIP's limit, 110 deg
    table_size: int = 221
    aa_min_ratio: float = 0.45  # keep the previous MCP-AA while the finger is shorter than this
    # the hand's image scale drifts with its depth; the longest finger (if near open) says by how much
    scale_track: bool = True
    scale_open_ratio: float = 0.9  # a finger longer than this (x the initial length) counts as open
    scale_rate: float = 0.005  # at most this relative change of the scale per frame
    scale_range: tuple = (0.85, 1.15)
    open_band: float = 0.015  # ratios within this of 1 read as the open finger (noise near the flat top)
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        if not (self.mcp_per_curl > 0 and self.pip_per_curl > 0 and self.max_curl > 0):
            raise HandmimicError("mono config: mcp_per_curl, pip_per_curl and max_curl must be > 0")
        if int(self.table_size) < 10:
            raise HandmimicError("mono config: table_size must be >= 10")
        if not 0 <= self.aa_min_ratio < 1:
            raise HandmimicError("mono config: aa_min_ratio must be in [0, 1)")

    @classmethod
    def from_dict(cls, d: dict | None) -> "MonoConfig":
        return dataclass_from_dict(cls, d, "mono")


def _uv(p):
    if p is None:
        return None
    try:
        a = np.asarray(p, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        return None
    return a if a.shape == (2,) and np.all(np.isfinite(a)) else None


def calibrate_mono(uv_frames, rig, calibration: HandCalibration | None = None, n_initial: int = 10,
                   side: str | None = None) -> HandCalibration:
    """The palm's pose from the initial pose's 2-D points (left view) and a hand of known size.

    uv_frames : per frame, name -> (u, v) px (wrist, thumb, index, middle, ring; little optional).
    calibration : the user's hand (lengths are kept); default: the adult default hand, ``side``
        (None: decided from the thumb, right when it is on the image's right with the fingers up).
    Returns a HandCalibration with the pose solved by ``cv2.solvePnP``.
    """
    frames = list(uv_frames)[:max(1, n_initial)]
    names = ("wrist", "thumb", "index", "middle", "ring", "little")
    obs = {}
    for n in names:
        pts = [q for fr in frames if (q := _uv(fr.get(n))) is not None]
        if pts:
            obs[n] = np.median(np.array(pts), axis=0)
    missing = [n for n in names[:5] if n not in obs]
    if missing:
        raise HandmimicError(f"monocular calibration: the initial-pose frames lack the points {missing}")
    if calibration is None:
        from handmimic.hand.model import HandParams

        if side is None:
            up = obs["middle"] - obs["wrist"]
            cross = up[0] * (obs["thumb"] - obs["wrist"])[1] - up[1] * (obs["thumb"] - obs["wrist"])[0]
            side = "right" if cross > 0 else "left"  # image y is down: fingers up, thumb right
        calibration = HandCalibration(HandParams(side=side))
    model = calibration.model
    mp = model.points(zero_joints())
    use = [n for n in names if n in obs]
    obj = np.array([mp[n] for n in use], dtype=np.float64)
    img = np.array([obs[n] for n in use], dtype=np.float64)
    K, D = rig.K("left"), rig.D("left")
    # initial guess: facing the camera at the depth that makes the hand its size in the image
    L_px = np.linalg.norm(obs["middle"] - obs["wrist"])
    L_mm = np.linalg.norm(mp["middle"] - mp["wrist"])
    z0 = K[0, 0] * L_mm / max(L_px, 1e-6)
    ray = np.linalg.solve(K, [*rig.undistort_points(obs["wrist"][None], "left")[0], 1.0])
    t0 = ray * z0
    up = obs["middle"] - obs["wrist"]
    roll = math.degrees(math.atan2(up[0], -up[1]))
    R0 = HandPose.facing_camera(z0, roll_deg=roll).R
    rvec, _ = cv2.Rodrigues(R0)
    ok, rvec, tvec = cv2.solvePnP(obj, img, K, D, rvec.copy(), t0.reshape(3, 1).copy(), useExtrinsicGuess=True,
                                  flags=cv2.SOLVEPNP_ITERATIVE)
    R = cv2.Rodrigues(rvec)[0] if ok else R0
    t = tvec.reshape(3) if ok else t0
    if not ok or t[2] <= 0 or np.linalg.det(R) < 0:
        R, t = R0, t0
    return calibration.with_pose(R, t)


class MonoSolver:
    """Joint angles from the left view alone (§5), same :class:`IKResult` as the stereo solver.

    ``solve(uv)`` takes name -> (u, v) px in the left image. ``residual_mm`` is
    the distance of the observed tip from the model's projected tip, converted
    to mm at the hand's depth (an image-plane residual, not a 3-D one).
    """

    def __init__(self, calibration: HandCalibration, rig, config: MonoConfig | None = None):
        self.calibration = calibration
        self.rig = rig
        self.config = config or MonoConfig()
        self.model = HandModel(calibration.params)
        self._K, self._D = rig.K("left"), rig.D("left")
        self._z = float(calibration.wrist[2])
        self._build(calibration.pose)
        self.reset()

    def _project(self, P):
        return self.rig.project(np.atleast_2d(P), "left")

    def _build(self, pose: HandPose):
        cfg = self.config
        s = np.linspace(0.0, cfg.max_curl, int(cfg.table_size))
        self._s = s
        self._w0 = self._project(pose.t)[0]
        self._tables = {}
        for f in _LONG:
            root = self._project(self.model.chain(f, zero_joints(), pose)[0])[0]
            tips = []
            for c in s:
                j = constrain({**zero_joints(), f"{f}_mcp_fe": cfg.mcp_per_curl * c, f"{f}_pip_fe": cfg.pip_per_curl * c})
                tips.append(self.model.points(j, pose)[f])
            uv = self._project(np.array(tips))
            d = uv[0] - root
            L0 = float(np.linalg.norm(d))
            d0 = d / L0
            ratio = ((uv - root) @ d0) / L0
            mono = np.minimum.accumulate(ratio)  # flexion shortens; past the minimum it is ambiguous
            keep = np.concatenate([[True], np.diff(mono) < -1e-9])
            # the sign of MCP-AA in the image: turn the finger by +10 deg and see where the tip goes
            j = {**zero_joints(), f"{f}_mcp_aa": 10.0} if LIMITS[f"{f}_mcp_aa"][1] > 0 else zero_joints()
            ta = self._project(self.model.points(j, pose)[f])[0] - root
            sign = 1.0 if (d0[0] * ta[1] - d0[1] * ta[0]) >= 0 else -1.0
            self._tables[f] = (root, d0, L0, mono[keep][::-1], s[keep][::-1], sign)
        tips = []
        for c in s:
            j = {**zero_joints(), **{k: v * min(c, 1.0) for k, v in _THUMB_CURL.items()}}
            tips.append(self.model.points(j, pose)["thumb"])
        self._thumb_uv = self._project(np.array(tips))

    def reset(self):
        self._prev = {f: (0.0, 0.0) for f in _LONG}  # (aa deg, curl)
        self._prev_thumb = 0.0
        self.scale = 1.0

    def _update_scale(self, raw: list[float]) -> None:
        cfg = self.config
        if not cfg.scale_track or not raw:
            return
        m = max(raw)
        if m < cfg.scale_open_ratio * self.scale:
            return  # every finger flexed: the scale is not observable this frame
        lo, hi = self.scale * (1 - cfg.scale_rate), self.scale * (1 + cfg.scale_rate)
        self.scale = float(np.clip(np.clip(m, lo, hi), *cfg.scale_range))

    def solve(self, uv: dict) -> IKResult:
        """Joints (deg) from the left view's points: name -> (u, v) px or None."""
        cfg = self.config
        w = _uv(uv.get("wrist"))
        shift = (w - self._w0) if w is not None else np.zeros(2)  # the palm follows the wrist in the image
        px_to_mm = self._z / self._K[0, 0]
        joints = {n: 0.0 for n in HUMAN_JOINTS}
        residual, iters = {}, {}
        vecs = {}
        for f in _LONG:
            tip = _uv(uv.get(f))
            if tip is not None:
                root, d0, L0 = self._tables[f][:3]
                vecs[f] = tip - (root + shift)
        self._update_scale([float(v @ self._tables[f][1]) / self._tables[f][2] for f, v in vecs.items()])
        for f in _LONG:
            root, d0, L0, ratios, curls, sign = self._tables[f]
            aa, c = self._prev[f]
            if f not in vecs:
                residual[f], iters[f] = None, 0
            else:
                v = vecs[f] / self.scale
                rho = float(v @ d0) / L0
                rho = min(1.0, rho + cfg.open_band)  # continuous; negligible where the curve is steep
                c = float(np.interp(rho, ratios, curls))  # ratios ascending after the flip
                if np.linalg.norm(v) / L0 > cfg.aa_min_ratio and LIMITS[f"{f}_mcp_aa"][1] > 0:
                    ang = math.atan2(d0[0] * v[1] - d0[1] * v[0], float(v @ d0))
                    lo, hi = LIMITS[f"{f}_mcp_aa"]
                    aa = float(np.clip(sign * math.degrees(ang), lo, hi))
                pred = rho if ratios[0] <= rho <= ratios[-1] else float(np.clip(rho, ratios[0], ratios[-1]))
                residual[f] = abs(rho - pred) * L0 * px_to_mm
                iters[f] = 1
            self._prev[f] = (aa, c)
            joints[f"{f}_mcp_aa"] = aa
            joints[f"{f}_mcp_fe"] = cfg.mcp_per_curl * c
            joints[f"{f}_pip_fe"] = cfg.pip_per_curl * c
        tip = _uv(uv.get("thumb"))
        if tip is None:
            residual["thumb"], iters["thumb"] = None, 0
            c = self._prev_thumb
        else:
            d = np.linalg.norm(self._thumb_uv + shift - tip, axis=1)
            k = int(np.argmin(d))
            c = float(min(self._s[k], 1.0))
            residual["thumb"], iters["thumb"] = float(d[k]) * px_to_mm, 1
        self._prev_thumb = c
        for k, v in _THUMB_CURL.items():
            joints[k] = v * c
        for f in _LONG:
            joints[f"{f}_dip_fe"] = DIP_PIP_RATIO * joints[f"{f}_pip_fe"]
        for n in HUMAN_JOINTS:
            lo, hi = LIMITS[n]
            joints[n] = float(min(max(joints[n], lo), hi))
        return IKResult(joints, {f: residual[f] for f in ("thumb",) + _LONG}, {f: iters[f] for f in ("thumb",) + _LONG})
