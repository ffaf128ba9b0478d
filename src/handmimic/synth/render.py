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
from handmimic.geometry.rig import Rig
from handmimic.hand.model import HandParams, HandPose
from handmimic.synth.scene import MM, HandScene, Look, build_mjcf, camera_xml

__all__ = ["StereoRenderer", "ideal_K"]

_HIDDEN = np.array([0.0, 0.0, -10.0])  # m, behind the cameras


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
        Multisamples per pixel (0 = none, about twice as fast; 4 = smooth edges).

    ``render(joints, pose)`` -> ``(left, right)``, (H, W) uint8 each; ``right``
    is None for a monocular rig. One GL context renders both views side by
    side in one offscreen buffer; close it with :meth:`close` (or use ``with``).
    """

    def __init__(self, rig: Rig, hand_params: HandParams | None = None, look: Look | None = None,
                 markers: int = 0, marker_radius_mm: float = 4.0, antialias: int = 4):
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
        self._gl = mujoco.GLContext(n * W, H)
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
        self._rects = {v: mujoco.MjrRect(k * W, 0, W, H) for k, v in enumerate(self.views)}
        self._full = mujoco.MjrRect(0, 0, n * W, H)
        self._rgb = np.empty((H, n * W, 3), dtype=np.uint8)
        self._rng = np.random.default_rng(self.look.seed)
        self._mujoco = mujoco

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
        mj = self._mujoco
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
        mj.mj_kinematics(self.model, d)
        mj.mj_camlight(self.model, d)  # camera and light frames (not done by mj_kinematics)
        if self._gl is None:
            raise RuntimeError("render called after close")
        self._gl.make_current()
        for v in self.views:
            self._cam.fixedcamid = self._cam_id[v]
            mj.mjv_updateScene(self.model, d, self._opt, None, self._cam, mj.mjtCatBit.mjCAT_ALL, self._scn)
            mj.mjr_render(self._rects[v], self._scn, self._con)
        mj.mjr_readPixels(self._rgb, None, self._full, self._con)
        W = self.rig.width
        out = []
        for k, v in enumerate(self.views):
            # GL rows run bottom-up; the scene is grey, so any one channel will do
            img = np.ascontiguousarray(self._rgb[::-1, k * W:(k + 1) * W, 1])
            out.append(self._finish(img, v))
        return out[0], (out[1] if len(out) > 1 else None)

    def _finish(self, img: np.ndarray, view: str) -> np.ndarray:
        """Distortion (remap of the ideal render), blur, then noise."""
        if self._distort[view]:
            border = int(round(255 * self.look.background))
            img = self.rig.distort_image(img, view, K_ideal=self._K[view], border=border)
        if self.look.blur_sigma > 0:
            img = cv2.GaussianBlur(img, (0, 0), self.look.blur_sigma)
        if self.look.noise_sigma > 0:
            n = self._rng.standard_normal(img.shape, dtype=np.float32) * np.float32(self.look.noise_sigma)
            img = np.clip(img.astype(np.float32) + n + 0.5, 0, 255).astype(np.uint8)  # +0.5: round, not truncate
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
