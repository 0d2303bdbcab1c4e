"""The server's reply latency without (A) and with (B) the cell's live video running on the same
PC, alternating in one sitting: ``python benchmarks/video_latency_ab.py --runs 8 --duration-s 20
[--video simulated] [--video-size 640x480] -- [rsi demo options, e.g. --rt-priority 50 --cpu 0]``
(with ``--cpu N`` the video keeps off the server's CPU, as ``cell run --remote --video`` does).

Each run is ``stereotrack rsi demo --duration-s S --stats-json .. --reply-samples ..`` as a user
types it, in the order ABBA BAAB ... (the recording benchmark's,
``benchmarks/recording_latency_ab.py``, whose table and bootstrap this one prints). For B the
cell's video runs beside it from before the run to after it: the video process
(:class:`~stereotrack.video.sender_process.VideoSenderProcess`: the camera source, x264, WebRTC,
as ``cell run --remote --video`` starts it) sending to one viewer over loopback. The viewer
stands for the operator's PC onshore; here it shares the machine, at nice 19, in a process of
its own (what it costs is this machine's, not the cell's).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import sys
import tempfile
from pathlib import Path

from recording_latency_ab import _ORDER, run_one, summarize


def _video_load(source: str, size_px: tuple[int, int], server_cpu: int | None,  # noqa: ANN001
                ready, stop) -> None:
    """The cell's video process and one viewer at nice 19 (module docstring)."""
    import time

    from stereotrack.video.rtc_viewer import RtcViewer
    from stereotrack.video.sender_process import VideoSenderProcess
    from stereotrack.video.video_spec import VideoSpec

    os.nice(19)  # this process: the viewer (the video process keeps its own nice)
    with VideoSenderProcess(VideoSpec(source, size_px, eyes=2, loopback=True,
                                      server_cpu=server_cpu)) as video:
        viewer = RtcViewer(lambda sdp, kind: video.answer("bench", sdp, kind).result(60),
                           eyes=2).start()
        try:
            t0 = time.monotonic()
            while video.figures().get("frames_encoded", 0) < 30:
                if time.monotonic() - t0 > 120:
                    break
                time.sleep(0.2)
            ready.set()
            stop.wait()
            f = video.figures()
            print(f"    video: {f.get('fps', 0):.1f} fps at the cell, "
                  f"{f.get('encode_cpu_ms', 0):.1f} ms encode per frame, size {f.get('size_px')}",
                  flush=True)
        finally:
            viewer.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=8, help="runs of each kind (default 8)")
    ap.add_argument("--duration-s", type=float, default=20.0)
    ap.add_argument("--video", default="simulated")
    ap.add_argument("--video-size", default="640x480")
    ap.add_argument("extra", nargs="*", help="further options of rsi demo (after --)")
    args = ap.parse_args()
    w, h = (int(v) for v in args.video_size.lower().split("x"))
    # the server pinned (rsi demo --cpu N): the video keeps off its CPU, as cell run's does
    server_cpu = (int(args.extra[args.extra.index("--cpu") + 1]) if "--cpu" in args.extra
                  else None)
    order = (_ORDER * (args.runs // 4 + 1))[:2 * args.runs]
    ctx = mp.get_context("spawn")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        print(f"rsi demo --duration-s {args.duration_s:g} {' '.join(args.extra)}; B: video "
              f"{args.video} 2 x {w}x{h}; order {order}")
        print(f"{'run':>3} {'kind':>4} {'load':>5} {'p50 us':>7} {'p99 us':>7} {'late':>4}",
              flush=True)
        runs = []
        for k, kind in enumerate(order):
            proc = None
            if kind == "B":
                ready, stop = ctx.Event(), ctx.Event()
                proc = ctx.Process(target=_video_load, args=(args.video, (w, h), server_cpu, ready,
                                                                  stop))
                proc.start()
                if not ready.wait(180):
                    sys.exit("the video did not start")
            try:
                r = run_one("A", k, folder, args.duration_s, args.extra)  # never --record
            finally:
                if proc is not None:
                    stop.set()
                    proc.join(60)
            r["kind"] = kind
            runs.append(r)
            print(f"{k:>3} {kind:>4} {r['load']:>5.2f} {r['p50']:>7.1f} {r['p99']:>7.1f} "
                  f"{r['late']:>4}", flush=True)
    summarize(runs)


if __name__ == "__main__":
    main()
