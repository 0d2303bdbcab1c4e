"""``stereotrack fk``: the camera (tool0) pose for joint values in degrees."""

from __future__ import annotations

import argparse
import json

from stereotrack.cli.robot_arguments import add_robot_arguments

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("fk", help="camera pose (forward kinematics) for joint values in degrees",
                       description="Print the camera frame's pose in the robot's base frame.")
    p.add_argument("--q-deg", type=float, nargs="+", required=True, metavar="A",
                   help="joint values A1..An in degrees, one per joint of the robot")
    add_robot_arguments(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from stereotrack.cli.robot_arguments import joints_deg_to_rad, robot_from_args

    robot = robot_from_args(args)
    q = joints_deg_to_rad(robot, args.q_deg, "--q-deg")
    x, R = robot.camera_pose(q)
    if args.json:
        print(json.dumps({"position_m": x.tolist(), "rotation": R.tolist()}))
    else:
        print(f"position [m]: {x[0]: .6f} {x[1]: .6f} {x[2]: .6f}")
        for name, col in zip(("e1", "e2", "e3 (view)"), R.T, strict=True):
            print(f"{name:>10}: {col[0]: .6f} {col[1]: .6f} {col[2]: .6f}")
    return 0
