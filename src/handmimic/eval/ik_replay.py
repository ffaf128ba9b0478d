"""Replay only the IK on recorded solve inputs (a measuring tool; nothing in the pipeline uses it).

A full run of a sequence (:func:`record_sequence`) records, per frame, every event that reaches the
pipeline's :class:`~handmimic.hand.ik.HandSolver`: a new calibration (the solver made anew), a reset
(the initial pose shown again), and each ``solve()`` call with its inputs (stereo points, palm pose,
rays, the folded set, ``fold_pairs``, ``ray_conf``) and the frame's record points as they were before
the solve's ray tips were written into them. :func:`replay` then re-runs only those events with another
:class:`~handmimic.hand.ik.IKConfig` and rebuilds each frame's record (``human`` held as the pipeline
holds it, ``ray_xyz`` tips, ``thumb_hidden``), so a verdict of an IK change costs ~0.5 s a sequence
instead of a full run. With the recording's own IK config the replayed records equal the full run's
(tests/test_ik_replay.py).

Valid only for IK keys the pipeline does not read itself to decide what it passes to the solve
(:data:`PIPELINE_IK_KEYS`: :func:`replay` refuses a config that changes them), and while the steps
that read the solver's state before a solve (``palm_fist_roll``, ``fold_pair_swap``, the tracker's
``fold_line_r``) are off, as they are by default.
"""
from __future__ import annotations

import copy
import pickle
import sys
from contextlib import contextmanager
from pathlib import Path

# IKConfig keys that pipeline.py reads to build the solve's inputs: a replay with them changed is not
# what a full run would do
PIPELINE_IK_KEYS = ("fold_epi_pair_px", "thumb_max_residual_mm", "thumb_ray_conf_r", "thumb_ray_conf_coast")
# keys it reads only as on (a number) / off (None): a replay may change their value, not switch them
PIPELINE_IK_SWITCHES = ("fold_stereo_mm_per_rad",)


@contextmanager
def _recording(pipe, frames: list):
    """Patch ``pipe`` and HandSolver so that every solver event of a frame lands in ``frames[-1]``."""
    from handmimic.hand import ik

    orig_solve, orig_reset = ik.HandSolver.solve, ik.HandSolver.reset
    orig_stage = pipe._solve_stereo
    state = {"solver": None}

    def solve(self, xyz, palm=None, rays=None, depth_doubt=None):
        if self is pipe.solver:
            ev = frames[-1]["events"]
            if state["solver"] is not self:
                state["solver"] = self
                ev.append(("calib", copy.deepcopy(self.calibration)))
            ev.append(("solve", copy.deepcopy({
                "xyz": xyz, "palm": palm, "rays": rays, "depth_doubt": depth_doubt,
                "fold_pairs": self.fold_pairs, "ray_conf": getattr(self, "ray_conf", None),
                "fold_one_view_rays": getattr(self, "fold_one_view_rays", frozenset()),
                "has_ray_conf": hasattr(self, "ray_conf"),
                "points": state.get("points"), "right_points": state.get("right_points"),
                "uv_only": state.get("uv_only")})))
        return orig_solve(self, xyz, palm=palm, rays=rays, depth_doubt=depth_doubt)

    def reset(self):
        if self is state["solver"] and frames:
            frames[-1]["events"].append(("reset", None))
        return orig_reset(self)

    def stage(*a, **k):
        caller = sys._getframe(1).f_locals  # Pipeline.process: this frame's record points, the right view
        state["points"] = copy.deepcopy(caller.get("points"))
        right = caller.get("right")
        state["right_points"] = copy.deepcopy(right.points) if right is not None else None
        state["uv_only"] = copy.deepcopy(a[1] if len(a) > 1 else k.get("uv_only"))
        return orig_stage(*a, **k)

    ik.HandSolver.solve, ik.HandSolver.reset = solve, reset
    pipe._solve_stereo = stage
    try:
        yield
    finally:
        ik.HandSolver.solve, ik.HandSolver.reset = orig_solve, orig_reset
        del pipe._solve_stereo


