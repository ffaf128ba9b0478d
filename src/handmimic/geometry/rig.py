"""The camera rig: intrinsics, distortion and the pose of the right camera.

A :class:`Rig` is one camera (monocular) or two (stereo). Every 3-D point is in
millimetres in the **left camera frame** (OpenCV: x right, y down, z forward);
every 2-D point is a pixel ``(u, v) = (column, row)`` with the origin at the
top-left pixel centre (DESIGN.md, "Coordinate frames").

The right camera's pose follows OpenCV's ``stereoCalibrate``::

    x_right = R @ x_left + T        (T in mm)

Everything geometric goes through OpenCV: projection with the 5-coefficient
distortion model (``cv2.projectPoints``), undistortion (``cv2.undistortPoints``),
epipolar lines (``cv2.computeCorrespondEpilines``) and linear triangulation
(``cv2.triangulatePoints``); the paper's §3.3 uses the fundamental matrix of
the rig to search matches along epipolar lines and a standard triangulation for
the 3-D fingertips.

The file format is DESIGN.md contract 1 (OpenCV FileStorage YAML).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from handmimic.errors import HandmimicError

__all__ = ["Rig"]

# Iterate undistortion to convergence: OpenCV's default is a fixed 5 iterations,
# which leaves pixel-level errors towards the corners under strong distortion.
_UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-12)

_STEREO_KEYS = ("K2", "D2", "R", "T")


def _as_matrix(value, shape: tuple[int, ...], name: str) -> np.ndarray:
    """``value`` as a float64 array of ``shape`` (D and T accept any layout of the right size)."""
    a = np.asarray(value, dtype=np.float64)
    if len(shape) == 1:
        if a.size != shape[0] or (a.ndim > 1 and sorted(a.shape)[:-1] != [1] * (a.ndim - 1)):
            raise ValueError(f"{name} must have {shape[0]} elements (1x{shape[0]}), got shape {a.shape}")
        a = a.reshape(shape)
    elif a.shape != shape:
        raise ValueError(f"{name} must have shape {'x'.join(map(str, shape))}, got {'x'.join(map(str, a.shape))}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} holds a non-finite value")
    return a.copy()


def _pts(a, cols: int, name: str) -> np.ndarray:
    """An (N, cols) float64 array from an (N, cols), (cols,) or OpenCV-style (N, 1, cols) input."""
    a = np.asarray(a, dtype=np.float64)
    if a.ndim == 1 and a.shape[0] == cols:
        a = a[None, :]
    elif a.ndim == 3 and a.shape[1:] == (1, cols):
        a = a[:, 0, :]
    elif a.ndim == 1 and a.size == 0:
        a = a.reshape(0, cols)
    if a.ndim != 2 or a.shape[1] != cols:
        raise ValueError(f"{name} must have shape (N, {cols}), got {np.shape(a)}")
    return a


@dataclass
class Rig:
    """One or two pinhole cameras with OpenCV distortion; lengths in mm, pixels in px.

    Attributes
    ----------
    width, height : int
        Image size of both views, px.
    K1, K2 : (3, 3) float64
        Intrinsics of the left and right camera, px.
    D1, D2 : (5,) float64
        Distortion ``(k1, k2, p1, p2, k3)`` of the OpenCV model; zeros when omitted.
    R : (3, 3) float64
        Rotation from the left to the right camera frame.
    T : (3,) float64
        Translation, mm: ``x_right = R @ x_left + T``.

    ``K2``, ``D2``, ``R`` and ``T`` are ``None`` for a monocular rig.
    """

    width: int
    height: int
    K1: np.ndarray
    D1: np.ndarray | None = None
    K2: np.ndarray | None = None
    D2: np.ndarray | None = None
    R: np.ndarray | None = None
    T: np.ndarray | None = None
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        if int(self.width) != self.width or int(self.height) != self.height or self.width < 1 or self.height < 1:
            raise ValueError(f"image size must be positive integers, got {self.width}x{self.height}")
        self.width, self.height = int(self.width), int(self.height)
        self.K1 = _as_matrix(self.K1, (3, 3), "K1")
        self.D1 = np.zeros(5) if self.D1 is None else _as_matrix(self.D1, (5,), "D1")
        given = [k for k in _STEREO_KEYS if getattr(self, k) is not None]
        if given and (self.K2 is None or self.R is None or self.T is None):
            missing = [k for k in ("K2", "R", "T") if getattr(self, k) is None]
            raise ValueError(f"a stereo rig needs K2, R and T; {', '.join(missing)} missing")
        if self.K2 is not None:
            self.K2 = _as_matrix(self.K2, (3, 3), "K2")
            self.D2 = np.zeros(5) if self.D2 is None else _as_matrix(self.D2, (5,), "D2")
            self.R = _as_matrix(self.R, (3, 3), "R")
            self.T = _as_matrix(self.T, (3,), "T")
            if not np.allclose(self.R @ self.R.T, np.eye(3), atol=1e-6) or np.linalg.det(self.R) < 0:
                raise ValueError("R must be a rotation matrix (orthonormal, determinant +1)")
        for name in ("K1", "K2"):
            K = getattr(self, name)
            if K is not None and (K[0, 0] <= 0 or K[1, 1] <= 0 or not np.allclose(K[2], [0, 0, 1])):
                raise ValueError(f"{name} must be [[fx,s,cx],[0,fy,cy],[0,0,1]] with fx, fy > 0")

    # ------------------------------------------------------------------ basics
    @property
    def is_stereo(self) -> bool:
        """True when the rig has a right camera."""
        return self.K2 is not None

    @property
    def size(self) -> tuple[int, int]:
        """(width, height), px."""
        return self.width, self.height

    @property
    def baseline_mm(self) -> float:
        """Distance between the two optical centres, mm (0.0 for a monocular rig)."""
        return float(np.linalg.norm(self.T)) if self.is_stereo else 0.0

    def _view(self, view: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(K, D, R, T) of ``view`` as a map from the left camera frame."""
        if view == "left":
            return self.K1, self.D1, np.eye(3), np.zeros(3)
        if view == "right":
            if not self.is_stereo:
                raise ValueError("a monocular rig has no right view")
            return self.K2, self.D2, self.R, self.T
        raise ValueError(f"view must be 'left' or 'right', got {view!r}")

    def K(self, view: str = "left") -> np.ndarray:
        """Intrinsics (3, 3) of ``view``, px."""
        return self._view(view)[0]

    def D(self, view: str = "left") -> np.ndarray:
        """Distortion (5,) of ``view``."""
        return self._view(view)[1]

    def pose(self, view: str = "left") -> tuple[np.ndarray, np.ndarray]:
        """(R (3, 3), T (3,) mm) of ``view``: ``x_view = R @ x_left + T`` (identity and zeros for the left view)."""
        _, _, R, T = self._view(view)
        return R.copy(), T.copy()

    def camera_center(self, view: str = "left") -> np.ndarray:
        """Optical centre (3,) of ``view`` in the left camera frame, mm."""
        _, _, R, T = self._view(view)
        return -R.T @ T

    def projection_matrix(self, view: str = "left") -> np.ndarray:
        """``K [R | T]`` (3, 4) of ``view`` for points in the left camera frame (ideal pixels)."""
        K, _, R, T = self._view(view)
        return K @ np.hstack([R, T[:, None]])

    def has_distortion(self, view: str = "left") -> bool:
        """True when ``view``'s distortion coefficients are not all zero."""
        return bool(np.any(self._view(view)[1] != 0))

    # ------------------------------------------------------------- projection
    def project(self, points_mm, view: str = "left") -> np.ndarray:
        """Project 3-D points into ``view`` with its lens distortion (``cv2.projectPoints``).

        Parameters
        ----------
        points_mm : (N, 3)
            Points in the left camera frame, mm (in front of the camera).
        view : "left" | "right"

        Returns
        -------
        (N, 2) float64
            Pixel coordinates (u, v) in the (distorted) image, px. Points at or
            behind the camera (z <= 0 in its frame) give meaningless pixels; a
            NaN point gives NaN.
        """
        P = _pts(points_mm, 3, "points_mm")
        if len(P) == 0:
            return np.zeros((0, 2))
        K, D, R, T = self._view(view)
        rvec, _ = cv2.Rodrigues(R)
        uv, _ = cv2.projectPoints(P.reshape(-1, 1, 3), rvec, T.reshape(3, 1), K, D)
        return uv.reshape(-1, 2)

    def project_ideal(self, points_mm, view: str = "left") -> np.ndarray:
        """Like :meth:`project` but without distortion: (N, 2) ideal pixels, px."""
        P = _pts(points_mm, 3, "points_mm")
        _, _, R, T = self._view(view)
        x = (P @ R.T + T) @ self._view(view)[0].T
        return x[:, :2] / x[:, 2:3]

    def undistort_points(self, uv, view: str = "left") -> np.ndarray:
        """Remove lens distortion from observed pixels (``cv2.undistortPoints`` with ``P=K``).

        Parameters
        ----------
        uv : (N, 2)
            Pixels observed in the distorted image of ``view``, px.

        Returns
        -------
        (N, 2) float64
            The ideal (undistorted) pixels with the same ``K``, px; iterated to
            convergence, so ``undistort_points(project(X)) == project_ideal(X)``.
        """
        p = _pts(uv, 2, "uv")
        K, D, _, _ = self._view(view)
        if len(p) == 0:
            return np.zeros((0, 2))
        if not np.any(D):
            return p.copy()
        out = cv2.undistortPoints(p.reshape(-1, 1, 2), K, D, P=K, criteria=_UNDISTORT_CRITERIA)
        return out.reshape(-1, 2)

    def undistort_normalized(self, uv, view: str = "left") -> tuple[np.ndarray, np.ndarray]:
        """Both :meth:`normalized_points` and :meth:`undistort_points` of pixels ``uv`` (N, 2) of
        ``view`` from one ``cv2.undistortPoints`` call: ((N, 2) normalised coordinates, (N, 2) ideal
        px), each bit for bit what those two methods give (OpenCV maps the normalised point through
        ``P = K`` in double, as done here). For a caller that needs both of the same points (the
        stereo matcher: the ideal pixels for the epipolar geometry, the normalised coordinates for
        the triangulation)."""
        p = _pts(uv, 2, "uv")
        K, D, _, _ = self._view(view)
        if len(p) == 0:
            return np.zeros((0, 2)), np.zeros((0, 2))
        if not np.any(D):
            return (p - K[:2, 2]) @ np.linalg.inv(K[:2, :2]).T, p.copy()
        n = cv2.undistortPoints(p.reshape(-1, 1, 2), K, D, criteria=_UNDISTORT_CRITERIA).reshape(-1, 2)
        (k00, k01, k02), (k10, k11, k12), (k20, k21, k22) = K.tolist()
        ideal = []
        for x, y in n.tolist():
            ww = 1.0 / (k20 * x + k21 * y + k22)
            ideal.append(((k00 * x + k01 * y + k02) * ww, (k10 * x + k11 * y + k12) * ww))
        return n, np.array(ideal, float).reshape(-1, 2)

    def normalized_points(self, uv, view: str = "left", distorted: bool = True) -> np.ndarray:
        """(N, 2) normalised image coordinates ``(x/z, y/z)`` of pixels ``uv`` (N, 2) of ``view``."""
        p = _pts(uv, 2, "uv")
        K, D, _, _ = self._view(view)
        if len(p) == 0:
            return np.zeros((0, 2))
        if distorted and np.any(D):
            return cv2.undistortPoints(p.reshape(-1, 1, 2), K, D, criteria=_UNDISTORT_CRITERIA).reshape(-1, 2)
        return (p - K[:2, 2]) @ np.linalg.inv(K[:2, :2]).T

    # ------------------------------------------------------ epipolar geometry
    def essential(self) -> np.ndarray:
        """Essential matrix (3, 3): ``x_r^T E x_l = 0`` for normalised coordinates."""
        self._need_stereo("the essential matrix")
        t = self.T
        tx = np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]])
        return tx @ self.R

    def fundamental(self) -> np.ndarray:
        """Fundamental matrix (3, 3) of the rig for **undistorted** pixels (§3.3).

        ``[u_r, v_r, 1] @ F @ [u_l, v_l, 1] == 0`` for the ideal pixels of one 3-D
        point in the right and left views; ``F = K2^-T [T]x R K1^-1``, scaled to
        unit Frobenius norm.
        """
        F = np.linalg.inv(self.K2).T @ self.essential() @ np.linalg.inv(self.K1)
        return F / np.linalg.norm(F)

    def epipolar_lines(self, uv_left, view: str = "right") -> np.ndarray:
        """Epipolar lines of undistorted pixels of one view in the other view.

        Parameters
        ----------
        uv_left : (N, 2)
            Undistorted pixels in the left image (or in the right one with
            ``view="left"``), px.
        view : "right" | "left"
            The image the lines lie in.

        Returns
        -------
        (N, 3) float64
            Lines ``(a, b, c)`` with ``a*u + b*v + c = 0`` and ``a^2 + b^2 = 1``, so
            ``a*u + b*v + c`` is the signed distance of an undistorted pixel to the
            line, px (``cv2.computeCorrespondEpilines``).
        """
        p = _pts(uv_left, 2, "uv_left")
        if len(p) == 0:
            return np.zeros((0, 3))
        which = {"right": 1, "left": 2}.get(view)
        if which is None:
            raise ValueError(f"view must be 'left' or 'right', got {view!r}")
        lines = cv2.computeCorrespondEpilines(p.reshape(-1, 1, 2), which, self.fundamental())
        return lines.reshape(-1, 3).astype(np.float64)

    def triangulate(self, uv_left, uv_right, distorted: bool = True) -> np.ndarray:
        """3-D points from matched pixels in both views (§3.3, ``cv2.triangulatePoints``).

        Parameters
        ----------
        uv_left, uv_right : (N, 2)
            Matched pixels, px; observed (distorted) pixels unless
            ``distorted=False``, in which case they are already ideal pixels.

        Returns
        -------
        (N, 3) float64
            Points in the left camera frame, mm (linear DLT on normalised
            coordinates, after undistortion).
        """
        self._need_stereo("triangulation")
        a = self.normalized_points(uv_left, "left", distorted)
        b = self.normalized_points(uv_right, "right", distorted)
        if len(a) != len(b):
            raise ValueError(f"uv_left has {len(a)} points but uv_right has {len(b)}")
        if len(a) == 0:
            return np.zeros((0, 3))
        P1 = np.hstack([np.eye(3), np.zeros((3, 1))])
        P2 = np.hstack([self.R, self.T[:, None]])
        X = cv2.triangulatePoints(P1, P2, a.T.copy(), b.T.copy())
        return (X[:3] / X[3]).T

    def reprojection_error(self, points_mm, uv, view: str = "left") -> np.ndarray:
        """(N,) distance, px, between ``project(points_mm, view)`` and observed pixels ``uv`` (N, 2)."""
        return np.linalg.norm(self.project(points_mm, view) - _pts(uv, 2, "uv"), axis=1)

    def _need_stereo(self, what: str):
        if not self.is_stereo:
            raise ValueError(f"{what} needs a stereo rig; this rig is monocular")

    # ------------------------------------------------------- image remapping
    def undistort_maps(self, view: str = "left") -> tuple[np.ndarray, np.ndarray]:
        """``cv2.remap`` maps (H, W) float32 that turn the camera's **distorted** image into the ideal one.

        ``ideal = cv2.remap(distorted, *rig.undistort_maps(view), cv2.INTER_LINEAR)``;
        built with ``cv2.initUndistortRectifyMap`` (new camera matrix = K).
        """
        K, D, _, _ = self._view(view)
        key = ("undistort", view, K.tobytes(), D.tobytes())
        if key not in self._cache:
            self._cache[key] = cv2.initUndistortRectifyMap(K, D, None, K, (self.width, self.height), cv2.CV_32FC1)
        return self._cache[key]

    def distort_maps(self, view: str = "left", K_ideal=None) -> tuple[np.ndarray, np.ndarray]:
        """``cv2.remap`` maps (H, W) float32 that turn an **ideal** image into the distorted one.

        The inverse direction of :meth:`undistort_maps`: for every pixel of the
        camera's image, the maps hold where that pixel's ray lands in an ideal
        (distortion-free) image rendered with ``K_ideal`` (default: the view's K;
        pass a centred K to also move the principal point off centre). Each pixel
        is undistorted with ``cv2.undistortPoints`` iterated to convergence.
        """
        K, D, _, _ = self._view(view)
        Ki = K if K_ideal is None else _as_matrix(K_ideal, (3, 3), "K_ideal")
        key = ("distort", view, K.tobytes(), D.tobytes(), Ki.tobytes())
        if key not in self._cache:
            u, v = np.meshgrid(np.arange(self.width, dtype=np.float64), np.arange(self.height, dtype=np.float64))
            grid = np.stack([u.ravel(), v.ravel()], axis=1).reshape(-1, 1, 2)
            ideal = cv2.undistortPoints(grid, K, D, P=Ki, criteria=_UNDISTORT_CRITERIA).reshape(self.height, self.width, 2)
            self._cache[key] = (ideal[..., 0].astype(np.float32), ideal[..., 1].astype(np.float32))
        return self._cache[key]

    def distort_image(self, image: np.ndarray, view: str = "left", K_ideal=None, border: int = 0) -> np.ndarray:
        """The image the real (distorted) camera sees, from an ideal image rendered with ``K_ideal``.

        Parameters
        ----------
        image : (H, W) or (H, W, C)
            Ideal pinhole image of ``view`` (no distortion), rendered with
            ``K_ideal`` (default: the view's K), same size as the rig.
        border : int
            Value for pixels whose ray leaves the ideal image.

        Returns
        -------
        Same shape and dtype: a point at ``project_ideal(X)`` in ``image`` lands
        at ``project(X)`` in the result.
        """
        self._check_size(image)
        mx, my = self.distort_maps(view, K_ideal)
        return cv2.remap(image, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=border)

    def undistort_image(self, image: np.ndarray, view: str = "left") -> np.ndarray:
        """The ideal (undistorted, same K) image from the camera's distorted ``image`` (H, W[, C])."""
        self._check_size(image)
        return cv2.remap(image, *self.undistort_maps(view), cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)

    def _check_size(self, image):
        h, w = np.shape(image)[:2]
        if (w, h) != (self.width, self.height):
            raise ValueError(f"image is {w}x{h} but the rig is {self.width}x{self.height}")

    # ----------------------------------------------------------- construction
    @classmethod
    def ideal(
        cls,
        width: int = 640,
        height: int = 480,
        fx: float | None = None,
        fy: float | None = None,
        cx: float | None = None,
        cy: float | None = None,
        baseline_mm: float | None = 100.0,
        D1=None,
        D2=None,
        toe_in_deg: float = 0.0,
    ) -> "Rig":
        """A synthetic rig: two equal cameras side by side, the right one at ``+x``.

        Parameters
        ----------
        width, height : int
            Image size, px.
        fx, fy : float, optional
            Focal lengths, px; default a 60 deg horizontal field of view
            (``fx = width / 2 / tan(30 deg)``, 554.3 px at 640 wide), ``fy = fx``.
        cx, cy : float, optional
            Principal point, px; default the image centre ``((w-1)/2, (h-1)/2)``.
        baseline_mm : float or None
            Distance between the optical centres, mm; ``None`` or 0 gives a
            monocular rig.
        D1, D2 : (5,), optional
            Distortion of each camera; zeros by default.
        toe_in_deg : float
            Convergence, deg: the right camera turned about its y axis toward the
            left camera's optical axis (0 = parallel axes).

        The right camera's centre is ``C = [b, 0, 0]`` in the left frame, so
        ``T = -R @ C``.
        """
        fx = width / 2.0 / math.tan(math.radians(30.0)) if fx is None else float(fx)
        fy = fx if fy is None else float(fy)
        cx = (width - 1) / 2.0 if cx is None else float(cx)
        cy = (height - 1) / 2.0 if cy is None else float(cy)
        K = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
        if not baseline_mm:
            return cls(width, height, K, D1)
        a = math.radians(toe_in_deg)
        # R_y(+a): the right camera's optical axis R^T z = (-sin a, 0, cos a) turns toward -x, i.e. inward.
        R = np.array([[math.cos(a), 0.0, math.sin(a)], [0.0, 1.0, 0.0], [-math.sin(a), 0.0, math.cos(a)]])
        T = -R @ np.array([float(baseline_mm), 0.0, 0.0])
        return cls(width, height, K, D1, K.copy(), D2, R, T)

    def monocular(self) -> "Rig":
        """The left camera alone."""
        return Rig(self.width, self.height, self.K1, self.D1)

    def swapped(self) -> "Rig":
        """The same cameras with left and right exchanged (frames re-expressed in the new left camera)."""
        self._need_stereo("swapping views")
        return Rig(self.width, self.height, self.K2, self.D2, self.K1, self.D1, self.R.T, -self.R.T @ self.T)

    # --------------------------------------------------------------- file I/O
    def save(self, path) -> Path:
        """Write the rig as OpenCV FileStorage YAML (DESIGN.md contract 1); returns the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        # YAML whatever the file name ends with (OpenCV would pick XML for an unknown ending)
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE | cv2.FILE_STORAGE_FORMAT_YAML)
        if not fs.isOpened():
            raise HandmimicError(f"cannot write the rig file {path}; check that its folder is writable")
        try:
            fs.write("image_width", self.width)
            fs.write("image_height", self.height)
            fs.write("K1", self.K1)
            fs.write("D1", self.D1.reshape(1, 5))
            if self.is_stereo:
                fs.write("K2", self.K2)
                fs.write("D2", self.D2.reshape(1, 5))
                fs.write("R", self.R)
                fs.write("T", self.T.reshape(3, 1))
        finally:
            fs.release()
        return path

    @classmethod
    def load(cls, path) -> "Rig":
        """Read a rig file (DESIGN.md contract 1).

        Raises
        ------
        HandmimicError
            The file is missing or not FileStorage YAML/JSON/XML, or a key is
            missing or has the wrong shape; the message names the file and the key.
        """
        path = Path(path)
        if not path.is_file():
            raise HandmimicError(f"rig file {path} not found; make one with `handmimic calibrate stereo`")
        try:
            fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
            opened = fs.isOpened()
        except (cv2.error, SystemError) as e:  # the Python binding may wrap the parse error in SystemError
            cause = " ".join(str(e.__cause__ or e.__context__ or e).split())
            m = re.search(r"\((\d+)\): (.*?)'?\s*$", cause)  # OpenCV: "... in function 'FILE(LINE): WHAT'"
            where = f" (line {m.group(1)}: {m.group(2)})" if m else ""
            raise HandmimicError(f"rig file {path} is not valid OpenCV FileStorage YAML{where}") from None
        if not opened:
            raise HandmimicError(f"rig file {path} cannot be read as OpenCV FileStorage YAML")
        try:
            root = fs.root()
            if not root.isMap():
                raise HandmimicError(f"rig file {path} is not a map of keys (expected image_width, image_height, K1, D1, ...)")
            width = _read_int(fs, path, "image_width")
            height = _read_int(fs, path, "image_height")
            vals = {"K1": _read_mat(fs, path, "K1", (3, 3))}
            vals["D1"] = _read_mat(fs, path, "D1", (5,), required=False)
            stereo_present = [k for k in _STEREO_KEYS if not fs.getNode(k).empty()]
            if stereo_present:
                for k in ("K2", "R", "T"):
                    if fs.getNode(k).empty():
                        raise HandmimicError(
                            f"rig file {path} has {', '.join(stereo_present)} but no key {k}; "
                            f"a stereo rig needs K2, D2, R and T (a monocular one only K1, D1)"
                        )
                vals["K2"] = _read_mat(fs, path, "K2", (3, 3))
                vals["D2"] = _read_mat(fs, path, "D2", (5,), required=False)
                vals["R"] = _read_mat(fs, path, "R", (3, 3))
                vals["T"] = _read_mat(fs, path, "T", (3,))
        finally:
            fs.release()
        try:
            return cls(width, height, **vals)
        except ValueError as e:
            raise HandmimicError(f"rig file {path}: {e}") from None

    def __eq__(self, other) -> bool:
        if not isinstance(other, Rig):
            return NotImplemented
        if (self.width, self.height, self.is_stereo) != (other.width, other.height, other.is_stereo):
            return False
        keys = ("K1", "D1") + (_STEREO_KEYS if self.is_stereo else ())
        return all(np.array_equal(getattr(self, k), getattr(other, k)) for k in keys)

    def allclose(self, other: "Rig", rtol: float = 1e-9, atol: float = 1e-9) -> bool:
        """Same size, same kind and numerically equal matrices."""
        if (self.width, self.height, self.is_stereo) != (other.width, other.height, other.is_stereo):
            return False
        keys = ("K1", "D1") + (_STEREO_KEYS if self.is_stereo else ())
        return all(np.allclose(getattr(self, k), getattr(other, k), rtol=rtol, atol=atol) for k in keys)


def _read_int(fs, path: Path, key: str) -> int:
    node = fs.getNode(key)
    if node.empty():
        raise HandmimicError(f"rig file {path} has no key {key}")
    if not node.isInt() and not (node.isReal() and float(node.real()).is_integer()):
        raise HandmimicError(f"rig file {path}: key {key} must be an integer")
    v = int(node.real())
    if v < 1:
        raise HandmimicError(f"rig file {path}: key {key} must be positive, got {v}")
    return v


def _read_mat(fs, path: Path, key: str, shape: tuple[int, ...], required: bool = True):
    """Read ``key`` as an OpenCV matrix (or a plain YAML list) of ``shape``."""
    node = fs.getNode(key)
    if node.empty():
        if required:
            raise HandmimicError(f"rig file {path} has no key {key}")
        return None
    if node.isSeq():  # a hand-written YAML list: [[...], ...] or a flat list
        try:
            m = np.array(_seq_values(node), dtype=np.float64)
        except (TypeError, ValueError):
            m = None
    else:
        m = node.mat()
    want = "x".join(map(str, shape)) if len(shape) > 1 else f"1x{shape[0]}"
    if m is None:
        raise HandmimicError(f"rig file {path}: key {key} must be a {want} matrix")
    m = np.asarray(m, dtype=np.float64)
    if len(shape) == 1:
        ok = m.size == shape[0] and (m.ndim == 1 or min(m.shape) == 1) and m.ndim <= 2
    else:
        ok = m.shape == shape or (m.ndim == 1 and m.size == int(np.prod(shape)))
    if not ok:
        got = "x".join(map(str, m.shape))
        raise HandmimicError(f"rig file {path}: key {key} must be {want}, got {got}")
    if not np.all(np.isfinite(m)):
        raise HandmimicError(f"rig file {path}: key {key} holds a non-finite value")
    return m.reshape(shape)


def _seq_values(node):
    out = []
    for i in range(node.size()):
        n = node.at(i)
        if n.isSeq():
            out.append(_seq_values(n))
        elif n.isInt() or n.isReal():
            out.append(n.real())
        else:
            raise ValueError("not a number")
    return out
