"""Camera and rig model: a thin layer over OpenCV (projection, epipolar geometry, triangulation).

- :class:`Rig`: one or two calibrated cameras; the rig file (DESIGN.md contract 1).
- :func:`calibrate_stereo`: chessboard stereo calibration -> :class:`StereoCalibration`.
"""

from handmimic.geometry.rig import Rig

__all__ = ["Rig", "StereoCalibration", "calibrate_stereo"]


def __getattr__(name):
    # calibration is imported lazily: it pulls in tqdm, which most callers never need.
    if name in ("StereoCalibration", "calibrate_stereo"):
        from handmimic.geometry import calibration

        return getattr(calibration, name)
    raise AttributeError(name)
