"""Assembling a server from settings: RSI context, controller, safety limits, target source.

``open_server(settings)`` is a context manager that binds every socket the settings name and
closes them all on exit, whatever happens. The RSI context comes from ``ethernet_config`` (the
robot's own XML) or the ROS-Industrial defaults; an explicit ``sentype`` must agree with it.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.robot import Robot
from stereotrack.rsi.pc.leader import LeaderRsiTarget
from stereotrack.rsi.pc.safety import SafetyLimits, wire_quantum_rad
from stereotrack.rsi.pc.server import RsiServer, ServerOptions
from stereotrack.rsi.pc.session import FollowerSession, Planner, SessionConfig
from stereotrack.rsi.pc.stats import SessionStats
from stereotrack.rsi.pc.targets import StaticTarget, TargetSource, finite_point
from stereotrack.rsi.pc.watchdog import TargetWatchdog
from stereotrack.rsi.protocol.codec import Mode, SenFormatter
from stereotrack.rsi.protocol.ethernet_config import (
    EthernetConfig,
    check_mode,
    default_ethernet_config,
    load_ethernet_config,
)

__all__ = ["RSI_CYCLES_S", "ServeSettings", "T_from_xyz_rpy", "build_session", "context_of",
           "leader_target", "open_server", "resolve_context"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ServeSettings:
    """Everything ``stereotrack rsi serve`` takes (lengths m, angles deg, times s)."""

    listen: tuple[str, int] | None = None
    """None: the ethernet config's IP_NUMBER:PORT, else 127.0.0.1:49152."""
    robot_address: str | None = None
    sentype: str | None = None
    mode: Mode = Mode.ABSOLUTE
    period_s: float = 0.004
    robot: str = "kr16_2"
    task: str = "stereographic"
    target_m: tuple[float, float, float] | None = None
    leader_listen: tuple[str, int] | None = None
    target_udp: tuple[str, int] | None = None
    ethernet_config: Path | None = None
    stop_element: bool = False
    """Without an ethernet config: also send a Stop element (KUKA's ROS 2 context)."""
    duration_s: float | None = None
    gain_per_s: float = 2.0
    speed_fraction: float = 0.5
    accel_per_s: float = 5.0
    joint_margin_deg: float = 2.0
    window_deg: float = 90.0
    stale_after_s: float = 0.1
    resume_s: float = 0.5
    decimals: int = 4
    leader_robot: str = "kr16_2"
    leader_base_xyz_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    leader_base_rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    leader_point_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    leader_estimate: str = "kalman"
    """The monitored leader's velocity for the feedforward: ``kalman`` (the constant-jerk
    filter over its measured positions, predicted to the control time) or ``none`` (P = 0)."""
    leader_address: str | None = None
    leader_ethernet_config: Path | None = None
    rt_priority: int | None = None
    poll_ahead_s: float = 0.0
    cpu_latency_us: int | None = 0
    cpu: int | None = None
    apply_decimals: int | None = 2
    """The coarsest rounding the robot may apply to the correction (SessionConfig)."""
    level_camera_gain_per_s: float = 0.0
    """> 0: the follower's null-space roll lock toward a level picture (RollLock at
    ``level_roll_deg``, the sensor's roll about the view axis); 0: the roll free."""
    level_roll_deg: float = -90.0


RSI_CYCLES_S = (0.004, 0.012)
"""The cycles an RSI context runs at; the safety limits are per cycle, so the period must be the
robot's."""


