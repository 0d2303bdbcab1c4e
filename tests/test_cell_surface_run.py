"""``stereotrack surface run CELL --emulated``: the pipe elbow over RSI against the cell's
emulated KR C4, in one process and over loopback (short runs that end on the planner's cycles,
never on wall time): the figures of the simulated run, no command beyond a limit, no fault, the
mesh query against the RSI cycle; the enabling input released and lost; bad input refused
before any socket; a script on the real follower refused."""

from __future__ import annotations

import json

import numpy as np
import pytest
from surface_parts import Hand, elbow

import stereotrack as st
from stereotrack.cell import load_cell_file
from stereotrack.cell.surface_planner import SurfacePathPlanner
from stereotrack.cell.surface_run import check_reachable, run_surface_cell
from stereotrack.cli.main import main
from stereotrack.sim.surface_path_run import SurfacePathSettings

SMALL = ["surface", "run", "--sample", "elbow", "--patch-mm", "100", "60", "--spacing-mm",
         "50", "--json"]
SIM_KEYS = {"normal_error_deg", "standoff_error_mm", "speed_error_pct", "coverage", "cycle_us",
            "path_length_m", "duration_s", "commands_beyond_limits"}
RSI_KEYS = {"mesh_query_us", "pointing_cycle_us", "rsi_cycle_us", "cycle_share_of_rsi_cycle",
            "reply_latency_us", "safety_clamps", "robot", "approach_s", "dead_man_stops",
            "failure"}


def _check(out: dict, figures_within: float = 1.0) -> None:
    """The figures the run must show; ``figures_within``: the error bounds' multiple (a loaded
    machine's late answers and the emulator's own overruns, over loopback)."""
    assert SIM_KEYS | RSI_KEYS <= set(out)
    for key in ("normal_error_deg", "standoff_error_mm", "speed_error_pct"):
        assert set(out[key]) == {"max", "rms"}
    assert out["commands_beyond_limits"] == 0
    assert out["failure"] is None
    assert out["robot"]["fault"] is None and out["robot"]["stop"] == "stop_requested"
    assert out["robot"]["max_speed_ratio"] <= 0.5 * 1.05  # the cell's speed_fraction, rounding
    assert out["over_patch"]["normal_error_deg"]["max"] < 3.0 * figures_within
    assert out["over_patch"]["standoff_error_mm"]["max"] < 3.0 * figures_within
    assert 0.5 / figures_within < out["coverage"]["min"] <= 1.0
    assert 1.0 <= out["coverage"]["max"] < 1.5 * figures_within
    assert out["path_length_m"] == pytest.approx(0.64, abs=0.1)
    assert 0 < out["mesh_query_us"]["median"] < out["cycle_us"]["median"]
    assert out["rsi_cycle_us"] == 4000.0


def test_the_elbow_in_process_agrees_with_the_simulated_run(capsys) -> None:
    assert main([*SMALL, "--emulated", "--in-process"]) == 0
    rsi = json.loads(capsys.readouterr().out)
    _check(rsi)
    assert rsi["robot"]["late"] == 0 and rsi["over"] == "in-process"
    assert main([*SMALL, "--simulate"]) == 0
    sim = json.loads(capsys.readouterr().out)
    # the same controller, another start, a servo lag and 0.01 deg on the wire: close figures
    for key in ("normal_error_deg", "standoff_error_mm"):
        assert rsi["over_patch"][key]["rms"] == pytest.approx(sim["over_patch"][key]["rms"],
                                                              abs=0.5)
    assert rsi["coverage"]["std"] == pytest.approx(sim["coverage"]["std"], abs=0.05)


def test_the_elbow_over_loopback_ends_on_its_cycles() -> None:
    surface, path, patch = elbow()
    from stereotrack.rsi.timing.realtime import RealtimeSettings

    # at real-time priority, as a lab runs it: on a busy machine the emulated robot otherwise
    # stops at its RSI Timeout, its own cycles late
    run = run_surface_cell(load_cell_file(None), surface, path, patch, SurfacePathSettings(),
                           realtime=RealtimeSettings(rt_priority=50))
    out = run.summary()
    _check(out, figures_within=3.0)
    assert out["over"] == "loopback"
    assert out["robot"]["cycles"] > (out["approach_s"] + out["duration_s"]) / 0.004 - 50
    assert np.isfinite(out["reply_latency_us"]["p50"])


