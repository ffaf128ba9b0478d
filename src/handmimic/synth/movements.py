"""The paper's 17 standard movements (§5) as seeded joint and pose trajectories.

Every trajectory starts in the **initial pose** (fig. 2: open hand, palm to
the cameras, fingers up; all joints 0) held still for at least 10 frames, then
closes the fingers its name lists (T thumb, I index, M middle, R ring) along
minimum-jerk profiles with a small per-finger stagger, and ends in a held
posture. ``OH`` stays open, ``TIMR`` keeps the little finger open (it follows
the ring finger only a little, as a real one does), ``CH`` closes the little
finger too (a fist).

Closed postures (degrees): fingers MCP 60-85, PIP 80-105, DIP = 2/3 PIP
(eq. 7); the thumb across the palm with TM 50-60, MCP 40-50, IP 35-45 (with
the thumb geometry of ``hand/model.py`` that puts its tip over the palm).
Every value stays within ``LIMITS`` (eq. 6).

Seeded variation (``make_trajectory(name, seed)``): hand size +-15 %
(:meth:`HandParams.scaled`) with +-5 % per-finger jitter, distance
350-650 mm, stereo baseline 50-150 mm, a small wrist drift (translation
and roll/tilt) during the movement, the speed and the holds. The hand and rig
depend on the seed only, so one seed is one person in front of one rig across
all movements; the timing and the closed posture also depend on the movement.

Extras beyond the paper: ``CAL`` (each finger flexes once and reopens, for hand
calibration), ``OUT`` (the open hand leaves both views, comes back to the
initial pose, holds it, then closes I and M: loss and re-initialisation) and
:func:`make_tour` / ``TOUR`` (several movements in a row, reopening in
between, for the demo).
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from handmimic.errors import HandmimicError
from handmimic.hand.model import (
    ALL_JOINTS,
    FINGERS,
    HandModel,
    HandParams,
    HandPose,
    constrain,
    limit_violations,
    zero_joints,
)

__all__ = [
    "MOVEMENTS", "EXTRA_MOVEMENTS", "DEFAULT_TOUR", "Trajectory",
    "make_trajectory", "make_tour", "movement_fingers", "check_movement",
]

MOVEMENTS: tuple[str, ...] = (
    "OH", "T", "I", "M", "R", "TI", "TM", "TR", "IM", "IR", "MR",
    "TIM", "TIR", "IMR", "TMR", "TIMR", "CH",
)
EXTRA_MOVEMENTS: tuple[str, ...] = ("CAL", "OUT", "TOUR")
DEFAULT_TOUR: tuple[str, ...] = ("I", "TI", "IM", "TIMR", "CH")

MIN_HOLD = 10  # still initial-pose frames every sequence starts with (contract 2)
_LETTER = {"T": "thumb", "I": "index", "M": "middle", "R": "ring"}
_JOINTS_OF = {f: [j for j in ALL_JOINTS if j.startswith(f + "_")] for f in FINGERS}
DEPTH_RANGE = (350.0, 650.0)  # wrist depth, mm, drift included
LITTLE_FOLLOW = 0.2  # fraction of the ring finger's flexion the little finger follows


def check_movement(name: str) -> str:
    """The canonical (upper-case) movement name; HandmimicError naming the choices when unknown."""
    n = str(name).strip().upper()
    if n not in MOVEMENTS + EXTRA_MOVEMENTS:
        raise HandmimicError(
            f"unknown movement {name!r}; choose one of {', '.join(MOVEMENTS + EXTRA_MOVEMENTS)} (or all)")
    return n


def movement_fingers(name: str) -> tuple[str, ...]:
    """Fingers a standard movement closes, e.g. ``"TI"`` -> ``("thumb", "index")``; CH: all five; OUT: I, M."""
    n = check_movement(name)
    if n == "CH":
        return FINGERS
    if n == "OUT":
        return ("index", "middle")
    if n in ("OH",) + EXTRA_MOVEMENTS:
        return ()
    return tuple(_LETTER[c] for c in n)


@dataclass
class Trajectory:
    """A synthetic movement: per-frame joints and palm poses, with the hand and rig it was made for.

    Attributes
    ----------
    name : str
    seed : int
    fps : float
    params : HandParams
        The (varied) hand.
    joints : list of dict
        Per frame, every joint of ``ALL_JOINTS``, deg.
    poses : list of HandPose
        Per frame, palm frame -> left camera frame, mm.
    baseline_mm : float
        Stereo baseline the trajectory was framed for (the right camera at +x).
    distance_mm : float
        Depth of the wrist point in the initial pose, mm.
    hold_frames : int
        Still initial-pose frames at the start (>= 10).
    info : dict
        The other sampled values (scale, speed, drift ...), for meta.json.
    """

    name: str
    seed: int
    fps: float
    params: HandParams
    joints: list[dict]
    poses: list[HandPose]
    baseline_mm: float
    distance_mm: float
    hold_frames: int
    info: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.joints)

    def times(self) -> np.ndarray:
        """(N,) frame times, s."""
        return np.arange(len(self)) / self.fps


def _minjerk(tau):
    tau = np.clip(tau, 0.0, 1.0)
    return tau ** 3 * (10 - 15 * tau + 6 * tau ** 2)


class _Timeline:
    """Joint postures and a 6-vector pose drift, built segment by segment (frame 0 = start)."""

    def __init__(self, start: dict[str, float]):
        self.joints: list[dict[str, float]] = [dict(start)]
        self.drift: list[np.ndarray] = [np.zeros(6)]

    def hold(self, n: int) -> None:
        for _ in range(int(n)):
            self.joints.append(dict(self.joints[-1]))
            self.drift.append(self.drift[-1].copy())

    def move(self, target: dict[str, float], n: int, timing: dict[str, tuple[float, float]] | None = None,
             groups: dict[str, str] | None = None, drift: np.ndarray | None = None) -> None:
        """``n`` frames from the current posture to ``target`` (the last frame is ``target``).

        timing : group -> (start, end) fractions of the segment for that finger's motion.
        groups : finger -> timing group (the little finger may move with the ring finger).
        drift : target pose drift (dx, dy, dz mm, roll, pitch, yaw deg), on the whole segment.
        """
        n = int(n)
        if n <= 0:
            return
        a, d0 = self.joints[-1], self.drift[-1]
        d1 = d0 if drift is None else np.asarray(drift, float)
        timing = timing or {}
        groups = groups or {}
        for k in range(1, n + 1):
            x = k / n
            cur = {}
            for f in FINGERS:
                t0, t1 = timing.get(groups.get(f, f), (0.0, 1.0))
                s = 1.0 if k == n else float(_minjerk((x - t0) / max(t1 - t0, 1e-9)))
                for j in _JOINTS_OF[f]:
                    cur[j] = a[j] + (target[j] - a[j]) * s
            self.joints.append(cur)
            self.drift.append(d0 + (d1 - d0) * float(_minjerk(x)))

    def __len__(self):
        return len(self.joints)


# --------------------------------------------------------------- variation
def _rng(seed: int, *keys) -> np.random.Generator:
    extra = [zlib.crc32(str(k).encode()) for k in keys]
    return np.random.default_rng([int(seed) & 0xFFFFFFFF, *extra])


def varied_hand(seed: int, side: str = "right", base: HandParams | None = None) -> tuple[HandParams, float]:
    """The seed's hand: ``base`` scaled by 0.85-1.15 with +-5 % per-finger jitter; returns (params, scale)."""
    rng = _rng(seed, "hand")
    s = float(rng.uniform(0.85, 1.15))
    p = (base or HandParams(side=side)).scaled(s)
    for f in FINGERS:
        fp = p.fingers[f]
        kl, kr = rng.uniform(0.95, 1.05, size=2)
        fp.lengths = tuple(float(kl * x) for x in fp.lengths)
        fp.radii = tuple(float(kr * x) for x in fp.radii)
    return p, s


