"""Oracle runs: one stage's output swapped for the renderer's truth, the rest of the pipeline as it is
(a measuring tool, session 18, fist helper; nothing in the pipeline uses it).

An oracle says what a perfect version of one stage would win before anyone builds it (TEAM.md, sessions
15 and 17). The modes (``FINGERS``: ``+``-joined names of thumb, index, middle, ring, wrist), each acting
only after the hand's calibration (the open-hand frames are left alone):

``base``
    nothing swapped (the verdict of :func:`handmimic.eval.movements.evaluate_sequence`).
``xyz:FINGERS``
    the 3-D points (mm, left camera frame) handed to the IK are the truth's for these fingers, on every
    solved frame, and the fingers leave the rays (``uv_only``): 2-D and stereo both perfect.
``2d:FINGERS``
    the trackers' 2-D points (px) of these fingers in both views are the truth's, put in just before
    the stereo matcher (the trackers keep their own state; the matcher, the fold flags and the IK are
    the pipeline's). ``2d:FINGERS@left`` (or ``@right``) swaps the truth in for that view only (the
    other view keeps the tracker's point: does one right view pass as often as two?). Also records,
    for the frames after the calibration, each swapped point's distance to every true point of its
    view and the trackers' fold flags (``diag``: which neighbour a wrong point sits on), and the
    tracker's own point before the swap (``uv``).
``drop:FINGERS``
    a perfect bad-view detector: for each finger, a view whose point (the tracker's or the matcher's) is
    more than :data:`DROP_PX` from the truth is left out of the solve when the other view's is within
    it (the finger solved on the good view's ray, its stereo point dropped).
``raydepth:FINGERS``
    a perfect depth along the best view's ray (session 24, thumb helper): for each finger, the view whose
    point (the tracker's or the matcher's) is nearest the truth, when within :data:`DROP_PX`, gives the
    finger's 3-D point as the point of that view's camera ray (through the pipeline's own 2-D point)
    nearest the true tip (the other view left out, ``uv_only`` dropped): the 2-D point of one view as it
    is, its depth the truth's. What a one-view solve (the visible view's ray plus a perfect depth) could
    win at most; ``drop:FINGERS`` is the same view choice with the IK's own depth along the ray(s).
``settle``
    a perfect judge of the folded tips' settle search (``TrackerConfig.fold_settle_r``: a lower end of
    the same finger below a folded tip): a settle move that takes the tracker's point more than
    :data:`SETTLE_PX` farther from the true tip is refused (the tracker keeps its point), every other
    is taken; ``refused`` lists (frame, view, finger). Session 19's numbers below.
``palm``
    the palm pose handed to the IK follows the truth's palm rotation and translation from the first
    solved frame on (that frame's estimate fixes the offset between the two palm frames).

    python -m handmimic.eval.oracle OUT.jsonl base,2d:index,xyz:index /tmp/pool/CH_s1 ...

Session 18's use (dark tuning pool 0-19, the 21 failing CH / TMR / TIMR sequences): ``2d:F`` of the
failing finger(s) passes 17 of 21 (CH 9 of 10); the other four (CH s15, TMR s11, TIMR s2 s9) pass with
``xyz:F`` (right 2-D, wrong 3-D); ``palm`` passes 1 of 3 CH, ``drop:F`` 1 of 7 CH (s7): most failures are
one finger's 2-D, and in most of them both views' points are off.

Session 19 (fist helper, the same 21 on 5e01c57): ``2d:F@left`` passes 12, ``2d:F@right`` 15, either
one 18 (both views 17; TIMR s9 passes with either view's truth alone and fails with both); none of
the three passes CH s15, TMR s11, TIMR s2. At the last frame the failing finger's true tip is hidden
(the renderer's visibility) in both views in 7 of the 27 failing fingers (CH s5 s7 s12, CH s16's
index, TMR s11 s19, TIMR s16). Their 54 views' tracker points, by the nearest part of the true
skeleton projected: within 5 px of the tip 8, the finger's own distal more than 5 px off 15, its own
PIP / MCP 8 (30-48 px off: that view never found the fold, its flag unfolded), the thumb 9, a
neighbour 8, no point 2. Most had held the tip within 5 px for some frames after the fold was found
before a later jump took them off. Of the 105 distinct settle moves (a folded tip's settle search
taking a lower end, ``TrackerConfig.fold_settle_r``) in the 60 CH / TMR / TIMR tuning sequences, 48
moved the point more than 2 px farther from the true tip, 42 nearer, 15 neither; 15 landed on the
thumb (12 of them farther). Refusing the farther ones by the truth (the ``settle`` mode; measured with
/tmp/fist19/sor.py, the same rule) passes CH s8 s9 s16 on the tuning seeds (39 -> 42 of 60, -0) and CH s35 s37,
TMR s27 on the held-out 20-39 (39 -> 42, -0).
"""
from __future__ import annotations

import json
import sys

import numpy as np

DROP_PX = 6.0  # (drop) a view's point farther than this from the truth (px) is the bad one
SETTLE_PX = 2.0  # (settle) a settle move taking the point farther than this more from the true tip (px) is refused
NAMES = ("thumb", "index", "middle", "ring", "little", "wrist")


