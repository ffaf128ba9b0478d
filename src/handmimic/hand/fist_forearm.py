"""The held palm turned with the forearm seen in both views (``PipelineConfig.palm_forearm``, 1 deg
a frame by default; None: off).

Why (session 8, issue 6): once every long finger is folded MapPalm
(:class:`~handmimic.hand.palm.MapPalm`) fits no tip and holds the palm's orientation, while the
hand keeps turning (the renderer's drift: up to +-6 deg about each camera axis, during the
closing). The folded tips cannot show that turn (each folded finger's three joints absorb it,
``hand/fist_palm.py``). The forearm can: it is a long, nearly straight silhouette below the wrist
that no finger covers, in both views.

What: in each view the forearm's two silhouette edges are found on scan lines across the forearm's
projected axis (palm frame y from ``-0.45 L`` to ``-1.6 L`` below the wrist point, L the MCP row's
height, placed with the current palm pose), where the blurred hand mask
(:func:`~handmimic.vision.segment.hand_mask`) falls through 0.5, sub-pixel, on undistorted
pixels. Each edge's 2-D line and the camera centre span a plane tangent to the forearm; for a
cylinder the axis lies in the plane bisecting the two tangent planes, so the two views' bisecting
planes meet along the axis' direction (exact for a circular cylinder under perspective; no stereo
match of points is needed, so the edges' contour generators differing between the views cost
nothing). The axis measured in the calibration frame (open hand, calibrated palm) is the
reference; while MapPalm holds, the held orientation turns by the smallest rotation that takes the
reference axis (carried by the held orientation) onto the measured one, at most ``palm_forearm``
deg a frame. This sees the palm's roll about the camera's z and its pitch about x; the turn about
the forearm's own axis (the camera's y for an upright hand) is not seen and stays held.

Assumption: the wrist does not bend while the fingers close (the palm turns with the forearm). The
renderer's hand is one rigid body with its forearm, so this holds there exactly; a real wrist may
flex or deviate, and then this turns the palm with the arm only (the bent part stays held, as
without this key). Beyond the paper (its §4.1 palm comes from the open hand only).

Measured (renderer's truth, last frame, CH seeds 0-5, palm pose of frame 0 placing the scans): the
measured axis is 0.1-1.4 deg from the truth's; the palm's turn left after the axis correction is
1.3-5.7 deg against 2.3-7.8 deg held (what remains is the turn about the forearm's axis).
Pipeline (1.0 against None on the same tree): CH + TIMR seeds 0-19 8 -> 16 of 40 (won CH s3, s6,
s10, s13, s14, s17, s18, TIMR s0, s8, s12, s17; lost CH s1, s16, TIMR s6), the same with 0.5 or
2.0 deg a frame; the last frame's palm 2-8 deg -> 0.3-7.8 deg off the truth, roll and pitch now
within 2 deg (what is left is the turn about the forearm's axis). The benchmark's table and the
held-out / off-default rows are in ``PipelineConfig.palm_forearm``'s docstring; the last frame's
palm against the truth, held-out CH + TIMR seeds 20-25: median 7.8 -> 1.5 deg (11 of 12 nearer,
CH s21 6.8 -> 7.3);
off-default (noise 8, ``--vary-look``, distortion, principal offset; CH + TIMR seeds 0-2) 2.2-9.9 ->
1.3-6.4 deg, all 6 nearer (the verdicts there fail on the folded tips' and the thumb's 2-D).
Cost: about 1.6 ms CPU a held frame (two mask crops blurred, 2 x 2 x 24 scans); ``bench speed``'s
TIMR seed 0 (load ~5, None / 1.0 alternated twice): CPU median 22.7, 23.1 -> 24.8, 26.5 ms.
Session 20 (speed, ``vision/speed20.py`` ``forearm_lean``, on): :func:`_axis_lean`, the same axis bit
for bit in less time (2.4-3.0 -> 1.4-1.6 ms a call replayed; the pipeline's lockstep 1.53 -> 0.95 ms a
frame): where the old code's time went (a call, load ~7) the scans' NumPy broadcasting ~1.5 ms
(two views), the four line fits ~1.3 (full SVDs, ``np.median``), the two blurs ~0.5.

Tried and dropped: the turn about the forearm's axis from the palm's little-finger-side edge
(triangulated on both views' silhouettes, its angle about the forearm's 3-D axis against the
calibration frame's): right in sign in 5 of CH seeds 0-7 only, 2-6 deg off (the rounded edge's
contour generator and the oblique epipolar crossing). The thumb's side is the thumb's outline, not
the palm's.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from handmimic.hand.model import HandPose

_Y0, _Y1, _N = -0.45, -1.6, 24  # the scanned stretch of the forearm (palm y in MCP-row heights), scans


def _scan_sides(mask_f: np.ndarray, cs: np.ndarray, u: np.ndarray, half_w: float) -> tuple[list, list]:
    """Where the blurred mask ``mask_f`` (float32 0..1) falls through 0.5 going out from each centre of
    ``cs`` (K, 2 px) perpendicular to the unit image direction ``u``, on both sides (+1, -1): two
    lists of K points (px) or None where the scan leaves the image, does not start inside the hand
    (0.4 ``half_w`` out) or finds no edge within 2.2 ``half_w``. One ``cv2.remap`` for the 2 K scans
    (speed, session 9: each scan's samples and arithmetic those of the one-side-at-a-time scan it
    replaced)."""
    n = np.array([-u[1], u[0]])
    steps = np.arange(0.0, 2.2 * half_w, 0.5)
    K = len(cs)
    ns = np.stack([n, -n])  # (2, 2): side +1, side -1
    pts = cs[None, :, None, :] + steps[None, None, :, None] * ns[:, None, None, :]  # (2, K, S, 2)
    pts = pts.reshape(2 * K, len(steps), 2)
    H, W = mask_f.shape
    inside = ((pts[..., 0] >= 0) & (pts[..., 0] < W - 1) & (pts[..., 1] >= 0) & (pts[..., 1] < H - 1)).all(1)
    vals = cv2.remap(mask_f, pts[..., 0].astype(np.float32), pts[..., 1].astype(np.float32), cv2.INTER_LINEAR)
    start = int(0.4 * half_w / 0.5)
    if start < 1 or start >= vals.shape[1]:
        return [None] * K, [None] * K
    e, ok = _crossings(vals, pts, inside, start)
    out = [e[k] if ok[k] else None for k in range(2 * K)]
    return out[:K], out[K:]


def _crossings(vals: np.ndarray, pts: np.ndarray, inside: np.ndarray, start: int):
    """The scans' edges from their sampled mask ``vals`` (n, S) float32 at ``pts`` (n, S, 2) px: the
    first sample from ``start`` on below 0.5 and the linear crossing before it, (n, 2); and whether
    each scan found one, starting inside the hand and staying ``inside`` the image (n,) bool."""
    below = vals[:, start:] < 0.5
    j = start + np.argmax(below, axis=1)  # the first step outside (where there is one)
    ok = inside & (vals[:, start] >= 0.5) & below.any(1)
    rows = np.arange(len(vals))
    a, b = vals[rows, j - 1].astype(float), vals[rows, j].astype(float)
    f = np.where(a != b, (a - 0.5) / np.where(a != b, a - b, 1.0), 0.0)
    e = pts[rows, j - 1] + f[:, None] * (pts[rows, j] - pts[rows, j - 1])
    return e, ok


def _cross3(a, b) -> np.ndarray:
    """``np.cross`` of two 3-vectors (the same products and differences, without its axis handling)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _fit_line(P: np.ndarray):
    """Centre and unit direction of a 2-D line through points P (N, 2), one outlier pass."""
    c = P.mean(0)
    d = np.linalg.svd(P - c)[2][0]
    r = (P - c) @ np.array([-d[1], d[0]])
    keep = np.abs(r) < max(1.0, 3.0 * float(np.median(np.abs(r))))
    if keep.sum() >= 4 and not keep.all():
        P = P[keep]
        c = P.mean(0)
        d = np.linalg.svd(P - c)[2][0]
    return c, d


