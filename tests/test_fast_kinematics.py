"""The compiled forward kinematics (stereotrack.fast.kinematics) against Pinocchio, to 1e-12.

Robots: the KR 16-2 (axis-aligned joints: the specialized path), the same placed in the cell,
with a hand-eye camera offset, and a synthetic tree with tilted placements and unaligned axes
(the generic Rodrigues path) whose camera sits on an intermediate link (zero Jacobian columns
for the joints beyond it and for the side branch).
"""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack import InvalidInputError, PointingController, load_robot, make_task
from stereotrack.fast import FastPointingController
from stereotrack.fast.chain import chain_from_robot
from stereotrack.fast.compile_cache import prepare
from stereotrack.fast.kinematics import camera_state_into
from stereotrack.fast.layout import pack_params

TOL = 1e-12


def _rotation(rng: np.random.Generator) -> np.ndarray:
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q * np.sign(np.diag(R))
    return Q if np.linalg.det(Q) > 0 else -Q


def _joint(name: str, parent: str, child: str, kind: str, rng: np.random.Generator) -> str:
    xyz = " ".join(f"{v:.6f}" for v in rng.uniform(-0.3, 0.3, 3))
    rpy = " ".join(f"{v:.6f}" for v in rng.uniform(-1.0, 1.0, 3))
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    ax = " ".join(f"{v:.9f}" for v in axis)
    return (f'<joint name="{name}" type="{kind}"><origin xyz="{xyz}" rpy="{rpy}"/>'
            f'<parent link="{parent}"/><child link="{child}"/><axis xyz="{ax}"/>'
            f'<limit lower="-2.5" upper="2.5" effort="0" velocity="2.0"/></joint>')


def _tree_urdf(rng: np.random.Generator, kind_of_b: str = "revolute") -> str:
    links = ["base", "l1", "l2", "l3", "l4", "l5", "l6", "side", "cam"]
    chain = [("j1", "base", "l1"), ("j2", "l1", "l2"), ("jb", "l2", "side"), ("j3", "l2", "l3"),
             ("j4", "l3", "l4"), ("j5", "l4", "l5"), ("j6", "l5", "l6")]
    joints = [_joint(n, p, c, kind_of_b if n == "jb" else "revolute", rng) for n, p, c in chain]
    joints.append('<joint name="cam_fixed" type="fixed"><origin xyz="0.1 0.02 -0.05" '
                  'rpy="0.3 -0.2 0.9"/><parent link="l4"/><child link="cam"/></joint>')
    body = "".join(f'<link name="{name}"/>' for name in links) + "".join(joints)
    return f'<?xml version="1.0"?><robot name="tree">{body}</robot>'


def _fast_state(robot, q):  # noqa: ANN001, ANN202
    prepare()  # drop stale cache entries before calling a kernel directly
    params = pack_params(PointingController(robot, make_task("stereographic")))
    n = robot.n_joints
    x, R, J = np.zeros(3), np.zeros((3, 3)), np.zeros((6, n))
    camera_state_into(params, np.ascontiguousarray(q, dtype=float), x, R, J,
                      np.zeros((3 * n, 3)), np.zeros((n, 3)), np.zeros((n, 3)))
    return x, R, J


def _assert_matches_pinocchio(robot, rng, count=50):  # noqa: ANN001, ANN202
    for _ in range(count):
        q = rng.uniform(robot.lower_rad, robot.upper_rad)
        x, R, J = _fast_state(robot, q)
        ref = robot.camera_state(q)
        np.testing.assert_allclose(x, ref.x_world_m, rtol=0, atol=TOL)
        np.testing.assert_allclose(R, ref.R_world_camera, rtol=0, atol=TOL)
        np.testing.assert_allclose(J, ref.J_world, rtol=0, atol=TOL)


def _cell_pose(rng: np.random.Generator) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = _rotation(rng)
    T[:3, 3] = rng.uniform(-3.0, 3.0, 3)
    return T


def test_kr16_matches_pinocchio():
    _assert_matches_pinocchio(load_robot("kr16_2"), np.random.default_rng(1))


def test_placed_and_hand_eye_camera_match_pinocchio():
    rng = np.random.default_rng(2)
    T_link_camera = _cell_pose(rng)
    T_link_camera[:3, 3] *= 0.05
    robot = load_robot("kr16_2", camera_link="link_6", T_link_camera=T_link_camera,
                       T_world_base=_cell_pose(rng))
    _assert_matches_pinocchio(robot, rng)
    _assert_matches_pinocchio(robot.placed(_cell_pose(rng)), rng, count=10)


def test_tree_with_unaligned_axes_matches_pinocchio(tmp_path):
    rng = np.random.default_rng(3)
    path = tmp_path / "tree.urdf"
    path.write_text(_tree_urdf(rng))
    robot = load_robot(path, camera_frame="cam", T_world_base=_cell_pose(rng))
    chain = chain_from_robot(robot)
    assert not np.all(chain.parent == np.arange(robot.n_joints) - 1)  # really a tree
    assert chain.moves_camera.sum() < robot.n_joints  # joints beyond the camera's link
    _assert_matches_pinocchio(robot, rng)
    q = rng.uniform(robot.lower_rad, robot.upper_rad)
    _, _, J = _fast_state(robot, q)
    assert np.all(J[:, ~chain.moves_camera] == 0.0)
    assert np.all(np.linalg.norm(J[:, chain.moves_camera], axis=0) > 0.0)


def test_prismatic_joint_is_refused_and_the_controller_falls_back(tmp_path):
    rng = np.random.default_rng(4)
    path = tmp_path / "slider.urdf"
    path.write_text(_tree_urdf(rng, kind_of_b="prismatic"))
    robot = load_robot(path, camera_frame="cam")
    with pytest.raises(InvalidInputError, match="revolute"):
        chain_from_robot(robot)
    fast = FastPointingController(robot, make_task("stereographic"))
    assert not fast.compiled
    ref = PointingController(robot, make_task("stereographic"))
    q = 0.5 * (robot.lower_rad + robot.upper_rad)
    x, R = robot.camera_pose(q)
    p = x + 1.5 * R[:, 2] + 0.2 * R[:, 0]
    np.testing.assert_array_equal(fast.step(q, p).q_dot_rad_s, ref.step(q, p).q_dot_rad_s)
