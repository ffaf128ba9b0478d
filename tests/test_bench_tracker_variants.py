"""``benchmarks/bench_tracker.py --real VIDEO --variants``: the real video in the variants of
REAL_VARIANTS (start frames, seeded noise, 640x360), a row of swap/pair checks each and their mean."""

from __future__ import annotations

import json

import numpy as np
import pytest


def test_variant_frames_are_the_variants_and_the_noise_repeats(bench_tracker):
    B = bench_tracker
    assert B.REAL_VARIANTS == {"s0": (0, 0.0, None), "s3": (3, 0.0, None), "s7": (7, 0.0, None),
                               "s11": (11, 0.0, None), "s15": (15, 0.0, None), "n8s0": (0, 8.0, None),
                               "n8s5": (5, 8.0, None), "r360": (0, 0.0, (640, 360))}
    rng = np.random.default_rng(3)
    clip = [rng.integers(40, 216, (72, 128, 3), dtype=np.uint8) for _ in range(20)]
    for name in ("s0", "s3", "s15"):
        v = B.variant_frames(clip, name)
        start = B.REAL_VARIANTS[name][0]
        assert len(v) == 20 - start
        got = list(v)
        assert len(got) == 20 - start and all(np.array_equal(a, b) for a, b in zip(got, clip[start:]))
    n = B.variant_frames(clip, "n8s5")
    first, again = list(n), list(n)
    third = list(B.variant_frames(clip, "n8s5"))
    assert len(first) == 15
    assert all(np.array_equal(a, b) and np.array_equal(a, c) for a, b, c in zip(first, again, third))
    # noise of sigma 8 on frames 5.. (not on 0..), and not the same noise on each frame
    d = [a.astype(float) - b for a, b in zip(first, clip[5:])]
    assert all(7.5 < x.std() < 8.5 and abs(x.mean()) < 0.3 for x in d)
    assert not np.array_equal(d[0], d[1])
    # n8s0's frame 5 is not n8s5's first: each variant's noise starts at its own first frame
    assert not np.array_equal(list(B.variant_frames(clip, "n8s0"))[5], first[0])
    small = list(B.variant_frames(clip, "r360"))
    assert len(small) == 20 and small[0].shape == (360, 640, 3)


def test_variant_mean_is_the_mean_of_the_rows(bench_tracker):
    B = bench_tracker
    rows = {"a": dict.fromkeys(B.VARIANT_MEAN_KEYS, 1.0), "b": dict.fromkeys(B.VARIANT_MEAN_KEYS, 4.0),
            "c": dict.fromkeys(B.VARIANT_MEAN_KEYS, 10.0)}
    rows["b"]["order_swapped_frames"] = 16
    m = B.variant_mean(rows)
    assert m["order_swapped_frames"] == 9.0 and m["tracked_all_four"] == 5.0 and set(m) == set(B.VARIANT_MEAN_KEYS)


def test_missing_video_is_a_clear_error(bench_tracker, tmp_path):
    B = bench_tracker
    with pytest.raises(SystemExit, match="does not exist"):
        B.main(["--real", str(tmp_path / "none.mp4"), "--variants"])
    with pytest.raises(SystemExit, match="unknown variant"):
        B.main(["--real", str(tmp_path / "none.mp4"), "--variants", "s0,s99"])


def test_real_video_variants_first_frames(bench_tracker, shared_data, real_video, capsys):
    """The first 40 frames, from frame 0 and with noise from frame 5: the JSON's rows, their mean,
    the same numbers as the plain --real for s0, and the table."""
    real_video(1)  # (skips when the video is absent)
    B = bench_tracker
    video = str(shared_data / "dexretargeting_real_hand" / "human_hand_video.mp4")
    assert B.main(["--real", video, "--variants", "s0,n8s5", "--frames", "40", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    rows = res["variants"]
    assert list(rows) == ["s0", "n8s5"] and rows["s0"]["frames"] == 40 and rows["n8s5"]["frames"] == 35
    for r in rows.values():
        assert r["tracked_all_four"] >= 0.9 and r["order_swapped_frames"] == 0 and r["flex_wrong_frames"] == 0
        assert r["lost_frames"] == round(r["frames"] * (1 - r["tracked_all_four"]))
        assert r["all_four_no_flag_pairs"] == r["swap_checks"]["all_four_no_flag_pairs"] <= r["tracked_all_four"]
    for k in B.VARIANT_MEAN_KEYS:
        assert res["mean"][k] == pytest.approx((rows["s0"][k] + rows["n8s5"][k]) / 2)
    assert B.main(["--real", video, "--frames", "40", "--json"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert plain["tracked_all_four"] == rows["s0"]["tracked_all_four"]
    assert plain["swap_checks"]["all_four_no_flag_pairs"] == rows["s0"]["all_four_no_flag_pairs"]
    B.print_variants(res)
    lines = capsys.readouterr().out.splitlines()
    assert lines[2].split()[0] == "s0" and lines[3].split()[0] == "n8s5" and lines[-1].split()[0] == "mean"
