"""The robot side: hand descriptions, human-to-robot mapping, wire protocol, client, safety.

Public surface (the modules behind it are named by role):

* :class:`RobotDescription` (``description``): a robot hand from YAML + MJCF;
* :class:`RobotMapper`, :class:`MappingConfig` (``mapping``): human joints or
  fingertips -> robot joints (paper §4.1); :class:`RateLimiter` (``safety``);
* :class:`RobotLink` (``client``): the non-blocking TCP client;
* ``protocol``: the wire protocol, version 1 (docs/protocol.md).
"""

from handmimic.robot.client import RobotLink
from handmimic.robot.description import JointSpec, RobotDescription
from handmimic.robot.mapping import MappingConfig, RobotMapper
from handmimic.robot.safety import RateLimiter, SafetyConfig

__all__ = ["JointSpec", "MappingConfig", "RateLimiter", "RobotDescription", "RobotLink", "RobotMapper", "SafetyConfig"]
