"""One task of a layout study: a chunk of placements, each judged on every path.

:func:`compute_chunk` runs in a worker process. For each placement of the chunk: refused if
its base stands in a wall or a fixed object (:func:`~stereotrack.study.placements.blocked_by`:
score 0, no runs); else the follower placed (:class:`~stereotrack.study.placement_run.
PlacedFollower`) in the cell with its pedestal (:func:`~stereotrack.study.pedestal.
with_pedestal`), its start (aligned on the leader's start point), the static workspace points
(:meth:`~stereotrack.study.placement_run.PlacedFollower.pointable`), each path's run, its line
of sight and its pedestal's clearance, and its figures (:mod:`stereotrack.study.figures`),
Proposition 1's view points inside the workspace.
It returns the chunk's two tables (one row per placement and path, one per placement) and its
counts; the caller writes them (:mod:`stereotrack.study.chunk_files`).

``cycles`` counts the follower's control cycles: K per path and ``steps`` per static point.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from stereotrack.errors import StereotrackError
from stereotrack.study.context import StudyContext, worker_state
from stereotrack.study.figures import (
    POINT_S,
    PlacementFigures,
    RunFigures,
    judged_deg,
    placement_figures,
    run_figures,
)
from stereotrack.study.pedestal import with_pedestal
from stereotrack.study.placement_run import PlacedFollower
from stereotrack.study.placements import Placement, blocked_by
from stereotrack.study.run_config import run_config
from stereotrack.study.settings import SETTLE_S, content_key
from stereotrack.study.singular_points import count_inside

__all__ = ["ChunkResult", "chunk_key", "compute_chunk"]


INTEGER_COLUMNS = ("placement", "path", "path_seed")


class ChunkResult(NamedTuple):
    key: str
    runs: dict[str, np.ndarray]
    """Columns of the per-(placement, path) table."""
    placements: dict[str, list]
    """Columns of the per-placement table."""
    cycles: int
    compute_s: float
    """The task's wall time."""
    cpu_s: float
    """The CPU time its process spent on it (on a shared machine: what the work costs)."""


def chunk_key(context: StudyContext, placements: list[Placement]) -> str:
    """The chunk's content key: the study's key and its placements."""
    return content_key(context.key, [tuple(p) for p in placements])


def _blank() -> PlacementFigures:
    nan = float("nan")
    return PlacementFigures(0.0, 0.0, nan, nan, nan, nan, 0, nan, 0, nan, nan, nan, "", 0.0)


def compute_chunk(context: StudyContext, placements: list[Placement]) -> ChunkResult:
    """The chunk's tables (module docstring)."""
    import numba

    numba.set_num_threads(1)  # one core per worker: the static points' batch runs serially
    started, cpu = time.perf_counter(), time.process_time()
    state = worker_state(context)
    cf, s = state.cell_file, context.settings
    floor = cf.collision.floor_z_m or 0.0
    lo = np.asarray(cf.operator.workspace_min_m)
    hi = np.asarray(cf.operator.workspace_max_m)
    configs = [run_config(s, cf, seed, cf.follower.start_deg, context.leader_q0_deg)
               for seed in context.path_seeds]
    runs: dict[str, list] = {k: [] for k in ("placement", "path", "path_seed",
                                             *RunFigures._fields)}
    rows: dict[str, list] = {k: [] for k in ("placement", *Placement._fields[1:], "blocked",
                                             "start_deg", *PlacementFigures._fields, "cycles")}
    cycles_total = 0
    for placement in placements:
        blocked = blocked_by(placement, cf.collision)
        figures, start, cycles = _blank(), [float("nan")] * state.follower.n_joints, 0
        if blocked is None:
            try:
                figures, start, cycles = _judge(state, context, configs, placement, floor,
                                                runs, lo, hi)
            except StereotrackError as exc:  # a start the follower cannot take, say
                blocked = f"error: {exc}"
        rows["placement"].append(placement.index)
        for name in Placement._fields[1:]:
            rows[name].append(getattr(placement, name))
        rows["blocked"].append(blocked or "")
        rows["start_deg"].append(list(start))
        for name, value in figures._asdict().items():
            rows[name].append(value)
        rows["cycles"].append(cycles)
        cycles_total += cycles
    typed = {name: np.asarray(values, dtype=np.int64 if name in INTEGER_COLUMNS else np.float64)
             for name, values in runs.items()}  # typed even when every placement is blocked
    return ChunkResult(chunk_key(context, placements), typed, rows, cycles_total,
                       time.perf_counter() - started, time.process_time() - cpu)


def _judge(state, context: StudyContext, configs: list, placement: Placement,  # noqa: ANN001
           floor_z_m: float, runs: dict[str, list], lo: np.ndarray, hi: np.ndarray
           ) -> tuple[PlacementFigures, tuple[float, ...], int]:
    cf = state.cell_file
    first = state.path(configs[0])
    index, T = placement.index, placement.T_world_base(floor_z_m)
    placed = PlacedFollower(state.follower, state.leader, with_pedestal(cf.collision, placement),
                            T, configs[0])
    start = placed.start_deg(cf.follower.start_deg, first.p_world_m[0])
    robot = placed.robot
    v_max = robot.speed_limit_rad_s * configs[0].speed_limit_fraction
    figures, judged, cycles = [], [], 0
    blockers = np.zeros(len(placed.sight.names), dtype=np.int64)
    for j, config0 in enumerate(configs):
        config = replace(config0, q0_deg=start)
        path = state.path(config)
        run = placed.run(config, path)
        sight = placed.sight_line(run, path)
        settled = path.t_s >= SETTLE_S
        blocked = sight.blocked[settled]
        blockers += np.bincount(sight.obstacle[settled][blocked], minlength=blockers.size)
        deg = judged_deg(path.t_s, run.angle_error_rad, SETTLE_S)
        f = run_figures(path.t_s, deg, run.q_rad, run.q_dot_rad_s, run.clearance_m, v_max,
                        robot.lower_rad, robot.upper_rad, blocked,
                        placed.pedestal_clearance_m(run, path))
        figures.append(f)
        judged.append(deg)
        cycles += path.t_s.size - 1
        for name, value in (("placement", index), ("path", j), ("path_seed", config.seed),
                            *f._asdict().items()):
            runs[name].append(value)
    steps = max(int(round(POINT_S / configs[0].period_s)), 1)
    errors = placed.pointable(start, context.points_world_m, steps)
    cycles += steps * context.points_world_m.shape[0]
    singular = count_inside(context.singular_base_m, T, lo, hi)
    blocker = placed.sight.names[int(np.argmax(blockers))] if blockers.any() else ""
    return placement_figures(figures, judged, errors, singular, blocker), start, cycles
