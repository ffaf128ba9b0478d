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
``ray_depth``
    the long fingers' ray solves (the two-view and one-ray fold searches, the plain ray solve) keep the
    pipeline's own rays and put the tip at the truth's depth along them (each ray's point nearest the
    true tip, their mean), solved by eq. 7: perfect depth, the pipeline's 2-D.
``ray_truth``
    the same solves with their rays through the true tip (camera centres kept): perfect 2-D for the
    ray-solved fingers, the pipeline's own search and prior set the depth.
``pip_ray`` / ``knuckle_ray``
    the fold searches' prior gains the squared distance (mm^2, weight 1) of the model's PIP (and, for
    ``knuckle_ray``, DIP) joint to both cameras' rays through the true joint: a perfect knuckle detector.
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

Session 22 (depth helper, main 58afb23, the same 31): ``ray_depth`` passes 19, ``ray_truth`` 27 (not CH s8
s15, TIMR s39: their failing finger is a stereo point, no ray; TMR s0: the thumb), ``pip_ray`` 14,
``knuckle_ray`` 17. The pipeline's 2-D on the failing finger is 4-12 px off in at least one view
(toward the knuckle in both in most); at the true depth on its own rays R s9's ring still solves 15.6 deg
off in MCP (4.4 mm across the ray): a curled finger's MCP moves 2.5-4 deg per mm of tip.

    PYTHONPATH=src python benchmarks/bench_oracle.py /tmp/pool/TI_s33 /tmp/pool/CH_s1 [--variants
        none,xyz,xyz_all,palm,xyz_all+palm] [--json] [--jsonl OUT.jsonl]
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

STAGES = ("none", "xyz", "xyz_all", "palm", "stereo_only", "ray_depth", "ray_truth", "pip_ray", "knuckle_ray")
RAY_STAGES = ("ray_depth", "ray_truth")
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
    if len(got & set(RAY_STAGES)) > 1:
        raise ValueError(f"oracle variant {variant!r}: ray_depth and ray_truth both replace the ray solve")
    return got


def ray_oracle_solves(by: dict, state: dict, mode: str, solver_of):
    """The ``ray_depth`` / ``ray_truth`` stages: replacements for ``HandSolver._fold_inset`` and
    ``HandSolver._solve_rays`` (the long fingers' ray solves: the two-view fold search, the one-view
    fold search, the plain ray solve) that act on the pipeline's solver (``solver_of()``) only, on frames
    with a truth record (``by``: frame -> truth; ``state["frame"]``). Returns (fold_inset, solve_rays).

    ``ray_depth``: the solve's own rays are kept and the tip is put at the truth's depth along them: on
    each ray the point nearest the true tip, their mean with two rays, solved exactly by eq. 7
    (``_Long.solve``, the full chain); the depth search and its prior are skipped. ``ray_truth``: the
    rays keep their camera centres and pass through the true tip (a perfect 2-D point in each view that
    has one) and the pipeline's own search (its prior, inset, knuckle rules) sets the depth."""
    from handmimic.hand import ik

    orig_inset, orig_rays = ik.HandSolver._fold_inset, ik.HandSolver._solve_rays

    def truth_tip(self, f):
        t = by.get(state["frame"])
        if self is not solver_of() or f == "thumb" or t is None:
            return None
        x = (t.get("points") or {}).get(f, {}).get("xyz")
        return None if x is None else np.asarray(x, float)

    def through(rays, x):
        out = {}
        for view, (o, _) in rays.items():
            o = np.asarray(o, float)
            d = x - o
            out[view] = (o, d / np.linalg.norm(d))
        return out

    def at_depth(self, f, rays, w, x):
        local = self._rays_to_root(f, rays, w)
        if not local:
            return None
        xr = np.asarray(self._to_root(f, tuple(x), w), float)
        pts = []
        for o, d in local.values():
            o, d = np.asarray(o, float), np.asarray(d, float)
            pts.append(o + max(float((xr - o) @ d), 0.0) * d)
        p = np.mean(pts, axis=0)
        aa, m, qp, res, its = self._long[f].solve(tuple(float(v) for v in p), self._prev[f])
        q = (aa, m, qp)
        tip = self._tip_root(f, q)
        own = max(math.sqrt(ik._ray_dist2(tip, r)) for r in local.values())
        view = "both" if len(local) == 2 else next(iter(local))
        return q, own, its, view, self._from_root(f, tip, w)

    def swap(self, f, rays, w, call):
        x = truth_tip(self, f)
        if x is None:
            return call(rays)
        state["swapped"] += 1
        state["ray_fingers"] = (state["frame"], f)
        if mode == "ray_truth":
            return call(through(rays, x))
        return at_depth(self, f, rays, w, x)

    def fold_inset(self, solve, f, rays, w, target):
        return swap(self, f, rays, w, lambda r: orig_inset(self, solve, f, r, w, target))

    def solve_rays(self, f, rays, w):
        return swap(self, f, rays, w, lambda r: orig_rays(self, f, r, w))

    return fold_inset, solve_rays