def run_oracle(seq_dir, mode: str, config=None) -> dict:
    """One full run of ``seq_dir`` with ``mode`` (see the module doc); ``config``: a PipelineConfig or
    a dict of settings. Returns {"success", "reasons", "dropped" (drop: the (frame, finger) views left
    out), "diag" (2d: frame -> finger_view -> [distances px to each true point, folded]), "uv" (2d: frame
    -> finger_view -> the tracker's own point (u, v) px, before the swap), "refused" (settle: the
    (frame, view, finger) settle moves refused), "records"}."""
    from handmimic.eval.metrics import final_verdict
    from handmimic.hand import ik
    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline, PipelineConfig, run
    from handmimic.robot.description import RobotDescription
    from handmimic.robot.mapping import RobotMapper

    kind, _, names = mode.partition(":")
    names, _, at = names.partition("@")
    views = ("left", "right") if not at else tuple(v for v in at.split("+") if v)
    if any(v not in ("left", "right") for v in views) or (at and kind != "2d") or not views:
        raise ValueError(f"oracle mode {mode!r}: '@VIEW' (left, right) only after 2d:FINGERS")
    fingers = [f for f in names.split("+") if f]
    if kind not in ("base", "xyz", "2d", "drop", "raydepth", "palm", "settle"):
        raise ValueError(f"unknown oracle mode {mode!r}: base, xyz:F, 2d:F, drop:F, raydepth:F, palm or settle")
    bad = [f for f in fingers if f not in NAMES]
    if bad or (kind in ("xyz", "2d", "drop", "raydepth") and not fingers):
        raise ValueError(f"oracle mode {mode!r} needs fingers among {', '.join(NAMES[:4])}, wrist")
    seq = Sequence.open(seq_dir)
    truth = seq.truth or []
    by = {t["frame"]: t for t in truth}
    cfg = PipelineConfig.from_dict(config) if isinstance(config, dict) else config
    pipe = Pipeline(seq.rig, cfg, mapper=RobotMapper(RobotDescription.load("disthand")))
    state: dict = {"frame": None, "dropped": [], "diag": {}, "uv": {}, "refused": []}
    process = pipe.process

    def on_frame(frame):
        state["frame"] = int(frame.index)
        return process(frame)

    pipe.process = on_frame

    def calibrated():
        return by.get(state["frame"]) if not pipe._need_calib and pipe.solver is not None else None

    stage = pipe._solve_stereo

    def solve_stereo(xyz, uv_only=None, folded=None):
        t = calibrated()
        if t is not None and kind in ("xyz", "drop", "raydepth"):
            points = sys._getframe(1).f_locals.get("points")  # Pipeline.process: the frame's record points
            for f in fingers:
                if kind == "xyz":
                    xyz[f] = np.asarray(t["points"][f]["xyz"], float)
                    if uv_only is not None:
                        uv_only.pop(f, None)
                    if points is not None:
                        points[f]["xyz"] = [float(v) for v in t["points"][f]["xyz"]]
                        points[f]["source"] = "stereo"
                    continue
                views = dict((uv_only or {}).get(f) or {})
                if not views and points is not None:
                    views = {v: points[f][v] for v in ("left", "right") if points[f][v] is not None}
                if kind == "raydepth":
                    near = raydepth_point(pipe, views, t["points"][f], DROP_PX)
                    if near is not None:
                        xyz[f] = near
                        if uv_only is not None:
                            uv_only.pop(f, None)
                        if points is not None:
                            points[f]["xyz"] = [float(v) for v in near]
                            points[f]["source"] = "stereo"
                        state["dropped"].append((state["frame"], f))
                    continue
                off = [v for v, p in views.items() if np.hypot(p[0] - t["points"][f][v][0],
                                                                p[1] - t["points"][f][v][1]) > DROP_PX]
                if off and len(off) < len(views) and uv_only is not None:
                    xyz.pop(f, None)
                    uv_only[f] = {v: p for v, p in views.items() if v not in off}
                    if points is not None:
                        points[f]["xyz"] = None
                    state["dropped"].append((state["frame"], f))
        return stage(xyz, uv_only, folded)

    pipe._solve_stereo = solve_stereo

    if kind == "2d" and pipe.matcher is not None:
        match = pipe.matcher.match

        def match2d(lg, rg, lp, rr, radius_px=None, folded=None):
            t = calibrated()
            if t is not None:
                diag, uv = {}, {}
                for f in fingers:
                    for v, pts in (("left", lp), ("right", None if rr is None else rr.points)):
                        p = None if pts is None else pts.get(f)
                        if p is not None:
                            d = {g: round(float(np.hypot(p[0] - t["points"][g][v][0], p[1] - t["points"][g][v][1])), 1)
                                 for g in NAMES if g in t["points"]}
                            diag[f"{f}_{v}"] = [d, bool(((folded or {}).get(v) or {}).get(f))]
                            uv[f"{f}_{v}"] = (float(p[0]), float(p[1]))
                        if pts is not None and f in pts and v in views:
                            pts[f] = tuple(float(c) for c in t["points"][f][v])
                state["diag"][state["frame"]] = diag
                state["uv"][state["frame"]] = uv
            return match(lg, rg, lp, rr, radius_px=radius_px, folded=folded)

        pipe.matcher.match = match2d

    from handmimic.vision import still_skip

    orig_search = still_skip.search
    if kind == "settle":
        views = {id(pipe.left_tracker): "left", id(pipe.right_tracker): "right"}

        def search(tr, image, name, pred, palm, lost=False, settle=False):
            c = orig_search(tr, image, name, pred, palm, lost, settle)
            t = by.get(tr.frame) if settle and c is not None else None
            if t is not None and id(tr) in views and name in t["points"]:
                tip = np.asarray(t["points"][name][views[id(tr)]], float)
                if np.hypot(*(c.uv - tip)) > np.hypot(*(np.asarray(pred, float) - tip)) + SETTLE_PX:
                    state["refused"].append((int(tr.frame), views[id(tr)], name))
                    return None
            return c

        still_skip.search = search

    orig_solve = ik.HandSolver.solve
    if kind == "palm":
        ik.HandSolver.solve = truth_palm_solve(pipe, by, state, orig_solve)

    from handmimic.eval.movements import RecordKeeper

    keep = RecordKeeper()
    try:
        run(seq.frames(), pipe, [keep], progress=False)
    finally:
        ik.HandSolver.solve = orig_solve
        still_skip.search = orig_search
    v = final_verdict(keep.records, truth)
    return {"success": v.success, "reasons": v.reasons, "dropped": state["dropped"], "diag": state["diag"],
            "uv": state["uv"], "refused": state["refused"], "records": keep.records}


