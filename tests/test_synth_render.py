"""The synthetic renderer's geometry: what the rig projects is where the pixels are.

Marker spheres measure the camera set-up itself (their flat-shaded blobs'
centroids against ``rig.project``), with and without lens distortion and
off-centre principal points; the hand's silhouette is checked at the
fingertips (the fingertip point is inside the hand's image, the skin ends
where the distal cap's projection ends).
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from handmimic.geometry.rig import Rig
from handmimic.hand.model import HandModel, HandParams, HandPose, zero_joints
from handmimic.synth.movements import make_trajectory
from handmimic.synth.render import StereoRenderer, ideal_K
from handmimic.synth.scene import Look
from handmimic.synth.sequence import make_rig

FLAT = Look(skin=1.0, ambient=1.0, diffuse=0.0, specular=0.0)  # uniform blobs: centroid = coverage centroid


def _grid_points(n_x=4, n_y=3, seed=0) -> np.ndarray:
    """Well separated 3-D points (mm, left camera frame) spread over the view."""
    rng = np.random.default_rng(seed)
    xs = np.linspace(-140, 200, n_x)
    ys = np.linspace(-110, 110, n_y)
    P = [(x + rng.uniform(-8, 8), y + rng.uniform(-8, 8), rng.uniform(380, 520)) for x in xs for y in ys]
    return np.array(P)


def _blob_centroids(img: np.ndarray) -> np.ndarray:
    n, lab = cv2.connectedComponents((img > 8).astype(np.uint8))
    w = img.astype(np.float64)
    out = []
    for i in range(1, n):
        ys, xs = np.nonzero(lab == i)
        ww = w[ys, xs]
        out.append(((xs * ww).sum() / ww.sum(), (ys * ww).sum() / ww.sum()))
    return np.array(out).reshape(-1, 2)


def _marker_errors(rig: Rig, antialias: int = 0) -> np.ndarray:
    P = _grid_points()
    with StereoRenderer(rig, look=FLAT, markers=len(P), marker_radius_mm=3.0, antialias=antialias) as r:
        views = dict(zip(("left", "right"), r.render(None, None, P)))
    errs = []
    for v, img in views.items():
        b = _blob_centroids(img)
        for uv in rig.project(P, v):
            if 8 < uv[0] < rig.width - 8 and 8 < uv[1] < rig.height - 8:
                errs.append(np.linalg.norm(b - uv, axis=1).min())
    assert len(errs) >= 12
    return np.array(errs)


@pytest.mark.parametrize("distortion, offset, antialias", [
    (False, False, 0), (False, True, 0), (True, True, 0), (True, True, 4)])
def test_markers_land_on_the_rigs_projection(distortion, offset, antialias):
    rig = make_rig((640, 480), 110.0, seed=5, distortion=distortion, principal_offset=offset)
    if offset:
        assert abs(rig.K1[0, 2] - 319.5) > 1 or abs(rig.K1[1, 2] - 239.5) > 1
    if distortion:
        assert np.any(rig.D1 != 0) and np.any(rig.D2 != 0)
    err = _marker_errors(rig, antialias)
    assert err.max() < 0.5, f"max {err.max():.3f} px"
    assert err.mean() < 0.15


def test_markers_toe_in_and_unequal_focal_lengths():
    rig = Rig.ideal(320, 240, fx=300.0, fy=310.0, cx=170.0, cy=110.0, baseline_mm=90.0, toe_in_deg=4.0)
    err = _marker_errors(rig, antialias=0)
    assert err.max() < 0.5


def test_swapped_views_break_the_match():
    # convention check: rendering with the views exchanged must miss by far
    rig = make_rig((320, 240), 120.0, seed=1)
    P = _grid_points()
    with StereoRenderer(rig, look=FLAT, markers=len(P), marker_radius_mm=3.0) as r:
        _, right = r.render(None, None, P)
    b = _blob_centroids(right)
    uv = rig.project(P, "left")
    inside = (uv[:, 0] > 8) & (uv[:, 0] < 312) & (uv[:, 1] > 8) & (uv[:, 1] < 232)
    d = [np.linalg.norm(b - p, axis=1).min() for p in uv[inside]]
    assert np.median(d) > 5


def test_ideal_K_covers_the_distorted_view():
    rig = make_rig((320, 240), 100.0, seed=2, distortion=True)
    for v in ("left", "right"):
        Ki = ideal_K(rig, v)
        assert Ki[0, 0] <= rig.K(v)[0, 0] and np.allclose(Ki[:2, 2], rig.K(v)[:2, 2])
        mx, my = rig.distort_maps(v, Ki)
        assert mx.min() >= -0.5 and mx.max() <= rig.width - 0.5
        assert my.min() >= -0.5 and my.max() <= rig.height - 0.5


def _hand_rig():
    return make_rig((320, 240), 100.0, seed=0)


def test_fingertip_points_are_hand_in_both_views():
    rig = make_rig((320, 240), 100.0, seed=3, distortion=True, principal_offset=True)
    for name, frames in (("TIMR", (0, 25, -1)), ("CH", (-1,)), ("CAL", (30, 60))):
        tr = make_trajectory(name, seed=3)
        m = HandModel(tr.params)
        with StereoRenderer(rig, tr.params) as r:
            for i in frames:
                j, p = tr.joints[i], tr.poses[i]
                left, right = r.render(j, p)
                pts = m.points(j, p)
                for view, img in (("left", left), ("right", right)):
                    for f in ("thumb", "index", "middle", "ring", "little"):
                        u, v = np.rint(rig.project(pts[f][None], view)[0]).astype(int)
                        assert 0 <= u < rig.width and 0 <= v < rig.height, (name, i, f, view)
                        assert img[v, u] > 40, (name, i, f, view, img[v, u])


def test_background_is_dark_or_the_wall_level():
    rig = _hand_rig()
    pose = HandPose.facing_camera(450, offset=(50, 80))
    with StereoRenderer(rig) as r:
        left, _ = r.render(zero_joints(), pose)
    assert left[:20, :20].max() == 0
    with StereoRenderer(rig, look=Look(background=0.5)) as r:
        left, _ = r.render(zero_joints(), pose)
    assert abs(float(np.median(left[:20, :20])) - 127.5) < 4
    assert np.ptp(left[:20, :20]) <= 2  # a plain wall


def _edge_along(img, c, d, max_px):
    """Sub-pixel distance from pixel ``c`` along unit ``d`` to where the image falls to half the inside level."""
    s = np.arange(0, max_px, 0.05)
    pts = (c[None] + s[:, None] * d[None]).astype(np.float32)
    vals = cv2.remap(img.astype(np.float32), pts[:, 0:1], pts[:, 1:2], cv2.INTER_LINEAR)[:, 0]
    level = vals[0]
    k = np.nonzero(vals < level / 2)[0][0]
    return s[k - 1] + (vals[k - 1] - level / 2) / (vals[k - 1] - vals[k]) * 0.05


def test_silhouette_ends_where_the_tip_cap_projects():
    # Flat shading, open hand: along the finger's image direction, the skin's edge
    # is the extreme of the projected distal cap sphere (centre = fingertip point).
    rig = make_rig((640, 480), 100.0, seed=0)
    params = HandParams()
    pose = HandPose.facing_camera(400, offset=(50, 70))
    m = HandModel(params)
    sk = m.skeleton(zero_joints(), pose)
    with StereoRenderer(rig, params, look=FLAT, antialias=4) as r:
        left, right = r.render(zero_joints(), pose)
    rng = np.random.default_rng(0)
    sphere = rng.normal(size=(40000, 3))
    sphere /= np.linalg.norm(sphere, axis=1, keepdims=True)
    for view, img in (("left", left), ("right", right)):
        for f in ("index", "middle", "ring", "little"):
            tip, dip = sk[f][3], sk[f][2]
            rad = params.fingers[f].radii[2]
            c, b = rig.project(np.stack([tip, dip]), view)
            d = (c - b) / np.linalg.norm(c - b)
            proj = rig.project(tip + rad * sphere, view)
            expected = ((proj - c) @ d).max()
            got = _edge_along(img, c, d, 30)
            assert abs(got - expected) < 0.5, (view, f, got, expected)


def test_determinism_and_noise_seed():
    rig = _hand_rig()
    tr = make_trajectory("TI", seed=4, frames=14)
    out = []
    for seed in (1, 1, 2):
        with StereoRenderer(rig, tr.params, Look(noise_sigma=4.0, blur_sigma=0.7, seed=seed)) as r:
            out.append(r.render(tr.joints[-1], tr.poses[-1]))
    assert np.array_equal(out[0][0], out[1][0]) and np.array_equal(out[0][1], out[1][1])
    assert not np.array_equal(out[0][0], out[2][0])


def test_mono_rig_gives_no_right_view():
    rig = make_rig((160, 120), 100.0).monocular()
    with StereoRenderer(rig) as r:
        left, right = r.render(zero_joints(), HandPose.facing_camera(500, offset=(0, 80)))
    assert right is None and left.shape == (120, 160) and left.dtype == np.uint8 and left.max() > 100


def test_left_hand_renders_mirrored():
    rig = make_rig((320, 240), 100.0).monocular()
    pose = HandPose.facing_camera(450, offset=(0, 80))
    imgs = {}
    for side in ("right", "left"):
        with StereoRenderer(rig, HandParams(side=side), look=FLAT) as r:
            imgs[side] = r.render(zero_joints(), pose)[0]
    # the thumb sticks out on the other side: the blobs' centroids move across the wrist
    xs = {s: np.nonzero(im > 8)[1].mean() for s, im in imgs.items()}
    u_w = rig.project(pose.t[None], "left")[0, 0]
    assert (xs["right"] - u_w) * (xs["left"] - u_w) < 0


def test_look_rejects_bad_values():
    with pytest.raises(ValueError, match="skin"):
        Look(skin=1.5)
    with pytest.raises(ValueError, match="noise_sigma"):
        Look(noise_sigma=-1)


def test_cropped_render_equals_full_render():
    rig = make_rig((320, 240), 100.0, seed=6, distortion=True, principal_offset=True)
    tr = make_trajectory("TIR", seed=6)
    outs = {}
    for crop in (True, False):
        with StereoRenderer(rig, tr.params, Look(background=0.4), crop=crop) as r:
            outs[crop] = [r.render(tr.joints[i], tr.poses[i]) for i in (0, -1)]
            if crop:
                u0, v0, u1, v1 = r.last_windows["left"]
                assert (u1 - u0) * (v1 - v0) < 0.7 * rig.width * rig.height
    for a, b in zip(outs[True], outs[False]):
        for x, y in zip(a, b):
            diff = np.abs(x.astype(int) - y)
            assert diff.max() <= 3 and diff.mean() < 0.01


def test_visibility_open_palm_seen_fist_from_behind_hidden():
    rig = make_rig((320, 240), 100.0, seed=0)
    tr = make_trajectory("CH", seed=0, drift=False)
    m = HandModel(tr.params)
    front = HandPose.facing_camera(450, offset=(50, 80))
    # the back of the hand to the cameras: turned half a turn about the vertical axis
    back = HandPose(np.diag([-1.0, 1.0, -1.0]) @ front.R, front.t)
    with StereoRenderer(rig, tr.params) as r:
        r.render(tr.joints[0], front)
        vis = r.visibility(m.points(tr.joints[0], front))
        assert all(all(v.values()) for v in vis.values()), vis
        r.render(tr.joints[-1], back)
        vis = r.visibility(m.points(tr.joints[-1], back))
        for view in ("left", "right"):
            assert not any(vis[view][f] for f in ("index", "middle", "ring")), vis
        far = {"index": np.array([5000.0, 0.0, 400.0])}  # outside both images
        assert r.visibility(far) == {"left": {"index": False}, "right": {"index": False}}
