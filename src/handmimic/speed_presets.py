"""Speed presets: named overlays of settings that trade accuracy for frames per second (issue 6).

``PipelineConfig.speed`` (YAML ``speed: fast``, CLI ``--speed fast`` on ``track``, ``bench movements``
and ``bench speed``) picks one. The preset's keys are laid UNDER the settings file's: a key the file
sets itself wins over the preset's (``speed: fast`` with ``tracker: {thumb_rim: true}`` keeps the rim
search). ``default`` is the empty overlay, the measured defaults of docs/RESULTS.md.

Measured in session 24 (speed helper), at load 4-8 on a 2-core machine shared by five processes.

Where a frame's time goes (``benchmarks/bench_steps.py`` on /tmp/pool TIMR s0, CH s1, TMR s2, OH s2,
TIM s3, TIR s5, 362 frames, inclusive thread CPU ms a frame; default settings): process 25.2, the
left / right trackers' ``update`` 8.8 / 8.4, in them ``extract_crop`` (the Kalman windows' and the
fold tiles' template correlations) 7.3, the fold searches (``_fold_search``) 4.7, the thumb's rim
search ``rim_tips`` 4.5 (in it its cap search ``thumb.cap_tips`` 3.6), ``thumb.follow`` 2.1, the palm
match 0.8; the pair rule ``thumb_refind_stereo`` 3.2 (its trigger's cap searches 2.2), stereo 1.4,
the thumb posteriors 1.1, the IK solve 0.4.

What turning each off saves and costs (``benchmarks/bench_lockstep.py none 1 SIX --b OFF.yaml``:
B/A thread CPU of the pipeline, the same frames in one process; verdicts ``bench movements
--workers 1 --sequences 5 --keep /tmp/pool --config OFF.yaml`` against main c5ad504's, 78 / 85):

| off (key) | CPU B/A | dark seeds 0-4 (85) | lost / won |
|---|---:|---:|---|
| tracker.thumb_refind_stereo false | 0.849 | 78 -> 78 | - (the ``fast`` preset, below) |
| tracker.thumb_rim false (rim + follow) | 0.855 | 78 -> 67 | -15 +4 (TM x4, TIM x4, CH x2, TI, TIMR, TIR, TMR, TR) |
| tracker.thumb_follow false | 0.929 | not run | |
| tracker.fold_search false | 0.723 | not run (``paper`` has none: below) | |
| tracker.work_radius_px 5 (6) | 0.951 | 42 -> 41 of 44 | -3 +2 (I s0, M s4, TM s0) |
| tracker.work_radius_px 4 | 0.942 | - | |
| tracker.thumb_rim_work_radius_px 5 (new, 0) | 0.882 | 63 -> 55 of 66 | -9 +1 (TIM x4, TM x3, T s3, TI s1) |
| tracker.thumb_rim_work_radius_px 4 | 0.853 | - | |
| tracker.fold_idle_every 4 + fold_idle_folding | 0.979 | - | |
| tracker.palm_match false | 1.007 | - | |
| stereo.refine false | 0.958 | - | |
| tracker.method paper (the paper's tracker) | 0.445 | 43 -> 5 of 45 | -38 (every I, M, R, T, TM, TR seed) |
| tracker.fold_tile_step_r 3 (2) with ``fast`` | 0.821 | not run | |
| tracker.thumb_rim_follow_skip true | 0.964 | not run | |

Smaller correlations do not pay: the windows are already shrunk to a 6 px tip radius before
matchTemplate (``work_radius_px``), and 4 px saves under 6 % of a frame (the resize, the peak
grouping and the refinement stay). The rim search at a smaller scale saves 12-15 % but moves its
best candidate: the half-ring is 0.15 radii thin, under a pixel at 5 px (on TM s0 / s3 the best
coarse candidate lies > 2 px from the full-scale one in 167 of 275 searches), and the thumb
movements lose.

``fast``: ``thumb_refind_stereo`` off. Lockstep (two passes, 724 frames, ``--b speed: fast``): 0.854 of
the default's CPU (27.0 -> 23.1 ms a frame at load 7), the 2-D points of these six sequences bit-equal
(the re-find moves a point about once a sequence where it acts: TI s18 frame 42). ``bench speed
--repeats 3`` alternating with main c5ad504 at load 7-8 (CPU median of the timed thread; the wall
times are 2-4 x the CPU there): 43.0 / 37.0, 57.1 / 46.0, 31.5 / 22.8, 29.6 / 22.6 ms. Verdicts
against main's: dark seeds 0-19 311 -> 308 (lost TI s18, TIM s18 -- the two its own measurement won
-- and TIMR s14), held-out 20-39 307 -> 306 (lost TM s26), TM / TIM 40-59 28 -> 28, off-default T TI
TM TIM 0-9 28 -> 27 (lost TI s6); median px / mm unchanged (0.450 / 1.54 on 0-19). It runs on the
dark background only (``thumb_refind_stereo.active``), so the wall pools and the real video are the
default's by construction. ``tracker.method: paper`` (``--method paper``) is the far end: 0.445 of
the CPU, 5 of 45 dark sequences pass (it has none of the fold searches).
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


SPEED_HELP = ("a speed / accuracy preset (handmimic/speed_presets.py): default, or fast (the "
              "stereo thumb re-find off: ~15 % less CPU a frame, 3 of 340 dark sequences fewer pass); "
              "a settings file's own keys win")


def with_speed(cfg: dict | None, name: str | None) -> dict | None:
    """The CLI's ``--speed NAME`` on a loaded settings mapping: ``cfg`` with ``speed: NAME`` (the
    option wins over the file's own ``speed:``); ``name`` None: ``cfg`` unchanged."""
    if name is None:
        return cfg
    return {**(cfg or {}), "speed": name}
