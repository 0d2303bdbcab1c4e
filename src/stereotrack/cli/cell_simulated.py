"""``stereotrack cell run --simulated --ros2`` (no ``--remote``): the simulated cell
(:class:`~stereotrack.remote.sim_cell.SimulatedCell`: both sessions of the cell file answering
two emulated controllers in this process) paced by the wall clock, the leader on the scripted
operator-like motion (emulated robots: nobody's controls), published on ROS 2; with
``--target ros2`` the follower points at the target a ROS 2 node publishes. Until
SIGINT/SIGTERM (both braked to rest) or ``duration_s``."""

from __future__ import annotations

import threading
from typing import Any

__all__ = ["run_simulated_cell"]


def run_simulated_cell(cell: Any, *, duration_s: float | None, ros2: Any, target: Any = None,
                       rt_priority: int | None = None, ready: Any = None) -> dict[str, Any]:
    """Run it (module docstring); ``ready()`` once it runs. Returns JSON-able figures: cycles,
    late cycles, both robots' statistics, the follower's target source counters."""
    from stereotrack.cell.run import operator_input
    from stereotrack.remote.sim_cell import SimulatedCell
    from stereotrack.stopping import note_outcome, on_stop

    operator = operator_input(cell, "scripted", scripted_leader_no_operator=True)
    try:
        sim = SimulatedCell(cell, operator, target=target)
        if ros2 is not None:
            ros2.attach(sim.sessions.follower, sim.sessions.leader)
        stop = threading.Event()
        with on_stop(stop.set):
            if ready is not None:
                ready()
            sim.run_paced(duration_s, stop, rt_priority=rt_priority, brake=stop)
        s = sim.sessions
        if stop.is_set():
            from stereotrack.rsi.pc.server import stop_outcome

            note_outcome(stop_outcome((s.follower, s.leader)))
    finally:
        operator.close()
    follower = s.follower.stats.summary(s.follower.link, s.follower.source.summary())
    leader = s.leader.stats.summary(s.leader.link)
    return {"cycles": sim.cycles, "late_cycles": sim.late_cycles, "max_lag_s": sim.max_lag_s,
            "faults": list(sim.faults()), "target_stale_events": s.follower.watchdog.stale_events,
            "follower": follower.to_dict(), "leader": leader.to_dict()}
