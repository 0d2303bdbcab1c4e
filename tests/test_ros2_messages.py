"""The ROS 2 message types (stereotrack.ros2.messages): the CDR bytes Cyclone DDS writes equal
rosbags' serialize_cdr (what rclpy's serialize_message makes), byte for byte, for every type,
with empty and long sequences, empty and long strings, and extreme values."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("cyclonedds", reason="the extra 'ros2' (cyclonedds) is not installed")
rosbags_typesys = pytest.importorskip("rosbags.typesys",
                                      reason="the extra 'ros2' (rosbags) is not installed")

from stereotrack.ros2 import messages as m  # noqa: E402

TS = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_JAZZY)
R = TS.types


def _time(t: m.Time):
    return R["builtin_interfaces/msg/Time"](sec=t.sec, nanosec=t.nanosec)


def _header(h: m.Header):
    return R["std_msgs/msg/Header"](stamp=_time(h.stamp), frame_id=h.frame_id)


def _vec(v, name="geometry_msgs/msg/Vector3"):
    return R[name](x=v.x, y=v.y, z=v.z)


def _f64(values) -> np.ndarray:
    return np.array(values, dtype=np.float64)


def rosbags_of(msg):  # noqa: C901 - one branch per type
    """The same message as a rosbags object."""
    if isinstance(msg, m.JointState):
        return R["sensor_msgs/msg/JointState"](
            header=_header(msg.header), name=list(msg.name), position=_f64(msg.position),
            velocity=_f64(msg.velocity), effort=_f64(msg.effort))
    if isinstance(msg, m.PointStamped):
        return R["geometry_msgs/msg/PointStamped"](header=_header(msg.header),
                                                   point=_vec(msg.point,
                                                              "geometry_msgs/msg/Point"))
    if isinstance(msg, m.TransformStamped):
        t = msg.transform
        q = t.rotation
        return R["geometry_msgs/msg/TransformStamped"](
            header=_header(msg.header), child_frame_id=msg.child_frame_id,
            transform=R["geometry_msgs/msg/Transform"](
                translation=_vec(t.translation),
                rotation=R["geometry_msgs/msg/Quaternion"](x=q.x, y=q.y, z=q.z, w=q.w)))
    if isinstance(msg, m.TFMessage):
        return R["tf2_msgs/msg/TFMessage"](transforms=[rosbags_of(t) for t in msg.transforms])
    if isinstance(msg, m.String):
        return R["std_msgs/msg/String"](data=msg.data)
    if isinstance(msg, m.Float64):
        return R["std_msgs/msg/Float64"](data=msg.data)
    if isinstance(msg, m.Bool):
        return R["std_msgs/msg/Bool"](data=msg.data)
    if isinstance(msg, m.TwistStamped):
        return R["geometry_msgs/msg/TwistStamped"](
            header=_header(msg.header), twist=R["geometry_msgs/msg/Twist"](
                linear=_vec(msg.twist.linear), angular=_vec(msg.twist.angular)))
    if isinstance(msg, m.DiagnosticArray):
        return R["diagnostic_msgs/msg/DiagnosticArray"](header=_header(msg.header), status=[
            R["diagnostic_msgs/msg/DiagnosticStatus"](
                level=s.level, name=s.name, message=s.message, hardware_id=s.hardware_id,
                values=[R["diagnostic_msgs/msg/KeyValue"](key=k.key, value=k.value)
                        for k in s.values]) for s in msg.status])
    raise TypeError(type(msg))


def header(frame: str = "world", sec: int = 1_766_400_000, nanosec: int = 123_456_789):
    return m.Header(m.Time(sec, nanosec), frame)


def transform(k: int) -> m.TransformStamped:
    return m.TransformStamped(header(f"follower/link_{k}"), f"follower/link_{k + 1}", m.Transform(
        m.Vector3(0.1 * k, -0.2, 0.675), m.Quaternion(0.0, math.sqrt(0.5), 0.0, math.sqrt(0.5))))


LONG = 1000
CASES = {
    "joint_state": m.JointState(header("", 5, 7), [f"joint_a{i}" for i in range(1, 7)],
                                [0.1 * i for i in range(6)], [-0.5 * i for i in range(6)], []),
    "joint_state_empty": m.JointState(),
    "joint_state_long": m.JointState(header("x" * 300), [f"j{i}" for i in range(LONG)],
                                     [float(i) for i in range(LONG)],
                                     [math.pi * i for i in range(LONG)],
                                     [1e300, -1e-300, 0.0, -0.0]),
    "joint_state_odd_names": m.JointState(header("a"), ["", "ab", "abc", "abcd", "é"], [1.0],
                                          [], [2.0]),
    "point_stamped": m.PointStamped(header(), m.Point(0.3, -1.25, 2.6)),
    "point_stamped_nan": m.PointStamped(header("leader/base_link"), m.Point(math.nan, math.inf,
                                                                             -math.inf)),
    "transform_stamped": transform(1),
    "tf_message": m.TFMessage([transform(k) for k in range(6)]),
    "tf_message_empty": m.TFMessage([]),
    "tf_message_long": m.TFMessage([transform(k) for k in range(200)]),
    "string": m.String("<robot name=\"kr16_2\">" + "x" * 5000 + "</robot>"),
    "string_empty": m.String(""),
    "float64": m.Float64(1.5),
    "float64_nan": m.Float64(math.nan),
    "bool_true": m.Bool(True),
    "bool_false": m.Bool(False),
    "twist_stamped": m.TwistStamped(header("leader/tool0"), m.Twist(
        m.Vector3(0.1, 0.0, -0.05), m.Vector3(0.0, 0.2, 0.0))),
    "diagnostic_array": m.DiagnosticArray(header(""), [
        m.DiagnosticStatus(m.LEVEL_OK, "stereotrack/follower", "running", "follower",
                           [m.KeyValue("cycles", "250"), m.KeyValue("clamps", "none")]),
        m.DiagnosticStatus(m.LEVEL_ERROR, "stereotrack/leader", "", "", [])]),
    "diagnostic_array_empty": m.DiagnosticArray(),
    "diagnostic_array_long": m.DiagnosticArray(header(), [
        m.DiagnosticStatus(m.LEVEL_STALE, f"s{i}", "m" * i, "h",
                           [m.KeyValue(f"k{j}", "v" * j) for j in range(i % 7)])
        for i in range(100)]),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_cdr_bytes_equal_rosbags(case):
    msg = CASES[case]
    ros_type = m.ROS_TYPES[type(msg)]
    expected = bytes(TS.serialize_cdr(rosbags_of(msg), ros_type))
    assert msg.serialize() == expected


@pytest.mark.parametrize("case", sorted(CASES))
def test_rosbags_reads_what_cyclone_writes(case):
    msg = CASES[case]
    back = TS.deserialize_cdr(msg.serialize(), m.ROS_TYPES[type(msg)])
    again = type(msg).deserialize(bytes(TS.serialize_cdr(back, m.ROS_TYPES[type(msg)])))
    assert again.serialize() == msg.serialize()


def test_every_top_level_type_has_a_case_and_the_ros_type_name():
    assert {type(msg) for msg in CASES.values()} == set(m.ROS_TYPES)
    for kind, ros_type in m.ROS_TYPES.items():
        pkg, _, name = ros_type.split("/")
        assert kind.__idl_typename__ == f"{pkg}::msg::dds_::{name}_"


def test_stamp_of_splits_nanoseconds():
    assert m.stamp_of(1_766_400_000_123_456_789) == m.Time(1_766_400_000, 123_456_789)
    assert m.stamp_of(0) == m.Time(0, 0)


@pytest.mark.parametrize("case", sorted(CASES))
def test_the_fast_encoders_write_cyclones_own_bytes(case):
    """stereotrack.ros2.cdr against Cyclone's serializer (the types without one: the same)."""
    msg = CASES[case]
    generic = type(msg).__idl__.serialize(msg)
    assert msg.serialize() == generic
    assert type(msg).deserialize(msg.serialize()).serialize() == generic
    assert msg.serialize(use_version_2=True) == type(msg).__idl__.serialize(
        msg, use_version_2=True)  # not ours: Cyclone's
