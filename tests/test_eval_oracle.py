"""handmimic.eval.oracle (session 18, fist helper): the oracle runs swap the truth in for one stage and
leave the rest of the pipeline as it is."""
import json

import numpy as np
import pytest

from handmimic.eval import oracle


@pytest.fixture(scope="module")
def seq(tmp_path_factory):
    from handmimic.synth.sequence import generate_sequence

    return generate_sequence("IM", 1, tmp_path_factory.mktemp("seq") / "IM_s1", frames=24, progress=False)


@pytest.fixture(scope="module")
def base(seq):
    return oracle.run_oracle(seq, "base")


def test_base_is_the_benchmarks_verdict(seq, base):
    from handmimic.eval.movements import evaluate_sequence

    r = base
    e = evaluate_sequence(seq)
    assert (r["success"], r["reasons"]) == (e["success"], e["reasons"])
    assert r["dropped"] == [] and r["diag"] == {}


def test_xyz_puts_the_truths_point_in_the_record(seq, base):
    from handmimic.io.sequence import Sequence

    truth = {t["frame"]: t for t in Sequence.open(seq).truth}
    r = oracle.run_oracle(seq, "xyz:index+middle")
    last = r["records"][-1]
    for f in ("index", "middle"):
        assert np.allclose(last["points"][f]["xyz"], truth[last["frame"]]["points"][f]["xyz"], atol=1e-9)
    # the other fingers keep the pipeline's own points
    b = base["records"][-1]
    assert len(base["records"]) == len(r["records"])
    assert last["points"]["ring"]["xyz"] == pytest.approx(b["points"]["ring"]["xyz"], abs=1e-3)


def test_2d_records_each_swapped_points_distances(seq):
    r = oracle.run_oracle(seq, "2d:index")
    assert r["diag"], "no frame after the calibration"
    d, folded = r["diag"][max(r["diag"])]["index_left"]
    assert set(d) >= {"thumb", "index", "middle", "ring", "wrist"} and isinstance(folded, bool)
    assert all(v >= 0 for v in d.values())


def test_palm_leaves_the_solver_as_it_was(seq):
    from handmimic.hand import ik

    before = ik.HandSolver.solve
    r = oracle.run_oracle(seq, "palm")
    assert ik.HandSolver.solve is before
    assert isinstance(r["success"], bool)


def test_bad_modes_are_refused(seq):
    with pytest.raises(ValueError):
        oracle.run_oracle(seq, "truth:index")
    with pytest.raises(ValueError):
        oracle.run_oracle(seq, "xyz:pinky")
    with pytest.raises(ValueError):
        oracle.run_oracle(seq, "2d")


def test_command_line_appends_rows(seq, tmp_path, capsys):
    out = tmp_path / "o.jsonl"
    assert oracle.main([str(out), "drop:index", str(seq)]) == 0
    rows = [json.loads(x) for x in out.read_text().splitlines()]
    assert [(r["movement"], r["seed"], r["mode"]) for r in rows] == [("IM", 1, "drop:index")]
    assert "drop:index IM_s1" in capsys.readouterr().out


def test_2d_one_view_swaps_that_view_only(seq, monkeypatch):
    """``2d:F@left`` hands the matcher the truth's point in the left view only; ``@right`` in the right
    view only (the other view keeps the tracker's own point, the one the ``uv`` log holds)."""
    from handmimic.io.sequence import Sequence
    from handmimic.vision.stereo import StereoMatcher

    truth = {t["frame"]: t for t in Sequence.open(seq).truth}
    seen = {}
    orig = StereoMatcher.match

    def spy(self, lg, rg, lp, rr, radius_px=None, folded=None):
        seen["in"] = (dict(lp), None if rr is None else dict(rr.points))
        return orig(self, lg, rg, lp, rr, radius_px=radius_px, folded=folded)

    monkeypatch.setattr(StereoMatcher, "match", spy)
    for view, other in (("left", "right"), ("right", "left")):
        r = oracle.run_oracle(seq, f"2d:index@{view}")
        frame = max(r["uv"])
        assert set(r["uv"]) == set(r["diag"]) and frame == r["records"][-1]["frame"]
        got = dict(zip(("left", "right"), seen["in"]))
        t = truth[frame]["points"]["index"]
        assert got[view]["index"] == pytest.approx(t[view], abs=1e-9)
        assert got[other]["index"] == pytest.approx(r["uv"][frame][f"index_{other}"], abs=1e-9)
        assert np.hypot(*np.subtract(got[other]["index"], t[other])) > 1e-6  # not the truth's


