"""Stereo calibration from chessboard image pairs (issue 2, item 3), all through OpenCV.

1. Detect the inner corners of the board in every image
   (``cv2.findChessboardCorners``) and refine them to sub-pixel accuracy
   (``cv2.cornerSubPix``).
2. Calibrate each camera on every image where its board was found
   (``cv2.calibrateCamera``, 5-coefficient distortion).
3. Calibrate the pair on the pairs where the board was found in both views
   (``cv2.stereoCalibrate`` with ``CALIB_FIX_INTRINSIC``), then refine all
   parameters jointly from that start (``CALIB_USE_INTRINSIC_GUESS``), keeping
   the refinement only when it lowers the stereo RMS.

The RMS values are re-projection errors in px. Pairs are matched in sorted
file-name order.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence as Seq

import cv2
import numpy as np

from handmimic.errors import HandmimicError
from handmimic.geometry.rig import Rig
from handmimic.io.images import read_grey

__all__ = ["MIN_PAIRS", "StereoCalibration", "calibrate_stereo", "detect_corners", "parse_board"]

log = logging.getLogger(__name__)

#: Fewest good pairs from which a rig is written.
MIN_PAIRS = 5

_SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-4)
_CALIB_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 200, 1e-9)


@dataclass
class StereoCalibration:
    """The result of :func:`calibrate_stereo`.

    Attributes
    ----------
    rig : Rig
        The calibrated rig (T in mm, in the units of ``square_mm``).
    rms_left, rms_right : float
        Re-projection RMS of each camera's own calibration, px.
    rms_stereo : float
        Re-projection RMS of the stereo calibration over both views, px.
    baseline_mm : float
        Distance between the optical centres, mm.
    used : list of str
        The pairs the stereo calibration used, as "left.jpg|right.jpg".
    skipped : list of (str, str)
        The pairs left out, with the reason.
    refined : bool
        Whether the joint refinement was kept.
    """

    rig: Rig
    rms_left: float
    rms_right: float
    rms_stereo: float
    baseline_mm: float
    used: list[str] = field(default_factory=list)
    skipped: list[tuple[str, str]] = field(default_factory=list)
    refined: bool = False

    def summary(self) -> str:
        """A few lines for people: each camera's RMS, the stereo RMS, the baseline and the skipped pairs."""
        lines = [
            f"pairs used: {len(self.used)} of {len(self.used) + len(self.skipped)}",
            f"left camera RMS:  {self.rms_left:.4f} px",
            f"right camera RMS: {self.rms_right:.4f} px",
            f"stereo RMS:       {self.rms_stereo:.4f} px",
            f"baseline:         {self.baseline_mm:.3f} mm",
        ]
        lines += [f"skipped {name}: {why}" for name, why in self.skipped]
        return "\n".join(lines)


def parse_board(text: str) -> tuple[int, int]:
    """``"9x6"`` -> (9, 6): inner corners per row and per column (each >= 2)."""
    parts = str(text).lower().replace("×", "x").split("x")
    try:
        if len(parts) != 2:
            raise ValueError
        cols, rows = int(parts[0]), int(parts[1])
    except ValueError:
        raise ValueError(f"board size must be COLSxROWS inner corners, e.g. 9x6, got {text!r}") from None
    if cols < 2 or rows < 2:
        raise ValueError(f"board size must have at least 2x2 inner corners, got {text!r}")
    return cols, rows


def _object_points(board: tuple[int, int], square_mm: float) -> np.ndarray:
    """(cols*rows, 3) float32 corner positions on the board plane z = 0, mm, row by row."""
    cols, rows = board
    g = np.zeros((rows * cols, 3), np.float32)
    g[:, :2] = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * float(square_mm)
    return g


def detect_corners(image: np.ndarray, board: tuple[int, int]) -> np.ndarray | None:
    """Inner corners (cols*rows, 1, 2) float32, px, refined to sub-pixel; None when the board is not found."""
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    found, corners = cv2.findChessboardCorners(image, board, flags=flags)
    if not found or corners is None or len(corners) != board[0] * board[1]:
        return None
    # Search window: about half a square, at most 11 px (OpenCV's sample value).
    d = np.linalg.norm(np.diff(corners.reshape(-1, 2), axis=0), axis=1)
    half = int(np.clip(np.median(d) * 0.4, 3, 11))
    return cv2.cornerSubPix(image, corners, (half, half), (-1, -1), _SUBPIX_CRITERIA)


