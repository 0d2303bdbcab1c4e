"""A painted part in the viewer (``stereotrack surface run --view``): the part's mesh, the paint
over the patch as coloured points (thickness / mean on the colour scale of
:mod:`stereotrack.paint_map`, viridis 0.6 .. 1.4), the tool path's sprayed stretches as lines;
and the finished run as the viewer plays it (:func:`surface_replay`: the robot's joints, the
"target" the foot of the tool axis on the surface, the error the normal error).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from stereotrack.paint_map import SCALE

__all__ = ["add_part", "paint_colours", "surface_replay"]

_PART_RGB = (170, 170, 175)
_PATH_RGB = (220, 40, 40)


def paint_colours(thickness: np.ndarray) -> np.ndarray:
    """(k, 3) uint8: thickness / mean through viridis over :data:`SCALE` (clipped)."""
    from matplotlib import colormaps

    t = np.asarray(thickness, dtype=float)
    mean = float(t.mean()) if t.size and np.all(np.isfinite(t)) else 0.0
    rel = t / mean if mean > 0 else np.ones_like(t)
    x = np.clip((rel - SCALE[0]) / (SCALE[1] - SCALE[0]), 0.0, 1.0)
    return (255 * colormaps["viridis"](x)[:, :3]).round().astype(np.uint8)


def add_part(viewer: Any, surface: Any, patch_vertices: np.ndarray, thickness: np.ndarray,
             path: Any = None) -> dict[str, Any]:
    """The part, its paint and its path in ``viewer``'s scene (a
    :class:`~stereotrack.view.viewer.CellViewer`); returns the handles by name."""
    scene = viewer.server.scene
    handles = {"/part": scene.add_mesh_simple(
        "/part", surface.vertices_m.astype(np.float32), surface.faces.astype(np.uint32),
        color=_PART_RGB, side="double")}
    points = surface.vertices_m[patch_vertices]
    normals = surface.vertex_normals[patch_vertices]  # lifted a mm: on it, not inside it
    handles["/paint"] = scene.add_point_cloud(
        "/paint", (points + 1e-3 * normals).astype(np.float32), paint_colours(thickness),
        point_size=0.012, point_shape="circle")
    if path is not None:
        p = np.asarray(path.points_world_m, dtype=np.float32)
        on = np.asarray(path.spray_on[:-1], dtype=bool)
        segments = np.stack([p[:-1][on], p[1:][on]], axis=1)
        if segments.size:
            handles["/path"] = scene.add_line_segments("/path", segments, _PATH_RGB,
                                                       thickness=0.003)
    return handles


def surface_replay(run: Any, robot: Any) -> Any:
    """The run as a :class:`~stereotrack.sim.SimResult` the viewer plays (module docstring)."""
    from stereotrack.sim.sim_config import SimConfig, SimResult

    q = np.asarray(run.q_rad, dtype=float)
    t = np.asarray(run.t_s, dtype=float) - float(run.t_s[0])
    K = q.shape[0] - 1
    s = run.settings
    distance = s.standoff_m + np.nan_to_num(np.asarray(run.standoff_error_m, dtype=float))
    foot = np.empty((K + 1, 3))
    for k in range(K + 1):
        x, R = robot.camera_pose(q[k])
        foot[k] = x + distance[k] * R[:, 2]
    q_dot = np.diff(q, axis=0) / np.maximum(np.diff(t), 1e-9)[:, None]
    err = np.radians(np.nan_to_num(np.asarray(run.normal_error_deg, dtype=float)))
    return SimResult(SimConfig(scenario="static", period_s=float(s.period_s)), t, q, q_dot,
                     np.zeros((K, 2)), np.zeros(K, dtype=int), foot, foot[:K], err, None,
                     robot.speed_limit_rad_s, float(run.wall_s), None)
