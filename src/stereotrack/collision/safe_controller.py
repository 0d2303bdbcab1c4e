"""The pointing controller with collision avoidance: null-space repulsion and a priority switch.

:class:`SafePointingController` wraps a :class:`~stereotrack.controller.PointingController`
(same task, gain, period, objectives, weights, damping and limits) and has its interface
(``step`` / ``step_unchecked`` -> ``ControlStep``). Each cycle it measures every collision pair
(:mod:`distances`), and with the pairs closer than the influence distance (:mod:`repulsion`):

1. No pair near and every joint-range weight 1: the wrapped controller's step, unchanged.
2. Task first (the paper's closing remark: weighting and null-space control). Eq 8 with the
   joint weights W = W_0 diag(w(q)) (:mod:`joint_range_weighting`) and the repulsive velocity
   added to the null-space force:

       q_dot = J+ r + (I - J+ Jt) (F + F_rep),      r = -Kp Psi - P

   with the wrapped controller's joint-range holding and speed scaling. The pointing task is
   not disturbed at all (Jt q_dot = r). If every damper bound Jd_i q_dot + d_obs_i >= b(d_i)
   holds, this is the command (mode ``NULL_SPACE``).
3. Priority switch (mode ``AVOIDANCE_PRIMARY``): when the task-first command breaks a damper
   bound (the pointing motion itself drives into an obstacle, or the obstacle comes faster
   than the repulsion opens the gap), the bounds go first and the pointing task gets what they
   leave. In the weighted coordinates u = W^1/2 q_dot (q_dot = D u, D = W^-1/2):

       minimize    |Jt D u - r|^2 + mu |u - D^-1 (F + F_rep)|^2
       subject to  Jd_i D u + d_obs_i >= b(d_i)        every pair near (soft, weight rho = 1e6)
                   max(lo_i, -v_i) <= D_i u_i <= min(hi_i, v_i)     range and speed (hard)

   solved exactly (:mod:`bounded_least_squares`). The task is met (to O(mu)) wherever the
   bounds leave it the directions it needs, and in the least-squares sense where they do not:
   the pointing error grows smoothly instead of the joint speeds blowing up (mu = 1e-3 acts as
   a damping). The range and speed limits are bounds here, not a scaling of the command, which
   would slow the escape. Bounds that cannot all be met (the follower cornered) are met in the
   least-squares sense. As soon as the task-first command keeps every bound again, the task is
   primary again: the pointing error recovers at the task's own rate (Kp). Since b(d) is -inf
   at the influence distance, a bound starts to bind gradually and the command changes
   continuously at the switch (up to O(mu)).

The leader's joints come from ``leader_source`` (called once per cycle) or from
:meth:`observe_leader`; its joint speeds are their backward difference over the period (zero
on the first cycle) unless given. A sample from ``leader_source`` that is not n finite values
is not used: the last valid joints stand in, at rest, for up to ``leader_stale_s`` (a warning is
logged once per such episode, ``invalid_leader_samples`` counts them); beyond it, or before
the first valid sample, the follower holds still with status ``OBSTACLE_UNKNOWN``: it cannot
avoid what it cannot locate. (``observe_leader`` rejects such input with an error instead.)

Degenerate cases: a pair touching or overlapping (d <= ``CONTACT_M``, 1 um; a start in
contact, say) has a positive bound b: the follower is pushed out along the contact normal with
avoidance primary, a warning is logged once per contact, and ``last.in_contact`` is set.
Without a line of sight or with the task undefined, the wrapped controller holds still; here
the follower still avoids (no task rows, no objectives) and holds still if nothing is near.
When the follower is cornered (joint ranges, speed limits, obstacles on both sides) the bounds
are kept in the least-squares sense only: best effort, not a guarantee, and
``last.bound_violation_m_s`` says by how much they were missed.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import numpy as np

from stereotrack.collision.avoidance_info import AvoidanceInfo, AvoidanceMode
from stereotrack.collision.bounded_least_squares import solve_bounded_least_squares
from stereotrack.collision.distances import CONTACT_M, CellDistances, PairDistance
from stereotrack.collision.joint_range_weighting import JointRangeWeighting
from stereotrack.collision.model import CollisionModel
from stereotrack.collision.repulsion import (
    AvoidanceSettings,
    damper_bound_m_s,
    repulsive_velocity,
)
from stereotrack.controller import (
    ControlStatus,
    ControlStep,
    PointingController,
)
from stereotrack.controller_wrapper import ControllerWrapper
from stereotrack.errors import InvalidInputError, StereotrackError, TargetAtCameraError
from stereotrack.line_of_sight import line_of_sight
from stereotrack.pseudoinverse import weighted_pseudoinverse
from stereotrack.tasks.base import pointing_angle_rad

__all__ = ["AvoidanceInfo", "AvoidanceMode", "SafePointingController"]

log = logging.getLogger(__name__)


class SafePointingController(ControllerWrapper):
    """A PointingController that keeps the follower clear of the leader and the cell.

    Args:
        pointing: the controller to wrap (task, gains, objectives, weights, limits).
        collision: the cell's collision model (its follower must be ``pointing.robot``'s
            kinematics at the same base pose).
        settings: influence and safety distances, speeds (:class:`AvoidanceSettings`).
        range_weighting_gain: gain of the joint-range weighting (0: off).
        leader_source: called once per cycle for the leader's joints (rad); None: use
            :meth:`observe_leader` (or the collision model's rest pose if never called).
        leader_stale_s: how long the last valid leader joints stand in for invalid samples
            from ``leader_source`` before the follower holds still (module docstring).
        task_regularization: mu of the switched solve (see :mod:`bounded_least_squares`).
        bound_softness: 1/rho, the softness of the damper bounds in the switched solve.
        compiled: run the cycle compiled (:mod:`stereotrack.fast.safe_cycle`, tested equal to
            the code below, which stays the specification and runs where the compiled path
            does not cover the settings); False: always this module's code.
    """

    def __init__(
        self,
        pointing: PointingController,
        collision: CollisionModel,
        settings: AvoidanceSettings | None = None,
        *,
        range_weighting_gain: float = 1.0,
        leader_source: Callable[[], np.ndarray] | None = None,
        leader_stale_s: float = 0.1,
        task_regularization: float = 1e-3,
        bound_softness: float = 1e-6,
        compiled: bool = True,
    ) -> None:
        robot = pointing.robot
        if collision.n_follower != robot.n_joints:
            raise InvalidInputError("collision", f"a model with a {robot.n_joints}-joint follower",
                                    f"{collision.n_follower} joints")
        self.pointing = self.inner = pointing
        self.collision = collision
        self.settings = settings or AvoidanceSettings()
        self.range_weighting = JointRangeWeighting(robot.lower_rad, robot.upper_rad,
                                                   range_weighting_gain)
        self.leader_source = leader_source
        if not (np.isfinite(leader_stale_s) and leader_stale_s >= 0):
            raise InvalidInputError("leader_stale_s", "a finite time >= 0 s", f"{leader_stale_s}")
        self.leader_stale_s = float(leader_stale_s)
        if not (task_regularization > 0 and bound_softness > 0):
            raise InvalidInputError("task_regularization, bound_softness", "positive values",
                                    f"{task_regularization}, {bound_softness}")
        self.task_regularization = float(task_regularization)
        self.bound_softness = float(bound_softness)
        self.distances = CellDistances(collision)
        self._lower = robot.lower_rad + pointing.joint_margin_rad
        self._upper = robot.upper_rad - pointing.joint_margin_rad
        self._w0 = np.asarray(pointing.joint_weights, dtype=float)
        self.reset()
        self._compiled = None
        self._want_compiled = bool(compiled)

    def _compile(self):  # noqa: ANN202 (stereotrack.fast is imported on demand)
        """The compiled cycle, built (and compiled or loaded) on first use; None: reference."""
        if self._want_compiled and self._compiled is None:
            self._want_compiled = False
            from stereotrack.fast.safe_controller import CompiledSafeCycle

            try:
                self._compiled = CompiledSafeCycle(self)
            except InvalidInputError as exc:
                log.info("compiled safe cycle unavailable, using the reference: %s", exc)
        return self._compiled

    @property
    def compiled(self) -> bool:
        """True when the compiled kernel runs the cycle (built here on first use)."""
        return self._compile() is not None

    # -- state (the wrapped controller's settings: ControllerWrapper) -------------------------
    def reset(self) -> None:
        """Forget the leader's last joints and the contacts seen (start of a run)."""
        self._q_leader: np.ndarray | None = None
        self._q_dot_leader = np.zeros(self.collision.n_leader)
        self._invalid_leader_run = 0
        self.invalid_leader_samples = 0
        self._contact_pairs: set[int] = set()
        self.last = AvoidanceInfo(AvoidanceMode.FREE, float("inf"), ("", ""), 0, 0, 0.0, False)

    def observe_leader(self, q_leader_rad: np.ndarray,
                       q_dot_leader_rad_s: np.ndarray | None = None) -> None:
        """The leader's joints (and speeds; default: backward difference) for the next cycle."""
        q = np.asarray(q_leader_rad, dtype=float)
        if q.shape != (self.collision.n_leader,) or not np.all(np.isfinite(q)):
            raise InvalidInputError("q_leader_rad", f"{self.collision.n_leader} finite values",
                                    f"shape {q.shape}")
        if q_dot_leader_rad_s is not None:
            q_dot = np.asarray(q_dot_leader_rad_s, dtype=float)
            if q_dot.shape != q.shape or not np.all(np.isfinite(q_dot)):
                raise InvalidInputError("q_dot_leader_rad_s", f"{q.shape[0]} finite values",
                                        f"{q_dot.tolist()}")
            q_dot_leader_rad_s = q_dot
        self._set_leader(q, q_dot_leader_rad_s)

    def _set_leader(self, q: np.ndarray, q_dot: np.ndarray | None) -> None:
        if q_dot is not None:
            self._q_dot_leader = np.asarray(q_dot, dtype=float)
        elif self._q_leader is not None:
            self._q_dot_leader = (q - self._q_leader) / self.pointing.period_s
        self._q_leader = q

    # -- hot path (step, the validated entry, is ControllerWrapper's) --------------------------
    def step_unchecked(self, q: np.ndarray, p: np.ndarray, p_dot: np.ndarray | None
                       ) -> ControlStep:
        """:meth:`step` without input validation."""
        if self.leader_source is not None and not self._take_leader_sample(self.leader_source()):
            return self._hold_leader_unknown(q, p)
        if self._compiled is not None or (self._want_compiled and self._compile() is not None):
            return self._step_compiled(q, p, p_dot)
        cm = self.collision
        self.distances.update(cm.joint_vector(q, self._q_leader))
        pairs = self._near_pairs()
        w_range = self.range_weighting.weights(q)
        if not pairs and np.all(w_range == 1.0):
            step = self.pointing.step_unchecked(q, p, p_dot)
            self._finish(AvoidanceMode.FREE, 0, 0, 0.0, False)
            return step
        step, mode, enforced, violation = self._solve(q, p, p_dot, pairs, w_range)
        contact = any(pr.distance_m <= CONTACT_M for pr in pairs)
        self._log_contacts(pairs)
        self._finish(mode, len(pairs), enforced, violation, contact)
        return step

    def _step_compiled(self, q: np.ndarray, p: np.ndarray, p_dot: np.ndarray | None
                       ) -> ControlStep:
        fast = self._compiled
        step, _ = fast.step(q, p, p_dot, self._q_leader, self._q_dot_leader)
        self.last = AvoidanceInfo(*fast.info_fields())
        if self.last.mode is not AvoidanceMode.FREE and (self.last.in_contact
                                                         or self._contact_pairs):
            self._log_contact_distances(fast.contact_pairs())
        return step

    def _take_leader_sample(self, sample: object) -> bool:
        """Use a leader_source sample; False when the follower must hold (module docstring)."""
        n = self.collision.n_leader
        try:  # a copy: a source may reuse (and later spoil) its buffer
            q = np.array(sample, dtype=float)
            valid = q.shape == (n,) and bool(np.all(np.isfinite(q)))
        except (TypeError, ValueError):
            valid = False
        if valid:
            if self._invalid_leader_run:
                log.warning("leader joints valid again after %d invalid samples",
                            self._invalid_leader_run)
                self._q_leader = None  # no backward difference across the gap
            self._invalid_leader_run = 0
            self._set_leader(q, None)
            return True
        if self._invalid_leader_run == 0:
            log.warning("invalid leader joints from leader_source (%r): using the last valid "
                        "ones for up to %.3f s, then holding still", sample, self.leader_stale_s)
        self._invalid_leader_run += 1
        self.invalid_leader_samples += 1
        self._q_dot_leader = np.zeros(n)
        stale_s = self._invalid_leader_run * self.pointing.period_s
        return self._q_leader is not None and stale_s <= self.leader_stale_s + 1e-12

    def _hold_leader_unknown(self, q: np.ndarray, p: np.ndarray) -> ControlStep:
        pc = self.pointing
        self.last = AvoidanceInfo(AvoidanceMode.LEADER_UNKNOWN, float("nan"), ("", ""), 0, 0,
                                  0.0, False)
        try:
            los = line_of_sight(pc.robot.camera_state(q), p)
        except StereotrackError:
            return pc.hold_step(q, ControlStatus.OBSTACLE_UNKNOWN, float("nan"))
        return pc.hold_step(q, ControlStatus.OBSTACLE_UNKNOWN, los.distance_m, los)

    def _near_pairs(self) -> list[PairDistance]:
        s = self.settings
        d = self.distances.distances_m()
        near = np.flatnonzero(d < s.influence_m)
        if near.size == 0:
            return []
        near = near[np.argsort(d[near])][: s.max_pairs]
        q_dot_leader = self._q_dot_leader if self.collision.n_leader else None
        return self.distances.pairs([int(i) for i in near], q_dot_leader)

    def _finish(self, mode: AvoidanceMode, active: int, enforced: int, violation: float,
                contact: bool) -> None:
        i, d = self.distances.minimum()
        names = self.collision.pair_names[i] if i >= 0 else ("", "")
        self.last = AvoidanceInfo(mode, d, names, active, enforced, violation, contact)

    def _log_contacts(self, pairs: list[PairDistance]) -> None:
        self._log_contact_distances({pr.pair: pr.distance_m for pr in pairs
                                     if pr.distance_m <= CONTACT_M})

    def _log_contact_distances(self, now: dict[int, float]) -> None:
        for i in now.keys() - self._contact_pairs:
            a, b = self.collision.pair_names[i]
            log.warning("collision geometry in contact: %s and %s (distance %.4f m); "
                        "pushing apart with avoidance primary", a, b, now[i])
        self._contact_pairs = set(now)

    # -- the solve ----------------------------------------------------------------------------
    def _solve(self, q: np.ndarray, p: np.ndarray, p_dot: np.ndarray | None,
               pairs: list[PairDistance], w_range: np.ndarray
               ) -> tuple[ControlStep, AvoidanceMode, int, float]:
        pc = self.pointing
        s = self.settings
        n = q.shape[0]
        T = pc.period_s
        status = ControlStatus.OK
        los = None
        Jt = r = error = None
        distance = float("nan")
        try:
            los = line_of_sight(pc.robot.camera_state(q), p)
            distance = los.distance_m
            terms = pc.task.evaluate(los)
            Jt, error = terms.jacobian, terms.error
            r = -pc.gain_per_s * terms.error
            if p_dot is not None:
                r = r - terms.target_jacobian @ p_dot
        except TargetAtCameraError as exc:
            status, distance, los = ControlStatus.TARGET_AT_CAMERA, float(exc.distance_m), None
        except StereotrackError:
            status = ControlStatus.TASK_UNDEFINED
        F = repulsive_velocity(pairs, n, s)
        if los is not None and status is ControlStatus.OK:
            for objective in pc.objectives:
                F = F - objective.gradient(q, los)
        A = np.array([pr.jacobian_m_rad for pr in pairs]).reshape(-1, n)
        c = np.array([damper_bound_m_s(pr.distance_m, s) - pr.obstacle_rate_m_s
                      for pr in pairs])
        sqrt_w_inv = 1.0 / np.sqrt(self._w0 * w_range)
        lo = np.minimum((self._lower - q) / T, 0.0)
        hi = np.maximum((self._upper - q) / T, 0.0)
        mode = AvoidanceMode.NULL_SPACE
        enforced = 0
        damped = False
        if Jt is not None:
            q_dot, scale, held, damped = self._task_first(Jt, r, F, sqrt_w_inv, lo, hi)
        else:
            q_dot, scale, held = np.zeros(n), 1.0, 0
            if pairs:
                q_dot = np.clip(F, lo, hi)
                scale = self._speed_scale(q_dot)
                q_dot *= scale
        slack = A @ q_dot - c if pairs else np.zeros(0)
        if slack.size and float(slack.min()) < -s.tolerance_m_s:
            mode = AvoidanceMode.AVOIDANCE_PRIMARY
            v = pc.speed_limit_rad_s
            q_dot, held, enforced = self._avoidance_first(
                A, c, Jt, r, F, sqrt_w_inv, np.maximum(lo, -v), np.minimum(hi, v))
            scale, damped = 1.0, False
            slack = A @ q_dot - c
        violation = max(0.0, -float(slack.min())) if slack.size else 0.0
        if status is ControlStatus.OK and damped:
            status = ControlStatus.DAMPED
        angle = pointing_angle_rad(los) if los is not None else float("nan")
        step = ControlStep(q_dot, q + q_dot * T, error if error is not None else np.empty(0),
                           angle, distance, status, scale, held)
        return step, mode, enforced, violation

    def _speed_scale(self, q_dot: np.ndarray) -> float:
        ratio = float(np.max(np.abs(q_dot) / self.pointing.speed_limit_rad_s))
        return 1.0 / ratio if ratio > 1.0 else 1.0

    def _task_first(self, Jt: np.ndarray, r: np.ndarray, F: np.ndarray, sqrt_w_inv: np.ndarray,
                    lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, float, int, bool]:
        """Eq 8 with the range hold and speed scaling of the wrapped controller."""
        pc = self.pointing
        n = F.shape[0]
        D = sqrt_w_inv.copy()
        q_dot_fixed = np.zeros(n)
        damped = False
        for _ in range(n + 1):
            pi = weighted_pseudoinverse(Jt, D, damping_max=pc.damping_max,
                                        damping_threshold=pc.damping_threshold)
            damped = pi.damping > 0.0
            q_dot = q_dot_fixed + pi.J_pinv @ (r - Jt @ q_dot_fixed) + pi.projector @ F
            free = D > 0.0
            over = np.where(free, np.maximum(q_dot - hi, lo - q_dot), 0.0)
            worst = int(np.argmax(over))
            if over[worst] <= 1e-12:
                break
            D[worst] = 0.0
            q_dot_fixed[worst] = hi[worst] if q_dot[worst] > hi[worst] else lo[worst]
        else:
            q_dot = np.clip(q_dot, lo, hi)
        scale = self._speed_scale(q_dot)
        if scale < 1.0:
            q_dot = q_dot * scale
        return q_dot, scale, int(n - np.count_nonzero(D)), damped

    def _avoidance_first(self, A: np.ndarray, c: np.ndarray, Jt: np.ndarray | None,
                         r: np.ndarray | None, F: np.ndarray, sqrt_w_inv: np.ndarray,
                         lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, int, int]:
        """The priority-switched solve (module docstring) in u = W^1/2 q_dot."""
        n = F.shape[0]
        D = sqrt_w_inv
        eye = np.eye(n)
        G = np.vstack([A * D, eye * D, -eye * D])
        h = np.concatenate([c, lo, -hi])
        soft = np.zeros(G.shape[0], dtype=bool)
        soft[: A.shape[0]] = True
        if Jt is not None and r is not None:
            C, rr = Jt * D, r
        else:
            C, rr = np.zeros((0, n)), np.zeros(0)
        sol = solve_bounded_least_squares(C, rr, F / D, G, h, soft, mu=self.task_regularization,
                                          rho=1.0 / self.bound_softness)
        q_dot = np.clip(D * sol.u, lo, hi)
        k = A.shape[0]
        enforced = int(np.count_nonzero(sol.multipliers[:k] > 0.0))
        held = int(np.count_nonzero(sol.multipliers[k:] > 0.0))
        return q_dot, held, enforced
