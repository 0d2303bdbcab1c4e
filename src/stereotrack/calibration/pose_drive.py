"""The leader driven through the calibration's planned poses, one RSI cycle at a time (the leader
session's :class:`~stereotrack.rsi.pc.session_types.Planner`).

Leg j starts at the first cycle after :meth:`PoseDrive.release` (the leader's last command
q_0) and follows the minimum-jerk joint path to the planned q_j, on the robot's clock (cycle k
of the leg at t = k T, whenever its datagram arrives: the arrival's jitter is not motion):

    q_ref(t) = q_0 + (q_j - q_0) s(t / T_j),   s(x) = 10 x^3 - 15 x^4 + 6 x^5,
    T_j = max(max_i 1.875 |dq_i| / (f v_max,i),  max_i sqrt(5.78 |dq_i| / (f a_max,i)),  0.3 s)

(peak speed 1.875 |dq| / T and peak acceleration 5.77 |dq| / T^2 of the path at the share f of
the safety layer's speed and acceleration bounds). The answer to cycle k carries the step
q_ref((k + 1) T) - q_cmd from the leader's last command q_cmd (the session's safety layer), which
clamps it as every command; once the leg's time is over and the command stands on q_j (within
``ARRIVED_RAD``) the drive holds (the safety layer keeps the leader at rest) until the next
release. A command short of q_j at the leg's end (steps the robot did not take: a rollback after
its Delay rose, a clamp) starts the leg again from where the command is: the pictures are taken
at the planned poses, never where a leg happened to stop. After ``MAX_STUCK_LEGS`` legs in a row
that did not bring the command nearer (to within ``PROGRESS`` of the nearest it had been: a
command the safety layer keeps from the pose, its joint range, its correction window), or
``MAX_LEGS`` legs in all, the drive gives up on the pose: :attr:`PoseDrive.short_of_pose` says
how far, and the coordinator stops the drive with that cause. Legs that each get nearer (a loaded
PC whose late answers roll steps back) go on.

With a ``dead_man`` (the real cell), every cycle first asks the operator's input through it
(:class:`~stereotrack.cell.dead_man.DeadMan`: the enabling button held, fresh samples); on a
stop the leader holds (the safety layer brakes it to rest) and the leg starts again from where
it stopped once the input is back. The operator's velocity set-point itself is not used.

The follower's side of the plan, read by its target and its controller: the aim offset of the
current pose, blended along the leg by s (:meth:`PoseDrive.aim_offset_m`), and the follower's
planned joints of the current pose (:attr:`PoseDrive.follower_goal_rad`, the null-space goal).
"""

from __future__ import annotations

import logging
import math
import threading
from typing import Any

import numpy as np

from stereotrack.cell.operator_input import InputLostError
from stereotrack.errors import InvalidInputError

__all__ = ["PoseDrive", "smooth_step"]

log = logging.getLogger(__name__)

_MIN_LEG_S = 0.3
ARRIVED_RAD = 1e-6
"""The command stands on the pose: every joint within this of it."""
MAX_STUCK_LEGS = 5
"""Legs in a row that did not bring the command nearer the pose, before the drive gives up."""
MAX_LEGS = 50
"""Legs again to one pose in all, before the drive gives up (module docstring)."""
PROGRESS = 0.9
"""A leg brought the command nearer: its distance to the pose below this share of the best."""


def smooth_step(x: float) -> float:
    """s(x) of the module docstring, clipped to [0, 1]."""
    x = min(max(x, 0.0), 1.0)
    return x * x * x * (10.0 - 15.0 * x + 6.0 * x * x)


