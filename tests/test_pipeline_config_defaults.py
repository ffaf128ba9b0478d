"""PipelineConfig.from_dict of an empty or partial dict keeps every top-level default (session 13: a YAML
given to ``handmimic track --config`` or an evaluation's config turned ``calib_epi_px`` off, and held-out
seed 32's hands were never calibrated)."""

from __future__ import annotations

import dataclasses

from handmimic.pipeline import PipelineConfig


def test_from_dict_keeps_the_defaults():
    a = PipelineConfig()
    for d in ({}, {"tracker": {"fold_end_r": 2.0}}, {"ik": {}}):
        b = PipelineConfig.from_dict(d)
        for f in dataclasses.fields(a):
            if f.name in ("tracker", "stereo", "ik"):
                continue
            assert getattr(b, f.name) == getattr(a, f.name), (d, f.name)
    assert PipelineConfig.from_dict({"calib_epi_px": None}).calib_epi_px is None
    assert PipelineConfig.from_dict({"calib_epi_px": 6}).calib_epi_px == 6.0
