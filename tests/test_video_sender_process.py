"""The video process keeps off the RSI server's CPU (``VideoSpec.server_cpu``, ``--cpu N``):
it and the processes it starts run on the other CPUs; unpinned, it keeps the CPUs it was given."""

from __future__ import annotations

import importlib.util
import os

import pytest

pytestmark = pytest.mark.skipif(
    any(importlib.util.find_spec(m) is None for m in ("av", "aiortc", "cv2")),
    reason="the video extra is not installed")


@pytest.mark.skipif(not hasattr(os, "sched_getaffinity") or len(os.sched_getaffinity(0)) < 2,
                    reason="needs CPU affinity and two CPUs")
@pytest.mark.parametrize("pinned", [True, False], ids=["server-pinned", "not-pinned"])
def test_the_video_process_keeps_off_the_servers_cpu(pinned):
    from stereotrack.video.sender_process import VideoSenderProcess
    from stereotrack.video.video_spec import VideoSpec

    mine = os.sched_getaffinity(0)
    server_cpu = min(mine) if pinned else None
    spec = VideoSpec("synthetic", (160, 120), eyes=1, fps=10.0, loopback=True,
                     server_cpu=server_cpu)
    with VideoSenderProcess(spec) as video:  # start() returns once the child has started
        got = os.sched_getaffinity(video.pid)
    assert got == (mine - {server_cpu} if pinned else mine)
