"""The planner's leader inverse kinematics: it reaches what it can, and giving up on a stalled
solve early changes no answer of the full 300 steps (only how long a failure takes)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from stereotrack.calibration.cell_model import CellModel
from stereotrack.calibration.planning import solve_leader_ik
from stereotrack.cell import default_cell_file


@pytest.fixture(scope="module")
def leader():  # noqa: ANN201
    model = CellModel(default_cell_file())
    return model.leader(model.X_nominal)


def _pose(leader, q):  # noqa: ANN001, ANN202
    x, R = leader.camera_pose(q)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, x
    return T


def test_reached_poses_are_within_tolerance_and_failures_agree_with_the_full_solve(leader):
    rng = np.random.default_rng(5)
    q_start = np.radians([0.0, -90.0, 90.0, 0.0, 90.0, 0.0])
    outcomes = {"reached": 0, "refused": 0}
    for k in range(40):
        if k % 2 == 0:  # a pose of the robot itself, from a start some way off: reachable
            q_goal = rng.uniform(leader.lower_rad * 0.6, leader.upper_rad * 0.6)
            T = _pose(leader, q_goal)
        else:  # a random pose, mostly out of reach
            T = np.eye(4)
            T[:3, :3] = Rotation.random(random_state=int(rng.integers(1 << 30))).as_matrix()
            T[:3, 3] = leader.T_world_base[:3, 3] + rng.uniform(-2.5, 2.5, 3)
        q = solve_leader_ik(leader, T, q_start)
        full = solve_leader_ik(leader, T, q_start, give_up_stalled=False)
        if q is None:
            assert full is None, k
            outcomes["refused"] += 1
        else:
            assert full is not None and np.array_equal(q, full), k
            x, R = leader.camera_pose(q)
            assert np.linalg.norm(x - T[:3, 3]) < 1e-4
            assert Rotation.from_matrix(T[:3, :3] @ R.T).magnitude() < math.radians(0.01)
            assert np.all(q >= leader.lower_rad) and np.all(q <= leader.upper_rad)
            outcomes["reached"] += 1
    assert outcomes["reached"] >= 10 and outcomes["refused"] >= 10, outcomes


def test_an_unreachable_pose_is_given_up_early(leader):
    T = np.eye(4)
    T[:3, 3] = leader.T_world_base[:3, 3] + [6.0, 0.0, 0.0]  # 6 m away: beyond any reach
    calls = []
    real = leader.camera_state

    class Counting:
        def __getattr__(self, name):  # noqa: ANN001, ANN204
            return getattr(leader, name)

        def camera_state(self, q):  # noqa: ANN001, ANN201
            calls.append(1)
            return real(q)

    assert solve_leader_ik(Counting(), T, np.zeros(6)) is None
    assert len(calls) <= 100, len(calls)
