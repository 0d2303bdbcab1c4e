"""The live drive's coordinator (:mod:`stereotrack.calibration.rsi_live`): a thread beside the
RSI loops that releases the leader's legs, takes the pictures and watches the robots' data.

Every ``tick_s`` it reads both sessions' last cycle. Pose j: it releases the leg (the
follower's null-space goal first); once the leg's path has ended, ``settle_s`` has passed and
every measured joint of both robots has stayed within ``rest_tol_deg`` over the last
``rest_window_s``, from datagrams that kept coming, each robot stands on its command within
``rest_tol_deg`` and the follower's target has stayed fresh (at rest), it takes the picture
(:class:`~stereotrack.calibration.image_source.ImageSource`) with both robots' last
datagrams' joints (their AIPos, not the commands), then releases the next leg; after the last
picture it is done. It stops with
:class:`LiveDriveError` when a robot's datagrams stop (none within ``connect_timeout_s`` of the
start, or none for ``stale_s``), a session reports a fault, the operator's input is lost, or
the robots do not come to rest within ``rest_timeout_s`` of a leg's end.

The in-view share is over its samples from the first leg on: the marker's four corners, by the
believed cell at both robots' measured joints, inside the picture.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np

from stereotrack.calibration.errors import CalibrationError
from stereotrack.calibration.image_source import ImageSource
from stereotrack.calibration.projection import project_points
from stereotrack.rsi.pc.watchdog import WatchdogState

__all__ = ["Capture", "Coordinator", "InView", "LiveDriveError", "RsiLiveSettings"]

log = logging.getLogger(__name__)


class LiveDriveError(CalibrationError):
    """The live drive stopped before its last picture (the message says why)."""


@dataclass(frozen=True)
class RsiLiveSettings:
    settle_s: float = 0.3
    rest_window_s: float = 0.2
    rest_tol_deg: float = 0.02
    rest_timeout_s: float = 15.0
    stale_s: float = 0.5
    connect_timeout_s: float = 30.0
    tick_s: float = 0.01
    speed_fraction: float = 0.8
    """The legs' share of the leader's safety-layer speed and acceleration bounds."""
    gain_per_s: float = 4.0
    null_gain_per_s: float = 3.0
    emulated_timeout: bool = False
    """Emulated cell only: the emulated controllers stop on the cell file's Timeout (late
    answers) as the real ones do; off by default, so that a loaded machine's stalls are counted
    (``late_packets``) instead of ending the drive."""
    leader_run_s: float | None = None
    """Emulated cell only: the emulated leader stops sending after this long (a test's
    failure; None: it runs until Stop)."""

    def __post_init__(self) -> None:
        from stereotrack.errors import InvalidInputError

        for name in ("settle_s", "rest_window_s", "rest_tol_deg", "rest_timeout_s", "stale_s",
                     "connect_timeout_s", "tick_s", "speed_fraction", "gain_per_s",
                     "null_gain_per_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0) or (v == 0.0 and name != "settle_s"):
                raise InvalidInputError(name, "a finite value > 0", f"{v}")


@dataclass(frozen=True)
class Capture:
    """One picture's moment: both robots' last datagrams."""

    name: str
    t_s: float
    q_follower_rad: np.ndarray
    """The follower's measured joints (its last AIPos)."""
    q_leader_rad: np.ndarray
    q_follower_command_rad: np.ndarray
    """What the server had last commanded it (for comparison)."""
    q_leader_command_rad: np.ndarray
    ipoc_follower: int
    ipoc_leader: int
    aim_error_deg: float
    """The follower's view axis against its aim point (believed cell)."""


class InView:
    """The marker inside the picture by the believed cell (module docstring)."""

    def __init__(self, follower: Any, leader: Any, marker: Any, intrinsics: Any) -> None:
        self.follower, self.leader, self.intrinsics = follower, leader, intrinsics
        self.T_tool0_marker = marker.T_tool0_marker()
        self.T_co = intrinsics.T_camera_optical()
        self.corners = marker.corners_marker_m()

    def __call__(self, q_f: np.ndarray, q_l: np.ndarray) -> bool:
        T_wo = _T(self.follower, q_f) @ self.T_co
        T_om = np.linalg.inv(T_wo) @ _T(self.leader, q_l) @ self.T_tool0_marker
        c = project_points(self.intrinsics, self.corners @ T_om[:3, :3].T + T_om[:3, 3])
        i = self.intrinsics
        return bool(np.all(np.isfinite(c)) and np.all(c >= 0) and np.all(c[:, 0] <= i.width_px - 1)
                    and np.all(c[:, 1] <= i.height_px - 1))


def _T(robot: Any, q: np.ndarray) -> np.ndarray:
    x, R = robot.camera_pose(q)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, x
    return T


