"""The collision section's side tables: mink's collision avoidance, and full coverage.

* :func:`mink_crossing`: the crossing scenario with mink's CollisionAvoidanceLimit on the same
  capsules (:mod:`stereotrack.collision.mink_peer`) as the follower's controller, beside the
  safe controller's run: smallest clearance (and the pair), pointing error after settling
  (the simulator's rule), time per cycle (median, p99: the safe controller's compiled cycle
  replayed over its own run, mink's cycle as it ran). None without the ``bench`` extra.
* :func:`coverage_rows`: per run of the report (crossing with and without avoidance, the
  tracking and approach scenarios at their defaults) and per pair group of the coverage model
  (:mod:`stereotrack.collision.coverage`), the smallest distance and its pair.
"""

from __future__ import annotations

import time
from typing import NamedTuple

import numpy as np

from stereotrack.collision.cell_file import default_cell
from stereotrack.collision.clearance import cell_collision_model, min_clearance
from stereotrack.collision.coverage import coverage_model, group_clearances
from stereotrack.collision.mink_peer import mink_safe_cycle, run_mink_safe
from stereotrack.collision.safe_controller import SafePointingController

__all__ = ["PeerRow", "coverage_rows", "mink_crossing", "safe_cycle_times_ns"]


class PeerRow(NamedTuple):
    name: str
    min_clearance_m: float
    closest_pair: tuple[str, str]
    max_error_deg_after_settle: float | None
    cycle_median_us: float
    cycle_p99_us: float


def _cell(result):  # noqa: ANN001, ANN202
    from stereotrack.sim import paper_cell
    from stereotrack.sim.scenarios import scenario_defaults

    base = scenario_defaults(result.config.scenario).leader_base_m
    return paper_cell() if base is None else paper_cell(leader_base_m=base)


def safe_cycle_times_ns(result) -> np.ndarray:  # noqa: ANN001
    """The compiled safe cycle's time at each cycle of an avoidance run, replayed."""
    from stereotrack.sim import make_controller

    cell = _cell(result)
    controller = SafePointingController(make_controller(cell.follower, result.config),
                                        cell_collision_model(cell.follower, cell.leader))
    controller.compiled  # noqa: B018 (built and loaded before the first timed cycle)
    K = result.q_dot_rad_s.shape[0]
    out = np.empty(K, dtype=np.int64)
    clock = time.perf_counter_ns
    for k in range(K):
        if result.q_leader_rad is not None:
            controller.observe_leader(result.q_leader_rad[k])
        t0 = clock()
        controller.step_unchecked(result.q_rad[k], result.p_world_m[k], None)
        out[k] = clock() - t0
    return out


def mink_crossing(on) -> tuple[PeerRow, PeerRow | None]:  # noqa: ANN001
    """(the safe controller's row, mink's row or None) for the crossing run ``on`` (a
    SimResult with avoidance)."""
    from stereotrack.sim import make_controller, summarize
    from stereotrack.sim.scenarios import scenario_defaults
    from stereotrack.sim.simulator import _angle_errors
    from stereotrack.sim.summary import summarize_errors

    cell = _cell(on)
    collision = cell_collision_model(cell.follower, cell.leader)
    ns = safe_cycle_times_ns(on)
    summary = summarize(on)
    ours_closest = min_clearance(collision, on.q_rad, on.q_leader_rad)
    ours = PeerRow("stereotrack SafePointingController (compiled)", ours_closest.min_m,
                   ours_closest.pair, summary.max_error_deg_after_settle,
                   float(np.median(ns)) / 1e3, float(np.percentile(ns, 99)) / 1e3)
    pointing = make_controller(cell.follower, on.config)
    cycle = mink_safe_cycle(collision, pointing, on.q_rad[0])
    if cycle is None:
        return ours, None
    K = on.q_dot_rad_s.shape[0]
    run = run_mink_safe(cycle, cell.follower, on.q_rad[0], on.p_world_m[:K], on.q_leader_rad[:K],
                        on.config.period_s)
    closest = min_clearance(collision, run.q_rad, on.q_leader_rad)
    deg = np.degrees(_angle_errors(cell.follower, run.q_rad, on.p_world_m))
    settle = scenario_defaults(on.config.scenario).settle_after_s
    max_after, _ = summarize_errors(on.t_s, deg, settle)
    return ours, PeerRow(f"mink CollisionAvoidanceLimit ({run.n_pairs} geom pairs)",
                         closest.min_m, closest.pair, max_after,
                         float(np.median(run.step_ns)) / 1e3,
                         float(np.percentile(run.step_ns, 99)) / 1e3)


def coverage_rows(runs) -> list[tuple[str, str, int, float, str]]:  # noqa: ANN001
    """(run, group, pairs, smallest distance [m], pair) for each run and pair group."""
    rows = []
    for label, result in runs:
        cell = _cell(result)
        model = coverage_model(cell.follower, cell.leader, default_cell())
        for g in group_clearances(model, result.q_rad, result.q_leader_rad):
            rows.append((label, g.group, g.pairs, g.min_m, " / ".join(g.pair)))
    return rows
