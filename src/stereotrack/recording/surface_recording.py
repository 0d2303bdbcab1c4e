"""A finished ``stereotrack surface run`` as a recording (``surface run --record``), written after
the run as a simulator's is (:mod:`stereotrack.recording.simulation`: no real time to keep).

Sample k of the run (``SurfacePathRun.t_s[k]``: the simulator's step, or the robot's cycle over
RSI) is one ``/follower/cycle`` message: the joints q_k (simulated, or the robot's measured
axes), the command q_{k+1} (none for the last), ``pointing_error_deg`` the tool axis against
the surface normal at its foot (eq 25's task), and the path's own fields: ``standoff_error_m``,
``foot_speed_m_s``, ``on_path``, ``over_patch``, ``spray_on``. The link transforms come at their
rate, as every recording's. Metadata: the command and its settings (``run``, ``config``), the
robot (``robots``), the figures the run printed (``surface_summary``) and the paint over the
patch (``surface_paint``: the patch vertices in the world and their thickness), so that the
file alone holds what the painter was shown.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from stereotrack.recording.cycle_record import CycleLayout, finite_or_none
from stereotrack.recording.recorder import robots_metadata, run_metadata
from stereotrack.recording.writer import RecorderOptions, RecordingWriter, StreamSpec, WriterReport

__all__ = ["write_surface_run"]


def write_surface_run(path: str | Path, run: Any, robot: Any, surface: Any,
                      summary: dict[str, Any], config: dict[str, Any], *,
                      options: RecorderOptions | None = None) -> WriterReport:
    """Write ``run`` (a :class:`~stereotrack.sim.surface_path_run.SurfacePathRun` of ``robot``
    over ``surface``) with its printed ``summary`` and the command's ``config`` to ``path``."""
    options = options or RecorderOptions(image_rate_hz=0.0)
    n = run.q_rad.shape[1]
    frame = str(robot.model.frames[robot._frame_id].name)
    writer = RecordingWriter(path, (StreamSpec("follower", n, None, robot.model,
                                               robot.T_world_base.copy(), target=False,
                                               rsi=False, camera_frame=frame),),
                             options, time.time_ns())
    meta = run_metadata("surface run", config)
    meta["robots"] = robots_metadata({"follower": robot})
    meta["surface_summary"] = {"json": json.dumps(summary, default=_plain)}
    meta["surface_paint"] = {"json": json.dumps({
        "mesh": getattr(surface, "name", ""),
        "vertices_world_m": surface.vertices_m[run.patch_vertices].tolist(),
        "thickness": [finite_or_none(float(x)) for x in run.thickness]})}
    for name, values in meta.items():
        writer.sink.metadata(name, values)
    L = CycleLayout(n)
    K = run.q_rad.shape[0] - 1
    for k in range(K + 1):
        row = np.full(L.width, math.nan)
        row[L.T_S], row[L.IPOC] = run.t_s[k], k
        row[L.Q_MEASURED] = run.q_rad[k]
        if k < K:
            row[L.Q_COMMAND] = run.q_rad[k + 1]
        row[L.ERROR] = math.radians(run.normal_error_deg[k])
        extra = {"standoff_error_m": finite_or_none(float(run.standoff_error_m[k])),
                 "foot_speed_m_s": finite_or_none(float(run.foot_speed_m_s[k])),
                 "on_path": bool(run.on_path[k]), "over_patch": bool(run.over_patch[k]),
                 "spray_on": bool(run.spray_on[k])}
        writer.take("follower", row[None, :], [extra])
    return writer.close()


def _plain(value: Any) -> Any:
    """numpy scalars and arrays in the summary, as JSON takes them."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return str(value)
