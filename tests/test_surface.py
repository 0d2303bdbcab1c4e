"""Surface tasks (eq 25): normals, the surface-normal task's Jacobian, secondary tasks, a run."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as hs

import stereotrack as st
from stereotrack.line_of_sight import line_of_sight
from stereotrack.secondary import solve_secondary
from stereotrack.sim.surface_run import default_surfaces, run_surface_task
from stereotrack.surface_motion import SurfaceStandOff, SurfaceSweep, sweep_tangent
from stereotrack.surfaces import Cylinder, Sphere
from stereotrack.tasks.surface_normal import SurfaceNormalTask


def fd_jacobian(f, x0: np.ndarray, h: float = 1e-5) -> np.ndarray:
    """Central differences, columns = perturbations of x0's entries."""
    cols = []
    for i in range(x0.size):
        e = np.zeros_like(x0)
        e[i] = h
        cols.append((f(x0 + e) - f(x0 - e)) / (2 * h))
    return np.column_stack(cols)


fd_jacobian_q = fd_jacobian


def assert_jacobian_close(J, J_fd, rtol: float = 1e-5, label: str = "") -> None:
    tol = 1e-8 + rtol * float(np.max(np.abs(J_fd)))
    assert float(np.max(np.abs(J - J_fd))) <= tol, label


ROBOT = st.load_robot("kr16_2")
SPHERE = Sphere(np.array([1.6, -0.7, 1.2]), 0.35)
CYLINDER = Cylinder(np.array([1.6, -0.6, 0.0]), np.array([0.2, 0.1, 1.0]), 0.3)
SURFACES = [SPHERE, CYLINDER]
Q_NEAR = np.radians([0.0, -60.0, 60.0, 90.0, 50.0, 0.0])

joint_offsets = hs.lists(hs.floats(-0.3, 0.3), min_size=6, max_size=6)


@pytest.mark.parametrize("surface", SURFACES, ids=["sphere", "cylinder"])
def test_normal_direction_and_distance_derivatives(surface) -> None:
    x0 = np.array([1.2, -0.2, 1.0])
    nrm = surface.normal(x0)
    assert np.linalg.norm(nrm.d_world) == pytest.approx(1.0)
    assert nrm.d_world == pytest.approx(-nrm.n_world)
    assert_jacobian_close(nrm.dd_dx, fd_jacobian(lambda x: surface.normal(x).d_world, x0),
                          label="dd/dx")
    grad = fd_jacobian(lambda x: np.array([surface.normal(x).distance_m]), x0)[0]
    assert nrm.n_world == pytest.approx(grad, abs=1e-8)


def test_surface_distance_by_hand() -> None:
    assert SPHERE.normal(np.array([1.6, -0.7, 2.0])).distance_m == pytest.approx(0.8 - 0.35)
    cyl = Cylinder(np.zeros(3), np.array([0.0, 0.0, 1.0]), 0.3)
    assert cyl.normal(np.array([0.0, 1.0, 5.0])).distance_m == pytest.approx(0.7)


@pytest.mark.parametrize("surface", SURFACES, ids=["sphere", "cylinder"])
def test_degenerate_surface_points_raise(surface) -> None:
    at = surface.centre_m if isinstance(surface, Sphere) else surface.point_m + surface.axis
    with pytest.raises(st.TaskUndefinedError):
        surface.normal(at)
    with pytest.raises(st.InvalidInputError):
        Sphere(np.array([0.0, 0.0, np.nan]), 1.0)
    with pytest.raises(st.InvalidInputError):
        Cylinder(np.zeros(3), np.zeros(3), 1.0)


