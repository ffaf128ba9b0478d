"""Sequence folders from `generate_sequence` and `handmimic synth`: contracts 2 and 3, truth, seeds, errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from handmimic.cli import main
from handmimic.errors import HandmimicError
from handmimic.geometry.rig import Rig
from handmimic.hand.model import ALL_JOINTS, HUMAN_JOINTS, HandModel, HandParams, HandPose
from handmimic.io.names import HUMAN_JOINTS as DESIGN_JOINTS
from handmimic.io.sequence import Sequence
from handmimic.synth.movements import MOVEMENTS
from handmimic.synth.sequence import GENERATOR, generate_sequence

SMALL = (160, 120)


@pytest.fixture(scope="module")
def seq_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("synth") / "TI_s3"
    return generate_sequence("TI", 3, out, size=SMALL, frames=14, distortion=True, principal_offset=True,
                             noise=2.0, progress=False)


def test_folder_follows_contract_2(seq_dir):
    seq = Sequence.open(seq_dir)
    assert len(seq) == 14 and seq.is_stereo and seq.size == SMALL and seq.fps == 30
    fr = seq.frame(0)
    assert fr.left.dtype == np.uint8 and fr.left.shape == (SMALL[1], SMALL[0]) and fr.right.shape == fr.left.shape
    meta = json.loads((seq_dir / "meta.json").read_text())
    assert meta["generator"] == GENERATOR and meta["movement"] == "TI" and meta["seed"] == 3
    assert meta["fps"] == 30 and meta["frames"] == 14 and meta["distortion"] and meta["hold_frames"] >= 10
    assert HandParams.from_dict(meta["hand"]).to_dict() == meta["hand"]
    assert meta["look"]["noise_sigma"] == 2.0


def test_truth_follows_contract_3_and_reprojects(seq_dir):
    seq = Sequence.open(seq_dir)
    rig = Rig.load(seq_dir / "rig.yaml")
    assert rig.has_distortion("left")
    truth = seq.truth
    assert [r["frame"] for r in truth] == list(range(14))
    assert all(r["state"] == "tracking" for r in truth)
    for rec in truth:
        assert set(rec["points"]) == {"thumb", "index", "middle", "ring", "wrist", "little"}
        assert set(DESIGN_JOINTS) <= set(rec["human"]) and set(ALL_JOINTS) == set(rec["human"])
        xyz = np.array([p["xyz"] for p in rec["points"].values()])
        for view in ("left", "right"):
            uv = np.array([p[view] for p in rec["points"].values()])
            assert np.abs(rig.project(xyz, view) - uv).max() < 1e-6
    # the truth is the hand model's forward kinematics at the recorded joints and pose
    params = HandParams.from_dict(json.loads((seq_dir / "meta.json").read_text())["hand"])
    last = truth[-1]
    pose = HandPose(np.array(last["pose"]["R"]), np.array(last["pose"]["t"]))
    pts = HandModel(params).points(last["human"], pose)
    for k, p in last["points"].items():
        assert np.allclose(pts[k], p["xyz"], atol=1e-9)
    assert last["human"]["index_mcp_fe"] >= 60 and last["human"]["middle_mcp_fe"] == 0
    assert set(HUMAN_JOINTS) == set(DESIGN_JOINTS)


def test_fingertip_pixels_are_hand(seq_dir):
    seq = Sequence.open(seq_dir)
    for i in (0, 13):
        fr, rec = seq.frame(i), seq.truth[i]
        for view, img in (("left", fr.left), ("right", fr.right)):
            for f in ("thumb", "index", "middle", "ring"):
                u, v = np.rint(rec["points"][f][view]).astype(int)
                assert img[v, u] > 40, (i, view, f)


def test_same_seed_same_sequence_other_seed_differs(tmp_path):
    a = generate_sequence("M", 9, tmp_path / "a", size=(96, 72), frames=12, noise=3.0, progress=False)
    b = generate_sequence("M", 9, tmp_path / "b", size=(96, 72), frames=12, noise=3.0, progress=False)
    c = generate_sequence("M", 10, tmp_path / "c", size=(96, 72), frames=12, noise=3.0, progress=False)
    for view in ("left", "right"):
        for name in ("000000.png", "000011.png"):
            assert (a / view / name).read_bytes() == (b / view / name).read_bytes()
            assert (a / view / name).read_bytes() != (c / view / name).read_bytes()
    assert (a / "truth.jsonl").read_text() == (b / "truth.jsonl").read_text()
    assert (a / "truth.jsonl").read_text() != (c / "truth.jsonl").read_text()
    assert (a / "rig.yaml").read_text() == (b / "rig.yaml").read_text()


def test_reuse_keeps_a_matching_render_and_redoes_any_other(tmp_path):
    kw = dict(size=(96, 72), frames=12, noise=3.0, progress=False)
    a = generate_sequence("M", 9, tmp_path / "a", **kw)
    frame = a / "left" / "000005.png"
    frame.write_bytes(b"marker")  # a re-render would overwrite it
    assert generate_sequence("M", 9, a, reuse=True, **kw) == a
    assert frame.read_bytes() == b"marker"
    # any other setting (here the noise) renders again
    generate_sequence("M", 9, a, reuse=True, **{**kw, "noise": 2.0})
    assert frame.read_bytes() != b"marker"
    assert json.loads((a / "meta.json").read_text())["look"]["noise_sigma"] == 2.0
    # a render cut short (fewer frames than its settings give) is never reused
    frame.write_bytes(b"marker")
    meta = json.loads((a / "meta.json").read_text())
    (a / "meta.json").write_text(json.dumps({**meta, "frames": 7}))
    generate_sequence("M", 9, a, reuse=True, **{**kw, "noise": 2.0})
    assert frame.read_bytes() != b"marker"
    # without reuse an existing render is always redone
    frame.write_bytes(b"marker")
    generate_sequence("M", 9, a, **{**kw, "noise": 2.0})
    assert frame.read_bytes() != b"marker"


def test_mono_and_wall(tmp_path):
    p = generate_sequence("OH", 0, tmp_path / "m", size=(96, 72), frames=12, mono=True, background="wall",
                          progress=False)
    seq = Sequence.open(p)
    assert not seq.is_stereo and seq.truth[0]["points"]["index"]["right"] is None
    assert np.median(seq.frame(0).left[:5, :5]) > 100


def test_bad_arguments_raise_clear_errors(tmp_path):
    with pytest.raises(HandmimicError, match="unknown movement"):
        generate_sequence("QQ", 0, tmp_path / "x")
    with pytest.raises(HandmimicError, match="background"):
        generate_sequence("I", 0, tmp_path / "x", background="sky")


def test_cli_writes_one_sequence(tmp_path, capsys):
    out = tmp_path / "seq"
    assert main(["synth", "--movement", "ir", "--seed", "2", "--size", "96x72", "--frames", "12",
                 "--noise", "1", "--blur", "0.5", "--out", str(out), "--no-progress"]) == 0
    seq = Sequence.open(out)
    assert len(seq) == 12 and seq.size == (96, 72) and seq.meta["movement"] == "IR"
    assert "wrote" in capsys.readouterr().out


def test_cli_all_writes_every_movement(tmp_path):
    assert main(["synth", "--movement", "all", "--seed", "1", "--size", "32x24", "--frames", "12",
                 "--out", str(tmp_path), "--no-progress"]) == 0
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == sorted(f"{m}_s1" for m in MOVEMENTS)
    assert len(list((tmp_path / "CH_s1" / "right").iterdir())) == 12


@pytest.mark.parametrize("args, what", [
    (["--movement", "XYZ"], "unknown movement"),
    (["--movement", "I", "--size", "640"], "--size"),
    (["--movement", "I", "--size", "axb"], "--size"),
    (["--movement", "I", "--frames", "3"], "frames"),
    (["--movement", "I", "--noise", "-2"], "noise"),
    (["--movement", "I", "--background", "sky"], "background"),
])
def test_cli_bad_input_is_one_line_nonzero(tmp_path, capsys, args, what):
    code = main(["synth", *args, "--seed", "0", "--out", str(tmp_path / "o"), "--no-progress"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code != 0 and len(err) == 1 and err[0].startswith("handmimic: error:") and what in err[0], err
