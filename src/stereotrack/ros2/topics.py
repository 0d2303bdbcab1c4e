"""The cell's ROS 2 topic names and how a DDS application spells them (no DDS needed here).

A ROS 2 topic ``/follower/joint_states`` is the DDS topic ``rt/follower/joint_states``: ``rt/``
and the fully qualified ROS name without its leading slash. With a namespace ``NS`` every name
goes under it (``/NS/follower/joint_states``, also ``/NS/tf``: a namespaced cell is a cell of
its own; a ROS node remaps it back where wanted). Names follow ROS 2's rules: tokens of
letters, digits and underscores, not starting with a digit, separated by single slashes.

Published (:data:`PUBLISHED`): each robot's ``joint_states``, ``/tf`` and ``/tf_static``, the
target (estimated and measured), the pointing error, ``/diagnostics``; subscribed:
``/stereotrack/target_in`` (:data:`TARGET_IN`). :data:`LATCHED` are transient local (a late
subscriber gets the last message): ``/tf_static`` and each ``robot_description``.
"""

from __future__ import annotations

import re

from stereotrack.errors import InvalidInputError

__all__ = ["DIAGNOSTICS", "LATCHED", "POINTING_ERROR", "PUBLISHED", "TARGET", "TARGET_IN",
           "TARGET_MEASURED", "TF",
           "TF_STATIC", "check_namespace", "dds_topic", "joint_states", "robot_description",
           "ros_name"]

TF = "/tf"
TF_STATIC = "/tf_static"
TARGET = "/stereotrack/target"
"""The follower's target as its controller used it (estimated), ``geometry_msgs/PointStamped``
in ``world``."""
TARGET_MEASURED = "/stereotrack/target_measured"
"""The target as measured (before an estimate: the leader's tool point from its measured
joints), ``geometry_msgs/PointStamped`` in ``world``."""
POINTING_ERROR = "/stereotrack/pointing_error_deg"
"""The angle between the camera's axis and the target (deg), ``std_msgs/Float64``."""
DIAGNOSTICS = "/diagnostics"
TARGET_IN = "/stereotrack/target_in"
"""Subscribed: a target from any ROS 2 node, ``geometry_msgs/PointStamped``."""

_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def joint_states(role: str) -> str:
    """``/follower/joint_states``, ``/leader/joint_states``."""
    return f"/{role}/joint_states"


def robot_description(role: str) -> str:
    return f"/{role}/robot_description"


PUBLISHED = (joint_states("follower"), joint_states("leader"), TF, TF_STATIC, TARGET,
             TARGET_MEASURED, POINTING_ERROR, DIAGNOSTICS)
LATCHED = frozenset({TF_STATIC, robot_description("follower"), robot_description("leader")})


def check_namespace(namespace: str | None) -> str:
    """``--ros-namespace``: ``""`` (none) or ``/ns[/more]`` (a leading slash added; a trailing
    one dropped); raises InvalidInputError otherwise."""
    if namespace is None:
        return ""
    ns = namespace.strip().strip("/")
    if ns == "":
        return ""
    if not all(_TOKEN.fullmatch(t) for t in ns.split("/")):
        raise InvalidInputError("--ros-namespace", "ROS name tokens (letters, digits, _; not "
                                "starting with a digit) separated by '/'", repr(namespace))
    return "/" + ns


def ros_name(name: str, namespace: str = "") -> str:
    """The fully qualified ROS name of ``name`` (absolute, ``/tf``) under ``namespace``
    (:func:`check_namespace`'s form)."""
    return f"{namespace}{name}"


def dds_topic(name: str, namespace: str = "") -> str:
    """The DDS topic of a ROS topic: ``rt/`` + the qualified name without its leading slash."""
    return "rt" + ros_name(name, namespace)
