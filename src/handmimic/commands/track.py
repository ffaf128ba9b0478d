"""`handmimic track`: the main job (DESIGN.md contract 4).

    handmimic track --left SRC --right SRC --rig RIG [--hand HAND] [--robot tcp://H:P] --out DIR
    handmimic track --seq SEQ --out DIR           (a sequence folder, contract 2)
    handmimic track --mono --left SRC --out DIR   (one camera, §5)

SRC is an image folder, a video file or ``cam:N``. A live run goes on until
Ctrl-C and then shuts down cleanly, flushing every output.
"""

from __future__ import annotations

from pathlib import Path

import click

from handmimic.errors import HandmimicError
from handmimic.speed_presets import SPEED_HELP, SPEEDS, with_speed


def _load_config(path: str | None) -> dict | None:
    if path is None:
        return None
    from handmimic.config import read_yaml

    p = Path(path)
    d = read_yaml(p, "config file") or {}
    if not isinstance(d, dict):
        raise HandmimicError(f"config file {p} must hold a mapping (tracker:, stereo:, ik:, ...)")
    from handmimic.pipeline import PIPELINE_KEYS

    if d and not set(d) & PIPELINE_KEYS:
        d = {"tracker": d}  # a file of tracker settings alone
    return d


@click.command("track")
@click.option("--left", help="left view: an image folder, a video file or cam:N")
@click.option("--right", help="right view: an image folder, a video file or cam:N")
@click.option("--rig", type=click.Path(dir_okay=False), help="rig.yaml (from `handmimic calibrate stereo`)")
@click.option("--seq", type=click.Path(file_okay=False), help="a sequence folder (short for --left/--right/--rig)")
@click.option("--hand", type=click.Path(dir_okay=False),
              help="hand.yaml (from `handmimic calibrate hand`); default: calibrate from the first open-hand frames")
@click.option("--robot", help="send robot commands to tcp://HOST:PORT (`handmimic sim` or a controller)")
@click.option("--token", help="the robot server's token, if it was started with one")
@click.option("--mono", is_flag=True, help="one camera: joint angles from length ratios (§5), less precise")
@click.option("--out", required=True, type=click.Path(file_okay=False), help="output folder")
@click.option("--video/--no-video", default=True, show_default=True, help="write the annotated video")
@click.option("--preview", is_flag=True, help="show a live window (needs a display)")
@click.option("--config", type=click.Path(dir_okay=False),
              help="YAML overriding settings: tracker:, stereo:, ik: (or tracker keys alone)")
@click.option("--method", type=click.Choice(["paper", "refined"]),
              help="fingertip extraction: the paper's as written, or refined (default)")
@click.option("--speed", "speed_preset", type=click.Choice(SPEEDS), default=None, help=SPEED_HELP)
@click.option("--max-frames", type=click.IntRange(1), help="stop after this many frames")
@click.option("--quiet", is_flag=True, help="no progress bar")
def command(left, right, rig, seq, hand, robot, token, mono, out, video, preview, config, method,
            speed_preset, max_frames, quiet):
    """Track the hand, reconstruct it, solve its joints and drive the robot.

    Writes OUT/track.jsonl (one line per frame, flushed as it goes), the
    annotated video OUT/track.mp4, joint plots and OUT/report.html.
    """
    from handmimic.runner import track

    cfg = with_speed(_load_config(config), speed_preset) or {}
    if method:
        cfg = {**cfg, "tracker": {**(cfg.get("tracker") or {}), "method": method}}
    res = track(out, left=left, right=right, seq=seq, rig=rig, hand=hand, robot=robot, token=token,
                mono=mono, video=video, preview=preview, config=cfg or None,
                progress=not quiet, max_frames=max_frames)
    s = res.summary
    click.echo(f"{s['frames']} frames ({s['mode']}), {s['fraction_tracked']:.1%} tracked, "
               f"{s['lost']} lost, {s['skipped_frames']} skipped, {s['fps']:.0f} frames/s"
               + ("  (interrupted)" if s["interrupted"] else ""))
    click.echo(f"outputs in {res.out_dir}: " + ", ".join(p.name for p in res.files.values()))
