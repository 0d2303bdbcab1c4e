"""Simple meshes for the scene: boxes, spheres, a tiled floor (as :class:`MeshPart`)."""

from __future__ import annotations

import functools

import numpy as np

from stereotrack.view.collada import MeshPart

__all__ = ["box", "floor_tiles", "icosphere", "transformed"]


def transformed(part: MeshPart, R: np.ndarray, p: np.ndarray) -> MeshPart:
    """The part with its vertices mapped by x -> R x + p."""
    return part._replace(vertices_m=part.vertices_m @ np.asarray(R).T + np.asarray(p))


def box(size_m: tuple[float, float, float], centre_m: tuple[float, float, float],
        rgb: tuple[float, float, float], material: str = "") -> MeshPart:
    """An axis-aligned box (12 triangles, outward counter-clockwise)."""
    s = 0.5 * np.asarray(size_m, dtype=float)
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    faces = np.array([
        [0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5],  # -x, +x
        [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6],  # -y, +y
        [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3],  # -z, +z
    ], dtype=np.int32)
    return MeshPart(corners * s + np.asarray(centre_m, dtype=float), faces, rgb, material)


def _midpoint(verts: list[np.ndarray], cache: dict[tuple[int, int], int], a: int, b: int
              ) -> int:
    """Index of the unit vertex between a and b (added once)."""
    key = (min(a, b), max(a, b))
    if key not in cache:
        m = verts[a] + verts[b]
        verts.append(m / np.linalg.norm(m))
        cache[key] = len(verts) - 1
    return cache[key]


@functools.lru_cache(maxsize=8)
def _unit_icosphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    t = (1.0 + 5.0**0.5) / 2.0
    v = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t],
         [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]]
    f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
         [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
         [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    verts = [np.asarray(p, float) / np.linalg.norm(p) for p in v]
    faces = [tuple(x) for x in f]
    for _ in range(subdivisions):
        midpoint: dict[tuple[int, int], int] = {}
        new = []
        for a, b, c in faces:
            ab, bc, ca = (_midpoint(verts, midpoint, i, j) for i, j in ((a, b), (b, c), (c, a)))
            new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new
    return np.array(verts), np.array(faces, dtype=np.int32)


def icosphere(radius_m: float, rgb: tuple[float, float, float], subdivisions: int = 2,
              material: str = "") -> MeshPart:
    """A sphere about the origin (20 * 4^subdivisions triangles)."""
    v, f = _unit_icosphere(subdivisions)
    return MeshPart(v * radius_m, f.copy(), rgb, material)


def floor_tiles(centre_xy_m: tuple[float, float], half_size_m: float, tile_m: float,
                rgb_light: tuple[float, float, float], rgb_dark: tuple[float, float, float]
                ) -> tuple[MeshPart, MeshPart]:
    """A checkerboard on z = 0: the light tiles and the dark tiles, as two parts."""
    n = max(int(round(2 * half_size_m / tile_m)), 1)
    x0 = centre_xy_m[0] - half_size_m
    y0 = centre_xy_m[1] - half_size_m
    parts = []
    for parity, rgb in ((0, rgb_light), (1, rgb_dark)):
        verts, faces = [], []
        for i in range(n):
            for j in range(n):
                if (i + j) % 2 != parity:
                    continue
                x, y = x0 + i * tile_m, y0 + j * tile_m
                k = len(verts)
                verts += [[x, y, 0], [x + tile_m, y, 0], [x + tile_m, y + tile_m, 0],
                          [x, y + tile_m, 0]]
                faces += [[k, k + 1, k + 2], [k, k + 2, k + 3]]
        parts.append(MeshPart(np.array(verts, float).reshape(-1, 3),
                              np.array(faces, np.int32).reshape(-1, 3), rgb, "floor"))
    return parts[0], parts[1]
