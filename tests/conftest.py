"""Shared fixtures: where the real data lives, and a skip when it is absent."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = (ROOT / ".." / "shared" / "data").resolve()


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """../shared/data relative to the project root; skips the test when absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real data folder {SHARED_DATA} is absent")
    return SHARED_DATA


REAL_FRAMES = 581  # frames 0-580 of the real video: the longest run a test looks at


@dataclass
class RealFrame:
    """One frame of ``real_run``: the tracker's reported ``state``, ``points`` and ``extra``
    (px), the filters' positions (px), ``finger_lost``, and the tracker after the frame: its
    ``tracker_state``, the open hand's fingertip ``radius`` and ``palm_radius`` (px, None before
    a hand is found), the background's ``bg_kind`` and ``bg_skin``, ``sat_wall`` and
    ``last_open_check`` (frame)."""

    state: str
    points: dict
    extra: dict
    filters: dict
    finger_lost: dict
    radius: float | None
    palm_radius: float | None
    bg_kind: str | None
    bg_skin: str | None
    sat_wall: bool
    last_open_check: int
    tracker_state: str


@pytest.fixture(scope="session")
def real_video(shared_data):
    """``frames(n)``: the first n frames (BGR) of the real-hand video; skips when it is absent."""
    import cv2

    video = shared_data / "dexretargeting_real_hand" / "human_hand_video.mp4"
    if not video.is_file():
        pytest.skip("the dexretargeting real-hand video is absent")

    def frames(n: int) -> list:
        cap = cv2.VideoCapture(str(video))
        out = []
        while len(out) < n:
            ok, f = cap.read()
            if not ok:
                break
            out.append(f)
        cap.release()
        return out

    frames.path = video
    return frames


@pytest.fixture(scope="session")
def real_run(real_video):
    """``run(over=None, n=REAL_FRAMES)``: a FingertipTracker with ``TrackerConfig.from_dict(over)``
    run over the real video's first ``n`` frames, one :class:`RealFrame` per frame (a deep copy:
    a test may change it freely). One run per configuration and test process: the tracker is kept
    and continued when a later test asks for more frames, so the first 200 frames of the default
    run are the same records whether a test asks for 200 or for 581 (a tracker sees frames in
    order only). Equal configurations (``{}`` and ``{"wall_open_check_every": 8}``) share a run.
    OpenCV runs on one thread while it tracks (as the benchmarks: the DFT correlation's rounding
    depends on the thread count), the caller's count restored after. Tests using this fixture
    are put on one pytest-xdist worker (``pytest_collection_modifyitems`` below), so two
    configurations compared bit for bit were run in one process."""
    import copy

    import cv2

    from handmimic.vision.config import TrackerConfig
    from handmimic.vision.tracker import FingertipTracker

    runs: dict = {}

    def run(over: dict | None = None, n: int = REAL_FRAMES) -> list:
        cfg = TrackerConfig.from_dict(dict(over or {}))
        key = repr(cfg)
        if key not in runs:
            runs[key] = (FingertipTracker(cfg), [], cv2.VideoCapture(str(real_video.path)))
        tr, recs, cap = runs[key]
        if len(recs) < n:
            threads = cv2.getNumThreads()
            cv2.setNumThreads(1)
            try:
                while len(recs) < n:
                    ok, f = cap.read()
                    if not ok:
                        break
                    res = tr.update(f)
                    hand = tr.hand
                    recs.append(RealFrame(
                        state=res.state, points=dict(res.points), extra=copy.deepcopy(res.extra or {}),
                        filters={k: tuple(float(x) for x in tr.filters[k].position) for k in tr.filters},
                        finger_lost=dict(tr.finger_lost), radius=hand.radius if hand else None,
                        palm_radius=hand.palm_radius if hand else None, bg_kind=tr.bg.kind if tr.bg else None,
                        bg_skin=tr.bg.skin if tr.bg else None, sat_wall=bool(tr._sat_wall),
                        last_open_check=tr._last_open_check, tracker_state=tr.state))
            finally:
                cv2.setNumThreads(threads)
        if len(recs) < n:
            pytest.fail(f"the real video has {len(recs)} frames, fewer than {n}")
        return copy.deepcopy(recs[:n])

    return run


