"""What the cell's video is (:class:`VideoSpec`: ``--video`` and its settings) and the sender
it makes in the process that runs it (:func:`open_in_process`; the cell runs that process with
:mod:`stereotrack.video.sender_process`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["VideoSpec", "open_in_process"]


@dataclass(frozen=True)
class VideoSpec:
    """The cell's video: its source (``synthetic``, ``simulated``, a device, a GStreamer
    pipeline, ``module:factory``: :func:`stereotrack.video.open_source.open_source`), one
    eye's size, the eyes, the rate; the encoder's start and highest bitrate; ``loopback``:
    127.0.0.1 among the ICE candidates (a demo on one machine); ``nice``: the video
    process's (:mod:`stereotrack.video.sender_process`); ``server_cpu``: the CPU the RSI server
    is pinned to (``--cpu N``), which the video process and its eyes' processes keep off."""

    source: str = "synthetic"
    size_px: tuple[int, int] | None = (640, 480)
    eyes: int | None = None
    """None: the cell file's rig's (or 2)."""
    fps: float | None = None
    """None: the cell file's rig's (or 30)."""
    start_bps: float = 4e6
    max_bps: float = 6e6
    loopback: bool = False
    nice: int = 5
    server_cpu: int | None = None


def open_in_process(spec: VideoSpec, cell: Any = None, joints: Any = None) -> Any:
    """The :class:`~stereotrack.video.rtc_sender.VideoSender` of ``spec`` in this process (not
    started); ``joints()``: the follower's measured joints (the simulated camera's)."""
    from stereotrack.video.open_source import open_source
    from stereotrack.video.rtc_sender import VideoSender

    source = open_source(spec.source, size_px=spec.size_px, eyes=spec.eyes, fps=spec.fps,
                         cell=cell, joints=joints)
    return VideoSender(source, start_bps=spec.start_bps, max_bps=spec.max_bps,
                       loopback=spec.loopback)
