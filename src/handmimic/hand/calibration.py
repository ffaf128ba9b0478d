"""Human hand calibration (paper §4.1): the user's hand model and its fixed frames.

The paper calibrates the hand off-line, interactively, "to adapt to various
users", and computes during initialisation the fixed transforms T_h^fr of
eq. 8 between the hand frame Oh (origin at the wrist point, the camera's axes)
and the finger-root frames Ofr, under the assumption that the hand's
orientation does not change. This module does that from 3-D points:

1. **Initial pose** (fig. 2; DESIGN.md: held still for >= 10 frames): the
   median of each tracked point over the first frames.
2. **Palm plane and hand frame**: a similarity fit (Umeyama; scale, rotation,
   the wrist as origin) of the model's initial-pose points (wrist, four
   fingertips, the little tip when given) to the observed ones. The model's
   long fingers lie in the palm plane at rest, so the fit's z axis is the palm
   normal; its sign (toward the cameras, the palm side) and the side of the
   hand (where the thumb is) are decided before the fit.
3. **Segment lengths and finger roots**: with fingertips alone the split of a
   finger's length into phalanges is not observable: a planar 3-link finger
   with DIP = 2/3 PIP has two free joints for the two in-plane coordinates of
   its tip, so any split reproduces the same tip path (also during a flexion).
   The roots and the split therefore come from the scaled anatomical model
   (:class:`~handmimic.hand.model.HandParams` x the fitted scale), and each
   finger's total length and rest direction (splay, elevation) from its own
   initial-pose tip. A hand that is a scaled default hand (the renderer's,
   +-15 %) is recovered exactly; a real hand's proportions are an assumption,
   which shows up as IK residual, not as wrong joint angles of the open hand.
   Only near the joint limits of eq. 6 (a fist) does a wrong split show, as a
   few mm of residual (tests/test_hand_proportions.py); a hand whose phalanges
   differ by +-15 % from the default proportions and whose roots are off by
   +-5 mm costs p95 ~6 deg of MCP/PIP on the synthetic movements
   (benchmarks/bench_ik.py ``synthetic-proportions``), while the flexed
   fingertips' stereo points are off by ~13 mm (median, the synthetic
   movements): too noisy to refine the split from, so it is not refined.
4. **Calibration motion** (optional, each finger flexing once): a check of
   the fit, the median IK residual over those frames (``motion_residual_mm``).

:func:`calibrate_from_skeleton` is the variant for data that carries every
joint (21-keypoint hand data sets): then roots and phalanx lengths are measured
directly and the palm orientation is known in every frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from handmimic.errors import HandmimicError
from handmimic.hand.model import (
    FINGERS, TRACKED_FINGERS, HandModel, HandParams, HandPose, load_hand, save_hand,
    zero_joints,
)

__all__ = [
    "HandCalibration", "calibrate_hand", "calibrate_hand_from_sequence", "calibrate_from_skeleton",
    "palm_frames_from_skeleton", "initial_pose_points", "draw_calibration",
]

_FIT_POINTS = ("wrist", "index", "middle", "ring", "thumb", "little")


@dataclass
class HandCalibration:
    """One user's calibrated hand and the fixed frames of eq. 8.

    Attributes
    ----------
    params : HandParams
        The user's hand (palm frame, mm, degrees): roots, segment lengths, rest directions.
    palm_R : (3, 3)
        Rotation palm frame -> left camera frame at calibration (the hand's
        orientation, assumed constant, §4.1).
    wrist : (3,)
        The wrist point at calibration, left camera frame, mm.
    scale : float
        The user's hand relative to the default adult hand.
    rms_mm : float
        RMS distance of the initial-pose points to the fitted model, mm.
    motion_residual_mm : float or None
        Median IK residual over the calibration motion's frames, mm (None without one).
    frames : int
        Number of frames used.
    """

    params: HandParams
    palm_R: np.ndarray = field(default_factory=lambda: HandPose.facing_camera().R)
    wrist: np.ndarray = field(default_factory=lambda: HandPose.facing_camera().t)
    scale: float = 1.0
    rms_mm: float = 0.0
    motion_residual_mm: float | None = None
    frames: int = 0

    def __post_init__(self):
        self.palm_R = np.asarray(self.palm_R, dtype=float).reshape(3, 3)
        self.wrist = np.asarray(self.wrist, dtype=float).reshape(3)
        if not np.allclose(self.palm_R @ self.palm_R.T, np.eye(3), atol=1e-6) or np.linalg.det(self.palm_R) < 0:
            raise HandmimicError("hand calibration: palm_R must be a rotation matrix")
        if not np.all(np.isfinite(self.wrist)):
            raise HandmimicError("hand calibration: the wrist point must be finite")

    # -- derived frames -------------------------------------------------------
    @property
    def side(self) -> str:
        return self.params.side

    @property
    def model(self) -> HandModel:
        return HandModel(self.params)

    @property
    def pose(self) -> HandPose:
        """The palm's pose at calibration: p_cam = palm_R @ p_palm + wrist."""
        return HandPose(self.palm_R, self.wrist)

    def palm_plane(self) -> tuple[np.ndarray, float]:
        """The palm plane in the left camera frame: unit normal n (3,) toward the palm side, and d (mm) with n.x = d."""
        n = self.palm_R[:, 2]
        return n, float(n @ self.wrist)

    def root_transforms(self) -> dict[str, np.ndarray]:
        """T_h^fr of eq. 8 for every finger: (4, 4) maps finger-root coordinates to the hand frame Oh (mm).

        Oh has the wrist point as origin and the camera's axes, so
        ``ft_h = T[:3, :3] @ ft_fr + T[:3, 3]`` and ``ft_c = ft_h + wrist``.
        """
        m = self.model
        out = {}
        for f in FINGERS:
            o, A = m.root_frame(f)
            T = np.eye(4)
            T[:3, :3] = self.palm_R @ A
            T[:3, 3] = self.palm_R @ o
            out[f] = T
        return out

    def with_pose(self, palm_R, wrist) -> "HandCalibration":
        """The same hand in another orientation/position (mm, left camera frame)."""
        return HandCalibration(self.params, palm_R, wrist, self.scale, self.rms_mm, self.motion_residual_mm,
                               self.frames)

    # -- hand.yaml --------------------------------------------------------------
    def to_dict(self) -> dict:
        n, d = self.palm_plane()
        return {
            "palm_R": self.palm_R.tolist(),
            "wrist_mm": self.wrist.tolist(),
            "scale": float(self.scale),
            "rms_mm": float(self.rms_mm),
            "motion_residual_mm": None if self.motion_residual_mm is None else float(self.motion_residual_mm),
            "frames": int(self.frames),
            # derived, for the reader (ignored on load)
            "palm_plane": {"normal": n.tolist(), "d_mm": d},
            "root_transforms": {f: T.round(6).tolist() for f, T in self.root_transforms().items()},
        }

    def save(self, path: str | Path) -> None:
        """Write hand.yaml: the hand parameters and, under ``calibration``, the frames."""
        save_hand(self.params, path, extra={"calibration": self.to_dict()})

    @classmethod
    def load(cls, path: str | Path) -> "HandCalibration":
        """Read hand.yaml; a file with only ``hand`` gives the default initial pose (facing the camera at 500 mm).

        Raises HandmimicError naming the file for a malformed ``calibration`` key.
        """
        params, extra = load_hand(path)
        c = extra.get("calibration")
        if c is None:
            pose = HandPose.facing_camera()
            return cls(params, pose.R, pose.t)
        try:
            return cls(params, np.array(c["palm_R"], dtype=float), np.array(c["wrist_mm"], dtype=float),
                       float(c.get("scale", 1.0)), float(c.get("rms_mm", 0.0)), c.get("motion_residual_mm"),
                       int(c.get("frames", 0)))
        except (KeyError, TypeError, ValueError) as e:
            raise HandmimicError(f"hand file {path}: bad 'calibration' section ({e}); recalibrate with "
                                 f"`handmimic calibrate hand`") from None