def pytest_collection_modifyitems(config, items):
    """The units pytest-xdist hands its workers (pyproject.toml's ``--dist loadgroup``, in
    collection order: ``--no-loadscope-reorder``): the tests that use ``real_run`` (the group
    ``real_video``, first: the longest unit), so each tracker configuration runs over the video
    once per test run, not once per worker; every other test file one unit, so a module-scoped
    fixture (a render, a tracked run) is computed once per run, as ``--dist loadfile`` would."""
    for item in items:
        real = "real_run" in getattr(item, "fixturenames", ())
        item.add_marker(pytest.mark.xdist_group("real_video" if real else item.nodeid.split("::")[0]))
    items.sort(key=lambda it: "real_run" not in getattr(it, "fixturenames", ()))  # (stable)


def _shared_tmp(tmp_path_factory) -> Path:
    """The folder every pytest-xdist worker of this run shares (the base temp's parent under
    xdist, the base temp itself without it)."""
    import os

    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


@pytest.fixture(scope="session")
def render_seq(tmp_path_factory):
    """``render(movement, seed, **kw)``: a sequence folder rendered by
    :func:`~handmimic.synth.sequence.generate_sequence` (the benchmark's 640x480 render unless ``kw``
    says otherwise), once per test RUN and argument set: the folder lies in a cache that every
    xdist worker shares, and the first worker to ask renders it under a file lock (the others wait
    and reuse it through ``reuse=True``, which checks the settings). Tests only read it."""
    import fcntl
    import hashlib

    root = _shared_tmp(tmp_path_factory) / "render-cache"
    root.mkdir(parents=True, exist_ok=True)
    cache: dict = {}

    def render(movement: str, seed: int, **kw) -> Path:
        key = (movement, seed, tuple(sorted(kw.items())))
        if key not in cache:
            from handmimic.synth.sequence import generate_sequence

            tag = hashlib.sha1(repr(key).encode()).hexdigest()[:10]
            out = root / f"{movement}_s{seed}_{tag}"
            with open(root / f"{out.name}.lock", "w") as lock:
                fcntl.flock(lock, fcntl.LOCK_EX)
                cache[key] = generate_sequence(movement, seed, out, progress=False, reuse=True, **kw)
        return cache[key]

    return render


@pytest.fixture
def never_on_grey_wall(render_seq, monkeypatch):
    """``check(patches, movement, config)``: the colour-wall rules ``patches`` ((module, function name)
    pairs) replaced by a function that fails the test, a FingertipTracker with TrackerConfig ``config``
    run over the left view of ``movement`` seed 1 rendered on the grey wall (20 frames). The stereo
    pipeline's frames are grey (2-D), so none of the rules may run, and the tracker must track on a
    wall background that is not the saturation wall. Returns the tracker."""

    def check(patches, movement: str, config: dict):
        from handmimic.io.sequence import Sequence
        from handmimic.vision.tracker import FingertipTracker, TrackerConfig

        def boom(*a, **k):
            raise AssertionError("a colour-wall rule ran on a grey frame")

        for module, name in patches:
            monkeypatch.setattr(module, name, boom)
        seq = Sequence.open(render_seq(movement, 1, background="wall", frames=20))
        tr = FingertipTracker(TrackerConfig.from_dict(config))
        states = []
        for fr in seq.frames():
            assert fr.left.ndim == 2
            states.append(tr.update(fr.left).state)
        assert "tracking" in states and tr.bg.kind == "wall" and not tr._sat_wall
        return tr

    return check


