"""The cell on ROS 2 over loopback (stereotrack.ros2.bridge): a second Cyclone DDS participant
in this process, bound to lo with multicast off and 127.0.0.1 as its peer (the bridge's process
the same), receives every published kind from a short simulated run, all of the follower's joint
states; a target it publishes on /stereotrack/target_in drives the follower, which holds once it
stops; NaN, unknown frames and a flood are dropped and counted, never followed. Every wait is
for a match or for messages (a deadline only fails the test). Real rclpy nodes (ROS 2 Kilted and
Jazzy wheels in a venv of their own) are not in these tests."""

from __future__ import annotations

import importlib.util
import math
import os
import threading
import time

import numpy as np
import pytest

pytest.importorskip("cyclonedds", reason="the extra 'ros2' (cyclonedds) is not installed")

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import Domain, DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402

from stereotrack.cell import load_cell_file  # noqa: E402
from stereotrack.cell.run import operator_input  # noqa: E402
from stereotrack.remote.sim_cell import SimulatedCell  # noqa: E402
from stereotrack.ros2 import (  # noqa: E402
    Ros2Bridge,
    Ros2Options,
    loopback_config,
    topics,  # noqa: E402
)
from stereotrack.ros2 import messages as m  # noqa: E402
from stereotrack.ros2.qos import default_qos, qos_for  # noqa: E402
from stereotrack.rsi.pc.watchdog import WatchdogState  # noqa: E402

DEADLINE_S = 60.0
"""A wait that has not seen its match or its messages by then fails (a loaded machine)."""
DOMAIN = 100 + os.getpid() % 50
"""This file's domain (100..149; the rclpy test's are 150..199: two test files at once never
share one)."""
CONFIG = loopback_config()
KINDS = {topics.joint_states("follower"): m.JointState,
         topics.joint_states("leader"): m.JointState, topics.TF: m.TFMessage,
         topics.TF_STATIC: m.TFMessage, topics.TARGET: m.PointStamped,
         topics.TARGET_MEASURED: m.PointStamped,
         topics.robot_description("follower"): m.String,
         topics.robot_description("leader"): m.String,
         topics.POINTING_ERROR: m.Float64, topics.DIAGNOSTICS: m.DiagnosticArray}
P_WORLD = (2.9, 0.3, 1.5)
"""The external target: in front of the follower's camera, near the leader's tool."""


@pytest.fixture(scope="module")
def participant():
    domain = Domain(DOMAIN, CONFIG)
    dp = DomainParticipant(DOMAIN)
    yield dp
    del dp, domain


def wait_for(what: str, condition) -> None:
    t_end = time.monotonic() + DEADLINE_S
    while not condition():
        if time.monotonic() > t_end:
            pytest.fail(f"no {what} in {DEADLINE_S:.0f} s")
        time.sleep(0.005)


def reader(dp, name: str, kind: type, namespace: str = "") -> DataReader:
    """Every sample kept (the history unbounded), the topic's durability."""
    durability = (Policy.Durability.TransientLocal if name in topics.LATCHED
                  else Policy.Durability.Volatile)
    qos = Qos(Policy.Reliability.Reliable(0), durability, Policy.History.KeepAll)
    return DataReader(dp, Topic(dp, topics.dds_topic(name, namespace), kind,
                                qos=qos_for(name)), qos=qos)


def target_writer(dp) -> DataWriter:
    qos = default_qos()
    return DataWriter(dp, Topic(dp, topics.dds_topic(topics.TARGET_IN), m.PointStamped, qos=qos),
                      qos=qos)


def point(p, frame: str = "world", t_ns: int | None = None) -> m.PointStamped:
    return m.PointStamped(m.Header(m.stamp_of(time.time_ns() if t_ns is None else t_ns), frame),
                          m.Point(*p))


def simulated_cell(target=None) -> SimulatedCell:
    cell = load_cell_file(None)
    return SimulatedCell(cell, operator_input(cell, "scripted", scripted_leader_no_operator=True),
                         target=target)


class Taken:
    """A reader's valid samples, taken as they come."""

    def __init__(self, r: DataReader) -> None:
        self.reader = r
        self.samples: list = []

    def take(self) -> int:
        self.samples += [s for s in self.reader.take(1000) if s.sample_info.valid_data]
        return len(self.samples)


