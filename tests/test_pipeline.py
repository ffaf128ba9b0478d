"""The whole system (issue 6): pipeline, runner outputs, failure handling, the track CLI."""

from __future__ import annotations

import json
import shutil
import socket
from pathlib import Path

import numpy as np
import pytest

from handmimic.cli import main
from handmimic.io.trackfile import read_track


@pytest.fixture(scope="module")
def seq_i(render_seq) -> Path:
    return render_seq("I", 3, frames=45)


@pytest.fixture(scope="module")
def seq_out(tmp_path_factory) -> Path:
    """The hand leaves both views and comes back (synth's OUT movement)."""
    from handmimic.synth.sequence import generate_sequence

    return generate_sequence("OUT", 5, tmp_path_factory.mktemp("seq") / "OUT_s5", progress=False)


def test_track_writes_every_contract_field_and_the_report(seq_i, tmp_path):
    from handmimic.runner import track

    res = track(tmp_path / "out", seq=str(seq_i), progress=False)
    recs = read_track(res.files["track"])
    truth = [json.loads(line) for line in (seq_i / "truth.jsonl").read_text().splitlines()]
    assert [r["frame"] for r in recs] == [r["frame"] for r in truth]
    tracked = [r for r in recs if r["state"] == "tracking"]
    assert len(tracked) >= 0.9 * len(recs)
    last = recs[-1]
    for p in ("thumb", "index", "middle", "ring", "wrist"):
        assert last["points"][p]["left"] is not None and last["points"][p]["xyz"] is not None
    # every 3-D point says where it came from; a ray-solved tip also says which view's ray
    for r in recs:
        for p, pt in r["points"].items():
            if pt["xyz"] is not None:
                assert pt["source"] in ("stereo", "ray"), (r["frame"], p)
                assert pt["source"] == "stereo" or (p != "wrist" and pt["ray_view"] in ("left", "right", "both"))
                if pt["source"] == "ray":  # the view(s) whose ray it is have their 2-D point in the record
                    assert all(pt[v] is not None for v in (("left", "right") if pt["ray_view"] == "both"
                                                           else (pt["ray_view"],)))
    assert set(last["human"]) >= {"index_mcp_fe", "index_pip_fe", "thumb_tm_fe"}
    assert last["robot"] and all(np.isfinite(v) for v in last["robot"].values())
    # the index closed: the solved flexion follows the truth's direction
    assert last["human"]["index_pip_fe"] > 30 and truth[-1]["human"]["index_pip_fe"] > 30
    for k in ("video", "views", "joints_human", "joints_robot", "report", "summary"):
        assert res.files[k].is_file() and res.files[k].stat().st_size > 0, k
    page = res.files["report"].read_text()
    assert "views.png" in page and "joints_human.png" in page and "track.mp4" in page
    assert res.summary["frames"] == len(recs) and res.summary["error_px_median"] < 3.0


def test_corrupt_and_missing_frames_are_skipped_and_counted(seq_i, tmp_path):
    from handmimic.runner import track

    bad = tmp_path / "bad"
    shutil.copytree(seq_i, bad)
    (bad / "left" / "000020.png").write_bytes(b"not a png at all")
    (bad / "right" / "000030.png").write_bytes(b"")
    res = track(tmp_path / "out", seq=str(bad), progress=False, video=False)
    recs = read_track(res.files["track"])
    frames = [r["frame"] for r in recs]
    assert 20 not in frames and 30 not in frames and len(frames) == 45 - 2
    assert res.summary["skipped_frames"] == 2


def test_lost_holds_the_posture_and_the_open_hand_resumes(seq_out, tmp_path):
    from handmimic.runner import track

    res = track(tmp_path / "out", seq=str(seq_out), progress=False, video=False)
    recs = read_track(res.files["track"])
    states = [r["state"] for r in recs]
    assert "lost" in states, "the hand left the view: the state must say lost"
    first_lost = states.index("lost")
    assert "tracking" in states[first_lost:], "showing the open hand again must resume tracking"
    # while lost the robot holds the last posture it was given
    held = []
    for r in recs[first_lost:]:
        if r["state"] != "lost":
            break
        held.append(r["robot"])
    assert all(h == held[0] for h in held)
    assert recs[first_lost - 1]["robot"] == held[0]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_robot_server_that_goes_away_is_reconnected_without_stopping(seq_i, tmp_path):
    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline, run
    from handmimic.robot.client import RobotLink
    from handmimic.robot.description import RobotDescription
    from handmimic.robot.mapping import RobotMapper
    from handmimic.sim.server import SimServer
    from handmimic.sinks import RobotSink

    port = _free_port()
    servers = [SimServer(port=port, realtime=False)]
    servers[0].start()
    link = RobotLink(f"tcp://127.0.0.1:{port}", backoff_s=(0.02, 0.1))
    assert link.wait_connected(5.0)
    seq = Sequence.open(seq_i)
    frames = list(seq.frames())

    def source():
        import time

        for k, fr in enumerate(frames):
            if k == 15:
                servers[0].stop()  # the controller goes away mid-run
            if k == 25:
                servers.append(SimServer(port=port, realtime=False))
                servers[-1].start()
                assert link.wait_connected(5.0)
            time.sleep(0.01)
            yield fr

    pipe = Pipeline(seq.rig, mapper=RobotMapper(RobotDescription.load("disthand")))
    try:
        summary = run(source(), pipe, [RobotSink(link)], progress=False)
        assert summary.frames == len(frames) and not summary.interrupted
        state = link.wait_state(timeout=5.0)
        assert state is not None and state["type"] == "state"
        assert servers[-1].joint_positions_deg()  # the new server took commands
    finally:
        link.close()
        for s in servers:
            s.stop()


