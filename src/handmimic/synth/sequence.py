"""Ground-truth sequence folders (DESIGN.md contracts 2 and 3) from the synthetic renderer.

:func:`generate_sequence` renders one movement (:mod:`handmimic.synth.movements`)
with :class:`~handmimic.synth.render.StereoRenderer` and writes, through
:class:`handmimic.io.sequence.SequenceWriter`:

* ``rig.yaml``: the seed's rig (:func:`make_rig`);
* ``left/``, ``right/``: grey PNG frames;
* ``truth.jsonl``: per frame, state ``tracking``, the five points of DESIGN.md
  plus ``little`` (``left``/``right`` px as ``rig.project`` gives them, with lens
  distortion when the rig has it; ``xyz`` mm in the left camera frame), every
  joint of the hand model (deg; the 16 human joints of DESIGN.md, ``thumb_tm_aa``
  and the little finger's), ``pose`` (palm -> left camera: ``R``, ``t`` mm) and
  ``visible`` (``{view: {point: bool}}``: whether that camera sees the point,
  i.e. no other part of the hand hides it);
* ``meta.json``: fps, movement, seed, generator ``handmimic-synth``, the hand
  parameters, the look and the sampled variation.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from handmimic.errors import HandmimicError
from handmimic.geometry.rig import Rig
from handmimic.hand.model import ALL_JOINTS, HandModel
from handmimic.synth.movements import Trajectory, _rng, check_movement, make_trajectory
from handmimic.synth.scene import Look

__all__ = ["generate_sequence", "make_rig", "truth_record", "BACKGROUNDS", "GENERATOR"]

GENERATOR = "handmimic-synth"
TRUTH_POINTS = ("thumb", "index", "middle", "ring", "wrist", "little")
BACKGROUNDS = {"dark": 0.0, "wall": 0.55}  # grey level of the plain wall behind the hand


def make_rig(size=(640, 480), baseline_mm: float = 100.0, seed: int = 0, distortion: bool = False,
             principal_offset: bool = False, hfov_deg: float = 60.0) -> Rig:
    """The synthetic rig: two parallel cameras ``baseline_mm`` apart (right at +x).

    distortion : seeded radial/tangential distortion per camera (k1 in -0.3..0.1,
        k2 in -0.05..0.05, |p| <= 1e-3), like cheap webcams.
    principal_offset : principal points moved off the image centre by up to
        4 % of the width / height, per camera.
    """
    w, h = (int(x) for x in size)
    if w < 16 or h < 16:
        raise HandmimicError(f"image size must be at least 16x16, got {w}x{h}")
    rng = _rng(seed, "lens")
    fx = w / 2.0 / np.tan(np.radians(hfov_deg / 2))
    Ks, Ds = [], []
    for _ in range(2):
        cx, cy = (w - 1) / 2.0, (h - 1) / 2.0
        if principal_offset:
            cx += float(rng.uniform(-0.04, 0.04)) * w
            cy += float(rng.uniform(-0.04, 0.04)) * h
        Ks.append(np.array([[fx, 0, cx], [0, fx, cy], [0, 0, 1.0]]))
        D = np.zeros(5)
        if distortion:
            D[:4] = [rng.uniform(-0.3, 0.1), rng.uniform(-0.05, 0.05), rng.uniform(-1e-3, 1e-3), rng.uniform(-1e-3, 1e-3)]
        Ds.append(D)
    T = np.array([-float(baseline_mm), 0.0, 0.0])
    return Rig(w, h, Ks[0], Ds[0], Ks[1], Ds[1], np.eye(3), T)


def truth_record(frame: int, t: float, rig: Rig, model: HandModel, joints: dict, pose,
                 visible: dict | None = None) -> dict:
    """One truth.jsonl record (contract 3) of a posture (joints deg, pose palm -> left camera).

    ``visible`` ({view: {point: bool}}, from :meth:`StereoRenderer.visibility`) is
    written as the record's ``visible`` key when given.
    """
    from handmimic.io.trackfile import make_record

    pts = model.points(joints, pose)
    xyz = np.stack([pts[p] for p in TRUTH_POINTS])
    left = rig.project(xyz, "left")
    right = rig.project(xyz, "right") if rig.is_stereo else [None] * len(xyz)
    points = {p: {"left": left[i], "right": right[i], "xyz": xyz[i]} for i, p in enumerate(TRUTH_POINTS)}
    human = {j: float(joints.get(j, 0.0)) for j in ALL_JOINTS}
    extra = {"pose": {"R": pose.R, "t": pose.t}}
    if visible is not None:
        extra["visible"] = visible
    return make_record(frame, t, "tracking", points, human, **extra)


def _kept(out: Path, meta: dict, frames: int) -> bool:
    """True when ``out`` holds a finished render whose meta.json is ``meta`` with ``frames``
    frames (SequenceWriter writes meta.json last, with the count it wrote)."""
    import json

    from handmimic.io.trackfile import to_jsonable

    try:
        old = json.loads((out / "meta.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    want = json.loads(json.dumps(to_jsonable({**meta, "frames": int(frames)})))
    return old == want and (out / "truth.jsonl").is_file()


def generate_sequence(movement: str | Trajectory, seed: int = 0, out_dir=None, size=(640, 480),
                      noise: float = 0.0, blur: float = 0.0, distortion: bool = False,
                      principal_offset: bool = False, background: str | float = "dark",
                      frames: int | None = None, fps: float = 30.0, look: Look | None = None,
                      vary_look: bool = False, mono: bool = False, antialias: int = 4,
                      progress: bool | None = None, overwrite: bool = True, reuse: bool = False) -> Path:
    """Render one movement into the sequence folder ``out_dir``; returns its path.

    Parameters
    ----------
    movement : a name of MOVEMENTS / EXTRA_MOVEMENTS, or a ready :class:`Trajectory`.
    seed : the variation (hand, rig, timing, look noise).
    size : (width, height) px.
    noise : Gaussian noise sigma, grey levels. blur : Gaussian blur sigma, px.
    distortion, principal_offset : lens distortion / off-centre principal points in the rig.
    background : "dark", "wall" or a grey level 0..1.
    frames : total frame count (default: from the movement's timing).
    look : full control of the shading (noise, blur and background still apply);
        ``vary_look`` draws a seeded skin/light variation instead.
    mono : write only the left view (a monocular rig).
    antialias : multisamples per pixel (0 or 4, see :class:`StereoRenderer`).
    progress : tqdm bar (default: when stderr is a terminal).
    reuse : when ``out_dir`` already holds a complete render of exactly these settings (its
        meta.json equals the one this call would write, frame count included, and truth.jsonl
        exists), return it without rendering again: how ``bench movements --keep`` reuses a
        kept pool. The check covers every input of the render but not the renderer's code.
    """
    import sys

    from tqdm import tqdm

    from handmimic.io.sequence import SequenceWriter
    from handmimic.synth.render import StereoRenderer

    if out_dir is None:
        raise HandmimicError("generate_sequence needs an output folder")
    traj = movement if isinstance(movement, Trajectory) else make_trajectory(
        check_movement(movement), seed, fps=fps, frames=frames)
    if isinstance(background, str):
        if background not in BACKGROUNDS:
            raise HandmimicError(f"unknown background {background!r}; choose {' or '.join(BACKGROUNDS)}")
        level = BACKGROUNDS[background]
    else:
        level = float(background)
    if noise < 0 or blur < 0:
        raise HandmimicError("--noise and --blur must be >= 0")
    base_look = look or (Look.varied(seed) if vary_look else Look(seed=int(seed)))
    lk = Look(**{**base_look.to_dict(), "background": level, "noise_sigma": float(noise),
                 "blur_sigma": float(blur), "seed": int(seed)})
    rig = make_rig(size, traj.baseline_mm, traj.seed, distortion, principal_offset)
    if mono:
        rig = rig.monocular()
    meta = {
        "fps": traj.fps, "movement": traj.name, "seed": traj.seed, "generator": GENERATOR,
        "size": [rig.width, rig.height], "stereo": rig.is_stereo, "distortion": bool(distortion),
        "principal_offset": bool(principal_offset), "background": background,
        "antialias": int(antialias), "hold_frames": traj.hold_frames, "variation": traj.info,
        "hand": traj.params.to_dict(), "look": lk.to_dict(),
    }
    out = Path(out_dir)
    if reuse and _kept(out, meta, len(traj)):
        return out
    model = HandModel(traj.params)
    show = sys.stderr.isatty() if progress is None else progress
    with StereoRenderer(rig, traj.params, lk, antialias=antialias) as r, SequenceWriter(out, rig, meta, overwrite=overwrite) as w:
        for i in tqdm(range(len(traj)), desc=f"{traj.name} s{traj.seed}", unit="frame", disable=not show, leave=False):
            j, p = traj.joints[i], traj.poses[i]
            left, right = r.render(j, p)
            vis = r.visibility({k: v for k, v in model.points(j, p).items()})
            w.add(left, right, truth_record(i, i / traj.fps, rig, model, j, p, vis))
    return out
