"""`handmimic bench movements`: the paper's 17-movement table, measured (§5, fig. 6 table).

For each of the 17 standard movements, N seeded synthetic stereo sequences are
rendered (each with its own hand size, distance, baseline, drift and speed),
run through the whole pipeline, and judged on their last frame by DESIGN.md's
criterion (:func:`handmimic.eval.metrics.final_verdict`) instead of by eye. The
paper's percentages are printed beside ours. Sequences run across processes.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import shutil
import tempfile
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from handmimic.eval.metrics import final_verdict, sequence_errors, summarize

MOVEMENTS = ("OH", "T", "I", "M", "R", "TI", "TM", "TR", "IM", "IR", "MR",
             "TIM", "TIR", "IMR", "TMR", "TIMR", "CH")


def paper_success(movement: str) -> int:
    """The paper's percentage of success for a movement (its fig. 6 table)."""
    if movement == "OH":
        return 100
    if movement == "CH":
        return 73
    return {1: {"T": 89, "I": 92, "M": 91, "R": 90}.get(movement, 0), 2: 85, 3: 80, 4: 74}[len(movement)]


class RecordKeeper:
    """A sink that keeps every frame's record (contract 3's dict) in memory, in order."""

    def __init__(self):
        self.records = []

    def write(self, r):
        self.records.append(r.record)

    def close(self):
        pass


def run_sequence_dir(seq_dir, config=None, hand=None) -> tuple[list[dict], dict]:
    """Run the pipeline over a sequence folder; returns (records, summary dict).

    config : a PipelineConfig, or a dict of settings (tracker:, stereo:, ik:).
    """
    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline, PipelineConfig, run

    if isinstance(config, dict):
        config = PipelineConfig.from_dict(config)
    from handmimic.robot.description import RobotDescription
    from handmimic.robot.mapping import RobotMapper

    seq = Sequence.open(seq_dir)
    pipe = Pipeline(seq.rig, config, hand=hand, mapper=RobotMapper(RobotDescription.load("disthand")))

    keep = RecordKeeper()
    summary = run(seq.frames(), pipe, [keep], progress=False)
    return keep.records, summary.as_dict()


def evaluate_sequence(seq_dir, config=None) -> dict:
    """One sequence's verdict and error samples."""
    from handmimic.io.sequence import Sequence

    truth = Sequence.open(seq_dir).truth or []
    records, summ = run_sequence_dir(seq_dir, config)
    v = final_verdict(records, truth)
    e = sequence_errors(records, truth)
    return {"success": v.success, "reasons": v.reasons, "px": e.px, "mm": e.mm, "deg": e.deg,
            "mm_stereo": e.mm_stereo, "mm_ray": e.mm_ray,
            "fraction_tracked": e.fraction_tracked, "fps": summ["fps"]}


RENDER_KEYS = ("blur", "distortion", "principal_offset", "background", "vary_look")


def _job(movement: str, seed: int, size, noise: float, tmp: str, keep: bool, config=None,
         render: dict | None = None) -> dict:
    import cv2

    from handmimic.synth.sequence import generate_sequence

    cv2.setNumThreads(1)
    out = Path(tmp) / f"{movement}_s{seed}"
    seq = generate_sequence(movement, seed, out, size=size, noise=noise, progress=False, reuse=keep,
                            **(render or {}))
    try:
        r = evaluate_sequence(seq, config)
    finally:
        if not keep:
            shutil.rmtree(out, ignore_errors=True)
    r.update(movement=movement, seed=seed)
    return r