# -- helpers ----------------------------------------------------------------------
def _finite(p) -> np.ndarray | None:
    if p is None:
        return None
    a = np.asarray(p, dtype=float).reshape(-1)
    return a if a.shape == (3,) and np.all(np.isfinite(a)) else None


def initial_pose_points(xyz_frames, n_initial: int = 10) -> dict[str, np.ndarray]:
    """Median of each point over the first ``n_initial`` frames that hold it: name -> (3,) mm."""
    out = {}
    for name in _FIT_POINTS:
        pts = [q for fr in xyz_frames[:n_initial] if (q := _finite(fr.get(name))) is not None]
        if pts:
            out[name] = np.median(np.array(pts), axis=0)
    return out


def _umeyama(src: np.ndarray, dst: np.ndarray, fixed_origin: bool):
    """Similarity dst ~ s R src + t (R proper); with ``fixed_origin`` the first point pair maps exactly."""
    if fixed_origin:
        ms, md = src[0], dst[0]
    else:
        ms, md = src.mean(0), dst.mean(0)
    a, b = src - ms, dst - md
    U, S, Vt = np.linalg.svd(b.T @ a)
    d = np.sign(np.linalg.det(U @ Vt)) or 1.0
    D = np.diag([1.0, 1.0, d])
    R = U @ D @ Vt
    s = float(np.trace(np.diag(S) @ D) / max((a ** 2).sum(), 1e-12))
    return s, R, md - s * R @ ms


