"""The step-wise runner, the replay of a finished run, the real-time session, the history."""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest

from stereotrack.errors import InvalidInputError
from stereotrack.sim import SimConfig, paper_cell, simulate
from stereotrack.teleop import ScriptedInput
from stereotrack.view.frame import FrameBuilder, ViewFrame, angle_error_rad
from stereotrack.view.history import RunHistory
from stereotrack.view.live_run import LiveRun, default_workspace
from stereotrack.view.replay import ReplayRun
from stereotrack.view.session import ViewerSession


@pytest.fixture(scope="module")
def cell():
    return paper_cell()


def _run_all(source) -> list[ViewFrame]:
    frames = []
    while not source.finished:
        frames.append(source.step())
    return frames


@pytest.mark.parametrize("config", [
    SimConfig(scenario="approach", duration_s=3.0),
    SimConfig(scenario="tracking", duration_s=3.0, seed=3),
    SimConfig(scenario="static", duration_s=2.0, target_m=(1.5, -0.8, 0.6)),
    SimConfig(scenario="tracking", duration_s=3.0, delay_s=0.036, noise_m=5e-4),
    SimConfig(scenario="tracking", duration_s=3.0, delay_s=0.036, noise_m=5e-4,
              estimator="kalman"),
    SimConfig(scenario="tracking", duration_s=2.0, estimator="exact", task="perspective"),
], ids=["approach", "tracking", "static", "delay-noise", "kalman", "exact-perspective"])
def test_live_steps_reproduce_the_batch_simulator(cell, config):
    """Stepping the cell gives the batch simulator's run, sample for sample."""
    frames = _run_all(LiveRun(cell, config))
    batch = simulate(config, cell)
    K = batch.t_s.size
    assert len(frames) == K
    q = np.array([f.q_follower_rad for f in frames])
    p = np.array([f.p_target_world_m for f in frames])
    theta = np.array([f.angle_error_rad for f in frames])
    assert np.max(np.abs(q - batch.q_rad)) < 1e-9
    assert np.max(np.abs(p - batch.p_world_m)) < 1e-9
    assert np.max(np.abs(theta - batch.angle_error_rad)) < 1e-9
    ratio = np.array([f.joint_speed_ratio for f in frames[:-1]])
    assert np.max(np.abs(ratio - np.abs(batch.q_dot_rad_s) / batch.speed_limit_rad_s)) < 1e-9
    if batch.q_leader_rad is not None:
        ql = np.array([f.q_leader_rad for f in frames])
        assert np.max(np.abs(ql - batch.q_leader_rad)) < 1e-9


def test_reset_starts_the_same_run_again(cell):
    run = LiveRun(cell, SimConfig(scenario="tracking", duration_s=0.5, noise_m=1e-3))
    first = _run_all(run)
    run.reset()
    second = _run_all(run)
    assert all(np.array_equal(a.q_follower_rad, b.q_follower_rad) for a, b in
               zip(first, second, strict=True))


def test_live_run_refuses_what_it_cannot_do(cell):
    config = SimConfig(scenario="tracking")
    object.__setattr__(config, "estimator", "batch-only")  # an estimator only batch runs know
    with pytest.raises(InvalidInputError, match="estimator"):
        LiveRun(cell, config)
    with pytest.raises(InvalidInputError, match="teleoperate"):
        LiveRun(cell, SimConfig(scenario="static"), ScriptedInput([(1.0, (0, 0, 0))]))


def test_replay_gives_the_result_frame_by_frame(cell):
    result = simulate(SimConfig(scenario="tracking", duration_s=1.0), cell)
    frames = _run_all(ReplayRun(result))
    assert len(frames) == result.t_s.size
    k = 40
    assert frames[k].t_s == pytest.approx(result.t_s[k])
    assert np.array_equal(frames[k].q_follower_rad, result.q_rad[k])
    assert np.array_equal(frames[k].q_leader_rad, result.q_leader_rad[k])
    assert frames[k].angle_error_rad == result.angle_error_rad[k]
    v = np.linalg.norm(result.p_world_m[k + 1] - result.p_world_m[k]) / result.config.period_s
    assert frames[k].leader_speed_m_s == pytest.approx(v)


