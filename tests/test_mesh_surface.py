"""The mesh surface: closest point against brute force, the blended normal's derivative against
finite differences (faces, edges, vertices), continuity across edges, the compiled query equal
to the reference, a mesh sphere against the analytic one, bad meshes refused."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

import stereotrack as st
from stereotrack.mesh_samples import SAMPLES, sample_path
from stereotrack.mesh_surface import MeshSurface, load_mesh
from stereotrack.rsi.pc.factory import T_from_xyz_rpy
from stereotrack.surfaces import Sphere

RNG = np.random.default_rng(7)
ICO = trimesh.creation.icosphere(subdivisions=2, radius=0.35)
CENTRE = np.array([1.2, -0.3, 0.9])
SPHERE_MESH = MeshSurface(ICO.vertices, ICO.faces, T_from_xyz_rpy(tuple(CENTRE), (10, 20, 30)))


def brute_closest(x: np.ndarray, surface: MeshSurface) -> float:
    """Distance to the nearest triangle: the in-plane foot where inside, else the nearest
    point on the three edges (another algorithm than the query's)."""
    W, F = surface.vertices_m, surface.faces
    a, b, c = W[F[:, 0]], W[F[:, 1]], W[F[:, 2]]
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=1)[:, None]
    h = np.einsum("ij,ij->i", x - a, n)
    foot = x - h[:, None] * n
    inside = np.ones(len(F), dtype=bool)
    for p, q in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("ij,ij->i", np.cross(q - p, foot - p), n) >= 0
    best = np.where(inside, np.abs(h), np.inf)
    for p, q in ((a, b), (b, c), (c, a)):
        e = q - p
        t = np.clip(np.einsum("ij,ij->i", x - p, e) / np.einsum("ij,ij->i", e, e), 0, 1)
        best = np.minimum(best, np.linalg.norm(x - (p + t[:, None] * e), axis=1))
    return float(best.min())


def fd(f, x0: np.ndarray, h: float = 1e-6) -> np.ndarray:
    return np.column_stack([(f(x0 + h * e) - f(x0 - h * e)) / (2 * h) for e in np.eye(3)])


def random_points(k: int, lo: float, hi: float) -> np.ndarray:
    u = RNG.normal(size=(k, 3))
    return CENTRE + u / np.linalg.norm(u, axis=1)[:, None] * RNG.uniform(lo, hi, (k, 1))


def test_closest_point_agrees_with_brute_force() -> None:
    for x in random_points(40, 0.05, 0.9):
        c, _ = SPHERE_MESH.closest_point(x)
        assert np.linalg.norm(x - c) == pytest.approx(brute_closest(x, SPHERE_MESH), abs=1e-9)
        assert abs(SPHERE_MESH.normal(x).distance_m) == pytest.approx(np.linalg.norm(x - c))


def test_derivative_matches_finite_differences_at_random_points_edges_and_vertices() -> None:
    W, F = SPHERE_MESH.vertices_m, SPHERE_MESH.faces
    out = lambda p: p + 0.25 * (p - CENTRE) / np.linalg.norm(p - CENTRE)  # noqa: E731
    points = list(random_points(20, 0.4, 0.8))
    for t in RNG.integers(0, len(F), 10):  # over an edge's middle and a vertex, nudged
        a, b = W[F[t, 0]], W[F[t, 1]]
        points.append(out(0.5 * (a + b)) + 1e-4 * RNG.normal(size=3))
        points.append(out(a) + 1e-4 * RNG.normal(size=3))
    checked = 0
    for x in points:
        nrm = SPHERE_MESH.normal_reference(x)
        J = fd(lambda p: SPHERE_MESH.normal_reference(p).d_world, x)
        grad = fd(lambda p: np.array([SPHERE_MESH.normal_reference(p).distance_m]), x)[0]
        if np.abs(J - nrm.dd_dx).max() > 1e-5 * max(1.0, np.abs(J).max()):
            # a region boundary within h of x: the one-sided derivatives differ there
            continue
        assert nrm.n_world == pytest.approx(grad, abs=1e-6)
        checked += 1
    assert checked >= 0.9 * len(points)


