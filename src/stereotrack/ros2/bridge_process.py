"""The ROS 2 bridge's process: ring rows in, DDS samples out; ``/stereotrack/target_in`` in, the
target ring out (extra ``ros2``).

Every ``poll_s`` (or at once on a message of the bridge's) it drains each robot's ring and
writes, per row, the robot's ``joint_states`` and, for the follower's rows, the target
(estimated and measured) and the pointing error (:mod:`stereotrack.ros2.cycle_messages`);
``/tf`` at ``tf_rate_hz`` from the newest rows (:mod:`stereotrack.ros2.tf_tree`);
``/diagnostics`` at ``diagnostics_hz`` (:mod:`stereotrack.ros2.diagnostics`); ``/tf_static``
and each robot's ``robot_description`` (:mod:`stereotrack.ros2.robot_description`) once,
transient local. It takes the external target's samples, filters them
(:mod:`stereotrack.ros2.target_filter`) and pushes those taken into the target ring with their
arrival time. One DDS participant in ``options.domain_id``, every topic under
``options.namespace``.

Encoding runs here, never in the server's process, so the RSI answer pays nothing for it but
the tap's copy into the ring. Placed at ``options.nice`` and off the server's CPU; SIGINT and
SIGTERM are the server's (it brakes the robots, then stops the bridge).
"""

from __future__ import annotations

import contextlib
import logging
import signal
import time
from collections import Counter
from typing import Any

from stereotrack.recording.cycle_record import CycleLayout
from stereotrack.recording.ring import SharedRing
from stereotrack.ros2 import topics
from stereotrack.ros2.bridge_spec import BridgeReport, BridgeSpec
from stereotrack.ros2.cycle_messages import CycleMessages, tf_message
from stereotrack.ros2.diagnostics import RobotDiagnostics, diagnostic_array, target_in_status
from stereotrack.ros2.target_filter import TargetFilter
from stereotrack.ros2.tf_tree import TARGET_FRAME, WORLD, FrameTransform, RobotFrames

__all__ = ["bridge_main"]

log = logging.getLogger(__name__)

_TAKE = 64
"""External target samples taken per look (the reader keeps the last 10 besides)."""