def T_from_xyz_rpy(xyz_m: tuple[float, ...], rpy_deg: tuple[float, ...]) -> np.ndarray:
    """4x4 transform: translation xyz, rotation Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = (math.radians(v) for v in rpy_deg)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), \
        math.sin(y)
    T = np.eye(4)
    T[:3, :3] = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]]) @ np.array(
        [[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]]) @ np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    T[:3, 3] = finite_point("base position", xyz_m)
    return T


def resolve_context(config_path: Path | None, mode: Mode, sentype: str | None,
                    stop_element: bool = False) -> EthernetConfig:
    """The robot's RSI context, checked against the mode and an explicit SENTYPE."""
    cfg = (load_ethernet_config(config_path) if config_path is not None
           else default_ethernet_config(mode, stop=stop_element))
    if sentype is not None and config_path is not None and sentype != cfg.sentype:
        raise InvalidInputError("--sentype", f"the robot's SENTYPE {cfg.sentype!r} "
                                f"({cfg.source})", repr(sentype))
    if sentype is not None and config_path is None:
        cfg = EthernetConfig(cfg.ip_number, cfg.port, sentype, cfg.only_send, cfg.send,
                             cfg.receive, cfg.correction_tag, cfg.correction_holdon,
                             cfg.stop_tag, cfg.source)
    check_mode(cfg, mode)
    for tag in cfg.unsent_receive_tags:
        log.warning("%s: RECEIVE element %s is not written by stereotrack", cfg.source, tag)
    return cfg


def _check_ipv4(name: str, host: str) -> None:
    """Sender filters compare the datagram's source address as text: a dotted IPv4 address."""
    import ipaddress

    try:
        ok = str(ipaddress.IPv4Address(host)) == host
    except ValueError:
        ok = False
    if not ok:
        raise InvalidInputError(name, "a dotted IPv4 address such as 192.168.1.2", repr(host))


def _listen(settings: ServeSettings, cfg: EthernetConfig) -> tuple[str, int]:
    if settings.listen is not None:
        if settings.ethernet_config is not None and settings.listen[1] != cfg.port:
            log.warning("listening on port %d but the robot sends to PORT %d (%s)",
                        settings.listen[1], cfg.port, cfg.source)
        return settings.listen
    if settings.ethernet_config is not None and cfg.ip_number:
        return cfg.ip_number, cfg.port
    return "127.0.0.1", cfg.port


def build_session(settings: ServeSettings, source: TargetSource | None = None, *,
                  robot: Robot | None = None, planner: Planner | None = None,
                  ) -> tuple[FollowerSession, ServerOptions]:
    """The follower's session from the settings, without sockets: the RSI context, the
    compiled controller, the safety limits; ``source`` the target (None: the static
    ``target_m``); ``robot`` the robot as placed in a cell (None: ``settings.robot`` at the
    origin, camera tool0). With a ``planner`` (a driven leader) the session asks it instead of
    the pointing controller and needs no target. The server's options come along, checked."""
    from stereotrack.controller import PointingController
    from stereotrack.fast import FastPointingController
    from stereotrack.objectives import RollLock
    from stereotrack.robot import load_robot
    from stereotrack.tasks import make_task

    if not any(math.isclose(settings.period_s, c, rel_tol=1e-9) for c in RSI_CYCLES_S):
        raise InvalidInputError("period", "an RSI cycle: 4 ms (IPO_FAST, KR C4) or 12 ms (IPO, "
                                "KR C2 and KR C4)", f"{settings.period_s * 1e3:.9g} ms")
    sources = [settings.target_m is not None, settings.leader_listen is not None,
               settings.target_udp is not None]
    if planner is None and source is None and sum(sources) != 1:
        raise InvalidInputError("target", "exactly one of --target-m, --leader-listen, "
                                "--target-udp", f"{sum(sources)}")
    options = ServerOptions(duration_s=settings.duration_s, rt_priority=settings.rt_priority,
                            poll_ahead_s=settings.poll_ahead_s,
                            cpu_latency_us=settings.cpu_latency_us, cpu=settings.cpu)
    for name, host in (("robot address", settings.robot_address),
                       ("leader address", settings.leader_address)):
        if host is not None:
            _check_ipv4(name, host)
    cfg = context_of(settings)
    formatter = SenFormatter(cfg.sentype, cfg.correction_tag, decimals=settings.decimals,
                             stop_tag=cfg.stop_tag)
    robot = planner.robot if planner is not None else (
        load_robot(settings.robot) if robot is None else robot)
    T = settings.period_s
    margin = math.radians(settings.joint_margin_deg)
    limits = SafetyLimits.for_robot(
        robot, T, speed_fraction=settings.speed_fraction,
        accel_rad_s2=settings.accel_per_s * robot.speed_limit_rad_s, joint_margin_rad=margin,
        window_rad=math.radians(settings.window_deg),
        quantum_rad=math.radians(10.0 ** -settings.decimals),
        applied_quantum_rad=wire_quantum_rad(settings.decimals, settings.apply_decimals))
    controller: Any = planner
    if planner is None:
        objectives = [] if settings.level_camera_gain_per_s <= 0 else [
            RollLock(settings.level_camera_gain_per_s, math.radians(settings.level_roll_deg))]
        reference = PointingController(
            robot, make_task(settings.task), gain_per_s=settings.gain_per_s, period_s=T,
            speed_limit_fraction=settings.speed_fraction,
            joint_margin_rad=margin + math.radians(0.5), objectives=objectives)
        # the compiled cycle (~2 us instead of ~60-120 us; same joint speeds to 1e-9),
        # compiled or loaded from the cache here, before the socket is bound
        controller = FastPointingController.from_reference(reference)
    if source is None:
        source = StaticTarget(settings.target_m if settings.target_m is not None
                              else (0.0, 0.0, 0.0))
    session = FollowerSession(
        controller, limits, source, formatter,
        SessionConfig(settings.mode, settings.robot_address,
                      apply_decimals=settings.apply_decimals),
        watchdog=TargetWatchdog(settings.stale_after_s, settings.resume_s),
        stats=SessionStats(T))
    return session, options


