"""The human hand: kinematic model (paper §4), its calibration to a user, inverse kinematics, monocular mode."""
