"""Stage settings from mappings: unknown keys and bad values are one clear error naming the stage."""

import pytest

from handmimic.errors import HandmimicError
from handmimic.hand.ik import IKConfig
from handmimic.hand.mono import MonoConfig
from handmimic.pipeline import PipelineConfig
from handmimic.vision.stereo import StereoConfig
from handmimic.vision.tracker import TrackerConfig


@pytest.mark.parametrize("cls, what", [(IKConfig, "ik"), (MonoConfig, "mono"), (StereoConfig, "stereo"),
                                       (TrackerConfig, "tracker")])
def test_unknown_key_names_the_stage_and_the_known_keys(cls, what):
    with pytest.raises(HandmimicError, match=rf"{what} config: unknown key\(s\) \['nope'\]; known keys"):
        cls.from_dict({"nope": 1})
    assert isinstance(cls.from_dict(None), cls)


def test_bad_values_are_refused_at_load_time():
    with pytest.raises(HandmimicError, match="max_iterations"):
        IKConfig.from_dict({"max_iterations": 0})
    with pytest.raises(HandmimicError, match="tracker"):
        PipelineConfig.from_dict({"tracker": {"method": "nope"}})
    with pytest.raises(HandmimicError, match="unknown pipeline settings"):
        PipelineConfig.from_dict({"trackr": {}})
    assert PipelineConfig.from_dict({"palm_tracking": False, "ik": {"max_iterations": 5}}).ik.max_iterations == 5


def test_every_yaml_file_kind_gives_one_clear_error(tmp_path):
    from handmimic.hand.model import load_hand
    from handmimic.robot.description import RobotDescription
    from handmimic.robot.mapping import MappingConfig

    bad = tmp_path / "bad.yaml"
    bad.write_text("a: [1, 2\n")
    for load, what in ((load_hand, "hand file"), (RobotDescription.load, "robot description"),
                       (MappingConfig.from_yaml, "mapping config"), (TrackerConfig.from_yaml, "tracker config")):
        with pytest.raises(HandmimicError, match=f"{what} .* is not valid YAML"):
            load(bad)
        with pytest.raises(HandmimicError, match=f"{what} .* does not exist"):
            load(tmp_path / "missing.yaml")
