"""The embedded demo: the whole system with no camera.

1. renders a stereo sequence touring several of the paper's movements, with
   ground truth (``OUT/sequence``); the tour ends in ``CH`` and, instead of
   reopening, holds the closed hand (:func:`grasp_tour`);
2. starts the simulator server of the robot hand on loopback (an ephemeral
   port), in its scene of paper fig. 7: the hand on a mount, a table and a
   glass of water standing at the palm (:mod:`handmimic.sim.scene`);
3. runs `track` over the sequence against that server, paced at the
   sequence's frame rate like a live camera, so the simulated hand moves in
   real time; the hand stands :data:`APPROACH_M` back from the glass during
   the tour and the mount (the arm) brings the open hand to it just before
   the final closing (:class:`GraspPlan`); while the tracked closed hand
   holds, the mount lifts the hand by :data:`LIFT_M` (:class:`GlassLift`), as
   in fig. 7;
4. writes track.jsonl, the annotated video (both views beside the simulated
   robot hand), the joint plots and report.html into ``OUT``, with the glass's
   largest tilt during the tour and how far it came up with the hand, as
   measured in the simulator during that run.
"""

from __future__ import annotations

import dataclasses
import threading
import time
from pathlib import Path

from handmimic.runner import TrackOutputs, track

TOUR = ("OH", "I", "TI", "IMR", "TIMR", "CH")
QUICK_TOUR = ("I", "CH")

LIFT_M = 0.10  # how far the mount lifts the hand, m (world +z)
SETTLE_S = 0.4  # closed hand held before the lift, s (the fingers settle on the glass)
LIFT_S = 1.0  # duration of the lift, s
HOLD_S = 1.5  # glass held up in the air until the end of the sequence, s
HELD_FRACTION = 0.8  # the glass counts as held if it came up >= this share of the lift, in contact
# How far the hand stands back from the glass (world -x, away from its palm's
# face) while it tours the single-finger and partial movements; the mount
# brings the open hand to the glass in APPROACH_S between the tour's last
# reopening and the final closing (as an arm reaches for a glass before it
# grasps). Measured (session 8, the demo's tracked stream of d767f0a replayed
# through the simulator): standing at the glass, the tracked I/TI/IMR/TIMR
# knock it 42 mm off the palm (one-frame glitches such as index MCP 19 -> 72
# -> 90 deg, a tracked index held flexed while the others reopen; the truth
# stream moves it 4 mm), so the closed hand later grasps air (rose 0 mm); with
# the glass where it stood the same tracked fist lifts it 84 mm. Standing back
# 50 mm the tracked tour still pushes it 25 mm; 70 mm and 90 mm: 0 mm, and the
# tracked fist lifts it 85 mm (truth 97 mm). 90 mm keeps a margin.
APPROACH_M = 0.09
APPROACH_S = 0.4  # s; the tour's open pause before CH is 0.8 s
# The arm reaches only once the robot hand is open: every flexion joint
# (all but the *_abd ones), as measured in the simulator, below this, deg. A
# tracked finger can stay folded after the human's reopened (the quick tour's
# index reopens 3 frames late, the reach then knocked the glass 39 mm away).
# It reaches as soon as the hand is open between the tour's open pause and
# APPROACH_S before the closing; a hand still closed by then never reaches.
OPEN_DEG = 15.0
# Where the glass stands for the demo's grasp (world x, y on the table, m):
# 1 mm off the palm's face, its centre 21 mm from the fingers' roots (y = 0)
# instead of the scene's default 41 mm (the palm's centre), i.e. across the
# palm next to the MCP line, where a power grasp holds a cylinder and the
# curling fingers pull it onto the palm. Measured (session 8, the demo's
# tracked stream of d767f0a replayed after the approach, with 1/30 s a frame
# and with the live run's slower frame times under load): at the palm's centre
# the tracked closing (its finger MCPs lag the truth's by ~8 frames, 20-26 deg
# against 35-71, while the thumb closes on time) lets the thumb push the glass
# 4-17 mm off the palm: lifted 82 mm (tilt 18 deg) at 1/30 s, not at all
# under load. Centre 15, 20, 25, 30 mm nearer the fingers' roots: held in
# both timings, lifted 93-97 mm, palm and all four fingers in contact (10 mm:
# 86-92 mm without the palm under load); the truth stream lifts it 97-99 mm
# at every one of these places.
# Other tracked fists (tour OH, CH; rendered, tracked, replayed at 1/30 s):
# seed 7 lifted 101 mm (at the palm's centre with no reach: 91), seed 9 91 mm
# (0), seed 8 lifted 98 mm, then dropped when the tracked still fist opened
# its ring and thumb 2 s into the hold (ring MCP 66 -> 31 deg on a still
# hand; the tracker's, not the grasp's).
GRASP_GLASS_POS = (-0.007, 0.021)


