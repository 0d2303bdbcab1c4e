"""Driving KUKA robots over RSI (Robot Sensor Interface): codec, safety layer, server, emulator.

The modules, one concept each: :mod:`codec` (the wire format), :mod:`ethernet_config` (the
robot's RSI context), :mod:`safety` (per-cycle command limits), :mod:`watchdog` (stale target),
:mod:`link_monitor` (IPOC, lost packets, Delay), :mod:`stats` (timing figures),
:mod:`targets` / :mod:`target_stream` / :mod:`leader` (where the target comes from),
:mod:`session` (one datagram in, one answer out), :mod:`server` (the socket loop),
:mod:`emulated_robot` / :mod:`emulator` (a KR C4 / KR C2 stand-in), :mod:`cell` (leader and
follower on loopback: demo and benchmark).
"""

from stereotrack.rsi.codec import (
    IpocOnlyDatagram,
    Mode,
    RobDatagram,
    SenDatagram,
    SenFormatter,
    format_rob,
    parse_rob,
    parse_sen,
)
from stereotrack.rsi.emulated_robot import EmulatedRobot, EmulatorConfig, EmulatorReport
from stereotrack.rsi.errors import DatagramError
from stereotrack.rsi.ethernet_config import (
    EthernetConfig,
    default_ethernet_config,
    load_ethernet_config,
    parse_ethernet_config,
)
from stereotrack.rsi.safety import Clamp, SafetyLayer, SafetyLimits, SafetyResult
from stereotrack.rsi.session import FollowerSession, SessionConfig
from stereotrack.rsi.stats import SessionStats, StatsSummary
from stereotrack.rsi.targets import ScriptedTarget, StaticTarget, TargetSource, TargetState
from stereotrack.rsi.watchdog import TargetWatchdog

__all__ = [
    "Clamp",
    "DatagramError",
    "EmulatedRobot",
    "EmulatorConfig",
    "EmulatorReport",
    "EthernetConfig",
    "FollowerSession",
    "IpocOnlyDatagram",
    "Mode",
    "RobDatagram",
    "SafetyLayer",
    "SafetyLimits",
    "SafetyResult",
    "ScriptedTarget",
    "SenDatagram",
    "SenFormatter",
    "SessionConfig",
    "SessionStats",
    "StaticTarget",
    "StatsSummary",
    "TargetSource",
    "TargetState",
    "TargetWatchdog",
    "default_ethernet_config",
    "format_rob",
    "load_ethernet_config",
    "parse_ethernet_config",
    "parse_rob",
    "parse_sen",
]