def closed_posture(fingers, rng: np.random.Generator, base: dict | None = None,
                   little: str = "follow") -> dict[str, float]:
    """A held posture with ``fingers`` closed (deg), starting from ``base`` (default all 0).

    little : "follow" (the little finger takes LITTLE_FOLLOW of the ring finger's
        flexion), "close" (it closes like the others) or "open".
    """
    j = dict(base or zero_joints())
    for f in fingers:
        if f == "thumb":
            j["thumb_tm_fe"] = rng.uniform(50, 60)
            j["thumb_mcp_fe"] = rng.uniform(40, 50)
            j["thumb_ip_fe"] = rng.uniform(35, 45)
            j["thumb_mcp_aa"] = rng.uniform(-5, 5)
            continue
        j[f"{f}_mcp_fe"] = rng.uniform(60, 85)
        j[f"{f}_pip_fe"] = rng.uniform(80, 105)
        j[f"{f}_dip_fe"] = 2.0 / 3.0 * j[f"{f}_pip_fe"]
        # closing fingers converge a little toward the middle finger
        conv = rng.uniform(0, 5)
        j[f"{f}_mcp_aa"] = {"index": -conv, "middle": 0.0, "ring": conv, "little": 1.6 * conv}[f]
    if "little" not in fingers and little == "follow":
        for k in ("mcp_fe", "pip_fe", "dip_fe"):
            j[f"little_{k}"] = LITTLE_FOLLOW * j[f"ring_{k}"]
    j = constrain(j)  # eq. 6 limits, eq. 7 DIP coupling (little finger included)
    if limit_violations(j):
        raise AssertionError(f"posture outside the limits: {limit_violations(j)}")
    return j


