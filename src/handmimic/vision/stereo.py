"""Stereo correspondence and triangulation of the tracked points (paper §3.3).

"Epipolar geometry is used to find correspondences between two views. In order
to reduce computational efforts, matching features are searched on the
epipolar line in the search window of the second image provided by KF by means
of normalized correlation. 3D fingertip coordinates are computed by a standard
triangulation algorithm."

For each point tracked in the left view, :meth:`StereoMatcher.match`

1. takes a patch around it from the left image (sub-pixel, ``cv2.getRectSubPix``;
   its size follows the fingertip radius, larger for the wrist whose texture is
   the forearm's edges);
2. correlates it (``cv2.matchTemplate``, normalised cross-correlation
   ``TM_CCOEFF_NORMED``) with the right image inside the right tracker's Kalman
   window, or, without one, along the epipolar segment of the plausible depths;
3. keeps only responses within ``band_px`` of the epipolar line (the line of
   the undistorted point through the rig's fundamental matrix, mapped into the
   distorted image by the local Jacobian of the lens model), takes the best,
   refines it to sub-pixel by a parabola and snaps it onto the line;
4. checks it against the right view's own tracker when its result is given:
   the tracker's point must lie within ``max_epipolar_px`` of the line and
   within ``max_agree_px`` of the correlation match, and the disparity must be
   continuous with the previous frame's (``max_disparity_jump_px``); otherwise
   the point is marked unreliable for this frame;
5. triangulates (undistortion included) with :meth:`Rig.triangulate`:
   millimetres in the left camera frame.

The "disparity" is measured along the epipolar line from the image of the
left ray's point at infinity, so it is defined for any rig, not only a
rectified one (for parallel cameras it is u_left - u_right).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from handmimic.errors import HandmimicError
from handmimic.geometry.rig import Rig

__all__ = ["StereoConfig", "StereoPoint", "StereoMatcher", "triangulate_points"]


@dataclass
class StereoConfig:
    """Settings of :class:`StereoMatcher` (px unless stated)."""

    patch_radius_factor: float = 1.0  # template half-size = this x the tip radius (more takes in the palm behind it)
    mask_radius_factor: float = 0.0  # fingertips: correlate only within this x the radius (0 = whole patch);
    # a flexed tip lies in front of the palm, whose edges shift against it between the views
    wrist_patch_factor: float = 5.5  # the wrist's template half-size, in fingertip radii
    default_radius_px: float = 8.0  # fingertip radius when no tracker result says it
    band_px: float = 1.5  # how far off the epipolar line a match may lie (calibration error)
    snap_to_line: bool = True  # move the match onto the epipolar line before triangulating
    min_score: float = 0.5  # normalised correlation below this: unreliable
    max_epipolar_px: float = 4.0  # the right tracker's point to the epipolar line
    max_agree_px: float = 6.0  # the right tracker's point to the correlation match
    max_disparity_jump_px: float = 20.0  # disparity change from the previous reliable frame
    reset_after: int = 5  # unreliable frames in a row after which the disparity history is dropped
    # without a disparity history, search the hand's depth range: this far in front of its
    # reference depth (a flexed finger comes toward the cameras) and this far behind
    hand_front_mm: float = 120.0
    hand_back_mm: float = 60.0
    acquire_score: float = 0.7  # a point without a disparity history needs this score to become reliable,
    confirm_frames: int = 3  # or min_score with the same disparity (within 3 px) this many frames in a row
    min_depth_mm: float = 150.0  # plausible depths when nothing else is known
    max_depth_mm: float = 2500.0
    # what is correlated: "grey" levels, or the "gradient" magnitude (the silhouette's edges
    # dominate it, which both views see around the same 3-D centre; shading inside a
    # rounded tip is seen from two directions and pulls the grey match toward the camera)
    feature: str = "gradient"
    use_tracker_point: bool = True  # triangulate with the right tracker's point when it passes the checks
    require_agreement: bool = False  # also require the right tracker's point within max_agree_px of the correlation match
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        for n in ("patch_radius_factor", "wrist_patch_factor", "default_radius_px", "band_px", "hand_front_mm",
                  "hand_back_mm",
                  "max_epipolar_px", "max_agree_px", "max_disparity_jump_px", "min_depth_mm"):
            if not float(getattr(self, n)) > 0:
                raise HandmimicError(f"stereo config: {n} must be > 0, got {getattr(self, n)!r}")
        if not -1.0 <= self.min_score < 1.0:
            raise HandmimicError(f"stereo config: min_score must be in [-1, 1), got {self.min_score!r}")
        if self.max_depth_mm <= self.min_depth_mm:
            raise HandmimicError("stereo config: max_depth_mm must exceed min_depth_mm")
        if self.feature not in ("grey", "gradient"):
            raise HandmimicError(f"stereo config: feature must be 'grey' or 'gradient', not {self.feature!r}")
        if int(self.reset_after) < 1 or int(self.confirm_frames) < 1:
            raise HandmimicError("stereo config: reset_after and confirm_frames must be integers >= 1")

    @classmethod
    def from_dict(cls, d: dict | None) -> "StereoConfig":
        d = dict(d or {})
        names = {f.name for f in dataclasses.fields(cls)}
        bad = sorted(set(d) - names)
        if bad:
            raise HandmimicError(f"stereo config: unknown key(s) {bad}; known keys are {sorted(names)}")
        try:
            return cls(**d)
        except TypeError as e:
            raise HandmimicError(f"stereo config: {e}") from None


@dataclass
class StereoPoint:
    """One point's stereo result.

    right : (u, v) px in the right image (distorted, as observed), or None.
    xyz : (3,) mm in the left camera frame, or None.
    reliable : the match passed every check of §3.3 this frame.
    epipolar_px : distance of the right tracker's point (else of the raw
        correlation peak) to the epipolar line, px; None when there is none.
    score : normalised correlation of the match (-1..1; 0 when not searched).
    disparity_px : along the epipolar line, from the image of the point at infinity, px.
    """

    right: tuple[float, float] | None
    xyz: np.ndarray | None
    reliable: bool
    epipolar_px: float | None
    score: float
    disparity_px: float | None = None


def triangulate_points(rig: Rig, left: dict, right: dict) -> dict:
    """Triangulate named pixel pairs: name -> (3,) mm (left camera frame) for names with both views."""
    names = [n for n in left if left.get(n) is not None and right.get(n) is not None]
    if not names:
        return {}
    X = rig.triangulate(np.array([left[n] for n in names], float), np.array([right[n] for n in names], float))
    return {n: X[i] for i, n in enumerate(names)}


def _finite_uv(p):
    if p is None:
        return None
    try:
        u, v = float(p[0]), float(p[1])
    except (TypeError, ValueError, IndexError):
        return None
    return (u, v) if math.isfinite(u) and math.isfinite(v) else None


class StereoMatcher:
    """Finds each left point's match in the right view and triangulates it (§3.3)."""

    def __init__(self, rig: Rig, config: StereoConfig | None = None):
        if not rig.is_stereo:
            raise HandmimicError("stereo matching needs a stereo rig (K2, D2, R, T in rig.yaml)")
        self.rig = rig
        self.config = config or StereoConfig()
        self._F = rig.fundamental()
        self._KR = rig.K2 @ rig.R
        self._masks: dict = {}
        self.reset()

    def reset(self) -> None:
        """Forget the disparity history (after the tracker re-initialises)."""
        self._disp: dict[str, float] = {}
        self._bad: dict[str, int] = {}
        self._cand: dict[str, tuple[float, int]] = {}  # unconfirmed disparity and its frame count
        self._ref_depth: float | None = None  # the hand's depth: this frame's wrist, else the last frame's points

    # -- geometry ---------------------------------------------------------------------
    def _line(self, uv_left_ideal):
        """Epipolar line (a, b, c), a^2+b^2 = 1, in the right view's ideal pixels."""
        x = np.array([uv_left_ideal[0], uv_left_ideal[1], 1.0])
        ln = self._F @ x
        return ln / math.hypot(ln[0], ln[1])

    def _ideal_right(self, uv):
        return self.rig.undistort_points(np.asarray(uv, float).reshape(-1, 2), "right")

    def _line_distorted(self, line, centre):
        """The line as a linear function of distorted right pixels near ``centre``: (A, B, C), A^2+B^2 = 1."""
        if not self.rig.has_distortion("right"):
            return line
        c = np.asarray(centre, float)
        pts = np.array([c, c + (1.0, 0.0), c + (0.0, 1.0)])
        q = self._ideal_right(pts)
        J = np.stack([q[1] - q[0], q[2] - q[0]], axis=1)  # d ideal / d distorted
        a, b, cc = line
        g = np.array([a, b]) @ J
        off = a * q[0, 0] + b * q[0, 1] + cc - g @ c
        n = math.hypot(g[0], g[1])
        return np.array([g[0] / n, g[1] / n, off / n])

    def _ray_pixels(self, uv_left_ideal, depths):
        """Distorted right pixels of the left ray at the given depths (mm): (N, 2)."""
        K1 = self.rig.K1
        x = (uv_left_ideal[0] - K1[0, 2] - K1[0, 1] * (uv_left_ideal[1] - K1[1, 2]) / K1[1, 1]) / K1[0, 0]
        y = (uv_left_ideal[1] - K1[1, 2]) / K1[1, 1]
        P = np.outer(depths, [x, y, 1.0])
        return self.rig.project(P, "right")

    def _inf_point(self, uv_left_ideal, line):
        """The image (ideal right px) of the left ray's point at infinity, and the line's direction."""
        d = np.linalg.solve(self.rig.K1, [uv_left_ideal[0], uv_left_ideal[1], 1.0])
        inf = self._KR @ d
        if abs(inf[2]) < 1e-12:
            return None, None
        return inf[:2] / inf[2], np.array([-line[1], line[0]])

    def _disparity_at(self, uv_left_ideal, line, z_mm):
        """Disparity (px) of the left ray's point at depth ``z_mm``."""
        K1 = self.rig.K1
        X = np.linalg.solve(K1, [uv_left_ideal[0], uv_left_ideal[1], 1.0]) * z_mm
        x = self.rig.K2 @ (self.rig.R @ X + self.rig.T)
        return self._disparity(uv_left_ideal, x[:2] / x[2], line) or 0.0

    def _disparity(self, uv_left_ideal, uv_right_ideal, line):
        """Distance along the epipolar line from the image of the ray's point at infinity, px."""
        K1 = self.rig.K1
        d = np.linalg.solve(K1, [uv_left_ideal[0], uv_left_ideal[1], 1.0])
        inf = self._KR @ d
        if abs(inf[2]) < 1e-12:
            return None
        pi = inf[:2] / inf[2]
        t = np.array([-line[1], line[0]])  # the line's direction
        return float(abs((np.asarray(uv_right_ideal) - pi) @ t))

    # -- the match ----------------------------------------------------------------------
    def match(self, left_grey: np.ndarray, right_grey: np.ndarray, left_points: dict,
              right_result=None, radius_px: float | None = None) -> dict[str, StereoPoint]:
        """Match and triangulate every named left point.

        Parameters
        ----------
        left_grey, right_grey : (H, W) uint8
            The two views (BGR is converted).
        left_points : dict
            name -> (u, v) px in the left image, or None.
        right_result : ViewResult, optional
            The right view's own tracker result this frame: its search windows
            (Kalman, §3.1) bound the search, its points must agree.
        radius_px : float, optional
            Fingertip radius in px (default: the right result's, else the config's).

        Returns
        -------
        dict name -> StereoPoint (every name of ``left_points``).
        """
        cfg = self.config
        L = _features(_grey(left_grey), cfg.feature)
        Rimg = _features(_grey(right_grey), cfg.feature)
        windows = dict(getattr(right_result, "windows", None) or {})
        rpoints = {}
        if right_result is not None and getattr(right_result, "state", "tracking") == "tracking":
            rpoints = dict(getattr(right_result, "points", None) or {})
        r = radius_px or getattr(right_result, "radius", None) or cfg.default_radius_px
        H, W = Rimg.shape[:2]
        pad = self._half("wrist", r, W, H)
        Rpad = cv2.copyMakeBorder(Rimg, pad, pad, pad, pad, cv2.BORDER_REPLICATE)
        out: dict[str, StereoPoint] = {}
        # the wrist first: its large patch is the most robust, and its depth then bounds the tips' search
        order = sorted(left_points, key=lambda n: n != "wrist")
        for name in order:
            uv = _finite_uv(left_points[name])
            if uv is None:
                out[name] = StereoPoint(None, None, False, None, 0.0)
                continue
            out[name] = self._match_one(name, L, Rpad, pad, (W, H), uv, windows.get(name),
                                        _finite_uv(rpoints.get(name)), r)
            if name == "wrist" and out[name].reliable:
                self._ref_depth = float(out[name].xyz[2])
        zs = [sp.xyz[2] for sp in out.values() if sp.reliable and sp.xyz is not None]
        if zs:
            self._ref_depth = float(np.median(zs))
        return {n: out[n] for n in left_points}

    def _mask(self, half: int, radius: float):
        rr = self.config.mask_radius_factor * radius
        if rr <= 0 or rr >= half:
            return None
        key = (half, round(rr, 1))
        if key not in self._masks:
            m = np.zeros((2 * half + 1, 2 * half + 1), np.float32)
            cv2.circle(m, (half, half), int(round(rr)), 1.0, -1)
            self._masks[key] = m
        return self._masks[key]

    def _half(self, name, radius, W, H) -> int:
        cfg = self.config
        half = int(math.ceil((cfg.wrist_patch_factor if name == "wrist" else cfg.patch_radius_factor) * radius))
        return max(3, min(half, (min(W, H) - 1) // 4))

    def _match_one(self, name, L, Rpad, pad, size, uv, window, tracked, radius):
        cfg = self.config
        W, H = size
        uvi = self.rig.undistort_points(np.array([uv]), "left")[0]
        line = self._line(uvi)
        half = self._half(name, radius, W, H)
        # the search region: the Kalman window, else the epipolar segment of plausible depths
        prev = self._disp.get(name)
        zlo, zhi = cfg.min_depth_mm, cfg.max_depth_mm
        if self._ref_depth is not None:
            zlo = max(zlo, self._ref_depth - cfg.hand_front_mm)
            zhi = min(zhi, self._ref_depth + cfg.hand_back_mm)
        if prev is not None:
            dlo, dhi = prev - cfg.max_disparity_jump_px, prev + cfg.max_disparity_jump_px
        else:
            d_a, d_b = self._disparity_at(uvi, line, zlo), self._disparity_at(uvi, line, zhi)
            dlo, dhi = min(d_a, d_b) - 1.0, max(d_a, d_b) + 1.0
        seg = self._ray_pixels(uvi, np.geomspace(zlo, zhi, 32))
        seg = seg[np.all(np.isfinite(seg), axis=1)]
        if window is not None:
            x0, y0, x1, y1 = (int(v) for v in window)
        elif len(seg):
            x0, y0 = np.floor(seg.min(0) - cfg.band_px - 1).astype(int)
            x1, y1 = np.ceil(seg.max(0) + cfg.band_px + 2).astype(int)
        else:
            return StereoPoint(None, None, False, None, 0.0)
        x0, y0, x1, y1 = max(0, x0), max(0, y0), min(W, x1), min(H, y1)
        if x1 - x0 < 1 or y1 - y0 < 1:
            return StereoPoint(None, None, False, None, 0.0)
        # response pixel (i, j) <-> a template centred at (x0 + j, y0 + i)
        o = pad - half  # Rpad column of original column x - half is x - half + pad
        region = Rpad[y0 + o:y1 + 2 * half + o, x0 + o:x1 + 2 * half + o]
        tpl = cv2.getRectSubPix(L, (2 * half + 1, 2 * half + 1), (float(uv[0]), float(uv[1])))
        if float(tpl.std()) < 1e-3:
            return StereoPoint(None, None, False, None, 0.0)  # a flat patch matches everywhere
        mask = self._mask(half, radius) if name != "wrist" else None
        res = cv2.matchTemplate(region, tpl, cv2.TM_CCOEFF_NORMED, mask=mask) if mask is not None else \
            cv2.matchTemplate(region, tpl, cv2.TM_CCOEFF_NORMED)
        res = np.nan_to_num(res, nan=-1.0, posinf=-1.0, neginf=-1.0)
        ys, xs = np.mgrid[y0:y0 + res.shape[0], x0:x0 + res.shape[1]]
        A, B, C = self._line_distorted(line, ((x0 + x1) / 2.0, (y0 + y1) / 2.0))
        dist = A * xs + B * ys + C
        # the disparity gate: continuity with the previous frame, else the hand's depth range
        pi, t = self._inf_point(uvi, line)
        disp_map = np.abs((xs - pi[0]) * t[0] + (ys - pi[1]) * t[1]) if pi is not None else None
        ok = np.abs(dist) <= cfg.band_px
        if disp_map is not None:
            ok &= (disp_map >= dlo) & (disp_map <= dhi)
        masked = np.where(ok, res, -2.0)
        k = int(np.argmax(masked))
        i, j = divmod(k, res.shape[1])
        score = float(masked[i, j])
        if score <= -2.0:
            return StereoPoint(None, None, False, None, 0.0)  # the line misses the window
        du = _parabola(res[i, j - 1], res[i, j], res[i, j + 1]) if 0 < j < res.shape[1] - 1 else 0.0
        dv = _parabola(res[i - 1, j], res[i, j], res[i + 1, j]) if 0 < i < res.shape[0] - 1 else 0.0
        m = np.array([x0 + j + du, y0 + i + dv])
        raw_epi = float(abs(A * m[0] + B * m[1] + C))
        if cfg.snap_to_line:
            m = m - (A * m[0] + B * m[1] + C) * np.array([A, B])
        mi = self._ideal_right(m)[0]
        disp = self._disparity(uvi, mi, line)
        if prev is not None:
            reliable = score >= cfg.min_score
        else:
            # (re)acquisition: a high score, or a decent one at a steady disparity
            c = self._cand.get(name)
            n = c[1] + 1 if (c is not None and disp is not None and abs(disp - c[0]) <= 3.0
                             and score >= cfg.min_score) else 1
            if disp is not None and score >= cfg.min_score:
                self._cand[name] = (disp, n)
            else:
                self._cand.pop(name, None)
            reliable = score >= max(cfg.min_score, cfg.acquire_score) or (
                score >= cfg.min_score and n >= cfg.confirm_frames)
        epi = raw_epi
        if tracked is not None:
            # the right view's own tracker: its point must lie on the epipolar line, at a disparity
            # continuous with the previous frame's (inside the hand's range without one)
            ti = self._ideal_right(tracked)[0]
            epi = float(abs(line[0] * ti[0] + line[1] * ti[1] + line[2]))
            d_t = self._disparity(uvi, ti, line)
            agree = math.hypot(tracked[0] - m[0], tracked[1] - m[1]) <= cfg.max_agree_px
            reliable = (epi <= cfg.max_epipolar_px and d_t is not None and dlo <= d_t <= dhi
                        and (agree or not cfg.require_agreement))
            if reliable and cfg.use_tracker_point:
                # the trackers localise the tip's disc centre in both views; the correlation of a
                # patch is pulled by the finger's body, which a wide baseline sees differently
                m, disp = np.asarray(tracked, float), d_t
        elif prev is not None and disp is not None and abs(disp - prev) > cfg.max_disparity_jump_px:
            reliable = False
        X = self.rig.triangulate(np.array([uv]), m[None])[0]
        xyz = X if np.all(np.isfinite(X)) and X[2] > 0 else None
        if xyz is None:
            reliable = False
        if reliable:
            self._disp[name] = disp
            self._bad[name] = 0
        else:
            self._bad[name] = self._bad.get(name, 0) + 1
            if self._bad[name] >= cfg.reset_after:
                self._disp.pop(name, None)
        return StereoPoint((float(m[0]), float(m[1])), xyz, bool(reliable), epi, score, disp)


def _parabola(a, b, c):
    """Vertex offset (-0.5..0.5) of the parabola through (-1, a), (0, b), (1, c)."""
    den = a - 2.0 * b + c
    if den >= 0:
        return 0.0
    return float(np.clip(0.5 * (a - c) / den, -0.5, 0.5))


def _features(img: np.ndarray, kind: str) -> np.ndarray:
    """The image that is correlated: float32 grey, or its gradient magnitude (Sobel after a light blur)."""
    f = img.astype(np.float32)
    if kind == "grey":
        return f
    f = cv2.GaussianBlur(f, (0, 0), 1.0)
    gx = cv2.Sobel(f, cv2.CV_32F, 1, 0, ksize=3)
    gy = cv2.Sobel(f, cv2.CV_32F, 0, 1, ksize=3)
    return cv2.magnitude(gx, gy)


def _grey(img):
    img = np.asarray(img)
    if img.ndim == 3:
        return cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    return img
