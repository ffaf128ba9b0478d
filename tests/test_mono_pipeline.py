"""`handmimic track --mono` with `mono_method: ray`: the ray-solved tips are recorded (source "ray")."""

import json
import math

import cv2
import numpy as np

from handmimic.cli import main
from handmimic.hand.model import LIMITS
from handmimic.vision.constructed import hand_image


def _frames(tmp_path, n=12):
    d = tmp_path / "frames"
    d.mkdir()
    for k in range(n):
        img, _ = hand_image(palm=(300 + 2 * k, 300), noise=2.0, rng=np.random.default_rng(k))
        cv2.imwrite(str(d / f"{k:06d}.png"), img)
    return d


def test_track_mono_ray_records_ray_tips_and_the_paper_records_none(tmp_path, capsys):
    d = _frames(tmp_path)
    for method in ("ray", "paper"):
        cfg = tmp_path / f"{method}.yaml"
        cfg.write_text(f"mono_method: {method}\n")
        out = tmp_path / method
        assert main(["track", "--mono", "--left", str(d), "--config", str(cfg), "--out", str(out)]) == 0
        recs = [json.loads(line) for line in (out / "track.jsonl").read_text().splitlines()]
        solved = [r for r in recs if r["human"] is not None]
        assert solved, "the hand was never calibrated"
        for r in solved:
            for k, v in r["human"].items():
                assert math.isfinite(v) and LIMITS[k][0] - 1e-6 <= v <= LIMITS[k][1] + 1e-6
        ray = [(r, p) for r in solved for p in ("index", "middle", "ring") if r["points"][p].get("source") == "ray"]
        if method == "ray":
            assert ray
            for r, p in ray:
                assert r["points"][p]["ray_view"] == "left" and len(r["points"][p]["xyz"]) == 3
                assert r["points"][p]["xyz"][2] > 0
        else:
            assert not ray and all(r["points"][p]["xyz"] is None for r in recs for p in r["points"])
    bad = tmp_path / "bad.yaml"
    bad.write_text("mono_method: rays\n")
    assert main(["track", "--mono", "--left", str(d), "--config", str(bad), "--out", str(tmp_path / "o")]) == 1
    assert "mono_method" in capsys.readouterr().err
