"""The collision-avoiding cycle's cost as ``stereotrack bench`` reports it, beside mink's.

:func:`safe_cycle_bench` replays the states of a crossing run with avoidance on (follower
joints, target, leader joints: pairs come in and out of the influence distance, the priority
switch engages) through

* the compiled :class:`~stereotrack.collision.SafePointingController` (``step_unchecked`` after
  ``observe_leader``, the latter not timed): every cycle (``safe``) and the priority-switched
  ones (``switched``);
* the reference path of the same controller (``compiled=False``), fewer calls;
* mink's collision-avoiding cycle on the same capsules (:mod:`stereotrack.collision.mink_peer`,
  its leader mocap placement included), None without the ``bench`` extra;

interleaved in rounds (a change in the machine's load affects all alike), each call timed on
its own with ``perf_counter_ns`` and the garbage collector off.
"""

from __future__ import annotations

import gc
import time
from typing import NamedTuple

import numpy as np

from stereotrack.collision.clearance import cell_collision_model
from stereotrack.collision.mink_peer import mink_safe_cycle
from stereotrack.collision.safe_controller import AvoidanceMode, SafePointingController

__all__ = ["SafeBench", "percentiles_us", "safe_cycle_bench"]


class SafeBench(NamedTuple):
    safe_ns: np.ndarray
    switched_ns: np.ndarray
    reference_ns: np.ndarray
    reference_switched_ns: np.ndarray
    mink_ns: np.ndarray | None
    n_pairs: int
    mink_pairs: int | None
    cycles_per_pass: int


def percentiles_us(ns: np.ndarray | None, p999: bool = True) -> dict[str, float] | None:
    """{median, p99[, p999]} in microseconds, None for no samples."""
    if ns is None or len(ns) == 0:
        return None
    us = np.asarray(ns, dtype=float) / 1e3
    out = {"median": float(np.median(us)), "p99": float(np.percentile(us, 99))}
    if p999:
        out["p999"] = float(np.percentile(us, 99.9))
    return out


def safe_cycle_bench(safe_calls: int = 20_000, reference_calls: int = 1_000,
                     mink_calls: int = 1_000, rounds: int = 10) -> SafeBench:
    """Time the cycles (module docstring); about safe_calls compiled cycles in all (at least
    the run's length)."""
    from stereotrack.sim import SimConfig, make_controller, paper_cell, simulate
    from stereotrack.sim.scenarios import CROSSING_LEADER_BASE_M

    config = SimConfig(scenario="crossing", avoid=True)
    run = simulate(config)
    cell = paper_cell(leader_base_m=CROSSING_LEADER_BASE_M)
    collision = cell_collision_model(cell.follower, cell.leader)
    pointing = make_controller(cell.follower, config)
    K = run.q_dot_rad_s.shape[0]
    safe_calls = max(safe_calls, K)  # at least one whole run: the switched cycles included
    states = [(np.ascontiguousarray(run.q_rad[k]), np.ascontiguousarray(run.p_world_m[k]),
               np.ascontiguousarray(run.q_leader_rad[k])) for k in range(K)]
    fast = SafePointingController(pointing, collision)
    ref = SafePointingController(pointing, collision, compiled=False)
    mink = mink_safe_cycle(collision, pointing, run.q_rad[0])
    samples: dict[str, list[int]] = {"safe": [], "switched": [], "reference": [],
                                     "reference_switched": [], "mink": []}
    clock = time.perf_counter_ns
    primary = AvoidanceMode.AVOIDANCE_PRIMARY

    def time_safe(ctrl: SafePointingController, start: int, count: int, all_key: str,
                  switched_key: str) -> None:
        for i in range(start, start + count):
            q, p, ql = states[i % K]
            ctrl.observe_leader(ql)
            t0 = clock()
            ctrl.step_unchecked(q, p, None)
            dt = clock() - t0
            samples[all_key].append(dt)
            if ctrl.last.mode is primary:
                samples[switched_key].append(dt)

    def time_mink(start: int, count: int) -> None:
        for i in range(start, start + count):
            q, p, ql = states[i % K]
            t0 = clock()
            mink.step(q, ql, p)
            samples["mink"].append(clock() - t0)

    time_safe(fast, 0, 50, "reference", "reference_switched")  # warm-up (dropped below)
    samples["reference"].clear()
    samples["reference_switched"].clear()
    gc.collect()
    gc.disable()
    try:
        for r in range(rounds):
            per = -(-safe_calls // rounds)
            time_safe(fast, r * per, per, "safe", "switched")
            per_ref = reference_calls // rounds
            time_safe(ref, r * per_ref * 7, per_ref, "reference", "reference_switched")
            if mink is not None:
                per_mink = mink_calls // rounds
                time_mink(r * per_mink * 7, per_mink)
    finally:
        gc.enable()
    arr = {k: np.asarray(v, dtype=np.int64) for k, v in samples.items()}
    return SafeBench(arr["safe"], arr["switched"], arr["reference"], arr["reference_switched"],
                     arr["mink"] if mink is not None else None, collision.n_pairs,
                     None if mink is None else mink.n_pairs, K)
