"""One view tracked from end to end: frames in, track.jsonl (contract 3) and an annotated video out.

The per-frame work is :meth:`FingertipTracker.update`; this module only feeds
it and records what it says, so that the stereo pipeline can reuse
:func:`view_points` and :func:`record_for` around two trackers.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Iterable, Iterator

import cv2
import numpy as np

from handmimic.errors import HandmimicError
from handmimic.vision.draw import annotate
from handmimic.vision.tracker import POINTS, FingertipTracker, TrackerConfig, ViewResult

VIDEO_EXTENSIONS = (".mp4", ".avi", ".mkv", ".mov", ".m4v")
IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm")


def colour_frames(spec: str | Path, fps: float | None = None) -> tuple[Iterator[tuple[int, float, np.ndarray]], float]:
    """Frames of a video file or an image folder as read (BGR when in colour, else grey),
    with the frame rate; ``cam:N`` goes through :func:`handmimic.io.sources.open_source` (grey).

    Colour matters on a wall: the tracker then segments the hand by its skin chroma."""
    s = str(spec)
    p = Path(s)
    if p.is_file() and p.suffix.lower() in VIDEO_EXTENSIONS:
        cap = cv2.VideoCapture(str(p))
        if not cap.isOpened():
            raise HandmimicError(f"video file {p} cannot be opened (not a video, or an unsupported codec)")
        f = fps or cap.get(cv2.CAP_PROP_FPS) or 30.0
        f = float(f) if np.isfinite(f) and f > 0 else 30.0

        def gen():
            i = 0
            try:
                while True:
                    ok, img = cap.read()
                    if not ok or img is None:
                        break
                    yield i, i / f, img
                    i += 1
            finally:
                cap.release()

        return gen(), f
    if p.is_dir():
        files = sorted(q for q in p.iterdir() if q.suffix.lower() in IMAGE_EXTENSIONS)
        if not files:
            raise HandmimicError(f"image folder {p} holds no images (png, jpg, bmp, tif)")
        f = float(fps or 30.0)

        def gen_dir():
            for i, q in enumerate(files):
                img = cv2.imread(str(q), cv2.IMREAD_UNCHANGED)
                if img is None:
                    continue
                if img.ndim == 3 and img.shape[2] == 4:
                    img = cv2.cvtColor(img, cv2.COLOR_BGRA2BGR)
                if img.dtype != np.uint8:
                    img = cv2.convertScaleAbs(img, alpha=255.0 / max(1, int(img.max())))
                yield i, i / f, img

        return gen_dir(), f
    from handmimic.io.sources import open_source  # cameras and anything else

    src = open_source(s, fps=fps)
    return iter(src), float(src.fps)


def view_points(result: ViewResult, view: str = "left") -> dict[str, dict]:
    """``result``'s points in the ``points`` layout of contract 3, for one view."""
    return {k: {view: result.points.get(k)} for k in POINTS}


def record_for(result: ViewResult, t: float, view: str = "left") -> dict:
    """One track.jsonl line for a one-view result."""
    from handmimic.io.trackfile import make_record

    return make_record(result.frame, t, result.state, view_points(result, view),
                       measured={k: bool(result.measured.get(k, False)) for k in POINTS})


def track_frames(frames: Iterable[tuple[int, float, np.ndarray]], out_dir: str | Path,
                 config: TrackerConfig | None = None, video: bool = False, fps: float = 30.0,
                 progress=None) -> dict:
    """Track ``frames`` ((index, t s, image) with image grey or BGR uint8) into ``out_dir``:
    ``track.jsonl`` and, with ``video``, ``track.mp4`` (the annotated frames).

    Returns a summary: frames, fraction tracked (state ``tracking`` with all four tips given),
    fraction of tip-frames measured (a candidate, not coasting), ms per frame."""
    from handmimic.io.trackfile import TrackWriter

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tracker = FingertipTracker(config)
    writer = None
    n = tracked = 0
    measured = []
    times = []
    with TrackWriter(out / "track.jsonl") as tw:
        try:
            for i, t, img in frames:
                t0 = time.perf_counter()
                res = tracker.update(img)
                times.append(time.perf_counter() - t0)
                tw.write(record_for(res, t))
                n += 1
                tracked += res.state == "tracking" and all(res.points.get(k) is not None for k in POINTS[:4])
                measured += [bool(res.measured.get(k, False)) for k in POINTS[:4]]
                if video:
                    frame = annotate(img, res)
                    if writer is None:
                        h, w = frame.shape[:2]
                        writer = cv2.VideoWriter(str(out / "track.mp4"), cv2.VideoWriter_fourcc(*"mp4v"),
                                                 float(fps), (w, h))
                    writer.write(frame)
                if progress is not None:
                    progress(i)
        finally:
            if writer is not None:
                writer.release()
    if n == 0:
        raise HandmimicError("no frame could be read from the source")
    return {"frames": n, "tracked": tracked / n, "measured": float(np.mean(measured)) if measured else 0.0,
            "ms_per_frame": 1e3 * float(np.median(times)), "out": str(out)}