def test_the_planner_holds_after_the_path_and_on_an_approach_that_never_ends() -> None:
    cell = load_cell_file(None)
    surface, path, _ = elbow()
    s = SurfacePathSettings()
    q_start = check_reachable(cell, surface, path, s)
    planner = SurfacePathPlanner(cell.follower_robot(), surface, path, s, approach_limit_s=1.0)
    assert planner.plan(q_start, 0.0) is not None and planner.phase == "approach"
    planner.plan(q_start, 0.25)
    assert planner.phase == "path" and planner.t_release_s == 0.25
    assert planner.plan(q_start, 100.0) is None and planner.done and planner.failure is None
    far = np.radians(cell.follower.start_deg)
    stuck = SurfacePathPlanner(cell.follower_robot(), surface, path, s, approach_limit_s=1.0)
    assert stuck.plan(far, 0.0) is not None
    assert stuck.plan(far, 1.5) is None and stuck.done and "did not reach" in stuck.failure
    assert len(stuck.cycle_s) == len(stuck.query_s) == 2


@pytest.mark.parametrize(("extra", "message"), [
    (["--pose", "6", "0", "0.65", "0", "0", "0"], "reach"),
    (["--pose", "-0.6", "0.3", "0.5", "0", "0", "-45"], "correction window"),
    (["--standoff-mm", "120", "--tool-length-mm", "150"], "longer than the tool"),
    (["--q0-deg", "0", "-80", "100", "0", "70", "0"], "start_deg"),
])
def test_bad_input_over_rsi_says_one_line(capsys, extra: list[str], message: str) -> None:
    assert main([*SMALL, "--emulated", "--in-process", *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err and message in err[-1] and err[-1].startswith("stereotrack surface run: error")


def test_a_script_on_the_real_follower_and_mixed_modes_are_refused(tmp_path, capsys) -> None:
    from importlib import resources

    shipped = resources.files("stereotrack") / "cell" / "cells" / "paper_lab.toml"
    cell = tmp_path / "scripted.toml"
    cell.write_text(shipped.read_text().replace('input = "gamepad"', 'input = "scripted"'))
    assert main([*SMALL, str(cell)]) == 2  # the real follower, driven by a script: refused
    err = capsys.readouterr().err
    assert "human input" in err and "--emulated" in err
    assert main([*SMALL, str(cell), "--in-process"]) == 2
    assert "--in-process" in capsys.readouterr().err
    assert main([*SMALL, "--simulate", "--in-process"]) == 2
    assert "--simulate" in capsys.readouterr().err
    assert main([*SMALL, "--emulated", "--local"]) == 2
    assert "--local" in capsys.readouterr().err
    assert main([*SMALL, "--emulated", "--in-process", "--input", "keyboard"]) == 2
    assert "wall clock" in capsys.readouterr().err


def test_a_stand_off_under_the_tool_is_refused_by_the_settings() -> None:
    with pytest.raises(st.InvalidInputError, match="longer than the tool"):
        SurfacePathSettings(standoff_m=0.1, tool_length_m=0.15)



def test_the_robot_moves_only_while_the_enabling_input_is_held() -> None:
    surface, path, patch = elbow()
    cell = load_cell_file(None)
    run = run_surface_cell(cell, surface, path, patch, SurfacePathSettings(), in_process=True,
                           operator=Hand(released_s=(3.0, 3.8)))
    out = run.summary()
    assert [s["reason"] for s in out["dead_man_stops"]] == ["released"]
    assert out["failure"] is None and out["commands_beyond_limits"] == 0
    assert out["robot"]["fault"] is None
    # braked to rest within its acceleration bound, then on from where the reference stopped
    q = run.run.q_rad
    t = run.run.t_s
    still = (t > 3.5 - run.approach_s) & (t < 3.75 - run.approach_s)
    assert np.abs(np.diff(q[still], axis=0)).max() < 1e-6
    assert out["path_length_m"] == pytest.approx(0.64, abs=0.1)
    assert out["over_patch"]["normal_error_deg"]["max"] < 3.0


def test_a_lost_input_stops_the_robot_and_fails_the_run() -> None:
    surface, path, patch = elbow()
    run = run_surface_cell(load_cell_file(None), surface, path, patch, SurfacePathSettings(),
                           in_process=True, operator=Hand(lost_at_s=3.5))
    out = run.summary()
    assert "unplugged" in out["failure"]
    assert [s["reason"] for s in out["dead_man_stops"]] == ["input lost"]
    assert out["robot"]["stop"] == "stop_requested" and out["commands_beyond_limits"] == 0