@pytest.fixture(scope="session")
def bench_tracker():
    """The module benchmarks/bench_tracker.py (its real-video checks and variants)."""
    import importlib.util
    import sys

    spec = importlib.util.spec_from_file_location("bench_tracker_fixture", ROOT / "benchmarks" / "bench_tracker.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("bench_tracker_fixture", mod)
    spec.loader.exec_module(mod)
    return mod


def render_pair(baseline_mm: float, joints: dict, distance_mm: float, offset: tuple):
    """A rendered stereo pair (ideal 640x480 rig with that baseline) of the hand with ``joints`` (constrained,
    the rest zero) facing the camera ``distance_mm`` away at ``offset`` (mm): (rig, left, right, 3-D points,
    left px, right px) of the five tracked points."""
    from handmimic.geometry.rig import Rig
    from handmimic.hand.model import HandModel, HandPose, constrain, zero_joints
    from handmimic.synth.render import StereoRenderer

    names = ("thumb", "index", "middle", "ring", "wrist")
    rig = Rig.ideal(640, 480, baseline_mm=baseline_mm)
    j = constrain({**zero_joints(), **joints})
    pose = HandPose.facing_camera(distance_mm, offset=offset)
    with StereoRenderer(rig) as r:
        left, right = r.render(j, pose)
    pts = HandModel().points(j, pose)
    ul = {n: rig.project(pts[n][None], "left")[0] for n in names}
    ur = {n: rig.project(pts[n][None], "right")[0] for n in names}
    return rig, left, right, pts, ul, ur


@pytest.fixture(scope="session")
def pair_renderer():
    """:func:`render_pair`, for test modules' own scenes."""
    return render_pair


@pytest.fixture(scope="session")
def folded_pair():
    """A rendered stereo pair (ideal 640x480 rig, 100 mm baseline) of a hand 450 mm away with the
    index folded (MCP 75, PIP 95 deg): :func:`render_pair`'s tuple (test_stereo_fold*.py)."""
    return render_pair(100.0, {"index_mcp_fe": 75.0, "index_pip_fe": 95.0}, 450.0, (40.0, 80.0))


@pytest.fixture(scope="session")
def last_thumb_err():
    """``err(seq_dir, cfg, view)``: a FingertipTracker with TrackerConfig ``cfg`` run over one view
    ("left"/"right") of a sequence folder; the last frame's thumb point's distance (px) from the
    truth, inf when the tracker has no thumb point."""
    import numpy as np

    from handmimic.io.sequence import Sequence
    from handmimic.vision.tracker import FingertipTracker

    def err(path, cfg, view: str) -> float:
        seq = Sequence.open(path)
        tr = FingertipTracker(cfg)
        res = t = None
        for fr, t in zip(seq, seq.truth):
            res = tr.update(fr.left if view == "left" else fr.right)
        p, q = res.points["thumb"], t["points"]["thumb"][view]
        return float(np.hypot(p[0] - q[0], p[1] - q[1])) if p is not None else float("inf")

    return err


@pytest.fixture(scope="session")
def thumb_moves_run():
    """``run(seq_dir, tracker, module)``: a stereo Pipeline with TrackerConfig overrides ``tracker`` over
    a sequence folder, with ``module.apply`` (a thumb re-find step: thumb_unreach, thumb_refind_stereo)
    wrapped to log its moves. Returns (the last frame's thumb 3-D error mm, inf without xyz; its (left,
    right) px off the truth; [(frame, moved views, left px, right px)] of the step's moves)."""
    import cv2
    import numpy as np

    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline, PipelineConfig

    def run(path, tracker: dict, module):
        cv2.setNumThreads(1)
        seq = Sequence.open(path)
        truth = {t["frame"]: t["points"]["thumb"] for t in seq.truth}
        pipe = Pipeline(seq.rig, PipelineConfig.from_dict({"tracker": tracker}))
        moves = []
        orig = module.apply

        def apply(lt, rt, lres, rres, *a, **k):
            m = orig(lt, rt, lres, rres, *a, **k)
            if m:
                t = truth[lt.frame]
                moves.append((lt.frame, m) + tuple(float(np.hypot(*np.subtract(res.points["thumb"], t[v])))
                                                   for v, res in (("left", lres), ("right", rres))))
            return m

        module.apply = apply
        try:
            rec = None
            for fr in seq.frames():
                rec = pipe.process(fr).record
        finally:
            module.apply = orig
        p, t = rec["points"]["thumb"], seq.truth[-1]["points"]["thumb"]
        err = float("inf") if p["xyz"] is None else float(np.linalg.norm(np.subtract(p["xyz"], t["xyz"])))
        px = tuple(float(np.hypot(*np.subtract(p[v], t[v]))) for v in ("left", "right"))
        return err, px, moves

    return run


@pytest.fixture(scope="session")
def play_glass():
    """``play(cmds, plan)``: robot commands played through the simulator server's safety controller
    at 30 fps without real time (like the demo's server, 360 deg/s, but stepped here:
    deterministic), in the demo's scene (``plan.scene()``: the hand stands back until the arm
    reaches), the glass settled 0.3 s first. Returns (:class:`GlassLift`'s summary, the server)."""
    from handmimic.demo import GlassLift
    from handmimic.sim.server import SimServer

    def play(cmds, plan):
        srv = SimServer(port=0, realtime=False, watchdog_s=None, scene=plan.scene())
        lift = GlassLift(srv, plan, background=False)
        srv.step(0.3)  # the glass settles
        for k, c in enumerate(cmds):
            lift.on_frame(k)
            srv.safety.command(c, srv._clock())
            srv.step(1 / 30)
        return lift.summary(), srv

    return play


@pytest.fixture(scope="session")
def folded_ring_scene():
    """``make(rng, side="right")``: the thumb_hidden tests' scene, drawn from ``rng`` in this order: a
    hand model facing the camera 300-420 mm away, rolled -30..30 deg, its ring folded (MCP 50-80,
    PIP 70-100, DIP 60 deg) over the thumb; returns (model, pose, joints)."""
    from handmimic.hand.model import HandModel, HandParams, HandPose, zero_joints

    def make(rng, side="right"):
        m = HandModel(HandParams(side=side))
        pose = HandPose.facing_camera(rng.uniform(300.0, 420.0), roll_deg=rng.uniform(-30, 30))
        J = zero_joints()
        J.update(ring_mcp_fe=rng.uniform(50, 80), ring_pip_fe=rng.uniform(70, 100), ring_dip_fe=60.0)
        return m, pose, J

    return make


@pytest.fixture(scope="session")
def lockstep_run():
    """``run(seq, switch) -> ({False: records, True: records}, frames tracked, {False: pipe, True: pipe})``: two default Pipelines over
    ``seq`` frame by frame, ``switch(on)`` called before each side's frame; asserts that both sides' trackers
    give the same 2-D points on every frame (the equal-output speed switches' tests). ``frames tracked``
    counts the frames with a left-view point."""

    def run(seq, switch):
        from handmimic.pipeline import Pipeline

        pipes = {False: Pipeline(seq.rig, None), True: Pipeline(seq.rig, None)}
        recs = {False: [], True: []}
        tracked = 0
        for f in seq.frames():
            pts = {}
            for on in (False, True):
                switch(on)
                res = pipes[on].process(f)
                recs[on].append(res.record)
                pts[on] = (res.left and res.left.points, res.right and res.right.points)
            assert pts[True] == pts[False], f.index
            tracked += pts[True][0] is not None and any(v is not None for v in pts[True][0].values())
        return recs, tracked, pipes

    return run


@pytest.fixture(scope="session")
def same_records():
    """``check(new, old, atol=1e-3)``: two runs' track records agree: the same states, the same points
    present in every view, 2-D / 3-D points and human joints within ``atol`` (px, mm, deg). For the
    equal-output speed-ups' tests (a switch on against off on the same frames)."""
    import numpy as np

    def check(new, old, atol=1e-3):
        assert len(new) == len(old)
        for a, b in zip(new, old):
            assert a["state"] == b["state"]
            for p, pa in a["points"].items():
                pb = b["points"][p]
                for v in ("left", "right", "xyz"):
                    assert (pa[v] is None) == (pb[v] is None)
                    if pa[v] is not None:
                        np.testing.assert_allclose(pa[v], pb[v], atol=atol)
            if a["human"] is not None:
                for k, x in a["human"].items():
                    assert abs(x - b["human"][k]) < atol

    return check
