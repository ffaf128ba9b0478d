"""Ground-truth stereo renderer: the hand model seen by the rig's cameras (issue 2, item 5).

:class:`StereoRenderer` builds one MuJoCo scene per rig and hand
(:mod:`handmimic.synth.scene`) and renders grey 8-bit views offscreen (EGL),
shadows off, on a black background or a plain wall, under one directional
light. The MuJoCo cameras are set from ``K``, ``R``, ``T`` so that
``rig.project(X, view)`` of a 3-D point of the model lands on its rendered
image (< 0.5 px, see tests/test_synth_render.py).

Lens distortion: the view is first rendered as an ideal pinhole image with
``K_ideal`` (the rig's K with the focal length reduced just enough that every
pixel of the distorted image sees into it), then remapped with
:meth:`Rig.distort_image`. An off-centre principal point is rendered directly
(MuJoCo ``principalpixel``), no remap needed.
"""

from __future__ import annotations

import cv2
import numpy as np

import handmimic  # noqa: F401  (sets MUJOCO_GL=egl before mujoco is imported)
from handmimic.errors import HandmimicError
from handmimic.geometry.rig import Rig
from handmimic.hand.model import FINGERS, HandParams, HandPose
from handmimic.synth.scene import MM, WALL_GROUP, HandScene, Look, build_mjcf, camera_xml

__all__ = ["StereoRenderer", "ideal_K"]

_HIDDEN = np.array([0.0, 0.0, -10.0])  # m, behind the cameras


def _gl_context(width: int, height: int):
    """An offscreen OpenGL context of at least ``width`` x ``height``.

    ``import handmimic`` picks EGL when there is no display; if mujoco was
    imported before that (so it chose GLFW, which needs a display), make the
    EGL context directly.
    """
    import os

    import mujoco

    try:
        chosen = getattr(mujoco, "GLContext", None)
        if not os.environ.get("DISPLAY") and (chosen is None or "glfw" in getattr(chosen, "__module__", "")):
            os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
            from mujoco.egl import GLContext

            return GLContext(width, height)
        return mujoco.GLContext(width, height)
    except Exception as e:  # no EGL/OSMesa/display: say what to do, not a GL traceback
        raise HandmimicError(
            f"cannot open an offscreen OpenGL context for the synthetic renderer ({type(e).__name__}: {e}); "
            "install EGL (libegl1) or OSMesa and set MUJOCO_GL=egl or osmesa") from None


def ideal_K(rig: Rig, view: str) -> np.ndarray:
    """The pinhole K (3, 3) to render ``view`` with before distorting it.

    The rig's own K when it has no distortion; otherwise the same principal
    point with the focal lengths scaled down (never up) so that every pixel of
    the distorted image, undistorted, falls inside the ideal image.
    """
    K, D = rig.K(view), rig.D(view)
    if not np.any(D):
        return K.copy()
    W, H = rig.width, rig.height
    n = 64
    u = np.linspace(0, W - 1, n)
    v = np.linspace(0, H - 1, n)
    border = np.concatenate([
        np.stack([u, np.zeros(n)], 1), np.stack([u, np.full(n, H - 1.0)], 1),
        np.stack([np.zeros(n), v], 1), np.stack([np.full(n, W - 1.0), v], 1)])
    xy = cv2.undistortPoints(border.reshape(-1, 1, 2), K, D,
                             criteria=(cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-12)).reshape(-1, 2)
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    s = 1.0
    for val, f, c, hi in ((xy[:, 0], fx, cx, W - 1.0), (xy[:, 1], fy, cy, H - 1.0)):
        neg, pos = val[val < 0], val[val > 0]
        if neg.size:
            s = min(s, float(np.min(c / (-f * neg))))
        if pos.size:
            s = min(s, float(np.min((hi - c) / (f * pos))))
    s *= 0.995  # a little margin for the bilinear remap at the very border
    Ki = K.copy()
    Ki[0, 0] *= min(s, 1.0)
    Ki[1, 1] *= min(s, 1.0)
    Ki[0, 1] = 0.0
    return Ki