def context_of(settings: ServeSettings) -> EthernetConfig:
    """The follower's RSI context the settings name."""
    return resolve_context(settings.ethernet_config, settings.mode, settings.sentype,
                           settings.stop_element)


def leader_target(settings: ServeSettings, endpoint: Any) -> LeaderRsiTarget:
    """The leader as the follower's target, answered on ``endpoint`` (a bound UdpEndpoint, or
    anything with its methods for a test without sockets)."""
    from stereotrack.robot import load_robot

    # the leader is answered with zero correction: safe in either mode, so no HOLDON check
    lcfg = (load_ethernet_config(settings.leader_ethernet_config)
            if settings.leader_ethernet_config is not None else context_of(settings))
    leader = load_robot(settings.leader_robot,
                        T_world_base=T_from_xyz_rpy(settings.leader_base_xyz_m,
                                                    settings.leader_base_rpy_deg))
    fmt = SenFormatter(lcfg.sentype, lcfg.correction_tag, decimals=settings.decimals,
                       stop_tag=lcfg.stop_tag)
    return LeaderRsiTarget(endpoint, leader, fmt, address=settings.leader_address,
                           p_tool_m=finite_point("leader point", settings.leader_point_m))


@contextmanager
def open_server(settings: ServeSettings) -> Iterator[RsiServer]:
    """Bind and assemble everything; all sockets are closed on exit."""
    from stereotrack.rsi.protocol.udp import UdpEndpoint

    with ExitStack() as stack:
        cfg = context_of(settings)
        source = _source(settings, stack) if settings.target_m is None else None
        if source is not None:
            stack.callback(source.close)
        session, options = build_session(settings, source)
        host, port = _listen(settings, cfg)
        endpoint = stack.enter_context(UdpEndpoint(host, port, timeout_s=0.0))
        log.info("serving %s:%d (%s, SENTYPE %s, %s)", *endpoint.address, settings.mode.value,
                 cfg.sentype, cfg.correction_tag)
        yield RsiServer(session, endpoint, options)


def _source(settings: ServeSettings, stack: ExitStack) -> TargetSource:
    from stereotrack.rsi.pc.target_stream import UdpTargetStream
    from stereotrack.rsi.protocol.udp import UdpEndpoint

    if settings.target_udp is not None:
        return UdpTargetStream(stack.enter_context(UdpEndpoint(*settings.target_udp)))
    if settings.leader_listen is None:
        raise InvalidInputError("target", "a target source", "none")
    leader = leader_target(settings, stack.enter_context(UdpEndpoint(*settings.leader_listen)))
    if settings.leader_estimate == "none":
        return leader
    if settings.leader_estimate != "kalman":
        raise InvalidInputError("leader estimate", "kalman or none", repr(settings.leader_estimate))
    from stereotrack.rsi.pc.estimated_target import EstimatedTarget

    log.info("the leader's velocity: Kalman estimate from its measured positions")
    return EstimatedTarget(leader, measurement_noise_m=1e-4)
