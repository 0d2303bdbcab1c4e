"""The project's sample parts, made by code: a gently curved panel and a 90-degree pipe elbow.

* Panel (a paint shop's): 1.0 m x 0.7 m, z = -u^2/(2 R_u) - v^2/(2 R_v) with R_u = 1.5 m and
  R_v = 3 m (convex toward +z, the side the normals point to), 41 x 29 vertices.
* Elbow (offshore piping): a quarter torus, pipe radius r = 0.15 m (DN 300), bend radius
  R_b = 0.45 m (long radius, 1.5 D), the bend in the part's x-y plane about its origin from
  the +x axis to the +y axis; open ends; normals outward; 49 x 48 vertices.

* Sphere (:func:`sphere_mesh`, not shipped): an icosphere, the icosahedron's faces split in
  four ``subdivisions`` times, every vertex on the sphere (for a mesh against the analytic
  sphere of :mod:`stereotrack.surfaces`).

Each sample comes with a pose in the cell of the KR 16-2 (metres, degrees, R = Rz Ry Rx) and
the chart its default patch is painted in (:class:`~stereotrack.tool_path.Chart`), both from
above: the panel's middle, and the elbow lying flat along its crown (the pipe's top, convex
across the pipe, straight across the bend: no concave edges under the tool).
:func:`write_samples` writes them as binary PLY into ``stereotrack/meshes`` (shipped as
package data); :func:`sample_path` finds a shipped file, :func:`load_sample` reads one (the
PLY this module writes, without trimesh).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from stereotrack.errors import InvalidInputError, UnknownNameError
from stereotrack.mesh_surface import MeshSurface

__all__ = ["SAMPLES", "Sample", "elbow_mesh", "load_sample", "panel_mesh", "read_sample_ply",
           "sample_path", "sphere_mesh", "write_samples"]

MESH_DIR = Path(__file__).resolve().parent / "meshes"


@dataclass(frozen=True)
class Sample:
    name: str
    file_name: str
    pose_xyz_m: tuple[float, float, float]
    pose_rpy_deg: tuple[float, float, float]
    chart_centre_part_m: tuple[float, float, float]
    chart_view_part: tuple[float, float, float]
    """The direction the tool looks along (toward the part), part frame."""
    chart_u_part: tuple[float, float, float]
    """The passes' direction, part frame (orthogonal to the view)."""
    patch_mm: tuple[float, float]
    """The default patch: its length along the passes and its width across them."""
    q0_deg: tuple[float, ...] = (0.0, -80.0, 100.0, 0.0, 70.0, 0.0)
    """KR 16-2 joints to approach the path from (the tool above the part, pointing down)."""


SAMPLES: dict[str, Sample] = {
    "panel": Sample("panel", "panel.ply", (1.05, 0.0, 0.65), (0.0, 0.0, 0.0),
                    (0.0, 0.0, 0.0), (0.0, 0.0, -1.0), (1.0, 0.0, 0.0), (500.0, 300.0)),
    "elbow": Sample("elbow", "elbow.ply", (0.6, 0.0, 0.5), (0.0, 0.0, -45.0),
                    (0.45 * math.sqrt(0.5), 0.45 * math.sqrt(0.5), 0.15), (0.0, 0.0, -1.0),
                    (-math.sqrt(0.5), math.sqrt(0.5), 0.0), (300.0, 140.0)),
}


def _grid_faces(nu: int, nv: int, wrap_v: bool) -> np.ndarray:
    """Two triangles per grid cell of an nu x nv vertex grid (index u * nv + v), wound so
    that the normal is along d/du x d/dv."""
    faces = []
    cols = nv if wrap_v else nv - 1
    for i in range(nu - 1):
        for j in range(cols):
            j1 = (j + 1) % nv
            a, b, c, d = i * nv + j, (i + 1) * nv + j, (i + 1) * nv + j1, i * nv + j1
            faces.append((a, b, c))
            faces.append((a, c, d))
    return np.array(faces, dtype=np.int64)


def panel_mesh(length_m: float = 1.0, width_m: float = 0.7, radius_u_m: float = 1.5,
               radius_v_m: float = 3.0, nu: int = 41, nv: int = 29
               ) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (n, 3) m, faces (m, 3)) of the curved panel, normals toward +z."""
    u, v = np.meshgrid(np.linspace(-length_m / 2, length_m / 2, nu),
                       np.linspace(-width_m / 2, width_m / 2, nv), indexing="ij")
    z = -u**2 / (2 * radius_u_m) - v**2 / (2 * radius_v_m)
    return np.column_stack([u.ravel(), v.ravel(), z.ravel()]), _grid_faces(nu, nv, False)


def elbow_mesh(pipe_radius_m: float = 0.15, bend_radius_m: float = 0.45, n_bend: int = 49,
               n_around: int = 48) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, faces) of the quarter-torus elbow, normals outward."""
    phi, theta = np.meshgrid(np.linspace(0.0, math.pi / 2, n_bend),
                             np.linspace(0.0, 2 * math.pi, n_around, endpoint=False),
                             indexing="ij")
    rho = bend_radius_m + pipe_radius_m * np.cos(theta)
    V = np.column_stack([(rho * np.cos(phi)).ravel(), (rho * np.sin(phi)).ravel(),
                         (pipe_radius_m * np.sin(theta)).ravel()])
    return V, _grid_faces(n_bend, n_around, True)  # d/dphi x d/dtheta: outward


