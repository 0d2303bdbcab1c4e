"""A sphere given as a mesh against the analytic sphere, the same tool path on both: the
figures side by side (normal error, stand-off, speed, coverage) agree within what the facets
explain, and the mesh's normal field's error shrinks with its facets (the closed loop follows it
where the joints' acceleration bound lets it: at 0.2 m/s over k = 5's 11 mm facets it does not,
its error stays that of k = 4; the report's section 7)."""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack.mesh_samples import sphere_mesh
from stereotrack.mesh_surface import MeshSurface
from stereotrack.sim.mesh_sphere import compare_mesh_sphere
from stereotrack.surfaces import Sphere


@pytest.fixture(scope="module")
def runs():  # noqa: ANN201
    return {name: r.summary() for name, r in compare_mesh_sphere(4).items()}


def test_the_icosphere_is_a_sphere() -> None:
    V, F = sphere_mesh(0.35, 3)
    assert V.shape == (642, 3) and F.shape == (1280, 3)
    assert np.allclose(np.linalg.norm(V, axis=1), 0.35)
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    assert np.all(np.einsum("ij,ij->i", np.cross(b - a, c - a), a + b + c) > 0)  # outward


def test_the_mesh_sphere_agrees_with_the_analytic_one(runs) -> None:
    mesh, exact = runs["mesh"], runs["analytic"]
    assert exact["normal_error_deg"]["max"] < 0.05 and exact["standoff_error_mm"]["max"] < 0.1
    # the blended normal at the closest point against the sphere's at the tool: s a / (2 rho)
    # with facets turning by a = 3.6 deg at the 0.25 m stand-off: 1.3 deg
    assert mesh["normal_error_deg"]["max"] < 2.0
    assert mesh["normal_error_deg"]["rms"] < 1.0
    assert mesh["standoff_error_mm"]["max"] < 1.5
    assert mesh["path_length_m"] == pytest.approx(exact["path_length_m"], abs=0.005)
    assert mesh["speed_error_pct"]["rms"] == pytest.approx(exact["speed_error_pct"]["rms"],
                                                           abs=3.0)
    for key in ("min", "max", "std"):
        assert mesh["coverage"][key] == pytest.approx(exact["coverage"][key], abs=0.02)


def test_finer_facets_give_a_smaller_normal_field_error() -> None:
    rng = np.random.default_rng(5)
    exact = Sphere(np.zeros(3), 0.35)
    u = rng.normal(size=(300, 3))
    X = 0.6 * u / np.linalg.norm(u, axis=1)[:, None]  # at the 0.25 m stand-off
    rms = []
    for k in (4, 5):
        mesh = MeshSurface(*sphere_mesh(0.35, k))
        e = [np.arccos(min(1.0, mesh.normal(x).d_world @ exact.normal(x).d_world)) for x in X]
        rms.append(np.degrees(np.sqrt(np.mean(np.square(e)))))
    assert rms[1] < 0.6 * rms[0] and rms[0] < 0.8
