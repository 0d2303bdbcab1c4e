"""The cell on the remote link: the leader driven by the station's set-points, the follower
pointing on its own, the status, state and camera image sent back.

* :func:`attach_remote`: wires a remote operator input and the link into a cell's sessions (the
  real cell, ``stereotrack cell run --remote``, and the simulated one alike);
* :func:`serve_simulated_cell`: the simulated cell (:class:`~stereotrack.remote.sim_cell.
  SimulatedCell`, no robots) on the wall clock behind a Zenoh endpoint, until stopped; returns
  :class:`RemoteCellRecord` with the figures (pointing error, each dead-man stop against its
  braking bound, the set-points applied and when, the messages dropped).

Both listen with ``security`` (:class:`~stereotrack.remote.link_security.LinkSecurity`: mutual
TLS and access control; None: plain, ``--insecure``), and count the far sides
(:class:`~stereotrack.remote.peer_watch.PeerWatch`: ``peers`` in the figures).
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from stereotrack.remote.applied import AppliedRecorder
from stereotrack.remote.cell_link import CellLink, snapshot_of
from stereotrack.remote.peer_watch import PeerWatch
from stereotrack.remote.remote_input import RemoteOperatorInput

__all__ = ["RemoteCellRecord", "attach_remote", "serve_simulated_cell"]

log = logging.getLogger(__name__)

APPLIED_KEPT = 200_000
"""Set-points kept applied by the simulated cell (its demo's command latency): two tuples each,
about 240 bytes; at the station's 50 a second, some 43 MB in an hour (a soak's cell grew by
46 MB over one before the real cell kept none)."""


@dataclass(frozen=True)
class RemoteCellRecord:
    pointing_max_deg: float
    pointing_rms_deg: float
    stops: list[Any]
    applied: list[tuple[int, float]]
    """(seq, wall clock) of each set-point's first leader answer."""
    dropped: dict[str, int]
    received: int
    accepted: int
    cycles: int
    late_cycles: int
    images_sent: int
    faults: tuple[str, ...]
    extra: dict[str, Any] = field(default_factory=dict)


def attach_remote(cell: Any, sessions: Any, session: Any, remote: RemoteOperatorInput, *,
                  image: bool = True, video: Any = None, keep_applied: int = APPLIED_KEPT
                  ) -> tuple[AppliedRecorder, CellLink]:
    """The leader's planner wrapped (:class:`AppliedRecorder`, keeping the first
    ``keep_applied`` set-points applied and when: the simulated cell's figures; 0 on the real
    cell, which runs for hours and reports none of them) and the link (not started);
    ``video``: a :class:`~stereotrack.video.video_spec.VideoSpec` (None: the JPEG image)."""
    remote.attach(sessions.drive)
    recorder = AppliedRecorder(sessions.drive, remote, keep=keep_applied)
    sessions.leader.planner = recorder
    snapshot = lambda: snapshot_of(sessions)  # noqa: E731
    sender = None
    if video is not None:
        from stereotrack.remote.cell_video import open_video_sender

        def joints() -> tuple[Any, Any] | None:
            snap = snapshot()
            if snap.q_follower_rad is None or snap.q_leader_rad is None:
                return None
            return snap.q_follower_rad, snap.q_leader_rad

        sender = open_video_sender(video, cell, joints)
    link = CellLink(session, cell, remote, recorder, snapshot, image=image, video=sender)
    return recorder, link


def _watch(session: Any, security: Any) -> PeerWatch:
    if security is None:
        log.warning("link: --insecure: no authentication, no encryption: anyone who reaches "
                    "the endpoint can drive the leader")
        return PeerWatch(session, ())
    from stereotrack.remote.handshake_watch import watch_handshakes

    return PeerWatch(session, security.peer_cns, security.revoked_cns, watch_handshakes())


