"""`handmimic track`: the fingertip tracker of paper §3.1-3.2 on one view (``--mono``).

    handmimic track --mono --left SRC [--rig RIG] --out DIR [--video] [--config YAML]
    handmimic track --mono --seq SEQ --out DIR [--video]

SRC is a video file, an image folder or ``cam:N``; SEQ a sequence folder
(contract 2), of which the left view is tracked. Writes DIR/track.jsonl
(contract 3: per frame the state and each point's ``left`` px) and, with
``--video``, DIR/track.mp4 with the windows, candidates, points and state drawn.
The stereo options are added around this by the pipeline.
"""

from __future__ import annotations

from pathlib import Path

import click

from handmimic.errors import HandmimicError


def run_mono(left: str | None, seq: str | None, out: str, rig: str | None = None, video: bool = False,
             config: str | None = None, method: str | None = None) -> dict:
    """The ``--mono`` job; returns :func:`handmimic.vision.mono.track_frames`'s summary."""
    from handmimic.vision.mono import colour_frames, track_frames
    from handmimic.vision.tracker import TrackerConfig

    if (left is None) == (seq is None):
        raise HandmimicError("give either --left SRC or --seq SEQ (not both) with --mono")
    cfg = TrackerConfig.from_yaml(config) if config else TrackerConfig()
    if method:
        cfg = TrackerConfig.from_dict({**cfg.to_dict(), "method": method})
    size = None
    if rig:
        from handmimic.geometry.rig import Rig

        size = Rig.load(rig).size
    if seq is not None:
        sp = Path(seq)
        if not sp.is_dir():
            raise HandmimicError(f"sequence folder {sp} not found")
        from handmimic.io.sequence import Sequence

        s = Sequence.open(sp)  # validates the folder (rig, sizes, meta)
        fps = s.fps
        size = size or (s.rig.size if s.rig is not None else None)
        s.close()
        src = sp / "left" if (sp / "left").is_dir() else sp / "left.mp4"
        frames, _ = colour_frames(src, fps)
    else:
        frames, fps = colour_frames(left)
    if size is not None:
        frames = _check_size(frames, size)
    return track_frames(frames, out, cfg, video=video, fps=fps)


def _check_size(frames, size):
    for i, t, img in frames:
        if (img.shape[1], img.shape[0]) != tuple(size):
            raise HandmimicError(f"frame {i} is {img.shape[1]}x{img.shape[0]} but the rig says {size[0]}x{size[1]}")
        yield i, t, img


@click.command("track")
@click.option("--mono", is_flag=True, help="One view: track the left source only (the stereo stage is not used).")
@click.option("--left", "left", metavar="SRC", help="Left view: a video file, an image folder or cam:N.")
@click.option("--seq", "seq", metavar="SEQ", help="A sequence folder (contract 2); its left view is tracked.")
@click.option("--rig", "rig", metavar="RIG", help="rig.yaml; with --mono only its image size is checked.")
@click.option("--out", "out", metavar="DIR", required=True, help="Output folder for track.jsonl (and track.mp4).")
@click.option("--video", is_flag=True, help="Also write DIR/track.mp4, the annotated frames.")
@click.option("--config", "config", metavar="YAML", help="Tracker settings (TrackerConfig keys, or under tracker:).")
@click.option("--method", type=click.Choice(["paper", "refined"]), help="Override the config's extraction variant.")
def command(mono, left, seq, rig, out, video, config, method):
    """Track the thumb, index, middle, ring fingertips and the wrist (paper §3.1-3.2)."""
    if not mono:
        raise HandmimicError("only `handmimic track --mono` is available so far (the stereo stage is not wired yet)")
    s = run_mono(left, seq, out, rig=rig, video=video, config=config, method=method)
    click.echo(f"tracked {s['tracked']:.1%} of {s['frames']} frames (tips measured {s['measured']:.1%}, "
               f"{s['ms_per_frame']:.2f} ms/frame); wrote {Path(s['out']) / 'track.jsonl'}"
               + (f" and {Path(s['out']) / 'track.mp4'}" if video else ""))
    return 0
