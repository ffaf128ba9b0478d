"""Ground-truth stereo renderer of a human hand and the paper's 17 standard movements (§5).

* :class:`StereoRenderer` (``render.py``): the hand model of ``hand/model.py``
  drawn with MuJoCo (capsules and ellipsoids, forearm, little finger) and
  seen by a :class:`~handmimic.geometry.rig.Rig`; :class:`Look` holds the
  photometric variation (``scene.py``).
* :func:`make_trajectory` / :func:`make_tour` (``movements.py``): seeded joint
  and pose trajectories of ``MOVEMENTS`` (plus ``CAL`` and ``TOUR``).
* :func:`generate_sequence` (``sequence.py``): a sequence folder with
  truth.jsonl (DESIGN.md contracts 2 and 3); ``handmimic synth`` wraps it.

Import the submodules directly where start-up time matters; this package
imports them lazily.
"""

from __future__ import annotations

__all__ = [
    "StereoRenderer", "Look", "MOVEMENTS", "EXTRA_MOVEMENTS", "Trajectory",
    "make_trajectory", "make_tour", "generate_sequence", "make_rig",
]

_WHERE = {
    "StereoRenderer": "render", "Look": "scene", "MOVEMENTS": "movements", "EXTRA_MOVEMENTS": "movements",
    "Trajectory": "movements", "make_trajectory": "movements", "make_tour": "movements",
    "generate_sequence": "sequence", "make_rig": "sequence",
}


def __getattr__(name):
    if name in _WHERE:
        import importlib

        return getattr(importlib.import_module(f"handmimic.synth.{_WHERE[name]}"), name)
    raise AttributeError(f"module 'handmimic.synth' has no attribute {name!r}")
