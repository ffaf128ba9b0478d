"""Session 17's equal-output speed-up: ``thumb_refind.trigger_caps`` without its crop precheck on the
frame after that view's precheck could not decide (``speed17`` switch ``precheck_skip``,
:func:`handmimic.vision.thumb_refind._full_again`). Rendered TM seed 12 (the thumb over the palm under
the folding middle: the trigger fires in some frames and not in others, as in test_speed_s9_trigger):
the skip acts, and the pipeline's records are those with the precheck on every call."""

from __future__ import annotations

import pytest

from handmimic.vision import speed17, thumb_refind


def test_full_again_states():
    """Skipped only on the very next frame after a whole-window search that followed an undecided
    precheck or fired; a precheck that decided, an unchecked quiet search or an older test: not."""
    f = thumb_refind._full_again
    assert not f(None, 10)
    assert f((9, True, False), 10) and f((9, True, True), 10)
    assert not f((9, False, False), 10)  # decided by the precheck, or an unchecked quiet search
    assert not f((8, True, True), 10) and not f((10, True, True), 10)


def test_switch_registered():
    assert speed17.SWITCHES["precheck_skip"] is thumb_refind._PRESKIP and thumb_refind._PRESKIP[0]


@pytest.fixture(scope="module")
def tm12(render_seq):
    return render_seq("TM", 12)


def _run(path, monkeypatch, skip: bool):
    from handmimic.eval.movements import run_sequence_dir

    calls = {"precheck": 0, "trigger": 0}
    orig_cf, orig_tc = thumb_refind._cannot_fire, thumb_refind.trigger_caps

    def cf(*a, **k):
        calls["precheck"] += 1
        return orig_cf(*a, **k)

    def tc(*a, **k):
        calls["trigger"] += 1
        return orig_tc(*a, **k)

    monkeypatch.setattr(thumb_refind, "_cannot_fire", cf)
    monkeypatch.setattr(thumb_refind, "trigger_caps", tc)
    monkeypatch.setattr(thumb_refind, "_PRESKIP", [skip])
    try:
        recs, _ = run_sequence_dir(path, {})
    finally:
        monkeypatch.setattr(thumb_refind, "_cannot_fire", orig_cf)
        monkeypatch.setattr(thumb_refind, "trigger_caps", orig_tc)
    return recs, calls


def test_skip_acts_and_records_equal(tm12, monkeypatch, same_records):
    new, cn = _run(tm12, monkeypatch, True)
    old, co = _run(tm12, monkeypatch, False)
    assert co["trigger"] > 20 and cn["trigger"] == co["trigger"]  # the same tests made
    assert co["precheck"] == co["trigger"]
    assert cn["precheck"] < co["precheck"]  # some prechecks skipped
    same_records(new, old)
