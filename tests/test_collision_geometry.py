"""Collision geometry: the capsule fit, the shipped KR 16-2 capsules, the combined cell model."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stereotrack import load_robot
from stereotrack.collision import (
    KR16_2_CAPSULES,
    STEREO_CAMERA_CAPSULE,
    CellDescription,
    CollisionModel,
    LinkCapsule,
    default_cell,
)
from stereotrack.collision.capsule_fit import (
    fit_capsule,
    segment_distance,
    smallest_enclosing_circle,
)
from stereotrack.errors import InvalidInputError, UnknownNameError
from stereotrack.sim import gantry_pose


def test_smallest_enclosing_circle_of_a_square_and_its_centre():
    pts = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0], [0.0, 0.0], [0.5, 0.2]])
    c, r = smallest_enclosing_circle(pts)
    np.testing.assert_allclose(c, [0.0, 0.0], atol=1e-12)
    assert r == pytest.approx(math.sqrt(2.0), abs=1e-12)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_fitted_capsule_contains_every_point_of_a_random_cloud(seed):
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(60, 3)) * rng.uniform(0.05, 0.5, size=3) + rng.normal(size=3)
    cap = fit_capsule(pts)
    assert np.all(cap.contains(pts, tol_m=1e-9))


def test_fit_of_points_sampled_on_a_capsule_gives_that_capsule_back():
    rng = np.random.default_rng(3)
    p0, p1, r = np.array([0.0, 0.0, -0.3]), np.array([0.0, 0.0, 0.3]), 0.1
    u = rng.normal(size=(3000, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    s = rng.uniform(0, 1, 3000)[:, None]
    on_cylinder = p0 + s * (p1 - p0) + r * np.column_stack([u[:, 0], u[:, 1], 0 * u[:, 2]]) \
        / np.linalg.norm(u[:, :2], axis=1)[:, None]
    caps = np.vstack([p0 + r * u[u[:, 2] < 0], p1 + r * u[u[:, 2] > 0]])
    cap = fit_capsule(np.vstack([on_cylinder, caps]))
    assert cap.radius_m == pytest.approx(r, abs=2e-3)
    assert abs(cap.p1_m[2] - cap.p0_m[2]) == pytest.approx(0.6, abs=5e-3)


def test_fit_of_a_single_point_is_a_point():
    cap = fit_capsule(np.array([[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]]))
    assert cap.radius_m == 0.0
    np.testing.assert_array_equal(cap.p0_m, cap.p1_m)


def test_fit_refuses_bad_input():
    with pytest.raises(InvalidInputError):
        fit_capsule(np.zeros((0, 3)))
    with pytest.raises(InvalidInputError):
        fit_capsule(np.array([[0.0, np.nan, 0.0]]))


def test_segment_distance_hand_cases():
    p0, p1 = np.zeros(3), np.array([1.0, 0.0, 0.0])
    pts = np.array([[0.5, 2.0, 0.0], [-3.0, 0.0, 4.0], [2.0, 0.0, 0.0]])
    np.testing.assert_allclose(segment_distance(pts, p0, p1), [2.0, 5.0, 1.0])


def test_shipped_capsules_are_on_links_of_the_urdf():
    robot = load_robot("kr16_2")
    for c in (*KR16_2_CAPSULES, STEREO_CAMERA_CAPSULE):
        assert robot.model.existFrame(c.link), c
        assert 0.0 < c.radius_m < 0.4
    assert {c.link for c in KR16_2_CAPSULES} == {"base_link"} | {f"link_{i}" for i in range(1, 7)}


def test_capsules_sit_where_the_links_are():
    """Each capsule's segment centre, placed by Pinocchio, moves with its link frame."""
    robot = load_robot("kr16_2")
    model = CollisionModel(robot, None, None)
    q = np.radians([30.0, -60.0, 80.0, 20.0, -40.0, 10.0])
    pin.updateGeometryPlacements(model.model, model.data, model.geometry_model,
                                 model.geometry_data, q)
    pin.framesForwardKinematics(robot.model, robot.data, q)
    for i, g in enumerate(model.geometries):
        cap = next(c for c in (*KR16_2_CAPSULES, STEREO_CAMERA_CAPSULE)
                   if g.name == f"follower/{c.label}")
        oMf = robot.data.oMf[robot.model.getFrameId(cap.link)]
        expected = oMf.act(0.5 * (np.array(cap.p0_m) + np.array(cap.p1_m)))
        np.testing.assert_allclose(model.geometry_data.oMg[i].translation, expected, atol=1e-12)


def test_pairs_are_follower_against_leader_and_cell_with_the_exclusions():
    follower = load_robot("kr16_2")
    leader = load_robot("kr16_2", T_world_base=gantry_pose((3.8, 0.0, 2.6)))
    cell = default_cell()
    model = CollisionModel(follower, leader, cell)
    n_follower = len(KR16_2_CAPSULES) + 1
    n_obstacles = len(KR16_2_CAPSULES) + len(cell.object_names)
    excluded = len(cell.object_names) + 1  # the base against the cell, link_1 against the floor
    assert model.n_pairs == n_follower * n_obstacles - excluded
    names = set(model.pair_names)
    assert ("follower/base_link", "leader/link_4") in names
    assert ("follower/base_link", "cell/floor") not in names
    assert ("follower/link_1", "cell/floor") not in names
    assert ("follower/camera", "cell/gantry_bridge") in names
    assert all(a.startswith("follower/") for a, _ in model.pair_names)
    assert model.nq == 12


def test_leader_mount_travels_with_the_leader_base():
    follower = load_robot("kr16_2")
    for x in (2.6, 3.8):
        leader = load_robot("kr16_2", T_world_base=gantry_pose((x, 0.0, 2.6)))
        model = CollisionModel(follower, leader, default_cell())
        i = next(i for i, g in enumerate(model.geometries) if g.name == "cell/gantry_bridge")
        pin.updateGeometryPlacements(model.model, model.data, model.geometry_model,
                                     model.geometry_data, np.zeros(12))
        np.testing.assert_allclose(model.geometry_data.oMg[i].translation, [x, 0.0, 2.75],
                                   atol=1e-12)


def test_model_refuses_unknown_links_and_duplicate_labels():
    robot = load_robot("kr16_2")
    with pytest.raises(UnknownNameError):
        CollisionModel(robot, None, None, follower_capsules=(
            LinkCapsule("link_9", (0, 0, 0), (0, 0, 1), 0.1),))
    twice = (LinkCapsule("link_2", (0, 0, 0), (0, 0, 1), 0.1),
             LinkCapsule("link_2", (0, 0, 0), (0, 0, 1), 0.1))
    with pytest.raises(InvalidInputError):
        CollisionModel(robot, None, None, follower_capsules=twice, camera_capsule=None)
    with pytest.raises(InvalidInputError):
        CollisionModel(robot, None, None, follower_capsules=(
            LinkCapsule("link_2", (0, 0, 0), (0, 0, 1), -0.1),))


def test_a_model_without_leader_or_cell_has_no_pairs():
    model = CollisionModel(load_robot("kr16_2"), None, CellDescription("empty", None, (), ()))
    assert model.n_pairs == 0
