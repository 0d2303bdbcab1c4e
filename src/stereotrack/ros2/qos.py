"""The QoS a ROS 2 node expects, in Cyclone DDS's terms (extra ``ros2``).

rclpy's default (``qos_profile_default``, what ``create_publisher(T, name, 10)`` and
``create_subscription`` use): reliable, volatile, keep the last 10. Latched topics
(``/tf_static``, ``robot_description``: :data:`stereotrack.ros2.topics.LATCHED`) are transient
local with depth 1, as tf2's ``StaticTransformBroadcaster`` and ``robot_state_publisher``
publish them: a subscriber that comes later still gets the last message.
"""

from __future__ import annotations

from cyclonedds.core import Policy, Qos
from cyclonedds.util import duration

from stereotrack.ros2.topics import LATCHED

__all__ = ["DEFAULT_DEPTH", "default_qos", "latched_qos", "qos_for"]

DEFAULT_DEPTH = 10
_BLOCKING = duration(milliseconds=100)
"""rmw_cyclonedds's reliable max_blocking_time (a keep-last writer never blocks on it)."""


def default_qos(depth: int = DEFAULT_DEPTH) -> Qos:
    return Qos(Policy.Reliability.Reliable(_BLOCKING), Policy.Durability.Volatile,
               Policy.History.KeepLast(depth))


def latched_qos() -> Qos:
    return Qos(Policy.Reliability.Reliable(_BLOCKING), Policy.Durability.TransientLocal,
               Policy.History.KeepLast(1))


def qos_for(ros_topic: str) -> Qos:
    """The QoS of a topic by its ROS name (without namespace)."""
    return latched_qos() if ros_topic in LATCHED else default_qos()
