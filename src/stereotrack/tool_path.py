"""Tool paths on a mesh surface: raster passes over a patch, or a path from a CSV file.

A raster is laid in a chart: the plane through ``centre`` normal to the ``view`` direction (the
direction the tool looks along, toward the part), with u the passes' direction (``u`` turned
by ``direction_deg`` about the view) and v across. Over a patch of ``length_m`` (along u) by
``width_m`` (along v) about the centre:

* n = ceil(width / spacing) + 1 passes at v_j = (j - (n - 1)/2) spacing, so the outer ones
  lie on (or just beyond) the patch's edges; each pass runs from u = -(length/2 + margin) to
  +(length/2 + margin), alternately forward and back, with the spray on;
* a turnaround joins a pass's end to the next one's: a half circle of radius spacing/2 beyond
  the margin, the spray off;
* every chart point is cast along the view onto the mesh (first hit; Moller-Trumbore), and the
  hits are resampled every ``step_m`` of arc length on the surface.

The spacing is the chart's, i.e. the surface's where the surface faces the view; where it
turns away by an angle a the passes lie spacing/cos(a) apart on the surface.

A CSV path: rows ``x_mm, y_mm, z_mm[, spray]`` in the part frame (a header line is skipped),
the polyline resampled every ``step_m`` and each point moved to the closest surface point.

Errors (InvalidInputError): spacing, step, sizes not finite and > 0, a margin < 0, a chart
point whose ray misses the part (the patch, its margin or a turnaround off the part), a CSV
file that is missing or has fewer than two rows of finite numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.mesh_surface import MeshSurface

__all__ = ["Chart", "ToolPath", "cast_onto", "patch_vertices", "path_from_csv", "raster_path"]

RAY_BACKOFF_M = 5.0
"""Rays start this far behind the chart plane (toward the viewer)."""


@dataclass(frozen=True)
class Chart:
    """The plane a raster is laid in (world frame): origin, view direction, pass direction."""

    centre_world_m: np.ndarray
    view_world: np.ndarray
    u_world: np.ndarray

    @classmethod
    def in_part(cls, surface: MeshSurface, centre_part_m: tuple[float, ...],
                view_part: tuple[float, ...], u_part: tuple[float, ...],
                direction_deg: float = 0.0) -> Chart:
        """A chart given in the part frame, placed by the surface's pose, u turned by
        ``direction_deg`` about the view."""
        T = surface.T_world_part
        view = T[:3, :3] @ np.asarray(view_part, dtype=float)
        view = view / np.linalg.norm(view)
        u = T[:3, :3] @ np.asarray(u_part, dtype=float)
        u = u - (u @ view) * view
        if np.linalg.norm(u) < 1e-9 or not math.isfinite(direction_deg):
            raise InvalidInputError("chart", "a pass direction not along the view, a finite "
                                    "angle", f"u {u_part}, view {view_part}, {direction_deg}")
        u = u / np.linalg.norm(u)
        w = np.cross(view, u)
        a = math.radians(direction_deg)
        return cls(T[:3, :3] @ np.asarray(centre_part_m, dtype=float) + T[:3, 3], view,
                   math.cos(a) * u + math.sin(a) * w)

    @property
    def v_world(self) -> np.ndarray:
        return np.cross(self.view_world, self.u_world)

    def to_world(self, uv_m: np.ndarray) -> np.ndarray:
        """Chart coordinates (k, 2) -> points of the chart plane (k, 3)."""
        return self.centre_world_m + uv_m[:, :1] * self.u_world + uv_m[:, 1:] * self.v_world

    def coordinates(self, p_world_m: np.ndarray) -> np.ndarray:
        """Points (k, 3) -> their chart coordinates (k, 2)."""
        d = p_world_m - self.centre_world_m
        return np.column_stack([d @ self.u_world, d @ self.v_world])


@dataclass(frozen=True)
class ToolPath:
    """Surface points the tool's foot follows, every ``step_m`` of arc length."""

    points_world_m: np.ndarray
    """(N, 3) on the surface."""
    spray_on: np.ndarray
    """(N,) bool: the spray is on from this point to the next."""
    arc_m: np.ndarray
    """(N,) arc length from the start."""
    in_patch: np.ndarray | None = None
    """(N,) bool: over the patch itself (a raster's passes less the margins); None: where the
    spray is on."""

    @property
    def length_m(self) -> float:
        return float(self.arc_m[-1])

    def at(self, s_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points (k, 3) and spray flags (k,) at arc lengths s (clamped to the path)."""
        s = np.clip(s_m, 0.0, self.length_m)
        P = np.column_stack([np.interp(s, self.arc_m, self.points_world_m[:, i])
                             for i in range(3)])
        return P, self.spray_on[self._index(s)]

    def over_patch(self, s_m: np.ndarray) -> np.ndarray:
        """(k,) bool: the arc lengths s lie over the patch."""
        flags = self.spray_on if self.in_patch is None else self.in_patch
        return flags[self._index(np.clip(s_m, 0.0, self.length_m))]

    def _index(self, s: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self.arc_m, s, side="right") - 1, 0, len(self.arc_m) - 1)


def _positive(name: str, value: float) -> float:
    if not (math.isfinite(value) and value > 0):
        raise InvalidInputError(name, "a finite value > 0", f"{value}")
    return float(value)


def cast_onto(surface: MeshSurface, origins_m: np.ndarray, direction: np.ndarray,
              chunk: int = 256) -> np.ndarray:
    """First hits (k, 3) of rays from ``origins`` along ``direction`` (nan: a miss); only the
    triangles whose shadow along the direction overlaps the rays' box are tried."""
    W, F = surface.vertices_m, surface.faces
    e = np.eye(3)[int(np.argmin(np.abs(direction)))]
    b1 = np.cross(direction, e)
    b1 /= np.linalg.norm(b1)
    b2 = np.cross(direction, b1)
    B = np.column_stack([b1, b2])
    tri = (W @ B)[F]  # (m, 3, 2)
    ray = origins_m @ B
    near = np.all((tri.max(axis=1) >= ray.min(axis=0) - 1e-9)
                  & (tri.min(axis=1) <= ray.max(axis=0) + 1e-9), axis=1)
    F = F[near]
    a, e1, e2 = W[F[:, 0]], W[F[:, 1]] - W[F[:, 0]], W[F[:, 2]] - W[F[:, 0]]
    pvec = np.cross(direction, e2)
    det = np.einsum("ij,ij->i", e1, pvec)
    ok = np.abs(det) > 1e-15
    a, e1, e2, pvec, inv = a[ok], e1[ok], e2[ok], pvec[ok], 1.0 / det[ok]
    out = np.full((len(origins_m), 3), np.nan)
    for k0 in range(0, len(origins_m), chunk):
        o = origins_m[k0:k0 + chunk]
        tvec = o[:, None, :] - a[None]  # (k, m, 3)
        u = np.einsum("kmi,mi->km", tvec, pvec) * inv
        qvec = np.cross(tvec, e1[None])
        v = (qvec @ direction) * inv
        t = np.einsum("kmi,mi->km", qvec, e2) * inv
        hit = (u >= -1e-9) & (v >= -1e-9) & (u + v <= 1 + 1e-9) & (t > 0)
        t = np.where(hit, t, np.inf)
        best = t.min(axis=1)
        found = np.isfinite(best)
        out[k0:k0 + chunk][found] = o[found] + best[found, None] * direction
    return out


def _resample(points: np.ndarray, spray: np.ndarray, step_m: float,
              in_patch: np.ndarray | None = None) -> ToolPath:
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    keep = np.concatenate([[True], seg > 1e-9])
    points, spray = points[keep], spray[keep]
    patch = None if in_patch is None else in_patch[keep]
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    if arc[-1] <= 0:
        raise InvalidInputError("tool path", "a path of non-zero length", "all points equal")
    coarse = ToolPath(points, spray, arc, patch)
    s = np.linspace(0.0, arc[-1], max(int(math.ceil(arc[-1] / step_m)), 1) + 1)
    P, on = coarse.at(s)
    return ToolPath(P, on, s, None if patch is None else coarse.over_patch(s))


def raster_path(surface: MeshSurface, chart: Chart, length_m: float, width_m: float,
                spacing_m: float, margin_m: float = 0.03, step_m: float = 0.002) -> ToolPath:
    """Raster passes over the patch (module docstring)."""
    length_m, width_m = _positive("patch length", length_m), _positive("patch width", width_m)
    spacing_m, step_m = _positive("spacing", spacing_m), _positive("path step", step_m)
    if not (math.isfinite(margin_m) and margin_m >= 0):
        raise InvalidInputError("margin", "a finite margin >= 0", f"{margin_m}")
    n = int(math.ceil(width_m / spacing_m - 1e-9)) + 1
    half = length_m / 2 + margin_m
    du = min(step_m, 0.005)
    uv, on = [], []
    for j in range(n):
        v = (j - (n - 1) / 2) * spacing_m
        sign = 1.0 if j % 2 == 0 else -1.0
        u = sign * np.linspace(-half, half, max(int(math.ceil(2 * half / du)), 1) + 1)
        uv.append(np.column_stack([u, np.full_like(u, v)]))
        on.append(np.ones(len(u), dtype=bool))
        if j < n - 1:  # half circle beyond the end, from v to v + spacing
            ang = np.linspace(-math.pi / 2, math.pi / 2,
                              max(int(math.ceil(math.pi * spacing_m / 2 / du)), 2) + 1)[1:-1]
            r = spacing_m / 2
            uv.append(np.column_stack([sign * (half + r * np.cos(ang)),
                                       v + r + r * np.sin(ang)]))
            on.append(np.zeros(len(ang), dtype=bool))
    uv_all = np.concatenate(uv)
    hits = cast_onto(surface, chart.to_world(uv_all) - RAY_BACKOFF_M * chart.view_world,
                     chart.view_world)
    missed = ~np.isfinite(hits[:, 0])
    if np.any(missed):
        raise InvalidInputError("patch", "a patch whose passes, margin and turnarounds lie on "
                                "the part", f"{int(missed.sum())} of {len(uv_all)} path points "
                                f"off it (first at u, v = {uv_all[missed][0].round(3).tolist()} m)")
    spray = np.concatenate(on)
    return _resample(hits, spray, step_m, spray & (np.abs(uv_all[:, 0]) <= length_m / 2))


def path_from_csv(surface: MeshSurface, path: Path | str, step_m: float = 0.002) -> ToolPath:
    """A path from rows x_mm, y_mm, z_mm[, spray] (part frame), on the surface (module
    docstring)."""
    path = Path(path)
    if not path.is_file():
        raise InvalidInputError("path file", "an existing CSV file", f"{path} (not found)")
    rows = []
    for line in path.read_text(encoding="utf-8").splitlines():
        cells = [c.strip() for c in line.split(",")]
        try:
            values = [float(c) for c in cells if c]
        except ValueError:
            continue  # a header line
        if len(values) in (3, 4) and all(math.isfinite(v) for v in values):
            rows.append(values if len(values) == 4 else [*values, 1.0])
    if len(rows) < 2:
        raise InvalidInputError("path file", "two or more rows x_mm, y_mm, z_mm[, spray]",
                                f"{len(rows)} in {path}")
    data = np.asarray(rows)
    T = surface.T_world_part
    P = data[:, :3] * 1e-3 @ T[:3, :3].T + T[:3, 3]
    step_m = _positive("path step", step_m)
    dense = _resample(P, data[:, 3] != 0, step_m)  # chords first, then onto the surface
    feet = np.array([surface.closest_point(p)[0] for p in dense.points_world_m])
    return _resample(feet, dense.spray_on, step_m)


def patch_vertices(surface: MeshSurface, chart: Chart, length_m: float, width_m: float
                   ) -> np.ndarray:
    """Indices of the vertices inside the patch that face the viewer."""
    uv = chart.coordinates(surface.vertices_m)
    inside = (np.abs(uv[:, 0]) <= length_m / 2) & (np.abs(uv[:, 1]) <= width_m / 2)
    facing = surface.vertex_normals @ chart.view_world < 0
    return np.flatnonzero(inside & facing)
