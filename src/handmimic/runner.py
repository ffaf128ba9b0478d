"""One run of the system, as `handmimic track` and `handmimic demo` do it.

:func:`track` opens the frame sources, builds the pipeline and its sinks
(track.jsonl, the annotated video, the robot link, a live view), runs it, then
writes the plots and report.html into the output folder. Library code: the
commands are thin shells over it and the tests call it directly.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass, field
from pathlib import Path

from handmimic.errors import HandmimicError

log = logging.getLogger(__name__)


@dataclass
class TrackOutputs:
    """Where a run's files are, and its summary."""

    out_dir: Path
    summary: dict
    files: dict[str, Path] = field(default_factory=dict)


def parse_robot_url(url: str) -> tuple[str, int]:
    """``tcp://HOST:PORT`` -> (host, port); one clear error otherwise."""
    if not url.startswith("tcp://") or ":" not in url[6:]:
        raise HandmimicError(f"--robot {url!r} is not of the form tcp://HOST:PORT")
    host, _, port = url[6:].rpartition(":")
    try:
        p = int(port)
        if not 0 < p < 65536:
            raise ValueError
    except ValueError:
        raise HandmimicError(f"--robot {url!r}: the port must be a number from 1 to 65535") from None
    return host or "127.0.0.1", p


def open_inputs(left: str | None, right: str | None, seq: str | None, rig_path: str | None,
                mono: bool):
    """The frame source (StereoFrames), the rig and the truth (or None) of a run."""
    from handmimic.geometry.rig import Rig
    from handmimic.io.sequence import Sequence
    from handmimic.io.sources import SequenceSource, StereoSource, open_source

    truth = None
    if seq is not None:
        if left or right:
            raise HandmimicError("give either --seq or --left/--right, not both")
        s = Sequence.open(seq)
        rig = Rig.load(rig_path) if rig_path else s.rig
        truth = s.truth
        if not mono and not s.is_stereo:
            log.warning("the sequence %s has no right view: running monocular", seq)
            mono = True
        return SequenceSource(s), rig, truth, mono, s.fps, len(s)
    if left is None:
        raise HandmimicError("no input: give --seq SEQ, or --left SRC (and --right SRC with --rig RIG)")
    rig = Rig.load(rig_path) if rig_path else None
    if not mono:
        if right is None:
            raise HandmimicError("stereo tracking needs --right SRC (or use --mono)")
        if rig is None or not rig.is_stereo:
            raise HandmimicError("stereo tracking needs --rig RIG with both cameras "
                                 "(make one with `handmimic calibrate stereo`), or use --mono")
    # live and file sources come in colour: the tracker's skin segmentation on a
    # plain wall uses it (the paper's dark panel needs grey alone)
    ls = open_source(left, colour=True)
    rs = None if mono else open_source(right, colour=True)
    src = StereoSource(ls, rs, rig=rig)
    n = src.length
    return src, rig, None, mono, src.fps, n


