"""The parallel batch (run_batch) against single runs of the compiled follower loop.

Every trial of the batch is an independent closed loop with a static target: its final
configuration, final angle error, last status and angle history must be those of
run_follower_fast on the same start and target (and therefore of the reference, see
test_fast_follower), whatever the thread that ran it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from stereotrack import (
    InvalidInputError,
    JointLimitError,
    PointingController,
    load_robot,
    make_task,
)
from stereotrack.fast import FastPointingController
from stereotrack.fast.batch import run_batch
from stereotrack.fast.follower import run_follower_fast
from stereotrack.objectives import JointCentring, UserGradient

ROBOT = load_robot("kr16_2")
MID = 0.5 * (ROBOT.lower_rad + ROBOT.upper_rad)
HALF = 0.5 * (ROBOT.upper_rad - ROBOT.lower_rad)


def _trials(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    q0 = MID + rng.uniform(-0.8, 0.8, size=(n, ROBOT.n_joints)) * HALF
    p = np.array([1.5, 0.0, 1.0]) + rng.normal(scale=0.8, size=(n, 3))
    return q0, p


@pytest.mark.parametrize("name", ["stereographic", "perspective"])
def test_each_trial_is_a_single_run(name):
    fast = FastPointingController(ROBOT, make_task(name), gain_per_s=4.0,
                                  objectives=(JointCentring(ROBOT.lower_rad, ROBOT.upper_rad),))
    q0, p = _trials(24, seed=1)
    x, _ = ROBOT.camera_pose(q0[3])
    p[3] = x  # a target at the camera: held from the start
    steps = 150
    batch = run_batch(fast, q0, p, steps, history=True)
    assert batch.angle_error_history_rad.shape == (24, steps)
    for t in range(24):
        run = run_follower_fast(fast, q0[t], np.tile(p[t], (steps, 1)))
        np.testing.assert_array_equal(batch.q_final_rad[t], run.q_rad[-1])
        assert batch.status[t] == run.status[-1]
        np.testing.assert_array_equal(batch.angle_error_history_rad[t], run.angle_error_rad)
        final = fast.step_unchecked(run.q_rad[-1], p[t], None).angle_error_rad
        if math.isnan(final):
            assert math.isnan(batch.angle_error_rad[t])
        else:
            assert batch.angle_error_rad[t] == pytest.approx(final, abs=1e-12)
    assert batch.status[3] == 2 and math.isnan(batch.angle_error_rad[3])
    final = batch.angle_error_rad[np.isfinite(batch.angle_error_rad)]
    if name == "stereographic":  # most converge within 1.8 s
        assert np.sum(final < 0.02) > 16
    else:  # the perspective task settles at 0 or, from far off, 180 degrees wrong
        assert np.sum(np.minimum(final, math.pi - final) < 0.02) > 16
    without = run_batch(fast, q0, p, steps)
    assert without.angle_error_history_rad is None
    np.testing.assert_array_equal(without.q_final_rad, batch.q_final_rad)


def test_uncompiled_settings_run_trial_by_trial():
    ref = PointingController(ROBOT, make_task("stereographic"),
                             objectives=(UserGradient(lambda q, los: 0.1 * q),))
    q0, p = _trials(3, seed=2)
    batch = run_batch(ref, q0, p, 20, history=True)
    for t in range(3):
        run = run_follower_fast(ref, q0[t], np.tile(p[t], (20, 1)))
        np.testing.assert_array_equal(batch.q_final_rad[t], run.q_rad[-1])
        np.testing.assert_array_equal(batch.angle_error_history_rad[t], run.angle_error_rad)


def test_bad_batches_are_refused():
    fast = FastPointingController(ROBOT, make_task("stereographic"))
    q0, p = _trials(4, seed=3)
    with pytest.raises(InvalidInputError, match="q0_rad"):
        run_batch(fast, q0[:, :5], p, 10)
    with pytest.raises(InvalidInputError, match="p_world_m"):
        run_batch(fast, q0, p[:3], 10)
    with pytest.raises(InvalidInputError, match="steps"):
        run_batch(fast, q0, p, 0)
    bad = q0.copy()
    bad[2, 1] = 3.0
    with pytest.raises(JointLimitError) as err:
        run_batch(fast, bad, p, 10)
    assert err.value.index == 1
    bad[2, 1] = np.nan
    with pytest.raises(InvalidInputError, match="finite"):
        run_batch(fast, bad, p, 10)
