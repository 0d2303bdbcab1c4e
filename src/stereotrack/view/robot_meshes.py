"""The visual meshes of the shipped robots, per link, from the ``rtb-data`` package.

``rtb-data`` (extra ``view``) ships ROS-Industrial's KUKA KR 16-2 description: one COLLADA
file per link (``base_link``, ``link_1`` .. ``link_6``), each in its link's frame, with the
URDF's visual origins all identity. Stereotrack's ``kr16_2.urdf`` uses the same link frames, so
a mesh is drawn at its link's pose ``T_world_link(q)`` (see :mod:`stereotrack.view.link_poses`).
"""

from __future__ import annotations

import functools
from pathlib import Path

from stereotrack.errors import UnknownNameError
from stereotrack.view.collada import MeshPart, read_collada
from stereotrack.view.extras import require

__all__ = ["DISPLAY_RGB", "MESH_SETS", "LinkMeshes", "display_rgb", "mesh_directory",
           "robot_meshes"]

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
