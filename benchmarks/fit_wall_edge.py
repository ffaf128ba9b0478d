"""Fit vision/wall_edge.py's coverage table (``src/handmimic/data/wall_edge_cov.npz``).

    python benchmarks/fit_wall_edge.py RENDER_DIR [--step 8] [--out src/handmimic/data/wall_edge_cov.npz]

Renders (or reuses, ``RENDER_DIR/truth_MOVE_sSEED.npz``) every ``--step``-th frame of seeds 60-76, one for
each movement (``SEEDS``; no pool uses them), with the walloff settings (vary-look, lens distortion, principal
offset). Each frame is rendered twice without noise: on the wall (grey 140) and on the dark panel. The
true coverage is ``1 - (wall - dark) / 140``. Then noise 8 is added (twice a frame), grey_wall makes its
masks with main's keys (noise_trim, ring_grow), and the true coverage of each edge band pixel is summed
per table cell (:func:`handmimic.vision.wall_edge.bins`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from handmimic.synth.movements import check_movement, make_trajectory
from handmimic.synth.render import StereoRenderer
from handmimic.synth.scene import Look
from handmimic.synth.sequence import BACKGROUNDS, make_rig
from handmimic.vision import fastwall, wall_edge
from handmimic.vision.segment import mask_box, wall_model_u8

WALL = 140.0
SEEDS = {"OH": 60, "T": 61, "I": 62, "M": 63, "R": 64, "TI": 65, "TM": 66, "IM": 67, "MR": 68, "TIM": 69,
         "CH": 70, "TIMR": 71, "TMR": 72, "IR": 73, "TIR": 74, "IMR": 75, "TR": 76}  # one seed a movement, no pool's


def render(movement: str, seed: int, step: int, out: Path) -> None:
    traj = make_trajectory(check_movement(movement), seed, fps=30.0, frames=None)
    res = {}
    for bg in ("wall", "dark"):
        lk = Look(**{**Look.varied(seed).to_dict(), "background": BACKGROUNDS[bg], "noise_sigma": 0.0,
                     "blur_sigma": 0.0, "seed": int(seed)})
        rig = make_rig((640, 480), traj.baseline_mm, traj.seed, True, True)
        imgs = []
        with StereoRenderer(rig, traj.params, lk, antialias=4) as r:
            for i in range(0, len(traj), step):
                left, right = r.render(traj.joints[i], traj.poses[i])
                imgs.append(np.stack([left, right]))
        res[bg] = np.stack(imgs)
    np.savez_compressed(out, wall=res["wall"], dark=res["dark"])


def accumulate(files, reps: int = 2, seed: int = 1):
    """The sums and counts of the true coverage per table cell over the renders ``files``."""
    shape = (int(2 * wall_edge.BAND / wall_edge.PHI_BIN), wall_edge.D_N, wall_edge.H_N)
    S, N = np.zeros(shape), np.zeros(shape)
    rng = np.random.default_rng(seed)
    for f in files:
        z = np.load(f)
        for fi in range(z["wall"].shape[0]):
            for v in range(2):
                Wn, Dn = z["wall"][fi, v], z["dark"][fi, v]
                at = 1.0 - (Wn.astype(np.float32) - Dn) / WALL
                if (at > 0.5).sum() < 100:
                    continue
                for _ in range(reps):
                    g = cv2.add(Wn, rng.normal(0, 8, Wn.shape).astype(np.float32), dtype=cv2.CV_8U)
                    _, mb, box = fastwall.flatten_grey(g, True, ring_grow=True)
                    if mb is None:
                        continue
                    m = np.zeros(g.shape, bool)
                    m[box] = mb
                    b = mask_box(m, int(wall_edge.BAND) + 8)
                    y0, y1, x0, x1 = b
                    W = wall_model_u8(g)[y0:y1, x0:x1].astype(np.float32)
                    d = g[y0:y1, x0:x1].astype(np.float32) - W
                    phi, band, hin = wall_edge.features(m[y0:y1, x0:x1], d)
                    idx = tuple(k[band] for k in wall_edge.bins(phi, d, hin))
                    np.add.at(S, idx, at[y0:y1, x0:x1][band])
                    np.add.at(N, idx, 1)
    return S, N


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("render_dir")
    ap.add_argument("--step", type=int, default=8)
    ap.add_argument("--out", default=str(wall_edge.TABLE))
    a = ap.parse_args()
    d = Path(a.render_dir)
    d.mkdir(parents=True, exist_ok=True)
    files = []
    for mv, seed in SEEDS.items():
        f = d / f"truth_{mv}_s{seed}.npz"
        if not f.is_file():
            render(mv, seed, a.step, f)
        files.append(f)
    S, N = accumulate(files)
    cov = wall_edge.make_table(S, N)
    np.savez_compressed(a.out, cov=cov, n=N.astype(np.int32))
    print(f"{a.out}: {int(np.isfinite(cov).sum())} cells known, {int(N.sum())} samples")


if __name__ == "__main__":
    main()
