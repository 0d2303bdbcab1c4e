"""One placement of the follower, judged on the leader's paths: ``simulate``'s stage 4 (the
follower's closed loop with collision avoidance, compiled) for each path, built once per
placement.

For a placement (base pose T_world_base) :class:`PlacedFollower` builds what ``simulate``
builds per run and does not depend on the path: the placed robot, the collision model of the
cell (both robots' capsules, the cell's objects), the controller (eq 8 with the null-space
goals: joint centring, the stand-off band, the level roll lock) and its compiled safe cycle
(:class:`~stereotrack.collision.SafePointingController`). Each path then runs as ``simulate``
runs it: the start aligned on the path's first target (:func:`~stereotrack.sim.align`), then
:func:`~stereotrack.fast.sim_loop.run_safe_follower_fast` (the same kernel), the clearance of
the last sample from one more distance query (one compiled distance set per placement). The
safe cycle's state (its carried distance bounds, the controller's scratch) is set back to a
fresh controller's before each path, so a path's numbers do not depend on the paths before it
(tested against ``simulate``).

After each path, from its arrays (outside the compiled loop, one compiled call each): the line
of sight at every sample (:meth:`PlacedFollower.sight_line`, :mod:`stereotrack.study.
sight_line`) and, on a pedestal (a box ``cell/follower_pedestal`` in the cell given, :mod:`~
stereotrack.study.pedestal`), the pedestal's clearance (:meth:`PlacedFollower.
pedestal_clearance_m`): the least distance from it to the leader's capsules, which the run's
own clearance leaves out (the leader is not the follower's to steer, but its pedestal is the
placement's), and to the follower's capsules (in the run's clearance too).

The start (:func:`start_deg`): the cell file's ``follower.start_deg`` with A1 turned (on a 5 deg
grid over its range) to look nearest to the leader's start point, then aligned on it: align's
own iteration (eq 8 in 50 ms steps at 10/s, :func:`~stereotrack.sim.align`) for
``START_STEPS`` steps compiled (:func:`~stereotrack.fast.batch.run_batch`; the null-space
goals make the last digits slow to settle: hundreds of steps), then :func:`~stereotrack.sim.
align` itself for the step or two left to its 1e-7 rad.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from stereotrack.collision import SafePointingController, cell_collision_model
from stereotrack.collision.clearance import joint_rows
from stereotrack.controller import PointingController
from stereotrack.fast.batch import run_batch
from stereotrack.fast.controller import FastPointingController
from stereotrack.fast.distances import FastCellDistances, fast_clearance
from stereotrack.fast.sim_loop import run_safe_follower_fast
from stereotrack.robot import Robot
from stereotrack.sim import SimConfig, align, make_controller
from stereotrack.study.leader_paths import LeaderPath
from stereotrack.study.pedestal import PEDESTAL_NAME
from stereotrack.study.sight_line import SightLine, SightLineRun

__all__ = ["A1_GRID_DEG", "PathRun", "PlacedFollower"]

A1_GRID_DEG = 5.0
START_STEPS = 2000


class PathRun(NamedTuple):
    """The follower's arrays on one path (K + 1 samples, K cycles)."""

    angle_error_rad: np.ndarray
    """(K+1,) theta_k against the true target."""
    q_rad: np.ndarray
    """(K+1, n)."""
    q_dot_rad_s: np.ndarray
    """(K, n) commanded (after the speed clip)."""
    clearance_m: np.ndarray
    """(K+1,) smallest follower-to-leader-or-cell distance."""
    status: np.ndarray
    """(K,) controller status codes."""


