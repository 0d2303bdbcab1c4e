"""``stereotrack cell check`` and ``cell run``: the dry run's verdict and JSON (in one process
and, short, over loopback), and both robots served from a cell file against emulated
controllers."""

from __future__ import annotations

import json
import socket

import pytest

from stereotrack.cell.cell_file import parse_cell_file
from stereotrack.cli.main import main

JSON_KEYS = {"controller", "duration_s", "pointing_error_deg", "min_clearance_m",
             "max_joint_speed_ratio", "late_packets", "faults", "dead_man", "disagreements"}


def test_cell_check_in_process_json(capsys, tmp_path):
    # the shipped cell with a doubtful value the dry run does not use (the calibration marker's
    # turn in radians): shown, and not a failure
    from importlib import resources

    text = resources.files("stereotrack.cell").joinpath("cells/paper_lab.toml").read_text()
    path = tmp_path / "cell.toml"
    path.write_text(text.replace("rpy_deg = [0.0, -90.0, 0.0]", "rpy_deg = [0.0, -1.5708, 0.0]"))
    line = next(i for i, x in enumerate(path.read_text().splitlines(), start=1)
                if x.startswith("rpy_deg = [0.0, -1.5708, 0.0]"))
    assert main(["cell", "check", str(path), "--in-process", "--duration-s", "10", "--json",
                 "--out", str(tmp_path / "files")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert JSON_KEYS <= out.keys()
    assert out["controller"] == "krc4" and out["disagreements"] == []
    assert out["cell_file_warnings"] == [
        f"{path}:{line}: leader.marker.rpy_deg: expected degrees, got [0.0, -1.5708, 0.0]: "
        "radians? (90 deg is 90.0, not 1.5708)"]
    pe = out["pointing_error_deg"]
    assert set(pe) == {"commanded", "kalman", "none"}
    assert 2 * pe["commanded"]["max"] <= pe["kalman"]["max"]
    assert 2 * pe["commanded"]["rms"] <= pe["kalman"]["rms"]
    dm = out["dead_man"]
    assert dm["stop_distance_m"] <= dm["braking_bound_m"] and dm["stop_time_s"] > 0
    assert out["max_joint_speed_ratio"] <= 1.0
    assert (tmp_path / "files" / "follower" / "stereotrack_follower_eth.xml").is_file()


def test_cell_check_over_loopback_krc2(capsys):
    code = main(["cell", "check", "--controller", "krc2", "--duration-s", "8"])
    text = capsys.readouterr().out
    assert "cell check: krc2" in text and "[PASS] no command beyond the speed limits" in text
    assert "[PASS] cell file, controller files and server agree" in text
    assert "[PASS] dead-man: the leader stopped within its braking bound" in text
    assert "cell file warning" not in text  # the shipped file has no doubtful value
    assert code in (0, 1)
    # timing (late packets) and the feedforward's margin over Kalman on a short loopback run
    # are figures for the benchmark (the 60 s runs), not for a test on a shared machine
    failed = [line for line in text.splitlines() if line.startswith("[FAIL]")]
    assert all("no late answer from the server" in line or "feedforward" in line
               for line in failed), failed
    # every verdict names its cause in one line: "[PASS|FAIL] check: what against what"
    verdicts = [line for line in text.splitlines() if line.startswith("[")]
    assert len(verdicts) == 9 and all(": " in line.split("] ", 1)[1] for line in verdicts)


def test_cell_check_reports_a_file_the_server_would_refuse(capsys, tmp_path, monkeypatch):
    # a generated ethernet XML with the wrong HOLDON for the mode: read back, it disagrees
    from stereotrack.cell.controller_files import generate

    real = generate.write_robot_files

    def broken(cell, out):
        files = real(cell, out)
        xml = tmp_path / "follower" / "stereotrack_follower_eth.xml"
        xml.write_text(xml.read_text().replace('HOLDON="1"', 'HOLDON="0"'))
        return files

    monkeypatch.setattr("stereotrack.cell.controller_files.write_robot_files", broken)
    assert main(["cell", "check", "--in-process", "--duration-s", "6", "--out",
                 str(tmp_path)]) == 1
    text = capsys.readouterr().out
    assert "disagreement:" in text and "[FAIL] cell file, controller files and server agree" \
        in text


def test_cell_check_rejects_a_too_short_run_and_a_view_in_process(capsys):
    assert main(["cell", "check", "--duration-s", "1"]) == 2
    assert "--duration-s" in capsys.readouterr().err
    assert main(["cell", "check", "--in-process", "--view", "--no-browser"]) == 2
    assert "--view" in capsys.readouterr().err


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_cell_run_serves_both_robots_from_the_cell_file():
    import dataclasses
    from importlib import resources

    from stereotrack.cell.dry_run import emulator_config
    from stereotrack.cell.run import run_cell
    from stereotrack.rsi.emulation.workers import emulator_workers

    text = resources.files("stereotrack.cell").joinpath("cells/paper_lab.toml").read_text()
    pf, pl = free_port(), free_port()
    text = (text.replace('server_ip = "192.168.1.1"', 'server_ip = "127.0.0.1"')
            .replace("port = 49152", f"port = {pf}").replace("port = 49153", f"port = {pl}"))
    cell = parse_cell_file(text)
    # no RSI timeout in the emulated robots: on a loaded 2-core machine 100 late answers come
    # within seconds; this test is about serving both robots (rsi bench checks the timing);
    # they run until the server's Stop (120 s at most), however late the server ends
    with emulator_workers(2, "test-cell-run") as (wf, wl):
        def start():
            wl.start(dataclasses.replace(emulator_config(cell.leader), ipoc_start=7_000_000,
                                         timeout_packets=None), ("127.0.0.1", pl), 120.0)
            wf.start(dataclasses.replace(emulator_config(cell.follower), timeout_packets=None),
                     ("127.0.0.1", pf), 120.0, 0.002)

        frames = []
        summary = run_cell(cell, input_kind="scripted", duration_s=3.0, local=True,
                           on_start=start, on_live=frames.append,
                           scripted_leader_no_operator=True)
        f, lead = wf.result(120.0), wl.result(120.0)  # they end on the server's Stop
    assert f.fault is None and lead.fault is None
    assert f.stop_reason == "stop_requested" and lead.stop_reason == "stop_requested"
    # both served throughout (750 cycles each in 3 s; a loaded machine answers fewer)
    assert summary.follower.answered > 150 and summary.leader.answered > 150
    assert f.max_speed_ratio <= 1.0 and lead.max_speed_ratio <= 1.0
    assert max(abs(c) for c in lead.correction_deg) > 0.5  # the operator drove the leader
    last = frames[-1]  # what a viewer gets: both robots and the target point
    assert len(frames) > 20 and last.q_leader_rad is not None and len(last.q_leader_rad) == 6
    assert last.p_target_world_m is not None and last.q_follower_rad is not None
    js = summary.to_dict()
    assert {"follower", "leader", "dead_man_stops"} <= js.keys()


@pytest.mark.parametrize("sub", ["check", "run", "robot-files"])
def test_cell_subcommands_have_help(sub, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["cell", sub, "--help"])
    assert exc.value.code == 0


def _scripted_cell(tmp_path, pf=49152, pl=49153):
    """The shipped cell on loopback (ports pf, pl) with the scripted input in the file."""
    from importlib import resources

    text = resources.files("stereotrack.cell").joinpath("cells/paper_lab.toml").read_text()
    text = (text.replace('server_ip = "192.168.1.1"', 'server_ip = "127.0.0.1"')
            .replace("port = 49152", f"port = {pf}").replace("port = 49153", f"port = {pl}")
            .replace('input = "gamepad"', 'input = "scripted"'))
    assert 'input = "scripted"' in text
    path = tmp_path / "scripted.toml"
    path.write_text(text)
    return path


class _NoSocket:
    def __init__(self, *args, **kwargs):
        raise AssertionError("a socket was opened")


@pytest.mark.parametrize("extra", [[], ["--input", "scripted"]])
def test_cell_run_refuses_a_scripted_leader_before_any_socket(extra, tmp_path, capsys,
                                                              monkeypatch):
    monkeypatch.setattr(socket, "socket", _NoSocket)
    path = _scripted_cell(tmp_path)
    record = tmp_path / "run.mcap"
    cell = [str(path)] if not extra else []  # the file's input, or the shipped file + --input
    assert main(["cell", "run", *cell, *extra, "--record", str(record)]) == 2
    err = capsys.readouterr().err.strip()
    key = "--input" if extra else "[operator] input"
    assert len(err.splitlines()) == 1 and f"{key}: expected a human input on the real cell" in err
    assert "--scripted-leader-no-operator" in err and err.endswith("got scripted")
    assert not record.exists()


def test_cell_run_refuses_contradictory_inputs(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(socket, "socket", _NoSocket)
    for argv, key in ((["--remote", "udp/127.0.0.1:7447", "--input", "scripted"], "--input"),
                      (["--remote", "udp/127.0.0.1:7447", "--scripted-leader-no-operator"],
                       "--scripted-leader-no-operator"),
                      (["--simulated", "--input", "scripted"], "--simulated")):
        assert main(["cell", "run", *argv]) == 2
        assert capsys.readouterr().err.startswith(f"stereotrack cell: error: {key}: expected")


def test_cell_run_takes_a_scripted_leader_when_named(tmp_path, capsys):
    path = _scripted_cell(tmp_path, free_port(), free_port())
    # taken and served (no robot comes in this test: the run then fails on that, not on the input)
    assert main(["cell", "run", str(path), "--scripted-leader-no-operator", "--duration-s",
                 "0.5"]) == 1
    captured = capsys.readouterr()
    assert captured.out.startswith("stereotrack cell run: follower 127.0.0.1:")
    assert "no robot connected" in captured.err.splitlines()[-1]


def test_cell_run_remote_takes_the_station_whatever_the_file_says(tmp_path, monkeypatch):
    # the operator is at the station: the file's scripted input is not used (nor refused)
    calls = []
    monkeypatch.setattr("stereotrack.remote.cell_side.run_remote_cell",
                        lambda cell, endpoint, **kw: calls.append(kw) or {})
    path = _scripted_cell(tmp_path)
    for simulated in ([], ["--simulated"]):
        assert main(["cell", "run", str(path), "--remote", "udp/127.0.0.1:7447", "--insecure",
                     *simulated]) == 0
    assert [c["simulated"] for c in calls] == [False, True]


def test_the_library_takes_a_scripted_input_only_when_named(tmp_path):
    from stereotrack.cell.cell_file import load_cell_file
    from stereotrack.cell.operator_input import ScriptedOperator
    from stereotrack.cell.run import operator_input
    from stereotrack.errors import InvalidInputError

    cell = load_cell_file(_scripted_cell(tmp_path))
    for kind, key in ((None, f"{cell.source}: [operator] input"), ("scripted", "input_kind")):
        with pytest.raises(InvalidInputError) as exc:
            operator_input(cell, kind)
        assert exc.value.name == key and exc.value.got == "scripted"
    assert isinstance(operator_input(cell, scripted_leader_no_operator=True), ScriptedOperator)


def _loopback_cell():
    from importlib import resources

    text = resources.files("stereotrack.cell").joinpath("cells/paper_lab.toml").read_text()
    pf, pl = free_port(), free_port()
    return parse_cell_file(text.replace('server_ip = "192.168.1.1"', 'server_ip = "127.0.0.1"')
                           .replace("port = 49152", f"port = {pf}")
                           .replace("port = 49153", f"port = {pl}")), pf, pl


def test_cell_run_without_a_robot_fails_and_says_it_waited(capsys):
    from stereotrack.cell.run import run_cell

    cell, pf, pl = _loopback_cell()
    summary = run_cell(cell, input_kind="scripted", duration_s=1.5, local=True,
                       scripted_leader_no_operator=True)
    out = capsys.readouterr().out
    assert summary.failure() == (
        f"no robot connected in {summary.run_s:.1f} s (the server listened for the follower on "
        f"127.0.0.1:{pf} and the leader on 127.0.0.1:{pl})")
    assert out.count("waiting for the robots: the follower (any sender) on ") == 1
    text = summary.format_text()
    assert "nan" not in out + text and "reply latency [us]: none (no answer sent)" in text
    assert summary.to_dict()["failure"] == summary.failure()


def test_cell_check_and_run_take_the_real_time_options(capsys):
    for sub in ("check", "run"):
        with pytest.raises(SystemExit):
            main(["cell", sub, "--help"])
        text = capsys.readouterr().out
        assert all(o in text for o in ("--rt-priority", "--cpu ", "--cpu-latency-us",
                                       "--poll-ahead-ms")), text
    assert main(["cell", "check", "--in-process", "--rt-priority", "100"]) == 2
    assert "rt priority" in capsys.readouterr().err


def test_cell_run_command_without_a_robot_exits_1_with_the_cause(capsys, tmp_path):
    from importlib import resources

    text = resources.files("stereotrack.cell").joinpath("cells/paper_lab.toml").read_text()
    path = tmp_path / "cell.toml"
    path.write_text(text.replace('server_ip = "192.168.1.1"', 'server_ip = "127.0.0.1"')
                    .replace("port = 49152", f"port = {free_port()}")
                    .replace("port = 49153", f"port = {free_port()}"))
    code = main(["cell", "run", str(path), "--scripted-leader-no-operator", "--local",
                 "--duration-s", "1.5"])
    captured = capsys.readouterr()
    assert code == 1
    assert captured.err.splitlines()[-1].startswith("stereotrack cell run: no robot connected in")
    assert "nan" not in captured.out
