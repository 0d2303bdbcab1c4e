"""Teleoperation of the leader: input devices and the leader arm resolving their commands."""

from stereotrack.teleop.axes import apply_deadzone, axes_to_velocity
from stereotrack.teleop.device import InputDevice
from stereotrack.teleop.gamepad import XBOX_LINUX, XBOX_WINDOWS, AxisMap, Gamepad, GamepadError
from stereotrack.teleop.keyboard import KEYS, KeyHold, TerminalKeyboard
from stereotrack.teleop.leader import LeaderState, ResolvedRateLeader
from stereotrack.teleop.scripted import ScriptedInput

__all__ = [
    "KEYS",
    "XBOX_LINUX",
    "XBOX_WINDOWS",
    "AxisMap",
    "Gamepad",
    "GamepadError",
    "InputDevice",
    "KeyHold",
    "LeaderState",
    "ResolvedRateLeader",
    "ScriptedInput",
    "TerminalKeyboard",
    "apply_deadzone",
    "axes_to_velocity",
]
