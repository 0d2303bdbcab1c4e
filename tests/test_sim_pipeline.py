"""The simulator's second thread (the leader ahead, the clearance behind): the same numbers as
one block, whatever the block size; errors in the worker reach the caller."""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack.sim import SimConfig, pipeline, simulate
from stereotrack.sim.measurement import MeasurementModel

FIELDS = ("q_rad", "q_dot_rad_s", "error", "status", "p_world_m", "p_measured_world_m",
          "angle_error_rad", "q_leader_rad", "clearance_m")


def _arrays(config: SimConfig, block_rows: int, monkeypatch) -> dict[str, np.ndarray]:  # noqa: ANN001
    monkeypatch.setattr(pipeline, "BLOCK_ROWS", block_rows)
    result = simulate(config)
    return {f: np.asarray(getattr(result, f)) for f in FIELDS if getattr(result, f) is not None}


@pytest.mark.parametrize("config", [
    SimConfig(scenario="tracking", period_s=0.004, duration_s=12.0, delay_s=0.036,
              noise_m=5e-4),
    SimConfig(scenario="tracking", period_s=0.012, duration_s=12.0, estimator="exact"),
    SimConfig(scenario="crossing", period_s=0.012, duration_s=12.0, avoid=True),
    SimConfig(scenario="tracking", period_s=0.012, duration_s=3.0, estimator="kalman"),
], ids=["tracking-delay-noise", "exact", "crossing-avoid", "kalman"])
def test_blocks_give_the_numbers_of_one_block(config, monkeypatch):
    one = _arrays(config, 10**9, monkeypatch)
    many = _arrays(config, 97, monkeypatch)  # not a divisor of the sample count
    assert one.keys() == many.keys() and "q_leader_rad" in one
    for name in one:
        np.testing.assert_array_equal(many[name], one[name], err_msg=name)
    assert np.isfinite(one["clearance_m"]).sum() > 10


def test_measurement_rows_are_the_whole_measurement():
    t = np.arange(0.0, 5.0, 0.004)
    p = np.column_stack([np.sin(t), np.cos(2 * t), 0.1 * t])
    model = MeasurementModel(delay_s=0.021, noise_m=1e-3, seed=4)
    whole = model.measure(t, p)
    part = model.measure(t, p)
    part.p_world_m[:] = np.nan
    noise = model.noise(t.size)
    for k0 in range(0, t.size, 113):  # each block from the rows before its end alone
        k1 = min(k0 + 113, t.size)
        p_seen = p.copy()
        p_seen[k1:] = np.nan
        model.measure_rows(t, p_seen, noise, part, k0, k1)
    np.testing.assert_array_equal(part.p_world_m, whole.p_world_m)


def test_an_error_in_the_worker_reaches_the_caller(monkeypatch):
    def broken(self, k0, k1):  # noqa: ANN001, ANN202
        raise FloatingPointError("leader block failed")

    monkeypatch.setattr("stereotrack.fast.leader_arm.LeaderArmLoop.run", broken)
    with pytest.raises(FloatingPointError, match="leader block failed"):
        simulate(SimConfig(scenario="tracking", period_s=0.012, duration_s=3.0))
