"""track.jsonl / truth.jsonl (DESIGN.md contract 3) and the shared names."""

from __future__ import annotations

import json

import numpy as np
import pytest

from handmimic.errors import HandmimicError
from handmimic.io import HUMAN_JOINTS, POINTS, STATES, TrackWriter, make_record, read_track


def test_names_follow_design():
    assert POINTS == ("thumb", "index", "middle", "ring", "wrist")
    assert HUMAN_JOINTS[:4] == ["thumb_tm_fe", "thumb_mcp_aa", "thumb_mcp_fe", "thumb_ip_fe"]
    assert HUMAN_JOINTS[4:8] == ["index_mcp_aa", "index_mcp_fe", "index_pip_fe", "index_dip_fe"]
    assert len(HUMAN_JOINTS) == 16 and len(set(HUMAN_JOINTS)) == 16 and HUMAN_JOINTS[-1] == "ring_dip_fe"
    assert STATES == ("init", "tracking", "lost")


def _records(n=5):
    rng = np.random.default_rng(0)
    out = []
    for i in range(n):
        pts = {
            name: {"left": rng.uniform(0, 640, 2), "right": rng.uniform(0, 640, 2).astype(np.float32), "xyz": rng.uniform(-100, 600, 3)}
            for name in POINTS
        }
        pts["ring"]["right"] = None  # not seen in the right view
        human = {j: np.float64(rng.uniform(0, 90)) for j in HUMAN_JOINTS}
        out.append(make_record(np.int64(i), i / 30, "tracking" if i else "init", pts, human=human, robot={"j0": 1.5}))
    return out


def test_round_trip(tmp_path):
    recs = _records()
    path = tmp_path / "track.jsonl"
    with TrackWriter(path) as w:
        for r in recs:
            w.write(r)
    back = read_track(path)
    assert len(back) == 5 and back[0]["state"] == "init" and back[3]["frame"] == 3
    for a, b in zip(recs, back):
        assert a["frame"] == b["frame"] and a["t"] == pytest.approx(b["t"])
        assert b["points"]["ring"]["right"] is None
        np.testing.assert_allclose(b["points"]["index"]["xyz"], a["points"]["index"]["xyz"])
        np.testing.assert_allclose(b["points"]["thumb"]["right"], a["points"]["thumb"]["right"], rtol=1e-6)
        assert b["human"].keys() == set(HUMAN_JOINTS) and b["robot"] == {"j0": 1.5}


def test_nan_and_numpy_become_json(tmp_path):
    path = tmp_path / "t.jsonl"
    with TrackWriter(path) as w:
        w.write({"frame": np.int32(1), "x": np.nan, "arr": np.array([1.0, np.inf, 2.0]), "ok": np.bool_(True)})
        w.write(make_record(2, 0.1, "lost", {"index": {"left": [np.nan, 3.0], "xyz": None}}))
    lines = path.read_text().splitlines()
    assert json.loads(lines[0]) == {"frame": 1, "x": None, "arr": [1.0, None, 2.0], "ok": True}
    assert "NaN" not in path.read_text()
    rec = json.loads(lines[1])
    assert rec["points"]["index"] == {"left": None, "right": None, "xyz": None}
    assert "human" not in rec


def test_each_line_is_flushed(tmp_path):
    path = tmp_path / "t.jsonl"
    w = TrackWriter(path)
    w.write(make_record(0, 0.0, "init", {}))
    assert len(read_track(path)) == 1  # readable while still open
    w.write(make_record(1, 0.03, "tracking", {}))
    assert len(read_track(path)) == 2
    w.close()
    with pytest.raises(ValueError, match="closed"):
        w.write({})


def test_malformed_line_names_file_and_line(tmp_path):
    path = tmp_path / "track.jsonl"
    path.write_text('{"frame": 0}\n\n{"frame": 1}\n{"frame": 2, oops}\n')
    with pytest.raises(HandmimicError, match=r"track\.jsonl, line 4: not valid JSON"):
        read_track(path)
    path.write_text('{"frame": 0}\n[1, 2]\n')
    with pytest.raises(HandmimicError, match=r"line 2: expected a JSON object"):
        read_track(path)
    with pytest.raises(HandmimicError, match="not found"):
        read_track(tmp_path / "missing.jsonl")


def test_make_record_rejects_bad_input():
    with pytest.raises(ValueError, match="state"):
        make_record(0, 0, "flying", {})
    with pytest.raises(ValueError, match="index.left must have 2"):
        make_record(0, 0, "init", {"index": {"left": [1, 2, 3]}})
    with pytest.raises(ValueError, match="unknown keys"):
        make_record(0, 0, "init", {"index": {"uv": [1, 2]}})


def test_truncated_last_line_can_be_dropped(tmp_path):
    path = tmp_path / "track.jsonl"
    path.write_text('{"frame": 0}\n{"frame": 1}\n{"frame": 2, "poi')
    with pytest.raises(HandmimicError, match="line 3"):
        read_track(path)
    assert [r["frame"] for r in read_track(path, strict=False)] == [0, 1]
    path.write_text('{"frame": 0}\n{"fra\n{"frame": 2}\n')
    with pytest.raises(HandmimicError, match="line 2"):
        read_track(path, strict=False)


def test_make_record_keeps_the_xyz_source_tags_and_checks_them():
    rec = make_record(3, 0.1, "tracking", {"index": {"left": [1, 2], "xyz": [1, 2, 300],
                                                    "source": "ray", "ray_view": "left"}})
    assert rec["points"]["index"]["source"] == "ray" and rec["points"]["index"]["ray_view"] == "left"
    with pytest.raises(ValueError, match="index.source must be one of"):
        make_record(0, 0, "tracking", {"index": {"source": "guess"}})
    # the hand model's thumbs (thumb_hidden, thumb_fold) are contract-3 sources too
    for src in ("hidden", "fold"):
        assert make_record(0, 0, "tracking", {"thumb": {"xyz": [1, 2, 3], "source": src}})["points"]["thumb"]["source"] == src
