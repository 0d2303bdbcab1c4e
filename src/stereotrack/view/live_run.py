"""The cell advanced one control period at a time, for the live viewer and teleoperation.

The same pipeline as the batch simulator (:mod:`stereotrack.sim.simulator`), in steps, so an
operator can drive the leader while it runs. At t_k = k T:

1. the target p_k is the leader's end effector (:class:`~stereotrack.teleop.ResolvedRateLeader`
   driven by an input device's velocity, or tracking the scenario's reference r(t) when there
   is no device), or the scenario's fixed point (``static``); its velocity p_dot_k is the one
   the leader moves with over [t_k, t_{k+1}] (as in the batch simulator);
2. the controller sees p_k delayed by ``delay_s`` (whole periods) plus noise, or the estimate
   of the configured estimator (``none``, ``exact``, ``kalman``: the leader estimator fed
   measurement by measurement);
3. one step of the follower's controller (eq 8, ``PointingController``), clipped to the
   robot's speed and range limits, q_{k+1} = q_k + q_dot_k T.

:meth:`LiveRun.step` returns the :class:`ViewFrame` of t_k (before the step). The scenario
gives the start (``tracking`` starts aligned, ``approach`` far off); ``duration_s`` None runs
until stopped (a reference motion is then sampled for ``REFERENCE_HORIZON_S`` and held at its
last point).
"""

from __future__ import annotations

from collections import deque

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.sim.cell import LEADER_HOME_DEG, Cell
from stereotrack.sim.scenarios import DEFAULT_STATIC_TARGET_M, leader_motion, scenario_defaults
from stereotrack.sim.simulator import (
    SimConfig,
    align,
    default_q0_deg,
    make_controller,
)
from stereotrack.sim.target_estimates import KALMAN_MODEL
from stereotrack.teleop.device import InputDevice
from stereotrack.teleop.leader import ResolvedRateLeader
from stereotrack.view.frame import FrameBuilder, ViewFrame

__all__ = ["LIVE_ESTIMATORS", "REFERENCE_HORIZON_S", "LiveRun", "default_workspace"]

LIVE_ESTIMATORS = ("none", "exact", "kalman")
REFERENCE_HORIZON_S = 600.0
WORKSPACE_HALF_M = (0.5, 0.8, 0.5)
"""Half-sizes of the box about the leader's home end-effector position it may be driven in."""


def default_workspace(cell: Cell) -> tuple[np.ndarray, np.ndarray]:
    """The teleoperation box: ``WORKSPACE_HALF_M`` about the leader's home end effector."""
    home = cell.leader.camera_pose(np.radians(LEADER_HOME_DEG))[0]
    half = np.asarray(WORKSPACE_HALF_M)
    return home - half, home + half


