"""Frame sources: image folders, video files and cameras, one view or a stereo pair.

Every source yields ``(index, t, image)``: the frame index (position in the
folder or video, or the count of frames delivered by a camera), its time in
seconds and an (H, W) uint8 grey image (BGR (H, W, 3) when opened with
``colour=True``: the tracker's skin segmentation on a wall uses colour). A frame that cannot be read is skipped
with a logging warning and counted in ``.skipped``; it never stops the run.

``open_source("cam:0" | "frames/" | "left.mp4")`` picks the kind from the spec
(DESIGN.md contract 4: SRC is an image folder, a video file or ``cam:N``).
"""

from __future__ import annotations

import logging
import re
import time
from pathlib import Path
from typing import Iterator

import cv2
import numpy as np

from handmimic.errors import HandmimicError
from handmimic.io.images import list_images, read_grey, to_grey

__all__ = [
    "CameraSource",
    "FrameSource",
    "ImageFolderSource",
    "SequenceSource",
    "StereoSource",
    "VideoSource",
    "open_source",
]

log = logging.getLogger(__name__)

DEFAULT_FPS = 30.0
# A camera or a broken video that fails this many reads in a row has ended.
_MAX_CONSECUTIVE_FAILURES = 30


class FrameSource:
    """One view's frames. Iterate for ``(index, t_seconds, grey (H, W) uint8)``.

    Attributes
    ----------
    name : str
        What the source reads (for messages).
    fps : float
        Frames per second.
    size : (width, height) or None
        Image size, px, when known.
    skipped : int
        Frames that could not be read so far (warned and skipped).
    """

    name: str = "source"
    fps: float = DEFAULT_FPS
    size: tuple[int, int] | None = None

    colour: bool = False

    def __init__(self):
        self.skipped = 0

    @property
    def length(self) -> int | None:
        """Number of frames, or None when unknown (a camera)."""
        return None

    def __len__(self) -> int:
        n = self.length
        if n is None:
            raise TypeError(f"{self.name} has no known length")
        return n

    def __iter__(self) -> Iterator[tuple[int, float, np.ndarray]]:
        raise NotImplementedError

    def read(self, index: int) -> np.ndarray | None:
        """Frame ``index`` as grey uint8, or None when it cannot be read (random access sources only)."""
        raise TypeError(f"{self.name} does not support random access")

    def _skip(self, index, why: str):
        self.skipped += 1
        log.warning("%s: frame %s skipped (%s)", self.name, index, why)

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        return f"{type(self).__name__}({self.name!r}, fps={self.fps:g}, size={self.size}, length={self.length})"


def _check_fps(fps, where: str) -> float:
    try:
        f = float(fps)
    except (TypeError, ValueError):
        raise HandmimicError(f"{where}: fps must be a number, got {fps!r}") from None
    if not np.isfinite(f) or f <= 0:
        raise HandmimicError(f"{where}: fps must be positive, got {fps!r}")
    return f


class ImageFolderSource(FrameSource):
    """The images of a folder in sorted file-name order, at ``fps`` (default 30)."""

    def __init__(self, folder, fps: float | None = None, colour: bool = False):
        super().__init__()
        self.colour = bool(colour)
        self.folder = Path(folder)
        self.name = str(self.folder)
        if not self.folder.is_dir():
            raise HandmimicError(f"image folder {self.folder} not found")
        self.files = list_images(self.folder)
        if not self.files:
            hint = "; it looks like a sequence folder, use --seq" if (self.folder / "left").is_dir() else ""
            raise HandmimicError(f"image folder {self.folder} holds no images (.png, .jpg, ...){hint}")
        self.fps = DEFAULT_FPS if fps is None else _check_fps(fps, self.name)
        self.size = None
        for p in self.files:  # the first readable frame sets the size
            img = read_grey(p)
            if img is not None:
                self.size = (img.shape[1], img.shape[0])
                break
        if self.size is None:
            raise HandmimicError(f"image folder {self.folder}: none of its {len(self.files)} images can be read")

    @property
    def length(self) -> int:
        return len(self.files)

    def read(self, index: int) -> np.ndarray | None:
        if not 0 <= index < len(self.files):
            raise IndexError(f"frame {index} out of range 0..{len(self.files) - 1} in {self.name}")
        return self._load(index, warn=False)

    def _load(self, i: int, warn: bool = True) -> np.ndarray | None:
        img = _read_colour(self.files[i]) if self.colour else read_grey(self.files[i])
        why = None
        if img is None:
            why = f"{self.files[i].name} cannot be read"
        elif (img.shape[1], img.shape[0]) != self.size:
            why = f"{self.files[i].name} is {img.shape[1]}x{img.shape[0]}, not {self.size[0]}x{self.size[1]}"
            img = None
        if why and warn:
            self._skip(i, why)
        return img

    def __iter__(self):
        for i in range(len(self.files)):
            img = self._load(i)
            if img is not None:
                yield i, i / self.fps, img


