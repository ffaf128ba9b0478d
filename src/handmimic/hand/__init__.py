"""The human hand: kinematic model (paper §4), its calibration to a user, inverse kinematics, monocular mode."""

from handmimic.hand.model import (  # noqa: F401
    ALL_JOINTS, FINGERS, HUMAN_JOINTS, LIMITS, POINTS, TRACKED_FINGERS,
    HandModel, HandParams, HandPose, clamp_joints, constrain, couple_dip,
    limit_violations, load_hand, save_hand, zero_joints,
)
