"""Stereo calibration on OpenCV's real chessboard photo pairs, and `handmimic calibrate stereo`."""

from __future__ import annotations

import shutil

import cv2
import numpy as np
import pytest

from handmimic.cli import main
from handmimic.errors import HandmimicError
from handmimic.geometry import Rig
from handmimic.geometry.calibration import calibrate_stereo, detect_corners, parse_board


@pytest.fixture(scope="session")
def boards(shared_data):
    d = shared_data / "opencv_stereo_chessboard"
    if not d.is_dir():
        pytest.skip(f"{d} is absent")
    return d


@pytest.fixture(scope="session")
def pairs(boards):
    return sorted(boards.glob("left*.jpg")), sorted(boards.glob("right*.jpg"))


@pytest.fixture(scope="session")
def calib(pairs):
    return calibrate_stereo(*pairs, board=(9, 6), square_mm=25.0, progress=False)


def test_real_pairs_calibrate_below_one_pixel(calib):
    assert len(calib.used) == 13 and calib.skipped == []
    assert calib.rms_left < 1.0 and calib.rms_right < 1.0
    assert calib.rms_stereo < 1.0
    rig = calib.rig
    assert rig.is_stereo and rig.size == (640, 480)
    # the right camera sits ~3.3 squares to the right, axes nearly parallel
    assert 70 < calib.baseline_mm < 100 and calib.baseline_mm == pytest.approx(rig.baseline_mm)
    assert rig.T[0] < 0 and abs(rig.T[0]) > 0.95 * calib.baseline_mm
    assert np.degrees(np.arccos((np.trace(rig.R) - 1) / 2)) < 3
    for K in (rig.K1, rig.K2):
        assert 480 < K[0, 0] < 600 and abs(K[0, 0] - K[1, 1]) < 5
        assert 280 < K[0, 2] < 360 and 200 < K[1, 2] < 280


def test_calibrated_rig_measures_the_board(calib, pairs):
    """Triangulated corners of every pair lie 25 mm apart, on a plane, on their epipolar lines."""
    rig = calib.rig
    spacing, off_plane, epi = [], [], []
    for lp, rp in zip(*pairs):
        cl = detect_corners(cv2.imread(str(lp), cv2.IMREAD_GRAYSCALE), (9, 6)).reshape(-1, 2)
        cr = detect_corners(cv2.imread(str(rp), cv2.IMREAD_GRAYSCALE), (9, 6)).reshape(-1, 2)
        X = rig.triangulate(cl, cr).reshape(6, 9, 3)
        assert 250 < X[..., 2].mean() < 450  # mm in front of the left camera
        spacing += [np.median(np.linalg.norm(np.diff(X, axis=a), axis=2)) for a in (0, 1)]
        flat = X.reshape(-1, 3) - X.reshape(-1, 3).mean(0)
        off_plane.append(np.linalg.svd(flat, compute_uv=False)[2] / np.sqrt(len(flat)))  # RMS, mm
        ul, ur = rig.undistort_points(cl, "left"), rig.undistort_points(cr, "right")
        lines = rig.epipolar_lines(ul)
        epi.append(np.median(np.abs(np.sum(lines[:, :2] * ur, 1) + lines[:, 2])))
    assert np.abs(np.array(spacing) - 25).max() < 0.3
    assert np.median(off_plane) < 0.5
    assert np.max(epi) < 1.0


def test_calibrated_rig_round_trips_through_its_file(calib, tmp_path):
    back = Rig.load(calib.rig.save(tmp_path / "rig.yaml"))
    assert back == calib.rig


def test_parse_board():
    assert parse_board("9x6") == (9, 6) and parse_board("7X5") == (7, 5)
    for bad in ("9by6", "9", "x6", "1x6", "9x6x2", ""):
        with pytest.raises(ValueError, match="board size"):
            parse_board(bad)


def test_fewer_than_five_pairs_is_refused(pairs):
    with pytest.raises(HandmimicError, match=r"only 4 of 4 pairs.*at least 5.*--board"):
        calibrate_stereo(pairs[0][:4], pairs[1][:4], progress=False)


