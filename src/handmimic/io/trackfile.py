"""track.jsonl and truth.jsonl: one JSON object per frame (DESIGN.md contract 3).

::

    {"frame": 12, "t": 0.4, "state": "tracking",
     "points": {"index": {"left": [u, v], "right": [u, v], "xyz": [x, y, z]}, ...},
     "human": {"index_mcp_fe": 12.5, ...},
     "robot": {...}}

Pixels are px, ``xyz`` is mm in the left camera frame, angles are deg. A value
that is not available is ``null`` (NaN is written as ``null`` too). The writer
flushes every line, so a crash loses at most the frame being written.
"""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from handmimic.errors import HandmimicError
from handmimic.io.names import STATES

__all__ = ["TrackWriter", "make_record", "read_track", "to_jsonable"]

log = logging.getLogger(__name__)


def to_jsonable(obj: Any) -> Any:
    """``obj`` with numpy arrays/scalars turned into lists/numbers and NaN/inf into ``None``."""
    if obj is None or isinstance(obj, (str, bool)):
        return obj
    if isinstance(obj, (int, np.integer)) and not isinstance(obj, np.bool_):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        return f if math.isfinite(f) else None
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"cannot write a {type(obj).__name__} to a track file")


def _vec(value, n: int, what: str):
    """A point as a list of ``n`` floats, or None when absent or not finite."""
    if value is None:
        return None
    a = np.asarray(value, dtype=np.float64).reshape(-1)
    if a.size != n:
        raise ValueError(f"{what} must have {n} values, got {a.size}")
    if not np.all(np.isfinite(a)):
        return None
    return [float(x) for x in a]


# optional string tags of a point (pipeline.py): how its xyz was found, and from which view's ray
POINT_TAGS = {"source": ("stereo", "ray", "hidden", "fold", "held"), "ray_view": ("left", "right", "both")}


def make_record(
    frame: int,
    t: float,
    state: str,
    points: Mapping[str, Mapping[str, Any] | None] | None = None,
    human: Mapping[str, float] | None = None,
    robot: Mapping[str, float] | None = None,
    **extra: Any,
) -> dict:
    """One line of track.jsonl / truth.jsonl.

    Parameters
    ----------
    frame : int
        Frame index in the sequence.
    t : float
        Time of the frame, s.
    state : "init" | "tracking" | "lost"
    points : dict name -> {"left": (u, v) | None, "right": (u, v) | None, "xyz": (x, y, z) | None}
        Pixels in px, ``xyz`` in mm in the left camera frame; a missing key, a
        ``None`` point or a NaN becomes ``null``. Optional string keys ``source``
        ("stereo" | "ray": how ``xyz`` was found) and ``ray_view`` ("left" |
        "right" | "both") are kept (DESIGN.md, "As built").
    human, robot : dict name -> deg, optional
        Joint angles; omitted from the record when ``None``.
    extra
        Further keys written as they are (numpy converted).
    """
    if state not in STATES:
        raise ValueError(f"state must be one of {', '.join(STATES)}, got {state!r}")
    pts = {}
    for name, p in (points or {}).items():
        p = p or {}
        unknown = set(p) - {"left", "right", "xyz", *POINT_TAGS}
        if unknown:
            raise ValueError(f"point {name} has unknown keys {sorted(unknown)}; use left, right, xyz"
                             f" ({', '.join(POINT_TAGS)} optional)")
        pts[str(name)] = {
            "left": _vec(p.get("left"), 2, f"{name}.left"),
            "right": _vec(p.get("right"), 2, f"{name}.right"),
            "xyz": _vec(p.get("xyz"), 3, f"{name}.xyz"),
        }
        for tag, allowed in POINT_TAGS.items():
            v = p.get(tag)
            if v is None:
                continue
            if v not in allowed:
                raise ValueError(f"point {name}.{tag} must be one of {', '.join(allowed)}, got {v!r}")
            pts[str(name)][tag] = v
    rec: dict[str, Any] = {"frame": int(frame), "t": float(t), "state": state, "points": pts}
    if human is not None:
        rec["human"] = to_jsonable(dict(human))
    if robot is not None:
        rec["robot"] = to_jsonable(dict(robot))
    for k, v in extra.items():
        rec[k] = to_jsonable(v)
    return rec


class TrackWriter:
    """Writes one JSON object per line, flushed per record; a context manager.

    ``with TrackWriter(out / "track.jsonl") as w: w.write(make_record(...))``
    """

    def __init__(self, path, append: bool = False):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self._f = open(self.path, "a" if append else "w", encoding="utf-8")
        except OSError as e:
            raise HandmimicError(f"cannot write {self.path}: {e.strerror}") from None
        self.count = 0

    def write(self, record: Mapping[str, Any]) -> None:
        """Append ``record`` (numpy values converted, NaN -> null) as one line and flush."""
        if self._f is None:
            raise ValueError(f"track file {self.path} is closed")
        line = json.dumps(to_jsonable(dict(record)), allow_nan=False, separators=(",", ":"))
        self._f.write(line + "\n")
        self._f.flush()
        self.count += 1

    def write_all(self, records: Iterable[Mapping[str, Any]]) -> None:
        for r in records:
            self.write(r)

    def close(self) -> None:
        if self._f is not None:
            self._f.close()
            self._f = None

    @property
    def closed(self) -> bool:
        return self._f is None

    def __enter__(self) -> "TrackWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass


def read_track(path, strict: bool = True) -> list[dict]:
    """All records of a track.jsonl / truth.jsonl file, in file order (blank lines ignored).

    With ``strict=False`` a malformed **last** line (a run killed while writing
    it) is dropped with a warning; a malformed line before it is still an error.

    Raises
    ------
    HandmimicError
        The file is missing, or a line is not a JSON object (names the file and
        the line number).
    """
    path = Path(path)
    if not path.is_file():
        raise HandmimicError(f"track file {path} not found")
    out = []
    with open(path, encoding="utf-8") as f:
        lines = [(n, line) for n, line in enumerate(f, start=1) if line.strip()]
    for k, (n, line) in enumerate(lines):
        try:
            rec = json.loads(line)
            if not isinstance(rec, dict):
                raise HandmimicError(f"{path}, line {n}: expected a JSON object, got {type(rec).__name__}")
        except (json.JSONDecodeError, HandmimicError) as e:
            if not strict and k == len(lines) - 1:
                log.warning("%s: dropping the incomplete last line %d", path, n)
                break
            if isinstance(e, HandmimicError):
                raise
            raise HandmimicError(f"{path}, line {n}: not valid JSON ({e.msg}, column {e.colno})") from None
        out.append(rec)
    return out
