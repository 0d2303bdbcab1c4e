"""``stereotrack fk``: the camera (tool0) pose for joint values in degrees."""

from __future__ import annotations

import argparse
import json

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("fk", help="camera pose (forward kinematics) for joint values in degrees",
                       description="Print the camera frame's pose in the robot's base frame.")
    p.add_argument("--q-deg", type=float, nargs="+", required=True, metavar="A",
                   help="joint values A1..An in degrees")
    p.add_argument("--robot", default="kr16_2", help="robot name or URDF path (default kr16_2)")
    p.add_argument("--camera-frame", default="tool0", help="camera frame name (default tool0)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from stereotrack.robot import load_robot

    robot = load_robot(args.robot, camera_frame=args.camera_frame)
    q = robot.check_joints(np.radians(np.asarray(args.q_deg, dtype=float)), "--q-deg")
    x, R = robot.camera_pose(q)
    if args.json:
        print(json.dumps({"position_m": x.tolist(), "rotation": R.tolist()}))
    else:
        print(f"position [m]: {x[0]: .6f} {x[1]: .6f} {x[2]: .6f}")
        for name, col in zip(("e1", "e2", "e3 (view)"), R.T, strict=True):
            print(f"{name:>10}: {col[0]: .6f} {col[1]: .6f} {col[2]: .6f}")
    return 0
