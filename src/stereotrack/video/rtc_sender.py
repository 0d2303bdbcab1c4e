"""The cell's video sender: frames from a camera source, encoded once (H.264, both eyes side by
side in one picture, in lockstep), sent to each viewer over WebRTC (aiortc: ICE, DTLS-SRTP,
RTP with NACK retransmission), the bitrate, size and rate adapted to what comes back.

    CameraSource --read--> capture thread --H264Encoder--> each viewer's PreEncodedTrack
                                                            --aiortc (asyncio thread)--> viewer

* :meth:`VideoSender.answer`: a viewer's SDP offer (it came over the authenticated link) to
  the cell's answer (a :class:`concurrent.futures.Future`); the viewer is known by its ``vid``.
  The answer's DTLS fingerprint is the cell's certificate's; aiortc checks the viewer's DTLS
  certificate against the offer's fingerprint and sends no media otherwise.
* Key frames: the first for each viewer, on a viewer's PLI or FIR, when its receiver reports
  come back after a silence (a cut link), every ``keyint_s``, and instead of retransmitting
  when a NACK asks for more than ``NACK_BURST`` packets (after a cut: the retransmissions
  would fill the link ahead of the new picture, which a key frame restores at once).
* :meth:`VideoSender.presented`: the frames a viewer presented (RTP timestamp, presentation
  time on the cell's clock): their glass-to-glass latency, ``t_presented - t_capture`` with
  ``t_capture = pts / 90 kHz``, ``pts = rtp - rtp_origin (mod 2**32)`` unwrapped to the
  capture nearest before now; the rate control reads it too.
* ``recording`` (None: none): a :class:`~stereotrack.recording.video_recording.VideoRecording`
  that gets every frame the camera gives (watched or not) and every presented-frame report
  (:mod:`stereotrack.video.recorded_video`).
* :meth:`VideoSender.figures`: the sender's figures (rate, size, latency, the camera's state:
  ``camera_age_s`` since its last frame), for the cell's status.

Thread-safe: the capture thread and the asyncio thread share only a lock-guarded state.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import contextlib
import logging
import threading
import time
from collections import deque
from typing import Any

import numpy as np

from stereotrack.video.encoder import H264Encoder
from stereotrack.video.frame_loss import unpresented_share
from stereotrack.video.rate_control import VideoFeedback, VideoRateControl
from stereotrack.video.rtc_setup import (
    aiortc_module,
    allow_loopback,
    duplicate_rtp,
    h264_preferences,
    observe_rtcp,
    rtc_configuration,
)
from stereotrack.video.rtc_track import make_track

__all__ = ["VideoSender", "capture_time_s"]

log = logging.getLogger(__name__)

_WRAP_S = 2**32 / 90000.0
NACK_BURST = 32
SILENT_S = 2.0
"""No receiver report for this long: the viewer was cut off."""


def capture_time_s(rtp: int, rtp_origin: int, now_s: float) -> float:
    """The capture time of the frame with RTP timestamp ``rtp`` (module docstring): the
    ``pts / 90 kHz`` of the 2**32 wrap nearest before ``now_s``."""
    t = ((int(rtp) - int(rtp_origin)) % 2**32) / 90000.0
    k = np.floor((now_s - t) / _WRAP_S + 0.5)
    return float(t + k * _WRAP_S)


class _Viewer:
    def __init__(self, vid: str, pc: Any, track: Any) -> None:
        self.vid, self.pc, self.track = vid, pc, track
        self.sender: Any = None
        self.key_wanted = True
        self.t_report_s: float | None = None
        self.silent = False
        self.remb_bps: float | None = None
        self.loss: float | None = None
        self.rtt_s: float | None = None
        self.plis = 0
        self.nacks = 0
        self.nack_bursts = 0
        self.latencies: deque[tuple[float, float]] = deque(maxlen=600)
        self.presented = 0
        self.reported_rtp: deque[int] = deque(maxlen=600)
        """The RTP timestamps of the frames reported lately (a frame comes in several reports:
        :mod:`stereotrack.remote.station_video`; counted once)."""
        self._reported_set: set[int] = set()

    def first_report(self, rtp: int) -> bool:
        """True the first time the frame ``rtp`` is reported (among the latest 600)."""
        if rtp in self._reported_set:
            return False
        if len(self.reported_rtp) == self.reported_rtp.maxlen:
            self._reported_set.discard(self.reported_rtp[0])
        self.reported_rtp.append(rtp)
        self._reported_set.add(rtp)
        return True

    def on_rtcp(self, packet: Any) -> bool:
        """Note what came back; True: keep the packet from aiortc (a NACK burst)."""
        from aiortc.rtp import RtcpPsfbPacket, RtcpRrPacket, RtcpRtpfbPacket, unpack_remb_fci

        now = time.perf_counter()
        if isinstance(packet, RtcpRrPacket):
            # back after a silence (aiortc reports every 0.5-1.5 s): the picture is lost there
            if self.t_report_s is not None and now - self.t_report_s > SILENT_S:
                self.key_wanted = True
            self.t_report_s = now
        elif isinstance(packet, RtcpPsfbPacket) and packet.fmt in (1, 4):  # PLI, FIR
            self.plis += 1
            self.key_wanted = True
        elif isinstance(packet, RtcpPsfbPacket) and packet.fmt == 15:
            with contextlib.suppress(ValueError):
                self.remb_bps = float(unpack_remb_fci(packet.fci)[0])
        elif isinstance(packet, RtcpRtpfbPacket) and packet.fmt == 1:
            self.nacks += 1
            if len(packet.lost) > NACK_BURST:
                self.nack_bursts += 1
                self.key_wanted = True
                return True
        return False


class VideoSender:
    """Module docstring. Args: source: a :class:`~stereotrack.video.source.CameraSource`
    (closed with the sender); start_bps/max_bps: the encoder's start and highest bitrate;
    loopback: 127.0.0.1 among the ICE candidates (the demo, tests); max_viewers: more are
    refused (each costs the sender's CPU)."""

    def __init__(self, source: Any, *, start_bps: float = 4e6, max_bps: float = 6e6,
                 keyint_s: float = 2.0, loopback: bool = False, max_viewers: int = 4) -> None:
        aiortc_module()
        if loopback:
            allow_loopback()
        self.source = source
        w, h = source.size_px
        self.eyes = int(source.eyes)
        self.fps = float(source.fps)
        self.control = VideoRateControl((w * self.eyes, h), self.fps, start_bps=start_bps,
                                        max_bps=max_bps, silent_s=SILENT_S)
        self.encoder = H264Encoder(self.control.output_size_px(), self.fps,
                                   self.control.bitrate_bps, keyint_s=keyint_s)
        self.max_viewers = int(max_viewers)
        self.viewers: dict[str, _Viewer] = {}
        self._every_viewer: list[_Viewer] = []
        self.frames_in = 0
        self.frames_encoded = 0
        self.source_skipped = 0
        self.skipped_seqs: set[int] = set()
        self.encode_cpu_s = 0.0
        self.capture_cpu_s = 0.0
        """The capture thread's CPU time (reading the source, encoding)."""
        self.loop_cpu_s = 0.0
        self.recording: Any = None
        """The video recording (module docstring), None: none."""
        self._sent_capture: deque[float] = deque(maxlen=512)
        """The capture times of the frames sent lately (the frame loss's)."""
        self._seq_at: deque[tuple[float, int]] = deque(maxlen=512)
        """(capture time, frame number) of the latest frames: a presented frame's number."""
        self.cpu_share: float | None = None
        """This process's CPU time over the wall time between the last two control steps
        (1.0: one core; the rate control's machine share)."""
        self._cpu_mark: tuple[float, float, float] | None = None
        """The asyncio thread's CPU time (aiortc: packing, SRTP, RTCP, ICE)."""
        self.t_last_frame_s: float | None = None
        self._sent_times: deque[tuple[float, int]] = deque(maxlen=1000)
        self.key_gap_s = 0.5
        self._t_key_s = -1e9
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._loop = asyncio.new_event_loop()
        self._threads: list[threading.Thread] = []

    # -- life cycle --------------------------------------------------------------------------
    def start(self) -> VideoSender:
        for name, target in (("loop", self._loop.run_forever), ("capture", self._capture)):
            th = threading.Thread(target=target, name=f"video-{name}", daemon=True)
            th.start()
            self._threads.append(th)
        asyncio.run_coroutine_threadsafe(self._control_loop(), self._loop)
        return self

    def close(self) -> None:
        self._stop.set()
        if self._loop.is_running():
            fut = asyncio.run_coroutine_threadsafe(self._close_all(), self._loop)
            try:
                fut.result(timeout=5.0)
            except (concurrent.futures.TimeoutError, RuntimeError) as exc:
                log.warning("video: viewers not closed cleanly: %s", exc)
            self._loop.call_soon_threadsafe(self._loop.stop)
        for th in self._threads:
            th.join(timeout=3.0)
        self.source.close()

    async def _close_all(self) -> None:
        for v in list(self.viewers.values()):
            await v.pc.close()
        self.viewers.clear()
        me = asyncio.current_task()
        for task in asyncio.all_tasks():
            if task is not me:
                task.cancel()

    def __enter__(self) -> VideoSender:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- viewers -----------------------------------------------------------------------------
    def answer(self, vid: str, sdp: str, sdp_type: str = "offer") -> concurrent.futures.Future:
        """The answer ``(sdp, "answer")`` to a viewer's offer, as a future (an exception in
        it: the offer refused)."""
        return asyncio.run_coroutine_threadsafe(self._answer(vid, sdp, sdp_type), self._loop)

    async def _answer(self, vid: str, sdp: str, sdp_type: str) -> tuple[str, str]:
        from aiortc import RTCPeerConnection, RTCSessionDescription

        if sdp_type != "offer":
            raise ValueError(f"expected an SDP offer, got {sdp_type!r}")
        old = self.viewers.pop(vid, None)
        if old is not None:
            await old.pc.close()
        if len(self.viewers) >= self.max_viewers:
            raise ValueError(f"{len(self.viewers)} viewers already (at most {self.max_viewers})")
        pc = RTCPeerConnection(rtc_configuration())
        try:
            # made before the offer is read, so that the offer's video takes it (H.264 only)
            transceiver = pc.addTransceiver("video", direction="sendonly")
            h264_preferences(transceiver)
            await pc.setRemoteDescription(RTCSessionDescription(sdp=sdp, type="offer"))
            if transceiver.mid is None or not transceiver._codecs:
                raise ValueError("the offer has no H.264 video (packetization mode 1)")
            track = make_track(self._loop)
            viewer = _Viewer(vid, pc, track)
            sender = pc.addTrack(track)
            track.sender = viewer.sender = sender
            observe_rtcp(sender, viewer.on_rtcp)
            await pc.setLocalDescription(await pc.createAnswer())
            duplicate_rtp(sender.transport, lambda: self.control.redundancy)
        except Exception:
            await pc.close()
            raise

        @pc.on("connectionstatechange")
        async def _state() -> None:
            log.info("video: viewer %s %s", vid, pc.connectionState)
            if pc.connectionState in ("failed", "closed") and self.viewers.get(vid) is viewer:
                self.viewers.pop(vid, None)
                await pc.close()

        self.viewers[vid] = viewer
        self._every_viewer.append(viewer)
        return pc.localDescription.sdp, pc.localDescription.type

    def request_key_frame(self) -> None:
        """Every viewer gets a key frame next (the link came back)."""
        with self._lock:
            for v in self.viewers.values():
                v.key_wanted = True
        self._t_key_s = -1e9

    def presented(self, vid: str, frames: list[tuple[int, float]]) -> None:
        """A viewer presented these frames: ``(rtp_timestamp, t_presented_s)``, the time on
        the cell's clock (module docstring). Unknown viewers and frames before the RTP origin
        is known are ignored; a frame reported again (the station repeats each in its next
        reports: :mod:`stereotrack.remote.station_video`) counts once."""
        self._loop.call_soon_threadsafe(self._presented, vid, frames)

    def _presented(self, vid: str, frames: list[tuple[int, float]]) -> None:
        v = self.viewers.get(vid)
        origin = None if v is None else v.track.rtp_origin
        if v is None or origin is None:
            return
        now = time.perf_counter()
        rec = self.recording
        for rtp, t_presented in frames:
            if not v.first_report(int(rtp)):
                continue  # sent again in a later report
            t_cap = capture_time_s(rtp, origin, now)
            lat = t_presented - t_cap
            if -1.0 < lat < 30.0:
                v.latencies.append((t_presented, lat))
                v.presented += 1
                seq = self._seq_of(t_cap) if rec is not None else None
                if seq is not None:
                    rec.add_presented(seq, t_cap, t_presented, 1e3 * lat)

    def _seq_of(self, t_capture_s: float) -> int | None:
        """The number of the frame captured at ``t_capture_s`` (within one 90 kHz tick and a
        half), None: not among the latest."""
        for t, seq in reversed(list(self._seq_at)):  # a copy: the capture thread appends
            if abs(t - t_capture_s) <= 1.5 / 90000.0:
                return seq
        return None

    # -- the control loop (asyncio thread) ---------------------------------------------------
    async def _control_loop(self) -> None:
        while not self._stop.is_set():
            await asyncio.sleep(0.5)
            try:
                await self._control_step()
            except Exception as exc:  # noqa: BLE001 (a figure lost, never the loop)
                log.warning("video: rate control step failed: %s", exc)

    async def _control_step(self) -> None:
        self.loop_cpu_s = time.thread_time()
        now = time.perf_counter()
        cpu, enc = time.process_time(), self.capture_cpu_s  # capture + encode: per pixel
        encode_share = None
        if self._cpu_mark is not None and now > self._cpu_mark[0]:
            dt = now - self._cpu_mark[0]
            self.cpu_share = (cpu - self._cpu_mark[1]) / dt
            encode_share = (enc - self._cpu_mark[2]) / dt
        self._cpu_mark = (now, cpu, enc)
        worst: dict[str, Any] = {"loss": None, "rtt": None, "lat": None, "remb": None,
                                 "t_report": None}
        for v in list(self.viewers.values()):
            for s in (await v.sender.getStats()).values():
                if getattr(s, "type", "") == "remote-inbound-rtp":
                    v.loss, v.rtt_s = s.fractionLost, s.roundTripTime
            lat = [x for t, x in v.latencies if t > now - 1.0]
            figures = {"loss": v.loss, "rtt": v.rtt_s, "remb": v.remb_bps,
                       "lat": float(np.median(lat)) if lat else None, "t_report": v.t_report_s}
            for k, x in figures.items():
                if x is None:
                    continue
                if worst[k] is None:
                    worst[k] = x
                else:
                    worst[k] = min(worst[k], x) if k in ("remb", "t_report") else max(worst[k], x)
        if not self.viewers:
            return
        d = self.control.update(VideoFeedback(
            now, worst["loss"], worst["rtt"], worst["lat"], worst["remb"], worst["t_report"],
            cpu_share=self.cpu_share, encode_share=encode_share,
            frame_loss=self._frame_loss(now)))
        with self._lock:
            if d.key_frame:
                for v in self.viewers.values():
                    v.key_wanted = True

    def _frame_loss(self, now: float) -> float | None:
        """The worst viewer's share of the frames sent that it has not presented
        (:func:`~stereotrack.video.frame_loss.unpresented_share`)."""
        if not self.viewers:
            return None
        return unpresented_share(list(self._sent_capture), [
            [t - lat for t, lat in list(v.latencies)] for v in list(self.viewers.values())], now)

    # -- the capture thread ------------------------------------------------------------------
    def _capture(self) -> None:
        last_seq: int | None = None
        timeout = max(0.5, 3.0 / self.fps)
        while not self._stop.is_set():
            frame = self.source.read(timeout)
            if frame is None:
                continue
            self.t_last_frame_s = time.perf_counter()
            self.frames_in += 1
            if last_seq is not None and frame.seq > last_seq + 1:
                self.source_skipped += frame.seq - last_seq - 1
                for seq in range(last_seq + 1, min(frame.seq, last_seq + 1000)):
                    self._skip(seq)
            last_seq = frame.seq
            rec = self.recording
            if rec is not None:
                self._seq_at.append((frame.t_capture_s, frame.seq))
                rec.add(frame)  # queued: encoded on the recording's thread (never raises)
            self.capture_cpu_s = time.thread_time()
            viewers = list(self.viewers.values())
            if not viewers or self.frames_in % self.control.fps_divisor:
                self._skip(frame.seq)
                continue
            try:
                self._encode(frame, viewers)
            except Exception as exc:  # noqa: BLE001 (a frame lost, never the thread)
                log.warning("video: frame %d not sent: %s", frame.seq, exc)
                self._skip(frame.seq)

    def _skip(self, seq: int) -> None:
        if len(self.skipped_seqs) < 100_000:
            self.skipped_seqs.add(seq)

    def _encode(self, frame: Any, viewers: list[_Viewer]) -> None:
        enc = self.encoder
        enc.bitrate_bps = self.control.encoder_bps
        enc.output_size_px = self.control.output_size_px()
        now = time.perf_counter()
        with self._lock:
            want = [v for v in viewers if v.key_wanted or v.track.wants_key]
            for v in want:
                v.key_wanted = False
        # a PLI storm (a receiver asks on every damaged frame) costs a key frame per RTT at most
        if want and (now - self._t_key_s > self.key_gap_s
                     or any(v.track.frames_sent == 0 for v in want)):
            enc.request_key_frame()
            self._t_key_s = now
        elif want:
            with self._lock:
                for v in want:
                    v.key_wanted = True
        t0 = time.thread_time()
        out = enc.encode(frame)
        self.encode_cpu_s += time.thread_time() - t0
        if out:
            self._sent_capture.append(frame.t_capture_s)
        for ef in out:
            self.frames_encoded += 1
            self._sent_times.append((time.perf_counter(), len(ef.data)))
            for v in viewers:
                v.track.put(ef)

    # -- figures -----------------------------------------------------------------------------
    def figures(self) -> dict[str, Any]:
        """The sender's figures now (module docstring)."""
        now = time.perf_counter()
        recent = [(t, n) for t, n in list(self._sent_times) if t > now - 2.0]
        lat = [x for v in list(self.viewers.values()) for t, x in list(v.latencies)
               if t > now - 5.0]
        w, h = self.encoder.output_size_px
        return {
            "viewers": len(self.viewers),
            "fps": len(recent) / 2.0,
            "bitrate_bps": 8.0 * sum(n for _, n in recent) / 2.0,
            "target_bitrate_bps": float(self.control.bitrate_bps),
            "size_px": [w // self.eyes, h], "eyes": self.eyes,
            "latency_ms": None if not lat else {
                "p50": 1e3 * float(np.percentile(lat, 50)),
                "p99": 1e3 * float(np.percentile(lat, 99))},
            "camera_age_s": None if self.t_last_frame_s is None
            else now - self.t_last_frame_s,
            "frames_encoded": self.frames_encoded, "key_frames": self.encoder.key_frames,
            "encode_cpu_ms": 1e3 * self.encode_cpu_s / max(1, self.frames_encoded),
            "cpu_share": self.cpu_share,
            "cpu_ms_per_frame": {
                "capture_and_encode": 1e3 * self.capture_cpu_s / max(1, self.frames_in),
                "webrtc": 1e3 * self.loop_cpu_s / max(1, self.frames_encoded)},
            "rate_changes": self.control.changes,
            "redundancy": self.control.redundancy,
            "rate_history": list(self.control.history),
            "feedback": None if self.control.last_feedback is None else {
                k: getattr(self.control.last_feedback, k)
                for k in ("loss", "rtt_s", "latency_s", "remb_bps")},
            "viewer_drops": sum(v.track.frames_dropped for v in self._every_viewer),
            "plis": sum(v.plis for v in self._every_viewer),
            "nacks": sum(v.nacks for v in self._every_viewer),
            "nack_bursts": sum(v.nack_bursts for v in self._every_viewer),
        }

    def figures_full(self) -> dict[str, Any]:
        """:meth:`figures` and the frames skipped (by number: the frame-rate control's, and
        before any viewer) and the camera's own gaps (a count)."""
        return {**self.figures(), "skipped_seqs": sorted(self.skipped_seqs),
                "source_skipped": self.source_skipped}