@dataclasses.dataclass
class GraspPlan:
    """When the demo lifts: frame indices of the demo's tour (30 fps)."""

    closed_frame: int  # last frame of the tour's own CH hold
    lift_frame: int  # the mount starts rising as this frame is handed to the pipeline
    frames: int  # frames in the tour
    lift_m: float = LIFT_M
    lift_s: float = LIFT_S
    approach_frame: int | None = None  # the mount brings the hand to the glass as this frame is handed on
    approach_m: float = 0.0  # m, the hand's stand-off from the glass until then (world -x)
    approach_s: float = APPROACH_S
    approach_by: int | None = None  # the last frame the reach may start at (it ends before the closing)

    def move(self, server) -> None:
        """The arm's motion: lift the mount straight up (world +z), smoothly."""
        server.move_base([0.0, 0.0, self.lift_m], self.lift_s)

    def approach(self, server) -> None:
        """The arm's reach: the mount moves the hand ``approach_m`` toward the glass (world +x)."""
        server.move_base([self.approach_m, 0.0, 0.0], self.approach_s)

    def scene(self):
        """The simulator scene of this plan: the hand standing ``approach_m`` back from its grasp placement."""
        from handmimic.sim.scene import HAND_POS, SceneConfig

        return SceneConfig(hand_pos=tuple(float(v) for v in HAND_POS - [self.approach_m, 0.0, 0.0]),
                           glass_pos=GRASP_GLASS_POS)


def grasp_tour(names=TOUR, seed: int = 7, fps: float = 30.0):
    """The demo's tour: :func:`~handmimic.synth.movements.make_tour`, and when
    it ends in ``CH`` the closed posture held (no final reopening) for
    ``SETTLE_S + LIFT_S + HOLD_S`` more seconds, so the hand can lift the glass.

    Returns ``(trajectory, plan)``; ``plan`` is None when the tour does not end in CH.
    """
    from handmimic.synth.movements import make_tour

    tr = make_tour(names, seed, fps=fps)
    if names[-1] != "CH":
        return tr, None
    flex = [sum(abs(v) for v in j.values()) for j in tr.joints]
    top = max(flex)
    # the last held closed posture: repeated frames (a hold) of a mostly closed hand
    k_end = max(k for k in range(1, len(tr)) if tr.joints[k] == tr.joints[k - 1] and flex[k] > 0.5 * top)
    extra = int(round((SETTLE_S + LIFT_S + HOLD_S) * fps))
    joints = tr.joints[:k_end + 1] + [dict(tr.joints[k_end]) for _ in range(extra)]
    poses = tr.poses[:k_end + 1] + [tr.poses[k_end]] * extra
    tr = dataclasses.replace(tr, joints=joints, poses=poses, info=dict(tr.info, lift_after_frame=k_end))
    # the open pause before the final closing (the truth's flexion under 5 % of
    # the closed hand's): the arm reaches for the glass at its start
    k_close = max(k for k in range(k_end) if flex[k] < 0.05 * top)
    k_open = k_close
    while k_open > 0 and flex[k_open - 1] < 0.05 * top:
        k_open -= 1
    plan = GraspPlan(closed_frame=k_end, lift_frame=k_end + 1 + int(round(SETTLE_S * fps)), frames=len(joints),
                     approach_frame=k_open + 1, approach_m=APPROACH_M,
                     approach_s=min(APPROACH_S, max(1, k_close - k_open - 1) / fps))
    plan.approach_by = max(plan.approach_frame, k_close - int(round(plan.approach_s * fps)))
    return tr, plan