def bridge_main(spec: BridgeSpec, conn: Any) -> None:
    """The process (module docstring). Messages on ``conn``: ("counts",) -> the target's
    counters; ("stop",). It answers "ready" once its writers exist and its
    :class:`~stereotrack.ros2.bridge_spec.BridgeReport` at the end."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    logging.basicConfig(format="%(levelname)s %(name)s: %(message)s")
    _place(spec)
    bridge = _Bridge(spec)
    conn.send("ready")
    try:
        bridge.run(conn)
    finally:
        report = bridge.close()
    with contextlib.suppress(BrokenPipeError, OSError):
        conn.send(report)


def _place(spec: BridgeSpec) -> None:
    import os

    from stereotrack.rsi.timing.realtime import keep_off_cpu

    try:
        os.nice(spec.options.nice)
    except OSError as exc:
        log.warning("ros2 bridge: could not set nice %d: %s", spec.options.nice, exc)
    keep_off_cpu(spec.options.server_cpu, "ROS 2 bridge")


class _Bridge:
    def __init__(self, spec: BridgeSpec) -> None:
        from cyclonedds.domain import Domain, DomainParticipant

        from stereotrack.ros2 import messages as m

        self.spec = spec
        opts = spec.options
        import os

        from stereotrack.ros2.cyclone_config import bridge_config

        config = bridge_config(opts.config, os.environ.get("CYCLONEDDS_URI"),
                               eprosima_compat=opts.eprosima_compat)
        self._domain = Domain(opts.domain_id, config) if config else None
        self.participant = DomainParticipant(opts.domain_id)
        self.published: Counter[str] = Counter()
        self._writers: dict[str, Any] = {}
        self.rings = {s.role: SharedRing(spec=s.ring) for s in spec.streams}
        self.messages = {s.role: CycleMessages(CycleLayout(s.n_joints), s.joint_names,
                                               spec.clock_offset_ns, spec.T_world_follower)
                         for s in spec.streams}
        self.frames = {s.role: RobotFrames(s.role, s.model, s.T_world_base, s.camera_frame)
                       for s in spec.streams}
        self.diagnostics = {s.role: RobotDiagnostics(s.role, CycleLayout(s.n_joints),
                                                     target=s.target) for s in spec.streams}
        self._q: dict[str, list[float]] = {}
        self._t_new: float | None = None
        """The newest row's run time since the last ``/tf`` (None: no row since)."""
        self._p_target: Any = None
        for s in spec.streams:
            self._writer(topics.joint_states(s.role), m.JointState)
        self._writer(topics.TF, m.TFMessage)
        self._writer(topics.TF_STATIC, m.TFMessage)
        self._writer(topics.TARGET, m.PointStamped)
        self._writer(topics.TARGET_MEASURED, m.PointStamped)
        self._writer(topics.POINTING_ERROR, m.Float64)
        self._writer(topics.DIAGNOSTICS, m.DiagnosticArray)
        static = [t for f in self.frames.values() for t in f.static_transforms()]
        self._write(topics.TF_STATIC, tf_message(static, time.time_ns()))
        for s in spec.streams:
            if s.description:
                name = topics.robot_description(s.role)
                self._writer(name, m.String)
                self._write(name, m.String(s.description))
        self.filter: TargetFilter | None = None
        self.target_ring: SharedRing | None = None
        self._reader: Any = None
        if spec.target_ring is not None:
            from cyclonedds.sub import DataReader
            from cyclonedds.topic import Topic

            from stereotrack.ros2.qos import qos_for

            self.filter = TargetFilter(spec.target_frames,
                                       max_rate_hz=opts.max_target_rate_hz)
            self.target_ring = SharedRing(spec=spec.target_ring)
            qos = qos_for(topics.TARGET_IN)
            topic = Topic(self.participant, topics.dds_topic(topics.TARGET_IN, opts.namespace),
                          m.PointStamped, qos=qos)
            self._reader = DataReader(self.participant, topic, qos=qos)

    def _writer(self, name: str, kind: type) -> None:
        from cyclonedds.pub import DataWriter
        from cyclonedds.topic import Topic

        from stereotrack.ros2.qos import qos_for

        qos = qos_for(name)
        topic = Topic(self.participant, topics.dds_topic(name, self.spec.options.namespace),
                      kind, qos=qos)
        self._writers[name] = DataWriter(self.participant, topic, qos=qos)

    def _write(self, name: str, msg: Any) -> None:
        self._writers[name].write(msg)
        self.published[name] += 1

    def run(self, conn: Any) -> None:
        opts = self.spec.options
        tf_every, diag_every = 1.0 / opts.tf_rate_hz, 1.0 / opts.diagnostics_hz
        next_tf = next_diag = time.monotonic()
        while True:
            if conn.poll(opts.poll_s):
                try:
                    msg = conn.recv()
                except EOFError:  # the server's process is gone
                    return
                if msg[0] == "stop":
                    self.drain()
                    return
                if msg[0] == "counts":
                    conn.send(self.target_counts())
            self.drain()
            self.take_targets()
            now = time.monotonic()
            if now >= next_tf:
                next_tf = now + tf_every
                self.publish_tf()
            if now >= next_diag:
                next_diag = now + diag_every
                self.publish_diagnostics()

    def drain(self) -> None:
        """Each ring's new rows as messages (module docstring)."""
        for s in self.spec.streams:
            rows = self.rings[s.role].drain()
            if not len(rows):
                continue
            mk, diag = self.messages[s.role], self.diagnostics[s.role]
            name = topics.joint_states(s.role)
            for row in rows.tolist():
                diag.add(row)
                js = mk.joint_state(row)
                if js is not None:
                    self._write(name, js)
                    self._q[s.role] = js.position
                self._t_new = row[mk.layout.T_S]
                if s.target:
                    point = mk.target(row)
                    if point is not None:
                        self._write(topics.TARGET, point)
                        self._p_target = (point.point.x, point.point.y, point.point.z)
                    measured = mk.target(row, measured=True)
                    if measured is not None:
                        self._write(topics.TARGET_MEASURED, measured)
                    err = mk.pointing_error(row)
                    if err is not None:
                        self._write(topics.POINTING_ERROR, err)

    def publish_tf(self) -> None:
        """The moving links at the newest joints and the target, stamped with the newest row's
        time; nothing when no row came since the last."""
        if self._t_new is None:
            return
        t_ns = next(iter(self.messages.values())).t_ns(self._t_new)
        self._t_new = None
        moving = [t for role, f in self.frames.items() if role in self._q
                  for t in f.moving_transforms(self._q[role])]
        if self._p_target is not None:
            moving.append(FrameTransform(WORLD, TARGET_FRAME, self._p_target, (0.0, 0.0, 0.0,
                                                                               1.0)))
        if moving:
            self._write(topics.TF, tf_message(moving, t_ns))

    def publish_diagnostics(self) -> None:
        statuses = [d.status(self.rings[role].dropped) for role, d in self.diagnostics.items()]
        if self.filter is not None:
            statuses.append(target_in_status(self.filter.counts()))
        self._write(topics.DIAGNOSTICS, diagnostic_array(time.time_ns(), statuses))

    def take_targets(self) -> None:
        if self._reader is None or self.filter is None or self.target_ring is None:
            return
        ring, filt = self.target_ring, self.filter
        for sample in self._reader.take(_TAKE):
            info = sample.sample_info
            if not info.valid_data:
                continue
            h, p = sample.header, sample.point
            stamp_ns = h.stamp.sec * 1_000_000_000 + h.stamp.nanosec
            p_base = filt.take(h.frame_id, (p.x, p.y, p.z), stamp_ns, info.source_timestamp)
            if p_base is not None:
                ring.push((time.perf_counter(), *p_base.tolist()))

    def target_counts(self) -> dict[str, Any]:
        return {} if self.filter is None else self.filter.counts()

    def close(self) -> BridgeReport:
        dropped = {role: ring.dropped for role, ring in self.rings.items()}
        for ring in self.rings.values():
            ring.close()
        if self.target_ring is not None:
            self.target_ring.close()
        report = BridgeReport(dict(self.published), dropped, self.target_counts(),
                              time.process_time())
        self._writers.clear()
        self._reader = None
        self.participant = None
        return report
