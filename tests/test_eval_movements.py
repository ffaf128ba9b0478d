"""`bench movements`: the table's rows agree with the per-sequence verdicts; render variations reach
the rendered sequences; bad input is one clear line."""

import json

import pytest

from handmimic.cli import main
from handmimic.eval.movements import bench_movements, format_movements


def test_open_hand_row_on_a_wall_with_distortion(tmp_path):
    res = bench_movements(sequences=1, workers=1, movements=("OH",), progress=False, keep_dir=str(tmp_path),
                          render={"background": "wall", "distortion": True, "principal_offset": True})
    meta = json.loads((tmp_path / "OH_s0" / "meta.json").read_text())
    assert meta["background"] == "wall" and meta["distortion"] and meta["principal_offset"]
    (row,) = res["rows"]
    assert row["movement"] == "OH" and row["sequences"] == 1
    # success and failures agree: a failed sequence always says why
    assert (row["success"] == 1.0) == (row["failures"] == [])
    assert res["overall_success"] == row["success"]
    assert 0.0 <= row["fraction_tracked"] <= 1.0
    if row["median_px"] is not None:  # the open hand held still: tracked to a few px
        assert row["median_px"] < 5.0
    table = format_movements(res)
    assert "background wall" in table and "| OH |" in table


def test_cli_keeps_the_renders_and_writes_a_line_per_sequence(tmp_path, capsys):
    keep, lines = tmp_path / "renders", tmp_path / "out" / "seq.jsonl"
    assert main(["bench", "movements", "--movement", "OH", "--sequences", "1", "--seed", "3", "--workers", "1",
                 "--keep", str(keep), "--jsonl", str(lines), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    (row,) = res["rows"]
    (line,) = [json.loads(x) for x in lines.read_text().splitlines()]
    assert (line["movement"], line["seed"]) == ("OH", 3)
    assert line["success"] == (row["success"] == 1.0) and line["median_mm"] == pytest.approx(row["median_mm"])
    assert (keep / "OH_s3" / "truth.jsonl").is_file() and (keep / "OH_s3" / "meta.json").is_file()
    assert json.loads((keep / "OH_s3" / "meta.json").read_text())["seed"] == 3


def test_cli_unwritable_keep_folder_is_one_line(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    assert main(["bench", "movements", "--movement", "OH", "--sequences", "1",
                 "--keep", str(tmp_path / "file" / "sub")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot create the --keep folder" in err[0]


def test_unknown_render_setting_is_refused():
    with pytest.raises(ValueError, match="unknown render setting"):
        bench_movements(sequences=1, workers=1, movements=("OH",), progress=False, render={"fog": 1})


def test_cli_unknown_movement_is_one_line(capsys):
    assert main(["bench", "movements", "--movement", "XYZ", "--sequences", "1"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown movement 'XYZ'" in err[0]


def test_cli_bad_background_is_a_usage_error(capsys):
    assert main(["bench", "movements", "--background", "fog", "--sequences", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--background" in err[0]


def test_failing_parts_count_each_sequence_once_per_part():
    from handmimic.eval.movements import _failing_parts, _parts

    rs = [{"reasons": ["thumb: 24.5 mm off", "index: 28.0 mm off", "index_mcp_fe: 49.0 deg off"]},
          {"reasons": ["thumb: no 3-D point", "state lost on the last frame"]},
          {"reasons": []}]
    parts = _failing_parts(rs)
    assert parts == {"thumb": 2, "index": 1, "index_mcp_fe": 1, "state": 1}
    assert list(parts)[0] == "thumb"  # most frequent first
    assert _parts({"failing_parts": parts}, top=2) == "thumb 2, index 1 ..."
