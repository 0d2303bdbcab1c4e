"""The visual meshes of the shipped robots, per link, from the ``rtb-data`` package.

``rtb-data`` (extra ``view``) ships ROS-Industrial's KUKA KR 16-2 description: one COLLADA
file per link (``base_link``, ``link_1`` .. ``link_6``), each in its link's frame, with the
URDF's visual origins all identity. Stereotrack's ``kr16_2.urdf`` uses the same link frames, so
a mesh is drawn at its link's pose ``T_world_link(q)`` (see :mod:`stereotrack.view.link_poses`).
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import TYPE_CHECKING

from stereotrack.errors import UnknownNameError
from stereotrack.view.collada import MeshPart, read_collada
from stereotrack.view.extras import require

__all__ = ["DISPLAY_RGB", "MESH_SETS", "LinkMeshes", "display_rgb", "link_meshes",
           "mesh_directory", "robot_meshes", "stick_meshes"]

if TYPE_CHECKING:
    from stereotrack.robot import Robot

LinkMeshes = dict[str, tuple[MeshPart, ...]]
"""Link name -> its coloured mesh parts (link frame, metres)."""

MESH_SETS: dict[str, tuple[str, tuple[str, ...]]] = {
    "kr16_2": (
        "xacro/kuka_description/kuka_kr16/meshes/kr16_2/visual",
        ("base_link", "link_1", "link_2", "link_3", "link_4", "link_5", "link_6"),
    ),
}
"""Robot name -> (directory inside the rtbdata package, link names with a ``<link>.dae``)."""

DISPLAY_RGB: dict[str, tuple[int, int, int]] = {
    "RAL2003": (246, 120, 40),
    "RAL9005": (48, 48, 52),
}
"""sRGB 0-255 colours to draw named materials with (KUKA orange; black lifted a little so
that its shading shows). Other parts are drawn with their own ``rgb``."""


def display_rgb(part: MeshPart) -> tuple[int, int, int]:
    """The sRGB colour (0-255) to draw a mesh part with."""
    if part.material in DISPLAY_RGB:
        return DISPLAY_RGB[part.material]
    r, g, b = (int(round(255 * min(max(c, 0.0), 1.0))) for c in part.rgb)
    return r, g, b


def mesh_directory(robot_name: str) -> Path:
    """Where a robot's visual meshes are (raises MissingExtraError without rtb-data)."""
    if robot_name not in MESH_SETS:
        raise UnknownNameError("robot with meshes", robot_name, sorted(MESH_SETS))
    rtbdata = require("rtbdata", "view", "drawing the robot's meshes")
    return Path(rtbdata.__file__).resolve().parent / MESH_SETS[robot_name][0]


@functools.lru_cache(maxsize=4)
def robot_meshes(robot_name: str) -> LinkMeshes:
    """Every link's mesh parts of a shipped robot (read once per process)."""
    directory = mesh_directory(robot_name)
    return {link: read_collada(directory / f"{link}.dae") for link in MESH_SETS[robot_name][1]}


STICK_WIDTH_M = 0.08
STICK_RGB = (0.55, 0.58, 0.62)


def stick_meshes(robot: Robot, width_m: float = STICK_WIDTH_M) -> LinkMeshes:
    """A robot without shipped meshes as boxes: in each link's frame, one box from the link's
    origin to each child joint's origin (axis-aligned, at least ``width_m`` thick), and a cube
    on a link without children (the flange)."""
    import numpy as np
    import pinocchio as pin

    from stereotrack.view.primitives import box

    model = robot.model
    out: LinkMeshes = {}
    for frame in model.frames:
        if frame.type != pin.FrameType.BODY:
            continue
        j = int(frame.parentJoint)
        inverse = frame.placement.inverse()
        ends = [inverse.act(model.jointPlacements[c].translation)
                for c in range(1, model.njoints) if int(model.parents[c]) == j]
        parts = []
        for d in ends:
            if float(np.linalg.norm(d)) < 1e-6:
                continue
            size = np.maximum(np.abs(d), width_m)
            parts.append(box(tuple(size), tuple(0.5 * d), STICK_RGB))
        if not parts and not ends:
            parts.append(box((width_m,) * 3, (0.0, 0.0, 0.0), STICK_RGB))
        if parts:
            out[str(frame.name)] = tuple(parts)
    return out


def link_meshes(robot: Robot) -> LinkMeshes:
    """The shipped meshes of a robot that has them (robot_meshes), else its stick_meshes."""
    if robot.name in MESH_SETS:
        return robot_meshes(robot.name)
    return stick_meshes(robot)
