"""The embedded demo: the whole system with no camera.

1. renders a stereo sequence touring several of the paper's movements, with
   ground truth (``OUT/sequence``); the tour ends in ``CH`` and, instead of
   reopening, holds the closed hand (:func:`grasp_tour`);
2. starts the simulator server of the robot hand on loopback (an ephemeral
   port), in its scene of paper fig. 7: the hand on a mount, a table and a
   glass of water standing at the palm (:mod:`handmimic.sim.scene`);
3. runs `track` over the sequence against that server, paced at the
   sequence's frame rate like a live camera, so the simulated hand moves in
   real time; while the tracked closed hand holds, the mount (the arm) lifts
   the hand by :data:`LIFT_M` (:class:`GlassLift`), as in fig. 7;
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


@dataclasses.dataclass
class GraspPlan:
    """When the demo lifts: frame indices of the demo's tour (30 fps)."""

    closed_frame: int  # last frame of the tour's own CH hold
    lift_frame: int  # the mount starts rising as this frame is handed to the pipeline
    frames: int  # frames in the tour
    lift_m: float = LIFT_M
    lift_s: float = LIFT_S

    def move(self, server) -> None:
        """The arm's motion: lift the mount straight up (world +z), smoothly."""
        server.move_base([0.0, 0.0, self.lift_m], self.lift_s)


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
    plan = GraspPlan(closed_frame=k_end, lift_frame=k_end + 1 + int(round(SETTLE_S * fps)), frames=len(joints))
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
        self.max_tilt = 0.0  # deg, before the lift
        self.z_before: float | None = None  # m, the glass's centre as the lift starts
        self._thread: threading.Thread | None = None

    def _glass(self):
        sim = self.server.sim
        with self.server.lock:
            return sim.glass_pos(), sim.glass_tilt_deg(), sim.bodies_touching("glass"), sim.glass_bottom_height()

    def on_frame(self, k: int) -> None:
        pos, tilt, _, _ = self._glass()
        if pos is None:
            return
        p = self.plan
        if p is None or k <= p.lift_frame:
            self.max_tilt = max(self.max_tilt, tilt)
            self.z_before = float(pos[2])
        if p is not None and k == p.lift_frame and not self.lifted:
            self.lifted = True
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
                         f"not held: it rose {rise * 1000:.0f} mm of the mount's {self.plan.lift_m * 1000:.0f} mm")),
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
    server = SimServer(headless=True)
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