def record_sequence(seq_dir, config=None) -> dict:
    """One full pipeline run over ``seq_dir`` (``config``: a PipelineConfig or a dict as
    :func:`handmimic.eval.movements.run_sequence_dir` takes) with its solver events recorded.
    Returns {"seq_dir", "config" (the PipelineConfig), "frames": [{"record", "events"}]}."""
    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline, PipelineConfig
    from handmimic.robot.description import RobotDescription
    from handmimic.robot.mapping import RobotMapper

    if not isinstance(config, PipelineConfig):
        config = PipelineConfig.from_dict(config)
    seq = Sequence.open(seq_dir)
    pipe = Pipeline(seq.rig, config, mapper=RobotMapper(RobotDescription.load("disthand")))
    frames: list = []
    try:
        with _recording(pipe, frames):
            for fr in seq.frames():
                frames.append({"events": []})
                frames[-1]["record"] = copy.deepcopy(pipe.process(fr).record)
    finally:
        pipe.close()
    return {"seq_dir": str(seq_dir), "config": copy.deepcopy(config), "frames": frames}


def save(rec: dict, path) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as f:
        pickle.dump(rec, f, protocol=pickle.HIGHEST_PROTOCOL)


def load(path) -> dict:
    with open(path, "rb") as f:
        return pickle.load(f)


def replay(rec: dict, ik=None, before_solve=None) -> list[dict]:
    """The records of ``rec``'s sequence with only the IK re-run under ``ik`` (an IKConfig, a dict of
    IKConfig keys over the recording's IK config, or None: the recording's own); ``before_solve(solver,
    frame)``, if given, is called before each solve with the recorded frame (e.g. to set
    ``solver.knuckle_views``)."""
    from handmimic.hand.ik import IKConfig
    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import HUMAN_JOINTS, Pipeline, ray_points, track_rays

    config = copy.deepcopy(rec["config"])
    base = config.ik or IKConfig()
    if isinstance(ik, dict):
        d = {k: getattr(base, k) for k in base.__dataclass_fields__}
        d.update(ik)
        ik = IKConfig(**d)
    ik = ik or base
    changed = [k for k in PIPELINE_IK_KEYS if getattr(ik, k) != getattr(base, k)] + \
        [k for k in PIPELINE_IK_SWITCHES if (getattr(ik, k) is None) != (getattr(base, k) is None)]
    if changed:
        raise ValueError(f"replay cannot change IK keys the pipeline reads: {changed}")
    config.ik = ik
    pipe = Pipeline(Sequence.open(rec["seq_dir"]).rig, config)
    last_human = None
    out = []
    for fr in rec["frames"]:
        r = dict(fr["record"])
        for kind, e in fr["events"]:
            if kind == "calib":
                pipe.calibration = e
                pipe.solver = pipe._new_solver(e)  # (config.ik is ik)
            elif kind == "reset":
                pipe.solver.reset()
            else:
                s = pipe.solver
                s.fold_pairs = e["fold_pairs"]
                s.fold_one_view_rays = e.get("fold_one_view_rays", frozenset())  # (older recordings: none)
                if e["has_ray_conf"]:
                    s.ray_conf = e["ray_conf"]
                if ik.fold_relax_miss_mm is not None or ik.fold_relax_sigma_mm is not None or \
                        ik.fold_stereo_track_miss_mm is not None:  # (as the pipeline)
                    s.fold_track_rays = track_rays(pipe, e["uv_only"], e["right_points"])
                if before_solve is not None:
                    before_solve(s, fr)
                res = s.solve(e["xyz"], palm=e["palm"], rays=e["rays"], depth_doubt=e["depth_doubt"])
                human, ray_tips = dict(res.joints), res.ray_tips
                points = copy.deepcopy(e["points"])
                if config.ray_xyz:
                    ray_points(points, ray_tips, e["uv_only"])
                if config.thumb_hidden:  # Pipeline.process's own thumb steps (hidden, fold, depth)
                    pipe._thumb_posteriors(human, points, e["right_points"])
                last_human = {k: float(human[k]) for k in HUMAN_JOINTS if k in human}
                r["points"] = points
        r["human"] = last_human
        out.append(r)
    return out