def test_frame_builder_differentiates(cell):
    builder = FrameBuilder(cell.follower)
    q0 = np.radians([0.0, -90.0, 90.0, 0.0, 0.0, 0.0])
    p = np.array([2.0, 0.0, 1.3])
    first = builder.frame(0.0, q0, p)
    assert np.all(first.joint_speed_ratio == 0) and first.leader_speed_m_s == 0
    dq = np.array([0.01, 0, 0, 0, 0, 0.02])
    second = builder.frame(0.01, q0 + dq, p + [0.0, 0.003, 0.004])
    assert second.joint_speed_ratio == pytest.approx(np.abs(dq / 0.01)
                                                     / cell.follower.speed_limit_rad_s)
    assert second.leader_speed_m_s == pytest.approx(0.5)
    x, R = cell.follower.camera_pose(q0 + dq)
    assert second.angle_error_rad == pytest.approx(angle_error_rad(x, R, p + [0, 0.003, 0.004]))
    assert math.isnan(angle_error_rad(x, R, x))


def test_history_keeps_a_sliding_window():
    h = RunHistory(n_joints=2, window_s=1.0, min_interval_s=0.1)
    for k in range(100):
        h.append(ViewFrame(0.012 * k, np.zeros(2), None, np.zeros(3), math.radians(1.0),
                           np.array([0.5, 0.25]), 0.3))
    a = h.arrays()
    assert a.t_s[-1] - a.t_s[0] <= 1.0 and np.all(np.diff(a.t_s) >= 0.1 - 1e-9)
    assert a.angle_error_deg == pytest.approx(np.ones_like(a.t_s))
    assert a.joint_speed_pct[:, 0] == pytest.approx([50.0, 25.0])
    h.append(ViewFrame(0.0, np.zeros(2), None, np.zeros(3), 0.0, np.zeros(2), 0.0))
    assert len(h) == 1  # time went back: a new run


class _FakeViewer:
    """What a session needs of a viewer, without a server."""

    def __init__(self, pause_after: int | None = None, restart_after: int | None = None):
        self.frames: list[ViewFrame] = []
        self.resets = 0
        self.paused = False
        self._pause_after = pause_after
        self._restart_after = restart_after
        self.images = 0

    def push(self, frame, now=None):
        self.frames.append(frame)
        if self._pause_after is not None and len(self.frames) >= self._pause_after:
            self.paused = True
        return True

    def take_restart(self):
        if self._restart_after is not None and len(self.frames) == self._restart_after:
            self._restart_after = None
            return True
        return False

    def reset_history(self):
        self.resets += 1

    def render_image(self, frame):
        self.images += 1
        return np.zeros((8, 8, 3), np.uint8)


def test_session_runs_the_source_through_and_loops(cell, tmp_path):
    from stereotrack.view.recording import CameraRecorder

    config = SimConfig(scenario="approach", duration_s=0.24)
    viewer = _FakeViewer()
    recorder = CameraRecorder(tmp_path, fps=25.0, gif=False)
    session = ViewerSession(viewer, LiveRun(cell, config), realtime_factor=100.0, loop=False,
                            recorder=recorder)
    session.run()
    assert len(viewer.frames) == 21 and session.stats.steps == 21
    assert [f.t_s for f in viewer.frames] == pytest.approx(np.arange(21) * 0.012)
    assert len(recorder.paths) == 7  # 0, 0.04, ..., 0.24 s
    looped = _FakeViewer(restart_after=5)
    stop = threading.Event()
    session = ViewerSession(looped, LiveRun(cell, config), realtime_factor=100.0, loop=True)
    runner = threading.Thread(target=session.run, args=(stop,))
    runner.start()
    while len(looped.frames) < 60:
        stop.wait(0.01)
    stop.set()
    runner.join()
    times = np.array([f.t_s for f in looped.frames])
    assert times[5] == 0.0 and np.sum(times == 0.0) >= 3  # restart button, then two loops
    assert looped.resets == session.stats.runs_started - 1 >= 2


def test_session_pauses(cell):
    viewer = _FakeViewer(pause_after=7)
    session = ViewerSession(viewer, LiveRun(cell, SimConfig(duration_s=1.0)),
                            realtime_factor=100.0)
    session.run(max_wall_s=0.3)
    assert len(viewer.frames) == 7


def test_teleop_workspace_is_about_the_home_pose(cell):
    lo, hi = default_workspace(cell)
    home = 0.5 * (lo + hi)
    assert np.all(hi - lo > 0.5) and home[0] > 2.0
