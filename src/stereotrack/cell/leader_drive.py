"""The operator drives the leader: the set-point through the dead-man, resolved on the leader's
joints, one RSI cycle at a time (the leader session's planner).

Per cycle of period T at the leader's joint estimate q (the session's q_hat) and server time t:

    v   = DeadMan(operator.sample(t))            (m/s, world; None: stop)
    dq  = ResolvedRateLeader(q).step(T, v) - q   (damped resolved rate with joint centring in
                                                  the null space, the workspace box, joints held
                                                  at their range, speed scaled: the simulator's
                                                  law, :mod:`stereotrack.teleop.leader`)

and the session passes q_cmd + dq through the leader's safety layer and watchdog into its RSI
answer (:class:`stereotrack.rsi.pc.session.FollowerSession` with this planner). A stop (None)
makes the session hold: the safety layer brakes every joint to rest within the acceleration
bound. An input device that fails is a stop, said once in the log, never an exception out of
the control loop (:class:`~stereotrack.cell.operator_input.InputLostError`).

A gap between two calls longer than ``HELD_AFTER_PERIODS`` T means the session held the leader
(its RSI began anew, a stale reading; its safety layer braked it): the dead-man's ramp starts
again from rest (:meth:`~stereotrack.cell.dead_man.DeadMan.from_rest`), so the leader regains
speed at the operator's acceleration, not at its joints' bound.
"""

from __future__ import annotations

import logging

import numpy as np

from stereotrack.cell.dead_man import DeadMan
from stereotrack.cell.operator_input import InputLostError, OperatorInput
from stereotrack.errors import StereotrackError

__all__ = ["LeaderDrive"]

log = logging.getLogger(__name__)

HELD_AFTER_PERIODS = 2.5
"""A gap between plan calls this many periods long: the leader was held (module docstring)."""


class LeaderDrive:
    """Args:
        leader: the leader robot (its base placed in the cell; camera frame tool0).
        operator: the operator input.
        period_s: the leader's RSI cycle.
        dead_man: the dead-man on the set-points (timeout, speed and acceleration limits).
        workspace_world_m: (lower, upper) corners of the box the tool is kept in.
        speed_fraction: share of the joint speed limits the resolved rate uses.
        t0_s: server time of the run's start (the operator's clock starts there).
    """

    def __init__(self, leader: object, operator: OperatorInput, period_s: float,
                 dead_man: DeadMan, *,
                 workspace_world_m: tuple[np.ndarray, np.ndarray] | None = None,
                 speed_fraction: float = 0.5, t0_s: float = 0.0) -> None:
        from stereotrack.teleop.leader import ResolvedRateLeader

        self.robot = leader
        self.period_s = float(period_s)
        self.operator = operator
        self.dead_man = dead_man
        self.t0_s = float(t0_s)
        self.lost: str | None = None
        """Why the input is gone, once it is."""
        q_home = 0.5 * (leader.lower_rad + leader.upper_rad)  # type: ignore[attr-defined]
        self._arm = ResolvedRateLeader(leader, q_home,  # type: ignore[arg-type]
                                       speed_limit_fraction=speed_fraction,
                                       workspace_world_m=workspace_world_m)
        self._t_last: float | None = None
        """The previous call's time [s]."""

    def plan(self, q_rad: np.ndarray, t_s: float) -> list[float] | None:
        """The joint step for this cycle, or None: hold (brake to rest)."""
        t = t_s - self.t0_s
        if self.lost is not None:
            return None
        if self._t_last is not None and t - self._t_last > HELD_AFTER_PERIODS * self.period_s:
            self.dead_man.from_rest()  # the session held the leader (module docstring)
        self._t_last = t
        try:
            sample = self.operator.sample(t)
        except InputLostError as exc:
            self.lost = str(exc)
            log.error("operator input lost: %s: the leader stops", exc)
            self.dead_man.stop(t, "input lost")
            return None
        v = self.dead_man.update(sample, t)
        if v is None:
            return None
        try:
            self._arm.reset(q_rad)
            state = self._arm.step(self.period_s, v)
        except (StereotrackError, np.linalg.LinAlgError, ArithmeticError) as exc:
            log.warning("leader drive: %s: holding", exc)
            return None
        return (state.q_rad - q_rad).tolist()