class LiveRun:
    """One scenario of the cell, stepped (see module docstring).

    Args:
        cell: the robots.
        config: the simulator's settings (task, gain, period, delay, noise, estimator, ...).
        device: the operator's input; None follows the scenario's own leader motion.
        workspace_world_m: the box the leader's end effector is kept in (teleoperation).
    """

    def __init__(self, cell: Cell, config: SimConfig, device: InputDevice | None = None,
                 workspace_world_m: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        if config.estimator not in LIVE_ESTIMATORS:
            raise InvalidInputError("estimator", f"one of {', '.join(LIVE_ESTIMATORS)} for a "
                                    "live run", repr(config.estimator))
        self.cell = cell
        self.config = config
        self.device = device
        self.period_s = config.period_s
        defaults = scenario_defaults(config.scenario)
        self.duration_s = config.duration_s if config.duration_s is not None else (
            None if device is not None else defaults.duration_s)
        self._static = not defaults.uses_leader_arm or config.target_m is not None
        if self._static and device is not None:
            raise InvalidInputError("scenario", "a scenario with the leader arm (approach, "
                                    "tracking) to teleoperate", repr(config.scenario))
        follower = cell.follower
        q0_deg = (config.q0_deg if config.q0_deg is not None
                  else default_q0_deg(follower, defaults))
        self._q0 = follower.check_joints(np.radians(np.asarray(q0_deg, dtype=float)), "q0_deg")
        self._q_leader_home = np.radians(LEADER_HOME_DEG)
        self._p_static = np.asarray(config.target_m if config.target_m is not None
                                    else DEFAULT_STATIC_TARGET_M, dtype=float)
        self.controller = make_controller(follower, config)
        self._start_aligned = defaults.start_aligned
        self._leader = ResolvedRateLeader(
            cell.leader, self._q_leader_home,
            workspace_world_m=(workspace_world_m if workspace_world_m is not None
                               else default_workspace(cell)) if device is not None else None)
        self._reference = None
        if not self._static and device is None:
            horizon = self.duration_s if self.duration_s is not None else REFERENCE_HORIZON_S
            t = np.arange(int(round(horizon / self.period_s)) + 1) * self.period_s
            r0 = self._leader.state.p_world_m
            self._reference = leader_motion(config.scenario, r0, config.seed,
                                            config.leader_speed_m_s).sample(t)
        self._n_frames = (None if self.duration_s is None
                          else max(int(round(self.duration_s / self.period_s)), 1) + 1)
        self._builder = FrameBuilder(follower)
        self._delay_steps = int(round(config.delay_s / self.period_s))
        self.reset()

    @property
    def finished(self) -> bool:
        """True after the K + 1 frames t_0 .. t_K, K = round(duration / T), as in a batch run."""
        return self._n_frames is not None and self._k >= self._n_frames

    @property
    def t_s(self) -> float:
        return self._k * self.period_s

    def reset(self) -> None:
        """Back to the scenario's start."""
        self._k = 0
        leader = self._leader.reset(self._q_leader_home)
        p0 = self._p_static if self._static else leader.p_world_m
        self._q = align(self.controller, self._q0, p0) if self._start_aligned else self._q0.copy()
        self._history: deque[np.ndarray] = deque(maxlen=self._delay_steps + 1)
        self._rng = np.random.default_rng(self.config.seed)
        self._estimator = None
        if self.config.estimator == "kalman":
            from stereotrack.estimation import LeaderEstimator

            self._estimator = LeaderEstimator(
                KALMAN_MODEL, measurement_noise_m=max(self.config.noise_m, 1e-4),
                delay_s=self.config.delay_s)
        self._builder.reset()

    def _advance_leader(self, t: float) -> None:
        if self.device is not None:
            self._leader.step(self.period_s, self.device.velocity_world_m_s(t))
        elif self._reference is not None:
            r, r_dot = self._reference
            k = min(self._k, r.shape[0] - 1)
            held = self._k >= r.shape[0]  # past the horizon: hold the last point
            self._leader.step(self.period_s, None if held else r_dot[k], r[k])

    def step(self) -> ViewFrame:
        """The frame of t_k, then one period of leader and follower."""
        t = self.t_s
        T = self.period_s
        leader = self._leader.state  # at t_k
        self._advance_leader(t)  # to t_{k+1}; its velocity over [t_k, t_{k+1}] is p_dot(t_k)
        p, v = ((self._p_static, np.zeros(3)) if self._static
                else (leader.p_world_m, self._leader.state.v_world_m_s))
        # what the controller sees: p delayed by whole periods, plus noise
        self._history.append(p.copy())
        p_meas = self._history[0].copy()
        if self.config.noise_m > 0:
            p_meas += self._rng.normal(scale=self.config.noise_m, size=3)
        p_dot = None
        if self.config.estimator == "exact":
            p_meas, p_dot = p, v
        elif self._estimator is not None:
            self._estimator.update(t - self._delay_steps * T, p_meas)
            estimate = self._estimator.predict(t)
            if estimate is not None:
                p_meas, p_dot = estimate.p_world_m, estimate.v_world_m_s
        q = self._q
        robot = self.cell.follower
        step = self.controller.step_unchecked(q, p_meas, p_dot)
        q_dot = np.clip(step.q_dot_rad_s, -robot.speed_limit_rad_s, robot.speed_limit_rad_s)
        frame = self._builder.frame(t, q, p, leader.q_rad, q_dot_rad_s=q_dot,
                                    leader_velocity_world_m_s=v, status=step.status.value,
                                    p_seen_world_m=p_meas)
        self._q = np.clip(q + q_dot * T, robot.lower_rad, robot.upper_rad)
        self._k += 1
        return frame
