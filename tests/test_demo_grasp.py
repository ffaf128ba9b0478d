"""The demo's grasp of paper fig. 7 in the simulator, on the synthetic joint stream.

The demo's tour (:func:`handmimic.demo.grasp_tour`: OH, I, TI, IMR, TIMR, CH,
the closed hand then held) is mapped to robot commands from its rendered truth
(and from a seeded, tracking-like perturbation of it) and played through the
simulator server's safety controller at 30 fps, without real time. The
single-finger and partial closures must not tip the glass of water over, and
the held closed hand, lifted 10 cm by the mount, must bring the glass up.
"""

import numpy as np
import pytest

from handmimic.demo import TOUR, grasp_tour
from handmimic.robot.description import RobotDescription
from handmimic.robot.mapping import RobotMapper


@pytest.fixture(scope="module")
def tour():
    traj, plan = grasp_tour(TOUR, seed=7)
    mapper = RobotMapper(RobotDescription.load("disthand"))
    return [mapper.map(j) for j in traj.joints], plan


def _perturbed(cmds, seed):
    """Tracking-like errors: per-joint offsets that wander (+-6 deg) and 2 deg frame noise."""
    rng = np.random.default_rng(seed)
    names = list(cmds[0])
    walk = np.cumsum(rng.normal(0, 0.6, (len(cmds), len(names))), axis=0)
    walk = np.clip(walk, -6, 6) + rng.normal(0, 2.0, walk.shape)
    return [{n: c[n] + float(w) for n, w in zip(names, row)} for c, row in zip(cmds, walk)]


@pytest.mark.parametrize("noise", [None, 3], ids=["truth", "perturbed"])
def test_the_tour_does_not_tip_the_glass_and_the_closed_hand_lifts_it(tour, noise, play_glass):
    cmds, plan = tour
    assert plan is not None and plan.lift_frame < len(cmds) - 30
    if noise is not None:
        cmds = _perturbed(cmds, noise)
    s, srv = play_glass(cmds, plan)
    assert s["glass_max_tilt_deg"] < 30, s  # never tipped over by the single-finger / partial closures
    assert s["glass_held"], s
    assert s["glass_lift_mm"] > 85, s  # came up with the 100 mm lift
    assert s["glass_tilt_held_deg"] < 30, s
    assert s["glass_above_table_mm"] > 80, s  # up in the air, not dragged along the table
    touching = srv.sim.bodies_touching("glass")
    assert "hand_base" in touching and len(touching) >= 3, touching  # wrapped against the palm
    assert "lifted" in s["grasp"] and "held" in s["grasp"]


def test_an_open_hand_is_reported_as_not_holding_the_glass(tour, play_glass):
    cmds, plan = tour
    opened = [RobotDescription.load("disthand").pose("open")] * len(cmds)
    s, _ = play_glass(opened, plan)
    assert s["glass_held"] is False and abs(s["glass_lift_mm"]) < 5, s
    assert "not held" in s["grasp"]


def test_grasp_tour_holds_the_closed_hand_instead_of_reopening():
    traj, plan = grasp_tour(("I", "CH"), seed=3)
    assert plan.frames == len(traj) and plan.closed_frame < plan.lift_frame < len(traj)
    held = traj.joints[plan.closed_frame:]
    assert all(j == held[0] for j in held)  # the closed posture, to the end
    assert sum(held[0].values()) > 0.8 * max(sum(j.values()) for j in traj.joints)
    _, none = grasp_tour(("CH", "I"), seed=3)
    assert none is None  # no lift when the tour does not end in the closed hand
