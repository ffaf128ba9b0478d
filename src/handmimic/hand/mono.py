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

Beside it (``MonoConfig.method`` / ``PipelineConfig.mono_method: ray``, ours, not
the paper's): :class:`RayMonoSolver` solves index/middle/ring on their camera rays
with hand/ik.py's ray solve and gives 3-D tips. benchmarks/bench_mono.py (6
movements x 2 seeds, no hand file, I/M/R MCP/PIP median / p95 / flexed median):
truth points + 0.5 px paper 5.1 / 18.1 / 5.7 deg, ray 2.6 / 21.8 / 7.2; the
tracker's points paper 6.5 / 25.4 / 8.1, ray 1.6 / 27.6 / 14.9; ~0.1 ms against
~0.8 ms a frame. The ray method reads still fingers better, flexed ones worse:
"paper" is the default.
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

__all__ = ["MONO_METHODS", "MonoConfig", "MonoSolver", "RayMonoSolver", "calibrate_mono", "make_mono_solver"]

MONO_METHODS = ("paper", "ray")

_LONG = ("index", "middle", "ring")
_THUMB_CURL = {"thumb_tm_fe": 55.0, "thumb_mcp_fe": 45.0, "thumb_ip_fe": 40.0}  # at curl 1


@dataclass
class MonoConfig:
    """Settings of the monocular mode (degrees, px, mm).

    method : "paper" (:class:`MonoSolver`, §5's length ratios; the default: its joints
        measured better, benchmarks/bench_mono.py) or "ray" (:class:`RayMonoSolver`:
        each finger solved on its camera ray by hand/ik.py's ray solve, the palm
        fitted to the open fingers; it also gives 3-D tips).
    The ``ray_*`` keys are the ray solver's; the others the paper method's.
    """

    method: str = "paper"
    # "roll": the wrist's position and a turn about the camera's axis fitted to the open fingers, the rest
    # of R held from the set-up, the depth rate-limited (ray_fit_depth_rate_mm: a flexion of every open
    # finger at once reads as the hand moving away); "translation": the position alone; "pose": 6-DOF
    # PnP; "none": orientation and depth held, the palm follows the wrist. Measured: roll best.
    ray_palm_fit: str = "roll"
    ray_open_deg: float = 8.0  # ray_open: "solved": a long finger whose solved MCP-FE and PIP-FE are below this is open
    # which fingers count as open for the palm fit: "image" (its wrist->tip length in the image within
    # ray_open_band of the longest's, relative to the set-up: it cannot lock itself out) or "solved"
    ray_open: str = "image"
    ray_open_band: float = 0.03
    ray_min_open: int = 2  # open long-finger tips needed (with the wrist) to fit the palm
    ray_fit_max_px: float = 3.0  # a palm fit whose rms reprojection is above this is refused (the palm is held)
    ray_fit_max_jump_mm: float = 30.0  # a palm fit that moves the wrist by more than this is refused
    ray_fit_depth_rate_mm: float = 1.0  # a palm fit changes the wrist's depth by at most this per frame
    ray_follow_wrist: bool = True  # without a fit: the palm follows the wrist's 2-D point at its last depth (§5)
    # the pull toward PIP = (PIP max / MCP max) MCP in each finger's ray solve (IKConfig.ray_synergy_mm_per_rad,
    # which is 0 for stereo): one view sees one number per finger, the closing curl picks the posture
    ray_synergy_mm_per_rad: float = 30.0  # measured: 10 and 100 worse on the flexed joints
    # the thumb in the ray method: "paper" (the nearest point of the projected thumb curl, as MonoSolver;
    # no 3-D thumb tip then) or "ray" (its LM on the ray, eq. 9: thumb p95 30 deg against 4, measured)
    ray_thumb: str = "paper"
    ray_fit_fingers: bool = True  # fit each finger's length (and I/M/R splay) to the set-up image (fit_mono_fingers)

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
        if self.method not in MONO_METHODS:
            raise HandmimicError(f"mono config: method must be one of {', '.join(MONO_METHODS)}, not {self.method!r}")
        if self.ray_palm_fit not in ("translation", "roll", "pose", "none"):
            raise HandmimicError("mono config: ray_palm_fit must be translation, roll, pose or none, "
                                 f"not {self.ray_palm_fit!r}")
        if not (self.ray_open_deg > 0 and self.ray_fit_max_px > 0 and self.ray_fit_max_jump_mm > 0
                and self.ray_fit_depth_rate_mm > 0):
            raise HandmimicError("mono config: ray_open_deg, ray_fit_max_px, ray_fit_max_jump_mm and "
                                 "ray_fit_depth_rate_mm must be > 0")
        if self.ray_open not in ("image", "solved"):
            raise HandmimicError(f"mono config: ray_open must be image or solved, not {self.ray_open!r}")
        if not 0 < self.ray_open_band < 1:
            raise HandmimicError(f"mono config: ray_open_band must be in (0, 1), got {self.ray_open_band!r}")
        if self.ray_thumb not in ("ray", "paper"):
            raise HandmimicError(f"mono config: ray_thumb must be ray or paper, not {self.ray_thumb!r}")
        if not self.ray_synergy_mm_per_rad >= 0:
            raise HandmimicError("mono config: ray_synergy_mm_per_rad must be >= 0")
        if int(self.ray_min_open) != self.ray_min_open or not 1 <= self.ray_min_open <= 3:
            raise HandmimicError(f"mono config: ray_min_open must be 1, 2 or 3, got {self.ray_min_open!r}")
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


