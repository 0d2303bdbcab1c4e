"""The cell's tf2 tree (stereotrack.ros2.tf_tree): composing the static and moving transforms
from world down to each link gives the link's world pose from forward kinematics, at random
joints; fixed links and the camera are static, links on joints move."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from hypothesis import given, settings
from hypothesis import strategies as st

from stereotrack.cell import load_cell_file
from stereotrack.ros2.tf_tree import WORLD, RobotFrames


def _se3(t) -> pin.SE3:
    x, y, z, w = t.quat_xyzw
    return pin.SE3(pin.Quaternion(w, x, y, z).matrix(), np.array(t.xyz_m))


CELL = load_cell_file(None)
LEADER = CELL.leader_robot()
FOLLOWER = CELL.follower_robot()


@settings(max_examples=20, deadline=None)
@given(st.lists(st.floats(-2.5, 2.5), min_size=6, max_size=6))
def test_the_tree_composes_to_each_links_world_pose(q):
    q = np.array(q)
    frames = RobotFrames("leader", LEADER.model, LEADER.T_world_base)
    parent: dict[str, tuple[str, pin.SE3]] = {}
    for t in frames.static_transforms() + frames.moving_transforms(q):
        assert t.child not in parent, f"{t.child} has two parents"
        parent[t.child] = (t.parent, _se3(t))
        assert abs(np.linalg.norm(t.quat_xyzw) - 1.0) < 1e-9
    data = LEADER.model.createData()
    pin.framesForwardKinematics(LEADER.model, data, q)
    T_wb = pin.SE3(np.asarray(LEADER.T_world_base, dtype=float))
    for link in frames.links:
        T, name = pin.SE3.Identity(), link
        while name != WORLD:  # T_world_link = T_world_root ... T_parent_link
            name, T_parent_child = parent[name]
            T = T_parent_child * T
        T_expected = T_wb * data.oMf[LEADER.model.getFrameId(link.split("/", 1)[1])]
        np.testing.assert_allclose(T.homogeneous, T_expected.homogeneous, atol=1e-9)


def test_fixed_links_and_the_camera_are_static_links_on_joints_move():
    camera = FOLLOWER.model.frames[FOLLOWER._frame_id].name
    frames = RobotFrames("follower", FOLLOWER.model, FOLLOWER.T_world_base, camera)
    static = {t.child: t.parent for t in frames.static_transforms()}
    moving = {t.child: t.parent for t in frames.moving_transforms(np.zeros(6))}
    assert static["follower/base_link"] == WORLD
    assert static["follower/flange"] == "follower/link_6"
    assert static["follower/tool0"] == "follower/flange"
    assert static["follower/camera"] == "follower/tool0"
    assert moving == {"follower/link_1": "follower/base_link",
                      **{f"follower/link_{k}": f"follower/link_{k - 1}" for k in range(2, 7)}}