def _pose_of(base: HandPose, drift: np.ndarray) -> HandPose:
    """The base pose moved by a drift (dx, dy, dz mm; roll, pitch, yaw deg about the wrist point)."""
    dR = Rotation.from_euler("zxy", drift[3:], degrees=True).as_matrix()
    return HandPose(dR @ base.R, base.t + drift[:3])


def _framing(seed: int, params: HandParams, scale: float) -> dict:
    """Distance, baseline, roll and offset of the seed's initial pose (the hand between the two cameras)."""
    rng = _rng(seed, "rig")
    distance = float(rng.uniform(*DEPTH_RANGE))
    baseline = float(rng.uniform(50, 150))
    roll = float(rng.uniform(-8, 8))
    hand_len = params.palm_length + sum(params.fingers["middle"].lengths)
    # the wrist below the image centre so the hand's middle is near the optical axis
    ox = baseline / 2 + float(rng.uniform(-10, 10))
    oy = 0.45 * hand_len + float(rng.uniform(-10, 10))
    return dict(distance_mm=distance, baseline_mm=baseline, roll_deg=roll, offset_mm=[ox, oy], scale=scale)


def _keep_depth(distance: float, dz: float) -> float:
    """A depth drift (mm) that keeps the wrist within the 350-650 mm range."""
    return float(np.clip(dz, DEPTH_RANGE[0] - distance, DEPTH_RANGE[1] - distance))