def bench_movements(sequences: int = 20, workers: int | None = None, size=(640, 480),
                    noise: float = 0.0, seed0: int = 0, movements=MOVEMENTS, progress: bool = True,
                    keep_dir: str | None = None, config: dict | None = None,
                    render: dict | None = None, jsonl: str | None = None) -> dict:
    """The table: success rate per movement over ``sequences`` seeds, and median errors.

    ``render``: more variation of the rendered sequences, keys of
    :func:`~handmimic.synth.sequence.generate_sequence` among ``RENDER_KEYS``
    (``blur``, ``distortion``, ``principal_offset``, ``background``, ``vary_look``):
    the table off the project's default renderer settings.

    ``keep_dir``: the rendered sequences are kept there (``NAME_sSEED``) for later runs of
    :func:`evaluate_sequence`; a sequence already kept there with the same render settings is
    reused instead of rendered again (``generate_sequence(reuse=True)``). ``jsonl``: one JSON line per sequence (movement, seed, success,
    reasons, median px / mm / deg, fraction tracked) written and flushed as each one finishes,
    the per-sequence verdicts two trees are compared by."""
    from tqdm import tqdm

    render = {k: v for k, v in (render or {}).items() if v}
    bad = sorted(set(render) - set(RENDER_KEYS))
    if bad:
        raise ValueError(f"unknown render setting {bad[0]!r}; choose from {', '.join(RENDER_KEYS)}")

    workers = workers or max(1, (os.cpu_count() or 1))
    jobs = [(m, seed0 + k) for m in movements for k in range(sequences)]
    results: list[dict] = []
    tmp = keep_dir or tempfile.mkdtemp(prefix="handmimic-bench-")
    lines = open(jsonl, "w") if jsonl else None

    def done(r: dict) -> None:
        results.append(r)
        if lines is not None:
            med = {k: summarize(r[k])["p50"] for k in ("px", "mm", "deg")}
            lines.write(json.dumps({"movement": r["movement"], "seed": r["seed"], "success": bool(r["success"]),
                                    "reasons": r["reasons"], "median_px": med["px"], "median_mm": med["mm"],
                                    "median_deg": med["deg"], "fraction_tracked": r["fraction_tracked"]}) + "\n")
            lines.flush()

    try:
        if workers == 1:
            for m, s in tqdm(jobs, disable=not progress, unit="seq"):
                done(_job(m, s, size, noise, tmp, keep_dir is not None, config, render))
        else:
            ctx = mp.get_context("spawn")
            with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as ex:
                futs = [ex.submit(_job, m, s, size, noise, tmp, keep_dir is not None, config, render)
                        for m, s in jobs]
                for f in tqdm(as_completed(futs), total=len(futs), disable=not progress, unit="seq"):
                    done(f.result())
    finally:
        if lines is not None:
            lines.close()
        if keep_dir is None:
            shutil.rmtree(tmp, ignore_errors=True)
    rows = []
    for m in movements:
        rs = [r for r in results if r["movement"] == m]
        px = summarize(x for r in rs for x in r["px"])
        mm = summarize(x for r in rs for x in r["mm"])
        deg = summarize(x for r in rs for x in r["deg"])
        mm_st = summarize(x for r in rs for x in r.get("mm_stereo", ()))
        n_ray = sum(len(r.get("mm_ray", ())) for r in rs)
        rows.append({
            "movement": m, "sequences": len(rs),
            "success": float(np.mean([r["success"] for r in rs])) if rs else 0.0,
            "paper": paper_success(m) / 100.0,
            "median_px": px["p50"], "median_mm": mm["p50"], "median_deg": deg["p50"],
            "p95_px": px["p95"], "p95_mm": mm["p95"], "p95_deg": deg["p95"],
            "median_mm_stereo": mm_st["p50"], "p95_mm_stereo": mm_st["p95"],
            "ray_fraction": n_ray / max(1, sum(len(r["mm"]) for r in rs)),
            "fraction_tracked": float(np.mean([r["fraction_tracked"] for r in rs])) if rs else 0.0,
            "failures": [f"seed {r['seed']}: {'; '.join(r['reasons'])}" for r in rs if not r["success"]],
            "failing_parts": _failing_parts(rs),
        })
    return {"size": f"{size[0]}x{size[1]}", "noise": noise, "render": render, "sequences": sequences, "rows": rows,
            "overall_success": float(np.mean([r["success"] for r in results])) if results else 0.0}


def _failing_parts(rs: list[dict]) -> dict[str, int]:
    """How many sequences failed on each tip / joint / the state, most frequent first
    (a reason reads ``"<part>: ..."``, or ``"state lost on the last frame"``)."""
    counts: dict[str, int] = {}
    for r in rs:
        for part in {("state" if why.startswith("state") else why.split(":")[0]) for why in r["reasons"]}:
            counts[part] = counts.get(part, 0) + 1
    return dict(sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))


def _f(v, fmt="{:.2f}"):
    return "-" if v is None else fmt.format(v)


def _parts(row: dict, top: int = 4) -> str:
    parts = list((row.get("failing_parts") or {}).items())
    return ", ".join(f"{k} {n}" for k, n in parts[:top]) + (" ..." if len(parts) > top else "")


def format_movements(res: dict) -> str:
    lines = [f"17 standard movements, {res['sequences']} sequences each, {res['size']} stereo, "
             f"noise sigma {res['noise']}"
             + "".join(f", {k} {v}" for k, v in (res.get("render") or {}).items()),
             "",
             "| movement | success | paper | median px | median mm | median deg | p95 mm | p95 mm stereo "
             "| model pts | tracked | fails on |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for r in res["rows"]:
        lines.append(f"| {r['movement']} | {r['success']:.0%} | {r['paper']:.0%} | {_f(r['median_px'])} | "
                     f"{_f(r['median_mm'])} | {_f(r['median_deg'])} | {_f(r['p95_mm'])} | "
                     f"{_f(r.get('p95_mm_stereo'))} | {r.get('ray_fraction', 0.0):.0%} | "
                     f"{r['fraction_tracked']:.1%} | {_parts(r)} |")
    lines.append(f"\noverall success: {res['overall_success']:.1%}")
    fails = [(r["movement"], f) for r in res["rows"] for f in r["failures"][:5]]
    if fails:
        lines.append("\nfailures (at most 5 per movement; all of them in the JSON):")
        lines += [f"- {m} {f}" for m, f in fails]
    return "\n".join(lines)
