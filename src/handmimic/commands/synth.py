"""`handmimic synth`: ground-truth synthetic sequences (DESIGN.md contract 4).

A thin shell over :func:`handmimic.synth.sequence.generate_sequence`.
"""

from __future__ import annotations

import re
from pathlib import Path

import click

from handmimic.errors import HandmimicError


def _size(value: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", str(value))
    if not m:
        raise HandmimicError(f"--size {value!r} is not WIDTHxHEIGHT, e.g. 640x480")
    w, h = int(m.group(1)), int(m.group(2))
    if w < 16 or h < 16 or w > 8192 or h > 8192:
        raise HandmimicError(f"--size {value!r} must be between 16x16 and 8192x8192")
    return w, h


@click.command("synth")
@click.option("--movement", "movement", required=True, metavar="NAME|all",
              help="One of OH T I M R TI TM TR IM IR MR TIM TIR IMR TMR TIMR CH; CAL, OUT, TOUR; or all (the 17).")
@click.option("--seed", default=0, show_default=True, type=int, help="Variation seed (hand, rig, timing).")
@click.option("--size", "size", default="640x480", show_default=True, metavar="WxH", help="Image size, px.")
@click.option("--noise", default=0.0, show_default=True, type=float, metavar="SIGMA", help="Gaussian noise, grey levels.")
@click.option("--blur", default=0.0, show_default=True, type=float, metavar="S", help="Gaussian blur sigma, px.")
@click.option("--distortion/--no-distortion", default=False, help="Seeded lens distortion in the rig.")
@click.option("--principal-offset/--no-principal-offset", default=False, help="Off-centre principal points.")
@click.option("--background", type=click.Choice(["dark", "wall"]), default="dark", show_default=True,
              help="Black background, or a plain grey wall.")
@click.option("--frames", type=int, default=None, metavar="N", help="Total frames per sequence (default: from the timing).")
@click.option("--fps", type=float, default=30.0, show_default=True, help="Frame rate written to meta.json, Hz.")
@click.option("--mono", is_flag=True, help="Left view only (a monocular rig).")
@click.option("--vary-look", is_flag=True, help="Seeded skin albedo, shading and light direction.")
@click.option("--antialias", type=click.IntRange(0, 16), default=4, show_default=True, metavar="N",
              help="Multisamples per pixel (0: aliased edges, about 2.5x faster).")
@click.option("--out", "out", required=True, type=click.Path(file_okay=False), metavar="DIR",
              help="Sequence folder (an existing sequence there is replaced); with --movement all, the folder that receives DIR/NAME_sSEED.")
@click.option("--progress/--no-progress", default=None, help="Progress bar (default: on a terminal).")
def command(movement, seed, size, noise, blur, distortion, principal_offset, background, frames, fps, mono,
            vary_look, antialias, out, progress):
    """Render ground-truth stereo sequences of the paper's standard movements.

    Writes rig.yaml, left/, right/, truth.jsonl and meta.json (DESIGN.md
    contracts 2 and 3) per movement.
    """
    from handmimic.synth.movements import MOVEMENTS, check_movement
    from handmimic.synth.sequence import generate_sequence

    wh = _size(size)
    if movement.strip().lower() == "all":
        names, root = list(MOVEMENTS), Path(out)
        targets = [(n, root / f"{n}_s{seed}") for n in names]
    else:
        targets = [(check_movement(movement), Path(out))]
    if frames is not None and frames < 1:
        raise HandmimicError(f"--frames must be positive, got {frames}")
    if fps <= 0:
        raise HandmimicError(f"--fps must be positive, got {fps}")
    for name, path in targets:
        p = generate_sequence(name, seed, path, size=wh, noise=noise, blur=blur, distortion=distortion,
                              principal_offset=principal_offset, background=background, frames=frames,
                              fps=fps, mono=mono, vary_look=vary_look,
                              antialias=antialias, progress=progress)
        click.echo(f"wrote {p}")
    return 0
