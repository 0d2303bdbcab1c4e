"""The operator drives the leader: the dead-man, the leader drive, the commanded-motion target,
and the dry run in one process (both controllers, every estimate, the input cut)."""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack.cell import default_cell_file
from stereotrack.cell.check import CheckReport
from stereotrack.cell.dead_man import DeadMan
from stereotrack.cell.dry_run import run_in_process
from stereotrack.cell.leader_drive import LeaderDrive
from stereotrack.cell.operator_input import InputLostError, OperatorSample

T = 0.004


def sample(v, t, seq, enabled=True):
    return OperatorSample(np.asarray(v, dtype=float), enabled, t, seq)


def test_dead_man_stops_on_stale_released_and_missing_input_and_resumes_from_rest():
    dm = DeadMan(0.2, 0.5, 2.0, T)
    assert dm.update(None, 0.0) is None and dm.stops == []  # never moved: no stop event
    v = dm.update(sample([0.1, 0, 0], 0.0, 1), 0.0)
    assert np.allclose(v, [2.0 * T, 0, 0])  # the jump to 0.1 m/s is spread over cycles
    for k in range(1, 100):
        v = dm.update(sample([0.1, 0, 0], k * T, k + 1), k * T)
    assert np.allclose(v, [0.1, 0, 0])
    assert dm.update(None, 99 * T + 0.19) is not None  # within the timeout: still the last
    assert dm.update(None, 99 * T + 0.21) is None and dm.stops[-1].reason == "stale"
    v = dm.update(sample([0.1, 0, 0], 1.0, 200), 1.0)
    assert np.allclose(v, [2.0 * T, 0, 0])  # starts again from rest
    assert dm.update(sample([0.1, 0, 0], 1.004, 201, enabled=False), 1.004) is None
    assert dm.stops[-1].reason == "released"


def test_dead_man_drops_old_and_duplicated_samples_and_clips_speed():
    dm = DeadMan(0.2, 0.5, 1e6, T)
    assert np.allclose(dm.update(sample([3.0, 0, 0], 0.0, 5), 0.0), [0.5, 0, 0])
    assert np.allclose(dm.update(sample([0.0, 0.1, 0], 0.004, 4), 0.004), [0.5, 0, 0])
    assert np.allclose(dm.update(sample([0.0, 0.1, 0], 0.004, 5), 0.004), [0.5, 0, 0])
    assert dm.out_of_sequence == 2
    # an old sample never comes back after a gap: the stale one stops, nothing replays
    assert dm.update(None, 0.5) is None
    assert dm.update(sample([0.2, 0, 0], 0.1, 4), 0.5) is None


class Unplugged:
    def __init__(self):
        self.n = 0

    def sample(self, t_s):
        self.n += 1
        if self.n > 10:
            raise InputLostError("gamepad 0 unplugged")
        return sample([0.1, 0, 0], t_s, self.n)

    def close(self):
        pass


def test_an_input_device_that_disappears_is_a_stop_not_a_crash(caplog):
    cell = default_cell_file()
    leader = cell.leader_robot()
    drive = LeaderDrive(leader, Unplugged(), T, DeadMan(0.2, 0.5, 2.0, T))
    q = np.radians(cell.leader.start_deg)
    steps = [drive.plan(q, k * T) for k in range(20)]
    assert all(s is not None for s in steps[:10]) and all(s is None for s in steps[10:])
    assert drive.lost is not None and "unplugged" in drive.lost
    assert sum("operator input lost" in r.message for r in caplog.records) == 1
    assert drive.dead_man.stops[-1].reason == "input lost"


def test_the_commanded_target_velocity_is_the_leaders_commanded_tool_velocity():
    from stereotrack.rsi.pc.driven_leader import DrivenLeaderTarget

    cell = default_cell_file()
    leader = cell.leader_robot()
    q0 = np.radians(cell.leader.start_deg)
    step = np.radians([0.05, -0.03, 0.02, 0.04, -0.06, 0.08])
    point = np.array([0.02, -0.01, 0.05])

    class Safety:
        q_command_list = (q0 + step).tolist()
        step_rad = step

    class Last:
        q_measured_rad = tuple(q0)
        t_s = 1.0

    class Session:
        safety, last, period_s = Safety(), Last(), T

    state = DrivenLeaderTarget(Session(), leader, point).position_at(1.0)
    x, R = leader.camera_pose(q0)
    assert np.allclose(state.p_m, x + R @ point)
    x0, R0 = leader.camera_pose(q0 + 0.5 * step)  # central difference about the midpoint
    x1, R1 = leader.camera_pose(q0 + 1.5 * step)
    fd = ((x1 + R1 @ point) - (x0 + R0 @ point)) / T
    assert np.allclose(state.p_dot_m_s, fd, rtol=0.02, atol=1e-4)


