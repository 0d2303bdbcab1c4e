"""Fitting an enclosing capsule to a link's collision mesh (how the shipped capsules were made).

A capsule is a segment p0-p1 (link frame, m) swept by a ball of radius r: every point within r
of the segment. The fit finds, for a triangle mesh's vertices V (N x 3), a capsule that
contains every vertex (so, being convex, every triangle of the mesh) with a small volume

    vol = pi r^2 |p1 - p0| + 4/3 pi r^3.

Procedure, for each candidate axis u (the link frame's x, y, z and the principal axes of V):

1. project V onto the plane normal to u; the smallest enclosing circle of the projections
   (Welzl's algorithm) gives the axis line (through its centre) and the smallest radius r0;
2. with the axial coordinates t_i and radial distances rho_i of the vertices, a radius r >= r0
   needs the segment [t0, t1] with t0 = min_i (t_i + sqrt(r^2 - rho_i^2)),
   t1 = max_i (t_i - sqrt(r^2 - rho_i^2)) (a vertex at rho_i is inside the end ball as far as
   sqrt(r^2 - rho_i^2) beyond the segment's end); r is searched on a grid in [r0, 2 r0];
3. the axis with the smallest volume wins.

Two capsules per link were tried (the mesh cut in two along each link axis at 12 positions,
each triangle whole to one side): none of the seven KR 16-2 links got a smaller total volume,
so the shipped geometry has one capsule per link.

Degenerate cases: fewer than one vertex raises InvalidInputError; a mesh that is a single point
gives a zero-length capsule of radius 0 (callers add their margin).

``python -m stereotrack.collision.capsule_fit MESH_DIR`` prints the table for a directory of
binary STL files (the rtb-data KR 16-2 collision meshes, for instance).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np

from stereotrack.errors import InvalidInputError

__all__ = ["FittedCapsule", "fit_capsule", "read_binary_stl", "segment_distance",
           "smallest_enclosing_circle"]


class FittedCapsule(NamedTuple):
    p0_m: np.ndarray
    """(3,) segment start, link frame."""
    p1_m: np.ndarray
    """(3,) segment end, link frame."""
    radius_m: float

    @property
    def volume_m3(self) -> float:
        length = float(np.linalg.norm(self.p1_m - self.p0_m))
        return math.pi * self.radius_m**2 * length + 4.0 / 3.0 * math.pi * self.radius_m**3

    def contains(self, points_m: np.ndarray, tol_m: float = 1e-9) -> np.ndarray:
        """Which rows of ``points_m`` (N x 3) lie inside (within ``tol_m``)."""
        return segment_distance(points_m, self.p0_m, self.p1_m) <= self.radius_m + tol_m


def segment_distance(points_m: np.ndarray, p0_m: np.ndarray, p1_m: np.ndarray) -> np.ndarray:
    """Distance of each point (N x 3) to the segment p0-p1."""
    d = p1_m - p0_m
    dd = float(d @ d)
    s = np.zeros(points_m.shape[0]) if dd == 0.0 else np.clip((points_m - p0_m) @ d / dd, 0, 1)
    return np.linalg.norm(points_m - (p0_m + s[:, None] * d), axis=1)


def _circle_two(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float]:
    c = 0.5 * (a + b)
    return c, float(np.linalg.norm(a - c))


def _circle_three(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, float]:
    ax, ay = a
    bx, by = b
    cx, cy = c
    d = 2.0 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by))
    if abs(d) < 1e-15:  # collinear: the widest pair
        pairs = [_circle_two(a, b), _circle_two(a, c), _circle_two(b, c)]
        return max(pairs, key=lambda cr: cr[1])
    a2, b2, c2 = ax * ax + ay * ay, bx * bx + by * by, cx * cx + cy * cy
    ux = (a2 * (by - cy) + b2 * (cy - ay) + c2 * (ay - by)) / d
    uy = (a2 * (cx - bx) + b2 * (ax - cx) + c2 * (bx - ax)) / d
    centre = np.array([ux, uy])
    return centre, float(np.linalg.norm(a - centre))


def smallest_enclosing_circle(points: np.ndarray, seed: int = 0) -> tuple[np.ndarray, float]:
    """Welzl's algorithm (iterative form) for (N x 2) points: (centre, radius)."""
    pts = points[np.random.default_rng(seed).permutation(points.shape[0])]
    tol = 1e-12

    def inside(c: np.ndarray, r: float, p: np.ndarray) -> bool:
        return float(np.linalg.norm(p - c)) <= r + tol

    c, r = pts[0].copy(), 0.0
    for i in range(1, pts.shape[0]):
        if inside(c, r, pts[i]):
            continue
        c, r = pts[i].copy(), 0.0
        for j in range(i):
            if inside(c, r, pts[j]):
                continue
            c, r = _circle_two(pts[i], pts[j])
            for k in range(j):
                if not inside(c, r, pts[k]):
                    c, r = _circle_three(pts[i], pts[j], pts[k])
    return c, r


