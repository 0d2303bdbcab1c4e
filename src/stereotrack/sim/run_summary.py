"""A simulated run's figures of merit (:class:`~stereotrack.sim.summary.RunSummary`) from its
arrays: errors after settling, speeds, held cycles, clearance and the warnings."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from stereotrack.controller import HELD_STATUSES
from stereotrack.sim.follower import STATUS_CODES
from stereotrack.sim.scenarios import scenario_defaults
from stereotrack.sim.summary import (
    RunSummary,
    first_time_below,
    limit_warnings,
    summarize_errors,
)

if TYPE_CHECKING:
    from stereotrack.sim.sim_config import SimResult

__all__ = ["summarize"]


def summarize(result: SimResult) -> RunSummary:
    """The figures of merit of a run (see :mod:`stereotrack.sim.summary`)."""
    cfg = result.config
    deg = np.degrees(result.angle_error_rad)
    settle = scenario_defaults(cfg.scenario).settle_after_s
    max_after, rms_after = summarize_errors(result.t_s, deg, settle)
    ratio = np.abs(result.q_dot_rad_s) / result.speed_limit_rad_s
    held = [STATUS_CODES[s] for s in HELD_STATUSES]
    min_clearance = (None if result.clearance_m is None or not result.clearance_m.size
                     else float(np.nanmin(result.clearance_m)))
    warnings = []
    if min_clearance is not None and min_clearance < 0:
        k = int(np.nanargmin(result.clearance_m))
        warnings.append(f"collision: the follower overlaps the leader or the cell by "
                        f"{-min_clearance:.3f} m (at t = {result.t_s[k]:.2f} s)"
                        + ("" if cfg.avoid else "; --avoid on keeps it clear"))
    if result.follower_lower_rad is not None and result.follower_upper_rad is not None:
        warnings += limit_warnings(result.t_s, result.q_rad, result.follower_lower_rad,
                                   result.follower_upper_rad)
    image = result.image
    image_max = image_rms = None
    latency = None
    coasting_s = holding_s = 0.0
    if image is not None:
        from stereotrack.estimation import FusedStatus
        from stereotrack.sim.image_target_run import STATUS_CODES as ESTIMATE_CODES
        from stereotrack.sim.image_target_run import image_errors_deg_after
        from stereotrack.vision.latency_figures import percentiles_ms

        latency = percentiles_ms(image.latency_s)
        image_max, image_rms = image_errors_deg_after(
            result.t_s, image.image_error_rad, settle if settle is not None else 0.0)
        coasting_s = cfg.period_s * int(np.count_nonzero(
            image.estimate_status == ESTIMATE_CODES[FusedStatus.COASTING]))
        holding_s = cfg.period_s * int(np.count_nonzero(
            image.estimate_status == ESTIMATE_CODES[FusedStatus.HOLDING]))
    return RunSummary(
        task=cfg.task,
        scenario=cfg.scenario,
        period_s=cfg.period_s,
        duration_s=_time(float(result.t_s[-1])),
        initial_error_deg=float(deg[0]),
        final_error_deg=float(deg[-1]),
        time_to_1deg_s=_time(first_time_below(result.t_s, deg, 1.0)),
        time_to_0_1deg_s=_time(first_time_below(result.t_s, deg, 0.1)),
        max_error_deg_after_settle=max_after,
        rms_error_deg_after_settle=rms_after,
        max_joint_speed_ratio=float(ratio.max()) if ratio.size else 0.0,
        held_cycles=int(np.isin(result.status, held).sum()),
        wall_time_s=result.wall_time_s,
        min_clearance_m=min_clearance,
        robot=result.follower_name,
        compiled_path=result.compiled,
        warnings=tuple(warnings),
        target=cfg.target,
        image_max_error_deg_after_settle=image_max,
        image_rms_error_deg_after_settle=image_rms,
        vision_frames=0 if image is None else image.frames,
        vision_accepted=0 if image is None else image.accepted,
        vision_rejected=0 if image is None else sum(image.rejections.values()),
        vision_latency_median_ms=None if latency is None else latency["median"],
        vision_latency_p99_ms=None if latency is None else latency["p99"],
        vision_latency_clock=None if image is None else "simulated",
        coasting_s=_time(coasting_s),
        holding_s=_time(holding_s),
    )


def _time(t_s: float | None) -> float | None:
    """A sample time k T without the float noise of the product (0.948, not 0.9480000000000001)."""
    return None if t_s is None else round(t_s, 9)
