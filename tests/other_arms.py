"""URDFs of arms other than the KR 16-2, written for the tests: a 7-joint arm with a two-finger
gripper (prismatic joints, like a Panda), and the UR5 and Panda of example-robot-data where that
package is installed (the ``test`` extra installs it)."""

from __future__ import annotations

from pathlib import Path

_JOINT = """
  <joint name="j{i}" type="revolute">
    <parent link="l{p}"/><child link="l{i}"/>
    <origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="{axis}"/>
    <limit lower="-2.8" upper="2.8" effort="100" velocity="2.0"/>
  </joint>"""

_FINGER = """
  <joint name="finger_{side}" type="prismatic">
    <parent link="hand"/><child link="finger_{side}_link"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/><axis xyz="0 {sign}1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
  </joint>
  <link name="finger_{side}_link"/>"""


def seven_joint_arm_urdf(folder: Path) -> Path:
    """A 7-revolute-joint arm (axes z y z y z y z, 1.2 m long) with a hand and two prismatic
    fingers; the camera frame ``camera`` sits 10 cm in front of the hand."""
    links = "".join(f'\n  <link name="l{i}"/>' for i in range(8))
    axes = ("0 0 1", "0 1 0", "0 0 1", "0 1 0", "0 0 1", "0 1 0", "0 0 1")
    offsets = ("0 0 0.3", "0 0 0", "0 0 0.35", "0 0 0", "0 0 0.35", "0 0 0", "0 0 0.1")
    joints = "".join(_JOINT.format(i=i + 1, p=i, xyz=offsets[i], axis=axes[i]) for i in range(7))
    hand = ('\n  <link name="hand"/>\n  <joint name="hand_joint" type="fixed"><parent link="l7"/>'
            '<child link="hand"/><origin xyz="0 0 0.05" rpy="0 0 0"/></joint>'
            '\n  <link name="camera"/>\n  <joint name="camera_joint" type="fixed"><parent '
            'link="hand"/><child link="camera"/><origin xyz="0 0 0.1" rpy="0 0 0"/></joint>')
    fingers = _FINGER.format(side="left", sign="") + _FINGER.format(side="right", sign="-")
    path = folder / "arm7.urdf"
    path.write_text(f'<?xml version="1.0"?>\n<robot name="arm7">{links}{joints}{hand}{fingers}'
                    "\n</robot>\n")
    return path


def example_robot_data_urdf(relative: str) -> Path | None:
    """A URDF of example-robot-data (``ur_description/urdf/ur5_robot.urdf``), None without it."""
    import importlib.metadata

    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    for file in dist.files or ():
        if str(file).endswith(f"robots/{relative}"):
            return Path(str(dist.locate_file(file)))
    return None