def _rest_angles(x0: np.ndarray) -> tuple[float, float]:
    """(splay_deg, elevation_deg) of a right-hand palm-frame direction (model convention)."""
    x0 = x0 / np.linalg.norm(x0)
    e = math.degrees(math.asin(max(-1.0, min(1.0, x0[2]))))
    s = math.degrees(math.atan2(x0[0], x0[1]))
    return s, e


def _side_of(pts: dict[str, np.ndarray]) -> str:
    """Right or left hand from the initial pose: palm toward the cameras, thumb on +x = y x z for a right hand."""
    w, m, t = pts["wrist"], pts["middle"], pts["thumb"]
    y = m - w
    y /= np.linalg.norm(y)
    z = -(w / np.linalg.norm(w))  # toward the camera: the palm side
    x = np.cross(y, z)
    return "right" if (t - w) @ x > 0 else "left"


# -- calibration from tracked points -------------------------------------------------
def calibrate_hand(xyz_frames, side: str | None = None, n_initial: int = 10, base: HandParams | None = None,
                   motion: bool = True, keep_lengths: bool = False, origin: str = "wrist") -> HandCalibration:
    """Calibrate the user's hand from 3-D points (§4.1).

    Parameters
    ----------
    xyz_frames : sequence of dict
        Per frame, name -> (3,) mm in the left camera frame (or None): at least
        ``wrist``, ``thumb``, ``index``, ``middle``, ``ring``; ``little`` is
        used when present. The first ``n_initial`` frames are the initial pose
        (fig. 2); the frames after it, if any, are the calibration motion.
    side : "right" | "left" | None
        The hand; None decides it from where the thumb is.
    base : HandParams, optional
        The anatomical prior that is scaled (default: the adult default hand).
    motion : bool
        Use the frames after the initial pose to check and lengthen fingers.
    keep_lengths : bool
        Keep ``base`` as it is (a hand calibrated before) and fit only the
        hand's pose: the initialisation of a session with a known hand.
    origin : "wrist" | "tips"
        Where the scale and the finger roots' place along the hand come from (without
        ``keep_lengths``). "wrist" (the default, as before): the similarity fit through the
        wrist point, the roots at the scaled model's place from it. "tips"
        (:func:`_tips_scale_and_offset`): the scale from the five fingertips alone, and the
        roots moved along the hand's long axis to where the tips put the model's wrist; the
        wrist point still gives the origin and the orientation. The tracked wrist is a
        landmark of the silhouette (the palm centre plus a set-up offset), not the wrist
        joint: on the rendered hands it sits 3-6 mm toward the fingers (seeds 0-11 at
        640x480), so "wrist" calibrated every finger 1-6 % short (index/middle/ring
        -2.5 % on median; "tips": +-1.5 %, median +0.3 %), and a folded finger that is too
        short is solved with too little flexion (index PIP 2-7 deg under on the truth's tips).

    Returns
    -------
    HandCalibration

    Raises
    ------
    HandmimicError
        A required point is missing from the initial frames, or the points are degenerate.
    """
    xyz_frames = list(xyz_frames)
    if len(xyz_frames) == 0:
        raise HandmimicError("hand calibration needs at least one frame of 3-D points")
    n_initial = max(1, min(int(n_initial), len(xyz_frames)))
    pts = initial_pose_points(xyz_frames, n_initial)
    missing = [p for p in ("wrist",) + TRACKED_FINGERS if p not in pts]
    if missing:
        raise HandmimicError(f"hand calibration: the initial-pose frames lack the points {missing}; "
                             f"show the open hand (fig. 2) to both cameras at the start")
    if np.linalg.norm(pts["middle"] - pts["wrist"]) < 20.0:
        raise HandmimicError("hand calibration: the wrist and the middle fingertip are < 20 mm apart; "
                             "the initial pose is not an open hand, or the points are not in mm (check the rig's units)")
    side = side or (base.side if keep_lengths and base is not None else _side_of(pts))
    if side not in ("right", "left"):
        raise HandmimicError(f"hand calibration: side must be 'right' or 'left', not {side!r}")
    prior = HandParams.from_dict({**(base or HandParams()).to_dict(), "side": side})
    names = [n for n in _FIT_POINTS if n in pts]
    model_pts = HandModel(prior).points(zero_joints())
    src = np.array([model_pts[n] for n in names])
    dst = np.array([pts[n] for n in names])
    s, R, t = _umeyama(src, dst, fixed_origin=True)
    if not (0.3 < s < 3.0):
        raise HandmimicError(f"hand calibration: the points give a hand {s:.2f} times the default size; "
                             f"check the rig's units (mm)")
    if keep_lengths:
        params, s_out = prior, 1.0
        # orientation only: refit with the scale fixed at 1
        a, b = src - src[0], dst - dst[0]
        U, _, Vt = np.linalg.svd(b.T @ a)
        R = U @ np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt)) or 1.0]) @ Vt
    else:
        if origin not in ("wrist", "tips"):
            raise HandmimicError(f"hand calibration: origin must be 'wrist' or 'tips', not {origin!r}")
        shift = np.zeros(3)
        if origin == "tips":
            got = _tips_scale_and_offset(prior, pts, R)
            if got is not None:
                s, shift = got
        params, s_out = prior.scaled(s), s
        mirror = np.array([-1.0 if side == "left" else 1.0, 1.0, 1.0])
        if shift.any():
            for f in FINGERS:
                fp = params.fingers[f]
                fp.root = tuple(float(v) for v in np.asarray(fp.root) + shift)
        for f in FINGERS:
            if f not in pts:
                continue
            fp = params.fingers[f]
            tip = R.T @ (pts[f] - pts["wrist"]) * mirror  # right-hand palm frame
            d = tip - np.asarray(fp.root)
            total = float(np.linalg.norm(d))
            if total < 5.0:
                continue
            k = total / sum(fp.lengths)
            fp.lengths = tuple(k * L for L in fp.lengths)
            fp.splay_deg, fp.elevation_deg = _rest_angles(d)
    # how far the observed hand is from a scaled default one (before the per-finger lengths absorb it)
    fit = (src - src[0]) @ R.T * (s if not keep_lengths else 1.0) + dst[0]
    rms = float(np.sqrt(np.mean(np.sum((fit - dst) ** 2, axis=1))))
    cal = HandCalibration(params, R, pts["wrist"], s_out, rms, None, len(xyz_frames))
    if motion and len(xyz_frames) > n_initial:
        _use_motion(cal, xyz_frames[n_initial:])
    return cal


