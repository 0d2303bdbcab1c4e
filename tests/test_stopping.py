"""Ctrl-C and SIGTERM (stereotrack.stopping): the mechanism in this process, then each command
family as a terminal stops it (tests/interrupting.py): SIGINT to its whole process group, exit
130 (SIGTERM: 143), one line, no traceback from any process, no worker left behind."""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import sys
import time
from importlib import resources

import pytest
from interrupting import Command, assert_stopped, free_port

from stereotrack import stopping
from stereotrack.errors import Interrupted

pytestmark = pytest.mark.skipif(not hasattr(os, "killpg"), reason="needs POSIX process groups")

BRAKED = "stopped by SIGINT: both robots braked to rest, Stop sent"
LOCKED = "locked onto"  # the session's INFO line, one per robot


def _local_cell(tmp_path, timeout_packets: int = 10_000):
    """The shipped cell file on loopback (free ports), the emulated robots' RSI Timeout high
    (a loaded machine answers late; these tests are about stopping)."""
    text = resources.files("stereotrack.cell").joinpath("cells/paper_lab.toml").read_text()
    text = (text.replace('server_ip = "192.168.1.1"', 'server_ip = "127.0.0.1"')
            .replace("port = 49152", f"port = {free_port()}")
            .replace("port = 49153", f"port = {free_port()}")
            .replace("timeout_packets = 100 ", f"timeout_packets = {timeout_packets} "))
    path = tmp_path / "cell.toml"
    path.write_text(text)
    return path


# -- the mechanism, in this process -----------------------------------------------------------
def test_the_first_signal_calls_the_loop_and_a_second_quits_at_once():
    calls = []
    with stopping.stop_signals(), stopping.on_stop(lambda: calls.append(1)):
        os.kill(os.getpid(), signal.SIGINT)
        assert calls == [1] and stopping.stop_requested()
        with pytest.raises(Interrupted):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1.0)  # the handler runs between bytecodes: it raises before the end
    got = stopping.received()
    assert got is not None and got.forced and got.exit_status == 130
    assert got.line() == "stopped by SIGINT: quit at once on the second signal"


def test_without_a_loop_the_signal_raises_and_a_later_loop_stops_at_once():
    before = signal.getsignal(signal.SIGINT)
    with stopping.stop_signals():
        with pytest.raises(Interrupted):
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1.0)
        calls = []
        with stopping.on_stop(lambda: calls.append(1)):
            assert calls == [1]  # a loop started after the stop stops too
        with pytest.raises(Interrupted):
            stopping.raise_if_stopped()
        stopping.note_outcome("both robots braked to rest, Stop sent")
    got = stopping.received()
    assert got.exit_status == 143 and not got.forced
    assert got.line() == "stopped by SIGTERM: both robots braked to rest, Stop sent"
    assert signal.getsignal(signal.SIGINT) is before  # handed back
    with stopping.stop_signals():
        assert not stopping.stop_requested()  # a new run forgets the last one's stop


def _blocked_signals(conn) -> None:  # noqa: ANN001 - a worker process's target
    with open(f"/proc/{os.getpid()}/status") as f:
        conn.send(next(line for line in f if line.startswith("SigBlk:")))


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_worker_starts_with_both_signals_blocked():
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    parent, child = ctx.Pipe()
    proc = ctx.Process(target=_blocked_signals, args=(child,), daemon=True)
    stopping.start_worker(proc)
    mask = int(parent.recv().split()[1], 16)
    stopping.end_worker(proc, 30.0)
    for sig in (signal.SIGINT, signal.SIGTERM):
        assert mask & (1 << (sig - 1)), f"{sig.name} not blocked in the worker"
    assert not signal.pthread_sigmask(signal.SIG_BLOCK, [])  # the parent's mask is back


# -- each command family, as a terminal stops it ----------------------------------------------
def test_rsi_serve_brakes_the_robot_and_sends_stop_on_sigint():
    port = free_port()
    with Command("-v", "rsi", "serve", "--listen", f"127.0.0.1:{port}", "--period-ms", "12",
                 "--target-m", "1.6", "0.5", "1.0", "--stop-element") as server:
        server.wait_for("listening on")
        with Command("rsi", "emulate", "--target", f"127.0.0.1:{port}", "--cycle-ms", "12",
                     "--duration-s", "120", "--q0-deg", "0", "-90", "90", "0", "45", "0",
                     "--timeout-packets", "100000") as robot:
            server.wait_for(LOCKED)
            status = server.interrupt()
            assert robot.finish() == 0
            report = json.loads(robot.text("out"))
    assert_stopped(server, status, "stopped by SIGINT: the follower braked to rest, Stop sent")
    assert report["stop_reason"] == "stop_requested" and report["fault"] is None
    assert report["max_speed_ratio"] <= 0.5 + 1e-6  # braked within the speed limit


def test_rsi_serve_on_sigterm_ends_143_without_a_robot():
    with Command("rsi", "serve", "--listen", f"127.0.0.1:{free_port()}", "--target-m", "1.6",
                 "0.5", "1.0") as server:
        server.wait_for("listening on")
        status = server.interrupt(signal.SIGTERM)
    assert_stopped(server, status, "stopped by SIGTERM: no robot connected", signal.SIGTERM)


