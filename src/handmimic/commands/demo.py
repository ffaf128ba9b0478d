"""`handmimic demo`: the whole system on an embedded default, no camera needed."""

from __future__ import annotations

import click


@click.command("demo")
@click.option("--out", default="demo-out", show_default=True, type=click.Path(file_okay=False),
              help="output folder")
@click.option("--seed", default=7, show_default=True, type=int, help="seed of the rendered tour")
@click.option("--quick", is_flag=True, help="a shorter tour (for tests)")
def command(out, seed, quick):
    """Render a stereo sequence touring several movements, start the simulator
    server on loopback, track the sequence and drive the simulated robot hand
    with it, then write track.jsonl, the annotated video, the joint plots and
    report.html into OUT."""
    from handmimic.demo import run_demo

    res = run_demo(out, seed=seed, quick=quick)
    s = res.summary
    line = f"demo: {s['frames']} frames played at a camera's 30 fps, {s['fraction_tracked']:.1%} tracked"
    if s.get("error_px_median") is not None:
        line += (f"; median error {s['error_px_median']:.2f} px, {s['error_mm_median'] or 0:.1f} mm, "
                 f"{s['error_deg_median'] or 0:.1f} deg against the rendered truth")
    click.echo(line)
    if s.get("grasp"):
        click.echo(f"simulator: {s['grasp']}")
    for k, p in res.files.items():
        click.echo(f"  {k:14s} {p}")
    click.echo(f"open {res.files['report']} to see the run")
