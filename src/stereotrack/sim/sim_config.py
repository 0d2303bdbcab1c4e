"""A simulator run's settings (:class:`SimConfig`) and its arrays (:class:`SimResult`), the
types the simulator, its summary, its target sources and its viewers share."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from stereotrack.errors import InvalidInputError, UnknownNameError
from stereotrack.sim.scenarios import scenario_defaults
from stereotrack.sim.target_estimates import ESTIMATORS
from stereotrack.tasks import make_task

if TYPE_CHECKING:
    from stereotrack.sim.image_target_run import ImageRun

__all__ = ["PERIOD_RANGE_S", "TARGETS", "SimConfig", "SimResult"]

TARGETS = ("leader", "vision", "fused")
"""Where the follower's target comes from (:attr:`SimConfig.target`)."""

PERIOD_RANGE_S = (5e-4, 0.1)
"""Control periods that can be meant: 0.5 ms (faster than any robot interface) to 100 ms (a
period of 0.004 is 4 microseconds: milliseconds typed as seconds, or the reverse)."""


@dataclass(frozen=True)
class SimConfig:
    """One run's settings. None means the scenario's default."""

    scenario: str = "approach"
    task: str = "stereographic"
    gain_per_s: float = 4.0
    period_s: float = 0.012
    delay_s: float = 0.0
    noise_m: float = 0.0
    duration_s: float | None = None
    seed: int = 0
    q0_deg: tuple[float, ...] | None = None
    target_m: tuple[float, float, float] | None = None
    estimator: str = "none"
    leader_speed_m_s: float = 0.5
    joint_centring_gain_per_s: float = 0.2
    stand_off_m: tuple[float, float] | None = (0.6, 4.0)
    speed_limit_fraction: float = 1.0
    joint_weights: tuple[float, ...] | None = None
    extra_objectives: tuple = field(default=())
    level_camera_gain_per_s: float = 0.0
    """> 0: the null-space roll lock toward a level picture (RollLock(gain, LEVEL_ROLL_RAD):
    world up is image up), for runs a person watches; 0 leaves the roll free (the paper)."""
    avoid: bool = False
    """Collision avoidance (stereotrack.collision.SafePointingController) on the follower."""
    leader_q0_deg: tuple[float, ...] | None = None
    """The leader's start joints (None: LEADER_HOME_DEG, KUKA's start pose)."""
    leader_box_half_m: tuple[float, float, float] | None = None
    """Tracking: the operator motion's box about the leader's start point (None: the motion's
    default, +- (0.3, 0.5, 0.3) m)."""
    target: str = "leader"
    """Where the target comes from: "leader" (the leader's measured point through
    ``estimator``), "vision" (the follower's camera alone) or "fused" (both and the commanded
    motion: :mod:`stereotrack.sim.image_target_run`)."""
    leader_base_error: tuple[float, float] = (0.0, 0.0)
    """(MM, DEG): the leader's base believed MM along x and DEG about z off the truth
    (:mod:`stereotrack.sim.base_error`); it moves what the joints say, not the images."""
    camera_period_s: float = 0.036
    vision_latency_s: tuple[float, float] = (0.04, 0.08)
    marker_covered_s: tuple[float, float] | None = None
    """(start, end): the marker covered in this time span."""
    leader_data_cut_s: tuple[float, float] | None = None
    """(start, end): fused: no joints and no command from the leader in this span (its link
    cut); the images alone carry the target."""

    def __post_init__(self) -> None:
        scenario_defaults(self.scenario)
        make_task(self.task)
        if self.estimator not in ESTIMATORS:
            raise UnknownNameError("estimator", self.estimator, list(ESTIMATORS))
        if self.target not in TARGETS:
            raise UnknownNameError("target", self.target, list(TARGETS))
        if not (math.isfinite(self.camera_period_s) and 0.005 <= self.camera_period_s <= 1.0):
            raise InvalidInputError("camera_period_s", "5 ms to 1 s", f"{self.camera_period_s}")
        if not (math.isfinite(self.level_camera_gain_per_s)
                and self.level_camera_gain_per_s >= 0):
            raise InvalidInputError("level_camera_gain_per_s", "a finite value >= 0",
                                    f"{self.level_camera_gain_per_s}")
        for name in ("gain_per_s", "period_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InvalidInputError(name, "a finite value > 0", f"{v}")
        lo, hi = PERIOD_RANGE_S
        if not lo <= self.period_s <= hi:
            raise InvalidInputError("period (--period-ms)",
                                    f"{lo * 1e3:g} to {hi * 1e3:g} ms",
                                    f"{self.period_s * 1e3:g} ms")
        box = self.leader_box_half_m
        if box is not None and not (len(box) == 3 and all(math.isfinite(v) and v > 0
                                                            for v in box)):
            raise InvalidInputError("leader_box_half_m", "3 finite half-sides > 0 m", f"{box}")
        if self.duration_s is not None and not (math.isfinite(self.duration_s)
                                                and 0 < self.duration_s <= 3600):
            raise InvalidInputError("duration_s", "a duration in (0, 3600] s", f"{self.duration_s}")


class SimResult(NamedTuple):
    config: SimConfig
    t_s: np.ndarray
    """(K+1,) sample times."""
    q_rad: np.ndarray
    """(K+1, n) follower joints."""
    q_dot_rad_s: np.ndarray
    """(K, n) commanded speeds."""
    error: np.ndarray
    """(K, m) task error seen by the controller."""
    status: np.ndarray
    """(K,) controller status codes (see sim.follower.STATUS_CODES)."""
    p_world_m: np.ndarray
    """(K+1, 3) true target."""
    p_measured_world_m: np.ndarray
    """(K, 3) measured target."""
    angle_error_rad: np.ndarray
    """(K+1,) angle between view axis and true line of sight."""
    q_leader_rad: np.ndarray | None
    """(K+1, n) leader joints, None when the leader is not simulated (it rests at home)."""
    speed_limit_rad_s: np.ndarray
    wall_time_s: float
    clearance_m: np.ndarray | None = None
    """(K+1,) smallest follower-to-leader-or-cell distance (stereotrack.collision.clearance):
    every cycle with avoidance on or in the crossing scenario, else every CLEARANCE_SAMPLE_S
    (nan between samples)."""
    compiled: bool = False
    """The follower's loop ran on the compiled path (stereotrack.fast)."""
    follower_lower_rad: np.ndarray | None = None
    follower_upper_rad: np.ndarray | None = None
    """The follower's joint range (for the summary's joint-limit warning)."""
    follower_name: str = ""
    image: ImageRun | None = None
    """With ``target`` vision or fused: the camera's side of the run."""