def _tips_scale_and_offset(prior: HandParams, pts: dict, R: np.ndarray):
    """``calibrate_hand``'s origin "tips": (scale, root shift (3,) mm in the right-hand palm frame)
    or None (fewer than four fingertips).

    The similarity fit (Umeyama, free translation) of the prior's open-hand fingertips (thumb,
    index, middle, ring, little when seen) to the measured ones gives the scale without the wrist
    point, and the place of the model's wrist along the hand's long axis (the palm frame's y; the
    fit's other two components are left out: the near-planar tips leave the origin's depth and
    side 5-10 mm uncertain, its place along the fingers to ~1 mm). The shift is that place minus
    the wrist point's, which every finger root is moved by so that, with the wrist point as the
    origin (eq. 8), the roots are where the tips put them."""
    names = [n for n in ("thumb", "index", "middle", "ring", "little") if n in pts]
    if len(names) < 4:
        return None
    model_pts = HandModel(prior).points(zero_joints())
    s, R2, t = _umeyama(np.array([model_pts[n] for n in names]), np.array([pts[n] for n in names]),
                        fixed_origin=False)
    if not (0.3 < s < 3.0):
        return None
    off = R.T @ (t - pts["wrist"])  # the model's wrist from the wrist point, palm frame (y: along the hand)
    return float(s), np.array([0.0, float(off[1]), 0.0])