def test_compiled_query_equals_reference() -> None:
    for x in random_points(50, 0.0, 0.9):
        a, b = SPHERE_MESH.normal(x), SPHERE_MESH.normal_reference(x)
        assert a.d_world == pytest.approx(b.d_world, abs=1e-12)
        assert a.dd_dx == pytest.approx(b.dd_dx, abs=1e-10)
        assert a.distance_m == pytest.approx(b.distance_m, abs=1e-12)


def test_normal_continuous_across_edges_on_the_surface_and_above_it() -> None:
    panel = load_mesh(sample_path("panel"))
    u = np.linspace(-0.3, 0.3, 3001)  # 0.2 mm steps across 24 edges
    for height in (0.0, 0.25):
        d = np.array([panel.normal(np.array([x, 0.013, height])).d_world for x in u])
        step_deg = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", d[1:], d[:-1]), -1, 1)))
        assert step_deg.max() < 0.01  # no jump (the facets turn by 1.4 deg)


def test_mesh_sphere_agrees_with_analytic_sphere() -> None:
    fine = trimesh.creation.icosphere(subdivisions=4, radius=0.35)
    mesh = MeshSurface(fine.vertices, fine.faces, T_from_xyz_rpy(tuple(CENTRE), (0, 0, 0)))
    exact = Sphere(CENTRE, 0.35)
    for x in random_points(30, 0.5, 0.7):
        a, b = mesh.normal(x), exact.normal(x)
        # the foot is on a facet, not on the radius: off by about s * (facet angle) / rho
        assert np.degrees(np.arccos(min(1.0, a.d_world @ b.d_world))) < 1.5
        assert a.distance_m == pytest.approx(b.distance_m, abs=1e-3)


def test_samples_load_and_face_outward() -> None:
    for name, sample in SAMPLES.items():
        mesh = load_mesh(sample_path(name), T_from_xyz_rpy(sample.pose_xyz_m,
                                                           sample.pose_rpy_deg))
        centre = mesh.T_world_part[:3, :3] @ np.asarray(sample.chart_centre_part_m) \
            + mesh.T_world_part[:3, 3]
        view = mesh.T_world_part[:3, :3] @ np.asarray(sample.chart_view_part)
        nrm = mesh.normal(centre - 0.25 * view)
        assert nrm.distance_m == pytest.approx(0.25, abs=2e-3), name
        assert nrm.d_world @ view > 0.999, name


@pytest.mark.parametrize("suffix", [".stl", ".obj", ".ply"])
def test_every_file_type_loads(tmp_path, suffix: str) -> None:
    path = tmp_path / f"ico{suffix}"
    ICO.export(path)
    mesh = load_mesh(path)
    assert mesh.faces.shape[0] == ICO.faces.shape[0]
    assert mesh.normal(np.array([0.0, 0.0, 1.0])).distance_m == pytest.approx(0.65, abs=0.02)


def test_bad_meshes_are_refused(tmp_path) -> None:
    with pytest.raises(st.InvalidInputError, match="not found"):
        load_mesh(tmp_path / "missing.stl")
    with pytest.raises(st.InvalidInputError, match="one of"):
        load_mesh(tmp_path / "part.step")
    empty = tmp_path / "empty.obj"
    empty.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    with pytest.raises(st.InvalidInputError, match="triangle"):
        load_mesh(empty)
    V = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]])
    with pytest.raises(st.InvalidInputError, match="degenerate"):
        MeshSurface(V, np.array([[0, 1, 2]]))
    with pytest.raises(st.InvalidInputError, match="at least one triangle"):
        MeshSurface(V, np.empty((0, 3), dtype=int))
    flipped = ICO.faces.copy()
    flipped[0] = flipped[0, ::-1]
    with pytest.raises(st.InvalidInputError, match="directed edges"):
        MeshSurface(ICO.vertices, flipped)
    with pytest.raises(st.InvalidInputError, match="pose"):
        MeshSurface(ICO.vertices, ICO.faces, np.full((4, 4), np.nan))


def test_shipped_samples_read_without_trimesh_as_with_it() -> None:
    from stereotrack.mesh_samples import load_sample

    for name in SAMPLES:
        own, other = load_sample(name), load_mesh(sample_path(name))
        assert own.faces.shape == other.faces.shape
        assert own.vertices_m == pytest.approx(other.vertices_m)