@pytest.mark.parametrize("controller", ["krc4", "krc2"])
def test_dry_run_in_process(controller):
    cell = default_cell_file()
    runs = {e: run_in_process(cell, 12.0, e, controller=controller)
            for e in ("commanded", "kalman", "none")}
    report = CheckReport(controller, 12.0, runs)
    checks = report.checks()
    assert all(checks.values()), report.format_text()
    c, k, n = runs["commanded"], runs["kalman"], runs["none"]
    assert c.pointing_max_deg < k.pointing_max_deg < n.pointing_max_deg
    assert c.leader_travel_m > 1.0  # the operator did drive the leader
    d = c.dead_man
    assert d is not None and 0.2 <= d.stop_time_s < 1.0 and d.speed_at_cut_m_s > 0.2
    js = report.to_dict()
    assert set(js["pointing_error_deg"]) == {"commanded", "kalman", "none"}
    assert {"stop_time_s", "stop_distance_m", "braking_bound_m",
            "max_pointing_error_deg"} <= js["dead_man"].keys()


class Pad:
    """A device with an enabling button, that is unplugged after a while."""

    def __init__(self):
        self.held = True
        self.plugged = True

    def velocity_world_m_s(self, t_s):
        if not self.plugged:
            raise RuntimeError("Joystick not initialized")  # what pygame raises
        return np.array([0.1, 0.0, 0.0])

    def enabled(self):
        return self.held

    def close(self):
        pass


def test_device_input_reads_the_enabling_button_and_a_lost_device():
    from stereotrack.cell.operator_input import DeviceInput

    pad = Pad()
    dev = DeviceInput(pad)
    dm = DeadMan(0.2, 0.5, 2.0, T)
    assert dm.update(dev.sample(0.0), 0.0) is not None
    pad.held = False
    assert dm.update(dev.sample(0.004), 0.004) is None and dm.stops[-1].reason == "released"
    pad.plugged = False
    with pytest.raises(InputLostError, match="stopped answering"):
        dev.sample(0.008)


class Steady:
    """Fresh 0.1 m/s set-points along x, whenever asked."""

    def __init__(self):
        self.n = 0

    def sample(self, t_s):
        self.n += 1
        return sample([0.1, 0, 0], t_s, self.n)

    def close(self):
        pass


def _tool_speeds(drive, leader, q, t0, cycles):
    """Apply the drive's steps for ``cycles`` from t0: the tool speed [m/s] of each step."""
    speeds = []
    for k in range(cycles):
        step = drive.plan(q, t0 + k * T)
        q_next = q + np.asarray(step)
        speeds.append(np.linalg.norm(leader.camera_pose(q_next)[0] - leader.camera_pose(q)[0]) / T)
        q = q_next
    return q, np.array(speeds)


@pytest.mark.parametrize("gap_s", [2.0, 0.05])
def test_after_a_hold_the_leader_regains_speed_at_the_operators_acceleration(gap_s):
    """The session held the leader (its RSI began anew: no plan calls, the arm at rest) while the
    operator kept asking for 0.1 m/s: it starts again from rest at a_sp, never at once."""
    cell = default_cell_file()
    leader = cell.leader_robot()
    a_sp = 2.0
    drive = LeaderDrive(leader, Steady(), T, DeadMan(0.2, 0.5, a_sp, T))
    q = np.radians(cell.leader.start_deg)
    q, before = _tool_speeds(drive, leader, q, 0.0, 100)
    assert before[-1] == pytest.approx(0.1, rel=0.05)  # up to speed, ramped at a_sp
    assert np.all(np.diff(before) <= a_sp * T * 1.05 + 1e-6)
    t_resume = 100 * T + gap_s  # the arm stood still over the gap (or braked part way)
    _, after = _tool_speeds(drive, leader, q, t_resume, 60)
    assert after[0] <= a_sp * T * 1.05 + 1e-6
    assert np.all(np.diff(after) <= a_sp * T * 1.05 + 1e-6)
    assert after[-1] == pytest.approx(0.1, rel=0.05)


def test_a_late_cycle_is_no_hold_the_leader_keeps_its_speed():
    cell = default_cell_file()
    leader = cell.leader_robot()
    drive = LeaderDrive(leader, Steady(), T, DeadMan(0.2, 0.5, 2.0, T))
    q = np.radians(cell.leader.start_deg)
    q, _ = _tool_speeds(drive, leader, q, 0.0, 100)
    _, after = _tool_speeds(drive, leader, q, 100 * T + T, 5)  # one cycle late: 2 T apart
    assert after[0] == pytest.approx(0.1, rel=0.05)
