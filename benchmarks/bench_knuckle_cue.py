"""The knuckle cue's measurements (vision/fold_knuckle_cue.py, ``PipelineConfig.fold_knuckle_cue``).

  record POOL OUT LO-HI...   full runs of POOL's rendered fold movements (MOV_sSEED, main's defaults),
                             recorded for eval.ik_replay with, per frame, the cue's features of every
                             folded (finger, view) and the truth's s (the ray point's place along the
                             projected true DIP -> tip); verdicts to OUT/full.jsonl (resumable)
  fit OUT                    the logistic model (Newton, L2 1.0) on seeds 0-4's views; AUC, precision and
                             recall on them and on held-out seeds 20-39
  replay OUT WHO [LO-HI]     IK replays with ``IKConfig.fold_knuckle`` and ``knuckle_views`` set per frame by
                             WHO: "truth" (s < 0.4: the oracle) or a probability (the module's model,
                             p > WHO); won / lost against the full runs, by block (20-39 held-out)

Run with ``PYTHONPATH=src``; one process (the pools' renders are not made here: render them first, e.g.
``handmimic bench movements --keep POOL``).
"""
from __future__ import annotations

import copy
import json
import sys
import time
from pathlib import Path

import numpy as np

FOLD = "CH TIMR TIM TMR TIR TI TM TR IM IR MR".split()


def record(seq_dir) -> dict:
    """eval.ik_replay.record_sequence with the cue's features (Pipeline.knuckle_collect) kept per frame."""
    from handmimic.eval import ik_replay
    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline, PipelineConfig
    from handmimic.robot.description import RobotDescription
    from handmimic.robot.mapping import RobotMapper

    config = PipelineConfig.from_dict(None)
    seq = Sequence.open(seq_dir)
    pipe = Pipeline(seq.rig, config, mapper=RobotMapper(RobotDescription.load("disthand")))
    pipe.knuckle_collect = True
    frames: list = []
    try:
        with ik_replay._recording(pipe, frames):
            for fr in seq.frames():
                frames.append({"events": []})
                pipe.knuckle_feats = None
                frames[-1]["record"] = copy.deepcopy(pipe.process(fr).record)
                frames[-1]["knuckle"] = pipe.knuckle_feats
    finally:
        pipe.close()
    rec = {"seq_dir": str(seq_dir), "config": copy.deepcopy(config), "frames": frames}
    _labels(rec)
    return rec


def _labels(rec: dict) -> None:
    """frames[k]["knuckle_s"]: (finger, view) -> the ray point's place along the projected true DIP -> tip."""
    from handmimic.hand.model import HandModel, HandParams, HandPose
    from handmimic.io.sequence import Sequence

    seq = Sequence.open(rec["seq_dir"])
    meta = json.loads((Path(rec["seq_dir"]) / "meta.json").read_text())
    model = HandModel(HandParams.from_dict(meta["hand"]))
    truth = seq.truth
    for k, fr in enumerate(rec["frames"]):
        out = {}
        for (f, v) in fr.get("knuckle") or {}:
            uv = fr["record"]["points"][f][v]
            if uv is None:
                continue
            r = truth[k]
            pose = HandPose(np.array(r["pose"]["R"]), np.array(r["pose"]["t"]))
            c = seq.rig.project(model.chain(f, r["human"], pose), v)  # mcp pip dip tip
            d = c[3] - c[2]
            out[(f, v)] = float((np.asarray(uv) - c[2]) @ d / max(float(d @ d), 1e-9))
        fr["knuckle_s"] = out


def _data(out: Path, pred):
    from handmimic.eval import ik_replay
    from handmimic.vision.fold_knuckle_cue import NAMES

    X, y = [], []
    for pk in sorted(out.glob("*.pkl")):
        if not pred(int(pk.stem.rsplit("_s", 1)[1])):
            continue
        for fr in ik_replay.load(pk)["frames"]:
            ks = fr.get("knuckle_s") or {}
            for key, x in (fr.get("knuckle") or {}).items():
                if key in ks and len(x) == len(NAMES):
                    X.append(x)
                    y.append(ks[key] < 0.4)
    return np.array(X), np.array(y, float)


def _newton(X, y, lam=1.0, iterations=30):
    A = np.hstack([X, np.ones((len(X), 1))])
    w = np.zeros(A.shape[1])
    reg = np.r_[np.ones(len(w) - 1), 0.0]
    for _ in range(iterations):
        p = 1 / (1 + np.exp(-np.clip(A @ w, -50, 50)))
        H = (A * (p * (1 - p))[:, None]).T @ A + lam * np.diag(reg)
        w -= np.linalg.solve(H, A.T @ (p - y) + lam * reg * w)
    return w


