"""Speed presets (session 24, handmimic/speed_presets.py): ``speed: NAME`` in a settings file,
``--speed NAME`` on the CLI; the preset's keys lie under the file's own."""

from __future__ import annotations

import dataclasses

import pytest
from click.testing import CliRunner

from handmimic.errors import HandmimicError
from handmimic.pipeline import PipelineConfig
from handmimic.speed_presets import PRESETS, SPEEDS, apply, overlay, with_speed

# what the "fast" preset is documented to change (speed_presets.py's docstring), nothing else
FAST = {"tracker": {"thumb_refind_stereo": False}}


def _sections(pc: PipelineConfig) -> dict:
    top = {f.name: getattr(pc, f.name) for f in dataclasses.fields(pc) if f.name not in ("tracker", "stereo", "ik")}
    return {"top": top, "tracker": pc.tracker.to_dict(), "stereo": dataclasses.asdict(pc.stereo),
            "ik": dataclasses.asdict(pc.ik)}


def _diff(a: dict, b: dict) -> dict:
    out = {}
    for sec in a:
        d = {k: b[sec][k] for k in a[sec] if a[sec][k] != b[sec][k]}
        if d:
            out[sec] = d
    return out


def test_default_preset_is_the_defaults():
    assert SPEEDS[0] == "default" and overlay("default") == {}
    assert _diff(_sections(PipelineConfig.from_dict({})), _sections(PipelineConfig.from_dict({"speed": "default"}))) == {}


def test_fast_changes_exactly_the_documented_keys():
    assert "fast" in SPEEDS and PRESETS["fast"] == FAST
    d = _diff(_sections(PipelineConfig.from_dict({})), _sections(PipelineConfig.from_dict({"speed": "fast"})))
    assert d == {"top": {"speed": "fast"}, **FAST}


def test_a_files_own_key_wins_over_the_preset():
    pc = PipelineConfig.from_dict({"speed": "fast", "tracker": {"thumb_refind_stereo": True, "min_score": 0.3}})
    assert pc.tracker.thumb_refind_stereo is True and pc.tracker.min_score == 0.3
    assert PipelineConfig.from_dict({"speed": "fast", "tracker": {"min_score": 0.3}}).tracker.thumb_refind_stereo is False
    # apply() leaves its argument alone
    d = {"tracker": {"min_score": 0.3}}
    out = apply(d, "fast")
    assert d == {"tracker": {"min_score": 0.3}} and out["tracker"]["min_score"] == 0.3
    assert out["tracker"]["thumb_refind_stereo"] is False


def test_unknown_preset_is_refused():
    with pytest.raises(HandmimicError, match="speed must be one of"):
        PipelineConfig.from_dict({"speed": "ludicrous"})
    with pytest.raises(ValueError):
        overlay("ludicrous")
    with pytest.raises(ValueError):
        PipelineConfig(speed="ludicrous")


def test_with_speed_the_option_wins_over_the_file():
    assert with_speed(None, None) is None
    assert with_speed({"speed": "fast"}, None) == {"speed": "fast"}
    assert with_speed({"speed": "fast", "ik": {}}, "default") == {"speed": "default", "ik": {}}
    assert with_speed(None, "fast") == {"speed": "fast"}


@pytest.mark.parametrize("args", [["track", "--help"], ["bench", "movements", "--help"], ["bench", "speed", "--help"]])
def test_cli_offers_the_presets(args):
    from handmimic.cli import cli as main

    r = CliRunner().invoke(main, args)
    assert r.exit_code == 0 and "--speed" in r.output and "fast" in r.output


def test_cli_refuses_an_unknown_preset():
    from handmimic.cli import cli as main

    r = CliRunner().invoke(main, ["bench", "speed", "--speed", "ludicrous"])
    assert r.exit_code == 2 and "ludicrous" in r.output


def test_a_rendered_sequence_tracks_with_fast(render_seq):
    # the thumb folding across the palm (the rim search's and the re-find's movement), both presets
    from handmimic.eval.movements import evaluate_sequence

    seq = render_seq("TM", 12)
    base = evaluate_sequence(seq, {})
    fast = evaluate_sequence(seq, {"speed": "fast"})
    import numpy as np

    assert fast["fraction_tracked"] >= 0.95
    px, px0 = float(np.median(fast["px"])), float(np.median(base["px"]))
    assert px < 2.0 and px < 2.0 * px0 + 0.5
    assert float(np.median(fast["mm"])) < 10.0
