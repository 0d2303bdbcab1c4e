"""Distances against hand-computed cases, and the distance Jacobian against finite differences."""

from __future__ import annotations

import math

import coal
import numpy as np
import pinocchio as pin
import pytest
from fd import assert_jacobian_close, fd_jacobian

from stereotrack import load_robot
from stereotrack.collision import (
    CellBox,
    CellDescription,
    CellDistances,
    CellWall,
    CollisionModel,
    LinkCapsule,
    default_cell,
)
from stereotrack.collision.model import cell_shapes
from stereotrack.sim import gantry_pose

ARM = LinkCapsule("link_3", (0.0, 0.0, 0.0), (0.5, 0.0, 0.0), 0.1, name="arm")
"""At q = 0 the link_3 frame is at (0.94, 0, 0.675), x along the world's x."""


def _distance(model: CollisionModel, q: np.ndarray, pair: tuple[str, str]) -> float:
    d = CellDistances(model)
    d.update(q)
    return float(d.distances_m()[model.pair_index(*pair)])


def _floor_and_wall() -> CellDescription:
    return CellDescription("hand", 0.0, (CellWall("wall", (2.0, 0.0, 0.0), (-1.0, 0.0, 0.0)),), ())


def test_capsule_and_the_floor_plane_hand_computed():
    model = CollisionModel(load_robot("kr16_2"), None, _floor_and_wall(),
                           follower_capsules=(ARM,), camera_capsule=None)
    # q = 0: the segment from (0.94, 0, 0.675) to (1.44, 0, 0.675), radius 0.1
    assert _distance(model, np.zeros(6), ("follower/arm", "cell/floor")) == pytest.approx(0.575)
    assert _distance(model, np.zeros(6), ("follower/arm", "cell/wall")) == pytest.approx(
        2.0 - 1.44 - 0.1)
    # A3 = +30 deg turns link_3 about +y: its end goes down by 0.5 sin 30 = 0.25
    q = np.radians([0.0, 0.0, 30.0, 0.0, 0.0, 0.0])
    assert _distance(model, q, ("follower/arm", "cell/floor")) == pytest.approx(0.325)
    assert _distance(model, q, ("follower/arm", "cell/wall")) == pytest.approx(
        2.0 - (0.94 + 0.5 * math.cos(math.radians(30.0))) - 0.1)
    # A3 = +90 deg: the segment points straight down, its end at 0.675 - 0.5
    q = np.radians([0.0, 0.0, 90.0, 0.0, 0.0, 0.0])
    assert _distance(model, q, ("follower/arm", "cell/floor")) == pytest.approx(0.675 - 0.5 - 0.1)
    # A2 = +20 deg as well: the end goes below the floor, a signed (negative) distance
    q = np.radians([0.0, 20.0, 90.0, 0.0, 0.0, 0.0])
    end_z = 0.675 - 0.68 * math.sin(math.radians(20.0)) - 0.5 * math.cos(math.radians(20.0))
    assert _distance(model, q, ("follower/arm", "cell/floor")) == pytest.approx(end_z - 0.1)
    assert end_z - 0.1 < 0


def _box(name: str, center: tuple[float, float, float], yaw_deg: float = 0.0) -> CellBox:
    return CellBox(name, (1.0, 1.0, 1.0), center, (0.0, 0.0, yaw_deg), "boxes")


@pytest.mark.parametrize(
    ("center", "yaw_deg", "expected_m"),
    [
        ((2.0, 0.0, 0.0), 0.0, 1.0),                     # face to face
        ((2.0, 0.0, 0.0), 45.0, 1.5 - math.sqrt(0.5)),   # a vertical edge toward the face
        ((2.0, 2.0, 0.0), 0.0, math.sqrt(2.0)),          # edge to edge across the diagonal
        ((0.9, 0.3, 0.0), 0.0, -0.1),                    # overlapping: penetration depth
        ((1.0, 0.0, 0.0), 0.0, 0.0),                     # touching
    ],
)
def test_two_boxes_hand_computed(center, yaw_deg, expected_m):
    """Two unit cubes of the cell file format, placed as the collision model places them."""
    cell = CellDescription("boxes", None, (), (_box("a", (0.0, 0.0, 0.0)),
                                               _box("b", center, yaw_deg)))
    (_, Ma, a), (_, Mb, b) = cell_shapes(cell)
    request = coal.DistanceRequest()
    request.enable_signed_distance = True
    result = coal.DistanceResult()
    d = coal.distance(a, coal.Transform3s(Ma.rotation, Ma.translation),
                      b, coal.Transform3s(Mb.rotation, Mb.translation), request, result)
    assert d == pytest.approx(expected_m, abs=1e-6)


