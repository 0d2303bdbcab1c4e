"""aiortc's particulars, in one place: what the video's WebRTC needs of aiortc (the ``video``
extra) beyond its public API, each checked where it is used.

* **Offline**: aiortc adds a public STUN server unless ``iceServers`` is given as an empty
  list (:func:`rtc_configuration`); aioice leaves 127.0.0.1 out of its host candidates, so on
  a loopback-only machine (the demo, the tests) it gathers none: :func:`allow_loopback` adds it
  (process-wide, idempotent; the other addresses are kept).
* **RTCP seen by the sender** (:func:`observe_rtcp`): every RTCP packet that reaches an
  ``RTCRtpSender`` is handed to a callback first (receiver reports, NACK, PLI/FIR, REMB): a
  pre-encoded track gets no key frame from aiortc on a picture loss indication (aiortc only
  flags its own encoder), so the video sender honours PLI/FIR itself.
* **Redundancy** (:func:`duplicate_rtp`): each SRTP packet sent twice, 4 ms apart, on a lossy
  link (the receiver's SRTP replay protection drops the copy when both arrive): a packet is
  then lost only when both are (3 % loss: 0.09 %), so a frame seldom waits a round trip for a
  retransmission (NACK): what keeps the latency's tail near the one-way delay.
* **The receiver's patience** (:func:`receiver_patience`, the demo's receiver only): aiortc's
  jitter buffer gives up on a missing video packet once it holds video 1 s newer
  (``MAX_VIDEO_WAIT``), so after a cut it shows nothing for a second whatever comes; a browser
  decodes from the next key frame. The stand-in waits ``patience_s`` (0.5 s: over a round trip
  for a retransmission), process-wide.
* **RTP timestamps**: aiortc sends ``rtp = origin + pts (mod 2**32)`` with a random ``origin``
  per sender (``RtpTimeline``); the browser reports the RTP timestamps it presents, so the cell
  needs ``origin`` (:func:`sender_rtp_timestamp`: the last frame's RTP timestamp, read from the
  sender); aiortc's receiver hands its frames ``pts = rtp - rtp_first``
  (:func:`receiver_rtp_origin`: ``rtp_first``). Both read a private attribute: None when
  aiortc changes (the latency is then taken from the pixel stamp alone, and a warning says so).
"""

from __future__ import annotations

import logging
from typing import Any

from stereotrack.errors import StereotrackError

__all__ = ["VideoUnavailableError", "allow_loopback", "duplicate_rtp", "h264_preferences",
           "observe_rtcp", "receiver_patience",
           "receiver_rtp_origin", "rtc_configuration", "sender_rtp_timestamp"]

log = logging.getLogger(__name__)

_patched = False


class VideoUnavailableError(StereotrackError):
    """The ``video`` extra (PyAV, aiortc, OpenCV) is not installed."""


def aiortc_module() -> Any:
    try:
        import aiortc
    except ImportError as exc:
        from stereotrack.extra_install import install_command

        raise VideoUnavailableError(
            f"live video needs the extra 'video' ({exc}): install it with "
            f"{install_command('video')}") from None
    return aiortc


def rtc_configuration() -> Any:
    """No STUN or TURN server (offline, and the cell's link emulator stands for the network)."""
    return aiortc_module().RTCConfiguration(iceServers=[])


def allow_loopback() -> None:
    """127.0.0.1 among aioice's host candidates (module docstring)."""
    global _patched
    if _patched:
        return
    aiortc_module()
    import aioice.ice

    original = aioice.ice.get_host_addresses

    def with_loopback(use_ipv4: bool, use_ipv6: bool) -> list[str]:
        addresses = list(original(use_ipv4, use_ipv6))
        if use_ipv4 and "127.0.0.1" not in addresses:
            addresses.append("127.0.0.1")
        return addresses

    aioice.ice.get_host_addresses = with_loopback
    _patched = True


def h264_preferences(transceiver: Any) -> None:
    """The transceiver sends H.264 only (packetization mode 1, as aiortc packs it) and its
    retransmissions: a pre-encoded H.264 track cannot be sent as anything else."""
    from aiortc import RTCRtpSender

    caps = RTCRtpSender.getCapabilities("video").codecs
    h264 = [c for c in caps if c.mimeType.lower() == "video/h264"
            and c.parameters.get("packetization-mode") == "1"]
    rtx = [c for c in caps if c.mimeType.lower() == "video/rtx"]
    transceiver.setCodecPreferences(h264 + rtx)


def observe_rtcp(sender: Any, callback: Any) -> None:
    """``callback(packet)`` for each RTCP packet the sender gets, before aiortc handles it; a
    true return keeps it from aiortc (a callback's error is logged, never raised into
    aiortc)."""
    original = sender._handle_rtcp_packet

    async def handle(packet: Any) -> None:
        try:
            if callback(packet):
                return
        except Exception as exc:  # noqa: BLE001 (a figure lost, never the RTCP path)
            log.warning("video: RTCP observer: %s", exc)
        await original(packet)

    sender._handle_rtcp_packet = handle


def duplicate_rtp(dtls_transport: Any, copies: Any, gap_s: float = 0.004) -> None:
    """SRTP packets (not RTCP, not DTLS) sent over ``dtls_transport`` go ``copies()`` times
    (1 to 3), each copy ``gap_s`` after the one before."""
    import asyncio

    ice = dtls_transport.transport
    original = ice._send

    def again(data: bytes) -> None:
        task = asyncio.ensure_future(original(data))
        task.add_done_callback(lambda t: t.cancelled() or t.exception())

    async def send(data: bytes) -> None:
        await original(data)
        # RTP version 2, payload type outside RTCP's 192..223 (RFC 5761)
        n = min(3, int(copies()))
        if n > 1 and len(data) > 12 and data[0] >> 6 == 2 and not 192 <= data[1] <= 223:
            loop = asyncio.get_running_loop()
            for k in range(1, n):
                loop.call_later(k * gap_s, again, data)

    ice._send = send


def receiver_patience(patience_s: float) -> None:
    """aiortc's receivers (in this process) give up on a missing video packet once they hold
    video ``patience_s`` newer (module docstring)."""
    aiortc_module()
    import aiortc.jitterbuffer

    aiortc.jitterbuffer.MAX_VIDEO_WAIT = max(1, round(patience_s * 90000))


def sender_rtp_timestamp(sender: Any) -> int | None:
    """The RTP timestamp of the last frame the sender sent (None: none yet, or unreadable)."""
    ts = getattr(sender, "_RTCRtpSender__rtp_timestamp", None)
    return int(ts) if isinstance(ts, int) and ts else None


def receiver_rtp_origin(receiver: Any) -> int | None:
    """The RTP timestamp aiortc's receiver counts its frames' pts from (None: none yet)."""
    mapper = getattr(receiver, "_RTCRtpReceiver__timestamp_mapper", None)
    origin = getattr(mapper, "_origin", None)
    return int(origin) if isinstance(origin, int) else None