class Coordinator(threading.Thread):
    """Releases the legs, takes the pictures, watches the data (module docstring)."""

    def __init__(self, sessions: dict[str, Any], drive: Any, source: ImageSource,
                 in_view: InView, settings: RsiLiveSettings, n_poses: int,
                 retarget: Any) -> None:
        super().__init__(name="calibration-drive", daemon=True)
        self.sessions, self.drive, self.source = sessions, drive, source
        self.in_view, self.settings, self.n = in_view, settings, n_poses
        self.retarget = retarget
        self.error: str | None = None
        self.done = False
        self.captures: list[Capture] = []
        self.samples = self.inside = 0
        self.worst_aim_deg = 0.0
        self._halt = threading.Event()

    def halt(self) -> None:
        self._halt.set()

    def run(self) -> None:
        try:
            self._drive()
        except LiveDriveError as exc:
            self.error = str(exc)
            log.error("calibration drive stopped: %s", exc)
        except Exception as exc:  # noqa: BLE001 - the robots must be stopped whatever failed
            self.error = f"the calibration drive failed: {type(exc).__name__}: {exc}"
            log.exception("calibration drive failed")
        finally:
            self.done = True

    def _last(self, t0: float, now: float) -> dict[str, Any] | None:
        s = self.settings
        out = {}
        for role, session in self.sessions.items():
            if session.fault is not None:
                raise LiveDriveError(f"the {role} robot: {session.fault}")
            last = session.last
            if last is None or not last.q_measured_rad:
                if now - t0 > s.connect_timeout_s:
                    raise LiveDriveError(f"no RSI datagram from the {role} within "
                                         f"{s.connect_timeout_s:g} s of the start")
                return None
            if now - last.t_s > s.stale_s:
                raise LiveDriveError(f"the {role}'s RSI data is stale: no datagram for "
                                     f"{now - last.t_s:.2f} s (limit {s.stale_s:g} s); the "
                                     f"robot stopped answering")
            out[role] = last
        if self.drive.lost is not None:
            raise LiveDriveError(f"operator input lost: {self.drive.lost}")
        return out

    def _drive(self) -> None:
        s = self.settings
        tol = math.radians(s.rest_tol_deg)
        t0 = time.perf_counter()
        history: deque[tuple[float, Any, Any]] = deque()
        j = -1
        while not self._halt.wait(s.tick_s):
            now = time.perf_counter()
            last = self._last(t0, now)
            if last is None:
                continue
            f, ld = last["follower"], last["leader"]
            q_f, q_l = np.array(f.q_measured_rad), np.array(ld.q_measured_rad)
            history.append((now, f, ld))
            while history and history[0][0] < now - s.rest_window_s:
                history.popleft()
            if j < 0:
                j = 0
                self.drive.release(0)  # the follower's controller is pose 0's already
                continue
            self.samples += 1
            self.inside += self.in_view(q_f, q_l)
            t_end = self.drive.arrived_at_s()
            short = getattr(self.drive, "short_of_pose", None)
            if short is not None:
                raise LiveDriveError(f"the leader's command stayed {short[1]:.3f} deg short of "
                                     f"pose {short[0]} (its joint range or correction window?)")
            if t_end is None or now - t_end < s.settle_s:
                continue
            if not self._at_rest(history, now, tol):
                if now - t_end > s.settle_s + s.rest_timeout_s:
                    raise LiveDriveError(f"the robots did not come to rest at pose {j} within "
                                         f"{s.rest_timeout_s:g} s")
                continue
            self._take(j, f, ld, q_f, q_l)
            j += 1
            if j == self.n:
                return
            self.retarget(j)
            self.drive.release(j)
            history.clear()

    def _at_rest(self, history: deque, now: float, tol: float) -> bool:
        """Both robots at rest over the window: their measured joints within ``tol``, from
        datagrams that kept coming (a new one at least every other sample, each robot: a
        stall of the data is not rest), each on its command within ``tol`` at the end, and the
        follower's target fresh throughout (a follower its watchdog holds is not pointing)."""
        w = self.settings.rest_window_s
        if not history or history[0][0] > now - 0.9 * w:
            return False
        for i in range(len(self.sessions)):
            records = [h[1 + i] for h in history]
            if len({r.ipoc for r in records}) < 0.5 * len(records):
                return False
            if i == 0 and any(r.watchdog != WatchdogState.FRESH for r in records):
                return False
            Q = np.array([r.q_measured_rad for r in records])
            last = records[-1]
            if not (np.all(Q.max(axis=0) - Q.min(axis=0) <= tol) and np.all(
                    np.abs(np.subtract(last.q_measured_rad, last.q_command_rad)) <= tol)):
                return False
        return True

    def _take(self, j: int, f: Any, ld: Any, q_f: np.ndarray, q_l: np.ndarray) -> None:
        name = f"live_{j:03d}"
        v = self.in_view
        x_l, R_l = v.leader.camera_pose(q_l)
        aim = x_l + R_l @ v.T_tool0_marker[:3, 3] + self.drive.aim_offset_m()
        x, R = v.follower.camera_pose(q_f)
        z = aim - x
        aim_deg = math.degrees(math.atan2(float(np.linalg.norm(np.cross(R[:, 2], z))),
                                          float(R[:, 2] @ z)))
        self.worst_aim_deg = max(self.worst_aim_deg, aim_deg)
        self.source.take(name, q_f, q_l)
        self.captures.append(Capture(name, f.t_s, q_f, q_l, np.array(f.q_command_rad),
                                     np.array(ld.q_command_rad), f.ipoc, ld.ipoc, aim_deg))
        log.info("picture %s at pose %d of %d (aim error %.3f deg)", name, j + 1, self.n,
                 aim_deg)