_LEAN = [True]  # forearm_axis by _axis_lean (speed20 "forearm_lean"; off: the code below)


def forearm_axis(images: dict, masks: dict, rig, pose: HandPose, params, min_edge: int = 6):
    """The forearm's axis direction (unit (3,), left camera frame, pointing toward the hand), or None.

    images : unused beyond their shape (kept for callers that pass frames); masks : view -> uint8 hand
    mask (H, W) of that view; pose : the palm pose placing the scans; params : HandParams (MCP roots,
    forearm radius and length, mm)."""
    if _LEAN[0]:
        return _axis_lean(masks, rig, pose, params, min_edge)
    fp = params.fingers
    top = float(np.mean([fp[f].root[1] for f in ("index", "middle", "ring", "little")]))
    xc = float(fp["index"].root[0] + fp["little"].root[0]) / 2.0
    ys = np.linspace(_Y0 * top, max(_Y1 * top, -0.9 * params.forearm_length), _N)
    P = np.array([[xc, y, 0.0] for y in ys] + [[xc + params.forearm_radius, ys[0], 0.0]])
    X = (np.asarray(pose.R, float) @ P.T).T + np.asarray(pose.t, float)
    bis = []
    for view in ("left", "right"):
        got = _view_crop(masks, rig, X, view)
        if got is None:
            return None
        q, half_w, u, m, x0, y0 = got
        Ki = np.linalg.inv(rig.K(view))
        cen = rig.undistort_points(q[:1], view)[0]
        rm = Ki @ np.array([cen[0], cen[1], 1.0])
        normals = []
        for es in _scan_sides(m, q[:_N] - np.array([x0, y0], float), u, half_w):  # sides +1, -1
            pts = [e + np.array([x0, y0], float) for e in es if e is not None]
            if len(pts) < min_edge:
                return None
            c, d = _fit_line(rig.undistort_points(np.array(pts), view))
            r1 = Ki @ np.array([*(c - 40.0 * d), 1.0])
            r2 = Ki @ np.array([*(c + 40.0 * d), 1.0])
            nn = _cross3(r1, r2)
            nn /= np.linalg.norm(nn)
            normals.append(nn if nn @ rm > 0 else -nn)  # the axis on the plane's positive side
        Rv, _ = rig.pose(view)
        b = Rv.T @ (normals[0] - normals[1])  # the bisecting plane's normal, left camera frame
        if not np.linalg.norm(b) > 1e-9:
            return None
        bis.append(b / np.linalg.norm(b))
    return _axis_of(bis, pose)


