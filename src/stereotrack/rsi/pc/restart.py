"""Telling that the robot's RSI began anew while the session carried on, and the guard on the
distance between the command and the robot's measured axes.

A controller that runs RSI_OFF and RSI_ON again starts a new RSI session: correction 0 at its
(new) start position, its ``Delay`` counter from 0. In ``#ABSOLUTE`` the old session's correction
sent to it is a jump of that correction; in ``#RELATIVE`` its sum of increments starts again at
0, so the old session's command state is off the robot's by the old correction (the range and
window bounds then guard the wrong position). A new session is therefore started from the
robot's own report (the session's first-datagram start: hold at the start position it reports,
then follow with every step bounded from there) when any of these is seen in a datagram, by the
IPOC n, the Delay D and the measured axes q_m against the last datagram n', D' and the last
command q_c:

* a silence longer than ``SessionConfig.restart_after_s`` (the session's own rule: longer than
  RSI's usual timeout of 100 cycles), unless the datagram shows that the robot carried on
  through it (:func:`carried_on`): its IPOC moved on by one cycle (it did not see the silence:
  a paused emulator or simulator), or its Delay counted every cycle its IPOC says went
  unanswered (a controller whose RSI timeout is longer than the silence). Answering such a
  robot as a new session would command it back by its whole correction;
* IPOC went back, n < n' (a controller's IPOC is its clock; a simulator's counter starts again);
* cycles were lost and Delay did not count them: l = round((n - n') / step) - 1 > 0 robot
  cycles went unanswered, which a robot carrying on counts as late (its Delay counts every cycle
  of its RSI session without a valid answer in time), so D - D' >= l; a robot whose RSI began
  anew during the silence has a fresh counter (D - D' < l, a Delay that went back included).
  Without a lost cycle a Delay that goes back is not taken for a restart: a controller's RSI
  cannot begin anew without a silence, which its IPOC clock counts;
* the guard, whatever the cause: |q_m,i - q_c,i| > tol_i on some joint i, with

      tol_i = L_i + 2 s_max,i + a_max,i T^2 + b,     L_i <- exp(-T / TAU_MAX) (L_i + |s_i|)

  L_i bounds the tracking lag of any first-order servo of time constant up to
  ``TRACKING_LAG_S`` behind the commands with steps s_i (its lag e obeys e <- (1 - alpha)
  (e + s), alpha = 1 - exp(-T / tau)); 2 s_max,i + a_max,i T^2 (s_max = v_max T the per-cycle
  step bound, a_max T^2 its change bound, of the safety layer for the robot's measured cycle T)
  allows the answer in flight and one kept command (a rollback); b is the quantisation band of
  the measurement (:mod:`stereotrack.rsi.pc.joint_estimate`). A robot at rest on its command
  converges within a few tenths of a second to a tolerance of a few cycles' motion; one moving
  fast gets its own lag. Farther than tol it is not where the command state says. It is
  counted as a ``jump`` clamp (:class:`~stereotrack.rsi.pc.safety.Clamp`).

A robot that carries on after lost cycles holds its last command (HOLDON), so none of these
depends on the silence's length. What cannot be told from a robot that carries on: a restart
within ``restart_after_s``, within tol of the last command, whose IPOC went forward and whose
Delay counted the silence (or is not sent, or whose IPOC jumped off its grid or by more than
1000 steps: no lost cycle to count). The session carries on there. After a session fault (a
program moving under RSI: :mod:`stereotrack.rsi.pc.aspos_reading`) the guard is off: the session
holds still whatever the robot does.
"""

from __future__ import annotations

import math

from stereotrack.rsi.pc.link_monitor import LinkMonitor
from stereotrack.rsi.pc.safety import SafetyLimits

__all__ = ["TRACKING_LAG_S", "LagBound", "began_anew", "carried_on", "farthest_beyond",
           "margin_rad"]

TRACKING_LAG_S = 0.2
"""The longest servo time constant allowed for (the emulator's largest; a real KUKA axis lags a
few cycles)."""


def began_anew(link: LinkMonitor, ipoc: int, delay: int | None) -> str | None:
    """Why a datagram (IPOC, Delay) starts a new RSI session by the link's state before it
    (module docstring); None: the robot carries on."""
    last = link.last_ipoc
    if last is None:
        return None
    where = f"IPOC {ipoc} after {last}"
    if ipoc < last:
        return where
    if delay is not None and link.delay_last is not None:
        lost = link.lost_before(ipoc)
        if lost > 0 and delay - link.delay_last < lost:
            return (f"{where}, {lost} cycles unanswered and its Delay {delay} after "
                    f"{link.delay_last}")
    return None


def carried_on(link: LinkMonitor, ipoc: int, delay: int | None) -> str | None:
    """How a datagram (IPOC, Delay) after a long silence shows that the robot's RSI session
    carried on through it (module docstring); None: nothing shows it (a new session)."""
    steps = link.steps_to(ipoc)
    if steps is None:
        return None
    if steps == 1:
        return "its IPOC moved on by one cycle: it did not see the silence"
    lost = steps - 1
    if delay is not None and link.delay_last is not None and delay - link.delay_last >= lost:
        return f"its Delay counted the {lost} unanswered cycles"
    return None


def margin_rad(limits: SafetyLimits, band_rad: float) -> list[float]:
    """2 s_max,i + a_max,i T^2 + b (module docstring), radians."""
    return (2.0 * limits.step_max_rad + limits.step_change_max_rad + band_rad).tolist()


class LagBound:
    """L_i (module docstring): the tracking lag a robot may have behind the commands taken.

    Args:
        n_joints: joints.
    """

    def __init__(self, n_joints: int) -> None:
        self.lag_rad = [0.0] * n_joints
        self._decay = 0.0
        self._period_s = 0.0

    def took(self, step_rad: list[float], period_s: float) -> None:
        """A command with these steps was taken, for a cycle of ``period_s``."""
        if period_s != self._period_s:
            self._period_s = period_s
            self._decay = math.exp(-period_s / TRACKING_LAG_S)
        d = self._decay
        self.lag_rad = [d * (e + abs(s)) for e, s in zip(self.lag_rad, step_rad, strict=True)]


def farthest_beyond(q_measured_rad: list[float], q_command_rad: list[float],
                    margin_rad: list[float], lag_rad: list[float]) -> int | None:
    """The joint whose measurement is farthest beyond its tolerance (margin + lag) from the
    command (None: all within; also for a measurement of another length, which the range check
    refuses)."""
    if len(q_measured_rad) != len(q_command_rad):
        return None
    worst, joint = 0.0, None
    for i, (m, c, t, e) in enumerate(zip(q_measured_rad, q_command_rad, margin_rad, lag_rad,
                                         strict=True)):
        over = abs(m - c) - t - e
        if over > worst:
            worst, joint = over, i
    return joint
