"""The grasp of paper fig. 7 in the simulator: a closed-hand command over the wire grasps the glass,
which stays held when the hand is lifted and when gravity is turned sideways."""

import json
import socket

import numpy as np
import pytest

from handmimic.sim.scene import GLASS_HALF_HEIGHT
from handmimic.sim.server import SimServer


def _command(port, joints):
    s = socket.create_connection(("127.0.0.1", port), timeout=5)
    f = s.makefile("rwb")
    f.write(b'{"type":"hello","version":1}\n')
    f.write((json.dumps({"type": "command", "seq": 1, "joints": joints}) + "\n").encode())
    f.flush()
    replies = [json.loads(f.readline()) for _ in range(2)]
    s.close()
    assert [r["type"] for r in replies] == ["welcome", "state"]
    return replies[1]


@pytest.fixture()
def sim():
    # realtime=False: the test steps the physics itself, so the result is deterministic
    srv = SimServer(port=0, realtime=False, watchdog_s=None, max_speed_deg_s=360.0)
    srv.start()
    srv.step(0.3)  # let the glass settle on the table
    yield srv
    srv.stop()


def test_closed_hand_grasps_lifts_and_holds_the_glass_against_sideways_gravity(sim):
    st = _command(sim.port, sim.desc.pose("closed"))
    assert st["target"]["index_mcp"] == sim.desc.pose("closed")["index_mcp"]
    sim.step(1.5)
    touching = sim.sim.bodies_touching("glass")
    # fingers and palm/thumb around the glass
    assert {"index_distal", "middle_distal", "ring_distal", "hand_base"} <= touching, touching
    assert any(b.startswith("thumb") for b in touching), touching
    z0 = sim.sim.glass_pos()[2]
    rel0 = sim.sim.glass_in_hand()

    sim.move_base([0.0, 0.0, 0.10], seconds=1.0)  # lift by 10 cm
    sim.step(0.5)
    assert sim.sim.glass_pos()[2] - z0 > 0.095  # it came up with the hand
    assert np.linalg.norm(sim.sim.glass_in_hand() - rel0) < 0.005  # and did not slip (< 5 mm)

    for g in ([9.81, 0, 0], [-9.81, 0, 0], [0, 9.81, 0], [0, -9.81, 0]):
        sim.set_gravity(g)
        sim.step(1.0)
        assert np.linalg.norm(sim.sim.glass_in_hand() - rel0) < 0.010, g  # held within 1 cm
    assert sim.sim.glass_pos()[2] > GLASS_HALF_HEIGHT + 0.08  # still up in the air


def test_open_hand_lifts_nothing(sim):
    _command(sim.port, sim.desc.pose("open"))
    sim.step(0.5)
    sim.move_base([0.0, 0.0, 0.10], seconds=1.0)
    sim.step(0.3)
    assert sim.sim.glass_pos()[2] == pytest.approx(GLASS_HALF_HEIGHT, abs=0.005)  # still on the table