# -- (speed, session 20) the same axis with less NumPy overhead ------------------------------------
_SCAN_P: dict = {}  # (top, xc, forearm length, forearm radius) -> the scan centres' palm-frame points
_KINV: dict = {}  # (view, K's bytes) -> np.linalg.inv(K)


def _scan_points(params) -> np.ndarray:
    """:func:`forearm_axis`'s palm-frame points (the ``_N`` scan centres and the radius point), built
    once per forearm geometry (the same values: the same expressions of the same floats)."""
    fp = params.fingers
    top = float(np.mean([fp[f].root[1] for f in ("index", "middle", "ring", "little")]))
    xc = float(fp["index"].root[0] + fp["little"].root[0]) / 2.0
    key = (top, xc, float(params.forearm_length), float(params.forearm_radius))
    P = _SCAN_P.get(key)
    if P is None:
        ys = np.linspace(_Y0 * top, max(_Y1 * top, -0.9 * params.forearm_length), _N)
        P = np.array([[xc, y, 0.0] for y in ys] + [[xc + params.forearm_radius, ys[0], 0.0]])
        P.setflags(write=False)
        if len(_SCAN_P) > 16:
            _SCAN_P.clear()
        _SCAN_P[key] = P
    return P


def _kinv(rig, view: str) -> np.ndarray:
    """``np.linalg.inv(rig.K(view))``, kept per intrinsics (the same matrix: the same call once)."""
    K = rig.K(view)
    key = (view, np.asarray(K, float).tobytes())
    Ki = _KINV.get(key)
    if Ki is None:
        Ki = np.linalg.inv(K)
        Ki.setflags(write=False)
        if len(_KINV) > 16:
            _KINV.clear()
        _KINV[key] = Ki
    return Ki