def _use_motion(cal: HandCalibration, frames) -> None:
    """Median IK residual over the calibration motion (a check of the fit: lengths are not changed).

    With fingertips alone a flexion does not tell the phalanges apart (module
    docstring), and a tracker's occasional wrong point would only bias a fit,
    so the motion serves as a check: a large residual says the hand or the
    points are off.
    """
    from handmimic.hand.ik import HandSolver  # the solver needs this module's class

    solver = HandSolver(cal)
    res = []
    for fr in frames:
        r = solver.solve(fr)
        res += [v for v in r.residual_mm.values() if v is not None]
    cal.motion_residual_mm = float(np.median(res)) if res else None


def calibrate_hand_from_sequence(seq, use_truth: bool = False, n_initial: int = 10, side: str | None = None,
                                 max_frames: int | None = None, stereo_config=None,
                                 tracker_config=None) -> HandCalibration:
    """Calibrate from a sequence folder (contract 2): track both views, match, triangulate, then :func:`calibrate_hand`.

    ``seq`` is a path or an opened :class:`handmimic.io.sequence.Sequence`.
    With ``use_truth`` the 3-D points come from truth.jsonl (synthetic
    sequences) instead of the tracker.
    """
    from handmimic.io.sequence import Sequence

    if not hasattr(seq, "frames"):
        seq = Sequence.open(seq)
    if use_truth:
        truth = getattr(seq, "truth", None)
        if not truth:
            raise HandmimicError("the sequence has no truth.jsonl; calibrate from the tracked points instead")
        frames = [{n: (p.get("xyz") if isinstance(p, dict) else None) for n, p in t.get("points", {}).items()}
                  for t in truth[:max_frames]]
    else:
        frames = track_xyz(seq, max_frames, stereo_config, tracker_config)
    return calibrate_hand(frames, side=side, n_initial=n_initial)


def track_xyz(seq, max_frames=None, stereo_config=None, tracker_config=None) -> list[dict]:
    """3-D points of every frame of a stereo sequence: per frame name -> (3,) mm or None (tracker + §3.3 matcher)."""
    from handmimic.vision.stereo import StereoMatcher
    from handmimic.vision.tracker import FingertipTracker

    rig = seq.rig
    if rig is None or not rig.is_stereo:
        raise HandmimicError(f"hand calibration of {getattr(seq, 'path', 'the sequence')} needs a stereo rig "
                             f"(K2, R, T in rig.yaml)")
    if not seq.is_stereo:
        raise HandmimicError(f"hand calibration of {getattr(seq, 'path', 'the sequence')} needs both views "
                             f"(a right/ folder or right.mp4)")
    tl, tr = FingertipTracker(tracker_config), FingertipTracker(tracker_config)
    matcher = StereoMatcher(rig, stereo_config)
    out = []
    for i, fr in enumerate(seq.frames()):
        if max_frames is not None and i >= max_frames:
            break
        gl, gr = _grey(fr.left), _grey(fr.right)
        rl = tl.update(gl)
        rr = tr.update(gr)
        m = matcher.match(gl, gr, rl.points, rr)
        out.append({n: (sp.xyz if sp.xyz is not None and sp.reliable else None) for n, sp in m.items()})
    return out


