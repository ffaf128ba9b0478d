"""Speed presets: named overlays of settings that trade accuracy for frames per second (issue 6).

``PipelineConfig.speed`` (YAML ``speed: fast``, CLI ``--speed fast`` on ``track``, ``bench movements``
and ``bench speed``) picks one. The preset's keys are laid UNDER the settings file's: a key the file
sets itself wins over the preset's (``speed: fast`` with ``tracker: {thumb_rim: true}`` keeps the rim
search). ``default`` is the empty overlay, the measured defaults of docs/RESULTS.md.

The presets and what they cost were measured in session 24 (speed helper; see that session's
report in docs/RESULTS.md): thread CPU per named step with ``benchmarks/bench_steps.py`` on
TIMR s0, CH s1, TMR s2, OH s2, TIM s3, TIR s5 (the default pipeline 25.2 ms a frame: the two trackers'
``update`` 8.8 + 8.4, in them the Kalman windows' and fold tiles' correlations ``extract_crop`` 7.3,
the fold searches 4.7, the thumb's rim search ``rim_tips`` 4.5 and its cap search ``cap_tips`` 3.6;
the pair rule ``thumb_refind_stereo`` 3.2, stereo 1.4, IK and the hand model ~3), then the
verdict cost of turning each off on the dark pool (``bench movements --sequences 5``).
"""

from __future__ import annotations

import copy

# name -> overlay {section: {key: value}} (sections: "tracker", "stereo", "ik"; a top-level
# PipelineConfig key sits at the top level). Filled from the session-24 measurements.
PRESETS: dict[str, dict] = {
    "default": {},
    # the pair rule that re-finds the thumb in both views (vision/thumb_refind_stereo.py) off: its
    # trigger runs a cap search over the thumb's whole re-find window in both views every frame
    "fast": {"tracker": {"thumb_refind_stereo": False}},
}

SPEEDS = tuple(PRESETS)
_SECTIONS = ("tracker", "stereo", "ik")


def overlay(name: str) -> dict:
    """The preset's settings (a deep copy), ``{}`` for ``default``; an unknown name raises ValueError."""
    if name not in PRESETS:
        raise ValueError(f"speed must be one of {', '.join(SPEEDS)}, not {name!r}")
    return copy.deepcopy(PRESETS[name])


def apply(d: dict, name: str) -> dict:
    """``d`` (a settings mapping: tracker:, stereo:, ik:, top-level pipeline keys) with the preset
    ``name`` laid under it: each key of the preset that ``d`` does not set itself is added. ``d`` is
    not changed."""
    out = dict(d)
    for k, v in overlay(name).items():
        if k in _SECTIONS:
            mine = out.get(k) or {}
            if not isinstance(mine, dict):
                out[k] = mine  # left for the section's own from_dict to refuse
                continue
            out[k] = {**v, **mine}
        elif k not in out:
            out[k] = v
    return out


SPEED_HELP = ("a speed / accuracy preset (handmimic/speed_presets.py): default, or fast (fewer "
              "correlations a frame, a few sequences fewer pass); a settings file's own keys win")


def with_speed(cfg: dict | None, name: str | None) -> dict | None:
    """The CLI's ``--speed NAME`` on a loaded settings mapping: ``cfg`` with ``speed: NAME`` (the
    option wins over the file's own ``speed:``); ``name`` None: ``cfg`` unchanged."""
    if name is None:
        return cfg
    return {**(cfg or {}), "speed": name}