def test_every_published_kind_arrives_all_the_follower_joint_states(participant):
    namespace = "/cell_a"
    readers = {name: Taken(reader(participant, name, kind, namespace))
               for name, kind in KINDS.items()}
    sim = simulated_cell()
    with Ros2Bridge(Ros2Options(domain_id=DOMAIN, config=CONFIG, namespace="cell_a",
                                diagnostics_hz=20.0)) as bridge:
        bridge.attach(sim.sessions.follower, sim.sessions.leader)
        for name, t in readers.items():
            wait_for(f"match on {name}", lambda t=t: t.reader.get_subscription_matched_status()
                     .current_count >= 1)
        sim.run_paced(1.0, threading.Event())
        rows = bridge._rings["follower"].pushed
        assert rows == sim.cycles > 0
        follower = readers[topics.joint_states("follower")]
        wait_for("every follower joint state", lambda: follower.take() >= rows)
        for name, t in readers.items():
            wait_for(f"a message on {name}", lambda t=t: t.take() >= 1)
        diagnostics = readers[topics.DIAGNOSTICS]
        wait_for("a diagnostic with cycles", lambda: diagnostics.take() and any(
            kv.key == "cycles" and kv.value != "0" for s in diagnostics.samples
            for st in s.status for kv in st.values))
    report = bridge.report
    assert report is not None and report.ring_dropped == {"follower": 0, "leader": 0}
    assert len(follower.samples) == rows == report.published[topics.joint_states("follower")]
    js = follower.samples[-1]
    assert js.name == [f"joint_a{k}" for k in range(1, 7)]
    assert len(js.position) == 6 and len(js.velocity) == 6
    assert all(map(math.isfinite, js.position + js.velocity))
    q_last = sim.sessions.follower.last.q_measured_rad
    np.testing.assert_allclose(js.position, q_last)
    stamps = [s.header.stamp.sec + 1e-9 * s.header.stamp.nanosec for s in follower.samples]
    assert all(b > a for a, b in zip(stamps, stamps[1:], strict=False))
    assert abs(stamps[-1] - time.time()) < 30.0  # the wall clock
    static = readers[topics.TF_STATIC].samples[0].transforms
    children = {t.child_frame_id for t in static}
    assert {"follower/base_link", "leader/base_link", "follower/camera"} <= children
    moving = {t.child_frame_id for s in readers[topics.TF].samples for t in s.transforms}
    assert {f"{r}/link_{k}" for r in ("follower", "leader") for k in range(1, 7)} <= moving
    assert "stereotrack/target" in moving
    target = readers[topics.TARGET].samples[-1]
    assert target.header.frame_id == "world" and math.isfinite(target.point.x)
    errors = [s.data for s in readers[topics.POINTING_ERROR].samples]
    assert all(map(math.isfinite, errors)) and 0.0 <= errors[-1] < 180.0
    for role in ("follower", "leader"):
        urdf = readers[topics.robot_description(role)].samples[0].data
        assert "<robot" in urdf and 'name="link_6"' in urdf
        assert ("<mesh" in urdf) == (importlib.util.find_spec("rtbdata") is not None)
    names = {st.name for s in readers[topics.DIAGNOSTICS].samples for st in s.status}
    assert names == {"stereotrack/follower", "stereotrack/leader"}


def test_an_external_target_drives_the_follower_which_holds_when_it_stops(participant):
    writer = target_writer(participant)
    with Ros2Bridge(Ros2Options(domain_id=DOMAIN, config=CONFIG)) as bridge:
        source = bridge.target_source()
        sim = simulated_cell(target=source)
        bridge.attach(sim.sessions.follower, sim.sessions.leader)
        wait_for("the bridge's target reader", lambda: writer.get_publication_matched_status()
                 .current_count >= 1)
        writer.write(point(P_WORLD))
        wait_for("the first target in the ring", lambda: (source.poll(0.0), source.position_at(
            0.0))[1] is not None)
        publishing = [True]

        def publish() -> None:  # every 5 cycles (20 ms) while publishing
            if publishing[0]:
                writer.write(point(P_WORLD))

        sim.run_paced(2.0, threading.Event(), on_cycle=publish)
        follower = sim.sessions.follower
        np.testing.assert_allclose(follower.target_used.p_m, P_WORLD)  # base = world here
        assert follower.watchdog.state is WatchdogState.FRESH
        assert math.degrees(follower.last.angle_error_rad) < 2.0
        publishing[0] = False
        sim.run_paced(0.5, threading.Event(), on_cycle=publish)
        assert follower.watchdog.state is WatchdogState.STALE
        assert follower.watchdog.stale_events == 1
        counts = bridge.target_counts()
    assert counts["taken"] == counts["received"] >= 50
    assert sum(counts["dropped"].values()) == 0


