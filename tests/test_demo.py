"""`handmimic demo`: the whole system with no camera, its outputs and its report."""

import json

from handmimic.cli import main
from handmimic.io.trackfile import read_track


def test_quick_demo_writes_a_report_with_views_robot_and_plots(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--quick", "--out", str(out)]) == 0
    said = capsys.readouterr().out
    assert "report.html" in said
    recs = read_track(out / "track.jsonl")
    truth = [json.loads(x) for x in (out / "sequence" / "truth.jsonl").read_text().splitlines()]
    assert len(recs) == len(truth) > 50
    assert sum(r["state"] == "tracking" for r in recs) > 0.9 * len(recs)
    assert any(r.get("robot") for r in recs)
    page = (out / "report.html").read_text()
    for name in ("views.png", "joints_human.png", "joints_robot.png", "track.mp4"):
        assert name in page and (out / name).stat().st_size > 1000, name
    summary = json.loads((out / "summary.json").read_text())
    assert summary["robot_round_trip_ms_p50"] is not None  # commands really reached the simulator
    # the grasp of fig. 7, as measured in the simulator during this run (the value depends on the tracking)
    assert {"glass_max_tilt_deg", "glass_lift_mm", "glass_held", "grasp"} <= set(summary)
    assert "glass max tilt" in page