class VideoSource(FrameSource):
    """A video file read with ``cv2.VideoCapture``; ``fps`` overrides the file's rate."""

    def __init__(self, path, fps: float | None = None, colour: bool = False):
        super().__init__()
        self.colour = bool(colour)
        self.path = Path(path)
        self.name = str(self.path)
        if not self.path.is_file():
            raise HandmimicError(f"video file {self.path} not found")
        self._cap = cv2.VideoCapture(str(self.path))
        if not self._cap.isOpened():
            raise HandmimicError(f"video file {self.path} cannot be opened (not a video, or an unsupported codec)")
        file_fps = self._cap.get(cv2.CAP_PROP_FPS)
        if fps is not None:
            self.fps = _check_fps(fps, self.name)
        else:
            self.fps = float(file_fps) if file_fps and np.isfinite(file_fps) and file_fps > 0 else DEFAULT_FPS
        n = int(self._cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
        self._length = n if n > 0 else None
        w, h = int(self._cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(self._cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
        self.size = (w, h) if w > 0 and h > 0 else None
        self._next = 0  # index of the frame the next cap.read() returns

    @property
    def length(self) -> int | None:
        return self._length

    def _grab(self) -> np.ndarray | None:
        ok, frame = self._cap.read()
        self._next += 1
        if not ok or frame is None:
            return None
        return _as_colour(frame) if self.colour else to_grey(frame)

    def read(self, index: int) -> np.ndarray | None:
        if index < 0 or (self._length is not None and index >= self._length):
            raise IndexError(f"frame {index} out of range in {self.name}")
        if index != self._next:  # seek only when not reading in order (seeking is slow)
            self._cap.set(cv2.CAP_PROP_POS_FRAMES, index)
            self._next = index
        return self._grab()

    def __iter__(self):
        self._cap.set(cv2.CAP_PROP_POS_FRAMES, 0)
        self._next = 0
        fails = 0
        i = 0
        while self._length is None or i < self._length:
            img = self._grab()
            if img is None:
                if self._length is None:
                    break  # unknown length: a failed read is the end
                fails += 1
                self._skip(i, "cannot be decoded")
                if fails >= _MAX_CONSECUTIVE_FAILURES:
                    log.warning("%s: %d unreadable frames in a row, stopping at frame %d", self.name, fails, i)
                    break
            else:
                fails = 0
                if self.size is None:
                    self.size = (img.shape[1], img.shape[0])
                yield i, i / self.fps, img
            i += 1

    def close(self):
        self._cap.release()


class CameraSource(FrameSource):
    """A live camera ``cv2.VideoCapture(N)``; ``t`` is seconds since the first frame."""

    def __init__(self, index: int, fps: float | None = None, size: tuple[int, int] | None = None,
                 colour: bool = False):
        super().__init__()
        self.colour = bool(colour)
        self.index = int(index)
        self.name = f"cam:{self.index}"
        self._cap = cv2.VideoCapture(self.index)
        if not self._cap.isOpened():
            raise HandmimicError(f"camera {self.index} (cam:{self.index}) cannot be opened; check that it is connected and not in use")
        if size is not None:
            self._cap.set(cv2.CAP_PROP_FRAME_WIDTH, size[0])
            self._cap.set(cv2.CAP_PROP_FRAME_HEIGHT, size[1])
        if fps is not None:
            self._cap.set(cv2.CAP_PROP_FPS, _check_fps(fps, self.name))
        cam_fps = self._cap.get(cv2.CAP_PROP_FPS)
        self.fps = float(cam_fps) if cam_fps and cam_fps > 0 else (fps or DEFAULT_FPS)
        w, h = int(self._cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(self._cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
        self.size = (w, h) if w > 0 and h > 0 else None

    def __iter__(self):
        i = 0
        fails = 0
        t0 = None
        while True:
            ok, frame = self._cap.read()
            now = time.monotonic()
            if not ok or frame is None:
                fails += 1
                self._skip(i, "camera read failed")
                if fails >= _MAX_CONSECUTIVE_FAILURES:
                    log.warning("%s: %d failed reads in a row, stopping", self.name, fails)
                    return
                continue
            fails = 0
            t0 = now if t0 is None else t0
            img = _as_colour(frame) if self.colour else to_grey(frame)
            self.size = (img.shape[1], img.shape[0])
            yield i, now - t0, img
            i += 1

    def close(self):
        self._cap.release()


_CAM = re.compile(r"^cam:(\d+)$")


def _as_colour(frame: np.ndarray) -> np.ndarray:
    if frame.ndim == 2:
        return cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR)
    if frame.shape[2] == 4:
        return cv2.cvtColor(frame, cv2.COLOR_BGRA2BGR)
    return frame


def _read_colour(path) -> np.ndarray | None:
    try:
        img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    except cv2.error:
        return None
    return None if img is None or img.size == 0 else img


def open_source(spec: str, fps: float | None = None, colour: bool = False) -> FrameSource:
    """A :class:`FrameSource` for ``spec``: ``cam:N``, an image folder or a video file.

    ``colour=True`` delivers BGR frames instead of grey.

    Raises
    ------
    HandmimicError
        The path does not exist, the folder holds no images, the video or the
        camera cannot be opened.
    """
    spec = str(spec)
    m = _CAM.match(spec.strip())
    if m:
        return CameraSource(int(m.group(1)), fps=fps, colour=colour)
    if spec.startswith("cam"):
        raise HandmimicError(f"camera source {spec!r} must be written cam:N, e.g. cam:0")
    p = Path(spec)
    if p.is_dir():
        return ImageFolderSource(p, fps=fps, colour=colour)
    if p.is_file():
        return VideoSource(p, fps=fps, colour=colour)
    raise HandmimicError(f"source {spec} not found; give an image folder, a video file or cam:N")


class StereoSource:
    """Pairs two :class:`FrameSource` (or one, for a monocular run) into StereoFrames.

    Frames are matched by index, so a frame skipped in one view drops its
    partner in the other; ``skipped`` counts the stereo frames not delivered.
    Iterating yields :class:`~handmimic.io.sequence.StereoFrame`.
    """

    def __init__(self, left: FrameSource, right: FrameSource | None = None, rig=None):
        self.left, self.right, self.rig = left, right, rig
        if right is not None and left.size and right.size and left.size != right.size:
            raise HandmimicError(
                f"left source {left.name} is {left.size[0]}x{left.size[1]} but right source {right.name} "
                f"is {right.size[0]}x{right.size[1]}; both views must have the same size"
            )
        if rig is not None and left.size and left.size != rig.size:
            raise HandmimicError(
                f"source {left.name} is {left.size[0]}x{left.size[1]} but the rig is {rig.width}x{rig.height}"
            )
        self._gaps = 0

    @property
    def fps(self) -> float:
        return self.left.fps

    @property
    def size(self):
        return self.left.size

    @property
    def is_stereo(self) -> bool:
        return self.right is not None

    @property
    def length(self) -> int | None:
        ls = [s.length for s in (self.left, self.right) if s is not None]
        return None if any(n is None for n in ls) else min(ls)

    def __len__(self) -> int:
        n = self.length
        if n is None:
            raise TypeError("a camera source has no known length")
        return n

    @property
    def skipped(self) -> int:
        if self.right is None:
            return self.left.skipped
        return self._gaps

    def __iter__(self):
        from handmimic.io.sequence import StereoFrame

        if self.right is None:
            for i, t, img in self.left:
                yield StereoFrame(i, t, img, None)
            return
        self._gaps = 0
        last = -1
        li, ri = iter(self.left), iter(self.right)
        a, b = next(li, None), next(ri, None)
        while a is not None and b is not None:
            if a[0] < b[0]:
                a = next(li, None)
            elif b[0] < a[0]:
                b = next(ri, None)
            else:
                if a[2].shape != b[2].shape:
                    self._gaps += 1
                    log.warning("frame %d skipped: left and right images differ in size", a[0])
                else:
                    self._gaps += a[0] - last - 1
                    last = a[0]
                    yield StereoFrame(a[0], a[1], a[2], b[2])
                a, b = next(li, None), next(ri, None)
        n = self.length
        if n is not None and last < n - 1:
            self._gaps += n - 1 - last

    def close(self):
        for s in (self.left, self.right):
            if s is not None:
                s.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class SequenceSource:
    """A :class:`~handmimic.io.sequence.Sequence` seen as a stereo source (same interface as StereoSource)."""

    def __init__(self, seq, start: int = 0, stop: int | None = None):
        from handmimic.io.sequence import Sequence

        self.seq = seq if isinstance(seq, Sequence) else Sequence.open(seq)
        self.start, self.stop = start, stop

    rig = property(lambda self: self.seq.rig)
    fps = property(lambda self: self.seq.fps)
    size = property(lambda self: self.seq.size)
    skipped = property(lambda self: self.seq.skipped)
    is_stereo = property(lambda self: self.seq.is_stereo)

    @property
    def length(self) -> int:
        stop = len(self.seq) if self.stop is None else min(self.stop, len(self.seq))
        return max(0, stop - self.start)

    def __len__(self) -> int:
        return self.length

    def __iter__(self):
        return self.seq.frames(self.start, self.stop)

    def close(self):
        self.seq.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