class GlassLift:
    """Watches the glass in the simulator during the demo and lifts the mount on cue.

    :meth:`on_frame` (called as each frame goes to the pipeline) samples the
    glass's tilt and height; at ``plan.lift_frame`` it starts the lift in a
    thread (:meth:`SimServer.move_base`, smooth over ``plan.lift_s``).
    :meth:`summary` gives the measured numbers for summary.json. ``background``
    False lifts at once in the caller (a ``realtime=False`` server, in tests).
    """

    def __init__(self, server, plan: GraspPlan | None, background: bool = True):
        self.server, self.plan, self.background = server, plan, background
        self.lifted = False
        self.approached = False
        self.reach_frame: int | None = None  # the frame the arm reached at
        self.max_tilt = 0.0  # deg, before the lift
        self.z_before: float | None = None  # m, the glass's centre as the lift starts
        self._thread: threading.Thread | None = None

    def _glass(self):
        sim = self.server.sim
        with self.server.lock:
            return sim.glass_pos(), sim.glass_tilt_deg(), sim.bodies_touching("glass"), sim.glass_bottom_height()

    def _hand_open(self) -> bool:
        with self.server.lock:
            q = self.server.sim.joint_positions_deg()
        return max(abs(v) for n, v in q.items() if not n.endswith("_abd")) < OPEN_DEG

    def on_frame(self, k: int) -> None:
        pos, tilt, _, _ = self._glass()
        if pos is None:
            return
        p = self.plan
        if p is None or k <= p.lift_frame:
            self.max_tilt = max(self.max_tilt, tilt)
            self.z_before = float(pos[2])
        if (p is not None and p.approach_m and not self.approached
                and p.approach_frame <= k <= (p.approach_by if p.approach_by is not None else p.approach_frame)
                and self._hand_open()):
            self.approached, self.reach_frame = True, k
            if not self.background:
                p.approach(self.server)
            else:
                self._thread = threading.Thread(target=p.approach, args=(self.server,), name="demo-approach",
                                                daemon=True)
                self._thread.start()
        if p is not None and k == p.lift_frame and not self.lifted:
            self.lifted = True
            if self._thread is not None:
                self._thread.join()  # the reach is done (it takes APPROACH_S, long before the lift)
            if not self.background:
                p.move(self.server)
                return
            self._thread = threading.Thread(target=p.move, args=(self.server,), name="demo-lift", daemon=True)
            self._thread.start()

    def summary(self) -> dict:
        """Numbers measured in this run: the glass's tilt, and its rise with the lift."""
        pos, tilt, touching, bottom = self._glass()
        if pos is None:
            return {}
        out = {"glass_max_tilt_deg": round(self.max_tilt, 1)}
        if self.plan is not None and self.plan.approach_m:
            out["arm_reached_at_frame"] = self.reach_frame  # None: the hand was not open in time
        if not self.lifted:
            out["grasp"] = (f"glass max tilt {self.max_tilt:.1f} deg during the tour"
                            + ("; no lift (the tour did not reach it)" if self.plan else ""))
            return out
        if self._thread is not None:
            self._thread.join()
            pos, tilt, touching, bottom = self._glass()
        rise = float(pos[2]) - (self.z_before or 0.0)
        held = rise >= HELD_FRACTION * self.plan.lift_m and bool(touching)
        out.update({
            "mount_lift_mm": round(self.plan.lift_m * 1000),
            "glass_lift_mm": round(rise * 1000, 1),  # its centre's rise during the lift
            "glass_above_table_mm": round(bottom * 1000, 1),  # its lowest point, after the lift and the hold
            "glass_tilt_held_deg": round(tilt, 1),
            "glass_held": held,
            "grasp": (f"glass max tilt {self.max_tilt:.1f} deg during the tour; "
                      + (f"lifted {rise * 1000:.0f} mm with the hand (mount raised {self.plan.lift_m * 1000:.0f} mm), "
                         f"held {bottom * 1000:.0f} mm above the table, tilt {tilt:.0f} deg" if held else
                         f"not held: it rose {rise * 1000:.0f} mm of the mount's {self.plan.lift_m * 1000:.0f} mm")
                      + ("; the arm did not reach the glass (the robot hand was not open before the closing)"
                         if self.plan.approach_m and self.reach_frame is None else "")),
        })
        return out


def paced(frames, fps: float):
    """Yield ``frames`` no faster than ``fps`` per second (a live camera's pace)."""
    t0 = time.perf_counter()
    for k, fr in enumerate(frames):
        delay = t0 + k / fps - time.perf_counter()
        if delay > 0:
            time.sleep(delay)
        yield fr


def run_demo(out: str | Path = "demo-out", seed: int = 7, quick: bool = False,
             progress: bool = True) -> TrackOutputs:
    """Run the demo into ``out``; returns the outputs of the track run."""
    from handmimic.sim.server import SimServer
    from handmimic.synth.sequence import generate_sequence

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    traj, plan = grasp_tour(QUICK_TOUR if quick else TOUR, seed)
    seq_dir = generate_sequence(traj, seed, out / "sequence", progress=progress)
    server = SimServer(headless=True, scene=plan.scene() if plan is not None else None)
    port = server.start()
    lift = GlassLift(server, plan)
    try:
        res = track(out, seq=str(seq_dir), robot=f"tcp://127.0.0.1:{port}",
                    robot_view=lambda: server.render(480, 360), progress=progress,
                    title="handmimic demo: a rendered tour of the paper's movements, then the grasp of fig. 7",
                    pace=30.0, on_frame=lift.on_frame, extra_summary=lift.summary, last_still=True)
    finally:
        server.stop()
    return res
