"""The leader-follower cell simulator."""

from stereotrack.sim.cell import Cell, gantry_pose, paper_cell
from stereotrack.sim.follower import STATUS_CODES, FollowerRun, run_follower
from stereotrack.sim.leader_motion import CsvMotion, OperatorMotion, ScriptedMotion, StaticMotion
from stereotrack.sim.measurement import MeasurementModel, Measurements
from stereotrack.sim.scenarios import SCENARIOS
from stereotrack.sim.simulator import (
    ESTIMATORS,
    SimConfig,
    SimResult,
    align,
    angle_errors_rad,
    make_controller,
    simulate,
    summarize,
)
from stereotrack.sim.summary import RunSummary

__all__ = [
    "ESTIMATORS",
    "SCENARIOS",
    "STATUS_CODES",
    "Cell",
    "CsvMotion",
    "FollowerRun",
    "MeasurementModel",
    "Measurements",
    "OperatorMotion",
    "RunSummary",
    "ScriptedMotion",
    "SimConfig",
    "SimResult",
    "StaticMotion",
    "align",
    "angle_errors_rad",
    "gantry_pose",
    "make_controller",
    "paper_cell",
    "run_follower",
    "simulate",
    "summarize",
]