class RayMonoSolver:
    """Joint angles from the left view alone, each finger on its camera ray (ours, not §5's).

    Every fingertip has only a 2-D point, so every finger is solved like a stereo
    tip that failed its match: hand/ik.py's ray solve (``IKConfig.ray_solve``)
    puts the model's tip on the left camera's ray through the tracked tip, the
    depth along it from the finger's constant-velocity prediction in joint space.
    The palm's pose (palm -> left camera, mm) starts at the set-up's
    (:func:`calibrate_mono`, solvePnP on the open hand) and, per frame:

    * when at least ``ray_min_open`` index/middle/ring fingers are open (``ray_open``
      "image": the wrist->tip length in the image, relative to the set-up's, within
      ``ray_open_band`` of the longest finger's; "solved": last frame's MCP-FE and
      PIP-FE < ``ray_open_deg``), it is re-fitted to the wrist's and those tips' 2-D
      points with those fingers open (``ray_palm_fit``: "roll", the default, fits
      the wrist's 3-D position and a turn about the camera's axis, the rest of the
      orientation held, §4.1's assumption; "translation" the position alone;
      "pose" all 6 DOF by solvePnP);
      a fit whose rms reprojection exceeds ``ray_fit_max_px`` or that moves the
      wrist by more than ``ray_fit_max_jump_mm`` is refused;
    * otherwise it is held, its wrist moved onto the wrist point's ray at the last
      depth (``ray_follow_wrist``, §5's "the palm follows the wrist").

    From wrist and tips alone a flexion of all the open fingers at once is nearly
    the same image as the hand moving away, so the fit's depth may change by at
    most ``ray_fit_depth_rate_mm`` a frame (without that limit, a constructed
    I/M/R closing from exact projections read 6-12 deg median joint error, the
    fit taking the flexion for depth; with it 2 deg, and 1.5 without any fit).
    ``ray_palm_fit: none`` holds orientation and depth (worse where the hand
    drifts: the synthetic movements drift +-20 mm in depth and +-6 deg).

    The thumb (``ray_thumb``): by default as :class:`MonoSolver` reads it (the
    nearest point of its projected curl), measured far better than its ray solve
    (p95 4 against 30 deg on truth points, 13 against 28 with the tracker).

    ``solve(uv)`` takes name -> (u, v) px in the left image and returns an
    :class:`IKResult` whose ``ray_tips`` hold the solved model's tips (left camera
    frame, mm; view "left"; the thumb's only with ``ray_thumb: ray``). Joints never
    NaN, always within eq. 6.
    """

    def __init__(self, calibration: HandCalibration, rig, config: MonoConfig | None = None, ik=None):
        from handmimic.hand.ik import HandSolver, IKConfig

        self.calibration = calibration
        self.rig = rig
        self.config = config or MonoConfig()
        import dataclasses

        # the ray solve is this method; the curl prior is the monocular mode's own setting
        ikc = dataclasses.replace(ik or IKConfig(), ray_solve=True,
                                  ray_synergy_mm_per_rad=float(self.config.ray_synergy_mm_per_rad))
        self.ik = HandSolver(calibration, ikc)
        self._paper = MonoSolver(calibration, rig, self.config) if self.config.ray_thumb == "paper" else None
        self.model = calibration.model
        # the open hand's points in the palm frame (pose = identity)
        open_pts = self.model.points(zero_joints(), HandPose(np.eye(3), np.zeros(3)))
        self._open = {n: np.asarray(open_pts[n], float) for n in ("wrist", "thumb") + _LONG}
        self._K, self._D = rig.K("left"), rig.D("left")
        # the set-up image's wrist->tip lengths, px (the open hand)
        w0 = rig.project(calibration.pose.apply(self._open["wrist"])[None], "left")[0]
        self._l0 = {f: float(np.linalg.norm(rig.project(calibration.pose.apply(self._open[f])[None], "left")[0] - w0))
                    for f in _LONG}
        self._c = np.asarray(rig.camera_center("left"), float) if hasattr(rig, "camera_center") else np.zeros(3)
        self._Rl = np.asarray(rig.pose("left")[0], float) if hasattr(rig, "pose") else np.eye(3)
        self.reset()

    def reset(self) -> None:
        self.ik.reset()
        if getattr(self, "_paper", None) is not None:
            self._paper.reset()
        self.R = np.asarray(self.calibration.palm_R, float).copy()
        self.t = np.asarray(self.calibration.wrist, float).copy()
        self._open_prev = set(_LONG)  # the set-up is the open hand
        self.palm_fitted = False  # whether this frame's palm came from a fit

    def _ray_dir(self, uv) -> np.ndarray:
        x, y = self.rig.normalized_points(np.asarray([uv], float), "left")[0]
        return self._Rl.T @ np.array([x, y, 1.0])

    def _fit_palm(self, obs: dict) -> bool:
        """Re-fit (R, t) to the 2-D points ``obs`` (name -> uv) of open parts; True when accepted."""
        cfg = self.config
        names = list(obs)
        P = np.array([self._open[n] for n in names])
        img = np.array([obs[n] for n in names], float)
        xn = self.rig.normalized_points(img, "left")  # (N, 2) undistorted normalised coordinates
        R, t = self.R, self.t.copy()
        if cfg.ray_palm_fit == "pose" and len(names) >= 4:
            rvec, _ = cv2.Rodrigues(R)
            ok, rvec, tvec = cv2.solvePnP(P, xn.reshape(-1, 1, 2), np.eye(3), None, rvec.copy(), t.reshape(3, 1).copy(),
                                          useExtrinsicGuess=True, flags=cv2.SOLVEPNP_ITERATIVE)
            if not ok:
                return False
            R, t = cv2.Rodrigues(rvec)[0], tvec.reshape(3)
        else:
            # Gauss-Newton on t (and, "roll", a turn about the camera's z axis: R' = Rz(g) R, which a
            # flexion cannot imitate), the residuals in normalised image coordinates, numeric Jacobian
            roll = cfg.ray_palm_fit == "roll"
            R0 = R

            def rz(g):
                c, s_ = math.cos(g), math.sin(g)
                return np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]])

            def resid(x):
                Rx = rz(x[3]) @ R0 if roll else R0
                X = P @ Rx.T + x[:3]
                z = X[:, 2]
                if np.any(z <= 1e-6):
                    return None
                return (X[:, :2] / z[:, None] - xn).reshape(-1)

            x = np.array([*t, 0.0]) if roll else t.copy()
            n = len(x)
            for _ in range(8):
                r0 = resid(x)
                if r0 is None:
                    return False
                J = np.zeros((len(r0), n))
                for i in range(n):
                    h = 1e-3 if i < 3 else 1e-5
                    xi = x.copy()
                    xi[i] += h
                    ri = resid(xi)
                    if ri is None:
                        return False
                    J[:, i] = (ri - r0) / h
                try:
                    dx = np.linalg.solve(J.T @ J + 1e-12 * np.eye(n), -J.T @ r0)
                except np.linalg.LinAlgError:
                    return False
                x = x + dx
                if np.linalg.norm(dx[:3]) < 1e-3 and (not roll or abs(dx[3]) < 1e-6):
                    break
            t = x[:3]
            if roll:
                R = rz(float(np.clip(x[3], -0.2, 0.2))) @ R0
        X = P @ R.T + t
        if not (np.all(np.isfinite(X)) and np.all(X[:, 2] > 1e-6) and np.linalg.det(R) > 0):
            return False
        rms_px = float(np.sqrt(np.mean(np.sum((X[:, :2] / X[:, 2:] - xn) ** 2, axis=1)))) * self._K[0, 0]
        if rms_px > cfg.ray_fit_max_px or np.linalg.norm(t - self.t) > cfg.ray_fit_max_jump_mm:
            return False
        # the depth is the part a flexion of the open fingers imitates: it may only drift slowly
        # (the wrist kept on its fitted ray, which passes through the left camera's centre)
        z = float(np.clip(t[2], self.t[2] - cfg.ray_fit_depth_rate_mm, self.t[2] + cfg.ray_fit_depth_rate_mm))
        t = self._c + (t - self._c) * ((z - self._c[2]) / (t[2] - self._c[2]))
        self.R, self.t = R, t
        return True

    def solve(self, uv: dict) -> IKResult:
        """Joints (deg) from the left view's points: name -> (u, v) px or None."""
        cfg = self.config
        pts = {n: q for n in ("wrist", "thumb") + _LONG if (q := _uv(uv.get(n))) is not None}
        # the palm: fitted to the fingers that were open last frame, else held (following the wrist)
        self.palm_fitted = False
        if cfg.ray_palm_fit != "none" and "wrist" in pts:
            if cfg.ray_open == "image" and self._l0:
                r = {f: float(np.linalg.norm(pts[f] - pts["wrist"])) / self._l0[f] for f in _LONG
                     if f in pts and f in self._l0}
                top = max(r.values(), default=0.0)
                open_tips = [f for f, v in r.items() if v >= top * (1 - cfg.ray_open_band)]
            else:
                open_tips = [f for f in _LONG if f in self._open_prev and f in pts]
            if len(open_tips) >= cfg.ray_min_open:
                self.palm_fitted = self._fit_palm({n: pts[n] for n in ["wrist"] + open_tips})
        if not self.palm_fitted and cfg.ray_follow_wrist and "wrist" in pts:
            d = self._ray_dir(pts["wrist"])
            if d[2] > 1e-9:
                tw = self._c + d * ((self.t[2] - self._c[2]) / d[2])
                if np.all(np.isfinite(tw)) and np.linalg.norm(tw - self.t) < 10 * cfg.ray_fit_max_jump_mm:
                    self.t = tw
        rays = {}
        for f in (_LONG if self._paper is not None else ("thumb",) + _LONG):
            if f in pts:
                d = self._ray_dir(pts[f])
                if np.all(np.isfinite(d)) and d[2] > 0:
                    rays[f] = {"left": (self._c, d)}
        res = self.ik.solve({}, palm=HandPose(self.R, self.t), rays=rays or None)
        if self._paper is not None:
            rp = self._paper.solve(uv)
            for k in ("thumb_tm_fe", "thumb_mcp_aa", "thumb_mcp_fe", "thumb_ip_fe"):
                res.joints[k] = rp.joints[k]
            res.residual_mm["thumb"], res.iterations["thumb"] = rp.residual_mm["thumb"], rp.iterations["thumb"]
        self._open_prev = {f for f in _LONG if res.joints[f"{f}_mcp_fe"] < cfg.ray_open_deg
                           and res.joints[f"{f}_pip_fe"] < cfg.ray_open_deg}
        return res


