"""``PipelineConfig.parallel_views`` (speed, issue 6): the right view tracked in a second thread
gives the records of the one-thread pipeline (to run-to-run float noise), and its thread ends."""

from __future__ import annotations

import math
import threading

import pytest

from handmimic.errors import HandmimicError


@pytest.fixture(scope="module")
def seq_tm(tmp_path_factory):
    from handmimic.synth.sequence import generate_sequence

    # the thumb and the middle fold: the fold search, the rim search and thumb.follow all run
    return generate_sequence("TM", 1, tmp_path_factory.mktemp("seq") / "TM_s1", frames=30, progress=False)


def _diff(a, b, path, worst, bad):
    """Walk two records: the largest float difference into ``worst[0]``, anything else into ``bad``."""
    if isinstance(a, float) and isinstance(b, float):
        if math.isnan(a) != math.isnan(b):
            bad.append(path)
        elif not math.isnan(a):
            worst[0] = max(worst[0], abs(a - b))
    elif type(a) is not type(b):
        bad.append(path)
    elif isinstance(a, dict):
        if set(a) != set(b):
            bad.append(path)
        for k in a:
            _diff(a[k], b.get(k), f"{path}.{k}", worst, bad)
    elif isinstance(a, list):
        if len(a) != len(b):
            bad.append(path)
        for i, (x, y) in enumerate(zip(a, b)):
            _diff(x, y, f"{path}[{i}]", worst, bad)
    elif a != b:
        bad.append(path)


def test_parallel_views_gives_the_serial_records(seq_tm):
    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline, PipelineConfig

    seq = Sequence.open(seq_tm)
    frames = list(seq.frames())
    runs = []
    for par in (False, True):
        pipe = Pipeline(seq.rig, PipelineConfig(parallel_views=par))
        runs.append([pipe.process(f) for f in frames])
        pipe.close()
    serial, parallel = runs
    assert sum(r.record["state"] == "tracking" for r in serial) >= 0.8 * len(frames)
    worst, bad = [0.0], []
    for a, b in zip(serial, parallel):
        _diff(a.record, b.record, f"frame {a.record['frame']}", worst, bad)
    assert not bad, bad[:5]
    # (one-thread runs differ by up to ~1e-5 px / mm / deg from run to run themselves)
    assert worst[0] < 1e-3
    # both stages are timed
    assert all(r.stage_ms["track_left"] >= 0 and r.stage_ms["track_right"] >= 0 for r in parallel)


def test_parallel_views_thread_ends_at_close_and_restarts(seq_tm):
    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline, PipelineConfig

    seq = Sequence.open(seq_tm)
    frames = list(seq.frames())[:3]
    pipe = Pipeline(seq.rig, PipelineConfig(parallel_views=True))
    pipe.process(frames[0])
    named = [t for t in threading.enumerate() if t.name.startswith("handmimic-right")]
    assert named and all(t.is_alive() for t in named)
    pipe.close()
    assert not any(t.is_alive() for t in named)
    pipe.process(frames[1])  # usable after close: a new thread
    assert pipe._views_pool is not None
    pipe.close()
    pipe.close()  # twice is fine


def test_parallel_views_is_read_from_a_settings_mapping():
    from handmimic.pipeline import PipelineConfig

    assert PipelineConfig.from_dict({"parallel_views": True}).parallel_views is True
    assert PipelineConfig.from_dict({}).parallel_views is False
    with pytest.raises(HandmimicError):
        PipelineConfig.from_dict({"parallel_view": True})
