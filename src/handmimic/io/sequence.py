"""Sequence folders (DESIGN.md contract 2): a stereo recording with its rig and truth.

::

    SEQ/
      rig.yaml                  the rig (contract 1), optional
      left/000000.png ...       8-bit grey or BGR, sortable names (or left.mp4)
      right/000000.png ...      same count and size as left/ (or right.mp4); optional
      truth.jsonl               synthetic sequences only (contract 3)
      meta.json                 optional: fps (default 30), movement, seed, generator

:meth:`Sequence.open` reads one; :class:`SequenceWriter` writes one (the
synthetic renderer uses it). A frame that cannot be read is skipped with a
logging warning and counted in ``Sequence.skipped``, never a crash.
"""

from __future__ import annotations

import json
import logging
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from handmimic.errors import HandmimicError
from handmimic.geometry.rig import Rig
from handmimic.io.images import list_images, to_grey, write_png
from handmimic.io.sources import DEFAULT_FPS, FrameSource, ImageFolderSource, VideoSource, _check_fps
from handmimic.io.trackfile import TrackWriter, read_track, to_jsonable

__all__ = ["Sequence", "SequenceWriter", "StereoFrame"]

log = logging.getLogger(__name__)

_VIDEO_EXTENSIONS = (".mp4", ".avi", ".mkv", ".mov")


@dataclass
class StereoFrame:
    """One moment seen by the rig.

    Attributes
    ----------
    index : int
        Frame index in the sequence/source.
    t : float
        Time, s.
    left : (H, W) uint8
        Grey image of the left camera.
    right : (H, W) uint8 or None
        Grey image of the right camera; None for a monocular source.
    """

    index: int
    t: float
    left: np.ndarray
    right: np.ndarray | None = None

    @property
    def is_stereo(self) -> bool:
        return self.right is not None


def _open_view(root: Path, view: str, fps: float) -> FrameSource | None:
    folder = root / view
    if folder.is_dir():
        return ImageFolderSource(folder, fps=fps)
    for ext in _VIDEO_EXTENSIONS:
        p = root / f"{view}{ext}"
        if p.is_file():
            return VideoSource(p, fps=fps)
    return None


class Sequence:
    """A sequence folder opened for reading; use :meth:`open`.

    Attributes
    ----------
    path : Path
    rig : Rig or None
        From ``rig.yaml`` when present.
    meta : dict
        ``meta.json`` ({} when absent).
    fps : float
        ``meta["fps"]``, else 30.
    skipped : int
        Frames skipped so far because a view could not be read.
    """

    def __init__(self, path: Path, rig: Rig | None, meta: dict, left: FrameSource, right: FrameSource | None):
        self.path, self.rig, self.meta = path, rig, meta
        self.fps = float(meta.get("fps", DEFAULT_FPS))
        self.left, self.right = left, right
        self.skipped = 0
        self._truth: list[dict] | None = None
        self._truth_loaded = False

    @classmethod
    def open(cls, path) -> "Sequence":
        """Open the sequence folder ``path``.

        Raises
        ------
        HandmimicError
            The folder, or its left view, is missing; meta.json or rig.yaml is
            malformed; left and right differ in count or size; the frames'
            size is not the rig's.
        """
        path = Path(path)
        if not path.is_dir():
            raise HandmimicError(f"sequence folder {path} not found")
        meta: dict[str, Any] = {}
        mp = path / "meta.json"
        if mp.is_file():
            try:
                meta = json.loads(mp.read_text(encoding="utf-8"))
            except (json.JSONDecodeError, UnicodeDecodeError) as e:
                raise HandmimicError(f"{mp} is not valid JSON ({getattr(e, 'msg', e)})") from None
            if not isinstance(meta, dict):
                raise HandmimicError(f"{mp} must hold a JSON object")
        fps = _check_fps(meta.get("fps", DEFAULT_FPS), str(mp))
        meta_fps = {**meta, "fps": fps} if "fps" in meta else meta
        rig = Rig.load(path / "rig.yaml") if (path / "rig.yaml").exists() else None
        left = _open_view(path, "left", fps)
        if left is None:
            raise HandmimicError(f"sequence folder {path} has no left/ folder (or left.mp4)")
        right = _open_view(path, "right", fps)
        if right is not None:
            if left.length != right.length:
                raise HandmimicError(
                    f"sequence {path}: left has {left.length} frames but right has {right.length}; "
                    "both views need the same number of frames"
                )
            if left.size and right.size and left.size != right.size:
                raise HandmimicError(
                    f"sequence {path}: left frames are {left.size[0]}x{left.size[1]} but right frames are "
                    f"{right.size[0]}x{right.size[1]}; both views need the same size"
                )
        if rig is not None and left.size and left.size != rig.size:
            raise HandmimicError(
                f"sequence {path}: frames are {left.size[0]}x{left.size[1]} but rig.yaml says "
                f"{rig.width}x{rig.height}"
            )
        return cls(path, rig, meta_fps, left, right)

    # ------------------------------------------------------------------ info
    def __len__(self) -> int:
        return self.left.length or 0

    @property
    def size(self) -> tuple[int, int] | None:
        """(width, height) of the frames, px."""
        return self.left.size

    @property
    def is_stereo(self) -> bool:
        return self.right is not None

    @property
    def truth(self) -> list[dict] | None:
        """The records of truth.jsonl (contract 3), or None when the sequence has none."""
        if not self._truth_loaded:
            tp = self.path / "truth.jsonl"
            self._truth = read_track(tp) if tp.is_file() else None
            self._truth_loaded = True
        return self._truth

    # ---------------------------------------------------------------- frames
    def _read(self, i: int) -> tuple[np.ndarray | None, np.ndarray | None, str | None]:
        left = self.left.read(i)
        right = self.right.read(i) if self.right is not None else None
        why = None
        if left is None:
            why = "left view cannot be read"
        elif self.right is not None and right is None:
            why = "right view cannot be read"
        elif left.shape != (self.size[1], self.size[0]):
            why = f"left frame is {left.shape[1]}x{left.shape[0]}, not {self.size[0]}x{self.size[1]}"
        elif right is not None and right.shape != left.shape:
            why = "left and right frames differ in size"
        return left, right, why

    def frames(self, start: int = 0, stop: int | None = None) -> Iterator[StereoFrame]:
        """StereoFrames ``start`` .. ``stop - 1`` (grey uint8); unreadable frames are skipped and counted."""
        n = len(self)
        stop = n if stop is None else min(stop, n)
        for i in range(max(0, start), stop):
            left, right, why = self._read(i)
            if why:
                self.skipped += 1
                log.warning("sequence %s: frame %d skipped (%s)", self.path, i, why)
                continue
            yield StereoFrame(i, i / self.fps, left, right)

    def __iter__(self) -> Iterator[StereoFrame]:
        return self.frames()

    def frame(self, i: int) -> StereoFrame:
        """StereoFrame ``i``; IndexError out of range, HandmimicError when it cannot be read."""
        n = len(self)
        if i < 0:
            i += n
        if not 0 <= i < n:
            raise IndexError(f"frame {i} out of range 0..{n - 1} in sequence {self.path}")
        left, right, why = self._read(i)
        if why:
            raise HandmimicError(f"sequence {self.path}: frame {i} cannot be used ({why})")
        return StereoFrame(i, i / self.fps, left, right)

    def close(self):
        for s in (self.left, self.right):
            if s is not None:
                s.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        kind = "stereo" if self.is_stereo else "mono"
        return f"Sequence({str(self.path)!r}, {len(self)} {kind} frames, fps={self.fps:g})"


