"""handmimic.eval.diag: the per-frame diagnosis of a sequence's last frames against the truth."""

import math

import pytest

from handmimic.eval.diag import format_frame, frame_rows, main, run_with_reasons


def _rec(left, right, xyz, source=None, ray_view=None):
    p = {"left": left, "right": right, "xyz": xyz}
    if source:
        p["source"] = source
    if ray_view:
        p["ray_view"] = ray_view
    return p


def test_a_constructed_frame_gives_its_errors():
    truth = {"frame": 5, "points": {n: _rec([100.0, 100.0], [60.0, 100.0], [0.0, 0.0, 500.0])
                                    for n in ("thumb", "index", "middle", "ring")},
             "human": {"index_mcp_fe": 70.0, "index_pip_fe": 90.0}}
    rec = {"frame": 5, "points": {n: dict(p) for n, p in truth["points"].items()},
           "human": {"index_mcp_fe": 80.0, "index_pip_fe": 90.0}}
    # the middle: left 3-4-5 px off, right exact, its 3-D from the left ray 12 mm deeper
    rec["points"]["middle"] = _rec([103.0, 104.0], [60.0, 100.0], [0.0, 5.0, 512.0], "ray", "left")
    rec["points"]["ring"] = _rec(None, [60.0, 100.0], None)
    rec["_x"] = {"stereo": {"middle": ["epipolar", 9.2, 0.0]}, "fl": {"middle": True}, "fr": {}}
    rows = frame_rows(rec, truth)
    m = rows["tips"]["middle"]
    assert m["fold"] == "L-" and m["source"] == "ray" and m["ray_view"] == "left"
    assert m["err_left"] == pytest.approx(5.0) and m["err_right"] == pytest.approx(0.0)
    assert m["err_mm"] == pytest.approx(math.hypot(5.0, 12.0)) and m["dz_mm"] == pytest.approx(12.0)
    assert m["stereo"] == ["epipolar", 9.2, 0.0]
    r = rows["tips"]["ring"]
    assert r["err_left"] is None and r["err_mm"] is None and r["fold"] == "--"
    assert rows["joints"]["index_mcp_fe"] == (80.0, 70.0)
    assert rows["joints"]["middle_mcp_fe"] == (None, None)
    text = format_frame(5, rows)
    assert "frame 5" in text and "epipolar" in text and "index_mcp 80.0/70.0" in text


def test_a_rendered_sequence_is_diagnosed(tmp_path, capsys):
    from handmimic.synth.sequence import generate_sequence

    d = generate_sequence("I", 0, tmp_path / "I_s0", size=(320, 240), frames=24, progress=False)
    records, truth = run_with_reasons(d)
    assert len(records) == 24 and len(truth) == 24
    tracked = [r for r in records if r.get("_x")]
    assert tracked  # the matcher ran and its verdicts were kept
    assert set(tracked[-1]["_x"]["stereo"]) >= {"thumb", "index", "middle", "ring"}
    rows = frame_rows(records[-1], truth[-1])
    assert rows["tips"]["thumb"]["err_left"] is not None and rows["tips"]["thumb"]["err_left"] < 10.0
    assert main([str(d), "--last", "2"]) == 0
    out = capsys.readouterr().out
    assert out.count(" frame ") == 2 and ("PASS" in out or "FAIL" in out)
