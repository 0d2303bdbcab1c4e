"""The leader-follower cell simulator: leader motion -> measurement -> estimate -> follower.

The pipeline of one run (all times t_k = k T, k = 0..K):

1. the leader's end-effector reference r(t) (a scenario's :mod:`leader_motion`) and the
   leader arm tracking it (:mod:`leader_arm`): the true target p(t) and its velocity;
2. the measurement model (:mod:`measurement`): p delayed by ``delay_s`` plus noise;
3. the target estimate handed to the controller: ``none`` (the paper: the delayed measurement
   and P = 0), ``kalman`` (:class:`~stereotrack.estimation.LeaderEstimator`, a
   constant-jerk Kalman filter predicting across the delay; its velocity goes into P, eq 19),
   or ``exact`` (an oracle: the true p and p_dot, for reference runs);
4. the follower's closed loop (:mod:`follower`; with ``avoid``, its controller wrapped in
   :class:`~stereotrack.collision.SafePointingController`, fed the leader's joints each cycle),
   then the angle error against the true p and the clearance to the leader and the cell
   (:mod:`stereotrack.collision.clearance`, with avoidance or without).

With ``target`` vision or fused the target comes from the follower's own camera (with the
leader's joints and commanded motion for fused): what it sees depends on where the follower
points it, so that run goes cycle by cycle (:mod:`stereotrack.sim.image_target_run`). With
``leader_base_error`` the leader's measured point is the one its joints give on the believed
base (:mod:`stereotrack.sim.base_error`).

Steps 1-3 do not depend on the follower: with the ``none`` and ``exact`` estimates a second
thread computes them a block of samples ahead of the follower loop, and the clearance behind it
(:mod:`stereotrack.sim.pipeline`, the same numbers); the Kalman estimate takes the whole run
first.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from stereotrack.collision import (
    CollisionModel,
    SafePointingController,
    cell_collision_model,
    clearance_m,
)
from stereotrack.collision.clearance import joint_rows
from stereotrack.controller import PointingController
from stereotrack.errors import InvalidInputError, TargetAtCameraError, UnknownNameError
from stereotrack.objectives import LEVEL_ROLL_RAD, JointCentring, RollLock, StandOffBand
from stereotrack.robot import Robot
from stereotrack.sim.base_error import BaseError
from stereotrack.sim.cell import LEADER_HOME_DEG, Cell, paper_cell
from stereotrack.sim.follower import FollowerRun, run_follower
from stereotrack.sim.image_target_run import IMAGE_TARGETS, simulate_image_target
from stereotrack.sim.leader_arm import leader_loop
from stereotrack.sim.measurement import MeasurementModel, Measurements
from stereotrack.sim.pipeline import ClearanceBehind, LeaderAhead, Streams
from stereotrack.sim.run_summary import summarize
from stereotrack.sim.scenarios import (
    DEFAULT_STATIC_TARGET_M,
    ScenarioDefaults,
    leader_motion,
    scenario_defaults,
)
from stereotrack.sim.sim_config import SimConfig, SimResult
from stereotrack.sim.start import check_within_reach, default_q0_deg
from stereotrack.sim.target_estimates import ESTIMATORS, STREAMED_ESTIMATORS
from stereotrack.tasks import make_task

__all__ = [
    "ESTIMATORS",
    "MIN_START_DISTANCE_M",
    "SimConfig",
    "SimResult",
    "align",
    "angle_errors_rad",
    "default_q0_deg",
    "make_controller",
    "simulate",
    "summarize",
]

CLEARANCE_SAMPLE_S = 0.02
"""Clearance sampling interval of runs without avoidance (outside the crossing scenario)."""

MIN_START_DISTANCE_M = 1e-3
"""A static target closer than this to the start camera position is refused."""

log = logging.getLogger(__name__)


def make_controller(robot: Robot, config: SimConfig) -> PointingController:
    """The follower's controller for a configuration (objectives as configured)."""
    objectives: list = []
    if config.joint_centring_gain_per_s > 0:
        objectives.append(JointCentring(robot.lower_rad, robot.upper_rad,
                                        config.joint_centring_gain_per_s))
    if config.stand_off_m is not None:
        objectives.append(StandOffBand(*config.stand_off_m))
    if config.level_camera_gain_per_s > 0:
        objectives.append(RollLock(config.level_camera_gain_per_s, LEVEL_ROLL_RAD))
    objectives.extend(config.extra_objectives)
    return PointingController(
        robot, make_task(config.task), gain_per_s=config.gain_per_s, period_s=config.period_s,
        objectives=objectives, joint_weights=config.joint_weights,
        speed_limit_fraction=config.speed_limit_fraction,
    )