def _scan_pts_py(cs, off, wmax, hmax):
    """(compiled) :func:`_scan_sides_lean`'s samples ``cs[k] + off[side, s]`` (2 K, S, 2), their
    float32 maps, and each scan's "inside" (every sample within [0, wmax) x [0, hmax)), from its ends."""
    K, S = cs.shape[0], off.shape[1]
    pts = np.empty((2 * K, S, 2))
    mx = np.empty((2 * K, S), np.float32)
    my = np.empty((2 * K, S), np.float32)
    inside = np.empty(2 * K, np.bool_)
    for side in range(2):
        for k in range(K):
            i = side * K + k
            for s in range(S):
                x = cs[k, 0] + off[side, s, 0]
                y = cs[k, 1] + off[side, s, 1]
                pts[i, s, 0] = x
                pts[i, s, 1] = y
                mx[i, s] = x
                my[i, s] = y
            a0, a1, b0, b1 = pts[i, 0, 0], pts[i, 0, 1], pts[i, S - 1, 0], pts[i, S - 1, 1]
            inside[i] = (min(a0, b0) >= 0 and min(a1, b1) >= 0 and max(a0, b0) < wmax and max(a1, b1) < hmax)
    return pts, mx, my, inside


def _scan_tail_py(vals, pts, start):
    """(compiled) :func:`_scan_sides_lean`'s edges from the sampled mask ``vals`` (2 K, S) float32:
    the first sample from ``start`` on below 0.5, the crossing by the same arithmetic as NumPy's path."""
    n, S = vals.shape
    e = np.zeros((n, 2))
    ok = np.zeros(n, np.bool_)
    for i in range(n):
        j, found = start, False  # (np.argmax of an all-False row: 0; the row is not found)
        for s in range(start, S):
            if vals[i, s] < 0.5:
                j, found = s, True
                break
        a, b = np.float64(vals[i, j - 1]), np.float64(vals[i, j])
        f = (a - 0.5) / (a - b) if a != b else 0.0
        e[i, 0] = pts[i, j - 1, 0] + f * (pts[i, j, 0] - pts[i, j - 1, 0])
        e[i, 1] = pts[i, j - 1, 1] + f * (pts[i, j, 1] - pts[i, j - 1, 1])
        ok[i] = found and vals[i, start] >= 0.5
    return e, ok


from handmimic._numba import Switch, jit  # noqa: E402

_scan_pts = jit(_scan_pts_py)
_scan_tail = jit(_scan_tail_py)
_fast = Switch()  # the compiled scan (speed20 "forearm_lean" with numba; tests compare the paths)


def _scan_sides_lean(mask_f: np.ndarray, cs: np.ndarray, u: np.ndarray, half_w: float):
    """:func:`_scan_sides` as arrays: (edges (2 K, 2) px, found (2 K,) bool), rows 0..K-1 side +1,
    K..2K-1 side -1; the rows found are the points :func:`_scan_sides` lists (bit for bit). Cheaper
    the same way: the step offsets ``steps * n`` made once per side and step (not per scan: the same
    products), and a scan's "inside the image" from its two ends (a scan's samples are monotonic in
    each coordinate: ``c + s n`` with the steps ``s`` increasing, and rounding is monotonic, so the
    first and last samples hold each coordinate's extremes)."""
    n = np.array([-u[1], u[0]])
    steps = np.arange(0.0, 2.2 * half_w, 0.5)
    K, S = len(cs), len(steps)
    ns = np.stack([n, -n])  # (2, 2): side +1, side -1
    off = steps[None, :, None] * ns[:, None, :]  # (2, S, 2)
    H, W = mask_f.shape
    if _fast.enabled():
        pts, mx, my, inside = _scan_pts(np.ascontiguousarray(cs, np.float64), off, float(W - 1), float(H - 1))
        vals = cv2.remap(mask_f, mx, my, cv2.INTER_LINEAR)
        start = int(0.4 * half_w / 0.5)
        if start < 1 or start >= vals.shape[1]:
            return np.zeros((2 * K, 2)), np.zeros(2 * K, bool)
        e, ok = _scan_tail(vals, pts, start)
        return e, ok & inside
    pts = (cs[None, :, None, :] + off[:, None, :, :]).reshape(2 * K, S, 2)
    lo, hi = pts[:, 0], pts[:, -1]  # (2 K, 2) each: the scans' ends
    inside = ((np.minimum(lo, hi) >= 0).all(1) & (np.maximum(lo[:, 0], hi[:, 0]) < W - 1)
              & (np.maximum(lo[:, 1], hi[:, 1]) < H - 1))
    vals = cv2.remap(mask_f, pts[..., 0].astype(np.float32), pts[..., 1].astype(np.float32), cv2.INTER_LINEAR)
    start = int(0.4 * half_w / 0.5)
    if start < 1 or start >= vals.shape[1]:
        return np.zeros((2 * K, 2)), np.zeros(2 * K, bool)
    return _crossings(vals, pts, inside, start)