def test_bad_targets_are_dropped_counted_and_never_followed(participant):
    writer = target_writer(participant)
    with Ros2Bridge(Ros2Options(domain_id=DOMAIN, config=CONFIG,
                                max_target_rate_hz=1000.0)) as bridge:
        source = bridge.target_source()
        sim = simulated_cell(target=source)
        bridge.attach(sim.sessions.follower, sim.sessions.leader)
        wait_for("the bridge's target reader", lambda: writer.get_publication_matched_status()
                 .current_count >= 1)

        def received(n: int) -> bool:
            return bridge.target_counts().get("received", 0) >= n

        writer.write(point(P_WORLD))
        wait_for("the good target", lambda: received(1))
        bad = [point((math.nan, 0.0, 1.0)), point((0.0, math.inf, 1.0)),
               point((1.0, 2.0, 3.0), "nowhere"), point((1.0, 2.0, 3.0), ""),
               point((1.0, 2.0, 3.0), "follower/link_3"),
               point((1.0, 2.0, 3.0), t_ns=1)]  # older than the first: reordered
        for k, msg in enumerate(bad):  # one at a time: a burst of them is no flood
            writer.write(msg)
            wait_for(f"bad sample {k}", lambda k=k: received(2 + k))
        counts = bridge.target_counts()
        assert counts["taken"] == 1
        assert counts["dropped"] == {"flood": 0, "non_finite": 2, "unknown_frame": 3,
                                     "reordered": 1}
        source.poll(0.0)
        np.testing.assert_allclose(source.position_at(0.0).p_m, P_WORLD)
        t0_ns = time.time_ns()  # a 100 kHz flood by its source stamps (what the bridge
        for k in range(2000):  # judges), whatever pace a loaded machine lets this loop keep
            writer.write(point((0.0, 0.0, 5.0)), timestamp=t0_ns + 10_000 * k)
        wait_for("the flood seen", lambda: bridge.target_counts()["dropped"]["flood"] >= 10)
        assert bridge.alive
        sim.run_paced(0.2, threading.Event())
        counts = bridge.target_counts()
        assert counts["taken"] <= 1 + 49  # the flood's first window - 1 samples at most
        p = sim.sessions.follower.target_used
        assert p is None or np.all(np.isfinite(p.p_m))
    assert bridge.report is not None and bridge.report.target_in["dropped"]["flood"] >= 10


def test_cell_run_simulated_ros2_follows_a_published_target(participant, monkeypatch, capsys):
    """The command line end to end: ``cell run --simulated --ros2 --target ros2``, a target
    published here every 20 ms while it runs; its configuration from CYCLONEDDS_URI."""
    import json

    from stereotrack.cli.main import main

    monkeypatch.setenv("CYCLONEDDS_URI", CONFIG)
    writer = target_writer(participant)
    done = threading.Event()

    def publish() -> None:
        while not done.is_set():
            writer.write(point(P_WORLD))
            time.sleep(0.02)

    thread = threading.Thread(target=publish, daemon=True)
    thread.start()
    try:
        status = main(["cell", "run", "--simulated", "--ros2", "--ros-domain", str(DOMAIN),
                       "--target", "ros2", "--duration-s", "2"])
    finally:
        done.set()
        thread.join(5.0)
    out, err = capsys.readouterr()
    assert status == 0, err
    figures = json.loads(out[out.index("{"):])
    assert figures["faults"] == [] and figures["cycles"] == 500
    target = figures["follower"]["leader"]["ros2_target"]  # the source's counters
    assert target["rows_taken"] > 0 and target["taken"] == target["received"] > 0
    assert "ROS 2: published" in err and "/stereotrack/target_in:" in err


def test_a_killed_bridge_leaves_the_follower_holding_and_the_cell_running(participant):
    import signal

    writer = target_writer(participant)
    bridge = Ros2Bridge(Ros2Options(domain_id=DOMAIN, config=CONFIG))
    try:
        source = bridge.target_source()
        sim = simulated_cell(target=source)
        bridge.attach(sim.sessions.follower, sim.sessions.leader)
        wait_for("the bridge's target reader", lambda: writer.get_publication_matched_status()
                 .current_count >= 1)
        writer.write(point(P_WORLD))
        wait_for("the first target", lambda: (source.poll(0.0), source.position_at(0.0))[1]
                 is not None)
        os.kill(bridge._proc.pid, signal.SIGKILL)
        wait_for("the bridge's end", lambda: not bridge.alive)
        cycles = sim.cycles
        sim.run_paced(0.5, threading.Event(), on_cycle=lambda: writer.write(point(P_WORLD)))
        assert sim.cycles == cycles + 125 and not sim.faults()
        assert sim.sessions.follower.watchdog.state in (WatchdogState.STALE,
                                                        WatchdogState.WAITING)
        assert bridge.target_counts() == {}
    finally:
        report = bridge.close()
    assert report is None
