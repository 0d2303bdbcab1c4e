"""What a new user meets first: input that cannot be meant refused in one line, warnings on a
collision or a joint held at its limit, one-line usage errors, a quiet closed pipe, and output
files that say how the run was made."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from stereotrack.analysis.singularity_search import find_singular_configurations
from stereotrack.cli.main import main
from stereotrack.robot import load_robot
from stereotrack.sim.summary import limit_warnings


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


@pytest.mark.parametrize(("args", "words"), [
    (["--period-ms", "0.004"], "period (--period-ms): expected 0.5 to 100 ms, got 0.004 ms"),
    (["--period-ms", "150"], "expected 0.5 to 100 ms, got 150 ms"),
    (["--target-m", "2000", "500", "1000"], "of its base, got 2291.3 m away"),
])
def test_input_that_cannot_be_meant_is_refused_in_one_line(args, words, capsys) -> None:
    assert main(["simulate", "--scenario", "static", *args]) == 2
    assert words in _one_line(capsys.readouterr().err)


def test_a_target_within_ten_reaches_is_taken(capsys) -> None:
    assert main(["simulate", "--scenario", "static", "--target-m", "20", "5", "10",
                 "--duration-s", "1", "--json"]) == 0
    capsys.readouterr()


def test_a_collision_is_warned_about_in_the_output_and_the_json(capsys) -> None:
    assert main(["simulate", "--scenario", "crossing", "--avoid", "off", "--json"]) == 0
    captured = capsys.readouterr()
    s = json.loads(captured.out)
    assert s["min_clearance_m"] < -0.1
    assert len(s["warnings"]) == 1 and s["warnings"][0].startswith("collision: the follower "
                                                                   "overlaps")
    assert "stereotrack simulate: warning: collision" in captured.err


def test_a_clean_run_has_no_warning(capsys) -> None:
    assert main(["simulate", "--scenario", "static"]) == 0
    out = capsys.readouterr().out
    assert "warnings                     none" in out
    assert "None" not in out


def test_a_joint_held_at_its_limit_is_warned_about() -> None:
    robot = load_robot("kr16_2")
    t = np.arange(101) * 0.01
    q = np.tile(0.5 * (robot.lower_rad + robot.upper_rad), (101, 1))
    q[40:, 2] = robot.upper_rad[2]  # joint 3 at its upper limit for 61 samples
    (line,) = limit_warnings(t, q, robot.lower_rad, robot.upper_rad)
    assert line.startswith("joint 3 held at its upper limit") and "0.61 s of 1.00 s" in line
    q[95:, 2] = robot.upper_rad[2] - 1e-3  # now only 55 samples: still warned
    assert len(limit_warnings(t, q, robot.lower_rad, robot.upper_rad)) == 1
    q[:, 2] = robot.upper_rad[2] - 1e-3  # never at the limit
    assert limit_warnings(t, q, robot.lower_rad, robot.upper_rad) == []


def test_a_simulated_joint_limit_is_warned_about(capsys) -> None:
    """A1 starts at 180 deg and the target is to its positive side, past +185 deg: A1 runs into
    its limit and stays there while the other joints turn the camera (the paper's free roll: the
    level-camera goal would keep A1 there longer)."""
    code = main(["simulate", "--scenario", "static", "--q0-deg", "180", "-90", "90", "0", "30",
                 "0", "--target-m", "-2", "0.5", "1", "--duration-s", "4", "--level-camera", "off",
                 "--json"])
    captured = capsys.readouterr()
    s = json.loads(captured.out)
    assert code == 0 and s["final_error_deg"] < 0.01
    assert s["warnings"] == ["joint 1 held at its upper limit (185.0 deg) for 1.44 s of 4.00 s"]
    assert "warning: joint 1 held at its upper limit" in captured.err


def test_usage_errors_are_one_line_and_point_to_help(capsys) -> None:
    with pytest.raises(SystemExit) as info:
        main(["rsi", "serve", "--target-m", "1", "2", "3", "--bogus"])
    assert info.value.code == 2
    line = _one_line(capsys.readouterr().err)
    assert line == ("stereotrack rsi serve: error: unrecognized arguments: --bogus "
                    "(see stereotrack rsi serve --help)")
    with pytest.raises(SystemExit):
        main(["simulate", "--gain"])
    assert "(see stereotrack simulate --help)" in _one_line(capsys.readouterr().err)


def test_a_closed_pipe_ends_quietly() -> None:
    """`stereotrack singularity --search 10 | head -0`: no traceback, status 141.

    The reader is gone before the command writes its first line (closed at once, while the
    command still imports): whatever the machine's load, every write meets a closed pipe (a
    reader that took a line first raced the command, which could write all of its short output
    into the pipe's buffer and exit 0 before the reader closed)."""
    proc = subprocess.Popen([sys.executable, "-m", "stereotrack.cli.main", "singularity",
                             "--search", "10"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(60) == 141
    assert "Traceback" not in err and "BrokenPipe" not in err


def test_the_search_summary_comes_first(capsys) -> None:
    assert main(["singularity", "--search", "3"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "singular configurations with a view point p_s from 3 seeded samples" in lines[0]
    assert lines[1].split()[:2] == ["kind", "count"]
    table = lines[2:lines.index("")]
    assert sum(int(line.split()[1]) for line in table) == int(lines[0].split()[0])
    assert all(" q [deg] " in line for line in lines[lines.index("") + 1:])


def test_the_search_has_no_duplicates_and_more_samples_extend_it() -> None:
    robot = load_robot("kr16_2")
    few = find_singular_configurations(robot, n_samples=2, seed=5)
    more = find_singular_configurations(robot, n_samples=4, seed=5)
    q_few = np.array([c.q_rad for c in few])
    q_more = np.array([c.q_rad for c in more])
    assert np.array_equal(q_more[:len(few)], q_few)  # the same seed: a prefix
    d = np.abs(q_more[:, None, :] - q_more[None, :, :]).max(axis=2)
    np.fill_diagonal(d, np.inf)
    assert d.min() > 1e-9


def test_simulate_out_has_the_settings_and_the_clearance(tmp_path, capsys) -> None:
    out = tmp_path / "run"
    assert main(["simulate", "--scenario", "static", "--delay-ms", "24", "--noise-mm", "0.5",
                 "--estimator", "kalman", "--seed", "3", "--duration-s", "2", "--out",
                 str(out)]) == 0
    capsys.readouterr()
    summary = json.loads((out / "summary.json").read_text())
    settings = summary["settings"]
    assert settings["delay_ms"] == 24 and settings["noise_mm"] == 0.5
    assert settings["estimator"] == "kalman" and settings["seed"] == 3
    assert settings["robot"] == "kr16_2"
    with open(out / "run.csv") as f:
        rows = list(csv.DictReader(f))
    assert "clearance_m" in rows[0]
    sampled = [float(r["clearance_m"]) for r in rows if r["clearance_m"] != "nan"]
    assert sampled and min(sampled) > 0.3
    for key in ("duration_s", "time_to_1deg_s", "time_to_0_1deg_s"):
        v = summary[key]
        assert v is None or v == round(v, 9)


def test_the_wall_time_of_a_run_excludes_the_compile(monkeypatch) -> None:
    """simulate() loads the compiled loop before it starts its clock."""
    import stereotrack.fast.follower as follower
    import stereotrack.fast.sim_loop as sim_loop
    from stereotrack.sim import SimConfig, simulate

    calls = []
    real = sim_loop.warm_follower_loop
    monkeypatch.setattr(sim_loop, "warm_follower_loop", lambda: calls.append(1) or real())
    simulate(SimConfig(scenario="static", duration_s=0.1))
    assert calls == [1]
    from stereotrack.fast.sim_loop import _follower_angles_kernel

    assert follower.follower_kernel.signatures and _follower_angles_kernel.signatures
