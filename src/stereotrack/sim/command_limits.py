"""Commands beyond the safety layer's limits, counted afterwards from the commands themselves.

For commands q_0 .. q_K (rad, one per cycle of the limits' period T; q_0 the start) and the
limits of :class:`~stereotrack.rsi.pc.safety.SafetyLimits`, a cycle k >= 1 is beyond a limit
when, for some joint i, with the step s_k = q_k - q_(k-1):

    |s_k| > step_max + 2 tol                          (speed)
    |s_k - s_(k-1)| > step_change_max + 4 tol         (acceleration; from k >= 2)
    q_k < lower - tol  or  q_k > upper + tol          (joint range less the margin)
    q_k - q_0 outside the correction window +- tol    (AXISCORR, less its margin)

``tol`` is the rounding the commands went through on their way (a robot applying the
correction to 0.01 deg: 0.005 deg; 0 for the simulator's own numbers). ``held`` marks the
cycles in which the robot held on its own (a late answer: it kept its last command, or stood
still): the step changes into and out of such a hold are the robot's, not a command's (its
servo absorbs them), and are not counted. The safety layer never gives such a command; the
count is the check that it did not, on what reached the robot.
"""

from __future__ import annotations

import math

import numpy as np

from stereotrack.rsi.pc.safety import SafetyLimits

__all__ = ["commands_beyond_limits", "rounding_tolerance_rad"]


def rounding_tolerance_rad(apply_decimals: int | None) -> float:
    """Half the unit of the last decimal a robot applies (deg on the wire), in radians."""
    return 0.0 if apply_decimals is None else math.radians(0.5 * 10.0 ** -apply_decimals)


def commands_beyond_limits(q_command_rad: np.ndarray, limits: SafetyLimits,
                           q_start_rad: np.ndarray, tol_rad: float = 0.0,
                           held: np.ndarray | None = None) -> int:
    """How many cycles went beyond a limit (module docstring); ``held`` (bool per row of
    ``q_command_rad``): the robot's own holds."""
    Q = np.asarray(q_command_rad, dtype=float)
    if Q.ndim != 2 or len(Q) < 2:
        return 0
    eps = 1e-12
    step = np.diff(Q, axis=0)
    beyond = np.any(np.abs(step) > limits.step_max_rad + 2 * tol_rad + eps, axis=1)
    change = np.any(np.abs(np.diff(step, axis=0)) > limits.step_change_max_rad
                    + 4 * tol_rad + eps, axis=1)
    if held is not None:  # row k of change: the step into row k + 2 against the one into k + 1
        h = np.asarray(held, dtype=bool)
        own = h[1:-1] | h[2:]
        own[1:] |= h[1:-2]
        change &= ~own
    beyond[1:] |= change
    q = Q[1:]
    c = q - np.asarray(q_start_rad, dtype=float)
    beyond |= np.any((q < limits.lower_rad - tol_rad - eps)
                     | (q > limits.upper_rad + tol_rad + eps)
                     | (c < limits.window_lower_rad - tol_rad - eps)
                     | (c > limits.window_upper_rad + tol_rad + eps), axis=1)
    return int(beyond.sum())
