"""Files and frame sources: rig YAML, sequence folders, videos, cameras, track.jsonl.

- :mod:`~handmimic.io.names`: POINTS, HUMAN_JOINTS, STATES (DESIGN.md "Names").
- :mod:`~handmimic.io.sequence`: StereoFrame, Sequence, SequenceWriter (contract 2).
- :mod:`~handmimic.io.sources`: open_source, StereoSource, SequenceSource.
- :mod:`~handmimic.io.trackfile`: TrackWriter, read_track, make_record (contract 3).
- The rig file (contract 1) is :class:`handmimic.geometry.Rig` (``Rig.load`` / ``save``).
"""

from handmimic.io.names import FINGERS, FINGERTIPS, FIXED_JOINTS, HUMAN_JOINTS, POINTS, STATES
from handmimic.io.sequence import Sequence, SequenceWriter, StereoFrame
from handmimic.io.sources import (
    CameraSource,
    FrameSource,
    ImageFolderSource,
    SequenceSource,
    StereoSource,
    VideoSource,
    open_source,
)
from handmimic.io.trackfile import TrackWriter, make_record, read_track

__all__ = [
    "CameraSource",
    "FINGERS",
    "FINGERTIPS",
    "FIXED_JOINTS",
    "FrameSource",
    "HUMAN_JOINTS",
    "ImageFolderSource",
    "POINTS",
    "STATES",
    "Sequence",
    "SequenceSource",
    "SequenceWriter",
    "StereoFrame",
    "StereoSource",
    "TrackWriter",
    "VideoSource",
    "make_record",
    "open_source",
    "read_track",
]
