"""The leader robot's own RSI stream as the follower's target (``--leader-listen HOST:PORT``).

The leader is monitored only: each of its datagrams is answered at once with zero correction
(it keeps following its own program or operator), and its measured axes go through its forward
kinematics and base pose:

    p_follower_base = T_fb_lb * FK_leader(AIPos) * p_tool

(``T_fb_lb``: the leader base in the follower's base frame, given by the leader ``Robot``'s
``T_world_base``; ``p_tool``: the target point in the leader's tool0 frame, default its origin).
Invalid datagrams (NaN, garbage, another sender) and measured positions out of the leader's
range are counted and do not update the target, so the watchdog holds the follower when the
leader goes silent or sends nonsense. Reads never block. Each answer is sent before the forward
kinematics of its datagram runs (a few hundred microseconds less for the leader to wait).
"""

from __future__ import annotations

import logging
import math
import time
from collections import Counter, deque
from typing import Any, NamedTuple

import numpy as np

from stereotrack.robot import Robot
from stereotrack.rsi.errors import DatagramError
from stereotrack.rsi.pc.targets import TargetState
from stereotrack.rsi.protocol.codec import IpocOnlyDatagram, RobDatagram, SenFormatter, parse_rob
from stereotrack.rsi.protocol.udp import UdpEndpoint
from stereotrack.rsi.timing.samples import SampleRing

__all__ = ["LeaderRsiTarget", "LeaderSample"]

log = logging.getLogger(__name__)


class LeaderSample(NamedTuple):
    t_s: float
    """Server clock at arrival."""
    ipoc: int
    q_rad: np.ndarray
    p_m: np.ndarray
    """Target point in the follower's base frame."""


class LeaderRsiTarget:
    """Target source fed by the leader's RSI datagrams.

    Args:
        endpoint: bound socket the leader sends to.
        robot: the leader, placed at its base pose in the follower's base frame, camera frame
            = the frame carrying the target (tool0).
        formatter: answers in the leader's RSI context (its SENTYPE and correction tag).
        address: accept only this sender host (None: the first sender).
        p_tool_m: the target point in that frame.
        history: how many samples to keep for an estimator (``samples``).
    """

    def __init__(self, endpoint: UdpEndpoint, robot: Robot, formatter: SenFormatter, *,
                 address: str | None = None, p_tool_m: np.ndarray | None = None,
                 history: int = 256, max_per_poll: int = 16) -> None:
        endpoint.settimeout(0.0)
        self.endpoint = endpoint
        self.robot = robot
        self.formatter = formatter
        self.address = address
        self.p_tool_m = np.zeros(3) if p_tool_m is None else np.asarray(p_tool_m, dtype=float)
        self.max_per_poll = max_per_poll
        self.samples: deque[LeaderSample] = deque(maxlen=history)
        self.peer: tuple[str, int] | None = None
        self.received = 0
        self.answered = 0
        self.rejected: Counter[str] = Counter()
        self.foreign = 0
        self.out_of_range = 0
        self.reply_ns = SampleRing(1 << 18)
        self._state: TargetState | None = None
        self._t_fresh: float | None = None
        self.recorder: Any = None
        """Called with (datagram, its arrival [perf_counter s], reply latency ns or None, tool
        point or None) after each answer and its forward kinematics (a recording; it must not
        block)."""
        self.publisher: Any = None
        """The same, for live publishing (the ROS 2 bridge's tap), beside a recording's."""

    def poll(self, t_s: float) -> None:
        """Answer what has arrived, each answer sent before its forward kinematics is run."""
        for _ in range(self.max_per_poll):
            r = self.endpoint.recv()
            if r is None:
                return
            t0 = r.t_kernel_ns if r.t_kernel_ns is not None else r.t_user_ns
            accepted = self._accept(r.data, r.address)
            if accepted is None:
                continue
            reply, msg = accepted
            t_ready = time.time_ns()
            sent = self.endpoint.send(reply, r.address)
            if sent:
                self.answered += 1
                self.reply_ns.add(t_ready - t0)
            t_s = time.perf_counter()
            self._update(msg, t_s)
            if self.recorder is not None or self.publisher is not None:
                state = self._state if self._t_fresh == t_s else None
                t_arrival = t_s - max(0, time.time_ns() - t0) * 1e-9  # as the follower's
                args = (msg, t_arrival, t_ready - t0 if sent else None,
                        None if state is None else state.p_m)
                if self.recorder is not None:
                    self.recorder(*args)
                if self.publisher is not None:
                    self.publisher(*args)

    def handle(self, data: bytes, address: tuple[str, int], t_s: float) -> bytes | None:
        """Take one datagram; returns the zero-correction answer (None: do not answer)."""
        accepted = self._accept(data, address)
        if accepted is None:
            return None
        reply, msg = accepted
        self._update(msg, t_s)
        return reply

    def _accept(self, data: bytes, address: tuple[str, int]
                ) -> tuple[bytes, RobDatagram] | None:
        """Sender check and parse: the answer and the datagram (None: do not answer)."""
        self.received += 1
        if (self.peer is not None and address != self.peer) or (
                self.peer is None and self.address is not None and address[0] != self.address):
            self.foreign += 1
            return None
        try:
            msg = parse_rob(data, cartesian=False)  # only AIPos is used
        except DatagramError as exc:
            self.rejected[exc.reason] += 1
            if sum(self.rejected.values()) <= 5:
                log.warning("leader: %s", exc)
            return None
        if self.peer is None:
            self.peer = address
            log.info("leader: locked onto %s:%d", *address)
        if isinstance(msg, IpocOnlyDatagram):
            return None
        return self.formatter.zero(msg.ipoc), msg

    def _update(self, msg: RobDatagram, t_s: float) -> None:
        """The target from the leader's measured axes (forward kinematics), when in range."""
        q = np.radians(msg.aipos_deg)
        if q.shape != (self.robot.n_joints,) or np.any(
                (q < self.robot.lower_rad - 1e-9) | (q > self.robot.upper_rad + 1e-9)):
            self.out_of_range += 1
            return
        x, R = self.robot.camera_pose(q)
        p = x + R @ self.p_tool_m
        self._state = TargetState(p, None)
        self._t_fresh = t_s
        self.samples.append(LeaderSample(t_s, msg.ipoc, q, p))

    def position_at(self, t_s: float) -> TargetState | None:
        return self._state

    def age_s(self, t_s: float) -> float:
        return math.inf if self._t_fresh is None else max(0.0, t_s - self._t_fresh)

    def filenos(self) -> tuple[int, ...]:
        return (self.endpoint.fileno(),)

    def summary(self) -> dict[str, Any]:
        p = self.reply_ns.percentiles()
        return {"received": self.received, "answered": self.answered,
                "rejected": dict(self.rejected), "foreign": self.foreign,
                "out_of_range": self.out_of_range,
                "reply_p99_us": round(p.p99_us, 1) if p.count else None}

    def close(self) -> None:
        self.endpoint.close()
