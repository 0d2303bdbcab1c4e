"""The ROS 2 bridge's delivery, measured from a Cyclone DDS subscriber on loopback:
``python benchmarks/ros2_latency.py [--duration-s 20]``.

The simulated cell (both sessions against two emulated robots in this process, paced by the
wall clock, the leader scripted: ``cell run --simulated --ros2``) publishes through a
:class:`~stereotrack.ros2.bridge.Ros2Bridge`; a second participant in this process (bound to lo,
multicast off: :func:`~stereotrack.ros2.cyclone_config.loopback_config`), in a process of its
own as a ROS 2 node would be, takes ``/follower/joint_states`` in a listener callback (Cyclone's
thread, as an rclpy callback runs in an executor), noting the wall clock at each. The follower
session's tap is wrapped to note the wall clock when it ran (right after the answer:
``FollowerSession.finish``). Per message:

    latency = t_callback - t_tap        (from the answer's end to the subscriber's callback)
    pickup  = t_source - t_tap          (t_source: the bridge's DDS write, its source timestamp)

(not from the stamp: the paced loop's run clock lags the wall clock when it runs late).

Prints messages received of those published, latency and pickup p50 / p99 / max (ms), the
bridge's CPU per second of run, and the cycles the paced loop ran late. The subscriber is plain
Cyclone, not rclpy (no rmw underneath): a lower bound for an rclpy node's figure.
"""

from __future__ import annotations

import argparse
import os
import threading
import time

import numpy as np


def subscriber(domain_id: int, config: str, conn) -> None:  # noqa: ANN001
    """The subscriber's process: the (t_callback, stamp, t_source) of every message, on "stop"."""
    from cyclonedds.core import Listener, Policy, Qos
    from cyclonedds.domain import Domain, DomainParticipant
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic

    from stereotrack.ros2 import topics
    from stereotrack.ros2.messages import JointState
    from stereotrack.ros2.qos import qos_for

    domain = Domain(domain_id, config)
    dp = DomainParticipant(domain_id)
    got: list[tuple[int, int, int]] = []

    def on_data(reader: DataReader) -> None:
        t = time.time_ns()
        for s in reader.take(100):
            if s.sample_info.valid_data:
                st = s.header.stamp
                got.append((t, st.sec * 1_000_000_000 + st.nanosec,
                            s.sample_info.source_timestamp))

    name = topics.joint_states("follower")
    qos = Qos(Policy.Reliability.Reliable(0), Policy.Durability.Volatile, Policy.History.KeepAll)
    reader = DataReader(dp, Topic(dp, topics.dds_topic(name), JointState, qos=qos_for(name)),
                        qos=qos, listener=Listener(on_data_available=on_data))
    conn.send("ready")
    while reader.get_subscription_matched_status().current_count < 1:
        time.sleep(0.01)
    conn.send("matched")
    want = conn.recv()
    t_end = time.monotonic() + 30.0
    while len(got) < want and time.monotonic() < t_end:
        time.sleep(0.01)
    conn.send(np.array(got, dtype=np.int64))
    del reader, dp, domain


def main() -> None:
    import multiprocessing as mp

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration-s", type=float, default=20.0)
    ap.add_argument("--poll-ms", type=float, default=1.0, help="the bridge's poll period")
    args = ap.parse_args()

    from stereotrack.cell import load_cell_file
    from stereotrack.cell.run import operator_input
    from stereotrack.remote.sim_cell import SimulatedCell
    from stereotrack.ros2 import Ros2Bridge, Ros2Options, loopback_config

    domain_id = 200 + os.getpid() % 30
    config = loopback_config()
    ctx = mp.get_context("spawn")
    conn, child = ctx.Pipe()
    proc = ctx.Process(target=subscriber, args=(domain_id, config, child), daemon=True)
    proc.start()
    assert conn.recv() == "ready"
    cell = load_cell_file(None)
    sim = SimulatedCell(cell, operator_input(cell, "scripted", scripted_leader_no_operator=True))
    with Ros2Bridge(Ros2Options(domain_id=domain_id, config=config,
                                poll_s=args.poll_ms / 1e3)) as bridge:
        bridge.attach(sim.sessions.follower, sim.sessions.leader)
        follower = sim.sessions.follower
        tap = follower.publisher
        t_tap: dict[int, int] = {}
        offset_ns = bridge.clock_offset_ns

        def timed(session) -> None:  # noqa: ANN001
            tap(session)
            last = session.last
            if last is not None:
                t_tap.setdefault(offset_ns + int(last.t_s * 1e9), time.time_ns())

        follower.publisher = timed
        assert conn.recv() == "matched"
        sim.run_paced(args.duration_s, threading.Event())
        rows = bridge._rings["follower"].pushed
        conn.send(rows)
        a = conn.recv()
    proc.join(10.0)
    report = bridge.report
    received = len(a)
    tapped = np.array([t_tap.get(int(stamp), -1) for stamp in a[:, 1]], dtype=np.int64)
    a, tapped = a[tapped >= 0], tapped[tapped >= 0]
    latency_ms = (a[:, 0] - tapped) / 1e6
    pickup_ms = (a[:, 2] - tapped) / 1e6
    print(f"follower joint states: {received} received of {rows} published ({len(tapped)} "
          "matched to their tap) "
          f"({sim.cycles} cycles, {sim.late_cycles} run late, max lag {sim.max_lag_s * 1e3:.1f} "
          f"ms)")
    for label, v in (("latency", latency_ms), ("pickup", pickup_ms)):
        p50, p99 = np.percentile(v, [50, 99])
        print(f"{label:8s} p50 {p50:6.2f} ms  p99 {p99:6.2f} ms  max {v.max():6.2f} ms")
    if report is not None:
        print(f"bridge: {sum(report.published.values())} messages, "
              f"{report.cpu_s:.2f} s CPU ({report.cpu_s / args.duration_s:.1%} of a core, with "
              "its start), rows dropped " + str(report.ring_dropped))


if __name__ == "__main__":
    main()
