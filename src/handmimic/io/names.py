"""The names every file and stage agrees on (DESIGN.md, "Names")."""

from __future__ import annotations

__all__ = [
    "FINGERS",
    "FINGERTIPS",
    "FIXED_JOINTS",
    "HUMAN_JOINTS",
    "POINTS",
    "STATES",
    "VIEWS",
]

#: The four fingertips the paper tracks (thumb to ring), then the wrist point.
POINTS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "wrist")

#: The tracked fingertips, thumb first.
FINGERTIPS: tuple[str, ...] = POINTS[:4]

#: The long fingers whose joints follow the same pattern.
FINGERS: tuple[str, ...] = ("index", "middle", "ring")

#: Human joint angles, deg, in DESIGN.md order: the thumb's four, then for each of
#: index, middle, ring: ``F_mcp_aa``, ``F_mcp_fe``, ``F_pip_fe``, ``F_dip_fe``.
HUMAN_JOINTS: list[str] = ["thumb_tm_fe", "thumb_mcp_aa", "thumb_mcp_fe", "thumb_ip_fe"] + [
    f"{f}_{j}" for f in FINGERS for j in ("mcp_aa", "mcp_fe", "pip_fe", "dip_fe")
]

#: Joints the model holds at 0 deg (paper eq. 6); ``middle_mcp_aa`` is still listed in HUMAN_JOINTS.
FIXED_JOINTS: tuple[str, ...] = ("thumb_tm_aa", "middle_mcp_aa")

#: Tracker states in track.jsonl (DESIGN.md contract 3).
STATES: tuple[str, ...] = ("init", "tracking", "lost")

#: The per-point keys of a record: a pixel in each view and the 3-D point.
VIEWS: tuple[str, ...] = ("left", "right")
