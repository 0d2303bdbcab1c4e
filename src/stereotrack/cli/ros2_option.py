"""``--ros2 [--ros-domain N] [--ros-namespace NS]`` and ``--target ros2`` for the commands that
run the cell: one shared set of options, and the bridge they ask for (:mod:`stereotrack.ros2`;
extra ``ros2``).

``--ros-domain`` defaults to ``ROS_DOMAIN_ID`` (else 0), as a ROS 2 node's does; Cyclone DDS
reads its configuration from ``CYCLONEDDS_URI`` where set (a loopback-only one:
:func:`stereotrack.ros2.cyclone_config.loopback_config`)."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["add_ros2_arguments", "check_ros2_arguments", "ros2_bridge", "ros2_options"]


def _domain(text: str) -> int:
    from stereotrack.ros2.bridge_spec import MAX_DOMAIN_ID

    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= MAX_DOMAIN_ID:
        raise argparse.ArgumentTypeError(f"expected a ROS domain id 0..{MAX_DOMAIN_ID}, got "
                                         f"{text!r}")
    return value


def add_ros2_arguments(parser: argparse.ArgumentParser, *, target: bool = True) -> None:
    """``--ros2``, ``--ros-domain``, ``--ros-namespace`` and (``target``) ``--target``."""
    parser.add_argument("--ros2", action="store_true",
                        help="publish the cell on ROS 2 (joint states of both robots, /tf, "
                        "/tf_static, the target, the pointing error, /diagnostics) over Cyclone "
                        "DDS, from a process of its own (extra 'ros2'; docs/ros2.md)")
    parser.add_argument("--ros-domain", type=_domain, default=None, metavar="N",
                        help="--ros2: the ROS domain id (default: $ROS_DOMAIN_ID, else 0)")
    parser.add_argument("--ros-namespace", default="", metavar="NS",
                        help="--ros2: every topic under /NS (default: none)")
    if target:
        parser.add_argument("--target", choices=("leader", "ros2"), default="leader",
                            help="the follower's target: the leader's tool point (default) or "
                            "a geometry_msgs/PointStamped on /stereotrack/target_in in world or "
                            "a robot's base_link (needs --ros2; when no sample came for the "
                            "target watchdog's 0.1 s the follower holds)")


def check_ros2_arguments(args: argparse.Namespace) -> None:
    """The options' checks, before any socket or file is opened (InvalidInputError, exit 2)."""
    from stereotrack.errors import InvalidInputError

    if getattr(args, "target", "leader") == "ros2" and not args.ros2:
        raise InvalidInputError("--target ros2", "with --ros2 (the target comes over ROS 2)",
                                "no --ros2")
    if not args.ros2:
        for option, given in (("--ros-domain", args.ros_domain is not None),
                              ("--ros-namespace", bool(args.ros_namespace))):
            if given:
                raise InvalidInputError(option, "with --ros2", f"{option} without --ros2")
    else:
        ros2_options(args)


def ros2_options(args: argparse.Namespace) -> Any:
    """The options as :class:`~stereotrack.ros2.bridge_spec.Ros2Options` (checked)."""
    from stereotrack.errors import InvalidInputError
    from stereotrack.ros2.bridge_spec import Ros2Options

    domain = args.ros_domain
    if domain is None:
        env = os.environ.get("ROS_DOMAIN_ID", "").strip()
        try:
            domain = _domain(env) if env else 0
        except argparse.ArgumentTypeError:
            raise InvalidInputError("ROS_DOMAIN_ID", "a ROS domain id 0..232", repr(env)) from None
    return Ros2Options(domain_id=domain, namespace=args.ros_namespace)


def _check_extra() -> None:
    from stereotrack.errors import StereotrackError
    from stereotrack.extra_install import install_command

    try:
        import cyclonedds  # noqa: F401 - only whether it imports (its C library loads)
    except ImportError:
        raise StereotrackError(f"--ros2 needs the extra 'ros2': install it with "
                               f"{install_command('ros2')}") from None


@contextmanager
def ros2_bridge(args: argparse.Namespace) -> Iterator[Any]:
    """The :class:`~stereotrack.ros2.bridge.Ros2Bridge` of ``--ros2`` (None without it), closed
    on every path; its report's line on stderr at the end."""
    if not getattr(args, "ros2", False):
        yield None
        return
    _check_extra()
    from stereotrack.ros2.bridge import Ros2Bridge

    with Ros2Bridge(ros2_options(args)) as bridge:
        yield bridge
    r = bridge.report
    if r is not None:
        line = (f"ROS 2: published {sum(r.published.values())} messages on "
                f"{len(r.published)} topics, domain {bridge.options.domain_id}"
                f"{', namespace ' + bridge.options.namespace if bridge.options.namespace else ''}"
                f" ({sum(r.ring_dropped.values())} rows dropped; the bridge used "
                f"{r.cpu_s:.1f} s of CPU)")
        if r.target_in:
            d = r.target_in["dropped"]
            line += (f"; /stereotrack/target_in: {r.target_in['received']} received, "
                     f"{r.target_in['taken']} taken, dropped " + ", ".join(
                         f"{k} {v}" for k, v in d.items()))
        print(line, file=sys.stderr)
