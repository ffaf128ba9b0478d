"""Sequence folders (DESIGN.md contract 2): writer/reader round trip, bad folders, corrupt frames."""

from __future__ import annotations

import json
import logging

import cv2
import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.geometry import Rig
from handmimic.io import POINTS, Sequence, SequenceSource, SequenceWriter, make_record

W, H = 64, 48


def _frame(i: int, side: int = 0) -> np.ndarray:
    rng = np.random.default_rng(100 * i + side)
    return rng.integers(0, 256, (H, W), dtype=np.uint8)


def _truth(i: int) -> dict:
    return make_record(i, i / 25, "init", {p: {"left": [i, 1.0], "right": [i - 3.0, 1.0], "xyz": [0, 0, 500 + i]} for p in POINTS})


@pytest.fixture
def seq_dir(tmp_path):
    rig = Rig.ideal(W, H, baseline_mm=80)
    with SequenceWriter(tmp_path / "seq", rig, {"fps": 25, "movement": "TI", "seed": 7}) as w:
        for i in range(6):
            right = cv2.cvtColor(_frame(i, 1), cv2.COLOR_GRAY2BGR)  # BGR input is stored as grey
            w.add(_frame(i), right, truth=_truth(i))
    return tmp_path / "seq"


def test_round_trip(seq_dir):
    assert sorted(p.name for p in (seq_dir / "left").iterdir())[:2] == ["000000.png", "000001.png"]
    seq = Sequence.open(seq_dir)
    assert len(seq) == 6 and seq.fps == 25 and seq.is_stereo and seq.size == (W, H)
    assert seq.meta["movement"] == "TI" and seq.meta["frames"] == 6
    assert seq.rig == Rig.ideal(W, H, baseline_mm=80)
    frames = list(seq.frames())
    assert [f.index for f in frames] == list(range(6))
    for f in frames:
        assert f.left.dtype == np.uint8 and f.left.shape == (H, W) and f.right.shape == (H, W)
        np.testing.assert_array_equal(f.left, _frame(f.index))
        np.testing.assert_array_equal(f.right, _frame(f.index, 1))
        assert f.t == pytest.approx(f.index / 25)
    assert [f.index for f in seq.frames(2, 4)] == [2, 3]
    np.testing.assert_array_equal(seq.frame(5).left, _frame(5))
    assert seq.frame(-1).index == 5
    with pytest.raises(IndexError):
        seq.frame(6)
    assert seq.truth == [_truth(i) for i in range(6)]
    assert seq.skipped == 0
    src = SequenceSource(seq)
    assert len(src) == 6 and src.fps == 25 and src.rig is seq.rig
    assert [f.index for f in src] == list(range(6))


def test_truth_is_flushed_per_frame(tmp_path):
    w = SequenceWriter(tmp_path / "s", None, {})
    w.add(_frame(0), truth=_truth(0))
    assert len((tmp_path / "s" / "truth.jsonl").read_text().splitlines()) == 1
    w.close()


def test_mono_sequence_without_meta_or_rig(tmp_path):
    with SequenceWriter(tmp_path / "mono") as w:
        for i in range(3):
            w.add(_frame(i))
    (tmp_path / "mono" / "meta.json").unlink()
    seq = Sequence.open(tmp_path / "mono")
    assert seq.fps == 30 and seq.rig is None and seq.truth is None and not seq.is_stereo
    assert [f.right for f in seq.frames()] == [None, None, None]


def test_corrupt_frame_is_skipped_and_counted(seq_dir, caplog):
    (seq_dir / "right" / "000002.png").write_bytes(b"\x89PNG broken")
    (seq_dir / "left" / "000004.png").write_bytes(b"")
    seq = Sequence.open(seq_dir)
    with caplog.at_level(logging.WARNING):
        idx = [f.index for f in seq.frames()]
    assert idx == [0, 1, 3, 5] and seq.skipped == 2
    assert "frame 2 skipped" in caplog.text and "frame 4 skipped" in caplog.text
    with pytest.raises(HandmimicError, match="frame 2"):
        seq.frame(2)