def pip_ray_prior(by: dict, state: dict, solver_of, weight: float = 1.0, dip: bool = False):
    """The ``pip_ray`` stage: a replacement for ``HandSolver._fold_prior_fn`` whose cost adds, for the
    pipeline's solver on frames with truth, ``weight`` x the squared distance (mm^2) of the model's PIP
    joint (the chain's proximal end at the solve's previous MCP abduction) to each camera's ray through
    the TRUE PIP (the truth's joint angles on the solver's own calibrated chain, put in the left camera
    frame at the solve's wrist): a perfect image cue for the PIP knuckle's 2-D in both views (its depth
    left free), what a knuckle / proximal-segment detector could at best add to the fold searches.
    ``dip`` (the ``knuckle_ray`` stage): the DIP joint's two rays too, the same way (the truth's PIP
    angle)."""
    from handmimic.hand import ik

    orig = ik.HandSolver._fold_prior_fn

    def prior_fn(self, lg, wf, wm, wp, tm, tp):
        base = orig(self, lg, wf, wm, wp, tm, tp)
        t = by.get(state["frame"])
        f = lg.name
        o2 = getattr(self, "right_centre", None)
        if self is not solver_of() or t is None or o2 is None or f"{f}_mcp_fe" not in t.get("human", {}):
            return base
        h = t["human"]
        at, mt = math.radians(h[f"{f}_mcp_aa"]), math.radians(h[f"{f}_mcp_fe"])
        full = self._long[f]
        w = self._wrist
        pt = math.radians(h[f"{f}_pip_fe"])
        F1, G1 = full.L1 * math.cos(mt), full.L1 * math.sin(mt)
        joints = [(F1, G1)] + ([(F1 + full.L2 * math.cos(mt + pt), G1 + full.L2 * math.sin(mt + pt))] if dip else [])
        local = []
        for F, G in joints:
            x = self._from_root(f, (F * math.cos(at), -F * math.sin(at), G), w)
            rays = {v: (o, x - np.asarray(o, float)) for v, o in (("left", (0.0, 0.0, 0.0)), ("right", o2))}
            local.append(list(self._rays_to_root(f, rays, w).values()))
        aa = self._prev[f][0]
        ca, sa = math.cos(aa), math.sin(aa)
        state["swapped"] += 1

        def prior(m, qp):
            F1, G1 = full.L1 * math.cos(m), full.L1 * math.sin(m)
            c = base(m, qp) + weight * sum(ik._ray_dist2((F1 * ca, -F1 * sa, G1), r) for r in local[0])
            if dip:
                F2, G2 = F1 + full.L2 * math.cos(m + qp), G1 + full.L2 * math.sin(m + qp)
                c += weight * sum(ik._ray_dist2((F2 * ca, -F2 * sa, G2), r) for r in local[1])
            return c
        return prior

    return prior_fn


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
    state: dict = {"frame": None, "swapped": 0, "fingers": None, "ray_fingers": None}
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
    orig_inset, orig_rays = ik.HandSolver._fold_inset, ik.HandSolver._solve_rays
    ray_mode = next((m for m in RAY_STAGES if m in stages), None)
    if ray_mode is not None:
        ik.HandSolver._fold_inset, ik.HandSolver._solve_rays = ray_oracle_solves(
            by, state, ray_mode, lambda: pipe.solver)
    orig_prior, jit = ik.HandSolver._fold_prior_fn, ik._FOLD_JIT[0]
    if stages & {"pip_ray", "knuckle_ray"}:
        ik.HandSolver._fold_prior_fn = pip_ray_prior(by, state, lambda: pipe.solver, dip="knuckle_ray" in stages)
        ik._FOLD_JIT[0] = False  # the compiled search computes its own prior
    keep = RecordKeeper()
    try:
        run(seq.frames(), pipe, [keep], progress=False)
    finally:
        ik.HandSolver.solve = orig_solve
        ik.HandSolver._fold_inset, ik.HandSolver._solve_rays = orig_inset, orig_rays
        ik.HandSolver._fold_prior_fn, ik._FOLD_JIT[0] = orig_prior, jit
    v = final_verdict(keep.records, truth)
    last = keep.records[-1] if keep.records else {}
    detail = tip_detail(last, by.get(last.get("frame"))) if last else {}
    return {"variant": variant, "success": bool(v.success), "reasons": list(v.reasons),
            "joint_deg": {k: (None if x is None else round(x, 2)) for k, x in v.joint_deg.items()},
            "tip_mm": {k: (None if x is None else round(x, 2)) for k, x in v.tip_mm.items()},
            "last_state": last.get("state"), "swapped": state["swapped"], "last_swap": state["fingers"],
            "last_ray_swap": state["ray_fingers"],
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
