"""MuJoCo simulator server and scenes for the robot hand.

* :class:`SimServer` (``server``): the hand behind the wire protocol, in real time;
* :class:`HandSim` (``engine``): the physics and offscreen rendering of the scene;
* ``scene``: the hand on a movable mount, a table and a glass (paper fig. 7).
"""

from handmimic.sim.engine import HandSim
from handmimic.sim.server import SimServer

__all__ = ["HandSim", "SimServer"]
