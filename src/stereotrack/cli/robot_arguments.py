"""The robot options every command that takes a robot shares, and the robot they describe.

    --robot NAME|URDF              a shipped robot (kr16_2) or any serial arm's URDF file
    --camera-frame FRAME           the camera is this frame of the URDF (default: tool0, or,
                                   where the URDF has none, the last link of the chain)
    --camera-link LINK --camera-xyz-rpy X Y Z R P Y
                                   or the camera sits on LINK at this pose (m, deg; roll-pitch-
                                   yaw about the link's fixed x, y, z axes): a hand-eye transform
    --lock-joints NAME[=VALUE] ... joints that are not part of the arm (a gripper's fingers),
                                   fixed at VALUE (deg for a revolute joint, mm for a prismatic
                                   one; default 0, or the nearest end of the joint's range)

``joints_deg_to_rad`` turns a ``--q-deg`` list into the robot's configuration: as many values as
the robot has (unlocked) joints, the message naming them otherwise.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np
    import pinocchio as pin

    from stereotrack.robot import Robot

__all__ = ["DEFAULT_CAMERA_FRAME", "add_robot_arguments", "joints_deg_to_rad",
           "robot_from_args"]

DEFAULT_CAMERA_FRAME = "tool0"
_EVERY_MODELS_FRAME = "universe"
"""Pinocchio's root frame: the camera link of a model loaded only to read its joints/frames."""


def add_robot_arguments(p: argparse.ArgumentParser, *, role: str = "") -> None:
    """Add the options of the module docstring (``role`` names the robot in the help)."""
    who = f"{role} " if role else ""
    p.add_argument("--robot", default="kr16_2", metavar="NAME|URDF",
                   help=f"the {who}robot: a shipped name (kr16_2, the default) or a URDF file")
    p.add_argument("--camera-frame", default=None, metavar="FRAME",
                   help="the camera frame of the URDF (default tool0, else the chain's last "
                   "link)")
    p.add_argument("--camera-link", default=None, metavar="LINK",
                   help="hand-eye: the link that carries the camera (with --camera-xyz-rpy)")
    p.add_argument("--camera-xyz-rpy", type=float, nargs=6, default=None,
                   metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
                   help="hand-eye: the camera's pose in --camera-link (m and deg)")
    p.add_argument("--lock-joints", nargs="+", default=(), metavar="NAME[=VALUE]",
                   help="lock joints that are not part of the arm (gripper fingers) by name, at "
                   "VALUE (deg, or mm for a prismatic joint; default 0 or the nearest limit)")


def robot_from_args(args: argparse.Namespace, T_world_base: np.ndarray | None = None,
                    *, announce: bool = True) -> Robot:
    """The robot the options describe (one line on stderr where a default was guessed)."""
    import numpy as np
    import pinocchio as pin

    from stereotrack.errors import InvalidInputError
    from stereotrack.robot import load_robot

    if (args.camera_link is None) != (args.camera_xyz_rpy is None):
        raise InvalidInputError("--camera-link/--camera-xyz-rpy", "both options or neither",
                                "only one of them")
    if args.camera_link is not None and args.camera_frame is not None:
        raise InvalidInputError("--camera-frame", "either a camera frame or a hand-eye link",
                                "both")
    # the URDF's joints and frames, read once (the camera and the locks are set below)
    model = load_robot(args.robot, camera_frame=None, camera_link=_EVERY_MODELS_FRAME).model
    locked = _locked_joints(args, model)
    if args.camera_link is not None:
        x, y, z, roll, pitch, yaw = args.camera_xyz_rpy
        T = np.eye(4)
        T[:3, :3] = pin.rpy.rpyToMatrix(math.radians(roll), math.radians(pitch),
                                        math.radians(yaw))
        T[:3, 3] = (x, y, z)
        return load_robot(args.robot, camera_frame=None, camera_link=args.camera_link,
                          T_link_camera=T, T_world_base=T_world_base, locked_joints=locked)
    frame = args.camera_frame or _default_camera_frame(model)
    robot = load_robot(args.robot, camera_frame=frame, T_world_base=T_world_base,
                       locked_joints=locked)
    if announce and args.camera_frame is None and frame != DEFAULT_CAMERA_FRAME:
        print(f"stereotrack: {args.robot} has no frame {DEFAULT_CAMERA_FRAME!r}: the camera is "
              f"its last link {frame!r} (--camera-frame or --camera-link to choose)",
              file=sys.stderr)
    return robot


def _locked_joints(args: argparse.Namespace, model: pin.Model) -> dict[str, float]:
    """``NAME[=VALUE]`` items -> {name: value in rad or m}, checked against the URDF's model."""
    from stereotrack.errors import InvalidInputError, UnknownNameError

    out: dict[str, float] = {}
    for item in args.lock_joints:
        name, _, text = item.partition("=")
        if name not in [str(n) for n in model.names[1:]]:
            raise UnknownNameError("joint to lock (--lock-joints)", name,
                                   [str(n) for n in model.names[1:]])
        joint = model.joints[model.getJointId(name)]
        prismatic = joint.shortname().startswith("JointModelP")
        lo = float(model.lowerPositionLimit[joint.idx_q])
        hi = float(model.upperPositionLimit[joint.idx_q])
        if text:
            try:
                value = float(text)
            except ValueError:
                raise InvalidInputError(f"--lock-joints {name}", "NAME=VALUE with a number",
                                        repr(item)) from None
            value = value / 1000.0 if prismatic else math.radians(value)
        else:
            value = min(max(0.0, lo), hi)
        out[name] = value
    return out


def _default_camera_frame(model: pin.Model) -> str:
    """tool0 where the URDF has it, else the model's last link (locking joints keeps frames)."""
    import pinocchio as pin

    names = [str(f.name) for f in model.frames]
    if DEFAULT_CAMERA_FRAME in names:
        return DEFAULT_CAMERA_FRAME
    bodies = [str(f.name) for f in model.frames if f.type == pin.FrameType.BODY]
    return bodies[-1] if bodies else names[-1]


def joints_deg_to_rad(robot: Robot, values_deg: list[float] | None, option: str
                      ) -> np.ndarray | None:
    """``--q-deg`` values as the robot's configuration (rad), validated; None stays None."""
    import numpy as np

    from stereotrack.errors import InvalidInputError

    if values_deg is None:
        return None
    if len(values_deg) != robot.n_joints:
        raise InvalidInputError(option, f"{robot.n_joints} values in degrees, one per joint "
                                f"({', '.join(robot.joint_names)})",
                                f"{len(values_deg)} values")
    return robot.check_joints(np.radians(np.asarray(values_deg, dtype=float)), option)
