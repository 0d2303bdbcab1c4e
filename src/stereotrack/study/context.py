"""What every task of a layout study needs, sent once to each worker, and the worker's cache.

A :class:`StudyContext` is small and plain (the cell file's text, the settings, the leader's
start, the path seeds, the static points, the singular view points): a worker process parses
the cell file once (:func:`worker_state`), and computes each leader path once, keeping it for
every placement of every chunk it is given (a path does not depend on the follower). The cache
holds one study at a time.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np

from stereotrack.study.leader_paths import LeaderPath, leader_path
from stereotrack.study.settings import StudySettings

__all__ = ["StudyContext", "WorkerState", "worker_state"]


class StudyContext(NamedTuple):
    key: str
    """The content key of everything below (and the package version)."""
    settings: StudySettings
    cell_text: str
    cell_source: str
    cell_base_dir: str | None
    leader_q0_deg: tuple[float, ...]
    path_seeds: tuple[int, ...]
    points_world_m: np.ndarray
    """(N, 3) the static workspace points."""
    singular_base_m: np.ndarray
    """(M, 3) Proposition 1's view points in the follower's base frame."""


class WorkerState:
    """A worker's parsed cell file, robots and leader paths for one study."""

    def __init__(self, context: StudyContext) -> None:
        from stereotrack.cell.cell_file import parse_cell_file

        base = None if context.cell_base_dir is None else Path(context.cell_base_dir)
        self.cell_file = parse_cell_file(context.cell_text, context.cell_source, base)
        self.follower = self.cell_file.follower_robot().placed(np.eye(4))
        self.leader = self.cell_file.leader_robot()
        self.key = context.key
        self._paths: dict[int, LeaderPath] = {}

    def path(self, config) -> LeaderPath:  # noqa: ANN001 (a SimConfig)
        """The leader path of a run's config (computed on first use)."""
        if config.seed not in self._paths:
            self._paths[config.seed] = leader_path(self.leader, config)
        return self._paths[config.seed]


_STATE: list[WorkerState] = []


def worker_state(context: StudyContext) -> WorkerState:
    """This process's state for the study (built on its first task)."""
    if not _STATE or _STATE[0].key != context.key:
        _STATE[:] = [WorkerState(context)]
    return _STATE[0]
