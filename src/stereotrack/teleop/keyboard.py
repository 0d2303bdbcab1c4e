"""The keyboard as a jog pad: keys held in a terminal move the leader's end effector.

Keys (operator frame, see :mod:`stereotrack.teleop.axes`):

    w / up arrow      forward (+x)        s / down arrow     back (-x)
    a / left arrow    left (+y)           d / right arrow    right (-y)
    r / page up       up (+z)             f / page down      down (-z)
    space             stop                + / -              speed x1.25 / x0.8

A terminal reports key presses, not releases; a held key repeats (after the terminal's
auto-repeat delay, typically 0.25-0.6 s). A key therefore keeps its axis moving for ``hold_s``
after its last press or repeat, and the opposite key or space takes over at once.
:class:`KeyHold` is that logic on its own (no terminal); :class:`TerminalKeyboard` reads the
keys from a terminal without echo and without blocking.
"""

from __future__ import annotations

import os
import select
import sys
from typing import IO

import numpy as np

from stereotrack.errors import InvalidInputError, StereotrackError
from stereotrack.teleop.axes import axes_to_velocity

__all__ = ["KEYS", "KeyHold", "TerminalKeyboard", "split_keys"]

KEYS: dict[str, tuple[int, float]] = {
    "w": (0, 1.0), "s": (0, -1.0), "a": (1, 1.0), "d": (1, -1.0), "r": (2, 1.0), "f": (2, -1.0),
    "\x1b[A": (0, 1.0), "\x1b[B": (0, -1.0), "\x1b[D": (1, 1.0), "\x1b[C": (1, -1.0),
    "\x1b[5~": (2, 1.0), "\x1b[6~": (2, -1.0),
}
"""Key (or escape sequence) -> (operator axis: 0 forward, 1 left, 2 up; direction)."""

_SPEED_STEP = 1.25


class KeyHold:
    """Key presses with times -> the velocity command (see module docstring)."""

    def __init__(self, max_speed_m_s: float = 0.25, hold_s: float = 0.6,
                 speed_limit_m_s: float = 1.0) -> None:
        if not (0 < max_speed_m_s <= speed_limit_m_s):
            raise InvalidInputError("max_speed_m_s", f"a speed in (0, {speed_limit_m_s}] m/s",
                                    f"{max_speed_m_s}")
        if not (hold_s > 0):
            raise InvalidInputError("hold_s", "a time > 0 s", f"{hold_s}")
        self.speed_m_s = float(max_speed_m_s)
        self.speed_limit_m_s = float(speed_limit_m_s)
        self.hold_s = float(hold_s)
        self._direction = np.zeros(3)
        self._until_s = np.full(3, -np.inf)

    def press(self, key: str, t_s: float) -> bool:
        """Register a key (or escape sequence); False if it means nothing here."""
        if key == " ":
            self._direction[:] = 0.0
            self._until_s[:] = -np.inf
        elif key == "+":
            self.speed_m_s = min(self.speed_m_s * _SPEED_STEP, self.speed_limit_m_s)
        elif key == "-":
            self.speed_m_s = self.speed_m_s / _SPEED_STEP
        else:
            k = key if key in KEYS else key.lower()
            if k not in KEYS:
                return False
            axis, sign = KEYS[k]
            self._direction[axis] = sign
            self._until_s[axis] = t_s + self.hold_s
        return True

    def velocity_world_m_s(self, t_s: float) -> np.ndarray:
        active = np.where(t_s <= self._until_s, self._direction, 0.0)
        return axes_to_velocity(active, self.speed_m_s)


def split_keys(text: str) -> list[str]:
    """Split terminal input into keys, keeping the escape sequences of KEYS whole."""
    keys, i = [], 0
    sequences = sorted((k for k in KEYS if len(k) > 1), key=len, reverse=True)
    while i < len(text):
        for seq in sequences:
            if text.startswith(seq, i):
                keys.append(seq)
                i += len(seq)
                break
        else:
            keys.append(text[i])
            i += 1
    return keys


class TerminalKeyboard:
    """Keys from a terminal (default: standard input), echo off, read without blocking.

    Use as a context manager or call :meth:`close`: it puts the terminal back as it was.
    POSIX terminals only (termios).
    """

    def __init__(self, stream: IO[str] | int | None = None, max_speed_m_s: float = 0.25,
                 hold_s: float = 0.6) -> None:
        self._fd = stream if isinstance(stream, int) else (stream or sys.stdin).fileno()
        if not os.isatty(self._fd):
            raise StereotrackError("keyboard input needs a terminal (standard input is not "
                                   "one); use --input gamepad or scripted")
        import termios
        import tty

        self.keys = KeyHold(max_speed_m_s, hold_s)
        self._saved = termios.tcgetattr(self._fd)
        tty.setcbreak(self._fd)
        self._pending = ""

    def poll(self, t_s: float) -> int:
        """Read what was typed; the number of keys taken."""
        n = 0
        while select.select([self._fd], [], [], 0.0)[0]:
            data = os.read(self._fd, 1024)
            if not data:
                break
            self._pending += data.decode(errors="ignore")
        text, self._pending = self._pending, ""
        if text.endswith("\x1b") or text.endswith("\x1b["):  # an escape sequence cut short
            cut = text.rfind("\x1b")
            text, self._pending = text[:cut], text[cut:]
        for key in split_keys(text):
            n += int(self.keys.press(key, t_s))
        return n

    def velocity_world_m_s(self, t_s: float) -> np.ndarray:
        self.poll(t_s)
        return self.keys.velocity_world_m_s(t_s)

    def close(self) -> None:
        if self._saved is not None:
            import termios

            termios.tcsetattr(self._fd, termios.TCSADRAIN, self._saved)
            self._saved = None

    def __enter__(self) -> TerminalKeyboard:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