def sphere_mesh(radius_m: float = 0.35, subdivisions: int = 4
                ) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, faces) of an icosphere about the origin, normals outward: 10 4^k + 2
    vertices, 20 4^k faces (k = 4: 2562 and 5120, edges of about 0.063 radius)."""
    if not (math.isfinite(radius_m) and radius_m > 0):
        raise InvalidInputError("sphere radius", "a finite radius > 0", f"{radius_m}")
    if not (isinstance(subdivisions, int) and 0 <= subdivisions <= 7):
        raise InvalidInputError("subdivisions", "an integer 0..7", repr(subdivisions))
    g = (1.0 + math.sqrt(5.0)) / 2.0
    V = [(-1, g, 0), (1, g, 0), (-1, -g, 0), (1, -g, 0), (0, -1, g), (0, 1, g), (0, -1, -g),
         (0, 1, -g), (g, 0, -1), (g, 0, 1), (-g, 0, -1), (-g, 0, 1)]
    F = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    verts = [np.array(v, dtype=float) / np.linalg.norm(v) for v in V]
    faces = F
    for _ in range(subdivisions):
        middle: dict[tuple[int, int], int] = {}
        faces = [f for a, b, c in faces for f in _split(a, b, c, verts, middle)]
    return radius_m * np.array(verts), np.array(faces, dtype=np.int64)


def _split(a: int, b: int, c: int, verts: list[np.ndarray], middle: dict[tuple[int, int], int]
           ) -> tuple[tuple[int, int, int], ...]:
    """Triangle abc in four, the edges' midpoints pushed onto the unit sphere (added to
    ``verts`` once per edge, ``middle`` keeps their indices)."""
    def mid(i: int, j: int) -> int:
        key = (min(i, j), max(i, j))
        if key not in middle:
            m = verts[i] + verts[j]
            verts.append(m / np.linalg.norm(m))
            middle[key] = len(verts) - 1
        return middle[key]

    ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
    return (a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)


def _write_ply(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    header = ("ply\nformat binary_little_endian 1.0\ncomment made by stereotrack.mesh_samples\n"
              f"element vertex {len(vertices)}\nproperty float x\nproperty float y\n"
              f"property float z\nelement face {len(faces)}\n"
              "property list uchar int vertex_indices\nend_header\n")
    rows = np.empty(len(faces), dtype=[("n", "u1"), ("i", "<i4", (3,))])
    rows["n"] = 3
    rows["i"] = faces
    with path.open("wb") as f:
        f.write(header.encode("ascii"))
        f.write(np.asarray(vertices, dtype="<f4").tobytes())
        f.write(rows.tobytes())


def write_samples(directory: Path = MESH_DIR) -> list[Path]:
    """Write panel.ply and elbow.ply into ``directory``; the paths written."""
    directory.mkdir(parents=True, exist_ok=True)
    out = []
    for name, make in (("panel", panel_mesh), ("elbow", elbow_mesh)):
        path = directory / SAMPLES[name].file_name
        _write_ply(path, *make())
        out.append(path)
    return out


def read_sample_ply(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, faces) of a PLY written by :func:`write_samples` (that layout only)."""
    data = path.read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii").split("\n")
    counts = {w[1]: int(w[2]) for w in (line.split() for line in header)
              if len(w) == 3 and w[0] == "element"}
    if "made by stereotrack.mesh_samples" not in data[:end].decode("ascii"):
        raise InvalidInputError("sample mesh", "a PLY written by stereotrack.mesh_samples",
                                str(path))
    nv, nf = counts["vertex"], counts["face"]
    V = np.frombuffer(data, dtype="<f4", count=3 * nv, offset=end).reshape(nv, 3)
    rows = np.frombuffer(data, dtype=[("n", "u1"), ("i", "<i4", (3,))], count=nf,
                         offset=end + 12 * nv)
    return V.astype(float), rows["i"].astype(np.int64)


def load_sample(name: str, T_world_part: np.ndarray | None = None) -> MeshSurface:
    """The shipped sample ``name`` as a surface placed by T_world_part."""
    return MeshSurface(*read_sample_ply(sample_path(name)), T_world_part, name=f"{name}.ply")


def sample_path(name: str) -> Path:
    """The shipped file of sample ``name`` (panel, elbow)."""
    if name not in SAMPLES:
        raise UnknownNameError("sample part", name, list(SAMPLES))
    return MESH_DIR / SAMPLES[name].file_name


if __name__ == "__main__":
    for written in write_samples():
        print(written)  # noqa: T201
