"""benchmarks/bench_oracle.py (session 21, oracle helper): the truth-swap oracle's ``none`` variant is
the benchmark's verdict, and the truth variants put the truth where they must."""
import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

_PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_oracle.py"
_spec = importlib.util.spec_from_file_location("bench_oracle", _PATH)
bo = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bo)


@pytest.fixture(scope="module")
def seq(tmp_path_factory):
    from handmimic.synth.sequence import generate_sequence

    return generate_sequence("IM", 1, tmp_path_factory.mktemp("seq") / "IM_s1", frames=24, progress=False)


@pytest.fixture(scope="module")
def truth(seq):
    from handmimic.io.sequence import Sequence

    return {t["frame"]: t for t in Sequence.open(seq).truth}


@pytest.fixture(scope="module")
def none(seq):
    return bo.run_variant(seq, "none")


def test_none_is_the_benchmarks_verdict(seq, none):
    from handmimic.eval.metrics import final_verdict
    from handmimic.eval.movements import evaluate_sequence, run_sequence_dir
    from handmimic.io.sequence import Sequence

    e = evaluate_sequence(seq)
    assert (none["success"], none["reasons"]) == (e["success"], e["reasons"])
    assert none["swapped"] == 0 and none["last_swap"] is None
    v = final_verdict(run_sequence_dir(seq)[0], Sequence.open(seq).truth)
    for j, d in v.joint_deg.items():
        assert none["joint_deg"][j] == pytest.approx(d, abs=0.05)


def test_xyz_all_puts_every_true_point_in(seq, truth):
    r = bo.run_variant(seq, "xyz_all")
    assert r["swapped"] > 0
    assert all(x == 0.0 for x in r["tip_mm"].values()), r["tip_mm"]
    assert all(d["mm"] == 0.0 and d["sight_mm"] == 0.0 for d in r["tips"].values()), r["tips"]
    last = r["records"][-1]
    for f in bo.ALL_POINTS:
        assert np.allclose(last["points"][f]["xyz"], truth[last["frame"]]["points"][f]["xyz"], atol=1e-9)
        assert last["points"][f]["source"] == "stereo"


def test_xyz_swaps_only_the_stereo_fingers(seq, truth, none):
    r = bo.run_variant(seq, "xyz")
    assert r["swapped"] > 0 and len(r["records"]) == len(none["records"])
    frame, fingers = r["last_swap"]
    assert fingers and set(fingers) <= set(bo.ALL_POINTS)
    (rec,) = [x for x in r["records"] if x["frame"] == frame]
    for f in bo.ALL_POINTS:
        got = rec["points"][f]["xyz"]
        on = got is not None and np.allclose(got, truth[frame]["points"][f]["xyz"], atol=1e-9)
        assert on == (f in fingers), f  # the swapped fingers hold the truth, the others their own point


def test_all_truth_with_the_palm_solves_the_scored_joints(seq):
    """Every input true: what is left is the IK and the calibrated hand model (a few deg at most here)."""
    r = bo.run_variant(seq, "xyz_all+palm")
    assert r["success"], r["reasons"]
    assert all(d is not None and d < 5.0 for d in r["joint_deg"].values()), r["joint_deg"]


def test_tip_detail_splits_the_error_along_the_sight_line():
    gt = {"points": {"index": {"xyz": [0.0, 0.0, 500.0], "left": [320.0, 240.0], "right": [300.0, 240.0]}}}
    rec = {"points": {"index": {"xyz": [3.0, 0.0, 504.0], "left": [323.0, 244.0], "right": None,
                                "source": "stereo"}}}
    d = bo.tip_detail(rec, gt)["index"]
    assert (d["mm"], d["sight_mm"], d["across_mm"], d["px_left"]) == (5.0, 4.0, 3.0, 5.0)
    assert "px_right" not in d and d["source"] == "stereo"
    assert bo.tip_detail(rec, None) == {}


def test_stereo_only_keeps_the_pipelines_points(seq, truth):
    r = bo.run_variant(seq, "stereo_only")
    assert r["swapped"] > 0
    last = r["records"][-1]
    t = truth[last["frame"]]
    # no truth goes in: the tips keep their own (nonzero) errors
    assert all(not np.allclose(last["points"][f]["xyz"], t["points"][f]["xyz"], atol=1e-6)
               for f in bo.ALL_POINTS if last["points"][f]["xyz"] is not None)


def test_variant_names_are_checked():
    assert bo.parse_variant("none") == frozenset()
    assert bo.parse_variant("xyz_all+palm") == {"xyz_all", "palm"}
    assert bo.parse_variant("stereo_only+palm") == {"stereo_only", "palm"}
    for bad in ("", "2d", "xyz+xyz_all", "palm+nope", "xyz+stereo_only"):
        with pytest.raises(ValueError):
            bo.parse_variant(bad)


