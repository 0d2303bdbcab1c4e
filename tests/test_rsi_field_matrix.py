"""The server on real controllers' terms: ASPos either reading, quantised values, rounded
corrections, servo lag (the small field matrix in one process, one cell over loopback), a
program that moves under RSI, and the joint estimate."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import stereotrack.rsi.pc.session as session_module
from stereotrack.rsi.emulation.emulated_robot import EmulatorConfig
from stereotrack.rsi.emulation.emulator import build_emulated_robot
from stereotrack.rsi.field_matrix import (
    APPLY_DECIMALS,
    MAX_SETTLED_REVERSALS,
    MatrixCell,
    full_matrix,
    run_in_process,
    run_loopback,
    small_matrix,
)
from stereotrack.rsi.pc.joint_estimate import band_rad, joint_estimate
from stereotrack.rsi.pc.session import FollowerSession
from stereotrack.rsi.pc.targets import StaticTarget
from stereotrack.rsi.protocol.codec import Mode, RobDatagram, format_rob, value_decimals

ROBOT_AT = ("127.0.0.1", 40001)


@pytest.mark.parametrize("cell", small_matrix(), ids=MatrixCell.label)
def test_small_matrix_converges_in_process(cell):
    r = run_in_process(cell)
    assert r.converged, r
    assert r.robot_decimals == cell.precision
    assert r.aspos_reading == cell.aspos  # the correction is large enough to tell
    assert r.late_packets == 0
    assert r.prepared_answers > 0.99 * (r.prepared_answers + r.full_answers)


def test_the_full_matrix_covers_every_reading():
    cells = full_matrix()
    assert len(cells) == 2 * 2 * 2 * 3 * 3 * 2 == len(set(cells))
    small = small_matrix()
    for axis in MatrixCell._fields:
        assert {getattr(c, axis) for c in small} == {getattr(c, axis) for c in cells}, axis


def test_a_controller_fed_the_quantised_measurement_chatters(monkeypatch):
    # the check that can fail: without the joint estimate (q_hat = q_measured) a precision-1
    # robot keeps moving by the correction's rounding after settling (a limit cycle)
    cell = MatrixCell(4, Mode.ABSOLUTE, "static", 1, 0.0, "static")
    monkeypatch.setattr(session_module, "band_rad", lambda *a: 0.0)
    r = run_in_process(cell)
    assert r.settled_reversals > 10 * MAX_SETTLED_REVERSALS
    assert r.settled_motion_deg >= 10.0 ** -APPLY_DECIMALS - 1e-9
    assert not r.converged


@pytest.mark.parametrize("aspos", ["static", "setpoint"])
@pytest.mark.parametrize("mode", [Mode.ABSOLUTE, Mode.RELATIVE])
def test_a_program_moving_under_rsi_is_detected_and_held(aspos, mode):
    from stereotrack.rsi.pc.factory import ServeSettings, build_session

    emu = build_emulated_robot(EmulatorConfig(
        mode=mode, aspos=aspos, path="move", path_period_s=4.0, timeout_packets=None,
        q0_deg=(0.0, -90.0, 90.0, 0.0, 45.0, 0.0)))
    s: FollowerSession
    s, _ = build_session(ServeSettings(target_m=(1.8, 0.6, 0.9), mode=mode))
    corrections = []
    for _ in range(1000):
        reply = s.answer(emu.datagram(), ROBOT_AT, emu.t_s)
        emu.receive(reply)
        s.finish()
        emu.end_cycle()
        corrections.append(emu.correction.copy())
    assert s.fault is not None and "fits neither" in s.fault and "moves under RSI" in s.fault
    assert emu.fault is None
    assert s.safety.at_rest  # braked and holding
    assert np.allclose(corrections[-1], corrections[-200])


def test_aspos_undecided_while_the_correction_is_within_the_quantisation():
    # target straight ahead: the correction stays below 2 tol, both readings fit, no fault
    from stereotrack.rsi.pc.factory import ServeSettings, build_session

    emu = build_emulated_robot(EmulatorConfig(aspos="setpoint", precision=1,
                                              q0_deg=(0.0, -90.0, 90.0, 0.0, 90.0, 0.0)))
    s, _ = build_session(ServeSettings(target_m=(2.0, 0.0, 0.0)))
    x, R = s.robot.camera_pose(emu.q_act)
    s.source = StaticTarget(x + 1.5 * R[:, 2] + [0.0, 0.001, 0.0])
    for _ in range(300):
        emu.receive(s.answer(emu.datagram(), ROBOT_AT, emu.t_s))
        s.finish()
        emu.end_cycle()
    assert s.fault is None and s.stats.aspos_reading == "undecided"


def test_small_matrix_converges_over_loopback():
    # over real sockets and processes: the two cells with the leader's datagrams (both cycles,
    # both modes, both ASPos readings); every cell of the small matrix runs in process above
    cells = [c for c in small_matrix() if c.target == "leader"]
    assert {(c.cycle_ms, c.mode, c.aspos) for c in cells} == {
        (4, Mode.ABSOLUTE, "setpoint"), (12, Mode.RELATIVE, "static")}
    results = run_loopback(cells, rt_priority=50)  # a busy machine: as the lab runs it
    for r in results:
        assert r.converged, r
        assert r.aspos_reading == r.cell.aspos and r.robot_decimals == r.cell.precision
        assert r.prepared_answers > 0


@given(st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6),
       st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6), st.integers(0, 6),
       st.none() | st.integers(0, 6))
def test_joint_estimate_is_the_command_clipped_to_the_measurement_band(c, m, p, a):
    b = band_rad(p, a)
    q = joint_estimate(c, m, b)
    for qi, ci, mi in zip(q, c, m, strict=True):
        assert abs(qi - mi) <= b + 1e-15
        assert qi == ci or abs(abs(qi - mi) - b) < 1e-12  # the command, or the band's edge
    assert math.isclose(b, math.radians(10.0 ** -p + (0 if a is None else 0.5 * 10.0 ** -a)),
                        rel_tol=1e-6)


@pytest.mark.parametrize("decimals", [0, 1, 2, 4, 6])
def test_value_decimals_reads_the_robots_precision(decimals):
    d = format_rob(RobDatagram(1, (0.0, -90.0, 90.0, 0.0, 45.123456, 0.0), None, None, None, 0),
                   decimals=decimals)
    assert value_decimals(d) == decimals
    assert value_decimals(b"<Rob><IPOC>1</IPOC></Rob>") is None


def test_matrix_command_in_process(tmp_path, capsys):
    import json

    from stereotrack.cli.main import main

    out = tmp_path / "m.json"
    assert main(["rsi", "matrix", "--small", "--in-process", "--target", "static",
                 "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "4 of 4 cells converged" in text
    rows = json.loads(out.read_text())
    assert len(rows) == 4 and all(r["converged"] for r in rows)
    assert {"final_error_deg", "max_error_after_settle_deg", "bound_deg", "max_step_ratio",
            "faults", "late_packets", "aspos_reading", "robot_decimals"} <= rows[0].keys()


@pytest.mark.parametrize("sub", ["serve", "emulate", "demo", "bench", "matrix"])
def test_rsi_subcommands_have_help(sub, capsys):
    from stereotrack.cli.main import main

    with pytest.raises(SystemExit) as exc:
        main(["rsi", sub, "--help"])
    assert exc.value.code == 0 and "usage" in capsys.readouterr().out


def test_matrix_command_rejects_a_settle_time_past_the_duration(capsys):
    from stereotrack.cli.main import main

    assert main(["rsi", "matrix", "--in-process", "--duration-s", "3", "--settle-s", "4"]) == 2
    assert "--settle-s" in capsys.readouterr().err
