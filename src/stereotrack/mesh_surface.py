"""A surface from a triangle mesh (STL, OBJ, PLY) for the surface-normal task (paper, eq 25).

The mesh's vertices v_i (part frame, m) are placed in the cell by T_world_part. For a tool
position x (world, m), :meth:`MeshSurface.normal` returns what :mod:`stereotrack.surfaces`
defines for a sphere or a cylinder:

* the closest surface point c(x) on triangle t = (a, b, c3) (coal's BVH finds t; the point and
  its region, face, edge or vertex, come from the exact point-triangle projection);
* a smooth normal field, the vertex normals n_i (area-weighted face normals) blended with the
  barycentric coordinates of c (Phong normals): N(c) = n_a + A_t (c - a), with the per-triangle
  3x3 map A_t = [n_b - n_a, n_c - n_a] G^-1 [e1 e2]^T (e1 = b - a, e2 = c3 - a, G their Gram
  matrix), n = N/|N|, and the tool direction d = -n. It is continuous across edges (two
  triangles blend the same two vertex normals along their common edge);
* its derivative dd/dx = -(I - n n^T)/|N| A_t dc/dx, with dc/dx = I - n_f n_f^T on a face
  (n_f the facet normal), e e^T/|e|^2 on an edge e, 0 at a vertex;
* the signed distance s = sign (|x - c|), positive on the side the vertex normals point to, and
  its gradient (x - c)/s (the smooth normal on the surface itself, where x = c).

Each triangle's winding must agree with its neighbours' (no directed edge twice): the side the
normals point to is "outside". The mesh need not be closed (a panel, a pipe without its ends).

The field is continuous, not its derivative: dd/dx has rank 2 over a face, 1 over an edge's
wedge and 0 over a vertex's cone (where the closest point rests on the edge or the vertex). At
a stand-off s above a convex mesh whose facets turn by an angle a, the wedges are s a wide,
against a facet's width L: with s a > L (the elbow's 7.5 deg facets at 0.25 m) the normal
turns mostly over the wedges, and it differs from the true surface's normal at x by up to
about s a / (2 rho) (1 deg for a sphere of 0.35 m in 22 mm facets at 0.2 m). Keep facets
small against the stand-off times their angle.

Degenerate cases: beyond a mesh's open border the closest point is on the border and s's sign
follows the blended normal there; behind a concave edge the closest point jumps from one face
to the other across the bisecting plane, and with it the normal, by about s L / rho^2 (L the
edge length, rho the radius of curvature): keep the tool on the convex side or the mesh fine.
A blended normal of zero length (a vertex where faces fold back) raises InvalidInputError
when the mesh is built. The last query is kept: the task and its secondary tasks evaluate the
same x once per cycle and share it.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.surfaces import SurfaceNormal

__all__ = ["MESH_SUFFIXES", "MIN_TRIANGLE_AREA_M2", "MeshSurface", "closest_point_on_triangle",
           "load_mesh"]

log = logging.getLogger(__name__)

MIN_TRIANGLE_AREA_M2 = 1e-12
"""Triangles smaller than this (1 mm^2 / 1e6) are degenerate: dropped, with a warning."""

MESH_SUFFIXES = (".stl", ".obj", ".ply")
"""The file types :func:`load_mesh` reads (with trimesh, the ``surface`` extra)."""

_FACE, _EDGE, _VERTEX = 0, 1, 2


def closest_point_on_triangle(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray
                              ) -> tuple[np.ndarray, int, np.ndarray]:
    """The point of triangle abc closest to p, its region and dc/dp (Ericson, Real-Time
    Collision Detection, 5.1.5): ``(c_m, region, dc_dp)`` with region 0 face, 1 edge, 2
    vertex."""
    ab = b - a
    ac = c - a
    ap = p - a
    d1 = ab @ ap
    d2 = ac @ ap
    if d1 <= 0.0 and d2 <= 0.0:
        return a.copy(), _VERTEX, np.zeros((3, 3))
    bp = p - b
    d3 = ab @ bp
    d4 = ac @ bp
    if d3 >= 0.0 and d4 <= d3:
        return b.copy(), _VERTEX, np.zeros((3, 3))
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        return a + (d1 / (d1 - d3)) * ab, _EDGE, np.outer(ab, ab) / (ab @ ab)
    cp = p - c
    d5 = ab @ cp
    d6 = ac @ cp
    if d6 >= 0.0 and d5 <= d6:
        return c.copy(), _VERTEX, np.zeros((3, 3))
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        return a + (d2 / (d2 - d6)) * ac, _EDGE, np.outer(ac, ac) / (ac @ ac)
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        bc = c - b
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return b + w * bc, _EDGE, np.outer(bc, bc) / (bc @ bc)
    denom = 1.0 / (va + vb + vc)
    n = np.cross(ab, ac)
    n = n / np.sqrt(n @ n)
    return a + ab * (vb * denom) + ac * (vc * denom), _FACE, np.eye(3) - np.outer(n, n)


class MeshSurface:
    """A triangle mesh placed in the cell, with the interface of :class:`~stereotrack.surfaces.
    Sphere` (module docstring).

    Args:
        vertices_m: (n, 3) vertex positions in the part frame, metres.
        faces: (m, 3) vertex indices, counter-clockwise seen from outside.
        T_world_part: 4x4 pose of the part in the cell (default identity).
        name: for messages.

    Raises:
        InvalidInputError: no faces, non-finite or out-of-range entries, every triangle
            degenerate, a directed edge used twice (winding that disagrees, or an edge of more
            than two faces), a vertex whose blended normal vanishes.
    """

    def __init__(self, vertices_m: np.ndarray, faces: np.ndarray,
                 T_world_part: np.ndarray | None = None, name: str = "mesh") -> None:
        V = np.asarray(vertices_m, dtype=float)
        F = np.asarray(faces)
        if V.ndim != 2 or V.shape[1] != 3 or V.shape[0] < 3:
            raise InvalidInputError(f"{name}: vertices", "an (n >= 3, 3) array",
                                    f"shape {V.shape}")
        if F.ndim != 2 or F.shape[1] != 3 or F.shape[0] == 0:
            raise InvalidInputError(f"{name}: faces", "at least one triangle (an (m, 3) array)",
                                    f"shape {F.shape}")
        if not np.all(np.isfinite(V)):
            raise InvalidInputError(f"{name}: vertices", "finite coordinates", "nan or inf")
        if not np.issubdtype(F.dtype, np.integer) or F.min() < 0 or F.max() >= V.shape[0]:
            raise InvalidInputError(f"{name}: faces", f"vertex indices in [0, {V.shape[0]})",
                                    f"[{F.min()}, {F.max()}]")
        T = np.eye(4) if T_world_part is None else np.asarray(T_world_part, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise InvalidInputError(f"{name}: pose", "a finite 4x4 transform", f"{T.tolist()}")
        self.name = name
        self.T_world_part = T
        self.vertices_m = V @ T[:3, :3].T + T[:3, 3]
        self.faces = self._kept_faces(F.astype(np.int64))
        self._check_winding()
        self._prepare()
        self._bvh = self._build_bvh()
        self._last_x: np.ndarray | None = None
        self._last: SurfaceNormal | None = None

    def _kept_faces(self, F: np.ndarray) -> np.ndarray:
        W = self.vertices_m
        area = 0.5 * np.linalg.norm(np.cross(W[F[:, 1]] - W[F[:, 0]], W[F[:, 2]] - W[F[:, 0]]),
                                    axis=1)
        keep = area > MIN_TRIANGLE_AREA_M2
        if not np.any(keep):
            raise InvalidInputError(f"{self.name}: faces", "triangles of non-zero area",
                                    f"all {F.shape[0]} degenerate")
        if not np.all(keep):
            log.warning("%s: %d degenerate triangles dropped", self.name, int((~keep).sum()))
        return F[keep]

    def _check_winding(self) -> None:
        F = self.faces
        edges = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
        _, counts = np.unique(edges, axis=0, return_counts=True)
        if counts.max() > 1:
            raise InvalidInputError(
                f"{self.name}: faces", "a consistently wound surface (each directed edge in one "
                "triangle)", f"{int((counts > 1).sum())} directed edges used twice (flipped "
                "triangles or an edge of three faces)")

    def _prepare(self) -> None:
        W, F = self.vertices_m, self.faces
        a, b, c = W[F[:, 0]], W[F[:, 1]], W[F[:, 2]]
        cross = np.cross(b - a, c - a)
        vn = np.zeros_like(W)
        for k in range(3):  # area-weighted: |cross| = 2 area
            np.add.at(vn, F[:, k], cross)
        used = np.unique(F)
        length = np.linalg.norm(vn[used], axis=1)
        if length.min() < 1e-12:
            raise InvalidInputError(f"{self.name}: vertex normals", "non-zero blended normals",
                                    "a vertex where the faces fold back onto each other")
        vn[used] /= length[:, None]
        self.vertex_normals = vn
        e1, e2 = b - a, c - a
        G = np.stack([np.stack([np.einsum("ij,ij->i", e1, e1), np.einsum("ij,ij->i", e1, e2)], 1),
                      np.stack([np.einsum("ij,ij->i", e1, e2), np.einsum("ij,ij->i", e2, e2)], 1)],
                     1)
        dn = np.stack([vn[F[:, 1]] - vn[F[:, 0]], vn[F[:, 2]] - vn[F[:, 0]]], axis=2)  # (m,3,2)
        E = np.stack([e1, e2], axis=1)  # (m, 2, 3)
        self._A = dn @ np.linalg.inv(G) @ E  # (m, 3, 3): N(c) = n_a + A (c - a)
        self._a, self._b, self._c = (np.ascontiguousarray(v) for v in (a, b, c))
        self._A = np.ascontiguousarray(self._A)
        self._n_a = np.ascontiguousarray(vn[F[:, 0]])

    def _build_bvh(self):  # noqa: ANN202 (coal's types)
        import coal

        bvh = coal.BVHModelOBBRSS()
        bvh.beginModel(self.faces.shape[0], self.vertices_m.shape[0])
        bvh.addVertices(self.vertices_m)
        bvh.addTriangles(self.faces)
        bvh.endModel()
        self._coal = coal
        self._point = coal.Sphere(0.0)
        self._identity = coal.Transform3s()
        self._at = coal.Transform3s()
        self._request = coal.DistanceRequest()
        self._result = coal.DistanceResult()
        return bvh

    # -- queries ---------------------------------------------------------------------------
    def closest_triangle(self, x_world_m: np.ndarray) -> int:
        """Index of the triangle closest to x (coal's BVH distance query)."""
        self._at.setTranslation(x_world_m)
        self._result.clear()
        self._coal.distance(self._bvh, self._identity, self._point, self._at, self._request,
                            self._result)
        return int(self._result.b1)

    def closest_point(self, x_world_m: np.ndarray) -> tuple[np.ndarray, int]:
        """(c, triangle index): the surface point closest to x."""
        t = self.closest_triangle(x_world_m)
        return closest_point_on_triangle(x_world_m, self._a[t], self._b[t], self._c[t])[0], t

    def normal(self, x_world_m: np.ndarray) -> SurfaceNormal:
        """d, dd/dx, s and its gradient at x (module docstring; compiled, the same numbers as
        :meth:`normal_reference`)."""
        if self._last_x is not None and np.array_equal(x_world_m, self._last_x):
            return self._last  # type: ignore[return-value]
        from stereotrack.fast.mesh_query import mesh_normal_kernel

        t = self.closest_triangle(x_world_m)
        x = np.ascontiguousarray(x_world_m, dtype=float)
        d, dd, grad = np.empty(3), np.empty((3, 3)), np.empty(3)
        s = mesh_normal_kernel(x, self._a[t], self._b[t], self._c[t], self._A[t], self._n_a[t],
                               d, dd, grad)
        out = SurfaceNormal(d, dd, float(s), grad)
        self._last_x = x.copy()
        self._last = out
        return out

    def normal_reference(self, x_world_m: np.ndarray) -> SurfaceNormal:
        """:meth:`normal` in plain numpy (the specification of the compiled query)."""
        t = self.closest_triangle(x_world_m)
        c, _, dc_dx = closest_point_on_triangle(x_world_m, self._a[t], self._b[t], self._c[t])
        A = self._A[t]
        N = self._n_a[t] + A @ (c - self._a[t])
        length = float(np.sqrt(N @ N))
        n = N / length
        dn_dx = (np.eye(3) - np.outer(n, n)) @ A @ dc_dx / length
        w = x_world_m - c
        r = float(np.sqrt(w @ w))
        sign = 1.0 if w @ n >= 0.0 else -1.0
        grad = sign * w / r if r > 1e-12 else n
        return SurfaceNormal(-n, -dn_dx, sign * r, grad)

    def signed_distance_m(self, x_world_m: np.ndarray) -> float:
        """s(x), positive on the side the normals point to."""
        return self.normal(x_world_m).distance_m

    def smooth_normal_at(self, c_world_m: np.ndarray, triangle: int) -> np.ndarray:
        """The blended unit normal at a point c of triangle ``triangle`` (for paths)."""
        N = self._n_a[triangle] + self._A[triangle] @ (c_world_m - self._a[triangle])
        return N / np.linalg.norm(N)

    def __repr__(self) -> str:
        return (f"MeshSurface({self.name!r}, {self.vertices_m.shape[0]} vertices, "
                f"{self.faces.shape[0]} triangles)")


def load_mesh(path: Path | str, T_world_part: np.ndarray | None = None,
              scale_to_m: float = 1.0) -> MeshSurface:
    """A :class:`MeshSurface` from an STL, OBJ or PLY file (read with trimesh; duplicate
    vertices merged, so an STL's triangles share their edges). ``scale_to_m``: 1e-3 for a file
    in millimetres.

    Raises:
        InvalidInputError: no such file, another suffix, a file trimesh cannot read or that
            holds no triangles, and every error of :class:`MeshSurface`.
    """
    path = Path(path)
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise InvalidInputError("mesh file", f"one of {', '.join(MESH_SUFFIXES)}", str(path))
    if not path.is_file():
        raise InvalidInputError("mesh file", "an existing file", f"{path} (not found)")
    if not (np.isfinite(scale_to_m) and scale_to_m > 0):
        raise InvalidInputError("scale_to_m", "a finite scale > 0", f"{scale_to_m}")
    try:
        import trimesh
    except ImportError as exc:
        from stereotrack.extra_install import install_command

        raise InvalidInputError("mesh file", f"trimesh to read it ({install_command('surface')})",
                                "trimesh not installed") from exc
    try:
        mesh = trimesh.load(path, force="mesh", process=True)
    except Exception as exc:  # noqa: BLE001 (trimesh raises many kinds on a bad file)
        raise InvalidInputError("mesh file", "a readable STL, OBJ or PLY",
                                f"{path}: {exc}") from exc
    faces = np.asarray(getattr(mesh, "faces", np.empty((0, 3))))
    if faces.size == 0:
        raise InvalidInputError("mesh file", "at least one triangle", f"{path}: none")
    return MeshSurface(np.asarray(mesh.vertices) * scale_to_m, faces, T_world_part,
                       name=path.name)
