"""The simulator settings of one (placement, path) run of a layout study.

A study's run is ``simulate``'s tracking scenario with collision avoidance on, in the cell of
the cell file: its follower's control period (``follower.controller``: 4 ms on a KR C4) and
speed fraction (``follower.speed_fraction``: the server's speed limit), its leader's speed
(``operator.max_speed_m_s``) inside its workspace box, its camera's level lock
(``follower.camera.level``); the study's estimate, delay and noise; the path's seed; the
placement's start joints. ``simulate(run_config(...), Cell(placed follower, leader, the cell's
collision objects))`` computes the same numbers as the study (tests/test_study_placement_run.py).
"""

from __future__ import annotations

import numpy as np

from stereotrack.objectives import LEVEL_GAIN_PER_S
from stereotrack.sim import SimConfig
from stereotrack.study.settings import StudySettings

__all__ = ["run_config"]


def run_config(settings: StudySettings, cell_file, path_seed: int,  # noqa: ANN001 (a CellFile)
               q0_deg: tuple[float, ...], leader_q0_deg: tuple[float, ...]) -> SimConfig:
    """The SimConfig of the module docstring."""
    op = cell_file.operator
    half = 0.5 * (np.asarray(op.workspace_max_m) - np.asarray(op.workspace_min_m))
    return SimConfig(
        scenario="tracking", period_s=cell_file.follower.period_s, delay_s=settings.delay_s,
        noise_m=settings.noise_m, duration_s=settings.duration_s, seed=path_seed,
        q0_deg=tuple(q0_deg), estimator=settings.estimator,
        leader_speed_m_s=op.max_speed_m_s, speed_limit_fraction=cell_file.follower.speed_fraction,
        level_camera_gain_per_s=LEVEL_GAIN_PER_S if cell_file.camera.level else 0.0,
        avoid=True, leader_q0_deg=tuple(leader_q0_deg),
        leader_box_half_m=tuple(float(v) for v in half))