def test_main_prints_json(seq, capsys):
    assert bo.main([str(seq), "--variants", "none,palm", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    (row,) = out["rows"]
    assert (row["movement"], row["seed"]) == ("IM", 1)
    assert [v["variant"] for v in row["variants"]] == ["none", "palm"]
    assert set(row["variants"][1]["joint_deg"]) == {f"{f}_{j}" for f in ("index", "middle", "ring")
                                                    for j in ("mcp_fe", "pip_fe")}


def test_the_ray_stages_parse():
    assert bo.parse_variant("ray_depth") == {"ray_depth"}
    assert bo.parse_variant("ray_truth+palm") == {"ray_truth", "palm"}
    assert bo.parse_variant("knuckle_ray") == {"knuckle_ray"}
    with pytest.raises(ValueError, match="ray_depth and ray_truth"):
        bo.parse_variant("ray_depth+ray_truth")


def _fold_scene(off):
    import math

    from handmimic.hand.ik import HandSolver, IKConfig
    from handmimic.hand.model import zero_joints
    from test_ik_fold_relax import TARGET, _scene

    model, pose, cal, xyz, rays, tip = _scene(*TARGET, off)
    s = HandSolver(cal, IKConfig(fold_relax_w=None))  # the plain search (fold_relax off) as the baseline
    s.solve(model.points(zero_joints(), pose))
    target = (None, math.radians(TARGET[0]), math.radians(TARGET[1]))
    by = {7: {"points": {"index": {"xyz": list(tip)}}, "human": {"index_mcp_aa": 0.0, "index_mcp_fe": TARGET[0],
                                                                   "index_pip_fe": TARGET[1]}}}
    return s, rays["index"], target, by, tip


def test_ray_depth_puts_the_tip_at_the_truths_depth_on_the_rays():
    from handmimic.hand.ik import HandSolver

    s, rays, target, by, tip = _fold_scene((0.0, -4.0, 0.0))
    state = {"frame": 7, "swapped": 0, "ray_fingers": None}
    base = s._fold_inset(s._solve_fold_stereo, "index", rays, s._wrist, target)
    fold_inset, _ = bo.ray_oracle_solves(by, state, "ray_depth", lambda: s)
    out = fold_inset(s, s._solve_fold_stereo, "index", rays, s._wrist, target)
    assert state["swapped"] == 1 and state["ray_fingers"] == (7, "index")
    u = tip / np.linalg.norm(tip)
    assert abs((out[4] - tip) @ u) < 0.5  # the truth's depth along the left sight line
    assert np.linalg.norm(out[4] - tip) < np.linalg.norm(base[4] - tip)
    assert np.linalg.norm(out[4] - tip) == pytest.approx(4.0, abs=1.0)  # the rays' own 2-D error stays
    # another solver (not the pipeline's) and a frame without truth: the pipeline's own solve
    other = HandSolver(s.calibration, s.config)
    other._prev, other._wrist = dict(s._prev), s._wrist
    assert np.allclose(fold_inset(other, other._solve_fold_stereo, "index", rays, s._wrist, target)[4], base[4])
    state["frame"] = 8
    assert np.allclose(fold_inset(s, s._solve_fold_stereo, "index", rays, s._wrist, target)[4], base[4])


def test_ray_truth_rays_pass_through_the_true_tip():
    s, rays, target, by, tip = _fold_scene((0.0, -4.0, 0.0))
    state = {"frame": 7, "swapped": 0, "ray_fingers": None}
    fold_inset, _ = bo.ray_oracle_solves(by, state, "ray_truth", lambda: s)
    out = fold_inset(s, s._solve_fold_stereo, "index", rays, s._wrist, target)
    assert np.linalg.norm(out[4] - tip) < 1.0  # the truth at the prior's target: the search finds it


def test_pip_ray_charges_the_pip_off_its_true_rays():
    import math

    s, rays, target, by, tip = _fold_scene((0.0, 0.0, 0.0))
    state = {"frame": 7, "swapped": 0}
    s.right_centre = (50.0, 0.0, 0.0)
    fn = bo.pip_ray_prior(by, state, lambda: s)
    lg = s._long["index"]
    plain = s._fold_prior_fn(lg, 100.0, 1.0, 1.0, target[1], target[2])
    prior = fn(s, lg, 100.0, 1.0, 1.0, target[1], target[2])
    m, p = target[1], target[2]
    assert prior(m, p) == pytest.approx(plain(m, p), abs=1e-6)  # the true PIP: on both its rays
    off = math.radians(10.0)
    assert prior(m + off, p) - plain(m + off, p) > 10.0  # 10 deg of MCP moves the PIP ~8 mm
