"""The compiled distances' bounds carried between calls: still bounds, the same exact answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stereotrack.collision import cell_collision_model
from stereotrack.fast.cell_distance import (
    FRAME_WIDTH,
    SCRATCH_SIZE,
    cell_distances_into,
    tree_frames_into,
)
from stereotrack.fast.collision_layout import CAPSULE, G_A, G_B, G_JOINT, G_KIND
from stereotrack.fast.distances import FastCellDistances
from stereotrack.sim import paper_cell
from stereotrack.sim.scenarios import CROSSING_LEADER_BASE_M


@pytest.fixture(scope="module")
def packed():
    cell = paper_cell(leader_base_m=CROSSING_LEADER_BASE_M)
    model = cell_collision_model(cell.follower, cell.leader)
    lo = np.r_[cell.follower.lower_rad, cell.leader.lower_rad]
    hi = np.r_[cell.follower.upper_rad, cell.leader.upper_rad]
    return FastCellDistances(model).arrays, lo, hi


def _fresh(a, q, cutoff):  # noqa: ANN001, ANN202
    """Every pair exact (no state): the truth."""
    out = np.zeros((a.pairs.shape[0], 11))
    cell_distances_into(a.joints, a.geoms, a.pairs, q, np.zeros((a.joints.shape[0], FRAME_WIDTH)),
                        np.zeros((a.geoms.shape[0], 10)), out, np.zeros(SCRATCH_SIZE), math.inf)
    return out[:, 0].copy()


def _walk(rng, lo, hi, n, step_rad):  # noqa: ANN001, ANN202
    """A random walk with jumps: small steps, now and then a leap anywhere in the range."""
    q = rng.uniform(lo, hi)
    rows = []
    for _ in range(n):
        if rng.random() < 0.1:
            q = rng.uniform(lo, hi)
        else:
            q = np.clip(q + rng.normal(scale=step_rad, size=q.size), lo, hi)
        rows.append(q.copy())
    return np.array(rows)


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), cutoff=st.sampled_from([-math.inf, 0.0, 0.3, 1.0]),
       step_rad=st.sampled_from([1e-4, 1e-2, 0.2]))
def test_carried_bounds_stay_bounds_and_the_answer_is_the_full_evaluation(packed, seed, cutoff,
                                                                          step_rad):
    a, lo, hi = packed
    rng = np.random.default_rng(seed)
    frames = np.zeros((a.joints.shape[0], FRAME_WIDTH))
    ends = np.zeros((a.geoms.shape[0], 10))
    out = np.zeros((a.pairs.shape[0], 11))
    scratch = np.zeros(SCRATCH_SIZE)
    for q in _walk(rng, lo, hi, 40, step_rad):
        best = cell_distances_into(a.joints, a.geoms, a.pairs, q, frames, ends, out, scratch,
                                   cutoff)
        truth = _fresh(a, q, cutoff)
        exact = out[:, 10] == 1.0
        np.testing.assert_allclose(out[exact, 0], truth[exact], rtol=0, atol=1e-12)
        assert np.all(out[~exact, 0] <= truth[~exact] + 1e-12)  # lower bounds
        assert out[best, 0] == pytest.approx(truth.min(), abs=1e-12)
        # every pair closer than the cutoff, and the closest, is exact
        assert exact[truth < cutoff].all() and exact[best]
        first = int(np.flatnonzero(truth <= truth.min() + 1e-12)[0])
        assert truth[best] <= truth[first] + 1e-12


def test_the_bounds_are_carried_most_cycles_on_a_slow_run(packed):
    """The point of the carried bounds: on small steps almost no pair is re-bounded."""
    a, lo, hi = packed
    rng = np.random.default_rng(3)
    frames = np.zeros((a.joints.shape[0], FRAME_WIDTH))
    ends = np.zeros((a.geoms.shape[0], 10))
    out = np.zeros((a.pairs.shape[0], 11))
    scratch = np.zeros(SCRATCH_SIZE)
    walk = _walk(rng, lo, hi, 200, 1e-4)
    walk[:] = walk[0] + np.cumsum(rng.normal(scale=1e-4, size=walk.shape), axis=0)
    exact = []
    for q in np.clip(walk, lo, hi):
        cell_distances_into(a.joints, a.geoms, a.pairs, q, frames, ends, out, scratch, -math.inf)
        exact.append(int((out[:, 10] == 1.0).sum()))
    assert np.mean(exact[1:]) <= 3  # of 146 pairs: the closest, and the few near it


def test_each_joint_lever_bounds_how_far_its_capsules_move(packed):
    """|x(q') - x(q)| <= sum over the capsule's chain of |q'_j - q_j| L_j, for random pairs."""
    a, lo, hi = packed
    rng = np.random.default_rng(5)
    f0 = np.zeros((a.joints.shape[0], FRAME_WIDTH))
    f1 = np.zeros_like(f0)
    worst = 0.0
    for _ in range(300):
        q0 = rng.uniform(lo, hi)
        q1 = np.clip(q0 + rng.normal(scale=rng.choice([1e-3, 0.1, 1.0]), size=q0.size), lo, hi)
        tree_frames_into(a.joints, q0, f0)
        tree_frames_into(a.joints, q1, f1)
        for g in a.geoms:
            if g[G_KIND] != CAPSULE or g[G_JOINT] < 0:
                continue
            j = int(g[G_JOINT])
            bound = 0.0
            k = j
            while k >= 0:
                bound += abs(q1[k] - q0[k]) * a.joints[k, 16]
                k = int(a.joints[k, 0])
            for end in (g[G_A:G_A + 3], g[G_B:G_B + 3]):
                x0 = f0[j, 9:12] + f0[j, :9].reshape(3, 3) @ end
                x1 = f1[j, 9:12] + f1[j, :9].reshape(3, 3) @ end
                moved = float(np.linalg.norm(x1 - x0))
                assert moved <= bound + 1e-12
                worst = max(worst, moved / bound if bound > 0 else 0.0)
    assert worst > 0.3  # the bound is not vacuous


def test_the_short_cut_forward_kinematics_is_the_general_one(packed):
    a, lo, hi = packed
    rng = np.random.default_rng(7)
    general = a.joints.copy()
    general[:, 17:19] = 0.0  # no axis code, no identity flag: Rodrigues and the full product
    f_fast = np.zeros((a.joints.shape[0], FRAME_WIDTH))
    f_gen = np.zeros_like(f_fast)
    assert (a.joints[:, 17] != 0).all() and (a.joints[:, 18] == 1).sum() >= 10
    for _ in range(50):
        q = rng.uniform(lo, hi)
        tree_frames_into(a.joints, q, f_fast)
        tree_frames_into(general, q, f_gen)
        np.testing.assert_allclose(f_fast[:, :15], f_gen[:, :15], rtol=0, atol=1e-14)
