"""Reading and writing single images as 8-bit grey (the tracker's input)."""

from __future__ import annotations

import logging
from pathlib import Path

import cv2
import numpy as np

__all__ = ["IMAGE_EXTENSIONS", "list_images", "read_grey", "to_grey", "write_png"]

log = logging.getLogger(__name__)

#: File endings taken as frames in an image folder (case-insensitive).
IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm", ".webp")


def list_images(folder) -> list[Path]:
    """The image files of ``folder`` in sorted file-name order (DESIGN.md contract 2)."""
    folder = Path(folder)
    return sorted((p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in IMAGE_EXTENSIONS), key=lambda p: p.name)


def to_grey(image: np.ndarray) -> np.ndarray:
    """(H, W) uint8 from a grey (H, W) / (H, W, 1), BGR (H, W, 3) or BGRA (H, W, 4) image.

    16-bit images are scaled to 8 bits; float images are taken as 0..255.
    """
    a = np.asarray(image)
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[:, :, 0]
    if a.ndim == 3:
        if a.shape[2] == 3:
            a = cv2.cvtColor(a, cv2.COLOR_BGR2GRAY)
        elif a.shape[2] == 4:
            a = cv2.cvtColor(a, cv2.COLOR_BGRA2GRAY)
        else:
            raise ValueError(f"an image must have 1, 3 or 4 channels, got {a.shape[2]}")
    if a.ndim != 2:
        raise ValueError(f"an image must be (H, W) or (H, W, C), got shape {a.shape}")
    if a.dtype == np.uint8:
        return np.ascontiguousarray(a)
    if a.dtype == np.uint16:
        return (a >> 8).astype(np.uint8)
    if np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer):
        return np.clip(np.rint(a), 0, 255).astype(np.uint8)
    raise ValueError(f"unsupported image type {a.dtype}")


def read_grey(path) -> np.ndarray | None:
    """The image at ``path`` as (H, W) uint8 grey, or None when it is missing or cannot be decoded."""
    try:
        buf = np.fromfile(str(path), dtype=np.uint8)  # np.fromfile + imdecode: non-ASCII paths work too
    except OSError:
        return None
    if buf.size == 0:
        return None
    img = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE)
    return img if img is not None and img.size else None


def write_png(path, image: np.ndarray, compression: int = 1) -> None:
    """Write ``image`` as PNG (fast compression by default; frames are written once, read often)."""
    ok, buf = cv2.imencode(".png", image, [cv2.IMWRITE_PNG_COMPRESSION, int(compression)])
    if not ok:
        raise OSError(f"cannot encode {path} as PNG")
    buf.tofile(str(path))
