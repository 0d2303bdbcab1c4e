"""The operator's station: sends the set-points, receives the cell's status, state and image,
and says when the cell did not follow its command, and why.

Set-points go out at ``rate_hz`` (50 Hz) from ``command(t_s) -> (v_world_m_s, enabled)`` (a
script, the browser page's gamepad or keyboard), each with its sequence number, the station's
send time and what the station sees of the cell's messages (its transit minimum B, the image
rate, loss and age: the cell adapts its image to them).

From the cell's status the station estimates, with the cell's transit minimum A that comes along
(:mod:`stereotrack.remote.clock`), the clock offset (station - cell = (B - A) / 2) and the
one-way delay, and so on its own clock:

    command latency = t_applied (cell) + offset - t_sent(applied_seq)
    image age       = t_received - (t_capture (cell) + offset)

:meth:`Station.alert` is the line the page shows prominently (None when all is well).
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from typing import Any, NamedTuple

import numpy as np

from stereotrack.remote.clock import ClockOffsetEstimator
from stereotrack.remote.codec import (
    DROP_KINDS,
    CellState,
    CellStatus,
    ImageFrame,
    MessageDroppedError,
    SetPoint,
    StationView,
    decode,
    encode_compact,
)
from stereotrack.remote.keys import link_keys
from stereotrack.remote.session import best_effort_publisher

__all__ = ["ImageArrival", "Station"]

log = logging.getLogger(__name__)

_SILENT_S = 1.0
_IMAGE_WINDOW_S = 5.0
"""The image loss is counted over this (a few frames a second: a short window is noise)."""


class ImageArrival(NamedTuple):
    seq: int
    t_receive_s: float
    t_capture_s: float
    """On the cell's clock."""
    size_bytes: int


