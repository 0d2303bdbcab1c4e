"""mink's collision-avoiding cycle on the same capsules (the bench extra; skipped without it)."""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack.collision import cell_collision_model
from stereotrack.collision.mink_peer import MINK_MODULES, mink_safe_cycle, run_mink_safe
from stereotrack.fast.peers import missing
from stereotrack.sim import SimConfig, make_controller, paper_cell
from stereotrack.sim.scenarios import CROSSING_LEADER_BASE_M

pytestmark = pytest.mark.skipif(bool(missing(*MINK_MODULES)),
                                reason=f"the bench extra is not installed "
                                       f"(missing {', '.join(missing(*MINK_MODULES))}); CI "
                                       "does not install it")


def test_mink_geoms_are_the_capsules_and_the_cycle_keeps_its_distance():
    import mujoco

    cell = paper_cell(leader_base_m=CROSSING_LEADER_BASE_M)
    collision = cell_collision_model(cell.follower, cell.leader)
    pointing = make_controller(cell.follower, SimConfig(scenario="crossing", period_s=0.012))
    q0 = np.radians([0.0, -90.0, 90.0, 0.0, 0.0, 0.0])
    cycle = mink_safe_cycle(collision, pointing, q0)
    assert cycle is not None and 100 <= cycle.n_pairs <= collision.n_pairs
    from stereotrack.collision import CellDistances

    ref = CellDistances(collision)
    rng = np.random.default_rng(0)
    fromto = np.zeros(6)
    for _ in range(3):  # MuJoCo's geoms give coal's distances: the same capsules, placed alike
        q = q0 + rng.normal(scale=0.3, size=6)
        ql = np.radians([0.0, -90.0, 90.0, 0.0, 90.0, 0.0]) + rng.normal(scale=0.3, size=6)
        ref.update(collision.joint_vector(q, ql))
        cycle.step(q, ql, np.array([2.2, 0.0, 0.75]))
        d_ref = ref.distances_m()
        for i, (a, b) in enumerate(collision.pair_names):
            ga = mujoco.mj_name2id(cycle.model, mujoco.mjtObj.mjOBJ_GEOM, a)
            gb = mujoco.mj_name2id(cycle.model, mujoco.mjtObj.mjOBJ_GEOM, b)
            d = mujoco.mj_geomDistance(cycle.model, cycle.data, ga, gb, 50.0, fromto)
            assert d == pytest.approx(d_ref[i], abs=1e-6), (a, b)
    ql = np.radians([0.0, -90.0, 90.0, 0.0, 90.0, 0.0])
    v = cycle.step(q0, ql, np.array([2.2, 0.0, 0.75]))
    assert v.shape == (6,) and np.all(np.isfinite(v))
    assert np.all(np.abs(v) <= pointing.speed_limit_rad_s + 1e-9)
    # a short closed loop toward a static target: runs, stays in range
    K = 20
    run = run_mink_safe(cycle, cell.follower, q0, np.tile([2.2, 0.0, 0.75], (K, 1)),
                        np.tile(ql, (K, 1)), 0.012)
    assert run.q_rad.shape == (K + 1, 6) and run.step_ns.min() > 0
