"""The cell on ROS 2 (``--ros2``): its robots' joint states, the tf tree, the target, the
pointing error and diagnostics published, and a target subscribed, over Cyclone DDS from
Python (extra ``ros2``; no ROS installation needed). Topics, types and QoS are what rclpy
nodes use (:mod:`stereotrack.ros2.topics`, :mod:`stereotrack.ros2.messages`,
:mod:`stereotrack.ros2.qos`). Importing this package does not import Cyclone DDS: only the
bridge's process and the message module do."""

from stereotrack.ros2.bridge import Ros2Bridge
from stereotrack.ros2.bridge_spec import BridgeReport, Ros2Options
from stereotrack.ros2.cyclone_config import loopback_config
from stereotrack.ros2.target_filter import TargetFilter
from stereotrack.ros2.target_source import Ros2Target

__all__ = ["BridgeReport", "Ros2Bridge", "Ros2Options", "Ros2Target", "TargetFilter",
           "loopback_config"]
