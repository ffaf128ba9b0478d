"""Annotated frames of one view's tracking: windows, candidates, the chosen points, the state."""

from __future__ import annotations

import cv2
import numpy as np

from handmimic.vision.tracker import POINTS, ViewResult

COLOURS = {  # BGR
    "thumb": (0, 0, 255),
    "index": (0, 200, 0),
    "middle": (255, 80, 0),
    "ring": (0, 200, 255),
    "little": (160, 160, 160),
    "wrist": (255, 0, 255),
}
STATE_COLOURS = {"init": (0, 200, 255), "tracking": (0, 200, 0), "lost": (0, 0, 255)}


def annotate(image: np.ndarray, result: ViewResult, label: str | None = None) -> np.ndarray:
    """A BGR copy of ``image`` (grey (H, W) or BGR (H, W, 3) uint8) with ``result`` drawn on it:
    search windows (thin), candidates (small grey crosses with their direction), the
    chosen points (filled dots; a hollow ring where the filter coasted), and the state."""
    out = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR) if image.ndim == 2 else image.copy()
    h = out.shape[0]
    th = max(1, h // 480)
    r = int(round(result.radius)) if result.radius else 8
    for name, win in result.windows.items():
        cv2.rectangle(out, (win[0], win[1]), (win[2] - 1, win[3] - 1), COLOURS.get(name, (200, 200, 200)), 1)
    for name, cands in result.candidates.items():
        for c in cands:
            p = tuple(int(round(x)) for x in c.uv)
            cv2.drawMarker(out, p, (200, 200, 200), cv2.MARKER_CROSS, max(6, r), 1)
            q = tuple(int(round(x)) for x in c.uv + c.direction * r)
            cv2.line(out, p, q, (200, 200, 200), 1)
    for name in POINTS:
        p = result.points.get(name)
        if p is None:
            continue
        c = tuple(int(round(x)) for x in p)
        col = COLOURS[name]
        if result.measured.get(name, True):
            cv2.circle(out, c, max(3, r // 3), col, -1)
        else:
            cv2.circle(out, c, max(3, r // 3), col, th)
        if name != "wrist":
            cv2.circle(out, c, r, col, 1)
    little = result.extra.get("little") if result.extra else None
    if little is not None and result.state == "tracking":
        cv2.circle(out, tuple(int(round(x)) for x in little), max(2, r // 4), COLOURS["little"], -1)
    text = f"{label + '  ' if label else ''}frame {result.frame}  {result.state}"
    s = 0.5 * th
    cv2.putText(out, text, (10, int(22 * th)), cv2.FONT_HERSHEY_SIMPLEX, s, (0, 0, 0), 3 * th, cv2.LINE_AA)
    cv2.putText(out, text, (10, int(22 * th)), cv2.FONT_HERSHEY_SIMPLEX, s,
                STATE_COLOURS.get(result.state, (255, 255, 255)), th, cv2.LINE_AA)
    return out