class PlacedFollower:
    """The follower at one placement (module docstring). ``config``: any run's SimConfig of the
    study (the controller's settings are the same for every path)."""

    def __init__(self, robot: Robot, leader: Robot, collision_cell, T_world_base: np.ndarray,  # noqa: ANN001
                 config: SimConfig) -> None:
        self.robot = robot.placed(T_world_base)
        self.leader = leader
        self.collision = cell_collision_model(self.robot, leader, collision_cell)
        self.controller = make_controller(self.robot, config)
        self._safe = SafePointingController(self.controller, self.collision)
        fast = self._safe._compile()
        if fast is None:
            from stereotrack.errors import InvalidInputError

            raise InvalidInputError("follower", "settings the compiled safe cycle covers",
                                    "a robot or an objective it does not")
        self._fresh = (fast.W.copy(), fast.pointing.work.copy())
        self._fast = fast
        self._distances = FastCellDistances(self.collision)
        self.sight = SightLine(self.collision, self.robot)
        self._pedestal = None
        names = [g.name for g in self.collision.geometries]
        if f"cell/{PEDESTAL_NAME}" in names:
            pedestal = names.index(f"cell/{PEDESTAL_NAME}")
            pairs = [(i, pedestal) for i, g in enumerate(self.collision.geometries)
                     if g.owner == "leader"]
            pairs += [(int(a), int(b)) for a, b in self.collision.pair_geometries
                      if b == pedestal]
            self._pedestal = FastCellDistances(self.collision, pairs)

    def start_deg(self, start_deg: tuple[float, ...], p_world_m: np.ndarray) -> tuple[float, ...]:
        """The placement's start joints (module docstring), deg."""
        q = np.radians(np.asarray(start_deg, dtype=float))
        lo, hi = self.robot.lower_rad[0], self.robot.upper_rad[0]
        best, best_cos = q[0], -np.inf
        for a1 in np.arange(lo, hi + 1e-12, np.radians(A1_GRID_DEG)):
            q[0] = a1
            x, R = self.robot.camera_pose(q)
            z = p_world_m - x
            c = float(R[:, 2] @ z) / max(float(np.linalg.norm(z)), 1e-12)
            if c > best_cos:
                best, best_cos = a1, c
        q[0] = best
        c = self.controller
        aligning = PointingController(c.robot, c.task, gain_per_s=10.0, period_s=0.05,
                                      objectives=c.objectives, joint_weights=c.joint_weights)
        q = run_batch(FastPointingController.from_reference(aligning), q[None, :],
                      np.asarray(p_world_m)[None, :], START_STEPS).q_final_rad[0]
        return tuple(np.degrees(align(self.controller, q, p_world_m)).tolist())

    def run(self, config: SimConfig, path: LeaderPath) -> PathRun:
        """The follower on ``path`` from ``config.q0_deg`` (module docstring)."""
        W0, work0 = self._fresh
        self._fast.W[:] = W0
        self._fast.pointing.work[:] = work0
        K = path.t_s.size - 1
        q0 = self.robot.check_joints(np.radians(np.asarray(config.q0_deg, dtype=float)), "q0_deg")
        q0 = align(self.controller, q0, path.p_world_m[0])
        v = path.p_dot_control_world_m_s
        safe = run_safe_follower_fast(self._safe, q0, path.p_control_world_m[:K],
                                      None if v is None else v[:K], path.q_leader_rad[:K], None,
                                      path.p_world_m)
        clearance = np.empty(K + 1)
        clearance[:K] = safe.clearance_m
        last = joint_rows(self.collision, safe.q_rad[K:], path.q_leader_rad[K:])
        clearance[K] = fast_clearance(self._distances, last, False)[0][0]
        return PathRun(safe.angle_error_rad, safe.q_rad, safe.q_dot_rad_s, clearance, safe.status)

    def sight_line(self, run: PathRun, path: LeaderPath) -> SightLineRun:
        """The line of sight from the camera to the target at each of the run's samples."""
        rows = joint_rows(self.collision, run.q_rad, path.q_leader_rad)
        return self.sight.run(rows, path.p_world_m)

    def pedestal_clearance_m(self, run: PathRun, path: LeaderPath) -> np.ndarray | None:
        """(K+1,) the pedestal's least distance to the leader's or the follower's capsules
        (module docstring), m, signed; None without a pedestal."""
        if self._pedestal is None:
            return None
        rows = joint_rows(self.collision, run.q_rad, path.q_leader_rad)
        return fast_clearance(self._pedestal, rows, False)[0]

    def pointable(self, q0_deg: tuple[float, ...], points_world_m: np.ndarray, steps: int,
                  ) -> np.ndarray:
        """(N,) final angle error (rad) pointing at each static point from q0 for ``steps``
        cycles (the compiled batch of static starts, :func:`~stereotrack.fast.batch.run_batch`;
        the pointing law and its null-space goals, no avoidance)."""
        q0 = np.radians(np.asarray(q0_deg, dtype=float))
        Q0 = np.tile(q0, (points_world_m.shape[0], 1))
        fast = FastPointingController.from_reference(self.controller)
        return run_batch(fast, Q0, points_world_m, steps).angle_error_rad
