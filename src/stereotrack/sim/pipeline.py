"""The simulator on two threads: the leader ahead of the follower, the clearance behind it.

A run's stages depend on each other row by row only forwards in time: the leader arm's
tracking loop gives the true target p_k, the measurement of p at t_k - delay (causal) and the
estimate give the follower's input at k, the follower loop gives its joints q_k, and the
clearance at k needs q_k and the leader's joints at k. So, a block of ``BLOCK_ROWS`` samples at
a time, one worker thread runs the compiled leader loop and the measurement ahead of the
follower loop, and the clearance behind it, while the calling thread runs the follower loop
(numba's kernels release the GIL, so the two run on two cores at once).

Each block computes exactly what the whole-run call computes for its rows: the leader's joints
are carried from block to block (:class:`~stereotrack.fast.leader_arm.LeaderArmLoop`), the
measurement's noise is drawn for the whole run first and each row is interpolated from the
rows before it (:meth:`~stereotrack.sim.measurement.MeasurementModel.measure_rows`), and the
clearance is exact at every sample. The results are bit for bit those of the sequential
stages (tested); only the wall time differs.

Estimators that pass arrays through (``none``, ``exact``) stream; the Kalman estimate reads
every row, so the caller waits for the whole leader first (:meth:`LeaderAhead.ready`).
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np

from stereotrack.fast.leader_arm import LeaderArmLoop
from stereotrack.sim.measurement import MeasurementModel, Measurements

__all__ = ["BLOCK_ROWS", "ClearanceBehind", "LeaderAhead", "Streams"]

BLOCK_ROWS = 16384
"""Samples per block: ~65 s of a 4 ms run, a few ms of compiled work per stage, so the first
block's wait (the leader's, before the follower can start) is a small share of a long run."""


class LeaderAhead:
    """The leader loop and the follower's measurement of it, block by block on ``worker``.

    ``q_rad``, ``p_world_m``, ``v_world_m_s`` (the leader run's arrays, K+1 rows) and
    ``measurements`` fill in as the blocks finish; :meth:`ready` waits for rows.
    """

    def __init__(self, worker: ThreadPoolExecutor, loop: LeaderArmLoop, t_s: np.ndarray,
                 measurement: MeasurementModel | None, block_rows: int | None = None) -> None:
        """``loop`` over the samples t_s; ``measurement`` None: the target is not the leader's
        point (``measurements`` is None); ``block_rows`` None: ``BLOCK_ROWS``."""
        block_rows = block_rows or BLOCK_ROWS
        self.block_rows = block_rows
        self._loop = loop
        self.q_rad = loop.q_rad
        self.p_world_m = loop.p_world_m
        self.v_world_m_s = loop.v_world_m_s
        self.measurements = (None if measurement is None else
                             Measurements(np.empty((t_s.size, 3)), t_s - measurement.delay_s))
        noise = None if measurement is None else measurement.noise(t_s.size)
        self._blocks: list[tuple[int, Future]] = []
        for k0 in range(0, t_s.size, block_rows):
            k1 = min(k0 + block_rows, t_s.size)
            self._blocks.append((k1, worker.submit(self._block, t_s, measurement, noise, k0,
                                                   k1)))

    def _block(self, t_s: np.ndarray, measurement: MeasurementModel | None,
               noise: np.ndarray | None, k0: int, k1: int) -> None:
        self._loop.run(k0, k1)
        if measurement is not None and self.measurements is not None:
            measurement.measure_rows(t_s, self.p_world_m, noise, self.measurements, k0, k1)

    def ready(self, k: int | None = None) -> None:
        """Return once the rows before k (None: all) are filled in; a block's error is raised
        here."""
        for k1, future in self._blocks:
            future.result()
            if k is not None and k1 >= k:
                return


class ClearanceBehind:
    """The clearance at the chosen samples (``rows``, ascending) of the follower's joints,
    computed on ``worker`` as the follower loop finishes them (``compute(q_rad, rows)``: the
    clearance at those rows of the follower's joints q_rad)."""

    def __init__(self, worker: ThreadPoolExecutor, rows: np.ndarray,
                 compute: Callable[[np.ndarray, np.ndarray], np.ndarray],
                 n_samples: int) -> None:
        self.clearance_m = np.full(n_samples, np.nan)
        self._worker = worker
        self._rows = rows
        self._compute = compute
        self._next = 0
        self._futures: list[Future] = []

    def done(self, k: int, q_rad: np.ndarray) -> None:
        """The follower's joints q_rad[0 .. k] are final: queue the samples among them."""
        end = int(np.searchsorted(self._rows, k, side="right"))
        if end > self._next:
            rows = self._rows[self._next:end]
            self._futures.append(self._worker.submit(self._block, q_rad, rows))
            self._next = end

    def _block(self, q_rad: np.ndarray, rows: np.ndarray) -> None:
        self.clearance_m[rows] = self._compute(q_rad, rows)

    def result(self) -> np.ndarray:
        for future in self._futures:
            future.result()
        return self.clearance_m


class Streams:
    """What the follower loop waits for and hands on (:class:`stereotrack.fast.sim_loop.
    RowStreams`): the leader's rows before k; the clearance of its joints up to k."""

    def __init__(self, leader: LeaderAhead, clearance: ClearanceBehind | None) -> None:
        self.block_rows = leader.block_rows
        self._leader = leader
        self._clearance = clearance

    def ready(self, k: int) -> None:
        self._leader.ready(k)

    def done(self, k: int, q_rad: np.ndarray) -> None:
        if self._clearance is not None:
            self._clearance.done(k, q_rad)
