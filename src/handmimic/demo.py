"""The embedded demo: the whole system with no camera.

1. renders a stereo sequence touring several of the paper's movements, with
   ground truth (``OUT/sequence``);
2. starts the simulator server of the robot hand on loopback (an ephemeral
   port);
3. runs `track` over the sequence against that server, paced at the
   sequence's frame rate like a live camera, so the simulated hand moves in
   real time;
4. writes track.jsonl, the annotated video (both views beside the simulated
   robot hand), the joint plots and report.html into ``OUT``.
"""

from __future__ import annotations

import time
from pathlib import Path

from handmimic.runner import TrackOutputs, track

TOUR = ("OH", "I", "TI", "IMR", "TIMR", "CH")
QUICK_TOUR = ("I", "CH")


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
    from handmimic.synth.movements import make_tour
    from handmimic.synth.sequence import generate_sequence

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    seq_dir = generate_sequence(make_tour(QUICK_TOUR if quick else TOUR, seed), seed,
                                out / "sequence", progress=progress)
    server = SimServer(headless=True)
    port = server.start()
    try:
        res = track(out, seq=str(seq_dir), robot=f"tcp://127.0.0.1:{port}",
                    robot_view=lambda: server.render(480, 360), progress=progress,
                    title="handmimic demo: a rendered tour of the paper's movements", pace=30.0)
    finally:
        server.stop()
    return res