def _fit_along(V: np.ndarray, u: np.ndarray) -> FittedCapsule:
    u = u / np.linalg.norm(u)
    a = np.cross(u, [1.0, 0.0, 0.0])
    if np.linalg.norm(a) < 1e-6:
        a = np.cross(u, [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(u, a)
    P2 = np.column_stack([V @ a, V @ b])
    c2, r0 = smallest_enclosing_circle(P2)
    line = c2[0] * a + c2[1] * b
    t = V @ u
    rho = np.linalg.norm(P2 - c2, axis=1)
    best, best_volume = FittedCapsule(line, line, 0.0), float("inf")
    for r in np.linspace(r0, 2.0 * r0, 41) if r0 > 0 else [0.0]:
        reach = np.sqrt(np.maximum(r * r - rho * rho, 0.0))
        t0 = float(np.min(t + reach))
        t1 = float(np.max(t - reach))
        if t1 < t0:  # the balls alone cover it: a point segment at the middle
            t0 = t1 = 0.5 * (float(t.min()) + float(t.max()))
            r = float(np.max(np.hypot(rho, t - t0)))
        cap = FittedCapsule(line + t0 * u, line + t1 * u, float(r))
        if cap.volume_m3 < best_volume:
            best, best_volume = cap, cap.volume_m3
    return best


def fit_capsule(vertices_m: np.ndarray) -> FittedCapsule:
    """The smallest-volume enclosing capsule over the candidate axes (see module docstring)."""
    V = np.asarray(vertices_m, dtype=float)
    if V.ndim != 2 or V.shape[1] != 3 or V.shape[0] < 1 or not np.all(np.isfinite(V)):
        raise InvalidInputError("vertices_m", "a finite (N, 3) array, N >= 1", f"{V.shape}")
    V = np.unique(V, axis=0)
    if V.shape[0] == 1:
        return FittedCapsule(V[0].copy(), V[0].copy(), 0.0)
    centred = V - V.mean(axis=0)
    _, _, Vt = np.linalg.svd(centred, full_matrices=False)
    axes = list(np.eye(3)) + list(Vt)
    fits = [_fit_along(V, u) for u in axes]
    return min(fits, key=lambda c: c.volume_m3)


def read_binary_stl(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (M, 3), triangles (T, 3) of indices) of a binary STL file, in its units."""
    data = Path(path).read_bytes()
    if len(data) < 84:
        raise InvalidInputError(str(path), "a binary STL file", f"{len(data)} bytes")
    n = int(np.frombuffer(data[80:84], dtype="<u4")[0])
    record = np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    if len(data) < 84 + n * record.itemsize:
        raise InvalidInputError(str(path), f"{n} triangles of 50 bytes", f"{len(data)} bytes")
    corners = np.frombuffer(data[84:84 + n * record.itemsize], dtype=record)["v"]
    vertices, inverse = np.unique(corners.reshape(-1, 3).astype(float), axis=0,
                                  return_inverse=True)
    return vertices, inverse.reshape(-1, 3)


def _main(argv: list[str]) -> int:  # pragma: no cover - a maintenance script
    if len(argv) != 1:
        sys.stderr.write("usage: python -m stereotrack.collision.capsule_fit MESH_DIR\n")
        return 2
    for path in sorted(Path(argv[0]).glob("*.stl")):
        V, T = read_binary_stl(path)
        c = fit_capsule(V)
        a, b, d = V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]
        mesh_volume = abs(float(np.einsum("ij,ij->i", a, np.cross(b, d)).sum())) / 6.0
        sys.stdout.write(
            f"{path.stem:10s} p0={np.round(c.p0_m, 4).tolist()} "
            f"p1={np.round(c.p1_m, 4).tolist()} r={c.radius_m:.4f} "
            f"capsule={1000 * c.volume_m3:.1f} L mesh={1000 * mesh_volume:.1f} L\n")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(_main(sys.argv[1:]))
