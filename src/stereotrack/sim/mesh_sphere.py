"""A sphere given as a mesh against the analytic sphere: the same tool path, run twice.

The sphere (centre ``SPHERE_CENTRE_M``, radius ``SPHERE_RADIUS_M``, in front of the KR 16-2 at
the height of the panel) as an icosphere (:func:`~stereotrack.mesh_samples.sphere_mesh`) and as
:class:`~stereotrack.surfaces.Sphere`. Raster passes over a patch at its top, seen from above,
are laid on the mesh (:func:`~stereotrack.tool_path.raster_path`); for the analytic run their
points are moved radially onto the sphere. Each run (:func:`~stereotrack.sim.surface_path_run.
run_surface_path`) keeps the tool normal to its own surface, and both are measured against the
analytic sphere: normal error, stand-off error, speed along the path, and the paint on the same
points (the mesh's vertices in the patch, which lie on the sphere) with the sphere's normals.
What differs is the mesh: its facets' normals blended at a stand-off, its flat triangles (a sag
of e^2/(8 rho), 0.14 mm at k = 4), its closest point on an edge or a vertex.
"""

from __future__ import annotations

import numpy as np

from stereotrack.mesh_samples import sphere_mesh
from stereotrack.mesh_surface import MeshSurface
from stereotrack.robot import load_robot
from stereotrack.rsi.pc.factory import T_from_xyz_rpy
from stereotrack.sim.surface_path_run import SurfacePathRun, SurfacePathSettings, run_surface_path
from stereotrack.surfaces import Sphere
from stereotrack.tool_path import Chart, ToolPath, patch_vertices, raster_path

__all__ = ["SPHERE_CENTRE_M", "SPHERE_RADIUS_M", "compare_mesh_sphere", "onto_sphere"]

SPHERE_CENTRE_M = (1.0, 0.0, 0.3)
SPHERE_RADIUS_M = 0.35
Q0_DEG = (0.0, -80.0, 100.0, 0.0, 70.0, 0.0)


def onto_sphere(path: ToolPath, sphere: Sphere) -> ToolPath:
    """The path's points moved radially onto the sphere (arc lengths measured again)."""
    w = path.points_world_m - sphere.centre_m
    P = sphere.centre_m + sphere.radius_m * w / np.linalg.norm(w, axis=1)[:, None]
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    return ToolPath(P, path.spray_on, arc, path.in_patch)


def compare_mesh_sphere(subdivisions: int = 4, patch_m: tuple[float, float] = (0.2, 0.14),
                        spacing_m: float = 0.05, settings: SurfacePathSettings | None = None
                        ) -> dict[str, SurfacePathRun]:
    """``{"mesh": run, "analytic": run}`` (module docstring)."""
    s = settings or SurfacePathSettings()
    centre = np.asarray(SPHERE_CENTRE_M)
    exact = Sphere(centre, SPHERE_RADIUS_M)
    mesh = MeshSurface(*sphere_mesh(SPHERE_RADIUS_M, subdivisions),
                       T_from_xyz_rpy(SPHERE_CENTRE_M, (0.0, 0.0, 0.0)),
                       name=f"icosphere {subdivisions}")
    chart = Chart(centre + np.array([0.0, 0.0, SPHERE_RADIUS_M]), np.array([0.0, 0.0, -1.0]),
                  np.array([1.0, 0.0, 0.0]))
    path = raster_path(mesh, chart, *patch_m, spacing_m)
    patch = patch_vertices(mesh, chart, *patch_m)
    points = mesh.vertices_m[patch]
    paint = (points, (points - centre) / np.linalg.norm(points - centre, axis=1)[:, None])
    robot = load_robot("kr16_2")
    q0 = np.radians(Q0_DEG)
    return {
        "mesh": run_surface_path(robot, mesh, path, patch, q0, s, truth=exact, paint=paint),
        "analytic": run_surface_path(robot, exact, onto_sphere(path, exact), patch, q0, s,
                                     truth=exact, paint=paint),
    }