def test_rsi_demo_brakes_both_emulated_robots_in_their_processes():
    with Command("-v", "rsi", "demo", "--cycle-ms", "12", "--duration-s", "120") as demo:
        demo.wait_for(LOCKED, count=2)
        status = demo.interrupt()
    assert_stopped(demo, status, "stopped by SIGINT: the follower braked to rest, Stop sent")
    assert "stop stop_requested" in demo.text("out")  # the emulated follower saw Stop
    # its job judged over the run until the stop, not the 120 s it was asked for
    job = [ln for ln in demo.text("out").splitlines() if "followed for the run's" in ln]
    assert job and "120 s" not in job[0], job


def test_cell_check_brakes_both_robots_and_runs_no_further(tmp_path):
    cell = _local_cell(tmp_path)
    with Command("-v", "cell", "check", str(cell), "--duration-s", "60") as check:
        check.wait_for(LOCKED, count=2)
        status = check.interrupt()
    assert_stopped(check, status, BRAKED)
    assert "[PASS]" not in check.text() and "[FAIL]" not in check.text()  # no verdict table


def test_a_second_sigint_quits_at_once_without_a_traceback(tmp_path):
    cell = _local_cell(tmp_path)
    with Command("-v", "cell", "check", str(cell), "--duration-s", "60") as check:
        check.wait_for(LOCKED, count=2)
        os.killpg(check.proc.pid, signal.SIGINT)
        check.wait_for("stop requested: braking to rest")  # the first one is taken
        status = check.interrupt()
    assert_stopped(check, status, "stopped by SIGINT: quit at once on the second signal")


def test_cell_calibrate_live_simulated_brakes_both_robots(tmp_path):
    cell = _local_cell(tmp_path)
    with Command("-v", "cell", "calibrate", str(cell), "--live", "--simulated") as cal:
        cal.wait_for(LOCKED, count=2)
        status = cal.interrupt()
    assert_stopped(cal, status, BRAKED)


def test_cell_calibrate_live_simulated_stopped_in_its_first_leg_ends_both_robots(tmp_path):
    """Ctrl-C once the leader drives to its first pose: one line, 130, no traceback, and both
    emulated robots ended (they took the Stop, or, whose answers came late, were ended by the
    drive), none waited on for a report that never comes nor killed."""
    cell = _local_cell(tmp_path)
    with Command("-v", "cell", "calibrate", str(cell), "--live", "--simulated") as cal:
        cal.wait_for("calibration pose 0: leg of")
        status = cal.interrupt()
    assert_stopped(cal, status, BRAKED)
    text = cal.text()
    assert "gave no report" not in text and "killed" not in text, text


def test_cell_run_remote_simulated_brakes_the_simulated_cell(tmp_path):
    cell = _local_cell(tmp_path)
    with Command("cell", "run", str(cell), "--remote", f"udp/127.0.0.1:{free_port()}",
                 "--insecure", "--simulated") as run:
        run.wait_for("simulated cell on")
        status = run.interrupt()
    assert_stopped(run, status, BRAKED)


def test_station_connect_stops_on_sigint(tmp_path):
    cell = _local_cell(tmp_path)
    with Command("station", str(cell), "--connect", f"udp/127.0.0.1:{free_port()}",
                 "--insecure", "--no-browser", "--port", "0") as station:
        station.wait_for("stereotrack station: http")
        status = station.interrupt()
    assert_stopped(station, status, "stopped by SIGINT")


def test_station_demo_brakes_the_simulated_cell_in_its_process(tmp_path):
    cell = _local_cell(tmp_path)
    with Command("-v", "station", str(cell), "--demo", "--duration-s", "120",
                 "--no-local") as demo:
        demo.wait_for("the link is up")
        status = demo.interrupt()
    assert_stopped(demo, status, BRAKED)


def test_station_port_in_use_is_one_line(tmp_path):
    cell = _local_cell(tmp_path)
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        with Command("station", str(cell), "--connect", f"udp/127.0.0.1:{free_port()}",
                     "--insecure", "--no-browser", "--port", str(port)) as station:
            status = station.finish()
    assert status == 2 and "Traceback" not in station.text()
    *before, last = station.text("err").splitlines()
    assert last == f"stereotrack station: error: port {port} is in use; choose another with --port"
    assert all("--insecure" in line for line in before)  # only the insecure link's warning


@pytest.mark.parametrize("args", [("view",), ("simulate", "--duration-s", "2")],
                         ids=["view", "simulate --view"])
def test_a_viewer_stops_on_sigint(args):
    pytest.importorskip("viser")
    with Command(*args, *(("--view",) if args[0] == "simulate" else ()), "--no-browser",
                 "--port", "0") as viewer:
        viewer.wait_for("http://127.0.0.1")
        status = viewer.interrupt()
    assert_stopped(viewer, status, "stopped by SIGINT")
    if args[0] == "view":  # its figures cover the run until the stop (main had "3415 steps in
        # 0.0 s"): the steps taken fit in the time it says (a step is 10 ms of run time, in real
        # time; a stop right after the start takes few steps in little time)
        err = viewer.text("err")
        if " steps in " not in err:  # stopped before its loop began: no figures then
            assert err.strip().splitlines()[-1].startswith("stopped by SIGINT"), err
            return
        line = err.split("stereotrack view: ")[-1]
        m = re.match(r"(\d+) steps in ([0-9.]+) s", line)
        assert m is not None, line
        assert int(m.group(1)) <= 5 + 200 * float(m.group(2)), line