def raydepth_point(pipe, views: dict, truth: dict, limit_px: float):
    """(``raydepth``) the point (3,) mm, left camera frame, of the camera ray through the 2-D point of the
    view of ``views`` (view -> (u, v) px) nearest its true point (``truth``: view -> (u, v), "xyz" -> (3,)),
    nearest the true 3-D tip; None when no view's point lies within ``limit_px`` px of its truth."""
    best = None
    for v, p in views.items():
        if p is None:
            continue
        d = float(np.hypot(p[0] - truth[v][0], p[1] - truth[v][1]))
        if d <= limit_px and (best is None or d < best[0]):
            best = (d, v, p)
    if best is None:
        return None
    c, u = pipe._rays({"_": {best[1]: best[2]}})["_"][best[1]]
    c, u = np.asarray(c, float), np.asarray(u, float)
    x = np.asarray(truth["xyz"], float)
    return c + u * (float(np.dot(x - c, u)) / float(np.dot(u, u)))


def truth_palm_solve(pipe, by: dict, state: dict, orig_solve, on_swap=None):
    """The ``palm`` mode's ``HandSolver.solve``: for ``pipe.solver`` only, the palm pose handed to the IK
    follows the truth's (``by``: frame -> truth record; ``state["frame"]``: the frame being solved) from the
    first solved frame on, whose estimate fixes the constant offset between the model's palm frame and the
    renderer's; ``on_swap()`` is called on each frame whose palm was replaced."""
    from handmimic.hand.model import HandPose

    ref: dict = {}

    def solve_palm(self, xyz, palm=None, rays=None, depth_doubt=None):
        t = by.get(state["frame"])
        if self is pipe.solver and palm is not None and t is not None:
            TR, Tt = np.asarray(t["pose"]["R"], float), np.asarray(t["pose"]["t"], float)
            if not ref:  # the two palm frames' offset, from the first solved frame
                ref["R"], ref["t"] = TR.T @ palm.R, TR.T @ (palm.t - Tt)
            else:
                palm = HandPose(TR @ ref["R"], TR @ ref["t"] + Tt)
                if on_swap is not None:
                    on_swap()
        return orig_solve(self, xyz, palm=palm, rays=rays, depth_doubt=depth_doubt)

    return solve_palm


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", help="JSON lines file to append to (movement, seed, mode, success, reasons)")
    ap.add_argument("modes", help="comma-separated modes: base, xyz:F+F, 2d:F, drop:F, raydepth:F, palm")
    ap.add_argument("seq_dirs", nargs="+")
    a = ap.parse_args(argv)
    with open(a.out, "a") as fh:
        for s in a.seq_dirs:
            name = str(s).rstrip("/").split("/")[-1]
            mv, _, sd = name.rpartition("_s")
            for mode in a.modes.split(","):
                r = run_oracle(s, mode)
                frames = sorted(r["diag"])
                row = {"movement": mv, "seed": int(sd) if sd.isdigit() else sd, "mode": mode,
                       "success": r["success"], "reasons": r["reasons"], "dropped": len(r["dropped"]),
                       "diag_last": r["diag"][frames[-1]] if frames else None}
                fh.write(json.dumps(row) + "\n")
                fh.flush()
                print(mode, name, "PASS" if r["success"] else "FAIL", "; ".join(r["reasons"]), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