def angle_errors_rad(robot: Robot, q_rad: np.ndarray, p_world_m: np.ndarray) -> np.ndarray:
    """theta_k = angle(e3(q_k), p_k - x(q_k)) for each row; nan where p is at the camera."""
    K = q_rad.shape[0]
    z = np.empty((K, 3))
    e3 = np.empty((K, 3))
    for k in range(K):
        x, R = robot.camera_pose(q_rad[k])
        z[k] = p_world_m[k] - x
        e3[k] = R[:, 2]
    d = np.sqrt(np.einsum("ij,ij->i", z, z))
    cos = np.einsum("ij,ij->i", e3, z)
    sin = np.linalg.norm(np.cross(e3, z), axis=1)
    return np.where(d >= 1e-9, np.arctan2(sin, cos), math.nan)


def align(controller: PointingController, q0_rad: np.ndarray, p_world_m: np.ndarray,
          tolerance_rad: float = 1e-7, max_steps: int = 2000) -> np.ndarray:
    """Joints that point the camera at a static target (for runs that start aligned).

    Iterates eq 8 with the controller's task, objectives and limits, in 50 ms steps at a gain of
    10/s (each step halves the error) until the angle error is below ``tolerance_rad``.
    """
    fast = PointingController(
        controller.robot, controller.task, gain_per_s=10.0, period_s=0.05,
        objectives=controller.objectives, joint_weights=controller.joint_weights,
    )
    q = controller.robot.check_joints(q0_rad).copy()
    p = np.asarray(p_world_m, dtype=float)
    for _ in range(max_steps):
        step = fast.step_unchecked(q, p, None)
        q = step.q_next_rad
        if step.angle_error_rad < tolerance_rad:
            break
    return q


def _angle_errors(robot: Robot, q_rad: np.ndarray, p_world_m: np.ndarray) -> np.ndarray:
    """:func:`angle_errors_rad`, compiled where the robot's kinematics allow (tested equal)."""
    from stereotrack.fast.sim_loop import angle_errors_fast

    try:
        return angle_errors_fast(robot, q_rad, p_world_m)
    except InvalidInputError:
        return angle_errors_rad(robot, q_rad, p_world_m)


def clearance_function(collision: CollisionModel, q_leader: np.ndarray | None,
                       threads: bool = True) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """(q_rad, rows) -> the clearance at those samples of the follower's joints q_rad (the
    leader's from q_leader): compiled (:mod:`stereotrack.fast.distances`, tested against coal
    to 1e-9 m; one set of distances for every call, so its bounds carry from call to call;
    over numba's threads with ``threads``), or with Pinocchio + coal for geometry the compiled
    path lacks."""
    from stereotrack.fast.distances import FastCellDistances, fast_clearance

    def leader_rows(rows: np.ndarray) -> np.ndarray | None:
        return None if q_leader is None else q_leader[rows]

    try:
        fast = FastCellDistances(collision)
    except InvalidInputError:
        return lambda q, rows: clearance_m(collision, q[rows], leader_rows(rows))
    return lambda q, rows: fast_clearance(
        fast, joint_rows(collision, q[rows], leader_rows(rows)), threads)[0]


