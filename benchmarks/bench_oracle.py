"""Truth-swap oracle for the last-frame failures (session 21, oracle helper).

Runs a rendered sequence folder (``/tmp/pool/<MOV>_s<N>``: the renderer's ``truth.jsonl`` beside the
frames, DESIGN.md's sequence contract) through the default pipeline, and again with the truth
substituted for ONE stage's output on every frame after the hand's calibration, and prints for each
variant the last frame's verdict (DESIGN.md: every tip within 15 mm, index/middle/ring MCP/PIP within
15 deg; scored by :func:`handmimic.eval.metrics.final_verdict`, the code ``handmimic bench movements``
scores with) and its per-joint / per-tip errors. An oracle measures what a perfect version of one
stage would win before anyone builds it (TEAM.md, sessions 15 and 17).

Variants (``+`` joins several, e.g. ``xyz_all+palm``):

``none``
    nothing swapped: the benchmark's own verdict (:func:`handmimic.eval.movements.evaluate_sequence`).
``xyz``
    the fingers that have a 3-D point on a frame (the ``xyz`` dict the pipeline hands
    ``Pipeline._solve_stereo``: the reliable stereo points) get the truth's 3-D tip (mm, left camera
    frame) instead; they leave the one-view rays (``uv_only``) if they were there too. The fingers
    with only a 2-D point keep their rays: perfect stereo, nothing else.
``xyz_all``
    all five points (thumb, index, middle, ring, wrist) get the truth's 3-D point on every frame
    after the calibration and solve as stereo points (no rays): perfect 2-D and stereo.
``stereo_only``
    not a truth swap, an ablation beside ``xyz``: the fingers that have a 3-D point leave the rays
    (``uv_only``: the two-view fold solve of the fingers both trackers found folded, the one-view
    rays) and solve on the pipeline's OWN stereo point, as ``xyz`` does with the truth's. Where
    ``xyz`` passes and this passes too, the fold-ray solve lost what the stereo point had.
``palm``
    the palm pose (hand frame) handed to the IK (``HandSolver.solve(palm=...)``) follows the truth's
    palm rotation and translation from the first solved frame on; that frame's estimate fixes the
    constant offset between the model's palm frame and the renderer's.

The seams (monkeypatched here, inside this script only; the pipeline has no hook): the instance
attribute ``pipe._solve_stereo`` (the 3-D points, the rays and the fold flags of one frame, just before
the palm tracker and the IK; the record's ``points[F]["xyz"]`` is set to the truth for the swapped
fingers through the caller's frame, so the verdict scores the swapped tips) and the class method
``handmimic.hand.ik.HandSolver.solve`` (only for ``pipe.solver``; restored after each run). What is left
once every input is true (``xyz_all+palm`` failing) is the IK and the calibrated hand model itself.

Session 21 (main aacd20f; the 31 joint-only failures of /tmp/s21/base: ho20 20-39 R s35, TI s32 s33
s38, IM s21 s27 s36, IR s35, MR s26, TIM s26 s29, TIR s20 s24, TMR s26 s28, TIMR s34 s39, CH s26 s37
s38 and dark 0-19 R s9, TI s6, IR s17, TIR s0, TMR s0 s1 s14, CH s1 s7 s8 s15; ``none`` reproduced
all 31 reason lists exactly): ``xyz`` passes 22, ``xyz_all`` 29, ``palm`` 8, ``xyz_all+palm`` 30,
``stereo_only`` 2 (TMR s1, TIMR s34). The smallest truth that passes: ``xyz`` 22, ``xyz_all`` 7 more
(TIR s24, IM s21, IR s35, TI s6, CH s15 s26 s37), ``xyz_all+palm`` 1 (TIMR s34: the palm tracker's
pose from the true tips is still wrong with four fingers folded; ``palm`` alone passes it), none
TMR s0 (its joints pass with ``xyz_all``; the thumb 17.3 mm off: ``thumb_hidden`` replaces the true
3-D thumb from the trackers' 2-D points after the IK; with ``thumb_hidden: false`` ``xyz_all``
passes all 17 such sequences but TIMR s34). On the last frame the failing finger's record source is
``ray`` in 28 of 31 (the fold / one-view ray solve), its tip 7.6-14.9 mm off (within 15 mm) with the
error mostly along the left sight line (depth) in 22 of 31. Its own truth 2-D in both views
(:mod:`handmimic.eval.oracle` ``2d:F``) passes 26 of 31 (not TIR s24, IM s21, TI s6, CH s15 s37).

    PYTHONPATH=src python benchmarks/bench_oracle.py /tmp/pool/TI_s33 /tmp/pool/CH_s1 [--variants
        none,xyz,xyz_all,palm,xyz_all+palm] [--json] [--jsonl OUT.jsonl]
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

STAGES = ("none", "xyz", "xyz_all", "palm", "stereo_only")
ALL_POINTS = ("thumb", "index", "middle", "ring", "wrist")
DEFAULT_VARIANTS = ("none", "xyz", "xyz_all", "palm", "xyz_all+palm")


def parse_variant(variant: str) -> frozenset:
    """``"xyz_all+palm"`` -> {"xyz_all", "palm"}; ``none`` -> {}. Raises ValueError on an unknown name
    or on ``xyz`` with ``xyz_all`` (the second contains the first)."""
    parts = [p for p in variant.split("+") if p]
    bad = [p for p in parts if p not in STAGES]
    if bad or not parts:
        raise ValueError(f"unknown oracle variant {variant!r}: '+'-joined among {', '.join(STAGES)}")
    got = frozenset(p for p in parts if p != "none")
    if len(got & {"xyz", "xyz_all", "stereo_only"}) > 1:
        raise ValueError(f"oracle variant {variant!r}: xyz_all already swaps every finger xyz would")
    return got


def run_variant(seq_dir, variant: str = "none", config=None) -> dict:
    """One run of ``seq_dir`` with ``variant``'s truth swapped in (see the module doc).

    Returns {"variant", "success", "reasons", "joint_deg" (the six scored joints' |error| deg on the
    last frame, None: not solved), "tip_mm" (the four tips' 3-D error mm), "last_state", "swapped"
    (frames on which a swap acted), "last_swap" ((frame, fingers) of the last xyz swap, or None),
    "tips" (:func:`tip_detail` of the last frame), "records"}."""
    from handmimic.eval.metrics import final_verdict
    from handmimic.eval.movements import RecordKeeper
    from handmimic.hand import ik
    from handmimic.eval.oracle import truth_palm_solve
    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline, PipelineConfig, run
    from handmimic.robot.description import RobotDescription
    from handmimic.robot.mapping import RobotMapper

    stages = parse_variant(variant)
    seq = Sequence.open(seq_dir)
    truth = seq.truth or []
    by = {t["frame"]: t for t in truth}
    cfg = PipelineConfig.from_dict(config) if isinstance(config, dict) else config
    pipe = Pipeline(seq.rig, cfg, mapper=RobotMapper(RobotDescription.load("disthand")))
    state: dict = {"frame": None, "swapped": 0, "fingers": None}
    process = pipe.process

    def on_frame(frame):
        state["frame"] = int(frame.index)
        return process(frame)

    pipe.process = on_frame
    stage = pipe._solve_stereo

    def solve_stereo(xyz, uv_only=None, folded=None):
        t = by.get(state["frame"])
        calibrated = not pipe._need_calib and pipe.solver is not None
        if t is not None and calibrated and "stereo_only" in stages and uv_only is not None:
            for f in [f for f in uv_only if f in xyz]:
                uv_only.pop(f)
            state["swapped"] += 1
        if t is not None and calibrated and stages & {"xyz", "xyz_all"}:
            names = ALL_POINTS if "xyz_all" in stages else tuple(f for f in ALL_POINTS if f in xyz)
            points = sys._getframe(1).f_locals.get("points")  # Pipeline.process: the frame's record points
            for f in names:
                xyz[f] = np.asarray(t["points"][f]["xyz"], float)
                if uv_only is not None:
                    uv_only.pop(f, None)
                if points is not None and f in points:
                    points[f]["xyz"] = [float(v) for v in t["points"][f]["xyz"]]
                    points[f]["source"] = "stereo"
            state["swapped"] += 1
            state["fingers"] = (state["frame"], list(names))
        return stage(xyz, uv_only, folded)

    pipe._solve_stereo = solve_stereo

    orig_solve = ik.HandSolver.solve
    if "palm" in stages:  # (handmimic.eval.oracle's palm mode)
        def count():
            if not stages & {"xyz", "xyz_all"}:
                state["swapped"] += 1

        ik.HandSolver.solve = truth_palm_solve(pipe, by, state, orig_solve, count)
    keep = RecordKeeper()
    try:
        run(seq.frames(), pipe, [keep], progress=False)
    finally:
        ik.HandSolver.solve = orig_solve
    v = final_verdict(keep.records, truth)
    last = keep.records[-1] if keep.records else {}
    detail = tip_detail(last, by.get(last.get("frame"))) if last else {}
    return {"variant": variant, "success": bool(v.success), "reasons": list(v.reasons),
            "joint_deg": {k: (None if x is None else round(x, 2)) for k, x in v.joint_deg.items()},
            "tip_mm": {k: (None if x is None else round(x, 2)) for k, x in v.tip_mm.items()},
            "last_state": last.get("state"), "swapped": state["swapped"], "last_swap": state["fingers"],
            "tips": detail, "records": keep.records}


def tip_detail(rec: dict, gt: dict | None) -> dict:
    """Each scored tip's error on one record against its truth record: {"mm" (3-D), "sight_mm" (its
    part along the left camera's line of sight to the true tip, signed, + = farther: the stereo depth),
    "across_mm" (the rest), "px_left" / "px_right" (2-D error of each view's point, px), "source"}."""
    from handmimic.eval.metrics import TIPS

    out = {}
    if gt is None:
        return out
    for f in TIPS:
        p, t = (rec.get("points") or {}).get(f) or {}, (gt.get("points") or {}).get(f) or {}
        d: dict = {"source": p.get("source")}
        if p.get("xyz") is not None and t.get("xyz") is not None:
            x, xt = np.asarray(p["xyz"], float), np.asarray(t["xyz"], float)
            e, u = x - xt, xt / np.linalg.norm(xt)
            d.update(mm=round(float(np.linalg.norm(e)), 2), sight_mm=round(float(e @ u), 2),
                     across_mm=round(float(np.linalg.norm(e - (e @ u) * u)), 2))
        for v in ("left", "right"):
            if p.get(v) is not None and t.get(v) is not None:
                d[f"px_{v}"] = round(float(np.hypot(p[v][0] - t[v][0], p[v][1] - t[v][1])), 1)
        out[f] = d
    return out


def run_sequence(seq_dir, variants=DEFAULT_VARIANTS, config=None) -> dict:
    """Every variant of one sequence folder; {"sequence", "movement", "seed", "variants": [...]} (the
    records left out)."""
    name = str(seq_dir).rstrip("/").split("/")[-1]
    mv, _, sd = name.rpartition("_s")
    out = []
    for var in variants:
        r = run_variant(seq_dir, var, config)
        r.pop("records")
        out.append(r)
    return {"sequence": name, "movement": mv, "seed": int(sd) if sd.isdigit() else sd, "variants": out}


def format_table(rows: list[dict]) -> str:
    """A markdown table: one line per sequence and variant, the six scored joints' errors (deg) and the
    worst tip (mm); a summary of how many each variant passes."""
    from handmimic.eval.metrics import SCORED_JOINTS

    short = [j.replace("_fe", "").replace("index", "I").replace("middle", "M").replace("ring", "R")
             for j in SCORED_JOINTS]
    lines = ["| sequence | variant | pass | " + " | ".join(short) + " | worst tip mm | reasons |",
             "|---|---|---|" + "---:|" * (len(short) + 1) + "---|"]
    count: dict[str, int] = {}
    for r in rows:
        for v in r["variants"]:
            count[v["variant"]] = count.get(v["variant"], 0) + int(v["success"])
            tips = [x for x in v["tip_mm"].values() if x is not None]
            js = [("-" if v["joint_deg"].get(j) is None else f"{v['joint_deg'][j]:.1f}") for j in SCORED_JOINTS]
            lines.append(f"| {r['sequence']} | {v['variant']} | {'PASS' if v['success'] else 'fail'} | "
                         + " | ".join(js) + f" | {max(tips) if tips else '-'} | {'; '.join(v['reasons'])} |")
    lines.append("")
    lines.append("passes: " + ", ".join(f"{k} {n}/{len(rows)}" for k, n in count.items()))
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seq_dirs", nargs="+", help="rendered sequence folders (with truth.jsonl)")
    ap.add_argument("--variants", default=",".join(DEFAULT_VARIANTS),
                    help="comma-separated variants, each '+'-joined among " + ", ".join(STAGES))
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    ap.add_argument("--jsonl", help="also append one JSON line per sequence here, as each one finishes")
    ap.add_argument("--config", help="a YAML config file (as handmimic's --config)")
    a = ap.parse_args(argv)
    variants = [v.strip() for v in a.variants.split(",") if v.strip()]
    for v in variants:
        parse_variant(v)  # fail before the first run
    config = None
    if a.config:
        import yaml

        config = yaml.safe_load(Path(a.config).read_text()) or {}
    rows = []
    for s in a.seq_dirs:
        r = run_sequence(s, variants, config)
        rows.append(r)
        if a.jsonl:
            with open(a.jsonl, "a") as fh:
                fh.write(json.dumps(r) + "\n")
        if not a.json:
            print(" ".join(f"{v['variant']}={'PASS' if v['success'] else 'fail'}" for v in r["variants"]),
                  r["sequence"], file=sys.stderr, flush=True)
    print(json.dumps({"rows": rows}) if a.json else format_table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