def serve_simulated_cell(cell: Any, endpoint: str, *, duration_s: float | None = None,
                         stop: threading.Event | None = None, ready: Any = None,
                         image: bool = True, rt_priority: int | None = None,
                         security: Any = None, brake: Any = None,
                         video: Any = None, ros2: Any = None, target: str = "leader",
                         target_source: Any = None) -> RemoteCellRecord:
    """The simulated cell listening on ``endpoint`` (module docstring); ``ready()`` is called
    once it listens and runs; ``rt_priority``: its control loop's SCHED_FIFO priority;
    ``brake``: :meth:`~stereotrack.remote.sim_cell.SimulatedCell.run_paced`'s (what the brake
    did is then the record's ``extra["stop_outcome"]``); ``ros2`` (a
    :class:`stereotrack.ros2.Ros2Bridge`) publishes both robots; ``target``: leader (the
    commanded feedforward), vision or fused (the emulated camera,
    :mod:`stereotrack.cell.vision_target`: its figures are the record's ``extra["vision"]``);
    ``target_source``: the follower's target source instead of the leader's point
    (``--target ros2``)."""
    from stereotrack.cell.dry_run import figures
    from stereotrack.remote.session import open_session
    from stereotrack.remote.sim_cell import SimulatedCell
    from stereotrack.remote.stop_figures import stop_figures
    from stereotrack.rsi.pc.server import stop_outcome

    stop = stop or threading.Event()
    remote = RemoteOperatorInput(cell.name, cell.operator.dead_man_s)
    sim = SimulatedCell(cell, remote, "commanded" if target == "leader" else target,
                        target=target_source)
    remote.control_clock = sim.robot_clock  # the robots' clock (remote_input's docstring)
    try:
        session = open_session(listen=(endpoint,), security=security)
    except BaseException:
        sim.sessions.follower.source.close()
        raise
    try:
        watch = _watch(session, security)
        recorder, link = attach_remote(cell, sim.sessions, session, remote, image=image,
                                       video=video)
        if ros2 is not None:
            ros2.attach(sim.sessions.follower, sim.sessions.leader)
        with link:
            if ready is not None:
                ready()
            sim.run_paced(duration_s, stop, rt_priority=rt_priority, brake=brake)
        t0 = sim.sessions.drive.t0_s
        watch.close()
    finally:
        session.close()
        sim.sessions.follower.source.close()  # an image target's camera process
    s = sim.sessions
    braked = brake is not None and brake.is_set() and stop.is_set()
    outcome = stop_outcome((s.follower, s.leader)) if braked else None
    f_rep, l_rep = sim.follower.report(), sim.leader.report()
    fig = figures(cell, s, sim.estimate, cell.follower.controller, f_rep, l_rep, None,
                  sim.cycles * sim.period_s, faults=sim.faults())
    # the dead-man's times (since t0) are the emulated robots' (sim_cell's docstring)
    resumes = [tr.t_s - t0 for tr in recorder.transitions if tr.following]
    stops = stop_figures(cell, s.leader_robot, np.array(l_rep.trace),
                         list(s.drive.dead_man.stops), resumes)
    log.info("simulated cell: %d cycles (%d late), %d set-points accepted of %d", sim.cycles,
             sim.late_cycles, remote.accepted, remote.received)
    return RemoteCellRecord(
        fig.pointing_max_deg, fig.pointing_rms_deg, stops, list(recorder.applied_wall),
        dict(remote.dropped), remote.received, remote.accepted, sim.cycles, sim.late_cycles,
        link.images_sent, fig.faults,
        {"t0_s": t0, "transitions": [tuple(tr) for tr in recorder.transitions],
         "leader_travel_m": fig.leader_travel_m, "min_clearance_m": fig.min_clearance_m,
         "image_level_changes": link.rate.changes, "max_lag_s": sim.max_lag_s,
         "peers": watch.figures(), "secure": security is not None,
         "stop_outcome": outcome, "target": target, "vision": fig.vision,
         "video": None if link.video is None else {
             **link.video.figures(), "offers": link.video_signal.offers,
             "refused": link.video_signal.refused}})