def verdict(records: list[dict], seq_dir) -> dict:
    """final_verdict and the median errors, as /tmp render_eval's JSON line."""
    import numpy as np

    from handmimic.eval.metrics import final_verdict, sequence_errors
    from handmimic.io.sequence import Sequence

    truth = Sequence.open(seq_dir).truth or []
    v = final_verdict(records, truth)
    e = sequence_errors(records, truth)
    return {"success": bool(v.success), "reasons": list(v.reasons),
            "mm": float(np.median(e.mm)) if len(e.mm) else None,
            "deg": float(np.median(e.deg)) if len(e.deg) else None}


def _cases(args: list[str], pool: str) -> list[tuple[str, int, Path]]:
    """MOV[,MOV]:LO-HI (ALLFOLD: the twelve fold movements) -> (movement, seed, sequence folder)."""
    fold = "TI TM TR IM IR MR TIM TIR IMR TMR TIMR CH".split()
    out = []
    for x in args:
        m, r = x.split(":")
        lo, hi = map(int, r.split("-"))
        for mm in (fold if m == "ALLFOLD" else m.split(",")):
            out += [(mm, s, Path(pool) / f"{mm}_s{s}") for s in range(lo, hi + 1)]
    return out


def main(argv=None) -> int:
    """``python -m handmimic.eval.ik_replay record DIR CASES... [--pool P]``: a full run of each rendered
    sequence (P/MOV_sSEED with truth.jsonl and meta.json; missing ones skipped) recorded to DIR/MOV_sSEED.pkl,
    its verdict appended to DIR/full.jsonl (resumable). ``... replay DIR 'IKJSON' [--out FILE]``: every
    recording of DIR replayed with those IKConfig keys, a JSON line each (with the full run's verdict),
    and the sequences won and lost against the full runs, by seed block (0-19 and 40-59 tuning, 20-39
    held-out)."""
    import argparse
    import json
    import time

    ap = argparse.ArgumentParser(prog="python -m handmimic.eval.ik_replay")
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record")
    r.add_argument("dir")
    r.add_argument("cases", nargs="+")
    r.add_argument("--pool", default="/tmp/pool")
    p = sub.add_parser("replay")
    p.add_argument("dir")
    p.add_argument("ik")
    p.add_argument("--out")
    a = ap.parse_args(argv)
    d = Path(a.dir)
    if a.cmd == "record":
        d.mkdir(parents=True, exist_ok=True)
        for m, s, seq in _cases(a.cases, a.pool):
            pk = d / f"{m}_s{s}.pkl"
            if pk.exists() or not (seq / "truth.jsonl").exists() or not (seq / "meta.json").exists():
                continue
            t = time.time()
            rec = record_sequence(seq)
            line = {"movement": m, "seed": s, **verdict([f["record"] for f in rec["frames"]], seq),
                    "t": time.time() - t}
            save(rec, pk)
            with open(d / "full.jsonl", "a") as f:
                f.write(json.dumps(line) + "\n")
        return 0
    ik = json.loads(a.ik)
    base = {}
    for line in open(d / "full.jsonl"):
        j = json.loads(line)
        base[(j["movement"], j["seed"])] = j
    won, lost, n = [], [], {}
    out = open(a.out, "w") if a.out else None
    for pk in sorted(d.glob("*.pkl")):
        m, s = pk.stem.rsplit("_s", 1)
        s = int(s)
        if (m, s) not in base:
            continue
        rec = load(pk)
        v = verdict(replay(rec, ik), rec["seq_dir"])
        b = base[(m, s)]
        g = "held-out" if 20 <= s <= 39 else "tuning"
        n[g] = n.get(g, 0) + 1
        if out:
            out.write(json.dumps({"movement": m, "seed": s, **v, "base_success": b["success"],
                                  "base_reasons": b["reasons"]}) + "\n")
        if v["success"] and not b["success"]:
            won.append((g, f"{m}_s{s}"))
        if b["success"] and not v["success"]:
            lost.append((g, f"{m}_s{s} {v['reasons']}"))
    for g in sorted(n):
        w = [x for gg, x in won if gg == g]
        lo = [x for gg, x in lost if gg == g]
        print(f"{g}: {n[g]} sequences +{len(w)} -{len(lo)}  won: {' '.join(w)}  lost: {'; '.join(lo)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
