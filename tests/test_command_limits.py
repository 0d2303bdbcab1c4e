"""Commands beyond the safety layer's limits, counted from the commands: none for the layer's
own output, each kind of excess once, the robot's own holds not counted, rounding tolerated."""

from __future__ import annotations

import math

import numpy as np

from stereotrack.robot import load_robot
from stereotrack.rsi.pc.safety import SafetyLayer, SafetyLimits
from stereotrack.sim.command_limits import commands_beyond_limits, rounding_tolerance_rad

ROBOT = load_robot("kr16_2")
LIMITS = SafetyLimits.for_robot(ROBOT, 0.004, speed_fraction=0.5)
Q0 = np.radians([0.0, -90.0, 90.0, 0.0, 45.0, 0.0])


def _layer_output(n: int = 400) -> np.ndarray:
    layer = SafetyLayer(LIMITS, Q0)
    rng = np.random.default_rng(3)
    Q = [Q0]
    for _ in range(n):  # wild requests: the layer's commands stay within every bound
        Q.append(layer.apply(Q[-1] + rng.normal(0, 0.05, 6)).q_command_rad)
    return np.array(Q)


def test_the_safety_layers_own_commands_are_within() -> None:
    assert commands_beyond_limits(_layer_output(), LIMITS, Q0) == 0


def test_each_excess_is_counted() -> None:
    Q = np.repeat(Q0[None], 10, axis=0)
    fast = Q.copy()
    fast[5:, 0] += 2 * LIMITS.step_max_rad[0]  # one step too long (and its change)
    assert commands_beyond_limits(fast, LIMITS, Q0) == 2
    out = Q.copy()
    out[-1, 2] = LIMITS.upper_rad[2] + 1e-3  # out of range, by a jump
    assert commands_beyond_limits(out, LIMITS, Q0) >= 1
    window = Q.copy()
    window[:, 0] = np.linspace(0, math.radians(95.0), 10)  # beyond the correction window
    assert commands_beyond_limits(window, LIMITS, Q0) >= 1


def test_the_robots_own_hold_and_the_wires_rounding_are_not_counted() -> None:
    Q = _layer_output()
    held = Q.copy()
    held[200:] -= held[200] - held[199]  # the robot held cycle 200: its step changes are its own
    flags = np.zeros(len(Q), dtype=bool)
    flags[200] = True
    assert commands_beyond_limits(held, LIMITS, Q0) > 0
    assert commands_beyond_limits(held, LIMITS, Q0, held=flags) == 0
    tol = rounding_tolerance_rad(2)
    rounded = np.radians(np.round(np.degrees(Q), 2))
    assert commands_beyond_limits(rounded, LIMITS, Q0, tol) == 0
