"""Report section 8 (stereotrack against mink's LookAtTask), small size, with or without mink."""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack.report import mink_compare
from stereotrack.robot import load_robot

HAVE_MINK = not mink_compare.mink_missing()
needs_mink = pytest.mark.skipif(not HAVE_MINK, reason="mink, mujoco or daqp not installed")
EXAMPLE = mink_compare.MINK_LABELS[mink_compare.POSTURE_COST]
ALONE = mink_compare.MINK_LABELS[0.0]


@pytest.fixture(scope="module")
def section(tmp_path_factory):
    return mink_compare.run(tmp_path_factory.mktemp("mink"), "small")


@needs_mink
def test_section_runs_and_agrees(section) -> None:
    assert section.agrees, section.verdict
    assert section.claim and section.measured and section.verdict
    assert len(section.figures) == 2
    for fig in section.figures:
        assert fig.exists() and fig.stat().st_size > 1000
    st = section.numbers["monte_carlo"]["stereotrack"]
    assert st["converged"] == section.numbers["trials"]
    for final_deg, t1, t01 in section.numbers["approach"]["stereotrack"]:
        assert final_deg < 0.1 and t1 is not None and t01 is not None and t1 <= t01


def test_missing_mink_is_reported_as_skipped(tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(mink_compare, "mink_missing", lambda: ["mink"])
    s = mink_compare.run(tmp_path, "small")
    assert s.skipped and not s.agrees and s.mark == "skipped" and "not installed" in s.verdict
    assert s.numbers["mink_installed"] is False
    assert set(s.numbers["monte_carlo"]) == {"stereotrack"}
    assert EXAMPLE not in s.measured and ALONE not in s.measured


class _FailingFollower:
    """A stand-in for MinkFollower: a fixed speed, then a solver error, or a nan."""

    errors = (ArithmeticError,)
    period_s = mink_compare.PERIOD_S

    def __init__(self, fail_at: int, nan: bool) -> None:
        self.fail_at, self.nan, self.k = fail_at, nan, 0

    def reset(self, q0_rad: np.ndarray) -> None:
        self.k = 0

    def q_dot(self, q_rad: np.ndarray, p_world_m: np.ndarray) -> np.ndarray:
        self.k += 1
        if self.k > self.fail_at:
            if self.nan:
                return np.full(q_rad.size, np.nan)
            raise ZeroDivisionError("solver failed")
        return np.full(q_rad.size, 100.0)


@pytest.mark.parametrize("nan", [False, True])
def test_run_mink_holds_after_a_failure_and_keeps_limits(nan: bool) -> None:
    robot = load_robot("kr16_2")
    q0 = 0.5 * (robot.lower_rad + robot.upper_rad)
    run = mink_compare.run_mink(_FailingFollower(3, nan), robot, q0, np.zeros((10, 3)))
    assert run.failed_at == 3
    step = robot.speed_limit_rad_s * mink_compare.PERIOD_S
    assert np.allclose(run.q_rad[1], np.minimum(q0 + step, robot.upper_rad))
    assert np.all(run.q_rad[4:] == run.q_rad[3])
    assert np.all(run.q_rad <= robot.upper_rad) and np.all(run.q_rad >= robot.lower_rad)


def test_classify() -> None:
    c = mink_compare._classify
    assert c(0.05, 1.0, False) == ["converged"]
    assert c(0.2, 1.0, False) == ["converged", "steady 0.1-0.5"]
    assert c(3.0, 0.01, False) == ["onto target"]
    assert c(179.5, 1.0, False) == ["settled wrong"]
    assert c(20.0, 1.0, False) == ["stuck"]
    assert c(0.01, 1.0, True) == ["solver failure"]
    assert c(float("nan"), 1.0, False) == ["solver failure"]


@needs_mink
def test_mink_model_is_the_same_robot() -> None:
    robot = load_robot("kr16_2")
    m = mink_compare.MinkFollower()
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(robot.lower_rad, robot.upper_rad)
        m.configuration.update(q)
        T = m.configuration.get_transform_frame_to_world("tool0", "body")
        x, R = robot.camera_pose(q)
        assert np.allclose(T.translation(), x, atol=1e-12)
        assert np.allclose(T.rotation().as_matrix(), R, atol=1e-12)


@needs_mink
def test_mink_rows(section) -> None:
    n = section.numbers
    assert n["mink_installed"] is True
    T = mink_compare.PERIOD_S
    # LookAtTask alone: the same closed loop as the stereographic law (within two cycles).
    for s, a in zip(n["approach"]["stereotrack"], n["approach"][ALONE], strict=True):
        assert abs(s[1] - a[1]) <= 2 * T + 1e-9
        assert a[0] < 0.01
    # The posture task (mink's example) leaves a steady error the strict priority does not.
    for s, e in zip(n["approach"]["stereotrack"], n["approach"][EXAMPLE], strict=True):
        assert e[0] > 10 * s[0] and e[0] > 0.01
    assert n["monte_carlo"][ALONE]["converged"] == n["trials"]
    # No velocity input: mink tracks like the paper's P = 0 loop, the estimate beats both.
    tr = n["tracking"]
    assert abs(tr[ALONE][0] / tr["stereotrack P = 0, objectives off"][0] - 1.0) < 0.02
    assert tr["stereotrack Kalman"][0] * 10 < tr[EXAMPLE][0]
    assert EXAMPLE in n["cycle_us"] and all(v > 0 for v in n["cycle_us"].values())
