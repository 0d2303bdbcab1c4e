"""The share of the frames sent that a viewer did not present: the rate control's congestion
signal where copies of each packet hide a full link's drops from the receiver's report
(:mod:`stereotrack.video.rate_control`).

The frames judged are those sent with a capture time in the window ``[now - wait_s - window_s,
now - wait_s]``, cut at the newest frame the viewer has reported as presented: its reports come
a batch at a time over the link (four a second, a one-way delay later), so a frame after its
newest report is not known yet, not lost. A viewer whose newest report is older than the
window presents nothing: every frame of the window counts as lost (a stall, a full queue).
A frame that came later than ``wait_s`` counts as lost too. Times in seconds on the cell's
clock.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

__all__ = ["MIN_FRAMES", "unpresented_share"]

MIN_FRAMES = 10
"""Fewer frames sent in the window than this: no figure (None)."""


def unpresented_share(sent_capture_s: Sequence[float],
                      presented_capture_s: Iterable[Sequence[float]], now_s: float,
                      window_s: float = 2.0, wait_s: float = 0.8) -> float | None:
    """The worst viewer's share (0..1) of the frames sent in the window that it has not
    presented (module docstring); ``presented_capture_s``: per viewer, the capture times of
    the frames it presented. None: no viewer, or fewer than ``MIN_FRAMES`` frames to judge."""
    lo, hi = now_s - wait_s - window_s, now_s - wait_s
    worst: float | None = None
    for shown_at in presented_capture_s:
        shown_at = list(shown_at)
        newest = max(shown_at, default=None)
        top = hi if newest is None or newest < lo else min(hi, newest)
        sent = sum(1 for t in sent_capture_s if lo <= t <= top)
        if sent < MIN_FRAMES:
            continue
        shown = sum(1 for t in shown_at if lo <= t <= top)
        share = 1.0 - min(1.0, shown / sent)
        worst = share if worst is None else max(worst, share)
    return worst
