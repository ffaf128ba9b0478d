"""PipelineConfig.calib_epi_px: a tip refused only for the epipolar check still counts for the calibration.

Held-out seed 32 (a big hand 417 mm from the cameras) had its right index 4.4-4.8 px off the left's
epipolar line on all open-hand frames but two: the pipeline never collected 8 complete calibration
frames and solved nothing for the whole sequence."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from handmimic.pipeline import PipelineConfig, calib_epi_points
from handmimic.vision.stereo import StereoPoint


def _sp(reason="", epi=1.0, xyz=(10.0, 20.0, 400.0), reliable=False):
    return StereoPoint((1.0, 2.0), None if xyz is None else np.asarray(xyz, float), reliable, epi, 0.0, 50.0,
                       reason)


def test_calib_epi_points_takes_only_epipolar_refusals_within_the_limit():
    xyz = {"thumb": np.zeros(3)}
    matches = {"thumb": _sp("epipolar", 5.0),             # reliable already (in xyz): not replaced
               "index": _sp("epipolar", 5.0),             # taken
               "middle": _sp("epipolar", 9.0),            # beyond the limit
               "ring": _sp("score", 1.0),                 # refused for another reason
               "wrist": _sp("epipolar", 5.0)}             # not a tip (the wrist has its own fallback)
    got = calib_epi_points(xyz, matches, 8.0)
    assert set(got) == {"index"}
    np.testing.assert_allclose(got["index"], [10.0, 20.0, 400.0])
    assert calib_epi_points({}, {"index": _sp("epipolar", 5.0, xyz=None)}, 8.0) == {}
    assert calib_epi_points({}, {"index": _sp("epipolar", 5.0, xyz=(0, 0, -5.0))}, 8.0) == {}


def test_calib_epi_px_validated():
    with pytest.raises(Exception):
        PipelineConfig.from_dict({"calib_epi_px": 0})
    assert PipelineConfig.from_dict({"calib_epi_px": 6}).calib_epi_px == 6.0
    assert PipelineConfig().calib_epi_px == 8.0
    assert PipelineConfig.from_dict({"calib_epi_px": None}).calib_epi_px is None


def _run(seq_dir, config, refuse_from: int = 1, epi: float = 5.0):
    """The default pipeline over ``seq_dir`` with the index's stereo point refused for the epipolar
    check (``epi`` px) from the ``refuse_from``-th match on: (records, pipeline)."""
    from handmimic.io.sequence import Sequence
    from handmimic.pipeline import Pipeline, run

    seq = Sequence.open(seq_dir)
    pipe = Pipeline(seq.rig, PipelineConfig.from_dict(config))
    match, calls = pipe.matcher.match, [0]

    def refused(*a, **kw):
        out = match(*a, **kw)
        calls[0] += 1
        if calls[0] > refuse_from and out.get("index") is not None and out["index"].xyz is not None:
            out["index"] = dataclasses.replace(out["index"], reliable=False, reason="epipolar", epipolar_px=epi)
        return out

    pipe.matcher.match = refused
    recs = []

    class K:
        def write(self, r):
            recs.append(r.record)

        def close(self):
            pass

    run(seq.frames(), pipe, [K()], progress=False)
    return recs, pipe


def test_calibration_survives_an_index_refused_for_the_line(render_seq):
    seq = render_seq("I", 0)
    # the index refused on every frame but the first: 1 complete calibration frame, never 8
    recs, pipe = _run(seq, {"calib_epi_px": None})
    assert pipe.solver is None and pipe.calib_epi_frames == 0
    assert all(r["human"] is None for r in recs)
    # a limit below the refusal's 5 px changes nothing
    recs, pipe = _run(seq, {"calib_epi_px": 4.5})
    assert pipe.solver is None
    # with the key the open-hand frames count, the hand is calibrated from them and the index solved
    recs, pipe = _run(seq, {"calib_epi_px": 6.0})
    assert pipe.solver is not None and pipe.calib_epi_frames == 7
    assert recs[-1]["human"] is not None and recs[-1]["points"]["index"]["xyz"] is not None
    # ... within a mm of the calibration of the same frames without the refusal
    _, ref = _run(seq, {"calib_epi_px": None}, refuse_from=10 ** 6)
    a, b = pipe.solver.calibration.params, ref.solver.calibration.params
    for f in ("index", "middle", "ring"):
        assert np.max(np.abs(np.subtract(a.fingers[f].lengths, b.fingers[f].lengths))) < 1.0
