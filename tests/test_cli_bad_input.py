"""Bad user input to every command: one error line on stderr and exit status 2, no traceback,
no hang; and the library's control loops never turn a non-finite input into NaN joint speeds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stereotrack.cli.main import main
from stereotrack.errors import InvalidInputError

Q = ["0", "-90", "90", "0", "90", "0"]
SERVE = ["rsi", "serve", "--listen", "127.0.0.1:0", "--target-m", "2", "0", "1"]
EMULATE = ["rsi", "emulate", "--target", "127.0.0.1:49999"]

# {file}: a regular file (so {file}/x can be neither a folder nor a file); {dir}: a folder
CASES = [
    ["fk", "--q-deg", *Q, "--robot", "{notxml}"],
    ["singularity", "--search", "2", "--seed", "-1"],
    ["compare", "--trials", "2", "--seed", "-1"],
    ["bench", "--calls", "20", "--seed", "-1"],
    ["simulate", "--duration-s", "0.1", "--scenario", "tracking", "--seed", "-1"],
    ["simulate", "--duration-s", "0.1", "--out", "{file}/x"],
    ["demo", "--out", "{file}/x"],
    ["report", "--small", "--only", "approach", "--out", "{file}/x"],
    ["view", "--no-browser", "--port", "-1", "--once", "--duration-s", "0.5"],
    ["view", "--no-browser", "--port", "70000", "--once", "--duration-s", "0.5"],
    ["view", "--no-browser", "--port", "0", "--once", "--record", "{file}/x"],
    ["view", "--no-browser", "--port", "0", "--once", "--input", "scripted", "--speed", "-1"],
    [*SERVE, "--duration-s", "0"],
    [*SERVE, "--duration-s", "-1"],
    [*SERVE, "--duration-s", "nan"],
    [*SERVE, "--duration-s", "inf"],
    [*SERVE, "--duration-s", "0.3", "--poll-ahead-ms", "-1"],
    [*SERVE, "--duration-s", "0.3", "--poll-ahead-ms", "nan"],
    [*SERVE, "--duration-s", "0.3", "--robot-address", "nohost.invalid"],
    [*SERVE, "--duration-s", "0.3", "--robot-address", "999.1.1.1"],
    [*SERVE, "--duration-s", "0.3", "--robot", "{notxml}"],
    [*SERVE, "--duration-s", "0.3", "--stats-json", "{file}/x.json"],
    [*SERVE, "--duration-s", "0.3", "--stats-json", "{dir}"],
    ["rsi", "serve", "--listen", "127.0.0.1:0", "--duration-s", "0.3", "--leader-listen",
     "127.0.0.1:0", "--leader-address", "nohost.invalid"],
    ["rsi", "emulate", "--target", "127.0.0.1:0", "--duration-s", "0.3"],
    [*EMULATE, "--duration-s", "0"],
    [*EMULATE, "--duration-s", "nan"],
    [*EMULATE, "--duration-s", "inf"],
    [*EMULATE, "--duration-s", "0.3", "--servo-lag-ms", "-1"],
    [*EMULATE, "--duration-s", "0.3", "--timeout-packets", "0"],
    [*EMULATE, "--duration-s", "0.3", "--report-json", "{file}/x.json"],
    ["rsi", "demo", "--duration-s", "0"],
    ["rsi", "demo", "--duration-s", "0.5", "--target", "ros2"],
    ["rsi", "demo", "--duration-s", "0.5", "--ros-domain", "5"],
    ["rsi", "demo", "--duration-s", "0.5", "--ros2", "--ros-domain", "233"],
    ["rsi", "demo", "--duration-s", "0.5", "--ros2", "--ros-namespace", "9lives"],
    ["cell", "run", "--simulated", "--duration-s", "0.5"],
    ["cell", "run", "--simulated", "--ros2", "--input", "keyboard", "--duration-s", "0.5"],
    ["cell", "run", "--target", "ros2", "--scripted-leader-no-operator", "--local"],
    ["rsi", "demo", "--duration-s", "nan"],
    ["rsi", "demo", "--duration-s", "inf"],
    ["rsi", "demo", "--duration-s", "0.5", "--rt-priority", "0"],
    ["rsi", "demo", "--duration-s", "0.5", "--poll-ahead-ms", "-1"],
    ["rsi", "demo", "--duration-s", "0.5", "--stats-json", "{file}/x.json"],
    ["rsi", "demo", "--duration-s", "0.5", "--view", "--no-browser", "--port", "70000"],
    ["simulate", "--scenario", "static", "--view", "--no-browser", "--port", "70000"],
    ["simulate", "--scenario", "static", "--view", "--no-browser", "--port", "http"],
    ["rsi", "bench", "--duration-s", "nan"],
    ["rsi", "serve", "--target-m", "1", "0", "1", "--period-ms", "7", "--listen", "127.0.0.1:0"],
    ["rsi", "bench", "--duration-s", "0.5", "--busy-cores", "-1"],
    ["rsi", "bench", "--duration-s", "0.5", "--cpu", "4096"],
    ["rsi", "bench", "--duration-s", "0.5", "--cpu-latency-us", "3000000000"],
    ["rsi", "serve", "--target-m", "1", "0", "1", "--cpu", "4096", "--listen", "127.0.0.1:0"],
    ["rsi", "bench", "--duration-s", "0.5", "--cpu-latency-us", "-5"],
    ["rsi", "bench", "--duration-s", "0.5", "--cpu-latency-us", "soon"],
    ["rsi", "bench", "--duration-s", "0.5", "--stats-json", "{file}/x.json"],
]


@pytest.mark.parametrize("argv", CASES, ids=[" ".join(a) for a in CASES])
def test_bad_input_is_one_error_line_and_status_2(argv, tmp_path, capsys) -> None:
    file = tmp_path / "a_file"
    file.write_text("not a folder")
    notxml = tmp_path / "robot.urdf"
    notxml.write_text("not xml")
    argv = [a.format(file=file, dir=tmp_path, notxml=notxml) for a in argv]
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own usage errors
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err and "Traceback" not in "\n".join(err)
    assert "error:" in err[-1]
    assert sum("error:" in line for line in err) == 1
    assert not (tmp_path / "a_file" / "x").exists()


def test_output_file_check_leaves_no_file(tmp_path) -> None:
    from stereotrack.cli.arguments import output_file

    path = tmp_path / "stats.json"
    assert output_file(path, "--stats-json") == path
    assert not path.exists()
    path.write_text("kept")
    output_file(path, "--stats-json")
    assert path.read_text() == "kept"


def test_malformed_urdf_is_an_input_error(tmp_path) -> None:
    from stereotrack.robot import load_robot

    for text in ("not xml", "<foo/>"):
        path = tmp_path / "r.urdf"
        path.write_text(text)
        with pytest.raises(InvalidInputError, match="robot URDF"):
            load_robot(path)


def test_safe_controller_refuses_non_finite_leader_speeds() -> None:
    from stereotrack.collision import SafePointingController, cell_collision_model
    from stereotrack.controller import PointingController
    from stereotrack.sim import paper_cell
    from stereotrack.tasks import make_task

    cell = paper_cell()
    safe = SafePointingController(PointingController(cell.follower, make_task("stereographic")),
                                  cell_collision_model(cell.follower, cell.leader))
    q_leader = np.radians([0.0, -90.0, 90.0, 0.0, 90.0, 0.0])
    for q_dot in ([np.nan] * 6, [0.0, np.inf, 0.0, 0.0, 0.0, 0.0], [0.0] * 5):
        with pytest.raises(InvalidInputError, match="q_dot_leader_rad_s"):
            safe.observe_leader(q_leader, np.array(q_dot))
    safe.observe_leader(q_leader, np.zeros(6))


def _controllers():  # noqa: ANN202
    from stereotrack.collision import SafePointingController, cell_collision_model
    from stereotrack.controller import PointingController
    from stereotrack.fast import FastPointingController
    from stereotrack.sim import paper_cell
    from stereotrack.stall_recovery import StallRecovery
    from stereotrack.tasks import make_task

    cell = paper_cell()
    robot = cell.follower
    ref = PointingController(robot, make_task("stereographic"))
    return robot, {
        "reference": ref,
        "fast": FastPointingController.from_reference(ref),
        "stall_recovery": StallRecovery(PointingController(robot, make_task("stereographic"))),
        "safe": SafePointingController(PointingController(robot, make_task("stereographic")),
                                       cell_collision_model(robot, cell.leader)),
    }


def test_control_loops_refuse_non_finite_inputs_or_hold_finite() -> None:
    robot, controllers = _controllers()
    q = np.radians([0.0, -90.0, 90.0, 0.0, 45.0, 0.0])
    p = np.array([1.8, 0.6, 0.9])
    x_camera, _ = robot.camera_pose(q)
    refused = [(np.r_[np.nan, q[1:]], p, None), (np.r_[np.inf, q[1:]], p, None),
               (q, [np.nan, 0.0, 1.0], None), (q, [np.inf, 0.0, 1.0], None),
               (q, p, [np.nan, 0.0, 0.0]), (q, p, [0.0, -np.inf, 0.0])]
    held = [(q, x_camera, None), (q, [1e300, 0.0, 1.0], None), (q, p, [1e300, 0.0, 0.0])]
    for name, c in controllers.items():
        for args in refused:
            with pytest.raises(InvalidInputError):
                c.step(*args)
        for args in held:
            with np.errstate(all="ignore"):
                step = c.step(*args)
            assert np.all(np.isfinite(step.q_dot_rad_s)), (name, args)
        assert np.all(np.isfinite(controllers[name].step(q, p).q_dot_rad_s))


def test_rsi_session_holds_on_a_non_finite_target() -> None:
    from stereotrack.controller import PointingController
    from stereotrack.robot import load_robot
    from stereotrack.rsi.emulation.emulated_robot import EmulatorConfig
    from stereotrack.rsi.emulation.emulator import build_emulated_robot
    from stereotrack.rsi.pc.safety import SafetyLimits
    from stereotrack.rsi.pc.session import FollowerSession
    from stereotrack.rsi.pc.targets import StaticTarget, TargetState
    from stereotrack.rsi.protocol.codec import SenFormatter, parse_sen
    from stereotrack.tasks import make_task

    class NanTarget(StaticTarget):
        def position_at(self, t_s: float) -> TargetState:
            return TargetState(np.array([np.nan, 0.0, 1.0]), np.array([0.0, np.inf, 0.0]))

    robot = load_robot("kr16_2")
    period_s = 0.004
    s = FollowerSession(PointingController(robot, make_task("stereographic"), period_s=period_s),
                        SafetyLimits.for_robot(robot, period_s), NanTarget([1.8, 0.6, 0.9]),
                        SenFormatter())
    emu = build_emulated_robot(EmulatorConfig(timeout_packets=None))
    q_start = emu.q_act.copy()
    for _ in range(50):
        reply = s.handle(emu.datagram(), ("127.0.0.1", 40001), emu.t_s)
        s.think()
        ak = parse_sen(reply).correction_deg
        assert all(math.isfinite(v) and v == 0.0 for v in ak)
        assert emu.receive(reply)
        emu.end_cycle()
    assert emu.fault is None and np.allclose(emu.q_act, q_start)