def test_different_counts_and_sizes_are_refused(pairs, tmp_path):
    with pytest.raises(HandmimicError, match="13 left images but 12 right"):
        calibrate_stereo(pairs[0], pairs[1][:12], progress=False)
    small = tmp_path / "right01.jpg"
    cv2.imwrite(str(small), cv2.resize(cv2.imread(str(pairs[1][0])), (320, 240)))
    with pytest.raises(HandmimicError, match="320x240"):
        calibrate_stereo(pairs[0][:1], [small], progress=False)


def test_a_pair_without_the_board_is_skipped_and_named(pairs, tmp_path):
    for p in pairs[0] + pairs[1]:
        shutil.copy(p, tmp_path / p.name)
    cv2.imwrite(str(tmp_path / "right03.jpg"), np.zeros((480, 640), np.uint8))
    (tmp_path / "left05.jpg").write_bytes(b"not a jpeg")
    res = calibrate_stereo(sorted(tmp_path.glob("left*")), sorted(tmp_path.glob("right*")), progress=False)
    reasons = dict(res.skipped)
    assert "board not found in the right view" in reasons["left03.jpg|right03.jpg"]
    assert "left05.jpg cannot be read" in reasons["left05.jpg|right05.jpg"]
    assert len(res.used) == 11 and res.rms_stereo < 1.0


# ------------------------------------------------------------------- CLI
def _run(capsys, *args):
    code = main(["calibrate", "stereo", *map(str, args)])
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_end_to_end(boards, tmp_path, capsys):
    out_rig = tmp_path / "rig.yaml"
    code, out, err = _run(
        capsys, "--left", boards / "left*.jpg", "--right", boards / "right*.jpg", "--board", "9x6", "--square", "25", "--out", out_rig
    )
    assert code == 0, err
    assert "left camera RMS" in out and "right camera RMS" in out and "stereo RMS" in out and "baseline" in out
    rig = Rig.load(out_rig)
    assert 70 < rig.baseline_mm < 100
    stereo_rms = float(out.split("stereo RMS:")[1].split()[0])
    assert stereo_rms < 1.0


def test_cli_names_skipped_pairs(pairs, tmp_path, capsys):
    for p in pairs[0] + pairs[1]:
        shutil.copy(p, tmp_path / p.name)
    cv2.imwrite(str(tmp_path / "left07.jpg"), np.full((480, 640), 128, np.uint8))
    code, out, err = _run(capsys, "--left", tmp_path / "left*.jpg", "--right", tmp_path / "right*.jpg", "--out", tmp_path / "r.yaml")
    assert code == 0, err
    assert "skipped left07.jpg|right07.jpg" in out


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--board", "7x5"], "only 0 of 13 pairs"),
        (["--board", "9by6"], "--board"),
        (["--board", "9x6", "--square", "-3"], "--square"),
    ],
)
def test_cli_bad_board_is_one_line(boards, tmp_path, capsys, args, needle):
    out_rig = tmp_path / "rig.yaml"
    code, out, err = _run(capsys, "--left", boards / "left*.jpg", "--right", boards / "right*.jpg", *args, "--out", out_rig)
    assert code != 0
    assert len(err.strip().splitlines()) == 1 and needle in err and "Traceback" not in err
    assert not out_rig.exists()


def test_cli_glob_matching_nothing_is_one_line(boards, tmp_path, capsys):
    code, _, err = _run(capsys, "--left", tmp_path / "nothing*.jpg", "--right", boards / "right*.jpg", "--out", tmp_path / "r.yaml")
    assert code != 0 and len(err.strip().splitlines()) == 1 and "matches no image files" in err


def test_cli_different_counts_is_one_line(boards, tmp_path, capsys):
    code, _, err = _run(capsys, "--left", boards / "left0*.jpg", "--right", boards / "right*.jpg", "--out", tmp_path / "r.yaml")
    assert code != 0 and len(err.strip().splitlines()) == 1 and "9 left images but 13 right images" in err


def test_cli_unquoted_glob_gets_a_hint(pairs, tmp_path, capsys):
    left, right = pairs
    code, _, err = _run(capsys, "--left", *left[:3], "--right", right[0], "--out", tmp_path / "r.yaml")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "quote each glob" in err