def run_remote_cell(cell: Any, endpoint: str, *, simulated: bool = False,
                    duration_s: float | None = None, local: bool = False,
                    image: bool = True, realtime: Any = None,
                    security: Any = None, video: Any = None,
                    recorder: Any = None, ros2: Any = None, target: str = "leader",
                    target_source: Any = None) -> dict[str, Any]:
    """``stereotrack cell run --remote ENDPOINT [--simulated]``: the cell (its robots over RSI,
    or the simulated one) driven from the station over the link (``security``: module
    docstring), until SIGINT/SIGTERM or ``duration_s``. Returns the run's summary (as JSON-able
    figures; with the robots over RSI, ``failure``: why the run did not do its job, or None).
    ``realtime`` (:class:`~stereotrack.rsi.timing.realtime.RealtimeSettings`): the server's
    settings (the simulated cell's control loop takes the priority); ``video``: a
    :class:`~stereotrack.video.video_spec.VideoSpec` (None: the JPEG image); ``recorder`` (a
    :class:`~stereotrack.recording.Recorder`, robots over RSI only): both robots and the video
    (encoded in the video's process: :mod:`stereotrack.video.recorded_video`); ``ros2``,
    ``target`` and ``target_source``: the simulated cell's (:func:`serve_simulated_cell`; the
    robots over RSI take the leader's point or ``target_source``)."""
    from stereotrack.remote.session import open_session
    from stereotrack.stopping import note_outcome, on_stop

    if simulated:
        stop = threading.Event()
        with on_stop(stop.set):
            rec = serve_simulated_cell(
                cell, endpoint, duration_s=duration_s, stop=stop, image=image,
                brake=stop, rt_priority=None if realtime is None else realtime.rt_priority,
                security=security, video=video, ros2=ros2, target=target,
                target_source=target_source,
                ready=lambda: print(f"stereotrack cell run: simulated cell on {endpoint} "
                                    f"({'mutual TLS' if security else 'INSECURE'})",
                                    flush=True))
        if rec.extra["stop_outcome"] is not None:
            note_outcome(rec.extra["stop_outcome"])
        return {"pointing_error_deg": {"max": rec.pointing_max_deg,
                                       "rms": rec.pointing_rms_deg},
                "dead_man_stops": [s.to_dict() for s in rec.stops],
                "setpoints": {"received": rec.received, "accepted": rec.accepted,
                              "applied": len(rec.applied)},
                "dropped": rec.dropped, "faults": list(rec.faults),
                "peers": rec.extra["peers"], "secure": rec.extra["secure"],
                "target": "ros2" if target_source is not None else target,
                "vision": rec.extra["vision"]}
    from stereotrack.cell.run import run_cell

    remote = RemoteOperatorInput(cell.name, cell.operator.dead_man_s)
    session = open_session(listen=(endpoint,), security=security)
    watch = _watch(session, security)
    try:
        links: list[Any] = []

        def wire(sessions: Any, stack: Any) -> None:
            _, link = attach_remote(cell, sessions, session, remote, image=image, video=video,
                                    keep_applied=0)
            stack.enter_context(link)
            links.append(link)

        def record_video(rec: Any) -> None:
            sender = links[0].video if links else None
            if sender is not None:
                sender.record_into(rec)

        summary = run_cell(cell, duration_s=duration_s, local=local, operator=remote,
                           on_sessions=wire, realtime=realtime, recorder=recorder,
                           on_recording=record_video, ros2=ros2,
                           target_source=target_source)
    finally:
        watch.close()
        session.close()
    return {**summary.to_dict(), "setpoints": {"received": remote.received,
                                               "accepted": remote.accepted},
            "dropped": dict(remote.dropped), "peers": watch.figures(),
            "secure": security is not None}