def _grey(img):
    import cv2

    img = np.asarray(img)
    return cv2.cvtColor(img, cv2.COLOR_BGR2GRAY) if img.ndim == 3 else img


# -- calibration from full skeletons (hand data sets) ------------------------------------
def palm_frames_from_skeleton(origin, roots: dict[str, np.ndarray], side: str):
    """Palm orientation in every frame of a 21-keypoint skeleton.

    origin : (N, 3) the hand point used as the wrist (camera or data-set frame).
    roots : finger -> (N, 3) the finger's first joint (needs index, middle, ring, thumb).
    Returns R (N, 3, 3): palm frame -> data frame (y toward the middle root,
    z the palm normal, x = y x z toward the thumb for a right hand).
    """
    y = roots["middle"] - origin
    y /= np.linalg.norm(y, axis=1, keepdims=True)
    across = roots["index"] - roots["ring"]
    across -= (across * y).sum(1, keepdims=True) * y
    across /= np.linalg.norm(across, axis=1, keepdims=True)
    # index is on the thumb's side: x (toward the thumb for a right hand)
    x = across if side == "right" else -across
    z = np.cross(x, y)
    return np.stack([x, y, z], axis=2)


def calibrate_from_skeleton(origin, chains: dict[str, np.ndarray], side: str):
    """A hand fitted to data that carries every joint (e.g. STB, MediaPipe keypoints).

    Parameters
    ----------
    origin : (N, 3)
        The palm point used as the wrist, mm.
    chains : finger -> (N, 4, 3)
        Each finger's root joint, the two middle joints and the tip, mm
        (fingers II-V: MCP, PIP, DIP, tip; thumb: its first joint, MCP, IP, tip).
    side : "right" | "left"

    Returns
    -------
    (HandCalibration, R (N, 3, 3))
        The hand (roots = median root positions in the palm frame, lengths =
        median bone lengths, rest direction = the direction of the most extended
        frame) with frame 0's pose, and the palm orientation of every frame for
        :meth:`handmimic.hand.ik.HandSolver.solve`'s ``palm`` argument.
    """
    origin = np.asarray(origin, dtype=float)
    R = palm_frames_from_skeleton(origin, {f: c[:, 0] for f, c in chains.items()}, side)
    mirror = np.array([-1.0 if side == "left" else 1.0, 1.0, 1.0])
    base = HandParams(side=side)
    fingers = dict(base.fingers)
    for f, c in chains.items():
        local = np.einsum("nji,nkj->nki", R, c - origin[:, None, :]) * mirror  # right-hand palm frame
        root = np.median(local[:, 0], axis=0)
        lengths = np.median(np.linalg.norm(np.diff(c, axis=1), axis=2), axis=0)
        old = base.fingers[f]
        if f == "thumb":
            splay, elev, flex_dir, twist = _fit_thumb(local, old)
            fingers[f] = type(old)(root=tuple(root), lengths=tuple(lengths), radii=old.radii, splay_deg=splay,
                                   elevation_deg=elev, flex_dir=flex_dir, twist_deg=twist)
            continue
        reach = np.linalg.norm(local[:, 3] - local[:, 0], axis=1)
        i = int(np.argmax(reach))
        d = local[i, 3] - local[i, 0]
        d[2] = 0.0  # rest direction in the palm plane: the fully extended finger
        splay, _ = _rest_angles(d)
        fingers[f] = type(old)(root=tuple(root), lengths=tuple(lengths), radii=old.radii, splay_deg=splay,
                               elevation_deg=0.0, flex_dir=old.flex_dir, twist_deg=old.twist_deg)
    params = HandParams(side=side, fingers=fingers)
    s = float(np.linalg.norm(fingers["middle"].root) / np.linalg.norm(HandParams().fingers["middle"].root))
    return HandCalibration(params, R[0], origin[0], s, 0.0, None, len(origin)), R