def _median(x: np.ndarray) -> float:
    """``float(np.median(x))`` of a 1-D float array (the middle value, or the two middles' sum / 2.0,
    as NumPy's mean of the two; NaN: NumPy's own answer)."""
    s = np.sort(x)
    n = len(s)
    if n == 0 or s[-1] != s[-1]:
        return float(np.median(x))
    h = n // 2
    return float(s[h]) if n % 2 else float((s[h - 1] + s[h]) / 2.0)


def _fit_line_lean(P: np.ndarray):
    """:func:`_fit_line` (the same centre and direction bit for bit): the SVD's thin form (its first
    right singular vector equal to the full form's; measured on 20000 random point sets) and
    :func:`_median`."""
    c = P.mean(0)
    d = np.linalg.svd(P - c, full_matrices=False)[2][0]
    r = (P - c) @ np.array([-d[1], d[0]])
    keep = np.abs(r) < max(1.0, 3.0 * _median(np.abs(r)))
    if keep.sum() >= 4 and not keep.all():
        P = P[keep]
        c = P.mean(0)
        d = np.linalg.svd(P - c, full_matrices=False)[2][0]
    return c, d


def _axis_lean(masks: dict, rig, pose: HandPose, params, min_edge: int):
    """:func:`forearm_axis`'s answer (bit for bit; ``tests/test_hand_fist_forearm.py``) with less
    overhead (speed, session 20): the scan points kept per forearm geometry, ``inv(K)`` per
    intrinsics, :func:`_scan_sides_lean`, one undistortion per view for the centre and both edges
    (``cv2.undistortPoints`` maps each point on its own), :func:`_fit_line_lean`."""
    P = _scan_points(params)
    X = (np.asarray(pose.R, float) @ P.T).T + np.asarray(pose.t, float)
    bis = []
    for view in ("left", "right"):
        got = _view_crop(masks, rig, X, view)
        if got is None:
            return None
        q, half_w, u, m, x0, y0 = got
        Ki = _kinv(rig, view)
        org = np.array([x0, y0], float)
        e, ok = _scan_sides_lean(m, q[:_N] - org, u, half_w)
        k1, k2 = int(ok[:_N].sum()), int(ok[_N:].sum())
        if k1 < min_edge or k2 < min_edge:
            return None
        und = rig.undistort_points(np.concatenate([q[:1], e[ok] + org]), view)
        cen = und[0]
        rm = Ki @ np.array([cen[0], cen[1], 1.0])
        normals = []
        for pts in (und[1:1 + k1], und[1 + k1:]):  # sides +1, -1
            c, d = _fit_line_lean(pts)
            r1 = Ki @ np.array([*(c - 40.0 * d), 1.0])
            r2 = Ki @ np.array([*(c + 40.0 * d), 1.0])
            nn = _cross3(r1, r2)
            nn /= np.linalg.norm(nn)
            normals.append(nn if nn @ rm > 0 else -nn)
        Rv = rig._view(view)[2]  # (rig.pose's R without its copy)
        b = Rv.T @ (normals[0] - normals[1])
        if not np.linalg.norm(b) > 1e-9:
            return None
        bis.append(b / np.linalg.norm(b))
    return _axis_of(bis, pose)


def _view_crop(masks: dict, rig, X: np.ndarray, view: str):
    """One view's scan set-up for :func:`forearm_axis` and :func:`_axis_lean`: the projected scan
    centres ``q`` (the radius point last), the forearm's half width in px, the axis's unit
    direction ``u`` in the image, and the blurred mask crop ``m`` with its origin ``(x0, y0)``;
    None where the forearm is too thin or the box too small."""
    q = rig.project(X, view)
    half_w = float(np.linalg.norm(q[-1] - q[0]))
    ax = q[1] - q[0]
    if not half_w > 2.0 or not np.linalg.norm(ax) > 0:
        return None
    u = ax / np.linalg.norm(ax)
    # only the box the scans can reach is blurred (2.2 half_w from any centre: a scan leaves
    # the box only where the box meets the image border)
    H, W = masks[view].shape[:2]
    r = 2.2 * half_w + 4.0
    x0, y0 = max(0, int(q[:-1, 0].min() - r)), max(0, int(q[:-1, 1].min() - r))
    x1, y1 = min(W, int(q[:-1, 0].max() + r) + 1), min(H, int(q[:-1, 1].max() + r) + 1)
    if x1 - x0 < 4 or y1 - y0 < 4:
        return None
    m = cv2.GaussianBlur(masks[view][y0:y1, x0:x1].astype(np.float32) * (1.0 / 255.0), (0, 0), 1.0)
    return q, half_w, u, m, x0, y0


