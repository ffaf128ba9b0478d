"""`handmimic bench movements|speed`: the paper's table, measured, and the speed figures."""

from __future__ import annotations

import json
from pathlib import Path

import click

from handmimic.errors import HandmimicError
from handmimic.speed_presets import SPEED_HELP, SPEEDS, with_speed


def _size(value: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in value.lower().split("x"))
        if w < 64 or h < 48:
            raise ValueError
        return w, h
    except ValueError:
        raise click.BadParameter(f"{value!r} is not a size like 640x480") from None


@click.group("bench")
def command():
    """The paper's 17-movement table (measured) and the speed figures."""


@command.command("movements")
@click.option("--sequences", default=20, show_default=True, type=click.IntRange(1, 1000),
              help="seeded sequences per movement")
@click.option("--workers", default=None, type=click.IntRange(1, 64),
              help="processes (default: one per core)")
@click.option("--size", default="640x480", show_default=True, help="image size WxH")
@click.option("--noise", default=0.0, show_default=True, type=click.FloatRange(0, 64),
              help="Gaussian pixel noise sigma")
@click.option("--blur", default=0.0, show_default=True, type=click.FloatRange(0, 20),
              help="Gaussian blur sigma of the rendered frames, px")
@click.option("--distortion", is_flag=True, help="rigs with lens distortion")
@click.option("--principal-offset", is_flag=True, help="rigs with off-centre principal points")
@click.option("--background", default="dark", show_default=True, type=click.Choice(["dark", "wall"]),
              help="the paper's dark panel, or a plain lit wall behind the hand")
@click.option("--vary-look", is_flag=True, help="a seeded variation of the skin and the light per sequence")
@click.option("--seed", default=0, show_default=True, type=int, help="first seed")
@click.option("--movement", "movements", multiple=True,
              help="only these movements (repeatable; default all 17)")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object instead of the table")
@click.option("--out", type=click.Path(dir_okay=False), help="also write the table (.md) and JSON (.json) here")
@click.option("--config", type=click.Path(dir_okay=False),
              help="YAML overriding settings: tracker:, stereo:, ik: (as for `track`)")
@click.option("--keep", "keep", type=click.Path(file_okay=False),
              help="keep the rendered sequences in this folder (NAME_sSEED), for later runs; "
                   "one already there with the same render settings is reused, not rendered again")
@click.option("--jsonl", type=click.Path(dir_okay=False),
              help="write one JSON line per sequence (movement, seed, success, reasons, medians) as each finishes")
@click.option("--speed", "speed_preset", type=click.Choice(SPEEDS), default=None,
              help=SPEED_HELP)
def movements(sequences, workers, size, noise, blur, distortion, principal_offset, background, vary_look,
              seed, movements, as_json, out, config, keep, jsonl, speed_preset):
    """The 17 standard movements x N sequences: success by DESIGN.md's measured
    criterion beside the paper's percentages, and the median px, mm, deg errors."""
    from handmimic.eval.movements import MOVEMENTS, bench_movements, format_movements

    bad = [m for m in movements if m not in MOVEMENTS]
    if bad:
        raise HandmimicError(f"unknown movement {bad[0]!r}; choose from {', '.join(MOVEMENTS)}")
    from handmimic.commands.track import _load_config
    from handmimic.pipeline import PipelineConfig

    cfg = with_speed(_load_config(config), speed_preset)
    PipelineConfig.from_dict(cfg)  # bad settings: one line now, not in every worker
    for path, what in ((keep, "--keep folder"), (jsonl and str(Path(jsonl).parent), "--jsonl file's folder")):
        if path:
            try:
                Path(path).mkdir(parents=True, exist_ok=True)
            except OSError as e:
                raise HandmimicError(f"cannot create the {what} {path}: {e.strerror}") from None
    res = bench_movements(sequences=sequences, workers=workers, size=_size(size), noise=noise,
                          keep_dir=keep, jsonl=jsonl, seed0=seed, movements=tuple(movements) or MOVEMENTS, progress=not as_json,
                          config=cfg, render={"blur": blur, "distortion": distortion,
                                              "principal_offset": principal_offset,
                                              "background": background if background != "dark" else None,
                                              "vary_look": vary_look})
    table = format_movements(res)
    if out:
        p = Path(out)
        p.with_suffix(".md").write_text(table + "\n")
        p.with_suffix(".json").write_text(json.dumps(res, indent=1))
    click.echo(json.dumps(res) if as_json else table)


@command.command("speed")
@click.option("--movement", default="TIMR", show_default=True, help="the sequence to time")
@click.option("--size", default="640x480", show_default=True, help="image size WxH")
@click.option("--repeats", default=3, show_default=True, type=click.IntRange(1, 100))
@click.option("--no-send", is_flag=True, help="no simulator server: time without the send stage")
@click.option("--distortion", is_flag=True, help="a rig with lens distortion (the stereo stage undistorts)")
@click.option("--warmup", default=1, show_default=True, type=click.IntRange(0, 10),
              help="untimed passes first (the compiled kernels load at their first call)")
@click.option("--parallel-views", is_flag=True,
              help="the right view tracked in a second thread (PipelineConfig.parallel_views), two cores")
@click.option("--config", type=click.Path(dir_okay=False),
              help="YAML overriding settings: tracker:, stereo:, ik: (as for `track`)")
@click.option("--speed", "speed_preset", type=click.Choice(SPEEDS), default=None,
              help=SPEED_HELP)
@click.option("--json", "as_json", is_flag=True, help="print one JSON object instead of the table")
def speed(movement, size, repeats, no_send, distortion, as_json, warmup, parallel_views, config, speed_preset):
    """Frames preloaded in memory, one core: each stage's and the whole pipeline's
    median and p99 ms, and frames per second."""
    from handmimic.eval.movements import MOVEMENTS
    from handmimic.eval.speed import bench_speed, format_speed
    from handmimic.commands.track import _load_config
    from handmimic.pipeline import PipelineConfig

    if movement not in MOVEMENTS:
        raise HandmimicError(f"unknown movement {movement!r}; choose from {', '.join(MOVEMENTS)}")
    cfg = with_speed(_load_config(config), speed_preset)
    PipelineConfig.from_dict(cfg)  # bad settings: one line before the render
    r = bench_speed(movement=movement, size=_size(size), repeats=repeats, send=not no_send,
                    progress=not as_json, distortion=distortion, warmup=warmup, parallel_views=parallel_views,
                    config=cfg)
    click.echo(json.dumps(r) if as_json else format_speed(r))
