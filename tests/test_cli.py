"""The command-line tool: help of every command, JSON outputs, exit status on bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from stereotrack.cli.main import COMMANDS, main


def test_top_level_help_runs_as_a_program() -> None:
    out = subprocess.run([sys.executable, "-m", "stereotrack.cli.main", "--help"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0
    for name in COMMANDS:
        assert name in out.stdout


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_has_help(command: str, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main([command, "--help"])
    assert exc.value.code == 0
    assert "usage" in capsys.readouterr().out


def test_fk_json_matches_the_test_vector(capsys) -> None:
    assert main(["fk", "--q-deg", "0", "-90", "90", "0", "90", "0", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["position_m"] == pytest.approx([0.930, 0.0, 1.162], abs=1e-9)
    rotation = data["rotation"]
    e3 = [row[2] for row in rotation]  # columns are e1 e2 e3
    assert e3 == pytest.approx([0.0, 0.0, -1.0], abs=1e-12)


def test_tasks_lists_every_parametrization(capsys) -> None:
    assert main(["tasks", "--json"]) == 0
    names = {row["name"] for row in json.loads(capsys.readouterr().out)}
    assert {"stereographic", "stereographic_factored", "stereographic_world", "perspective",
            "pan_tilt", "orthographic", "direction"} <= names


SIM_FIELDS = {
    "task", "period_s", "duration_s", "initial_error_deg", "final_error_deg", "time_to_1deg_s",
    "time_to_0_1deg_s", "max_error_deg_after_settle", "rms_error_deg_after_settle",
    "max_joint_speed_ratio",
}


def test_simulate_approach_json_ends_below_a_tenth_of_a_degree(capsys) -> None:
    assert main(["simulate", "--scenario", "approach", "--task", "stereographic", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) >= SIM_FIELDS
    assert data["task"] == "stereographic" and data["period_s"] == 0.012
    assert data["initial_error_deg"] > 140.0
    assert data["final_error_deg"] < 0.1
    assert data["time_to_0_1deg_s"] is not None


def test_simulate_never_reached_gives_null(capsys) -> None:
    args = ["simulate", "--scenario", "approach", "--task", "orthographic", "--duration-s", "3",
            "--json"]
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["time_to_1deg_s"] is None and data["max_error_deg_after_settle"] is None
    assert data["final_error_deg"] > 179.0


def test_simulate_writes_csv_and_plots(tmp_path, capsys) -> None:
    args = ["simulate", "--scenario", "tracking", "--duration-s", "1", "--out", str(tmp_path)]
    assert main(args) == 0
    for name in ("run.csv", "summary.json", "angle_error.png", "tracking.png"):
        assert (tmp_path / name).stat().st_size > 0


@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "--task", "nope"],
        ["simulate", "--q0-deg", "1", "2", "3"],
        ["simulate", "--q0-deg", "0", "-90", "90", "0", "0", "nan"],
        ["simulate", "--q0-deg", "0", "-90", "90", "0", "0", "400"],
        ["simulate", "--gain", "nan"],
        ["simulate", "--scenario", "static", "--q0-deg", "0", "-90", "90", "0", "0", "0",
         "--target-m", "1.088", "0", "1.32"],
        ["fk", "--q-deg", "0", "0", "0"],
        ["fk", "--q-deg", "0", "0", "0", "0", "0", "0", "--robot", "nope"],
        ["simulate", "--scenario", "nope"],
    ],
)
def test_bad_input_exits_with_status_2_and_one_line(argv, capsys) -> None:
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err and "Traceback" not in "\n".join(err)
    assert "error:" in err[-1]  # one error line, last (argparse prints its usage above it)
    assert sum("error:" in line for line in err) == 1


def test_demo_runs_and_writes_outputs(tmp_path, capsys) -> None:
    assert main(["demo", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "approach" in out and "tracking" in out
    assert (tmp_path / "approach.png").exists() and (tmp_path / "tracking.png").exists()
    summary = json.loads((tmp_path / "summary.json").read_text())
    stereo = [s for s in summary if s["task"] == "stereographic" and s["scenario"] == "approach"]
    assert all(s["final_error_deg"] < 0.1 for s in stereo)


def test_help_does_not_import_the_numeric_stack() -> None:
    """`stereotrack --help` stays fast: the CLI imports no numpy/pinocchio/numba up front."""
    code = ("import sys; from stereotrack.cli.main import build_parser; build_parser(); "
            "print(sorted(k for k in ('numpy', 'pinocchio', 'numba') if k in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_simulate_view_serves_the_run(capsys) -> None:
    pytest.importorskip("viser", reason="the 'view' extra is not installed")
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    args = ["simulate", "--scenario", "tracking", "--duration-s", "1", "--view", "--no-browser",
            "--port", str(port), "--view-seconds", "2", "--json"]
    assert main(args) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["scenario"] == "tracking"  # stdout stays clean JSON
    assert f"http://127.0.0.1:{port}/" in captured.err
