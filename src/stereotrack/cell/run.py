"""``stereotrack cell run``: both robots of the cell file over RSI, the operator driving the leader.

The server binds each robot's ``server_ip:port`` (accepting only its ``robot_ip`` unless
``local``), answers the follower in its main loop and the leader in a thread
(:class:`stereotrack.rsi.pc.server.RsiServer` with the leader as a further driven robot), the
follower pointing at the leader's target point with the commanded-motion feedforward
(:mod:`stereotrack.cell.assemble`). The operator input is the cell file's (or ``input_kind``):
a gamepad or the keyboard on this machine; the scripted operator-like motion only with
``scripted_leader_no_operator`` (emulated robots: it moves the leader with nobody at its
controls; :func:`~stereotrack.cell.operator_input.require_human_input`). It stops on
SIGINT/SIGTERM or after ``duration_s``, braking both robots to rest and sending Stop.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Any

from stereotrack.cell.cell_file import CellFile
from stereotrack.cell.operator_input import (
    DeviceInput,
    OperatorInput,
    ScriptedOperator,
    require_human_input,
)
from stereotrack.errors import StereotrackError

__all__ = ["SILENT_AT_END_S", "CellRunSummary", "LivePrinter", "operator_input", "run_cell"]

log = logging.getLogger(__name__)

_SCRIPT_S = 3600.0
SILENT_AT_END_S = 2.0
"""A robot silent for longer than this when the run ends had left RSI before the end (the
server's stop takes at most a second of braking and its grace)."""


@dataclass(frozen=True)
class CellRunSummary:
    follower: Any
    leader: Any
    stops: tuple[Any, ...]
    input_lost: str | None
    run_s: float = 0.0
    """How long the server served (s)."""
    silent_at_end_s: tuple[float, float] = (0.0, 0.0)
    """How long the follower and the leader had been silent when the run ended (s)."""
    addresses: tuple[str, str] = ("", "")
    """Where the server listened for the follower and the leader."""
    emulated: bool = False
    """The robots are emulated on this machine (``local``): the run's end is the server's."""
    target: str = "leader"
    """Where the follower's target came from (``--target``)."""
    vision: dict[str, Any] | None = None
    """An image target's figures (:meth:`~stereotrack.cell.vision_target.VisionTarget.
    figures`); None for the leader's."""

    def failure(self) -> str | None:
        """Why the run did not do its job, in one line (None: it did): a robot that never sent
        fails it; with emulated robots also one that had been silent for longer than
        ``SILENT_AT_END_S`` when the run ended (:meth:`went_silent`; a real robot's program
        may end before the operator ends the run: said in the summary, not a failure)."""
        roles = (("follower", self.follower, self.addresses[0]),
                 ("leader", self.leader, self.addresses[1]))
        never = [(r, at) for r, s, at in roles if s.datagrams == 0]
        if len(never) == 2:
            return (f"no robot connected in {self.run_s:.1f} s (the server listened for the "
                    f"follower on {never[0][1]} and the leader on {never[1][1]})")
        if never:
            return f"the {never[0][0]} never connected in {self.run_s:.1f} s (on {never[0][1]})"
        return self.went_silent() if self.emulated else None

    def went_silent(self) -> str | None:
        """The first robot silent for longer than ``SILENT_AT_END_S`` when the run ended."""
        for role, silent in zip(("follower", "leader"), self.silent_at_end_s, strict=True):
            if silent > SILENT_AT_END_S:
                return (f"the {role} went silent at {self.run_s - silent:.1f} s of the "
                        f"{self.run_s:.1f} s run (its RSI stopped before the end: a Timeout, a "
                        f"fault or the program ended on its controller)")
        return None

    def to_dict(self) -> dict[str, Any]:
        return {"follower": self.follower.to_dict(), "leader": self.leader.to_dict(),
                "dead_man_stops": [s._asdict() for s in self.stops],
                "input_lost": self.input_lost, "run_s": self.run_s,
                "silent_at_end_s": list(self.silent_at_end_s), "failure": self.failure(),
                "target": self.target, "vision": self.vision}

    def format_text(self) -> str:
        lines = ["follower:", *("  " + x for x in self.follower.format_text().splitlines()),
                 "leader:", *("  " + x for x in self.leader.format_text().splitlines())]
        lines.append(f"dead-man stops: {len(self.stops)}"
                     + "".join(f"\n  {s.t_s:.3f} s: {s.reason}" for s in self.stops))
        if self.input_lost:
            lines.append(f"operator input lost: {self.input_lost}")
        lines.append(f"target: {self.target}")
        if self.vision is not None:
            from stereotrack.cell.vision_target import figures_text

            lines.append(f"  {figures_text(self.vision)}")
        silent = self.went_silent()
        if silent is not None and not self.emulated:
            lines.append(silent)
        return "\n".join(lines)


def operator_input(cell: CellFile, kind: str | None = None, *,
                   scripted_leader_no_operator: bool = False) -> OperatorInput:
    """The operator input of the cell file (or ``kind``): gamepad, keyboard, or scripted (only
    with ``scripted_leader_no_operator``; else :class:`~stereotrack.errors.InvalidInputError`)."""
    import numpy as np

    key = "input_kind" if kind else f"{cell.source}: [operator] input"
    kind = kind or cell.operator.input
    if not scripted_leader_no_operator:
        require_human_input(kind, key, "a script only with scripted_leader_no_operator")
    speed = cell.operator.max_speed_m_s
    if kind == "scripted":
        r0 = cell.leader_robot().camera_pose(np.radians(cell.leader.start_deg))[0]
        return ScriptedOperator(r0, _SCRIPT_S, cell.leader.period_s, max_speed_m_s=speed)
    if kind == "keyboard":
        from stereotrack.teleop.keyboard import TerminalKeyboard

        return DeviceInput(TerminalKeyboard(max_speed_m_s=speed))
    if kind == "gamepad":
        from stereotrack.teleop.gamepad import Gamepad

        return DeviceInput(Gamepad(max_speed_m_s=speed))
    raise StereotrackError(f"unknown operator input {kind!r}")


def run_cell(cell: CellFile, *, input_kind: str | None = None, duration_s: float | None = None,
             local: bool = False, on_start: Any = None,
             operator: OperatorInput | None = None, on_live: Any = None,
             recorder: Any = None, on_sessions: Any = None,
             scripted_leader_no_operator: bool = False,
             realtime: Any = None, on_recording: Any = None, ros2: Any = None,
             target: str = "leader", camera: Any = None,
             target_source: Any = None) -> CellRunSummary:
    """Serve both robots until stopped (module docstring); ``on_start`` is called once both
    sockets are bound and the loop runs; ``operator`` replaces the cell file's input;
    ``scripted_leader_no_operator`` lets a scripted input drive the leader (emulated robots);
    ``on_live`` also gets the live figures (a viewer); ``recorder`` (a
    :class:`stereotrack.recording.Recorder`) records both robots; ``on_sessions(sessions,
    stack)`` once the sessions are made (the remote link wires itself in);
    ``on_recording(recorder)`` once the recorder's writer runs (the video records into it);
    ``realtime``
    (:class:`~stereotrack.rsi.timing.realtime.RealtimeSettings`): the server's; ``ros2`` (a
    :class:`stereotrack.ros2.Ros2Bridge`) publishes both robots; ``target``: leader (the
    commanded feedforward), vision or fused (:mod:`stereotrack.cell.vision_target`) from
    ``camera`` (a :class:`~stereotrack.cell.camera_feed.CameraFeed`, closed at the end; None:
    the emulated camera, for emulated robots only); ``target_source``: the follower's target
    source instead of the leader's point (``--target ros2``; ``target`` is then not used)."""
    from contextlib import ExitStack

    from stereotrack.cell.assemble import assemble
    from stereotrack.rsi.pc.server import RsiServer, server_options
    from stereotrack.rsi.protocol.udp import UdpEndpoint

    operator = operator or operator_input(
        cell, input_kind, scripted_leader_no_operator=scripted_leader_no_operator)
    with ExitStack() as stack:
        stack.callback(operator.close)
        if camera is not None:
            stack.callback(camera.close)
        sessions = assemble(cell, operator, local=local, duration_s=duration_s,
                            t0_s=time.perf_counter(),
                            estimate="commanded" if target == "leader" else target,
                            camera=camera, target_source=target_source)
        close_source = getattr(sessions.follower.source, "close", None)
        if close_source is not None:
            stack.callback(close_source)
        if on_sessions is not None:
            on_sessions(sessions, stack)
        ep_f = stack.enter_context(UdpEndpoint(cell.follower.server_ip, cell.follower.port))
        ep_l = stack.enter_context(UdpEndpoint(cell.leader.server_ip, cell.leader.port))
        server = RsiServer(sessions.follower, ep_f, server_options(duration_s, realtime),
                           others=((sessions.leader, ep_l),))
        log.info("cell %s: follower on %s:%d, leader on %s:%d, input %s", cell.name,
                 *ep_f.address, *ep_l.address, input_kind or cell.operator.input)

        def start() -> None:  # the loop runs: Ctrl-C brakes both robots from here
            print(f"stereotrack cell run: follower {ep_f.address[0]}:{ep_f.address[1]}, leader "
                  f"{ep_l.address[0]}:{ep_l.address[1]}", flush=True)
            sessions.drive.t0_s = time.perf_counter()
            if on_start is not None:
                on_start()

        printer = LivePrinter(f"waiting for the robots: the follower "
                              f"({_sender(cell.follower.robot_ip, local)}) on "
                              f"{_at(ep_f.address)}, the leader "
                              f"({_sender(cell.leader.robot_ip, local)}) on {_at(ep_l.address)}")

        def live(f: Any) -> None:
            if on_live is not None:
                on_live(f)
            printer(f)

        if recorder is not None:
            recorder.attach_server(server)
            if on_recording is not None:
                on_recording(recorder)
        if ros2 is not None:
            ros2.attach_server(server)
        follower_summary = server.run(on_start=start, on_live=live,
                                      live_interval_s=0.05 if on_live is not None else 1.0)
        if recorder is not None:
            recorder.finish_server(server, follower_summary)
        leader_summary = sessions.leader.stats.summary(sessions.leader.link)
        silent = server.silent_at_end_s
        figures = getattr(sessions.follower.source, "figures", None)
    return CellRunSummary(follower_summary, leader_summary, tuple(sessions.drive.dead_man.stops),
                          sessions.drive.lost, server.run_s, (silent[0], silent[1]),
                          (_at(ep_f.address), _at(ep_l.address)), local, target,
                          None if figures is None else figures())


def _at(address: tuple[str, int]) -> str:
    return f"{address[0]}:{address[1]}"


def _sender(robot_ip: str, local: bool) -> str:
    return "any sender" if local else robot_ip


class LivePrinter:
    """The live line once a second, with figures only when there are some: before the first
    datagram ``waiting`` once; a silence of the follower once ("no datagram since"), the
    figures again when it comes back."""

    def __init__(self, waiting: str) -> None:
        self.waiting = waiting
        self._second = -1
        self._said: str | None = None

    def __call__(self, f: Any) -> None:
        import math

        if int(f.t_s) == self._second:
            return
        self._second = int(f.t_s)
        if f.datagrams == 0 or not math.isfinite(f.reply_p99_us):
            said = "waiting" if f.datagrams == 0 else "silent"
            if said != self._said:
                self._said = said
                print(self.waiting if said == "waiting" else
                      f"t {f.t_s:6.1f} s  no datagram from the follower in the last second",
                      flush=True)
            return
        self._said = None
        err = f"{f.angle_error_deg:6.2f}" if math.isfinite(f.angle_error_deg) else "   -  "
        print(f"t {f.t_s:6.1f} s  follower reply p99 {f.reply_p99_us:5.0f} us  Delay "
              f"{f.robot_delay}  clamps {f.clamps}  pointing error {err} deg  target "
              f"{f.watchdog}", flush=True)
