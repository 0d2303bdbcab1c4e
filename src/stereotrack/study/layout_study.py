"""The layout study: candidate follower placements, each judged on the leader's paths, on Dask.

:func:`run_study`, in order:

1. the cell file (:func:`stereotrack.cell.load_cell_file`; its text goes to the workers);
2. the candidates (:mod:`stereotrack.study.placements`: sampled or a grid) and the cell
   file's own placement (index 0, always judged); every candidate blocked by a wall or a fixed
   object: :class:`~stereotrack.errors.PlacementRegionError`;
3. the leader's start in the workspace box and the box's reach
   (:func:`~stereotrack.study.leader_paths.leader_start_deg`:
   :class:`~stereotrack.errors.WorkspaceUnreachableError`), the path seeds, the static points,
   Proposition 1's view points (:mod:`stereotrack.study.singular_points`);
4. the chunks (``chunk_placements`` placements x every path each), keyed by content; with
   ``resume`` the chunks whose files exist are not computed again; each chunk not done is one
   Dask task (:func:`~stereotrack.study.chunk.compute_chunk`), written as soon as it comes back
   (:mod:`stereotrack.study.chunk_files`), a progress line per chunk;
5. the tables joined in canonical order, each placement's rank (by score, best first; ties by
   index; blocked placements last), ``results_sha256``, the floor map and the proposed cell file,
   the summary (the ``--json`` object) in DIR/study.json.

``after_chunk(done)`` is called after each chunk is written (``done``: how many this run);
an exception from it ends the study there (the tests stop a study that way).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from importlib import metadata
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from stereotrack.errors import InvalidInputError, PlacementRegionError
from stereotrack.study.chunk import chunk_key, compute_chunk
from stereotrack.study.chunk_files import (
    chunk_done,
    computed_keys,
    read_tables,
    results_sha256,
    write_chunk,
    write_table,
)
from stereotrack.study.cluster import SCHEDULER_TIMEOUT_S, study_client
from stereotrack.study.context import StudyContext
from stereotrack.study.leader_paths import leader_start_deg
from stereotrack.study.placements import (
    Placement,
    blocked_by,
    cell_placement,
    grid_placements,
    sampled_placements,
)
from stereotrack.study.settings import StudySettings, content_key, path_seed, workspace_points
from stereotrack.study.singular_points import base_view_points

__all__ = ["StudyResult", "prepare", "rank_placements", "run_study"]


class StudyResult(NamedTuple):
    summary: dict[str, Any]
    """The ``--json`` object."""
    placements: dict[str, np.ndarray]
    runs: dict[str, np.ndarray]
    cell_file: Any


def _cell_text(path: Path | None) -> tuple[Any, str, str, str | None]:
    from importlib import resources

    from stereotrack.cell.cell_file import DEFAULT_FILE, load_cell_file

    cell = load_cell_file(path)
    if path is None:
        ref = resources.files("stereotrack.cell") / "cells" / DEFAULT_FILE
        return cell, ref.read_text(encoding="utf-8"), cell.source, None
    p = Path(path)
    return cell, p.read_text(encoding="utf-8"), str(p), str(p.parent.resolve())


def prepare(cell_path: Path | None, settings: StudySettings) -> tuple[StudyContext, list[Placement],
                                                                    Any]:
    """Steps 1-3 of the module docstring: the context and the placements (the cell's first)."""
    cell, text, source, base_dir = _cell_text(cell_path)
    collision = cell.collision
    floor = collision.floor_z_m or 0.0
    if settings.grid is not None:
        candidates = grid_placements(settings.region, settings.grid)
    else:
        candidates = sampled_placements(settings.region, settings.placements, settings.seed)
    blockers = [blocked_by(p, collision) for p in candidates]
    if all(b is not None for b in blockers):
        names = sorted(set(blockers), key=lambda b: (-blockers.count(b), b))
        r = settings.region
        raise PlacementRegionError(f"x {r.x_m[0]:g}..{r.x_m[1]:g} m, y {r.y_m[0]:g}.."
                                   f"{r.y_m[1]:g} m", names)  # type: ignore[arg-type]
    lab = cell_placement(cell.follower.T_world_base(), floor)
    op = cell.operator
    lo, hi = np.asarray(op.workspace_min_m), np.asarray(op.workspace_max_m)
    leader_q0 = leader_start_deg(cell.leader_robot(), cell.leader.start_deg, lo, hi)
    seeds = tuple(path_seed(settings.seed, j) for j in range(settings.paths))
    points = workspace_points(lo, hi, settings.workspace_points, settings.seed)
    singular = base_view_points(cell.follower_robot(), settings.seed)
    version = metadata.version("stereotrack")
    key = content_key(version, settings.describe(), text, leader_q0, seeds, points, singular)
    context = StudyContext(key, settings, text, source, base_dir, leader_q0, seeds, points,
                           singular)
    return context, [lab, *candidates], cell


def rank_placements(placements: dict[str, np.ndarray]) -> np.ndarray:
    """Rank 1 = best (module docstring, step 5), in the table's row order."""
    blocked = np.array([b != "" for b in placements["blocked"]])
    score = np.where(blocked, -1.0, np.nan_to_num(placements["score"], nan=-1.0))
    order = np.lexsort((placements["placement"], blocked, -score))
    rank = np.empty(order.size, dtype=np.int64)
    rank[order] = np.arange(1, order.size + 1)
    return rank


CHUNKS_AIMED = 64
"""Without ``chunk_placements``: about this many chunks (at most ``CHUNK_MAX`` placements each):
enough for the workers to share out the slow ones (a placement in contact costs ten times one
in the clear), and not dependent on the workers, so a study resumed on other workers finds its
chunks."""
CHUNK_MAX = 4


def _chunk_size(settings: StudySettings, n: int) -> int:
    if settings.chunk_placements:
        return settings.chunk_placements
    return int(min(max(np.ceil(n / CHUNKS_AIMED), 1), CHUNK_MAX))


def run_study(cell_path: Path | None, settings: StudySettings, out_dir: Path, *,
              workers: int | None = None, scheduler: str | None = None, resume: bool = False,
              scheduler_timeout_s: float = SCHEDULER_TIMEOUT_S,
              progress: Callable[[str], None] | None = None,
              after_chunk: Callable[[int], None] | None = None) -> StudyResult:
    """The study of the module docstring; its files in ``out_dir``."""
    from stereotrack.study.cluster import default_workers
    from stereotrack.study.outputs import write_outputs

    started = time.perf_counter()
    say = progress or (lambda line: None)
    out_dir = Path(out_dir)
    if not resume and (out_dir / "computed.log").exists():
        raise InvalidInputError("--out", "a directory without a study in it (or --resume to "
                                "continue the one there)", f"{out_dir} holds a study")
    context, placements, cell = prepare(cell_path, settings)
    n_workers = workers or (1 if scheduler else default_workers())
    size = _chunk_size(settings, len(placements))
    chunks = [placements[i:i + size] for i in range(0, len(placements), size)]
    keys = [chunk_key(context, c) for c in chunks]
    todo = [i for i, k in enumerate(keys) if not (resume and chunk_done(out_dir, k))]
    before = len(computed_keys(out_dir))
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "computed.log").touch()
    cycles = 0
    compute_s = cpu_s = 0.0
    dashboard = None
    with study_client(workers, scheduler, scheduler_timeout_s) as client:
        dashboard = client.dashboard_link
        n_workers = len(client.scheduler_info()["workers"]) or n_workers
        say(f"dask: {n_workers} worker(s), dashboard {dashboard}")
        say(f"{len(placements)} placements x {settings.paths} paths in {len(chunks)} chunks "
            f"of {size}; {len(chunks) - len(todo)} done already, {len(todo)} to compute")
        context_future = client.scatter(context, broadcast=True)
        futures = {client.submit(compute_chunk, context_future, chunks[i], pure=False,
                                 key=f"stereotrack-chunk-{keys[i]}"): i for i in todo}
        from distributed import as_completed

        for done, future in enumerate(as_completed(futures, loop=client.loop), start=1):
            result = future.result()
            write_chunk(out_dir, result.key, result.runs, result.placements)
            cycles += result.cycles
            compute_s += result.compute_s
            cpu_s += result.cpu_s
            elapsed = time.perf_counter() - started
            say(f"{done}/{len(todo)} chunks ({100 * done // max(len(todo), 1)}%), "
                f"{cycles:.3g} cycles, {elapsed:.0f} s")
            if after_chunk is not None:
                after_chunk(done)
    runs, table = read_tables(out_dir, keys)
    table["rank"] = rank_placements(table)
    sha = results_sha256(table)
    write_table({k: (v.tolist() if k == "start_deg" else v) for k, v in table.items()},
                out_dir / "placements.parquet")
    write_table(runs, out_dir / "runs.parquet")
    wall = time.perf_counter() - started
    logged = computed_keys(out_dir)
    summary = {
        "placements": len(placements), "paths": settings.paths,
        "duration_s": settings.duration_s, "period_s": cell.follower.period_s,
        "wall_s": wall, "cycles": cycles, "cycles_per_s": cycles / wall if wall > 0 else 0.0,
        "cycles_per_s_per_worker": cycles / wall / n_workers if wall > 0 else 0.0,
        "cycles_all_chunks": int(np.sum(table["cycles"])),
        "task_s": compute_s,
        "cycles_per_task_s": cycles / compute_s if compute_s > 0 else 0.0,
        "task_cpu_s": cpu_s,
        "cycles_per_cpu_s": cycles / cpu_s if cpu_s > 0 else 0.0,
        "workers": n_workers, "chunks": len(chunks), "chunks_computed": len(todo),
        "chunks_reused": len(chunks) - len(todo),
        "chunks_computed_twice": len(logged) - len(set(logged)),
        "computed_before": before, "results_sha256": sha, "dashboard": dashboard,
        "out": str(out_dir),
    }
    summary.update(write_outputs(cell, context.cell_text, table, out_dir))
    (out_dir / "study.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return StudyResult(summary, table, runs, cell)
