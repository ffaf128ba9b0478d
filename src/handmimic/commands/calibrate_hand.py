"""`handmimic calibrate hand --seq SEQ --out hand.yaml`: the user's hand model (§4.1).

A thin shell over :func:`handmimic.hand.calibration.calibrate_hand_from_sequence`:
tracks the initial pose (and the calibration motion, if the sequence has one)
in both views, triangulates, fits the hand, writes hand.yaml and a picture of
the fitted model over the first left frame (``--picture``, default beside
hand.yaml as ``<name>.png``).
"""

from __future__ import annotations

from pathlib import Path

import click

from handmimic.errors import HandmimicError


@click.command("hand")
@click.option("--seq", "seq_path", required=True, type=click.Path(path_type=Path),
              help="Sequence folder (rig.yaml, left/, right/) that starts with the initial pose.")
@click.option("--out", "out_path", required=True, type=click.Path(path_type=Path), help="hand.yaml to write.")
@click.option("--side", type=click.Choice(["auto", "right", "left"]), default="auto", show_default=True,
              help="Which hand (auto: from where the thumb is).")
@click.option("--initial-frames", type=click.IntRange(1, 1000), default=10, show_default=True,
              help="Frames of the still initial pose at the start.")
@click.option("--frames", "max_frames", type=click.IntRange(1), default=None,
              help="Use at most this many frames (default: all: the initial pose and any calibration motion).")
@click.option("--truth", is_flag=True, help="Use truth.jsonl's 3-D points instead of tracking (synthetic sequences).")
@click.option("--picture", type=click.Path(path_type=Path), default=None,
              help="Picture of the fitted model over the first frame (default: OUT with .png).")
def hand(seq_path: Path, out_path: Path, side: str, initial_frames: int, max_frames: int | None, truth: bool,
         picture: Path | None):
    """Calibrate the user's hand model from an initial-pose sequence and write hand.yaml."""
    import cv2

    from handmimic.hand.calibration import calibrate_hand_from_sequence, draw_calibration
    from handmimic.io.sequence import Sequence

    if not seq_path.exists():
        raise HandmimicError(f"sequence folder {seq_path} does not exist")
    seq = Sequence.open(seq_path)
    if seq.rig is None:
        raise HandmimicError(f"sequence {seq_path} has no rig.yaml; calibrate the rig first "
                             f"(`handmimic calibrate stereo`)")
    cal = calibrate_hand_from_sequence(seq, use_truth=truth, n_initial=initial_frames,
                                       side=None if side == "auto" else side, max_frames=max_frames)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    cal.save(out_path)
    pic = picture or out_path.with_suffix(".png")
    first = seq.frame(0)
    img = draw_calibration(first.left, cal, seq.rig, "left")
    if not cv2.imwrite(str(pic), img):
        raise HandmimicError(f"cannot write the picture {pic}; check that its folder exists and is writable")
    lengths = ", ".join(f"{f} {sum(cal.params.fingers[f].lengths):.0f}" for f in ("thumb", "index", "middle", "ring"))
    click.echo(f"{cal.side} hand, {cal.scale:.2f} x the default size, initial-pose fit rms {cal.rms_mm:.1f} mm"
               + (f", motion residual {cal.motion_residual_mm:.1f} mm" if cal.motion_residual_mm is not None else ""))
    click.echo(f"finger lengths (mm): {lengths}")
    click.echo(f"wrote {out_path} and {pic}")
