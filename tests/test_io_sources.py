"""Frame sources: image folders, videos, cameras, stereo pairing."""

from __future__ import annotations

import logging

import cv2
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.io import ImageFolderSource, StereoSource, VideoSource, open_source

W, H = 48, 32


def _folder(path, n=5, size=(W, H), colour=False):
    path.mkdir(parents=True, exist_ok=True)
    for i in range(n):
        img = np.full((size[1], size[0]), 10 * i, np.uint8)
        if colour:
            img = cv2.merge([img, img, img])
        cv2.imwrite(str(path / f"f{i:03d}.png"), img)
    return path


def test_image_folder(tmp_path):
    src = open_source(str(_folder(tmp_path / "a", colour=True)), fps=10)
    assert isinstance(src, ImageFolderSource) and len(src) == 5 and src.size == (W, H) and src.fps == 10
    got = list(src)
    assert [(i, t) for i, t, _ in got] == [(i, i / 10) for i in range(5)]
    assert all(img.ndim == 2 and img.dtype == np.uint8 and img[0, 0] == 10 * i for i, _, img in got)


def test_corrupt_frames_are_skipped_and_counted(tmp_path, caplog):
    d = _folder(tmp_path / "a", n=6)
    (d / "f001.png").write_bytes(b"garbage")
    cv2.imwrite(str(d / "f004.png"), np.zeros((5, 5), np.uint8))  # wrong size
    src = open_source(str(d))
    with caplog.at_level(logging.WARNING):
        assert [i for i, _, _ in src] == [0, 2, 3, 5]
    assert src.skipped == 2 and "f001.png cannot be read" in caplog.text and "f004.png is 5x5" in caplog.text


def test_bad_specs_are_one_clear_error(tmp_path):
    with pytest.raises(HandmimicError, match="not found"):
        open_source(str(tmp_path / "missing"))
    (tmp_path / "empty").mkdir()
    with pytest.raises(HandmimicError, match="holds no images"):
        open_source(str(tmp_path / "empty"))
    (tmp_path / "seq" / "left").mkdir(parents=True)
    with pytest.raises(HandmimicError, match="use --seq"):
        open_source(str(tmp_path / "seq"))
    (tmp_path / "fake.mp4").write_bytes(b"not a video")
    with pytest.raises(HandmimicError, match="cannot be opened"):
        open_source(str(tmp_path / "fake.mp4"))
    with pytest.raises(HandmimicError, match="cam:N"):
        open_source("cam0")
    with pytest.raises(HandmimicError, match="camera 97"):
        open_source("cam:97")


def test_video_source(tmp_path):
    path = tmp_path / "v.mp4"
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 15.0, (W * 2, H * 2))
    if not vw.isOpened():
        pytest.skip("this OpenCV build cannot write mp4v video")
    for i in range(4):
        vw.write(np.full((H * 2, W * 2, 3), 50 * i + 20, np.uint8))
    vw.release()
    src = open_source(str(path))
    assert isinstance(src, VideoSource) and src.fps == pytest.approx(15) and len(src) == 4 and src.size == (W * 2, H * 2)
    got = list(src)
    assert [i for i, _, _ in got] == [0, 1, 2, 3] and got[2][1] == pytest.approx(2 / 15)
    assert all(abs(float(img.mean()) - (50 * i + 20)) < 4 and img.ndim == 2 for i, _, img in got)


def test_stereo_source_pairs_by_index(tmp_path, caplog):
    left = _folder(tmp_path / "l", n=6)
    right = _folder(tmp_path / "r", n=6)
    (right / "f002.png").write_bytes(b"broken")
    (left / "f005.png").write_bytes(b"broken")
    st = StereoSource(open_source(str(left)), open_source(str(right)))
    with caplog.at_level(logging.WARNING):
        frames = list(st)
    assert [f.index for f in frames] == [0, 1, 3, 4] and st.skipped == 2
    assert all(f.left[0, 0] == f.right[0, 0] == 10 * f.index for f in frames)
    mono = StereoSource(open_source(str(left)))
    assert [f.right for f in mono] == [None] * 5 and mono.skipped == 1


def test_stereo_source_refuses_different_sizes(tmp_path):
    with pytest.raises(HandmimicError, match="same size"):
        StereoSource(open_source(str(_folder(tmp_path / "l"))), open_source(str(_folder(tmp_path / "r", size=(W + 2, H)))))
