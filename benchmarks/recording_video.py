"""The video recording's cost: ``python benchmarks/recording_video.py [--size 640x480]
[--fps 30] [--seconds 60]``.

The synthetic stereo pattern (:mod:`stereotrack.video.synthetic_source`: panning smooth noise, the
pixel stamp) goes through :class:`~stereotrack.recording.video_recording.VideoRecording` at the
recording quality into a :class:`~stereotrack.recording.writer.RecordingWriter` file, frame by
frame on run time (no waiting on the clock: the figures are CPU, not real time). Prints the
encoding thread's CPU per frame (both eyes: colour conversion and x264), the writer's CPU per
frame (base64, JSON, zstd, the file), the H.264 bitrate and the file's size per minute of video.
Real camera pictures with more detail cost more CPU at the same bitrate; the size per minute is
the bitrate's.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from stereotrack.calibration.marker import CameraIntrinsics
from stereotrack.recording.video_calibration import eyes_from_intrinsics
from stereotrack.recording.video_recording import VideoRecording
from stereotrack.recording.writer import RecorderOptions, RecordingWriter
from stereotrack.video.synthetic_source import SyntheticSource


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--size", default="640x480", help="each eye, WxH")
    p.add_argument("--fps", type=float, default=30.0)
    p.add_argument("--seconds", type=float, default=60.0, help="of video")
    args = p.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    n = int(args.seconds * args.fps)
    pattern = SyntheticSource(size, fps=args.fps, stamp_both=True)
    frames = [pattern.frame(k + 1, 1.0 + k / args.fps) for k in range(min(n, 300))]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "video.mcap"
        writer = RecordingWriter(path, (), RecorderOptions(), time.time_ns())
        video = VideoRecording(writer.video.receive, eyes_from_intrinsics(
            CameraIntrinsics(), size), args.fps, threaded=False)
        writer_cpu = 0.0
        for k in range(n):
            f = frames[k % len(frames)]
            video.add(type(f)(k + 1, 1.0 + k / args.fps, f.eyes))
            t0 = time.process_time()
            writer.video.drain()
            writer_cpu += time.process_time() - t0
        stats = video.close()
        t0 = time.process_time()
        writer.close()
        writer_cpu += time.process_time() - t0
        size_b = path.stat().st_size
    minutes = n / args.fps / 60
    print(f"{n} frames of 2 x {args.size} at {args.fps:g} fps ({n / args.fps:.0f} s of video)")
    print(f"encoding CPU per frame (both eyes): {stats.encode_ms_per_frame:.2f} ms")
    print(f"writer CPU per frame: {1e3 * writer_cpu / n:.2f} ms")
    print(f"H.264: {8e-6 * stats.bytes / (n / args.fps):.2f} Mbit/s for both eyes "
          f"({video.bitrate_bps / 1e6:.2f} Mbit/s per eye asked)")
    print(f"file: {size_b / 1e6 / minutes:.1f} MB per minute "
          f"({size_b / stats.bytes:.3f} x the H.264)")


if __name__ == "__main__":
    main()