def _fit_thumb(local: np.ndarray, default):
    """The thumb's chain geometry from its joints over many frames (right-hand palm frame, (N, 4, 3) mm).

    The model's TM flexion sweeps the metacarpal in one plane (TM-AA = 0): that
    plane is the best fit through the metacarpal directions; the rest direction
    is the least flexed of them, the flexion side the one across the palm (-x).
    The twist of the MCP/IP flexion plane about the metacarpal is the median
    over frames where the distal phalanx is visibly bent.
    Returns (splay_deg, elevation_deg, flex_dir, twist_deg); the defaults where
    the data do not move enough to tell.
    """
    m = local[:, 1] - local[:, 0]
    m /= np.linalg.norm(m, axis=1, keepdims=True)
    _, sv, Vt = np.linalg.svd(m, full_matrices=False)
    e1, e2 = Vt[0], Vt[1]
    phi = np.arctan2(m @ e2, m @ e1)
    if np.ptp(phi) < np.radians(5.0):
        x0 = np.median(m, axis=0)
        s, e = _rest_angles(x0)
        return s, e, default.flex_dir, default.twist_deg
    # the direction of increasing flexion: across the palm
    for sign in (1.0, -1.0):
        ph = sign * phi
        rest = np.percentile(ph, 1.0)
        x0 = np.cos(rest) * e1 + np.sin(rest) * sign * e2
        z0 = -np.sin(rest) * e1 + np.cos(rest) * sign * e2
        if z0[0] < 0:
            break
    tm = sign * phi - rest
    s, e = _rest_angles(x0)
    y0 = np.cross(z0, x0)
    u = local[:, 3] - local[:, 2]
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    perp = u - (u * m).sum(1, keepdims=True) * m
    n = np.linalg.norm(perp, axis=1)
    ok = n > 0.25
    twist = default.twist_deg
    if ok.sum() >= 5:
        c = perp[ok] / n[ok, None]
        zl = -np.sin(tm[ok])[:, None] * x0 + np.cos(tm[ok])[:, None] * z0
        tw = np.degrees(np.arctan2(c @ y0, (c * zl).sum(1)))
        twist = float(np.median(tw))
    return s, e, tuple(float(v) for v in z0), twist


# -- the picture -------------------------------------------------------------------------
def draw_calibration(image, cal: HandCalibration, rig, view: str = "left") -> np.ndarray:
    """The fitted model (initial pose) drawn over an image: bones, joints, tips; returns a BGR image."""
    import cv2

    img = np.asarray(image)
    out = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR) if img.ndim == 2 else img.copy()
    sk = cal.model.skeleton(zero_joints(), cal.pose)
    colours = {"thumb": (0, 0, 255), "index": (0, 255, 0), "middle": (255, 128, 0), "ring": (255, 0, 255),
               "little": (0, 255, 255)}
    w = rig.project(sk["wrist"][None], view)[0]
    for f in FINGERS:
        uv = rig.project(sk[f], view)
        col = colours[f]
        cv2.line(out, tuple(int(round(c)) for c in w), tuple(int(round(c)) for c in uv[0]), (160, 160, 160), 1,
                 cv2.LINE_AA)
        for a, b in zip(uv[:-1], uv[1:]):
            cv2.line(out, tuple(int(round(c)) for c in a), tuple(int(round(c)) for c in b), col, 2, cv2.LINE_AA)
        for p in uv:
            cv2.circle(out, tuple(int(round(c)) for c in p), 3, col, -1, cv2.LINE_AA)
    cv2.circle(out, tuple(int(round(c)) for c in w), 5, (255, 255, 255), 2, cv2.LINE_AA)
    cv2.putText(out, f"{cal.side} hand x{cal.scale:.2f}, fit rms {cal.rms_mm:.1f} mm", (8, 20),
                cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
    return out
