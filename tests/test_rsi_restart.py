"""The robot's RSI begins anew while the session carries on (:mod:`stereotrack.rsi.pc.restart`):
a controller that stops and starts RSI again from the same address, within the session's
silence window or after it, at another correction than the server's last command. Judged from
the robot's side: every step within the speed limit, no fault, and it follows again."""

from __future__ import annotations

import logging
import math

import numpy as np
import pytest

from stereotrack.controller import PointingController
from stereotrack.robot import load_robot
from stereotrack.rsi.emulation.emulated_robot import EmulatorConfig
from stereotrack.rsi.emulation.emulator import build_emulated_robot
from stereotrack.rsi.pc.safety import Clamp, SafetyLimits
from stereotrack.rsi.pc.session import FollowerSession, SessionConfig
from stereotrack.rsi.pc.targets import StaticTarget
from stereotrack.rsi.protocol.codec import Mode, SenFormatter, parse_sen
from stereotrack.tasks import make_task

ROBOT = load_robot("kr16_2")
ROBOT_AT = ("127.0.0.1", 40001)
P_TARGET = np.array([1.8, 0.6, 0.9])
Q0_DEG = (0.0, -90.0, 90.0, 0.0, 45.0, 0.0)
SPEED_FRACTION = 0.5
BEGAN_ANEW = "RSI began anew"


def session(mode):
    ctrl = PointingController(ROBOT, make_task("stereographic"), period_s=0.004, gain_per_s=2.0,
                              speed_limit_fraction=SPEED_FRACTION,
                              joint_margin_rad=math.radians(2.5))
    limits = SafetyLimits.for_robot(ROBOT, 0.004, speed_fraction=SPEED_FRACTION)
    return FollowerSession(ctrl, limits, StaticTarget(P_TARGET), SenFormatter(),
                           SessionConfig(mode))


def robot(mode, **kw):
    kw.setdefault("q0_deg", Q0_DEG)
    kw.setdefault("timeout_packets", None)
    return build_emulated_robot(EmulatorConfig(mode=mode, **kw))


def pointing_error_deg(q_rad):
    x, R = ROBOT.camera_pose(q_rad)
    u = (P_TARGET - x) / np.linalg.norm(P_TARGET - x)
    return math.degrees(math.acos(np.clip(R[:, 2] @ u, -1.0, 1.0)))


def drive(emu, s, cycles, t0_s=0.0, each=None):
    """Robot and session as the server runs them (answer path, then finish), on the robot's
    clock from ``t0_s``."""
    for k in range(cycles):
        t = t0_s + emu.t_s
        reply = s.answer(emu.datagram(), ROBOT_AT, t)
        s.finish()
        if reply is not None:
            emu.receive(reply)
        if each is not None:
            each(k, reply)
        emu.end_cycle()
        if emu.stopped:
            return


def restart(mode, s, first, silence_s, *, ipoc="back", **kw):
    """The controller starts RSI again, ``silence_s`` after the last datagram of ``first``: a
    new emulated robot at rest at its start position (correction 0). IPOC ``back``: its counter
    starts again; ``clock``: it carries on as the controller's clock."""
    cycles = round(silence_s / first.period_s)
    start = (first.ipoc + cycles * first.ipoc_step if ipoc == "clock"
             else EmulatorConfig().ipoc_start)
    second = robot(mode, ipoc_start=start, **kw)
    return second, first.t_s + silence_s


@pytest.mark.parametrize("mode", [Mode.ABSOLUTE, Mode.RELATIVE])
@pytest.mark.parametrize(("silence_s", "ipoc", "send"), [
    (0.2, "back", None),                      # within the 0.5 s window, IPOC starts again
    (0.2, "clock", None),                     # within it, IPOC the clock: Delay did not count
    (0.2, "clock", ("AIPos", "ASPos")),       # within it, no Delay: the measured axes tell
    (0.02, "back", ("AIPos",)),               # 5 cycles, no ASPos, no Delay
    (3.0, "clock", None),                     # after several seconds
])
def test_a_restarted_robot_is_held_where_it_is_then_followed(mode, silence_s, ipoc, send,
                                                             caplog):
    s = session(mode)
    first = robot(mode)
    drive(first, s, 400)
    assert first.fault is None
    moved_deg = np.degrees(np.abs(first.correction)).max()
    assert moved_deg > 5.0  # the server's command is far from the restarted robot's
    kw = {} if send is None else {"send": send}
    second, t0 = restart(mode, s, first, silence_s, ipoc=ipoc, **kw)
    caplog.clear()
    first_answers = []

    def each(k, reply):
        if k < 3:
            first_answers.append(parse_sen(reply).correction_deg)

    with caplog.at_level(logging.WARNING, logger="stereotrack.rsi.pc.session"):
        drive(second, s, 2500, t0, each)
    assert second.fault is None, second.fault
    assert second.max_speed_ratio <= SPEED_FRACTION + 1e-6
    assert first_answers[0] == (0.0,) * 6  # held at its start, correction 0
    began = [r for r in caplog.records if BEGAN_ANEW in r.getMessage()]
    assert len(began) == 1 and s.stats.restarts == 1
    assert "holding at its measured position" in began[0].getMessage()
    assert pointing_error_deg(second.q_act) < 0.05  # follows again to the target


