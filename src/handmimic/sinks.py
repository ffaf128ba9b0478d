"""Where the pipeline's results go: track.jsonl, the annotated video, the robot, a live view.

Each sink has ``write(result)`` and ``close()``; :func:`handmimic.pipeline.run`
calls them. Every file is flushed as it is written, so a run that is stopped
(Ctrl-C, a crash, a dropped camera) leaves everything up to its last frame.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

import cv2
import numpy as np

log = logging.getLogger(__name__)


class RecorderSink:
    """track.jsonl (contract 3), one line per frame, flushed every frame."""

    def __init__(self, path: str | Path):
        from handmimic.io.trackfile import TrackWriter

        self.path = Path(path)
        self._w = TrackWriter(self.path)
        self._w.__enter__()
        self.records: list[dict] = []

    def write(self, result) -> None:
        self._w.write(result.record)
        self.records.append(result.record)

    def close(self) -> None:
        self._w.__exit__(None, None, None)


def _label(img: np.ndarray, text: str) -> np.ndarray:
    cv2.putText(img, text, (8, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 2, cv2.LINE_AA)
    cv2.putText(img, text, (8, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (30, 30, 30), 1, cv2.LINE_AA)
    return img


def compose(result, robot_image: np.ndarray | None = None, height: int = 360) -> np.ndarray:
    """One BGR picture of a frame: the annotated views side by side, then the robot."""
    from handmimic.vision.draw import annotate

    panels = []
    for name, view, img in (("left", result.left, result.images[0]),
                            ("right", result.right, result.images[1] if len(result.images) > 1 else None)):
        if img is None or view is None:
            continue
        a = annotate(img, view, label=name)
        s = height / a.shape[0]
        a = cv2.resize(a, (int(round(a.shape[1] * s)), height), interpolation=cv2.INTER_AREA)
        panels.append(a)
    if robot_image is not None:
        r = cv2.cvtColor(robot_image, cv2.COLOR_RGB2BGR)
        s = height / r.shape[0]
        r = cv2.resize(r, (int(round(r.shape[1] * s)), height), interpolation=cv2.INTER_AREA)
        panels.append(_label(r, "simulated robot"))
    return np.hstack(panels)


class VideoSink:
    """The annotated video: both views with the tracked points and the state,
    beside the simulated robot hand when ``robot_view`` (a callable giving an RGB
    image of the robot now) is given. Also keeps a few stills for the report.
    """

    def __init__(self, path: str | Path, fps: float = 30.0, robot_view=None, height: int = 360,
                 stills: int = 6, total: int | None = None, last_still: bool = False):
        self.path = Path(path)
        self.fps = fps
        self.robot_view = robot_view
        self.height = height
        self._writer = None
        self._n = 0
        self._stills_every = max(1, (total or 300) // max(1, stills))
        self.stills: list[np.ndarray] = []
        self._best = -1.0
        self.last_still = last_still  # add the run's last frame to the stills (the demo's lifted glass)
        self._last: np.ndarray | None = None

    def write(self, result) -> None:
        robot = None
        if self.robot_view is not None:
            try:
                robot = self.robot_view()
            except Exception as e:
                log.warning("robot view unavailable: %s", e)
                self.robot_view = None
        img = compose(result, robot, self.height)
        if self._writer is None:
            h, w = img.shape[:2]
            self._writer = cv2.VideoWriter(str(self.path), cv2.VideoWriter_fourcc(*"mp4v"),
                                           float(self.fps), (w, h))
            if not self._writer.isOpened():
                raise OSError(f"cannot write the video {self.path}")
            self._size = (w, h)
        if img.shape[1::-1] != self._size:
            img = cv2.resize(img, self._size)
        self._writer.write(img)
        # one still per stretch of frames: the one where the hand is most closed,
        # so the contact sheet shows postures, not only the open hand between them
        k = self._n // self._stills_every
        hum = result.record.get("human") or {}
        closed = sum(abs(v) for v in hum.values() if v is not None)
        if k >= len(self.stills):
            self.stills.append(img)
            self._best = closed
        elif closed > self._best:
            self.stills[k] = img
            self._best = closed
        if self.last_still:
            self._last = img
        self._n += 1

    def close(self) -> None:
        if self._writer is not None:
            self._writer.release()
            self._writer = None

    def save_stills(self, path: str | Path, columns: int = 2) -> Path | None:
        """A contact sheet of the kept stills (PNG)."""
        if not self.stills:
            return None
        ims = list(self.stills)
        if self._last is not None and not any(i is self._last for i in ims):
            ims.append(self._last)
        w = max(i.shape[1] for i in ims)
        ims = [cv2.copyMakeBorder(i, 0, 0, 0, w - i.shape[1], cv2.BORDER_CONSTANT) for i in ims]
        rows = [np.hstack(ims[k:k + columns] + [np.zeros_like(ims[0])] * (columns - len(ims[k:k + columns])))
                for k in range(0, len(ims), columns)] if columns > 1 else ims
        sheet = np.vstack(rows)
        cv2.imwrite(str(path), sheet)
        return Path(path)


class RobotSink:
    """Sends the robot joints to a controller or the simulator (contract 5).

    The link never blocks the vision loop (latest command wins) and reconnects
    by itself. While tracking is lost the held posture is sent, so the robot
    holds it and its watchdog stays fed.
    """

    def __init__(self, link):
        self.link = link
        self.sent = 0

    def write(self, result) -> None:
        robot = result.record.get("robot")
        if robot:
            self.link.send(robot)
            self.sent += 1

    def close(self) -> None:
        self.link.close()


class PreviewSink:
    """A live window (only where a display exists); q or Esc stops the run."""

    def __init__(self, title: str = "handmimic"):
        self.title = title
        self.enabled = bool(os.environ.get("DISPLAY"))

    def write(self, result) -> None:
        if not self.enabled:
            return
        cv2.imshow(self.title, compose(result))
        if cv2.waitKey(1) & 0xFF in (ord("q"), 27):
            raise KeyboardInterrupt

    def close(self) -> None:
        if self.enabled:
            cv2.destroyAllWindows()