def test_one_view_suffix_refused_outside_2d(seq):
    with pytest.raises(ValueError):
        oracle.run_oracle(seq, "xyz:index@left")
    with pytest.raises(ValueError):
        oracle.run_oracle(seq, "2d:index@top")


@pytest.fixture(scope="module")
def fold_seq(tmp_path_factory):
    """TIMR seed 9 (the whole sequence): the right view's settle search takes the folded middle from its
    tip (2.7 px) onto the thumb's shaft (16.5 px) at frame 52 (session 19's census)."""
    from handmimic.synth.sequence import generate_sequence

    return generate_sequence("TIMR", 9, tmp_path_factory.mktemp("seq") / "TIMR_s9", progress=False)


def test_settle_refuses_only_moves_away_from_the_truth(fold_seq, monkeypatch):
    """``settle``: the tracker's settle search is wrapped while the run lasts and restored after; each
    move it refuses would have taken the point farther from the true tip, and TIMR s9's move onto the
    thumb is among them."""
    from handmimic.io.sequence import Sequence
    from handmimic.vision import still_skip

    truth = {t["frame"]: t for t in Sequence.open(fold_seq).truth}
    taken = []
    orig = still_skip.search

    def spy(tr, image, name, pred, palm, lost=False, settle=False):
        c = orig(tr, image, name, pred, palm, lost, settle)
        if settle and c is not None:
            taken.append((tr.frame, name, np.asarray(pred, float).copy(), c.uv.copy()))
        return c

    monkeypatch.setattr(still_skip, "search", spy)
    r = oracle.run_oracle(fold_seq, "settle")
    assert still_skip.search is spy  # the oracle's wrapper is gone again
    assert (52, "right", "middle") in r["refused"]
    for fr, view, name in r["refused"]:
        tip = np.asarray(truth[fr]["points"][name][view], float)
        moves = [(p, q) for f, n, p, q in taken if f == fr and n == name]
        assert any(np.hypot(*(q - tip)) > np.hypot(*(p - tip)) + oracle.SETTLE_PX for p, q in moves)
    # a move the oracle took was no farther (in its own view; the spy sees both views' moves)
    assert len(taken) > len(r["refused"])


def test_raydepth_point_is_the_best_views_ray_at_the_true_depth(seq):
    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline

    s = Sequence.open(seq)
    pipe = Pipeline(s.rig)
    t = s.truth[-1]["points"]["thumb"]
    x = np.asarray(t["xyz"], float)
    # both views exact: the true tip itself
    views = {"left": tuple(t["left"]), "right": tuple(t["right"])}
    assert np.allclose(oracle.raydepth_point(pipe, views, t, oracle.DROP_PX), x, atol=1e-6)
    # the left 4 px off, the right 1 px off: the right view's ray, the point of it nearest the true tip
    views = {"left": (t["left"][0] + 4.0, t["left"][1]), "right": (t["right"][0], t["right"][1] + 1.0)}
    p = oracle.raydepth_point(pipe, views, t, oracle.DROP_PX)
    c, u = pipe._rays({"thumb": {"right": views["right"]}})["thumb"]["right"]
    u = np.asarray(u, float) / np.linalg.norm(u)
    w = p - np.asarray(c, float)
    assert np.linalg.norm(w - u * (w @ u)) < 1e-6  # on the right ray
    assert abs((x - p) @ u) < 1e-6  # at the true depth along it
    assert 0 < np.linalg.norm(p - x) < 5.0  # off by the 1 px only
    # no view within the limit: nothing
    views = {"left": (t["left"][0] + 9.0, t["left"][1]), "right": None}
    assert oracle.raydepth_point(pipe, views, t, oracle.DROP_PX) is None


def test_raydepth_mode_runs_and_needs_fingers(seq):
    r = oracle.run_oracle(seq, "raydepth:index")
    assert r["dropped"] and all(f == "index" for _, f in r["dropped"])
    last = r["records"][-1]
    assert last["points"]["index"]["source"] == "stereo"
    with pytest.raises(ValueError):
        oracle.run_oracle(seq, "raydepth")