@settings(max_examples=25, deadline=None)
@given(offsets=joint_offsets, which=hs.sampled_from([0, 1]))
def test_surface_normal_task_jacobian_matches_finite_differences(offsets, which) -> None:
    surface = SURFACES[which]
    task = SurfaceNormalTask(surface)
    q = Q_NEAR + np.asarray(offsets)
    anchor = np.array([5.0, 5.0, 5.0])  # the task ignores the target

    def psi(qq: np.ndarray) -> np.ndarray:
        return task.evaluate(line_of_sight(ROBOT.camera_state(qq), anchor)).error

    terms = task.evaluate(line_of_sight(ROBOT.camera_state(q), anchor))
    assert_jacobian_close(terms.jacobian, fd_jacobian_q(psi, q), rtol=1e-5, label="Jt surface")
    assert np.all(terms.target_jacobian == 0.0)


def test_surface_normal_task_error_is_zero_when_normal() -> None:
    x, R = ROBOT.camera_pose(Q_NEAR)
    sphere = Sphere(x + 0.6 * R[:, 2], 0.3)
    terms = SurfaceNormalTask(sphere).evaluate(line_of_sight(ROBOT.camera_state(Q_NEAR),
                                                             sphere.centre_m))
    assert np.linalg.norm(terms.error) < 1e-12
    assert np.linalg.matrix_rank(terms.jacobian) == 2


def test_secondary_task_never_disturbs_the_primary_and_is_met_when_feasible() -> None:
    task = SurfaceNormalTask(SPHERE)
    secondary = [SurfaceStandOff(SPHERE, 0.25, 2.0), SurfaceSweep(SPHERE, 0.05)]
    ctrl = st.PointingController(ROBOT, task, gain_per_s=3.0, period_s=0.004,
                                 secondary=secondary, damping_threshold=0.0)
    step = ctrl.step(Q_NEAR, SPHERE.centre_m)
    los = line_of_sight(ROBOT.camera_state(Q_NEAR), SPHERE.centre_m)
    terms = task.evaluate(los)
    assert terms.jacobian @ step.q_dot_rad_s == pytest.approx(-3.0 * terms.error, abs=1e-9)
    J2 = np.vstack([s.evaluate(Q_NEAR, los)[0] for s in secondary])
    v2 = np.concatenate([s.evaluate(Q_NEAR, los)[1] for s in secondary])
    assert J2 @ step.q_dot_rad_s == pytest.approx(v2, abs=1e-4)


def test_solve_secondary_projects_into_the_null_space() -> None:
    rng = np.random.default_rng(0)
    Jt = rng.normal(size=(2, 6))
    N = np.eye(6) - np.linalg.pinv(Jt) @ Jt
    J2 = rng.normal(size=(2, 6))
    dq, N2 = solve_secondary(J2, np.array([0.3, -0.2]), N, np.zeros(6))
    assert Jt @ dq == pytest.approx(np.zeros(2), abs=1e-12)
    assert J2 @ dq == pytest.approx([0.3, -0.2], abs=1e-5)
    assert Jt @ N2 == pytest.approx(np.zeros((2, 6)), abs=1e-12)
    assert pytest.approx(np.zeros((2, 6)), abs=1e-5) == J2 @ N2


def test_sweep_tangent_is_tangent() -> None:
    for surface in SURFACES:
        x = np.array([1.2, -0.3, 1.1])
        t = sweep_tangent(surface, x)
        assert np.linalg.norm(t) == pytest.approx(1.0)
        assert t @ surface.normal(x).n_world == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("name", ["sphere", "cylinder"])
def test_tool_stays_normal_holds_stand_off_and_moves_along_the_surface(name: str) -> None:
    surface, q0 = default_surfaces()[name]
    run = run_surface_task(ROBOT, surface, q0, duration_s=6.0)
    assert run.alignment_error_deg[0] > 5.0 and abs(run.distance_error_m[0]) > 0.03
    late = run.t_s > 3.0
    assert run.alignment_error_deg[late].max() < 0.05
    assert np.abs(run.distance_error_m[late]).max() < 1e-3
    assert run.path_length_m[-1] > 0.2  # ~0.05 m/s along the surface
