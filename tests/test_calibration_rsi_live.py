"""The live calibration over RSI: the emulated robots in their own processes on loopback, the
server's sessions driving them, the pictures at the joints measured over RSI.

Timing-sensitive (real clocks, processes, a shared machine): generous timeouts, no timing
asserted; the late packets are counted, not judged."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from stereotrack.calibration.cell_model import CellModel
from stereotrack.calibration.errors import CalibrationError
from stereotrack.calibration.planning import PlannedPose
from stereotrack.calibration.pose_drive import PoseDrive, smooth_step
from stereotrack.calibration.rsi_live import (
    LiveDriveError,
    RsiLiveSettings,
    check_poses,
    run_live_rsi,
)
from stereotrack.calibration.simulated import simulate_calibration
from stereotrack.cell.cell_file import parse_cell_file
from stereotrack.cli.main import main

SMALL = {"width_px = 1920": "width_px = 960", "height_px = 1440": "height_px = 720",
         "fx_px = 2058.7": "fx_px = 1029.35", "fy_px = 2058.7": "fy_px = 1029.35",
         "cx_px = 959.5": "cx_px = 479.5", "cy_px = 719.5": "cy_px = 359.5"}
"""The shipped cell with a smaller camera (the same field of view): quicker pictures."""


def _small_text() -> str:
    from importlib import resources

    text = (resources.files("stereotrack.cell") / "cells" / "paper_lab.toml").read_text()
    for a, b in SMALL.items():
        text = text.replace(a, b)
    return text

FAST = RsiLiveSettings(settle_s=0.1, rest_window_s=0.15, speed_fraction=1.0,
                       stale_s=1.0, connect_timeout_s=90.0, rest_timeout_s=60.0)
"""Short legs and settling (the test's budget), generous data limits (a loaded machine)."""


@pytest.fixture(scope="module")
def cell():  # noqa: ANN201
    return parse_cell_file(_small_text())


@pytest.fixture(scope="module")
def run(cell):  # noqa: ANN001, ANN201
    return simulate_calibration(cell, seed=3, n_images=8, noise_px=0.5, pointing=False,
                                live=True, over_rsi=True, rsi_settings=FAST)


def test_recovers_the_drawn_base_and_camera_over_emulated_rsi(run) -> None:  # noqa: ANN001
    assert run.images_used == 8
    assert run.base_error_mm < 3.0 and run.base_error_deg < 0.15
    assert run.camera_error_mm < 2.0 and run.camera_error_deg < 0.15
    # far better than the drawn 2 cm / 2 deg and 5 mm / 1 deg, and within the solve's own
    # uncertainty (chi^2 with 12 degrees of freedom: 39 at 99.99 %)
    assert run.mahalanobis2 < 39.0, run.mahalanobis2
    d = run.to_dict()["live"]
    assert d["over"] == "emulated RSI robots" and d["pictures_taken"] == 8
    assert d["in_view_share"] > 0.95
    for role in ("follower", "leader"):
        r = d["robots"][role]
        assert r["fault"] is None and r["max_speed_ratio"] <= 1.0 and r["robot_cycles"] > 0


def test_pictures_taken_at_the_joints_measured_over_rsi(run) -> None:  # noqa: ANN001
    drive = run.live
    assert [f.name for f in drive.frames] == [c.name for c in drive.captures]
    worst = 0.0
    for f, c in zip(drive.frames, drive.captures, strict=True):
        np.testing.assert_array_equal(f.q_follower_rad, c.q_follower_rad)
        np.testing.assert_array_equal(f.q_leader_rad, c.q_leader_rad)
        for q in (c.q_follower_rad, c.q_leader_rad):  # AIPos: the robot's 4 decimals of deg
            deg = np.degrees(q)
            np.testing.assert_allclose(deg, np.round(deg, 4), atol=1e-9)
        for q, q_cmd in ((c.q_follower_rad, c.q_follower_command_rad),
                         (c.q_leader_rad, c.q_leader_command_rad)):
            worst = max(worst, float(np.max(np.abs(np.degrees(q - q_cmd)))))
    # at rest on the command (the coordinator's rule), but the robots apply it rounded to
    # 0.01 deg: what they report is not the command
    assert 1e-6 < worst <= FAST.rest_tol_deg + 1e-9


def test_pictures_taken_at_the_planned_leader_poses(cell, run) -> None:  # noqa: ANN001
    """Every picture at its planned pose (under load the robot loses steps; a leg that ended
    short of its pose once gave pictures 57-70 deg off it)."""
    from stereotrack.calibration.rsi_live import plan_rsi_poses

    model = CellModel(cell)
    poses = plan_rsi_poses(cell, model.follower(model.Z_nominal), model.leader(model.X_nominal),
                           8, 3)
    for c, p in zip(run.live.captures, poses, strict=True):
        off = np.degrees(np.abs(c.q_leader_rad - p.q_leader_rad)).max()
        assert off <= FAST.rest_tol_deg, (c.name, off)


def test_leader_that_stops_answering_stops_the_drive(cell) -> None:  # noqa: ANN001
    model = CellModel(cell)
    f, ld = model.follower(model.Z_nominal), model.leader(model.X_nominal)
    q_f, q_l = np.radians(cell.follower.start_deg), np.radians(cell.leader.start_deg)
    poses = [PlannedPose(q_f, q_l + np.radians([10, 0, 0, 0, 5, 0])),
             PlannedPose(q_f, q_l + np.radians([-10, 0, 0, 0, -5, 0]))]
    from stereotrack.calibration.image_source import RenderedImages
    from stereotrack.calibration.render import MarkerImageRenderer

    source = RenderedImages(MarkerImageRenderer(f, ld, cell.marker, cell.intrinsics))
    with pytest.raises(LiveDriveError, match="leader's RSI data is stale"):
        run_live_rsi(cell, poses, source, follower=f, leader=ld,
                     settings=replace(FAST, leader_run_s=1.0, stale_s=0.5))
    assert len(source.frames()) < 2


def test_poses_outside_the_correction_window_refused(cell) -> None:  # noqa: ANN001
    q_f, q_l = np.radians(cell.follower.start_deg), np.radians(cell.leader.start_deg)
    with pytest.raises(CalibrationError, match="leader's A4 .* correction window"):
        check_poses(cell, [PlannedPose(q_f, q_l + np.radians([0, 0, 0, 120, 0, 0]))])


def test_pose_drive_follows_the_minimum_jerk_leg(cell) -> None:  # noqa: ANN001
    robot = cell.leader_robot()
    q0 = np.radians(cell.leader.start_deg)
    goal = q0 + np.radians([20, -10, 5, 30, 0, -15])
    v = 0.5 * robot.speed_limit_rad_s
    drive = PoseDrive(robot, 0.004, goal[None], q0[None], np.zeros((1, 3)),
                      speed_limit_rad_s=v, accel_limit_rad_s2=5 * robot.speed_limit_rad_s)
    assert drive.plan(q0, 0.0) is None  # not released: hold
    drive.release(0)
    q, steps = q0.copy(), []
    for k in range(5000):
        step = drive.plan(q, 0.004 * k + 0.001 * (k % 3))  # arrival jitter is not motion
        if step is None:
            break
        steps.append(step)
        q = q + np.array(step)
    np.testing.assert_allclose(q, goal, atol=1e-12)
    s = np.array(steps)
    assert np.all(np.abs(s) <= v * 0.004 + 1e-12)  # within the speed bound, never beyond
    assert np.all(np.abs(np.diff(s, axis=0)) <= 5 * robot.speed_limit_rad_s * 0.004**2)
    assert drive.arrived_at_s() is not None and smooth_step(1.0) == 1.0


def test_pose_drive_ends_a_leg_on_the_pose_even_when_the_robot_lost_steps(cell) -> None:  # noqa: ANN001
    """Steps the robot did not take (a rollback after its Delay rose) leave the command short of
    the pose at the leg's end: the drive drives on from there, never holds short of it."""
    robot = cell.leader_robot()
    q0 = np.radians(cell.leader.start_deg)
    goal = q0 + np.radians([20, -10, 5, 30, 0, -15])
    v = robot.speed_limit_rad_s
    drive = PoseDrive(robot, 0.004, goal[None], q0[None], np.zeros((1, 3)),
                      speed_limit_rad_s=v, accel_limit_rad_s2=5 * v, speed_fraction=1.0)
    drive.release(0)
    q = q0.copy()
    for k in range(20000):
        step = drive.plan(q, 0.004 * k)
        if step is None:
            break
        k_end = int(math.ceil(drive._T / 0.004))  # the first leg's last cycle
        if k % 7 == 3 or k_end - 5 <= k <= k_end:
            continue  # lost: the command stays where it was
        q = q + np.clip(np.array(step), -v * 0.004, v * 0.004)  # the safety layer's clamp
    assert drive.arrived_at_s() is not None
    np.testing.assert_allclose(q, goal, atol=1e-6)


def test_cli_live_refusals(tmp_path, capsys) -> None:  # noqa: ANN001
    # the real cell: a scripted input has no enabling button (the rule of cell run)
    scripted = tmp_path / "scripted.toml"
    scripted.write_text(_small_text().replace('input = "gamepad"', 'input = "scripted"'))
    assert main(["cell", "calibrate", str(scripted), "--live"]) == 2
    err = capsys.readouterr().err
    assert "[operator] input: expected a human input on the real cell" in err
    assert err.strip().endswith("got scripted") and len(err.strip().splitlines()) == 1
    # the shipped file's gamepad passes that; no camera is next
    assert main(["cell", "calibrate", "--live"]) == 2
    assert "--camera" in capsys.readouterr().err
    assert main(["cell", "calibrate", "--simulated"]) == 2
    assert main(["cell", "calibrate", "--live", "--simulated", "--in-process"]) == 2
    assert main(["cell", "calibrate", "--live", "--simulated", "--camera", "a:b"]) == 2


class _Button:
    """An enabling input held except in [release_s, press_s)."""

    def __init__(self, release_s: float, press_s: float) -> None:
        self.release_s, self.press_s, self.seq = release_s, press_s, 0

    def sample(self, t_s: float):  # noqa: ANN201
        from stereotrack.cell.operator_input import OperatorSample

        self.seq += 1
        held = not (self.release_s <= t_s < self.press_s)
        return OperatorSample(np.zeros(3), held, t_s, self.seq)

    def close(self) -> None:
        return None


def test_pose_drive_moves_only_while_the_enabling_input_is_held(cell) -> None:  # noqa: ANN001
    from stereotrack.cell.dead_man import DeadMan

    robot = cell.leader_robot()
    q0 = np.radians(cell.leader.start_deg)
    goal = q0 + np.radians([25, 0, 0, 0, 0, 0])
    T = 0.004
    drive = PoseDrive(robot, T, goal[None], q0[None], np.zeros((1, 3)),
                      speed_limit_rad_s=0.5 * robot.speed_limit_rad_s,
                      accel_limit_rad_s2=5 * robot.speed_limit_rad_s,
                      operator=_Button(0.2, 0.6), dead_man=DeadMan(0.2, 0.5, 2.0, T))
    drive.release(0)
    q, held_still = q0.copy(), []
    for k in range(3000):
        t = k * T
        step = drive.plan(q, t)
        if step is None:
            if 0.2 <= t < 0.6:
                held_still.append(t)
            elif drive.arrived_at_s() is not None:
                break
            continue
        assert not 0.2 <= t < 0.6, "moved with the enabling input released"
        q = q + np.array(step)
    assert len(held_still) == 100  # every cycle of the release held
    assert len(drive.dead_man.stops) == 1 and drive.dead_man.stops[0].reason == "released"
    np.testing.assert_allclose(q, goal, atol=1e-12)  # the leg again from where it stopped


def test_an_emulated_robot_that_never_took_the_stop_is_ended_by_the_drive():
    """A robot whose answers all came late (the Stop among them; a loaded PC) and whose Timeout
    is off would run on for its hour: the drive ends it and has its report (it waited 30 s per
    robot for a report that never came, then killed the workers: Ctrl-C looked hung)."""
    import socket

    from stereotrack.calibration.rsi_live import _emulated_reports
    from stereotrack.cell import load_cell_file
    from stereotrack.cell.dry_run import emulator_config
    from stereotrack.rsi.emulation.workers import emulator_workers

    cell = load_cell_file(None)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as mute, \
            emulator_workers(2, "test-no-stop") as workers:
        mute.bind(("127.0.0.1", 0))  # a server that never answers: no Stop comes
        mute.settimeout(120.0)
        for w, spec in zip(workers, (cell.follower, cell.leader), strict=True):
            w.start(replace(emulator_config(spec), timeout_packets=None), mute.getsockname(),
                    3600.0, 0.0, spec.model)
        for _ in range(20):  # both running
            mute.recv(4096)
        reports = _emulated_reports(workers)
    assert set(reports) == {"follower", "leader"}
    for r in reports.values():
        assert r.stop_reason is None and r.cycles > 0 and r.valid_answers == 0, r


def _drive_one_leg(cell, goal_offset_deg, robot_step, cycles):  # noqa: ANN001, ANN202
    """A PoseDrive of the cell's leader to its start + ``goal_offset_deg``, run until it holds:
    each cycle the robot takes ``robot_step(drive, q, step) -> q``. Returns (drive, q, goal)."""
    robot = cell.leader_robot()
    q0 = np.radians(cell.leader.start_deg)
    goal = q0 + np.radians(goal_offset_deg)
    v = robot.speed_limit_rad_s
    drive = PoseDrive(robot, 0.004, goal[None], q0[None], np.zeros((1, 3)),
                      speed_limit_rad_s=v, accel_limit_rad_s2=5 * v)
    drive.release(0)
    q = q0.copy()
    for k in range(cycles):
        step = drive.plan(q, 0.004 * k)
        if step is None:
            break
        q = robot_step(drive, q, np.array(step))
    return drive, q, goal


def test_pose_drive_gives_up_on_a_pose_the_command_cannot_reach(cell) -> None:  # noqa: ANN001
    """A safety layer that keeps the command from the pose (here: A1 held 5 deg short): a few
    legs again, then the drive says how far short, never a loop for ever."""
    from stereotrack.calibration.pose_drive import MAX_STUCK_LEGS

    v = cell.leader_robot().speed_limit_rad_s
    wall = np.radians(cell.leader.start_deg[0] + 15.0)

    def clamped(drive, q, step):  # noqa: ANN001, ANN202
        q = q + np.clip(step, -v * 0.004, v * 0.004)
        q[0] = min(q[0], wall)
        return q

    drive, _, _ = _drive_one_leg(cell, [20, 0, 0, 0, 0, 0], clamped, 100000)
    assert drive.arrived_at_s() is not None and drive.short_of_pose is not None
    pose, short_deg = drive.short_of_pose
    assert pose == 0 and short_deg == pytest.approx(5.0, abs=1e-6) and drive._legs == MAX_STUCK_LEGS


def test_pose_drive_goes_on_while_each_leg_gets_nearer(cell) -> None:  # noqa: ANN001
    """A loaded PC whose late answers roll steps back: at each leg's last step the command rolls
    back half its way, yet each leg gets nearer; the drive goes on past ``MAX_STUCK_LEGS`` legs
    and stands on the pose (it gave up after 5 legs, 3.7 deg short, on a busy PC)."""
    from stereotrack.calibration.pose_drive import ARRIVED_RAD, MAX_STUCK_LEGS

    def rolled_back(drive, q, step):  # noqa: ANN001, ANN202
        q = q + step
        if drive._path_over:  # the leg's last step: half the leg rolled back
            q = q - 0.5 * (q - drive._q0)
        return q

    drive, q, goal = _drive_one_leg(cell, [20, -10, 5, 0, 0, 0], rolled_back, 1000000)
    assert drive.arrived_at_s() is not None and drive.short_of_pose is None
    assert drive._legs > MAX_STUCK_LEGS
    assert np.max(np.abs(q - goal)) <= ARRIVED_RAD
