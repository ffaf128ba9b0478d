"""The rig (DESIGN.md contract 1): file round trips, bad files, projection, epipolar geometry, triangulation."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.geometry import Rig

D_LEFT = [-0.28, 0.09, 0.0015, -0.001, -0.02]
D_RIGHT = [0.12, -0.05, -0.001, 0.0008, 0.01]


@pytest.fixture
def rig() -> Rig:
    """A toed-in stereo rig with distortion and off-centre principal points."""
    r = Rig.ideal(640, 480, fx=600, fy=590, cx=330, cy=235, baseline_mm=120, D1=D_LEFT, D2=D_RIGHT, toe_in_deg=4)
    K2 = np.array([[610.0, 0, 312], [0, 605, 244], [0, 0, 1]])
    return Rig(r.width, r.height, r.K1, r.D1, K2, r.D2, r.R, r.T)


def _points(n=200, seed=0) -> np.ndarray:
    """(n, 3) mm, in front of the rig, inside both views."""
    rng = np.random.default_rng(seed)
    return rng.uniform([-150, -110, 400], [250, 110, 700], (n, 3))


# ---------------------------------------------------------------- file I/O
def test_stereo_round_trip_is_exact_and_plain_opencv_reads_it(rig, tmp_path):
    p = rig.save(tmp_path / "rig.yaml")
    back = Rig.load(p)
    assert back == rig and back.is_stereo
    fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_READ)
    assert fs.isOpened()
    assert int(fs.getNode("image_width").real()) == 640 and int(fs.getNode("image_height").real()) == 480
    assert fs.getNode("K1").mat().shape == (3, 3) and fs.getNode("K2").mat().shape == (3, 3)
    assert fs.getNode("D1").mat().shape == (1, 5) and fs.getNode("D2").mat().shape == (1, 5)
    assert fs.getNode("R").mat().shape == (3, 3) and fs.getNode("T").mat().shape == (3, 1)
    np.testing.assert_array_equal(fs.getNode("T").mat().ravel(), rig.T)
    np.testing.assert_array_equal(fs.getNode("D1").mat().ravel(), D_LEFT)
    fs.release()


def test_mono_round_trip_has_only_left_keys(tmp_path):
    mono = Rig.ideal(800, 600, baseline_mm=None, D1=D_LEFT)
    assert not mono.is_stereo and mono.baseline_mm == 0.0
    p = mono.save(tmp_path / "mono.yaml")
    fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_READ)
    assert fs.getNode("K2").empty() and fs.getNode("T").empty() and not fs.getNode("K1").empty()
    fs.release()
    back = Rig.load(p)
    assert back == mono and not back.is_stereo and back.size == (800, 600)
    with pytest.raises(ValueError, match="monocular"):
        back.project(_points(3), "right")


def test_save_writes_yaml_whatever_the_file_ending(rig, tmp_path):
    p = rig.save(tmp_path / "sub" / "rig.txt")
    assert p.read_text().startswith("%YAML") and Rig.load(p) == rig


def test_hand_written_yaml_lists_are_accepted(tmp_path):
    p = tmp_path / "rig.yaml"
    p.write_text(
        "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n"
        "K1: [[500, 0, 320], [0, 500, 240], [0, 0, 1]]\nD1: [0, 0, 0, 0, 0]\n"
    )
    r = Rig.load(p)
    assert r.K1[0, 0] == 500 and not r.is_stereo


def _write(tmp_path, text: str):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    return p


def _good_text(rig: Rig, tmp_path) -> str:
    return rig.save(tmp_path / "good.yaml").read_text()


def test_missing_file_names_the_file(tmp_path):
    with pytest.raises(HandmimicError, match="nowhere.yaml.*not found"):
        Rig.load(tmp_path / "nowhere.yaml")


def test_not_yaml_names_the_file(tmp_path):
    p = _write(tmp_path, "this: is: not [ yaml {\n\t:::\n")
    with pytest.raises(HandmimicError, match="bad.yaml"):
        Rig.load(p)


def test_missing_K1_names_file_and_key(rig, tmp_path):
    text = _good_text(rig, tmp_path).replace("K1:", "K9:")
    with pytest.raises(HandmimicError, match=r"bad\.yaml.*\bK1\b"):
        Rig.load(_write(tmp_path, text))


def test_K1_of_shape_2x3_names_file_key_and_shape(tmp_path):
    text = (
        "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n"
        "K1: !!opencv-matrix\n   rows: 2\n   cols: 3\n   dt: d\n   data: [ 500., 0., 320., 0., 500., 240. ]\n"
    )
    with pytest.raises(HandmimicError, match=r"bad\.yaml.*K1.*3x3.*2x3"):
        Rig.load(_write(tmp_path, text))


@pytest.mark.parametrize("key", ["R", "K2"])
def test_stereo_rig_missing_a_key_names_it(rig, tmp_path, key):
    text = _good_text(rig, tmp_path).replace(f"\n{key}:", "\nXX:")
    with pytest.raises(HandmimicError, match=rf"bad\.yaml.*\b{key}\b"):
        Rig.load(_write(tmp_path, text))


def test_wrong_T_shape_and_missing_size_are_named(rig, tmp_path):
    text = _good_text(rig, tmp_path)
    bad_t = text[: text.index("T:")] + "T: [1, 2]\n"
    with pytest.raises(HandmimicError, match=r"bad\.yaml.*key T"):
        Rig.load(_write(tmp_path, bad_t))
    with pytest.raises(HandmimicError, match=r"bad\.yaml.*image_height"):
        Rig.load(_write(tmp_path, text.replace("image_height:", "height:")))


def test_constructor_rejects_bad_values():
    K = np.eye(3)
    with pytest.raises(ValueError, match="K1 must have shape 3x3"):
        Rig(640, 480, np.eye(2))
    with pytest.raises(ValueError, match="D1"):
        Rig(640, 480, K, D1=[0, 0, 0])
    with pytest.raises(ValueError, match="R must be a rotation"):
        Rig(640, 480, K, None, K, None, 2 * np.eye(3), np.zeros(3))
    with pytest.raises(ValueError, match="R, T missing"):
        Rig(640, 480, K, None, K)


# ------------------------------------------------------------- geometry
def test_ideal_rig_layout():
    r = Rig.ideal()
    assert r.K1[0, 0] == pytest.approx(320 / np.tan(np.radians(30)))  # 60 deg horizontal field of view
    assert (r.K1[0, 2], r.K1[1, 2]) == (319.5, 239.5)
    np.testing.assert_allclose(r.camera_center("right"), [100, 0, 0], atol=1e-12)
    np.testing.assert_allclose(r.camera_center("left"), 0)
    assert r.baseline_mm == pytest.approx(100)
    # a point straight ahead of the left camera appears left of centre in the right view
    u = r.project([[0, 0, 500]], "right")[0]
    assert u[0] == pytest.approx(319.5 - r.K1[0, 0] * 100 / 500) and u[1] == pytest.approx(239.5)
    R, T = r.pose("right")
    np.testing.assert_array_equal(R, r.R) and np.testing.assert_array_equal(T, r.T)
    np.testing.assert_array_equal(r.pose("left")[0], np.eye(3))
    toed = Rig.ideal(toe_in_deg=5)
    axis = toed.R.T @ [0, 0, 1]  # right optical axis in the left frame turns inward (toward -x)
    assert axis[0] == pytest.approx(-np.sin(np.radians(5)))
    np.testing.assert_allclose(toed.camera_center("right"), [100, 0, 0], atol=1e-12)


def test_project_matches_pinhole_without_distortion():
    r = Rig.ideal(fx=500, fy=510, cx=300, cy=250)
    X = _points(50)
    uv = r.project(X)
    np.testing.assert_allclose(uv[:, 0], 500 * X[:, 0] / X[:, 2] + 300)
    np.testing.assert_allclose(uv[:, 1], 510 * X[:, 1] / X[:, 2] + 250)


def test_undistort_inverts_projection(rig):
    X = _points()
    for view in ("left", "right"):
        uv = rig.project(X, view)
        assert np.abs(uv - rig.project_ideal(X, view)).max() > 5  # the distortion is strong
        np.testing.assert_allclose(rig.undistort_points(uv, view), rig.project_ideal(X, view), atol=1e-6)


def test_triangulate_round_trip_with_distortion(rig):
    X = _points()
    Y = rig.triangulate(rig.project(X, "left"), rig.project(X, "right"))
    assert Y.shape == X.shape
    np.testing.assert_allclose(Y, X, atol=1e-6)
    Z = rig.triangulate(rig.project_ideal(X, "left"), rig.project_ideal(X, "right"), distorted=False)
    np.testing.assert_allclose(Z, X, atol=1e-6)


def test_triangulate_degrades_with_pixel_noise_as_expected(rig):
    rng = np.random.default_rng(1)
    X = _points()
    ul = rig.project(X, "left") + rng.normal(0, 0.5, (len(X), 2))
    ur = rig.project(X, "right") + rng.normal(0, 0.5, (len(X), 2))
    err = np.linalg.norm(rig.triangulate(ul, ur) - X, axis=1)
    # depth error ~ Z^2 / (f b) * disparity error: ~2-3 mm at 550 mm with b = 120 mm
    assert 0.2 < np.median(err) < 6


def test_projected_points_lie_on_their_epipolar_lines():
    r = Rig.ideal(toe_in_deg=3)
    X = _points()
    ul, ur = r.project(X, "left"), r.project(X, "right")
    lines = r.epipolar_lines(ul)
    np.testing.assert_allclose(np.hypot(lines[:, 0], lines[:, 1]), 1.0, atol=1e-12)
    dist = np.abs(np.sum(lines[:, :2] * ur, axis=1) + lines[:, 2])
    assert dist.max() < 1e-6
    h = lambda p: np.hstack([p, np.ones((len(p), 1))])  # noqa: E731
    assert np.abs(np.einsum("ni,ij,nj->n", h(ur), r.fundamental(), h(ul))).max() < 1e-9
    # convention check: the transposed F (left/right swapped) is measurably wrong here
    assert np.abs(np.einsum("ni,ij,nj->n", h(ur), r.fundamental().T, h(ul))).max() > 1e-4
    # lines in the left image from right points
    back = r.epipolar_lines(ur, view="left")
    assert np.abs(np.sum(back[:, :2] * ul, axis=1) + back[:, 2]).max() < 1e-6


def test_epipolar_lines_of_a_parallel_rig_are_rows():
    r = Rig.ideal()
    ul = r.project(_points(20))
    lines = r.epipolar_lines(ul)
    np.testing.assert_allclose(lines[:, 0], 0, atol=1e-12)
    np.testing.assert_allclose(-lines[:, 2] / lines[:, 1], ul[:, 1], atol=1e-9)


def test_epipolar_with_distortion_after_undistortion(rig):
    X = _points()
    il = rig.undistort_points(rig.project(X, "left"), "left")
    ir = rig.undistort_points(rig.project(X, "right"), "right")
    lines = rig.epipolar_lines(il)
    assert np.abs(np.sum(lines[:, :2] * ir, axis=1) + lines[:, 2]).max() < 1e-5


def test_missing_points_stay_nan(rig):
    X = np.array([[0.0, 0, 500], [np.nan, np.nan, np.nan]])
    ul, ur = rig.project(X, "left"), rig.project(X, "right")
    assert np.isnan(ul[1]).all() and np.isfinite(ul[0]).all()
    Y = rig.triangulate(ul, ur)
    np.testing.assert_allclose(Y[0], X[0], atol=1e-6)
    assert np.isnan(Y[1]).all()
    assert np.isnan(rig.epipolar_lines(rig.undistort_points(ul))[1]).all()


def test_swapped_rig_is_the_same_geometry(rig):
    X = _points(20)
    s = rig.swapped()
    Xr = X @ rig.R.T + rig.T  # the points in the right camera frame
    np.testing.assert_allclose(s.project(Xr, "left"), rig.project(X, "right"), atol=1e-9)
    np.testing.assert_allclose(s.project(Xr, "right"), rig.project(X, "left"), atol=1e-9)


# -------------------------------------------------------------- remapping
def _blobs(shape, centres, sigma=1.2) -> np.ndarray:
    h, w = shape
    v, u = np.mgrid[0:h, 0:w].astype(np.float64)
    img = np.zeros(shape)
    for cu, cv_ in centres:
        img += np.exp(-((u - cu) ** 2 + (v - cv_) ** 2) / (2 * sigma**2))
    return np.clip(img * 255, 0, 255).astype(np.uint8)


def _centroid(img, near, r=5) -> np.ndarray:
    u0, v0 = int(round(near[0])), int(round(near[1]))
    win = img[v0 - r : v0 + r + 1, u0 - r : u0 + r + 1].astype(np.float64)
    v, u = np.mgrid[v0 - r : v0 + r + 1, u0 - r : u0 + r + 1]
    return np.array([(win * u).sum() / win.sum(), (win * v).sum() / win.sum()])


@pytest.mark.parametrize("view", ["left", "right"])
def test_distort_image_puts_a_point_where_project_says(rig, view):
    rng = np.random.default_rng(2)
    X = _points(400, seed=3)
    ideal_uv, real_uv = rig.project_ideal(X, view), rig.project(X, view)
    inside = np.all((real_uv > 15) & (real_uv < [625, 465]) & (ideal_uv > 15) & (ideal_uv < [625, 465]), axis=1)
    pick = rng.choice(np.flatnonzero(inside), 12, replace=False)
    # include the far corners, where the distortion moves points most
    corner = np.argmax(np.linalg.norm(real_uv[inside] - [320, 240], axis=1))
    pick = np.append(pick, np.flatnonzero(inside)[corner])
    out = rig.distort_image(_blobs((480, 640), ideal_uv[pick]), view)
    for i in pick:
        assert np.linalg.norm(_centroid(out, real_uv[i]) - real_uv[i]) < 0.5
    assert np.abs(ideal_uv[pick] - real_uv[pick]).max() > 5  # the test is not trivial


def test_distort_image_with_a_centred_ideal_camera(rig):
    """Render with a centred K, then move the principal point off centre (and distort)."""
    K_c = rig.K1.copy()
    K_c[:2, 2] = (319.5, 239.5)
    X = np.array([[0.0, 0, 500], [80, -60, 500], [-100, 70, 600]])
    centred = Rig(640, 480, K_c)
    out = rig.distort_image(_blobs((480, 640), centred.project(X)), "left", K_ideal=K_c)
    for uv in rig.project(X):
        assert np.linalg.norm(_centroid(out, uv) - uv) < 0.5


def test_undistort_image_inverts_distort_image(rig):
    img = _blobs((480, 640), [(u, v) for u in range(100, 560, 60) for v in range(100, 400, 60)], sigma=3)
    back = rig.undistort_image(rig.distort_image(img, "left"), "left")
    inner = (slice(80, 400), slice(80, 560))
    assert np.abs(back[inner].astype(int) - img[inner]).mean() < 1.0
    mx, my = rig.undistort_maps("left")
    assert mx.shape == (480, 640) and mx.dtype == np.float32