def _axis_of(bis: list, pose: HandPose):
    """The forearm axis from the two views' bisecting-plane normals (left camera frame): their
    cross product, signed along the palm's +y; None where the planes are (nearly) parallel."""
    a = _cross3(bis[0], bis[1])
    if not np.linalg.norm(a) > 1e-3:  # the two bisecting planes (nearly) parallel
        return None
    a /= np.linalg.norm(a)
    return a if a @ np.asarray(pose.R)[:, 1] > 0 else -a


def min_rotation(a, b) -> np.ndarray:
    """The smallest rotation (3, 3) taking unit vector ``a`` onto unit vector ``b``."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    v = _cross3(a, b)
    s = float(np.linalg.norm(v))
    if s < 1e-12:
        return np.eye(3)
    k = v / s
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    th = math.atan2(s, float(a @ b))
    return np.eye(3) + math.sin(th) * K + (1.0 - math.cos(th)) * (K @ K)


def _masks(pipe, images):
    from handmimic.vision.segment import hand_mask

    out = {}
    for view, tr, img in (("left", pipe.left_tracker, images[0]), ("right", pipe.right_tracker, images[1])):
        bg = getattr(tr, "bg", None)
        if bg is None or img is None:
            return None
        out[view] = hand_mask(img, bg)
    return out


def reference(pipe, images) -> np.ndarray | None:
    """The forearm's axis in the calibrated pose (called once, on the frame that calibrates)."""
    cal = pipe.palm.calibration if pipe.palm is not None else None
    masks = _masks(pipe, images) if cal is not None else None
    if masks is None:
        return None
    return forearm_axis(images, masks, pipe.rig, HandPose(cal.palm_R, cal.wrist), cal.params)


def apply(pipe, pose: HandPose, images) -> HandPose:
    """The pipeline's hook: ``pose`` (MapPalm's held pose) turned with the forearm, MapPalm's held
    orientation updated; ``pose`` itself when the palm was fitted this frame or no axis is found."""
    from handmimic.hand.fist_palm import palm_held

    palm = pipe.palm
    a0 = getattr(pipe, "_forearm_ref", None)
    if palm is None or a0 is None or pose is None or not palm_held(palm):
        return pose
    masks = _masks(pipe, images)
    if masks is None:
        return pose
    cal = palm.calibration
    a = forearm_axis(images, masks, pipe.rig, pose, cal.params)
    if a is None:
        return pose
    expect = np.asarray(pose.R) @ cal.palm_R.T @ a0  # the reference axis carried by the held palm
    D = min_rotation(expect, a)
    ang = math.degrees(math.acos(max(-1.0, min(1.0, (float(np.trace(D)) - 1.0) / 2.0))))
    lim = float(pipe.config.palm_forearm)
    if ang > 4.0 * lim + 10.0:  # a wrong edge (a sleeve, the image border): no turn this frame
        return pose
    if ang > lim:
        D = min_rotation(expect, _slerp_dir(expect, a, lim / ang))
    R = D @ np.asarray(pose.R)
    if hasattr(palm, "_turn_ok") and not palm._turn_ok(R @ cal.palm_R.T):
        return pose
    palm.R = R
    return HandPose(R, pose.t)


def _slerp_dir(a, b, f: float) -> np.ndarray:
    """The unit direction a fraction ``f`` of the way from unit ``a`` to unit ``b``."""
    th = math.acos(max(-1.0, min(1.0, float(a @ b))))
    if th < 1e-9:
        return np.asarray(b, float)
    return (math.sin((1 - f) * th) * a + math.sin(f * th) * b) / math.sin(th)
