"""PipelineConfig.from_dict of a settings file that leaves a key out gives that key's default (session 13:
from_dict turned calib_epi_px, default 8.0, off for every settings file that did not name it)."""

from dataclasses import fields

from handmimic.pipeline import PipelineConfig


def test_from_dict_defaults_equal_the_dataclass_defaults():
    a, b = PipelineConfig(), PipelineConfig.from_dict({"tracker": {"fold_distal_r": 0.0}})
    for f in fields(PipelineConfig):
        if f.name in ("tracker", "stereo", "ik"):
            continue
        assert getattr(a, f.name) == getattr(b, f.name), f.name
    assert PipelineConfig.from_dict({}).calib_epi_px == 8.0
    assert PipelineConfig.from_dict({"calib_epi_px": None}).calib_epi_px is None
    assert PipelineConfig.from_dict({"calib_epi_px": 5}).calib_epi_px == 5.0
