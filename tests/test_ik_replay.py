"""handmimic.eval.ik_replay (session 11, foldik): the IK re-run alone on a full run's recorded solve
inputs gives the full run's records with the recording's own IK config, and follows a changed one."""

import pytest

from handmimic.eval import ik_replay


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    from handmimic.synth.sequence import generate_sequence

    seq = generate_sequence("IM", 2, tmp_path_factory.mktemp("seq") / "IM_s2", frames=60, progress=False)
    return seq, ik_replay.record_sequence(seq)


def test_replay_with_the_recorded_config_equals_the_full_run(recorded, tmp_path):
    seq, rec = recorded
    recs = [f["record"] for f in rec["frames"]]
    assert sum(1 for f in rec["frames"] for k, _ in f["events"] if k == "solve") > 20
    assert [k for f in rec["frames"] for k, _ in f["events"]].count("calib") >= 1
    ik_replay.save(rec, tmp_path / "r.pkl")
    back = ik_replay.load(tmp_path / "r.pkl")
    assert ik_replay.replay(back) == recs
    assert ik_replay.verdict(ik_replay.replay(back), seq) == ik_replay.verdict(recs, seq)


def test_replay_follows_a_changed_ik_key(recorded):
    _, rec = recorded
    recs = [f["record"] for f in rec["frames"]]
    folded = [i for i, f in enumerate(rec["frames"]) for k, e in f["events"]
              if k == "solve" and e["depth_doubt"]]
    assert folded  # the movement folds: the fold prior acts
    other = ik_replay.replay(rec, {"fold_prior": 0.6, "fold_stereo_mm_per_rad": 30.0, "fold_prior_mm_per_rad": 30.0})
    assert any(other[i]["human"] != recs[i]["human"] for i in folded)
    # frames before the first fold are the same solves
    assert all(other[i]["human"] == recs[i]["human"] for i in range(min(folded)))


def test_replay_refuses_keys_the_pipeline_reads():
    with pytest.raises(ValueError, match="fold_epi_pair_px"):
        ik_replay.replay({"config": __import__("handmimic.pipeline", fromlist=["x"]).PipelineConfig(),
                          "seq_dir": ".", "frames": []}, {"fold_epi_pair_px": 4.0})


def test_the_command_line_records_and_replays(recorded, tmp_path, capsys):
    seq, _ = recorded
    pool = seq.parent
    assert ik_replay.main(["record", str(tmp_path / "r"), "IM:2-3", "--pool", str(pool)]) == 0  # IM_s3 absent
    assert sorted(p.name for p in (tmp_path / "r").iterdir()) == ["IM_s2.pkl", "full.jsonl"]
    capsys.readouterr()
    assert ik_replay.main(["replay", str(tmp_path / "r"), "{}", "--out", str(tmp_path / "o.jsonl")]) == 0
    assert "tuning: 1 sequences +0 -0" in capsys.readouterr().out


def test_replay_runs_the_thumb_steps_after_thumb_hidden(tmp_path, monkeypatch):
    """Session 14: the replay ran thumb_hidden only, so thumb_depth's held thumb (on by default since
    session 13) was lost (TIM s8 s14 differed from their full runs). A marker written by a patched
    thumb_depth.apply in the full run must come back in the replay."""
    from handmimic.hand import thumb_depth
    from handmimic.synth.sequence import generate_sequence

    calls = []

    def mark(pipe, human, points, q_prev, replaced):
        calls.append(1)
        if points.get("thumb") is not None:
            points["thumb"]["marker"] = len(calls)

    monkeypatch.setattr(thumb_depth, "apply", mark)
    seq = generate_sequence("TI", 3, tmp_path / "TI_s3", frames=30, progress=False)
    rec = ik_replay.record_sequence(seq)
    recs = [f["record"] for f in rec["frames"]]
    assert any("marker" in (r["points"].get("thumb") or {}) for r in recs)
    calls.clear()
    assert ik_replay.replay(rec) == recs


def test_replay_gives_the_relax_gate_the_trackers_own_rays(recorded):
    # IKConfig.fold_relax_miss_mm reads solver.fold_track_rays, which the pipeline sets before each solve
    # (pipeline.track_rays); the replay sets them from the recorded points: a full run with the gate on
    # is replayed to its own records, and the gate's fits act (the records differ from the gate's off)
    from handmimic.pipeline import PipelineConfig
    from handmimic.hand import fold_relax

    seq, rec = recorded
    cfg = PipelineConfig.from_dict({"ik": {"fold_relax_w": 0.2, "fold_relax_miss_mm": 0.5}})
    on = ik_replay.record_sequence(seq, cfg)
    recs = [f["record"] for f in on["frames"]]
    calls = []
    orig = fold_relax.miss

    def miss(solver, f, rays):
        calls.append(solver.__dict__.get("fold_track_rays") is not None)
        return orig(solver, f, rays)

    fold_relax.miss = miss
    try:
        back = ik_replay.replay(on)
    finally:
        fold_relax.miss = orig
    assert calls and all(calls)
    assert back == recs
    assert recs != [f["record"] for f in rec["frames"]]