def track(out_dir: str | Path, left: str | None = None, right: str | None = None,
          seq: str | None = None, rig: str | None = None, hand: str | None = None,
          robot: str | None = None, token: str | None = None, mono: bool = False,
          video: bool = True, preview: bool = False, config: dict | None = None,
          robot_view=None, progress: bool = True, max_frames: int | None = None,
          title: str = "handmimic track", pace: float | None = None, on_frame=None,
          extra_summary=None, last_still: bool = False) -> TrackOutputs:
    """Run the whole system once and write its outputs into ``out_dir``.

    Outputs: track.jsonl (flushed every frame), track.mp4 (annotated views,
    beside the simulated robot when ``robot_view`` is given), joints_human.png,
    joints_robot.png, views.png (stills) and report.html. ``pace`` (frames per
    second) plays files back no faster than a live camera would deliver them.
    ``on_frame(k)`` is called as frame k is handed to the pipeline (the demo
    lifts the glass on cue); ``extra_summary()`` returns more entries for
    summary.json and report.html, measured after the run; ``last_still`` adds
    the last frame to the stills.
    """
    from handmimic.eval.plots import plot_joints
    from handmimic.eval.report import write_report
    from handmimic.pipeline import Pipeline, PipelineConfig, run
    from handmimic.robot.description import RobotDescription
    from handmimic.robot.mapping import RobotMapper
    from handmimic.sinks import PreviewSink, RecorderSink, RobotSink, VideoSink

    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise HandmimicError(f"cannot create the output folder {out}: {e.strerror}") from None
    if robot is not None:
        host, port = parse_robot_url(robot)
    source, rig_obj, truth, mono, fps, n = open_inputs(left, right, seq, rig, mono)
    cfg = PipelineConfig.from_dict(config)
    cfg.mono = mono
    calibration = None
    if hand is not None:
        from handmimic.hand.calibration import HandCalibration

        calibration = HandCalibration.load(hand)
    mapper = RobotMapper(RobotDescription.load("disthand"))
    pipe = Pipeline(rig_obj, cfg, hand=calibration, mapper=mapper)

    recorder = RecorderSink(out / "track.jsonl")
    sinks: list = [recorder]
    vsink = None
    if video:
        vsink = VideoSink(out / "track.mp4", fps=fps or 30.0, robot_view=robot_view, total=n,
                          last_still=last_still)
        sinks.append(vsink)
    link = None
    if robot is not None:
        from handmimic.robot.client import RobotLink

        link = RobotLink(f"tcp://{host}:{port}", token=token)
        sinks.append(RobotSink(link))
    if preview:
        sinks.append(PreviewSink())
    frames = source
    if pace:
        from handmimic.demo import paced

        frames = paced(source, pace)
    if on_frame is not None:
        frames = _with_hook(frames, on_frame)
    summary = run(frames, pipe, sinks, progress=progress, total=n, max_frames=max_frames)
    summary.skipped = int(getattr(source, "skipped", 0) or 0)
    source_close = getattr(source, "close", None)
    if source_close:
        source_close()

    files = {"track": out / "track.jsonl"}
    s = summary.as_dict()
    s["mode"] = "monocular" if mono else "stereo"
    if link is not None:
        lat = link.latency_ms()
        s["robot_round_trip_ms_p50"] = lat.get("p50")
        s["robot_round_trip_ms_p99"] = lat.get("p99")
    if truth:
        from handmimic.eval.metrics import final_verdict, sequence_errors, summarize

        e = sequence_errors(recorder.records, truth)
        for k, v in (("px", e.px), ("mm", e.mm), ("deg", e.deg)):
            q = summarize(v)
            s[f"error_{k}_median"], s[f"error_{k}_p95"] = q["p50"], q["p95"]
        v = final_verdict(recorder.records, truth)
        s["last_frame_success"] = v.success
    if extra_summary is not None:
        s.update(extra_summary())
    images = []
    if vsink is not None:
        files["video"] = out / "track.mp4"
        st = vsink.save_stills(out / "views.png")
        if st:
            files["views"] = st
            images.append(("camera views with the tracked points, windows and state "
                           "(and the simulated robot hand)", st.name))
    for key in ("human", "robot"):
        p = plot_joints(recorder.records, out / f"joints_{key}.png", key=key,
                        truth=truth if key == "human" else None,
                        title=f"{key} joint angles (deg)" + (" - dashed: truth" if truth and key == "human" else ""))
        if p:
            files[f"joints_{key}"] = p
            images.append((f"{key} joint angles over time (red: lost)", p.name))
    (out / "summary.json").write_text(json.dumps(s, indent=1, default=str))
    files["summary"] = out / "summary.json"
    files["report"] = write_report(out, s, images, [("annotated video", "track.mp4")] if vsink else [],
                                   title=title)
    return TrackOutputs(out, s, files)


def _with_hook(frames, on_frame):
    """Yield ``frames``, calling ``on_frame(k)`` before handing frame k on."""
    for k, fr in enumerate(frames):
        on_frame(k)
        yield fr
