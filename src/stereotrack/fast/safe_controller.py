"""The compiled cycle of a :class:`~stereotrack.collision.SafePointingController`.

:class:`CompiledSafeCycle` packs a safe controller's settings once (its pointing controller's
``params``, the collision model's arrays, the avoidance settings) and runs
:func:`stereotrack.fast.safe_cycle.safe_cycle` each cycle, returning the reference's
``ControlStep`` and ``AvoidanceInfo``. The safe controller keeps the leader's bookkeeping (its
joints, speeds, invalid samples) and calls :meth:`CompiledSafeCycle.step` once those are known.

A pointing controller the compiled path does not cover (a UserGradient, secondary tasks), or a
collision model with other shapes than capsules, half-spaces and boxes, raises
InvalidInputError here: the safe controller then keeps the reference path.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from stereotrack.collision.avoidance_info import AvoidanceMode
from stereotrack.collision.bounded_least_squares import HARD_REGULARIZATION
from stereotrack.collision.distances import CONTACT_M
from stereotrack.collision.joint_range_weighting import MAX_WEIGHT
from stereotrack.controller import ControlStep
from stereotrack.errors import InvalidInputError
from stereotrack.fast.collision_layout import G_SIZE, pack_collision
from stereotrack.fast.compile_cache import warm
from stereotrack.fast.controller import STATUSES, FastPointingController
from stereotrack.fast.safe_cycle import (
    C_CONTACT,
    C_DAMPER,
    C_FLOOR,
    C_G,
    C_GAIN,
    C_HARD_REG,
    C_INFLUENCE,
    C_J,
    C_MAX_PAIRS,
    C_MAX_WEIGHT,
    C_MU,
    C_NL,
    C_REPULSION,
    C_RHO,
    C_ROWS_HEAD,
    C_SAFETY,
    C_SEPARATION,
    C_TOLERANCE,
    MODE_FREE,
    MODE_NULL_SPACE,
    W_ACTIVE,
    W_CLOSEST,
    W_CONTACT,
    W_ENFORCED,
    W_MIN_D,
    W_MODE,
    W_VIOLATION,
    safe_work_shape,
)
from stereotrack.fast.safe_step import (
    V_ANGLE,
    V_AT_LIMIT,
    V_DISTANCE,
    V_M,
    V_SCALE,
    V_W,
    safe_step_into,
    step_size,
)

if TYPE_CHECKING:
    from stereotrack.collision.safe_controller import SafePointingController

__all__ = ["CompiledSafeCycle"]


class CompiledSafeCycle:
    """The compiled twin of ``safe``'s cycle (see the module docstring)."""

    def __init__(self, safe: SafePointingController) -> None:

        self._modes = {MODE_FREE: AvoidanceMode.FREE, MODE_NULL_SPACE: AvoidanceMode.NULL_SPACE}
        self._primary = AvoidanceMode.AVOIDANCE_PRIMARY
        self.safe = safe
        self.pointing = FastPointingController.from_reference(safe.pointing)
        if self.pointing.params is None:
            raise InvalidInputError("pointing controller", "one the compiled path covers",
                                    "a reference-only setting (objective or secondary task)")
        cm = safe.collision
        arrays = pack_collision(cm)
        n = cm.n_follower
        s = safe.settings
        J, G = arrays.joints.shape[0], arrays.geoms.shape[0]
        C = np.zeros((C_ROWS_HEAD + J + G, G_SIZE))
        head = {C_J: J, C_G: G, C_NL: cm.n_leader, C_MAX_PAIRS: s.max_pairs,
                C_INFLUENCE: s.influence_m, C_SAFETY: s.safety_m, C_DAMPER: s.damper_speed_m_s,
                C_SEPARATION: s.separation_speed_m_s, C_REPULSION: s.repulsion_speed_m_s,
                C_FLOOR: s.jacobian_floor_m, C_TOLERANCE: s.tolerance_m_s,
                C_GAIN: safe.range_weighting.gain, C_MU: safe.task_regularization,
                C_RHO: 1.0 / safe.bound_softness, C_CONTACT: CONTACT_M,
                C_MAX_WEIGHT: MAX_WEIGHT, C_HARD_REG: HARD_REGULARIZATION}
        for key, value in head.items():
            C[0, key] = value
        C[1, :n] = safe._w0
        C[2, :n] = safe.range_weighting.lower_rad
        C[3, :n] = safe.range_weighting.upper_rad
        C[C_ROWS_HEAD:C_ROWS_HEAD + J, :arrays.joints.shape[1]] = arrays.joints
        C[C_ROWS_HEAD + J:, :] = arrays.geoms
        self.C = C
        self.pairs = arrays.pairs
        self.W = np.zeros(safe_work_shape(n, J, G, self.pairs.shape[0], s.max_pairs))
        self.outputs = self.W[0]
        """The last cycle's avoidance outputs (stereotrack.fast.safe_cycle.W_*), a view."""
        self._zero3 = np.zeros(3)
        self._leader_zero = np.zeros(max(cm.n_leader, 1))
        self._period_s = safe.pointing.period_s
        q = np.ascontiguousarray(0.5 * (safe.robot.lower_rad + safe.robot.upper_rad))
        warm(safe_step_into, (self.pointing.params, self.pointing.work, C, self.pairs, self.W,
                              q, np.array([2.0, 0.5, 1.0]), self._zero3, self._leader(None),
                              self._leader_zero, np.zeros(step_size(n))),
             "compiled collision-avoiding cycle")
        self.W[:] = 0.0  # the warm-up's state (the carried distance bounds) is not a cycle's
        self._values = [0.0] * (V_W + 8)

    def _leader(self, q_leader: np.ndarray | None) -> np.ndarray:
        cm = self.safe.collision
        if cm.n_leader == 0:
            return self._leader_zero
        return np.ascontiguousarray(cm.q_leader_rest_rad if q_leader is None else q_leader,
                                    dtype=np.float64)

    def step(self, q: np.ndarray, p: np.ndarray, p_dot: np.ndarray | None,
             q_leader: np.ndarray | None, q_dot_leader: np.ndarray) -> tuple[ControlStep, int]:
        """One cycle; returns the step and the mode code (the outputs are in ``outputs``)."""
        q = np.ascontiguousarray(q, dtype=np.float64)
        n = q.shape[0]
        buf = np.empty(step_size(n))  # the step's arrays are views of this fresh buffer
        code = safe_step_into(self.pointing.params, self.pointing.work, self.C, self.pairs,
                              self.W, q, np.ascontiguousarray(p, dtype=np.float64),
                              self._zero3 if p_dot is None
                              else np.ascontiguousarray(p_dot, dtype=np.float64),
                              self._leader(q_leader),
                              q_dot_leader if q_dot_leader.size else self._leader_zero, buf)
        v = buf[2 * n + 3:].tolist()
        self._values = v
        m = int(v[V_M])
        step = ControlStep(buf[:n], buf[n:2 * n], buf[2 * n:2 * n + m], v[V_ANGLE],
                           v[V_DISTANCE], STATUSES[code], v[V_SCALE], int(v[V_AT_LIMIT]))
        return step, int(v[V_W + W_MODE])

    def info_fields(self) -> tuple:
        """(mode, min distance, closest pair, active, enforced, violation, contact) of the last
        cycle, for AvoidanceInfo."""
        o = self._values[V_W:]
        i = int(o[W_CLOSEST])
        names = self.safe.collision.pair_names[i] if i >= 0 else ("", "")
        mode = self._modes.get(int(o[W_MODE]), self._primary)
        return (mode, o[W_MIN_D], names, int(o[W_ACTIVE]), int(o[W_ENFORCED]), o[W_VIOLATION],
                bool(o[W_CONTACT]))

    def contact_pairs(self) -> dict[int, float]:
        """The pairs within CONTACT_M at the last cycle, with their distances."""
        out = self.W[3 + self.C.shape[0] - C_ROWS_HEAD:, :11][: self.pairs.shape[0]]
        hits = np.flatnonzero((out[:, 10] == 1.0) & (out[:, 0] <= CONTACT_M))
        return {int(i): float(out[i, 0]) for i in hits}