def test_two_capsules_follower_and_leader_hand_computed():
    follower = load_robot("kr16_2")
    facing = np.eye(4)
    facing[:3, :3] = np.diag([-1.0, -1.0, 1.0])  # turned about z to face the follower
    for x_base, expected in ((4.0, 4.0 - 0.94 - 0.5 - (0.94 + 0.5) - 0.2),
                             (3.0, (3.0 - 0.94 - 0.5) - 1.44 - 0.2)):
        T = facing.copy()
        T[:3, 3] = (x_base, 0.0, 0.0)
        leader = load_robot("kr16_2", T_world_base=T)
        model = CollisionModel(follower, leader, None, follower_capsules=(ARM,),
                               leader_capsules=(ARM,), camera_capsule=None)
        d = _distance(model, np.zeros(12), ("follower/arm", "leader/arm"))
        assert d == pytest.approx(expected, abs=1e-9)
    assert expected < 0  # the second case overlaps by 8 cm: a signed distance


def _default_model(x_leader: float = 2.6) -> CollisionModel:
    return CollisionModel(load_robot("kr16_2"),
                          load_robot("kr16_2", T_world_base=gantry_pose((x_leader, 0.0, 2.6))),
                          default_cell())


@pytest.mark.parametrize("seed", range(6))
def test_distance_jacobian_and_obstacle_rate_match_finite_differences(seed):
    model = _default_model()
    dist = CellDistances(model)
    rng = np.random.default_rng(seed)
    q_f = np.radians([0.0, -80.0, 90.0, 0.0, 0.0, 0.0]) + rng.normal(0.0, 0.3, 6)
    q_l = np.radians([0.0, -60.0, 60.0, 0.0, 60.0, 0.0]) + rng.normal(0.0, 0.3, 6)
    q = np.concatenate([q_f, q_l])
    dist.update(q)
    d = dist.distances_m()
    leader_pairs = [i for i, (_, b) in enumerate(model.pair_names) if b.startswith("leader/")]
    for i in (int(np.argmin(d)), min(leader_pairs, key=lambda i: d[i])):
        q_dot_leader = rng.normal(size=6)
        pair = dist.pair(i, q_dot_leader)

        def d_of(x, i=i):
            dist.update(x)
            return np.array([dist.distances_m()[i]])

        J_fd = fd_jacobian(d_of, q, h=1e-5, order=2)
        assert_jacobian_close(pair.jacobian_m_rad[None, :], J_fd[:, :6], rtol=1e-5, atol=1e-8,
                              label=str(model.pair_names[i]))
        rate_fd = float(J_fd[0, 6:] @ q_dot_leader)
        assert pair.obstacle_rate_m_s == pytest.approx(rate_fd, rel=1e-5, abs=1e-8)
        assert np.linalg.norm(pair.normal_world) == pytest.approx(1.0)
        # the normal points from the obstacle point to the follower point
        gap = pair.p_follower_world_m - pair.p_obstacle_world_m
        if pair.distance_m > 1e-6:
            np.testing.assert_allclose(gap / np.linalg.norm(gap), pair.normal_world, atol=1e-9)


def test_minimum_is_the_smallest_pair_and_matches_the_array():
    model = _default_model()
    dist = CellDistances(model)
    dist.update(model.joint_vector(np.radians([0.0, -90.0, 90.0, 0.0, 0.0, 0.0]), None))
    i, d = dist.minimum()
    assert d == pytest.approx(float(dist.distances_m().min()))
    assert i == int(np.argmin(dist.distances_m()))


def test_contact_normal_fallbacks_for_degenerate_contacts():
    """coal gives no normal for concentric shapes: the centres' direction, else world +z."""
    model = CollisionModel(load_robot("kr16_2"), None, _floor_and_wall(),
                           follower_capsules=(ARM,), camera_capsule=None)
    dist = CellDistances(model)
    dist.update(np.zeros(6))
    i = model.pair_index("follower/arm", "cell/floor")
    n = dist._contact_normal(i, np.zeros(3))
    centre = np.array(model.geometry_data.oMg[int(model.pair_geometries[i, 0])].translation)
    np.testing.assert_allclose(n, centre / np.linalg.norm(centre))
    np.testing.assert_allclose(dist._contact_normal(i, np.array([0.0, 0.0, 2.0])), [0, 0, -1])
    oMg = model.geometry_data.oMg
    oMg[int(model.pair_geometries[i, 0])] = pin.SE3.Identity()
    np.testing.assert_allclose(dist._contact_normal(i, np.zeros(3)), [0.0, 0.0, 1.0])
