"""The measured success criterion of DESIGN.md and the error samples."""

import copy

import pytest

from handmimic.eval.metrics import SCORED_JOINTS, TIPS, final_verdict, sequence_errors, summarize
from handmimic.eval.movements import paper_success


def _truth(n=3):
    recs = []
    for i in range(n):
        recs.append({
            "frame": i, "t": i / 30, "state": "tracking",
            "points": {p: {"left": [100.0 + i, 200.0], "right": [90.0 + i, 200.0], "xyz": [10.0, 20.0, 500.0]}
                       for p in TIPS + ("wrist",)},
            "human": {j: 30.0 for j in SCORED_JOINTS},
        })
    return recs


def test_perfect_track_succeeds_with_zero_error():
    truth = _truth()
    v = final_verdict(copy.deepcopy(truth), truth)
    assert v.success and v.reasons == []
    e = sequence_errors(copy.deepcopy(truth), truth)
    assert e.fraction_tracked == 1.0 and max(e.px) == 0 and max(e.mm) == 0 and max(e.deg) == 0


@pytest.mark.parametrize("mutate, reason", [
    (lambda r: r.update(state="lost"), "lost"),
    (lambda r: r["points"]["ring"].update(xyz=[10.0, 20.0, 516.0]), "ring: 16.0 mm off"),
    (lambda r: r["points"]["thumb"].update(xyz=None), "thumb: no 3-D point"),
    (lambda r: r["human"].update(middle_pip_fe=46.0), "middle_pip_fe: 16.0 deg off"),
    (lambda r: r["human"].pop("index_mcp_fe"), "index_mcp_fe: not solved"),
])
def test_each_criterion_can_fail_the_sequence(mutate, reason):
    truth = _truth()
    track = copy.deepcopy(truth)
    mutate(track[-1])
    v = final_verdict(track, truth)
    assert not v.success
    assert any(reason in r for r in v.reasons), v.reasons


def test_within_thresholds_still_succeeds():
    truth = _truth()
    track = copy.deepcopy(truth)
    track[-1]["points"]["index"]["xyz"] = [10.0, 20.0, 514.9]
    track[-1]["human"]["ring_mcp_fe"] = 44.9
    assert final_verdict(track, truth).success


def test_errors_and_fraction_tracked():
    truth = _truth(4)
    track = copy.deepcopy(truth)
    track[1]["points"]["index"]["left"] = [104.0, 204.0]  # 5 px off (truth 101, 200)
    track[2]["state"] = "lost"
    e = sequence_errors(track, truth)
    assert e.frames == 4 and e.tracked == 3
    assert max(e.px) == pytest.approx(5.0)
    assert summarize([1, 2, 3])["p50"] == 2 and summarize([])["p50"] is None


def test_paper_table():
    assert [paper_success(m) for m in ("OH", "T", "I", "M", "R", "TI", "TIM", "TIMR", "CH")] == \
        [100, 89, 92, 91, 90, 85, 80, 74, 73]


def test_stereo_and_ray_points_are_counted_apart():
    truth = _truth(2)
    track = copy.deepcopy(truth)
    track[0]["points"]["thumb"]["xyz"] = [10.0, 20.0, 520.0]  # 20 mm off, from a ray
    track[0]["points"]["thumb"]["source"] = "ray"
    track[1]["points"]["index"]["xyz"] = [13.0, 24.0, 500.0]  # 5 mm off, stereo
    e = sequence_errors(track, truth)
    assert e.mm_ray == [pytest.approx(20.0)]
    assert len(e.mm_stereo) == 7 and max(e.mm_stereo) == pytest.approx(5.0)
    assert sorted(e.mm) == sorted(e.mm_ray + e.mm_stereo)


def test_hidden_thumb_points_are_not_counted_as_stereo():
    truth = _truth(1)
    track = copy.deepcopy(truth)
    track[0]["points"]["thumb"]["xyz"] = [10.0, 20.0, 512.0]  # 12 mm off, the model's hidden thumb
    track[0]["points"]["thumb"]["source"] = "hidden"
    e = sequence_errors(track, truth)
    assert e.mm_ray == [pytest.approx(12.0)]
    assert max(e.mm_stereo) < 12.0 and len(e.mm_stereo) == len(e.mm) - 1
