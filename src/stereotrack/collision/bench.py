"""The cost of one control cycle with and without the collision checks (a benchmark, not a test).

:func:`collision_bench` replays the follower and leader joints of a crossing run with
avoidance on (so that pairs come in and out of the influence distance as they do in use) and
times, per cycle, with ``time.perf_counter_ns``:

* ``pointing``: the wrapped :class:`~stereotrack.controller.PointingController` step alone;
* ``distances``: the collision checks alone (forward kinematics of both arms, geometry
  placement, coal distances of every pair, reading them out);
* ``safe``: the whole :class:`~stereotrack.collision.SafePointingController` step (checks,
  repulsion, weighting, the priority switch when it engages);
* ``safe (priority switched)``: the same, over the cycles where the switch engaged.

``python -m stereotrack.collision.bench`` prints the table; ``bench_rows(result)`` gives the
rows for another table (the ``bench`` command's, for instance).
"""

from __future__ import annotations

import sys
import time
from typing import NamedTuple

import numpy as np

from stereotrack.collision.clearance import cell_collision_model
from stereotrack.collision.safe_controller import AvoidanceMode, SafePointingController

__all__ = ["BenchRow", "CollisionBench", "bench_rows", "collision_bench", "format_bench"]


class BenchRow(NamedTuple):
    name: str
    cycles: int
    median_us: float
    p90_us: float
    p99_us: float
    max_us: float


class CollisionBench(NamedTuple):
    rows: tuple[BenchRow, ...]
    n_pairs: int
    """Collision pairs checked per cycle."""
    mean_active_pairs: float
    """Pairs within the influence distance, per cycle on average."""

    def row(self, name: str) -> BenchRow:
        return next(r for r in self.rows if r.name == name)


def _row(name: str, ns: np.ndarray) -> BenchRow:
    us = np.asarray(ns, dtype=float) / 1000.0
    if us.size == 0:
        return BenchRow(name, 0, float("nan"), float("nan"), float("nan"), float("nan"))
    return BenchRow(name, int(us.size), float(np.median(us)), float(np.percentile(us, 90)),
                    float(np.percentile(us, 99)), float(us.max()))


def collision_bench(repeats: int = 3, duration_s: float | None = None) -> CollisionBench:
    """Time the cycles of a crossing run (see the module docstring); ``repeats`` passes."""
    from stereotrack.sim import SimConfig, make_controller, paper_cell, simulate
    from stereotrack.sim.scenarios import CROSSING_LEADER_BASE_M

    config = SimConfig(scenario="crossing", avoid=True, duration_s=duration_s)
    run = simulate(config)
    cell = paper_cell(leader_base_m=CROSSING_LEADER_BASE_M)
    pointing = make_controller(cell.follower, config)
    collision = cell_collision_model(cell.follower, cell.leader)
    K = run.q_dot_rad_s.shape[0]
    Qf, Ql, P = run.q_rad[:K], run.q_leader_rad[:K], run.p_world_m[:K]
    t_pointing, t_dist, t_safe, t_switched, active = [], [], [], [], []
    clock = time.perf_counter_ns
    for _ in range(max(repeats, 1)):
        safe = SafePointingController(pointing, collision)
        for k in range(K):
            q, p = Qf[k], P[k]
            t0 = clock()
            pointing.step_unchecked(q, p, None)
            t1 = clock()
            safe.distances.update(collision.joint_vector(q, Ql[k]))
            safe.distances.distances_m()
            t2 = clock()
            safe.observe_leader(Ql[k])
            t3 = clock()
            safe.step_unchecked(q, p, None)
            t4 = clock()
            t_pointing.append(t1 - t0)
            t_dist.append(t2 - t1)
            t_safe.append(t4 - t3)
            active.append(safe.last.active_pairs)
            if safe.last.mode is AvoidanceMode.AVOIDANCE_PRIMARY:
                t_switched.append(t4 - t3)
    rows = (
        _row("pointing", np.array(t_pointing)),
        _row("distances", np.array(t_dist)),
        _row("safe", np.array(t_safe)),
        _row("safe (priority switched)", np.array(t_switched)),
    )
    return CollisionBench(rows, collision.n_pairs, float(np.mean(active)))


def bench_rows(result: CollisionBench) -> list[tuple[str, float, float, float]]:
    """(name, median, p90, p99 in us) per row, for another table."""
    return [(r.name, r.median_us, r.p90_us, r.p99_us) for r in result.rows]


def format_bench(result: CollisionBench) -> str:
    lines = [f"one control cycle, KR 16-2 follower and leader + cell: {result.n_pairs} pairs, "
             f"{result.mean_active_pairs:.2f} within the influence distance on average",
             f"{'':28s} {'cycles':>7s} {'median us':>10s} {'p90 us':>8s} {'p99 us':>8s} "
             f"{'max us':>8s}"]
    for r in result.rows:
        lines.append(f"{r.name:28s} {r.cycles:7d} {r.median_us:10.1f} {r.p90_us:8.1f} "
                     f"{r.p99_us:8.1f} {r.max_us:8.1f}")
    return "\n".join(lines)


def _main() -> int:  # pragma: no cover - a script
    sys.stdout.write(format_bench(collision_bench()) + "\n")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(_main())