def calibrate_stereo(
    left_paths: Seq,
    right_paths: Seq,
    board: tuple[int, int] | str = (9, 6),
    square_mm: float = 25.0,
    progress: bool | None = True,
    refine: bool = True,
) -> StereoCalibration:
    """Calibrate a stereo rig from chessboard photo pairs.

    Parameters
    ----------
    left_paths, right_paths : sequence of paths
        Images of the left and right camera; paired in sorted order.
    board : (cols, rows) or "9x6"
        Inner corners of the chessboard per row and per column.
    square_mm : float
        Side of one square, mm (sets the unit of T and the baseline).
    progress : bool or None
        Show a tqdm bar on stderr while detecting (None: only on a terminal).
    refine : bool
        Refine all parameters jointly after the fixed-intrinsics stereo step.

    Raises
    ------
    HandmimicError
        Different counts or image sizes of left and right, unreadable images in
        every pair, or fewer than :data:`MIN_PAIRS` pairs with the board found in
        both views.
    """
    if isinstance(board, str):
        try:
            board = parse_board(board)
        except ValueError as e:
            raise HandmimicError(str(e)) from None
    board = (int(board[0]), int(board[1]))
    if not (np.isfinite(square_mm) and square_mm > 0):
        raise HandmimicError(f"square size must be a positive length in mm, got {square_mm}")
    left_paths = sorted(Path(p) for p in left_paths)
    right_paths = sorted(Path(p) for p in right_paths)
    if not left_paths:
        raise HandmimicError("no left images given")
    if len(left_paths) != len(right_paths):
        raise HandmimicError(
            f"{len(left_paths)} left images but {len(right_paths)} right images; "
            "give the same number of each, paired in sorted order"
        )

    from tqdm import tqdm

    board_txt = f"{board[0]}x{board[1]}"
    pairs = list(zip(left_paths, right_paths))
    size = None
    obj = _object_points(board, square_mm)
    left_only, right_only, both = [], [], []  # (corners...) per kind of detection
    used, skipped = [], []
    bar = tqdm(pairs, desc=f"finding {board_txt} corners", unit="pair", disable=(None if progress is None else not progress), leave=False)
    for lp, rp in bar:
        name = f"{lp.name}|{rp.name}"
        li, ri = read_grey(lp), read_grey(rp)
        if li is None or ri is None:
            bad = lp if li is None else rp
            skipped.append((name, f"{bad.name} cannot be read"))
            continue
        if li.shape != ri.shape:
            raise HandmimicError(
                f"{lp} is {li.shape[1]}x{li.shape[0]} but {rp} is {ri.shape[1]}x{ri.shape[0]}; "
                "both cameras must have the same image size"
            )
        if size is None:
            size = li.shape[::-1]
        elif li.shape[::-1] != size:
            raise HandmimicError(
                f"{lp} is {li.shape[1]}x{li.shape[0]} but earlier images are {size[0]}x{size[1]}; "
                "all images must have the same size"
            )
        cl, cr = detect_corners(li, board), detect_corners(ri, board)
        if cl is not None:
            left_only.append(cl)
        if cr is not None:
            right_only.append(cr)
        if cl is not None and cr is not None:
            both.append((cl, cr))
            used.append(name)
        else:
            where = "either view" if cl is None and cr is None else ("the left view" if cl is None else "the right view")
            skipped.append((name, f"{board_txt} board not found in {where}"))
    bar.close()

    if len(both) < MIN_PAIRS:
        raise HandmimicError(
            f"the {board_txt} board was found in both views of only {len(both)} of {len(pairs)} pairs; "
            f"at least {MIN_PAIRS} are needed: check --board (inner corners, e.g. 9x6) and the images"
        )

    flags = 0
    rms_l, K1, D1, _, _ = cv2.calibrateCamera([obj] * len(left_only), left_only, size, None, None, flags=flags, criteria=_CALIB_CRITERIA)
    rms_r, K2, D2, _, _ = cv2.calibrateCamera([obj] * len(right_only), right_only, size, None, None, flags=flags, criteria=_CALIB_CRITERIA)
    pl = [c[0] for c in both]
    pr = [c[1] for c in both]
    objs = [obj] * len(both)
    rms_s, K1s, D1s, K2s, D2s, R, T, _, _ = cv2.stereoCalibrate(
        objs, pl, pr, K1, D1, K2, D2, size, flags=cv2.CALIB_FIX_INTRINSIC, criteria=_CALIB_CRITERIA
    )
    refined = False
    if refine:
        try:
            out = cv2.stereoCalibrate(
                objs, pl, pr, K1s.copy(), D1s.copy(), K2s.copy(), D2s.copy(), size,
                flags=cv2.CALIB_USE_INTRINSIC_GUESS, criteria=_CALIB_CRITERIA,
            )
        except cv2.error as e:  # a refinement that fails keeps the fixed-intrinsics result
            log.warning("joint stereo refinement failed (%s); keeping the fixed-intrinsics result", e)
        else:
            if out[0] < rms_s and np.all(np.isfinite(out[6])):
                rms_s, K1s, D1s, K2s, D2s, R, T = out[:7]
                refined = True
    rig = Rig(int(size[0]), int(size[1]), K1s, D1s.ravel()[:5], K2s, D2s.ravel()[:5], R, T.ravel())
    return StereoCalibration(
        rig=rig,
        rms_left=float(rms_l),
        rms_right=float(rms_r),
        rms_stereo=float(rms_s),
        baseline_mm=rig.baseline_mm,
        used=used,
        skipped=skipped,
        refined=refined,
    )