def simulate(
    config: SimConfig,
    cell: Cell | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> SimResult:
    """Run one scenario; see the module docstring. ``wall_time_s`` excludes the one-time
    compile (or cache load) of the compiled loop."""
    if not config.avoid:
        from stereotrack.fast.sim_loop import warm_follower_loop

        warm_follower_loop()
    started = time.perf_counter()
    defaults = scenario_defaults(config.scenario)
    if cell is None:
        cell = (paper_cell() if defaults.leader_base_m is None
                else paper_cell(leader_base_m=defaults.leader_base_m))
    duration = config.duration_s if config.duration_s is not None else defaults.duration_s
    K = max(int(round(duration / config.period_s)), 1)
    t = np.arange(K + 1) * config.period_s
    follower = cell.follower
    q0_deg = config.q0_deg if config.q0_deg is not None else default_q0_deg(follower, defaults)
    q0 = follower.check_joints(np.radians(np.asarray(q0_deg, dtype=float)), "q0_deg")

    worker = ThreadPoolExecutor(1, thread_name_prefix="stereotrack-sim")
    try:
        return _run(config, cell, defaults, K, t, q0, started, worker, progress)
    finally:
        worker.shutdown(wait=True, cancel_futures=True)


def _run(config: SimConfig, cell: Cell, defaults: ScenarioDefaults, K: int, t: np.ndarray,
         q0: np.ndarray, started: float, worker: ThreadPoolExecutor,
         progress: Callable[[int, int], None] | None) -> SimResult:
    """simulate's stages; the leader ahead of the follower on ``worker`` where the estimate
    streams (:mod:`stereotrack.sim.pipeline`), else the whole leader first."""
    follower = cell.follower
    q_leader = None
    ahead = None
    r_dot_ref = None
    images = config.target in IMAGE_TARGETS
    measurement = MeasurementModel(config.delay_s, config.noise_m, config.seed)
    if defaults.uses_leader_arm and (config.target_m is None or defaults.target_m is not None):
        leader = cell.leader
        q_home = np.radians(LEADER_HOME_DEG if config.leader_q0_deg is None
                            else np.asarray(config.leader_q0_deg, dtype=float))
        r0 = leader.camera_pose(q_home)[0]
        r, r_dot = leader_motion(config.scenario, r0, config.seed, config.leader_speed_m_s,
                                 config.leader_box_half_m).sample(t)
        r_dot_ref = r_dot
        ahead = LeaderAhead(worker, leader_loop(leader, q_home, t, r, r_dot), t,
                            measurement if defaults.target_m is None else None)
        p_true, v_true, q_leader = ahead.p_world_m, ahead.v_world_m_s, ahead.q_rad
        if config.estimator not in STREAMED_ESTIMATORS or images or any(
                config.leader_base_error):
            ahead.ready()
    if q_leader is None or defaults.target_m is not None:
        target = config.target_m if config.target_m is not None else (
            defaults.target_m if defaults.target_m is not None else DEFAULT_STATIC_TARGET_M)
        target_arr = np.asarray(target, dtype=float)
        if target_arr.shape != (3,) or not np.all(np.isfinite(target_arr)):
            raise InvalidInputError("target_m", "3 finite coordinates", f"{target_arr.tolist()}")
        check_within_reach(follower, target_arr)
        distance = float(np.linalg.norm(target_arr - follower.camera_pose(q0)[0]))
        if distance < MIN_START_DISTANCE_M:
            raise TargetAtCameraError(distance, MIN_START_DISTANCE_M)
        p_true = np.tile(target_arr, (K + 1, 1))
        v_true = np.zeros((K + 1, 3))
    if ahead is not None and ahead.measurements is not None:
        meas = ahead.measurements
    else:
        meas = measurement.measure(t, p_true)
    if images and (q_leader is None or defaults.target_m is not None):
        raise InvalidInputError("target", "the leader's point (the approach or tracking "
                                "scenario) for vision or fused", f"{config.scenario}")
    if any(config.leader_base_error) and not images and q_leader is not None:
        mm, deg = config.leader_base_error
        base = BaseError(mm * 1e-3, deg, cell.leader.T_world_base[:3, 3])
        meas = Measurements(base.believed_points(meas.p_world_m), meas.t_measured_s)
    # none and exact pass the arrays through, still filling in; kalman waited for them above
    p_ctrl, v_ctrl = (ESTIMATORS["none"] if images else ESTIMATORS[config.estimator])(
        t, meas, p_true, v_true, config)

    def all_rows() -> None:
        if ahead is not None:
            ahead.ready()

    controller = make_controller(follower, config)
    if defaults.start_aligned:
        if ahead is not None:
            ahead.ready(1)
        q0 = align(controller, q0, p_true[0])
    try:  # capsules exist for the KR 16-2's links; another arm has no clearance without avoid
        collision = cell_collision_model(follower, cell.leader, cell.collision)
    except UnknownNameError:
        if config.avoid:
            raise
        collision = None
    if config.avoid:
        leader_rows = None if q_leader is None else iter(q_leader[:K])
        controller = SafePointingController(
            controller, collision,
            leader_source=None if leader_rows is None else leader_rows.__next__)
    p_dot_ctrl = None if v_ctrl is None else v_ctrl[:K]
    clearance = theta = None
    behind = None
    fast_controller = None
    # every cycle where clearance is the point (avoidance on, the crossing scenario);
    # elsewhere every ~20 ms, the rows between left nan
    stride = (1 if config.avoid or config.scenario == "crossing"
              else max(1, int(round(CLEARANCE_SAMPLE_S / config.period_s))))
    rows = np.arange(0, K + 1, stride)
    if rows[-1] != K:
        rows = np.append(rows, K)
    if images:
        return _image_result(config, cell, controller, q0, t, q_leader, meas, r_dot_ref,
                             p_true, collision, rows, started, progress)
    if config.avoid and controller.compiled:  # the compiled safe loop (tested equal)
        from stereotrack.fast.sim_loop import run_safe_follower_fast

        safe = run_safe_follower_fast(controller, q0, p_ctrl[:K], p_dot_ctrl,
                                      None if q_leader is None else q_leader[:K], progress,
                                      p_true, _streams(ahead, None))
        run = FollowerRun(safe.q_rad, safe.q_dot_rad_s, safe.error, safe.status)
        theta = safe.angle_error_rad
        clearance = np.empty(K + 1)
        clearance[:K] = safe.clearance_m
        clearance[K] = clearance_function(collision, q_leader)(run.q_rad, np.array([K]))[0]
    elif config.avoid:
        all_rows()
        run = run_follower(controller, q0, p_ctrl[:K], p_dot_ctrl, progress)
    else:  # the compiled loop: the same cycle as run_follower (tested to 1e-9), ~50x faster
        from stereotrack.fast.controller import FastPointingController
        from stereotrack.fast.follower import run_follower_fast
        from stereotrack.fast.sim_loop import run_follower_with_angles_fast

        fast_controller = FastPointingController.from_reference(controller)
        both = None
        if fast_controller.compiled:
            if ahead is not None and collision is not None:
                # numba's thread pool is not for two threads at once: the worker's own loop
                behind = ClearanceBehind(worker, rows,
                                         clearance_function(collision, q_leader, threads=False),
                                         K + 1)
            both = run_follower_with_angles_fast(controller, q0, p_ctrl[:K], p_dot_ctrl, p_true,
                                                 progress, _streams(ahead, behind))
        else:
            log.warning("the compiled path cannot take this run (%s): it runs on the "
                        "reference path", fast_controller.fallback_reason)
        if both is None:
            all_rows()
            fast = run_follower_fast(fast_controller, q0, p_ctrl[:K], p_dot_ctrl, progress)
        else:
            fast, theta = both
        run = FollowerRun(fast.q_rad, fast.q_dot_rad_s, fast.error, fast.status)
    all_rows()
    if theta is None:
        theta = _angle_errors(follower, run.q_rad, p_true)
    if collision is not None and clearance is None:
        if behind is not None:
            clearance = behind.result()
        else:
            clearance = np.full(K + 1, np.nan)
            clearance[rows] = clearance_function(collision, q_leader)(run.q_rad, rows)
    return SimResult(config, t, run.q_rad, run.q_dot_rad_s, run.error, run.status, p_true,
                     meas.p_world_m[:K], theta, q_leader, follower.speed_limit_rad_s,
                     time.perf_counter() - started, clearance,
                     compiled=(bool(config.avoid and controller.compiled) if fast_controller is None
                               else fast_controller.compiled),
                     follower_lower_rad=follower.lower_rad, follower_upper_rad=follower.upper_rad,
                     follower_name=follower.name)


def _streams(ahead: LeaderAhead | None, behind: ClearanceBehind | None) -> Streams | None:
    return None if ahead is None else Streams(ahead, behind)


def _image_result(config: SimConfig, cell: Cell, controller: PointingController, q0: np.ndarray,
                  t: np.ndarray, q_leader: np.ndarray, meas: Measurements,
                  r_dot: np.ndarray | None, p_true: np.ndarray,
                  collision: CollisionModel | None, rows: np.ndarray, started: float,
                  progress: Callable[[int, int], None] | None) -> SimResult:
    """The run with the target from the camera (:mod:`stereotrack.sim.image_target_run`)."""
    if config.avoid:
        raise InvalidInputError("avoid", f"off with target {config.target}", "on")
    follower = cell.follower
    image = simulate_image_target(config, controller, cell.leader, q0, t, q_leader, meas,
                                  r_dot, progress)
    run = image.follower
    clearance = None
    if collision is not None:
        clearance = np.full(t.size, np.nan)
        clearance[rows] = clearance_function(collision, q_leader)(run.q_rad, rows)
    return SimResult(config, t, run.q_rad, run.q_dot_rad_s, run.error, run.status, p_true,
                     meas.p_world_m[:-1], _angle_errors(follower, run.q_rad, p_true), q_leader,
                     follower.speed_limit_rad_s, time.perf_counter() - started, clearance,
                     follower_lower_rad=follower.lower_rad,
                     follower_upper_rad=follower.upper_rad, follower_name=follower.name,
                     image=image)