class SequenceWriter:
    """Writes a sequence folder (contract 2); a context manager.

    ``SequenceWriter(path, rig, meta)`` writes ``rig.yaml`` at once; each
    :meth:`add` writes ``left/NNNNNN.png`` (and ``right/``) and appends its truth
    record to ``truth.jsonl`` (flushed per frame); :meth:`close` writes
    ``meta.json`` (``meta`` plus ``frames``, the count).

    Parameters
    ----------
    path : folder to create
    rig : Rig or None
    meta : dict, optional
        e.g. ``{"fps": 30, "movement": "TI", "seed": 3, "generator": "..."}``.
    overwrite : bool
        A folder that already holds frames is refused unless True, in which case
        its old frames, truth and meta are removed first.
    """

    def __init__(self, path, rig: Rig | None = None, meta: dict | None = None, overwrite: bool = False):
        self.path = Path(path)
        self.rig = rig
        self.meta = dict(meta or {})
        if "fps" in self.meta:
            _check_fps(self.meta["fps"], "meta")
        old = [self.path / v for v in ("left", "right") if (self.path / v).is_dir() and list_images(self.path / v)]
        if old and not overwrite:
            raise HandmimicError(f"{self.path} already holds a sequence; choose a new folder or overwrite it")
        for d in old:
            shutil.rmtree(d)
        for f in ("truth.jsonl", "meta.json", "rig.yaml"):
            if overwrite and (self.path / f).exists():
                (self.path / f).unlink()
        (self.path / "left").mkdir(parents=True, exist_ok=True)
        if rig is not None:
            rig.save(self.path / "rig.yaml")
        self.count = 0
        self._size: tuple[int, int] | None = None
        self._stereo: bool | None = None
        self._truth: TrackWriter | None = None
        self._closed = False

    def add(self, left: np.ndarray, right: np.ndarray | None = None, truth: dict | None = None) -> int:
        """Append one frame; returns its index.

        Parameters
        ----------
        left, right : (H, W) uint8 grey or (H, W, 3) BGR
            The views; ``right`` required for every frame once given for one.
        truth : dict, optional
            The frame's truth record (contract 3), appended to truth.jsonl.
        """
        if self._closed:
            raise ValueError(f"sequence writer for {self.path} is closed")
        left = to_grey(left)
        size = (left.shape[1], left.shape[0])
        if self._size is None:
            self._size = size
            if self.rig is not None and size != self.rig.size:
                raise ValueError(f"frame is {size[0]}x{size[1]} but the rig is {self.rig.width}x{self.rig.height}")
        elif size != self._size:
            raise ValueError(f"frame {self.count} is {size[0]}x{size[1]}, earlier frames are {self._size[0]}x{self._size[1]}")
        stereo = right is not None
        if self._stereo is None:
            self._stereo = stereo
            if stereo:
                (self.path / "right").mkdir(exist_ok=True)
        elif stereo != self._stereo:
            raise ValueError("every frame of a sequence must have a right view, or none")
        name = f"{self.count:06d}.png"
        write_png(self.path / "left" / name, left)
        if stereo:
            right = to_grey(right)
            if right.shape != left.shape:
                raise ValueError(f"right frame {right.shape[::-1]} differs in size from left {left.shape[::-1]}")
            write_png(self.path / "right" / name, right)
        if truth is not None:
            if self._truth is None:
                self._truth = TrackWriter(self.path / "truth.jsonl")
            self._truth.write(truth)
        self.count += 1
        return self.count - 1

    def close(self) -> Path:
        """Write meta.json and close truth.jsonl; returns the folder."""
        if not self._closed:
            if self._truth is not None:
                self._truth.close()
            meta = to_jsonable({**self.meta, "frames": self.count})
            (self.path / "meta.json").write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")
            self._closed = True
        return self.path

    def __enter__(self) -> "SequenceWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
