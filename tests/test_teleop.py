"""Teleoperation: axis mapping, scripted/keyboard/gamepad devices, the resolved-rate leader,
and the follower tracking a teleoperated leader (with the scripted device)."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stereotrack.errors import InvalidInputError, StereotrackError
from stereotrack.sim import SimConfig, paper_cell
from stereotrack.sim.cell import LEADER_HOME_DEG
from stereotrack.teleop import (
    XBOX_LINUX,
    KeyHold,
    ResolvedRateLeader,
    ScriptedInput,
    TerminalKeyboard,
    apply_deadzone,
    axes_to_velocity,
)
from stereotrack.teleop.gamepad import velocity_from_axes
from stereotrack.teleop.keyboard import split_keys
from stereotrack.view.live_run import LiveRun

Q_HOME = np.radians(LEADER_HOME_DEG)


@pytest.fixture(scope="module")
def cell():
    return paper_cell()


# -- axes ------------------------------------------------------------------------------------
@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1.5, 1.5), min_size=3, max_size=3), st.floats(0.0, 0.5),
       st.floats(0.01, 2.0))
def test_axes_give_bounded_commands(a, deadzone, v_max):
    v = axes_to_velocity(np.array(a), v_max, deadzone)
    assert float(np.linalg.norm(v)) <= v_max + 1e-12
    inside = np.abs(np.clip(a, -1, 1)) <= deadzone
    assert np.all(v[inside] == 0.0)
    assert np.all(np.sign(v[~inside]) * np.sign(np.array(a)[~inside]) >= 0)  # never reversed


def test_deadzone_is_continuous_and_reaches_full_scale():
    a = np.linspace(-1.0, 1.0, 2001)
    out = apply_deadzone(a, 0.2)
    assert out[0] == -1.0 and out[-1] == 1.0
    assert np.max(np.abs(np.diff(out))) < 2e-3  # no jump at the edge of the dead zone
    assert np.all(np.diff(out) >= 0)
    with pytest.raises(InvalidInputError):
        apply_deadzone(a, 1.0)


def test_xbox_stick_up_moves_forward_and_right_stick_up_moves_up():
    axes = np.zeros(6)
    axes[1] = -1.0  # left stick pushed up (SDL: up is negative)
    assert velocity_from_axes(axes, XBOX_LINUX, 0.3) == pytest.approx([0.3, 0, 0])
    axes[:] = 0.0
    axes[0] = 1.0  # left stick right: -y (the operator's right)
    assert velocity_from_axes(axes, XBOX_LINUX, 0.3) == pytest.approx([0, -0.3, 0])
    axes[:] = 0.0
    axes[4] = -0.5
    expected = 0.3 * (0.5 - XBOX_LINUX.deadzone) / (1 - XBOX_LINUX.deadzone)
    assert velocity_from_axes(axes, XBOX_LINUX, 0.3) == pytest.approx([0, 0, expected])


# -- devices ---------------------------------------------------------------------------------
def test_scripted_input_follows_its_segments():
    dev = ScriptedInput([(1.0, (0.1, 0, 0)), (0.5, (0, -0.2, 0))])
    assert dev.velocity_world_m_s(0.5) == pytest.approx([0.1, 0, 0])
    assert dev.velocity_world_m_s(1.2) == pytest.approx([0, -0.2, 0])
    assert dev.velocity_world_m_s(1.6) == pytest.approx([0, 0, 0])
    assert dev.velocity_world_m_s(-1.0) == pytest.approx([0, 0, 0])
    looped = ScriptedInput([(1.0, (0.1, 0, 0)), (0.5, (0, -0.2, 0))], loop=True)
    assert looped.velocity_world_m_s(1.6) == pytest.approx([0.1, 0, 0])
    for bad in ([], [(0.0, (0, 0, 0))], [(1.0, (0, 0))], [(1.0, (0, math.nan, 0))]):
        with pytest.raises(InvalidInputError):
            ScriptedInput(bad)


def test_key_hold():
    keys = KeyHold(max_speed_m_s=0.2, hold_s=0.5)
    assert keys.press("w", 0.0)
    assert keys.velocity_world_m_s(0.4) == pytest.approx([0.2, 0, 0])
    assert keys.velocity_world_m_s(0.6) == pytest.approx([0, 0, 0])  # released
    keys.press("w", 1.0)
    keys.press("s", 1.1)  # the opposite key takes over at once
    assert keys.velocity_world_m_s(1.2) == pytest.approx([-0.2, 0, 0])
    keys.press("\x1b[D", 1.2)  # left arrow: +y, with -x still held: norm-limited diagonal
    assert keys.velocity_world_m_s(1.3) == pytest.approx([-0.2, 0.2, 0] / np.sqrt(2))
    keys.press(" ", 1.3)
    assert keys.velocity_world_m_s(1.31) == pytest.approx([0, 0, 0])
    keys.press("+", 1.4)
    keys.press("R", 1.4)
    assert keys.velocity_world_m_s(1.5) == pytest.approx([0, 0, 0.25])
    assert not keys.press("q", 1.5)


def test_escape_sequences_stay_whole():
    assert split_keys("w\x1b[Aa\x1b[5~ ") == ["w", "\x1b[A", "a", "\x1b[5~", " "]


def test_terminal_keyboard_reads_keys_and_restores_the_terminal():
    import termios

    master, slave = os.openpty()
    try:
        before = termios.tcgetattr(slave)
        with TerminalKeyboard(slave, max_speed_m_s=0.1, hold_s=0.5) as kb:
            assert kb.velocity_world_m_s(0.0) == pytest.approx([0, 0, 0])
            os.write(master, b"d")
            assert kb.velocity_world_m_s(0.1) == pytest.approx([0, -0.1, 0])
            os.write(master, b"\x1b[")  # an arrow cut in two reads
            assert kb.poll(0.2) == 0
            os.write(master, b"B")
            assert kb.velocity_world_m_s(0.2) == pytest.approx([-0.1, -0.1, 0] / np.sqrt(2))
            assert not termios.tcgetattr(slave)[3] & termios.ECHO  # no echo while driving
        assert termios.tcgetattr(slave) == before
    finally:
        os.close(master)
        os.close(slave)


def test_keyboard_needs_a_terminal(tmp_path):
    with open(tmp_path / "f", "w+") as f, pytest.raises(StereotrackError, match="terminal"):
        TerminalKeyboard(f)


def test_gamepad_without_a_pad_says_so():
    pytest.importorskip("pygame")
    from stereotrack.teleop import Gamepad, GamepadError

    try:
        pad = Gamepad(index=63)
    except GamepadError as exc:
        assert "no gamepad" in str(exc)
    else:  # pragma: no cover - a machine with 64 joysticks
        pad.close()


# -- the resolved-rate leader ----------------------------------------------------------------
def test_leader_moves_with_the_commanded_velocity(cell):
    leader = ResolvedRateLeader(cell.leader, Q_HOME)
    p0 = leader.state.p_world_m.copy()
    v = np.array([-0.1, 0.15, 0.05])
    for _ in range(100):
        state = leader.step(0.01, v)
    assert state.p_world_m - p0 == pytest.approx(v * 1.0, abs=2e-3)
    assert state.v_world_m_s == pytest.approx(v, abs=1e-3)


def test_leader_stays_in_its_workspace_and_slides_along_the_wall(cell):
    home = cell.leader.camera_pose(Q_HOME)[0]
    lo, hi = home - 0.1, home + 0.1
    leader = ResolvedRateLeader(cell.leader, Q_HOME, workspace_world_m=(lo, hi))
    v = np.array([0.3, 0.2, 0.0])
    for _ in range(200):
        state = leader.step(0.01, v)
        assert np.all(state.p_world_m <= hi + 0.3 * 0.01 + 1e-6)
    assert state.p_world_m[:2] == pytest.approx(hi[:2], abs=4e-3)  # pinned in the corner
    back = leader.step(0.01, np.array([-0.3, 0.0, 0.0]))  # moving back in is allowed
    assert back.v_world_m_s[0] < -0.2


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 10_000))
def test_leader_respects_joint_speed_and_range_under_any_commands(cell, seed):
    rng = np.random.default_rng(seed)
    leader = ResolvedRateLeader(cell.leader, Q_HOME, speed_limit_fraction=0.5)
    v_max = 0.5 * cell.leader.speed_limit_rad_s
    q = leader.state.q_rad
    for _ in range(150):
        state = leader.step(0.012, rng.normal(scale=1.5, size=3))
        assert np.all(np.abs(state.q_rad - q) <= v_max * 0.012 + 1e-12)
        assert np.all(state.q_rad >= cell.leader.lower_rad)
        assert np.all(state.q_rad <= cell.leader.upper_rad)
        q = state.q_rad


def test_leader_tracks_a_reference(cell):
    leader = ResolvedRateLeader(cell.leader, Q_HOME)
    r = leader.state.p_world_m + np.array([0.1, -0.1, 0.05])
    for _ in range(100):
        state = leader.step(0.012, None, r)
    assert state.p_world_m == pytest.approx(r, abs=1e-5)


def test_leader_refuses_bad_settings(cell):
    with pytest.raises(InvalidInputError):
        ResolvedRateLeader(cell.leader, Q_HOME, speed_limit_fraction=0.0)
    with pytest.raises(InvalidInputError):
        ResolvedRateLeader(cell.leader, Q_HOME, workspace_world_m=(np.ones(3), np.zeros(3)))
    with pytest.raises(StereotrackError):
        ResolvedRateLeader(cell.leader, np.full(6, 10.0))


# -- closed loop: the follower tracks the teleoperated leader --------------------------------
def test_follower_tracks_a_scripted_operator(cell):
    """The paper's second experiment with a scripted pad: 0.2 m/s moves, camera stays on."""
    script = ScriptedInput([(1.0, (0.0, 0.2, 0.0)), (1.0, (0.0, 0.0, 0.2)),
                            (1.0, (0.0, -0.2, 0.0)), (1.0, (0.0, 0.0, -0.2)), (1.0, (0, 0, 0))])
    config = SimConfig(scenario="tracking", duration_s=5.0, gain_per_s=4.0, estimator="exact")
    run = LiveRun(cell, config, script)
    frames = []
    while not run.finished:
        frames.append(run.step())
    p = np.array([f.p_target_world_m for f in frames])
    t = np.array([f.t_s for f in frames])
    theta_deg = np.degrees([f.angle_error_rad for f in frames])
    # the leader went where the script says: up 0.2 m along +y at t = 1 s, back at 4 s
    k1 = int(np.searchsorted(t, 1.0))
    assert p[k1] - p[0] == pytest.approx([0.0, 0.2, 0.0], abs=5e-3)
    assert p[-1] == pytest.approx(p[0], abs=5e-3)
    # start aligned; with the velocity feedforward the error stays small, and ends ~0
    assert theta_deg[0] < 1e-3
    assert np.max(theta_deg) < 1.0
    assert theta_deg[-1] < 0.05
    assert max(f.leader_speed_m_s for f in frames) == pytest.approx(0.2, abs=0.01)