def fit_mono_fingers(calibration: HandCalibration, rig, uv_frames, n_initial: int = 10) -> HandCalibration:
    """The set-up's hand with each finger's length (and I/M/R splay) fitted to the open hand's image.

    One camera cannot see the hand's size (it is one unknown with its depth), but it
    sees its proportions: with the palm's pose of :func:`calibrate_mono`, each open
    fingertip of the model is moved to the nearest point of the camera ray through
    the observed tip (median of the first ``n_initial`` frames, px) by scaling that
    finger's three lengths (x 0.7..1.4) and, for index/middle/ring, turning its
    splay in the palm plane (within +-10 deg). Without this a default hand's
    proportions read as flexion in the ray solve (measured: every-frame joint
    median 8 deg, against 2 deg with the sequence's own hand).
    """
    import copy

    frames = list(uv_frames)[:max(1, n_initial)]
    params = copy.deepcopy(calibration.params)
    pose = calibration.pose
    R = np.asarray(pose.R, float)
    Rl = np.asarray(rig.pose("left")[0], float)
    c = np.asarray(rig.camera_center("left"), float)
    for f in ("thumb",) + _LONG:
        pts = [q for fr in frames if (q := _uv(fr.get(f))) is not None]
        if not pts:
            continue
        x, y = rig.normalized_points(np.median(np.array(pts), axis=0)[None], "left")[0]
        d = Rl.T @ np.array([x, y, 1.0])
        d /= np.linalg.norm(d)
        model = HandModel(params)
        root = model.chain(f, zero_joints(), pose)[0]
        tip = model.points(zero_joints(), pose)[f]
        L = float(np.linalg.norm(tip - root))
        u = (tip - root) / L
        # the point of the ray nearest the finger's line through root along u
        w0 = c - root
        b = float(d @ u)
        den = 1.0 - b * b
        if den < 1e-9:
            continue
        tr = (b * float(u @ w0) - float(d @ w0)) / den  # along the ray
        T = c + tr * d
        if tr <= 0 or not np.all(np.isfinite(T)):
            continue
        v = T - root
        fp = params.fingers[f]
        sc = float(np.clip(np.linalg.norm(v) / L, 0.7, 1.4))
        fp.lengths = tuple(sc * q for q in fp.lengths)
        if f != "thumb":
            up, vp = R.T @ u, R.T @ v
            delta = math.degrees(math.atan2(up[0] * vp[1] - up[1] * vp[0], up[0] * vp[0] + up[1] * vp[1]))
            delta = float(np.clip(delta, -10.0, 10.0))
            best, base = None, fp.splay_deg
            for sgn in (1.0, -1.0):  # the splay's sign in the palm plane depends on the side
                fp.splay_deg = base + sgn * delta
                e = np.linalg.norm(HandModel(params).points(zero_joints(), pose)[f] - root - v)
                if best is None or e < best[0]:
                    best = (e, fp.splay_deg)
            fp.splay_deg = best[1]
    return HandCalibration(params, calibration.palm_R, calibration.wrist)


def make_mono_solver(calibration: HandCalibration, rig, config: MonoConfig | None = None, ik=None,
                     initial_uv=None):
    """The monocular solver of ``config.method``: :class:`RayMonoSolver` ("ray") or :class:`MonoSolver` ("paper").

    initial_uv : the set-up's frames (name -> (u, v) px), for the ray method's finger fit
        (:func:`fit_mono_fingers`, ``ray_fit_fingers``).
    """
    config = config or MonoConfig()
    if not isinstance(config, MonoConfig):
        raise HandmimicError("make_mono_solver: config must be a MonoConfig")
    if config.method == "ray":
        if config.ray_fit_fingers and initial_uv:
            calibration = fit_mono_fingers(calibration, rig, initial_uv, n_initial=len(list(initial_uv)))
        return RayMonoSolver(calibration, rig, config, ik)
    if config.method == "paper":
        return MonoSolver(calibration, rig, config)
    raise HandmimicError(f"mono config: method must be one of {', '.join(MONO_METHODS)}, not {config.method!r}")
