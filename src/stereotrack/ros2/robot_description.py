"""Each robot's ``robot_description`` (``std_msgs/String``, transient local): the URDF that RViz's
and Foxglove's robot displays draw, its links named as in the tf tree without the role
(``base_link`` ..; the display's TF prefix is the role, ``follower``).

A shipped robot (``kr16_2``) with its visual meshes where rtb-data is installed (extra
``view``): :func:`stereotrack.view.visual_urdf.visual_urdf_text` with each mesh's ``file://``
URL in rtb-data's folder on this machine (a display on this machine loads them; one elsewhere
draws the links without them, or takes ``stereotrack robot-urdf``'s copy); without rtb-data the
shipped URDF (kinematics only). A robot from a URDF file of the user's: that file's text.
"""

from __future__ import annotations

import logging
import re
from importlib import resources
from pathlib import Path

__all__ = ["robot_description"]

log = logging.getLogger(__name__)

_PLAIN_PATH = re.compile(r"[A-Za-z0-9/._+~-]+")


def robot_description(robot_name: str) -> str:
    """The URDF text for ``robot_name`` (a shipped name or a URDF path; module docstring); ""
    when there is none to give."""
    from stereotrack.robot import KNOWN_ROBOTS

    if robot_name in KNOWN_ROBOTS:
        with_meshes = _with_meshes(robot_name)
        if with_meshes is not None:
            return with_meshes
        return (resources.files("stereotrack") / "robots" / KNOWN_ROBOTS[robot_name]).read_text(
            encoding="utf-8")
    path = Path(robot_name)
    if path.suffix == ".urdf" and path.is_file():
        return path.read_text(encoding="utf-8")
    return ""


def _with_meshes(robot_name: str) -> str | None:
    from stereotrack.errors import StereotrackError
    from stereotrack.view.robot_meshes import MESH_SETS, mesh_directory
    from stereotrack.view.visual_urdf import visual_urdf_text

    if robot_name not in MESH_SETS:
        return None
    try:
        folder = mesh_directory(robot_name)
    except StereotrackError:  # no rtb-data (extra 'view')
        return None
    if _PLAIN_PATH.fullmatch(folder.as_posix()) is None:
        log.warning("robot_description: the meshes' folder %s is no plain path: without meshes",
                    folder)
        return None
    urls = {link: f"file://{(folder / f'{link}.dae').as_posix()}"
            for link in MESH_SETS[robot_name][1]}
    return visual_urdf_text(robot_name, urls)