def _report(tag, W, X, y):
    A = np.hstack([X, np.ones((len(X), 1))])
    p = 1 / (1 + np.exp(-np.clip(A @ W, -50, 50)))
    o = np.argsort(p)
    r = np.empty(len(p))
    r[o] = np.arange(1, len(p) + 1)
    n1 = y.sum()
    auc = (r[y == 1].sum() - n1 * (n1 + 1) / 2) / max(n1 * (len(y) - n1), 1)
    print(f"{tag}: {len(y)} views, {y.mean():.3f} on the DIP, AUC {auc:.3f}")
    for th in (0.3, 0.4, 0.5, 0.6, 0.7, 0.8):
        sel = p > th
        tp = (sel & (y == 1)).sum()
        print(f"  p > {th}: named {sel.sum()} precision {tp / max(sel.sum(), 1):.2f} recall {tp / max(n1, 1):.2f}")


def replay(rec: dict, views_of, ik: dict) -> list[dict]:
    """eval.ik_replay.replay with ``solver.knuckle_views = views_of(frame)`` before each solve."""
    from handmimic.eval import ik_replay

    return ik_replay.replay(rec, ik, before_solve=lambda solver, fr: setattr(solver, "knuckle_views", views_of(fr)))


def main(argv=None) -> int:
    from handmimic.eval import ik_replay

    a = list(sys.argv[1:] if argv is None else argv)
    cmd = a.pop(0)
    if cmd == "record":
        pool, out = Path(a[0]), Path(a[1])
        out.mkdir(parents=True, exist_ok=True)
        for lo, hi in (tuple(map(int, b.split("-"))) for b in a[2:]):
            for s in range(lo, hi + 1):
                for m in FOLD:
                    seq, pk = pool / f"{m}_s{s}", out / f"{m}_s{s}.pkl"
                    if pk.exists() or not (seq / "meta.json").exists():
                        continue
                    t = time.time()
                    rec = record(seq)
                    line = {"movement": m, "seed": s, **ik_replay.verdict([f["record"] for f in rec["frames"]], seq),
                            "t": time.time() - t}
                    ik_replay.save(rec, pk)
                    with open(out / "full.jsonl", "a") as f:
                        f.write(json.dumps(line) + "\n")
        return 0
    out = Path(a[0])
    if cmd == "fit":
        X, y = _data(out, lambda s: s <= 4)
        W = _newton(X, y)
        print("W", tuple(round(float(v), 3) for v in W))
        _report("tuning 0-4", W, X, y)
        Xh, yh = _data(out, lambda s: 20 <= s <= 39)
        if len(yh):
            _report("held-out 20-39", W, Xh, yh)
        return 0
    from handmimic.vision.fold_knuckle_cue import knuckle_views

    who = a[1]
    lo, hi = map(int, a[2].split("-")) if len(a) > 2 else (0, 10**6)
    if who == "truth":
        def views_of(fr):
            got: dict = {}
            for (f, v), s in (fr.get("knuckle_s") or {}).items():
                if s < 0.4:
                    got.setdefault(f, set()).add(v)
            return {f: frozenset(x) for f, x in got.items()}
    else:
        def views_of(fr):
            return knuckle_views(fr.get("knuckle") or {}, float(who))
    base = {}
    for line in open(out / "full.jsonl"):
        j = json.loads(line)
        base[(j["movement"], j["seed"])] = j
    res: dict = {}
    for pk in sorted(out.glob("*.pkl")):
        m, s = pk.stem.rsplit("_s", 1)
        s = int(s)
        if (m, s) not in base or not lo <= s <= hi:
            continue
        rec = ik_replay.load(pk)
        v = ik_replay.verdict(replay(rec, views_of, {"fold_knuckle": True}), rec["seq_dir"])
        g = res.setdefault("held-out" if 20 <= s <= 39 else "tuning", {"n": 0, "won": [], "lost": []})
        g["n"] += 1
        if v["success"] != base[(m, s)]["success"]:
            g["won" if v["success"] else "lost"].append(f"{m}_s{s}")
    for name, g in sorted(res.items()):
        print(f"{name}: {g['n']} sequences +{len(g['won'])} -{len(g['lost'])}  won: {' '.join(g['won'])}  "
              f"lost: {' '.join(g['lost'])}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
