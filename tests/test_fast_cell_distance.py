"""The compiled collision distances against Pinocchio + coal (the reference), and their rates."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest
from fd import fd_jacobian
from hypothesis import given, settings
from hypothesis import strategies as st

from stereotrack.collision import CellDistances, cell_collision_model, clearance_m
from stereotrack.fast.distances import (
    PARALLEL_FROM_ROWS,
    FastCellDistances,
    fast_clearance,
    fast_clearance_m,
)
from stereotrack.fast.segment_distance import capsule_box_into, capsule_capsule_into
from stereotrack.sim import paper_cell
from stereotrack.sim.scenarios import CROSSING_LEADER_BASE_M

TOL_M = 1e-9


@pytest.fixture(scope="module")
def cell_model():
    cell = paper_cell(leader_base_m=CROSSING_LEADER_BASE_M)
    model = cell_collision_model(cell.follower, cell.leader)
    lo = np.r_[cell.follower.lower_rad, cell.leader.lower_rad]
    hi = np.r_[cell.follower.upper_rad, cell.leader.upper_rad]
    return model, CellDistances(model), FastCellDistances(model), lo, hi


def _kinds(model) -> np.ndarray:
    return np.array([type(model.geometry_model.geometryObjects[int(b)].geometry).__name__
                     for _, b in model.pair_geometries])


def test_every_pair_agrees_with_coal_over_random_configurations(cell_model):
    model, ref, fast, lo, hi = cell_model
    kinds = _kinds(model)
    rng = np.random.default_rng(1)
    seen_negative = False
    for _ in range(150):
        q = rng.uniform(lo, hi)
        ref.update(q)
        fast.update(q)
        d_ref, d_fast = ref.distances_m(), fast.distances_m()
        seen_negative |= bool((d_ref < 0).any())
        np.testing.assert_allclose(d_fast, d_ref, rtol=0, atol=TOL_M)
        assert fast.minimum()[1] == pytest.approx(ref.minimum()[1], abs=TOL_M)
    assert {"Capsule", "Halfspace", "Box"} <= set(kinds)
    assert seen_negative  # penetrations (the floor) were among them


def test_witness_points_normals_and_rates_agree_with_the_reference(cell_model):
    model, ref, fast, lo, hi = cell_model
    kinds = _kinds(model)
    rng = np.random.default_rng(2)
    q_dot_leader = rng.normal(size=model.n_leader)
    checked = 0
    for _ in range(40):
        q = rng.uniform(lo, hi)
        ref.update(q)
        fast.update(q)
        idx = [i for i in range(model.n_pairs) if kinds[i] != "Box"]  # box witnesses: not unique
        for r, f in zip(ref.pairs(idx, q_dot_leader), fast.pairs(idx, q_dot_leader), strict=True):
            np.testing.assert_allclose(f.p_follower_world_m, r.p_follower_world_m, atol=1e-9)
            np.testing.assert_allclose(f.p_obstacle_world_m, r.p_obstacle_world_m, atol=1e-9)
            np.testing.assert_allclose(f.normal_world, r.normal_world, atol=1e-9)
            np.testing.assert_allclose(f.jacobian_m_rad, r.jacobian_m_rad, atol=1e-9)
            assert f.obstacle_rate_m_s == pytest.approx(r.obstacle_rate_m_s, abs=1e-9)
            checked += 1
    assert checked > 1000


def test_distance_rate_is_the_derivative_of_the_distance(cell_model):
    model, _, fast, lo, hi = cell_model
    rng = np.random.default_rng(3)
    nf = model.n_follower
    for _ in range(10):
        q = rng.uniform(0.8 * lo, 0.8 * hi)
        fast.update(q)
        i = fast.minimum()[0]
        q_dot_leader = rng.normal(size=model.n_leader)
        pr = fast.pair(i, q_dot_leader)

        def d_of(x, i=i):
            fast.update(x)
            return np.array([fast.distances_m()[i]])

        J = fd_jacobian(d_of, q, h=1e-6)[0]
        np.testing.assert_allclose(pr.jacobian_m_rad, J[:nf], atol=1e-6)
        assert pr.obstacle_rate_m_s == pytest.approx(J[nf:] @ q_dot_leader, abs=1e-6)


def test_cutoff_keeps_every_near_pair_and_the_minimum_exact(cell_model):
    model, ref, fast, lo, hi = cell_model
    rng = np.random.default_rng(4)
    for _ in range(100):
        q = rng.uniform(lo, hi)
        ref.update(q)
        fast.update(q, cutoff_m=0.3)
        d_ref = ref.distances_m()
        d = fast.distances_m()
        exact = fast.out[:, 10] == 1.0
        near = d_ref < 0.3
        assert np.all(exact[near])
        np.testing.assert_allclose(d[exact], d_ref[exact], atol=TOL_M)
        assert np.all(d[~exact] <= d_ref[~exact] + TOL_M)  # lower bounds
        assert fast.minimum()[1] == pytest.approx(d_ref.min(), abs=TOL_M)


def test_batched_clearance_equals_the_reference(cell_model):
    model, _, fast, lo, hi = cell_model
    rng = np.random.default_rng(5)
    Q = rng.uniform(lo, hi, size=(50, lo.size))
    nf = model.n_follower
    np.testing.assert_allclose(fast_clearance_m(model, Q[:, :nf], Q[:, nf:]),
                               clearance_m(model, Q[:, :nf], Q[:, nf:]), atol=TOL_M)
    many = rng.uniform(lo, hi, size=(PARALLEL_FROM_ROWS + 7, lo.size))  # over the threads
    d, closest = fast_clearance(fast, many)
    serial = [fast_clearance(fast, many[i:i + 500]) for i in range(0, many.shape[0], 500)]
    np.testing.assert_array_equal(d, np.concatenate([s[0] for s in serial]))
    np.testing.assert_array_equal(closest, np.concatenate([s[1] for s in serial]))


# -- single shapes against coal, near-degenerate segments included ------------------------------
def _coal_capsule(p0: np.ndarray, p1: np.ndarray, r: float
                  ) -> tuple[coal.Capsule, coal.Transform3s]:
    axis = p1 - p0
    length = float(np.linalg.norm(axis))
    z = axis / length if length > 1e-12 else np.array([0.0, 0.0, 1.0])
    R = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), z).matrix()
    return coal.Capsule(r, length), coal.Transform3s(R, 0.5 * (p0 + p1))


def _coal_distance(s1, t1, s2, t2) -> float:
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    res = coal.DistanceResult()
    return float(coal.distance(s1, t1, s2, t2, req, res))


def _segment_distance_search(p0, p1, q0, q1) -> float:
    """An independent check: the distance of P(s) to the segment Q is convex in s; a golden
    section search over s with the point-segment distance in closed form."""
    d2 = q1 - q0
    e = float(d2 @ d2)

    def f(s: float) -> float:
        p = p0 + s * (p1 - p0)
        t = min(max(float((p - q0) @ d2) / e, 0.0), 1.0) if e > 0 else 0.0
        return float(np.linalg.norm(p - q0 - t * d2))

    lo, hi = 0.0, 1.0
    g = (np.sqrt(5.0) - 1.0) / 2.0
    for _ in range(120):
        a, b = hi - g * (hi - lo), lo + g * (hi - lo)
        if f(a) <= f(b):
            hi = b
        else:
            lo = a
    return min(f(0.5 * (lo + hi)), f(0.0), f(1.0))


vec = st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).map(np.array)


@settings(max_examples=100, deadline=None)
@given(p0=vec, d1=vec, q0=vec, d2=vec, ra=st.floats(0.0, 0.3), rb=st.floats(0.0, 0.3),
       tilt=st.sampled_from([0.0, 1e-12, 1e-9, 1e-6, 1e-3, None]),
       shrink=st.sampled_from([1.0, 1.0, 1e-7, 0.0]))
def test_capsule_capsule_matches_coal_near_parallel_and_zero_length(p0, d1, q0, d2, ra, rb, tilt,
                                                                     shrink):
    if tilt is not None:  # near-parallel: d2 is d1 turned by `tilt` rad (and scaled)
        perp = np.cross(d1, [0.3, -0.5, 0.8])
        if np.linalg.norm(perp) < 1e-6 or np.linalg.norm(d1) < 1e-6:
            perp = np.array([1.0, 0.0, 0.0])
        perp /= np.linalg.norm(perp)
        d2 = 0.7 * (d1 + tilt * np.linalg.norm(d1) * perp)
    d1 = d1 * shrink  # zero-length (a sphere) and very short first segments
    p1, q1 = p0 + d1, q0 + d2
    out = np.zeros(10)
    d = capsule_capsule_into(p0, p1, ra, q0, q1, rb, out)
    near_parallel = tilt is not None and tilt <= 1e-6
    # parallel or within 1e-6 rad of it the distance along the segments is all but flat: the closed
    # form and the search agree to ~1e-9 m there (seen: 1.1e-9 at 1e-9 rad)
    assert d + ra + rb == pytest.approx(_segment_distance_search(p0, p1, q0, q1),
                                        abs=1e-8 if near_parallel else TOL_M)
    if shrink != 1e-7:  # coal takes a 1e-7 m capsule for a point (off by its half length)
        ref = _coal_distance(*_coal_capsule(p0, p1, ra), *_coal_capsule(q0, q1, rb))
        # coal's own error on segments within 1e-6 rad of parallel reaches ~2e-7 m (seen on two
        # segments sharing an end point: 0 exactly, coal 1.7e-7; exactly parallel: 4.7e-9), and
        # up to 1e-3 rad on short ones ~3e-6 m (8 and 5.5 mm segments 1 m apart at 1e-3 rad:
        # coal 0.99999987, exactly 0.99999719 = the search's and ours; coal's gjk_tolerance
        # does not change it). Ours is held to the exact search above, at TOL_M
        assert d == pytest.approx(ref, abs=1e-6 if near_parallel else
                                  1e-5 if tilt is not None else TOL_M)
    if d > 1e-6:  # witness points: on the surfaces, their gap the distance along the normal
        a, b, n = out[1:4], out[4:7], out[7:10]
        assert np.linalg.norm(n) == pytest.approx(1.0)
        np.testing.assert_allclose(a - b, d * n, atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(p0=vec, d1=vec, r=st.floats(0.0, 0.2), half=st.lists(st.floats(0.05, 0.6), min_size=3,
                                                             max_size=3),
       rpy=st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3),
       shrink=st.sampled_from([1.0, 1.0, 0.0]))
def test_capsule_box_matches_coal_outside_the_box(p0, d1, r, half, rpy, shrink):
    p0 = 2.0 * p0
    p1 = p0 + d1 * shrink
    R = pin.rpy.rpyToMatrix(*rpy)
    centre = np.array([0.1, -0.2, 0.3])
    out = np.zeros(10)
    d = capsule_box_into(p0, p1, r, centre, R.ravel().copy(), np.array(half), out, np.zeros(8))
    box = coal.Box(*(2.0 * np.array(half)))
    ref = _coal_distance(*_coal_capsule(p0, p1, r), box, coal.Transform3s(R, centre))
    if d + r > 1e-6:  # the segment outside the box: exact (inside: see segment_distance)
        # coal's GJK on a capsule of radius ~0 (a bare segment) is off by up to ~1e-4 m (seen:
        # 0.70004 for a segment 0.7 m above a box's face, where 0.7 is exact)
        # where the capsule still reaches into the box, coal's depth comes from EPA, to ~1e-7 m
        # (seen: -0.0828250 against the exact -0.0828252), and its GJK, outside, to ~1e-7 m too
        # (seen: 0.0750001 for a capsule end 0.075 m above a face, where 0.075 is exact)
        tol = 1e-4 if r <= 1e-3 else 1e-6
        assert d == pytest.approx(ref, abs=tol)
    else:
        assert d <= -r + 1e-12
