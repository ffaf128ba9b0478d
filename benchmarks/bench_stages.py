"""Where a frame's time goes (issues 3 and 6): inclusive thread CPU per pipeline stage and search,
and the share spent inside OpenCV / numba calls against Python around them.

cProfile inflates Python-heavy code several times (36 ms a frame profiled against ~23 unprofiled on
TIMR / CH seed 40) and hides what the searches cost as a whole; here chosen functions are wrapped
with ``time.thread_time`` accumulators (inclusive; a function re-entered inside itself is counted
once), the rest runs as it does. ``cv2.*`` groups every call of that OpenCV function wherever it is
made. Rows overlap (inclusive times): ``process`` is the whole frame.

    .venv/bin/python benchmarks/bench_stages.py [SEQDIR ...] [--movement TIMR --seed 0]
        [--config my.yaml] [--json] [--cpu N] [--floor]

``--floor``: also every OpenCV function and numba kernel inside ``Pipeline.process``, exclusive
(``native ...`` rows, ``native (all)``, ``python+numpy (rest)``; the wrappers add ~0.3 us a call).

Without SEQDIR the sequence is rendered (640 x 480) into out/bench_stages. The first 40 frames
of the first sequence run once untimed (numba compiles, caches).
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import sys
import time
from pathlib import Path

import cv2

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

# (module path, owner attribute or "", function name, label)
TARGETS = [
    ("handmimic.pipeline", "Pipeline", "process", "process"),
    ("handmimic.vision.tracker", "FingertipTracker", "update", "tracker.update"),
    ("handmimic.vision.tracker", "FingertipTracker", "_fold_search", "tracker._fold_search"),
    ("handmimic.vision.tracker", "FingertipTracker", "_dark_tips", "tracker._dark_tips"),
    ("handmimic.vision.tracker", "FingertipTracker", "_unfold_candidate", "tracker._unfold_candidate"),
    ("handmimic.vision.tracker", "FingertipTracker", "_was_there", "tracker._was_there"),
    ("handmimic.vision.tracker", "FingertipTracker", "_coast_rescan", "tracker._coast_rescan"),
    ("handmimic.vision.tracker", "FingertipTracker", "_match_palm", "tracker._match_palm"),
    ("handmimic.vision.tracker", "FingertipTracker", "_measure_palm", "tracker._measure_palm"),
    ("handmimic.vision.tracker", "FingertipTracker", "_still_image", "tracker._still_image"),
    ("handmimic.vision.tracker", "", "find_open_hand", "handinit.find_open_hand"),
    ("handmimic.vision.extract", "Extractor", "extract_crop", "extract.extract_crop"),
    ("handmimic.vision.extract", "Extractor", "rim_tips", "extract.rim_tips"),
    ("handmimic.vision.extract", "Extractor", "refine", "extract.refine"),
    ("handmimic.vision.fastmatch", "", "match_stack", "fastmatch.match_stack"),
    ("handmimic.vision.thumb", "", "follow", "thumb.follow"),
    ("handmimic.vision.thumb", "", "cap_tips", "thumb.cap_tips"),
    ("handmimic.vision.thumb", "", "stereo_pick", "thumb.stereo_pick"),
    ("handmimic.vision.still_skip", "", "window_tips", "still_skip.window_tips"),
    ("handmimic.vision.thumb_refind", "", "trigger_caps", "thumb_refind.trigger_caps"),
    ("handmimic.vision.thumb_refind", "", "_cannot_fire", "thumb_refind._cannot_fire"),
    ("handmimic.vision.thumb_refind_stereo", "", "apply", "thumb_refind_stereo.apply"),
    ("handmimic.vision.thumb_unreach", "", "apply", "thumb_unreach.apply"),
    ("handmimic.vision.fold_column", "", "check", "fold_column.check"),
    ("handmimic.vision.fold_cross", "", "hold", "fold_cross.hold"),
    ("handmimic.vision.fold_id", "", "check", "fold_id.check"),
    ("handmimic.vision.stereo", "StereoMatcher", "match", "stereo.match"),
    ("handmimic.pipeline", "Pipeline", "_solve_stereo", "pipeline._solve_stereo"),
    ("handmimic.pipeline", "Pipeline", "_flatten", "pipeline._flatten"),  # (grey_wall_flat: a wall frame's mask)
    ("handmimic.hand.fist_forearm", "", "apply", "fist_forearm.apply"),
    ("handmimic.hand.thumb_hidden", "", "apply", "thumb_hidden.apply"),
]
CV2 = ("matchTemplate", "GaussianBlur", "resize", "remap", "morphologyEx", "distanceTransform",
       "threshold", "integral2", "minMaxLoc", "erode", "dilate", "connectedComponentsWithStats")


class Clock:
    """Inclusive thread-CPU accumulators for wrapped callables."""

    def __init__(self):
        self.s: dict[str, float] = {}
        self.n: dict[str, int] = {}
        self._in: dict[str, bool] = {}
        self._undo: list = []

    def wrap(self, owner, attr: str, label: str) -> None:
        f = getattr(owner, attr)
        s, n, inside = self.s, self.n, self._in

        @functools.wraps(f)
        def timed(*a, **k):
            if inside.get(label):
                return f(*a, **k)
            inside[label] = True
            t = time.thread_time()
            try:
                return f(*a, **k)
            finally:
                s[label] = s.get(label, 0.0) + time.thread_time() - t
                n[label] = n.get(label, 0) + 1
                inside[label] = False

        setattr(owner, attr, timed)
        self._undo.append((owner, attr, f))

    def reset(self) -> None:
        self.s.clear()
        self.n.clear()

    def restore(self) -> None:
        for owner, attr, f in reversed(self._undo):
            setattr(owner, attr, f)
        self._undo.clear()


def install(clock: Clock, targets=TARGETS, cv2_names=CV2) -> None:
    import importlib
    for mod, owner, name, label in targets:
        m = importlib.import_module(mod)
        o = getattr(m, owner) if owner else m
        if hasattr(o, name):
            clock.wrap(o, name, label)
    for name in cv2_names:
        if hasattr(cv2, name):
            clock.wrap(cv2, name, "cv2." + name)


def install_floor(clock: Clock) -> None:
    """(``--floor``, session 17) Every OpenCV function and every compiled (numba) kernel of handmimic
    timed, exclusive, while ``Pipeline.process`` runs: rows ``native cv2.*`` / ``native numba.*`` and
    ``native (all)``, and ``python+numpy (rest)`` = process less native. The floor the current searches
    put under a frame whatever their Python costs. Install after the warm-up (a kernel compiled later
    would find its callee replaced by a Python wrapper)."""
    import importlib
    import pkgutil

    import handmimic
    from handmimic.pipeline import Pipeline

    state = {"on": False, "inside": False}
    s, n = clock.s, clock.n
    proc = Pipeline.process

    @functools.wraps(proc)
    def process(*a, **k):
        state["on"] = True
        try:
            return proc(*a, **k)
        finally:
            state["on"] = False

    Pipeline.process = process
    clock._undo.append((Pipeline, "process", proc))

    def wrap(owner, attr, f, label):
        @functools.wraps(f)
        def timed(*a, **k):
            if not state["on"] or state["inside"]:
                return f(*a, **k)
            state["inside"] = True
            t = time.thread_time()
            try:
                return f(*a, **k)
            finally:
                s[label] = s.get(label, 0.0) + time.thread_time() - t
                n[label] = n.get(label, 0) + 1
                state["inside"] = False

        setattr(owner, attr, timed)
        clock._undo.append((owner, attr, f))

    for name in dir(cv2):
        f = getattr(cv2, name)
        if name[:1].islower() and type(f).__name__ == "builtin_function_or_method":
            wrap(cv2, name, f, "native cv2." + name)
    try:
        from numba.core.registry import CPUDispatcher
    except Exception:  # pragma: no cover - without numba
        return
    for m in pkgutil.walk_packages(handmimic.__path__, "handmimic."):
        try:
            mod = importlib.import_module(m.name)
        except Exception:
            continue
        for name, f in list(vars(mod).items()):
            if isinstance(f, CPUDispatcher):
                wrap(mod, name, f, "native numba." + m.name.rsplit(".", 1)[-1] + "." + name)


def table(clock: Clock, frames: int) -> list[dict]:
    tot = clock.s.get("process", 0.0) or 1.0
    rows = [{"name": k, "ms_per_frame": 1e3 * v / frames, "percent": 100.0 * v / tot,
             "calls_per_frame": clock.n[k] / frames} for k, v in clock.s.items()]
    cv = sum(v for k, v in clock.s.items() if k.startswith("cv2."))
    rows.append({"name": "cv2.* (all listed)", "ms_per_frame": 1e3 * cv / frames, "percent": 100.0 * cv / tot,
                 "calls_per_frame": sum(c for k, c in clock.n.items() if k.startswith("cv2.")) / frames})
    nat = sum(v for k, v in clock.s.items() if k.startswith("native "))
    if nat:
        rows.append({"name": "native (all)", "ms_per_frame": 1e3 * nat / frames, "percent": 100.0 * nat / tot,
                     "calls_per_frame": sum(c for k, c in clock.n.items() if k.startswith("native ")) / frames})
        rows.append({"name": "python+numpy (rest)", "ms_per_frame": 1e3 * (tot - nat) / frames,
                     "percent": 100.0 * (tot - nat) / tot, "calls_per_frame": 0.0})
    return sorted(rows, key=lambda r: -r["ms_per_frame"])


def run(seq_dirs, config=None, floor: bool = False) -> tuple[list[dict], int]:
    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline, PipelineConfig
    from handmimic.robot.description import RobotDescription
    from handmimic.robot.mapping import RobotMapper
    from handmimic.vision.tracker import FingertipTracker

    FingertipTracker()  # numba's load

    def pipe(rig):
        return Pipeline(rig, PipelineConfig.from_dict(config) if config else None,
                        mapper=RobotMapper(RobotDescription.load("disthand")))

    first = Sequence.open(seq_dirs[0])
    p = pipe(first.rig)
    for f in list(first.frames())[:40]:
        p.process(f)
    clock = Clock()
    if floor:
        install_floor(clock)
    install(clock)
    try:
        n = 0
        for d in seq_dirs:
            seq = Sequence.open(d)
            frames = list(seq.frames())
            p = pipe(seq.rig)
            for f in frames:
                p.process(f)
            n += len(frames)
        return table(clock, n), n
    finally:
        clock.restore()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("seq_dirs", nargs="*")
    ap.add_argument("--movement", default="TIMR")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--config")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--cpu", type=int)
    ap.add_argument("--floor", action="store_true",
                    help="also time every cv2 call and numba kernel inside process (the native floor)")
    a = ap.parse_args(argv)
    cv2.setNumThreads(1)
    if a.cpu is not None:
        os.sched_setaffinity(0, {a.cpu})
    dirs = a.seq_dirs
    if not dirs:
        from handmimic.synth.sequence import generate_sequence
        d = ROOT / "out" / "bench_stages" / f"{a.movement}_s{a.seed}"
        if not (d / "truth.jsonl").is_file():
            generate_sequence(a.movement, a.seed, d, size=(640, 480), progress=False)
        dirs = [str(d)]
    config = None
    if a.config:
        import yaml
        config = yaml.safe_load(open(a.config))
    rows, n = run(dirs, config, floor=a.floor)
    if a.json:
        print(json.dumps({"frames": n, "sequences": dirs, "rows": rows}))
    else:
        print(f"{n} frames of {', '.join(dirs)}; inclusive thread CPU")
        for r in rows:
            print(f"{r['name']:34s} {r['ms_per_frame']:8.2f} ms/frame {r['percent']:6.1f} % {r['calls_per_frame']:7.1f} calls/frame")
    return 0


if __name__ == "__main__":
    sys.exit(main())
