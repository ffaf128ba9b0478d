"""Errors of a run against ground truth, and the measured success of DESIGN.md.

Both inputs are lists of contract-3 records (``track.jsonl`` and
``truth.jsonl``), matched by their ``frame`` number. The paper judged its
17-movement table by eye (§5); here a sequence **succeeds** when, on its last
frame, the state is not ``lost``, each of the four fingertips is within
``tip_mm`` (15 mm) of the truth in 3-D, and each of ``F_mcp_fe`` and
``F_pip_fe`` of index, middle and ring is within ``joint_deg`` (15 deg).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

TIPS = ("thumb", "index", "middle", "ring")
SCORED_JOINTS = tuple(f"{f}_{j}" for f in ("index", "middle", "ring") for j in ("mcp_fe", "pip_fe"))


def _point(rec: dict, name: str, key: str):
    p = (rec.get("points") or {}).get(name) or {}
    v = p.get(key)
    return None if v is None else np.asarray(v, dtype=float)


@dataclass
class SequenceErrors:
    """Per-sequence error samples (px, mm, deg) and the fraction of frames tracked."""

    px: list[float] = field(default_factory=list)   # 2-D fingertip errors, left view
    mm: list[float] = field(default_factory=list)   # 3-D fingertip errors (stereo and ray points)
    mm_stereo: list[float] = field(default_factory=list)  # of the stereo points only
    # of the tips the model placed: solved on one view's ray ("ray") or the hidden
    # thumb's posterior (hand/thumb_hidden.py, "hidden"); neither is a triangulated point
    mm_ray: list[float] = field(default_factory=list)
    deg: list[float] = field(default_factory=list)  # scored joint errors
    frames: int = 0
    tracked: int = 0

    @property
    def fraction_tracked(self) -> float:
        return self.tracked / self.frames if self.frames else 0.0


def sequence_errors(track: list[dict], truth: list[dict], points=TIPS,
                    joints=SCORED_JOINTS, skip_lost=True) -> SequenceErrors:
    """Every frame's errors: |left px - truth px|, |xyz - truth xyz| mm, |joint - truth| deg.

    A frame counts as tracked when its state is ``tracking`` and every one of
    ``points`` has a left-view point.
    """
    by_frame = {r["frame"]: r for r in truth}
    out = SequenceErrors()
    for rec in track:
        gt = by_frame.get(rec.get("frame"))
        if gt is None:
            continue
        out.frames += 1
        if rec.get("state") == "lost" and skip_lost:
            continue
        ok = rec.get("state") == "tracking"
        for name in points:
            uv, uv_gt = _point(rec, name, "left"), _point(gt, name, "left")
            if uv is None:
                ok = False
            elif uv_gt is not None:
                out.px.append(float(np.linalg.norm(uv - uv_gt)))
            x, x_gt = _point(rec, name, "xyz"), _point(gt, name, "xyz")
            if x is not None and x_gt is not None:
                err = float(np.linalg.norm(x - x_gt))
                out.mm.append(err)
                src = ((rec.get("points") or {}).get(name) or {}).get("source", "stereo")
                (out.mm_stereo if src == "stereo" else out.mm_ray).append(err)
        hum, hum_gt = rec.get("human") or {}, gt.get("human") or {}
        for j in joints:
            if hum.get(j) is not None and hum_gt.get(j) is not None:
                out.deg.append(abs(float(hum[j]) - float(hum_gt[j])))
        out.tracked += int(ok)
    return out


@dataclass
class Verdict:
    """The measured success of one sequence (DESIGN.md) and why it failed."""

    success: bool
    reasons: list[str]
    tip_mm: dict[str, float | None]
    joint_deg: dict[str, float | None]


def final_verdict(track: list[dict], truth: list[dict], tip_mm: float = 15.0,
                  joint_deg: float = 15.0) -> Verdict:
    """Success on the last frame, by DESIGN.md's criterion."""
    if not track:
        return Verdict(False, ["no frames tracked"], {}, {})
    last = track[-1]
    by_frame = {r["frame"]: r for r in truth}
    gt = by_frame.get(last.get("frame"))
    if gt is None:
        return Verdict(False, [f"no truth for frame {last.get('frame')}"], {}, {})
    reasons = []
    if last.get("state") == "lost":
        reasons.append("state lost on the last frame")
    tips = {}
    for name in TIPS:
        x, x_gt = _point(last, name, "xyz"), _point(gt, name, "xyz")
        tips[name] = None if x is None or x_gt is None else float(np.linalg.norm(x - x_gt))
        if tips[name] is None:
            reasons.append(f"{name}: no 3-D point")
        elif tips[name] > tip_mm:
            reasons.append(f"{name}: {tips[name]:.1f} mm off")
    jerr = {}
    hum, hum_gt = last.get("human") or {}, gt.get("human") or {}
    for j in SCORED_JOINTS:
        if hum.get(j) is None or hum_gt.get(j) is None:
            jerr[j] = None
            reasons.append(f"{j}: not solved")
        else:
            jerr[j] = abs(float(hum[j]) - float(hum_gt[j]))
            if jerr[j] > joint_deg:
                reasons.append(f"{j}: {jerr[j]:.1f} deg off")
    return Verdict(not reasons, reasons, tips, jerr)


def summarize(values, qs=(50, 95)) -> dict[str, float | None]:
    """Median/percentiles of a sample (None when empty)."""
    v = np.asarray(list(values), dtype=float)
    if v.size == 0:
        return {f"p{q}": None for q in qs}
    return {f"p{q}": float(np.percentile(v, q)) for q in qs}
