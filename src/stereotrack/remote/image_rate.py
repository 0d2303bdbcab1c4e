"""The follower camera's stream, adaptive to the link: frame rate, size and JPEG quality from a
ladder of levels, moved by what the station reports back in its set-points.

Once a second, with the station's view (received frame rate, share of frames lost, the frames'
age) and the link's one-way delay d:

* down one level when the frames queue (age - d > ``queue_ms``) or are lost (> ``loss_high``,
  counted by the station over 5 s), at most once per ``hold_s``;
* up one level after ``clean_s`` of neither (age - d <= ``queue_ms``, loss < ``loss_low``);
* to the lowest level when nothing came back from the station for ``silent_s`` (a cut link:
  frames are still sent, few, for when it comes back); before the station's first view, the
  start level.
"""

from __future__ import annotations

from typing import NamedTuple

from stereotrack.remote.codec import StationView

__all__ = ["LEVELS", "AdaptiveImageRate", "ImageLevel"]


class ImageLevel(NamedTuple):
    fps: float
    width_px: int
    height_px: int
    quality: int


LEVELS = (
    ImageLevel(2.0, 160, 120, 40),
    ImageLevel(4.0, 160, 120, 60),
    ImageLevel(6.0, 240, 180, 60),
    ImageLevel(8.0, 320, 240, 65),
    ImageLevel(10.0, 320, 240, 75),
)


class AdaptiveImageRate:
    def __init__(self, levels: tuple[ImageLevel, ...] = LEVELS, start: int = 3, *,
                 queue_ms: float = 150.0, loss_high: float = 0.25, loss_low: float = 0.15,
                 hold_s: float = 2.0, clean_s: float = 3.0, silent_s: float = 2.0) -> None:
        self.levels = levels
        self.index = min(max(0, start), len(levels) - 1)
        self.queue_ms = queue_ms
        self.loss_high = loss_high
        self.loss_low = loss_low
        self.hold_s = hold_s
        self.clean_s = clean_s
        self.silent_s = silent_s
        self._t_changed = -1e9
        self._t_clean_since: float | None = None
        self.changes = 0

    @property
    def level(self) -> ImageLevel:
        return self.levels[self.index]

    def update(self, t_s: float, view: StationView | None, t_view_s: float | None,
               one_way_delay_s: float | None) -> ImageLevel:
        """The level from the station's newest view (received at ``t_view_s``)."""
        if view is None or t_view_s is None:
            return self.level
        if t_s - t_view_s > self.silent_s:
            self._set(0, t_s)
            self._t_clean_since = None
            return self.level
        d_ms = 1e3 * (one_way_delay_s or 0.0)
        excess = None if view.image_age_ms is None else view.image_age_ms - d_ms
        congested = view.image_loss > self.loss_high or (excess is not None
                                                           and excess > self.queue_ms)
        clean = not congested and view.image_loss < self.loss_low
        if congested:
            self._t_clean_since = None
            if t_s - self._t_changed >= self.hold_s:
                self._set(self.index - 1, t_s)
        elif clean:
            if self._t_clean_since is None:
                self._t_clean_since = t_s
            elif t_s - self._t_clean_since >= self.clean_s:
                self._set(self.index + 1, t_s)
                self._t_clean_since = t_s
        else:
            self._t_clean_since = None
        return self.level

    def _set(self, index: int, t_s: float) -> None:
        index = min(max(0, index), len(self.levels) - 1)
        if index != self.index:
            self.index = index
            self._t_changed = t_s
            self.changes += 1
