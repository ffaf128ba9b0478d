"""`handmimic calibrate stereo`: chessboard stereo calibration -> rig.yaml (DESIGN.md contract 1).

A thin shell over :func:`handmimic.geometry.calibration.calibrate_stereo`.
"""

from __future__ import annotations

import glob as _glob
from pathlib import Path

import click

from handmimic.errors import HandmimicError


def _expand(pattern: str, side: str) -> list[Path]:
    """Files matching ``pattern`` (a glob, or a folder: all its images), sorted."""
    p = Path(pattern).expanduser()
    if p.is_dir():
        from handmimic.io.images import list_images

        files = list_images(p)
    else:
        files = sorted(Path(f) for f in _glob.glob(str(p)) if Path(f).is_file())
    if not files:
        raise HandmimicError(f"--{side} {pattern!r} matches no image files")
    return files


def _board(ctx, param, value):
    from handmimic.geometry.calibration import parse_board

    try:
        return parse_board(value)
    except ValueError as e:
        raise click.BadParameter(str(e)) from None


@click.command("stereo")
@click.option("--left", "left", required=True, metavar="GLOB", help="Left camera images, e.g. 'calib/left*.jpg' (quote it) or a folder.")
@click.option("--right", "right", required=True, metavar="GLOB", help="Right camera images; paired with --left in sorted order.")
@click.option("--board", default="9x6", show_default=True, callback=_board, metavar="COLSxROWS", help="Inner corners of the chessboard.")
@click.option("--square", "square", default=25.0, show_default=True, type=click.FloatRange(min=0, min_open=True), metavar="MM", help="Side of one square, mm.")
@click.option("--out", "out", required=True, type=click.Path(dir_okay=False), metavar="RIG", help="Rig file to write (OpenCV YAML).")
@click.option("--progress/--no-progress", default=None, help="Progress bar while detecting corners (default: on a terminal).")
@click.argument("extra", nargs=-1, metavar="")
def stereo(left, right, board, square, out, progress, extra):
    """Calibrate a stereo rig from chessboard photo pairs and write RIG.

    Detects the board in every pair (sub-pixel corners), calibrates each camera,
    then the pair; pairs where the board is not found in both views are named
    and skipped. Refuses to write a rig from fewer than 5 good pairs.
    """
    from handmimic.geometry.calibration import calibrate_stereo

    if extra:  # an unquoted glob that the shell expanded into many file names
        raise click.UsageError(
            f"unexpected file names after the options ({extra[0]} ...): quote each glob so the shell "
            "does not expand it, e.g. --left 'calib/left*.jpg'"
        )
    lefts, rights = _expand(left, "left"), _expand(right, "right")
    result = calibrate_stereo(lefts, rights, board=board, square_mm=square, progress=progress)
    path = result.rig.save(out)
    click.echo(result.summary())
    click.echo(f"wrote {path}")
    return 0


command = stereo
