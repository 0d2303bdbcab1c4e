"""The video's congestion control: the encoder's bitrate, then its picture size, then its frame
rate, from what comes back from the viewers (RTCP receiver reports: loss, round trip; REMB, the
receiver's estimate, where it sends one; the frames the viewer presented and their latency).

Every ``update`` (twice a second), with the worst viewer's figures:

* **congested** when the queueing delay (the round trip, or the glass-to-glass latency, over
  its minimum seen) exceeds ``queue_s`` in two updates running (one is a stall of the
  machine's, not a queue), or the loss fraction (the receiver report's, or the share of the
  frames sent that were not presented, ``frame_loss``: with copies of each packet the
  receiver's report no longer sees a full link's drops) exceeds ``loss_high`` (a lossy
  link's random loss, a few per cent, is no congestion: retransmission covers it): the bitrate
  times ``decrease`` (0.7), at most once per ``hold_s``; for a delay alone not below
  ``delay_floor_bps`` (a starved machine's delays look like a queue: only a link that drops,
  a full queue, takes the bitrate lower);
* **clean** (queueing under ``queue_s / 2``, loss under ``loss_low``) for ``clean_s``: the
  bitrate times ``increase`` (1.15), up to ``max_bps``; once a queue came at a bitrate (the
  link's capacity, found; a loss burst is none), up to ``probe_below`` (0.85) of it only, for
  ``ceiling_s`` (30 s), then up again as before (the capacity may have grown): a climb past
  the capacity is a queue, and a latency peak, each time, so once per ``ceiling_s`` at most.
  A REMB (the receiver's delay-based estimate) says how far down when congested (at most
  halved per step), never whether (aiortc's, on a jittery link, stays far below what the
  link carries), and never below ``delay_floor_bps``;
* **warm-up**: no decrease in the first ``warmup_s`` of reports (the connection's first
  key frame and set-up look like a queue);
* **silent** (no receiver report for ``silent_s``: a cut link): nothing changes; when the
  reports come back, a key frame (the viewer lost the picture), and no decrease for
  ``hold_s`` (the first reports count the cut's losses);
* **redundancy**: once the loss exceeds ``loss_redundant`` (1 %), every packet is sent twice,
  and three times once it exceeds ``2.5 loss_redundant`` (2.5 %)
  (:func:`~stereotrack.video.rtc_setup.duplicate_rtp`), the encoder then at a half or a third
  of the bitrate (the bitrate here is the link's). A frame is some ten packets: at 3 % loss
  with two copies about 1 % of the frames still lose a packet and wait a round trip for its
  retransmission (the frames after it too), with three 0.03 %. It stays on (the loss it hides
  is the link's still); one copy less only when congested at the lowest bitrate on the
  smallest rung, before the frame rate, and never below what the receiver report's loss asks
  for (a copy dropped there broke frames on the 3 % link, more "frames unshown", the copy back
  at the next report: at 2 Mbit/s the copies went 3, 2, 3 ..., each change a key frame, the
  picture at 16 fps);
* the picture size follows the encoder's bitrate (bits per pixel ``bpp = bitrate / (w h fps)``): one
  rung of ``scales`` down when ``bpp < bpp_low``, one up when the rung above would have
  ``bpp > bpp_high``; the frame rate is halved (to ``min_fps``) only at ``min_bps`` on the
  smallest rung and still congested, and restored once clean;
* **the machine's share**: the video process's CPU time over the wall time (``cpu_share``, 1.0 =
  one core), of which the capture thread's (``encode_share``: the picture and its encoding)
  grows with the picture's pixels and the rest (RTP, encryption: per packet) does not; over
  ``cpu_high`` in two updates running (one is a stall), one rung down, whatever the link
  affords, and no rung up for ``ceiling_s`` after; a rung up only when the share predicted for
  it (the rest, plus the capture's scaled by the pixels) stays under ``cpu_high``. Not in
  the first ``warmup_s`` (the connection's set-up is no steady cost). On the cell PC the
  video must never take the control loops' core (a 2-core PC: the RSI answers, the
  controllers, the rendering all share it).

The encoder reopens (a key frame) on each change, so a bitrate change smaller than
``min_change`` of the current one is not made. Pure: no clock of its own, no sockets.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

__all__ = ["RateDecision", "VideoFeedback", "VideoRateControl"]


@dataclass(frozen=True)
class VideoFeedback:
    """What came back from the viewers since the last update (the worst viewer's)."""

    t_s: float
    loss: float | None = None
    """Fraction of RTP packets lost (the receiver report's), None: no report."""
    rtt_s: float | None = None
    latency_s: float | None = None
    """Glass-to-glass latency of the frames presented lately (median), None: no report."""
    remb_bps: float | None = None
    t_report_s: float | None = None
    """When the last receiver report came."""
    cpu_share: float | None = None
    """The video process's CPU time over the wall time since the last update (1.0: one core),
    None: not measured."""
    frame_loss: float | None = None
    """The share of the frames sent lately that no viewer presented (None: not known)."""
    encode_share: float | None = None
    """The part of it that grows with the pixels (the capture thread's: the picture and its
    encoding; None: all of it)."""


@dataclass(frozen=True)
class RateDecision:
    bitrate_bps: float
    """The encoder's."""
    scale: float
    """The picture's size relative to the source's (both sides)."""
    fps_divisor: int
    """Send every n-th frame."""
    key_frame: bool
    """The viewers need one now (reports back after a silence)."""
    redundancy: int = 1
    """Copies of each packet (1 to 3)."""


class VideoRateControl:
    """Module docstring. Args: size_px: the full picture's (width, height), all eyes side by
    side; fps: the source's rate."""

    def __init__(self, size_px: tuple[int, int], fps: float, *, start_bps: float = 4e6,
                 min_bps: float = 300e3, max_bps: float = 6e6,
                 scales: tuple[float, ...] = (1.0, 0.75, 0.5, 0.375, 0.25),
                 queue_s: float = 0.12, loss_high: float = 0.12, loss_low: float = 0.06,
                 decrease: float = 0.7, increase: float = 1.15, hold_s: float = 1.5,
                 clean_s: float = 3.0, silent_s: float = 1.0, bpp_low: float = 0.045,
                 bpp_high: float = 0.09, min_fps: float = 10.0, min_change: float = 0.08,
                 loss_redundant: float | None = 0.01, delay_floor_bps: float = 1e6,
                 warmup_s: float = 3.0, cpu_high: float = 0.6, probe_below: float = 0.85,
                 ceiling_s: float = 30.0) -> None:
        self.size_px = (int(size_px[0]), int(size_px[1]))
        self.fps = float(fps)
        self.min_bps, self.max_bps = float(min_bps), float(max_bps)
        self.bitrate_bps = min(max(float(start_bps), self.min_bps), self.max_bps)
        self.scales = scales
        self.rung = 0
        self.fps_divisor = 1
        self.queue_s, self.loss_high, self.loss_low = queue_s, loss_high, loss_low
        self.decrease, self.increase = decrease, increase
        self.hold_s, self.clean_s, self.silent_s = hold_s, clean_s, silent_s
        self.bpp_low, self.bpp_high = bpp_low, bpp_high
        self.min_fps, self.min_change = min_fps, min_change
        self.loss_redundant = loss_redundant
        self.delay_floor_bps = float(delay_floor_bps)
        self.warmup_s = float(warmup_s)
        self.cpu_high = float(cpu_high)
        self.probe_below = float(probe_below)
        self.ceiling_s = float(ceiling_s)
        self.ceiling_bps: float | None = None
        """The bitrate the last queue came at (None: none lately)."""
        self._t_ceiling = -math.inf
        self._queue_episode = False
        self._cpu: tuple[float, float, int] | None = None
        """(share, the encoder's share, the rung they were measured on), the latest."""
        self._t_cpu_first: float | None = None
        self._cpu_hold_until = -math.inf
        self._now = -math.inf
        self._cpu_over_before = False
        self._rung_seen = -1
        self.redundancy = 1
        """Copies of each packet sent (1 to 3: a lossy link, module docstring)."""
        self.rtt_min_s = math.inf
        self.latency_min_s = math.inf
        self.changes = 0
        self.last_feedback: VideoFeedback | None = None
        self.history: deque[tuple[float, float, int, str]] = deque(maxlen=50)
        """The bitrate's changes: (t_s, bitrate_bps, rung, why)."""
        self._t_changed = -math.inf
        self._t_clean_since: float | None = None
        self._silent = False
        self._queued_before = False
        self._t_back_s = -math.inf
        self._t_first_s: float | None = None
        for rung in range(len(scales)):  # start on the rung the start bitrate affords
            self.rung = rung
            if self._bpp(rung) >= self.bpp_low:
                break

    def _bpp(self, rung: int) -> float:
        w, h = self.size_px
        s = self.scales[rung]
        return self.encoder_bps / (w * h * s * s * self.fps / self.fps_divisor)

    @property
    def encoder_bps(self) -> float:
        """The encoder's bitrate: the link's over the redundancy."""
        return self.bitrate_bps / self.redundancy

    def output_size_px(self) -> tuple[int, int]:
        """The encoder's size on the current rung (even)."""
        s = self.scales[self.rung]
        w, h = self.size_px
        return max(16, int(w * s) // 4 * 4), max(16, int(h * s) // 4 * 4)

    def decision(self, key_frame: bool = False) -> RateDecision:
        return RateDecision(self.encoder_bps, self.scales[self.rung], self.fps_divisor,
                            key_frame, self.redundancy)

    def queueing_s(self, fb: VideoFeedback) -> float | None:
        """The delay over its minimum seen (round trip, or latency), None: no figure."""
        out = []
        if fb.rtt_s is not None and math.isfinite(fb.rtt_s) and fb.rtt_s > 0:
            self.rtt_min_s = min(self.rtt_min_s, fb.rtt_s)
            out.append(fb.rtt_s - self.rtt_min_s)
        if fb.latency_s is not None and math.isfinite(fb.latency_s):
            self.latency_min_s = min(self.latency_min_s, fb.latency_s)
            out.append(fb.latency_s - self.latency_min_s)
        return max(out) if out else None

    def update(self, fb: VideoFeedback) -> RateDecision:
        """One step (module docstring)."""
        d = self._update(fb)
        self._rung_seen = self.rung
        return d

    def _update(self, fb: VideoFeedback) -> RateDecision:
        t = self._now = fb.t_s
        if fb.t_report_s is None or t - fb.t_report_s > self.silent_s:
            self._silent = fb.t_report_s is not None
            self._t_clean_since = None
            return self.decision()
        key = self._silent
        self._silent = False
        if key:
            self._t_back_s = t
        if self._cpu_step(fb):
            return self.decision()
        q = self.queueing_s(fb)
        random_loss = fb.loss or 0.0
        want = 1 if self.loss_redundant is None else (
            3 if random_loss > 2.5 * self.loss_redundant else
            2 if random_loss > self.loss_redundant else 1)
        # the frames that did not arrive: the copies hide a full link's drops from the
        # receiver's report; a congestion, never a reason for more copies
        frame_loss = fb.frame_loss if t - self._t_back_s >= 3.0 else None  # not the cut's
        loss = max(random_loss, frame_loss or 0.0)
        if want > self.redundancy:
            self.redundancy = want
            self.changes += 1
            self._resize()
        queued = q is not None and q > self.queue_s
        if self._t_first_s is None:
            self._t_first_s = t
        congested = (loss > self.loss_high or (queued and self._queued_before)) and (
            t - self._t_back_s >= self.hold_s) and t - self._t_first_s >= self.warmup_s
        a_queue = congested and queued and self._queued_before and loss <= self.loss_high
        self._queued_before = queued
        clean = loss < self.loss_low and (q is None or q < self.queue_s / 2)
        why = (f"loss {loss:.0%} ({'frames unshown' if loss > random_loss else 'report'})"
               if loss > self.loss_high else
               f"queue {1e3 * (q or 0.0):.0f} ms" if congested else "clean")
        target = self.bitrate_bps
        if congested:
            self._t_clean_since = None
            if t - self._t_changed >= self.hold_s:
                floor = target <= self.min_bps * 1.01 and self.rung == len(self.scales) - 1
                if floor and self.redundancy > max(1, want):  # copies the loss needs stay
                    self.redundancy -= 1
                    self._t_changed = t
                    self.changes += 1
                elif floor and self.min_fps * self.fps_divisor * 2 <= self.fps:
                    self.fps_divisor *= 2
                    self._t_changed = t
                    self.changes += 1
                lowest = self.min_bps if loss > self.loss_high else max(
                    self.min_bps, min(self.delay_floor_bps, target))
                if a_queue and not self._queue_episode:  # the link's capacity: where the
                    self.ceiling_bps, self._t_ceiling = target, t  # queue began (not a loss's)
                self._queue_episode = self._queue_episode or a_queue
                target = max(target * self.decrease, lowest)
        elif clean:
            self._queue_episode = False
            if self._t_clean_since is None:
                self._t_clean_since = t
            elif t - self._t_clean_since >= self.clean_s and t - self._t_changed >= self.hold_s:
                if self.fps_divisor > 1:
                    self.fps_divisor //= 2
                    self._t_changed = t
                    self.changes += 1
                else:
                    target = self._increased(target, t)
                self._t_clean_since = t
        else:
            self._t_clean_since = None
        if congested and fb.remb_bps is not None and fb.remb_bps > 0 and target < self.bitrate_bps:
            # how far down: the receiver's estimate, if lower (delay-based: not below the floor)
            capped = min(target, max(fb.remb_bps, self.delay_floor_bps,
                                     self.bitrate_bps * 0.5))  # at most halved per step
            why = why if capped == target else f"{why}, REMB {fb.remb_bps / 1e6:.2f} Mbit/s"
            target = capped
        self.last_feedback = fb
        target = min(max(target, self.min_bps), self.max_bps)
        if abs(target - self.bitrate_bps) > self.min_change * self.bitrate_bps:
            self.bitrate_bps = target
            self._t_changed = t
            self.changes += 1
            self._resize()
            self.history.append((round(t, 2), round(target), self.rung, why))
        elif (clean and self.rung > 0 and t - self._t_changed >= self.clean_s
              and self._bpp(self.rung - 1) > self.bpp_high and self.cpu_affords(self.rung - 1)):
            self.rung -= 1  # the bitrate at its top (or still): the size up once it is affordable
            self._t_changed = t
            self.changes += 1
            self.history.append((round(t, 2), round(self.bitrate_bps), self.rung, "size up"))
        return self.decision(key)

    def _increased(self, target: float, t: float) -> float:
        """The clean link's next bitrate: ``increase`` up to ``max_bps``, and once a queue came
        at a bitrate, to ``probe_below`` of it only, until ``ceiling_s`` has passed (module
        docstring)."""
        c = self.ceiling_bps
        if c is not None and t - self._t_ceiling > self.ceiling_s:
            c = self.ceiling_bps = None
        up = target * self.increase
        return up if c is None else max(target, min(up, self.probe_below * c))

    def cpu_affords(self, rung: int) -> bool:
        """The share predicted on ``rung`` (module docstring) is under ``cpu_high`` (True
        before any measurement)."""
        if self._now < self._cpu_hold_until:
            return False
        if self._cpu is None:
            return True
        share, encode, measured_on = self._cpu
        ratio = (self.scales[rung] / self.scales[measured_on]) ** 2
        return (share - encode) + encode * ratio <= self.cpu_high

    def _cpu_step(self, fb: VideoFeedback) -> bool:
        """The machine's share (module docstring): True when it took a rung down now."""
        share = fb.cpu_share
        if share is None or not math.isfinite(share) or share < 0:
            return False
        if self._t_cpu_first is None:
            self._t_cpu_first = fb.t_s
        if self._rung_seen != self.rung or fb.t_s - self._t_cpu_first < self.warmup_s:
            self._cpu_over_before = False  # measured across a change of size, or the set-up
            return False
        encode = fb.encode_share
        encode = share if encode is None or not math.isfinite(encode) else min(share, encode)
        self._cpu = (float(share), float(max(0.0, encode)), self.rung)
        over = share > self.cpu_high
        down = (over and self._cpu_over_before and self.rung < len(self.scales) - 1
                and encode > 0.0)
        self._cpu_over_before = over and not down
        if down:
            self.rung += 1
            self._t_changed = fb.t_s
            self._cpu_hold_until = fb.t_s + self.ceiling_s
            self.changes += 1
            self.history.append((round(fb.t_s, 2), round(self.bitrate_bps), self.rung,
                                 f"cpu {share:.0%}"))
        return down

    def _resize(self) -> None:
        if self._bpp(self.rung) < self.bpp_low and self.rung < len(self.scales) - 1:
            self.rung += 1
        elif (self.rung > 0 and self._bpp(self.rung - 1) > self.bpp_high
              and self.cpu_affords(self.rung - 1)):
            self.rung -= 1
