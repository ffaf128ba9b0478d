"""handmimic: make a robot hand imitate a human hand seen by one or two cameras.

A faithful, measured and faster implementation of Infantino, Chella, Dzindo and
Macaluso, "Human Hand Posture Reconstruction for a Visual Control of an
Anthropomorphic Robotic Hand". See DESIGN.md (docs/) for the data flow and the
contracts.
"""

import os as _os

# MuJoCo renders offscreen through EGL on a machine with no display; this must be
# decided before mujoco is first imported anywhere in the package.
if not _os.environ.get("DISPLAY"):
    _os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"

from handmimic.errors import HandmimicError  # noqa: E402

__all__ = ["HandmimicError", "__version__"]
