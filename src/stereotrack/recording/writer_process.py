"""The recorder's writer process: :func:`writer_main` runs a
:class:`~stereotrack.recording.writer.RecordingWriter` on the rings, the recorder's messages and
the video recording's packets until the recorder says stop or is gone.

Every ``poll_s`` it drains the rings (and at once after a message of the recorder's); the video's
packets (:mod:`stereotrack.recording.video_recording`) are taken as they come, on a pipe of
their own, and written at the next drain, after the follower cycles of their capture times.
"""

from __future__ import annotations

import contextlib
import logging
import signal
import time
from collections.abc import Mapping
from multiprocessing.connection import wait
from typing import Any

from stereotrack.recording.ring import RingSpec
from stereotrack.recording.writer import RecorderOptions, RecordingWriter, StreamSpec
from stereotrack.recording.writer_placement import WriterPlacement

__all__ = ["writer_main"]


def writer_main(path: str, streams: tuple[StreamSpec, ...], log_ring: RingSpec | None,
                options: RecorderOptions, clock_offset_ns: int,
                metadata: Mapping[str, Mapping[str, str]], conn: Any, video: Any = None) -> None:
    """The writer process (module docstring), placed by
    :class:`~stereotrack.recording.writer_placement.WriterPlacement` (SCHED_IDLE, off the
    server's CPU). Messages on ``conn``: ("metadata", name, dict), ("attach", name, media type,
    bytes), ("finishing",) (the run is over: leave SCHED_IDLE), ("stop",); it answers "ready"
    once the file is open and its :class:`~stereotrack.recording.writer.WriterReport` at the
    end. ``video``: the video recording's pipe (None: no video)."""
    # Ctrl-C and SIGTERM reach the whole process group: the run brakes to rest on them and is
    # still recorded; the writer ends on "stop", or when the recorder's process is gone
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    if hasattr(signal, "SIGXFSZ"):  # over a file-size limit: an error to handle, not a kill
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    logging.basicConfig(format="%(levelname)s %(name)s: %(message)s")  # the CLI's format
    # the file's header and metadata reach the OS before the writer goes SCHED_IDLE
    writer = RecordingWriter(path, streams, options, clock_offset_ns, log_ring)
    for name, values in metadata.items():
        writer.sink.metadata(name, dict(values))
    writer.sink.flush()
    placement = WriterPlacement(options.nice, options.idle, options.server_cpu)
    placement.apply()
    conn.send("ready")
    next_drain = time.monotonic() + options.poll_s
    try:
        while True:
            ready = wait([conn] if video is None else [conn, video],
                         max(0.0, next_drain - time.monotonic()))
            if video is not None and video in ready:
                video = _take_video(writer, video)
            if conn in ready:
                try:
                    msg = conn.recv()
                except EOFError:  # the recorder's process is gone: finish the file
                    break
                if msg[0] == "stop":
                    break
                if msg[0] == "finishing":
                    placement.finishing()
                if msg[0] == "metadata":
                    writer.drain()
                    writer.sink.metadata(msg[1], msg[2])
                elif msg[0] == "attach":
                    writer.sink.attach(msg[1], msg[2], msg[3], writer.t_ns(
                        max(writer._t_latest, 0.0)))
                next_drain = time.monotonic()
            if time.monotonic() >= next_drain:
                placement.fill(writer.behind())
                writer.drain()
                next_drain = time.monotonic() + options.poll_s
        placement.finishing()
        _take_video(writer, video)
        writer.drain()
    finally:
        report = writer.close()._replace(cpu_s=time.process_time(),
                                         placement=placement.describe())
    with contextlib.suppress(BrokenPipeError, OSError):
        conn.send(report)


def _take_video(writer: RecordingWriter, video: Any) -> Any:
    """Every packet waiting on the video pipe into the writer; the pipe (None: it closed)."""
    try:
        while video is not None and video.poll(0):
            writer.video.receive(video.recv())
    except (EOFError, OSError):
        return None
    return video
