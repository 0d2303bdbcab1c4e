"""The Monte Carlo of the parametrizations (report section 3) and ``stereotrack compare``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from stereotrack.cli.main import main
from stereotrack.report.monte_carlo import OUTCOMES, _classify, compare
from stereotrack.robot import load_robot
from stereotrack.sim.trials import random_trials


def test_trials_have_the_initial_errors_they_claim() -> None:
    robot = load_robot("kr16_2")
    t = random_trials(robot, 50, seed=3)
    span = robot.upper_rad - robot.lower_rad
    assert np.all(t.q0_rad >= robot.lower_rad + 0.1 * span - 1e-12)
    assert np.all(t.q0_rad <= robot.upper_rad - 0.1 * span + 1e-12)
    for i in range(50):
        x, R = robot.camera_pose(t.q0_rad[i])
        z = t.p_world_m[i] - x
        angle = np.degrees(np.arccos(np.clip(R[:, 2] @ z / np.linalg.norm(z), -1, 1)))
        assert angle == pytest.approx(t.initial_error_deg[i], abs=1e-6)
        assert 1.0 <= np.linalg.norm(z) <= 2.5
    again = random_trials(robot, 50, seed=3)
    assert np.array_equal(again.p_world_m, t.p_world_m)


def test_outcome_classes() -> None:
    angles = np.radians([0.1, 179.5, 30.0, np.nan, 10.0])
    status = np.array([0, 0, 0, 0, 3], dtype=np.int8)  # 3: task_undefined
    names = [OUTCOMES[i] for i in _classify(angles, status)]
    assert names == ["converged", "settled_wrong", "stuck", "undefined", "undefined"]


def test_compare_reproduces_section_iii_on_a_small_batch() -> None:
    result = compare(120, seed=11, tasks=["stereographic", "orthographic", "pan_tilt"])
    f = result.fractions
    assert f["stereographic"]["converged"] == 1.0
    behind = result.trials.initial_error_deg > 95.0
    assert np.all(result.outcome["orthographic"][behind] == OUTCOMES.index("settled_wrong"))
    assert f["pan_tilt"]["settled_wrong"] == 0.0
    for name in f:
        assert sum(f[name].values()) == pytest.approx(1.0)
    assert result.joint_range_violation_rad <= 1e-9


def test_compare_cli_json(capsys) -> None:
    args = ["compare", "--trials", "20", "--seed", "1", "--tasks", "stereographic", "--json"]
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["trials"] == 20
    assert set(data["tasks"]["stereographic"]) == set(OUTCOMES)
    assert main(["compare", "--tasks", "nope"]) == 2
