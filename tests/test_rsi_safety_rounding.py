"""The safety layer's wire resolution eps is the coarser of the sent value's decimals and the
robot's own rounding of what it applies: at the full speed a robot applying 0.01 deg takes steps
of two rounded totals, up to 0.01 deg off the command's; with eps of the wire's 0.0001 deg
it faulted on its speed (0.6300 against 0.6240 deg per cycle)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stereotrack.robot import load_robot
from stereotrack.rsi.emulation.emulated_robot import EmulatorConfig
from stereotrack.rsi.emulation.emulator import build_emulated_robot
from stereotrack.rsi.pc.factory import ServeSettings, build_session
from stereotrack.rsi.pc.safety import wire_quantum_rad
from stereotrack.rsi.protocol.codec import Mode


def test_the_coarser_rounding_is_eps():
    assert wire_quantum_rad(4, 2) == pytest.approx(math.radians(0.01))
    assert wire_quantum_rad(4, None) == pytest.approx(math.radians(1e-4))
    assert wire_quantum_rad(2, 4) == pytest.approx(math.radians(0.01))


class _FullSpeed:
    """Asks every joint for 1 deg per cycle, one way, then back: the safety layer holds it to
    the speed limit, braking and turning at the acceleration bound."""

    def __init__(self, period_s: float) -> None:
        self.robot = load_robot("kr16_2")
        self.period_s = period_s

    def plan(self, q_rad: np.ndarray, t_s: float) -> list[float]:
        sign = 1.0 if t_s < 1.2 else -1.0
        return [sign * math.radians(1.0)] * self.robot.n_joints


@pytest.mark.parametrize("mode", [Mode.RELATIVE, Mode.ABSOLUTE])
def test_full_speed_on_a_robot_rounding_to_hundredths_never_faults(mode):
    T = 0.004
    duration_s = 3.0
    robot = build_emulated_robot(EmulatorConfig(
        mode=mode, cycle_ms=4, apply_decimals=2, timeout_packets=None))
    settings = ServeSettings(listen=("127.0.0.1", 0), mode=mode, period_s=T, speed_fraction=1.0,
                             apply_decimals=2, duration_s=duration_s)
    session, _ = build_session(settings, planner=_FullSpeed(T))
    at = ("127.0.0.1", 40001)
    for _ in range(round(duration_s / T)):
        reply = session.answer(robot.datagram(), at, robot.t_s)
        if reply is not None:
            robot.receive(reply)
        session.finish()
        robot.end_cycle()
        assert not robot.stopped, robot.fault
    report = robot.report()
    assert report.fault is None and session.fault is None
    # it ran at the speed limit (the test's point), and no step beyond it
    assert 0.95 < report.max_speed_ratio <= 1.0 + 1e-6, report.max_speed_ratio
    assert np.isfinite(report.max_speed_ratio)