@pytest.mark.parametrize("args, words", [
    (["track", "--seq", "/no/such/seq", "--out", "{tmp}/o"], "not"),
    (["track", "--left", "/no/such/dir", "--mono", "--out", "{tmp}/o"], "not found"),
    (["track", "--seq", "{seq}", "--robot", "http://x", "--out", "{tmp}/o"], "tcp://HOST:PORT"),
    (["track", "--left", "{seq}/left", "--right", "{seq}/right", "--out", "{tmp}/o"], "--rig"),
    (["track", "--seq", "{seq}", "--out", "{tmp}/o", "--config", "{tmp}/missing.yaml"], "does not exist"),
])
def test_track_cli_bad_input_is_one_line(args, words, seq_i, tmp_path, capsys):
    argv = [a.format(tmp=tmp_path, seq=seq_i) for a in args]
    assert main(argv) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("handmimic: error:") and words in err[0], err


def test_track_with_a_hand_file_keeps_its_lengths(seq_i, tmp_path):
    from handmimic.hand.calibration import HandCalibration
    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline, run

    hand = tmp_path / "hand.yaml"
    assert main(["calibrate", "hand", "--seq", str(seq_i), "--out", str(hand)]) == 0
    cal = HandCalibration.load(hand)
    seq = Sequence.open(seq_i)
    pipe = Pipeline(seq.rig, hand=cal)
    run(seq.frames(), pipe, [], progress=False)
    assert pipe.solver is not None
    for f in ("thumb", "index", "middle", "ring"):
        assert pipe.solver.calibration.params.fingers[f].lengths == pytest.approx(cal.params.fingers[f].lengths)
    assert main(["track", "--seq", str(seq_i), "--hand", str(hand), "--out", str(tmp_path / "o"),
                 "--no-video", "--quiet"]) == 0
    recs = read_track(tmp_path / "o" / "track.jsonl")
    assert recs[-1]["human"]["index_pip_fe"] > 30


def test_ctrl_c_ends_a_run_cleanly_with_every_output_flushed(seq_i, tmp_path):
    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline, run
    from handmimic.sinks import RecorderSink, VideoSink

    seq = Sequence.open(seq_i)

    def live():
        for k, fr in enumerate(seq.frames()):
            if k == 12:
                raise KeyboardInterrupt  # the user presses Ctrl-C
            yield fr

    rec = RecorderSink(tmp_path / "track.jsonl")
    vid = VideoSink(tmp_path / "track.mp4")
    summary = run(live(), Pipeline(seq.rig), [rec, vid], progress=False)
    assert summary.interrupted and summary.frames == 12
    assert len(read_track(tmp_path / "track.jsonl")) == 12
    import cv2

    cap = cv2.VideoCapture(str(tmp_path / "track.mp4"))
    assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == 12
    cap.release()


def test_pipeline_settings_of_the_hand_side_are_checked():
    from handmimic.errors import HandmimicError
    from handmimic.pipeline import PipelineConfig

    c = PipelineConfig.from_dict({"palm_translation": "wrist", "ray_xyz": False, "ik": {"ray_solve": False}})
    assert c.palm_translation == "wrist" and c.ray_xyz is False and c.ik.ray_solve is False
    with pytest.raises(HandmimicError, match="palm_translation"):
        PipelineConfig.from_dict({"palm_translation": "sideways"})
    with pytest.raises(HandmimicError, match="ray_cap_mm"):
        PipelineConfig.from_dict({"ik": {"ray_cap_mm": -2}})


def test_palm_strict_reaches_the_palm_tracker():
    from handmimic.hand.calibration import HandCalibration
    from handmimic.hand.model import HandParams, HandPose
    from handmimic.pipeline import Pipeline, PipelineConfig

    assert PipelineConfig().palm_strict is False  # either test: the earlier behaviour
    c = PipelineConfig.from_dict({"palm_strict": True})
    assert c.palm_strict is True
    pose = HandPose.facing_camera(480.0)
    pipe = Pipeline(None, c)
    pipe._make_solver(HandCalibration(HandParams(), pose.R, pose.t))
    assert pipe.palm.strict is True
    c = PipelineConfig.from_dict({"palm_max_residual_mm": 3})
    pipe = Pipeline(None, c)
    pipe._make_solver(HandCalibration(HandParams(), pose.R, pose.t))
    assert pipe.palm.max_residual_mm == 3.0
    pipe = Pipeline(None, PipelineConfig())
    pipe._make_solver(HandCalibration(HandParams(), pose.R, pose.t))
    assert pipe.palm.strict is False and pipe.palm.max_residual_mm is None