def test_different_counts_or_sizes_are_refused(seq_dir):
    (seq_dir / "right" / "000005.png").unlink()
    with pytest.raises(HandmimicError, match="left has 6 frames but right has 5"):
        Sequence.open(seq_dir)
    for p in (seq_dir / "right").iterdir():
        cv2.imwrite(str(p), np.zeros((H // 2, W // 2), np.uint8))
    cv2.imwrite(str(seq_dir / "right" / "000005.png"), np.zeros((H // 2, W // 2), np.uint8))
    with pytest.raises(HandmimicError, match=f"{W}x{H} but right frames are {W // 2}x{H // 2}"):
        Sequence.open(seq_dir)


def test_bad_folders_are_one_clear_error(tmp_path, seq_dir):
    with pytest.raises(HandmimicError, match="not found"):
        Sequence.open(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(HandmimicError, match="no left/"):
        Sequence.open(tmp_path / "empty")
    (seq_dir / "meta.json").write_text("{fps: 25")
    with pytest.raises(HandmimicError, match=r"meta\.json is not valid JSON"):
        Sequence.open(seq_dir)
    (seq_dir / "meta.json").write_text(json.dumps({"fps": -1}))
    with pytest.raises(HandmimicError, match="fps must be positive"):
        Sequence.open(seq_dir)
    (seq_dir / "meta.json").write_text("{}")
    Rig.ideal(640, 480).save(seq_dir / "rig.yaml")
    with pytest.raises(HandmimicError, match="rig.yaml says 640x480"):
        Sequence.open(seq_dir)
    (seq_dir / "rig.yaml").write_text("%YAML:1.0\n---\nimage_width: 64\n")
    with pytest.raises(HandmimicError, match="rig.yaml has no key image_height"):
        Sequence.open(seq_dir)


def test_writer_refuses_an_existing_sequence_unless_told(seq_dir):
    with pytest.raises(HandmimicError, match="already holds a sequence"):
        SequenceWriter(seq_dir)
    with SequenceWriter(seq_dir, None, {"fps": 10}, overwrite=True) as w:
        w.add(_frame(9))
    seq = Sequence.open(seq_dir)
    assert len(seq) == 1 and seq.fps == 10 and seq.rig is None and seq.truth is None and not seq.is_stereo


def test_writer_checks_frames(tmp_path):
    w = SequenceWriter(tmp_path / "s", Rig.ideal(W, H))
    with pytest.raises(ValueError, match="rig is"):
        w.add(np.zeros((10, 10), np.uint8))
    w2 = SequenceWriter(tmp_path / "t")
    w2.add(_frame(0), _frame(0))
    with pytest.raises(ValueError, match="right view"):
        w2.add(_frame(1))
    with pytest.raises(ValueError, match="earlier frames"):
        w2.add(np.zeros((10, 10), np.uint8), np.zeros((10, 10), np.uint8))
    w2.close()
    w.close()


def _write_video(path, frames, fps=20.0):
    vw = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (W, H), isColor=True)
    if not vw.isOpened():
        pytest.skip("this OpenCV build cannot write mp4v video")
    for f in frames:
        vw.write(cv2.cvtColor(f, cv2.COLOR_GRAY2BGR))
    vw.release()


def test_videos_stand_in_for_the_folders(tmp_path):
    d = tmp_path / "vid"
    d.mkdir()
    flat = [np.full((H, W), 40 * i + 20, np.uint8) for i in range(5)]
    _write_video(d / "left.mp4", flat)
    _write_video(d / "right.mp4", flat)
    (d / "meta.json").write_text(json.dumps({"fps": 20}))
    seq = Sequence.open(d)
    assert len(seq) == 5 and seq.is_stereo and seq.size == (W, H)
    frames = list(seq.frames())
    assert [f.index for f in frames] == list(range(5))
    for f in frames:
        assert f.left.dtype == np.uint8 and f.left.ndim == 2
        assert abs(float(f.left.mean()) - (40 * f.index + 20)) < 4  # lossy codec
    assert abs(float(seq.frame(3).right.mean()) - 140) < 4  # random access