def _counts(default: tuple[int, ...], frames: int | None) -> tuple[int, ...]:
    """Segment lengths (hold0, move..., hold1), rescaled to ``frames`` in total, hold0 >= 10."""
    if frames is None:
        return default
    frames = int(frames)
    nseg = len(default)
    if frames < MIN_HOLD + nseg - 1:
        raise HandmimicError(f"--frames must be at least {MIN_HOLD + nseg - 1} for this movement, got {frames}")
    hold0 = max(MIN_HOLD, min(default[0], frames // 4))
    rest = np.asarray(default[1:], float)
    rem = frames - hold0
    raw = rest / rest.sum() * rem
    out = np.maximum(1, np.floor(raw)).astype(int)
    while out.sum() > rem:
        out[np.argmax(out)] -= 1
    while out.sum() < rem:
        out[np.argmax(raw - out)] += 1
    return (hold0, *map(int, out))


def make_trajectory(name: str, seed: int = 0, fps: float = 30.0, frames: int | None = None,
                    side: str = "right", hand: HandParams | None = None, drift: bool = True,
                    vary_hand: bool = True) -> Trajectory:
    """One of the 17 movements (or ``CAL``/``TOUR``) with the variation of ``seed``.

    Parameters
    ----------
    name : movement name (case-insensitive), see MOVEMENTS and EXTRA_MOVEMENTS.
    seed : int
    fps : frame rate, Hz.
    frames : total frame count (default: from the sampled speed and holds).
    side : "right" | "left" hand.
    hand : base hand parameters (default adult), scaled by the seed when ``vary_hand``.
    drift : small wrist translation and roll/tilt during the movement.
    """
    n = check_movement(name)
    if n == "TOUR":
        return make_tour(DEFAULT_TOUR, seed, fps=fps, frames=frames, side=side, hand=hand, vary_hand=vary_hand)
    if fps <= 0:
        raise HandmimicError(f"fps must be positive, got {fps}")
    params, scale = varied_hand(seed, side, hand) if vary_hand else (hand or HandParams(side=side), 1.0)
    fr = _framing(seed, params, scale)
    rng = _rng(seed, "movement", n)
    speed = float(rng.uniform(0.75, 1.35))
    hold0 = int(rng.integers(MIN_HOLD + 3, MIN_HOLD + 10))
    hold1 = int(rng.integers(MIN_HOLD + 2, MIN_HOLD + 8))
    dvec = np.array([*rng.uniform(-10, 10, 2), rng.uniform(-20, 20), *rng.uniform(-6, 6, 3)]) if drift else np.zeros(6)
    dvec[2] = _keep_depth(fr["distance_mm"], dvec[2])
    tl = _Timeline(zero_joints())
    if n == "CAL":
        seg = max(4, int(round(0.6 * fps / speed)))
        pause = max(1, int(round(0.2 * fps)))
        counts = _counts((hold0,) + (seg, seg, pause) * len(FINGERS) + (hold1,), frames)
        tl.hold(counts[0] - 1)
        k = 1
        for f in FINGERS:
            target = closed_posture((f,), rng, little="open")
            tl.move(target, counts[k])
            tl.move(zero_joints(), counts[k + 1])
            tl.hold(counts[k + 2])
            k += 3
        tl.hold(counts[-1])
        hold0, dvec = counts[0], np.zeros(6)
    elif n == "OUT":
        # the open hand slides out of both views (+x), stays out, comes back to the
        # initial pose, holds it (re-initialisation), then closes I and M
        seg = max(4, int(round(0.8 * fps / speed)))
        away = max(3, int(round(0.5 * fps)))
        close = max(4, int(round(1.0 * fps / speed)))
        counts = _counts((hold0, seg, away, seg, MIN_HOLD + 5, close, hold1), frames)
        out = np.zeros(6)
        out[0] = 0.6 * fr["distance_mm"] + fr["baseline_mm"] + 120.0
        tl.hold(counts[0] - 1)
        tl.move(zero_joints(), counts[1], drift=out)
        tl.hold(counts[2])
        tl.move(zero_joints(), counts[3], drift=np.zeros(6))
        tl.hold(counts[4])
        target = closed_posture(("index", "middle"), rng)
        tl.move(target, counts[5], groups={"little": "ring"}, drift=dvec)
        tl.hold(counts[6])
        hold0 = counts[0]
    else:
        fingers = movement_fingers(n)
        target = closed_posture(fingers, rng, little="close" if n == "CH" else "follow")
        n_move = int(round(rng.uniform(0.8, 1.3) * fps / speed))
        hold0, n_move, hold1 = _counts((hold0, max(n_move, 2), hold1), frames)
        timing = {}
        for f in FINGERS:
            t0 = float(rng.uniform(0.0, 0.15))
            timing[f] = (t0, float(min(1.0, t0 + rng.uniform(0.75, 0.95))))
        groups = {} if n == "CH" else {"little": "ring"}
        tl.hold(hold0 - 1)
        tl.move(target, n_move, timing, groups, drift=dvec)
        tl.hold(hold1)
    base = HandPose.facing_camera(fr["distance_mm"], fr["roll_deg"], fr["offset_mm"])
    poses = [_pose_of(base, d) for d in tl.drift]
    joints = [{j: float(v[j]) for j in ALL_JOINTS} for v in tl.joints]
    info = dict(fr, speed=speed, drift=dvec.tolist(), movement_fingers=list(movement_fingers(n)),
                little_follow=0.0 if n in ("CH", "CAL") else LITTLE_FOLLOW)
    return Trajectory(n, int(seed), float(fps), params, joints, poses, fr["baseline_mm"],
                      fr["distance_mm"], hold0, info)


def make_tour(names, seed: int = 0, fps: float = 30.0, frames: int | None = None, side: str = "right",
              hand: HandParams | None = None, vary_hand: bool = True) -> Trajectory:
    """Several movements in a row for the demo: open, close ``names[0]``, hold, reopen, ... (one hand, one rig).

    Starts with the initial pose held >= 10 frames; the wrist drifts a little
    with each movement and comes back when the hand reopens.
    """
    names = [check_movement(x) for x in names]
    bad = [x for x in names if x in EXTRA_MOVEMENTS]
    if bad or not names:
        raise HandmimicError("a tour takes one or more of the 17 standard movements")
    params, scale = varied_hand(seed, side, hand) if vary_hand else (hand or HandParams(side=side), 1.0)
    fr = _framing(seed, params, scale)
    rng = _rng(seed, "tour", *names)
    speed = float(rng.uniform(0.8, 1.25))
    seg = max(3, int(round(0.9 * fps / speed)))
    hold = max(2, int(round(0.5 * fps)))
    counts = _counts((MIN_HOLD + 5,) + (seg, hold, seg, hold) * len(names), frames)
    tl = _Timeline(zero_joints())
    tl.hold(counts[0] - 1)
    k = 1
    for x in names:
        target = closed_posture(movement_fingers(x), rng, little="close" if x == "CH" else "follow")
        d = np.array([*rng.uniform(-8, 8, 2), rng.uniform(-15, 15), *rng.uniform(-5, 5, 3)])
        d[2] = _keep_depth(fr["distance_mm"], d[2])
        groups = {} if x == "CH" else {"little": "ring"}
        tl.move(target, counts[k], None, groups, drift=d)
        tl.hold(counts[k + 1])
        tl.move(zero_joints(), counts[k + 2], None, groups, drift=np.zeros(6))
        tl.hold(counts[k + 3])
        k += 4
    base = HandPose.facing_camera(fr["distance_mm"], fr["roll_deg"], fr["offset_mm"])
    poses = [_pose_of(base, d) for d in tl.drift]
    joints = [{j: float(v[j]) for j in ALL_JOINTS} for v in tl.joints]
    info = dict(fr, speed=speed, tour=names)
    return Trajectory("TOUR", int(seed), float(fps), params, joints, poses, fr["baseline_mm"],
                      fr["distance_mm"], counts[0], info)


def trajectory_points(traj: Trajectory) -> list[dict[str, np.ndarray]]:
    """Per frame, the five points of DESIGN.md and the little tip, left camera frame, mm."""
    m = HandModel(traj.params)
    return [m.points(j, p) for j, p in zip(traj.joints, traj.poses)]