@pytest.mark.parametrize("mode", [Mode.ABSOLUTE, Mode.RELATIVE])
def test_the_guard_reseeds_a_command_the_robot_is_far_from_and_counts_a_jump(mode):
    # no IPOC or Delay sign (IPOC on its clock, Delay counted as if the robot carried on): only
    # the measured axes say the robot is not at the command
    s = session(mode)
    first = robot(mode)
    drive(first, s, 400)
    second, t0 = restart(mode, s, first, 0.2, ipoc="clock")
    second.delay = s.link.delay_last + round(0.2 / first.period_s)
    clamped = []
    drive(second, s, 2500, t0, lambda k, r: clamped.append(s.last.clamped))
    assert second.fault is None and second.max_speed_ratio <= SPEED_FRACTION + 1e-6
    assert s.stats.restarts == 1 and s.stats.clamps["jump"] == 1
    assert Clamp.JUMP in clamped[0] and not any(Clamp.JUMP in c for c in clamped[1:])
    assert pointing_error_deg(second.q_act) < 0.05


@pytest.mark.parametrize("servo_lag_s", [0.02, 0.2])
def test_a_robot_following_the_command_never_trips_the_guard(servo_lag_s):
    # to the target from far, with the emulator's default and its longest servo lag
    s = session(Mode.ABSOLUTE)
    emu = robot(Mode.ABSOLUTE, servo_lag_s=servo_lag_s)
    drive(emu, s, 2500)
    assert emu.fault is None and s.stats.restarts == 0 and s.stats.clamps["jump"] == 0
    assert pointing_error_deg(emu.q_act) < 0.05


def test_an_ipoc_that_jumps_forward_is_no_restart():
    # a robot carrying on whose IPOC jumps (no cycle lost, Delay as before) keeps its session
    s = session(Mode.ABSOLUTE)
    emu = robot(Mode.ABSOLUTE)

    def each(k, reply):
        if k == 500:
            emu.ipoc += 400_000

    drive(emu, s, 1500, each=each)
    assert emu.fault is None and s.stats.restarts == 0 and s.link.ipoc_jumps == 1
    assert pointing_error_deg(emu.q_act) < 0.05


def test_began_anew_by_ipoc_and_delay():
    from stereotrack.rsi.pc.link_monitor import LinkMonitor
    from stereotrack.rsi.pc.restart import began_anew

    link = LinkMonitor(0.004)
    assert began_anew(link, 1000, 0) is None  # nothing before
    for k in range(3):
        link.update(1000 + 4 * k, 2, 0.004 * k)
    assert began_anew(link, 1012, 2) is None  # one step on
    assert began_anew(link, 1020, 4) is None  # 2 cycles lost, both counted late
    assert began_anew(link, 1012, 0) is None  # Delay went back without a lost cycle
    assert began_anew(link, 1024, 3) == "IPOC 1024 after 1008, 3 cycles unanswered and its Delay 3 after 2"  # noqa: E501
    assert began_anew(link, 1024, 0) is not None  # a fresh counter after a silence
    assert began_anew(link, 1024, None) is None  # no Delay: the measured axes must tell
    assert began_anew(link, 16, 0) == "IPOC 16 after 1008"