class PoseDrive:
    """Args:
        leader: the leader robot (its joint ranges and speed limits).
        period_s: the leader's RSI cycle.
        q_leader_rad: (n_poses, n) the planned leader joints.
        q_follower_rad: (n_poses, m) the planned follower joints (the null-space goals).
        aim_offsets_m: (n_poses, 3) the follower's aim point less the marker's centre, world.
        speed_fraction: f of the module docstring, in (0, 1].
        speed_limit_rad_s, accel_limit_rad_s2: the safety layer's bounds (rad/s, rad/s^2).
        operator, dead_man: the real cell's enabling input (both or neither).
    """

    def __init__(self, leader: Any, period_s: float, q_leader_rad: np.ndarray,
                 q_follower_rad: np.ndarray, aim_offsets_m: np.ndarray, *,
                 speed_limit_rad_s: np.ndarray, accel_limit_rad_s2: np.ndarray,
                 speed_fraction: float = 0.8, operator: Any = None,
                 dead_man: Any = None) -> None:
        self.robot = leader
        self.period_s = float(period_s)
        self.poses_q = np.asarray(q_leader_rad, dtype=float)
        self.goals_q = np.asarray(q_follower_rad, dtype=float)
        self.offsets = np.asarray(aim_offsets_m, dtype=float)
        n = len(self.poses_q)
        if n == 0 or self.goals_q.shape[0] != n or self.offsets.shape != (n, 3):
            raise InvalidInputError("planned poses", "leader joints, follower joints and aim "
                                    "offsets for each pose", f"{self.poses_q.shape}, "
                                    f"{self.goals_q.shape}, {self.offsets.shape}")
        if not (math.isfinite(speed_fraction) and 0.0 < speed_fraction <= 1.0):
            raise InvalidInputError("speed_fraction", "a share in (0, 1]", f"{speed_fraction}")
        if (operator is None) != (dead_man is None):
            raise InvalidInputError("dead_man", "an operator input with its dead-man (or "
                                    "neither)", "one of them")
        self.v_rad_s = speed_fraction * np.asarray(speed_limit_rad_s, dtype=float)
        self.a_rad_s2 = speed_fraction * np.asarray(accel_limit_rad_s2, dtype=float)
        self.operator = operator
        self.dead_man = dead_man
        self.session: Any = None
        """The leader's session (its safety layer's command is the step's origin)."""
        self.lost: str | None = None
        self.follower_goal_rad = self.goals_q[0].copy()
        self._lock = threading.Lock()
        self._index = -1
        self._released = False
        self._t0: float | None = None
        self._q0: np.ndarray | None = None
        self._T = 0.0
        self._k = 0
        self._offset_from = np.zeros(3)
        self._offset_now = np.zeros(3)
        self._t_end: float | None = None
        self._path_over = False
        self._legs = 0
        self._stuck = 0
        self._best_short = math.inf
        self.short_of_pose: tuple[int, float] | None = None
        """(pose, largest joint distance [deg]) of a pose the command did not reach."""

    # -- the coordinator's side (another thread) -----------------------------------------------
    @property
    def index(self) -> int:
        """The pose being driven to (or held at); -1 before the first release."""
        return self._index

    def release(self, index: int) -> None:
        """Drive to pose ``index`` from where the leader is."""
        with self._lock:
            self._index = int(index)
            self._released = True
            self._t0 = None
            self._t_end = None
            self._path_over = False
            self._legs = self._stuck = 0
            self._best_short = math.inf
            self.follower_goal_rad = self.goals_q[self._index].copy()

    def arrived_at_s(self) -> float | None:
        """Server time at which the current leg's path ended (None: still on it)."""
        return self._t_end

    def aim_offset_m(self) -> np.ndarray:
        """The follower's aim offset now (module docstring; zero before the first leg)."""
        return self._offset_now

    # -- the session's side ----------------------------------------------------------------------
    def plan(self, q_rad: np.ndarray, t_s: float) -> list[float] | None:
        """The joint step for the next answer, or None: hold (module docstring)."""
        if self.dead_man is not None and not self._enabled(t_s):
            with self._lock:
                if self._t_end is None and self._t0 is not None:
                    self._released, self._t0 = True, None  # the leg again, from where it stops
            return None
        with self._lock:
            j = self._index
            if j < 0 or self._t_end is not None:
                return None
            q_cmd = self._command(q_rad)
            if self._path_over:  # the last step went out: did the command reach the pose?
                self._path_over = False
                short = float(np.max(np.abs(self.poses_q[j] - q_cmd)))
                if short < PROGRESS * self._best_short:
                    self._best_short, self._stuck = short, 0
                else:
                    self._stuck += 1
                if (short <= ARRIVED_RAD or self._stuck >= MAX_STUCK_LEGS
                        or self._legs >= MAX_LEGS):
                    if short > ARRIVED_RAD:
                        self.short_of_pose = (j, math.degrees(short))
                    self._t_end = t_s
                    return None
                self._legs += 1
                self._released = True  # short of it: the leg again, from here
            if self._released:
                self._released = False
                self._t0, self._q0, self._k = t_s, q_cmd.copy(), 0
                self._T = self._leg_time(self.poses_q[j] - q_cmd)
                self._offset_from = self._offset_now
                log.info("calibration pose %d: leg of %.2f s", j, self._T)
            self._k += 1
            x = self._k * self.period_s / self._T
            s = smooth_step(x)
            if x >= 1.0:
                self._path_over = True
            # replaced whole: the follower's thread reads one offset or the next
            self._offset_now = self._offset_from + s * (self.offsets[j] - self._offset_from)
            q_ref = self._q0 + (self.poses_q[j] - self._q0) * s  # type: ignore[operator]
            return (q_ref - q_cmd).tolist()

    def _command(self, q_rad: np.ndarray) -> np.ndarray:
        safety = None if self.session is None else self.session.safety
        return (np.asarray(safety.q_command_list) if safety is not None
                else np.asarray(q_rad, dtype=float))

    def _leg_time(self, dq: np.ndarray) -> float:
        a = np.abs(dq)
        return max(float(np.max(1.875 * a / self.v_rad_s)),
                   float(np.max(np.sqrt(5.78 * a / self.a_rad_s2))), _MIN_LEG_S)

    def _enabled(self, t_s: float) -> bool:
        if self.lost is not None:
            return False
        try:
            sample = self.operator.sample(t_s)
        except InputLostError as exc:
            self.lost = str(exc)
            log.error("operator input lost: %s: the leader stops", exc)
            self.dead_man.stop(t_s, "input lost")
            return False
        return self.dead_man.update(sample, t_s) is not None
