"""The other side's clock and the one-way delay, from the messages themselves (no clock sync).

Each message carries its send time on the sender's clock. At the receiver (clock r), a message
sent at s (clock s) and received at r has the transit

    a = r - s = c + d_up          c: receiver clock - sender clock, d_up: its one-way delay.

The smallest transit over a sliding window, A = min a, is c plus the fastest delivery; the other
side measures the same of the reverse direction, B = min (s' - r') = -c + d_down, and sends it
along. With a symmetric path (d_up = d_down = d):

    c = (A - B) / 2,      d = (A + B) / 2,      round trip = A + B.

Before B arrives the offset is taken as A (d assumed 0) and the delay is unknown. ``A`` is the
*apparent offset*: a message's age over the fastest delivery, ``r - (s + A)``, is how late it
is (queueing, jitter, a freeze) whatever the clocks' offset; the dead-man judges that. The window
(default 10 s) lets the estimate follow a drifting clock or a changed path.
"""

from __future__ import annotations

import math
from collections import deque

__all__ = ["ClockOffsetEstimator"]


class ClockOffsetEstimator:
    """Args: window_s: how long a transit counts for the minimum."""

    def __init__(self, window_s: float = 10.0) -> None:
        self.window_s = float(window_s)
        self._transits: deque[tuple[float, float]] = deque()  # (receive time, a), a increasing
        self.reverse_min_s: float | None = None
        """B: the other side's smallest transit of our messages (what it last told us)."""

    def add(self, t_send_s: float, t_receive_s: float) -> float:
        """Record one message's transit; returns it (a = receive - send)."""
        a = float(t_receive_s) - float(t_send_s)
        if not math.isfinite(a):
            return a
        q = self._transits
        while q and q[-1][1] >= a:  # monotone deque: the window's minimum at the front
            q.pop()
        q.append((float(t_receive_s), a))
        while q and q[0][0] < t_receive_s - self.window_s:
            q.popleft()
        return a

    def set_reverse(self, b_s: float | None) -> None:
        if b_s is not None and math.isfinite(b_s):
            self.reverse_min_s = float(b_s)

    @property
    def transit_min_s(self) -> float | None:
        """A: the smallest transit in the window (the apparent offset), None before any."""
        return self._transits[0][1] if self._transits else None

    @property
    def offset_s(self) -> float | None:
        """c: receiver clock - sender clock (module docstring)."""
        A = self.transit_min_s
        if A is None:
            return None
        return A if self.reverse_min_s is None else 0.5 * (A - self.reverse_min_s)

    @property
    def one_way_delay_s(self) -> float | None:
        """d: the fastest one-way delivery, None until both directions are measured."""
        A = self.transit_min_s
        if A is None or self.reverse_min_s is None:
            return None
        return max(0.0, 0.5 * (A + self.reverse_min_s))

    def age_s(self, t_send_s: float, t_now_s: float) -> float:
        """How late a message sent at ``t_send_s`` is at ``t_now_s`` over the fastest delivery
        (inf before any transit)."""
        A = self.transit_min_s
        return math.inf if A is None else float(t_now_s) - (float(t_send_s) + A)
