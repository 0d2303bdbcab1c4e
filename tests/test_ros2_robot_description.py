"""Each robot's robot_description (stereotrack.ros2.robot_description): the shipped URDF with
rtb-data's meshes as file:// URLs that exist, without them when rtb-data is missing (same
kinematics either way), a user's URDF file as it is."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pinocchio as pin
import pytest

from stereotrack.ros2.robot_description import robot_description


def _joints(urdf: str) -> list[tuple]:
    model = pin.buildModelFromXML(urdf)
    return [(name, tuple(model.jointPlacements[i].homogeneous.ravel().round(12)))
            for i, name in enumerate(model.names)]


def test_the_shipped_robot_with_meshes_that_exist():
    pytest.importorskip("rtbdata", reason="rtb-data (extra 'view') is not installed")
    urdf = robot_description("kr16_2")
    urls = re.findall(r'filename="file://([^"]+)"', urdf)
    assert len(urls) == 7 and all(Path(u).is_file() for u in urls)


def test_without_rtb_data_the_shipped_urdf_same_kinematics(monkeypatch):
    with_meshes = robot_description("kr16_2")
    monkeypatch.setitem(sys.modules, "rtbdata", None)
    bare = robot_description("kr16_2")
    assert "<mesh" not in bare and 'name="tool0"' in bare
    assert _joints(bare) == _joints(with_meshes)


def test_a_users_urdf_as_it_is_and_nothing_for_an_unknown_name(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text("<robot name='arm'/>", encoding="utf-8")
    assert robot_description(str(path)) == "<robot name='arm'/>"
    assert robot_description("no_such_robot") == ""