@pytest.mark.parametrize("ipoc", ["back", "clock"])
def test_over_udp_a_controller_restarting_from_its_address_is_held_then_followed(ipoc):
    # the server and the emulated controller (threads) on 127.0.0.1: RSI ends after 300 cycles
    # and starts again at once from the same address, at its start position
    import socket
    import threading

    from stereotrack.rsi.emulation.emulator import run_emulator
    from stereotrack.rsi.pc.factory import ServeSettings, open_server

    settings = ServeSettings(listen=("127.0.0.1", 0), mode=Mode.ABSOLUTE, period_s=0.012,
                             target_m=tuple(P_TARGET), stop_element=True,
                             speed_fraction=SPEED_FRACTION, gain_per_s=3.0)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    cfg = EmulatorConfig(cycle_ms=12, q0_deg=Q0_DEG, timeout_packets=None)
    first = build_emulated_robot(cfg)
    stop = threading.Event()
    with open_server(settings) as server:
        addr = server.endpoint.address
        serving = threading.Thread(target=lambda: server.run(should_stop=stop.is_set),
                                   daemon=True)
        serving.start()
        report1 = run_emulator(first, addr, bind_port=port,
                               should_stop=lambda: first.cycle >= 300)
        start = cfg.ipoc_start if ipoc == "back" else first.ipoc + 25 * first.ipoc_step
        second = build_emulated_robot(EmulatorConfig(cycle_ms=12, q0_deg=Q0_DEG,
                                                     timeout_packets=None, ipoc_start=start))
        report2 = run_emulator(second, addr, bind_port=port,
                               should_stop=lambda: second.cycle >= 600)
        stop.set()
        serving.join(10.0)
    assert report1.fault is None and max(abs(c) for c in report1.correction_deg) > 5.0
    assert report2.fault is None, report2.fault
    assert report2.max_speed_ratio <= SPEED_FRACTION + 1e-6
    assert server.session.stats.restarts == 1
    assert pointing_error_deg(np.radians(report2.q_final_deg)) < 0.5


@pytest.mark.parametrize("mode", [Mode.ABSOLUTE, Mode.RELATIVE])
@pytest.mark.parametrize("how", ["paused", "timeout-longer"])
def test_a_robot_that_carried_on_through_a_long_silence_is_followed_on(mode, how, caplog):
    """A silence longer than restart_after_s that the robot's session carried on through: an
    emulator paused for 2 s (its clock stopped with it: IPOC moves on by one cycle) or a
    controller whose RSI timeout is longer than the silence (its IPOC counts the 1.5 s, its
    Delay every cycle of it, HOLDON). Its correction is the session's: answering it as a new
    session (correction 0) commanded it back by the whole correction in one cycle (a speed
    fault: the robot's step of 6.5 deg against 0.6 in ``rsi demo`` with both robots paused)."""
    s = session(mode)
    emu = robot(mode)
    drive(emu, s, 400)
    moved_deg = np.degrees(np.abs(emu.correction)).max()
    assert moved_deg > 5.0
    silence_s = 2.0 if how == "paused" else 1.5
    if how == "timeout-longer":
        emu.skip_cycles(round(silence_s / emu.period_s) - 1)  # unanswered: Delay counts them
        t0 = 0.0
    else:
        t0 = silence_s  # the robot's own clock did not run
    with caplog.at_level(logging.WARNING, logger="stereotrack.rsi.pc.session"):
        drive(emu, s, 2000, t0)
    assert emu.fault is None, emu.fault
    assert emu.max_speed_ratio <= SPEED_FRACTION + 1e-6
    assert s.stats.restarts == 0 and s.stats.carried_on == 1
    assert not [r for r in caplog.records if BEGAN_ANEW in r.getMessage()]
    assert [r for r in caplog.records if "carried on" in r.getMessage()]
    assert pointing_error_deg(emu.q_act) < 0.05


def test_carried_on_by_ipoc_and_delay():
    from stereotrack.rsi.pc.link_monitor import LinkMonitor
    from stereotrack.rsi.pc.restart import carried_on

    link = LinkMonitor(0.004)
    assert carried_on(link, 1000, 0) is None  # nothing before
    for k in range(3):
        link.update(1000 + 4 * k, 2, 0.004 * k)
    assert "one cycle" in carried_on(link, 1012, 2)  # the next cycle after the silence
    assert "counted the 99" in carried_on(link, 1408, 101)  # 99 cycles lost, all late
    assert carried_on(link, 1408, 50) is None  # Delay counted fewer: a new session
    assert carried_on(link, 1408, None) is None  # no Delay: nothing shows it carried on
    assert carried_on(link, 16, 0) is None  # IPOC back
    assert carried_on(link, 1010, 2) is None  # off the IPOC grid