class Station:
    """Args:
        session: the Zenoh session (connected towards the cell).
        cell_name: the cell's name (its key expressions).
        command: ``command(t_s) -> (v (3,), enabled)``, t on the station's clock since start.
        rate_hz: set-points per second.
        clock_offset_s: added to the station's clock (a test of a station clock that is off).
        rt_priority: the sending thread runs SCHED_FIFO at this where permitted.
        sdp_filter: the video's offers and answers rewritten (the demo's media relay).
    """

    def __init__(self, session: Any, cell_name: str, command: Any, *, rate_hz: float = 50.0,
                 clock_offset_s: float = 0.0, keep: int = 100_000,
                 rt_priority: int | None = None, sdp_filter: Any = None) -> None:
        self.rt_priority = rt_priority
        self.session = session
        self.cell_name = cell_name
        self.keys = link_keys(cell_name)
        self.command = command
        self.period_s = 1.0 / float(rate_hz)
        self.clock_offset_s = float(clock_offset_s)
        self.keep = int(keep)
        self.estimator = ClockOffsetEstimator()
        self.dropped = dict.fromkeys(DROP_KINDS, 0)
        self.sent: dict[int, float] = {}
        """Send time of each set-point (the newest ``keep``)."""
        self.images: deque[ImageArrival] = deque(maxlen=keep)
        self.latencies_ms: deque[float] = deque(maxlen=keep)
        self.status: CellStatus | None = None
        self.t_status_s: float | None = None
        self.state: CellState | None = None
        self.jpeg: bytes | None = None
        self.last_command: tuple[tuple[float, float, float], bool] = ((0.0, 0.0, 0.0), False)
        self.t_enabled_s: float | None = None
        """When the operator last pressed the enabling button (station clock)."""
        self.t_start_s = self.now()
        self._seq = 0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._last_image_seq: int | None = None
        self._image_losses: deque[tuple[float, int]] = deque(maxlen=1000)
        self._view_cached = StationView()
        self._latency_seq = 0
        from stereotrack.remote.station_video import StationVideo

        self.video = StationVideo(session, self.keys, cell_name, self._offset, clock=self.now,
                                  sdp_filter=sdp_filter)
        """The video's signalling (:mod:`stereotrack.remote.station_video`)."""
        self._pub = best_effort_publisher(session, self.keys.setpoint)
        self._subs = [session.declare_subscriber(key, lambda s, k=kind: self.receive(
            k, s.payload.to_bytes())) for kind, key in (("status", self.keys.status),
                                                       ("state", self.keys.state),
                                                       ("image", self.keys.image))]

    def now(self) -> float:
        """The station's clock (s)."""
        return time.perf_counter() + self.clock_offset_s

    # -- sending -----------------------------------------------------------------------------
    def start(self) -> Station:
        self.t_start_s = self.now()
        self._thread = threading.Thread(target=self._send_loop, name="station-setpoints",
                                        daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self.video.close()
        for x in (self._pub, *self._subs):
            try:
                x.undeclare()
            except Exception as exc:  # noqa: BLE001 (zenoh's ZError on a closed session)
                log.debug("undeclare: %s", exc)

    def __enter__(self) -> Station:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def view(self) -> StationView:
        """What the station sees of the cell's messages (sent in each set-point)."""
        now = self.now()
        with self._lock:
            recent = [a for a in self.images if a.t_receive_s > now - 2.0]
            lost = sum(n for t, n in self._image_losses if t > now - _IMAGE_WINDOW_S)
            over = [a for a in self.images if a.t_receive_s > now - _IMAGE_WINDOW_S]
            ages = [self._image_age_ms(a) for a in recent[-5:]]
        fps = len(recent) / 2.0
        got = len(over)
        loss = lost / (lost + got) if lost + got else 0.0
        ages = [a for a in ages if a is not None]
        return StationView(self.estimator.transit_min_s, fps, min(1.0, loss),
                           float(np.median(ages)) if ages else None)

    def put_raw(self, payload: bytes) -> None:
        """Bytes on the set-point key through the station's own publisher, which the cell's
        subscriber has matched (a test's malformed and foreign set-points: a publisher declared
        just before may not be matched yet, and Zenoh sends its messages nowhere)."""
        self._pub.put(payload)

    def send(self, v_world_m_s: Any, enabled: bool) -> int:
        """One set-point now; returns its sequence number."""
        self._seq += 1
        v = tuple(float(x) for x in np.asarray(v_world_m_s, dtype=float).reshape(3))
        t = self.now()
        sp = SetPoint(self.cell_name, self._seq, t, v, bool(enabled), self._view_cached)
        self._pub.put(encode_compact(sp))
        self.sent[self._seq] = t
        if len(self.sent) > self.keep:
            self.sent.pop(next(iter(self.sent)))
        if enabled and not self.last_command[1]:
            self.t_enabled_s = t
        self.last_command = (v, bool(enabled))
        return self._seq

    def _send_loop(self) -> None:
        from stereotrack.rsi.timing.realtime import realtime_priority

        with realtime_priority(self.rt_priority):
            self._send_paced()

    def _send_paced(self) -> None:
        t_next = time.perf_counter()
        k = 0
        while not self._stop.is_set():
            if k % 25 == 0:  # the view twice a second (the image stats span 2 s)
                self._view_cached = self.view()
            try:
                v, enabled = self.command(self.now() - self.t_start_s)
                if not np.all(np.isfinite(np.asarray(v, dtype=float))):
                    v, enabled = (0.0, 0.0, 0.0), False
                self.send(v, enabled)
            except Exception as exc:  # noqa: BLE001 (an input failure: send nothing, say it)
                log.warning("station: no set-point sent: %s", exc)
            k += 1
            t_next += self.period_s
            self._stop.wait(max(0.0, t_next - time.perf_counter()))

    # -- receiving ---------------------------------------------------------------------------
    def receive(self, kind: str, payload: bytes) -> str | None:
        """One message from the cell; the drop kind or None."""
        t = self.now()
        try:
            msg = decode(kind, payload, self.cell_name)
        except MessageDroppedError as exc:
            with self._lock:
                self.dropped[exc.kind] += 1
            return exc.kind
        with self._lock:
            self.estimator.add(msg.t_send_s, t)
            if isinstance(msg, CellStatus):
                if self.status is not None and msg.seq <= self.status.seq:
                    self.dropped["out_of_sequence"] += 1
                    return "out_of_sequence"
                self.status, self.t_status_s = msg, t
                self.estimator.set_reverse(msg.link.setpoint_transit_min_s)
                self._latency(msg)
            elif isinstance(msg, CellState):
                if self.state is not None and msg.seq <= self.state.seq:
                    self.dropped["out_of_sequence"] += 1
                    return "out_of_sequence"
                self.state = msg
            elif isinstance(msg, ImageFrame):
                last = self._last_image_seq
                if last is not None and msg.seq <= last:
                    self.dropped["out_of_sequence"] += 1
                    return "out_of_sequence"
                if last is not None and msg.seq - last > 1:
                    self._image_losses.append((t, msg.seq - last - 1))
                self._last_image_seq = msg.seq
                self.jpeg = msg.jpeg
                self.images.append(ImageArrival(msg.seq, t, msg.t_capture_s, len(msg.jpeg)))
        return None

    def _offset(self) -> float:
        """Station clock - cell clock (estimate; 0 before any message)."""
        c = self.estimator.offset_s
        return 0.0 if c is None else c

    def _latency(self, st: CellStatus) -> None:
        seq = st.applied_seq
        if seq is None or st.t_applied_s is None or seq <= self._latency_seq:
            return
        t_sent = self.sent.get(seq)
        if t_sent is not None:
            self.latencies_ms.append(1e3 * (st.t_applied_s + self._offset() - t_sent))
        self._latency_seq = seq

    def _image_age_ms(self, a: ImageArrival) -> float | None:
        return 1e3 * (a.t_receive_s - (a.t_capture_s + self._offset()))

    # -- what the page shows -----------------------------------------------------------------
    def alert(self) -> str | None:
        """Why the cell does not do what the operator commands now (None: it does)."""
        now = self.now()
        with self._lock:
            st, t_st = self.status, self.t_status_s
        if st is None or t_st is None:
            return "no news from the cell yet"
        if now - t_st > _SILENT_S:
            return f"no news from the cell for {now - t_st:.1f} s: the link is down?"
        if st.faults:
            return "fault: " + "; ".join(st.faults)
        v, enabled = self.last_command
        # a press takes a round trip (and the status period) to show: no alert before that
        d = self.estimator.one_way_delay_s or 0.0
        settled = self.t_enabled_s is None or now - self.t_enabled_s > 2 * d + 0.3
        if st.mode == "stopped" and enabled and settled:
            return f"the leader is held: {st.stop_reason or 'stopped'}"
        age = None if st.video is None else st.video.camera_age_s
        if age is not None and age > _SILENT_S:
            return f"the camera has sent no picture for {age:.1f} s (the follower points on)"
        return None

    def video_figures(self) -> dict[str, Any] | None:
        """The video as the cell reports it (None: no video), ``stale`` when the cell's
        news or the camera's pictures stopped."""
        with self._lock:
            st, t_st = self.status, self.t_status_s
        if st is None or st.video is None or t_st is None:
            return None
        v = st.video
        age = v.camera_age_s
        return {"fps": v.fps, "latency_ms": v.latency_ms, "size_px": list(v.size_px),
                "eyes": v.eyes, "bitrate_mbit_s": v.bitrate_bps / 1e6, "viewers": v.viewers,
                "camera_age_s": age,
                "stale": self.now() - t_st > _SILENT_S or (age is not None and age > _SILENT_S)}

    def figures(self) -> dict[str, Any]:
        """The live figures (for the page and the log)."""
        with self._lock:
            st = self.status
            lat = list(self.latencies_ms)[-50:]
        view = self.view()
        return {
            "t_s": self.now() - self.t_start_s,
            "alert": self.alert(),
            "mode": None if st is None else st.mode,
            "stop_reason": None if st is None else st.stop_reason,
            "pointing_error_deg": None if st is None else st.pointing_error_deg,
            "clamps": None if st is None else st.clamps,
            "faults": [] if st is None else list(st.faults),
            "stops": None if st is None else st.stops,
            "one_way_delay_ms": None if self.estimator.one_way_delay_s is None
            else 1e3 * self.estimator.one_way_delay_s,
            "clock_offset_s": self.estimator.offset_s,
            "command_latency_ms": float(np.median(lat)) if lat else None,
            "setpoint_loss": None if st is None else st.link.setpoint_loss,
            "image_fps": view.image_fps, "image_loss": view.image_loss,
            "image_age_ms": view.image_age_ms,
            "image_size": None if st is None else [st.image.width_px, st.image.height_px],
            "dropped_at_cell": None if st is None else st.link.dropped,
            "dropped_at_station": dict(self.dropped),
            "video": self.video_figures(),
            "command": {"v_world_m_s": list(self.last_command[0]),
                        "enabled": self.last_command[1]},
        }
