"""The ROS 2 messages stereotrack speaks, as Cyclone DDS IDL types (extra ``ros2``).

Each class is the DDS type an rmw implementation makes of the ROS 2 message: the type name
``<pkg>::msg::dds_::<Type>_`` (``sensor_msgs::msg::dds_::JointState_``), a keyless struct with
the fields in the ``.msg`` file's order, nested messages as nested structs; on the wire
little-endian XCDR1, the bytes rclpy's ``serialize_message`` and rosbags' ``serialize_cdr``
make (tests/test_ros2_messages.py checks them byte for byte). Units are the ROS ones (REP 103):
metres, radians, rad/s, seconds; a time is ``builtin_interfaces/Time`` (sec, nanosec) of the
wall clock.

Messages: sensor_msgs/JointState, geometry_msgs/PointStamped, TransformStamped, TwistStamped,
tf2_msgs/TFMessage, std_msgs/String, Float64, Bool, diagnostic_msgs/DiagnosticArray (with
DiagnosticStatus and KeyValue), and what they nest.

The types the bridge writes every cycle (JointState, PointStamped, Float64, TFMessage) encode
through :mod:`stereotrack.ros2.cdr` (the same bytes, several times faster); any other encoding
asked (a big-endian one, XCDR2) goes through Cyclone's own serializer.
"""

# no `from __future__ import annotations`: Cyclone resolves the field types at run time
from dataclasses import dataclass, field

from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import float64, int32, sequence, uint8, uint32

from stereotrack.ros2 import cdr

__all__ = ["ROS_TYPES", "Bool", "DiagnosticArray", "DiagnosticStatus", "Float64", "Header",
           "JointState", "KeyValue", "LEVEL_ERROR", "LEVEL_OK", "LEVEL_STALE",
           "LEVEL_WARN", "Point", "PointStamped", "Quaternion", "String", "TFMessage",
           "Time", "Transform", "TransformStamped", "Twist", "TwistStamped", "Vector3",
           "stamp_of"]


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32 = 0
    nanosec: uint32 = 0


def stamp_of(t_ns: int) -> Time:
    """The ROS time of ``t_ns`` nanoseconds since the epoch (the wall clock)."""
    sec, nanosec = divmod(int(t_ns), 1_000_000_000)
    return Time(sec, nanosec)


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class JointState(IdlStruct, typename="sensor_msgs::msg::dds_::JointState_"):
    header: Header = field(default_factory=Header)
    name: sequence[str] = field(default_factory=list)
    position: sequence[float64] = field(default_factory=list)
    """rad (revolute joints)."""
    velocity: sequence[float64] = field(default_factory=list)
    """rad/s; empty: not known."""
    effort: sequence[float64] = field(default_factory=list)

    def serialize(self, buffer=None, endianness=None, use_version_2=None):  # noqa: ANN001, ANN201
        if buffer is None and endianness is None and not use_version_2:
            return cdr.joint_state_bytes(self)
        return super().serialize(buffer, endianness, use_version_2)


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class PointStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PointStamped_"):
    header: Header = field(default_factory=Header)
    point: Point = field(default_factory=Point)
    """m, in ``header.frame_id``."""

    def serialize(self, buffer=None, endianness=None, use_version_2=None):  # noqa: ANN001, ANN201
        if buffer is None and endianness is None and not use_version_2:
            return cdr.point_stamped_bytes(self)
        return super().serialize(buffer, endianness, use_version_2)


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
class Transform(IdlStruct, typename="geometry_msgs::msg::dds_::Transform_"):
    translation: Vector3 = field(default_factory=Vector3)
    rotation: Quaternion = field(default_factory=Quaternion)


@dataclass
class TransformStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TransformStamped_"):
    """The pose of ``child_frame_id`` in ``header.frame_id`` (T_parent_child)."""

    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    transform: Transform = field(default_factory=Transform)


@dataclass
class TFMessage(IdlStruct, typename="tf2_msgs::msg::dds_::TFMessage_"):
    transforms: sequence[TransformStamped] = field(default_factory=list)

    def serialize(self, buffer=None, endianness=None, use_version_2=None):  # noqa: ANN001, ANN201
        if buffer is None and endianness is None and not use_version_2:
            return cdr.tf_message_bytes(self)
        return super().serialize(buffer, endianness, use_version_2)


@dataclass
class String(IdlStruct, typename="std_msgs::msg::dds_::String_"):
    data: str = ""


@dataclass
class Float64(IdlStruct, typename="std_msgs::msg::dds_::Float64_"):
    data: float64 = 0.0

    def serialize(self, buffer=None, endianness=None, use_version_2=None):  # noqa: ANN001, ANN201
        if buffer is None and endianness is None and not use_version_2:
            return cdr.float64_bytes(self)
        return super().serialize(buffer, endianness, use_version_2)


@dataclass
class Bool(IdlStruct, typename="std_msgs::msg::dds_::Bool_"):
    data: bool = False


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3 = field(default_factory=Vector3)
    """m/s."""
    angular: Vector3 = field(default_factory=Vector3)
    """rad/s."""


@dataclass
class TwistStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TwistStamped_"):
    header: Header = field(default_factory=Header)
    twist: Twist = field(default_factory=Twist)


@dataclass
class KeyValue(IdlStruct, typename="diagnostic_msgs::msg::dds_::KeyValue_"):
    key: str = ""
    value: str = ""


@dataclass
class DiagnosticStatus(IdlStruct, typename="diagnostic_msgs::msg::dds_::DiagnosticStatus_"):
    """``level``: :data:`LEVEL_OK`, :data:`LEVEL_WARN`, :data:`LEVEL_ERROR` or
    :data:`LEVEL_STALE` (the .msg's constants, not fields on the wire)."""

    level: uint8 = 0
    name: str = ""
    message: str = ""
    hardware_id: str = ""
    values: sequence[KeyValue] = field(default_factory=list)


LEVEL_OK, LEVEL_WARN, LEVEL_ERROR, LEVEL_STALE = 0, 1, 2, 3
"""DiagnosticStatus levels."""


@dataclass
class DiagnosticArray(IdlStruct, typename="diagnostic_msgs::msg::dds_::DiagnosticArray_"):
    header: Header = field(default_factory=Header)
    status: sequence[DiagnosticStatus] = field(default_factory=list)


ROS_TYPES: dict[type, str] = {
    JointState: "sensor_msgs/msg/JointState", PointStamped: "geometry_msgs/msg/PointStamped",
    TransformStamped: "geometry_msgs/msg/TransformStamped", TFMessage: "tf2_msgs/msg/TFMessage",
    String: "std_msgs/msg/String", Float64: "std_msgs/msg/Float64", Bool: "std_msgs/msg/Bool",
    TwistStamped: "geometry_msgs/msg/TwistStamped",
    DiagnosticArray: "diagnostic_msgs/msg/DiagnosticArray",
}
"""Each top-level message type's ROS 2 name (``<pkg>/msg/<Type>``, as rosbags names it)."""
