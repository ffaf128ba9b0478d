"""Per-frame diagnostics of a rendered sequence's last frames (session 11, fist helper).

For each of the last frames and each tip (thumb, index, middle, ring): whether each tracker found it
folded, its 2-D error in each view against the renderer's truth (px), where its 3-D point came from
(``source``: stereo / ray / hidden, and ``ray_view``: left / right / both), the stereo matcher's
verdict (``StereoPoint.reason``, the epipolar distance px, the score), the 3-D error and its depth
part (mm, left camera z), and the solved flexions against the truth (deg). It splits a failing
verdict into a 2-D error (a view off the tip), a 3-D solve on one ray where both views were right,
and a joint split with good 2-D, without reading the images.

    python -m handmimic.eval.diag /tmp/pool/CH_s3 [--last 3] [--config my.yaml]
"""
from __future__ import annotations

import math

JOINTS = ("index_mcp_fe", "index_pip_fe", "middle_mcp_fe", "middle_pip_fe", "ring_mcp_fe", "ring_pip_fe",
          "thumb_tm_fe", "thumb_mcp_fe")
TIPS = ("thumb", "index", "middle", "ring")


def run_with_reasons(seq_dir, config=None) -> tuple[list[dict], list[dict]]:
    """Run the default pipeline (or ``config``: a dict with tracker:/stereo:/ik: sections) over a
    sequence folder; returns (records, truth). Each record gets ``_x``: {"stereo": name -> [reason,
    epipolar px, score], "fl"/"fr": name -> folded in the left/right tracker} of its frame."""
    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline, PipelineConfig, run
    from handmimic.robot.description import RobotDescription
    from handmimic.robot.mapping import RobotMapper

    seq = Sequence.open(seq_dir)
    cfg = PipelineConfig.from_dict(config) if isinstance(config, dict) else config
    pipe = Pipeline(seq.rig, cfg, mapper=RobotMapper(RobotDescription.load("disthand")))
    extra: list[dict] = []
    match = pipe.matcher.match

    def wrapped(*a, **kw):
        res = match(*a, **kw)
        extra.append({"stereo": {n: [sp.reason, sp.epipolar_px, float(sp.score)] for n, sp in res.items()},
                      "fl": dict(getattr(pipe.left_tracker, "folded", None) or {}),
                      "fr": dict(getattr(pipe.right_tracker, "folded", None) or {})})
        return res

    pipe.matcher.match = wrapped

    class _Keep:
        def __init__(self):
            self.records = []

        def write(self, r):
            r.record["_x"] = extra[-1] if extra else None
            extra.clear()
            self.records.append(r.record)

        def close(self):
            pass

    keep = _Keep()
    run(seq.frames(), pipe, [keep], progress=False)
    return keep.records, seq.truth or []


def _d2(a, b):
    return None if a is None or b is None else math.hypot(a[0] - b[0], a[1] - b[1])


def frame_rows(record: dict, truth: dict) -> dict:
    """One frame's diagnosis: {"tips": name -> {fold, err_left, err_right, source, ray_view, stereo,
    err_mm, dz_mm}, "joints": name -> (solved, truth) deg}. ``record``: a track.jsonl record (with
    ``_x`` from :func:`run_with_reasons`, else no fold flags or stereo verdicts); ``truth``: the
    truth.jsonl record of the same frame."""
    x = record.get("_x") or {}
    tips = {}
    for n in TIPS:
        p = record["points"].get(n) or {}
        q = truth["points"].get(n) or {}
        e3 = dz = None
        if p.get("xyz") and q.get("xyz"):
            e3 = math.dist(p["xyz"], q["xyz"])
            dz = p["xyz"][2] - q["xyz"][2]
        tips[n] = {"fold": ("L" if (x.get("fl") or {}).get(n) else "-") + ("R" if (x.get("fr") or {}).get(n) else "-"),
                   "err_left": _d2(p.get("left"), q.get("left")), "err_right": _d2(p.get("right"), q.get("right")),
                   "source": p.get("source"), "ray_view": p.get("ray_view"),
                   "stereo": (x.get("stereo") or {}).get(n), "err_mm": e3, "dz_mm": dz}
    h, g = record.get("human") or {}, truth.get("human") or {}
    return {"tips": tips, "joints": {j: (h.get(j), g.get(j)) for j in JOINTS}}


def format_frame(frame: int, rows: dict) -> str:
    def f(v, w=5):
        return "-".rjust(w) if v is None else f"{v:{w}.1f}"

    out = [f" frame {frame}"]
    for n, t in rows["tips"].items():
        st = t["stereo"]
        st = "-" if st is None else f"{st[0] or 'ok'} epi {f(st[1], 4)} score {st[2]:.2f}"
        out.append(f"  {n:6s} fold {t['fold']} 2-D L {f(t['err_left'])} R {f(t['err_right'])} px  "
                   f"{(t['source'] or '-'):6s} {(t['ray_view'] or ''):5s} stereo {st:28s} "
                   f"3-D {f(t['err_mm'])} mm (z {f(t['dz_mm'])})")
    out.append("  joints (solved/truth) " + " ".join(
        f"{j[:-3]} {f(a, 3)}/{f(b, 3)}" for j, (a, b) in rows["joints"].items()))
    return "\n".join(out)


def main(argv=None) -> int:
    import argparse

    import yaml

    from handmimic.eval.metrics import final_verdict

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seq_dir")
    ap.add_argument("--last", type=int, default=1, help="how many of the last frames to print")
    ap.add_argument("--config", help="YAML with tracker:/stereo:/ik: sections")
    a = ap.parse_args(argv)
    cfg = yaml.safe_load(open(a.config)) if a.config else None
    records, truth = run_with_reasons(a.seq_dir, cfg)
    v = final_verdict(records, truth)
    print(f"{a.seq_dir}: {'PASS' if v.success else 'FAIL'} {'; '.join(v.reasons)}")
    by = {t["frame"]: t for t in truth}
    for r in records[-a.last:]:
        if r["frame"] in by:
            print(format_frame(r["frame"], frame_rows(r, by[r["frame"]])))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