class StereoRenderer:
    """Renders the hand (and optional marker spheres) as the rig's cameras see it.

    Parameters
    ----------
    rig : Rig
        Stereo or monocular; its size is the image size.
    hand_params : HandParams, optional
        The hand to draw (default: the adult default hand).
    look : Look, optional
        Shading, light, background, noise and blur.
    markers : int
        Number of extra marker spheres (for tests and overlays), each of
        ``marker_radius_mm``; placed per call of :meth:`render`.
    marker_radius_mm : float
    antialias : int
        Multisamples per pixel: 4 (default) smooth, anti-aliased edges; 0 none,
        about 2.5x faster (llvmpipe's multisampling has a large fixed cost per
        view) but with aliased edges that correlate less well between views.
        Both land on the rig's projection within 0.3 px.
    crop : bool
        Render only the window around the hand's projected bounding spheres
        (the camera's principal point and resolution are shifted to that
        window, so the pixels are those of a full render) and paste it into
        the empty view; several times faster for a hand that fills a part of
        the image.

    ``render(joints, pose)`` -> ``(left, right)``, (H, W) uint8 each; ``right``
    is None for a monocular rig. One GL context renders both views side by
    side in one offscreen buffer; close it with :meth:`close` (or use ``with``).
    """

    def __init__(self, rig: Rig, hand_params: HandParams | None = None, look: Look | None = None,
                 markers: int = 0, marker_radius_mm: float = 4.0, antialias: int = 4, crop: bool = True):
        import mujoco

        self.rig = rig
        self.params = hand_params or HandParams()
        self.look = look or Look()
        self.views = ("left", "right") if rig.is_stereo else ("left",)
        W, H = rig.width, rig.height
        self._K = {v: ideal_K(rig, v) for v in self.views}
        self._distort = {v: rig.has_distortion(v) for v in self.views}
        cams = []
        for v in self.views:
            _, _, R, T = rig._view(v)
            cams.append(camera_xml(v, self._K[v], R, T, W, H))
        xml = build_mjcf(self.params, cams, self.look, W, H, samples=antialias)
        if markers:
            r = marker_radius_mm * MM
            body = "".join(f'<body name="marker{i}" mocap="true" pos="0 0 -10"><geom type="sphere" size="{r:.9g}" '
                           f'material="skin"/></body>' for i in range(markers))
            xml = xml.replace("</worldbody>", body + "</worldbody>")
        self.xml = xml
        self.model = mujoco.MjModel.from_xml_string(xml)
        self.data = mujoco.MjData(self.model)
        self._scene = HandScene(self.model, self.params)
        self._markers = np.array([self.model.body_mocapid[mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, f"marker{i}")]
                                  for i in range(markers)], dtype=int)
        # One GL context and one offscreen buffer twice the width: both views are
        # drawn side by side (two viewports) and read back with one glReadPixels.
        n = len(self.views)
        self._gl = _gl_context(n * W, H)
        self._gl.make_current()
        self._con = mujoco.MjrContext(self.model, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._con)
        self._scn = mujoco.MjvScene(self.model, maxgeom=max(100, self.model.ngeom + 10))
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION,
                     mujoco.mjtRndFlag.mjRND_SKYBOX, mujoco.mjtRndFlag.mjRND_FOG, mujoco.mjtRndFlag.mjRND_HAZE):
            self._scn.flags[flag] = 0
        self._opt = mujoco.MjvOption()
        self._cam = mujoco.MjvCamera()
        self._cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._cam_id = {v: mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, v) for v in self.views}
        self._flat = np.empty(n * W * H * 3, dtype=np.uint8)
        self._rng = np.random.default_rng(self.look.seed)
        self._mujoco = mujoco
        self.crop = bool(crop)
        self._view_RT = {v: rig._view(v)[2:] for v in self.views}
        wall = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, "wall")
        self._geoms = np.array([g for g in range(self.model.ngeom) if g != wall], dtype=int)
        self._capsule = self.model.geom_type[self._geoms] == mujoco.mjtGeom.mjGEOM_CAPSULE
        self._half = self.model.geom_size[self._geoms, 1] / MM
        self._radius = np.where(self._capsule, self.model.geom_size[self._geoms, 0], self.model.geom_rbound[self._geoms]) / MM
        self.last_windows: dict[str, tuple[int, int, int, int]] = {}
        bid = lambda n: mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, n)  # noqa: E731
        self._own_body = {f: (bid(f"{f}2"), self.params.fingers[f].radii[2]) for f in FINGERS}
        self._own_body["wrist"] = (bid("palm"), 0.0)
        # the views with nothing in front of the background (black, or the plain wall)
        self.data.mocap_pos[:] = _HIDDEN
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)  # static cameras and light: once
        self._empty = {}
        self._empty = dict(zip(self.views, self._draw({v: (0, 0, W, H) for v in self.views})))

    # ------------------------------------------------------------------
    def render(self, joints: dict[str, float] | None, pose: HandPose | None,
               markers_mm: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:
        """The two views of the hand at ``joints`` (deg) and ``pose`` (palm -> left camera, mm).

        Parameters
        ----------
        joints, pose : the posture; ``pose=None`` hides the hand (markers only).
        markers_mm : (M, 3), optional
            Centres of the first M marker spheres, left camera frame, mm; the
            others are hidden.

        Returns
        -------
        left, right : (H, W) uint8 grey, right None for a monocular rig.
        """
        d = self.data
        if pose is None:
            d.mocap_pos[:] = _HIDDEN
        else:
            self._scene.apply(d, joints or {}, pose)
        if len(self._markers):
            d.mocap_pos[self._markers] = _HIDDEN
            if markers_mm is not None:
                m = np.asarray(markers_mm, float).reshape(-1, 3)
                if len(m) > len(self._markers):
                    raise ValueError(f"this renderer has {len(self._markers)} markers, got {len(m)} points")
                d.mocap_pos[self._markers[:len(m)]] = m * MM
                d.mocap_quat[self._markers] = [1.0, 0, 0, 0]
        if self._gl is None:
            raise RuntimeError("render called after close")
        self._mujoco.mj_kinematics(self.model, d)
        W, H = self.rig.width, self.rig.height
        windows = {v: self._window(v) if self.crop else (0, 0, W, H) for v in self.views}
        self.last_windows = windows
        ideal = self._draw(windows)
        out = [self._finish(img, v) for img, v in zip(ideal, self.views)]
        return out[0], (out[1] if len(out) > 1 else None)

    def visibility(self, points_mm: dict[str, np.ndarray], tol_mm: float = 1.0) -> dict[str, dict[str, bool]]:
        """Which points each camera sees, for the posture of the last :meth:`render`.

        A point outside the image is not visible. A fingertip point (``thumb``
        ... ``little``) is visible in a view when the ray from that camera's centre to it meets no part of the hand other than
        its own distal segment before the cap's surface (``tol_mm`` slack); the
        ``wrist`` point (inside the palm) when nothing but the palm body lies in
        front of it. Uses ``mujoco.mj_ray`` on the hand's geoms (not the wall).

        Returns ``{view: {name: bool}}``.
        """
        mj = self._mujoco
        group = np.ones(6, dtype=np.uint8)
        group[WALL_GROUP] = 0
        gid = np.array([-1], dtype=np.int32)
        out = {}
        for v in self.views:
            R, T = self._view_RT[v]
            C = -R.T @ T
            seen = {}
            for name, p in points_mm.items():
                if name in self._own_body:
                    body, r = self._own_body[name]
                else:
                    body, r = -1, 0.0
                p = np.asarray(p, float)
                u, w = self.rig.project(p[None], v)[0]
                if not (p @ R[2] + T[2] > 0 and 0 <= u <= self.rig.width - 1 and 0 <= w <= self.rig.height - 1):
                    seen[name] = False  # out of the image
                    continue
                vec = p - C
                dist = float(np.linalg.norm(vec))
                hit = mj.mj_ray(self.model, self.data, C * MM, vec / dist, group, 0, body, gid)
                seen[name] = bool(hit < 0 or hit / MM >= dist - r - tol_mm)
            out[v] = seen
        return out

    def _window(self, view: str) -> tuple[int, int, int, int]:
        """Pixel window (u0, v0, u1, v1) of the ideal image that holds every geom of the hand in ``view``."""
        W, H = self.rig.width, self.rig.height
        d = self.data
        c = d.geom_xpos[self._geoms] / MM  # mm, left camera frame
        ax = d.geom_xmat[self._geoms].reshape(-1, 3, 3)[:, :, 2]
        h = np.where(self._capsule, self._half, 0.0)[:, None]
        pts = np.concatenate([c + h * ax, c - h * ax])  # capsule ends (ellipsoids: their centre twice)
        rad = np.concatenate([self._radius, self._radius])
        R, T = self._view_RT[view]
        p = pts @ R.T + T
        keep = p[:, 2] > -1e3  # hidden geoms sit far behind the cameras
        p, rad = p[keep], rad[keep]
        if len(p) == 0:
            return (0, 0, 0, 0)
        z = p[:, 2]
        if np.any(z - rad < 5.0):  # something reaches the camera: no crop
            return (0, 0, W, H)
        K = self._K[view]
        u = K[0, 0] * p[:, 0] / z + K[0, 2]
        v = K[1, 1] * p[:, 1] / z + K[1, 2]
        # projected sphere radius, enlarged off axis (the outline is an ellipse), plus a margin
        rp = max(K[0, 0], K[1, 1]) * rad / (z - rad) * (1.0 + (p[:, 0] ** 2 + p[:, 1] ** 2) / z ** 2) + 3.0
        u0 = int(np.clip(np.floor(np.min(u - rp)), 0, W))
        u1 = int(np.clip(np.ceil(np.max(u + rp)) + 1, 0, W))
        v0 = int(np.clip(np.floor(np.min(v - rp)), 0, H))
        v1 = int(np.clip(np.ceil(np.max(v + rp)) + 1, 0, H))
        if u1 <= u0 or v1 <= v0:
            return (0, 0, 0, 0)
        if (u1 - u0) * (v1 - v0) > 0.7 * W * H:
            return (0, 0, W, H)
        return (u0, v0, u1, v1)

    def _draw(self, windows: dict[str, tuple[int, int, int, int]]) -> list[np.ndarray]:
        """Render each view's window (u0, v0, u1, v1) side by side, read them back with one call, paste.

        The window is rendered by a camera with the view's focal lengths, the
        principal point moved by (-u0, -v0) and the window's resolution, so its
        pixels are those of the full view.
        """
        mj = self._mujoco
        m = self.model
        W, H = self.rig.width, self.rig.height
        pitch = 1e-5  # the sensor pixel size of scene.camera_xml (only ratios matter)
        self._gl.make_current()
        x, hmax, rects = 0, 0, []
        for k, v in enumerate(self.views):
            u0, v0, u1, v1 = windows[v]
            cw, ch = u1 - u0, v1 - v0
            rects.append((k * W, cw, ch))
            if cw <= 0 or ch <= 0:
                continue
            K, cid = self._K[v], self._cam_id[v]
            m.cam_resolution[cid] = (cw, ch)
            m.cam_sensorsize[cid] = (cw * pitch, ch * pitch)
            m.cam_intrinsic[cid] = (K[0, 0] * pitch, K[1, 1] * pitch,
                                    ((cw - 1) / 2.0 - (K[0, 2] - u0)) * pitch, ((ch - 1) / 2.0 - (K[1, 2] - v0)) * pitch)
            self._cam.fixedcamid = cid
            mj.mjv_updateScene(m, self.data, self._opt, None, self._cam, mj.mjtCatBit.mjCAT_ALL, self._scn)
            mj.mjr_render(mj.MjrRect(k * W, 0, cw, ch), self._scn, self._con)
            x, hmax = k * W + cw, max(hmax, ch)
        out = []
        buf = None
        if x > 0 and hmax > 0:
            buf = self._flat[: x * hmax * 3].reshape(hmax, x, 3)
            mj.mjr_readPixels(buf, None, mj.MjrRect(0, 0, x, hmax), self._con)
        for (x0, cw, ch), v in zip(rects, self.views):
            u0, v0, u1, v1 = windows[v]
            img = self._empty[v].copy() if v in self._empty else np.zeros((H, W), np.uint8)
            if cw > 0 and ch > 0:
                # GL rows run bottom-up; the scene is grey, so any one channel will do
                img[v0:v1, u0:u1] = buf[:ch][::-1, x0:x0 + cw, 1]
            out.append(img)
        return out

    def _finish(self, img: np.ndarray, view: str) -> np.ndarray:
        """Distortion (remap of the ideal render), blur, then noise."""
        if self._distort[view]:
            border = int(round(255 * self.look.background))
            img = self.rig.distort_image(img, view, K_ideal=self._K[view], border=border)
        if self.look.blur_sigma > 0:
            img = cv2.GaussianBlur(img, (0, 0), self.look.blur_sigma)
        if self.look.noise_sigma > 0:
            # OpenCV's generator (4x faster than numpy's here), seeded from ours per image
            cv2.setRNGSeed(int(self._rng.integers(1 << 31)))
            n = np.empty(img.shape, np.float32)
            cv2.randn(n, 0.0, float(self.look.noise_sigma))
            img = cv2.add(img, n, dtype=cv2.CV_8U)  # rounds and saturates to 0..255
        return img

    def close(self) -> None:
        gl = getattr(self, "_gl", None)
        if gl is not None:
            gl.make_current()
            self._con.free()
            gl.free()
            self._gl = None

    def __enter__(self) -> "StereoRenderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
