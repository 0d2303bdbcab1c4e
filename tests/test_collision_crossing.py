"""The crossing scenario: clearance kept with avoidance, a collision without it; the report
section, the simulate command's --avoid, the benchmark function."""

from __future__ import annotations

import json

import numpy as np
import pytest

from stereotrack.cli.main import main
from stereotrack.collision import cell_collision_model, min_clearance
from stereotrack.collision.bench import bench_rows, collision_bench, format_bench
from stereotrack.collision.report import TARGETS, crossing_comparison
from stereotrack.sim import SimConfig, paper_cell, simulate, summarize
from stereotrack.sim.scenarios import CROSSING_LEADER_BASE_M, SweepMotion


@pytest.fixture(scope="module")
def comparison(tmp_path_factory):  # noqa: ANN001, ANN201
    return crossing_comparison(tmp_path_factory.mktemp("crossing"))


def test_avoidance_keeps_the_clearance_and_the_pointing(comparison):
    on = comparison.on
    assert on.min_clearance_m >= TARGETS.min_clearance_on_m
    assert on.max_error_deg_after_settle is not None
    assert on.max_error_deg_after_settle <= TARGETS.max_error_on_deg
    # the priority switched during the sweep, and the pointing recovered afterwards
    assert on.switched.any()
    assert on.final_error_deg < 1e-3
    assert comparison.meets_targets


def test_without_avoidance_the_leader_hits_the_follower(comparison):
    off = comparison.off
    assert off.min_clearance_m < TARGETS.max_clearance_off_m
    assert off.min_clearance_m < 0.0  # the capsules interpenetrate: a real collision
    assert not off.switched.any()
    assert comparison.figure is not None and comparison.figure.stat().st_size > 10_000


def test_the_recorded_clearance_is_the_collision_models():
    run = simulate(SimConfig(scenario="crossing", avoid=False, duration_s=9.0))
    cell = paper_cell(leader_base_m=CROSSING_LEADER_BASE_M)
    c = min_clearance(cell_collision_model(cell.follower, cell.leader), run.q_rad,
                      run.q_leader_rad)
    assert c.min_m == pytest.approx(float(run.clearance_m.min()))
    assert c.pair[0].startswith("follower/") and c.pair[1].startswith("leader/")
    assert summarize(run).min_clearance_m == pytest.approx(c.min_m)


def test_the_report_replay_reproduces_the_commands():
    """The switched-cycle replay is the simulated controller, input for input."""
    from stereotrack.collision import AvoidanceMode, SafePointingController
    from stereotrack.sim import make_controller

    run = simulate(SimConfig(scenario="crossing", avoid=True, duration_s=8.0))
    cell = paper_cell(leader_base_m=CROSSING_LEADER_BASE_M)
    safe = SafePointingController(make_controller(cell.follower, run.config),
                                  cell_collision_model(cell.follower, cell.leader))
    modes = set()
    for k in range(run.q_dot_rad_s.shape[0]):
        safe.observe_leader(run.q_leader_rad[k])
        step = safe.step_unchecked(run.q_rad[k], run.p_world_m[k], None)
        modes.add(safe.last.mode)
        np.testing.assert_allclose(step.q_dot_rad_s, run.q_dot_rad_s[k], rtol=0, atol=1e-12)
    assert AvoidanceMode.AVOIDANCE_PRIMARY in modes


def test_sweep_motion_velocity_is_the_derivative_and_peaks_at_the_speed():
    legs = (np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]),
            np.array([[1.0, 0.0, 0.0], [1.0, 0.4, 0.0], [1.0, 2.0, 0.0]]))
    t = np.arange(0.0, 14.0, 1e-3)
    r, v = SweepMotion(legs, peak_speed_m_s=0.5).sample(t)
    np.testing.assert_allclose(np.gradient(r, t, axis=0)[1:-1], v[1:-1], atol=2e-3)
    assert np.linalg.norm(v, axis=1).max() == pytest.approx(0.5, rel=1e-3)
    np.testing.assert_allclose(r[-1], [1.0, 2.0, 0.0], atol=1e-12)


def test_simulate_command_avoid_on_and_off(capsys):
    out = {}
    for flag in ("on", "off"):
        assert main(["simulate", "--scenario", "crossing", "--avoid", flag,
                     "--duration-s", "9", "--json"]) == 0
        out[flag] = json.loads(capsys.readouterr().out)
    assert out["on"]["min_clearance_m"] >= 0.10
    assert out["off"]["min_clearance_m"] < 0.02
    assert main(["simulate", "--scenario", "static", "--duration-s", "1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["min_clearance_m"] > 0.1


def test_benchmark_function_reports_both_cycles():
    result = collision_bench(repeats=1, duration_s=2.0)
    names = [r[0] for r in bench_rows(result)]
    assert names[:3] == ["pointing", "distances", "safe"]
    assert all(r.cycles > 0 for r in result.rows[:3])
    assert result.n_pairs > 100
    assert "median us" in format_bench(result)


def test_report_section_agrees_and_names_the_figure(tmp_path):
    from stereotrack.collision.report import section

    s = section(tmp_path, "small")
    assert s.agrees
    assert s.figures and s.figures[0].exists()
    assert s.numbers["min_clearance_on_m"] >= 0.10 > 0.02 > s.numbers["min_clearance_off_m"]
    assert "priority-switched cycles" in s.to_markdown(tmp_path)
