"""The cell on ROS 2 (``--ros2``): taps on the robots' sessions, rings, and the bridge's
process that publishes what they carry (:mod:`stereotrack.ros2.bridge_process`).

    with Ros2Bridge(Ros2Options(domain_id=0)) as bridge:
        source = bridge.target_source()   # optional, before the sessions: --target ros2
        ...                               # the sessions, with source as the follower's target
        bridge.attach_server(server)      # taps, rings, the process started
        server.run()

:meth:`Ros2Bridge.attach` puts a :class:`~stereotrack.recording.taps.SessionTap` on the
follower's session (with its target) and on a driven leader's, or a
:class:`~stereotrack.recording.taps.LeaderTap` on a monitored leader: the recording's taps, on
a hook of their own (``publisher``, beside the recorder's ``recorder``), each with a ring of its
own. The tap packs the cycle into the ring after the answer went out (1-2 us); everything else,
encoding and writing included, runs in the bridge's process. The process starts on
:meth:`attach` (it waits until the writers exist); :meth:`close` stops it and returns its
:class:`~stereotrack.ros2.bridge_spec.BridgeReport`.

The external target: :meth:`target_source` makes the ring the process pushes the accepted
samples into and the :class:`~stereotrack.ros2.target_source.Ros2Target` reading it. The
frames a sample may be in: ``world`` and each attached robot's ``<role>/base_link``.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import threading
import time
from typing import Any

import numpy as np

from stereotrack.errors import StereotrackError
from stereotrack.recording.cycle_record import CycleLayout
from stereotrack.recording.ring import SharedRing
from stereotrack.recording.taps import LeaderTap, SessionTap
from stereotrack.ros2.bridge_spec import BridgeReport, BridgeSpec, BridgeStream, Ros2Options
from stereotrack.ros2.target_source import TARGET_ROW, Ros2Target
from stereotrack.ros2.tf_tree import WORLD
from stereotrack.stopping import end_worker, start_worker

__all__ = ["Ros2Bridge"]

log = logging.getLogger(__name__)

_START_TIMEOUT_S = 60.0
_STOP_TIMEOUT_S = 10.0
_COUNTS_TIMEOUT_S = 1.0


class Ros2Bridge:
    """Args: options (:class:`~stereotrack.ros2.bridge_spec.Ros2Options`)."""

    def __init__(self, options: Ros2Options | None = None) -> None:
        self.options = options or Ros2Options()
        self.report: BridgeReport | None = None
        self.clock_offset_ns = time.time_ns() - time.perf_counter_ns()
        self._rings: dict[str, SharedRing] = {}
        self._streams: list[BridgeStream] = []
        self._hooks: list[Any] = []
        self._target_ring: SharedRing | None = None
        self._proc: Any = None
        self._conn: Any = None
        self._lock = threading.Lock()

    # -- set-up ------------------------------------------------------------------------------
    def target_source(self, inner: Any = None) -> Ros2Target:
        """The follower's target from ``/stereotrack/target_in`` (module docstring); ``inner``:
        a source polled alongside (:class:`~stereotrack.ros2.target_source.Ros2Target`)."""
        if self._target_ring is not None:
            raise StereotrackError("the ROS 2 bridge already has a target source")
        if self._proc is not None:
            raise StereotrackError("the ROS 2 bridge runs: make its target source before")
        self._target_ring = SharedRing(256, TARGET_ROW, "f8")
        return Ros2Target(self._target_ring, self.target_counts, inner)

    def _stream(self, role: str, robot: Any, *, target: bool) -> SharedRing:
        if role in self._rings:
            raise StereotrackError(f"the ROS 2 bridge already has a {role} stream")
        ring = SharedRing(self.options.capacity, CycleLayout(robot.n_joints).width, "f8")
        self._rings[role] = ring
        fid = getattr(robot, "_frame_id", None)
        camera = None if fid is None or not target else str(robot.model.frames[fid].name)
        from stereotrack.ros2.robot_description import robot_description

        self._streams.append(BridgeStream(role, ring.spec, robot.n_joints,
                                          tuple(robot.joint_names), robot.model,
                                          np.asarray(robot.T_world_base, dtype=float).copy(),
                                          camera, target, robot_description(str(robot.name))))
        return ring

    def attach(self, follower: Any, leader: Any = None) -> None:
        """Taps on the follower's session and the leader (a driven robot's session, or a
        monitored :class:`~stereotrack.rsi.pc.leader.LeaderRsiTarget`; None: none), then start
        the process."""
        from stereotrack.rsi.pc.leader import LeaderRsiTarget

        ring = self._stream("follower", follower.robot, target=True)
        follower.publisher = SessionTap(ring, CycleLayout(follower.robot.n_joints), target=True)
        self._hooks.append(follower)
        if leader is not None:
            ring = self._stream("leader", leader.robot, target=False)
            layout = CycleLayout(leader.robot.n_joints)
            leader.publisher = (LeaderTap(ring, layout) if isinstance(leader, LeaderRsiTarget)
                                else SessionTap(ring, layout, target=False))
            self._hooks.append(leader)
        self.start()

    def attach_server(self, server: Any) -> None:
        """:meth:`attach` on the server's follower and its leader: the first further driven
        robot, else the monitored leader its target source reads (an estimate's inner one)."""
        from stereotrack.rsi.pc.leader import LeaderRsiTarget

        leader = server.others[0][0] if server.others else None
        if leader is None:
            source = server.session.source
            while source is not None and not isinstance(source, LeaderRsiTarget):
                source = getattr(source, "inner", None)
            leader = source
        cpu = getattr(getattr(server, "options", None), "cpu", None)
        if cpu is not None:
            from dataclasses import replace

            self.options = replace(self.options, server_cpu=cpu)
        self.attach(server.session, leader)

    def _target_frames(self) -> dict[str, Any]:
        """Frame -> T_base_frame (the follower's base): ``world`` and each robot's root."""
        T_wf = next(s.T_world_base for s in self._streams if s.role == "follower")
        T_fw = np.linalg.inv(T_wf)
        return {WORLD: T_fw, **{f"{s.role}/base_link": T_fw @ s.T_world_base
                                for s in self._streams}}

    def start(self) -> None:
        """Start the process (waits until its writers exist)."""
        if self._proc is not None:
            return
        T_wf = next(s.T_world_base for s in self._streams if s.role == "follower")
        spec = BridgeSpec(self.options, tuple(self._streams),
                          None if self._target_ring is None else self._target_ring.spec,
                          self._target_frames(), self.clock_offset_ns, T_wf)
        from stereotrack.ros2.bridge_process import bridge_main

        ctx = mp.get_context("spawn")
        parent, child = ctx.Pipe()
        self._proc = ctx.Process(target=bridge_main, name="stereotrack-ros2", daemon=True,
                                 args=(spec, child))
        start_worker(self._proc)
        child.close()
        self._conn = parent
        try:
            ready = parent.poll(_START_TIMEOUT_S) and parent.recv() == "ready"
        except (EOFError, OSError):  # the process ended (its error is in its log)
            ready = False
        if not ready:
            self._end_process()
            raise StereotrackError("the ROS 2 bridge did not start (is the extra 'ros2' "
                                   "installed? its error is logged above)")
        log.info("ROS 2: domain %d%s", self.options.domain_id,
                 f", namespace {self.options.namespace}" if self.options.namespace else "")

    # -- while it runs -------------------------------------------------------------------------
    def target_counts(self) -> dict[str, Any]:
        """The external target's counters, asked of the process ({}: not running, no answer)."""
        with self._lock:
            if self._conn is None:
                return {} if self.report is None else dict(self.report.target_in)
            try:
                self._conn.send(("counts",))
                if self._conn.poll(_COUNTS_TIMEOUT_S):
                    answer = self._conn.recv()
                    return answer if isinstance(answer, dict) else {}
            except (EOFError, BrokenPipeError, OSError):
                pass
            return {}

    @property
    def alive(self) -> bool:
        return self._proc is not None and self._proc.is_alive()

    # -- the end -----------------------------------------------------------------------------
    def close(self) -> BridgeReport | None:
        """Taps off, the process drains its rings and stops (waits for it)."""
        for obj in self._hooks:
            obj.publisher = None
        self._hooks.clear()
        with self._lock:
            if self._conn is not None:
                try:
                    self._conn.send(("stop",))
                    while self._conn.poll(_STOP_TIMEOUT_S):
                        answer = self._conn.recv()
                        if isinstance(answer, BridgeReport):
                            self.report = answer
                            break
                except (EOFError, BrokenPipeError, OSError) as exc:
                    log.error("the ROS 2 bridge ended early: %s", exc)
            self._end_process()
        for ring in self._rings.values():
            ring.close()
        self._rings.clear()
        if self._target_ring is not None:
            self._target_ring.close()
            self._target_ring = None
        if self.report is not None:
            log.info("ROS 2: published %d messages (%d rows dropped)",
                     sum(self.report.published.values()), sum(self.report.ring_dropped.values()))
        return self.report

    def _end_process(self) -> None:
        proc, self._proc = self._proc, None
        if self._conn is not None:
            self._conn.close()
            self._conn = None
        if proc is not None:
            end_worker(proc, _STOP_TIMEOUT_S)

    def __enter__(self) -> Ros2Bridge:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
