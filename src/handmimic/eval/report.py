"""report.html: one page that shows a run (views, tracked points, robot, plots, numbers)."""

from __future__ import annotations

import html
import json
from pathlib import Path


def write_report(out_dir: str | Path, summary: dict, images: list[tuple[str, str]],
                 videos: list[tuple[str, str]] = (), title: str = "handmimic run") -> Path:
    """Write ``out_dir/report.html``.

    summary : flat dict of numbers and strings shown as a table.
    images : (caption, path relative to out_dir) pairs, shown in order.
    videos : (caption, path relative to out_dir) pairs, linked (and embedded).
    """
    out = Path(out_dir)
    rows = "\n".join(
        f"<tr><th>{html.escape(str(k))}</th><td>{html.escape(_fmt(v))}</td></tr>"
        for k, v in summary.items())
    figs = "\n".join(
        f'<figure><img src="{html.escape(p)}" alt="{html.escape(c)}"><figcaption>{html.escape(c)}'
        f"</figcaption></figure>" for c, p in images)
    vids = "\n".join(
        f'<p><a href="{html.escape(p)}">{html.escape(c)}</a></p>'
        f'<video src="{html.escape(p)}" controls muted width="960"></video>' for c, p in videos)
    page = f"""<!doctype html>
<html><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>
body {{ font-family: sans-serif; margin: 2em; max-width: 1100px; color: #222; }}
table {{ border-collapse: collapse; margin-bottom: 1.5em; }}
th, td {{ border: 1px solid #ccc; padding: 3px 10px; text-align: left; font-size: 14px; }}
th {{ background: #f3f3f3; }}
figure {{ margin: 0 0 1.5em 0; }} img {{ max-width: 100%; border: 1px solid #ddd; }}
figcaption {{ font-size: 13px; color: #555; }}
</style></head><body>
<h1>{html.escape(title)}</h1>
<table>{rows}</table>
{vids}
{figs}
<details><summary>summary as JSON</summary><pre>{html.escape(json.dumps(summary, indent=1, default=str))}</pre></details>
</body></html>
"""
    path = out / "report.html"
    path.write_text(page)
    return path


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.3g}" if abs(v) < 1e4 else f"{v:.0f}"
    return str(v)
