"""`handmimic track --mono`: track.jsonl (contract 3), the annotated video, errors; and the real footage."""

import json
import math

import cv2
import numpy as np
import pytest

from handmimic.cli import main
from handmimic.vision.constructed import hand_image
from handmimic.vision.mono import colour_frames
from handmimic.vision.tracker import POINTS, TIPS, FingertipTracker

REAL = "dexretargeting_real_hand/human_hand_video.mp4"


@pytest.fixture()
def frames_dir(tmp_path):
    d = tmp_path / "frames"
    d.mkdir()
    truth = []
    for k in range(12):
        img, t = hand_image(palm=(300 + 2 * k, 300), noise=2.0, rng=np.random.default_rng(k))
        cv2.imwrite(str(d / f"{k:06d}.png"), img)
        truth.append(t)
    return d, truth


def test_track_mono_left_writes_contract_3_and_video(frames_dir, tmp_path):
    d, truth = frames_dir
    out = tmp_path / "out"
    assert main(["track", "--mono", "--left", str(d), "--out", str(out), "--video"]) == 0
    recs = [json.loads(line) for line in (out / "track.jsonl").read_text().splitlines()]
    assert [r["frame"] for r in recs] == list(range(12))
    assert all(r["state"] == "tracking" for r in recs)
    for r, t in zip(recs, truth):
        assert set(POINTS) <= set(r["points"])
        for k in TIPS:
            u, v = r["points"][k]["left"]
            assert math.hypot(u - t[k][0], v - t[k][1]) < 1.5
            assert r["points"][k]["right"] is None and r["points"][k]["xyz"] is None
    cap = cv2.VideoCapture(str(out / "track.mp4"))
    assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == 12
    cap.release()


def test_track_errors_are_one_line(tmp_path, capsys, frames_dir):
    d, _ = frames_dir
    assert main(["track", "--mono", "--left", str(tmp_path / "nope"), "--out", str(tmp_path / "o")]) == 1
    assert "not found" in capsys.readouterr().err
    assert main(["track", "--mono", "--left", str(d), "--seq", str(d), "--out", str(tmp_path / "o")]) == 1
    assert main(["track", "--mono", "--seq", str(tmp_path / "nope"), "--out", str(tmp_path / "o")]) == 1
    bad = tmp_path / "bad.yaml"
    bad.write_text("tracker:\n  method: nope\n")
    assert main(["track", "--mono", "--left", str(d), "--config", str(bad), "--out", str(tmp_path / "o")]) == 1
    assert "method" in capsys.readouterr().err


def test_real_video_first_frames(shared_data):
    """The real right hand, open, palm toward the camera on a grey wall: the open hand is found on
    frame 0 with the thumb outermost on the image's right, then index, middle, ring leftward, every
    tip on skin, and the first 12 frames are tracked with all four tips."""
    path = shared_data / REAL
    if not path.is_file():
        pytest.skip(f"{path} is absent")
    frames, fps = colour_frames(path)
    tr = FingertipTracker()
    results = []
    for i, t, img in frames:
        res = tr.update(img)
        results.append((img, res))
        if i == 11:
            break
    img0, r0 = results[0]
    assert r0.state == "tracking"
    u = [r0.points[k][0] for k in TIPS]
    assert u == sorted(u, reverse=True)  # thumb right-most ... ring left-most
    ycc = cv2.cvtColor(img0, cv2.COLOR_BGR2YCrCb).astype(float)
    for k in TIPS:
        x, y = (int(round(c)) for c in r0.points[k])
        cr, cb = ycc[y, x, 1], ycc[y, x, 2]
        assert cr - cb > 20, k  # skin, not the wall (whose Cr - Cb is about 0)
    assert 8 < r0.radius < 20 and 200 < r0.scale < 400
    assert all(r.state == "tracking" and all(r.points[k] is not None for k in TIPS) for _, r in results)


def test_config_file_of_pipeline_keys_alone_is_not_read_as_tracker_settings(tmp_path):
    from handmimic.commands.track import _load_config

    p = tmp_path / "c.yaml"
    p.write_text("palm_translation: wrist\nray_xyz: false\n")
    assert _load_config(str(p)) == {"palm_translation": "wrist", "ray_xyz": False}
    p.write_text("method: paper\n")
    assert _load_config(str(p)) == {"tracker": {"method": "paper"}}
